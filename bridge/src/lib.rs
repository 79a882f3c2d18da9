//! `otm-bridge`: the outputs of a run (Zenoh, MCAP, Rerun, VTK) and the `otm` command line.
//!
//! A run opens only the outputs that its scene's `[output]` table or the command line names
//! ([`OutputConfig`]); a run that names none opens no Zenoh session and writes no file. Each output
//! is a cargo feature (all four on by default; `--no-default-features` builds a lean `otm`); a
//! build without one refuses that output with [`BridgeError::Unsupported`]. [`Outputs`] finishes every
//! file and closes every session when it is finished or dropped.
//!
//! # Encodings
//! * reaction sample ([`Sample`]), JSON: `{"time": s, "step": n, "settlement": m (positive down),
//!   "reaction": N/m (whole footing, positive up on the footing), "last": bool}`. Zenoh key
//!   `otm/<run>/reaction`, MCAP channel `/otm/reaction` (schema `otm.Reaction`, jsonschema).
//! * fields ([`Fields`]), Zenoh key `otm/<run>/fields`, JSON: `{"time", "step", "n_points",
//!   "positions", "pressure", "plastic_strain"}` where the three arrays are base64 of little-endian
//!   `f64`: positions interleaved `x0 y0 x1 y1 ...` \[m\], pressure \[Pa, positive in compression\],
//!   equivalent plastic strain \[1\]. MCAP channel `/otm/points`: `foxglove.PointCloud` (JSON,
//!   `data` base64 of little-endian `f32` records `x y z pressure plastic_strain`, stride 20).
//! * lockstep (`otm/<run>/step` queryable, [`lockstep`]): the query payload is JSON `{"time": s,
//!   "settlement": m}`; the reply is the [`Sample`] once the soil has reached that time.

pub mod cosim_out;
pub mod frame;
pub mod outputs;
pub mod vtk;

#[cfg(feature = "zenoh")]
pub mod lockstep;
#[cfg(feature = "mcap")]
pub mod mcap_out;
#[cfg(all(feature = "zenoh", feature = "mcap"))]
pub mod replay;
#[cfg(feature = "rerun")]
pub mod rerun_out;
#[cfg(feature = "zenoh")]
pub mod zenoh_out;

pub use cosim_out::CoSimOutputs;
pub use frame::{Fields, Footing, Sample};
pub use outputs::{OutputConfig, Outputs, ZenohOptions};

use thiserror::Error;

/// Why an output could not be opened, written or finished.
#[derive(Debug, Error)]
pub enum BridgeError {
    #[error(
        "output `{output}` was asked for, but this otm was built without the cargo feature `{feature}`: rebuild with \
         `cargo build --release -p otm-bridge --features {feature}` (or `--features full`)"
    )]
    Unsupported { output: &'static str, feature: &'static str },
    #[error("{what} {path}: {source}")]
    Io { what: &'static str, path: String, source: std::io::Error },
    #[error("MCAP: {0}")]
    Mcap(String),
    #[error("Zenoh: {0}")]
    Zenoh(String),
    #[error("Rerun: {0}")]
    Rerun(String),
    #[error("{0}")]
    Other(String),
}

impl BridgeError {
    /// The mapper of an I/O error on `path` while `what` ("creating", "writing", ...).
    pub(crate) fn io<'a>(what: &'static str, path: &'a std::path::Path) -> impl FnOnce(std::io::Error) -> Self + 'a {
        move |source| BridgeError::Io { what, path: path.display().to_string(), source }
    }
}

/// Create the folder that is to hold the file `path` (nothing for a bare file name).
#[cfg_attr(not(any(feature = "mcap", feature = "rerun")), allow(dead_code))]
pub(crate) fn create_parent_dir(path: &std::path::Path) -> Result<(), BridgeError> {
    match path.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(d) => std::fs::create_dir_all(d).map_err(BridgeError::io("creating", d)),
        None => Ok(()),
    }
}

/// Which output features this build has.
pub const FEATURES: &[(&str, bool)] = &[
    ("mcap", cfg!(feature = "mcap")),
    ("zenoh", cfg!(feature = "zenoh")),
    ("rerun", cfg!(feature = "rerun")),
    ("vtk", cfg!(feature = "vtk")),
];

/// Set by SIGINT (Ctrl-C) once [`install_interrupt`] was called; the run loops check it.
pub static INTERRUPTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Catch SIGINT: the first sets [`INTERRUPTED`] (the run stops after its step and finishes its
/// files); a second one exits at once with status 130.
pub fn install_interrupt() -> Result<(), BridgeError> {
    use std::sync::atomic::Ordering;
    ctrlc::set_handler(|| {
        if INTERRUPTED.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    })
    .map_err(|e| BridgeError::Other(format!("cannot install the SIGINT handler: {e}")))
}

/// Whether SIGINT came.
pub fn interrupted() -> bool {
    INTERRUPTED.load(std::sync::atomic::Ordering::SeqCst)
}
