//! One SDP projection (relaxation, native IPM, rounding, certificate) per method on public
//! pivoting projections (n_x = 10, n_λ = 10, n_u = 4), with the exact branch and bound in the
//! same run as the baseline.
//!
//! `cargo bench -p c3-benches --bench sdp_projection`
//!
//! The `sdp_projection/pivoting-order2` group times `sdp-tight` with its partial order-2
//! blocks (cliques ≤ 6, `TightOptions::order2`) against the default `sdp-tight` in the same
//! group; it takes seconds per iteration, so it has the smallest sample criterion allows.

use std::hint::black_box;
use std::time::Duration;

use bnb_miqp::{BnbSettings, CcSolver};
use c3_admm::ProjectionProblem;
use c3_admm::projection::sdp::{
    SdpProjection, SdpProjectionSettings, SdpRelaxationKind, SdpSettings, TightOptions,
};
use c3_benches::{PIVOT_PROJECTIONS, cc_problem, load_projections};
use criterion::{Criterion, criterion_group, criterion_main};

/// Instances spread over the recorded run (one with a loose Proposition 1, several tight).
const INSTANCES: [usize; 4] = [0, 3, 17, 40];

fn problems() -> Vec<ProjectionProblem> {
    let all = load_projections(PIVOT_PROJECTIONS).expect("public data");
    INSTANCES.iter().map(|&k| all[k].clone()).collect()
}

fn bench(c: &mut Criterion) {
    let problems = problems();
    let mut group = c.benchmark_group("sdp_projection/pivoting");
    group
        .sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(4));
    for kind in [SdpRelaxationKind::Lcp, SdpRelaxationKind::Miqp, SdpRelaxationKind::Tight] {
        let mut projs: Vec<SdpProjection> = problems
            .iter()
            .map(|p| {
                SdpProjection::new(p.setup().clone(), kind, SdpProjectionSettings::default())
                    .expect("setup")
            })
            .collect();
        // One iteration projects all INSTANCES; the per-projection time is that / 4.
        group.bench_function(format!("{}/x{}", kind.name(), INSTANCES.len()), |b| {
            b.iter(|| {
                for (proj, p) in projs.iter_mut().zip(&problems) {
                    black_box(proj.solve(black_box(p.z())).objective);
                }
            })
        });
    }
    let mut exact: Vec<CcSolver> = problems
        .iter()
        .map(|p| {
            let settings = BnbSettings { warm_start: false, ..BnbSettings::default() };
            CcSolver::new(&cc_problem(p.setup()), settings).expect("B&B")
        })
        .collect();
    group.bench_function(format!("miqp-bnb/x{}", INSTANCES.len()), |b| {
        b.iter(|| {
            for (s, p) in exact.iter_mut().zip(&problems) {
                black_box(s.solve(black_box(p.z())).expect("B&B").objective);
            }
        })
    });
    group.finish();
}

fn bench_order2(c: &mut Criterion) {
    let problems = problems();
    let mut group = c.benchmark_group("sdp_projection/pivoting-order2");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(20));
    let order2 = SdpSettings {
        tight: TightOptions { order2: true, order2_max_clique: 6, ..TightOptions::default() },
        ..SdpSettings::default()
    };
    for (name, settings) in [("sdp-tight", SdpSettings::default()), ("sdp-tight+order2", order2)] {
        let mut projs: Vec<SdpProjection> = problems
            .iter()
            .map(|p| {
                SdpProjection::new(p.setup().clone(), SdpRelaxationKind::Tight, settings.clone())
                    .expect("setup")
            })
            .collect();
        group.bench_function(format!("{name}/x{}", INSTANCES.len()), |b| {
            b.iter(|| {
                for (proj, p) in projs.iter_mut().zip(&problems) {
                    black_box(proj.solve(black_box(p.z())).objective);
                }
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench, bench_order2);
criterion_main!(benches);
