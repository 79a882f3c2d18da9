//! The serialised FMU state.
//!
//! `otm_core` keeps a state only in memory ([`otm_core::cosim::CoSim::save_state`]). The
//! serialised form therefore holds what the state is made from: the scene text, the overrides,
//! the FMU's settings and the history of the communication steps (driving input and target
//! time of every fmi2DoStep since initialisation). Deserialising rebuilds the model and replays
//! that history: the solver is deterministic (its parallel reductions run in a fixed order), so
//! the state comes back to the last bit, at the cost of recomputing the run.
//!
//! Layout (little endian): magic `OTMFMU2S`, format version (u32), GUID (string), phase (u8),
//! start time and last good time (f64 bits), the settings (count, then per variable a tag
//! 0 = real, 1 = integer, 2 = string, the value and a set flag), a flag for the built model
//! and then its source, text, overrides and warnings, and the history (count, then the driving input (settlement or load),
//! target, ok). Strings are a u64 length and UTF-8 bytes.

use crate::instance::{Fmu, Phase, StepRecord};
use crate::params::{Build, Settings, Value};

const MAGIC: &[u8; 8] = b"OTMFMU2S";
const VERSION: u32 = 1;

/// The content of a serialised state.
pub struct Decoded {
    pub phase: Phase,
    pub settings: Settings,
    pub start_time: f64,
    pub last_ok: f64,
    pub history: Vec<StepRecord>,
    pub build: Option<Build>,
}

struct W(Vec<u8>);

impl W {
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    fn str(&mut self, s: &str) {
        self.u64(s.len() as u64);
        self.0.extend_from_slice(s.as_bytes());
    }
}

struct R<'a>(&'a [u8]);

impl R<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        if self.0.len() < n {
            return Err(format!("truncated: {n} more bytes expected, {} left", self.0.len()));
        }
        let (a, b) = self.0.split_at(n);
        self.0 = b;
        Ok(a)
    }
    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take(1)?[0])
    }
    fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().expect("4 bytes")))
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().expect("8 bytes")))
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn len(&mut self) -> Result<usize, String> {
        let n = self.u64()?;
        if n > self.0.len() as u64 {
            return Err(format!("length {n} exceeds the {} bytes left", self.0.len()));
        }
        Ok(n as usize)
    }
    fn str(&mut self) -> Result<String, String> {
        let n = self.len()?;
        String::from_utf8(self.take(n)?.to_vec()).map_err(|e| format!("string not UTF-8: {e}"))
    }
}

pub fn encode(d: &Decoded) -> Vec<u8> {
    let mut w = W(Vec::new());
    w.0.extend_from_slice(MAGIC);
    w.u32(VERSION);
    w.str(&crate::description::guid());
    w.u8(d.phase as u8);
    w.f64(d.start_time);
    w.f64(d.last_ok);
    w.u64(d.settings.values.len() as u64);
    for (v, set) in d.settings.values.iter().zip(&d.settings.set) {
        match v {
            Value::Real(x) => {
                w.u8(0);
                w.f64(*x);
            }
            Value::Integer(x) => {
                w.u8(1);
                w.u32(*x as u32);
            }
            Value::String(s) => {
                w.u8(2);
                w.str(s);
            }
        }
        w.u8(*set as u8);
    }
    match &d.build {
        None => w.u8(0),
        Some(b) => {
            w.u8(1);
            w.str(&b.source);
            w.str(&b.text);
            w.u64(b.overrides.len() as u64);
            for (k, v) in &b.overrides {
                w.str(k);
                w.str(v);
            }
            w.u64(b.warnings.len() as u64);
            for s in &b.warnings {
                w.str(s);
            }
        }
    }
    w.u64(d.history.len() as u64);
    for s in &d.history {
        w.f64(s.input);
        w.f64(s.target);
        w.u8(s.ok as u8);
    }
    w.0
}

pub fn decode(bytes: &[u8]) -> Result<Decoded, String> {
    let mut r = R(bytes);
    if r.take(8)? != MAGIC {
        return Err("wrong magic".into());
    }
    let version = r.u32()?;
    if version != VERSION {
        return Err(format!("format version {version}, this FMU reads {VERSION}"));
    }
    let guid = r.str()?;
    if guid != crate::description::guid() {
        return Err(format!("saved by the FMU with GUID {guid}, this is {}", crate::description::guid()));
    }
    let phase = Fmu::phase_from_u8(r.u8()?).ok_or("unknown phase")?;
    let start_time = r.f64()?;
    let last_ok = r.f64()?;
    let mut settings = Settings::default();
    let n = r.u64()?;
    if n != settings.values.len() as u64 {
        return Err(format!("{n} variables, this FMU has {}", settings.values.len()));
    }
    for i in 0..settings.values.len() {
        let v = match (r.u8()?, &settings.values[i]) {
            (0, Value::Real(_)) => Value::Real(r.f64()?),
            (1, Value::Integer(_)) => Value::Integer(r.u32()? as i32),
            (2, Value::String(_)) => Value::String(r.str()?),
            (t, _) => return Err(format!("variable {i}: wrong type tag {t}")),
        };
        settings.values[i] = v;
        settings.set[i] = r.u8()? != 0;
    }
    let build = match r.u8()? {
        0 => None,
        _ => {
            let source = r.str()?;
            let text = r.str()?;
            let n = r.len()?;
            let mut overrides = Vec::with_capacity(n);
            for _ in 0..n {
                overrides.push((r.str()?, r.str()?));
            }
            let n = r.len()?;
            let mut warnings = Vec::with_capacity(n);
            for _ in 0..n {
                warnings.push(r.str()?);
            }
            Some(Build { source, text, overrides, warnings })
        }
    };
    let n = r.len()?;
    let mut history = Vec::with_capacity(n);
    for _ in 0..n {
        history.push(StepRecord { input: r.f64()?, target: r.f64()?, ok: r.u8()? != 0 });
    }
    if !r.0.is_empty() {
        return Err(format!("{} trailing bytes", r.0.len()));
    }
    Ok(Decoded { phase, settings, start_time, last_ok, history, build })
}
