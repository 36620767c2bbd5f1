//! Badly scaled targets: three `sdp-tight` projections recorded from our own pivoting closed
//! loop at σ = 0.5 (seed 10, `tests/data/tight_badly_scaled.jsonl`), where the forces of the
//! target reach 10²–10³ beside states of order 1 under weights 1000 and 1. The interior-point
//! method fails on their SDPs with and without its row scaling; the projection's last retry,
//! in variables scaled to the target's magnitudes, must solve them, so the certified bound is
//! tight (η ≤ 1e-6) instead of the failed solve's η ≈ 1, and it stays below the B&B optimum.

mod support;

use c3_admm::projection::sdp::{SdpProjection, SdpRelaxationKind, SdpSettings};
use c3_admm::{ProjectionProblem, ProjectionProblemData};

#[test]
fn badly_scaled_targets_are_solved_by_the_scaled_retry() {
    let text = include_str!("data/tight_badly_scaled.jsonl");
    let mut n = 0;
    for (k, line) in text.lines().enumerate() {
        let d: ProjectionProblemData = serde_json::from_str(line).expect("json");
        let p: ProjectionProblem = d.try_into().expect("problem");
        let opt = support::exact_optimum(&p);
        let mut proj =
            SdpProjection::new(p.setup().clone(), SdpRelaxationKind::Tight, SdpSettings::default())
                .expect("setup");
        let rep = proj.solve(p.z());
        assert!(rep.status.is_success(), "[{k}]: {:?}", rep.status);
        assert!(rep.ipm_retried, "[{k}]: solved without a retry");
        let lb = rep.lower_bound.expect("bound");
        assert!(lb <= opt + 1e-7 * (1.0 + opt.abs()), "[{k}]: bound {lb} above the optimum {opt}");
        let eta = rep.eta.expect("eta");
        assert!(eta <= 1e-6, "[{k}]: η = {eta} ({:?})", rep.sdp_status);
        let (comp, feas) = p.setup().violations(&rep.delta);
        assert!(comp <= 1e-9 && feas <= 1e-9, "[{k}]: δ̂ violates ({comp:e}, {feas:e})");
        n += 1;
    }
    assert_eq!(n, 3);
}

/// Two random projections with dependent rows of [E H] (c3-admm's `sdp_coordinates`
/// generator) whose optima lie far from their targets: multipliers of 30–40 and of 200–430
/// for targets of at most 3.
fn far_projections() -> Vec<ProjectionProblem> {
    include_str!("data/dependent_rows_projections.jsonl")
        .lines()
        .map(|line| serde_json::from_str(line).expect("projection problem"))
        .collect()
}

/// The first one's SDP in δ fails unscaled, with the row scaling and scaled to the target;
/// the last retry, scaled to the magnitudes of the exact B&B's projection, solves it.
#[test]
fn a_projection_far_from_its_target_is_solved_at_its_own_scale() {
    let p = &far_projections()[0];
    let opt = support::exact_optimum(p);
    let settings = SdpSettings { reduce: false, ..SdpSettings::default() };
    let mut proj =
        SdpProjection::new(p.setup().clone(), SdpRelaxationKind::Lcp, settings).expect("setup");
    let rep = proj.solve(p.z());
    assert!(rep.ipm_retried, "solved without a retry");
    let r = rep.residuals;
    assert!(r.primal < 1e-6 && r.dual < 1e-6, "{:?}: residuals {r:?}", rep.sdp_status);
    let lb = rep.lower_bound.expect("bound");
    assert!(lb <= opt + 1e-7 * (1.0 + opt.abs()), "bound {lb} above the optimum {opt}");
    let eta = rep.eta.expect("eta");
    assert!(eta <= 1e-6, "η = {eta}");
}

/// In the second, every candidate mode of `sdp-miqp`'s reduced chordal SDP (s kept) fails and the
/// exact B&B's point, complementary to its relative tolerance, has products λᵢwᵢ of 3e-7 at
/// multipliers of 300: its mode's QP gives the optimum complementary to 1e-9.
#[test]
fn the_exact_fallback_is_polished_to_the_absolute_tolerance() {
    let p = &far_projections()[1];
    let opt = support::exact_optimum(p);
    let settings = SdpSettings { eliminate_s: false, ..SdpSettings::default() };
    let mut proj =
        SdpProjection::new(p.setup().clone(), SdpRelaxationKind::Miqp, settings).expect("setup");
    let rep = proj.solve(p.z());
    assert!(rep.status.is_success(), "{:?}", rep.status);
    let rounding = rep.rounding.expect("rounding");
    assert!(rounding.exact_fallback, "{rounding:?}");
    let (comp, feas) = p.setup().violations(&rep.delta);
    assert!(comp <= 1e-9 && feas <= 1e-9, "δ̂ violates ({comp:e}, {feas:e})");
    assert!((rep.objective - opt).abs() <= 1e-7 * opt.abs(), "{} vs {opt}", rep.objective);
}
