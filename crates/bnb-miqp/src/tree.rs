//! Depth-first branch and bound over pairs of rows of a least-distance problem.
//!
//! A pair `(a, b)` of rows is *resolved* at a point when one of its slacks is zero (within
//! tolerance). Branching on an unresolved pair creates one child with row `a` held as an
//! equality and one with row `b` held. This covers complementarity pairs (`r_a r_b = 0`) and
//! binaries (rows `s ≥ 0`, `1 − s ≥ 0`) alike.
//!
//! Pruning: a child that fixes a row with slack `s_j` at the parent's optimum has optimum at
//! least `f + ½ s_j² / K_jj` (the parent's optimum is the projection of 0 onto a convex set
//! containing the child's feasible set), so children are discarded before they are solved;
//! node QPs stop as soon as their dual value reaches the incumbent. The smaller-increase child
//! is searched first. Every buffer (stack, per-depth snapshots) is allocated in
//! [`PairTree::new`].

use crate::BnbSettings;
use crate::ldp::{Halt, LdpCore, NONE, NodeOutcome, Snapshot};

/// How a tree search ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum TreeStatus {
    Optimal,
    Infeasible,
    NodeLimit,
    Failed,
}

#[derive(Debug, Clone, Copy)]
struct Entry {
    /// Depth of the child (its parent's snapshot is `slots[depth - 1]`).
    depth: usize,
    /// Row the child holds at zero.
    row: usize,
    /// Valid lower bound on the child (½‖y‖² units).
    bound: f64,
}

/// The search state; `core` is exposed so wrappers can set `d` and read slacks.
#[derive(Debug, Clone)]
pub(crate) struct PairTree {
    pub(crate) core: LdpCore,
    pairs: Vec<(usize, usize)>,
    /// Rows that are equalities in every node (e.g. a MIQP's equality rows).
    base_fixed: Vec<usize>,
    stack: Vec<Entry>,
    path: Vec<usize>,
    slots: Vec<Snapshot>,
    /// Incumbent value (½‖y‖²), working set, multipliers, slacks.
    pub(crate) inc_f: f64,
    pub(crate) inc_w: Vec<usize>,
    pub(crate) inc_mu: Vec<f64>,
    pub(crate) inc_s: Vec<f64>,
    /// Final root working set of the previous search (root warm start).
    root_w: Vec<usize>,
    /// User objective = `alpha · f + beta` (for the gap test).
    alpha: f64,
    beta: f64,
    abs_gap: f64,
    rel_gap: f64,
    max_nodes: usize,
    /// Resolve a pair only by an active (working-set) or fixed row, not by a slack within
    /// tolerance: binaries of a MIQP end exactly at 0 or 1.
    strict: bool,
    /// Node QPs solved since [`PairTree::begin`].
    pub(crate) nodes: usize,
    min_pruned: f64,
    /// Depth whose snapshot the core still equals (saved there, nothing run since): the
    /// child popped next then needs no restore.
    core_at: Option<usize>,
}

/// Summary of a search.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TreeResult {
    pub(crate) status: TreeStatus,
    /// Proven lower bound (½‖y‖² units; +∞ when infeasible).
    pub(crate) lower_bound: f64,
}

impl PairTree {
    pub(crate) fn new(
        core: LdpCore,
        pairs: Vec<(usize, usize)>,
        base_fixed: Vec<usize>,
        settings: &BnbSettings,
        alpha: f64,
        beta: f64,
    ) -> Self {
        let cap = core.capacity();
        let m = core.rows();
        let depth = pairs.len() + 1;
        Self {
            pairs,
            base_fixed,
            stack: Vec::with_capacity(2 * depth + 2),
            path: vec![NONE; depth],
            slots: (0..depth).map(|_| Snapshot::new(cap)).collect(),
            inc_f: f64::INFINITY,
            inc_w: Vec::with_capacity(cap),
            inc_mu: Vec::with_capacity(cap),
            inc_s: vec![0.0; m],
            root_w: Vec::with_capacity(cap),
            alpha,
            beta,
            abs_gap: settings.abs_gap,
            rel_gap: settings.rel_gap,
            max_nodes: settings.max_nodes,
            strict: false,
            nodes: 0,
            min_pruned: f64::INFINITY,
            core_at: None,
            core,
        }
    }

