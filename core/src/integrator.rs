//! The explicit OTM step: Newmark central difference (eq. 16, Algorithm 2 of the paper).
//!
//! [`Model::step`] reads like Algorithm 2:
//! 1. explicit Newmark predictor (gamma = 1/2) on the nodes, prescribed motion imposed directly;
//! 2. material points move through `N_a(x_p^k)`;
//! 3. incremental deformation gradient from `grad N_a(x_p^k)`, `F_{k+1} = dF F_k`;
//! 4. F-bar over the patches (eq. 11-13), where enabled;
//! 5. stretches: eigenvalues of `C` relative to the last remap;
//! 6. remapping where a stretch passed the tolerance (new neighbours, `beta` shrinks), and the
//!    LME functions recomputed at `x_p^{k+1}` for every point that is due (every
//!    [`Settings::lme_every`] steps, and at every step for a remapped point or one whose step's
//!    `|dF - I|` passes [`LME_DRIFT`] / `lme_every`; the others push their gradients forward with
//!    the step's `dF`);
//! 7. density `rho = M / V` and the lumped nodal mass `m_a = sum_p m_p N_a(x_p)`;
//! 8. constitutive update;
//! 9. internal and external forces, accelerations `a = M^-1 (f_ext - f_int)` (with optional
//!    mass-proportional damping for quasi-static problems);
//! 10. Newmark corrector.
//!
//! The stable step follows from the p-wave speed and the current cell size of every point, with a
//! safety factor, recomputed every step as the body deforms. A step that produces an inverted
//! volume, a non-finite value or an energy imbalance stops with a [`StepError`] that says where
//! and when.

use crate::boundary::{PrescribedMotion, RigidLoad, Traction};
#[cfg(feature = "contact")]
use crate::contact::{Contact, NodeView};
use crate::discretization::Mesh;
use crate::fbar::{self, Kinematics};
use crate::incidence::{sum_over_points, Incidence};
use crate::lme::{self, LmeError, LmeParams, LmePath};
use crate::material::{Material, MaterialError, MaterialModel, PlasticHistory, UpdateInput};
use crate::neighbors::{support_radius, CellGrid};
use crate::quasi_static::{IncrementReport, Mode, Newton};
use crate::rigid_footing::RigidFooting;
use crate::{Mat3, Vec2};
use rayon::prelude::*;
use thiserror::Error;

/// Smallest number of material points a rayon task takes: below a few hundred points the
/// scheduling costs more than the work.
const MIN_CHUNK: usize = 256;

/// Solver settings; every field documents its unit and default.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Settings {
    /// Locality `gamma*` of the LME functions, `beta = gamma* / h^2` (eq. 6). Default 1.8.
    pub gamma: f64,
    /// The support is cut where `exp(-beta r^2)` falls below this. Default 1e-6.
    pub support_tolerance: f64,
    /// Newton / Nelder-Mead parameters of the LME evaluation.
    pub lme: LmeParams,
    /// F-bar over patches (eq. 11-13). Default on.
    pub fbar: bool,
    /// Remapping (Algorithm 2 step 6). Default on.
    pub remap: bool,
    /// The LME functions of every point are evaluated afresh every `lme_every` explicit steps
    /// (Algorithm 2 step 6 does it every step; 1 is the paper's scheme). In between, a point keeps
    /// its functions `N_a` and pushes its gradients forward with the step's in-plane increment,
    /// `grad N_a <- dF^-T grad N_a`, exact for an affine motion of its support (the gradients stay
    /// first-order consistent, `sum_a x_a (x) grad N_a = I`). A point that is remapped, a point
    /// whose step's `|dF - I|` times `lme_every` passes [`LME_DRIFT`] (the impact face of the
    /// Taylor bar), and every point after a quasi-static increment get fresh functions at once.
    ///
    /// Why 2: each refresh moves the functions by the difference between the pushed and the fresh
    /// ones (LME is not affine-covariant), a small kick repeated every `lme_every` steps, i.e. a
    /// forcing of per-step phase `2 pi / lme_every`. Central differences carry a mode of
    /// frequency `omega` with the per-step phase `2 asin(omega dt / 2)`, so the kicks resonate
    /// with modes at `omega dt = 2 sin(pi / lme_every)`: 2 for `lme_every = 2`, the stability
    /// limit itself, above every mode of a stable step; 1.73 for 3, i.e. 1.08 `omega_max` at the
    /// default cfl 0.8, just above the top of the spectrum; 1.41 for 4, 0.88 `omega_max`,
    /// inside it. Measured on the elastic compression_block (40%, its min J homogeneous at
    /// 0.7269): at 16 divisions 0.72699 / 0.72706 / 0.7206 for 2 / 3 / 4 against 0.72698 for 1; at
    /// 8 divisions 0.72695 for 2 and 0.72379 for 3 against 0.72693 (the force -0.016% and -0.13%
    /// of the closed form against -0.008%). Three is 1.36x on the step at 1e5 points where two is
    /// 1.17x (one thread), but it excites the top modes near resonance; two is the default.
    ///
    /// Measured against 1 (2026-12-25, one run each, 2 cores), `lme_every = 3`: footing_vm,
    /// footing_dp, footing_dp_body (32 divisions), footing_circular, footing_soft_clay,
    /// rubber_block and the axisymmetric cylinder move by at most 0.01% in every reading with a
    /// reference (footing_vm_large's 200 mm load by 0.07%, the Taylor bar's radius by 0.003%;
    /// maxima over the points, such as the Taylor bar's plastic strain, by up to 0.8%). With 2:
    /// see `core/tests/lme_every.rs` and the README. Default [`LME_EVERY`].
    pub lme_every: u32,
    /// Remap a point when a principal stretch relative to the last remap leaves
    /// `[1 - tol, 1 + tol]`. Default 0.2.
    pub remap_tolerance: f64,
    /// The locality `beta` of a remapped point. Default [`RemapBeta::Reach`].
    pub remap_beta: RemapBeta,
    /// Safety factor on the stable step of [`Model::stable_dt`]. Runs blew up at 2.0 and were stable
    /// at 1.4 on the vibrating bar, Cook's membrane and the footing. Default 0.8.
    pub cfl: f64,
    /// How `omega_max` of the stable step is found: the Gershgorin bound (default) or the power
    /// iteration estimate of [`crate::stable_step`].
    pub stable_step: StableStep,
    /// A fixed time step \[s\] instead of the stable one (for studies; the solver warns nobody).
    pub dt_fixed: Option<f64>,
    /// Mass-proportional damping coefficient alpha \[1/s\]: `a -= alpha v`. Default 0.
    pub damping: f64,
    /// Gravity \[m/s^2\]. Default 0.
    pub gravity: Vec2,
    /// Stop when `|E_kin + W_int + W_damp - W_ext - W_contact - E_kin0|` exceeds this fraction of
    /// the largest of those energies. Default 0.25.
    pub energy_tolerance: f64,
    /// Stop when the stable step falls below this fraction of the stable step at the start
    /// (a collapsing step means a collapsing cell: extreme distortion or a spurious mode).
    /// Default 1e-3.
    pub dt_collapse: f64,
    /// Coefficient `eps_s` of the cell stabilisation (not in the paper; 0 turns it off): every
    /// background cell ties its vertices to the affine map of its own material point,
    /// `d_a = x_a - x_p - F_p (X_a - X_p)`, with a stiffness `eps_s G A_c / h_c^2` (G the shear
    /// modulus, A_c the cell area, h_c its shortest edge), reacted on the point's LME neighbours so
    /// that momentum is conserved. Points at cell centres see nodal patterns that are smooth at
    /// the scale of the support; zig-zags of the nodes are nearly invisible to them and cost
    /// almost no energy, and with F-bar or perfect plasticity (no volumetric or deviatoric
    /// stiffness left) loads grow them until a cell collapses. The penalty vanishes for affine
    /// nodal motion, so its effect on smooth solutions falls as h^2; it stiffens plastic
    /// mechanisms (G stays elastic), so plastic scenes leave it off. Default 0 (the paper's scheme).
    pub stabilization: f64,
    /// Coefficient `beta_v` of the volumetric stabilisation of F-bar (not in the paper; 0 turns it
    /// off, and it acts only with F-bar on): every point carries, beside the stress of its
    /// projected `Fbar`, the stored energy `V0 beta_v G / 2 (ln(J / J*))^2` of the difference between
    /// its own volume ratio `J = det F` and its patch's `J*` ([`fbar::point_jacobians`]), i.e. the
    /// Cauchy pressure `beta_v G ln(J / J*) / J` on its volume (G the shear modulus). F-bar leaves
    /// that difference free: with the isochoric part of every point kept, points of one patch may
    /// swell and shrink against each other at no cost, and under large plastic shear (the footing's
    /// corner) such a mode grows until nodes cross (J from 0.85 to 1.15 within one pair under the
    /// footing's corner at u = 55 mm, 40 divisions). The penalty scales with G, not with the bulk
    /// modulus (compare Puso and Solberg 2006, who blend a small fraction of the unaveraged
    /// stress), so elastic bodies near nu = 1/2 do not lock. Under perfect plasticity, where no
    /// deviatoric stiffness is left to compare it with, it does: measured on footing_vm (rough
    /// footing, 40 divisions, to u = 0.2 m) `beta_v = 0.1` reads 1.064 P at u = 10 mm against
    /// 1.028 P without, although it removes the load jump at the corner (largest step-to-step
    /// change after the knee 0.04% of P against 0.30%). The plastic flow of an F-bar pair uses
    /// that freedom cumulatively, so the penalty grows with the flow: at `beta_v = 0.003` (20
    /// divisions, rigid base) the plateau is gone, 1.034 P at 10 mm rising to 1.066 P at 40 mm.
    /// On the elastic rubber block at 16 divisions it changes the punch force by 0.07%, and at 32
    /// it brings it from -14.5% to -5.9% of the 16-division force (beta_v = 0.1; 0.3 gives -8.2%).
    /// Where the flow is homogeneous the pair needs no such freedom: the axisymmetric J2 cylinder
    /// (`compression_cylinder`, 40%) goes from radius +1.27%, force -1.20% to +0.15%, -0.16% with
    /// `beta_v = 0.1`. Hence off by default: an opt-in for studies. (The figures above were
    /// measured before 2026-12-24, when the penalty's share of the patch pressure was still missing
    /// from its forces, [`fbar::force_stress`]. With it, rubber_block at 50%, 16 divisions: with
    /// `beta_v = 0.1` the force rises smoothly to 92.5 N/m at t = 1.84 s, chatters to 2.2 s and ends
    /// at 67.6 N/m, min J 0.32; with 0.5 it chatters from 1.30 s and ends at 46.9 N/m.) Default
    /// [`VOLUMETRIC_STABILIZATION`] (0).
    pub volumetric_stabilization: f64,
    /// Axisymmetric kinematics (x = r, y = z): hoop stretch `F33 = r / R`, volumes and masses of
    /// the ring `2 pi r A`, the hoop stress term `sigma_thetatheta N_a / r` in the radial internal
    /// force, F-bar with the 3D exponent 1/3 (eq. 13). Default false (plane strain).
    pub axisymmetric: bool,
    /// Explicit dynamics (default) or load increments driven to equilibrium
    /// ([`crate::quasi_static`]).
    pub mode: Mode,
    /// Newton settings of the quasi-static mode.
    pub newton: Newton,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            gamma: 1.8,
            support_tolerance: 1e-6,
            lme: LmeParams::default(),
            fbar: true,
            remap: true,
            lme_every: LME_EVERY,
            remap_tolerance: 0.2,
            remap_beta: RemapBeta::Reach,
            cfl: 0.8,
            stable_step: StableStep::Gershgorin,
            dt_fixed: None,
            damping: 0.0,
            gravity: Vec2::zeros(),
            energy_tolerance: 0.25,
            dt_collapse: 1e-3,
            stabilization: 0.0,
            volumetric_stabilization: VOLUMETRIC_STABILIZATION,
            axisymmetric: false,
            mode: Mode::Dynamic,
            newton: Newton::default(),
        }
    }
}

