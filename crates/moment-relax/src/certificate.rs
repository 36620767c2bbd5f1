//! Rounding and certificates for a solved relaxation: candidates x̂, a safe lower bound,
//! the relative suboptimality η and the rank / flat-extension tests.

use faer::Side;
use serde::{Deserialize, Serialize};

use crate::error::RelaxError;
use crate::moment::{FlatExtension, MomentMatrix};
use crate::relax::Relaxation;
use crate::sdp::SdpProblem;
use crate::solver::{Residuals, SdpSolution, SdpStatus};

/// Options of [`Relaxation::certify`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CertifyOptions {
    /// Relative eigenvalue tolerance for ranks (λ > tol·λ_max counts). Default 1e-6. The
    /// tolerance actually used is max(rank_tol, √max(Rg, Rp)): an interior-point solution
    /// accurate to ε has spurious eigenvalues of order √ε, which must not count.
    pub rank_tol: f64,
    /// A candidate counts as feasible when its largest violation is ≤ this. Default 1e-6.
    pub feas_tol: f64,
    /// Override the trace bounds T_b of the safe lower bound (one per block; `None` entries
    /// keep the relaxation's own). Default: none.
    pub trace_bounds: Option<Vec<Option<f64>>>,
}

impl Default for CertifyOptions {
    fn default() -> Self {
        Self { rank_tol: 1e-6, feas_tol: 1e-6, trace_bounds: None }
    }
}

/// Where a candidate point comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CandidateSource {
    /// `v₁[1:]/v₁[0]` for the top eigenvector v₁ of the order-1 moment block.
    TopEigenvector,
    /// The first moments y_{xᵢ}.
    FirstMoments,
    /// An atom extracted from a flat moment matrix.
    Atom,
    /// The user's repair hook applied to the candidate with this index.
    Repaired(usize),
}

/// A rounded point with its objective and largest constraint violation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// Its origin.
    pub source: CandidateSource,
    /// The point.
    pub x: Vec<f64>,
    /// f(x).
    pub objective: f64,
    /// Largest violation of the POP's constraints at x.
    pub max_violation: f64,
}

/// A user hook that repairs a rounded point into a feasible one (e.g. a local NLP, or for
/// complementarity problems fixing the mode and solving the leaf QP). Closures
/// `Fn(&[f64]) -> Option<Vec<f64>>` implement it.
pub trait Repair {
    /// A repaired point, or None to keep the candidate as is.
    fn repair(&self, x: &[f64]) -> Option<Vec<f64>>;
}

impl<F: Fn(&[f64]) -> Option<Vec<f64>>> Repair for F {
    fn repair(&self, x: &[f64]) -> Option<Vec<f64>> {
        self(x)
    }
}

/// Everything the relaxation certifies about a POP.
#[derive(Debug, Clone)]
pub struct Certificate {
    /// Status of the SDP solve.
    pub status: SdpStatus,
    /// f*: the SDP's dual objective (None unless Optimal or Inaccurate).
    pub lower_bound: Option<f64>,
    /// bᵀy + Σ_b T_b·min(0, λ_min(C_b − Σᵢ yᵢA_{i,b})): valid whatever the accuracy of y,
    /// None when no trace bound is known (a variable without two finite bounds and no
    /// user-given T_b): the bound is then not certified.
    pub safe_lower_bound: Option<f64>,
    /// The SDP's primal objective.
    pub primal_objective: f64,
    /// Relative residuals of the SDP solution.
    pub residuals: Residuals,
    /// The moment block.
    pub moment_matrix: MomentMatrix,
    /// Eigenvalues of the order-1 block, descending.
    pub eigenvalues: Vec<f64>,
    /// Rank of the order-1 block (relative tolerance).
    pub rank: usize,
    /// λ₂/λ₁ of the order-1 block (0 for rank one).
    pub eig_ratio: f64,
    /// Every candidate tried.
    pub candidates: Vec<Candidate>,
    /// The chosen point x̂: the feasible candidate with the lowest objective (else the least
    /// violating one).
    pub x_hat: Vec<f64>,
    /// ρ̂ = f(x̂).
    pub objective_at_x: f64,
    /// Largest constraint violation at x̂.
    pub max_violation: f64,
    /// η = (ρ̂ − f*)/(1 + |f*| + |ρ̂|) with f* the safe bound when known, else the dual
    /// objective (None without a bound).
    pub eta: Option<f64>,
    /// The flat-extension test (order ≥ 2 only).
    pub flat_extension: Option<FlatExtension>,
}

