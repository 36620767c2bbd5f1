//! Leaf elimination: a coordinate of a PSD block that the data tie to one other coordinate
//! only, with its diagonal fixed by a homogeneous equality, leaves the block as one
//! nonnegative variable and one linear row.
//!
//! Let coordinate j of block X be such that, in C and in every constraint matrix, the only
//! nonzeros of row j are at (j, j) and (r, j) for one r ≠ j, and let one equality row read
//! X_jj = α X_rj + β X_rr (no other entries, no linear variables, right-hand side 0). The
//! other entries X_kj are then specified by nothing, and by Grone's theorem (the pattern is
//! chordal with separator {r}) X ⪰ 0 can be completed exactly when the block without j is
//! PSD and so is the 2 × 2 block [[p, a], [a, αa + βp]] (p = X_rr, a = X_rj). That block is
//! a cone in the plane, hence polyhedral: with D = √(α² + 4β) > 0 and t₁,₂ = (α ∓ D)/2 it is
//! t₁ p ≤ a ≤ t₂ p (p ≥ 0 holds in the smaller block). So a = t₁ X_rr + u with u ≥ 0 and
//! the row D X_rr − u ≥ 0 replace coordinate j and its equality, and X_rj, X_jj are
//! substituted everywhere else. The reduced SDP has the **same optimal value**.
//!
//! The typical case is a binary variable of an order-1 moment relaxation that enters only
//! linear rows, s² = s (α = 1, β = 0: 0 ≤ L(s) ≤ L(1)); a ±1 variable that enters only linear
//! rows (α = 0, β = 1: |L(x)| ≤ L(1)) is another.
//!
//! **Recovery.** X: a = t₁ p + u, X_jj = αa + βp, and row j completed across {r} (X_kj =
//! X_kr a/p, the maximum-determinant completion), which is PSD because p X_jj ≥ a². y: the
//! multiplier of the eliminated equality is chosen so that S = C − 𝒜ᵀy is PSD whenever the
//! reduced slack is: with γ_jj, γ_rj the entries of C − Σ yᵢAᵢ over the other rows, g =
//! αγ_jj + 2γ_rj (the reduced slack s̃_u of u minus ν) and ν ≥ 0 the multiplier of
//! D X_rr − u ≥ 0, taking S_jj = (g + 2ν)/D makes the Schur complement of S_jj in S equal to
//! the reduced slack plus Dν·s̃_u/(ν + s̃_u)·e_r e_rᵀ ⪰ 0 (tests/leaf.rs checks C − 𝒜ᵀy ⪰ 0).
//!
//! A kept row proportional to an eliminated equality becomes empty (coefficients that cancel
//! to rounding are zero) and is dropped when 0 is within its bounds; otherwise nothing is
//! eliminated and the solver sees the original problem.
use faer::Mat;

use crate::sdp::{SdpConstraint, SdpProblem, SymMatrix};
use crate::solver::{SdpSolution, SdpStatus, c_minus_adjoint};

/// D² = α² + 4β must exceed this fraction of α² + 4|β|: a flat 2 × 2 cone (t₁ = t₂) would
/// leave u without an interior.
const OPEN_CONE: f64 = 1e-10;
/// |α|, |β| above this leave the coordinate in the block (X_jj would be a huge multiple of
/// the other entries, and the substituted coefficients could overflow).
const MAX_RATIO: f64 = 1e8;
/// A substituted coefficient that is a sum of parts cancelling to within this fraction of
/// their magnitudes is zero: a row proportional to the eliminated equality becomes empty
/// instead of a row of rounding noise (which the row scaling would blow up into a false
/// constraint).
const CANCEL: f64 = 1e-14;

/// One eliminated coordinate.
#[derive(Debug, Clone)]
struct Leaf {
    block: usize,
    /// The coordinate and its partner, in the original block.
    j: usize,
    r: usize,
    /// The equality X_jj = α X_rj + β X_rr (original constraint index) and its (j, j) entry.
    row: usize,
    e_jj: f64,
    alpha: f64,
    beta: f64,
    t1: f64,
    d: f64,
}

