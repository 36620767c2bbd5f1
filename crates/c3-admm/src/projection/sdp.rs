//! The SDP projections `sdp-lcp`, `sdp-miqp` and `sdp-tight`: the C3 projection as a
//! polynomial optimization problem, relaxed by `moment-relax` at order 1, solved by its
//! native interior-point method, rounded to a **complementary** point and certified.
//!
//! - `sdp-lcp` is the report's Proposition 1 (X over [1, x, λ, u]; rows w ≥ 0, λ ≥ 0 and
//!   the single summed λᵀw = 0).
//! - `sdp-miqp` is its Proposition 2 (Y over [1, s, x, λ, u]; big-M rows M s ≥ w ≥ 0,
//!   M(1 − s) ≥ λ ≥ 0 and sᵢ² − sᵢ = 0).
//! - `sdp-tight` is ours: per-pair λᵢwᵢ = 0, RLT products of every pair of rows of
//!   {λ ≥ 0, w ≥ 0}, a trust box with its bound products, and partial order-2 moment blocks
//!   per pair (see [`TightOptions`]). The RLT products are generated lazily by default: each
//!   knot keeps the products that carried weight at its previous projection, and violated
//!   ones are added until the moment matrix satisfies them all.
//!
//! The settings ([`SdpSettings`]) are the `sdp` field of [`crate::C3Options`], so they come
//! from the same JSON/TOML files as every other C3 setting.
//!
//! **Typos in the report's matrices** (the tests compare with the corrected versions):
//! (24) prints +½eᵢ in row/column 0 of D₅,ᵢ, which encodes sᵢ² + sᵢ = 0; sᵢ(sᵢ − 1) = 0
//! needs −½eᵢ (and the block (2, 2) is eᵢeᵢᵀ, not "eᵢeᵢᵀI"). (15), (17), (19), (21) and (23)
//! write tr(Dᵢ X) for tr(Dᵢ Y). (16) and (20) label the u-row block under the x column
//! 0_{n_u×n_λ} for 0_{n_u×n_x}. (2) sizes X as 1 + n_λ + n_k + n_u (n_k for n_x) and repeats
//! the δ^λ block row; (11) writes δ^λ sᵀ for δᵘ sᵀ in the last block row. (14) is consistent
//! with Y = [1, s, δ]: its subscripts only list (n_λ + n_x + n_u) in another order. The
//! report writes D₁ and D₃ as upper bounds (tr(D₁Y) ≤ −cᵢ, tr(D₃Y) ≤ M); `moment-relax`
//! states every row as g ≥ 0, so it emits −D₁ with lower bound cᵢ and −D₃ with lower bound
//! −M: the same constraints.
//!
//! **Rounding** (the report's conclusion 5: its SVD rounding stays infeasible): the mode
//! (which of λᵢ, wᵢ is zero) is read from the first moments and from the top eigenvector, the
//! mode's convex QP is solved, and an infeasible mode falls back to a Hamming-ordered search
//! and, last, the exact B&B (see the `sdp_round` module). δ̂ is complementary to `feas_tol`,
//! so ρ̂ is a true upper bound and the reported lower bound f satisfies f ≤ ρ* ≤ ρ̂.
//!
//! **Lower bound**: the dual objective corrected by T·min(λ_min(C − Aᵀy), 0), with T a
//! bound on tr(X) of the lifted optimum from the trust box |δⱼ − zⱼ| ≤ √(ρ̂ (U⁻¹)ⱼⱼ) (see
//! the `sdp_bound` module), so it is valid even when the interior-point dual is not exactly
//! feasible.

#[path = "sdp_bound.rs"]
mod bound;
#[path = "sdp_coords.rs"]
mod coords;
#[path = "sdp_elim.rs"]
mod elim;
#[path = "sdp_relax.rs"]
mod relax;
#[path = "sdp_round.rs"]
mod round;

use std::time::Instant;

use bnb_miqp::{BnbSettings, BnbStatus, CcSolver};
use faer::linalg::solvers::Solve;
use faer::{Mat, Side};
use moment_relax::{
    BlockKind, Chordal, IpmSettings, IpmWorkspace, NativeIpm, Relaxation, Residuals, SdpProblem,
    SdpSolver, SdpStatus, SymMatrix,
};
use serde::{Deserialize, Serialize};

use super::{Projection, ProjectionSetup, ProjectionStats, ProjectionStatus};
use crate::error::C3Error;
use coords::Coordinates;
use elim::Eliminated;
use relax::{Layout, Space, TightParts};
use round::{ModeRounder, Rounded};

/// An SDP ready to solve, the box point of `sdp-tight`, and what its blocks 1.. are.
type BuiltSdp = (SdpProblem, Option<Rounded>, Vec<BlockKind>);
/// `sdp-tight`'s trust box: lo, hi and the caps of the rows w.
type TrustBox = (Vec<f64>, Vec<f64>, Vec<f64>);

/// What [`SdpProjection::solve_tight_lazy`] did.
struct LazySolve {
    warm: Option<Rounded>,
    retried: bool,
    solves: usize,
    iterations: usize,
    /// The SDP solved last and its solution.
    last: Option<(SdpProblem, Option<moment_relax::SdpSolution>)>,
}

/// aᵀXb for the symmetric X.
fn bilinear(x: &Mat<f64>, a: &[f64], b: &[f64]) -> f64 {
    let mut s = 0.0;
    for (j, &bj) in b.iter().enumerate() {
        if bj != 0.0 {
            let col = x.col_as_slice(j);
            s += bj * col.iter().zip(a).map(|(x, a)| x * a).sum::<f64>();
        }
    }
    s
}

/// ‖X‖_F.
fn dense_norm(x: &Mat<f64>) -> f64 {
    (0..x.ncols()).map(|j| x.col_as_slice(j).iter().map(|v| v * v).sum::<f64>()).sum::<f64>().sqrt()
}

/// Which relaxation an [`SdpProjection`] solves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SdpRelaxationKind {
    /// `sdp-lcp`: the report's Proposition 1.
    Lcp,
    /// `sdp-miqp`: the report's Proposition 2 (big-M = [`ProjectionSetup::big_m`]).
    Miqp,
    /// `sdp-tight`: per-pair equalities, RLT and bound products ([`TightOptions`]).
    Tight,
}

impl SdpRelaxationKind {
    /// The `--method` name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Lcp => "sdp-lcp",
            Self::Miqp => "sdp-miqp",
            Self::Tight => "sdp-tight",
        }
    }
}

/// What `sdp-tight` adds to the rows w ≥ 0, λ ≥ 0 of Proposition 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TightOptions {
    /// L(λᵢwᵢ) = 0 for every pair (the summed form lets positive and negative lifted
    /// products cancel). Default true.
    pub per_pair: bool,
    /// Also keep the summed L(λᵀw) = 0 of Proposition 1. Default false (implied by the
    /// per-pair rows).
    pub summed: bool,
    /// RLT: L(a·b) ≥ 0 for every pair of distinct rows a, b of {λ ≥ 0, w ≥ 0}
    /// (n_λ(2n_λ − 1) − n_λ products). Default true.
    pub rlt: bool,
    /// Generate the RLT products as needed instead of all at once: solve with a working set
    /// (the products whose multipliers were nonzero at this knot's previous projection;
    /// none at the first), add every product the moment matrix violates, and re-solve
    /// until none is violated (relative tolerance [`LAZY_RLT_TOL`]); after
    /// [`MAX_LAZY_RLT_ROUNDS`] solves the full set is solved instead. The answer is then the
    /// full relaxation's up to that tolerance (its optimum satisfies every product), and the
    /// bound is certified for whichever SDP was solved last, so it is valid either way.
    /// Ignored with `order2`. Default true: on pivoting most products are inactive, and a
    /// Schur complement over the working set costs a fraction of the full one's.
    pub lazy_rlt: bool,
    /// The trust box lo ≤ δ ≤ hi around z from a cheap feasible point (the target's own
    /// mode, rounded), with the bound products (hiⱼ − δⱼ)(δⱼ − loⱼ) ≥ 0 and the row caps
    /// wᵢ(w_hiᵢ − wᵢ) ≥ 0. Cuts off no optimum (see the module doc). Default false: on
    /// the public instances it adds time and nothing measurable once RLT is on
    /// (`docs/sdp-projections.md`).
    pub bounds: bool,
    /// Partial order-2 blocks: for every pair i whose clique V_i = {λᵢ} ∪ the variables of
    /// wᵢ has at most `order2_max_clique` members, the moment block over [1, δ_V, λᵢδ_V] with
    /// the multiplied complementarity L(λᵢwᵢ·m) = 0, and the localizing matrix of λᵢ ≥ 0 over
    /// [1, δ_V] — the rows of the order-2 Lasserre relaxation restricted to V_i (the full
    /// order 2 has side 325 on pivoting). Both are built over facially reduced bases (one
    /// λᵢδ_{k*} resp. δ_{k*} left out, since λᵢwᵢ vanishes on the feasible set; see the
    /// `sdp_relax` module), so the SDP keeps interior points. The certified bound uses a trace
    /// bound per block from the trust box, and the order-1 SDP is solved too: the larger of
    /// the two certified bounds is reported ([`SdpProjectionReport::order2_lower_bound`] is
    /// the order-2 one). Default false: on the public instances it tightens the bound by
    /// less than 1 % of the per-pair gap, nothing once RLT is on, at 9–114× the time
    /// (`docs/sdp-projections.md`, ablation).
    pub order2: bool,
    /// Largest clique that gets a partial order-2 block (pairs with larger cliques are left
    /// at order 1). Default [`DEFAULT_ORDER2_MAX_CLIQUE`]; at most [`MAX_ORDER2_CLIQUE`].
    pub order2_max_clique: usize,
}

