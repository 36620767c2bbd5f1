//! Small dense kernels on faer matrices with preallocated scratch (no allocation per call).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{
    LltRegularization, cholesky_in_place, cholesky_in_place_scratch,
};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par};
use pulp::{Arch, Simd, WithSimd};

use super::flat;
use super::simd::{axpy, dot, scale, sub_rank2};

/// Scratch for the kernels, sized for matrices up to `n` (blocks) and `m` (Schur).
pub(crate) struct Scratch {
    buf: MemBuffer,
    tmp: Mat<f64>,
    tmp2: Mat<f64>,
    flat: Vec<f64>,
    d: Vec<f64>,
    e: Vec<f64>,
    v: Vec<f64>,
    p: Vec<f64>,
    cols: Vec<f64>,
}

impl Scratch {
    pub(crate) fn new(n: usize, m: usize) -> Self {
        let dim = n.max(m).max(1);
        let req = cholesky_in_place_scratch::<f64>(dim, Par::Seq, Default::default());
        let n1 = n.max(1);
        Self {
            buf: MemBuffer::new(req),
            tmp: Mat::zeros(n1, n1),
            tmp2: Mat::zeros(n1, n1),
            flat: vec![0.0; n1 * n1],
            d: vec![0.0; n1],
            e: vec![0.0; n1],
            v: vec![0.0; n1],
            p: vec![0.0; n1],
            cols: vec![0.0; 4 * n1],
        }
    }
}

/// dst = a · b.
#[inline]
pub(crate) fn mul(dst: MatMut<'_, f64>, a: MatRef<'_, f64>, b: MatRef<'_, f64>) {
    matmul(dst, Accum::Replace, a, b, 1.0, Par::Seq);
}

/// dst += alpha · a · b.
#[inline]
pub(crate) fn mul_add(dst: MatMut<'_, f64>, a: MatRef<'_, f64>, b: MatRef<'_, f64>, alpha: f64) {
    matmul(dst, Accum::Add, a, b, alpha, Par::Seq);
}

/// dst_ij = f(dst_ij, a_ij) over all entries, column slice by column slice (faer's checked
/// (i, j) indexing costs more than the arithmetic in these n² loops).
#[inline]
pub(crate) fn zip_apply(dst: &mut Mat<f64>, a: &Mat<f64>, mut f: impl FnMut(&mut f64, f64)) {
    for j in 0..dst.ncols() {
        for (d, &x) in dst.col_as_slice_mut(j).iter_mut().zip(a.col_as_slice(j)) {
            f(d, x);
        }
    }
}

/// dst_ij = f(dst_ij, a_ij, b_ij) over all entries.
#[inline]
pub(crate) fn zip_apply2(
    dst: &mut Mat<f64>,
    a: &Mat<f64>,
    b: &Mat<f64>,
    mut f: impl FnMut(&mut f64, f64, f64),
) {
    for j in 0..dst.ncols() {
        let (aj, bj) = (a.col_as_slice(j), b.col_as_slice(j));
        for ((d, &x), &y) in dst.col_as_slice_mut(j).iter_mut().zip(aj).zip(bj) {
            f(d, x, y);
        }
    }
}

/// Σ_ij f(a_ij, b_ij, c_ij, d_ij).
#[inline]
pub(crate) fn zip_sum4(
    a: &Mat<f64>,
    b: &Mat<f64>,
    c: &Mat<f64>,
    d: &Mat<f64>,
    mut f: impl FnMut(f64, f64, f64, f64) -> f64,
) -> f64 {
    let mut s = 0.0;
    for j in 0..a.ncols() {
        let (aj, bj, cj, dj) =
            (a.col_as_slice(j), b.col_as_slice(j), c.col_as_slice(j), d.col_as_slice(j));
        for (((&w, &x), &y), &z) in aj.iter().zip(bj).zip(cj).zip(dj) {
            s += f(w, x, y, z);
        }
    }
    s
}

