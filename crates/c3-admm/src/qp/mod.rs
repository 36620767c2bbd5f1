//! The QP step of C3: building the horizon QP from the problem and solving it.
//!
//! The QP of ADMM iteration i is
//!
//! ```text
//! min Σ_k (x_k−x^d_k)ᵀQ_k(x_k−x^d_k) + (u_k−ū_k)ᵀR_k(u_k−ū_k) + (ζ_k−t_k)ᵀ G⁽ⁱ⁾ (ζ_k−t_k)
//!     + (x_N−x^d_N)ᵀQ_N(x_N−x^d_N)
//! ```
//!
//! over the dynamics, with ζ_k = (x_k, λ_k, u_k) and, for C3+, ζ_k also holding the slack
//! η_k = E x_k + F λ_k + H u_k + c — substituted, so C3+ only augments the stage cost with
//! (Jζ + c − t_η)ᵀG_η(Jζ + c − t_η), J = [E F H]. G⁽ⁱ⁾ = ρ_s^i G⁰, so every Hessian is
//! `base + ρ_s^i · pen` with both parts fixed while the LCS is.

pub(crate) mod bounded;
pub(crate) mod kkt;
pub(crate) mod lq;
mod simd;

use lcs_model::{Dims, Lcs};

use crate::dense::{Dm, gemv_n, gemv_t};
use crate::problem::C3Problem;
use lq::{LqDynamics, LqHessian, LqLinear};

/// The fixed data of the horizon QP for one LCS (already scaled).
#[derive(Debug, Clone)]
pub(crate) struct QpModel {
    pub(crate) dims: Dims,
    pub(crate) with_eta: bool,
    pub(crate) dynamics: LqDynamics,
    /// 2·blkdiag(Q_k, 0, R_k) and 2·Q_N.
    pub(crate) base: LqHessian,
    /// 2·(G⁰ + JᵀG⁰_η J) per knot (terminal zero).
    pub(crate) pen: LqHessian,
    /// The diagonal of G⁰ over the consensus vector (length n_c).
    pub(crate) g_diag: Vec<f64>,
    /// J_k = [E_k F_k H_k] and c_k (C3+ only).
    pub(crate) j: Vec<Dm>,
    pub(crate) c: Vec<Vec<f64>>,
    /// 2·Q_k·x^d_k, k = 0..N.
    q_xd: Vec<Vec<f64>>,
    /// 2·R_k (for the input-change penalty).
    r2: Vec<Dm>,
    /// Scratch for the C3+ penalty Hessian over ζ (nz × nz; empty without η).
    hp: Dm,
}

impl QpModel {
    /// Builds the model from the problem's costs and targets with the (scaled) `lcs`
    /// (one per knot) and the G⁰ diagonal.
    pub(crate) fn new(problem: &C3Problem, lcs: &[Lcs], g_diag: &[f64], with_eta: bool) -> Self {
        let dims = problem.dims();
        let (n, nl, nu) = (dims.n_x, dims.n_lambda, dims.n_u);
        let m = nl + nu;
        let nz = dims.n_z();
        let horizon = problem.horizon();
        let costs = problem.costs();
        let dynamics = LqDynamics::new(
            vec![Dm::zeros(n, n); horizon],
            vec![Dm::zeros(n, m); horizon],
            vec![vec![0.0; n]; horizon],
        );
        let mut base = LqHessian::zeros(n, m, horizon);
        let mut pen = LqHessian::zeros(n, m, horizon);
        let mut r2 = Vec::with_capacity(horizon);
        for k in 0..horizon {
            // Stage Hessians over ζ = (x, λ, u): 2Q on x, 2R on u; 2G⁰ diagonal.
            let q = &costs.q[k];
            for j in 0..n {
                for i in 0..n {
                    *base.hxx[k].at_mut(i, j) = 2.0 * q[(i, j)];
                }
            }
            let r = &costs.r[k];
            let mut r2k = Dm::zeros(nu, nu);
            for j in 0..nu {
                for i in 0..nu {
                    *base.hvv[k].at_mut(nl + i, nl + j) = 2.0 * r[(i, j)];
                    *r2k.at_mut(i, j) = 2.0 * r[(i, j)];
                }
            }
            r2.push(r2k);
            if !with_eta {
                for i in 0..n {
                    *pen.hxx[k].at_mut(i, i) = 2.0 * g_diag[i];
                }
                for i in 0..m {
                    *pen.hvv[k].at_mut(i, i) = 2.0 * g_diag[n + i];
                }
            }
        }
        for j in 0..n {
            for i in 0..n {
                *base.hn.at_mut(i, j) = 2.0 * costs.q_n[(i, j)];
            }
        }
        let q_xd = target_terms(problem);
        let (js, cs) = if with_eta {
            (vec![Dm::zeros(nl, nz); horizon], vec![vec![0.0; nl]; horizon])
        } else {
            (Vec::new(), Vec::new())
        };
        let mut model = Self {
            dims,
            with_eta,
            dynamics,
            base,
            pen,
            g_diag: g_diag.to_vec(),
            j: js,
            c: cs,
            q_xd,
            r2,
            hp: if with_eta { Dm::zeros(nz, nz) } else { Dm::zeros(0, 0) },
        };
        model.set_lcs(lcs);
        model
    }

