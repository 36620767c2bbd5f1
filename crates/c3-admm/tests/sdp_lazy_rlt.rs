//! `sdp-tight`'s lazy RLT products (`TightOptions::lazy_rlt`, the default): the bound equals
//! the whole RLT relaxation's to the IPM's tolerance and never exceeds the exact optimum of the
//! branch and bound, δ̂ stays complementary, the working set carries over between calls and
//! across `update_setup`, and `reset_warm_start` forgets it.

mod support;

use c3_admm::projection::sdp::{SdpProjection, SdpRelaxationKind, SdpSettings, TightOptions};
use c3_admm::{Projection, ProjectionProblem};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn settings(lazy: bool) -> SdpSettings {
    SdpSettings {
        tight: TightOptions { lazy_rlt: lazy, ..TightOptions::default() },
        ..SdpSettings::default()
    }
}

fn tight(p: &ProjectionProblem, lazy: bool) -> SdpProjection {
    SdpProjection::new(p.setup().clone(), SdpRelaxationKind::Tight, settings(lazy)).expect("setup")
}

/// Lazy and whole bounds agree to `tol`·(1 + |opt|), both are valid, δ̂ is complementary.
/// Returns the constraint counts of the lazy and the whole SDP.
fn compare(
    lazy: &mut SdpProjection,
    p: &ProjectionProblem,
    opt: f64,
    tol: f64,
    what: &str,
) -> (usize, usize) {
    let a = lazy.solve(p.z());
    let b = tight(p, false).solve(p.z());
    let scale = 1.0 + opt.abs();
    for (rep, name) in [(&a, "lazy"), (&b, "whole")] {
        assert!(rep.status.is_success(), "{what} {name}: {:?}", rep.status);
        let (comp, feas) = p.setup().violations(&rep.delta);
        assert!(comp <= 1e-9 && feas <= 1e-9, "{what} {name}: δ̂ violates ({comp:e}, {feas:e})");
        let lb = rep.lower_bound.unwrap_or_else(|| panic!("{what} {name}: no bound"));
        assert!(lb <= opt + 1e-7 * scale, "{what} {name}: bound {lb} above the optimum {opt}");
    }
    let (la, lb) = (a.lower_bound.unwrap_or(f64::NAN), b.lower_bound.unwrap_or(f64::NAN));
    assert!((la - lb).abs() <= tol * scale, "{what}: lazy bound {la} vs whole {lb}");
    assert!(a.sdp_size.1 <= b.sdp_size.1, "{what}: the working set is a subset");
    assert!(a.sdp_solves >= 1 && b.sdp_solves >= 1, "{what}: solve counts");
    (a.sdp_size.1, b.sdp_size.1)
}

/// Every other public pivoting projection, one projector carried through them with
/// `update_setup` (as the C3 solver does after each re-linearization).
#[test]
fn lazy_rlt_matches_the_whole_relaxation_on_public_pivoting() {
    let problems = support::load_projections("pivot_projections_public.json");
    let mut lazy = tight(&problems[0].0, true);
    let mut smaller = 0;
    for (k, (p, recorded)) in problems.iter().enumerate().step_by(2) {
        let opt = support::exact_optimum(p);
        assert!((opt - recorded).abs() <= 1e-6 * (1.0 + recorded.abs()), "pivot[{k}]");
        assert!(lazy.update_setup(p.setup()).expect("same dimensions"));
        let (used, whole) = compare(&mut lazy, p, opt, 1e-7, &format!("pivot[{k}]"));
        if used < whole {
            smaller += 1;
        }
    }
    // Most RLT products are inactive on pivoting: the point of generating them lazily.
    assert!(smaller >= 25, "the working set was smaller than the whole set {smaller}/30 times");
}

/// Seeded random projections with dense rows, a fresh projector each (an empty working set).
#[test]
fn lazy_rlt_matches_the_whole_relaxation_on_random_problems() {
    let mut rng = StdRng::seed_from_u64(23);
    let mut solved = 0;
    for k in 0..16 {
        let (n_x, nl, n_u) = (rng.random_range(1..=3), rng.random_range(2..=5), 1);
        let p = support::random_dense_projection(&mut rng, n_x, nl, n_u);
        let opt = support::exact_optimum(&p);
        if !opt.is_finite() {
            continue;
        }
        compare(&mut tight(&p, true), &p, opt, 1e-7, &format!("random[{k}]"));
        solved += 1;
    }
    assert!(solved >= 10, "only {solved} feasible random problems");
}

/// A second call with the same target starts from the products that carried weight in the
/// first, so it needs one SDP; after `reset_warm_start` the next call is a fresh projector's.
#[test]
fn the_working_set_carries_over_and_reset_forgets_it() {
    let problems = support::load_projections("pivot_projections_public.json");
    let p = &problems[17].0;
    let mut proj = tight(p, true);
    let first = proj.solve(p.z());
    assert!(first.sdp_solves >= 2, "an empty working set misses products: {}", first.sdp_solves);
    let second = proj.solve(p.z());
    assert_eq!(second.sdp_solves, 1, "the carried working set suffices for the same target");
    let (a, b) = (first.lower_bound.expect("bound"), second.lower_bound.expect("bound"));
    assert!((a - b).abs() <= 1e-6 * (1.0 + a.abs()), "{a} vs {b}");
    proj.reset_warm_start();
    let again = proj.solve(p.z());
    assert_eq!(again.sdp_solves, first.sdp_solves);
    assert_eq!(again.sdp_size, first.sdp_size);
    assert_eq!(again.lower_bound, first.lower_bound, "deterministic from an empty set");
    assert_eq!(again.delta, first.delta);
}
