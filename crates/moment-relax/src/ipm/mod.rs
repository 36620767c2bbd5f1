//! The native SDP backend: an infeasible primal–dual interior-point method (Mehrotra
//! predictor–corrector, HKM direction) for several PSD blocks plus nonnegative and free
//! variables, with the low-rank Schur-complement evaluation of DSDP/SDPT3.
//!
//! Per iteration it factors X and Z, forms G = Z⁻¹, the Gram matrices Q = WᵀXW and
//! P = WᵀGW of each block's factor dictionary W, and reads every Schur entry
//! M_ij = tr(A_i X A_j G) off them (O(n²R + nR²) plus O(terms²)), then a dense Cholesky of
//! M. Step lengths come from λ_min(L⁻¹ΔL⁻ᵀ). All buffers are allocated in
//! [`IpmWorkspace::new`]; an iteration allocates nothing.
//!
//! Infeasibility is detected from the iterates (as SDPT3 does): a dual ray when bᵀy grows
//! while ‖Aᵀy + Z‖/bᵀy → 0, a primal ray when −⟨C, X⟩ grows while ‖A(X)‖/|⟨C, X⟩| → 0.

mod dense;
mod flat;
mod model;
mod simd;

use std::time::Instant;

use faer::Mat;
use serde::{Deserialize, Serialize};

use crate::error::{RelaxError, check_finite};
use crate::sdp::{SdpProblem, SymMatrix};
use crate::solver::{Residuals, SdpSolution, SdpSolver, SdpStatus};
use dense::Scratch;
use model::Model;

/// Settings of the native interior-point method.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct IpmSettings {
    /// Iteration limit. Default 100.
    pub max_iter: usize,
    /// Relative duality gap target: max(|p − d|, ⟨X, Z⟩)/(1 + |p| + |d|). Default 1e-8.
    pub tol_gap: f64,
    /// Relative primal and dual infeasibility target. Default 1e-8.
    pub tol_feas: f64,
    /// Ray-certificate threshold for the infeasible / unbounded statuses. Default 1e-8.
    pub tol_infeas: f64,
    /// Fraction of the step to the boundary of the cone taken each iteration. Default 0.98.
    pub step_fraction: f64,
    /// Scale the rows to unit norm before solving (and start from scaled identities sized for
    /// them; without it the start is sized by the row norms). Default true.
    pub scale: bool,
    /// With [`IpmSettings::scale`], also divide the objective by its norm. Default false: on
    /// the order-1 relaxations of the 60 public pivoting projections, with both reductions, it
    /// costs iterations (21.5 against 16.0 per solve for Proposition 1, 22.9 against 16.7 for
    /// Proposition 2), and the convergence tests are relative to the objective's size either
    /// way.
    pub scale_objective: bool,
    /// In [`NativeIpm`]'s solve, when the first attempt ends [`SdpStatus::Failed`] or
    /// [`SdpStatus::Inaccurate`], solve again with [`IpmSettings::scale`] flipped and keep the
    /// better of the two (a certificate first, then the smaller largest residual). The
    /// reported iterations and time are those of both attempts. [`IpmWorkspace`] ignores it.
    /// Default true.
    pub retry_scaled: bool,
    /// In [`NativeIpm`]'s solve, replace each PSD block whose constraints see only a subspace
    /// (with an objective positive definite on its complement) by the smaller block of
    /// [`crate::RangeReduction`], an exact reformulation whose solution is mapped back.
    /// [`IpmWorkspace`] ignores it. Default true.
    pub reduce_range: bool,
    /// In [`NativeIpm`]'s solve, first take out of each PSD block the coordinates that
    /// [`crate::LeafElimination`] removes (a binary or ±1 variable that enters only linear
    /// rows of an order-1 relaxation), an exact reformulation whose solution is mapped back.
    /// When a solve with either reduction ends anything but [`SdpStatus::Optimal`], the
    /// original problem is solved as given: the better outcome is kept, and an infeasibility or
    /// unboundedness certificate found on a reduced problem is replaced by the original's
    /// outcome (iterations and time of every attempt reported). [`IpmWorkspace`] ignores it.
    /// Default true.
    pub eliminate_leaves: bool,
    /// In [`NativeIpm`]'s solve, after [`IpmSettings::eliminate_leaves`], project out the
    /// nonnegative variables without cost that [`crate::LinearElimination`] removes (each
    /// pair of a lower and an upper bound on one becomes a row without it), an exact
    /// reformulation whose solution is mapped back; the fallback to the original problem is
    /// that of [`IpmSettings::eliminate_leaves`]. [`IpmWorkspace`] ignores it. Default true.
    pub eliminate_linear: bool,
    /// In the end game (once the best iterate meets the loose tolerances that would make it
    /// [`SdpStatus::Inaccurate`]), when the predictor–corrector step is shorter than 0.1 in
    /// the primal or the dual space, also compute a centering step (σ = 1, no second-order
    /// term) from the same factorization and take it if it is longer. On the 60 public
    /// Proposition 2 relaxations, with session 7's other settings, this settled the one whose
    /// end game stalled (its primal step fell to 0.005 at a gap of 1.4e-8; the retry failed
    /// too, and only the unreduced problem, 62 iterations in all, finished it) in 20
    /// iterations. With [`IpmSettings::refine_below`]'s default it solves one Proposition 1
    /// instance in 18 iterations instead of 41 (15.9 against 16.3 per solve over the 60).
    /// Default true.
    pub rescue_centering: bool,
    /// The Schur-complement solves get two steps of iterative refinement once the relative
    /// gap or the relative primal infeasibility is at most this (`f64::MAX` refines from the
    /// first iteration, as before session 8). Far from the optimum the Schur complement is
    /// well conditioned and a direction's rounding does not matter. Default 1e-6: on the 60
    /// public pivoting relaxations 1.23 against 1.25 ms per solve (Proposition 1) and 1.99
    /// against 2.05 ms (Proposition 2), iterations 15.9 and 16.1 either way; 1e-3 and
    /// 1e-4 changed the end game of the degenerate order-2 MaxCut of K4 (its bound 5e-7 low).
    pub refine_below: f64,
}

impl Default for IpmSettings {
    fn default() -> Self {
        Self {
            max_iter: 100,
            tol_gap: 1e-8,
            tol_feas: 1e-8,
            tol_infeas: 1e-8,
            step_fraction: 0.98,
            scale: true,
            scale_objective: false,
            retry_scaled: true,
            reduce_range: true,
            eliminate_leaves: true,
            eliminate_linear: true,
            rescue_centering: true,
            refine_below: 1e-6,
        }
    }
}

impl IpmSettings {
    fn scales_objective(&self) -> bool {
        self.scale && self.scale_objective
    }

    /// Checks that tolerances are positive and finite, `refine_below` is not negative or NaN,
    /// the step fraction is in (0, 1) and `max_iter ≥ 1`.
    pub fn validate(&self) -> Result<(), RelaxError> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(RelaxError::Parameter {
                    field: name.into(),
                    value: v,
                    why: "must be positive and finite",
                })
            }
        };
        pos("tol_gap", self.tol_gap)?;
        pos("tol_feas", self.tol_feas)?;
        pos("tol_infeas", self.tol_infeas)?;
        if !(self.step_fraction > 0.0 && self.step_fraction < 1.0) {
            return Err(RelaxError::Parameter {
                field: "step_fraction".into(),
                value: self.step_fraction,
                why: "must be in (0, 1)",
            });
        }
        if self.refine_below.is_nan() || self.refine_below < 0.0 {
            return Err(RelaxError::Parameter {
                field: "refine_below".into(),
                value: self.refine_below,
                why: "must be nonnegative (a huge value refines from the first iteration)",
            });
        }
        if self.max_iter == 0 {
            return Err(RelaxError::Parameter {
                field: "max_iter".into(),
                value: 0.0,
                why: "must be at least 1",
            });
        }
        Ok(())
    }
}

/// The native backend (the default). Stateless apart from its settings: each
/// [`SdpSolver::solve`] builds an [`IpmWorkspace`].
#[derive(Debug, Clone, Default)]
pub struct NativeIpm {
    /// The settings.
    pub settings: IpmSettings,
}

impl NativeIpm {
    /// A solver with the given settings.
    pub fn new(settings: IpmSettings) -> Self {
        Self { settings }
    }
}

