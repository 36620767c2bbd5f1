//! The leaf elimination (`LeafElimination`, `IpmSettings::eliminate_leaves`, on by default in
//! `NativeIpm`): on order-1 relaxations of mixed-binary QPs (binaries only in linear rows)
//! and on SDPs with ±1 coordinates, the reduced solve gives the whole solve's value, and its
//! solution mapped back is a PSD primal–dual solution of the original SDP (its residuals
//! there, X ⪰ 0, C − 𝒜ᵀy ⪰ 0). Coordinates coupled to more than one other are kept, and an
//! infeasible relaxation stays infeasible.

mod common;

use moment_relax::{
    AffineForm, IpmSettings, LeafElimination, NativeIpm, Polynomial, Pop, Relaxation,
    SdpConstraint, SdpProblem, SdpSolution, SdpSolver, SdpStatus, SymMatrix,
};
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn solve(p: &SdpProblem, eliminate_leaves: bool) -> SdpSolution {
    let settings = IpmSettings { eliminate_leaves, ..IpmSettings::default() };
    NativeIpm::new(settings).solve(p).expect("valid SDP")
}

/// Both solves agree, and the mapped-back solution is a PSD primal–dual solution of `p`.
fn agree(p: &SdpProblem, what: &str) -> Result<(), String> {
    let off = IpmSettings { eliminate_leaves: false, ..IpmSettings::default() };
    common::agree_reduced(p, what, &off, &IpmSettings::default()).map(|_| ())
}

/// min (x − z)ᵀQ(x − z) + Σ (cᵢsᵢ + dᵢsᵢ²) over s ∈ {0, 1}^ns (sᵢ² = sᵢ) and x, with big-M
/// rows M sᵢ ≥ aᵢᵀx + βᵢ and M(1 − sᵢ) ≥ x_{i mod nx}, and x ≥ −2: the order-1 relaxation,
/// with the s first.
fn mixed_binary(seed: u64) -> (SdpProblem, usize) {
    let mut r = StdRng::seed_from_u64(seed);
    let ns = r.random_range(1..=4);
    let nx = r.random_range(2..=4);
    let n = ns + nx;
    let mut f = common::random_least_squares(&mut r, ns, nx);
    for i in 0..ns {
        let s = Polynomial::var(i as u16);
        f = f + r.random_range(-1.0..1.0) * &s + r.random_range(-1.0..1.0) * (&s * &s);
    }
    let mut pop = Pop::new(n, f);
    for i in 0..ns {
        let s = Polynomial::var(i as u16);
        pop = pop.equality(&s * &s - &s);
    }
    let mut relax = Relaxation::new(&pop, 1).expect("valid POP");
    let big_m = r.random_range(3.0..20.0);
    for i in 0..ns {
        let mut v = vec![0.0; n];
        v[i] = big_m;
        for k in 0..nx {
            v[ns + k] = -r.random_range(-1.0..1.0);
        }
        relax
            .add_affine_row(&AffineForm::new(r.random_range(-1.0..1.0), v), 0.0, f64::INFINITY)
            .expect("row");
        let mut w = vec![0.0; n];
        w[i] = -big_m;
        w[ns + i % nx] = -1.0;
        relax.add_affine_row(&AffineForm::new(big_m, w), 0.0, f64::INFINITY).expect("row");
    }
    for k in 0..nx {
        relax.add_affine_row(&AffineForm::var(n, ns + k), -2.0, f64::INFINITY).expect("row");
    }
    (relax.sdp().clone(), ns)
}

