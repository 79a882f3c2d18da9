//! Quasi-static solution: every load increment driven to equilibrium by Newton's method.
//!
//! The explicit step of [`crate::integrator`] answers a static question by dynamics in physical
//! time; this module answers it at the speed of equilibrium. An increment from `t_n` to `t_{n+1}`
//! (the scene law, or a co-simulation input, at `t_{n+1}`) is solved in an updated Lagrangian frame
//! on the configuration `n`, with the LME functions of Algorithm 2 held at `x_p^n` within the
//! increment, exactly as one explicit step holds them:
//!
//! * kinematics: `l_p = sum_a du_a (x) grad N_a(x_p^n)`, `dF = I + l_p` (hoop `dF33 = r_{n+1} / r_n`
//!   in axisymmetry), `F_{n+1} = dF F_n` (Algorithm 2 step 3), F-bar over the patches (eq. 11-13);
//! * stress: the material update from the history at `n` ([`crate::material::Material::update`]),
//!   with the increment's physical duration for Perzyna's rate;
//! * forces: `f_a = sum_p V0_p J_p sigma~_p dF^-T grad N_a(x_p^n)`, i.e. `v sigma~ grad N_a(x_p^{n+1})`
//!   with the gradients of the moved functions (`grad_{n+1} = dF^-T grad_n`), `sigma~` the F-bar
//!   stress of [`crate::integrator::Model`]'s assembly (pressure on the point's own volume), plus
//!   the hoop term, the cell stabilisation and a rigid base's penalty;
//! * equilibrium: `f_int - f_ext = 0` on every free component; inertia is left out (gravity,
//!   tractions and rigid loads stay as loads). Mass-proportional damping has no meaning here and
//!   is not applied.
//!
//! The tangent is consistent: the material tangent of every point comes from forward differences
//! of its own update (4 to 6 extra updates per point and iteration: the in-plane `l`, the hoop
//! stretch, the patch Jacobian), and the rest (the F-bar coupling of a patch, the push-forward of
//! the gradients, the hoop term, the stabilisation, the base penalty) is differentiated exactly.
//! Differencing the material keeps every model of [`crate::material`] (return mappings of J2 and
//! Drucker-Prager, Perzyna, Neo-Hookean) on one code path; its error is about 1e-7 of the tangent,
//! so Newton stays quadratic to the tolerances used here (checked against central differences of
//! the residual in this module's tests).
//!
//! The linear systems are solved by [`crate::linear_solve`]: GMRES on the tangent itself,
//! preconditioned by the `L D L^T` factor of its symmetric part, with faer's sparse LU (partial
//! pivoting; the F-bar and non-associated Drucker-Prager tangents are not symmetric) where that
//! factor does not exist or the iteration does not converge. The tangent's pattern, the block
//! indices of the points' terms and the symbolic factorisations are kept from one increment to
//! the next while no support changed (no remap or widening since: `Model::supports_generation`)
//! and the equations are the same; Cook's membrane at 32 divisions spent 1.4 s of 11 s building
//! them afresh every increment. A modified Newton that kept the numeric LU while the residual
//! fell fourfold per iteration saved 4% on footing_vm at 30 divisions: not kept. Where loads
//! drive an increment (no prescribed motion: Cook's membrane, a rigid base), the linear
//! predictor solves with the last increment's factor instead of a fresh tangent at the start:
//! on Cook's membrane at 32 divisions one tangent and one factorisation fewer per increment for
//! the same number of iterations, the tip unchanged to 3e-7 relative.
//!
//! Tried (2026-12-25, not kept): viscous stabilisation of the increments, as Abaqus's automatic
//! stabilisation does it: nodal dampers `c m_a du_a / dt` in the residual and `c m_a / dt` on the
//! tangent's diagonal, `c` set so that they dissipate a fraction of the first increment's
//! internal work. On footing_dp at 64 divisions the two increments that are cut stall at a
//! relative residual of 0.15-0.19 for eight iterations, with line-search steps of 1e-3 to 8e-3
//! of the correction, whose largest component (0.5 to 3.8 m) is the surface node just beyond the
//! footing's edge (heaved by 4 cm): a nearly singular tangent there. With the fraction 2e-4 the
//! run took 110 iterations and one cut against 120 and two (16.1 s against 15.7 s), but the peak
//! moved by +0.21% for a dissipation of 0.07% of the internal work (the dampers resist the whole
//! mechanism's motion); 2e-3: 129 iterations, the peak +1.25%. The number of iterations follows
//! the plastic path, not the increments: 114 / 121 / 120 iterations with 10 / 14 / 20
//! increments.
//!
//! After convergence the increment is committed and Algorithm 2's remapping and LME update run at
//! the new positions, as between two explicit steps. An increment that does not converge is cut
//! in half (the state is untouched by a failed attempt), up to [`Newton::max_cuts`] times; then it
//! stops with [`StepError::NoEquilibrium`], naming the load time and the last equilibrium. A load
//! above the soil's capacity under load control ends there, never in an endless loop.

use crate::fbar;
use crate::integrator::{point_increment, stretched, Model, StepError, StepReport};
use crate::linear_solve::{Factored, Structure};
use crate::material::{Material, MaterialError, PlasticHistory, UpdateInput};
use crate::rigid_footing::solve_loaded;
use crate::{Mat3, Vec2};
use faer::prelude::*;
use faer::sparse::Pair;
use rayon::prelude::*;
use std::sync::Arc;

/// How a run advances in time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Explicit dynamics in physical time (Algorithm 2). The default.
    #[default]
    Dynamic,
    /// Load increments driven to equilibrium by Newton's method (this module).
    QuasiStatic,
}

/// Newton settings of the quasi-static mode.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Newton {
    /// Convergence: `|f_int - f_ext|` on the free components, over the larger of `|f_ext|` and
    /// `|f_int|` on all components (reactions included), at most this; and the last correction at
    /// most `sqrt(tolerance)` of the increment's displacement, or `tolerance` of the state's (a
    /// held load), or the residual at most 1e-2 of the tolerance. Default 1e-4 (Anura3D's default is 1e-2): under perfect plasticity points that
    /// sit on the yield surface switch between elastic and plastic from one iteration to the
    /// next, and the residual then stalls at a few 1e-6 (footing_vm, 40 divisions) to 3e-5 (80
    /// divisions, at u = 10 mm). An out-of-balance force of 1e-4 of the reaction moves the load
    /// by about as much.
    pub tolerance: f64,
    /// Iterations per attempt before the increment is cut. Default 25.
    pub max_iterations: u32,
    /// Halvings of an increment before the solver gives up. Default 12.
    pub max_cuts: u32,
}

impl Default for Newton {
    fn default() -> Self {
        Self { tolerance: 1e-4, max_iterations: 25, max_cuts: 12 }
    }
}

/// What the last quasi-static advance did.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IncrementReport {
    /// Newton iterations, summed over the sub-increments.
    pub iterations: u32,
    /// Relative residual reached by the last sub-increment.
    pub residual: f64,
    /// Sub-increments taken (1 without cutting).
    pub sub_increments: u32,
    /// Halvings needed.
    pub cuts: u32,
    /// `dR/du` of the prescribed motion [`Model::tangent_of`] \[N/m per m, modelled part, along its
    /// component\]:
    /// from the converged tangent where the motion acts on nodes, else the secant of the last
    /// increment (a rigid base). NaN before the first increment.
    pub stiffness: f64,
    /// `dF/du` of the first rigid load's degree of freedom \[N/m per m, modelled part\], from
    /// the converged tangent; NaN without one.
    pub rigid_stiffness: f64,
    /// Displacement of the motion [`Model::tangent_of`] at the state \[m\] (for the base's secant).
    pub motion_u: f64,
}

/// What the quasi-static mode did over a whole run (the CLI's summary).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NewtonTotals {
    /// Converged increments (sub-increments included).
    pub increments: u64,
    /// Newton iterations, the failed attempts' included.
    pub iterations: u64,
    /// Halvings of an increment.
    pub cuts: u64,
    /// The largest relative residual an increment converged at.
    pub max_residual: f64,
}

/// Forward-difference step of the material tangent (dimensionless inputs of order 1).
const FD_STEP: f64 = 1e-7;
/// The fixed point of the trial's `J^p` ([`Frame::jp`]) holds where no point's changes by more
/// than this in a pass. The pressure that 1e-10 would leave (the bulk modulus times it: 8 mPa on
/// footing_dp's 83 MPa) is already far below Newton's tolerance, but it is noise in a difference
/// quotient of the residual (the tangent test's 1e-8 m step read 8e-4 against 3e-5).
const JP_TOLERANCE: f64 = 1e-12;
/// Passes of that fixed point at most per evaluation (footing_dp at 64 divisions: median 6).
const JP_PASSES: usize = 40;
/// Residual evaluations of one Newton iteration's line search at most ([`Model::line_search`]):
/// the step falls to 2^-11 of the correction.
const LINE_SEARCH_TRIALS: usize = 12;

/// The response of one material point to a trial increment.
#[derive(Debug, Clone, Default)]
struct PointEval {
    /// `[P00, P01, P10, P11, h]`: nominal stress on config n times V0 (`f_a,i = P_ij G_a,j`) and the
    /// hoop force density (`f_a,x += h N_a`).
    out: [f64; 5],
    /// `out` without the patch pressure: the base of the forward differences of `tan`.
    out0: [f64; 5],
    /// `d out / d [l00, l01, l10, l11, dF33, J*]`.
    tan: [[f64; 6]; 5],
    /// `d det F^p / d [l00, l01, l10, l11, dF33, J*]`: the plastic volume ratio's sensitivity,
    /// for the tangent of the implicit `J*` (dilatant flow; [`Model::assemble_points`]).
    tjp: [f64; 6],
    /// `V0 q` of the point's Kirchhoff volumetric mean ([`fbar::volumetric_mean`]) and its
    /// derivatives: the point's share of its patch's pressure ([`fbar::patch_pressures`]).
    qv: f64,
    tq: [f64; 6],
    /// `d out / d p_c` of the patch pressure `p_c` (the point's `v0 J dF^-T` and hoop term:
    /// `out` holds `p_c` times it) and its derivatives.
    geo: [f64; 5],
    tgeo: [[f64; 6]; 5],
    sigma: Mat3,
    hist: PlasticHistory,
    f: Mat3,
    j: f64,
    x: Vec2,
    /// `dF^-T` (in-plane) and `dF33` of the trial.
    dfit: nalgebra::Matrix2<f64>,
    d33: f64,
}

/// A residual evaluation of a trial ([`Model::residual_at`]): `f_int - f_ext`, the point
/// responses, the force scale and what the tangent needs.
type Residual = (Vec<Vec2>, Vec<PointEval>, f64, TangentInputs);

/// What a residual evaluation ([`Model::residual_at`]) leaves for its tangent
/// ([`Model::tangent_at`]).
struct TangentInputs {
    /// Every point's in-plane `dF - I` and displacement of the trial.
    kin: Vec<(nalgebra::Matrix2<f64>, Vec2)>,
    /// Every point's trial `J` and `dF33`.
    jt: Vec<(f64, f64)>,
    /// The patch Jacobians `J*` and the points' shares `c_p` of them.
    jstar: Vec<f64>,
    cpt: Vec<f64>,
    /// Every patch's pressure and volume (empty without F-bar).
    pvol: Vec<(f64, f64)>,
    /// Whether `J*` was iterated with the points' `J^p` (dilatant flow).
    implicit: bool,
}

/// What [`Model::respond`] gives of a point.
struct Response {
    /// `out` of [`PointEval`] without the patch pressure.
    out: [f64; 5],
    geo: [f64; 5],
    qv: f64,
    sigma: Mat3,
    hist: PlasticHistory,
    f: Mat3,
    j: f64,
    dfit: nalgebra::Matrix2<f64>,
}