impl SdpSolver for NativeIpm {
    fn solve(&mut self, problem: &SdpProblem) -> Result<SdpSolution, RelaxError> {
        let t0 = Instant::now();
        problem.validate()?;
        self.settings.validate()?;
        let leaves = if self.settings.eliminate_leaves {
            crate::LeafElimination::new_validated(problem)
        } else {
            None
        };
        let outer = leaves.as_ref().map_or(problem, |l| l.problem());
        let linear = if self.settings.eliminate_linear {
            crate::LinearElimination::new_validated(outer)
        } else {
            None
        };
        let middle = linear.as_ref().map_or(outer, |l| l.problem());
        let reduction = if self.settings.reduce_range {
            crate::RangeReduction::new_validated(middle)
        } else {
            None
        };
        let inner = reduction.as_ref().map_or(middle, |r| r.problem());
        // The reductions build valid problems from a valid one.
        let mut sol = IpmWorkspace::new_validated(inner, &self.settings).solve();
        let reduced = reduction.is_some() || linear.is_some() || leaves.is_some();
        // The reduced problem is retried before the original is tried as given (below): over
        // the 60 public Proposition 2 relaxations both orders cost the same (2.24 and 2.23 ms
        // per solve), and the retry stays at the reduced side.
        if self.settings.retry_scaled
            && matches!(sol.status, SdpStatus::Failed | SdpStatus::Inaccurate)
        {
            let flipped = IpmSettings { scale: !self.settings.scale, ..self.settings.clone() };
            let other = IpmWorkspace::new_validated(inner, &flipped).solve();
            let iterations = sol.iterations + other.iterations;
            if better(&other, &sol) {
                sol = other;
            }
            sol.iterations = iterations;
        }
        // Each map leads to the next one's reduced problem; the last evaluates on `problem`.
        // The range reduction's C − 𝒜ᵀy goes on to the leaf recovery when the two are
        // adjacent; after the linear elimination the leaf problem's rows are not the ones it
        // was formed from, and the leaf recovery forms it from its own.
        let mut dual = Vec::new();
        if let Some(r) = &reduction {
            if linear.is_some() || leaves.is_some() {
                (sol, dual) = r.map_back(middle, sol);
            } else {
                sol = r.recover_valid(problem, sol);
            }
        }
        if let Some(l) = &linear {
            dual.clear();
            sol = if leaves.is_some() {
                l.map_back(outer, sol)
            } else {
                l.recover_valid(problem, sol)
            };
        }
        if let Some(l) = &leaves {
            sol = l.recover_with(problem, sol, dual);
        }
        if reduced {
            // The residuals are the original problem's now: an optimum that misses the
            // tolerances there by more than rounding is reported as such.
            let (res, s) = (sol.residuals, &self.settings);
            if sol.status == SdpStatus::Optimal
                && (res.primal > 100.0 * s.tol_feas
                    || res.dual > 100.0 * s.tol_feas
                    || res.gap > 100.0 * s.tol_gap)
            {
                sol.status = SdpStatus::Inaccurate;
            }
            // Anything but an optimum is settled on the original as given: the reformulations
            // are exact but change the iterates (the original may converge where the reduced
            // problem did not), and an infeasibility or unboundedness certificate found on a
            // reduced problem is only as good as the reduction's numerics.
            if sol.status != SdpStatus::Optimal {
                let plain = NativeIpm::new(IpmSettings {
                    eliminate_leaves: false,
                    eliminate_linear: false,
                    reduce_range: false,
                    ..self.settings.clone()
                })
                .solve(problem)?;
                let iterations = sol.iterations + plain.iterations;
                let certificate =
                    matches!(sol.status, SdpStatus::Infeasible | SdpStatus::Unbounded);
                if certificate || better(&plain, &sol) {
                    sol = plain;
                }
                sol.iterations = iterations;
            }
        }
        sol.solve_time_s = t0.elapsed().as_secs_f64();
        Ok(sol)
    }

    fn name(&self) -> &'static str {
        "native"
    }
}

/// Whether `a` is a better outcome than `b` for the caller: a certificate (optimum,
/// infeasibility, unboundedness) beats an approximate point, which beats a failure; between
/// two of the same kind, the smaller largest residual wins.
fn better(a: &SdpSolution, b: &SdpSolution) -> bool {
    let rank = |s: &SdpSolution| match s.status {
        SdpStatus::Optimal | SdpStatus::Infeasible | SdpStatus::Unbounded => 0,
        SdpStatus::Inaccurate => 1,
        SdpStatus::Failed => 2,
    };
    let worst = |s: &SdpSolution| s.residuals.primal.max(s.residuals.dual).max(s.residuals.gap);
    match rank(a).cmp(&rank(b)) {
        std::cmp::Ordering::Less => true,
        std::cmp::Ordering::Greater => false,
        std::cmp::Ordering::Equal => worst(a) < worst(b),
    }
}

struct BlockWork {
    x: Mat<f64>,
    z: Mat<f64>,
    lx: Mat<f64>,
    lz: Mat<f64>,
    lxinv: Mat<f64>,
    lzinv: Mat<f64>,
    g: Mat<f64>,
    rd: Mat<f64>,
    xrd: Mat<f64>,
    dx: Mat<f64>,
    dz: Mat<f64>,
    dxa: Mat<f64>,
    dza: Mat<f64>,
    t1: Mat<f64>,
    t2: Mat<f64>,
    aty: Mat<f64>,
    adj: Mat<f64>,
    adj_tmp: Mat<f64>,
    cross: Mat<f64>,
    q: Mat<f64>,
    p: Mat<f64>,
    kw: Mat<f64>,
    v: Mat<f64>,
    s: Mat<f64>,
}

impl BlockWork {
    fn new(n: usize, r: usize, nd: usize) -> Self {
        let sq = || Mat::<f64>::zeros(n, n);
        Self {
            x: sq(),
            z: sq(),
            lx: sq(),
            lz: sq(),
            lxinv: sq(),
            lzinv: sq(),
            g: sq(),
            rd: sq(),
            xrd: sq(),
            dx: sq(),
            dz: sq(),
            dxa: sq(),
            dza: sq(),
            t1: sq(),
            t2: sq(),
            aty: sq(),
            adj: sq(),
            adj_tmp: sq(),
            cross: sq(),
            q: Mat::zeros(r, r),
            p: Mat::zeros(r, r),
            kw: Mat::zeros(n, nd),
            v: Mat::zeros(n, nd),
            s: Mat::zeros(nd, nd),
        }
    }
}

/// Bisection levels of the predictor's step lengths ([`IpmWorkspace::solve`]'s affine step).
const AFFINE_STEP_LEVELS: usize = 4;

/// Iterative-refinement steps of each Schur solve (from [`IpmSettings::refine_below`] on).
const KKT_REFINE_STEPS: usize = 2;

/// Below this corrector step length (primal or dual) [`IpmSettings::rescue_centering`] tries a
/// centering step. Applied from the first iteration and replacing the corrector outright,
/// 0.05, 0.1, 0.2 and 0.3 gave 2.13, 2.10, 2.12 and 2.14 ms per solve on the 60 public
/// Proposition 2 relaxations (1.30, 1.29, 1.33, 1.31 ms on Proposition 1).
const RESCUE_STEP: f64 = 0.1;

/// Statistics of one interior-point iteration (scaled internal problem).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IterationInfo {
    /// Primal objective.
    pub pobj: f64,
    /// Dual objective.
    pub dobj: f64,
    /// Relative primal infeasibility.
    pub pinf: f64,
    /// Relative dual infeasibility.
    pub dinf: f64,
    /// Relative gap max(|p − d|, ⟨X, Z⟩)/(1 + |p| + |d|).
    pub gap: f64,
    /// μ = ⟨X, Z⟩/ν.
    pub mu: f64,
    /// Primal step length taken after this point (0 for the last entry).
    pub step_primal: f64,
    /// Dual step length taken after this point.
    pub step_dual: f64,
    /// Centering parameter σ of the step taken (1 for a centering step).
    pub sigma: f64,
    /// Whether the step taken was [`IpmSettings::rescue_centering`]'s centering step in place
    /// of a blocked predictor–corrector step (false when read from a record without it).
    #[serde(default)]
    pub centering: bool,
}

