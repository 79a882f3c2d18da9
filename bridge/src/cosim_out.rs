//! [`CoSimOutputs`]: the outputs of a co-simulation ([`CoSim`]) that another program steps (the
//! FMU, the C library), published after each of its advances.
//!
//! A sample is published when the outputs open (the initial state) and after every successful
//! advance; its `time` is the caller's (the FMU adds its start time), `settlement` and
//! `reaction` are the co-simulation's `footing.displacement` and `footing.reaction` outputs (the
//! values the caller reads). Fields go with the first sample, the last, and each sample for which
//! `fields_every` solver steps have passed since the previous fields. [`end`](CoSimOutputs::end)
//! marks the end of the run: when the latest sample was not the last, it publishes that state
//! again with `"last": true` (subscribers wait for it).

use crate::frame::{Fields, Sample};
use crate::outputs::{OutputConfig, Outputs};
use crate::BridgeError;
use otm_core::cosim::CoSim;

/// The open outputs of a co-simulation.
pub struct CoSimOutputs {
    out: Outputs,
    fields_every: u64,
    /// Solver step of the last fields published.
    fields_step: Option<u64>,
    latest: Option<Sample>,
    /// Whether the first output error was handed out.
    reported: bool,
}

impl CoSimOutputs {
    /// Open the outputs of `cfg` for `cosim` (None when `cfg` names none) and publish the initial
    /// state at time `time`.
    pub fn open(cfg: &OutputConfig, cosim: &CoSim, time: f64) -> Result<Option<Self>, BridgeError> {
        if cfg.is_empty() {
            return Ok(None);
        }
        let out = Outputs::open(cfg, cosim.scene(), cosim.model())?;
        let mut o = Self { out, fields_every: cfg.fields_every, fields_step: None, latest: None, reported: false };
        if let Some(e) = o.publish(cosim, time, false) {
            return Err(BridgeError::Other(e));
        }
        Ok(Some(o))
    }

    /// The names of the open outputs.
    pub fn names(&self) -> Vec<&'static str> {
        self.out.names()
    }

    fn fields_due(&self, step: u64, last: bool) -> bool {
        match self.fields_step {
            None => true,
            Some(s) if s == step => false,
            Some(s) => last || (self.fields_every > 0 && step / self.fields_every > s / self.fields_every),
        }
    }

    /// Publish the state of `cosim` at time `time` (`last`: the end of the run). Returns the
    /// first error of an output (that output is then closed, the others go on), once.
    pub fn publish(&mut self, cosim: &CoSim, time: f64, last: bool) -> Option<String> {
        let value = |n: &str| cosim.output(n).unwrap_or(f64::NAN);
        let m = cosim.model();
        let sample = Sample {
            time,
            step: m.step,
            settlement: value("footing.displacement"),
            reaction: value("footing.reaction"),
            last,
        };
        let fields = self.fields_due(m.step, last).then(|| {
            let mut f = Fields::of(m);
            f.time = time;
            f
        });
        if fields.is_some() {
            self.fields_step = Some(m.step);
        }
        self.out.publish(&sample, fields.as_ref());
        self.latest = Some(sample);
        self.error_once()
    }

    fn error_once(&mut self) -> Option<String> {
        let e = self.out.first_error()?;
        if self.reported {
            return None;
        }
        self.reported = true;
        Some(format!("an output failed and is closed (the others go on): {e}"))
    }

    /// Whether the latest sample was marked last.
    pub fn ended(&self) -> bool {
        self.latest.is_some_and(|s| s.last)
    }

    /// End the run: publish the latest state again with `"last": true` unless it was the last.
    pub fn end(&mut self) -> Option<String> {
        let s = self.latest.filter(|s| !s.last)?;
        let s = Sample { last: true, ..s };
        self.out.publish(&s, None);
        self.latest = Some(s);
        self.error_once()
    }

    /// End the run and finish every output (files flushed and closed, sessions closed).
    pub fn finish(mut self) -> Result<(), BridgeError> {
        self.end();
        self.out.finish()
    }
}

/// Stop the threads that outlive the outputs (Zenoh's static runtimes, see
/// [`crate::zenoh_out::stop_runtimes`]) once no Zenoh session of this library is open; how many
/// runtimes were stopped. A no-op in a build without Zenoh.
pub fn stop_threads() -> Result<usize, BridgeError> {
    #[cfg(feature = "zenoh")]
    return crate::zenoh_out::stop_runtimes();
    #[cfg(not(feature = "zenoh"))]
    Ok(0)
}
