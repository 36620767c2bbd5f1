//! Regenerates the tables of `docs/sdp-projections.md`: every SDP projection (and the
//! `sdp-tight` ablation) on the public pivoting and finger-gaiting projections and on seeded
//! random ones, against the exact optimum of the branch and bound.
//!
//! ```text
//! cargo run --release -p c3-admm --example sdp_table            # markdown tables
//! cargo run --release -p c3-admm --example sdp_table -- --rows   # plus one line per problem
//! ```
#![allow(clippy::print_stdout)]

use std::error::Error;
use std::time::Instant;

use bnb_miqp::{CcSolver, DenseQp, QpProblem, QpSettings};
use c3_admm::projection::sdp::{
    SdpProjection, SdpProjectionReport, SdpProjectionSettings, SdpRelaxationKind, TightOptions,
};
use c3_admm::{BnbSettings, ProjectionProblem};
use faer::Mat;
use lcs_model::Dims;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

struct Case {
    name: String,
    problem: ProjectionProblem,
    /// From the file (enumeration of every mode) when present.
    recorded: Option<f64>,
}

fn load(path: &str, tag: &str) -> Result<Vec<Case>, Box<dyn Error>> {
    let text = std::fs::read_to_string(path)?;
    let values: Vec<serde_json::Value> = serde_json::from_str(&text)?;
    let mut out = Vec::new();
    for (k, v) in values.into_iter().enumerate() {
        let recorded = v.get("exact_objective").and_then(|e| e.as_f64());
        let problem: ProjectionProblem = serde_json::from_value(v)?;
        out.push(Case { name: format!("{tag}[{k}]"), problem, recorded });
    }
    Ok(out)
}

/// Random projections shaped like the pivoting ones: n_x = 10, n_λ = 10, n_u = 4, U =
/// diag(1000·1, 1, 1), F = G Gᵀ + S (P-matrix-like) and a target around a random point.
fn random_cases(count: usize, seed: u64) -> Result<Vec<Case>, Box<dyn Error>> {
    let mut rng = StdRng::seed_from_u64(seed);
    let dims = Dims { n_x: 6, n_lambda: 6, n_u: 3 };
    let nz = dims.n_z();
    let mut out = Vec::new();
    for k in 0..count {
        let nl = dims.n_lambda;
        let e = Mat::from_fn(nl, dims.n_x, |_, _| rng.random_range(-1.0..1.0));
        let g = Mat::from_fn(nl, nl, |_, _| rng.random_range(-1.0..1.0));
        let f = Mat::from_fn(nl, nl, |i, j| {
            (0..nl).map(|t| g[(i, t)] * g[(j, t)]).sum::<f64>() * 0.3
                + if i == j { 0.1 } else { 0.0 }
        });
        let h = Mat::from_fn(nl, dims.n_u, |_, _| rng.random_range(-1.0..1.0));
        let c: Vec<f64> = (0..nl).map(|_| rng.random_range(-2.0..2.0)).collect();
        let u = Mat::from_fn(nz, nz, |i, j| {
            if i != j {
                0.0
            } else if i < dims.n_x {
                10.0
            } else {
                1.0
            }
        });
        let z: Vec<f64> = (0..nz).map(|_| rng.random_range(-3.0..3.0)).collect();
        let setup = c3_admm::ProjectionSetup::new(dims, e, f, h, c, u, false, 1000.0)?;
        out.push(Case {
            name: format!("random[{k}]"),
            problem: ProjectionProblem::new(setup, z)?,
            recorded: None,
        });
    }
    Ok(out)
}

/// min (δ − z)ᵀU(δ − z) s.t. λ ≥ 0, w ≥ 0: the bound with complementarity dropped.
fn qp_bound(p: &ProjectionProblem) -> Result<f64, Box<dyn Error>> {
    let s = p.setup();
    let (a, b, _) = s.complementarity_rows();
    let nz = s.dims.n_z();
    let z = p.z();
    let u = Mat::from_fn(nz, nz, |i, j| s.u[(i, j)]);
    let uz: Vec<f64> = (0..nz).map(|i| (0..nz).map(|j| u[(i, j)] * z[j]).sum()).collect();
    let qp = QpProblem {
        p: Mat::from_fn(nz, nz, |i, j| 2.0 * u[(i, j)]),
        q: uz.iter().map(|v| -2.0 * v).collect(),
        a_ineq: a,
        b_ineq: b.iter().map(|v| -v).collect(),
        a_eq: Mat::zeros(0, nz),
        b_eq: Vec::new(),
    };
    let zuz: f64 = (0..nz).map(|i| z[i] * uz[i]).sum();
    Ok(DenseQp::new(&qp, QpSettings::default())?.solve().objective + zuz)
}

