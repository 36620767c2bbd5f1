#![doc = include_str!("../README.md")]

mod certificate;
mod chordal;
#[cfg(feature = "clarabel")]
mod clarabel_backend;
mod error;
mod fourier;
mod hash;
mod ipm;
mod leaf;
mod moment;
mod monomial;
mod polynomial;
mod pop;
mod presolve;
mod relax;
mod sdp;
mod solver;

pub use certificate::{
    Candidate, CandidateSource, Certificate, CertifyOptions, Repair, safe_lower_bound,
};
pub use chordal::{Chordal, ChordalOptions, ChordalSolver, DEFAULT_BLOCK_OVERHEAD};
#[cfg(feature = "clarabel")]
pub use clarabel_backend::{ClarabelBackend, smat, svec, svec_index};
pub use error::RelaxError;
pub use fourier::LinearElimination;
pub use ipm::{IpmSettings, IpmWorkspace, IterationInfo, NativeIpm};
pub use leaf::LeafElimination;
pub use moment::{FlatExtension, MomentMatrix};
pub use monomial::Monomial;
pub use polynomial::{Polynomial, Term};
pub use pop::Pop;
pub use presolve::RangeReduction;
pub use relax::{
    AffineForm, BlockKind, ConstraintOrigin, InequalitySource, RelaxOptions, Relaxation,
};
pub use sdp::{SdpConstraint, SdpProblem, SymMatrix, SymOuter};
pub use solver::{Residuals, SdpSolution, SdpSolver, SdpStatus, dual_objective, residuals};