/// The linearisation of the implicit patch Jacobians of one patch (points `pp`): with
/// `J*_i = v J^p_i / W`, `W = sum_q V0_q J^p_q`, `J^p_i = g_i(l_i, F33_i, J*_i)` and
/// `s_i = dg_i / dJ*_i`,
/// `dJ*_i (1 - (v/W) s_i) + (J*_i/W) sum_q V0_q s_q dJ*_q = c_i dv + (v/W) a_i - (J*_i/W) sum_q V0_q a_q`
/// (`c_i = J^p_i / W`, `a_q` the direct part of `dJ^p_q`). Returns `gamma = A^-1 c` and
/// `Gamma_iq = (v/W) (A^-1)_iq - (A^-1 J*)_i V0_q / W` (row-major), so that
/// `dJ*_i = gamma_i dv + sum_q Gamma_iq a_q`; `None` where `A` is singular.
fn implicit_jstar(
    pp: &[u32],
    evals: &[PointEval],
    vol0: &[f64],
    cpt: &[f64],
    jstar: &[f64],
) -> Option<(Vec<f64>, Vec<f64>)> {
    let n = pp.len();
    let q0 = pp[0] as usize;
    // J*_i = v c_i for every point of the patch, so the patch volume is v = J*_i / c_i.
    let v = jstar[q0] / cpt[q0];
    let w: f64 = pp.iter().map(|&q| vol0[q as usize] * evals[q as usize].hist.fp.determinant()).sum();
    let vw = v / w;
    let mut a = nalgebra::DMatrix::<f64>::zeros(n, n);
    for (i, &qi) in pp.iter().enumerate() {
        let qi = qi as usize;
        for (k, &qk) in pp.iter().enumerate() {
            let qk = qk as usize;
            a[(i, k)] = jstar[qi] / w * vol0[qk] * evals[qk].tjp[5];
        }
        a[(i, i)] += 1.0 - vw * evals[qi].tjp[5];
    }
    let minv = a.try_inverse()?;
    let c = nalgebra::DVector::from_iterator(n, pp.iter().map(|&q| cpt[q as usize]));
    let js = nalgebra::DVector::from_iterator(n, pp.iter().map(|&q| jstar[q as usize]));
    let gamma = &minv * c;
    let mj = &minv * js;
    let mut big = vec![0.0; n * n];
    for i in 0..n {
        for q in 0..n {
            big[i * n + q] = vw * minv[(i, q)] - mj[i] * vol0[pp[q] as usize] / w;
        }
    }
    Some((gamma.iter().copied().collect(), big))
}

/// Block (2x2 per node pair) sparsity of the tangent, column-major: for column node `b`,
/// `rows[start[b]..start[b+1]]` are its row nodes, sorted.
#[derive(Debug, Clone, Default, PartialEq)]
struct Pattern {
    start: Vec<usize>,
    rows: Vec<u32>,
}

impl Pattern {
    #[inline]
    fn find(&self, a: usize, b: usize) -> usize {
        let s = &self.rows[self.start[b]..self.start[b + 1]];
        self.start[b] + s.binary_search(&(a as u32)).expect("node pair in the tangent's pattern")
    }
}

/// Everything an increment holds fixed: the pattern, the equation numbers, the symbolic LU.
struct Frame {
    /// The pattern and the block indices of the points' terms.
    topo: Arc<Topology>,
    /// Equation of every node component (-1: prescribed or inactive).
    eq: Vec<[isize; 2]>,
    neq: usize,
    /// The symbolic factorisations of the tangent ([`crate::linear_solve`]).
    structure: Structure,
    /// Nodes whose component is prescribed, the prescribed increment there.
    du_presc: Vec<Vec2>,
    f_ext: Vec<Vec2>,
    /// Plastic volume ratio `det F^p` of every point at the start of the increment: the first
    /// guess of the `J^p` that F-bar's `J*` uses ([`fbar::point_jacobians`]). Under dilatant flow
    /// the residual takes `J*` with the `J^p` of the trial itself, a fixed point per evaluation
    /// ([`Model::evaluate_with`]), and the tangent its linearisation ([`implicit_jstar`]): `J^p`
    /// backward in time like the return mapping. Held at the start value, as one explicit step
    /// holds it, it is an increment-size effect that the explicit steps do not have: footing_dp at
    /// 16 divisions, 20 increments, read a peak of -1.06% against the dynamic run's +0.83%
    /// (-1.14% with 80 increments, -0.10% with 320), and cut its increments 81 times. Implicit: +1.09 /
    /// +0.95 / +0.89% with 20 / 40 / 80 increments, no cut, 13x faster. Following the last
    /// iterate's `J^p` without its tangent made Newton stall near the peak.
    jp: Vec<f64>,
    /// The `J^p` of the last evaluation's fixed point (empty before the first): the next
    /// evaluation starts from it (Newton's iterates are close; from [`Frame::jp`] the fixed point
    /// took 10 to 13 passes on footing_dp).
    jp_guess: std::sync::Mutex<Vec<f64>>,
    /// The smallest force scale of the convergence test \[N/m\]: 1e-8 of the stiffest p-wave
    /// modulus times the model's size, so that an unloaded state (a held zero settlement) is in
    /// equilibrium at round-off instead of chasing a relative residual of nothing.
    force_floor: f64,
}

impl Frame {
    /// Whether a prescribed motion drives the increment (else loads alone do).
    fn driven(&self) -> bool {
        self.du_presc.iter().any(|d| d.norm_squared() > 0.0)
    }
}

/// The rigid footing's condensed tangent at a converged increment
/// ([`Model::footing_tangent`]).
struct FootingTangent {
    /// `d(V, H, M) / d(w, u, theta)`.
    k: [[f64; 3]; 3],
    /// The free nodes' linear response to a unit step of each active degree of freedom `j`,
    /// `-K_ff^-1 K_fp e_j`: it carries a step of the loaded displacements into the soil, so that
    /// the next equilibrium iteration starts from the linear prediction instead of a footing
    /// moved under a soil held still (footing_vhm, V held at 0.75 V_ult, 32 graded divisions:
    /// a first residual of 0.5 to 0.75 at every outer iteration, and a stall).
    responses: Vec<(usize, Vec<Vec2>)>,
}

impl FootingTangent {
    /// `du` moved by the linear response to the steps `step` of the components `loaded`.
    fn carry(&self, du: &[Vec2], loaded: &[usize], step: &[f64]) -> Vec<Vec2> {
        let mut w = du.to_vec();
        for (&i, &d) in loaded.iter().zip(step) {
            if let Some((_, z)) = self.responses.iter().find(|(j, _)| *j == i) {
                for (wa, za) in w.iter_mut().zip(z) {
                    *wa += za * d;
                }
            }
        }
        w
    }
}

/// The tangent's block pattern and the block indices of the points' terms in it.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Topology {
    pattern: Pattern,
    /// Union of the supports of every patch, sorted.
    patch_nodes: Vec<Vec<u32>>,
    /// Points of every patch.
    patch_points: fbar::PatchPoints,
    /// Block index of every (row, column) pair of a point's support, `ib * n + ia` (without
    /// F-bar; empty with it).
    direct: Vec<Vec<u32>>,
    /// Block index of every (row, column) pair of a patch's support, `ia * m + ib` (F-bar).
    patch_idx: Vec<Vec<u32>>,
    /// Position of every support node of a point in its patch's support (F-bar).
    patch_pos: Vec<Vec<u32>>,
    /// Block indices of the cell stabilisation's tangent of every point, in the order in which
    /// [`Model::stabilization_qs`] adds to them (empty without the stabilisation).
    stab_idx: Vec<Vec<u32>>,
    /// For each of the first [`Model::stabilization_qs`] adds of a point (the cell's rows), the
    /// position of its column among the columns that point's stabilisation touches.
    stab_pos: Vec<Vec<u32>>,
}

/// The symbolic part of a frame, kept between increments while the pattern holds.
#[derive(Debug, Clone)]
pub(crate) struct SymbolicCache {
    /// [`Model`]'s support generation the topology was built at.
    generation: u64,
    topology: Arc<Topology>,
    eq: Vec<[isize; 2]>,
    structure: Structure,
    /// The factor of the last converged increment's tangent, on this topology and these
    /// equations: the predictor of a load-driven increment (see [`Model::newton`]).
    factor: Option<Arc<Factored>>,
}

/// A converged Newton solve of one increment (not yet committed).
struct Solved {
    du: Vec<Vec2>,
    /// `f_int - f_ext` at the converged state on every component (the support forces on the
    /// prescribed ones).
    r: Vec<Vec2>,
    /// The tangent at the converged state; empty where nobody reads it (see [`Model::newton`]).
    k: Vec<[f64; 4]>,
    evals: Vec<PointEval>,
    /// A factorisation of the tangent of the last iteration, if any was made.
    lu: Option<Factored>,
    iterations: u32,
    res_norm: f64,
}

/// Equilibrium iterations on a rigid footing's load-controlled degrees of freedom
/// ([`crate::rigid_footing`]) per increment before it is cut: each is a Newton solve of the soil
/// with the footing's displacements held, then a step of the loaded ones by the condensed tangent.
pub const MAX_FOOTING_ITERATIONS: u32 = 12;

/// A failed attempt: why (for the message) and how far it got.
struct Failure {
    iterations: u32,
    residual: f64,
    reason: String,
}

impl Model {
    /// Quasi-static advance to `t1` \[s\]: one increment, cut in halves where Newton fails.
    /// `set_load(model, t)` sets the loads of the time `t` before every attempt (a co-simulation
    /// sets its input there; a scene run's laws need nothing). Runs on a worker of rayon's pool,
    /// as an explicit step does ([`Model::step`]).
    pub fn advance_quasi_static(
        &mut self,
        t1: f64,
        set_load: impl FnMut(&mut Model, f64) + Send,
    ) -> Result<IncrementReport, StepError> {
        rayon::scope(|_| self.advance_quasi_static_here(t1, set_load))
    }

    fn advance_quasi_static_here(
        &mut self,
        t1: f64,
        mut set_load: impl FnMut(&mut Model, f64),
    ) -> Result<IncrementReport, StepError> {
        if !(t1.is_finite() && t1 > self.time) {
            return Err(StepError::InvalidTimeStep { dt: t1 - self.time });
        }
        let newton = self.settings.newton;
        let mut report = IncrementReport {
            stiffness: self.qs.stiffness,
            motion_u: self.qs.motion_u,
            rigid_stiffness: self.qs.rigid_stiffness,
            ..Default::default()
        };
        let mut size = t1 - self.time;
        while self.time < t1 {
            let target = if self.time + size >= t1 * (1.0 - 1e-14) { t1 } else { self.time + size };
            set_load(self, target);
            match self.increment_to(target) {
                Ok((iterations, residual, (stiffness, rigid))) => {
                    let t = &mut self.qs_totals;
                    t.increments += 1;
                    t.iterations += u64::from(iterations);
                    t.max_residual = t.max_residual.max(residual);
                    report.iterations += iterations;
                    report.residual = residual;
                    report.stiffness = stiffness;
                    report.rigid_stiffness = rigid;
                    report.motion_u =
                        self.tangent_of.and_then(|i| self.prescribed.get(i)).map_or(f64::NAN, |p| p.at(self.time).0);
                    self.qs.stiffness = stiffness;
                    self.qs.motion_u = report.motion_u;
                    report.sub_increments += 1;
                    // Grow back after a cut that worked.
                    size = (size * 2.0).min(t1 - self.time);
                }
                Err(f) => {
                    self.qs_totals.iterations += u64::from(f.iterations);
                    self.qs_totals.cuts += 1;
                    report.iterations += f.iterations;
                    report.cuts += 1;
                    if report.cuts > newton.max_cuts {
                        return Err(StepError::NoEquilibrium {
                            step: self.step + 1,
                            time: target,
                            last_time: self.time,
                            iterations: f.iterations,
                            residual: f.residual,
                            cuts: report.cuts - 1,
                            reason: f.reason,
                            hint: if self.rigid.is_empty()
                                && self.tractions.is_empty()
                                && !self.footing.as_ref().is_some_and(|f| f.has_load_control())
                            {
                                "under displacement control: the equilibrium path jumps (a snap-through, such as soil released \
                                 round a footing's corner) or the state has no equilibrium near the last one"
                            } else {
                                "under load control: a load above the capacity"
                            },
                        });
                    }
                    size *= 0.5;
                }
            }
        }
        self.qs = report;
        Ok(report)
    }

    /// One attempt of one increment to `t1`; the model is changed only on success (a failed
    /// attempt leaves the rigid footing's load-controlled displacements as they were).
    fn increment_to(&mut self, t1: f64) -> Result<(u32, f64, (f64, f64)), Failure> {
        let saved = self.footing.as_ref().map(|f| f.q_load);
        let out = self.increment_attempt(t1);
        if out.is_err() {
            if let (Some(f), Some(q)) = (self.footing.as_mut(), saved) {
                f.q_load = q;
            }
        }
        out
    }

