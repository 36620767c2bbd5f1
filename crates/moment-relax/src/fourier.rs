//! Fourier–Motzkin elimination of linear variables: a nonnegative variable t with no cost
//! that enters only one-sided rows is projected out, and each pair of a lower and an upper
//! bound on t becomes one row without it.
//!
//! Write every row that contains t in the form α t + f(X, x) ≥ β (an upper-bounded row is
//! negated). A row with α > 0 bounds t from below by L = (β − f)/α, one with α < 0 from above
//! by U = (β − f)/α, and t ≥ 0 is the lower bound L₀ = 0. Some t fits exactly when every L is
//! at most every U, so the rows with t are replaced by the rows U − L ≥ 0; as t has no cost,
//! the reduced SDP has the **same optimal value**.
//!
//! Pairs multiply, so bounds that others imply are dropped first: L_p makes L_q redundant
//! when L_p − L_q ≥ 0 follows from one kept row (a positive multiple of it plus a nonnegative
//! constant, or any multiple of an equality), from X_ii ≥ 0 or a kept nonnegative variable,
//! or holds as a constant; entries fixed by one-entry equalities (X₀₀ = 1 of a moment matrix)
//! count as constants there. A variable is eliminated only when the pairs left are no more
//! than its rows, so the problem never grows. The typical case is the indicator u of a big-M
//! model after [`crate::LeafElimination`]: M u ≥ g, M(1 − u) ≥ λ and u ≤ X₀₀ become the one
//! row M − g − λ ≥ 0, because g ≥ 0 and λ ≥ 0 are rows of their own.
//!
//! **Recovery.** t is the largest lower bound (all of them, dropped ones included, and 0) at
//! the solution, or the midpoint of the largest lower and the smallest upper bound when
//! rounding has crossed them. A pair row's multiplier ν goes to its two rows as ν/|α|, with
//! the sign of the row's side, so that Σ yᵢ Aᵢ and the dual objective are those of the
//! reduced solution and t's dual slack is the sum of the multipliers of its pairs with L₀
//! (≥ 0). Dropped rows get 0.
use std::collections::HashMap;

use crate::hash::{MixState, mix_words};
use crate::sdp::{SdpConstraint, SdpProblem, SymMatrix, SymOuter};
use crate::solver::{SdpSolution, SdpStatus};

/// A variable is eliminated only from at most this many rows (the pairs of a few bounds stay
/// few; long columns are better left to the interior-point method).
const MAX_ROWS: usize = 8;
/// A form matches a multiple of a kept row when every coefficient differs by at most this
/// fraction of the form's largest one.
const REL_TOL: f64 = 1e-10;
/// A coefficient of a difference of two bounds that cancels to this fraction of its two parts
/// is rounding, not a direction.
const CANCEL: f64 = 1e-14;
/// A constant of a difference may miss by this fraction of the constants that made it.
const CONST_TOL: f64 = 1e-12;

/// One row bounding the variable: original row, its side's sign σ (+1 for a lower bound,
/// −1 for an upper one) and α = σ·(coefficient of t).
#[derive(Debug, Clone, Copy)]
struct Bound {
    row: usize,
    sigma: f64,
    alpha: f64,
}

/// One eliminated variable.
#[derive(Debug, Clone)]
struct Eliminated {
    var: usize,
    lower: Vec<Bound>,
    upper: Vec<Bound>,
    /// The reduced rows U − L ≥ 0: (reduced row, index into `lower` or None for t ≥ 0,
    /// index into `upper`).
    pairs: Vec<(usize, Option<usize>, usize)>,
}

/// An [`SdpProblem`] with linear variables eliminated (module docs), and what maps a
/// solution back.
#[derive(Debug, Clone)]
pub struct LinearElimination {
    reduced: SdpProblem,
    vars: Vec<Eliminated>,
    /// The original constraint behind each of the first reduced constraints (the pair rows
    /// follow).
    kept_rows: Vec<usize>,
    /// Original linear variable → reduced one (None when eliminated).
    lin_map: Vec<Option<usize>>,
    n_rows: usize,
    n_nonneg: usize,
    n_free: usize,
}

