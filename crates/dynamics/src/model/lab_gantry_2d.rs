//! Laboratory 2-D gantry crane of Sec. 4.4.4, eq. (4.28): `q = [x, φ]`,
//! trolley position and rope swing, fixed rope, on the laboratory floor.
//!
//! Kinematics: trolley at `[x, 0, 0]`, payload at
//! `[x + l sin φ, 0, −l cos φ]`.

use nalgebra::{SVector, Vector3};
use num_dual::DualNum;
use serde::{Deserialize, Serialize};

use super::{coord, positive, v3, Actuator, Bodies, Coordinate, CoordinateKind, CraneModel};
use super::{VesselCoupling, MAX_POINTS};
use crate::error::ParamError;

/// Parameters of the UTS laboratory gantry (thesis values by default).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LabGantry2dParams {
    /// M, kg.
    pub trolley_mass_kg: f64,
    /// m, kg.
    pub payload_mass_kg: f64,
    /// l, m (fixed).
    pub rope_length_m: f64,
    /// g0, m/s².
    pub gravity_m_s2: f64,
}

impl Default for LabGantry2dParams {
    /// Sec. 4.4.4: M = 2.70 kg, m = 2.24 kg, l = 0.795 m, g0 = 9.8065 m/s².
    fn default() -> Self {
        Self {
            trolley_mass_kg: 2.70,
            payload_mass_kg: 2.24,
            rope_length_m: 0.795,
            gravity_m_s2: 9.8065,
        }
    }
}

impl CraneModel<2> for LabGantry2dParams {
    const KIND: &'static str = "lab_gantry_2d";
    const COORDINATES: [Coordinate; 2] = [
        coord("x", "m", CoordinateKind::Free, true),
        coord("phi", "rad", CoordinateKind::SwingAngle, false),
    ];
    const ACTUATORS: &'static [Actuator] = &[Actuator {
        name: "force_x",
        unit: "N",
    }];
    const VESSEL: VesselCoupling = VesselCoupling::FixedBase;
    const POINTS: usize = 2;
    const ROTORS: usize = 0;
    const PAYLOAD: usize = 1;

    fn validate(&self) -> Result<(), ParamError> {
        positive("trolley_mass_kg", self.trolley_mass_kg)?;
        positive("payload_mass_kg", self.payload_mass_kg)?;
        positive("rope_length_m", self.rope_length_m)?;
        positive("gravity_m_s2", self.gravity_m_s2)
    }

    fn point_masses(&self) -> [f64; MAX_POINTS] {
        [self.trolley_mass_kg, self.payload_mass_kg, 0.0]
    }

    payload_and_gravity!();

    fn kinematics<S: DualNum<f64> + Copy>(&self, q: &SVector<S, 2>, out: &mut Bodies<S>) {
        let (x, phi) = (q[0], q[1]);
        let l = self.rope_length_m;
        let z = S::zero();
        let (s, c) = phi.sin_cos();
        let trolley = v3(x, z, z);
        out.points[0].in_vessel = trolley;
        out.points[1].in_vessel = v3(x + s * l, z, -c * l);
        out.suspension.in_vessel = trolley;
        out.radial_in_vessel = Vector3::new(S::one(), z, z);
    }
}
