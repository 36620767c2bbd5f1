//! `cargo xtask reproduce`: regenerates the report's Tables 1–2, Figures 2, 3 and 5 and
//! its success claims from closed-loop runs, and puts the report's numbers beside ours.
//!
//! The pieces, one job each:
//! - [`config`]: the options, the report's defaults, `--quick`, the list of runs;
//! - [`run`]: scheduling over a rayon pool with progress bars; [`c3sim`]: the closed-loop
//!   runs themselves (c3-scenarios with C3 from c3-admm), recording every projection;
//! - [`records`]: the raw per-iteration records (JSON Lines and bincode) and `run.json`;
//! - [`resume`]: finished runs are loaded, not recomputed;
//! - [`aggregate`]: runs → mean ± std per (method, σ), with the bound checks;
//! - [`tables`], [`figures`], [`summary`]: the Markdown tables, PNG/SVG figures,
//!   `summary.json` and `report.md`; `reference`: the report's numbers.
//!
//! Output layout (`--out DIR`, default `results/`): `summary.json`, `report.md`,
//! `table1_sigma0.5.md`, `table2_sigma0.1.md`, `success.md`, `figure2_sdp-lcp_sigma0.5.*`,
//! `figure3_sdp-miqp_sigma0.5.*`, `figure2-3_<method>_sigma<σ>.*` for the other methods
//! with a bound, `figure5_finger_gaiting.*` (`.png` and `.svg`), and `runs/<id>/` per run.

pub mod aggregate;
pub mod c3sim;
pub mod config;
pub mod error;
pub mod figures;
pub mod records;
pub mod reference;
pub mod resume;
pub mod run;
pub mod summary;
pub mod tables;
pub mod verify;

use std::path::{Path, PathBuf};
use std::time::Instant;

pub use config::{Friction, Job, ReproduceConfig, Scenario};
pub use error::ReproduceError;
pub use run::{RunOutput, Simulator};
pub use summary::Summary;

use crate::reproduce::aggregate::{RunDigest, cells};
use crate::reproduce::reference::table_number;

/// The options of `cargo xtask reproduce` (command line).
#[derive(Debug, Clone, clap::Args)]
pub struct ReproduceArgs {
    /// The reduced run (2 runs per σ, 1 for sdp-*, of 700 plant steps; 2 s of finger
    /// gaiting): a few minutes on 2 cores. Other options override its values.
    #[arg(long)]
    pub quick: bool,
    /// Output folder [default: results/, or results/quick with --quick].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Monte Carlo runs per σ of the pivoting experiment [default: 20].
    #[arg(long, value_name = "N")]
    pub runs: Option<usize>,
    /// Monte Carlo runs per σ for the SDP relaxations sdp-* (at most --runs) [default: --runs;
    /// 1 with --quick].
    #[arg(long, value_name = "N")]
    pub sdp_runs: Option<usize>,
    /// Pivoting ground friction: the report's μ3 = 1 or the reference code's μ3 = 0.1.
    #[arg(long, value_enum, default_value_t = config::Friction::Report)]
    pub friction: config::Friction,
    /// Noise levels σ of the pivoting experiment [default: 0.5,0.1].
    #[arg(long, value_name = "σ,…", value_delimiter = ',')]
    pub sigmas: Option<Vec<f64>>,
    /// Projection methods of the pivoting experiment
    /// [default: sdp-lcp,sdp-miqp,miqp,sdp-tight,c3plus,lcp,admm].
    #[arg(long, value_name = "M,…", value_delimiter = ',')]
    pub methods: Option<Vec<String>>,
    /// First seed; runs use seeds SEED, SEED+1, … [default: 0].
    #[arg(long, value_name = "SEED")]
    pub seed: Option<u64>,
    /// Pivoting plant steps per run, the report's "iterations" [default: 7000].
    #[arg(long, value_name = "STEPS")]
    pub iterations: Option<usize>,
    /// Projection methods of the finger-gaiting runs [default: as --methods' default].
    #[arg(long, value_name = "M,…", value_delimiter = ',')]
    pub fg_methods: Option<Vec<String>>,
    /// Finger-gaiting runs per method (0 skips finger gaiting) [default: 1].
    #[arg(long, value_name = "N")]
    pub fg_runs: Option<usize>,
    /// Process-noise σ of the finger-gaiting runs [default: 0].
    #[arg(long, value_name = "σ")]
    pub fg_sigma: Option<f64>,
    /// Finger-gaiting plant steps per run [default: 6000].
    #[arg(long, value_name = "STEPS")]
    pub fg_steps: Option<usize>,
    /// Worker threads (runs in parallel over seeds) [default: all cores].
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Recompute every run, ignoring finished records.
    #[arg(long)]
    pub fresh: bool,
    /// Keep simulating a run after its state diverged (some |x_i| > 1e3); by default it
    /// stops there, since no later round counts in the tables.
    #[arg(long)]
    pub run_diverged: bool,
    /// No progress bars (one line per finished run instead).
    #[arg(long)]
    pub no_progress: bool,
}

