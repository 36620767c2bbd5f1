//! The range reduction (`RangeReduction`, `IpmSettings::reduce_range`, on by default in
//! `NativeIpm`): on SDPs whose rows see only a subspace of a block, the reduced solve gives the
//! unreduced solve's value, its solution mapped back is PSD and solves the original SDP (its
//! residuals there), and infeasible / unbounded statuses carry over. Problems whose rows span
//! every block are left alone.

mod common;

use common::{max_abs, min_eig, pivot};
use faer::Mat;
use moment_relax::{
    AffineForm, IpmSettings, NativeIpm, Polynomial, Pop, RangeReduction, Relaxation, SdpConstraint,
    SdpProblem, SdpSolution, SdpSolver, SdpStatus, SymMatrix,
};
use proptest::prelude::*;

fn solve(p: &SdpProblem, reduce_range: bool) -> SdpSolution {
    let settings = IpmSettings { reduce_range, ..IpmSettings::default() };
    NativeIpm::new(settings).solve(p).expect("valid SDP")
}

/// Both solves agree and the mapped-back solution is a PSD solution of `p`.
fn agree(p: &SdpProblem, what: &str) -> Result<(), String> {
    let whole = solve(p, false);
    let reduced = solve(p, true);
    if whole.status != reduced.status {
        return Err(format!(
            "{what}: status {:?} whole, {:?} reduced",
            whole.status, reduced.status
        ));
    }
    if whole.status != SdpStatus::Optimal {
        return Ok(());
    }
    let (a, b) = (whole.primal_objective, reduced.primal_objective);
    if (a - b).abs() > 1e-6 * (1.0 + a.abs()) {
        return Err(format!("{what}: objective {b} reduced vs {a} whole"));
    }
    let r = reduced.residuals;
    if r.primal > 1e-7 || r.dual > 1e-7 || r.gap > 1e-7 {
        return Err(format!("{what}: residuals on the original {r:?}"));
    }
    for ((x, s), &n) in reduced.x_blocks.iter().zip(&reduced.s_blocks).zip(&p.blocks) {
        if x.nrows() != n || s.nrows() != n {
            return Err(format!("{what}: X of side {} for a block of {n}", x.nrows()));
        }
        for (name, m) in [("X", x), ("S", s)] {
            let lo = min_eig(m);
            if lo < -1e-7 * max_abs(m).max(1.0) {
                return Err(format!("{what}: λ_min({name}) = {lo}"));
            }
        }
    }
    Ok(())
}

/// min (x − z)ᵀQ(x − z) over x ∈ Rⁿ with rows that see only `seen` combinations of x: unit
/// variables (x_j ≥ lo_j) and dense ones (aᵀx ≥ b), plus one product row (x₀·x₁ ≤ 1).
fn qp_pop(n: usize, q: &Mat<f64>, z: &[f64], units: &[usize], dense: &[Vec<f64>]) -> Pop {
    let d: Vec<Polynomial> = (0..n).map(|i| Polynomial::var(i as u16) - z[i]).collect();
    let mut f = Polynomial::zero();
    for i in 0..n {
        for j in 0..n {
            f = f + q[(i, j)] * &d[i] * &d[j];
        }
    }
    let mut pop = Pop::new(n, f);
    for &j in units {
        pop = pop.inequality(Polynomial::var(j as u16) + 0.5);
    }
    for a in dense {
        pop = pop.inequality(Polynomial::affine(1.0, a));
    }
    if units.len() >= 2 {
        let (u0, u1) = (units[0] as u16, units[1] as u16);
        pop = pop.inequality(1.0 - Polynomial::var(u0) * Polynomial::var(u1));
    }
    pop
}

/// (n, Q, z, unit rows, dense rows) of [`qp_pop`].
type QpCase = (usize, Mat<f64>, Vec<f64>, Vec<usize>, Vec<Vec<f64>>);

