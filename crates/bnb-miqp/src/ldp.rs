//! Dual active-set method (Goldfarb–Idnani type) for the least-distance problem
//!
//! ```text
//! minimize ½‖y‖²  subject to  M_j y ≥ d_j (free rows),  M_j y = d_j (fixed rows),
//! ```
//!
//! run entirely in the multiplier space of `K = M Mᵀ`: for a working set W the stationary
//! multipliers solve `K_WW μ_W = d_W`, the point is `y = M_Wᵀ μ_W`, the slacks are
//! `s = K_{:,W} μ_W − d`, and the dual value `½ μ_Wᵀ d_W` rises monotonically. That value is a
//! valid lower bound on the node optimum at every dual-feasible stationary point, which is what
//! lets the branch and bound stop a node QP early ("bound exceeded").
//!
//! Rows are assumed normalized (`K_jj = 1`, or `0` for a row that is identically zero, whose
//! slack is then the constant `−d_j`). Linearly dependent rows never enter the factor: adding
//! one moves along the dual null direction instead, which either frees a blocking row or proves
//! the node infeasible. All buffers are sized in [`LdpCore::new`]; nothing here allocates.

use crate::ldl::Ldl;
use crate::transform::LdpRows;

/// Marker for "row not in the working set".
pub(crate) const NONE: usize = usize::MAX;

/// How a node QP ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum NodeOutcome {
    /// Optimal; the value is `½‖y‖²`.
    Optimal(f64),
    /// Primal infeasible (the dual is unbounded along a null direction).
    Infeasible,
    /// The dual value reached the given bound; the value is that (valid) lower bound.
    BoundExceeded(f64),
    /// Iteration cap hit; the value is the last dual value, which is no bound on the node
    /// (the walk stopped between stationary points).
    IterationLimit(f64),
    /// The stationary point of the final working set could not be computed to the
    /// feasibility tolerance, also after refactoring it from scratch with larger dependence
    /// tolerances: the multipliers are so large (a nearly dependent working set) that
    /// rounding alone exceeds the tolerance. Neither the point nor the dual value is usable.
    Unreliable,
}

/// Dependence tolerances of the fresh restarts of a node whose stationary point was not
/// accurate, as multiples of the configured one: the first only refactors (the factor
/// drifted through its updates), the others also treat more nearly dependent rows as
/// dependent (their pivots were above the tolerance by rounding only).
const RESTART_DEP_SCALES: [f64; 3] = [1.0, 1e3, 1e6];

/// Why a working-set walk stopped before a result.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Halt {
    /// The iteration cap was hit.
    IterationLimit,
    /// A dual ray was found whose certificate does not hold to the tolerance (see
    /// [`LdpCore::ray_proves_infeasible`]): rounding, not the data, ended the walk.
    Unreliable,
}

/// A saved working set with its factor and multipliers (one per B&B depth).
#[derive(Debug, Clone)]
pub(crate) struct Snapshot {
    w: Vec<usize>,
    mu: Vec<f64>,
    ldl: Ldl,
}

impl Halt {
    /// The node outcome of a walk that halted with dual value `f` (a valid bound at an
    /// iteration limit).
    pub(crate) fn outcome(self, f: f64) -> NodeOutcome {
        match self {
            Halt::IterationLimit => NodeOutcome::IterationLimit(f),
            Halt::Unreliable => NodeOutcome::Unreliable,
        }
    }
}

impl Snapshot {
    pub(crate) fn new(cap: usize) -> Self {
        Self { w: vec![NONE; cap], mu: vec![0.0; cap], ldl: Ldl::new(cap) }
    }
}

