//! Run outputs: the summary of `c3 simulate` (formats.md), the trajectory as CSV, the solve
//! records as JSON Lines, and plots of the states against their goals (PNG and SVG).

use std::io::Write;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use crate::config::{BoundTarget, ScenarioKind};
use crate::error::ScenarioError;
use crate::plot::{self, DrawResult, Figure};
use crate::runner::RunResult;
use crate::success::Check;

/// Median, 90th percentile and maximum of a sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Spread {
    /// Median.
    pub median: f64,
    /// 90th percentile (nearest rank).
    pub p90: f64,
    /// Maximum.
    pub max: f64,
    /// Mean.
    pub mean: f64,
    /// Number of values.
    pub count: usize,
}

impl Spread {
    /// The spread of `values` (`None` if empty or if any value is NaN).
    pub fn of(values: &[f64]) -> Option<Self> {
        if values.is_empty() || values.iter().any(|v| v.is_nan()) {
            return None;
        }
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let median = if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) };
        let rank = ((0.9 * n as f64).ceil() as usize).clamp(1, n);
        Some(Self {
            median,
            p90: v[rank - 1],
            max: v[n - 1],
            mean: v.iter().sum::<f64>() / n as f64,
            count: n,
        })
    }
}

/// Median and maximum of η.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EtaSpread {
    /// Median η.
    pub median: f64,
    /// Largest η.
    pub max: f64,
    /// Mean η.
    pub mean: f64,
}

/// Per-state error figures over the evaluation window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StateErrors {
    /// The state names, in order.
    pub names: Vec<String>,
    /// Mean of `x_i − x_i^d` (signed).
    pub mean: Vec<f64>,
    /// Mean of `|x_i − x_i^d|`.
    pub mean_abs: Vec<f64>,
    /// Max of `|x_i − x_i^d|`.
    pub max_abs: Vec<f64>,
    /// `x_i − x_i^d` at the end.
    #[serde(rename = "final")]
    pub final_: Vec<f64>,
}

/// The JSON summary printed by `c3 simulate` (the keys of formats.md plus run details).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Scenario name.
    pub scenario: String,
    /// Projection method.
    pub method: String,
    /// Whether the success criterion holds.
    pub success: bool,
    /// The state at the end of the run.
    pub final_state: Vec<f64>,
    /// `‖x_K − x^d‖₂`.
    pub goal_error: f64,
    /// Number of MPC solves.
    pub mpc_solves: usize,
    /// Time per MPC solve (s).
    pub solve_time_s: Option<Spread>,
    /// Time per single-knot projection (s).
    pub projection_time_s: Option<Spread>,
    /// Time per projection round over the horizon (s): the report's "time per iteration".
    pub projection_round_time_s: Option<Spread>,
    /// η over all projections that define it; `null` for methods without a bound.
    pub eta: Option<EtaSpread>,
    /// The checks of the success criterion.
    pub checks: Vec<Check>,
    /// Start of the evaluation window (s).
    pub window_start_s: f64,
    /// Per-state errors over the window.
    pub errors: StateErrors,
    /// Failed MPC solves (the fallback was applied).
    pub solver_failures: usize,
    /// Plant steps whose LCP failed (λ = 0 was applied).
    pub plant_failures: usize,
    /// Noise σ.
    pub noise_sigma: f64,
    /// Seed.
    pub seed: u64,
    /// Plant steps.
    pub steps: usize,
}

/// The summary of a run.
pub fn summarize(r: &RunResult) -> RunSummary {
    let solve_times: Vec<f64> = r.solves.iter().map(|s| s.stats.solve_time_s).collect();
    let proj: Vec<f64> =
        r.solves.iter().flat_map(|s| s.stats.projection_times_s.iter().copied()).collect();
    let rounds: Vec<f64> =
        r.solves.iter().flat_map(|s| s.stats.projection_round_times_s.iter().copied()).collect();
    let etas: Vec<f64> = r.solves.iter().flat_map(|s| s.stats.etas.iter().copied()).collect();
    let eta = Spread::of(&etas).map(|s| EtaSpread { median: s.median, max: s.max, mean: s.mean });
    let e = &r.evaluation;
    RunSummary {
        scenario: r.config.scenario.name().to_string(),
        method: r.method.clone(),
        success: e.success,
        final_state: r.states.last().cloned().unwrap_or_default(),
        goal_error: e.goal_error,
        mpc_solves: r.solves.len(),
        solve_time_s: Spread::of(&solve_times),
        projection_time_s: Spread::of(&proj),
        projection_round_time_s: Spread::of(&rounds),
        eta,
        checks: e.checks.clone(),
        window_start_s: e.window_start_s,
        errors: StateErrors {
            names: r.config.scenario.state_names().iter().map(|s| s.to_string()).collect(),
            mean: e.mean_error.clone(),
            mean_abs: e.mean_abs_error.clone(),
            max_abs: e.max_abs_error.clone(),
            final_: e.final_error.clone(),
        },
        solver_failures: r.solves.iter().filter(|s| s.failure.is_some()).count(),
        plant_failures: r.plant_failures.len(),
        noise_sigma: r.config.run.noise_sigma,
        seed: r.config.run.seed,
        steps: r.config.run.steps,
    }
}

fn out_err(path: &Path, e: impl std::fmt::Display) -> ScenarioError {
    ScenarioError::Output { path: path.display().to_string(), message: e.to_string() }
}

