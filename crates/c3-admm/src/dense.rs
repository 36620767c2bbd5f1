//! Tiny column-major dense kernels for the per-knot blocks (n ≤ a few dozen).
//!
//! faer is the public matrix type, but its per-call overhead dominates at these sizes; the
//! Riccati recursion and the projections run on these flat buffers instead. The Riccati
//! recursion itself runs on the SIMD versions in `qp::simd`; the scalar kernels it used are
//! kept under `cfg(test)` as their reference.

use faer::Mat;

/// A column-major `rows × cols` matrix in one flat buffer.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Dm {
    pub(crate) rows: usize,
    pub(crate) cols: usize,
    pub(crate) data: Vec<f64>,
}

impl Dm {
    pub(crate) fn zeros(rows: usize, cols: usize) -> Self {
        Self { rows, cols, data: vec![0.0; rows * cols] }
    }

    pub(crate) fn from_mat(m: &Mat<f64>) -> Self {
        let mut out = Self::zeros(m.nrows(), m.ncols());
        for j in 0..m.ncols() {
            for i in 0..m.nrows() {
                out.data[j * m.nrows() + i] = m[(i, j)];
            }
        }
        out
    }

    /// The sub-block `rows r0..r0+nr`, `cols c0..c0+nc` of `m`.
    #[cfg(test)]
    pub(crate) fn block_of(m: &Dm, r0: usize, c0: usize, nr: usize, nc: usize) -> Self {
        let mut out = Self::zeros(nr, nc);
        for j in 0..nc {
            for i in 0..nr {
                out.data[j * nr + i] = m.at(r0 + i, c0 + j);
            }
        }
        out
    }

    /// `self ← m` (same shape), without allocating.
    pub(crate) fn assign_mat(&mut self, m: &Mat<f64>) {
        debug_assert_eq!((self.rows, self.cols), (m.nrows(), m.ncols()));
        for j in 0..self.cols {
            for i in 0..self.rows {
                self.data[j * self.rows + i] = m[(i, j)];
            }
        }
    }

    /// `self ←` the block of `m` at rows `r0..`, cols `c0..` of `self`'s shape.
    pub(crate) fn assign_block(&mut self, m: &Dm, r0: usize, c0: usize) {
        for j in 0..self.cols {
            for i in 0..self.rows {
                self.data[j * self.rows + i] = m.at(r0 + i, c0 + j);
            }
        }
    }

    #[inline]
    pub(crate) fn at(&self, i: usize, j: usize) -> f64 {
        self.data[j * self.rows + i]
    }

    #[inline]
    pub(crate) fn at_mut(&mut self, i: usize, j: usize) -> &mut f64 {
        &mut self.data[j * self.rows + i]
    }

    #[inline]
    pub(crate) fn col(&self, j: usize) -> &[f64] {
        &self.data[j * self.rows..(j + 1) * self.rows]
    }

    pub(crate) fn fill_zero(&mut self) {
        self.data.iter_mut().for_each(|x| *x = 0.0);
    }

    pub(crate) fn copy_from(&mut self, other: &Dm) {
        debug_assert_eq!((self.rows, self.cols), (other.rows, other.cols));
        self.data.copy_from_slice(&other.data);
    }

    /// `self ← self + α other`.
    pub(crate) fn add_scaled(&mut self, alpha: f64, other: &Dm) {
        debug_assert_eq!((self.rows, self.cols), (other.rows, other.cols));
        for (a, &b) in self.data.iter_mut().zip(&other.data) {
            *a += alpha * b;
        }
    }

    /// Replaces `self` by `(self + selfᵀ)/2` (square only); removes round-off asymmetry.
    pub(crate) fn symmetrize(&mut self) {
        let n = self.rows;
        for j in 0..n {
            for i in (j + 1)..n {
                let v = 0.5 * (self.at(i, j) + self.at(j, i));
                *self.at_mut(i, j) = v;
                *self.at_mut(j, i) = v;
            }
        }
    }
}

/// `c ← c + α a b`.
pub(crate) fn gemm_nn(c: &mut Dm, alpha: f64, a: &Dm, b: &Dm) {
    debug_assert_eq!(a.cols, b.rows);
    debug_assert_eq!((c.rows, c.cols), (a.rows, b.cols));
    let m = a.rows;
    for j in 0..b.cols {
        let cj = &mut c.data[j * m..(j + 1) * m];
        for l in 0..a.cols {
            let s = alpha * b.at(l, j);
            if s != 0.0 {
                for (ci, &ai) in cj.iter_mut().zip(a.col(l)) {
                    *ci += s * ai;
                }
            }
        }
    }
}

