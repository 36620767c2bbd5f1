//! Proposition 2 with the binaries s projected out, solved as a smaller SDP whose solution
//! is completed to one of Proposition 2's own SDP.
//!
//! In Proposition 2's order-1 relaxation each sᵢ meets only the constant monomial (the rows
//! Msᵢ − wᵢ ≥ 0 and M(1 − sᵢ) − λᵢ ≥ 0 are linear) and its own square (sᵢ² − sᵢ = 0); the
//! entries X[sᵢ][·] beyond those appear in no row and not in the objective. The specified
//! pattern, the clique {1, v} (v the POP's variables) plus the edges {1, sᵢ}, is chordal with
//! separators {1}, so (Grone et al.) a partial matrix on it has a PSD completion exactly when
//! the v block and every [[1, aᵢ], [aᵢ, aᵢ]] (aᵢ = L(sᵢ)) are PSD, i.e. 0 ≤ aᵢ ≤ 1. An
//! aᵢ ∈ [0, 1] with Maᵢ ≥ wᵢ and M(1 − aᵢ) ≥ λᵢ exists exactly when wᵢ ≥ 0, λᵢ ≥ 0 and
//! λᵢ + wᵢ ≤ M (Fourier–Motzkin on aᵢ). So the SDP over [1, v] with the rows wᵢ ≥ 0,
//! λᵢ ≥ 0 and M − λᵢ − wᵢ ≥ 0 has Proposition 2's value, and each of its solutions
//! completes to one of Proposition 2's:
//!
//! - primal: aᵢ in the middle of its interval and the max-determinant completion across
//!   the separator {1}, X[s][s] = aaᵀ + diag(a − a²), X[s][v] = a·L(v)ᵀ;
//! - dual: the row M − λᵢ − wᵢ ≥ 0 is the sum of Proposition 2's two big-M rows of pair i,
//!   so both take its multiplier (their s terms cancel), the rows sᵢ² − sᵢ = 0 take 0, and
//!   the dual slack is the smaller one's with zero s rows and columns. The dual objective is
//!   unchanged, and the certified bound is computed on Proposition 2's SDP as before.
//!
//! The caps λᵢ + wᵢ ≤ M are generated lazily: the SDP without them (the Shor relaxation of
//! the projection with complementarity dropped) is solved first, and if its first moments
//! satisfy every cap its solution is feasible, hence optimal, for the SDP with them (the
//! caps' multipliers are 0). With M = 1000 on pivoting no cap was ever violated; a violated
//! one makes the SDP with all caps be solved.
//!
//! The completed solution is re-evaluated on Proposition 2's SDP, so the reported residuals
//! are that SDP's.

use faer::Mat;
use moment_relax::{
    ConstraintOrigin, InequalitySource, Relaxation, SdpProblem, SdpSolution, SdpStatus,
};

use super::ProjectionSetup;
use super::relax::{self, Space};

/// A cap λᵢ + wᵢ ≤ M counts as satisfied up to this fraction of M (the first moments carry
/// the IPM's residuals).
const CAP_TOL: f64 = 1e-9;

/// The smaller SDP, with or without the caps, and how its multipliers map to
/// Proposition 2's rows.
#[derive(Debug, Clone)]
pub(crate) struct Eliminated {
    /// The relaxation over [1, v] (its C is re-lifted per target).
    pub(crate) relaxation: Relaxation,
    /// Its SDP (C of z = 0).
    pub(crate) sdp: SdpProblem,
    /// Per row of Proposition 2's SDP, the row of `sdp` whose multiplier it takes (`None`:
    /// the rows sᵢ² − sᵢ = 0, whose multiplier is 0).
    y_map: Vec<Option<usize>>,
    n_lambda: usize,
}

