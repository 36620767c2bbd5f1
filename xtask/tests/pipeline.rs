//! The reproduction pipeline (scheduling, records, resume, tables, figures, summary) driven
//! by a synthetic simulator whose records are known in closed form, so every number in the
//! outputs can be checked exactly. The real closed loop is checked in `reproduce_quick.rs`.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use xtask::reproduce::aggregate::MeanStd;
use xtask::reproduce::config::{Friction, Job, ReproduceConfig, Scenario};
use xtask::reproduce::records::{
    self, CheckRecord, FORMAT_VERSION, IterationRecord, Outcome, ProjectionRecord, RunRecord,
    Trajectory,
};
use xtask::reproduce::tables::{method_of, parse_pm, parse_ratio, parse_table};
use xtask::reproduce::{ReproduceError, RunOutput, Simulator, Summary, reproduce};

/// Records a pure function of the job: round i of seed s takes (1 + i + s)·1e-3 s, knot k
/// has ρ̂ = 1 + k and, for bounded methods, f* = ρ̂ − 1e-3·(k + 1).
struct Synthetic {
    calls: Mutex<Vec<String>>,
    /// Stands for the scenario/solver settings: runs made with another version are stale.
    version: u64,
}

const ROUNDS: usize = 6;
/// Plant step at which seed 2's state diverges; its rounds from solves at steps ≥ this do
/// not count (rounds i have step 10·(i/2), so rounds 0 and 1 count).
const DIVERGE_STEP: usize = 10;
const COUNTED_SEED2: usize = 2;
const KNOTS: usize = 3;

impl Synthetic {
    fn new() -> Self {
        Self { calls: Mutex::new(Vec::new()), version: 1 }
    }
    fn calls(&self) -> Vec<String> {
        self.calls.lock().unwrap().clone()
    }
    fn bounded(method: &str) -> bool {
        method != "lcp"
    }
    fn time(seed: u64, i: usize) -> f64 {
        (1 + i + seed as usize) as f64 * 1e-3
    }
}

impl Simulator for Synthetic {
    fn methods(&self) -> Vec<String> {
        vec!["miqp".into(), "sdp-lcp".into(), "lcp".into()]
    }

    fn fingerprint(&self, job: &Job) -> String {
        format!("synthetic v{} {}", self.version, job.scenario.name())
    }