/// Writes the trajectory as CSV: `t`, the states, then the inputs and forces applied over
/// `[t, t + dt)` (empty in the last row).
pub fn write_trajectory_csv(r: &RunResult, path: &Path) -> Result<(), ScenarioError> {
    let kind = r.config.scenario;
    let file = std::fs::File::create(path).map_err(|e| out_err(path, e))?;
    let mut w = std::io::BufWriter::new(file);
    let mut header = vec!["t".to_string()];
    header.extend(kind.state_names().iter().map(|s| s.to_string()));
    header.extend(kind.input_names().iter().map(|s| format!("u_{s}")));
    header.extend(kind.force_names().iter().map(|s| format!("lambda_{s}")));
    writeln!(w, "{}", header.join(",")).map_err(|e| out_err(path, e))?;
    let n_tail = kind.input_names().len() + kind.force_names().len();
    for (k, (t, x)) in r.times.iter().zip(&r.states).enumerate() {
        let mut row = vec![format!("{t}")];
        row.extend(x.iter().map(|v| format!("{v}")));
        match (r.inputs.get(k), r.forces.get(k)) {
            (Some(u), Some(l)) => {
                row.extend(u.iter().map(|v| format!("{v}")));
                row.extend(l.iter().map(|v| format!("{v}")));
            }
            _ => row.extend(std::iter::repeat_n(String::new(), n_tail)),
        }
        writeln!(w, "{}", row.join(",")).map_err(|e| out_err(path, e))?;
    }
    w.flush().map_err(|e| out_err(path, e))
}

/// Writes one JSON object per MPC solve (timings, statistics, failure, applied input).
pub fn write_solve_records(r: &RunResult, path: &Path) -> Result<(), ScenarioError> {
    let file = std::fs::File::create(path).map_err(|e| out_err(path, e))?;
    let mut w = std::io::BufWriter::new(file);
    for s in &r.solves {
        let line = serde_json::to_string(s).map_err(|e| out_err(path, e))?;
        writeln!(w, "{line}").map_err(|e| out_err(path, e))?;
    }
    w.flush().map_err(|e| out_err(path, e))
}

/// Plots the scenario's position states against their goals (and, for finger gaiting, the
/// finger bounds) to `path`; the extension picks the format (`.png` or `.svg`).
pub fn plot_states(r: &RunResult, path: &Path) -> Result<(), ScenarioError> {
    let panels = r.config.scenario.plotted_states().len();
    plot::render(path, (1000, 260 * panels as u32), &StatesFigure(r))
        .map_err(|e| out_err(e.path(), e.reason()))
}

/// One panel per plotted state of a run.
struct StatesFigure<'a>(&'a RunResult);

impl Figure for StatesFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let r = self.0;
        root.fill(&WHITE)?;
        let kind = r.config.scenario;
        let idx = kind.plotted_states();
        let areas = root.split_evenly((idx.len(), 1));
        let t_end = r.times.last().copied().unwrap_or(1.0).max(1e-9);
        let title = format!(
            "{} — {} (seed {}, σ = {})",
            kind, r.method, r.config.run.seed, r.config.run.noise_sigma
        );
        for (panel, (&i, area)) in idx.iter().zip(&areas).enumerate() {
            let goal = r.config.mpc.goal[i];
            let series = plot::state_series(&r.times, &r.states, i);
            let bounds: Vec<(f64, f64)> = r
                .config
                .mpc
                .bounds
                .iter()
                .filter(|b| b.target == BoundTarget::State && b.index == i)
                .map(|b| (b.lower, b.upper))
                .collect();
            let mut lo = series.iter().map(|p| p.1).fold(goal, f64::min);
            let mut hi = series.iter().map(|p| p.1).fold(goal, f64::max);
            for &(l, u) in &bounds {
                lo = lo.min(l);
                hi = hi.max(u);
            }
            let name = kind.state_names()[i];
            let mut builder = ChartBuilder::on(area);
            builder.margin(8).x_label_area_size(32).y_label_area_size(60);
            if panel == 0 {
                builder.caption(&title, ("sans-serif", 20));
            }
            let mut chart = builder.build_cartesian_2d(0.0..t_end, plot::padded(lo, hi))?;
            chart
                .configure_mesh()
                .x_desc("t [s]")
                .y_desc(name)
                .label_style(("sans-serif", 13))
                .draw()?;
            plot::labelled_line(&mut chart, series, BLUE.stroke_width(2), name)?;
            plot::goal_line(&mut chart, t_end, goal, "goal")?;
            plot::bound_lines(&mut chart, t_end, bounds)?;
            plot::legend(&mut chart, 13, SeriesLabelPosition::UpperRight, 0.8)?;
        }
        Ok(())
    }
}

/// Writes `trajectory.csv`, `solves.jsonl`, `summary.json`, `states.png` and `states.svg`
/// into `dir` (created if missing); returns the paths written.
pub fn write_outputs(r: &RunResult, dir: &Path) -> Result<Vec<PathBuf>, ScenarioError> {
    std::fs::create_dir_all(dir).map_err(|e| out_err(dir, e))?;
    let csv = dir.join("trajectory.csv");
    write_trajectory_csv(r, &csv)?;
    let records = dir.join("solves.jsonl");
    write_solve_records(r, &records)?;
    let summary = dir.join("summary.json");
    let text = serde_json::to_string_pretty(&summarize(r)).map_err(|e| out_err(&summary, e))?;
    std::fs::write(&summary, text + "\n").map_err(|e| out_err(&summary, e))?;
    let png = dir.join("states.png");
    plot_states(r, &png)?;
    let svg = dir.join("states.svg");
    plot_states(r, &svg)?;
    Ok(vec![csv, records, summary, png, svg])
}

/// The scenario a summary belongs to, parsed back from its name.
pub fn summary_kind(s: &RunSummary) -> Option<ScenarioKind> {
    ScenarioKind::from_name(&s.scenario)
}
