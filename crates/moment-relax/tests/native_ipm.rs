//! The native interior-point method on SDPs with known answers and on random strictly
//! feasible SDPs (KKT residuals and zero duality gap).

mod common;

use faer::{Mat, Side};
use moment_relax::{
    NativeIpm, SdpConstraint, SdpProblem, SdpSolver, SdpStatus, SymMatrix, residuals,
};
use rand::Rng;

#[test]
fn trace_one_gives_the_smallest_eigenvalue() {
    let mut r = common::rng(1);
    for n in [1, 2, 5, 9] {
        let c = common::random_pd(&mut r, n);
        let c = Mat::from_fn(n, n, |i, j| c[(i, j)] - if i == j { 1.0 } else { 0.0 });
        let mut p = SdpProblem::new(vec![n], 0, 0);
        p.c_blocks[0] = SymMatrix::from_dense(&c, 0.0);
        let mut con = SdpConstraint::new(&[n], 1.0, 1.0);
        for i in 0..n {
            con.a_blocks[0].add_entry(i, i, 1.0);
        }
        p.constraints.push(con);
        let sol = NativeIpm::default().solve(&p).unwrap();
        assert_eq!(sol.status, SdpStatus::Optimal);
        let lmin = c.self_adjoint_eigenvalues(Side::Lower).unwrap()[0];
        assert!((sol.primal_objective - lmin).abs() < 1e-7, "{} vs {lmin}", sol.primal_objective);
        assert!((sol.dual_objective - lmin).abs() < 1e-7);
    }
}

#[test]
fn random_strictly_feasible_sdps_converge_with_small_kkt_residuals() {
    // Random instances are often degenerate at the optimum (more constraints than the
    // optimal face has dimensions), where the Schur complement turns singular to working
    // precision; the solver may then stop at the best iterate as `Inaccurate`.
    let mut optimal = 0;
    for seed in 0..60 {
        let p = common::random_sdp(seed);
        let sol = NativeIpm::default().solve(&p).unwrap();
        assert!(
            matches!(sol.status, SdpStatus::Optimal | SdpStatus::Inaccurate),
            "seed {seed}: {:?} {:?}",
            sol.status,
            sol.residuals
        );
        optimal += usize::from(sol.status == SdpStatus::Optimal);
        let tol = if sol.status == SdpStatus::Optimal { 1e-7 } else { 1e-5 };
        let res = residuals(&p, &sol).unwrap();
        assert!(res.primal < tol, "seed {seed}: {res:?}");
        assert!(res.dual < tol, "seed {seed}: {res:?}");
        assert!(res.gap < tol, "seed {seed}: {res:?}");
        assert!(
            (res.gap - sol.residuals.gap).abs() < 1e-9,
            "seed {seed}: reported residuals differ"
        );
        for (b, x) in sol.x_blocks.iter().enumerate() {
            let ev = x.self_adjoint_eigenvalues(Side::Lower).unwrap();
            assert!(ev[0] > -1e-9, "seed {seed} block {b}: λmin(X) = {}", ev[0]);
            let ev = sol.s_blocks[b].self_adjoint_eigenvalues(Side::Lower).unwrap();
            assert!(ev[0] > -1e-9, "seed {seed} block {b}: λmin(S) = {}", ev[0]);
        }
        for k in 0..p.n_nonneg {
            assert!(sol.x_lin[k] >= -1e-12 && sol.s_lin[k] >= -1e-12);
        }
    }
    assert!(optimal >= 54, "only {optimal} of 60 reached the tolerances");
}

