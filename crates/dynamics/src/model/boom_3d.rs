//! Offshore 3-D boom crane of Sec. 3.4.2: `q = [α, β, l, θ1, θ2]` (slew,
//! luff, rope length, tangential and radial sway in the crane-base frame),
//! the crane base `{0}` at `p_B^0` on a vessel that heaves, rolls and
//! pitches (`T_G^0 = T_G^B T_B^0`).
//!
//! Kinematics as printed, in the base frame `{0}` (axes parallel to the
//! vessel frame): boom tip `p2 = [L_b cα cβ, L_b sα cβ, h_t + L_b sβ]`,
//! payload `p3 = p2 + l [−sα sθ1 cθ2 + cα sθ2, cα sθ1 cθ2 + sα sθ2, −cθ1 cθ2]`.
//!
//! Inertias on the moving vessel. The printed (3.17) is for a fixed base and
//! gives the tower `½ J_α α̇²` and the boom `½ J_β β̇²` (its `m11` holds
//! `J_α` alone, so the boom's own slewing inertia is lumped into `J_α`).
//! We keep exactly those two inertias and let the vessel's rotation reach
//! them as rigid-body rotation does: the tower turns with angular velocity
//! `ω_V + α̇ ẑ_0` and stores `½ J_α (ω · ẑ_0)²`; the boom turns with
//! `ω_V + α̇ ẑ_0 + β̇ n̂` (luff axis `n̂ = [sα, −cα, 0]`) and stores
//! `½ J_β (ω · n̂)²`. Both are rigid bodies with inertia tensors
//! `diag(0, 0, J_α)` and `diag(0, J_β, 0)` in their own frames; the moments
//! about other axes only add vessel-driven terms independent of `q` for an
//! axisymmetric tower, and are not given by the thesis for the boom. On a
//! still vessel this is exactly the printed model.

use nalgebra::{Matrix3, SVector, Vector3};
use num_dual::DualNum;
use serde::{Deserialize, Serialize};

use super::{coord, finite, non_negative, positive, rot_z, v3, Actuator, Bodies};
use super::{Coordinate, CoordinateKind, CraneModel, VesselCoupling, MAX_POINTS, MAX_ROTORS};
use crate::error::ParamError;

/// Parameters of the 3-D offshore boom (thesis Sec. 6.3.2 values by default).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BoomCrane3dParams {
    /// J_α: inertia of the tower (and slewing boom) about the slew axis, kg·m².
    pub tower_inertia_kg_m2: f64,
    /// J_β: inertia of the boom about its luff axis, kg·m².
    pub boom_inertia_kg_m2: f64,
    /// m_p, kg.
    pub payload_mass_kg: f64,
    /// h_t: height of the luff joint above the crane base, m.
    pub tower_height_m: f64,
    /// L_b, m.
    pub boom_length_m: f64,
    /// p_B^0: crane base in the vessel frame, m.
    pub base_position_m: [f64; 3],
    /// g, m/s².
    pub gravity_m_s2: f64,
}

impl Default for BoomCrane3dParams {
    /// Sec. 6.3.2: J_α = 120e3, J_β = 20e3 kg·m², m = 10e3 kg, h_t = 10 m,
    /// L_b = 21 m, p_b = [20, 0, 10] m, g = 9.8065.
    fn default() -> Self {
        Self {
            tower_inertia_kg_m2: 120.0e3,
            boom_inertia_kg_m2: 20.0e3,
            payload_mass_kg: 10.0e3,
            tower_height_m: 10.0,
            boom_length_m: 21.0,
            base_position_m: [20.0, 0.0, 10.0],
            gravity_m_s2: 9.8065,
        }
    }
}

impl CraneModel<5> for BoomCrane3dParams {
    const KIND: &'static str = "boom_3d";
    const COORDINATES: [Coordinate; 5] = [
        coord("alpha", "rad", CoordinateKind::Free, true),
        coord("beta", "rad", CoordinateKind::Free, true),
        coord("l", "m", CoordinateKind::RopeLength, true),
        coord("theta1", "rad", CoordinateKind::SwingAngle, false),
        coord("theta2", "rad", CoordinateKind::SwingAngle, false),
    ];
    const ACTUATORS: &'static [Actuator] = &[
        Actuator {
            name: "torque_alpha",
            unit: "N·m",
        },
        Actuator {
            name: "torque_beta",
            unit: "N·m",
        },
        Actuator {
            name: "force_l",
            unit: "N",
        },
    ];
    const VESSEL: VesselCoupling = VesselCoupling::Full;
    const POINTS: usize = 1;
    const ROTORS: usize = 2;
    const PAYLOAD: usize = 0;

    fn validate(&self) -> Result<(), ParamError> {
        positive("tower_inertia_kg_m2", self.tower_inertia_kg_m2)?;
        positive("boom_inertia_kg_m2", self.boom_inertia_kg_m2)?;
        positive("payload_mass_kg", self.payload_mass_kg)?;
        non_negative("tower_height_m", self.tower_height_m)?;
        positive("boom_length_m", self.boom_length_m)?;
        for (i, v) in self.base_position_m.iter().enumerate() {
            finite(
                [
                    "base_position_m[0]",
                    "base_position_m[1]",
                    "base_position_m[2]",
                ][i],
                *v,
            )?;
        }
        positive("gravity_m_s2", self.gravity_m_s2)
    }

    fn point_masses(&self) -> [f64; MAX_POINTS] {
        [self.payload_mass_kg, 0.0, 0.0]
    }

    fn rotor_inertias(&self) -> [Vector3<f64>; MAX_ROTORS] {
        [
            Vector3::new(0.0, 0.0, self.tower_inertia_kg_m2),
            Vector3::new(0.0, self.boom_inertia_kg_m2, 0.0),
        ]
    }

    payload_and_gravity!();

    fn kinematics<S: DualNum<f64> + Copy>(&self, q: &SVector<S, 5>, out: &mut Bodies<S>) {
        let (alpha, beta, l, t1, t2) = (q[0], q[1], q[2], q[3], q[4]);
        let (sa, ca) = alpha.sin_cos();
        let (sb, cb) = beta.sin_cos();
        let (s1, c1) = t1.sin_cos();
        let (s2, c2) = t2.sin_cos();
        let [bx, by, bz] = self.base_position_m;
        let lb = self.boom_length_m;
        let boom_dir = v3(ca * cb, sa * cb, sb);
        let tip = v3(S::from(bx), S::from(by), S::from(bz + self.tower_height_m))
            + boom_dir.map(|c| c * lb);
        let rope = v3(ca * s2 - sa * s1 * c2, sa * s2 + ca * s1 * c2, -(c1 * c2));
        out.points[0].in_vessel = tip + rope.map(|c| c * l);
        out.rotors[0].in_vessel = rot_z(alpha);
        // Boom frame Rz(α) Ry(−β): x along the boom, y the luff axis.
        let z = S::zero();
        out.rotors[1].in_vessel =
            Matrix3::new(ca * cb, -sa, -(ca * sb), sa * cb, ca, -(sa * sb), sb, z, cb);
        out.suspension.in_vessel = tip;
        out.radial_in_vessel = boom_dir;
    }
}