fn qp_problem() -> impl Strategy<Value = QpCase> {
    (4usize..=8).prop_flat_map(|n| {
        (
            prop::collection::vec(-1.0f64..1.0, n * n),
            prop::collection::vec(-2.0f64..2.0, n),
            prop::collection::vec(0usize..n, 1..=3),
            prop::collection::vec(prop::collection::vec(-1.0f64..1.0, n), 0..=2),
        )
            .prop_map(move |(g, z, units, dense)| {
                let g = Mat::from_fn(n, n, |i, j| g[i * n + j]);
                let q = Mat::from_fn(n, n, |i, j| {
                    (0..n).map(|k| g[(i, k)] * g[(j, k)]).sum::<f64>() / n as f64
                        + if i == j { 0.3 } else { 0.0 }
                });
                let mut units = units;
                units.sort_unstable();
                units.dedup();
                (n, q, z, units, dense)
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn random_qp_relaxations_reduce_to_the_same_solution(
        (n, q, z, units, dense) in qp_problem()
    ) {
        let pop = qp_pop(n, &q, &z, &units, &dense);
        let relax = Relaxation::new(&pop, 1).expect("relaxation");
        let sdp = relax.sdp();
        let red = RangeReduction::new(sdp);
        // The rows see 1 + |units| + |dense| directions at most, fewer than 1 + n when any
        // direction is left.
        if units.len() + dense.len() < n {
            let red = red.as_ref().expect("a reducible block");
            let (_, from, to) = red.reduced_blocks()[0];
            prop_assert_eq!(from, n + 1);
            prop_assert!(to <= 1 + units.len() + dense.len(), "side {} for {:?} {}", to, units, dense.len());
        }
        agree(sdp, "random QP").map_err(TestCaseError::fail)?;
    }
}

#[test]
fn proposition_1_on_the_pivoting_projections_reduces_to_side_17() {
    for (k, p) in pivot::load().iter().enumerate().step_by(3) {
        let relax = p.engine_built();
        let red = RangeReduction::new(relax.sdp()).expect("reducible");
        // [E H] has rank 6 of 10: the rows see 1, λ (10) and 6 directions of (x, u).
        assert_eq!(red.reduced_blocks(), vec![(0, 25, 17)], "instance {k}");
        agree(relax.sdp(), &format!("pivoting[{k}]")).unwrap_or_else(|e| panic!("{e}"));
        // The hand-written SDP (4)–(10) is the same problem: the same value.
        let hand = solve(&p.hand_built(), true);
        let eng = solve(relax.sdp(), true);
        assert!(
            (hand.dual_objective - eng.dual_objective).abs()
                <= 1e-6 * (1.0 + hand.dual_objective.abs()),
            "instance {k}"
        );
    }
}

#[test]
fn rows_that_span_the_block_or_a_semidefinite_complement_leave_it_alone() {
    // Every variable in a row: nothing to reduce.
    let q = Mat::<f64>::identity(3, 3);
    let pop = qp_pop(3, &q, &[0.5, -0.2, 0.1], &[0, 1, 2], &[]);
    assert!(RangeReduction::new(Relaxation::new(&pop, 1).unwrap().sdp()).is_none());
    // x₂ in no row but also not in the objective's quadratic part: C_NN is singular.
    let f = Polynomial::var(0) * Polynomial::var(0) + Polynomial::var(1) * Polynomial::var(1)
        - Polynomial::var(2);
    let pop = Pop::new(3, f).inequality(Polynomial::var(0)).inequality(Polynomial::var(1));
    let sdp = Relaxation::new(&pop, 1).unwrap().sdp().clone();
    assert!(RangeReduction::new(&sdp).is_none());
}

#[test]
fn infeasible_and_unbounded_statuses_carry_over() {
    // x₀ ≥ 1 and x₀ ≤ 0, with x₁, x₂ only in the objective.
    let obj = |lin0: f64| {
        lin0 * Polynomial::var(0)
            + Polynomial::var(1) * Polynomial::var(1)
            + Polynomial::var(2) * Polynomial::var(2)
            + Polynomial::var(1) * Polynomial::var(2) * 0.5
    };
    let infeasible =
        Pop::new(3, obj(1.0)).inequality(Polynomial::var(0) - 1.0).inequality(-Polynomial::var(0));
    let sdp = Relaxation::new(&infeasible, 1).unwrap().sdp().clone();
    assert!(RangeReduction::new(&sdp).is_some());
    assert_eq!(solve(&sdp, false).status, SdpStatus::Infeasible);
    assert_eq!(solve(&sdp, true).status, SdpStatus::Infeasible);
    // min −x₀² over x₀ ≥ −1: unbounded along x₀, which the rows see, with the ray e₀e₀ᵀ.
    let f = obj(0.0) - Polynomial::var(0) * Polynomial::var(0);
    let unbounded = Pop::new(3, f).inequality(Polynomial::var(0) + 1.0);
    let sdp = Relaxation::new(&unbounded, 1).unwrap().sdp().clone();
    assert!(RangeReduction::new(&sdp).is_some());
    assert_eq!(solve(&sdp, false).status, SdpStatus::Unbounded);
    assert_eq!(solve(&sdp, true).status, SdpStatus::Unbounded);
}

#[test]
fn dense_row_directions_are_reduced_exactly() {
    // Rows on x₀ + x₁ − x₂ and on x₃ only: the rows see 1, x₃ and one dense direction.
    let n = 6;
    let q = Mat::from_fn(n, n, |i, j| if i == j { 1.0 + 0.1 * i as f64 } else { 0.05 });
    let z: Vec<f64> = (0..n).map(|i| (i as f64 * 1.3).sin()).collect();
    let a = vec![1.0, 1.0, -1.0, 0.0, 0.0, 0.0];
    let pop = qp_pop(n, &q, &z, &[3], std::slice::from_ref(&a));
    let mut relax = Relaxation::new(&pop, 1).unwrap();
    // And a product of the two rows, an RLT-style quadratic row.
    let row = AffineForm::new(1.0, a);
    let x3 = AffineForm::new(0.5, (0..n).map(|j| f64::from(u8::from(j == 3))).collect());
    relax.add_affine_product(&row, &x3, 0.0, f64::INFINITY).unwrap();
    let red = RangeReduction::new(relax.sdp()).expect("reducible");
    assert_eq!(red.reduced_blocks(), vec![(0, 7, 3)]);
    agree(relax.sdp(), "dense").unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn malformed_problems_are_not_reduced_and_solvers_report_them() {
    let q = Mat::<f64>::identity(4, 4);
    let pop = qp_pop(4, &q, &[0.5, -0.2, 0.1, 0.3], &[0], &[]);
    let mut sdp = Relaxation::new(&pop, 1).unwrap().sdp().clone();
    assert!(RangeReduction::new(&sdp).is_some());
    // A row matrix of the wrong side: no reduction, and the solve is an error, not a panic.
    sdp.constraints[1].a_blocks[0] = SymMatrix::zeros(3);
    assert!(RangeReduction::new(&sdp).is_none());
    assert!(NativeIpm::default().solve(&sdp).is_err());
}

#[test]
fn a_row_barely_outside_a_subspace_keeps_that_direction() {
    // Rows X₀₀ = 1 and ⟨vvᵀ, X⟩ = 1 with v = e₀ + 3e-7·e₁: the rows see e₁, barely. Reducing
    // to span{e₀} would drop that and report 0.75 for the value 1; span{e₀, e₁} is exact.
    let mut p = SdpProblem::new(vec![3], 0, 0);
    let mut c = SymMatrix::zeros(3);
    c.add_entry(0, 0, 1.0);
    c.add_entry(0, 1, 0.5);
    c.add_entry(1, 1, 1.0);
    c.add_entry(2, 2, 1.0);
    p.c_blocks[0] = c;
    let mut norm = SdpConstraint::new(&[3], 1.0, 1.0);
    norm.a_blocks[0].add_entry(0, 0, 1.0);
    let v = vec![1.0, 3e-7, 0.0];
    let mut row = SdpConstraint::new(&[3], 1.0, 1.0);
    row.a_blocks[0].add_outer(1.0, v.clone(), v);
    p.constraints = vec![norm, row];
    let red = RangeReduction::new(&p).expect("e₂ is unseen");
    assert_eq!(red.reduced_blocks(), vec![(0, 3, 2)], "e₁ is kept");
    let (whole, reduced) = (solve(&p, false), solve(&p, true));
    assert!((whole.primal_objective - reduced.primal_objective).abs() < 1e-6);
    assert!((reduced.primal_objective - 1.0).abs() < 1e-5, "{}", reduced.primal_objective);
}

/// A block with C = I and X₀₀ = 1, for the adversarial cases below.
fn identity_problem(n: usize) -> SdpProblem {
    let mut p = SdpProblem::new(vec![n], 0, 0);
    for i in 0..n {
        p.c_blocks[0].add_entry(i, i, 1.0);
    }
    let mut one = SdpConstraint::new(&[n], 1.0, 1.0);
    one.a_blocks[0].add_entry(0, 0, 1.0);
    p.constraints.push(one);
    p
}

/// Cases a review found (session 7): an explicit zero entry (the reduced row indexed a
/// coordinate that was not kept and the model panicked), a row of two huge terms that cancel
/// to a row outside the R read off its factors (reported Infeasible), lopsided factors whose
/// norms under- and overflow (R lost a direction), and an objective coefficient 1e-16 of C's
/// largest (dropped from S). Each solves to the unreduced problem's value, or is not reduced.
#[test]
fn adversarial_rows_are_reduced_exactly_or_not_at_all() {
    // Zero entry: X₀₀ ≤ 2 written with an extra (1, 2, 0.0) entry; optimum 1.
    let mut p = identity_problem(3);
    let mut row = SdpConstraint::new(&[3], f64::NEG_INFINITY, 2.0);
    row.a_blocks[0].add_entry(0, 0, 1.0);
    row.a_blocks[0].add_entry(1, 2, 0.0);
    p.constraints.push(row);
    let sol = solve(&p, true);
    assert_eq!(sol.status, SdpStatus::Optimal);
    assert!((sol.primal_objective - 1.0).abs() < 1e-6);

    // w·f₂f₂ᵀ − w·f₁f₁ᵀ with f₂ = f₁ + εe₃, w = 1/(2ε): the row X₁₃ + X₂₃ = 1.
    let eps = 1e-12 * 2f64.sqrt();
    let f1 = vec![0.0, 1.0, 1.0, 0.0];
    let f2 = vec![0.0, 1.0, 1.0, eps];
    let mut p = identity_problem(4);
    let mut row = SdpConstraint::new(&[4], 1.0, 1.0);
    row.a_blocks[0].add_outer(0.5 / eps, f2.clone(), f2);
    row.a_blocks[0].add_outer(-0.5 / eps, f1.clone(), f1);
    p.constraints.push(row);
    assert!(RangeReduction::new(&p).is_none(), "the cancelling row keeps the block whole");

    // ½(abᵀ + baᵀ) with a = 1e-200·(0, 1, 1), b = 1e200·(0, 1, 1): X₁₁ + 2X₁₂ + X₂₂ = 1,
    // optimum 1 + 1/2.
    let mut p = identity_problem(3);
    let mut row = SdpConstraint::new(&[3], 1.0, 1.0);
    row.a_blocks[0].add_outer(1.0, vec![0.0, 1e-200, 1e-200], vec![0.0, 1e200, 1e200]);
    p.constraints.push(row);
    let red = RangeReduction::new(&p).expect("reduces");
    assert_eq!(red.reduced_blocks(), vec![(0, 3, 2)]);
    let sol = solve(&p, true);
    assert_eq!(sol.status, SdpStatus::Optimal);
    assert!((sol.primal_objective - 1.5).abs() < 1e-6, "{}", sol.primal_objective);

    // C = diag(1, 1e16, 1e16), X₁₁ = 0: the coefficient 1 on X₀₀ must survive; optimum 1.
    let mut p = SdpProblem::new(vec![3], 0, 0);
    p.c_blocks[0].add_entry(0, 0, 1.0);
    p.c_blocks[0].add_entry(1, 1, 1e16);
    p.c_blocks[0].add_entry(2, 2, 1e16);
    let mut one = SdpConstraint::new(&[3], 1.0, 1.0);
    one.a_blocks[0].add_entry(0, 0, 1.0);
    p.constraints.push(one);
    let mut zero = SdpConstraint::new(&[3], 0.0, 0.0);
    zero.a_blocks[0].add_entry(1, 1, 1.0);
    p.constraints.push(zero);
    let sol = solve(&p, true);
    assert_eq!(sol.status, SdpStatus::Optimal);
    assert!((sol.primal_objective - 1.0).abs() < 1e-6, "{}", sol.primal_objective);
}
