//! The interior-point method's internal form of an [`SdpProblem`]:
//!
//! min ⟨C, X⟩ + c_lᵀx_l + c_fᵀx_f  s.t.  𝒜(X) + B x_l + B_f x_f = b,  X ⪰ 0, x_l ≥ 0,
//!
//! with range constraints split into rows with slacks (part of x_l), rows scaled to unit norm
//! and the objective scaled. Every constraint matrix is a list of terms w·½(a bᵀ + b aᵀ) whose
//! vectors come from one per-block dictionary W = [unit vectors | dense columns], so that
//! WᵀXW and WᵀZ⁻¹W computed once per iteration give every Schur-complement entry.

use std::collections::HashMap;

use faer::Mat;

use crate::hash::{MixState, mix_words};
use crate::sdp::{SdpProblem, SymMatrix};

/// The factor dictionary of one PSD block.
pub(crate) struct BlockModel {
    /// Side n of the block.
    pub n: usize,
    /// Objective C (dense, scaled).
    pub c: Mat<f64>,
    /// Matrix index of each unit factor e_i (dictionary entries 0..units.len()).
    pub units: Vec<usize>,
    /// Dense factors as columns (n × nd); dictionary entries units.len()...
    pub dense: Mat<f64>,
    /// Whether some term pairs two dense factors (then 𝒜ᵀ needs W_d S W_dᵀ).
    pub has_dense_pairs: bool,
}

impl BlockModel {
    pub(crate) fn n_units(&self) -> usize {
        self.units.len()
    }
    pub(crate) fn n_dense(&self) -> usize {
        self.dense.ncols()
    }
    pub(crate) fn r(&self) -> usize {
        self.units.len() + self.dense.ncols()
    }
}

/// One term w·½(a_p a_qᵀ + a_q a_pᵀ) of a row, with p ≤ q in the block's dictionary (so a
/// unit–dense pair has its unit first).
#[derive(Clone, Copy)]
pub(crate) struct Term {
    pub block: u32,
    pub p: u32,
    pub q: u32,
    pub w: f64,
}

/// How an internal row maps back to a user constraint.
#[derive(Clone, Copy)]
pub(crate) struct RowOrigin {
    pub constraint: usize,
    pub scale: f64,
}

pub(crate) struct Model {
    pub blocks: Vec<BlockModel>,
    /// Per block, the rows with terms in it, increasing, as (row, start, end): the row's terms
    /// in that block are terms[start..end] (the Schur complement pairs rows block by block).
    pub block_rows: Vec<Vec<(usize, usize, usize)>>,
    /// Terms of row i are terms[row_start[i]..row_start[i + 1]], grouped by block.
    pub terms: Vec<Term>,
    pub row_start: Vec<usize>,
    pub b: Vec<f64>,
    /// Columns of B (nonnegative variables: user ones, then slacks) as (row, value).
    pub lp_cols: Vec<Vec<(usize, f64)>>,
    pub c_lp: Vec<f64>,
    /// Columns of B_f (free variables).
    pub free_cols: Vec<Vec<(usize, f64)>>,
    pub c_free: Vec<f64>,
    pub rows: Vec<RowOrigin>,
    /// The slack column (index into lp_cols) of each row, if it has one.
    pub slack_of_row: Vec<Option<usize>>,
    /// Lower and upper bounds of every user constraint.
    pub user_bounds: Vec<(f64, f64)>,
    /// Objective scale: C_internal = C_user / obj_scale.
    pub obj_scale: f64,
    /// Number of user nonnegative variables (the first lp columns).
    pub n_user_nonneg: usize,
    /// A user constraint 0 ∈ [l, u] with no coefficients was violated: trivially infeasible.
    pub trivially_infeasible: bool,
    /// Frobenius norm of every internal row's part in each PSD block (row-major, m × blocks)
    /// and of its nonnegative part (slack included): the unscaled starting point is sized
    /// by them.
    pub row_block_norms: Vec<f64>,
    pub row_lp_norms: Vec<f64>,
}