    /// See the `strict` field.
    pub(crate) fn set_strict(&mut self, strict: bool) {
        self.strict = strict;
    }

    pub(crate) fn pairs(&self) -> &[(usize, usize)] {
        &self.pairs
    }

    /// Replaces the pairs (same count) without allocating.
    pub(crate) fn set_pairs(&mut self, pairs: &[(usize, usize)]) {
        self.pairs.copy_from_slice(pairs);
    }

    /// Sets the map `user objective = alpha · ½‖y‖² + beta` used by the gap test.
    pub(crate) fn set_objective_map(&mut self, alpha: f64, beta: f64) {
        self.alpha = alpha;
        self.beta = beta;
    }

    pub(crate) fn forget_root(&mut self) {
        self.root_w.clear();
    }

    /// Resets the incumbent and counters for a new right-hand side.
    pub(crate) fn begin(&mut self) {
        self.inc_f = f64::INFINITY;
        self.nodes = 0;
        self.min_pruned = f64::INFINITY;
        self.core.iterations = 0;
    }

    /// Nodes whose bound is at least this cannot improve the incumbent by more than the gap.
    fn threshold(&self) -> f64 {
        if !self.inc_f.is_finite() {
            return f64::INFINITY;
        }
        let user = self.alpha * self.inc_f + self.beta;
        self.inc_f - self.abs_gap.max(self.rel_gap * user.abs()) / self.alpha
    }

    fn set_fixed_flags(&mut self, depth: usize) {
        self.core.clear_fixed();
        for &j in &self.base_fixed {
            self.core.set_fixed(j, true);
        }
        for &j in &self.path[..depth] {
            self.core.set_fixed(j, true);
        }
    }

    /// The unresolved pair maximizing `min(Δ_a, Δ_b)`, with `Δ_j = ½ s_j² / K_jj`.
    fn branch_pair(&self) -> Option<(usize, f64, usize, f64)> {
        let s = self.core.slacks();
        let tol = if self.strict { 0.0 } else { self.core.tol() };
        let mut best: Option<(usize, f64, usize, f64)> = None;
        let mut best_score = -1.0;
        for &(a, b) in &self.pairs {
            let (sa, sb) = (s[a], s[b]);
            let open = if self.strict {
                !(self.core.is_fixed(a)
                    || self.core.is_fixed(b)
                    || self.core.in_working_set(a)
                    || self.core.in_working_set(b))
            } else {
                sa > tol && sb > tol
            };
            if open {
                let da = increase(sa, self.core.kdiag(a));
                let db = increase(sb, self.core.kdiag(b));
                let score = da.min(db);
                if score > best_score {
                    best_score = score;
                    best = Some(if da <= db { (a, da, b, db) } else { (b, db, a, da) });
                }
            }
        }
        best
    }

    fn is_resolved(&self) -> bool {
        if self.strict {
            return self.branch_pair().is_none();
        }
        let s = self.core.slacks();
        let tol = self.core.tol();
        self.pairs.iter().all(|&(a, b)| s[a] <= tol || s[b] <= tol)
    }

    fn take_incumbent(&mut self, f: f64) {
        self.inc_f = f;
        let (w, mu) = self.core.working_set();
        self.inc_w.clear();
        self.inc_w.extend_from_slice(w);
        self.inc_mu.clear();
        self.inc_mu.extend_from_slice(mu);
        self.inc_s.copy_from_slice(self.core.slacks());
    }

    /// Solves one leaf QP with `rows` held at zero (plus the base rows); a complementary
    /// result that beats the incumbent becomes the incumbent. Returns true if it did.
    pub(crate) fn try_leaf(&mut self, rows: &[usize]) -> bool {
        self.core.clear_fixed();
        self.nodes += 1;
        let base = std::mem::take(&mut self.base_fixed);
        let ok = self.core.start_with_fixed(base.iter().chain(rows).copied());
        self.base_fixed = base;
        let thr = self.threshold();
        let out = match ok {
            Ok(true) => self.core.solve(thr),
            Err(Halt::Unreliable) => self.core.recover(thr),
            Ok(false) | Err(Halt::IterationLimit) => return false,
        };
        match out {
            NodeOutcome::Optimal(f) if f < self.inc_f && self.is_resolved() => {
                self.take_incumbent(f);
                true
            }
            _ => false,
        }
    }

