//! Scenario configuration: the model's physical parameters, the MPC costs, the ADMM settings,
//! the closed-loop run and the success criterion, with the reference defaults of each
//! scenario. Any subset can be overridden from a TOML or JSON file.
//!
//! Overrides are merged key by key over the scenario's own defaults (so `[mpc] horizon = 5`
//! keeps the pivoting costs), then the result is deserialized with unknown keys rejected: a
//! typo is an error naming the key, never silently ignored.

use c3_admm::DeltaCarry;
use serde::{Deserialize, Serialize};

use crate::cartpole::{self, CartpoleParams, CartpoleReference};
use crate::error::{ScenarioError, check_nonneg, check_param};
use crate::finger_gaiting::{self, FingerGaitingParams};
use crate::pivoting::{self, PivotingParams};

/// The three example systems.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ScenarioKind {
    /// Cartpole between soft walls (constant LCS).
    Cartpole,
    /// Pivoting a box with two fingers (state-dependent LCS).
    Pivoting,
    /// Finger gaiting with four fingers (constant LCS).
    FingerGaiting,
}

impl ScenarioKind {
    /// All scenarios, in the order of the documentation.
    pub const ALL: [Self; 3] = [Self::Pivoting, Self::FingerGaiting, Self::Cartpole];

    /// The name used on the command line and in files (`pivoting`, `finger-gaiting`,
    /// `cartpole`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Cartpole => "cartpole",
            Self::Pivoting => "pivoting",
            Self::FingerGaiting => "finger-gaiting",
        }
    }

    /// Parses a command-line name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The state names (CSV headers and plot labels).
    pub fn state_names(self) -> &'static [&'static str] {
        match self {
            Self::Cartpole => &["x", "theta", "xdot", "thetadot"],
            Self::Pivoting => {
                &["x", "xdot", "y", "ydot", "theta", "thetadot", "p1", "p1dot", "p2", "p2dot"]
            }
            Self::FingerGaiting => &["x_o", "xdot_o", "p1", "p1dot", "p2", "p2dot"],
        }
    }

    /// The input names.
    pub fn input_names(self) -> &'static [&'static str] {
        match self {
            Self::Cartpole => &["f"],
            Self::Pivoting | Self::FingerGaiting => &["a1", "a2", "n1", "n2"],
        }
    }

    /// The contact-force names.
    pub fn force_names(self) -> &'static [&'static str] {
        match self {
            Self::Cartpole => &["lambda_right", "lambda_left"],
            Self::Pivoting => &["g1", "t1p", "t1m", "g2", "t2p", "t2m", "gg", "tgp", "tgm", "ng"],
            Self::FingerGaiting => &["g1", "t1p", "t1m", "g2", "t2p", "t2m"],
        }
    }

    /// The states drawn in the plot (positions, not velocities).
    pub fn plotted_states(self) -> &'static [usize] {
        match self {
            Self::Cartpole => &[0, 1, 2, 3],
            Self::Pivoting => &[0, 2, 4, 6, 8],
            Self::FingerGaiting => &[0, 2, 4],
        }
    }
}

impl std::fmt::Display for ScenarioKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The physical parameters, one variant per scenario.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub enum ModelParams {
    /// Cartpole parameters.
    Cartpole(CartpoleParams),
    /// Pivoting parameters.
    Pivoting(PivotingParams),
    /// Finger-gaiting parameters.
    FingerGaiting(FingerGaitingParams),
}

/// The terminal cost `Q_N`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TerminalCost {
    /// `Q_N = Q` (pivoting, finger gaiting).
    Stage,
    /// `Q_N` solves the DARE of the MPC model's `(A, B, Q, R)` (cartpole).
    Dare,
    /// An explicit diagonal.
    Diag(Vec<f64>),
}

/// Which constrained variable a [`Bound`] applies to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoundTarget {
    /// A state entry, constrained at knots `1 … N−1` (as the reference).
    State,
    /// An input entry, constrained at knots `0 … N−1`.
    Input,
}

/// A box constraint `lower ≤ v[index] ≤ upper` in the MPC problem.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bound {
    /// State or input.
    pub target: BoundTarget,
    /// The entry's index.
    pub index: usize,
    /// Lower bound.
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
}