/// m ← ½(m + mᵀ).
pub(crate) fn symmetrize(m: &mut Mat<f64>) {
    let n = m.nrows();
    // A local view keeps the pointer and strides in registers (through `&mut Mat` they were
    // reloaded after every store).
    let mut v = m.as_mut();
    for j in 0..n {
        for i in (j + 1)..n {
            let x = 0.5 * (v[(i, j)] + v[(j, i)]);
            v[(i, j)] = x;
            v[(j, i)] = x;
        }
    }
}

/// Lower Cholesky factor of `src` into `l` (upper part zeroed). False if not positive
/// definite. faer's factorization: it is slower than [`flat::cholesky_strict`] at these
/// sides, but the iterates' factors feed every direction, and with the flat kernel's rounding
/// the end game of degenerate SDPs (order-2 MaxCut of K4) stopped measurably less accurate.
pub(crate) fn cholesky(src: &Mat<f64>, l: &mut Mat<f64>, s: &mut Scratch) -> bool {
    l.copy_from(src);
    let n = l.nrows();
    let ok = cholesky_in_place(
        l.as_mut(),
        LltRegularization::default(),
        Par::Seq,
        MemStack::new(&mut s.buf),
        Default::default(),
    )
    .is_ok();
    for j in 0..n {
        l.col_as_slice_mut(j)[..j].fill(0.0);
    }
    ok && (0..n).all(|i| l[(i, i)].is_finite() && l[(i, i)] > 0.0)
}

/// Whether x + α·dx is positive definite (a strict Cholesky attempt on its lower triangle in
/// the flat scratch).
fn pd_along(x: &Mat<f64>, dx: &Mat<f64>, alpha: f64, s: &mut Scratch) -> bool {
    let n = x.nrows();
    let w = &mut s.flat[..n * n];
    for j in 0..n {
        let (xc, dc) = (x.col_as_slice(j), dx.col_as_slice(j));
        for ((t, &xv), &dv) in w[j * n + j..(j + 1) * n].iter_mut().zip(&xc[j..]).zip(&dc[j..]) {
            *t = xv + alpha * dv;
        }
    }
    flat::cholesky_strict(w, n)
}

/// A lower bound on the largest α ≤ cap with x + α·dx ≻ 0, within cap/2^levels: bisection on
/// Cholesky attempts (n³/3 each), for steps whose length only steers a heuristic.
pub(crate) fn max_step_coarse(
    x: &Mat<f64>,
    dx: &Mat<f64>,
    s: &mut Scratch,
    cap: f64,
    levels: usize,
) -> f64 {
    if x.nrows() == 0 || pd_along(x, dx, cap, s) {
        return cap;
    }
    let (mut lo, mut hi) = (0.0, cap);
    for _ in 0..levels {
        let mid = 0.5 * (lo + hi);
        if pd_along(x, dx, mid, s) { lo = mid } else { hi = mid }
    }
    lo
}

/// linv = L⁻¹ for a lower-triangular L (forward substitution on the identity, n³/6 flops).
/// Four columns of L⁻¹ are solved together in `s`'s column buffer, so that each column of L
/// is read once for the four and the four updates are independent (one column at a time, the
/// short dependent axpys took 1.6 µs at side 17, the four together 1.1 µs). Every entry sees
/// the same operations in the same order as in a column-by-column substitution, except that
/// an update by y = 0 (which that skips) is applied: the values are the same, but a −0 can
/// come out as +0.
pub(crate) fn lower_inverse(l: &Mat<f64>, linv: &mut Mat<f64>, s: &mut Scratch) {
    Arch::new().dispatch(LowerInverse { l, linv, buf: &mut s.cols })
}

struct LowerInverse<'a> {
    l: &'a Mat<f64>,
    linv: &'a mut Mat<f64>,
    buf: &'a mut [f64],
}

