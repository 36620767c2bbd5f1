//! The QP step as an LQ problem, solved by a Riccati recursion with affine terms.
//!
//! With only the dynamics as equalities, the C3 QP is
//!
//! ```text
//! min Σ_{k<N} ½ z_kᵀ H_k z_k + h_kᵀ z_k + ½ x_Nᵀ H_N x_N + h_Nᵀ x_N
//! s.t. x₀ fixed, x_{k+1} = A_k x_k + B̄_k v_k + c_k,
//! ```
//!
//! with z_k = (x_k, v_k) and the stage "control" v_k = (λ_k, u_k), B̄_k = [D_k B_k]. The
//! penalty G couples x and v, so the stage cost has a cross term H_vx. Dynamic programming
//! with V_k(x) = ½ xᵀP_k x + p_kᵀx gives, for k = N−1..1,
//!
//! ```text
//! Ĥ_vv = H_vv + B̄ᵀP B̄,  Ĥ_vx = H_vx + B̄ᵀP A,  K = −Ĥ_vv⁻¹Ĥ_vx,
//! P_k = H_xx + AᵀPA + Ĥ_vxᵀK,
//! s = P c + p,  ĥ_v = h_v + B̄ᵀs,  k_k = −Ĥ_vv⁻¹ĥ_v,  p_k = h_x + Aᵀs + Kᵀĥ_v,
//! ```
//!
//! (P, p at k + 1). The first line depends only on the Hessians and dynamics (the
//! *factorization*, [`RiccatiFactor::factor`]); the second only adds O(n² + nm) per knot
//! once the factorization exists ([`RiccatiFactor::solve`]). Knot 0 is solved directly
//! because x₀ is known, which also lets λ₀ be fixed without changing the factorization.

use pulp::{Arch, Simd, WithSimd};

use super::simd;
use crate::dense::{ColPattern, Dm};

/// Dynamics `x_{k+1} = A_k x_k + B̄_k v_k + c_k` for k = 0..N−1.
///
/// The column patterns of A_k and B̄_k (mostly zeros for an LCS) and the stacked transpose
/// `[B̄_k A_k]ᵀ` that the factorization multiplies by are kept next to them: whoever changes
/// `a` or `bv` calls [`refresh_patterns`](Self::refresh_patterns).
#[derive(Debug, Clone)]
pub(crate) struct LqDynamics {
    pub(crate) a: Vec<Dm>,
    pub(crate) bv: Vec<Dm>,
    pub(crate) c: Vec<Vec<f64>>,
    a_pat: Vec<ColPattern>,
    bv_pat: Vec<ColPattern>,
    /// `M_kᵀ` for M_k = [B̄_k A_k] (n × (m + n)), column-major with the padded column
    /// stride [`padded`]`(m + n)`, zeros in the padding rows: column l is row l of M_k.
    mt: Vec<Vec<f64>>,
}

/// `len` rounded up to a whole number of 4-lane vectors: the stride of the factorization's
/// buffers, so that their column updates have no scalar tails (the padding stays zero).
pub(crate) fn padded(len: usize) -> usize {
    len.div_ceil(4) * 4
}

impl LqDynamics {
    pub(crate) fn new(a: Vec<Dm>, bv: Vec<Dm>, c: Vec<Vec<f64>>) -> Self {
        let mut d = Self { a, bv, c, a_pat: Vec::new(), bv_pat: Vec::new(), mt: Vec::new() };
        d.refresh_patterns();
        d
    }

    /// Recomputes the column patterns and `M_kᵀ` after `a` or `bv` changed (in place once
    /// sized).
    pub(crate) fn refresh_patterns(&mut self) {
        let nk = self.a.len();
        self.a_pat.resize_with(nk, ColPattern::default);
        self.bv_pat.resize_with(nk, ColPattern::default);
        self.mt.resize_with(nk, Vec::new);
        for k in 0..nk {
            let (a, bv) = (&self.a[k], &self.bv[k]);
            self.a_pat[k].refill(a);
            self.bv_pat[k].refill(bv);
            let (n, m) = (a.rows, bv.cols);
            let ts = padded(n + m);
            let mt = &mut self.mt[k];
            if mt.len() != ts * n {
                mt.clear();
                mt.resize(ts * n, 0.0);
            }
            // Column j of M is row j of Mᵀ: scattered over the columns of `mt`.
            for j in 0..m + n {
                let src = if j < m { bv.col(j) } else { a.col(j - m) };
                for (col, &v) in mt.chunks_exact_mut(ts).zip(src) {
                    col[j] = v;
                }
            }
        }
    }

