//! Small dense kernels on faer matrices with preallocated scratch (no allocation per call).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{
    LltRegularization, cholesky_in_place, cholesky_in_place_scratch,
};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par};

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
    for j in 0..n {
        for i in (j + 1)..n {
            let v = 0.5 * (m[(i, j)] + m[(j, i)]);
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
}

/// Lower Cholesky factor of `src` into `l` (upper part zeroed). False if not positive
/// definite.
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
        for i in 0..j {
            l[(i, j)] = 0.0;
        }
    }
    ok && (0..n).all(|i| l[(i, i)].is_finite() && l[(i, i)] > 0.0)
}

pub(crate) fn cholesky_flat(a: &mut [f64], m: usize) -> Option<usize> {
    let mut skipped = 0;
    for j in 0..m {
        let (left, right) = a.split_at_mut(j * m);
        let colj = &mut right[..m];
        let orig = colj[j];
        if !orig.is_finite() {
            return None;
        }
        // Four earlier columns per pass: column j is loaded and stored once per four
        // updates, which matters once the Schur complement has a few hundred rows
        // (RLT-tightened relaxations) and the factorization dominates the solve.
        let mut k = 0;
        while k + 4 <= j {
            let (c0, c1, c2, c3) = (
                &left[k * m + j..(k + 1) * m],
                &left[(k + 1) * m + j..(k + 2) * m],
                &left[(k + 2) * m + j..(k + 3) * m],
                &left[(k + 3) * m + j..(k + 4) * m],
            );
            let (l0, l1, l2, l3) = (c0[0], c1[0], c2[0], c3[0]);
            let cj = &mut colj[j..m];
            let len = cj.len();
            let (c0, c1, c2, c3) = (&c0[..len], &c1[..len], &c2[..len], &c3[..len]);
            for i in 0..len {
                cj[i] -= l0 * c0[i] + l1 * c1[i] + l2 * c2[i] + l3 * c3[i];
            }
            k += 4;
        }
        for k in k..j {
            let colk = &left[k * m..(k + 1) * m];
            let ljk = colk[j];
            if ljk != 0.0 {
                for i in j..m {
                    colj[i] -= ljk * colk[i];
                }
            }
        }
        let d = colj[j];
        if !d.is_finite() {
            return None;
        }
        if d <= 1e-14 * orig.abs() || d <= f64::MIN_POSITIVE {
            skipped += 1;
            colj[j] = 1e32;
            for v in &mut colj[j + 1..m] {
                *v = 0.0;
            }
        } else {
            let l = d.sqrt();
            colj[j] = l;
            let inv = 1.0 / l;
            for v in &mut colj[j + 1..m] {
                *v *= inv;
            }
        }
    }
    Some(skipped)
}

/// Solves (L Lᵀ) x = b in place for the lower factor of [`cholesky_flat`].
pub(crate) fn chol_solve_flat(l: &[f64], m: usize, b: &mut [f64]) {
    for j in 0..m {
        let col = &l[j * m..(j + 1) * m];
        let v = b[j] / col[j];
        b[j] = v;
        for i in (j + 1)..m {
            b[i] -= col[i] * v;
        }
    }
    for j in (0..m).rev() {
        let col = &l[j * m..(j + 1) * m];
        let mut v = b[j];
        for i in (j + 1)..m {
            v -= col[i] * b[i];
        }
        b[j] = v / col[j];
    }
}

