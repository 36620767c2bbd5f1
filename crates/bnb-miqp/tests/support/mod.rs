//! Test support: instance builders and independent oracles.
//!
//! The oracles do not share code with the crate: the weight is factored with faer's
//! Cholesky, and equality-constrained least-distance problems are solved by Gram–Schmidt
//! orthogonalization of the rows (primal), not by the crate's dual LDLᵀ active-set method.
#![allow(dead_code, unreachable_pub)]

use bnb_miqp::{CcProblem, QpProblem};
use faer::{Mat, Side};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, StandardNormal};

/// A C3-shaped instance: v = (x, λ, u), rows [λ ≥ 0; E x + F λ + H u + c ≥ 0].
#[derive(Debug, Clone)]
pub struct Instance {
    pub problem: CcProblem,
    pub z: Vec<f64>,
    pub big_m: f64,
    pub exact: Option<f64>,
}

pub fn c3_problem(
    nx: usize,
    nl: usize,
    nu: usize,
    e: &Mat<f64>,
    f: &Mat<f64>,
    h: &Mat<f64>,
    c: &[f64],
    u: Mat<f64>,
) -> CcProblem {
    let n = nx + nl + nu;
    let mut a = Mat::<f64>::zeros(2 * nl, n);
    let mut b = vec![0.0; 2 * nl];
    for i in 0..nl {
        a[(i, nx + i)] = 1.0;
        for k in 0..nx {
            a[(nl + i, k)] = e[(i, k)];
        }
        for k in 0..nl {
            a[(nl + i, nx + k)] = f[(i, k)];
        }
        for k in 0..nu {
            a[(nl + i, nx + nl + k)] = h[(i, k)];
        }
        b[nl + i] = c[i];
    }
    CcProblem { u, a, b, pairs: (0..nl).map(|i| (i, nl + i)).collect() }
}

fn mat(rows: &serde_json::Value, r: usize, c: usize) -> Mat<f64> {
    let mut m = Mat::<f64>::zeros(r, c);
    for i in 0..r {
        for j in 0..c {
            m[(i, j)] = rows[i][j].as_f64().unwrap();
        }
    }
    m
}

