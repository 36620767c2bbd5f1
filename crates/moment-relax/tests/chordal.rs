//! The chordal decomposition solves the same SDP: on random SDPs whose aggregate sparsity
//! pattern is a tree of cliques, the decomposed solve (`ChordalSolver`) matches the whole
//! one in objective, and its recovered X is PSD and satisfies the original constraints.

mod common;

use faer::{Mat, Side};
use moment_relax::{
    Chordal, ChordalOptions, ChordalSolver, NativeIpm, SdpConstraint, SdpProblem, SdpSolver,
    SdpStatus, SymMatrix,
};
use rand::Rng;
use rand::rngs::StdRng;

/// Cliques of a random clique tree over `n` vertices: each new clique shares one or two
/// vertices with an earlier one and adds two to four new ones.
fn random_cliques(r: &mut StdRng) -> (usize, Vec<Vec<usize>>) {
    let mut cliques: Vec<Vec<usize>> = vec![(0..r.random_range(3..6)).collect()];
    let mut n = cliques[0].len();
    for _ in 0..r.random_range(2..5) {
        let host = cliques[r.random_range(0..cliques.len())].clone();
        let mut k: Vec<usize> = host.iter().copied().take(r.random_range(1..3)).collect();
        let add = r.random_range(2..5);
        k.extend(n..n + add);
        n += add;
        cliques.push(k);
    }
    (n, cliques)
}

/// A strictly feasible, bounded SDP whose pattern lies in the cliques: C = Σ_K (PSD on K) + I,
/// constraints supported on one clique each, b from a dense X₀ ≻ 0.
fn sparse_sdp(seed: u64) -> SdpProblem {
    let mut r = common::rng(seed);
    let (n, cliques) = random_cliques(&mut r);
    let mut p = SdpProblem::new(vec![n], 1, 0);
    let mut c = Mat::<f64>::identity(n, n);
    for k in &cliques {
        let g = common::random_pd(&mut r, k.len());
        for (a, &i) in k.iter().enumerate() {
            for (b, &j) in k.iter().enumerate() {
                c[(i, j)] += g[(a, b)];
            }
        }
    }
    p.c_blocks[0] = SymMatrix::from_dense(&c, 0.0);
    p.c_lin[0] = 1.0;
    let x0 = common::random_pd(&mut r, n);
    for t in 0..r.random_range(4..10) {
        let k = &cliques[t % cliques.len()];
        let mut con = SdpConstraint::new(&[n], 0.0, 0.0);
        for _ in 0..r.random_range(1..4) {
            let i = k[r.random_range(0..k.len())];
            let j = k[r.random_range(0..k.len())];
            con.a_blocks[0].add_entry(i, j, r.random_range(-1.0..1.0));
        }
        if r.random_bool(0.4) {
            let mut u = vec![0.0; n];
            let mut v = vec![0.0; n];
            for &i in k {
                u[i] = r.random_range(-1.0..1.0);
                v[i] = r.random_range(-1.0..1.0);
            }
            con.a_blocks[0].add_outer(1.0, u, v);
        }
        if t == 0 {
            con.a_lin.push((0, 1.0));
        }
        let val = con.eval(std::slice::from_ref(&x0), &[0.5]);
        if r.random_bool(0.5) {
            con.lower = val;
            con.upper = val;
        } else {
            con.lower = val - 0.5;
            con.upper = f64::INFINITY;
        }
        p.constraints.push(con);
    }
    p
}

