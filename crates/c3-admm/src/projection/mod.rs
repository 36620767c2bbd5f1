//! The per-knot projection of C3 onto the complementarity set.
//!
//! For one knot, with δ = (x, λ, u) (and, for C3+, η) and the target t = z + w,
//!
//! ```text
//! δ = argmin (δ − t)ᵀ U (δ − t)  s.t.  0 ≤ λ ⊥ E x + F λ + H u + c ≥ 0.
//! ```
//!
//! Every method implements [`Projection`]; [`ProjectionMethod`] is the closed set of
//! methods, one variant per `c3 project --method` name. **Adding a method** (e.g. the SDP
//! relaxations) is a new module with a type implementing [`Projection`], one variant in
//! [`ProjectionMethod`] (with its name in [`ProjectionMethod::name`] and `ALL`) and one arm
//! in [`ProjectionMethod::build`].

mod admm;
mod c3plus;
mod lcp;
mod miqp;
mod mode_qp;
pub mod qcqp;
pub mod sdp;

use std::fmt;
use std::str::FromStr;

use bnb_miqp::PairSide;
use faer::Mat;
use lcs_model::{Dims, Lcs};
use serde::{Deserialize, Serialize};

use crate::check::{Definiteness, check_mat, check_vec, check_weight};
use crate::dense::Dm;
use crate::error::C3Error;
use crate::options::C3Options;

pub use admm::AdmmProjection;
pub use c3plus::C3PlusProjection;
pub use lcp::LcpProjection;
pub use miqp::{MiqpBigMProjection, MiqpProjection};
pub use sdp::{SdpProjection, SdpProjectionSettings, SdpRelaxationKind, SdpSettings};

/// How a projection ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProjectionStatus {
    /// δ is a proven optimum (within the method's gap).
    Optimal,
    /// δ is complementary and feasible, but not proven optimal.
    Feasible,
    /// The method proved that no complementary point exists.
    Infeasible,
    /// The method found no complementary point (δ is the method's best effort, or the
    /// target when it has none).
    Failed,
}

impl ProjectionStatus {
    /// True for `Optimal` and `Feasible`.
    pub fn is_success(self) -> bool {
        matches!(self, Self::Optimal | Self::Feasible)
    }
}

/// What one projection reports besides δ.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProjectionStats {
    /// Outcome.
    pub status: ProjectionStatus,
    /// (δ − t)ᵀU(δ − t) at the returned δ.
    pub objective: f64,
    /// A valid lower bound on the optimum, when the method proves one.
    pub lower_bound: Option<f64>,
    /// Branch-and-bound nodes, for the B&B methods.
    pub nodes: Option<usize>,
    /// Inner iterations (QP iterations, Lemke pivots, inner ADMM steps) where defined.
    pub iterations: usize,
    /// Rank of the relaxation's moment matrix (SDP methods only).
    pub rank: Option<usize>,
    /// Wall time of this projection in seconds.
    pub time_s: f64,
}

impl ProjectionStats {
    pub(crate) fn new(status: ProjectionStatus, objective: f64) -> Self {
        Self {
            status,
            objective,
            lower_bound: None,
            nodes: None,
            iterations: 0,
            rank: None,
            time_s: 0.0,
        }
    }
}

/// One knot's projection, set up for fixed (E, F, H, c, U) and called once per ADMM
/// iteration with a new target.
///
/// Implementations may keep warm-start state between calls;
/// [`reset_warm_start`](Projection::reset_warm_start) must make the next call independent
/// of the previous ones.
/// They must not panic on any finite target.
pub trait Projection: Send {
    /// Writes the projection of `target` (length n_c) into `delta` (length n_c).
    fn project(&mut self, target: &[f64], delta: &mut [f64]) -> ProjectionStats;

    /// Forgets warm-start state.
    fn reset_warm_start(&mut self) {}

    /// A copy with the same setup and state, if the method supports it. When all knots
    /// share one LCS the solver builds one projector and clones it, which skips the
    /// repeated setup work (factorizations) of the others. `None` means "build each".
    fn boxed_clone(&self) -> Option<Box<dyn Projection>> {
        None
    }

    /// For the B&B methods: the mode (per pair, which side is zero) found at the first ADMM
    /// iteration of the latest solve, if any.
    fn warm_mode(&self) -> Option<&[PairSide]> {
        None
    }

