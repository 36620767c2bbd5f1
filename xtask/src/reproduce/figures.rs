//! The figures, each as PNG and SVG: Figures 2–3 (time and η per iteration over the run,
//! per bounded method) and Figure 5 (finger gaiting: object height and finger positions
//! against time, per method).

use std::ops::Range;
use std::path::{Path, PathBuf};

use c3_scenarios::plot::{self, DrawResult, Figure, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::reproduce::aggregate::RunDigest;
use crate::reproduce::error::ReproduceError;
use crate::reproduce::reference::method_title;

/// η below this is drawn at this value on the log axis (η = 0 means a tight relaxation).
pub const ETA_FLOOR: f64 = 1e-16;

/// Draws `fig` into `stem.png` and `stem.svg`; returns both paths.
fn render(
    stem: &Path,
    size: (u32, u32),
    fig: &impl Figure,
) -> Result<Vec<PathBuf>, ReproduceError> {
    plot::render_png_svg(stem, size, fig).map_err(|e: PlotError| ReproduceError::Plot {
        path: e.path().to_path_buf(),
        message: e.reason(),
    })
}

/// Per iteration index: (mean, max) over the runs' finite values (NaN marks a round that
/// does not count: after divergence, or without a bound); NaN where no run has one.
fn across_runs(series: &[Vec<f64>]) -> Vec<(f64, f64)> {
    let n = series.iter().map(Vec::len).max().unwrap_or(0);
    (0..n)
        .map(|i| {
            let vals: Vec<f64> =
                series.iter().filter_map(|s| s.get(i).copied()).filter(|v| v.is_finite()).collect();
            if vals.is_empty() {
                return (f64::NAN, f64::NAN);
            }
            let mean = vals.iter().sum::<f64>() / vals.len() as f64;
            (mean, vals.iter().copied().fold(f64::NEG_INFINITY, f64::max))
        })
        .collect()
}

/// The finite points of `series` (index, value picked by `pick`).
fn points(series: &[(f64, f64)], pick: impl Fn(&(f64, f64)) -> f64) -> Vec<(f64, f64)> {
    series
        .iter()
        .enumerate()
        .map(|(i, p)| (i as f64, pick(p)))
        .filter(|(_, v)| v.is_finite())
        .collect()
}

/// The data of one iteration figure.
struct IterationData {
    title: String,
    time: Vec<(f64, f64)>,
    eta: Option<Vec<(f64, f64)>>,
}

/// One log-scale panel of a per-iteration (mean, max) over the runs: the max faint, the
/// mean bold, each finite value drawn at `drawn(v)`.
struct MeanMaxPanel<'d> {
    caption: Option<&'d str>,
    /// The x axis ends here (the figure's iteration count), shared by both panels.
    n: f64,
    y_range: Range<f64>,
    y_desc: &'d str,
    color: RGBColor,
    values: &'d [(f64, f64)],
    mean_label: String,
}

impl MeanMaxPanel<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        drawn: impl Fn(f64) -> f64,
    ) -> DrawResult<DB> {
        let mut builder = ChartBuilder::on(area);
        builder.margin(10).x_label_area_size(36).y_label_area_size(80);
        if let Some(c) = self.caption {
            builder.caption(c, ("sans-serif", 20));
        }
        let mut chart =
            builder.build_cartesian_2d(0.0..self.n, self.y_range.clone().log_scale())?;
        chart
            .configure_mesh()
            .x_desc("iteration (ADMM projection round over the horizon)")
            .y_desc(self.y_desc)
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .label_style(("sans-serif", 13))
            .draw()?;
        let line = |pick: fn(&(f64, f64)) -> f64| {
            points(self.values, pick).into_iter().map(|(i, v)| (i, drawn(v))).collect::<Vec<_>>()
        };
        let max_style = self.color.mix(0.35).stroke_width(1);
        plot::labelled_line(&mut chart, line(|p| p.1), max_style, "max over runs")?;
        let mean_style = self.color.stroke_width(2);
        plot::labelled_line(&mut chart, line(|p| p.0), mean_style, self.mean_label.clone())?;
        plot::legend(&mut chart, 13, SeriesLabelPosition::UpperRight, 0.8)
    }
}

impl Figure for IterationData {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let d = self;
        root.fill(&WHITE)?;
        let panels = if d.eta.is_some() { 2 } else { 1 };
        let areas = root.split_evenly((panels, 1));
        let n = d.time.len().max(1) as f64;
        // Log axis: B&B rounds that branch deeply are 10–100× slower than the typical one.
        let positive = |v: f64| if v.is_finite() && v > 0.0 { v } else { 1e-9 };
        let finite_pos = |v: &f64| v.is_finite() && *v > 0.0;
        let t_hi = d.time.iter().map(|p| p.1).filter(finite_pos).fold(1e-9, f64::max) * 2.0;
        let t_lo = d.time.iter().map(|p| p.0).filter(finite_pos).fold(t_hi / 4.0, f64::min) / 2.0;
        MeanMaxPanel {
            caption: Some(&d.title),
            n,
            y_range: t_lo..t_hi,
            y_desc: "time per iteration [s]",
            color: BLUE,
            values: &d.time,
            mean_label: "mean over runs".into(),
        }
        .draw(&areas[0], positive)?;
        if let Some(eta) = &d.eta {
            let clamp = |v: f64| if v.is_finite() { v.max(ETA_FLOOR) } else { ETA_FLOOR };
            let hi = eta
                .iter()
                .map(|p| p.1)
                .filter(|v| v.is_finite())
                .map(clamp)
                .fold(ETA_FLOOR * 10.0, f64::max)
                * 10.0;
            // Down to the smallest η drawn (at most 6 decades below the top), not always 1e-16.
            let lo = eta
                .iter()
                .map(|p| p.0)
                .filter(|v| v.is_finite())
                .map(clamp)
                .fold(hi / 1e6, f64::min)
                .max(ETA_FLOOR);
            MeanMaxPanel {
                caption: None,
                n,
                y_range: lo..hi,
                y_desc: "suboptimality η (mean over knots)",
                color: RED,
                values: eta,
                mean_label: format!(
                    "mean over runs (η < {ETA_FLOOR:.0e} drawn at {ETA_FLOOR:.0e})"
                ),
            }
            .draw(&areas[1], clamp)?;
        }
        Ok(())
    }
}

