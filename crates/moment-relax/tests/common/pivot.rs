//! The report's Proposition 1 on the public pivoting projections: the SDP written by hand
//! ((4)–(10)) and the same SDP built through the relaxation engine.
#![allow(dead_code, unreachable_pub)]

use faer::Mat;
use moment_relax::{AffineForm, Polynomial, Pop, Relaxation, SdpConstraint, SdpProblem, SymMatrix};
use serde::Deserialize;

#[derive(Deserialize, Clone)]
pub struct Projection {
    pub n_x: usize,
    pub n_lambda: usize,
    pub n_u: usize,
    #[serde(rename = "E")]
    pub e: Vec<Vec<f64>>,
    #[serde(rename = "F")]
    pub f: Vec<Vec<f64>>,
    #[serde(rename = "H")]
    pub h: Vec<Vec<f64>>,
    pub c: Vec<f64>,
    #[serde(rename = "U")]
    pub u: Vec<Vec<f64>>,
    pub z: Vec<f64>,
    pub big_m: f64,
    pub exact_objective: f64,
}

pub fn load() -> Vec<Projection> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/pivot_projections_public.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

impl Projection {
    pub fn n(&self) -> usize {
        self.n_x + self.n_lambda + self.n_u
    }

    /// Row i of [E F H] over δ = (δˣ, δ^λ, δᵘ).
    pub fn g_row(&self, i: usize) -> Vec<f64> {
        let mut r = self.e[i].clone();
        r.extend_from_slice(&self.f[i]);
        r.extend_from_slice(&self.h[i]);
        r
    }

    /// The report's (4)–(10) written directly: C, A₁ᵢ (−cᵢ ≤ tr), A₂ᵢ (0 ≤ tr), A₃ (= 0),
    /// plus X₀₀ = 1.
    pub fn hand_built(&self) -> SdpProblem {
        let n = self.n();
        let s = n + 1;
        let nl = self.n_lambda;
        let mut p = SdpProblem::new(vec![s], 0, 0);
        // (4): C = [zᵀUz, (−Uz)ᵀ; −Uz, U].
        let uz: Vec<f64> = (0..n).map(|i| (0..n).map(|j| self.u[i][j] * self.z[j]).sum()).collect();
        let zuz: f64 = (0..n).map(|i| self.z[i] * uz[i]).sum();
        let c = Mat::from_fn(s, s, |i, j| match (i, j) {
            (0, 0) => zuz,
            (0, j) => -uz[j - 1],
            (i, 0) => -uz[i - 1],
            (i, j) => self.u[i - 1][j - 1],
        });
        p.c_blocks[0] = SymMatrix::from_dense(&c, 0.0);
        let mut norm = SdpConstraint::new(&[s], 1.0, 1.0);
        norm.a_blocks[0].add_entry(0, 0, 1.0);
        p.constraints.push(norm);
        let lam0 = 1 + self.n_x; // index of δ^λ₀ in X
        for i in 0..nl {
            // (6): first row/column ½[Eᵢ Fᵢ Hᵢ].
            let g = self.g_row(i);
            let a = Mat::from_fn(s, s, |r, q| match (r, q) {
                (0, 0) => 0.0,
                (0, q) => 0.5 * g[q - 1],
                (r, 0) => 0.5 * g[r - 1],
                _ => 0.0,
            });
            let mut con = SdpConstraint::new(&[s], -self.c[i], f64::INFINITY);
            con.a_blocks[0] = SymMatrix::from_dense(&a, 0.0);
            p.constraints.push(con);
        }
        for i in 0..nl {
            // (8): ½e at (0, λᵢ).
            let mut con = SdpConstraint::new(&[s], 0.0, f64::INFINITY);
            con.a_blocks[0].add_entry(0, lam0 + i, 0.5);
            p.constraints.push(con);
        }
        // (10), block by block: rows/columns (1, δˣ, δ^λ, δᵘ).
        let (nx, nu) = (self.n_x, self.n_u);
        let (x0, u0) = (1, 1 + nx + nl);
        let mut a3 = Mat::<f64>::zeros(s, s);
        for i in 0..nl {
            let li = lam0 + i;
            a3[(0, li)] = 0.5 * self.c[i];
            a3[(li, 0)] = 0.5 * self.c[i];
            for j in 0..nx {
                a3[(li, x0 + j)] = 0.5 * self.e[i][j];
                a3[(x0 + j, li)] = 0.5 * self.e[i][j];
            }
            for j in 0..nl {
                a3[(li, lam0 + j)] = 0.5 * (self.f[i][j] + self.f[j][i]);
            }
            for j in 0..nu {
                a3[(li, u0 + j)] = 0.5 * self.h[i][j];
                a3[(u0 + j, li)] = 0.5 * self.h[i][j];
            }
        }
        let mut con = SdpConstraint::new(&[s], 0.0, 0.0);
        con.a_blocks[0] = SymMatrix::from_dense(&a3, 0.0);
        p.constraints.push(con);
        p
    }

