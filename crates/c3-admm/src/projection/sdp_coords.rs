//! Complementarity coordinates: the projection rewritten in v = (λ, w_B), the forces and the
//! slacks of a basis B of the rows of [E H], with the rest of (x, u) minimized out.
//!
//! **Why.** Only λ and w = Ey + Fλ + c (y = (x, u), [E H] written A below) meet a
//! constraint; on pivoting A has rank 6 of 10 (the two tangential rows of a contact are ±
//! each other, a force-only row has A_i = 0), so of the 24 variables of δ only 16 are
//! constrained. Write y = A_B⁺(w_B − F_Bλ − c_B) + N r with N an orthonormal basis of
//! ker A_B: the map δ ↔ (v, r) is affine and invertible, and r appears only in the
//! objective, where it is convex (U ≻ 0). Both steps leave the order-1 relaxation unchanged:
//! - the Shor relaxation is invariant under invertible affine changes of variables (a
//!   product of affine forms lifts to the same linear functional of the transformed moment
//!   matrix);
//! - minimizing a strictly convex quadratic in r out of ⟨Q, X⟩ gives ⟨S, X_vv⟩ with S the
//!   Schur complement: Q − diag(S, 0) = BᵀQ_rrB ⪰ 0 (B = [Q_rr⁻¹Q_rv I]), so ⟨Q, X⟩ ≥
//!   ⟨S, X_vv⟩ for every feasible X, with equality exactly when BX = 0, i.e. when the r rows
//!   of X are the image of its v rows. The optimal moment matrix of the full relaxation is
//!   therefore T X_v Tᵀ with T the affine map v ↦ δ*(v); its rank, λ₂/λ₁ and top
//!   eigenvector are read off without forming it ([`Coordinates::lifted_spectrum`]).
//!
//! So the SDP over [1, v] (side 17 instead of 25 for Proposition 1 on pivoting, 27 instead of
//! 35 for Proposition 2) has the same optimal value and, lifted, the same moment matrix,
//! and every row λᵢ ≥ 0 and w_{Bₖ} ≥ 0 becomes a unit entry of it (no dense dictionary
//! vector in the interior-point method's Schur complement). The rows outside B are affine
//! in v: wᵢ = Kᵢ(w_B − F_Bλ − c_B) + Fᵢλ + cᵢ with Aᵢ = KᵢA_B.
//!
//! A row is in B when its part outside the span of the earlier basis rows has relative norm
//! above [`INDEPENDENT`], and dependent when it is below [`DEPENDENT`] (then the identity
//! Aᵢ = KᵢA_B holds to rounding, checked); a row in between would make the reduction either
//! inexact or ill-conditioned, so [`Coordinates::new`] declines and the projection keeps the
//! original variables.

use faer::linalg::solvers::Solve;
use faer::{Mat, Side};
use lcs_model::Dims;

use super::ProjectionSetup;
use super::bound::MomentSpectrum;

/// Relative residual above which a row of [E H] joins the basis B.
pub(crate) const INDEPENDENT: f64 = 1e-6;
/// Relative residual below which a row of [E H] is a combination of the basis rows.
pub(crate) const DEPENDENT: f64 = 1e-12;
/// Coefficients of the forms wᵢ(v) below this fraction of the row's largest one are rounding
/// residue of exact zeros (e.g. the λ part of a tangential row's mirror) and are dropped.
const CLEAN: f64 = 1e-14;