/// How the stable step finds `omega_max^2 = lambda_max(M^-1 K)` ([`Settings::stable_step`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StableStep {
    /// Gershgorin's bound on the scalar wave stiffness, every step (conservative). Default.
    #[default]
    Gershgorin,
    /// A power-iteration estimate of the elastic `lambda_max`, refreshed every few steps and
    /// tracked by the bound in between ([`crate::stable_step`]): 1.5 to 1.7x fewer steps on the
    /// footings and the Taylor bar. Not the default: kinematic contact between two bodies is
    /// sensitive to the step (footing_dp_body's peak +4.2% against +2.7% at 32 divisions, the
    /// energy balance of its contact test 5.9% against 5%), and Cook's membrane was tuned to
    /// `cfl = 1.0` of the bound (with the estimate it gains 1.1x and needs cfl <= 0.8).
    Power,
}

/// Default of [`Settings::lme_every`].
pub const LME_EVERY: u32 = 2;

/// A point's LME functions are evaluated afresh at every step, whatever [`Settings::lme_every`]
/// says, while its step's `|dF - I|` (Frobenius) times `lme_every` passes this.
pub const LME_DRIFT: f64 = 1e-3;

/// Default of [`Settings::volumetric_stabilization`].
pub const VOLUMETRIC_STABILIZATION: f64 = 0.0;

/// How a remap sets the locality `beta` of the point's new LME functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RemapBeta {
    /// `beta` kept, and lowered only as far as needed for the support to reach the vertices of
    /// the point's cell as they are now (10% margin), so the point stays inside the hull of its
    /// neighbours (`beta_{k+1} <= beta_k`), but never below [`REACH_FLOOR`] times the point's
    /// first `beta` (a vertex beyond that has left the material). The neighbour list is renewed.
    /// (Setting `beta` from
    /// the current spacing by eq. 6 instead makes it grow where the nodes crowd, and the LME
    /// Newton then fails under the rubber block's punch.)
    #[default]
    Reach,
    /// The paper's step 6.1.1, `beta_{k+1} < beta_k`: `beta` divided by the largest eigenvalue of
    /// `C` since the last remap. It only ever widens the support, also where the nodes crowd
    /// (compression): measured on the rubber block (16 divisions, 452 remaps), it halves the
    /// punch force (15.4 against 29.4 N/m without remapping) and roughens the pressure
    /// (checkerboard 0.94 against 0.24).
    Stretch,
}

/// Why a step stopped. Every variant names the step and the time.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum StepError {
    #[error("step {step} (t = {time:.6e} s): inverted or degenerate volume at material point {point} (det F = {det_f:.3e}) at ({x:.4e}, {y:.4e}) m; time step {dt:.3e} s, stable estimate {dt_stable:.3e} s")]
    InvertedVolume { step: u64, time: f64, point: usize, det_f: f64, x: f64, y: f64, dt: f64, dt_stable: f64 },
    #[error("step {step} (t = {time:.6e} s): non-finite {what} at index {index}; time step {dt:.3e} s, stable estimate {dt_stable:.3e} s")]
    NonFinite { step: u64, time: f64, what: &'static str, index: usize, dt: f64, dt_stable: f64 },
    #[error("step {step} (t = {time:.6e} s): energy balance violated (imbalance {imbalance:.3e} J/m against {scale:.3e} J/m): the solution is blowing up; time step {dt:.3e} s, stable estimate {dt_stable:.3e} s")]
    EnergyGrowth { step: u64, time: f64, imbalance: f64, scale: f64, dt: f64, dt_stable: f64 },
    #[error("step {step} (t = {time:.6e} s): material point {point}: {source}")]
    Lme { step: u64, time: f64, point: usize, source: LmeError },
    #[error("step {step} (t = {time:.6e} s): material point {point}: {source}")]
    Material { step: u64, time: f64, point: usize, source: MaterialError },
    #[error("step {step} (t = {time:.6e} s): the stable time step collapsed to {dt_stable:.3e} s from {dt_initial:.3e} s at the start: a cell is collapsing (extreme distortion or a spurious mode)")]
    StepCollapse { step: u64, time: f64, dt_stable: f64, dt_initial: f64 },
    #[error("invalid time step {dt:e} s: must be finite and > 0")]
    InvalidTimeStep { dt: f64 },
    #[error("quasi-static increment {step} to t = {time:.6e} s: no equilibrium found ({reason}; residual {residual:.3e} after {iterations} iterations, and {cuts} halvings of the increment did not help); the last equilibrium is at t = {last_time:.6e} s ({hint})")]
    NoEquilibrium {
        step: u64,
        time: f64,
        last_time: f64,
        iterations: u32,
        residual: f64,
        cuts: u32,
        reason: String,
        /// What the stop most likely means, by how the increment was driven.
        hint: &'static str,
    },
    #[error("mesh: {0}")]
    Mesh(String),
}

/// Nodal state, struct-of-arrays.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Nodes {
    /// Reference positions \[m\].
    pub x0: Vec<Vec2>,
    /// Current positions \[m\].
    pub x: Vec<Vec2>,
    /// Velocities \[m/s\].
    pub v: Vec<Vec2>,
    /// Accelerations \[m/s^2\].
    pub a: Vec<Vec2>,
    /// Lumped mass \[kg/m\].
    pub mass: Vec<f64>,
    /// Internal forces \[N/m\].
    pub f_int: Vec<Vec2>,
    /// External forces (tractions, gravity) \[N/m\].
    pub f_ext: Vec<Vec2>,
    /// Force the supports apply to the body on prescribed components, `m a + f_int - f_ext` \[N/m\].
    pub reaction: Vec<Vec2>,
    /// Displacement increment of the last step \[m\].
    pub du: Vec<Vec2>,
    /// Body of every node; points see only nodes of their own body.
    pub body: Vec<u16>,
    /// Prescribed components.
    pub prescribed: Vec<[bool; 2]>,
    /// Components that belong to a load-controlled rigid footing ([`RigidLoad`]).
    pub loaded: Vec<[bool; 2]>,
}

/// Material point state, struct-of-arrays.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Points {
    /// Reference positions \[m\].
    pub x0: Vec<Vec2>,
    /// Current positions \[m\].
    pub x: Vec<Vec2>,
    /// Reference volume (area per unit thickness) \[m^3/m\].
    pub vol0: Vec<f64>,
    /// Current volume `J V0` \[m^3/m\].
    pub vol: Vec<f64>,
    /// Mass (constant) \[kg/m\].
    pub mass: Vec<f64>,
    /// Deformation gradient (not projected).
    pub f: Vec<Mat3>,
    /// Deformation gradient at the last remap.
    pub f_remap: Vec<Mat3>,
    /// Cauchy stress \[Pa\].
    pub stress: Vec<Mat3>,
    /// F-bar patch.
    pub patch: Vec<u32>,
    /// Background cell that holds the point ([`crate::discretization::Quadrature`]).
    pub cell: Vec<u32>,
    /// Index into [`Model::materials`].
    pub material: Vec<u16>,
    /// Body.
    pub body: Vec<u16>,
    /// LME data.
    pub shape: crate::supports::Supports,
    /// Plastic history; empty when no material of the scene has one.
    pub hist: Vec<PlasticHistory>,
    /// Nodal spacing at the reference configuration \[m\].
    pub h0: Vec<f64>,
    /// Number of remaps of each point.
    pub remaps: Vec<u32>,
}

/// Energies per unit thickness \[J/m\], accumulated over the run.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Energies {
    /// Kinetic energy now.
    pub kinetic: f64,
    /// Kinetic energy at the start.
    pub kinetic0: f64,
    /// Work of the internal forces (stored plus dissipated).
    pub internal: f64,
    /// Work of external forces and of the supports on prescribed components.
    pub external: f64,
    /// Energy taken out by the damping.
    pub damping: f64,
    /// Work of the contact forces (walls and bodies in contact, [`crate::contact`]); 0 without contact.
    pub contact: f64,
}

impl Energies {
    /// `E_kin + W_int + W_damp - W_ext - E_kin0`, zero for an exact integration.
    pub fn imbalance(&self) -> f64 {
        self.kinetic + self.internal + self.damping - self.external - self.contact - self.kinetic0
    }
    /// Kinetic over internal energy: small for a quasi-static result.
    pub fn kinetic_to_internal(&self) -> f64 {
        if self.internal.abs() > 0.0 {
            self.kinetic / self.internal.abs()
        } else if self.kinetic > 0.0 {
            f64::INFINITY
        } else {
            0.0
        }
    }
}

/// What one step did.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepReport {
    /// Time step taken \[s\].
    pub dt: f64,
    /// Stable step estimate at the start of the step \[s\].
    pub dt_stable: f64,
    /// Points remapped in this step.
    pub remapped: usize,
    /// LME evaluations that needed the Nelder-Mead fallback.
    pub nelder_mead: usize,
}

