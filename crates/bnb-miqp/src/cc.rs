//! [`CcSolver`]: exact complementarity-constrained projection by branching on pairs.

use crate::error::{check_len, check_shape};
use crate::lcp::Lemke;
use crate::ldp::LdpCore;
use crate::solution::{BnbStatus, CcSolution, PairSide};
use crate::transform::{Factor, LdpRows, mat_rows};
use crate::tree::{PairTree, TreeStatus};
use crate::{BnbError, BnbSettings};
use faer::Mat;

/// A complementarity-constrained projection:
///
/// ```text
/// minimize   (v − z)ᵀ U (v − z)
/// subject to r(v) = A v + b ≥ 0                       (m rows)
///            r_i(v) · r_j(v) = 0  for (i, j) in pairs (disjoint row indices)
/// ```
///
/// `z` is given per solve. In C3, `v = δ = (x, λ, u)`, the rows are `λ ≥ 0` and
/// `w = E x + F λ + H u + c ≥ 0`, and the pairs are `(i, n_λ + i)`.
#[derive(Debug, Clone)]
pub struct CcProblem {
    /// Weight `U`, n×n symmetric positive definite (diagonal is the fast path).
    pub u: Mat<f64>,
    /// Row matrix `A`, m×n.
    pub a: Mat<f64>,
    /// Row offsets `b`, length m.
    pub b: Vec<f64>,
    /// Complementarity pairs of row indices; no row may appear twice.
    pub pairs: Vec<(usize, usize)>,
}

pub(crate) fn validate_problem(problem: &CcProblem) -> Result<(usize, usize), BnbError> {
    validate_problem_with(problem, &mut Vec::new())
}

/// [`validate_problem`] with a caller-owned scratch for the row marks (no allocation once
/// it has held m entries).
fn validate_problem_with(
    problem: &CcProblem,
    used: &mut Vec<bool>,
) -> Result<(usize, usize), BnbError> {
    let n = problem.u.nrows();
    check_shape("u", &problem.u, n, n)?;
    let m = problem.a.nrows();
    check_shape("a", &problem.a, m, n)?;
    check_len("b", &problem.b, m)?;
    used.clear();
    used.resize(m, false);
    for (index, &(i, j)) in problem.pairs.iter().enumerate() {
        let bad = |why| BnbError::InvalidPair { index, first: i, second: j, why };
        if i >= m || j >= m {
            return Err(bad("row index out of range (must be < number of rows of a)"));
        }
        if i == j {
            return Err(bad("a pair needs two different rows"));
        }
        if used[i] || used[j] {
            return Err(bad("a row appears in more than one pair"));
        }
        used[i] = true;
        used[j] = true;
    }
    Ok((n, m))
}

/// Structure for the LCP heuristic: pairs whose one row is `α v_k ≥ 0` (a unit row).
#[derive(Debug, Clone)]
struct LcpHeuristic {
    /// Per pair: the variable `k` of its unit row.
    var: Vec<usize>,
    /// Per pair: (unit row, other row).
    rows: Vec<(usize, usize)>,
    /// `F̃[p][q] = A[other_p][var_q]`, row-major.
    f: Vec<f64>,
    q: Vec<f64>,
    lemke: Lemke,
}

impl LcpHeuristic {
    fn detect(a: &[f64], b: &[f64], n: usize, pairs: &[(usize, usize)]) -> Option<Self> {
        let p = pairs.len();
        let mut h = Self {
            var: Vec::with_capacity(p),
            rows: Vec::with_capacity(p),
            f: vec![0.0; p * p],
            q: vec![0.0; p],
            lemke: Lemke::new(p),
        };
        h.refill(a, b, n, pairs).then_some(h)
    }

    /// Re-detects the structure for new data with the same number of pairs, reusing the
    /// buffers. Returns false when the pairs no longer have a unit row each.
    fn refill(&mut self, a: &[f64], b: &[f64], n: usize, pairs: &[(usize, usize)]) -> bool {
        let unit = |r: usize| -> Option<usize> {
            let row = &a[r * n..(r + 1) * n];
            let mut k = None;
            for (c, &v) in row.iter().enumerate() {
                if v != 0.0 {
                    if k.is_some() || v < 0.0 {
                        return None;
                    }
                    k = Some(c);
                }
            }
            if b[r] == 0.0 { k } else { None }
        };
        self.var.clear();
        self.rows.clear();
        for &(i, j) in pairs {
            let (k, unit_row, other) = match (unit(i), unit(j)) {
                (Some(k), _) => (k, i, j),
                (None, Some(k)) => (k, j, i),
                _ => return false,
            };
            if self.var.contains(&k) {
                return false;
            }
            self.var.push(k);
            self.rows.push((unit_row, other));
        }
        let p = pairs.len();
        for (pi, &(_, other)) in self.rows.iter().enumerate() {
            for (qi, &k) in self.var.iter().enumerate() {
                self.f[pi * p + qi] = a[other * n + k];
            }
        }
        true
    }