    pub(crate) fn horizon(&self) -> usize {
        self.a.len()
    }
    pub(crate) fn n(&self) -> usize {
        self.a[0].rows
    }
    pub(crate) fn m(&self) -> usize {
        self.bv[0].cols
    }
}

/// Stage Hessians split into blocks, k = 0..N−1, plus the terminal `H_N`.
#[derive(Debug, Clone)]
pub(crate) struct LqHessian {
    pub(crate) hxx: Vec<Dm>,
    pub(crate) hvx: Vec<Dm>,
    pub(crate) hvv: Vec<Dm>,
    pub(crate) hn: Dm,
}

impl LqHessian {
    pub(crate) fn zeros(n: usize, m: usize, horizon: usize) -> Self {
        Self {
            hxx: vec![Dm::zeros(n, n); horizon],
            hvx: vec![Dm::zeros(m, n); horizon],
            hvv: vec![Dm::zeros(m, m); horizon],
            hn: Dm::zeros(n, n),
        }
    }

    /// `self ← base + ρ pen` without allocating.
    pub(crate) fn assign_combination(&mut self, base: &LqHessian, rho: f64, pen: &LqHessian) {
        for k in 0..self.hxx.len() {
            self.hxx[k].copy_from(&base.hxx[k]);
            self.hxx[k].add_scaled(rho, &pen.hxx[k]);
            self.hvx[k].copy_from(&base.hvx[k]);
            self.hvx[k].add_scaled(rho, &pen.hvx[k]);
            self.hvv[k].copy_from(&base.hvv[k]);
            self.hvv[k].add_scaled(rho, &pen.hvv[k]);
        }
        self.hn.copy_from(&base.hn);
        self.hn.add_scaled(rho, &pen.hn);
    }
}

/// Linear cost terms `h_k = (h_x, h_v)` and `h_N`.
#[derive(Debug, Clone)]
pub(crate) struct LqLinear {
    pub(crate) hx: Vec<Vec<f64>>,
    pub(crate) hv: Vec<Vec<f64>>,
    pub(crate) hn: Vec<f64>,
}

impl LqLinear {
    pub(crate) fn zeros(n: usize, m: usize, horizon: usize) -> Self {
        Self { hx: vec![vec![0.0; n]; horizon], hv: vec![vec![0.0; m]; horizon], hn: vec![0.0; n] }
    }
}

/// A solution of the LQ problem: states x_0..x_N (flat, `(N+1)·n`) and v_0..v_{N−1}
/// (flat, `N·m`).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Trajectory {
    pub(crate) n: usize,
    pub(crate) m: usize,
    pub(crate) x: Vec<f64>,
    pub(crate) v: Vec<f64>,
}

impl Trajectory {
    pub(crate) fn zeros(n: usize, m: usize, horizon: usize) -> Self {
        Self { n, m, x: vec![0.0; (horizon + 1) * n], v: vec![0.0; horizon * m] }
    }
    pub(crate) fn x(&self, k: usize) -> &[f64] {
        &self.x[k * self.n..(k + 1) * self.n]
    }
    pub(crate) fn v(&self, k: usize) -> &[f64] {
        &self.v[k * self.m..(k + 1) * self.m]
    }
}

/// Why a factorization failed: the reduced Hessian Ĥ_vv at `knot` is not positive
/// definite (the QP is not strictly convex in the forces and inputs there).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct NotConvex {
    pub(crate) knot: usize,
}

