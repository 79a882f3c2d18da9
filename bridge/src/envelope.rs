//! `otm envelope`: points of a rigid footing's V-H or V-M failure envelope, normalised by the
//! capacities under one load alone computed on the same mesh.
//!
//! A structural code models a foundation by a macro-element whose failure envelope is written
//! in normalised form, `f(V / V_ult, H / H_ult, M / M_ult) = 0`, each capacity that of the same
//! soil. Published envelopes (Green 1954 for V-H; the finite-element envelopes of Bransby and
//! Randolph, Gourvenec) are given so, and the points of this module are measured so: for each
//! resolution (`mesh.divisions`) the footing is run
//! 1. under V alone (`w` pushed to `displacement`, `u` and `theta` held at zero displacement;
//!    the largest V is `V_ult`),
//! 2. under the pair's other load alone (`u`, or `theta`, pushed; the other two at zero load;
//!    the largest H, or M, is `H_ult`, or `M_ult`),
//! 3. for every `v` of `at`: V raised to `v V_ult` over the first increment and held (load
//!    control), the other component pushed (quadratic in time, so that its first increments are
//!    small while V settles) with the third at zero load; the largest H (M) over `H_ult`
//!    (`M_ult`) is the envelope's point at `v`.
//!
//! Why normalised: the coarse slip surfaces of a mesh overestimate every capacity by a few
//! percent, and in absolute terms a point of the envelope adds the bias of `V_ult` through the
//! envelope's slope. On footing_vhm at V = 0.75 (2 + pi) s_u B, the factor-4 graded mesh carries
//! `V_ult` 1.4-1.7% above Prandtl at 32-48 divisions, which puts the held V at 0.73-0.74 of the
//! mesh's own `V_ult`, where Green's H is 3-4% larger: the absolute reading is +12.2 / +9.3% at
//! 32 / 48 divisions while the normalised one is within 0.3% (reports/footing_vhm.md).
//!
//! The reference of a V-H point is Green's solution ([`green_h`]); V-M has none here. Written
//! into the output folder: `envelope.csv`, `envelope.md` and `envelope.png`/`envelope.svg`.

use anyhow::{bail, Context, Result};
use otm_core::run::Simulation;
use otm_core::scene::Scene;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

/// Which envelope: V with H, or V with M.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Pair {
    /// V and the horizontal load H (the footing pushed along +x).
    Vh,
    /// V and the moment M (the footing turned counter-clockwise).
    Vm,
}

impl Pair {
    /// The scene key of the second component and its result's dof name.
    fn key(self) -> (&'static str, &'static str) {
        match self {
            Pair::Vh => ("footing.horizontal", "horizontal"),
            Pair::Vm => ("footing.rotation", "rotation"),
        }
    }

    /// The scene key of the third component (held at zero load).
    fn other(self) -> &'static str {
        match self {
            Pair::Vh => "footing.rotation",
            Pair::Vm => "footing.horizontal",
        }
    }

    /// The symbol of the second load.
    pub fn symbol(self) -> &'static str {
        match self {
            Pair::Vh => "H",
            Pair::Vm => "M",
        }
    }

    /// The normalised reference at `v = V / V_ult`, where one is known.
    pub fn reference(self, v: f64) -> Option<f64> {
        match self {
            Pair::Vh => Some(green_h(v)),
            Pair::Vm => None,
        }
    }

    /// A normalised upper bound at `v`, where one is derived here ([`scoop_m`] for V-M).
    pub fn bound(self, v: f64) -> Option<f64> {
        match self {
            Pair::Vh => None,
            Pair::Vm => Some(scoop_m(v)),
        }
    }
}

