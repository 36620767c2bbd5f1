//! The Fourier–Motzkin elimination of linear variables (`LinearElimination`,
//! `IpmSettings::eliminate_linear`, on by default in `NativeIpm`): hand-checked small cases
//! (the projected rows, the recovered variable and multipliers), random big-M relaxations
//! whose indicators are projected out (the reduced solve gives the whole solve's value, and
//! the solution mapped back is a primal–dual solution of the original: residuals there,
//! X ⪰ 0, C − 𝒜ᵀy ⪰ 0, s_lin ≥ 0), the public pivoting Proposition 2 (51 rows become 31),
//! and the variables that must be kept.

mod common;

use faer::Mat;
use moment_relax::{
    AffineForm, IpmSettings, LeafElimination, LinearElimination, NativeIpm, Polynomial, Pop,
    Relaxation, SdpConstraint, SdpProblem, SdpSolution, SdpSolver, SdpStatus,
};
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use common::pivot;

fn solve(p: &SdpProblem, eliminate_linear: bool) -> SdpSolution {
    let settings = IpmSettings { eliminate_linear, ..IpmSettings::default() };
    NativeIpm::new(settings).solve(p).expect("valid SDP")
}

/// c_lin − Σ yᵢ a_{i,lin}.
fn lin_slack(p: &SdpProblem, y: &[f64]) -> Vec<f64> {
    let mut s = p.c_lin.clone();
    for (con, &yi) in p.constraints.iter().zip(y) {
        for &(k, v) in &con.a_lin {
            s[k] -= yi * v;
        }
    }
    s
}

/// The solves with and without the elimination agree, and the mapped-back solution is a
/// primal–dual solution of `p`, its linear part included (x_lin ≥ 0, c_lin − Bᵀy ≥ 0).
fn agree(p: &SdpProblem, what: &str) -> Result<(), String> {
    let off = IpmSettings { eliminate_linear: false, ..IpmSettings::default() };
    let reduced = common::agree_reduced(p, what, &off, &IpmSettings::default())?;
    if reduced.x_lin.len() != p.n_lin() || reduced.y.len() != p.constraints.len() {
        return Err(format!("{what}: shapes of x_lin or y"));
    }
    let xscale = 1.0 + reduced.x_lin.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if reduced.x_lin[..p.n_nonneg].iter().any(|&v| v < -1e-8 * xscale) {
        return Err(format!("{what}: negative x_lin {:?}", reduced.x_lin));
    }
    let sl = lin_slack(p, &reduced.y);
    let sscale = 1.0 + sl.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if sl[..p.n_nonneg].iter().any(|&v| v < -1e-6 * sscale) {
        return Err(format!("{what}: negative c_lin − Bᵀy {sl:?}"));
    }
    Ok(())
}

/// min (x − z)ᵀQ(x − z) over binaries s (no cost, s² = s) and x, with big-M rows
/// M sᵢ ≥ gᵢ(x), M(1 − sᵢ) ≥ x_{i mod nx}, and (when `complementary`) gᵢ(x) ≥ 0 and
/// x ≥ 0 (with gᵢ(0) ≥ 0, so that x = 0 is feasible), else x ≥ −2: the order-1
/// relaxation, s first. With the sign rows every indicator
/// projects to the one row M − gᵢ − x_{i mod nx} ≥ 0.
fn big_m(seed: u64, complementary: bool) -> (SdpProblem, usize) {
    let mut r = StdRng::seed_from_u64(seed);
    let ns = r.random_range(1..=4);
    let nx = r.random_range(ns.max(2)..=5);
    let n = ns + nx;
    let f = common::random_least_squares(&mut r, ns, nx);
    let mut pop = Pop::new(n, f);
    for i in 0..ns {
        let s = Polynomial::var(i as u16);
        pop = pop.equality(&s * &s - &s);
    }
    let mut relax = Relaxation::new(&pop, 1).expect("valid POP");
    let m = r.random_range(3.0..20.0);
    let inf = f64::INFINITY;
    for i in 0..ns {
        let mut gi = vec![0.0; n];
        for v in gi.iter_mut().skip(ns) {
            *v = r.random_range(-1.0..1.0);
        }
        // With the sign rows, g(0) = c₀ ≥ 0 keeps x = 0 feasible.
        let c0 = if complementary { r.random_range(0.0..1.0) } else { r.random_range(-1.0..1.0) };
        let mut row = gi.iter().map(|v| -v).collect::<Vec<_>>();
        row[i] = m;
        relax.add_affine_row(&AffineForm::new(-c0, row), 0.0, inf).expect("row");
        let mut w = vec![0.0; n];
        w[i] = -m;
        w[ns + i % nx] = -1.0;
        relax.add_affine_row(&AffineForm::new(m, w), 0.0, inf).expect("row");
        if complementary {
            relax.add_affine_row(&AffineForm::new(c0, gi), 0.0, inf).expect("row");
        }
    }
    for k in 0..nx {
        let lower = if complementary { 0.0 } else { -2.0 };
        relax.add_affine_row(&AffineForm::var(n, ns + k), lower, inf).expect("row");
    }
    (relax.sdp().clone(), ns)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    #[test]
    fn big_m_indicators_are_projected_out(seed in 0u64..1_000_000, complementary: bool) {
        let (p, ns) = big_m(seed, complementary);
        let leaves = LeafElimination::new(&p).expect("the binaries are leaves");
        let outer = leaves.problem();
        let fm = LinearElimination::new(outer);
        if complementary {
            let fm = fm.expect("the indicators have no cost");
            prop_assert_eq!(fm.eliminated(), (0..ns).collect::<Vec<_>>());
            // Three rows per indicator (its two big-M rows and u ≤ X₀₀) become one.
            prop_assert_eq!(fm.problem().constraints.len(), outer.constraints.len() - 2 * ns);
            prop_assert_eq!(fm.problem().n_nonneg, 0);
        } else {
            // Without g ≥ 0 and x ≥ 0 no bound is redundant: 2 × 2 pairs for 3 rows.
            prop_assert!(fm.is_none());
        }
        agree(&p, &format!("seed {seed}")).map_err(TestCaseError::fail)?;
    }
}

