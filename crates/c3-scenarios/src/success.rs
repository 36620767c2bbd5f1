//! Success criteria of the scenarios (issue 7) and the per-state error figures reported
//! beside them.

use serde::{Deserialize, Serialize};

use crate::config::{ScenarioConfig, SuccessCriterion};
use crate::runner::SolveRecord;

/// One condition of a success criterion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// What is measured, e.g. `"mean |theta - goal|"`.
    pub name: String,
    /// The measured value (NaN if the state diverged).
    pub value: f64,
    /// The limit it must not exceed.
    pub limit: f64,
    /// `value ≤ limit` (false for NaN).
    pub pass: bool,
}

/// The evaluation of a run against its scenario's criterion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// All checks passed.
    pub success: bool,
    /// The checks of the criterion.
    pub checks: Vec<Check>,
    /// Start of the evaluation window (s); the window ends at the end of the run.
    pub window_start_s: f64,
    /// Per state: mean of `x_i − x_i^d` over the window (signed).
    pub mean_error: Vec<f64>,
    /// Per state: mean of `|x_i − x_i^d|` over the window.
    pub mean_abs_error: Vec<f64>,
    /// Per state: max of `|x_i − x_i^d|` over the window.
    pub max_abs_error: Vec<f64>,
    /// Per state: `x_i − x_i^d` at the end of the run.
    pub final_error: Vec<f64>,
    /// `‖x_K − x^d‖₂` at the end of the run.
    pub goal_error: f64,
}

/// The maximum, NaN if any value is NaN (`f64::max` would hide a diverged state).
fn nan_max(values: impl Iterator<Item = f64>) -> f64 {
    values.fold(0.0, |m: f64, e: f64| if e.is_nan() || m.is_nan() { f64::NAN } else { m.max(e) })
}

fn check(name: impl Into<String>, value: f64, limit: f64) -> Check {
    Check { name: name.into(), value, limit, pass: value <= limit }
}

/// Evaluates a run's samples `(times, states)` and its solve records; `stopped` says that the
/// run was cut short at `run.stop_above`, which fails it.
pub(crate) fn evaluate(
    config: &ScenarioConfig,
    times: &[f64],
    states: &[Vec<f64>],
    solves: &[SolveRecord],
    stopped: bool,
) -> Evaluation {
    let goal = &config.mpc.goal;
    let t_end = times.last().copied().unwrap_or(0.0);
    // Half a plant step of slack so that "the last 1 s" of a 7000-step run is 1001 samples
    // regardless of round-off in k·dt.
    let eps = 0.5 * config.run.plant_dt;
    let window_start = match config.success {
        SuccessCriterion::Pivoting { window_s, .. } => (t_end - window_s).max(0.0),
        SuccessCriterion::FingerGaiting { .. } => t_end,
        SuccessCriterion::Cartpole { after_s, .. } => after_s,
    };
    let window: Vec<&Vec<f64>> = times
        .iter()
        .zip(states)
        .filter(|(t, _)| **t >= window_start - eps)
        .map(|(_, x)| x)
        .collect();
    let n = goal.len();
    let mut mean_error = vec![f64::NAN; n];
    let mut mean_abs_error = vec![f64::NAN; n];
    let mut max_abs_error = vec![f64::NAN; n];
    if !window.is_empty() {
        let count = window.len() as f64;
        for i in 0..n {
            let errs = window.iter().map(|x| x[i] - goal[i]);
            mean_error[i] = errs.clone().sum::<f64>() / count;
            mean_abs_error[i] = errs.clone().map(f64::abs).sum::<f64>() / count;
            // f64::max ignores NaN; a diverged state must show as NaN, not as a small error.
            max_abs_error[i] = nan_max(errs.map(f64::abs));
        }
    }
    let final_error: Vec<f64> = states
        .last()
        .map(|x| x.iter().zip(goal).map(|(a, b)| a - b).collect())
        .unwrap_or_else(|| vec![f64::NAN; n]);
    let goal_error = final_error.iter().map(|e| e * e).sum::<f64>().sqrt();

    let checks = match config.success {
        SuccessCriterion::Pivoting { angle_tol, finger_tol, height_band, .. } => vec![
            check("mean |theta - goal|", mean_abs_error[4], angle_tol),
            check("mean |p1 - goal|", mean_abs_error[6], finger_tol),
            check("mean |p2 - goal|", mean_abs_error[8], finger_tol),
            check("max |y - goal|", max_abs_error[2], height_band),
        ],
        SuccessCriterion::FingerGaiting { height_tol, limit_tol } => {
            let worst = solves.iter().map(|s| s.planned_bound_violation).fold(0.0, f64::max);
            vec![
                check("final |x_o - goal|", final_error[0].abs(), height_tol),
                check("max planned finger-bound violation", worst, limit_tol),
            ]
        }
        SuccessCriterion::Cartpole { tol, .. } => {
            let worst =
                if window.is_empty() { f64::NAN } else { nan_max(max_abs_error.iter().copied()) };
            vec![check("max |x_i - goal| after the settling time", worst, tol)]
        }
    };
    let mut checks = checks;
    if stopped {
        let limit = config.run.stop_above.unwrap_or(f64::NAN);
        let worst = states.last().map_or(f64::NAN, |x| nan_max(x.iter().map(|v| v.abs())));
        // Always failed: the run stopped because `worst` left the limit (or is NaN).
        checks.push(Check {
            name: "state within ±stop_above (the run stopped)".into(),
            value: worst,
            limit,
            pass: false,
        });
    }
    Evaluation {
        success: checks.iter().all(|c| c.pass),
        checks,
        window_start_s: window_start,
        mean_error,
        mean_abs_error,
        max_abs_error,
        final_error,
        goal_error,
    }
}