    fn increment_attempt(&mut self, t1: f64) -> Result<(u32, f64, (f64, f64)), Failure> {
        let dt = t1 - self.time;
        let loaded = self.footing.as_ref().map(|f| f.loaded()).unwrap_or_default();
        if !loaded.is_empty() {
            self.predict_footing(t1, &loaded);
        }
        let mut warm: Option<Vec<Vec2>> = None;
        let mut total = 0u32;
        let mut outer = 0u32;
        // The last step of the loaded displacements, and the soil's converged increment before
        // it: where the soil has no equilibrium at a step (it overshoots into an inadmissible
        // state near the capacity), the step is halved from there, up to 4 times.
        let mut last: Option<(Vec<f64>, Vec<Vec2>, FootingTangent)> = None;
        let mut halvings = 0u32;
        loop {
            let frame = self.frame(t1)?;
            // The last increment's factor holds while the topology and the equations are its own.
            let lagged = self
                .qs_symbolic
                .take()
                .filter(|c| Arc::ptr_eq(&c.topology, &frame.topo) && c.eq == frame.eq)
                .and_then(|c| c.factor);
            self.qs_symbolic = Some(SymbolicCache {
                generation: self.supports_generation,
                topology: frame.topo.clone(),
                eq: frame.eq.clone(),
                structure: frame.structure.clone(),
                factor: lagged,
            });
            let mut solved = match self.newton(&frame, t1, dt, warm.take()) {
                Ok(s) => s,
                Err(mut f) => {
                    f.iterations += total;
                    total = f.iterations;
                    match last.as_mut() {
                        Some((step, du, kt)) if halvings < 4 => {
                            halvings += 1;
                            let fo = self.footing.as_mut().expect("a footing with loads");
                            for (&i, d) in loaded.iter().zip(step.iter_mut()) {
                                *d *= 0.5;
                                fo.q_load[i] -= *d;
                            }
                            warm = Some(kt.carry(du, &loaded, step));
                            continue;
                        }
                        _ => return Err(f),
                    }
                }
            };
            total += solved.iterations;
            // The reported tangent is that of the converged state: it is factored afresh where
            // someone reads it ([`Model::reads_tangent`]). Where nobody does, Newton kept no
            // converged tangent (`solved.k` is empty) and nothing is factored. (Until 2026-12-24 an
            // increment that converged without a Newton iteration factored that empty tangent:
            // both precisions failed, the structure's single-precision factors were marked as
            // failed and a sparse LU of zeros was made; Cook's membrane at 32 divisions did so in
            // 17 of its 41 increments.) The last iteration's factor is the next load-driven
            // increment's predictor either way (the CLI and a co-simulation take the same path).
            let newton_lu = solved.lu.take().map(Arc::new);
            let lu = if self.reads_tangent() { Some(Arc::new(factor(&frame, &solved.k)?)) } else { None };
            let condensed = lu.as_ref().and_then(|lu| self.footing_tangent(&frame, lu, &solved.k, &solved.r, t1));
            let tangent = condensed.as_ref().map(|c| c.k);
            if let Some(step) = self.footing_correction(&frame, &solved, &tangent, &loaded, t1)? {
                outer += 1;
                if outer > MAX_FOOTING_ITERATIONS {
                    return Err(Failure {
                        iterations: total,
                        residual: solved.res_norm,
                        reason: format!(
                            "the rigid footing's loads were not reached in {MAX_FOOTING_ITERATIONS} equilibrium \
                             iterations of its degrees of freedom"
                        ),
                    });
                }
                let f = self.footing.as_mut().expect("a footing with loads");
                for (&i, d) in loaded.iter().zip(&step) {
                    f.q_load[i] += d;
                }
                let kt = condensed.expect("a footing tangent where its loads are corrected");
                warm = Some(kt.carry(&solved.du, &loaded, &step));
                last = Some((step, solved.du, kt));
                halvings = 0;
                continue;
            }
            if let (Some(f), Some(t)) = (self.footing.as_mut(), tangent) {
                f.tangent = t;
                f.q_state = f.q_at(t1).0;
            }
            let stiffness =
                lu.as_ref().map_or((f64::NAN, f64::NAN), |lu| self.stiffnesses(&frame, lu, &solved.k, &solved.du, t1));
            self.qs_last_dt = dt;
            let (res_norm, iterations) = (solved.res_norm, total);
            self.commit(&frame, &solved.du, &solved.r, solved.evals, t1, dt).map_err(|e| Failure {
                iterations,
                residual: res_norm,
                reason: e.to_string(),
            })?;
            // Converged without an iteration: the lagged factor stays. A driven increment keeps
            // none, a factor being the largest object of the solve (footing_vm at 160 divisions:
            // hundreds of MB for a predictor it never uses).
            if let Some(c) = self.qs_symbolic.as_mut() {
                if frame.driven() {
                    c.factor = None;
                } else if let Some(l) = newton_lu {
                    c.factor = Some(l);
                }
            }
            return Ok((iterations, res_norm, stiffness));
        }
    }

    /// Whether someone reads the converged tangent: a co-simulation's footing stiffness
    /// ([`Model::tangent_of`]), a rigid load's compliance, a load-controlled footing.
    fn reads_tangent(&self) -> bool {
        self.tangent_of.is_some() || !self.rigid.is_empty() || self.footing.is_some()
    }

    /// Newton's method on the increment to `t1` of the frame, from the predictor (or from `warm`,
    /// a converged increment of the same step whose prescribed components are then replaced by
    /// the frame's): the converged increment, its residual and tangent, the point responses.
    fn newton(&self, frame: &Frame, t1: f64, dt: f64, warm: Option<Vec<Vec2>>) -> Result<Solved, Failure> {
        let nn = self.nodes.x.len();
        let tol = self.settings.newton.tolerance;
        let max_it = self.settings.newton.max_iterations;
        // Predictor: the tangent at the converged state carries the prescribed increment into the
        // free components.
        // Predictor. Where a prescribed motion drives the increment (a footing's settlement), the
        // last increment scaled to this one's length: it carries the plastic mechanism that the
        // tangent at the start does not know yet (footing_vm, 20 divisions: half the iterations
        // of the linear predictor). Where loads drive it, the linear predictor: the tangent at
        // the converged state (Cook's membrane at nu = 0.49999: half the iterations of the
        // secant, which overshoots the volume change).
        let mut du = frame.du_presc.clone();
        let driven = frame.driven();
        // The secant's scale: this increment's prescribed motion against the last one's, in the
        // least-squares sense over the prescribed components. Equal time increments are not equal
        // steps under a quadratic or smooth law (footing_vm's quadratic settlement: the second
        // increment is three times the first; scaled by the time instead, its secant started at a
        // residual of 0.58 against 0.012 for the linear predictor). Where the motion reverses or
        // the last increment did not move the prescribed components, the linear predictor.
        let (mut along, mut last) = (0.0, 0.0);
        for (a, e) in frame.eq.iter().enumerate() {
            for c in 0..2 {
                if e[c] < 0 {
                    along += du[a][c] * self.nodes.du[a][c];
                    last += self.nodes.du[a][c] * self.nodes.du[a][c];
                }
            }
        }
        let scale = if last > 0.0 { along / last } else { 0.0 };
        let secant = self.qs_last_dt > 0.0 && driven && scale > 0.0;
        // The residual of the next iterate where it was evaluated already (the secant's check, the
        // line search's accepted trial): evaluated again, it would give the same answer.
        let mut pending: Option<Residual> = None;
        let mut lu;
        if let Some(w) = warm {
            for a in 0..nn {
                for c in 0..2 {
                    if frame.eq[a][c] >= 0 {
                        du[a][c] = w[a][c];
                    }
                }
            }
            lu = None;
        } else if secant && {
            // The secant, unless it starts further from equilibrium than the soil held still: the
            // last increment's pattern need not be this one's (a footing whose vertical load was
            // ramped and is now held while it is pushed sideways: the secant carries on
            // settling the soil under a footing that no longer settles).
            let mut ds = du.clone();
            for a in 0..nn {
                for c in 0..2 {
                    if frame.eq[a][c] >= 0 {
                        ds[a][c] = self.nodes.du[a][c] * scale;
                    }
                }
            }
            // The chosen one's evaluation is the first iteration's residual.
            let better = self.footing.is_none() || {
                let (a, b) = (self.residual_at(frame, &ds, t1, dt).ok(), self.residual_at(frame, &du, t1, dt).ok());
                let norm = |e: &Option<Residual>| e.as_ref().map_or(f64::INFINITY, |e| free_norm(frame, &e.0));
                let better = norm(&a) <= norm(&b);
                pending = if better { a } else { b };
                better
            };
            if better {
                du = ds;
            }
            better
        } {
            lu = None;
        } else if let Some(l) = self.qs_symbolic.as_ref().and_then(|c| c.factor.as_ref()).filter(|_| !driven) {
            // Loads drive the increment: the linear predictor with the last increment's
            // tangent, already factored (Cook's membrane at 32 divisions: one tangent and one
            // factorisation fewer per increment, the same iterations).
            let zero = vec![Vec2::zeros(); nn];
            let r0 = self.evaluate_with(frame, &zero, t1, dt, false)?.0;
            let d = solve(frame, l, &r0);
            for a in 0..nn {
                du[a] -= d[a];
            }
            lu = None;
        } else {
            let zero = vec![Vec2::zeros(); nn];
            let (r0, k0, _, _) = self.evaluate(frame, &zero, t1, dt)?;
            let kd = matvec(&frame.topo.pattern, &k0, &du);
            let rhs: Vec<Vec2> = r0.iter().zip(&kd).map(|(a, b)| a + b).collect();
            let l = factor(frame, &k0)?;
            let d = solve(frame, &l, &rhs);
            for a in 0..nn {
                du[a] -= d[a];
            }
            lu = Some(l);
        }
        let (mut r, mut evals);
        let mut res_norm;
        let mut iterations = 0;
        let mut last_corr = f64::INFINITY;
        let mut history: Vec<f64> = Vec::new();
        let with_iterations = |mut f: Failure, iterations: u32| {
            f.iterations = iterations;
            f
        };
        // The converged tangent only where someone reads it (the footing's stiffness and its
        // tangent, a rigid load's compliance): it does not steer the next increment.
        let read_tangent = self.reads_tangent();
        let k = loop {
            let (r1, e1, s1, inputs) = match pending.take() {
                Some(e) => e,
                None => self.residual_at(frame, &du, t1, dt).map_err(|f| with_iterations(f, iterations))?,
            };
            let scale = s1;
            (r, evals) = (r1, e1);
            res_norm = free_norm(frame, &r) / scale;
            // The correction against the increment (sqrt(tol) of it) or, where the increment is
            // nil (a held load), against the displacement of the state (tol of it).
            let du_norm = du.iter().map(|v| v.norm_squared()).sum::<f64>().sqrt();
            let u_norm = du
                .iter()
                .zip(self.nodes.x.iter().zip(&self.nodes.x0))
                .map(|(d, (x, x0))| (x + d - x0).norm_squared())
                .sum::<f64>()
                .sqrt();
            if !res_norm.is_finite() {
                return Err(Failure { iterations, residual: res_norm, reason: "non-finite residual".into() });
            }
            let converged = res_norm <= tol
                && (last_corr <= tol.sqrt() * du_norm || last_corr <= tol * u_norm || res_norm <= 1e-2 * tol);
            if converged && !read_tangent {
                break Vec::new();
            }
            let k =
                self.tangent_at(frame, &du, t1, dt, &mut evals, &inputs).map_err(|f| with_iterations(f, iterations))?;
            if converged {
                break k;
            }
            // Stagnation: no halving of the residual in 8 iterations; cutting is cheaper.
            history.push(res_norm);
            let stalled = history.len() > 8 && res_norm > 0.5 * history[history.len() - 9];
            if iterations >= max_it || stalled {
                return Err(Failure {
                    iterations,
                    residual: res_norm,
                    reason: if stalled {
                        format!("Newton stalled after {iterations} iterations")
                    } else {
                        format!("{max_it} Newton iterations (solver.max_iterations)")
                    },
                });
            }
            iterations += 1;
            // The last factor goes first: its buffers serve the new one ([`crate::linear_solve`]).
            drop(lu.take());
            let l = factor(frame, &k)?;
            let d = solve(frame, &l, &r);
            lu = Some(l);
            let (alpha, trial, evaluated) =
                self.line_search(frame, &du, &d, res_norm * scale, res_norm <= tol * 10.0, t1, dt);
            last_corr = alpha * d.iter().map(|v| v.norm_squared()).sum::<f64>().sqrt();
            du = trial;
            pending = evaluated;
        };
        Ok(Solved { du, r, k, evals, lu, iterations, res_norm })
    }

    /// The step length along the Newton correction `d` from `du` (whose residual norm is `r0`):
    /// the first of a backtracking sequence whose residual falls by Armijo's fraction, or, if none
    /// does in [`LINE_SEARCH_TRIALS`], the trial of the smallest residual. `accept` takes the full
    /// step (the residual is already at the tolerance's scale).
    ///
    /// Each trial halves the step. Where the tangent predicts a far softer state than the trial
    /// meets (a point that yields at the start and unloads along the step: footing_dp at 64
    /// divisions past its peak, where the correction moves the footing's corner node by twice
    /// the increment and the full step's residual is 230 times the start's), the descent lies at
    /// a hundredth of the step. Four halvings, as before, then took 1/16 of it unchecked and the
    /// residual grew six-fold: 307 Newton iterations and 12 cuts of the increment against 128 and
    /// 3 now. A safeguarded quadratic backtracking (Dennis and Schnabel: the minimiser of the
    /// parabola through `r0^2`, its Newton slope `-2 r0^2` and the trial's, within
    /// `[0.1, 0.5] alpha`) took 154 iterations there, and 137 against 103 on footing_vm at 40.
    #[allow(clippy::too_many_arguments)]
    fn line_search(
        &self,
        frame: &Frame,
        du: &[Vec2],
        d: &[Vec2],
        r0: f64,
        accept: bool,
        t1: f64,
        dt: f64,
    ) -> (f64, Vec<Vec2>, Option<Residual>) {
        let at = |alpha: f64| -> Vec<Vec2> { du.iter().zip(d).map(|(u, d)| u - d * alpha).collect() };
        let mut alpha = 1.0;
        if accept {
            return (alpha, at(alpha), None);
        }
        let mut best: Option<(f64, f64, Option<Residual>)> = None;
        for _ in 0..LINE_SEARCH_TRIALS {
            let trial = at(alpha);
            let eval = self.residual_at(frame, &trial, t1, dt).ok();
            let rn = eval.as_ref().map_or(f64::INFINITY, |e| free_norm(frame, &e.0));
            if rn <= r0 * (1.0 - 1e-4 * alpha) {
                return (alpha, trial, eval);
            }
            if rn.is_finite() && best.as_ref().is_none_or(|b| rn < b.1) {
                best = Some((alpha, rn, eval));
            }
            alpha *= 0.5;
        }
        match best {
            Some((a, _, eval)) => (a, at(a), eval),
            None => (alpha, at(alpha), None),
        }
    }

