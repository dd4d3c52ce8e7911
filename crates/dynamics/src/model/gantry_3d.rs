//! Offshore 3-D gantry crane of Sec. 3.3.2: `q = [y, l, δ, θ]` (cart
//! position along the girder, rope length, lateral and longitudinal sway),
//! on a vessel that heaves (`ζ`), rolls (`φ`) and pitches (`ψ`, called
//! yaw/pitch in the thesis; its `Ry(ψ)` is our pitch).
//!
//! Kinematics as printed: the cart is the vessel-frame point `[x, y, h_t]`
//! (`x` the girder position, a parameter); the rope direction is given in
//! the ground frame, so the payload is
//! `p_c + l [−cos θ sin δ, sin θ, −cos θ cos δ]` in `W`: both sway angles
//! are ground-frame angles.
//!
//! Inputs `u = [F_y, F_l, F_δ]`: the lateral sway is driven by two auxiliary
//! ropes whose tensions `F_δ0 ± F_δ` act at lever arms `d1`, `d2`, giving
//! `τ_δ = (d1 − d2) F_δ0 + (d1 + d2) F_δ` with
//! `d1,2 = b l cos(ψ−δ) / sqrt((b−a)² + l² ± 2 l (b−a) sin(ψ−δ))`.

use nalgebra::{SMatrix, SVector};
use num_dual::DualNum;
use serde::{Deserialize, Serialize};

use super::{coord, finite, non_negative, positive, v3, Actuator, Bodies, Coordinate};
use super::{CoordinateKind, CraneModel, VesselCoupling, MAX_POINTS};
use crate::error::ParamError;

/// Parameters of the 3-D offshore gantry (thesis Sec. 6.3.1 values by default).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GantryCrane3dParams {
    /// m_c, kg.
    pub cart_mass_kg: f64,
    /// m_p, kg.
    pub payload_mass_kg: f64,
    /// h_t: crane height above the vessel origin, m.
    pub cart_height_m: f64,
    /// x: position of the girder along the vessel's x axis, m.
    pub girder_position_m: f64,
    /// a: spreader-centre distance of the auxiliary ropes, m.
    pub spreader_half_width_m: f64,
    /// b: pulley distance of the auxiliary ropes, m (b ≠ a).
    pub pulley_half_width_m: f64,
    /// F_δ0: initial tension in each auxiliary rope, N.
    pub auxiliary_rope_pretension_n: f64,
    /// g, m/s².
    pub gravity_m_s2: f64,
}

impl Default for GantryCrane3dParams {
    /// Sec. 6.3.1: m_c = 6000, m_p = 20000 kg, h_t = 10 m, x = 5 m, a = 0.5 m,
    /// b = 4 m, F_δ0 = 8000 N, g = 9.81.
    fn default() -> Self {
        Self {
            cart_mass_kg: 6000.0,
            payload_mass_kg: 20000.0,
            cart_height_m: 10.0,
            girder_position_m: 5.0,
            spreader_half_width_m: 0.5,
            pulley_half_width_m: 4.0,
            auxiliary_rope_pretension_n: 8000.0,
            gravity_m_s2: 9.81,
        }
    }
}

impl GantryCrane3dParams {
    /// Lever arms `(d1, d2)` of the auxiliary ropes at rope length `l`,
    /// sway `δ` and vessel pitch `ψ`.
    pub fn lever_arms<S: DualNum<f64> + Copy>(&self, l: S, delta: S, pitch: S) -> (S, S) {
        let (a, b) = (self.spreader_half_width_m, self.pulley_half_width_m);
        let (s, c) = (pitch - delta).sin_cos();
        let num = l * c * b;
        let base = l * l + (b - a) * (b - a);
        let cross = l * s * (2.0 * (b - a));
        (num / (base + cross).sqrt(), num / (base - cross).sqrt())
    }
}

impl CraneModel<4> for GantryCrane3dParams {
    const KIND: &'static str = "gantry_3d";
    const COORDINATES: [Coordinate; 4] = [
        coord("y", "m", CoordinateKind::Free, true),
        coord("l", "m", CoordinateKind::RopeLength, true),
        coord("delta", "rad", CoordinateKind::SwingAngle, true),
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
        Actuator {
            name: "force_delta",
            unit: "N",
        },
    ];
    const VESSEL: VesselCoupling = VesselCoupling::Full;
    const POINTS: usize = 2;
    const ROTORS: usize = 0;
    const PAYLOAD: usize = 1;

    fn validate(&self) -> Result<(), ParamError> {
        positive("cart_mass_kg", self.cart_mass_kg)?;
        positive("payload_mass_kg", self.payload_mass_kg)?;
        non_negative("cart_height_m", self.cart_height_m)?;
        finite("girder_position_m", self.girder_position_m)?;
        non_negative("spreader_half_width_m", self.spreader_half_width_m)?;
        positive("pulley_half_width_m", self.pulley_half_width_m)?;
        if self.pulley_half_width_m == self.spreader_half_width_m {
            return Err(ParamError::new(
                "pulley_half_width_m",
                "must differ from spreader_half_width_m (the auxiliary ropes would have no lever arm)",
            ));
        }
        non_negative(
            "auxiliary_rope_pretension_n",
            self.auxiliary_rope_pretension_n,
        )?;
        positive("gravity_m_s2", self.gravity_m_s2)
    }

    fn point_masses(&self) -> [f64; MAX_POINTS] {
        [self.cart_mass_kg, self.payload_mass_kg, 0.0]
    }

    payload_and_gravity!();

    fn kinematics<S: DualNum<f64> + Copy>(&self, q: &SVector<S, 4>, out: &mut Bodies<S>) {
        let (y, l, delta, theta) = (q[0], q[1], q[2], q[3]);
        let z = S::zero();
        let (sd, cd) = delta.sin_cos();
        let (st, ct) = theta.sin_cos();
        let cart = v3(
            S::from(self.girder_position_m),
            y,
            S::from(self.cart_height_m),
        );
        out.points[0].in_vessel = cart;
        out.points[1].in_vessel = cart;
        out.points[1].in_world = v3(-(l * ct * sd), l * st, -(l * ct * cd));
        out.suspension.in_vessel = cart;
        out.radial_in_vessel = v3(z, S::one(), z);
    }

    fn input_map<S: DualNum<f64> + Copy>(
        &self,
        q: &SVector<S, 4>,
        vessel_pose: &[S; 6],
    ) -> (SMatrix<S, 4, 4>, SVector<S, 4>) {
        let (d1, d2) = self.lever_arms(q[1], q[2], vessel_pose[4]);
        let mut e = SMatrix::<S, 4, 4>::from_element(S::zero());
        e[(0, 0)] = S::one();
        e[(1, 1)] = S::one();
        e[(2, 2)] = d1 + d2;
        let mut e0 = SVector::<S, 4>::from_element(S::zero());
        e0[2] = (d1 - d2) * self.auxiliary_rope_pretension_n;
        (e, e0)
    }
}
