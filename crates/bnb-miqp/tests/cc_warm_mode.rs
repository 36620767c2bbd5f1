//! `CcSolver::set_warm_mode` on an ADMM-like sequence across a change of the problem data:
//! a first "MPC solve" (several z drifting on one solver) records the mode of every
//! iteration; the problem is then perturbed (a re-linearized LCS) and a fresh solver runs a
//! drifted sequence twice, cold and with its first call seeded by the first solve's first
//! mode. Both reach the enumeration optimum, and the seeded search costs at most its one extra
//! leaf QP per seed (a better incumbent only prunes more of the same depth-first tree).

mod support;

use bnb_miqp::{BnbError, BnbSettings, BnbStatus, CcSolver, PairSide};
use support::{enumerate_cc, normal, perturbed, random_instance, rel_diff, rng};

/// The B&B settings C3 uses: the previous mode is the only incumbent heuristic.
fn c3_settings() -> BnbSettings {
    BnbSettings { rounding_heuristic: false, lcp_heuristic: false, ..BnbSettings::default() }
}

fn drift(z: &[f64], r: &mut rand::rngs::StdRng, s: f64) -> Vec<f64> {
    z.iter().map(|v| v + s * normal(r)).collect()
}

#[test]
fn seeded_modes_keep_the_optimum_and_cost_at_most_the_seed_leaf() {
    let (nx, nl, nu, iters) = (5, 8, 2, 5);
    let mut r = rng(11);
    let (mut cold_nodes, mut seeded_nodes, mut checked, mut seeds) =
        (0usize, 0usize, 0usize, 0usize);
    for k in 0..24 {
        let inst = random_instance(&mut r, nx, nl, nu, k % 3 == 2);
        let mut first = CcSolver::new(&inst.problem, c3_settings()).unwrap();
        let mut zs = vec![inst.z.clone()];
        for _ in 1..iters {
            let next = drift(zs.last().unwrap(), &mut r, 0.3);
            zs.push(next);
        }
        let modes: Vec<Vec<PairSide>> =
            zs.iter().map(|z| first.solve(z).unwrap().mode.clone()).collect();

        let problem = perturbed(&inst.problem, &mut r, nl, 0.02);
        let zs2: Vec<Vec<f64>> = zs.iter().map(|z| drift(z, &mut r, 0.05)).collect();
        let mut cold = CcSolver::new(&problem, c3_settings()).unwrap();
        let mut seeded = CcSolver::new(&problem, c3_settings()).unwrap();
        for (it, (z, mode)) in zs2.iter().zip(&modes).enumerate() {
            // As C3 does after an LCS change: the previous solve's first mode seeds the
            // first call; later calls warm-start from their predecessor on both solvers.
            if it == 0 && !mode.is_empty() {
                seeded.set_warm_mode(mode).unwrap();
                seeds += 1;
            }
            let a = cold.solve(z).unwrap().clone();
            let b = seeded.solve(z).unwrap().clone();
            cold_nodes += a.nodes;
            seeded_nodes += b.nodes;
            let label = format!("instance {k} iteration {it}");
            match enumerate_cc(&problem, z) {
                None => {
                    assert_eq!(a.status, BnbStatus::Infeasible, "{label}");
                    assert_eq!(b.status, BnbStatus::Infeasible, "{label}");
                }
                Some((f, _)) => {
                    assert_eq!(a.status, BnbStatus::Optimal, "{label}");
                    assert_eq!(b.status, BnbStatus::Optimal, "{label}");
                    assert!(
                        rel_diff(a.objective, f) <= 1e-9,
                        "{label}: cold {} vs {f}",
                        a.objective
                    );
                    assert!(
                        rel_diff(b.objective, f) <= 1e-9,
                        "{label}: seeded {} vs {f}",
                        b.objective
                    );
                    assert!(rel_diff(b.lower_bound, f) <= 1e-9, "{label}: bound {}", b.lower_bound);
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 60, "only {checked} feasible projections checked");
    assert!(
        seeded_nodes <= cold_nodes + seeds,
        "seeding cost nodes: {seeded_nodes} seeded vs {cold_nodes} cold, {seeds} seeds"
    );
}

#[test]
fn the_optimal_mode_as_seed_is_found_at_once_and_kept() {
    // Seeding the optimum's own mode: the first leaf is optimal, so the answer is unchanged
    // and the search visits a subset of the cold search's nodes plus that one leaf.
    let mut r = rng(3);
    for k in 0..20 {
        let inst = random_instance(&mut r, 4, 6, 2, k % 2 == 0);
        let mut cold = CcSolver::new(&inst.problem, c3_settings()).unwrap();
        let a = cold.solve(&inst.z).unwrap().clone();
        if a.status != BnbStatus::Optimal {
            continue;
        }
        let mut seeded = CcSolver::new(&inst.problem, c3_settings()).unwrap();
        seeded.set_warm_mode(&a.mode).unwrap();
        let b = seeded.solve(&inst.z).unwrap();
        assert_eq!(b.status, BnbStatus::Optimal);
        assert!(rel_diff(a.objective, b.objective) <= 1e-12, "instance {k}");
        assert!(b.nodes <= a.nodes + 1, "instance {k}: {} seeded vs {} cold", b.nodes, a.nodes);
    }
}

#[test]
fn a_mode_of_the_wrong_length_is_a_typed_error() {
    let mut r = rng(1);
    let inst = random_instance(&mut r, 3, 4, 1, false);
    let mut s = CcSolver::new(&inst.problem, c3_settings()).unwrap();
    let err = s.set_warm_mode(&[PairSide::FirstZero; 3]).unwrap_err();
    match &err {
        BnbError::Dimension { field, .. } => assert_eq!(*field, "mode"),
        other => panic!("unexpected error {other:?}"),
    }
    assert!(err.to_string().contains("length 4"), "{err}");
}
