//! The raw records of one closed-loop run and their files.
//!
//! A finished run's folder `runs/<job id>/` holds
//! - `iterations.jsonl`: one [`IterationRecord`] per line (one per ADMM projection round);
//! - `iterations.bin`: the same records as one bincode 2 (serde, standard config) `Vec`;
//! - `run.json`: the [`RunRecord`] (job, success, counts, decimated trajectory).
//!
//! `run.json` is written last, through a temporary file and a rename, so its presence
//! means the run's records are complete: resuming trusts exactly those folders.
//!
//! JSON has no NaN or infinity, and `serde_json` writes both as `null`; the float fields
//! that can be non-finite (a diverged state, a failed projection) therefore read `null`
//! back as NaN.

use std::io::{BufRead, BufWriter, Write};
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::reproduce::config::Job;
use crate::reproduce::error::ReproduceError;

/// Version of the record layout; runs written with another version are recomputed.
pub const FORMAT_VERSION: u32 = 1;

/// File names inside a run folder.
pub const ITERATIONS_JSONL: &str = "iterations.jsonl";
/// See [`ITERATIONS_JSONL`].
pub const ITERATIONS_BIN: &str = "iterations.bin";
/// See [`ITERATIONS_JSONL`].
pub const RUN_JSON: &str = "run.json";

/// How one knot's projection ended (the projection method's status).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// δ is a proven optimum.
    Optimal,
    /// δ is complementary and feasible, not proven optimal.
    Feasible,
    /// The method proved the knot's complementarity set empty.
    Infeasible,
    /// The method returned no complementary point.
    Failed,
}

/// One knot's projection in one ADMM iteration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProjectionRecord {
    /// Knot k of the horizon (0-based).
    pub knot: usize,
    /// The method's status.
    pub outcome: Outcome,
    /// ρ̂ = (δ̂ − t)ᵀU(δ̂ − t) at the returned δ̂.
    #[serde(with = "nan_null")]
    pub objective: f64,
    /// f*: a valid lower bound on the knot's optimum (the SDP value, or the B&B's bound);
    /// `None` for heuristics.
    pub lower_bound: Option<f64>,
    /// Wall time of this projection (s).
    pub time_s: f64,
    /// B&B nodes, for the B&B methods.
    pub nodes: Option<usize>,
    /// Numerical rank of the moment matrix, for the SDP methods.
    pub rank: Option<usize>,
}

impl ProjectionRecord {
    /// η = (ρ̂ − f*)/(1 + |f*| + |ρ̂|) (the report's eq. 26), when a bound exists.
    pub fn eta(&self) -> Option<f64> {
        self.lower_bound.map(|f| eta(f, self.objective))
    }
}

/// The report's relative suboptimality η = (ρ̂ − f*)/(1 + |f*| + |ρ̂|).
pub fn eta(lower_bound: f64, objective: f64) -> f64 {
    (objective - lower_bound) / (1.0 + lower_bound.abs() + objective.abs())
}

/// One "iteration" of the report: one ADMM projection round, i.e. the projections of all N
/// knots of the horizon (N = 10) in one ADMM iteration of one MPC solve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IterationRecord {
    /// Index of the round in the run (0-based, over all MPC solves).
    pub iteration: usize,
    /// Index of the MPC solve in the run.
    pub solve: usize,
    /// ADMM iteration within the solve.
    pub admm_iter: usize,
    /// Plant step at which the solve ran.
    pub step: usize,
    /// Wall time of the round (s): the N projections, one after the other on one thread.
    pub time_s: f64,
    /// The N projections, by knot.
    pub projections: Vec<ProjectionRecord>,
}

impl IterationRecord {
    /// The round's η: the mean of its knots' η (the report plots "average suboptimality"
    /// per iteration); `None` if some knot has no bound.
    pub fn eta(&self) -> Option<f64> {
        if self.projections.is_empty() {
            return None;
        }
        let mut sum = 0.0;
        for p in &self.projections {
            sum += p.eta()?;
        }
        Some(sum / self.projections.len() as f64)
    }
}

