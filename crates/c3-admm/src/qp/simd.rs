//! Vector primitives for the Riccati recursion, generic over pulp's [`Simd`] so that they
//! compile to AVX2 + FMA (or scalar code) inside whatever function dispatched them. A plain
//! x86-64 build assumes SSE2 only, and the per-knot blocks (n = 10, m = 14 at pivoting
//! size) are small enough that the scalar reductions of `dense.rs` dominated a
//! factorization. All are `#[inline(always)]`: called outside a dispatched function they
//! would be compiled for the baseline instruction set only.

use pulp::Simd;

use crate::dense::{ColPattern, Dm};

/// dst ← dst + alpha·x over dst's length.
#[inline(always)]
pub(crate) fn axpy<S: Simd>(simd: S, dst: &mut [f64], alpha: f64, x: &[f64]) {
    let len = dst.len();
    let (dh, dt) = S::as_mut_simd_f64s(dst);
    let (xh, xt) = S::as_simd_f64s(&x[..len]);
    let a = simd.splat_f64s(alpha);
    for (d, &v) in dh.iter_mut().zip(xh) {
        *d = simd.mul_add_e_f64s(a, v, *d);
    }
    for (d, &v) in dt.iter_mut().zip(xt) {
        *d += alpha * v;
    }
}

/// Σᵢ x[i]·y[i] over x's length.
#[inline(always)]
pub(crate) fn dot<S: Simd>(simd: S, x: &[f64], y: &[f64]) -> f64 {
    let len = x.len();
    let (xh, xt) = S::as_simd_f64s(x);
    let (yh, yt) = S::as_simd_f64s(&y[..len]);
    let mut acc = simd.splat_f64s(0.0);
    for (&a, &b) in xh.iter().zip(yh) {
        acc = simd.mul_add_e_f64s(a, b, acc);
    }
    let mut s = simd.reduce_sum_f64s(acc);
    for (&a, &b) in xt.iter().zip(yt) {
        s += a * b;
    }
    s
}

/// Σ_{r ∈ idx} x[r]·y[r] when `idx` is given (a sparse column of x), else the dense dot.
#[inline(always)]
fn dot_pat<S: Simd>(simd: S, x: &[f64], idx: Option<&[usize]>, y: &[f64]) -> f64 {
    match idx {
        Some(idx) => idx.iter().map(|&r| x[r] * y[r]).sum(),
        None => dot(simd, x, y),
    }
}

/// `c ← c + a b` skipping the zeros of `b` (pattern `pat`).
#[inline(always)]
pub(crate) fn gemm_nn_pat<S: Simd>(simd: S, c: &mut Dm, a: &Dm, b: &Dm, pat: &ColPattern) {
    let m = a.rows;
    for j in 0..b.cols {
        let cj = &mut c.data[j * m..(j + 1) * m];
        let bj = b.col(j);
        for &l in pat.nonzero_rows(j) {
            axpy(simd, cj, bj[l], a.col(l));
        }
    }
}

/// `c ← c + aᵀ b` with the pattern of `a`.
#[inline(always)]
pub(crate) fn gemm_tn_pat<S: Simd>(simd: S, c: &mut Dm, a: &Dm, pat: &ColPattern, b: &Dm) {
    for i in 0..a.cols {
        let (ai, idx) = (a.col(i), pat.sparse_col(i));
        for j in 0..b.cols {
            *c.at_mut(i, j) += dot_pat(simd, ai, idx, b.col(j));
        }
    }
}

/// `c ← c + aᵀ b` for a product known to be symmetric: the lower triangle is computed and
/// mirrored. With `pat`, the sparse columns of `a` are gathered.
#[inline(always)]
pub(crate) fn gemm_tn_sym_pat<S: Simd>(
    simd: S,
    c: &mut Dm,
    alpha: f64,
    a: &Dm,
    pat: Option<&ColPattern>,
    b: &Dm,
) {
    for i in 0..a.cols {
        let ai = a.col(i);
        let idx = pat.and_then(|p| p.sparse_col(i));
        for j in 0..=i {
            let s = alpha * dot_pat(simd, ai, idx, b.col(j));
            *c.at_mut(i, j) += s;
            if i != j {
                *c.at_mut(j, i) += s;
            }
        }
    }
}

/// In-place Cholesky `a = L Lᵀ` (as [`crate::dense::cholesky_in_place`], same pivot test).
#[inline(always)]
pub(crate) fn cholesky_in_place<S: Simd>(simd: S, a: &mut Dm) -> Result<(), usize> {
    let n = a.rows;
    let scale = (0..n).map(|i| a.at(i, i).abs()).fold(0.0f64, f64::max).max(f64::MIN_POSITIVE);
    let tol = 1e-13 * scale;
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
                axpy(simd, &mut colk[k..], -ljk, &colj[k..]);
            }
        }
    }
    Ok(())
}

