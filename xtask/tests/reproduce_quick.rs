//! The real closed loop through the whole pipeline, on a configuration smaller than
//! `--quick` (CI runs `--quick` itself): every output exists, the tables parse and agree
//! with `summary.json`, and every projection record satisfies f* ≤ ρ̂ and η ≥ 0.

use std::path::PathBuf;

use c3_scenarios::{C3Planner, parse_method};
use xtask::reproduce::aggregate::{BOUND_TOL, DIVERGED};
use xtask::reproduce::c3sim::{C3Simulator, RecordingPlanner, scenario_config};
use xtask::reproduce::config::{Friction, Job, ReproduceConfig, Scenario};
use xtask::reproduce::records::{read_iterations_bin, read_iterations_jsonl, read_run};
use xtask::reproduce::tables::{method_of, parse_pm, parse_table};
use xtask::reproduce::verify::verify;
use xtask::reproduce::{Simulator, reproduce};

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("xtask-quick-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The exact B&B, the closed form, and every SDP relaxation this build has.
fn methods(sim: &C3Simulator) -> Vec<String> {
    let mut m = vec!["miqp".to_string(), "c3plus".to_string()];
    m.extend(sim.methods().into_iter().filter(|n| n.starts_with("sdp-")));
    m
}

#[test]
fn small_reproduction_passes_every_check() {
    let out = out_dir("small");
    let sim = C3Simulator::new();
    let config = ReproduceConfig {
        out: out.clone(),
        label: "test".into(),
        // One σ and 5 MPC solves of 4 projection rounds: the SDP relaxations take tens of
        // milliseconds per projection, and the test must stay around a minute.
        runs: 2,
        sdp_runs: Some(1),
        sigmas: vec![0.5],
        methods: methods(&sim),
        steps: 350,
        fg_methods: vec!["miqp".into(), "c3plus".into()],
        fg_runs: 1,
        fg_steps: 1000,
        threads: 2,
        progress: false,
        ..ReproduceConfig::default()
    };
    let summary = reproduce(&config, &sim, "test".into()).unwrap();
    assert_eq!(summary.runs.len(), config.jobs().len());

    let checked = verify(&out).unwrap();
    assert!(checked.ok(), "{:#?}", checked.problems);
    assert_eq!(checked.runs, config.jobs().len());
    assert!(checked.bounded > 0 && checked.table_rows == config.methods.len());

    // The same properties, checked here directly on every record.
    let mut bounded = 0;
    for job in config.jobs() {
        let dir = out.join("runs").join(job.id());
        let record = read_run(&dir).unwrap();
        let iterations = read_iterations_bin(&dir).unwrap();
        assert_eq!(
            serde_json::to_string(&iterations).unwrap(),
            serde_json::to_string(&read_iterations_jsonl(&dir).unwrap()).unwrap()
        );
        assert_eq!(iterations.len(), record.iterations);
        // Pivoting re-plans every 70 plant steps, finger gaiting every 100.
        let every = if job.scenario == Scenario::Pivoting { 70 } else { 100 };
        assert_eq!(record.mpc_solves, job.steps.div_ceil(every));
        for it in &iterations {
            assert_eq!(it.projections.len(), 10, "one projection per knot of the horizon");
            assert!(it.time_s > 0.0 && it.time_s.is_finite());
            for p in &it.projections {
                if let Some(f) = p.lower_bound {
                    bounded += 1;
                    let rho = p.objective;
                    assert!(
                        f <= rho + BOUND_TOL * (1.0 + rho.abs()),
                        "{}: f* {f} > ρ̂ {rho}",
                        job.id()
                    );
                    let eta = p.eta().unwrap();
                    assert!(eta >= -BOUND_TOL, "{}: η = {eta}", job.id());
                }
            }
        }
        // The exact B&B always proves a bound; the closed form never does.
        match job.method.as_str() {
            "miqp" => assert!(
                iterations.iter().flat_map(|i| &i.projections).all(|p| p.lower_bound.is_some())
            ),
            "c3plus" => assert!(
                iterations.iter().flat_map(|i| &i.projections).all(|p| p.lower_bound.is_none())
            ),
            _ => {}
        }
    }
    assert_eq!(bounded, checked.bounded);

    // Table 1 carries the report's MIQP row beside ours.
    let rows =
        parse_table(&std::fs::read_to_string(out.join("table1_sigma0.5.md")).unwrap()).unwrap();
    let miqp = rows.iter().find(|r| method_of(&r["method"]) == Some("miqp")).unwrap();
    assert_eq!(parse_pm(&miqp["report time (s)"]), Some((2.1604e-02, 2.8890e-03)));
    assert!(parse_pm(&miqp["η"]).unwrap().0 >= 0.0);

    // A second invocation resumes everything and reproduces the same tables.
    let again = reproduce(&config, &sim, "test".into()).unwrap();
    assert_eq!((again.computed, again.resumed), (0, config.jobs().len()));
    assert_eq!(
        serde_json::to_string(&again.cells).unwrap(),
        serde_json::to_string(&summary.cells).unwrap()
    );
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn recording_planner_applies_the_scenario_planners_inputs() {
    for (scenario, method, steps) in [
        (Scenario::Pivoting, "miqp", 700),
        (Scenario::Pivoting, "c3plus", 700),
        (Scenario::FingerGaiting, "miqp", 600),
    ] {
        let job = Job {
            scenario,
            method: method.into(),
            sigma: 0.5,
            seed: 7,
            steps,
            friction: Friction::ReferenceCode,
            run_diverged: false,
        };
        let config = scenario_config(&job);
        let m = parse_method(method).unwrap();
        let mut reference = C3Planner::new(&config, m).unwrap();
        let a = c3_scenarios::run(&config, &mut reference).unwrap();
        let mut recording = RecordingPlanner::new(&config, m, &|_| {}).unwrap();
        let b = c3_scenarios::run(&config, &mut recording).unwrap();
        assert_eq!(a.solves.len(), b.solves.len());
        for (sa, sb) in a.solves.iter().zip(&b.solves) {
            assert_eq!(sa.applied_u, sb.applied_u, "{method} at step {}", sa.step);
        }
        assert_eq!(a.states, b.states);
        let rounds: usize = b.solves.iter().map(|s| s.stats.projection_round_times_s.len()).sum();
        assert_eq!(recording.iterations.len(), rounds);
    }
}

/// A job stops at divergence unless it asks to run on (`--run-diverged`).
#[test]
fn jobs_stop_at_divergence_unless_told_otherwise() {
    let mut job = Job {
        scenario: Scenario::Pivoting,
        method: "miqp".into(),
        sigma: 0.5,
        seed: 0,
        steps: 70,
        friction: Friction::Report,
        run_diverged: false,
    };
    assert_eq!(scenario_config(&job).run.stop_above, Some(DIVERGED));
    job.run_diverged = true;
    assert_eq!(scenario_config(&job).run.stop_above, None);
}
