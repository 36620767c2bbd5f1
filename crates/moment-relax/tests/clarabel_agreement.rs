//! The native interior-point method against clarabel's PSD cones on the same SDPs: the svec
//! convention, ≥ 50 random strictly feasible SDPs, relaxations of POPs and the report's
//! Proposition 1 on the public pivoting instances (objectives agree to 1e-6 relative).
#![cfg(feature = "clarabel")]

mod common;

use common::pivot;
use faer::Mat;
use moment_relax::{
    ClarabelBackend, NativeIpm, Polynomial, Pop, Relaxation, SdpSolver, SdpStatus, smat, svec,
    svec_index,
};

fn agree(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn svec_convention_on_a_3x3_case() {
    let a = Mat::from_fn(3, 3, |i, j| [[1.0, 2.0, 3.0], [2.0, 4.0, 5.0], [3.0, 5.0, 6.0]][i][j]);
    let b = Mat::from_fn(3, 3, |i, j| [[2.0, -1.0, 0.5], [-1.0, 3.0, 1.0], [0.5, 1.0, 1.0]][i][j]);
    let (sa, sb) = (svec(&a), svec(&b));
    let r2 = std::f64::consts::SQRT_2;
    // Upper triangle column by column: (0,0), (0,1), (1,1), (0,2), (1,2), (2,2).
    let expected = [1.0, 2.0 * r2, 4.0, 3.0 * r2, 5.0 * r2, 6.0];
    for (x, e) in sa.iter().zip(expected) {
        assert!((x - e).abs() < 1e-15);
    }
    assert_eq!((svec_index(0, 2), svec_index(2, 1)), (3, 4));
    let tr: f64 = (0..3).map(|i| (0..3).map(|j| a[(i, j)] * b[(j, i)]).sum::<f64>()).sum();
    let dot: f64 = sa.iter().zip(&sb).map(|(x, y)| x * y).sum();
    assert!((tr - dot).abs() < 1e-12, "svec(A)·svec(B) = tr(AB)");
    let back = smat(&sa, 3);
    assert!((0..3).all(|i| (0..3).all(|j| (back[(i, j)] - a[(i, j)]).abs() < 1e-15)));
}

#[test]
fn native_and_clarabel_agree_on_random_sdps() {
    for seed in 0..60 {
        let p = common::random_sdp(seed);
        let n = NativeIpm::default().solve(&p).unwrap();
        let c = ClarabelBackend::default().solve(&p).unwrap();
        assert!(matches!(n.status, SdpStatus::Optimal | SdpStatus::Inaccurate), "seed {seed}");
        assert!(
            matches!(c.status, SdpStatus::Optimal | SdpStatus::Inaccurate),
            "seed {seed}: {:?}",
            c.status
        );
        assert!(
            agree(n.primal_objective, c.primal_objective),
            "seed {seed}: {} vs {}",
            n.primal_objective,
            c.primal_objective
        );
        assert!(
            agree(n.dual_objective, c.dual_objective),
            "seed {seed}: {} vs {}",
            n.dual_objective,
            c.dual_objective
        );
    }
}

#[test]
fn native_and_clarabel_agree_on_relaxations() {
    let x = Polynomial::var(0);
    let y = Polynomial::var(1);
    let z = Polynomial::var(2);
    let pops = [
        (Pop::new(2, &x * &y).inequality(1.0 - &x * &x - &y * &y), 1),
        (Pop::new(3, &x * &y - &y * &z + 0.5 * &x * &z).bound_all(-1.0, 1.0), 1),
        (Pop::new(3, &x * &y - &y * &z + 0.5 * &x * &z).bound_all(-1.0, 1.0), 2),
        (
            Pop::new(
                2,
                x.pow(4) * y.pow(2) + x.pow(2) * y.pow(4) - 3.0 * x.pow(2) * y.pow(2) + 1.0,
            )
            .bound_all(-2.0, 2.0),
            3,
        ),
    ];
    for (k, (pop, order)) in pops.iter().enumerate() {
        let r = Relaxation::new(pop, *order).unwrap();
        let n = NativeIpm::default().solve(r.sdp()).unwrap();
        let c = ClarabelBackend::default().solve(r.sdp()).unwrap();
        assert!(
            agree(n.dual_objective, c.dual_objective),
            "pop {k}: {} vs {}",
            n.dual_objective,
            c.dual_objective
        );
    }
}

#[test]
fn proposition_1_agrees_with_clarabel_on_the_pivoting_instances() {
    for (k, p) in pivot::load().iter().enumerate().take(20) {
        let hand = p.hand_built();
        let n = NativeIpm::default().solve(&hand).unwrap();
        let c = ClarabelBackend::default().solve(&hand).unwrap();
        // The native method may stop at its best iterate just above the 1e-8 gap
        // (`Inaccurate`, as in tests/pivoting.rs); the objectives must agree either way.
        assert!(
            matches!(n.status, SdpStatus::Optimal | SdpStatus::Inaccurate),
            "instance {k}: {:?}",
            n.status
        );
        assert!(n.residuals.gap <= 1e-6, "instance {k}: gap {}", n.residuals.gap);
        assert!(
            matches!(c.status, SdpStatus::Optimal | SdpStatus::Inaccurate),
            "instance {k}: {:?}",
            c.status
        );
        assert!(
            agree(n.primal_objective, c.primal_objective),
            "instance {k}: {} vs {}",
            n.primal_objective,
            c.primal_objective
        );
        assert!(c.dual_objective <= p.exact_objective * (1.0 + 1e-7) + 1e-7);
    }
}
