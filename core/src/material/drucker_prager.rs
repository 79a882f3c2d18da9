//! Finite-strain visco-plastic Drucker-Prager model after Sanavia (the paper's Algorithm 3).
//!
//! Kinematics, Hencky elasticity and push-forward: Algorithm 3 steps 1, 2 and 4, see
//! [`super::common`]. Stresses are Kirchhoff in the log space; `p` is the mean stress, positive
//! in tension, `s` the deviator, `|s|` its Frobenius norm.
//!
//! * Yield function (step 3): `Phi = 3 alpha_F p + |s| - beta c`.
//! * Plastic potential `Q = 3 alpha_Q p + |s|` (non-associated for `psi != phi`), so
//!   `Delta eps^p = Delta gamma (alpha_Q I + s_trial/|s_trial|)` (step 3.2.a.8) and the
//!   dilatancy relation `tr(Delta eps^p) / |dev Delta eps^p| = 3 alpha_Q`.
//! * Equivalent plastic strain increment `|Delta eps^p| = Delta gamma sqrt(1 + 3 alpha_Q^2)`
//!   (step 3.2.a.3) on the cone, `sqrt(Delta gamma_1^2 + 3 alpha_Q^2 (Delta gamma_1 +
//!   Delta gamma_2)^2)` at the apex (step 3.2.b).
//! * Cohesion `c(eps_p)` from [`Hardening`] (power law of steps 3.1/3.2.a.4, linear, perfect)
//!   times the Perzyna overstress factor `(1 + mu Delta eps_p / Delta t)^epsilon`
//!   ([`Perzyna`], which documents the deviation from the paper's `1 + (mu Delta gamma /
//!   Delta t)^epsilon`).
//! * Table 2 parameters: [`DpFit`].
//!
//! Cone or apex is chosen before iterating (step 3.2): the cone return is admissible iff the
//! cone residual at `Delta gamma_1 = |s_trial| / 2G` (where the deviator vanishes) is `<= 0`,
//! i.e. `p_trial <= p_lim = 3 alpha_Q K |s_trial|/(2G) + beta/(3 alpha_F) c(eps_p,k +
//! Delta gamma_1 sqrt(1 + 3 alpha_Q^2)) v`. This is the paper's `p_lim` with the hardening
//! evaluated exactly instead of linearised (`c_k + H Delta eps_p`) and with the viscous factor;
//! for linear hardening without viscosity both coincide.
//!
//! Cone return (3.2.a): Newton on
//! `Phi(dg) = |s_tr| - 2G dg + 3 alpha_F (p_tr - 3 K alpha_Q dg) - beta c v`
//! (`dg = Delta gamma`) with
//! `d = dPhi/d dg = -2G - 9 K alpha_F alpha_Q - beta sqrt(1 + 3 alpha_Q^2) (H v + c dv/d eps_p)`;
//! our derivation agrees with the paper's 3.2.a.1 except
//! for the viscous term, which follows the factor actually used. The paper's step list omits the
//! hardening update and the derivative at the new state in the same iteration; here `c` and `H`
//! are always evaluated at `eps_p,k + Delta eps_p` of the current iterate (backward Euler).
//!
//! Apex return (3.2.b): `Delta gamma_1 = |s_tr| / 2G` removes the deviator, and the volumetric
//! plastic strain `x = 3 alpha_Q (Delta gamma_1 + Delta gamma_2)` solves
//! `p_tr - K x = beta c v / (3 alpha_F)` (the paper's 3.2.b.3, again with exact hardening
//! instead of `c_k + H |Delta eps^p|`, and the viscous factor). We iterate on `x` rather than on
//! `Delta gamma_2` (the paper's `d = 3 alpha_Q K + ...` is our derivative times `3 alpha_Q`):
//! this is identical for `psi > 0` and stays well defined for `psi <= 0`, where the paper's
//! parametrisation is singular (`alpha_Q = 0`) or needs a negative multiplier; there the apex
//! acts as a tension cut-off with the volumetric plastic strain needed to reach the apex. The
//! returned state is exactly on the apex: `s = 0`, `p = beta c(eps_p,k+1) v / (3 alpha_F)`.
//! Apex stress of the paper's 3.2.b, `(p_tr - 3 K alpha_o Delta gamma) I`, reads
//! `Delta gamma = Delta gamma_1 + Delta gamma_2`.