/// The MPC problem solved at each re-plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MpcSettings {
    /// Horizon `N`.
    pub horizon: usize,
    /// The MPC model's time step `Δ`.
    pub dt: f64,
    /// Diagonal of the stage cost `Q` on `x_1 … x_{N−1}`.
    pub q: Vec<f64>,
    /// Diagonal of the input cost `R` on `u_0 … u_{N−1}`.
    pub r: Vec<f64>,
    /// The terminal cost on `x_N`.
    pub terminal: TerminalCost,
    /// The target state `x^d` (same at every knot).
    pub goal: Vec<f64>,
    /// If set, `Q` (and a `Stage` terminal cost) switches to this diagonal once the run time
    /// reaches [`MpcSettings::q_switch_time_s`]. The finger-gaiting Python reference raises the
    /// object-height weight from 1000 to 15000 at 3 s.
    pub q_late: Option<Vec<f64>>,
    /// When [`MpcSettings::q_late`] takes over (seconds of run time).
    pub q_switch_time_s: f64,
    /// Box constraints of the QP step.
    pub bounds: Vec<Bound>,
}

impl Default for MpcSettings {
    fn default() -> Self {
        ScenarioConfig::default_for(ScenarioKind::Pivoting).mpc
    }
}

/// The input applied after an MPC solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InputSource {
    /// `u_0` of the QP of the last ADMM iteration, as the ICRA Python reference does
    /// (no QP after the last projection).
    #[default]
    LastQp,
    /// `u_0` of a final QP solved after the last dual update, as the C++ `c3` does.
    FinalQp,
}

/// The C3 (ADMM) settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AdmmSettings {
    /// ADMM iterations per MPC solve.
    pub admm_iter: usize,
    /// Initial ADMM weight `G = ρ·I` on `(x, λ, u)`.
    pub rho: f64,
    /// If set, the initial weight of the `u` block of `G` (the cartpole reference sets it to 0).
    pub rho_u: Option<f64>,
    /// `ρ_s`: `G ← ρ_s·G` and `w ← w/ρ_s` after each iteration.
    pub rho_scale: f64,
    /// Projection weight `U` on the `x` block.
    pub u_x: f64,
    /// Projection weight `U` on the `λ` block.
    pub u_lambda: f64,
    /// Projection weight `U` on the `u` block.
    pub u_u: f64,
    /// Big-M of the MIQP projection.
    pub big_m: f64,
    /// Which QP's `u_0` is applied.
    pub input_source: InputSource,
    /// The weights `G⁰` and `U` used instead of the ones above when the method is C3+.
    pub c3plus: C3PlusWeights,
    /// δ between MPC solves: reset (C++) or carried over (the ICRA pivoting loop).
    pub delta_carry: DeltaCarry,
    /// Warm-start the projections across ADMM iterations and solves (speed only).
    pub warm_start: bool,
    /// Scale λ internally by ‖A‖_F/‖D‖_F (the C++ `scale_lcs`); the ICRA Python does not.
    pub scale_lcs: bool,
}

/// The ADMM weights of C3+ (`c3plus`), which replace `rho`, `rho_u` and `u_*` for it.
///
/// C3+ (`DAIRLab/c3` `core/c3_plus.cc`, `c3-reference-notes.md` §5) puts the augmented
/// cost only on the λ and η blocks (its examples: g_x = g_u = 0, g_λ = g_η = 1, U_λ = 1,
/// U_η = 1e4): x and u are free in its projection, so penalising them would only pull the
/// QP towards its own previous iterate. Each scenario keeps the reference's zeros and its
/// 1 : 1e4 ratio of U_λ to U_η (except finger gaiting, U_η = 1), and scales g_λ = g_η by
/// the scenario's own ρ (see `ScenarioConfig::default_for`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct C3PlusWeights {
    /// `G⁰` on x (reference 0).
    pub g_x: f64,
    /// `G⁰` on λ (reference 1).
    pub g_lambda: f64,
    /// `G⁰` on u (reference 0).
    pub g_u: f64,
    /// `G⁰` on η (reference 1).
    pub g_eta: f64,
    /// `U` on x (unused by the C3+ projection, which keeps x; must be ≥ 0).
    pub u_x: f64,
    /// `U` on λ (reference 1).
    pub u_lambda: f64,
    /// `U` on u (unused by the C3+ projection, which keeps u; must be ≥ 0).
    pub u_u: f64,
    /// `U` on η (reference 1e4).
    pub u_eta: f64,
}

