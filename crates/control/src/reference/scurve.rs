//! The jerk-limited rest-to-rest move of industrial drives (the "double S"
//! of Biagiotti & Melchiorri, *Trajectory Planning for Automatic Machines
//! and Robots*, Sec. 3.4): seven segments of constant jerk `±j, 0` that
//! respect `|v| ≤ v_max`, `|a| ≤ a_max`, `|j| ≤ j_max`, and reach the
//! target in the least time such a profile allows.

use super::{finite, positive, PlanError, Profile, RefPoint};

#[derive(Debug, Clone, PartialEq)]
pub struct JerkLimited {
    from: f64,
    to: f64,
    /// (duration, jerk) of each segment, signed for the move's direction.
    segments: Vec<(f64, f64)>,
    duration: f64,
    /// Peak speed actually reached, m/s (or rad/s).
    pub peak_velocity: f64,
    /// Peak acceleration actually reached.
    pub peak_acceleration: f64,
}

impl JerkLimited {
    pub fn new(
        from: f64,
        to: f64,
        max_velocity: f64,
        max_acceleration: f64,
        max_jerk: f64,
    ) -> Result<Self, PlanError> {
        finite("from", from)?;
        finite("to", to)?;
        positive("max_velocity", max_velocity)?;
        positive("max_acceleration", max_acceleration)?;
        positive("max_jerk", max_jerk)?;
        let h = (to - from).abs();
        let sign = if to >= from { 1.0 } else { -1.0 };
        let (vm, am, jm) = (max_velocity, max_acceleration, max_jerk);
        // Acceleration phase reaching v_max: jerk time tj, total ta.
        let (mut tj, mut ta) = if vm * jm >= am * am {
            (am / jm, am / jm + vm / am)
        } else {
            ((vm / jm).sqrt(), 2.0 * (vm / jm).sqrt())
        };
        // Distance of accelerating to the peak and back is v_peak · ta.
        let mut v_peak = vm;
        let mut tv = h / vm - ta;
        if tv < 0.0 {
            // v_max is not reached: no cruise. With a_max reached,
            // a_max (ta − tj) ta = h; otherwise a triangular acceleration.
            tv = 0.0;
            tj = am / jm;
            ta = 0.5 * (tj + (tj * tj + 4.0 * h / am).sqrt());
            if ta < 2.0 * tj {
                tj = (h / (2.0 * jm)).cbrt();
                ta = 2.0 * tj;
            }
            v_peak = jm * tj * (ta - tj);
        }
        let a_peak = jm * tj;
        let j = sign * jm;
        let hold = ta - 2.0 * tj;
        let segments = if h == 0.0 {
            vec![]
        } else {
            vec![
                (tj, j),
                (hold, 0.0),
                (tj, -j),
                (tv, 0.0),
                (tj, -j),
                (hold, 0.0),
                (tj, j),
            ]
        };
        let duration = segments.iter().map(|s| s.0).sum();
        Ok(Self {
            from,
            to,
            segments,
            duration,
            peak_velocity: v_peak,
            peak_acceleration: a_peak,
        })
    }
}

impl Profile for JerkLimited {
    fn at(&self, t: f64) -> RefPoint {
        if t <= 0.0 || self.segments.is_empty() {
            return RefPoint {
                position: self.from,
                ..Default::default()
            };
        }
        if t >= self.duration {
            return RefPoint {
                position: self.to,
                ..Default::default()
            };
        }
        let (mut x, mut v, mut a) = (self.from, 0.0, 0.0);
        let mut left = t;
        for &(d, j) in &self.segments {
            let dt = left.min(d);
            x += v * dt + a * dt * dt / 2.0 + j * dt * dt * dt / 6.0;
            v += a * dt + j * dt * dt / 2.0;
            a += j * dt;
            left -= dt;
            if left <= 0.0 {
                break;
            }
        }
        RefPoint {
            position: x,
            velocity: v,
            acceleration: a,
        }
    }

    fn duration(&self) -> f64 {
        self.duration
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::testing::check_consistent;

    fn check(p: &JerkLimited, to: f64, vm: f64, am: f64) {
        check_consistent(p, 1e-4);
        assert!((p.at(p.duration()).position - to).abs() < 1e-12);
        // Reaching the end exactly: the segment sum lands on `to`.
        let near_end = p.at(p.duration() - 1e-9);
        assert!(
            (near_end.position - to).abs() < 1e-6,
            "{} vs {to}",
            near_end.position
        );
        let n = 20_000;
        let (mut vmax, mut amax): (f64, f64) = (0.0, 0.0);
        for k in 0..=n {
            let r = p.at(p.duration() * k as f64 / n as f64);
            vmax = vmax.max(r.velocity.abs());
            amax = amax.max(r.acceleration.abs());
        }
        assert!(vmax <= vm * (1.0 + 1e-9) && amax <= am * (1.0 + 1e-9));
    }

    #[test]
    fn long_move_cruises_at_the_speed_limit() {
        let p = JerkLimited::new(0.0, 10.0, 0.63, 0.3, 0.5).unwrap();
        assert!((p.peak_velocity - 0.63).abs() < 1e-12);
        assert!((p.peak_acceleration - 0.3).abs() < 1e-12);
        check(&p, 10.0, 0.63, 0.3);
    }

    #[test]
    fn short_moves_stay_below_the_limits() {
        // v_max not reached, a_max reached.
        let p = JerkLimited::new(1.0, 1.5, 2.0, 0.5, 5.0).unwrap();
        assert!(p.peak_velocity < 2.0);
        assert!((p.peak_acceleration - 0.5).abs() < 1e-12);
        check(&p, 1.5, 2.0, 0.5);
        // Neither reached: triangular acceleration; and a move backwards.
        let p = JerkLimited::new(0.0, -0.01, 2.0, 3.0, 1.0).unwrap();
        assert!(p.peak_acceleration < 3.0);
        check(&p, -0.01, 2.0, 3.0);
    }

    #[test]
    fn bad_limits_are_refused() {
        assert_eq!(
            JerkLimited::new(0.0, 1.0, 0.0, 1.0, 1.0).unwrap_err().field,
            "max_velocity"
        );
        assert_eq!(
            JerkLimited::new(0.0, f64::NAN, 1.0, 1.0, 1.0)
                .unwrap_err()
                .field,
            "to"
        );
    }
}