/// Default of [`TightOptions::order2_max_clique`]: every pivoting pair (cliques of 4–12
/// variables) gets its block.
pub const DEFAULT_ORDER2_MAX_CLIQUE: usize = 12;
/// Largest accepted [`TightOptions::order2_max_clique`] (a block of side 121).
pub const MAX_ORDER2_CLIQUE: usize = 60;

impl Default for TightOptions {
    fn default() -> Self {
        Self {
            per_pair: true,
            summed: false,
            rlt: true,
            lazy_rlt: true,
            bounds: false,
            order2: false,
            order2_max_clique: DEFAULT_ORDER2_MAX_CLIQUE,
        }
    }
}

/// Relative violation above which [`TightOptions::lazy_rlt`] adds an RLT product to the
/// working set: L(a·b) < −tol·‖â‖‖b̂‖·‖X‖_F for the lifted forms â = (a₀, a) and the moment
/// matrix X.
pub const LAZY_RLT_TOL: f64 = 1e-9;
/// SDP solves of [`TightOptions::lazy_rlt`] after which the full RLT set is solved instead.
pub const MAX_LAZY_RLT_ROUNDS: usize = 4;
/// Multipliers of at least this fraction of the largest RLT multiplier keep their product in
/// the working set for the next projection of the knot.
const LAZY_RLT_KEEP: f64 = 1e-5;

/// Default relative-rank tolerance of the moment block (MultivariateMoments' default).
pub const DEFAULT_RANK_TOL: f64 = 1e-6;
/// Default complementarity and feasibility tolerance of the rounded point.
pub const DEFAULT_SDP_FEAS_TOL: f64 = 1e-9;
/// Default largest Hamming distance of the mode search.
pub const DEFAULT_MAX_FLIPS: usize = 2;
/// Default budget of mode QPs in the Hamming search.
pub const DEFAULT_MAX_MODE_QPS: usize = 64;
/// Default η below which the projection reports `Optimal`.
pub const DEFAULT_OPTIMALITY_ETA: f64 = 1e-6;

/// Settings of the SDP projections `sdp-lcp`, `sdp-miqp` and `sdp-tight`: the IPM's
/// tolerances and iteration limit, the tightening of `sdp-tight`, the rounding and the
/// certificate. The `sdp` field of [`crate::C3Options`] (files may give any subset, e.g.
/// `{"sdp": {"ipm": {"max_iter": 80}, "tight": {"order2": true}}}`); [`Self::validate`]
/// names the bad field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SdpSettings {
    /// The native interior-point method. Default [`IpmSettings::default`] with
    /// `scale = false`: with the row scaling on, the big-M rows of Proposition 2 (M = 1000)
    /// make the method diverge on most public pivoting instances when `sdp-miqp` solves it
    /// as such ([`Self::eliminate_s`] off), and the other kinds are more accurate without it
    /// (`docs/sdp-projections.md`); and `reduce_range = false`: `sdp-lcp` and `sdp-miqp` are
    /// already solved in their complementarity coordinates ([`Self::reduce`]), and `sdp-tight`
    /// with it took 6.1 instead of 4.9 ms per public pivoting projection (24.0 instead of
    /// 26.0 iterations, but the reduction of its ~150 rows costs more than it saves). The
    /// later moment-relax defaults are pinned to their earlier behaviour as well (no retry,
    /// no leaf elimination, objective scaled, no centering rescue, refinement from the first
    /// iteration: `refine_below = f64::MAX`), so that `docs/sdp-projections.md`'s figures stay
    /// the ones this code computes. A file's `ipm` section starts from this default too: a
    /// missing field keeps these values.
    #[serde(deserialize_with = "ipm_from_file")]
    pub ipm: IpmSettings,
    /// Eigenvalues above `rank_tol · λ₁` count toward the rank. Default
    /// [`DEFAULT_RANK_TOL`].
    pub rank_tol: f64,
    /// The rounded δ̂ must satisfy |λᵢwᵢ| ≤ feas_tol and λ, w ≥ −feas_tol. Default
    /// [`DEFAULT_SDP_FEAS_TOL`].
    pub feas_tol: f64,
    /// Largest Hamming distance visited when the chosen mode is infeasible. Default
    /// [`DEFAULT_MAX_FLIPS`].
    pub max_flips: usize,
    /// Budget of mode QPs in that search. Default [`DEFAULT_MAX_MODE_QPS`].
    pub max_mode_qps: usize,
    /// Run the exact B&B when no mode in the search is feasible. Default true.
    pub exact_fallback: bool,
    /// Report `Optimal` when η ≤ this (else `Feasible`). Default [`DEFAULT_OPTIMALITY_ETA`].
    pub optimality_eta: f64,
    /// The additions of `sdp-tight`. Default [`TightOptions::default`].
    pub tight: TightOptions,
    /// Solve in complementarity coordinates: v = (λ, w_B), the forces and the slacks of a
    /// basis B of the rows of [E H], with the directions of (x, u) that no row sees minimized
    /// out in closed form. The relaxation's optimal value and (lifted back) its moment matrix
    /// are those of the relaxation in δ — the report's Propositions 1 and 2 for `sdp-lcp` and
    /// `sdp-miqp` — but the SDP is smaller (side 17 for 25 and 27 for 35 on pivoting, where
    /// [E H] has rank 6 of 10) and its rows are unit entries; see the `sdp_coords` module.
    /// Not used when a row of [E H] is nearly but not exactly dependent on the others, nor
    /// by `sdp-tight`: its cost is in its many product rows, not in the side of X, and with
    /// its lazy products it measured slower in these coordinates (more re-solves). Default
    /// true.
    pub reduce: bool,
    /// Split the PSD block of `sdp-lcp`'s and `sdp-miqp`'s SDP along a chordal extension of
    /// its sparsity pattern (`moment_relax::Chordal`): the same SDP, solved as smaller
    /// blocks, with the moment matrix completed afterwards. On Proposition 2 the s variables
    /// only meet the constant monomial, so Y over [1, s, δ] splits into the blocks of
    /// [1, δ] and [1, s]; Proposition 1's block is dense and stays whole. Default true.
    /// `sdp-miqp` does not use it while [`Self::eliminate_s`] is on.
    pub chordal: bool,
    /// Solve `sdp-miqp` with s projected out: the SDP over [1, v] (v = δ, or the
    /// coordinates of [`Self::reduce`]) with the rows w ≥ 0, λ ≥ 0 and λᵢ + wᵢ ≤ M has
    /// Proposition 2's optimal value, and each of its solutions completes to one of
    /// Proposition 2's SDP (the `sdp_elim` module has the proof), which is then evaluated,
    /// certified and rounded as before. The caps λᵢ + wᵢ ≤ M are added only when the solution
    /// without them violates one. On pivoting it solves one block of side 17 with 21 rows
    /// (31 with the caps) instead of Proposition 2's 27 (blocks 17, 5, 5, 3 with the chordal
    /// split) with 54. Default true.
    pub eliminate_s: bool,
}

/// The `ipm` section of a settings file over [`SdpSettings::default`]'s IPM settings:
/// `IpmSettings`' own serde default would turn the row scaling back on.
fn ipm_from_file<'de, D: serde::Deserializer<'de>>(d: D) -> Result<IpmSettings, D::Error> {
    #[derive(Deserialize)]
    struct Section {
        scale: Option<bool>,
        reduce_range: Option<bool>,
        retry_scaled: Option<bool>,
        scale_objective: Option<bool>,
        eliminate_leaves: Option<bool>,
        eliminate_linear: Option<bool>,
        rescue_centering: Option<bool>,
        refine_below: Option<f64>,
        #[serde(flatten)]
        rest: IpmSettings,
    }
    let s = Section::deserialize(d)?;
    Ok(IpmSettings {
        scale: s.scale.unwrap_or(false),
        reduce_range: s.reduce_range.unwrap_or(false),
        retry_scaled: s.retry_scaled.unwrap_or(false),
        scale_objective: s.scale_objective.unwrap_or(true),
        eliminate_leaves: s.eliminate_leaves.unwrap_or(false),
        eliminate_linear: s.eliminate_linear.unwrap_or(false),
        rescue_centering: s.rescue_centering.unwrap_or(false),
        refine_below: s.refine_below.unwrap_or(f64::MAX),
        ..s.rest
    })
}

