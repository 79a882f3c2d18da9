//! Local Max-Ent (LME) shape functions (Arroyo and Ortiz; the paper's eq. 1-8, Algorithm 1).
//!
//! # What is computed
//!
//! For a point `x` and neighbour nodes `x_a` the LME shape functions are (eq. 1, 2)
//!
//! ```text
//! N_a(x) = exp(-beta |x - x_a|^2 + lambda* . (x - x_a)) / Z(x, lambda*),
//! Z(x, lambda) = sum_a exp(-beta |x - x_a|^2 + lambda . (x - x_a)),
//! ```
//!
//! where `lambda*` \[1/m\] is the unique minimiser of the strictly convex
//! `g(lambda) = log Z(x, lambda)`. Its gradient is `r = sum_a N_a (x - x_a)` \[m\] (eq. 5) and
//! its Hessian `J = sum_a N_a (x - x_a) (x - x_a)^T - r r^T` \[m^2\] (eq. 4). The gradients are
//! eq. 3, `grad N_a = -N_a J^-1 (x - x_a)` \[1/m\].
//!
//! # Numerics
//!
//! * Everything is done internally in the dimensionless variables `s_a = sqrt(beta) (x - x_a)`
//!   and `mu = lambda / sqrt(beta)`, so the exponents are `-|s_a|^2 + mu . s_a`. The maximal
//!   exponent is subtracted before `exp` and `log Z` is computed as `m + ln(sum exp(e_a - m))`.
//! * `J` is accumulated in the centred (two-pass) form `sum_a N_a (d_a - r)(d_a - r)^T`, which
//!   equals eq. 4 but has no cancellation when `|r|` is large (points close to the hull).
//! * The gradients use the centred form `grad N_a = -N_a J^-1 (d_a - r)`, `d_a = x - x_a`. At the
//!   converged multiplier (`r = 0`) this is eq. 3; for the tiny residual left by the iteration
//!   it makes `sum_a grad N_a = 0` and `sum_a x_a (x) grad N_a = I` hold to round-off,
//!   independently of `r`.
//! * Main path: plain Newton on `lambda` from the given (warm-start) `lambda`, no line search.
//!   It fails on the iteration cap, `det(beta J) <= 1e-14` (ill-conditioned / singular `J`),
//!   non-finite values, or an increase of `g` by more than [`NEWTON_MAX_G_INCREASE`].
//! * Fallback: the modified Nelder-Mead of Algorithm 1 on `g` (with the spin step, eq. 7-8,
//!   Table 1 parameters), then a Newton polish from its result.
//! * A point coinciding (to `|x - x_a| sqrt(beta) < 1e-10`) with a node that is a vertex
//!   (extreme point) of the convex hull of its neighbours returns the Kronecker-delta limit:
//!   `N_a = 1` at that node, `0` elsewhere, **all gradients set to zero** (the one-sided limits
//!   are direction dependent at a hull vertex), `lambda` left unchanged and
//!   [`LmeReport::hull_vertex`] set.
//!
//! `evaluate` performs no heap allocation: the output slices are used as scratch.

use crate::Vec2;
use nalgebra::Matrix2;
use thiserror::Error;

/// Newton gives up (and Nelder-Mead takes over) when `g = log Z` grows by more than this
/// (dimensionless) in one step: a strongly overshooting start.
pub const NEWTON_MAX_G_INCREASE: f64 = 5.0;

/// `det(beta J)` (dimensionless) at or below which `J` counts as singular for Newton.
pub const NEWTON_MIN_SCALED_DET: f64 = 1e-14;

/// `|x - x_a| sqrt(beta)` below which `x` is taken to coincide with node `a`.
pub const COINCIDENCE_TOLERANCE: f64 = 1e-10;

/// Angular tolerance \[rad\] of the hull tests: the largest angular gap between the directions
/// `x_a - x` is compared with `pi` with this margin (a point is "on the hull boundary" when the
/// gap is `>= pi - HULL_ANGLE_TOLERANCE`).
pub const HULL_ANGLE_TOLERANCE: f64 = 1e-9;

/// Maximum number of spin steps per Nelder-Mead iteration (the spin loop always terminates).
pub const MAX_SPINS: usize = 64;

/// Parameters of the modified Nelder-Mead fallback (Algorithm 1; Table 1 values by default).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NelderMeadParams {
    /// Reflection rho (Table 1: 1.0).
    pub rho: f64,
    /// Expansion chi (Table 1: 2.0).
    pub chi: f64,
    /// Contraction gamma (Table 1: 0.5).
    pub gamma: f64,
    /// Shrinkage sigma (Table 1: 0.5).
    pub sigma: f64,
    /// Admissible normalised volume tau of eq. 7 (Table 1: 1e-3).
    pub tau: f64,
    /// Iteration cap (default 2000).
    pub max_iterations: usize,
}

impl Default for NelderMeadParams {
    fn default() -> Self {
        Self { rho: 1.0, chi: 2.0, gamma: 0.5, sigma: 0.5, tau: 1e-3, max_iterations: 2000 }
    }
}

/// Parameters of one LME evaluation.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LmeParams {
    /// Newton converges when `|r| sqrt(beta) < newton_tolerance` (dimensionless; `r` of eq. 5
    /// in metres). Default 1e-12, which makes the linear reproduction error
    /// `|sum N_a x_a - x| = |r|` smaller than `1e-12 h / sqrt(gamma*)` (eq. 6).
    ///
    /// In the explicit step almost every point takes one Newton iteration from its warm start, so
    /// two evaluations (footing_vm at 40 divisions, 1000 steps: 2.5 M of one iteration, 46 k of
    /// none); the second is the cheap shifted one of `eval_shifted`. Measured 2026-12-24, not
    /// kept: starting from the multiplier extrapolated in time (`2 lambda_n - lambda_n-1`) ends
    /// at the warm start in 46 k evaluations at this tolerance, 197 k at 1e-10 and 1.15 M (45%)
    /// at 1e-9. Saving the second evaluation altogether would take a tolerance a thousand times
    /// looser.
    pub newton_tolerance: f64,
    /// Newton iteration cap before Nelder-Mead takes over (default 30). The Newton polish
    /// after Nelder-Mead uses the same cap.
    pub newton_max_iterations: usize,
    /// The fallback.
    pub nelder_mead: NelderMeadParams,
}

