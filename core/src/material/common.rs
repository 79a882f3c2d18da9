//! Shared pieces of the finite-strain plastic models ([`super::j2`], [`super::drucker_prager`]):
//! hardening laws, the Perzyna overstress factor, the Cuitiño-Ortiz kinematics of Algorithm 3
//! steps 1 and 4, and a bracketed scalar Newton solver.
//!
//! # Kinematics (Algorithm 3 steps 1, 2 and 4)
//!
//! With `F^e_trial = F_{k+1} (F^p_k)^{-1}`, the trial elastic right Cauchy-Green tensor is
//! `C^e_trial = (F^p_k)^{-T} C_{k+1} (F^p_k)^{-1} = sum_a lambda_a N_a ⊗ N_a` (symmetric
//! eigen-decomposition) and the trial elastic logarithmic strain is
//! `eps^e_trial = 1/2 log C^e_trial` with principal values `e_a = 1/2 ln lambda_a` (step 1).
//! Hencky elasticity gives the log-space stress `T = K tr(eps^e) I + 2G dev(eps^e)` (step 2),
//! which is the Kirchhoff stress rotated back to the intermediate configuration,
//! `T = R^T tau R` with `F^e = R U^e`. The return mapping works on the principal values of `T`
//! (isotropy keeps the return coaxial with `eps^e_trial`), the plastic increment
//! `Delta eps^p = sum_a Delta e^p_a N_a ⊗ N_a` is coaxial with `C^e_trial`, and
//! `F^p_{k+1} = exp(Delta eps^p) F^p_k` (step 4). Then
//! `C^e_{k+1} = exp(-Delta eps^p) C^e_trial exp(-Delta eps^p)`, so
//! `eps^e_{k+1} = eps^e_trial - Delta eps^p` exactly and the elastic rotation `R` is the same
//! before and after the return.
//!
//! Push-forward: `tau = R T R^T = sum_a T_a n_a ⊗ n_a` with the spatial principal directions
//! `n_a = F^e_trial N_a / sqrt(lambda_a)` (the eigenvectors of the trial elastic left
//! Cauchy-Green tensor `b^e_trial = F^e_trial F^e_trial^T`), and the Cauchy stress is
//! `sigma = tau / J`, `J = det F_{k+1}`. This is the same as doing the whole update in the
//! principal frame of `b^e_trial` with `eps^e = 1/2 log b^e`; the yield functions are evaluated
//! with the Kirchhoff stress (the standard choice of the Cuitiño-Ortiz/Simo log-strain models;
//! at the small volume changes of soils `tau ≈ sigma`).

use super::MaterialError;
use crate::Mat3;
use nalgebra::{SymmetricEigen, Vector3};

/// Residual yield stress (J2) or cohesion (Drucker-Prager) of linear softening, as a fraction
/// of the initial value: `max(y0 + H eps_p, RESIDUAL_FRACTION * y0)`.
pub const RESIDUAL_FRACTION: f64 = 1e-3;
/// Default iteration cap of the local Newton solvers.
pub const DEFAULT_MAX_ITERATIONS: usize = 50;
/// Default relative tolerance of the local Newton solvers (relative to the trial stress scale).
pub const DEFAULT_TOLERANCE: f64 = 1e-10;

/// Isotropic hardening of the yield stress (J2) or of the cohesion (Drucker-Prager), as a
/// function of the equivalent plastic strain `eps_p` and the initial value `y0` \[Pa\].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Hardening {
    /// `y = y0`.
    Perfect,
    /// `y = max(y0 + modulus * eps_p, RESIDUAL_FRACTION * y0)`; `modulus` \[Pa\], negative for
    /// softening (the floor keeps the yield stress positive; its slope is 0).
    Linear {
        /// Hardening modulus `H = dy/d eps_p` \[Pa\].
        modulus: f64,
    },
    /// `y = y0 (1 + eps_p/eps0)^(1/n)` (Algorithm 3 steps 3.1 and 3.2.a.4).
    PowerLaw {
        /// Reference plastic strain `eps0` (> 0, dimensionless).
        eps0: f64,
        /// Hardening exponent `n` (> 0).
        n: f64,
    },
}

