//! Documents of the plant-inspection commands `cranetwin model eval` and
//! `cranetwin model linearize`.

use cranetwin_dynamics::spec::{DynEvaluation, LinearizationMethod, ModelSpec};
use cranetwin_dynamics::VesselState;
use serde::{Deserialize, Serialize};

/// One state to evaluate. Missing `q_dot`, `u` and `disturbance` are zero;
/// a missing `vessel` is still.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvalInput {
    pub model: ModelSpec,
    /// Time, s (reported back; the vessel state is given explicitly).
    #[serde(default)]
    pub t_s: f64,
    /// Generalised coordinates, in the model's order and units.
    pub q: Vec<f64>,
    #[serde(default)]
    pub q_dot: Option<Vec<f64>>,
    /// Actuator inputs, one per actuator of the model.
    #[serde(default)]
    pub u: Option<Vec<f64>>,
    /// Or the generalised forces `τ` directly, one per coordinate (not
    /// together with `u`).
    #[serde(default)]
    pub tau: Option<Vec<f64>>,
    #[serde(default)]
    pub vessel: VesselState,
    /// Horizontal wind velocity in the ground frame, m/s.
    #[serde(default)]
    pub wind_velocity_m_s: [f64; 2],
    /// Generalised disturbance per coordinate (`M q̈ + h + d = τ`).
    #[serde(default)]
    pub disturbance: Option<Vec<f64>>,
}

/// What `model eval` adds to each input element: the coordinate names and
/// the evaluation (`mass_matrix` row-major, `bias` = `h` with `M q̈ + h = τ`
/// and its parts `bias_inertial`, `bias_friction`, `wind_force` (enters `h`
/// with a minus), `tau`, `q_ddot`, energies, `ground_sway_rad`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalOutput {
    /// Names of the generalised coordinates, in order.
    pub coordinates: Vec<String>,
    #[serde(flatten)]
    pub evaluation: DynEvaluation,
}

/// A failed element: which field and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FieldError {
    pub field: Option<String>,
    pub message: String,
}

/// The operating point to linearise about.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearizeInput {
    pub model: ModelSpec,
    pub q: Vec<f64>,
    #[serde(default)]
    pub q_dot: Option<Vec<f64>>,
    #[serde(default)]
    pub u: Option<Vec<f64>>,
    #[serde(default)]
    pub vessel: VesselState,
    #[serde(default)]
    pub wind_velocity_m_s: [f64; 2],
    #[serde(default)]
    pub method: LinearizationMethod,
}

/// `ẋ = A x + B u + D d` about the operating point (see `form`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinearizeOutput {
    pub model: String,
    pub method: LinearizationMethod,
    /// How to read the matrices.
    pub form: String,
    /// State names: the coordinates, then their rates.
    pub state: Vec<String>,
    pub inputs: Vec<String>,
    pub disturbances: Vec<String>,
    /// Rows of A (2n × 2n).
    pub a: Vec<Vec<f64>>,
    /// Rows of B (2n × m).
    pub b: Vec<Vec<f64>>,
    /// Rows of D (2n × n).
    pub d: Vec<Vec<f64>>,
    /// `f(x0, u0, 0)`; zero at an equilibrium.
    pub f0: Vec<f64>,
}
