//! The C library with and without the bridge:
//! * the default library (the lean rlib this test links) refuses, at creation, a scene that names
//!   an output, with `OTM_ERR_UNSUPPORTED` and a message naming the feature;
//! * built with `--features bridge`, the C client (examples/c/footing.c, compiled against the
//!   shared library) records the MCAP file its scene names: the initial state, one reaction per
//!   `otm_advance`, finished by `otm_free` (the Rust mcap reader reads it whole).
//!
//! `cargo build -p otm-ffi --features bridge` (here with otm-fmu, see [`bridged_library`]) writes the same `deps/libotm_ffi.{a,so}` as the lean
//! build the other tests link: this test keeps a copy of the lean files and puts them back.

mod bridge_common;

use otm_ffi::*;
use std::ffi::{CStr, CString};
use std::path::{Path, PathBuf};
use std::process::Command;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

fn scene_text(output: &str) -> String {
    let text = std::fs::read_to_string(Path::new(ROOT).join("examples/scenes/footing_vm.toml")).unwrap();
    assert!(text.contains("\n[output]\n"));
    text.replace("\n[output]\n", &format!("\n[output]\n{output}\n"))
}

#[test]
fn the_default_library_refuses_a_scene_that_names_an_output() {
    let toml = CString::new(scene_text("mcap = \"run.mcap\"")).unwrap();
    let mut h: *mut OtmHandle = std::ptr::null_mut();
    // SAFETY: valid strings and out pointer.
    let st = unsafe { otm_create_from_toml_with(toml.as_ptr(), c"mesh.divisions=4".as_ptr(), &mut h) };
    // SAFETY: the message is a valid C string.
    let msg = unsafe { CStr::from_ptr(otm_last_error()) }.to_string_lossy().into_owned();
    assert_eq!(st, OtmStatus::OTM_ERR_UNSUPPORTED, "{msg}");
    assert!(h.is_null());
    assert!(msg.contains("output.mcap = \"run.mcap\"") && msg.contains("cargo feature `bridge`"), "{msg}");
    assert!(!Path::new("run.mcap").exists());
}

/// Build otm-ffi with the bridge; its shared library, copied into `dir` (the lean files of the
/// same names put back).
fn bridged_library(dir: &Path) -> PathBuf {
    let target = otm_tests::target_dir();
    let files: Vec<PathBuf> =
        ["release/deps/libotm_ffi.a", "release/deps/libotm_ffi.so", "release/libotm_ffi.a", "release/libotm_ffi.so"]
            .iter()
            .map(|f| target.join(f))
            .collect();
    let keep = dir.join("lean");
    std::fs::create_dir_all(&keep).unwrap();
    let kept: Vec<Option<PathBuf>> = files
        .iter()
        .enumerate()
        .map(|(i, f)| {
            f.is_file().then(|| {
                let k = keep.join(format!("{i}"));
                std::fs::copy(f, &k).unwrap();
                std::fs::remove_file(f).unwrap();
                k
            })
        })
        .collect();
    let t = std::time::Instant::now();
    // As the workspace's tests are built (`otm_tests::workspace_build`: why), with the FMU's
    // bridge too, as package-fmu's bridged build has it, so that the three share one build of
    // Rerun's and Zenoh's stacks. package-fmu relinks the FMU's library before it packs it,
    // whichever build last wrote it.
    let st = otm_tests::workspace_build()
        .args(["--features", "otm-ffi/bridge,otm-fmu/bridge"])
        .env("CARGO_TARGET_DIR", &target)
        .current_dir(ROOT)
        .status()
        .expect("run cargo");
    let so = dir.join("libotm_ffi.so");
    let copied = st.success() && std::fs::copy(target.join("release/libotm_ffi.so"), &so).is_ok();
    for (f, k) in files.iter().zip(&kept) {
        let _ = std::fs::remove_file(f);
        if let Some(k) = k {
            std::fs::copy(k, f).unwrap();
        }
    }
    assert!(st.success(), "cargo build -p otm-ffi --features bridge: {st}");
    assert!(copied, "no release/libotm_ffi.so");
    eprintln!("built otm-ffi with the bridge in {:.1} s", t.elapsed().as_secs_f64());
    so
}

fn has(bytes: &[u8], needle: &str) -> bool {
    bytes.windows(needle.len()).any(|w| w == needle.as_bytes())
}

#[test]
fn the_c_client_records_the_mcap_its_scene_names_with_the_bridge() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("ffi_bridge");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let so = bridged_library(&dir);
    let lib = std::fs::read(&so).unwrap();
    assert!(has(&lib, "/zenoh-transport-") && has(&lib, "/re_sdk-") && has(&lib, "/mcap-"), "the bridge is in");
    let exe = dir.join("footing_c");
    let st = Command::new("cc")
        .args(["-std=c11", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O1", "-I"])
        .arg(Path::new(ROOT).join("ffi/include"))
        .arg(Path::new(ROOT).join("examples/c/footing.c"))
        .arg("-o")
        .arg(&exe)
        .arg(format!("-L{}", dir.display()))
        // DT_RPATH (searched before LD_LIBRARY_PATH, which cargo points at the lean deps/ copy).
        .arg(format!("-Wl,--disable-new-dtags,-rpath,{}", dir.display()))
        .args(["-lotm_ffi", "-lm"])
        .status()
        .expect("cc");
    assert!(st.success(), "cc failed");
    let mcap = dir.join("run.mcap");
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, scene_text(&format!("mcap = {:?}\nfields_every = 0", mcap.display().to_string()))).unwrap();
    // footing.c SCENE DIVISIONS T_END STEPS: STEPS advances, then back to the state saved at
    // STEPS/2 and the second half again.
    let steps = 8;
    let o = Command::new(&exe)
        .arg(&scene)
        .args(["4", "0.4", &steps.to_string()])
        .env_remove("LD_LIBRARY_PATH")
        .output()
        .unwrap();
    assert!(o.status.success(), "the C client failed: {}", String::from_utf8_lossy(&o.stderr));
    let (counts, schemas, got) = bridge_common::rust_mcap(&mcap);
    let expected = 1 + steps + (steps - steps / 2);
    assert_eq!(
        counts["/otm/reaction"],
        expected,
        "the initial state, {steps} advances and {} again",
        steps - steps / 2
    );
    assert_eq!(got[0], 0);
    assert!(got[..=steps].windows(2).all(|w| w[0] < w[1]), "{got:?}");
    assert!(schemas.iter().any(|(t, s)| t == "/otm/reaction" && s == "otm.Reaction"));
    let lean = std::fs::metadata(otm_tests::target_dir().join("release/deps/libotm_ffi.so")).map(|m| m.len()).ok();
    eprintln!(
        "C client with the bridged library: {} reaction messages in {}; libotm_ffi.so {} bytes with the bridge, \
         {lean:?} bytes lean",
        counts["/otm/reaction"],
        mcap.display(),
        lib.len()
    );
}
