//! Shared by the FMU tests: packaging the FMU, the venv with fmpy, and the Rust co-simulation
//! the FMU is compared with.

#![allow(dead_code)]

use otm_core::cosim::CoSim;
use otm_footing::params::{resolve, Settings, Value};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

pub const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
pub const DIVISIONS: i32 = 8;

pub use otm_tests::target_dir;

/// Build the FMU with the one documented command (`cargo run --release -p otm-fmu --bin
/// package-fmu`: the FMU with the bridge), into the tests' temporary folder; once per test binary,
/// and not at all when the one there is fresh ([`is_fresh`]).
pub fn fmu() -> &'static Path {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| package(false))
}

/// The FMI 3.0 FMU that the same packaging writes beside [`fmu`] (`otm_footing_fmi3.fmu`).
pub fn fmu3() -> PathBuf {
    fmu().with_file_name("otm_footing_fmi3.fmu")
}

/// The lean FMU (`package-fmu --lean`), into the tests' temporary folder, as [`fmu`] does.
pub fn fmu_lean() -> &'static Path {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| package(true))
}

/// What an FMU is built from: the sources of the crates it links, the scenes it packs, the
/// manifests and the lock file.
const FMU_INPUTS: &[&str] = &[
    "core/src",
    "fmu/src",
    "bridge/src",
    "examples/scenes",
    "Cargo.toml",
    "Cargo.lock",
    "core/Cargo.toml",
    "fmu/Cargo.toml",
    "bridge/Cargo.toml",
];

/// Whether the FMU at `out` is newer than every one of [`FMU_INPUTS`]: then the test binaries
/// after the first one in a `cargo test` run use it as it is, instead of packaging it again
/// (each packaging relinks the bridged library twice, about 30 s on 2 cores).
fn is_fresh(out: &Path) -> bool {
    otm_tests::is_newer_than(out, Path::new(ROOT), FMU_INPUTS)
}

fn package(lean: bool) -> PathBuf {
    let out =
        Path::new(env!("CARGO_TARGET_TMPDIR")).join(if lean { "fmu-lean" } else { "fmu" }).join("otm_footing.fmu");
    if is_fresh(&out) && (lean || is_fresh(&out.with_file_name("otm_footing_fmi3.fmu"))) {
        eprintln!("using {}: newer than every source it is built from", out.display());
        return out;
    }
    let t = std::time::Instant::now();
    // package-fmu and the library it packs, built as the workspace's tests are
    // (`otm_tests::workspace_build`: why).
    let st = otm_tests::workspace_build()
        .args(["--bin", "package-fmu"])
        .env("CARGO_TARGET_DIR", target_dir())
        .current_dir(ROOT)
        .status()
        .expect("run cargo");
    assert!(st.success(), "building package-fmu failed: {st}");
    // (package-fmu leaves cargo's variables of this test out of its own build.)
    let mut c = std::process::Command::new(target_dir().join("release/package-fmu"));
    c.args(["--workspace-build", "--out"]).arg(&out);
    if lean {
        c.arg("--lean");
    }
    let st = c.env("CARGO_TARGET_DIR", target_dir()).current_dir(ROOT).status().expect("run package-fmu");
    assert!(st.success(), "package-fmu failed: {st}");
    eprintln!("packaged {} in {:.1} s", out.display(), t.elapsed().as_secs_f64());
    out
}

/// The Rust co-simulation of the FMU's default scene with `mesh.divisions = 8`, built from the
/// same overrides as the FMU builds (the FMU's own parameter mapping).
pub fn cosim() -> CoSim {
    let settings = Settings::default().with("mesh.divisions", Value::Integer(DIVISIONS));
    let b = resolve(&settings, Some(&Path::new(ROOT).join("examples/scenes"))).expect("default scene resolves");
    CoSim::from_toml_with(&b.text, &b.overrides).expect("default scene builds")
}

/// The co-simulation of the FMU's default scene at [`DIVISIONS`] run to `n h`, with its scene law
/// written to `path` as an fmpy input file: the row at `t_k = k h` holds the settlement that the
/// step from `t_k` reaches at its end (fmpy sets an input at the start of a step, and the FMU
/// reaches it at the end), so that `fmpy simulate` of it gives `otm run --cosim-step h`.
pub fn scene_law_input(h: f64, n: usize, path: &Path) -> CoSim {
    let settings = Settings::default().with("mesh.divisions", Value::Integer(DIVISIONS));
    let b = resolve(&settings, Some(&Path::new(ROOT).join("examples/scenes"))).expect("default scene resolves");
    let mut sets = b.overrides.clone();
    sets.push(("solver.end_time".into(), format!("{:?}", n as f64 * h)));
    let c = CoSim::from_toml_with(&b.text, &sets).expect("default scene builds");
    let law: String = std::iter::once("time,footing.settlement\n".to_string())
        .chain((0..=n).map(|k| format!("{:?},{:?}\n", k as f64 * h, c.law_input((k + 1).min(n) as f64 * h))))
        .collect();
    std::fs::write(path, law).expect("write the law");
    c
}

/// Rows of a CSV of numbers with a header.
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().expect("header").split(',').map(|s| s.trim().trim_matches('"').to_string()).collect();
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split(',').map(|v| v.trim().parse::<f64>().unwrap_or_else(|e| panic!("`{v}`: {e}"))).collect())
        .collect();
    (header, rows)
}

/// A venv under the target folder with fmpy 0.3.32 and numpy; installed by the test itself.
/// When pip cannot install them (no network, no PyPI) this fails loudly with the reason.
pub fn python() -> &'static Path {
    static PY: OnceLock<PathBuf> = OnceLock::new();
    PY.get_or_init(|| {
        otm_tests::venv(
            "fmpy-venv",
            &["fmpy==0.3.32", "numpy"],
            "import fmpy, numpy; assert fmpy.__version__ == '0.3.32', fmpy.__version__",
            "the FMU tests",
        )
    })
}

/// Largest difference between two series relative to the largest magnitude of `b`.
pub fn rel_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(f64::MIN_POSITIVE);
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max) / scale
}
