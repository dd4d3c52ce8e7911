//! Offshore 2-D gantry crane of Sec. 3.3.1: `q = [y, l, θ]` (cart position,
//! rope length, swing angle measured in the vessel frame), on a vessel that
//! heaves (`ζ`) and rolls (`φ`).
//!
//! The thesis writes the positions in a ground plane whose horizontal axis
//! `h` gives `p_c = [(y+d)cos φ + h_t sin φ, −(y+d) sin φ + h_t cos φ + ζ]`.
//! That is exactly the vessel-frame point `[0, −(y+d), h_t]` placed by our
//! `R_WV = Rx(roll)`: the crane's horizontal axis points to starboard
//! (`−y_V`), and the thesis's `φ` is our `roll_rad`. The payload hangs at
//! `p_c + l · R_WV [0, −sin θ, −cos θ]`, so `θ − φ` is its ground-frame swing.

use nalgebra::SVector;
use num_dual::DualNum;
use serde::{Deserialize, Serialize};

use super::{coord, non_negative, positive, v3, Actuator, Bodies, Coordinate, CoordinateKind};
use super::{finite, CraneModel, VesselCoupling, MAX_POINTS};
use crate::error::ParamError;

/// Parameters of the 2-D offshore gantry (thesis Sec. 5.3.4 values by default).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GantryCrane2dParams {
    /// m_c, kg.
    pub cart_mass_kg: f64,
    /// m_p, kg.
    pub payload_mass_kg: f64,
    /// h_t: height of the cart rail above the vessel origin O_B, m.
    pub cart_height_m: f64,
    /// d_y: distance of the cart's starting point from the z_B axis, m.
    pub cart_start_offset_m: f64,
    /// g, m/s².
    pub gravity_m_s2: f64,
}

impl Default for GantryCrane2dParams {
    /// Sec. 5.3.4: m_c = 6000 kg, m_p = 20000 kg, h_t = 15 m, d = 5 m, g = 9.81.
    fn default() -> Self {
        Self {
            cart_mass_kg: 6.0e3,
            payload_mass_kg: 20.0e3,
            cart_height_m: 15.0,
            cart_start_offset_m: 5.0,
            gravity_m_s2: 9.81,
        }
    }
}

impl CraneModel<3> for GantryCrane2dParams {
    const KIND: &'static str = "gantry_2d";
    const COORDINATES: [Coordinate; 3] = [
        coord("y", "m", CoordinateKind::Free, true),
        coord("l", "m", CoordinateKind::RopeLength, true),
        coord("theta", "rad", CoordinateKind::SwingAngle, false),
    ];
    const ACTUATORS: &'static [Actuator] = &[
        Actuator {
            name: "force_y",
            unit: "N",
        },
        Actuator {
            name: "force_l",
            unit: "N",
        },
    ];
    const VESSEL: VesselCoupling = VesselCoupling::TransversePlane;
    const POINTS: usize = 2;
    const ROTORS: usize = 0;
    const PAYLOAD: usize = 1;

    fn validate(&self) -> Result<(), ParamError> {
        positive("cart_mass_kg", self.cart_mass_kg)?;
        positive("payload_mass_kg", self.payload_mass_kg)?;
        non_negative("cart_height_m", self.cart_height_m)?;
        finite("cart_start_offset_m", self.cart_start_offset_m)?;
        positive("gravity_m_s2", self.gravity_m_s2)
    }

    fn point_masses(&self) -> [f64; MAX_POINTS] {
        [self.cart_mass_kg, self.payload_mass_kg, 0.0]
    }

    payload_and_gravity!();

    fn kinematics<S: DualNum<f64> + Copy>(&self, q: &SVector<S, 3>, out: &mut Bodies<S>) {
        let (y, l, theta) = (q[0], q[1], q[2]);
        let z = S::zero();
        let (s, c) = theta.sin_cos();
        let cart = v3(
            z,
            -(y + self.cart_start_offset_m),
            S::from(self.cart_height_m),
        );
        out.points[0].in_vessel = cart;
        out.points[1].in_vessel = cart + v3(z, -(l * s), -(l * c));
        out.suspension.in_vessel = cart;
        out.radial_in_vessel = v3(z, -S::one(), z);
    }
}
