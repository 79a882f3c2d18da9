//! Drucker-Prager strip footing (section 4.2), coarse version of the benchmark: the trends of
//! Fig. 19, with the rigid smooth footing (`footing_dp`) and with the footing as a body of its own
//! in frictionless contact (`footing_dp_body`, dilatancy only). The bearing pressure rises with the dilatancy angle
//! (psi = 0, 10, 20 deg at phi = 20 deg) and falls with the friction angle and the cohesion; each
//! case lies within 15% of its Prandtl-Reissner value c N_c at this resolution (associated:
//! +7.5% at 64 divisions, see the note).

use otm_core::run::Simulation;
use otm_core::scene::Scene;

fn peak(sets: &[(&str, &str)]) -> f64 {
    peak_of("footing_dp", sets)
}

fn peak_of(name: &str, sets: &[(&str, &str)]) -> f64 {
    let path = format!("{}/../examples/scenes/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let mut all: Vec<(String, String)> = vec![("mesh.divisions".into(), "32".into())];
    all.extend(sets.iter().map(|(k, v)| (k.to_string(), v.to_string())));
    let scene = Scene::from_file_with(std::path::Path::new(&path), &all).unwrap();
    let s = Simulation::new(scene).unwrap().run(|_| {}).unwrap_or_else(|e| panic!("{sets:?}: {e}"));
    s.results.iter().find(|r| r.name == "footing_pressure_peak").unwrap().value
}

/// Prandtl-Reissner c N_c \[Pa\].
fn c_nc(c: f64, phi_deg: f64) -> f64 {
    let f = phi_deg.to_radians();
    let nq = (std::f64::consts::PI * f.tan()).exp() * (std::f64::consts::FRAC_PI_4 + f / 2.0).tan().powi(2);
    c * (nq - 1.0) / f.tan()
}

#[test]
fn fig19_trends() {
    let p20 = peak(&[]);
    let p10 = peak(&[("material.dilatancy_angle", "10.0")]);
    let p0 = peak(&[("material.dilatancy_angle", "0.0")]);
    let phi10 = peak(&[("material.friction_angle", "10.0"), ("material.dilatancy_angle", "0.0")]);
    let c1 = peak(&[("material.cohesion", "1.0e3"), ("material.dilatancy_angle", "0.0")]);
    println!("footing_dp divisions 32: peak pressure psi 20/10/0 = {p20:.0}/{p10:.0}/{p0:.0} Pa, phi 10 = {phi10:.0} Pa, c 1 kPa = {c1:.0} Pa");
    assert!(p0 < p10 && p10 < p20, "pressure rises with dilatancy: {p0} {p10} {p20}");
    assert!(phi10 < p0 && c1 < p0, "pressure falls with friction and cohesion");
    for (p, r) in [(p20, c_nc(1e4, 20.0)), (p0, c_nc(1e4, 20.0)), (phi10, c_nc(1e4, 10.0)), (c1, c_nc(1e3, 20.0))] {
        assert!((p / r - 1.0).abs() < 0.15, "{p} against c N_c = {r}");
    }
}

/// The footing body in contact (section 4.2 as the paper models it): runs to the end for the three
/// dilatancy angles, and the pressure rises with dilatancy. At 32 divisions it lies below the rigid
/// footing (the soil node at the footing's corner slides out from under it and the contact width
/// drops by up to one spacing; -14% at 32, +11% at 64 divisions, see the note).
#[test]
fn fig19_dilatancy_trend_with_the_footing_body() {
    let p: Vec<f64> = ["20.0", "10.0", "0.0"]
        .iter()
        .map(|d| peak_of("footing_dp_body", &[("material.dilatancy_angle", d)]))
        .collect();
    println!("footing_dp_body divisions 32: peak pressure psi 20/10/0 = {:.0}/{:.0}/{:.0} Pa", p[0], p[1], p[2]);
    assert!(p[2] < p[1] && p[1] < p[0], "pressure rises with dilatancy: {p:?}");
    let r = c_nc(1e4, 20.0);
    assert!((p[0] / r - 1.0).abs() < 0.25, "{} against c N_c = {r}", p[0]);
}
