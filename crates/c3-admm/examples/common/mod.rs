//! What the pivoting examples share: the public linearizations and a C3 solver with the
//! report's §3.3 costs and ADMM settings (N = 10, exact MIQP projection).

use c3_admm::{BlockWeights, C3Costs, C3Options, C3Problem, C3Solver};
use faer::Mat;
use lcs_model::{Lcs, LcsData};

fn diag(v: &[f64]) -> Mat<f64> {
    Mat::from_fn(v.len(), v.len(), |i, j| if i == j { v[i] } else { 0.0 })
}

/// An example's error: any of the data, model or solver errors.
type Error = Box<dyn std::error::Error>;

/// The linearizations of `data/pivot_lcs_public.json`, each with the state it was taken at.
pub(crate) fn pivot_points() -> Result<Vec<(Lcs, Vec<f64>)>, Error> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/pivot_lcs_public.json");
    #[derive(serde::Deserialize)]
    struct Point {
        #[serde(flatten)]
        lcs: LcsData,
        x: Vec<f64>,
    }
    let raw: Vec<Point> = serde_json::from_str(&std::fs::read_to_string(path)?)?;
    Ok(raw
        .into_iter()
        .map(|p| Ok((Lcs::from_data(&p.lcs)?, p.x)))
        .collect::<Result<_, lcs_model::LcsError>>()?)
}

/// A solver on `first` with Q = diag(100, 11, 100, 9, 100, 11, 50, 1, 50, 1), R = 0.01 I,
/// the corner target, G = 0.02 I, U = blkdiag(1000 I, I, I), ρ_s = 1.1, 5 ADMM iterations and
/// no LCS scaling.
pub(crate) fn pivot_solver(first: Lcs) -> Result<C3Solver, Error> {
    let q = diag(&[100.0, 11.0, 100.0, 9.0, 100.0, 11.0, 50.0, 1.0, 50.0, 1.0]);
    let costs = C3Costs::uniform(q.clone(), diag(&[0.01; 4]), q, 10, 1.0)?;
    let target =
        vec![0.0, 0.0, 2f64.sqrt(), 0.0, std::f64::consts::FRAC_PI_4, 0.0, 0.9, 0.0, 0.9, 0.0];
    let problem = C3Problem::new(vec![first], costs)?.with_target(vec![target])?;
    let options = C3Options {
        admm_iter: 5,
        rho_scale: 1.1,
        g: BlockWeights::scalars(0.02, 0.02, 0.02, 0.02),
        u: BlockWeights::scalars(1000.0, 1.0, 1.0, 1.0),
        scale_lcs: false,
        ..C3Options::default()
    };
    Ok(C3Solver::new(problem, options)?)
}
