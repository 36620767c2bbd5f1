//! A second thread changes the speed of a re-linearized MPC solve, not its result: with
//! `threads = 2` the knots of each projection round are projected on a rayon pool, and every
//! re-linearized solve must match the single-threaded one exactly (u₀, δ, factorizations,
//! B&B nodes).

mod support;

use c3_admm::{C3Options, C3Solver, ProjectionMethod};
use support::{pivot_lcs, pivot_options, pivot_problem, pivot_target};

/// Per solve: u₀, δ, factorizations, B&B nodes.
type Record = (Vec<f64>, Vec<Vec<f64>>, usize, usize);

fn run(threads: usize) -> Vec<Record> {
    let lcs = pivot_lcs();
    let options = C3Options { threads, projection: ProjectionMethod::Miqp, ..pivot_options() };
    let mut solver = C3Solver::new(pivot_problem(lcs[0].clone(), 10), options).unwrap();
    let mut out = Vec::new();
    for (k, l) in lcs.iter().enumerate() {
        solver.set_lcs(vec![l.clone()]).unwrap();
        // A start off the goal that moves with k, so every solve projects something new.
        let x0: Vec<f64> = pivot_target()
            .iter()
            .enumerate()
            .map(|(i, v)| v + 0.05 * ((i + k) % 3) as f64)
            .collect();
        let sol = solver.solve(&x0).unwrap();
        out.push((sol.u0.clone(), sol.delta.clone(), sol.factorizations, sol.total_nodes()));
        // A second solve on the same LCS reuses every factorization.
        let again = solver.solve(&x0).unwrap();
        assert_eq!(again.factorizations, 0, "solve {k}: factors are cached");
    }
    out
}

#[test]
fn two_threads_give_the_same_solves_as_one() {
    let one = run(1);
    let two = run(2);
    for (k, (a, b)) in one.iter().zip(&two).enumerate() {
        assert_eq!(a.0, b.0, "solve {k}: u0");
        assert_eq!(a.1, b.1, "solve {k}: δ");
        assert_eq!(a.2, b.2, "solve {k}: factorizations");
        if k > 0 {
            // (The constructor already factored QP 0 of the first LCS.)
            assert_eq!(a.2, 6, "solve {k}: one factorization per ρ after an LCS change");
        }
        assert_eq!(a.3, b.3, "solve {k}: B&B nodes");
    }
}
