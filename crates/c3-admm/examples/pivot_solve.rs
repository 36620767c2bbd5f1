//! One C3 solve per public pivoting linearization (`data/pivot_lcs_public.json`) with the
//! §3.3 costs and the exact MIQP projection; prints u₀, the residuals and the timings.
//!
//! `cargo run -p c3-admm --release --example pivot_solve`
#![allow(clippy::print_stdout)]

mod common;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let points = common::pivot_points()?;
    let mut solver = common::pivot_solver(points[0].0.clone())?;
    for (lcs, x) in &points {
        solver.set_lcs(vec![lcs.clone()])?;
        let sol = solver.solve(x)?;
        println!(
            "u0 = {:?}\n  residuals {:?}\n  total {:.3} ms, QP {:.3} ms, nodes {}",
            sol.u0,
            sol.residuals,
            1e3 * sol.timings.total_s,
            1e3 * sol.timings.qp_s.iter().sum::<f64>(),
            sol.total_nodes()
        );
    }
    Ok(())
}
