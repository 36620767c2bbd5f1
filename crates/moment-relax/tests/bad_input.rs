//! Bad POPs and SDPs: typed errors for malformed input, statuses for infeasible and
//! unbounded problems.

use moment_relax::{
    AffineForm, IpmSettings, NativeIpm, Polynomial, Pop, RelaxError, Relaxation, SdpConstraint,
    SdpProblem, SdpSolver, SdpStatus,
};

#[test]
fn nan_coefficient_is_an_error_naming_the_polynomial() {
    let x = Polynomial::var(0);
    let pop = Pop::new(1, &x * &x).inequality(f64::NAN * &x + 1.0);
    match Relaxation::new(&pop, 1) {
        Err(RelaxError::NonFinite { field, .. }) => {
            assert!(field.starts_with("inequalities[0]"), "{field}")
        }
        other => panic!("expected NonFinite, got {other:?}"),
    }
}

#[test]
fn variable_out_of_range_is_an_error() {
    let pop = Pop::new(2, Polynomial::var(2));
    match Relaxation::new(&pop, 1) {
        Err(RelaxError::VariableOutOfRange { field, var, n }) => {
            assert_eq!((field.as_str(), var, n), ("objective, term 0", 2, 2));
        }
        other => panic!("expected VariableOutOfRange, got {other:?}"),
    }
    let json = r#"{"n": 1, "objective": [{"c": 1.0, "m": [[3, 2]]}]}"#;
    let err = serde_json::from_str::<Pop>(json).unwrap_err().to_string();
    assert!(err.contains("variable 3"), "{err}");
}

#[test]
fn degree_too_high_and_bad_bounds_are_errors() {
    let x = Polynomial::var(0);
    let pop = Pop::new(1, x.pow(4));
    assert!(matches!(Relaxation::new(&pop, 1), Err(RelaxError::DegreeTooHigh { .. })));
    let pop = Pop::new(1, x.clone()).bound(0, 2.0, 1.0);
    assert!(matches!(Relaxation::new(&pop, 1), Err(RelaxError::EmptyRange { .. })));
    assert!(matches!(
        Relaxation::new(&Pop::new(1, x.clone()), 0),
        Err(RelaxError::Parameter { .. })
    ));
    let mut r = Relaxation::new(&Pop::new(2, x), 1).unwrap();
    let bad = AffineForm::new(0.0, vec![1.0]);
    assert!(matches!(r.add_affine_row(&bad, 0.0, 1.0), Err(RelaxError::Shape { .. })));
}

#[test]
fn unbounded_relaxation_is_reported_as_unbounded() {
    // min −x²: X = e₁e₁ᵀ is a primal ray (a certificate).
    let x = Polynomial::var(0);
    let r = Relaxation::new(&Pop::new(1, -(&x * &x)), 1).unwrap();
    assert_eq!(NativeIpm::default().solve(r.sdp()).unwrap().status, SdpStatus::Unbounded);
    // min x: unbounded without a ray (the dual is only weakly infeasible). The iterates
    // diverge; the solver must not claim a bound.
    let r = Relaxation::new(&Pop::new(1, x), 1).unwrap();
    let st = NativeIpm::default().solve(r.sdp()).unwrap().status;
    assert!(matches!(st, SdpStatus::Unbounded | SdpStatus::Failed), "{st:?}");
}

#[test]
fn infeasible_constraints_are_reported_as_infeasible() {
    // x ≥ 1 and 1 − x² ≥ 0.5 (|x| ≤ 0.707): no point, and the order-1 relaxation already
    // sees it (X₁₁ ≥ x² ≥ 1 but X₁₁ ≤ 0.5).
    let x = Polynomial::var(0);
    let pop = Pop::new(1, x.clone()).inequality(&x - 1.0).inequality(0.5 - &x * &x);
    let r = Relaxation::new(&pop, 1).unwrap();
    let sol = NativeIpm::default().solve(r.sdp()).unwrap();
    assert_eq!(sol.status, SdpStatus::Infeasible);
    // An empty row 0 ∈ [1, 2] is infeasible without iterating.
    let mut p = SdpProblem::new(vec![2], 0, 0);
    p.constraints.push(SdpConstraint::new(&[2], 1.0, 2.0));
    assert_eq!(NativeIpm::default().solve(&p).unwrap().status, SdpStatus::Infeasible);
}

#[test]
fn malformed_sdps_and_settings_are_errors() {
    let mut p = SdpProblem::new(vec![2], 0, 0);
    let mut c = SdpConstraint::new(&[2], 0.0, 0.0);
    c.a_blocks[0].add_entry(0, 5, 1.0);
    p.constraints.push(c);
    assert!(matches!(NativeIpm::default().solve(&p), Err(RelaxError::Shape { .. })));
    let p = SdpProblem::new(vec![2], 0, 0);
    let bad = IpmSettings { tol_gap: -1.0, ..IpmSettings::default() };
    assert!(matches!(NativeIpm::new(bad).solve(&p), Err(RelaxError::Parameter { .. })));
    for v in [f64::NAN, -1e-9] {
        let bad = IpmSettings { refine_below: v, ..IpmSettings::default() };
        let err = NativeIpm::new(bad).solve(&p);
        assert!(
            matches!(&err, Err(RelaxError::Parameter { field, .. }) if field == "refine_below"),
            "{v}: {err:?}"
        );
    }
    let mut p = SdpProblem::new(vec![2], 0, 0);
    p.c_blocks[0].add_entry(0, 0, f64::INFINITY);
    assert!(matches!(NativeIpm::default().solve(&p), Err(RelaxError::NonFinite { .. })));
}

