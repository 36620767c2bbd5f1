//! The closed loop: a plant simulated by the scenario's LCS at the fine step (λ from Lemke),
//! an MPC controller re-planning every `replan_every` plant steps on a fresh linearization,
//! process noise from a seeded RNG, input clipping, and a record of every solve.
//!
//! The controller is anything implementing [`Planner`]; [`crate::C3Planner`] is C3 itself.
//! A failed solve or a failed plant LCP never aborts the run: it is recorded and the
//! documented fallback is applied ([`Fallback`] for the controller, `λ = 0` for the plant).

use lcs_model::{ContactModel, Lcs, LemkeOptions, LemkeStatus, solve_lemke};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::config::{Fallback, ScenarioConfig};
use crate::error::ScenarioError;
use crate::model::ScenarioModel;
use crate::success::{Evaluation, evaluate};

/// What the controller is asked at a re-plan.
#[derive(Debug, Clone, Copy)]
pub struct PlanRequest<'a> {
    /// The measured state.
    pub x: &'a [f64],
    /// The MPC model linearized at `x` (and the previous input).
    pub lcs: &'a Lcs,
    /// Run time (s).
    pub time_s: f64,
    /// Plant step index.
    pub step: usize,
}

/// Timings and projection statistics of one MPC solve.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SolveStats {
    /// Wall time of the whole MPC solve (s).
    pub solve_time_s: f64,
    /// Total time in QP steps (s).
    pub qp_time_s: f64,
    /// Time of every projection round (one ADMM iteration's projections over all knots), s.
    pub projection_round_times_s: Vec<f64>,
    /// Time of every single-knot projection, s.
    pub projection_times_s: Vec<f64>,
    /// η of every projection whose method defines it (SDP relaxations).
    pub etas: Vec<f64>,
    /// Branch-and-bound nodes of every projection whose method counts them.
    pub nodes: Vec<usize>,
    /// QP steps that failed inside the solve (the controller applied its own fallback).
    pub qp_failures: usize,
    /// Projections that returned no complementary point inside the solve.
    pub projection_failures: usize,
}

/// A successful plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The input to apply (before the scenario's clipping).
    pub u: Vec<f64>,
    /// The planned states `x_0 … x_N` (empty if the controller has no plan to report).
    pub states: Vec<Vec<f64>>,
    /// Timings and statistics.
    pub stats: SolveStats,
}

/// The outcome of a re-plan.
#[derive(Debug, Clone, PartialEq)]
pub enum PlanOutcome {
    /// A plan to apply.
    Planned(Plan),
    /// The solve failed; the run applies its fallback.
    Failed {
        /// Why.
        reason: String,
        /// Whatever timings were gathered.
        stats: SolveStats,
    },
}

/// A model-predictive controller that the closed loop can call.
pub trait Planner {
    /// The method's name (the `--method` of the command line).
    fn name(&self) -> String;

    /// Plans from `req.x`. Must not panic on a numerical failure: return
    /// [`PlanOutcome::Failed`].
    fn plan(&mut self, req: &PlanRequest<'_>) -> PlanOutcome;

    /// Drops whatever the controller carries between plans (C3's δ), at the plant steps
    /// set by `run.delta_reset_every`. The default does nothing.
    fn reset_delta(&mut self) {}
}

/// The record of one MPC solve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolveRecord {
    /// Plant step at which it was solved.
    pub step: usize,
    /// Run time (s).
    pub time_s: f64,
    /// `None` if it succeeded, else the reason it failed.
    pub failure: Option<String>,
    /// The input applied after clipping (the fallback's, on failure).
    pub applied_u: Vec<f64>,
    /// The largest violation of the scenario's state bounds by the planned states
    /// `x_1 … x_{N−1}` (0 if the plan respects them, or if there is no plan).
    pub planned_bound_violation: f64,
    /// Timings and statistics.
    pub stats: SolveStats,
}