/// The discrete model: nodes, material points, materials, loads, settings and the clock.
///
/// Serde writes the whole evolving state (the byte image of [`crate::image`]); the fields marked
/// `skip` are caches and scratch that the next step rebuilds before it reads them.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Model {
    pub nodes: Nodes,
    pub points: Points,
    /// The background mesh (topology for the cell sizes and neighbour statistics).
    pub mesh: Mesh,
    pub materials: Vec<MaterialModel>,
    pub prescribed: Vec<PrescribedMotion>,
    /// Load-controlled rigid footings (see [`RigidLoad`]).
    pub rigid: Vec<RigidLoad>,
    /// The rigid footing with three degrees of freedom of a scene's `[footing]` table
    /// ([`crate::rigid_footing`]); `None` without one.
    pub footing: Option<RigidFooting>,
    pub tractions: Vec<Traction>,
    pub settings: Settings,
    /// Time \[s\].
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    pub energies: Energies,
    /// Report of the last step.
    pub last: StepReport,
    /// Stable step at the start \[s\].
    pub dt_initial: f64,
    /// Contact (walls, bodies in contact); `None` for a scene with neither: no contact work at all.
    #[cfg(feature = "contact")]
    pub contact: Option<Contact>,
    kinematics: Kinematics,
    grid: CellGrid,
    jbar: Vec<f64>,
    /// Current volume of every patch (left by `fbar::patch_jacobians`).
    vpatch: Vec<f64>,
    /// Per-point F-bar Jacobian (see `fbar::point_jacobians`).
    jpt: Vec<f64>,
    /// Plastic volume ratio `det F^p` of every point (1 without history), and per-patch scratch.
    jp: Vec<f64>,
    jp_patch: Vec<f64>,
    /// Pressure of every patch in the forces ([`fbar::patch_pressures`]) \[Pa\].
    #[serde(skip)]
    patch_p: Vec<f64>,
    /// The points of every patch ([`fbar::PatchPoints`]), built at the first use.
    #[serde(skip)]
    patch_points: fbar::PatchPoints,
    jac: Vec<f64>,
    /// Every point's in-plane `dF - I` of the last step, which pushes its LME gradients forward
    /// between fresh evaluations ([`Settings::lme_every`]); `dg_stale` where it does not hold the
    /// last step's (at the start, after a quasi-static increment): then every point is evaluated.
    /// Both are in a model's image, so that a restored model takes the same steps.
    point_dg: Vec<nalgebra::Matrix2<f64>>,
    dg_stale: bool,
    remap_flag: Vec<bool>,
    v_pred: Vec<Vec2>,
    f_int_prev: Vec<Vec2>,
    f_ext_prev: Vec<Vec2>,
    reaction_prev: Vec<Vec2>,
    m_prev: Vec<f64>,
    /// Gershgorin row sums per node (scratch of the stable step).
    row_sum: Vec<f64>,
    /// Per-point scratch of the LME update ([`Model::shape_functions`]).
    #[serde(skip)]
    lme_results: Vec<Option<Result<lme::LmeReport, lme::LmeError>>>,
    /// Which points' supports hold each node, for the deterministic parallel gathers of
    /// [`Model::assemble`] and the stable step; rebuilt where a support changes.
    #[serde(skip)]
    pub(crate) incidence: crate::incidence::Incidence,
    /// Counts the steps (or increments) in which a support changed: the incidence and the
    /// quasi-static mode's tangent pattern are kept while it stays.
    pub(crate) supports_generation: u64,
    /// The support generation the incidence was built at (None: not built).
    #[serde(skip)]
    incidence_generation: Option<u64>,
    /// Per-point scratch of [`Model::assemble`]: `[v sigma_xx, v sigma_xy, v sigma_yx,
    /// v sigma_yy, hoop force, Gershgorin weight, mass, 1/r]`.
    #[serde(skip)]
    point_terms: Vec<[f64; 8]>,
    /// Per-node sums of [`Model::assemble`] and the per-thread buffers that build them.
    #[serde(skip)]
    node_sums: Vec<NodeSums>,
    #[serde(skip)]
    sum_buffers: Vec<Vec<NodeSums>>,
    /// Stable step for the next step \[s\].
    dt_stable: f64,
    /// The node whose Gershgorin row sets the stable step (see [`Model::stable_dt_limit`]).
    dt_limit_node: usize,
    /// The power-iteration estimate of the stable step ([`StableStep::Power`]).
    power: crate::stable_step::PowerEstimate,
    /// `G A_c / h_c^2` of every cell \[N/m^2\] for the stabilisation.
    stab_k: Vec<f64>,
    /// Force of the rigid bases on every node (see [`crate::boundary::RigidBase`]) \[N/m\];
    /// empty without a base.
    base_f: Vec<Vec2>,
    /// What the last quasi-static advance did (default before the first).
    pub qs: IncrementReport,
    /// What the quasi-static mode did since the start.
    pub qs_totals: crate::quasi_static::NewtonTotals,
    /// Length of the last converged quasi-static increment \[s\] (0 before the first): the
    /// secant predictor of the next one scales `nodes.du` by it.
    pub(crate) qs_last_dt: f64,
    /// The prescribed motion whose `dR/du` the quasi-static mode reports
    /// ([`IncrementReport::stiffness`]); `None` (default): none. A co-simulation sets its footing.
    pub tangent_of: Option<usize>,
    /// The quasi-static mode's symbolic factorisation, kept while the tangent's pattern holds.
    #[serde(skip)]
    pub(crate) qs_symbolic: Option<crate::quasi_static::SymbolicCache>,
}

/// What [`Model::assemble`] sums per node: internal force, gravity, lumped mass, Gershgorin row.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct NodeSums {
    f: Vec2,
    fe: Vec2,
    m: f64,
    r: f64,
}

/// The increment of a material point's displacement gradient and position from the nodal
/// increments `du` through its LME functions (Algorithm 2 steps 2-3): `(sum_a du_a (x) grad N_a,
/// sum_a N_a du_a)`.
pub(crate) fn point_increment(s: crate::supports::ShapeRef<'_>, du: &[Vec2]) -> (nalgebra::Matrix2<f64>, Vec2) {
    let mut dx = Vec2::zeros();
    let mut g = nalgebra::Matrix2::<f64>::zeros();
    for ((&a, &n), gr) in s.ids.iter().zip(s.n).zip(s.grad) {
        let d = du[a as usize];
        dx += d * n;
        g += d * gr.transpose();
    }
    (g, dx)
}

/// Whether a principal stretch of `f` relative to the last remap `f_remap` has left
/// `[1 - tol, 1 + tol]` (Algorithm 2 step 5; `tol` infinite: never).
pub(crate) fn stretched(f: &Mat3, f_remap: &Mat3, tol: f64) -> bool {
    if !tol.is_finite() {
        return false;
    }
    // F and F_remap are block diagonal (the in-plane block and F33: plane strain and
    // axisymmetry), so the in-plane block of F F_remap^-1 is that of F times the inverse of
    // F_remap's: a 2x2 inverse instead of the 3x3 one.
    let Some(inv) = f_remap.fixed_view::<2, 2>(0, 0).into_owned().try_inverse() else { return false };
    let r2 = f.fixed_view::<2, 2>(0, 0) * inv;
    let c = r2.transpose() * r2;
    // Closed-form eigenvalues of the symmetric 2x2 C, `m +- r`.
    let (m, q) = (0.5 * (c[(0, 0)] + c[(1, 1)]), 0.5 * (c[(0, 0)] - c[(1, 1)]));
    let rr = q * q + c[(0, 1)] * c[(0, 1)];
    // Most points are well inside: both eigenvalues within `[(1 - tol)^2, (1 + tol)^2]` by a
    // margin far above the rounding of the test below, decided without its three square roots
    // (the same answer).
    let (lo, hi) = ((1.0 - tol).max(0.0).powi(2), (1.0 + tol).powi(2));
    let d = (hi - m).min(m - lo) - 1e-12 * (1.0 + hi);
    if d > 0.0 && rr < d * d {
        return false;
    }
    let r = rr.sqrt();
    [m + r, m - r].iter().any(|&l| (l.max(0.0).sqrt() - 1.0).abs() > tol)
}

/// Nodal spacing of a cell for `beta = gamma / h^2`: the shortest edge \[m\]. On stretched cells
/// (Cook's panel: 6 mm by 2 mm at the loaded edge) a mean spacing makes the support span many
/// nodes in the fine direction, and the LME functions then smooth a zig-zag of the boundary nodes
/// away: a near-zero-energy mode that the edge load excites.
fn cell_spacing(x: &[Vec2], idx: &[u32]) -> f64 {
    let n = idx.len();
    (0..n).map(|i| (x[idx[(i + 1) % n] as usize] - x[idx[i] as usize]).norm()).fold(f64::INFINITY, f64::min)
}

/// `beta = gamma / h^2` (eq. 6) for a point at `xp` in the cell `idx` with vertices at `x`, `h` the
/// cell's [`cell_spacing`], capped so that the support always reaches the cell's own vertices
/// (with 10% margin): the point then lies inside the hull of its neighbours.
fn cell_beta(x: &[Vec2], idx: &[u32], xp: Vec2, gamma: f64, support_tolerance: f64) -> f64 {
    let h = cell_spacing(x, idx);
    (gamma / (h * h)).min(reach_beta(x, idx, xp, support_tolerance))
}

/// The lowest `beta` that `RemapBeta::Reach` gives a point, as a fraction of its `beta` at the
/// start: its support may grow to twice its first radius to follow the vertices of its cell. A
/// vertex further away has left the material (a surface node of the Taylor bar's rim flung 5.7 mm
/// from the nearest point): reaching it would keep a trace of mass and force on it through the
/// tail of the LME weights, and the tail pushes a far node ever further (its acceleration grows
/// with the distance). Where the point then falls outside its neighbours' hull, the LME widening
/// retry lowers `beta` further.
pub const REACH_FLOOR: f64 = 0.25;

/// The largest `beta` whose support reaches every vertex of the cell `idx` from `xp` (10% margin).
fn reach_beta(x: &[Vec2], idx: &[u32], xp: Vec2, support_tolerance: f64) -> f64 {
    let reach = idx.iter().map(|&a| (x[a as usize] - xp).norm()).fold(0.0, f64::max) * 1.1;
    -support_tolerance.ln() / (reach * reach)
}

