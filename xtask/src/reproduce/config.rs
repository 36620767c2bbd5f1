//! What a reproduction runs: the options of `cargo xtask reproduce`, their defaults (the
//! report's), the reduced `--quick` set, and the list of closed-loop runs they expand to.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::reproduce::error::ReproduceError;

/// The report's Monte Carlo size per σ.
pub const DEFAULT_RUNS: usize = 20;
/// The report's noise levels (Table 1, then Table 2).
pub const DEFAULT_SIGMAS: [f64; 2] = [0.5, 0.1];
/// The report's run length: 7000 plant steps of 1 ms (7 s), re-planned every 70 steps.
pub const DEFAULT_STEPS: usize = 7000;
/// Finger gaiting is judged at the end of a 6 s run (6000 plant steps of 1 ms).
pub const DEFAULT_FG_STEPS: usize = 6000;
/// The methods of the default run, in table order: the report's three (LCP-based SDP,
/// MIQP-based SDP, MIQP), ours (`sdp-tight`, `c3plus`), and the two the report says fail at
/// pivoting (`lcp`, `admm`).
pub const DEFAULT_METHODS: [&str; 7] =
    ["sdp-lcp", "sdp-miqp", "miqp", "sdp-tight", "c3plus", "lcp", "admm"];

/// The two experiments.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "kebab-case")]
pub enum Scenario {
    /// Pivoting with process noise: Tables 1–2, Figures 2–3, the pivoting success column.
    Pivoting,
    /// Finger gaiting: Figure 5 and the finger-gaiting success column.
    FingerGaiting,
}

impl Scenario {
    /// The scenario's name in file names and tables (`pivoting`, `finger-gaiting`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Pivoting => "pivoting",
            Self::FingerGaiting => "finger-gaiting",
        }
    }
}

/// The pivoting ground friction μ3 (the fingers' μ1 = μ2 = 0.1 in both).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Friction {
    /// μ3 = 1, as the report states.
    #[default]
    Report,
    /// μ3 = 0.1, as the public reference code (`evaluate_system.py`) has it.
    ReferenceCode,
}

impl Friction {
    /// The name used on the command line and in run ids.
    pub fn name(self) -> &'static str {
        match self {
            Self::Report => "report",
            Self::ReferenceCode => "reference-code",
        }
    }
}

/// One closed-loop run: a scenario with one projection method, noise level and seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Job {
    /// Which system.
    pub scenario: Scenario,
    /// The projection method's `--method` name.
    pub method: String,
    /// Process-noise σ (every state gets σ·dt·𝒩(0, 1) per plant step).
    pub sigma: f64,
    /// Seed of the noise RNG.
    pub seed: u64,
    /// Plant steps.
    pub steps: usize,
    /// Pivoting ground friction (ignored by finger gaiting).
    pub friction: Friction,
    /// Simulate every plant step even after the state diverged (`--run-diverged`); by
    /// default a run stops at the first state beyond
    /// [`DIVERGED`](crate::reproduce::aggregate::DIVERGED), since no round after it counts
    /// in any table and those rounds are the slowest.
    #[serde(default)]
    pub run_diverged: bool,
}

impl Job {
    /// The run's folder name under `runs/`: unique per (scenario, method, σ, seed, steps),
    /// so a resumed reproduction with other options never mistakes one run for another.
    pub fn id(&self) -> String {
        let friction = match (self.scenario, self.friction) {
            (Scenario::Pivoting, Friction::ReferenceCode) => "__mu3-0.1",
            _ => "",
        };
        format!(
            "{}__{}__sigma{}__seed{}__steps{}{friction}",
            self.scenario.name(),
            self.method,
            self.sigma,
            self.seed,
            self.steps
        )
    }

    /// Whether the method is one of the SDP relaxations (`sdp-*`), whose run count
    /// [`ReproduceConfig::sdp_runs`] can lower.
    pub fn is_sdp(&self) -> bool {
        is_sdp(&self.method)
    }
}

/// Whether `method` is one of the SDP relaxations (`sdp-*`).
pub fn is_sdp(method: &str) -> bool {
    method.starts_with("sdp-")
}

