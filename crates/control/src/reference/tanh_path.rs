//! The sigmoid path (4.46) of Sec. 4.5.4: `x_d = t/3 − 1`,
//! `y_d = tanh(3 x_d)` for `0 ≤ t ≤ 6`, generalised to
//! `x_d = x0 + (x1 − x0) t / T`, `y_d = tanh(k x_d)`.

use super::{finite, positive, PlanError, Profile, RefPoint};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TanhPath {
    pub x_start_m: f64,
    pub x_end_m: f64,
    pub duration_s: f64,
    /// `k` in `y = tanh(k x)`, 1/m.
    pub steepness_per_m: f64,
}

impl TanhPath {
    /// (4.46): x from −1 to 1 m in 6 s, `y = tanh(3x)`.
    pub fn thesis() -> Self {
        Self {
            x_start_m: -1.0,
            x_end_m: 1.0,
            duration_s: 6.0,
            steepness_per_m: 3.0,
        }
    }

    pub fn validate(&self) -> Result<(), PlanError> {
        finite("x_start_m", self.x_start_m)?;
        finite("x_end_m", self.x_end_m)?;
        positive("duration_s", self.duration_s)?;
        finite("steepness_per_m", self.steepness_per_m)
    }

    /// The x channel.
    pub fn x(&self) -> TanhX {
        TanhX(*self)
    }

    /// The y channel.
    pub fn y(&self) -> TanhY {
        TanhY(*self)
    }

    fn x_at(&self, t: f64) -> (f64, f64) {
        let tc = t.clamp(0.0, self.duration_s);
        let rate = (self.x_end_m - self.x_start_m) / self.duration_s;
        let moving = t > 0.0 && t < self.duration_s;
        (self.x_start_m + rate * tc, if moving { rate } else { 0.0 })
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TanhX(TanhPath);

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TanhY(TanhPath);

impl Profile for TanhX {
    fn at(&self, t: f64) -> RefPoint {
        let (position, velocity) = self.0.x_at(t);
        RefPoint {
            position,
            velocity,
            acceleration: 0.0,
        }
    }
    fn duration(&self) -> f64 {
        self.0.duration_s
    }
}

impl Profile for TanhY {
    fn at(&self, t: f64) -> RefPoint {
        let (x, xd) = self.0.x_at(t);
        let k = self.0.steepness_per_m;
        let th = (k * x).tanh();
        let sech2 = 1.0 - th * th;
        RefPoint {
            position: th,
            velocity: k * sech2 * xd,
            acceleration: -2.0 * k * k * sech2 * th * xd * xd,
        }
    }
    fn duration(&self) -> f64 {
        self.0.duration_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::testing::check_consistent_except;

    #[test]
    fn thesis_path_starts_near_minus_one_and_is_consistent() {
        let p = TanhPath::thesis();
        p.validate().unwrap();
        // The path starts at (−1, tanh(−3)) ≈ (−1, −0.995): the thesis's
        // start (−1, −1) is 0.5 % off the path.
        assert_eq!(p.x().at(0.0).position, -1.0);
        assert!((p.y().at(0.0).position - (-3f64).tanh()).abs() < 1e-15);
        assert!((p.y().at(3.0).position).abs() < 1e-15);
        assert!((p.x().at(6.0).position - 1.0).abs() < 1e-15);
        // As printed, x_d starts and stops with a velocity jump of 1/3 m/s.
        check_consistent_except(&p.x(), 1e-4, &[0.0, 6.0]);
        check_consistent_except(&p.y(), 1e-4, &[0.0, 6.0]);
    }
}
