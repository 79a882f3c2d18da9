//! The co-simulation face of a run: a scene driven in lockstep by an outside program.
//!
//! A [`CoSim`] wraps a [`Model`] built from a [`Scene`]. The outside program sets named inputs
//! ([`CoSim::set_input`]), advances to a communication time ([`CoSim::advance`]), reads named
//! outputs ([`CoSim::output`]) and copies fields out ([`CoSim::copy_field`]); it may save and
//! restore the whole state ([`CoSim::save_state`], [`CoSim::restore_state`]) and start over
//! ([`CoSim::reset`]).
//!
//! # The footing
//! The footing is the scene's first `[[prescribed]]` entry, which must act on component `y`
//! ([`Footing`]); its `control` says which input drives it. In co-simulation its time law is
//! replaced by the externally driven input:
//!
//! * `control = "displacement"` (default): input `footing.settlement` \[m, positive down\] is the
//!   settlement the footing reaches at the end of the next [`CoSim::advance`].
//! * `control = "load"`: input `footing.load` \[N/m, whole footing, positive down\] is the load on
//!   the rigid footing at the end of the next advance; the footing moves as one rigid body under it
//!   ([`crate::boundary::RigidLoad`]). A load above the soil's capacity makes it sink without bound.
//! * a `[footing]` ([`crate::rigid_footing`]) has three degrees of freedom, each driven by its
//!   own input as its control says: `footing.settlement` \[m, positive down\] or `footing.load`
//!   \[N/m, positive down\]; `footing.horizontal` \[m, along +x\] or `footing.horizontal_load`
//!   \[N/m\]; `footing.rotation` \[rad, counter-clockwise\] or `footing.moment` \[N m/m\]. Its
//!   outputs add `footing.horizontal_reaction` (H), `footing.moment_reaction` (M),
//!   `footing.horizontal_displacement` and `footing.rotation_angle`, and
//!   [`CoSim::footing_tangent`] is its 3x3 tangent (quasi-static mode). A load input needs the
//!   quasi-static mode. A `[[prescribed]]` footing refuses the horizontal and rotation inputs, and
//!   reads 0 for H, M, u and theta.
//! * the input holds until set again; its value at the start is the scene law at `t = 0` (0 for
//!   every law but `constant`). Setting the input of the other control is an error.
//! * across an advance from `t0` to `t1` the input is interpolated linearly between its value at
//!   `t0` and the new one, and imposed at the end of every substep.
//! * a settlement is imposed as a [`TimeLaw::Constant`] law whose amplitude is updated before every
//!   substep. The prescribed nodal velocity and acceleration are therefore 0 (the positions, hence
//!   strains and stresses, are exact): the kinetic energy leaves out the footing nodes and the
//!   reaction leaves out their inertia `m_a a_a` (for the strip footing with u = 0.04 (t/4)^2 that
//!   is about 1e-5 of the reaction). A run driven by the scene's own law (the CLI) imposes the same
//!   positions only where the substep ends coincide and the law is linear between communication
//!   points; elsewhere the difference is the interpolation error of the input.
//!
//! # Substeps
//! An advance never takes a step longer than the stable step (or `solver.dt` where the scene fixes
//! one): with `n = ceil(remaining / dt_stable)` it takes `remaining / n`, recomputing the stable
//! step before every substep as the body deforms, and lands exactly on the target time.
//!
//! Results do not depend on the number of threads: the parallel loops of the solver reduce in a
//! fixed order. Two [`CoSim`]s share nothing but rayon's global thread pool.

use crate::boundary::TimeLaw;
pub use crate::footing::Footing;
use crate::integrator::{Model, StepError};
use crate::quasi_static::Mode;
use crate::scene::{Control, Scene, SceneError};
use std::path::Path;
use thiserror::Error;

/// Input names accepted by [`CoSim::set_input`]: per degree of freedom of the footing
/// (settlement, horizontal, rotation) its displacement and its load.
pub const INPUTS: &[&str] = &[
    "footing.settlement",
    "footing.load",
    "footing.horizontal",
    "footing.horizontal_load",
    "footing.rotation",
    "footing.moment",
];

/// The displacement and the load input of each degree of freedom `(w, u, theta)`.
pub const DOF_INPUTS: [[&str; 2]; 3] = [
    ["footing.settlement", "footing.load"],
    ["footing.horizontal", "footing.horizontal_load"],
    ["footing.rotation", "footing.moment"],
];

/// The degree of freedom and control of an input name.
fn input_dof(name: &str) -> Option<(usize, Control)> {
    DOF_INPUTS.iter().enumerate().find_map(|(i, pair)| {
        if pair[0] == name {
            Some((i, Control::Displacement))
        } else if pair[1] == name {
            Some((i, Control::Load))
        } else {
            None
        }
    })
}