/// A plant step whose contact LCP Lemke could not solve (λ = 0 was applied).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantFailure {
    /// The plant step.
    pub step: usize,
    /// Lemke's status or the error.
    pub reason: String,
}

/// The complete record of a closed-loop run.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// The configuration that was run.
    pub config: ScenarioConfig,
    /// The controller's name.
    pub method: String,
    /// `t_0 … t_K` (K + 1 samples).
    pub times: Vec<f64>,
    /// `x_0 … x_K`.
    pub states: Vec<Vec<f64>>,
    /// The plant step after which the run stopped because the state left
    /// ±`run.stop_above` (`None`: every step was simulated).
    pub stopped_at_step: Option<usize>,
    /// `u_0 … u_{K−1}` as applied.
    pub inputs: Vec<Vec<f64>>,
    /// `λ_0 … λ_{K−1}` of the plant.
    pub forces: Vec<Vec<f64>>,
    /// One record per MPC solve.
    pub solves: Vec<SolveRecord>,
    /// Plant steps whose LCP failed.
    pub plant_failures: Vec<PlantFailure>,
    /// The success evaluation.
    pub evaluation: Evaluation,
}

/// Runs the closed loop of `config` with `planner`.
///
/// Errors only for an invalid configuration; solver failures are recorded in the result.
pub fn run(config: &ScenarioConfig, planner: &mut dyn Planner) -> Result<RunResult, ScenarioError> {
    config.validate()?;
    let mpc_model = ScenarioModel::new(config, config.mpc.dt)?;
    let plant_model = ScenarioModel::new(config, config.run.plant_dt)?;
    let run = &config.run;
    let dims = config.dims();
    let noise =
        Normal::new(0.0, run.noise_sigma * run.plant_dt).map_err(|_| ScenarioError::Parameter {
            name: "run.noise_sigma",
            value: run.noise_sigma,
            why: "σ·dt must be a finite standard deviation",
        })?;
    let mut rng = StdRng::seed_from_u64(run.seed);
    let lemke = LemkeOptions::default();

    let mut x = config.x0.clone();
    let mut u = vec![0.0; dims.n_u];
    let mut times = Vec::with_capacity(run.steps + 1);
    let mut states = Vec::with_capacity(run.steps + 1);
    let mut inputs = Vec::with_capacity(run.steps);
    let mut forces = Vec::with_capacity(run.steps);
    let mut solves = Vec::new();
    let mut plant_failures = Vec::new();
    times.push(0.0);
    states.push(x.clone());
    // A constant plant LCS is built once; the pivoting plant is re-linearized every step.
    let constant_plant =
        if plant_model.is_constant() { Some(plant_model.linearize(&x, &u)?) } else { None };
    let mut stopped_at_step = None;

    for step in 0..run.steps {
        let t = step as f64 * run.plant_dt;
        // Checked at every plant step, as the ICRA loop does, so it need not fall on a re-plan.
        if run.delta_reset_every > 0 && step % run.delta_reset_every == 0 {
            planner.reset_delta();
        }
        if step % run.replan_every == 0 {
            solves.push(replan(config, &mpc_model, planner, &x, &mut u, t, step));
        }
        let local;
        let plant = match &constant_plant {
            Some(l) => l,
            None => {
                local = plant_model.linearize(&x, &u)?;
                &local
            }
        };
        let lambda = match plant_lambda(plant, &x, &u, run, &lemke) {
            Ok(l) => l,
            Err(reason) => {
                plant_failures.push(PlantFailure { step, reason });
                vec![0.0; dims.n_lambda]
            }
        };
        let mut x_next = plant.next_state(&x, &u, &lambda)?;
        if run.noise_sigma > 0.0 {
            for xi in &mut x_next {
                *xi += noise.sample(&mut rng);
            }
        }
        inputs.push(u.clone());
        forces.push(lambda);
        x = x_next;
        times.push((step + 1) as f64 * run.plant_dt);
        states.push(x.clone());
        if let Some(limit) = run.stop_above
            && x.iter().any(|v| !v.is_finite() || v.abs() > limit)
        {
            stopped_at_step = Some(step + 1);
            break;
        }
    }
    let evaluation = evaluate(config, &times, &states, &solves, stopped_at_step.is_some());
    Ok(RunResult {
        config: config.clone(),
        method: planner.name(),
        times,
        states,
        stopped_at_step,
        inputs,
        forces,
        solves,
        plant_failures,
        evaluation,
    })
}

