//! `C3Options`: every setting of one C3 solve, with the reference defaults.
//!
//! Which reference each default follows (see `../shared/spec/c3-reference-notes.md` §1):
//! "C++" is `DAIRLab/c3` `core/c3_options.h` (2026), "ICRA" is the original Python of
//! `AlpAydinoglu/coptimal` (the one the scenarios of this workspace reproduce).

use serde::{Deserialize, Serialize};

use crate::error::C3Error;
use crate::projection::ProjectionMethod;
use crate::projection::sdp::SdpSettings;
use bnb_miqp::BnbSettings;
use lcs_model::Dims;

/// A diagonal weight for one block: one number for every entry, or one per entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Weight {
    /// The same weight on every entry of the block.
    Scalar(f64),
    /// One weight per entry (length = block size).
    Diagonal(Vec<f64>),
}

impl Weight {
    fn expand(&self, name: &str, len: usize, out: &mut Vec<f64>) -> Result<(), C3Error> {
        match self {
            Weight::Scalar(v) => out.extend(std::iter::repeat_n(*v, len)),
            Weight::Diagonal(v) => {
                if v.len() != len {
                    return Err(C3Error::shape(
                        name,
                        format!("a number or a list of length {len}"),
                        format!("length {}", v.len()),
                    ));
                }
                out.extend_from_slice(v);
            }
        }
        Ok(())
    }
}

/// Diagonal weights per block of the consensus vector `(x, λ, u[, η])`.
///
/// Used for the ADMM penalty `G` (its initial value `G⁰`, multiplied by `rho_scale` after
/// every iteration) and the projection metric `U`. `eta` is used only by the C3+ method,
/// whose consensus vector carries the slack `η = E x + F λ + H u + c`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct BlockWeights {
    /// Weight on the state block `x` (length n_x).
    pub x: Weight,
    /// Weight on the force block `λ` (length n_λ).
    pub lambda: Weight,
    /// Weight on the input block `u` (length n_u).
    pub u: Weight,
    /// Weight on the C3+ slack block `η` (length n_λ); ignored by other methods.
    pub eta: Weight,
}

impl Default for BlockWeights {
    /// Weight 1 on every block.
    fn default() -> Self {
        Self::scalars(1.0, 1.0, 1.0, 1.0)
    }
}

impl BlockWeights {
    /// All four blocks with scalar weights.
    pub fn scalars(x: f64, lambda: f64, u: f64, eta: f64) -> Self {
        Self {
            x: Weight::Scalar(x),
            lambda: Weight::Scalar(lambda),
            u: Weight::Scalar(u),
            eta: Weight::Scalar(eta),
        }
    }

    /// The diagonal over `(x, λ, u)` and, with `with_eta`, `η`. Errors name the block
    /// (`"{name}.lambda"`) on a length mismatch and reject negative or non-finite weights.
    pub fn diagonal(&self, name: &str, dims: Dims, with_eta: bool) -> Result<Vec<f64>, C3Error> {
        let mut out = Vec::with_capacity(dims.n_z() + dims.n_lambda);
        self.x.expand(&format!("{name}.x"), dims.n_x, &mut out)?;
        self.lambda.expand(&format!("{name}.lambda"), dims.n_lambda, &mut out)?;
        self.u.expand(&format!("{name}.u"), dims.n_u, &mut out)?;
        if with_eta {
            self.eta.expand(&format!("{name}.eta"), dims.n_lambda, &mut out)?;
        }
        if let Some((i, &v)) = out.iter().enumerate().find(|(_, v)| !(v.is_finite() && **v >= 0.0))
        {
            return Err(C3Error::Weight {
                name: name.to_string(),
                expected: "positive semidefinite",
                detail: format!("diagonal entry {i} is {v}"),
            });
        }
        Ok(out)
    }
}

/// How δ is initialised at the start of every solve (`delta_option` of the C++ code).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DeltaInit {
    /// δ = 0 (`delta_option = 0`).
    Zero,
    /// δ = 0 except δ_x = x0 at every knot (`delta_option = 1`).
    X0,
}

/// What becomes of δ between solves.
///
/// The current C++ code starts every solve from a fresh δ ([`DeltaInit`]). The ICRA Python
/// pivoting loop (`coptimal`, `Conference (ICRA2022)/pivoting/main.py`) keeps its δ vector
/// from one re-plan to the next: at each re-plan it overwrites only δ_x with the measured
/// state at every knot and resets ω = 0 and G = ρI, so the (λ, u) part of the previous
/// solve's last projection seeds the first QP; its loop zeroes the whole δ every 150 plant
/// steps (see [`crate::C3Solver::reset_delta`]). Its last projection follows the QP whose
/// u₀ it applies, so the carried δ is the projection of that QP's z + w.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DeltaCarry {
    /// Every solve starts from δ of [`DeltaInit`] (C++). The default.
    #[default]
    Reset,
    /// Keep δ's (λ, u[, η]) part from the previous solve's last ADMM projection; δ_x is
    /// set by [`DeltaInit`] (x₀ with `X0`, else the previous δ_x is kept too).
    CarryOver,
    /// As `CarryOver`, but after the final QP one more projection of its z + w is made and
    /// kept for the next solve (one extra projection per solve): the ICRA loop exactly.
    CarryOverFinalProjection,
}