/// Output names accepted by [`CoSim::output`].
pub const OUTPUTS: &[&str] = &[
    "footing.reaction",
    "footing.displacement",
    "soil.max_plastic_strain",
    "solver.substeps",
    "solver.stable_dt",
    "solver.kinetic_to_internal",
    "solver.iterations",
    "solver.residual",
    "footing.stiffness",
    "footing.horizontal_reaction",
    "footing.moment_reaction",
    "footing.horizontal_displacement",
    "footing.rotation_angle",
];

/// A 3x3 matrix over the footing's degrees of freedom `(w, u, theta)` or loads `(V, H, M)`,
/// row-major.
pub type Matrix3x3 = [[f64; 3]; 3];

/// Field names accepted by [`CoSim::field_len`] and [`CoSim::copy_field`].
pub const FIELDS: &[&str] = &["points.position", "points.pressure", "points.plastic_strain", "nodes.position"];

/// Why a co-simulation call failed.
#[derive(Debug, Error)]
pub enum CoSimError {
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error(transparent)]
    Step(#[from] StepError),
    #[error("the scene has no footing: {0}")]
    Footing(String),
    #[error("unknown input `{name}` (known: {})", INPUTS.join(", "))]
    UnknownInput { name: String },
    #[error("unknown output `{name}` (known: {})", OUTPUTS.join(", "))]
    UnknownOutput { name: String },
    #[error("unknown field `{name}` (known: {})", FIELDS.join(", "))]
    UnknownField { name: String },
    #[error("{name} = {value}: must be finite")]
    NonFinite { name: String, value: f64 },
    #[error("cannot advance to t = {target:e} s: the run is at t = {time:e} s and time does not go backwards")]
    TimeBackwards { time: f64, target: f64 },
    #[error(
        "input `{name}` drives a {wanted}-controlled footing, and this scene's footing is {control}-controlled \
         (prescribed.0.control = \"{control}\"): set {other}, or choose prescribed.0.control = \"{wanted}\""
    )]
    WrongControl { name: String, wanted: &'static str, control: &'static str, other: &'static str },
    #[error("input `{name}` drives a degree of freedom this scene's footing does not have: {why}")]
    NoSuchDof { name: String, why: &'static str },
    #[error("field `{name}` has {needed} values; the buffer holds {got}")]
    BufferTooShort { name: String, needed: usize, got: usize },
    #[error("stopped after solver.max_steps = {0} steps")]
    MaxSteps(u64),
    #[error("the state belongs to another model ({what}: {got}, this model: {expected})")]
    StateMismatch { what: &'static str, got: usize, expected: usize },
    #[error("an earlier step failed ({0}); restore a saved state or reset before advancing")]
    Failed(String),
    #[error("state image refused: {0}")]
    Image(#[from] crate::image::ImageError),
}

/// One communication step of [`CoSim::run_scene_law`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawStep {
    /// End of the step \[s\].
    pub time: f64,
    /// The input set for the step (the scene law at `time`): settlement \[m\] or load \[N/m\],
    /// positive down, as the footing's control says.
    pub input: f64,
    /// `footing.displacement` \[m, positive down\].
    pub settlement: f64,
    /// `footing.reaction` \[N/m, whole footing\].
    pub reaction: f64,
    /// Substeps of the step.
    pub substeps: u64,
}

/// A whole co-simulation state: the model and the driver's memory. Restoring it gives the same
/// numbers to the last bit.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct CoSimState {
    model: Model,
    /// The driving inputs of `(w, u, theta)` (displacement or load, as each component's control
    /// says; positive down for the vertical one) now, and as set for the next advance.
    input_now: [f64; 3],
    input_next: [f64; 3],
    substeps: u64,
    failed: Option<String>,
}

impl CoSimState {
    /// Time of the state \[s\].
    pub fn time(&self) -> f64 {
        self.model.time
    }
}

/// A scene run in lockstep with an outside program.
#[derive(Debug, Clone)]
pub struct CoSim {
    scene: Scene,
    /// [`crate::image::fingerprint`] of `scene`: the images this co-simulation accepts.
    fingerprint: u64,
    footing: Footing,
    /// What the master should know about the scene (a footing too narrow for its mesh).
    warnings: Vec<String>,
    initial: Box<CoSimState>,
    state: CoSimState,
}

impl CoSim {
    /// Build the co-simulation of a scene.
    pub fn new(scene: Scene) -> Result<Self, CoSimError> {
        if scene.footing.is_some() {
            return Self::with_rigid_footing(scene);
        }
        let Some(p) = scene.prescribed.first() else {
            return Err(CoSimError::Footing("the footing is the first [[prescribed]] entry and there is none".into()));
        };
        // Initial input: the scene law at t = 0, held from then on.
        let s0 = p.law.eval(0.0, p.duration).0;
        let mut driven = scene.clone();
        let (u_start, f_start) = (p.displacement * s0, p.load * s0);
        let d = &mut driven.prescribed[0];
        d.law = TimeLaw::Constant;
        d.displacement = u_start;
        d.load = f_start;
        let model = driven.build()?;
        let mut model = model;
        let footing = Footing::of(&scene, &model).map_err(CoSimError::Footing)?;
        if footing.control == Control::Displacement && !footing.rigid {
            model.tangent_of = Some(footing.index);
        }
        let u0 = match footing.control {
            Control::Displacement => -u_start,
            Control::Load => footing.whole_load(f_start),
        };
        let u0 = [u0, 0.0, 0.0];
        Ok(Self::from_parts(scene, model, footing, u0))
    }

    /// The co-simulation of a scene with a `[footing]` ([`crate::rigid_footing`]): every component
    /// is driven by its input, held from its law's value at `t = 0`.
    fn with_rigid_footing(scene: Scene) -> Result<Self, CoSimError> {
        let mut model = scene.build()?;
        let footing = Footing::of(&scene, &model).map_err(CoSimError::Footing)?;
        let rf = model.footing.as_mut().expect("a [footing] builds a rigid footing");
        let mut u0 = [0.0; 3];
        for (i, d) in rf.drives.iter_mut().enumerate() {
            u0[i] = d.at(0.0).0;
            d.law = TimeLaw::Constant;
            d.amplitude = u0[i];
        }
        Ok(Self::from_parts(scene, model, footing, u0))
    }

    /// The co-simulation of a built model whose footing holds the inputs `u0`.
    fn from_parts(scene: Scene, model: Model, footing: Footing, u0: [f64; 3]) -> Self {
        let state = CoSimState { model, input_now: u0, input_next: u0, substeps: 0, failed: None };
        let fingerprint = crate::image::fingerprint(&scene);
        let warnings = footing.coverage_warning(&scene, &state.model).into_iter().collect();
        Self { scene, fingerprint, footing, warnings, initial: Box::new(state.clone()), state }
    }

    /// Parse a scene from TOML text with `KEY=VALUE` overrides (as `otm run --set`) and build it.
    pub fn from_toml_with(text: &str, sets: &[(String, String)]) -> Result<Self, CoSimError> {
        Self::new(Scene::from_toml_with(text, sets)?)
    }

    /// Read a scene file with `KEY=VALUE` overrides and build it.
    pub fn from_file_with(path: &Path, sets: &[(String, String)]) -> Result<Self, CoSimError> {
        Self::new(Scene::from_file_with(path, sets)?)
    }

    /// The scene as given (with its own footing law, which the co-simulation does not use).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The model now.
    pub fn model(&self) -> &Model {
        &self.state.model
    }

    /// Time \[s\].
    pub fn time(&self) -> f64 {
        self.state.model.time
    }

    /// Warnings about the scene found when it was built, for the master to show: a footing that
    /// covers fewer than three nodes ([`Footing::coverage_warning`]). Empty when all is well.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The footing: its control, nodes and halves.
    pub fn footing(&self) -> &Footing {
        &self.footing
    }

    /// Set an input for the next [`advance`](Self::advance): `footing.settlement` \[m, positive
    /// down\] for a displacement-controlled footing, `footing.load` \[N/m, whole footing,
    /// positive down\] for a load-controlled one.
    pub fn set_input(&mut self, name: &str, value: f64) -> Result<(), CoSimError> {
        let Some((dof, wanted)) = input_dof(name) else {
            return Err(CoSimError::UnknownInput { name: name.into() });
        };
        if !value.is_finite() {
            return Err(CoSimError::NonFinite { name: name.into(), value });
        }
        let control =
            match &self.state.model.footing {
                Some(f) if self.footing.rigid => {
                    if dof == 1 && !f.rough {
                        return Err(CoSimError::NoSuchDof {
                            name: name.into(),
                            why: "a smooth base (footing.base = \"smooth\") has no horizontal degree of freedom",
                        });
                    }
                    f.drives[dof].control
                }
                _ if dof > 0 => return Err(CoSimError::NoSuchDof {
                    name: name.into(),
                    why:
                        "the footing of prescribed.0 has only its vertical degree of freedom; a [footing] table gives \
                          it three (examples/scenes/footing_vhm.toml)",
                }),
                _ => self.footing.control,
            };
        if wanted != control {
            let label = |c: Control| if c == Control::Load { "load" } else { "displacement" };
            let other = DOF_INPUTS[dof][if control == Control::Load { 1 } else { 0 }];
            return Err(CoSimError::WrongControl {
                name: name.into(),
                wanted: label(wanted),
                control: label(control),
                other,
            });
        }
        self.state.input_next[dof] = value;
        Ok(())
    }

    /// Impose the inputs `u` on the model's footing (constant laws, updated before every substep
    /// or increment).
    fn impose(f: &Footing, m: &mut Model, u: [f64; 3]) {
        if f.rigid {
            let rf = m.footing.as_mut().expect("a rigid footing");
            for (d, &v) in rf.drives.iter_mut().zip(&u) {
                d.law = TimeLaw::Constant;
                d.amplitude = v;
            }
            return;
        }
        match f.control {
            Control::Displacement => {
                let p = &mut m.prescribed[f.index];
                p.law = TimeLaw::Constant;
                p.amplitude = -u[0]; // settlement positive down, the footing moves along -y
            }
            Control::Load => {
                let r = &mut m.rigid[f.index];
                r.law = TimeLaw::Constant;
                r.force = f.modelled_force(u[0]);
            }
        }
    }

    /// Advance to `t_target` \[s\], sub-cycling the stable step, with the input (settlement or
    /// load) interpolated linearly from its value now to the one set. `t_target` equal to the time now does nothing.
    /// After a step error the state is that of the failed step: further advances are refused until
    /// [`restore_state`](Self::restore_state) or [`reset`](Self::reset).
    pub fn advance(&mut self, t_target: f64) -> Result<(), CoSimError> {
        if !t_target.is_finite() {
            return Err(CoSimError::NonFinite { name: "t_target".into(), value: t_target });
        }
        if let Some(e) = &self.state.failed {
            return Err(CoSimError::Failed(e.clone()));
        }
        let t0 = self.state.model.time;
        if t_target < t0 {
            return Err(CoSimError::TimeBackwards { time: t0, target: t_target });
        }
        self.state.substeps = 0;
        if t_target == t0 {
            return Ok(());
        }
        let (u0, u1) = (self.state.input_now, self.state.input_next);
        let span = t_target - t0;
        if self.scene.solver.mode == Mode::QuasiStatic {
            // One increment to the input at t_target, cut where Newton needs it (the input is then
            // interpolated linearly over the advance, as the substeps of the dynamic mode see it).
            let f = self.footing.clone();
            let st = &mut self.state;
            let set = |m: &mut Model, t: f64| {
                // At the end of the advance, the input itself (not u0 + (u1 - u0) * 1, which can
                // differ in the last bit): a master's curve then equals the scene law's.
                let mut u = u1;
                if t < t_target {
                    for i in 0..3 {
                        u[i] = u0[i] + (u1[i] - u0[i]) * ((t - t0) / span);
                    }
                }
                Self::impose(&f, m, u);
            };
            match st.model.advance_quasi_static(t_target, set) {
                Ok(rep) => {
                    st.substeps = rep.sub_increments as u64;
                    st.model.time = t_target;
                    st.input_now = u1;
                    return Ok(());
                }
                Err(e) => {
                    st.failed = Some(e.to_string());
                    return Err(e.into());
                }
            }
        }
        let max_steps = self.scene.solver.max_steps;
        let dt_fixed = self.scene.solver.dt;
        let f = &self.footing;
        let st = &mut self.state;
        while st.model.time < t_target {
            if st.model.step >= max_steps {
                return Err(CoSimError::MaxSteps(max_steps));
            }
            let dt_max = dt_fixed.unwrap_or_else(|| st.model.stable_dt());
            let remaining = t_target - st.model.time;
            let n = (remaining / dt_max).ceil().max(1.0);
            let (dt, t_end) =
                if n <= 1.0 { (remaining, t_target) } else { (remaining / n, st.model.time + remaining / n) };
            let mut u = [0.0; 3];
            for i in 0..3 {
                u[i] = u0[i] + (u1[i] - u0[i]) * ((t_end - t0) / span);
            }
            Self::impose(f, &mut st.model, u);
            if let Err(e) = st.model.step_dt(dt) {
                st.failed = Some(e.to_string());
                return Err(e.into());
            }
            st.substeps += 1;
            if n <= 1.0 {
                st.model.time = t_target;
            }
        }
        st.input_now = u1;
        Ok(())
    }

    /// The driving input the scene's own law gives at time `t` \[s\]: the settlement \[m,
    /// positive down\] `-displacement * s(t)` of a displacement-controlled footing, or the load on
    /// the whole footing \[N/m, positive down\] of a load-controlled one (the vertical component of
    /// a `[footing]`: see [`law_inputs`](Self::law_inputs)).
    pub fn law_input(&self, t: f64) -> f64 {
        self.law_inputs(t)[0]
    }

    /// The inputs of `(w, u, theta)` the scene's own laws give at time `t` \[s\], each the
    /// displacement or the load as its control says (0 for the components a `[[prescribed]]`
    /// footing does not have).
    pub fn law_inputs(&self, t: f64) -> [f64; 3] {
        if let Some(spec) = self.scene.footing.as_ref().filter(|_| self.footing.rigid) {
            return spec.drives(self.scene.solver.end_time).map(|d| d.at(t).0);
        }
        let p = &self.scene.prescribed[0];
        let s = p.law.eval(t, p.duration).0;
        let u = match self.footing.control {
            Control::Displacement => -(p.displacement * s),
            Control::Load => self.footing.whole_load(p.load * s),
        };
        [u, 0.0, 0.0]
    }

    /// The input names of the footing's degrees of freedom that the co-simulation drives, with
    /// their component: the vertical one of a `[[prescribed]]` footing; every active one of a
    /// `[footing]`.
    pub fn input_names(&self) -> Vec<(usize, &'static str)> {
        match &self.state.model.footing {
            Some(f) if self.footing.rigid => f
                .active()
                .map(|i| (i, DOF_INPUTS[i][if f.drives[i].control == Control::Load { 1 } else { 0 }]))
                .collect(),
            _ => vec![(0, self.footing.control.input_name())],
        }
    }

    /// Drive the footing by the scene's own law through this interface, as an outside program
    /// does (the C and C++ examples, an FMU master, `otm run --cosim-step`): at `t_k = k h` for
    /// `k = 1, 2, ...` up to `solver.end_time` (the step that reaches it, to round-off, ends there exactly), set the input to
    /// [`law_input`](Self::law_input)`(t_k)` and advance to `t_k`; `each` sees the co-simulation
    /// and the step after every one. A client that does the same gets the same numbers to the last
    /// bit; against the scene run of [`crate::run::Simulation`] (the stable step along the law) the
    /// difference is the time discretisation.
    pub fn run_scene_law(&mut self, h: f64, mut each: impl FnMut(&CoSim, &LawStep)) -> Result<(), CoSimError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(CoSimError::NonFinite { name: "communication step (must be finite and > 0)".into(), value: h });
        }
        let end = self.scene.solver.end_time;
        let names = self.input_names();
        let mut k = 1u64;
        while self.time() < end {
            let t = if k as f64 * h >= end * (1.0 - 1e-12) { end } else { k as f64 * h };
            let inputs = self.law_inputs(t);
            for &(i, name) in &names {
                self.set_input(name, inputs[i])?;
            }
            let u = inputs[0];
            self.advance(t)?;
            let step = LawStep {
                time: self.time(),
                input: u,
                settlement: self.output("footing.displacement")?,
                reaction: self.output("footing.reaction")?,
                substeps: self.state.substeps,
            };
            each(self, &step);
            k += 1;
        }
        Ok(())
    }

    /// A named output now (see [`OUTPUTS`]):
    /// `footing.reaction` \[N/m, whole footing, positive when the soil pushes the footing up\],
    /// `footing.displacement` \[m, positive down, mean over the footing nodes\],
    /// `soil.max_plastic_strain` \[1\], `solver.substeps` (substeps of the last advance),
    /// `solver.stable_dt` \[s, the stable step now\], `solver.kinetic_to_internal` \[1\].
    pub fn output(&self, name: &str) -> Result<f64, CoSimError> {
        let m = &self.state.model;
        Ok(match name {
            "footing.reaction" => self.footing.reaction(m),
            "footing.displacement" => self.footing.settlement(m),
            "soil.max_plastic_strain" => m.points.hist.iter().map(|h| h.eps_p).fold(0.0, f64::max),
            "solver.substeps" => self.state.substeps as f64,
            "solver.stable_dt" => m.stable_dt(),
            "solver.kinetic_to_internal" => m.energies.kinetic_to_internal(),
            "solver.iterations" => m.qs.iterations as f64,
            "solver.residual" => m.qs.residual,
            "footing.stiffness" => self.footing_stiffness(),
            "footing.horizontal_reaction" => self.rigid_values(m.footing_loads(), 1),
            "footing.moment_reaction" => self.rigid_values(m.footing_loads(), 2),
            "footing.horizontal_displacement" => self.rigid_values(m.footing_displacements(), 1),
            "footing.rotation_angle" => self.rigid_values(m.footing_displacements(), 2),
            _ => return Err(CoSimError::UnknownOutput { name: name.into() }),
        })
    }

    /// Component `i` of `v` for a `[footing]`; 0 for a `[[prescribed]]` footing, which only
    /// settles (smooth, and symmetric in a half model: no horizontal load, no moment).
    fn rigid_values(&self, v: [f64; 3], i: usize) -> f64 {
        if self.footing.rigid {
            v[i]
        } else {
            0.0
        }
    }

    /// The footing's tangent `d(V, H, M) / d(w, u, theta)` of the last quasi-static advance
    /// \[N/m per m, N/m per rad, N m/m per m, N m/m per rad\] (rows: the loads; columns: the
    /// displacements), from the converged tangent condensed on the footing's degrees of freedom
    /// ([`crate::rigid_footing`]). A `[[prescribed]]` footing has only `dV/dw`
    /// ([`footing_stiffness`](Self::footing_stiffness)); its other entries, every entry in dynamic
    /// mode (the explicit solver has no tangent) and before the first advance are NaN.
    pub fn footing_tangent(&self) -> [[f64; 3]; 3] {
        let mut out = [[f64::NAN; 3]; 3];
        if self.scene.solver.mode != Mode::QuasiStatic {
            return out;
        }
        match &self.state.model.footing {
            Some(f) if self.footing.rigid => f.tangent,
            _ => {
                out[0][0] = self.footing_stiffness();
                out
            }
        }
    }

    /// The derivatives of the footing's loads and displacements with respect to its driving
    /// inputs, from [`footing_tangent`](Self::footing_tangent): `(dQ/dx, dq/dx)` with `x_j` the
    /// input of component `j` (its displacement `q_j` under displacement control, its load `Q_j`
    /// under load control; `Q = (V, H, M)`, `q = (w, u, theta)`). With `D` the displacement- and `L`
    /// the load-controlled components, `dq_L = K_LL^-1 (dQ_L - K_LD dq_D)` and `dQ = K dq`.
    /// Entries of components the footing does not have are 0. `None` where there is no tangent
    /// (dynamic mode, before the first advance) or `K_LL` is singular.
    pub fn footing_sensitivities(&self) -> Option<(Matrix3x3, Matrix3x3)> {
        let k = self.footing_tangent();
        let (active, controls): (Vec<usize>, [Control; 3]) = match &self.state.model.footing {
            Some(f) if self.footing.rigid => (f.active().collect(), f.drives.map(|d| d.control)),
            _ => (vec![0], [self.footing.control, Control::Displacement, Control::Displacement]),
        };
        if !active.iter().all(|&i| active.iter().all(|&j| k[i][j].is_finite())) {
            return None;
        }
        let loaded: Vec<usize> = active.iter().copied().filter(|&i| controls[i] == Control::Load).collect();
        let mut dq = [[0.0; 3]; 3];
        for &j in &active {
            if controls[j] == Control::Displacement {
                dq[j][j] = 1.0;
            }
            if loaded.is_empty() {
                continue;
            }
            // The loaded displacements' response to input j.
            let rhs: Vec<f64> = loaded
                .iter()
                .map(|&i| match controls[j] {
                    Control::Load => (i == j) as u8 as f64,
                    Control::Displacement => -k[i][j],
                })
                .collect();
            let d = crate::rigid_footing::solve_loaded(&k, &loaded, &rhs)?;
            for (&i, d) in loaded.iter().zip(d) {
                dq[i][j] = d;
            }
        }
        let mut dload = [[0.0; 3]; 3];
        for &i in &active {
            for &j in &active {
                dload[i][j] = active.iter().map(|&m| k[i][m] * dq[m][j]).sum();
            }
        }
        Some((dload, dq))
    }

    /// `d footing.reaction / d footing.displacement` \[N/m per m, whole footing\] of the last
    /// quasi-static advance, from the converged tangent (a rigid base: the secant of the last
    /// advance); NaN in dynamic mode (the explicit solver has no tangent) and before the first
    /// advance.
    pub fn footing_stiffness(&self) -> f64 {
        let m = &self.state.model;
        if self.scene.solver.mode != Mode::QuasiStatic {
            return f64::NAN;
        }
        if self.footing.rigid {
            return m.footing.as_ref().map_or(f64::NAN, |f| f.tangent[0][0]);
        }
        let k = match self.footing.control {
            Control::Displacement => m.qs.stiffness,
            Control::Load if self.footing.index == 0 => m.qs.rigid_stiffness,
            Control::Load => f64::NAN,
        };
        self.footing.halves * k
    }

    /// Number of values of a field (see [`FIELDS`]): positions are interleaved x, y.
    pub fn field_len(&self, name: &str) -> Result<usize, CoSimError> {
        let m = &self.state.model;
        Ok(match name {
            "points.position" => 2 * m.points.x.len(),
            "points.pressure" | "points.plastic_strain" => m.points.x.len(),
            "nodes.position" => 2 * m.nodes.x.len(),
            _ => return Err(CoSimError::UnknownField { name: name.into() }),
        })
    }

    /// Copy a field into the start of `buf` and return the number of values written:
    /// `points.position` \[m, x0 y0 x1 y1 ...\], `points.pressure` \[Pa, positive in compression\],
    /// `points.plastic_strain` \[1, 0 for an elastic soil\], `nodes.position` \[m, interleaved\].
    pub fn copy_field(&self, name: &str, buf: &mut [f64]) -> Result<usize, CoSimError> {
        let needed = self.field_len(name)?;
        if buf.len() < needed {
            return Err(CoSimError::BufferTooShort { name: name.into(), needed, got: buf.len() });
        }
        let m = &self.state.model;
        let out = &mut buf[..needed];
        match name {
            "points.position" | "nodes.position" => {
                let x = if name == "points.position" { &m.points.x } else { &m.nodes.x };
                for (o, p) in out.chunks_exact_mut(2).zip(x) {
                    o[0] = p.x;
                    o[1] = p.y;
                }
            }
            "points.pressure" => {
                for (o, s) in out.iter_mut().zip(&m.points.stress) {
                    *o = -s.trace() / 3.0;
                }
            }
            _ => {
                if m.points.hist.is_empty() {
                    out.fill(0.0);
                } else {
                    for (o, h) in out.iter_mut().zip(&m.points.hist) {
                        *o = h.eps_p;
                    }
                }
            }
        }
        Ok(needed)
    }

    /// A copy of the whole state (model, settlement now and pending input, substep count).
    pub fn save_state(&self) -> CoSimState {
        self.state.clone()
    }

    /// Go back to a saved state of this co-simulation (or of one built from the same scene).
    pub fn restore_state(&mut self, state: &CoSimState) -> Result<(), CoSimError> {
        self.check_state(state)?;
        self.state = state.clone();
        Ok(())
    }

    /// Whether `state` has this model's sizes.
    fn check_state(&self, state: &CoSimState) -> Result<(), CoSimError> {
        let (m, s) = (&self.state.model, &state.model);
        for (what, got, expected) in [
            ("nodes", s.nodes.x.len(), m.nodes.x.len()),
            ("material points", s.points.x.len(), m.points.x.len()),
            ("prescribed motions", s.prescribed.len(), m.prescribed.len()),
            ("rigid footings", s.rigid.len(), m.rigid.len()),
        ] {
            if got != expected {
                return Err(CoSimError::StateMismatch { what, got, expected });
            }
        }
        Ok(())
    }

    /// [`crate::image::fingerprint`] of the scene: the images this co-simulation accepts.
    pub fn fingerprint(&self) -> u64 {
        self.fingerprint
    }

    /// The byte image of `state` ([`crate::image`]): a compact, versioned, checksummed copy that
    /// [`restore_image`](Self::restore_image) of a co-simulation of the same scene reads back.
    pub fn image_of(&self, state: &CoSimState) -> Vec<u8> {
        crate::image::encode(state, self.fingerprint)
    }

    /// The byte image of the state now.
    pub fn state_image(&self) -> Vec<u8> {
        self.image_of(&self.state)
    }

    /// The state in an image of this scene: refused, with the reason, if the image is truncated,
    /// corrupted, of another format version, or of another scene or resolution.
    pub fn decode_image(&self, bytes: &[u8]) -> Result<CoSimState, CoSimError> {
        let state = crate::image::decode(bytes, self.fingerprint)?;
        self.check_state(&state)?;
        Ok(state)
    }

    /// Go back to the state in an image ([`decode_image`](Self::decode_image)). Its cost does not
    /// depend on the simulated time, and the run continues from it to the last bit.
    pub fn restore_image(&mut self, bytes: &[u8]) -> Result<(), CoSimError> {
        self.state = self.decode_image(bytes)?;
        Ok(())
    }

    /// Back to the state right after construction.
    pub fn reset(&mut self) {
        self.state = (*self.initial).clone();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn footing(end: f64) -> CoSim {
        let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/scenes/footing_vm.toml"))
            .expect("footing_vm scene");
        let sets = [("mesh.divisions".to_string(), "6".to_string()), ("solver.end_time".to_string(), end.to_string())];
        CoSim::from_toml_with(&text, &sets).expect("footing builds")
    }

    #[test]
    fn a_footing_too_narrow_for_its_mesh_is_named() {
        // footing_vm: a 5 m wide half model, footing half-width 1 m. At 6 divisions the spacing is
        // 0.83 m: two footing nodes; at 10, three.
        let c = footing(1.0);
        let w = c.warnings().join(" ");
        assert!(w.contains("covers only 2 nodes") && w.contains("at (0.0000, 0.0000) m"), "{w}");
        assert!(w.contains("mesh.divisions >= 10 gives it at least 3 nodes"), "{w}");
        let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/scenes/footing_vm.toml"))
            .unwrap();
        let ok = CoSim::from_toml_with(&text, &[("mesh.divisions".into(), "10".into())]).unwrap();
        assert!(ok.warnings().is_empty(), "{:?}", ok.warnings());
        // A footing that covers no node is refused, by name.
        let e = CoSim::from_toml_with(
            &text,
            &[("mesh.divisions".into(), "10".into()), ("prescribed.0.region.x".into(), "[0.1, 0.2]".into())],
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("prescribed.0.region") && e.contains("selects no node"), "{e}");
    }

    #[test]
    fn names_and_values_are_checked() {
        let mut c = footing(1.0);
        assert!(matches!(c.set_input("footing.nope", 1.0), Err(CoSimError::UnknownInput { .. })));
        assert!(matches!(c.set_input("footing.settlement", f64::NAN), Err(CoSimError::NonFinite { .. })));
        assert!(matches!(c.set_input("footing.load", 1.0), Err(CoSimError::WrongControl { .. })));
        assert!(matches!(c.output("nope"), Err(CoSimError::UnknownOutput { .. })));
        assert!(matches!(c.field_len("nope"), Err(CoSimError::UnknownField { .. })));
        let n = c.field_len("points.position").unwrap();
        assert!(matches!(
            c.copy_field("points.position", &mut vec![0.0; n - 1]),
            Err(CoSimError::BufferTooShort { .. })
        ));
        c.advance(1e-3).unwrap();
        assert!(matches!(c.advance(5e-4), Err(CoSimError::TimeBackwards { .. })));
        assert_eq!(c.footing().halves, 2.0);
    }

    #[test]
    fn advance_lands_on_the_target_and_imposes_the_settlement() {
        let mut c = footing(1.0);
        let dt = c.output("solver.stable_dt").unwrap();
        c.set_input("footing.settlement", 1e-4).unwrap();
        c.advance(10.5 * dt).unwrap();
        assert_eq!(c.time(), 10.5 * dt);
        assert!(c.output("solver.substeps").unwrap() >= 11.0);
        assert!((c.output("footing.displacement").unwrap() - 1e-4).abs() < 1e-15);
        assert!(c.output("footing.reaction").unwrap() > 0.0, "pushing down, the soil pushes back");
    }

    #[test]
    fn save_restore_and_reset_are_bit_exact() {
        let mut c = footing(1.0);
        let dt = c.output("solver.stable_dt").unwrap();
        c.set_input("footing.settlement", 1e-4).unwrap();
        c.advance(5.0 * dt).unwrap();
        let s = c.save_state();
        let run = |c: &mut CoSim| {
            c.set_input("footing.settlement", 3e-4).unwrap();
            c.advance(12.0 * dt).unwrap();
            OUTPUTS.iter().map(|n| c.output(n).unwrap().to_bits()).collect::<Vec<_>>()
        };
        let a = run(&mut c);
        c.restore_state(&s).unwrap();
        assert_eq!(run(&mut c), a);
        c.reset();
        assert_eq!(c.time(), 0.0);
        c.set_input("footing.settlement", 1e-4).unwrap();
        c.advance(5.0 * dt).unwrap();
        assert_eq!(run(&mut c), a);
    }

    #[test]
    fn the_scene_law_through_the_interface_lands_on_every_communication_point() {
        let mut c = footing(0.2);
        let mut steps = Vec::new();
        c.run_scene_law(0.05, |_, s| steps.push(*s)).unwrap();
        assert_eq!(steps.len(), 4);
        assert_eq!(steps.last().unwrap().time, 0.2);
        for s in &steps {
            // footing_vm: u = 0.04 (t/4)^2, reached exactly at the end of every step.
            assert_eq!(s.input, 0.04 * ((s.time / 4.0) * (s.time / 4.0)));
            assert!((s.settlement - s.input).abs() < 1e-15);
            assert!(s.substeps >= 1);
        }
        assert!(c.run_scene_law(f64::NAN, |_, _| {}).is_err());
    }
}
