//! Scenario files: everything a run needs, as data (JSON). SI units,
//! radians. Missing model parameters take the thesis's values.

use cranetwin_control::baseline::PidGains;
use cranetwin_dynamics::signal::Signal;
use cranetwin_dynamics::spec::ModelSpec;
use cranetwin_dynamics::vessel::RegularWaves;
use serde::{Deserialize, Serialize};

/// A run of one crane under one controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Where the thesis reports this case (section, figures).
    #[serde(default)]
    pub thesis: Option<String>,
    /// The plant.
    pub model: ModelSpec,
    pub initial: InitialState,
    pub duration_s: f64,
    /// RK4 step, s.
    #[serde(default = "default_step")]
    pub step_s: f64,
    #[serde(default)]
    pub sea: SeaSpec,
    /// Horizontal wind velocity `[x, y]` in the ground frame, m/s.
    #[serde(default)]
    pub wind_velocity_m_s: Option<[Signal; 2]>,
    /// Or a mean wind with gusts from a gust spectrum (docs/sea.md),
    /// realised into the same two signals. Not together with
    /// `wind_velocity_m_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wind: Option<cranetwin_sea::WindSpec>,
    /// Generalised disturbance per coordinate (`M q̈ + h + d = τ`).
    #[serde(default)]
    pub disturbance: Option<Vec<Signal>>,
    /// Payload mass changes during the run.
    #[serde(default)]
    pub payload_changes: Vec<PayloadChange>,
    /// One reference per coordinate, in the model's order.
    pub reference: Vec<ReferenceSpec>,
    pub controller: ControllerSpec,
    /// Keep every k-th step in the trajectory (the metrics use every step).
    #[serde(default = "default_record_every")]
    pub record_every: usize,
    /// `|s| ≤ surface_band` counts as on the sliding surface.
    #[serde(default = "default_surface_band")]
    pub surface_band: f64,
}

impl Scenario {
    /// The seed that realises the run's random parts, as the store's runs
    /// keep it: the irregular sea's, else the gusty wind's, else 0 (nothing
    /// random). A run with both keeps the wind's seed in its scenario.
    pub fn seed(&self) -> u64 {
        match (&self.sea, &self.wind) {
            (SeaSpec::Irregular { sea, .. }, _) => sea.seed,
            (_, Some(w)) => w.seed,
            _ => 0,
        }
    }
}