    /// Seeds the first call of a freshly built projector with `mode` (the
    /// [`warm_mode`](Projection::warm_mode) of the projector it replaces after an LCS
    /// change). Changes only the search effort, never the result; a mode of the wrong length
    /// is ignored.
    fn seed_warm_mode(&mut self, _mode: &[PairSide]) {}

    /// Replaces the knot's data by `setup` (same dimensions, metric and method) in place,
    /// reusing the projector's buffers, after an LCS change. Afterwards the projector must
    /// behave exactly like a new one built from `setup` and seeded
    /// ([`seed_warm_mode`](Projection::seed_warm_mode)) with this one's
    /// [`warm_mode`](Projection::warm_mode). `Ok(false)` (the default) means "not
    /// supported": the solver then builds a new projector.
    fn update_setup(&mut self, _setup: &ProjectionSetup) -> Result<bool, C3Error> {
        Ok(false)
    }

    /// Like [`update_setup`](Projection::update_setup) with the data of `leader`, a
    /// projector of the same method that was just updated to the same setup (knots
    /// sharing one LCS), so nothing is recomputed. `false` (the default) means "not
    /// supported"; the solver then calls `update_setup`.
    fn update_like(&mut self, _leader: &dyn Projection) -> bool {
        false
    }

    /// `self` as [`Any`](std::any::Any), for [`update_like`](Projection::update_like) to
    /// recognise a leader of its own type. `None` by default.
    fn as_any(&self) -> Option<&dyn std::any::Any> {
        None
    }
}

/// The data of one knot's projection.
///
/// The consensus vector is δ = (x, λ, u), or (x, λ, u, η) when `with_eta` (C3+).
#[derive(Debug, Clone, PartialEq)]
pub struct ProjectionSetup {
    /// Dimensions (n_x, n_λ, n_u).
    pub dims: Dims,
    /// E, n_λ × n_x.
    pub e: Mat<f64>,
    /// F, n_λ × n_λ.
    pub f: Mat<f64>,
    /// H, n_λ × n_u.
    pub h: Mat<f64>,
    /// c, length n_λ.
    pub c: Vec<f64>,
    /// The metric U, n_c × n_c, symmetric positive semidefinite (definite for the B&B).
    pub u: Mat<f64>,
    /// Whether δ carries η (C3+).
    pub with_eta: bool,
    /// The big-M of `miqp-bigm` (bounds λ and w).
    pub big_m: f64,
}

impl ProjectionSetup {
    /// Validates the data: shapes, finiteness, U symmetric positive semidefinite, big_m > 0.
    pub fn new(
        dims: Dims,
        e: Mat<f64>,
        f: Mat<f64>,
        h: Mat<f64>,
        c: Vec<f64>,
        u: Mat<f64>,
        with_eta: bool,
        big_m: f64,
    ) -> Result<Self, C3Error> {
        let Dims { n_x, n_lambda: nl, n_u } = dims;
        check_mat("E", &e, nl, n_x)?;
        check_mat("F", &f, nl, nl)?;
        check_mat("H", &h, nl, n_u)?;
        check_vec("c", &c, nl)?;
        let n_c = dims.n_z() + if with_eta { nl } else { 0 };
        check_weight("U", &u, n_c, Definiteness::SemiDefinite)?;
        if !(big_m.is_finite() && big_m > 0.0) {
            return Err(C3Error::param("big_m", big_m, "must be finite and positive"));
        }
        Ok(Self { dims, e, f, h, c, u, with_eta, big_m })
    }

    /// The setup for one knot of an LCS, with a diagonal metric.
    pub fn from_lcs(
        lcs: &Lcs,
        u_diag: &[f64],
        with_eta: bool,
        big_m: f64,
    ) -> Result<Self, C3Error> {
        let n = u_diag.len();
        let u = Mat::from_fn(n, n, |i, j| if i == j { u_diag[i] } else { 0.0 });
        Self::new(
            lcs.dims(),
            lcs.e().clone(),
            lcs.f().clone(),
            lcs.h().clone(),
            lcs.c().to_vec(),
            u,
            with_eta,
            big_m,
        )
    }

    /// Length of the consensus vector.
    pub fn n_c(&self) -> usize {
        self.dims.n_z() + if self.with_eta { self.dims.n_lambda } else { 0 }
    }

