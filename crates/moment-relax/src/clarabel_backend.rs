//! The clarabel backend (`clarabel` feature): the same SDP through clarabel's PSD cones.
//!
//! Variables are svec(X_b) (upper triangle column by column, off-diagonals ×√2, so
//! svec(A)·svec(X) = tr(AX)) followed by the linear variables. Rows: a zero cone for the
//! equalities, a nonnegative cone for the one-sided rows and x ≥ 0, one PSD cone per block.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use faer::Mat;

use crate::error::RelaxError;
use crate::sdp::SdpProblem;
use crate::solver::{Residuals, SdpSolution, SdpSolver, SdpStatus};

/// Index of (i, j) in svec: upper triangle, column by column.
pub fn svec_index(i: usize, j: usize) -> usize {
    let (r, c) = if i <= j { (i, j) } else { (j, i) };
    c * (c + 1) / 2 + r
}

/// svec of a symmetric matrix (clarabel's convention).
pub fn svec(m: &Mat<f64>) -> Vec<f64> {
    let n = m.nrows();
    let mut v = vec![0.0; n * (n + 1) / 2];
    for c in 0..n {
        for r in 0..=c {
            v[svec_index(r, c)] =
                if r == c { m[(r, c)] } else { std::f64::consts::SQRT_2 * m[(r, c)] };
        }
    }
    v
}

/// The inverse of [`svec`].
pub fn smat(v: &[f64], n: usize) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| {
        let x = v[svec_index(i, j)];
        if i == j { x } else { x / std::f64::consts::SQRT_2 }
    })
}

/// Settings of [`ClarabelBackend`].
#[derive(Debug, Clone, PartialEq)]
pub struct ClarabelBackend {
    /// Iteration limit. Default 200.
    pub max_iter: u32,
    /// Relative gap and feasibility tolerance (clarabel's `tol_gap_rel`, `tol_feas`).
    /// Default 1e-8.
    pub tol: f64,
}

impl Default for ClarabelBackend {
    fn default() -> Self {
        Self { max_iter: 200, tol: 1e-8 }
    }
}

