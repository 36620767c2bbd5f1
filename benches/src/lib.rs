//! Shared helpers of the criterion benchmarks.

use bnb_miqp::CcProblem;
use c3_admm::{ProjectionProblem, ProjectionSetup};

/// The public pivoting projections (`data/pivot_projections_public.json`, 60 knots of a
/// recorded pivoting run with their exact optima).
pub const PIVOT_PROJECTIONS: &str =
    concat!(env!("CARGO_MANIFEST_DIR"), "/../data/pivot_projections_public.json");

/// The projection problems of a `formats.md` projection file (a JSON array), each validated
/// by `c3-admm`'s [`ProjectionProblem`] (shapes, finiteness, U positive definite). The error
/// names the file and, for an invalid problem, its index.
pub fn load_projections(path: &str) -> Result<Vec<ProjectionProblem>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let items: Vec<serde_json::Value> =
        serde_json::from_str(&text).map_err(|e| format!("{path}: {e}"))?;
    items
        .into_iter()
        .enumerate()
        .map(|(k, v)| serde_json::from_value(v).map_err(|e| format!("{path}[{k}]: {e}")))
        .collect()
}

/// The exact-projection form of a knot for `bnb-miqp`: v = δ = (x, λ, u), rows λ ≥ 0 and
/// E x + F λ + H u + c ≥ 0, pairs (i, n_λ + i), weight the (x, λ, u) block of U.
pub fn cc_problem(setup: &ProjectionSetup) -> CcProblem {
    setup.cc_problem()
}

#[cfg(test)]
mod tests {
    use super::*;
    use bnb_miqp::{BnbSettings, CcSolver};

    // The loader and the CC form together must reproduce the file's recorded exact optima,
    // so a bench never times a different problem than the data describes.
    #[test]
    fn public_projections_reach_their_recorded_optima() {
        let problems = load_projections(PIVOT_PROJECTIONS).unwrap();
        let text = std::fs::read_to_string(PIVOT_PROJECTIONS).unwrap();
        let raw: Vec<serde_json::Value> = serde_json::from_str(&text).unwrap();
        assert_eq!(problems.len(), raw.len());
        for (p, r) in problems.iter().zip(&raw).step_by(7) {
            let exact = r["exact_objective"].as_f64().unwrap();
            let mut s = CcSolver::new(&cc_problem(p.setup()), BnbSettings::default()).unwrap();
            let sol = s.solve(p.z()).unwrap();
            assert!((sol.objective - exact).abs() <= 1e-6 * (1.0 + exact.abs()), "{exact}");
        }
    }

    #[test]
    fn a_missing_file_is_an_error_naming_it() {
        let e = load_projections("/nonexistent/projections.json").unwrap_err();
        assert!(e.starts_with("/nonexistent/projections.json: "), "{e}");
    }
}
