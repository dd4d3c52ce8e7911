//! The common controller interface: a control law evaluated at its own
//! sample period with zero-order hold, behind actuator limits on magnitude
//! and rate, with its internal signals exposed for plotting.

use cranetwin_dynamics::plant::InertialTerms;

pub use crate::nominal::GivenPass;
use cranetwin_dynamics::VesselState;
use nalgebra::SVector;
use thiserror::Error;

/// What a controller sees at a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement<const N: usize> {
    pub t: f64,
    pub q: SVector<f64, N>,
    pub qd: SVector<f64, N>,
    /// The vessel as the motion sensor reports it (still if unknown).
    pub vessel: VesselState,
}

/// The desired trajectory of every coordinate at a time (unactuated ones
/// usually zero, or the roll for vessel-frame swing angles).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setpoint<const N: usize> {
    pub q: SVector<f64, N>,
    pub qd: SVector<f64, N>,
    pub qdd: SVector<f64, N>,
}

impl<const N: usize> Setpoint<N> {
    /// Hold still at `q`.
    pub fn hold(q: SVector<f64, N>) -> Self {
        Self {
            q,
            qd: SVector::zeros(),
            qdd: SVector::zeros(),
        }
    }
}

/// Why a control law could not produce an input. A faulted controller
/// leaves its held output as it was.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ControlError {
    #[error("non-finite {quantity} at t = {t} s")]
    NonFinite { t: f64, quantity: &'static str },
    /// The input gain of the sliding dynamics (`g(q)`) is singular.
    #[error("the input gain g(q) is singular at t = {t} s")]
    SingularInputGain { t: f64 },
    #[error("the plant model cannot be evaluated: {0}")]
    Plant(#[from] cranetwin_dynamics::StepError),
}

/// A control law. `u` has one entry per actuator.
pub trait Controller<const N: usize>: Send {
    /// Stable identifier used in files and the API.
    fn kind(&self) -> &'static str;
    fn control(
        &mut self,
        m: &Measurement<N>,
        r: &Setpoint<N>,
        u: &mut [f64],
    ) -> Result<(), ControlError>;
    /// Names of the internal signals, in the order of [`Controller::signals`].
    fn signal_names(&self) -> Vec<String> {
        Vec::new()
    }
    /// Internal signals after the last `control` call (sliding variables,
    /// estimates, …).
    fn signals(&self) -> &[f64] {
        &[]
    }
    /// Forget any internal state (integrators, adaptive parameters).
    fn reset(&mut self) {}
    /// What the law's design computed (surfaces, certificates, bounds), for
    /// the record of a run.
    fn design(&self) -> Option<&DesignReport> {
        None
    }
    /// `M` and `h` of the nominal model as the last `control` call computed
    /// them, with the measurement they belong to: a stepper whose plant has
    /// the nominal model's parameters reuses them for the first stage of
    /// its integration step when the measurement is its state exactly.
    fn inertial_terms(&self) -> Option<&SharedTerms<N>> {
        None
    }
    /// Whether a sample of this law evaluates, of its nominal model's
    /// pass, exactly the terms and ground-frame sway at the measured state
    /// and vessel ([`crate::nominal::nominal_terms_and_ground_sway`] with
    /// the vessel). A caller whose plant has the nominal model's
    /// parameters may then evaluate that pass for it (for several runs at
    /// once, in SIMD lanes) and sample with [`Controller::control_given`].
    fn samples_terms_and_ground_sway(&self) -> bool {
        false
    }
    /// [`Controller::control`] with the nominal pass evaluated by the
    /// caller: the same output and state, to the bit, when `given` is the
    /// pass `control` would have evaluated. Only called on a law that
    /// says [`Controller::samples_terms_and_ground_sway`].
    fn control_given(
        &mut self,
        m: &Measurement<N>,
        r: &Setpoint<N>,
        u: &mut [f64],
        given: GivenPass<'_, N>,
    ) -> Result<(), ControlError> {
        let _ = given;
        self.control(m, r, u)
    }
}

/// [`Controller::inertial_terms`]: the terms and where they were taken.
#[derive(Debug, Clone, Copy)]
pub struct SharedTerms<const N: usize> {
    pub t: f64,
    pub q: SVector<f64, N>,
    pub qd: SVector<f64, N>,
    pub vessel: VesselState,
    pub terms: InertialTerms<f64, N>,
}

impl<const N: usize> SharedTerms<N> {
    /// Whether these terms are those of `m` (bit for bit).
    pub fn belong_to(&self, m: &Measurement<N>) -> bool {
        self.t == m.t && self.q == m.q && self.qd == m.qd && self.vessel == m.vessel
    }
}

/// Named design results of a control law: scalars and matrices (rows),
/// sorted by name.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct DesignReport {
    pub scalars: std::collections::BTreeMap<String, f64>,
    pub matrices: std::collections::BTreeMap<String, Vec<Vec<f64>>>,
}