/// The former name of [`SdpSettings`].
pub type SdpProjectionSettings = SdpSettings;

impl Default for SdpSettings {
    fn default() -> Self {
        Self {
            // retry_failed below retries with more than the other scaling.
            ipm: IpmSettings {
                scale: false,
                reduce_range: false,
                retry_scaled: false,
                scale_objective: true,
                eliminate_leaves: false,
                eliminate_linear: false,
                rescue_centering: false,
                refine_below: f64::MAX,
                ..IpmSettings::default()
            },
            rank_tol: DEFAULT_RANK_TOL,
            feas_tol: DEFAULT_SDP_FEAS_TOL,
            max_flips: DEFAULT_MAX_FLIPS,
            max_mode_qps: DEFAULT_MAX_MODE_QPS,
            exact_fallback: true,
            optimality_eta: DEFAULT_OPTIMALITY_ETA,
            tight: TightOptions::default(),
            reduce: true,
            chordal: true,
            eliminate_s: true,
        }
    }
}

impl SdpSettings {
    /// Checks the tolerances (positive, finite; rank_tol < 1), the clique limit of the
    /// partial order-2 blocks (1 ..= [`MAX_ORDER2_CLIQUE`]) and the IPM settings
    /// ([`C3Error::ProjectionSetup`] with the IPM's message; the others are
    /// [`C3Error::Parameter`] naming `sdp.<field>`).
    pub fn validate(&self) -> Result<(), C3Error> {
        self.ipm.validate().map_err(|e| C3Error::ProjectionSetup {
            method: "sdp",
            message: format!("sdp.ipm: {e}"),
        })?;
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(C3Error::param(name, v, "must be positive and finite"))
            }
        };
        pos("sdp.rank_tol", self.rank_tol)?;
        if self.rank_tol >= 1.0 {
            return Err(C3Error::param("sdp.rank_tol", self.rank_tol, "must be below 1"));
        }
        pos("sdp.feas_tol", self.feas_tol)?;
        pos("sdp.optimality_eta", self.optimality_eta)?;
        let q = self.tight.order2_max_clique;
        if !(1..=MAX_ORDER2_CLIQUE).contains(&q) {
            return Err(C3Error::param(
                "sdp.tight.order2_max_clique",
                q,
                "must be between 1 and MAX_ORDER2_CLIQUE = 60",
            ));
        }
        Ok(())
    }
}

/// The report's rounding (top eigenvector of the moment block, scaled to a leading 1),
/// evaluated as is: it is generally **not** complementary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SvdRounding {
    /// The δ part of `v₁/v₁[0]`.
    pub delta: Vec<f64>,
    /// (δ − z)ᵀU(δ − z) there.
    pub objective: f64,
    /// max |λᵢwᵢ| there.
    pub complementarity_violation: f64,
    /// max(0, −min(λ, w)) there.
    pub feasibility_violation: f64,
    /// (objective − f_sdp)/(1 + |f_sdp| + |objective|) with f_sdp the SDP's primal value:
    /// the report's η.
    pub eta: f64,
}

/// How the rounded point was found.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RoundingInfo {
    /// The accepted mode: per pair, true when λᵢ is the side held at zero.
    pub lambda_zero: Vec<bool>,
    /// Hamming distance of the accepted mode from the first-moment mode (0 when a
    /// candidate mode was feasible).
    pub hamming: usize,
    /// Mode QPs solved.
    pub mode_qps: usize,
    /// True when the exact B&B produced δ̂ (no mode in the search was feasible).
    pub exact_fallback: bool,
}

/// Everything one SDP projection computes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SdpProjectionReport {
    /// Which relaxation.
    pub kind: SdpRelaxationKind,
    /// Outcome of the projection.
    pub status: ProjectionStatus,
    /// δ̂ over (x, λ, u), complementary and feasible to `feas_tol` when `status` is a
    /// success; the target otherwise.
    pub delta: Vec<f64>,
    /// ρ̂ = (δ̂ − z)ᵀU(δ̂ − z) (+∞ without a feasible point).
    pub objective: f64,
    /// Terminal status of the SDP solve.
    pub sdp_status: SdpStatus,
    /// The SDP's primal value tr(CX).
    pub sdp_primal: f64,
    /// The SDP's dual value as the solver reports it (not safe by itself).
    pub sdp_dual: f64,
    /// The certified lower bound on the projection's optimum (`None` without a feasible
    /// point, or for `sdp-miqp` when the big-M may cut off the optimum).
    pub lower_bound: Option<f64>,
    /// λ_min(C − Aᵀy) of the dual slack that the bound corrects for.
    pub dual_slack_min_eig: Option<f64>,
    /// η = (ρ̂ − f)/(1 + |f| + |ρ̂|) with f = `lower_bound`.
    pub eta: Option<f64>,
    /// Numerical rank of the moment block.
    pub rank: Option<usize>,
    /// λ₂/λ₁ of the moment block.
    pub eig_ratio: Option<f64>,
    /// The solver's relative residuals (Rp, Rd, Rg: Rg is its primal–dual gap).
    pub residuals: Residuals,
    /// Interior-point iterations, summed over all SDP solves of this projection.
    pub ipm_iterations: usize,
    /// SDPs solved: 1, or more with `sdp-tight`'s lazy RLT rounds (and its order-1 companion
    /// of the partial order-2 SDP), counting the IPM retries.
    pub sdp_solves: usize,
    /// True when the first solve failed and the retry with the IPM's row scaling toggled
    /// produced this solution.
    pub ipm_retried: bool,
    /// Side of the moment block and number of SDP constraints.
    pub sdp_size: (usize, usize),
    /// The report's SVD rounding, for comparison.
    pub svd: Option<SvdRounding>,
    /// How δ̂ was found.
    pub rounding: Option<RoundingInfo>,
    /// For `sdp-miqp`: whether M bounds λ and w over the trust box, i.e. whether the big-M
    /// model provably keeps the projection's optimum (`None` for the other kinds or without
    /// a feasible point).
    pub big_m_valid: Option<bool>,
    /// With `sdp-tight`'s partial order-2 blocks: the certified bound of the order-2 SDP
    /// itself (`lower_bound` is the larger of it and the order-1 bound, both certified);
    /// `None` otherwise.
    pub order2_lower_bound: Option<f64>,
    /// Time of the SDP solve(s) (relaxation set-up included), seconds.
    pub sdp_time_s: f64,
    /// Time of the whole projection, seconds.
    pub time_s: f64,
}

/// The interior-point workspace of `sdp-lcp`'s and `sdp-miqp`'s SDP, whose constraints do
/// not depend on the target: each projection only replaces its objective. A clone starts
/// without one (it is rebuilt at the first solve).
#[derive(Default)]
struct IpmCache(Option<Box<IpmWorkspace>>);

impl Clone for IpmCache {
    fn clone(&self) -> Self {
        Self(None)
    }
}

impl std::fmt::Debug for IpmCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() { "IpmCache(built)" } else { "IpmCache(empty)" })
    }
}

/// An SDP projection for one knot: set up once for (E, F, H, c, U), called per target.
#[derive(Debug, Clone)]
pub struct SdpProjection {
    setup: ProjectionSetup,
    kind: SdpRelaxationKind,
    settings: SdpSettings,
    layout: Layout,
    /// The complementarity coordinates the SDP is solved in ([`SdpSettings::reduce`]);
    /// `None` keeps δ.
    coords: Option<Coordinates>,
    /// For `sdp-lcp` and `sdp-miqp` the constraints do not depend on z: the relaxation is
    /// built once (with z = 0) and only C is re-lifted per target.
    base: Option<(Relaxation, SdpProblem)>,
    /// The chordal decomposition of `base`'s SDP ([`SdpSettings::chordal`]), when it splits.
    chordal: Option<Chordal>,
    /// `sdp-miqp`'s SDP with s projected out ([`SdpSettings::eliminate_s`]) without and with
    /// the caps λᵢ + wᵢ ≤ M, solved instead of `base`'s and completed to a solution of it.
    eliminated: Option<(Eliminated, Eliminated)>,
    /// For `sdp-tight` with lazy RLT and no box: the relaxation with every product, built
    /// once (z = 0), that each solve filters to its working set, and each product's
    /// constraint index in it.
    tight_base: Option<(Relaxation, SdpProblem, Vec<Option<usize>>)>,
    u_inv_diag: Vec<f64>,
    rounder: ModeRounder,
    /// `sdp-tight`'s lazy RLT working set (over `relax::rlt_pairs`), kept between calls.
    rlt_active: Vec<bool>,
    /// The workspace of `base`'s SDP (with s eliminated: of the SDP without the caps).
    ipm: IpmCache,
    /// With s eliminated: the workspace of the SDP with the caps.
    ipm_capped: IpmCache,
    last: Option<SdpProjectionReport>,
}

