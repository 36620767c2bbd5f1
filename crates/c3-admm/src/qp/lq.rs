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
/// The column patterns of A_k and B̄_k (mostly zeros for an LCS) are kept next to them:
/// whoever changes `a` or `bv` calls [`refresh_patterns`](Self::refresh_patterns).
#[derive(Debug, Clone)]
pub(crate) struct LqDynamics {
    pub(crate) a: Vec<Dm>,
    pub(crate) bv: Vec<Dm>,
    pub(crate) c: Vec<Vec<f64>>,
    a_pat: Vec<ColPattern>,
    bv_pat: Vec<ColPattern>,
}

impl LqDynamics {
    pub(crate) fn new(a: Vec<Dm>, bv: Vec<Dm>, c: Vec<Vec<f64>>) -> Self {
        let mut d = Self { a, bv, c, a_pat: Vec::new(), bv_pat: Vec::new() };
        d.refresh_patterns();
        d
    }

    /// Recomputes the column patterns after `a` or `bv` changed (in place once sized).
    pub(crate) fn refresh_patterns(&mut self) {
        let nk = self.a.len();
        self.a_pat.resize_with(nk, ColPattern::default);
        self.bv_pat.resize_with(nk, ColPattern::default);
        for k in 0..nk {
            self.a_pat[k].refill(&self.a[k]);
            self.bv_pat[k].refill(&self.bv[k]);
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
#[derive(Debug, Clone)]
pub(crate) struct RiccatiFactor {
    n: usize,
    m: usize,
    n_fixed: usize,
    /// P_k for k = 1..N at index k (index 0 unused).
    p: Vec<Dm>,
    /// Scratch for Ĥ_vx (m × n) at k ≥ 1.
    k: Vec<Dm>,
    /// Y_kᵀ (n × m) with Y_k = L_k⁻¹Ĥ_vx, k ≥ 1: the feedback is K_k = −L_k⁻ᵀY_k, never
    /// formed (the passes apply L_k⁻ᵀ to vectors instead, which saves a triangular solve
    /// with n right-hand sides per knot and factorization). Stored transposed so that the
    /// row-oriented solve for Y and the product YᵀY run over columns of length n.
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
    pa: Dm,
    pb: Dm,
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
        Self {
            n,
            m,
            n_fixed,
            p: vec![Dm::zeros(n, n); horizon + 1],
            k: vec![Dm::zeros(m, n); horizon],
            yt: vec![Dm::zeros(n, m); horizon],
            l: vec![Dm::zeros(m, m); horizon],
            huu0: Dm::zeros(m, m),
            hux0: Dm::zeros(m, n),
            l0_free: Dm::zeros(mf, mf),
            full_ok: false,
            free_ok: false,
            pa: Dm::zeros(n, n),
            pb: Dm::zeros(n, m),
            pvec: vec![vec![0.0; n]; horizon + 1],
            kff: vec![vec![0.0; m]; horizon],
            s: vec![0.0; n],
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

    #[inline(always)]
    fn factor_with<S: Simd>(
        &mut self,
        simd: S,
        dynamics: &LqDynamics,
        hess: &LqHessian,
    ) -> Result<(), NotConvex> {
        let nk = dynamics.horizon();
        self.p[nk].copy_from(&hess.hn);
        for k in (0..nk).rev() {
            let (a, bv) = (&dynamics.a[k], &dynamics.bv[k]);
            let (p_next, rest) = {
                let (lo, hi) = self.p.split_at_mut(k + 1);
                (&hi[0], &mut lo[k])
            };
            self.pa.fill_zero();
            simd::gemm_nn_pat(simd, &mut self.pa, p_next, a, &dynamics.a_pat[k]);
            self.pb.fill_zero();
            simd::gemm_nn_pat(simd, &mut self.pb, p_next, bv, &dynamics.bv_pat[k]);
            let (huu, hux) = if k == 0 {
                (&mut self.huu0, &mut self.hux0)
            } else {
                (&mut self.l[k], &mut self.k[k])
            };
            huu.copy_from(&hess.hvv[k]);
            simd::gemm_tn_sym_pat(simd, huu, 1.0, bv, Some(&dynamics.bv_pat[k]), &self.pb);
            huu.symmetrize();
            hux.copy_from(&hess.hvx[k]);
            simd::gemm_tn_pat(simd, hux, bv, &dynamics.bv_pat[k], &self.pa);
            if k == 0 {
                break;
            }
            // P_k = H_xx + AᵀPA − Ĥ_vxᵀ Ĥ_vv⁻¹ Ĥ_vx; compute it before K overwrites Ĥ_vx.
            rest.copy_from(&hess.hxx[k]);
            simd::gemm_tn_sym_pat(simd, rest, 1.0, a, Some(&dynamics.a_pat[k]), &self.pa);
            simd::cholesky_in_place(simd, &mut self.l[k]).map_err(|_| NotConvex { knot: k })?;
            // With Ĥ_vv = LLᵀ: Ĥ_vxᵀĤ_vv⁻¹Ĥ_vx = YᵀY with Y = L⁻¹Ĥ_vx, in the buffer that
            // holds Ĥ_vx.
            let yt = &mut self.yt[k];
            simd::forward_subst_rows(simd, &self.l[k], &self.k[k], yt);
            simd::sub_gram_rows(simd, rest, yt);
            rest.symmetrize();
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
        self.pvec[nk].copy_from_slice(&lin.hn);
        for k in (0..nk).rev() {
            let (a, bv) = (&dynamics.a[k], &dynamics.bv[k]);
            // s = P_{k+1} c_k + p_{k+1}
            self.s.copy_from_slice(&self.pvec[k + 1]);
            simd::gemv_n(simd, &mut self.s, 1.0, &self.p[k + 1], &dynamics.c[k]);
            self.hu.copy_from_slice(&lin.hv[k]);
            simd::gemv_t_pat(simd, &mut self.hu, 1.0, bv, Some(&dynamics.bv_pat[k]), &self.s);
            if k == 0 {
                break;
            }
            // g = L⁻¹ĥ_v: k_k = −L⁻ᵀg and Kᵀĥ_v = −Yᵀg.
            let g = &mut self.kff[k];
            g.copy_from_slice(&self.hu);
            simd::forward_subst(simd, &self.l[k], g);
            let pk = &mut self.pvec[k];
            pk.copy_from_slice(&lin.hx[k]);
            simd::gemv_t_pat(simd, pk, 1.0, a, Some(&dynamics.a_pat[k]), &self.s);
            simd::gemv_n(simd, pk, -1.0, &self.yt[k], g);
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
            simd::gemv_n(simd, xn, 1.0, &dynamics.a[k], xk);
            simd::gemv_n(simd, xn, 1.0, &dynamics.bv[k], &out.v[k * m..(k + 1) * m]);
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
