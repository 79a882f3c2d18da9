//! Load control of the footing (`prescribed.0.control = "load"`): a rigid smooth footing pushed by
//! a load instead of driven by a settlement (the strip footing `footing_vm`, coarse).
//!
//! - The footing stays rigid (its nodes move together to round-off), the energy balance holds.
//! - Quasi-static equivalence: the settlement a load reaches, imposed on the displacement-controlled
//!   footing, gives back that load as the reaction.
//! - A load above the capacity (Prandtl's (2 + pi) c b) sinks the footing: its settlement grows
//!   without bound; below it the footing comes to rest. (The reaction, the force the massless
//!   footing puts on the soil, is the load itself at every step.)
//! - A scene-driven load-controlled run (the CLI's path) reports the reaction of the loaded nodes.

use otm_core::cosim::CoSim;
use otm_core::run::Simulation;
use otm_core::scene::Scene;

const PRANDTL: f64 = 102831.85307179587;

fn scene_path() -> String {
    format!("{}/../examples/scenes/footing_vm.toml", env!("CARGO_MANIFEST_DIR"))
}

fn cosim(load: bool) -> CoSim {
    let mut sets = vec![("mesh.divisions".to_string(), "10".to_string())];
    if load {
        sets.push(("prescribed.0.control".into(), "\"load\"".into()));
        sets.push(("prescribed.0.displacement".into(), "0".into()));
    }
    CoSim::from_file_with(std::path::Path::new(&scene_path()), &sets).expect("footing_vm builds")
}

/// Ramp the input linearly to `target` over `ramp` s in 40 communication steps, then hold it for
/// `hold` s. Returns (time, settlement, reaction) per communication step.
fn drive(c: &mut CoSim, input: &str, target: f64, ramp: f64, hold: f64) -> Vec<(f64, f64, f64)> {
    let n = 40;
    let mut out = Vec::new();
    let total = ramp + hold;
    let steps = (n as f64 * total / ramp).round() as usize;
    for i in 1..=steps {
        let t = total * i as f64 / steps as f64;
        c.set_input(input, target * (t / ramp).min(1.0)).unwrap();
        c.advance(t).unwrap_or_else(|e| panic!("{input} -> {target}: t = {t}: {e}"));
        out.push((t, c.output("footing.displacement").unwrap(), c.output("footing.reaction").unwrap()));
    }
    out
}

#[test]
fn a_load_below_the_capacity_gives_back_the_displacement_controlled_reaction() {
    let p = 0.6 * PRANDTL;
    let mut c = cosim(true);
    assert!(
        c.set_input("footing.settlement", 0.01).is_err(),
        "the settlement does not drive a load-controlled footing"
    );
    let h = drive(&mut c, "footing.load", p, 2.0, 1.0);
    let m = c.model();
    // Rigid: every footing node has the same vertical displacement.
    let uy: Vec<f64> = c.footing().nodes.iter().map(|&a| m.nodes.x[a].y - m.nodes.x0[a].y).collect();
    let spread =
        uy.iter().cloned().fold(f64::NEG_INFINITY, f64::max) - uy.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(spread <= 1e-12 * uy[0].abs(), "footing nodes moved apart by {spread:e} m");
    let e = &m.energies;
    let scale = e.kinetic.max(e.internal.abs()).max(e.external.abs());
    println!("load control: energy imbalance {:.2e} of {scale:.3e} J/m", e.imbalance() / scale);
    assert!(e.imbalance().abs() < 1e-2 * scale, "energy imbalance {:e} of {scale:e}", e.imbalance());
    // Hold phase: the mean reaction over the last half second is the load (quasi-static).
    let hold: Vec<_> = h.iter().filter(|r| r.0 > 2.5).collect();
    let r_mean = hold.iter().map(|r| r.2).sum::<f64>() / hold.len() as f64;
    let u = hold.iter().map(|r| r.1).sum::<f64>() / hold.len() as f64;
    let u_spread = hold.iter().map(|r| r.1).fold(f64::NEG_INFINITY, f64::max)
        - hold.iter().map(|r| r.1).fold(f64::INFINITY, f64::min);
    println!(
        "load control: load {p:.1} N/m -> settlement {:.4} mm (+-{:.4}), soil reaction {r_mean:.1} N/m ({:+.3}%)",
        1e3 * u,
        0.5e3 * u_spread,
        100.0 * (r_mean / p - 1.0)
    );
    assert!(u > 0.0);
    assert!((r_mean / p - 1.0).abs() < 0.01, "soil reaction {r_mean} against the load {p}");
    // The same settlement imposed: the reaction is the load.
    let mut d = cosim(false);
    let hd = drive(&mut d, "footing.settlement", u, 2.0, 1.0);
    let rd = hd.last().unwrap().2;
    println!(
        "displacement control to {:.4} mm: reaction {rd:.1} N/m, {:+.2}% of the load",
        1e3 * u,
        100.0 * (rd / p - 1.0)
    );
    assert!((rd / p - 1.0).abs() < 0.03, "reaction {rd} at the load's settlement, load {p}");
}

