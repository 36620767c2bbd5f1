//! The exact projections: branch and bound on the complementarity pairs (`bnb-miqp`).

use std::time::Instant;

use bnb_miqp::{BigMSolver, BnbSettings, BnbStatus, CcSolution, CcSolver, PairSide};

use super::{Projection, ProjectionSetup, ProjectionStats, ProjectionStatus};
use crate::error::C3Error;

fn settings(s: &BnbSettings, warm_start: bool) -> BnbSettings {
    BnbSettings { warm_start: s.warm_start && warm_start, ..s.clone() }
}

/// Maps a B&B solution to δ and the stats; on no feasible point δ is the target.
fn finish(
    sol: &CcSolution,
    target: &[f64],
    delta: &mut [f64],
    nz: usize,
    t0: Instant,
) -> ProjectionStats {
    let found = sol.v.iter().all(|v| v.is_finite());
    let status = match sol.status {
        BnbStatus::Optimal if found => ProjectionStatus::Optimal,
        BnbStatus::Infeasible => ProjectionStatus::Infeasible,
        _ if found => ProjectionStatus::Feasible,
        _ => ProjectionStatus::Failed,
    };
    delta.copy_from_slice(target);
    if found {
        delta[..nz].copy_from_slice(&sol.v);
    }
    let mut st = ProjectionStats::new(status, if found { sol.objective } else { 0.0 });
    st.lower_bound = sol.lower_bound.is_finite().then_some(sol.lower_bound);
    st.nodes = Some(sol.nodes);
    st.iterations = sol.qp_iterations;
    st.time_s = t0.elapsed().as_secs_f64();
    st
}

/// Exact projection by branching on the pairs (`bnb_miqp::CcSolver`): one solver per knot,
/// warm-started from its previous call (root working set and mode) unless reset.
///
/// It also keeps the mode found at the first ADMM iteration of the latest solve (calls are
/// counted modulo `admm_iter`, one call per iteration and solve). When the LCS changes and
/// the projector is rebuilt, the new one starts its first call from that mode
/// ([`Projection::seed_warm_mode`]) instead of cold, as the reference seeds Gurobi per
/// (iteration, knot) from the previous MPC solve. Later iterations keep the in-solve warm
/// start (the previous iteration's mode): seeding every iteration from the previous solve
/// instead was measured to cost nodes on the pivoting benchmark (458 vs 431 per solve).
#[derive(Debug, Clone)]
pub struct MiqpProjection {
    solver: CcSolver,
    nz: usize,
    pairs: usize,
    warm_start: bool,
    iters: usize,
    calls: usize,
    /// The mode of the latest first-iteration call (empty: none yet).
    first_mode: Vec<PairSide>,
}

impl MiqpProjection {
    /// Sets up the solver (factors U and the least-distance rows once).
    pub fn new(setup: ProjectionSetup, miqp: &BnbSettings) -> Result<Self, C3Error> {
        Self::with_warm_start(setup, miqp, true, 1)
    }

    pub(crate) fn with_warm_start(
        setup: ProjectionSetup,
        miqp: &BnbSettings,
        warm_start: bool,
        admm_iter: usize,
    ) -> Result<Self, C3Error> {
        let settings = settings(miqp, warm_start);
        let warm_start = settings.warm_start;
        let solver = CcSolver::new(&setup.cc_problem(), settings)
            .map_err(|e| C3Error::ProjectionSetup { method: "miqp", message: e.to_string() })?;
        let pairs = setup.dims.n_lambda;
        Ok(Self {
            solver,
            nz: setup.dims.n_z(),
            pairs,
            warm_start,
            iters: admm_iter.max(1),
            calls: 0,
            first_mode: Vec::with_capacity(pairs),
        })
    }
}

impl Projection for MiqpProjection {
    fn boxed_clone(&self) -> Option<Box<dyn Projection>> {
        Some(Box::new(self.clone()))
    }