#[test]
fn decomposed_solves_match_the_whole_sdp() {
    // The plain cubic merge rule, so that these small trees split; the default overhead
    // merges most of them back into one block.
    let opts = ChordalOptions { block_overhead: 0.0 };
    let mut split = 0;
    for seed in 0..40 {
        let p = sparse_sdp(seed);
        let whole = NativeIpm::default().solve(&p).unwrap();
        assert_eq!(whole.status, SdpStatus::Optimal, "seed {seed}");
        let ch = Chordal::with_options(&p, &opts).unwrap();
        if let Some(ch) = &ch {
            split += 1;
            assert!(ch.problem().blocks.len() > 1, "seed {seed}");
            assert!(ch.problem().blocks.iter().all(|&b| b < p.blocks[0]), "seed {seed}");
        }
        let dec =
            ChordalSolver { inner: NativeIpm::default(), options: opts.clone() }.solve(&p).unwrap();
        assert_eq!(dec.status, SdpStatus::Optimal, "seed {seed}");
        let tol = 1e-6 * (1.0 + whole.primal_objective.abs());
        assert!(
            (dec.primal_objective - whole.primal_objective).abs() < tol,
            "seed {seed}: {} vs {}",
            dec.primal_objective,
            whole.primal_objective
        );
        assert!((dec.dual_objective - whole.dual_objective).abs() < tol, "seed {seed}");
        // The completed X is PSD and feasible for the original problem; S = C − Aᵀy too.
        let x = &dec.x_blocks[0];
        let scale = 1.0 + (0..x.nrows()).map(|i| x[(i, i)]).fold(0.0, f64::max);
        let ev = x.self_adjoint_eigenvalues(Side::Lower).unwrap();
        assert!(ev[0] > -1e-7 * scale, "seed {seed}: λmin(X) = {}", ev[0]);
        let sv = dec.s_blocks[0].self_adjoint_eigenvalues(Side::Lower).unwrap();
        assert!(sv[0] > -1e-6 * (1.0 + sv.last().unwrap().abs()), "seed {seed}: λmin(S) {}", sv[0]);
        assert!(dec.residuals.primal < 1e-6, "seed {seed}: {:?}", dec.residuals);
        assert!(dec.residuals.dual < 1e-6, "seed {seed}: {:?}", dec.residuals);
        assert_eq!(dec.y.len(), p.constraints.len());
    }
    assert!(split >= 30, "only {split} of 40 random clique trees were decomposed");
}

#[test]
fn dense_patterns_are_not_decomposed_and_foreign_objectives_are_errors() {
    // A dense C leaves nothing to split.
    let p = common::random_sdp(7);
    let mut dense = p.clone();
    for (b, &n) in p.blocks.iter().enumerate() {
        dense.c_blocks[b] = SymMatrix::from_dense(&common::random_pd(&mut common::rng(3), n), 0.0);
    }
    assert!(Chordal::new(&dense).unwrap().is_none());
    // The original objective maps onto the decomposed blocks as built.
    let sp = sparse_sdp(1);
    let opts = ChordalOptions { block_overhead: 0.0 };
    let ch = Chordal::with_options(&sp, &opts).unwrap().expect("splits");
    assert_eq!(ch.objective(&sp.c_blocks).unwrap(), ch.problem().c_blocks);
    assert!(ch.objective(&[]).is_err());
    assert!(Chordal::with_options(&sp, &ChordalOptions { block_overhead: f64::NAN }).is_err());
}

/// An arrow: vertex 0 meets every other, the others only 0 and themselves (the s part of the
/// report's Proposition 2). The leaves are merged into few blocks, and the completion fills
/// X_ij = X_i0 X_0j / X_00 off the pattern.
#[test]
fn an_arrow_splits_and_completes_through_its_hub() {
    let n = 9;
    let mut p = SdpProblem::new(vec![n], 0, 0);
    let mut c = SymMatrix::zeros(n);
    for i in 1..n {
        c.add_entry(i, i, 1.0 + i as f64);
        c.add_entry(0, i, -1.0);
    }
    // A dense 4-clique {0, 1, 2, 3} too.
    for i in 1..4 {
        for j in i + 1..4 {
            c.add_entry(i, j, 0.3);
        }
    }
    p.c_blocks[0] = c;
    let mut one = SdpConstraint::new(&[n], 1.0, 1.0);
    one.a_blocks[0].add_entry(0, 0, 1.0);
    p.constraints.push(one);
    let opts = ChordalOptions { block_overhead: 0.0 };
    let ch = Chordal::with_options(&p, &opts).unwrap().expect("splits");
    assert!(ch.problem().blocks.len() >= 2);
    // An objective entry between two leaves is outside every clique.
    let mut foreign = SymMatrix::zeros(n);
    foreign.add_entry(5, 6, 1.0);
    assert!(ch.objective(&[foreign]).is_err());
    let dec = ChordalSolver { inner: NativeIpm::default(), options: opts }.solve(&p).unwrap();
    let whole = NativeIpm::default().solve(&p).unwrap();
    assert!((dec.primal_objective - whole.primal_objective).abs() < 1e-7);
    let x = &dec.x_blocks[0];
    for i in 4..n {
        for j in 4..n {
            if i != j {
                let expect = x[(i, 0)] * x[(0, j)] / x[(0, 0)];
                assert!((x[(i, j)] - expect).abs() < 1e-9, "X({i}, {j})");
            }
        }
    }
}
