//! `solver.lme_every`: the LME functions evaluated afresh every few explicit steps, the gradients
//! pushed forward in between (`otm_core::integrator::Settings::lme_every`, default 2), give the
//! results of evaluating them every step (Algorithm 2) to a few 1e-5, and do not excite the
//! elastic block's mesh modes (a refresh every 4 steps does: the kick of every refresh then
//! resonates with modes inside the spectrum; see the setting's docs).

use otm_core::run::Simulation;
use otm_core::scene::Scene;

fn results(name: &str, sets: &[(&str, &str)], every: u32) -> Vec<(String, f64)> {
    let path = format!("{}/../examples/scenes/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let mut s: Vec<(String, String)> = sets.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    s.push(("solver.lme_every".into(), every.to_string()));
    let mut sim = Simulation::new(Scene::from_file_with(std::path::Path::new(&path), &s).unwrap()).unwrap();
    let r = sim.run(|_| {}).unwrap_or_else(|e| panic!("{name}, lme_every = {every}: {e}"));
    r.results.into_iter().map(|r| (r.name, r.value)).collect()
}

#[test]
fn functions_every_other_step_give_the_results_of_every_step() {
    for (name, sets, names, tol) in [
        ("footing_vm", vec![("mesh.divisions", "10")], vec!["footing_load", "footing_load_at_40mm"], 1e-4),
        ("taylor_bar", vec![("mesh.divisions", "4")], vec!["mushroom_radius", "final_length"], 1e-3),
        // The elastic block at 40%: fresh every step it stays homogeneous (min J 0.72698 at 16
        // divisions, 0.72693 at 8); with a refresh every 4 steps it reads 0.7206 at 16, every 3
        // steps 0.72379 at 8.
        (
            "compression_block",
            vec![("mesh.divisions", "16"), ("output.history_every", "100")],
            vec!["top_force", "min_jacobian"],
            1e-3,
        ),
        ("compression_block", vec![("mesh.divisions", "8")], vec!["top_force", "min_jacobian"], 1e-3),
    ] {
        let (a, b) = (results(name, &sets, 1), results(name, &sets, otm_core::integrator::LME_EVERY));
        for n in names {
            let get = |r: &[(String, f64)]| r.iter().find(|(k, _)| k == n).map(|(_, v)| *v).unwrap();
            let (x, y) = (get(&a), get(&b));
            assert!((y / x - 1.0).abs() < tol, "{name} {n}: every step {x}, every other {y}");
        }
    }
}

#[test]
fn lme_every_zero_is_refused() {
    let path = format!("{}/../examples/scenes/footing_vm.toml", env!("CARGO_MANIFEST_DIR"));
    let e = Scene::from_file_with(std::path::Path::new(&path), &[("solver.lme_every".into(), "0".into())])
        .and_then(|s| s.validate().map(|_| s))
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(e.contains("solver.lme_every"), "{e}");
}