impl Model {
    /// Build a model of one or more bodies from a mesh. `cell_material[c]` and `cell_body[c]` give
    /// the material index and body of every cell; `density[m]` the density of material `m`
    /// \[kg/m^3\]. Nodes take the body of the cells around them; material points sit in the cells
    /// as the mesh's [`crate::discretization::Quadrature`] lays them out.
    pub fn new(
        mesh: Mesh,
        materials: Vec<MaterialModel>,
        density: &[f64],
        cell_material: Vec<u16>,
        cell_body: Vec<u16>,
        settings: Settings,
    ) -> Result<Self, StepError> {
        let nn = mesh.vertices.len();
        let layout = mesh.points().map_err(StepError::Mesh)?;
        let np = layout.len();
        let mut nodes = Nodes {
            x0: mesh.vertices.clone(),
            x: mesh.vertices.clone(),
            v: vec![Vec2::zeros(); nn],
            a: vec![Vec2::zeros(); nn],
            mass: vec![0.0; nn],
            f_int: vec![Vec2::zeros(); nn],
            f_ext: vec![Vec2::zeros(); nn],
            reaction: vec![Vec2::zeros(); nn],
            du: vec![Vec2::zeros(); nn],
            body: vec![0; nn],
            prescribed: vec![[false; 2]; nn],
            loaded: vec![[false; 2]; nn],
        };
        for (c, cell) in mesh.cells.iter().enumerate() {
            for &a in cell {
                nodes.body[a as usize] = cell_body[c];
            }
        }
        let mut points = Points::default();
        for cp in &layout {
            let c = cp.cell as usize;
            let cell = &mesh.cells[c];
            let xc = cp.x;
            // Axisymmetric: the ring of the point, 2 pi r_p A_p (Pappus for the centroid; the
            // three-point rule integrates r exactly over the triangle).
            let ring = if settings.axisymmetric { 2.0 * std::f64::consts::PI * xc.x } else { 1.0 };
            let area = cp.area * ring;
            let h = cell_spacing(&mesh.vertices, cell);
            points.x0.push(xc);
            points.x.push(xc);
            points.vol0.push(area);
            points.vol.push(area);
            points.mass.push(area * density[cell_material[c] as usize]);
            points.f.push(Mat3::identity());
            points.f_remap.push(Mat3::identity());
            points.stress.push(Mat3::zeros());
            points.material.push(cell_material[c]);
            points.body.push(cell_body[c]);
            points.h0.push(h);
            points.remaps.push(0);
            let beta = cell_beta(&mesh.vertices, cell, xc, settings.gamma, settings.support_tolerance);
            points.shape.push(beta);
            points.patch.push(mesh.patch[c]);
            points.cell.push(cp.cell);
        }
        if materials.iter().any(|m| m.has_history()) {
            points.hist = vec![PlasticHistory::default(); np];
        }
        let kinematics = if settings.axisymmetric { Kinematics::ThreeD } else { Kinematics::PlaneStrain };
        let n_patches = mesh.n_patches;
        let mut model = Model {
            nodes,
            points,
            mesh,
            materials,
            prescribed: Vec::new(),
            rigid: Vec::new(),
            footing: None,
            tractions: Vec::new(),
            settings,
            time: 0.0,
            step: 0,
            energies: Energies::default(),
            last: StepReport::default(),
            dt_initial: 0.0,
            #[cfg(feature = "contact")]
            contact: None,
            kinematics,
            grid: CellGrid::default(),
            jbar: vec![1.0; n_patches],
            vpatch: vec![0.0; n_patches],
            jpt: vec![1.0; np],
            jp: vec![1.0; np],
            jp_patch: vec![0.0; n_patches],
            patch_p: Vec::new(),
            patch_points: fbar::PatchPoints::default(),
            jac: vec![1.0; np],
            point_dg: vec![nalgebra::Matrix2::zeros(); np],
            dg_stale: true,
            remap_flag: vec![true; np],
            v_pred: vec![Vec2::zeros(); nn],
            f_int_prev: vec![Vec2::zeros(); nn],
            f_ext_prev: vec![Vec2::zeros(); nn],
            reaction_prev: vec![Vec2::zeros(); nn],
            m_prev: vec![0.0; nn],
            stab_k: Vec::new(),
            base_f: Vec::new(),
            row_sum: vec![0.0; nn],
            lme_results: Vec::new(),
            incidence: Default::default(),
            supports_generation: 0,
            incidence_generation: None,
            point_terms: Vec::new(),
            node_sums: vec![NodeSums::default(); nn],
            sum_buffers: Vec::new(),
            dt_stable: 0.0,
            dt_limit_node: 0,
            power: Default::default(),
            qs_last_dt: 0.0,
            tangent_of: None,
            qs_symbolic: None,
            qs_totals: Default::default(),
            qs: IncrementReport {
                stiffness: f64::NAN,
                rigid_stiffness: f64::NAN,
                motion_u: f64::NAN,
                ..Default::default()
            },
        };
        model.stab_k = (0..np)
            .map(|p| {
                let h = cell_spacing(&model.mesh.vertices, model.point_cell(p));
                model.materials[model.points.material[p] as usize].shear_modulus() * model.points.vol0[p] / (h * h)
            })
            .collect();
        model.shape_functions(true)?;
        Ok(model)
    }

    /// Add a prescribed motion (marks its nodes' component as prescribed; a motion with a rigid
    /// base imposes nothing on nodes, its base presses on the soil).
    pub fn add_prescribed(&mut self, p: PrescribedMotion) {
        if p.base.is_some() && self.base_f.is_empty() {
            self.base_f = vec![Vec2::zeros(); self.nodes.x.len()];
        }
        for &a in &p.nodes {
            self.nodes.prescribed[a as usize][p.component] = true;
        }
        self.prescribed.push(p);
    }

    /// Add a load-controlled rigid footing (marks its nodes' component as loaded). Its nodes must
    /// not be prescribed in that component, nor belong to another rigid footing.
    pub fn add_rigid_load(&mut self, r: RigidLoad) -> Result<(), String> {
        for &a in &r.nodes {
            let f = &self.nodes;
            if f.prescribed[a as usize][r.component] || f.loaded[a as usize][r.component] {
                return Err(format!("node {a} is already prescribed or loaded in component {}", r.component));
            }
        }
        if r.nodes.is_empty() {
            return Err("a rigid load needs at least one node".into());
        }
        for &a in &r.nodes {
            self.nodes.loaded[a as usize][r.component] = true;
        }
        self.rigid.push(r);
        Ok(())
    }

    /// Add the rigid footing with three degrees of freedom (marks its nodes' imposed components
    /// as prescribed). Its nodes must not be prescribed or loaded already.
    pub fn add_rigid_footing(&mut self, f: RigidFooting) -> Result<(), String> {
        if self.footing.is_some() {
            return Err("the model has a rigid footing already".into());
        }
        if f.nodes.is_empty() {
            return Err("the footing's base covers no node".into());
        }
        for &a in &f.nodes {
            for &c in f.components() {
                let n = &self.nodes;
                if n.prescribed[a as usize][c] || n.loaded[a as usize][c] {
                    let x = n.x0[a as usize];
                    return Err(format!(
                        "the footing's node {a} at ({}, {}) m is already prescribed in {} (a [[fixed]] support or a \
                         [[prescribed]] entry): a rigid footing with three degrees of freedom needs the whole footing \
                         free, not a symmetric half model (model the full width)",
                        x.x,
                        x.y,
                        ["x", "y"][c]
                    ));
                }
            }
        }
        for &a in &f.nodes {
            for &c in f.components() {
                self.nodes.prescribed[a as usize][c] = true;
            }
        }
        self.footing = Some(f);
        Ok(())
    }

    /// The loads `(V, H, M)` of the rigid footing now \[N/m, N/m, N m/m\] (see
    /// [`crate::rigid_footing`]); zeros without one.
    pub fn footing_loads(&self) -> [f64; 3] {
        self.footing.as_ref().map_or([0.0; 3], |f| f.loads(&self.nodes.reaction, f.q_at(self.time).0))
    }

    /// The displacements `(w, u, theta)` of the rigid footing now \[m, m, rad\]; zeros without one.
    pub fn footing_displacements(&self) -> [f64; 3] {
        self.footing.as_ref().map_or([0.0; 3], |f| f.q_at(self.time).0)
    }

    /// Velocity of rigid footing `i` along its component \[m/s\].
    pub fn rigid_velocity(&self, i: usize) -> f64 {
        let r = &self.rigid[i];
        self.nodes.v[r.nodes[0] as usize][r.component]
    }

    /// Finish the set-up: impose the prescribed motion at t = 0, lump the mass, compute the forces
    /// and the initial accelerations, and record the initial kinetic energy. Call once after the
    /// loads and initial velocities are set.
    pub fn initialize(&mut self) -> Result<(), StepError> {
        let t = self.time;
        for p in &self.prescribed {
            let (u, v, _) = p.at(t);
            for &a in &p.nodes {
                let a = a as usize;
                self.nodes.x[a][p.component] = self.nodes.x0[a][p.component] + u;
                self.nodes.v[a][p.component] = v;
            }
        }
        if let Some(f) = &self.footing {
            let n = &mut self.nodes;
            f.each_imposed(t, |a, c, x, v, _| {
                n.x[a][c] = x;
                n.v[a][c] = v;
            });
        }
        self.assemble();
        self.accelerations(None);
        for a in 0..self.nodes.x.len() {
            self.v_pred[a] = self.nodes.v[a];
        }
        self.update_reaction();
        self.f_int_prev.copy_from_slice(&self.nodes.f_int);
        self.f_ext_prev.copy_from_slice(&self.nodes.f_ext);
        self.reaction_prev.copy_from_slice(&self.nodes.reaction);
        self.energies.kinetic = self.kinetic_energy();
        self.energies.kinetic0 = self.energies.kinetic;
        self.dt_initial = self.stable_dt();
        Ok(())
    }

    /// Stable time step \[s\] for the next step: `cfl * 2 / omega_max`, where `omega_max^2` is
    /// bounded by Gershgorin's theorem on `M^-1 K` with the stiffness of a scalar wave equation
    /// of modulus `M_p = K + 4G/3` (the p-wave modulus at the point's current volume):
    /// `omega_max^2 <= max_a 1/m_a sum_p v_p M_p |grad N_a(x_p)| sum_b |grad N_b(x_p)|`.
    /// It follows the LME functions, the current volumes and the lumped masses as the body
    /// deforms (a light node or a steep function shortens it), and is exact for linear
    /// elements in 1D (`dt = h / c`). Recomputed after every step.
    pub fn stable_dt(&self) -> f64 {
        self.dt_stable
    }

