//! Zero-vibration (ZV) input shaping (Singer & Seering 1990): the reference
//! is convolved with two impulses, `A1 = 1/(1+K)` at 0 and `A2 = K/(1+K)`
//! at half the damped period `T_d/2`, with `K = exp(−ζπ/√(1−ζ²))`. The
//! second impulse cancels the pendulum oscillation the first one excites,
//! so a move ends without residual sway for a pendulum of natural
//! frequency `ω = sqrt(g / l)` and damping ratio `ζ`.

use super::{positive, PlanError, Profile, RefPoint};

#[derive(Debug, Clone, PartialEq)]
pub struct ZeroVibration<P> {
    pub inner: P,
    a1: f64,
    a2: f64,
    delay_s: f64,
}

impl<P: Profile> ZeroVibration<P> {
    /// Shapes `inner` for a mode of natural frequency `omega_rad_s` and
    /// damping ratio `zeta` (0 ≤ ζ < 1).
    pub fn new(inner: P, omega_rad_s: f64, zeta: f64) -> Result<Self, PlanError> {
        positive("omega_rad_s", omega_rad_s)?;
        if !(0.0..1.0).contains(&zeta) {
            return Err(PlanError {
                field: "zeta",
                reason: format!("must be in [0, 1), got {zeta}"),
            });
        }
        let root = (1.0 - zeta * zeta).sqrt();
        let k = (-zeta * std::f64::consts::PI / root).exp();
        let damped_period = 2.0 * std::f64::consts::PI / (omega_rad_s * root);
        Ok(Self {
            inner,
            a1: 1.0 / (1.0 + k),
            a2: k / (1.0 + k),
            delay_s: damped_period / 2.0,
        })
    }

    /// Shapes for a pendulum of rope length `l` (m) under gravity `g`.
    pub fn for_pendulum(
        inner: P,
        rope_length_m: f64,
        gravity_m_s2: f64,
    ) -> Result<Self, PlanError> {
        positive("rope_length_m", rope_length_m)?;
        positive("gravity_m_s2", gravity_m_s2)?;
        Self::new(inner, (gravity_m_s2 / rope_length_m).sqrt(), 0.0)
    }

    /// Time added to the move by the shaper, s.
    pub fn delay_s(&self) -> f64 {
        self.delay_s
    }
}

impl<P: Profile> Profile for ZeroVibration<P> {
    fn at(&self, t: f64) -> RefPoint {
        let r1 = self.inner.at(t);
        let r2 = self.inner.at(t - self.delay_s);
        RefPoint {
            position: self.a1 * r1.position + self.a2 * r2.position,
            velocity: self.a1 * r1.velocity + self.a2 * r2.velocity,
            acceleration: self.a1 * r1.acceleration + self.a2 * r2.acceleration,
        }
    }

    fn duration(&self) -> f64 {
        self.inner.duration() + self.delay_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::JerkLimited;

    /// Residual sway amplitude of a linear pendulum `θ̈ = −ω² θ − ẍ/l`
    /// driven by the trolley acceleration of `p`, after the move.
    fn residual_sway(p: &dyn Profile, l: f64, g: f64) -> f64 {
        let w2 = g / l;
        let (mut th, mut thd) = (0.0, 0.0);
        let h = 1e-4;
        let mut t = 0.0;
        let f = |t: f64, th: f64| -w2 * th - p.at(t).acceleration / l;
        while t < p.duration() {
            // RK4 on (θ, θ̇).
            let k1 = (thd, f(t, th));
            let k2 = (thd + 0.5 * h * k1.1, f(t + 0.5 * h, th + 0.5 * h * k1.0));
            let k3 = (thd + 0.5 * h * k2.1, f(t + 0.5 * h, th + 0.5 * h * k2.0));
            let k4 = (thd + h * k3.1, f(t + h, th + h * k3.0));
            th += h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
            thd += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
            t += h;
        }
        (th * th + thd * thd / w2).sqrt()
    }

    #[test]
    fn zv_shaping_removes_the_residual_sway_of_a_pendulum() {
        let (l, g) = (7.0, 9.81);
        let move_ = JerkLimited::new(0.0, 10.0, 0.63, 0.6, 2.0).unwrap();
        let unshaped = residual_sway(&move_, l, g);
        let shaped = ZeroVibration::for_pendulum(move_.clone(), l, g).unwrap();
        let after = residual_sway(&shaped, l, g);
        assert!(
            unshaped > 1e-3,
            "the unshaped move must leave sway: {unshaped}"
        );
        assert!(
            after < 1e-3 * unshaped,
            "shaped {after:e} vs unshaped {unshaped:e}"
        );
        assert!((shaped.at(shaped.duration()).position - 10.0).abs() < 1e-12);
        assert!((shaped.delay_s() - std::f64::consts::PI * (l / g).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn bad_modes_are_refused() {
        let m = JerkLimited::new(0.0, 1.0, 1.0, 1.0, 1.0).unwrap();
        assert_eq!(
            ZeroVibration::new(m.clone(), 1.0, 1.0).unwrap_err().field,
            "zeta"
        );
        assert_eq!(
            ZeroVibration::new(m, -1.0, 0.1).unwrap_err().field,
            "omega_rad_s"
        );
    }
}
