//! The solver interface shared by the SDP backends, and the solution they return.

use faer::Mat;

use crate::error::RelaxError;
use crate::sdp::SdpProblem;
#[cfg(doc)]
use crate::sdp::SymMatrix;

/// Terminal status of an SDP solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SdpStatus {
    /// Converged to the requested tolerances.
    Optimal,
    /// The primal problem is infeasible (a dual ray certifies it).
    Infeasible,
    /// The primal problem is unbounded below (a primal ray certifies it).
    Unbounded,
    /// Stopped (iteration limit or numerical trouble) with a point that meets looser
    /// tolerances (√tol).
    Inaccurate,
    /// Stopped without a usable point.
    Failed,
}

/// Relative residuals of a primal–dual pair, as in Heng Yang's `get_performance`:
/// Rp = ‖dist(A(X), [l, u])‖/(1 + ‖(l, u)‖), Rd = ‖C − Aᵀy − S‖/(1 + ‖C‖),
/// Rg = |pobj − dobj|/(1 + |pobj| + |dobj|).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Residuals {
    /// Relative primal infeasibility Rp.
    pub primal: f64,
    /// Relative dual infeasibility Rd.
    pub dual: f64,
    /// Relative duality gap Rg.
    pub gap: f64,
}

/// A primal–dual solution of an [`SdpProblem`] in the user's form.
///
/// The dual is y (one multiplier per constraint, ≥ 0 when the lower side is active, ≤ 0 when
/// the upper side is) and the slacks S_b = C_b − Σᵢ yᵢ A_{i,b} ⪰ 0, s_lin = c_lin − Σᵢ yᵢ a_{i,lin}.
/// The dual objective is Σᵢ (lᵢ max(yᵢ, 0) + uᵢ min(yᵢ, 0)) + offset.
#[derive(Debug, Clone)]
pub struct SdpSolution {
    /// Terminal status.
    pub status: SdpStatus,
    /// Primal PSD blocks X_b.
    pub x_blocks: Vec<Mat<f64>>,
    /// Primal linear variables (nonnegative, then free).
    pub x_lin: Vec<f64>,
    /// Dual multipliers, one per constraint.
    pub y: Vec<f64>,
    /// Dual slack blocks S_b.
    pub s_blocks: Vec<Mat<f64>>,
    /// Dual slacks of the linear variables.
    pub s_lin: Vec<f64>,
    /// Primal objective Σ tr(C_b X_b) + c_linᵀx + offset.
    pub primal_objective: f64,
    /// Dual objective.
    pub dual_objective: f64,
    /// Interior-point iterations.
    pub iterations: usize,
    /// Relative residuals.
    pub residuals: Residuals,
    /// Wall time of the solve in seconds (setup included).
    pub solve_time_s: f64,
}

impl SdpSolution {
    /// Maps a solution of [`SdpProblem::scale_block`]`(b, d)` back to the unscaled SDP:
    /// X_b = D X̃_b D and S_b = D⁻¹ S̃_b D⁻¹ (y, the linear part and the objectives are the
    /// same); the residuals stay those of the scaled solve until [`SdpSolution::evaluate`].
    /// A block index or a `d` of the wrong size leaves the solution unchanged.
    pub fn unscale_block(&mut self, b: usize, d: &[f64]) {
        let (Some(x), Some(s)) = (self.x_blocks.get_mut(b), self.s_blocks.get_mut(b)) else {
            return;
        };
        if x.nrows() != d.len() || s.nrows() != d.len() {
            return;
        }
        for j in 0..d.len() {
            for i in 0..d.len() {
                x[(i, j)] *= d[i] * d[j];
                s[(i, j)] /= d[i] * d[j];
            }
        }
    }

    /// Recomputes the objectives and residuals of the current point against `problem`.
    /// A malformed `problem` ([`SdpProblem::validate`]) or a point of other shapes than its
    /// ([`SdpSolution::check_shapes`]) is an error and leaves the solution unchanged.
    pub fn evaluate(&mut self, problem: &SdpProblem) -> Result<(), RelaxError> {
        problem.validate()?;
        self.evaluate_valid(problem)
    }

