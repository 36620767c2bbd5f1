//! Rounding a relaxation's estimate to a complementary point: choose a mode, solve its QP.
//!
//! A mode says, per pair, which of λᵢ and wᵢ is held at zero. For a fixed mode the
//! projection is the strictly convex QP
//!
//! ```text
//! minimize (δ − z)ᵀU(δ − z)  s.t.  λᵢ = 0, wᵢ ≥ 0 (i ∈ Z)   wᵢ = 0, λᵢ ≥ 0 (i ∉ Z)
//! ```
//!
//! solved by `bnb-miqp`'s [`DenseQp`]. Its optimum is complementary by construction, so its
//! value ρ̂ is a true upper bound on the projection's optimum. When the chosen mode's QP is
//! infeasible the search visits the modes at Hamming distance 1, then 2, … (up to a limit),
//! flipping the least confident pairs first (confidence = |λ̂ᵢ − ŵᵢ| / (1 + |λ̂ᵢ| + |ŵᵢ|));
//! if none is feasible, the exact branch and bound ([`CcSolver`]) is the last resort, and the
//! report says so.

use bnb_miqp::{
    BnbSettings, BnbStatus, CcProblem, CcSolver, DenseQp, PairSide, QpProblem, QpSettings, QpStatus,
};
use faer::Mat;

use super::ProjectionSetup;

/// The outcome of rounding.
#[derive(Debug, Clone)]
pub(crate) struct Rounded {
    /// δ̂ over (x, λ, u).
    pub(crate) delta: Vec<f64>,
    /// ρ̂ = (δ̂ − z)ᵀU(δ̂ − z).
    pub(crate) objective: f64,
    /// Per pair: true when λᵢ is the zero side.
    pub(crate) lambda_zero: Vec<bool>,
    /// Hamming distance of the accepted mode from the first candidate's mode.
    pub(crate) hamming: usize,
    /// Mode QPs solved.
    pub(crate) qps: usize,
    /// Whether the exact B&B produced δ̂.
    pub(crate) exact_fallback: bool,
}

/// Fixed data of the mode QPs of one knot.
#[derive(Debug, Clone)]
pub(crate) struct ModeRounder {
    n_x: usize,
    nz: usize,
    nl: usize,
    /// 2U.
    p: Mat<f64>,
    u: Mat<f64>,
    /// Rows [λ ≥ 0; w ≥ 0] as A δ + b ≥ 0.
    a: Mat<f64>,
    b: Vec<f64>,
    feas_tol: f64,
    max_flips: usize,
    max_qps: usize,
    exact_fallback: bool,
    bnb: BnbSettings,
    exact: Option<CcSolver>,
    exact_infeasible: bool,
    /// The QP solvers of the last accepted modes, most recent first (a knot's projections
    /// mostly land in a few modes, and a solver only needs the new linear term).
    mode_qps: Vec<(Vec<bool>, DenseQp)>,
}

/// Accepted modes whose QP solver [`ModeRounder`] keeps.
const MODE_QP_CACHE: usize = 4;

impl ModeRounder {
    pub(crate) fn new(
        setup: &ProjectionSetup,
        feas_tol: f64,
        max_flips: usize,
        max_qps: usize,
        exact_fallback: bool,
    ) -> Self {
        let nz = setup.dims.n_z();
        let nl = setup.dims.n_lambda;
        let (a, b, _) = setup.complementarity_rows();
        let u = Mat::from_fn(nz, nz, |i, j| 0.5 * (setup.u[(i, j)] + setup.u[(j, i)]));
        let p = Mat::from_fn(nz, nz, |i, j| 2.0 * u[(i, j)]);
        Self {
            n_x: setup.dims.n_x,
            nz,
            nl,
            p,
            u,
            a,
            b,
            feas_tol,
            max_flips,
            max_qps,
            exact_fallback,
            bnb: BnbSettings::default(),
            exact: None,
            exact_infeasible: false,
            mode_qps: Vec::new(),
        }
    }