/// Working state of the dual active-set method on fixed `K` with a changeable `d`.
#[derive(Debug, Clone)]
pub(crate) struct LdpCore {
    /// Number of rows m.
    m: usize,
    /// `K = M Mᵀ`, m×m row-major (rows of M normalized).
    k: Vec<f64>,
    /// `M`, m×n row-major: the rows themselves, for the dual-ray certificates, whose
    /// `Mᵀr` the Gram form only gives to √ε.
    mrows: Vec<f64>,
    /// Dimension n of y.
    ny: usize,
    /// Scratch of length n: `Mᵀr`.
    ray: Vec<f64>,
    /// `max(1, ‖d‖∞)`.
    d_scale: f64,
    /// Right-hand side d (length m).
    d: Vec<f64>,
    /// Absolute feasibility tolerance for the current d.
    tol: f64,
    /// Relative feasibility tolerance (scaled by `max(1, ‖d‖∞)` in [`LdpCore::set_d`]).
    feas_tol: f64,
    /// Linear-dependence tolerance on LDLᵀ pivots.
    dep_tol: f64,
    /// Iteration cap per [`LdpCore::solve`] call.
    max_iter: usize,
    /// Factor of K_WW.
    ldl: Ldl,
    /// Working set rows in factor order (first `ldl.len()` entries valid).
    w: Vec<usize>,
    /// Row → position in `w`, or [`NONE`].
    pos: Vec<usize>,
    /// Multipliers by position.
    mu: Vec<f64>,
    /// Row is an equality at the current node (sign-free multiplier, never removed).
    fixed: Vec<bool>,
    /// Slacks `s = K_{:,W} μ_W − d` at the last stationary point (length m).
    s: Vec<f64>,
    /// Scratch: stationary multipliers of the trial working set.
    mu_plus: Vec<f64>,
    /// Scratch: column `K_W,j`.
    kcol: Vec<f64>,
    /// Scratch: null direction.
    dir: Vec<f64>,
    /// Iterations (working-set changes) of the current solve.
    node_iter: usize,
    /// Iterations accumulated since the last [`LdpCore::take_iterations`].
    pub(crate) iterations: usize,
    /// Scratch of the restarts: the fixed rows (capacity m).
    fixed_rows: Vec<usize>,
    /// max |K_{j,W} μ_W − d_j| over the working set at the last [`Self::compute_slacks`].
    w_resid: f64,
}

impl LdpCore {
    /// `rows` holds `M` (normalized rows) and `K = M Mᵀ`; `cap` bounds |W| (use
    /// `min(m, n)`: independent rows in Rⁿ).
    pub(crate) fn new(
        rows: &LdpRows,
        cap: usize,
        feas_tol: f64,
        dep_tol: f64,
        max_iter: usize,
    ) -> Self {
        let m = rows.scale.len();
        let ny = rows.n;
        debug_assert_eq!(rows.k.len(), m * m);
        let cap = cap.max(1);
        Self {
            m,
            k: rows.k.clone(),
            mrows: rows.mhat.clone(),
            ny,
            ray: vec![0.0; ny],
            d_scale: 1.0,
            d: vec![0.0; m],
            tol: feas_tol,
            feas_tol,
            dep_tol,
            max_iter,
            ldl: Ldl::new(cap),
            w: vec![NONE; cap],
            pos: vec![NONE; m],
            mu: vec![0.0; cap],
            fixed: vec![false; m],
            s: vec![0.0; m],
            mu_plus: vec![0.0; cap],
            kcol: vec![0.0; cap],
            dir: vec![0.0; cap],
            node_iter: 0,
            iterations: 0,
            fixed_rows: Vec::with_capacity(m),
            w_resid: 0.0,
        }
    }

    pub(crate) fn rows(&self) -> usize {
        self.m
    }

    /// Replaces `M` and `K` (same shape, rows normalized) without allocating. The working
    /// set is left as is; every solve starts from [`LdpCore::start_with_fixed`], which
    /// refactors it.
    pub(crate) fn set_rows(&mut self, rows: &LdpRows) {
        self.k.copy_from_slice(&rows.k);
        self.mrows.copy_from_slice(&rows.mhat);
        self.ldl.forget_rhs();
    }

    pub(crate) fn capacity(&self) -> usize {
        self.ldl.capacity()
    }

    pub(crate) fn kdiag(&self, j: usize) -> f64 {
        self.k[j * self.m + j]
    }

