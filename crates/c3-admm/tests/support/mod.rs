//! Test models: the cartpole with soft walls (reference notes §3.1) and the public pivoting
//! linearizations shipped in `data/`.
#![allow(dead_code, unreachable_pub)]

use bnb_miqp::{BnbStatus, CcSolver};
use c3_admm::{
    BlockWeights, BnbSettings, C3Costs, C3Options, C3Problem, ProjectionProblem, Weight,
};
use faer::Mat;
use faer::linalg::solvers::Solve;
use lcs_model::{Lcs, LcsData};

/// The cartpole with soft walls, Euler-discretised at T_s = 0.01, wall stiffness `k_s`.
pub fn cartpole_lcs(k_s: f64) -> Lcs {
    let (mp, mc, len_p, len_com) = (0.411, 0.978, 0.6, 0.4267);
    let (d1, d2, g, ts) = (0.35, -0.35, 9.81, 0.01);
    let mut ac = Mat::<f64>::zeros(4, 4);
    ac[(0, 2)] = 1.0;
    ac[(1, 3)] = 1.0;
    ac[(2, 1)] = g * mp / mc;
    ac[(3, 1)] = g * (mc + mp) / (len_com * mc);
    let bc = [0.0, 0.0, 1.0 / mc, 1.0 / (len_com * mc)];
    let d3 = -1.0 / mc + len_p / (mc * len_com);
    let d4 = -1.0 / (mc * len_com) + len_p * (mc + mp) / (mc * mp * len_com * len_com);
    let a = Mat::from_fn(4, 4, |i, j| f64::from(u8::from(i == j)) + ts * ac[(i, j)]);
    let b = Mat::from_fn(4, 1, |i, _| ts * bc[i]);
    let d = Mat::from_fn(4, 2, |i, j| {
        let s = if j == 0 { 1.0 } else { -1.0 };
        match i {
            2 => ts * s * d3,
            3 => ts * s * d4,
            _ => 0.0,
        }
    });
    let e = Mat::from_fn(2, 4, |i, j| match (i, j) {
        (0, 0) => -1.0,
        (0, 1) => len_p,
        (1, 0) => 1.0,
        (1, 1) => -len_p,
        _ => 0.0,
    });
    let f = Mat::from_fn(2, 2, |i, j| if i == j { 1.0 / k_s } else { 0.0 });
    let h = Mat::<f64>::zeros(2, 1);
    Lcs::new(a, b, d, vec![0.0; 4], e, f, h, vec![d1, -d2], Some(ts)).unwrap()
}

/// The discrete algebraic Riccati solution by fixed-point iteration.
pub fn dare(a: &Mat<f64>, b: &Mat<f64>, q: &Mat<f64>, r: &Mat<f64>) -> Mat<f64> {
    let mut p = q.clone();
    for _ in 0..100_000 {
        let bt_p = b.transpose() * &p;
        let s = r + &bt_p * b;
        let k = s.partial_piv_lu().solve(&(&bt_p * a));
        let next = q + a.transpose() * &p * a - a.transpose() * &p * b * &k;
        let diff = (&next - &p).norm_max();
        p = Mat::from_fn(next.nrows(), next.ncols(), |i, j| 0.5 * (next[(i, j)] + next[(j, i)]));
        if diff < 1e-12 * (1.0 + p.norm_max()) {
            break;
        }
    }
    p
}

pub fn diag(v: &[f64]) -> Mat<f64> {
    Mat::from_fn(v.len(), v.len(), |i, j| if i == j { v[i] } else { 0.0 })
}

/// The cartpole problem of §3.1: Q = diag(10, 3, 1, 1), R = 1, Q_N = DARE, N = 10.
pub fn cartpole_problem(k_s: f64, horizon: usize) -> C3Problem {
    let lcs = cartpole_lcs(k_s);
    let q = diag(&[10.0, 3.0, 1.0, 1.0]);
    let r = diag(&[1.0]);
    let q_n = dare(lcs.a(), lcs.b(), &q, &r);
    let costs = C3Costs::uniform(q, r, q_n, horizon, 1.0).unwrap();
    C3Problem::new(vec![lcs], costs).unwrap()
}

/// The §3.1 ADMM settings: G = 0.1 I with u entry 0, U = diag(1000·I₄, 1, 1, u_weight),
/// 10 iterations, ρ_s = 2, no LCS scaling and δ₀ = 0 (the C++ cartpole test's YAML).
pub fn cartpole_options(u_weight: f64) -> C3Options {
    C3Options {
        admm_iter: 10,
        rho_scale: 2.0,
        scale_lcs: false,
        delta_option: c3_admm::DeltaInit::Zero,
        g: BlockWeights { u: Weight::Scalar(0.0), ..BlockWeights::scalars(0.1, 0.1, 0.0, 0.1) },
        u: BlockWeights::scalars(1000.0, 1.0, u_weight, 1.0),
        ..C3Options::default()
    }
}

