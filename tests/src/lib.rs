//! Cross-crate tests live in `tests/tests/`; this library holds what several of them share.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The cargo target folder a test binary lives in (`<target>/<profile>/deps/test-xxx`).
pub fn target_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test binary path");
    exe.ancestors().nth(3).expect("<target>/<profile>/deps/<exe>").to_path_buf()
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