/// The Hessian-dependent part of the Riccati recursion, with its scratch space.
///
/// Per knot k ≥ 1 the factorization forms the (m + n)-square matrix over (v, x)
///
/// ```text
/// S = [H_vv H_vx; H_xv H_xx] + Mᵀ P M,   M = [B̄ A],
/// ```
///
/// whose blocks are Ĥ_vv, Ĥ_vx and H_xx + AᵀPA, and runs m steps of a Cholesky
/// factorization on it: the first m columns become L (Ĥ_vv = LLᵀ) over Yᵀ (Y = L⁻¹Ĥ_vx),
/// and the trailing block becomes H_xx + AᵀPA − YᵀY = P_k. One column-major buffer with a
/// stride padded to whole vectors holds it, so every update is a tail-free SIMD axpy.
#[derive(Debug, Clone)]
pub(crate) struct RiccatiFactor {
    n: usize,
    m: usize,
    n_fixed: usize,
    /// P_k for k = 1..N at index k (index 0 unused), `padded(n)` rows of which the
    /// padding is zero.
    p: Vec<Dm>,
    /// Y_kᵀ (n × m) with Y_k = L_k⁻¹Ĥ_vx, k ≥ 1: the feedback is K_k = −L_k⁻ᵀY_k, never
    /// formed (the passes apply L_k⁻ᵀ to vectors instead).
    yt: Vec<Dm>,
    /// Cholesky factors of Ĥ_vv at k ≥ 1 (index 0: the full Ĥ_vv at knot 0).
    l: Vec<Dm>,
    /// Ĥ_vv and Ĥ_vx at knot 0.
    huu0: Dm,
    hux0: Dm,
    /// Cholesky factor of the free block of Ĥ_vv at knot 0 when the first `n_fixed`
    /// entries of v₀ are fixed.
    l0_free: Dm,
    full_ok: bool,
    free_ok: bool,
    /// S of the current knot: (m + n) columns of stride `padded(m + n)`, lower triangle.
    kkt: Vec<f64>,
    /// W = P_{k+1} M: (m + n) columns of stride `padded(n)`.
    w: Vec<f64>,
    /// Mᵀs = (B̄ᵀs, Aᵀs) of the linear pass (length `padded(m + n)`).
    ms: Vec<f64>,
    // Linear-pass scratch.
    pvec: Vec<Vec<f64>>,
    /// g_k = L_k⁻¹ĥ_v (the feedforward is k_k = −L_k⁻ᵀg_k).
    kff: Vec<Vec<f64>>,
    s: Vec<f64>,
    hu: Vec<f64>,
    rhs_free: Vec<f64>,
}

impl RiccatiFactor {
    /// Allocates the factorization for `n` states, `m` stage controls, horizon N, with the
    /// first `n_fixed` entries of v₀ possibly fixed (0 ≤ n_fixed ≤ m).
    pub(crate) fn new(n: usize, m: usize, horizon: usize, n_fixed: usize) -> Self {
        let mf = m - n_fixed;
        let t = n + m;
        Self {
            n,
            m,
            n_fixed,
            p: vec![Dm::zeros(padded(n), n); horizon + 1],
            yt: vec![Dm::zeros(n, m); horizon],
            l: vec![Dm::zeros(m, m); horizon],
            huu0: Dm::zeros(m, m),
            hux0: Dm::zeros(m, n),
            l0_free: Dm::zeros(mf, mf),
            full_ok: false,
            free_ok: false,
            kkt: vec![0.0; padded(t) * t],
            w: vec![0.0; padded(n) * t],
            ms: vec![0.0; padded(t)],
            pvec: vec![vec![0.0; n]; horizon + 1],
            kff: vec![vec![0.0; m]; horizon],
            s: vec![0.0; padded(n)],
            hu: vec![0.0; m],
            rhs_free: vec![0.0; mf],
        }
    }