/// The best iterate seen so far (by max(pinf, dinf, gap)): near the end, a nearly singular
/// Schur complement can spoil a step, and the solver then returns the best point.
struct Snapshot {
    merit: f64,
    x: Vec<Mat<f64>>,
    z: Vec<Mat<f64>>,
    y: Vec<f64>,
    xl: Vec<f64>,
    zl: Vec<f64>,
    xf: Vec<f64>,
    rp: Vec<f64>,
    pobj: f64,
    rd2_user: f64,
}

/// A preallocated solve of one SDP with the native method.
pub struct IpmWorkspace {
    settings: IpmSettings,
    model: Model,
    user_blocks: usize,
    user_nlin: usize,
    n_constraints: usize,
    offset: f64,
    bw: Vec<BlockWork>,
    scratch: Scratch,
    // Linear part.
    xl: Vec<f64>,
    zl: Vec<f64>,
    dxl: Vec<f64>,
    dzl: Vec<f64>,
    dxla: Vec<f64>,
    dzla: Vec<f64>,
    dy_aside: Vec<f64>,
    dxf_aside: Vec<f64>,
    refine_steps: usize,
    rdl: Vec<f64>,
    xf: Vec<f64>,
    dxf: Vec<f64>,
    rf: Vec<f64>,
    // Rows.
    y: Vec<f64>,
    dy: Vec<f64>,
    rp: Vec<f64>,
    ax: Vec<f64>,
    schur: Vec<f64>,
    schur_raw: Vec<f64>,
    kkt_r: Vec<f64>,
    kkt_res: Vec<f64>,
    free_res: Vec<f64>,
    free_d: Vec<f64>,
    free_y: Vec<f64>,
    free_s: Vec<f64>,
    // The last evaluation (internal, scaled), for the user-level report.
    last_pobj: f64,
    last_rd2_user: f64,
    c_norm_int: f64,
    best: Snapshot,
    history: Vec<IterationInfo>,
    /// The dual residual is at rounding level: X·Rd terms are dropped.
    rd_zero: bool,
    /// (pinf, dinf, gap) of the current and of the best iterate.
    cur_parts: (f64, f64, f64),
    best_parts: (f64, f64, f64),
}

impl IpmWorkspace {
    /// Validates the problem and settings and allocates every buffer.
    pub fn new(problem: &SdpProblem, settings: &IpmSettings) -> Result<Self, RelaxError> {
        problem.validate()?;
        settings.validate()?;
        Ok(Self::new_validated(problem, settings))
    }

    /// [`Self::new`] on a problem and settings known to be valid.
    fn new_validated(problem: &SdpProblem, settings: &IpmSettings) -> Self {
        let model = Model::new(problem, settings.scale, settings.scales_objective());
        let m = model.m();
        let nmax = model.blocks.iter().map(|b| b.n).max().unwrap_or(0);
        let bw = model.blocks.iter().map(|b| BlockWork::new(b.n, b.r(), b.n_dense())).collect();
        let nl = model.lp_cols.len();
        let nf = model.free_cols.len();
        Self {
            settings: settings.clone(),
            user_blocks: problem.blocks.len(),
            user_nlin: problem.n_lin(),
            n_constraints: problem.constraints.len(),
            offset: problem.offset,
            bw,
            scratch: Scratch::new(nmax, m),
            xl: vec![0.0; nl],
            zl: vec![0.0; nl],
            dxl: vec![0.0; nl],
            dzl: vec![0.0; nl],
            dxla: vec![0.0; nl],
            dzla: vec![0.0; nl],
            dy_aside: vec![0.0; m],
            dxf_aside: vec![0.0; nf],
            refine_steps: KKT_REFINE_STEPS,
            rdl: vec![0.0; nl],
            xf: vec![0.0; nf],
            dxf: vec![0.0; nf],
            rf: vec![0.0; nf],
            y: vec![0.0; m],
            dy: vec![0.0; m],
            rp: vec![0.0; m],
            ax: vec![0.0; m],
            schur: vec![0.0; m * m],
            schur_raw: vec![0.0; m * m],
            kkt_r: vec![0.0; m],
            kkt_res: vec![0.0; m],
            free_res: vec![0.0; nf],
            free_d: vec![0.0; nf],
            free_y: vec![0.0; m * nf],
            free_s: vec![0.0; nf * nf],
            last_pobj: 0.0,
            last_rd2_user: 0.0,
            c_norm_int: 0.0,
            history: Vec::with_capacity(settings.max_iter + 1),
            rd_zero: false,
            cur_parts: (f64::INFINITY, f64::INFINITY, f64::INFINITY),
            best_parts: (f64::INFINITY, f64::INFINITY, f64::INFINITY),
            best: Snapshot {
                merit: f64::INFINITY,
                x: model.blocks.iter().map(|b| Mat::zeros(b.n, b.n)).collect(),
                z: model.blocks.iter().map(|b| Mat::zeros(b.n, b.n)).collect(),
                y: vec![0.0; m],
                xl: vec![0.0; nl],
                zl: vec![0.0; nl],
                xf: vec![0.0; nf],
                rp: vec![0.0; m],
                pobj: 0.0,
                rd2_user: 0.0,
            },
            model,
        }
    }

    /// Replaces the objective of the problem this workspace was built for (C of every block,
    /// `c_lin` and the constant `offset`) and keeps its constraints, so that a family of SDPs
    /// that differ only in the objective (the C3 projection of one knot, whose target moves)
    /// skips rebuilding the internal model; [`IpmWorkspace::solve`] then solves the new SDP
    /// exactly as a workspace built for it would. Shapes and finiteness are checked; that the
    /// constraints are unchanged is the caller's contract.
    pub fn set_objective(
        &mut self,
        c_blocks: &[SymMatrix],
        c_lin: &[f64],
        offset: f64,
    ) -> Result<(), RelaxError> {
        if c_blocks.len() != self.model.blocks.len() {
            return Err(RelaxError::Shape {
                field: "c_blocks".into(),
                expected: format!("{} matrices (one per block)", self.model.blocks.len()),
                found: format!("{}", c_blocks.len()),
            });
        }
        if c_lin.len() != self.user_nlin {
            return Err(RelaxError::Shape {
                field: "c_lin".into(),
                expected: format!("length n_nonneg + n_free = {}", self.user_nlin),
                found: format!("length {}", c_lin.len()),
            });
        }
        check_finite(|| "offset".into(), offset)?;
        for (k, &v) in c_lin.iter().enumerate() {
            check_finite(|| format!("c_lin[{k}]"), v)?;
        }
        for (b, (c, bm)) in c_blocks.iter().zip(&self.model.blocks).enumerate() {
            c.validate(|| format!("c_blocks[{b}]"), bm.n)?;
        }
        self.model.set_objective(c_blocks, c_lin, self.settings.scales_objective());
        self.offset = offset;
        Ok(())
    }