    /// [`Self::evaluate`] on a `problem` known to pass [`SdpProblem::validate`].
    pub(crate) fn evaluate_valid(&mut self, problem: &SdpProblem) -> Result<(), RelaxError> {
        self.evaluate_with(problem, &[])
    }

    /// [`Self::evaluate_valid`] given, for some blocks b, C_b − Σᵢ yᵢ A_{i,b} at this point's
    /// y as [`residuals`] forms it (a recovery that built S_b from it already has it; `None`
    /// or a missing entry is computed here).
    pub(crate) fn evaluate_with(
        &mut self,
        problem: &SdpProblem,
        dual: &[Option<Mat<f64>>],
    ) -> Result<(), RelaxError> {
        self.check_shapes(problem)?;
        self.primal_objective = problem.objective(&self.x_blocks, &self.x_lin);
        self.dual_objective = dual_objective(problem, &self.y);
        self.residuals =
            residuals_given(problem, self, self.primal_objective, self.dual_objective, dual);
        Ok(())
    }

    /// Checks that this point fits `problem`: one square X_b of the block's side per block, one
    /// multiplier per constraint and n_nonneg + n_free linear values; S_b and the linear
    /// slacks may be left out (read as zeros) but, where present, have the same shapes.
    pub fn check_shapes(&self, problem: &SdpProblem) -> Result<(), RelaxError> {
        let shape = |field: &str, expected: String, found: String| {
            Err(RelaxError::Shape { field: field.into(), expected, found })
        };
        let nb = problem.blocks.len();
        if self.x_blocks.len() != nb {
            return shape("x_blocks", format!("{nb} blocks"), format!("{}", self.x_blocks.len()));
        }
        if self.s_blocks.len() > nb {
            return shape(
                "s_blocks",
                format!("at most {nb} blocks"),
                format!("{}", self.s_blocks.len()),
            );
        }
        for (name, mats) in [("x_blocks", &self.x_blocks), ("s_blocks", &self.s_blocks)] {
            for (b, (m, &n)) in mats.iter().zip(&problem.blocks).enumerate() {
                if m.nrows() != n || m.ncols() != n {
                    return shape(
                        &format!("{name}[{b}]"),
                        format!("{n} × {n}"),
                        format!("{} × {}", m.nrows(), m.ncols()),
                    );
                }
            }
        }
        let nl = problem.n_lin();
        if self.x_lin.len() != nl {
            return shape("x_lin", format!("length {nl}"), format!("{}", self.x_lin.len()));
        }
        if self.s_lin.len() > problem.n_nonneg {
            return shape(
                "s_lin",
                format!("at most n_nonneg = {}", problem.n_nonneg),
                format!("{}", self.s_lin.len()),
            );
        }
        let m = problem.constraints.len();
        if self.y.len() != m {
            return shape(
                "y",
                format!("length {m} (one per constraint)"),
                format!("{}", self.y.len()),
            );
        }
        Ok(())
    }
}

/// An SDP backend.
pub trait SdpSolver {
    /// Solves `problem`. Errors are for malformed input; infeasibility and non-convergence
    /// are statuses.
    fn solve(&mut self, problem: &SdpProblem) -> Result<SdpSolution, RelaxError>;

    /// A short name for reports (`"native"`, `"clarabel"`).
    fn name(&self) -> &'static str;
}

/// Σᵢ (lᵢ max(yᵢ, 0) + uᵢ min(yᵢ, 0)) + offset (infinite sides contribute nothing).
pub fn dual_objective(problem: &SdpProblem, y: &[f64]) -> f64 {
    let mut d = problem.offset;
    for (con, &yi) in problem.constraints.iter().zip(y) {
        if yi > 0.0 && con.lower.is_finite() {
            d += con.lower * yi;
        } else if yi < 0.0 && con.upper.is_finite() {
            d += con.upper * yi;
        }
    }
    d
}

