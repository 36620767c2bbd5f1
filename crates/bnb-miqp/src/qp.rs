//! [`DenseQp`]: a dense, warm-startable dual active-set solver for small strictly convex QPs.

use crate::error::{check_len, check_shape};
use crate::ldp::{Halt, LdpCore, NodeOutcome};
use crate::transform::{Factor, LdpRows, mat_rows};
use crate::{BnbError, QpSettings};
use faer::Mat;

/// A strictly convex QP:
/// minimize `½ xᵀ P x + qᵀ x` subject to `A_ineq x ≥ b_ineq` and `A_eq x = b_eq`.
///
/// `P` must be symmetric positive definite (n×n). Use a `0×n` matrix and an empty vector for
/// absent row blocks.
#[derive(Debug, Clone)]
pub struct QpProblem {
    /// Hessian `P`, n×n, symmetric positive definite.
    pub p: Mat<f64>,
    /// Linear term `q`, length n.
    pub q: Vec<f64>,
    /// Inequality rows `A_ineq`, m_ineq×n.
    pub a_ineq: Mat<f64>,
    /// Inequality right-hand side `b_ineq`, length m_ineq.
    pub b_ineq: Vec<f64>,
    /// Equality rows `A_eq`, m_eq×n.
    pub a_eq: Mat<f64>,
    /// Equality right-hand side `b_eq`, length m_eq.
    pub b_eq: Vec<f64>,
}

/// How a QP solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub enum QpStatus {
    /// Optimal within the tolerances.
    Optimal,
    /// The constraints are inconsistent (proven by an unbounded dual direction).
    Infeasible,
    /// [`QpSettings::max_iterations`] was reached.
    IterationLimit,
    /// The active rows are so nearly dependent that their multipliers, and with them the
    /// point, cannot be computed to [`QpSettings::feas_tol`], also after refactoring with
    /// larger dependence tolerances. No solution is returned: scale or regularize the rows.
    NumericalError,
}

/// Result of [`DenseQp::solve`].
#[derive(Debug, Clone)]
pub struct QpSolution {
    /// Outcome.
    pub status: QpStatus,
    /// Primal solution, length n (NaN unless optimal).
    pub x: Vec<f64>,
    /// `½ xᵀPx + qᵀx` at `x` (NaN unless optimal).
    pub objective: f64,
    /// Multipliers of the inequality rows (≥ 0), length m_ineq: `P x + q = A_ineqᵀ y_ineq +
    /// A_eqᵀ y_eq`.
    pub y_ineq: Vec<f64>,
    /// Multipliers of the equality rows (free sign), length m_eq.
    pub y_eq: Vec<f64>,
    /// Working-set changes in this solve.
    pub iterations: usize,
    /// Inequality rows in the final working set (active rows, independent), ascending.
    pub working_set: Vec<usize>,
}

/// Dense dual active-set QP solver (Goldfarb–Idnani type on the least-distance form, with
/// LDLᵀ updates of `K_WW`).
///
/// All factorizations that depend only on `P`, `A_ineq` and `A_eq` are done in
/// [`DenseQp::new`]; [`DenseQp::set_q`], [`DenseQp::set_b_ineq`] and [`DenseQp::set_b_eq`]
/// change the vectors. Each solve starts from a working set: the one given by
/// [`DenseQp::set_working_set`], else the previous solve's final one (so repeated solves with
/// slowly changing data are warm), else the equality rows only.
#[derive(Debug, Clone)]
pub struct DenseQp {
    n: usize,
    mi: usize,
    me: usize,
    factor: Factor,
    rows: LdpRows,
    core: LdpCore,
    /// Original rows `[A_ineq; A_eq]`, row-major.
    a: Vec<f64>,
    /// Original `P`, row-major.
    p: Vec<f64>,
    q: Vec<f64>,
    b: Vec<f64>,
    x0: Vec<f64>,
    d: Vec<f64>,
    y: Vec<f64>,
    warm: Vec<usize>,
    /// Refinement scratch: residuals and multiplier corrections in factor order.
    refine_r: Vec<f64>,
    /// Refinement scratch: the primal correction.
    refine_x: Vec<f64>,
    solution: QpSolution,
}