    /// Sets the right-hand side; the feasibility tolerance becomes `feas_tol·max(1, ‖d‖∞)`.
    pub(crate) fn set_d(&mut self, d: &[f64]) {
        self.d.copy_from_slice(d);
        self.ldl.forget_rhs();
        let scale = d.iter().fold(1.0f64, |a, v| a.max(v.abs()));
        self.d_scale = scale;
        self.tol = self.feas_tol * scale;
    }

    pub(crate) fn tol(&self) -> f64 {
        self.tol
    }

    /// Slacks at the last stationary point.
    pub(crate) fn slacks(&self) -> &[f64] {
        &self.s
    }

    /// Working set (rows in factor order) and multipliers.
    pub(crate) fn working_set(&self) -> (&[usize], &[f64]) {
        let n = self.ldl.len();
        (&self.w[..n], &self.mu[..n])
    }

    /// Solves `K_WW x = r` in place with the working set's factor (r in factor order, length
    /// |W|).
    pub(crate) fn solve_working(&self, r: &mut [f64]) {
        self.ldl.solve_in_place(r);
    }

    pub(crate) fn is_fixed(&self, j: usize) -> bool {
        self.fixed[j]
    }

    pub(crate) fn in_working_set(&self, j: usize) -> bool {
        self.pos[j] != NONE
    }

    pub(crate) fn set_fixed(&mut self, j: usize, value: bool) {
        self.fixed[j] = value;
    }

    pub(crate) fn clear_fixed(&mut self) {
        self.fixed.iter_mut().for_each(|f| *f = false);
    }

    /// Empties the working set (μ = 0, y = 0).
    pub(crate) fn clear(&mut self) {
        for &j in &self.w[..self.ldl.len()] {
            self.pos[j] = NONE;
        }
        self.ldl.clear();
        self.node_iter = 0;
    }

    pub(crate) fn save(&self, snap: &mut Snapshot) {
        let n = self.ldl.len();
        snap.w[..n].copy_from_slice(&self.w[..n]);
        snap.mu[..n].copy_from_slice(&self.mu[..n]);
        snap.ldl.copy_from(&self.ldl);
    }

    pub(crate) fn restore(&mut self, snap: &Snapshot) {
        self.clear();
        let n = snap.ldl.len();
        self.w[..n].copy_from_slice(&snap.w[..n]);
        self.mu[..n].copy_from_slice(&snap.mu[..n]);
        self.ldl.copy_from(&snap.ldl);
        for (p, &j) in self.w[..n].iter().enumerate() {
            self.pos[j] = p;
        }
    }

    fn slack_of(&self, j: usize) -> f64 {
        let row = &self.k[j * self.m..(j + 1) * self.m];
        let n = self.ldl.len();
        let mut s = -self.d[j];
        for p in 0..n {
            s += row[self.w[p]] * self.mu[p];
        }
        s
    }

    fn compute_slacks(&mut self) {
        let n = self.ldl.len();
        crate::simd::slacks(&mut self.s, &self.d, &self.k, &self.w[..n], &self.mu[..n]);
        // The working-set rows come out of the same sums: their slacks are the residuals of
        // K_WW μ_W = d_W, kept for [`Self::accurate`] before they are taken as zero.
        let mut resid = 0.0f64;
        for p in 0..n {
            let j = self.w[p];
            resid = resid.max(self.s[j].abs());
            self.s[j] = 0.0;
        }
        self.w_resid = resid;
    }

    fn dual_value(&self) -> f64 {
        let mut f = 0.0;
        for p in 0..self.ldl.len() {
            f += self.mu[p] * self.d[self.w[p]];
        }
        0.5 * f
    }

    fn fill_kcol(&mut self, j: usize) {
        let row = &self.k[j * self.m..(j + 1) * self.m];
        for p in 0..self.ldl.len() {
            self.kcol[p] = row[self.w[p]];
        }
    }