/// min x over X = [x] ⪰ 0 with t ≥ 0, t + x ≥ 1 and t ≤ 1/2: the bounds 1 − x ≤ t ≤ 1/2 and
/// 0 ≤ t ≤ 1/2 project to x ≥ 1/2 (and 1/2 ≥ 0); the optimum is x = t = 1/2 with
/// multipliers 1 (t + x ≥ 1) and −1 (t ≤ 1/2), and t's dual slack is 0.
#[test]
fn an_interval_projects_to_its_endpoints_inequality() {
    let p = min_x_with(vec![
        row1(1.0, &[(0, 1.0)], 1.0, f64::INFINITY),
        row1(0.0, &[(0, 1.0)], f64::NEG_INFINITY, 0.5),
    ]);
    let fm = LinearElimination::new(&p).expect("t has no cost");
    assert_eq!(fm.eliminated(), vec![0]);
    let red = fm.problem();
    assert_eq!(red.n_nonneg, 0);
    // Rows: (1 − x ≤ 1/2) and (0 ≤ 1/2); the first is x ≥ 1/2.
    assert_eq!(red.constraints.len(), 2);
    let row = red.constraints.iter().find(|c| !c.a_blocks[0].is_empty()).expect("x's row");
    let x = Mat::from_fn(1, 1, |_, _| 1.0);
    let (v, l) = (row.eval(std::slice::from_ref(&x), &[]), row.lower);
    assert!((l / v - 0.5).abs() < 1e-12, "row reads {v}·x ≥ {l}");
    let sol = solve(&p, true);
    assert_eq!(sol.status, SdpStatus::Optimal);
    assert!((sol.primal_objective - 0.5).abs() < 1e-7, "{}", sol.primal_objective);
    assert!((sol.x_lin[0] - 0.5).abs() < 1e-6, "t = {}", sol.x_lin[0]);
    assert!((sol.y[0] - 1.0).abs() < 1e-6 && (sol.y[1] + 1.0).abs() < 1e-6, "y = {:?}", sol.y);
    assert!(sol.s_lin[0].abs() < 1e-6, "s_t = {}", sol.s_lin[0]);
    assert!(sol.residuals.primal < 1e-8 && sol.residuals.dual < 1e-8);
}

/// A variable with lower bounds only can always be made large enough: its rows go, and it
/// comes back as the largest of them (min x with t + x ≥ 1, t ≥ 0 has x = 0, t = 1).
#[test]
fn a_variable_without_upper_bounds_takes_its_rows_along() {
    let p = min_x_with(vec![row1(1.0, &[(0, 1.0)], 1.0, f64::INFINITY)]);
    let fm = LinearElimination::new(&p).expect("t has no cost");
    assert!(fm.problem().constraints.is_empty());
    let sol = solve(&p, true);
    assert_eq!(sol.status, SdpStatus::Optimal);
    assert!(sol.primal_objective.abs() < 1e-7, "{}", sol.primal_objective);
    let x = sol.x_blocks[0][(0, 0)];
    assert!((sol.x_lin[0] - (1.0 - x)).abs() < 1e-9, "t = {} at x = {x}", sol.x_lin[0]);
    assert!(sol.y[0].abs() < 1e-12);
}