    /// Replaces the LCS-dependent data (dynamics; with C3+ also J, c and the penalty
    /// Hessian) in place. Knots sharing one LCS (`lcs.len() == 1`) copy knot 0's blocks.
    pub(crate) fn set_lcs(&mut self, lcs: &[Lcs]) {
        let Dims { n_x: n, n_lambda: nl, n_u: nu } = self.dims;
        let nz = self.dims.n_z();
        let horizon = self.dynamics.a.len();
        for k in 0..horizon {
            if k > 0 && lcs.len() == 1 {
                let (done, rest) = self.dynamics.a.split_at_mut(k);
                rest[0].copy_from(&done[0]);
                let (done, rest) = self.dynamics.bv.split_at_mut(k);
                rest[0].copy_from(&done[0]);
                let (done, rest) = self.dynamics.c.split_at_mut(k);
                rest[0].copy_from_slice(&done[0]);
                if self.with_eta {
                    let (done, rest) = self.j.split_at_mut(k);
                    rest[0].copy_from(&done[0]);
                    let (done, rest) = self.c.split_at_mut(k);
                    rest[0].copy_from_slice(&done[0]);
                    for blocks in [&mut self.pen.hxx, &mut self.pen.hvx, &mut self.pen.hvv] {
                        let (done, rest) = blocks.split_at_mut(k);
                        rest[0].copy_from(&done[0]);
                    }
                }
                continue;
            }
            let l = &lcs[k.min(lcs.len() - 1)];
            self.dynamics.a[k].assign_mat(l.a());
            let bv = &mut self.dynamics.bv[k];
            for i in 0..n {
                for j in 0..nl {
                    *bv.at_mut(i, j) = l.d()[(i, j)];
                }
                for j in 0..nu {
                    *bv.at_mut(i, nl + j) = l.b()[(i, j)];
                }
            }
            self.dynamics.c[k].copy_from_slice(l.dvec());
            if self.with_eta {
                let g = &self.g_diag;
                let jm = &mut self.j[k];
                for i in 0..nl {
                    for c in 0..n {
                        *jm.at_mut(i, c) = l.e()[(i, c)];
                    }
                    for c in 0..nl {
                        *jm.at_mut(i, n + c) = l.f()[(i, c)];
                    }
                    for c in 0..nu {
                        *jm.at_mut(i, n + nl + c) = l.h()[(i, c)];
                    }
                }
                // 2·(G⁰ + JᵀG⁰_η J) over ζ, then split into the blocks.
                let hp = &mut self.hp;
                hp.fill_zero();
                for i in 0..nz {
                    *hp.at_mut(i, i) = 2.0 * g[i];
                }
                for c2 in 0..nz {
                    for c1 in 0..nz {
                        let mut acc = 0.0;
                        for i in 0..nl {
                            acc += jm.at(i, c1) * (2.0 * g[nz + i] * jm.at(i, c2));
                        }
                        *hp.at_mut(c1, c2) += acc;
                    }
                }
                hp.symmetrize();
                self.pen.hxx[k].assign_block(hp, 0, 0);
                self.pen.hvx[k].assign_block(hp, n, 0);
                self.pen.hvv[k].assign_block(hp, n, n);
                self.c[k].copy_from_slice(l.c());
            }
        }
        self.dynamics.refresh_patterns();
    }

    /// Recomputes the target terms 2·Q_k·x^d_k after the problem's target changed.
    pub(crate) fn set_target(&mut self, problem: &C3Problem) {
        self.q_xd = target_terms(problem);
    }

