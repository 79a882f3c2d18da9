//! Rerun recording saved to an `.rrd` file (no viewer): timelines `sim_time` (seconds) and `step`;
//! `footing/reaction` and `footing/settlement` scalar series every step; `soil/points` (2D points
//! coloured by the chosen field, blue low to red high over the range of that step) every field
//! step. Finishing flushes and disconnects the stream, which ends the SDK's threads.

use crate::frame::{Fields, Sample};
use crate::outputs::Sink;
use crate::BridgeError;
use std::path::Path;

/// The Rerun recorder.
pub struct RerunSink {
    rec: Option<rerun::RecordingStream>,
    color_by: String,
}

fn rerr(e: impl std::fmt::Display) -> BridgeError {
    BridgeError::Rerun(e.to_string())
}

/// Blue (0) through white-green to red (1).
fn ramp(s: f64) -> [u8; 4] {
    let s = if s.is_finite() { s.clamp(0.0, 1.0) } else { 0.0 };
    let c = |x: f64| (255.0 * x.clamp(0.0, 1.0)).round() as u8;
    [c(1.5 * s - 0.25), c(1.0 - (2.0 * s - 1.0).abs() * 0.6), c(1.25 - 1.5 * s), 255]
}

impl RerunSink {
    pub fn create(path: &Path, _scene: &str, color_by: &str) -> Result<Self, BridgeError> {
        crate::create_parent_dir(path)?;
        let rec = rerun::RecordingStreamBuilder::new("otm").save(path).map_err(rerr)?;
        Ok(Self { rec: Some(rec), color_by: color_by.to_string() })
    }

    fn set_time(rec: &rerun::RecordingStream, time: f64, step: u64) {
        rec.set_time_sequence("step", step as i64);
        rec.set_duration_secs("sim_time", time);
    }
}

impl Sink for RerunSink {
    fn name(&self) -> &'static str {
        "rerun"
    }

    fn sample(&mut self, s: &Sample) -> Result<(), BridgeError> {
        let Some(rec) = &self.rec else { return Ok(()) };
        Self::set_time(rec, s.time, s.step);
        rec.log("footing/reaction", &rerun::Scalars::single(s.reaction)).map_err(rerr)?;
        rec.log("footing/settlement", &rerun::Scalars::single(s.settlement)).map_err(rerr)
    }

    fn fields(&mut self, f: &Fields) -> Result<(), BridgeError> {
        let Some(rec) = &self.rec else { return Ok(()) };
        Self::set_time(rec, f.time, f.step);
        let v = f.point_field(&self.color_by);
        let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
        let span = if hi > lo { hi - lo } else { 1.0 };
        let colors: Vec<rerun::Color> = v.iter().map(|&x| rerun::Color::from(ramp((x - lo) / span))).collect();
        let points = rerun::Points2D::new(f.points.iter().map(|p| (p[0] as f32, p[1] as f32)))
            .with_colors(colors)
            .with_radii([0.02f32]);
        rec.log("soil/points", &points).map_err(rerr)?;
        let values: Vec<f64> = v.to_vec();
        rec.log(
            format!("soil/{}_max", self.color_by),
            &rerun::Scalars::single(values.iter().copied().fold(f64::MIN, f64::max)),
        )
        .map_err(rerr)
    }

    fn finish(&mut self) -> Result<(), BridgeError> {
        if let Some(rec) = self.rec.take() {
            rec.flush_blocking().map_err(rerr)?;
            rec.disconnect();
        }
        Ok(())
    }
}
