//! Shared generators for the integration tests.
#![allow(dead_code, unreachable_pub)]

pub mod pivot;

use faer::{Mat, Side};
use moment_relax::{
    IpmSettings, NativeIpm, Polynomial, SdpConstraint, SdpProblem, SdpSolution, SdpSolver,
    SdpStatus, SymMatrix,
};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

pub fn rng(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed)
}

/// A random symmetric positive definite matrix G Gᵀ/n + 0.5 I.
pub fn random_pd(r: &mut StdRng, n: usize) -> Mat<f64> {
    let g = Mat::<f64>::from_fn(n, n, |_, _| r.random_range(-1.0..1.0));
    Mat::from_fn(n, n, |i, j| {
        let mut s = 0.0;
        for k in 0..n {
            s += g[(i, k)] * g[(j, k)];
        }
        s / n as f64 + if i == j { 0.5 } else { 0.0 }
    })
}

/// A random constraint matrix: a few sparse entries and sometimes a low-rank term.
pub fn random_sym(r: &mut StdRng, n: usize) -> SymMatrix {
    let mut a = SymMatrix::zeros(n);
    for _ in 0..r.random_range(1..4) {
        let i = r.random_range(0..n);
        let j = r.random_range(0..n);
        a.add_entry(i, j, r.random_range(-1.0..1.0));
    }
    if r.random_bool(0.5) {
        let u: Vec<f64> = (0..n).map(|_| r.random_range(-1.0..1.0)).collect();
        let v: Vec<f64> = (0..n).map(|_| r.random_range(-1.0..1.0)).collect();
        a.add_outer(r.random_range(0.5..1.5), u, v);
    }
    a
}

/// A random SDP that is strictly feasible on both sides: b from an interior X₀ (with slack
/// for inequalities) and C = Σ y₀ᵢAᵢ + S₀ with S₀ ≻ 0 and y₀ of the right signs.
pub fn random_sdp(seed: u64) -> SdpProblem {
    let mut r = rng(seed);
    let nb = r.random_range(1..=3);
    let blocks: Vec<usize> = (0..nb).map(|_| r.random_range(1..=7)).collect();
    let n_nonneg = r.random_range(0..=3);
    let n_free = r.random_range(0..=1);
    let mut p = SdpProblem::new(blocks.clone(), n_nonneg, n_free);
    let x0: Vec<Mat<f64>> = blocks.iter().map(|&n| random_pd(&mut r, n)).collect();
    let xl0: Vec<f64> = (0..n_nonneg + n_free).map(|_| r.random_range(0.5..2.0)).collect();
    let m = r.random_range(
        n_free.max(1)
            ..=(blocks.iter().map(|n| n * (n + 1) / 2).sum::<usize>().min(12)).max(n_free.max(1)),
    );
    let mut y0 = Vec::new();
    for i in 0..m {
        let mut con = SdpConstraint::new(&blocks, 0.0, 0.0);
        for b in 0..nb {
            if r.random_bool(0.7) || b == i % nb {
                con.a_blocks[b] = random_sym(&mut r, blocks[b]);
            }
        }
        for k in 0..n_nonneg + n_free {
            if r.random_bool(0.4) || (k >= n_nonneg && i == 0) {
                con.a_lin.push((k, r.random_range(-1.0..1.0)));
            }
        }
        let v = con.eval(&x0, &xl0);
        match r.random_range(0..4) {
            0 | 1 => {
                con.lower = v;
                con.upper = v;
                y0.push(r.random_range(-1.0..1.0));
            }
            2 => {
                con.lower = v - r.random_range(0.1..1.0);
                con.upper = f64::INFINITY;
                y0.push(r.random_range(0.1..1.0));
            }
            _ => {
                con.lower = f64::NEG_INFINITY;
                con.upper = v + r.random_range(0.1..1.0);
                y0.push(-r.random_range(0.1..1.0));
            }
        }
        p.constraints.push(con);
    }
    // Dual: C_b = Σ y0ᵢ A_{i,b} + S0_b; c = Σ y0ᵢ a_i + s0 (s0 > 0 on nonneg, 0 on free).
    for b in 0..nb {
        let mut c = random_pd(&mut r, blocks[b]);
        for (con, &yi) in p.constraints.iter().zip(&y0) {
            let a = con.a_blocks[b].to_dense();
            for j in 0..blocks[b] {
                for i in 0..blocks[b] {
                    c[(i, j)] += yi * a[(i, j)];
                }
            }
        }
        p.c_blocks[b] = SymMatrix::from_dense(&c, 0.0);
    }
    for k in 0..n_nonneg + n_free {
        let mut c = if k < n_nonneg { r.random_range(0.5..1.5) } else { 0.0 };
        for (con, &yi) in p.constraints.iter().zip(&y0) {
            for &(kk, v) in &con.a_lin {
                if kk == k {
                    c += yi * v;
                }
            }
        }
        p.c_lin[k] = c;
    }
    p
}

