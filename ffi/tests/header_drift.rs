//! The committed header `ffi/include/otm.h` is what cbindgen generates from `src/lib.rs`.
//! `OTM_BLESS=1 cargo test -p otm-ffi --test header_drift` rewrites it.

use std::path::Path;

#[test]
fn header_matches_the_code() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let bindings = cbindgen::Builder::new()
        .with_config(config)
        .with_src(dir.join("src/lib.rs"))
        .generate()
        .expect("cbindgen generates the header");
    let mut generated = Vec::new();
    bindings.write(&mut generated);
    let generated = String::from_utf8(generated).expect("UTF-8 header");
    let path = dir.join("include/otm.h");
    if std::env::var_os("OTM_BLESS").is_some_and(|v| v == "1") {
        std::fs::write(&path, &generated).expect("write include/otm.h");
        return;
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "ffi/include/otm.h drifted from ffi/src/lib.rs; regenerate it with \
         `OTM_BLESS=1 cargo test -p otm-ffi --test header_drift` and commit it"
    );
}
