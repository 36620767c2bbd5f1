//! `C3Solver`: the ADMM loop of Consensus Complementarity Control.

use std::time::Instant;

use lcs_model::{Dims, Lcs, LemkeOptions, LemkeStatus, solve_lemke};
use rayon::prelude::*;

use crate::check::check_vec;
use crate::dense::dist2;
use crate::error::C3Error;
use crate::options::{C3Options, DeltaCarry, DeltaInit, QpMethod};
use crate::problem::{BoundTarget, C3Problem, LinearBound};
use crate::projection::{Projection, ProjectionMethod, ProjectionSetup, ProjectionStats};
use crate::qp::QpModel;
use crate::qp::bounded::BoundedQp;
use crate::qp::kkt::solve_dense_kkt;
use crate::qp::lq::{LqHessian, LqLinear, RiccatiFactor, Trajectory};
use crate::solution::{C3Solution, SolveTimings};

/// The C3 MPC solver for one problem: set up once, then [`solve`](Self::solve) at every
/// re-plan, replacing the LCS ([`set_lcs`](Self::set_lcs)) or the target
/// ([`set_target`](Self::set_target)) in between.
///
/// One solve (after `../shared/spec/c3-reference-notes.md` §1, the current C++ code):
/// δ and the scaled dual w are reset (δ_x = x₀ with `delta_option = x0`; with a
/// [`DeltaCarry`] carry-over policy only w and δ_x are, as in the ICRA Python), then
/// `admm_iter` times: QP step (target δ − w, penalty G = ρ_s^i G⁰), per-knot projection of
/// z + w, dual update w ← (w + z − δ)/ρ_s; then one final QP whose u₀ is applied.
///
/// Kept across solves while the LCS is unchanged: the Riccati factorizations of every
/// iteration (they depend only on the LCS, costs and i) and the projections' warm starts.
pub struct C3Solver {
    problem: C3Problem,
    options: C3Options,
    method: ProjectionMethod,
    dims: Dims,
    n_c: usize,
    u_diag: Vec<f64>,
    scale: f64,
    model: QpModel,
    bounded: Option<BoundedQp>,
    hess: LqHessian,
    lin: LqLinear,
    factors: Vec<RiccatiFactor>,
    factor_valid: Vec<bool>,
    traj: Trajectory,
    projectors: Vec<Box<dyn Projection>>,
    pool: Option<rayon::ThreadPool>,
    u_prev: Vec<Vec<f64>>,
    z: Vec<Vec<f64>>,
    delta: Vec<Vec<f64>>,
    w: Vec<Vec<f64>>,
    targets: Vec<Vec<f64>>,
    lin_scratch: Vec<f64>,
    /// Update projectors in place on an LCS change (always, except in the tests that
    /// compare it with the rebuild path).
    in_place: bool,
}

impl std::fmt::Debug for C3Solver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("C3Solver")
            .field("dims", &self.dims)
            .field("horizon", &self.problem.horizon())
            .field("method", &self.method)
            .field("lcs_scale", &self.scale)
            .finish_non_exhaustive()
    }
}