/// Coordinate keys of a canonical affine form: (block, i, j) with i ≤ j for tr(A X)'s
/// coefficient on X_ij (off-diagonal coefficients count both triangles), (LIN, k, 0) for a
/// linear variable.
type Key = (u32, u32, u32);
const LIN: u32 = u32::MAX;

/// Σ coefs·coordinates + constant, sorted by key, no repeats.
#[derive(Debug, Clone, Default)]
struct Form {
    coefs: Vec<(Key, f64)>,
    constant: f64,
}

impl Form {
    /// w·self.
    fn scaled(&self, w: f64) -> Form {
        Form {
            coefs: self.coefs.iter().map(|&(k, v)| (k, w * v)).collect(),
            constant: w * self.constant,
        }
    }

    /// Coefficients on entries fixed by one-entry equalities become constants (nothing
    /// else is dropped: a row must not claim more than it says).
    fn substitute(mut self, fixed: &[(Key, f64)]) -> Form {
        let mut constant = self.constant;
        self.coefs.retain(|&(k, v)| match fixed.iter().find(|f| f.0 == k) {
            Some(&(_, x)) => {
                constant += v * x;
                false
            }
            None => true,
        });
        self.constant = constant;
        self
    }

    fn is_finite(&self) -> bool {
        self.constant.is_finite() && self.coefs.iter().all(|c| c.1.is_finite())
    }
}

/// tr(A X) of one block as a form over that block's keys (sorted, merged).
fn push_matrix(a: &SymMatrix, b: u32, w: f64, out: &mut Vec<(Key, f64)>) {
    for &(i, j, v) in &a.entries {
        let c = if i == j { v } else { 2.0 * v };
        out.push(((b, i as u32, j as u32), w * c));
    }
    for t in &a.low_rank {
        // ½w(a bᵀ + b aᵀ): entry (p, q) gets ½w(a_p b_q + b_p a_q); X_pq's coefficient for
        // p < q doubles it, so each product a_p b_q lands once on its ordered pair.
        for (p, &ap) in t.a.iter().enumerate().filter(|e| *e.1 != 0.0) {
            for (q, &bq) in t.b.iter().enumerate().filter(|e| *e.1 != 0.0) {
                let (i, j) = if p <= q { (p, q) } else { (q, p) };
                out.push(((b, i as u32, j as u32), w * t.weight * ap * bq));
            }
        }
    }
}

/// `v` sorted by key, with the values of a repeated key added up.
fn sort_merge<K: Ord + Copy>(mut v: Vec<(K, f64)>) -> Vec<(K, f64)> {
    v.sort_by_key(|e| e.0);
    let mut out: Vec<(K, f64)> = Vec::with_capacity(v.len());
    for (k, c) in v {
        match out.last_mut() {
            Some(last) if last.0 == k => last.1 += c,
            _ => out.push((k, c)),
        }
    }
    out
}

/// σ·(Σ_b tr(A_b X_b) + a_linᵀx) of a constraint, without linear variable `skip`.
fn row_form(con: &SdpConstraint, sigma: f64, skip: Option<usize>) -> Form {
    let mut v = Vec::new();
    for (b, a) in con.a_blocks.iter().enumerate() {
        push_matrix(a, b as u32, sigma, &mut v);
    }
    for &(k, c) in &con.a_lin {
        if Some(k) != skip {
            v.push(((LIN, k as u32, 0), sigma * c));
        }
    }
    Form { coefs: sort_merge(v), constant: 0.0 }
}

/// The support's fingerprint, the key of [`Implications`]' map.
fn fingerprint(coefs: &[(Key, f64)]) -> u64 {
    mix_words(
        coefs
            .iter()
            .map(|&((b, i, j), _)| (u64::from(b) << 40) ^ (u64::from(i) << 20) ^ u64::from(j)),
    )
}

type ByFingerprint = HashMap<u64, Vec<(Form, bool)>, MixState>;

/// The kept rows as forms f ≥ 0 (equalities as f = 0), indexed by their support.
struct Implications {
    by_support: ByFingerprint,
    fixed: Vec<(Key, f64)>,
    /// Keys of linear variables known to be nonnegative.
    nonneg: Vec<bool>,
}