#[test]
fn a_load_above_the_capacity_sinks_the_footing() {
    let mut settle = Vec::new();
    for f in [0.8, 1.3] {
        let mut c = cosim(true);
        let h = drive(&mut c, "footing.load", f * PRANDTL, 1.0, 1.0);
        let at = |t: f64| h.iter().find(|r| r.0 >= t - 1e-9).unwrap().1;
        let (u15, u2) = (at(1.5), at(2.0));
        println!("load {f} P: settlement at 1.5 s {:.2} mm, at 2 s {:.2} mm", 1e3 * u15, 1e3 * u2);
        settle.push((u15, u2));
    }
    let (below, above) = (settle[0], settle[1]);
    // Below: the footing has come to rest (the settlement moves little during the last half second).
    assert!(below.1 - below.0 < 0.1 * below.1, "below the capacity the footing keeps sinking: {below:?}");
    // Above: it accelerates away (the run survives the large settlement).
    assert!(above.1 - above.0 > 5.0 * below.1, "above the capacity the footing does not sink: {above:?}");
}

#[test]
fn a_scene_driven_load_reports_the_reaction_of_the_loaded_nodes() {
    let sets: Vec<(String, String)> = [
        ("mesh.divisions", "10"),
        ("prescribed.0.control", "\"load\""),
        ("prescribed.0.displacement", "0"),
        ("prescribed.0.load", "-20000"),
        ("prescribed.0.law", "\"smooth\""),
        ("prescribed.0.duration", "2"),
        ("solver.end_time", "3"),
    ]
    .iter()
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .collect();
    let scene = Scene::from_file_with(std::path::Path::new(&scene_path()), &sets).unwrap();
    let mut sim = Simulation::new(scene).unwrap();
    let s = sim.run(|_| {}).unwrap();
    let r = s.results.iter().find(|r| r.name == "footing_load").unwrap().value;
    // Half model: the whole footing carries 2 x 20 kN/m.
    println!("scene-driven load 40 kN/m (whole footing): reaction result {r:.1} N/m");
    assert!((r / 40000.0 - 1.0).abs() < 0.02, "reaction {r}");
    // A displacement with load control, or a load with displacement control, is refused by name.
    let mut bad = sets.clone();
    bad[2].1 = "-0.01".into();
    let e = Scene::from_file_with(std::path::Path::new(&scene_path()), &bad).and_then(|s| s.build().map(|_| ()));
    assert!(e.unwrap_err().to_string().contains("prescribed.0.displacement"));
    let bad = vec![("prescribed.0.load".to_string(), "-1".to_string())];
    let e = Scene::from_file_with(std::path::Path::new(&scene_path()), &bad).and_then(|s| s.build().map(|_| ()));
    assert!(e.unwrap_err().to_string().contains("prescribed.0.load"));
}

#[test]
fn a_heavy_footing_comes_to_rest_on_its_weight() {
    // The footing's own mass under gravity (no load): at rest it presses on the soil with its
    // weight; the energy balance includes the work of that weight and the damping of its mass.
    let sets: Vec<(String, String)> = [
        ("mesh.divisions", "10"),
        ("prescribed.0.control", "\"load\""),
        ("prescribed.0.displacement", "0"),
        ("prescribed.0.mass", "1000"),
        ("solver.gravity", "[0.0, -9.81]"),
        ("solver.damping", "20"),
        ("solver.end_time", "1.5"),
    ]
    .iter()
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .collect();
    let scene = Scene::from_file_with(std::path::Path::new(&scene_path()), &sets).unwrap();
    let mut sim = Simulation::new(scene).unwrap();
    let mut worst: f64 = 0.0;
    let s = sim
        .run(|m| {
            let e = &m.energies;
            let scale = e.kinetic.max(e.internal.abs()).max(e.external.abs());
            if m.step > 20 && scale > 0.0 {
                worst = worst.max(e.imbalance().abs() / scale);
            }
        })
        .unwrap();
    let r = s.results.iter().find(|r| r.name == "footing_load").unwrap().value;
    let weight = 2.0 * 1000.0 * 9.81; // both halves
    println!("heavy footing at rest: reaction {r:.1} N/m, weight {weight:.1} N/m, energy imbalance <= {worst:.2e}");
    assert!((r / weight - 1.0).abs() < 0.01, "reaction {r} against the weight {weight}");
    assert!(worst < 0.01, "energy imbalance {worst:e}");
}
