//! The explicit step gives the same bits on any number of threads (issue "Throughput"): the
//! assembly sums per node in point order (`otm_core::incidence`), whatever the split of the
//! points between threads.

use otm_core::scene::Scene;

fn scene(name: &str, sets: &[(&str, &str)]) -> Scene {
    let path = format!("{}/../examples/scenes/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let sets: Vec<(String, String)> = sets.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    Scene::from_file_with(std::path::Path::new(&path), &sets).unwrap()
}

/// Every node's position, velocity, mass and internal force, and every point's stress, as bits,
/// after `steps` steps on `threads` threads.
fn state_bits(name: &str, sets: &[(&str, &str)], steps: usize, threads: usize) -> Vec<u64> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut m = scene(name, sets).build().unwrap();
        for _ in 0..steps {
            m.step().unwrap();
        }
        let n = &m.nodes;
        let mut bits = Vec::new();
        for a in 0..n.x.len() {
            bits.extend([n.x[a].x, n.x[a].y, n.v[a].x, n.v[a].y, n.mass[a], n.f_int[a].x, n.f_int[a].y]);
        }
        for s in &m.points.stress {
            bits.extend(s.iter().copied());
        }
        bits.push(m.stable_dt());
        bits.into_iter().map(f64::to_bits).collect()
    })
}

#[test]
fn the_step_has_the_same_bits_on_one_to_four_threads() {
    // footing_vm at 40 divisions: 2560 points, one to four ranges of points; the Taylor bar at 8:
    // axisymmetric (the hoop terms) with remapping; the DP footing at 32 with gravity.
    for (name, sets, steps) in [
        ("footing_vm", vec![("mesh.divisions", "40")], 60),
        ("taylor_bar", vec![("mesh.divisions", "8")], 200),
        ("footing_dp", vec![("mesh.divisions", "32"), ("solver.gravity", "[0.0, -9.81]")], 60),
    ] {
        let one = state_bits(name, &sets, steps, 1);
        for threads in 2..=4 {
            assert!(state_bits(name, &sets, steps, threads) == one, "{name}: {threads} threads differ from one");
        }
    }
}

/// The quasi-static run: the tangent's assembly is split by columns between threads
/// (`Model::assemble_points`), the points' responses by points. Every node's position and every
/// point's stress at the end, as bits, on `threads` threads.
fn quasi_static_bits(name: &str, divisions: &str, threads: usize) -> Vec<u64> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let sets = [("mesh.divisions", divisions), ("solver.mode", "\"quasi_static\""), ("solver.increments", "10")];
        let mut sim = otm_core::run::Simulation::new(scene(name, &sets)).unwrap();
        sim.run(|_| {}).unwrap();
        let m = &sim.model;
        let mut bits: Vec<f64> = m.nodes.x.iter().flat_map(|x| [x.x, x.y]).collect();
        for s in &m.points.stress {
            bits.extend(s.iter().copied());
        }
        bits.into_iter().map(f64::to_bits).collect()
    })
}

#[test]
fn the_quasi_static_run_has_the_same_bits_on_one_to_four_threads() {
    // footing_vm (J2, F-bar pairs) and footing_dp (associated Drucker-Prager: the implicit J^p
    // terms of the patch tangent).
    for (name, divisions) in [("footing_vm", "12"), ("footing_dp", "12")] {
        let one = quasi_static_bits(name, divisions, 1);
        for threads in 2..=4 {
            assert!(quasi_static_bits(name, divisions, threads) == one, "{name}: {threads} threads differ from one");
        }
    }
}