/// `x ← L⁻¹ x` for the lower-triangular `L`.
#[inline(always)]
pub(crate) fn forward_subst<S: Simd>(simd: S, l: &Dm, x: &mut [f64]) {
    let n = l.rows;
    for i in 0..n {
        let col = l.col(i);
        let xi = x[i] / col[i];
        x[i] = xi;
        if xi != 0.0 {
            axpy(simd, &mut x[i + 1..n], -xi, &col[i + 1..n]);
        }
    }
}

/// `Yᵀ ← (L⁻¹ H)ᵀ` for the lower-triangular `L` (m × m) and `H` (m × n), into `yt`
/// (n × m). Row i of Y is (row i of H − Σ_{j<i} L_ij · row j of Y) / L_ii: with the rows
/// stored as columns of `yt` that is m(m−1)/2 updates of length n, instead of n·m(m−1)/2
/// short ones column by column.
#[inline(always)]
pub(crate) fn forward_subst_rows<S: Simd>(simd: S, l: &Dm, h: &Dm, yt: &mut Dm) {
    let (m, n) = (h.rows, h.cols);
    for i in 0..m {
        let (done, rest) = yt.data.split_at_mut(i * n);
        let yi = &mut rest[..n];
        for (c, v) in yi.iter_mut().enumerate() {
            *v = h.at(i, c);
        }
        for j in 0..i {
            let lij = l.at(i, j);
            if lij != 0.0 {
                axpy(simd, yi, -lij, &done[j * n..(j + 1) * n]);
            }
        }
        let d = l.at(i, i);
        yi.iter_mut().for_each(|v| *v /= d);
    }
}

/// `c ← c − YᵀY` from `yt` = Yᵀ (n × m): column b of c loses Σ_i Y_ib · (column i of yt).
/// Both triangles are computed; entry (a, b) and (b, a) use the same products in the same
/// order, so the result stays exactly symmetric.
#[inline(always)]
pub(crate) fn sub_gram_rows<S: Simd>(simd: S, c: &mut Dm, yt: &Dm) {
    let n = yt.rows;
    for b in 0..n {
        let cb = &mut c.data[b * n..(b + 1) * n];
        for i in 0..yt.cols {
            let yi = yt.col(i);
            axpy(simd, cb, -yi[b], yi);
        }
    }
}

/// `x ← L⁻ᵀ x` for the lower-triangular `L`.
#[inline(always)]
pub(crate) fn backward_subst<S: Simd>(simd: S, l: &Dm, x: &mut [f64]) {
    let n = l.rows;
    for i in (0..n).rev() {
        let col = l.col(i);
        let (head, tail) = x.split_at_mut(i + 1);
        let s = dot(simd, &col[i + 1..n], &tail[..n - i - 1]);
        head[i] = (head[i] - s) / col[i];
    }
}

/// `y ← y + α a x` (zeros of x skipped).
#[inline(always)]
pub(crate) fn gemv_n<S: Simd>(simd: S, y: &mut [f64], alpha: f64, a: &Dm, x: &[f64]) {
    for (l, &xl) in x.iter().enumerate() {
        let s = alpha * xl;
        if s != 0.0 {
            axpy(simd, y, s, a.col(l));
        }
    }
}

/// `y ← y + α aᵀ x`, with the pattern of `a` when given.
#[inline(always)]
pub(crate) fn gemv_t_pat<S: Simd>(
    simd: S,
    y: &mut [f64],
    alpha: f64,
    a: &Dm,
    pat: Option<&ColPattern>,
    x: &[f64],
) {
    for (i, yi) in y.iter_mut().enumerate() {
        let idx = pat.and_then(|p| p.sparse_col(i));
        *yi += alpha * dot_pat(simd, a.col(i), idx, x);
    }
}

#[cfg(test)]
mod tests {
    use pulp::{Arch, Simd, WithSimd};
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    use crate::dense::{self, ColPattern, Dm};

    /// A random `rows × cols` matrix whose odd columns are mostly zeros, so that both the
    /// gathered (sparse) and the vector (dense) paths run.
    fn random(rng: &mut StdRng, rows: usize, cols: usize) -> Dm {
        let mut m = Dm::zeros(rows, cols);
        for j in 0..cols {
            for i in 0..rows {
                if j % 2 == 0 || rng.random::<f64>() < 0.25 {
                    *m.at_mut(i, j) = rng.random::<f64>() - 0.5;
                }
            }
        }
        m
    }