    /// `w = E x + F λ + H u + c` at δ (only the (x, λ, u) part is read).
    pub fn slack(&self, delta: &[f64]) -> Vec<f64> {
        let mut w = self.c.clone();
        self.slack_into(delta, &mut w);
        w
    }

    pub(crate) fn slack_into(&self, delta: &[f64], w: &mut [f64]) {
        let Dims { n_x, n_lambda: nl, n_u } = self.dims;
        w.copy_from_slice(&self.c);
        for i in 0..nl {
            let mut s = 0.0;
            for j in 0..n_x {
                s += self.e[(i, j)] * delta[j];
            }
            for j in 0..nl {
                s += self.f[(i, j)] * delta[n_x + j];
            }
            for j in 0..n_u {
                s += self.h[(i, j)] * delta[n_x + nl + j];
            }
            w[i] += s;
        }
    }

    /// Complementarity and feasibility of δ with respect to the true rows
    /// w = Ex + Fλ + Hu + c: `(max_i |λ_i w_i|, max(0, −min(λ, w)))`.
    pub fn violations(&self, delta: &[f64]) -> (f64, f64) {
        let nl = self.dims.n_lambda;
        let w = self.slack(delta);
        let lam = &delta[self.dims.n_x..self.dims.n_x + nl];
        let comp = lam.iter().zip(&w).map(|(l, w)| (l * w).abs()).fold(0.0, f64::max);
        let feas = lam.iter().chain(&w).fold(0.0f64, |a, &v| a.max(-v));
        (comp, feas)
    }

    /// The row block A = [[0 I 0]; [E F H]] and b = [0; c] of the constraint
    /// `A δ + b ≥ 0` over (x, λ, u), with the complementary pairs (i, n_λ + i).
    pub fn complementarity_rows(&self) -> (Mat<f64>, Vec<f64>, Vec<(usize, usize)>) {
        let Dims { n_x, n_lambda: nl, n_u } = self.dims;
        let nz = self.dims.n_z();
        let mut a = Mat::<f64>::zeros(2 * nl, nz);
        for i in 0..nl {
            a[(i, n_x + i)] = 1.0;
            for j in 0..n_x {
                a[(nl + i, j)] = self.e[(i, j)];
            }
            for j in 0..nl {
                a[(nl + i, n_x + j)] = self.f[(i, j)];
            }
            for j in 0..n_u {
                a[(nl + i, n_x + nl + j)] = self.h[(i, j)];
            }
        }
        let mut b = vec![0.0; 2 * nl];
        b[nl..].copy_from_slice(&self.c);
        (a, b, (0..nl).map(|i| (i, nl + i)).collect())
    }

    /// The projection as bnb-miqp's [`CcProblem`](bnb_miqp::CcProblem): v = δ = (x, λ, u),
    /// rows λ ≥ 0 and w = Ex + Fλ + Hu + c ≥ 0 ([`Self::complementarity_rows`]), pairs
    /// (i, n_λ + i), weight U on (x, λ, u). `CcSolver` on it gives the exact projection, as
    /// the `miqp` method does.
    pub fn cc_problem(&self) -> bnb_miqp::CcProblem {
        let (a, b, pairs) = self.complementarity_rows();
        bnb_miqp::CcProblem { u: self.u_z(), a, b, pairs }
    }

    /// The (x, λ, u) block of U.
    pub(crate) fn u_z(&self) -> Mat<f64> {
        let nz = self.dims.n_z();
        Mat::from_fn(nz, nz, |i, j| self.u[(i, j)])
    }

    pub(crate) fn u_dense(&self) -> Dm {
        Dm::from_mat(&self.u)
    }
}

