//! The vessel under the crane: a 6-DOF pose with its first and second time
//! derivatives, and the motion sources that produce it.
//!
//! Frames: `W` is the ground (world) frame, right-handed with `x` forward
//! (the vessel's heading at rest), `y` to port and `z` up, gravity along
//! `-z`. `V` is the vessel frame fixed to the hull at the vessel's reference
//! point. The pose places `V` in `W`:
//!
//! `p_W = r_WV + R_WV p_V`, with `r_WV = [surge, sway, heave]` and
//! `R_WV = Rz(yaw) · Ry(pitch) · Rx(roll)`.
//!
//! With `yaw = 0` this is exactly the thesis's `T_G^B` of Sec. 3.3.2 and
//! 3.4.2 (`Ry(ψ) Rx(φ)` plus heave `ζ`), so the thesis's roll `φ` is our
//! `roll_rad`, its pitch `ψ` our `pitch_rad` and its heave `ζ` our
//! `heave_m`. Rates are time derivatives of these coordinates (Euler-angle
//! rates, not body rates), so synthetic seas can give them analytically.

use nalgebra::{Matrix3, Vector3};
use num_dual::{Dual2, DualNum};
use serde::{Deserialize, Serialize};

/// Six rigid-body coordinates of the vessel (or their rates, or their
/// accelerations): translations in metres, rotations in radians.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Pose6 {
    pub surge: f64,
    pub sway: f64,
    pub heave: f64,
    pub roll: f64,
    pub pitch: f64,
    pub yaw: f64,
}

impl Pose6 {
    pub const ZERO: Pose6 = Pose6 {
        surge: 0.0,
        sway: 0.0,
        heave: 0.0,
        roll: 0.0,
        pitch: 0.0,
        yaw: 0.0,
    };

    /// Components in the order surge, sway, heave, roll, pitch, yaw.
    pub fn to_array(&self) -> [f64; 6] {
        [
            self.surge, self.sway, self.heave, self.roll, self.pitch, self.yaw,
        ]
    }

    pub fn from_array(a: [f64; 6]) -> Self {
        Self {
            surge: a[0],
            sway: a[1],
            heave: a[2],
            roll: a[3],
            pitch: a[4],
            yaw: a[5],
        }
    }

    pub fn is_zero(&self) -> bool {
        self.to_array().iter().all(|v| *v == 0.0)
    }

    pub fn is_finite(&self) -> bool {
        self.to_array().iter().all(|v| v.is_finite())
    }
}

/// The vessel at one instant: pose, its rate and its acceleration.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VesselState {
    /// Surge, sway, heave in m; roll, pitch, yaw in rad.
    pub pose: Pose6,
    /// Time derivative of `pose` (m/s, rad/s).
    pub rate: Pose6,
    /// Second time derivative of `pose` (m/s², rad/s²).
    pub acceleration: Pose6,
}

impl VesselState {
    /// A vessel at rest at the origin.
    pub const STILL: VesselState = VesselState {
        pose: Pose6::ZERO,
        rate: Pose6::ZERO,
        acceleration: Pose6::ZERO,
    };

    pub fn is_still(&self) -> bool {
        self.pose.is_zero() && self.rate.is_zero() && self.acceleration.is_zero()
    }

    pub fn is_finite(&self) -> bool {
        self.pose.is_finite() && self.rate.is_finite() && self.acceleration.is_finite()
    }

    /// Keeps only the motion in the vessel's transverse plane (sway, heave,
    /// roll), the plane in which the 2-D models of the thesis move.
    pub fn transverse_plane(&self) -> VesselState {
        let keep = |p: &Pose6| Pose6 {
            surge: 0.0,
            sway: p.sway,
            heave: p.heave,
            roll: p.roll,
            pitch: 0.0,
            yaw: 0.0,
        };
        VesselState {
            pose: keep(&self.pose),
            rate: keep(&self.rate),
            acceleration: keep(&self.acceleration),
        }
    }
}