    /// Fills the linear terms for penalty scale `rho` (G = ρ G⁰), consensus targets
    /// `targets[k] = δ_k − w_k` (length n_c) and optional reference inputs ū_k.
    pub(crate) fn fill_linear(
        &self,
        rho: f64,
        targets: &[Vec<f64>],
        u_ref: Option<&[Vec<f64>]>,
        lin: &mut LqLinear,
        scratch: &mut Vec<f64>,
    ) {
        let Dims { n_x: n, n_lambda: nl, n_u: _ } = self.dims;
        let nz = self.dims.n_z();
        scratch.resize(nz + nl, 0.0);
        for (k, t) in targets.iter().enumerate() {
            let (h, e) = scratch.split_at_mut(nz);
            for i in 0..nz {
                h[i] = -2.0 * rho * self.g_diag[i] * t[i];
            }
            for i in 0..n {
                h[i] -= self.q_xd[k][i];
            }
            if let Some(ur) = u_ref {
                gemv_n(&mut h[n + nl..], -1.0, &self.r2[k], &ur[k]);
            }
            if self.with_eta {
                // 2ρ Jᵀ G_η (c − t_η)
                for i in 0..nl {
                    e[i] = 2.0 * rho * self.g_diag[nz + i] * (self.c[k][i] - t[nz + i]);
                }
                gemv_t(h, 1.0, &self.j[k], &e[..nl]);
            }
            lin.hx[k].copy_from_slice(&h[..n]);
            lin.hv[k].copy_from_slice(&h[n..nz]);
        }
        for (o, q) in lin.hn.iter_mut().zip(&self.q_xd[targets.len()]) {
            *o = -q;
        }
    }

    /// η_k = J_k ζ_k + c_k (C3+ only).
    pub(crate) fn eta(&self, k: usize, zeta: &[f64], out: &mut [f64]) {
        out.copy_from_slice(&self.c[k]);
        gemv_n(out, 1.0, &self.j[k], &zeta[..self.dims.n_z()]);
    }
}