    /// The node that sets the stable step and its body: a stiff or light body that forces a
    /// small step on the whole model shows here (the CLI prints it).
    pub fn stable_dt_limit(&self) -> (usize, u16) {
        let a = self.dt_limit_node.min(self.nodes.body.len().saturating_sub(1));
        (a, self.nodes.body.get(a).copied().unwrap_or(0))
    }

    fn kinetic_energy(&self) -> f64 {
        let nodal: f64 = self.nodes.mass.iter().zip(&self.nodes.v).map(|(m, v)| 0.5 * m * v.norm_squared()).sum();
        let footings: f64 =
            (0..self.rigid.len()).map(|i| 0.5 * self.rigid[i].mass * self.rigid_velocity(i).powi(2)).sum();
        nodal + footings
    }

    /// Recompute neighbours (where flagged, or everywhere when `all`) and the LME functions at
    /// the current point positions (Algorithm 2 steps 6.1-6.2). Returns the number of remapped
    /// points and of Nelder-Mead rescues.
    fn shape_functions(&mut self, all: bool) -> Result<(usize, usize), StepError> {
        let any_remap = all || self.remap_flag.iter().any(|&r| r);
        if any_remap {
            let cell = self
                .points
                .shape
                .beta
                .iter()
                .map(|&b| support_radius(b, self.settings.support_tolerance))
                .fold(0.0, f64::max);
            self.grid.rebuild(&self.nodes.x, cell);
        }
        let settings = &self.settings;
        let nodes = &self.nodes;
        let grid = &self.grid;
        let cells = &self.mesh.cells;
        let (step, time) = (self.step, self.time);
        let pts = &mut self.points;
        let cell_of = &pts.cell;
        let flags = &self.remap_flag;
        // The nodes of a point's body within the support of its beta.
        let neighbours = |x: Vec2, body: u16, beta: f64| -> Vec<u32> {
            let mut ids = Vec::new();
            grid.query(&nodes.x, x, support_radius(beta, settings.support_tolerance), &mut ids);
            ids.retain(|&a| nodes.body[a as usize] == body);
            ids
        };
        // 6.1 Remapping where flagged: the new locality and support of every remapped point.
        if any_remap {
            let mut new_ids: Vec<Option<Vec<u32>>> = vec![None; pts.x.len()];
            let shape = &mut pts.shape;
            (
                new_ids.par_iter_mut(),
                shape.beta.par_iter_mut(),
                shape.beta0.par_iter(),
                pts.x.par_iter(),
                pts.body.par_iter(),
                pts.f.par_iter(),
                pts.f_remap.par_iter_mut(),
                pts.remaps.par_iter_mut(),
                flags.par_iter(),
            )
                .into_par_iter()
                .with_min_len(MIN_CHUNK)
                .enumerate()
                .for_each(|(p, (new, beta, &beta0, &x, &body, f, f_remap, remaps, &flag))| {
                    if !(all || flag) {
                        return;
                    }
                    if !all {
                        *beta = match settings.remap_beta {
                            // Kept, widened only as far as the cell's vertices have moved away.
                            RemapBeta::Reach => {
                                let reach =
                                    reach_beta(&nodes.x, &cells[cell_of[p] as usize], x, settings.support_tolerance);
                                beta.min(reach.max(REACH_FLOOR * beta0))
                            }
                            // beta shrinks with the largest stretch since the last remap (step 6.1.1).
                            RemapBeta::Stretch => {
                                let rel = f * f_remap.try_inverse().unwrap_or_else(Mat3::identity);
                                let c = rel.fixed_view::<2, 2>(0, 0).transpose() * rel.fixed_view::<2, 2>(0, 0);
                                let lmax = c.symmetric_eigenvalues().max();
                                *beta / lmax.max(1.0)
                            }
                        };
                        *remaps += 1;
                    }
                    *f_remap = *f;
                    *new = Some(neighbours(x, body, *beta));
                });
            pts.shape.set_ids(&new_ids);
        }
        // 6.2 LME at the new positions, every point on every thread, in place.
        let xs = &pts.x;
        let mut results = std::mem::take(&mut self.lme_results);
        let every = settings.lme_every.max(1);
        let fresh = all || every == 1 || self.dg_stale || step % u64::from(every) == 0;
        let rate = LME_DRIFT / f64::from(every);
        self.dg_stale = false;
        let dg = &self.point_dg;
        pts.shape.par_map_mut(MIN_CHUNK, &mut results, |p, sh| {
            if fresh || flags[p] || dg[p].norm() > rate {
                return Some(lme::evaluate(xs[p], &nodes.x, sh.ids, sh.beta, sh.lambda, &settings.lme, sh.n, sh.grad));
            }
            let m = (nalgebra::Matrix2::identity() + dg[p])
                .try_inverse()
                .unwrap_or_else(nalgebra::Matrix2::identity)
                .transpose();
            for gr in sh.grad.iter_mut() {
                *gr = m * *gr;
            }
            Some(Ok(lme::LmeReport {
                path: LmePath::Newton,
                newton_iterations: 0,
                nelder_mead_iterations: 0,
                residual: 0.0,
                hull_vertex: false,
                on_hull_boundary: false,
            }))
        });
        // Where the kept locality no longer gives converged LME functions (a point near the edge
        // of its neighbours' hull in a strongly distorted region), the point is remapped with a
        // support twice as wide in beta, up to four times (rare: one point at a time).
        let mut remapped = 0;
        let mut nm = 0;
        let mut widened_points = Vec::new();
        let mut failed = None;
        for p in 0..results.len() {
            let mut rep = results[p].take().expect("every point evaluated");
            let remap = all || flags[p];
            let mut widened = false;
            if rep.is_err() && !all {
                let sh = &mut pts.shape;
                let (x, body) = (pts.x[p], pts.body[p]);
                let (mut ids, mut n, mut grad) = (Vec::new(), Vec::new(), Vec::new());
                for _ in 0..4 {
                    sh.beta[p] *= 0.5;
                    ids = neighbours(x, body, sh.beta[p]);
                    n = vec![0.0; ids.len()];
                    grad = vec![Vec2::zeros(); ids.len()];
                    sh.lambda[p] = Vec2::zeros();
                    rep = lme::evaluate(
                        x,
                        &nodes.x,
                        &ids,
                        sh.beta[p],
                        &mut sh.lambda[p],
                        &settings.lme,
                        &mut n,
                        &mut grad,
                    );
                    widened = true;
                    if rep.is_ok() {
                        break;
                    }
                }
                widened_points.push((p, ids, n, grad));
                pts.f_remap[p] = pts.f[p];
                if !remap {
                    pts.remaps[p] += 1;
                }
            }
            match rep {
                Ok(rep) => {
                    remapped += ((remap || widened) && !all) as usize;
                    nm += (rep.path == LmePath::NelderMead) as usize;
                }
                Err(source) => {
                    failed = Some(StepError::Lme { step, time, point: p, source });
                    break;
                }
            }
        }
        let changed = any_remap || !widened_points.is_empty();
        // The widened points' supports, once for all (also before a failure is returned).
        pts.shape.set_points(widened_points);
        self.lme_results = results;
        if changed {
            self.supports_generation += 1;
        }
        match failed {
            Some(e) => Err(e),
            None => Ok((remapped, nm)),
        }
    }

