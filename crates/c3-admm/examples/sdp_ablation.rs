//! How much each tightening of `sdp-tight` tightens the certified bound and what it costs:
//! per-pair equalities, RLT products, bound products (trust box) and partial order-2 blocks,
//! added one at a time, on the 60 public pivoting projections (and seeded random ones),
//! against the exact optimum of the branch and bound. Prints the markdown table of
//! `docs/sdp-projections.md` (section "Ablation").
//!
//! ```text
//! cargo run --release -p c3-admm --example sdp_ablation                # 60 pivoting + 20 random
//! cargo run --release -p c3-admm --example sdp_ablation -- --limit 10  # first 10 of each
//! ```
#![allow(clippy::print_stdout)]

use std::error::Error;

use bnb_miqp::CcSolver;
use c3_admm::projection::sdp::{
    DEFAULT_ORDER2_MAX_CLIQUE, SdpProjection, SdpRelaxationKind, SdpSettings, TightOptions,
};
use c3_admm::{BnbSettings, ProjectionProblem};
use faer::Mat;
use lcs_model::Dims;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn load(path: &str) -> Result<Vec<ProjectionProblem>, Box<dyn Error>> {
    let text = std::fs::read_to_string(path)?;
    let values: Vec<serde_json::Value> = serde_json::from_str(&text)?;
    values.into_iter().map(|v| Ok(serde_json::from_value(v)?)).collect()
}

/// Seeded random projections shaped like the pivoting ones but with sparse rows: n_x = 6,
/// n_λ = 6, n_u = 3, each wᵢ on λᵢ, two other λ's, two x's and one u (cliques of 6), F's
/// diagonal in [0.1, 1.1) (not necessarily a P-matrix), U = diag(10·1, 1, 1).
fn random_cases(count: usize, seed: u64) -> Result<Vec<ProjectionProblem>, Box<dyn Error>> {
    let mut rng = StdRng::seed_from_u64(seed);
    let dims = Dims { n_x: 6, n_lambda: 6, n_u: 3 };
    let (nl, nz) = (dims.n_lambda, dims.n_z());
    let mut out = Vec::new();
    for _ in 0..count {
        let mut e = Mat::<f64>::zeros(nl, dims.n_x);
        let mut f = Mat::<f64>::zeros(nl, nl);
        let mut h = Mat::<f64>::zeros(nl, dims.n_u);
        for i in 0..nl {
            f[(i, i)] = rng.random_range(0.1..1.1);
            for _ in 0..2 {
                let j = (i + rng.random_range(1..nl)) % nl;
                f[(i, j)] = rng.random_range(-1.0..1.0);
                e[(i, rng.random_range(0..dims.n_x))] = rng.random_range(-1.0..1.0);
            }
            h[(i, rng.random_range(0..dims.n_u))] = rng.random_range(-1.0..1.0);
        }
        let c: Vec<f64> = (0..nl).map(|_| rng.random_range(-2.0..2.0)).collect();
        let u = Mat::from_fn(nz, nz, |i, j| match (i == j, i < dims.n_x) {
            (false, _) => 0.0,
            (true, true) => 10.0,
            (true, false) => 1.0,
        });
        let z: Vec<f64> = (0..nz).map(|_| rng.random_range(-3.0..3.0)).collect();
        let setup = c3_admm::ProjectionSetup::new(dims, e, f, h, c, u, false, 1000.0)?;
        out.push(ProjectionProblem::new(setup, z)?);
    }
    Ok(out)
}

fn exact(p: &ProjectionProblem) -> Result<f64, Box<dyn Error>> {
    let mut solver = CcSolver::new(&p.setup().cc_problem(), BnbSettings::default())?;
    Ok(solver.solve(p.z())?.objective)
}

/// One configuration of the ladder.
struct Config {
    name: &'static str,
    tight: TightOptions,
    /// The row this one adds one thing to (its bound may not drop below that row's).
    parent: Option<usize>,
}

fn configs() -> Vec<Config> {
    // The ladder solves every relaxation whole; the last row is the default's lazy RLT,
    // cold (a fresh projector per problem, so its working set starts empty every time).
    let t = |per_pair: bool, rlt: bool, bounds: bool, order2: Option<usize>| TightOptions {
        per_pair,
        summed: !per_pair,
        rlt,
        lazy_rlt: false,
        bounds,
        order2: order2.is_some(),
        order2_max_clique: order2.unwrap_or(DEFAULT_ORDER2_MAX_CLIQUE),
    };
    vec![
        Config {
            name: "rows + summed λᵀw = 0 (Prop. 1)",
            tight: t(false, false, false, None),
            parent: None,
        },
        Config {
            name: "per-pair λᵢwᵢ = 0", tight: t(true, false, false, None), parent: Some(0)
        },
        Config {
            name: "per-pair + bound products",
            tight: t(true, false, true, None),
            parent: Some(1),
        },
        Config {
            name: "per-pair + partial order 2, cliques ≤ 6",
            tight: t(true, false, false, Some(6)),
            parent: Some(1),
        },
        Config {
            name: "per-pair + partial order 2, cliques ≤ 12",
            tight: t(true, false, false, Some(12)),
            parent: Some(3),
        },
        Config {
            name: "per-pair + RLT, all products",
            tight: t(true, true, false, None),
            parent: Some(1),
        },
        Config {
            name: "per-pair + RLT + bound products",
            tight: t(true, true, true, None),
            parent: Some(5),
        },
        Config {
            name: "per-pair + RLT + partial order 2, cliques ≤ 6",
            tight: t(true, true, false, Some(6)),
            parent: Some(5),
        },
        Config {
            name: "per-pair + RLT, lazy (`sdp-tight` default), cold",
            tight: TightOptions { lazy_rlt: true, ..t(true, true, false, None) },
            parent: Some(5),
        },
    ]
}