/// A workspace reused with a new objective (`IpmWorkspace::set_objective`) solves exactly as
/// a workspace built for the new SDP: the same iterates bit for bit, with and without the
/// row scaling; bad objectives are typed errors.
#[test]
fn a_workspace_with_a_new_objective_solves_as_a_fresh_one() {
    use moment_relax::{IpmSettings, IpmWorkspace};
    for scale in [true, false] {
        let settings = IpmSettings { scale, ..IpmSettings::default() };
        for seed in 0..12 {
            let first = common::random_sdp(seed);
            let mut second = first.clone();
            let mut r = common::rng(100 + seed);
            for (b, &n) in first.blocks.iter().enumerate() {
                second.c_blocks[b] = common::random_sym(&mut r, n);
            }
            second.offset = 0.5;
            let mut ws = IpmWorkspace::new(&first, &settings).unwrap();
            let _ = ws.solve();
            ws.set_objective(&second.c_blocks, &second.c_lin, second.offset).unwrap();
            let reused = ws.solve();
            let fresh = IpmWorkspace::new(&second, &settings).unwrap().solve();
            assert_eq!(reused.status, fresh.status, "seed {seed}");
            assert_eq!(reused.iterations, fresh.iterations, "seed {seed}");
            assert_eq!(reused.y, fresh.y, "seed {seed}");
            assert_eq!(reused.x_blocks, fresh.x_blocks, "seed {seed}");
            assert_eq!(reused.primal_objective.to_bits(), fresh.primal_objective.to_bits());
            assert_eq!(reused.dual_objective.to_bits(), fresh.dual_objective.to_bits());
        }
    }
    let p = common::random_sdp(3);
    let mut ws = IpmWorkspace::new(&p, &IpmSettings::default()).unwrap();
    assert!(ws.set_objective(&p.c_blocks[..0], &p.c_lin, 0.0).is_err());
    assert!(ws.set_objective(&p.c_blocks, &p.c_lin, f64::NAN).is_err());
    let mut wrong = p.c_blocks.clone();
    wrong[0] = SymMatrix::zeros(p.blocks[0] + 1);
    assert!(ws.set_objective(&wrong, &p.c_lin, 0.0).is_err());
}

/// `scale_block` is an exact change of variables: the scaled SDP solves to the same objective,
/// and `unscale_block` maps its X back onto a feasible point of the original with the same
/// multipliers; bad scalings are typed errors.
#[test]
fn a_block_congruence_solves_the_same_sdp() {
    let mut r = common::rng(5);
    let mut compared = 0;
    for seed in 0..20 {
        let p = common::random_sdp(seed);
        let d: Vec<f64> = (0..p.blocks[0]).map(|_| 10f64.powf(r.random_range(-1.0..1.0))).collect();
        let scaled = p.scale_block(0, &d).unwrap();
        let a = NativeIpm::default().solve(&p).unwrap();
        let mut b = NativeIpm::default().solve(&scaled).unwrap();
        if a.status != SdpStatus::Optimal || b.status != SdpStatus::Optimal {
            continue;
        }
        compared += 1;
        let tol = 1e-6 * (1.0 + a.primal_objective.abs());
        assert!((a.primal_objective - b.primal_objective).abs() < tol, "seed {seed}");
        b.unscale_block(0, &d);
        b.evaluate(&p).unwrap();
        assert!((b.primal_objective - a.primal_objective).abs() < tol, "seed {seed}");
        assert!(
            b.residuals.primal < 1e-6 && b.residuals.dual < 1e-6,
            "seed {seed}: {:?}",
            b.residuals
        );
    }
    assert!(compared >= 10, "only {compared} comparable solves");
    let p = common::random_sdp(1);
    let n = p.blocks[0];
    assert!(p.scale_block(0, &vec![1.0; n + 1]).is_err());
    assert!(p.scale_block(p.blocks.len(), &vec![1.0; n]).is_err());
    let mut bad = vec![1.0; n];
    bad[0] = 0.0;
    assert!(p.scale_block(0, &bad).is_err());
}

/// An iteration record round-trips through JSON, and one written before the `centering`
/// field existed still reads (as a predictor–corrector step).
#[test]
fn iteration_records_read_with_and_without_the_centering_flag() {
    use moment_relax::IterationInfo;
    let old = r#"{"pobj":1.0,"dobj":0.5,"pinf":1e-3,"dinf":1e-4,"gap":0.3,"mu":0.1,
        "step_primal":0.9,"step_dual":0.8,"sigma":0.2}"#;
    let info: IterationInfo = serde_json::from_str(old).unwrap();
    assert!(!info.centering);
    assert_eq!(info.sigma, 0.2);
    let p = common::random_sdp(3);
    let mut ws = moment_relax::IpmWorkspace::new(&p, &Default::default()).unwrap();
    ws.solve();
    for h in ws.history() {
        let back: IterationInfo = serde_json::from_str(&serde_json::to_string(h).unwrap()).unwrap();
        assert_eq!(&back, h);
    }
    assert!(!ws.history().is_empty());
}
