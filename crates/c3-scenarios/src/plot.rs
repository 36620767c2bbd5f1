//! Small plotting helpers shared by this crate's state plots and the `reproduce` harness's
//! figures: the bundled font, rendering one drawing to PNG and SVG, and the chart pieces
//! every time-series panel repeats (labelled lines, a dashed goal line, dashed bounds, the
//! legend box).
//!
//! A figure is anything implementing [`Figure`]; [`render`] picks the backend from the file
//! extension and [`render_png_svg`] writes both formats from one stem.
//!
//! ```
//! use c3_scenarios::plot::{self, DrawResult, Figure, LinearChart};
//! use plotters::coord::Shift;
//! use plotters::prelude::*;
//!
//! struct Ramp;
//!
//! impl Figure for Ramp {
//!     fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
//!         root.fill(&WHITE)?;
//!         let pts: Vec<(f64, f64)> = (0..=10).map(|i| (i as f64 * 0.1, i as f64)).collect();
//!         let mut chart: LinearChart<'_, DB> = ChartBuilder::on(root)
//!             .margin(8)
//!             .x_label_area_size(32)
//!             .y_label_area_size(50)
//!             .build_cartesian_2d(0.0..1.0, plot::padded(0.0, 10.0))?;
//!         chart.configure_mesh().draw()?;
//!         plot::labelled_line(&mut chart, pts, BLUE.stroke_width(2), "x")?;
//!         plot::goal_line(&mut chart, 1.0, 5.0, "goal")?;
//!         plot::bound_lines(&mut chart, 1.0, [(1.0, 9.0)])?;
//!         plot::legend(&mut chart, 12, SeriesLabelPosition::UpperRight, 0.8)
//!     }
//! }
//!
//! let stem = std::env::temp_dir().join(format!("c3-plot-doc-{}", std::process::id()));
//! let files = plot::render_png_svg(&stem, (400, 300), &Ramp)?;
//! assert!(files.iter().all(|f| f.exists()));
//! for f in files {
//!     std::fs::remove_file(f).unwrap();
//! }
//! # Ok::<(), c3_scenarios::plot::PlotError>(())
//! ```

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// Why a figure could not be written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// The bundled DejaVu Sans could not be registered as plotters' `sans-serif`.
    #[error("{}: the bundled font could not be loaded", path.display())]
    Font {
        /// The figure being drawn.
        path: PathBuf,
    },
    /// The backend failed to draw or write the file.
    #[error("{}: {message}", path.display())]
    Draw {
        /// The figure file.
        path: PathBuf,
        /// The plotting backend's message.
        message: String,
    },
}

impl PlotError {
    /// The figure file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            Self::Font { path } | Self::Draw { path, .. } => path,
        }
    }

    /// What went wrong, without the path.
    pub fn reason(&self) -> String {
        match self {
            Self::Font { .. } => "the bundled font could not be loaded".into(),
            Self::Draw { message, .. } => message.clone(),
        }
    }
}

/// The result of drawing on backend `DB`.
pub type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// A chart with linear `f64` axes, as every time-series panel uses.
pub type LinearChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Something drawable on any plotters backend, so one drawing serves PNG and SVG.
pub trait Figure {
    /// Draws the figure on `root` (the whole canvas).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB>;
}

static FONT: OnceLock<bool> = OnceLock::new();

/// Registers the shipped DejaVu Sans as plotters' `sans-serif` (once per process); `path` is
/// only named in the error.
pub fn ensure_font(path: &Path) -> Result<(), PlotError> {
    let ok = *FONT.get_or_init(|| {
        plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/DejaVuSans.ttf")),
        )
        .is_ok()
    });
    if ok { Ok(()) } else { Err(PlotError::Font { path: path.to_path_buf() }) }
}

/// Draws `fig` on a `size` canvas into `path`; the extension picks the format (`.svg`, any
/// case, for SVG; anything else is a bitmap format the extension names, e.g. `.png`).
pub fn render(path: &Path, size: (u32, u32), fig: &impl Figure) -> Result<(), PlotError> {
    ensure_font(path)?;
    let err = |e: &dyn std::fmt::Display| PlotError::Draw {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("svg")) {
        let root = SVGBackend::new(path, size).into_drawing_area();
        fig.draw(&root).map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))
    } else {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        fig.draw(&root).map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))
    }
}

/// Draws `fig` into `stem.png` and `stem.svg`; returns both paths.
///
/// The extensions are appended, not substituted: stems such as `…_sigma0.5` contain dots.
pub fn render_png_svg(
    stem: &Path,
    size: (u32, u32),
    fig: &impl Figure,
) -> Result<Vec<PathBuf>, PlotError> {
    let with_ext = |ext: &str| {
        let mut name = stem.as_os_str().to_owned();
        name.push(ext);
        PathBuf::from(name)
    };
    let files = vec![with_ext(".png"), with_ext(".svg")];
    for f in &files {
        render(f, size, fig)?;
    }
    Ok(files)
}