impl WithSimd for LowerInverse<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) {
        let Self { l, linv, buf } = self;
        let n = l.nrows();
        let mut j0 = 0;
        while j0 < n {
            let w = (n - j0).min(4);
            let buf = &mut buf[..4 * n];
            buf.fill(0.0);
            let (c0, rest) = buf.split_at_mut(n);
            let (c1, rest) = rest.split_at_mut(n);
            let (c2, c3) = rest.split_at_mut(n);
            let mut cols = [c0, c1, c2, c3];
            for (t, c) in cols.iter_mut().enumerate().take(w) {
                c[j0 + t] = 1.0;
            }
            for k in j0..n {
                let lk = l.col_as_slice(k);
                // Columns t ≥ w (past the last column) and t with j0 + t > k hold zeros
                // above and at k, so their y is 0 and the update leaves them unchanged.
                let mut y = [0.0; 4];
                for (t, c) in cols.iter_mut().enumerate() {
                    let v = c[k] / lk[k];
                    c[k] = v;
                    y[t] = v;
                }
                let [c0, c1, c2, c3] = &mut cols;
                sub4_columns(simd, [c0, c1, c2, c3], k + 1, y, &lk[k + 1..n]);
            }
            for (t, c) in cols.iter().enumerate().take(w) {
                linv.col_as_slice_mut(j0 + t).copy_from_slice(c);
            }
            j0 += w;
        }
    }
}

/// c_t[from..] ← c_t[from..] − y_t·src for t = 0..4, one fused multiply–add per entry (the
/// rounding of `axpy` with −y_t).
#[inline(always)]
fn sub4_columns<S: Simd>(simd: S, c: [&mut [f64]; 4], from: usize, y: [f64; 4], src: &[f64]) {
    let [c0, c1, c2, c3] = c;
    let (sh, st) = S::as_simd_f64s(src);
    let ys = y.map(|v| simd.splat_f64s(-v));
    let (h0, t0) = S::as_mut_simd_f64s(&mut c0[from..]);
    let (h1, t1) = S::as_mut_simd_f64s(&mut c1[from..]);
    let (h2, t2) = S::as_mut_simd_f64s(&mut c2[from..]);
    let (h3, t3) = S::as_mut_simd_f64s(&mut c3[from..]);
    for ((((&x, a), b), c), d) in sh.iter().zip(h0).zip(h1).zip(h2).zip(h3) {
        *a = simd.mul_add_e_f64s(ys[0], x, *a);
        *b = simd.mul_add_e_f64s(ys[1], x, *b);
        *c = simd.mul_add_e_f64s(ys[2], x, *c);
        *d = simd.mul_add_e_f64s(ys[3], x, *d);
    }
    for ((((&x, a), b), c), d) in st.iter().zip(t0).zip(t1).zip(t2).zip(t3) {
        *a += -y[0] * x;
        *b += -y[1] * x;
        *c += -y[2] * x;
        *d += -y[3] * x;
    }
}

/// inv = (L Lᵀ)⁻¹ = L⁻ᵀL⁻¹ from linv = L⁻¹.
pub(crate) fn inverse_from_lower_inverse(linv: &Mat<f64>, inv: &mut Mat<f64>) {
    mul(inv.as_mut(), linv.transpose(), linv.as_ref());
    symmetrize(inv);
}

/// The largest α ≤ `cap` with L Lᵀ + α D ⪰ 0 (∞ → `cap`), given linv = L⁻¹:
/// α_max = −1/λ_min(L⁻¹ D L⁻ᵀ), with λ_min bounded from below so the step stays inside the
/// cone.
pub(crate) fn max_step(linv: &Mat<f64>, d: &Mat<f64>, s: &mut Scratch, cap: f64) -> f64 {
    let n = linv.nrows();
    if n == 0 {
        return cap;
    }
    let mut t = s.tmp.as_mut().submatrix_mut(0, 0, n, n);
    mul(t.as_mut(), linv.as_ref(), d.as_ref());
    let mut u = s.tmp2.as_mut().submatrix_mut(0, 0, n, n);
    mul(u.as_mut(), t.as_ref(), linv.transpose());
    // T = L⁻¹DL⁻ᵀ, symmetrized, into the flat work array (both triangles).
    let w = &mut s.flat[..n * n];
    for j in 0..n {
        for i in j..n {
            let v = 0.5 * (u[(i, j)] + u[(j, i)]);
            w[j * n + i] = v;
            w[i * n + j] = v;
        }
    }
    if w.iter().any(|x| !x.is_finite()) {
        return 0.0;
    }
    tridiagonalize(w, n, &mut s.d, &mut s.e, &mut s.v, &mut s.p);
    let lmin = min_eigenvalue_of_tridiagonal(&s.d[..n], &mut s.e[..n]);
    if lmin.is_nan() {
        return 0.0;
    }
    if lmin >= 0.0 { cap } else { (-1.0 / lmin).min(cap) }
}