/// Costs, equality and two-sided rows, and long columns keep a variable.
#[test]
fn variables_that_must_stay() {
    let base = |lower: f64, upper: f64, cost: f64| {
        let mut p = SdpProblem::new(vec![1], 1, 0);
        p.c_blocks[0].add_entry(0, 0, 1.0);
        p.c_lin[0] = cost;
        let mut con = SdpConstraint::new(&[1], lower, upper);
        con.a_blocks[0].add_entry(0, 0, 1.0);
        con.a_lin.push((0, 1.0));
        p.constraints.push(con);
        p
    };
    assert!(LinearElimination::new(&base(1.0, f64::INFINITY, 0.0)).is_some());
    assert!(LinearElimination::new(&base(1.0, f64::INFINITY, 0.5)).is_none(), "a cost");
    assert!(LinearElimination::new(&base(1.0, 1.0, 0.0)).is_none(), "an equality");
    assert!(LinearElimination::new(&base(1.0, 3.0, 0.0)).is_none(), "a two-sided row");
    let mut long = base(1.0, f64::INFINITY, 0.0);
    for k in 0..9 {
        let mut con = SdpConstraint::new(&[1], f64::NEG_INFINITY, 10.0 + k as f64);
        con.a_blocks[0].add_entry(0, 0, 1.0);
        con.a_lin.push((0, 1.0 + k as f64));
        long.constraints.push(con);
    }
    assert!(LinearElimination::new(&long).is_none(), "ten rows");
    // Free variables are not projected (they have no sign bound to pair).
    let mut free = base(1.0, f64::INFINITY, 0.0);
    free.n_nonneg = 0;
    free.n_free = 1;
    assert!(LinearElimination::new(&free).is_none(), "a free variable");
}

/// The public pivoting Proposition 2 after the leaf elimination: its 10 indicators go, and
/// with them 20 of the 51 rows (M u ≥ g, M(1 − u) ≥ λ and u ≤ X₀₀ become M − g − λ ≥ 0,
/// because g ≥ 0 and λ ≥ 0 are rows and X₀₀ = 1); the value is that of the solve without it.
#[test]
fn the_public_proposition_2_loses_its_indicators() {
    for (k, proj) in pivot::load().iter().enumerate().step_by(7) {
        let sdp = proj.prop2();
        let leaves = LeafElimination::new(&sdp).expect("leaves");
        let outer = leaves.problem();
        let fm = LinearElimination::new(outer).expect("indicators");
        let nl = proj.n_lambda;
        assert_eq!(fm.eliminated().len(), nl, "instance {k}");
        assert_eq!(outer.constraints.len(), 5 * nl + 1);
        assert_eq!(fm.problem().constraints.len(), 3 * nl + 1, "instance {k}");
        agree(&sdp, &format!("public instance {k}")).expect("agreement");
    }
}

/// A solution of other shapes, or an original that does not fit, is returned unchanged.
#[test]
fn recover_checks_the_shapes() {
    let (p, _) = big_m(7, true);
    let outer = LeafElimination::new(&p).expect("leaves").problem().clone();
    let fm = LinearElimination::new(&outer).expect("indicators");
    let sol = NativeIpm::default().solve(fm.problem()).expect("solve");
    // The leaf problem is not the one this elimination was built from.
    let back = fm.recover(&p, sol.clone());
    assert_eq!(back.x_lin.len(), sol.x_lin.len());
    assert_eq!(back.y.len(), sol.y.len());
    let mut short = sol.clone();
    short.y.pop();
    let back = fm.recover(&outer, short);
    assert_eq!(back.y.len(), sol.y.len() - 1);
    let back = fm.recover(&outer, sol);
    assert_eq!((back.x_lin.len(), back.y.len()), (outer.n_lin(), outer.constraints.len()));
}

/// A row a·X₀₀ + Σ lin ∈ [lo, up] on a 1 × 1 block.
fn row1(x: f64, lin: &[(usize, f64)], lo: f64, up: f64) -> SdpConstraint {
    let mut c = SdpConstraint::new(&[1], lo, up);
    if x != 0.0 {
        c.a_blocks[0].add_entry(0, 0, x);
    }
    c.a_lin.extend_from_slice(lin);
    c
}