    /// Backward pass over the Hessians. Does not allocate.
    ///
    /// Fails when some Ĥ_vv at k ≥ 1 is not positive definite. At knot 0 both the full
    /// Ĥ_vv and its free block (v₀ with its first `n_fixed` entries fixed) are factored;
    /// whether the one a solve needs is definite is checked by [`solve`](Self::solve).
    pub(crate) fn factor(
        &mut self,
        dynamics: &LqDynamics,
        hess: &LqHessian,
    ) -> Result<(), NotConvex> {
        Arch::new().dispatch(FactorJob { f: self, dynamics, hess })
    }

    /// `p ← P` (n × n) into the padded rows of `p`.
    fn load_padded(p: &mut Dm, from: &Dm) {
        let (n, np) = (from.rows, p.rows);
        for c in 0..n {
            p.data[c * np..c * np + n].copy_from_slice(from.col(c));
        }
    }

    /// `kkt ← [H_vv H_vx; H_xv H_xx] + Mᵀ P M` (lower triangle; entries above it within
    /// the same 4-row block hold partial sums that are never read).
    #[inline(always)]
    fn form_kkt<S: Simd>(&mut self, simd: S, dynamics: &LqDynamics, hess: &LqHessian, k: usize) {
        let (n, m) = (self.n, self.m);
        let t = n + m;
        let (ts, np) = (padded(t), padded(n));
        let (a, bv) = (&dynamics.a[k], &dynamics.bv[k]);
        // Knot 0 only needs Ĥ_vv and Ĥ_vx: the v columns.
        let cols = if k == 0 { m } else { t };
        // W = P M, column j of M being column j of B̄ (j < m) or of A (mostly zeros).
        for j in 0..cols {
            let (mj, idx) = if j < m {
                (bv.col(j), dynamics.bv_pat[k].nonzero_rows(j))
            } else {
                (a.col(j - m), dynamics.a_pat[k].nonzero_rows(j - m))
            };
            let wj = &mut self.w[j * np..(j + 1) * np];
            simd::sparse_combination(simd, wj, mj, idx, &self.p[k + 1].data, np);
        }
        let (hvv, hvx, hxx) = (&hess.hvv[k], &hess.hvx[k], &hess.hxx[k]);
        for (j, col) in self.kkt.chunks_exact_mut(ts).take(m).enumerate() {
            col[..m].copy_from_slice(hvv.col(j));
        }
        // H_xv = H_vxᵀ below Ĥ_vv, one column of H_vx at a time.
        for c in 0..n {
            let row = m + c;
            assert!(row < ts);
            for (col, &h) in self.kkt.chunks_exact_mut(ts).zip(hvx.col(c)) {
                col[row] = h;
            }
        }
        for c in 0..cols - m {
            let col = &mut self.kkt[(m + c) * ts..(m + c) * ts + t];
            col[..m].copy_from_slice(hvx.col(c));
            col[m..].copy_from_slice(hxx.col(c));
        }
        // S[:, j] += Mᵀ W[:, j] from the vector block holding the diagonal down.
        let mt = &dynamics.mt[k];
        for j in 0..cols {
            let j0 = j & !3;
            simd::multi_axpy(
                simd,
                &mut self.kkt[j * ts + j0..(j + 1) * ts],
                &self.w[j * np..j * np + n],
                &mt[j0..],
                ts,
            );
        }
    }

    /// m steps of a (left-looking) Cholesky factorization of `kkt`: column j loses
    /// Σ_{i < min(j, m)} L_ji L_{:,i}, and the first m columns are then scaled by their
    /// pivots (same pivot test as [`simd::cholesky_in_place`] on Ĥ_vv). Returns the failing
    /// column.
    #[inline(always)]
    fn partial_cholesky<S: Simd>(&mut self, simd: S) -> Result<(), usize> {
        let (n, m) = (self.n, self.m);
        let t = n + m;
        let ts = padded(t);
        let kkt = &mut self.kkt;
        let scale =
            (0..m).map(|i| kkt[i * ts + i].abs()).fold(0.0f64, f64::max).max(f64::MIN_POSITIVE);
        let tol = 1e-13 * scale;
        for j in 0..t {
            let nc = j.min(m);
            let j0 = j & !3;
            let (left, right) = kkt.split_at_mut(j * ts);
            let colj = &mut right[..ts];
            simd::sub_col_products(simd, &mut colj[j0..], &left[j0..], ts, nc, j - j0);
            if j >= m {
                continue;
            }
            let d = colj[j];
            if d.is_nan() || d <= tol {
                return Err(j);
            }
            let d = d.sqrt();
            colj[j0..t].iter_mut().for_each(|v| *v /= d);
            colj[j] = d;
            // Zero above the diagonal: later block-aligned updates read from there.
            colj[..j].iter_mut().for_each(|v| *v = 0.0);
        }
        Ok(())
    }

