//! A run forced far past its stability limit stops with an error that names the step and the
//! cause, never with NaN in the output.

use otm_core::run::{RunError, Simulation};
use otm_core::scene::Scene;

fn scene(name: &str) -> String {
    std::fs::read_to_string(format!("{}/../examples/scenes/{name}.toml", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

#[test]
fn time_step_far_above_the_limit_is_an_error() {
    let text = scene("elastic_vibration");
    let probe = Simulation::new(Scene::from_toml(&text).unwrap()).unwrap();
    let dt_stable = probe.model.stable_dt() / probe.model.settings.cfl;
    let sets = vec![("solver.dt".to_string(), format!("{}", 10.0 * dt_stable))];
    let mut sim = Simulation::new(Scene::from_toml_with(&text, &sets).unwrap()).unwrap();
    let err = sim.run(|_| {}).expect_err("a step 10x the limit must not run to the end");
    let msg = err.to_string();
    println!("{msg}");
    assert!(matches!(err, RunError::Step(_)), "{msg}");
    assert!(msg.contains("step "), "the error names the step: {msg}");
    assert!(msg.contains("time step"), "the error names the time step: {msg}");
    // Nothing non-finite was recorded before the stop.
    for row in &sim.history {
        assert!(row.kinetic.is_finite() && row.internal.is_finite());
    }
}

#[test]
fn stable_step_runs_to_the_end() {
    let mut sim = Simulation::new(Scene::from_toml(&scene("elastic_vibration")).unwrap()).unwrap();
    sim.run(|_| {}).unwrap();
}