    /// Runs the interior-point iterations from the standard infeasible starting point.
    pub fn solve(&mut self) -> SdpSolution {
        let t0 = Instant::now();
        if self.model.trivially_infeasible {
            return self.finish(SdpStatus::Infeasible, 0, t0);
        }
        self.initial_point();
        self.history.clear();
        self.cur_parts = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
        self.best_parts = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
        let s = self.settings.clone();
        let n_cone: usize =
            self.model.blocks.iter().map(|b| b.n).sum::<usize>() + self.model.lp_cols.len();
        let n_cone = n_cone.max(1) as f64;
        let bnorm = 1.0 + self.model.b.iter().map(|v| v * v).sum::<f64>().sqrt();
        let cnorm = 1.0
            + (self.model.blocks.iter().map(|b| dense::norm2(&b.c)).sum::<f64>()
                + self.model.c_lp.iter().chain(&self.model.c_free).map(|v| v * v).sum::<f64>())
            .sqrt();
        self.c_norm_int = cnorm - 1.0;
        let status;
        let mut iter = 0;
        let loose_feas = s.tol_feas.sqrt().max(1e-6);
        let loose_gap = s.tol_gap.sqrt().max(1e-6);
        let mut stall = 0;
        let mut since_best = 0;
        self.best.merit = f64::INFINITY;
        loop {
            // Residuals and objectives (they need Q = WᵀXW, not the factorizations).
            self.gram_q();
            self.apply_gram_q(); // ax = 𝒜(X)
            let m = self.model.m();
            for i in 0..m {
                self.rp[i] = self.model.b[i] - self.ax[i];
            }
            self.model.subtract_linear(&self.xl, &self.xf, &mut self.rp);
            self.adjoint_y();
            let mut rd2 = 0.0;
            let mut cz2 = 0.0; // ‖Aᵀy + Z‖² = ‖C − Rd‖²
            let mut pobj = 0.0;
            let mut xz = 0.0;
            for (bw, bm) in self.bw.iter_mut().zip(&self.model.blocks) {
                bw.rd.copy_from(&bm.c);
                dense::zip_apply2(&mut bw.rd, &bw.aty, &bw.z, |rd, aty, z| {
                    *rd -= aty + z;
                    rd2 += *rd * *rd;
                    cz2 += (aty + z) * (aty + z);
                });
                pobj += dense::inner(&bm.c, &bw.x);
                xz += dense::inner(&bw.x, &bw.z);
            }
            self.rd_zero = rd2.sqrt() <= 1e-15 * cnorm;
            let mut rd2_user = rd2;
            for (k, col) in self.model.lp_cols.iter().enumerate() {
                let mut aty = 0.0;
                for &(r, v) in col {
                    aty += v * self.y[r];
                }
                self.rdl[k] = self.model.c_lp[k] - aty - self.zl[k];
                rd2 += self.rdl[k] * self.rdl[k];
                if k < self.model.n_user_nonneg {
                    rd2_user += self.rdl[k] * self.rdl[k];
                }
                cz2 += (aty + self.zl[k]).powi(2);
                pobj += self.model.c_lp[k] * self.xl[k];
                xz += self.xl[k] * self.zl[k];
            }
            for (k, col) in self.model.free_cols.iter().enumerate() {
                let mut aty = 0.0;
                for &(r, v) in col {
                    aty += v * self.y[r];
                }
                self.rf[k] = self.model.c_free[k] - aty;
                rd2 += self.rf[k] * self.rf[k];
                rd2_user += self.rf[k] * self.rf[k];
                cz2 += aty * aty;
                pobj += self.model.c_free[k] * self.xf[k];
            }
            self.last_pobj = pobj;
            self.last_rd2_user = rd2_user;
            let dobj: f64 = self.model.b.iter().zip(&self.y).map(|(b, y)| b * y).sum();
            let rp_norm = self.rp.iter().map(|v| v * v).sum::<f64>().sqrt();
            let pinf = rp_norm / bnorm;
            // Relative measures in the user's units: the objective was divided by obj_scale,
            // so "1 +" becomes "1/obj_scale +" (else a small optimum of a large-normed C would
            // be converged only in absolute terms).
            let inv_sc = 1.0 / self.model.obj_scale;
            let dinf = rd2.sqrt() / (cnorm - 1.0 + inv_sc);
            let denom = inv_sc + pobj.abs() + dobj.abs();
            let gap = (pobj - dobj).abs().max(xz.abs()) / denom;
            let mu = xz / n_cone;
            if pinf <= s.tol_feas && dinf <= s.tol_feas && gap <= s.tol_gap {
                status = SdpStatus::Optimal;
                break;
            }
            // Factor X and Z; both are kept strictly inside the cone by the step rule. An
            // iterate that cannot be factored ends the loop before it is recorded or counted
            // (as when the factorization came first); one that has converged is not factored.
            let mut ok = true;
            for bw in &mut self.bw {
                ok &= dense::cholesky(&bw.x, &mut bw.lx, &mut self.scratch);
                ok &= dense::cholesky(&bw.z, &mut bw.lz, &mut self.scratch);
            }
            if !ok {
                status = SdpStatus::Failed;
                break;
            }
            for bw in &mut self.bw {
                dense::lower_inverse(&bw.lx, &mut bw.lxinv, &mut self.scratch);
                dense::lower_inverse(&bw.lz, &mut bw.lzinv, &mut self.scratch);
                dense::inverse_from_lower_inverse(&bw.lzinv, &mut bw.g);
            }
            self.gram_p();
            let merit = pinf.max(dinf).max(gap);
            self.cur_parts = (pinf, dinf, gap);
            if self.history.len() < self.history.capacity() {
                self.history.push(IterationInfo {
                    pobj,
                    dobj,
                    pinf,
                    dinf,
                    gap,
                    mu,
                    step_primal: 0.0,
                    step_dual: 0.0,
                    sigma: 0.0,
                    centering: false,
                });
            }
            if merit < self.best.merit {
                self.save_best(merit);
                since_best = 0;
            } else {
                since_best += 1;
            }
            // Ray certificates.
            if dobj > 0.0 && cz2.sqrt() / dobj < s.tol_infeas {
                status = SdpStatus::Infeasible;
                break;
            }
            let ax_norm = {
                let mut t = 0.0;
                for i in 0..m {
                    let v = self.model.b[i] - self.rp[i];
                    t += v * v;
                }
                t.sqrt()
            };
            if pobj < 0.0 && ax_norm / (-pobj) < s.tol_infeas {
                status = SdpStatus::Unbounded;
                break;
            }
            // Weak unboundedness has no ray (e.g. min x over [1 x; x X] ⪰ 0): a primal
            // feasible iterate whose objective diverges is the only evidence.
            if pinf <= loose_feas && pobj < 0.0 && -pobj * self.model.obj_scale * s.tol_infeas > 1.0
            {
                status = SdpStatus::Unbounded;
                break;
            }
            // Once the best iterate already meets the loose tolerances (it would be returned
            // as Inaccurate), a few non-improving iterations mean the end game has lost
            // accuracy for good; without such a point, give the method longer to recover.
            let (bp, bd, bg) = self.best_parts;
            let best_usable = bp <= loose_feas && bd <= loose_feas && bg <= loose_gap;
            let patience = if best_usable { 4 } else { 10 };
            if iter >= s.max_iter || !mu.is_finite() || since_best >= patience {
                status = SdpStatus::Failed;
                break;
            }
            iter += 1;
            // Far from the optimum M is well conditioned and a direction's rounding is
            // irrelevant; the refinement steps start once the end is near.
            let near = gap <= s.refine_below || pinf <= s.refine_below;
            self.refine_steps = if near { KKT_REFINE_STEPS } else { 0 };

            // Schur complement and its factorization.
            if !self.assemble_and_factor() {
                status = SdpStatus::Failed;
                break;
            }
            // Predictor (σ = 0).
            if !self.rd_zero {
                for bw in &mut self.bw {
                    dense::mul(bw.xrd.as_mut(), bw.x.as_ref(), bw.rd.as_ref());
                }
            }
            self.direction(0.0, false);
            let (ap, ad) = self.affine_step_lengths();
            let mut xz_aff = 0.0;
            for bw in &mut self.bw {
                xz_aff += dense::zip_sum4(&bw.x, &bw.dx, &bw.z, &bw.dz, |x, dx, z, dz| {
                    (x + ap * dx) * (z + ad * dz)
                });
                bw.dxa.copy_from(&bw.dx);
                bw.dza.copy_from(&bw.dz);
            }
            for k in 0..self.xl.len() {
                xz_aff += (self.xl[k] + ap * self.dxl[k]) * (self.zl[k] + ad * self.dzl[k]);
            }
            self.dxla.copy_from_slice(&self.dxl);
            self.dzla.copy_from_slice(&self.dzl);
            let mu_aff = (xz_aff / n_cone).max(0.0);
            let sigma = if mu > 0.0 { (mu_aff / mu).powi(3).min(1.0) } else { 0.0 };
            // Longer steps when the affine direction is good (SDPT3's rule).
            let gamma = s.step_fraction.max(0.9 + 0.09 * ap.min(ad));
            // Corrector.
            self.direction(sigma * mu, true);
            let (mut ap, mut ad) = self.step_lengths(gamma);
            let (mut sigma, mut centering) = (sigma, false);
            if s.rescue_centering && best_usable && ap.min(ad) < RESCUE_STEP {
                // Near the end the Mehrotra direction can be blocked (typically by its
                // second-order term near a face of the cone); a pure centering step from the
                // same factorization moves back towards the central path instead of crawling
                // along the face. The corrector's direction waits in the affine direction's
                // buffers (no longer needed) and is kept unless the centering step is longer.
                self.swap_direction_aside();
                self.direction(mu, false);
                // The predictor skips the primal refinement (its direction only steers σ);
                // a step that is taken needs it, or near the end 𝒜(dX) drifts from rp.
                self.refine_primal();
                let (cp, cd) = self.step_lengths(gamma);
                if cp.min(cd) > ap.min(ad) {
                    (ap, ad) = (cp, cd);
                    (sigma, centering) = (1.0, true);
                } else {
                    self.swap_direction_aside();
                }
            }
            if let Some(h) = self.history.last_mut() {
                h.step_primal = ap;
                h.step_dual = ad;
                h.sigma = sigma;
                h.centering = centering;
            }
            if ap < 1e-10 && ad < 1e-10 {
                stall += 1;
                if stall >= 3 {
                    status = SdpStatus::Failed;
                    break;
                }
            } else {
                stall = 0;
            }
            for bw in &mut self.bw {
                dense::zip_apply(&mut bw.x, &bw.dx, |x, dx| *x += ap * dx);
                dense::zip_apply(&mut bw.z, &bw.dz, |z, dz| *z += ad * dz);
                dense::symmetrize(&mut bw.x);
                dense::symmetrize(&mut bw.z);
            }
            for k in 0..self.xl.len() {
                self.xl[k] += ap * self.dxl[k];
                self.zl[k] += ad * self.dzl[k];
            }
            for k in 0..self.xf.len() {
                self.xf[k] += ap * self.dxf[k];
            }
            for i in 0..m {
                self.y[i] += ad * self.dy[i];
            }
        }
        let status = if status == SdpStatus::Failed {
            // Fall back on the best iterate; it is usable if it meets the loose tolerances.
            let m = self.best.merit;
            self.restore_best();
            let (pinf, dinf, gap) = self.best_parts;
            if m.is_finite() && pinf <= loose_feas && dinf <= loose_feas && gap <= loose_gap {
                SdpStatus::Inaccurate
            } else {
                SdpStatus::Failed
            }
        } else {
            status
        };
        self.finish(status, iter, t0)
    }

