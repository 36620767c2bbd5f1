//! One C3 MPC solve of pivoting size (n_x = 10, n_λ = 10, n_u = 4): the public pivoting
//! linearizations (`data/pivot_lcs_public.json`) with the §3.3 costs (Q = diag(100, 11, 100,
//! 9, 100, 11, 50, 1, 50, 1), R = 0.01 I, G = 0.02 I, U = blkdiag(1000 I, I, I), ρ_s = 1.1,
//! 5 ADMM iterations, N = 10, exact MIQP projection), and the time against N ∈ {5, 10, 20, 40}.
//!
//! Every iteration takes the next of the 10 linearizations (as a re-linearizing controller
//! does, so every solve refactors the QP and updates the B&B projectors' data in place) and
//! solves from the state it was taken at. Baselines in the same run: the dense-KKT QP step and the big-M B&B
//! projection. `same_lcs` keeps one LCS, which exercises the cached factorizations and the
//! warm starts across solves.
//!
//! `cargo bench -p c3-benches --bench mpc`
#![allow(clippy::print_stderr, missing_docs)]

use std::hint::black_box;
use std::time::Duration;

use c3_admm::{BlockWeights, C3Costs, C3Options, C3Problem, C3Solver, ProjectionMethod, QpMethod};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use faer::Mat;
use lcs_model::{Lcs, LcsData};

struct Point {
    lcs: Lcs,
    x: Vec<f64>,
}

fn points() -> Vec<Point> {
    #[derive(serde::Deserialize)]
    struct Raw {
        #[serde(flatten)]
        lcs: LcsData,
        x: Vec<f64>,
    }
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/pivot_lcs_public.json");
    let raw: Vec<Raw> = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    raw.into_iter().map(|r| Point { lcs: Lcs::from_data(&r.lcs).unwrap(), x: r.x }).collect()
}

fn diag(v: &[f64]) -> Mat<f64> {
    Mat::from_fn(v.len(), v.len(), |i, j| if i == j { v[i] } else { 0.0 })
}

fn solver(first: &Lcs, horizon: usize, projection: ProjectionMethod, qp: QpMethod) -> C3Solver {
    solver_threads(first, horizon, projection, qp, 1)
}

/// `threads > 1` projects the knots on a rayon pool of that size (results are identical).
fn solver_threads(
    first: &Lcs,
    horizon: usize,
    projection: ProjectionMethod,
    qp: QpMethod,
    threads: usize,
) -> C3Solver {
    let q = diag(&[100.0, 11.0, 100.0, 9.0, 100.0, 11.0, 50.0, 1.0, 50.0, 1.0]);
    let costs = C3Costs::uniform(q.clone(), diag(&[0.01; 4]), q, horizon, 1.0).unwrap();
    let target =
        vec![0.0, 0.0, 2f64.sqrt(), 0.0, std::f64::consts::FRAC_PI_4, 0.0, 0.9, 0.0, 0.9, 0.0];
    let problem =
        C3Problem::new(vec![first.clone()], costs).unwrap().with_target(vec![target]).unwrap();
    let options = C3Options {
        admm_iter: 5,
        rho_scale: 1.1,
        g: BlockWeights::scalars(0.02, 0.02, 0.02, 0.02),
        u: BlockWeights::scalars(1000.0, 1.0, 1.0, 1.0),
        scale_lcs: false,
        projection,
        qp,
        threads,
        ..C3Options::default()
    };
    C3Solver::new(problem, options).unwrap()
}

/// Mean B&B nodes and QP factorizations per solve over one pass of the linearizations.
fn report(name: &str, s: &mut C3Solver, pts: &[Point], relinearize: bool) {
    let (mut nodes, mut fact, mut fails) = (0, 0, 0);
    for p in pts {
        if relinearize {
            s.set_lcs(vec![p.lcs.clone()]).unwrap();
        }
        let sol = s.solve(&p.x).unwrap();
        nodes += sol.total_nodes();
        fact += sol.factorizations;
        fails += sol.qp_failures + sol.projection_failures;
    }
    let k = pts.len() as f64;
    eprintln!(
        "{name}: {:.1} nodes/solve, {:.1} factorizations/solve, {fails} failures",
        nodes as f64 / k,
        fact as f64 / k
    );
}

fn bench_pivot(c: &mut Criterion) {
    let pts = points();
    let mut g = c.benchmark_group("mpc_pivot_n10");
    g.sample_size(40).measurement_time(Duration::from_secs(4));
    let cases = [
        ("miqp_riccati", ProjectionMethod::Miqp, QpMethod::Riccati),
        ("miqp_dense_kkt", ProjectionMethod::Miqp, QpMethod::DenseKkt),
    ];
    for (name, method, qp) in cases {
        relinearized(&mut g, name, &pts, solver(&pts[0].lcs, 10, method, qp));
    }
    // Both cores of the machine: the ten knot projections of a round split over two threads.
    let s2 = solver_threads(&pts[0].lcs, 10, ProjectionMethod::Miqp, QpMethod::Riccati, 2);
    relinearized(&mut g, "miqp_riccati_2_threads", &pts, s2);
    let mut s = solver(&pts[0].lcs, 10, ProjectionMethod::Miqp, QpMethod::Riccati);
    report("miqp_same_lcs", &mut s, &pts, false);
    let mut i = 0;
    g.bench_function("miqp_riccati_same_lcs", |b| {
        b.iter(|| {
            let p = &pts[i % pts.len()];
            i += 1;
            black_box(s.solve(black_box(&p.x)).unwrap().u0[0])
        })
    });
    g.finish();
    // The big-M model's weak relaxation makes it ~100× slower: fewer samples.
    let mut g = c.benchmark_group("mpc_pivot_n10_bigm");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    let s = solver(&pts[0].lcs, 10, ProjectionMethod::MiqpBigM, QpMethod::Riccati);
    relinearized(&mut g, "miqp_bigm_riccati", &pts, s);
    g.finish();
}

/// Benchmarks one solve per iteration, cycling through the linearizations.
fn relinearized(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    pts: &[Point],
    mut s: C3Solver,
) {
    report(name, &mut s, pts, true);
    let mut i = 0;
    g.bench_function(name, |b| {
        b.iter(|| {
            let p = &pts[i % pts.len()];
            i += 1;
            s.set_lcs(vec![p.lcs.clone()]).unwrap();
            black_box(s.solve(black_box(&p.x)).unwrap().u0[0])
        })
    });
}

fn bench_horizon(c: &mut Criterion) {
    let pts = points();
    let mut g = c.benchmark_group("mpc_pivot_horizon");
    g.sample_size(20).measurement_time(Duration::from_secs(4));
    for horizon in [5usize, 10, 20, 40] {
        let mut s = solver(&pts[0].lcs, horizon, ProjectionMethod::Miqp, QpMethod::Riccati);
        report(&format!("N = {horizon}"), &mut s, &pts, true);
        let mut i = 0;
        g.bench_with_input(BenchmarkId::new("miqp_riccati", horizon), &horizon, |b, _| {
            b.iter(|| {
                let p = &pts[i % pts.len()];
                i += 1;
                s.set_lcs(vec![p.lcs.clone()]).unwrap();
                black_box(s.solve(black_box(&p.x)).unwrap().u0[0])
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench_pivot, bench_horizon);
criterion_main!(benches);
