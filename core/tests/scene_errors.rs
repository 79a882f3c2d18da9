//! Scene files: unknown keys are refused and every error names the key and the reason.

use otm_core::scene::Scene;

fn base() -> String {
    std::fs::read_to_string(format!("{}/../examples/scenes/elastic_vibration.toml", env!("CARGO_MANIFEST_DIR")))
        .unwrap()
}

fn err(text: &str, sets: &[(&str, &str)]) -> String {
    let sets: Vec<(String, String)> = sets.iter().map(|(a, b)| (a.to_string(), b.to_string())).collect();
    Scene::from_toml_with(text, &sets).expect_err("must be refused").to_string()
}

#[test]
fn unknown_key_is_refused_with_its_path() {
    let e = err(&base(), &[("mesh.divisons", "8")]);
    assert!(e.contains("divisons") && e.contains("mesh"), "{e}");
    let e = err(&base().replace("[solver]", "[solver]\nfoo = 1"), &[]);
    assert!(e.contains("foo"), "{e}");
    let e = err(&base(), &[("result.0.bogus", "1")]);
    assert!(e.contains("bogus"), "{e}");
}

#[test]
fn bad_values_name_key_and_reason() {
    let e = err(&base(), &[("mesh.divisions", "0")]);
    assert!(e.contains("mesh.divisions") && e.contains("0"), "{e}");
    let e = err(&base(), &[("material.poisson_ratio", "0.5")]);
    assert!(e.contains("poisson_ratio"), "{e}");
    let e = err(&base(), &[("solver.end_time", "-1.0")]);
    assert!(e.contains("solver.end_time"), "{e}");
    let e = err(&base(), &[("mesh.divisions", "\"many\"")]);
    assert!(e.contains("mesh.divisions"), "{e}");
    let e = err(&base(), &[("result.7.reference", "1")]);
    assert!(e.contains("out of range"), "{e}");
    let e = err("name = 1 = 2", &[]);
    assert!(e.contains("TOML"), "{e}");
}

#[test]
fn set_overrides_values() {
    let s = Scene::from_toml_with(&base(), &[("mesh.divisions".into(), "6".into())]).unwrap();
    assert_eq!(s.mesh.divisions, 6);
    let s = Scene::from_toml_with(&base(), &[("result.0.reference".into(), "2.5".into())]).unwrap();
    assert_eq!(s.result[0].reference, Some(2.5));
}

#[test]
fn every_shipped_scene_parses_and_builds() {
    let dir = format!("{}/../examples/scenes", env!("CARGO_MANIFEST_DIR"));
    let mut n = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let s = Scene::from_file_with(&p, &[("mesh.divisions".into(), "4".into())])
                .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            s.build().unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            n += 1;
        }
    }
    assert!(n >= 4);
}