impl Default for C3PlusWeights {
    /// The reference example's weights.
    fn default() -> Self {
        Self::scaled(1.0)
    }
}

impl C3PlusWeights {
    /// The reference weights with g_λ = g_η = `g`.
    pub fn scaled(g: f64) -> Self {
        Self {
            g_x: 0.0,
            g_lambda: g,
            g_u: 0.0,
            g_eta: g,
            u_x: 1.0,
            u_lambda: 1.0,
            u_u: 1.0,
            u_eta: 1e4,
        }
    }
}

impl Default for AdmmSettings {
    fn default() -> Self {
        ScenarioConfig::default_for(ScenarioKind::Pivoting).admm
    }
}

/// A clip `lower ≤ u[index] ≤ upper` applied to the input before it reaches the plant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputClip {
    /// The input entry.
    pub index: usize,
    /// Lower limit (`-inf` for none; TOML and JSON cannot write infinity, so use a large
    /// number).
    pub lower: f64,
    /// Upper limit.
    pub upper: f64,
}

/// What the run does when an MPC solve fails (the failure is always recorded).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Fallback {
    /// Keep applying the previous input (zero before the first success).
    #[default]
    HoldPrevious,
    /// Apply `u = 0`, as the `c3` C++ code does when its QP fails.
    Zero,
}

/// The closed-loop run: plant, re-planning, noise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunSettings {
    /// Plant steps to simulate.
    pub steps: usize,
    /// The plant's time step.
    pub plant_dt: f64,
    /// Re-plan every this many plant steps (the input is held in between).
    pub replan_every: usize,
    /// Process noise: every state gets `σ·dt·𝒩(0, 1)` at every plant step.
    pub noise_sigma: f64,
    /// RNG seed of the noise.
    pub seed: u64,
    /// The plant solves its contact LCP with `F + ε I` (the pivoting reference uses 1e-12).
    pub plant_f_regularization: f64,
    /// Offsets added to entries of the plant's LCP vector `q = E x + H u + c` before Lemke, as
    /// `(row, value)`; the finger-gaiting reference adds 1e-4 to the rows of γ1 and γ2.
    pub plant_q_offset: Vec<(usize, f64)>,
    /// Input clipping before the plant (pivoting: finger normal forces ≥ 0).
    pub input_clip: Vec<InputClip>,
    /// What to do when an MPC solve fails.
    pub fallback: Fallback,
    /// Zero the controller's carried δ every this many plant steps (0 = never); the ICRA
    /// pivoting loop does it every 150 steps (with `admm.delta_carry` a carry-over policy).
    pub delta_reset_every: usize,
    /// Stop the run at the first plant state with some |x_i| above this (or not finite):
    /// the run has diverged and cannot meet any success criterion, and what follows only
    /// costs time (projections of blown-up data are the slowest). The evaluation then fails
    /// with the check "state within ±stop_above". `None` (the default) simulates every step.
    pub stop_above: Option<f64>,
}

impl Default for RunSettings {
    fn default() -> Self {
        ScenarioConfig::default_for(ScenarioKind::Pivoting).run
    }
}

/// The success criterion of a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub enum SuccessCriterion {
    /// Pivoting: over the last `window_s` seconds, the mean of |θ − θ^d| is ≤ `angle_tol`, the
    /// mean of |p_i − p_i^d| is ≤ `finger_tol` for both fingers, and |y − y^d| ≤ `height_band`
    /// throughout (the object neither dropped nor thrown).
    Pivoting {
        /// The averaging window at the end of the run (s).
        window_s: f64,
        /// Tolerance on the mean angle error (rad).
        angle_tol: f64,
        /// Tolerance on each finger's mean position error.
        finger_tol: f64,
        /// Band on |y − y^d| over the window.
        height_band: f64,
    },
    /// Finger gaiting: |x_o − x_o^d| ≤ `height_tol` at the end of the run, and every planned
    /// finger position within its bounds (to `limit_tol`).
    FingerGaiting {
        /// Tolerance on the final object height.
        height_tol: f64,
        /// Slack allowed on the finger bounds of the plans (solver tolerance).
        limit_tol: f64,
    },
    /// Cartpole: every |x_i − x_i^d| ≤ `tol` at every sample from `after_s` seconds on.
    Cartpole {
        /// Start of the checked interval (s).
        after_s: f64,
        /// Tolerance on every state.
        tol: f64,
    },
}

