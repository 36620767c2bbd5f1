//! C3 as the closed loop's controller: a [`c3_admm::C3Solver`] built from a scenario's MPC
//! and ADMM settings, re-targeted to each fresh linearization.
//!
//! How the reference's loop maps onto `c3-admm` (`c3-reference-notes.md` §1, §3):
//! - The ICRA Python applies `u_0` of the QP of its last ADMM iteration and runs no QP
//!   after the last projection ([`InputSource::LastQp`]). Its `k`-th QP uses `G = ρ_s^k G⁰`
//!   and the δ, w of `k` projections, which is exactly the final QP of C3 with `k` ADMM
//!   iterations; so `admm_iter = n` with `LastQp` runs `c3-admm` with `n − 1` iterations
//!   plus its final QP. The reference's n-th projection never reaches the applied input.
//! - δ follows `admm.delta_carry`: the pivoting default carries it over as the ICRA loop
//!   does (δ_x = x and w = 0 at a re-plan, δ's (λ, u) part kept from the projection after
//!   the applied QP, δ zeroed every `run.delta_reset_every` = 150 plant steps); the other
//!   scenarios reset it at every solve, as the C++.
//! - C3+ uses `admm.c3plus` for G⁰ and U (augmented cost on λ and η only).
//! - No LCS scaling and no input-change penalty (ICRA); λ₀ is fixed by Lemke when H ≡ 0
//!   (the cartpole reference does this in its QP).
//! - State bounds are imposed at knots 1 … N (the reference: 1 … N−1).

use std::str::FromStr;

use c3_admm::{
    BlockWeights, BoundTarget as C3Bound, C3Costs, C3Options, C3Problem, C3Solution, C3Solver,
    DeltaInit, LinearBound, ProjectionMethod, Weight,
};
use faer::Mat;
use lcs_model::{ContactModel, Lcs};

use crate::config::{BoundTarget, InputSource, ScenarioConfig, TerminalCost};
use crate::dare::solve_dare;
use crate::error::ScenarioError;
use crate::model::ScenarioModel;
use crate::runner::{Plan, PlanOutcome, PlanRequest, Planner, SolveStats};

/// C3 with one projection method on one scenario.
pub struct C3Planner {
    method: ProjectionMethod,
    config: ScenarioConfig,
    early: C3Solver,
    late: Option<C3Solver>,
}

impl std::fmt::Debug for C3Planner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("C3Planner").field("method", &self.method).finish_non_exhaustive()
    }
}

/// The projection method of a `--method` name (`miqp`, `lcp`, `admm`, `c3plus`, …).
pub fn parse_method(name: &str) -> Result<ProjectionMethod, ScenarioError> {
    ProjectionMethod::from_str(name).map_err(|_| ScenarioError::Config {
        path: "--method".into(),
        message: format!(
            "unknown projection method `{name}` (expected one of {})",
            ProjectionMethod::ALL.iter().map(|m| m.name()).collect::<Vec<_>>().join(", ")
        ),
    })
}

/// The `c3-admm` options of a scenario with the given projection method.
pub fn c3_options(config: &ScenarioConfig, method: ProjectionMethod) -> C3Options {
    let a = &config.admm;
    let admm_iter = match a.input_source {
        InputSource::LastQp => a.admm_iter.saturating_sub(1),
        InputSource::FinalQp => a.admm_iter,
    };
    let (g, u) = if method == ProjectionMethod::C3Plus {
        let c = &a.c3plus;
        (
            BlockWeights::scalars(c.g_x, c.g_lambda, c.g_u, c.g_eta),
            BlockWeights::scalars(c.u_x, c.u_lambda, c.u_u, c.u_eta),
        )
    } else {
        let g = BlockWeights {
            x: Weight::Scalar(a.rho),
            lambda: Weight::Scalar(a.rho),
            u: Weight::Scalar(a.rho_u.unwrap_or(a.rho)),
            eta: Weight::Scalar(a.rho),
        };
        (g, BlockWeights::scalars(a.u_x, a.u_lambda, a.u_u, 1.0))
    };
    C3Options {
        admm_iter,
        rho_scale: a.rho_scale,
        g,
        u,
        big_m: a.big_m,
        warm_start: a.warm_start,
        threads: 1,
        delta_option: DeltaInit::X0,
        delta_carry: a.delta_carry,
        end_on_qp_step: true,
        scale_lcs: a.scale_lcs,
        penalize_input_change: false,
        lemke_lambda0: true,
        projection: method,
        ..C3Options::default()
    }
}

fn diag(v: &[f64]) -> Mat<f64> {
    Mat::from_fn(v.len(), v.len(), |i, j| if i == j { v[i] } else { 0.0 })
}

fn controller(e: impl std::fmt::Display) -> ScenarioError {
    ScenarioError::Controller(e.to_string())
}

