//! Pivoting: a planar box pushed by two fingers and pivoted about its corner on the ground
//! (ICRA 2022 C3 example; `c3-reference-notes.md` §3.3).
//!
//! State `x = (x, ẋ, y, ẏ, θ, θ̇, p1, ṗ1, p2, ṗ2)`, input `u = (a1, a2, n1, n2)` (finger
//! accelerations along the faces, finger normal forces), contact forces
//! `λ = (γ1, t1+, t1−, γ2, t2+, t2−, γg, tg+, tg−, ng)` (Stewart–Trinkle slack and ± tangential
//! force per finger, then the ground corner with its normal force).
//!
//! The local LCS depends on the state through `sin θ`, `cos θ` and the finger positions
//! `p1, p2`; it does not depend on `u`. The same matrices serve every knot of the horizon.

use faer::Mat;
use lcs_model::matrix::check_vec;
use lcs_model::{ContactModel, Dims, Lcs, LcsError};
use serde::{Deserialize, Serialize};

use crate::error::{ScenarioError, check_param};

/// Number of states of the pivoting model.
pub const N_X: usize = 10;
/// Number of contact-force variables.
pub const N_LAMBDA: usize = 10;
/// Number of inputs.
pub const N_U: usize = 4;

/// The time step of the MPC model in the reference code (10 plant steps).
pub const MPC_DT: f64 = 0.01;
/// The time step of the simulated plant in the reference code.
pub const PLANT_DT: f64 = 1e-3;

/// Which value the entry `D[3][4]` (row `ẏ`, column `t2+`) takes.
///
/// Every other entry of the velocity rows of `D` is `Δ·(…)`, and the position rows are
/// `Δ²·(…)`. The reference code (`evaluate_system.py`, `system_matrices.txt`) writes
/// `Δ²·sin θ` in this one velocity entry, which is almost certainly a typo for `Δ·sin θ`: with
/// it the tangential force of finger 2 changes `y` by `Δ²` but `ẏ` by `Δ²` too, instead of by
/// `Δ`. It is kept by default so that the model equals the reference matrices entry for entry.
///
/// It matters in closed loop: at the report's friction (μ3 = 1) C3 with the exact MIQP
/// projection meets the pivoting criterion on 14 of 20 noise seeds with the reference entry
/// and on 20 of 20 with [`D34Entry::Corrected`] (`docs/scenarios.md`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum D34Entry {
    /// `D[3][4] = Δ²·sin θ`, exactly as the reference code.
    #[default]
    Reference,
    /// `D[3][4] = Δ·sin θ`, the physically consistent value.
    Corrected,
}

/// Physical parameters of the pivoting model; the serde names are the ones of `--params`
/// files (`mu1`, `mu2`, `mu3`, `h`, `w`, `m`, `g`, `d34`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PivotingParams {
    /// Friction coefficient of finger 1 (default 0.1).
    pub mu1: f64,
    /// Friction coefficient of finger 2 (default 0.1).
    pub mu2: f64,
    /// Friction coefficient of the ground corner. Default 1, as the report states; the public
    /// reference code uses 0.1 ([`PivotingParams::reference_code`]).
    pub mu3: f64,
    /// Half-height of the box (default 1).
    pub h: f64,
    /// Half-width of the box (default 1).
    pub w: f64,
    /// Mass (default 1).
    pub m: f64,
    /// Gravity (default 9.81).
    pub g: f64,
    /// The `D[3][4]` entry, see [`D34Entry`] (default: as the reference code).
    pub d34: D34Entry,
}

impl Default for PivotingParams {
    fn default() -> Self {
        Self {
            mu1: 0.1,
            mu2: 0.1,
            mu3: 1.0,
            h: 1.0,
            w: 1.0,
            m: 1.0,
            g: 9.81,
            d34: D34Entry::Reference,
        }
    }
}

impl PivotingParams {
    /// The parameters of the public reference code: μ1 = μ2 = μ3 = 0.1.
    pub fn reference_code() -> Self {
        Self { mu3: 0.1, ..Self::default() }
    }

    /// Checks that every parameter is finite, the friction coefficients are ≥ 0 and
    /// `h, w, m` are positive.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        for (name, v) in [("mu1", self.mu1), ("mu2", self.mu2), ("mu3", self.mu3)] {
            crate::error::check_nonneg(name, v)?;
        }
        for (name, v) in [("h", self.h), ("w", self.w), ("m", self.m)] {
            check_param(name, v, true)?;
        }
        check_param("g", self.g, false)
    }

    /// The resting height of the box's centre on its corner, `√(h² + w²)` (the goal `y`).
    pub fn corner_radius(&self) -> f64 {
        self.h.hypot(self.w)
    }
}

