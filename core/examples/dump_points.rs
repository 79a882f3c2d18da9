//! Runs a scene and writes every material point's state at the end as CSV (diagnostics):
//! `cargo run --release -p otm-core --example dump_points -- SCENE OUT.csv [KEY=VALUE]...`
//! Columns: x, y \[m\], pressure (-tr sigma / 3) \[Pa\], sigma_xx, sigma_yy, sigma_xy \[Pa\], patch,
//! J, eps_p, v, V (current and reference volume); and the nodes in OUT.csv.nodes.csv.
use otm_core::run::Simulation;
use otm_core::scene::Scene;
use std::fmt::Write as _;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [scene, out, rest @ ..] = args.as_slice() else {
        return Err("usage: dump_points SCENE OUT.csv [KEY=VALUE]...".into());
    };
    let sets = rest
        .iter()
        .map(|s| s.split_once('=').map(|(k, v)| (k.to_string(), v.to_string())).ok_or(format!("{s}: not KEY=VALUE")))
        .collect::<Result<Vec<_>, _>>()?;
    let scene = Scene::from_file_with(std::path::Path::new(scene), &sets)?;
    let mut sim = Simulation::new(scene)?;
    let summary = sim.run(|_| {})?;
    for r in &summary.results {
        eprintln!("{} = {} {:?}", r.name, r.value, r.relative_error);
    }
    let m = &sim.model;
    let p = m.pressure();
    let mut text = String::from("x,y,p,sxx,syy,sxy,patch,j,eps_p,v,v0\n");
    for i in 0..p.len() {
        let s = &m.points.stress[i];
        let eps = m.points.hist.get(i).map_or(0.0, |h| h.eps_p);
        writeln!(
            text,
            "{},{},{},{},{},{},{},{},{},{},{}",
            m.points.x[i].x,
            m.points.x[i].y,
            p[i],
            s[(0, 0)],
            s[(1, 1)],
            s[(0, 1)],
            m.points.patch[i],
            m.points.vol[i] / m.points.vol0[i],
            eps,
            m.points.vol[i],
            m.points.vol0[i]
        )?;
    }
    write_atomic(out, &text)?;
    // The nodes next to it: OUT.nodes.csv with X, Y (reference) and x, y (current) [m], mass [kg/m].
    let mut text = String::from("X,Y,x,y,mass\n");
    for ((x0, x), mass) in m.nodes.x0.iter().zip(&m.nodes.x).zip(&m.nodes.mass) {
        writeln!(text, "{},{},{},{},{}", x0.x, x0.y, x.x, x.y, mass)?;
    }
    write_atomic(&format!("{out}.nodes.csv"), &text)?;
    Ok(())
}

/// Written next to the target and renamed: never a half-written file.
fn write_atomic(path: &str, text: &str) -> std::io::Result<()> {
    let tmp = format!("{path}.part");
    let mut f = std::fs::File::create(&tmp)?;
    std::io::Write::write_all(&mut f, text.as_bytes())?;
    f.sync_all()?;
    std::fs::rename(&tmp, path)
}