fn default_step() -> f64 {
    1e-3
}
fn default_record_every() -> usize {
    10
}
fn default_surface_band() -> f64 {
    1e-2
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialState {
    pub q: Vec<f64>,
    #[serde(default)]
    pub q_dot: Option<Vec<f64>>,
}

/// The vessel's motion.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SeaSpec {
    #[default]
    Still,
    /// Sinusoids per degree of freedom (the thesis's seas).
    Regular { waves: RegularWaves },
    /// A recorded motion, replayed: rows `[t_s, heave_m, roll_rad,
    /// pitch_rad, yaw_rad]` in time order, rates estimated (see
    /// [`crate::track`]). Before the first row the vessel holds it; after
    /// the last it is extrapolated, so a run should not outlast its record.
    Replay { samples: Vec<[f64; 5]> },
    /// An irregular sea: a wave spectrum (or a sea state), its heading and
    /// spreading, and the vessel's response from RAOs, realised with a
    /// seeded phase per component (docs/sea.md), at the RAOs' reference
    /// point.
    ///
    /// `crane_position_m`: where the crane base stands relative to that
    /// point, vessel frame (x forward, y port, z up), m; the motion is
    /// moved there exactly ([`crate::lever_arm::AtPoint`]).
    Irregular {
        sea: cranetwin_sea::SeaSpec,
        #[serde(default, skip_serializing_if = "is_origin")]
        crane_position_m: [f64; 3],
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadChange {
    pub t_s: f64,
    pub mass_kg: f64,
}

/// The reference of one coordinate. `start_s` delays a profile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ReferenceSpec {
    Hold {
        value: f64,
    },
    SmoothStep {
        from: f64,
        to: f64,
        duration_s: f64,
        #[serde(default)]
        start_s: f64,
    },
    JerkLimited {
        from: f64,
        to: f64,
        max_velocity: f64,
        max_acceleration: f64,
        max_jerk: f64,
        /// Zero-vibration shaping for a pendulum of this rope length (m).
        #[serde(default)]
        zv_rope_length_m: Option<f64>,
        #[serde(default = "default_gravity")]
        gravity_m_s2: f64,
        #[serde(default)]
        start_s: f64,
    },
    /// Sec. 5.3.1; `channel` is `cart` or `rope`.
    Transfer {
        channel: TransferChannelSpec,
        lower_rope_m: f64,
        upper_rope_m: f64,
        hoist_rate_m_s: f64,
        cart_speed_m_s: f64,
        travel_m: f64,
        #[serde(default)]
        start_s: f64,
    },
    /// Follow the vessel's roll, `θ_d = gain · φ(t)` (Sec. 5.3.1: a swing
    /// angle measured in the vessel frame that tracks the roll keeps the
    /// payload vertical in the ground frame).
    VesselRoll {
        #[serde(default = "default_gain")]
        gain: f64,
    },
    /// (4.46); `channel` is `x` or `y`.
    TanhPath {
        channel: TanhChannelSpec,
        x_start_m: f64,
        x_end_m: f64,
        duration_s: f64,
        steepness_per_m: f64,
        #[serde(default)]
        start_s: f64,
    },
}

fn default_gravity() -> f64 {
    9.81
}

fn default_gain() -> f64 {
    1.0
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TransferChannelSpec {
    Cart,
    Rope,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TanhChannelSpec {
    X,
    Y,
}

/// Actuator limits; missing entries are unlimited.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsSpec {
    #[serde(default)]
    pub magnitude: Option<Vec<f64>>,
    #[serde(default)]
    pub rate_per_s: Option<Vec<f64>>,
}

/// The controller: its law and how it is sampled.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// Sample period with zero-order hold, s.
    #[serde(default = "default_period")]
    pub period_s: f64,
    #[serde(default)]
    pub limits: LimitsSpec,
    /// The controller's model of the plant (defaults to the plant's own
    /// model without friction).
    #[serde(default)]
    pub nominal: Option<ModelSpec>,
    pub law: LawSpec,
}

fn default_period() -> f64 {
    1e-3
}

/// The control laws. Matrices are arrays of rows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum LawSpec {
    /// Reference through the nominal inverse dynamics, no feedback.
    OpenLoop,
    /// PID per actuated coordinate with gravity feed-forward.
    Pid { gains: Vec<PidGainsSpec> },
    /// LQR on the exact linearisation about `operating_q`.
    Lqr {
        operating_q: Vec<f64>,
        /// Diagonal of Q (2n) and R (m).
        q_diag: Vec<f64>,
        r_diag: Vec<f64>,
    },
    /// 1-SMC (4.11).
    Smc {
        gamma: Vec<Vec<f64>>,
        lambda: Vec<Vec<f64>>,
        phi: Vec<Vec<f64>>,
        uncertainty_bound: f64,
        eta: f64,
        #[serde(default)]
        boundary_layer: f64,
        /// Use the measured vessel motion in the model terms.
        #[serde(default)]
        use_vessel: bool,
    },
    /// AFSMC (4.24) with the 12-rule base of Sec. 4.4.4 (one actuator).
    Afsmc {
        gamma: Vec<f64>,
        lambda: Vec<f64>,
        gamma_f: f64,
        gamma_g: f64,
        g_lower: f64,
        phi: f64,
        k: f64,
        theta_f_bounds: [f64; 2],
        theta_g_bounds: [f64; 2],
        theta_f0: f64,
        theta_g0: f64,
        #[serde(default)]
        boundary_layer: f64,
    },
    /// Super-twisting (4.33), or with `observer` the observer-based 2-SMC
    /// (4.45) on velocity estimates (4.43).
    SuperTwisting {
        gamma: Vec<Vec<f64>>,
        lambda: Vec<Vec<f64>>,
        rho: Vec<f64>,
        mu: Vec<f64>,
        #[serde(default)]
        observer: Option<ObserverSpec>,
    },
    /// Model-reference 1-SMC with an LQR sliding surface (Sec. 5.3, law
    /// 5.16). `Φ = γ ‖S̄‖² I`.
    MrSmcLqr {
        reference_model: ReferenceModelSpec,
        /// Diagonal of `R` (2n), `Q = T R Tᵀ`.
        state_weight_diag: Vec<f64>,
        /// `S2` (m × m); identity if absent.
        #[serde(default)]
        s2: Option<Vec<Vec<f64>>>,
        /// A given orthogonal `T` (2n × 2n) instead of the computed one.
        #[serde(default)]
        transform: Option<Vec<Vec<f64>>>,
        /// A given `S̄` (m × 2n, acting on `T x_e`) instead of the designed one.
        #[serde(default)]
        surface: Option<Vec<Vec<f64>>>,
        /// γ, the exponential convergence rate, 1/s.
        convergence_rate: f64,
        rho: f64,
        epsilon: f64,
        /// μ, ω_p and ‖z‖_max for reporting (5.15)'s bound on ρ.
        #[serde(default)]
        bounds: Option<LqrBoundsSpec>,
    },
    /// 1-SMC with an LMI sliding surface (Sec. 5.4, law 5.29).
    MrSmcLmi {
        reference_model: ReferenceModelSpec,
        solution: LmiSolutionSpec,
        /// Diagonal of `Φ` (m), positive.
        phi_diag: Vec<f64>,
        rho: f64,
        epsilon: f64,
        /// d_M of (5.20), for reporting (5.28) and (5.33).
        #[serde(default)]
        disturbance_bound: Option<f64>,
    },
    /// 2-SMC (6.17)-(6.18) with feedback linearisation (6.4).
    Smc2 {
        /// Γ and Λ of the sliding vector (m × N each), or leave both out
        /// and give `surface_design`.
        #[serde(default)]
        gamma: Option<Vec<Vec<f64>>>,
        #[serde(default)]
        lambda: Option<Vec<Vec<f64>>>,
        /// Design Γ, Λ as the LQR sliding surface of the linearisation at
        /// `operating_q` (control::second_order::surface).
        #[serde(default)]
        surface_design: Option<Smc2SurfaceDesignSpec>,
        /// The equilibrium where the sliding motion is analysed (and the
        /// surface designed); by default where the references end, swing
        /// angles zero.
        #[serde(default)]
        operating_q: Option<Vec<f64>>,
        lambda_w: Vec<f64>,
        xi_m: Vec<f64>,
        psi_m: Vec<f64>,
        eta: Vec<f64>,
        /// Initial (or, with `sigma_m_fixed`, constant) σ_M.
        sigma_m: Vec<f64>,
        #[serde(default)]
        sigma_m_fixed: bool,
        #[serde(default)]
        sway_frame: SwayFrameSpec,
        #[serde(default)]
        boundary_layer: f64,
        #[serde(default = "default_substeps")]
        substeps: usize,
    },
}

