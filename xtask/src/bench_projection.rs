//! `cargo xtask bench-projection [--instances FILE]`: per-projection time of the exact
//! complementarity projection (`bnb_miqp::CcSolver`, and the big-M model `BigMSolver`) against
//! Gurobi (`benches/peers/gurobi_projection.py`: big-M MIQP, new model per problem, one
//! thread, MIPGap 0, same `big_m`) on the same instance file. Prints medians, p99 and the
//! ratio, and checks that all methods reach the same optimum.

use bnb_miqp::{BigMSolver, BnbSettings, BnbStatus, CcProblem, CcSolver};
use c3_admm::ProjectionProblem;
use std::error::Error;
use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

/// Options of `bench-projection`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Projection problems (formats.md), relative to the workspace root.
    #[arg(long, default_value = "data/pivot_projections_public.json")]
    instances: PathBuf,
    /// Timed repeats of each problem for bnb-miqp (warm start reset before each).
    #[arg(long, default_value_t = 200)]
    repeats: usize,
    /// Timed repeats of each problem for Gurobi.
    #[arg(long, default_value_t = 5)]
    gurobi_repeats: usize,
    /// Python interpreter with gurobipy.
    #[arg(long, default_value = "python3")]
    python: String,
    /// Skip the Gurobi peer.
    #[arg(long)]
    no_gurobi: bool,
    /// Run Gurobi with tolerances 1e-9 instead of its defaults.
    #[arg(long)]
    tight: bool,
}

type Res<T> = Result<T, Box<dyn Error>>;

/// What the Gurobi peer reported: version, per-problem wall and Runtime samples (µs), and
/// objectives.
struct GurobiRun {
    version: String,
    wall: Vec<Vec<f64>>,
    runtime: Vec<Vec<f64>>,
    objective: Vec<Option<f64>>,
}

struct Instance {
    problem: CcProblem,
    z: Vec<f64>,
    big_m: f64,
    exact: Option<f64>,
}

fn f64s(v: &serde_json::Value, what: &str) -> Res<Vec<f64>> {
    v.as_array()
        .ok_or_else(|| format!("{what} is not an array"))?
        .iter()
        .map(|x| x.as_f64().ok_or_else(|| format!("{what} has a non-number").into()))
        .collect()
}

/// One problem of the instance file (formats.md, validated by `c3-admm`'s
/// [`ProjectionProblem`]) as the exact projection's [`CcProblem`]: v = δ = (x, λ, u), rows
/// [λ ≥ 0; E x + F λ + H u + c ≥ 0], pairs (i, n_λ + i).
fn instance(k: usize, p: &serde_json::Value) -> Res<Instance> {
    let problem: ProjectionProblem =
        serde_json::from_value(p.clone()).map_err(|e| format!("problem {k}: {e}"))?;
    let s = problem.setup();
    let (a, b, pairs) = s.complementarity_rows();
    Ok(Instance {
        problem: CcProblem { u: s.u.clone(), a, b, pairs },
        z: problem.z().to_vec(),
        big_m: s.big_m,
        exact: p["exact_objective"].as_f64(),
    })
}

