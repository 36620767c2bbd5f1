#![doc = include_str!("../README.md")]

mod bigm;
mod cc;
mod error;
mod lcp;
mod ldl;
mod ldp;
mod miqp;
mod qp;
mod settings;
mod simd;
mod solution;
mod transform;
mod tree;

pub use bigm::BigMSolver;
pub use cc::{CcProblem, CcSolver};
pub use error::BnbError;
/// The `faer` of the public API (`faer::Mat<f64>` fields), re-exported so callers build
/// matrices with the same version.
pub use faer;
pub use miqp::{Miqp, MiqpSolution, MiqpSolver};
pub use qp::{DenseQp, QpProblem, QpSolution, QpStatus};
pub use settings::{
    BnbSettings, DEFAULT_DEPENDENCE_TOL, DEFAULT_FEAS_TOL, DEFAULT_MAX_NODES,
    DEFAULT_MAX_QP_ITERATIONS, DEFAULT_REL_GAP, QpSettings,
};
pub use solution::{BnbStatus, CcSolution, PairSide};