impl C3Solver {
    /// Validates the options against the problem and sets everything up.
    ///
    /// Errors: invalid options, weights of the wrong length or negative, U not positive
    /// definite for a method that needs it, or a QP step that is not strictly convex.
    pub fn new(problem: C3Problem, options: C3Options) -> Result<Self, C3Error> {
        options.validate()?;
        let dims = problem.dims();
        let method = options.projection;
        let with_eta = method.uses_eta();
        let g_diag = options.g.diagonal("options.g", dims, with_eta)?;
        let u_diag = options.u.diagonal("options.u", dims, with_eta)?;
        let horizon = problem.horizon();
        let n_c = g_diag.len();
        let m = dims.n_lambda + dims.n_u;
        let (scale, scaled) = scale_lcs(problem.lcs(), options.scale_lcs)?;
        let scaled = scaled.unwrap_or_else(|| problem.lcs().to_vec());
        let model = QpModel::new(&problem, &scaled, &g_diag, with_eta);
        let bounded = build_bounded(&problem, &model, scale, &options)?;
        let pool = if options.threads > 1 {
            Some(rayon::ThreadPoolBuilder::new().num_threads(options.threads).build().map_err(
                |_| {
                    C3Error::param(
                        "options.threads",
                        options.threads,
                        "the rayon thread pool could not be built",
                    )
                },
            )?)
        } else {
            None
        };
        let n_fixed = if dims.n_lambda > 0 { dims.n_lambda } else { 0 };
        let mut solver = Self {
            hess: LqHessian::zeros(dims.n_x, m, horizon),
            lin: LqLinear::zeros(dims.n_x, m, horizon),
            factors: (0..=options.admm_iter)
                .map(|_| RiccatiFactor::new(dims.n_x, m, horizon, n_fixed))
                .collect(),
            factor_valid: vec![false; options.admm_iter + 1],
            traj: Trajectory::zeros(dims.n_x, m, horizon),
            projectors: Vec::new(),
            pool,
            u_prev: vec![vec![0.0; dims.n_u]; horizon],
            z: vec![vec![0.0; n_c]; horizon],
            delta: vec![vec![0.0; n_c]; horizon],
            w: vec![vec![0.0; n_c]; horizon],
            targets: vec![vec![0.0; n_c]; horizon],
            lin_scratch: Vec::new(),
            in_place: true,
            problem,
            options,
            method,
            dims,
            n_c,
            u_diag,
            scale,
            model,
            bounded,
        };
        solver.projectors = Setup {
            method: solver.method,
            options: &solver.options,
            u_diag: &solver.u_diag,
            horizon: solver.problem.horizon(),
        }
        .build_projectors(&scaled)?;
        // A QP that is not strictly convex is a modelling error: report it now.
        {
            solver.hess.assign_combination(&solver.model.base, 1.0, &solver.model.pen);
            let res = solver.factors[0].factor(&solver.model.dynamics, &solver.hess);
            if let Err(e) = res {
                return Err(C3Error::Weight {
                    name: format!("R[{}] + G (λ, u blocks)", e.knot),
                    expected: "positive definite",
                    detail: "the QP step's reduced Hessian R + G_vv + B̄ᵀPB̄ is singular: \
                             weight every force and input in R or G"
                        .into(),
                });
            }
            solver.factor_valid[0] = true;
        }
        Ok(solver)
    }

    /// The problem (with the current LCS and target).
    pub fn problem(&self) -> &C3Problem {
        &self.problem
    }

    /// The options.
    pub fn options(&self) -> &C3Options {
        &self.options
    }

    /// Replaces the LCS (one for every knot, or N). If it equals the current one nothing
    /// is rebuilt, so factorizations and warm starts are kept; otherwise the scaling, the
    /// QP model and the projections are updated in place (projections that cannot update
    /// in place are rebuilt), the factorizations are invalidated, and the B&B projections
    /// restart from the mode of the previous solve's first iteration.
    pub fn set_lcs(&mut self, lcs: Vec<Lcs>) -> Result<(), C3Error> {
        if lcs.as_slice() == self.problem.lcs() {
            return Ok(());
        }
        self.problem.set_lcs(lcs)?;
        let (scale, scaled) = scale_lcs(self.problem.lcs(), self.options.scale_lcs)?;
        if scale != self.scale {
            // A carried δ holds λ and η in the old scaled units (λ' = λ/s).
            let (nx, nl, nz) = (self.dims.n_x, self.dims.n_lambda, self.dims.n_z());
            let f = self.scale / scale;
            for d in &mut self.delta {
                d[nx..nx + nl].iter_mut().for_each(|v| *v *= f);
                d[nz..].iter_mut().for_each(|v| *v *= f);
            }
        }
        self.scale = scale;
        self.factor_valid.iter_mut().for_each(|v| *v = false);
        let scaled: &[Lcs] = scaled.as_deref().unwrap_or(self.problem.lcs());
        self.model.set_lcs(scaled);
        self.bounded = build_bounded(&self.problem, &self.model, scale, &self.options)?;
        let setup = Setup {
            method: self.method,
            options: &self.options,
            u_diag: &self.u_diag,
            horizon: self.problem.horizon(),
        };
        setup.update_projectors(&mut self.projectors, scaled, self.in_place)
    }

