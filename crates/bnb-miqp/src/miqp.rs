//! [`MiqpSolver`]: branch and bound for convex MIQPs whose binaries appear in linear rows.

use crate::error::{check_len, check_shape};
use crate::ldp::LdpCore;
use crate::solution::BnbStatus;
use crate::transform::{Factor, LdpRows, mat_rows};
use crate::tree::{PairTree, TreeStatus};
use crate::{BnbError, BnbSettings};
use faer::Mat;
use serde::{Deserialize, Serialize};

/// A mixed-binary convex QP:
///
/// ```text
/// minimize   ½ xᵀ P x + qᵀ x
/// subject to A_ineq x ≥ b_ineq,  A_eq x = b_eq,  x_k ∈ {0, 1} for k in binaries
/// ```
///
/// `P` must be symmetric positive definite over all variables, binaries included (add a small
/// `ε (x_k − ½)²`, which is constant on binary points, if a binary has no cost; see
/// [`crate::BigMSolver`]). The relaxation replaces `x_k ∈ {0, 1}` by the rows `x_k ≥ 0`,
/// `1 − x_k ≥ 0`; branching holds one of them as an equality.
#[derive(Debug, Clone)]
pub struct Miqp {
    /// Hessian `P`, n×n symmetric positive definite.
    pub p: Mat<f64>,
    /// Linear term `q`, length n.
    pub q: Vec<f64>,
    /// Inequality rows, m_ineq×n.
    pub a_ineq: Mat<f64>,
    /// Inequality right-hand side, length m_ineq.
    pub b_ineq: Vec<f64>,
    /// Equality rows, m_eq×n.
    pub a_eq: Mat<f64>,
    /// Equality right-hand side, length m_eq.
    pub b_eq: Vec<f64>,
    /// Indices of the binary variables (distinct, `< n`).
    pub binaries: Vec<usize>,
}

/// Result of [`MiqpSolver::solve`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MiqpSolution {
    /// Outcome.
    pub status: BnbStatus,
    /// Best point found, length n (NaN if none).
    pub x: Vec<f64>,
    /// `½ xᵀPx + qᵀx` at `x` (+∞ if none).
    pub objective: f64,
    /// Proven lower bound on the optimum (+∞ when infeasible).
    pub lower_bound: f64,
    /// Node QPs solved.
    pub nodes: usize,
    /// Working-set changes summed over all node QPs.
    pub qp_iterations: usize,
}

/// Depth-first branch and bound for [`Miqp`], with node bounds, incumbent pruning,
/// early termination of node QPs and the gaps of [`BnbSettings`]. All factorizations are done
/// in [`MiqpSolver::new`]; [`MiqpSolver::set_q`] and [`MiqpSolver::set_b_ineq`] change data.
#[derive(Debug, Clone)]
pub struct MiqpSolver {
    n: usize,
    mi: usize,
    me: usize,
    nb: usize,
    warm: bool,
    factor: Factor,
    rows: LdpRows,
    /// All rows `[A_ineq; e_k (binary lower); −e_k (binary upper); A_eq]`, row-major.
    a: Vec<f64>,
    b: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
    tree: PairTree,
    x0: Vec<f64>,
    d: Vec<f64>,
    y: Vec<f64>,
    solution: MiqpSolution,
}