/// λ_min of a symmetric matrix (0 for an empty one).
pub fn min_eig(m: &Mat<f64>) -> f64 {
    if m.nrows() == 0 {
        return 0.0;
    }
    m.self_adjoint_eigen(Side::Lower).expect("eigen").S()[0]
}

/// The largest |entry|.
pub fn max_abs(m: &Mat<f64>) -> f64 {
    (0..m.ncols()).flat_map(|j| (0..m.nrows()).map(move |i| m[(i, j)].abs())).fold(0.0, f64::max)
}

/// C − Σ yᵢAᵢ of block b.
pub fn dual_slack(p: &SdpProblem, y: &[f64], b: usize) -> Mat<f64> {
    let mut s = p.c_blocks[b].to_dense();
    for (con, &yi) in p.constraints.iter().zip(y) {
        con.a_blocks[b].add_scaled_to(&mut s, -yi);
    }
    s
}

/// A reduction's solve against the solve without it: both `Optimal` with the same value, and
/// the reduced solve's solution, mapped back, a PSD primal–dual solution of `p` (residuals
/// there, X ⪰ 0, C − 𝒜ᵀy ⪰ 0). Returns the reduced solve's solution for further checks.
pub fn agree_reduced(
    p: &SdpProblem,
    what: &str,
    without: &IpmSettings,
    with: &IpmSettings,
) -> Result<SdpSolution, String> {
    let whole = NativeIpm::new(without.clone()).solve(p).expect("valid SDP");
    let reduced = NativeIpm::new(with.clone()).solve(p).expect("valid SDP");
    if whole.status != SdpStatus::Optimal || reduced.status != SdpStatus::Optimal {
        return Err(format!(
            "{what}: status {:?} whole, {:?} reduced",
            whole.status, reduced.status
        ));
    }
    let (a, b) = (whole.primal_objective, reduced.primal_objective);
    if (a - b).abs() > 1e-6 * (1.0 + a.abs()) {
        return Err(format!("{what}: value {a} whole, {b} reduced"));
    }
    let r = reduced.residuals;
    if r.primal > 1e-6 || r.dual > 1e-6 || r.gap > 1e-6 {
        return Err(format!("{what}: residuals on the original {r:?}"));
    }
    for (k, x) in reduced.x_blocks.iter().enumerate() {
        if x.nrows() != p.blocks[k] {
            return Err(format!("{what}: X_{k} of side {} for {}", x.nrows(), p.blocks[k]));
        }
        let scale = 1.0 + max_abs(x);
        if min_eig(x) < -1e-8 * scale {
            return Err(format!("{what}: λmin(X_{k}) = {}", min_eig(x)));
        }
        let s = dual_slack(p, &reduced.y, k);
        let scale = 1.0 + max_abs(&s);
        if min_eig(&s) < -1e-6 * scale {
            return Err(format!("{what}: λmin(C − 𝒜ᵀy) = {} on block {k}", min_eig(&s)));
        }
    }
    Ok(reduced)
}

/// (x − z)ᵀQ(x − z) over the variables x_i = `offset` + i (i < nx), with z uniform in
/// [−2, 2] and Q = GGᵀ + 0.3I for G uniform in [−1, 1] (drawn in that order).
pub fn random_least_squares(r: &mut StdRng, offset: usize, nx: usize) -> Polynomial {
    let x = |i: usize| Polynomial::var((offset + i) as u16);
    let z: Vec<f64> = (0..nx).map(|_| r.random_range(-2.0..2.0)).collect();
    let g = Mat::<f64>::from_fn(nx, nx, |_, _| r.random_range(-1.0..1.0));
    let mut f = Polynomial::zero();
    for i in 0..nx {
        for j in 0..nx {
            let q = (0..nx).map(|k| g[(i, k)] * g[(j, k)]).sum::<f64>()
                + if i == j { 0.3 } else { 0.0 };
            f = f + q * (x(i) - z[i]) * (x(j) - z[j]);
        }
    }
    f
}
