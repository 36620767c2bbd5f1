//! Proposition 1 of the report on the public pivoting projections: the engine emits exactly the
//! hand-written C and A_i of (4)–(10), both solve to the same value, and that value is a lower
//! bound on the exact (enumerated) projection optimum.

mod common;

use common::pivot;
use moment_relax::{CertifyOptions, NativeIpm, SdpSolver, SdpStatus};

#[test]
fn engine_emits_the_report_matrices() {
    for p in pivot::load().iter().take(10) {
        let hand = p.hand_built();
        let relax = p.engine_built();
        let eng = relax.sdp();
        assert_eq!(eng.blocks, vec![25]);
        assert_eq!(eng.constraints.len(), hand.constraints.len());
        let close = |a: &faer::Mat<f64>, b: &faer::Mat<f64>| {
            (0..a.nrows()).all(|i| {
                (0..a.ncols())
                    .all(|j| (a[(i, j)] - b[(i, j)]).abs() <= 1e-12 * (1.0 + b[(i, j)].abs()))
            })
        };
        assert!(
            close(&eng.c_blocks[0].to_dense(), &hand.c_blocks[0].to_dense()),
            "C differs from (4)"
        );
        for (k, (e, h)) in eng.constraints.iter().zip(&hand.constraints).enumerate() {
            assert!(close(&e.a_blocks[0].to_dense(), &h.a_blocks[0].to_dense()), "A_{k} differs");
            assert_eq!((e.lower, e.upper), (h.lower, h.upper), "bounds of constraint {k}");
        }
    }
}

#[test]
fn proposition_1_bounds_the_exact_projection_optimum() {
    for (k, p) in pivot::load().iter().enumerate() {
        let hand = NativeIpm::default().solve(&p.hand_built()).unwrap();
        let relax = p.engine_built();
        let sol = NativeIpm::default().solve(relax.sdp()).unwrap();
        // A few instances stop at their best iterate just above the 1e-8 gap (`Inaccurate`).
        for s in [&sol, &hand] {
            assert!(
                matches!(s.status, SdpStatus::Optimal | SdpStatus::Inaccurate),
                "instance {k}: {:?}",
                s.status
            );
            assert!(
                s.residuals.gap < 1e-7 && s.residuals.primal < 1e-7,
                "instance {k}: {:?}",
                s.residuals
            );
        }
        let f = sol.dual_objective;
        assert!(
            (f - hand.dual_objective).abs() <= 1e-6 * (1.0 + f.abs()),
            "instance {k}: {f} vs {}",
            hand.dual_objective
        );
        assert!(
            f <= p.exact_objective * (1.0 + 1e-7) + 1e-7,
            "instance {k}: f* = {f} > {}",
            p.exact_objective
        );
        let cert = relax.certify(&sol, &CertifyOptions::default(), None).unwrap();
        // No variable bounds in this POP, so the bound is certified only when C − Σyᵢ Aᵢ is
        // PSD as computed (no trace bound needed); it must then be below the optimum too.
        if let Some(safe) = cert.safe_lower_bound {
            assert!(safe <= f + 1e-9 && safe <= p.exact_objective * (1.0 + 1e-7) + 1e-7);
        }
        assert!(cert.lower_bound.unwrap() <= p.exact_objective * (1.0 + 1e-7) + 1e-7);
    }
}

/// Session 8's path settings, the centering rescue (`IpmSettings::rescue_centering`) and the
/// refinement only near the end (`IpmSettings::refine_below`), change the path and not the
/// answer. On the report's hand-built Proposition 1 SDPs (side 25, no reductions) and on the
/// reduced Proposition 2 SDPs, the workspace with the defaults reaches the tolerances on every
/// one (no retry behind it), with the optimum of session 7's settings; random SDPs agree too.
/// The rescue fires on some of them, and only where its step is the longer one.
#[test]
fn the_centering_rescue_fires_and_keeps_the_optimum() {
    use moment_relax::{
        IpmSettings, IpmWorkspace, LeafElimination, LinearElimination, RangeReduction,
    };
    let data = pivot::load();
    let hand = data.iter().map(pivot::Projection::hand_built);
    // Proposition 2 as the native solver sees it by default: leaves out, indicators
    // projected out, range reduced.
    let prop2 = data.iter().map(|p| {
        let sdp = p.prop2();
        let leafless = LeafElimination::new(&sdp).unwrap().problem().clone();
        let projected = LinearElimination::new(&leafless).unwrap().problem().clone();
        RangeReduction::new(&projected).unwrap().problem().clone()
    });
    let public = hand.chain(prop2).map(|p| (p, true));
    let random = (0..60).map(|seed| (common::random_sdp(seed), false));
    let session7 =
        IpmSettings { rescue_centering: false, refine_below: f64::MAX, ..IpmSettings::default() };
    let mut fired = 0;
    for (k, (sdp, must_converge)) in public.chain(random).enumerate() {
        let mut ws = IpmWorkspace::new(&sdp, &IpmSettings::default()).unwrap();
        let on = ws.solve();
        let steps: Vec<_> = ws.history().iter().filter(|h| h.centering).collect();
        fired += usize::from(!steps.is_empty());
        assert!(steps.iter().all(|h| h.sigma == 1.0), "problem {k}");
        if must_converge || !steps.is_empty() {
            assert_eq!(on.status, SdpStatus::Optimal, "problem {k}: {:?}", on.residuals);
        } else {
            assert!(matches!(on.status, SdpStatus::Optimal | SdpStatus::Inaccurate), "{k}");
        }
        let mut ws = IpmWorkspace::new(&sdp, &session7).unwrap();
        let off = ws.solve();
        assert!(ws.history().iter().all(|h| !h.centering), "problem {k}: a rescue when off");
        if off.status == SdpStatus::Optimal && on.status == SdpStatus::Optimal {
            let scale = 1.0 + on.dual_objective.abs() + off.dual_objective.abs();
            assert!(
                (on.dual_objective - off.dual_objective).abs() <= 1e-6 * scale,
                "problem {k}: {} with the defaults, {} with session 7's settings",
                on.dual_objective,
                off.dual_objective
            );
        }
    }
    assert!(fired >= 1, "the rescue never fired");
}