/// The y range `lo..hi` widened by 8 % of its span (at least 1e-3) on each side, so lines at
/// the extremes stay visible.
pub fn padded(lo: f64, hi: f64) -> Range<f64> {
    let pad = 0.08 * (hi - lo).max(1e-3);
    (lo - pad)..(hi + pad)
}

/// The finite samples of state `i` against time (states too short to have an `i`-th entry
/// are skipped too).
pub fn state_series(times: &[f64], states: &[Vec<f64>], i: usize) -> Vec<(f64, f64)> {
    times
        .iter()
        .zip(states)
        .filter_map(|(t, x)| x.get(i).copied().filter(|v| v.is_finite()).map(|v| (*t, v)))
        .collect()
}

/// The legend swatch of a line drawn with `style`: a 20-pixel segment.
pub fn legend_swatch(style: ShapeStyle) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style)
}

/// Draws `points` as a line with `style`, listed in the legend as `label`.
pub fn labelled_line<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    points: impl IntoIterator<Item = (f64, f64)>,
    style: ShapeStyle,
    label: impl Into<String>,
) -> DrawResult<DB>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate<From = (f64, f64)>,
{
    chart.draw_series(LineSeries::new(points, style))?.label(label).legend(legend_swatch(style));
    Ok(())
}

/// Draws the goal `y = goal` over `0 ≤ t ≤ t_end` as a red dashed line, listed as `label`.
pub fn goal_line<'a, DB: DrawingBackend + 'a>(
    chart: &mut LinearChart<'a, DB>,
    t_end: f64,
    goal: f64,
    label: &str,
) -> DrawResult<DB> {
    let style = RED.stroke_width(2);
    chart
        .draw_series(DashedLineSeries::new(vec![(0.0, goal), (t_end, goal)], 8, 5, style))?
        .label(label)
        .legend(legend_swatch(style));
    Ok(())
}

/// Draws each `(lower, upper)` bound over `0 ≤ t ≤ t_end` as thin grey dashed lines (not in
/// the legend).
pub fn bound_lines<'a, DB: DrawingBackend + 'a>(
    chart: &mut LinearChart<'a, DB>,
    t_end: f64,
    bounds: impl IntoIterator<Item = (f64, f64)>,
) -> DrawResult<DB> {
    for (l, u) in bounds {
        for v in [l, u] {
            chart.draw_series(DashedLineSeries::new(
                vec![(0.0, v), (t_end, v)],
                4,
                4,
                BLACK.mix(0.5).stroke_width(1),
            ))?;
        }
    }
    Ok(())
}

/// Draws the legend box at `position` with `font_px` text on a white background of opacity
/// `background_alpha`.
pub fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    font_px: u32,
    position: SeriesLabelPosition,
    background_alpha: f64,
) -> DrawResult<DB> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(background_alpha))
        .border_style(BLACK)
        .label_font(("sans-serif", font_px))
        .position(position)
        .draw()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padded_widens_by_eight_percent_or_a_minimum() {
        let r = padded(0.0, 10.0);
        assert!((r.start + 0.8).abs() < 1e-12 && (r.end - 10.8).abs() < 1e-12);
        let flat = padded(2.0, 2.0);
        assert!((flat.start - (2.0 - 0.08e-3)).abs() < 1e-15);
        assert!((flat.end - (2.0 + 0.08e-3)).abs() < 1e-15);
    }

    #[test]
    fn state_series_skips_non_finite_and_short_states() {
        let times = [0.0, 1.0, 2.0, 3.0];
        let states = vec![vec![1.0, 5.0], vec![2.0, f64::NAN], vec![3.0], vec![4.0, 7.0]];
        assert_eq!(state_series(&times, &states, 1), vec![(0.0, 5.0), (3.0, 7.0)]);
        assert_eq!(state_series(&times, &states, 0).len(), 4);
    }

    #[test]
    fn an_unwritable_path_is_a_draw_error_naming_it() {
        struct Blank;
        impl Figure for Blank {
            fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
                root.fill(&WHITE)
            }
        }
        let path = Path::new("/nonexistent-dir-for-c3-plot-test/figure.svg");
        let e = render(path, (10, 10), &Blank).unwrap_err();
        assert!(matches!(e, PlotError::Draw { .. }), "{e}");
        assert_eq!(e.path(), path);
        assert!(e.to_string().starts_with("/nonexistent-dir-for-c3-plot-test/figure.svg: "));
    }
}
