use otm_core::scene::Scene;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scene = Scene::from_file_with(std::path::Path::new(&args[1]), &[]).unwrap();
    let from: u64 = args[2].parse().unwrap();
    let nodes: Vec<usize> = args[3..].iter().map(|s| s.parse().unwrap()).collect();
    let mut m = scene.build().unwrap();
    loop {
        let r = m.step();
        if m.step >= from || r.is_err() {
            println!("step {} {:?} contact {:?}", m.step, r.as_ref().err(), m.contact.as_ref().map(|c| c.last));
            for &a in &nodes {
                println!("  node {a} b{} x {:?} v {:?} a {:?} m {:.3}", m.nodes.body[a], m.nodes.x[a].as_slice(), m.nodes.v[a].as_slice(), m.nodes.a[a].as_slice(), m.nodes.mass[a]);
            }
        }
        if r.is_err() { break; }
    }
}