impl Eliminated {
    /// Builds the smaller relaxation, with or without the caps, in `space` (its offset must
    /// be 0: no s) for Proposition 2's relaxation `prop2` (built by `relax::miqp_pop` in the
    /// same variables after n_λ leading s). `None` if a row of `prop2` is not one of those
    /// this module knows how to map (nothing is eliminated then).
    pub(crate) fn new(
        setup: &ProjectionSetup,
        space: Space<'_>,
        prop2: &Relaxation,
        z: &[f64],
        caps: bool,
    ) -> Option<Self> {
        let nl = setup.dims.n_lambda;
        let pop = relax::miqp_eliminated_pop(setup, space, z, caps);
        let relaxation = Relaxation::new(&pop, 1).ok()?;
        // Rows of the smaller SDP by origin: the normalization and inequality j
        // (wᵢ: j = i, λᵢ: j = n_λ + i, the cap: j = 2n_λ + i).
        let mut norm = None;
        let mut ineq = vec![None; 3 * nl];
        for (k, o) in relaxation.origins().iter().enumerate() {
            match o {
                ConstraintOrigin::Normalization => norm = Some(k),
                ConstraintOrigin::Inequality { source: InequalitySource::Pop(j) } => {
                    *ineq.get_mut(*j)? = Some(k);
                }
                _ => return None,
            }
        }
        // Proposition 2's inequalities (`relax::miqp_pop`): Msᵢ − wᵢ, wᵢ, M(1 − sᵢ) − λᵢ,
        // λᵢ, in blocks of n_λ; its equalities are sᵢ² − sᵢ.
        let mut y_map = Vec::with_capacity(prop2.origins().len());
        for o in prop2.origins() {
            y_map.push(match o {
                ConstraintOrigin::Normalization => Some(norm?),
                ConstraintOrigin::Inequality { source: InequalitySource::Pop(j) } => {
                    let (block, i) = (j / nl.max(1), j % nl.max(1));
                    match block {
                        0 | 2 if caps => Some(ineq[2 * nl + i]?),
                        0 | 2 => None,
                        1 => Some(ineq[i]?),
                        3 => Some(ineq[nl + i]?),
                        _ => return None,
                    }
                }
                ConstraintOrigin::Equality { .. } => None,
                _ => return None,
            });
        }
        let sdp = relaxation.sdp().clone();
        if sdp.blocks.len() != 1 || sdp.n_nonneg + sdp.n_free != 0 {
            return None;
        }
        Some(Self { relaxation, sdp, y_map, n_lambda: nl })
    }

    /// Proposition 2's multipliers from the smaller SDP's `y`.
    fn map_y(&self, y: &[f64]) -> Vec<f64> {
        self.y_map.iter().map(|k| k.and_then(|k| y.get(k).copied()).unwrap_or(0.0)).collect()
    }

    /// Whether the first moments of `small` (a solution of this SDP) satisfy every cap
    /// λᵢ + wᵢ ≤ M to [`CAP_TOL`]·M.
    pub(crate) fn caps_hold(
        &self,
        setup: &ProjectionSetup,
        space: Space<'_>,
        small: &SdpSolution,
    ) -> bool {
        let Some(moments) = first_moments(small) else { return false };
        let m = setup.big_m;
        (0..self.n_lambda).all(|i| {
            space.lambda(i).eval(&moments) + space.w(setup, i).eval(&moments) <= m * (1.0 + CAP_TOL)
        })
    }

    /// Proposition 2's solution from one of the smaller SDP (`space` as in [`Self::new`]),
    /// evaluated on `prop2_sdp` (Proposition 2's SDP for the same target).
    pub(crate) fn complete(
        &self,
        setup: &ProjectionSetup,
        space: Space<'_>,
        prop2_sdp: &SdpProblem,
        small: SdpSolution,
    ) -> SdpSolution {
        let nl = self.n_lambda;
        let m = setup.big_m;
        let (Some(x), Some(moments)) = (small.x_blocks.first(), first_moments(&small)) else {
            // No moment block to complete: keep the multipliers (they still bound), fail.
            let y = self.map_y(&small.y);
            return SdpSolution {
                status: SdpStatus::Failed,
                x_blocks: Vec::new(),
                s_blocks: Vec::new(),
                y,
                ..small
            };
        };
        let n = x.nrows();
        let x00 = x[(0, 0)];
        let a: Vec<f64> = (0..nl)
            .map(|i| {
                let lam = space.lambda(i).eval(&moments);
                let w = space.w(setup, i).eval(&moments);
                let lo = (w / m).max(0.0);
                let hi = (1.0 - lam / m).min(1.0);
                (0.5 * (lo + hi)).clamp(0.0, 1.0)
            })
            .collect();
        // Y over [1, s, v].
        let side = 1 + nl + (n - 1);
        let at = |j: usize| if j == 0 { 0 } else { nl + j };
        let mut y = Mat::<f64>::zeros(side, side);
        for j in 0..n {
            for i in 0..n {
                y[(at(i), at(j))] = x[(i, j)];
            }
        }
        for p in 0..nl {
            let sp = 1 + p;
            y[(0, sp)] = x00 * a[p];
            y[(sp, 0)] = x00 * a[p];
            for q in 0..nl {
                let d = if p == q { a[p] - a[p] * a[p] } else { 0.0 };
                y[(sp, 1 + q)] = x00 * (a[p] * a[q] + d);
            }
            for j in 1..n {
                y[(sp, at(j))] = a[p] * x[(j, 0)];
                y[(at(j), sp)] = a[p] * x[(j, 0)];
            }
        }
        let mut s = Mat::<f64>::zeros(side, side);
        if let Some(sx) = small.s_blocks.first() {
            for j in 0..n {
                for i in 0..n {
                    s[(at(i), at(j))] = sx[(i, j)];
                }
            }
        }
        let mut out =
            SdpSolution { x_blocks: vec![y], s_blocks: vec![s], y: self.map_y(&small.y), ..small };
        // The lifted point is built at Proposition 2's shapes; were it not, its figures would
        // be the small problem's, so it is not reported as solved.
        if out.evaluate(prop2_sdp).is_err() {
            out.status = SdpStatus::Failed;
        }
        out
    }
}