fn vecf(v: &serde_json::Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

pub fn load(name: &str) -> Vec<Instance> {
    let path = format!("{}/../../data/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let all: Vec<serde_json::Value> = serde_json::from_str(&text).unwrap();
    all.iter()
        .map(|p| {
            let nx = p["n_x"].as_u64().unwrap() as usize;
            let nl = p["n_lambda"].as_u64().unwrap() as usize;
            let nu = p["n_u"].as_u64().unwrap() as usize;
            let n = nx + nl + nu;
            let problem = c3_problem(
                nx,
                nl,
                nu,
                &mat(&p["E"], nl, nx),
                &mat(&p["F"], nl, nl),
                &mat(&p["H"], nl, nu),
                &vecf(&p["c"]),
                mat(&p["U"], n, n),
            );
            Instance {
                problem,
                z: vecf(&p["z"]),
                big_m: p["big_m"].as_f64().unwrap_or(1000.0),
                exact: p["exact_objective"].as_f64(),
            }
        })
        .collect()
}

pub fn rng(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed)
}

pub fn normal(r: &mut StdRng) -> f64 {
    StandardNormal.sample(r)
}

pub fn random_mat(r: &mut StdRng, rows: usize, cols: usize, scale: f64) -> Mat<f64> {
    Mat::from_fn(rows, cols, |_, _| scale * normal(r))
}

/// A random SPD weight: diagonal with entries in [0.1, 10], or full (GGᵀ + 0.5 I).
pub fn random_weight(r: &mut StdRng, n: usize, full: bool) -> Mat<f64> {
    if full {
        let g = random_mat(r, n, n, 1.0);
        let mut u = &g * g.transpose();
        for i in 0..n {
            u[(i, i)] += 0.5;
        }
        // Symmetrize exactly.
        Mat::from_fn(n, n, |i, j| 0.5 * (u[(i, j)] + u[(j, i)]))
    } else {
        Mat::from_fn(n, n, |i, j| if i == j { 10f64.powf(r.random_range(-1.0..1.0)) } else { 0.0 })
    }
}

/// A random C3-shaped instance.
pub fn random_instance(r: &mut StdRng, nx: usize, nl: usize, nu: usize, full_u: bool) -> Instance {
    let n = nx + nl + nu;
    let e = random_mat(r, nl, nx, 1.0);
    let mut f = random_mat(r, nl, nl, 0.5);
    for i in 0..nl {
        f[(i, i)] += 1.0;
    }
    let h = random_mat(r, nl, nu, 1.0);
    let c: Vec<f64> = (0..nl).map(|_| normal(r)).collect();
    let u = random_weight(r, n, full_u);
    let z: Vec<f64> = (0..n).map(|_| 2.0 * normal(r)).collect();
    Instance { problem: c3_problem(nx, nl, nu, &e, &f, &h, &c, u), z, big_m: 1000.0, exact: None }
}

/// Least-distance data of a projection: minimize ‖y‖² s.t. B y ≥ c, y = Lᵀ(v − z).
pub struct Ldp {
    pub n: usize,
    pub b: Vec<Vec<f64>>,
    pub c: Vec<f64>,
    /// Lower Cholesky factor of U.
    pub l: Mat<f64>,
}

pub fn ldp_of(problem: &CcProblem, z: &[f64]) -> Ldp {
    let n = problem.u.nrows();
    let llt = problem.u.llt(Side::Lower).expect("U must be SPD");
    let l = llt.L().to_owned();
    let m = problem.a.nrows();
    let mut b = Vec::with_capacity(m);
    let mut c = Vec::with_capacity(m);
    for j in 0..m {
        // B_j = L⁻¹ A_jᵀ by forward substitution.
        let mut x = vec![0.0; n];
        for i in 0..n {
            let mut s = problem.a[(j, i)];
            for k in 0..i {
                s -= l[(i, k)] * x[k];
            }
            x[i] = s / l[(i, i)];
        }
        let az: f64 = (0..n).map(|i| problem.a[(j, i)] * z[i]).sum();
        b.push(x);
        c.push(-(az + problem.b[j]));
    }
    Ldp { n, b, c, l }
}

/// Incremental min-norm solver of `B y = c` by modified Gram–Schmidt (twice), with
/// dependence detection and consistency checks.
#[derive(Clone)]
pub struct Gs {
    pub q: Vec<Vec<f64>>,
    pub y: Vec<f64>,
}

impl Gs {
    pub fn new(n: usize) -> Self {
        Self { q: Vec::new(), y: vec![0.0; n] }
    }

    /// Adds the equation `row · y = rhs`; false if inconsistent with the previous ones.
    pub fn push(&mut self, row: &[f64], rhs: f64, scale: f64) -> bool {
        let norm: f64 = row.iter().map(|v| v * v).sum::<f64>().sqrt();
        let mut r = row.to_vec();
        for _ in 0..2 {
            for q in &self.q {
                let p: f64 = q.iter().zip(&r).map(|(a, b)| a * b).sum();
                r.iter_mut().zip(q).for_each(|(v, a)| *v -= p * a);
            }
        }
        let rn: f64 = r.iter().map(|v| v * v).sum::<f64>().sqrt();
        let cur: f64 = row.iter().zip(&self.y).map(|(a, b)| a * b).sum();
        if rn <= 1e-9 * norm.max(1e-300) {
            return (cur - rhs).abs() <= 1e-8 * scale.max(1.0) * norm.max(1.0);
        }
        r.iter_mut().for_each(|v| *v /= rn);
        let step = (rhs - cur) / rn;
        self.y.iter_mut().zip(&r).for_each(|(v, a)| *v += step * a);
        self.q.push(r);
        true
    }
}

/// Optimum of the complementarity-constrained projection by enumerating, for every pair,
/// the three active patterns (first row zero, second row zero, both zero) and for every
/// unpaired row active or not: the optimum is the best primal-feasible, complementary
/// equality-constrained projection (each pattern's min-norm point). This visits every mode
/// of the 2^p enumeration together with every active set of its inequality rows.
/// Returns (objective, v) or None when infeasible.
pub fn enumerate_cc(problem: &CcProblem, z: &[f64]) -> Option<(f64, Vec<f64>)> {
    let ldp = ldp_of(problem, z);
    let m = ldp.b.len();
    let scale = ldp.c.iter().fold(1.0f64, |a, v| a.max(v.abs()));
    let mut in_pair = vec![false; m];
    for &(i, j) in &problem.pairs {
        in_pair[i] = true;
        in_pair[j] = true;
    }
    let mut groups: Vec<Vec<Vec<usize>>> =
        problem.pairs.iter().map(|&(i, j)| vec![vec![i], vec![j], vec![i, j]]).collect();
    for r in 0..m {
        if !in_pair[r] {
            groups.push(vec![vec![], vec![r]]);
        }
    }
    let mut best: Option<(f64, Vec<f64>)> = None;
    let gs = Gs::new(ldp.n);
    rec(&ldp, &groups, 0, gs, scale, &problem.pairs, &mut best);
    best.map(|(f, y)| {
        // v = z + L⁻ᵀ y.
        let n = ldp.n;
        let mut x = y.clone();
        for i in (0..n).rev() {
            let mut s = x[i];
            for k in i + 1..n {
                s -= ldp.l[(k, i)] * x[k];
            }
            x[i] = s / ldp.l[(i, i)];
        }
        (f, z.iter().zip(&x).map(|(a, b)| a + b).collect())
    })
}

fn rec(
    ldp: &Ldp,
    groups: &[Vec<Vec<usize>>],
    g: usize,
    gs: Gs,
    scale: f64,
    pairs: &[(usize, usize)],
    best: &mut Option<(f64, Vec<f64>)>,
) {
    let f: f64 = gs.y.iter().map(|v| v * v).sum();
    if let Some((bf, _)) = best {
        // Adding equations never lowers the min-norm value.
        if f > *bf * (1.0 + 1e-12) + 1e-300 {
            return;
        }
    }
    if g == groups.len() {
        let tol = 1e-9 * scale;
        let slack = |j: usize| -> f64 {
            ldp.b[j].iter().zip(&gs.y).map(|(a, b)| a * b).sum::<f64>() - ldp.c[j]
        };
        if (0..ldp.b.len()).all(|j| slack(j) >= -tol)
            && pairs.iter().all(|&(i, j)| slack(i).min(slack(j)) <= tol)
            && best.as_ref().is_none_or(|(bf, _)| f < *bf)
        {
            *best = Some((f, gs.y.clone()));
        }
        return;
    }
    for choice in &groups[g] {
        let mut next = gs.clone();
        if choice.iter().all(|&j| next.push(&ldp.b[j], ldp.c[j], scale)) {
            rec(ldp, groups, g + 1, next, scale, pairs, best);
        }
    }
}

/// `(v − z)ᵀ U (v − z)`.
pub fn weighted(problem: &CcProblem, v: &[f64], z: &[f64]) -> f64 {
    let n = v.len();
    let d: Vec<f64> = v.iter().zip(z).map(|(a, b)| a - b).collect();
    (0..n).map(|i| (0..n).map(|j| d[i] * problem.u[(i, j)] * d[j]).sum::<f64>()).sum()
}

/// Max violation of `A v + b ≥ 0` and max |r_i r_j| over pairs.
pub fn violations(problem: &CcProblem, v: &[f64]) -> (f64, f64) {
    let m = problem.a.nrows();
    let r: Vec<f64> = (0..m)
        .map(|j| (0..v.len()).map(|i| problem.a[(j, i)] * v[i]).sum::<f64>() + problem.b[j])
        .collect();
    let feas = r.iter().fold(0.0f64, |a, &x| a.max(-x));
    let comp = problem.pairs.iter().fold(0.0f64, |a, &(i, j)| a.max((r[i] * r[j]).abs()));
    (feas, comp)
}

pub fn rel_diff(a: f64, b: f64) -> f64 {
    (a - b).abs() / (1.0 + a.abs().max(b.abs()))
}

/// Optimum by enumerating every subset of inequality rows as the active set.
pub fn enumerate_qp(p: &QpProblem) -> Option<(f64, Vec<f64>)> {
    let n = p.p.nrows();
    let l = p.p.llt(Side::Lower).unwrap().L().to_owned();
    let fwd = |v: &mut Vec<f64>| {
        for i in 0..n {
            let mut s = v[i];
            for k in 0..i {
                s -= l[(i, k)] * v[k];
            }
            v[i] = s / l[(i, i)];
        }
    };
    let bwd = |v: &mut Vec<f64>| {
        for i in (0..n).rev() {
            let mut s = v[i];
            for k in i + 1..n {
                s -= l[(k, i)] * v[k];
            }
            v[i] = s / l[(i, i)];
        }
    };
    let mut x0 = p.q.clone();
    fwd(&mut x0);
    bwd(&mut x0);
    x0.iter_mut().for_each(|v| *v = -*v);
    let row = |a: &Mat<f64>, j: usize, b: f64| -> (Vec<f64>, f64) {
        let mut r: Vec<f64> = (0..n).map(|c| a[(j, c)]).collect();
        let ax: f64 = r.iter().zip(&x0).map(|(u, v)| u * v).sum();
        fwd(&mut r);
        (r, b - ax)
    };
    let ineq: Vec<(Vec<f64>, f64)> =
        (0..p.a_ineq.nrows()).map(|j| row(&p.a_ineq, j, p.b_ineq[j])).collect();
    let eq: Vec<(Vec<f64>, f64)> =
        (0..p.a_eq.nrows()).map(|j| row(&p.a_eq, j, p.b_eq[j])).collect();
    let scale = ineq.iter().chain(&eq).fold(1.0f64, |a, (_, c)| a.max(c.abs()));
    let mut base = Gs::new(n);
    for (r, c) in &eq {
        if !base.push(r, *c, scale) {
            return None;
        }
    }
    let mi = ineq.len();
    let mut best: Option<(f64, Vec<f64>)> = None;
    for mask in 0u32..(1 << mi) {
        let mut gs = base.clone();
        if !(0..mi).filter(|j| mask >> j & 1 == 1).all(|j| gs.push(&ineq[j].0, ineq[j].1, scale)) {
            continue;
        }
        let feasible = ineq.iter().all(|(r, c)| {
            r.iter().zip(&gs.y).map(|(a, b)| a * b).sum::<f64>() - c >= -1e-9 * scale
        });
        let f: f64 = gs.y.iter().map(|v| v * v).sum();
        if feasible && best.as_ref().is_none_or(|(bf, _)| f < *bf) {
            best = Some((f, gs.y));
        }
    }
    best.map(|(_, y)| {
        let mut d = y;
        bwd(&mut d);
        let x: Vec<f64> = x0.iter().zip(&d).map(|(a, b)| a + b).collect();
        (qp_objective(p, &x), x)
    })
}

pub fn qp_objective(p: &QpProblem, x: &[f64]) -> f64 {
    let n = x.len();
    (0..n).map(|i| x[i] * (0.5 * (0..n).map(|j| p.p[(i, j)] * x[j]).sum::<f64>() + p.q[i])).sum()
}

/// A re-linearization of a C3 projection problem: only the w rows (E, F, H, c), rows
/// `nl..2nl`, move, each nonzero by a relative `eps`·𝒩(0, 1) and c by `eps`·𝒩(0, 1).
pub fn perturbed(p: &CcProblem, r: &mut StdRng, nl: usize, eps: f64) -> CcProblem {
    let mut q = p.clone();
    for i in nl..2 * nl {
        for j in 0..q.a.ncols() {
            if q.a[(i, j)] != 0.0 {
                q.a[(i, j)] *= 1.0 + eps * normal(r);
            }
        }
        q.b[i] += eps * normal(r);
    }
    q
}
