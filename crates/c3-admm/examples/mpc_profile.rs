//! A profiling driver for the pivoting-size MPC solve of `benches/benches/mpc.rs`: `ROUNDS`
//! passes over the 10 public linearizations, each solve after `set_lcs` with the next one
//! (as a re-linearizing controller does). Prints the mean nodes per solve, the mean thread
//! CPU time per solve and a digest of every u₀, so two builds can be checked to give the
//! same answers. Small enough to run under `valgrind --tool=callgrind` or `perf record`.
//!
//! `cargo run -p c3-admm --release --example mpc_profile -- [ROUNDS]`
#![allow(clippy::print_stdout)]

use c3_admm::{BlockWeights, C3Costs, C3Options, C3Problem, C3Solver};
use faer::Mat;
use lcs_model::{Lcs, LcsData};

fn diag(v: &[f64]) -> Mat<f64> {
    Mat::from_fn(v.len(), v.len(), |i, j| if i == j { v[i] } else { 0.0 })
}

/// Thread CPU time in seconds (Linux `/proc/thread-self/schedstat`), wall time elsewhere.
fn cpu_seconds(start: std::time::Instant) -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|t| t.parse::<f64>().ok()))
        .map_or_else(|| start.elapsed().as_secs_f64(), |ns| ns * 1e-9)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let rounds: usize = std::env::args().nth(1).map_or(Ok(20), |s| s.parse())?;
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/pivot_lcs_public.json");
    #[derive(serde::Deserialize)]
    struct Point {
        #[serde(flatten)]
        lcs: LcsData,
        x: Vec<f64>,
    }
    let raw: Vec<Point> = serde_json::from_str(&std::fs::read_to_string(path)?)?;
    let points: Vec<(Lcs, Vec<f64>)> = raw
        .into_iter()
        .map(|p| Ok((Lcs::from_data(&p.lcs)?, p.x)))
        .collect::<Result<_, lcs_model::LcsError>>()?;
    let q = diag(&[100.0, 11.0, 100.0, 9.0, 100.0, 11.0, 50.0, 1.0, 50.0, 1.0]);
    let costs = C3Costs::uniform(q.clone(), diag(&[0.01; 4]), q, 10, 1.0)?;
    let target =
        vec![0.0, 0.0, 2f64.sqrt(), 0.0, std::f64::consts::FRAC_PI_4, 0.0, 0.9, 0.0, 0.9, 0.0];
    let problem = C3Problem::new(vec![points[0].0.clone()], costs)?.with_target(vec![target])?;
    let options = C3Options {
        admm_iter: 5,
        rho_scale: 1.1,
        g: BlockWeights::scalars(0.02, 0.02, 0.02, 0.02),
        u: BlockWeights::scalars(1000.0, 1.0, 1.0, 1.0),
        scale_lcs: false,
        ..C3Options::default()
    };
    let mut solver = C3Solver::new(problem, options)?;
    let (mut nodes, mut digest, mut max_u) = (0usize, 0.0f64, 0.0f64);
    let start = std::time::Instant::now();
    let t0 = cpu_seconds(start);
    for r in 0..rounds {
        for (k, (lcs, x)) in points.iter().enumerate() {
            solver.set_lcs(vec![lcs.clone()])?;
            let sol = solver.solve(x)?;
            nodes += sol.total_nodes();
            if r == 0 {
                digest +=
                    sol.u0.iter().enumerate().map(|(i, u)| (k * 4 + i + 1) as f64 * u).sum::<f64>();
                max_u = sol.u0.iter().fold(max_u, |m, u| m.max(u.abs()));
            }
        }
    }
    let solves = (rounds * points.len()) as f64;
    println!(
        "{solves} solves: {:.1} nodes/solve, {:.3} ms CPU/solve; u0 digest {digest:.12e} (max |u0| {max_u:.6})",
        nodes as f64 / solves,
        1e3 * (cpu_seconds(start) - t0) / solves
    );
    Ok(())
}