    /// Mode rows (the row held at zero per pair) from the LCP at `z`, or None.
    fn mode(&mut self, a: &[f64], b: &[f64], n: usize, z: &[f64], out: &mut [usize]) -> bool {
        for (pi, &(_, other)) in self.rows.iter().enumerate() {
            let row = &a[other * n..(other + 1) * n];
            let mut v = b[other];
            for (c, (&ac, &zc)) in row.iter().zip(z).enumerate() {
                if !self.var.contains(&c) {
                    v += ac * zc;
                }
            }
            self.q[pi] = v;
        }
        if !self.lemke.solve(&self.f, &self.q) {
            return false;
        }
        for (pi, &(unit_row, other)) in self.rows.iter().enumerate() {
            out[pi] = if self.lemke.lambda[pi] > 0.0 { other } else { unit_row };
        }
        true
    }
}

/// Exact solver of [`CcProblem`] for a sequence of `z` (branch and bound on pairs).
///
/// [`CcSolver::new`] factors `U = L Lᵀ` and forms the least-distance rows `M = A L⁻ᵀ`
/// (normalized) and `K = M Mᵀ`; each [`CcSolver::solve`] only computes `d = −(A z + b)`
/// (scaled) and searches. Node QPs are solved by the dual active-set method in the
/// multiplier space of `K`. Warm starts across calls (the previous call's root working set
/// and its mode as the first incumbent) suit C3, where one solver is reused for one knot over
/// the ADMM iterations with only `z` changing.
#[derive(Debug, Clone)]
pub struct CcSolver {
    n: usize,
    m: usize,
    settings: BnbSettings,
    factor: Factor,
    rows: LdpRows,
    /// `A`, `U` row-major; `b`.
    a: Vec<f64>,
    /// Nonzero columns of row j of `A`: `a_col[a_start[j]..a_start[j + 1]]` (the C3 rows
    /// are mostly zeros: `r = A z + b` then costs its nonzeros only).
    a_start: Vec<usize>,
    a_col: Vec<usize>,
    u: Vec<f64>,
    b: Vec<f64>,
    tree: PairTree,
    lcp: Option<LcpHeuristic>,
    d: Vec<f64>,
    y: Vec<f64>,
    mode_rows: Vec<usize>,
    lcp_rows: Vec<usize>,
    prev_mode: Vec<usize>,
    has_prev: bool,
    solution: CcSolution,
    /// Scratch of [`CcSolver::update`]: row marks, row norms, a second factor of `U`.
    row_used: Vec<bool>,
    norms: Vec<f64>,
    spare: Option<Factor>,
}

impl CcSolver {
    /// Validates the problem and settings and does all `z`-independent work.
    pub fn new(problem: &CcProblem, settings: BnbSettings) -> Result<Self, BnbError> {
        settings.validate()?;
        let (n, m) = validate_problem(problem)?;
        let factor = Factor::new("u", &problem.u)?;
        let arows = mat_rows(&problem.a);
        let rows = LdpRows::new(&factor, &arows);
        let a: Vec<f64> = arows.into_iter().flatten().collect();
        let u: Vec<f64> = mat_rows(&problem.u).into_iter().flatten().collect();
        let core = LdpCore::new(
            &rows,
            m.min(n),
            settings.feas_tol,
            settings.dependence_tol,
            settings.max_qp_iterations,
        );
        let np = problem.pairs.len();
        // User objective = 2 · ½‖y‖².
        let tree = PairTree::new(core, problem.pairs.clone(), Vec::new(), &settings, 2.0, 0.0);
        let lcp = if settings.lcp_heuristic {
            LcpHeuristic::detect(&a, &problem.b, n, &problem.pairs)
        } else {
            None
        };
        let mut solver = Self {
            n,
            m,
            factor,
            rows,
            a,
            u,
            b: problem.b.clone(),
            tree,
            lcp,
            d: vec![0.0; m],
            y: vec![0.0; n],
            mode_rows: vec![0; np],
            lcp_rows: vec![0; np],
            prev_mode: vec![0; np],
            has_prev: false,
            a_start: Vec::with_capacity(m + 1),
            a_col: Vec::with_capacity(m * n),
            solution: CcSolution::empty(n, np),
            row_used: Vec::with_capacity(m),
            norms: vec![0.0; m],
            spare: None,
            settings,
        };
        solver.refresh_pattern();
        Ok(solver)
    }

