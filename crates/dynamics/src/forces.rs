//! Generalised forces besides inertia and gravity: friction, wind drag on
//! the payload, external disturbances.

use crate::lanes::Lanes;
use crate::real::Real;
use serde::{Deserialize, Serialize};

use crate::error::ParamError;

/// How Coulomb friction `P sign(q̇)` is evaluated.
///
/// `sign()` is discontinuous at `q̇ = 0`: a fixed-step integrator then makes
/// the force flip every step around rest (chatter) and injects energy. The
/// smooth law `P tanh(q̇ / v_s)` agrees with `sign` to within 1 % once
/// `|q̇| > 2.65 v_s` and is what the twin uses by default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "law", rename_all = "snake_case", deny_unknown_fields)]
pub enum CoulombLaw {
    /// `P sign(q̇)`, exactly as printed in the thesis.
    Sign,
    /// `P tanh(q̇ / velocity_scale)`; velocity_scale in m/s or rad/s.
    Tanh { velocity_scale: f64 },
}

impl Default for CoulombLaw {
    fn default() -> Self {
        CoulombLaw::Tanh {
            velocity_scale: 1e-2,
        }
    }
}

/// Viscous and Coulomb friction per generalised coordinate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction<const N: usize> {
    /// Viscous coefficients: N·s/m for translations, N·m·s/rad for angles.
    pub viscous: [f64; N],
    /// Coulomb levels: N for translations, N·m for angles.
    pub coulomb: [f64; N],
    pub coulomb_law: CoulombLaw,
}

impl<const N: usize> Default for Friction<N> {
    fn default() -> Self {
        Self::none()
    }
}

impl<const N: usize> Friction<N> {
    pub fn none() -> Self {
        Self {
            viscous: [0.0; N],
            coulomb: [0.0; N],
            coulomb_law: CoulombLaw::default(),
        }
    }

    pub fn validate(&self) -> Result<(), ParamError> {
        for i in 0..N {
            if !(self.viscous[i].is_finite() && self.viscous[i] >= 0.0) {
                return Err(ParamError::new(
                    format!("friction.viscous[{i}]"),
                    format!(
                        "must be a non-negative finite number, got {}",
                        self.viscous[i]
                    ),
                ));
            }
            if !(self.coulomb[i].is_finite() && self.coulomb[i] >= 0.0) {
                return Err(ParamError::new(
                    format!("friction.coulomb[{i}]"),
                    format!(
                        "must be a non-negative finite number, got {}",
                        self.coulomb[i]
                    ),
                ));
            }
            crate::model::within_limit(&format!("friction.viscous[{i}]"), self.viscous[i])?;
            crate::model::within_limit(&format!("friction.coulomb[{i}]"), self.coulomb[i])?;
        }
        if let CoulombLaw::Tanh { velocity_scale } = self.coulomb_law {
            if !(velocity_scale.is_finite() && velocity_scale > 0.0) {
                return Err(ParamError::new(
                    "friction.coulomb_law.velocity_scale",
                    format!("must be a positive finite number, got {velocity_scale}"),
                ));
            }
            crate::model::within_limit("friction.coulomb_law.velocity_scale", velocity_scale)?;
        }
        Ok(())
    }
}

/// The Coulomb force `P sign(v)` of [`CoulombLaw::Sign`], as a number:
/// `p`, `-p` or zero by the sign of the velocity `v`.
fn signed_level(v: f64, p: f64) -> f64 {
    if v > 0.0 {
        p
    } else if v < 0.0 {
        -p
    } else {
        0.0
    }
}

/// Which generalised coordinates the wind force reaches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WindLoad {
    /// The drag is a force on the payload point: its generalised force is
    /// `J_pᵀ F` on every coordinate (physically complete).
    #[default]
    PointForce,
    /// Only the swing coordinates feel the wind, as the thesis assumes in
    /// Sec. 3.3.1 (`ω_d1 = ω_d2 = 0`, `τ_wd = F_wd l cos(θ−φ)`).
    SwayOnly,
}

