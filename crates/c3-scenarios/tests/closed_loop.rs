//! C3 in the closed loop on the three scenarios, judged by the success criteria.

use c3_admm::ProjectionMethod;
use c3_scenarios::config::{ModelParams, ScenarioConfig, ScenarioKind};
use c3_scenarios::{C3Planner, CartpoleReference, D34Entry, PivotingParams, run, summarize};

fn pivoting_reference_code() -> ScenarioConfig {
    let mut cfg = ScenarioConfig::default_for(ScenarioKind::Pivoting);
    cfg.model = ModelParams::Pivoting(PivotingParams::reference_code());
    cfg
}

#[test]
fn pivoting_with_miqp_reaches_the_goal_on_every_seed() {
    // The public code's parameters (μ3 = 0.1), σ = 0.1, the reference initial state, 7000
    // plant steps and 100 re-plans per run.
    for seed in [0, 1, 2, 3] {
        let mut cfg = pivoting_reference_code();
        cfg.run.seed = seed;
        let mut planner = C3Planner::new(&cfg, ProjectionMethod::Miqp).unwrap();
        let res = run(&cfg, &mut planner).unwrap();
        let s = summarize(&res);
        assert!(s.success, "seed {seed}: {:?}", s.checks);
        assert_eq!(s.mpc_solves, 100);
        assert_eq!(s.solver_failures, 0);
        assert_eq!(s.plant_failures, 0);
        // Every solve recorded its timings: 5 projection rounds of 10 knots each, 4 of
        // ADMM and the one after the applied QP whose δ the next re-plan starts from
        // (`DeltaCarry::CarryOverFinalProjection`, as the ICRA loop).
        for rec in &res.solves {
            assert_eq!(rec.stats.projection_round_times_s.len(), 5);
            assert_eq!(rec.stats.projection_times_s.len(), 50);
            assert!(rec.stats.solve_time_s > 0.0);
            // Normal forces are clipped at zero before reaching the plant.
            assert!(rec.applied_u[2] >= 0.0 && rec.applied_u[3] >= 0.0);
        }
        // The exact projection proves its optimum: η is a round-off-level gap.
        let eta = s.eta.expect("the B&B reports lower bounds");
        assert!(eta.max < 1e-6, "η max {}", eta.max);
    }
}

#[test]
fn pivoting_with_miqp_at_the_reports_friction_reaches_the_goal_with_the_corrected_d34() {
    // μ3 = 1 (the default) with D[3][4] = Δ·sin θ: every seed of 0..20 meets the criterion
    // (with the reference code's Δ² entry 14 of 20 do; docs/scenarios.md), here four.
    for seed in [0, 3, 5, 9] {
        let mut cfg = ScenarioConfig::default_for(ScenarioKind::Pivoting);
        cfg.model = ModelParams::Pivoting(PivotingParams {
            d34: D34Entry::Corrected,
            ..PivotingParams::default()
        });
        cfg.run.seed = seed;
        let mut planner = C3Planner::new(&cfg, ProjectionMethod::Miqp).unwrap();
        let s = summarize(&run(&cfg, &mut planner).unwrap());
        assert!(s.success, "seed {seed}: {:?}", s.checks);
        assert_eq!(s.solver_failures, 0);
    }
}

#[test]
fn finger_gaiting_with_miqp_lifts_the_object_within_the_limits() {
    let cfg = ScenarioConfig::default_for(ScenarioKind::FingerGaiting);
    let mut planner = C3Planner::new(&cfg, ProjectionMethod::Miqp).unwrap();
    let res = run(&cfg, &mut planner).unwrap();
    let s = summarize(&res);
    assert!(s.success, "{:?}", s.checks);
    // From x_o = −8 to within 0.5 of 0 in 6 s.
    assert!(s.final_state[0].abs() <= 0.5 && res.states[0][0] == -8.0);
    // Every plan keeps the grippers in [1, 3] and [3, 5] (QP tolerance).
    for rec in &res.solves {
        assert!(rec.planned_bound_violation <= 1e-3, "step {}", rec.step);
    }
    assert_eq!(s.mpc_solves, 60);
}

#[test]
fn cartpole_stabilizes_for_both_references() {
    for (reference, method) in [
        (CartpoleReference::Python, ProjectionMethod::Lcp),
        (CartpoleReference::Python, ProjectionMethod::Miqp),
        (CartpoleReference::Cpp, ProjectionMethod::Miqp),
    ] {
        let cfg = ScenarioConfig::cartpole(reference);
        let mut planner = C3Planner::new(&cfg, method).unwrap();
        let res = run(&cfg, &mut planner).unwrap();
        let s = summarize(&res);
        assert!(s.success, "{reference:?} {method:?}: {:?}", s.checks);
        // The pole touched a wall on the way (a contact-rich recovery, not plain LQR).
        let touched = res.forces.iter().any(|l| l.iter().any(|&f| f > 1e-6));
        assert!(touched || reference == CartpoleReference::Cpp, "{reference:?}: no wall contact");
    }
}

#[test]
fn c3plus_with_its_own_weights_stabilizes_the_cartpole_and_lifts_the_object() {
    // C3+ weights (augmented cost on λ and η only): with the C3 weights it diverged on both.
    let cart = ScenarioConfig::cartpole(CartpoleReference::Python);
    let fg = ScenarioConfig::default_for(ScenarioKind::FingerGaiting);
    for cfg in [cart, fg] {
        assert_eq!((cfg.admm.c3plus.g_x, cfg.admm.c3plus.g_u), (0.0, 0.0));
        let mut planner = C3Planner::new(&cfg, ProjectionMethod::C3Plus).unwrap();
        let res = run(&cfg, &mut planner).unwrap();
        let s = summarize(&res);
        assert!(s.success, "{}: {:?}", cfg.scenario, s.checks);
        assert_eq!(s.solver_failures, 0);
    }
}