impl Default for LmeParams {
    fn default() -> Self {
        Self { newton_tolerance: 1e-12, newton_max_iterations: 30, nelder_mead: NelderMeadParams::default() }
    }
}

/// Which path produced the multiplier.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LmePath {
    /// Newton on lambda converged (also reported for the Kronecker-delta hull-vertex case,
    /// with zero iterations and [`LmeReport::hull_vertex`] set).
    Newton,
    /// Newton failed; modified Nelder-Mead (then a Newton polish) converged.
    NelderMead,
}

/// Report of one evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LmeReport {
    pub path: LmePath,
    /// Newton iterations (the first attempt plus the polish after Nelder-Mead).
    pub newton_iterations: usize,
    pub nelder_mead_iterations: usize,
    /// Final `|r|` \[m\] (eq. 5).
    pub residual: f64,
    /// `x` coincides with a hull vertex of its neighbours: Kronecker delta, zero gradients.
    pub hull_vertex: bool,
    /// `x` lies on the boundary of the convex hull of its neighbours (within
    /// [`HULL_ANGLE_TOLERANCE`]) and the minimiser could not be reached to the tolerance:
    /// `N` is Nelder-Mead's approximation of the limit, the gradients are unreliable.
    pub on_hull_boundary: bool,
}

/// Why an LME evaluation failed.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum LmeError {
    #[error("LME at ({x:.6e}, {y:.6e}): fewer than 3 neighbour nodes ({count})")]
    TooFewNeighbors { x: f64, y: f64, count: usize },
    #[error("LME at ({x:.6e}, {y:.6e}): neither Newton nor Nelder-Mead converged (|r| = {residual:e})")]
    NotConverged { x: f64, y: f64, residual: f64 },
}

/// `g`, scaled residual `r_s = sqrt(beta) r` and scaled Hessian `J_s = beta J` at `mu`,
/// with the shape functions written to `n`.
struct State {
    g: f64,
    r: Vec2,
    j: Matrix2<f64>,
    /// The largest `|s_a|^2` of the evaluation's offsets (what bounds a shift's exponents).
    s2max: f64,
}

#[inline]
fn scaled_offset(x: Vec2, node: Vec2, sb: f64) -> Vec2 {
    (x - node) * sb
}

/// The scaled offsets `s_a = sqrt(beta) (x - x_a)` of the neighbours, written into `out` (one
/// gather of the nodal positions per evaluation; every pass of [`eval_full`] and [`gradients`]
/// reads them from there).
fn scaled_offsets(x: Vec2, nodes: &[Vec2], ids: &[u32], sb: f64, out: &mut [Vec2]) {
    for (o, &id) in out.iter_mut().zip(ids) {
        *o = scaled_offset(x, nodes[id as usize], sb);
    }
}

/// Full evaluation at `mu` (dimensionless multiplier) from the scaled offsets `s` of
/// [`scaled_offsets`]; writes `N_a` into `n`.
///
/// Three passes over the neighbours: the exponents and their largest, the vectorised `exp` of
/// their differences to it, and the moments `Z = sum w_a`, `sum w_a s_a` and `sum w_a s_a s_a^T`
/// together (then `N_a = w_a / Z`). The Hessian is the covariance `J = sum N_a s_a s_a^T - r r^T`:
/// at the minimiser `r = 0`, and the warm start of a step is a few 1e-5 from it, so the raw
/// moments lose nothing there. Far from it (a cold start, the Nelder-Mead fallback's polish),
/// where `|r|^2` reaches 1e-4 of the moments' trace, `J` is taken in the centred form
/// `sum N_a (s_a - r) (s_a - r)^T` of a fourth pass instead.
fn eval_full(s: &[Vec2], mu: Vec2, n: &mut [f64]) -> State {
    let mut m = f64::NEG_INFINITY;
    let mut s2max = 0.0f64;
    for (v, sa) in n.iter_mut().zip(s) {
        let s2 = sa.norm_squared();
        s2max = s2max.max(s2);
        let e = -s2 + mu.dot(sa);
        *v = e;
        if e > m {
            m = e;
        }
    }
    // Every exponent minus the largest is <= 0: the vectorised kernel, then the moments in order.
    crate::fastexp::exp_shifted_in_place(n, m);
    moments(s, n, m, s2max)
}

/// `|delta|^2 max |s_a|^2` below which [`eval_shifted`] replaces [`eval_full`]: every exponent
/// then moves by at most 1e-4, and the cubic Taylor factor of its `exp` is exact to 5e-18.
const SHIFT_SQUARED: f64 = 1e-8;

/// [`eval_full`] at `mu + delta`, from its state and shape functions `n` at `mu`. The exponents
/// move by `delta . s_a`, so the weights are `N_a exp(delta . s_a)` (with `g` for the shift), and
/// for a step as small as Newton's last one from a warm start ([`SHIFT_SQUARED`]) the cubic
/// Taylor factor gives that `exp` to round-off: the pass of the exponents and the `exp` become
/// one pass of products. In the explicit step almost every point takes one Newton iteration, so
/// this is the second of its two evaluations (criterion `lme/newton` 375 ns against 491 ns,
/// 2026-12-24). The products in a pass of their own: folded into the moments' pass, the whole
/// footing_vm at 40 divisions ran 4% slower (19.3 / 19.4 s against 18.7 / 18.5 s, one thread).
fn eval_shifted(s: &[Vec2], delta: Vec2, prev: &State, n: &mut [f64]) -> State {
    for (v, sa) in n.iter_mut().zip(s) {
        let x = delta.dot(sa);
        *v *= 1.0 + x * (1.0 + x * (0.5 + x * (1.0 / 6.0)));
    }
    moments(s, n, prev.g, prev.s2max)
}

