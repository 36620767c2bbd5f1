//! A profiling driver for the pivoting-size MPC solve of `benches/benches/mpc.rs`: `ROUNDS`
//! passes over the 10 public linearizations, each solve after `set_lcs` with the next one
//! (as a re-linearizing controller does). Prints the mean nodes per solve, the mean thread
//! CPU time per solve and a digest of every u₀, so two builds can be checked to give the
//! same answers. Small enough to run under `valgrind --tool=callgrind` or `perf record`.
//!
//! `cargo run -p c3-admm --release --example mpc_profile -- [ROUNDS]`
#![allow(clippy::print_stdout)]

mod common;

/// Thread CPU time in seconds (Linux `/proc/thread-self/schedstat`), wall time elsewhere.
fn cpu_seconds(start: std::time::Instant) -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|t| t.parse::<f64>().ok()))
        .map_or_else(|| start.elapsed().as_secs_f64(), |ns| ns * 1e-9)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let rounds: usize = std::env::args().nth(1).map_or(Ok(20), |s| s.parse())?;
    let points = common::pivot_points()?;
    let mut solver = common::pivot_solver(points[0].0.clone())?;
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
