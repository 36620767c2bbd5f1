//! `sdp-lcp` and `sdp-miqp` solved in complementarity coordinates (`SdpSettings::reduce`),
//! with the chordal decomposition (`SdpSettings::chordal`) and, for `sdp-miqp`, with s
//! projected out (`SdpSettings::eliminate_s`), all on by default, give the relaxation of the
//! report's variables: the same SDP value and lower bound as the whole SDP in δ, on smaller
//! SDPs, on the public data and on random problems with dependent rows of [E H]; with s
//! projected out the completed solution is one of Proposition 2's SDP (its residuals there),
//! also when small big-M caps bind.

mod support;

use c3_admm::projection::sdp::{SdpProjection, SdpRelaxationKind, SdpSettings};
use c3_admm::{ProjectionProblem, ProjectionStatus};
use moment_relax::SdpStatus;
use proptest::prelude::*;

const KINDS: [SdpRelaxationKind; 2] = [SdpRelaxationKind::Lcp, SdpRelaxationKind::Miqp];

/// One solve: the SDP's dual value when it solved (residuals below 1e-6), the certified
/// lower bound, the side of X and whether it was reduced.
struct Solve {
    value: Option<f64>,
    lower_bound: Option<f64>,
    side: usize,
    reduced: bool,
}

/// Solves with the given settings. Random problems with dependent rows and multipliers in
/// the hundreds make the IPM fail now and then even after its retries; such a failure must
/// be honest (the SDP's status says so, the projection still reports what it found, never
/// that the projection is infeasible), and the SDP is never called infeasible unless it is
/// `sdp-miqp`'s with an M below the optimum's λ or w (`big_m_cuts`).
fn solve(
    p: &ProjectionProblem,
    kind: SdpRelaxationKind,
    (reduce, chordal, eliminate_s): (bool, bool, bool),
    big_m_cuts: bool,
) -> Solve {
    let settings = SdpSettings { reduce, chordal, eliminate_s, ..SdpSettings::default() };
    let mut proj = SdpProjection::new(p.setup().clone(), kind, settings).expect("setup");
    let rep = proj.solve(p.z());
    let what = format!("{kind:?} reduce={reduce} chordal={chordal} eliminate_s={eliminate_s}");
    let solved = matches!(rep.sdp_status, SdpStatus::Optimal | SdpStatus::Inaccurate);
    if kind == SdpRelaxationKind::Lcp || !big_m_cuts {
        assert_ne!(rep.sdp_status, SdpStatus::Infeasible, "{what}");
    }
    assert_ne!(rep.status, ProjectionStatus::Infeasible, "{what}");
    if solved {
        assert!(rep.status.is_success(), "{what}: {:?}", rep.status);
        // The reported residuals are those of the SDP of `sdp_size` (with s eliminated: of
        // the completed solution on Proposition 2's SDP).
        let r = rep.residuals;
        assert!(r.primal < 1e-6 && r.dual < 1e-6, "{what}: residuals {r:?}");
    }
    Solve {
        value: solved.then_some(rep.sdp_dual),
        lower_bound: rep.lower_bound,
        side: rep.sdp_size.0,
        reduced: proj.reduced(),
    }
}