/// The residuals Rp, Rd, Rg of a solution (see [`Residuals`]); an error for a malformed
/// `problem` or a point of other shapes than its ([`SdpSolution::check_shapes`]).
pub fn residuals(problem: &SdpProblem, sol: &SdpSolution) -> Result<Residuals, RelaxError> {
    problem.validate()?;
    sol.check_shapes(problem)?;
    Ok(residuals_of(problem, sol))
}

/// [`residuals`] on a point whose shapes were checked.
fn residuals_of(problem: &SdpProblem, sol: &SdpSolution) -> Residuals {
    let p = problem.objective(&sol.x_blocks, &sol.x_lin);
    let d = dual_objective(problem, &sol.y);
    residuals_given(problem, sol, p, d, &[])
}

/// [`residuals_of`] with the objectives `p`, `d` of the point and, for some blocks, its
/// C_b − Σᵢ yᵢ A_{i,b} ([`SdpSolution::evaluate_with`]); the same operations in the same
/// order, so the same bits.
fn residuals_given(
    problem: &SdpProblem,
    sol: &SdpSolution,
    p: f64,
    d: f64,
    dual: &[Option<Mat<f64>>],
) -> Residuals {
    let mut viol2 = 0.0;
    let mut b2 = 0.0;
    for con in &problem.constraints {
        let v = con.eval(&sol.x_blocks, &sol.x_lin);
        let d = if v < con.lower {
            con.lower - v
        } else if v > con.upper {
            v - con.upper
        } else {
            0.0
        };
        viol2 += d * d;
        for side in [con.lower, con.upper] {
            if side.is_finite() {
                b2 += side * side;
            }
        }
    }
    let mut r2 = 0.0;
    let mut c2 = 0.0;
    for (b, &dim) in problem.blocks.iter().enumerate() {
        let c = problem.c_blocks[b].to_dense();
        let computed;
        let r = match dual.get(b) {
            Some(Some(r)) => r,
            _ => {
                computed = c_minus_adjoint(problem, b, &sol.y, c.clone());
                &computed
            }
        };
        for j in 0..dim {
            for i in 0..dim {
                let s = sol.s_blocks.get(b).map_or(0.0, |s| s[(i, j)]);
                r2 += (r[(i, j)] - s).powi(2);
                c2 += c[(i, j)].powi(2);
            }
        }
    }
    let mut rl = problem.c_lin.clone();
    for (con, &yi) in problem.constraints.iter().zip(&sol.y) {
        for &(k, v) in &con.a_lin {
            rl[k] -= yi * v;
        }
    }
    for (k, r) in rl.iter().enumerate() {
        let s = if k < problem.n_nonneg { sol.s_lin.get(k).copied().unwrap_or(0.0) } else { 0.0 };
        r2 += (r - s).powi(2);
        c2 += problem.c_lin[k].powi(2);
    }
    Residuals {
        primal: viol2.sqrt() / (1.0 + b2.sqrt()),
        dual: r2.sqrt() / (1.0 + c2.sqrt()),
        gap: (p - d).abs() / (1.0 + p.abs() + d.abs()),
    }
}

/// `c` − Σᵢ yᵢ A_{i,b} over the rows with a nonzero yᵢ and a nonempty matrix in block b, in
/// the order of the rows: the dual residual's matrix as [`residuals`] forms it, shared by the
/// recoveries so that the slack they build and the residual evaluated from it agree to the
/// bit. `c` must hold no −0 ([`SymMatrix::to_dense`]'s or zeros;
/// [`SymMatrix::add_scaled_to_clean`]).
pub(crate) fn c_minus_adjoint(problem: &SdpProblem, b: usize, y: &[f64], c: Mat<f64>) -> Mat<f64> {
    let mut r = c;
    for (con, &yi) in problem.constraints.iter().zip(y) {
        let a = &con.a_blocks[b];
        if a.is_empty() || yi == 0.0 {
            continue;
        }
        // r started from C's dense form (or zeros) and only ever gets additions: no −0.
        a.add_scaled_to_clean(&mut r, -yi);
    }
    r
}