impl DenseQp {
    /// Validates and factors the problem.
    pub fn new(problem: &QpProblem, settings: QpSettings) -> Result<Self, BnbError> {
        settings.validate()?;
        let n = problem.p.nrows();
        check_shape("p", &problem.p, n, n)?;
        check_len("q", &problem.q, n)?;
        let mi = problem.a_ineq.nrows();
        check_shape("a_ineq", &problem.a_ineq, mi, n)?;
        check_len("b_ineq", &problem.b_ineq, mi)?;
        let me = problem.a_eq.nrows();
        check_shape("a_eq", &problem.a_eq, me, n)?;
        check_len("b_eq", &problem.b_eq, me)?;
        let factor = Factor::new("p", &problem.p)?;
        let mut all = mat_rows(&problem.a_ineq);
        all.extend(mat_rows(&problem.a_eq));
        let rows = LdpRows::new(&factor, &all);
        let m = mi + me;
        let core = LdpCore::new(
            &rows,
            m.min(n),
            settings.feas_tol,
            settings.dependence_tol,
            settings.max_iterations,
        );
        let a: Vec<f64> = all.iter().flatten().copied().collect();
        let p: Vec<f64> = mat_rows(&problem.p).into_iter().flatten().collect();
        let mut b = problem.b_ineq.clone();
        b.extend_from_slice(&problem.b_eq);
        Ok(Self {
            n,
            mi,
            me,
            factor,
            rows,
            core,
            a,
            p,
            q: problem.q.clone(),
            b,
            x0: vec![0.0; n],
            d: vec![0.0; m],
            y: vec![0.0; n],
            warm: Vec::with_capacity(m),
            refine_r: vec![0.0; m.min(n).max(1)],
            refine_x: vec![0.0; n],
            solution: QpSolution {
                status: QpStatus::IterationLimit,
                x: vec![f64::NAN; n],
                objective: f64::NAN,
                y_ineq: vec![0.0; mi],
                y_eq: vec![0.0; me],
                iterations: 0,
                working_set: Vec::with_capacity(mi),
            },
        })
    }

    /// `(n, m_ineq, m_eq)`.
    pub fn dims(&self) -> (usize, usize, usize) {
        (self.n, self.mi, self.me)
    }

    /// Replaces `q`.
    pub fn set_q(&mut self, q: &[f64]) -> Result<(), BnbError> {
        check_len("q", q, self.n)?;
        self.q.copy_from_slice(q);
        Ok(())
    }

    /// Replaces `b_ineq`.
    pub fn set_b_ineq(&mut self, b: &[f64]) -> Result<(), BnbError> {
        check_len("b_ineq", b, self.mi)?;
        self.b[..self.mi].copy_from_slice(b);
        Ok(())
    }

    /// Replaces `b_eq`.
    pub fn set_b_eq(&mut self, b: &[f64]) -> Result<(), BnbError> {
        check_len("b_eq", b, self.me)?;
        self.b[self.mi..].copy_from_slice(b);
        Ok(())
    }

    /// Sets the inequality rows the next solve starts from (a guess of the active set; rows
    /// that are dependent or have the wrong multiplier sign are dropped). `&[]` means cold.
    pub fn set_working_set(&mut self, rows: &[usize]) -> Result<(), BnbError> {
        if let Some(index) = rows.iter().position(|&r| r >= self.mi) {
            return Err(BnbError::InvalidWorkingSet { index, row: rows[index], rows: self.mi });
        }
        self.warm.clear();
        self.warm.extend_from_slice(rows);
        Ok(())
    }

    /// Solves the QP and returns the solution (also kept until the next solve).
    pub fn solve(&mut self) -> &QpSolution {
        let n = self.n;
        // x₀ = −P⁻¹ q, the unconstrained minimizer.
        self.x0.copy_from_slice(&self.q);
        self.factor.solve_l(&mut self.x0);
        self.factor.solve_lt(&mut self.x0);
        self.x0.iter_mut().for_each(|v| *v = -*v);
        let m = self.mi + self.me;
        for j in 0..m {
            let a = &self.a[j * n..(j + 1) * n];
            let ax: f64 = a.iter().zip(&self.x0).map(|(u, v)| u * v).sum();
            self.d[j] = self.rows.scale[j] * (self.b[j] - ax);
        }
        self.core.set_d(&self.d);
        self.core.clear_fixed();
        let it0 = self.core.iterations;
        let mi = self.mi;
        let feasible = match self.core.start_with_fixed(mi..m) {
            Ok(f) => f,
            Err(Halt::Unreliable) => {
                let out = self.core.recover(f64::INFINITY);
                return self.finish(out, it0);
            }
            Err(halt) => {
                return self.finish(halt.outcome(f64::NAN), it0);
            }
        };
        if !feasible {
            return self.finish(NodeOutcome::Infeasible, it0);
        }
        let warm = std::mem::take(&mut self.warm);
        self.core.warm_start(&warm);
        self.warm = warm;
        let out = self.core.solve(f64::INFINITY);
        self.finish(out, it0)
    }