/// An [`SdpProblem`] with its leaf coordinates eliminated (module docs), and what maps a
/// solution back.
#[derive(Debug, Clone)]
pub struct LeafElimination {
    reduced: SdpProblem,
    leaves: Vec<Leaf>,
    /// Per block: original coordinate → reduced coordinate (None for a leaf).
    maps: Vec<Vec<Option<usize>>>,
    /// The original constraint behind each of the first reduced constraints (the leaves'
    /// rows D X_rr − u ≥ 0 follow, in the order of the leaves).
    kept_rows: Vec<usize>,
    /// The original number of nonnegative variables (the leaves' u come right after them).
    n_nonneg: usize,
    /// The original numbers of constraints and of linear variables.
    n_rows: usize,
    n_lin: usize,
}

/// The value of entry (p, q) of `m` (p ≠ q: the off-diagonal entry, counted once).
fn entry_value(m: &SymMatrix, p: usize, q: usize) -> f64 {
    let (lo, hi) = if p <= q { (p, q) } else { (q, p) };
    let mut v = 0.0;
    for &(i, j, w) in &m.entries {
        if i == lo && j == hi {
            v += w;
        }
    }
    for t in &m.low_rank {
        v += 0.5 * t.weight * (t.a[p] * t.b[q] + t.b[p] * t.a[q]);
    }
    v
}

/// The coordinates `m` touches, sorted and without repeats (entries by their indices, a
/// term by the supports of both factors).
fn touched(m: &SymMatrix, out: &mut Vec<usize>) {
    out.clear();
    for &(i, j, v) in &m.entries {
        if v != 0.0 {
            out.push(i);
            out.push(j);
        }
    }
    for t in &m.low_rank {
        if t.weight == 0.0 {
            continue;
        }
        out.extend(t.a.iter().enumerate().filter(|(_, v)| **v != 0.0).map(|(i, _)| i));
        out.extend(t.b.iter().enumerate().filter(|(_, v)| **v != 0.0).map(|(i, _)| i));
    }
    out.sort_unstable();
    out.dedup();
}

/// A candidate (block, j, r, row, α, β, e_jj) from one equality row, if the row qualifies.
fn candidates_of(p: &SdpProblem, i: usize, con: &SdpConstraint, buf: &mut Vec<usize>) -> Vec<Leaf> {
    let mut out = Vec::new();
    if !(con.lower == 0.0 && con.upper == 0.0 && con.a_lin.is_empty()) {
        return out;
    }
    let mut blocks = con.a_blocks.iter().enumerate().filter(|(_, a)| !a.is_empty());
    let (Some((b, a)), None) = (blocks.next(), blocks.next()) else {
        return out;
    };
    touched(a, buf);
    if buf.len() != 2 || p.blocks[b] < 2 {
        return out;
    }
    let (x, y) = (buf[0], buf[1]);
    for (j, r) in [(x, y), (y, x)] {
        let e_jj = entry_value(a, j, j);
        if e_jj == 0.0 || !e_jj.is_finite() {
            continue;
        }
        let alpha = -2.0 * entry_value(a, r, j) / e_jj;
        let beta = -entry_value(a, r, r) / e_jj;
        if !(alpha.abs() <= MAX_RATIO && beta.abs() <= MAX_RATIO) {
            continue;
        }
        let disc = alpha * alpha + 4.0 * beta;
        // NaN (from an infinite ratio) fails the test too.
        let open = disc > OPEN_CONE * (alpha * alpha + 4.0 * beta.abs());
        if !open {
            continue;
        }
        let d = disc.sqrt();
        out.push(Leaf { block: b, j, r, row: i, e_jj, alpha, beta, t1: 0.5 * (alpha - d), d });
    }
    out
}

/// Whether `m` ties coordinate j to anything but j and r (structurally: entries and the
/// supports of term factors).
fn couples_elsewhere(m: &SymMatrix, j: usize, r: usize) -> bool {
    let other = |k: usize| k != j && k != r;
    for &(p, q, v) in &m.entries {
        if v != 0.0 && ((p == j && other(q)) || (q == j && other(p))) {
            return true;
        }
    }
    for t in &m.low_rank {
        if t.weight == 0.0 {
            continue;
        }
        let far = |f: &[f64]| f.iter().enumerate().any(|(k, v)| *v != 0.0 && other(k));
        if (t.a[j] != 0.0 && far(&t.b)) || (t.b[j] != 0.0 && far(&t.a)) {
            return true;
        }
    }
    false
}