use super::common::{
    check_solver, finish, finish_elastic, overstress, solve_bracketed, split, trial, DEFAULT_MAX_ITERATIONS,
    DEFAULT_TOLERANCE,
};
pub use super::common::{Hardening, Perzyna};
use super::{bulk_shear, check_elastic, Material, MaterialError, PlasticHistory, UpdateInput};
use crate::Mat3;
use nalgebra::Vector3;

/// Fit of the Drucker-Prager cone to Mohr-Coulomb (the paper's Table 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum DpFit {
    /// Plane-strain match: `alpha = tan(a) / sqrt(3 + 4 tan^2 a) sqrt(2/3)`,
    /// `beta = 3 / sqrt(3 + 4 tan^2 phi) sqrt(2/3)`. With associated flow this reproduces the
    /// Mohr-Coulomb plane-strain collapse load. The paper's default.
    PlaneStrain,
    /// Outer cone (circumscribes Mohr-Coulomb, as in Ansys): `alpha = 2 sin(a) / (3 - sin a)
    /// sqrt(2/3)`, `beta = 6 cos(phi) / (3 - sin phi) sqrt(2/3)`.
    OuterCone,
}

impl DpFit {
    /// `alpha_F` (from `a = phi`) or `alpha_Q` (from `a = psi`), angle in radians.
    pub fn alpha(self, a: f64) -> f64 {
        let r = (2.0f64 / 3.0).sqrt();
        match self {
            DpFit::PlaneStrain => a.tan() / (3.0 + 4.0 * a.tan().powi(2)).sqrt() * r,
            DpFit::OuterCone => 2.0 * a.sin() / (3.0 - a.sin()) * r,
        }
    }

    /// `beta` from the friction angle `phi` in radians.
    pub fn beta(self, phi: f64) -> f64 {
        let r = (2.0f64 / 3.0).sqrt();
        match self {
            DpFit::PlaneStrain => 3.0 / (3.0 + 4.0 * phi.tan().powi(2)).sqrt() * r,
            DpFit::OuterCone => 6.0 * phi.cos() / (3.0 - phi.sin()) * r,
        }
    }
}

/// Drucker-Prager visco-plasticity parameters. Build with [`DruckerPrager::new`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DruckerPrager {
    /// Bulk modulus `K` \[Pa\].
    pub bulk: f64,
    /// Shear modulus `G` \[Pa\].
    pub shear: f64,
    /// Initial cohesion `c0` \[Pa\].
    pub cohesion: f64,
    /// Friction coefficient `alpha_F` (Table 2).
    pub alpha_f: f64,
    /// Dilatancy coefficient `alpha_Q` (Table 2; `alpha_o` in Algorithm 3).
    pub alpha_q: f64,
    /// Cohesion coefficient `beta` (Table 2).
    pub beta: f64,
    /// Hardening law of the cohesion.
    pub hardening: Hardening,
    /// Optional Perzyna viscosity (None: rate independent).
    pub viscosity: Option<Perzyna>,
    /// Newton iteration cap (default [`DEFAULT_MAX_ITERATIONS`]).
    pub max_iterations: usize,
    /// Relative Newton tolerance (default [`DEFAULT_TOLERANCE`]).
    pub tolerance: f64,
}