/// 2·Q_k·x^d_k for k = 0..N (Q_N at N).
fn target_terms(problem: &C3Problem) -> Vec<Vec<f64>> {
    let costs = problem.costs();
    let horizon = problem.horizon();
    let n = problem.dims().n_x;
    (0..=horizon)
        .map(|k| {
            let qk = if k < horizon { &costs.q[k] } else { &costs.q_n };
            let xd = &problem.x_desired()[k];
            (0..n).map(|i| (0..n).map(|j| 2.0 * qk[(i, j)] * xd[j]).sum()).collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::kkt::solve_dense_kkt;
    use super::lq::{LqDynamics, LqHessian, LqLinear, RiccatiFactor, Trajectory};
    use crate::dense::{Dm, gemm_nn};
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    fn rand_dm(rng: &mut StdRng, r: usize, c: usize, s: f64) -> Dm {
        let mut m = Dm::zeros(r, c);
        m.data.iter_mut().for_each(|x| *x = s * rng.random_range(-1.0..1.0));
        m
    }

    /// A random PSD (n+m)×(n+m) matrix MMᵀ (rank deficient when `rank < n+m`) plus ε I.
    fn rand_psd(rng: &mut StdRng, d: usize, rank: usize, eps: f64) -> Dm {
        let f = rand_dm(rng, d, rank, 1.0);
        let mut ft = Dm::zeros(rank, d);
        for i in 0..d {
            for j in 0..rank {
                *ft.at_mut(j, i) = f.at(i, j);
            }
        }
        let mut h = Dm::zeros(d, d);
        gemm_nn(&mut h, 1.0, &f, &ft);
        for i in 0..d {
            *h.at_mut(i, i) += eps;
        }
        h
    }

    #[test]
    fn riccati_matches_dense_kkt() {
        let mut rng = StdRng::seed_from_u64(11);
        for trial in 0..60 {
            let n = 2 + trial % 7;
            let m = 1 + (trial * 5) % 6;
            let horizon = 1 + (trial * 3) % 12;
            let n_fixed = if trial % 2 == 0 { 0 } else { 1 + trial % m.max(1) }.min(m);
            let (mut dyn_a, mut dyn_bv, mut dyn_c) = (vec![], vec![], vec![]);
            let mut hess = LqHessian::zeros(n, m, horizon);
            let mut lin = LqLinear::zeros(n, m, horizon);
            for k in 0..horizon {
                let mut a = rand_dm(&mut rng, n, n, 0.3);
                for i in 0..n {
                    *a.at_mut(i, i) += 1.0;
                }
                let mut bv = rand_dm(&mut rng, n, m, 0.5);
                if trial % 3 != 0 {
                    // LCS-like sparsity, so the pattern kernels take their sparse path.
                    for x in a.data.iter_mut().chain(bv.data.iter_mut()) {
                        if rng.random_range(0.0..1.0) < 0.7 {
                            *x = 0.0;
                        }
                    }
                    for i in 0..n {
                        *a.at_mut(i, i) = 1.0;
                    }
                }
                dyn_a.push(a);
                dyn_bv.push(bv);
                dyn_c.push((0..n).map(|_| rng.random_range(-1.0..1.0)).collect());
                // Stage Hessian with cross terms; PSD in x, definite in v.
                let h = rand_psd(&mut rng, n + m, (n + m) / 2 + 1, 0.0);
                let mut h = h;
                for i in n..n + m {
                    *h.at_mut(i, i) += 0.5;
                }
                hess.hxx[k] = Dm::block_of(&h, 0, 0, n, n);
                hess.hvx[k] = Dm::block_of(&h, n, 0, m, n);
                hess.hvv[k] = Dm::block_of(&h, n, n, m, m);
                lin.hx[k] = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
                lin.hv[k] = (0..m).map(|_| rng.random_range(-1.0..1.0)).collect();
            }
            hess.hn = rand_psd(&mut rng, n, n, 0.1);
            let dynamics = LqDynamics::new(dyn_a, dyn_bv, dyn_c);
            lin.hn = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let x0: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let fixed: Vec<f64> = (0..n_fixed).map(|_| rng.random_range(-1.0..1.0)).collect();
            let v0 = (n_fixed > 0).then_some(fixed.as_slice());

            let mut f = RiccatiFactor::new(n, m, horizon, n_fixed);
            f.factor(&dynamics, &hess).unwrap();
            let mut ric = Trajectory::zeros(n, m, horizon);
            f.solve(&dynamics, &lin, &x0, v0, &mut ric).unwrap();
            let mut kkt = Trajectory::zeros(n, m, horizon);
            assert!(solve_dense_kkt(&dynamics, &hess, &lin, &x0, v0, &mut kkt));
            let scale = kkt.x.iter().chain(&kkt.v).fold(1.0f64, |a, b| a.max(b.abs()));
            for (a, b) in ric.x.iter().chain(&ric.v).zip(kkt.x.iter().chain(&kkt.v)) {
                assert!(
                    (a - b).abs() <= 1e-9 * scale,
                    "trial {trial} (n={n}, m={m}, N={horizon}): {a} vs {b}"
                );
            }
            // Re-solving with new linear terms reuses the factorization.
            for hv in &mut lin.hv {
                hv.iter_mut().for_each(|x| *x = rng.random_range(-1.0..1.0));
            }
            f.solve(&dynamics, &lin, &x0, v0, &mut ric).unwrap();
            assert!(solve_dense_kkt(&dynamics, &hess, &lin, &x0, v0, &mut kkt));
            let scale = kkt.x.iter().chain(&kkt.v).fold(1.0f64, |a, b| a.max(b.abs()));
            for (a, b) in ric.x.iter().chain(&ric.v).zip(kkt.x.iter().chain(&kkt.v)) {
                assert!((a - b).abs() <= 1e-9 * scale, "trial {trial} re-solve: {a} vs {b}");
            }
        }
    }

    #[test]
    fn singular_reduced_hessian_is_reported() {
        let (n, m, horizon) = (2, 1, 3);
        let mut a = Dm::zeros(n, n);
        *a.at_mut(0, 0) = 1.0;
        *a.at_mut(1, 1) = 1.0;
        // v has no cost and no effect: Ĥ_vv = 0.
        let dynamics = LqDynamics::new(
            vec![a; horizon],
            vec![Dm::zeros(n, m); horizon],
            vec![vec![0.0; n]; horizon],
        );
        let hess = LqHessian::zeros(n, m, horizon);
        let mut f = RiccatiFactor::new(n, m, horizon, 0);
        assert!(f.factor(&dynamics, &hess).is_err());
    }
}