impl LeafElimination {
    /// The elimination of every leaf coordinate of `problem` (module docs), or `None` when
    /// there is none or `problem` fails [`SdpProblem::validate`] (a solver reports that
    /// error).
    pub fn new(problem: &SdpProblem) -> Option<Self> {
        problem.validate().ok()?;
        Self::new_validated(problem)
    }

    /// [`Self::new`] on a problem known to pass [`SdpProblem::validate`].
    pub(crate) fn new_validated(problem: &SdpProblem) -> Option<Self> {
        let mut buf = Vec::new();
        let mut cands: Vec<Leaf> = Vec::new();
        for (i, con) in problem.constraints.iter().enumerate() {
            cands.extend(candidates_of(problem, i, con, &mut buf));
        }
        if cands.is_empty() {
            return None;
        }
        cands.sort_by_key(|c| (c.block, c.j, c.row));
        let nb = problem.blocks.len();
        let mut is_leaf: Vec<Vec<bool>> = problem.blocks.iter().map(|&n| vec![false; n]).collect();
        let mut is_partner = is_leaf.clone();
        let mut leaves: Vec<Leaf> = Vec::new();
        for c in cands {
            let (b, j, r) = (c.block, c.j, c.r);
            if is_leaf[b][j] || is_leaf[b][r] || is_partner[b][j] {
                continue;
            }
            let ties = couples_elsewhere(&problem.c_blocks[b], j, r)
                || problem
                    .constraints
                    .iter()
                    .enumerate()
                    .any(|(i, con)| i != c.row && couples_elsewhere(&con.a_blocks[b], j, r));
            if ties {
                continue;
            }
            is_leaf[b][j] = true;
            is_partner[b][r] = true;
            leaves.push(c);
        }
        if leaves.is_empty() {
            return None;
        }
        let maps: Vec<Vec<Option<usize>>> = is_leaf
            .iter()
            .map(|l| {
                let mut next = 0;
                l.iter()
                    .map(|&leaf| {
                        (!leaf).then(|| {
                            next += 1;
                            next - 1
                        })
                    })
                    .collect()
            })
            .collect();
        let nl = leaves.len();
        let nn = problem.n_nonneg;
        let lin_map = |k: usize| if k < nn { k } else { k + nl };
        let sides: Vec<usize> = (0..nb)
            .map(|b| problem.blocks[b] - is_leaf[b].iter().filter(|&&l| l).count())
            .collect();
        let mut reduced = SdpProblem {
            blocks: sides.clone(),
            n_nonneg: nn + nl,
            n_free: problem.n_free,
            c_blocks: Vec::with_capacity(nb),
            c_lin: Vec::with_capacity(problem.n_lin() + nl),
            offset: problem.offset,
            constraints: Vec::with_capacity(problem.constraints.len()),
        };
        let mut finite = true;
        let mut reduce = |b: usize, m: &SymMatrix, lin: &mut Vec<(usize, f64)>| {
            let out = reduce_matrix(m, &maps[b], sides[b], &leaves, b, nn, lin);
            finite &= out.entries.iter().all(|e| e.2.is_finite())
                && lin.iter().all(|(_, v)| v.is_finite());
            out
        };
        let mut c_u = Vec::new();
        for b in 0..nb {
            reduced.c_blocks.push(reduce(b, &problem.c_blocks[b], &mut c_u));
        }
        reduced.c_lin.extend_from_slice(&problem.c_lin[..nn]);
        reduced.c_lin.resize(nn + nl, 0.0);
        for &(k, v) in &c_u {
            reduced.c_lin[k] += v;
        }
        reduced.c_lin.extend_from_slice(&problem.c_lin[nn..]);
        let defining: Vec<usize> = leaves.iter().map(|l| l.row).collect();
        let mut kept_rows = Vec::with_capacity(problem.constraints.len());
        for (i, con) in problem.constraints.iter().enumerate() {
            if defining.contains(&i) {
                continue;
            }
            let mut a_lin: Vec<(usize, f64)> =
                con.a_lin.iter().map(|&(k, v)| (lin_map(k), v)).collect();
            let a_blocks: Vec<SymMatrix> =
                (0..nb).map(|b| reduce(b, &con.a_blocks[b], &mut a_lin)).collect();
            if a_blocks.iter().all(SymMatrix::is_empty) && a_lin.iter().all(|(_, v)| *v == 0.0) {
                // A multiple of eliminated equalities: 0 ∈ [l, u] holds it; otherwise the
                // original is infeasible, which the solver is left to certify on it.
                if con.lower <= 0.0 && 0.0 <= con.upper {
                    continue;
                }
                return None;
            }
            reduced.constraints.push(SdpConstraint {
                a_blocks,
                a_lin,
                lower: con.lower,
                upper: con.upper,
            });
            kept_rows.push(i);
        }
        if !finite {
            return None;
        }
        for (l, leaf) in leaves.iter().enumerate() {
            let mut con = SdpConstraint::new(&reduced.blocks, 0.0, f64::INFINITY);
            let r = maps[leaf.block][leaf.r].unwrap_or(0);
            con.a_blocks[leaf.block].add_entry(r, r, leaf.d);
            con.a_lin.push((nn + l, -1.0));
            reduced.constraints.push(con);
        }
        let (n_rows, n_lin) = (problem.constraints.len(), problem.n_lin());
        Some(Self { reduced, leaves, maps, kept_rows, n_nonneg: nn, n_rows, n_lin })
    }

