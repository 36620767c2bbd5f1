//! Least-distance form of a strictly convex QP.
//!
//! With `P = L Lᵀ` (Cholesky) and `x = x₀ + L⁻ᵀ y`, the objective `½ xᵀP x + qᵀx` (or the
//! weighted distance `(x − z)ᵀ U (x − z)`) becomes `½‖y‖²` plus a constant, and a row
//! `a x ≥ b` becomes `(L⁻¹aᵀ)ᵀ y ≥ b − a x₀`. Rows are scaled to unit norm so that slacks are
//! Euclidean distances in y-space and `K = M Mᵀ` has a unit diagonal.

use crate::BnbError;
use faer::Mat;

/// A factored SPD matrix (row-major lower Cholesky factor), with a diagonal fast path.
#[derive(Debug, Clone)]
pub(crate) struct Factor {
    n: usize,
    /// `L` row-major (only meaningful when not diagonal).
    l: Vec<f64>,
    /// `√P_ii` (only meaningful when diagonal).
    dg: Vec<f64>,
    diagonal: bool,
}

impl Factor {
    /// Checks symmetry and positive definiteness of `p` and factors it.
    pub(crate) fn new(field: &'static str, p: &Mat<f64>) -> Result<Self, BnbError> {
        let mut f = Self { n: 0, l: Vec::new(), dg: Vec::new(), diagonal: true };
        f.refactor(field, p)?;
        Ok(f)
    }

    /// [`Factor::new`] into the buffers of `self` (they only grow: no allocation once they
    /// have held a factor of this size and kind). On an error `self` is unusable until the
    /// next successful call.
    pub(crate) fn refactor(&mut self, field: &'static str, p: &Mat<f64>) -> Result<(), BnbError> {
        let n = p.nrows();
        let scale = (0..n).fold(0.0f64, |a, i| a.max(p[(i, i)].abs())).max(f64::MIN_POSITIVE);
        let mut worst = (0, 0, 0.0f64);
        let mut diagonal = true;
        for r in 0..n {
            for c in 0..r {
                let diff = (p[(r, c)] - p[(c, r)]).abs();
                if diff > worst.2 {
                    worst = (r, c, diff);
                }
                if p[(r, c)] != 0.0 || p[(c, r)] != 0.0 {
                    diagonal = false;
                }
            }
        }
        if worst.2 > 1e-12 * scale {
            return Err(BnbError::NotSymmetric {
                field,
                row: worst.0,
                col: worst.1,
                diff: worst.2,
            });
        }
        let tiny = 1e-14 * scale;
        self.n = n;
        self.diagonal = diagonal;
        if diagonal {
            self.dg.clear();
            for i in 0..n {
                let v = p[(i, i)];
                if v.is_nan() || v <= tiny {
                    return Err(BnbError::NotPositiveDefinite { field, pivot: i, value: v });
                }
                self.dg.push(v.sqrt());
            }
            return Ok(());
        }
        self.l.clear();
        self.l.resize(n * n, 0.0);
        let l = &mut self.l;
        for j in 0..n {
            let mut dj = 0.5 * (p[(j, j)] + p[(j, j)]);
            for k in 0..j {
                dj -= l[j * n + k] * l[j * n + k];
            }
            if dj.is_nan() || dj <= tiny {
                return Err(BnbError::NotPositiveDefinite { field, pivot: j, value: dj });
            }
            let ljj = dj.sqrt();
            l[j * n + j] = ljj;
            for i in j + 1..n {
                let mut v = 0.5 * (p[(i, j)] + p[(j, i)]);
                for k in 0..j {
                    v -= l[i * n + k] * l[j * n + k];
                }
                l[i * n + j] = v / ljj;
            }
        }
        Ok(())
    }

    pub(crate) fn dim(&self) -> usize {
        self.n
    }

    /// Whether the factored matrix is diagonal.
    pub(crate) fn is_diagonal(&self) -> bool {
        self.diagonal
    }

    /// `self ← other`, reusing the buffers of `self`.
    pub(crate) fn copy_from(&mut self, other: &Factor) {
        self.n = other.n;
        self.diagonal = other.diagonal;
        self.l.clone_from(&other.l);
        self.dg.clone_from(&other.dg);
    }