impl Implications {
    /// True when p − q ≥ 0 follows from one kept row, a diagonal entry, a nonnegative
    /// variable or a constant (module docs). The tolerances are those of rounding in p and q
    /// themselves: a coefficient of p − q is zero only when it cancels to 1e-14 of its two
    /// parts, and the constant may miss by 1e-12 of the constants that made it.
    fn implies_diff(&self, p: &Form, q: &Form) -> bool {
        if !(p.is_finite() && q.is_finite()) {
            return false;
        }
        let (a, b) = (&p.coefs, &q.coefs);
        let mut coefs: Vec<(Key, f64)> = Vec::with_capacity(a.len() + b.len());
        let mut constant = p.constant - q.constant;
        let mut csize = p.constant.abs().max(q.constant.abs());
        let mut push = |k: Key, v: f64, coefs: &mut Vec<(Key, f64)>| {
            if let Some(&(_, x)) = self.fixed.iter().find(|f| f.0 == k) {
                constant += v * x;
                csize = csize.max((v * x).abs());
            } else {
                coefs.push((k, v));
            }
        };
        let (mut i, mut j) = (0, 0);
        while i < a.len() || j < b.len() {
            if j == b.len() || (i < a.len() && a[i].0 < b[j].0) {
                push(a[i].0, a[i].1, &mut coefs);
                i += 1;
            } else if i == a.len() || b[j].0 < a[i].0 {
                push(b[j].0, -b[j].1, &mut coefs);
                j += 1;
            } else {
                let v = a[i].1 - b[j].1;
                if v.abs() > CANCEL * a[i].1.abs().max(b[j].1.abs()) {
                    push(a[i].0, v, &mut coefs);
                }
                i += 1;
                j += 1;
            }
        }
        if !(constant.is_finite() && csize.is_finite()) {
            return false;
        }
        let ctol = CONST_TOL * csize;
        if coefs.is_empty() {
            return constant >= -ctol;
        }
        if coefs.len() == 1 {
            let ((blk, i, j), v) = coefs[0];
            let sign_bounded = if blk == LIN {
                self.nonneg.get(i as usize).copied().unwrap_or(false)
            } else {
                i == j
            };
            if sign_bounded && v > 0.0 && constant >= -ctol {
                return true;
            }
        }
        let Some(cands) = self.by_support.get(&fingerprint(&coefs)) else {
            return false;
        };
        let dmax = coefs.iter().fold(0.0_f64, |m, c| m.max(c.1.abs()));
        cands.iter().any(|(f, equality)| {
            if f.coefs.len() != coefs.len() || f.coefs.iter().zip(&coefs).any(|(a, b)| a.0 != b.0) {
                return false;
            }
            let kappa = coefs[0].1 / f.coefs[0].1;
            if !(kappa.is_finite() && (*equality || kappa > 0.0)) {
                return false;
            }
            let same = coefs
                .iter()
                .zip(&f.coefs)
                .all(|(a, b)| (a.1 - kappa * b.1).abs() <= REL_TOL * dmax);
            let slack = constant - kappa * f.constant;
            same && slack >= -(ctol + CONST_TOL * (kappa * f.constant).abs())
        })
    }
}

impl LinearElimination {
    /// The elimination of every eligible linear variable of `problem` (module docs), or
    /// `None` when there is none or `problem` fails [`SdpProblem::validate`].
    pub fn new(problem: &SdpProblem) -> Option<Self> {
        problem.validate().ok()?;
        Self::new_validated(problem)
    }