/// The 10 public pivoting linearizations (`data/pivot_lcs_public.json`).
pub fn pivot_lcs() -> Vec<Lcs> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/pivot_lcs_public.json");
    let text = std::fs::read_to_string(path).unwrap();
    let data: Vec<LcsData> = serde_json::from_str(&text).unwrap();
    data.iter().map(|d| Lcs::from_data(d).unwrap()).collect()
}

/// The pivoting x^d of §3.3.
pub fn pivot_target() -> Vec<f64> {
    vec![0.0, 0.0, 2f64.sqrt(), 0.0, std::f64::consts::FRAC_PI_4, 0.0, 0.9, 0.0, 0.9, 0.0]
}

/// The pivoting MPC of §3.3 on one linearization: Q = diag(100, 11, 100, 9, 100, 11, 50,
/// 1, 50, 1) = Q_N, R = 0.01 I, N = `horizon`.
pub fn pivot_problem(lcs: Lcs, horizon: usize) -> C3Problem {
    let q = diag(&[100.0, 11.0, 100.0, 9.0, 100.0, 11.0, 50.0, 1.0, 50.0, 1.0]);
    let r = diag(&[0.01; 4]);
    let costs = C3Costs::uniform(q.clone(), r, q, horizon, 1.0).unwrap();
    C3Problem::new(vec![lcs], costs).unwrap().with_target(vec![pivot_target()]).unwrap()
}

/// The §3.3 ADMM settings: G = 0.02 I, U = blkdiag(1000 I, I, I), ρ_s = 1.1, 5 iterations,
/// no LCS scaling (the ICRA Python does not scale).
pub fn pivot_options() -> C3Options {
    C3Options {
        admm_iter: 5,
        rho_scale: 1.1,
        g: BlockWeights::scalars(0.02, 0.02, 0.02, 0.02),
        u: BlockWeights::scalars(1000.0, 1.0, 1.0, 1.0),
        scale_lcs: false,
        ..C3Options::default()
    }
}

pub fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Finger gaiting (§3.2) with step h.
pub fn finger_lcs(h: f64) -> Lcs {
    let (g, mu) = (9.81, 1.0);
    let mut a = Mat::<f64>::zeros(6, 6);
    for b in 0..3 {
        a[(2 * b, 2 * b)] = 1.0;
        a[(2 * b, 2 * b + 1)] = h;
        a[(2 * b + 1, 2 * b + 1)] = 1.0;
    }
    let mut bm = Mat::<f64>::zeros(6, 4);
    bm[(2, 0)] = h * h;
    bm[(3, 0)] = h;
    bm[(4, 1)] = h * h;
    bm[(5, 1)] = h;
    let h2 = h * h;
    let d_rows = [
        [0.0, h2, -h2, 0.0, h2, -h2],
        [0.0, h, -h, 0.0, h, -h],
        [0.0, -h2, h2, 0.0, 0.0, 0.0],
        [0.0, -h, h, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, -h2, h2],
        [0.0, 0.0, 0.0, 0.0, -h, h],
    ];
    let d = Mat::from_fn(6, 6, |i, j| d_rows[i][j]);
    let e_rows = [
        [0.0; 6],
        [0.0, 1.0, 0.0, -1.0, 0.0, 0.0],
        [0.0, -1.0, 0.0, 1.0, 0.0, 0.0],
        [0.0; 6],
        [0.0, 1.0, 0.0, 0.0, 0.0, -1.0],
        [0.0, -1.0, 0.0, 0.0, 0.0, 1.0],
    ];
    let e = Mat::from_fn(6, 6, |i, j| e_rows[i][j]);
    let f_rows = [
        [0.0, -1.0, -1.0, 0.0, 0.0, 0.0],
        [1.0, 2.0 * h, -2.0 * h, 0.0, h, -h],
        [1.0, -2.0 * h, 2.0 * h, 0.0, -h, h],
        [0.0, 0.0, 0.0, 0.0, -1.0, -1.0],
        [0.0, h, -h, 1.0, 2.0 * h, -2.0 * h],
        [0.0, -h, h, 1.0, -2.0 * h, 2.0 * h],
    ];
    let f = Mat::from_fn(6, 6, |i, j| f_rows[i][j]);
    let h_rows = [
        [0.0, 0.0, mu, 0.0],
        [-h, 0.0, 0.0, 0.0],
        [h, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, mu],
        [0.0, -h, 0.0, 0.0],
        [0.0, h, 0.0, 0.0],
    ];
    let hm = Mat::from_fn(6, 4, |i, j| h_rows[i][j]);
    let dvec = vec![-g * h2, -g * h, 0.0, 0.0, 0.0, 0.0];
    let c = vec![0.0, -h * g, h * g, 0.0, -h * g, h * g];
    Lcs::new(a, bm, d, dvec, e, f, hm, c, Some(h)).unwrap()
}