/// Which air velocity the drag is computed from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AirVelocity {
    /// The air's velocity relative to the payload, `v_w − ṗ` (3-D: a
    /// heaving or swinging payload is damped by still air too). The
    /// physical drag law, and the default of a wind block a user writes.
    #[default]
    RelativeToPayload,
    /// The wind velocity alone, as the thesis's (3.10) takes it
    /// (`F_wd = ½ ρ c_d S_p v_w²`): the payload's own motion makes no drag.
    /// [`WindDrag::thesis`] uses this, so the thesis's scenarios are
    /// reproduced with the thesis's force.
    Absolute,
}

/// Wind drag on the payload: `F = ½ ρ_w c_d S_p |v| v`, with `v` the air
/// velocity relative to the payload (`v_w − ṗ`, [`AirVelocity`]) or, as in
/// the thesis's eq. (3.10), the horizontal wind velocity `v_w` alone (the
/// direction the air moves).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WindDrag {
    /// ρ_w, kg/m³.
    pub air_density_kg_m3: f64,
    /// c_d, dimensionless.
    pub drag_coefficient: f64,
    /// S_p: effective surface area of the payload, m².
    pub payload_area_m2: f64,
    pub load: WindLoad,
    pub air_velocity: AirVelocity,
}

impl Default for WindDrag {
    /// No exposed area: no wind force.
    fn default() -> Self {
        Self {
            air_density_kg_m3: 1.225,
            drag_coefficient: 1.05,
            payload_area_m2: 0.0,
            load: WindLoad::PointForce,
            air_velocity: AirVelocity::RelativeToPayload,
        }
    }
}

impl WindDrag {
    /// Sec. 5.3.4 values with the given area: ρ_w = 1.225 kg/m³, c_d = 1.05,
    /// and the thesis's drag from the wind velocity alone.
    pub fn thesis(payload_area_m2: f64) -> Self {
        Self {
            payload_area_m2,
            air_velocity: AirVelocity::Absolute,
            ..Self::default()
        }
    }

    /// Drag force magnitude factor `½ ρ c_d S_p`, N·s²/m².
    pub fn factor(&self) -> f64 {
        0.5 * self.air_density_kg_m3 * self.drag_coefficient * self.payload_area_m2
    }

    /// The drag force of a horizontal wind velocity (m/s), N, with the
    /// wind velocity alone (the payload at rest).
    pub fn force(&self, wind_velocity_m_s: [f64; 2]) -> [f64; 2] {
        drag_of(self.factor(), wind_velocity_m_s)
    }

    /// The 3-D drag force on a payload moving at `payload_velocity` (m/s,
    /// ground frame) in a horizontal wind, N, over any scalar (the
    /// linearisation sees the aerodynamic damping). With
    /// [`AirVelocity::Absolute`] the payload's velocity is ignored and the
    /// force is horizontal, as in (3.10). The wind is one `f64` pair, or
    /// one pair per lane ([`PerLane`]).
    pub fn force_on<S: Real, Wind: PerLane<S>>(
        &self,
        wind_velocity_m_s: [Wind; 2],
        payload_velocity: &[S; 3],
    ) -> [S; 3] {
        self.force_on_with(
            Wind::from(self.factor()),
            wind_velocity_m_s,
            payload_velocity,
        )
    }

