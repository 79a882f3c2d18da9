//! `otm curve`: one result of a scene against the settlement, at several resolutions side by side.
//!
//! A result is a curve as well as a number: a large-deformation footing is judged by the whole
//! load-settlement curve, by whether it converges with refinement and by whether it jumps. For
//! each resolution the scene runs to its end (or to where it stops, which is reported), and every
//! history row is kept. Written into the output folder:
//! - `curve.csv`: `divisions, step, time_s, settlement_m, value` for every history row;
//! - `curve.md`: the value at chosen settlements per resolution, the difference between the two
//!   finest relative to the scale, the largest change between consecutive history rows past the
//!   knee, and the run times;
//! - `curve.png` and `curve.svg`: the curves.
//!
//! The settlement is `-u(t)` of the scene's first `[[prescribed]]` entry (`displacement *
//! law(t / duration)`, positive down for a footing pushed along -y). The scale of the relative
//! figures is the result's reference where it has one, else the finest run's last value.

use anyhow::{bail, Context, Result};
use otm_core::run::Simulation;
use otm_core::scene::Scene;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

/// The curve of one resolution.
pub struct Curve {
    pub divisions: usize,
    pub nodes: usize,
    pub material_points: usize,
    pub steps: u64,
    pub wall_time_s: f64,
    /// Why the run stopped before its end time, if it did.
    pub stopped: Option<String>,
    /// `(step, time [s], settlement [m], value)` per history row.
    pub rows: Vec<(u64, f64, f64, f64)>,
}

/// What to run and how to summarise it.
pub struct Request<'a> {
    pub scene: &'a Path,
    pub result: &'a str,
    pub divisions: &'a [usize],
    /// Scene keys set for every resolution (beside `mesh.divisions`).
    pub sets: &'a [(String, String)],
    /// Settlements at which the table reads the curves \[m\].
    pub at: &'a [f64],
    /// Settlement past which the largest row-to-row change is sought (the knee) \[m\].
    pub after: f64,
    /// The scale of the relative figures (e.g. Prandtl's load for a footing); default the
    /// result's reference, else the finest run's last value.
    pub scale: Option<f64>,
}

/// Run every resolution and write `curve.csv`, `curve.md`, `curve.png` and `curve.svg` to `out`.
pub fn run(req: &Request, out: &Path) -> Result<Vec<Curve>> {
    if req.divisions.is_empty() {
        bail!("curve: no resolution given (--divisions 20,40)");
    }
    let mut curves = Vec::new();
    let mut unit = String::new();
    let mut reference = None;
    let mut title = String::new();
    for &d in req.divisions {
        let mut sets = vec![("mesh.divisions".to_string(), d.to_string())];
        sets.extend(req.sets.iter().cloned());
        let scene =
            Scene::from_file_with(req.scene, &sets).with_context(|| format!("scene {}", req.scene.display()))?;
        let Some(motion) = scene.prescribed.first().cloned() else {
            bail!("curve: scene {} has no [[prescribed]] motion to read the settlement from", scene.name)
        };
        let Some(col) = scene.result.iter().position(|r| r.name == req.result) else {
            let names: Vec<&str> = scene.result.iter().map(|r| r.name.as_str()).collect();
            bail!("curve: scene {} has no result `{}` (its results: {})", scene.name, req.result, names.join(", "))
        };
        title.clone_from(&scene.name);
        let mut sim = Simulation::new(scene)?;
        let (stopped, summary) = run_to_end(&mut sim, &format!("curve: {} divisions {d}", req.result));
        if let Some(r) = summary.results.get(col) {
            unit.clone_from(&r.unit);
            reference = reference.or(r.reference);
        }
        let settle = |t: f64| -motion.displacement * motion.law.eval(t, motion.duration).0;
        let rows = sim.history.iter().map(|h| (h.step, h.time, settle(h.time), h.results[col])).collect();
        curves.push(Curve {
            divisions: d,
            nodes: summary.nodes,
            material_points: summary.material_points,
            steps: summary.steps,
            wall_time_s: summary.wall_time_s,
            stopped,
            rows,
        });
    }
    std::fs::create_dir_all(out)?;
    write_csv(&curves, &out.join("curve.csv"))?;
    let last = || curves.last().and_then(|c| c.rows.last()).map_or(1.0, |r| r.3.abs());
    let (scale, what) = match (req.scale, reference) {
        (Some(s), _) => (s, format!("the given scale, {s:.6e} {unit}")),
        (None, Some(r)) => (r, format!("the reference, {r:.6e} {unit}")),
        (None, None) => {
            (last(), format!("the finest run's last value, {:.6e} {unit} (the result has no reference)", last()))
        }
    };
    write_md(&curves, req, &title, &what, scale, &out.join("curve.md"))?;
    plot(&curves, req.result, &unit, &out.join("curve.svg"), true)?;
    plot(&curves, req.result, &unit, &out.join("curve.png"), false)?;
    Ok(curves)
}