/// min ⟨C, X⟩ over X = [1 xᵀ; x Y] with Y_jj = X₀₀ (±1 coordinates), C coupling x only to the
/// constant, and rows aᵢᵀx ≤ 1.
fn plus_minus_one(seed: u64) -> (SdpProblem, usize) {
    let mut r = StdRng::seed_from_u64(seed);
    let k = r.random_range(1..=5);
    let n = k + 1;
    let mut p = SdpProblem::new(vec![n], 0, 0);
    for j in 1..n {
        p.c_blocks[0].add_entry(0, j, r.random_range(-1.0..1.0));
        p.c_blocks[0].add_entry(j, j, r.random_range(-0.5..0.5));
    }
    let mut one = SdpConstraint::new(&[n], 1.0, 1.0);
    one.a_blocks[0].add_entry(0, 0, 1.0);
    p.constraints.push(one);
    for j in 1..n {
        let mut con = SdpConstraint::new(&[n], 0.0, 0.0);
        con.a_blocks[0].add_entry(j, j, 1.0);
        con.a_blocks[0].add_entry(0, 0, -1.0);
        p.constraints.push(con);
    }
    for _ in 0..r.random_range(0..3) {
        let mut a = vec![0.0; n];
        for v in a.iter_mut().skip(1) {
            *v = r.random_range(-1.0..1.0);
        }
        let mut con = SdpConstraint::new(&[n], f64::NEG_INFINITY, 1.0);
        let mut e0 = vec![0.0; n];
        e0[0] = 1.0;
        con.a_blocks[0].add_outer(1.0, e0, a);
        p.constraints.push(con);
    }
    (p, k)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    #[test]
    fn mixed_binary_relaxations_agree(seed in 0u64..1_000_000) {
        let (p, ns) = mixed_binary(seed);
        let leaves = LeafElimination::new(&p).expect("the binaries are leaves").leaves();
        prop_assert_eq!(leaves.len(), ns, "{:?}", leaves);
        prop_assert!(leaves.iter().all(|&(b, j, r)| b == 0 && r == 0 && (1..=ns).contains(&j)));
        agree(&p, &format!("seed {seed}")).map_err(TestCaseError::fail)?;
    }

    #[test]
    fn plus_minus_one_coordinates_agree(seed in 0u64..1_000_000) {
        let (p, k) = plus_minus_one(seed);
        let l = LeafElimination::new(&p).expect("the ±1 coordinates are leaves");
        prop_assert_eq!(l.leaves().len(), k);
        prop_assert_eq!(l.problem().blocks.clone(), vec![1]);
        agree(&p, &format!("seed {seed}")).map_err(TestCaseError::fail)?;
    }
}

/// The hand-checked case: min −X₀₁ − X₁₁ with X₁₁ = X₀₁ (s² = s), X₀₀ = 1 is −2 at s = 1; the
/// reduced problem is one 1 × 1 block, u = L(s) ∈ [0, 1] and the row X₀₀ − u ≥ 0.
#[test]
fn a_single_binary_reduces_to_an_interval() {
    let mut p = SdpProblem::new(vec![2], 0, 0);
    p.c_blocks[0].add_entry(0, 1, -0.5);
    p.c_blocks[0].add_entry(1, 1, -1.0);
    let mut one = SdpConstraint::new(&[2], 1.0, 1.0);
    one.a_blocks[0].add_entry(0, 0, 1.0);
    p.constraints.push(one);
    let mut bin = SdpConstraint::new(&[2], 0.0, 0.0);
    bin.a_blocks[0].add_entry(1, 1, 1.0);
    bin.a_blocks[0].add_entry(0, 1, -0.5);
    p.constraints.push(bin);
    let l = LeafElimination::new(&p).expect("a leaf");
    assert_eq!(l.leaves(), vec![(0, 1, 0)]);
    let red = l.problem();
    assert_eq!((red.blocks.clone(), red.n_nonneg, red.constraints.len()), (vec![1], 1, 2));
    let sol = solve(&p, true);
    assert_eq!(sol.status, SdpStatus::Optimal);
    assert!((sol.primal_objective + 2.0).abs() < 1e-7, "{}", sol.primal_objective);
    let x = &sol.x_blocks[0];
    assert!((x[(0, 1)] - 1.0).abs() < 1e-6 && (x[(1, 1)] - 1.0).abs() < 1e-6, "{x:?}");
    agree(&p, "single binary").unwrap();
}