    fn remove_at(&mut self, p: usize) {
        let n = self.ldl.len();
        self.ldl.remove(p);
        self.pos[self.w[p]] = NONE;
        for q in p + 1..n {
            self.w[q - 1] = self.w[q];
            self.mu[q - 1] = self.mu[q];
            self.pos[self.w[q - 1]] = q - 1;
        }
    }

    /// Appends row j to the working set W with multiplier `mu` when its column is independent
    /// of W's; false (W unchanged) when it is dependent.
    #[inline]
    fn try_push_row(&mut self, j: usize, mu: f64) -> bool {
        let n = self.ldl.len();
        self.fill_kcol(j);
        let kjj = self.k[j * self.m + j];
        if !self.ldl.try_append(&self.kcol[..n], kjj, self.dep_tol) {
            return false;
        }
        self.w[n] = j;
        self.mu[n] = mu;
        self.pos[j] = n;
        true
    }

    /// Adds row `j` to the working set starting from a stationary dual-feasible point and
    /// walks to the stationary point of the enlarged set. Returns false if the node is proven
    /// infeasible. A fixed row that is dependent on W and already satisfied is left out
    /// (it is implied) and true is returned.
    pub(crate) fn add_row(&mut self, j: usize) -> Result<bool, Halt> {
        let sj = self.slack_of(j);
        let fixed = self.fixed[j];
        // Sign of the multiplier's move: an equality above its value is pushed down.
        let sigma = if fixed && sj > 0.0 { -1.0 } else { 1.0 };
        let mut mu_j = 0.0;
        loop {
            if self.try_push_row(j, mu_j) {
                break;
            }
            let n = self.ldl.len();
            if fixed && sj.abs() <= self.tol && mu_j == 0.0 {
                return Ok(true);
            }
            // Null direction: p_W = −σ K_WW⁻¹ K_W,j, p_j = σ keeps y and raises the dual value
            // at rate |s_j|; the first free multiplier to reach zero leaves W.
            self.ldl.dependent_direction(&mut self.dir);
            let mut t = f64::INFINITY;
            let mut block = NONE;
            for p in 0..n {
                let dp = -sigma * self.dir[p];
                self.dir[p] = dp;
                if !self.fixed[self.w[p]] && dp < -1e-14 {
                    let r = -self.mu[p] / dp;
                    if r < t {
                        t = r;
                        block = p;
                    }
                }
            }
            if block == NONE {
                return if self.ray_proves_infeasible(j, sigma) {
                    Ok(false)
                } else {
                    Err(Halt::Unreliable)
                };
            }
            for p in 0..n {
                self.mu[p] += t * self.dir[p];
            }
            self.mu[block] = 0.0;
            mu_j += t * sigma;
            self.remove_at(block);
            self.bump()?;
        }
        self.step_to_stationary()?;
        Ok(true)
    }

    fn bump(&mut self) -> Result<(), Halt> {
        self.node_iter += 1;
        self.iterations += 1;
        if self.node_iter > self.max_iter { Err(Halt::IterationLimit) } else { Ok(()) }
    }

    /// Checks the dual ray `r` of a dependent row j, `r_W = dir` (already signed) and
    /// `r_j = σ`, as a Farkas certificate: with `r ≥ 0` on the inequality rows, every
    /// feasible y has `rᵀd ≤ rᵀM y ≤ ‖Mᵀr‖ ‖y‖`, so `‖y‖ ≥ rᵀd / ‖Mᵀr‖`. The node is
    /// reported infeasible only when that distance exceeds `max(1, ‖d‖∞) / feas_tol`:
    /// nothing within the data's reach, to the tolerance, is feasible. `Mᵀr` is formed from
    /// the rows (its rounding, about `ε Σ|r|`, is added): the Gram form would give it to √ε
    /// only. A ray from a row that is dependent by rounding only, with the other rows nearly
    /// dependent, fails this test.
    fn ray_proves_infeasible(&mut self, j: usize, sigma: f64) -> bool {
        let n = self.ldl.len();
        let ny = self.ny;
        self.ray.iter_mut().for_each(|v| *v = 0.0);
        let mut rd = 0.0;
        let mut r_sum = 0.0;
        let rows = std::iter::once((j, sigma)).chain((0..n).map(|p| (self.w[p], self.dir[p])));
        for (row, r) in rows {
            // The ratio test lets free entries down to −1e-14: a certificate needs r ≥ 0.
            let r = if self.fixed[row] || row == j { r } else { r.max(0.0) };
            rd += r * self.d[row];
            r_sum += r.abs();
            let m = &self.mrows[row * ny..(row + 1) * ny];
            self.ray.iter_mut().zip(m).for_each(|(v, a)| *v += r * a);
        }
        let norm = self.ray.iter().map(|v| v * v).sum::<f64>().sqrt();
        let e = norm + 2.0 * f64::EPSILON * r_sum;
        rd > 0.0 && rd * self.feas_tol >= e * self.d_scale
    }