    #[inline(always)]
    fn factor_with<S: Simd>(
        &mut self,
        simd: S,
        dynamics: &LqDynamics,
        hess: &LqHessian,
    ) -> Result<(), NotConvex> {
        let nk = dynamics.horizon();
        let (n, m) = (self.n, self.m);
        let ts = padded(n + m);
        Self::load_padded(&mut self.p[nk], &hess.hn);
        for k in (0..nk).rev() {
            self.form_kkt(simd, dynamics, hess, k);
            if k == 0 {
                // Ĥ_vv (both triangles) and Ĥ_vx = S[v, x], stored as S[x, v].
                for j in 0..m {
                    for i in j..m {
                        let v = self.kkt[j * ts + i];
                        *self.huu0.at_mut(i, j) = v;
                        *self.huu0.at_mut(j, i) = v;
                    }
                    for c in 0..n {
                        *self.hux0.at_mut(j, c) = self.kkt[j * ts + m + c];
                    }
                }
                break;
            }
            self.partial_cholesky(simd).map_err(|_| NotConvex { knot: k })?;
            let (l, yt, p) = (&mut self.l[k], &mut self.yt[k], &mut self.p[k]);
            for j in 0..m {
                let col = &self.kkt[j * ts..j * ts + m + n];
                l.data[j * m..(j + 1) * m].copy_from_slice(&col[..m]);
                yt.data[j * n..(j + 1) * n].copy_from_slice(&col[m..]);
            }
            // P_k from the lower triangle of the trailing block, mirrored.
            let np = padded(n);
            for c in 0..n {
                let col = &self.kkt[(m + c) * ts + m + c..(m + c) * ts + m + n];
                p.data[c * np + c..c * np + n].copy_from_slice(col);
                for (r, &v) in col.iter().enumerate().skip(1) {
                    p.data[(c + r) * np + c] = v;
                }
            }
        }
        self.l[0].copy_from(&self.huu0);
        self.full_ok = simd::cholesky_in_place(simd, &mut self.l[0]).is_ok();
        if self.n_fixed > 0 {
            let f = self.n_fixed;
            let mf = self.m - f;
            for j in 0..mf {
                for i in 0..mf {
                    *self.l0_free.at_mut(i, j) = self.huu0.at(f + i, f + j);
                }
            }
            self.free_ok = simd::cholesky_in_place(simd, &mut self.l0_free).is_ok();
        } else {
            self.free_ok = self.full_ok;
        }
        Ok(())
    }

    /// Linear pass and forward rollout for the linear terms `lin`, initial state `x0` and,
    /// optionally, fixed first `n_fixed` entries `v0_fixed` of v₀. Does not allocate.
    /// Fails when the knot-0 block it needs is not positive definite.
    pub(crate) fn solve(
        &mut self,
        dynamics: &LqDynamics,
        lin: &LqLinear,
        x0: &[f64],
        v0_fixed: Option<&[f64]>,
        out: &mut Trajectory,
    ) -> Result<(), NotConvex> {
        Arch::new().dispatch(SolveJob { f: self, dynamics, lin, x0, v0_fixed, out })
    }