/// The complementarity coordinates of one knot ([`super::ProjectionSetup`]), fixed for its
/// (E, F, H, c, U); only the objective's linear part and the lift depend on the target z.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Coordinates {
    dims: Dims,
    /// The rows of A = [E H] in B, increasing.
    basis: Vec<usize>,
    /// wᵢ(v) = constant + coeffs·v for every row i (length n_v = n_λ + |B|).
    w_forms: Vec<(f64, Vec<f64>)>,
    /// δ(v, r) = d0 + D_v v + D_r r, over (x, λ, u).
    d0: Vec<f64>,
    dv: Mat<f64>,
    /// P = I − D_r(D_rᵀUD_r)⁻¹D_rᵀU: δ*(v) = z + P(D_v v + d0 − z) minimizes over r.
    p: Mat<f64>,
    /// P D_v, the linear part of δ*(v).
    tv: Mat<f64>,
    /// W = UP (symmetric): f̃(v) = (D_v v + e)ᵀW(D_v v + e) with e = d0 − z.
    w: Mat<f64>,
    /// D_vᵀ W D_v and D_vᵀ W.
    s: Mat<f64>,
    dvt_w: Mat<f64>,
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|a| a * a).sum::<f64>().sqrt()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl Coordinates {
    /// The coordinates of `setup`, or `None` when a row of [E H] is neither clearly
    /// independent of the earlier ones nor a combination of them to rounding, or U is not
    /// positive definite on ker A_B (the projection then stays in the original variables).
    pub(crate) fn new(setup: &ProjectionSetup) -> Option<Self> {
        let dims = setup.dims;
        let Dims { n_x, n_lambda: nl, n_u } = dims;
        let np = n_x + n_u;
        let nz = dims.n_z();
        let row = |i: usize| -> Vec<f64> {
            (0..np).map(|j| if j < n_x { setup.e[(i, j)] } else { setup.h[(i, j - n_x)] }).collect()
        };
        // Pivoted Gram–Schmidt (twice, for orthogonality) over the rows in order.
        let mut basis = Vec::new();
        let mut q: Vec<Vec<f64>> = Vec::new();
        for i in 0..nl {
            let a = row(i);
            let n0 = norm(&a);
            if n0 == 0.0 {
                continue;
            }
            let mut r = a.clone();
            for _ in 0..2 {
                for qk in &q {
                    let d = dot(qk, &r);
                    r.iter_mut().zip(qk).for_each(|(x, y)| *x -= d * y);
                }
            }
            let rel = norm(&r) / n0;
            if rel > INDEPENDENT {
                let n1 = norm(&r);
                q.push(r.iter().map(|x| x / n1).collect());
                basis.push(i);
            } else if rel > DEPENDENT {
                return None;
            }
        }
        let rho = basis.len();
        let nv = nl + rho;
        // A_B⁺ = A_Bᵀ(A_BA_Bᵀ)⁻¹ and K = A A_B⁺ (Aᵢ = KᵢA_B for every row).
        let ab = Mat::from_fn(rho, np, |k, j| row(basis[k])[j]);
        let gram = &ab * ab.transpose();
        let ab_pinv = if rho == 0 {
            Mat::zeros(np, 0)
        } else {
            let llt = gram.llt(Side::Lower).ok()?;
            ab.transpose() * llt.solve(Mat::<f64>::identity(rho, rho))
        };
        let a_full = Mat::from_fn(nl, np, |i, j| row(i)[j]);
        let mut k = &a_full * &ab_pinv;
        for (kk, &i) in basis.iter().enumerate() {
            for c in 0..rho {
                k[(i, c)] = if c == kk { 1.0 } else { 0.0 };
            }
        }
        let resid = &a_full - &k * &ab;
        for i in 0..nl {
            let a = row(i);
            let scale = norm(&a).max(f64::MIN_POSITIVE);
            let r: Vec<f64> = (0..np).map(|j| resid[(i, j)]).collect();
            if norm(&r) > 1e3 * DEPENDENT * scale {
                return None;
            }
        }
        // ker A_B: the right singular vectors past the rank.
        let nr = np - rho;
        let null = if nr == 0 {
            Mat::zeros(np, 0)
        } else if rho == 0 {
            Mat::<f64>::identity(np, np)
        } else {
            let svd = ab.svd().ok()?;
            let v = svd.V();
            Mat::from_fn(np, nr, |i, j| v[(i, rho + j)])
        };
        // Positions of y = (x, u) inside δ = (x, λ, u).
        let at = |j: usize| if j < n_x { j } else { j + nl };
        let mut dv = Mat::<f64>::zeros(nz, nv);
        let mut d0 = vec![0.0; nz];
        let mut dr = Mat::<f64>::zeros(nz, nr);
        for j in 0..np {
            for kk in 0..rho {
                let a = ab_pinv[(j, kk)];
                let bi = basis[kk];
                dv[(at(j), nl + kk)] = a;
                d0[at(j)] -= a * setup.c[bi];
                for l in 0..nl {
                    dv[(at(j), l)] -= a * setup.f[(bi, l)];
                }
            }
            for c in 0..nr {
                dr[(at(j), c)] = null[(j, c)];
            }
        }
        for l in 0..nl {
            dv[(n_x + l, l)] = 1.0;
        }
        let u = Mat::from_fn(nz, nz, |i, j| 0.5 * (setup.u[(i, j)] + setup.u[(j, i)]));
        let mut p = Mat::<f64>::identity(nz, nz);
        if nr > 0 {
            let qrr = dr.transpose() * &u * &dr;
            let llt = qrr.llt(Side::Lower).ok()?;
            let sol = llt.solve(dr.transpose() * &u);
            p -= &dr * sol;
        }
        let up = &u * &p;
        let w = Mat::from_fn(nz, nz, |i, j| 0.5 * (up[(i, j)] + up[(j, i)]));
        let dvt_w = dv.transpose() * &w;
        let s0 = &dvt_w * &dv;
        let s = Mat::from_fn(nv, nv, |i, j| 0.5 * (s0[(i, j)] + s0[(j, i)]));
        let tv = &p * &dv;
        let w_forms = (0..nl)
            .map(|i| {
                if let Some(kk) = basis.iter().position(|&b| b == i) {
                    let mut a = vec![0.0; nv];
                    a[nl + kk] = 1.0;
                    return (0.0, a);
                }
                let mut a = vec![0.0; nv];
                let mut c0 = setup.c[i];
                for l in 0..nl {
                    a[l] = setup.f[(i, l)];
                }
                for (kk, &bi) in basis.iter().enumerate() {
                    let kik = k[(i, kk)];
                    a[nl + kk] += kik;
                    c0 -= kik * setup.c[bi];
                    for l in 0..nl {
                        a[l] -= kik * setup.f[(bi, l)];
                    }
                }
                let amax = a.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
                a.iter_mut().filter(|x| x.abs() <= CLEAN * amax).for_each(|x| *x = 0.0);
                (c0, a)
            })
            .collect();
        Some(Self { dims, basis, w_forms, d0, dv, p, tv, w, s, dvt_w })
    }

    /// Number of coordinates n_v = n_λ + |B|.
    pub(crate) fn n_v(&self) -> usize {
        self.dims.n_lambda + self.basis.len()
    }

    /// The rows of [E H] in B.
    pub(crate) fn basis(&self) -> &[usize] {
        &self.basis
    }

    /// wᵢ(v) = constant + coeffs·v.
    pub(crate) fn w_form(&self, i: usize) -> (f64, &[f64]) {
        let (c, a) = &self.w_forms[i];
        (*c, a)
    }

    /// The reduced objective f̃(v) = min_r (δ − z)ᵀU(δ − z) = vᵀSv + 2gᵀv + c₀: returns
    /// (S, g, c₀) for the target z (over (x, λ, u)).
    pub(crate) fn objective(&self, z: &[f64]) -> (&Mat<f64>, Vec<f64>, f64) {
        let nz = self.dims.n_z();
        let e: Vec<f64> = (0..nz).map(|j| self.d0[j] - z[j]).collect();
        let g = (0..self.n_v())
            .map(|i| (0..nz).map(|j| self.dvt_w[(i, j)] * e[j]).sum::<f64>())
            .collect();
        let mut c0 = 0.0;
        for j in 0..nz {
            let we: f64 = (0..nz).map(|l| self.w[(j, l)] * e[l]).sum();
            c0 += e[j] * we;
        }
        (&self.s, g, c0)
    }

    /// δ*(v) = z + P(D_v v + d0 − z): the point of the original variables that v stands for.
    pub(crate) fn delta(&self, v: &[f64], z: &[f64]) -> Vec<f64> {
        let nz = self.dims.n_z();
        let mut out: Vec<f64> = z[..nz].to_vec();
        for (j, o) in out.iter_mut().enumerate() {
            let mut t: f64 = (0..nz).map(|l| self.p[(j, l)] * (self.d0[l] - z[l])).sum();
            t += (0..self.n_v()).map(|c| self.tv[(j, c)] * v[c]).sum::<f64>();
            *o += t;
        }
        out
    }

    /// The moment block over [1, s, δ] (s the first `offset` variables, carried as they are)
    /// from the one over [1, s, v]: T X Tᵀ with T the affine map (1, s, v) ↦ (1, s, δ*(v)).
    /// The projection only needs its spectrum ([`Coordinates::lifted_spectrum`]); the tests
    /// check both against each other.
    #[cfg(test)]
    pub(crate) fn lift(&self, x: &Mat<f64>, z: &[f64], offset: usize) -> Mat<f64> {
        let t = self.lift_map(z, offset);
        let tx = &t * x;
        let full = &tx * t.transpose();
        let n = full.nrows();
        Mat::from_fn(n, n, |i, j| 0.5 * (full[(i, j)] + full[(j, i)]))
    }

    /// `moment_spectrum` of the lifted block T X Tᵀ without forming it: with
    /// TᵀT = LLᵀ, T = QLᵀ for Q with orthonormal columns, so T X Tᵀ = Q (LᵀXL) Qᵀ has the
    /// eigenvalues of LᵀXL (side 1 + offset + n_v) and zeros, and its top eigenvector is
    /// Q u = T L⁻ᵀ u for the top eigenvector u of LᵀXL.
    pub(crate) fn lifted_spectrum(
        &self,
        x: &Mat<f64>,
        z: &[f64],
        offset: usize,
        rank_tol: f64,
    ) -> Option<MomentSpectrum> {
        let t = self.lift_map(z, offset);
        let (nf, nr) = (t.nrows(), t.ncols());
        if x.nrows() != nr
            || x.ncols() != nr
            || !(0..nr).all(|j| (0..nr).all(|i| x[(i, j)].is_finite()))
        {
            return None;
        }
        let llt = (t.transpose() * &t).llt(Side::Lower).ok()?;
        let l = llt.L().to_owned();
        let m0 = l.transpose() * x * &l;
        let m = Mat::from_fn(nr, nr, |i, j| 0.5 * (m0[(i, j)] + m0[(j, i)]));
        let e = m.self_adjoint_eigen(Side::Lower).ok()?;
        let s = e.S();
        let l1 = s[nr - 1];
        let rank = if l1 > 0.0 { (0..nr).filter(|&k| s[k] > rank_tol * l1).count() } else { 0 };
        let second = if nr >= 2 { s[nr - 2].max(0.0) } else { 0.0 };
        let ratio = if nf >= 2 && l1 > 0.0 { second / l1 } else { 0.0 };
        let x00 = x[(0, 0)].max(f64::MIN_POSITIVE);
        let first_moments: Vec<f64> =
            (1..nf).map(|i| (0..nr).map(|k| t[(i, k)] * x[(k, 0)]).sum::<f64>() / x00).collect();
        // w = L⁻ᵀu, v = T w (unit norm: Q is orthonormal).
        let mut w = Mat::from_fn(nr, 1, |i, _| e.U()[(i, nr - 1)]);
        l.transpose().solve_upper_triangular_in_place(&mut w);
        let v = &t * &w;
        let v0 = v[(0, 0)];
        let top_vector = (v0.abs() > 1e-12).then(|| (1..nf).map(|i| v[(i, 0)] / v0).collect());
        Some(MomentSpectrum { rank, ratio, first_moments, top_vector })
    }

    /// T: (1, s, v) ↦ (1, s, δ*(v)), of size (1 + offset + n_z) × (1 + offset + n_v).
    fn lift_map(&self, z: &[f64], offset: usize) -> Mat<f64> {
        let nz = self.dims.n_z();
        let nv = self.n_v();
        let t0 = self.delta(&vec![0.0; nv], z);
        Mat::from_fn(1 + offset + nz, 1 + offset + nv, |i, j| {
            if i <= offset {
                f64::from(u8::from(i == j))
            } else if j == 0 {
                t0[i - 1 - offset]
            } else if j <= offset {
                0.0
            } else {
                self.tv[(i - 1 - offset, j - 1 - offset)]
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::projection::sdp::bound;

    /// A setup with dependent rows of [E H]: row 1 = −row 0, row 2 = 0, row 3 = 2·row 0 +
    /// row 4, as on pivoting's contacts.
    fn dependent_setup() -> ProjectionSetup {
        let dims = Dims { n_x: 4, n_lambda: 5, n_u: 2 };
        let mut e = Mat::from_fn(5, 4, |i, j| ((i * 7 + j * 3) % 5) as f64 * 0.3 - 0.5);
        let mut h = Mat::from_fn(5, 2, |i, j| ((i + 2 * j) % 3) as f64 * 0.4 - 0.2);
        for j in 0..4 {
            e[(1, j)] = -e[(0, j)];
            e[(2, j)] = 0.0;
            e[(3, j)] = 2.0 * e[(0, j)] + e[(4, j)];
        }
        for j in 0..2 {
            h[(1, j)] = -h[(0, j)];
            h[(2, j)] = 0.0;
            h[(3, j)] = 2.0 * h[(0, j)] + h[(4, j)];
        }
        let f = Mat::from_fn(5, 5, |i, j| if i == j { 1.0 } else { 0.1 * (i as f64 - j as f64) });
        let c = vec![0.3, -0.2, 0.5, 0.1, -0.4];
        let nz = dims.n_z();
        let u = Mat::from_fn(nz, nz, |i, j| {
            if i == j {
                1.0 + 0.2 * i as f64
            } else if i.abs_diff(j) == 1 {
                0.1
            } else {
                0.0
            }
        });
        ProjectionSetup::new(dims, e, f, h, c, u, false, 1e3).unwrap()
    }

    fn objective_at(setup: &ProjectionSetup, d: &[f64], z: &[f64]) -> f64 {
        let nz = setup.dims.n_z();
        let mut s = 0.0;
        for i in 0..nz {
            for j in 0..nz {
                s += (d[i] - z[i]) * setup.u[(i, j)] * (d[j] - z[j]);
            }
        }
        s
    }

    #[test]
    fn coordinates_reproduce_the_slacks_and_minimize_out_the_rest() {
        let setup = dependent_setup();
        let co = Coordinates::new(&setup).unwrap();
        // Row 3 enters before row 4 does, which is then row 3 − 2·row 0.
        assert_eq!(co.basis(), &[0, 3]);
        assert_eq!(co.n_v(), 7);
        let z: Vec<f64> = (0..11).map(|j| 0.3 * j as f64 - 1.0).collect();
        let v: Vec<f64> = (0..7).map(|j| ((j * 5) % 7) as f64 * 0.25 - 0.6).collect();
        let d = co.delta(&v, &z);
        // δ*(v) has the forces and basis slacks of v, and every slack equals its form.
        let w = setup.slack(&d);
        for l in 0..5 {
            assert!((d[4 + l] - v[l]).abs() < 1e-12);
            let (c0, a) = co.w_form(l);
            let wv = c0 + a.iter().zip(&v).map(|(x, y)| x * y).sum::<f64>();
            assert!((w[l] - wv).abs() < 1e-12, "row {l}: {} vs {wv}", w[l]);
        }
        // f̃(v) equals the objective at δ*(v), and moving along ker A_B only raises it.
        let (s, g, c0) = co.objective(&z);
        let mut f = c0;
        for i in 0..7 {
            f += 2.0 * g[i] * v[i];
            for j in 0..7 {
                f += v[i] * s[(i, j)] * v[j];
            }
        }
        let f_star = objective_at(&setup, &d, &z);
        assert!((f - f_star).abs() < 1e-10 * (1.0 + f_star));
        // Moving (x, u) along ker A_B (span{rows 0, 3} = span{rows 0, 4}) keeps every slack and only raises the objective.
        let idx = [0, 1, 2, 3, 9, 10];
        let a = |i: usize| -> Vec<f64> {
            idx.iter().map(|&j| if j < 4 { setup.e[(i, j)] } else { setup.h[(i, j - 9)] }).collect()
        };
        let (a0, a4) = (a(0), a(4));
        let g00 = dot(&a0, &a0);
        let g04 = dot(&a0, &a4);
        let g44 = dot(&a4, &a4);
        let det = g00 * g44 - g04 * g04;
        for k in 0..6 {
            let y: Vec<f64> = (0..6).map(|t| if t == k { 1.0 } else { 0.2 * t as f64 }).collect();
            let (b0, b4) = (dot(&a0, &y), dot(&a4, &y));
            let (c0, c4) = ((g44 * b0 - g04 * b4) / det, (g00 * b4 - g04 * b0) / det);
            let n: Vec<f64> = (0..6).map(|t| y[t] - c0 * a0[t] - c4 * a4[t]).collect();
            for step in [0.1, -0.1] {
                let mut d2 = d.clone();
                for (t, &j) in idx.iter().enumerate() {
                    d2[j] += step * n[t];
                }
                let w2 = setup.slack(&d2);
                assert!(w2.iter().zip(&w).all(|(p, q)| (p - q).abs() < 1e-12));
                assert!(objective_at(&setup, &d2, &z) >= f_star - 1e-12);
            }
        }
        // The lift of a rank-1 moment block is the rank-1 block of δ*(v).
        let mut one_v = vec![1.0];
        one_v.extend(&v);
        let x = Mat::from_fn(8, 8, |i, j| one_v[i] * one_v[j]);
        let full = co.lift(&x, &z, 0);
        let mut one_d = vec![1.0];
        one_d.extend(&d);
        for i in 0..12 {
            for j in 0..12 {
                assert!((full[(i, j)] - one_d[i] * one_d[j]).abs() < 1e-10);
            }
        }
    }

    /// The spectrum read through TᵀT = LLᵀ is that of the lifted block: rank, λ₂/λ₁, first
    /// moments and the top eigenvector's point, for rank-1 and rank-3 moment blocks.
    #[test]
    fn lifted_spectrum_matches_the_lifted_block() {
        let setup = dependent_setup();
        let co = Coordinates::new(&setup).unwrap();
        let z: Vec<f64> = (0..11).map(|j| 0.2 * j as f64 - 0.7).collect();
        for offset in [0, 2] {
            let nr = 1 + offset + co.n_v();
            for rank in [1, 3] {
                let g = Mat::from_fn(nr, rank, |i, k| {
                    if i == 0 { 1.0 + k as f64 } else { ((i * 3 + k * 5) % 7) as f64 * 0.3 - 0.8 }
                });
                let x = &g * g.transpose();
                let full = co.lift(&x, &z, offset);
                let a = bound::moment_spectrum(&full, 1e-9).unwrap();
                let b = co.lifted_spectrum(&x, &z, offset, 1e-9).unwrap();
                assert_eq!(a.rank, b.rank, "offset {offset}, rank {rank}");
                assert!((a.ratio - b.ratio).abs() < 1e-9, "{} vs {}", a.ratio, b.ratio);
                for (p, q) in a.first_moments.iter().zip(&b.first_moments) {
                    assert!((p - q).abs() < 1e-9 * (1.0 + p.abs()));
                }
                let (ta, tb) = (a.top_vector.unwrap(), b.top_vector.unwrap());
                for (p, q) in ta.iter().zip(&tb) {
                    assert!((p - q).abs() < 1e-7 * (1.0 + p.abs()), "{p} vs {q}");
                }
            }
        }
    }

    #[test]
    fn nearly_dependent_rows_keep_the_original_variables() {
        let mut setup = dependent_setup();
        setup.e[(1, 0)] += 1e-9;
        assert!(Coordinates::new(&setup).is_none());
    }
}