/// The vessel pose as numbers of a generic scalar type, ready to place
/// vessel-frame points in the world.
#[derive(Debug, Clone, Copy)]
pub struct Placement<S> {
    pub r_wv: Vector3<S>,
    pub r_wv_rot: Matrix3<S>,
}

/// `Rz(yaw) Ry(pitch) Rx(roll)` in a generic scalar.
pub fn rotation_zyx<S: DualNum<f64> + Copy>(roll: S, pitch: S, yaw: S) -> Matrix3<S> {
    rotation_zyx_masked(roll, pitch, yaw, [false; 3])
}

/// `Rz(yaw) Ry(pitch) Rx(roll)`, taking the angles flagged in `zero` as
/// identically zero (no sin/cos): yaw in every thesis case, pitch for the
/// planar models. The caller must know the angle and all its derivatives
/// vanish — num-dual compares only real parts.
pub fn rotation_zyx_masked<S: DualNum<f64> + Copy>(
    roll: S,
    pitch: S,
    yaw: S,
    zero: [bool; 3],
) -> Matrix3<S> {
    let sc = |a: S, z: bool| {
        if z {
            (S::zero(), S::one())
        } else {
            a.sin_cos()
        }
    };
    let (sr, cr) = sc(roll, zero[0]);
    let (sp, cp) = sc(pitch, zero[1]);
    let (sy, cy) = sc(yaw, zero[2]);
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

impl<S: DualNum<f64> + Copy> Placement<S> {
    /// Placement from the pose.
    pub fn at_instant(pose: &[S; 6]) -> Self {
        Self::at_instant_masked(pose, [false; 3])
    }

    /// Placement with the rotations flagged in `zero` known to vanish
    /// identically (see [`rotation_zyx_masked`]).
    pub fn at_instant_masked(pose: &[S; 6], zero: [bool; 3]) -> Self {
        Placement {
            r_wv: Vector3::new(pose[0], pose[1], pose[2]),
            r_wv_rot: rotation_zyx_masked(pose[3], pose[4], pose[5], zero),
        }
    }
}

/// The pose as second-order jets along time: value, first and second
/// derivative. Evaluating the kinematics on these gives velocities and
/// accelerations of every point.
pub fn pose_jets<S: DualNum<f64> + Copy>(
    pose: &[S; 6],
    rate: &[S; 6],
    acceleration: &[S; 6],
) -> [Dual2<S, f64>; 6] {
    std::array::from_fn(|i| Dual2::new(pose[i], rate[i], acceleration[i]))
}

/// A source of vessel motion: anything that can say the vessel state at a
/// time.
pub trait VesselMotion {
    fn state_at(&self, t: f64) -> VesselState;
}

/// A vessel that does not move (quay, laboratory floor).
#[derive(Debug, Clone, Copy, Default)]
pub struct StillVessel;

impl VesselMotion for StillVessel {
    fn state_at(&self, _t: f64) -> VesselState {
        VesselState::STILL
    }
}

/// One sinusoid `a sin(ω t + φ0)` of a coordinate.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sinusoid {
    /// Amplitude, m or rad.
    pub amplitude: f64,
    /// Angular frequency, rad/s.
    pub angular_frequency_rad_s: f64,
    /// Phase at t = 0, rad.
    #[serde(default)]
    pub phase_rad: f64,
}

impl Sinusoid {
    pub fn new(amplitude: f64, angular_frequency_rad_s: f64, phase_rad: f64) -> Self {
        Self {
            amplitude,
            angular_frequency_rad_s,
            phase_rad,
        }
    }

    /// Value, first and second derivative at `t`.
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let w = self.angular_frequency_rad_s;
        let (s, c) = (w * t + self.phase_rad).sin_cos();
        (
            self.amplitude * s,
            self.amplitude * w * c,
            -self.amplitude * w * w * s,
        )
    }
}

