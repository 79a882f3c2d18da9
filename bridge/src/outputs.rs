//! [`Outputs`]: the outputs a run opened, fed with every step.

use crate::frame::{Fields, Footing, Sample};
use crate::BridgeError;
use otm_core::integrator::Model;
use otm_core::scene::{OutputSpec, Scene};
use std::path::PathBuf;

/// Zenoh session settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ZenohOptions {
    /// Run name: keys `otm/<key>/reaction`, `otm/<key>/fields`, `otm/<key>/step`.
    pub key: String,
    /// Endpoints to listen on; empty with no `connect` means `tcp/127.0.0.1:7447`.
    pub listen: Vec<String>,
    pub connect: Vec<String>,
    /// Multicast scouting (off by default).
    pub multicast: bool,
    /// Seconds to wait before the first step for a subscriber of `reaction`.
    pub wait_s: f64,
    /// Session mode: "peer", or "client" (connects to the router(s) of `connect`, listens on
    /// nothing; see [`crate::lockstep`] for a lost router).
    pub mode: String,
}

impl ZenohOptions {
    pub fn prefix(&self) -> String {
        format!("otm/{}", self.key)
    }
}

/// Which outputs a run opens.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct OutputConfig {
    pub mcap: Option<PathBuf>,
    pub zenoh: Option<ZenohOptions>,
    pub rerun: Option<PathBuf>,
    pub vtk: Option<PathBuf>,
    /// Fields every this many steps (0: first and last only).
    pub fields_every: u64,
    /// Point field colouring the Rerun points.
    pub color_by: String,
}

fn non_empty(s: &str) -> Option<String> {
    (!s.trim().is_empty()).then(|| s.trim().to_string())
}

impl OutputConfig {
    /// The outputs named by a scene's `[output]` table.
    pub fn from_spec(o: &OutputSpec) -> Self {
        Self {
            mcap: non_empty(&o.mcap).map(PathBuf::from),
            zenoh: non_empty(&o.zenoh_key).map(|key| ZenohOptions {
                key,
                listen: o.zenoh_listen.clone(),
                connect: o.zenoh_connect.clone(),
                multicast: o.zenoh_multicast,
                wait_s: o.zenoh_wait_s,
                mode: o.zenoh_mode.clone(),
            }),
            rerun: non_empty(&o.rerun).map(PathBuf::from),
            vtk: non_empty(&o.vtk).map(PathBuf::from),
            fields_every: o.fields_every,
            color_by: o.color_by.clone(),
        }
    }

    /// Whether no output is named.
    pub fn is_empty(&self) -> bool {
        self.mcap.is_none() && self.zenoh.is_none() && self.rerun.is_none() && self.vtk.is_none()
    }

    /// Every output with whether this build serves it (its cargo feature), in the order mcap,
    /// zenoh, rerun, vtk.
    const FEATURES: [(&'static str, bool); 4] = [
        ("mcap", cfg!(feature = "mcap")),
        ("zenoh", cfg!(feature = "zenoh")),
        ("rerun", cfg!(feature = "rerun")),
        ("vtk", cfg!(feature = "vtk")),
    ];

    /// The outputs this build serves (its cargo features), in the order mcap, zenoh, rerun, vtk.
    pub fn built() -> Vec<&'static str> {
        Self::FEATURES.into_iter().filter_map(|(n, on)| on.then_some(n)).collect()
    }

    /// Refuse the outputs this build cannot serve.
    pub fn check_features(&self) -> Result<(), BridgeError> {
        let asked = [self.mcap.is_some(), self.zenoh.is_some(), self.rerun.is_some(), self.vtk.is_some()];
        for ((name, built), asked) in Self::FEATURES.into_iter().zip(asked) {
            if asked && !built {
                return Err(BridgeError::Unsupported { output: name, feature: name });
            }
        }
        Ok(())
    }
}

