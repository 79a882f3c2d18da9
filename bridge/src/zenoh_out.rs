//! Zenoh: a peer session (loopback by default, multicast scouting off unless asked), or a client
//! session of a router (`output.zenoh_mode = "client"`, `--zenoh-mode client`: it connects to the
//! router(s) of `connect` and listens on nothing), publishing
//! `otm/<run>/reaction` every step and `otm/<run>/fields` every field step (encodings in the crate
//! documentation). Publications are reliable and block on congestion: a subscriber that is
//! connected receives every sample, in order.
//!
//! Closing a session does not stop Zenoh's threads: Zenoh 1.x runs its tokio runtimes (`app`,
//! `acc`, `tx`, `rx`, `net`: six worker threads, more for blocking work) in a static pool of the
//! `zenoh-runtime` crate that lives as long as the library. A host that unloads the library (an
//! FMU master after fmi2FreeInstance) needs them gone: [`stop_runtimes`] shuts them down once no
//! session of this library is open, and leaves the pool empty so that a later session starts
//! fresh runtimes.

use crate::frame::{Fields, Sample};
use crate::outputs::{Sink, ZenohOptions};
use crate::BridgeError;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};
use zenoh::qos::CongestionControl;
use zenoh::Wait;

/// Default listen endpoint when none is given.
pub const DEFAULT_LISTEN: &str = "tcp/127.0.0.1:7447";

pub(crate) fn zerr(what: &str) -> impl FnOnce(zenoh::Error) -> BridgeError + '_ {
    move |e| BridgeError::Zenoh(format!("{what}: {e}"))
}

/// Sessions of this library opened by [`open_session`] and not yet closed.
static OPEN_SESSIONS: AtomicUsize = AtomicUsize::new(0);
/// Serialises opening sessions and stopping the runtimes.
static RUNTIMES: Mutex<()> = Mutex::new(());

/// A session opened by [`open_session`]: closed by [`Session::close`] or on drop, and counted
/// while open (see [`stop_runtimes`]).
pub struct Session(Option<zenoh::Session>);

impl std::ops::Deref for Session {
    type Target = zenoh::Session;
    fn deref(&self) -> &zenoh::Session {
        self.0.as_ref().expect("a session is open until closed")
    }
}

impl Session {
    pub fn close(mut self) -> Result<(), BridgeError> {
        let s = self.0.take().expect("a session is closed once");
        let r = s.close().wait().map_err(zerr("closing the session"));
        drop(s);
        OPEN_SESSIONS.fetch_sub(1, Ordering::SeqCst);
        r
    }
}

impl Drop for Session {
    fn drop(&mut self) {
        if let Some(s) = self.0.take() {
            let _ = s.close().wait();
            drop(s);
            OPEN_SESSIONS.fetch_sub(1, Ordering::SeqCst);
        }
    }
}

/// Shut down Zenoh's static runtimes and join their threads, when no session opened by
/// [`open_session`] is open (else nothing happens); returns how many runtimes were stopped.
/// Zenoh starts new runtimes when a session is opened afterwards.
///
/// Zenoh has no API for this (zenoh-c's `zc_stop_z_runtime` drops the whole pool, after which
/// Zenoh cannot be used again in the process), so this takes each runtime out of the pool's
/// `OnceLock` cells in place. It relies on the layout of `zenoh_runtime::ZRuntimePool` (a
/// newtype over `HashMap<ZRuntime, OnceLock<Runtime>>`, zenoh-runtime pinned to =1.10.2) and
/// checks it twice before touching anything: the sizes agree and the pool's own `Debug` lists
/// exactly the cells that the map view sees initialised.
pub fn stop_runtimes() -> Result<usize, BridgeError> {
    use std::collections::HashMap;
    use std::sync::OnceLock;
    use zenoh_runtime::{ZRuntime, ZRuntimePool, ZRUNTIME_POOL};
    type Cells = HashMap<ZRuntime, OnceLock<tokio::runtime::Runtime>>;
    let _g = RUNTIMES.lock().unwrap_or_else(|e| e.into_inner());
    if OPEN_SESSIONS.load(Ordering::SeqCst) != 0 {
        return Ok(0);
    }
    if std::mem::size_of::<ZRuntimePool>() != std::mem::size_of::<Cells>() {
        return Err(BridgeError::Zenoh("zenoh_runtime::ZRuntimePool is not the expected newtype".into()));
    }
    let pool: &ZRuntimePool = &ZRUNTIME_POOL;
    let seen = format!("{pool:?}");
    // SAFETY: ZRuntimePool is a single-field tuple struct around Cells (checked by size above
    // and by its Debug below before anything is written back). The bitwise copy is written back
    // below and never dropped, so the table has one owner again when this returns.
    let mut cells: Cells = unsafe { std::ptr::read(std::ptr::from_ref(pool).cast::<Cells>()) };
    let initialised: Vec<ZRuntime> = cells.iter().filter(|(_, c)| c.get().is_some()).map(|(k, _)| *k).collect();
    let expected = format!("ZRuntimePool {{ initialized: {initialised:?}, .. }}");
    if seen != expected {
        std::mem::forget(cells);
        return Err(BridgeError::Zenoh(format!(
            "zenoh_runtime::ZRuntimePool does not look as expected ({seen} vs {expected}): its threads are left running"
        )));
    }
    let runtimes: Vec<tokio::runtime::Runtime> = cells.values_mut().filter_map(OnceLock::take).collect();
    // SAFETY: the pool lives in lazy_static's `Cell<MaybeUninit<T>>` (interior mutability), so
    // writing through a pointer derived from the shared reference is allowed; no session of ours
    // is open and RUNTIMES keeps new ones out, so no Zenoh code reads the pool meanwhile.
    unsafe { std::ptr::write(writable(pool).cast::<Cells>(), cells) };
    let n = runtimes.len();
    let names: Vec<String> = initialised.iter().map(ZRuntime::to_string).collect();
    let start = Instant::now();
    for rt in runtimes {
        // Waits for the worker and blocking threads (the workers run on the blocking pool) to
        // finish their tasks; on a loaded machine that can take seconds. Past the bound tokio
        // detaches what still runs, and the check below says so.
        rt.shutdown_timeout(SHUTDOWN_BOUND);
    }
    // A thread reports itself done to tokio just before it returns, so it may still be listed
    // for a moment after the shutdown came back: poll until it has gone or the bound has passed.
    let mut left = runtime_threads(&names);
    while !left.is_empty() && start.elapsed() < SHUTDOWN_BOUND {
        std::thread::sleep(Duration::from_millis(10));
        left = runtime_threads(&names);
    }
    if !left.is_empty() {
        return Err(BridgeError::Zenoh(format!(
            "{} Zenoh runtime thread(s) still running {:.1} s after the shutdown began: {}",
            left.len(),
            start.elapsed().as_secs_f64(),
            left.join(", ")
        )));
    }
    Ok(n)
}