    /// [`Self::force_on`] with the factor `½ ρ c_d S_p` given: this drag's,
    /// or over lanes each lane's own (payloads of their own area), with
    /// this drag's law. A lane whose factor is zero feels no force, as its
    /// own pass returns at once.
    pub fn force_on_with<S: Real, Wind: PerLane<S>>(
        &self,
        factor: Wind,
        wind_velocity_m_s: [Wind; 2],
        payload_velocity: &[S; 3],
    ) -> [S; 3] {
        let exposed = factor.nonzero();
        if S::none(exposed) {
            return [S::zero(); 3];
        }
        let force = match self.air_velocity {
            AirVelocity::Absolute => {
                let [fx, fy] = Wind::absolute_drag(factor, wind_velocity_m_s);
                [fx, fy, S::zero()]
            }
            AirVelocity::RelativeToPayload => {
                let v = [
                    wind_velocity_m_s[0].added_to(-payload_velocity[0]),
                    wind_velocity_m_s[1].added_to(-payload_velocity[1]),
                    -payload_velocity[2],
                ];
                let speed2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
                // |v| v is differentiable at 0 with zero derivative; sqrt
                // is not, so do not form it there (lane by lane).
                let still_air = speed2.test(|r| r == 0.0);
                let k = S::choose(still_air, S::zero, || factor.times(speed2.sqrt()));
                v.map(|vi| S::choose(still_air, S::zero, || k * vi))
            }
        };
        if S::all(exposed) {
            force
        } else {
            force.map(|f| S::blend(exposed, f, S::zero()))
        }
    }

    pub fn validate(&self) -> Result<(), ParamError> {
        let checks = [
            ("wind.air_density_kg_m3", self.air_density_kg_m3),
            ("wind.drag_coefficient", self.drag_coefficient),
            ("wind.payload_area_m2", self.payload_area_m2),
        ];
        for (field, v) in checks {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ParamError::new(
                    field,
                    format!("must be a non-negative finite number, got {v}"),
                ));
            }
            crate::model::within_limit(field, v)?;
        }
        Ok(())
    }
}

/// [`WindDrag::force`] with the factor `½ ρ c_d S_p` given.
fn drag_of(factor: f64, wind_velocity_m_s: [f64; 2]) -> [f64; 2] {
    let [vx, vy] = wind_velocity_m_s;
    let speed = (vx * vx + vy * vy).sqrt();
    let k = factor * speed;
    [k * vx, k * vy]
}

/// A number the forces over a scalar `S` take as one `f64` for the whole
/// pass, or, over [`Lanes`], as one per lane: a wind velocity component,
/// a friction coefficient, the drag's factor. Twins of one crane in their
/// own winds, with their own friction and payloads of their own area then
/// share a pass. Either way lane `k` takes the IEEE operations and
/// branches of its own `f64` pass, so its bits are its own.
pub trait PerLane<S: Real>: Copy + From<f64> {
    /// `s + self`: the air's velocity relative to the payload, `s` the
    /// payload's velocity negated.
    fn added_to(self, s: S) -> S;
    /// `s · self`: a coefficient's or a factor's product.
    fn times(self, s: S) -> S;
    /// Where the number is not zero (the force is then formed), lane by
    /// lane.
    fn nonzero(self) -> S::Mask;
    /// `self · sign(v)` as a constant of `S` ([`CoulombLaw::Sign`]).
    fn signed_by(self, v: &S) -> S;
    /// [`WindDrag::force`] of the wind `w` with the factor `factor`, as
    /// constants of `S`.
    fn absolute_drag(factor: Self, w: [Self; 2]) -> [S; 2];
}

impl<S: Real> PerLane<S> for f64 {
    #[inline(always)]
    fn added_to(self, s: S) -> S {
        s + self
    }

    #[inline(always)]
    fn times(self, s: S) -> S {
        s * self
    }

    #[inline(always)]
    fn nonzero(self) -> S::Mask {
        S::zero().test(|_| self != 0.0)
    }

    #[inline(always)]
    fn signed_by(self, v: &S) -> S {
        v.map_real(|r| signed_level(r, self))
    }

    fn absolute_drag(factor: f64, w: [f64; 2]) -> [S; 2] {
        drag_of(factor, w).map(S::from)
    }
}

impl<const W: usize> PerLane<Lanes<W>> for Lanes<W> {
    #[inline(always)]
    fn added_to(self, s: Lanes<W>) -> Lanes<W> {
        s + self
    }

    #[inline(always)]
    fn times(self, s: Lanes<W>) -> Lanes<W> {
        s * self
    }

    #[inline(always)]
    fn nonzero(self) -> [bool; W] {
        self.test(|r| r != 0.0)
    }

