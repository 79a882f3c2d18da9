//! F-bar over patches of material points (de Souza Neto, Pires and Owen; the paper's eq. 9-13).
//!
//! The patch Jacobian `Jbar = v_patch / V_patch` (eq. 11-12) replaces the volumetric part of F
//! at every point of the patch: `Fbar = (Jbar / J)^(1/3) F` (eq. 13).
//!
//! Plane strain: the paper writes the 3D exponent 1/3. With `F33 = 1` fixed, that scaling would
//! stretch the out-of-plane direction and `det Fbar` would not equal `Jbar`. Following the physics
//! (and de Souza Neto et al. for 2D), the in-plane block is scaled by `(Jbar/J)^(1/2)` and
//! `F33 = 1` is kept, so `det Fbar = Jbar` exactly. For 3D-like kinematics (axisymmetry) the
//! exponent 1/3 applies to the whole tensor.

use crate::Mat3;

/// Kinematic setting of the projection.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kinematics {
    /// In-plane scaling by `(Jbar/J)^(1/2)`, `F33` kept.
    PlaneStrain,
    /// Whole-tensor scaling by `(Jbar/J)^(1/3)` (eq. 13).
    ThreeD,
}

/// Patch Jacobians (eq. 12) from the current and reference volumes of the points, written into
/// `jbar` (one per patch). `v_patch` is scratch of the same length.
pub fn patch_jacobians(patch: &[u32], vol: &[f64], vol0: &[f64], v_patch: &mut [f64], jbar: &mut [f64]) {
    v_patch.iter_mut().for_each(|v| *v = 0.0);
    jbar.iter_mut().for_each(|v| *v = 0.0);
    for ((&p, &v), &v0) in patch.iter().zip(vol).zip(vol0) {
        v_patch[p as usize] += v;
        jbar[p as usize] += v0;
    }
    for (j, &v) in jbar.iter_mut().zip(v_patch.iter()) {
        *j = v / *j;
    }
}

/// The projected deformation gradient of eq. 13 for a point with `det F = j` in a patch with `jbar`.
pub fn project(f: &Mat3, j: f64, jbar: f64, kin: Kinematics) -> Mat3 {
    match kin {
        Kinematics::PlaneStrain => {
            let s = (jbar / j).sqrt();
            let mut out = *f * s;
            out[(2, 2)] = f[(2, 2)];
            out[(0, 2)] = f[(0, 2)];
            out[(1, 2)] = f[(1, 2)];
            out[(2, 0)] = f[(2, 0)];
            out[(2, 1)] = f[(2, 1)];
            out
        }
        Kinematics::ThreeD => *f * (jbar / j).cbrt(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projected_determinant_is_patch_jacobian() {
        let f = Mat3::new(1.2, 0.3, 0.0, -0.1, 0.8, 0.0, 0.0, 0.0, 1.0);
        let j = f.determinant();
        let fb = project(&f, j, 0.9, Kinematics::PlaneStrain);
        assert!((fb.determinant() - 0.9).abs() < 1e-14);
        let fb3 = project(&f, j, 0.9, Kinematics::ThreeD);
        assert!((fb3.determinant() - 0.9).abs() < 1e-14);
        // The isochoric part is untouched.
        let iso = |m: &Mat3| m.fixed_view::<2, 2>(0, 0) / m.fixed_view::<2, 2>(0, 0).determinant().sqrt();
        assert!((iso(&fb) - iso(&f)).norm() < 1e-14);
    }

    #[test]
    fn patch_average() {
        let patch = [0, 0, 1];
        let vol = [1.0, 3.0, 2.0];
        let vol0 = [1.0, 1.0, 1.0];
        let (mut s, mut j) = ([0.0; 2], [0.0; 2]);
        patch_jacobians(&patch, &vol, &vol0, &mut s, &mut j);
        assert_eq!(j, [2.0, 2.0]);
    }
}