/// How long [`stop_runtimes`] waits for each runtime's threads to end.
const SHUTDOWN_BOUND: Duration = Duration::from_secs(30);

/// The threads of this process named as Zenoh names the threads of these runtimes
/// (`<runtime>-<n>`, the runtime as it displays: `app-0`, `rx-3`), from /proc/self/task (empty
/// where that is not readable).
fn runtime_threads(runtimes: &[String]) -> Vec<String> {
    let Ok(tasks) = std::fs::read_dir("/proc/self/task") else { return Vec::new() };
    tasks
        .filter_map(|t| std::fs::read_to_string(t.ok()?.path().join("comm")).ok())
        .map(|c| c.trim().to_owned())
        .filter(|c| {
            c.rsplit_once('-').is_some_and(|(rt, id)| {
                !id.is_empty() && id.chars().all(|d| d.is_ascii_digit()) && runtimes.iter().any(|r| r == rt)
            })
        })
        .collect()
}

/// The address of the pool, for writing it back (see the SAFETY notes in [`stop_runtimes`]).
fn writable<T>(r: &T) -> *mut T {
    std::ptr::from_ref(r).cast_mut()
}

/// Open a peer session with these endpoints, or a client session of the router(s) of `connect`
/// (`o.mode == "client"`: no listen endpoint; opening fails when no router answers).
pub fn open_session(o: &ZenohOptions) -> Result<Session, BridgeError> {
    let mut c = zenoh::Config::default();
    let json = |v: &[String]| serde_json::to_string(v).expect("strings serialise");
    let client = match o.mode.as_str() {
        "peer" => false,
        "client" => true,
        m => return Err(BridgeError::Zenoh(format!("mode `{m}`: must be peer or client"))),
    };
    if client && o.connect.is_empty() {
        return Err(BridgeError::Zenoh(
            "client mode needs the router's endpoint (--zenoh-connect or output.zenoh_connect)".into(),
        ));
    }
    if client && !o.listen.is_empty() {
        return Err(BridgeError::Zenoh(
            "client mode does not listen: leave --zenoh-listen and output.zenoh_listen out".into(),
        ));
    }
    let listen: Vec<String> = if client {
        vec![]
    } else if o.listen.is_empty() && o.connect.is_empty() {
        vec![DEFAULT_LISTEN.into()]
    } else {
        o.listen.clone()
    };
    let set = |c: &mut zenoh::Config, k: &str, v: &str| {
        c.insert_json5(k, v).map_err(|e| BridgeError::Zenoh(format!("config {k} = {v}: {e}")))
    };
    set(&mut c, "mode", if client { "\"client\"" } else { "\"peer\"" })?;
    set(&mut c, "listen/endpoints", &json(&listen))?;
    set(&mut c, "connect/endpoints", &json(&o.connect))?;
    set(&mut c, "scouting/multicast/enabled", if o.multicast { "true" } else { "false" })?;
    let _g = RUNTIMES.lock().unwrap_or_else(|e| e.into_inner());
    let what = if client {
        format!("opening a client session of the router {}", o.connect.join(", "))
    } else {
        "opening the session".into()
    };
    let s = zenoh::open(c).wait().map_err(|e| BridgeError::Zenoh(format!("{what}: {e}")))?;
    OPEN_SESSIONS.fetch_add(1, Ordering::SeqCst);
    Ok(Session(Some(s)))
}