    /// Runs the depth-first search from the root (warm from the previous root working set
    /// when `warm_root`).
    pub(crate) fn run(&mut self, warm_root: bool) -> TreeResult {
        self.stack.clear();
        self.core_at = None;
        let mut failed = false;
        let mut min_open = f64::INFINITY;
        self.set_fixed_flags(0);
        self.nodes += 1;
        let base = std::mem::take(&mut self.base_fixed);
        let start = self.core.start_with_fixed(base.iter().copied());
        self.base_fixed = base;
        let root = match start {
            Ok(true) => {
                if warm_root {
                    let rw = std::mem::take(&mut self.root_w);
                    self.core.warm_start(&rw);
                    self.root_w = rw;
                }
                let thr = self.threshold();
                self.core.solve(thr)
            }
            Ok(false) => NodeOutcome::Infeasible,
            Err(Halt::Unreliable) => {
                let thr = self.threshold();
                self.core.recover(thr)
            }
            Err(halt) => halt.outcome(f64::NEG_INFINITY),
        };
        if let NodeOutcome::Optimal(_) = root {
            self.root_w.clear();
            let (w, _) = self.core.working_set();
            self.root_w.extend(w.iter().copied().filter(|&j| !self.base_fixed.contains(&j)));
        }
        // ½‖y‖² ≥ 0 bounds the root.
        self.process(root, 0, 0.0, &mut failed, &mut min_open);
        let mut node_limit = false;
        while let Some(e) = self.stack.pop() {
            let thr = self.threshold();
            if e.bound >= thr {
                self.min_pruned = self.min_pruned.min(e.bound);
                continue;
            }
            if self.nodes >= self.max_nodes {
                min_open = min_open.min(e.bound);
                node_limit = true;
                continue;
            }
            if self.core_at != Some(e.depth - 1) {
                self.core.restore(&self.slots[e.depth - 1]);
            }
            self.core_at = None;
            self.path[e.depth - 1] = e.row;
            self.set_fixed_flags(e.depth);
            self.nodes += 1;
            let out = self.core.fix_and_solve(e.row, thr);
            self.process(out, e.depth, e.bound, &mut failed, &mut min_open);
        }
        let lb = self.inc_f.min(self.min_pruned).min(min_open);
        let status = if failed {
            TreeStatus::Failed
        } else if node_limit {
            TreeStatus::NodeLimit
        } else if self.inc_f.is_finite() {
            TreeStatus::Optimal
        } else {
            TreeStatus::Infeasible
        };
        TreeResult { status, lower_bound: lb }
    }

    /// `bound` is the node's lower bound known before it was solved.
    fn process(
        &mut self,
        out: NodeOutcome,
        depth: usize,
        bound: f64,
        failed: &mut bool,
        min_open: &mut f64,
    ) {
        match out {
            NodeOutcome::Infeasible => {}
            NodeOutcome::Unreliable => {
                *failed = true;
                *min_open = min_open.min(bound);
            }
            NodeOutcome::BoundExceeded(f) => self.min_pruned = self.min_pruned.min(f),
            // The dual value of a walk stopped midway is no bound: the node's own is.
            NodeOutcome::IterationLimit(_) => {
                *failed = true;
                *min_open = min_open.min(bound);
            }
            NodeOutcome::Optimal(f) => match self.branch_pair() {
                None => {
                    if f < self.inc_f {
                        self.take_incumbent(f);
                    }
                }
                Some(_) if depth >= self.pairs.len() => {
                    // Cannot happen with consistent tolerances (every pair has a fixed row);
                    // treat as unresolvable rather than loop.
                    *failed = true;
                    *min_open = min_open.min(f);
                }
                Some((first, d_first, second, d_second)) => {
                    self.core.save(&mut self.slots[depth]);
                    self.core_at = Some(depth);
                    let thr = self.threshold();
                    for (row, delta) in [(second, d_second), (first, d_first)] {
                        let bound = f + delta;
                        if bound >= thr {
                            self.min_pruned = self.min_pruned.min(bound);
                        } else {
                            self.stack.push(Entry { depth: depth + 1, row, bound });
                        }
                    }
                }
            },
        }
    }
}

fn increase(s: f64, kjj: f64) -> f64 {
    if kjj > 0.0 { 0.5 * s * s / kjj } else { f64::INFINITY }
}