/// Figure 2/3 for one method at one σ: time and η per iteration, mean and max over the
/// runs. Writes `stem.png` and `stem.svg`.
pub fn iteration_figure(
    stem: &Path,
    method: &str,
    sigma: f64,
    runs: &[&RunDigest],
) -> Result<Vec<PathBuf>, ReproduceError> {
    let mask =
        |r: &RunDigest, i: usize, v: Option<f64>| v.filter(|_| r.counted(i)).unwrap_or(f64::NAN);
    let times: Vec<Vec<f64>> = runs
        .iter()
        .map(|r| r.iter_time_s.iter().enumerate().map(|(i, t)| mask(r, i, Some(*t))).collect())
        .collect();
    let has_eta = runs.iter().any(|r| r.bounds.with_bound > 0);
    let eta = has_eta.then(|| {
        let etas: Vec<Vec<f64>> = runs
            .iter()
            .map(|r| r.iter_eta.iter().enumerate().map(|(i, e)| mask(r, i, *e)).collect())
            .collect();
        across_runs(&etas)
    });
    let diverged = runs.iter().filter(|r| r.diverged_at_step.is_some()).count();
    let title = match method_title(method) {
        "" => format!("{method}: pivoting, σ = {sigma}, {} runs", runs.len()),
        t => format!("{t} ({method}): pivoting, σ = {sigma}, {} runs", runs.len()),
    };
    let title = if diverged > 0 {
        format!("{title} ({diverged} diverged; rounds after divergence not drawn)")
    } else {
        title
    };
    let data = IterationData { title, time: across_runs(&times), eta };
    let height = if data.eta.is_some() { 760 } else { 400 };
    render(stem, (1100, height), &data)
}

/// One finger-gaiting panel.
struct FingerPanel {
    method: String,
    success: bool,
    times: Vec<f64>,
    states: Vec<Vec<f64>>,
    goal: f64,
    bounds: Vec<(usize, f64, f64)>,
}

const FG_SERIES: [(usize, &str, RGBColor); 3] = [
    (0, "object height x_o", BLUE),
    (2, "finger 1 g¹ = p1", GREEN),
    (4, "finger 2 g² = p2", MAGENTA),
];

struct FingerPanels(Vec<FingerPanel>);

impl Figure for FingerPanels {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let panels = &self.0;
        root.fill(&WHITE)?;
        let areas = root.split_evenly((panels.len().max(1), 1));
        for (p, area) in panels.iter().zip(&areas) {
            let t_end = p.times.last().copied().unwrap_or(1.0).max(1e-9);
            let series: Vec<_> = FG_SERIES
                .iter()
                .map(|&(i, name, color)| (name, color, plot::state_series(&p.times, &p.states, i)))
                .collect();
            let mut lo = p.goal;
            let mut hi = p.goal;
            for &(_, v) in series.iter().flat_map(|s| &s.2) {
                lo = lo.min(v);
                hi = hi.max(v);
            }
            for &(_, l, u) in &p.bounds {
                lo = lo.min(l);
                hi = hi.max(u);
            }
            let title = format!(
                "{} — {}",
                match method_title(&p.method) {
                    "" => p.method.clone(),
                    t => format!("{t} ({})", p.method),
                },
                if p.success { "lifts the object (success)" } else { "does not succeed" }
            );
            let mut chart = ChartBuilder::on(area)
                .margin(8)
                .caption(title, ("sans-serif", 17))
                .x_label_area_size(32)
                .y_label_area_size(50)
                .build_cartesian_2d(0.0..t_end, plot::padded(lo, hi))?;
            chart
                .configure_mesh()
                .x_desc("t [s]")
                .y_desc("position")
                .label_style(("sans-serif", 12))
                .draw()?;
            for (name, color, pts) in series {
                plot::labelled_line(&mut chart, pts, color.stroke_width(2), name)?;
            }
            plot::goal_line(&mut chart, t_end, p.goal, "goal height")?;
            plot::bound_lines(&mut chart, t_end, p.bounds.iter().map(|&(_, l, u)| (l, u)))?;
            plot::legend(&mut chart, 12, SeriesLabelPosition::LowerRight, 0.85)?;
        }
        Ok(())
    }
}

/// Figure 5: one panel per finger-gaiting run (the first seed of each method), object
/// height and finger positions against time, with the goal and the finger limits.
pub fn finger_figure(stem: &Path, runs: &[&RunDigest]) -> Result<Vec<PathBuf>, ReproduceError> {
    let panels: Vec<FingerPanel> = runs
        .iter()
        .map(|r| {
            let t = &r.record.trajectory;
            FingerPanel {
                method: r.record.job.method.clone(),
                success: r.record.success,
                times: t.times.clone(),
                states: t.states.clone(),
                goal: t.goal.first().copied().unwrap_or(0.0),
                bounds: t.state_bounds.clone(),
            }
        })
        .collect();
    let height = 300 * panels.len().max(1) as u32;
    render(stem, (1000, height), &FingerPanels(panels))
}