struct DictBuilder {
    n: usize,
    units: Vec<usize>,
    unit_index: Vec<Option<usize>>,
    /// The dense factors one after another, n values each (the columns of
    /// [`BlockModel::dense`]): one growing buffer rather than an allocation per factor.
    dense: Vec<f64>,
    n_dense: usize,
    /// The first dense factor with each hash of its bits ([`bits_hash`]), so that a factor
    /// met again is found without building a key.
    by_hash: HashMap<u64, usize, MixState>,
    /// Factors whose hash an earlier, different factor has (rare), by their bits.
    collided: HashMap<Vec<u64>, usize, MixState>,
}

/// The mix of the bit patterns of `v`.
fn bits_hash(v: &[f64]) -> u64 {
    mix_words(v.iter().map(|x| x.to_bits()))
}

enum Factor {
    Unit(usize),
    Dense(usize),
}

impl DictBuilder {
    fn new(n: usize) -> Self {
        Self {
            n,
            units: Vec::new(),
            unit_index: vec![None; n],
            dense: Vec::new(),
            n_dense: 0,
            by_hash: HashMap::default(),
            collided: HashMap::default(),
        }
    }

    fn unit(&mut self, i: usize) -> Factor {
        let k = match self.unit_index[i] {
            Some(k) => k,
            None => {
                self.units.push(i);
                self.unit_index[i] = Some(self.units.len() - 1);
                self.units.len() - 1
            }
        };
        Factor::Unit(k)
    }

    /// A vector as (factor, scale) with the vector = scale·factor; None for the zero vector.
    fn vector(&mut self, v: &[f64]) -> Option<(Factor, f64)> {
        let mut nz = v.iter().enumerate().filter(|(_, x)| **x != 0.0).map(|(i, _)| i);
        match (nz.next(), nz.next()) {
            (None, _) => None,
            (Some(i), None) => Some((self.unit(i), v[i])),
            _ => {
                let next = self.n_dense;
                let h = bits_hash(v);
                let n = self.n;
                let dense = &self.dense;
                let same = |k: usize| {
                    let col = &dense[k * n..(k + 1) * n];
                    col.len() == v.len()
                        && col.iter().zip(v).all(|(a, b)| a.to_bits() == b.to_bits())
                };
                let k = match self.by_hash.get(&h).copied() {
                    None => {
                        self.by_hash.insert(h, next);
                        next
                    }
                    Some(k) if same(k) => k,
                    Some(_) => {
                        let key: Vec<u64> = v.iter().map(|x| x.to_bits()).collect();
                        *self.collided.entry(key).or_insert(next)
                    }
                };
                if k == next {
                    self.dense.extend_from_slice(v);
                    self.n_dense += 1;
                }
                Some((Factor::Dense(k), 1.0))
            }
        }
    }

    fn finish(self, c: Mat<f64>) -> (BlockModel, usize) {
        let nu = self.units.len();
        let n = self.n;
        let dense = Mat::<f64>::from_fn(n, self.n_dense, |i, j| self.dense[j * n + i]);
        (BlockModel { n: self.n, c, units: self.units, dense, has_dense_pairs: false }, nu)
    }
}

/// A row before indexing: terms, user nonnegative and free coefficients, rhs, origin.
type RawRow = (Vec<RawTerm>, Vec<(usize, f64)>, Vec<(usize, f64)>, f64, RowOrigin);

struct RawTerm {
    block: usize,
    p: Factor,
    q: Factor,
    w: f64,
}

