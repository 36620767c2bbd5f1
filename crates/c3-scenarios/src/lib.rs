#![doc = include_str!("../README.md")]

mod c3_planner;
pub mod cartpole;
pub mod config;
pub mod dare;
mod error;
pub mod finger_gaiting;
mod model;
pub mod output;
pub mod pivoting;
pub mod plot;
pub mod runner;
mod success;

pub use c3_planner::{C3Planner, c3_options, parse_method, solve_stats};
pub use cartpole::{Cartpole, CartpoleParams, CartpoleReference};
pub use config::{ModelParams, ScenarioConfig, ScenarioKind};
pub use error::ScenarioError;
pub use finger_gaiting::{FingerGaiting, FingerGaitingParams};
pub use model::ScenarioModel;
pub use output::{RunSummary, summarize, write_outputs};
pub use pivoting::{D34Entry, Pivoting, PivotingParams};
pub use runner::{
    Plan, PlanOutcome, PlanRequest, Planner, RunResult, SolveRecord, SolveStats, run,
};
pub use success::{Check, Evaluation};
