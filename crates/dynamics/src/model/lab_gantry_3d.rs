//! Laboratory 3-D overhead gantry crane of Sec. 4.5.4: `q = [x, y, θx, θy]`,
//! fixed rope, on the laboratory floor.
//!
//! Kinematics: the mass `M_x` moves with `x` only (girder and cart), the
//! mass `M_y` with `y` only (cart), as the thesis's `M(q)` implies
//! (`m11 = M_x + m_p`, `m22 = M_y + m_p`); they are two translating masses,
//! not one physical point. Payload at
//! `[x + l sin θx cos θy, y + l sin θy, −l cos θx cos θy]`.

use nalgebra::{SVector, Vector3};
use num_dual::DualNum;
use serde::{Deserialize, Serialize};

use super::{coord, positive, v3, Actuator, Bodies, Coordinate, CoordinateKind, CraneModel};
use super::{VesselCoupling, MAX_POINTS};
use crate::error::ParamError;

/// Parameters of the 3-D overhead gantry (thesis values by default).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LabGantry3dParams {
    /// M_x: mass moved by the X drive (girder and cart), kg.
    pub x_moving_mass_kg: f64,
    /// M_y: mass moved by the Y drive (cart), kg.
    pub y_moving_mass_kg: f64,
    /// m_p, kg.
    pub payload_mass_kg: f64,
    /// l, m (fixed).
    pub rope_length_m: f64,
    /// g, m/s².
    pub gravity_m_s2: f64,
}

impl Default for LabGantry3dParams {
    /// Sec. 4.5.4: M_x = 7.46, M_y = 6.4, m_p = 0.73 kg, l = 0.7 m, g = 9.8065.
    fn default() -> Self {
        Self {
            x_moving_mass_kg: 7.46,
            y_moving_mass_kg: 6.4,
            payload_mass_kg: 0.73,
            rope_length_m: 0.7,
            gravity_m_s2: 9.8065,
        }
    }
}

impl CraneModel<4> for LabGantry3dParams {
    const KIND: &'static str = "lab_gantry_3d";
    const COORDINATES: [Coordinate; 4] = [
        coord("x", "m", CoordinateKind::Free, true),
        coord("y", "m", CoordinateKind::Free, true),
        coord("theta_x", "rad", CoordinateKind::SwingAngle, false),
        coord("theta_y", "rad", CoordinateKind::SwingAngle, false),
    ];
    const ACTUATORS: &'static [Actuator] = &[
        Actuator {
            name: "force_x",
            unit: "N",
        },
        Actuator {
            name: "force_y",
            unit: "N",
        },
    ];
    const VESSEL: VesselCoupling = VesselCoupling::FixedBase;
    const POINTS: usize = 3;
    const ROTORS: usize = 0;
    const PAYLOAD: usize = 2;

    fn validate(&self) -> Result<(), ParamError> {
        positive("x_moving_mass_kg", self.x_moving_mass_kg)?;
        positive("y_moving_mass_kg", self.y_moving_mass_kg)?;
        positive("payload_mass_kg", self.payload_mass_kg)?;
        positive("rope_length_m", self.rope_length_m)?;
        positive("gravity_m_s2", self.gravity_m_s2)
    }

    fn point_masses(&self) -> [f64; MAX_POINTS] {
        [
            self.x_moving_mass_kg,
            self.y_moving_mass_kg,
            self.payload_mass_kg,
        ]
    }

    payload_and_gravity!();

    fn kinematics<S: DualNum<f64> + Copy>(&self, q: &SVector<S, 4>, out: &mut Bodies<S>) {
        let (x, y, tx, ty) = (q[0], q[1], q[2], q[3]);
        let l = self.rope_length_m;
        let z = S::zero();
        let (sx, cx) = tx.sin_cos();
        let (sy, cy) = ty.sin_cos();
        out.points[0].in_vessel = v3(x, z, z);
        out.points[1].in_vessel = v3(z, y, z);
        out.points[2].in_vessel = v3(x + sx * cy * l, y + sy * l, -(cx * cy) * l);
        out.suspension.in_vessel = v3(x, y, z);
        out.radial_in_vessel = Vector3::new(S::one(), z, z);
    }
}
