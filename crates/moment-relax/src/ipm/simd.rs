//! Vector primitives for the interior-point kernels, generic over pulp's [`Simd`] so that
//! they compile to AVX2 + FMA (or scalar code) inside whatever function dispatched them.
//! All are `#[inline(always)]`: called outside a dispatched function they would be compiled
//! for the baseline instruction set only.

use pulp::Simd;

/// dst ← dst − Σₜ l[t]·c[t] over dst's length (every c[t] at least as long).
#[inline(always)]
pub(crate) fn sub4<S: Simd>(simd: S, dst: &mut [f64], l: [f64; 4], c: [&[f64]; 4]) {
    let len = dst.len();
    let (dh, dt) = S::as_mut_simd_f64s(dst);
    let (c0, t0) = S::as_simd_f64s(&c[0][..len]);
    let (c1, t1) = S::as_simd_f64s(&c[1][..len]);
    let (c2, t2) = S::as_simd_f64s(&c[2][..len]);
    let (c3, t3) = S::as_simd_f64s(&c[3][..len]);
    let s = l.map(|v| simd.splat_f64s(v));
    for ((((d, &a0), &a1), &a2), &a3) in dh.iter_mut().zip(c0).zip(c1).zip(c2).zip(c3) {
        // Two partial sums halve the dependent FMA chain.
        let p = simd.mul_add_e_f64s(s[1], a1, simd.mul_f64s(s[0], a0));
        let q = simd.mul_add_e_f64s(s[3], a3, simd.mul_f64s(s[2], a2));
        *d = simd.sub_f64s(*d, simd.add_f64s(p, q));
    }
    for i in 0..dt.len() {
        dt[i] -= l[0] * t0[i] + l[1] * t1[i] + l[2] * t2[i] + l[3] * t3[i];
    }
}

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
    let mut acc0 = simd.splat_f64s(0.0);
    let mut acc1 = simd.splat_f64s(0.0);
    let mut pairs_x = xh.chunks_exact(2);
    let mut pairs_y = yh.chunks_exact(2);
    for (a, b) in (&mut pairs_x).zip(&mut pairs_y) {
        acc0 = simd.mul_add_e_f64s(a[0], b[0], acc0);
        acc1 = simd.mul_add_e_f64s(a[1], b[1], acc1);
    }
    for (&a, &b) in pairs_x.remainder().iter().zip(pairs_y.remainder()) {
        acc0 = simd.mul_add_e_f64s(a, b, acc0);
    }
    let mut s = simd.reduce_sum_f64s(simd.add_f64s(acc0, acc1));
    for (&a, &b) in xt.iter().zip(yt) {
        s += a * b;
    }
    s
}

/// x ← alpha·x.
#[inline(always)]
pub(crate) fn scale<S: Simd>(simd: S, x: &mut [f64], alpha: f64) {
    let (xh, xt) = S::as_mut_simd_f64s(x);
    let a = simd.splat_f64s(alpha);
    for v in xh {
        *v = simd.mul_f64s(a, *v);
    }
    for v in xt {
        *v *= alpha;
    }
}

/// dst ← dst − (x·β + y·α) over dst's length: the symmetric rank-2 update of one column.
#[inline(always)]
pub(crate) fn sub_rank2<S: Simd>(
    simd: S,
    dst: &mut [f64],
    x: &[f64],
    beta: f64,
    y: &[f64],
    alpha: f64,
) {
    let len = dst.len();
    let (dh, dt) = S::as_mut_simd_f64s(dst);
    let (xh, xt) = S::as_simd_f64s(&x[..len]);
    let (yh, yt) = S::as_simd_f64s(&y[..len]);
    let (b, a) = (simd.splat_f64s(beta), simd.splat_f64s(alpha));
    for ((d, &u), &v) in dh.iter_mut().zip(xh).zip(yh) {
        *d = simd.sub_f64s(*d, simd.mul_add_e_f64s(u, b, simd.mul_f64s(v, a)));
    }
    for ((d, &u), &v) in dt.iter_mut().zip(xt).zip(yt) {
        *d -= u * beta + v * alpha;
    }
}
