//! The standard-form SDP that relaxations emit and solvers consume.
//!
//! minimize Σ_b tr(C_b X_b) + c_linᵀ x + offset
//! subject to l_i ≤ Σ_b tr(A_{i,b} X_b) + a_{i,lin}ᵀ x ≤ u_i,  X_b ⪰ 0,
//! x = (x_nonneg ≥ 0, x_free).
//!
//! Matrices are stored in a form that is both inspectable ([`SymMatrix::to_dense`]) and cheap
//! for the interior-point method: sparse symmetric entries plus symmetrized outer products
//! ½·w·(a bᵀ + b aᵀ).

use faer::Mat;

use crate::error::{RelaxError, check_finite};

/// A symmetrized outer product w·½(a bᵀ + b aᵀ).
#[derive(Debug, Clone, PartialEq)]
pub struct SymOuter {
    /// The weight w.
    pub weight: f64,
    /// The vector a (length = the block's side).
    pub a: Vec<f64>,
    /// The vector b (length = the block's side).
    pub b: Vec<f64>,
}

/// A symmetric matrix Σ entries + Σ_k w_k·½(a_k b_kᵀ + b_k a_kᵀ).
///
/// `entries` holds `(i, j, v)` with `i ≤ j`, meaning `A[i][j] = A[j][i] = v` (repeats add up).
/// The two parts add up; either may be empty.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SymMatrix {
    /// Side of the matrix.
    pub dim: usize,
    /// Upper-triangle entries `(i, j, value)`, `i ≤ j`.
    pub entries: Vec<(usize, usize, f64)>,
    /// Low-rank symmetric terms.
    pub low_rank: Vec<SymOuter>,
}

impl SymMatrix {
    /// The zero matrix of side `dim`.
    pub fn zeros(dim: usize) -> Self {
        Self { dim, entries: Vec::new(), low_rank: Vec::new() }
    }

