//! Finite-strain visco-plastic von Mises (J2) model after Cuitiño and Ortiz.
//!
//! Kinematics and push-forward are those of Algorithm 3 steps 1, 2 and 4 (see
//! [`super::common`]): Hencky elasticity on `eps^e = 1/2 log C^e_trial`, return mapping on the
//! log-space (rotated Kirchhoff) stress, `F^p_{k+1} = exp(Delta eps^p) F^p_k`,
//! `sigma = tau / J`.
//!
//! Yield function: `f = sqrt(3/2) |s| - sigma_y(eps_p) (1 + mu Delta eps_p / Delta t)^epsilon`,
//! with `sigma_y` from [`Hardening`] (uniaxial yield stress `sigma_y0` as initial value) and the
//! overstress factor of [`Perzyna`] (see there for the deviation from the paper's form).
//! Radial return: `Delta eps^p = sqrt(3/2) Delta eps_p s_trial/|s_trial|`, so the equivalent
//! plastic strain `eps_p = sum sqrt(2/3) |Delta eps^p|` is the von Mises one and the flow is
//! isochoric (`det F^p = 1`). The consistency condition
//! `q_trial - 3G Delta eps_p - sigma_y(eps_p + Delta eps_p) v(Delta eps_p) = 0` is solved in
//! closed form for perfect and linear rate-independent hardening and by a bracketed scalar
//! Newton otherwise (relative tolerance, iteration cap; failure is
//! [`MaterialError::ReturnMapping`]).

use super::common::{
    affine_return, check_solver, finish, finish_elastic, overstress, solve_bracketed, split, trial,
    DEFAULT_MAX_ITERATIONS, DEFAULT_TOLERANCE, RESIDUAL_FRACTION,
};
pub use super::common::{Hardening, Perzyna};
use super::{bulk_shear, check_elastic, Material, MaterialError, PlasticHistory, UpdateInput};
use crate::Mat3;
use nalgebra::Vector3;

/// Von Mises visco-plasticity parameters. Build with [`J2::new`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct J2 {
    /// Bulk modulus `K` \[Pa\].
    pub bulk: f64,
    /// Shear modulus `G` \[Pa\].
    pub shear: f64,
    /// Initial uniaxial yield stress `sigma_y0` \[Pa\].
    pub yield_stress: f64,
    /// Hardening law of the yield stress.
    pub hardening: Hardening,
    /// Optional Perzyna viscosity (None: rate independent).
    pub viscosity: Option<Perzyna>,
    /// Newton iteration cap (default [`DEFAULT_MAX_ITERATIONS`]).
    pub max_iterations: usize,
    /// Relative Newton tolerance (default [`DEFAULT_TOLERANCE`]).
    pub tolerance: f64,
}

