//! One C3 solve per public pivoting linearization (`data/pivot_lcs_public.json`) with the
//! §3.3 costs and the exact MIQP projection; prints u₀, the residuals and the timings.
//!
//! `cargo run -p c3-admm --release --example pivot_solve`
#![allow(clippy::print_stdout)]

use c3_admm::{BlockWeights, C3Costs, C3Options, C3Problem, C3Solver};
use faer::Mat;
use lcs_model::{Lcs, LcsData};

fn diag(v: &[f64]) -> Mat<f64> {
    Mat::from_fn(v.len(), v.len(), |i, j| if i == j { v[i] } else { 0.0 })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/pivot_lcs_public.json");
    #[derive(serde::Deserialize)]
    struct Point {
        #[serde(flatten)]
        lcs: LcsData,
        x: Vec<f64>,
    }
    let points: Vec<Point> = serde_json::from_str(&std::fs::read_to_string(path)?)?;
    let q = diag(&[100.0, 11.0, 100.0, 9.0, 100.0, 11.0, 50.0, 1.0, 50.0, 1.0]);
    let costs = C3Costs::uniform(q.clone(), diag(&[0.01; 4]), q, 10, 1.0)?;
    let target =
        vec![0.0, 0.0, 2f64.sqrt(), 0.0, std::f64::consts::FRAC_PI_4, 0.0, 0.9, 0.0, 0.9, 0.0];
    let first = Lcs::from_data(&points[0].lcs)?;
    let problem = C3Problem::new(vec![first], costs)?.with_target(vec![target])?;
    let options = C3Options {
        admm_iter: 5,
        rho_scale: 1.1,
        g: BlockWeights::scalars(0.02, 0.02, 0.02, 0.02),
        u: BlockWeights::scalars(1000.0, 1.0, 1.0, 1.0),
        scale_lcs: false,
        ..C3Options::default()
    };
    let mut solver = C3Solver::new(problem, options)?;
    for p in &points {
        solver.set_lcs(vec![Lcs::from_data(&p.lcs)?])?;
        let sol = solver.solve(&p.x)?;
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