    /// The rigid footing's tangent `d(V, H, M) / d(w, u, theta)` at the converged increment:
    /// the tangent condensed on the footing's degrees of freedom,
    /// `K_ij = e_i^T (K_pp - K_pf K_ff^-1 K_fp) e_j` with `e_j = dx/dq_j` on its nodes, plus the
    /// geometric term of the moment's lever (see [`crate::rigid_footing::RigidFooting::geometric_stiffness`]). The other
    /// supports are held. `None` without a footing; the inactive rows and columns (a smooth base's
    /// `u`) are 0.
    fn footing_tangent(
        &self,
        frame: &Frame,
        lu: &Factored,
        k: &[[f64; 4]],
        r: &[Vec2],
        t1: f64,
    ) -> Option<FootingTangent> {
        let f = self.footing.as_ref()?;
        let nn = self.nodes.x.len();
        let (q, _, _) = f.q_at(t1);
        let modes: Vec<[Vec2; 3]> = (0..f.nodes.len()).map(|j| f.modes(j, q).0).collect();
        let mut out = [[0.0; 3]; 3];
        let mut responses = Vec::new();
        for j in f.active() {
            let mut e = vec![Vec2::zeros(); nn];
            for (m, &a) in modes.iter().zip(&f.nodes) {
                e[a as usize] = f.imposed(m[j]);
            }
            let ke = matvec(&frame.topo.pattern, k, &e);
            let z = solve(frame, lu, &ke);
            let kz = matvec(&frame.topo.pattern, k, &z);
            for i in f.active() {
                out[i][j] = modes
                    .iter()
                    .zip(&f.nodes)
                    .map(|(m, &a)| f.imposed(ke[a as usize] - kz[a as usize]).dot(&m[i]))
                    .sum();
            }
            // The soil's free response to a unit q_j: -K_ff^-1 K_fp e_j.
            responses.push((j, z.iter().map(|v| -v).collect()));
        }
        out[2][2] += f.geometric_stiffness(r, q);
        Some(FootingTangent { k: out, responses })
    }

    /// Under load control of a rigid footing: the step of its loaded displacements towards the
    /// target loads at `t1` (Newton with the condensed tangent), or `None` when the loads are
    /// reached: every `|Q_i - T_i|` at most a tolerance of the footing's load scale (the largest
    /// of `|V|`, `|H|`, `2 |M| / B` and the targets'), or the step at most a tolerance of the
    /// displacement (a rotation counts by its lever `B / 2`).
    fn footing_correction(
        &self,
        frame: &Frame,
        solved: &Solved,
        tangent: &Option<[[f64; 3]; 3]>,
        loaded: &[usize],
        t1: f64,
    ) -> Result<Option<Vec<f64>>, Failure> {
        let (Some(f), Some(kt)) = (self.footing.as_ref(), tangent) else { return Ok(None) };
        if loaded.is_empty() {
            return Ok(None);
        }
        let (q, _, _) = f.q_at(t1);
        let loads = f.loads(&solved.r, q);
        let target = f.target_loads(t1);
        let lever = [1.0, 1.0, 2.0 / f.width];
        let scale = (0..3).map(|i| loads[i].abs().max(target[i].abs()) * lever[i]).fold(frame.force_floor, f64::max);
        let res: Vec<f64> = loaded.iter().map(|&i| loads[i] - target[i]).collect();
        let tol = self.settings.newton.tolerance;
        if loaded.iter().zip(&res).all(|(&i, r)| r.abs() * lever[i] <= tol * scale) {
            return Ok(None);
        }
        let minus: Vec<f64> = res.iter().map(|r| -r).collect();
        let Some(step) = solve_loaded(kt, loaded, &minus) else {
            return Err(Failure {
                iterations: solved.iterations,
                residual: solved.res_norm,
                reason: "the rigid footing's tangent on its loaded degrees of freedom is singular (a load at the \
                         capacity)"
                    .into(),
            });
        };
        // A step below the tolerance of the footing's displacement: the loads are as close as the
        // soil's equilibrium resolves them.
        let size: f64 = loaded.iter().map(|&i| q[i].abs() / lever[i]).fold(0.0, f64::max);
        if loaded.iter().zip(step.iter()).all(|(&i, d)| d.abs() / lever[i] <= tol * size) {
            return Ok(None);
        }
        Ok(Some(step))
    }

    /// The loaded displacements' predictor of the increment to `t1`: the last converged tangent
    /// carries the change from the converged state (its loads and displacements) to the target
    /// loads and the prescribed displacements at `t1`, `K_LL dq_L = dT_L - K_LD dq_D` (nothing
    /// before the first tangent). It reads the state, not the laws at its time, so that a
    /// co-simulation that sets constant inputs gets the scene run's numbers.
    fn predict_footing(&mut self, t1: f64, loaded: &[usize]) {
        let l0 = self.footing_loads();
        let Some(f) = self.footing.as_mut() else { return };
        let kt = f.tangent;
        if !kt.iter().flatten().all(|v| v.is_finite()) {
            return;
        }
        let (q0, q1) = (f.q_state, f.q_at(t1).0);
        let l1 = f.target_loads(t1);
        let b: Vec<f64> = loaded
            .iter()
            .map(|&i| {
                f.active().filter(|j| !loaded.contains(j)).fold(l1[i] - l0[i], |b, j| b - kt[i][j] * (q1[j] - q0[j]))
            })
            .collect();
        if let Some(d) = solve_loaded(&kt, loaded, &b) {
            for (&i, d) in loaded.iter().zip(&d) {
                f.q_load[i] += d;
            }
        }
    }

    /// Pattern, equation numbers and symbolic factorisation of the increment to `t1`.
    fn frame(&self, t1: f64) -> Result<Frame, Failure> {
        let nn = self.nodes.x.len();
        let np = self.points.x.len();
        let n = &self.nodes;
        // Equations: free, active components; a rigid load's nodes share one per component.
        let mut eq = vec![[-1isize; 2]; nn];
        let mut neq = 0usize;
        let mut rigid_eq: Vec<Option<isize>> = vec![None; self.rigid.len()];
        let mut group = vec![[usize::MAX; 2]; nn];
        for (i, r) in self.rigid.iter().enumerate() {
            for &a in &r.nodes {
                group[a as usize][r.component] = i;
            }
        }
        for a in 0..nn {
            if n.mass[a] <= 0.0 {
                continue;
            }
            for c in 0..2 {
                if n.prescribed[a][c] {
                    continue;
                }
                let g = group[a][c];
                if g != usize::MAX {
                    eq[a][c] = *rigid_eq[g].get_or_insert_with(|| {
                        neq += 1;
                        (neq - 1) as isize
                    });
                } else {
                    eq[a][c] = neq as isize;
                    neq += 1;
                }
            }
        }
        // Prescribed increments.
        let mut du_presc = vec![Vec2::zeros(); nn];
        for p in &self.prescribed {
            let (u, _, _) = p.at(t1);
            for &a in &p.nodes {
                let (a, c) = (a as usize, p.component);
                du_presc[a][c] = n.x0[a][c] + u - n.x[a][c];
            }
        }
        if let Some(f) = &self.footing {
            f.each_imposed(t1, |a, c, x, _, _| du_presc[a][c] = x - n.x[a][c]);
        }
        // External loads at t1 (dead loads, gravity on the points' masses at n, rigid loads).
        let mut f_ext = vec![Vec2::zeros(); nn];
        let g = self.settings.gravity;
        if g.norm_squared() > 0.0 {
            for p in 0..np {
                let s = self.points.shape.get(p);
                for (&a, &w) in s.ids.iter().zip(s.n) {
                    f_ext[a as usize] += g * (self.points.mass[p] * w);
                }
            }
        }
        for t in &self.tractions {
            t.add_forces(&n.x0, t1, &mut f_ext);
        }
        for r in &self.rigid {
            let share = r.force_at(t1) / r.nodes.len() as f64;
            for &a in &r.nodes {
                f_ext[a as usize][r.component] += share;
            }
            f_ext[r.nodes[0] as usize][r.component] += r.mass * g[r.component];
        }
        let fail = |what: &str| Failure { iterations: 0, residual: f64::NAN, reason: what.into() };
        if neq == 0 {
            return Err(fail("no free degree of freedom"));
        }
        // The pattern and everything indexed by it, kept while no support changed since the
        // last increment and the equations are the same (the usual case between remaps).
        let cached = self
            .qs_symbolic
            .as_ref()
            .filter(|c| c.generation == self.supports_generation && c.eq == eq)
            .map(|c| (c.topology.clone(), c.structure.clone()));
        let (topology, structure) = match cached {
            Some(t) => t,
            None => self.topology(&eq, neq)?,
        };
        Ok(Frame {
            topo: topology,
            eq,
            neq,
            structure,
            du_presc,
            f_ext,
            jp: (0..np).map(|q| self.jp_of(q)).collect(),
            jp_guess: std::sync::Mutex::new(Vec::new()),
            force_floor: 1e-8
                * self.materials.iter().map(|m| m.p_wave_modulus(1.0)).fold(0.0, f64::max)
                * crate::scene::bbox_size(&self.nodes.x0),
        })
    }

