use otm_core::scene::Scene;
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let sets: Vec<(String, String)> = std::env::args().skip(2).map(|s| { let (a, b) = s.split_once('=').unwrap(); (a.into(), b.into()) }).collect();
    let scene = Scene::from_file_with(std::path::Path::new(&path), &sets).unwrap();
    let mut m = scene.build().unwrap();
    let dt0 = m.stable_dt();
    loop {
        if let Err(e) = m.step() { println!("{e}"); break; }
        if m.stable_dt() < 0.3 * dt0 || m.time > scene.solver.end_time { break; }
    }
    let hs: Vec<f64> = m.mesh.cells.iter().map(|c| otm_core::discretization::cell_length(&m.nodes.x, c)).collect();
    let mut idx: Vec<usize> = (0..hs.len()).collect();
    idx.sort_by(|&a, &b| hs[a].total_cmp(&hs[b]));
    println!("t {:e} step {}", m.time, m.step);
    for &c in idx.iter().take(4) {
        let j = m.points.vol[c] / m.points.vol0[c];
        println!("cell {c} h {:.3e} (h0 {:.3e}) J {:.4} x0 {:?} patch {} nodes {:?}", hs[c], m.points.h0[c], j, m.points.x0[c].as_slice(), m.points.patch[c], m.mesh.cells[c]);
        for &a in &m.mesh.cells[c] { let a = a as usize; println!("   node {a} x0 {:?} u {:?} mass {:.3e} presc {:?}", m.nodes.x0[a].as_slice(), (m.nodes.x[a]-m.nodes.x0[a]).as_slice(), m.nodes.mass[a], m.nodes.prescribed[a]); }
    }
}