/// Solves `problem` with the objective (`c_blocks`, and `objective`'s c_lin and offset) in
/// the cached workspace, building it at the first call.
fn cached_solve(
    cache: &mut IpmCache,
    problem: &SdpProblem,
    c_blocks: &[SymMatrix],
    objective: &SdpProblem,
    settings: &IpmSettings,
) -> Option<moment_relax::SdpSolution> {
    if cache.0.is_none() {
        cache.0 = Some(Box::new(IpmWorkspace::new(problem, settings).ok()?));
    }
    let ws = cache.0.as_mut()?;
    ws.set_objective(c_blocks, &objective.c_lin, objective.offset).ok()?;
    Some(ws.solve())
}

fn space_of(layout: Layout, coords: Option<&Coordinates>) -> Space<'_> {
    match coords {
        Some(coords) => Space::Reduced { coords, offset: layout.offset },
        None => Space::Original(layout),
    }
}

fn setup_error(kind: SdpRelaxationKind, e: impl std::fmt::Display) -> C3Error {
    C3Error::ProjectionSetup { method: kind.name(), message: e.to_string() }
}

impl SdpProjection {
    /// Validates the settings and U (positive definite on (x, λ, u)), and for `sdp-lcp` and
    /// `sdp-miqp` builds the relaxation's constraints.
    pub fn new(
        setup: ProjectionSetup,
        kind: SdpRelaxationKind,
        settings: SdpSettings,
    ) -> Result<Self, C3Error> {
        settings.validate()?;
        let nz = setup.dims.n_z();
        let uz = Mat::from_fn(nz, nz, |i, j| 0.5 * (setup.u[(i, j)] + setup.u[(j, i)]));
        let u_inv_diag = if nz == 0 {
            Vec::new()
        } else {
            let llt = uz.llt(Side::Lower).map_err(|_| C3Error::Weight {
                name: "U".into(),
                expected: "positive definite",
                detail: "its (x, λ, u) block has no Cholesky factor".into(),
            })?;
            let inv = llt.solve(Mat::<f64>::identity(nz, nz));
            (0..nz).map(|j| inv[(j, j)]).collect()
        };
        let offset = if kind == SdpRelaxationKind::Miqp { setup.dims.n_lambda } else { 0 };
        let layout = Layout { dims: setup.dims, offset };
        let coords = if settings.reduce && kind != SdpRelaxationKind::Tight {
            Coordinates::new(&setup)
        } else {
            None
        };
        let space = space_of(layout, coords.as_ref());
        let zero = vec![0.0; nz];
        let base = match kind {
            SdpRelaxationKind::Lcp => Some(relax::lcp_pop(&setup, space, &zero)),
            SdpRelaxationKind::Miqp => Some(relax::miqp_pop(&setup, space, &zero)),
            SdpRelaxationKind::Tight => None,
        }
        .map(|pop| {
            let r = Relaxation::new(&pop, 1).map_err(|e| setup_error(kind, e))?;
            let sdp = r.sdp().clone();
            Ok::<_, C3Error>((r, sdp))
        })
        .transpose()?;
        let eliminated = match &base {
            Some((prop2, _)) if kind == SdpRelaxationKind::Miqp && settings.eliminate_s => {
                let small = space_of(Layout { offset: 0, ..layout }, coords.as_ref());
                Eliminated::new(&setup, small, prop2, &zero, false)
                    .zip(Eliminated::new(&setup, small, prop2, &zero, true))
            }
            _ => None,
        };
        // The pattern of C must not depend on the target: take it at a generic one.
        let chordal = match (&base, settings.chordal && eliminated.is_none()) {
            (Some((r, sdp)), true) => {
                let generic: Vec<f64> = (0..nz).map(|j| 1.0 + 0.1 * j as f64).collect();
                let mut probe = sdp.clone();
                probe.c_blocks[0] = space
                    .lifted_objective(&setup, r, &generic)
                    .map_err(|e| setup_error(kind, e))?;
                Chordal::new(&probe).map_err(|e| setup_error(kind, e))?
            }
            _ => None,
        };
        let t = &settings.tight;
        let tight_base =
            if kind == SdpRelaxationKind::Tight && t.rlt && t.lazy_rlt && !t.order2 && !t.bounds {
                let parts = TightParts {
                    per_pair: t.per_pair,
                    summed: t.summed,
                    rlt: true,
                    rlt_mask: None,
                    bounds: None,
                    order2: None,
                };
                let (r, index) = relax::tight_relaxation(&setup, space, &zero, &parts)
                    .map_err(|e| setup_error(kind, e))?;
                let sdp = r.sdp().clone();
                Some((r, sdp, index))
            } else {
                None
            };
        let rounder = ModeRounder::new(
            &setup,
            settings.feas_tol,
            settings.max_flips,
            settings.max_mode_qps,
            settings.exact_fallback,
        );
        Ok(Self {
            setup,
            kind,
            settings,
            layout,
            coords,
            base,
            chordal,
            eliminated,
            tight_base,
            u_inv_diag,
            rounder,
            rlt_active: Vec::new(),
            ipm: IpmCache::default(),
            ipm_capped: IpmCache::default(),
            last: None,
        })
    }