    /// Replaces the target trajectory (one state or N + 1). Keeps factorizations and warm
    /// starts (only linear terms change).
    pub fn set_target(&mut self, x_desired: Vec<Vec<f64>>) -> Result<(), C3Error> {
        self.problem.set_target(x_desired)?;
        self.model.set_target(&self.problem);
        Ok(())
    }

    /// Zeroes δ (every block, every knot). With [`DeltaCarry::Reset`] every solve does this
    /// itself; with the carry-over policies it is how a caller drops the carried δ, as the
    /// ICRA pivoting loop does every 150 plant steps.
    pub fn reset_delta(&mut self) {
        self.delta.iter_mut().for_each(|d| d.iter_mut().for_each(|v| *v = 0.0));
    }

    /// Forgets the projections' and the bounded QP's warm starts and the previous inputs.
    pub fn reset_warm_start(&mut self) {
        for p in &mut self.projectors {
            p.reset_warm_start();
        }
        if let Some(b) = &mut self.bounded {
            b.reset_warm_start();
        }
        self.u_prev.iter_mut().for_each(|u| u.iter_mut().for_each(|v| *v = 0.0));
    }

    /// One C3 solve from the current state `x0`.
    ///
    /// Errors only on a bad `x0` (wrong length or non-finite). Inner failures are recorded
    /// in the solution with their fallbacks (see [`C3Solution::qp_failures`] and
    /// [`C3Solution::projection_failures`]).
    pub fn solve(&mut self, x0: &[f64]) -> Result<C3Solution, C3Error> {
        check_vec("x0", x0, self.dims.n_x)?;
        let t_start = Instant::now();
        let Dims { n_x, n_lambda: nl, n_u } = self.dims;
        let horizon = self.problem.horizon();
        let iters = self.options.admm_iter;
        if !self.options.warm_start {
            for p in &mut self.projectors {
                p.reset_warm_start();
            }
            if let Some(b) = &mut self.bounded {
                b.reset_warm_start();
            }
        }
        let reset = self.options.delta_carry == DeltaCarry::Reset;
        for k in 0..horizon {
            if reset {
                self.delta[k].iter_mut().for_each(|v| *v = 0.0);
            }
            self.w[k].iter_mut().for_each(|v| *v = 0.0);
            if self.options.delta_option == DeltaInit::X0 {
                self.delta[k][..n_x].copy_from_slice(x0);
            }
        }
        let lambda0 = self.lemke_lambda0(x0);
        let mut timings = SolveTimings::default();
        let mut residuals = Vec::with_capacity(iters);
        let mut all_stats = Vec::with_capacity(iters);
        let mut qp_failures = 0;
        let mut projection_failures = 0;
        let mut factorizations = 0;
        let mut rho = 1.0;
        for i in 0..=iters {
            for k in 0..horizon {
                for ((t, d), w) in self.targets[k].iter_mut().zip(&self.delta[k]).zip(&self.w[k]) {
                    *t = d - w;
                }
            }
            let t_qp = Instant::now();
            let ok = self.qp_step(i, rho, x0, lambda0.as_deref(), &mut factorizations);
            if !ok {
                qp_failures += 1;
                self.qp_fallback(x0);
            }
            self.fill_z_from_traj();
            timings.qp_s.push(t_qp.elapsed().as_secs_f64());
            let final_projection = self.options.delta_carry == DeltaCarry::CarryOverFinalProjection;
            if i == iters && !final_projection {
                break;
            }
            for k in 0..horizon {
                for ((t, z), w) in self.targets[k].iter_mut().zip(&self.z[k]).zip(&self.w[k]) {
                    *t = z + w;
                }
            }
            let t_proj = Instant::now();
            let stats = self.project_all();
            timings.projection_step_s.push(t_proj.elapsed().as_secs_f64());
            projection_failures += stats.iter().filter(|s| !s.status.is_success()).count();
            timings.projection_s.push(stats.iter().map(|s| s.time_s).collect());
            all_stats.push(stats);
            if i == iters {
                // The carried δ of the ICRA loop; w is reset by the next solve.
                break;
            }
            let mut res = 0.0;
            for k in 0..horizon {
                let r = dist2(&self.z[k], &self.delta[k]);
                res += r * r;
                for ((w, z), d) in self.w[k].iter_mut().zip(&self.z[k]).zip(&self.delta[k]) {
                    *w = (*w + z - d) / self.options.rho_scale;
                }
            }
            residuals.push(res.sqrt());
            rho *= self.options.rho_scale;
        }
        let s = self.scale;
        let nz = self.dims.n_z();
        let mut x: Vec<Vec<f64>> = (0..=horizon).map(|k| self.traj.x(k).to_vec()).collect();
        let mut lambda: Vec<Vec<f64>> =
            (0..horizon).map(|k| self.traj.v(k)[..nl].iter().map(|l| l * s).collect()).collect();
        let mut u: Vec<Vec<f64>> = (0..horizon).map(|k| self.traj.v(k)[nl..].to_vec()).collect();
        let u0 = u[0].clone();
        let delta: Vec<Vec<f64>> = self
            .delta
            .iter()
            .map(|d| {
                let mut d = d.clone();
                d[n_x..n_x + nl].iter_mut().for_each(|l| *l *= s);
                d[nz..].iter_mut().for_each(|e| *e *= s);
                d
            })
            .collect();
        if !self.options.end_on_qp_step {
            lambda = delta.iter().map(|d| d[n_x..n_x + nl].to_vec()).collect();
            u = delta.iter().map(|d| d[n_x + nl..n_x + nl + n_u].to_vec()).collect();
            x = vec![x0.to_vec()];
            for k in 0..horizon {
                let next = self.problem.lcs_at(k).next_state(&x[k], &u[k], &lambda[k])?;
                x.push(next);
            }
        }
        if self.options.penalize_input_change {
            for k in 0..horizon {
                self.u_prev[k].copy_from_slice(self.traj.v(k)[nl..].as_ref());
            }
        }
        timings.total_s = t_start.elapsed().as_secs_f64();
        Ok(C3Solution {
            u0,
            x,
            lambda,
            u,
            delta,
            residuals,
            timings,
            projection_stats: all_stats,
            qp_failures,
            projection_failures,
            lambda0_fixed: lambda0.is_some(),
            lcs_scale: s,
            factorizations,
        })
    }

