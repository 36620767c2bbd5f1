//! `CcSolver::update` and `CcSolver::copy_problem_from` on a sequence of changing problems
//! (re-linearized LCS rows, sometimes a new weight): the in-place solver, a solver fed by
//! copies and a fresh solver per problem give the same optimum, which is the enumeration
//! optimum; a dimension change and bad data are typed errors that leave the solver as it was.

mod support;

use bnb_miqp::{BnbError, BnbSettings, BnbStatus, CcSolver};
use support::{enumerate_cc, normal, perturbed, random_instance, random_weight, rel_diff, rng};

#[test]
fn in_place_update_matches_a_fresh_solver_on_changing_problems() {
    let (nx, nl, nu) = (4, 7, 2);
    let mut r = rng(23);
    for (seq, settings) in [
        BnbSettings { rounding_heuristic: false, lcp_heuristic: false, ..BnbSettings::default() },
        BnbSettings::default(),
    ]
    .into_iter()
    .enumerate()
    {
        let full_u = seq == 1;
        let inst = random_instance(&mut r, nx, nl, nu, full_u);
        let mut problem = inst.problem.clone();
        let mut z = inst.z.clone();
        let mut updated = CcSolver::new(&problem, settings.clone()).unwrap();
        let mut copied = CcSolver::new(&problem, settings.clone()).unwrap();
        let (mut checked, mut infeasible) = (0, 0);
        for step in 0..30 {
            if step > 0 {
                problem = perturbed(&problem, &mut r, nl, 0.1);
                if step % 7 == 0 {
                    // A new metric: the factor of U is redone too.
                    problem.u = random_weight(&mut r, nx + nl + nu, full_u);
                }
                updated.update(&problem).unwrap();
                copied.copy_problem_from(&updated).unwrap();
            }
            for _ in 0..3 {
                z.iter_mut().for_each(|v| *v += 0.3 * normal(&mut r));
                let a = updated.solve(&z).unwrap().clone();
                let b = copied.solve(&z).unwrap().clone();
                let c =
                    CcSolver::new(&problem, settings.clone()).unwrap().solve(&z).unwrap().clone();
                let label = format!("sequence {seq} step {step}");
                match enumerate_cc(&problem, &z) {
                    None => {
                        for s in [&a, &b, &c] {
                            assert_eq!(s.status, BnbStatus::Infeasible, "{label}");
                        }
                        infeasible += 1;
                    }
                    Some((f, _)) => {
                        for (name, s) in [("updated", &a), ("copied", &b), ("fresh", &c)] {
                            assert_eq!(s.status, BnbStatus::Optimal, "{label} {name}");
                            assert!(
                                rel_diff(s.objective, f) <= 1e-9,
                                "{label} {name}: {} vs enumeration {f}",
                                s.objective
                            );
                        }
                        let scale = c.v.iter().fold(1.0f64, |m, v| m.max(v.abs()));
                        for (x, y) in a.v.iter().zip(&c.v) {
                            assert!((x - y).abs() <= 1e-6 * scale, "{label}: v {x} vs {y}");
                        }
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked >= 60, "sequence {seq}: only {checked} feasible ({infeasible} not)");
    }
}

#[test]
fn update_rejects_other_dimensions_and_bad_data_without_changing_the_solver() {
    let mut r = rng(5);
    let inst = random_instance(&mut r, 3, 4, 1, false);
    let mut solver = CcSolver::new(&inst.problem, BnbSettings::default()).unwrap();
    let before = solver.solve(&inst.z).unwrap().clone();

    let other = random_instance(&mut r, 3, 5, 1, false);
    match solver.update(&other.problem) {
        Err(BnbError::Dimension { field, .. }) => assert_eq!(field, "u"),
        e => panic!("expected a dimension error, got {e:?}"),
    }
    let mut fewer = inst.problem.clone();
    fewer.pairs.pop();
    match solver.update(&fewer) {
        Err(BnbError::Dimension { field, .. }) => assert_eq!(field, "pairs"),
        e => panic!("expected a dimension error, got {e:?}"),
    }
    let other_solver = CcSolver::new(&other.problem, BnbSettings::default()).unwrap();
    assert!(matches!(solver.copy_problem_from(&other_solver), Err(BnbError::Dimension { .. })));

    let mut nan = perturbed(&inst.problem, &mut r, 4, 0.1);
    nan.b[5] = f64::NAN;
    assert!(matches!(solver.update(&nan), Err(BnbError::NonFinite { field: "b", .. })));
    let mut indefinite = perturbed(&inst.problem, &mut r, 4, 0.1);
    indefinite.u[(2, 2)] = -1.0;
    assert!(matches!(solver.update(&indefinite), Err(BnbError::NotPositiveDefinite { .. })));
    let mut twice = perturbed(&inst.problem, &mut r, 4, 0.1);
    twice.pairs[1] = twice.pairs[0];
    assert!(matches!(solver.update(&twice), Err(BnbError::InvalidPair { .. })));

    // Still the original problem: a cold solve gives the same answer as before.
    solver.reset_warm_start();
    let after = solver.solve(&inst.z).unwrap();
    assert_eq!(after.status, before.status);
    assert!(rel_diff(after.objective, before.objective) <= 1e-12);
}