    /// True if it has no entries and no low-rank terms.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty() && self.low_rank.is_empty()
    }

    /// Adds v at (i, j) and (j, i) (once on the diagonal).
    pub fn add_entry(&mut self, i: usize, j: usize, v: f64) {
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        self.entries.push((i, j, v));
    }

    /// Adds w·½(a bᵀ + b aᵀ).
    pub fn add_outer(&mut self, weight: f64, a: Vec<f64>, b: Vec<f64>) {
        self.low_rank.push(SymOuter { weight, a, b });
    }

    /// The upper triangle of a dense symmetric matrix (entries with |v| > `drop_tol`).
    pub fn from_dense(m: &Mat<f64>, drop_tol: f64) -> Self {
        let mut s = Self::zeros(m.nrows());
        for j in 0..m.ncols() {
            for i in 0..=j.min(m.nrows().saturating_sub(1)) {
                let v = 0.5 * (m[(i, j)] + m[(j, i)]);
                if v.abs() > drop_tol {
                    s.entries.push((i, j, v));
                }
            }
        }
        s
    }

    /// The dense symmetric matrix.
    pub fn to_dense(&self) -> Mat<f64> {
        let mut m = Mat::<f64>::zeros(self.dim, self.dim);
        self.add_scaled_to_clean(&mut m, 1.0);
        m
    }

    /// [`Self::add_scaled_to`] for an `m` with no −0 entry (one built from zeros by additions
    /// alone, such as [`Self::to_dense`]'s, stays so), with the same result bit for bit and
    /// less work on a term with a unit factor (a factor with a single nonzero at p): outside
    /// row and column p such a term adds w·(±0) = ±0, which leaves every entry but −0 as it
    /// is, so only row p of the other columns and column p are visited. Terms with a
    /// non-finite weight or factor entry, or factors of another length than the side, take
    /// the full loop, whose NaNs the shortcut would skip.
    pub(crate) fn add_scaled_to_clean(&self, m: &mut Mat<f64>, alpha: f64) {
        for &(i, j, v) in &self.entries {
            m[(i, j)] += alpha * v;
            if i != j {
                m[(j, i)] += alpha * v;
            }
        }
        let n = self.dim;
        for t in &self.low_rank {
            let w = 0.5 * alpha * t.weight;
            // A non-finite w or factor entry turns the zero addends into NaN, and a factor
            // longer than the side (unvalidated input) may hold its nonzero past it: the full
            // loop then.
            let (a, b) = (&t.a[..n.min(t.a.len())], &t.b[..n.min(t.b.len())]);
            let clean = w.is_finite()
                && a.len() == n
                && b.len() == n
                && a.iter().chain(b).all(|v| v.is_finite());
            let unit = if clean { single_nonzero(a).or_else(|| single_nonzero(b)) } else { None };
            let Some(p) = unit else {
                add_term(m, n, w, &t.a, &t.b);
                continue;
            };
            for j in 0..n {
                let (aj, bj) = (a[j], b[j]);
                if aj == 0.0 && bj == 0.0 {
                    continue;
                }
                let col = &mut m.col_as_slice_mut(j)[..n];
                if j == p {
                    for ((c, &ai), &bi) in col.iter_mut().zip(a).zip(b) {
                        *c += w * (ai * bj + bi * aj);
                    }
                } else {
                    col[p] += w * (a[p] * bj + b[p] * aj);
                }
            }
        }
    }

    /// m += α·A for a dense `m` of side `dim` (both triangles), without forming A.
    ///
    /// # Panics
    /// If `m` is smaller than `dim × dim`.
    pub fn add_scaled_to(&self, m: &mut Mat<f64>, alpha: f64) {
        for &(i, j, v) in &self.entries {
            m[(i, j)] += alpha * v;
            if i != j {
                m[(j, i)] += alpha * v;
            }
        }
        for t in &self.low_rank {
            add_term(m, self.dim, 0.5 * alpha * t.weight, &t.a, &t.b);
        }
    }

    /// tr(A X) for a dense symmetric X.
    ///
    /// # Panics
    /// If X is smaller than the matrix's side. [`crate::SdpSolution::evaluate`] checks a
    /// point's shapes against a problem first and reports a mismatch as an error.
    pub fn dot(&self, x: &Mat<f64>) -> f64 {
        let mut s = 0.0;
        for &(i, j, v) in &self.entries {
            s += if i == j { v * x[(i, i)] } else { v * (x[(i, j)] + x[(j, i)]) };
        }
        if self.low_rank.is_empty() {
            return s;
        }
        let n = self.dim;
        let mut stack = [0usize; SUPPORT_ON_STACK];
        let mut heap = Vec::new();
        let buf: &mut [usize] = if n <= SUPPORT_ON_STACK {
            &mut stack[..n]
        } else {
            heap.resize(n, 0);
            &mut heap
        };
        for t in &self.low_rank {
            // ½(aᵀXb + bᵀXa) over the factors' support: for a finite X the rest of the sums
            // is ±0. Factors shorter than the side panic, as the full sums did.
            let mut ab = 0.0;
            let mut ba = 0.0;
            let (fa, fb) = (&t.a[..n], &t.b[..n]);
            let idx = support_of(fa, fb, buf);
            for &i in idx {
                let mut xb = 0.0;
                let mut xa = 0.0;
                for &j in idx {
                    xb += x[(i, j)] * fb[j];
                    xa += x[(i, j)] * fa[j];
                }
                ab += fa[i] * xb;
                ba += fb[i] * xa;
            }
            s += 0.5 * t.weight * (ab + ba);
        }
        s
    }

    /// `field` names the matrix in an error; it is only called then.
    pub(crate) fn validate(
        &self,
        field: impl Fn() -> String,
        dim: usize,
    ) -> Result<(), RelaxError> {
        if self.dim != dim {
            return Err(RelaxError::Shape {
                field: field(),
                expected: format!("side {dim}"),
                found: format!("side {}", self.dim),
            });
        }
        for (k, &(i, j, v)) in self.entries.iter().enumerate() {
            if i > j || j >= dim {
                return Err(RelaxError::Shape {
                    field: format!("{}.entries[{k}]", field()),
                    expected: format!("(i, j) with i ≤ j < {dim}"),
                    found: format!("({i}, {j})"),
                });
            }
            check_finite(|| format!("{}.entries[{k}]", field()), v)?;
        }
        for (k, t) in self.low_rank.iter().enumerate() {
            if t.a.len() != dim || t.b.len() != dim {
                return Err(RelaxError::Shape {
                    field: format!("{}.low_rank[{k}]", field()),
                    expected: format!("vectors of length {dim}"),
                    found: format!("lengths {} and {}", t.a.len(), t.b.len()),
                });
            }
            check_finite(|| format!("{}.low_rank[{k}].weight", field()), t.weight)?;
            // One pass without a call per value; the error names the first bad one.
            if !t.a.iter().chain(&t.b).all(|v| v.is_finite()) {
                for &v in t.a.iter().chain(&t.b) {
                    check_finite(|| format!("{}.low_rank[{k}]", field()), v)?;
                }
            }
        }
        Ok(())
    }
}