/// Index of the whole per-pair + RLT relaxation in [`configs`] (the time baseline).
const DEFAULT_ROW: usize = 5;

struct Summary {
    gaps: Vec<f64>,
    rank1: usize,
    times: Vec<f64>,
    constraints: f64,
    blocks: f64,
    valid: usize,
    n: usize,
    bounds: Vec<f64>,
    /// Gaps of the order-2 SDP's own certified bound (partial order-2 rows only).
    own_gaps: Vec<f64>,
}

fn run(cfg: &Config, cases: &[ProjectionProblem], optima: &[f64]) -> Summary {
    let settings = SdpSettings { tight: cfg.tight.clone(), ..SdpSettings::default() };
    let mut s = Summary {
        gaps: Vec::new(),
        rank1: 0,
        times: Vec::new(),
        constraints: 0.0,
        blocks: 0.0,
        valid: 0,
        n: cases.len(),
        bounds: Vec::new(),
        own_gaps: Vec::new(),
    };
    for (p, &opt) in cases.iter().zip(optima) {
        let Ok(mut proj) =
            SdpProjection::new(p.setup().clone(), SdpRelaxationKind::Tight, settings.clone())
        else {
            s.bounds.push(f64::NEG_INFINITY);
            continue;
        };
        let blocks = proj.relaxation(p.z()).map(|r| r.sdp().blocks.len()).unwrap_or(0);
        let rep = proj.solve(p.z());
        s.times.push(rep.time_s);
        s.constraints += rep.sdp_size.1 as f64;
        s.blocks += blocks as f64;
        let lb = rep.lower_bound.unwrap_or(f64::NEG_INFINITY);
        s.bounds.push(lb);
        s.gaps.push((opt - lb) / (1.0 + opt.abs()));
        if let Some(own) = rep.order2_lower_bound {
            s.own_gaps.push((opt - own) / (1.0 + opt.abs()));
        }
        if rep.rank == Some(1) {
            s.rank1 += 1;
        }
        let (comp, feas) = p.setup().violations(&rep.delta);
        let tol = 1e-7 * (1.0 + opt.abs());
        if rep.status.is_success() && comp <= 1e-9 && feas <= 1e-9 && lb <= opt + tol {
            s.valid += 1;
        }
    }
    let n = cases.len().max(1) as f64;
    s.constraints /= n;
    s.blocks /= n;
    s
}

fn median(v: &[f64]) -> f64 {
    let mut v: Vec<f64> = v.iter().copied().filter(|x| !x.is_nan()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 { v[m] } else { 0.5 * (v[m - 1] + v[m]) }
}

fn load_avg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

fn table(title: &str, cases: &[ProjectionProblem]) -> Result<(), Box<dyn Error>> {
    let optima: Vec<f64> = cases.iter().map(exact).collect::<Result<_, _>>()?;
    println!("\n### {title} ({} problems)\n", cases.len());
    println!(
        "| relaxation | PSD blocks | constraints | bound gap mean | bound gap median | bound gap max | order-2 SDP's own bound gap mean | rank-1 | ms median | × time of `sdp-tight` | bound ≥ parent row's − 1e-7 | valid |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let cfgs = configs();
    let sums: Vec<Summary> = cfgs.iter().map(|c| run(c, cases, &optima)).collect();
    let base = median(&sums[DEFAULT_ROW].times);
    for (c, s) in cfgs.iter().zip(&sums) {
        let mean = s.gaps.iter().sum::<f64>() / s.gaps.len().max(1) as f64;
        let max = s.gaps.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let t = median(&s.times);
        let mono = c.parent.map_or("—".to_string(), |p| {
            let ok = s
                .bounds
                .iter()
                .zip(&sums[p].bounds)
                .zip(&optima)
                .filter(|((a, b), o)| **a >= **b - 1e-7 * (1.0 + o.abs()))
                .count();
            format!("{ok}/{} (vs row {})", s.n, p + 1)
        });
        println!(
            "| {} | {:.1} | {:.0} | {:.2e} | {:.2e} | {:.2e} | {} | {}/{} | {:.1} | {:.2} | {} | {}/{} |",
            c.name,
            s.blocks,
            s.constraints,
            mean,
            median(&s.gaps),
            max,
            if s.own_gaps.is_empty() {
                "—".to_string()
            } else {
                format!("{:.2e}", s.own_gaps.iter().sum::<f64>() / s.own_gaps.len() as f64)
            },
            s.rank1,
            s.n,
            1e3 * t,
            t / base,
            mono,
            s.valid,
            s.n
        );
    }
    Ok(())
}

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().collect();
    let limit = args
        .iter()
        .position(|a| a == "--limit")
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse::<usize>().ok())
        .unwrap_or(usize::MAX);
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data");
    let mut pivot = load(&format!("{root}/pivot_projections_public.json"))?;
    pivot.truncate(limit);
    let random = random_cases(20.min(limit), 7)?;
    println!("load average at start: {}", load_avg());
    table("pivoting", &pivot)?;
    table("random", &random)?;
    println!("\nload average at end: {}", load_avg());
    Ok(())
}