/// Finger gaiting MPC: Q = diag(6000, 10, …), R = I, Q_N = Q, N = 10, x^d = 0, and the
/// §3.2 bounds 1 ≤ p1 ≤ 3, 3 ≤ p2 ≤ 5 (k ≥ 1), 0 ≤ n_i ≤ 1e4 when `bounded`.
pub fn finger_problem(bounded: bool) -> C3Problem {
    use c3_admm::{BoundTarget, LinearBound};
    let q = diag(&[6000.0, 10.0, 10.0, 10.0, 10.0, 10.0]);
    let r = diag(&[1.0; 4]);
    let costs = C3Costs::uniform(q.clone(), r, q, 10, 1.0).unwrap();
    let p = C3Problem::new(vec![finger_lcs(0.1)], costs).unwrap();
    if !bounded {
        return p;
    }
    p.with_bounds(vec![
        LinearBound::entry(BoundTarget::State, 6, 2, 1.0, 3.0),
        LinearBound::entry(BoundTarget::State, 6, 4, 3.0, 5.0),
        LinearBound::entry(BoundTarget::Input, 4, 2, 0.0, 1e4),
        LinearBound::entry(BoundTarget::Input, 4, 3, 0.0, 1e4),
    ])
    .unwrap()
}

/// §3.2 ADMM settings: G = I, U = blkdiag(1000 I, I, I), 10 iterations, ρ_s = 1.2.
pub fn finger_options() -> C3Options {
    C3Options {
        admm_iter: 10,
        rho_scale: 1.2,
        g: BlockWeights::scalars(1.0, 1.0, 1.0, 1.0),
        u: BlockWeights::scalars(1000.0, 1.0, 1.0, 1.0),
        scale_lcs: false,
        ..C3Options::default()
    }
}

/// The projection problems of `data/<file>` with their recorded exact optima.
pub fn load_projections(file: &str) -> Vec<(ProjectionProblem, f64)> {
    let path = format!("{}/../../data/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(path).expect("public data");
    let values: Vec<serde_json::Value> = serde_json::from_str(&text).expect("json");
    values
        .into_iter()
        .map(|v| {
            let recorded = v["exact_objective"].as_f64().expect("exact_objective");
            (serde_json::from_value(v).expect("projection problem"), recorded)
        })
        .collect()
}

/// The exact projection optimum by bnb-miqp's complementarity branch and bound.
pub fn exact_optimum(p: &ProjectionProblem) -> f64 {
    exact_projection(p).0
}

/// The exact projection optimum and max(λ, w) at its point: (+∞, −∞) without a proven
/// optimum (an infeasible or failed search).
pub fn exact_projection(p: &ProjectionProblem) -> (f64, f64) {
    let mut solver =
        CcSolver::new(&p.setup().cc_problem(), BnbSettings::default()).expect("B&B setup");
    let sol = solver.solve(p.z()).expect("B&B");
    if sol.status != BnbStatus::Optimal {
        return (f64::INFINITY, f64::NEG_INFINITY);
    }
    let (n_x, nl) = (p.setup().dims.n_x, p.setup().dims.n_lambda);
    let largest = if sol.v.iter().all(|v| v.is_finite()) {
        let w = p.setup().slack(&sol.v);
        sol.v[n_x..n_x + nl].iter().chain(&w).fold(f64::NEG_INFINITY, |a, &v| a.max(v))
    } else {
        f64::NEG_INFINITY
    };
    (sol.objective, largest)
}

/// A seeded random projection with dense rows (every clique is all the variables): E, F, H and
/// c uniform in [−2, 2), U diagonal in [0.5, 5), z uniform in [−3, 3).
pub fn random_dense_projection(
    rng: &mut rand::rngs::StdRng,
    n_x: usize,
    nl: usize,
    n_u: usize,
) -> ProjectionProblem {
    use rand::Rng;
    let nz = n_x + nl + n_u;
    let mat = |rng: &mut rand::rngs::StdRng, r: usize, c: usize| -> Vec<Vec<f64>> {
        (0..r).map(|_| (0..c).map(|_| rng.random_range(-2.0..2.0)).collect()).collect()
    };
    let (e, f, h) = (mat(rng, nl, n_x), mat(rng, nl, nl), mat(rng, nl, n_u));
    let c: Vec<f64> = (0..nl).map(|_| rng.random_range(-2.0..2.0)).collect();
    let u: Vec<Vec<f64>> = (0..nz)
        .map(|i| (0..nz).map(|j| if i == j { rng.random_range(0.5..5.0) } else { 0.0 }).collect())
        .collect();
    let z: Vec<f64> = (0..nz).map(|_| rng.random_range(-3.0..3.0)).collect();
    let json = serde_json::json!({"n_x": n_x, "n_lambda": nl, "n_u": n_u,
        "E": e, "F": f, "H": h, "c": c, "U": u, "z": z});
    serde_json::from_value(json).expect("valid problem")
}