    /// From a dual-feasible μ on W, moves toward the stationary point of W, dropping free rows
    /// whose multiplier would turn negative, until the stationary point is dual feasible.
    fn step_to_stationary(&mut self) -> Result<(), Halt> {
        loop {
            let n = self.ldl.len();
            for p in 0..n {
                self.mu_plus[p] = self.d[self.w[p]];
            }
            self.ldl.solve_cached(&mut self.mu_plus[..n]);
            let scale = self.mu_plus[..n].iter().fold(1.0f64, |a, v| a.max(v.abs()));
            let neg = -1e-14 * scale;
            let mut t = 1.0;
            let mut block = NONE;
            for p in 0..n {
                let mp = self.mu_plus[p];
                if mp < neg && !self.fixed[self.w[p]] {
                    let m0 = self.mu[p].max(0.0);
                    let r = m0 / (m0 - mp);
                    if r < t {
                        t = r;
                        block = p;
                    }
                }
            }
            if block == NONE {
                for p in 0..n {
                    let mp = self.mu_plus[p];
                    self.mu[p] = if self.fixed[self.w[p]] { mp } else { mp.max(0.0) };
                }
                return Ok(());
            }
            for p in 0..n {
                self.mu[p] += t * (self.mu_plus[p] - self.mu[p]);
            }
            self.mu[block] = 0.0;
            self.remove_at(block);
            self.bump()?;
        }
    }

    /// Starts a node with equality rows `fixed_rows` (also marked fixed) from an empty
    /// working set. Returns false if they are inconsistent.
    ///
    /// With only equality rows in W no multiplier can block (their signs are free), so the
    /// stationary point of each intermediate working set is never used except to test a
    /// dependent row: the rows are appended to the factor and μ is solved for once at the
    /// end, or before a dependent row. This is the same arithmetic as adding the rows one by
    /// one with [`LdpCore::add_row`] (the last solve uses the same factor and right-hand
    /// side), minus one solve per row.
    pub(crate) fn start_with_fixed(
        &mut self,
        fixed_rows: impl Iterator<Item = usize>,
    ) -> Result<bool, Halt> {
        self.clear();
        let mut stale = false;
        for j in fixed_rows {
            self.fixed[j] = true;
            if self.try_push_row(j, 0.0) {
                stale = true;
                continue;
            }
            if stale {
                self.stationary_fixed();
                stale = false;
            }
            // A dependent equality is implied when W already satisfies it; otherwise the
            // null direction has no free multiplier to stop it: the rows are inconsistent,
            // if the ray says so to the tolerance.
            let sj = self.slack_of(j);
            if sj.abs() > self.tol {
                let sigma = if sj > 0.0 { -1.0 } else { 1.0 };
                let n = self.ldl.len();
                self.ldl.dependent_direction(&mut self.dir);
                self.dir[..n].iter_mut().for_each(|v| *v *= -sigma);
                return if self.ray_proves_infeasible(j, sigma) {
                    Ok(false)
                } else {
                    Err(Halt::Unreliable)
                };
            }
        }
        if stale {
            self.stationary_fixed();
        }
        Ok(true)
    }

