//! Offshore 2-D boom crane of Sec. 3.4.1: `q = [β, l, θ]` (luff angle, rope
//! length, swing angle in the vessel frame), the boom a uniform rod of mass
//! `M_b` and length `L_b` hinged at height `h_t`.
//!
//! Same plane and roll convention as the 2-D gantry (horizontal axis to
//! starboard, thesis `φ` = our roll). A point at distance `s` along the boom
//! is at `[0, −s cos β, h_t + s sin β]` in the vessel frame.
//!
//! The rod: its kinetic energy `½ (M_b/L_b) ∫ |ṗ(s)|² ds` and potential
//! energy are integrals of polynomials of degree ≤ 2 in `s` (`ṗ` is linear
//! in `s`), so they are reproduced exactly by any point masses with the
//! rod's zeroth, first and second moments: `M_b/4` at the hinge and
//! `3M_b/4` at `s = 2L_b/3` (moments `M_b`, `M_b L_b/2`, `M_b L_b²/3`). This
//! holds on the moving vessel too, and fixes the thesis's undefined `J_b`
//! as `M_b L_b² / 3`.

use nalgebra::SVector;
use num_dual::DualNum;
use serde::{Deserialize, Serialize};

use super::{coord, non_negative, positive, v3, Actuator, Bodies, Coordinate, CoordinateKind};
use super::{CraneModel, VesselCoupling, MAX_POINTS};
use crate::error::ParamError;

/// Parameters of the 2-D offshore boom (thesis Sec. 5.4.3 values by default).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BoomCrane2dParams {
    /// M_b: boom mass, kg (uniform rod).
    pub boom_mass_kg: f64,
    /// m_p, kg.
    pub payload_mass_kg: f64,
    /// L_b, m.
    pub boom_length_m: f64,
    /// h_t: height of the boom hinge above the vessel origin, m.
    pub tower_height_m: f64,
    /// g, m/s².
    pub gravity_m_s2: f64,
}

impl Default for BoomCrane2dParams {
    /// Sec. 5.4.3: M_b = 4 kg, m_p = 1 kg, L_b = 4 m, h_t = 1 m, g = 9.81.
    fn default() -> Self {
        Self {
            boom_mass_kg: 4.0,
            payload_mass_kg: 1.0,
            boom_length_m: 4.0,
            tower_height_m: 1.0,
            gravity_m_s2: 9.81,
        }
    }
}

impl BoomCrane2dParams {
    /// `J_b = M_b L_b² / 3`, the rod's moment of inertia about its hinge.
    pub fn boom_inertia_kg_m2(&self) -> f64 {
        self.boom_mass_kg * self.boom_length_m * self.boom_length_m / 3.0
    }
}

impl CraneModel<3> for BoomCrane2dParams {
    const KIND: &'static str = "boom_2d";
    const COORDINATES: [Coordinate; 3] = [
        coord("beta", "rad", CoordinateKind::Free, true),
        coord("l", "m", CoordinateKind::RopeLength, true),
        coord("theta", "rad", CoordinateKind::SwingAngle, false),
    ];
    const ACTUATORS: &'static [Actuator] = &[
        Actuator {
            name: "torque_beta",
            unit: "N·m",
        },
        Actuator {
            name: "force_l",
            unit: "N",
        },
    ];
    const VESSEL: VesselCoupling = VesselCoupling::TransversePlane;
    const POINTS: usize = 3;
    const ROTORS: usize = 0;
    const PAYLOAD: usize = 2;

    fn validate(&self) -> Result<(), ParamError> {
        positive("boom_mass_kg", self.boom_mass_kg)?;
        positive("payload_mass_kg", self.payload_mass_kg)?;
        positive("boom_length_m", self.boom_length_m)?;
        non_negative("tower_height_m", self.tower_height_m)?;
        positive("gravity_m_s2", self.gravity_m_s2)
    }

    fn point_masses(&self) -> [f64; MAX_POINTS] {
        [
            0.25 * self.boom_mass_kg,
            0.75 * self.boom_mass_kg,
            self.payload_mass_kg,
        ]
    }

    payload_and_gravity!();

    fn kinematics<S: DualNum<f64> + Copy>(&self, q: &SVector<S, 3>, out: &mut Bodies<S>) {
        let (beta, l, theta) = (q[0], q[1], q[2]);
        let z = S::zero();
        let (sb, cb) = beta.sin_cos();
        let (st, ct) = theta.sin_cos();
        let lb = self.boom_length_m;
        let hinge = v3(z, z, S::from(self.tower_height_m));
        let along = |s: f64| hinge + v3(z, -(cb * s), sb * s);
        let tip = along(lb);
        out.points[0].in_vessel = hinge;
        out.points[1].in_vessel = along(2.0 * lb / 3.0);
        out.points[2].in_vessel = tip + v3(z, -(l * st), -(l * ct));
        out.suspension.in_vessel = tip;
        out.radial_in_vessel = v3(z, -S::one(), z);
    }
}