impl Hardening {
    /// Check the law's parameters.
    pub fn validate(&self) -> Result<(), MaterialError> {
        match *self {
            Hardening::Perfect => Ok(()),
            Hardening::Linear { modulus } => {
                if modulus.is_finite() {
                    Ok(())
                } else {
                    Err(MaterialError::InvalidParameter {
                        name: "hardening_modulus",
                        value: modulus,
                        reason: "must be finite",
                    })
                }
            }
            Hardening::PowerLaw { eps0, n } => {
                if !(eps0.is_finite() && eps0 > 0.0) {
                    return Err(MaterialError::InvalidParameter {
                        name: "hardening_eps0",
                        value: eps0,
                        reason: "must be finite and > 0",
                    });
                }
                if !(n.is_finite() && n > 0.0) {
                    return Err(MaterialError::InvalidParameter {
                        name: "hardening_exponent",
                        value: n,
                        reason: "must be finite and > 0",
                    });
                }
                Ok(())
            }
        }
    }

    /// `(y, dy/d eps_p)` at `eps_p` for the initial value `y0` \[Pa\].
    #[inline]
    pub fn eval(&self, y0: f64, eps_p: f64) -> (f64, f64) {
        match *self {
            Hardening::Perfect => (y0, 0.0),
            Hardening::Linear { modulus } => {
                let y = y0 + modulus * eps_p;
                let floor = RESIDUAL_FRACTION * y0;
                if y < floor {
                    (floor, 0.0)
                } else {
                    (y, modulus)
                }
            }
            Hardening::PowerLaw { eps0, n } => {
                let base = 1.0 + eps_p / eps0;
                let y = y0 * base.powf(1.0 / n);
                (y, y / (n * eps0 * base))
            }
        }
    }

    /// A lower bound of `y` over `[eps_p, inf)`.
    #[inline]
    pub fn lower_bound(&self, y0: f64, eps_p: f64) -> f64 {
        match *self {
            Hardening::Linear { modulus } if modulus < 0.0 => RESIDUAL_FRACTION * y0,
            _ => self.eval(y0, eps_p).0,
        }
    }

    /// Whether `y` is affine in `eps_p` (closed-form returns possible).
    fn is_affine(&self) -> bool {
        matches!(self, Hardening::Perfect | Hardening::Linear { .. })
    }
}

/// Perzyna visco-plasticity: the yield stress (J2) or cohesion (Drucker-Prager) is scaled by
/// the overstress factor `(1 + mu * Delta eps_p / Delta t)^epsilon`.
///
/// Deviation from the paper: the paper writes `c [1 + (mu Delta gamma / Delta t)^epsilon]`
/// (Algorithm 3 steps 3.2.a.1 and 3.2.a.6). That form does not reduce to rate independence for
/// `epsilon = 0` (`x^0 = 1` doubles the strength) and has an infinite slope at zero rate; the
/// Cuitiño-Ortiz/Perzyna form used here gives `epsilon = 0` (or `mu = 0`) rate independent and
/// a strength that rises with `epsilon` and with the equivalent plastic strain rate.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Perzyna {
    /// Viscosity-related time `mu` \[s\] (>= 0).
    pub mu: f64,
    /// Rate sensitivity `epsilon` in \[0, 1\].
    pub epsilon: f64,
}

impl Perzyna {
    /// Check `mu >= 0` and `epsilon` in \[0, 1\].
    pub fn validate(&self) -> Result<(), MaterialError> {
        if !(self.mu.is_finite() && self.mu >= 0.0) {
            return Err(MaterialError::InvalidParameter {
                name: "viscosity_mu",
                value: self.mu,
                reason: "must be finite and >= 0",
            });
        }
        if !(self.epsilon.is_finite() && (0.0..=1.0).contains(&self.epsilon)) {
            return Err(MaterialError::InvalidParameter {
                name: "rate_sensitivity",
                value: self.epsilon,
                reason: "must lie in [0, 1]",
            });
        }
        Ok(())
    }