/// Green's (1954) V-H envelope of a rough strip on weightless Tresca soil, normalised:
/// `h = H / (s_u B)` at `v = V / V_ult` with `V_ult = (2 + pi) s_u B`, from
/// `V / (s_u B) = 1 + pi - asin(h) + sqrt(1 - h^2)` for `h` in [0, 1] (`v = 1` at `h = 0`,
/// `v = 1/2` at `h = 1`) and the sliding limit `h = 1` for `v <= 1/2`. `H_ult = s_u B`, so `h` is
/// also `H / H_ult`. NaN outside `[0, 1]`.
pub fn green_h(v: f64) -> f64 {
    if !(0.0..=1.0).contains(&v) {
        return f64::NAN;
    }
    let pi = std::f64::consts::PI;
    let target = v * (2.0 + pi);
    let vh = |h: f64| 1.0 + pi - h.asin() + (1.0 - h * h).sqrt();
    if target <= vh(1.0) {
        return 1.0;
    }
    // vh falls monotonically from 2 + pi at h = 0 to 1 + pi/2 at h = 1.
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if vh(mid) > target {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-15 {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// An upper bound of the V-M envelope of a bonded rough strip on weightless Tresca soil (H = 0),
/// normalised: `M / M_ult` at `v = V / V_ult`, `V_ult = (2 + pi) s_u B`, from the family of
/// circular scoops that turn a rigid block of soil with the footing (derived in
/// reports/footing_vhm.md). A block bounded by a circular arc through the footing's edge
/// `x = -B/2` and centred at `(x_c, y_c)` (`x_c >= 0`, so the arc meets the surface again at
/// `2 x_c + B/2`, beyond the other edge) turning at rate `omega` moves the footing by
/// `theta' = omega`, `w' = x_c omega` (down) and dissipates `s_u 2 alpha R^2 omega`, with
/// `a = x_c + B/2`, `R^2 = a^2 + y_c^2` and `alpha = atan2(a, y_c)`. So
/// `M <= min over (x_c, y_c) of s_u 2 alpha R^2 - V x_c`: at `x_c = 0` the pure scoop,
/// `0.690 s_u B^2`, whatever V, up to `V = 2.760 s_u B = 0.537 V_ult`; past it the centre
/// moves off the axis and the bound falls (0.842 at v = 0.75, 0.542 at 0.9). Only an upper bound
/// of one family: near `V_ult` mechanisms of Prandtl's kind carry less.
pub fn scoop_m(v: f64) -> f64 {
    if !(0.0..=1.0).contains(&v) {
        return f64::NAN;
    }
    let vp = v * (2.0 + std::f64::consts::PI);
    // B = s_u = 1: the dissipation less V's work, smallest over y_c for one x_c.
    let at = |xc: f64| {
        let a = xc + 0.5;
        golden(|yc: f64| 2.0 * a.atan2(yc) * (a * a + yc * yc) - vp * xc, -5.0, 5.0)
    };
    golden(at, 0.0, 3.0) / at_zero()
}

/// The pure scoop's bound `M / (s_u B^2) = alpha / (2 sin^2 alpha)` at `tan alpha = 2 alpha`.
fn at_zero() -> f64 {
    golden(|yc: f64| 2.0 * 0.5f64.atan2(yc) * (0.25 + yc * yc), -5.0, 5.0)
}

/// The smallest value of a unimodal `f` on `[lo, hi]` (golden-section search to 1e-12 in x).
fn golden(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut x1, mut x2) = (hi - r * (hi - lo), lo + r * (hi - lo));
    let (mut f1, mut f2) = (f(x1), f(x2));
    while hi - lo > 1e-12 {
        if f1 <= f2 {
            hi = x2;
            (x2, f2) = (x1, f1);
            x1 = hi - r * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            (x1, f1) = (x2, f2);
            x2 = lo + r * (hi - lo);
            f2 = f(x2);
        }
    }
    f1.min(f2)
}

/// What to run.
pub struct Request<'a> {
    pub scene: &'a Path,
    pub pair: Pair,
    /// The points' `V / V_ult`, each in (0, 1).
    pub at: &'a [f64],
    pub divisions: &'a [usize],
    /// Scene keys set for every run (beside `mesh.divisions` and the footing's drives).
    pub sets: &'a [(String, String)],
    /// How far the pushed component goes in every run \[m, or rad for `theta`\].
    pub displacement: f64,
}

/// One run's reading.
#[derive(Debug, Clone)]
pub struct Run {
    /// The largest load of the pushed component \[N/m, or N m/m\].
    pub load: f64,
    pub wall_time_s: f64,
    pub steps: u64,
    pub nodes: usize,
    pub material_points: usize,
    /// Why the run stopped before its end, if it did (then `load` is the largest before).
    pub stopped: Option<String>,
}

/// A point of the envelope.
#[derive(Debug, Clone)]
pub struct Point {
    /// `V / V_ult` held.
    pub v: f64,
    /// The V held \[N/m\].
    pub held: f64,
    pub run: Run,
    /// `H / H_ult` (or `M / M_ult`).
    pub normalised: f64,
    pub reference: Option<f64>,
}

/// Every reading of one resolution.
#[derive(Debug, Clone)]
pub struct Resolution {
    pub divisions: usize,
    pub v_ult: Run,
    /// `H_ult` or `M_ult`.
    pub x_ult: Run,
    pub points: Vec<Point>,
}

impl Resolution {
    /// Wall time of the three runs that a point needs (V alone, the other load alone, the
    /// point's own) \[s\].
    pub fn point_cost_s(&self, p: &Point) -> f64 {
        self.v_ult.wall_time_s + self.x_ult.wall_time_s + p.run.wall_time_s
    }
}

/// The request's faults, before anything runs; the scene as the request sets it.
fn check(req: &Request) -> Result<Scene> {
    if req.at.is_empty() {
        bail!("envelope: no point given (--at 0.5,0.75 : V / V_ult of each point)");
    }
    if let Some(v) = req.at.iter().find(|v| !(v.is_finite() && **v > 0.0 && **v < 1.0)) {
        bail!("envelope: --at {v}: every V / V_ult must lie strictly between 0 and 1");
    }
    if !(req.displacement.is_finite() && req.displacement > 0.0) {
        bail!("envelope: --displacement {}: must be positive and finite", req.displacement);
    }
    let scene = Scene::from_file_with(req.scene, req.sets).with_context(|| format!("scene {}", req.scene.display()))?;
    if scene.footing.is_none() {
        bail!("envelope: scene {} has no [footing] (a rigid footing with V, H and M; see footing_vhm)", scene.name);
    }
    Ok(scene)
}

/// Run the scene at `d` divisions with `extra` keys, reading the largest load of `dof`.
fn run_one(req: &Request, d: usize, extra: &[(&str, String)], dof: &str, what: &str) -> Result<Run> {
    let mut sets = vec![("mesh.divisions".to_string(), d.to_string())];
    sets.extend(req.sets.iter().cloned());
    sets.extend(extra.iter().map(|(k, v)| (k.to_string(), v.clone())));
    sets.push((
        "result".into(),
        format!("[{{ name = \"load\", kind = \"footing_load\", dof = \"{dof}\", statistic = \"max\" }}]"),
    ));
    let scene = Scene::from_file_with(req.scene, &sets).with_context(|| format!("scene {}", req.scene.display()))?;
    let mut sim = Simulation::new(scene)?;
    let (stopped, summary) = crate::curve::run_to_end(&mut sim, &format!("envelope: {d} divisions, {what}"));
    let load = summary.results.first().map_or(f64::NAN, |r| r.value);
    Ok(Run {
        load,
        wall_time_s: summary.wall_time_s,
        steps: summary.steps,
        nodes: summary.nodes,
        material_points: summary.material_points,
        stopped,
    })
}

/// The readings of one resolution (the three kinds of run of the module docs).
pub fn resolution(req: &Request, d: usize) -> Result<Resolution> {
    let probe = check(req)?;
    let (key, dof) = req.pair.key();
    let u = req.displacement;
    let push = |law: &str| format!("{{ displacement = {u:e}, law = \"{law}\" }}");
    let v_ult = run_one(
        req,
        d,
        &[("footing.vertical", push("linear")), ("footing.horizontal", "{}".into()), ("footing.rotation", "{}".into())],
        "vertical",
        "V alone",
    )?;
    let x_ult = run_one(
        req,
        d,
        &[
            ("footing.vertical", "{ load = 0.0 }".into()),
            (key, push("linear")),
            (req.pair.other(), "{ load = 0.0 }".into()),
        ],
        dof,
        &format!("{} alone", req.pair.symbol()),
    )?;
    for (r, what) in [(&v_ult, "V"), (&x_ult, req.pair.symbol())] {
        if let Some(why) = &r.stopped {
            bail!("envelope: {d} divisions: the run under {what} alone stopped, so its capacity is unknown: {why}");
        }
        if !(r.load.is_finite() && r.load > 0.0) {
            bail!("envelope: {d} divisions: the run under {what} alone carried no load ({})", r.load);
        }
    }
    // V reaches its held value over the first increment.
    let ramp = probe.solver.end_time / probe.solver.increments.max(1) as f64;
    let mut points = Vec::new();
    for &v in req.at {
        let held = v * v_ult.load;
        let run = run_one(
            req,
            d,
            &[
                ("footing.vertical", format!("{{ load = {held:e}, law = \"linear\", duration = {ramp:e} }}")),
                (key, push("quadratic")),
                (req.pair.other(), "{ load = 0.0 }".into()),
            ],
            dof,
            &format!("V = {v} V_ult, {} pushed", req.pair.symbol()),
        )?;
        let normalised = run.load / x_ult.load;
        points.push(Point { v, held, run, normalised, reference: req.pair.reference(v) });
    }
    Ok(Resolution { divisions: d, v_ult, x_ult, points })
}

/// Every resolution, with `envelope.csv`, `envelope.md` and the plots written into `out`.
pub fn run(req: &Request, out: &Path) -> Result<Vec<Resolution>> {
    if req.divisions.is_empty() {
        bail!("envelope: no resolution given (--divisions 32,48)");
    }
    let title = check(req)?.name;
    let mut all = Vec::new();
    for &d in req.divisions {
        all.push(resolution(req, d)?);
    }
    std::fs::create_dir_all(out)?;
    write_csv(&all, req.pair, &out.join("envelope.csv"))?;
    write_md(&all, req, &title, &out.join("envelope.md"))?;
    plot(&all, req.pair, &out.join("envelope.svg"), true)?;
    plot(&all, req.pair, &out.join("envelope.png"), false)?;
    Ok(all)
}

fn write_csv(all: &[Resolution], pair: Pair, path: &Path) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "divisions",
        "kind",
        "v",
        "held_vertical_load",
        "load",
        "normalised",
        "reference",
        "wall_time_s",
        "stopped",
    ])?;
    let x = pair.symbol();
    for r in all {
        let f = |v: f64| format!("{v:e}");
        // The two capacities, as the envelope's ends: (kind, v, load, normalised, wall time).
        for (kind, v, run, norm) in
            [("V_ult".to_string(), 1.0, &r.v_ult, 0.0), (format!("{x}_ult"), 0.0, &r.x_ult, 1.0)]
        {
            w.write_record([
                r.divisions.to_string(),
                kind,
                f(v),
                f(0.0),
                f(run.load),
                f(norm),
                f(norm),
                f(run.wall_time_s),
                String::new(),
            ])?;
        }
        for p in &r.points {
            w.write_record([
                r.divisions.to_string(),
                "point".into(),
                f(p.v),
                f(p.held),
                f(p.run.load),
                f(p.normalised),
                p.reference.map_or(String::new(), f),
                f(p.run.wall_time_s),
                p.run.stopped.clone().unwrap_or_default(),
            ])?;
        }
    }
    crate::write_atomic(path, &w.into_inner()?)
}

