//! Projects one public pivoting problem with each SDP relaxation and prints what the
//! certificate says: the rounded (complementary) objective ρ̂, the certified lower bound, η,
//! the rank of the moment matrix, and the report's SVD rounding for comparison.
//!
//! `cargo run --release -p c3-admm --example sdp_project [-- INDEX]`
#![allow(clippy::print_stdout)]

use std::error::Error;

use c3_admm::ProjectionProblem;
use c3_admm::projection::sdp::{SdpProjection, SdpProjectionSettings, SdpRelaxationKind};

fn main() -> Result<(), Box<dyn Error>> {
    let index: usize = std::env::args().nth(1).map_or(Ok(17), |a| a.parse())?;
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/pivot_projections_public.json");
    let values: Vec<serde_json::Value> = serde_json::from_str(&std::fs::read_to_string(path)?)?;
    let value = values.get(index).ok_or("index out of range (60 problems)")?;
    let exact = value["exact_objective"].as_f64().ok_or("exact_objective")?;
    let problem: ProjectionProblem = serde_json::from_value(value.clone())?;
    println!("pivot[{index}]: exact optimum {exact:.6}");
    for kind in [SdpRelaxationKind::Lcp, SdpRelaxationKind::Miqp, SdpRelaxationKind::Tight] {
        let mut proj =
            SdpProjection::new(problem.setup().clone(), kind, SdpProjectionSettings::default())?;
        let r = proj.solve(problem.z());
        println!(
            "{:<9} {:?}: rho^ {:.6}  lower bound {:.6}  eta {:.1e}  rank {:?} (l2/l1 {:.1e})  {:.1} ms",
            kind.name(),
            r.status,
            r.objective,
            r.lower_bound.unwrap_or(f64::NAN),
            r.eta.unwrap_or(f64::NAN),
            r.rank,
            r.eig_ratio.unwrap_or(f64::NAN),
            r.time_s * 1e3,
        );
        if let Some(svd) = &r.svd {
            println!(
                "          SVD rounding: objective {:.6}, eta {:.1e}, but max |lambda_i w_i| = {:.1e}",
                svd.objective, svd.eta, svd.complementarity_violation
            );
        }
    }
    Ok(())
}
