//! The baselines an engineer compares anti-sway control with:
//!
//! - [`OpenLoop`]: the reference fed forward through the nominal inverse
//!   dynamics, `u = [M(q_d) q̈_d + φ(q_d, q̇_d)]_a`, no feedback;
//! - [`Pid`]: a PID per actuated coordinate with gravity feed-forward,
//!   blind to the sway (what a plain drive does);
//! - [`Lqr`]: full-state feedback around the reference's inverse-dynamics
//!   feed-forward, `u = u_ff(q_d, q̇_d, q̈_d) − K (x − x_d)`, with `K` from
//!   the Riccati equation of the engine's exact linearisation.

use cranetwin_dynamics::linearize::{jacobian, OperatingPoint};
use cranetwin_dynamics::{CraneModel, Plant, VesselState};
use nalgebra::{DMatrix, DVector, SVector};
use thiserror::Error;

use crate::controller::{ControlError, Controller, Measurement, Setpoint};
use crate::design::{care, RiccatiError};
use crate::nominal::{actuator_inputs_for, gravity_feedforward, nominal_terms, sv_to_dv};

/// Feed-forward of the reference through the nominal inverse dynamics.
pub struct OpenLoop<M, const N: usize> {
    model: Plant<M, N>,
}

impl<M: CraneModel<N>, const N: usize> OpenLoop<M, N> {
    pub fn new(model: Plant<M, N>) -> Self {
        Self { model }
    }
}

/// `u` with `E_a u = [M(q_d) q̈_d + φ(q_d, q̇_d) − e0]_a`: the input that
/// would make the nominal model follow the reference's actuated coordinates
/// with the unactuated ones at their reference.
fn inverse_dynamics<M: CraneModel<N>, const N: usize>(
    model: &Plant<M, N>,
    m: &Measurement<N>,
    r: &Setpoint<N>,
    u: &mut [f64],
) -> Result<(), ControlError> {
    let at_ref = Measurement {
        t: m.t,
        q: r.q,
        qd: r.qd,
        vessel: VesselState::STILL,
    };
    let nt = nominal_terms(model, &at_ref, false)?;
    let tau = &nt.mass_matrix * sv_to_dv(&r.qdd) + &nt.phi - &nt.input_offset;
    let v = actuator_inputs_for::<M, N>(&nt, &tau, m.t)?;
    u.copy_from_slice(v.as_slice());
    Ok(())
}

impl<M: CraneModel<N>, const N: usize> Controller<N> for OpenLoop<M, N> {
    fn kind(&self) -> &'static str {
        "open_loop"
    }

    fn control(
        &mut self,
        m: &Measurement<N>,
        r: &Setpoint<N>,
        u: &mut [f64],
    ) -> Result<(), ControlError> {
        inverse_dynamics(&self.model, m, r, u)
    }
}

/// Gains of one PID channel (on actuator `k`, which drives coordinate `k`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidGains {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    /// Anti-windup: `|∫e| ≤ integral_limit`.
    pub integral_limit: f64,
}

/// PID on the actuated coordinates with gravity feed-forward.
pub struct Pid<M, const N: usize> {
    model: Plant<M, N>,
    gains: Vec<PidGains>,
    integral: Vec<f64>,
    last_t: Option<f64>,
    signals: Vec<f64>,
}

impl<M: CraneModel<N>, const N: usize> Pid<M, N> {
    /// One gain set per actuator.
    pub fn new(model: Plant<M, N>, gains: Vec<PidGains>) -> Self {
        let m = gains.len();
        Self {
            model,
            gains,
            integral: vec![0.0; m],
            last_t: None,
            signals: vec![0.0; m],
        }
    }
}