/// An LQR-designed sliding surface for the 2-SMC.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Smc2SurfaceDesignSpec {
    /// Diagonal of the state weight on `[q − q0; q̇]` (2N positive values).
    pub state_weight_diag: Vec<f64>,
}

/// The linear model and reference model of chapter 5.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceModelSpec {
    /// Linearise about `(operating_q, 0)`.
    pub operating_q: Vec<f64>,
    #[serde(default)]
    pub linearisation: LinearisationSpec,
    #[serde(default)]
    pub input_gain: InputGainSpec,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LinearisationSpec {
    /// Exact Jacobian about an equilibrium (Sec. 3.3.1).
    #[default]
    Taylor,
    /// Teixeira-Żak (Sec. 3.4.1).
    TeixeiraZak,
}

/// `N` of (5.3).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InputGainSpec {
    #[default]
    Identity,
    ActuatedRows,
    Matrix(Vec<Vec<f64>>),
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LqrBoundsSpec {
    pub mu: f64,
    pub omega_p: f64,
    pub z_max: f64,
}

/// Where the LMI's `P` comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum LmiSolutionSpec {
    /// `P = X⁻¹` of a Riccati equation with these diagonal weights.
    Riccati {
        state_weight_diag: Vec<f64>,
        input_weight_diag: Vec<f64>,
    },
    /// A given `P` (2n × 2n), verified.
    Given { p: Vec<Vec<f64>> },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SwayFrameSpec {
    #[default]
    Model,
    Ground,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidGainsSpec {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    #[serde(default = "default_integral_limit")]
    pub integral_limit: f64,
}

fn default_integral_limit() -> f64 {
    f64::MAX
}

impl From<PidGainsSpec> for PidGains {
    fn from(g: PidGainsSpec) -> Self {
        PidGains {
            kp: g.kp,
            ki: g.ki,
            kd: g.kd,
            integral_limit: g.integral_limit,
        }
    }
}

/// The velocity observer (4.43): gains from the bound `Ψ_M`
/// (`γ = 1.5 √Ψ_M`, `κ = 1.1 Ψ_M`) and its initial velocity estimate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObserverSpec {
    pub psi_m: f64,
    #[serde(default)]
    pub initial_velocity_estimate: Option<Vec<f64>>,
    #[serde(default = "default_substeps")]
    pub substeps: usize,
}

fn default_substeps() -> usize {
    10
}

fn is_origin(p: &[f64; 3]) -> bool {
    *p == [0.0; 3]
}