    /// Exchanges the current direction (dX, dZ, dy, dx_l, dz_l, dx_f) with the one set aside
    /// in the affine direction's buffers and two spare vectors.
    fn swap_direction_aside(&mut self) {
        for bw in &mut self.bw {
            std::mem::swap(&mut bw.dx, &mut bw.dxa);
            std::mem::swap(&mut bw.dz, &mut bw.dza);
        }
        std::mem::swap(&mut self.dxl, &mut self.dxla);
        std::mem::swap(&mut self.dzl, &mut self.dzla);
        std::mem::swap(&mut self.dy, &mut self.dy_aside);
        std::mem::swap(&mut self.dxf, &mut self.dxf_aside);
    }

    /// Per-iteration statistics of the last [`IpmWorkspace::solve`].
    pub fn history(&self) -> &[IterationInfo] {
        &self.history
    }

    fn save_best(&mut self, merit: f64) {
        let b = &mut self.best;
        b.merit = merit;
        for (k, bw) in self.bw.iter().enumerate() {
            b.x[k].copy_from(&bw.x);
            b.z[k].copy_from(&bw.z);
        }
        b.y.copy_from_slice(&self.y);
        b.xl.copy_from_slice(&self.xl);
        b.zl.copy_from_slice(&self.zl);
        b.xf.copy_from_slice(&self.xf);
        b.rp.copy_from_slice(&self.rp);
        b.pobj = self.last_pobj;
        b.rd2_user = self.last_rd2_user;
        self.best_parts = self.cur_parts;
    }

    fn restore_best(&mut self) {
        let b = &self.best;
        if !b.merit.is_finite() {
            return;
        }
        for (k, bw) in self.bw.iter_mut().enumerate() {
            bw.x.copy_from(&b.x[k]);
            bw.z.copy_from(&b.z[k]);
        }
        self.y.copy_from_slice(&b.y);
        self.xl.copy_from_slice(&b.xl);
        self.zl.copy_from_slice(&b.zl);
        self.xf.copy_from_slice(&b.xf);
        self.rp.copy_from_slice(&b.rp);
        self.last_pobj = b.pobj;
        self.last_rd2_user = b.rd2_user;
    }

    /// Scaled identities X₀ = ξI, Z₀ = ηI, x_l = ξ_l·1, z_l = η_l·1, y = 0 (SDPT3's start).
    fn initial_point(&mut self) {
        if self.settings.scale {
            self.initial_point_unit_rows();
        } else {
            self.initial_point_by_row_norms();
        }
        self.xf.fill(0.0);
        self.y.fill(0.0);
    }

    /// Rows of unit norm: ξ = max(10, √n, n(1 + maxᵢ dᵢ)/2), η = max(10, √n, ‖C‖),
    /// ξ_l = max(10, 1 + maxᵢ|bᵢ|), η_l = 10, where dᵢ = |bᵢ| for an equality and the part of
    /// a one-sided bound that X = 0 violates (bᵢ⁺ for a lower bound, bᵢ⁻ for an upper one).
    /// A bound that X = 0 already meets asks nothing of X: a big-M row M − g − λ ≥ 0 reads
    /// tr(A X) ≥ −M/‖A‖, and sizing X by that |bᵢ| ≈ 10³ took 30 iterations instead of 16
    /// on the public pivoting projections' Proposition 2 with its indicators projected out
    /// ([`crate::LinearElimination`]); Proposition 1 and Proposition 2 as given keep their
    /// iterates (their largest dᵢ is X₀₀ = 1's).
    fn initial_point_unit_rows(&mut self) {
        let bmax = self.model.b.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        // What the rows ask of X: an equality its |bᵢ|, a one-sided row only a bound that
        // X = 0 misses (a lower bound above 0, an upper one below); its slack takes the rest.
        let mut demand = 0.0_f64;
        for (i, &bi) in self.model.b.iter().enumerate() {
            let d = match self.model.slack_of_row[i] {
                None => bi.abs(),
                // The slack enters as −s for a lower bound and +s for an upper one.
                Some(k) => self.model.lp_cols[k].first().map_or(bi.abs(), |&(_, c)| -c * bi),
            };
            demand = demand.max(d);
        }
        for (bw, bm) in self.bw.iter_mut().zip(&self.model.blocks) {
            let n = bm.n as f64;
            let xi = 10.0_f64.max(n.sqrt()).max(n * (1.0 + demand) / 2.0);
            let eta = 10.0_f64.max(n.sqrt()).max(dense::norm2(&bm.c).sqrt());
            set_scaled_identity(&mut bw.x, xi);
            set_scaled_identity(&mut bw.z, eta);
        }
        self.xl.fill(10.0_f64.max(1.0 + bmax));
        self.zl.fill(10.0);
    }

    /// Rows as given: each part (PSD block or nonnegative variables, of size n) is sized by
    /// the rows' norms ‖Aᵢ‖ restricted to it, ξ = max(10, √n, n·maxᵢ (1 + |bᵢ|)/(1 + ‖Aᵢ‖))
    /// (√n in place of n for the nonnegative part) and η = max(10, √n, 1 + maxᵢ ‖Aᵢ‖,
    /// 1 + ‖C‖). Dividing by the row norm keeps X₀ at the solution's scale: a big-M row has
    /// |bᵢ| ≈ ‖Aᵢ‖ ≈ M, and n(1 + M)/2 starts X so large that on the MIQP-based projection
    /// a third of the iterations only shrank it.
    fn initial_point_by_row_norms(&mut self) {
        let m = self.model.m();
        let nb = self.model.blocks.len();
        let b = &self.model.b;
        let sizes = |norm: &dyn Fn(usize) -> f64| {
            let (mut ratio, mut amax) = (0.0_f64, 0.0_f64);
            for (i, bi) in b.iter().enumerate().take(m) {
                let a = norm(i);
                ratio = ratio.max((1.0 + bi.abs()) / (1.0 + a));
                amax = amax.max(a);
            }
            (ratio, amax)
        };
        for (k, (bw, bm)) in self.bw.iter_mut().zip(&self.model.blocks).enumerate() {
            let n = bm.n as f64;
            let (ratio, amax) = sizes(&|i| self.model.row_block_norms[i * nb + k]);
            let xi = 10.0_f64.max(n.sqrt()).max(n * ratio);
            let cn = dense::norm2(&bm.c).sqrt();
            let eta = 10.0_f64.max(n.sqrt()).max(1.0 + amax).max(1.0 + cn);
            set_scaled_identity(&mut bw.x, xi);
            set_scaled_identity(&mut bw.z, eta);
        }
        let n = (self.xl.len() as f64).sqrt();
        let (ratio, amax) = sizes(&|i| self.model.row_lp_norms[i]);
        let cn = self.model.c_lp.iter().map(|v| v * v).sum::<f64>().sqrt();
        self.xl.fill(10.0_f64.max(n).max(n * ratio));
        self.zl.fill(10.0_f64.max(n).max(1.0 + amax).max(1.0 + cn));
    }