impl ReproduceArgs {
    /// The configuration these options select.
    pub fn config(&self) -> ReproduceConfig {
        let mut c = if self.quick { ReproduceConfig::quick() } else { ReproduceConfig::default() };
        let custom = self.runs.is_some()
            || self.sdp_runs.is_some()
            || self.friction != config::Friction::Report
            || self.sigmas.is_some()
            || self.methods.is_some()
            || self.seed.is_some()
            || self.iterations.is_some()
            || self.fg_methods.is_some()
            || self.fg_runs.is_some()
            || self.fg_sigma.is_some()
            || self.fg_steps.is_some();
        if custom {
            c.label = format!("{}-custom", c.label);
        }
        if let Some(v) = &self.out {
            c.out = v.clone();
        }
        if let Some(v) = self.runs {
            c.runs = v;
        }
        if let Some(v) = self.sdp_runs {
            c.sdp_runs = Some(v);
        }
        c.friction = self.friction;
        if let Some(v) = &self.sigmas {
            c.sigmas = v.clone();
        }
        if let Some(v) = &self.methods {
            c.methods = v.clone();
        }
        if let Some(v) = self.seed {
            c.first_seed = v;
        }
        if let Some(v) = self.iterations {
            c.steps = v;
        }
        if let Some(v) = &self.fg_methods {
            c.fg_methods = v.clone();
        }
        if let Some(v) = self.fg_runs {
            c.fg_runs = v;
        }
        if let Some(v) = self.fg_sigma {
            c.fg_sigma = v;
        }
        if let Some(v) = self.fg_steps {
            c.fg_steps = v;
        }
        if let Some(v) = self.threads {
            c.threads = v;
        }
        c.fresh = self.fresh;
        c.run_diverged = self.run_diverged;
        c.progress = !self.no_progress;
        c
    }
}

/// Runs `cargo xtask reproduce` with the real simulator, then [`verify::verify`]s the
/// outputs. Exit status 0 when everything holds, 1 when the outputs fail a check (they are
/// still written), 2 on an error.
pub fn main(args: &ReproduceArgs, command: String) -> std::process::ExitCode {
    let config = args.config();
    let summary = match reproduce(&config, &c3sim::C3Simulator::new(), command) {
        Ok(s) => s,
        Err(e) => {
            #[allow(clippy::print_stderr)]
            {
                eprintln!("xtask reproduce: {e}");
            }
            return std::process::ExitCode::from(2);
        }
    };
    let checked = match verify::verify(&config.out) {
        Ok(v) => v,
        Err(e) => {
            #[allow(clippy::print_stderr)]
            {
                eprintln!("xtask reproduce: verifying the outputs: {e}");
            }
            return std::process::ExitCode::from(2);
        }
    };
    #[allow(clippy::print_stdout, clippy::print_stderr)]
    {
        println!(
            "reproduce ({}): {} runs ({} computed, {} resumed) in {:.1} s; outputs in {}",
            summary.label,
            summary.runs.len(),
            summary.computed,
            summary.resumed,
            summary.wall_time_s,
            config.out.display()
        );
        println!(
            "verified: {} files, {} table rows, {} runs, {} projections ({} with a bound)",
            checked.files, checked.table_rows, checked.runs, checked.projections, checked.bounded
        );
        for p in &checked.problems {
            eprintln!("check failed: {p}");
        }
        println!("{}", config.out.join("report.md").display());
    }
    if checked.ok() { std::process::ExitCode::SUCCESS } else { std::process::ExitCode::from(1) }
}

