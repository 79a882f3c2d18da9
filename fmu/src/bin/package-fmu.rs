//! Build the FMUs: `cargo run --release -p otm-fmu --bin package-fmu [-- --lean] [--fmi 2|3|both]
//! [--out PATH]`.
//!
//! One library serves both FMI versions (it exports the fmi2 and the fmi3 functions). `--fmi 2`
//! packs `otm_footing.fmu` (FMI 2.0, `binaries/linux64/`), `--fmi 3` packs `otm_footing_fmi3.fmu`
//! (FMI 3.0, `binaries/x86_64-linux/`), and `--fmi both` (the default) packs the two. `--out PATH`
//! names the FMU of a single version; with both it names the FMI 2.0 one, and the FMI 3.0 one goes
//! beside it as `<stem>_fmi3.fmu`. Each FMU is written to a temporary file and renamed into
//! place, so that a failed run never leaves a half-written FMU.
//!
//! Builds the shared library (`cargo build --release -p otm-fmu --lib --features bridge`, with the
//! cargo that runs this program; with `--lean` without the bridge; with `--workspace-build` as
//! `cargo build --release --workspace --lib --examples [--features otm-fmu/bridge]`, the feature
//! resolution of `cargo test --workspace --release`, which the tests use so that the library
//! shares the test build's dependencies instead of compiling Rerun's and Zenoh's stacks again),
//! generates
//! `modelDescription.xml` and `documentation/index.html` from the variable table, and zips them
//! with `binaries/linux64/otm_footing.so` and every scene of `examples/scenes/` under
//! `resources/`. The FMU lands in `<cargo target dir>/fmu/otm_footing.fmu` (the lean one in
//! `<cargo target dir>/fmu/lean/otm_footing.fmu`; the modelIdentifier is `otm_footing` in both)
//! unless `--out` says otherwise. The library is packed with its debug information stripped when
//! binutils' `strip` is on the PATH. Both builds write the same `release/libotm_footing.so`: a lock
//! file keeps two packagers from interleaving build and copy.

use anyhow_free::*;
use otm_footing::description::{documentation, model_description, model_description_fmi3, MODEL_IDENTIFIER};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use zip::write::SimpleFileOptions;

mod anyhow_free {
    pub type Result<T> = std::result::Result<T, String>;
    pub fn ctx<T, E: std::fmt::Display>(r: std::result::Result<T, E>, what: &str) -> Result<T> {
        r.map_err(|e| format!("{what}: {e}"))
    }
}

include!("../../../tests/src/cargo_run_env.rs");

