//! Every SDP projection returns a complementary, feasible δ̂ and a lower bound that never
//! exceeds the exact optimum (branch and bound, and the enumeration recorded with the public
//! data), on all public pivoting and finger-gaiting projections and on random ones.

mod support;

use bnb_miqp::{BigMSolver, CcProblem, CcSolver};
use c3_admm::projection::sdp::{SdpProjection, SdpProjectionSettings, SdpRelaxationKind};
use c3_admm::{BnbSettings, Projection, ProjectionMethod, ProjectionProblem, ProjectionStatus};
use faer::Mat;
use proptest::prelude::*;

const KINDS: [SdpRelaxationKind; 3] =
    [SdpRelaxationKind::Lcp, SdpRelaxationKind::Miqp, SdpRelaxationKind::Tight];

fn load(file: &str) -> Vec<(ProjectionProblem, f64)> {
    support::load_projections(file)
}

fn exact(p: &ProjectionProblem) -> f64 {
    support::exact_optimum(p)
}

/// The properties the issue asks for, for one problem and one kind.
fn check(
    p: &ProjectionProblem,
    opt: f64,
    kind: SdpRelaxationKind,
    what: &str,
) -> Result<(), String> {
    check_against(p, opt, opt, kind, what)
}

/// [`check`] with the optimum the rounded point is compared with (`opt`, the complementarity
/// problem's) apart from the one the lower bound is compared with (`bound_opt`): `sdp-miqp`
/// relaxes the big-M model, whose optimum is larger when every best complementary point has
/// a λᵢ or wᵢ above M.
fn check_against(
    p: &ProjectionProblem,
    opt: f64,
    bound_opt: f64,
    kind: SdpRelaxationKind,
    what: &str,
) -> Result<(), String> {
    let mut proj = SdpProjection::new(p.setup().clone(), kind, SdpProjectionSettings::default())
        .map_err(|e| format!("{what}: setup {e}"))?;
    let rep = proj.solve(p.z());
    if !rep.status.is_success() {
        return Err(format!("{what} {kind:?}: status {:?}", rep.status));
    }
    let (comp, feas) = p.setup().violations(&rep.delta);
    if comp > 1e-9 || feas > 1e-9 {
        return Err(format!("{what} {kind:?}: δ̂ not complementary/feasible ({comp:e}, {feas:e})"));
    }
    let tol = 1e-7 * (1.0 + opt.abs());
    if rep.objective < opt - tol {
        return Err(format!("{what} {kind:?}: ρ̂ = {} below the optimum {opt}", rep.objective));
    }
    let lb = rep
        .lower_bound
        .ok_or_else(|| format!("{what} {kind:?}: no lower bound ({:?})", rep.sdp_status))?;
    let bound_tol = 1e-7 * (1.0 + bound_opt.abs());
    if lb > bound_opt + bound_tol {
        return Err(format!("{what} {kind:?}: lower bound {lb} above the optimum {bound_opt}"));
    }
    let eta = rep.eta.ok_or("no η")?;
    let expect = (rep.objective - lb) / (1.0 + lb.abs() + rep.objective.abs());
    if !(eta >= 0.0 && (eta - expect).abs() <= 1e-15) {
        return Err(format!("{what} {kind:?}: η = {eta} vs {expect}"));
    }
    if rep.rank.is_none() || rep.eig_ratio.is_none_or(|r| !(0.0..=1.0).contains(&r)) {
        return Err(format!("{what} {kind:?}: rank {:?}, λ₂/λ₁ {:?}", rep.rank, rep.eig_ratio));
    }
    Ok(())
}

fn check_file(file: &str) {
    let cases = load(file);
    let mut failures = Vec::new();
    for (k, (p, recorded)) in cases.iter().enumerate() {
        let opt = exact(p);
        assert!(
            (opt - recorded).abs() <= 1e-6 * (1.0 + recorded.abs()),
            "{file}[{k}]: B&B {opt} vs recorded {recorded}"
        );
        for kind in KINDS {
            if let Err(e) = check(p, opt, kind, &format!("{file}[{k}]")) {
                failures.push(e);
            }
        }
    }
    assert!(failures.is_empty(), "{} failures:\n{}", failures.len(), failures.join("\n"));
}

#[test]
fn public_pivoting_projections() {
    check_file("pivot_projections_public.json");
}

#[test]
fn public_finger_gaiting_projections() {
    check_file("finger_projections_public.json");
}

/// The tight relaxation is at least as tight as Proposition 1 on the public pivoting data
/// (its constraints imply Proposition 1's), and certifies most of them.
#[test]
fn tight_bound_dominates_proposition_1_on_pivoting() {
    let cases = load("pivot_projections_public.json");
    let mut certified = 0;
    for (k, (p, _)) in cases.iter().enumerate().step_by(3) {
        let bound = |kind| {
            let mut proj =
                SdpProjection::new(p.setup().clone(), kind, SdpProjectionSettings::default())
                    .expect("setup");
            let r = proj.solve(p.z());
            (r.lower_bound.expect("bound"), r.eta.expect("eta"))
        };
        let (lcp, _) = bound(SdpRelaxationKind::Lcp);
        let (tight, eta) = bound(SdpRelaxationKind::Tight);
        assert!(tight >= lcp - 1e-6 * (1.0 + lcp.abs()), "pivot[{k}]: tight {tight} < lcp {lcp}");
        if eta <= 1e-6 {
            certified += 1;
        }
    }
    assert!(certified >= 15, "sdp-tight certified only {certified} of 20");
}