fn figure_stem(method: &str, sigma: f64) -> String {
    match (method, table_number(sigma)) {
        ("sdp-lcp", Some(1)) => format!("figure2_{method}_sigma{sigma}"),
        ("sdp-miqp", Some(1)) => format!("figure3_{method}_sigma{sigma}"),
        _ => format!("figure2-3_{method}_sigma{sigma}"),
    }
}

fn write_text(path: &Path, text: &str) -> Result<(), ReproduceError> {
    std::fs::write(path, text).map_err(|e| ReproduceError::io(path, e))
}

fn rel(out: &Path, p: &Path) -> String {
    p.strip_prefix(out).unwrap_or(p).display().to_string()
}

/// Runs a reproduction: validates `config`, runs (or resumes) every job with `sim`, and
/// writes the tables, figures, `summary.json` and `report.md` into `config.out`.
pub fn reproduce(
    config: &ReproduceConfig,
    sim: &dyn Simulator,
    command: String,
) -> Result<Summary, ReproduceError> {
    let start = Instant::now();
    config.validate()?;
    run::check_methods(config, sim)?;
    let out = &config.out;
    std::fs::create_dir_all(out).map_err(|e| ReproduceError::io(out, e))?;
    let executed = run::execute(config, sim)?;
    let digests = executed.digests;
    let cells = cells(&digests);
    let mut files = Vec::new();

    let mut tables_md = Vec::new();
    if config.runs > 0 {
        for &sigma in &config.sigmas {
            let md = tables::time_eta_table(&cells, sigma, &config.methods);
            let name = match table_number(sigma) {
                Some(n) => format!("table{n}_sigma{sigma}.md"),
                None => format!("table_sigma{sigma}.md"),
            };
            let path = out.join(&name);
            write_text(&path, &md)?;
            files.push(name);
            tables_md.push(md);
        }
    }
    let all_methods = config.all_methods();
    let pivot_sigmas: &[f64] = if config.runs > 0 { &config.sigmas } else { &[] };
    let success_md = tables::success_table(&cells, pivot_sigmas, config.fg_sigma, &all_methods);
    write_text(&out.join("success.md"), &success_md)?;
    files.push("success.md".into());

    let mut figures = Vec::new();
    if config.runs > 0 {
        for &sigma in &config.sigmas {
            for m in &config.methods {
                let group: Vec<&RunDigest> = digests
                    .iter()
                    .filter(|d| {
                        let j = d.job();
                        j.scenario == Scenario::Pivoting && j.sigma == sigma && &j.method == m
                    })
                    .collect();
                let bounded = group.iter().any(|d| d.bounds.with_bound > 0);
                if !bounded {
                    continue;
                }
                let stem = out.join(figure_stem(m, sigma));
                for p in figures::iteration_figure(&stem, m, sigma, &group)? {
                    figures.push(rel(out, &p));
                }
            }
        }
    }
    if config.fg_runs > 0 {
        let first: Vec<&RunDigest> = config
            .fg_methods
            .iter()
            .filter_map(|m| {
                digests
                    .iter()
                    .find(|d| d.job().scenario == Scenario::FingerGaiting && &d.job().method == m)
            })
            .collect();
        if !first.is_empty() {
            for p in figures::finger_figure(&out.join("figure5_finger_gaiting"), &first)? {
                figures.push(rel(out, &p));
            }
        }
    }
    files.extend(figures.iter().cloned());

    let mut summary = Summary::build(
        config,
        command,
        &digests,
        cells,
        executed.computed,
        start.elapsed().as_secs_f64(),
    );
    files.push("report.md".into());
    files.push("summary.json".into());
    summary.files = files;
    summary::write_report(&out.join("report.md"), &summary, &tables_md, &success_md, &figures)?;
    records::write_json_atomic(&out.join("summary.json"), &summary)?;
    Ok(summary)
}