    /// Replaces the problem data by `problem`, which must have the same dimensions (n
    /// variables, m rows, the same number of pairs), reusing every buffer: the `z`-independent
    /// work of [`CcSolver::new`] is redone in place (the factor of `U` only when `U`
    /// changed), and nothing is allocated once a solver has seen a `U` of the same kind
    /// (diagonal or not). Use it when the data change between calls, as C3's projections do
    /// when the LCS is re-linearized; the result of every later solve equals that of a new
    /// solver on `problem`.
    ///
    /// The warm start is kept: the previous mode (or one given by
    /// [`set_warm_mode`](Self::set_warm_mode)) and the root working set are guesses that
    /// stay meaningful for the same rows, and they change only how fast the search closes.
    /// Call [`reset_warm_start`](Self::reset_warm_start) for a cold start.
    ///
    /// Errors: [`BnbError::Dimension`] (field `"u"`, `"a"` or `"pairs"`) when a dimension
    /// differs from the solver's; otherwise the errors of [`CcSolver::new`] for bad data
    /// (non-finite entries, malformed pairs, `U` not symmetric positive definite). Everything
    /// is checked before anything is replaced, so on an error the solver is unchanged.
    pub fn update(&mut self, problem: &CcProblem) -> Result<(), BnbError> {
        self.check_same_dims(problem)?;
        validate_problem_with(problem, &mut self.row_used)?;
        let (n, m) = (self.n, self.m);
        let u_same = (0..n).all(|r| (0..n).all(|c| self.u[r * n + c] == problem.u[(r, c)]));
        if !u_same {
            let mut f = self.spare.take().unwrap_or_else(|| self.factor.clone());
            f.refactor("u", &problem.u)?;
            std::mem::swap(&mut self.factor, &mut f);
            self.spare = Some(f);
            for r in 0..n {
                for c in 0..n {
                    self.u[r * n + c] = problem.u[(r, c)];
                }
            }
        }
        for r in 0..m {
            for c in 0..n {
                self.a[r * n + c] = problem.a[(r, c)];
            }
        }
        self.b.copy_from_slice(&problem.b);
        self.refresh_pattern();
        let a = &self.a;
        self.rows.refill(
            &self.factor,
            |j, r| r.copy_from_slice(&a[j * n..(j + 1) * n]),
            &mut self.norms,
        );
        self.tree.core.set_rows(&self.rows);
        self.tree.set_pairs(&problem.pairs);
        self.refresh_lcp(&problem.pairs);
        Ok(())
    }

    /// Takes the problem data of `other` (same dimensions), already factored there, instead
    /// of recomputing it: for several solvers on one problem, e.g. C3's knots sharing one
    /// LCS, update one with [`update`](Self::update) and copy it into the others. Settings
    /// and warm starts of `self` are kept. Does not allocate once the buffers have held data
    /// of the same kind.
    ///
    /// Errors with [`BnbError::Dimension`] when the dimensions (variables, rows, pairs)
    /// differ.
    pub fn copy_problem_from(&mut self, other: &CcSolver) -> Result<(), BnbError> {
        let dims = (self.n, self.m, self.tree.pairs().len());
        let theirs = (other.n, other.m, other.tree.pairs().len());
        if dims != theirs {
            return Err(BnbError::Dimension {
                field: "other",
                expected: format!("(variables, rows, pairs) = {dims:?}"),
                found: format!("{theirs:?}"),
            });
        }
        self.factor.copy_from(&other.factor);
        self.rows.copy_from(&other.rows);
        self.a.copy_from_slice(&other.a);
        self.a_start.clone_from(&other.a_start);
        self.a_col.clone_from(&other.a_col);
        self.u.copy_from_slice(&other.u);
        self.b.copy_from_slice(&other.b);
        self.tree.core.set_rows(&self.rows);
        self.tree.set_pairs(other.tree.pairs());
        if self.settings.lcp_heuristic {
            match (&mut self.lcp, &other.lcp) {
                (Some(mine), Some(theirs)) => {
                    mine.var.clone_from(&theirs.var);
                    mine.rows.clone_from(&theirs.rows);
                    mine.f.copy_from_slice(&theirs.f);
                }
                (mine, theirs) => mine.clone_from(theirs),
            }
        }
        Ok(())
    }