fn write_md(all: &[Resolution], req: &Request, title: &str, path: &Path) -> Result<()> {
    let x = req.pair.symbol();
    let mut s = String::new();
    writeln!(s, "# {title}: the V-{x} envelope, normalised by the capacities on the same mesh\n")?;
    writeln!(
        s,
        "Each point: V raised to v V_ult over the first increment and held, then the footing pushed \
         ({} to {:e}); {x} / {x}_ult is the largest {x} over the largest under {x} alone. Reference: {}.\n",
        req.pair.key().0,
        req.displacement,
        match req.pair {
            Pair::Vh => "Green (1954), rough strip, weightless Tresca soil",
            Pair::Vm =>
                "none here (no published V-M envelope could be read); the upper bound is that of the circular \
                 scoops (reports/footing_vhm.md)",
        }
    )?;
    let sets: Vec<String> = req.sets.iter().map(|(k, v)| format!("{k}={v}")).collect();
    if !sets.is_empty() {
        writeln!(s, "Scene keys set: `{}`.\n", sets.join("`, `"))?;
    }
    writeln!(
        s,
        "| divisions | points | V_ult [N/m] | {x}_ult | v = V / V_ult | {x} | {x} / {x}_ult | reference | error | upper bound | wall time (3 runs) [s] | ended |"
    )?;
    writeln!(s, "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|")?;
    for r in all {
        for p in &r.points {
            let (refs, err) = match p.reference {
                Some(h) => (format!("{h:.5}"), format!("{:+.2}%", 100.0 * (p.normalised - h) / h)),
                None => ("-".into(), "-".into()),
            };
            let bound = req.pair.bound(p.v).map_or("-".to_string(), |b| format!("{b:.5}"));
            let ended =
                p.run.stopped.as_deref().map_or("at its end".to_string(), |w| {
                    format!("stopped: {}", w.replace('|', "/").replace('\n', " "))
                });
            writeln!(
                s,
                "| {} | {} | {:.6e} | {:.6e} | {} | {:.6e} | {:.5} | {refs} | {err} | {bound} | {:.1} | {ended} |",
                r.divisions,
                r.v_ult.material_points,
                r.v_ult.load,
                r.x_ult.load,
                p.v,
                p.run.load,
                p.normalised,
                r.point_cost_s(p),
            )?;
        }
    }
    crate::write_atomic(path, s.as_bytes())
}