/// Nonzero row indices of `col` into `idx` when `col` is sparse (fewer than half nonzero
/// and at most 64 rows); `None` means "use the dense loop". The LCS blocks (A ≈ I + Δ·…,
/// B̄ = [D B]) are mostly zeros, so the products over them shrink several-fold.
#[inline]
fn sparse_pattern(col: &[f64], idx: &mut [usize; 64]) -> Option<usize> {
    if col.len() > 64 {
        return None;
    }
    let mut k = 0;
    for (r, &v) in col.iter().enumerate() {
        if v != 0.0 {
            idx[k] = r;
            k += 1;
        }
    }
    (2 * k < col.len()).then_some(k)
}

/// The nonzero rows of each column of a matrix, found once for a matrix that is used in
/// many products (the LCS blocks A_k, B̄_k in every Riccati factorization), with the same
/// sparse-or-dense decision per column as the `gemm_tn`-family kernels make per call, so
/// the `_pat` kernels give bit-identical results.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct ColPattern {
    /// Column j's rows are `rows[start[j]..start[j + 1]]`.
    start: Vec<usize>,
    rows: Vec<usize>,
    /// Whether column j takes the sparse path.
    sparse: Vec<bool>,
}

impl ColPattern {
    /// Recomputes the pattern of `m` in place.
    pub(crate) fn refill(&mut self, m: &Dm) {
        self.start.clear();
        self.rows.clear();
        self.sparse.clear();
        for j in 0..m.cols {
            let col = m.col(j);
            self.start.push(self.rows.len());
            let k0 = self.rows.len();
            self.rows.extend(col.iter().enumerate().filter(|(_, v)| **v != 0.0).map(|(r, _)| r));
            let k = self.rows.len() - k0;
            self.sparse.push(col.len() <= 64 && 2 * k < col.len());
        }
        self.start.push(self.rows.len());
    }

    /// The nonzero rows of column j.
    #[inline]
    pub(crate) fn nonzero_rows(&self, j: usize) -> &[usize] {
        &self.rows[self.start[j]..self.start[j + 1]]
    }

    /// The nonzero rows of column j when it takes the sparse path.
    #[inline]
    pub(crate) fn sparse_col(&self, j: usize) -> Option<&[usize]> {
        self.sparse[j].then(|| &self.rows[self.start[j]..self.start[j + 1]])
    }
}

#[cfg(test)]
/// [`gemm_nn`] with the pattern of `b` precomputed (its zeros are skipped either way).
pub(crate) fn gemm_nn_pat(c: &mut Dm, alpha: f64, a: &Dm, b: &Dm, pat: &ColPattern) {
    debug_assert_eq!(a.cols, b.rows);
    debug_assert_eq!((c.rows, c.cols), (a.rows, b.cols));
    let m = a.rows;
    for j in 0..b.cols {
        let cj = &mut c.data[j * m..(j + 1) * m];
        let bj = b.col(j);
        for &l in pat.nonzero_rows(j) {
            let s = alpha * bj[l];
            if s != 0.0 {
                for (ci, &ai) in cj.iter_mut().zip(a.col(l)) {
                    *ci += s * ai;
                }
            }
        }
    }
}

#[cfg(test)]
/// [`gemm_tn`] with the pattern of `a` precomputed.
pub(crate) fn gemm_tn_pat(c: &mut Dm, alpha: f64, a: &Dm, pat: &ColPattern, b: &Dm) {
    debug_assert_eq!(a.rows, b.rows);
    debug_assert_eq!((c.rows, c.cols), (a.cols, b.cols));
    for i in 0..a.cols {
        let ai = a.col(i);
        match pat.sparse_col(i) {
            Some(idx) => {
                for j in 0..b.cols {
                    let bj = b.col(j);
                    let s: f64 = idx.iter().map(|&r| ai[r] * bj[r]).sum();
                    *c.at_mut(i, j) += alpha * s;
                }
            }
            None => {
                for j in 0..b.cols {
                    let s: f64 = ai.iter().zip(b.col(j)).map(|(x, y)| x * y).sum();
                    *c.at_mut(i, j) += alpha * s;
                }
            }
        }
    }
}

#[cfg(test)]
/// [`gemm_tn_sym`] with the pattern of `a` precomputed.
pub(crate) fn gemm_tn_sym_pat(c: &mut Dm, alpha: f64, a: &Dm, pat: &ColPattern, b: &Dm) {
    debug_assert_eq!(a.rows, b.rows);
    debug_assert_eq!((c.rows, c.cols), (a.cols, b.cols));
    let n = a.cols;
    for i in 0..n {
        let ai = a.col(i);
        let pattern = pat.sparse_col(i);
        for j in 0..=i {
            let bj = b.col(j);
            let s: f64 = match pattern {
                Some(idx) => idx.iter().map(|&r| ai[r] * bj[r]).sum(),
                None => ai.iter().zip(bj).map(|(x, y)| x * y).sum(),
            };
            *c.at_mut(i, j) += alpha * s;
            if i != j {
                *c.at_mut(j, i) += alpha * s;
            }
        }
    }
}