    /// Recomputes the nonzero pattern of the rows of `A` (within the reserved capacity).
    fn refresh_pattern(&mut self) {
        let n = self.n;
        self.a_start.clear();
        self.a_col.clear();
        for j in 0..self.m {
            self.a_start.push(self.a_col.len());
            let row = &self.a[j * n..(j + 1) * n];
            self.a_col.extend(row.iter().enumerate().filter(|(_, v)| **v != 0.0).map(|(c, _)| c));
        }
        self.a_start.push(self.a_col.len());
    }

    fn check_same_dims(&self, problem: &CcProblem) -> Result<(), BnbError> {
        let (u, a) = (&problem.u, &problem.a);
        let np = self.tree.pairs().len();
        if u.nrows() != self.n || u.ncols() != self.n {
            return Err(BnbError::Dimension {
                field: "u",
                expected: format!("{0}×{0} (the solver's dimension)", self.n),
                found: format!("{}×{}", u.nrows(), u.ncols()),
            });
        }
        if a.nrows() != self.m || a.ncols() != self.n {
            return Err(BnbError::Dimension {
                field: "a",
                expected: format!("{}×{} (the solver's dimensions)", self.m, self.n),
                found: format!("{}×{}", a.nrows(), a.ncols()),
            });
        }
        if problem.pairs.len() != np {
            return Err(BnbError::Dimension {
                field: "pairs",
                expected: format!("length {np} (the solver's number of pairs)"),
                found: format!("length {}", problem.pairs.len()),
            });
        }
        Ok(())
    }

    fn refresh_lcp(&mut self, pairs: &[(usize, usize)]) {
        if !self.settings.lcp_heuristic {
            return;
        }
        let n = self.n;
        let keep = match &mut self.lcp {
            Some(h) => h.refill(&self.a, &self.b, n, pairs),
            None => false,
        };
        if !keep {
            self.lcp = LcpHeuristic::detect(&self.a, &self.b, n, pairs);
        }
    }

    /// `(n, m)`: number of variables and of rows.
    pub fn dims(&self) -> (usize, usize) {
        (self.n, self.m)
    }

    /// Forgets the previous call's mode and root working set (the next solve is cold).
    pub fn reset_warm_start(&mut self) {
        self.has_prev = false;
        self.tree.forget_root();
    }

    /// Seeds the next [`solve`](Self::solve) with a mode: its leaf (each pair's side held
    /// at zero; [`PairSide::Both`] holds the first row) is the first incumbent tried, as the
    /// reference seeds Gurobi's `Start` with the previous MPC solve's binaries. It replaces
    /// the previous call's mode (the root working set is kept) and only changes how fast
    /// the search closes, never its optimum. Use it when the problem data changed and a
    /// new solver was built, e.g. from the `mode` of an earlier [`CcSolution`].
    ///
    /// Errors with [`BnbError::Dimension`] (field `"mode"`) when `mode.len()` is not the
    /// number of pairs. Ignored by a solver whose settings have `warm_start = false`.
    pub fn set_warm_mode(&mut self, mode: &[PairSide]) -> Result<(), BnbError> {
        let pairs = self.tree.pairs();
        if mode.len() != pairs.len() {
            return Err(BnbError::Dimension {
                field: "mode",
                expected: format!("length {} (one side per pair)", pairs.len()),
                found: format!("length {}", mode.len()),
            });
        }
        for (p, (&(i, j), side)) in pairs.iter().zip(mode).enumerate() {
            self.prev_mode[p] = if *side == PairSide::SecondZero { j } else { i };
        }
        self.has_prev = true;
        Ok(())
    }