    /// The tangent's block pattern of the increment with the equations `eq`, the block indices
    /// of the points' terms in it, and its symbolic factorisations (those of the last increment
    /// where the pattern and the equations are theirs).
    fn topology(&self, eq: &[[isize; 2]], neq: usize) -> Result<(Arc<Topology>, Structure), Failure> {
        let nn = self.nodes.x.len();
        let np = self.points.x.len();
        let fail = |what: &str| Failure { iterations: 0, residual: f64::NAN, reason: what.into() };
        // Patches and their supports.
        let npatch = self.points.patch.iter().map(|&q| q as usize + 1).max().unwrap_or(0);
        let patch_points = fbar::PatchPoints::build(&self.points.patch, npatch);
        let patch_nodes: Vec<Vec<u32>> = patch_points
            .iter()
            .map(|pts| {
                let mut v: Vec<u32> =
                    pts.iter().flat_map(|&p| self.points.shape.ids(p as usize).iter().copied()).collect();
                v.sort_unstable();
                v.dedup();
                v
            })
            .collect();
        // Rows and columns of every point's block: the support and its cell (stabilisation); the
        // columns add the patch's supports (F-bar).
        let stab = self.settings.stabilization > 0.0;
        let fbar_on = self.settings.fbar;
        let row_set = |p: usize| -> Vec<u32> {
            let mut v = self.points.shape.ids(p).to_vec();
            if stab {
                v.extend(self.point_cell(p).iter().copied());
                v.sort_unstable();
                v.dedup();
            }
            v
        };
        let mut col_points: Vec<Vec<u32>> = vec![Vec::new(); nn];
        for p in 0..np {
            let mut cols = row_set(p);
            if fbar_on {
                cols.extend(patch_nodes[self.points.patch[p] as usize].iter().copied());
                cols.sort_unstable();
                cols.dedup();
            }
            for &b in &cols {
                col_points[b as usize].push(p as u32);
            }
        }
        let rows_of: Vec<Vec<u32>> = (0..np).into_par_iter().map(row_set).collect();
        let mut extra: Vec<Vec<u32>> = vec![Vec::new(); nn];
        for pm in &self.prescribed {
            if let Some(b) = &pm.base {
                for &[a, c] in &b.edges {
                    extra[a as usize].extend([a, c]);
                    extra[c as usize].extend([a, c]);
                }
            }
        }
        let cols: Vec<Vec<u32>> = (0..nn)
            .into_par_iter()
            .map(|b| {
                let mut v: Vec<u32> = col_points[b].iter().flat_map(|&p| rows_of[p as usize].iter().copied()).collect();
                v.extend(extra[b].iter().copied());
                v.push(b as u32);
                v.sort_unstable();
                v.dedup();
                v
            })
            .collect();
        let mut pattern = Pattern { start: Vec::with_capacity(nn + 1), rows: Vec::new() };
        pattern.start.push(0);
        for c in &cols {
            pattern.rows.extend_from_slice(c);
            pattern.start.push(pattern.rows.len());
        }
        // The symbolic factorisation (fill-reducing ordering included) of the last increment is
        // kept while the pattern and the equations are the same (no remap changed a support).
        let cached = self.qs_symbolic.as_ref().filter(|c| c.topology.pattern == pattern && c.eq == eq);
        let structure = match cached {
            Some(c) => c.structure.clone(),
            None => {
                // Scalar pairs in block order (block k, entry (i, m) -> value 4 k + 2 i + m).
                let mut pairs = Vec::with_capacity(4 * pattern.rows.len());
                for b in 0..nn {
                    for &a in &pattern.rows[pattern.start[b]..pattern.start[b + 1]] {
                        for i in 0..2 {
                            for m in 0..2 {
                                pairs.push(Pair::new(eq[a as usize][i], eq[b][m]));
                            }
                        }
                    }
                }
                Structure::new(neq, &pairs).map_err(|e| fail(&e))?
            }
        };
        let shape = &self.points.shape;
        // With F-bar the points' blocks go through their patch's (`patch_idx`, `patch_pos`).
        let direct: Vec<Vec<u32>> = (0..if fbar_on { 0 } else { shape.len() })
            .into_par_iter()
            .map(|p| {
                let ids = shape.ids(p);
                let mut v = Vec::with_capacity(ids.len() * ids.len());
                for &b in ids {
                    for &a in ids {
                        v.push(pattern.find(a as usize, b as usize) as u32);
                    }
                }
                v
            })
            .collect();
        let (patch_idx, patch_pos): (Vec<Vec<u32>>, Vec<Vec<u32>>) = if fbar_on {
            let idx = patch_nodes
                .par_iter()
                .map(|nodes| {
                    let mut v = Vec::with_capacity(nodes.len() * nodes.len());
                    for &a in nodes {
                        for &b in nodes {
                            v.push(pattern.find(a as usize, b as usize) as u32);
                        }
                    }
                    v
                })
                .collect();
            let pos = (0..np)
                .into_par_iter()
                .map(|p| {
                    let nodes = &patch_nodes[self.points.patch[p] as usize];
                    shape
                        .ids(p)
                        .iter()
                        .map(|a| nodes.binary_search(a).expect("support node in its patch's union") as u32)
                        .collect()
                })
                .collect();
            (idx, pos)
        } else {
            (Vec::new(), Vec::new())
        };
        // The stabilisation's block indices in the order of its loops (see stabilization_qs).
        let (stab_idx, stab_pos): (Vec<Vec<u32>>, Vec<Vec<u32>>) = if stab {
            (0..np)
                .into_par_iter()
                .map(|p| {
                    let (cell, ids) = (self.point_cell(p), shape.ids(p));
                    let (mut v, mut pos) = (Vec::new(), Vec::new());
                    let mut cols: Vec<u32> = Vec::new();
                    for &a in cell {
                        for c in std::iter::once(a).chain(ids.iter().copied()) {
                            v.push(pattern.find(a as usize, c as usize) as u32);
                            let at = cols.iter().position(|&x| x == c).unwrap_or_else(|| {
                                cols.push(c);
                                cols.len() - 1
                            });
                            pos.push(at as u32);
                        }
                    }
                    for &b in ids {
                        for &c in &cols {
                            v.push(pattern.find(b as usize, c as usize) as u32);
                        }
                    }
                    (v, pos)
                })
                .unzip()
        } else {
            (Vec::new(), Vec::new())
        };
        Ok((
            Arc::new(Topology { pattern, patch_nodes, patch_points, direct, patch_idx, patch_pos, stab_idx, stab_pos }),
            structure,
        ))
    }

    /// The trial kinematics of every point for the nodal increment `du`: `(l, dx)`.
    fn trial_kinematics(&self, du: &[Vec2]) -> Vec<(nalgebra::Matrix2<f64>, Vec2)> {
        let shape = &self.points.shape;
        (0..shape.len()).into_par_iter().with_min_len(256).map(|p| point_increment(shape.get(p), du)).collect()
    }

    /// `(J, dF33)` of a point for the trial `(l, dx)`.
    fn trial_j(&self, p: usize, l: &nalgebra::Matrix2<f64>, dx: Vec2) -> (f64, f64) {
        let d33 = if self.settings.axisymmetric { (self.points.x[p].x + dx.x) / self.points.x[p].x } else { 1.0 };
        let det2 = (1.0 + l[(0, 0)]) * (1.0 + l[(1, 1)]) - l[(0, 1)] * l[(1, 0)];
        (det2 * d33 * self.points.f[p].determinant(), d33)
    }

    /// The failure of material point `p`'s response, naming the point and where it is.
    fn point_failure(&self, p: usize, e: MaterialError) -> Failure {
        let x = self.points.x[p];
        Failure {
            iterations: 0,
            residual: f64::NAN,
            reason: format!("material point {p} at ({:.4e}, {:.4e}) m: {e}", x.x, x.y),
        }
    }

    /// The point response to `(l, dF33, J*)`: `[P, h]`, the stress, history, F, J and `dF^-T`.
    #[allow(clippy::type_complexity)]
    fn respond(
        &self,
        p: usize,
        l: &nalgebra::Matrix2<f64>,
        d33: f64,
        jstar: f64,
        dt: f64,
    ) -> Result<Response, MaterialError> {
        let pts = &self.points;
        let mut df = Mat3::identity();
        df[(0, 0)] += l[(0, 0)];
        df[(0, 1)] += l[(0, 1)];
        df[(1, 0)] += l[(1, 0)];
        df[(1, 1)] += l[(1, 1)];
        df[(2, 2)] = d33;
        let f = df * pts.f[p];
        let j = f.determinant();
        if !(j.is_finite() && j > 0.0) {
            return Err(MaterialError::InvalidDeformation { det_f: j });
        }
        let mut hist = pts.hist.get(p).copied().unwrap_or_default();
        let mat = &self.materials[pts.material[p] as usize];
        let fb = if self.settings.fbar { fbar::project(&f, j, jstar, self.kinematics()) } else { f };
        let sigma = mat.update(&UpdateInput { f: fb, dt }, &mut hist)?;
        // The F-bar force stress without its patch pressure, which needs every point of the patch
        // (added in `evaluate_with`, times `geo`).
        let kin = self.kinematics();
        let bv = self.settings.volumetric_stabilization;
        let gm = if bv > 0.0 { mat.shear_modulus() } else { 0.0 };
        let sig = if self.settings.fbar { fbar::force_stress(&sigma, j, jstar, 0.0, kin, bv, gm) } else { sigma };
        let df2 = nalgebra::Matrix2::new(df[(0, 0)], df[(0, 1)], df[(1, 0)], df[(1, 1)]);
        let dfit = df2.try_inverse().ok_or(MaterialError::InvalidDeformation { det_f: 0.0 })?.transpose();
        let s2 = nalgebra::Matrix2::new(sig[(0, 0)], sig[(0, 1)], sig[(1, 0)], sig[(1, 1)]);
        let v0j = pts.vol0[p] * j;
        let pn = s2 * dfit * v0j;
        let ih = if self.settings.axisymmetric { v0j / (pts.x[p].x * d33) } else { 0.0 };
        let g = dfit * v0j;
        let qv = if self.settings.fbar {
            pts.vol0[p] * (jstar * fbar::volumetric_mean(&sigma, kin) - fbar::stabilization_pressure(j, jstar, bv * gm))
        } else {
            0.0
        };
        Ok(Response {
            out: [pn[(0, 0)], pn[(0, 1)], pn[(1, 0)], pn[(1, 1)], sig[(2, 2)] * ih],
            geo: [g[(0, 0)], g[(0, 1)], g[(1, 0)], g[(1, 1)], if kin == fbar::Kinematics::ThreeD { ih } else { 0.0 }],
            qv,
            sigma,
            hist,
            f,
            j,
            dfit,
        })
    }

    /// Residual `f_int - f_ext` of the trial `du` (every component), its tangent in block form and
    /// the point responses; and the force scale of the convergence test.
    #[allow(clippy::type_complexity)]
    fn evaluate(
        &self,
        frame: &Frame,
        du: &[Vec2],
        t1: f64,
        dt: f64,
    ) -> Result<(Vec<Vec2>, Vec<[f64; 4]>, Vec<PointEval>, f64), Failure> {
        self.evaluate_with(frame, du, t1, dt, true).map(|(r, k, e, s)| (r, k.unwrap_or_default(), e, s))
    }

    #[allow(clippy::type_complexity)]
    fn evaluate_with(
        &self,
        frame: &Frame,
        du: &[Vec2],
        t1: f64,
        dt: f64,
        tangent: bool,
    ) -> Result<(Vec<Vec2>, Option<Vec<[f64; 4]>>, Vec<PointEval>, f64), Failure> {
        let (r, mut evals, scale, inputs) = self.residual_at(frame, du, t1, dt)?;
        let k = if tangent { Some(self.tangent_at(frame, du, t1, dt, &mut evals, &inputs)?) } else { None };
        Ok((r, k, evals, scale))
    }