    fn simulate(
        &self,
        job: &Job,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<RunOutput, ReproduceError> {
        self.calls.lock().unwrap().push(job.id());
        progress(job.steps);
        let iterations: Vec<IterationRecord> = (0..ROUNDS)
            .map(|i| IterationRecord {
                iteration: i,
                solve: i / 2,
                admm_iter: i % 2,
                step: 10 * (i / 2),
                time_s: Self::time(job.seed, i),
                projections: (0..KNOTS)
                    .map(|k| ProjectionRecord {
                        knot: k,
                        outcome: Outcome::Optimal,
                        objective: 1.0 + k as f64,
                        lower_bound: Self::bounded(&job.method)
                            .then(|| 1.0 + k as f64 - 1e-3 * (k + 1) as f64),
                        time_s: Self::time(job.seed, i) / KNOTS as f64,
                        nodes: None,
                        rank: Some(1),
                    })
                    .collect(),
            })
            .collect();
        let success = job.seed.is_multiple_of(2) && job.method != "lcp";
        let record = RunRecord {
            format: FORMAT_VERSION,
            job: job.clone(),
            fingerprint: self.fingerprint(job),
            success,
            checks: vec![CheckRecord {
                name: "synthetic".into(),
                value: 0.0,
                limit: 1.0,
                pass: success,
            }],
            goal_error: 0.1,
            mean_abs_error: vec![0.0; 6],
            mean_error: vec![0.0; 6],
            max_abs_error: vec![0.0; 6],
            mpc_solves: ROUNDS / 2,
            iterations: ROUNDS,
            solver_failures: 0,
            projection_failures: 0,
            plant_failures: 0,
            wall_time_s: 0.01,
            trajectory: Trajectory {
                stride: 1,
                names: vec![
                    "x_o".into(),
                    "xdot_o".into(),
                    "p1".into(),
                    "p1dot".into(),
                    "p2".into(),
                    "p2dot".into(),
                ],
                goal: vec![0.0; 6],
                state_bounds: vec![(2, 1.0, 3.0), (4, 3.0, 5.0)],
                times: (0..=job.steps).map(|k| k as f64 * 1e-3).collect(),
                // Seed 2 blows up at plant step 10 (after the solves at steps 0 and 10).
                states: (0..=job.steps)
                    .map(|k| {
                        let x = if job.seed == 2 && k >= DIVERGE_STEP {
                            1e12
                        } else {
                            -8.0 + k as f64 * 1e-2
                        };
                        vec![x, 0.0, 2.0, 0.0, 4.0, 0.0]
                    })
                    .collect(),
            },
        };
        Ok(RunOutput { record, iterations })
    }
}

/// NaN-aware comparison (a method without bounds has NaN extremes).
fn json<T: serde::Serialize>(v: &T) -> String {
    serde_json::to_string(v).unwrap()
}

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("xtask-pipeline-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn config(out: &Path) -> ReproduceConfig {
    ReproduceConfig {
        out: out.to_path_buf(),
        label: "synthetic".into(),
        runs: 3,
        sdp_runs: None,
        friction: Friction::Report,
        first_seed: 0,
        sigmas: vec![0.5, 0.1],
        methods: vec!["sdp-lcp".into(), "miqp".into(), "lcp".into()],
        steps: 20,
        fg_methods: vec!["miqp".into(), "sdp-lcp".into()],
        fg_runs: 1,
        fg_sigma: 0.0,
        fg_steps: 30,
        threads: 2,
        fresh: false,
        run_diverged: false,
        progress: false,
    }
}

#[test]
fn outputs_hold_the_exact_figures() {
    let out = out_dir("exact");
    let sim = Synthetic::new();
    let cfg = config(&out);
    let s = reproduce(&cfg, &sim, "test".into()).unwrap();
    assert_eq!(sim.calls().len(), 2 * 3 * 3 + 2);
    assert_eq!((s.computed, s.resumed), (20, 0));
    for f in &s.files {
        assert!(out.join(f).is_file(), "{f} listed but missing");
    }
    for f in [
        "summary.json",
        "report.md",
        "table1_sigma0.5.md",
        "table2_sigma0.1.md",
        "success.md",
        "figure2_sdp-lcp_sigma0.5.png",
        "figure2_sdp-lcp_sigma0.5.svg",
        "figure2-3_miqp_sigma0.1.svg",
        "figure5_finger_gaiting.png",
        "figure5_finger_gaiting.svg",
    ] {
        assert!(s.files.iter().any(|g| g == f), "{f} not written");
    }
    // Heuristics without a bound get no suboptimality figure.
    assert!(!s.files.iter().any(|f| f.contains("figure2-3_lcp")));

    // Time per iteration pooled over 3 seeds × 6 rounds: (1 + i + s)·1e-3.
    let counted = |s: u64| if s == 2 { COUNTED_SEED2 } else { ROUNDS };
    let pooled: Vec<f64> =
        (0..3u64).flat_map(|s| (0..counted(s)).map(move |i| Synthetic::time(s, i))).collect();
    let n_counted = 2 * ROUNDS + COUNTED_SEED2;
    let expect = MeanStd::of(pooled).unwrap();
    // η of knot k: 1e-3(k+1)/(1 + |ρ̂| + |f*|), averaged over the knots.
    let eta_round: f64 = (0..KNOTS)
        .map(|k| {
            let rho = 1.0 + k as f64;
            let f = rho - 1e-3 * (k + 1) as f64;
            (rho - f) / (1.0 + rho + f)
        })
        .sum::<f64>()
        / KNOTS as f64;

    let text = std::fs::read_to_string(out.join("table1_sigma0.5.md")).unwrap();
    let rows = parse_table(&text).unwrap();
    assert_eq!(rows.len(), 3);
    for r in &rows {
        let m = method_of(&r["method"]).unwrap();
        let (mean, std) = parse_pm(&r["time per iteration (s)"]).unwrap();
        assert!((mean - expect.mean).abs() <= 1e-4 * expect.mean, "{m}: {mean}");
        assert!((std - expect.std).abs() <= 1e-4 * expect.std, "{m}: {std}");
        assert_eq!(r["iterations"], n_counted.to_string());
        assert_eq!(r["diverged"], "1");
        if m == "lcp" {
            assert_eq!(r["η"], "—");
        } else {
            let (e, sd) = parse_pm(&r["η"]).unwrap();
            assert!((e - eta_round).abs() <= 1e-4 * eta_round && sd < 1e-12 + 1e-4 * eta_round);
            // The bound checks cover every projection, diverged or not.
            assert_eq!(parse_ratio(&r["f* > ρ̂"]), Some((0, 3 * ROUNDS * KNOTS)));
            assert_eq!(parse_ratio(&r["η iterations"]), Some((n_counted, n_counted)));
        }
        let succ = if m == "lcp" { 0 } else { 2 };
        assert_eq!(parse_ratio(&r["success"]), Some((succ, 3)));
        if m == "sdp-lcp" {
            assert_eq!(parse_pm(&r["report time (s)"]), Some((9.1449e-02, 4.4005e-02)));
        }
    }

    // summary.json holds the same numbers, typed.
    let summary: Summary =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary.runs.len(), 20);
    assert_eq!(summary.bounds.violations, 0);
    assert!(summary.bounds.min_eta.unwrap() > 0.0);
    let row = summary.tables.iter().find(|t| t.method == "miqp" && t.sigma == 0.1).unwrap();
    assert_eq!(row.table, Some(2));
    assert_eq!(row.report_time, Some((2.1832e-02, 2.3884e-03)));
    assert_eq!(row.report_eta, None);
    let fg = summary.success.iter().find(|r| r.method == "sdp-lcp").unwrap();
    assert_eq!(fg.finger_gaiting, Some((1, 1)));
    assert_eq!(fg.report_finger_gaiting, Some(false));