impl J2 {
    /// From Young's modulus \[Pa\], Poisson's ratio, the uniaxial yield stress \[Pa\] (> 0), the
    /// hardening law and an optional Perzyna viscosity. Linear softening needs `H > -3G`.
    pub fn new(
        young: f64,
        poisson: f64,
        yield_stress: f64,
        hardening: Hardening,
        viscosity: Option<Perzyna>,
    ) -> Result<Self, MaterialError> {
        check_elastic(young, poisson)?;
        if !(yield_stress.is_finite() && yield_stress > 0.0) {
            return Err(MaterialError::InvalidParameter {
                name: "yield_stress",
                value: yield_stress,
                reason: "must be finite and > 0",
            });
        }
        hardening.validate()?;
        if let Some(v) = viscosity {
            v.validate()?;
        }
        let (bulk, shear) = bulk_shear(young, poisson);
        if let Hardening::Linear { modulus } = hardening {
            if 3.0 * shear + modulus <= 0.0 {
                return Err(MaterialError::InvalidParameter {
                    name: "hardening_modulus",
                    value: modulus,
                    reason: "softening must satisfy H > -3G",
                });
            }
        }
        Ok(Self {
            bulk,
            shear,
            yield_stress,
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

    /// Plastic multiplier `Delta eps_p` for the trial von Mises stress `q_tr`.
    fn multiplier(&self, q_tr: f64, s_norm: f64, p_tr: f64, eps_p: f64, dt: f64) -> Result<f64, MaterialError> {
        let g3 = 3.0 * self.shear;
        let y0 = self.yield_stress;
        if affine_return(&self.hardening, self.viscosity, dt) {
            let (sy, h) = self.hardening.eval(y0, eps_p);
            let d = (q_tr - sy) / (g3 + h);
            if let Hardening::Linear { .. } = self.hardening {
                let floor = RESIDUAL_FRACTION * y0;
                if h != 0.0 && y0 + h * (eps_p + d) < floor {
                    // The floor is reached within the step: perfect plasticity at the floor.
                    return Ok((q_tr - floor) / g3);
                }
            }
            return Ok(d);
        }
        let tol = self.tolerance * q_tr.max(y0);
        let hi = q_tr / g3;
        let residual = |d: f64| {
            let (sy, h) = self.hardening.eval(y0, eps_p + d);
            let (v, dv) = overstress(self.viscosity, d, dt);
            (q_tr - g3 * d - sy * v, -g3 - h * v - sy * dv)
        };
        solve_bracketed(residual, 0.0, hi, 0.0, tol, self.max_iterations).map(|(d, _)| d).map_err(
            |(iterations, residual)| MaterialError::ReturnMapping {
                iterations,
                residual,
                p_trial: p_tr,
                q_trial: s_norm,
                eps_p,
            },
        )
    }
}

impl Material for J2 {
    /// Cauchy stress \[Pa\]. Errors carry the trial mean stress and `|s_trial|` \[Pa\] (Kirchhoff).
    fn update(&self, input: &UpdateInput, history: &mut PlasticHistory) -> Result<Mat3, MaterialError> {
        let tr = trial(&input.f, &history.fp)?;
        let (ev, dev) = split(&tr.e);
        let p_tr = self.bulk * ev;
        let s_tr = dev * (2.0 * self.shear);
        let s_norm = s_tr.norm();
        let q_tr = 1.5f64.sqrt() * s_norm;
        let (sy, _) = self.hardening.eval(self.yield_stress, history.eps_p);
        if q_tr - sy <= self.tolerance * sy {
            let t = s_tr + Vector3::repeat(p_tr);
            let sigma = finish_elastic(&tr, &t);
            return Ok(sigma);
        }
        let d = self.multiplier(q_tr, s_norm, p_tr, history.eps_p, input.dt)?;
        let n = s_tr / s_norm;
        let deps = n * (1.5f64.sqrt() * d);
        let t = s_tr - deps * (2.0 * self.shear) + Vector3::repeat(p_tr);
        let (sigma, fp) = finish(&tr, &t, &deps, &history.fp);
        if sigma.iter().any(|v| !v.is_finite()) {
            return Err(MaterialError::ReturnMapping {
                iterations: 0,
                residual: f64::INFINITY,
                p_trial: p_tr,
                q_trial: s_norm,
                eps_p: history.eps_p,
            });
        }
        history.fp = fp;
        history.eps_p += d;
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
    use crate::material::driver::{drive, pure_shear, simple_shear, uniaxial_strain, von_mises, DriverRecord};

    const E: f64 = 200e9;
    const NU: f64 = 0.3;
    const SY: f64 = 250e6;

    fn g() -> f64 {
        bulk_shear(E, NU).1
    }

    /// Equivalent total strain of pure shear `diag(e, -e, 0)`: `2 e / sqrt(3)`.
    fn eq_strain(r: &DriverRecord) -> f64 {
        2.0 * r.f[(0, 0)].ln() / 3f64.sqrt()
    }

    fn plastic(recs: &[DriverRecord]) -> impl Iterator<Item = (usize, &DriverRecord)> {
        recs.iter().enumerate().filter(|(_, r)| r.eps_p > 0.0)
    }

    #[test]
    fn perfect_plateau_in_pure_shear_matches_closed_form() {
        let m = J2::new(E, NU, SY, Hardening::Perfect, None).unwrap();
        let recs = drive(&m, &pure_shear(0.05, 500), 1e-3).unwrap();
        assert!(recs.last().unwrap().eps_p > 0.05);
        let mut worst = 0.0f64;
        for (_, r) in plastic(&recs) {
            worst = worst.max((von_mises(&r.stress) - SY).abs() / SY);
            // eps_p = eps_eq - sigma_y / 3G, elastic + plastic log strain = log F.
            assert!((r.eps_p - (eq_strain(r) - SY / (3.0 * g()))).abs() < 1e-12);
            let total = r.f.map(|v| if v > 0.0 { v.ln() } else { 0.0 });
            assert!((r.elastic_log_strain + r.plastic_log_strain - total).norm() < 1e-12);
        }
        println!("J2 perfect plateau: max |q - sigma_y|/sigma_y = {worst:e}");
        assert!(worst < 1e-10, "plateau error {worst:e}");
    }

    #[test]
    fn perfect_plateau_in_simple_shear_and_incompressibility() {
        let m = J2::new(E, NU, SY, Hardening::Perfect, None).unwrap();
        let recs = drive(&m, &simple_shear(0.5, 2000), 1e-3).unwrap();
        let last = recs.last().unwrap();
        assert!(last.eps_p > 0.2);
        let mut fp = PlasticHistory::default();
        for r in &recs {
            if r.eps_p > 0.0 {
                assert!((von_mises(&r.stress) - SY).abs() < 1e-9 * SY);
            }
        }
        // det F^p = 1 (isochoric flow) and tr of the plastic log strain vanishes.
        for f in simple_shear(0.5, 2000) {
            m.update(&UpdateInput { f, dt: 1e-3 }, &mut fp).unwrap();
            assert!((fp.fp.determinant() - 1.0).abs() < 1e-12);
        }
        assert!(last.plastic_log_strain.trace().abs() < 1e-12);
    }

    #[test]
    fn linear_hardening_slope() {
        let h = 2e9;
        let m = J2::new(E, NU, SY, Hardening::Linear { modulus: h }, None).unwrap();
        let recs = drive(&m, &pure_shear(0.05, 500), 1e-3).unwrap();
        let pl: Vec<_> = plastic(&recs).map(|(_, r)| r).collect();
        for w in pl.windows(2) {
            let slope = (von_mises(&w[1].stress) - von_mises(&w[0].stress)) / (w[1].eps_p - w[0].eps_p);
            assert!((slope - h).abs() < 1e-5 * h, "slope {slope}");
        }
        for r in &pl {
            // q (1 + H/3G) = sigma_y0 + H eps_eq.
            let q = (SY + h * eq_strain(r)) / (1.0 + h / (3.0 * g()));
            assert!((von_mises(&r.stress) - q).abs() < 1e-9 * q);
        }
    }

    #[test]
    fn linear_softening_reaches_the_residual_floor() {
        let h = -1e9;
        let m = J2::new(E, NU, SY, Hardening::Linear { modulus: h }, None).unwrap();
        let recs = drive(&m, &pure_shear(0.4, 400), 1e-3).unwrap();
        let last = recs.last().unwrap();
        assert!(last.eps_p > SY / -h);
        assert!((von_mises(&last.stress) - RESIDUAL_FRACTION * SY).abs() < 1e-6 * SY);
        for r in recs.iter().filter(|r| r.eps_p > 0.0) {
            let expect = (SY + h * r.eps_p).max(RESIDUAL_FRACTION * SY);
            assert!((von_mises(&r.stress) - expect).abs() < 1e-6 * SY);
        }
    }

    #[test]
    fn power_law_hardening_curve() {
        let (eps0, n) = (0.01, 5.0);
        let m = J2::new(E, NU, SY, Hardening::PowerLaw { eps0, n }, None).unwrap();
        let recs = drive(&m, &pure_shear(0.1, 500), 1e-3).unwrap();
        let mut count = 0;
        for (_, r) in plastic(&recs) {
            let q = von_mises(&r.stress);
            assert!((q - SY * (1.0 + r.eps_p / eps0).powf(1.0 / n)).abs() < 1e-9 * q);
            assert!((r.eps_p - (eq_strain(r) - q / (3.0 * g()))).abs() < 1e-12);
            count += 1;
        }
        assert!(count > 400);
    }

    #[test]
    fn perzyna_overstress() {
        let (mu, eps) = (1.0, 0.2);
        let dt = 1e-4;
        let visc = Some(Perzyna { mu, epsilon: eps });
        let m = J2::new(E, NU, SY, Hardening::Perfect, visc).unwrap();
        let path = pure_shear(0.05, 500); // eps_eq rate = 2/sqrt(3) * 0.05 / 0.05 s
        let recs = drive(&m, &path, dt).unwrap();
        for w in recs.windows(2) {
            if w[0].eps_p > 0.0 {
                let rate = (w[1].eps_p - w[0].eps_p) / dt;
                let q = SY * (1.0 + mu * rate).powf(eps);
                assert!((von_mises(&w[1].stress) - q).abs() < 1e-9 * q);
            }
        }
        // Steady state: the plastic rate equals the imposed equivalent rate.
        let rate = 2.0 / 3f64.sqrt() * 0.05 / (500.0 * dt);
        let q_ss = SY * (1.0 + mu * rate).powf(eps);
        let q = von_mises(&recs.last().unwrap().stress);
        println!("J2 Perzyna steady state: q = {q:.9e}, closed form {q_ss:.9e}");
        assert!((q - q_ss).abs() < 1e-6 * q_ss, "{q} vs {q_ss}");
        // Faster loading: higher stress; epsilon = 0: rate independent.
        let fast = drive(&m, &path, dt / 10.0).unwrap();
        assert!(von_mises(&fast.last().unwrap().stress) > q * 1.1);
        let m0 = J2::new(E, NU, SY, Hardening::Perfect, Some(Perzyna { mu, epsilon: 0.0 })).unwrap();
        let r0 = drive(&m0, &path, dt).unwrap();
        assert!((von_mises(&r0.last().unwrap().stress) - SY).abs() < 1e-10 * SY);
        // Newton path: power law with viscosity.
        let mp = J2::new(E, NU, SY, Hardening::PowerLaw { eps0: 0.01, n: 4.0 }, visc).unwrap();
        let rp = drive(&mp, &path, dt).unwrap();
        for w in rp.windows(2) {
            if w[0].eps_p > 0.0 {
                let rate = (w[1].eps_p - w[0].eps_p) / dt;
                let q = SY * (1.0 + w[1].eps_p / 0.01).powf(0.25) * (1.0 + mu * rate).powf(eps);
                assert!((von_mises(&w[1].stress) - q).abs() < 1e-9 * q);
            }
        }
    }

    #[test]
    fn elastic_unloading() {
        let m = J2::new(E, NU, SY, Hardening::Linear { modulus: 1e9 }, None).unwrap();
        let mut path = pure_shear(0.01, 100);
        path.extend(crate::material::driver::principal_log_path([0.01, -0.01, 0.0], [0.0095, -0.0095, 0.0], 20));
        let recs = drive(&m, &path, 1e-3).unwrap();
        let peak = recs[99].eps_p;
        assert!(peak > 0.0);
        for r in &recs[100..] {
            assert_eq!(r.eps_p, peak);
            let q = 3.0 * g() * (eq_strain(r) - peak);
            assert!(q > 0.0 && q < von_mises(&recs[99].stress));
            assert!((von_mises(&r.stress) - q).abs() < 1e-9 * SY, "{} vs {q}", von_mises(&r.stress));
        }
    }

    #[test]
    fn uniaxial_strain_closed_form() {
        // sigma_11 = K e + 2/3 sigma_y in perfect plasticity (log space, J = e^e).
        let m = J2::new(E, NU, SY, Hardening::Perfect, None).unwrap();
        let e = 0.02;
        let recs = drive(&m, &uniaxial_strain(e, 200), 1e-3).unwrap();
        let r = recs.last().unwrap();
        let tau = r.stress * r.f.determinant();
        let expect = m.bulk * e + 2.0 / 3.0 * SY;
        println!("J2 uniaxial strain: tau11 = {:.9e}, closed form {expect:.9e}", tau[(0, 0)]);
        assert!((tau[(0, 0)] - expect).abs() < 1e-9 * expect, "{} vs {expect}", tau[(0, 0)]);
        assert!((tau[(1, 1)] - (m.bulk * e - SY / 3.0)).abs() < 1e-9 * expect);
    }

    #[test]
    fn return_mapping_failure_is_an_error_and_keeps_history() {
        let m = J2::new(E, NU, SY, Hardening::PowerLaw { eps0: 0.01, n: 5.0 }, None)
            .unwrap()
            .with_solver(1, 1e-12)
            .unwrap();
        let mut h = PlasticHistory::default();
        let f = pure_shear(0.01, 1)[0];
        let before = h;
        match m.update(&UpdateInput { f, dt: 1e-3 }, &mut h) {
            Err(MaterialError::ReturnMapping { iterations, residual, p_trial, q_trial, eps_p }) => {
                assert_eq!(iterations, 1);
                assert!(residual.is_finite() && residual > 0.0);
                assert!(p_trial.is_finite() && q_trial > SY && eps_p == 0.0);
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(h, before);
        assert!(m.with_solver(0, 1e-10).is_err());
    }

    #[test]
    fn parameters_are_validated() {
        let name = |r: Result<J2, MaterialError>| match r {
            Err(MaterialError::InvalidParameter { name, .. }) => name,
            other => panic!("{other:?}"),
        };
        assert_eq!(name(J2::new(E, NU, -1.0, Hardening::Perfect, None)), "yield_stress");
        assert_eq!(name(J2::new(-E, NU, SY, Hardening::Perfect, None)), "young_modulus");
        assert_eq!(name(J2::new(E, NU, SY, Hardening::PowerLaw { eps0: 0.0, n: 2.0 }, None)), "hardening_eps0");
        assert_eq!(name(J2::new(E, NU, SY, Hardening::Linear { modulus: -1e12 }, None)), "hardening_modulus");
        let v = Some(Perzyna { mu: 1.0, epsilon: 1.5 });
        assert_eq!(name(J2::new(E, NU, SY, Hardening::Perfect, v)), "rate_sensitivity");
        let v = Some(Perzyna { mu: -1.0, epsilon: 0.5 });
        assert_eq!(name(J2::new(E, NU, SY, Hardening::Perfect, v)), "viscosity_mu");
        let m = J2::new(E, NU, SY, Hardening::Perfect, None).unwrap();
        assert!((m.p_wave_modulus(1.0) - (m.bulk + 4.0 * m.shear / 3.0)).abs() < 1.0);
        assert!(m.has_history());
    }

    /// Time per update (printed; run with `--nocapture`).
    #[test]
    fn timing() {
        let m = J2::new(E, NU, SY, Hardening::PowerLaw { eps0: 0.01, n: 5.0 }, Some(Perzyna { mu: 1.0, epsilon: 0.2 }))
            .unwrap();
        let path = simple_shear(0.5, 20000);
        let mut h = PlasticHistory::default();
        let t0 = std::time::Instant::now();
        let mut acc = 0.0;
        for f in &path {
            acc += m.update(&UpdateInput { f: *f, dt: 1e-4 }, &mut h).unwrap()[(0, 1)];
        }
        let per = t0.elapsed().as_secs_f64() / path.len() as f64;
        println!("J2 (power law + Perzyna, plastic) update: {:.0} ns (acc {acc:e})", per * 1e9);
    }
}