    /// The variables the SDP is solved in.
    fn space(&self) -> Space<'_> {
        space_of(self.layout, self.coords.as_ref())
    }

    /// The report's variables (δ, after s for `sdp-miqp`).
    fn original(&self) -> Space<'_> {
        Space::Original(self.layout)
    }

    /// Whether the SDP is solved in complementarity coordinates (see
    /// [`SdpSettings::reduce`]): false when that setting is off, for `sdp-tight`, and when a
    /// row of [E H] is nearly but not exactly dependent.
    pub fn reduced(&self) -> bool {
        self.coords.is_some()
    }

    /// The sides of the PSD blocks the interior-point method solves for `sdp-lcp` and
    /// `sdp-miqp` (after the coordinates and the chordal decomposition, see
    /// [`SdpSettings::reduce`] and [`SdpSettings::chordal`]); `None` for `sdp-tight`, whose
    /// SDP changes with its working set.
    pub fn solved_blocks(&self) -> Option<Vec<usize>> {
        match (&self.eliminated, &self.chordal, &self.base) {
            (Some((el, _)), _, _) => Some(el.sdp.blocks.clone()),
            (None, Some(ch), _) => Some(ch.problem().blocks.clone()),
            (None, None, Some((_, sdp))) => Some(sdp.blocks.clone()),
            _ => None,
        }
    }

    /// The variables of `sdp-miqp`'s SDP with s projected out.
    fn small_space(&self) -> Space<'_> {
        space_of(Layout { offset: 0, ..self.layout }, self.coords.as_ref())
    }

    /// Which relaxation this solves.
    pub fn kind(&self) -> SdpRelaxationKind {
        self.kind
    }

    /// The settings.
    pub fn settings(&self) -> &SdpSettings {
        &self.settings
    }

    /// The report of the last [`Projection::project`] or [`Self::solve`] call.
    pub fn last_report(&self) -> Option<&SdpProjectionReport> {
        self.last.as_ref()
    }

    /// The relaxation `moment-relax` builds for `target` (length ≥ n_x + n_λ + n_u; only the
    /// (x, λ, u) part is read), built from scratch, for inspection: its `sdp()` holds C and
    /// the Aᵢ with their bounds. For `sdp-tight` with bounds this rounds the target's own
    /// mode first (the box needs a feasible point) and fails if none is found.
    pub fn relaxation(&mut self, target: &[f64]) -> Result<Relaxation, C3Error> {
        let z = self.target_z(target)?;
        match self.kind {
            SdpRelaxationKind::Lcp => {
                Relaxation::new(&relax::lcp_pop(&self.setup, self.original(), &z), 1)
            }
            SdpRelaxationKind::Miqp => {
                Relaxation::new(&relax::miqp_pop(&self.setup, self.original(), &z), 1)
            }
            SdpRelaxationKind::Tight => {
                let (boxed, _) = self.tight_box(&z).map_err(|e| setup_error(self.kind, e))?;
                let order2 = self.settings.tight.order2;
                let (relaxation, _) = self
                    .tight_build(self.original(), &z, boxed.as_ref(), order2, None)
                    .map_err(|e| setup_error(self.kind, e))?;
                return Ok(relaxation);
            }
        }
        .map_err(|e| setup_error(self.kind, e))
    }

    fn target_z(&self, target: &[f64]) -> Result<Vec<f64>, C3Error> {
        let nz = self.setup.dims.n_z();
        if target.len() < nz {
            return Err(C3Error::shape(
                "target",
                format!("length ≥ {nz}"),
                format!("length {}", target.len()),
            ));
        }
        if let Some(k) = target[..nz].iter().position(|v| !v.is_finite()) {
            return Err(C3Error::NonFinite {
                name: "target".into(),
                index: format!("({k})"),
                value: target[k],
            });
        }
        Ok(target[..nz].to_vec())
    }

    /// The box for `sdp-tight` (from the target's own mode, rounded) and its relaxation.
    fn tight_relaxation(&mut self, z: &[f64]) -> Result<(Relaxation, Option<Rounded>), String> {
        self.tight_relaxation_with(z, self.settings.tight.order2)
    }

    /// As [`Self::tight_relaxation`], with the partial order-2 blocks on or off.
    fn tight_relaxation_with(
        &mut self,
        z: &[f64],
        order2: bool,
    ) -> Result<(Relaxation, Option<Rounded>), String> {
        let (boxed, warm) = self.tight_box(z)?;
        let (relaxation, _) = self.tight_build(self.space(), z, boxed.as_ref(), order2, None)?;
        Ok((relaxation, warm))
    }

    /// `sdp-tight`'s trust box (lo, hi, row caps) and the feasible point it comes from, when
    /// `bounds` is on.
    fn tight_box(&mut self, z: &[f64]) -> Result<(Option<TrustBox>, Option<Rounded>), String> {
        if !self.settings.tight.bounds {
            return Ok((None, None));
        }
        let nl = self.setup.dims.n_lambda;
        let n_x = self.setup.dims.n_x;
        let cand = self.rounder.mode_of(&self.setup, z);
        let r = self
            .rounder
            .round(z, &[cand])
            .ok_or("no complementary point found for the trust box")?;
        let (lo, hi) = bound::trust_box(z, &self.u_inv_diag, r.objective, n_x..n_x + nl);
        let w_hi = self.row_caps(&lo, &hi);
        Ok((Some((lo, hi, w_hi)), Some(r)))
    }

    /// `sdp-tight`'s relaxation with the given box, order-2 blocks on or off and the RLT
    /// products of `rlt_mask` (all with `None`), and each product's constraint index.
    fn tight_build(
        &self,
        space: Space<'_>,
        z: &[f64],
        boxed: Option<&TrustBox>,
        order2: bool,
        rlt_mask: Option<&[bool]>,
    ) -> Result<(Relaxation, Vec<Option<usize>>), String> {
        let t = &self.settings.tight;
        let parts = TightParts {
            per_pair: t.per_pair,
            summed: t.summed,
            rlt: t.rlt,
            rlt_mask,
            bounds: boxed.map(|(l, h, w)| (l.as_slice(), h.as_slice(), w.as_slice())),
            order2: order2.then_some(t.order2_max_clique),
        };
        relax::tight_relaxation(&self.setup, space, z, &parts).map_err(|e| e.to_string())
    }

    /// Whether this projection generates `sdp-tight`'s RLT products lazily.
    fn lazy_rlt(&self) -> bool {
        let t = &self.settings.tight;
        self.kind == SdpRelaxationKind::Tight && t.rlt && t.lazy_rlt && !t.order2
    }

    /// `sdp-tight` with lazy RLT products ([`TightOptions::lazy_rlt`]): the SDP solved last,
    /// its solution, the box point, and (retried, solves, iterations) of all solves.
    fn solve_tight_lazy(&mut self, z: &[f64]) -> Result<LazySolve, String> {
        let nl = self.setup.dims.n_lambda;
        let pairs = relax::rlt_pairs(nl, self.settings.tight.per_pair);
        if self.rlt_active.len() != pairs.len() {
            self.rlt_active = vec![false; pairs.len()];
        }
        let lifted: Vec<Vec<f64>> = relax::tight_rows(&self.setup, self.space())
            .into_iter()
            .map(|r| std::iter::once(r.constant).chain(r.coeffs).collect())
            .collect();
        let norms: Vec<f64> =
            lifted.iter().map(|v| v.iter().map(|a| a * a).sum::<f64>().sqrt()).collect();
        let (boxed, warm) = self.tight_box(z)?;
        let mut mask = self.rlt_active.clone();
        let mut out = LazySolve { warm, retried: false, solves: 0, iterations: 0, last: None };
        loop {
            let (sdp, index) = match (&self.tight_base, &boxed) {
                (Some(base), None) => self.tight_subset(base, z, &mask)?,
                _ => {
                    let (r, index) =
                        self.tight_build(self.space(), z, boxed.as_ref(), false, Some(&mask))?;
                    (r.sdp().clone(), index)
                }
            };
            let (sol, retried) = self.solve_sdp(&sdp, z);
            out.solves += 1 + usize::from(retried);
            out.iterations += sol.as_ref().map_or(0, |s| s.iterations);
            out.retried |= retried;
            let full = mask.iter().all(|&b| b);
            let usable = sol
                .as_ref()
                .filter(|s| matches!(s.status, SdpStatus::Optimal | SdpStatus::Inaccurate));
            let Some(s) = usable else {
                if full {
                    out.last = Some((sdp, sol));
                    return Ok(out);
                }
                // A failed subset solve says nothing about the products: solve them all.
                mask.fill(true);
                continue;
            };
            let x = &s.x_blocks[0];
            let xn = dense_norm(x).max(1.0);
            let mut added = false;
            for (k, &(a, b)) in pairs.iter().enumerate() {
                if mask[k] {
                    continue;
                }
                let v = bilinear(x, &lifted[a], &lifted[b]);
                if v < -LAZY_RLT_TOL * norms[a] * norms[b] * xn {
                    mask[k] = true;
                    added = true;
                }
            }
            if !added {
                // The working set for the next call: the products that carry weight now.
                let ymax = index
                    .iter()
                    .flatten()
                    .fold(0.0_f64, |m, &i| m.max(s.y.get(i).map_or(0.0, |y| y.abs())));
                for (k, keep) in self.rlt_active.iter_mut().enumerate() {
                    *keep = index[k]
                        .and_then(|i| s.y.get(i))
                        .is_some_and(|y| y.abs() > LAZY_RLT_KEEP * ymax);
                }
                out.last = Some((sdp, sol));
                return Ok(out);
            }
            if out.solves >= MAX_LAZY_RLT_ROUNDS {
                mask.fill(true);
            }
        }
    }

    /// The whole-RLT base SDP filtered to the products of `mask`, with C lifted for `z`
    /// (the same SDP that [`Self::tight_build`] emits, without redoing its symbolic work), and
    /// each product's constraint index in it.
    fn tight_subset(
        &self,
        base: &(Relaxation, SdpProblem, Vec<Option<usize>>),
        z: &[f64],
        mask: &[bool],
    ) -> Result<(SdpProblem, Vec<Option<usize>>), String> {
        let (relaxation, whole, index) = base;
        let c =
            self.space().lifted_objective(&self.setup, relaxation, z).map_err(|e| e.to_string())?;
        let mut keep = vec![true; whole.constraints.len()];
        for (k, i) in index.iter().enumerate() {
            if let Some(i) = *i
                && !mask.get(k).copied().unwrap_or(false)
            {
                keep[i] = false;
            }
        }
        let mut position = vec![None; keep.len()];
        let mut constraints = Vec::with_capacity(keep.len());
        for (i, con) in whole.constraints.iter().enumerate() {
            if keep[i] {
                position[i] = Some(constraints.len());
                constraints.push(con.clone());
            }
        }
        let mut c_blocks = whole.c_blocks.clone();
        c_blocks[0] = c;
        let sdp = SdpProblem {
            blocks: whole.blocks.clone(),
            n_nonneg: whole.n_nonneg,
            n_free: whole.n_free,
            c_blocks,
            c_lin: whole.c_lin.clone(),
            offset: whole.offset,
            constraints,
        };
        let index = index.iter().map(|i| i.and_then(|i| position[i])).collect();
        Ok((sdp, index))
    }

    /// Upper bounds of wᵢ over the box (interval arithmetic), clipped at 0 from below.
    fn row_caps(&self, lo: &[f64], hi: &[f64]) -> Vec<f64> {
        let nl = self.setup.dims.n_lambda;
        (0..nl)
            .map(|i| {
                let f =
                    relax::slack_form(&self.setup, Layout { dims: self.setup.dims, offset: 0 }, i);
                let mut s = f.constant;
                for (j, &a) in f.coeffs.iter().enumerate() {
                    s += if a >= 0.0 { a * hi[j] } else { a * lo[j] };
                }
                s.max(0.0)
            })
            .collect()
    }

    /// The SDP for `z` (lifting only C when the constraints are fixed), the box point of
    /// `sdp-tight` and the bases of the partial blocks 1.. (empty without them).
    fn sdp_for(&mut self, z: &[f64]) -> Result<BuiltSdp, String> {
        match &self.base {
            Some((relaxation, base)) => {
                let c = self
                    .space()
                    .lifted_objective(&self.setup, relaxation, z)
                    .map_err(|e| e.to_string())?;
                let mut sdp = base.clone();
                sdp.c_blocks[0] = c;
                Ok((sdp, None, Vec::new()))
            }
            None => {
                let (r, warm) = self.tight_relaxation(z)?;
                Ok((r.sdp().clone(), warm, r.block_kinds()[1..].to_vec()))
            }
        }
    }

    /// Solves one SDP with the native IPM and, if that fails, once more with the row scaling
    /// toggled (it helps some instances and breaks others, see [`SdpSettings::ipm`]); the
    /// flag says whether the retry's solution is returned.
    fn solve_sdp(&self, sdp: &SdpProblem, z: &[f64]) -> (Option<moment_relax::SdpSolution>, bool) {
        let sol = NativeIpm::new(self.settings.ipm.clone()).solve(sdp).ok();
        self.retry_failed(sdp, z, sol, self.layout.offset)
    }

    /// The retries of [`Self::solve_sdp`] if `sol` failed: with the row scaling toggled, then
    /// in variables scaled to the target's magnitudes ([`Self::variable_scales`]: the moment
    /// block X = D X̃ D, an exact change of variables, so the method starts at the solution's
    /// scale). At σ = 0.5 pivoting targets reach forces of 10²–10³ beside states of order 1
    /// under weights 1000 and 1, and every one of the 33 sdp-tight SDPs that failed in a
    /// 2800-step run (seed 10) failed both ways unscaled but solved scaled, with η ≤ 5e-8.
    /// Last, scaled to the magnitudes of the projection itself, from the exact B&B (tens of
    /// microseconds, only here): the target's magnitudes miss when the projection lands far
    /// from it, as with multipliers of 30–40 for targets of at most 3 (a random problem with
    /// dependent rows failed all three other ways and solved this one, residuals 6e-8).
    /// `offset`: the number of s leading the POP variables of `sdp`.
    fn retry_failed(
        &self,
        sdp: &SdpProblem,
        z: &[f64],
        sol: Option<moment_relax::SdpSolution>,
        offset: usize,
    ) -> (Option<moment_relax::SdpSolution>, bool) {
        if sol.as_ref().is_some_and(|s| s.status != SdpStatus::Failed) {
            return (sol, false);
        }
        let ipm = IpmSettings { scale: !self.settings.ipm.scale, ..self.settings.ipm.clone() };
        let retry = NativeIpm::new(ipm).solve(sdp).ok();
        if retry.as_ref().is_some_and(|r| r.status != SdpStatus::Failed) {
            return (retry, true);
        }
        let d = self.variable_scales(z, offset);
        if let Some(s) = self.solve_scaled(sdp, &d, |st| st != SdpStatus::Failed) {
            return (Some(s), true);
        }
        if let Some(v) = self.exact_projection(z) {
            let d = self.variable_scales(&v, offset);
            // A complementary point exists, so only a solved SDP is an answer here.
            let solved = |st| matches!(st, SdpStatus::Optimal | SdpStatus::Inaccurate);
            if let Some(s) = self.solve_scaled(sdp, &d, solved) {
                return (Some(s), true);
            }
        }
        (sol, false)
    }

    /// `sdp` solved in the variables X = D X̃ D of its moment block, D = diag(`d`), and
    /// mapped back, if its status passes `accept`.
    fn solve_scaled(
        &self,
        sdp: &SdpProblem,
        d: &[f64],
        accept: impl Fn(SdpStatus) -> bool,
    ) -> Option<moment_relax::SdpSolution> {
        let scaled = sdp.scale_block(0, d).ok()?;
        let mut s = NativeIpm::new(self.settings.ipm.clone()).solve(&scaled).ok()?;
        if !accept(s.status) {
            return None;
        }
        s.unscale_block(0, d);
        // The scaled problem has the original's shapes; were the evaluation to fail, the
        // figures would be the scaled solve's, and the solution is not used.
        s.evaluate(sdp).is_ok().then_some(s)
    }

    /// The exact projection of `z` by branch and bound on the pairs, if it finds one.
    fn exact_projection(&self, z: &[f64]) -> Option<Vec<f64>> {
        let mut exact = CcSolver::new(&self.setup.cc_problem(), BnbSettings::default()).ok()?;
        let sol = exact.solve(z).ok()?;
        (sol.status == BnbStatus::Optimal).then(|| sol.v.clone())
    }

    /// max(1, |·|) of the target's value of every variable of the moment block's basis
    /// [1, s, POP variables]: 1 for the constant and for s, |zⱼ| for δ, and in complementarity
    /// coordinates the target's λ and basis slacks w_B(z); `offset` s lead the variables.
    fn variable_scales(&self, z: &[f64], offset: usize) -> Vec<f64> {
        let big = |v: f64| v.abs().max(1.0);
        let (n_x, nl) = (self.setup.dims.n_x, self.setup.dims.n_lambda);
        let mut d = vec![1.0; 1 + offset];
        match &self.coords {
            Some(c) => {
                let w = self.setup.slack(z);
                d.extend(z[n_x..n_x + nl].iter().map(|&v| big(v)));
                d.extend(c.basis().iter().map(|&i| big(w[i])));
            }
            None => d.extend(z.iter().map(|&v| big(v))),
        }
        d
    }

    /// [`Self::solve_sdp`] for the SDP of `base` with the target's objective: the cached
    /// workspace only takes the new objective (bit for bit the solve of a fresh one).
    /// With the chordal decomposition the decomposed SDP is solved and its solution completed
    /// (an objective outside the decomposed pattern, which a generic target rules out, is
    /// solved whole). With s eliminated the smaller SDP is solved (and retried) and its
    /// solution completed to one of `sdp`. Returns the solution, whether a retry produced
    /// it, and the number of SDPs solved (retries included).
    fn solve_fixed(
        &mut self,
        sdp: &SdpProblem,
        z: &[f64],
    ) -> (Option<moment_relax::SdpSolution>, bool, usize) {
        let t0 = Instant::now();
        if self.eliminated.is_some() {
            let (free_sol, free_retried) = self.solve_eliminated(z, false);
            let caps_hold = match (&self.eliminated, &free_sol) {
                (Some((free, _)), Some(s)) => {
                    matches!(s.status, SdpStatus::Optimal | SdpStatus::Inaccurate)
                        && free.caps_hold(&self.setup, self.small_space(), s)
                }
                _ => false,
            };
            let mut solves = 1 + usize::from(free_retried);
            let (sol, retried, with_caps) = if caps_hold {
                (free_sol, free_retried, false)
            } else {
                let (capped_sol, capped_retried) = self.solve_eliminated(z, true);
                solves += 1 + usize::from(capped_retried);
                match capped_sol {
                    // Iterations are counted over every solve of the projection.
                    Some(mut s) => {
                        s.iterations += free_sol.as_ref().map_or(0, |f| f.iterations);
                        (Some(s), free_retried || capped_retried, true)
                    }
                    // No capped solution at all: the capless multipliers still certify a
                    // bound (the caps' multipliers are 0), but its point is not feasible.
                    None => (
                        free_sol.map(|mut s| {
                            s.status = SdpStatus::Failed;
                            s
                        }),
                        free_retried,
                        false,
                    ),
                }
            };
            let Some((free, capped)) = &self.eliminated else { return (None, false, 0) };
            let used = if with_caps { capped } else { free };
            let sol = sol.map(|s| {
                let mut s = used.complete(&self.setup, self.small_space(), sdp, s);
                s.solve_time_s = t0.elapsed().as_secs_f64();
                s
            });
            return (sol, retried, solves);
        }
        let ipm = &self.settings.ipm;
        let sol = match &self.chordal {
            Some(ch) => match ch.objective(&sdp.c_blocks) {
                Ok(c) => cached_solve(&mut self.ipm, ch.problem(), &c, sdp, ipm)
                    .map(|s| ch.recover(sdp, s)),
                Err(_) => NativeIpm::new(ipm.clone()).solve(sdp).ok(),
            },
            None => cached_solve(&mut self.ipm, sdp, &sdp.c_blocks, sdp, ipm),
        }
        .map(|mut s| {
            s.solve_time_s = t0.elapsed().as_secs_f64();
            s
        });
        let (sol, retried) = self.retry_failed(sdp, z, sol, self.layout.offset);
        (sol, retried, 1 + usize::from(retried))
    }

    /// The SDP with s eliminated, without or with the caps, for z: solved in its cached
    /// workspace and retried if it fails.
    fn solve_eliminated(
        &mut self,
        z: &[f64],
        caps: bool,
    ) -> (Option<moment_relax::SdpSolution>, bool) {
        let Some((free, capped)) = &self.eliminated else { return (None, false) };
        let el = if caps { capped } else { free };
        let Ok(c) = self.small_space().lifted_objective(&self.setup, &el.relaxation, z) else {
            return (None, false);
        };
        let cache = if caps { &mut self.ipm_capped } else { &mut self.ipm };
        let sol =
            cached_solve(cache, &el.sdp, std::slice::from_ref(&c), &el.sdp, &self.settings.ipm);
        if sol.as_ref().is_some_and(|s| s.status != SdpStatus::Failed) {
            return (sol, false);
        }
        let mut small = el.sdp.clone();
        small.c_blocks[0] = c;
        self.retry_failed(&small, z, sol, 0)
    }

    /// Projects `target` (only its (x, λ, u) part is read) and returns the full report. A
    /// non-finite or short target gives status `Failed` with δ = the target's prefix.
    pub fn solve(&mut self, target: &[f64]) -> SdpProjectionReport {
        let t0 = Instant::now();
        let nz = self.setup.dims.n_z();
        let mut rep = SdpProjectionReport {
            kind: self.kind,
            status: ProjectionStatus::Failed,
            delta: target.iter().copied().take(nz).collect(),
            objective: f64::INFINITY,
            sdp_status: SdpStatus::Failed,
            sdp_primal: f64::NAN,
            sdp_dual: f64::NAN,
            lower_bound: None,
            dual_slack_min_eig: None,
            eta: None,
            rank: None,
            eig_ratio: None,
            residuals: Residuals::default(),
            ipm_iterations: 0,
            sdp_solves: 0,
            ipm_retried: false,
            sdp_size: (0, 0),
            svd: None,
            rounding: None,
            big_m_valid: None,
            order2_lower_bound: None,
            sdp_time_s: 0.0,
            time_s: 0.0,
        };
        let Ok(z) = self.target_z(target) else {
            rep.time_s = t0.elapsed().as_secs_f64();
            return rep;
        };
        let ts = Instant::now();
        // The box point can be missing only for sdp-tight with bounds: no complementary
        // point for the box, i.e. the exact B&B (if enabled) found none either.
        let no_box = |rep: &mut SdpProjectionReport, rounder: &ModeRounder| {
            rep.status = if rounder.exact_proved_infeasible() {
                ProjectionStatus::Infeasible
            } else {
                ProjectionStatus::Failed
            };
            rep.time_s = t0.elapsed().as_secs_f64();
        };
        let mut lazy_counts = None;
        let (sdp, warm, bases, order1, sol) = if self.lazy_rlt() {
            let Ok(LazySolve { warm, retried, solves, iterations, last: Some((sdp, sol)) }) =
                self.solve_tight_lazy(&z)
            else {
                no_box(&mut rep, &self.rounder);
                return rep;
            };
            rep.ipm_retried = retried;
            lazy_counts = Some((solves, iterations));
            rep.sdp_size = (sdp.blocks[0], sdp.constraints.len());
            (sdp, warm, Vec::new(), None, sol)
        } else {
            let Ok((sdp, warm, bases)) = self.sdp_for(&z) else {
                no_box(&mut rep, &self.rounder);
                return rep;
            };
            rep.sdp_size = (sdp.blocks[0], sdp.constraints.len());
            // With partial order-2 blocks the order-1 relaxation is solved too: both bounds
            // are certified and the larger is reported, because the larger SDP's IPM solution
            // is less exact and its bound can come out below order 1's by ~1e-6 (relative).
            let order1 = if bases.is_empty() {
                None
            } else {
                self.tight_relaxation_with(&z, false).ok().map(|(r, _)| {
                    let sdp1 = r.sdp().clone();
                    let (sol1, _) = self.solve_sdp(&sdp1, &z);
                    (sdp1, sol1)
                })
            };
            let (mut sol, retried, solves) = if self.base.is_some() {
                self.solve_fixed(&sdp, &z)
            } else {
                let (sol, retried) = self.solve_sdp(&sdp, &z);
                (sol, retried, 1 + usize::from(retried))
            };
            rep.ipm_retried = retried;
            rep.sdp_solves = solves + usize::from(order1.is_some());
            if sol.as_ref().is_none_or(|s| s.status == SdpStatus::Failed)
                && let Some((sdp1, sol1)) = order1.as_ref()
                && sol1.as_ref().is_some_and(|s| s.status != SdpStatus::Failed)
            {
                // The order-2 solve failed: fall back to the order-1 solution for the
                // rounding and the report (its bound is computed below in any case).
                sol = sol1.clone();
                rep.sdp_size = (sdp1.blocks[0], sdp1.constraints.len());
            }
            (sdp, warm, bases, order1, sol)
        };
        rep.sdp_time_s = ts.elapsed().as_secs_f64();

        let off = self.layout.offset;
        let mut candidates = Vec::new();
        let mut spectrum = None;
        if let Some(sol) = &sol {
            rep.sdp_status = sol.status;
            rep.sdp_primal = sol.primal_objective;
            rep.sdp_dual = sol.dual_objective;
            rep.residuals = sol.residuals;
            rep.ipm_iterations = sol.iterations;
            if let Some((solves, iterations)) = lazy_counts {
                rep.sdp_solves = solves;
                rep.ipm_iterations = iterations;
            }
            if matches!(sol.status, SdpStatus::Optimal | SdpStatus::Inaccurate) {
                spectrum = match &self.coords {
                    Some(c) => {
                        let (x, off) = (&sol.x_blocks[0], self.layout.offset);
                        c.lifted_spectrum(x, &z, off, self.settings.rank_tol)
                    }
                    None => bound::moment_spectrum(&sol.x_blocks[0], self.settings.rank_tol),
                };
            }
        }
        if let Some(sp) = &spectrum {
            rep.rank = Some(sp.rank);
            rep.eig_ratio = Some(sp.ratio);
            candidates.push(self.rounder.mode_of(&self.setup, &sp.first_moments[off..]));
            if let Some(v) = &sp.top_vector {
                let d = &v[off..];
                candidates.push(self.rounder.mode_of(&self.setup, d));
                let objective = self.rounder.objective(d, &z);
                let (comp, feas) = self.setup.violations(d);
                let f = rep.sdp_primal;
                rep.svd = Some(SvdRounding {
                    delta: d.to_vec(),
                    objective,
                    complementarity_violation: comp,
                    feasibility_violation: feas,
                    eta: (objective - f) / (1.0 + f.abs() + objective.abs()),
                });
            }
        } else {
            candidates.push(self.rounder.mode_of(&self.setup, &z));
        }
        let mut rounded = self.rounder.round(&z, &candidates);
        // sdp-tight's box point is feasible too: keep the better of the two.
        if let Some(w) = warm
            && rounded.as_ref().is_none_or(|r| w.objective < r.objective)
        {
            rounded = Some(Rounded { qps: rounded.as_ref().map_or(w.qps, |r| r.qps), ..w });
        }

        match rounded {
            Some(r) => {
                rep.rounding = Some(RoundingInfo {
                    lambda_zero: r.lambda_zero.clone(),
                    hamming: r.hamming,
                    mode_qps: r.qps,
                    exact_fallback: r.exact_fallback,
                });
                let n_x = self.setup.dims.n_x;
                let nl = self.setup.dims.n_lambda;
                let (lo, hi) = bound::trust_box(&z, &self.u_inv_diag, r.objective, n_x..n_x + nl);
                let extra = if self.kind == SdpRelaxationKind::Miqp { nl as f64 } else { 0.0 };
                // In coordinates v = (λ, w_B): the forces' box and the basis rows' caps.
                let v_norm_sq = match &self.coords {
                    Some(c) => {
                        let caps = self.row_caps(&lo, &hi);
                        let lam = n_x..n_x + nl;
                        bound::box_norm_sq(&lo[lam.clone()], &hi[lam])
                            + c.basis().iter().map(|&i| caps[i] * caps[i]).sum::<f64>()
                    }
                    None => bound::box_norm_sq(&lo, &hi),
                };
                let trace = 1.0 + extra + v_norm_sq;
                // One trace bound per block; a block of unknown kind leaves no safe bound.
                let traces: Option<Vec<f64>> = std::iter::once(Some(trace))
                    .chain(bases.iter().map(|k| bound::block_trace_bound(k, &lo, &hi)))
                    .collect();
                if self.kind == SdpRelaxationKind::Miqp {
                    let caps = self.row_caps(&lo, &hi);
                    let m = self.setup.big_m;
                    rep.big_m_valid = Some((0..nl).all(|i| hi[n_x + i] <= m && caps[i] <= m));
                }
                // The bound holds for any multipliers y, so even a failed solve's y is used
                // (it is then merely weak).
                let mut certified = sol
                    .as_ref()
                    .zip(traces.as_ref())
                    .and_then(|(s, t)| bound::safe_lower_bound(&sdp, &s.y, t));
                if let Some((sdp1, sol1)) = &order1 {
                    rep.order2_lower_bound = certified.map(|(lb, _)| lb.min(r.objective));
                    let one =
                        sol1.as_ref().and_then(|s| bound::safe_lower_bound(sdp1, &s.y, &[trace]));
                    if let Some(o) = one
                        && certified.is_none_or(|c| o.0 > c.0)
                    {
                        certified = Some(o);
                    }
                }
                if let Some((lb, lmin)) = certified {
                    rep.dual_slack_min_eig = Some(lmin);
                    if rep.big_m_valid != Some(false) {
                        // ρ* ≤ ρ̂, so clipping at ρ̂ only removes roundoff.
                        let lb = lb.min(r.objective);
                        rep.lower_bound = Some(lb);
                        rep.eta = Some((r.objective - lb) / (1.0 + lb.abs() + r.objective.abs()));
                    }
                }
                rep.status = match rep.eta {
                    Some(eta) if eta <= self.settings.optimality_eta => ProjectionStatus::Optimal,
                    _ => ProjectionStatus::Feasible,
                };
                rep.objective = r.objective;
                rep.delta = r.delta;
            }
            None => {
                let proven = sol.as_ref().is_some_and(|s| s.status == SdpStatus::Infeasible)
                    && self.kind != SdpRelaxationKind::Miqp;
                rep.status = if proven || self.rounder.exact_proved_infeasible() {
                    ProjectionStatus::Infeasible
                } else {
                    ProjectionStatus::Failed
                };
            }
        }
        rep.time_s = t0.elapsed().as_secs_f64();
        rep
    }
}

