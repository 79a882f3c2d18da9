//! Zenoh: a peer session (loopback by default, multicast scouting off unless asked) publishing
//! `otm/<run>/reaction` every step and `otm/<run>/fields` every field step (encodings in the crate
//! documentation). Publications are reliable and block on congestion: a subscriber that is
//! connected receives every sample, in order. Closing the session (on finish or drop) stops
//! Zenoh's threads.

use crate::frame::{Fields, Sample};
use crate::outputs::{Sink, ZenohOptions};
use crate::BridgeError;
use std::time::{Duration, Instant};
use zenoh::qos::CongestionControl;
use zenoh::Wait;

/// Default listen endpoint when none is given.
pub const DEFAULT_LISTEN: &str = "tcp/127.0.0.1:7447";

pub(crate) fn zerr(what: &str) -> impl FnOnce(zenoh::Error) -> BridgeError + '_ {
    move |e| BridgeError::Zenoh(format!("{what}: {e}"))
}

/// Open a peer session with these endpoints.
pub fn open_session(o: &ZenohOptions) -> Result<zenoh::Session, BridgeError> {
    let mut c = zenoh::Config::default();
    let json = |v: &[String]| serde_json::to_string(v).expect("strings serialise");
    let listen: Vec<String> =
        if o.listen.is_empty() && o.connect.is_empty() { vec![DEFAULT_LISTEN.into()] } else { o.listen.clone() };
    let set = |c: &mut zenoh::Config, k: &str, v: &str| {
        c.insert_json5(k, v).map_err(|e| BridgeError::Zenoh(format!("config {k} = {v}: {e}")))
    };
    set(&mut c, "mode", "\"peer\"")?;
    set(&mut c, "listen/endpoints", &json(&listen))?;
    set(&mut c, "connect/endpoints", &json(&o.connect))?;
    set(&mut c, "scouting/multicast/enabled", if o.multicast { "true" } else { "false" })?;
    zenoh::open(c).wait().map_err(zerr("opening the session"))
}

/// The Zenoh publisher of a run.
pub struct ZenohSink {
    session: Option<zenoh::Session>,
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
            s.close().wait().map_err(zerr("closing the session"))?;
        }
        Ok(())
    }
}