    /// Whether the factor is identically 1.
    fn is_inert(&self) -> bool {
        self.mu == 0.0 || self.epsilon == 0.0
    }
}

/// `(v, dv/d Delta eps_p)` of the overstress factor for the increment `d_eps` over `dt`; 1 when
/// there is no viscosity or `dt <= 0` (a zero step is treated as rate independent).
#[inline]
pub(crate) fn overstress(visc: Option<Perzyna>, d_eps: f64, dt: f64) -> (f64, f64) {
    match visc {
        Some(v) if dt > 0.0 && !v.is_inert() => {
            let base = 1.0 + v.mu * d_eps.max(0.0) / dt;
            let f = base.powf(v.epsilon);
            (f, v.epsilon * f / base * v.mu / dt)
        }
        _ => (1.0, 0.0),
    }
}

/// Whether a return with this hardening and viscosity is affine in the multiplier.
pub(crate) fn affine_return(h: &Hardening, visc: Option<Perzyna>, dt: f64) -> bool {
    h.is_affine() && (dt <= 0.0 || visc.is_none_or(|v| v.is_inert()))
}

/// Validate the local Newton settings.
pub(crate) fn check_solver(max_iterations: usize, tolerance: f64) -> Result<(), MaterialError> {
    if max_iterations == 0 {
        return Err(MaterialError::InvalidParameter { name: "max_iterations", value: 0.0, reason: "must be >= 1" });
    }
    if !(tolerance.is_finite() && tolerance > 0.0 && tolerance < 1.0) {
        return Err(MaterialError::InvalidParameter {
            name: "tolerance",
            value: tolerance,
            reason: "must lie in (0, 1)",
        });
    }
    Ok(())
}

/// Bracketed (safeguarded) scalar Newton for `r(x) = 0` with `r(lo) > 0 > r(hi)`, `lo < hi`,
/// starting at `x0`. `f` returns `(r, dr/dx)`. Converged when `|r| <= tol_abs` or the bracket
/// has shrunk to rounding. Returns `(x, iterations)` or `(iterations, last residual)`.
pub(crate) fn solve_bracketed<F: FnMut(f64) -> (f64, f64)>(
    mut f: F,
    mut lo: f64,
    mut hi: f64,
    x0: f64,
    tol_abs: f64,
    max_iterations: usize,
) -> Result<(f64, usize), (usize, f64)> {
    let mut x = x0.clamp(lo, hi);
    let mut last = f64::INFINITY;
    for it in 1..=max_iterations {
        let (r, d) = f(x);
        if !r.is_finite() {
            return Err((it, r));
        }
        last = r;
        if r.abs() <= tol_abs || (hi - lo) <= 4.0 * f64::EPSILON * x.abs().max(f64::MIN_POSITIVE) {
            return Ok((x, it));
        }
        if it == max_iterations {
            break;
        }
        if r > 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        let xn = x - r / d;
        x = if d.is_finite() && d != 0.0 && xn > lo && xn < hi { xn } else { 0.5 * (lo + hi) };
    }
    Err((max_iterations, last))
}

/// The trial state of Algorithm 3 step 1.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Trial {
    /// `F^e_trial = F (F^p_k)^{-1}`.
    pub fe: Mat3,
    /// Eigenvalues `lambda_a` of `C^e_trial`.
    pub lambda: Vector3<f64>,
    /// Eigenvectors `N_a` of `C^e_trial` (columns).
    pub axes: Mat3,
    /// Principal trial elastic log strains `e_a = 1/2 ln lambda_a`.
    pub e: Vector3<f64>,
    /// `J = det F`.
    pub j: f64,
}