/// How the QP step is solved (without bounds; with bounds the condensed QP is used).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum QpMethod {
    /// Riccati recursion with affine terms, O(N). The default.
    Riccati,
    /// One dense KKT solve over the whole horizon, O(N³): the verification baseline.
    DenseKkt,
}

/// Settings of the nonconvex inner-ADMM projection (`admm`), after the ICRA
/// `Projection_function3.py`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AdmmProjectionSettings {
    /// Inner ADMM iterations (ICRA: 2).
    pub iterations: usize,
    /// Initial inner penalty ρ (ICRA: 0.1).
    pub rho: f64,
    /// Inner penalty growth per iteration (ICRA: 1.2).
    pub rho_scale: f64,
    /// Upper bound on λ and w in the inner QP (ICRA: 1000).
    pub bound: f64,
    /// After the heuristic, fix the mode it suggests (the smaller of λ_i, w_i is set to 0)
    /// and solve that mode's convex QP, so the output is complementary. Off gives the raw
    /// heuristic output, which in general satisfies neither λ ⊥ w nor the signs.
    pub polish: bool,
}

impl Default for AdmmProjectionSettings {
    fn default() -> Self {
        Self { iterations: 2, rho: 0.1, rho_scale: 1.2, bound: 1000.0, polish: true }
    }
}

/// Every setting of a C3 solve. `Default` gives the reference defaults; files may give
/// any subset (`#[serde(default)]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct C3Options {
    /// ADMM iterations per solve, each a QP step, a projection step and a dual update;
    /// one final QP follows. Default 3 (C++).
    pub admm_iter: usize,
    /// Factor ρ_s applied to G after every iteration (scaled dual divided by it). Default
    /// 10 (C++).
    pub rho_scale: f64,
    /// Initial ADMM penalty G⁰ per block. Default 1 on every block (ICRA finger gaiting,
    /// G = I; the C++ code has no default).
    pub g: BlockWeights,
    /// Projection metric U per block. Default 1000 on x, 1 on λ, u and η (ICRA finger
    /// gaiting and pivoting).
    pub u: BlockWeights,
    /// Big-M of the `miqp-bigm` model. Default 1000 (C++ `M`, and the ICRA Python).
    pub big_m: f64,
    /// Warm-start the projections across ADMM iterations and, while the LCS is unchanged,
    /// across solves (and the bounded QP's working set). Default true (C++).
    pub warm_start: bool,
    /// Threads for the per-knot projections (1 = sequential). Default 1: on this
    /// workspace's machines the knots' projections take microseconds, less than a rayon
    /// fork–join; the C++ default of 10 targets Gurobi's millisecond solves.
    pub threads: usize,
    /// δ initialisation. Default [`DeltaInit::X0`] (C++ `delta_option = 1`).
    pub delta_option: DeltaInit,
    /// δ between solves: reset (C++) or carried over (ICRA Python). Default
    /// [`DeltaCarry::Reset`].
    pub delta_carry: DeltaCarry,
    /// Return the final QP's trajectory (true) or δ with re-rolled states (false).
    /// Default true (C++).
    pub end_on_qp_step: bool,
    /// Scale λ by s = ‖A₀‖_F/‖D₀‖_F internally. Default true (C++); the ICRA Python does
    /// not scale, so its scenarios set this to false.
    pub scale_lcs: bool,
    /// Penalise (u − u_prev)ᵀR(u − u_prev) with the previous solve's inputs instead of
    /// uᵀRu. Default false (ICRA Python; the C++ default is true).
    pub penalize_input_change: bool,
    /// When H₀ ≡ 0 (u cannot change λ₀), fix λ₀ to the Lemke solution of
    /// LCP(F₀, E₀x₀ + c₀) in every QP. Default true (C++).
    pub lemke_lambda0: bool,
    /// The projection method. Default `miqp`.
    pub projection: ProjectionMethod,
    /// How the unbounded QP step is solved. Default Riccati.
    pub qp: QpMethod,
    /// Settings of `miqp` / `miqp-bigm` (the `bnb-miqp` settings; their `warm_start` is
    /// and-ed with [`C3Options::warm_start`]). Default: `bnb-miqp`'s, except that the
    /// rounding and LCP incumbent heuristics are off — inside C3 the previous iteration's
    /// mode is already the first incumbent, and on the pivoting MPC (10 linearizations,
    /// N = 10, 5 iterations) the heuristics cost nodes: 482 vs 431 nodes per solve, about
    /// 20 % more time, same solutions.
    pub miqp: BnbSettings,
    /// Settings of `admm`.
    pub admm_projection: AdmmProjectionSettings,
    /// Settings of `sdp-lcp`, `sdp-miqp` and `sdp-tight`: IPM tolerances and iteration
    /// limit, the tightening of `sdp-tight` (per-pair products, RLT, bound products,
    /// partial order-2), rounding and certificate. Default [`SdpSettings::default`].
    pub sdp: SdpSettings,
}