/// The solves that succeed agree on the SDP value (to the IPM's tolerance) and on the
/// certified bound, no bound exceeds the exact optimum, at most one of a kind's five solves
/// fails (any of sdp-miqp's when `big_m_cuts`, none when `strict`), and the reduced SDP is
/// never larger. Returns the side of `sdp-lcp`'s reduced X, if reduced.
fn agree(
    p: &ProjectionProblem,
    opt: f64,
    what: &str,
    strict: bool,
    big_m_cuts: bool,
) -> Result<Option<usize>, String> {
    let mut side = None;
    for kind in KINDS {
        let max_failed = match (strict, kind == SdpRelaxationKind::Miqp && big_m_cuts) {
            (true, _) => 0,
            (false, true) => 5,
            (false, false) => 1,
        };
        let run = |settings| solve(p, kind, settings, big_m_cuts);
        let full = run((false, false, false));
        let red = run((true, false, false));
        let ch = run((true, true, false));
        // s projected out, in coordinates and in δ (the setting only acts on sdp-miqp).
        let el = run((true, true, true));
        let el_full = run((false, false, true));
        if full.reduced {
            return Err(format!("{what} {kind:?}: reduce = false still reduced"));
        }
        if el.side != red.side {
            return Err(format!("{what} {kind:?}: reported side {} with s eliminated", el.side));
        }
        let runs = [
            ("δ", &full),
            ("reduced", &red),
            ("reduced + chordal", &ch),
            ("reduced, s eliminated", &el),
            ("δ, s eliminated", &el_full),
        ];
        let failed: Vec<&str> =
            runs.iter().filter(|(_, s)| s.value.is_none()).map(|(name, _)| *name).collect();
        if failed.len() > max_failed {
            return Err(format!("{what} {kind:?}: the SDP failed {failed:?}"));
        }
        let opt_tol = 1e-7 * (1.0 + opt.abs());
        for (name, s) in runs {
            if let Some(lb) = s.lower_bound
                && lb > opt + opt_tol
            {
                return Err(format!("{what} {kind:?}: {name} bound {lb} above the optimum {opt}"));
            }
        }
        let solved: Vec<(&str, f64, Option<f64>)> = runs
            .iter()
            .filter_map(|(name, s)| s.value.map(|d| (*name, d, s.lower_bound)))
            .collect();
        for (k, &(ref_name, d_ref, lb_ref)) in solved.iter().enumerate() {
            for &(name, d, lb) in &solved[k + 1..] {
                if (d_ref - d).abs() > 1e-6 * (1.0 + d_ref.abs()) {
                    return Err(format!(
                        "{what} {kind:?}: {name} SDP value {d} vs {d_ref} ({ref_name})"
                    ));
                }
                if let (Some(a), Some(b)) = (lb_ref, lb)
                    && (a - b).abs() > 1e-6 * (1.0 + a.abs())
                {
                    return Err(format!("{what} {kind:?}: {name} bound {b} vs {a} ({ref_name})"));
                }
            }
        }
        if red.reduced && red.side > full.side {
            return Err(format!("{what} {kind:?}: reduced side {} > {}", red.side, full.side));
        }
        if kind == SdpRelaxationKind::Lcp && red.reduced {
            side = Some(red.side);
        }
    }
    Ok(side)
}

#[test]
fn public_projections_match_the_relaxation_in_delta() {
    for (file, reduced_side) in
        [("pivot_projections_public.json", 17), ("finger_projections_public.json", 0)]
    {
        let cases = support::load_projections(file);
        for (k, (p, opt)) in cases.iter().enumerate().step_by(2) {
            let side = agree(p, *opt, &format!("{file}[{k}]"), true, false)
                .unwrap_or_else(|e| panic!("{e}"));
            // Pivoting's [E H] has rank 6 of 10: X over [1, λ, w_B] has side 1 + 10 + 6, and
            // Proposition 2's Y over [1, s, λ, w_B] splits into that block and ones of [1, s];
            // with s projected out only the first is left.
            if reduced_side > 0 {
                assert_eq!(side, Some(reduced_side), "{file}[{k}]");
                let blocks = |eliminate_s| {
                    let settings = SdpSettings { eliminate_s, ..SdpSettings::default() };
                    SdpProjection::new(p.setup().clone(), SdpRelaxationKind::Miqp, settings)
                        .expect("setup")
                        .solved_blocks()
                        .expect("blocks")
                };
                assert_eq!(blocks(true), vec![reduced_side], "{file}[{k}]");
                let split = blocks(false);
                assert_eq!(split.iter().max(), Some(&reduced_side), "{file}[{k}]: {split:?}");
                assert_eq!(split.iter().sum::<usize>() - (split.len() - 1), 27, "{split:?}");
            }
        }
    }
}