    /// [`Self::new`] on a problem known to pass [`SdpProblem::validate`].
    pub(crate) fn new_validated(problem: &SdpProblem) -> Option<Self> {
        let nn = problem.n_nonneg;
        let nrows = problem.constraints.len();
        // Rows of every nonnegative variable without cost.
        let mut rows_of: Vec<Vec<(usize, f64)>> = vec![Vec::new(); nn];
        for (i, con) in problem.constraints.iter().enumerate() {
            for &(k, v) in &con.a_lin {
                if k < nn && v != 0.0 {
                    rows_of[k].push((i, v));
                }
            }
        }
        let mut row_taken = vec![false; nrows];
        let mut chosen: Vec<(usize, Vec<Bound>, Vec<Bound>)> = Vec::new();
        for (k, rows) in rows_of.iter().enumerate() {
            if problem.c_lin[k] != 0.0 || rows.is_empty() || rows.len() > MAX_ROWS {
                continue;
            }
            let one_sided = rows.iter().all(|&(i, _)| {
                let c = &problem.constraints[i];
                c.lower.is_finite() != c.upper.is_finite()
            });
            // A row with a repeated entry for t, or shared with a variable already taken,
            // keeps t.
            let mut seen = rows.iter().map(|r| r.0).collect::<Vec<_>>();
            seen.sort_unstable();
            seen.dedup();
            if !one_sided || seen.len() != rows.len() || rows.iter().any(|r| row_taken[r.0]) {
                continue;
            }
            let (mut lower, mut upper) = (Vec::new(), Vec::new());
            for &(i, v) in rows {
                let sigma = if problem.constraints[i].lower.is_finite() { 1.0 } else { -1.0 };
                let b = Bound { row: i, sigma, alpha: sigma * v };
                if b.alpha > 0.0 { lower.push(b) } else { upper.push(b) }
            }
            for r in rows {
                row_taken[r.0] = true;
            }
            chosen.push((k, lower, upper));
        }
        if chosen.is_empty() {
            return None;
        }
        let mut is_chosen = vec![false; problem.n_lin()];
        for c in &chosen {
            is_chosen[c.0] = true;
        }
        let imp = Self::implications(problem, &row_taken, &is_chosen);
        // Each bound as a form in "≥ 0 of t − L" terms: L = (β − f)/α as −f/α + β/α.
        let bound_form = |b: &Bound, k: usize| -> Form {
            let con = &problem.constraints[b.row];
            let beta = if b.sigma > 0.0 { con.lower } else { -con.upper };
            let f = row_form(con, b.sigma, Some(k));
            let mut out = f.scaled(-1.0 / b.alpha);
            out.constant = beta / b.alpha;
            out
        };
        let mut vars: Vec<Eliminated> = Vec::new();
        let mut new_rows: Vec<SdpConstraint> = Vec::new();
        let mut released = vec![false; nrows];
        for (k, lower, upper) in chosen {
            let lf: Vec<Form> = lower.iter().map(|b| bound_form(b, k)).collect();
            let uf: Vec<Form> = upper.iter().map(|b| bound_form(b, k)).collect();
            let release = |released: &mut [bool]| {
                for b in lower.iter().chain(&upper) {
                    released[b.row] = true;
                }
            };
            if !lf.iter().chain(&uf).all(Form::is_finite) {
                // A bound that overflows (a tiny coefficient of t) proves nothing.
                release(&mut released);
                continue;
            }
            // Lower bounds (None is t ≥ 0): L_q makes L_p redundant when L_q − L_p ≥ 0;
            // upper ones: U_q makes U_p redundant when U_p − U_q ≥ 0.
            let zero = Form::default();
            let form_of = |o: Option<usize>| o.map_or(&zero, |p| &lf[p]);
            let lows = undominated(
                std::iter::once(None).chain((0..lf.len()).map(Some)).collect(),
                |q, p| imp.implies_diff(form_of(q), form_of(p)),
            );
            let ups = undominated((0..uf.len()).collect(), |q, p| imp.implies_diff(&uf[p], &uf[q]));
            if lows.len() * ups.len() > lower.len() + upper.len() {
                release(&mut released);
                continue;
            }
            let mut pairs = Vec::with_capacity(lows.len() * ups.len());
            for &lo in &lows {
                for &up in &ups {
                    pairs.push((new_rows.len(), lo, up));
                    new_rows.push(Self::pair_row(problem, k, lo.map(|p| &lower[p]), &upper[up]));
                }
            }
            vars.push(Eliminated { var: k, lower, upper, pairs });
        }
        if vars.is_empty() {
            return None;
        }
        let gone: Vec<bool> = {
            let mut g = vec![false; problem.n_lin()];
            for v in &vars {
                g[v.var] = true;
            }
            g
        };
        let mut lin_map = vec![None; problem.n_lin()];
        let mut next = 0;
        for (k, m) in lin_map.iter_mut().enumerate() {
            if !gone[k] {
                *m = Some(next);
                next += 1;
            }
        }
        let n_elim = vars.len();
        let remap = |a: &[(usize, f64)]| -> Vec<(usize, f64)> {
            a.iter().filter_map(|&(k, v)| lin_map[k].map(|r| (r, v))).collect()
        };
        let mut reduced = SdpProblem {
            blocks: problem.blocks.clone(),
            n_nonneg: nn - n_elim,
            n_free: problem.n_free,
            c_blocks: problem.c_blocks.clone(),
            c_lin: (0..problem.n_lin()).filter(|&k| !gone[k]).map(|k| problem.c_lin[k]).collect(),
            offset: problem.offset,
            constraints: Vec::with_capacity(nrows),
        };
        let mut kept_rows = Vec::with_capacity(nrows);
        for (i, con) in problem.constraints.iter().enumerate() {
            if row_taken[i] && !released[i] {
                continue;
            }
            reduced.constraints.push(SdpConstraint {
                a_blocks: con.a_blocks.clone(),
                a_lin: remap(&con.a_lin),
                lower: con.lower,
                upper: con.upper,
            });
            kept_rows.push(i);
        }
        let base = kept_rows.len();
        for v in &mut vars {
            for pair in &mut v.pairs {
                pair.0 += base;
            }
        }
        for mut con in new_rows {
            con.a_lin = remap(&con.a_lin);
            reduced.constraints.push(con);
        }
        // The kept rows are the valid original's; a combination could only overflow.
        let finite = |m: &SymMatrix| {
            m.entries.iter().all(|e| e.2.is_finite())
                && m.low_rank
                    .iter()
                    .all(|t| t.weight.is_finite() && t.a.iter().chain(&t.b).all(|v| v.is_finite()))
        };
        let new_ok = reduced.constraints[base..].iter().all(|c| {
            c.lower.is_finite()
                && c.a_blocks.iter().all(finite)
                && c.a_lin.iter().all(|e| e.1.is_finite())
        });
        if !new_ok {
            return None;
        }
        Some(Self {
            reduced,
            vars,
            kept_rows,
            lin_map,
            n_rows: nrows,
            n_nonneg: nn,
            n_free: problem.n_free,
        })
    }