    /// Q_b = WᵀXW for every block.
    fn gram_q(&mut self) {
        for (bw, bm) in self.bw.iter_mut().zip(&self.model.blocks) {
            gram(bm, &bw.x, &mut bw.kw, &mut bw.q);
        }
    }

    /// P_b = WᵀGW for every block.
    fn gram_p(&mut self) {
        for (bw, bm) in self.bw.iter_mut().zip(&self.model.blocks) {
            gram(bm, &bw.g, &mut bw.kw, &mut bw.p);
        }
    }

    /// ax = 𝒜(X) from the Gram matrices Q.
    fn apply_gram_q(&mut self) {
        for i in 0..self.model.m() {
            let mut s = 0.0;
            for t in self.model.row_terms(i) {
                s += t.w * self.bw[t.block as usize].q[(t.p as usize, t.q as usize)];
            }
            self.ax[i] = s;
        }
    }

    /// aty_b = Σᵢ yᵢ A_{i,b}.
    fn adjoint_y(&mut self) {
        adjoint(&self.model, &self.y, &mut self.bw);
        for bw in &mut self.bw {
            std::mem::swap(&mut bw.aty, &mut bw.adj);
        }
    }

    fn assemble_and_factor(&mut self) -> bool {
        let m = self.model.m();
        let model = &self.model;
        // M_ij = Σ_{t ∈ row i, u ∈ row j} w_t w_u ⟨sym(a bᵀ), X sym(c dᵀ) G⟩ from the Gram
        // matrices Q = WᵀXW and P = WᵀGW (both symmetric), block by block over the rows that
        // have terms in the block. The four Q and P columns of a term of row i are fetched
        // once and reused down rows j ≥ i, which keeps the inner loop to eight slice reads per
        // term pair.
        self.schur.fill(0.0);
        for (b, rows) in model.block_rows.iter().enumerate() {
            let bw = &self.bw[b];
            for (ii, &(i, ts, te)) in rows.iter().enumerate() {
                let out = &mut self.schur[i * m..(i + 1) * m];
                for t in &model.terms[ts..te] {
                    let (a, bb) = (t.p as usize, t.q as usize);
                    let (qa, qb) = (bw.q.col_as_slice(a), bw.q.col_as_slice(bb));
                    let (pa, pb) = (bw.p.col_as_slice(a), bw.p.col_as_slice(bb));
                    let wt = 0.25 * t.w;
                    for &(j, us, ue) in &rows[ii..] {
                        let mut s = 0.0;
                        for u in &model.terms[us..ue] {
                            let (c, d) = (u.p as usize, u.q as usize);
                            s += u.w
                                * (qb[c] * pa[d] + qb[d] * pa[c] + qa[c] * pb[d] + qa[d] * pb[c]);
                        }
                        out[j] += wt * s;
                    }
                }
            }
        }
        for (k, col) in model.lp_cols.iter().enumerate() {
            let dk = self.xl[k] / self.zl[k];
            for &(r1, v1) in col {
                for &(r2, v2) in col {
                    if r1 <= r2 {
                        self.schur[r1 * m + r2] += dk * v1 * v2;
                    }
                }
            }
        }
        self.schur_raw.copy_from_slice(&self.schur);
        if flat::cholesky_flat(&mut self.schur, m).is_none() {
            return false;
        }
        let nf = model.free_cols.len();
        if nf > 0 {
            // Y = M⁻¹B_f, S = B_fᵀY (Schur complement of the saddle-point system).
            self.free_y.fill(0.0);
            for (k, col) in model.free_cols.iter().enumerate() {
                for &(r, v) in col {
                    self.free_y[k * m + r] += v;
                }
                flat::chol_solve_flat(&self.schur, m, &mut self.free_y[k * m..(k + 1) * m]);
            }
            for a in 0..nf {
                for b in a..nf {
                    let mut s = 0.0;
                    for &(r, v) in &model.free_cols[b] {
                        s += v * self.free_y[a * m + r];
                    }
                    self.free_s[a * nf + b] = s;
                }
            }
            if flat::cholesky_flat(&mut self.free_s, nf).is_none() {
                return false;
            }
        }
        true
    }

    /// Computes (dX, dy, dZ, dx_l, dz_l, dx_f) for target σμ; with `corrector` the
    /// second-order terms of the stored affine direction (dxa, dza) are included.
    fn direction(&mut self, smu: f64, corrector: bool) {
        let m = self.model.m();
        // K_b = sym((X Rd + [dXa dZa]) G), applied to the dense factors (kw = K W_d). X Rd is
        // skipped once the dual residual is at rounding level.
        let need_k = corrector || !self.rd_zero;
        for (bw, bm) in self.bw.iter_mut().zip(&self.model.blocks) {
            if corrector {
                dense::mul(bw.cross.as_mut(), bw.dxa.as_ref(), bw.dza.as_ref());
            }
            if !need_k {
                continue;
            }
            match (self.rd_zero, corrector) {
                (false, true) => {
                    bw.t1.copy_from(&bw.xrd);
                    dense::zip_apply(&mut bw.t1, &bw.cross, |t, c| *t += c);
                }
                (false, false) => bw.t1.copy_from(&bw.xrd),
                _ => bw.t1.copy_from(&bw.cross),
            }
            dense::mul(bw.t2.as_mut(), bw.t1.as_ref(), bw.g.as_ref());
            dense::symmetrize(&mut bw.t2);
            if bm.n_dense() > 0 {
                dense::mul(bw.kw.as_mut(), bw.t2.as_ref(), bm.dense.as_ref());
            }
        }
        // rhs = rp − σμ𝒜(G) + 𝒜(X) + 𝒜(K) − B h, h = σμ/z − x − D rd − [dxa dza / z].
        for i in 0..m {
            let mut s = 0.0;
            for t in self.model.row_terms(i) {
                let b = t.block as usize;
                let bw = &self.bw[b];
                let (p, q) = (t.p as usize, t.q as usize);
                let kv =
                    if need_k { k_entry(&self.model.blocks[b], &bw.t2, &bw.kw, p, q) } else { 0.0 };
                s += t.w * (-smu * bw.p[(p, q)] + kv);
            }
            self.dy[i] = self.rp[i] + self.ax[i] + s;
        }
        for (k, col) in self.model.lp_cols.iter().enumerate() {
            let (x, z) = (self.xl[k], self.zl[k]);
            let mut h = smu / z - x - x / z * self.rdl[k];
            if corrector {
                h -= self.dxla[k] * self.dzla[k] / z;
            }
            for &(r, v) in col {
                self.dy[r] -= v * h;
            }
        }
        self.solve_kkt_refined();
        // dZ = Rd − 𝒜ᵀdy.
        adjoint(&self.model, &self.dy, &mut self.bw);
        for bw in &mut self.bw {
            dense::zip_apply2(&mut bw.dz, &bw.rd, &bw.adj, |dz, rd, adj| *dz = rd - adj);
            // dX = σμG − X − sym((X dZ + [dXa dZa]) G).
            dense::mul(bw.t1.as_mut(), bw.x.as_ref(), bw.dz.as_ref());
            if corrector {
                dense::zip_apply(&mut bw.t1, &bw.cross, |t, c| *t += c);
            }
            dense::mul(bw.t2.as_mut(), bw.t1.as_ref(), bw.g.as_ref());
            dense::symmetrize(&mut bw.t2);
            dense::zip_apply2(&mut bw.dx, &bw.g, &bw.x, |dx, g, x| *dx = smu * g - x);
            dense::zip_apply(&mut bw.dx, &bw.t2, |dx, t| *dx -= t);
        }
        for (k, col) in self.model.lp_cols.iter().enumerate() {
            let mut bty = 0.0;
            for &(r, v) in col {
                bty += v * self.dy[r];
            }
            self.dzl[k] = self.rdl[k] - bty;
            let (x, z) = (self.xl[k], self.zl[k]);
            let mut d = smu / z - x - x / z * self.dzl[k];
            if corrector {
                d -= self.dxla[k] * self.dzla[k] / z;
            }
            self.dxl[k] = d;
        }
        if corrector {
            self.refine_primal();
        }
    }