    fn pattern(m: &Dm) -> ColPattern {
        let mut p = ColPattern::default();
        p.refill(m);
        p
    }

    fn close(a: &[f64], b: &[f64]) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-12 * (1.0 + y.abs()))
    }

    /// Every SIMD kernel against its scalar reference in `dense.rs`, at the pivoting
    /// sizes (n = 10, m = 14) and at sizes below one vector.
    struct Check(u64);

    impl WithSimd for Check {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: Simd>(self, simd: S) {
            let mut rng = StdRng::seed_from_u64(self.0);
            for (n, m) in [(10, 14), (3, 2), (7, 9)] {
                let (p, a, b) =
                    (random(&mut rng, n, n), random(&mut rng, n, n), random(&mut rng, n, m));
                let (pa, pb) = (pattern(&a), pattern(&b));
                let (mut c1, mut c2) = (random(&mut rng, n, m), Dm::zeros(n, m));
                c2.copy_from(&c1);
                super::gemm_nn_pat(simd, &mut c1, &p, &b, &pb);
                dense::gemm_nn_pat(&mut c2, 1.0, &p, &b, &pb);
                assert!(close(&c1.data, &c2.data));
                let (mut h1, mut h2) = (Dm::zeros(m, n), Dm::zeros(m, n));
                super::gemm_tn_pat(simd, &mut h1, &b, &pb, &a);
                dense::gemm_tn_pat(&mut h2, 1.0, &b, &pb, &a);
                assert!(close(&h1.data, &h2.data));
                let (mut s1, mut s2) = (Dm::zeros(n, n), Dm::zeros(n, n));
                super::gemm_tn_sym_pat(simd, &mut s1, -0.5, &a, Some(&pa), &a);
                dense::gemm_tn_sym_pat(&mut s2, -0.5, &a, &pa, &a);
                assert!(close(&s1.data, &s2.data));
                let x: Vec<f64> = (0..n).map(|_| rng.random::<f64>()).collect();
                let (mut y1, mut y2) = (vec![1.0; m], vec![1.0; m]);
                super::gemv_t_pat(simd, &mut y1, 2.0, &b, Some(&pb), &x);
                dense::gemv_t_pat(&mut y2, 2.0, &b, &pb, &x);
                assert!(close(&y1, &y2));
                // An SPD matrix: its Cholesky factor, solves, Y = L⁻¹H and H − YᵀY.
                let mut spd = Dm::zeros(m, m);
                dense::gemm_tn(
                    &mut spd,
                    1.0,
                    &random(&mut rng, m + 2, m),
                    &random(&mut rng, m + 2, m),
                );
                let mut g = Dm::zeros(m, m);
                dense::gemm_tn(&mut g, 1.0, &spd, &spd);
                (0..m).for_each(|i| *g.at_mut(i, i) += 1.0);
                let (mut l1, mut l2) = (g.clone(), g.clone());
                super::cholesky_in_place(simd, &mut l1).unwrap();
                dense::cholesky_in_place(&mut l2).unwrap();
                assert!(close(&l1.data, &l2.data));
                let (mut v1, mut v2) = (y1.clone(), y1.clone());
                super::forward_subst(simd, &l1, &mut v1);
                super::backward_subst(simd, &l1, &mut v1);
                dense::cholesky_solve(&l2, &mut v2);
                assert!(close(&v1, &v2));
                let hvx = random(&mut rng, m, n);
                let mut yt = Dm::zeros(n, m);
                super::forward_subst_rows(simd, &l1, &hvx, &mut yt);
                let mut y = hvx.clone();
                for j in 0..n {
                    dense::forward_subst(&l2, &mut y.data[j * m..(j + 1) * m]);
                }
                assert!((0..m).all(|i| (0..n).all(|j| (yt.at(j, i) - y.at(i, j)).abs() < 1e-12)));
                let (mut r1, mut r2) = (p.clone(), p.clone());
                super::sub_gram_rows(simd, &mut r1, &yt);
                dense::gemm_tn_sym(&mut r2, -1.0, &y, &y);
                assert!(close(&r1.data, &r2.data));
                let (mut w1, mut w2) = (vec![0.5; n], vec![0.5; n]);
                super::gemv_n(simd, &mut w1, -1.0, &yt, &y1);
                dense::gemv_n(&mut w2, -1.0, &yt, &y1);
                assert!(close(&w1, &w2));
            }
        }
    }

    #[test]
    fn simd_kernels_match_scalar_references() {
        Arch::new().dispatch(Check(7));
        Check(8).with_simd(pulp::Scalar::new());
    }
}
