//! Homogeneous plane-strain compression of plastic blocks inside the solver (scenes `j2_block`
//! and `dp_block`): the top force reaches the closed-form yield load and holds it while the block
//! flows, with and without F-bar. For the dilatant Drucker-Prager block this checks that F-bar
//! shares the patch volume by plastic dilation (`fbar::point_jacobians`): with eq. 13 applied as
//! written, each point's pressure fell with its own dilation and the block lost 60% of its
//! strength after t = 1 s.

use otm_core::observe::reaction;
use otm_core::run::Simulation;
use otm_core::scene::{ResultKind, Scene};

/// The smallest and largest top force over the second half of the run (the block flows
/// plastically from t = 0.6 s), each divided by its closed form at the current height h:
/// `F_ref h0 / h`. The yield conditions hold for the Kirchhoff stress `tau = J sigma`, so the
/// Cauchy stress is `tau_y / J` on the current width `w`, and in plane strain `w / J = w0 h0 / h`
/// whatever the dilation; `F_ref` (the scene's reference) is the force at the initial size.
fn plateau(name: &str, sets: &[(&str, &str)]) -> (f64, f64) {
    let path = format!("{}/../examples/scenes/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let sets: Vec<(String, String)> = sets.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    let scene = Scene::from_file_with(std::path::Path::new(&path), &sets).unwrap();
    let spec = scene.result.iter().find(|r| r.name == "top_force").unwrap().clone();
    let ResultKind::Reaction { region, .. } = &spec.kind else { panic!("top_force is a reaction") };
    let region = region.clone();
    let force = spec.reference.unwrap();
    let end = scene.solver.end_time;
    let mut sim = Simulation::new(scene).unwrap();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    sim.run(|m| {
        if m.time > 0.5 * end {
            let ys = m.nodes.x.iter().map(|x| x.y);
            let height = ys.clone().fold(f64::NEG_INFINITY, f64::max) - ys.fold(f64::INFINITY, f64::min);
            let r = -reaction(m, &region, 1) * height / force;
            lo = lo.min(r);
            hi = hi.max(r);
        }
    })
    .unwrap_or_else(|e| panic!("{name} {sets:?}: {e}"));
    println!("{name} {sets:?}: top force / (F_ref h0 / h) {lo:.4}..{hi:.4} on the plateau");
    (lo, hi)
}

#[test]
fn j2_block_holds_the_plane_strain_yield_load() {
    for fbar in ["true", "false"] {
        let (lo, hi) = plateau("j2_block", &[("solver.fbar", fbar)]);
        assert!(lo > 0.985 && hi < 1.01, "fbar {fbar}: {lo}..{hi}");
    }
}

#[test]
fn dilatant_dp_block_holds_the_mohr_coulomb_strength_with_and_without_fbar() {
    for fbar in ["true", "false"] {
        let (lo, hi) = plateau("dp_block", &[("solver.fbar", fbar)]);
        assert!(lo > 0.975 && hi < 1.01, "fbar {fbar}: {lo}..{hi}");
    }
    // Without dilatancy the plane-strain-matched cone is matched for associated flow only: the
    // block holds a lower, steady strength (3% below; the footing's psi = 0 case is 5% below).
    let (lo, hi) = plateau("dp_block", &[("material.dilatancy_angle", "0.0")]);
    assert!(hi < 0.985 && lo > 0.95 && hi - lo < 0.015, "psi 0: {lo}..{hi}");
}
