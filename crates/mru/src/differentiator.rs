//! Rate and acceleration estimation for feeds that give only positions.
//!
//! Many MRU feeds carry heave, roll, pitch (and heading) but no rates and no
//! accelerations, while the crane physics needs both (the vessel terms `a0_k`,
//! `ω`, `α` of the plant). This module turns a stream of timestamped samples
//! into `(value, rate, acceleration)` estimates at the newest sample, causally,
//! with no allocation per update, for possibly uneven sample spacing.
//!
//! Two estimators, behind one [`Differentiator`] trait and one [`Estimator`]
//! enum (what a configuration file selects):
//!
//! - [`Levant`]: Levant's robust exact differentiator of order 2 (Levant 2003,
//!   *Int. J. Control* 76(9/10)), discretised as the homogeneous discrete
//!   differentiator of Livne & Levant 2014 (*Automatica* 50(8)), i.e. explicit
//!   Euler plus the Taylor terms. It needs one number, the bound `L` on
//!   `|f'''|`, and is exact on any signal with `f''' = 0` once converged.
//! - [`SavitzkyGolay`]: a causal least-squares polynomial fit (order 2 or 3)
//!   over the last `W` samples, evaluated at the newest sample. Linear, no
//!   tuning beyond `W`, exact on polynomials up to its order.
//!
//! [`ChannelBank`] holds one estimator per measured channel (heave, roll,
//! pitch, yaw) so the service can keep one bank per feed; it rejects a sample
//! set atomically. [`measure_sine`] produces the lag and noise figures quoted in
//! `docs/differentiator.md`.
//!
//! Errors are values ([`DifferentiatorError`], [`ConfigError`]); nothing here
//! panics on bad input, and a rejected sample leaves the state unchanged, so a
//! feed glitch (a repeated timestamp, a NaN) costs one sample, not the filter.
#![warn(missing_docs)]

mod bank;
mod figures;
mod levant;
mod savitzky_golay;
#[cfg(test)]
mod tests;

pub use bank::{Channel, ChannelBank, ChannelBankConfig, ChannelError};
pub use figures::{measure_sine, suggested_lipschitz, SineCase, SineFigures};
pub use levant::{Discretisation, Levant, LevantConfig, LevantInit, DEFAULT_LAMBDA};
pub use savitzky_golay::{SavitzkyGolay, SavitzkyGolayConfig, MAX_WINDOW};

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// What every estimator returns at a sample: the value, first and second time
/// derivative at that sample's time, in the signal's units (per s, per s²).
///
/// `value` is the estimator's own (filtered) value, not the raw sample: the
/// three belong to the same fitted local model, which is what a twin wants.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// Filtered value, signal units.
    pub value: f64,
    /// First time derivative, signal units per second.
    pub rate: f64,
    /// Second time derivative, signal units per second squared.
    pub acceleration: f64,
}

/// Why a sample was rejected. The estimator's state is unchanged after any of
/// these, so the caller may drop the sample and carry on.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum DifferentiatorError {
    /// The sample's time is not strictly after the previous accepted sample's
    /// (a repeated or out-of-order timestamp): `dt ≤ 0` has no derivative.
    #[error("sample time {t_s} s is not after the previous sample time {previous_s} s")]
    NonIncreasingTime {
        /// Time of the last accepted sample, s.
        previous_s: f64,
        /// Time of the rejected sample, s.
        t_s: f64,
    },
    /// The sample's time is NaN or infinite.
    #[error("sample time is not finite: {0}")]
    NonFiniteTime(f64),
    /// The sample's value is NaN or infinite (a dropped field in a sentence).
    #[error("sample value is not finite: {0}")]
    NonFiniteValue(f64),
}

/// Why a configuration was refused when building an estimator: caught at
/// start-up rather than as nonsense output at sea.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum ConfigError {
    /// `lipschitz` must be a finite number > 0 (it scales every gain).
    #[error("lipschitz must be finite and > 0, got {0}")]
    Lipschitz(f64),
    /// Each of the three λ gains must be finite and > 0.
    #[error("lambda gains must be finite and > 0, got {0:?}")]
    Lambda([f64; 3]),
    /// Savitzky-Golay order must be 2 or 3 (the estimate needs a second
    /// derivative; higher orders only amplify noise at the window's end).
    #[error("Savitzky-Golay order must be 2 or 3, got {0}")]
    Order(u8),
    /// Savitzky-Golay window must hold at least `order + 1` samples and at
    /// most [`MAX_WINDOW`].
    #[error("Savitzky-Golay window must be in {min}..={max} samples, got {window}")]
    Window {
        /// The configured window.
        window: usize,
        /// Smallest allowed window (order + 1).
        min: usize,
        /// Largest allowed window ([`MAX_WINDOW`]).
        max: usize,
    },
    /// A wrap period for an angle channel must be finite and > 0.
    #[error("unwrap period must be finite and > 0, got {0}")]
    UnwrapPeriod(f64),
    /// A Savitzky-Golay span must be finite and > 0 s.
    #[error("Savitzky-Golay span_s must be finite and > 0 s, got {0}")]
    Span(f64),
}

