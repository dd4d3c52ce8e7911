//! A set-point change smoothed by the quintic `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵`
//! (`τ = t / T`): zero velocity and acceleration at both ends, peak
//! velocity `1.875 Δ / T`. Used for the step references of Sec. 6.3.

use super::{finite, positive, PlanError, Profile, RefPoint};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmoothStep {
    pub from: f64,
    pub to: f64,
    /// Time of the move, s.
    pub duration_s: f64,
}

impl SmoothStep {
    pub fn new(from: f64, to: f64, duration_s: f64) -> Result<Self, PlanError> {
        finite("from", from)?;
        finite("to", to)?;
        positive("duration_s", duration_s)?;
        Ok(Self {
            from,
            to,
            duration_s,
        })
    }
}

impl Profile for SmoothStep {
    fn at(&self, t: f64) -> RefPoint {
        let d = self.to - self.from;
        let big_t = self.duration_s;
        if t <= 0.0 {
            return RefPoint {
                position: self.from,
                ..Default::default()
            };
        }
        if t >= big_t {
            return RefPoint {
                position: self.to,
                ..Default::default()
            };
        }
        let s = t / big_t;
        let (s2, s3) = (s * s, s * s * s);
        RefPoint {
            position: self.from + d * (10.0 * s3 - 15.0 * s3 * s + 6.0 * s3 * s2),
            velocity: d / big_t * (30.0 * s2 - 60.0 * s3 + 30.0 * s2 * s2),
            acceleration: d / (big_t * big_t) * (60.0 * s - 180.0 * s2 + 120.0 * s3),
        }
    }

    fn duration(&self) -> f64 {
        self.duration_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::testing::check_consistent;

    #[test]
    fn reaches_the_target_smoothly() {
        let p = SmoothStep::new(0.5, 1.0, 4.0).unwrap();
        check_consistent(&p, 1e-5);
        assert_eq!(p.at(4.0).position, 1.0);
        assert!((p.at(2.0).velocity - 1.875 * 0.5 / 4.0).abs() < 1e-12);
        assert!(SmoothStep::new(0.0, 1.0, 0.0).is_err());
    }
}