    /// `x ← L⁻¹ x`.
    pub(crate) fn solve_l(&self, x: &mut [f64]) {
        if self.diagonal {
            x.iter_mut().zip(&self.dg).for_each(|(v, d)| *v /= d);
            return;
        }
        let n = self.n;
        for i in 0..n {
            let mut v = x[i];
            for k in 0..i {
                v -= self.l[i * n + k] * x[k];
            }
            x[i] = v / self.l[i * n + i];
        }
    }

    /// `x ← L⁻ᵀ x`.
    pub(crate) fn solve_lt(&self, x: &mut [f64]) {
        if self.diagonal {
            x.iter_mut().zip(&self.dg).for_each(|(v, d)| *v /= d);
            return;
        }
        let n = self.n;
        for i in (0..n).rev() {
            let v = x[i] / self.l[i * n + i];
            x[i] = v;
            for k in 0..i {
                x[k] -= self.l[i * n + k] * v;
            }
        }
    }
}

/// Scaled least-distance rows `M̂ = diag(scale) A L⁻ᵀ` and `K = M̂ M̂ᵀ` (both row-major).
#[derive(Debug, Clone)]
pub(crate) struct LdpRows {
    /// Dimension of y.
    pub(crate) n: usize,
    /// `M̂`, m×n row-major.
    pub(crate) mhat: Vec<f64>,
    /// Row scale `1/‖(A L⁻ᵀ)_j‖` (1 for a zero row).
    pub(crate) scale: Vec<f64>,
    /// `K = M̂ M̂ᵀ`, m×m row-major.
    pub(crate) k: Vec<f64>,
}

impl LdpRows {
    /// `rows` is an iterator over the rows of A (each of length n).
    pub(crate) fn new(factor: &Factor, rows: &[Vec<f64>]) -> Self {
        let n = factor.dim();
        let m = rows.len();
        let mut out = Self { n, mhat: vec![0.0; m * n], scale: vec![1.0; m], k: vec![0.0; m * m] };
        let mut norms = vec![0.0; m];
        out.refill(factor, |j, r| r.copy_from_slice(&rows[j]), &mut norms);
        out
    }

    /// Recomputes `M̂`, the scales and `K` in place for a new `A` of the same shape;
    /// `row(j, out)` writes row j of A into `out` (length n), `norms` is scratch of length m.
    pub(crate) fn refill(
        &mut self,
        factor: &Factor,
        mut row: impl FnMut(usize, &mut [f64]),
        norms: &mut [f64],
    ) {
        let n = self.n;
        let m = self.scale.len();
        for j in 0..m {
            let r = &mut self.mhat[j * n..(j + 1) * n];
            row(j, r);
            factor.solve_l(r);
            norms[j] = r.iter().map(|v| v * v).sum::<f64>().sqrt();
        }
        let big = norms.iter().fold(0.0f64, |a, &v| a.max(v));
        for j in 0..m {
            let r = &mut self.mhat[j * n..(j + 1) * n];
            self.scale[j] = 1.0;
            if norms[j] > 1e-13 * big && norms[j] > 0.0 {
                self.scale[j] = 1.0 / norms[j];
                r.iter_mut().for_each(|v| *v *= self.scale[j]);
            } else {
                // Numerically a constant row: its slack never changes with y.
                r.iter_mut().for_each(|v| *v = 0.0);
            }
        }
        let (mhat, k) = (&self.mhat, &mut self.k);
        for i in 0..m {
            for j in 0..=i {
                let v: f64 = (0..n).map(|c| mhat[i * n + c] * mhat[j * n + c]).sum();
                k[i * m + j] = v;
                k[j * m + i] = v;
            }
        }
    }

    /// `self ← other` (same shape), without allocating.
    pub(crate) fn copy_from(&mut self, other: &LdpRows) {
        self.n = other.n;
        self.mhat.copy_from_slice(&other.mhat);
        self.scale.copy_from_slice(&other.scale);
        self.k.copy_from_slice(&other.k);
    }

    /// `y = Σ_p μ_p M̂_{w_p}`.
    pub(crate) fn primal(&self, w: &[usize], mu: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        for (&j, &m) in w.iter().zip(mu) {
            let r = &self.mhat[j * self.n..(j + 1) * self.n];
            y.iter_mut().zip(r).for_each(|(v, a)| *v += m * a);
        }
    }
}

pub(crate) fn mat_rows(a: &Mat<f64>) -> Vec<Vec<f64>> {
    (0..a.nrows()).map(|r| (0..a.ncols()).map(|c| a[(r, c)]).collect()).collect()
}