/// One output.
pub trait Sink: Send {
    /// Every step.
    fn sample(&mut self, s: &Sample) -> Result<(), BridgeError>;
    /// Every `fields_every` steps, the first and the last.
    fn fields(&mut self, f: &Fields) -> Result<(), BridgeError>;
    /// Finish files, stop threads, close sessions. Called once.
    fn finish(&mut self) -> Result<(), BridgeError>;
    fn name(&self) -> &'static str;
}

/// The outputs of a run. Dropping it finishes them (errors then are printed to stderr).
pub struct Outputs {
    sinks: Vec<Box<dyn Sink>>,
    footing: Option<Footing>,
    fields_every: u64,
    error: Option<BridgeError>,
    finished: bool,
    /// Seconds spent in the outputs so far (for the cost measurements).
    pub seconds: f64,
}

impl Outputs {
    /// Open the outputs of `cfg` for a run of `scene` (its model built as `model`).
    pub fn open(cfg: &OutputConfig, scene: &Scene, model: &Model) -> Result<Self, BridgeError> {
        cfg.check_features()?;
        let footing = Footing::of(scene, model);
        #[allow(unused_mut)] // pushed to only by the output features
        let mut sinks: Vec<Box<dyn Sink>> = Vec::new();
        #[cfg(feature = "mcap")]
        if let Some(p) = &cfg.mcap {
            sinks.push(Box::new(crate::mcap_out::McapSink::create(p, &scene.name)?));
        }
        #[cfg(feature = "zenoh")]
        if let Some(z) = &cfg.zenoh {
            sinks.push(Box::new(crate::zenoh_out::ZenohSink::open(z)?));
        }
        #[cfg(feature = "rerun")]
        if let Some(p) = &cfg.rerun {
            sinks.push(Box::new(crate::rerun_out::RerunSink::create(p, scene, model, &cfg.color_by)?));
        }
        #[cfg(feature = "vtk")]
        if let Some(d) = &cfg.vtk {
            sinks.push(Box::new(crate::vtk::VtkSink::create(d)?));
        }
        Ok(Self { sinks, footing, fields_every: cfg.fields_every, error: None, finished: false, seconds: 0.0 })
    }

    /// Whether any output is open.
    pub fn is_empty(&self) -> bool {
        self.sinks.is_empty()
    }

    /// Whether step `step` carries fields.
    pub fn fields_due(&self, step: u64, last: bool) -> bool {
        step == 0 || last || (self.fields_every > 0 && step.is_multiple_of(self.fields_every))
    }

    /// Publish the model after a step (`last`: the final step of the run). A failing output is
    /// closed and its first error kept for [`finish`](Self::finish); the others go on.
    pub fn observe(&mut self, m: &Model, last: bool) -> Option<Sample> {
        if self.sinks.is_empty() {
            return None;
        }
        // A scene without a footing (the Taylor bar, Cook's membrane) publishes fields only.
        let sample = self.footing.as_ref().map(|f| f.sample(m, last));
        let fields = self.fields_due(m.step, last).then(|| Fields::of(m));
        self.publish_parts(sample.as_ref(), fields.as_ref());
        sample
    }

    /// Publish a sample (and fields) computed elsewhere (the lockstep server).
    pub fn publish(&mut self, sample: &Sample, fields: Option<&Fields>) {
        self.publish_parts(Some(sample), fields);
    }

    fn publish_parts(&mut self, sample: Option<&Sample>, fields: Option<&Fields>) {
        if sample.is_none() && fields.is_none() {
            return;
        }
        let t = std::time::Instant::now();
        let mut failed = Vec::new();
        for (i, s) in self.sinks.iter_mut().enumerate() {
            let r = sample.map_or(Ok(()), |x| s.sample(x)).and_then(|_| fields.map_or(Ok(()), |f| s.fields(f)));
            if let Err(e) = r {
                eprintln!("otm: output {} failed and is closed: {e}", s.name());
                failed.push(i);
                self.error.get_or_insert(e);
            }
        }
        for i in failed.into_iter().rev() {
            let mut s = self.sinks.remove(i);
            let _ = s.finish();
        }
        self.seconds += t.elapsed().as_secs_f64();
    }