/// A binary that meets a continuous variable in the objective (an s·x term) is not a leaf;
/// the other binary still is.
#[test]
fn coupled_coordinates_are_kept() {
    let n = 3; // s₀, s₁, x
    let (s0, s1, x) = (Polynomial::var(0), Polynomial::var(1), Polynomial::var(2));
    let f = (&x - 1.0) * (&x - 1.0) + 0.5 * &s0 * &x - &s1;
    let pop = Pop::new(n, f).equality(&s0 * &s0 - &s0).equality(&s1 * &s1 - &s1);
    let mut relax = Relaxation::new(&pop, 1).expect("valid POP");
    relax.add_affine_row(&AffineForm::new(2.0, vec![0.0, 0.0, -1.0]), 0.0, f64::INFINITY).unwrap();
    let p = relax.sdp().clone();
    let l = LeafElimination::new(&p).expect("s₁ is a leaf");
    let leaves: Vec<usize> = l.leaves().iter().map(|&(_, j, _)| j).collect();
    assert_eq!(leaves.len(), 1, "{leaves:?}");
    assert_eq!(l.problem().blocks, vec![p.blocks[0] - 1]);
    agree(&p, "coupled").unwrap();
}

/// s ≥ 2 with s² = s has no feasible moment matrix (L(s) ≤ L(1) = 1): infeasible either way.
#[test]
fn an_infeasible_relaxation_stays_infeasible() {
    let s = Polynomial::var(0);
    let pop = Pop::new(2, Polynomial::var(1) * Polynomial::var(1)).equality(&s * &s - &s);
    let mut relax = Relaxation::new(&pop, 1).expect("valid POP");
    relax.add_affine_row(&AffineForm::new(-2.0, vec![1.0, 0.0]), 0.0, f64::INFINITY).unwrap();
    let p = relax.sdp().clone();
    assert!(LeafElimination::new(&p).is_some());
    assert_eq!(solve(&p, false).status, SdpStatus::Infeasible);
    assert_eq!(solve(&p, true).status, SdpStatus::Infeasible);
}

/// Rows that do not qualify leave the problem alone: a nonzero right-hand side, a linear
/// variable in the equality, or a flat 2 × 2 cone (X_jj = 0).
#[test]
fn non_qualifying_equalities_are_ignored() {
    let base = |lower: f64, with_lin: bool, diag_only: bool| {
        let mut p = SdpProblem::new(vec![2], usize::from(with_lin), 0);
        p.c_blocks[0].add_entry(0, 0, 1.0);
        p.c_blocks[0].add_entry(1, 1, 1.0);
        let mut con = SdpConstraint::new(&[2], lower, lower);
        con.a_blocks[0].add_entry(1, 1, 1.0);
        if !diag_only {
            con.a_blocks[0].add_entry(0, 1, -0.5);
        }
        if with_lin {
            con.a_lin.push((0, 1.0));
        }
        p.constraints.push(con);
        p
    };
    assert!(LeafElimination::new(&base(0.0, false, false)).is_some());
    assert!(LeafElimination::new(&base(1.0, false, false)).is_none());
    assert!(LeafElimination::new(&base(0.0, true, false)).is_none());
    assert!(LeafElimination::new(&base(0.0, false, true)).is_none());
    let mut bad = base(0.0, false, false);
    bad.constraints[0].a_blocks[0] = SymMatrix::zeros(3);
    assert!(LeafElimination::new(&bad).is_none(), "a malformed SDP is not reduced");
}

/// min −X₀₁ over a 2 × 2 block with X₀₀ = 1 and 3X₁₁ − 0.9X₀₁ = 0 (X₁₁ = 0.3X₀₁), whose
/// optimum is −0.3 at X₀₁ = 1: with `copy` a second row equal to the equality (as `=` or
/// `≥`), which after the substitution is zero up to rounding.
fn with_a_copy(copy: Option<(f64, f64)>, beta_form: bool) -> SdpProblem {
    let mut p = SdpProblem::new(vec![2], 0, 0);
    p.c_blocks[0].add_entry(0, 1, -0.5);
    let mut one = SdpConstraint::new(&[2], 1.0, 1.0);
    one.a_blocks[0].add_entry(0, 0, 1.0);
    p.constraints.push(one);
    let row = |lower: f64, upper: f64| {
        let mut con = SdpConstraint::new(&[2], lower, upper);
        if beta_form {
            // X₁₁ = (0.3/0.7)·X₀₀: −0.7X₁₁ + 0.3X₀₀ = 0.
            con.a_blocks[0].add_entry(1, 1, -0.7);
            con.a_blocks[0].add_entry(0, 0, 0.3);
        } else {
            con.a_blocks[0].add_entry(1, 1, 3.0);
            con.a_blocks[0].add_entry(0, 1, -0.45);
        }
        con
    };
    p.constraints.push(row(0.0, 0.0));
    if let Some((l, u)) = copy {
        p.constraints.push(row(l, u));
    }
    p
}

