//! `otm`: run a scene and report its result and its error against the reference.
//!
//! ```text
//! otm run SCENE [--set KEY=VALUE]... [--json] [--out DIR]
//! ```
//! SCENE is a path to a TOML file or the name of a scene under `examples/scenes/`.

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use otm_core::run::{Simulation, Summary};
use otm_core::scene::Scene;
use std::io::Write;
use std::path::{Path, PathBuf};

mod report;

#[derive(Parser)]
#[command(name = "otm", version, about = "Optimal Transportation Meshfree solver for soils under large deformation")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene to its end time and print the summary.
    Run {
        /// Scene file, or the name of a scene under examples/scenes/.
        scene: String,
        /// Override a scene key by its dotted path, e.g. `--set mesh.divisions=32`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Print the summary as one JSON object on the last line of standard output.
        #[arg(long)]
        json: bool,
        /// Directory for the CSV history (default: out/<scene name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// List the scenes under examples/scenes/.
    List,
    /// Error against run time: run every validation case with a reference at several
    /// resolutions; write accuracy.md, accuracy.csv and accuracy.png/svg.
    Report {
        /// The coarse subset that runs in a few minutes (CI).
        #[arg(long)]
        quick: bool,
        /// Output folder.
        #[arg(long, default_value = "reports")]
        out: PathBuf,
        /// Run only these cases, keeping the other rows of the existing report.
        #[arg(long = "case")]
        cases: Vec<String>,
    },
}

fn scene_dirs() -> Vec<PathBuf> {
    vec![PathBuf::from("examples/scenes"), Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/scenes")]
}

/// A path, or a scene name resolved under examples/scenes/.
fn resolve_scene(s: &str) -> Result<PathBuf> {
    let p = PathBuf::from(s);
    if p.is_file() {
        return Ok(p);
    }
    for d in scene_dirs() {
        let c = d.join(format!("{s}.toml"));
        if c.is_file() {
            return Ok(c);
        }
    }
    bail!("no scene file `{s}` and no scene named `{s}` under examples/scenes/ (try `otm list`)")
}

fn parse_sets(set: &[String]) -> Result<Vec<(String, String)>> {
    set.iter()
        .map(|kv| {
            let (k, v) = kv.split_once('=').with_context(|| format!("--set `{kv}`: expected KEY=VALUE"))?;
            Ok((k.trim().to_string(), v.trim().to_string()))
        })
        .collect()
}

/// Write `bytes` to `path` atomically: a temporary file in the same folder, then a rename.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let tmp = path.with_extension("tmp");
    {
        let mut f = std::fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path).with_context(|| format!("renaming to {}", path.display()))?;
    Ok(())
}

fn history_csv(sim: &Simulation) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = [
        "step",
        "time_s",
        "dt_s",
        "kinetic_J_per_m",
        "internal_J_per_m",
        "external_J_per_m",
        "damping_J_per_m",
        "kinetic_to_internal",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for t in &sim.trackers {
        let r = t.result();
        header.push(format!("{}_{}", r.name, r.unit.replace('/', "_per_")));
    }
    w.write_record(&header)?;
    for h in &sim.history {
        let mut row = vec![
            h.step.to_string(),
            format!("{:e}", h.time),
            format!("{:e}", h.dt),
            format!("{:e}", h.kinetic),
            format!("{:e}", h.internal),
            format!("{:e}", h.external),
            format!("{:e}", h.damping),
            format!("{:e}", h.kinetic_to_internal),
        ];
        row.extend(h.results.iter().map(|v| format!("{v:e}")));
        w.write_record(&row)?;
    }
    Ok(w.into_inner()?)
}

fn print_summary(s: &Summary, sim: &Simulation) {
    println!("scene            {}", s.scene);
    println!("nodes            {}", s.nodes);
    println!("material points  {}", s.material_points);
    println!("steps            {}", s.steps);
    println!("wall time        {:.2} s", s.wall_time_s);
    let e = &sim.model.energies;
    println!("kinetic/internal {:.3e}", e.kinetic_to_internal());
    let (node, body) = sim.model.stable_dt_limit();
    let bodies = sim.model.nodes.body.iter().copied().max().unwrap_or(0) as usize + 1;
    println!(
        "stable step      {:.3e} s, set by node {node} of body {body}{}",
        sim.model.stable_dt(),
        if bodies > 1 { " (a stiffer or lighter body sets the step for all bodies)" } else { "" }
    );
    for r in &s.results {
        match (r.reference, r.relative_error) {
            (Some(rf), Some(err)) => println!(
                "{:<16} {:.6e} {}   reference {:.6e} {}   error {:+.2}%   ({:.2} s wall)",
                r.name,
                r.value,
                r.unit,
                rf,
                r.unit,
                100.0 * err,
                s.wall_time_s
            ),
            _ => println!("{:<16} {:.6e} {}", r.name, r.value, r.unit),
        }
    }
}

fn run(scene: &str, set: &[String], json: bool, out: Option<PathBuf>, quiet: bool) -> Result<()> {
    let path = resolve_scene(scene)?;
    let sets = parse_sets(set)?;
    let scene = Scene::from_file_with(&path, &sets).with_context(|| format!("scene {}", path.display()))?;
    let out = out.unwrap_or_else(|| PathBuf::from("out").join(&scene.name));
    let end = scene.solver.end_time;
    let mut sim = Simulation::new(scene).context("building the model")?;
    let pb = if quiet { ProgressBar::hidden() } else { ProgressBar::new(1000) };
    pb.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:40} {percent:>3}% t={msg} (eta {eta})")
            .expect("valid template"),
    );
    let mut last_pos = 0;
    let res = sim.run(|m| {
        let pos = ((m.time / end) * 1000.0) as u64;
        if pos != last_pos {
            last_pos = pos;
            pb.set_position(pos);
            pb.set_message(format!("{:.3e} s step {} dt {:.2e} s", m.time, m.step, m.last.dt));
        }
    });
    pb.finish_and_clear();
    // The history is written even when the run stopped early, so the user sees how it got there.
    let csv_path = out.join("history.csv");
    write_atomic(&csv_path, &history_csv(&sim)?)?;
    let summary = res.with_context(|| format!("run stopped; history so far in {}", csv_path.display()))?;
    if json {
        print_summary(&summary, &sim);
        println!("{}", serde_json::to_string(&summary)?);
    } else {
        print_summary(&summary, &sim);
        println!("history          {}", csv_path.display());
    }
    Ok(())
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Run { scene, set, json, out, quiet } => run(&scene, &set, json, out, quiet),
        Command::Report { quick, out, cases } => {
            let rows = report::run(quick, &cases, &out, resolve_scene)?;
            println!("report: {} rows written to {}", rows.len(), out.display());
            Ok(())
        }
        Command::List => {
            for d in scene_dirs() {
                if let Ok(rd) = std::fs::read_dir(&d) {
                    let mut names: Vec<String> = rd
                        .filter_map(|e| e.ok())
                        .filter_map(|e| e.file_name().to_str().and_then(|s| s.strip_suffix(".toml")).map(String::from))
                        .collect();
                    names.sort();
                    for n in names {
                        println!("{n}");
                    }
                    break;
                }
            }
            Ok(())
        }
    }
}