    /// λ₀ from Lemke at x₀ when H₀ ≡ 0 and the option is on (scaled units).
    fn lemke_lambda0(&self, x0: &[f64]) -> Option<Vec<f64>> {
        let nl = self.dims.n_lambda;
        if !self.options.lemke_lambda0 || nl == 0 {
            return None;
        }
        let l0 = self.problem.lcs_at(0);
        let h = l0.h();
        if (0..h.nrows()).any(|i| (0..h.ncols()).any(|j| h[(i, j)] != 0.0)) {
            return None;
        }
        let u_zero = vec![0.0; self.dims.n_u];
        let lcp = l0.contact_lcp(x0, &u_zero).ok()?;
        let sol = solve_lemke(&lcp, &LemkeOptions::default()).ok()?;
        (sol.status == LemkeStatus::Solved).then(|| sol.z.iter().map(|l| l / self.scale).collect())
    }

    /// Solves QP number `i` (penalty ρ G⁰) into `self.traj`. Returns false on failure.
    fn qp_step(
        &mut self,
        i: usize,
        rho: f64,
        x0: &[f64],
        lambda0: Option<&[f64]>,
        factorizations: &mut usize,
    ) -> bool {
        let u_ref = self.options.penalize_input_change.then_some(self.u_prev.as_slice());
        self.model.fill_linear(rho, &self.targets, u_ref, &mut self.lin, &mut self.lin_scratch);
        if let Some(b) = &mut self.bounded {
            self.hess.assign_combination(&self.model.base, rho, &self.model.pen);
            return b.solve(
                i,
                &self.model.dynamics,
                &self.hess,
                &self.lin,
                x0,
                lambda0,
                &mut self.traj,
            );
        }
        match self.options.qp {
            QpMethod::Riccati => {
                // With ρ_s = 1 every iteration has the same Hessian: one factorization
                // serves them all.
                let i = if self.options.rho_scale == 1.0 { 0 } else { i };
                if !self.factor_valid[i] {
                    self.hess.assign_combination(&self.model.base, rho, &self.model.pen);
                    *factorizations += 1;
                    if self.factors[i].factor(&self.model.dynamics, &self.hess).is_err() {
                        return false;
                    }
                    self.factor_valid[i] = true;
                }
                self.factors[i]
                    .solve(&self.model.dynamics, &self.lin, x0, lambda0, &mut self.traj)
                    .is_ok()
            }
            QpMethod::DenseKkt => {
                self.hess.assign_combination(&self.model.base, rho, &self.model.pen);
                *factorizations += 1;
                solve_dense_kkt(
                    &self.model.dynamics,
                    &self.hess,
                    &self.lin,
                    x0,
                    lambda0,
                    &mut self.traj,
                )
            }
        }
    }