/// [`max_step`] for x = L Lᵀ, except that a step that keeps x + cap·d positive definite (one
/// Cholesky attempt) returns `cap` without the eigenvalue.
pub(crate) fn max_step_within(
    x: &Mat<f64>,
    linv: &Mat<f64>,
    d: &Mat<f64>,
    s: &mut Scratch,
    cap: f64,
) -> f64 {
    if x.nrows() == 0 || pd_along(x, d, cap, s) {
        return cap;
    }
    max_step(linv, d, s, cap)
}

/// Householder reduction of the symmetric n×n matrix `a` (column-major, both triangles
/// read, destroyed) to tridiagonal form: diagonal in `d`, off-diagonal in `e[..n − 1]`.
/// Both triangles are kept up to date because full contiguous columns make the matrix–vector
/// product and the rank-2 update plain axpy loops; at the sizes of moment matrices (n ≤ 50)
/// that beats both the half-storage version's short strided loops and faer's blocked
/// routine, whose setup costs more than the arithmetic here.
fn tridiagonalize(
    a: &mut [f64],
    n: usize,
    d: &mut [f64],
    e: &mut [f64],
    v: &mut [f64],
    p: &mut [f64],
) {
    Arch::new().dispatch(Tridiagonalize { a, n, d, e, v, p })
}

struct Tridiagonalize<'a> {
    a: &'a mut [f64],
    n: usize,
    d: &'a mut [f64],
    e: &'a mut [f64],
    v: &'a mut [f64],
    p: &'a mut [f64],
}

impl WithSimd for Tridiagonalize<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) {
        let Self { a, n, d, e, v, p } = self;
        for k in 0..n.saturating_sub(2) {
            let m = n - k - 1;
            let off = k + 1;
            // x = A[k+1.., k]; v = x − α e₁ normalized, α = −sign(x₀)‖x‖.
            let x = &a[k * n + off..k * n + n];
            v[..m].copy_from_slice(x);
            let nx = dot(simd, x, x).sqrt();
            d[k] = a[k * n + k];
            if nx == 0.0 {
                e[k] = 0.0;
                continue;
            }
            let alpha = if v[0] > 0.0 { -nx } else { nx };
            e[k] = alpha;
            v[0] -= alpha;
            let nv = dot(simd, &v[..m], &v[..m]).sqrt();
            if nv == 0.0 {
                continue;
            }
            scale(simd, &mut v[..m], 1.0 / nv);
            let (v, p) = (&v[..m], &mut p[..m]);
            // p = A_sub v.
            p.fill(0.0);
            for (j, &vj) in v.iter().enumerate() {
                let col = &a[(off + j) * n + off..(off + j) * n + off + m];
                axpy(simd, p, vj, col);
            }
            // w = p − (vᵀp) v (kept in p); A_sub ← A_sub − 2(v wᵀ + w vᵀ).
            let kk = dot(simd, v, p);
            axpy(simd, p, -kk, v);
            for j in 0..m {
                let (vj, pj) = (2.0 * v[j], 2.0 * p[j]);
                let col = &mut a[(off + j) * n + off..(off + j) * n + off + m];
                sub_rank2(simd, col, v, pj, p, vj);
            }
        }
        if n >= 2 {
            d[n - 2] = a[(n - 2) * n + n - 2];
            e[n - 2] = a[(n - 2) * n + n - 1];
        }
        d[n - 1] = a[(n - 1) * n + n - 1];
    }
}