    /// The reduced SDP.
    pub fn problem(&self) -> &SdpProblem {
        &self.reduced
    }

    /// The eliminated coordinates as (block, coordinate, partner), in the original indices.
    pub fn leaves(&self) -> Vec<(usize, usize, usize)> {
        self.leaves.iter().map(|l| (l.block, l.j, l.r)).collect()
    }

    /// Maps a solution of [`Self::problem`] to one of `original` (the problem this was built
    /// from; module docs for the formulas) and evaluates its objectives and residuals there.
    /// A solution that does not fit [`Self::problem`] ([`SdpSolution::check_shapes`]), or a
    /// malformed `original` or one of other shapes, is returned unchanged.
    pub fn recover(&self, original: &SdpProblem, sol: SdpSolution) -> SdpSolution {
        if original.validate().is_err() {
            return sol;
        }
        self.recover_valid(original, sol)
    }

    /// [`Self::recover`] on an `original` known to pass [`SdpProblem::validate`].
    pub(crate) fn recover_valid(&self, original: &SdpProblem, sol: SdpSolution) -> SdpSolution {
        self.recover_with(original, sol, Vec::new())
    }

    /// [`Self::recover_valid`] given, for some blocks b, C_b − Σᵢ yᵢ A_{i,b} on
    /// [`Self::problem`] at the solution's y (the range reduction's
    /// [`crate::RangeReduction::map_back`] builds it; `None` or a missing entry is computed
    /// here).
    pub(crate) fn recover_with(
        &self,
        original: &SdpProblem,
        mut sol: SdpSolution,
        mut reduced_dual: Vec<Option<Mat<f64>>>,
    ) -> SdpSolution {
        let red = &self.reduced;
        let shapes_match = original.blocks.len() == red.blocks.len()
            && original.blocks.iter().zip(&self.maps).all(|(&n, map)| n == map.len())
            && original.constraints.len() == self.n_rows
            && original.n_lin() == self.n_lin
            && original.n_nonneg == self.n_nonneg
            && sol.check_shapes(red).is_ok();
        if !shapes_match {
            return sol;
        }
        let (nn, nl) = (self.n_nonneg, self.leaves.len());
        let ray = sol.status == SdpStatus::Infeasible;
        // y: the kept rows' multipliers, then each eliminated equality's (module docs).
        let mut y = vec![0.0; original.constraints.len()];
        for (k, &i) in self.kept_rows.iter().enumerate() {
            y[i] = sol.y[k];
        }
        for (l, leaf) in self.leaves.iter().enumerate() {
            let (b, j, r) = (leaf.block, leaf.j, leaf.r);
            let (mut g_jj, mut g_rj) = if ray {
                (0.0, 0.0)
            } else {
                (entry_value(&original.c_blocks[b], j, j), entry_value(&original.c_blocks[b], r, j))
            };
            for (k, &i) in self.kept_rows.iter().enumerate() {
                let yi = sol.y[k];
                let a = &original.constraints[i].a_blocks[b];
                if yi != 0.0 && !a.is_empty() {
                    g_jj -= yi * entry_value(a, j, j);
                    g_rj -= yi * entry_value(a, r, j);
                }
            }
            let nu = sol.y[self.kept_rows.len() + l];
            let g = leaf.alpha * g_jj + 2.0 * g_rj;
            let s_jj = ((g + 2.0 * nu) / leaf.d).max(0.0);
            y[leaf.row] = (g_jj - s_jj) / leaf.e_jj;
        }
        // X: the kept coordinates, then each leaf completed across its partner.
        let mut x_blocks = Vec::with_capacity(red.blocks.len());
        let mut s_blocks = Vec::with_capacity(red.blocks.len());
        let mut dual = vec![None; red.blocks.len()];
        for (b, &n) in original.blocks.iter().enumerate() {
            let map = &self.maps[b];
            if map.iter().all(Option::is_some) {
                x_blocks.push(sol.x_blocks[b].clone());
                s_blocks.push(sol.s_blocks.get(b).cloned().unwrap_or_else(|| Mat::zeros(n, n)));
                continue;
            }
            let xr = &sol.x_blocks[b];
            let mut x = Mat::<f64>::zeros(n, n);
            for (i, mi) in map.iter().enumerate() {
                for (j, mj) in map.iter().enumerate() {
                    if let (Some(p), Some(q)) = (mi, mj) {
                        x[(i, j)] = xr[(*p, *q)];
                    }
                }
            }
            for (l, leaf) in self.leaves.iter().enumerate().filter(|(_, l)| l.block == b) {
                let (j, r) = (leaf.j, leaf.r);
                let p = x[(r, r)];
                // p = 0 forces a = 0 (and X_jj = 0) in the 2 × 2 cone.
                let a = if p > 0.0 { leaf.t1 * p + sol.x_lin[nn + l] } else { 0.0 };
                let ratio = if p > 0.0 { a / p } else { 0.0 };
                for k in 0..n {
                    if k != j {
                        let v = x[(k, r)] * ratio;
                        x[(k, j)] = v;
                        x[(j, k)] = v;
                    }
                }
                x[(j, j)] = leaf.alpha * a + leaf.beta * p;
            }
            x_blocks.push(x);
            let (s, z) = self.slack(
                original,
                &sol,
                &y,
                b,
                ray,
                reduced_dual.get_mut(b).and_then(Option::take),
            );
            s_blocks.push(s);
            dual[b] = z;
        }
        let mut x_lin = sol.x_lin[..nn].to_vec();
        x_lin.extend_from_slice(&sol.x_lin[nn + nl..]);
        let s_lin = sol.s_lin.get(..nn).map_or_else(Vec::new, <[f64]>::to_vec);
        sol.x_blocks = x_blocks;
        sol.s_blocks = s_blocks;
        sol.x_lin = x_lin;
        sol.s_lin = s_lin;
        sol.y = y;
        if sol.status != SdpStatus::Infeasible && sol.status != SdpStatus::Unbounded {
            // The shapes were checked above (the only error).
            let _ = sol.evaluate_with(original, &dual);
        }
        sol
    }