    /// The reference's fallback for a failed QP: x_k = x₀, λ_k = 0, u_k = 0.
    fn qp_fallback(&mut self, x0: &[f64]) {
        let n = self.dims.n_x;
        for k in 0..=self.problem.horizon() {
            self.traj.x[k * n..(k + 1) * n].copy_from_slice(x0);
        }
        self.traj.v.iter_mut().for_each(|v| *v = 0.0);
    }

    fn fill_z_from_traj(&mut self) {
        let n = self.dims.n_x;
        let nz = self.dims.n_z();
        for k in 0..self.problem.horizon() {
            let (xk, vk) = (self.traj.x(k), self.traj.v(k));
            let z = &mut self.z[k];
            z[..n].copy_from_slice(xk);
            z[n..nz].copy_from_slice(vk);
            if self.model.with_eta {
                let (head, tail) = z.split_at_mut(nz);
                self.model.eta(k, head, tail);
            }
        }
    }

    /// Projects `targets[k]` into `delta[k]` for every knot, in parallel when configured.
    fn project_all(&mut self) -> Vec<ProjectionStats> {
        let parallel = self.pool.is_some()
            && self.problem.horizon() > 1
            && self.method != ProjectionMethod::C3Plus;
        let work = self.projectors.iter_mut().zip(&self.targets).zip(self.delta.iter_mut());
        match (&self.pool, parallel) {
            (Some(pool), true) => {
                let mut items: Vec<_> = work.collect();
                pool.install(|| items.par_iter_mut().map(|((p, t), d)| p.project(t, d)).collect())
            }
            _ => work.map(|((p, t), d)| p.project(t, d)).collect(),
        }
    }

    /// The consensus dimension n_c.
    pub fn consensus_dim(&self) -> usize {
        self.n_c
    }
}

/// What building or updating the projectors needs from the solver.
struct Setup<'a> {
    method: ProjectionMethod,
    options: &'a C3Options,
    u_diag: &'a [f64],
    horizon: usize,
}