/// With a big-M small enough that the caps λᵢ + wᵢ ≤ M bind, Proposition 2's value rises
/// above the M = 1000 one; projecting s out (which then solves the SDP with the caps) still
/// gives Proposition 2's value, in coordinates and in δ.
#[test]
fn binding_big_m_caps_keep_the_eliminated_sdp_equal_to_proposition_2() {
    let cases = support::load_projections("pivot_projections_public.json");
    let mut binding = 0;
    for (k, (p, _)) in cases.iter().enumerate().step_by(6) {
        let value = |big_m: f64, reduce: bool, eliminate_s: bool| {
            let mut setup = p.setup().clone();
            setup.big_m = big_m;
            let settings = SdpSettings { reduce, eliminate_s, ..SdpSettings::default() };
            let mut proj =
                SdpProjection::new(setup, SdpRelaxationKind::Miqp, settings).expect("setup");
            let rep = proj.solve(p.z());
            let r = rep.residuals;
            // Inaccurate: the gap stalled above the IPM's 1e-8 (seen once, at 5e-8).
            let solved = matches!(rep.sdp_status, SdpStatus::Optimal | SdpStatus::Inaccurate);
            let ok = solved && r.primal < 1e-6 && r.dual < 1e-6;
            ok.then_some(rep.sdp_dual)
        };
        let Some(loose) = value(1000.0, true, false) else { continue };
        for big_m in [0.5, 2.0, 8.0] {
            let Some(prop2) = value(big_m, false, false) else { continue };
            for reduce in [true, false] {
                let el = value(big_m, reduce, true).expect("the eliminated SDP solves");
                assert!(
                    (el - prop2).abs() <= 1e-6 * (1.0 + prop2.abs()),
                    "[{k}] M = {big_m} reduce = {reduce}: {el} vs Proposition 2's {prop2}"
                );
            }
            if prop2 > loose + 1e-6 * (1.0 + loose.abs()) {
                binding += 1;
            }
        }
    }
    assert!(binding >= 3, "only {binding} cases where the caps bind");
}

/// Random projections whose [E H] has exactly dependent rows (a mirrored row, a zero row
/// and a sum of two rows, as contacts give) on top of random ones.
fn dependent_problem() -> impl Strategy<Value = ProjectionProblem> {
    (1usize..=3, 1usize..=2, 0usize..=2).prop_flat_map(|(n_x, n_free, n_u)| {
        let nl = n_free + 3;
        let nz = n_x + nl + n_u;
        (
            prop::collection::vec(-2.0f64..2.0, n_free * (n_x + n_u)),
            prop::collection::vec(-2.0f64..2.0, nl * nl),
            prop::collection::vec(-2.0f64..2.0, nl),
            prop::collection::vec(0.1f64..10.0, nz),
            prop::collection::vec(-3.0f64..3.0, nz),
        )
            .prop_map(move |(a, f, c, ud, z)| {
                let np = n_x + n_u;
                let mut rows: Vec<Vec<f64>> =
                    (0..n_free).map(|i| a[i * np..(i + 1) * np].to_vec()).collect();
                rows.push(rows[0].iter().map(|v| -v).collect());
                rows.push(vec![0.0; np]);
                let last = rows[n_free - 1].clone();
                rows.push(rows[0].iter().zip(&last).map(|(p, q)| p + q).collect());
                let e: Vec<Vec<f64>> = rows.iter().map(|r| r[..n_x].to_vec()).collect();
                let h: Vec<Vec<f64>> = rows.iter().map(|r| r[n_x..].to_vec()).collect();
                let f: Vec<Vec<f64>> = (0..nl).map(|i| f[i * nl..(i + 1) * nl].to_vec()).collect();
                let u: Vec<Vec<f64>> = (0..nz)
                    .map(|i| (0..nz).map(|j| if i == j { ud[i] } else { 0.0 }).collect())
                    .collect();
                let json = serde_json::json!({"n_x": n_x, "n_lambda": nl, "n_u": n_u,
                    "E": e, "F": f, "H": h, "c": c, "U": u, "z": z});
                serde_json::from_value::<ProjectionProblem>(json).expect("valid problem")
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn random_dependent_rows_match_the_relaxation_in_delta(p in dependent_problem()) {
        let (opt, largest) = support::exact_projection(&p);
        prop_assume!(opt.is_finite());
        // A λ or w of the optimum above M: the big-M model cuts the optimum off, and its SDP
        // may well be infeasible (sdp-miqp then certifies no bound).
        let big_m_cuts = largest >= p.setup().big_m;
        agree(&p, opt, "random", false, big_m_cuts).map_err(TestCaseError::fail)?;
        let settings = SdpSettings::default();
        let proj = SdpProjection::new(p.setup().clone(), SdpRelaxationKind::Lcp, settings)
            .expect("setup");
        prop_assert!(proj.reduced(), "exactly dependent rows must not block the reduction");
    }
}