    /// The mode suggested by a point over (x, λ, u): λᵢ = 0 when λ̂ᵢ ≤ ŵᵢ, and the
    /// per-pair confidence.
    pub(crate) fn mode_of(&self, setup: &ProjectionSetup, point: &[f64]) -> (Vec<bool>, Vec<f64>) {
        let n_x = setup.dims.n_x;
        let w = setup.slack(point);
        let lam = &point[n_x..n_x + self.nl];
        let mode = lam.iter().zip(&w).map(|(l, w)| l <= w).collect();
        let conf =
            lam.iter().zip(&w).map(|(l, w)| (l - w).abs() / (1.0 + l.abs() + w.abs())).collect();
        (mode, conf)
    }

    /// (δ − z)ᵀU(δ − z).
    pub(crate) fn objective(&self, delta: &[f64], z: &[f64]) -> f64 {
        let mut s = 0.0;
        for j in 0..self.nz {
            let dj = delta[j] - z[j];
            for i in 0..self.nz {
                s += (delta[i] - z[i]) * self.u[(i, j)] * dj;
            }
        }
        s
    }

    /// The mode's QP: `Some(δ)` when it is feasible and δ is complementary and feasible to
    /// `feas_tol`.
    pub(crate) fn solve_mode(&mut self, z: &[f64], lambda_zero: &[bool]) -> Option<Vec<f64>> {
        let (nz, nl) = (self.nz, self.nl);
        let uz: Vec<f64> = (0..nz).map(|i| (0..nz).map(|j| self.u[(i, j)] * z[j]).sum()).collect();
        let q: Vec<f64> = uz.iter().map(|v| -2.0 * v).collect();
        if let Some(k) = self.mode_qps.iter().position(|(m, _)| m == lambda_zero) {
            // A cold start, so the answer is the one a fresh solver gives.
            let (_, solver) = &mut self.mode_qps[k];
            solver.set_q(&q).ok()?;
            solver.set_working_set(&[]).ok()?;
            let delta = self.finish_mode(lambda_zero, k)?;
            let entry = self.mode_qps.remove(k);
            self.mode_qps.insert(0, entry);
            return Some(delta);
        }
        // Row i of A is λᵢ ≥ 0, row n_λ + i is wᵢ ≥ 0.
        let eq: Vec<usize> = (0..nl).map(|i| if lambda_zero[i] { i } else { nl + i }).collect();
        let ineq: Vec<usize> = (0..nl).map(|i| if lambda_zero[i] { nl + i } else { i }).collect();
        let pick = |rows: &[usize]| Mat::from_fn(rows.len(), nz, |r, j| self.a[(rows[r], j)]);
        let rhs = |rows: &[usize]| rows.iter().map(|&r| -self.b[r]).collect::<Vec<f64>>();
        let qp = QpProblem {
            p: self.p.clone(),
            q,
            a_ineq: pick(&ineq),
            b_ineq: rhs(&ineq),
            a_eq: pick(&eq),
            b_eq: rhs(&eq),
        };
        let settings = QpSettings { feas_tol: self.feas_tol, ..QpSettings::default() };
        let solver = DenseQp::new(&qp, settings).ok()?;
        self.mode_qps.insert(0, (lambda_zero.to_vec(), solver));
        let delta = self.finish_mode(lambda_zero, 0);
        if delta.is_none() {
            self.mode_qps.remove(0);
        }
        self.mode_qps.truncate(MODE_QP_CACHE);
        delta
    }

    /// Solves the cached mode QP `k` and checks its point.
    fn finish_mode(&mut self, lambda_zero: &[bool], k: usize) -> Option<Vec<f64>> {
        let sol = self.mode_qps[k].1.solve();
        if sol.status != QpStatus::Optimal {
            return None;
        }
        let mut delta = sol.x.clone();
        // λᵢ = 0 is a coordinate: make it exact so the pair's product is exactly 0.
        for i in 0..self.nl {
            if lambda_zero[i] {
                delta[self.n_x + i] = 0.0;
            }
        }
        self.accept(&delta).then_some(delta)
    }