impl Projection for SdpProjection {
    fn project(&mut self, target: &[f64], delta: &mut [f64]) -> ProjectionStats {
        let rep = self.solve(target);
        let nz = self.setup.dims.n_z();
        delta.copy_from_slice(target);
        if rep.status.is_success() {
            delta[..nz].copy_from_slice(&rep.delta);
            if self.setup.with_eta {
                // η carries w in C3+; the SDP methods do not use it, but keep it consistent.
                let w = self.setup.slack(&rep.delta);
                delta[nz..].copy_from_slice(&w);
            }
        }
        let mut st = ProjectionStats::new(
            rep.status,
            if rep.status.is_success() { rep.objective } else { 0.0 },
        );
        st.lower_bound = rep.lower_bound;
        st.rank = rep.rank;
        st.iterations = rep.ipm_iterations;
        st.time_s = rep.time_s;
        self.last = Some(rep);
        st
    }

    fn reset_warm_start(&mut self) {
        self.rlt_active.fill(false);
    }

    /// Rebuilds the projection for `setup` and keeps only `sdp-tight`'s lazy RLT working
    /// set (the products that carried weight at this knot before the LCS changed). That set
    /// changes the number of SDP solves, and the answer only within the IPM's tolerance:
    /// the final SDP's optimum satisfies every RLT product either way.
    fn update_setup(&mut self, setup: &ProjectionSetup) -> Result<bool, C3Error> {
        let mut fresh = Self::new(setup.clone(), self.kind, self.settings.clone())?;
        fresh.rlt_active = std::mem::take(&mut self.rlt_active);
        *self = fresh;
        Ok(true)
    }