    /// The kept rows (not bounding any chosen variable) as implications, and the entries
    /// fixed by one-entry equalities.
    fn implications(problem: &SdpProblem, taken: &[bool], chosen: &[bool]) -> Implications {
        let mut fixed: Vec<(Key, f64)> = Vec::new();
        let mut forms = Vec::new();
        for (i, con) in problem.constraints.iter().enumerate() {
            if taken[i] {
                continue;
            }
            let f = row_form(con, 1.0, None);
            if f.coefs.is_empty() {
                continue;
            }
            if con.lower == con.upper {
                if f.coefs.len() == 1 && f.coefs[0].1 != 0.0 {
                    fixed.push((f.coefs[0].0, con.lower / f.coefs[0].1));
                }
                forms.push((Form { constant: -con.lower, ..f }, true));
                continue;
            }
            if con.lower.is_finite() {
                forms.push((Form { coefs: f.coefs.clone(), constant: -con.lower }, false));
            }
            if con.upper.is_finite() {
                let neg = f.scaled(-1.0);
                forms.push((Form { constant: con.upper, ..neg }, false));
            }
        }
        let mut by_support = ByFingerprint::default();
        for (f, eq) in forms {
            let f = f.substitute(&fixed);
            if f.coefs.is_empty() || !f.is_finite() {
                continue;
            }
            by_support.entry(fingerprint(&f.coefs)).or_default().push((f, eq));
        }
        let mut nonneg = vec![false; problem.n_lin()];
        for (k, v) in nonneg.iter_mut().enumerate().take(problem.n_nonneg) {
            *v = !chosen[k];
        }
        Implications { by_support, fixed, nonneg }
    }