#[cfg(test)]
/// [`gemv_t`] with the pattern of `a` precomputed.
pub(crate) fn gemv_t_pat(y: &mut [f64], alpha: f64, a: &Dm, pat: &ColPattern, x: &[f64]) {
    debug_assert_eq!((a.cols, a.rows), (y.len(), x.len()));
    for (i, yi) in y.iter_mut().enumerate() {
        let ai = a.col(i);
        let s: f64 = match pat.sparse_col(i) {
            Some(idx) => idx.iter().map(|&r| ai[r] * x[r]).sum(),
            None => ai.iter().zip(x).map(|(p, q)| p * q).sum(),
        };
        *yi += alpha * s;
    }
}

/// `c ← c + α aᵀ b`.
pub(crate) fn gemm_tn(c: &mut Dm, alpha: f64, a: &Dm, b: &Dm) {
    debug_assert_eq!(a.rows, b.rows);
    debug_assert_eq!((c.rows, c.cols), (a.cols, b.cols));
    let mut idx = [0usize; 64];
    for i in 0..a.cols {
        let ai = a.col(i);
        match sparse_pattern(ai, &mut idx) {
            Some(k) => {
                for j in 0..b.cols {
                    let bj = b.col(j);
                    let s: f64 = idx[..k].iter().map(|&r| ai[r] * bj[r]).sum();
                    *c.at_mut(i, j) += alpha * s;
                }
            }
            None => {
                for j in 0..b.cols {
                    let s: f64 = ai.iter().zip(b.col(j)).map(|(x, y)| x * y).sum();
                    *c.at_mut(i, j) += alpha * s;
                }
            }
        }
    }
}

#[cfg(test)]
/// `c ← c + α aᵀ b` where the product is known to be symmetric (e.g. B̄ᵀ(P B̄) with P
/// symmetric): only the lower triangle is computed, then mirrored.
pub(crate) fn gemm_tn_sym(c: &mut Dm, alpha: f64, a: &Dm, b: &Dm) {
    debug_assert_eq!(a.rows, b.rows);
    debug_assert_eq!((c.rows, c.cols), (a.cols, b.cols));
    debug_assert_eq!(a.cols, b.cols);
    let mut idx = [0usize; 64];
    let n = a.cols;
    for i in 0..n {
        let ai = a.col(i);
        let pattern = sparse_pattern(ai, &mut idx);
        for j in 0..=i {
            let bj = b.col(j);
            let s: f64 = match pattern {
                Some(k) => idx[..k].iter().map(|&r| ai[r] * bj[r]).sum(),
                None => ai.iter().zip(bj).map(|(x, y)| x * y).sum(),
            };
            *c.at_mut(i, j) += alpha * s;
            if i != j {
                *c.at_mut(j, i) += alpha * s;
            }
        }
    }
}

/// `y ← y + α a x`.
pub(crate) fn gemv_n(y: &mut [f64], alpha: f64, a: &Dm, x: &[f64]) {
    debug_assert_eq!((a.rows, a.cols), (y.len(), x.len()));
    for (l, &xl) in x.iter().enumerate() {
        let s = alpha * xl;
        if s != 0.0 {
            for (yi, &ai) in y.iter_mut().zip(a.col(l)) {
                *yi += s * ai;
            }
        }
    }
}

/// `y ← y + α aᵀ x`.
pub(crate) fn gemv_t(y: &mut [f64], alpha: f64, a: &Dm, x: &[f64]) {
    debug_assert_eq!((a.cols, a.rows), (y.len(), x.len()));
    let mut idx = [0usize; 64];
    for (i, yi) in y.iter_mut().enumerate() {
        let ai = a.col(i);
        let s: f64 = match sparse_pattern(ai, &mut idx) {
            Some(k) => idx[..k].iter().map(|&r| ai[r] * x[r]).sum(),
            None => ai.iter().zip(x).map(|(p, q)| p * q).sum(),
        };
        *yi += alpha * s;
    }
}