fn plot(all: &[Resolution], pair: Pair, path: &Path, svg: bool) -> Result<()> {
    let size = (700, 600);
    if svg {
        draw(all, pair, SVGBackend::new(path, size).into_drawing_area())
    } else {
        draw(all, pair, BitMapBackend::new(path, size).into_drawing_area())
    }
}

fn draw<DB: DrawingBackend>(all: &[Resolution], pair: Pair, root: DrawingArea<DB, plotters::coord::Shift>) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let labels = crate::report::load_font();
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow::anyhow!("{e}");
    let x = pair.symbol();
    root.fill(&WHITE).map_err(e)?;
    let mut chart = ChartBuilder::on(&root);
    chart.margin(20);
    if labels {
        chart
            .caption(format!("V-{x} envelope, normalised"), ("sans-serif", 22))
            .x_label_area_size(45)
            .y_label_area_size(60);
    }
    let top = all.iter().flat_map(|r| r.points.iter().map(|p| p.normalised)).fold(1.0f64, f64::max) * 1.05;
    let mut chart = chart.build_cartesian_2d(0.0..top, 0.0..1.05).map_err(e)?;
    let mut mesh = chart.configure_mesh();
    if labels {
        mesh.x_desc(format!("{x} / {x}_ult")).y_desc("V / V_ult");
    } else {
        mesh.disable_x_axis().disable_y_axis();
    }
    mesh.draw().map_err(e)?;
    let curve: Vec<(f64, f64)> = (0..=100)
        .filter_map(|i| {
            let v = i as f64 / 100.0;
            pair.reference(v).or(pair.bound(v)).map(|x| (x, v))
        })
        .collect();
    let name = match pair {
        Pair::Vh => "Green (1954)",
        Pair::Vm => "circular scoops (upper bound)",
    };
    let line = if pair == Pair::Vh {
        chart.draw_series(LineSeries::new(curve, BLACK.stroke_width(2))).map_err(e)?
    } else {
        chart.draw_series(DashedLineSeries::new(curve, 8, 5, BLACK.stroke_width(2))).map_err(e)?
    };
    if labels {
        line.label(name).legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    }
    for (i, r) in all.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        let mut pts: Vec<(f64, f64)> = vec![(1.0, 0.0)];
        pts.extend(r.points.iter().filter(|p| p.normalised.is_finite()).map(|p| (p.normalised, p.v)));
        pts.push((0.0, 1.0));
        pts.sort_by(|a, b| a.1.total_cmp(&b.1));
        let line = chart.draw_series(LineSeries::new(pts.clone(), color.stroke_width(2))).map_err(e)?;
        if labels {
            line.label(format!("{} divisions", r.divisions))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        }
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled()))).map_err(e)?;
    }
    if labels {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn green_envelope_meets_prandtl_and_the_sliding_limit() {
        assert!(green_h(1.0).abs() < 1e-12);
        // 1 + pi - asin h + sqrt(1 - h^2) = 0.75 (2 + pi) at h = 0.78576 (reports/footing_vhm.md).
        let h = green_h(0.75);
        assert!((h - 0.785762).abs() < 1e-6, "{h}");
        let pi = std::f64::consts::PI;
        assert!((1.0 + pi - h.asin() + (1.0 - h * h).sqrt() - 0.75 * (2.0 + pi)).abs() < 1e-12);
        // At half of V_ult the inclined-load branch meets sliding, and below it h = 1.
        assert!((green_h(0.5) - 1.0).abs() < 1e-7);
        assert_eq!(green_h(0.25), 1.0);
        // Monotone between.
        let hs: Vec<f64> = (50..=100).map(|i| green_h(i as f64 / 100.0)).collect();
        assert!(hs.windows(2).all(|w| w[1] < w[0]));
        assert!(green_h(1.5).is_nan() && green_h(-0.1).is_nan());
    }

    #[test]
    fn the_scoop_bound_is_the_pure_scoop_up_to_half_of_v_ult_and_falls_past_it() {
        // tan(alpha) = 2 alpha: M / (s_u B^2) = 0.69003 (reports/footing_vhm.md).
        assert!((at_zero() - 0.690025).abs() < 1e-6, "{}", at_zero());
        // d(dissipation)/d(x_c) at x_c = 0 is 4 x 0.690 s_u B: flat to V = 2.760 s_u B.
        let v_star = 4.0 * at_zero() / (2.0 + std::f64::consts::PI);
        assert!((v_star - 0.5368).abs() < 1e-3, "{v_star}");
        for v in [0.0, 0.25, 0.5, v_star - 1e-3] {
            assert!((scoop_m(v) - 1.0).abs() < 1e-9, "{v}: {}", scoop_m(v));
        }
        assert!((scoop_m(0.75) - 0.84230).abs() < 1e-4, "{}", scoop_m(0.75));
        assert!((scoop_m(0.9) - 0.54230).abs() < 1e-4, "{}", scoop_m(0.9));
        let ms: Vec<f64> = (55..=100).map(|i| scoop_m(i as f64 / 100.0)).collect();
        assert!(ms.windows(2).all(|w| w[1] < w[0]));
    }
}