    fn accept(&self, delta: &[f64]) -> bool {
        if delta.iter().any(|v| !v.is_finite()) {
            return false;
        }
        let nl = self.nl;
        let r: Vec<f64> = (0..2 * nl).map(|k| self.b[k] + row_dot(&self.a, k, delta)).collect();
        (0..nl).all(|i| {
            (r[i] * r[nl + i]).abs() <= self.feas_tol
                && r[i] >= -self.feas_tol
                && r[nl + i] >= -self.feas_tol
        })
    }

    /// Rounds: tries each candidate mode (the best feasible one wins), then the Hamming
    /// search around the first candidate, then (if enabled) the exact B&B. `None` when no
    /// complementary point was found.
    pub(crate) fn round(
        &mut self,
        z: &[f64],
        candidates: &[(Vec<bool>, Vec<f64>)],
    ) -> Option<Rounded> {
        self.exact_infeasible = false;
        let mut qps = 0;
        let mut best: Option<Rounded> = None;
        let mut tried: Vec<Vec<bool>> = Vec::new();
        for (mode, _) in candidates {
            if tried.contains(mode) {
                continue;
            }
            tried.push(mode.clone());
            qps += 1;
            if let Some(delta) = self.solve_mode(z, mode) {
                let obj = self.objective(&delta, z);
                if best.as_ref().is_none_or(|b| obj < b.objective) {
                    best = Some(Rounded {
                        delta,
                        objective: obj,
                        lambda_zero: mode.clone(),
                        hamming: 0,
                        qps: 0,
                        exact_fallback: false,
                    });
                }
            }
        }
        if best.is_none()
            && let Some((mode0, conf)) = candidates.first()
        {
            best = self.hamming_search(z, mode0, conf, &mut qps);
        }
        if best.is_none() && self.exact_fallback {
            best = self.exact(z);
        }
        best.map(|mut b| {
            b.qps = qps;
            b
        })
    }

    /// Whether the last [`Self::round`] ended with the exact B&B proving that no
    /// complementary point exists.
    pub(crate) fn exact_proved_infeasible(&self) -> bool {
        self.exact_infeasible
    }

    fn hamming_search(
        &mut self,
        z: &[f64],
        mode0: &[bool],
        conf: &[f64],
        qps: &mut usize,
    ) -> Option<Rounded> {
        let nl = self.nl;
        let mut order: Vec<usize> = (0..nl).collect();
        order.sort_by(|&a, &b| conf[a].total_cmp(&conf[b]));
        for k in 1..=self.max_flips.min(nl) {
            // Subsets of size k of the pairs, as index lists into `order`, by increasing
            // total confidence.
            let mut subsets = combinations(nl, k);
            subsets.sort_by(|s, t| {
                let cs: f64 = s.iter().map(|&i| conf[order[i]]).sum();
                let ct: f64 = t.iter().map(|&i| conf[order[i]]).sum();
                cs.total_cmp(&ct)
            });
            for s in subsets {
                if *qps >= self.max_qps {
                    return None;
                }
                let mut mode = mode0.to_vec();
                for &i in &s {
                    mode[order[i]] = !mode[order[i]];
                }
                *qps += 1;
                if let Some(delta) = self.solve_mode(z, &mode) {
                    let objective = self.objective(&delta, z);
                    return Some(Rounded {
                        delta,
                        objective,
                        lambda_zero: mode,
                        hamming: k,
                        qps: 0,
                        exact_fallback: false,
                    });
                }
            }
        }
        None
    }

