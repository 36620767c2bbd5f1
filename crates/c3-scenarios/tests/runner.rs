//! The closed-loop runner with simple controllers: plant = LCS rollout, seeded noise of the
//! documented size, re-plan cadence, clipping, failure fallback, success evaluation.

use c3_scenarios::config::{Fallback, ScenarioConfig, ScenarioKind};
use c3_scenarios::dare::solve_dare;
use c3_scenarios::{
    Plan, PlanOutcome, PlanRequest, Planner, ScenarioModel, SolveStats, run, summarize,
};
use faer::Mat;
use lcs_model::ContactModel;

/// Always applies the same input.
struct Constant(Vec<f64>);

impl Planner for Constant {
    fn name(&self) -> String {
        "constant".into()
    }
    fn plan(&mut self, _req: &PlanRequest<'_>) -> PlanOutcome {
        PlanOutcome::Planned(Plan {
            u: self.0.clone(),
            states: Vec::new(),
            stats: SolveStats::default(),
        })
    }
}

/// Fails on every other call.
struct Flaky {
    calls: usize,
    u: Vec<f64>,
}

impl Planner for Flaky {
    fn name(&self) -> String {
        "flaky".into()
    }
    fn plan(&mut self, _req: &PlanRequest<'_>) -> PlanOutcome {
        self.calls += 1;
        if self.calls.is_multiple_of(2) {
            PlanOutcome::Failed { reason: "synthetic failure".into(), stats: SolveStats::default() }
        } else {
            PlanOutcome::Planned(Plan {
                u: self.u.clone(),
                states: Vec::new(),
                stats: SolveStats::default(),
            })
        }
    }
}

/// LQR on the cartpole's LCS without the walls: u = −K x with K from the DARE.
struct Lqr(Mat<f64>);

impl Planner for Lqr {
    fn name(&self) -> String {
        "lqr".into()
    }
    fn plan(&mut self, req: &PlanRequest<'_>) -> PlanOutcome {
        let u = -(0..req.x.len()).map(|j| self.0[(0, j)] * req.x[j]).sum::<f64>();
        PlanOutcome::Planned(Plan { u: vec![u], states: Vec::new(), stats: SolveStats::default() })
    }
}

#[test]
fn noiseless_run_is_the_lcs_rollout() {
    let mut cfg = ScenarioConfig::default_for(ScenarioKind::FingerGaiting);
    cfg.run.steps = 300;
    cfg.run.plant_q_offset.clear();
    let u = vec![1.0, -0.5, 3.0, 2.0];
    let res = run(&cfg, &mut Constant(u.clone())).unwrap();
    let plant = ScenarioModel::new(&cfg, cfg.run.plant_dt).unwrap();
    let lcs = plant.linearize(&cfg.x0, &u).unwrap();
    let roll = lcs.rollout(&cfg.x0, &vec![u; 300]).unwrap();
    assert_eq!(res.states.len(), 301);
    for (a, b) in res.states.iter().zip(&roll.states) {
        for (p, q) in a.iter().zip(b) {
            assert!((p - q).abs() < 1e-12);
        }
    }
    assert_eq!(res.solves.len(), 3, "re-plans at steps 0, 100, 200");
    assert!(res.solves.iter().map(|s| s.step).eq([0, 100, 200]));
}

