//! The bridge's outputs (Zenoh, MCAP, Rerun, VTK) inside the FMU.
//!
//! The outputs a run opens are those of its scene's `[output]` table, where the string parameters
//! `output.zenoh_key`, `output.mcap` and `output.rerun` override their keys once the master set
//! them (set to "" they turn that output off; not set, the scene's value stands). Relative paths
//! are relative to the master's working folder. They open at fmi2ExitInitializationMode, which
//! publishes the initial state; every successful fmi2DoStep publishes one reaction sample (and
//! the fields when `fields_every` steps of the solver have passed); the sample of the step that
//! reaches the stop time of fmi2SetupExperiment has `"last": true`, and when the master ends
//! before it, fmi2Terminate publishes the state of the last step again with `"last": true`.
//! fmi2Terminate, fmi2Reset and fmi2FreeInstance finish them (files flushed and closed, sessions
//! closed); fmi2FreeInstance also stops Zenoh's threads when no other instance has a session
//! open, so that no thread outlives it. A sample's `time` is the FMU's time (startTime plus
//! the soil's time).
//!
//! The lean build (without the cargo feature `bridge`) links none of it and refuses, at
//! fmi2ExitInitializationMode with a logged message, a run that names an output.

use crate::params::Settings;
use crate::vars::vr;
use otm_core::scene::OutputSpec;

/// The scene's `[output]` table with the `output.*` parameters the master set.
pub fn spec(settings: &Settings, scene: &OutputSpec) -> OutputSpec {
    let mut o = scene.clone();
    for (r, key) in [(vr::ZENOH_KEY, &mut o.zenoh_key), (vr::MCAP, &mut o.mcap), (vr::RERUN, &mut o.rerun)] {
        let (v, set) = settings.string_set(r);
        if set {
            *key = v.trim().to_string();
        }
    }
    o
}

/// The outputs `o` names: (where it is named, its value, what it is).
pub fn named(settings: &Settings, o: &OutputSpec) -> Vec<(String, String, &'static str)> {
    let from = |r: u32, key: &str| {
        let param = crate::vars::find(crate::vars::Type::String, r).expect("in the table").1.name;
        if settings.string_set(r).1 {
            param.to_string()
        } else {
            format!("the scene's [output] {key}")
        }
    };
    let mut v = Vec::new();
    for (name, value, what) in [
        (from(vr::ZENOH_KEY, "zenoh_key"), &o.zenoh_key, "Zenoh publishing"),
        (from(vr::MCAP, "mcap"), &o.mcap, "MCAP recording"),
        (from(vr::RERUN, "rerun"), &o.rerun, "Rerun recording"),
        ("the scene's [output] vtk".to_string(), &o.vtk, "VTK output"),
    ] {
        if !value.trim().is_empty() {
            v.push((name, value.clone(), what));
        }
    }
    v
}

/// Why the lean FMU cannot open the outputs of `o` (None when it names none).
pub fn lean_refusal(settings: &Settings, o: &OutputSpec) -> Option<String> {
    let (name, value, what) = named(settings, o).into_iter().next()?;
    Some(format!(
        "{name} = \"{value}\": this is the lean otm_footing FMU, built without the cargo feature `bridge` (no Zenoh, \
         MCAP, Rerun or VTK code), so it cannot serve {what}: use the FMU that `cargo run --release -p otm-fmu --bin \
         package-fmu` builds (with the bridge), or leave the output empty"
    ))
}

/// Open the outputs of `spec` for `cosim`, publishing the initial state at FMU time `time`.
#[cfg(feature = "bridge")]
pub fn open(
    spec: &OutputSpec,
    cosim: &otm_core::cosim::CoSim,
    time: f64,
) -> Result<Option<otm_bridge::CoSimOutputs>, String> {
    let cfg = otm_bridge::OutputConfig::from_spec(spec);
    otm_bridge::CoSimOutputs::open(&cfg, cosim, time).map_err(|e| format!("opening the outputs: {e}"))
}