fn exact(p: &ProjectionProblem) -> Result<f64, Box<dyn Error>> {
    let mut solver = CcSolver::new(&p.setup().cc_problem(), BnbSettings::default())?;
    Ok(solver.solve(p.z())?.objective)
}

struct Row {
    eta: f64,
    sdp_value: f64,
    gap: f64,
    bound_gap: f64,
    rank1: bool,
    time: f64,
    rg: f64,
    svd_eta: f64,
    svd_comp: f64,
    fallback: bool,
    retried: bool,
    size: (usize, usize),
    valid: bool,
}

fn run(
    kind: SdpRelaxationKind,
    settings: &SdpProjectionSettings,
    cases: &[Case],
    optima: &[f64],
    rows: bool,
    label: &str,
) -> Result<Vec<Row>, Box<dyn Error>> {
    let mut out = Vec::new();
    for (case, &opt) in cases.iter().zip(optima) {
        let mut proj = SdpProjection::new(case.problem.setup().clone(), kind, settings.clone())?;
        let t0 = Instant::now();
        let rep: SdpProjectionReport = proj.solve(case.problem.z());
        let time = t0.elapsed().as_secs_f64();
        let (comp, feas) = case.problem.setup().violations(&rep.delta);
        let lb = rep.lower_bound.unwrap_or(f64::NEG_INFINITY);
        let valid = lb <= opt + 1e-7 * (1.0 + opt.abs()) && comp <= 1e-9 && feas <= 1e-9;
        let row = Row {
            eta: rep.eta.unwrap_or(f64::NAN),
            sdp_value: rep.sdp_primal,
            gap: (rep.objective - opt) / (1.0 + opt.abs()),
            bound_gap: (opt - lb) / (1.0 + opt.abs()),
            rank1: rep.rank == Some(1),
            time,
            rg: rep.residuals.gap,
            svd_eta: rep.svd.as_ref().map_or(f64::NAN, |s| s.eta),
            svd_comp: rep.svd.as_ref().map_or(f64::NAN, |s| s.complementarity_violation),
            fallback: rep.rounding.as_ref().is_some_and(|r| r.exact_fallback),
            retried: rep.ipm_retried,
            size: rep.sdp_size,
            valid,
        };
        if rows {
            println!(
                "{label:<22} {:<14} t_sdp {:.2}ms opt {opt:>12.6} rho^ {:>12.6} lb {lb:>12.6} dual {:>12.6} eta {:.2e} rank {:?} l2/l1 {:.1e} it {} {:?} svd_eta {:.2e} svd_comp {:.1e} valid {valid}",
                case.name,
                rep.sdp_time_s * 1e3,
                rep.objective,
                rep.sdp_dual,
                row.eta,
                rep.rank,
                rep.eig_ratio.unwrap_or(f64::NAN),
                rep.ipm_iterations,
                rep.sdp_status,
                row.svd_eta,
                row.svd_comp,
            );
        }
        out.push(row);
    }
    Ok(out)
}

fn stats(v: &mut [f64]) -> (f64, f64, f64) {
    let v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let mut s = v.clone();
    s.sort_by(f64::total_cmp);
    let mean = s.iter().sum::<f64>() / s.len() as f64;
    (mean, s[s.len() / 2], s[s.len() - 1])
}