fn main() {
    if let Err(e) = run() {
        eprintln!("package-fmu: error: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut out: Option<PathBuf> = None;
    let mut lean = false;
    let mut workspace_build = false;
    let mut versions: Vec<u8> = vec![2, 3];
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => out = Some(PathBuf::from(it.next().ok_or("--out needs a path")?)),
            "--lean" => lean = true,
            "--workspace-build" => workspace_build = true,
            "--fmi" => {
                versions = match it.next().map(String::as_str) {
                    Some("2") => vec![2],
                    Some("3") => vec![3],
                    Some("both") => vec![2, 3],
                    v => return Err(format!("--fmi {}: expected 2, 3 or both", v.unwrap_or("(nothing)"))),
                }
            }
            "-h" | "--help" => {
                println!(
                    "package-fmu [--lean] [--fmi 2|3|both] [--out PATH] [--workspace-build]: build \
                     {MODEL_IDENTIFIER}.fmu (FMI 2.0) and {MODEL_IDENTIFIER}_fmi3.fmu (FMI 3.0) with the bridge (Zenoh, \
                     MCAP, Rerun, VTK outputs), or with --lean without it; --workspace-build builds the library with \
                     every library and example of the workspace (the features of a workspace test build)"
                );
                return Ok(());
            }
            other => return Err(format!("unknown argument `{other}` (try --help)")),
        }
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    // This program is <target>/release/package-fmu; the library is built beside it.
    let exe = ctx(std::env::current_exe(), "locating package-fmu")?;
    let profile_dir = exe.parent().ok_or("package-fmu has no folder")?.to_path_buf();
    let target_dir = profile_dir.parent().ok_or("the profile folder has no parent")?.to_path_buf();
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut args =
        if workspace_build { WORKSPACE_BUILD.to_vec() } else { vec!["build", "--release", "-p", "otm-fmu", "--lib"] };
    if !lean {
        args.extend(["--features", if workspace_build { "otm-fmu/bridge" } else { "bridge" }]);
    }
    let lock_dir = target_dir.join("fmu");
    ctx(std::fs::create_dir_all(&lock_dir), &format!("creating {}", lock_dir.display()))?;
    let lock = ctx(std::fs::File::create(lock_dir.join(".package.lock")), "creating the lock file")?;
    // SAFETY: flock on a file descriptor we own; released when `lock` is closed.
    if unsafe { libc::flock(std::os::fd::AsRawFd::as_raw_fd(&lock), libc::LOCK_EX) } != 0 {
        return Err(format!("locking {}: {}", lock_dir.display(), std::io::Error::last_os_error()));
    }
    // The lean and the bridged build write the same release/ and deps/ libotm_footing.so: remove
    // both so that cargo links the one asked for (a missing output makes its unit dirty), and
    // check what came out.
    let so = target_dir.join("release").join(format!("lib{MODEL_IDENTIFIER}.so"));
    for p in [so.clone(), target_dir.join("release/deps").join(format!("lib{MODEL_IDENTIFIER}.so"))] {
        if p.exists() {
            ctx(std::fs::remove_file(&p), &format!("removing {}", p.display()))?;
        }
    }
    let t = std::time::Instant::now();
    let mut build = Command::new(&cargo);
    // Not with the variables `cargo run` set for this program (`is_cargo_run_env`: why).
    for (k, _) in std::env::vars_os() {
        if k.to_str().is_some_and(is_cargo_run_env) {
            build.env_remove(&k);
        }
    }
    let status = ctx(
        build.args(&args).env("CARGO_TARGET_DIR", &target_dir).current_dir(&root).status(),
        &format!("running {cargo} build"),
    )?;
    if !status.success() {
        return Err(format!("{cargo} {} failed ({status})", args.join(" ")));
    }
    if !so.is_file() {
        return Err(format!("{} was not built", so.display()));
    }
    // The release profile keeps line tables (263 MB with the bridge): the FMU gets a copy with
    // the debug information stripped (`strip --strip-debug`, symbols kept; 22 MB) when binutils'
    // strip is there, else the library as built.
    let stripped = target_dir.join("fmu").join(format!("lib{MODEL_IDENTIFIER}.stripped.so"));
    let strip_ok = Command::new("strip")
        .arg("--strip-debug")
        .arg("-o")
        .arg(&stripped)
        .arg(&so)
        .status()
        .is_ok_and(|s| s.success());
    let packed = if strip_ok { &stripped } else { &so };
    let binary = ctx(std::fs::read(packed), &format!("reading {}", packed.display()))?;
    let _ = std::fs::remove_file(&stripped);
    drop(lock);
    // Zenoh's transport code names its source files (panic locations, line tables).
    let needle = b"/zenoh-transport-";
    let bridged = binary.windows(needle.len()).any(|w| w == needle);
    if bridged == lean {
        return Err(format!(
            "{} is {} but the {} build was asked for",
            so.display(),
            if bridged { "bridged" } else { "lean" },
            if lean { "lean" } else { "bridged" }
        ));
    }
    let build_s = t.elapsed().as_secs_f64();

    let scenes_dir = root.join("examples/scenes");
    let mut scenes: Vec<PathBuf> = ctx(std::fs::read_dir(&scenes_dir), &format!("reading {}", scenes_dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    scenes.sort();
    let names: Vec<String> =
        scenes.iter().filter_map(|p| p.file_stem().and_then(|s| s.to_str()).map(str::to_string)).collect();
    if !names.iter().any(|n| n == "footing_dp") {
        return Err("the default scene examples/scenes/footing_dp.toml is missing".into());
    }

    let fmu_dir = if lean { target_dir.join("fmu").join("lean") } else { target_dir.join("fmu") };
    for &version in &versions {
        let default_name =
            if version == 2 { format!("{MODEL_IDENTIFIER}.fmu") } else { format!("{MODEL_IDENTIFIER}_fmi3.fmu") };
        let path = match (&out, version, versions.len()) {
            (None, _, _) => fmu_dir.join(default_name),
            (Some(p), _, 1) | (Some(p), 2, _) => p.clone(),
            (Some(p), _, _) => {
                let stem = p.file_stem().and_then(|s| s.to_str()).unwrap_or(MODEL_IDENTIFIER);
                p.with_file_name(format!("{stem}_fmi3.fmu"))
            }
        };
        let (description, platform) = if version == 2 {
            (model_description(!lean), "linux64")
        } else {
            (model_description_fmi3(!lean), "x86_64-linux")
        };
        let size = write_fmu(&path, &description, platform, &binary, &scenes, &names, &documentation(&names, !lean))?;
        println!(
            "{} (FMI {version}.0, {}; {} bytes; library {} bytes{}, built in {build_s:.1} s; scenes: {})",
            path.display(),
            if lean { "lean, without the bridge" } else { "with the bridge" },
            size,
            binary.len(),
            if strip_ok { " (debug information stripped)" } else { " (not stripped: no `strip` found)" },
            names.join(", ")
        );
    }
    Ok(())
}

/// Zip one FMU into `out` (through a temporary file renamed into place); returns its size.
fn write_fmu(
    out: &Path,
    description: &str,
    platform: &str,
    binary: &[u8],
    scenes: &[PathBuf],
    names: &[String],
    documentation: &str,
) -> Result<u64> {
    if let Some(dir) = out.parent() {
        ctx(std::fs::create_dir_all(dir), &format!("creating {}", dir.display()))?;
    }
    let tmp = out.with_extension("fmu.part");
    let file = ctx(std::fs::File::create(&tmp), &format!("creating {}", tmp.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let mut add = |name: &str, data: &[u8], mode: u32| -> Result<()> {
        ctx(zip.start_file(name, opts.unix_permissions(mode)), name)?;
        ctx(zip.write_all(data), name)
    };
    add("modelDescription.xml", description.as_bytes(), 0o644)?;
    add(&format!("binaries/{platform}/{MODEL_IDENTIFIER}.so"), binary, 0o755)?;
    for (p, n) in scenes.iter().zip(names) {
        let text = ctx(std::fs::read(p), &format!("reading {}", p.display()))?;
        add(&format!("resources/{n}.toml"), &text, 0o644)?;
    }
    add("documentation/index.html", documentation.as_bytes(), 0o644)?;
    let file = ctx(zip.finish(), "finishing the zip")?;
    ctx(file.sync_all(), &format!("writing {}", tmp.display()))?;
    drop(file);
    ctx(std::fs::rename(&tmp, out), &format!("renaming {} to {}", tmp.display(), out.display()))?;
    Ok(std::fs::metadata(out).map(|m| m.len()).unwrap_or(0))
}