    /// One pass over the points (Algorithm 2 steps 7 and 9): the lumped nodal mass
    /// `m_a = sum_p m_p N_a(x_p)`, the internal forces `f_a = sum_p v_p sigma_p grad N_a(x_p)`,
    /// gravity `sum_p m_p g N_a`, and the Gershgorin row sums of the stable step; then the
    /// tractions at the current time, the cell stabilisation and the stable step itself.
    fn assemble(&mut self) {
        if self.settings.fbar {
            self.ensure_patch_points();
            self.patch_p.resize(self.jbar.len(), 0.0);
            let (pts, materials) = (&self.points, &self.materials);
            let beta_v = self.settings.volumetric_stabilization;
            fbar::patch_pressures(
                &self.patch_points,
                &pts.stress,
                &self.jac,
                &self.jpt,
                &pts.vol0,
                &pts.vol,
                self.kinematics,
                |p| if beta_v > 0.0 { beta_v * materials[pts.material[p] as usize].shear_modulus() } else { 0.0 },
                &mut self.patch_p,
            );
        }
        let n = &mut self.nodes;
        let (m, fi, fe, rs) = (&mut n.mass, &mut n.f_int, &mut n.f_ext, &mut self.row_sum);
        let g = self.settings.gravity;
        let has_g = g.norm_squared() > 0.0;
        let fbar_on = self.settings.fbar;
        let beta_v = self.settings.volumetric_stabilization;
        let axi = self.settings.axisymmetric;
        let pts = &self.points;
        // The incidence only serves the parallel sums; it follows the supports' changes.
        if crate::incidence::parallel(pts.x.len())
            && (self.incidence_generation != Some(self.supports_generation) || self.incidence.nodes() != m.len())
        {
            self.incidence = Incidence::build(m.len(), pts.shape.all_ids());
            self.incidence_generation = Some(self.supports_generation);
        }
        let materials = &self.materials;
        let (jac, jpt, patch_p, kin) = (&self.jac, &self.jpt, &self.patch_p, self.kinematics);
        self.point_terms.resize(pts.x.len(), [0.0; 8]);
        self.node_sums.resize(n.x.len(), NodeSums::default());
        // Per point: the F-bar stress times the volume, the hoop force, the Gershgorin weight
        // `v M_p sum_b |grad N_b|` and the mass, scattered into the nodes; the sums per node come
        // in point order on any number of threads (`sum_over_points`).
        let scatter = |p: usize, sums: &mut [NodeSums]| -> [f64; 8] {
            let s = pts.shape.get(p);
            let v = pts.vol[p];
            let mp = pts.mass[p];
            // Axisymmetry: the hoop row of B adds N_a / r to every gradient norm of the bound.
            let ir = if axi { 1.0 / pts.x[p].x } else { 0.0 };
            // F-bar force consistent with the energy (section 2.2, fbar::force_stress).
            let sig = &pts.stress[p];
            let sig = if fbar_on {
                let g = if beta_v > 0.0 { materials[pts.material[p] as usize].shear_modulus() } else { 0.0 };
                fbar::force_stress(sig, jac[p], jpt[p], patch_p[pts.patch[p] as usize], kin, beta_v, g)
            } else {
                *sig
            };
            let (sxx, sxy, syx, syy) = (sig[(0, 0)] * v, sig[(0, 1)] * v, sig[(1, 0)] * v, sig[(1, 1)] * v);
            // The gradient norms of the row sums below (recomputed past 64 neighbours).
            let mut norms = [0.0f64; 64];
            let mut gsum = 0.0;
            for (k, ((&a, gr), &nn)) in s.ids.iter().zip(s.grad).zip(s.n).enumerate() {
                let f = &mut sums[a as usize].f;
                f.x += sxx * gr.x + sxy * gr.y;
                f.y += syx * gr.x + syy * gr.y;
                let gn = gr.norm() + nn * ir;
                if k < norms.len() {
                    norms[k] = gn;
                }
                gsum += gn;
            }
            // Hoop term of the radial internal force, v_p sigma_thetatheta N_a / r_p.
            let st = if axi { sig[(2, 2)] * v * ir } else { 0.0 };
            if axi {
                for (&a, &n) in s.ids.iter().zip(s.n) {
                    sums[a as usize].f.x += st * n;
                }
            }
            let j = v / pts.vol0[p];
            let w = v * materials[pts.material[p] as usize].p_wave_modulus(j) * gsum;
            for (k, ((&a, &nn), gr)) in s.ids.iter().zip(s.n).zip(s.grad).enumerate() {
                let sum = &mut sums[a as usize];
                sum.m += mp * nn;
                sum.r += w * if k < norms.len() { norms[k] } else { gr.norm() + nn * ir };
                if has_g {
                    sum.fe += g * (mp * nn);
                }
            }
            [sxx, sxy, syx, syy, st, w, mp, ir]
        };
        // The same contributions one at a time, for the nodes that several threads share.
        let add = |p: usize, k: usize, t: &[f64; 8], sum: &mut NodeSums| {
            let s = pts.shape.get(p);
            let (gr, nn) = (s.grad[k], s.n[k]);
            sum.f.x += t[0] * gr.x + t[1] * gr.y;
            sum.f.y += t[2] * gr.x + t[3] * gr.y;
            if axi {
                sum.f.x += t[4] * nn;
            }
            sum.m += t[6] * nn;
            sum.r += t[5] * (gr.norm() + nn * t[7]);
            if has_g {
                sum.fe += g * (t[6] * nn);
            }
        };
        sum_over_points(
            &self.incidence,
            &mut self.point_terms,
            &mut self.node_sums,
            &mut self.sum_buffers,
            scatter,
            add,
        );
        (m.par_iter_mut(), fi.par_iter_mut(), fe.par_iter_mut(), rs.par_iter_mut(), self.node_sums.par_iter())
            .into_par_iter()
            .with_min_len(crate::incidence::PARALLEL_MIN)
            .for_each(|(m, f, fe, r, s)| {
                (*m, *f, *fe, *r) = (s.m, s.f, s.fe, s.r);
            });
        // Rigid bases (a footing of fixed width in contact): external forces and their rows.
        let power = self.settings.stable_step == StableStep::Power;
        // The rows before the bases add theirs: their difference is the bases' springs, which the
        // power iteration reads only on the steps it runs.
        let power_due = power && self.power.due(m.len(), self.step);
        let rows_before = if power_due && !self.base_f.is_empty() { rs.clone() } else { Vec::new() };
        if !self.base_f.is_empty() {
            self.base_f.iter_mut().for_each(|v| *v = Vec2::zeros());
            for p in &self.prescribed {
                if let Some(b) = &p.base {
                    b.add_forces(&n.x, b.y0 + p.at(self.time).0, &mut self.base_f, rs);
                }
            }
            for (f, b) in fe.iter_mut().zip(&self.base_f) {
                *f += b;
            }
        }
        // A node that no material point sees any more (after large flow and remapping) carries
        // no mass and no force: it is inactive, its acceleration and velocity are zero. Masses
        // below 1e-9 of the largest count as none (they would only shrink the stable step).
        let tiny = 1e-9 * m.iter().cloned().fold(0.0, f64::max);
        let mut lmax: f64 = 0.0;
        let mut arg = 0;
        for (a, (mv, r)) in m.iter_mut().zip(rs.iter()).enumerate() {
            if *mv < tiny {
                *mv = 0.0;
            } else if r / *mv > lmax {
                lmax = r / *mv;
                arg = a;
            }
        }
        self.dt_limit_node = arg;
        if power && lmax > 0.0 {
            // The rigid bases' penalty rows as diagonal springs of K (empty between refreshes:
            // only the Gershgorin tracking runs then).
            let springs: Vec<f64> = if rows_before.is_empty() {
                Vec::new()
            } else {
                self.row_sum.iter().zip(&rows_before).map(|(a, b)| a - b).collect()
            };
            let op = crate::stable_step::Operator {
                points: &self.points,
                materials: &self.materials,
                mass: &self.nodes.mass,
                springs: &springs,
                axisymmetric: self.settings.axisymmetric,
                incidence: &self.incidence,
            };
            lmax = self.power.lambda(&op, lmax, self.step);
        }
        self.dt_stable = if lmax > 0.0 { self.settings.cfl * 2.0 / lmax.sqrt() } else { f64::INFINITY };
        for t in &self.tractions {
            t.add_forces(&self.nodes.x0, self.time, &mut self.nodes.f_ext);
        }
        // The load of a rigid footing, shared equally by its nodes (they move as one).
        for r in &self.rigid {
            let share = r.force_at(self.time) / r.nodes.len() as f64;
            for &a in &r.nodes {
                self.nodes.f_ext[a as usize][r.component] += share;
            }
        }
        if self.settings.stabilization > 0.0 {
            self.stabilization_forces();
        }
    }

    /// Cell stabilisation forces (see [`Settings::stabilization`]), added to `f_int`.
    fn stabilization_forces(&mut self) {
        let eps = self.settings.stabilization;
        let x = &self.nodes.x;
        let x0 = &self.nodes.x0;
        let fi = &mut self.nodes.f_int;
        for (p, &c) in self.points.cell.iter().enumerate() {
            let cell = &self.mesh.cells[c as usize];
            let k = eps * self.stab_k[p];
            if k == 0.0 {
                continue;
            }
            let f = &self.points.f[p];
            let (xp, xp0) = (self.points.x[p], self.points.x0[p]);
            let mut sum = Vec2::zeros();
            for &a in cell {
                let a = a as usize;
                let dx0 = x0[a] - xp0;
                let affine =
                    xp + Vec2::new(f[(0, 0)] * dx0.x + f[(0, 1)] * dx0.y, f[(1, 0)] * dx0.x + f[(1, 1)] * dx0.y);
                let d = (x[a] - affine) * k;
                fi[a] += d;
                sum += d;
            }
            // React the net force on the point's neighbours (the point moves with N_a).
            let s = self.points.shape.get(p);
            for (&b, &n) in s.ids.iter().zip(s.n) {
                fi[b as usize] -= sum * n;
            }
        }
    }

    /// `a = M^-1 (f_ext - f_int) - alpha v_pred` on free components; prescribed components take the
    /// prescribed acceleration. `v_pred` is the predicted velocity (None at start: use `v`).
    fn accelerations(&mut self, v_pred: Option<&[Vec2]>) {
        let alpha = self.settings.damping;
        let n = &mut self.nodes;
        for a in 0..n.x.len() {
            let v = v_pred.map_or(n.v[a], |vp| vp[a]);
            n.a[a] = if n.mass[a] > 0.0 { (n.f_ext[a] - n.f_int[a]) / n.mass[a] - v * alpha } else { Vec2::zeros() };
        }
        let t = self.time;
        for p in &self.prescribed {
            let (_, _, acc) = p.at(t);
            for &a in &p.nodes {
                n.a[a as usize][p.component] = acc;
            }
        }
        if let Some(f) = &self.footing {
            f.each_imposed(t, |a, c, _, _, acc| n.a[a][c] = acc);
        }
        // Rigid footings: one equation of motion for the whole group.
        let g = self.settings.gravity;
        for r in &self.rigid {
            let c = r.component;
            let a0 = r.nodes[0] as usize;
            let v = v_pred.map_or(n.v[a0][c], |vp| vp[a0][c]);
            let (mut f, mut m) = (r.mass * g[c], r.mass);
            for &a in &r.nodes {
                let a = a as usize;
                f += n.f_ext[a][c] - n.f_int[a][c];
                m += n.mass[a];
            }
            let acc = if m > 0.0 { f / m - v * alpha } else { 0.0 };
            for &a in &r.nodes {
                n.a[a as usize][c] = acc;
            }
        }
    }

    /// F-bar kinematics of the model (plane strain or 3D-like).
    pub(crate) fn kinematics(&self) -> Kinematics {
        self.kinematics
    }

    /// `G A_c / h_c^2` of cell `p` (the cell stabilisation's stiffness before `eps_s`).
    pub(crate) fn stab_stiffness(&self, p: usize) -> f64 {
        self.stab_k.get(p).copied().unwrap_or(0.0)
    }

    /// Whether a prescribed motion has a rigid base.
    pub(crate) fn has_base(&self) -> bool {
        !self.base_f.is_empty()
    }

    /// After a converged quasi-static increment has moved the nodes and points: the F-bar state
    /// of the new configuration, the clock, Algorithm 2's remapping (`flags`) and LME update at the
    /// new positions, and the masses (and explicit forces) of the new configuration. Returns the
    /// remapped points and Nelder-Mead rescues.
    pub(crate) fn after_increment(&mut self, flags: Vec<bool>, t1: f64) -> Result<(usize, usize), StepError> {
        for (j, (v, v0)) in self.jac.iter_mut().zip(self.points.vol.iter().zip(&self.points.vol0)) {
            *j = v / v0;
        }
        self.fbar_jacobians();
        self.remap_flag = flags;
        self.time = t1;
        self.step += 1;
        // An increment is no small step: every point's functions afresh.
        self.dg_stale = true;
        let r = self.shape_functions(false)?;
        self.m_prev.copy_from_slice(&self.nodes.mass);
        self.assemble();
        Ok(r)
    }

