//! Undamped elastic vibration (BENCHMARKS.md `elastic_vibration`): a Neo-Hookean bar in its
//! first axial mode for 10 periods. The discrete energy balance E_kin + W_int - W_ext - E_kin0
//! must stay within 1% of the energy in the system, and the stored energy computed from the
//! strain-energy function must agree with the work of the internal forces.

use otm_core::run::Simulation;
use otm_core::scene::Scene;

#[test]
fn energy_drift_below_one_percent_over_ten_periods() {
    let text =
        std::fs::read_to_string(format!("{}/../examples/scenes/elastic_vibration.toml", env!("CARGO_MANIFEST_DIR")))
            .unwrap();
    for fbar in ["false", "true"] {
        let scene = Scene::from_toml_with(&text, &[("solver.fbar".into(), fbar.into())]).unwrap();
        let mut sim = Simulation::new(scene).unwrap();
        let e0 = sim.model.energies.kinetic;
        let s = sim.run(|_| {}).unwrap();
        let drift = s.results.iter().find(|r| r.name == "energy_drift").unwrap().value;
        let mech = sim.model.energies.kinetic + sim.model.stored_energy().unwrap();
        println!("fbar {fbar}: steps {} energy drift {drift:.3e}, mechanical energy {mech:.6} vs {e0:.6}", s.steps);
        assert!(drift < 0.01, "energy drift {drift}");
        assert!(((mech - e0) / e0).abs() < 0.01, "mechanical energy {mech} vs {e0}");
        // The tip did vibrate: amplitude A T / 2 pi = 1 m/s * 0.121 s / 2 pi = 19 mm (within 15%).
        let amp = s.results.iter().find(|r| r.name == "tip_displacement_x").unwrap().value;
        assert!((amp - 0.0193).abs() < 0.15 * 0.0193, "amplitude {amp}");
    }
}