/// The projection methods, one per `c3 project --method` name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[non_exhaustive]
pub enum ProjectionMethod {
    /// Exact: branch and bound on the complementarity pairs (`bnb-miqp` `CcSolver`).
    #[serde(rename = "miqp")]
    Miqp,
    /// Exact for the report's big-M model (`bnb-miqp` `BigMSolver`, M = `big_m`).
    #[serde(rename = "miqp-bigm")]
    MiqpBigM,
    /// Keep x and u of the target; λ from Lemke on LCP(F, Ex + Hu + c).
    #[serde(rename = "lcp")]
    Lcp,
    /// The reference's nonconvex inner-ADMM heuristic (QP step + exact projection onto
    /// λᵀw = 0), optionally polished to a complementary point.
    #[serde(rename = "admm")]
    Admm,
    /// The C3+ closed-form per-pair rule on (λ, η), with η added to the QP.
    #[serde(rename = "c3plus")]
    C3Plus,
    /// The report's Proposition 1 (LCP-based SDP), rounded to a complementary point.
    #[serde(rename = "sdp-lcp")]
    SdpLcp,
    /// The report's Proposition 2 (MIQP-based SDP with big-M), rounded.
    #[serde(rename = "sdp-miqp")]
    SdpMiqp,
    /// Per-pair complementarity and RLT products on Proposition 1, rounded.
    #[serde(rename = "sdp-tight")]
    SdpTight,
}

impl ProjectionMethod {
    /// Every method, in the order of the CLI help.
    pub const ALL: &'static [ProjectionMethod] = &[
        Self::Miqp,
        Self::MiqpBigM,
        Self::Lcp,
        Self::Admm,
        Self::C3Plus,
        Self::SdpLcp,
        Self::SdpMiqp,
        Self::SdpTight,
    ];

    /// The `--method` name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Miqp => "miqp",
            Self::MiqpBigM => "miqp-bigm",
            Self::Lcp => "lcp",
            Self::Admm => "admm",
            Self::C3Plus => "c3plus",
            Self::SdpLcp => "sdp-lcp",
            Self::SdpMiqp => "sdp-miqp",
            Self::SdpTight => "sdp-tight",
        }
    }

    /// Whether C3 with this method carries the slack η in its consensus vector.
    pub fn uses_eta(self) -> bool {
        matches!(self, Self::C3Plus)
    }

    /// Whether the method needs U positive definite on (x, λ, u).
    pub fn needs_definite_u(self) -> bool {
        matches!(
            self,
            Self::Miqp
                | Self::MiqpBigM
                | Self::Admm
                | Self::SdpLcp
                | Self::SdpMiqp
                | Self::SdpTight
        )
    }

    /// Builds this method's projector for one knot.
    pub fn build(
        self,
        setup: ProjectionSetup,
        options: &C3Options,
    ) -> Result<Box<dyn Projection>, C3Error> {
        if self.needs_definite_u() {
            let nz = setup.dims.n_z();
            check_weight("U", &setup.u_z(), nz, Definiteness::Definite)?;
        }
        Ok(match self {
            Self::Miqp => Box::new(MiqpProjection::with_warm_start(
                setup,
                &options.miqp,
                options.warm_start,
                options.admm_iter,
            )?),
            Self::MiqpBigM => Box::new(MiqpBigMProjection::new(setup, &options.miqp)?),
            Self::Lcp => Box::new(LcpProjection::new(setup)),
            Self::Admm => Box::new(AdmmProjection::new(setup, &options.admm_projection)?),
            Self::C3Plus => Box::new(C3PlusProjection::new(setup)?),
            Self::SdpLcp => Box::new(sdp_projection(setup, SdpRelaxationKind::Lcp, options)?),
            Self::SdpMiqp => Box::new(sdp_projection(setup, SdpRelaxationKind::Miqp, options)?),
            Self::SdpTight => Box::new(sdp_projection(setup, SdpRelaxationKind::Tight, options)?),
        })
    }
}

/// The SDP projections take their settings from [`C3Options::sdp`].
fn sdp_projection(
    setup: ProjectionSetup,
    kind: SdpRelaxationKind,
    options: &C3Options,
) -> Result<SdpProjection, C3Error> {
    SdpProjection::new(setup, kind, options.sdp.clone())
}

impl fmt::Display for ProjectionMethod {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown `--method` name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown projection method {0:?}; expected one of miqp, miqp-bigm, lcp, admm, c3plus, sdp-lcp, sdp-miqp, sdp-tight"
)]
pub struct UnknownMethod(pub String);

impl FromStr for ProjectionMethod {
    type Err = UnknownMethod;
    fn from_str(s: &str) -> Result<Self, UnknownMethod> {
        Self::ALL
            .iter()
            .copied()
            .find(|m| m.name() == s)
            .ok_or_else(|| UnknownMethod(s.to_string()))
    }
}
