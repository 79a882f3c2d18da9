//! MCAP recording: channel `/otm/reaction` (JSON, schema `otm.Reaction`) every step and channel
//! `/otm/points` (JSON `foxglove.PointCloud`, self-contained jsonschema) every field step. Message
//! log and publish times are the simulation time in nanoseconds. The file is finished (summary,
//! footer) on [`Sink::finish`], which [`crate::Outputs`] calls at the end, on error and on SIGINT.

use crate::frame::{Fields, Sample};
use crate::outputs::Sink;
use crate::BridgeError;
use base64::Engine;
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Topic of the reaction samples.
pub const REACTION_TOPIC: &str = "/otm/reaction";
/// Topic of the material points.
pub const POINTS_TOPIC: &str = "/otm/points";

/// JSON schema of [`Sample`].
pub fn reaction_schema() -> serde_json::Value {
    serde_json::json!({
        "title": "otm.Reaction",
        "description": "Footing of an otm run at one step",
        "type": "object",
        "properties": {
            "time": {"type": "number", "description": "simulation time [s]"},
            "step": {"type": "integer", "description": "solver step"},
            "settlement": {"type": "number", "description": "footing settlement [m, positive down]"},
            "reaction": {"type": "number", "description": "footing reaction [N/m, whole footing, positive up]"},
            "last": {"type": "boolean", "description": "last sample of the run"}
        },
        "required": ["time", "step", "settlement", "reaction"]
    })
}

/// Foxglove's `foxglove.PointCloud`, with its nested types inlined (no `$ref`).
pub fn point_cloud_schema() -> serde_json::Value {
    let vec3 = serde_json::json!({"type": "object", "properties": {
        "x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}});
    serde_json::json!({
        "title": "foxglove.PointCloud",
        "description": "A collection of N-dimensional points, which may contain additional fields with information like normals, intensity, etc.",
        "type": "object",
        "properties": {
            "timestamp": {"type": "object", "title": "time", "properties": {
                "sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}}},
            "frame_id": {"type": "string"},
            "pose": {"type": "object", "title": "foxglove.Pose", "properties": {
                "position": vec3,
                "orientation": {"type": "object", "title": "foxglove.Quaternion", "properties": {
                    "x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}, "w": {"type": "number"}}}}},
            "point_stride": {"type": "integer", "minimum": 0},
            "fields": {"type": "array", "items": {"type": "object", "title": "foxglove.PackedElementField", "properties": {
                "name": {"type": "string"},
                "offset": {"type": "integer", "minimum": 0},
                "type": {"title": "foxglove.NumericType", "oneOf": [
                    {"title": "UNKNOWN", "const": 0}, {"title": "UINT8", "const": 1}, {"title": "INT8", "const": 2},
                    {"title": "UINT16", "const": 3}, {"title": "INT16", "const": 4}, {"title": "UINT32", "const": 5},
                    {"title": "INT32", "const": 6}, {"title": "FLOAT32", "const": 7}, {"title": "FLOAT64", "const": 8}]}}}},
            "data": {"type": "string", "contentEncoding": "base64"}
        }
    })
}

/// The `foxglove.PointCloud` message of the material points: records of `f32` x y z pressure
/// plastic_strain (stride 20 bytes), base64.
pub fn point_cloud(f: &Fields) -> serde_json::Value {
    let mut data = Vec::with_capacity(20 * f.points.len());
    for i in 0..f.points.len() {
        for v in [f.points[i][0], f.points[i][1], 0.0, f.pressure[i], f.plastic_strain[i]] {
            data.extend_from_slice(&(v as f32).to_le_bytes());
        }
    }
    let field = |name: &str, offset: u32| serde_json::json!({"name": name, "offset": offset, "type": 7});
    let ns = (f.time * 1e9).round() as u64;
    serde_json::json!({
        "timestamp": {"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000},
        "frame_id": "soil",
        "pose": {"position": {"x": 0.0, "y": 0.0, "z": 0.0}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
        "point_stride": 20,
        "fields": [field("x", 0), field("y", 4), field("z", 8), field("pressure", 12), field("plastic_strain", 16)],
        "data": base64::engine::general_purpose::STANDARD.encode(data),
    })
}

type Writer = mcap::Writer<BufWriter<std::fs::File>>;

/// The MCAP writer.
pub struct McapSink {
    path: PathBuf,
    w: Option<Writer>,
    reaction: u16,
    points: u16,
    seq: u32,
}

fn err(e: mcap::McapError) -> BridgeError {
    BridgeError::Mcap(e.to_string())
}

impl McapSink {
    pub fn create(path: &Path, scene: &str) -> Result<Self, BridgeError> {
        crate::create_parent_dir(path)?;
        let f = std::fs::File::create(path).map_err(BridgeError::io("creating", path))?;
        let mut w = mcap::WriteOptions::new()
            .compression(None)
            .profile("")
            .library(concat!("otm-bridge ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(f))
            .map_err(err)?;
        let rs = w.add_schema("otm.Reaction", "jsonschema", reaction_schema().to_string().as_bytes()).map_err(err)?;
        let ps = w
            .add_schema("foxglove.PointCloud", "jsonschema", point_cloud_schema().to_string().as_bytes())
            .map_err(err)?;
        let meta = BTreeMap::from([("scene".to_string(), scene.to_string())]);
        let reaction = w.add_channel(rs, REACTION_TOPIC, "json", &meta).map_err(err)?;
        let points = w.add_channel(ps, POINTS_TOPIC, "json", &meta).map_err(err)?;
        Ok(Self { path: path.to_path_buf(), w: Some(w), reaction, points, seq: 0 })
    }

    fn write(&mut self, channel_id: u16, time: f64, data: &[u8]) -> Result<(), BridgeError> {
        let Some(w) = self.w.as_mut() else { return Ok(()) };
        let ns = (time * 1e9).round() as u64;
        self.seq += 1;
        let header = mcap::records::MessageHeader { channel_id, sequence: self.seq, log_time: ns, publish_time: ns };
        w.write_to_known_channel(&header, data).map_err(err)
    }
}

impl Sink for McapSink {
    fn name(&self) -> &'static str {
        "mcap"
    }

    fn sample(&mut self, s: &Sample) -> Result<(), BridgeError> {
        let data = serde_json::to_vec(s).map_err(|e| BridgeError::Other(e.to_string()))?;
        self.write(self.reaction, s.time, &data)
    }

    fn fields(&mut self, f: &Fields) -> Result<(), BridgeError> {
        let data = serde_json::to_vec(&point_cloud(f)).map_err(|e| BridgeError::Other(e.to_string()))?;
        self.write(self.points, f.time, &data)
    }

    fn finish(&mut self) -> Result<(), BridgeError> {
        if let Some(mut w) = self.w.take() {
            w.finish().map_err(|e| BridgeError::Mcap(format!("finishing {}: {e}", self.path.display())))?;
            use std::io::Write;
            w.into_inner().flush().map_err(BridgeError::io("flushing", &self.path))?;
        }
        Ok(())
    }
}