    /// The row U − L ≥ 0 of a lower bound (None: t ≥ 0) and an upper one, as the combination
    /// σ_U·row_U/|α_U| + σ_L·row_L/α_L (t cancels; original linear indices).
    fn pair_row(problem: &SdpProblem, k: usize, lo: Option<&Bound>, up: &Bound) -> SdpConstraint {
        let parts: Vec<(&Bound, f64)> =
            std::iter::once((up, -1.0 / up.alpha)).chain(lo.map(|b| (b, 1.0 / b.alpha))).collect();
        let nb = problem.blocks.len();
        let mut a_blocks = Vec::with_capacity(nb);
        for b in 0..nb {
            let mut m = SymMatrix::zeros(problem.blocks[b]);
            for &(bd, mu) in &parts {
                let w = mu * bd.sigma;
                let a = &problem.constraints[bd.row].a_blocks[b];
                m.entries.extend(a.entries.iter().map(|&(i, j, v)| (i, j, w * v)));
                for t in &a.low_rank {
                    m.low_rank.push(SymOuter {
                        weight: w * t.weight,
                        a: t.a.clone(),
                        b: t.b.clone(),
                    });
                }
            }
            a_blocks.push(tidy(m));
        }
        let mut lin: Vec<(usize, f64)> = Vec::new();
        let mut lower = 0.0;
        for &(bd, mu) in &parts {
            let con = &problem.constraints[bd.row];
            let w = mu * bd.sigma;
            lin.extend(con.a_lin.iter().filter(|&&(j, _)| j != k).map(|&(j, v)| (j, w * v)));
            lower += w * if bd.sigma > 0.0 { con.lower } else { con.upper };
        }
        SdpConstraint { a_blocks, a_lin: sort_merge(lin), lower, upper: f64::INFINITY }
    }

    /// The reduced SDP.
    pub fn problem(&self) -> &SdpProblem {
        &self.reduced
    }

    /// The eliminated variables (indices into the original linear variables).
    pub fn eliminated(&self) -> Vec<usize> {
        self.vars.iter().map(|v| v.var).collect()
    }

    /// Maps a solution of [`Self::problem`] to one of `original` (the problem this was built
    /// from; module docs for the formulas) and evaluates its objectives and residuals there.
    /// A solution that does not fit [`Self::problem`], or a malformed `original` or one of
    /// other shapes, is returned unchanged.
    pub fn recover(&self, original: &SdpProblem, sol: SdpSolution) -> SdpSolution {
        if original.validate().is_err() {
            return sol;
        }
        self.recover_valid(original, sol)
    }

    /// [`Self::recover`] on an `original` known to pass [`SdpProblem::validate`].
    pub(crate) fn recover_valid(&self, original: &SdpProblem, sol: SdpSolution) -> SdpSolution {
        let mut sol = self.map_back(original, sol);
        if sol.check_shapes(original).is_ok()
            && sol.status != SdpStatus::Infeasible
            && sol.status != SdpStatus::Unbounded
        {
            let _ = sol.evaluate_valid(original);
        }
        sol
    }