impl DruckerPrager {
    /// From Young's modulus \[Pa\], Poisson's ratio, cohesion `c0 >= 0` \[Pa\], friction angle
    /// `phi` in \[0, 90) degrees, dilatancy angle `psi` in (-90, 90) degrees, the Table 2 fit, the
    /// hardening of the cohesion and an optional Perzyna viscosity.
    pub fn new(
        young: f64,
        poisson: f64,
        cohesion: f64,
        friction_deg: f64,
        dilatancy_deg: f64,
        fit: DpFit,
        hardening: Hardening,
        viscosity: Option<Perzyna>,
    ) -> Result<Self, MaterialError> {
        check_elastic(young, poisson)?;
        if !(cohesion.is_finite() && cohesion >= 0.0) {
            return Err(MaterialError::InvalidParameter {
                name: "cohesion",
                value: cohesion,
                reason: "must be finite and >= 0",
            });
        }
        if !(friction_deg.is_finite() && (0.0..90.0).contains(&friction_deg)) {
            return Err(MaterialError::InvalidParameter {
                name: "friction_angle",
                value: friction_deg,
                reason: "must lie in [0, 90) degrees",
            });
        }
        if !(dilatancy_deg.is_finite() && dilatancy_deg > -90.0 && dilatancy_deg < 90.0) {
            return Err(MaterialError::InvalidParameter {
                name: "dilatancy_angle",
                value: dilatancy_deg,
                reason: "must lie in (-90, 90) degrees",
            });
        }
        hardening.validate()?;
        if let Some(v) = viscosity {
            v.validate()?;
        }
        let (bulk, shear) = bulk_shear(young, poisson);
        let alpha_f = fit.alpha(friction_deg.to_radians());
        let alpha_q = fit.alpha(dilatancy_deg.to_radians());
        let beta = fit.beta(friction_deg.to_radians());
        let stiff = 2.0 * shear + 9.0 * bulk * alpha_f * alpha_q;
        if stiff <= 0.0 {
            return Err(MaterialError::InvalidParameter {
                name: "dilatancy_angle",
                value: dilatancy_deg,
                reason: "2G + 9 K alpha_F alpha_Q must be > 0",
            });
        }
        if let Hardening::Linear { modulus } = hardening {
            if stiff + beta * modulus * (1.0 + 3.0 * alpha_q * alpha_q).sqrt() <= 0.0 {
                return Err(MaterialError::InvalidParameter {
                    name: "hardening_modulus",
                    value: modulus,
                    reason: "softening must satisfy 2G + 9 K alpha_F alpha_Q + beta H sqrt(1 + 3 alpha_Q^2) > 0",
                });
            }
        }
        Ok(Self {
            bulk,
            shear,
            cohesion,
            alpha_f,
            alpha_q,
            beta,
            hardening,
            viscosity,
            max_iterations: DEFAULT_MAX_ITERATIONS,
            tolerance: DEFAULT_TOLERANCE,
        })
    }

    /// Override the local Newton settings (iteration cap >= 1, relative tolerance in (0, 1)).
    pub fn with_solver(mut self, max_iterations: usize, tolerance: f64) -> Result<Self, MaterialError> {
        check_solver(max_iterations, tolerance)?;
        self.max_iterations = max_iterations;
        self.tolerance = tolerance;
        Ok(self)
    }

    /// Effective cohesion `c v` and its derivative with respect to the equivalent plastic strain
    /// increment `de`.
    #[inline]
    fn cohesion_eff(&self, eps_k: f64, de: f64, dt: f64) -> (f64, f64) {
        let (c, h) = self.hardening.eval(self.cohesion, eps_k + de);
        let (v, dv) = overstress(self.viscosity, de, dt);
        (c * v, h * v + c * dv)
    }

    /// Mean stress of the apex `beta c / (3 alpha_F)` \[Pa\] at the equivalent plastic strain
    /// `eps_p` (rate independent); infinite for `phi = 0`.
    pub fn apex_pressure(&self, eps_p: f64) -> f64 {
        self.beta * self.hardening.eval(self.cohesion, eps_p).0 / (3.0 * self.alpha_f)
    }
}