/// One check of a scenario's success criterion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CheckRecord {
    /// What is measured.
    pub name: String,
    /// The measured value (NaN if the state diverged).
    #[serde(with = "nan_null")]
    pub value: f64,
    /// The limit it must not exceed.
    pub limit: f64,
    /// Whether it passed.
    pub pass: bool,
}

/// The states of a run, every `stride`-th plant step (and the last one).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Trajectory {
    /// Plant steps between samples.
    pub stride: usize,
    /// State names.
    pub names: Vec<String>,
    /// The goal state.
    pub goal: Vec<f64>,
    /// Box bounds of the MPC on states, `(index, lower, upper)`.
    pub state_bounds: Vec<(usize, f64, f64)>,
    /// Sample times (s).
    pub times: Vec<f64>,
    /// Sampled states.
    #[serde(with = "nan_null_rows")]
    pub states: Vec<Vec<f64>>,
}

/// The result of one finished run (`run.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// [`FORMAT_VERSION`] at writing.
    pub format: u32,
    /// What was run.
    pub job: Job,
    /// The scenario and solver settings it ran with ([`crate::reproduce::Simulator::fingerprint`]).
    #[serde(default)]
    pub fingerprint: String,
    /// Whether the scenario's success criterion held.
    pub success: bool,
    /// The criterion's checks.
    pub checks: Vec<CheckRecord>,
    /// ‖x_K − x^d‖₂ at the end.
    #[serde(with = "nan_null")]
    pub goal_error: f64,
    /// Per state, mean |x_i − x_i^d| over the criterion's window.
    #[serde(with = "nan_null_vec")]
    pub mean_abs_error: Vec<f64>,
    /// Per state, mean signed x_i − x_i^d over the window.
    #[serde(with = "nan_null_vec")]
    pub mean_error: Vec<f64>,
    /// Per state, max |x_i − x_i^d| over the window.
    #[serde(with = "nan_null_vec")]
    pub max_abs_error: Vec<f64>,
    /// MPC solves.
    pub mpc_solves: usize,
    /// Iteration records written (projection rounds).
    pub iterations: usize,
    /// MPC solves that failed (the scenario's fallback input was applied).
    pub solver_failures: usize,
    /// Projections that returned no complementary point.
    pub projection_failures: usize,
    /// Plant steps whose contact LCP failed.
    pub plant_failures: usize,
    /// Wall time of the run (s), simulation and control.
    pub wall_time_s: f64,
    /// The decimated state trajectory.
    pub trajectory: Trajectory,
}

/// Writes a finished run's three files into `dir` (created if missing); `run.json` last.
pub fn write_run(
    dir: &Path,
    record: &RunRecord,
    iterations: &[IterationRecord],
) -> Result<(), ReproduceError> {
    std::fs::create_dir_all(dir).map_err(|e| ReproduceError::io(dir, e))?;
    let marker = dir.join(RUN_JSON);
    // A stale marker must not vouch for the files being rewritten.
    if marker.exists() {
        std::fs::remove_file(&marker).map_err(|e| ReproduceError::io(&marker, e))?;
    }
    let jsonl = dir.join(ITERATIONS_JSONL);
    let file = std::fs::File::create(&jsonl).map_err(|e| ReproduceError::io(&jsonl, e))?;
    let mut w = BufWriter::new(file);
    for it in iterations {
        serde_json::to_writer(&mut w, it).map_err(|e| ReproduceError::format(&jsonl, e))?;
        w.write_all(b"\n").map_err(|e| ReproduceError::io(&jsonl, e))?;
    }
    w.flush().map_err(|e| ReproduceError::io(&jsonl, e))?;
    let bin = dir.join(ITERATIONS_BIN);
    let bytes = bincode::serde::encode_to_vec(iterations, bincode::config::standard())
        .map_err(|e| ReproduceError::format(&bin, e))?;
    std::fs::write(&bin, bytes).map_err(|e| ReproduceError::io(&bin, e))?;
    write_json_atomic(&marker, record)
}