impl<M: CraneModel<N>, const N: usize> Controller<N> for Pid<M, N> {
    fn kind(&self) -> &'static str {
        "pid"
    }

    fn control(
        &mut self,
        m: &Measurement<N>,
        r: &Setpoint<N>,
        u: &mut [f64],
    ) -> Result<(), ControlError> {
        let ff = gravity_feedforward(&self.model, m.t, &m.q)?;
        let dt = self.last_t.map_or(0.0, |t0| (m.t - t0).max(0.0));
        self.last_t = Some(m.t);
        for (k, g) in self.gains.iter().enumerate() {
            let e = r.q[k] - m.q[k];
            let ed = r.qd[k] - m.qd[k];
            self.integral[k] =
                (self.integral[k] + e * dt).clamp(-g.integral_limit, g.integral_limit);
            u[k] = ff[k] + g.kp * e + g.ki * self.integral[k] + g.kd * ed;
            self.signals[k] = e;
        }
        Ok(())
    }

    fn signal_names(&self) -> Vec<String> {
        (0..self.gains.len())
            .map(|k| format!("e{}", k + 1))
            .collect()
    }

    fn signals(&self) -> &[f64] {
        &self.signals
    }

    fn reset(&mut self) {
        self.integral.iter_mut().for_each(|v| *v = 0.0);
        self.last_t = None;
    }
}

/// Why an LQR could not be designed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LqrError {
    #[error("operating point: {0}")]
    Linearisation(#[from] cranetwin_dynamics::StepError),
    #[error("weights: Q must be {states}×{states} and R {inputs}×{inputs}")]
    Shape { states: usize, inputs: usize },
    #[error(transparent)]
    Riccati(#[from] RiccatiError),
}

/// LQR state feedback on the exact linearisation of the nominal model.
pub struct Lqr<M, const N: usize> {
    model: Plant<M, N>,
    /// `K`, m × 2n.
    pub gain: DMatrix<f64>,
    signals: Vec<f64>,
}

impl<M: CraneModel<N>, const N: usize> Lqr<M, N> {
    /// Linearises `model` about `(q0, 0)` with the input that holds it there
    /// (gravity feed-forward), solves the CARE with weights `Q` (2n × 2n)
    /// and `R` (m × m).
    pub fn design(
        model: Plant<M, N>,
        q0: SVector<f64, N>,
        q_weight: &DMatrix<f64>,
        r_weight: &DMatrix<f64>,
    ) -> Result<Self, LqrError> {
        let m = M::ACTUATORS.len();
        if q_weight.shape() != (2 * N, 2 * N) || r_weight.shape() != (m, m) {
            return Err(LqrError::Shape {
                states: 2 * N,
                inputs: m,
            });
        }
        let u0 = gravity_feedforward(&model, 0.0, &q0).map_err(|e| match e {
            ControlError::Plant(s) => LqrError::Linearisation(s),
            _ => LqrError::Riccati(RiccatiError::NotStabilizable),
        })?;
        let op = OperatingPoint {
            q: q0.into(),
            qd: [0.0; N],
            u: u0.iter().copied().collect(),
            vessel: VesselState::STILL,
            wind_velocity_m_s: [0.0; 2],
        };
        let lin = jacobian(&model, &op)?;
        let sol = care(&lin.a, &lin.b, q_weight, r_weight)?;
        Ok(Self {
            model,
            gain: sol.k,
            signals: Vec::new(),
        })
    }
}

impl<M: CraneModel<N>, const N: usize> Controller<N> for Lqr<M, N> {
    fn kind(&self) -> &'static str {
        "lqr"
    }

    fn control(
        &mut self,
        m: &Measurement<N>,
        r: &Setpoint<N>,
        u: &mut [f64],
    ) -> Result<(), ControlError> {
        inverse_dynamics(&self.model, m, r, u)?;
        let ff = DVector::from_column_slice(u);
        let dx = DVector::from_fn(2 * N, |i, _| {
            if i < N {
                m.q[i] - r.q[i]
            } else {
                m.qd[i - N] - r.qd[i - N]
            }
        });
        let v = ff - &self.gain * &dx;
        u.copy_from_slice(v.as_slice());
        self.signals.clear();
        self.signals.extend(dx.iter());
        Ok(())
    }

    fn signal_names(&self) -> Vec<String> {
        let names = M::COORDINATES;
        names
            .iter()
            .map(|c| format!("error_{}", c.name))
            .chain(names.iter().map(|c| format!("error_{}_dot", c.name)))
            .collect()
    }

    fn signals(&self) -> &[f64] {
        &self.signals
    }
}
