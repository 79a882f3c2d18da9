//! [`Simulation`]: a scene run from start to end time, with the history of energies and results
//! and the summary the command line prints.

use crate::integrator::{Model, StepError};
use crate::observe::{ResultValue, Tracker};
use crate::quasi_static::Mode;
use crate::scene::{Scene, SceneError};
use serde::Serialize;
use std::ops::ControlFlow;
use std::time::Instant;
use thiserror::Error;

/// Why a run stopped early.
#[derive(Debug, Error)]
pub enum RunError {
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error(transparent)]
    Step(#[from] StepError),
    #[error("stopped after solver.max_steps = {0} steps before reaching solver.end_time")]
    MaxSteps(u64),
    #[error("stopped by the caller at t = {time:e} s, step {step}")]
    Stopped { time: f64, step: u64 },
}

/// One row of the time history.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HistoryRow {
    pub step: u64,
    /// \[s\]
    pub time: f64,
    /// \[s\]
    pub dt: f64,
    /// \[J/m\]
    pub kinetic: f64,
    /// \[J/m\]
    pub internal: f64,
    /// \[J/m\]
    pub external: f64,
    /// \[J/m\]
    pub damping: f64,
    pub kinetic_to_internal: f64,
    /// Instantaneous value of every result, in scene order.
    pub results: Vec<f64>,
}

/// The summary of a finished run (the CLI's `--json` object).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub scene: String,
    pub results: Vec<ResultValue>,
    pub wall_time_s: f64,
    pub steps: u64,
    pub nodes: usize,
    pub material_points: usize,
    /// Newton's totals in the quasi-static mode; `None` in the dynamic mode.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub newton: Option<crate::quasi_static::NewtonTotals>,
}

/// The end time of quasi-static increment `k` (1-based) of `n` equal increments of time up to
/// `end` \[s\]: `end k / n`, exactly `end` for the last. A co-simulation master that steps at
/// these times reproduces the scene run to round-off (at `k (end / n)` instead, an ulp
/// of the time moves a plastic answer by about 1e-9 relative).
pub fn increment_end(end: f64, n: u32, k: u64) -> f64 {
    if k >= n as u64 {
        end
    } else {
        end * k as f64 / n as f64
    }
}

/// A scene being run.
#[derive(Debug, Clone)]
pub struct Simulation {
    pub scene: Scene,
    pub model: Model,
    pub trackers: Vec<Tracker>,
    pub history: Vec<HistoryRow>,
    wall: f64,
}

impl Simulation {
    /// Build the model of a scene.
    pub fn new(scene: Scene) -> Result<Self, RunError> {
        let model = scene.build()?;
        let trackers = scene.result.iter().map(|r| Tracker::new(r.clone(), &model)).collect();
        let mut s = Self { scene, model, trackers, history: Vec::new(), wall: 0.0 };
        s.record();
        Ok(s)
    }

    fn record(&mut self) {
        let m = &self.model;
        let e = &m.energies;
        self.history.push(HistoryRow {
            step: m.step,
            time: m.time,
            dt: m.last.dt,
            kinetic: e.kinetic,
            internal: e.internal,
            external: e.external,
            damping: e.damping,
            kinetic_to_internal: e.kinetic_to_internal(),
            results: self.trackers.iter().map(|t| t.current(m)).collect(),
        });
    }

    /// Run to `solver.end_time`, calling `progress(model)` after every step.
    pub fn run(&mut self, mut progress: impl FnMut(&Model)) -> Result<Summary, RunError> {
        self.run_while(|m| {
            progress(m);
            ControlFlow::Continue(())
        })
    }

    /// Run to `solver.end_time`, calling `progress(model)` after every step; `Break` stops the run
    /// after that step ([`RunError::Stopped`]: the model and its history are whole, the summary is
    /// that of the stop, [`summary`](Self::summary)).
    pub fn run_while(&mut self, mut progress: impl FnMut(&Model) -> ControlFlow<()>) -> Result<Summary, RunError> {
        let start = Instant::now();
        let end = self.scene.solver.end_time;
        let every = self.scene.output.history_every;
        // Quasi-static: `solver.increments` equal increments of time; every one is recorded (a
        // cut increment counts once: the model's step counts increments, not attempts).
        let quasi_static = self.scene.solver.mode == Mode::QuasiStatic;
        let n_inc = self.scene.solver.increments.max(1);
        let result = loop {
            if self.model.time >= end * (1.0 - 1e-12) {
                break Ok(());
            }
            if self.model.step >= self.scene.solver.max_steps {
                break Err(RunError::MaxSteps(self.scene.solver.max_steps));
            }
            if quasi_static {
                let k = ((self.model.time / end * n_inc as f64).round() as u64 + 1).min(n_inc as u64);
                let t1 = increment_end(end, n_inc, k);
                if let Err(e) = self.model.advance_quasi_static(t1, |_, _| {}) {
                    break Err(e.into());
                }
            } else {
                let dt_stable = self.model.stable_dt();
                let dt = self.scene.solver.dt.unwrap_or(dt_stable).min(end - self.model.time);
                if let Err(e) = self.model.step_dt(dt) {
                    break Err(e.into());
                }
            }
            let last = self.model.time >= end * (1.0 - 1e-12);
            for t in &mut self.trackers {
                t.observe(&self.model, last);
            }
            if last || quasi_static || (every > 0 && self.model.step.is_multiple_of(every)) {
                self.record();
            }
            if progress(&self.model).is_break() {
                break Err(RunError::Stopped { time: self.model.time, step: self.model.step });
            }
        };
        self.wall += start.elapsed().as_secs_f64();
        result?;
        Ok(self.summary())
    }

    /// The summary now.
    pub fn summary(&self) -> Summary {
        Summary {
            scene: self.scene.name.clone(),
            results: self.trackers.iter().map(|t| t.result()).collect(),
            wall_time_s: self.wall,
            steps: self.model.step,
            nodes: self.model.nodes.x.len(),
            material_points: self.model.points.x.len(),
            newton: (self.scene.solver.mode == Mode::QuasiStatic).then_some(self.model.qs_totals),
        }
    }
}