    /// The residual of the trial `du` with the point responses, its force scale, and what its
    /// tangent needs ([`Model::tangent_at`]): Newton asks for the tangent only where the trial
    /// has not converged, or where someone reads the converged one.
    #[allow(clippy::type_complexity)]
    fn residual_at(&self, frame: &Frame, du: &[Vec2], t1: f64, dt: f64) -> Result<Residual, Failure> {
        let pts = &self.points;
        let np = pts.x.len();
        let nn = self.nodes.x.len();
        let fbar_on = self.settings.fbar;
        let kin = self.trial_kinematics(du);
        // Patch Jacobians J* of the trial (fbar::patch_jacobians and point_jacobians).
        let jt: Vec<(f64, f64)> = (0..np).map(|p| self.trial_j(p, &kin[p].0, kin[p].1)).collect();
        let mut jstar = vec![1.0; np];
        let mut cpt = vec![0.0; np];
        // J* of every point of a patch from the plastic volume ratios `jp` (fbar::point_jacobians).
        let patch_jstar = |jp: &[f64], jstar: &mut [f64], cpt: &mut [f64]| {
            for pp in frame.topo.patch_points.iter() {
                let (mut v, mut w) = (0.0, 0.0);
                for &q in pp {
                    let q = q as usize;
                    v += pts.vol0[q] * jt[q].0;
                    w += pts.vol0[q] * jp[q];
                }
                for &q in pp {
                    let q = q as usize;
                    cpt[q] = jp[q] / w;
                    jstar[q] = v * cpt[q];
                }
            }
        };
        let mut jp = if fbar_on {
            let g = frame.jp_guess.lock().map(|g| g.clone()).unwrap_or_default();
            if g.len() == np {
                g
            } else {
                frame.jp.clone()
            }
        } else {
            Vec::new()
        };
        if fbar_on {
            patch_jstar(&jp, &mut jstar, &mut cpt);
        }
        // The response of point `p` at `jstar`, without its tangent, written into its record in
        // place: the tangent's fields are left as they are (zero until `tangent_at` fills them).
        // A record is about 1 kB; built whole and moved in, it took 4.4% of footing_dp's run at
        // 64 divisions (quasi-static) in `memmove`.
        let eval_into = |p: usize, jstar: &[f64], e: &mut PointEval| -> Result<(), Failure> {
            let (l, dx) = kin[p];
            let d33 = jt[p].1;
            let Response { out, geo, qv, sigma, hist, f, j, dfit } =
                self.respond(p, &l, d33, jstar[p], dt).map_err(|e| self.point_failure(p, e))?;
            e.out = out;
            e.out0 = out;
            e.sigma = sigma;
            e.hist = hist;
            e.f = f;
            e.j = j;
            e.x = pts.x[p] + dx;
            e.dfit = dfit;
            e.d33 = d33;
            e.qv = qv;
            e.geo = geo;
            Ok(())
        };
        // Every point's, written in place into one vector (moving rayon's collected chunks into
        // one took a seventh of a residual's time on footing_dp).
        let eval_all = |jstar: &[f64]| -> Result<Vec<PointEval>, Failure> {
            let mut evals = vec![PointEval::default(); np];
            for_each_point(&mut evals, |p, e| eval_into(p, jstar, e))?;
            Ok(evals)
        };
        let mut evals = eval_all(&jstar)?;
        let mut implicit = false;
        if fbar_on {
            // The J^p of the trial (Frame::jp): J* from J^p, the points' responses, their J^p,
            // until it holds (a contraction: the change falls 5 to 7x per pass on footing_dp). A
            // plastically incompressible or elastic state ends at the first check, as before.
            //
            // Each patch's map is accelerated by Anderson's method of depth one (the secant of its
            // points' J^p changes): with the last pass's iterate x' and change d', the next
            // iterate is x + d - theta (x - x' + d - d'), theta = (d - d').d / |d - d'|^2. Near the
            // fixed point the map of a two-point patch has one non-zero eigenvalue (J* keeps the
            // patch volume, so scaling every J^p alike changes nothing), and the secant along it is
            // exact for the linear part. On footing_dp at 64 divisions (quasi-static) the plain
            // map took 18 passes per evaluation on average and 12.7 M point evaluations in the
            // run; with the secant 9.5 passes (median 6) and 5.7 M. Where the map is not smooth
            // the tail stays: 19 of 369 evaluations end at JP_PASSES with a change of 1e-11 to
            // 2e-10 (a pressure of at most 17 mPa there).
            let (mut last_x, mut last_d) = (vec![f64::NAN; np], vec![0.0; np]);
            for _ in 0..JP_PASSES {
                let jp_new: Vec<f64> = evals.iter().map(|e| e.hist.fp.determinant()).collect();
                let change = jp_new.iter().zip(&jp).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                if change <= JP_TOLERANCE {
                    break;
                }
                // Only the patches where some point's J^p moved get a new J*: the others' points
                // would answer as they did, to the bit.
                let mut redo = vec![false; np];
                let mut next = jp_new.clone();
                for pp in frame.topo.patch_points.iter() {
                    if !pp.iter().any(|&q| jp_new[q as usize].to_bits() != jp[q as usize].to_bits()) {
                        continue;
                    }
                    let (mut num, mut den, mut now, mut before) = (0.0, 0.0, 0.0, 0.0);
                    for &q in pp {
                        let q = q as usize;
                        redo[q] = true;
                        let d = jp_new[q] - jp[q];
                        let dd = d - last_d[q];
                        num += dd * d;
                        den += dd * dd;
                        now += d * d;
                        before += last_d[q] * last_d[q];
                    }
                    let theta = num / den;
                    // Where the patch's change did not fall (a point that yields or unloads
                    // between passes: the map is not smooth there), the plain pass.
                    let secant = pp.iter().all(|&q| last_x[q as usize].is_finite())
                        && now < before
                        && theta.is_finite()
                        && theta.abs() <= 10.0;
                    for &q in pp {
                        let q = q as usize;
                        let d = jp_new[q] - jp[q];
                        if secant {
                            next[q] = jp_new[q] - theta * (jp[q] - last_x[q] + d - last_d[q]);
                        }
                        last_x[q] = jp[q];
                        last_d[q] = d;
                    }
                }
                jp = next;
                patch_jstar(&jp, &mut jstar, &mut cpt);
                for_each_point(&mut evals, |p, e| {
                    if redo[p] {
                        eval_into(p, &jstar, e)?;
                    }
                    Ok(())
                })?;
            }
            implicit = jp.iter().zip(&frame.jp).any(|(a, b)| (a - b).abs() > JP_TOLERANCE);
            if let Ok(mut g) = frame.jp_guess.lock() {
                g.clone_from(&jp);
            }
        }
        // The patch pressures of the F-bar forces (fbar::patch_pressures, fbar::force_stress):
        // every point's force stress adds its patch's pressure `Q_c / v_c` on its own volume.
        let mut pvol = Vec::new();
        if fbar_on {
            pvol = frame
                .topo
                .patch_points
                .iter()
                .map(|pp| {
                    let (q, v) = pp.iter().fold((0.0, 0.0), |(q, v), &i| {
                        let e = &evals[i as usize];
                        (q + e.qv, v + pts.vol0[i as usize] * e.j)
                    });
                    (if v > 0.0 { q / v } else { 0.0 }, v)
                })
                .collect();
            evals.par_iter_mut().with_min_len(128).enumerate().for_each(|(p, e)| {
                let pc = pvol[pts.patch[p] as usize].0;
                for o in 0..5 {
                    e.out[o] += pc * e.geo[o];
                }
            });
        }
        // Internal forces.
        let mut r = vec![Vec2::zeros(); nn];
        for (p, e) in evals.iter().enumerate() {
            let s = pts.shape.get(p);
            let o = &e.out;
            for ((&a, gr), &n) in s.ids.iter().zip(s.grad).zip(s.n) {
                let f = &mut r[a as usize];
                f.x += o[0] * gr.x + o[1] * gr.y + o[4] * n;
                f.y += o[2] * gr.x + o[3] * gr.y;
            }
        }
        if self.settings.stabilization > 0.0 {
            self.stabilization_qs(frame, du, &evals, Some(&mut r), None);
        }
        let mut f_int_norm = r.iter().map(|v| v.norm_squared()).sum::<f64>();
        // A rigid base: its penalty on the trial positions, at the base's height at t1.
        for pm in &self.prescribed {
            if let Some(b) = &pm.base {
                let yb = b.y0 + pm.at(t1).0;
                base_terms(b, &self.nodes.x, du, yb, Some(&mut r), frame, None);
            }
        }
        for (ri, fe) in r.iter_mut().zip(&frame.f_ext) {
            *ri -= fe;
        }
        let f_ext_norm = frame.f_ext.iter().map(|v| v.norm_squared()).sum::<f64>();
        f_int_norm = f_int_norm.max(f_ext_norm);
        let scale = f_int_norm.sqrt().max(frame.force_floor).max(1e-300);
        Ok((r, evals, scale, TangentInputs { kin, jt, jstar, cpt, pvol, implicit }))
    }

    /// The tangent of the trial `du` whose residual [`Model::residual_at`] gave `evals` and
    /// `inputs`: the points' tangents by forward differences from their responses (before the
    /// patch pressure), the patch pressure's share, the assembly, the cell stabilisation and a
    /// rigid base. The same bits as if it had been computed with the residual.
    fn tangent_at(
        &self,
        frame: &Frame,
        du: &[Vec2],
        t1: f64,
        dt: f64,
        evals: &mut [PointEval],
        inputs: &TangentInputs,
    ) -> Result<Vec<[f64; 4]>, Failure> {
        let pts = &self.points;
        let axi = self.settings.axisymmetric;
        let fbar_on = self.settings.fbar;
        let TangentInputs { kin, jt, jstar, cpt, pvol, implicit } = inputs;
        // Their tangents by forward differences from those responses (before the patch pressure
        // is added to `out`), once J* holds: with dilatant flow J* is iterated first, and a
        // tangent of a superseded J* would be thrown away.
        let tangent_one = |p: usize, e: &mut PointEval, jstar: &[f64]| -> Result<(), Failure> {
            let (l, _) = kin[p];
            let d33 = jt[p].1;
            let jp0 = e.hist.fp.determinant();
            for q in 0..6 {
                if (q == 4 && !axi) || (q == 5 && !fbar_on) {
                    continue;
                }
                let (mut l2, mut d2, mut j2) = (l, d33, jstar[p]);
                match q {
                    0..=3 => l2[(q / 2, q % 2)] += FD_STEP,
                    4 => d2 += FD_STEP,
                    _ => j2 += FD_STEP,
                }
                let r2 = self.respond(p, &l2, d2, j2, dt).map_err(|err| self.point_failure(p, err))?;
                for o in 0..5 {
                    e.tan[o][q] = (r2.out[o] - e.out0[o]) / FD_STEP;
                    e.tgeo[o][q] = (r2.geo[o] - e.geo[o]) / FD_STEP;
                }
                e.tq[q] = (r2.qv - e.qv) / FD_STEP;
                e.tjp[q] = (r2.hist.fp.determinant() - jp0) / FD_STEP;
            }
            Ok(())
        };
        for_each_point(evals, |p, e| tangent_one(p, e, jstar))?;
        if fbar_on {
            evals.par_iter_mut().with_min_len(128).enumerate().for_each(|(p, e)| {
                let pc = pvol[pts.patch[p] as usize].0;
                for o in 0..5 {
                    for q in 0..6 {
                        e.tan[o][q] += pc * e.tgeo[o][q];
                    }
                }
            });
        }
        let mut k = vec![[0.0; 4]; frame.topo.pattern.rows.len()];
        self.assemble_points(frame, evals, cpt, jstar, pvol, *implicit, &mut k);
        // The residual's terms were added in `residual_at`: these passes add only the tangent's.
        if self.settings.stabilization > 0.0 {
            self.stabilization_qs(frame, du, evals, None, Some(&mut k));
        }
        for pm in &self.prescribed {
            if let Some(b) = &pm.base {
                let yb = b.y0 + pm.at(t1).0;
                base_terms(b, &self.nodes.x, du, yb, None, frame, Some(&mut k));
            }
        }
        Ok(k)
    }

    /// Plastic volume ratio `det F^p` of point `q` at the start of the increment.
    fn jp_of(&self, q: usize) -> f64 {
        self.points.hist.get(q).map_or(1.0, |h| h.fp.determinant())
    }

    /// The points' tangent blocks: the direct term and the F-bar patch term. The pattern is
    /// column-major, so the slots of a range of columns (nodes) are one slice of `k`: the ranges
    /// are assembled in parallel, each over all points and patches, writing only its own
    /// columns. Every slot gets its terms in the same order as a serial pass would (points,
    /// then patches, in order), so `k` is the same to the bit on any number of threads.
    fn assemble_points(
        &self,
        frame: &Frame,
        evals: &[PointEval],
        cpt: &[f64],
        jstar: &[f64],
        pvol: &[(f64, f64)],
        implicit: bool,
        k: &mut [[f64; 4]],
    ) {
        let start = &frame.topo.pattern.start;
        let nn = start.len() - 1;
        let ranges = (2 * rayon::current_num_threads()).clamp(1, nn.max(1));
        let mut parts = Vec::with_capacity(ranges);
        let mut rest = k;
        for c in 0..ranges {
            let (b0, b1) = (c * nn / ranges, (c + 1) * nn / ranges);
            let (mine, more) = rest.split_at_mut(start[b1] - start[b0]);
            parts.push((b0..b1, start[b0], mine));
            rest = more;
        }
        parts.into_par_iter().for_each(|(cols, base, ks)| {
            self.assemble_columns(frame, evals, cpt, jstar, pvol, implicit, cols, base, ks)
        });
    }

    /// The direct term of point `p` (its response `e`), `d f_a / d u_b` through its own response:
    /// `add(ia, ib, block)` for the nodes `ia` (rows) and `ib` (columns, those in `cols_in`) of
    /// its support, in the order of the columns.
    #[inline]
    fn direct_term(
        &self,
        e: &PointEval,
        p: usize,
        cols_in: &std::ops::Range<usize>,
        mut add: impl FnMut(usize, usize, [f64; 4]),
    ) {
        let pts = &self.points;
        let s = pts.shape.get(p);
        let t = &e.tan;
        let ir = if self.settings.axisymmetric { 1.0 / pts.x[p].x } else { 0.0 };
        for (ib, ((gb, &nb), &b)) in s.grad.iter().zip(s.n).zip(s.ids).enumerate() {
            if !cols_in.contains(&(b as usize)) {
                continue;
            }
            // d out_o / d u_(b, m) of the support node b.
            let mut v = [[0.0; 2]; 5];
            for (o, vo) in v.iter_mut().enumerate() {
                for (m, vom) in vo.iter_mut().enumerate() {
                    *vom = t[o][2 * m] * gb.x + t[o][2 * m + 1] * gb.y;
                }
                vo[0] += t[o][4] * nb * ir;
            }
            for (ia, (ga, &na)) in s.grad.iter().zip(s.n).enumerate() {
                add(
                    ia,
                    ib,
                    [
                        ga.x * v[0][0] + ga.y * v[1][0] + na * v[4][0],
                        ga.x * v[0][1] + ga.y * v[1][1] + na * v[4][1],
                        ga.x * v[2][0] + ga.y * v[3][0],
                        ga.x * v[2][1] + ga.y * v[3][1],
                    ],
                );
            }
        }
    }

