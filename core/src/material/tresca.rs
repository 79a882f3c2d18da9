//! Finite-strain perfectly plastic Tresca model (the undrained soil of the bearing-capacity
//! classics: Prandtl's strip, Shield's and Eason and Shield's circular punch).
//!
//! Kinematics, Hencky elasticity and push-forward as [`super::j2`] and
//! [`super::drucker_prager`] (the paper's Algorithm 3 steps 1, 2 and 4, [`super::common`]):
//! principal Kirchhoff stresses `tau_a = K tr(e) + 2G dev(e)_a` of the trial elastic log strains.
//!
//! * Yield function: `Phi = tau_1 - tau_3 - 2 c` (`tau_1 >= tau_2 >= tau_3`, `c` the undrained
//!   shear strength `s_u`). Associated, deviatoric flow: `J^p = 1`.
//! * Return mapping in principal stresses (de Souza Neto, Peric and Owen 2008, Boxes 8.1 to 8.3,
//!   perfect plasticity): the one-vector return to the main plane, `Delta gamma = Phi / 4G`;
//!   where it breaks the order of the principal stresses, the two-vector return to the edge it
//!   crossed (right edge `tau_1 = tau_2`, left edge `tau_2 = tau_3`), a 2x2 linear system solved in
//!   closed form.
//! * Equivalent plastic strain increment `sqrt(2/3) |Delta eps^p|` (von Mises' measure of the
//!   plastic strain, for output).
//!
//! Why a Tresca model beside von Mises: in plane strain the elastic-plastic out-of-plane stress
//! is the intermediate one, and von Mises with `sigma_y = sqrt(3) c` is Tresca. In axisymmetry the
//! hoop stress is a principal stress too, and von Mises with `sigma_y = sqrt(3) c` lies inside the
//! Tresca hexagon (`(sqrt(3)/2)(tau_1 - tau_3) <= q <= tau_1 - tau_3`): its circular-footing
//! capacity is a lower bound of Tresca's, measured -4.8% below Shield's N_c = 5.69 at 40
//! divisions. The closed-form references of a circular footing are Tresca's.
//!
//! No hardening and no viscosity: the classics it serves are perfectly plastic.

use super::common::{finish, finish_elastic, split, trial};
use super::{bulk_shear, check_elastic, Material, MaterialError, PlasticHistory, UpdateInput};
use crate::Mat3;
use nalgebra::Vector3;

/// Relative yield tolerance: `Phi <= TOL 2c` is elastic.
const TOL: f64 = 1e-12;

/// Tresca parameters. Build with [`Tresca::new`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Tresca {
    /// Bulk modulus `K` \[Pa\].
    pub bulk: f64,
    /// Shear modulus `G` \[Pa\].
    pub shear: f64,
    /// Undrained shear strength `c = s_u` \[Pa\] (the yield stress in uniaxial stress is `2c`).
    pub cohesion: f64,
}

impl Tresca {
    /// From Young's modulus \[Pa\], Poisson's ratio and the shear strength `c` \[Pa\] (> 0).
    pub fn new(young: f64, poisson: f64, cohesion: f64) -> Result<Self, MaterialError> {
        check_elastic(young, poisson)?;
        if !(cohesion.is_finite() && cohesion > 0.0) {
            return Err(MaterialError::InvalidParameter {
                name: "cohesion",
                value: cohesion,
                reason: "must be finite and > 0",
            });
        }
        let (bulk, shear) = bulk_shear(young, poisson);
        Ok(Self { bulk, shear, cohesion })
    }

    /// The return mapping of sorted principal trial stresses `t` (`t[0] >= t[1] >= t[2]`): the
    /// plastic strain increment in the same order (trace zero). `None` where `t` is elastic.
    pub fn plastic_increment(&self, t: [f64; 3]) -> Option<[f64; 3]> {
        let g2 = 2.0 * self.shear;
        let sy = 2.0 * self.cohesion;
        let phi = t[0] - t[2] - sy;
        if phi <= TOL * sy {
            return None;
        }
        // Main plane (Box 8.1): tau_1 and tau_3 move towards each other, tau_2 stays.
        let dg = phi / (2.0 * g2);
        let (t0, t2) = (t[0] - g2 * dg, t[2] + g2 * dg);
        if t0 >= t[1] && t[1] >= t2 {
            return Some([dg, 0.0, -dg]);
        }
        // Two-vector return (Box 8.2): both planes of the edge active,
        // g2 [[2, 1], [1, 2]] (dg_a, dg_b) = (a, b).
        let a = phi;
        if t[1] > t0 {
            // Right edge tau_1 = tau_2: planes tau_1 - tau_3 and tau_2 - tau_3.
            let b = t[1] - t[2] - sy;
            let (da, db) = ((2.0 * a - b) / (3.0 * g2), (2.0 * b - a) / (3.0 * g2));
            Some([da, db, -da - db])
        } else {
            // Left edge tau_2 = tau_3: planes tau_1 - tau_3 and tau_1 - tau_2.
            let b = t[0] - t[1] - sy;
            let (da, db) = ((2.0 * a - b) / (3.0 * g2), (2.0 * b - a) / (3.0 * g2));
            Some([da + db, -db, -da])
        }
    }
}