    /// μ ← K_WW⁻¹ d_W, the stationary point of a working set of equality rows only.
    fn stationary_fixed(&mut self) {
        let n = self.ldl.len();
        for p in 0..n {
            self.mu_plus[p] = self.d[self.w[p]];
        }
        self.ldl.solve_cached(&mut self.mu_plus[..n]);
        self.mu[..n].copy_from_slice(&self.mu_plus[..n]);
    }

    /// Adds the free rows of a guessed working set (skipping dependent ones), then drops the
    /// most negative free multiplier until the stationary point is dual feasible.
    pub(crate) fn warm_start(&mut self, rows: &[usize]) {
        for &j in rows {
            let n = self.ldl.len();
            if j >= self.m || self.pos[j] != NONE || self.fixed[j] || n == self.ldl.capacity() {
                continue;
            }
            // A dependent row is skipped.
            self.try_push_row(j, 0.0);
        }
        loop {
            let n = self.ldl.len();
            for p in 0..n {
                self.mu_plus[p] = self.d[self.w[p]];
            }
            self.ldl.solve_cached(&mut self.mu_plus[..n]);
            let mut worst = 0.0;
            let mut block = NONE;
            for p in 0..n {
                if !self.fixed[self.w[p]] && self.mu_plus[p] < worst {
                    worst = self.mu_plus[p];
                    block = p;
                }
            }
            if block == NONE {
                self.mu[..n].copy_from_slice(&self.mu_plus[..n]);
                return;
            }
            self.remove_at(block);
        }
    }

    /// Runs the dual active-set iteration from the current stationary dual-feasible point.
    /// Stops early with [`NodeOutcome::BoundExceeded`] once the dual value is `≥ bound`.
    ///
    /// An optimal or bound-exceeding end is accepted only when its stationary point is
    /// accurate ([`Self::accurate`]); otherwise the node is restarted from its fixed rows
    /// with a fresh factor, at the dependence tolerances of [`RESTART_DEP_SCALES`], and
    /// [`NodeOutcome::Unreliable`] is returned when none of them gives an accurate end.
    pub(crate) fn solve(&mut self, bound: f64) -> NodeOutcome {
        let out = self.solve_once(bound);
        self.checked(out, bound)
    }

    /// The restarts of [`Self::solve`] for a node whose start was [`Halt::Unreliable`].
    pub(crate) fn recover(&mut self, bound: f64) -> NodeOutcome {
        self.checked(NodeOutcome::Unreliable, bound)
    }

    /// `out` if [`Self::trusted`], else the restarts of [`Self::solve`].
    fn checked(&mut self, out: NodeOutcome, bound: f64) -> NodeOutcome {
        if self.trusted(out) {
            return out;
        }
        let dep_tol = self.dep_tol;
        let mut result = NodeOutcome::Unreliable;
        for scale in RESTART_DEP_SCALES {
            self.dep_tol = dep_tol * scale;
            let out = match self.restart_from_fixed() {
                Ok(true) => self.solve_once(bound),
                Ok(false) => NodeOutcome::Infeasible,
                Err(halt) => halt.outcome(f64::NEG_INFINITY),
            };
            if self.trusted(out) {
                result = out;
                break;
            }
        }
        self.dep_tol = dep_tol;
        result
    }

    fn trusted(&self, out: NodeOutcome) -> bool {
        match out {
            NodeOutcome::Optimal(_) | NodeOutcome::BoundExceeded(_) => self.accurate(),
            NodeOutcome::Unreliable => false,
            NodeOutcome::Infeasible | NodeOutcome::IterationLimit(_) => true,
        }
    }