    /// [`Self::recover_valid`] without the evaluation (another map follows).
    pub(crate) fn map_back(&self, original: &SdpProblem, mut sol: SdpSolution) -> SdpSolution {
        let fits = original.constraints.len() == self.n_rows
            && original.n_nonneg == self.n_nonneg
            && original.n_free == self.n_free
            && original.blocks == self.reduced.blocks
            && sol.check_shapes(&self.reduced).is_ok();
        if !fits {
            return sol;
        }
        let nlin = self.lin_map.len();
        let mut x_lin = vec![0.0; nlin];
        for (k, m) in self.lin_map.iter().enumerate() {
            if let Some(r) = m {
                x_lin[k] = sol.x_lin[*r];
            }
        }
        let mut y = vec![0.0; self.n_rows];
        for (r, &i) in self.kept_rows.iter().enumerate() {
            y[i] = sol.y[r];
        }
        for v in &self.vars {
            for &(r, lo, up) in &v.pairs {
                let nu = sol.y[r];
                let u = &v.upper[up];
                y[u.row] += u.sigma * nu / u.alpha.abs();
                if let Some(p) = lo {
                    let l = &v.lower[p];
                    y[l.row] += l.sigma * nu / l.alpha;
                }
            }
        }
        // t from its bounds at the point: its rows hold no other eliminated variable, and
        // x_lin[t] is still 0, so a row's value is the rest f. A primal ray (Unbounded) is a
        // direction, bounded by the rows without their sides.
        let ray = sol.status == SdpStatus::Infeasible;
        let direction = sol.status == SdpStatus::Unbounded;
        for v in &self.vars {
            let value = |b: &Bound| {
                let con = &original.constraints[b.row];
                let beta = if direction {
                    0.0
                } else if b.sigma > 0.0 {
                    con.lower
                } else {
                    -con.upper
                };
                (beta - b.sigma * con.eval(&sol.x_blocks, &x_lin)) / b.alpha
            };
            let lo = v.lower.iter().map(value).fold(0.0_f64, f64::max);
            let hi = v.upper.iter().map(value).fold(f64::INFINITY, f64::min);
            x_lin[v.var] = if ray {
                0.0
            } else if lo <= hi {
                lo
            } else {
                (0.5 * (lo + hi)).max(0.0)
            };
        }
        // The nonnegative variables' slacks are mapped unless the solution leaves them all
        // out (a shorter list is read with zeros after its end, as the residuals do).
        if !sol.s_lin.is_empty() || self.reduced.n_nonneg == 0 {
            let mut s_lin = vec![0.0; self.n_nonneg];
            for (k, m) in self.lin_map.iter().enumerate().take(self.n_nonneg) {
                if let Some(r) = m {
                    s_lin[k] = sol.s_lin.get(*r).copied().unwrap_or(0.0);
                }
            }
            for v in &self.vars {
                let c = if ray { 0.0 } else { original.c_lin[v.var] };
                let aty: f64 = v
                    .lower
                    .iter()
                    .chain(&v.upper)
                    .map(|b| {
                        let con = &original.constraints[b.row];
                        y[b.row]
                            * con.a_lin.iter().filter(|e| e.0 == v.var).map(|e| e.1).sum::<f64>()
                    })
                    .sum();
                s_lin[v.var] = c - aty;
            }
            sol.s_lin = s_lin;
        }
        sol.x_lin = x_lin;
        sol.y = y;
        sol
    }
}

/// `items` without those another one makes redundant (`dominates(q, p)`: q makes p
/// redundant); of two that make each other redundant, the first stays.
fn undominated<T: Copy>(mut items: Vec<T>, dominates: impl Fn(T, T) -> bool) -> Vec<T> {
    let mut p = 0;
    while p < items.len() {
        let fp = items[p];
        let dominated = items
            .iter()
            .enumerate()
            .any(|(q, &fq)| q != p && dominates(fq, fp) && !(q > p && dominates(fp, fq)));
        if dominated {
            items.remove(p);
        } else {
            p += 1;
        }
    }
    items
}

/// Merges repeated entries and low-rank terms that share a factor (w₁·sym(a b₁ᵀ) +
/// w₂·sym(a b₂ᵀ) = sym(a (w₁b₁ + w₂b₂)ᵀ)), so that a combination of rows over the same
/// first moments stays one term.
fn tidy(mut m: SymMatrix) -> SymMatrix {
    m.entries.sort_by_key(|e| (e.0, e.1));
    let mut entries: Vec<(usize, usize, f64)> = Vec::with_capacity(m.entries.len());
    for (i, j, v) in m.entries {
        match entries.last_mut() {
            Some(last) if last.0 == i && last.1 == j => last.2 += v,
            _ => entries.push((i, j, v)),
        }
    }
    entries.retain(|e| e.2 != 0.0);
    let mut terms: Vec<SymOuter> = Vec::with_capacity(m.low_rank.len());
    for t in m.low_rank {
        if t.weight == 0.0 {
            continue;
        }
        let shared = terms.iter_mut().find_map(|u| {
            if u.a == t.a {
                Some((u, &t.b))
            } else if u.a == t.b {
                Some((u, &t.a))
            } else {
                None
            }
        });
        match shared {
            Some((u, other)) => {
                for (x, y) in u.b.iter_mut().zip(other) {
                    *x = u.weight * *x + t.weight * y;
                }
                u.weight = 1.0;
            }
            None => terms.push(t),
        }
    }
    SymMatrix { dim: m.dim, entries, low_rank: terms }
}
