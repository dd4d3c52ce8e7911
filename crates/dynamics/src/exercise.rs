//! Documented inputs that keep each crane moving sensibly for as long as a
//! benchmark or a test runs: gravity feed-forward with a PD hold on the
//! rope and luff, plus a steady or periodic drive on the travelling axis.
//! Used by `cranetwin bench engine`, the criterion benchmarks and the SciPy
//! comparison, so all three simulate the same thing.
//!
//! The vessel moves as in the thesis's chapter 6: `ζ = 0.02 sin 1.25t`,
//! `φ = ψ = 0.01 sin 1.25t` (planar models feel heave and roll, laboratory
//! models stand still).

use nalgebra::SVector;

use crate::integrate::State;
use crate::model::*;
use crate::vessel::{RegularWaves, StillVessel, VesselMotion};
use crate::CraneModel;

/// The exercise sea for a model: the chapter-6 sea, or none for
/// fixed-base models. Build it once; evaluating it does not allocate.
pub fn exercise_sea<M: CraneModel<N>, const N: usize>() -> Box<dyn VesselMotion + Send + Sync> {
    match M::VESSEL {
        VesselCoupling::FixedBase => Box::new(StillVessel),
        _ => Box::new(RegularWaves::thesis_chapter6_boom()),
    }
}

/// A model with a documented exercise input.
pub trait Exercise<const N: usize>: CraneModel<N> {
    /// Initial state of the exercise.
    fn exercise_initial(&self) -> State<N>;
    /// Actuator inputs at `(t, q, q̇)`; `u` has one entry per actuator.
    fn exercise_input(&self, t: f64, q: &SVector<f64, N>, qd: &SVector<f64, N>, u: &mut [f64]);
}

impl Exercise<2> for LabGantry2dParams {
    fn exercise_initial(&self) -> State<2> {
        State::new([0.0, 0.1], [0.0, 0.0])
    }
    /// `F_x = 5 sin t − 20 x − 10 ẋ` N.
    fn exercise_input(&self, t: f64, q: &SVector<f64, 2>, qd: &SVector<f64, 2>, u: &mut [f64]) {
        u[0] = 5.0 * t.sin() - 20.0 * q[0] - 10.0 * qd[0];
    }
}

impl Exercise<4> for LabGantry3dParams {
    fn exercise_initial(&self) -> State<4> {
        State::new([0.0, 0.0, 0.05, -0.05], [0.0; 4])
    }
    /// `F_x = 10 sin t − 40 x − 20 ẋ`, `F_y = 10 cos 0.7t − 40 y − 20 ẏ` N.
    fn exercise_input(&self, t: f64, q: &SVector<f64, 4>, qd: &SVector<f64, 4>, u: &mut [f64]) {
        u[0] = 10.0 * t.sin() - 40.0 * q[0] - 20.0 * qd[0];
        u[1] = 10.0 * (0.7 * t).cos() - 40.0 * q[1] - 20.0 * qd[1];
    }
}

impl Exercise<3> for GantryCrane2dParams {
    fn exercise_initial(&self) -> State<3> {
        State::new([0.0, 7.0, 0.05], [0.0; 3])
    }
    /// `F_y = 20 kN sin 0.5t − 6 kN/m y − 12 kN·s/m ẏ`;
    /// `F_l = −m_p g cos θ + 200 kN/m (7 m − l) − 100 kN·s/m l̇`.
    fn exercise_input(&self, t: f64, q: &SVector<f64, 3>, qd: &SVector<f64, 3>, u: &mut [f64]) {
        let w = self.payload_mass_kg * self.gravity_m_s2;
        u[0] = 20e3 * (0.5 * t).sin() - 6e3 * q[0] - 12e3 * qd[0];
        u[1] = -w * q[2].cos() + 200e3 * (7.0 - q[1]) - 100e3 * qd[1];
    }
}

impl Exercise<4> for GantryCrane3dParams {
    fn exercise_initial(&self) -> State<4> {
        State::new([0.0, 10.0, -0.1, 0.0], [0.0; 4])
    }
    /// `F_y = 20 kN sin 0.5t − 6 kN/m y − 12 kN·s/m ẏ`;
    /// `F_l = −m_p g cos θ cos δ + 200 kN/m (10 m − l) − 100 kN·s/m l̇`; `F_δ = 0`.
    fn exercise_input(&self, t: f64, q: &SVector<f64, 4>, qd: &SVector<f64, 4>, u: &mut [f64]) {
        let w = self.payload_mass_kg * self.gravity_m_s2;
        u[0] = 20e3 * (0.5 * t).sin() - 6e3 * q[0] - 12e3 * qd[0];
        u[1] = -w * q[3].cos() * q[2].cos() + 200e3 * (10.0 - q[1]) - 100e3 * qd[1];
        u[2] = 0.0;
    }
}

impl Exercise<3> for BoomCrane2dParams {
    fn exercise_initial(&self) -> State<3> {
        State::new([std::f64::consts::FRAC_PI_4, 1.0, 0.1], [0.0; 3])
    }
    /// `τ_β = (M_b/2 + m_p) g L_b cos β + 200 (π/4 − β) − 40 β̇` N·m;
    /// `F_l = −m_p g cos θ + 50 (1 m − l) − 10 l̇` N.
    fn exercise_input(&self, _t: f64, q: &SVector<f64, 3>, qd: &SVector<f64, 3>, u: &mut [f64]) {
        let g = self.gravity_m_s2;
        let ff = (0.5 * self.boom_mass_kg + self.payload_mass_kg) * g * self.boom_length_m;
        u[0] = ff * q[0].cos() + 200.0 * (std::f64::consts::FRAC_PI_4 - q[0]) - 40.0 * qd[0];
        u[1] = -self.payload_mass_kg * g * q[2].cos() + 50.0 * (1.0 - q[1]) - 10.0 * qd[1];
    }
}

impl Exercise<5> for BoomCrane3dParams {
    fn exercise_initial(&self) -> State<5> {
        State::new([0.0, 0.5, 10.0, 0.0, 0.0], [0.0; 5])
    }
    /// Gravity feed-forward (the printed `G2`, `G3`, checked against the
    /// derivation) with a PD hold on luff and rope, and a 1 kN·m slew torque:
    /// `τ_α = 1 kN·m`;
    /// `τ_β = m_p g L_b cos β + 2 MN·m/rad (0.5 − β) − 0.4 MN·m·s/rad β̇`;
    /// `F_l = −m_p g cos θ1 cos θ2 + 5 kN/m (10 m − l) − 1 kN·s/m l̇`.
    /// The rope gains are small because hauling the rope mostly turns the
    /// light boom (`(M⁻¹)_ll ≈ 1/60 kg⁻¹` at this pose), not the payload.
    fn exercise_input(&self, _t: f64, q: &SVector<f64, 5>, qd: &SVector<f64, 5>, u: &mut [f64]) {
        let w = self.payload_mass_kg * self.gravity_m_s2;
        u[0] = 1e3;
        u[1] = w * self.boom_length_m * q[1].cos() + 2e6 * (0.5 - q[1]) - 0.4e6 * qd[1];
        u[2] = -w * q[3].cos() * q[4].cos() + 5e3 * (10.0 - q[2]) - 1e3 * qd[2];
    }
}