fn push_matrix(a: &SymMatrix, block: usize, dict: &mut DictBuilder, out: &mut Vec<RawTerm>) {
    for &(i, j, v) in &a.entries {
        if v == 0.0 {
            continue;
        }
        let w = if i == j { v } else { 2.0 * v };
        let p = dict.unit(i);
        let q = dict.unit(j);
        out.push(RawTerm { block, p, q, w });
    }
    for t in &a.low_rank {
        if t.weight == 0.0 {
            continue;
        }
        let (Some((p, sa)), Some((q, sb))) = (dict.vector(&t.a), dict.vector(&t.b)) else {
            continue;
        };
        out.push(RawTerm { block, p, q, w: t.weight * sa * sb });
    }
}

/// ‖A‖²_F. A row of one term and no entries sums its squares directly; otherwise A is added
/// into `scratch.dense` (zero on entry and on return, side ≥ A's) rather than into a fresh
/// dense matrix, and summed over the rows and columns A touches only: the same nonzero squares in the same order as a sum over the whole matrix (the
/// skipped entries are exact zeros), without an allocation per row or n² work for a row that
/// touches a few coordinates.
fn frob2_of(a: &SymMatrix, scratch: &mut NormScratch) -> f64 {
    if a.is_empty() {
        return 0.0;
    }
    let n = a.dim;
    let NormScratch { dense, touched, support } = scratch;
    for &(i, j, _) in &a.entries {
        touched[i] = true;
        touched[j] = true;
    }
    for t in &a.low_rank {
        for (k, (x, y)) in t.a.iter().zip(&t.b).enumerate() {
            if *x != 0.0 || *y != 0.0 {
                touched[k] = true;
            }
        }
    }
    support.clear();
    for (k, flag) in touched[..n].iter_mut().enumerate() {
        if *flag {
            support.push(k);
            *flag = false;
        }
    }
    if let ([], [t]) = (a.entries.as_slice(), a.low_rank.as_slice()) {
        // One term (most rows): each value w·(a_i b_j + b_i a_j) is what add_scaled_to would
        // add to the zero scratch entry (0 + v squares to v²), so the same sum without the
        // writes and the reset.
        let w = 0.5 * t.weight;
        let mut s = 0.0;
        for &j in support.iter() {
            let (aj, bj) = (t.a[j], t.b[j]);
            for &i in support.iter() {
                let v = w * (t.a[i] * bj + t.b[i] * aj);
                s += v * v;
            }
        }
        return s;
    }
    // The scratch is zeros between calls (reset with +0 below): no −0 in it.
    a.add_scaled_to_clean(dense, 1.0);
    let mut s = 0.0;
    for &j in support.iter() {
        let col = dense.col_as_slice_mut(j);
        for &i in support.iter() {
            s += col[i] * col[i];
            col[i] = 0.0;
        }
    }
    s
}

/// Work space of [`frob2_of`].
struct NormScratch {
    dense: Mat<f64>,
    touched: Vec<bool>,
    support: Vec<usize>,
}