    /// Projects `z`. Errors only for a `z` of the wrong length or with non-finite entries;
    /// infeasibility and limits are reported in [`CcSolution::status`].
    pub fn solve(&mut self, z: &[f64]) -> Result<&CcSolution, BnbError> {
        check_len("z", z, self.n)?;
        let (n, m) = (self.n, self.m);
        for j in 0..m {
            // Only the nonzeros: skipping exact zeros leaves every nonzero r unchanged.
            let row = &self.a[j * n..(j + 1) * n];
            let cols = &self.a_col[self.a_start[j]..self.a_start[j + 1]];
            let r: f64 = cols.iter().map(|&c| row[c] * z[c]).sum::<f64>() + self.b[j];
            self.d[j] = -self.rows.scale[j] * r;
        }
        let tree = &mut self.tree;
        tree.core.set_d(&self.d);
        tree.begin();
        let tol = tree.core.tol();
        let d = &self.d;
        // Early exit: z itself is feasible and complementary.
        if d.iter().all(|&dj| -dj >= -tol)
            && tree.pairs().iter().all(|&(i, j)| -d[i] <= tol || -d[j] <= tol)
        {
            let sol = &mut self.solution;
            sol.status = BnbStatus::Optimal;
            sol.v.copy_from_slice(z);
            sol.objective = 0.0;
            sol.lower_bound = 0.0;
            sol.nodes = 0;
            sol.qp_iterations = 0;
            sol.mode.clear();
            for (p, &(i, j)) in tree.pairs().iter().enumerate() {
                let (si, sj) = (-d[i], -d[j]);
                sol.mode.push(side(si, sj, tol));
                self.prev_mode[p] = if si <= sj { i } else { j };
            }
            self.has_prev = true;
            return Ok(&self.solution);
        }
        let warm = self.settings.warm_start;
        if warm && self.has_prev {
            tree.try_leaf(&self.prev_mode);
        }
        if self.settings.rounding_heuristic {
            for (p, &(i, j)) in tree.pairs().iter().enumerate() {
                self.mode_rows[p] = if -d[i] <= -d[j] { i } else { j };
            }
            if !(warm && self.has_prev && self.mode_rows == self.prev_mode) {
                tree.try_leaf(&self.mode_rows);
            }
        }
        if let Some(lcp) = &mut self.lcp {
            let rounding = self.settings.rounding_heuristic;
            if lcp.mode(&self.a, &self.b, n, z, &mut self.lcp_rows)
                && !(rounding && self.lcp_rows == self.mode_rows)
                && !(warm && self.has_prev && self.lcp_rows == self.prev_mode)
            {
                tree.try_leaf(&self.lcp_rows);
            }
        }
        let result = tree.run(warm);
        let sol = &mut self.solution;
        sol.nodes = tree.nodes;
        sol.qp_iterations = tree.core.iterations;
        sol.mode.clear();
        sol.status = match result.status {
            TreeStatus::Optimal => BnbStatus::Optimal,
            TreeStatus::Infeasible => BnbStatus::Infeasible,
            TreeStatus::NodeLimit => BnbStatus::NodeLimit,
            TreeStatus::Failed => BnbStatus::Failed,
        };
        if tree.inc_f.is_finite() {
            self.rows.primal(&tree.inc_w, &tree.inc_mu, &mut self.y);
            self.factor.solve_lt(&mut self.y);
            let diagonal = self.factor.is_diagonal();
            let mut obj = 0.0;
            for r in 0..n {
                sol.v[r] = z[r] + self.y[r];
                let urow = &self.u[r * n..(r + 1) * n];
                // A diagonal U: (U y)_r is its one nonzero term, exactly as the full sum.
                let ur: f64 = if diagonal {
                    urow[r] * self.y[r]
                } else {
                    urow.iter().zip(&self.y).map(|(a, b)| a * b).sum()
                };
                obj += self.y[r] * ur;
            }
            sol.objective = obj;
            sol.lower_bound = (2.0 * result.lower_bound).min(obj);
            let s = &tree.inc_s;
            for (p, &(i, j)) in tree.pairs().iter().enumerate() {
                sol.mode.push(side(s[i], s[j], tol));
                self.prev_mode[p] = if s[i] <= s[j] { i } else { j };
            }
            self.has_prev = true;
        } else {
            sol.v.iter_mut().for_each(|v| *v = f64::NAN);
            sol.objective = f64::INFINITY;
            sol.lower_bound = 2.0 * result.lower_bound;
        }
        Ok(&self.solution)
    }
}

fn side(si: f64, sj: f64, tol: f64) -> PairSide {
    match (si <= tol, sj <= tol) {
        (true, true) => PairSide::Both,
        (true, false) => PairSide::FirstZero,
        (false, true) => PairSide::SecondZero,
        (false, false) if si <= sj => PairSide::FirstZero,
        (false, false) => PairSide::SecondZero,
    }
}