    /// The points of every patch ([`fbar::PatchPoints`]), built where missing or stale.
    fn ensure_patch_points(&mut self) {
        if !self.patch_points.fits(self.points.patch.len(), self.jbar.len()) {
            self.patch_points = fbar::PatchPoints::build(&self.points.patch, self.jbar.len());
        }
    }

    /// F-bar (eq. 11-12) of the current volumes: the patch Jacobians and the per-point `J*` of
    /// [`fbar::point_jacobians`] (with the plastic volume ratios of the current histories).
    fn fbar_jacobians(&mut self) {
        if !self.settings.fbar {
            return;
        }
        self.ensure_patch_points();
        let pp = &self.patch_points;
        fbar::patch_jacobians(pp, &self.points.vol, &self.points.vol0, &mut self.vpatch, &mut self.jbar);
        (self.jp.par_iter_mut(), self.points.hist.par_iter()).into_par_iter().with_min_len(MIN_CHUNK).for_each(
            |(j, h)| {
                *j = h.fp.determinant();
            },
        );
        fbar::point_jacobians(
            pp,
            &self.points.patch,
            &self.points.vol0,
            &self.jp,
            &self.vpatch,
            &mut self.jp_patch,
            &mut self.jpt,
        );
    }

    /// The vertices of the background cell that holds material point `p`.
    pub fn point_cell(&self, p: usize) -> &[u32] {
        &self.mesh.cells[self.points.cell[p] as usize]
    }

    /// Reactions of a quasi-static state: `f_int - f_ext` on the supports (no inertia).
    pub(crate) fn set_quasi_static_reaction(&mut self) {
        self.nodes.a.iter_mut().for_each(|a| *a = Vec2::zeros());
        self.update_reaction();
        self.reaction_prev.copy_from_slice(&self.nodes.reaction);
        self.f_int_prev.copy_from_slice(&self.nodes.f_int);
        self.f_ext_prev.copy_from_slice(&self.nodes.f_ext);
    }

    fn update_reaction(&mut self) {
        let n = &mut self.nodes;
        for a in 0..n.x.len() {
            let pr = n.prescribed[a];
            let r = n.a[a] * n.mass[a] + n.f_int[a] - n.f_ext[a];
            n.reaction[a] = Vec2::new(if pr[0] { r.x } else { 0.0 }, if pr[1] { r.y } else { 0.0 });
        }
        // A rigid base's nodes: the force the base puts on them.
        for p in &self.prescribed {
            if let Some(b) = &p.base {
                for &a in &b.nodes {
                    n.reaction[a as usize][p.component] = self.base_f[a as usize][p.component];
                }
            }
        }
        // A rigid footing's nodes: the force the footing puts on them, their `m a + f_int` less
        // the soil's own external forces (the footing's load share is not the soil's).
        for r in &self.rigid {
            let (c, share) = (r.component, r.force_at(self.time) / r.nodes.len() as f64);
            for &a in &r.nodes {
                let a = a as usize;
                n.reaction[a][c] = n.a[a][c] * n.mass[a] + n.f_int[a][c] - (n.f_ext[a][c] - share);
            }
        }
    }

    /// Advance by one explicit step (Algorithm 2).
    pub fn step(&mut self) -> Result<StepReport, StepError> {
        let dt_stable = self.stable_dt();
        let dt = self.settings.dt_fixed.unwrap_or(dt_stable);
        self.step_on_pool(dt, dt_stable)
    }

    /// Advance by one explicit step of the given size \[s\] (at most the stable step, for callers
    /// that sub-cycle to reach an exact time).
    pub fn step_dt(&mut self, dt: f64) -> Result<StepReport, StepError> {
        let dt_stable = self.stable_dt();
        self.step_on_pool(dt, dt_stable)
    }

    /// The step on a worker of rayon's pool: `rayon::scope` called from outside the pool injects
    /// its closure there and waits (from a worker it runs in place), so the step's parallel loops
    /// start from a worker, not each by a hand-over from the calling thread and a wait for it.
    /// footing_vm at 40 divisions on 2 threads: 10.8 against 11.8 s (ten alternated runs, nine
    /// faster); footing_dp at 64, quasi-static: 12.7 against 13.6 s (three). Same bits.
    fn step_on_pool(&mut self, dt: f64, dt_stable: f64) -> Result<StepReport, StepError> {
        rayon::scope(|_| self.step_with(dt, dt_stable))
    }

    fn step_with(&mut self, dt: f64, dt_stable: f64) -> Result<StepReport, StepError> {
        if dt_stable.is_nan() || dt_stable < self.settings.dt_collapse * self.dt_initial {
            return Err(StepError::StepCollapse {
                step: self.step + 1,
                time: self.time,
                dt_stable,
                dt_initial: self.dt_initial,
            });
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(StepError::InvalidTimeStep { dt });
        }
        let t1 = self.time + dt;
        let step = self.step + 1;

        // 1. Explicit Newmark predictor (gamma = 1/2).
        {
            let n = &mut self.nodes;
            for a in 0..n.x.len() {
                n.du[a] = n.v[a] * dt + n.a[a] * (0.5 * dt * dt);
                self.v_pred[a] = n.v[a] + n.a[a] * (0.5 * dt);
            }
            for p in &self.prescribed {
                let (u, v, _) = p.at(t1);
                for &a in &p.nodes {
                    let (a, c) = (a as usize, p.component);
                    n.du[a][c] = n.x0[a][c] + u - n.x[a][c];
                    self.v_pred[a][c] = v;
                }
            }
            if let Some(f) = &self.footing {
                let v_pred = &mut self.v_pred;
                f.each_imposed(t1, |a, c, x, v, _| {
                    n.du[a][c] = x - n.x[a][c];
                    v_pred[a][c] = v;
                });
            }
            for a in 0..n.x.len() {
                n.x[a] += n.du[a];
            }
        }
        // 1b. Contact correction of the prediction (section 2.4, eq. 17-26), only where the scene
        // has a wall or a second body.
        #[cfg(feature = "contact")]
        if self.contact.is_some() {
            self.contact_phase(dt, t1);
        }

        // 2.-3. Material points move with N_a(x_p^k); deformation gradient from grad N_a(x_p^k).
        let np = self.points.x.len();
        self.dg_stale |= self.point_dg.len() != np;
        self.point_dg.resize(np, nalgebra::Matrix2::zeros());
        let du = &self.nodes.du;
        let axi = self.settings.axisymmetric;
        let remap_tol = if self.settings.remap { self.settings.remap_tolerance } else { f64::INFINITY };
        let shape = &self.points.shape;
        let bad: Option<(usize, f64)> = (
            self.points.x.par_iter_mut(),
            self.points.f.par_iter_mut(),
            self.points.vol.par_iter_mut(),
            self.points.vol0.par_iter(),
            self.points.f_remap.par_iter(),
            self.jac.par_iter_mut(),
            self.remap_flag.par_iter_mut(),
            self.point_dg.par_iter_mut(),
        )
            .into_par_iter()
            .with_min_len(MIN_CHUNK)
            .enumerate()
            .map(|(p, (x, f, vol, &vol0, f_remap, jac, flag, dgp))| {
                let (g, dx) = point_increment(shape.get(p), du);
                *dgp = g;
                let r_old = x.x;
                *x += dx;
                let mut df = Mat3::identity();
                if axi {
                    // Hoop stretch increment r_{k+1} / r_k, so that F33 = r / R.
                    df[(2, 2)] = x.x / r_old;
                }
                df[(0, 0)] += g[(0, 0)];
                df[(0, 1)] += g[(0, 1)];
                df[(1, 0)] += g[(1, 0)];
                df[(1, 1)] += g[(1, 1)];
                *f = df * *f;
                let j = f.determinant();
                *jac = j;
                *vol = j * vol0;
                // 5. Stretches relative to the last remap.
                *flag = stretched(f, f_remap, remap_tol);
                if !(j.is_finite() && j > 0.0 && x.x.is_finite() && x.y.is_finite()) {
                    Some((p, j))
                } else {
                    None
                }
            })
            .filter_map(|r| r)
            .min_by_key(|r| r.0);
        if let Some((p, j)) = bad {
            let x = self.points.x[p];
            return Err(StepError::InvertedVolume {
                step,
                time: t1,
                point: p,
                det_f: j,
                x: x.x,
                y: x.y,
                dt,
                dt_stable,
            });
        }

        // 4. F-bar: patch Jacobians (eq. 11-12).
        self.fbar_jacobians();

        // 6. Remapping where flagged, and LME at the new positions for every point.
        let old_time = self.time;
        self.time = t1;
        self.step = step;
        let (remapped, nelder_mead) = match self.shape_functions(false) {
            Ok(r) => r,
            Err(e) => {
                self.time = old_time;
                self.step -= 1;
                return Err(e);
            }
        };

        // 8. Constitutive update with F-bar (eq. 13).
        let fbar_on = self.settings.fbar;
        let kin = self.kinematics;
        let jpt = &self.jpt;
        let materials = &self.materials;
        let update = |p: usize, f: &Mat3, j: f64, mat: u16, hist: &mut PlasticHistory| {
            let fb = if fbar_on { fbar::project(f, j, jpt[p], kin) } else { *f };
            materials[mat as usize].update(&UpdateInput { f: fb, dt }, hist).map_err(|source| StepError::Material {
                step,
                time: t1,
                point: p,
                source,
            })
        };
        let pts = &mut self.points;
        let res: Result<(), StepError> = if pts.hist.is_empty() {
            (pts.stress.par_iter_mut(), pts.f.par_iter(), self.jac.par_iter(), pts.material.par_iter())
                .into_par_iter()
                .with_min_len(MIN_CHUNK)
                .enumerate()
                .try_for_each(|(p, (s, f, &j, &mat))| {
                    let mut h = PlasticHistory::default();
                    *s = update(p, f, j, mat, &mut h)?;
                    Ok(())
                })
        } else {
            (
                pts.stress.par_iter_mut(),
                pts.f.par_iter(),
                self.jac.par_iter(),
                pts.material.par_iter(),
                pts.hist.par_iter_mut(),
            )
                .into_par_iter()
                .with_min_len(MIN_CHUNK)
                .enumerate()
                .try_for_each(|(p, (s, f, &j, &mat, h))| {
                    *s = update(p, f, j, mat, h)?;
                    Ok(())
                })
        };
        res?;

        // 7. Lumped mass; 9. forces and accelerations; 10. corrector.
        self.m_prev.copy_from_slice(&self.nodes.mass);
        self.assemble();
        let mut v_pred = std::mem::take(&mut self.v_pred);
        // A rigid footing rescales as one body: by its total mass (before the loop below
        // changes its nodes one by one).
        let rigid_v: Vec<f64> = self
            .rigid
            .iter()
            .map(|r| {
                let (m0, m1) = r.nodes.iter().fold((r.mass, r.mass), |(m0, m1), &a| {
                    (m0 + self.m_prev[a as usize], m1 + self.nodes.mass[a as usize])
                });
                let v = v_pred[r.nodes[0] as usize][r.component];
                if m1 > 0.0 {
                    v * (m0 / m1).sqrt()
                } else {
                    0.0
                }
            })
            .collect();
        // The lumped mass changes as the points move. Rescaling the velocity by sqrt(m_old/m_new)
        // keeps the kinetic energy through the redistribution, so the energy balance is that of
        // the forces alone (m dv/dt = f - dm/dt v / 2 is the energy-consistent form).
        for a in 0..v_pred.len() {
            if self.nodes.mass[a] == 0.0 {
                v_pred[a] = Vec2::zeros();
                continue;
            }
            let r = (self.m_prev[a] / self.nodes.mass[a]).sqrt();
            for c in 0..2 {
                if !self.nodes.prescribed[a][c] {
                    v_pred[a][c] *= r;
                }
            }
        }
        for (r, &v) in self.rigid.iter().zip(&rigid_v) {
            for &a in &r.nodes {
                v_pred[a as usize][r.component] = v;
            }
        }
        self.accelerations(Some(&v_pred));
        {
            let n = &mut self.nodes;
            for a in 0..n.x.len() {
                n.v[a] = v_pred[a] + n.a[a] * (0.5 * dt);
            }
            for p in &self.prescribed {
                let (_, v, _) = p.at(t1);
                for &a in &p.nodes {
                    n.v[a as usize][p.component] = v;
                }
            }
            if let Some(f) = &self.footing {
                f.each_imposed(t1, |a, c, _, v, _| n.v[a][c] = v);
            }
        }
        self.update_reaction();

        // Energies: trapezoidal work of internal, external and support forces over du.
        let n = &self.nodes;
        let alpha = self.settings.damping;
        let (mut w_int, mut w_ext, mut w_damp) = (0.0, 0.0, 0.0);
        for a in 0..n.x.len() {
            let d = n.du[a];
            w_int += 0.5 * (n.f_int[a] + self.f_int_prev[a]).dot(&d);
            // Support forces work on prescribed components only (a rigid footing's reaction is
            // internal to the footing-soil system; its load is in f_ext).
            let pr = Vec2::new(n.prescribed[a][0] as u8 as f64, n.prescribed[a][1] as u8 as f64);
            let support = (n.reaction[a] + self.reaction_prev[a]).component_mul(&pr);
            w_ext += 0.5 * (n.f_ext[a] + self.f_ext_prev[a] + support).dot(&d);
            if alpha > 0.0 {
                let free = Vec2::new(1.0, 1.0) - pr;
                w_damp += alpha * n.mass[a] * v_pred[a].component_mul(&free).dot(&d);
            }
        }
        // The footings' own mass: its weight works, damping takes its share.
        for r in &self.rigid {
            let a0 = r.nodes[0] as usize;
            let d = n.du[a0][r.component];
            w_ext += r.mass * self.settings.gravity[r.component] * d;
            w_damp += alpha * r.mass * v_pred[a0][r.component] * d;
        }
        self.v_pred = v_pred;
        self.energies.internal += w_int;
        self.energies.external += w_ext;
        self.energies.damping += w_damp;
        self.energies.kinetic = self.kinetic_energy();
        self.f_int_prev.copy_from_slice(&self.nodes.f_int);
        self.f_ext_prev.copy_from_slice(&self.nodes.f_ext);
        self.reaction_prev.copy_from_slice(&self.nodes.reaction);

        // Stop on non-finite values or a blow-up.
        if let Some(a) = self.nodes.v.iter().position(|v| !(v.x.is_finite() && v.y.is_finite())) {
            return Err(StepError::NonFinite { step, time: t1, what: "nodal velocity", index: a, dt, dt_stable });
        }
        if let Some(p) =
            self.points.stress.par_iter().with_min_len(MIN_CHUNK).position_first(|s| !s.iter().all(|v| v.is_finite()))
        {
            return Err(StepError::NonFinite { step, time: t1, what: "stress", index: p, dt, dt_stable });
        }
        let e = &self.energies;
        let scale = e.kinetic.max(e.internal.abs()).max(e.external.abs()).max(e.kinetic0);
        let imbalance = e.imbalance();
        // Both signs: with contact the balance includes the contact work, and a blow-up has been
        // seen to show as a large negative imbalance there. Independently of that bookkeeping, the
        // kinetic energy can never exceed the energy put in (contact, damping and plasticity only
        // take energy out): twice the input is a blow-up.
        let input = e.external.max(0.0) + e.kinetic0;
        if !imbalance.is_finite()
            || (scale > 0.0 && imbalance.abs() > self.settings.energy_tolerance * scale && step > 20)
            || (step > 20 && e.kinetic > 2.0 * input + 1e-12 * scale)
        {
            return Err(StepError::EnergyGrowth { step, time: t1, imbalance, scale, dt, dt_stable });
        }

        self.last = StepReport { dt, dt_stable, remapped, nelder_mead };
        Ok(self.last)
    }