impl Model {
    /// `scale`: rows to unit norm; `scale_obj`: the objective to norm ≤ 1.
    pub(crate) fn new(p: &SdpProblem, scale: bool, scale_obj: bool) -> Self {
        let nb = p.blocks.len();
        let mut dicts: Vec<DictBuilder> = p.blocks.iter().map(|&n| DictBuilder::new(n)).collect();
        let mut c_dense: Vec<Mat<f64>> = p.c_blocks.iter().map(|c| c.to_dense()).collect();
        let mut cn2: f64 = c_dense.iter().map(super::dense::norm2).sum();
        cn2 += p.c_lin.iter().map(|v| v * v).sum::<f64>();
        let obj_scale = if scale_obj { cn2.sqrt().max(1.0) } else { 1.0 };
        for c in &mut c_dense {
            for j in 0..c.ncols() {
                for v in c.col_as_slice_mut(j) {
                    *v /= obj_scale;
                }
            }
        }

        let nn = p.n_nonneg;
        let side = p.blocks.iter().copied().max().unwrap_or(0);
        let mut norm_scratch = NormScratch {
            dense: Mat::<f64>::zeros(side, side),
            touched: vec![false; side],
            support: Vec::with_capacity(side),
        };
        let mut raw_rows: Vec<RawRow> = Vec::new();
        // Row by row as the rows are made (m × blocks, row-major).
        let mut row_block_norms = Vec::new();
        let mut block_n2: Vec<f64> = Vec::with_capacity(nb);
        let mut lp_extra: Vec<(usize, f64)> = Vec::new(); // slack column: (row, coefficient)
        let mut trivially_infeasible = false;
        for (ci, con) in p.constraints.iter().enumerate() {
            let lo = con.lower.is_finite();
            let hi = con.upper.is_finite();
            if !lo && !hi {
                continue;
            }
            block_n2.clear();
            block_n2.extend(con.a_blocks.iter().map(|a| frob2_of(a, &mut norm_scratch)));
            let mut n2: f64 = block_n2.iter().sum();
            n2 += con.a_lin.iter().map(|(_, v)| v * v).sum::<f64>();
            if n2 == 0.0 {
                if (lo && con.lower > 0.0) || (hi && con.upper < 0.0) {
                    trivially_infeasible = true;
                }
                continue;
            }
            let rho = if scale { n2.sqrt() } else { 1.0 };
            // (rhs, slack coefficient) of the one or two internal rows.
            let mut sides = [(0.0, 0.0); 2];
            let n_sides = if con.lower == con.upper {
                sides[0] = (con.lower, 0.0);
                1
            } else {
                let mut k = 0;
                if lo {
                    sides[k] = (con.lower, -1.0);
                    k += 1;
                }
                if hi {
                    sides[k] = (con.upper, 1.0);
                    k += 1;
                }
                k
            };
            for &(rhs, slack) in &sides[..n_sides] {
                let n_terms = con.a_blocks.iter().map(|a| a.entries.len() + a.low_rank.len()).sum();
                let mut terms = Vec::with_capacity(n_terms);
                for (b, a) in con.a_blocks.iter().enumerate() {
                    push_matrix(a, b, &mut dicts[b], &mut terms);
                }
                for t in &mut terms {
                    t.w /= rho;
                }
                let mut lin = Vec::new();
                let mut free = Vec::new();
                for &(k, v) in &con.a_lin {
                    if k < nn { lin.push((k, v / rho)) } else { free.push((k - nn, v / rho)) }
                }
                let row = raw_rows.len();
                if slack != 0.0 {
                    // The slack measures the scaled row, so it is O(1) like the others.
                    lp_extra.push((row, slack));
                }
                raw_rows.push((
                    terms,
                    lin,
                    free,
                    rhs / rho,
                    RowOrigin { constraint: ci, scale: rho },
                ));
                row_block_norms.extend(block_n2.iter().map(|v| v.sqrt() / rho));
            }
        }

        let mut blocks = Vec::with_capacity(nb);
        let mut n_units = Vec::with_capacity(nb);
        for (d, c) in dicts.into_iter().zip(c_dense) {
            let (bm, nu) = d.finish(c);
            blocks.push(bm);
            n_units.push(nu);
        }
        let index = |f: &Factor, b: usize| -> usize {
            match *f {
                Factor::Unit(k) => k,
                Factor::Dense(k) => n_units[b] + k,
            }
        };
        let mut terms = Vec::new();
        let mut row_start = vec![0];
        let mut bvec = Vec::new();
        let mut rows = Vec::new();
        let mut lp_cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); nn];
        let mut free_cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); p.n_free];
        let mut row_lp_norms = Vec::with_capacity(raw_rows.len());
        for (r, (mut raw, lin, free, rhs, origin)) in raw_rows.into_iter().enumerate() {
            row_lp_norms.push(lin.iter().map(|(_, v)| v * v).sum::<f64>().sqrt());
            raw.sort_by_key(|t| t.block);
            for t in raw {
                let (mut pi, mut qi) = (index(&t.p, t.block), index(&t.q, t.block));
                if pi > qi {
                    std::mem::swap(&mut pi, &mut qi);
                }
                if pi >= n_units[t.block] {
                    blocks[t.block].has_dense_pairs = true;
                }
                terms.push(Term { block: t.block as u32, p: pi as u32, q: qi as u32, w: t.w });
            }
            row_start.push(terms.len());
            for (k, v) in lin {
                lp_cols[k].push((r, v));
            }
            for (k, v) in free {
                free_cols[k].push((r, v));
            }
            bvec.push(rhs);
            rows.push(origin);
        }
        let mut c_lp: Vec<f64> = p.c_lin[..nn].iter().map(|v| v / obj_scale).collect();
        let mut slack_of_row = vec![None; bvec.len()];
        for (row, coef) in lp_extra {
            row_lp_norms[row] = row_lp_norms[row].hypot(coef);
            slack_of_row[row] = Some(lp_cols.len());
            lp_cols.push(vec![(row, coef)]);
            c_lp.push(0.0);
        }
        let c_free = p.c_lin[nn..].iter().map(|v| v / obj_scale).collect();
        let mut block_rows = vec![Vec::new(); nb];
        for r in 0..row_start.len() - 1 {
            let mut k = row_start[r];
            while k < row_start[r + 1] {
                let b = terms[k].block as usize;
                let start = k;
                while k < row_start[r + 1] && terms[k].block as usize == b {
                    k += 1;
                }
                block_rows[b].push((r, start, k));
            }
        }
        Model {
            blocks,
            block_rows,
            terms,
            row_start,
            b: bvec,
            lp_cols,
            c_lp,
            free_cols,
            c_free,
            rows,
            slack_of_row,
            user_bounds: p.constraints.iter().map(|c| (c.lower, c.upper)).collect(),
            obj_scale,
            n_user_nonneg: nn,
            trivially_infeasible,
            row_block_norms,
            row_lp_norms,
        }
    }

    pub(crate) fn m(&self) -> usize {
        self.b.len()
    }

    /// Replaces the objective by (C_b, c_lin) of the same shapes, scaled as [`Model::new`]
    /// scales it; the constraints and their dictionaries are kept.
    pub(crate) fn set_objective(&mut self, c_blocks: &[SymMatrix], c_lin: &[f64], scale_obj: bool) {
        let mut c_dense: Vec<Mat<f64>> = c_blocks.iter().map(|c| c.to_dense()).collect();
        let mut cn2: f64 = c_dense.iter().map(super::dense::norm2).sum();
        cn2 += c_lin.iter().map(|v| v * v).sum::<f64>();
        let obj_scale = if scale_obj { cn2.sqrt().max(1.0) } else { 1.0 };
        for (bm, c) in self.blocks.iter_mut().zip(&mut c_dense) {
            for j in 0..c.ncols() {
                for v in c.col_as_slice_mut(j) {
                    *v /= obj_scale;
                }
            }
            bm.c = std::mem::replace(c, Mat::zeros(0, 0));
        }
        let nn = self.n_user_nonneg;
        for (k, v) in c_lin[..nn].iter().enumerate() {
            self.c_lp[k] = v / obj_scale;
        }
        for (k, v) in c_lin[nn..].iter().enumerate() {
            self.c_free[k] = v / obj_scale;
        }
        self.obj_scale = obj_scale;
    }

    /// out ← out − B x_l − B_f x_f (the linear variables' part of every row).
    pub(crate) fn subtract_linear(&self, xl: &[f64], xf: &[f64], out: &mut [f64]) {
        for (k, col) in self.lp_cols.iter().enumerate() {
            for &(r, v) in col {
                out[r] -= v * xl[k];
            }
        }
        for (k, col) in self.free_cols.iter().enumerate() {
            for &(r, v) in col {
                out[r] -= v * xf[k];
            }
        }
    }

    pub(crate) fn row_terms(&self, i: usize) -> &[Term] {
        &self.terms[self.row_start[i]..self.row_start[i + 1]]
    }
}