    /// Whether the current working set's multipliers are a stationary, dual-feasible point
    /// to the feasibility tolerance, with the rounding of that check included: the slacks
    /// of the working-set rows, `K_{j,W} μ_W − d_j`, are taken as zero by the iteration, and
    /// every other slack and the point `y = M_Wᵀ μ_W` carry an error of about `ε Σ|μ|`
    /// (rows of unit norm). Both must stay below the tolerance for the point to mean
    /// anything; a factor that drifted through many updates, or a nearly dependent row
    /// accepted by rounding, shows up as a large residual or as huge multipliers. Both ends
    /// it judges come right after [`Self::compute_slacks`], whose residual it reads: the
    /// check costs O(|W|).
    fn accurate(&self) -> bool {
        let n = self.ldl.len();
        let (mut mu_sum, mut min_free) = (0.0f64, f64::INFINITY);
        for (&j, &mj) in self.w[..n].iter().zip(&self.mu[..n]) {
            mu_sum += mj.abs();
            if !self.fixed[j] {
                min_free = min_free.min(mj);
            }
        }
        let noise = self.slack_rounding(mu_sum);
        min_free >= -noise && self.w_resid + noise <= self.tol
    }

    /// About how far ½ μᵀd_W may be from the dual value of the true stationary point: half
    /// of Σ|μ| times the residual and rounding of one slack ([`Self::accurate`]'s terms).
    fn dual_error(&self) -> f64 {
        let n = self.ldl.len();
        let mu_sum: f64 = self.mu[..n].iter().map(|v| v.abs()).sum();
        0.5 * mu_sum * (self.w_resid + self.slack_rounding(mu_sum))
    }

    /// The rounding of one slack `K_{j,W} μ_W − d_j` for multipliers summing to `mu_sum` in
    /// absolute value: a realistic size, not the worst-case n ε bound, which would reject
    /// well-posed vertices with multipliers of 10⁵.
    fn slack_rounding(&self, mu_sum: f64) -> f64 {
        2.0 * f64::EPSILON * (mu_sum + self.d_scale)
    }

    /// Empties the working set and refactors the node from its fixed rows alone (the
    /// restart of [`Self::solve`]).
    fn restart_from_fixed(&mut self) -> Result<bool, Halt> {
        let mut rows = std::mem::take(&mut self.fixed_rows);
        rows.clear();
        rows.extend((0..self.m).filter(|&j| self.fixed[j]));
        let out = self.start_with_fixed(rows.iter().copied());
        self.fixed_rows = rows;
        out
    }

    fn solve_once(&mut self, bound: f64) -> NodeOutcome {
        self.node_iter = 0;
        loop {
            self.compute_slacks();
            let f = self.dual_value();
            // A prune needs the value less its error: ½ μᵀd_W is off by about ½ Σ|μ| times
            // the error of a slack (1e-2 at f ≈ 1e6 seen, far above a relative gap of 1e-9).
            if f >= bound && f - self.dual_error() >= bound {
                return NodeOutcome::BoundExceeded(f - self.dual_error());
            }
            let mut best = self.tol;
            let mut j = NONE;
            for r in 0..self.m {
                if self.pos[r] != NONE {
                    continue;
                }
                let v = if self.fixed[r] { self.s[r].abs() } else { -self.s[r] };
                if v > best {
                    best = v;
                    j = r;
                }
            }
            if j == NONE {
                return NodeOutcome::Optimal(f);
            }
            match self.add_row(j) {
                Ok(true) => {}
                Ok(false) => return NodeOutcome::Infeasible,
                Err(halt) => return halt.outcome(self.dual_value()),
            }
            if self.bump().is_err() {
                return NodeOutcome::IterationLimit(self.dual_value());
            }
        }
    }

    /// Adds a fixed row to a node restored from its parent and solves it.
    pub(crate) fn fix_and_solve(&mut self, j: usize, bound: f64) -> NodeOutcome {
        self.node_iter = 0;
        self.fixed[j] = true;
        match self.add_row(j) {
            Ok(true) => self.solve(bound),
            Ok(false) => NodeOutcome::Infeasible,
            Err(Halt::IterationLimit) => NodeOutcome::IterationLimit(self.dual_value()),
            // The walk from the parent's working set went wrong: start the node afresh.
            Err(Halt::Unreliable) => self.checked(NodeOutcome::Unreliable, bound),
        }
    }
}
