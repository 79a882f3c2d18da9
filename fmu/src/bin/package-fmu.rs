//! Build `otm_footing.fmu`: `cargo run --release -p otm-fmu --bin package-fmu [-- --out PATH]`.
//!
//! Builds the shared library (`cargo build --release -p otm-fmu --lib`, with the cargo that runs
//! this program), generates `modelDescription.xml` and `documentation/index.html` from the
//! variable table, and zips them with `binaries/linux64/otm_footing.so` and every scene of
//! `examples/scenes/` under `resources/`. The FMU lands in `<cargo target dir>/fmu/` (that is
//! `target/fmu/otm_footing.fmu` by default) unless `--out` says otherwise.

use anyhow_free::*;
use otm_footing::description::{documentation, model_description, MODEL_IDENTIFIER};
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

fn main() {
    if let Err(e) = run() {
        eprintln!("package-fmu: error: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut out: Option<PathBuf> = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => out = Some(PathBuf::from(it.next().ok_or("--out needs a path")?)),
            "-h" | "--help" => {
                println!("package-fmu [--out PATH]: build {MODEL_IDENTIFIER}.fmu");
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
    let status = ctx(
        Command::new(&cargo)
            .args(["build", "--release", "-p", "otm-fmu", "--lib"])
            .env("CARGO_TARGET_DIR", &target_dir)
            .current_dir(&root)
            .status(),
        &format!("running {cargo} build"),
    )?;
    if !status.success() {
        return Err(format!("{cargo} build --release -p otm-fmu --lib failed ({status})"));
    }
    let so = target_dir.join("release").join(format!("lib{MODEL_IDENTIFIER}.so"));
    if !so.is_file() {
        return Err(format!("{} was not built", so.display()));
    }
    let binary = ctx(std::fs::read(&so), &format!("reading {}", so.display()))?;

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

    let out = out.unwrap_or_else(|| target_dir.join("fmu").join(format!("{MODEL_IDENTIFIER}.fmu")));
    if let Some(dir) = out.parent() {
        ctx(std::fs::create_dir_all(dir), &format!("creating {}", dir.display()))?;
    }
    let file = ctx(std::fs::File::create(&out), &format!("creating {}", out.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let mut add = |name: &str, data: &[u8], mode: u32| -> Result<()> {
        ctx(zip.start_file(name, opts.unix_permissions(mode)), name)?;
        ctx(zip.write_all(data), name)
    };
    add("modelDescription.xml", model_description().as_bytes(), 0o644)?;
    add(&format!("binaries/linux64/{MODEL_IDENTIFIER}.so"), &binary, 0o755)?;
    for (p, n) in scenes.iter().zip(&names) {
        let text = ctx(std::fs::read(p), &format!("reading {}", p.display()))?;
        add(&format!("resources/{n}.toml"), &text, 0o644)?;
    }
    add("documentation/index.html", documentation(&names).as_bytes(), 0o644)?;
    ctx(zip.finish(), "finishing the zip")?;
    let size = std::fs::metadata(&out).map(|m| m.len()).unwrap_or(0);
    println!("{} ({} bytes; library {} bytes; scenes: {})", out.display(), size, binary.len(), names.join(", "));
    Ok(())
}