/// One scalar signal in, `(value, rate, acceleration)` out, sample by sample.
///
/// The common interface of [`Levant`], [`SavitzkyGolay`] and [`Estimator`], so
/// [`ChannelBank`] and [`measure_sine`] work with any of them.
pub trait Differentiator {
    /// Whether `(t_s, value)` would be accepted by [`update`](Self::update),
    /// without changing anything. Lets a bank validate all its channels before
    /// it commits any of them.
    fn check(&self, t_s: f64, value: f64) -> Result<(), DifferentiatorError>;

    /// Takes the sample `value` at time `t_s` (seconds, any monotone clock) and
    /// returns the estimate at `t_s`. The step is `t_s` minus the previous
    /// accepted time, so uneven spacing is handled. On error nothing changes.
    fn update(&mut self, t_s: f64, value: f64) -> Result<Estimate, DifferentiatorError>;

    /// Forgets every sample: the next update starts afresh. For feed restarts
    /// and long gaps, where the old state says nothing about the new signal.
    fn reset(&mut self);

    /// Time of the last accepted sample, if any.
    fn last_time(&self) -> Option<f64>;
}

/// The shared sample validation: finite time and value, time strictly after
/// the last accepted one.
pub(crate) fn check_sample(
    last_t: Option<f64>,
    t_s: f64,
    value: f64,
) -> Result<(), DifferentiatorError> {
    if !t_s.is_finite() {
        return Err(DifferentiatorError::NonFiniteTime(t_s));
    }
    if !value.is_finite() {
        return Err(DifferentiatorError::NonFiniteValue(value));
    }
    if let Some(previous_s) = last_t {
        if t_s <= previous_s {
            return Err(DifferentiatorError::NonIncreasingTime { previous_s, t_s });
        }
    }
    Ok(())
}

/// Either estimator, chosen at run time (from an [`EstimatorConfig`]), so a
/// bank's type does not depend on the configuration file.
#[derive(Clone, Debug)]
pub enum Estimator {
    /// Levant's second-order robust exact differentiator.
    Levant(Levant),
    /// Causal Savitzky-Golay least-squares fit. Boxed because its ring buffer
    /// is large ([`MAX_WINDOW`] samples inline); the box is allocated once, at
    /// construction, never per update.
    SavitzkyGolay(Box<SavitzkyGolay>),
}

/// Configuration of an [`Estimator`]: `{"kind": "levant", "lipschitz": 1.0}`
/// or `{"kind": "savitzky_golay", "window": 21}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EstimatorConfig {
    /// See [`LevantConfig`].
    Levant(LevantConfig),
    /// See [`SavitzkyGolayConfig`].
    SavitzkyGolay(SavitzkyGolayConfig),
}

impl EstimatorConfig {
    /// Validates the configuration and builds the estimator.
    pub fn build(&self) -> Result<Estimator, ConfigError> {
        Ok(match self {
            EstimatorConfig::Levant(c) => Estimator::Levant(Levant::new(c.clone())?),
            EstimatorConfig::SavitzkyGolay(c) => {
                Estimator::SavitzkyGolay(Box::new(SavitzkyGolay::new(c.clone())?))
            }
        })
    }
}

impl Differentiator for Estimator {
    fn check(&self, t_s: f64, value: f64) -> Result<(), DifferentiatorError> {
        match self {
            Estimator::Levant(e) => e.check(t_s, value),
            Estimator::SavitzkyGolay(e) => e.check(t_s, value),
        }
    }

    fn update(&mut self, t_s: f64, value: f64) -> Result<Estimate, DifferentiatorError> {
        match self {
            Estimator::Levant(e) => e.update(t_s, value),
            Estimator::SavitzkyGolay(e) => e.update(t_s, value),
        }
    }

    fn reset(&mut self) {
        match self {
            Estimator::Levant(e) => e.reset(),
            Estimator::SavitzkyGolay(e) => e.reset(),
        }
    }

    fn last_time(&self) -> Option<f64> {
        match self {
            Estimator::Levant(e) => e.last_time(),
            Estimator::SavitzkyGolay(e) => e.last_time(),
        }
    }
}