impl DesignReport {
    pub fn scalar(&mut self, name: &str, v: f64) {
        self.scalars.insert(name.to_string(), v);
    }

    pub fn matrix(&mut self, name: &str, m: &nalgebra::DMatrix<f64>) {
        let rows = (0..m.nrows())
            .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
            .collect();
        self.matrices.insert(name.to_string(), rows);
    }

    /// The scalar called `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.scalars.get(name).copied()
    }
}

/// The switching function of the sliding-mode laws: `sign(s)` (0 at 0 and
/// for NaN) or, with a boundary layer `ε > 0`, the saturation `sat(s/ε)`.
///
/// The sign is computed without a branch: on a sliding surface `s`
/// chatters about 0, so a branch on its sign is mispredicted about every
/// other time, and the 2-SMC takes it 120 times per sample.
pub fn switching(s: f64, boundary_layer: f64) -> f64 {
    if boundary_layer > 0.0 {
        (s / boundary_layer).clamp(-1.0, 1.0)
    } else {
        f64::from(u8::from(s > 0.0)) - f64::from(u8::from(s < 0.0))
    }
}

/// Actuator limits: `|u_i| ≤ magnitude[i]`, `|du_i/dt| ≤ rate[i]`
/// (infinite for no limit).
#[derive(Debug, Clone, PartialEq)]
pub struct ActuatorLimits {
    pub magnitude: Vec<f64>,
    pub rate_per_s: Vec<f64>,
}

impl ActuatorLimits {
    pub fn none(inputs: usize) -> Self {
        Self {
            magnitude: vec![f64::INFINITY; inputs],
            rate_per_s: vec![f64::INFINITY; inputs],
        }
    }
}

/// A controller sampled every `period_s` with zero-order hold, its output
/// limited in magnitude and rate.
pub struct Sampled<const N: usize> {
    law: Box<dyn Controller<N>>,
    period_s: f64,
    limits: ActuatorLimits,
    next_sample_t: f64,
    requested: Vec<f64>,
    held: Vec<f64>,
    started: bool,
    samples: u64,
}

impl<const N: usize> Sampled<N> {
    /// `inputs` is the number of actuators.
    pub fn new(law: Box<dyn Controller<N>>, period_s: f64, limits: ActuatorLimits) -> Self {
        let inputs = limits.magnitude.len();
        Self {
            law,
            period_s,
            limits,
            next_sample_t: f64::NEG_INFINITY,
            requested: vec![0.0; inputs],
            held: vec![0.0; inputs],
            started: false,
            samples: 0,
        }
    }

    pub fn law(&self) -> &dyn Controller<N> {
        self.law.as_ref()
    }

    pub fn period_s(&self) -> f64 {
        self.period_s
    }

    /// The input to apply at `t`: a new sample when one is due, else the
    /// held one. `t` must not decrease.
    pub fn output(&mut self, m: &Measurement<N>, r: &Setpoint<N>) -> Result<&[f64], ControlError> {
        self.output_given(m, r, None)
    }

    /// Whether [`Sampled::output`] at `t` takes a new sample.
    pub fn due(&self, t: f64) -> bool {
        // A sample is due at k·period; a small tolerance absorbs the
        // rounding of t accumulated by the stepper.
        t + 1e-9 * self.period_s >= self.next_sample_t
    }