/// Timing summary in µs: median over all samples, p99 over the per-problem medians, p99 and
/// max over all samples.
struct Stats {
    median: f64,
    p99_problems: f64,
    p99: f64,
    max: f64,
    samples: usize,
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

fn stats(per_problem: &[Vec<f64>]) -> Stats {
    let mut all: Vec<f64> = per_problem.iter().flatten().copied().collect();
    all.sort_by(f64::total_cmp);
    let mut meds: Vec<f64> = per_problem
        .iter()
        .map(|v| {
            let mut v = v.clone();
            v.sort_by(f64::total_cmp);
            quantile(&v, 0.5)
        })
        .collect();
    meds.sort_by(f64::total_cmp);
    Stats {
        median: quantile(&all, 0.5),
        p99_problems: quantile(&meds, 0.99),
        p99: quantile(&all, 0.99),
        max: quantile(&all, 1.0),
        samples: all.len(),
    }
}

fn row(name: &str, s: &Stats) {
    println!(
        "{name:<40} {:>11.2} {:>13.2} {:>11.2} {:>11.2} {:>8}",
        s.median, s.p99_problems, s.p99, s.max, s.samples
    );
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / (1.0 + a.abs().max(b.abs()))
}

pub(crate) fn run(args: &Args) -> Res<()> {
    let root = crate::project_root();
    let path = if args.instances.is_absolute() {
        args.instances.clone()
    } else {
        root.join(&args.instances)
    };
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let value: serde_json::Value = serde_json::from_str(&text)?;
    let list = match value {
        serde_json::Value::Array(v) => v,
        other => vec![other],
    };
    let insts: Vec<Instance> =
        list.iter().enumerate().map(|(k, p)| instance(k, p)).collect::<Res<_>>()?;
    if insts.is_empty() {
        return Err("no problems in the instance file".into());
    }
    let (n, m) = (insts[0].problem.u.nrows(), insts[0].problem.a.nrows());
    println!(
        "instances: {} ({} problems; first: n = {n} variables, {m} rows, {} pairs)",
        args.instances.display(),
        insts.len(),
        insts[0].problem.pairs.len()
    );

    // bnb-miqp CcSolver: solve only (cold: warm start reset), and new() + solve.
    let reps = args.repeats.max(1);
    let mut cc_times = Vec::with_capacity(insts.len());
    let mut cc_new_times = Vec::with_capacity(insts.len());
    let mut bigm_times = Vec::with_capacity(insts.len());
    let mut cc_obj = Vec::with_capacity(insts.len());
    let mut nodes = Vec::with_capacity(insts.len());
    let mut bigm_obj = Vec::with_capacity(insts.len());
    for inst in &insts {
        let settings = BnbSettings::default();
        let mut solver = CcSolver::new(&inst.problem, settings.clone())?;
        let sol = solver.solve(&inst.z)?;
        if sol.status != BnbStatus::Optimal {
            return Err(format!("CcSolver status {:?}", sol.status).into());
        }
        cc_obj.push(sol.objective);
        nodes.push(sol.nodes);
        let mut t = Vec::with_capacity(reps);
        for _ in 0..reps {
            solver.reset_warm_start();
            let t0 = Instant::now();
            std::hint::black_box(solver.solve(std::hint::black_box(&inst.z))?);
            t.push(t0.elapsed().as_secs_f64() * 1e6);
        }
        cc_times.push(t);
        let mut t = Vec::with_capacity(reps / 4 + 1);
        for _ in 0..reps / 4 + 1 {
            let t0 = Instant::now();
            let mut s = CcSolver::new(std::hint::black_box(&inst.problem), settings.clone())?;
            std::hint::black_box(s.solve(&inst.z)?);
            t.push(t0.elapsed().as_secs_f64() * 1e6);
        }
        cc_new_times.push(t);
        let mut b = BigMSolver::new(&inst.problem, inst.big_m, settings)?;
        bigm_obj.push(b.solve(&inst.z)?.objective);
        let mut t = Vec::with_capacity(reps / 10 + 1);
        for _ in 0..reps / 10 + 1 {
            let t0 = Instant::now();
            std::hint::black_box(b.solve(std::hint::black_box(&inst.z))?);
            t.push(t0.elapsed().as_secs_f64() * 1e6);
        }
        bigm_times.push(t);
    }

    // Gurobi peer.
    let mut gurobi: Option<GurobiRun> = None;
    if !args.no_gurobi {
        let script = root.join("benches/peers/gurobi_projection.py");
        let mut cmd = Command::new(&args.python);
        cmd.arg(&script)
            .arg("--instances")
            .arg(&path)
            .arg("--repeats")
            .arg(args.gurobi_repeats.to_string());
        if args.tight {
            cmd.arg("--tight");
        }
        match cmd.output() {
            Ok(out) if out.status.success() => {
                let v: serde_json::Value = serde_json::from_slice(&out.stdout)?;
                let probs = v["problems"].as_array().ok_or("gurobi peer: no problems")?;
                let wall = probs
                    .iter()
                    .map(|p| {
                        f64s(&p["wall_times_s"], "wall_times_s")
                            .map(|v| v.iter().map(|t| t * 1e6).collect())
                    })
                    .collect::<Res<Vec<Vec<f64>>>>()?;
                let rt = probs
                    .iter()
                    .map(|p| {
                        f64s(&p["runtimes_s"], "runtimes_s")
                            .map(|v| v.iter().map(|t| t * 1e6).collect())
                    })
                    .collect::<Res<Vec<Vec<f64>>>>()?;
                gurobi = Some(GurobiRun {
                    version: v["version"].as_str().unwrap_or("?").to_string(),
                    wall,
                    runtime: rt,
                    objective: probs.iter().map(|p| p["objective"].as_f64()).collect(),
                });
            }
            Ok(out) => eprintln!(
                "xtask: Gurobi peer failed ({}); `pip install gurobipy` or pass --no-gurobi:\n{}",
                out.status,
                String::from_utf8_lossy(&out.stderr)
            ),
            Err(e) => eprintln!("xtask: cannot run {}: {e}", args.python),
        }
    }

    println!();
    println!(
        "{:<40} {:>11} {:>13} {:>11} {:>11} {:>8}",
        "per-projection time [µs]", "median", "p99(problems)", "p99(all)", "max", "samples"
    );
    let cc = stats(&cc_times);
    row("bnb-miqp CcSolver (solve, cold)", &cc);
    row("bnb-miqp CcSolver (new + solve)", &stats(&cc_new_times));
    row("bnb-miqp BigMSolver (big-M model)", &stats(&bigm_times));
    let mut sorted_nodes = nodes.clone();
    sorted_nodes.sort_unstable();
    println!(
        "CcSolver nodes per projection: median {}, max {}",
        sorted_nodes[sorted_nodes.len() / 2],
        sorted_nodes[sorted_nodes.len() - 1]
    );
    let exact_diff = |obj: &[f64]| {
        insts
            .iter()
            .zip(obj)
            .filter_map(|(i, &o)| i.exact.map(|e| rel(o, e)))
            .fold(0.0f64, f64::max)
    };
    println!(
        "max relative difference to exact_objective: CcSolver {:.2e}, BigMSolver {:.2e}",
        exact_diff(&cc_obj),
        exact_diff(&bigm_obj)
    );
    if let Some(run) = &gurobi {
        let version = &run.version;
        let g = stats(&run.wall);
        row(&format!("gurobi {version} (build + optimize)"), &g);
        row(&format!("gurobi {version} (Runtime attribute)"), &stats(&run.runtime));
        let gobj: Vec<f64> = run.objective.iter().map(|o| o.unwrap_or(f64::NAN)).collect();
        let vs = cc_obj
            .iter()
            .zip(&gobj)
            .map(|(a, b)| rel(*a, *b))
            .fold(0.0f64, |a, d| if d.is_nan() { f64::INFINITY } else { a.max(d) });
        println!(
            "max relative difference: gurobi to exact_objective {:.2e}, CcSolver to gurobi {vs:.2e}",
            exact_diff(&gobj)
        );
        println!(
            "ratio gurobi / CcSolver (solve): median {:.0}x, p99(problems) {:.0}x",
            g.median / cc.median,
            g.p99_problems / cc.p99_problems
        );
    }
    Ok(())
}