/// Algorithm 3 step 1: `C^e_trial = Fp^-T C Fp^-1`, `eps^e_trial = 1/2 log C^e_trial`.
///
/// Always inlined: returned by value, the 200-byte state was copied through `memmove` on every
/// update (2.6% of the explicit step's samples at 36,000 points; the same bits either way).
#[inline(always)]
pub(crate) fn trial(f: &Mat3, fp: &Mat3) -> Result<Trial, MaterialError> {
    let j = f.determinant();
    if !(j.is_finite() && j > 0.0) || f.iter().any(|v| !v.is_finite()) {
        return Err(MaterialError::InvalidDeformation { det_f: j });
    }
    // A point that has not yielded keeps `F^p = I`: then `F^e = F` (the product with the inverse
    // of the identity is `F` to the bit), without the inverse.
    let fe = if *fp == Mat3::identity() {
        *f
    } else {
        let fp_inv = fp.try_inverse().ok_or(MaterialError::InvalidDeformation { det_f: fp.determinant() })?;
        f * fp_inv
    };
    let ce = if is_plane(&fe) { plane_tr_mul(&fe, &fe) } else { fe.transpose() * fe };
    let (lambda, axes) = sym_eigen(&ce);
    if lambda.iter().any(|&l| !(l.is_finite() && l > 0.0)) {
        return Err(MaterialError::InvalidDeformation { det_f: j });
    }
    let e = lambda.map(|l| 0.5 * l.ln());
    Ok(Trial { fe, lambda, axes, e, j })
}

/// Volumetric / deviatoric split of principal values: `(trace, deviator)`.
#[inline]
pub(crate) fn split(v: &Vector3<f64>) -> (f64, Vector3<f64>) {
    let tr = v.sum();
    (tr, v - Vector3::repeat(tr / 3.0))
}

/// Algorithm 3 step 4 and the push-forward: from the principal log-space stress `t` and the
/// principal plastic increment `deps_p`, return `(sigma, F^p_{k+1})`.
pub(crate) fn finish(tr: &Trial, t: &Vector3<f64>, deps_p: &Vector3<f64>, fp: &Mat3) -> (Mat3, Mat3) {
    (kirchhoff(tr, t) / tr.j, plastic_update(tr, deps_p, fp))
}

/// [`finish`]'s Cauchy stress alone, for an elastic step (`F^p` unchanged).
pub(crate) fn finish_elastic(tr: &Trial, t: &Vector3<f64>) -> Mat3 {
    kirchhoff(tr, t) / tr.j
}

/// The push-forward `tau = sum_a T_a / lambda_a (F^e N_a) (x) (F^e N_a)`.
fn kirchhoff(tr: &Trial, t: &Vector3<f64>) -> Mat3 {
    if is_plane(&tr.fe) && is_plane(&tr.axes) {
        // The in-plane block and `tau_33` alone: every other term of the general sum is an exact
        // zero, so this is the same to the bit (unit-tested), at a third of the products.
        let (fe, n) = (&tr.fe, &tr.axes);
        let mut tau = Mat3::zeros();
        for a in 0..2 {
            let m0 = fe[(0, 0)] * n[(0, a)] + fe[(0, 1)] * n[(1, a)];
            let m1 = fe[(1, 0)] * n[(0, a)] + fe[(1, 1)] * n[(1, a)];
            let s = t[a] / tr.lambda[a];
            tau[(0, 0)] += m0 * m0 * s;
            tau[(0, 1)] += m0 * m1 * s;
            tau[(1, 0)] += m1 * m0 * s;
            tau[(1, 1)] += m1 * m1 * s;
        }
        let m2 = fe[(2, 2)] * n[(2, 2)];
        tau[(2, 2)] = m2 * m2 * (t[2] / tr.lambda[2]);
        return tau;
    }
    let mut tau = Mat3::zeros();
    for a in 0..3 {
        let m = tr.fe * tr.axes.column(a);
        tau += (m * m.transpose()) * (t[a] / tr.lambda[a]);
    }
    tau
}

/// Algorithm 3 step 4: `F^p_{k+1} = exp(Delta eps^p) F^p_k`.
fn plastic_update(tr: &Trial, deps_p: &Vector3<f64>, fp: &Mat3) -> Mat3 {
    let mut dfp = Mat3::zeros();
    for a in 0..3 {
        let na = tr.axes.column(a);
        dfp += (na * na.transpose()) * deps_p[a].exp();
    }
    dfp * fp
}