/// A lower bound (within a relative 1e-7) on the smallest eigenvalue of the symmetric
/// tridiagonal matrix with diagonal `d` and off-diagonal `e[..n − 1]` (`e` is overwritten):
/// a short bisection on the Sturm count, then Laguerre's method on the characteristic
/// polynomial from the left. NaN for non-finite input.
///
/// For a polynomial with real roots, Laguerre iterates started below the smallest root rise
/// monotonically and never pass it, so every iterate is a lower bound, which is what a safe
/// step length needs; near a simple λ_min they converge cubically (bisection gains one bit
/// per sweep), and a repeated λ_min still converges linearly at a good rate.
pub(crate) fn min_eigenvalue_of_tridiagonal(d: &[f64], e: &mut [f64]) -> f64 {
    let n = d.len();
    if n == 0 {
        return f64::INFINITY;
    }
    if d.iter().chain(&e[..n - 1]).any(|x| !x.is_finite()) {
        return f64::NAN;
    }
    // Gershgorin interval.
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..n {
        let r = if i > 0 { e[i - 1].abs() } else { 0.0 } + if i + 1 < n { e[i].abs() } else { 0.0 };
        lo = lo.min(d[i] - r);
        hi = hi.max(d[i] + r);
    }
    // e ← e² once: the recurrences only use the squares.
    for v in &mut e[..n - 1] {
        *v *= *v;
    }
    let e2 = &e[..n - 1];
    let tiny = |x: f64| f64::EPSILON * (1.0 + x.abs());
    let count_below = |x: f64| -> usize {
        let mut c = 0;
        let mut q = d[0] - x;
        if q < 0.0 {
            c += 1;
        }
        for (&di, &ei) in d[1..].iter().zip(e2) {
            let qq = if q == 0.0 { tiny(x) } else { q };
            q = di - x - ei / qq;
            if q < 0.0 {
                c += 1;
            }
        }
        c
    };
    // Only the sign and a lower bound matter: no negative eigenvalue means a full step.
    if count_below(0.0) == 0 {
        return 0.0_f64.max(lo);
    }
    // λ_min ≤ every diagonal entry of T (a Rayleigh quotient), which narrows the bracket.
    hi = d.iter().fold(hi.min(0.0), |a, &x| a.min(x));
    let floor = (4.0 * f64::EPSILON * lo.abs().max(hi.abs())).max(f64::MIN_POSITIVE);
    let rel = 1e-7;
    // No bisection first: from far below the spectrum the Laguerre step is already close to
    // the distance to λ_min (G ≈ n/|x|, nH − G² ≈ 0), so it homes in within a few steps.
    // Laguerre's method from lo (below every eigenvalue). The pivots q_i of T − xI = LDLᵀ
    // give G = Σ_j 1/(λ_j − x) = −Σ q_i'/q_i and H = Σ_j 1/(λ_j − x)² = −Σ (q_i''/q_i −
    // (q_i'/q_i)²) by differentiating the pivot recurrence.
    let nf = n as f64;
    let mut x = lo;
    for _ in 0..40 {
        if hi - x <= (rel * hi.abs()).max(floor) {
            break;
        }
        let mut q = d[0] - x;
        let (mut dq, mut ddq) = (-1.0, 0.0);
        let mut ok = q > 0.0;
        let (mut g, mut h) = (0.0, 0.0);
        if ok {
            g = -dq / q;
            h = (dq / q) * (dq / q);
        }
        for (&di, &ei) in d[1..].iter().zip(e2) {
            if !ok {
                break;
            }
            let iq = 1.0 / q;
            let r = ei * iq;
            let t = dq * iq;
            let ddqn = r * (ddq - 2.0 * dq * t) * iq;
            let dqn = -1.0 + r * t;
            q = di - x - r;
            ok = q > 0.0;
            dq = dqn;
            ddq = ddqn;
            let iq = 1.0 / q;
            g -= dq * iq;
            h -= ddq * iq - (dq * iq) * (dq * iq);
        }
        if !ok || g.is_nan() || g <= 0.0 || !g.is_finite() || !h.is_finite() {
            // x is not strictly below the spectrum in floating point: keep the last bound.
            break;
        }
        let disc = ((nf - 1.0) * (nf * h - g * g)).max(0.0);
        let step = nf / (g + disc.sqrt());
        if step.is_nan() || step <= 0.0 {
            break;
        }
        // The iterate is a lower bound in exact arithmetic; shave a relative margin so
        // rounding cannot push it past λ_min.
        let nx = (x + step * (1.0 - 1e-10)).min(hi);
        if nx <= x {
            break;
        }
        x = nx;
        if step <= rel * x.abs() {
            break;
        }
    }
    x
}