#[allow(clippy::too_many_arguments)]
fn replan(
    config: &ScenarioConfig,
    mpc_model: &ScenarioModel,
    planner: &mut dyn Planner,
    x: &[f64],
    u: &mut [f64],
    t: f64,
    step: usize,
) -> SolveRecord {
    let outcome = match mpc_model.linearize(x, u) {
        Ok(lcs) => planner.plan(&PlanRequest { x, lcs: &lcs, time_s: t, step }),
        Err(e) => PlanOutcome::Failed {
            reason: format!("linearization: {e}"),
            stats: SolveStats::default(),
        },
    };
    let (failure, stats, violation) = match outcome {
        PlanOutcome::Planned(plan) => {
            let violation = bound_violation(config, &plan.states);
            if plan.u.len() == u.len() && plan.u.iter().all(|v| v.is_finite()) {
                u.copy_from_slice(&plan.u);
                (None, plan.stats, violation)
            } else {
                apply_fallback(config.run.fallback, u);
                (
                    Some("the plan's input is not finite or has the wrong length".into()),
                    plan.stats,
                    violation,
                )
            }
        }
        PlanOutcome::Failed { reason, stats } => {
            apply_fallback(config.run.fallback, u);
            (Some(reason), stats, 0.0)
        }
    };
    for c in &config.run.input_clip {
        u[c.index] = u[c.index].clamp(c.lower, c.upper);
    }
    SolveRecord {
        step,
        time_s: t,
        failure,
        applied_u: u.to_vec(),
        planned_bound_violation: violation,
        stats,
    }
}

fn apply_fallback(fallback: Fallback, u: &mut [f64]) {
    match fallback {
        Fallback::HoldPrevious => {}
        Fallback::Zero => u.iter_mut().for_each(|v| *v = 0.0),
    }
}

/// The largest amount by which the planned `x_1 … x_{N−1}` leave the state bounds.
fn bound_violation(config: &ScenarioConfig, planned: &[Vec<f64>]) -> f64 {
    let mut worst = 0.0f64;
    let n = planned.len();
    for xk in planned.iter().take(n.saturating_sub(1)).skip(1) {
        for b in &config.mpc.bounds {
            if b.target == crate::config::BoundTarget::State
                && let Some(&v) = xk.get(b.index)
            {
                worst = worst.max(b.lower - v).max(v - b.upper);
            }
        }
    }
    worst
}

/// λ of the plant: Lemke on `LCP(F + εI, E x + H u + c + offset)`.
fn plant_lambda(
    plant: &Lcs,
    x: &[f64],
    u: &[f64],
    run: &crate::config::RunSettings,
    opts: &LemkeOptions,
) -> Result<Vec<f64>, String> {
    let lcp = plant.contact_lcp(x, u).map_err(|e| e.to_string())?;
    let mut q = lcp.q().to_vec();
    for &(row, v) in &run.plant_q_offset {
        q[row] += v;
    }
    let mut m = lcp.m().clone();
    for i in 0..q.len() {
        m[(i, i)] += run.plant_f_regularization;
    }
    let lcp = lcs_model::Lcp::new(m, q).map_err(|e| e.to_string())?;
    let sol = solve_lemke(&lcp, opts).map_err(|e| e.to_string())?;
    if sol.status == LemkeStatus::Solved {
        Ok(sol.z)
    } else {
        Err(format!("Lemke: {}", sol.status))
    }
}
