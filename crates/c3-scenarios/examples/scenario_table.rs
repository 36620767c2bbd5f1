//! Regenerates the success table of `docs/scenarios.md`: every scenario × every projection
//! method of `c3-admm`, pivoting over 10 noise seeds with both friction settings and, at the
//! report's friction, with the reference code's `D[3][4]` entry corrected.
//!
//! `cargo run -p c3-scenarios --release --example scenario_table -- [SEEDS] [--write docs/scenarios.md] [--pivoting-skip METHODS] [--seeds-for METHOD=K,...]`
//!
//! `--seeds-for` runs the named methods' pivoting rows over seeds 0..K instead of 0..SEEDS
//! (the SDP projections cost 10–100 ms each, 50 per MPC solve, so their rows use fewer seeds);
//! each row's success column shows its own denominator.
//!
//! Without `--write` it prints the Markdown; with it, it replaces the text between the
//! `<!-- scenario-table:begin -->` and `<!-- scenario-table:end -->` markers of that file.
#![allow(clippy::print_stdout, clippy::print_stderr)]

use c3_admm::{DeltaCarry, ProjectionMethod};
use c3_scenarios::config::{ModelParams, ScenarioConfig, ScenarioKind};
use c3_scenarios::{C3Planner, D34Entry, PivotingParams, RunSummary, parse_method, run, summarize};
use rayon::prelude::*;

const BEGIN: &str = "<!-- scenario-table:begin -->";
const END: &str = "<!-- scenario-table:end -->";

fn run_one(cfg: &ScenarioConfig, method: ProjectionMethod) -> Result<RunSummary, String> {
    run_stopping(cfg, method).map(|(s, _)| s)
}

/// A run and whether it stopped at `run.stop_above` (diverged).
fn run_stopping(
    cfg: &ScenarioConfig,
    method: ProjectionMethod,
) -> Result<(RunSummary, bool), String> {
    let mut planner = C3Planner::new(cfg, method).map_err(|e| e.to_string())?;
    let res = run(cfg, &mut planner).map_err(|e| e.to_string())?;
    Ok((summarize(&res), res.stopped_at_step.is_some()))
}

/// Pivoting runs stop at the first state with some |x_i| above this, as `cargo xtask
/// reproduce` does: such a run has diverged and fails, and simulating it on only costs time
/// (its projections see data of size 10¹⁰ and more).
const STOP_ABOVE: f64 = 1e3;

fn fmt(v: f64) -> String {
    if v.is_finite() && v.abs() < 1e3 { format!("{v:+.3}") } else { "diverged".into() }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() { f64::NAN } else { v[v.len() / 2] }
}

fn pivoting_rows(
    label: &str,
    params: PivotingParams,
    seeds: u64,
    skip: &[ProjectionMethod],
    seeds_for: &[(ProjectionMethod, u64)],
    out: &mut String,
) {
    out.push_str(&format!(
        "\n**Pivoting, {label}** — σ = 0.1, 7000 plant steps, seeds 0–{}{}:\n\n",
        seeds - 1,
        if seeds_for.is_empty() {
            ""
        } else {
            " (fewer for the rows whose success column says so)"
        }
    ));
    out.push_str("| method | success | diverged | mean (y − √2) per run: min / median / max | mean \\|θ − π/4\\|: median / max | max \\|x\\| over the last 1 s: median | median solve time (ms) | failed solves |\n");
    out.push_str("|---|---|---|---|---|---|---|---|\n");
    // Every method with the scenario's δ policy (carried between re-plans, as the ICRA
    // loop), then MIQP with δ reset at every solve (the C++ policy) for comparison.
    let rows = ProjectionMethod::ALL.iter().map(|&m| (m, m.name().to_string(), false)).chain(
        std::iter::once((ProjectionMethod::Miqp, "miqp, δ reset every solve".to_string(), true)),
    );
    for (method, name, reset) in rows {
        if skip.contains(&method) {
            out.push_str(&format!("| {name} | not run (`--pivoting-skip`) | | | | | | |\n"));
            continue;
        }
        let seeds = seeds_for.iter().find(|(m, _)| *m == method && !reset).map_or(seeds, |p| p.1);
        let t0 = std::time::Instant::now();
        let runs: Vec<Result<(RunSummary, bool), String>> = (0..seeds)
            .into_par_iter()
            .map(|seed| {
                let mut cfg = ScenarioConfig::default_for(ScenarioKind::Pivoting);
                cfg.model = ModelParams::Pivoting(params);
                cfg.run.seed = seed;
                cfg.run.stop_above = Some(STOP_ABOVE);
                if reset {
                    cfg.admm.delta_carry = DeltaCarry::Reset;
                    cfg.run.delta_reset_every = 0;
                }
                run_stopping(&cfg, method)
            })
            .collect();
        eprintln!(
            "pivoting {label}: {name} over {seeds} seeds in {:.0} s",
            t0.elapsed().as_secs_f64()
        );
        let done: Vec<&(RunSummary, bool)> = runs.iter().filter_map(|r| r.as_ref().ok()).collect();
        let wins = done.iter().filter(|(s, _)| s.success).count();
        let diverged = done.iter().filter(|(_, stopped)| *stopped).count();
        // The quality figures are over the runs that did not diverge.
        let ok: Vec<&RunSummary> =
            done.iter().filter(|(_, stopped)| !stopped).map(|(s, _)| s).collect();
        let mut dy: Vec<f64> = ok.iter().map(|s| s.errors.mean[2]).collect();
        let mut dth: Vec<f64> = ok.iter().map(|s| s.errors.mean_abs[4]).collect();
        let mut dx: Vec<f64> = ok.iter().map(|s| s.errors.max_abs[0]).collect();
        let mut times: Vec<f64> =
            ok.iter().filter_map(|s| s.solve_time_s.map(|t| t.median * 1e3)).collect();
        let fails: usize = done.iter().map(|(s, _)| s.solver_failures).sum();
        let (dy_min, dy_max) = (
            dy.iter().copied().fold(f64::INFINITY, f64::min),
            dy.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        );
        let th_max = dth.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let errors = runs.len() - done.len();
        out.push_str(&format!(
            "| {} | {wins}/{seeds}{} | {diverged} | {} / {} / {} | {} / {} | {} | {:.2} | {fails} |\n",
            name,
            if errors > 0 { format!(" ({errors} errors)") } else { String::new() },
            fmt(dy_min),
            fmt(median(&mut dy)),
            fmt(dy_max),
            fmt(median(&mut dth)),
            fmt(th_max),
            fmt(median(&mut dx)),
            median(&mut times),
        ));
    }
}