/// The pivoting model at a fixed time step `Δ`, re-linearized at each state.
#[derive(Debug, Clone, PartialEq)]
pub struct Pivoting {
    params: PivotingParams,
    dt: f64,
}

impl Pivoting {
    /// A pivoting model with the given parameters and time step `dt` (the MPC uses
    /// [`MPC_DT`], the plant [`PLANT_DT`]).
    pub fn new(params: PivotingParams, dt: f64) -> Result<Self, ScenarioError> {
        params.validate()?;
        check_param("dt", dt, true)?;
        Ok(Self { params, dt })
    }

    /// The physical parameters.
    pub fn params(&self) -> &PivotingParams {
        &self.params
    }

    /// The time step `Δ`.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The same model at another time step.
    pub fn with_dt(&self, dt: f64) -> Result<Self, ScenarioError> {
        Self::new(self.params, dt)
    }

    /// The local LCS at state `x` (length 10, finite). `u` does not enter the matrices.
    pub fn local_lcs(&self, x: &[f64]) -> Result<Lcs, LcsError> {
        check_vec("x", x, N_X)?;
        let p = &self.params;
        let (h, w, m, g) = (p.h, p.w, p.m, p.g);
        let dt = self.dt;
        let dt2 = dt * dt;
        let (s, co) = x[4].sin_cos();
        let r = -(h * h + w * w).sqrt();
        let z = w * s - h * co;
        let (p1, p2) = (x[6], x[8]);
        // Lever arms of the ground corner's tangential and normal forces about the centre.
        let lt = co * w + s * h;
        let ln = s * w - h * co;

        let mut a = Mat::<f64>::identity(N_X, N_X);
        for i in 0..5 {
            a[(2 * i, 2 * i + 1)] = dt;
        }

        let b = rows(
            N_X,
            N_U,
            &[
                [0.0, 0.0, -dt2 * co, dt2 * s].as_slice(),
                &[0.0, 0.0, -dt * co, dt * s],
                &[0.0, 0.0, dt2 * s, dt2 * co],
                &[0.0, 0.0, dt * s, dt * co],
                &[0.0, 0.0, -dt2 * p1, dt2 * p2],
                &[0.0, 0.0, -dt * p1, dt * p2],
                &[dt2, 0.0, 0.0, 0.0],
                &[dt, 0.0, 0.0, 0.0],
                &[0.0, dt2, 0.0, 0.0],
                &[0.0, dt, 0.0, 0.0],
            ],
        );

        let d34 = match p.d34 {
            D34Entry::Reference => dt2 * s,
            D34Entry::Corrected => dt * s,
        };
        let d = rows(
            N_X,
            N_LAMBDA,
            &[
                [0.0, dt2 * s, -dt2 * s, 0.0, -dt2 * co, dt2 * co, 0.0, dt2, -dt2, 0.0].as_slice(),
                &[0.0, dt * s, -dt * s, 0.0, -dt * co, dt * co, 0.0, dt, -dt, 0.0],
                &[0.0, dt2 * co, -dt2 * co, 0.0, dt2 * s, -dt2 * s, 0.0, 0.0, 0.0, dt2],
                &[0.0, dt * co, -dt * co, 0.0, d34, -dt * s, 0.0, 0.0, 0.0, dt],
                &[
                    0.0,
                    -dt2 * h,
                    dt2 * h,
                    0.0,
                    dt2 * w,
                    -dt2 * w,
                    0.0,
                    -dt2 * lt,
                    dt2 * lt,
                    dt2 * ln,
                ],
                &[0.0, -dt * h, dt * h, 0.0, dt * w, -dt * w, 0.0, -dt * lt, dt * lt, dt * ln],
                &[0.0, -dt2, dt2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                &[0.0, -dt, dt, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                &[0.0, 0.0, 0.0, 0.0, -dt2, dt2, 0.0, 0.0, 0.0, 0.0],
                &[0.0, 0.0, 0.0, 0.0, -dt, dt, 0.0, 0.0, 0.0, 0.0],
            ],
        );

        let mut dvec = vec![0.0; N_X];
        dvec[2] = -dt2 * m * g;
        dvec[3] = -dt * m * g;

        let mut e = Mat::<f64>::zeros(N_LAMBDA, N_X);
        e[(1, 7)] = -1.0;
        e[(2, 7)] = 1.0;
        e[(4, 9)] = -1.0;
        e[(5, 9)] = 1.0;
        e[(7, 1)] = -1.0;
        e[(7, 5)] = -r;
        e[(8, 1)] = 1.0;
        e[(8, 5)] = r;
        e[(9, 2)] = 1.0;
        e[(9, 3)] = dt;
        e[(9, 4)] = -h * s + w * co + z;
        e[(9, 5)] = z * dt;

        let mut c = vec![0.0; N_LAMBDA];
        c[9] = -h * co - w * s - dt2 * m * g;

        // Rows 7 and 8: sliding velocity of the ground corner at k+1 (written as the negated
        // bracket of the reference code so that the two rows are visibly opposite).
        let row7 = [
            0.0,
            dt * s - r * dt * h,
            -dt * s + r * dt * h,
            0.0,
            -dt * co + r * dt * w,
            dt * co - dt * r * w,
            -1.0,
            dt - r * dt * co * w - r * dt * s * h,
            -dt + r * dt * co * w + r * dt * s * h,
            s * w * r * dt - h * co * r * dt,
        ];
        let row8 = [
            0.0,
            -dt * s + r * dt * h,
            dt * s - r * dt * h,
            0.0,
            dt * co - r * dt * w,
            -dt * co + r * dt * w,
            -1.0,
            -dt + r * dt * co * w + r * dt * s * h,
            dt - r * dt * co * w - r * dt * s * h,
            -s * w * r * dt + h * co * r * dt,
        ];
        let neg = |v: [f64; 10]| v.map(|a| -a);
        let f = rows(
            N_LAMBDA,
            N_LAMBDA,
            &[
                [0.0, -1.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0].as_slice(),
                &[1.0, dt, -dt, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                &[1.0, -dt, dt, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                &[0.0, 0.0, 0.0, 0.0, -1.0, -1.0, 0.0, 0.0, 0.0, 0.0],
                &[0.0, 0.0, 0.0, 1.0, dt, -dt, 0.0, 0.0, 0.0, 0.0],
                &[0.0, 0.0, 0.0, 1.0, -dt, dt, 0.0, 0.0, 0.0, 0.0],
                &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, -1.0, p.mu3],
                &neg(row7),
                &neg(row8),
                &[
                    0.0,
                    dt2 * co - z * dt2 * h,
                    -dt2 * co + z * dt2 * h,
                    0.0,
                    dt2 * s + z * dt2 * w,
                    -dt2 * s - dt2 * w * z,
                    0.0,
                    -z * dt2 * co * w - z * dt2 * s * h,
                    z * dt2 * co * w + z * dt2 * s * h,
                    dt2 + z * dt2 * s * w - z * h * co * dt2,
                ],
            ],
        );

        let hm = rows(
            N_LAMBDA,
            N_U,
            &[
                [0.0, 0.0, p.mu1, 0.0].as_slice(),
                &[-dt, 0.0, 0.0, 0.0],
                &[dt, 0.0, 0.0, 0.0],
                &[0.0, 0.0, 0.0, p.mu2],
                &[0.0, -dt, 0.0, 0.0],
                &[0.0, dt, 0.0, 0.0],
                &[0.0, 0.0, 0.0, 0.0],
                &[0.0, 0.0, dt * co + r * dt * p1, -dt * s - dt * r * p2],
                &[0.0, 0.0, -dt * co - r * dt * p1, dt * s + dt * r * p2],
                &[0.0, 0.0, dt2 * s - dt2 * p1 * z, dt2 * co + dt2 * p2 * z],
            ],
        );

        Lcs::new(a, b, d, dvec, e, f, hm, c, Some(dt))
    }
}

impl ContactModel for Pivoting {
    fn dims(&self) -> Dims {
        Dims { n_x: N_X, n_lambda: N_LAMBDA, n_u: N_U }
    }

    fn linearize(&self, x: &[f64], u: &[f64]) -> Result<Lcs, LcsError> {
        check_vec("u", u, N_U)?;
        self.local_lcs(x)
    }
}

/// A dense matrix from fixed rows (all of length `ncols`; the callers are literals).
pub(crate) fn rows(nrows: usize, ncols: usize, data: &[&[f64]]) -> Mat<f64> {
    debug_assert_eq!(data.len(), nrows);
    Mat::from_fn(nrows, ncols, |i, j| data[i][j])
}