    /// The points' tangent blocks of the columns (nodes) `cols_in`, whose slots are `k`, starting at
    /// slot `base` (see [`Model::assemble_points`]).
    ///
    /// With F-bar every point belongs to one patch, and a patch's blocks cover its points': each
    /// patch's block (the points' direct terms and the patch's outer products) is summed in a
    /// dense buffer over its support first and added to `k` once. On footing_dp (dilatant flow)
    /// that is one scattered add per block of the patch instead of about four (the points'
    /// terms, the patch's and the implicit J*'s per point).
    #[allow(clippy::too_many_arguments)]
    fn assemble_columns(
        &self,
        frame: &Frame,
        evals: &[PointEval],
        cpt: &[f64],
        jstar: &[f64],
        pvol: &[(f64, f64)],
        implicit: bool,
        cols_in: std::ops::Range<usize>,
        base: usize,
        k: &mut [[f64; 4]],
    ) {
        let pts = &self.points;
        let axi = self.settings.axisymmetric;
        if !self.settings.fbar {
            for p in 0..evals.len() {
                let ns = pts.shape.get(p).ids.len();
                let idx = &frame.topo.direct[p];
                self.direct_term(&evals[p], p, &cols_in, |ia, ib, v| {
                    let kk = &mut k[idx[ib * ns + ia] as usize - base];
                    for c in 0..4 {
                        kk[c] += v[c];
                    }
                });
            }
            return;
        }
        // F-bar: J* of every point of a patch moves with the volume of the whole patch,
        // d J*_p / d u_b = c_p sum_q V0_q d J_q / d u_b. That derivative is the patch's, so the
        // points' rows are summed over the patch first and the patch's block is one outer
        // product over its support (m^2 blocks, not m times the sum of the points' supports).
        let topo = &frame.topo;
        let (mut dvol, mut w, mut dq) = (Vec::new(), Vec::new(), Vec::new());
        let (mut rows, mut cols, mut zs) = (Vec::new(), Vec::new(), Vec::new());
        let mut local: Vec<[f64; 4]> = Vec::new();
        for (ip, (pp, nodes)) in topo.patch_points.iter().zip(&topo.patch_nodes).enumerate() {
            // The patch's support is sorted: skip a patch with no column here.
            let first = nodes.partition_point(|&b| (b as usize) < cols_in.start);
            if nodes.get(first).is_none_or(|&b| b as usize >= cols_in.end) {
                continue;
            }
            let m = nodes.len();
            let np = pp.len();
            local.clear();
            local.resize(m * m, [0.0; 4]);
            for &q in pp {
                let pos = &topo.patch_pos[q as usize];
                self.direct_term(&evals[q as usize], q as usize, &cols_in, |ia, ib, v| {
                    let kk = &mut local[pos[ia] as usize * m + pos[ib] as usize];
                    for c in 0..4 {
                        kk[c] += v[c];
                    }
                });
            }
            dvol.clear();
            dvol.resize(m, [0.0; 2]);
            w.clear();
            w.resize(m, [0.0; 2]);
            dq.clear();
            dq.resize(m, [0.0; 2]);
            // d (V0 q) / dJ* of the patch's points times dJ* / dv (the patch pressure's part).
            let mut qj = 0.0;
            // Where J^p follows the trial (dilatant flow), J*_i = v J^p_i / W with
            // J^p_i = g_i(l_i, J*_i) and W = sum V0_q J^p_q: linearised, the patch's
            // dJ*_i = gamma_i dv + sum_q Gamma_iq a_q, with a_q = dg_q/d(l_q, F33_q) du (see
            // `implicit_jstar`). Otherwise gamma_i = c_i and Gamma = 0.
            let sens = if implicit { implicit_jstar(pp, evals, &self.points.vol0, cpt, jstar) } else { None };
            if sens.is_some() {
                rows.clear();
                rows.resize(np * m, [0.0; 2]);
                cols.clear();
                cols.resize(np * m, [0.0; 2]);
            }
            for (kq, &q) in pp.iter().enumerate() {
                let q = q as usize;
                let e = &evals[q];
                let s = pts.shape.get(q);
                let c = pts.vol0[q] * e.j;
                let ir = if axi { 1.0 / (pts.x[q].x * e.d33) } else { 0.0 };
                let irn = if axi { 1.0 / pts.x[q].x } else { 0.0 };
                let t = &e.tan;
                let coef = sens.as_ref().map_or(cpt[q], |(g, _)| g[kq]);
                let tq = &e.tq;
                qj += tq[5] * coef;
                for ((&i, gb), &nb) in topo.patch_pos[q].iter().zip(s.grad).zip(s.n) {
                    let i = i as usize;
                    let dj = e.dfit * gb;
                    dvol[i][0] += c * (dj.x + nb * ir);
                    dvol[i][1] += c * dj.y;
                    let r = [gb.x * t[0][5] + gb.y * t[1][5] + nb * t[4][5], gb.x * t[2][5] + gb.y * t[3][5]];
                    w[i][0] += r[0] * coef;
                    w[i][1] += r[1] * coef;
                    dq[i][0] += tq[0] * gb.x + tq[1] * gb.y + tq[4] * nb * irn;
                    dq[i][1] += tq[2] * gb.x + tq[3] * gb.y;
                    if sens.is_some() {
                        let tj = &e.tjp;
                        rows[kq * m + i] = r;
                        cols[kq * m + i] =
                            [tj[0] * gb.x + tj[1] * gb.y + tj[4] * nb * irn, tj[2] * gb.x + tj[3] * gb.y];
                    }
                }
            }
            // The patch pressure p_c = Q_c / v_c on the patch's volume: its force p_c dv/du_a
            // (fbar::force_stress) varies with dp_c/du_b = (dQ_c/du_b - p_c dv/du_b) / v_c, where
            // dQ_c/du_b is the points' direct part plus, through J*, qj dv/du_b and (with
            // dilatant flow) sum_q z_q A_q with z_q = sum_i (dq_i/dJ*_i) Gamma_iq.
            if let Some((_, big)) = &sens {
                for kq in 0..np {
                    let z: f64 = (0..np).map(|ki| evals[pp[ki] as usize].tq[5] * big[ki * np + kq]).sum();
                    for (ib, d) in dq.iter_mut().enumerate() {
                        let a = cols[kq * m + ib];
                        d[0] += z * a[0];
                        d[1] += z * a[1];
                    }
                }
            }
            let (pc, vc) = pvol[ip];
            for (ib, d) in dvol.iter().enumerate() {
                let c = qj - pc;
                dq[ib] = [(dq[ib][0] + c * d[0]) / vc, (dq[ib][1] + c * d[1]) / vc];
            }
            // sum_q Z_q (x) A_q with Z_q = sum_i Gamma_iq R_i (dilatant flow), per row.
            if let Some((_, big)) = &sens {
                zs.clear();
                zs.resize(np * m, [0.0; 2]);
                for kq in 0..np {
                    for ia in 0..m {
                        let z = &mut zs[kq * m + ia];
                        for ki in 0..np {
                            let r = rows[ki * m + ia];
                            z[0] += big[ki * np + kq] * r[0];
                            z[1] += big[ki * np + kq] * r[1];
                        }
                    }
                }
            }
            let implicit_rows = sens.is_some();
            for (ia, (wa, va)) in w.iter().zip(&dvol).enumerate() {
                for (ib, (d, g)) in dvol.iter().zip(&dq).enumerate() {
                    if !cols_in.contains(&(nodes[ib] as usize)) {
                        continue;
                    }
                    let kk = &mut local[ia * m + ib];
                    kk[0] += wa[0] * d[0] + va[0] * g[0];
                    kk[1] += wa[0] * d[1] + va[0] * g[1];
                    kk[2] += wa[1] * d[0] + va[1] * g[0];
                    kk[3] += wa[1] * d[1] + va[1] * g[1];
                    if implicit_rows {
                        for kq in 0..np {
                            let (z, a) = (zs[kq * m + ia], cols[kq * m + ib]);
                            kk[0] += z[0] * a[0];
                            kk[1] += z[0] * a[1];
                            kk[2] += z[1] * a[0];
                            kk[3] += z[1] * a[1];
                        }
                    }
                }
            }
            let idx = &topo.patch_idx[ip];
            for (ib, &b) in nodes.iter().enumerate() {
                if !cols_in.contains(&(b as usize)) {
                    continue;
                }
                for ia in 0..m {
                    let (kk, l) = (&mut k[idx[ia * m + ib] as usize - base], &local[ia * m + ib]);
                    for c in 0..4 {
                        kk[c] += l[c];
                    }
                }
            }
        }
    }

    /// The cell stabilisation of [`crate::integrator::Settings::stabilization`] on the trial into
    /// `r`, and its tangent (linear in the increment: exact) into `k`, each where given.
    fn stabilization_qs(
        &self,
        frame: &Frame,
        du: &[Vec2],
        evals: &[PointEval],
        mut r: Option<&mut [Vec2]>,
        mut k: Option<&mut [[f64; 4]]>,
    ) {
        let eps = self.settings.stabilization;
        let (x, x0) = (&self.nodes.x, &self.nodes.x0);
        for p in 0..self.points.cell.len() {
            let cell = self.point_cell(p);
            let kp = eps * self.stab_stiffness(p);
            if kp == 0.0 {
                continue;
            }
            let e = &evals[p];
            let f = &e.f;
            let xp0 = self.points.x0[p];
            let s = self.points.shape.get(p);
            if let Some(r) = r.as_deref_mut() {
                let mut sum = Vec2::zeros();
                for &a in cell {
                    let a = a as usize;
                    let dx0 = x0[a] - xp0;
                    let affine =
                        e.x + Vec2::new(f[(0, 0)] * dx0.x + f[(0, 1)] * dx0.y, f[(1, 0)] * dx0.x + f[(1, 1)] * dx0.y);
                    let d = (x[a] + du[a] - affine) * kp;
                    r[a] += d;
                    sum += d;
                }
                for (&b, &n) in s.ids.iter().zip(s.n) {
                    r[b as usize] -= sum * n;
                }
            }
            let Some(k) = k.as_deref_mut() else { continue };
            // d d_a / d u_c = kp (delta_ac - N_c - grad N_c . w_a) I, w_a = F_n (X_a - X_p).
            let fnp = &self.points.f[p];
            // The column sums of the cell rows' adds, in the order of their first add.
            let pos = &frame.topo.stab_pos[p];
            let mut ssum = vec![0.0; pos.iter().map(|&i| i as usize + 1).max().unwrap_or(0)];
            // The block indices of the adds below, in their order (Frame::stab_idx).
            let mut idx = frame.topo.stab_idx[p].iter().map(|&i| i as usize);
            let mut at = pos.iter().map(|&i| i as usize);
            for &a in cell {
                let dx0 = x0[a as usize] - xp0;
                let w = Vec2::new(fnp[(0, 0)] * dx0.x + fnp[(0, 1)] * dx0.y, fnp[(1, 0)] * dx0.x + fnp[(1, 1)] * dx0.y);
                let mut add = |v: f64| {
                    let kk = &mut k[idx.next().expect("a stabilisation index per add")];
                    kk[0] += v;
                    kk[3] += v;
                    ssum[at.next().expect("a column per add")] += v;
                };
                add(kp);
                for (&nc, gc) in s.n.iter().zip(s.grad) {
                    add(-kp * (nc + gc.dot(&w)));
                }
            }
            for &nb in s.n {
                for &v in &ssum {
                    let kk = &mut k[idx.next().expect("a stabilisation index per add")];
                    kk[0] -= nb * v;
                    kk[3] -= nb * v;
                }
            }
        }
    }

    /// `dR/du` of the prescribed motion [`Model::tangent_of`] and of the first rigid load (see
    /// [`IncrementReport::stiffness`]), at the converged increment `du` to `t1`.
    fn stiffnesses(&self, frame: &Frame, lu: &Factored, k: &[[f64; 4]], du: &[Vec2], t1: f64) -> (f64, f64) {
        let nn = self.nodes.x.len();
        let rigid = self.rigid.first().map_or(f64::NAN, |r| {
            // The compliance of the footing's one degree of freedom under a unit load.
            let mut e = vec![Vec2::zeros(); nn];
            e[r.nodes[0] as usize][r.component] = 1.0;
            let z = solve(frame, lu, &e);
            1.0 / z[r.nodes[0] as usize][r.component]
        });
        let Some(pm) = self.tangent_of.and_then(|i| self.prescribed.get(i)) else { return (f64::NAN, rigid) };
        let u1 = pm.at(t1).0;
        if let Some(b) = &pm.base {
            // A rigid base: the secant of this increment.
            let u0 = if self.qs.motion_u.is_finite() { self.qs.motion_u } else { pm.at(0.0).0 };
            let mut bf = vec![Vec2::zeros(); nn];
            let mut rows = vec![0.0; nn];
            let x1: Vec<Vec2> = self.nodes.x.iter().zip(du).map(|(x, d)| x + d).collect();
            b.add_forces(&x1, b.y0 + u1, &mut bf, &mut rows);
            let r1: f64 = b.nodes.iter().map(|&a| bf[a as usize].y).sum();
            let r0: f64 = b.nodes.iter().map(|&a| self.nodes.reaction[a as usize].y).sum();
            let s = if u1 != u0 { (r1 - r0) / (u1 - u0) } else { self.qs.stiffness };
            return (s, rigid);
        }
        let mut e = vec![Vec2::zeros(); nn];
        for &a in &pm.nodes {
            e[a as usize][pm.component] = 1.0;
        }
        // K_pp - K_pf K_ff^-1 K_fp on the motion's nodes, summed.
        let ke = matvec(&frame.topo.pattern, k, &e);
        let z = solve(frame, lu, &ke);
        let kz = matvec(&frame.topo.pattern, k, &z);
        (pm.nodes.iter().map(|&a| ke[a as usize][pm.component] - kz[a as usize][pm.component]).sum(), rigid)
    }

