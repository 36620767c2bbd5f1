//! LDLᵀ factor of the working-set Gram matrix K_WW, with row append and row removal.
//!
//! Storage is a fixed-capacity row-major unit lower triangle, allocated once; appending costs
//! one forward solve (O(|W|²)), removing row p one rank-1 update of the trailing block
//! (O((|W| − p)²)). No method allocates.

/// Unit lower-triangular `L` and diagonal `D` with `K_WW = L D Lᵀ`.
#[derive(Debug, Clone)]
pub(crate) struct Ldl {
    /// Maximum order.
    cap: usize,
    /// Current order |W|.
    n: usize,
    /// `L[r][c]` at `r * cap + c` for `c < r` (the unit diagonal is implicit).
    l: Vec<f64>,
    /// Pivots `D`, length `cap`.
    d: Vec<f64>,
    /// Row of `L` computed by the last [`Ldl::try_append`] (length `cap`): `D⁻¹ L⁻¹ k`.
    row: Vec<f64>,
    /// Scratch for the rank-1 update in [`Ldl::remove`].
    z: Vec<f64>,
    /// `L⁻¹ b` for the right-hand side of [`Ldl::solve_cached`], valid in its first
    /// `fwd_len` entries: rows of `L` above a removed or appended row do not change, so
    /// neither do those entries of the forward solve.
    fwd: Vec<f64>,
    fwd_len: usize,
}

impl Ldl {
    pub(crate) fn new(cap: usize) -> Self {
        Self {
            cap,
            n: 0,
            l: vec![0.0; cap * cap],
            d: vec![0.0; cap],
            row: vec![0.0; cap],
            z: vec![0.0; cap],
            fwd: vec![0.0; cap],
            fwd_len: 0,
        }
    }

    pub(crate) fn len(&self) -> usize {
        self.n
    }

    pub(crate) fn capacity(&self) -> usize {
        self.cap
    }

    pub(crate) fn clear(&mut self) {
        self.n = 0;
        self.fwd_len = 0;
    }

    /// Forgets the cached forward solve of [`Ldl::solve_cached`] (its right-hand side
    /// changed).
    pub(crate) fn forget_rhs(&mut self) {
        self.fwd_len = 0;
    }

    /// [`Ldl::solve_in_place`] for a right-hand side whose entries at the positions that
    /// were already in the factor at the previous call are unchanged (the working set's
    /// `d_W` while `d` is fixed): the forward solve is only extended past the cached
    /// entries. Same operations in the same order as the full solve.
    pub(crate) fn solve_cached(&mut self, x: &mut [f64]) {
        let n = self.n;
        let from = self.fwd_len.min(n);
        crate::simd::unit_forward(&self.l, self.cap, from, &x[..n], &mut self.fwd[..n]);
        self.fwd_len = n;
        for i in 0..n {
            x[i] = self.fwd[i] / self.d[i];
        }
        self.back_solve(x);
    }

    /// Tries to append a row with off-diagonal entries `k` (`K_W,j`, length |W|) and diagonal
    /// `kjj`. Returns false, leaving the factor unchanged, when the new pivot is
    /// `≤ tol · kjj` (the row is linearly dependent on the working set) or when full; the
    /// computed row is then available to [`Ldl::dependent_direction`].
    pub(crate) fn try_append(&mut self, k: &[f64], kjj: f64, tol: f64) -> bool {
        let n = self.n;
        debug_assert_eq!(k.len(), n);
        // Forward solve L t = k, kept in `row` before scaling by D⁻¹ (scalar: at the
        // lengths of a working set the vector dot products were slower here).
        for i in 0..n {
            let li = &self.l[i * self.cap..i * self.cap + i];
            let mut t = k[i];
            for (c, &lv) in li.iter().enumerate() {
                t -= lv * self.row[c];
            }
            self.row[i] = t;
        }
        let mut pivot = kjj;
        for i in 0..n {
            let t = self.row[i];
            let li = t / self.d[i];
            pivot -= t * li;
            self.row[i] = li;
        }
        if n == self.cap || pivot.is_nan() || pivot <= tol * kjj || pivot <= 0.0 {
            return false;
        }
        let base = n * self.cap;
        self.l[base..base + n].copy_from_slice(&self.row[..n]);
        self.d[n] = pivot;
        self.n = n + 1;
        true
    }

    /// After a failed [`Ldl::try_append`], writes `K_WW⁻¹ K_W,j = L⁻ᵀ (D⁻¹ L⁻¹ k)` into `out`.
    pub(crate) fn dependent_direction(&self, out: &mut [f64]) {
        let n = self.n;
        out[..n].copy_from_slice(&self.row[..n]);
        self.back_solve(&mut out[..n]);
    }

    /// Solves `K_WW x = b` in place (`x.len() == |W|`).
    pub(crate) fn solve_in_place(&self, x: &mut [f64]) {
        let n = self.n;
        for i in 0..n {
            let li = &self.l[i * self.cap..i * self.cap + i];
            let mut t = x[i];
            for (c, &lv) in li.iter().enumerate() {
                t -= lv * x[c];
            }
            x[i] = t;
        }
        for i in 0..n {
            x[i] /= self.d[i];
        }
        self.back_solve(x);
    }