fn deterministic_rows(kind: ScenarioKind, out: &mut String) {
    let cfg = ScenarioConfig::default_for(kind);
    out.push_str(&format!(
        "\n**{}** — {} plant steps, no noise (the run is deterministic, so one run per method):\n\n",
        match kind {
            ScenarioKind::FingerGaiting => "Finger gaiting",
            _ => "Cartpole (Python reference: k_s = 50, x0 = (0.3, 0, 0.3, 0))",
        },
        cfg.run.steps
    ));
    out.push_str("| method | success | final state | checks | median solve time (ms) | failed solves |\n|---|---|---|---|---|---|\n");
    let rows: Vec<_> = ProjectionMethod::ALL
        .par_iter()
        .map(|&m| {
            let t0 = std::time::Instant::now();
            let r = run_one(&cfg, m);
            eprintln!("{kind:?}: {} in {:.0} s", m.name(), t0.elapsed().as_secs_f64());
            (m, r)
        })
        .collect();
    for (m, r) in rows {
        match r {
            Ok(s) => {
                let fin: Vec<String> = s.final_state.iter().map(|v| fmt(*v)).collect();
                let checks: Vec<String> = s
                    .checks
                    .iter()
                    .map(|c| format!("{} = {} (≤ {})", c.name, fmt(c.value), c.limit))
                    .collect();
                out.push_str(&format!(
                    "| {} | {} | ({}) | {} | {:.2} | {} |\n",
                    m.name(),
                    if s.success { "yes" } else { "no" },
                    fin.join(", "),
                    checks.join("; ").replace('|', "\\|"),
                    s.solve_time_s.map_or(f64::NAN, |t| t.median * 1e3),
                    s.solver_failures
                ));
            }
            Err(e) => out.push_str(&format!("| {} | error: {e} | | | | |\n", m.name())),
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let seeds: u64 = args.first().filter(|a| !a.starts_with("--")).map_or(Ok(10), |s| s.parse())?;
    let write = args.iter().position(|a| a == "--write").and_then(|i| args.get(i + 1));
    // Methods left out of the (10-seed, two-friction) pivoting tables, e.g. the slow
    // `miqp-bigm`: `--pivoting-skip miqp-bigm`.
    let skip: Vec<ProjectionMethod> = match args.iter().position(|a| a == "--pivoting-skip") {
        Some(i) => args
            .get(i + 1)
            .ok_or("--pivoting-skip needs a comma-separated list of methods")?
            .split(',')
            .map(parse_method)
            .collect::<Result<_, _>>()?,
        None => Vec::new(),
    };
    let seeds_for: Vec<(ProjectionMethod, u64)> = match args.iter().position(|a| a == "--seeds-for")
    {
        Some(i) => args
            .get(i + 1)
            .ok_or("--seeds-for needs METHOD=K[,METHOD=K...]")?
            .split(',')
            .map(|item| -> Result<(ProjectionMethod, u64), Box<dyn std::error::Error>> {
                let (m, k) = item.split_once('=').ok_or("--seeds-for items are METHOD=K")?;
                Ok((parse_method(m)?, k.parse()?))
            })
            .collect::<Result<_, _>>()?,
        None => Vec::new(),
    };
    let mut table = String::new();
    pivoting_rows(
        "the report's friction (μ1 = μ2 = 0.1, μ3 = 1; the default)",
        PivotingParams::default(),
        seeds,
        &skip,
        &seeds_for,
        &mut table,
    );
    pivoting_rows(
        "the report's friction with the corrected `D[3][4]` (`d34 = \"corrected\"`)",
        PivotingParams { d34: D34Entry::Corrected, ..PivotingParams::default() },
        seeds,
        &skip,
        &seeds_for,
        &mut table,
    );
    pivoting_rows(
        "the public code's friction (μ1 = μ2 = μ3 = 0.1)",
        PivotingParams::reference_code(),
        seeds,
        &skip,
        &seeds_for,
        &mut table,
    );
    deterministic_rows(ScenarioKind::FingerGaiting, &mut table);
    deterministic_rows(ScenarioKind::Cartpole, &mut table);
    match write {
        None => println!("{table}"),
        Some(path) => {
            let doc = std::fs::read_to_string(path)?;
            let (Some(b), Some(e)) = (doc.find(BEGIN), doc.find(END)) else {
                return Err(format!("{path} lacks the {BEGIN} / {END} markers").into());
            };
            let new = format!("{}{BEGIN}\n{table}\n{}", &doc[..b], &doc[e..]);
            std::fs::write(path, new)?;
            println!("updated {path}");
        }
    }
    Ok(())
}