impl Relaxation {
    /// The moment block of a solution.
    pub fn moment_matrix(&self, sol: &SdpSolution) -> Result<MomentMatrix, RelaxError> {
        let x = sol
            .x_blocks
            .first()
            .ok_or(RelaxError::NoSolution { what: "the solution has no PSD block" })?;
        if x.nrows() != self.basis().len() {
            return Err(RelaxError::Shape {
                field: "solution.x_blocks[0]".into(),
                expected: format!("side {}", self.basis().len()),
                found: format!("side {}", x.nrows()),
            });
        }
        Ok(MomentMatrix { basis: self.basis().to_vec(), matrix: x.clone() })
    }

    /// Rounds, repairs (when `repair` is given) and certifies a solution of this relaxation.
    pub fn certify(
        &self,
        sol: &SdpSolution,
        opts: &CertifyOptions,
        repair: Option<&dyn Repair>,
    ) -> Result<Certificate, RelaxError> {
        let pop = self.pop();
        let mm = self.moment_matrix(sol)?;
        let m1 = mm.order1();
        let eig = m1.self_adjoint_eigen(Side::Lower).map_err(|_| RelaxError::NoSolution {
            what: "the eigen-decomposition of the moment block did not converge",
        })?;
        let s = m1.nrows();
        let evals: Vec<f64> = (0..s).rev().map(|i| eig.S().column_vector()[i]).collect();
        let top = evals[0];
        let acc = sol.residuals.gap.max(sol.residuals.primal);
        let rank_tol = if acc.is_finite() { opts.rank_tol.max(acc.sqrt()) } else { opts.rank_tol };
        let rank =
            if top > 0.0 { evals.iter().filter(|&&l| l > rank_tol * top).count() } else { 0 };
        let eig_ratio = if s > 1 && top > 0.0 { evals[1].max(0.0) / top } else { 0.0 };

        let mut points: Vec<(CandidateSource, Vec<f64>)> = Vec::new();
        let v1: Vec<f64> = (0..s).map(|i| eig.U()[(i, s - 1)]).collect();
        if v1[0].abs() > 1e-12 {
            // For M₁ = [1; x][1; x]ᵀ, v₁ = ±[1; x]/‖[1; x]‖, so x = v₁[1:]/v₁[0].
            points.push((
                CandidateSource::TopEigenvector,
                v1[1..].iter().map(|v| v / v1[0]).collect(),
            ));
        }
        points.push((CandidateSource::FirstMoments, mm.first_moments()));
        let flat = if self.order() >= 2 {
            let dv = pop
                .inequalities
                .iter()
                .chain(&pop.equalities)
                .map(|g| g.degree().div_ceil(2))
                .max()
                .unwrap_or(1)
                .max(1);
            let fe = mm.flat_extension(dv, rank_tol);
            for a in &fe.atoms {
                points.push((CandidateSource::Atom, a.clone()));
            }
            Some(fe)
        } else {
            None
        };
        if let Some(rep) = repair {
            let base = points.len();
            for k in 0..base {
                if let Some(x) = rep.repair(&points[k].1).filter(|x| x.len() == pop.n) {
                    points.push((CandidateSource::Repaired(k), x));
                }
            }
        }
        let candidates: Vec<Candidate> = points
            .into_iter()
            .filter(|(_, x)| x.iter().all(|v| v.is_finite()))
            .map(|(source, x)| Candidate {
                objective: pop.objective.eval(&x),
                max_violation: pop.max_violation(&x),
                source,
                x,
            })
            .collect();
        let best = candidates
            .iter()
            .filter(|c| c.max_violation <= opts.feas_tol)
            .min_by(|a, b| a.objective.total_cmp(&b.objective))
            .or_else(|| {
                candidates.iter().min_by(|a, b| a.max_violation.total_cmp(&b.max_violation))
            });
        let (x_hat, rho, viol) = match best {
            Some(c) => (c.x.clone(), c.objective, c.max_violation),
            None => (vec![f64::NAN; pop.n], f64::NAN, f64::INFINITY),
        };
        let usable = matches!(sol.status, SdpStatus::Optimal | SdpStatus::Inaccurate);
        let lower_bound = usable.then_some(sol.dual_objective);
        let mut tb: Vec<Option<f64>> = self.trace_bounds().to_vec();
        if let Some(user) = &opts.trace_bounds {
            for (t, u) in tb.iter_mut().zip(user) {
                if u.is_some() {
                    *t = *u;
                }
            }
        }
        let safe_lower_bound =
            if usable { safe_lower_bound(self.sdp(), &sol.y, &tb) } else { None };
        let fstar = safe_lower_bound.or(lower_bound);
        let eta = fstar.map(|f| (rho - f) / (1.0 + f.abs() + rho.abs()));
        Ok(Certificate {
            status: sol.status,
            lower_bound,
            safe_lower_bound,
            primal_objective: sol.primal_objective,
            residuals: sol.residuals,
            moment_matrix: mm,
            eigenvalues: evals,
            rank,
            eig_ratio,
            candidates,
            x_hat,
            objective_at_x: rho,
            max_violation: viol,
            eta,
            flat_extension: flat,
        })
    }
}

