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

/// `dst ← dst + Σ_l coefs[l] · src[l·stride..][..dst.len()]`, the sums kept in registers
/// over blocks of up to four vectors of `dst` (one load and store of `dst` in all, instead
/// of one per term as with repeated [`axpy`]). The terms are added in order of `l`.
#[inline(always)]
pub(crate) fn multi_axpy<S: Simd>(
    simd: S,
    dst: &mut [f64],
    coefs: &[f64],
    src: &[f64],
    stride: usize,
) {
    combine::<S, false>(simd, dst, coefs, src, stride);
}

/// `dst ← dst − Σ_l coefs[l] · src[l·stride..][..dst.len()]`, as [`multi_axpy`].
#[inline(always)]
pub(crate) fn multi_sub<S: Simd>(
    simd: S,
    dst: &mut [f64],
    coefs: &[f64],
    src: &[f64],
    stride: usize,
) {
    combine::<S, true>(simd, dst, coefs, src, stride);
}

/// `dst ← dst − Σ_{i < count} src[i·stride + at] · src[i·stride..][..dst.len()]`: a
/// left-looking Cholesky column update, whose multipliers (row `at` of the factored
/// columns) are read in place. Accumulated in registers as in [`multi_axpy`]; the same
/// rounding as adding the negated products one by one with fused multiply-adds.
#[inline(always)]
pub(crate) fn sub_col_products<S: Simd>(
    simd: S,
    dst: &mut [f64],
    src: &[f64],
    stride: usize,
    count: usize,
    at: usize,
) {
    if count == 0 {
        return;
    }
    let lanes = core::mem::size_of::<S::f64s>() / core::mem::size_of::<f64>();
    let len = dst.len();
    let src = &src[..(count - 1) * stride + len.max(at + 1)];
    let (dh, dt) = S::as_mut_simd_f64s(dst);
    let nv = dh.len();
    let mut q0 = 0;
    while q0 < nv {
        let w = (nv - q0).min(4);
        let d = &mut dh[q0..q0 + w];
        let off = q0 * lanes;
        match w {
            4 => sub_block::<S, 4>(simd, d, src, stride, count, at, off),
            3 => sub_block::<S, 3>(simd, d, src, stride, count, at, off),
            2 => sub_block::<S, 2>(simd, d, src, stride, count, at, off),
            _ => sub_block::<S, 1>(simd, d, src, stride, count, at, off),
        }
        q0 += w;
    }
    let head = nv * lanes;
    for (r, d) in dt.iter_mut().enumerate() {
        for i in 0..count {
            *d = (-src[i * stride + at]).mul_add(src[i * stride + head + r], *d);
        }
    }
}

/// `V` vectors of [`sub_col_products`] starting at element `off` of every column.
#[inline(always)]
fn sub_block<S: Simd, const V: usize>(
    simd: S,
    dst: &mut [S::f64s],
    src: &[f64],
    stride: usize,
    count: usize,
    at: usize,
    off: usize,
) {
    let lanes = core::mem::size_of::<S::f64s>() / core::mem::size_of::<f64>();
    let mut acc: [S::f64s; V] = core::array::from_fn(|q| dst[q]);
    for i in 0..count {
        let base = i * stride;
        let cv = simd.splat_f64s(src[base + at]);
        let (sv, _) = S::as_simd_f64s(&src[base + off..base + off + V * lanes]);
        for q in 0..V {
            acc[q] = simd.negate_mul_add_e_f64s(cv, sv[q], acc[q]);
        }
    }
    dst.copy_from_slice(&acc);
}

/// `dst ← Σ_{l ∈ idx} col[l] · src[l·stride..][..dst.len()]` (`idx`: the nonzeros of
/// `col`), accumulated in registers as in [`multi_axpy`].
#[inline(always)]
pub(crate) fn sparse_combination<S: Simd>(
    simd: S,
    dst: &mut [f64],
    col: &[f64],
    idx: &[usize],
    src: &[f64],
    stride: usize,
) {
    let lanes = core::mem::size_of::<S::f64s>() / core::mem::size_of::<f64>();
    let len = dst.len();
    let (dh, dt) = S::as_mut_simd_f64s(dst);
    let nv = dh.len();
    let mut q0 = 0;
    while q0 < nv {
        let w = (nv - q0).min(4);
        let d = &mut dh[q0..q0 + w];
        let off = q0 * lanes;
        match w {
            4 => sparse_block::<S, 4>(simd, d, col, idx, src, stride, off),
            3 => sparse_block::<S, 3>(simd, d, col, idx, src, stride, off),
            2 => sparse_block::<S, 2>(simd, d, col, idx, src, stride, off),
            _ => sparse_block::<S, 1>(simd, d, col, idx, src, stride, off),
        }
        q0 += w;
    }
    let head = nv * lanes;
    for (i, d) in dt.iter_mut().enumerate() {
        *d = idx.iter().map(|&l| col[l] * src[l * stride + head + i]).sum();
    }
    debug_assert!(idx.iter().all(|&l| src.len() >= l * stride + len));
}