/// linv = L⁻¹ for a lower-triangular L (forward substitution on the identity, n³/6 flops,
/// down contiguous columns).
pub(crate) fn lower_inverse(l: &Mat<f64>, linv: &mut Mat<f64>) {
    let n = l.nrows();
    linv.fill(0.0);
    for j in 0..n {
        let col = linv.col_as_slice_mut(j);
        col[j] = 1.0;
        for k in j..n {
            let lk = l.col_as_slice(k);
            let y = col[k] / lk[k];
            col[k] = y;
            if y != 0.0 {
                for (c, &lv) in col[k + 1..n].iter_mut().zip(&lk[k + 1..n]) {
                    *c -= y * lv;
                }
            }
        }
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
    for k in 0..n.saturating_sub(2) {
        let m = n - k - 1;
        let off = k + 1;
        // x = A[k+1.., k]; v = x − α e₁ normalized, α = −sign(x₀)‖x‖.
        let x = &a[k * n + off..k * n + n];
        let mut nx = 0.0;
        for (vi, &xi) in v[..m].iter_mut().zip(x) {
            *vi = xi;
            nx += xi * xi;
        }
        let nx = nx.sqrt();
        d[k] = a[k * n + k];
        if nx == 0.0 {
            e[k] = 0.0;
            continue;
        }
        let alpha = if v[0] > 0.0 { -nx } else { nx };
        e[k] = alpha;
        v[0] -= alpha;
        let nv = v[..m].iter().map(|x| x * x).sum::<f64>().sqrt();
        if nv == 0.0 {
            continue;
        }
        let inv = 1.0 / nv;
        for x in &mut v[..m] {
            *x *= inv;
        }
        let (v, p) = (&v[..m], &mut p[..m]);
        // p = A_sub v.
        p.fill(0.0);
        for (j, &vj) in v.iter().enumerate() {
            let col = &a[(off + j) * n + off..(off + j) * n + off + m];
            for i in 0..m {
                p[i] += col[i] * vj;
            }
        }
        // w = p − (vᵀp) v (kept in p); A_sub ← A_sub − 2(v wᵀ + w vᵀ).
        let kk: f64 = v.iter().zip(p.iter()).map(|(a, b)| a * b).sum();
        for (pi, &vi) in p.iter_mut().zip(v) {
            *pi -= kk * vi;
        }
        for j in 0..m {
            let (vj, pj) = (2.0 * v[j], 2.0 * p[j]);
            let col = &mut a[(off + j) * n + off..(off + j) * n + off + m];
            for i in 0..m {
                col[i] -= v[i] * pj + p[i] * vj;
            }
        }
    }
    if n >= 2 {
        d[n - 2] = a[(n - 2) * n + n - 2];
        e[n - 2] = a[(n - 2) * n + n - 1];
    }
    d[n - 1] = a[(n - 1) * n + n - 1];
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
        let mut seed = 7u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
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
        let mut seed = 11u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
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

    /// The four-column update must give the factor of a full-rank matrix (L Lᵀ = A) and
    /// freeze exactly the dependent rows of a rank-deficient one.
    #[test]
    fn schur_cholesky_factors_and_freezes_dependent_rows() {
        let mut seed = 3u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        for m in [3usize, 7, 30, 211] {
            for rank in [m, m / 2 + 1] {
                let g: Vec<f64> = (0..m * rank).map(|_| rnd()).collect();
                let w: Vec<f64> = (0..m).map(|i| 1.0 + i as f64).collect();
                let mut a = vec![0.0; m * m];
                for j in 0..m {
                    for i in 0..m {
                        let v: f64 = (0..rank).map(|k| g[k * m + i] * g[k * m + j]).sum();
                        a[j * m + i] = v * (w[i] * w[j]).sqrt();
                    }
                }
                let orig = a.clone();
                let frozen = cholesky_flat(&mut a, m).expect("finite");
                if rank == m {
                    assert_eq!(frozen, 0, "m {m}");
                    let mut err: f64 = 0.0;
                    for j in 0..m {
                        for i in j..m {
                            let v: f64 = (0..=j).map(|k| a[k * m + i] * a[k * m + j]).sum();
                            err = err.max((v - orig[j * m + i]).abs());
                        }
                    }
                    assert!(err <= 1e-10 * m as f64 * m as f64, "m {m}: {err:e}");
                } else {
                    // Dependent rows are frozen, and a right-hand side in the range of A is
                    // still solved: A x = b to working accuracy.
                    assert!(frozen + 1 >= m - rank && frozen <= m - rank, "m {m}: {frozen}");
                    let c: Vec<f64> = (0..m).map(|_| rnd()).collect();
                    let b: Vec<f64> =
                        (0..m).map(|i| (0..m).map(|j| orig[j * m + i] * c[j]).sum()).collect();
                    let mut x = b.clone();
                    chol_solve_flat(&a, m, &mut x);
                    let bn = b.iter().map(|v| v * v).sum::<f64>().sqrt();
                    let rn = (0..m)
                        .map(|i| {
                            let ax: f64 = (0..m).map(|j| orig[j * m + i] * x[j]).sum();
                            (ax - b[i]).powi(2)
                        })
                        .sum::<f64>()
                        .sqrt();
                    assert!(rn <= 1e-6 * bn, "m {m}: residual {rn:e} of {bn:e}");
                }
            }
        }
    }
}