fn main() -> Result<(), Box<dyn Error>> {
    let rows = std::env::args().any(|a| a == "--rows");
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/");
    let sets = vec![
        ("pivoting (60)", load(&format!("{root}pivot_projections_public.json"), "pivot")?),
        ("finger gaiting (20)", load(&format!("{root}finger_projections_public.json"), "finger")?),
        ("random (40)", random_cases(40, 7)?),
    ];
    let tight = |per_pair, rlt, bounds| SdpProjectionSettings {
        tight: TightOptions { per_pair, summed: !per_pair, rlt, bounds, ..TightOptions::default() },
        ..SdpProjectionSettings::default()
    };
    let mut scaled = SdpProjectionSettings::default();
    scaled.ipm.scale = true;
    let methods: Vec<(&str, SdpRelaxationKind, SdpProjectionSettings)> = vec![
        ("sdp-lcp (Prop. 1)", SdpRelaxationKind::Lcp, SdpProjectionSettings::default()),
        ("sdp-miqp (Prop. 2)", SdpRelaxationKind::Miqp, SdpProjectionSettings::default()),
        ("sdp-miqp, IPM row scaling on", SdpRelaxationKind::Miqp, scaled),
        ("tight: per-pair only", SdpRelaxationKind::Tight, tight(true, false, false)),
        ("tight: per-pair + box", SdpRelaxationKind::Tight, tight(true, false, true)),
        ("sdp-tight = per-pair + RLT", SdpRelaxationKind::Tight, SdpProjectionSettings::default()),
        ("tight: per-pair + RLT + box", SdpRelaxationKind::Tight, tight(true, true, true)),
    ];
    let mut notes = Vec::new();
    for (set, cases) in &sets {
        let optima: Vec<f64> = cases.iter().map(|c| exact(&c.problem)).collect::<Result<_, _>>()?;
        for (c, &o) in cases.iter().zip(&optima) {
            if let Some(r) = c.recorded {
                assert!(
                    (r - o).abs() <= 1e-6 * (1.0 + o.abs()),
                    "{}: B&B {o} vs recorded {r}",
                    c.name
                );
            }
        }
        println!("\n### {set}\n");
        println!(
            "| method | η mean | η median | η max | bound gap mean | ρ̂ gap max | rank-1 | Rg mean | SVD \\|η\\| mean | SVD max λᵢwᵢ median | fallbacks | ms median | valid |"
        );
        println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|");
        let qp: Vec<f64> = cases.iter().map(|c| qp_bound(&c.problem)).collect::<Result<_, _>>()?;
        for (label, kind, settings) in &methods {
            let r = run(*kind, settings, cases, &optima, rows, label)?;
            let retried = r.iter().filter(|x| x.retried).count();
            notes.push(format!(
                "{set}, {label}: SDP size {:?} (block side, constraints) on the first problem, {retried} IPM retries",
                r[0].size
            ));
            if *kind != SdpRelaxationKind::Tight {
                let d = r.iter().zip(&qp).map(|(x, q)| (x.sdp_value - q) / (1.0 + q.abs()));
                let (lo, hi) =
                    d.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
                notes.push(format!(
                    "{set}, {label}: (f_SDP − f_QP)/(1 + |f_QP|) in [{lo:.1e}, {hi:.1e}]"
                ));
            }
            let n = r.len();
            let col = |f: &dyn Fn(&Row) -> f64| stats(&mut r.iter().map(f).collect::<Vec<_>>());
            let (em, emed, emax) = col(&|x| x.eta);
            let (bgap, _, _) = col(&|x| x.bound_gap);
            let (_, _, gmax) = col(&|x| x.gap);
            let (rg, _, _) = col(&|x| x.rg);
            let (se, _, _) = col(&|x| x.svd_eta.abs());
            let (_, sc, _) = col(&|x| x.svd_comp);
            let (_, tmed, _) = col(&|x| x.time * 1e3);
            let rank1 = r.iter().filter(|x| x.rank1).count();
            let fb = r.iter().filter(|x| x.fallback).count();
            let valid = r.iter().filter(|x| x.valid).count();
            println!(
                "| {label} | {em:.2e} | {emed:.2e} | {emax:.2e} | {bgap:.2e} | {gmax:.2e} | {rank1}/{n} | {rg:.1e} | {se:.1e} | {sc:.1e} | {fb} | {tmed:.1} | {valid}/{n} |"
            );
        }
    }
    println!("\nf_QP = the bound with complementarity dropped (λ ≥ 0, w ≥ 0 only).\n");
    for n in notes {
        println!("- {n}");
    }
    Ok(())
}