impl Setup<'_> {
    fn setup(&self, lcs: &Lcs) -> Result<ProjectionSetup, C3Error> {
        ProjectionSetup::from_lcs(lcs, self.u_diag, self.method.uses_eta(), self.options.big_m)
    }

    /// One projector per knot (`scaled` holds 1 or N LCS).
    fn build_projectors(&self, scaled: &[Lcs]) -> Result<Vec<Box<dyn Projection>>, C3Error> {
        let build = |lcs: &Lcs| self.method.build(self.setup(lcs)?, self.options);
        let horizon = self.horizon;
        if scaled.len() == 1 {
            // One LCS for every knot: set up once, copy the rest.
            let first = build(&scaled[0])?;
            let mut out = Vec::with_capacity(horizon);
            for _ in 1..horizon {
                out.push(match first.boxed_clone() {
                    Some(p) => p,
                    None => build(&scaled[0])?,
                });
            }
            out.push(first);
            return Ok(out);
        }
        scaled.iter().map(build).collect()
    }

    /// Updates the projectors in place for a new (scaled) LCS list; methods without an
    /// in-place update are rebuilt and seeded with their predecessor's first-iteration mode.
    fn update_projectors(
        &self,
        projectors: &mut Vec<Box<dyn Projection>>,
        scaled: &[Lcs],
        in_place: bool,
    ) -> Result<(), C3Error> {
        let first = self.setup(&scaled[0])?;
        if !(in_place && projectors[0].update_setup(&first)?) {
            let new = self.build_projectors(scaled)?;
            let old = std::mem::replace(projectors, new);
            for (p, o) in projectors.iter_mut().zip(&old) {
                if let Some(mode) = o.warm_mode() {
                    p.seed_warm_mode(mode);
                }
            }
            return Ok(());
        }
        for k in 1..projectors.len() {
            let (lead, rest) = projectors.split_at_mut(k);
            let p = &mut rest[0];
            // Knots sharing one LCS copy knot 0's freshly computed data.
            if scaled.len() == 1 && p.update_like(lead[0].as_ref()) {
                continue;
            }
            let setup = if scaled.len() == 1 { first.clone() } else { self.setup(&scaled[k])? };
            if !p.update_setup(&setup)? {
                let mut fresh = self.method.build(setup, self.options)?;
                if let Some(mode) = p.warm_mode() {
                    fresh.seed_warm_mode(mode);
                }
                *p = fresh;
            }
        }
        Ok(())
    }
}