    #[inline(always)]
    fn solve_with<S: Simd>(
        &mut self,
        simd: S,
        dynamics: &LqDynamics,
        lin: &LqLinear,
        x0: &[f64],
        v0_fixed: Option<&[f64]>,
        out: &mut Trajectory,
    ) -> Result<(), NotConvex> {
        let needed = if v0_fixed.is_some() { self.free_ok } else { self.full_ok };
        if !needed {
            return Err(NotConvex { knot: 0 });
        }
        let nk = dynamics.horizon();
        let (n, m) = (self.n, self.m);
        let (np, ts) = (padded(n), padded(n + m));
        self.pvec[nk].copy_from_slice(&lin.hn);
        for k in (0..nk).rev() {
            // s = P_{k+1} c_k + p_{k+1}, then Mᵀs = (B̄ᵀs, Aᵀs) in one pass over Mᵀ.
            self.s[..n].copy_from_slice(&self.pvec[k + 1]);
            simd::multi_axpy(simd, &mut self.s, &dynamics.c[k], &self.p[k + 1].data, np);
            self.ms.iter_mut().for_each(|v| *v = 0.0);
            simd::multi_axpy(simd, &mut self.ms, &self.s[..n], &dynamics.mt[k], ts);
            for ((h, &l), &r) in self.hu.iter_mut().zip(&lin.hv[k]).zip(&self.ms[..m]) {
                *h = l + r;
            }
            if k == 0 {
                break;
            }
            // g = L⁻¹ĥ_v: k_k = −L⁻ᵀg and Kᵀĥ_v = −Yᵀg.
            let g = &mut self.kff[k];
            g.copy_from_slice(&self.hu);
            simd::forward_subst(simd, &self.l[k], g);
            let pk = &mut self.pvec[k];
            for ((p, &h), &r) in pk.iter_mut().zip(&lin.hx[k]).zip(&self.ms[m..m + n]) {
                *p = h + r;
            }
            simd::multi_sub(simd, pk, g, &self.yt[k].data, n);
        }
        // Knot 0: ĥ_v0 = h_v + B̄ᵀs + Ĥ_vx x₀, then minimise ½vᵀĤ_vv v + ĥ_v0ᵀv.
        simd::gemv_n(simd, &mut self.hu, 1.0, &self.hux0, x0);
        out.x[..n].copy_from_slice(x0);
        {
            let v0 = &mut out.v[..m];
            match v0_fixed {
                None => {
                    v0.copy_from_slice(&self.hu);
                    simd::forward_subst(simd, &self.l[0], v0);
                    simd::backward_subst(simd, &self.l[0], v0);
                    v0.iter_mut().for_each(|x| *x = -*x);
                }
                Some(fixed) => {
                    let f = self.n_fixed;
                    v0[..f].copy_from_slice(fixed);
                    for i in 0..(m - f) {
                        let mut r = self.hu[f + i];
                        for j in 0..f {
                            r += self.huu0.at(f + i, j) * fixed[j];
                        }
                        self.rhs_free[i] = -r;
                    }
                    simd::forward_subst(simd, &self.l0_free, &mut self.rhs_free);
                    simd::backward_subst(simd, &self.l0_free, &mut self.rhs_free);
                    v0[f..].copy_from_slice(&self.rhs_free);
                }
            }
        }
        for k in 0..nk {
            let (xk, rest) = out.x.split_at_mut((k + 1) * n);
            let xk = &xk[k * n..];
            if k > 0 {
                // v_k = k_k + K_k x_k = −L⁻ᵀ(g_k + Y_k x_k).
                let vk = &mut out.v[k * m..(k + 1) * m];
                vk.copy_from_slice(&self.kff[k]);
                simd::gemv_t_pat(simd, vk, 1.0, &self.yt[k], None, xk);
                simd::backward_subst(simd, &self.l[k], vk);
                vk.iter_mut().for_each(|x| *x = -*x);
            }
            let xn = &mut rest[..n];
            xn.copy_from_slice(&dynamics.c[k]);
            simd::multi_axpy(simd, xn, xk, &dynamics.a[k].data, n);
            simd::multi_axpy(simd, xn, &out.v[k * m..(k + 1) * m], &dynamics.bv[k].data, n);
        }
        Ok(())
    }
}

/// [`RiccatiFactor::factor`] under one run-time SIMD dispatch.
struct FactorJob<'a> {
    f: &'a mut RiccatiFactor,
    dynamics: &'a LqDynamics,
    hess: &'a LqHessian,
}