    /// Near the end, Z⁻¹ is huge and the dense products in dX lose the accuracy that the
    /// Schur solve had, so 𝒜(dX) + B dx + B_f dx_f drifts from rp and the primal residual
    /// stops decreasing. When that error matters, one correction solves M δy = e and adds
    /// δX = sym(X 𝒜ᵀ(δy) G), δx = D Bᵀδy.
    fn refine_primal(&mut self) {
        let m = self.model.m();
        for (bw, bm) in self.bw.iter_mut().zip(&self.model.blocks) {
            if bm.n_dense() > 0 {
                dense::mul(bw.kw.as_mut(), bw.dx.as_ref(), bm.dense.as_ref());
            }
        }
        let mut emax: f64 = 0.0;
        let mut rmax: f64 = 0.0;
        for i in 0..m {
            let mut v = 0.0;
            for t in self.model.row_terms(i) {
                let b = t.block as usize;
                v += t.w
                    * k_entry(
                        &self.model.blocks[b],
                        &self.bw[b].dx,
                        &self.bw[b].kw,
                        t.p as usize,
                        t.q as usize,
                    );
            }
            self.kkt_res[i] = self.rp[i] - v;
            rmax = rmax.max(self.rp[i].abs());
        }
        self.model.subtract_linear(&self.dxl, &self.dxf, &mut self.kkt_res);
        for i in 0..m {
            emax = emax.max(self.kkt_res[i].abs());
        }
        if emax <= 1e-3 * rmax.max(self.settings.tol_feas * 1e-2) {
            return;
        }
        self.free_res.fill(0.0);
        kkt_solve(
            &self.model,
            &self.schur,
            &self.free_y,
            &self.free_s,
            &mut self.kkt_res,
            &self.free_res,
            &mut self.free_d,
        );
        adjoint(&self.model, &self.kkt_res, &mut self.bw);
        for bw in &mut self.bw {
            dense::mul(bw.t1.as_mut(), bw.x.as_ref(), bw.adj.as_ref());
            dense::mul(bw.t2.as_mut(), bw.t1.as_ref(), bw.g.as_ref());
            dense::symmetrize(&mut bw.t2);
            dense::zip_apply(&mut bw.dx, &bw.t2, |dx, t| *dx += t);
            dense::zip_apply(&mut bw.dz, &bw.adj, |dz, a| *dz -= a);
        }
        for i in 0..m {
            self.dy[i] += self.kkt_res[i];
        }
        for k in 0..self.dxf.len() {
            self.dxf[k] += self.free_d[k];
        }
        for (k, col) in self.model.lp_cols.iter().enumerate() {
            let mut bty = 0.0;
            for &(r, v) in col {
                bty += v * self.kkt_res[r];
            }
            self.dzl[k] -= bty;
            self.dxl[k] += self.xl[k] / self.zl[k] * bty;
        }
    }

    /// Solves [M B_f; B_fᵀ 0][dy; dx_f] = [r; r_f] (r in `dy` on entry) with up to two
    /// steps of iterative refinement against the unfactored M: the Schur-complement
    /// elimination of free variables and frozen dependent rows both lose accuracy as μ → 0.
    fn solve_kkt_refined(&mut self) {
        let m = self.model.m();
        self.kkt_r.copy_from_slice(&self.dy);
        self.free_res.copy_from_slice(&self.rf);
        kkt_solve(
            &self.model,
            &self.schur,
            &self.free_y,
            &self.free_s,
            &mut self.dy,
            &self.free_res,
            &mut self.dxf,
        );
        let rnorm =
            self.kkt_r.iter().chain(&self.rf).map(|v| v.abs()).fold(0.0, f64::max).max(1e-300);
        for _ in 0..self.refine_steps {
            // res = r − M dy − B_f dx_f,  res_f = r_f − B_fᵀ dy.
            flat::sym_lower_matvec(&self.schur_raw, m, &self.dy, &mut self.kkt_res);
            for i in 0..m {
                self.kkt_res[i] = self.kkt_r[i] - self.kkt_res[i];
            }
            for (k, col) in self.model.free_cols.iter().enumerate() {
                let mut t = 0.0;
                for &(r, v) in col {
                    self.kkt_res[r] -= v * self.dxf[k];
                    t += v * self.dy[r];
                }
                self.free_res[k] = self.rf[k] - t;
            }
            let e = self.kkt_res.iter().chain(&self.free_res).map(|v| v.abs()).fold(0.0, f64::max);
            if e <= 1e-15 * rnorm {
                break;
            }
            kkt_solve(
                &self.model,
                &self.schur,
                &self.free_y,
                &self.free_s,
                &mut self.kkt_res,
                &self.free_res,
                &mut self.free_d,
            );
            for i in 0..m {
                self.dy[i] += self.kkt_res[i];
            }
            for k in 0..self.dxf.len() {
                self.dxf[k] += self.free_d[k];
            }
        }
    }

    /// The predictor's step lengths (to the boundary, capped at 1), which only steer σ and
    /// the step fraction: to within 1/2^[`AFFINE_STEP_LEVELS`] by bisection on Cholesky
    /// attempts of X + α dX (n³/3 flops each) instead of λ_min(L⁻¹ dX L⁻ᵀ) (two products and
    /// a tridiagonalization, ≈ 5n³). The slight underestimate raises σ a little; on the
    /// public pivoting projections that took 1–1.5 iterations off sdp-lcp, sdp-miqp and
    /// sdp-tight (callgrind: −9 % and −6 % instructions per sdp-lcp and sdp-miqp projection).
    /// A search from the previous iteration's grid point (galloping, then bisecting) finds the
    /// same point, but over the 60 public Proposition 1 relaxations it took 8.7 attempts per
    /// iteration against the bisection's 8.8: successive predictor steps differ by ±5 grid
    /// points as often as by one.
    fn affine_step_lengths(&mut self) -> (f64, f64) {
        let levels = AFFINE_STEP_LEVELS;
        let mut ap = 1.0_f64;
        let mut ad = 1.0_f64;
        for bw in &self.bw {
            ap = ap.min(dense::max_step_coarse(&bw.x, &bw.dx, &mut self.scratch, ap, levels));
            ad = ad.min(dense::max_step_coarse(&bw.z, &bw.dz, &mut self.scratch, ad, levels));
        }
        ap = dense::max_step_lp(&self.xl, &self.dxl, ap);
        ad = dense::max_step_lp(&self.zl, &self.dzl, ad);
        (ap.min(1.0), ad.min(1.0))
    }

    /// Primal and dual step lengths: `fraction` of the distance to the boundary, capped at 1.
    ///
    /// The linear part goes first: a block that stays inside its cone up to the smallest
    /// length found so far (one Cholesky attempt) cannot shorten the step, and skips its
    /// eigenvalue (two products, a tridiagonalization and Laguerre's method: ≈ 5.6 µs at side
    /// 17 on this project's machine, against ≈ 0.9 µs for the attempt). On the 60
    /// public pivoting relaxations the dual step is a full one in 288 of the 956 iterations
    /// (Proposition 1) and 263 of 965 (Proposition 2), the primal one in 33 and 3.
    fn step_lengths(&mut self, fraction: f64) -> (f64, f64) {
        let big = 1.0 / fraction;
        let mut ap = dense::max_step_lp(&self.xl, &self.dxl, big);
        let mut ad = dense::max_step_lp(&self.zl, &self.dzl, big);
        for bw in &self.bw {
            ap = dense::max_step_within(&bw.x, &bw.lxinv, &bw.dx, &mut self.scratch, ap);
            ad = dense::max_step_within(&bw.z, &bw.lzinv, &bw.dz, &mut self.scratch, ad);
        }
        ((fraction * ap).min(1.0), (fraction * ad).min(1.0))
    }