#[test]
fn noise_is_seeded_and_has_std_sigma_dt() {
    let mut cfg = ScenarioConfig::default_for(ScenarioKind::Pivoting);
    cfg.run.steps = 2000;
    cfg.run.noise_sigma = 0.5;
    cfg.run.seed = 11;
    let hold = vec![0.0, 0.0, 5.0, 5.0];
    let a = run(&cfg, &mut Constant(hold.clone())).unwrap();
    let b = run(&cfg, &mut Constant(hold.clone())).unwrap();
    assert_eq!(a.states, b.states, "same seed, same run");
    cfg.run.seed = 12;
    let c = run(&cfg, &mut Constant(hold.clone())).unwrap();
    assert_ne!(a.states, c.states);
    // Recover the noise: x_{k+1} − (A x + B u + D λ + d) at the plant's local LCS.
    let plant = ScenarioModel::new(&cfg, cfg.run.plant_dt).unwrap();
    let mut samples = Vec::new();
    for k in 0..cfg.run.steps {
        let l = plant.linearize(&a.states[k], &a.inputs[k]).unwrap();
        let pred = l.next_state(&a.states[k], &a.inputs[k], &a.forces[k]).unwrap();
        samples.extend(a.states[k + 1].iter().zip(&pred).map(|(x, p)| x - p));
    }
    let n = samples.len() as f64;
    let mean = samples.iter().sum::<f64>() / n;
    let std = (samples.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / n).sqrt();
    let want = 0.5 * 1e-3;
    assert!((std / want - 1.0).abs() < 0.03, "std {std} vs {want}");
    assert!(mean.abs() < 4.0 * want / n.sqrt());
}

#[test]
fn failures_are_recorded_and_the_fallback_applied() {
    let mut cfg = ScenarioConfig::default_for(ScenarioKind::Pivoting);
    cfg.run.steps = 280;
    cfg.run.noise_sigma = 0.0;
    let u = vec![0.5, 0.5, -2.0, 3.0];
    let res = run(&cfg, &mut Flaky { calls: 0, u: u.clone() }).unwrap();
    assert_eq!(res.solves.len(), 4);
    let clipped = vec![0.5, 0.5, 0.0, 3.0];
    assert_eq!(res.solves[0].failure, None);
    assert_eq!(res.solves[0].applied_u, clipped, "normal forces clipped at 0");
    assert_eq!(res.solves[1].failure.as_deref(), Some("synthetic failure"));
    assert_eq!(res.solves[1].applied_u, clipped, "hold the previous input");
    cfg.run.fallback = Fallback::Zero;
    let res = run(&cfg, &mut Flaky { calls: 0, u }).unwrap();
    assert_eq!(res.solves[1].applied_u, vec![0.0; 4]);
    assert!(res.inputs[70..140].iter().all(|u| u == &vec![0.0; 4]));
    assert_eq!(summarize(&res).solver_failures, 2);
}

#[test]
fn lqr_cartpole_is_judged_by_the_criterion() {
    let cfg = ScenarioConfig::default_for(ScenarioKind::Cartpole);
    let lcs = ScenarioModel::new(&cfg, cfg.mpc.dt).unwrap().linearize(&cfg.x0, &[0.0]).unwrap();
    let q = Mat::from_fn(4, 4, |i, j| if i == j { cfg.mpc.q[i] } else { 0.0 });
    let r = Mat::from_fn(1, 1, |_, _| 1.0);
    let p = solve_dare(lcs.a(), lcs.b(), &q, &r).unwrap().p;
    let bt = lcs.b().transpose().to_owned();
    let s = (&bt * &p * lcs.b())[(0, 0)] + 1.0;
    let k = (&bt * &p * lcs.a()) * (1.0 / s);
    let res = run(&cfg, &mut Lqr(k)).unwrap();
    let e = &res.evaluation;
    // LQR stabilizes the upright pole from this state; the walls only help.
    assert!(e.success, "{:?}", e.checks);
    assert!(e.max_abs_error.iter().all(|v| *v <= 0.05));
    // A controller that does nothing lets the pole fall onto a wall and stay off the goal.
    let res = run(&cfg, &mut Constant(vec![0.0])).unwrap();
    assert!(!res.evaluation.success);
}

#[test]
fn pivoting_without_control_fails_the_criterion() {
    let mut cfg = ScenarioConfig::default_for(ScenarioKind::Pivoting);
    cfg.run.steps = 1500;
    let res = run(&cfg, &mut Constant(vec![0.0; 4])).unwrap();
    let s = summarize(&res);
    assert!(!s.success);
    assert_eq!(s.checks.len(), 4);
    assert!(s.window_start_s > 0.49 && s.window_start_s < 0.51);
}