    #[inline(always)]
    fn signed_by(self, v: &Lanes<W>) -> Lanes<W> {
        Lanes(std::array::from_fn(|k| signed_level(v.0[k], self.0[k])))
    }

    fn absolute_drag(factor: Lanes<W>, w: [Lanes<W>; 2]) -> [Lanes<W>; 2] {
        let per_lane: [[f64; 2]; W] =
            std::array::from_fn(|k| drag_of(factor.0[k], [w[0].0[k], w[1].0[k]]));
        std::array::from_fn(|c| Lanes(std::array::from_fn(|k| per_lane[k][c])))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_wind_burst_magnitude() {
        // Sec. 5.3.4: ρ_w = 1.225, c_d = 1.05, S_p = 12 m², |v_w| ≤ 5.14 m/s
        // gives a peak drag of about 204 N (the persistent-wind level).
        let f = WindDrag::thesis(12.0).force([5.14, 0.0]);
        assert!((f[0] - 0.5 * 1.225 * 1.05 * 12.0 * 5.14 * 5.14).abs() < 1e-9);
        assert!((f[0] - 204.0).abs() < 1.0, "{}", f[0]);
        assert_eq!(f[1], 0.0);
    }

    /// The drag over lanes, each lane with its own factor (one lane not
    /// exposed), wind and payload velocity (one lane in still air), under
    /// both laws: every component is its lane's own `f64` drag to the bit,
    /// the sign of a zero included.
    #[test]
    fn a_drag_over_lanes_is_each_lanes_own_to_the_bit() {
        let winds = [[4.0, -1.5], [-3.0, 2.0], [0.0, 0.0], [1.0, 1.0]];
        let payload = [
            [0.1, -0.2, 0.3],
            [-0.5, 0.4, -0.1],
            [0.0; 3],
            [1.0, 1.0, 0.0],
        ];
        let lanes = |f: &dyn Fn(usize) -> f64| Lanes::<4>(std::array::from_fn(f));
        for air_velocity in [AirVelocity::RelativeToPayload, AirVelocity::Absolute] {
            let drag = WindDrag {
                payload_area_m2: 2.0,
                air_velocity,
                ..WindDrag::default()
            };
            let factors = [drag.factor(), 0.0, 1.7, 2.0 * drag.factor()];
            let got = drag.force_on_with(
                lanes(&|k| factors[k]),
                [lanes(&|k| winds[k][0]), lanes(&|k| winds[k][1])],
                &std::array::from_fn(|c| lanes(&|k| payload[k][c])),
            );
            for k in 0..4 {
                let want = drag.force_on_with(factors[k], winds[k], &payload[k]);
                for c in 0..3 {
                    assert_eq!(
                        got[c].0[k].to_bits(),
                        want[c].to_bits(),
                        "{air_velocity:?} lane {k} component {c}: {} against {}",
                        got[c].0[k],
                        want[c]
                    );
                }
            }
        }
    }

    #[test]
    fn relative_drag_vanishes_when_the_payload_moves_with_the_air() {
        let relative = WindDrag {
            air_velocity: AirVelocity::RelativeToPayload,
            ..WindDrag::thesis(12.0)
        };
        assert_eq!(relative.force_on([4.0, -1.0], &[4.0, -1.0, 0.0]), [0.0; 3]);
        // At rest it is the thesis's force; a heaving payload in still air
        // is pushed against its motion.
        let at_rest = relative.force_on([5.14, 0.0], &[0.0; 3]);
        assert_eq!(
            [at_rest[0], at_rest[1]],
            WindDrag::thesis(12.0).force([5.14, 0.0])
        );
        let heave = relative.force_on([0.0, 0.0], &[0.0, 0.0, 2.0]);
        assert!((heave[2] + relative.factor() * 4.0).abs() < 1e-12);
        // The thesis's law ignores the payload's motion.
        let absolute = WindDrag::thesis(12.0).force_on([5.14, 0.0], &[1.0, 2.0, 3.0]);
        assert_eq!(absolute, [at_rest[0], 0.0, 0.0]);
    }
}