    /// (δ − z)ᵀU(δ − z) with δ the variables from index `offset` on.
    fn objective(&self, offset: usize) -> Polynomial {
        let n = self.n();
        let d: Vec<Polynomial> =
            (0..n).map(|i| Polynomial::var((offset + i) as u16) - self.z[i]).collect();
        let mut f = Polynomial::zero();
        for i in 0..n {
            for j in 0..n {
                if self.u[i][j] != 0.0 {
                    f = f + self.u[i][j] * &d[i] * &d[j];
                }
            }
        }
        f
    }

    /// The LCP projection as a POP: (δ − z)ᵀU(δ − z), gᵢ(δ) ≥ 0, λᵢ ≥ 0.
    pub fn pop(&self) -> Pop {
        let n = self.n();
        let mut pop = Pop::new(n, self.objective(0));
        for i in 0..self.n_lambda {
            pop = pop.inequality(Polynomial::affine(self.c[i], &self.g_row(i)));
        }
        for i in 0..self.n_lambda {
            pop = pop.inequality(Polynomial::var((self.n_x + i) as u16));
        }
        pop
    }

    /// Proposition 1 through the engine: the POP at order 1 plus the summed complementarity
    /// λᵀ(Eδˣ + Fδ^λ + Hδᵘ + c) = 0 as a sum of products of affine forms.
    pub fn engine_built(&self) -> Relaxation {
        let mut r = Relaxation::new(&self.pop(), 1).unwrap();
        let n = self.n();
        let pairs: Vec<(AffineForm, AffineForm)> = (0..self.n_lambda)
            .map(|i| (AffineForm::var(n, self.n_x + i), AffineForm::new(self.c[i], self.g_row(i))))
            .collect();
        r.add_product_sum(&pairs, 0.0, 0.0).unwrap();
        r
    }

    /// The report's Proposition 2 through the engine, over (s, δ): binaries s(s − 1) = 0 and
    /// the big-M rows M s ≥ g(δ) ≥ 0, M(1 − s) ≥ λ ≥ 0 (block side n_λ + n + 1).
    pub fn prop2(&self) -> SdpProblem {
        let (nl, nd) = (self.n_lambda, self.n());
        let n = nl + nd;
        let m = self.big_m;
        let mut pop = Pop::new(n, self.objective(nl));
        for i in 0..nl {
            let s = Polynomial::var(i as u16);
            pop = pop.equality(&s * &s - &s);
        }
        let mut r = Relaxation::new(&pop, 1).unwrap();
        let lifted = |c0: f64, s: Option<(usize, f64)>, delta: &[f64]| {
            let mut v = vec![0.0; n];
            if let Some((k, a)) = s {
                v[k] = a;
            }
            v[nl..].copy_from_slice(delta);
            AffineForm::new(c0, v)
        };
        for i in 0..nl {
            let g = self.g_row(i);
            let neg: Vec<f64> = g.iter().map(|v| -v).collect();
            let mut e_lam = vec![0.0; nd];
            e_lam[self.n_x + i] = 1.0;
            let neg_lam: Vec<f64> = e_lam.iter().map(|v| -v).collect();
            let inf = f64::INFINITY;
            r.add_affine_row(&lifted(-self.c[i], Some((i, m)), &neg), 0.0, inf).unwrap();
            r.add_affine_row(&lifted(self.c[i], None, &g), 0.0, inf).unwrap();
            r.add_affine_row(&lifted(m, Some((i, -m)), &neg_lam), 0.0, inf).unwrap();
            r.add_affine_row(&lifted(0.0, None, &e_lam), 0.0, inf).unwrap();
        }
        r.sdp().clone()
    }
}