    /// Block b's dual slack on `original`: C − 𝒜ᵀy (−𝒜ᵀy for a ray) less the reduced dual
    /// residual on the kept coordinates, so that the residual is the reduced solve's; and,
    /// but for a ray, C − 𝒜ᵀy itself (the residual's matrix). `reduced_dual` is the reduced
    /// problem's C − 𝒜ᵀy at the solution's y, if the caller has it.
    fn slack(
        &self,
        original: &SdpProblem,
        sol: &SdpSolution,
        y: &[f64],
        b: usize,
        ray: bool,
        reduced_dual: Option<Mat<f64>>,
    ) -> (Mat<f64>, Option<Mat<f64>>) {
        let n = original.blocks[b];
        let start = if ray { Mat::zeros(n, n) } else { original.c_blocks[b].to_dense() };
        let mut s = c_minus_adjoint(original, b, y, start);
        if ray {
            return (s, None);
        }
        let z = s.clone();
        let red = &self.reduced;
        let k = red.blocks[b];
        let mut res = reduced_dual
            .unwrap_or_else(|| c_minus_adjoint(red, b, &sol.y, red.c_blocks[b].to_dense()));
        if let Some(sr) = sol.s_blocks.get(b) {
            for q in 0..k {
                for p in 0..k {
                    res[(p, q)] -= sr[(p, q)];
                }
            }
        }
        let map = &self.maps[b];
        for (i, mi) in map.iter().enumerate() {
            for (j, mj) in map.iter().enumerate() {
                if let (Some(p), Some(q)) = (mi, mj) {
                    s[(i, j)] -= res[(*p, *q)];
                }
            }
        }
        (s, Some(z))
    }
}

