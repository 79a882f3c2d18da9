//! `otm replay RUN.mcap`: publish a recorded run over Zenoh again, at the recorded speed times a
//! factor (0: as fast as possible). `/otm/reaction` messages go to `otm/<run>/reaction` unchanged;
//! `/otm/points` (foxglove.PointCloud) are converted back to the `otm/<run>/fields` encoding (values
//! as recorded, in `f32` precision).

use crate::outputs::ZenohOptions;
use crate::zenoh_out::{open_session, zerr};
use crate::BridgeError;
use base64::Engine;
use std::path::Path;
use std::time::{Duration, Instant};
use zenoh::qos::CongestionControl;
use zenoh::Wait;

/// Messages published, per topic.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Replayed {
    pub reaction: usize,
    pub points: usize,
}

/// The `fields` payload of a recorded `foxglove.PointCloud`.
pub fn fields_from_point_cloud(pc: &serde_json::Value) -> Result<serde_json::Value, BridgeError> {
    let bad = |w: &str| BridgeError::Other(format!("/otm/points message: {w}"));
    let data = pc["data"].as_str().ok_or_else(|| bad("no data"))?;
    let bytes = base64::engine::general_purpose::STANDARD.decode(data).map_err(|e| bad(&e.to_string()))?;
    let stride = pc["point_stride"].as_u64().ok_or_else(|| bad("no point_stride"))? as usize;
    if stride != 20 || bytes.len() % stride != 0 {
        return Err(bad("expected records of 5 f32 (stride 20)"));
    }
    let f = |r: &[u8], i: usize| f32::from_le_bytes(r[4 * i..4 * i + 4].try_into().expect("4 bytes")) as f64;
    let (mut pos, mut p, mut e) = (Vec::new(), Vec::new(), Vec::new());
    for r in bytes.chunks_exact(stride) {
        pos.extend([f(r, 0), f(r, 1)]);
        p.push(f(r, 3));
        e.push(f(r, 4));
    }
    let b64 = |v: &[f64]| {
        base64::engine::general_purpose::STANDARD.encode(v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>())
    };
    let ts = &pc["timestamp"];
    let time = ts["sec"].as_f64().unwrap_or(0.0) + 1e-9 * ts["nsec"].as_f64().unwrap_or(0.0);
    Ok(serde_json::json!({
        "time": time, "step": serde_json::Value::Null, "n_points": p.len(),
        "positions": b64(&pos), "pressure": b64(&p), "plastic_strain": b64(&e),
    }))
}

/// Replay `path` over Zenoh. `speed` scales the recorded time (1: as recorded, 0: no waiting).
pub fn replay(path: &Path, o: &ZenohOptions, speed: f64) -> Result<Replayed, BridgeError> {
    let bytes = std::fs::read(path).map_err(BridgeError::io("reading", path))?;
    let session = open_session(o)?;
    let p = o.prefix();
    let declare = |k: String| {
        session.declare_publisher(k).congestion_control(CongestionControl::Block).wait().map_err(zerr("declaring"))
    };
    let (reaction, fields) = (declare(format!("{p}/reaction"))?, declare(format!("{p}/fields"))?);
    if o.wait_s > 0.0 {
        let start = Instant::now();
        while !reaction.matching_status().wait().map_err(zerr("matching status"))?.matching() {
            if start.elapsed().as_secs_f64() > o.wait_s {
                return Err(BridgeError::Zenoh(format!("no subscriber of {p}/reaction within {} s", o.wait_s)));
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let mut n = Replayed::default();
    let start = Instant::now();
    let mut t0 = None;
    for m in mcap::MessageStream::new(&bytes).map_err(|e| BridgeError::Mcap(e.to_string()))? {
        if crate::interrupted() {
            break;
        }
        let m = m.map_err(|e| BridgeError::Mcap(e.to_string()))?;
        let t = m.log_time as f64 * 1e-9;
        let t0 = *t0.get_or_insert(t);
        if speed > 0.0 {
            let due = Duration::from_secs_f64(((t - t0) / speed).max(0.0));
            if let Some(wait) = due.checked_sub(start.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        match m.channel.topic.as_str() {
            crate::mcap_out::REACTION_TOPIC => {
                reaction.put(m.data.into_owned()).wait().map_err(zerr("publishing"))?;
                n.reaction += 1;
            }
            crate::mcap_out::POINTS_TOPIC => {
                let pc: serde_json::Value =
                    serde_json::from_slice(&m.data).map_err(|e| BridgeError::Other(format!("/otm/points: {e}")))?;
                fields.put(fields_from_point_cloud(&pc)?.to_string()).wait().map_err(zerr("publishing"))?;
                n.points += 1;
            }
            _ => {}
        }
    }
    std::thread::sleep(Duration::from_millis(200));
    reaction.undeclare().wait().map_err(zerr("undeclaring"))?;
    fields.undeclare().wait().map_err(zerr("undeclaring"))?;
    session.close()?;
    Ok(n)
}