/// A complete scenario: model, MPC, ADMM, run and success criterion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioConfig {
    /// Which system.
    pub scenario: ScenarioKind,
    /// Physical parameters (must match `scenario`).
    pub model: ModelParams,
    /// The initial state.
    pub x0: Vec<f64>,
    /// The MPC problem.
    pub mpc: MpcSettings,
    /// The C3 settings.
    pub admm: AdmmSettings,
    /// The closed-loop run.
    pub run: RunSettings,
    /// The success criterion.
    pub success: SuccessCriterion,
}

fn diag_from(v: &[f64]) -> Vec<f64> {
    v.to_vec()
}

impl ScenarioConfig {
    /// The reference configuration of a scenario (`c3-reference-notes.md` §3).
    pub fn default_for(kind: ScenarioKind) -> Self {
        match kind {
            ScenarioKind::Pivoting => Self::pivoting(),
            ScenarioKind::FingerGaiting => Self::finger_gaiting(),
            ScenarioKind::Cartpole => Self::cartpole(CartpoleReference::Python),
        }
    }

    fn pivoting() -> Self {
        let p = PivotingParams::default();
        let big = 1e20;
        Self {
            scenario: ScenarioKind::Pivoting,
            model: ModelParams::Pivoting(p),
            x0: vec![0.0, 0.0, 1.36, 0.0, 0.2, 0.0, -0.3, 0.0, -0.7, 0.0],
            mpc: MpcSettings {
                horizon: 10,
                dt: pivoting::MPC_DT,
                q: diag_from(&[100.0, 11.0, 100.0, 9.0, 100.0, 11.0, 50.0, 1.0, 50.0, 1.0]),
                r: vec![0.01; 4],
                terminal: TerminalCost::Stage,
                goal: vec![
                    0.0,
                    0.0,
                    p.corner_radius(),
                    0.0,
                    std::f64::consts::FRAC_PI_4,
                    0.0,
                    0.9,
                    0.0,
                    0.9,
                    0.0,
                ],
                q_late: None,
                q_switch_time_s: 0.0,
                bounds: Vec::new(),
            },
            admm: AdmmSettings {
                admm_iter: 5,
                rho: 0.02,
                rho_u: None,
                rho_scale: 1.1,
                u_x: 1000.0,
                u_lambda: 1.0,
                u_u: 1.0,
                big_m: 1000.0,
                input_source: InputSource::LastQp,
                c3plus: C3PlusWeights::scaled(0.02),
                // The ICRA loop keeps δ between re-plans (`main.py`: δ_x ← x, ω ← 0,
                // G ← ρI at a re-plan; δ ← 0 every 150 steps).
                delta_carry: DeltaCarry::CarryOverFinalProjection,
                warm_start: true,
                scale_lcs: false,
            },
            run: RunSettings {
                steps: 7000,
                plant_dt: pivoting::PLANT_DT,
                replan_every: 70,
                noise_sigma: 0.1,
                seed: 0,
                plant_f_regularization: 1e-12,
                plant_q_offset: Vec::new(),
                input_clip: vec![
                    InputClip { index: 2, lower: 0.0, upper: big },
                    InputClip { index: 3, lower: 0.0, upper: big },
                ],
                fallback: Fallback::HoldPrevious,
                delta_reset_every: 150,
                stop_above: None,
            },
            success: SuccessCriterion::Pivoting {
                window_s: 1.0,
                angle_tol: 0.05,
                finger_tol: 0.05,
                height_band: 0.5,
            },
        }
    }