/// Writes `value` as pretty JSON to `path` through `path.tmp` and a rename.
pub fn write_json_atomic<T: Serialize>(path: &Path, value: &T) -> Result<(), ReproduceError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| ReproduceError::format(path, e))?;
    let tmp = path.with_extension("json.tmp");
    std::fs::write(&tmp, text + "\n").map_err(|e| ReproduceError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| ReproduceError::io(path, e))
}

/// Reads `run.json` of a run folder.
pub fn read_run(dir: &Path) -> Result<RunRecord, ReproduceError> {
    let path = dir.join(RUN_JSON);
    let text = std::fs::read_to_string(&path).map_err(|e| ReproduceError::io(&path, e))?;
    serde_json::from_str(&text).map_err(|e| ReproduceError::format(&path, e))
}

/// Reads `iterations.bin` of a run folder.
pub fn read_iterations_bin(dir: &Path) -> Result<Vec<IterationRecord>, ReproduceError> {
    let path = dir.join(ITERATIONS_BIN);
    let bytes = std::fs::read(&path).map_err(|e| ReproduceError::io(&path, e))?;
    let (records, used): (Vec<IterationRecord>, usize) =
        bincode::serde::decode_from_slice(&bytes, bincode::config::standard())
            .map_err(|e| ReproduceError::format(&path, e))?;
    if used != bytes.len() {
        return Err(ReproduceError::format(
            &path,
            format!("{} trailing bytes after the records", bytes.len() - used),
        ));
    }
    Ok(records)
}

/// Reads `iterations.jsonl` of a run folder.
pub fn read_iterations_jsonl(dir: &Path) -> Result<Vec<IterationRecord>, ReproduceError> {
    let path = dir.join(ITERATIONS_JSONL);
    let file = std::fs::File::open(&path).map_err(|e| ReproduceError::io(&path, e))?;
    let mut out = Vec::new();
    for (n, line) in std::io::BufReader::new(file).lines().enumerate() {
        let line = line.map_err(|e| ReproduceError::io(&path, e))?;
        if line.trim().is_empty() {
            continue;
        }
        let rec = serde_json::from_str(&line)
            .map_err(|e| ReproduceError::format(&path, format!("line {}: {e}", n + 1)))?;
        out.push(rec);
    }
    Ok(out)
}

/// `f64` that may be NaN: written as `null` (as serde_json would) and read back as NaN.
mod nan_null {
    use serde::{Deserialize, Deserializer, Serializer};

    pub(super) fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() { s.serialize_some(v) } else { s.serialize_none() }
    }

    pub(super) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

/// `Vec<f64>` whose entries may be NaN (see [`nan_null`]).
mod nan_null_vec {
    use serde::{Deserialize, Deserializer, Serializer};

    pub(super) fn serialize<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(v.iter().map(|x| x.is_finite().then_some(*x)))
    }

    pub(super) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        let v = Vec::<Option<f64>>::deserialize(d)?;
        Ok(v.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect())
    }
}

/// `Vec<Vec<f64>>` whose entries may be NaN (see [`nan_null`]).
mod nan_null_rows {
    use serde::{Deserialize, Deserializer, Serializer};

    pub(super) fn serialize<S: Serializer>(v: &[Vec<f64>], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(
            v.iter().map(|r| r.iter().map(|x| x.is_finite().then_some(*x)).collect::<Vec<_>>()),
        )
    }

