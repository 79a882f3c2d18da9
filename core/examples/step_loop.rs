//! Times the explicit step as criterion's `step` bench does, for profilers:
//! `cargo run --release -p otm-core --example step_loop -- DIVISIONS STEPS [LME_EVERY [LOADING]]`
//! runs footing_vm at DIVISIONS (1.6 DIVISIONS^2 points), LOADING steps of loading (default
//! `2 x DIVISIONS`, as the bench), then STEPS timed steps on rayon's pool (`RAYON_NUM_THREADS`),
//! and prints the point-updates per second. LME_EVERY sets `solver.lme_every` (`-` or left out:
//! the scene's default).
use otm_core::run::Simulation;
use otm_core::scene::Scene;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let div: usize = args.first().map_or(Ok(250), |s| s.parse())?;
    let steps: usize = args.get(1).map_or(Ok(50), |s| s.parse())?;
    let path = format!("{}/../examples/scenes/footing_vm.toml", env!("CARGO_MANIFEST_DIR"));
    let mut sets = vec![("mesh.divisions".to_string(), div.to_string())];
    if let Some(k) = args.get(2).filter(|k| *k != "-") {
        sets.push(("solver.lme_every".into(), k.clone()));
    }
    let loading: usize = args.get(3).map_or(Ok(2 * div), |s| s.parse())?;
    let scene = Scene::from_file_with(std::path::Path::new(&path), &sets)?;
    let mut sim = Simulation::new(scene)?;
    for _ in 0..loading {
        sim.model.step()?;
    }
    let np = sim.model.points.x.len();
    let t0 = std::time::Instant::now();
    for _ in 0..steps {
        sim.model.step()?;
    }
    let t = t0.elapsed().as_secs_f64();
    println!(
        "{np} points, {steps} steps, {:.2} ms/step, {:.3} M point-updates/s, threads {}",
        1e3 * t / steps as f64,
        np as f64 * steps as f64 / t / 1e6,
        rayon::current_num_threads()
    );
    Ok(())
}