#[cfg(test)]
/// In-place Cholesky `a = L Lᵀ` of a symmetric matrix (lower triangle used and
/// overwritten; the strict upper triangle is zeroed). Fails when a pivot is not positive
/// relative to the diagonal scale, which means the matrix is not numerically positive
/// definite.
pub(crate) fn cholesky_in_place(a: &mut Dm) -> Result<(), usize> {
    let n = a.rows;
    debug_assert_eq!(n, a.cols);
    let scale = (0..n).map(|i| a.at(i, i).abs()).fold(0.0f64, f64::max).max(f64::MIN_POSITIVE);
    let tol = 1e-13 * scale;
    // Right-looking, column by column: every inner loop runs over contiguous memory.
    for j in 0..n {
        let (done, rest) = a.data.split_at_mut((j + 1) * n);
        let colj = &mut done[j * n..];
        let d = colj[j];
        if d.is_nan() || d <= tol {
            return Err(j);
        }
        let d = d.sqrt();
        colj[j] = d;
        colj[..j].iter_mut().for_each(|v| *v = 0.0);
        colj[j + 1..].iter_mut().for_each(|v| *v /= d);
        for k in (j + 1)..n {
            let ljk = colj[k];
            if ljk != 0.0 {
                let colk = &mut rest[(k - j - 1) * n..(k - j) * n];
                for (x, &l) in colk[k..].iter_mut().zip(&colj[k..]) {
                    *x -= ljk * l;
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
/// `x ← L⁻¹ x` for the lower-triangular `L`.
#[inline]
pub(crate) fn forward_subst(l: &Dm, x: &mut [f64]) {
    let n = l.rows;
    for i in 0..n {
        let col = l.col(i);
        let xi = x[i] / col[i];
        x[i] = xi;
        if xi != 0.0 {
            for (v, &c) in x[i + 1..].iter_mut().zip(&col[i + 1..n]) {
                *v -= c * xi;
            }
        }
    }
}

#[cfg(test)]
/// `x ← L⁻ᵀ x` for the lower-triangular `L`.
#[inline]
pub(crate) fn backward_subst(l: &Dm, x: &mut [f64]) {
    let n = l.rows;
    for i in (0..n).rev() {
        let col = l.col(i);
        let s: f64 = col[i + 1..n].iter().zip(&x[i + 1..]).map(|(c, v)| c * v).sum();
        x[i] = (x[i] - s) / col[i];
    }
}

#[cfg(test)]
/// Solves `L Lᵀ x = b` in place given the Cholesky factor `L`.
pub(crate) fn cholesky_solve(l: &Dm, b: &mut [f64]) {
    forward_subst(l, b);
    backward_subst(l, b);
}

/// `‖a − b‖₂`.
pub(crate) fn dist2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt()
}

/// `(a − b)ᵀ U (a − b)` for a dense `U`.
pub(crate) fn weighted_dist_sq(u: &Dm, a: &[f64], b: &[f64]) -> f64 {
    let n = a.len();
    let mut acc = 0.0;
    for j in 0..n {
        let dj = a[j] - b[j];
        if dj == 0.0 {
            continue;
        }
        let col = u.col(j);
        let mut s = 0.0;
        for i in 0..n {
            s += col[i] * (a[i] - b[i]);
        }
        acc += s * dj;
    }
    acc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_spd_system() {
        let mut a = Dm::zeros(3, 3);
        let vals = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        for i in 0..3 {
            for j in 0..3 {
                *a.at_mut(i, j) = vals[i][j];
            }
        }
        let orig = a.clone();
        cholesky_in_place(&mut a).unwrap();
        let mut x = vec![1.0, 2.0, 3.0];
        cholesky_solve(&a, &mut x);
        let mut r = vec![-1.0, -2.0, -3.0];
        gemv_n(&mut r, 1.0, &orig, &x);
        assert!(r.iter().all(|v| v.abs() < 1e-14));
    }

    #[test]
    fn sparse_and_dense_products_agree() {
        let mut a = Dm::zeros(6, 5);
        let mut b = Dm::zeros(6, 4);
        for (k, v) in a.data.iter_mut().enumerate() {
            // Column 0 dense, the others sparse.
            *v = if k < 6 || k % 4 == 0 { 0.5 + k as f64 } else { 0.0 };
        }
        for (k, v) in b.data.iter_mut().enumerate() {
            *v = (k as f64).sin();
        }
        let mut c = Dm::zeros(5, 4);
        gemm_tn(&mut c, 2.0, &a, &b);
        let mut y = vec![0.0; 5];
        gemv_t(&mut y, 1.0, &a, b.col(1));
        for i in 0..5 {
            for j in 0..4 {
                let want: f64 = 2.0 * (0..6).map(|r| a.at(r, i) * b.at(r, j)).sum::<f64>();
                assert!((c.at(i, j) - want).abs() < 1e-12);
            }
            let want: f64 = (0..6).map(|r| a.at(r, i) * b.at(r, 1)).sum();
            assert!((y[i] - want).abs() < 1e-12);
        }
    }

    #[test]
    fn cholesky_rejects_indefinite() {
        let mut a = Dm::zeros(2, 2);
        *a.at_mut(0, 0) = 1.0;
        *a.at_mut(1, 1) = -1.0;
        assert_eq!(cholesky_in_place(&mut a), Err(1));
    }
}