    /// The contact phase (section 2.4): corrects the predicted positions, increments and velocities
    /// of the nodes in contact and books the work of the contact forces.
    #[cfg(feature = "contact")]
    fn contact_phase(&mut self, dt: f64, t1: f64) {
        let Some(c) = self.contact.as_mut() else { return };
        let n = &mut self.nodes;
        let view =
            NodeView { x: &mut n.x, du: &mut n.du, v_pred: &mut self.v_pred, mass: &n.mass, prescribed: &n.prescribed };
        self.energies.contact += c.correct(view, dt, t1);
    }

    /// Linear momentum `sum_a m_a v_a` \[N s/m\] of the nodes.
    pub fn momentum(&self) -> Vec2 {
        self.nodes.mass.iter().zip(&self.nodes.v).map(|(&m, v)| v * m).sum()
    }

    /// Stored elastic energy `sum_p V0_p W(F_p)` \[J/m\] where the materials are hyperelastic
    /// (F-bar projected where enabled); `None` if a material has no stored-energy function.
    pub fn stored_energy(&self) -> Option<f64> {
        let pts = &self.points;
        let mut e = 0.0;
        for p in 0..pts.x.len() {
            let f = if self.settings.fbar {
                fbar::project(&pts.f[p], self.jac[p], self.jpt[p], self.kinematics)
            } else {
                pts.f[p]
            };
            e += pts.vol0[p] * self.materials[pts.material[p] as usize].stored_energy(&f)?;
        }
        Some(e)
    }

    /// Mean pressure `p = -tr(sigma)/3` of every point \[Pa\], positive in compression.
    pub fn pressure(&self) -> Vec<f64> {
        self.points.stress.iter().map(|s| -s.trace() / 3.0).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The remapping flag (Algorithm 2 step 5) from the in-plane blocks: the principal stretches
    /// of `F F_remap^-1`, whatever rotation and hoop stretch the two carry.
    #[test]
    fn the_remap_flag_reads_the_stretch_since_the_last_remap() {
        let rot = |t: f64| Mat3::new(t.cos(), -t.sin(), 0.0, t.sin(), t.cos(), 0.0, 0.0, 0.0, 1.0);
        let diag = |a: f64, b: f64, c: f64| Mat3::new(a, 0.0, 0.0, 0.0, b, 0.0, 0.0, 0.0, c);
        let r = diag(1.1, 0.95, 1.3) * rot(0.4);
        // Stretches 1.19 and 1/1.19 on top of the last remap's state, in rotated axes.
        let f = rot(0.7) * diag(1.19, 1.0 / 1.19, 1.0) * rot(-0.2) * r;
        assert!(!stretched(&f, &r, 0.2));
        assert!(stretched(&f, &r, 0.18));
        // The same against the identity: the whole F counts.
        assert!(stretched(&f, &Mat3::identity(), 0.2));
        // Infinite tolerance (remapping off) and a singular F_remap never flag.
        assert!(!stretched(&f, &r, f64::INFINITY));
        assert!(!stretched(&f, &diag(0.0, 1.0, 1.0), 0.2));
    }

    proptest::proptest! {
        /// The square-root-free shortcut of [`stretched`] gives the full test's answer, also for
        /// stretches within rounding of the tolerance's edge.
        #[test]
        fn the_remap_flag_shortcut_agrees_with_the_full_test(
            t1 in -3.2f64..3.2, t2 in -3.2f64..3.2, tol in 0.01f64..1.5,
            e1 in -1e-9f64..1e-9, e2 in -0.5f64..0.5, side in 0usize..4,
        ) {
            let full = |f: &Mat3, fr: &Mat3, tol: f64| {
                let inv = fr.fixed_view::<2, 2>(0, 0).into_owned().try_inverse().unwrap();
                let r2 = f.fixed_view::<2, 2>(0, 0) * inv;
                let c = r2.transpose() * r2;
                let (m, q) = (0.5 * (c[(0, 0)] + c[(1, 1)]), 0.5 * (c[(0, 0)] - c[(1, 1)]));
                let r = (q * q + c[(0, 1)] * c[(0, 1)]).sqrt();
                [m + r, m - r].iter().any(|&l| (l.max(0.0).sqrt() - 1.0).abs() > tol)
            };
            let rot = |t: f64| Mat3::new(t.cos(), -t.sin(), 0.0, t.sin(), t.cos(), 0.0, 0.0, 0.0, 1.0);
            let diag = |a: f64, b: f64| Mat3::new(a, 0.0, 0.0, 0.0, b, 0.0, 0.0, 0.0, 1.0);
            // One stretch at the edge (within 1e-9), the other anywhere around it.
            let edge = if side % 2 == 0 { 1.0 + tol } else { (1.0 - tol).max(1e-3) };
            let s1 = edge * (1.0 + e1);
            let s2 = if side < 2 { s1 * (1.0 + e2) } else { 1.0 + e2 * tol };
            let fr = diag(1.1, 0.9) * rot(0.3);
            let f = rot(t1) * diag(s1, s2.max(1e-3)) * rot(t2) * fr;
            proptest::prop_assert_eq!(stretched(&f, &fr, tol), full(&f, &fr, tol));
        }
    }
}