impl Material for Tresca {
    fn update(&self, input: &UpdateInput, history: &mut PlasticHistory) -> Result<Mat3, MaterialError> {
        let tr = trial(&input.f, &history.fp)?;
        let (ev, dev) = split(&tr.e);
        let t_tr = dev * (2.0 * self.shear) + Vector3::repeat(self.bulk * ev);
        // Sort the principal values, largest first (ties keep the index order).
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| t_tr[b].total_cmp(&t_tr[a]));
        let sorted = [t_tr[order[0]], t_tr[order[1]], t_tr[order[2]]];
        let Some(d) = self.plastic_increment(sorted) else {
            let sigma = finish_elastic(&tr, &t_tr);
            return Ok(sigma);
        };
        let mut deps = Vector3::zeros();
        for (k, &a) in order.iter().enumerate() {
            deps[a] = d[k];
        }
        let t = t_tr - deps * (2.0 * self.shear);
        let (sigma, fp) = finish(&tr, &t, &deps, &history.fp);
        if sigma.iter().any(|v| !v.is_finite()) {
            return Err(MaterialError::ReturnMapping {
                iterations: 0,
                residual: f64::INFINITY,
                p_trial: self.bulk * ev,
                q_trial: dev.norm(),
                eps_p: history.eps_p,
            });
        }
        history.fp = fp;
        history.eps_p += (2.0f64 / 3.0).sqrt() * deps.norm();
        Ok(sigma)
    }

    fn p_wave_modulus(&self, _j: f64) -> f64 {
        self.bulk + 4.0 * self.shear / 3.0
    }

    fn shear_modulus(&self) -> f64 {
        self.shear
    }

    fn has_history(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::common::Hardening;
    use crate::material::driver::{drive, pure_shear, uniaxial_strain};
    use crate::material::j2::J2;
    use approx::assert_relative_eq;

    const E: f64 = 1.0e8;
    const NU: f64 = 0.3;
    const C: f64 = 1.0e4;

    fn tresca() -> Tresca {
        Tresca::new(E, NU, C).unwrap()
    }

    /// Principal Kirchhoff stresses (J tau = sigma J) of a diagonal record, sorted.
    fn principal(s: &Mat3, j: f64) -> [f64; 3] {
        let mut v = [s[(0, 0)] * j, s[(1, 1)] * j, s[(2, 2)] * j];
        v.sort_by(|a, b| b.total_cmp(a));
        v
    }

    #[test]
    fn every_return_lands_on_the_hexagon_in_order() {
        // Trial states on every side: main plane, both edges, deep and shallow.
        let m = tresca();
        let g2 = 2.0 * m.shear;
        for t in [
            [3.0e4, 0.0, -3.0e4],
            [3.0e4, 2.9e4, -3.0e4],
            [3.0e4, -2.9e4, -3.0e4],
            [1.0e6, 1.0e6 - 1.0, 0.0],
            [1.0e6, 1.0, 0.0],
            [2.0e4 + 1.0, 1.0e4, 0.0],
        ] {
            let d = m.plastic_increment(t).unwrap();
            assert_relative_eq!(d[0] + d[1] + d[2], 0.0, epsilon = 1e-18);
            let s = [t[0] - g2 * d[0], t[1] - g2 * d[1], t[2] - g2 * d[2]];
            assert!(s[0] >= s[1] - 1e-9 && s[1] >= s[2] - 1e-9, "{t:?} -> {s:?}");
            assert_relative_eq!(s[0] - s[2], 2.0 * C, max_relative = 1e-12);
            // Associated flow: every multiplier is >= 0 (the increment points outward).
            assert!(d[0] >= 0.0 && d[2] <= 0.0, "{t:?}: {d:?}");
        }
        assert!(m.plastic_increment([1.0e4, 0.0, -1.0e4 + 1.0]).is_none());
    }

    #[test]
    fn in_plane_strain_shear_it_is_von_mises_with_sqrt3_c() {
        // Pure shear diag(e, -e, 0): the out-of-plane stress is the intermediate one, and both
        // models carry tau_1 - tau_3 = 2c on the plateau.
        let f = pure_shear(0.01, 200);
        let t = drive(&tresca(), &f, 1e-3).unwrap();
        let j2 = J2::new(E, NU, 3f64.sqrt() * C, Hardening::Perfect, None).unwrap();
        let v = drive(&j2, &f, 1e-3).unwrap();
        for (a, b) in t.iter().zip(&v) {
            let j = a.f.determinant();
            let (pa, pb) = (principal(&a.stress, j), principal(&b.stress, j));
            for k in 0..3 {
                assert_relative_eq!(pa[k], pb[k], epsilon = 1e-6 * C);
            }
        }
        let last = t.last().unwrap();
        let p = principal(&last.stress, last.f.determinant());
        assert_relative_eq!(p[0] - p[2], 2.0 * C, max_relative = 1e-10);
    }

    #[test]
    fn uniaxial_strain_reaches_the_edge_and_keeps_the_volume() {
        // Uniaxial strain diag(e, 0, 0): the two lateral stresses are equal, the return goes to
        // an edge, and the plastic flow leaves det F^p = 1.
        let r = drive(&tresca(), &uniaxial_strain(-0.02, 100), 1e-3).unwrap();
        let last = r.last().unwrap();
        let p = principal(&last.stress, last.f.determinant());
        assert_relative_eq!(p[0] - p[2], 2.0 * C, max_relative = 1e-10);
        assert_relative_eq!(p[0], p[1], max_relative = 1e-10);
        // J^p = 1: the plastic log strain has no trace.
        assert_relative_eq!(last.plastic_log_strain.trace(), 0.0, epsilon = 1e-12);
        assert!(last.eps_p > 0.0);
    }

    #[test]
    fn bad_parameters_are_named() {
        assert!(matches!(Tresca::new(E, NU, 0.0), Err(MaterialError::InvalidParameter { name: "cohesion", .. })));
        assert!(matches!(Tresca::new(E, 0.5, C), Err(MaterialError::InvalidParameter { name: "poisson_ratio", .. })));
    }
}