    fn finger_gaiting() -> Self {
        let q_early = vec![1000.0, 10.0, 10.0, 10.0, 10.0, 10.0];
        let mut q_late = q_early.clone();
        q_late[0] = 15000.0;
        let bound = |target, index, lower, upper| Bound { target, index, lower, upper };
        Self {
            scenario: ScenarioKind::FingerGaiting,
            model: ModelParams::FingerGaiting(FingerGaitingParams::default()),
            x0: vec![-8.0, 0.0, 3.0, 0.0, 4.0, 0.0],
            mpc: MpcSettings {
                horizon: 10,
                dt: finger_gaiting::MPC_DT,
                q: q_early,
                r: vec![1.0; 4],
                terminal: TerminalCost::Stage,
                goal: vec![0.0; 6],
                q_late: Some(q_late),
                q_switch_time_s: 3.0,
                bounds: vec![
                    bound(BoundTarget::Input, 2, 0.0, 1e4),
                    bound(BoundTarget::Input, 3, 0.0, 1e4),
                    bound(BoundTarget::State, 2, 1.0, 3.0),
                    bound(BoundTarget::State, 4, 3.0, 5.0),
                ],
            },
            admm: AdmmSettings {
                admm_iter: 10,
                rho: 1.0,
                rho_u: None,
                rho_scale: 1.2,
                u_x: 1000.0,
                u_lambda: 1.0,
                u_u: 1.0,
                big_m: 1000.0,
                input_source: InputSource::LastQp,
                // U_η = 1, not the reference's 1e4: with 1e4 (or 10, at g = 1) every
                // projection keeps η and zeroes λ, the grippers let go and the object falls
                // (final x_o = −185); U_η = 1 lifts it (docs/scenarios.md).
                c3plus: C3PlusWeights { u_eta: 1.0, ..C3PlusWeights::scaled(1.0) },
                delta_carry: DeltaCarry::Reset,
                warm_start: true,
                scale_lcs: false,
            },
            run: RunSettings {
                steps: 6000,
                plant_dt: finger_gaiting::PLANT_DT,
                replan_every: 100,
                noise_sigma: 0.0,
                seed: 0,
                plant_f_regularization: 0.0,
                plant_q_offset: vec![(0, 1e-4), (3, 1e-4)],
                input_clip: Vec::new(),
                fallback: Fallback::HoldPrevious,
                delta_reset_every: 0,
                stop_above: None,
            },
            success: SuccessCriterion::FingerGaiting { height_tol: 0.5, limit_tol: 1e-3 },
        }
    }

    /// The cartpole configuration of one of the two public references (`k_s` and `x0`
    /// differ; everything else is shared).
    pub fn cartpole(reference: CartpoleReference) -> Self {
        Self {
            scenario: ScenarioKind::Cartpole,
            model: ModelParams::Cartpole(CartpoleParams::for_reference(reference)),
            x0: reference.initial_state(),
            mpc: MpcSettings {
                horizon: 10,
                dt: cartpole::DT,
                q: vec![10.0, 3.0, 1.0, 1.0],
                r: vec![1.0],
                terminal: TerminalCost::Dare,
                goal: vec![0.0; 4],
                q_late: None,
                q_switch_time_s: 0.0,
                bounds: Vec::new(),
            },
            admm: AdmmSettings {
                admm_iter: 10,
                rho: 0.1,
                rho_u: Some(0.0),
                rho_scale: 2.0,
                u_x: 1000.0,
                u_lambda: 1.0,
                // The reference has 0 here. With H = 0 the input does not enter the
                // complementarity rows, so every projection returns δ_u = t_u for any
                // U_u > 0; 1 gives the same δ and keeps U definite, as MIQP needs.
                u_u: 1.0,
                big_m: 1000.0,
                input_source: InputSource::LastQp,
                c3plus: C3PlusWeights::scaled(0.1),
                delta_carry: DeltaCarry::Reset,
                warm_start: true,
                scale_lcs: false,
            },
            run: RunSettings {
                steps: 800,
                plant_dt: cartpole::DT,
                replan_every: 1,
                noise_sigma: 0.0,
                seed: 0,
                plant_f_regularization: 0.0,
                plant_q_offset: Vec::new(),
                input_clip: Vec::new(),
                fallback: Fallback::HoldPrevious,
                delta_reset_every: 0,
                stop_above: None,
            },
            success: SuccessCriterion::Cartpole { after_s: 5.0, tol: 0.05 },
        }
    }