impl Default for C3Options {
    fn default() -> Self {
        Self {
            admm_iter: 3,
            rho_scale: 10.0,
            g: BlockWeights::scalars(1.0, 1.0, 1.0, 1.0),
            u: BlockWeights::scalars(1000.0, 1.0, 1.0, 1.0),
            big_m: 1000.0,
            warm_start: true,
            threads: 1,
            delta_option: DeltaInit::X0,
            delta_carry: DeltaCarry::Reset,
            end_on_qp_step: true,
            scale_lcs: true,
            penalize_input_change: false,
            lemke_lambda0: true,
            projection: ProjectionMethod::Miqp,
            qp: QpMethod::Riccati,
            miqp: BnbSettings {
                rounding_heuristic: false,
                lcp_heuristic: false,
                ..BnbSettings::default()
            },
            admm_projection: AdmmProjectionSettings::default(),
            sdp: SdpSettings::default(),
        }
    }
}

impl C3Options {
    /// Checks every scalar setting's domain (weights are checked against the problem's
    /// dimensions by [`crate::C3Solver::new`]).
    pub fn validate(&self) -> Result<(), C3Error> {
        if !(self.rho_scale.is_finite() && self.rho_scale > 0.0) {
            return Err(C3Error::param(
                "options.rho_scale",
                self.rho_scale,
                "must be finite and positive",
            ));
        }
        if !(self.big_m.is_finite() && self.big_m > 0.0) {
            return Err(C3Error::param("options.big_m", self.big_m, "must be finite and positive"));
        }
        if self.threads == 0 {
            return Err(C3Error::param("options.threads", 0, "must be at least 1"));
        }
        if self.admm_iter > 10_000 {
            return Err(C3Error::param("options.admm_iter", self.admm_iter, "must be ≤ 10000"));
        }
        self.miqp.validate().map_err(|e| C3Error::param("options.miqp", e, "see bnb-miqp"))?;
        let a = &self.admm_projection;
        if a.iterations == 0 {
            return Err(C3Error::param("options.admm_projection.iterations", 0, "must be ≥ 1"));
        }
        for (name, v) in [
            ("options.admm_projection.rho", a.rho),
            ("options.admm_projection.rho_scale", a.rho_scale),
            ("options.admm_projection.bound", a.bound),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(C3Error::param(name, v, "must be finite and positive"));
            }
        }
        self.sdp.validate()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn partial_files_take_defaults() {
        let o: C3Options =
            serde_json::from_str(r#"{"admm_iter": 5, "u": {"x": 10.0, "lambda": [1, 2]}}"#)
                .unwrap();
        assert_eq!(o.admm_iter, 5);
        assert_eq!(o.rho_scale, 10.0);
        assert_eq!(o.u.x, Weight::Scalar(10.0));
        assert_eq!(o.u.u, Weight::Scalar(1.0));
        let dims = Dims { n_x: 1, n_lambda: 2, n_u: 1 };
        assert_eq!(o.u.diagonal("u", dims, false).unwrap(), vec![10.0, 1.0, 2.0, 1.0]);
        let bad = Dims { n_x: 1, n_lambda: 3, n_u: 1 };
        assert!(matches!(o.u.diagonal("u", bad, false), Err(C3Error::Shape { .. })));
        let t: C3Options = toml::from_str("rho_scale = 1.1\nprojection = \"lcp\"\n").unwrap();
        assert_eq!(t.projection, ProjectionMethod::Lcp);
        assert!(t.validate().is_ok());
    }

    #[test]
    fn bad_scalars_are_typed_errors() {
        let o = C3Options { rho_scale: f64::NAN, ..C3Options::default() };
        assert!(matches!(o.validate(), Err(C3Error::Parameter { .. })));
        let o = C3Options { threads: 0, ..C3Options::default() };
        assert!(o.validate().is_err());
    }
}