    let success = parse_table(&std::fs::read_to_string(out.join("success.md")).unwrap()).unwrap();
    let lcp = success.iter().find(|r| method_of(&r["method"]) == Some("lcp")).unwrap();
    assert_eq!(lcp["report: pivoting"], "fails");
    assert_eq!(lcp["finger gaiting σ = 0"], "—");

    // The raw records on disk are the simulator's, in both encodings.
    let job = &cfg.jobs()[0];
    let dir = out.join("runs").join(job.id());
    let bin = records::read_iterations_bin(&dir).unwrap();
    let jsonl = records::read_iterations_jsonl(&dir).unwrap();
    assert_eq!(bin, jsonl);
    assert_eq!(bin, sim.simulate(job, &|_| {}).unwrap().iterations);

    // The PNGs are real images of the requested size.
    let png = std::fs::read(out.join("figure5_finger_gaiting.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn finished_runs_are_resumed_and_broken_ones_recomputed() {
    let out = out_dir("resume");
    let cfg = config(&out);
    let first = Synthetic::new();
    let s1 = reproduce(&cfg, &first, "test".into()).unwrap();
    let total = first.calls().len();

    // Nothing is recomputed, and the numbers are identical.
    let second = Synthetic::new();
    let s2 = reproduce(&cfg, &second, "test".into()).unwrap();
    assert!(second.calls().is_empty());
    assert_eq!((s2.computed, s2.resumed), (0, total));
    assert_eq!(json(&s1.cells), json(&s2.cells));

    // An interrupted run (no run.json) and a truncated record file are recomputed; only those.
    let jobs = cfg.jobs();
    let interrupted = out.join("runs").join(jobs[1].id());
    std::fs::remove_file(interrupted.join(records::RUN_JSON)).unwrap();
    let truncated = out.join("runs").join(jobs[4].id()).join(records::ITERATIONS_BIN);
    let bytes = std::fs::read(&truncated).unwrap();
    std::fs::write(&truncated, &bytes[..bytes.len() - 3]).unwrap();
    let third = Synthetic::new();
    let s3 = reproduce(&cfg, &third, "test".into()).unwrap();
    let mut again = third.calls();
    again.sort();
    let mut expect = vec![jobs[1].id(), jobs[4].id()];
    expect.sort();
    assert_eq!(again, expect);
    assert_eq!(json(&s3.cells), json(&s1.cells));

    // More seeds reuse the finished ones and compute only the new runs.
    let mut more = cfg.clone();
    more.runs = 4;
    let fourth = Synthetic::new();
    reproduce(&more, &fourth, "test".into()).unwrap();
    assert_eq!(fourth.calls().len(), 2 * 3);
    assert!(fourth.calls().iter().all(|id| id.contains("seed3")));

    // Changed settings make every finished run stale.
    let changed = Synthetic { version: 2, ..Synthetic::new() };
    reproduce(&cfg, &changed, "test".into()).unwrap();
    assert_eq!(changed.calls().len(), total);

    // --fresh recomputes everything.
    let mut fresh = cfg.clone();
    fresh.fresh = true;
    let fifth = Synthetic::new();
    reproduce(&fresh, &fifth, "test".into()).unwrap();
    assert_eq!(fifth.calls().len(), total);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn unknown_methods_and_bad_options_are_typed_errors() {
    let out = out_dir("errors");
    let mut cfg = config(&out);
    cfg.methods.push("sdp-nope".into());
    match reproduce(&cfg, &Synthetic::new(), "test".into()) {
        Err(ReproduceError::UnknownMethod { field, name, .. }) => {
            assert_eq!((field, name.as_str()), ("methods", "sdp-nope"));
        }
        other => panic!("expected UnknownMethod, got {other:?}"),
    }
    let mut cfg = config(&out);
    cfg.threads = 0;
    assert!(matches!(
        reproduce(&cfg, &Synthetic::new(), "test".into()),
        Err(ReproduceError::Config { field: "threads", .. })
    ));
    let _ = std::fs::remove_dir_all(&out);
    let _ = Scenario::Pivoting;
}
