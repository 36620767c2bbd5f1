//! The real simulator: each job is a closed loop of `c3-scenarios` (plant at the fine step,
//! seeded noise, re-planning) whose controller is C3 from `c3-admm` with the job's
//! projection method, recording every projection of every ADMM iteration.
//!
//! The controller is `c3-scenarios`' own [`c3_scenarios::C3Planner`] (same
//! [`c3_scenarios::c3_options`], costs, bounds and Q switch), observed through
//! [`C3Planner::plan_observed`] to keep each solve's full [`C3Solution`] statistics, which
//! the scenario runner's summary does not carry: f* and ρ̂ per knot, not only η. The test
//! `recording_planner_applies_the_scenario_planners_inputs` checks that observing changes
//! none of the applied inputs.

use std::time::Instant;

use c3_admm::{C3Solution, ProjectionMethod, ProjectionStatus};
use c3_scenarios::config::{BoundTarget, ModelParams};
use c3_scenarios::{
    C3Planner, PivotingParams, PlanOutcome, PlanRequest, Planner, RunResult, ScenarioConfig,
    ScenarioKind, c3_options, parse_method,
};

use crate::reproduce::aggregate::DIVERGED;
use crate::reproduce::config::{Friction, Job, Scenario};
use crate::reproduce::error::ReproduceError;
use crate::reproduce::records::{
    CheckRecord, FORMAT_VERSION, IterationRecord, Outcome, ProjectionRecord, RunRecord, Trajectory,
};
use crate::reproduce::run::{RunOutput, Simulator};

/// Plant steps between trajectory samples in `run.json` (10 ms at the 1 ms plant step).
pub const TRAJECTORY_STRIDE: usize = 10;

/// Closed-loop runs of the workspace's scenarios with C3.
#[derive(Debug, Clone, Copy, Default)]
pub struct C3Simulator;

impl C3Simulator {
    /// The simulator.
    pub fn new() -> Self {
        Self
    }
}

/// The scenario configuration of a job: the scenario's reference defaults with the job's
/// noise, seed, length and (pivoting) ground friction.
pub fn scenario_config(job: &Job) -> ScenarioConfig {
    let kind = match job.scenario {
        Scenario::Pivoting => ScenarioKind::Pivoting,
        Scenario::FingerGaiting => ScenarioKind::FingerGaiting,
    };
    let mut config = ScenarioConfig::default_for(kind);
    if let (ModelParams::Pivoting(p), Friction::ReferenceCode) = (&mut config.model, job.friction) {
        *p = PivotingParams::reference_code();
    }
    config.run.steps = job.steps;
    config.run.noise_sigma = job.sigma;
    config.run.seed = job.seed;
    config.run.stop_above = (!job.run_diverged).then_some(DIVERGED);
    config
}

impl Simulator for C3Simulator {
    fn methods(&self) -> Vec<String> {
        ProjectionMethod::ALL.iter().map(|m| m.name().to_string()).collect()
    }

    fn fingerprint(&self, job: &Job) -> String {
        let config = scenario_config(job);
        let options = parse_method(&job.method).ok().map(|m| c3_options(&config, m));
        serde_json::to_string(&(&config, &options)).unwrap_or_default()
    }