impl WithSimd for FactorJob<'_> {
    type Output = Result<(), NotConvex>;
    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> Self::Output {
        self.f.factor_with(simd, self.dynamics, self.hess)
    }
}

/// [`RiccatiFactor::solve`] under one run-time SIMD dispatch.
struct SolveJob<'a> {
    f: &'a mut RiccatiFactor,
    dynamics: &'a LqDynamics,
    lin: &'a LqLinear,
    x0: &'a [f64],
    v0_fixed: Option<&'a [f64]>,
    out: &'a mut Trajectory,
}

impl WithSimd for SolveJob<'_> {
    type Output = Result<(), NotConvex>;
    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> Self::Output {
        self.f.solve_with(simd, self.dynamics, self.lin, self.x0, self.v0_fixed, self.out)
    }
}

#[cfg(test)]
mod tests {
    use pulp::{Arch, Simd, WithSimd};
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    use super::{LqDynamics, LqHessian, RiccatiFactor};
    use crate::dense::{self, ColPattern, Dm};

    /// A random matrix with LCS-like zeros (about `density` of the entries nonzero).
    fn sparse(rng: &mut StdRng, r: usize, c: usize, density: f64) -> Dm {
        let mut m = Dm::zeros(r, c);
        for v in &mut m.data {
            if rng.random::<f64>() < density {
                *v = rng.random_range(-1.0..1.0);
            }
        }
        m
    }

    /// A random symmetric positive definite d × d matrix.
    fn spd(rng: &mut StdRng, d: usize) -> Dm {
        let f = sparse(rng, d, d, 0.7);
        let mut h = Dm::zeros(d, d);
        dense::gemm_tn(&mut h, 1.0, &f, &f);
        (0..d).for_each(|i| *h.at_mut(i, i) += 0.5);
        h
    }

    /// The blockwise recursion of the module docs on the scalar kernels of `dense.rs`:
    /// per knot k ≥ 1 (P_k, L_k, Y_kᵀ), and knot 0's Ĥ_vv, Ĥ_vx.
    #[allow(clippy::type_complexity)]
    fn reference(d: &LqDynamics, h: &LqHessian) -> (Vec<(Dm, Dm, Dm)>, Dm, Dm) {
        let (n, m, nk) = (d.n(), d.m(), d.horizon());
        let mut p = h.hn.clone();
        let mut knots = Vec::new();
        for k in (0..nk).rev() {
            let (mut pa, mut pb) = (Dm::zeros(n, n), Dm::zeros(n, m));
            dense::gemm_nn_pat(&mut pa, 1.0, &p, &d.a[k], &d.a_pat[k]);
            dense::gemm_nn_pat(&mut pb, 1.0, &p, &d.bv[k], &d.bv_pat[k]);
            let (mut huu, mut hux) = (h.hvv[k].clone(), h.hvx[k].clone());
            dense::gemm_tn_sym_pat(&mut huu, 1.0, &d.bv[k], &d.bv_pat[k], &pb);
            dense::gemm_tn_pat(&mut hux, 1.0, &d.bv[k], &d.bv_pat[k], &pa);
            if k == 0 {
                knots.reverse();
                return (knots, huu, hux);
            }
            let mut next = h.hxx[k].clone();
            dense::gemm_tn_sym_pat(&mut next, 1.0, &d.a[k], &d.a_pat[k], &pa);
            let mut l = huu;
            dense::cholesky_in_place(&mut l).unwrap();
            let mut y = hux;
            for c in 0..n {
                dense::forward_subst(&l, &mut y.data[c * m..(c + 1) * m]);
            }
            dense::gemm_tn_sym(&mut next, -1.0, &y, &y);
            let mut yt = Dm::zeros(n, m);
            for i in 0..m {
                for c in 0..n {
                    *yt.at_mut(c, i) = y.at(i, c);
                }
            }
            p = next.clone();
            knots.push((next, l, yt));
        }
        unreachable!("the loop returns at knot 0")
    }