/// Whether every row of `p` holds at X = [x] (linear variables empty).
fn holds_at(p: &SdpProblem, x: f64, tol: f64) -> bool {
    let x0 = vec![Mat::from_fn(1, 1, |_, _| x)];
    p.constraints.iter().all(|c| {
        let v = c.eval(&x0, &[]);
        v >= c.lower - tol && v <= c.upper + tol
    })
}

/// x = X₀₀ ≥ 0, t ≥ 0 (no cost): x + t ≥ c, t ≤ 0 and a far, inactive t ≤ big.
fn far_bound(c: f64, big: f64) -> SdpProblem {
    min_x_with(vec![
        row1(1.0, &[(0, 1.0)], c, f64::INFINITY),
        row1(0.0, &[(0, 1.0)], f64::NEG_INFINITY, 0.0),
        row1(0.0, &[(0, 1.0)], f64::NEG_INFINITY, big),
    ])
}

/// min x over X = [x] ⪰ 0 and one nonnegative t without cost, subject to `rows`.
fn min_x_with(rows: Vec<SdpConstraint>) -> SdpProblem {
    let mut p = SdpProblem::new(vec![1], 1, 0);
    p.c_blocks[0].add_entry(0, 0, 1.0);
    p.constraints = rows;
    p
}

// The next three are a review's cases against the first version, whose tolerances were
// sized by the largest of all of t's bounds: a far, inactive bound made them so loose that
// real bounds were dropped as implied.

/// x + t ≥ 1/2 with t ≤ 0 means x ≥ 1/2, whatever t ≤ 10¹² adds.
#[test]
fn a_far_bound_does_not_loosen_the_others() {
    let p = far_bound(0.5, 1e12);
    let fm = LinearElimination::new(&p).expect("t has no cost");
    assert!(!holds_at(fm.problem(), 0.0, 1e-12), "{:?}", fm.problem().constraints);
    assert!(holds_at(fm.problem(), 0.5, 1e-12), "{:?}", fm.problem().constraints);
}

/// The same through `NativeIpm`: the value is 9·10⁻⁴, not 0.
#[test]
fn a_far_bound_keeps_the_value() {
    let p = far_bound(9e-4, 1e9);
    for on in [false, true] {
        let sol = solve(&p, on);
        assert_eq!(sol.status, SdpStatus::Optimal);
        assert!((sol.primal_objective - 9e-4).abs() < 1e-7, "{on}: {}", sol.primal_objective);
    }
}

/// t ≥ 10⁻³x, t ≤ 1 and t ≤ 10¹² mean x ≤ 1000: the 10⁻³ is a coefficient, not rounding.
#[test]
fn a_far_bound_does_not_erase_a_small_coefficient() {
    let mut p = SdpProblem::new(vec![1], 1, 0);
    p.c_blocks[0].add_entry(0, 0, -1.0);
    p.constraints.push(row1(-1e-3, &[(0, 1.0)], 0.0, f64::INFINITY));
    p.constraints.push(row1(0.0, &[(0, 1.0)], f64::NEG_INFINITY, 1.0));
    p.constraints.push(row1(0.0, &[(0, 1.0)], f64::NEG_INFINITY, 1e12));
    let fm = LinearElimination::new(&p).expect("t has no cost");
    assert!(!holds_at(fm.problem(), 1e4, 1e-9), "{:?}", fm.problem().constraints);
    assert!(holds_at(fm.problem(), 999.0, 1e-9), "{:?}", fm.problem().constraints);
}

/// x + 10⁻³¹⁰t ≥ 1 with t ≤ 1/2: the bound 10³¹⁰(1 − x) overflows and proves nothing, so t
/// stays (or the projection still says x ≥ 1 − 5·10⁻³¹¹).
#[test]
fn an_overflowing_bound_is_not_dropped() {
    let mut p = SdpProblem::new(vec![1], 1, 0);
    p.c_blocks[0].add_entry(0, 0, 1.0);
    p.constraints.push(row1(1.0, &[(0, 1e-310)], 1.0, f64::INFINITY));
    p.constraints.push(row1(0.0, &[(0, 1.0)], f64::NEG_INFINITY, 0.5));
    p.validate().expect("valid");
    if let Some(fm) = LinearElimination::new(&p) {
        assert!(!holds_at(fm.problem(), 0.0, 1e-12), "{:?}", fm.problem().constraints);
    }
    let sol = solve(&p, true);
    assert_eq!(sol.status, SdpStatus::Optimal);
    assert!((sol.primal_objective - 1.0).abs() < 1e-6, "{}", sol.primal_objective);
}
