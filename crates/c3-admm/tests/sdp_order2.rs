//! The partial order-2 option of `sdp-tight` (`TightOptions::order2`): its certified bound
//! never drops below the order-1 `sdp-tight` bound (beyond the IPM's accuracy) and never
//! exceeds the exact optimum of the branch and bound, on the public pivoting projections and
//! on seeded random ones; δ̂ stays complementary.

mod support;

use c3_admm::ProjectionProblem;
use c3_admm::projection::sdp::{SdpProjection, SdpRelaxationKind, SdpSettings, TightOptions};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn load_pivoting() -> Vec<(ProjectionProblem, f64)> {
    support::load_projections("pivot_projections_public.json")
}

fn exact(p: &ProjectionProblem) -> f64 {
    support::exact_optimum(p)
}

/// The order-2 path solves the whole RLT set for its order-1 companion, so the order-1 run
/// does too (`lazy_rlt` off): the two order-1 bounds then come from the same SDP and agree to
/// rounding, which the 1e-9 tolerance below relies on (the lazy set's optimum agrees with the
/// whole set's only to the IPM tolerance, `sdp_lazy_rlt.rs`).
fn settings(order2: bool, max_clique: usize) -> SdpSettings {
    SdpSettings {
        tight: TightOptions {
            order2,
            order2_max_clique: max_clique,
            lazy_rlt: false,
            ..TightOptions::default()
        },
        ..SdpSettings::default()
    }
}

/// (certified bound, the order-2 SDP's own bound, number of PSD blocks) of `sdp-tight`.
fn bound(p: &ProjectionProblem, s: SdpSettings, what: &str) -> (f64, Option<f64>, usize) {
    let mut proj = SdpProjection::new(p.setup().clone(), SdpRelaxationKind::Tight, s)
        .unwrap_or_else(|e| panic!("{what}: setup {e}"));
    let blocks = proj.relaxation(p.z()).expect("relaxation").sdp().blocks.len();
    let rep = proj.solve(p.z());
    assert!(rep.status.is_success(), "{what}: status {:?}", rep.status);
    let (comp, feas) = p.setup().violations(&rep.delta);
    assert!(comp <= 1e-9 && feas <= 1e-9, "{what}: δ̂ violates ({comp:e}, {feas:e})");
    let lb = rep.lower_bound.unwrap_or_else(|| panic!("{what}: no bound ({:?})", rep.sdp_status));
    (lb, rep.order2_lower_bound, blocks)
}

/// Checks order-1 bound − tol ≤ order-2 bound ≤ optimum + tol and returns the two bounds.
fn check(p: &ProjectionProblem, opt: f64, max_clique: usize, what: &str) -> (f64, f64, usize) {
    let (lb1, none, blocks1) = bound(p, settings(false, max_clique), what);
    let (lb2, own, blocks2) = bound(p, settings(true, max_clique), what);
    assert_eq!((blocks1, none), (1, None), "{what}: order 1 has one block and no order-2 bound");
    let scale = 1.0 + opt.abs();
    assert!(lb2 <= opt + 1e-7 * scale, "{what}: bound {lb2} above the optimum {opt}");
    assert!(lb2 >= lb1 - 1e-9 * scale, "{what}: bound {lb2} below order 1's {lb1}");
    if blocks2 > 1 {
        // The order-2 SDP's own certified bound: valid, and below order 1's only by the
        // larger SDP's IPM inaccuracy (measured ≤ 6e-6 relative).
        let own = own.unwrap_or_else(|| panic!("{what}: no order-2 bound"));
        assert!(own <= opt + 1e-7 * scale, "{what}: order-2 bound {own} above the optimum {opt}");
        assert!(own >= lb1 - 2e-5 * scale, "{what}: order-2 bound {own} far below order 1's {lb1}");
        assert!(lb2 >= own - 1e-12 * scale, "{what}: reported {lb2} below the order-2 bound {own}");
    }
    (lb1, lb2, blocks2)
}

/// A third of the public pivoting projections (every third), cliques ≤ 6 (most pairs but
/// the three with 11–12 variables get their blocks).
#[test]
fn order2_bound_is_between_order1_and_the_optimum_on_public_pivoting() {
    let mut with_blocks = 0;
    for (k, (p, recorded)) in load_pivoting().iter().enumerate().step_by(3) {
        let opt = exact(p);
        assert!((opt - recorded).abs() <= 1e-6 * (1.0 + recorded.abs()), "pivot[{k}]");
        let (_, _, blocks) = check(p, opt, 6, &format!("pivot[{k}]"));
        if blocks > 1 {
            with_blocks += 1;
        }
    }
    assert_eq!(with_blocks, 20, "every pivoting problem has small cliques");
}

/// One pivoting problem with every pair lifted (cliques up to 12, the default limit): the
/// order-1 bound of per-pair products alone has a gap there, and the blocks may not lose it.
#[test]
fn order2_with_every_pivoting_pair_lifted() {
    let (p, opt) = &load_pivoting()[0];
    let per_pair_only = |order2| SdpSettings {
        tight: TightOptions { rlt: false, order2, ..TightOptions::default() },
        ..SdpSettings::default()
    };
    let (lb1, _, _) = bound(p, per_pair_only(false), "pivot[0] order 1");
    let (lb2, own, blocks) = bound(p, per_pair_only(true), "pivot[0] order 2");
    // 1 moment block + (moment, localizing) per pair.
    assert_eq!(blocks, 21);
    let scale = 1.0 + opt.abs();
    let own = own.expect("order-2 bound");
    assert!(lb2 <= opt + 1e-7 * scale && own <= opt + 1e-7 * scale, "{lb2}, {own} vs {opt}");
    assert!(lb2 >= lb1 - 1e-9 * scale, "bound {lb2} below order 1's {lb1}");
    // Here the blocks (their localizing matrices of λᵢ ≥ 0) do raise the bound a little.
    assert!(own > lb1, "order 2 {own} vs order 1 {lb1}");
}

/// Seeded random projections with dense rows (every clique is all the variables).
#[test]
fn order2_bound_is_between_order1_and_the_optimum_on_random_problems() {
    let mut rng = StdRng::seed_from_u64(11);
    for k in 0..12 {
        let (n_x, nl, n_u) = (rng.random_range(1..=2), rng.random_range(2..=3), 1);
        let p = support::random_dense_projection(&mut rng, n_x, nl, n_u);
        let opt = exact(&p);
        if !opt.is_finite() {
            continue;
        }
        let (_, _, blocks) = check(&p, opt, 12, &format!("random[{k}]"));
        assert_eq!(blocks, 1 + 2 * nl, "random[{k}]: a moment and a localizing block per pair");
    }
}