    fn finish(&mut self, status: SdpStatus, iterations: usize, t0: Instant) -> SdpSolution {
        let model = &self.model;
        let sc = model.obj_scale;
        let mut y = vec![0.0; self.n_constraints];
        for (r, o) in model.rows.iter().enumerate() {
            y[o.constraint] += sc * self.y[r] / o.scale;
        }
        let x_blocks: Vec<Mat<f64>> = self.bw.iter().map(|b| b.x.clone()).collect();
        let s_blocks: Vec<Mat<f64>> = self
            .bw
            .iter()
            .map(|b| Mat::from_fn(b.z.nrows(), b.z.ncols(), |i, j| sc * b.z[(i, j)]))
            .collect();
        let nn = model.n_user_nonneg;
        let mut x_lin = vec![0.0; self.user_nlin];
        let mut s_lin = vec![0.0; nn];
        for k in 0..nn {
            x_lin[k] = self.xl[k];
            s_lin[k] = sc * self.zl[k];
        }
        x_lin[nn..nn + self.xf.len()].copy_from_slice(&self.xf);
        debug_assert_eq!(x_blocks.len(), self.user_blocks);
        // User-level objectives and residuals from the last internal evaluation.
        let mut dobj = self.offset;
        let mut bn2 = 0.0;
        for (&(lo, hi), &yi) in model.user_bounds.iter().zip(&y) {
            if yi > 0.0 && lo.is_finite() {
                dobj += lo * yi;
            } else if yi < 0.0 && hi.is_finite() {
                dobj += hi * yi;
            }
            for side in [lo, hi] {
                if side.is_finite() {
                    bn2 += side * side;
                }
            }
        }
        let mut seen = vec![false; self.n_constraints];
        let mut viol2 = 0.0;
        for (r, o) in model.rows.iter().enumerate() {
            if seen[o.constraint] {
                continue;
            }
            seen[o.constraint] = true;
            let slack = model.slack_of_row[r].map_or(0.0, |k| model.lp_cols[k][0].1 * self.xl[k]);
            let val = o.scale * (model.b[r] - self.rp[r] - slack);
            let (lo, hi) = model.user_bounds[o.constraint];
            let d = if val < lo {
                lo - val
            } else if val > hi {
                val - hi
            } else {
                0.0
            };
            viol2 += d * d;
        }
        let pobj = sc * self.last_pobj + self.offset;
        let residuals = Residuals {
            primal: viol2.sqrt() / (1.0 + bn2.sqrt()),
            dual: sc * self.last_rd2_user.sqrt() / (1.0 + sc * self.c_norm_int),
            gap: (pobj - dobj).abs() / (1.0 + pobj.abs() + dobj.abs()),
        };
        SdpSolution {
            status,
            x_blocks,
            x_lin,
            y,
            s_blocks,
            s_lin,
            primal_objective: pobj,
            dual_objective: dobj,
            iterations,
            residuals,
            solve_time_s: t0.elapsed().as_secs_f64(),
        }
    }
}

/// out = WᵀKW over the block's dictionary (K symmetric), using kw (n × nd) as scratch.
fn set_scaled_identity(x: &mut Mat<f64>, v: f64) {
    x.fill(0.0);
    for i in 0..x.nrows() {
        x[(i, i)] = v;
    }
}

fn gram(bm: &model::BlockModel, k: &Mat<f64>, kw: &mut Mat<f64>, out: &mut Mat<f64>) {
    let nu = bm.n_units();
    let nd = bm.n_dense();
    // Local views, so that the stores do not reload the matrices' pointers and strides.
    let (kr, mut o) = (k.as_ref(), out.as_mut());
    for (p, &ip) in bm.units.iter().enumerate() {
        for (q, &iq) in bm.units.iter().enumerate() {
            o[(p, q)] = kr[(ip, iq)];
        }
    }
    if nd > 0 {
        dense::mul(kw.as_mut(), kr, bm.dense.as_ref());
        let kwr = kw.as_ref();
        for (p, &ip) in bm.units.iter().enumerate() {
            for q in 0..nd {
                let v = kwr[(ip, q)];
                o[(p, nu + q)] = v;
                o[(nu + q, p)] = v;
            }
        }
        dense::mul(o.submatrix_mut(nu, nu, nd, nd), bm.dense.transpose(), kwr);
    }
}

/// a_pᵀ K a_q for dictionary entries p ≤ q, from K and kw = K W_d.
#[inline]
fn k_entry(bm: &model::BlockModel, k: &Mat<f64>, kw: &Mat<f64>, p: usize, q: usize) -> f64 {
    let nu = bm.n_units();
    if q < nu {
        k[(bm.units[p], bm.units[q])]
    } else if p < nu {
        kw[(bm.units[p], q - nu)]
    } else {
        let (a, b) = (p - nu, q - nu);
        let mut s = 0.0;
        for i in 0..bm.n {
            s += bm.dense[(i, a)] * kw[(i, b)];
        }
        s
    }
}

/// adj_b = Σᵢ vᵢ A_{i,b} for every block.
fn adjoint(model: &Model, v: &[f64], bw: &mut [BlockWork]) {
    for w in bw.iter_mut() {
        w.adj.fill(0.0);
        w.v.fill(0.0);
        w.s.fill(0.0);
    }
    for (i, &vi) in v.iter().enumerate() {
        if vi == 0.0 {
            continue;
        }
        for t in model.row_terms(i) {
            let b = t.block as usize;
            let bm = &model.blocks[b];
            let nu = bm.n_units();
            let c = t.w * vi;
            let (p, q) = (t.p as usize, t.q as usize);
            let w = &mut bw[b];
            if q < nu {
                let (ip, iq) = (bm.units[p], bm.units[q]);
                if ip == iq {
                    w.adj[(ip, ip)] += c;
                } else {
                    w.adj[(ip, iq)] += 0.5 * c;
                    w.adj[(iq, ip)] += 0.5 * c;
                }
            } else if p < nu {
                w.v[(bm.units[p], q - nu)] += 0.5 * c;
            } else if p == q {
                w.s[(p - nu, p - nu)] += c;
            } else {
                w.s[(p - nu, q - nu)] += 0.5 * c;
                w.s[(q - nu, p - nu)] += 0.5 * c;
            }
        }
    }
    for (w, bm) in bw.iter_mut().zip(&model.blocks) {
        if bm.n_dense() == 0 {
            continue;
        }
        // Unit–dense and dense–dense terms: V ← V + ½W_dS, then adj += VW_dᵀ + W_dVᵀ.
        if bm.has_dense_pairs {
            dense::mul_add(w.v.as_mut(), bm.dense.as_ref(), w.s.as_ref(), 0.5);
        }
        dense::mul(w.adj_tmp.as_mut(), w.v.as_ref(), bm.dense.transpose());
        // Column slices of adj and a view of adj_tmp held apart: through `w` the matrices'
        // pointers were reloaded on every entry (the write to adj might have moved them).
        let (adj, tmp) = (&mut w.adj, w.adj_tmp.as_ref());
        for j in 0..bm.n {
            let (aj, tj) = (adj.col_as_slice_mut(j), tmp.col(j));
            for (i, a) in aj.iter_mut().enumerate() {
                *a += tj[i] + tmp[(j, i)];
            }
        }
    }
}

/// One Schur-complement solve of the KKT system: on entry `r` holds the row right-hand side,
/// on exit dy; `dxf` receives the free-variable step.
fn kkt_solve(
    model: &Model,
    l: &[f64],
    free_y: &[f64],
    free_s: &[f64],
    r: &mut [f64],
    rf: &[f64],
    dxf: &mut [f64],
) {
    let m = model.m();
    flat::chol_solve_flat(l, m, r);
    let nf = model.free_cols.len();
    if nf == 0 {
        return;
    }
    // dx_f = S⁻¹(B_fᵀ M⁻¹ r − r_f), dy = M⁻¹r − Y dx_f.
    for (a, col) in model.free_cols.iter().enumerate() {
        let mut s = 0.0;
        for &(row, v) in col {
            s += v * r[row];
        }
        dxf[a] = s - rf[a];
    }
    flat::chol_solve_flat(free_s, nf, dxf);
    for i in 0..m {
        let mut s = 0.0;
        for a in 0..nf {
            s += free_y[a * m + i] * dxf[a];
        }
        r[i] -= s;
    }
}
