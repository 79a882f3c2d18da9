//! Criterion benchmarks: the kernels of one explicit step and the whole step, reported as
//! material-point updates per second (`cargo bench -p otm-core`).
//!
//! - `lme/newton`: one LME evaluation with a warm start (about 25 neighbours).
//! - `lme/nelder_mead`: one evaluation from a start far from the minimiser (Newton fails).
//! - `material/*`: one constitutive update (Neo-Hookean, J2 plastic, Drucker-Prager plastic).
//! - `step/<points>/<threads>`: one whole step of the von Mises strip footing at about 1e3, 1e4
//!   and 1e5 material points on 1 and 2 threads, after `2 x divisions` steps of its loading, so
//!   that the waves from the footing have crossed the mesh and every point moves, as in a run
//!   (from rest the LME warm starts are already converged and no point takes a Newton step).
//!   `OTM_BENCH_LME_EVERY=k` sets the scene's `solver.lme_every` (its default where unset), for
//!   a side-by-side comparison with the paper's every-step functions (`k = 1`).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use otm_core::lme::{self, LmeParams};
use otm_core::material::common::{Hardening, Perzyna};
use otm_core::material::drucker_prager::{DpFit, DruckerPrager};
use otm_core::material::j2::J2;
use otm_core::material::neo_hookean::NeoHookean;
use otm_core::material::{Material, PlasticHistory, UpdateInput};
use otm_core::run::Simulation;
use otm_core::scene::Scene;
use otm_core::{Mat3, Vec2};
use std::hint::black_box;

fn grid(h: f64) -> Vec<Vec2> {
    let mut v = Vec::new();
    for j in 0..9 {
        for i in 0..9 {
            v.push(Vec2::new(i as f64 * h, j as f64 * h));
        }
    }
    v
}

fn lme_benches(c: &mut Criterion) {
    let h = 0.1;
    let nodes = grid(h);
    let x = Vec2::new(0.43, 0.37);
    let beta = 1.8 / (h * h);
    let r = otm_core::neighbors::support_radius(beta, 1e-6);
    let ids: Vec<u32> = (0..nodes.len() as u32).filter(|&a| (nodes[a as usize] - x).norm() < r).collect();
    let mut n = vec![0.0; ids.len()];
    let mut g = vec![Vec2::zeros(); ids.len()];
    let params = LmeParams::default();
    let mut lambda = Vec2::zeros();
    lme::evaluate(x, &nodes, &ids, beta, &mut lambda, &params, &mut n, &mut g).unwrap();
    let mut group = c.benchmark_group("lme");
    group.throughput(Throughput::Elements(1));
    let mut k = 0u64;
    group.bench_function(format!("newton_{}_neighbours", ids.len()), |b| {
        b.iter(|| {
            k += 1;
            // A point drifting by 1e-4 h per call: the warm start of a real step.
            let xk = x + Vec2::new(1e-5 * (k % 100) as f64, 0.0);
            lme::evaluate(xk, &nodes, &ids, beta, &mut lambda, &params, &mut n, &mut g).unwrap()
        })
    });
    group.bench_function("nelder_mead_fallback", |b| {
        b.iter(|| {
            let mut lam = Vec2::new(3e4 * beta.sqrt(), -2e4 * beta.sqrt());
            lme::evaluate(x, &nodes, &ids, beta, &mut lam, &params, &mut n, &mut g).unwrap()
        })
    });
    group.finish();
}

fn material_benches(c: &mut Criterion) {
    let f = Mat3::new(1.02, 0.03, 0.0, 0.01, 0.97, 0.0, 0.0, 0.0, 1.0);
    let input = UpdateInput { f, dt: 1e-3 };
    let nh = NeoHookean::new(1e7, 0.3).unwrap();
    let j2 =
        J2::new(1e7, 0.3, 1e4, Hardening::PowerLaw { eps0: 0.01, n: 5.0 }, Some(Perzyna { mu: 500.0, epsilon: 0.25 }))
            .unwrap();
    let dp = DruckerPrager::new(1e7, 0.3, 1e4, 20.0, 20.0, DpFit::PlaneStrain, Hardening::Perfect, None).unwrap();
    let mut group = c.benchmark_group("material");
    group.throughput(Throughput::Elements(1));
    let cases: [(&str, &dyn Material); 3] =
        [("neo_hookean", &nh), ("j2_plastic", &j2), ("drucker_prager_plastic", &dp)];
    for (name, m) in cases {
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut h = PlasticHistory::default();
                black_box(m.update(black_box(&input), &mut h).unwrap())
            })
        });
    }
    group.finish();
}

fn step_benches(c: &mut Criterion) {
    let path = format!("{}/../examples/scenes/footing_vm.toml", env!("CARGO_MANIFEST_DIR"));
    let mut group = c.benchmark_group("step");
    group.sample_size(10);
    // footing_vm has 1.6 divisions^2 material points.
    for (div, label) in [(25, "1e3"), (79, "1e4"), (250, "1e5")] {
        if label == "1e5" && std::env::var("OTM_BENCH_LARGE").is_err() {
            continue;
        }
        let mut sets = vec![("mesh.divisions".to_string(), div.to_string())];
        if let Ok(k) = std::env::var("OTM_BENCH_LME_EVERY") {
            sets.push(("solver.lme_every".into(), k));
        }
        let scene = Scene::from_file_with(std::path::Path::new(&path), &sets).unwrap();
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let mut sim = pool.install(|| Simulation::new(scene.clone()).unwrap());
            pool.install(|| {
                (0..2 * div).for_each(|_| {
                    sim.model.step().unwrap();
                })
            });
            let np = sim.model.points.x.len() as u64;
            group.throughput(Throughput::Elements(np));
            group.bench_with_input(
                BenchmarkId::new(format!("{label}_points"), format!("{threads}_threads")),
                &np,
                |b, _| b.iter(|| pool.install(|| sim.model.step().unwrap())),
            );
        }
    }
    group.finish();
}

criterion_group!(benches, lme_benches, material_benches, step_benches);
criterion_main!(benches);