impl MiqpSolver {
    /// Validates and factors the problem.
    pub fn new(problem: &Miqp, settings: BnbSettings) -> Result<Self, BnbError> {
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
        let mut seen = vec![false; n];
        for (index, &k) in problem.binaries.iter().enumerate() {
            if k >= n {
                return Err(BnbError::InvalidBinary {
                    index,
                    variable: k,
                    why: "index out of range (must be < n)",
                });
            }
            if seen[k] {
                return Err(BnbError::InvalidBinary { index, variable: k, why: "listed twice" });
            }
            seen[k] = true;
        }
        let factor = Factor::new("p", &problem.p)?;
        let nb = problem.binaries.len();
        let mut all = mat_rows(&problem.a_ineq);
        let mut b = problem.b_ineq.clone();
        for (sign, rhs) in [(1.0, 0.0), (-1.0, -1.0)] {
            for &k in &problem.binaries {
                let mut r = vec![0.0; n];
                r[k] = sign;
                all.push(r);
                b.push(rhs);
            }
        }
        all.extend(mat_rows(&problem.a_eq));
        b.extend_from_slice(&problem.b_eq);
        let rows = LdpRows::new(&factor, &all);
        let m = all.len();
        let core = LdpCore::new(
            &rows,
            m.min(n),
            settings.feas_tol,
            settings.dependence_tol,
            settings.max_qp_iterations,
        );
        let pairs = (0..nb).map(|t| (mi + t, mi + nb + t)).collect();
        let eq_rows = (mi + 2 * nb..m).collect();
        let mut tree = PairTree::new(core, pairs, eq_rows, &settings, 1.0, 0.0);
        tree.set_strict(true);
        Ok(Self {
            n,
            mi,
            me,
            nb,
            warm: settings.warm_start,
            factor,
            rows,
            a: all.into_iter().flatten().collect(),
            b,
            p: mat_rows(&problem.p).into_iter().flatten().collect(),
            q: problem.q.clone(),
            tree,
            x0: vec![0.0; n],
            d: vec![0.0; m],
            y: vec![0.0; n],
            solution: MiqpSolution {
                status: BnbStatus::Failed,
                x: vec![f64::NAN; n],
                objective: f64::INFINITY,
                lower_bound: f64::NEG_INFINITY,
                nodes: 0,
                qp_iterations: 0,
            },
        })
    }

    /// `(n, m_ineq, m_eq, number of binaries)`.
    pub fn dims(&self) -> (usize, usize, usize, usize) {
        (self.n, self.mi, self.me, self.nb)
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
        let start = self.mi + 2 * self.nb;
        self.b[start..].copy_from_slice(b);
        Ok(())
    }

    /// Solves the MIQP (warm from the previous root working set if
    /// [`BnbSettings::warm_start`]).
    pub fn solve(&mut self) -> &MiqpSolution {
        let n = self.n;
        self.x0.copy_from_slice(&self.q);
        self.factor.solve_l(&mut self.x0);
        self.factor.solve_lt(&mut self.x0);
        self.x0.iter_mut().for_each(|v| *v = -*v);
        // ½x₀ᵀPx₀ + qᵀx₀ = ½ qᵀx₀ since P x₀ = −q.
        let beta = 0.5 * self.q.iter().zip(&self.x0).map(|(a, b)| a * b).sum::<f64>();
        for j in 0..self.d.len() {
            let ax: f64 = self.a[j * n..(j + 1) * n].iter().zip(&self.x0).map(|(a, b)| a * b).sum();
            self.d[j] = self.rows.scale[j] * (self.b[j] - ax);
        }
        let tree = &mut self.tree;
        tree.core.set_d(&self.d);
        tree.set_objective_map(1.0, beta);
        tree.begin();
        let result = tree.run(self.warm);
        let sol = &mut self.solution;
        sol.nodes = tree.nodes;
        sol.qp_iterations = tree.core.iterations;
        sol.status = match result.status {
            TreeStatus::Optimal => BnbStatus::Optimal,
            TreeStatus::Infeasible => BnbStatus::Infeasible,
            TreeStatus::NodeLimit => BnbStatus::NodeLimit,
            TreeStatus::Failed => BnbStatus::Failed,
        };
        if tree.inc_f.is_finite() {
            self.rows.primal(&tree.inc_w, &tree.inc_mu, &mut self.y);
            self.factor.solve_lt(&mut self.y);
            let mut f = 0.0;
            for i in 0..n {
                sol.x[i] = self.x0[i] + self.y[i];
            }
            for i in 0..n {
                let pr: f64 =
                    self.p[i * n..(i + 1) * n].iter().zip(&sol.x).map(|(a, b)| a * b).sum();
                f += sol.x[i] * (0.5 * pr + self.q[i]);
            }
            sol.objective = f;
            sol.lower_bound = (result.lower_bound + beta).min(f);
        } else {
            sol.x.iter_mut().for_each(|v| *v = f64::NAN);
            sol.objective = f64::INFINITY;
            sol.lower_bound = result.lower_bound + beta;
        }
        &self.solution
    }
}