/// `V` vectors of [`sparse_combination`] starting at element `off` of every column.
#[inline(always)]
fn sparse_block<S: Simd, const V: usize>(
    simd: S,
    dst: &mut [S::f64s],
    col: &[f64],
    idx: &[usize],
    src: &[f64],
    stride: usize,
    off: usize,
) {
    let lanes = core::mem::size_of::<S::f64s>() / core::mem::size_of::<f64>();
    let mut acc: [S::f64s; V] = [simd.splat_f64s(0.0); V];
    for &l in idx {
        let cv = simd.splat_f64s(col[l]);
        let base = l * stride + off;
        let (sv, _) = S::as_simd_f64s(&src[base..base + V * lanes]);
        for q in 0..V {
            acc[q] = simd.mul_add_e_f64s(cv, sv[q], acc[q]);
        }
    }
    dst.copy_from_slice(&acc);
}

#[inline(always)]
fn combine<S: Simd, const NEG: bool>(
    simd: S,
    dst: &mut [f64],
    coefs: &[f64],
    src: &[f64],
    stride: usize,
) {
    let len = dst.len();
    debug_assert!(coefs.is_empty() || src.len() >= (coefs.len() - 1) * stride + len);
    let lanes = core::mem::size_of::<S::f64s>() / core::mem::size_of::<f64>();
    let (dh, dt) = S::as_mut_simd_f64s(dst);
    let nv = dh.len();
    let mut q0 = 0;
    while q0 < nv {
        let w = (nv - q0).min(4);
        let d = &mut dh[q0..q0 + w];
        let off = q0 * lanes;
        match w {
            4 => block::<S, 4, NEG>(simd, d, coefs, src, stride, off),
            3 => block::<S, 3, NEG>(simd, d, coefs, src, stride, off),
            2 => block::<S, 2, NEG>(simd, d, coefs, src, stride, off),
            _ => block::<S, 1, NEG>(simd, d, coefs, src, stride, off),
        }
        q0 += w;
    }
    let head = nv * lanes;
    for (i, d) in dt.iter_mut().enumerate() {
        for (l, &c) in coefs.iter().enumerate() {
            let c = if NEG { -c } else { c };
            *d = c.mul_add(src[l * stride + head + i], *d);
        }
    }
}

/// `V` vectors of [`combine`] starting at element `off` of every source column.
#[inline(always)]
fn block<S: Simd, const V: usize, const NEG: bool>(
    simd: S,
    dst: &mut [S::f64s],
    coefs: &[f64],
    src: &[f64],
    stride: usize,
    off: usize,
) {
    let lanes = core::mem::size_of::<S::f64s>() / core::mem::size_of::<f64>();
    let mut acc: [S::f64s; V] = core::array::from_fn(|q| dst[q]);
    for (l, &c) in coefs.iter().enumerate() {
        let cv = simd.splat_f64s(c);
        let base = l * stride + off;
        let (sv, _) = S::as_simd_f64s(&src[base..base + V * lanes]);
        for q in 0..V {
            acc[q] = if NEG {
                simd.negate_mul_add_e_f64s(cv, sv[q], acc[q])
            } else {
                simd.mul_add_e_f64s(cv, sv[q], acc[q])
            };
        }
    }
    dst.copy_from_slice(&acc);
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
                let b = random(&mut rng, n, m);
                let pb = pattern(&b);
                let x: Vec<f64> = (0..n).map(|_| rng.random::<f64>()).collect();
                let (mut y1, mut y2) = (vec![1.0; m], vec![1.0; m]);
                super::gemv_t_pat(simd, &mut y1, 2.0, &b, Some(&pb), &x);
                dense::gemv_t_pat(&mut y2, 2.0, &b, &pb, &x);
                assert!(close(&y1, &y2));
                // An SPD matrix: its Cholesky factor and solves.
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
                let yt = random(&mut rng, n, m);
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