/// L(v) = X[v][0]/X[0][0] of the moment block.
fn first_moments(sol: &SdpSolution) -> Option<Vec<f64>> {
    let x = sol.x_blocks.first()?;
    let x00 = x[(0, 0)];
    let scale = if x00 > 0.0 { x00 } else { 1.0 };
    Some((1..x.nrows()).map(|j| x[(j, 0)] / scale).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::projection::sdp::relax::Layout;
    use faer::Side;
    use lcs_model::Dims;
    use moment_relax::{NativeIpm, SdpSolver};

    /// A small projection with a big-M of 3, low enough for some caps to bind.
    fn setup() -> ProjectionSetup {
        let dims = Dims { n_x: 3, n_lambda: 4, n_u: 2 };
        let e = Mat::from_fn(4, 3, |i, j| ((i * 5 + j * 3) % 7) as f64 * 0.3 - 0.8);
        let h = Mat::from_fn(4, 2, |i, j| ((i + 3 * j) % 4) as f64 * 0.5 - 0.6);
        let f = Mat::from_fn(4, 4, |i, j| if i == j { 1.5 } else { 0.2 * (i as f64 - j as f64) });
        let nz = dims.n_z();
        let u = Mat::from_fn(nz, nz, |i, j| if i == j { 1.0 + 0.3 * i as f64 } else { 0.0 });
        ProjectionSetup::new(dims, e, f, h, vec![0.4, -1.2, 0.9, -2.5], u, false, 3.0).unwrap()
    }

    #[test]
    fn the_completed_solution_is_a_psd_solution_of_proposition_2() {
        let setup = setup();
        let nl = setup.dims.n_lambda;
        let z: Vec<f64> = (0..setup.dims.n_z()).map(|j| 2.0 * (j as f64 * 0.7).sin()).collect();
        let prop2_space = Space::Original(Layout { dims: setup.dims, offset: nl });
        let prop2 = Relaxation::new(&relax::miqp_pop(&setup, prop2_space, &z), 1).unwrap();
        let direct = NativeIpm::default().solve(prop2.sdp()).unwrap();
        assert_eq!(direct.status, SdpStatus::Optimal);
        let small_space = Space::Original(Layout { dims: setup.dims, offset: 0 });
        for caps in [false, true] {
            let el = Eliminated::new(&setup, small_space, &prop2, &z, caps).unwrap();
            let small = NativeIpm::default().solve(&el.sdp).unwrap();
            assert_eq!(small.status, SdpStatus::Optimal);
            let (value, held) = (small.primal_objective, el.caps_hold(&setup, small_space, &small));
            if !caps {
                // The caps matter here: without them the first moments violate one (and
                // the projection would go on to solve the SDP with them).
                assert!(!held, "this target must violate a cap (M = 3)");
                assert!(value < direct.primal_objective - 1e-6);
                continue;
            }
            let full = el.complete(&setup, small_space, prop2.sdp(), small);
            let r = full.residuals;
            assert!(r.primal < 1e-7 && r.dual < 1e-7, "{r:?}");
            assert!((full.primal_objective - value).abs() < 1e-9 * (1.0 + value.abs()));
            assert!((value - direct.primal_objective).abs() < 1e-6 * (1.0 + value.abs()));
            let y = &full.x_blocks[0];
            let eig = y.self_adjoint_eigen(Side::Lower).unwrap();
            let s = eig.S();
            let (lo, hi) = (s[0], s[y.nrows() - 1]);
            assert!(lo >= -1e-9 * hi, "λ_min {lo} of the completed Y (λ_max {hi})");
            for i in 1..=nl {
                assert!((y[(i, i)] - y[(0, i)]).abs() < 1e-12, "sᵢ² = sᵢ");
            }
        }
    }
}
