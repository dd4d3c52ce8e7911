//! Reference planners: time functions giving a coordinate's desired
//! position, velocity and acceleration.
//!
//! - [`TransferProfile`]: the container transfer of Sec. 5.3.1
//!   (trapezoidal cart velocity, two-level rope length);
//! - [`TanhPath`]: the sigmoid path (4.46) of Sec. 4.5.4;
//! - [`SmoothStep`]: a step smoothed by a quintic (zero velocity and
//!   acceleration at both ends), for the set-point changes of Sec. 6.3;
//! - [`JerkLimited`]: the seven-segment jerk-limited (double-S) move of
//!   industrial drives, and [`ZeroVibration`], the two-impulse input shaper
//!   that cancels the payload's pendulum mode.

mod scurve;
mod shaping;
mod smooth_step;
mod tanh_path;
mod transfer;

pub use scurve::JerkLimited;
pub use shaping::ZeroVibration;
pub use smooth_step::SmoothStep;
pub use tanh_path::TanhPath;
pub use transfer::{TransferChannel, TransferProfile};

use thiserror::Error;

/// Desired position, velocity and acceleration of one coordinate at a time.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RefPoint {
    pub position: f64,
    pub velocity: f64,
    pub acceleration: f64,
}

/// A reference of one coordinate as a function of time. Before `t = 0` it
/// holds its start, after `duration()` its end.
pub trait Profile {
    fn at(&self, t: f64) -> RefPoint;
    /// Time after which the profile is at rest, s.
    fn duration(&self) -> f64;
}

/// A planner given impossible limits or distances; names the parameter.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{field}: {reason}")]
pub struct PlanError {
    pub field: &'static str,
    pub reason: String,
}

pub(crate) fn positive(field: &'static str, v: f64) -> Result<(), PlanError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(PlanError {
            field,
            reason: format!("must be a positive finite number, got {v}"),
        })
    }
}

pub(crate) fn finite(field: &'static str, v: f64) -> Result<(), PlanError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(PlanError {
            field,
            reason: format!("must be finite, got {v}"),
        })
    }
}

#[cfg(test)]
pub(crate) mod testing {
    use super::*;

    /// Checks that velocity and acceleration are the derivatives of
    /// position and velocity (central differences) and that position and
    /// velocity are continuous, over `[−1, duration + 1]`.
    pub fn check_consistent(p: &dyn Profile, tol: f64) {
        check_consistent_except(p, tol, &[]);
    }

    /// As [`check_consistent`], skipping the instants in `jumps` where the
    /// profile's velocity is meant to jump.
    pub fn check_consistent_except(p: &dyn Profile, tol: f64, jumps: &[f64]) {
        let h = 1e-6;
        let end = p.duration() + 1.0;
        let n = 4000;
        let mut prev = p.at(-1.0);
        for k in 0..=n {
            let t = -1.0 + (end + 1.0) * k as f64 / n as f64;
            let r = p.at(t);
            if jumps.iter().any(|j| (t - j).abs() <= 2.0 * h) {
                prev = r;
                continue;
            }
            let (rp, rm) = (p.at(t + h), p.at(t - h));
            let v_fd = (rp.position - rm.position) / (2.0 * h);
            assert!(
                (v_fd - r.velocity).abs() < tol,
                "velocity at t = {t}: {} vs {v_fd}",
                r.velocity
            );
            // Acceleration may jump at segment boundaries: compare one-sided.
            let a_plus = (rp.velocity - r.velocity) / h;
            let a_minus = (r.velocity - rm.velocity) / h;
            assert!(
                (a_plus - r.acceleration).abs() < tol || (a_minus - r.acceleration).abs() < tol,
                "acceleration at t = {t}: {} vs {a_minus}/{a_plus}",
                r.acceleration
            );
            let dt = (end + 1.0) / n as f64;
            assert!(
                (r.position - prev.position).abs() <= (prev.velocity.abs() + 1.0) * dt * 2.0 + 1e-9
            );
            prev = r;
        }
    }
}