/// Every option of a reproduction. [`Default`] is the full run of the report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ReproduceConfig {
    /// Output folder (created if missing).
    pub out: PathBuf,
    /// A name for the configuration in the outputs (`full`, `quick`, `custom`).
    pub label: String,
    /// Monte Carlo runs per σ of the pivoting experiment.
    pub runs: usize,
    /// Monte Carlo runs per σ for the SDP relaxations (`sdp-*`), at most `runs`: their
    /// projections take 10²–10³ times longer than the others' on this machine, so a run
    /// that must fit a time budget gives them fewer seeds. `None` = `runs`.
    pub sdp_runs: Option<usize>,
    /// Pivoting ground friction.
    pub friction: Friction,
    /// The seeds are `first_seed .. first_seed + runs`.
    pub first_seed: u64,
    /// Noise levels of the pivoting experiment, one table each.
    pub sigmas: Vec<f64>,
    /// Projection methods of the pivoting experiment (tables, Figures 2–3, success).
    pub methods: Vec<String>,
    /// Pivoting plant steps per run (the report's "7000 iterations").
    pub steps: usize,
    /// Projection methods of the finger-gaiting runs (Figure 5, success).
    pub fg_methods: Vec<String>,
    /// Finger-gaiting runs per method (seeds `first_seed ..`); with `fg_sigma = 0` every
    /// seed gives the same run, so the default is 1.
    pub fg_runs: usize,
    /// Process-noise σ of the finger-gaiting runs (the report uses none).
    pub fg_sigma: f64,
    /// Finger-gaiting plant steps per run.
    pub fg_steps: usize,
    /// Worker threads; runs are spread over them (each run is single-threaded).
    pub threads: usize,
    /// Recompute every run even if its finished records are on disk.
    pub fresh: bool,
    /// Keep simulating runs whose state diverged (see [`Job::run_diverged`]).
    pub run_diverged: bool,
    /// Draw progress bars (on stderr).
    pub progress: bool,
}

impl Default for ReproduceConfig {
    fn default() -> Self {
        let methods: Vec<String> = DEFAULT_METHODS.iter().map(|s| s.to_string()).collect();
        Self {
            out: PathBuf::from("results"),
            label: "full".into(),
            runs: DEFAULT_RUNS,
            sdp_runs: None,
            friction: Friction::Report,
            first_seed: 0,
            sigmas: DEFAULT_SIGMAS.to_vec(),
            methods: methods.clone(),
            steps: DEFAULT_STEPS,
            fg_methods: methods,
            fg_runs: 1,
            fg_sigma: 0.0,
            fg_steps: DEFAULT_FG_STEPS,
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            fresh: false,
            run_diverged: false,
            progress: true,
        }
    }
}

impl ReproduceConfig {
    /// The reduced run CI exercises: every method and both σ, 2 runs per σ (1 for the SDP
    /// relaxations) of 700 plant steps (10 MPC solves, 40 projection rounds), and 2 s of
    /// finger gaiting. A few minutes on 2 cores; the success columns are not meaningful at
    /// these lengths (pivoting is judged over the last second of 7 s, finger gaiting at 6 s).
    pub fn quick() -> Self {
        Self {
            label: "quick".into(),
            out: PathBuf::from("results/quick"),
            runs: 2,
            sdp_runs: Some(1),
            steps: 700,
            fg_steps: 2000,
            ..Self::default()
        }
    }

    /// The methods that run in this configuration: the pivoting ones (if `runs > 0`), then
    /// the finger-gaiting ones not already listed (if `fg_runs > 0`).
    pub fn all_methods(&self) -> Vec<String> {
        let mut out: Vec<String> = if self.runs > 0 { self.methods.clone() } else { Vec::new() };
        if self.fg_runs > 0 {
            for m in &self.fg_methods {
                if !out.contains(m) {
                    out.push(m.clone());
                }
            }
        }
        out
    }

    /// Runs per σ for `method`.
    pub fn runs_for(&self, method: &str) -> usize {
        match self.sdp_runs {
            Some(n) if is_sdp(method) => n.min(self.runs),
            _ => self.runs,
        }
    }

