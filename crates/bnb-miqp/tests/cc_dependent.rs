//! Exactly dependent rows as contact models produce them (a mirrored row, a zero row of
//! [E H], a row that is the sum of two others) make the working sets of the node QPs nearly
//! singular: the LDLᵀ factor then either drifts through its updates or accepts a row that is
//! dependent up to rounding, and the multipliers reach 10¹⁵. The solver must notice, and never
//! return such a node's point as optimal nor its dual value as a bound: every reported point
//! is feasible and complementary, every reported optimum matches the enumeration oracle.

mod support;

use bnb_miqp::{BnbSettings, BnbStatus, CcProblem, CcSolution, CcSolver};
use faer::Mat;
use rand::Rng;
use support::{c3_problem, enumerate_cc, rel_diff, rng, violations, weighted};

/// Two instances of c3-admm's random dependent-row projections on which the solver returned
/// a point with λᵢ = −0.53 (and a row at −2.0) as optimal: [E H] rows are (a, b, −a, 0, a + b)
/// and (a, −a, 0, −2a) with F and c random.
const RECORDED: [&str; 2] =
    [include_str!("data/dependent_rows_1.json"), include_str!("data/dependent_rows_2.json")];

fn parse(text: &str) -> (CcProblem, Vec<f64>) {
    let v: serde_json::Value = serde_json::from_str(text).expect("valid JSON");
    let dim = |k: &str| v[k].as_u64().expect("dimension") as usize;
    let (nx, nl, nu) = (dim("n_x"), dim("n_lambda"), dim("n_u"));
    let mat =
        |k: &str, cols: usize| Mat::from_fn(nl, cols, |i, j| v[k][i][j].as_f64().expect("entry"));
    let vecf = |k: &str| -> Vec<f64> {
        v[k].as_array().expect("array").iter().map(|x| x.as_f64().expect("entry")).collect()
    };
    let ud = vecf("U_diag");
    let u = Mat::from_fn(ud.len(), ud.len(), |i, j| if i == j { ud[i] } else { 0.0 });
    let p = c3_problem(nx, nl, nu, &mat("E", nx), &mat("F", nl), &mat("H", nu), &vecf("c"), u);
    (p, vecf("z"))
}

/// A random instance shaped like the recorded ones: `n_free` random [E H] rows, then their
/// first row mirrored, a zero row and the sum of the first and the last random row.
fn dependent_instance(
    r: &mut rand::rngs::StdRng,
    nx: usize,
    n_free: usize,
    nu: usize,
) -> (CcProblem, Vec<f64>) {
    let nl = n_free + 3;
    let np = nx + nu;
    let mut rows: Vec<Vec<f64>> =
        (0..n_free).map(|_| (0..np).map(|_| r.random_range(-2.0..2.0)).collect()).collect();
    rows.push(rows[0].iter().map(|v| -v).collect());
    rows.push(vec![0.0; np]);
    let last = rows[n_free - 1].clone();
    rows.push(rows[0].iter().zip(&last).map(|(p, q)| p + q).collect());
    let e = Mat::from_fn(nl, nx, |i, j| rows[i][j]);
    let h = Mat::from_fn(nl, nu, |i, j| rows[i][nx + j]);
    let f = Mat::from_fn(nl, nl, |_, _| r.random_range(-2.0..2.0));
    let c: Vec<f64> = (0..nl).map(|_| r.random_range(-2.0..2.0)).collect();
    let n = nx + nl + nu;
    let ud: Vec<f64> = (0..n).map(|_| r.random_range(0.1..10.0)).collect();
    let u = Mat::from_fn(n, n, |i, j| if i == j { ud[i] } else { 0.0 });
    let z = (0..n).map(|_| r.random_range(-3.0..3.0)).collect();
    (c3_problem(nx, nl, nu, &e, &f, &h, &c, u), z)
}

