//! Material-point driver: impose a deformation-gradient history on one point and record the
//! response, plus generators of the usual strain-driven paths.
//!
//! The point starts undeformed at `t = 0` with [`PlasticHistory::default`]; entry `k` of the
//! history is the deformation gradient at `t = (k + 1) dt`. Paths are plane strain (`F33 = 1`)
//! unless stated otherwise.

use super::common::log_sym;
use super::{Material, MaterialError, PlasticHistory, UpdateInput};
use crate::Mat3;

/// The state of the point after one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriverRecord {
    /// Time at the end of the step \[s\].
    pub time: f64,
    /// Imposed deformation gradient.
    pub f: Mat3,
    /// Cauchy stress \[Pa\].
    pub stress: Mat3,
    /// Spatial elastic logarithmic strain `1/2 log b^e`, `b^e = F Fp^-1 Fp^-T F^T`.
    pub elastic_log_strain: Mat3,
    /// Lagrangian plastic logarithmic strain `1/2 log(Fp^T Fp)`. For coaxial paths without
    /// rotation (uniaxial, pure shear, volumetric) `Fp` is symmetric and this is `log Fp`, and
    /// `elastic + plastic = 1/2 log(F^T F)` exactly.
    pub plastic_log_strain: Mat3,
    /// Equivalent plastic strain.
    pub eps_p: f64,
}

/// Run `material` through `f_history` with step `dt` \[s\]. Stops at the first error.
pub fn drive(material: &dyn Material, f_history: &[Mat3], dt: f64) -> Result<Vec<DriverRecord>, MaterialError> {
    let mut history = PlasticHistory::default();
    let mut out = Vec::with_capacity(f_history.len());
    for (k, f) in f_history.iter().enumerate() {
        let stress = material.update(&UpdateInput { f: *f, dt }, &mut history)?;
        let fp_inv = history.fp.try_inverse().unwrap_or_else(Mat3::identity);
        let fe = f * fp_inv;
        out.push(DriverRecord {
            time: (k + 1) as f64 * dt,
            f: *f,
            stress,
            elastic_log_strain: 0.5 * log_sym(&(fe * fe.transpose())),
            plastic_log_strain: 0.5 * log_sym(&(history.fp.transpose() * history.fp)),
            eps_p: history.eps_p,
        });
    }
    Ok(out)
}

/// `F = diag(exp(e_1), exp(e_2), exp(e_3))` ramped linearly in log strain from `from` to `to`
/// in `steps` steps (the first entry is one step past `from`).
pub fn principal_log_path(from: [f64; 3], to: [f64; 3], steps: usize) -> Vec<Mat3> {
    (1..=steps)
        .map(|i| {
            let s = i as f64 / steps as f64;
            let e = |a: usize| (from[a] + s * (to[a] - from[a])).exp();
            Mat3::from_diagonal(&nalgebra::Vector3::new(e(0), e(1), e(2)))
        })
        .collect()
}

/// Uniaxial strain (plane strain and 3D oedometric): `F = diag(exp(e), 1, 1)` up to log strain
/// `e` (negative: compression).
pub fn uniaxial_strain(e: f64, steps: usize) -> Vec<Mat3> {
    principal_log_path([0.0; 3], [e, 0.0, 0.0], steps)
}

/// Isochoric pure shear `F = diag(exp(e), exp(-e), 1)` up to `e`.
pub fn pure_shear(e: f64, steps: usize) -> Vec<Mat3> {
    principal_log_path([0.0; 3], [e, -e, 0.0], steps)
}

/// In-plane volumetric strain `F = diag(exp(ev/2), exp(ev/2), 1)`, `ln J = ev` (negative:
/// compression).
pub fn plane_volumetric(ev: f64, steps: usize) -> Vec<Mat3> {
    principal_log_path([0.0; 3], [0.5 * ev, 0.5 * ev, 0.0], steps)
}

/// Simple shear `F = I + g e1 ⊗ e2` up to the shear `gamma`.
pub fn simple_shear(gamma: f64, steps: usize) -> Vec<Mat3> {
    (1..=steps)
        .map(|i| {
            let mut f = Mat3::identity();
            f[(0, 1)] = gamma * i as f64 / steps as f64;
            f
        })
        .collect()
}

/// `pre` followed by `path` superposed on the last state of `pre`: `F = F_path F_pre,last`.
/// E.g. `superpose(&plane_volumetric(-0.01, 10), &simple_shear(0.1, 100))` shears a point
/// under a fixed in-plane volumetric compression (which commutes with in-plane motions).
pub fn superpose(pre: &[Mat3], path: &[Mat3]) -> Vec<Mat3> {
    let last = pre.last().copied().unwrap_or_else(Mat3::identity);
    pre.iter().copied().chain(path.iter().map(|f| f * last)).collect()
}

/// Mean stress `tr(sigma)/3` \[Pa\].
pub fn mean_stress(s: &Mat3) -> f64 {
    s.trace() / 3.0
}

/// Frobenius norm of the deviator `|dev sigma|` \[Pa\].
pub fn deviator_norm(s: &Mat3) -> f64 {
    (s - Mat3::identity() * mean_stress(s)).norm()
}

/// Von Mises equivalent stress `sqrt(3/2) |dev sigma|` \[Pa\].
pub fn von_mises(s: &Mat3) -> f64 {
    1.5f64.sqrt() * deviator_norm(s)
}
