//! Rerun: the Python rerun-sdk 0.36.3 (the crate's version) loads the `.rrd` of a run and finds the
//! entities, timelines and row counts.

mod bridge_common;

use bridge_common::*;

#[test]
fn rerun_sdk_reads_the_recording() {
    require("rerun");
    let dir = scratch("rerun");
    let o = otm_run(&dir, SETS, &["--rerun", "run.rrd", "--fields-every", "20", "--color-by", "plastic_strain"])
        .output()
        .unwrap();
    let steps = summary(&check(&o, "otm run --rerun"))["steps"].as_u64().unwrap();
    let r = py_read("rerun", &dir.join("run.rrd"));
    eprintln!("{r}");
    let e = &r["entities"];
    assert_eq!(e["/footing/reaction"].as_u64(), Some(steps + 1), "one scalar per step and the initial state");
    assert_eq!(e["/footing/settlement"].as_u64(), Some(steps + 1));
    assert_eq!(e["/soil/points"].as_u64(), Some(field_steps(steps, 20).len() as u64));
    for p in ["/footing/reaction", "/soil/points"] {
        let tl = &r["timelines"][p];
        assert!(tl.as_array().unwrap().iter().any(|t| t == "sim_time"), "{p}: {tl}");
        assert!(tl.as_array().unwrap().iter().any(|t| t == "step"), "{p}: {tl}");
    }
}