fn build_solver(
    config: &ScenarioConfig,
    method: ProjectionMethod,
    lcs: &Lcs,
    q_diag: &[f64],
) -> Result<C3Solver, ScenarioError> {
    let m = &config.mpc;
    let q = diag(q_diag);
    let r = diag(&m.r);
    let q_n = match &m.terminal {
        TerminalCost::Stage => q.clone(),
        TerminalCost::Diag(d) => diag(d),
        TerminalCost::Dare => {
            let sol = solve_dare(lcs.a(), lcs.b(), &q, &r)?;
            if sol.residual.is_nan() || sol.residual >= 1e-8 {
                return Err(ScenarioError::Dare {
                    why: format!("the terminal cost's residual is {:e}", sol.residual),
                });
            }
            sol.p
        }
    };
    let costs = C3Costs::uniform(q, r, q_n, m.horizon, 1.0).map_err(controller)?;
    let dims = config.dims();
    let bounds = m
        .bounds
        .iter()
        .map(|b| match b.target {
            BoundTarget::State => {
                LinearBound::entry(C3Bound::State, dims.n_x, b.index, b.lower, b.upper)
            }
            BoundTarget::Input => {
                LinearBound::entry(C3Bound::Input, dims.n_u, b.index, b.lower, b.upper)
            }
        })
        .collect();
    let problem = C3Problem::new(vec![lcs.clone()], costs)
        .and_then(|p| p.with_target(vec![m.goal.clone()]))
        .and_then(|p| p.with_bounds(bounds))
        .map_err(controller)?;
    C3Solver::new(problem, c3_options(config, method)).map_err(controller)
}

impl C3Planner {
    /// C3 with `method` on `config`; the first LCS is the MPC model at `config.x0`.
    pub fn new(config: &ScenarioConfig, method: ProjectionMethod) -> Result<Self, ScenarioError> {
        config.validate()?;
        let model = ScenarioModel::new(config, config.mpc.dt)?;
        let lcs = model.linearize(&config.x0, &vec![0.0; config.dims().n_u])?;
        let early = build_solver(config, method, &lcs, &config.mpc.q)?;
        let late = match &config.mpc.q_late {
            Some(q) => Some(build_solver(config, method, &lcs, q)?),
            None => None,
        };
        Ok(Self { method, config: config.clone(), early, late })
    }

    /// The projection method.
    pub fn method(&self) -> ProjectionMethod {
        self.method
    }

    fn solve(&mut self, req: &PlanRequest<'_>) -> Result<C3Solution, ScenarioError> {
        let late = req.time_s + 1e-12 >= self.config.mpc.q_switch_time_s;
        let solver = match (&mut self.late, late) {
            (Some(s), true) => s,
            _ => &mut self.early,
        };
        solver.set_lcs(vec![req.lcs.clone()]).map_err(controller)?;
        solver.solve(req.x).map_err(controller)
    }

    /// [`Planner::plan`], showing each successful solve's full [`C3Solution`] to `observe`
    /// before it is reduced to the runner's [`Plan`].
    ///
    /// The runner's [`SolveStats`] keep η per projection but not f*, ρ̂, status or rank per
    /// knot; a caller that records those (the `reproduce` harness) observes them here, so
    /// its run applies exactly the inputs of a plain `C3Planner` run. `observe` is not
    /// called when the solve fails.
    pub fn plan_observed(
        &mut self,
        req: &PlanRequest<'_>,
        observe: impl FnOnce(&C3Solution),
    ) -> PlanOutcome {
        match self.solve(req) {
            Ok(sol) => {
                observe(&sol);
                let stats = solve_stats(&sol);
                PlanOutcome::Planned(Plan { u: sol.u0, states: sol.x, stats })
            }
            Err(e) => PlanOutcome::Failed { reason: e.to_string(), stats: SolveStats::default() },
        }
    }
}

/// Timings and statistics of a `c3-admm` solution in the runner's form.
pub fn solve_stats(sol: &C3Solution) -> SolveStats {
    let stats = sol.projection_stats.iter().flatten();
    SolveStats {
        solve_time_s: sol.timings.total_s,
        qp_time_s: sol.timings.qp_s.iter().sum(),
        projection_round_times_s: sol.timings.projection_step_s.clone(),
        projection_times_s: sol.timings.projection_s.iter().flatten().copied().collect(),
        etas: stats
            .clone()
            .filter_map(|s| {
                s.lower_bound.map(|f| (s.objective - f) / (1.0 + f.abs() + s.objective.abs()))
            })
            .collect(),
        nodes: stats.filter_map(|s| s.nodes).collect(),
        qp_failures: sol.qp_failures,
        projection_failures: sol.projection_failures,
    }
}

impl Planner for C3Planner {
    fn name(&self) -> String {
        self.method.name().to_string()
    }

    fn reset_delta(&mut self) {
        self.early.reset_delta();
        if let Some(late) = &mut self.late {
            late.reset_delta();
        }
    }

    fn plan(&mut self, req: &PlanRequest<'_>) -> PlanOutcome {
        self.plan_observed(req, |_| {})
    }
}