    fn simulate(
        &self,
        job: &Job,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<RunOutput, ReproduceError> {
        let setup = |e: &dyn std::fmt::Display| ReproduceError::Setup {
            job: job.id(),
            message: e.to_string(),
        };
        let config = scenario_config(job);
        let method = parse_method(&job.method).map_err(|e| setup(&e))?;
        let start = Instant::now();
        let mut planner =
            RecordingPlanner::new(&config, method, progress).map_err(|e| setup(&e))?;
        let result = c3_scenarios::run(&config, &mut planner).map_err(|e| setup(&e))?;
        let wall_time_s = start.elapsed().as_secs_f64();
        progress(job.steps);
        let iterations = planner.iterations;
        let mut record = run_record(job, &config, &result, &iterations, wall_time_s);
        record.fingerprint = self.fingerprint(job);
        Ok(RunOutput { record, iterations })
    }
}

fn run_record(
    job: &Job,
    config: &ScenarioConfig,
    r: &RunResult,
    iterations: &[IterationRecord],
    wall_time_s: f64,
) -> RunRecord {
    let e = &r.evaluation;
    let n = r.states.len();
    let keep = |k: usize| k.is_multiple_of(TRAJECTORY_STRIDE) || k + 1 == n;
    let state_bounds = config
        .mpc
        .bounds
        .iter()
        .filter(|b| b.target == BoundTarget::State)
        .map(|b| (b.index, b.lower, b.upper))
        .collect();
    RunRecord {
        format: FORMAT_VERSION,
        job: job.clone(),
        fingerprint: String::new(),
        success: e.success,
        checks: e
            .checks
            .iter()
            .map(|c| CheckRecord {
                name: c.name.clone(),
                value: c.value,
                limit: c.limit,
                pass: c.pass,
            })
            .collect(),
        goal_error: e.goal_error,
        mean_abs_error: e.mean_abs_error.clone(),
        mean_error: e.mean_error.clone(),
        max_abs_error: e.max_abs_error.clone(),
        mpc_solves: r.solves.len(),
        iterations: iterations.len(),
        solver_failures: r.solves.iter().filter(|s| s.failure.is_some()).count(),
        projection_failures: iterations
            .iter()
            .flat_map(|it| &it.projections)
            .filter(|p| matches!(p.outcome, Outcome::Failed | Outcome::Infeasible))
            .count(),
        plant_failures: r.plant_failures.len(),
        wall_time_s,
        trajectory: Trajectory {
            stride: TRAJECTORY_STRIDE,
            names: config.scenario.state_names().iter().map(|s| s.to_string()).collect(),
            goal: config.mpc.goal.clone(),
            state_bounds,
            times: r.times.iter().enumerate().filter(|(k, _)| keep(*k)).map(|(_, t)| *t).collect(),
            states: r
                .states
                .iter()
                .enumerate()
                .filter(|(k, _)| keep(*k))
                .map(|(_, x)| x.clone())
                .collect(),
        },
    }
}

fn outcome(s: ProjectionStatus) -> Outcome {
    match s {
        ProjectionStatus::Optimal => Outcome::Optimal,
        ProjectionStatus::Feasible => Outcome::Feasible,
        ProjectionStatus::Infeasible => Outcome::Infeasible,
        ProjectionStatus::Failed => Outcome::Failed,
    }
}

/// C3 as the closed loop's controller, keeping an [`IterationRecord`] per ADMM iteration.
///
/// A [`C3Planner`] with an observer: every solve goes through
/// [`C3Planner::plan_observed`], so the recorded run applies the same inputs as a plain
/// `C3Planner` run (δ resets included) while keeping f*, ρ̂, status and rank per knot.
pub struct RecordingPlanner<'a> {
    inner: C3Planner,
    progress: &'a (dyn Fn(usize) + Sync),
    solves: usize,
    /// The records so far.
    pub iterations: Vec<IterationRecord>,
}

impl std::fmt::Debug for RecordingPlanner<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RecordingPlanner")
            .field("method", &self.inner.method())
            .field("iterations", &self.iterations.len())
            .finish_non_exhaustive()
    }
}

impl<'a> RecordingPlanner<'a> {
    /// C3 with `method` on `config`, first linearized at `config.x0`.
    pub fn new(
        config: &ScenarioConfig,
        method: ProjectionMethod,
        progress: &'a (dyn Fn(usize) + Sync),
    ) -> Result<Self, String> {
        let inner = C3Planner::new(config, method).map_err(|e| e.to_string())?;
        Ok(Self { inner, progress, solves: 0, iterations: Vec::new() })
    }
}

/// Appends one [`IterationRecord`] per ADMM iteration of `sol`, the `solve`-th MPC solve at
/// plant step `step`.
fn record(iterations: &mut Vec<IterationRecord>, sol: &C3Solution, solve: usize, step: usize) {
    for (i, stats) in sol.projection_stats.iter().enumerate() {
        let time_s = sol.timings.projection_step_s.get(i).copied().unwrap_or(f64::NAN);
        iterations.push(IterationRecord {
            iteration: iterations.len(),
            solve,
            admm_iter: i,
            step,
            time_s,
            projections: stats
                .iter()
                .enumerate()
                .map(|(k, s)| ProjectionRecord {
                    knot: k,
                    outcome: outcome(s.status),
                    objective: s.objective,
                    lower_bound: s.lower_bound,
                    time_s: s.time_s,
                    nodes: s.nodes,
                    rank: s.rank,
                })
                .collect(),
        });
    }
}

impl Planner for RecordingPlanner<'_> {
    fn name(&self) -> String {
        self.inner.name()
    }

    // The runner zeroes δ on the scenario's cadence (pivoting: every 150 plant steps, as the
    // ICRA loop); without forwarding it the recorded run would diverge from `C3Planner`'s.
    fn reset_delta(&mut self) {
        self.inner.reset_delta();
    }

    fn plan(&mut self, req: &PlanRequest<'_>) -> PlanOutcome {
        (self.progress)(req.step);
        let (iterations, solve) = (&mut self.iterations, self.solves);
        let outcome = self.inner.plan_observed(req, |sol| record(iterations, sol, solve, req.step));
        self.solves += 1;
        outcome
    }
}