/// Random projections: small dims, random (not necessarily P) F, diagonal U.
fn random_problem() -> impl Strategy<Value = ProjectionProblem> {
    (1usize..=3, 1usize..=4, 0usize..=2).prop_flat_map(|(n_x, nl, n_u)| {
        let nz = n_x + nl + n_u;
        (
            prop::collection::vec(-2.0f64..2.0, nl * n_x),
            prop::collection::vec(-2.0f64..2.0, nl * nl),
            prop::collection::vec(-2.0f64..2.0, nl * n_u),
            prop::collection::vec(-2.0f64..2.0, nl),
            prop::collection::vec(0.1f64..10.0, nz),
            prop::collection::vec(-3.0f64..3.0, nz),
        )
            .prop_map(move |(e, f, h, c, ud, z)| {
                let rows = |v: &[f64], r: usize, cols: usize| -> Vec<Vec<f64>> {
                    (0..r).map(|i| v[i * cols..(i + 1) * cols].to_vec()).collect()
                };
                let u: Vec<Vec<f64>> = (0..nz)
                    .map(|i| (0..nz).map(|j| if i == j { ud[i] } else { 0.0 }).collect())
                    .collect();
                let json = serde_json::json!({"n_x": n_x, "n_lambda": nl, "n_u": n_u,
                    "E": rows(&e, nl, n_x), "F": rows(&f, nl, nl), "H": rows(&h, nl, n_u), "c": c,
                    "U": u, "z": z});
                serde_json::from_value::<ProjectionProblem>(json).expect("valid problem")
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn random_projections_are_feasible_and_bounded(p in random_problem()) {
        let s = p.setup();
        let (a, b, pairs) = s.complementarity_rows();
        let nz = s.dims.n_z();
        let u = Mat::from_fn(nz, nz, |i, j| s.u[(i, j)]);
        let mut solver = CcSolver::new(&CcProblem { u, a, b, pairs }, BnbSettings::default()).expect("B&B");
        let sol = solver.solve(p.z()).expect("B&B").clone();
        // The big-M model that `sdp-miqp` relaxes, solved exactly: with M = 1000 it can cut
        // off every complementary point (one generated problem needs λ₁ ≥ 2067), and then
        // the relaxation owes no bound.
        let (a, b, pairs) = s.complementarity_rows();
        let u = Mat::from_fn(nz, nz, |i, j| s.u[(i, j)]);
        let mut big_m = BigMSolver::new(&CcProblem { u, a, b, pairs }, s.big_m, BnbSettings::default())
            .expect("big-M B&B");
        let capped = big_m.solve(p.z()).expect("big-M B&B").objective;
        for kind in KINDS {
            let mut proj = SdpProjection::new(s.clone(), kind, SdpProjectionSettings::default()).expect("setup");
            let rep = proj.solve(p.z());
            if sol.objective.is_finite() && kind == SdpRelaxationKind::Miqp && !capped.is_finite() {
                // No capped point: only the rounded point is checked.
                if rep.status.is_success() {
                    let (comp, feas) = s.violations(&rep.delta);
                    prop_assert!(comp <= 1e-9 && feas <= 1e-9, "Miqp: δ̂ not complementary/feasible");
                    prop_assert!(rep.objective >= sol.objective - 1e-7 * (1.0 + sol.objective.abs()));
                }
            } else if sol.objective.is_finite() {
                let bound_opt = if kind == SdpRelaxationKind::Miqp { capped } else { sol.objective };
                check_against(&p, sol.objective, bound_opt, kind, "random").map_err(TestCaseError::fail)?;
            } else {
                // No complementary point: the SDP methods must not claim one.
                prop_assert!(!rep.status.is_success(), "{kind:?} claims a point on an infeasible problem");
            }
        }
    }
}

/// The methods are reachable by name through `ProjectionMethod`, and the trait path
/// reports the same bound and rank.
#[test]
fn projection_method_builds_the_sdp_projections() {
    let (p, _) = load("finger_projections_public.json").remove(3);
    for (name, kind) in [
        ("sdp-lcp", SdpRelaxationKind::Lcp),
        ("sdp-miqp", SdpRelaxationKind::Miqp),
        ("sdp-tight", SdpRelaxationKind::Tight),
    ] {
        let method: ProjectionMethod = name.parse().expect("method name");
        assert_eq!(method.name(), name);
        let record = p.solve(method, &c3_admm::C3Options::default()).expect("solve");
        let mut direct =
            SdpProjection::new(p.setup().clone(), kind, SdpProjectionSettings::default())
                .expect("setup");
        let mut delta = vec![0.0; p.z().len()];
        let stats = direct.project(p.z(), &mut delta);
        assert!(matches!(record.status, ProjectionStatus::Optimal | ProjectionStatus::Feasible));
        assert_eq!(record.rank, stats.rank);
        let (lb, lb2) = (record.lower_bound.expect("bound"), stats.lower_bound.expect("bound"));
        assert!((lb - lb2).abs() <= 1e-9 * (1.0 + lb.abs()));
        assert!(record.eta.expect("eta") >= 0.0);
        assert!(record.complementarity_violation <= 1e-9 && record.feasibility_violation <= 1e-9);
    }
}