    fn back_solve(&self, x: &mut [f64]) {
        let n = self.n;
        crate::simd::unit_back_solve(&self.l, self.cap, &mut x[..n]);
    }

    /// Removes row and column `p`. The trailing block gets the rank-1 term `D_p l lᵀ` of the
    /// removed column back, which keeps every pivot positive.
    pub(crate) fn remove(&mut self, p: usize) {
        let n = self.n;
        debug_assert!(p < n);
        let cap = self.cap;
        let mut alpha = self.d[p];
        let t = n - 1 - p;
        for r in p + 1..n {
            self.z[r - p - 1] = self.l[r * cap + p];
        }
        // Shift rows below p up by one and drop column p.
        for r in p + 1..n {
            let src = r * cap;
            let dst = (r - 1) * cap;
            for c in 0..p {
                self.l[dst + c] = self.l[src + c];
            }
            for c in p + 1..r {
                self.l[dst + c - 1] = self.l[src + c];
            }
            self.d[r - 1] = self.d[r];
        }
        self.n = n - 1;
        self.fwd_len = self.fwd_len.min(p);
        // Rank-1 update of the trailing block (new indices p..n-1) by alpha z zᵀ.
        for jj in 0..t {
            let j = p + jj;
            let pz = self.z[jj];
            if pz == 0.0 {
                continue;
            }
            let dj = self.d[j];
            let dnew = dj + alpha * pz * pz;
            let beta = pz * alpha / dnew;
            alpha = dj * alpha / dnew;
            self.d[j] = dnew;
            for rr in jj + 1..t {
                let r = p + rr;
                let lrj = &mut self.l[r * cap + j];
                self.z[rr] -= pz * *lrj;
                *lrj += beta * self.z[rr];
            }
        }
    }

    /// Copies the factor of `other` (same capacity) into `self` without allocating.
    pub(crate) fn copy_from(&mut self, other: &Ldl) {
        debug_assert_eq!(self.cap, other.cap);
        let n = other.n;
        // One contiguous copy of rows 1..n (with the unused tails of the rows) instead of one
        // short copy per row: B&B saves and restores a factor at every node.
        if n > 1 {
            let (b, e) = (self.cap, (n - 1) * self.cap + n - 1);
            self.l[b..e].copy_from_slice(&other.l[b..e]);
        }
        self.d[..n].copy_from_slice(&other.d[..n]);
        self.n = n;
        self.fwd_len = other.fwd_len.min(n);
        self.fwd[..self.fwd_len].copy_from_slice(&other.fwd[..self.fwd_len]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gram(rows: &[Vec<f64>]) -> Vec<Vec<f64>> {
        rows.iter()
            .map(|a| rows.iter().map(|b| a.iter().zip(b).map(|(x, y)| x * y).sum()).collect())
            .collect()
    }

    fn reconstruct(f: &Ldl) -> Vec<Vec<f64>> {
        let n = f.len();
        let l = |r: usize, c: usize| {
            if r == c {
                1.0
            } else if c < r {
                f.l[r * f.cap + c]
            } else {
                0.0
            }
        };
        (0..n)
            .map(|i| (0..n).map(|j| (0..n).map(|k| l(i, k) * f.d[k] * l(j, k)).sum()).collect())
            .collect()
    }

    #[test]
    fn append_remove_match_gram_matrix() {
        // Deterministic pseudo-random rows in R^7.
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let mut rows: Vec<Vec<f64>> = (0..6).map(|_| (0..7).map(|_| next()).collect()).collect();
        let g = gram(&rows);
        let mut f = Ldl::new(7);
        for j in 0..rows.len() {
            let k: Vec<f64> = (0..j).map(|i| g[i][j]).collect();
            assert!(f.try_append(&k, g[j][j], 1e-12));
        }
        for p in [2usize, 0, 3] {
            f.remove(p);
            rows.remove(p);
            let g = gram(&rows);
            let r = reconstruct(&f);
            for i in 0..rows.len() {
                for j in 0..rows.len() {
                    assert!((r[i][j] - g[i][j]).abs() < 1e-12, "{p} {i} {j}");
                }
            }
        }
        // A dependent row (sum of two rows) is refused.
        let dep: Vec<f64> = rows[0].iter().zip(&rows[1]).map(|(a, b)| a + b).collect();
        let k: Vec<f64> =
            rows.iter().map(|r| r.iter().zip(&dep).map(|(a, b)| a * b).sum()).collect();
        let kjj: f64 = dep.iter().map(|v| v * v).sum();
        assert!(!f.try_append(&k, kjj, 1e-11));
        let mut dir = vec![0.0; 7];
        f.dependent_direction(&mut dir);
        assert!((dir[0] - 1.0).abs() < 1e-10 && (dir[1] - 1.0).abs() < 1e-10);
        assert!(dir[2].abs() < 1e-10);
    }
}