/// A lower bound on the SDP's optimum valid for any multipliers y:
/// Σᵢ (lᵢ yᵢ⁺ − uᵢ yᵢ⁻) + offset + Σ_b T_b·min(0, λ_min(C_b − Σᵢ yᵢA_{i,b})), where T_b ≥ tr(X_b)
/// on the feasible set and y is first clipped to 0 on infinite sides. Returns None when a
/// needed T_b is unknown, or when the linear variables have a dual residual of the wrong
/// sign (nonnegative) or any residual (free), since those have no bound.
pub fn safe_lower_bound(
    problem: &SdpProblem,
    y: &[f64],
    trace_bounds: &[Option<f64>],
) -> Option<f64> {
    if y.len() != problem.constraints.len() {
        return None;
    }
    let yc: Vec<f64> = problem
        .constraints
        .iter()
        .zip(y)
        .map(|(c, &v)| {
            if (v > 0.0 && !c.lower.is_finite()) || (v < 0.0 && !c.upper.is_finite()) {
                0.0
            } else {
                v
            }
        })
        .collect();
    let mut lb = crate::solver::dual_objective(problem, &yc);
    for (b, &dim) in problem.blocks.iter().enumerate() {
        let mut z = problem.c_blocks[b].to_dense();
        for (con, &v) in problem.constraints.iter().zip(&yc) {
            let a = &con.a_blocks[b];
            if v == 0.0 || a.is_empty() {
                continue;
            }
            let ad = a.to_dense();
            for j in 0..dim {
                for i in 0..dim {
                    z[(i, j)] -= v * ad[(i, j)];
                }
            }
        }
        let lmin = if dim == 0 { 0.0 } else { z.self_adjoint_eigenvalues(Side::Lower).ok()?[0] };
        if lmin < 0.0 {
            lb += trace_bounds.get(b).copied().flatten()? * lmin;
        }
    }
    let mut rl = problem.c_lin.clone();
    for (con, &v) in problem.constraints.iter().zip(&yc) {
        for &(k, a) in &con.a_lin {
            rl[k] -= v * a;
        }
    }
    for (k, r) in rl.iter().enumerate() {
        if (k < problem.n_nonneg && *r < 0.0) || (k >= problem.n_nonneg && *r != 0.0) {
            return None;
        }
    }
    Some(lb)
}
