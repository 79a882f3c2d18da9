//! Zenoh with the real Python client (eclipse-zenoh, installed by the test): every reaction of a
//! run received over loopback, in order; the Python remote model coupled over `step` against the
//! same coupling run in-process; a recorded run replayed.

mod bridge_common;

use bridge_common::*;
use otm_core::cosim::CoSim;
use std::path::Path;
use std::process::{Child, Command, Stdio};

fn subscriber(run: &str, listen: &str, out: &Path) -> Child {
    Command::new(python())
        .arg(Path::new(ROOT).join("examples/bridge/live_reaction.py"))
        .args(["--run", run, "--listen", listen, "--no-plot", "--timeout", "120", "--out"])
        .arg(out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start the Python subscriber")
}

fn received(child: Child, out: &Path) -> Vec<serde_json::Value> {
    let o = child.wait_with_output().unwrap();
    check(&o, "live_reaction.py");
    serde_json::from_str::<Vec<serde_json::Value>>(&std::fs::read_to_string(out).unwrap()).unwrap()
}

#[test]
fn the_python_subscriber_receives_every_reaction_in_order_and_a_replay_again() {
    require("zenoh");
    let dir = scratch("zenoh_sub");
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let out = dir.join("received.json");
    let sub = subscriber("sub", &ep, &out);
    let o = otm_run(
        &dir,
        SETS,
        &["--zenoh", "sub", "--zenoh-connect", &ep, "--zenoh-wait", "60", "--fields-every", "25", "--mcap", "run.mcap"],
    )
    .output()
    .unwrap();
    let steps = summary(&check(&o, "otm run --zenoh"))["steps"].as_u64().unwrap();
    let got = received(sub, &out);
    let got_steps: Vec<u64> = got.iter().map(|r| r["step"].as_u64().unwrap()).collect();
    assert_eq!(got_steps, (0..=steps).collect::<Vec<_>>(), "every reaction, in order, none lost");
    assert_eq!(got.last().unwrap()["last"], true);
    // The same samples as recorded.
    let (_, _, rec) = rust_mcap(&dir.join("run.mcap"));
    assert_eq!(rec, got_steps);

    // Replay the recording (as fast as possible) to another subscriber.
    let ep2 = format!("tcp/127.0.0.1:{}", free_port());
    let out2 = dir.join("replayed.json");
    let sub2 = subscriber("again", &ep2, &out2);
    let o = Command::new(otm())
        .arg("replay")
        .arg(dir.join("run.mcap"))
        .args(["--zenoh", "again", "--zenoh-connect", &ep2, "--zenoh-wait", "60", "--speed", "0"])
        .output()
        .unwrap();
    let text = check(&o, "otm replay");
    assert!(text.contains(&format!("replayed         {} reaction", steps + 1)), "{text}");
    let again = received(sub2, &out2);
    assert_eq!(again, got, "the replay publishes the recorded samples unchanged");
}

use otm_tests::structure;

#[test]
fn the_python_remote_model_over_step_matches_the_same_coupling_in_process() {
    require("zenoh");
    let dir = scratch("zenoh_step");
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let (stop, h): (f64, f64) = (0.3, 0.01);
    let soil = otm_run(&dir, SETS, &["--zenoh", "couple", "--zenoh-listen", &ep, "--lockstep"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let csv = dir.join("coupled.csv");
    let o = Command::new(python())
        .arg(Path::new(ROOT).join("examples/bridge/spring_mass.py"))
        .args(["--run", "couple", "--connect", &ep, "--stop-time", &stop.to_string(), "--step", &h.to_string()])
        .arg("--out")
        .arg(&csv)
        .output()
        .unwrap();
    check(&o, "spring_mass.py");
    check(&soil.wait_with_output().unwrap(), "otm run --lockstep");
    let (_, rows) = read_rows(&csv);

    // The same loop in process.
    let sets: Vec<(String, String)> =
        SETS.iter().map(|s| s.split_once('=').unwrap()).map(|(k, v)| (k.into(), v.into())).collect();
    let mut c = CoSim::from_file_with(&scene(), &sets).unwrap();
    let (mut s, mut r, mut t) = ([0.0; 4], 0.0, 0.0);
    let n = (stop / h).round() as usize;
    assert_eq!(rows.len(), n);
    let mut worst: f64 = 0.0;
    let peak = rows.iter().map(|r| r[1].abs()).fold(0.0, f64::max);
    for (i, row) in rows.iter().enumerate() {
        s = structure::step(t, h, s, r);
        t = (i + 1) as f64 * h;
        c.set_input("footing.settlement", s[2]).unwrap();
        c.advance(t).unwrap();
        r = c.output("footing.reaction").unwrap();
        assert_eq!(row[0], t);
        worst = worst.max((row[1] - s[2]).abs() / peak);
    }
    eprintln!("{n} coupled steps, final settlement {:.6e} m; worst difference {worst:e} of the peak", s[2]);
    assert!(s[2] > 0.0, "the structure settles");
    assert!(worst <= 1e-12, "Zenoh and in-process couplings differ by {worst:e} of the peak settlement");
}

fn read_rows(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    (header, lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect())
}