/// Records the plant steps at which it is planned and at which its δ is dropped.
#[derive(Default)]
struct Recorder {
    plans: Vec<usize>,
    resets: Vec<usize>,
}

impl Planner for Recorder {
    fn name(&self) -> String {
        "recorder".into()
    }
    fn plan(&mut self, req: &PlanRequest<'_>) -> PlanOutcome {
        self.plans.push(req.step);
        PlanOutcome::Planned(Plan {
            u: vec![0.0; 4],
            states: Vec::new(),
            stats: SolveStats::default(),
        })
    }
    fn reset_delta(&mut self) {
        // The step of the plan that follows this reset (or of the next one).
        self.resets.push(self.plans.len());
    }
}

#[test]
fn delta_is_dropped_every_150_plant_steps_between_replans() {
    // The pivoting default: re-plan every 70 steps, drop δ every 150 (the ICRA loop).
    let mut cfg = ScenarioConfig::default_for(ScenarioKind::Pivoting);
    cfg.run.steps = 700;
    cfg.run.noise_sigma = 0.0;
    assert_eq!((cfg.run.replan_every, cfg.run.delta_reset_every), (70, 150));
    let mut rec = Recorder::default();
    run(&cfg, &mut rec).unwrap();
    assert_eq!(rec.plans, (0..700).step_by(70).collect::<Vec<_>>());
    // Resets at steps 0, 150, 300, 450, 600: before plans 0, 3 (step 210), 5 (350),
    // 7 (490), 9 (630) — counted as the plans already made when each reset happens.
    assert_eq!(rec.resets, vec![0, 3, 5, 7, 9]);
    cfg.run.delta_reset_every = 0;
    let mut never = Recorder::default();
    run(&cfg, &mut never).unwrap();
    assert!(never.resets.is_empty());
}

/// `run.stop_above` ends the run at the first state beyond it and fails the evaluation with
/// a check of its own; the pivoting start has y = 1.36, so a limit of 1 stops after step 1.
#[test]
fn a_run_stops_once_the_state_leaves_stop_above() {
    let mut cfg = ScenarioConfig::default_for(ScenarioKind::Pivoting);
    cfg.run.steps = 300;
    cfg.run.stop_above = Some(1.0);
    let res = run(&cfg, &mut Constant(vec![0.0; 4])).unwrap();
    assert_eq!(res.stopped_at_step, Some(1));
    assert_eq!((res.times.len(), res.states.len(), res.inputs.len()), (2, 2, 1));
    assert!(!res.evaluation.success);
    let last = res.evaluation.checks.last().expect("checks");
    assert!(last.name.contains("stop_above") && !last.pass, "{last:?}");
    assert!(last.value > 1.0 && last.limit == 1.0, "{last:?}");
}

/// A limit the trajectory never reaches changes nothing.
#[test]
fn stop_above_beyond_the_trajectory_changes_nothing() {
    let mut cfg = ScenarioConfig::default_for(ScenarioKind::Pivoting);
    cfg.run.steps = 300;
    let free = run(&cfg, &mut Constant(vec![0.0; 4])).unwrap();
    cfg.run.stop_above = Some(1e6);
    let capped = run(&cfg, &mut Constant(vec![0.0; 4])).unwrap();
    assert_eq!(capped.stopped_at_step, None);
    assert_eq!(free.states, capped.states);
    assert_eq!(free.evaluation, capped.evaluation);
}

/// A limit that is not a positive number is rejected by name.
#[test]
fn a_bad_stop_above_is_a_typed_error() {
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let mut cfg = ScenarioConfig::default_for(ScenarioKind::Pivoting);
        cfg.run.stop_above = Some(bad);
        let err = run(&cfg, &mut Constant(vec![0.0; 4])).unwrap_err();
        assert!(err.to_string().contains("run.stop_above"), "{bad}: {err}");
    }
}