/// Run `sim` to its end time, saying `what` and the wall time (or why it stopped) on standard
/// error: `(why it stopped, if it did; the summary of what it ran)`. A stopped run keeps its
/// history up to the stop.
pub fn run_to_end(sim: &mut Simulation, what: &str) -> (Option<String>, otm_core::run::Summary) {
    eprint!("{what} ... ");
    let (stopped, summary) = match sim.run(|_| {}) {
        Ok(s) => (None, s),
        Err(e) => {
            let why = format!("{e:#}");
            eprint!("stopped ({why}) ");
            (Some(why), sim.summary())
        }
    };
    eprintln!("{:.1} s", summary.wall_time_s);
    (stopped, summary)
}

/// The value of a curve at settlement `s`, interpolated linearly between history rows; `None`
/// beyond the part the run reached.
pub fn value_at(rows: &[(u64, f64, f64, f64)], s: f64) -> Option<f64> {
    let i = rows.iter().position(|r| r.2 >= s)?;
    if i == 0 {
        return (rows[0].2 == s).then_some(rows[0].3);
    }
    let (a, b) = (rows[i - 1], rows[i]);
    let w = if b.2 > a.2 { (s - a.2) / (b.2 - a.2) } else { 1.0 };
    Some(a.3 + w * (b.3 - a.3))
}

/// The largest change of the value between consecutive history rows past settlement `after`:
/// `(change, settlement where it ends)`.
pub fn largest_jump(rows: &[(u64, f64, f64, f64)], after: f64) -> (f64, f64) {
    rows.windows(2)
        .filter(|w| w[0].2 >= after)
        .map(|w| ((w[1].3 - w[0].3).abs(), w[1].2))
        .fold((0.0, f64::NAN), |a, b| if b.0 > a.0 { b } else { a })
}

fn write_csv(curves: &[Curve], path: &Path) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["divisions", "step", "time_s", "settlement_m", "value"])?;
    for c in curves {
        for r in &c.rows {
            w.write_record([
                c.divisions.to_string(),
                r.0.to_string(),
                format!("{:e}", r.1),
                format!("{:e}", r.2),
                format!("{:e}", r.3),
            ])?;
        }
    }
    crate::write_atomic(path, &w.into_inner()?)
}