    fn exact(&mut self, z: &[f64]) -> Option<Rounded> {
        if self.exact.is_none() {
            let problem = CcProblem {
                u: self.u.clone(),
                a: self.a.clone(),
                b: self.b.clone(),
                pairs: (0..self.nl).map(|i| (i, self.nl + i)).collect(),
            };
            self.exact = CcSolver::new(&problem, self.bnb.clone()).ok();
        }
        let sol = self.exact.as_mut()?.solve(z).ok()?;
        self.exact_infeasible = sol.status == BnbStatus::Infeasible;
        let mut delta = sol.v.clone();
        let mode: Vec<bool> = sol.mode.iter().map(|s| *s != PairSide::SecondZero).collect();
        if !delta.iter().all(|v| v.is_finite()) {
            return None;
        }
        if !self.accept(&delta) {
            // The B&B's point is complementary to its relative tolerance: with multipliers
            // in the hundreds a residual wᵢ of 1e-9 already gives a product above the
            // absolute feas_tol. Its mode's QP holds λᵢ = 0 exactly and wᵢ = 0 refined.
            delta = self.solve_mode(z, &mode)?;
        }
        let objective = self.objective(&delta, z);
        let lambda_zero = (0..self.nl)
            .map(|i| {
                delta[self.n_x + i] <= self.b[self.nl + i] + row_dot(&self.a, self.nl + i, &delta)
            })
            .collect();
        Some(Rounded { delta, objective, lambda_zero, hamming: 0, qps: 0, exact_fallback: true })
    }
}

fn row_dot(a: &Mat<f64>, k: usize, v: &[f64]) -> f64 {
    (0..a.ncols()).map(|j| a[(k, j)] * v[j]).sum()
}

/// All k-subsets of 0..n in lexicographic order.
fn combinations(n: usize, k: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    let mut cur = Vec::with_capacity(k);
    fn rec(start: usize, n: usize, k: usize, cur: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
        if cur.len() == k {
            out.push(cur.clone());
            return;
        }
        for i in start..n {
            cur.push(i);
            rec(i + 1, n, k, cur, out);
            cur.pop();
        }
    }
    rec(0, n, k, &mut cur, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use lcs_model::Dims;

    /// w = λ − 1 per pair (F = I, c = −1): λᵢ = 0 leaves wᵢ = −1, so the only feasible mode
    /// is w = 0 on both pairs, at Hamming distance 2 from "λ = 0 on both".
    fn setup() -> ProjectionSetup {
        let dims = Dims { n_x: 1, n_lambda: 2, n_u: 0 };
        ProjectionSetup::new(
            dims,
            Mat::zeros(2, 1),
            Mat::<f64>::identity(2, 2),
            Mat::zeros(2, 0),
            vec![-1.0, -1.0],
            Mat::<f64>::identity(3, 3),
            false,
            1000.0,
        )
        .expect("setup")
    }

    #[test]
    fn hamming_search_reaches_the_only_feasible_mode() {
        let s = setup();
        let mut r = ModeRounder::new(&s, 1e-9, 2, 64, false);
        let z = [0.5, 0.0, 0.0];
        // The target's own mode is the feasible one (w = −1 < λ = 0); start from the other.
        assert_eq!(r.mode_of(&s, &z).0, vec![false, false]);
        let cand = (vec![true, true], vec![0.1, 0.2]);
        let out = r.round(&z, &[cand]).expect("a feasible mode exists");
        assert_eq!(out.lambda_zero, vec![false, false]);
        assert_eq!((out.hamming, out.exact_fallback), (2, false));
        // 1 candidate + 2 modes at distance 1 + 1 at distance 2.
        assert_eq!(out.qps, 4);
        for (a, b) in out.delta.iter().zip([0.5, 1.0, 1.0]) {
            assert!((a - b).abs() < 1e-12);
        }
        assert!((out.objective - 2.0).abs() < 1e-12);
    }

    #[test]
    fn exact_fallback_runs_when_the_search_is_too_short() {
        let s = setup();
        let z = [0.5, 0.0, 0.0];
        let mut r = ModeRounder::new(&s, 1e-9, 1, 64, true);
        let cand = (vec![true, true], vec![0.1, 0.2]);
        let out = r.round(&z, std::slice::from_ref(&cand)).expect("the B&B finds it");
        assert!(out.exact_fallback);
        assert!((out.objective - 2.0).abs() < 1e-9);
        let mut off = ModeRounder::new(&s, 1e-9, 1, 64, false);
        assert!(off.round(&z, &[cand]).is_none());
        assert!(!off.exact_proved_infeasible());
    }
}
