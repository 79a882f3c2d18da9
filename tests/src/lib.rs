//! Cross-crate tests live in `tests/tests/`; this library holds what several of them share.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The cargo target folder a test binary lives in (`<target>/<profile>/deps/test-xxx`).
pub fn target_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test binary path");
    exe.ancestors().nth(3).expect("<target>/<profile>/deps/<exe>").to_path_buf()
}

include!("cargo_run_env.rs");

/// A `cargo` command (`$CARGO`, else `cargo` on the path) without the variables that cargo set
/// for this test ([`is_cargo_run_env`]: why).
pub fn cargo() -> Command {
    let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    for (k, _) in std::env::vars_os() {
        if k.to_str().is_some_and(is_cargo_run_env) {
            c.env_remove(&k);
        }
    }
    c
}

/// A [`cargo`] with [`WORKSPACE_BUILD`]'s arguments, to which a test adds `--features` and targets.
pub fn workspace_build() -> Command {
    let mut c = cargo();
    c.args(WORKSPACE_BUILD);
    c
}

/// The newest modification time of a file at or under `p` (`None` when there is none).
pub fn newest(p: &Path) -> Option<std::time::SystemTime> {
    let m = std::fs::metadata(p).ok()?;
    if m.is_dir() {
        std::fs::read_dir(p).ok()?.filter_map(|e| newest(&e.ok()?.path())).max()
    } else {
        m.modified().ok()
    }
}

/// Whether the file `built` is newer than every file at or under `inputs` (paths relative to
/// the repository root `root`).
pub fn is_newer_than(built: &Path, root: &Path, inputs: &[&str]) -> bool {
    let Some(t) = std::fs::metadata(built).and_then(|m| m.modified()).ok() else { return false };
    inputs.iter().all(|i| newest(&root.join(i)).is_some_and(|s| s < t))
}

/// A Python venv `<target>/<name>` with `packages` installed by pip, returning its interpreter.
/// `ready` is a Python snippet that succeeds once the packages are importable (at the expected
/// versions); the venv is reused when it does. When the venv or pip fails (no python3 venv, no
/// PyPI) this panics with the reason: the tests that need the packages never skip.
pub fn venv(name: &str, packages: &[&str], ready: &str, who: &str) -> PathBuf {
    let venv = target_dir().join(name);
    let py = venv.join("bin/python");
    let is_ready = |py: &Path| Command::new(py).args(["-c", ready]).output().is_ok_and(|o| o.status.success());
    if !is_ready(&py) {
        let st = Command::new("python3").args(["-m", "venv"]).arg(&venv).status();
        assert!(
            st.as_ref().is_ok_and(|s| s.success()),
            "cannot create a Python venv at {} with `python3 -m venv` ({st:?}): {who} need python3 with venv",
            venv.display()
        );
        let o = Command::new(&py)
            .args(["-m", "pip", "install", "--disable-pip-version-check"])
            .args(packages)
            .output()
            .expect("run pip");
        assert!(
            o.status.success(),
            "FAILED to install {packages:?} with pip into {} (is PyPI reachable?): {who} need them and do not \
             skip.\n--- pip stdout\n{}\n--- pip stderr\n{}",
            venv.display(),
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(is_ready(&py), "{packages:?} are not importable after pip install");
    }
    py
}

/// The structural model of the Python co-simulation examples (examples/fmu/coupled_footing.py and
/// examples/bridge/spring_mass.py: same constants, same operations): a superstructure mass on a
/// spring and dashpot standing on a footing mass, stepped by symplectic Euler, for the tests that
/// run the same coupling in process.
pub mod structure {
    pub const M: f64 = 1.5e4;
    pub const K: f64 = 5.0e6;
    pub const M_F: f64 = 5.0e3;
    pub const G: f64 = 9.81;
    pub const T_R: f64 = 0.3;
    pub fn c() -> f64 {
        2.0 * 0.2 * (K * M).powf(0.5)
    }
    pub fn gravity(t: f64) -> f64 {
        G * (t / T_R).min(1.0)
    }
    pub fn step(t: f64, h: f64, s: [f64; 4], r: f64) -> [f64; 4] {
        let [us, vs, uf, vf] = s;
        let g = gravity(t);
        let spring = K * (us - uf) + c() * (vs - vf);
        let a_s = (M * g - spring) / M;
        let a_f = (M_F * g + spring - r) / M_F;
        let vs = vs + h * a_s;
        let vf = vf + h * a_f;
        [us + h * vs, vs, uf + h * vf, vf]
    }
}

/// The `footing_vm_slow_load` day as `otm run` computes it (the scene's own load law, one
/// quasi-static increment per hour): (settlement \[m, positive down\], reaction \[N/m\]) at each
/// hour. The FMU and C slow-loading examples are checked against it.
pub fn slow_load_scene_day(divisions: u32) -> Vec<(f64, f64)> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/scenes/footing_vm_slow_load.toml");
    let sets = [("mesh.divisions".to_string(), divisions.to_string())];
    let scene = otm_core::scene::Scene::from_file_with(&path, &sets).unwrap();
    assert_eq!(scene.output.history_every, 1, "one history row per increment");
    let mut sim = otm_core::run::Simulation::new(scene).unwrap();
    sim.run(|_| {}).unwrap();
    sim.history.iter().skip(1).map(|h| (-h.results[1], h.results[2])).collect()
}