/// Regular waves: a sum of sinusoids per coordinate, as the thesis drives
/// its cranes (`ζ = 0.02 sin 1.25t`, `φ = 7° cos t`, …).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RegularWaves {
    pub surge: Vec<Sinusoid>,
    pub sway: Vec<Sinusoid>,
    pub heave: Vec<Sinusoid>,
    pub roll: Vec<Sinusoid>,
    pub pitch: Vec<Sinusoid>,
    pub yaw: Vec<Sinusoid>,
}

/// Largest roll or pitch a vessel's motion may reach, rad: at a right
/// angle it has capsized (the thesis's harshest case rolls 60°).
pub const MAX_TILT_RAD: f64 = std::f64::consts::FRAC_PI_2;
/// Largest surge, sway or heave excursion, m (extreme seas heave a vessel
/// by about ±15 m).
pub const MAX_EXCURSION_M: f64 = 50.0;
/// Finest wave an RK4 step of `h` may carry: `ω h ≤` this (ten steps per
/// radian of phase).
pub const MAX_PHASE_PER_STEP_RAD: f64 = 0.1;

/// The bound of a degree of freedom's excursion (surge, sway, heave, roll,
/// pitch, yaw) and its unit.
pub fn excursion_bound(dof: usize) -> (f64, &'static str) {
    match dof {
        0..=2 => (MAX_EXCURSION_M, "m"),
        3 | 4 => (MAX_TILT_RAD, "rad"),
        _ => (std::f64::consts::PI, "rad"),
    }
}

/// The names of the six degrees of freedom, in [`VesselPose`] order.
pub const DOF_NAMES: [&str; 6] = ["surge", "sway", "heave", "roll", "pitch", "yaw"];

impl RegularWaves {
    /// Refuses a sea no vessel moves in, or a step too coarse for it: with
    /// the field (`heave[0].angular_frequency_rad_s`) and the reason.
    /// Amplitudes may be negative (the thesis writes `−2 sin t`); the sum
    /// of a coordinate's `|a|` bounds its excursion.
    pub fn validate(&self, step_s: f64) -> Result<(), (String, String)> {
        for (dof, (name, channel)) in DOF_NAMES.iter().zip(self.channels()).enumerate() {
            let mut reach = 0.0;
            for (i, w) in channel.iter().enumerate() {
                let field = |f: &str| format!("{name}[{i}].{f}");
                for (f, v) in [
                    ("amplitude", w.amplitude),
                    ("angular_frequency_rad_s", w.angular_frequency_rad_s),
                    ("phase_rad", w.phase_rad),
                ] {
                    if !v.is_finite() {
                        return Err((field(f), format!("must be finite, got {v}")));
                    }
                }
                let omega = w.angular_frequency_rad_s;
                if omega < 0.0 {
                    return Err((
                        field("angular_frequency_rad_s"),
                        "must not be negative (a phase of π turns the sine)".into(),
                    ));
                }
                if omega * step_s > MAX_PHASE_PER_STEP_RAD {
                    return Err((
                        field("angular_frequency_rad_s"),
                        format!(
                            "{omega} rad/s is not resolved by a step of {step_s} s (at most {} rad/s)",
                            MAX_PHASE_PER_STEP_RAD / step_s
                        ),
                    ));
                }
                reach += w.amplitude.abs();
            }
            let (bound, unit) = excursion_bound(dof);
            if reach > bound {
                return Err((
                    format!("{name}[0].amplitude"),
                    format!(
                        "the {name} amplitudes add up to {reach} {unit}; no vessel moves more than {bound} {unit}"
                    ),
                ));
            }
        }
        Ok(())
    }

    fn channels(&self) -> [&[Sinusoid]; 6] {
        [
            &self.surge,
            &self.sway,
            &self.heave,
            &self.roll,
            &self.pitch,
            &self.yaw,
        ]
    }

    /// The thesis's chapter-6 sea: `ζ = 0.02 sin 1.25t`, `φ = ψ = 0.01 sin 1.25t`.
    pub fn thesis_chapter6_boom() -> Self {
        RegularWaves {
            heave: vec![Sinusoid::new(0.02, 1.25, 0.0)],
            roll: vec![Sinusoid::new(0.01, 1.25, 0.0)],
            pitch: vec![Sinusoid::new(0.01, 1.25, 0.0)],
            ..Default::default()
        }
    }
}

