//! Classical fourth-order Runge-Kutta on `(q, q̇)`.

use super::{SecondOrderSystem, State};
use crate::error::StepError;

/// Fixed-step RK4. Stateless: no allocation, nothing kept between steps.
#[derive(Debug, Clone, Copy, Default)]
pub struct Rk4;

impl Rk4 {
    /// Advances `state` from `t` to `t + h`. On error `state` is unchanged.
    pub fn step<const N: usize, F: SecondOrderSystem<N>>(
        &self,
        system: &mut F,
        t: f64,
        h: f64,
        state: &mut State<N>,
    ) -> Result<(), StepError> {
        let (q, v) = (state.q, state.qd);
        let a1 = system.acceleration(t, &q, &v)?;
        let half = 0.5 * h;
        let q2 = q + v * half;
        let v2 = v + a1 * half;
        let a2 = system.acceleration(t + half, &q2, &v2)?;
        let q3 = q + v2 * half;
        let v3 = v + a2 * half;
        let a3 = system.acceleration(t + half, &q3, &v3)?;
        let q4 = q + v3 * h;
        let v4 = v + a3 * h;
        let a4 = system.acceleration(t + h, &q4, &v4)?;
        let sixth = h / 6.0;
        let q_new = q + (v + (v2 + v3) * 2.0 + v4) * sixth;
        let v_new = v + (a1 + (a2 + a3) * 2.0 + a4) * sixth;
        if !(q_new.iter().all(|x| x.is_finite()) && v_new.iter().all(|x| x.is_finite())) {
            return Err(StepError::NonFinite {
                t: t + h,
                quantity: "state",
            });
        }
        state.q = q_new;
        state.qd = v_new;
        Ok(())
    }
}