    /// [`Sampled::output`], a sample due taken with the nominal pass
    /// `given` when there is one ([`Controller::control_given`]).
    pub fn output_given(
        &mut self,
        m: &Measurement<N>,
        r: &Setpoint<N>,
        given: Option<GivenPass<'_, N>>,
    ) -> Result<&[f64], ControlError> {
        if self.due(m.t) {
            match given {
                Some(given) => self.law.control_given(m, r, &mut self.requested, given)?,
                None => self.law.control(m, r, &mut self.requested)?,
            }
            if !self.requested.iter().all(|v| v.is_finite()) {
                return Err(ControlError::NonFinite {
                    t: m.t,
                    quantity: "control input",
                });
            }
            for i in 0..self.held.len() {
                let mut v =
                    self.requested[i].clamp(-self.limits.magnitude[i], self.limits.magnitude[i]);
                if self.started {
                    let dv = self.limits.rate_per_s[i] * self.period_s;
                    v = v.clamp(self.held[i] - dv, self.held[i] + dv);
                }
                self.held[i] = v;
            }
            self.started = true;
            self.samples += 1;
            let k = (m.t / self.period_s + 1e-9).floor() + 1.0;
            self.next_sample_t = k * self.period_s;
        }
        Ok(&self.held)
    }

    /// The law's last unlimited request (for plotting saturation).
    pub fn requested(&self) -> &[f64] {
        &self.requested
    }

    pub fn samples(&self) -> u64 {
        self.samples
    }

    pub fn reset(&mut self) {
        self.law.reset();
        self.next_sample_t = f64::NEG_INFINITY;
        self.held.iter_mut().for_each(|v| *v = 0.0);
        self.requested.iter_mut().for_each(|v| *v = 0.0);
        self.started = false;
        self.samples = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn switching_is_the_sign_or_the_saturation() {
        let tiny = f64::MIN_POSITIVE * f64::EPSILON;
        for (s, sign) in [
            (2.5_f64, 1.0_f64),
            (-2.5, -1.0),
            (tiny, 1.0),
            (-tiny, -1.0),
            (f64::INFINITY, 1.0),
            (f64::NEG_INFINITY, -1.0),
            (0.0, 0.0),
            (-0.0, 0.0),
            (f64::NAN, 0.0),
        ] {
            let got = switching(s, 0.0);
            assert_eq!(got.to_bits(), sign.to_bits(), "sign({s}) = {got}");
        }
        assert_eq!(switching(0.05, 0.1), 0.5);
        assert_eq!(switching(-3.0, 0.1), -1.0);
        assert_eq!(switching(3.0, 0.1), 1.0);
    }

    /// u = t (to see the hold) for one actuator.
    struct Clock;
    impl Controller<1> for Clock {
        fn kind(&self) -> &'static str {
            "clock"
        }
        fn control(
            &mut self,
            m: &Measurement<1>,
            _: &Setpoint<1>,
            u: &mut [f64],
        ) -> Result<(), ControlError> {
            u[0] = 100.0 * m.t;
            Ok(())
        }
    }

    fn meas(t: f64) -> Measurement<1> {
        Measurement {
            t,
            q: SVector::zeros(),
            qd: SVector::zeros(),
            vessel: VesselState::STILL,
        }
    }

    #[test]
    fn holds_between_samples_and_limits_magnitude_and_rate() {
        let limits = ActuatorLimits {
            magnitude: vec![2.5],
            rate_per_s: vec![50.0],
        };
        let mut c = Sampled::new(Box::new(Clock), 0.01, limits);
        let r = Setpoint::hold(SVector::zeros());
        let mut outs = Vec::new();
        for k in 0..=60 {
            let t = k as f64 * 1e-3;
            outs.push(c.output(&meas(t), &r).unwrap()[0]);
        }
        // Samples at 0, 10, 20, … ms: constant in between.
        assert_eq!(c.samples(), 7);
        assert_eq!(outs[0], 0.0);
        assert_eq!(outs[9], 0.0);
        // At 10 ms the law asks 1.0; the rate limit allows 0.5 per sample.
        assert_eq!(outs[10], 0.5);
        assert_eq!(outs[19], 0.5);
        assert_eq!(outs[20], 1.0);
        // Magnitude saturates at 2.5.
        assert_eq!(outs[60], 2.5);
        assert!((c.requested()[0] - 6.0).abs() < 1e-12);
    }
}
