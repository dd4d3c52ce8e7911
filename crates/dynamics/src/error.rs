//! Errors of the dynamics crate. Each variant names the broken assumption.

use thiserror::Error;

/// A parameter that is not physical. `field` is the parameter's name as it
/// appears in files and the API.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{field}: {reason}")]
pub struct ParamError {
    pub field: String,
    pub reason: String,
}

impl ParamError {
    pub fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// The same error with its field placed under `prefix` (`params.boom_length_m`).
    pub fn within(mut self, prefix: &str) -> Self {
        self.field = format!("{prefix}.{}", self.field);
        self
    }
}

/// Why a right-hand side evaluation or an integration step failed. A failed
/// step leaves the state it was given unchanged.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StepError {
    /// A coordinate left its physical domain (rope length ≤ 0, swing angle
    /// at or beyond ±π/2).
    #[error("{coordinate} = {value} left its physical limit ({limit}) at t = {t} s")]
    LimitLeft {
        t: f64,
        coordinate: &'static str,
        value: f64,
        limit: &'static str,
    },
    /// A state, input or result is NaN or infinite.
    #[error("non-finite {quantity} at t = {t} s")]
    NonFinite { t: f64, quantity: &'static str },
    /// The mass matrix lost positive definiteness (it cannot inside the
    /// limits; this guards numerical breakdown).
    #[error("mass matrix is not positive definite at t = {t} s")]
    SingularMassMatrix { t: f64 },
    /// A fixed-base (laboratory) model was given a moving vessel.
    #[error("this model stands on a fixed base; the vessel must be still (t = {t} s)")]
    VesselOnFixedBase { t: f64 },
    /// The adaptive integrator could not meet its tolerance.
    #[error("step size underflow at t = {t} s (h = {h} s)")]
    StepSizeUnderflow { t: f64, h: f64 },
    /// The adaptive integrator used its whole step budget.
    #[error("step budget of {max_steps} exhausted at t = {t} s")]
    MaxStepsExceeded { t: f64, max_steps: usize },
}