/// Whether `m` is block diagonal: the in-plane block and `m_33` (every F, F^p and C of a
/// plane-strain or axisymmetric run).
#[inline]
fn is_plane(m: &Mat3) -> bool {
    m[(0, 2)] == 0.0 && m[(1, 2)] == 0.0 && m[(2, 0)] == 0.0 && m[(2, 1)] == 0.0
}

/// `a^T b` of two block-diagonal tensors ([`is_plane`]), the same to the bit as the general
/// product (whose other terms are exact zeros) at a third of its products.
#[inline]
fn plane_tr_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut c = Mat3::zeros();
    for i in 0..2 {
        for j in 0..2 {
            c[(i, j)] = a[(0, i)] * b[(0, j)] + a[(1, i)] * b[(1, j)];
        }
    }
    c[(2, 2)] = a[(2, 2)] * b[(2, 2)];
    c
}

/// Eigenvalues and eigenvectors (columns) of a symmetric 3x3 tensor. Plane-strain tensors
/// (zero `(0,2)`, `(1,2)` entries, as every F, F^p and C of a plane-strain run) take a closed-form
/// 2x2 rotation, several times faster than the general iteration.
pub fn sym_eigen(m: &Mat3) -> (Vector3<f64>, Mat3) {
    if is_plane(m) {
        let (a, b, d) = (m[(0, 0)], 0.5 * (m[(0, 1)] + m[(1, 0)]), m[(1, 1)]);
        let (sn, cs) = half_angle(2.0 * b, a - d);
        let l1 = a * cs * cs + 2.0 * b * sn * cs + d * sn * sn;
        let l2 = a * sn * sn - 2.0 * b * sn * cs + d * cs * cs;
        let axes = Mat3::new(cs, -sn, 0.0, sn, cs, 0.0, 0.0, 0.0, 1.0);
        return (Vector3::new(l1, l2, m[(2, 2)]), axes);
    }
    let eig = SymmetricEigen::new(0.5 * (m + m.transpose()));
    (eig.eigenvalues, eig.eigenvectors)
}

/// `(sin t, cos t)` of `t = atan2(y, x) / 2` in `(-pi/2, pi/2]`, without the transcendental
/// functions: with `r = |(x, y)|`, `cos 2t = x / r` and `sin 2t = y / r`, and the half-angle
/// formulas, each taken on the side where it does not cancel (`cos t >= 1/sqrt 2` when
/// `x >= 0`, `|sin t| >= 1/sqrt 2` otherwise). `(0, 1)` for `x = y = 0`, as `atan2(0, 0) = 0`;
/// the sign of a zero `y` picks `t = +-pi/2` on the negative axis, as `atan2` does.
#[inline]
fn half_angle(y: f64, x: f64) -> (f64, f64) {
    let r = (x * x + y * y).sqrt();
    // Where the squares under- or overflow, the transcendental way.
    if !(1e-150..=1e150).contains(&r) {
        let t = 0.5 * y.atan2(x);
        return t.sin_cos();
    }
    let (c2, s2) = (x / r, y / r);
    if c2 >= 0.0 {
        let cs = (0.5 * (1.0 + c2)).sqrt();
        (s2 / (2.0 * cs), cs)
    } else {
        let sn = (0.5 * (1.0 - c2)).sqrt().copysign(s2);
        (sn, s2 / (2.0 * sn))
    }
}

/// Function of a symmetric tensor through its eigen-decomposition.
pub fn sym_map(m: &Mat3, g: impl Fn(f64) -> f64) -> Mat3 {
    let (values, vectors) = sym_eigen(m);
    let mut out = Mat3::zeros();
    for a in 0..3 {
        let na = vectors.column(a);
        out += (na * na.transpose()) * g(values[a]);
    }
    out
}