/// The solver's answer is honest: a returned point (the optimum, or the incumbent of a
/// failed search) is feasible and complementary (to the tolerance, in units of the data)
/// and has the reported objective; an infeasible solve returns no point.
fn check_honest(p: &CcProblem, z: &[f64], settings: &BnbSettings, label: &str) -> CcSolution {
    let mut solver = CcSolver::new(p, settings.clone()).expect("setup");
    let sol = solver.solve(z).expect("solve").clone();
    let has_point = sol.v.iter().all(|v| v.is_finite());
    assert!(has_point || sol.v.iter().all(|v| v.is_nan()), "{label}: a partial point");
    if sol.status == BnbStatus::Optimal {
        assert!(has_point, "{label}: optimal without a point");
    }
    if sol.status == BnbStatus::Infeasible {
        assert!(!has_point, "{label}: infeasible with a point");
    }
    if has_point {
        let scale = 1.0 + sol.v.iter().chain(z).fold(0.0f64, |a, v| a.max(v.abs()));
        let (feas, comp) = violations(p, &sol.v);
        assert!(feas <= 1e-7 * scale, "{label}: a row is violated by {feas:e}");
        assert!(comp <= 1e-7 * scale * scale, "{label}: a pair's product is {comp:e}");
        let f = weighted(p, &sol.v, z);
        assert!(rel_diff(f, sol.objective) <= 1e-9, "{label}: {f} vs {}", sol.objective);
        assert!(sol.lower_bound <= sol.objective, "{label}");
    }
    sol
}

#[test]
fn recorded_dependent_rows_give_no_infeasible_point() {
    for (k, text) in RECORDED.iter().enumerate() {
        let (p, z) = parse(text);
        let status =
            check_honest(&p, &z, &BnbSettings::default(), &format!("recorded #{k}")).status;
        // Neither has a point within reach of the data: the first not even without the
        // pairs, the second only with ‖x‖ near 10¹⁸ (its sum row differs from the sum of
        // the two rows by rounding). The oracle agrees.
        assert_eq!(status, BnbStatus::Infeasible, "recorded #{k}");
        assert!(enumerate_cc(&p, &z).is_none(), "recorded #{k}: the oracle finds a point");
    }
}

/// 4000 random instances: an optimum matches the oracle's, an infeasibility is the oracle's,
/// and every bound, also of a failed search, stays below the oracle's optimum.
fn match_the_enumeration(settings: &BnbSettings, seed: u64) -> (usize, usize) {
    let mut r = rng(seed);
    let (mut optimal, mut failed) = (0, 0);
    let cases = 4000;
    for k in 0..cases {
        let (nx, n_free, nu) =
            (r.random_range(1..=3), r.random_range(1..=2), r.random_range(0..=2));
        let (p, z) = dependent_instance(&mut r, nx, n_free, nu);
        let label = format!("dependent #{k} ({nx}, {n_free}, {nu})");
        let sol = check_honest(&p, &z, settings, &label);
        let oracle = enumerate_cc(&p, &z);
        if let Some((g, _)) = &oracle {
            let lb = sol.lower_bound;
            assert!(lb <= g + 1e-8 * (1.0 + g.abs()), "{label}: bound {lb} above the oracle's {g}");
        }
        match sol.status {
            BnbStatus::Optimal => {
                optimal += 1;
                let f = sol.objective;
                let (g, _) = oracle.unwrap_or_else(|| panic!("{label}: the oracle finds none"));
                assert!(rel_diff(f, g) <= 1e-6, "{label}: {f} vs the oracle's {g}");
            }
            BnbStatus::Infeasible => {
                assert!(oracle.is_none(), "{label}: infeasible, the oracle finds {oracle:?}")
            }
            _ => failed += 1,
        }
    }
    (optimal, failed)
}

#[test]
fn dependent_rows_match_the_enumeration() {
    let (optimal, failed) = match_the_enumeration(&BnbSettings::default(), 41);
    assert!(optimal >= 1000, "only {optimal} of 4000 optimal");
    assert!(failed <= 80, "{failed} of 4000 failed");
}

/// With node QPs cut off after 6 working-set changes many searches fail: the dual value of a
/// walk stopped midway is no bound, so the failed searches report their nodes' own bounds.
#[test]
fn searches_stopped_by_the_iteration_cap_keep_valid_bounds() {
    let settings = BnbSettings { max_qp_iterations: 6, ..BnbSettings::default() };
    let (_, failed) = match_the_enumeration(&settings, 7);
    assert!(failed >= 20, "only {failed} of 4000 hit the cap");
}