impl VesselMotion for RegularWaves {
    fn state_at(&self, t: f64) -> VesselState {
        let mut p = [0.0; 6];
        let mut v = [0.0; 6];
        let mut a = [0.0; 6];
        for (i, channel) in self.channels().iter().enumerate() {
            for s in channel.iter() {
                let (x, xd, xdd) = s.eval(t);
                p[i] += x;
                v[i] += xd;
                a[i] += xdd;
            }
        }
        VesselState {
            pose: Pose6::from_array(p),
            rate: Pose6::from_array(v),
            acceleration: Pose6::from_array(a),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_matches_thesis_t_g_b_for_zero_yaw() {
        // T_G^B of Sec. 3.4.2, written out as printed.
        let (phi, psi) = (0.3_f64, -0.2_f64);
        let (sf, cf) = phi.sin_cos();
        let (sp, cp) = psi.sin_cos();
        let printed = Matrix3::new(cp, sp * sf, sp * cf, 0.0, cf, -sf, -sp, cp * sf, cp * cf);
        let r = rotation_zyx(phi, psi, 0.0);
        assert!((r - printed).norm() < 1e-15);
    }

    #[test]
    fn sinusoid_derivatives_match_finite_differences() {
        let s = Sinusoid::new(0.7, 1.3, 0.4);
        let h = 1e-5;
        let (x0, v0, a0) = s.eval(2.0);
        let (xp, vp, _) = s.eval(2.0 + h);
        let (xm, vm, _) = s.eval(2.0 - h);
        assert!(((xp - xm) / (2.0 * h) - v0).abs() < 1e-8);
        assert!(((vp - vm) / (2.0 * h) - a0).abs() < 1e-8);
        assert!((x0 - 0.7 * (1.3f64 * 2.0 + 0.4).sin()).abs() < 1e-15);
    }

    #[test]
    fn a_sea_no_vessel_moves_in_is_refused_with_its_field() {
        let ok = |w: RegularWaves| w.validate(1e-3);
        let field = |w: RegularWaves| w.validate(1e-3).unwrap_err().0;
        // The thesis's harshest seas: 60° of roll, heave written `−2 sin t`.
        assert_eq!(
            ok(RegularWaves {
                roll: vec![Sinusoid::new(60f64.to_radians(), 1.0, 0.0)],
                heave: vec![Sinusoid::new(-2.0, 1.0, 0.0)],
                ..Default::default()
            }),
            Ok(())
        );
        // Roll beyond a right angle, summed over the sinusoids.
        let half = Sinusoid::new(0.8, 1.0, 0.0);
        assert_eq!(
            field(RegularWaves {
                roll: vec![half, half],
                ..Default::default()
            }),
            "roll[0].amplitude"
        );
        assert_eq!(
            field(RegularWaves {
                heave: vec![Sinusoid::new(0.1, 1.0, 0.0), Sinusoid::new(1e300, 1.0, 0.0)],
                ..Default::default()
            }),
            "heave[0].amplitude"
        );
        assert_eq!(
            field(RegularWaves {
                pitch: vec![Sinusoid::new(0.01, -1e12, 0.0)],
                ..Default::default()
            }),
            "pitch[0].angular_frequency_rad_s"
        );
        // 200 rad/s is 0.2 rad a step of 1 ms: not resolved; at 0.1 ms it is.
        let fast = RegularWaves {
            heave: vec![Sinusoid::new(0.01, 200.0, 0.0)],
            ..Default::default()
        };
        assert_eq!(field(fast.clone()), "heave[0].angular_frequency_rad_s");
        assert_eq!(fast.validate(1e-4), Ok(()));
        assert_eq!(
            field(RegularWaves {
                surge: vec![Sinusoid::new(0.5, 1.0, f64::NAN)],
                ..Default::default()
            }),
            "surge[0].phase_rad"
        );
    }
}
