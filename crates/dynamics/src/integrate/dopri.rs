//! Dormand-Prince 5(4) with error control (Hairer, Nørsett & Wanner,
//! *Solving ODEs I*, Sec. II.4 and II.5): fifth-order solution, embedded
//! fourth-order error estimate, FSAL, PI step-size control.

use nalgebra::SVector;

use super::{SecondOrderSystem, State};
use crate::error::StepError;

/// Tolerances and limits of the adaptive integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveOptions {
    pub rtol: f64,
    pub atol: f64,
    /// First trial step, s.
    pub initial_step: f64,
    /// Largest step, s.
    pub max_step: f64,
    /// Most accepted plus rejected steps before giving up.
    pub max_steps: usize,
}

impl Default for AdaptiveOptions {
    fn default() -> Self {
        Self {
            rtol: 1e-10,
            atol: 1e-12,
            initial_step: 1e-4,
            max_step: 0.1,
            max_steps: 10_000_000,
        }
    }
}

/// What an adaptive integration did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AdaptiveStats {
    pub accepted: usize,
    pub rejected: usize,
    pub evaluations: usize,
}

/// The Dormand-Prince 5(4) pair.
#[derive(Debug, Clone, Copy, Default)]
pub struct DormandPrince45 {
    pub options: AdaptiveOptions,
}

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Error coefficients: b − b̂ (fifth minus embedded fourth order).
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

type Pair<const N: usize> = (SVector<f64, N>, SVector<f64, N>);

impl DormandPrince45 {
    pub fn new(options: AdaptiveOptions) -> Self {
        Self { options }
    }

    /// Integrates from `t0` to `t1`, calling `observe(t, state)` after every
    /// accepted step. On error `state` holds the last accepted state.
    pub fn integrate<const N: usize, F: SecondOrderSystem<N>>(
        &self,
        system: &mut F,
        t0: f64,
        t1: f64,
        state: &mut State<N>,
        mut observe: impl FnMut(f64, &State<N>),
    ) -> Result<AdaptiveStats, StepError> {
        let o = self.options;
        let mut stats = AdaptiveStats::default();
        let mut t = t0;
        let mut h = o.initial_step.min(t1 - t0);
        let mut err_prev: f64 = 1e-4;
        let mut f =
            |t: f64, y: &Pair<N>, stats: &mut AdaptiveStats| -> Result<Pair<N>, StepError> {
                stats.evaluations += 1;
                Ok((y.1, system.acceleration(t, &y.0, &y.1)?))
            };
        let mut y: Pair<N> = (state.q, state.qd);
        let mut k1 = f(t, &y, &mut stats)?;
        let axpy = |y: &Pair<N>, terms: &[(f64, &Pair<N>)], h: f64| -> Pair<N> {
            let mut out = *y;
            for (c, k) in terms {
                out.0 += k.0 * (c * h);
                out.1 += k.1 * (c * h);
            }
            out
        };
        while t < t1 {
            if stats.accepted + stats.rejected >= o.max_steps {
                return Err(StepError::MaxStepsExceeded {
                    t,
                    max_steps: o.max_steps,
                });
            }
            let last = t + h >= t1;
            if last {
                h = t1 - t;
            }
            let k2 = f(t + C2 * h, &axpy(&y, &[(A21, &k1)], h), &mut stats)?;
            let k3 = f(
                t + C3 * h,
                &axpy(&y, &[(A31, &k1), (A32, &k2)], h),
                &mut stats,
            )?;
            let k4 = f(
                t + C4 * h,
                &axpy(&y, &[(A41, &k1), (A42, &k2), (A43, &k3)], h),
                &mut stats,
            )?;
            let k5 = f(
                t + C5 * h,
                &axpy(&y, &[(A51, &k1), (A52, &k2), (A53, &k3), (A54, &k4)], h),
                &mut stats,
            )?;
            let k6 = f(
                t + h,
                &axpy(
                    &y,
                    &[(A61, &k1), (A62, &k2), (A63, &k3), (A64, &k4), (A65, &k5)],
                    h,
                ),
                &mut stats,
            )?;
            let y_new = axpy(
                &y,
                &[(B1, &k1), (B3, &k3), (B4, &k4), (B5, &k5), (B6, &k6)],
                h,
            );
            let k7 = f(t + h, &y_new, &mut stats)?;
            let err_vec = axpy(
                &(SVector::zeros(), SVector::zeros()),
                &[
                    (E1, &k1),
                    (E3, &k3),
                    (E4, &k4),
                    (E5, &k5),
                    (E6, &k6),
                    (E7, &k7),
                ],
                h,
            );
            let mut sum = 0.0;
            for (e, (a, b)) in err_vec.0.iter().chain(err_vec.1.iter()).zip(
                y.0.iter()
                    .chain(y.1.iter())
                    .zip(y_new.0.iter().chain(y_new.1.iter())),
            ) {
                let sc = o.atol + o.rtol * a.abs().max(b.abs());
                sum += (e / sc).powi(2);
            }
            let err = (sum / (2 * N) as f64).sqrt();
            if !err.is_finite() {
                return Err(StepError::NonFinite {
                    t,
                    quantity: "error estimate",
                });
            }
            if err <= 1.0 {
                t = if last { t1 } else { t + h };
                y = y_new;
                k1 = k7;
                stats.accepted += 1;
                state.q = y.0;
                state.qd = y.1;
                observe(t, state);
                // PI controller (Hairer II.4, β = 0.04).
                let fac = 0.9 * err.max(1e-10).powf(-0.7 / 5.0) * err_prev.powf(0.04);
                err_prev = err.max(1e-4);
                h = (h * fac.clamp(0.2, 5.0)).min(o.max_step);
            } else {
                stats.rejected += 1;
                h *= (0.9 * err.powf(-0.2)).clamp(0.1, 1.0);
            }
            if h < 1e-14 * t.abs().max(1.0) {
                return Err(StepError::StepSizeUnderflow { t, h });
            }
        }
        Ok(stats)
    }
}
