//! Per-projection time of the exact complementarity projection (`bnb_miqp::CcSolver`) on the
//! public pivoting instances and on random C3-shaped instances with n_λ ∈ {10, 20, 40}, with
//! the big-M branch and bound (`bnb_miqp::BigMSolver`, the report's model) as the baseline in
//! the same run (pivoting instances and n_λ = 10; its weak relaxation makes it impractical
//! beyond). Node counts are printed before each group.
//!
//! `cargo bench -p c3-benches --bench projection`
#![allow(clippy::print_stderr, missing_docs)]

use bnb_miqp::{BigMSolver, BnbSettings, CcProblem, CcSolver};
use c3_admm::ProjectionSetup;
use c3_benches::{PIVOT_PROJECTIONS, cc_problem, load_projections};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use faer::Mat;
use lcs_model::Dims;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::hint::black_box;

struct Instance {
    problem: CcProblem,
    z: Vec<f64>,
    big_m: f64,
}

fn load_public() -> Vec<Instance> {
    load_projections(PIVOT_PROJECTIONS)
        .expect("public projections")
        .iter()
        .map(|p| Instance {
            problem: cc_problem(p.setup()),
            z: p.z().to_vec(),
            big_m: p.setup().big_m,
        })
        .collect()
}

/// Random instances of the pivoting shape: n_x = n_λ, n_u = 4, F diagonally dominant
/// (a P-matrix, as for contact), diagonal U with the pivoting weights' spread.
fn random_instances(nl: usize, count: usize, seed: u64) -> Vec<Instance> {
    let mut r = StdRng::seed_from_u64(seed);
    let (nx, nu) = (nl, 4);
    let n = nx + nl + nu;
    (0..count)
        .map(|_| {
            let mut g = |rows: usize, cols: usize, s: f64| {
                Mat::from_fn(rows, cols, |_, _| s * r.random_range(-1.0..1.0))
            };
            let e = g(nl, nx, 1.0);
            let mut f = g(nl, nl, 0.3 / (nl as f64).sqrt());
            for i in 0..nl {
                f[(i, i)] += 1.0;
            }
            let h = g(nl, nu, 1.0);
            let c: Vec<f64> = (0..nl).map(|_| r.random_range(-1.0..1.0)).collect();
            let u = Mat::from_fn(n, n, |i, j| {
                if i == j { if i < nx + nl { 100.0 } else { 1.0 } } else { 0.0 }
            });
            let z: Vec<f64> = (0..n).map(|_| r.random_range(-2.0..2.0)).collect();
            let dims = Dims { n_x: nx, n_lambda: nl, n_u: nu };
            let setup = ProjectionSetup::new(dims, e, f, h, c, u, false, 1000.0).expect("setup");
            Instance { problem: cc_problem(&setup), z, big_m: setup.big_m }
        })
        .collect()
}

fn node_stats(label: &str, insts: &[Instance], bigm: bool) {
    let mut nodes = Vec::new();
    let mut bnodes = Vec::new();
    for inst in insts {
        let mut s = CcSolver::new(&inst.problem, BnbSettings::default()).unwrap();
        nodes.push(s.solve(&inst.z).unwrap().nodes);
        if bigm {
            let mut b = BigMSolver::new(&inst.problem, inst.big_m, BnbSettings::default()).unwrap();
            bnodes.push(b.solve(&inst.z).unwrap().nodes);
        }
    }
    let stat = |v: &mut Vec<usize>| {
        v.sort_unstable();
        if v.is_empty() {
            (0, 0, 0.0)
        } else {
            (v[v.len() / 2], v[v.len() - 1], v.iter().sum::<usize>() as f64 / v.len() as f64)
        }
    };
    let (med, max, mean) = stat(&mut nodes);
    eprintln!("{label}: CcSolver nodes median {med} mean {mean:.1} max {max}");
    if bigm {
        let (med, max, mean) = stat(&mut bnodes);
        eprintln!("{label}: BigMSolver nodes median {med} mean {mean:.1} max {max}");
    }
}

fn bench_set(c: &mut Criterion, group: &str, insts: &[Instance], bigm: bool) {
    node_stats(group, insts, bigm);
    let mut g = c.benchmark_group(format!("projection/{group}"));
    g.throughput(Throughput::Elements(insts.len() as u64));
    let mut solvers: Vec<CcSolver> =
        insts.iter().map(|i| CcSolver::new(&i.problem, BnbSettings::default()).unwrap()).collect();
    g.bench_function("cc_cold", |b| {
        b.iter(|| {
            for (s, inst) in solvers.iter_mut().zip(insts) {
                s.reset_warm_start();
                black_box(s.solve(black_box(&inst.z)).unwrap().objective);
            }
        })
    });
    // Warm: the previous call's mode and root working set, for z perturbed as between ADMM
    // iterations (a fixed perturbation per instance, alternating sign).
    let zs: Vec<[Vec<f64>; 2]> = insts
        .iter()
        .enumerate()
        .map(|(k, i)| {
            let mut r = StdRng::seed_from_u64(k as u64);
            let d: Vec<f64> = i.z.iter().map(|_| 0.02 * r.random_range(-1.0..1.0)).collect();
            [
                i.z.iter().zip(&d).map(|(a, b)| a + b).collect(),
                i.z.iter().zip(&d).map(|(a, b)| a - b).collect(),
            ]
        })
        .collect();
    let mut flip = 0;
    g.bench_function("cc_warm_perturbed_z", |b| {
        b.iter(|| {
            flip ^= 1;
            for (s, z) in solvers.iter_mut().zip(&zs) {
                black_box(s.solve(black_box(&z[flip])).unwrap().objective);
            }
        })
    });
    if bigm {
        let mut bs: Vec<BigMSolver> = insts
            .iter()
            .map(|i| BigMSolver::new(&i.problem, i.big_m, BnbSettings::default()).unwrap())
            .collect();
        g.bench_function("bigm_baseline", |b| {
            b.iter(|| {
                for (s, inst) in bs.iter_mut().zip(insts) {
                    black_box(s.solve(black_box(&inst.z)).unwrap().objective);
                }
            })
        });
    }
    g.finish();
}

fn projection(c: &mut Criterion) {
    bench_set(c, "pivot_public", &load_public(), true);
    for (nl, count, bigm) in [(10, 40, true), (20, 20, false), (40, 10, false)] {
        bench_set(c, &format!("random_nl{nl}"), &random_instances(nl, count, 7 + nl as u64), bigm);
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3)).warm_up_time(std::time::Duration::from_secs(1));
    targets = projection
}
criterion_main!(benches);
