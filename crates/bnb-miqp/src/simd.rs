//! Run-time AVX2/FMA dispatch (pulp) for the few dense loops of the node QPs that are long
//! enough to profit: the slack update `s ← −d + Σ_W μ_p K_{w_p,:}` over all m rows. A plain
//! x86-64 build only assumes SSE2. The helpers are `#[inline(always)]` so that they are
//! compiled inside the dispatched function with its target features.

use pulp::{Arch, Simd, WithSimd};

/// `s ← −d`, then `s += μ_p · K[w_p, :]` for every nonzero μ_p (K row-major m × m).
pub(crate) fn slacks(s: &mut [f64], d: &[f64], k: &[f64], w: &[usize], mu: &[f64]) {
    Arch::new().dispatch(Slacks { s, d, k, w, mu });
}

struct Slacks<'a> {
    s: &'a mut [f64],
    d: &'a [f64],
    k: &'a [f64],
    w: &'a [usize],
    mu: &'a [f64],
}

impl WithSimd for Slacks<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) {
        let m = self.s.len();
        for (s, &d) in self.s.iter_mut().zip(self.d) {
            *s = -d;
        }
        for (&j, &mu) in self.w.iter().zip(self.mu) {
            if mu != 0.0 {
                axpy(simd, self.s, mu, &self.k[j * m..(j + 1) * m]);
            }
        }
    }
}

/// dst ← dst + alpha·x over dst's length.
#[inline(always)]
fn axpy<S: Simd>(simd: S, dst: &mut [f64], alpha: f64, x: &[f64]) {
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

/// `x ← L⁻ᵀ x` for the unit lower triangle `L` of order `x.len()`, row-major with row
/// stride `cap` (row i's off-diagonal part at `l[i·cap .. i·cap + i]`).
pub(crate) fn unit_back_solve(l: &[f64], cap: usize, x: &mut [f64]) {
    Arch::new().dispatch(BackSolve { l, cap, x });
}

struct BackSolve<'a> {
    l: &'a [f64],
    cap: usize,
    x: &'a mut [f64],
}

impl WithSimd for BackSolve<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) {
        let x = self.x;
        for i in (0..x.len()).rev() {
            let xi = x[i];
            if xi != 0.0 {
                let li = &self.l[i * self.cap..i * self.cap + i];
                axpy(simd, &mut x[..i], -xi, li);
            }
        }
    }
}

/// Forward solve with the unit lower triangle `L` (layout as in [`unit_back_solve`]) for
/// rows `from..rhs.len()`: `out[i] = rhs[i] − Σ_{c<i} L_ic out[c]`, with `out[..from]`
/// already solved.
pub(crate) fn unit_forward(l: &[f64], cap: usize, from: usize, rhs: &[f64], out: &mut [f64]) {
    Arch::new().dispatch(Forward { l, cap, from, rhs, out });
}

struct Forward<'a> {
    l: &'a [f64],
    cap: usize,
    from: usize,
    rhs: &'a [f64],
    out: &'a mut [f64],
}

impl WithSimd for Forward<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) {
        for i in self.from..self.rhs.len() {
            let li = &self.l[i * self.cap..i * self.cap + i];
            self.out[i] = self.rhs[i] - dot(simd, li, &self.out[..i]);
        }
    }
}

/// Σᵢ x[i]·y[i] over x's length.
#[inline(always)]
fn dot<S: Simd>(simd: S, x: &[f64], y: &[f64]) -> f64 {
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