/// s = ‖A₀‖_F/‖D₀‖_F and the scaled LCS (D ← sD, E ← E/s, H ← H/s, c ← c/s), or s = 1
/// and `None` (use `lcs` as it is: no copy).
fn scale_lcs(lcs: &[Lcs], enabled: bool) -> Result<(f64, Option<Vec<Lcs>>), C3Error> {
    let fro = |m: &faer::Mat<f64>| -> f64 {
        (0..m.ncols())
            .map(|j| (0..m.nrows()).map(|i| m[(i, j)] * m[(i, j)]).sum::<f64>())
            .sum::<f64>()
            .sqrt()
    };
    let first = &lcs[0];
    if !enabled || first.dims().n_lambda == 0 {
        return Ok((1.0, None));
    }
    let dn = fro(first.d());
    let s = if dn > 0.0 { fro(first.a()) / dn } else { 1.0 };
    if s == 1.0 {
        return Ok((1.0, None));
    }
    let scaled = lcs
        .iter()
        .map(|l| {
            Lcs::new(
                l.a().clone(),
                l.b().clone(),
                l.d() * faer::Scale(s),
                l.dvec().to_vec(),
                l.e() * faer::Scale(1.0 / s),
                l.f().clone(),
                l.h() * faer::Scale(1.0 / s),
                l.c().iter().map(|c| c / s).collect(),
                l.dt(),
            )
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok((s, Some(scaled)))
}

/// The bounded QP when the problem has bounds (force rows rescaled to λ' = λ/s).
fn build_bounded(
    problem: &C3Problem,
    model: &QpModel,
    s: f64,
    options: &C3Options,
) -> Result<Option<BoundedQp>, C3Error> {
    if problem.bounds().is_empty() {
        return Ok(None);
    }
    let bounds: Vec<LinearBound> = problem
        .bounds()
        .iter()
        .map(|b| {
            let mut b = b.clone();
            if b.on == BoundTarget::Force {
                b.a = &b.a * faer::Scale(s);
            }
            b
        })
        .collect();
    Ok(Some(BoundedQp::new(model, &bounds, options.admm_iter, options.warm_start)?))
}

#[cfg(test)]
mod tests {
    //! `set_lcs` updates the QP model and the projectors in place; these tests check that
    //! a solver carried through a sequence of changing LCSs answers exactly as a solver
    //! built afresh for each (the B&B is exact, so its warm start may only change speed).

    use super::*;
    use crate::options::BlockWeights;
    use crate::problem::C3Costs;
    use faer::Mat;
    use lcs_model::LcsData;

    fn pivot_points() -> Vec<(Lcs, Vec<f64>)> {
        #[derive(serde::Deserialize)]
        struct Point {
            #[serde(flatten)]
            lcs: LcsData,
            x: Vec<f64>,
        }
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/pivot_lcs_public.json");
        let raw: Vec<Point> =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        raw.into_iter().map(|p| (Lcs::from_data(&p.lcs).unwrap(), p.x)).collect()
    }

    fn problem(lcs: Vec<Lcs>, horizon: usize) -> C3Problem {
        let diag =
            |v: &[f64]| Mat::from_fn(v.len(), v.len(), |i, j| if i == j { v[i] } else { 0.0 });
        let q = diag(&[100.0, 11.0, 100.0, 9.0, 100.0, 11.0, 50.0, 1.0, 50.0, 1.0]);
        let costs = C3Costs::uniform(q.clone(), diag(&[0.01; 4]), q, horizon, 1.0).unwrap();
        let target =
            vec![0.0, 0.0, 2f64.sqrt(), 0.0, std::f64::consts::FRAC_PI_4, 0.0, 0.9, 0.0, 0.9, 0.0];
        C3Problem::new(lcs, costs).unwrap().with_target(vec![target]).unwrap()
    }

    fn options(projection: ProjectionMethod, scale_lcs: bool, rho_scale: f64) -> C3Options {
        C3Options {
            admm_iter: 5,
            rho_scale,
            g: BlockWeights::scalars(0.02, 0.02, 0.02, 0.02),
            u: BlockWeights::scalars(1000.0, 1.0, 1.0, 1.0),
            scale_lcs,
            projection,
            ..C3Options::default()
        }
    }

    fn assert_same(a: &C3Solution, b: &C3Solution, label: &str) {
        let flat = |s: &C3Solution| -> Vec<f64> {
            s.x.iter().chain(&s.u).chain(&s.lambda).chain(&s.delta).flatten().copied().collect()
        };
        let (fa, fb) = (flat(a), flat(b));
        assert_eq!(fa.len(), fb.len());
        for (p, q) in fa.iter().zip(&fb) {
            assert!((p - q).abs() <= 1e-9 * (1.0 + q.abs()), "{label}: {p} vs {q}");
        }
        assert_eq!(a.projection_failures, b.projection_failures, "{label}");
        assert_eq!(a.qp_failures, b.qp_failures, "{label}");
    }

    /// Runs `reused` through `lcs(step)` and compares every solve with `other(step)`.
    fn run_sequence(
        opts: &C3Options,
        horizon: usize,
        steps: usize,
        lcs: impl Fn(usize) -> Vec<Lcs>,
        mut other: impl FnMut(usize, &[f64]) -> C3Solution,
        label: &str,
    ) {
        let pts = pivot_points();
        let mut reused = C3Solver::new(problem(lcs(0), horizon), opts.clone()).unwrap();
        for step in 1..=steps {
            reused.set_lcs(lcs(step)).unwrap();
            let x = &pts[step % pts.len()].1;
            let a = reused.solve(x).unwrap();
            let b = other(step, x);
            let label = format!("{label} step {step}");
            assert_same(&a, &b, &label);
            let want = if opts.rho_scale == 1.0 { 1 } else { opts.admm_iter + 1 };
            assert_eq!(a.factorizations, want, "{label}: one factorization per distinct ρ");
        }
    }

    fn configs() -> Vec<(C3Options, String)> {
        let mut out = Vec::new();
        for (method, scale, rho_scale) in [
            (ProjectionMethod::Miqp, false, 1.1),
            (ProjectionMethod::Miqp, true, 1.1),
            (ProjectionMethod::Miqp, false, 1.0),
            (ProjectionMethod::Lcp, true, 1.1),
        ] {
            out.push((
                options(method, scale, rho_scale),
                format!("{method} scale {scale} ρ_s {rho_scale}"),
            ));
        }
        out
    }

    /// The SDP projections update in place by rebuilding themselves for the new data
    /// (`update_setup`, `update_like` for knots sharing knot 0's LCS); `sdp-tight` keeps its
    /// lazy RLT working set, which may change the SDPs solved but not the rounded answer.
    #[test]
    fn sdp_projections_update_in_place_like_a_rebuild() {
        let pts = pivot_points();
        let n = pts.len();
        for method in [ProjectionMethod::SdpLcp, ProjectionMethod::SdpTight] {
            let opts = options(method, false, 1.1);
            let shared = |s: usize| vec![pts[s % n].0.clone()];
            let mut rebuilt = C3Solver::new(problem(shared(0), 4), opts.clone()).unwrap();
            rebuilt.in_place = false;
            run_sequence(
                &opts,
                4,
                3,
                shared,
                |s, x| {
                    rebuilt.set_lcs(shared(s)).unwrap();
                    rebuilt.solve(x).unwrap()
                },
                &format!("{method}"),
            );
        }
    }

    #[test]
    fn set_lcs_in_place_equals_a_fresh_solver_without_warm_start() {
        // Without warm starts a solve depends only on the data, so the solver carried
        // through the sequence must answer as one built for each LCS.
        let pts = pivot_points();
        let n = pts.len();
        for (mut opts, label) in configs() {
            opts.warm_start = false;
            let shared = |s: usize| vec![pts[s % n].0.clone()];
            run_sequence(
                &opts,
                6,
                2 * n,
                shared,
                |s, x| {
                    C3Solver::new(problem(shared(s), 6), opts.clone()).unwrap().solve(x).unwrap()
                },
                &label,
            );
            let varying = |s: usize| (0..5).map(|k| pts[(k + s) % n].0.clone()).collect();
            run_sequence(
                &opts,
                5,
                n,
                varying,
                |s, x| {
                    C3Solver::new(problem(varying(s), 5), opts.clone()).unwrap().solve(x).unwrap()
                },
                &format!("{label} time-varying"),
            );
        }
    }

    #[test]
    fn set_lcs_in_place_equals_rebuilding_the_projectors_with_warm_start() {
        // With warm starts the reference is the rebuild path (new projectors seeded with
        // the previous first-iteration modes), which the in-place update must reproduce.
        let pts = pivot_points();
        let n = pts.len();
        for (opts, label) in configs() {
            let shared = |s: usize| vec![pts[s % n].0.clone()];
            let mut rebuilt = C3Solver::new(problem(shared(0), 6), opts.clone()).unwrap();
            rebuilt.in_place = false;
            run_sequence(
                &opts,
                6,
                2 * n,
                shared,
                |s, x| {
                    rebuilt.set_lcs(shared(s)).unwrap();
                    rebuilt.solve(x).unwrap()
                },
                &label,
            );
            let varying = |s: usize| (0..5).map(|k| pts[(k + s) % n].0.clone()).collect();
            let mut rebuilt = C3Solver::new(problem(varying(0), 5), opts.clone()).unwrap();
            rebuilt.in_place = false;
            run_sequence(
                &opts,
                5,
                n,
                varying,
                |s, x| {
                    rebuilt.set_lcs(varying(s)).unwrap();
                    rebuilt.solve(x).unwrap()
                },
                &format!("{label} time-varying"),
            );
        }
    }
}