/// A solution evaluated on, or recovered onto, a problem of other shapes (say the reduced
/// problem's solution handed to the original) is a typed error or comes back unchanged; it
/// used to index past the smaller X and panic.
#[test]
fn a_solution_of_other_shapes_is_an_error_not_a_panic() {
    use moment_relax::{RangeReduction, SymMatrix, residuals};
    // min tr(X) over side 3 with X₀₀ = 1: e₁ and e₂ enter only the objective, so the range
    // reduction takes the block to side 1.
    let mut p = SdpProblem::new(vec![3], 0, 0);
    for i in 0..3 {
        p.c_blocks[0].add_entry(i, i, 1.0);
    }
    let mut one = SdpConstraint::new(&[3], 1.0, 1.0);
    one.a_blocks[0].add_entry(0, 0, 1.0);
    p.constraints.push(one);
    let red = RangeReduction::new(&p).expect("reduces");
    let small = NativeIpm::default().solve(red.problem()).unwrap();
    assert_eq!(small.x_blocks[0].nrows(), 1);
    let mut wrong = small.clone();
    for (what, r) in [
        ("evaluate", wrong.evaluate(&p).map(|_| ())),
        ("residuals", residuals(&p, &small).map(|_| ())),
    ] {
        match r {
            Err(RelaxError::Shape { field, .. }) => assert_eq!(field, "x_blocks[0]", "{what}"),
            other => panic!("{what}: expected a Shape error, got {other:?}"),
        }
    }
    assert_eq!(wrong.primal_objective, small.primal_objective, "left unchanged");
    // Wrong counts of multipliers and linear values are errors too.
    let mut full = NativeIpm::default().solve(&p).unwrap();
    assert!(full.evaluate(&p).is_ok());
    let mut short_y = full.clone();
    short_y.y.clear();
    assert!(matches!(short_y.evaluate(&p), Err(RelaxError::Shape { field, .. }) if field == "y"));
    full.x_lin.push(0.0);
    assert!(matches!(full.evaluate(&p), Err(RelaxError::Shape { field, .. }) if field == "x_lin"));
    // A recovery handed the wrong problem returns the solution as it came.
    let mut other = p.clone();
    other.blocks = vec![4];
    other.c_blocks = vec![SymMatrix::zeros(4)];
    other.constraints[0].a_blocks = vec![SymMatrix::zeros(4)];
    let back = red.recover(&other, small.clone());
    assert_eq!(back.x_blocks[0].nrows(), 1);
    assert_eq!(back.primal_objective, small.primal_objective);
    // A malformed problem is its validation error, not an index past its blocks.
    let mut broken = p.clone();
    broken.c_blocks.clear();
    let mut sol = NativeIpm::default().solve(&p).unwrap();
    assert!(matches!(sol.evaluate(&broken), Err(RelaxError::Shape { .. })));
    assert!(residuals(&broken, &sol).is_err());
    assert_eq!(red.recover(&broken, small.clone()).x_blocks[0].nrows(), 1, "unchanged");
    // A solution without slack blocks (allowed: read as zeros) is lifted without S.
    let mut no_s = small.clone();
    no_s.s_blocks.clear();
    let lifted = red.recover(&p, no_s);
    assert_eq!(lifted.x_blocks[0].nrows(), 3);
    assert!(lifted.s_blocks.is_empty());
    assert!((lifted.primal_objective - small.primal_objective).abs() < 1e-7);
}

/// The chordal recovery returns a solution that does not fit the decomposed problem as it
/// came (it indexed the clique blocks and panicked), and one without slacks gets no S.
#[test]
fn chordal_recovery_of_a_solution_of_other_shapes_is_unchanged() {
    use moment_relax::{Chordal, ChordalOptions, SymMatrix};
    // Side 4 with X₀₀ = 1 and a chain of rows on (0, 1), (1, 2), (2, 3): cliques of side 2.
    let mut p = SdpProblem::new(vec![4], 0, 0);
    for i in 0..4 {
        p.c_blocks[0].add_entry(i, i, 1.0);
    }
    let mut one = SdpConstraint::new(&[4], 1.0, 1.0);
    one.a_blocks[0].add_entry(0, 0, 1.0);
    p.constraints.push(one);
    for i in 0..3 {
        let mut row = SdpConstraint::new(&[4], 0.5, 0.5);
        row.a_blocks[0].add_entry(i, i + 1, 0.5);
        p.constraints.push(row);
    }
    let opts = ChordalOptions { block_overhead: 0.0 };
    let Some(ch) = Chordal::with_options(&p, &opts).unwrap() else {
        panic!("the chain splits");
    };
    let whole = NativeIpm::default().solve(&p).unwrap();
    // The original's solution does not fit the decomposed problem.
    let back = ch.recover(&p, whole.clone());
    assert_eq!(back.x_blocks.len(), whole.x_blocks.len());
    assert_eq!(back.x_blocks[0].nrows(), 4);
    assert_eq!(back.y, whole.y, "returned as it came");
    let mut small = NativeIpm::default().solve(ch.problem()).unwrap();
    small.s_blocks.clear();
    let lifted = ch.recover(&p, small);
    assert_eq!(lifted.x_blocks[0].nrows(), 4);
    assert!(lifted.s_blocks.is_empty());
    let mut wrong = p.clone();
    wrong.blocks = vec![5];
    wrong.c_blocks = vec![SymMatrix::zeros(5)];
    let untouched = NativeIpm::default().solve(ch.problem()).unwrap();
    let n_parts = untouched.x_blocks.len();
    assert_eq!(ch.recover(&wrong, untouched).x_blocks.len(), n_parts, "other sides: unchanged");
}
