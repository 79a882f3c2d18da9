use otm_core::run::Simulation;
use otm_core::scene::Scene;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let sets: Vec<(String, String)> =
        args[2..].iter().map(|s| { let (k, v) = s.split_once('=').unwrap(); (k.into(), v.into()) }).collect();
    let scene = Scene::from_file_with(std::path::Path::new(&args[1]), &sets).unwrap();
    let mut sim = Simulation::new(scene).unwrap();
    let mut k = 0;
    let r = sim.run(|m| {
        k += 1;
        if k % std::env::var("EVERY").map_or(200, |v| v.parse().unwrap()) == 0 && m.time >= std::env::var("FROM").map_or(0.0, |v| v.parse().unwrap()) {
            let ymin = m.nodes.x.iter().zip(&m.nodes.mass).filter(|(_, &mm)| mm > 0.0).map(|(x, _)| x.y).fold(f64::INFINITY, f64::min);
            let pymin = m.points.x.iter().map(|x| x.y).fold(f64::INFINITY, f64::min);
            let (ia, _) = m.nodes.x.iter().enumerate().min_by(|a, b| a.1.y.total_cmp(&b.1.y)).unwrap();
            let sl = m.contact.as_ref().map(|c| c.pairs.iter().any(|p| p.slaves.contains(&(ia as u32))));
            println!("min node {ia} x0 {:?} x {:?} m {} slave {:?} v {:?}", m.nodes.x0[ia], m.nodes.x[ia], m.nodes.mass[ia], sl, m.nodes.v[ia]);
            let c = m.contact.as_ref().map(|c| c.last);
            println!("t {:.3e} dt {:.2e} ymin node {:.3e} point {:.3e} contact {:?} E {:?} p {:?}", m.time, m.last.dt, ymin, pymin, c, m.energies, m.momentum());
        }
    });
    let m = &sim.model;
    println!("after: contact {:?} E {:?}", m.contact.as_ref().map(|c| c.last), m.energies);
    let (ia, _) = m.nodes.v.iter().enumerate().max_by(|a, b| a.1.norm().total_cmp(&b.1.norm())).unwrap();
    println!("fastest node {ia} body {} x0 {:?} x {:?} v {:?} m {}", m.nodes.body[ia], m.nodes.x0[ia], m.nodes.x[ia], m.nodes.v[ia], m.nodes.mass[ia]);
    println!("{:?}", r.map(|s| s.results));
}