fn write_md(curves: &[Curve], req: &Request, title: &str, scale_what: &str, scale: f64, path: &Path) -> Result<()> {
    let mut s = String::new();
    writeln!(s, "# {title}: {} against the settlement\n", req.result)?;
    writeln!(s, "Relative figures are of {scale_what}.\n")?;
    let sets: Vec<String> = req.sets.iter().map(|(k, v)| format!("{k}={v}")).collect();
    if !sets.is_empty() {
        writeln!(s, "Scene keys set: `{}`.\n", sets.join("`, `"))?;
    }
    write!(s, "| settlement [m] |")?;
    for c in curves {
        write!(s, " {} div |", c.divisions)?;
    }
    let two = curves.len() >= 2;
    if two {
        write!(s, " finest two differ |")?;
    }
    writeln!(s)?;
    write!(s, "|---:|")?;
    for _ in curves {
        write!(s, "---:|")?;
    }
    writeln!(s, "{}", if two { "---:|" } else { "" })?;
    for &x in req.at {
        write!(s, "| {x} |")?;
        let vals: Vec<Option<f64>> = curves.iter().map(|c| value_at(&c.rows, x)).collect();
        for v in &vals {
            match v {
                Some(v) => write!(s, " {v:.5e} |")?,
                None => write!(s, " (not reached) |")?,
            }
        }
        if two {
            match (vals[vals.len() - 2], vals[vals.len() - 1]) {
                (Some(a), Some(b)) => write!(s, " {:+.2}% |", 100.0 * (b - a) / scale)?,
                _ => write!(s, " |")?,
            }
        }
        writeln!(s)?;
    }
    writeln!(s, "\n| divisions | nodes | points | steps | history rows | wall time [s] | largest row-to-row change past {} m | ended |", req.after)?;
    writeln!(s, "|---:|---:|---:|---:|---:|---:|---:|---|")?;
    for c in curves {
        let (j, at) = largest_jump(&c.rows, req.after);
        let end = c.rows.last().map_or(0.0, |r| r.2);
        let ended = match &c.stopped {
            Some(why) => format!("stopped at {end:.4} m: {}", why.replace('|', "/").replace('\n', " ")),
            None => format!("at {end:.4} m"),
        };
        writeln!(
            s,
            "| {} | {} | {} | {} | {} | {:.1} | {:.2}% at {:.4} m | {} |",
            c.divisions,
            c.nodes,
            c.material_points,
            c.steps,
            c.rows.len(),
            c.wall_time_s,
            100.0 * j / scale,
            at,
            ended
        )?;
    }
    crate::write_atomic(path, s.as_bytes())
}

fn plot(curves: &[Curve], result: &str, unit: &str, path: &Path, svg: bool) -> Result<()> {
    let size = (900, 600);
    if svg {
        draw(curves, result, unit, SVGBackend::new(path, size).into_drawing_area())
    } else {
        draw(curves, result, unit, BitMapBackend::new(path, size).into_drawing_area())
    }
}

fn draw<DB: DrawingBackend>(
    curves: &[Curve],
    result: &str,
    unit: &str,
    root: DrawingArea<DB, plotters::coord::Shift>,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let labels = crate::report::load_font();
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow::anyhow!("{e}");
    root.fill(&WHITE).map_err(e)?;
    let pts = curves.iter().flat_map(|c| c.rows.iter());
    let (xmax, ymin, ymax) =
        pts.fold((0.0f64, 0.0f64, 0.0f64), |(x, lo, hi), r| (x.max(r.2), lo.min(r.3), hi.max(r.3)));
    let (xmax, ymax) = (if xmax > 0.0 { xmax } else { 1.0 }, if ymax > ymin { ymax * 1.05 } else { 1.0 });
    let mut chart = ChartBuilder::on(&root);
    chart.margin(20);
    if labels {
        chart
            .caption(format!("{result} against the settlement"), ("sans-serif", 22))
            .x_label_area_size(45)
            .y_label_area_size(80);
    }
    let mut chart = chart.build_cartesian_2d(0.0..xmax, ymin.min(0.0)..ymax).map_err(e)?;
    let mut mesh = chart.configure_mesh();
    if labels {
        mesh.x_desc("settlement [m]").y_desc(format!("{result} [{unit}]"));
    } else {
        mesh.disable_x_axis().disable_y_axis();
    }
    mesh.draw().map_err(e)?;
    for (i, c) in curves.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        let line =
            chart.draw_series(LineSeries::new(c.rows.iter().map(|r| (r.2, r.3)), color.stroke_width(2))).map_err(e)?;
        if labels {
            line.label(format!("{} divisions", c.divisions))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        }
    }
    if labels {
        chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_between_rows_and_finds_the_largest_jump() {
        let rows = vec![(0, 0.0, 0.0, 0.0), (1, 1.0, 0.1, 1.0), (2, 2.0, 0.2, 1.5), (3, 3.0, 0.3, 0.5)];
        assert_eq!(value_at(&rows, 0.15), Some(1.25));
        assert_eq!(value_at(&rows, 0.0), Some(0.0));
        assert_eq!(value_at(&rows, 0.35), None);
        assert_eq!(largest_jump(&rows, 0.1), (1.0, 0.3));
        assert_eq!(largest_jump(&rows, 0.0).0, 1.0);
    }
}