    fn close(a: &Dm, b: &Dm) -> bool {
        let scale = b.data.iter().fold(1.0f64, |s, v| s.max(v.abs()));
        a.data.iter().zip(&b.data).all(|(x, y)| (x - y).abs() <= 1e-11 * scale)
    }

    /// The fused factorization (one partially factored (m + n)-square matrix per knot, on
    /// padded strides) against the blockwise recursion, at the pivoting size and at sizes
    /// that are not whole vectors, under run-time dispatch and on scalar code.
    struct Check(u64);

    impl WithSimd for Check {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: Simd>(self, simd: S) {
            let mut rng = StdRng::seed_from_u64(self.0);
            for (n, m, nk) in [(10, 14, 10), (3, 2, 4), (5, 7, 3), (1, 1, 2), (6, 1, 5)] {
                let mut cross = Vec::new();
                let (mut hxx, mut hvx, mut hvv) = (Vec::new(), Vec::new(), Vec::new());
                for _ in 0..nk {
                    // A stage Hessian over (x, v), split into its blocks.
                    let full = spd(&mut rng, n + m);
                    hxx.push(Dm::block_of(&full, 0, 0, n, n));
                    hvx.push(Dm::block_of(&full, n, 0, m, n));
                    hvv.push(Dm::block_of(&full, n, n, m, m));
                    cross.push(full);
                }
                let hess = LqHessian { hxx, hvx, hvv, hn: spd(&mut rng, n) };
                let dynamics = LqDynamics::new(
                    (0..nk).map(|_| sparse(&mut rng, n, n, 0.3)).collect(),
                    (0..nk).map(|_| sparse(&mut rng, n, m, 0.5)).collect(),
                    vec![vec![0.0; n]; nk],
                );
                let mut f = RiccatiFactor::new(n, m, nk, 0);
                f.factor_with(simd, &dynamics, &hess).unwrap();
                let (knots, huu0, hux0) = reference(&dynamics, &hess);
                assert!(close(&f.huu0, &huu0) && close(&f.hux0, &hux0));
                for (k, (p, l, yt)) in knots.iter().enumerate().map(|(i, t)| (i + 1, t)) {
                    let pk = Dm::block_of(&f.p[k], 0, 0, n, n);
                    assert!(close(&pk, p), "P_{k} (n = {n}, m = {m})");
                    assert!((0..n).all(|c| f.p[k].col(c)[n..].iter().all(|v| *v == 0.0)));
                    assert!(close(&f.l[k], l), "L_{k} (n = {n}, m = {m})");
                    assert!(close(&f.yt[k], yt), "Y_{k}ᵀ (n = {n}, m = {m})");
                }
            }
        }
    }

    #[test]
    fn fused_factorization_matches_blockwise_recursion() {
        Arch::new().dispatch(Check(3));
        Check(4).with_simd(pulp::Scalar::new());
    }

    /// `refresh_patterns` rebuilds `M_kᵀ` (with zero padding) and the patterns after A changed.
    #[test]
    fn stacked_transpose_follows_the_dynamics() {
        let mut rng = StdRng::seed_from_u64(5);
        let (n, m) = (3, 2);
        let mut d = LqDynamics::new(
            vec![sparse(&mut rng, n, n, 0.5)],
            vec![sparse(&mut rng, n, m, 0.5)],
            vec![vec![0.0; n]],
        );
        d.a[0] = sparse(&mut rng, n, n, 0.9);
        d.refresh_patterns();
        let ts = super::padded(n + m);
        for l in 0..n {
            for j in 0..m {
                assert_eq!(d.mt[0][l * ts + j], d.bv[0].at(l, j));
            }
            for j in 0..n {
                assert_eq!(d.mt[0][l * ts + m + j], d.a[0].at(l, j));
            }
            assert!(d.mt[0][l * ts + n + m..(l + 1) * ts].iter().all(|v| *v == 0.0));
        }
        let mut p = ColPattern::default();
        p.refill(&d.a[0]);
        assert_eq!(p.nonzero_rows(0), d.a_pat[0].nonzero_rows(0));
    }
}