    fn finish(&mut self, out: NodeOutcome, it0: usize) -> &QpSolution {
        let sol = &mut self.solution;
        sol.iterations = self.core.iterations - it0;
        sol.working_set.clear();
        sol.y_ineq.iter_mut().for_each(|v| *v = 0.0);
        sol.y_eq.iter_mut().for_each(|v| *v = 0.0);
        match out {
            NodeOutcome::Optimal(_) => {
                let (w, mu) = self.core.working_set();
                self.rows.primal(w, mu, &mut self.y);
                self.factor.solve_lt(&mut self.y);
                for i in 0..self.n {
                    sol.x[i] = self.x0[i] + self.y[i];
                }
                // One step of iterative refinement on the active rows, with residuals from
                // the original A and b: the least-distance form measures them relative to
                // x₀ = −P⁻¹q, so a large x₀ and a nearly dependent working set (a vertex
                // with large multipliers) leave them at ‖x₀‖·cond·ε, far above what the
                // conditioning of the active rows alone allows. K_WW Δμ = r_W, x += L⁻ᵀ M̂_Wᵀ Δμ.
                let n = self.n;
                let nw = w.len();
                let (mut rmax, mut xmax) = (0.0f64, 0.0f64);
                for (p, &j) in w.iter().enumerate() {
                    let a = &self.a[j * n..(j + 1) * n];
                    let ax: f64 = a.iter().zip(&sol.x).map(|(u, v)| u * v).sum();
                    let r = self.b[j] - ax;
                    rmax = rmax.max(r.abs());
                    self.refine_r[p] = self.rows.scale[j] * r;
                }
                sol.x.iter().for_each(|v| xmax = xmax.max(v.abs()));
                let refine = nw > 0 && rmax > 4.0 * f64::EPSILON * (1.0 + xmax);
                if refine {
                    self.core.solve_working(&mut self.refine_r[..nw]);
                    self.rows.primal(w, &self.refine_r[..nw], &mut self.refine_x);
                    self.factor.solve_lt(&mut self.refine_x);
                    for (x, dx) in sol.x.iter_mut().zip(&self.refine_x) {
                        *x += dx;
                    }
                }
                for (p, (&j, &m)) in w.iter().zip(mu).enumerate() {
                    let m = if refine { m + self.refine_r[p] } else { m };
                    // A refined multiplier of an inequality row may cross zero by rounding only.
                    let m = if j < self.mi { m.max(0.0) } else { m };
                    let y = m * self.rows.scale[j];
                    if j < self.mi {
                        sol.y_ineq[j] = y;
                        sol.working_set.push(j);
                    } else {
                        sol.y_eq[j - self.mi] = y;
                    }
                }
                sol.working_set.sort_unstable();
                sol.status = QpStatus::Optimal;
            }
            NodeOutcome::Infeasible => sol.status = QpStatus::Infeasible,
            NodeOutcome::IterationLimit(_) | NodeOutcome::BoundExceeded(_) => {
                sol.status = QpStatus::IterationLimit
            }
            NodeOutcome::Unreliable => sol.status = QpStatus::NumericalError,
        }
        if sol.status == QpStatus::Optimal {
            self.warm.clear();
            self.warm.extend_from_slice(&sol.working_set);
            let n = self.n;
            let mut f = 0.0;
            for i in 0..n {
                let pr: f64 =
                    self.p[i * n..(i + 1) * n].iter().zip(&sol.x).map(|(u, v)| u * v).sum();
                f += sol.x[i] * (0.5 * pr + self.q[i]);
            }
            sol.objective = f;
        } else {
            sol.x.iter_mut().for_each(|v| *v = f64::NAN);
            sol.objective = f64::NAN;
            self.warm.clear();
        }
        &self.solution
    }
}