/// m += w·(a bᵀ + b aᵀ) on the leading n × n part, column by column.
fn add_term(m: &mut Mat<f64>, n: usize, w: f64, a: &[f64], b: &[f64]) {
    for j in 0..n {
        let (aj, bj) = (a[j], b[j]);
        // A column where both factors vanish gets nothing (rows are mostly sparse).
        // Within a column the contiguous full-length loop is faster than one over
        // the factors' support (criterion: no faster per Proposition 1 solve).
        if aj == 0.0 && bj == 0.0 {
            continue;
        }
        let col = &mut m.col_as_slice_mut(j)[..n];
        for ((c, &ai), &bi) in col.iter_mut().zip(a).zip(b) {
            *c += w * (ai * bj + bi * aj);
        }
    }
}

/// The index of the only nonzero of `v`, if it has exactly one.
fn single_nonzero(v: &[f64]) -> Option<usize> {
    let mut nz = v.iter().enumerate().filter(|(_, x)| **x != 0.0).map(|(i, _)| i);
    match (nz.next(), nz.next()) {
        (Some(i), None) => Some(i),
        _ => None,
    }
}

/// Sides up to this keep a factor pair's support on the stack ([`SymMatrix::dot`]); larger
/// ones allocate it once per call.
const SUPPORT_ON_STACK: usize = 128;

/// The indices where `a` or `b` is nonzero, in increasing order, written into `buf` (as long
/// as `a`).
fn support_of<'b>(a: &[f64], b: &[f64], buf: &'b mut [usize]) -> &'b [usize] {
    let mut len = 0;
    for (i, (&x, &y)) in a.iter().zip(b).enumerate() {
        if x != 0.0 || y != 0.0 {
            buf[len] = i;
            len += 1;
        }
    }
    &buf[..len]
}

/// One constraint l ≤ Σ_b tr(A_b X_b) + a_linᵀ x ≤ u (an equality when l = u).
#[derive(Debug, Clone, PartialEq)]
pub struct SdpConstraint {
    /// One matrix per PSD block (empty [`SymMatrix`] for blocks it does not touch).
    pub a_blocks: Vec<SymMatrix>,
    /// Sparse coefficients `(index, value)` on the linear variables (nonnegative first, then
    /// free).
    pub a_lin: Vec<(usize, f64)>,
    /// Lower bound (may be −∞).
    pub lower: f64,
    /// Upper bound (may be +∞).
    pub upper: f64,
}