/// The Zenoh publisher of a run.
pub struct ZenohSink {
    session: Option<Session>,
    reaction: Option<zenoh::pubsub::Publisher<'static>>,
    fields: Option<zenoh::pubsub::Publisher<'static>>,
    wait: Duration,
    waited: bool,
}

impl ZenohSink {
    pub fn open(o: &ZenohOptions) -> Result<Self, BridgeError> {
        let session = open_session(o)?;
        let mut s = Self::with_session(&session, o)?;
        s.session = Some(session);
        Ok(s)
    }

    /// Publishers on a session opened elsewhere (the lockstep server's), which closes it.
    pub fn with_session(session: &zenoh::Session, o: &ZenohOptions) -> Result<Self, BridgeError> {
        let p = o.prefix();
        let declare = |k: String| {
            session
                .declare_publisher(k.clone())
                .congestion_control(CongestionControl::Block)
                .wait()
                .map_err(|e| BridgeError::Zenoh(format!("declaring the publisher {k}: {e}")))
        };
        let reaction = declare(format!("{p}/reaction"))?;
        let fields = declare(format!("{p}/fields"))?;
        Ok(Self {
            session: None,
            reaction: Some(reaction),
            fields: Some(fields),
            wait: Duration::from_secs_f64(o.wait_s),
            waited: false,
        })
    }

    /// Wait (up to the configured time) until `reaction` has a matching subscriber.
    fn wait_for_subscriber(&mut self) -> Result<(), BridgeError> {
        self.waited = true;
        let Some(p) = &self.reaction else { return Ok(()) };
        if self.wait.is_zero() {
            return Ok(());
        }
        let start = Instant::now();
        while !p.matching_status().wait().map_err(zerr("matching status"))?.matching() {
            if start.elapsed() > self.wait {
                return Err(BridgeError::Zenoh(format!(
                    "no subscriber of {} within {:.1} s (output.zenoh_wait_s)",
                    p.key_expr(),
                    self.wait.as_secs_f64()
                )));
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        // Let the subscriber's declaration settle on both sides.
        std::thread::sleep(Duration::from_millis(100));
        Ok(())
    }
}

impl Sink for ZenohSink {
    fn name(&self) -> &'static str {
        "zenoh"
    }

    fn sample(&mut self, s: &Sample) -> Result<(), BridgeError> {
        if !self.waited {
            self.wait_for_subscriber()?;
        }
        let Some(p) = &self.reaction else { return Ok(()) };
        let data = serde_json::to_vec(s).map_err(|e| BridgeError::Other(e.to_string()))?;
        p.put(data).wait().map_err(zerr("publishing the reaction"))
    }

    fn fields(&mut self, f: &Fields) -> Result<(), BridgeError> {
        let Some(p) = &self.fields else { return Ok(()) };
        p.put(f.to_json().to_string()).wait().map_err(zerr("publishing the fields"))
    }

    fn finish(&mut self) -> Result<(), BridgeError> {
        let matched =
            self.reaction.as_ref().is_some_and(|p| p.matching_status().wait().map(|m| m.matching()).unwrap_or(false));
        for p in [self.reaction.take(), self.fields.take()].into_iter().flatten() {
            p.undeclare().wait().map_err(zerr("undeclaring a publisher"))?;
        }
        if matched {
            // The last samples are queued: give the transmission a moment before closing.
            std::thread::sleep(Duration::from_millis(200));
        }
        if let Some(s) = self.session.take() {
            s.close()?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stopping_the_runtimes_joins_every_thread_they_named() {
        let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
        let o = ZenohOptions {
            key: "stop".into(),
            listen: vec![format!("tcp/127.0.0.1:{port}")],
            connect: vec![],
            multicast: false,
            wait_s: 0.0,
            mode: "peer".into(),
        };
        let all: Vec<String> = ["app", "acc", "tx", "rx", "net"].map(String::from).into();
        // A new thread names itself once it first runs, which on a loaded machine can be a while
        // after the session is open.
        let named = || {
            let t = Instant::now();
            while runtime_threads(&all).is_empty() && t.elapsed() < Duration::from_secs(20) {
                std::thread::sleep(Duration::from_millis(20));
            }
            !runtime_threads(&all).is_empty()
        };
        let s = open_session(&o).unwrap();
        assert!(named(), "an open session runs named runtime threads");
        // Refused while a session is open.
        assert_eq!(stop_runtimes().unwrap(), 0);
        assert!(!runtime_threads(&all).is_empty());
        s.close().unwrap();
        let n = stop_runtimes().unwrap();
        assert!(n > 0, "the session's runtimes are stopped");
        assert_eq!(runtime_threads(&all), Vec::<String>::new());
        // A later session starts fresh runtimes, and they stop again.
        let s = open_session(&o).unwrap();
        assert!(named());
        s.close().unwrap();
        assert!(stop_runtimes().unwrap() > 0);
        assert!(runtime_threads(&all).is_empty());
    }
}