/// Logarithm of a symmetric positive definite tensor.
pub fn log_sym(m: &Mat3) -> Mat3 {
    sym_map(m, f64::ln)
}

/// Exponential of a symmetric tensor.
pub fn exp_sym(m: &Mat3) -> Mat3 {
    sym_map(m, f64::exp)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_angle_agrees_with_atan2() {
        let mut worst: f64 = 0.0;
        let mut check = |y: f64, x: f64| {
            let (sn, cs) = half_angle(y, x);
            let (s0, c0) = (0.5 * y.atan2(x)).sin_cos();
            worst = worst.max((sn - s0).abs()).max((cs - c0).abs());
            assert!((sn * sn + cs * cs - 1.0).abs() < 4e-16, "{y} {x}");
        };
        for i in 0..2000 {
            let t = -std::f64::consts::PI + std::f64::consts::TAU * (i as f64 + 0.5) / 2000.0;
            for r in [1e-140, 1e-3, 1.0, 7e5] {
                check(r * t.sin(), r * t.cos());
            }
        }
        for (y, x) in [(0.0, 1.0), (0.0, -1.0), (-0.0, -1.0), (1.0, 0.0), (-1.0, 0.0), (0.0, 0.0), (1e-200, -1e-200)] {
            check(y, x);
        }
        assert!(worst < 1e-15, "{worst}");
    }

    proptest::proptest! {
        /// The block-diagonal shortcuts of [`trial`] and [`finish`] give the general products'
        /// bits (the products with the identity and the exact zeros they skip change nothing).
        #[test]
        fn plane_shortcuts_are_the_general_products_to_the_bit(
            a in 0.3f64..2.0, b in -0.7f64..0.7, c in -0.7f64..0.7, d in 0.3f64..2.0, h in 0.5f64..1.5,
            pa in 0.8f64..1.2, pb in -0.2f64..0.2, t0 in -1e6f64..1e6, t1 in -1e6f64..1e6, t2 in -1e6f64..1e6,
            yielded in proptest::bool::ANY,
        ) {
            let f = Mat3::new(a, b, 0.0, c, d, 0.0, 0.0, 0.0, h);
            proptest::prop_assume!(f.determinant() > 0.0);
            let fp = if yielded { Mat3::new(pa, pb, 0.0, pb, 1.0 / pa + pb * pb / pa, 0.0, 0.0, 0.0, 1.0) } else { Mat3::identity() };
            let tr = trial(&f, &fp).unwrap();
            // The general code before the shortcuts.
            let fe = f * fp.try_inverse().unwrap();
            let (lambda, axes) = sym_eigen(&(fe.transpose() * fe));
            proptest::prop_assert_eq!(tr.fe, fe);
            proptest::prop_assert_eq!(tr.lambda, lambda);
            proptest::prop_assert_eq!(tr.axes, axes);
            let t = Vector3::new(t0, t1, t2);
            let mut tau = Mat3::zeros();
            for k in 0..3 {
                let m = fe * axes.column(k);
                tau += (m * m.transpose()) * (t[k] / lambda[k]);
            }
            proptest::prop_assert_eq!(finish_elastic(&tr, &t), tau / tr.j);
            proptest::prop_assert_eq!(finish(&tr, &t, &Vector3::zeros(), &fp).0, tau / tr.j);
        }
    }

    #[test]
    fn plane_strain_eigen_reconstructs_the_tensor() {
        for (a, b, d) in [(2.0, 0.3, 1.0), (1.0, 0.0, 3.0), (1.0, -1e-9, 1.0), (0.5, 2.0, 0.5), (1.0, 0.0, 1.0)] {
            let m = Mat3::new(a, b, 0.0, b, d, 0.0, 0.0, 0.0, 0.7);
            let (l, v) = sym_eigen(&m);
            let back = v * Mat3::from_diagonal(&l) * v.transpose();
            assert!((back - m).norm() < 1e-14 * m.norm(), "{m} {back}");
            assert!((v.transpose() * v - Mat3::identity()).norm() < 1e-15);
        }
    }
}