impl SdpConstraint {
    /// A constraint with zero matrices on the given blocks and bounds `[lower, upper]`.
    pub fn new(blocks: &[usize], lower: f64, upper: f64) -> Self {
        Self {
            a_blocks: blocks.iter().map(|&d| SymMatrix::zeros(d)).collect(),
            a_lin: Vec::new(),
            lower,
            upper,
        }
    }

    /// True when l = u.
    pub fn is_equality(&self) -> bool {
        self.lower == self.upper
    }

    /// Σ_b tr(A_b X_b) + a_linᵀ x.
    ///
    /// # Panics
    /// If a block of X is smaller than the constraint's or `x_lin` is shorter than a linear
    /// index ([`crate::SdpSolution::evaluate`] checks shapes first).
    pub fn eval(&self, x_blocks: &[Mat<f64>], x_lin: &[f64]) -> f64 {
        let mut s: f64 = self.a_blocks.iter().zip(x_blocks).map(|(a, x)| a.dot(x)).sum();
        for &(k, v) in &self.a_lin {
            s += v * x_lin[k];
        }
        s
    }
}

/// A standard-form SDP with several PSD blocks, nonnegative and free variables and
/// two-sided constraints.
#[derive(Debug, Clone, PartialEq)]
pub struct SdpProblem {
    /// Sides of the PSD blocks X_b.
    pub blocks: Vec<usize>,
    /// Number of nonnegative linear variables (they come first in x).
    pub n_nonneg: usize,
    /// Number of free linear variables (after the nonnegative ones).
    pub n_free: usize,
    /// Objective matrices C_b, one per block.
    pub c_blocks: Vec<SymMatrix>,
    /// Objective coefficients of the linear variables (length `n_nonneg + n_free`).
    pub c_lin: Vec<f64>,
    /// Constant added to the objective.
    pub offset: f64,
    /// The constraints.
    pub constraints: Vec<SdpConstraint>,
}

impl SdpProblem {
    /// An SDP with the given blocks, zero objective and no constraints.
    pub fn new(blocks: Vec<usize>, n_nonneg: usize, n_free: usize) -> Self {
        Self {
            c_blocks: blocks.iter().map(|&d| SymMatrix::zeros(d)).collect(),
            blocks,
            n_nonneg,
            n_free,
            c_lin: vec![0.0; n_nonneg + n_free],
            offset: 0.0,
            constraints: Vec::new(),
        }
    }

    /// Number of linear variables.
    pub fn n_lin(&self) -> usize {
        self.n_nonneg + self.n_free
    }