    /// Copies the leader's freshly updated data (same setup), keeping this knot's working set.
    fn update_like(&mut self, leader: &dyn Projection) -> bool {
        let Some(leader) = leader.as_any().and_then(|a| a.downcast_ref::<SdpProjection>()) else {
            return false;
        };
        if leader.kind != self.kind || leader.settings != self.settings {
            return false;
        }
        let active = std::mem::take(&mut self.rlt_active);
        *self = leader.clone();
        self.rlt_active = active;
        self.last = None;
        true
    }

    fn as_any(&self) -> Option<&dyn std::any::Any> {
        Some(self)
    }

    fn boxed_clone(&self) -> Option<Box<dyn Projection>> {
        // The relaxation's constraints and the mode rounder are per-setup, so a copy skips
        // rebuilding them; the copy starts without a last report.
        let mut copy = self.clone();
        copy.last = None;
        Some(Box::new(copy))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lcs_model::Dims;

    /// The per-target path (constraints built once, C re-lifted) emits the same SDP as a
    /// relaxation built from scratch for that target, in δ and in complementarity
    /// coordinates.
    #[test]
    fn relifting_c_matches_a_fresh_relaxation() {
        let dims = Dims { n_x: 2, n_lambda: 2, n_u: 1 };
        let e = Mat::from_fn(2, 2, |i, j| (i + 2 * j) as f64 - 1.5);
        let f = Mat::from_fn(2, 2, |i, j| if i == j { 2.0 } else { 0.3 * (i as f64 - j as f64) });
        let h = Mat::from_fn(2, 1, |i, _| 0.5 - i as f64);
        let u = Mat::from_fn(5, 5, |i, j| if i == j { 2.0 + i as f64 } else { 0.1 });
        let setup =
            ProjectionSetup::new(dims, e, f, h, vec![-0.5, 0.25], u, false, 20.0).expect("setup");
        let z = [0.3, -1.2, 0.8, -0.4, 2.0];
        for (kind, reduce) in [
            (SdpRelaxationKind::Lcp, false),
            (SdpRelaxationKind::Miqp, false),
            (SdpRelaxationKind::Lcp, true),
            (SdpRelaxationKind::Miqp, true),
        ] {
            let settings = SdpSettings { reduce, ..SdpSettings::default() };
            let mut p = SdpProjection::new(setup.clone(), kind, settings).expect("new");
            assert_eq!(p.reduced(), reduce);
            let (fast, _, _) = p.sdp_for(&z).expect("sdp");
            let fresh = match kind {
                _ if !reduce => p.relaxation(&z).expect("relaxation"),
                SdpRelaxationKind::Lcp => {
                    Relaxation::new(&relax::lcp_pop(&p.setup, p.space(), &z), 1).expect("lcp")
                }
                _ => Relaxation::new(&relax::miqp_pop(&p.setup, p.space(), &z), 1).expect("miqp"),
            }
            .sdp()
            .clone();
            let mut a = fast.c_blocks[0].to_dense();
            a[(0, 0)] += fast.offset;
            let mut b = fresh.c_blocks[0].to_dense();
            b[(0, 0)] += fresh.offset;
            for i in 0..a.nrows() {
                for j in 0..a.ncols() {
                    assert!((a[(i, j)] - b[(i, j)]).abs() <= 1e-13, "{kind:?} C({i}, {j})");
                }
            }
            assert_eq!(fast.constraints, fresh.constraints, "{kind:?}");
        }
    }

    /// A projector's second target reuses its IPM workspace and answers bit for bit as a
    /// fresh projector does.
    #[test]
    fn a_reused_workspace_answers_as_a_fresh_projector() {
        let dims = Dims { n_x: 2, n_lambda: 3, n_u: 1 };
        let e = Mat::from_fn(3, 2, |i, j| (i + 2 * j) as f64 * 0.4 - 0.7);
        let f = Mat::from_fn(3, 3, |i, j| if i == j { 1.5 } else { 0.2 * (i as f64 - j as f64) });
        let h = Mat::from_fn(3, 1, |i, _| 0.5 - 0.3 * i as f64);
        let u = Mat::from_fn(6, 6, |i, j| if i == j { 1.0 + 0.5 * i as f64 } else { 0.0 });
        let setup = ProjectionSetup::new(dims, e, f, h, vec![-0.5, 0.25, 0.1], u, false, 50.0)
            .expect("setup");
        let z1 = [0.3, -1.2, 0.8, -0.4, 1.0, 0.2];
        let z2 = [-0.6, 0.4, -0.3, 0.9, -0.2, 0.7];
        for kind in [SdpRelaxationKind::Lcp, SdpRelaxationKind::Miqp] {
            let mut reused =
                SdpProjection::new(setup.clone(), kind, SdpSettings::default()).expect("new");
            let _ = reused.solve(&z1);
            assert!(reused.ipm.0.is_some(), "{kind:?}: no workspace kept");
            let a = reused.solve(&z2);
            let b = SdpProjection::new(setup.clone(), kind, SdpSettings::default())
                .expect("new")
                .solve(&z2);
            assert_eq!(a.ipm_iterations, b.ipm_iterations, "{kind:?}");
            assert_eq!(a.sdp_dual.to_bits(), b.sdp_dual.to_bits(), "{kind:?}");
            assert_eq!(a.lower_bound.map(f64::to_bits), b.lower_bound.map(f64::to_bits));
            assert_eq!(a.delta, b.delta, "{kind:?}");
        }
    }
}