impl Material for DruckerPrager {
    /// Cauchy stress \[Pa\] (Algorithm 3). Errors carry the trial mean stress and `|s_trial|`
    /// \[Pa\] (Kirchhoff).
    fn update(&self, input: &UpdateInput, history: &mut PlasticHistory) -> Result<Mat3, MaterialError> {
        let (k, g) = (self.bulk, self.shear);
        let (af, aq, beta) = (self.alpha_f, self.alpha_q, self.beta);
        let dt = input.dt;
        let eps_k = history.eps_p;
        // Steps 1 and 2.
        let tr = trial(&input.f, &history.fp)?;
        let (ev, dev) = split(&tr.e);
        let p_tr = k * ev;
        let s_tr = dev * (2.0 * g);
        let sn = s_tr.norm();
        // Step 3: yield condition at Delta gamma = 0.
        let c_k = self.hardening.eval(self.cohesion, eps_k).0;
        let scale = sn + 3.0 * af * p_tr.abs() + beta * c_k;
        let phi_tr = 3.0 * af * p_tr + sn - beta * c_k;
        if phi_tr <= self.tolerance * scale {
            let sigma = finish_elastic(&tr, &(s_tr + Vector3::repeat(p_tr)));
            return Ok(sigma);
        }
        let n = if sn > 0.0 { s_tr / sn } else { Vector3::zeros() };
        let nq = (1.0 + 3.0 * aq * aq).sqrt();
        let err = |(iterations, residual): (usize, f64)| MaterialError::ReturnMapping {
            iterations,
            residual,
            p_trial: p_tr,
            q_trial: sn,
            eps_p: eps_k,
        };
        // Cone residual (3.2.a.6) and its derivative (3.2.a.1).
        let phi_cone = |dg: f64| {
            let (c, dc) = self.cohesion_eff(eps_k, dg * nq, dt);
            (
                sn - 2.0 * g * dg + 3.0 * af * (p_tr - 3.0 * k * aq * dg) - beta * c,
                -2.0 * g - 9.0 * k * af * aq - beta * dc * nq,
            )
        };
        // Step 3.2: cone or apex, decided before iterating.
        let dg1 = sn / (2.0 * g);
        let (t, deps, de_bar) = if phi_cone(dg1).0 <= 0.0 {
            // 3.2.a: cone return.
            let (dg, _) =
                solve_bracketed(phi_cone, 0.0, dg1, 0.0, self.tolerance * scale, self.max_iterations).map_err(err)?;
            let deps = Vector3::repeat(aq * dg) + n * dg;
            let p = p_tr - 3.0 * k * aq * dg;
            let t = n * (sn - 2.0 * g * dg) + Vector3::repeat(p);
            (t, deps, dg * nq)
        } else {
            // 3.2.b: apex return, unknown x = tr(Delta eps^p) = 3 alpha_Q (dg1 + dg2).
            let b3 = beta / (3.0 * af);
            let apex = |x: f64| {
                let norm = (dg1 * dg1 + x * x / 3.0).sqrt();
                let (c, dc) = self.cohesion_eff(eps_k, norm, dt);
                let dnorm = if norm > 0.0 { x / (3.0 * norm) } else { 0.0 };
                (p_tr - k * x - b3 * c, -k - b3 * dc * dnorm)
            };
            let lo = 3.0 * aq * dg1;
            let hi = (p_tr - b3 * self.hardening.lower_bound(self.cohesion, eps_k)) / k;
            let tol = self.tolerance * (p_tr.abs() + b3 * c_k + sn);
            let (x, _) = solve_bracketed(apex, lo.min(hi), hi, lo, tol, self.max_iterations).map_err(err)?;
            let deps = Vector3::repeat(x / 3.0) + n * dg1;
            let t = Vector3::repeat(p_tr - k * x);
            (t, deps, (dg1 * dg1 + x * x / 3.0).sqrt())
        };
        let (sigma, fp) = finish(&tr, &t, &deps, &history.fp);
        if sigma.iter().any(|v| !v.is_finite()) || fp.iter().any(|v| !v.is_finite()) {
            return Err(err((0, f64::INFINITY)));
        }
        history.fp = fp;
        history.eps_p = eps_k + de_bar;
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
    use crate::material::driver::{
        deviator_norm, drive, mean_stress, plane_volumetric, principal_log_path, pure_shear, simple_shear, superpose,
        DriverRecord,
    };

    // Soft soil, of the order of the paper's examples: E = 10 MPa, nu = 0.3, c = 10 kPa, phi = 20 deg.
    const E: f64 = 10e6;
    const NU: f64 = 0.3;
    const C: f64 = 10e3;
    const PHI: f64 = 20.0;

    fn dp(psi: f64, h: Hardening, v: Option<Perzyna>) -> DruckerPrager {
        DruckerPrager::new(E, NU, C, PHI, psi, DpFit::PlaneStrain, h, v).unwrap()
    }

    /// Kirchhoff stress `J sigma` (the yield function's argument).
    fn tau(r: &DriverRecord) -> Mat3 {
        r.stress * r.f.determinant()
    }

    fn yield_residual(m: &DruckerPrager, r: &DriverRecord) -> f64 {
        let t = tau(r);
        3.0 * m.alpha_f * mean_stress(&t) + deviator_norm(&t) - m.beta * m.hardening.eval(m.cohesion, r.eps_p).0
    }

    fn diag_log(f: &Mat3) -> Mat3 {
        Mat3::from_diagonal(&f.diagonal().map(f64::ln))
    }

    #[test]
    fn table2_numbers_and_mohr_coulomb_matches() {
        let phi = PHI.to_radians();
        let ps = DpFit::PlaneStrain;
        let oc = DpFit::OuterCone;
        assert!((ps.alpha(phi) - 0.158_175_494_938_119_25).abs() < 1e-15);
        assert!((ps.beta(phi) - 1.303_750_801_960_624_5).abs() < 1e-15);
        assert!((oc.alpha(phi) - 0.210_128_212_170_296_7).abs() < 1e-15);
        assert!((oc.beta(phi) - 1.731_967_554_384_780_6).abs() < 1e-15);
        // Plane strain: with associated flow the cone gives t = c cos(phi) - sigma_m sin(phi).
        let a = ps.alpha(phi);
        let den = 2f64.sqrt() * (1.0 - 1.5 * a * a).sqrt();
        assert!((ps.beta(phi) / den - phi.cos()).abs() < 1e-14);
        assert!((3.0 * a / den - phi.sin()).abs() < 1e-14);
        // Outer cone: coincides with Mohr-Coulomb on the compression meridian (s2 = s3 > s1).
        let sr = -100e3;
        let sa = (sr * (1.0 + phi.sin()) - 2.0 * C * phi.cos()) / (1.0 - phi.sin());
        let s = Mat3::from_diagonal(&nalgebra::Vector3::new(sa, sr, sr));
        let f = 3.0 * oc.alpha(phi) * mean_stress(&s) + deviator_norm(&s) - oc.beta(phi) * C;
        assert!(f.abs() < 1e-9 * C, "{f}");
    }

    /// Pure shear under a superposed volumetric compression or tension, psi = 45, 0, -3 deg:
    /// yield condition after return, additivity of the log strains, dilatancy relation.
    #[test]
    fn pure_shear_cone_returns() {
        for psi in [45.0, 0.0, -3.0] {
            for ev in [-0.01, 0.001] {
                let m = dp(psi, Hardening::Perfect, None);
                let path = superpose(&plane_volumetric(ev, 10), &pure_shear(0.02, 400));
                let recs = drive(&m, &path, 1e-3).unwrap();
                assert!(recs.last().unwrap().eps_p > 0.01);
                for w in recs.windows(2) {
                    let r = &w[1];
                    assert!((r.elastic_log_strain + r.plastic_log_strain - diag_log(&r.f)).norm() < 1e-12);
                    if r.eps_p == w[0].eps_p {
                        continue;
                    }
                    assert!(yield_residual(&m, r).abs() < 1e-8 * C, "psi {psi} ev {ev}");
                    if deviator_norm(&tau(r)) < 1e-9 * C {
                        // Contractant flow in tension drives the state to the apex.
                        assert!(psi < 0.0 && ev > 0.0);
                        assert!((mean_stress(&tau(r)) - m.apex_pressure(r.eps_p)).abs() < 1e-9 * C);
                        continue;
                    }
                    let d = r.plastic_log_strain - w[0].plastic_log_strain;
                    let tr = d.trace();
                    let dn = (d - Mat3::identity() * (tr / 3.0)).norm();
                    assert!((tr - 3.0 * m.alpha_q * dn).abs() < 1e-9 * dn, "dilatancy psi {psi}");
                    // Equivalent plastic strain increment = |Delta eps^p| (step 3.2.a.3).
                    assert!(((r.eps_p - w[0].eps_p) - d.norm()).abs() < 1e-9 * d.norm());
                }
                let fp_det = recs.last().unwrap().plastic_log_strain.trace();
                if psi == 0.0 {
                    assert!(fp_det.abs() < 1e-14);
                } else {
                    assert_eq!(fp_det > 0.0, psi > 0.0);
                }
            }
        }
    }

    /// psi = 0, perfect plasticity: steady state of pure shear at p = K ev: s33 -> 0 and
    /// in-plane shear stress t = (beta c - 3 alpha_F p) / sqrt(2). Simple shear reaches it to
    /// O(elastic strain).
    #[test]
    fn limit_shear_stress_non_dilatant() {
        let m = dp(0.0, Hardening::Perfect, None);
        for ev in [-0.01, 0.002] {
            let p = m.bulk * ev;
            let t_lim = (m.beta * C - 3.0 * m.alpha_f * p) / 2f64.sqrt();
            let recs = drive(&m, &superpose(&plane_volumetric(ev, 10), &pure_shear(0.1, 1000)), 1e-3).unwrap();
            let t = tau(recs.last().unwrap());
            assert!((mean_stress(&t) - p).abs() < 1e-9 * p.abs());
            let tt = (0.25 * (t[(0, 0)] - t[(1, 1)]).powi(2) + t[(0, 1)].powi(2)).sqrt();
            println!("DP psi=0 ev={ev}: pure shear t = {tt:.9e} Pa, closed form {t_lim:.9e} Pa");
            assert!((tt - t_lim).abs() < 1e-8 * t_lim, "pure shear {tt} vs {t_lim}");
            let recs = drive(&m, &superpose(&plane_volumetric(ev, 10), &simple_shear(0.2, 2000)), 1e-3).unwrap();
            let r = recs.last().unwrap();
            let t = tau(r);
            let tt = (0.25 * (t[(0, 0)] - t[(1, 1)]).powi(2) + t[(0, 1)].powi(2)).sqrt();
            println!("DP psi=0 ev={ev}: simple shear t = {tt:.9e} Pa, closed form {t_lim:.9e} Pa");
            assert!((tt - t_lim).abs() < 1e-2 * t_lim, "simple shear {tt} vs {t_lim}");
            assert!(yield_residual(&m, r).abs() < 1e-8 * C);
            // The push-forward is consistent with the recorded elastic log strain (log b^e).
            let e = r.elastic_log_strain;
            let hencky =
                Mat3::identity() * (m.bulk * e.trace()) + (e - Mat3::identity() * (e.trace() / 3.0)) * (2.0 * m.shear);
            assert!((hencky - t).norm() < 1e-9 * t.norm());
        }
    }

    /// Associated flow with the plane-strain fit reproduces Mohr-Coulomb at plane-strain
    /// collapse: impose the steady plastic flow direction (alpha_Q I + n with n33 = -alpha_Q)
    /// and compare t with c cos(phi) - sigma_m sin(phi), sigma_m = (tau11 + tau22)/2.
    #[test]
    fn associated_plane_strain_collapse_is_mohr_coulomb() {
        let m = dp(PHI, Hardening::Perfect, None);
        let aq = m.alpha_q;
        let delta = ((1.0 - 1.5 * aq * aq) / 2.0).sqrt();
        let pre = plane_volumetric(-0.01, 10);
        let e0 = [-0.005, -0.005, 0.0];
        let s = 0.2;
        let e1 = [e0[0] + s * (1.5 * aq + delta), e0[1] + s * (1.5 * aq - delta), 0.0];
        let path = superpose(&pre, &principal_log_path([0.0; 3], [e1[0] - e0[0], e1[1] - e0[1], 0.0], 4000));
        let recs = drive(&m, &path, 1e-3).unwrap();
        let t = tau(recs.last().unwrap());
        let sm = 0.5 * (t[(0, 0)] + t[(1, 1)]);
        let tt = 0.5 * (t[(0, 0)] - t[(1, 1)]).abs();
        let phi = PHI.to_radians();
        let mc = C * phi.cos() - sm * phi.sin();
        println!("DP associated collapse: t = {tt:.9e} Pa, Mohr-Coulomb {mc:.9e} Pa (sigma_m {sm:.6e})");
        assert!(sm < 0.0);
        assert!((tt - mc).abs() < 1e-6 * mc, "{tt} vs {mc}");
    }

    /// Volumetric tension beyond the apex: s = 0 and p = beta c(eps_p) / (3 alpha_F).
    #[test]
    fn apex_returns() {
        for psi in [45.0, 0.0, -3.0] {
            for h in
                [Hardening::Perfect, Hardening::Linear { modulus: 1e6 }, Hardening::PowerLaw { eps0: 0.01, n: 3.0 }]
            {
                let m = dp(psi, h, None);
                let recs = drive(&m, &plane_volumetric(0.01, 10), 1e-3).unwrap();
                let r = recs.last().unwrap();
                let t = tau(r);
                assert!(r.eps_p > 0.0);
                assert!(deviator_norm(&t) < 1e-9 * C, "psi {psi}: s = {}", deviator_norm(&t));
                let pa = m.apex_pressure(r.eps_p);
                println!(
                    "DP apex psi={psi} {h:?}: p = {:.9e}, closed form {pa:.9e}, |s| = {:.1e}",
                    mean_stress(&t),
                    deviator_norm(&t)
                );
                assert!((mean_stress(&t) - pa).abs() < 1e-9 * pa, "psi {psi} {h:?}: {} vs {pa}", mean_stress(&t));
                // Single step: the equivalent plastic strain is |Delta eps^p|, and
                // Delta eps^p = eps_trial - p/(3K) I.
                let one = drive(&m, &plane_volumetric(0.01, 1), 1e-3).unwrap()[0];
                assert!((one.eps_p - one.plastic_log_strain.norm()).abs() < 1e-12);
                let pe = diag_log(&one.f) - Mat3::identity() * (mean_stress(&tau(&one)) / (3.0 * m.bulk));
                assert!((pe - one.plastic_log_strain).norm() < 1e-12);
            }
        }
        // The cone/apex switch of step 3.2: a mostly volumetric path in tension goes to the apex,
        // shear at moderate tension stays on the cone (tested above).
        let m = dp(10.0, Hardening::Perfect, None);
        let r = drive(&m, &principal_log_path([0.0; 3], [0.01, 0.008, 0.0], 1), 1e-3).unwrap()[0];
        assert!(deviator_norm(&tau(&r)) < 1e-9 * C);
    }

    #[test]
    fn hardening_and_viscosity_on_the_cone() {
        let (eps0, n) = (0.01, 4.0);
        let (mu, eps) = (1.0, 0.3);
        let dt = 1e-3;
        let m = dp(5.0, Hardening::PowerLaw { eps0, n }, Some(Perzyna { mu, epsilon: eps }));
        let recs = drive(&m, &superpose(&plane_volumetric(-0.01, 10), &pure_shear(0.05, 500)), dt).unwrap();
        let mut plastic = 0;
        for w in recs.windows(2) {
            let r = &w[1];
            let de = r.eps_p - w[0].eps_p;
            if de == 0.0 {
                continue;
            }
            plastic += 1;
            let t = tau(r);
            let c = C * (1.0 + r.eps_p / eps0).powf(1.0 / n) * (1.0 + mu * de / dt).powf(eps);
            let f = 3.0 * m.alpha_f * mean_stress(&t) + deviator_norm(&t) - m.beta * c;
            assert!(f.abs() < 1e-8 * C, "{f}");
        }
        assert!(plastic > 400);
        // Rate independent reference is weaker.
        let m0 = dp(5.0, Hardening::PowerLaw { eps0, n }, None);
        let r0 = drive(&m0, &superpose(&plane_volumetric(-0.01, 10), &pure_shear(0.05, 500)), dt).unwrap();
        assert!(deviator_norm(&tau(r0.last().unwrap())) < deviator_norm(&tau(recs.last().unwrap())));
    }

    #[test]
    fn elastic_region_is_hencky() {
        let m = dp(0.0, Hardening::Perfect, None);
        let f = principal_log_path([0.0; 3], [1e-4, -2e-4, 0.0], 1)[0];
        let mut h = PlasticHistory::default();
        let s = m.update(&UpdateInput { f, dt: 1e-3 }, &mut h).unwrap();
        assert_eq!(h, PlasticHistory::default());
        let e = diag_log(&f);
        let t = Mat3::identity() * (m.bulk * e.trace()) + (e - Mat3::identity() * (e.trace() / 3.0)) * (2.0 * m.shear);
        assert!((s * f.determinant() - t).norm() < 1e-9 * t.norm());
    }

    #[test]
    fn return_mapping_failure_is_an_error_and_keeps_history() {
        let m = dp(5.0, Hardening::PowerLaw { eps0: 0.01, n: 4.0 }, None).with_solver(1, 1e-12).unwrap();
        for f in [pure_shear(0.01, 1)[0], plane_volumetric(0.01, 1)[0]] {
            let mut h = PlasticHistory::default();
            match m.update(&UpdateInput { f, dt: 1e-3 }, &mut h) {
                Err(MaterialError::ReturnMapping { iterations, residual, p_trial, q_trial, eps_p }) => {
                    assert_eq!(iterations, 1);
                    assert!(residual.is_finite() && p_trial.is_finite() && q_trial.is_finite());
                    assert_eq!(eps_p, 0.0);
                }
                other => panic!("{other:?}"),
            }
            assert_eq!(h, PlasticHistory::default());
        }
    }

    #[test]
    fn parameters_are_validated() {
        let name = |r: Result<DruckerPrager, MaterialError>| match r {
            Err(MaterialError::InvalidParameter { name, .. }) => name,
            other => panic!("{other:?}"),
        };
        let fit = DpFit::PlaneStrain;
        let p = Hardening::Perfect;
        assert_eq!(name(DruckerPrager::new(E, NU, -1.0, PHI, 0.0, fit, p, None)), "cohesion");
        assert_eq!(name(DruckerPrager::new(E, NU, C, 90.0, 0.0, fit, p, None)), "friction_angle");
        assert_eq!(name(DruckerPrager::new(E, NU, C, -1.0, 0.0, fit, p, None)), "friction_angle");
        assert_eq!(name(DruckerPrager::new(E, NU, C, PHI, 90.0, fit, p, None)), "dilatancy_angle");
        assert_eq!(name(DruckerPrager::new(E, 0.5, C, PHI, 0.0, fit, p, None)), "poisson_ratio");
        let v = Some(Perzyna { mu: 1.0, epsilon: -0.1 });
        assert_eq!(name(DruckerPrager::new(E, NU, C, PHI, 0.0, fit, p, v)), "rate_sensitivity");
        let h = Hardening::PowerLaw { eps0: 0.01, n: 0.0 };
        assert_eq!(name(DruckerPrager::new(E, NU, C, PHI, 0.0, fit, h, None)), "hardening_exponent");
        let m = DruckerPrager::new(E, NU, 0.0, 30.0, 0.0, DpFit::OuterCone, p, None).unwrap();
        assert!((m.p_wave_modulus(1.0) - (m.bulk + 4.0 * m.shear / 3.0)).abs() < 1e-6);
        assert!(m.has_history());
    }

    /// Time per update (printed; run with `--nocapture`).
    #[test]
    fn timing() {
        let m = dp(5.0, Hardening::PowerLaw { eps0: 0.01, n: 4.0 }, Some(Perzyna { mu: 1.0, epsilon: 0.3 }));
        let path = superpose(&plane_volumetric(-0.01, 10), &simple_shear(0.5, 20000));
        let mut h = PlasticHistory::default();
        let t0 = std::time::Instant::now();
        let mut acc = 0.0;
        for f in &path {
            acc += m.update(&UpdateInput { f: *f, dt: 1e-4 }, &mut h).unwrap()[(0, 1)];
        }
        let per = t0.elapsed().as_secs_f64() / path.len() as f64;
        println!("DP (power law + Perzyna, cone) update: {:.0} ns (acc {acc:e})", per * 1e9);
    }
}