/// `m` (block b) without its leaf coordinates: entries and term factors re-indexed, and the
/// leaves' entries X_jj, X_rj substituted (X_rj = t₁X_rr + u, X_jj = αX_rj + βX_rr) into an
/// X_rr entry and coefficients on u appended to `lin`.
fn reduce_matrix(
    m: &SymMatrix,
    map: &[Option<usize>],
    side: usize,
    leaves: &[Leaf],
    b: usize,
    n_nonneg: usize,
    lin: &mut Vec<(usize, f64)>,
) -> SymMatrix {
    if map.iter().all(Option::is_some) {
        return m.clone();
    }
    let mut out = SymMatrix::zeros(side);
    if m.is_empty() {
        return out;
    }
    for &(p, q, v) in &m.entries {
        if let (Some(p), Some(q)) = (map[p], map[q]) {
            out.entries.push((p, q, v));
        }
    }
    for t in &m.low_rank {
        let restrict = |f: &[f64]| -> Vec<f64> {
            let mut g = vec![0.0; side];
            for (i, &v) in f.iter().enumerate() {
                if let Some(k) = map[i] {
                    g[k] = v;
                }
            }
            g
        };
        let (a, bb) = (restrict(&t.a), restrict(&t.b));
        if a.iter().any(|v| *v != 0.0) && bb.iter().any(|v| *v != 0.0) {
            out.add_outer(t.weight, a, bb);
        }
    }
    // The X_rr coefficient each partner gets, with the magnitudes of its parts.
    let mut on_rr: Vec<(usize, f64, f64)> = Vec::new();
    for (l, leaf) in leaves.iter().enumerate().filter(|(_, l)| l.block == b) {
        let (j, r) = (leaf.j, leaf.r);
        let v_jj = entry_value(m, j, j);
        let v_rj = entry_value(m, r, j);
        if v_jj == 0.0 && v_rj == 0.0 {
            continue;
        }
        // ⟨M, X⟩ ∋ v_jj X_jj + 2 v_rj X_rj = (v_jj α + 2 v_rj)(t₁ p + u) + v_jj β p.
        let (pa, pb) = (v_jj * leaf.alpha, 2.0 * v_rj);
        let mut on_a = pa + pb;
        if on_a.abs() <= CANCEL * (pa.abs() + pb.abs()) {
            on_a = 0.0;
        }
        let (qa, qb) = (on_a * leaf.t1, v_jj * leaf.beta);
        let rr = map[r].unwrap_or(0);
        match on_rr.iter_mut().find(|e| e.0 == rr) {
            Some(e) => {
                e.1 += qa + qb;
                e.2 += qa.abs() + qb.abs();
            }
            None => on_rr.push((rr, qa + qb, qa.abs() + qb.abs())),
        }
        if on_a != 0.0 {
            lin.push((n_nonneg + l, on_a));
        }
    }
    // Each partner's entry is merged with the matrix's own (r, r) entries, so that a row
    // proportional to an eliminated equality cancels there too.
    for (rr, add, size) in on_rr {
        let own: f64 = out.entries.iter().filter(|e| e.0 == rr && e.1 == rr).map(|e| e.2).sum();
        let own_size: f64 =
            out.entries.iter().filter(|e| e.0 == rr && e.1 == rr).map(|e| e.2.abs()).sum();
        out.entries.retain(|e| !(e.0 == rr && e.1 == rr));
        let total = own + add;
        if total.abs() > CANCEL * (size + own_size) {
            out.entries.push((rr, rr, total));
        }
    }
    out
}