    /// Accept the converged increment: positions, points, F-bar, energies, then Algorithm 2's
    /// remapping and LME update at the new positions and the masses of the new configuration.
    fn commit(
        &mut self,
        frame: &Frame,
        du: &[Vec2],
        r: &[Vec2],
        evals: Vec<PointEval>,
        t1: f64,
        dt: f64,
    ) -> Result<(), StepError> {
        let nn = self.nodes.x.len();
        // Loads of the converged state, a base's penalty among them (as the explicit assembly
        // books it), and the internal forces in equilibrium with them.
        let mut f_ext = frame.f_ext.clone();
        if self.has_base() {
            let mut rows = vec![0.0; nn];
            let x1: Vec<Vec2> = self.nodes.x.iter().zip(du).map(|(x, d)| x + d).collect();
            for pm in &self.prescribed {
                if let Some(b) = &pm.base {
                    b.add_forces(&x1, b.y0 + pm.at(t1).0, &mut f_ext, &mut rows);
                }
            }
        }
        let f_int: Vec<Vec2> = r.iter().zip(&f_ext).map(|(a, b)| a + b).collect();
        let old_f_int = self.nodes.f_int.clone();
        let old_f_ext = self.nodes.f_ext.clone();
        let old_reaction = self.nodes.reaction.clone();
        {
            let n = &mut self.nodes;
            for a in 0..nn {
                n.du[a] = du[a];
                n.x[a] += du[a];
                n.v[a] = Vec2::zeros();
                n.a[a] = Vec2::zeros();
            }
        }
        let np = self.points.x.len();
        let remap_tol = if self.settings.remap { self.settings.remap_tolerance } else { f64::INFINITY };
        let mut flags = vec![false; np];
        for (p, e) in evals.into_iter().enumerate() {
            let pts = &mut self.points;
            pts.x[p] = e.x;
            pts.f[p] = e.f;
            pts.vol[p] = e.j * pts.vol0[p];
            pts.stress[p] = e.sigma;
            if !pts.hist.is_empty() {
                pts.hist[p] = e.hist;
            }
            flags[p] = stretched(&e.f, &pts.f_remap[p], remap_tol);
        }
        let (remapped, nelder_mead) = self.after_increment(flags, t1)?;
        // Forces of the converged state (assemble recomputed them with the new functions; keep
        // those that are in equilibrium), and the reactions (no inertia).
        self.nodes.f_int.copy_from_slice(&f_int);
        self.nodes.f_ext.copy_from_slice(&f_ext);
        self.set_quasi_static_reaction();
        let n = &self.nodes;
        let (mut w_int, mut w_ext) = (0.0, 0.0);
        for a in 0..nn {
            let d = n.du[a];
            w_int += 0.5 * (n.f_int[a] + old_f_int[a]).dot(&d);
            let pr = Vec2::new(n.prescribed[a][0] as u8 as f64, n.prescribed[a][1] as u8 as f64);
            let support = (n.reaction[a] + old_reaction[a]).component_mul(&pr);
            w_ext += 0.5 * (n.f_ext[a] + old_f_ext[a] + support).dot(&d);
        }
        self.energies.internal += w_int;
        self.energies.external += w_ext;
        self.energies.kinetic = 0.0;
        self.last = StepReport { dt, dt_stable: self.stable_dt(), remapped, nelder_mead };
        Ok(())
    }
}

/// Add a rigid base's penalty on the trial positions to `r` (with the sign of `f_int`) and its
/// tangent (forward differences of each edge's force in its two nodes' positions) to `k`, each
/// where given.
fn base_terms(
    b: &crate::boundary::RigidBase,
    x: &[Vec2],
    du: &[Vec2],
    yb: f64,
    mut r: Option<&mut [Vec2]>,
    frame: &Frame,
    mut k: Option<&mut [[f64; 4]]>,
) {
    for &[a, c] in &b.edges {
        let (a, c) = (a as usize, c as usize);
        let (xa, xc) = (x[a] + du[a], x[c] + du[c]);
        let Some(e) = b.edge_force(xa, xc, yb) else { continue };
        if let Some(r) = r.as_deref_mut() {
            r[a] -= e.force[0];
            r[c] -= e.force[1];
        }
        let Some(k) = k.as_deref_mut() else { continue };
        let h = 1e-7 * (xc - xa).norm().max(1e-12);
        for (node, comp) in [(a, 0usize), (a, 1), (c, 0), (c, 1)] {
            let (mut ya, mut yc) = (xa, xc);
            if node == a {
                ya[comp] += h;
            } else {
                yc[comp] += h;
            }
            let f2 = b.edge_force(ya, yc, yb).map_or([Vec2::zeros(); 2], |e| e.force);
            for (row, i) in [(a, 0usize), (c, 1)] {
                // The residual carries -force: its derivative in each row component.
                for rc in 0..2 {
                    let d = -(f2[i][rc] - e.force[i][rc]) / h;
                    if d != 0.0 {
                        k[frame.topo.pattern.find(row, node)][2 * rc + comp] += d;
                    }
                }
            }
        }
    }
}

/// `K v` on the block pattern (every component).
fn matvec(pat: &Pattern, k: &[[f64; 4]], v: &[Vec2]) -> Vec<Vec2> {
    let mut out = vec![Vec2::zeros(); v.len()];
    for b in 0..v.len() {
        let vb = v[b];
        if vb == Vec2::zeros() {
            continue;
        }
        for idx in pat.start[b]..pat.start[b + 1] {
            let a = pat.rows[idx] as usize;
            let kk = &k[idx];
            out[a].x += kk[0] * vb.x + kk[1] * vb.y;
            out[a].y += kk[2] * vb.x + kk[3] * vb.y;
        }
    }
    out
}

/// The factored free-free tangent ([`crate::linear_solve`]).
fn factor(frame: &Frame, k: &[[f64; 4]]) -> Result<Factored, Failure> {
    frame.structure.factor(k.as_flattened()).map_err(|reason| Failure { iterations: 0, residual: f64::NAN, reason })
}

/// Solve `K_ff x = rhs_f` (the rhs summed per equation); the result on every component (0 where
/// there is no equation).
fn solve(frame: &Frame, lu: &Factored, rhs: &[Vec2]) -> Vec<Vec2> {
    let mut b = Col::<f64>::zeros(frame.neq);
    for (a, e) in frame.eq.iter().enumerate() {
        for c in 0..2 {
            if e[c] >= 0 {
                b[e[c] as usize] += rhs[a][c];
            }
        }
    }
    let x = lu.solve(&b);
    frame
        .eq
        .iter()
        .map(|e| {
            Vec2::new(if e[0] >= 0 { x[e[0] as usize] } else { 0.0 }, if e[1] >= 0 { x[e[1] as usize] } else { 0.0 })
        })
        .collect()
}

/// `f` on every point's record, on every core. Where it fails, the failure of the first failing
/// point in order is returned on any number of threads (rayon returns any of the errors): the
/// records are then visited once more, in order, up to it.
fn for_each_point<F>(evals: &mut [PointEval], f: F) -> Result<(), Failure>
where
    F: Fn(usize, &mut PointEval) -> Result<(), Failure> + Sync,
{
    evals.par_iter_mut().with_min_len(128).enumerate().try_for_each(|(p, e)| f(p, e)).or_else(|err| {
        for (p, e) in evals.iter_mut().enumerate() {
            f(p, e)?;
        }
        Err(err)
    })
}

/// Norm of the residual on the equations (summed per equation).
fn free_norm(frame: &Frame, r: &[Vec2]) -> f64 {
    let mut b = vec![0.0; frame.neq];
    for (a, e) in frame.eq.iter().enumerate() {
        for c in 0..2 {
            if e[c] >= 0 {
                b[e[c] as usize] += r[a][c];
            }
        }
    }
    b.iter().map(|v| v * v).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    fn model(scene: &str, sets: &[(&str, &str)]) -> Model {
        let text = std::fs::read_to_string(format!("{}/../examples/scenes/{scene}.toml", env!("CARGO_MANIFEST_DIR")))
            .expect("scene");
        let sets: Vec<(String, String)> = sets.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
        Scene::from_toml_with(&text, &sets).expect("scene parses").build().expect("scene builds")
    }

    /// The assembled tangent against a central difference of the residual, along a direction.
    fn tangent_error(m: &Model, t1: f64, scale_u: f64) -> f64 {
        let frame = m.frame(t1).ok().expect("frame");
        let nn = m.nodes.x.len();
        let pseudo = |i: usize, c: usize| (((i * 7919 + c * 104729) % 1000) as f64 / 1000.0 - 0.5) * scale_u;
        let mut du = frame.du_presc.clone();
        for a in 0..nn {
            for c in 0..2 {
                if frame.eq[a][c] >= 0 {
                    du[a][c] = pseudo(a, c);
                }
            }
        }
        let dir: Vec<Vec2> = (0..nn)
            .map(|a| {
                Vec2::new(
                    if frame.eq[a][0] >= 0 { pseudo(a + 13, 1) } else { 0.0 },
                    if frame.eq[a][1] >= 0 { pseudo(a + 29, 0) } else { 0.0 },
                )
            })
            .collect();
        let dt = t1 - m.time;
        let (_, k, _, _) = m.evaluate(&frame, &du, t1, dt).ok().expect("evaluate");
        let kv = matvec(&frame.topo.pattern, &k, &dir);
        let lu = factor(&frame, &k).ok().expect("factor");
        let x = solve(&frame, &lu, &kv);
        let back: f64 = x.iter().zip(&dir).map(|(a, b)| (a - b).norm_squared()).sum::<f64>().sqrt()
            / dir.iter().map(|d| d.norm_squared()).sum::<f64>().sqrt();
        eprintln!("solve error {back:.3e}");
        let eps = 1e-4;
        let plus: Vec<Vec2> = du.iter().zip(&dir).map(|(u, d)| u + d * eps).collect();
        let minus: Vec<Vec2> = du.iter().zip(&dir).map(|(u, d)| u - d * eps).collect();
        let (rp, ..) = m.evaluate_with(&frame, &plus, t1, dt, false).ok().expect("plus");
        let (rm, ..) = m.evaluate_with(&frame, &minus, t1, dt, false).ok().expect("minus");
        let (mut num, mut den) = (0.0, 0.0);
        for a in 0..nn {
            for c in 0..2 {
                if frame.eq[a][c] >= 0 {
                    let fd = (rp[a][c] - rm[a][c]) / (2.0 * eps);
                    num += (kv[a][c] - fd).powi(2);
                    den += fd * fd;
                }
            }
        }
        (num / den).sqrt()
    }

    #[test]
    fn the_tangent_is_the_derivative_of_the_residual() {
        for (name, sets, t1, u) in [
            ("cook_membrane", vec![("mesh.divisions", "4"), ("solver.stabilization", "0")], 5e-4, 1e-4),
            (
                "cook_membrane",
                vec![("mesh.divisions", "4"), ("solver.fbar", "false"), ("solver.stabilization", "0")],
                5e-4,
                1e-4,
            ),
            ("cook_membrane", vec![("mesh.divisions", "4")], 5e-4, 1e-4),
            ("footing_vm", vec![("mesh.divisions", "6")], 1.0, 1e-4),
            ("footing_vm_large", vec![("mesh.divisions", "6")], 1.0, 1e-4),
            // The footing with sides and rounded corners, 2 cm into the soil before equilibrium.
            ("footing_penetration", vec![("mesh.divisions", "20")], 0.02, 1e-3),
            ("compression_cylinder", vec![("mesh.divisions", "4")], 1.0, 1e-3),
            // Neo-Hookean under large strain, three points per triangle: the patch pressure
            // differs from its points' own (fbar::force_stress).
            ("rubber_block", vec![("mesh.divisions", "4")], 1.5, 1e-4),
            ("rubber_block", vec![("mesh.divisions", "4"), ("solver.volumetric_stabilization", "0.1")], 1.5, 1e-4),
        ] {
            let m = model(name, &sets);
            let e = tangent_error(&m, t1, u);
            eprintln!("{name} {sets:?}: relative tangent error {e:.3e}");
            assert!(e < 1e-4, "{name} {sets:?}: relative tangent error {e:.3e}");
        }
    }

    /// The same on the plastic plateau, after 10 increments to u = 10 mm: the start state has
    /// plastic history and most points of the mechanism yield in the trial. Measured: 2.4e-5 at
    /// 6 and 3.3e-5 at 10 divisions. The probe is 1e-4 m: at 1e-6 m (strain increments of
    /// about 1e-6, ten times [`FD_STEP`]) points that sit on the yield surface at the start of the
    /// increment straddle the elastic-plastic kink of the return mapping, and the residual has no
    /// derivative there (3.5e-2 at 10 divisions); that is the kink, not the tangent.
    #[test]
    fn the_tangent_is_the_derivative_of_the_residual_on_the_plastic_plateau() {
        for (scene, div) in [("footing_vm", "6"), ("footing_vm", "10"), ("footing_dp", "8"), ("footing_dp", "12")] {
            let mut m = model(scene, &[("mesh.divisions", div), ("solver.mode", "\"quasi_static\"")]);
            for i in 1..=10 {
                m.advance_quasi_static(0.2 * i as f64, |_, _| {}).expect("advance");
            }
            assert!(m.points.hist.iter().any(|h| h.eps_p > 1e-3), "the mechanism has yielded");
            let e = tangent_error(&m, 2.2, 1e-4);
            eprintln!("{scene} at u = 10 mm, {div} divisions: relative tangent error {e:.3e}");
            assert!(e < 1e-4, "{div} divisions: relative tangent error {e:.3e}");
        }
    }
}