/// Largest α ≤ cap with x + α dx ≥ 0 componentwise.
pub(crate) fn max_step_lp(x: &[f64], dx: &[f64], cap: f64) -> f64 {
    let mut a = cap;
    for (&xi, &di) in x.iter().zip(dx) {
        if di < 0.0 {
            a = a.min(-xi / di);
        }
    }
    a
}

/// ⟨A, B⟩ = Σ A_ij B_ij.
pub(crate) fn inner(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    let mut s = 0.0;
    for j in 0..a.ncols() {
        for (x, y) in a.col_as_slice(j).iter().zip(b.col_as_slice(j)) {
            s += x * y;
        }
    }
    s
}

/// ‖A‖²_F.
pub(crate) fn norm2(a: &Mat<f64>) -> f64 {
    inner(a, a)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A seeded generator of uniform numbers in [−0.5, 0.5) (a 64-bit LCG).
    fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        }
    }

    /// λ_min lower bound of a symmetric matrix through the step-length path: max_step with
    /// L = I and D = A gives −1/λ_min when λ_min < 0.
    fn lower_bound_of(a: &Mat<f64>) -> f64 {
        let n = a.nrows();
        let mut s = Scratch::new(n, 1);
        let id = Mat::<f64>::identity(n, n);
        let alpha = max_step(&id, a, &mut s, f64::INFINITY);
        if alpha.is_infinite() { 0.0 } else { -1.0 / alpha }
    }

    #[test]
    fn min_eigenvalue_bound_matches_a_full_solver() {
        let mut rnd = uniform(7);
        for n in [1, 2, 3, 7, 25, 40] {
            let g = Mat::<f64>::from_fn(n, n, |_, _| rnd());
            let a = Mat::<f64>::from_fn(n, n, |i, j| g[(i, j)] + g[(j, i)]);
            let exact = a.self_adjoint_eigenvalues(faer::Side::Lower).unwrap()[0];
            let lb = lower_bound_of(&a);
            if exact >= 0.0 {
                assert!(lb >= 0.0 || lb >= exact - 1e-9, "n {n}: {lb} vs {exact}");
            } else {
                assert!(
                    lb <= exact + 1e-12 && lb >= exact - 2e-6 * (1.0 + exact.abs()),
                    "n {n}: {lb} vs {exact}"
                );
            }
        }
    }

    /// Repeated smallest eigenvalues make Newton-type root finders converge only linearly;
    /// the Laguerre bound must stay a lower bound and reach 1e-6 anyway.
    #[test]
    fn min_eigenvalue_bound_is_safe_on_repeated_eigenvalues() {
        let mut rnd = uniform(11);
        for (n, mult) in [(6, 2), (25, 3), (25, 8), (40, 5)] {
            // A = Q diag(λ) Qᵀ with λ_min = −1 repeated `mult` times.
            let g = Mat::<f64>::from_fn(n, n, |_, _| rnd());
            let q = g.qr().compute_Q();
            let lam: Vec<f64> =
                (0..n).map(|i| if i < mult { -1.0 } else { 0.5 + 3.0 * rnd().abs() }).collect();
            let a = Mat::<f64>::from_fn(n, n, |i, j| {
                (0..n).map(|k| q[(i, k)] * lam[k] * q[(j, k)]).sum::<f64>()
            });
            let lb = lower_bound_of(&a);
            assert!((-1.0 - 1e-6..=-1.0 + 1e-10).contains(&lb), "n {n} mult {mult}: {lb}");
        }
    }

    /// A random X = GGᵀ + 0.1·I, a symmetric direction of size `amp`·n, and X's L⁻¹ (with the
    /// scratch it was computed in), for the step-length tests.
    fn step_case(
        rnd: &mut impl FnMut() -> f64,
        n: usize,
        amp: f64,
    ) -> (Mat<f64>, Mat<f64>, Mat<f64>, Scratch) {
        let g = Mat::<f64>::from_fn(n, n, |_, _| rnd());
        let x = Mat::<f64>::from_fn(n, n, |i, j| {
            (0..n).map(|k| g[(i, k)] * g[(j, k)]).sum::<f64>() + if i == j { 0.1 } else { 0.0 }
        });
        let h = Mat::<f64>::from_fn(n, n, |_, _| rnd());
        let a = amp * n as f64;
        let dx = Mat::<f64>::from_fn(n, n, |i, j| a * (h[(i, j)] + h[(j, i)]));
        let mut s = Scratch::new(n, 1);
        let mut l = Mat::<f64>::zeros(n, n);
        assert!(cholesky(&x, &mut l, &mut s));
        let mut linv = Mat::<f64>::zeros(n, n);
        lower_inverse(&l, &mut linv, &mut s);
        (x, dx, linv, s)
    }

    /// The shortcut of [`max_step_within`] returns the cap exactly when the step reaches it
    /// inside the cone, and otherwise the eigenvalue step: the same length as [`max_step`]
    /// within 1e-6 relative (its λ_min bound is within 1e-7), for caps below, near and above
    /// the step to the boundary.
    #[test]
    fn step_within_a_cap_is_the_eigenvalue_step_or_the_cap() {
        let mut rnd = uniform(11);
        for n in [1, 3, 17, 25] {
            for trial in 0..8 {
                let (x, dx, linv, mut s) = step_case(&mut rnd, n, 0.3 * (1 + trial) as f64);
                let exact = max_step(&linv, &dx, &mut s, f64::INFINITY);
                // A direction that never leaves the cone (exact = ∞) is capped wherever.
                let caps = if exact.is_finite() {
                    [0.0, 0.25 * exact, 0.999 * exact, 1.001 * exact, 4.0 * exact, 1e3]
                } else {
                    [0.0, 1e-3, 1.0, 10.0, 1e3, 1e300]
                };
                for cap in caps {
                    let within = max_step_within(&x, &linv, &dx, &mut s, cap);
                    let plain = max_step(&linv, &dx, &mut s, cap);
                    assert!(within <= cap, "n {n}: {within} above the cap {cap}");
                    let tol = 1e-6 * plain;
                    assert!(
                        within == plain || (within - plain).abs() <= tol,
                        "n {n} cap {cap}: {within} vs {plain}"
                    );
                    if cap < 0.999 * exact {
                        assert_eq!(within, cap, "a cap inside the cone is returned as it is");
                    }
                }
            }
        }
    }

    /// The coarse step is a lower bound on the exact step to the boundary of X + α dX ⪰ 0,
    /// at most cap/2^levels below it (the bisection's invariant: lo feasible, hi not).
    #[test]
    fn coarse_step_brackets_the_exact_step() {
        let mut rnd = uniform(5);
        for n in [1, 2, 5, 25, 35] {
            for trial in 0..6 {
                // Larger trials push dX towards the boundary within α < 1.
                let (x, dx, linv, mut s) = step_case(&mut rnd, n, 0.5 * (1 + trial) as f64);
                let exact = max_step(&linv, &dx, &mut s, 1.0);
                for levels in [1, 4, 8] {
                    let lo = max_step_coarse(&x, &dx, &mut s, 1.0, levels);
                    let width = 1.0 / f64::powi(2.0, levels as i32);
                    assert!(lo <= exact * (1.0 + 1e-9), "n {n}: {lo} above {exact}");
                    assert!(lo >= exact - width - 1e-9, "n {n} levels {levels}: {lo} vs {exact}");
                }
            }
        }
    }

    /// The column-at-a-time substitution that [`lower_inverse`] batches by four.
    fn lower_inverse_by_columns(l: &Mat<f64>) -> Mat<f64> {
        struct ByColumns<'a>(&'a Mat<f64>, &'a mut Mat<f64>);
        impl WithSimd for ByColumns<'_> {
            type Output = ();
            #[inline(always)]
            fn with_simd<S: Simd>(self, simd: S) {
                let Self(l, linv) = self;
                let n = l.nrows();
                for j in 0..n {
                    let col = linv.col_as_slice_mut(j);
                    col[j] = 1.0;
                    for k in j..n {
                        let lk = l.col_as_slice(k);
                        let y = col[k] / lk[k];
                        col[k] = y;
                        if y != 0.0 {
                            axpy(simd, &mut col[k + 1..n], -y, &lk[k + 1..n]);
                        }
                    }
                }
            }
        }
        let mut linv = Mat::zeros(l.nrows(), l.nrows());
        Arch::new().dispatch(ByColumns(l, &mut linv));
        linv
    }

    #[test]
    fn lower_inverse_is_the_column_substitution_bit_for_bit() {
        // Dense factors of positive definite matrices: no exact zeros, so no signed zeros.
        let mut rnd = uniform(29);
        for n in [1, 2, 3, 4, 5, 7, 8, 9, 16, 17, 25, 35, 41] {
            let g = Mat::<f64>::from_fn(n, n, |_, _| rnd());
            let x = Mat::<f64>::from_fn(n, n, |i, j| {
                (0..n).map(|k| g[(i, k)] * g[(j, k)]).sum::<f64>() + if i == j { 0.01 } else { 0.0 }
            });
            let mut s = Scratch::new(n, 1);
            let mut l = Mat::<f64>::zeros(n, n);
            assert!(cholesky(&x, &mut l, &mut s));
            let mut linv = Mat::<f64>::from_fn(n, n, |_, _| f64::NAN);
            lower_inverse(&l, &mut linv, &mut s);
            let reference = lower_inverse_by_columns(&l);
            let mut prod = Mat::<f64>::zeros(n, n);
            mul(prod.as_mut(), l.as_ref(), linv.as_ref());
            for j in 0..n {
                for i in 0..n {
                    assert_eq!(
                        linv[(i, j)].to_bits(),
                        reference[(i, j)].to_bits(),
                        "n {n} ({i}, {j})"
                    );
                    let id = if i == j { 1.0 } else { 0.0 };
                    assert!((prod[(i, j)] - id).abs() < 1e-8, "n {n}: L L⁻¹ ({i}, {j})");
                }
            }
        }
    }

    /// The Cholesky test agrees with the sign of λ_min.
    #[test]
    fn positive_definite_test_matches_the_spectrum() {
        let mut rnd = uniform(13);
        for n in [1, 3, 4, 9, 25, 35] {
            for shift in [-0.5, -0.05, 0.05, 0.5] {
                let g = Mat::<f64>::from_fn(n, n, |_, _| rnd());
                let a = Mat::<f64>::from_fn(n, n, |i, j| g[(i, j)] + g[(j, i)]);
                let lmin = a.self_adjoint_eigenvalues(faer::Side::Lower).unwrap()[0];
                // Shift the spectrum so that λ_min = shift.
                let b = Mat::<f64>::from_fn(n, n, |i, j| {
                    a[(i, j)] + if i == j { shift - lmin } else { 0.0 }
                });
                let mut s = Scratch::new(n, 1);
                let pd = pd_along(&b, &Mat::<f64>::zeros(n, n), 0.0, &mut s);
                assert_eq!(pd, shift > 0.0, "n {n}, λ_min {shift}");
            }
        }
    }
}
