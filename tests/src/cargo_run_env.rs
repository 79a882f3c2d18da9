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

/// The `cargo` arguments of a build that resolves the dependencies' features as the `cargo test
/// --workspace --release` that runs the tests does: every member, and a dev target (the examples),
/// so that the dev-dependencies' features are in, and the build reuses the test build's
/// dependencies. A build of fewer packages or of no dev target resolves shared dependencies (libc,
/// log, regex-syntax, typenum, getrandom, ...) with fewer features, and cargo then compiles
/// everything above them again, Rerun's and Zenoh's stacks included: about 20 min cold on 2 cores.
///
/// One source for `otm_tests::workspace_build` and `package-fmu --workspace-build`.
pub const WORKSPACE_BUILD: [&str; 5] = ["build", "--release", "--workspace", "--lib", "--examples"];
