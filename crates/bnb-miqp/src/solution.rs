//! Outcome types shared by the branch-and-bound solvers.

use serde::{Deserialize, Serialize};

/// How a branch-and-bound solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum BnbStatus {
    /// The returned point is optimal within the gap settings; `lower_bound` proves it.
    Optimal,
    /// No feasible point exists within reach of the data (every branch proven infeasible
    /// by a dual ray showing that a feasible point, if any, lies farther than
    /// `max(1, ‖d‖∞)/feas_tol` in the scaled metric); the point is NaN.
    Infeasible,
    /// [`crate::BnbSettings::max_nodes`] was reached: the point is the best found (NaN if
    /// none) and `lower_bound` is a proven bound over the unexplored nodes.
    NodeLimit,
    /// A node QP hit its iteration cap, or its working set was too nearly dependent for its
    /// point or bound to be computed to the tolerance (also after refactoring); the point (if
    /// any) is feasible but optimality is not proven. `lower_bound` is still valid.
    Failed,
}

/// Which row of a complementarity pair `(i, j)` is held at zero in a solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PairSide {
    /// `r_i = 0` (and `r_j > 0`).
    FirstZero,
    /// `r_j = 0` (and `r_i > 0`).
    SecondZero,
    /// Both rows are zero (a bi-active pair).
    Both,
}

/// Result of [`crate::CcSolver::solve`] and [`crate::BigMSolver::solve`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CcSolution {
    /// Outcome.
    pub status: BnbStatus,
    /// The projection `v` (length n); NaN when no feasible point was found.
    pub v: Vec<f64>,
    /// `(v − z)ᵀ U (v − z)` at `v` (+∞ when no feasible point was found).
    pub objective: f64,
    /// Proven lower bound on the optimum (`≤ objective`; +∞ when infeasible).
    pub lower_bound: f64,
    /// Node QPs solved, heuristic leaf QPs included (0 when `z` itself is feasible and
    /// complementary).
    pub nodes: usize,
    /// Working-set changes summed over all node QPs.
    pub qp_iterations: usize,
    /// Per pair, which row is zero at `v` (empty when no feasible point was found).
    pub mode: Vec<PairSide>,
}

impl CcSolution {
    pub(crate) fn empty(n: usize, pairs: usize) -> Self {
        Self {
            status: BnbStatus::Failed,
            v: vec![f64::NAN; n],
            objective: f64::INFINITY,
            lower_bound: f64::NEG_INFINITY,
            nodes: 0,
            qp_iterations: 0,
            mode: Vec::with_capacity(pairs),
        }
    }
}