    fn project(&mut self, target: &[f64], delta: &mut [f64]) -> ProjectionStats {
        let t0 = Instant::now();
        let first = self.calls.is_multiple_of(self.iters);
        self.calls = self.calls.wrapping_add(1);
        match self.solver.solve(&target[..self.nz]) {
            Ok(sol) => {
                if first && self.warm_start && !sol.mode.is_empty() {
                    self.first_mode.clear();
                    self.first_mode.extend_from_slice(&sol.mode);
                }
                finish(sol, target, delta, self.nz, t0)
            }
            Err(_) => {
                delta.copy_from_slice(target);
                ProjectionStats::new(ProjectionStatus::Failed, 0.0)
            }
        }
    }

    fn reset_warm_start(&mut self) {
        self.solver.reset_warm_start();
        self.calls = 0;
        self.first_mode.clear();
    }

    fn warm_mode(&self) -> Option<&[PairSide]> {
        (self.warm_start && !self.first_mode.is_empty()).then_some(self.first_mode.as_slice())
    }

    fn seed_warm_mode(&mut self, mode: &[PairSide]) {
        // A fresh projector only: its first call is the next solve's first iteration.
        if self.warm_start && self.calls == 0 && mode.len() == self.pairs {
            // The length is the number of pairs, so this cannot fail.
            let _ = self.solver.set_warm_mode(mode);
        }
    }

    fn update_setup(&mut self, setup: &ProjectionSetup) -> Result<bool, C3Error> {
        self.solver
            .update(&setup.cc_problem())
            .map_err(|e| C3Error::ProjectionSetup { method: "miqp", message: e.to_string() })?;
        self.restart_as_seeded();
        Ok(true)
    }

    fn update_like(&mut self, leader: &dyn Projection) -> bool {
        let Some(leader) = leader.as_any().and_then(|a| a.downcast_ref::<MiqpProjection>()) else {
            return false;
        };
        if self.solver.copy_problem_from(&leader.solver).is_err() {
            return false;
        }
        self.restart_as_seeded();
        true
    }

    fn as_any(&self) -> Option<&dyn std::any::Any> {
        Some(self)
    }
}

impl MiqpProjection {
    /// The warm state of a projector built afresh for the new data and seeded with this
    /// one's first-iteration mode (what `C3Solver::set_lcs` did by rebuilding): the B&B
    /// state is cold except for that mode, and the iteration count restarts.
    fn restart_as_seeded(&mut self) {
        self.solver.reset_warm_start();
        if self.warm_start && !self.first_mode.is_empty() {
            // The length is the number of pairs, so this cannot fail.
            let _ = self.solver.set_warm_mode(&self.first_mode);
        }
        self.first_mode.clear();
        self.calls = 0;
    }
}

/// Exact projection for the report's big-M model (`bnb_miqp::BigMSolver`): λ ≤ M(1 − s),
/// w ≤ M s, s binary. Equal to `miqp` whenever the optimum has every λ_i, w_i ≤ M.
#[derive(Debug, Clone)]
pub struct MiqpBigMProjection {
    solver: BigMSolver,
    nz: usize,
}

impl MiqpBigMProjection {
    /// Sets up the big-M model with M = `setup.big_m`.
    pub fn new(setup: ProjectionSetup, miqp: &BnbSettings) -> Result<Self, C3Error> {
        let solver =
            BigMSolver::new(&setup.cc_problem(), setup.big_m, settings(miqp, true)).map_err(
                |e| C3Error::ProjectionSetup { method: "miqp-bigm", message: e.to_string() },
            )?;
        Ok(Self { solver, nz: setup.dims.n_z() })
    }
}

impl Projection for MiqpBigMProjection {
    fn boxed_clone(&self) -> Option<Box<dyn Projection>> {
        Some(Box::new(self.clone()))
    }

    fn project(&mut self, target: &[f64], delta: &mut [f64]) -> ProjectionStats {
        let t0 = Instant::now();
        match self.solver.solve(&target[..self.nz]) {
            Ok(sol) => finish(sol, target, delta, self.nz, t0),
            Err(_) => {
                delta.copy_from_slice(target);
                ProjectionStats::new(ProjectionStatus::Failed, 0.0)
            }
        }
    }
}