    pub(super) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Vec<f64>>, D::Error> {
        let v = Vec::<Vec<Option<f64>>>::deserialize(d)?;
        Ok(v.into_iter().map(|r| r.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect()).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reproduce::config::Scenario;

    fn iteration(i: usize) -> IterationRecord {
        IterationRecord {
            iteration: i,
            solve: i / 5,
            admm_iter: i % 5,
            step: 70 * (i / 5),
            time_s: 1e-3 * (i + 1) as f64,
            projections: (0..3)
                .map(|k| ProjectionRecord {
                    knot: k,
                    outcome: if k == 2 { Outcome::Failed } else { Outcome::Optimal },
                    objective: if k == 2 { f64::NAN } else { 1.0 + k as f64 },
                    lower_bound: (k == 0).then_some(0.5),
                    time_s: 1e-4,
                    nodes: Some(k),
                    rank: None,
                })
                .collect(),
        }
    }

    fn run_record(n: usize) -> RunRecord {
        RunRecord {
            format: FORMAT_VERSION,
            job: Job {
                scenario: Scenario::Pivoting,
                method: "miqp".into(),
                sigma: 0.5,
                seed: 3,
                steps: 70,
                friction: crate::reproduce::config::Friction::Report,
                run_diverged: false,
            },
            fingerprint: "test".into(),
            success: false,
            checks: vec![CheckRecord {
                name: "mean |theta - goal|".into(),
                value: f64::NAN,
                limit: 0.05,
                pass: false,
            }],
            goal_error: f64::NAN,
            mean_abs_error: vec![0.1, f64::NAN],
            mean_error: vec![0.1, -0.2],
            max_abs_error: vec![0.3, 0.4],
            mpc_solves: 1,
            iterations: n,
            solver_failures: 0,
            projection_failures: 1,
            plant_failures: 0,
            wall_time_s: 0.25,
            trajectory: Trajectory {
                stride: 10,
                names: vec!["x".into(), "y".into()],
                goal: vec![0.0, 1.0],
                state_bounds: vec![(1, 0.0, 2.0)],
                times: vec![0.0, 0.01],
                states: vec![vec![0.0, 1.0], vec![f64::NAN, 1.5]],
            },
        }
    }

    /// NaN-aware equality of two records via their JSON text (NaN ≠ NaN otherwise).
    fn same<T: Serialize>(a: &T, b: &T) -> bool {
        serde_json::to_string(a).unwrap() == serde_json::to_string(b).unwrap()
    }

    #[test]
    fn files_round_trip_with_nan() {
        let dir = std::env::temp_dir().join(format!("xtask-records-{}", std::process::id()));
        let its: Vec<IterationRecord> = (0..7).map(iteration).collect();
        let rec = run_record(its.len());
        write_run(&dir, &rec, &its).unwrap();
        let back = read_run(&dir).unwrap();
        assert!(same(&back, &rec));
        assert!(back.goal_error.is_nan() && back.trajectory.states[1][0].is_nan());
        let bin = read_iterations_bin(&dir).unwrap();
        let jsonl = read_iterations_jsonl(&dir).unwrap();
        assert_eq!(bin.len(), 7);
        assert!(same(&bin, &its) && same(&jsonl, &its));
        // bincode keeps NaN bit-exact; JSON turns it into null and back into NaN.
        assert!(bin[0].projections[2].objective.is_nan());
        assert!(jsonl[0].projections[2].objective.is_nan());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn eta_is_the_reports_formula() {
        assert_eq!(eta(1.0, 1.0), 0.0);
        assert!((eta(1.0, 2.0) - 1.0 / 4.0).abs() < 1e-15);
        let it = iteration(0);
        assert_eq!(it.projections[0].eta(), Some(0.5 / 2.5));
        // Knot 1 has no bound, so the round has no η.
        assert_eq!(it.eta(), None);
    }

    #[test]
    fn truncated_binary_is_an_error() {
        let dir = std::env::temp_dir().join(format!("xtask-records-trunc-{}", std::process::id()));
        let its: Vec<IterationRecord> = (0..3).map(iteration).collect();
        write_run(&dir, &run_record(3), &its).unwrap();
        let bin = dir.join(ITERATIONS_BIN);
        let bytes = std::fs::read(&bin).unwrap();
        std::fs::write(&bin, &bytes[..bytes.len() / 2]).unwrap();
        assert!(matches!(read_iterations_bin(&dir), Err(ReproduceError::Format { .. })));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