impl SdpSolver for ClarabelBackend {
    fn name(&self) -> &'static str {
        "clarabel"
    }

    fn solve(&mut self, problem: &SdpProblem) -> Result<SdpSolution, RelaxError> {
        let t0 = std::time::Instant::now();
        problem.validate()?;
        let offsets: Vec<usize> = problem
            .blocks
            .iter()
            .scan(0, |acc, &n| {
                let o = *acc;
                *acc += n * (n + 1) / 2;
                Some(o)
            })
            .collect();
        let nsv: usize = problem.blocks.iter().map(|n| n * (n + 1) / 2).sum();
        let nvar = nsv + problem.n_lin();
        let mut q = vec![0.0; nvar];
        for (b, c) in problem.c_blocks.iter().enumerate() {
            for (k, v) in svec(&c.to_dense()).into_iter().enumerate() {
                q[offsets[b] + k] = v;
            }
        }
        q[nsv..].copy_from_slice(&problem.c_lin);

        // Each constraint's coefficient row over the variables.
        let rows: Vec<Vec<(usize, f64)>> = problem
            .constraints
            .iter()
            .map(|con| {
                let mut row = Vec::new();
                for (b, a) in con.a_blocks.iter().enumerate() {
                    if a.is_empty() {
                        continue;
                    }
                    for (k, v) in svec(&a.to_dense()).into_iter().enumerate() {
                        if v != 0.0 {
                            row.push((offsets[b] + k, v));
                        }
                    }
                }
                for &(k, v) in &con.a_lin {
                    row.push((nsv + k, v));
                }
                row
            })
            .collect();
        let (mut ii, mut jj, mut vv, mut bvec) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut push_row = |coefs: &[(usize, f64)], sign: f64, rhs: f64, bvec: &mut Vec<f64>| {
            let r = bvec.len();
            for &(j, v) in coefs {
                ii.push(r);
                jj.push(j);
                vv.push(sign * v);
            }
            bvec.push(rhs);
        };
        // (constraint, kind) of each dual entry: 0 = equality, 1 = lower, 2 = upper.
        let mut meaning: Vec<(usize, u8)> = Vec::new();
        for (i, con) in problem.constraints.iter().enumerate() {
            if con.is_equality() {
                push_row(&rows[i], 1.0, con.lower, &mut bvec);
                meaning.push((i, 0));
            }
        }
        let n_eq = bvec.len();
        for (i, con) in problem.constraints.iter().enumerate() {
            if con.is_equality() {
                continue;
            }
            if con.lower.is_finite() {
                push_row(&rows[i], -1.0, -con.lower, &mut bvec);
                meaning.push((i, 1));
            }
            if con.upper.is_finite() {
                push_row(&rows[i], 1.0, con.upper, &mut bvec);
                meaning.push((i, 2));
            }
        }
        for k in 0..problem.n_nonneg {
            push_row(&[(nsv + k, 1.0)], -1.0, 0.0, &mut bvec);
        }
        let n_nn = bvec.len() - n_eq;
        let psd_start = bvec.len();
        for b in 0..problem.blocks.len() {
            let len = problem.blocks[b] * (problem.blocks[b] + 1) / 2;
            for k in 0..len {
                push_row(&[(offsets[b] + k, 1.0)], -1.0, 0.0, &mut bvec);
            }
        }
        let nrows = bvec.len();
        let a = CscMatrix::new_from_triplets(nrows, nvar, ii, jj, vv);
        let p = CscMatrix::zeros((nvar, nvar));
        let mut cones = Vec::new();
        if n_eq > 0 {
            cones.push(SupportedConeT::ZeroConeT(n_eq));
        }
        if n_nn > 0 {
            cones.push(SupportedConeT::NonnegativeConeT(n_nn));
        }
        for &n in &problem.blocks {
            if n > 0 {
                cones.push(SupportedConeT::PSDTriangleConeT(n));
            }
        }
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(self.max_iter)
            .tol_gap_rel(self.tol)
            .tol_gap_abs(self.tol)
            .tol_feas(self.tol)
            .build()
            .map_err(|e| RelaxError::Backend { backend: "clarabel", message: e.to_string() })?;
        let mut solver = DefaultSolver::new(&p, &q, &a, &bvec, &cones, settings)
            .map_err(|e| RelaxError::Backend { backend: "clarabel", message: format!("{e:?}") })?;
        solver.solve();
        let s = &solver.solution;
        let status = match s.status {
            SolverStatus::Solved => SdpStatus::Optimal,
            SolverStatus::AlmostSolved
            | SolverStatus::MaxIterations
            | SolverStatus::InsufficientProgress => SdpStatus::Inaccurate,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                SdpStatus::Infeasible
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                SdpStatus::Unbounded
            }
            _ => SdpStatus::Failed,
        };
        let x_blocks: Vec<Mat<f64>> =
            problem.blocks.iter().enumerate().map(|(b, &n)| smat(&s.x[offsets[b]..], n)).collect();
        let x_lin = s.x[nsv..].to_vec();
        let mut y = vec![0.0; problem.constraints.len()];
        for (r, &(i, kind)) in meaning.iter().enumerate() {
            let z = s.z[r];
            y[i] += if kind == 1 { z } else { -z };
        }
        let mut s_blocks = Vec::with_capacity(problem.blocks.len());
        let mut off = psd_start;
        for &n in &problem.blocks {
            s_blocks.push(smat(&s.z[off..], n));
            off += n * (n + 1) / 2;
        }
        let s_lin: Vec<f64> =
            (0..problem.n_nonneg).map(|k| s.z[psd_start - problem.n_nonneg + k]).collect();
        let mut sol = SdpSolution {
            status,
            x_blocks,
            x_lin,
            y,
            s_blocks,
            s_lin,
            primal_objective: f64::NAN,
            dual_objective: f64::NAN,
            iterations: s.iterations as usize,
            residuals: Residuals::default(),
            solve_time_s: 0.0,
        };
        sol.evaluate(problem)?;
        sol.solve_time_s = t0.elapsed().as_secs_f64();
        Ok(sol)
    }
}