    /// The scenario's defaults with `overrides` (a JSON value, e.g. parsed from a file)
    /// merged over them key by key. Nested tables merge; arrays and scalars replace.
    pub fn with_overrides(
        kind: ScenarioKind,
        overrides: &serde_json::Value,
        origin: &str,
    ) -> Result<Self, ScenarioError> {
        let config_err =
            |message: String| ScenarioError::Config { path: origin.to_string(), message };
        let mut base = serde_json::to_value(Self::default_for(kind))
            .map_err(|e| config_err(format!("cannot serialize the defaults: {e}")))?;
        if let Some(name) = overrides.get("scenario").and_then(|v| v.as_str())
            && name != kind.name()
        {
            return Err(config_err(format!(
                "scenario: the file is for `{name}`, the run is for `{kind}`"
            )));
        }
        merge(&mut base, overrides);
        let cfg: Self = serde_json::from_value(base).map_err(|e| config_err(e.to_string()))?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Parses overrides from TOML or JSON text (JSON if it starts with `{`).
    pub fn from_str_with_defaults(
        kind: ScenarioKind,
        text: &str,
        origin: &str,
    ) -> Result<Self, ScenarioError> {
        let value: serde_json::Value = if text.trim_start().starts_with('{') {
            serde_json::from_str(text).map_err(|e| ScenarioError::Config {
                path: origin.to_string(),
                message: e.to_string(),
            })?
        } else {
            toml::from_str(text).map_err(|e| ScenarioError::Config {
                path: origin.to_string(),
                message: e.to_string(),
            })?
        };
        Self::with_overrides(kind, &value, origin)
    }

    /// The dimensions `(n_x, n_λ, n_u)` of the scenario's model.
    pub fn dims(&self) -> lcs_model::Dims {
        let (n_x, n_lambda, n_u) = match self.scenario {
            ScenarioKind::Cartpole => (cartpole::N_X, cartpole::N_LAMBDA, cartpole::N_U),
            ScenarioKind::Pivoting => (pivoting::N_X, pivoting::N_LAMBDA, pivoting::N_U),
            ScenarioKind::FingerGaiting => {
                (finger_gaiting::N_X, finger_gaiting::N_LAMBDA, finger_gaiting::N_U)
            }
        };
        lcs_model::Dims { n_x, n_lambda, n_u }
    }

    /// Checks every field against the scenario's dimensions and domains.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let dims = self.dims();
        let shape =
            |name: &'static str, v: &[f64], len: usize| crate::error::check_len(name, v, len);
        match (&self.model, self.scenario) {
            (ModelParams::Cartpole(p), ScenarioKind::Cartpole) => p.validate()?,
            (ModelParams::Pivoting(p), ScenarioKind::Pivoting) => p.validate()?,
            (ModelParams::FingerGaiting(p), ScenarioKind::FingerGaiting) => p.validate()?,
            _ => {
                return Err(ScenarioError::Config {
                    path: "model".into(),
                    message: format!("the model parameters are not those of `{}`", self.scenario),
                });
            }
        }
        shape("x0", &self.x0, dims.n_x)?;
        let m = &self.mpc;
        if m.horizon == 0 {
            return Err(ScenarioError::Parameter {
                name: "mpc.horizon",
                value: 0.0,
                why: "the horizon must be ≥ 1",
            });
        }
        check_param("mpc.dt", m.dt, true)?;
        shape("mpc.q", &m.q, dims.n_x)?;
        shape("mpc.r", &m.r, dims.n_u)?;
        shape("mpc.goal", &m.goal, dims.n_x)?;
        for &v in &m.q {
            check_nonneg("mpc.q", v)?;
        }
        for &v in &m.r {
            check_nonneg("mpc.r", v)?;
        }
        if let TerminalCost::Diag(d) = &m.terminal {
            shape("mpc.terminal.diag", d, dims.n_x)?;
            for &v in d {
                check_nonneg("mpc.terminal.diag", v)?;
            }
        }
        if let Some(q) = &m.q_late {
            shape("mpc.q_late", q, dims.n_x)?;
            for &v in q {
                check_nonneg("mpc.q_late", v)?;
            }
        }
        check_nonneg("mpc.q_switch_time_s", m.q_switch_time_s)?;
        for b in &m.bounds {
            let len = match b.target {
                BoundTarget::State => dims.n_x,
                BoundTarget::Input => dims.n_u,
            };
            if b.index >= len {
                return Err(ScenarioError::Shape {
                    name: "mpc.bounds.index",
                    expected: format!("< {len}"),
                    found: b.index.to_string(),
                });
            }
            if b.lower.partial_cmp(&b.upper).is_none_or(|o| o.is_gt()) {
                return Err(ScenarioError::Parameter {
                    name: "mpc.bounds.lower",
                    value: b.lower,
                    why: "lower must be ≤ upper",
                });
            }
        }
        let a = &self.admm;
        if a.admm_iter == 0 {
            return Err(ScenarioError::Parameter {
                name: "admm.admm_iter",
                value: 0.0,
                why: "at least one ADMM iteration is needed",
            });
        }
        check_param("admm.rho", a.rho, true)?;
        if let Some(r) = a.rho_u {
            check_nonneg("admm.rho_u", r)?;
        }
        check_param("admm.rho_scale", a.rho_scale, true)?;
        check_param("admm.u_x", a.u_x, false)?;
        let c = &a.c3plus;
        for (name, v) in [
            ("admm.u_x", a.u_x),
            ("admm.u_lambda", a.u_lambda),
            ("admm.u_u", a.u_u),
            ("admm.c3plus.g_x", c.g_x),
            ("admm.c3plus.g_lambda", c.g_lambda),
            ("admm.c3plus.g_u", c.g_u),
            ("admm.c3plus.g_eta", c.g_eta),
            ("admm.c3plus.u_x", c.u_x),
            ("admm.c3plus.u_lambda", c.u_lambda),
            ("admm.c3plus.u_u", c.u_u),
            ("admm.c3plus.u_eta", c.u_eta),
        ] {
            check_nonneg(name, v)?;
        }
        check_param("admm.big_m", a.big_m, true)?;
        let r = &self.run;
        check_param("run.plant_dt", r.plant_dt, true)?;
        if r.replan_every == 0 {
            return Err(ScenarioError::Parameter {
                name: "run.replan_every",
                value: 0.0,
                why: "re-plan at least every plant step (≥ 1)",
            });
        }
        check_nonneg("run.noise_sigma", r.noise_sigma)?;
        if let Some(v) = r.stop_above {
            check_param("run.stop_above", v, true)?;
        }
        check_nonneg("run.plant_f_regularization", r.plant_f_regularization)?;
        for &(row, v) in &r.plant_q_offset {
            if row >= dims.n_lambda {
                return Err(ScenarioError::Shape {
                    name: "run.plant_q_offset",
                    expected: format!("row < {}", dims.n_lambda),
                    found: row.to_string(),
                });
            }
            check_param("run.plant_q_offset", v, false)?;
        }
        for c in &r.input_clip {
            if c.index >= dims.n_u {
                return Err(ScenarioError::Shape {
                    name: "run.input_clip.index",
                    expected: format!("< {}", dims.n_u),
                    found: c.index.to_string(),
                });
            }
            if c.lower.partial_cmp(&c.upper).is_none_or(|o| o.is_gt()) {
                return Err(ScenarioError::Parameter {
                    name: "run.input_clip.lower",
                    value: c.lower,
                    why: "lower must be ≤ upper",
                });
            }
        }
        match (self.success, self.scenario) {
            (
                SuccessCriterion::Pivoting { window_s, angle_tol, finger_tol, height_band },
                ScenarioKind::Pivoting,
            ) => {
                check_param("success.window_s", window_s, true)?;
                check_nonneg("success.angle_tol", angle_tol)?;
                check_nonneg("success.finger_tol", finger_tol)?;
                check_nonneg("success.height_band", height_band)?;
            }
            (
                SuccessCriterion::FingerGaiting { height_tol, limit_tol },
                ScenarioKind::FingerGaiting,
            ) => {
                check_nonneg("success.height_tol", height_tol)?;
                check_nonneg("success.limit_tol", limit_tol)?;
            }
            (SuccessCriterion::Cartpole { after_s, tol }, ScenarioKind::Cartpole) => {
                check_nonneg("success.after_s", after_s)?;
                check_nonneg("success.tol", tol)?;
            }
            _ => {
                return Err(ScenarioError::Config {
                    path: "success".into(),
                    message: format!("the success criterion is not that of `{}`", self.scenario),
                });
            }
        }
        Ok(())
    }
}

/// Merges `over` into `base`: objects merge key by key, everything else replaces.
fn merge(base: &mut serde_json::Value, over: &serde_json::Value) {
    match (base, over) {
        (serde_json::Value::Object(b), serde_json::Value::Object(o)) => {
            for (k, v) in o {
                match b.get_mut(k) {
                    Some(slot) => merge(slot, v),
                    None => {
                        b.insert(k.clone(), v.clone());
                    }
                }
            }
        }
        (slot, v) => *slot = v.clone(),
    }
}