    /// The same SDP in the variables X̃_b = D⁻¹X_bD⁻¹ of block `b`, D = diag(d) positive:
    /// every C_b and A_{i,b} becomes D A D (entries v_ij d_i d_j, low-rank vectors D a), so
    /// tr(A X) and hence bounds, multipliers and objective values are unchanged. A congruence
    /// like this is how a caller who knows the scale of the solution (say a moment matrix whose
    /// variables have very different magnitudes) gives the interior-point method a start at that
    /// scale; [`crate::SdpSolution::unscale_block`] maps the solution back.
    pub fn scale_block(&self, b: usize, d: &[f64]) -> Result<SdpProblem, RelaxError> {
        let n = *self.blocks.get(b).ok_or_else(|| RelaxError::Shape {
            field: "block".into(),
            expected: format!("below {}", self.blocks.len()),
            found: format!("{b}"),
        })?;
        if d.len() != n {
            return Err(RelaxError::Shape {
                field: "d".into(),
                expected: format!("length {n}"),
                found: format!("length {}", d.len()),
            });
        }
        if let Some(k) = d.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(RelaxError::Parameter {
                field: format!("d[{k}]"),
                value: d[k],
                why: "must be positive and finite",
            });
        }
        let scale = |m: &SymMatrix| SymMatrix {
            dim: m.dim,
            entries: m.entries.iter().map(|&(i, j, v)| (i, j, v * d[i] * d[j])).collect(),
            low_rank: m
                .low_rank
                .iter()
                .map(|t| SymOuter {
                    weight: t.weight,
                    a: t.a.iter().zip(d).map(|(x, s)| x * s).collect(),
                    b: t.b.iter().zip(d).map(|(x, s)| x * s).collect(),
                })
                .collect(),
        };
        let mut out = self.clone();
        out.c_blocks[b] = scale(&self.c_blocks[b]);
        for (con, orig) in out.constraints.iter_mut().zip(&self.constraints) {
            con.a_blocks[b] = scale(&orig.a_blocks[b]);
        }
        Ok(out)
    }

    /// Σ_b tr(C_b X_b) + c_linᵀ x + offset.
    ///
    /// # Panics
    /// If a block of X is smaller than the problem's ([`crate::SdpSolution::evaluate`] checks
    /// shapes first).
    pub fn objective(&self, x_blocks: &[Mat<f64>], x_lin: &[f64]) -> f64 {
        let s: f64 = self.c_blocks.iter().zip(x_blocks).map(|(c, x)| c.dot(x)).sum();
        s + self.c_lin.iter().zip(x_lin).map(|(c, x)| c * x).sum::<f64>() + self.offset
    }

    /// Checks shapes, index ranges, finiteness and l ≤ u.
    pub fn validate(&self) -> Result<(), RelaxError> {
        let nl = self.n_lin();
        if self.c_blocks.len() != self.blocks.len() {
            return Err(RelaxError::Shape {
                field: "c_blocks".into(),
                expected: format!("{} matrices (one per block)", self.blocks.len()),
                found: format!("{}", self.c_blocks.len()),
            });
        }
        if self.c_lin.len() != nl {
            return Err(RelaxError::Shape {
                field: "c_lin".into(),
                expected: format!("length n_nonneg + n_free = {nl}"),
                found: format!("length {}", self.c_lin.len()),
            });
        }
        check_finite(|| "offset".into(), self.offset)?;
        for (k, &v) in self.c_lin.iter().enumerate() {
            check_finite(|| format!("c_lin[{k}]"), v)?;
        }
        for (b, c) in self.c_blocks.iter().enumerate() {
            c.validate(|| format!("c_blocks[{b}]"), self.blocks[b])?;
        }
        for (i, con) in self.constraints.iter().enumerate() {
            if con.a_blocks.len() != self.blocks.len() {
                return Err(RelaxError::Shape {
                    field: format!("constraints[{i}].a_blocks"),
                    expected: format!("{} matrices (one per block)", self.blocks.len()),
                    found: format!("{}", con.a_blocks.len()),
                });
            }
            for (b, a) in con.a_blocks.iter().enumerate() {
                a.validate(|| format!("constraints[{i}].a_blocks[{b}]"), self.blocks[b])?;
            }
            for (k, &(j, v)) in con.a_lin.iter().enumerate() {
                if j >= nl {
                    return Err(RelaxError::Shape {
                        field: format!("constraints[{i}].a_lin[{k}]"),
                        expected: format!("index below {nl}"),
                        found: format!("{j}"),
                    });
                }
                check_finite(|| format!("constraints[{i}].a_lin[{k}]"), v)?;
            }
            if con.lower.is_nan()
                || con.upper.is_nan()
                || con.lower == f64::INFINITY
                || con.upper == f64::NEG_INFINITY
            {
                return Err(RelaxError::NonFinite {
                    field: format!("constraints[{i}].lower/upper"),
                    value: if con.lower.is_nan() || con.lower == f64::INFINITY {
                        con.lower
                    } else {
                        con.upper
                    },
                });
            }
            if con.lower > con.upper {
                return Err(RelaxError::EmptyRange {
                    field: format!("constraints[{i}]"),
                    lower: con.lower,
                    upper: con.upper,
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::SymMatrix;

    /// add_scaled_to and dot against the matrix written out entry by entry, on factors with
    /// zeros (unit vectors, sparse and dense ones), at small sides and on both sides of the
    /// one up to which the factors' support is kept on the stack.
    #[test]
    fn sparse_products_match_the_entrywise_matrix() {
        let mut seed = 11_u64;
        let mut next = move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for case in 0..48 {
            let n = if case < 40 { 1 + case % 7 } else { super::SUPPORT_ON_STACK - 4 + case % 8 };
            let mut a = SymMatrix::zeros(n);
            let mut reference = faer::Mat::<f64>::zeros(n, n);
            for term in 0..1 + case % 3 {
                // Zeros in one factor or the other, in both at every fourth coordinate of
                // the even cases (outside the support), and a unit vector as a second term.
                let keep = |x: f64, k: usize, shift: usize| {
                    let both = case % 2 == 0 && k % 4 == 1;
                    if both || (k + shift + case).is_multiple_of(3) { 0.0 } else { x }
                };
                let mut u: Vec<f64> = (0..n).map(|k| keep(next(), k, 0)).collect();
                let v: Vec<f64> = (0..n).map(|k| keep(next(), k, 1)).collect();
                if term == 1 {
                    u = (0..n).map(|k| if k == case % n { 1.0 } else { 0.0 }).collect();
                }
                let w = next();
                for i in 0..n {
                    for j in 0..n {
                        reference[(i, j)] += 0.5 * w * (u[i] * v[j] + v[i] * u[j]);
                    }
                }
                a.add_outer(w, u, v);
            }
            let (i, j) = (case % n, (case / 2) % n);
            let e = next();
            a.add_entry(i, j, e);
            reference[(i, j)] += e;
            if i != j {
                reference[(j, i)] += e;
            }
            let x = faer::Mat::<f64>::from_fn(n, n, |p, q| 1.0 / (1.0 + p as f64 + q as f64));
            let mut m = faer::Mat::<f64>::zeros(n + 1, n + 1);
            a.add_scaled_to(&mut m, -2.0);
            // On a matrix without −0 the unit-factor shortcut gives the same bits.
            let mut clean = faer::Mat::<f64>::zeros(n + 1, n + 1);
            a.add_scaled_to_clean(&mut clean, -2.0);
            for q in 0..=n {
                for p in 0..=n {
                    assert_eq!(clean[(p, q)].to_bits(), m[(p, q)].to_bits(), "case {case}");
                }
            }
            let mut want = 0.0;
            for q in 0..n {
                for p in 0..n {
                    assert!((m[(p, q)] + 2.0 * reference[(p, q)]).abs() < 1e-12, "case {case}");
                    want += reference[(p, q)] * x[(p, q)];
                }
            }
            assert!((a.dot(&x) - want).abs() < 1e-12, "case {case}: {} vs {want}", a.dot(&x));
        }
    }

    /// A review's cases: on unvalidated terms the unit-factor shortcut must neither index past
    /// the side (a factor longer than it, with its nonzero beyond) nor skip the NaN that an
    /// infinite entry of the other factor makes.
    #[test]
    fn dense_forms_of_malformed_terms_match_the_full_loop() {
        let mut long = SymMatrix::zeros(2);
        long.add_outer(1.0, vec![0.0, 0.0, 1.0], vec![1.0, 1.0, 1.0]);
        let mut inf = SymMatrix::zeros(2);
        inf.add_outer(1.0, vec![1.0, 0.0], vec![1.0, f64::INFINITY]);
        for a in [long, inf] {
            let mut full = faer::Mat::<f64>::zeros(2, 2);
            a.add_scaled_to(&mut full, 1.0);
            let dense = a.to_dense();
            for q in 0..2 {
                for p in 0..2 {
                    assert_eq!(dense[(p, q)].to_bits(), full[(p, q)].to_bits(), "{a:?}");
                }
            }
        }
    }
}