/// A row proportional to the eliminated equality must not turn into a constraint of rounding
/// noise (it once became u = 0 after the row scaling, and the solve reported −0 as optimal
/// with a dual slack of λmin −0.98).
#[test]
fn a_copy_of_the_eliminated_equality_is_harmless() {
    for (copy, beta_form) in [
        (None, false),
        (Some((0.0, 0.0)), false),
        (Some((0.0, f64::INFINITY)), false),
        (Some((0.0, 0.0)), true),
        (Some((f64::NEG_INFINITY, 0.0)), true),
    ] {
        let p = with_a_copy(copy, beta_form);
        agree(&p, &format!("copy {copy:?}, β form {beta_form}")).unwrap();
        if !beta_form {
            let v = solve(&p, true).primal_objective;
            assert!((v + 0.3).abs() < 1e-6, "copy {copy:?}: {v}");
        }
    }
}

/// A row that the substitution turns into 0 = 1 leaves the problem to the solver (here a copy
/// of X₁₁ = 0.3X₀₁ with right-hand side 1): no elimination, so the same status as without it,
/// and not an optimum.
#[test]
fn a_row_emptied_by_the_substitution_with_a_nonzero_side() {
    let mut p = with_a_copy(None, false);
    let mut con = SdpConstraint::new(&[2], 1.0, 1.0);
    con.a_blocks[0].add_entry(1, 1, 3.0);
    con.a_blocks[0].add_entry(0, 1, -0.45);
    p.constraints.push(con);
    assert!(LeafElimination::new(&p).is_none());
    let status = solve(&p, true).status;
    assert_eq!(status, solve(&p, false).status);
    assert_ne!(status, SdpStatus::Optimal);
}

/// A huge α (X₁₁ = 1e150·X₀₁) is not eliminated: the substituted coefficients would
/// overflow.
#[test]
fn extreme_ratios_are_left_in_the_block() {
    let mut p = SdpProblem::new(vec![2], 0, 0);
    p.c_blocks[0].add_entry(1, 1, 1e200);
    let mut one = SdpConstraint::new(&[2], 1.0, 1.0);
    one.a_blocks[0].add_entry(0, 0, 1.0);
    p.constraints.push(one);
    let mut con = SdpConstraint::new(&[2], 0.0, 0.0);
    con.a_blocks[0].add_entry(1, 1, 1e-150);
    con.a_blocks[0].add_entry(0, 1, -0.5);
    p.constraints.push(con);
    assert!(LeafElimination::new(&p).is_none());
}

/// `recover` leaves a solution alone when `original` is not the problem the elimination was
/// built from (other block sides or linear variables).
#[test]
fn recover_checks_the_original_shape() {
    let p = with_a_copy(None, false);
    let l = LeafElimination::new(&p).expect("a leaf");
    let sol = NativeIpm::default().solve(l.problem()).expect("solve");
    let mut other = p.clone();
    other.blocks = vec![1];
    other.c_blocks = vec![SymMatrix::zeros(1)];
    for con in &mut other.constraints {
        con.a_blocks = vec![SymMatrix::zeros(1)];
    }
    let back = l.recover(&other, sol.clone());
    assert_eq!(back.x_blocks[0].nrows(), sol.x_blocks[0].nrows(), "returned unchanged");
    let mut more_lin = p.clone();
    more_lin.n_nonneg = 3;
    more_lin.c_lin = vec![0.0; 3];
    let back = l.recover(&more_lin, sol.clone());
    assert_eq!(back.x_lin.len(), sol.x_lin.len(), "returned unchanged");
}