    /// The first error of an output so far (that output is closed; the others go on). It is
    /// also the error [`finish`](Self::finish) returns.
    pub fn first_error(&self) -> Option<&BridgeError> {
        self.error.as_ref()
    }

    /// The names of the outputs open now.
    pub fn names(&self) -> Vec<&'static str> {
        self.sinks.iter().map(|s| s.name()).collect()
    }

    /// The footing, when the scene has one.
    pub fn footing(&self) -> Option<&Footing> {
        self.footing.as_ref()
    }

    /// Finish every output; the first error of the run or of finishing.
    pub fn finish(&mut self) -> Result<(), BridgeError> {
        if self.finished {
            return Ok(());
        }
        self.finished = true;
        for s in &mut self.sinks {
            if let Err(e) = s.finish() {
                self.error.get_or_insert(e);
            }
        }
        self.sinks.clear();
        match self.error.take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

impl Drop for Outputs {
    fn drop(&mut self) {
        if let Err(e) = self.finish() {
            eprintln!("otm: finishing the outputs: {e}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> Scene {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/scenes/footing_vm.toml");
        Scene::from_file_with(std::path::Path::new(path), &[("mesh.divisions".into(), "4".into())]).unwrap()
    }

    #[test]
    fn a_scene_that_names_no_output_opens_none() {
        let s = scene();
        let cfg = OutputConfig::from_spec(&s.output);
        assert!(cfg.is_empty());
        let m = s.build().unwrap();
        let mut o = Outputs::open(&cfg, &s, &m).unwrap();
        assert!(o.is_empty());
        assert_eq!(o.observe(&m, false), None);
        o.finish().unwrap();
    }

    #[test]
    fn outputs_come_from_the_output_table_and_missing_features_are_refused() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/scenes/footing_vm.toml");
        let sets = [("output.zenoh_key".to_string(), "demo".to_string()), ("output.mcap".into(), "a.mcap".into())];
        let s = Scene::from_file_with(std::path::Path::new(path), &sets).unwrap();
        let cfg = OutputConfig::from_spec(&s.output);
        assert_eq!(cfg.zenoh.as_ref().unwrap().prefix(), "otm/demo");
        assert_eq!(cfg.mcap.as_deref(), Some(std::path::Path::new("a.mcap")));
        let built = cfg!(feature = "zenoh") && cfg!(feature = "mcap");
        match cfg.check_features() {
            Ok(()) => assert!(built),
            Err(e) => assert!(!built && e.to_string().contains("cargo feature"), "{e}"),
        }
        let bad = [("output.color_by".to_string(), "nope".to_string())];
        let e = Scene::from_file_with(std::path::Path::new(path), &bad).unwrap_err().to_string();
        assert!(e.contains("output.color_by"), "{e}");
    }

    #[cfg(feature = "vtk")]
    #[test]
    fn a_scene_without_a_footing_writes_fields_only() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/scenes/taylor_bar.toml");
        let dir = std::env::temp_dir().join(format!("otm-nofooting-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let sets = [("mesh.divisions".to_string(), "2".to_string()), ("output.vtk".into(), dir.display().to_string())];
        let s = Scene::from_file_with(std::path::Path::new(path), &sets).unwrap();
        let m = s.build().unwrap();
        let mut o = Outputs::open(&OutputConfig::from_spec(&s.output), &s, &m).unwrap();
        assert!(o.footing().is_none());
        assert_eq!(o.observe(&m, true), None, "no footing, no reaction sample");
        o.finish().unwrap();
        let pvd = std::fs::read_to_string(dir.join("points.pvd")).unwrap();
        assert!(pvd.contains("points_000000.vtu"), "{pvd}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