/// The state of the weights `w_a = exp(e_a - shift)` held in `n` (normalised there to
/// `N_a = w_a / Z`): the raw moments `Z = sum w_a`, `sum w_a s_a` and `sum w_a s_a s_a^T` in one
/// pass, `g = shift + log Z`, `r` and the Hessian.
fn moments(s: &[Vec2], n: &mut [f64], shift: f64, s2max: f64) -> State {
    let (mut z, mut rx, mut ry, mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for (&w, sa) in n.iter().zip(s) {
        z += w;
        let (wx, wy) = (w * sa.x, w * sa.y);
        rx += wx;
        ry += wy;
        sxx += wx * sa.x;
        sxy += wx * sa.y;
        syy += wy * sa.y;
    }
    let inv_z = 1.0 / z;
    for v in n.iter_mut() {
        *v *= inv_z;
    }
    let r = Vec2::new(rx * inv_z, ry * inv_z);
    let (sxx, sxy, syy) = (sxx * inv_z, sxy * inv_z, syy * inv_z);
    let j = if r.norm_squared() <= RAW_MOMENTS * (sxx + syy) {
        Matrix2::new(sxx - r.x * r.x, sxy - r.x * r.y, sxy - r.x * r.y, syy - r.y * r.y)
    } else {
        let (mut jxx, mut jxy, mut jyy) = (0.0, 0.0, 0.0);
        for (&w, sa) in n.iter().zip(s) {
            let c = sa - r;
            jxx += w * c.x * c.x;
            jxy += w * c.x * c.y;
            jyy += w * c.y * c.y;
        }
        Matrix2::new(jxx, jxy, jxy, jyy)
    };
    State { g: shift + z.ln(), r, j, s2max }
}

/// `|r|^2` over the trace of the second moments below which [`eval_full`] takes the Hessian from
/// the raw moments (it cancels at most four digits of them there).
const RAW_MOMENTS: f64 = 1e-4;

/// `g(mu) = log Z` only (two passes, nothing stored): the Nelder-Mead objective.
fn eval_g(x: Vec2, nodes: &[Vec2], ids: &[u32], sb: f64, mu: Vec2) -> f64 {
    let expo = |id: u32| {
        let s = scaled_offset(x, nodes[id as usize], sb);
        -s.norm_squared() + mu.dot(&s)
    };
    let m = ids.iter().map(|&id| expo(id)).fold(f64::NEG_INFINITY, f64::max);
    let z: f64 = ids.iter().map(|&id| (expo(id) - m).exp()).sum();
    let g = m + z.ln();
    if g.is_finite() {
        g
    } else {
        f64::INFINITY
    }
}

/// Outcome of a Newton run.
struct NewtonOutcome {
    converged: bool,
    iterations: usize,
    /// State at the last evaluated `mu` (`n` holds its shape functions).
    state: State,
    /// The `mu` at which `state` was evaluated.
    mu: Vec2,
}

/// Plain Newton on the dimensionless multiplier, no line search.
fn newton(s: &[Vec2], mu0: Vec2, tol: f64, max_iterations: usize, n: &mut [f64]) -> NewtonOutcome {
    let mut mu = mu0;
    let mut g_prev = f64::INFINITY;
    let mut iterations = 0;
    let mut state = eval_full(s, mu, n);
    loop {
        let finite = state.g.is_finite() && state.r.iter().all(|v| v.is_finite());
        if finite && state.r.norm() < tol {
            return NewtonOutcome { converged: true, iterations, state, mu };
        }
        let det = state.j.determinant();
        let fail = !finite
            || !det.is_finite()
            || det <= NEWTON_MIN_SCALED_DET
            || state.g > g_prev + NEWTON_MAX_G_INCREASE
            || iterations >= max_iterations;
        if fail {
            return NewtonOutcome { converged: false, iterations, state, mu };
        }
        // Closed-form 2x2 solve J delta = r.
        let j = &state.j;
        let delta =
            Vec2::new(j[(1, 1)] * state.r.x - j[(0, 1)] * state.r.y, j[(0, 0)] * state.r.y - j[(1, 0)] * state.r.x)
                / det;
        g_prev = state.g;
        mu -= delta;
        iterations += 1;
        state = if delta.norm_squared() * state.s2max < SHIFT_SQUARED {
            eval_shifted(s, -delta, &state, n)
        } else {
            eval_full(s, mu, n)
        };
    }
}

/// Normalised volume of a 2D simplex (eq. 7, 8 with n = 2):
/// `von(S) = |det[v1 - v0, v2 - v0]| / (2! diam(S)^2)`. Zero for a degenerate simplex.
pub fn normalized_volume(s: &[Vec2; 3]) -> f64 {
    let a = s[1] - s[0];
    let b = s[2] - s[0];
    let det = (a.x * b.y - a.y * b.x).abs();
    let diam2 = a.norm_squared().max(b.norm_squared()).max((s[2] - s[1]).norm_squared());
    if diam2 > 0.0 {
        det / (2.0 * diam2)
    } else {
        0.0
    }
}

/// Diameter of a simplex (largest vertex distance).
fn diameter(s: &[Vec2; 3]) -> f64 {
    (s[1] - s[0]).norm().max((s[2] - s[0]).norm()).max((s[2] - s[1]).norm())
}

/// Rotate `p` about `c` by the arc length `arc` (positive: counter-clockwise); the angle is
/// capped at pi/2.
fn rotate_about(p: Vec2, c: Vec2, arc: f64) -> Vec2 {
    let d = p - c;
    let rad = d.norm();
    if rad == 0.0 {
        return p;
    }
    let theta = (arc / rad).clamp(-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2);
    let (sn, cs) = theta.sin_cos();
    c + Vec2::new(cs * d.x - sn * d.y, sn * d.x + cs * d.y)
}

/// One spin step of Algorithm 1 (step 2, Fig. 1b) on a simplex whose vertex `s[0]` is the best.
///
/// The two worst vertices are rotated about the best one, each by the arc length
/// `Delta d = diam(S)/10`, in opposite senses (a common sense would be a rigid rotation that
/// leaves `von` unchanged). The two candidates (`+/-` and `-/+`, the `2! = 2` possibilities in
/// 2D) are compared and the one with the **largest** normalised volume (eq. 7) is returned.
/// (Algorithm 1 literally says "choose the smallest von", which contradicts the text of
/// section 2.1 — "the choice ... defined by the better normalized volume" — and the purpose
/// of the step; the text is followed.)
pub fn spin(s: &[Vec2; 3]) -> [Vec2; 3] {
    let dd = diameter(s) / 10.0;
    let a = [s[0], rotate_about(s[1], s[0], dd), rotate_about(s[2], s[0], -dd)];
    let b = [s[0], rotate_about(s[1], s[0], -dd), rotate_about(s[2], s[0], dd)];
    if normalized_volume(&a) >= normalized_volume(&b) {
        a
    } else {
        b
    }
}

/// Step 2 of Algorithm 1: while `von(S) < tau` (eq. 7) apply [`spin`], at most
/// [`MAX_SPINS`] times. Returns the simplex and the number of spins performed. (A simplex with
/// one vertex much closer to the best one than the diameter cannot reach `tau` by rotations
/// alone; the cap ends the loop and Nelder-Mead proceeds.)
pub fn spin_step(s: &[Vec2; 3], tau: f64) -> ([Vec2; 3], usize) {
    let mut v = *s;
    let mut spins = 0;
    while normalized_volume(&v) < tau && spins < MAX_SPINS {
        v = spin(&v);
        spins += 1;
    }
    (v, spins)
}

/// Sort the simplex by objective value, best first.
fn order(v: &mut [Vec2; 3], f: &mut [f64; 3]) {
    for i in 1..3 {
        let mut k = i;
        while k > 0 && f[k] < f[k - 1] {
            f.swap(k, k - 1);
            v.swap(k, k - 1);
            k -= 1;
        }
    }
}

/// Result of [`nelder_mead`].
#[derive(Debug, Clone, Copy)]
pub struct NelderMeadResult {
    /// The best vertex.
    pub best: Vec2,
    /// Its objective value.
    pub f_best: f64,
    pub iterations: usize,
    /// `f(worst) - f(best)` fell below the tolerance (or the simplex collapsed to a point).
    pub converged: bool,
}

/// Stopping test of Nelder-Mead: `f(worst) - f(best) < NM_ABS_TOL + NM_REL_TOL |f(best)|`.
pub const NM_ABS_TOL: f64 = 1e-15;
/// See [`NM_ABS_TOL`].
pub const NM_REL_TOL: f64 = 1e-15;

/// The modified Nelder-Mead of Algorithm 1 minimising `f` over the plane from the simplex
/// `v` (any order). Generic over the objective so that it can be tested on its own.
pub fn nelder_mead<F: FnMut(Vec2) -> f64>(mut f: F, mut v: [Vec2; 3], p: &NelderMeadParams) -> NelderMeadResult {
    let mut fv = [f(v[0]), f(v[1]), f(v[2])];
    let mut iterations = 0;
    let mut converged = false;
    while iterations < p.max_iterations {
        // 1. Order.
        order(&mut v, &mut fv);
        let spread = fv[2] - fv[0];
        if spread < NM_ABS_TOL + NM_REL_TOL * fv[0].abs() {
            converged = true;
            break;
        }
        let diam = diameter(&v);
        if diam <= 1e-14 * (1.0 + v[0].norm()) {
            converged = true;
            break;
        }
        iterations += 1;
        // 2. Spin while the simplex is too flat (eq. 7 below tau).
        let (spun, spins) = spin_step(&v, p.tau);
        if spins > 0 {
            v = spun;
            fv[1] = f(v[1]);
            fv[2] = f(v[2]);
            order(&mut v, &mut fv);
        }
        // 3. Reflection.
        let c = (v[0] + v[1]) * 0.5;
        let vr = c + (c - v[2]) * p.rho;
        let fr = f(vr);
        if fr < fv[0] {
            // 4. Expansion.
            let ve = c + (vr - c) * p.chi;
            let fe = f(ve);
            if fe < fr {
                v[2] = ve;
                fv[2] = fe;
            } else {
                v[2] = vr;
                fv[2] = fr;
            }
            continue;
        }
        if fr < fv[1] {
            v[2] = vr;
            fv[2] = fr;
            continue;
        }
        // 5. Contraction.
        if fr < fv[2] {
            let vc = c + (vr - c) * p.gamma;
            let fc = f(vc);
            if fc <= fr {
                v[2] = vc;
                fv[2] = fc;
                continue;
            }
        } else {
            let vc = c - (c - v[2]) * p.gamma;
            let fc = f(vc);
            if fc < fv[2] {
                v[2] = vc;
                fv[2] = fc;
                continue;
            }
        }
        // 6. Shrinkage.
        for i in 1..3 {
            v[i] = v[0] + (v[i] - v[0]) * p.sigma;
            fv[i] = f(v[i]);
        }
    }
    order(&mut v, &mut fv);
    NelderMeadResult { best: v[0], f_best: fv[0], iterations, converged }
}

/// Largest angular gap \[rad\] between the directions `x_a - x` of the neighbours not
/// coinciding with `x`. `> pi`: `x` is outside the hull or at a vertex; `= pi`: on an edge;
/// `< pi`: strictly inside. Uses `scratch` (length `>= ids.len()`) for the angles.
fn max_angular_gap(x: Vec2, nodes: &[Vec2], ids: &[u32], sb: f64, scratch: &mut [f64]) -> f64 {
    let mut m = 0;
    for &id in ids {
        let s = scaled_offset(nodes[id as usize], x, sb);
        if s.norm() >= COINCIDENCE_TOLERANCE {
            scratch[m] = s.y.atan2(s.x);
            m += 1;
        }
    }
    if m < 2 {
        return std::f64::consts::TAU;
    }
    let a = &mut scratch[..m];
    a.sort_unstable_by(f64::total_cmp);
    let mut gap = std::f64::consts::TAU - (a[m - 1] - a[0]);
    for k in 1..m {
        gap = gap.max(a[k] - a[k - 1]);
    }
    gap
}

/// Gradients `grad N_a = -sqrt(beta) N_a J_s^-1 (s_a - r_s)` (eq. 3 in centred form), written
/// over the scaled offsets `s_a` that `grad` holds on entry ([`scaled_offsets`]).
fn gradients(sb: f64, state: &State, n: &[f64], grad: &mut [Vec2]) {
    let j = &state.j;
    let det = j.determinant();
    if !(det.is_finite() && det > 0.0) {
        grad.fill(Vec2::zeros());
        return;
    }
    let f = sb / det;
    let (a, b, d) = (j[(0, 0)], j[(0, 1)], j[(1, 1)]);
    for (g, &nk) in grad.iter_mut().zip(n) {
        let c = *g - state.r;
        let w = -nk * f;
        *g = Vec2::new(d * c.x - b * c.y, a * c.y - b * c.x) * w;
    }
}

/// Evaluate the LME shape functions (eq. 1) and gradients (eq. 3) at `x`.
///
/// - `nodes`: all nodal positions \[m\]; `ids`: the neighbours of `x` (indices into `nodes`).
/// - `beta`: locality (eq. 6) \[1/m^2\], `beta = gamma* / h^2`.
/// - `lambda`: the multiplier \[1/m\], used as the start (warm start) and overwritten with the
///   minimiser. Pass the previous step's value of the same material point (or zero). It is
///   left unchanged in the hull-vertex (Kronecker delta) case.
/// - `n` \[-\], `grad` \[1/m\]: outputs, same length as `ids` (panics otherwise).
///
/// Returns [`LmeError::TooFewNeighbors`] for fewer than 3 neighbours and
/// [`LmeError::NotConverged`] when neither Newton nor Nelder-Mead (plus polish) reaches the
/// tolerance at a point not on the hull boundary (typically: `x` outside the hull of `ids`).
/// No heap allocation.
pub fn evaluate(
    x: Vec2,
    nodes: &[Vec2],
    ids: &[u32],
    beta: f64,
    lambda: &mut Vec2,
    params: &LmeParams,
    n: &mut [f64],
    grad: &mut [Vec2],
) -> Result<LmeReport, LmeError> {
    assert_eq!(n.len(), ids.len(), "lme::evaluate: n.len() != ids.len()");
    assert_eq!(grad.len(), ids.len(), "lme::evaluate: grad.len() != ids.len()");
    if ids.len() < 3 {
        return Err(LmeError::TooFewNeighbors { x: x.x, y: x.y, count: ids.len() });
    }
    let sb = beta.sqrt();
    let tol = params.newton_tolerance;

    // `grad` holds the scaled offsets until the gradients are written over them.
    scaled_offsets(x, nodes, ids, sb, grad);
    // Coincidence with a node: Kronecker delta if that node is a hull vertex.
    let coincident = grad.iter().position(|s| s.norm_squared() < COINCIDENCE_TOLERANCE * COINCIDENCE_TOLERANCE);
    if let Some(k) = coincident {
        if max_angular_gap(x, nodes, ids, sb, n) > std::f64::consts::PI + HULL_ANGLE_TOLERANCE {
            n.fill(0.0);
            n[k] = 1.0;
            grad.fill(Vec2::zeros());
            return Ok(LmeReport {
                path: LmePath::Newton,
                newton_iterations: 0,
                nelder_mead_iterations: 0,
                residual: 0.0,
                hull_vertex: true,
                on_hull_boundary: false,
            });
        }
    }

    // Main path: Newton from the warm start.
    let mu0 = if lambda.iter().all(|v| v.is_finite()) { *lambda / sb } else { Vec2::zeros() };
    let first = newton(grad, mu0, tol, params.newton_max_iterations, n);
    if first.converged {
        gradients(sb, &first.state, n, grad);
        *lambda = first.mu * sb;
        return Ok(LmeReport {
            path: LmePath::Newton,
            newton_iterations: first.iterations,
            nelder_mead_iterations: 0,
            residual: first.state.r.norm() / sb,
            hull_vertex: false,
            on_hull_boundary: false,
        });
    }

    // Fallback: modified Nelder-Mead (Algorithm 1) on g(mu), simplex {mu0, mu0 + e_x, mu0 + e_y}
    // in the dimensionless multiplier, i.e. offsets of sqrt(beta) [1/m] in lambda. A non-finite
    // or exploded start restarts from zero.
    let start = if eval_g(x, nodes, ids, sb, mu0).is_finite() { mu0 } else { Vec2::zeros() };
    let simplex = [start, start + Vec2::x(), start + Vec2::y()];
    let nm = nelder_mead(|mu| eval_g(x, nodes, ids, sb, mu), simplex, &params.nelder_mead);
    let polish = newton(grad, nm.best, tol, params.newton_max_iterations, n);
    let (state, mu) = if polish.converged || polish.state.g <= nm.f_best {
        (polish.state, polish.mu)
    } else {
        (eval_full(grad, nm.best, n), nm.best)
    };
    let residual = state.r.norm() / sb;
    let mut report = LmeReport {
        path: LmePath::NelderMead,
        newton_iterations: first.iterations + polish.iterations,
        nelder_mead_iterations: nm.iterations,
        residual,
        hull_vertex: false,
        on_hull_boundary: false,
    };
    let ok = state.g.is_finite() && state.r.norm() < tol;
    if !ok {
        // Accept the limit only on the hull boundary (the minimiser is at infinity there).
        let gap = max_angular_gap(x, nodes, ids, sb, n);
        let on_boundary = (gap - std::f64::consts::PI).abs() <= HULL_ANGLE_TOLERANCE;
        if !on_boundary || !state.g.is_finite() {
            return Err(LmeError::NotConverged { x: x.x, y: x.y, residual });
        }
        report.on_hull_boundary = true;
        // `n` was used as scratch: recompute.
        let _ = eval_full(grad, mu, n);
    }
    gradients(sb, &state, n, grad);
    *lambda = mu * sb;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neighbors::support_radius;
    use proptest::prelude::*;

    /// `nx x ny` grid of spacing `h` over `[0, (nx-1)h] x [0, (ny-1)h]`; interior nodes
    /// jittered by `jitter[k] * h` (components in [-0.3, 0.3]), boundary nodes kept on the
    /// rectangle so that the hull is the rectangle.
    fn grid(nx: usize, ny: usize, h: f64, jitter: &[(f64, f64)]) -> Vec<Vec2> {
        let mut v = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                let mut p = Vec2::new(i as f64 * h, j as f64 * h);
                let interior = i > 0 && j > 0 && i + 1 < nx && j + 1 < ny;
                if interior && !jitter.is_empty() {
                    let (a, b) = jitter[(j * nx + i) % jitter.len()];
                    p += Vec2::new(a, b) * h;
                }
                v.push(p);
            }
        }
        v
    }

    fn neighbours(nodes: &[Vec2], x: Vec2, r: f64) -> Vec<u32> {
        (0..nodes.len() as u32).filter(|&i| (nodes[i as usize] - x).norm() <= r).collect()
    }

    /// The shifted evaluation is the full one at the shifted multiplier, to round-off, over the
    /// range of shifts where Newton takes it.
    #[test]
    fn a_shifted_evaluation_is_the_full_one_at_the_shifted_multiplier() {
        let h = 0.1;
        let nodes = grid(9, 9, h, &[(0.13, -0.21), (-0.07, 0.18), (0.25, 0.05)]);
        let x = Vec2::new(0.43, 0.37);
        let beta = 1.8 / (h * h);
        let sb: f64 = beta.sqrt();
        let ids = neighbours(&nodes, x, support_radius(beta, 1e-6));
        let mut s = vec![Vec2::zeros(); ids.len()];
        scaled_offsets(x, &nodes, &ids, sb, &mut s);
        let mu = Vec2::new(0.31, -0.17);
        for delta in [Vec2::new(1e-9, -3e-9), Vec2::new(-2e-6, 1e-6), Vec2::new(1.5e-5, 1.5e-5)] {
            let (mut n0, mut n1, mut n2) = (vec![0.0; ids.len()], vec![0.0; ids.len()], vec![0.0; ids.len()]);
            let at = eval_full(&s, mu, &mut n0);
            assert!(delta.norm_squared() * at.s2max < SHIFT_SQUARED);
            n1.copy_from_slice(&n0);
            let shifted = eval_shifted(&s, delta, &at, &mut n1);
            let full = eval_full(&s, mu + delta, &mut n2);
            for (a, b) in n1.iter().zip(&n2) {
                assert!((a - b).abs() <= 1e-15, "N {a} against {b}");
            }
            assert!((shifted.r - full.r).norm() <= 1e-15, "r {:?} against {:?}", shifted.r, full.r);
            assert!((shifted.j - full.j).norm() <= 1e-14, "J {:?} against {:?}", shifted.j, full.j);
            assert!((shifted.g - full.g).abs() <= 1e-14, "g {} against {}", shifted.g, full.g);
        }
    }

    struct Out {
        n: Vec<f64>,
        grad: Vec<Vec2>,
        report: LmeReport,
        lambda: Vec2,
    }

    fn eval(x: Vec2, nodes: &[Vec2], ids: &[u32], beta: f64, lambda0: Vec2) -> Result<Out, LmeError> {
        let mut n = vec![0.0; ids.len()];
        let mut grad = vec![Vec2::zeros(); ids.len()];
        let mut lambda = lambda0;
        let p = LmeParams::default();
        let report = evaluate(x, nodes, ids, beta, &mut lambda, &p, &mut n, &mut grad)?;
        Ok(Out { n, grad, report, lambda })
    }

    /// Max violation of the four invariants, made dimensionless with `h`.
    fn invariant_errors(x: Vec2, nodes: &[Vec2], ids: &[u32], o: &Out, h: f64) -> [f64; 4] {
        let mut sn = 0.0;
        let mut sx = Vec2::zeros();
        let mut sg = Vec2::zeros();
        let mut sxg = Matrix2::zeros();
        for (k, &id) in ids.iter().enumerate() {
            let xa = nodes[id as usize];
            sn += o.n[k];
            sx += xa * o.n[k];
            sg += o.grad[k];
            sxg += xa * o.grad[k].transpose();
        }
        [(sn - 1.0).abs(), (sx - x).norm() / h, sg.norm() * h, (sxg - Matrix2::identity()).abs().max()]
    }

    fn assert_invariants(x: Vec2, nodes: &[Vec2], ids: &[u32], o: &Out, h: f64, tol: f64) {
        let e = invariant_errors(x, nodes, ids, o, h);
        for (name, v) in ["sum N", "sum N x", "sum grad N", "sum x grad N"].iter().zip(e) {
            assert!(v < tol, "{name}: error {v:e} at {x:?} ({:?})", o.report);
        }
        assert!(o.n.iter().all(|&v| (0.0..=1.0).contains(&v)));
    }

    /// A point strictly inside the rectangle `[0, w] x [0, t]`: `mode` 0 uniform, 1 within
    /// `0.05 h` of an edge, 2 within `0.05 h` of a corner (both coordinates).
    fn point_in(w: f64, t: f64, h: f64, mode: u8, u: f64, v: f64, side: u8) -> Vec2 {
        let near = |q: f64| 1e-4 * h + q * 0.05 * h;
        let (mut px, mut py) = (u * w, v * t);
        match mode {
            0 => {
                px = (1e-3 + u * (1.0 - 2e-3)) * w;
                py = (1e-3 + v * (1.0 - 2e-3)) * t;
            }
            1 => match side % 4 {
                0 => py = near(v),
                1 => py = t - near(v),
                2 => px = near(u),
                _ => px = w - near(u),
            },
            _ => {
                px = if side & 1 == 0 { near(u) } else { w - near(u) };
                py = if side & 2 == 0 { near(v) } else { t - near(v) };
            }
        }
        Vec2::new(px, py)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        #[test]
        fn invariants_at_random_points(
            gamma in 0.8f64..4.0,
            log_h in -2.0f64..1.0,
            jitter in proptest::collection::vec((-0.3f64..0.3, -0.3f64..0.3), 1..40),
            mode in 0u8..3,
            side in 0u8..4,
            u in 0.0f64..1.0,
            v in 0.0f64..1.0,
            all_nodes in proptest::bool::ANY,
        ) {
            let h = 10f64.powf(log_h);
            let beta = gamma / (h * h);
            let (nx, ny) = (7, 6);
            let nodes = grid(nx, ny, h, &jitter);
            let x = point_in(6.0 * h, 5.0 * h, h, mode, u, v, side);
            let ids = if all_nodes {
                (0..nodes.len() as u32).collect()
            } else {
                neighbours(&nodes, x, support_radius(beta, 1e-6))
            };
            let o = eval(x, &nodes, &ids, beta, Vec2::zeros()).unwrap();
            assert_invariants(x, &nodes, &ids, &o, h, 1e-10);
            // Warm start from the converged multiplier: immediate convergence.
            let o2 = eval(x, &nodes, &ids, beta, o.lambda).unwrap();
            prop_assert_eq!(o2.report.path, LmePath::Newton);
            prop_assert!(o2.report.newton_iterations <= 1);
        }

        #[test]
        fn gradients_match_finite_differences(
            gamma in 0.8f64..4.0,
            jitter in proptest::collection::vec((-0.3f64..0.3, -0.3f64..0.3), 1..40),
            mode in 0u8..3,
            side in 0u8..4,
            u in 0.0f64..1.0,
            v in 0.0f64..1.0,
        ) {
            let h = 0.5;
            let beta = gamma / (h * h);
            let nodes = grid(6, 6, h, &jitter);
            // Keep the FD stencil inside the hull.
            let x = point_in(5.0 * h, 5.0 * h, h, mode, u, v, side);
            let x = x.map(|c| c.clamp(2e-3 * h, 5.0 * h - 2e-3 * h));
            let ids: Vec<u32> = (0..nodes.len() as u32).collect();
            let o = eval(x, &nodes, &ids, beta, Vec2::zeros()).unwrap();
            let eps = 1e-5 * h;
            let gmax = o.grad.iter().map(|g| g.norm()).fold(1.0 / h, f64::max);
            for dir in 0..2 {
                let mut e = Vec2::zeros();
                e[dir] = eps;
                let p = eval(x + e, &nodes, &ids, beta, o.lambda).unwrap();
                let m = eval(x - e, &nodes, &ids, beta, o.lambda).unwrap();
                for k in 0..ids.len() {
                    let fd = (p.n[k] - m.n[k]) / (2.0 * eps);
                    let err = (fd - o.grad[k][dir]).abs();
                    prop_assert!(err < 1e-6 * gmax, "node {k} dir {dir}: fd {fd:e} vs {:e}", o.grad[k][dir]);
                }
            }
        }
    }

    #[test]
    fn kronecker_delta_at_rectangle_corners() {
        for &(h, gamma) in &[(1.0, 0.8), (0.01, 4.0), (3.0, 1.8)] {
            let beta = gamma / (h * h);
            let nodes = grid(5, 4, h, &[(0.1, -0.2)]);
            let ids: Vec<u32> = (0..nodes.len() as u32).collect();
            for corner in [0usize, 4, 15, 19] {
                let x = nodes[corner];
                let o = eval(x, &nodes, &ids, beta, Vec2::zeros()).unwrap();
                assert!(o.report.hull_vertex);
                for (k, &v) in o.n.iter().enumerate() {
                    let want = if k == corner { 1.0 } else { 0.0 };
                    assert!((v - want).abs() < 1e-10, "corner {corner} node {k}: {v}");
                }
                assert!(o.grad.iter().all(|g| g.norm() == 0.0));
            }
            // An interior node is not a hull vertex: regular evaluation, N_a(x_b) close to
            // delta but not exactly (LME is not interpolating in the interior).
            let x = nodes[6];
            let o = eval(x, &nodes, &ids, beta, Vec2::zeros()).unwrap();
            assert!(!o.report.hull_vertex);
            assert_invariants(x, &nodes, &ids, &o, h, 1e-10);
            // A node on an edge (not a vertex) of the hull: limit along the edge.
            let x = nodes[2];
            let o = eval(x, &nodes, &ids, beta, Vec2::zeros()).unwrap();
            assert!(!o.report.hull_vertex);
            let s: f64 = o.n.iter().sum();
            assert!((s - 1.0).abs() < 1e-12);
            let sx: Vec2 = ids.iter().map(|&i| nodes[i as usize] * o.n[i as usize]).sum();
            assert!((sx - x).norm() < 1e-8 * h, "{:?} {:?}", sx - x, o.report);
        }
    }

    #[test]
    fn nelder_mead_recovers_when_newton_fails() {
        let h = 1.0;
        let beta = 2.0 / (h * h);
        let nodes = grid(6, 6, h, &[(0.2, -0.1), (-0.25, 0.05), (0.0, 0.3)]);
        let ids: Vec<u32> = (0..nodes.len() as u32).collect();
        let x = Vec2::new(2.3 * h, 1.7 * h);
        let sb = beta.sqrt();
        let p = LmeParams::default();
        for start in [Vec2::new(1e4, 7e3) * sb, Vec2::new(-300.0, 40.0) * sb, Vec2::new(50.0, -50.0) * sb] {
            // Plain Newton from this start fails ...
            let mut scratch = vec![0.0; ids.len()];
            let mut offsets = vec![Vec2::zeros(); ids.len()];
            scaled_offsets(x, &nodes, &ids, sb, &mut offsets);
            let nt = newton(&offsets, start / sb, p.newton_tolerance, p.newton_max_iterations, &mut scratch);
            assert!(!nt.converged);
            // ... and evaluate recovers through Nelder-Mead.
            let o = eval(x, &nodes, &ids, beta, start).unwrap();
            assert_eq!(o.report.path, LmePath::NelderMead, "{:?}", o.report);
            assert!(o.report.nelder_mead_iterations > 0);
            assert_invariants(x, &nodes, &ids, &o, h, 1e-10);
            let reference = eval(x, &nodes, &ids, beta, Vec2::zeros()).unwrap();
            assert_eq!(reference.report.path, LmePath::Newton);
            assert!((o.lambda - reference.lambda).norm() < 1e-8 * sb);
        }
    }

    #[test]
    fn near_boundary_large_beta_from_zero() {
        // Very close to the hull with a large beta: whichever path is taken, the result
        // satisfies the invariants.
        let h = 1.0;
        let beta = 4.0 / (h * h);
        let nodes = grid(5, 5, h, &[]);
        let ids: Vec<u32> = (0..nodes.len() as u32).collect();
        for x in [Vec2::new(1.37, 1e-6), Vec2::new(1e-5, 2e-5), Vec2::new(3.999_99, 2.5)] {
            let o = eval(x, &nodes, &ids, beta, Vec2::zeros()).unwrap();
            assert_invariants(x, &nodes, &ids, &o, h, 1e-10);
        }
    }

    #[test]
    fn spin_repairs_flat_simplices() {
        let tau = NelderMeadParams::default().tau;
        let cases = [
            [Vec2::zeros(), Vec2::new(1.0, 0.0), Vec2::new(2.0, 1e-9)],
            [Vec2::zeros(), Vec2::new(-1.0, 0.0), Vec2::new(2.0, 0.0)],
            [Vec2::new(3.0, 4.0), Vec2::new(3.0, 4.5), Vec2::new(3.0, 4.0 + 1e-2)],
            [Vec2::new(-1.0, 2.0), Vec2::new(5.0, 8.0), Vec2::new(2.0, 5.0 + 1e-7)],
        ];
        for s in cases {
            let before = normalized_volume(&s);
            assert!(before < tau, "{before}");
            let one = normalized_volume(&spin(&s));
            assert!(one > before, "a single spin improves von: {before:e} -> {one:e}");
            let (t, count) = spin_step(&s, tau);
            assert!((1..=3).contains(&count), "{count} spins");
            assert_eq!(t[0], s[0], "the best vertex stays");
            let after = normalized_volume(&t);
            assert!(after >= tau, "von {before:e} -> {after:e}");
            // A rotation about the best vertex keeps the distances to it.
            for i in 1..3 {
                assert!(((t[i] - t[0]).norm() - (s[i] - s[0]).norm()).abs() < 1e-12);
            }
        }
        // Hopeless by rotation (one vertex at 1e-4 diam from the best): the loop is capped.
        let s = [Vec2::zeros(), Vec2::x(), Vec2::new(1e-4, 1e-12)];
        let (t, count) = spin_step(&s, tau);
        assert_eq!(count, MAX_SPINS);
        assert!(normalized_volume(&t) < tau);
        // A good simplex is left alone.
        let s = [Vec2::zeros(), Vec2::x(), Vec2::new(0.3, 0.8)];
        assert_eq!(spin_step(&s, tau), (s, 0));
        // Right isosceles triangle with legs 1: |det| = 1, diam^2 = 2, von = 1 / (2! * 2).
        let s = [Vec2::zeros(), Vec2::x(), Vec2::y()];
        assert!((normalized_volume(&s) - 0.25).abs() < 1e-15);
    }

    #[test]
    fn nelder_mead_minimises_an_anisotropic_quadratic_from_a_flat_simplex() {
        let target = Vec2::new(3.0, -2.0);
        let f = |p: Vec2| {
            let d = p - target;
            1.0 + 50.0 * d.x * d.x + 0.5 * d.y * d.y + 3.0 * d.x * d.y
        };
        let flat = [Vec2::zeros(), Vec2::new(1.0, 1e-12), Vec2::new(2.0, 0.0)];
        let res = nelder_mead(f, flat, &NelderMeadParams::default());
        assert!(res.converged);
        assert!((res.best - target).norm() < 1e-5, "{:?}", res);
    }

    #[test]
    fn errors() {
        let nodes = grid(4, 4, 1.0, &[]);
        let mut n = [0.0; 2];
        let mut g = [Vec2::zeros(); 2];
        let mut lambda = Vec2::zeros();
        let p = LmeParams::default();
        let e = evaluate(Vec2::new(0.5, 0.5), &nodes, &[0, 1], 1.0, &mut lambda, &p, &mut n, &mut g);
        assert!(matches!(e, Err(LmeError::TooFewNeighbors { count: 2, .. })));
        // Outside the hull of the neighbours: no minimiser.
        let ids = [0u32, 1, 4, 5];
        let e = eval(Vec2::new(2.5, 0.5), &nodes, &ids, 1.0, Vec2::zeros());
        assert!(matches!(e, Err(LmeError::NotConverged { .. })), "{:?}", e.err());
    }

    /// `cargo test --release -p otm-core lme::tests::timing -- --ignored --nocapture`
    #[test]
    #[ignore]
    fn timing() {
        let h = 1.0;
        let beta = 1.8 / (h * h);
        let nodes = grid(20, 20, h, &[(0.2, -0.1), (-0.25, 0.05), (0.0, 0.3)]);
        let x0 = Vec2::new(9.3, 8.6);
        let ids = neighbours(&nodes, x0, 2.8 * h);
        println!("neighbours: {}", ids.len());
        let mut n = vec![0.0; ids.len()];
        let mut g = vec![Vec2::zeros(); ids.len()];
        let p = LmeParams::default();
        let mut lambda = Vec2::zeros();
        let iters = 200_000;
        let mut newton_its = 0;
        let t = std::time::Instant::now();
        for k in 0..iters {
            // A material point drifting by 1e-3 h per step, warm started.
            let x = x0 + Vec2::new(1e-3, 0.5e-3) * ((k % 200) as f64);
            let r = evaluate(x, &nodes, &ids, beta, &mut lambda, &p, &mut n, &mut g).unwrap();
            newton_its += r.newton_iterations;
        }
        let dt = t.elapsed().as_secs_f64() / iters as f64;
        println!(
            "warm start: {:.3} us per evaluate, {:.2} Newton iterations on average",
            dt * 1e6,
            newton_its as f64 / iters as f64
        );
        let t = std::time::Instant::now();
        for k in 0..iters / 10 {
            let x = x0 + Vec2::new(1e-3, 0.5e-3) * ((k % 200) as f64);
            let mut l0 = Vec2::zeros();
            evaluate(x, &nodes, &ids, beta, &mut l0, &p, &mut n, &mut g).unwrap();
        }
        let dt = t.elapsed().as_secs_f64() / (iters / 10) as f64;
        println!("cold start (lambda = 0): {:.3} us per evaluate", dt * 1e6);
    }
}
