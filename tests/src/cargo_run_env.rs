/// Whether `name` is one of the variables cargo sets for the program it runs (a test, `cargo
/// run`): the package's name and version, its manifest folder, `OUT_DIR`, and so on. A nested
/// `cargo` must not inherit them: build scripts track some (ring's tracks `CARGO_PKG_NAME` and
/// `CARGO_MANIFEST_DIR`), so a cargo started with them sees them changed since the build from the
/// shell, reruns those build scripts and rebuilds everything above them (ring, then Rerun's client
/// and `otm`: 90 to 110 s on 2 cores, and again in the next build from the shell).
///
/// One source for the tests (`otm_tests::cargo`) and `package-fmu`, which includes this file
/// (otm-fmu cannot depend on otm-tests).
pub fn is_cargo_run_env(name: &str) -> bool {
    ["CARGO_PKG_", "CARGO_MANIFEST_", "CARGO_BIN_EXE_"].iter().any(|p| name.starts_with(p))
        || matches!(
            name,
            "CARGO_CRATE_NAME"
                | "CARGO_BIN_NAME"
                | "CARGO_PRIMARY_PACKAGE"
                | "CARGO_TARGET_TMPDIR"
                | "CARGO_RUSTC_CURRENT_DIR"
                | "OUT_DIR"
        )
}