    /// Checks every field's domain. Method names are checked against the solver's list by
    /// the runner ([`crate::reproduce::run::check_methods`]).
    pub fn validate(&self) -> Result<(), ReproduceError> {
        if self.runs == 0 && self.fg_runs == 0 {
            return Err(ReproduceError::config("runs", "both `runs` and `fg_runs` are 0"));
        }
        if self.runs > 0 {
            if self.sigmas.is_empty() {
                return Err(ReproduceError::config("sigmas", "give at least one σ"));
            }
            if self.methods.is_empty() {
                return Err(ReproduceError::config("methods", "give at least one method"));
            }
            if self.steps == 0 {
                return Err(ReproduceError::config("steps", "must be ≥ 1"));
            }
        }
        for &s in &self.sigmas {
            if !(s.is_finite() && s >= 0.0) {
                return Err(ReproduceError::config(
                    "sigmas",
                    format!("every σ must be finite and ≥ 0, got {s}"),
                ));
            }
        }
        let mut seen = self.sigmas.clone();
        seen.sort_by(f64::total_cmp);
        if seen.windows(2).any(|w| w[0] == w[1]) {
            return Err(ReproduceError::config("sigmas", "σ values must be distinct"));
        }
        if !(self.fg_sigma.is_finite() && self.fg_sigma >= 0.0) {
            return Err(ReproduceError::config(
                "fg_sigma",
                format!("must be finite and ≥ 0, got {}", self.fg_sigma),
            ));
        }
        if self.fg_runs > 0 {
            if self.fg_methods.is_empty() {
                return Err(ReproduceError::config("fg_methods", "give at least one method"));
            }
            if self.fg_steps == 0 {
                return Err(ReproduceError::config("fg_steps", "must be ≥ 1"));
            }
        }
        for (field, list) in [("methods", &self.methods), ("fg_methods", &self.fg_methods)] {
            let mut names: Vec<&String> = list.iter().collect();
            names.sort();
            if names.windows(2).any(|w| w[0] == w[1]) {
                return Err(ReproduceError::config(field, "a method is listed twice"));
            }
        }
        if self.threads == 0 {
            return Err(ReproduceError::config("threads", "must be ≥ 1"));
        }
        if self.first_seed.checked_add(self.runs.max(self.fg_runs) as u64).is_none() {
            return Err(ReproduceError::config("first_seed", "the seed range overflows u64"));
        }
        Ok(())
    }

    /// The runs, in a fixed order: pivoting by σ, method, seed; then finger gaiting by
    /// method, seed.
    pub fn jobs(&self) -> Vec<Job> {
        let mut jobs = Vec::new();
        for &sigma in &self.sigmas {
            for method in &self.methods {
                for r in 0..self.runs_for(method) {
                    jobs.push(Job {
                        scenario: Scenario::Pivoting,
                        method: method.clone(),
                        sigma,
                        seed: self.first_seed + r as u64,
                        steps: self.steps,
                        friction: self.friction,
                        run_diverged: self.run_diverged,
                    });
                }
            }
        }
        for method in &self.fg_methods {
            for r in 0..self.fg_runs {
                jobs.push(Job {
                    scenario: Scenario::FingerGaiting,
                    method: method.clone(),
                    sigma: self.fg_sigma,
                    seed: self.first_seed + r as u64,
                    steps: self.fg_steps,
                    friction: Friction::Report,
                    run_diverged: self.run_diverged,
                });
            }
        }
        jobs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_reports() {
        let c = ReproduceConfig::default();
        c.validate().unwrap();
        assert_eq!((c.runs, c.steps), (20, 7000));
        assert_eq!(c.sigmas, vec![0.5, 0.1]);
        let jobs = c.jobs();
        assert_eq!(jobs.len(), 2 * 7 * 20 + 7);
        let mut few = c.clone();
        few.sdp_runs = Some(1);
        assert_eq!(few.jobs().len(), 2 * (4 * 20 + 3) + 7);
        let mut mu = c.clone();
        mu.friction = Friction::ReferenceCode;
        assert!(mu.jobs()[0].id().ends_with("mu3-0.1"));
        assert_ne!(mu.jobs()[0].id(), c.jobs()[0].id());
        let mut ids: Vec<String> = jobs.iter().map(Job::id).collect();
        ids.sort();
        ids.dedup();
        assert_eq!(ids.len(), jobs.len(), "job ids must be unique");
    }

    #[test]
    fn bad_fields_are_named() {
        let bad = |f: fn(&mut ReproduceConfig), field: &str| {
            let mut c = ReproduceConfig::default();
            f(&mut c);
            match c.validate() {
                Err(ReproduceError::Config { field: got, .. }) => assert_eq!(got, field),
                other => panic!("expected a config error on {field}, got {other:?}"),
            }
        };
        bad(|c| c.sigmas = vec![], "sigmas");
        bad(|c| c.sigmas = vec![0.1, 0.1], "sigmas");
        bad(|c| c.sigmas = vec![-1.0], "sigmas");
        bad(|c| c.sigmas = vec![f64::NAN], "sigmas");
        bad(|c| c.methods.push("miqp".into()), "methods");
        bad(|c| c.threads = 0, "threads");
        bad(|c| c.steps = 0, "steps");
        bad(|c| c.fg_sigma = f64::INFINITY, "fg_sigma");
        bad(|c| c.first_seed = u64::MAX, "first_seed");
        bad(
            |c| {
                c.runs = 0;
                c.fg_runs = 0
            },
            "runs",
        );
    }
}
