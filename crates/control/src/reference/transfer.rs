//! The container transfer of Sec. 5.3.1: the cart accelerates at
//! `a = v_y / t1` for `t1`, cruises at `v_y`, and decelerates for `t1`;
//! the rope hauls up from `l_D` to `l_U` in `t1 = 2 (l_D − l_U)/v_R` with
//! a bang-bang acceleration `b = 2 v_R / t1` (peak rate `v_R` at `t1/2`),
//! holds, and pays out again in the last `t1`.
//!
//! The print leaves `t_F` implicit; the profile is consistent (position
//! and velocity continuous, `y(t_F) = y_F`) exactly when
//! `y_F = v_y (t_F − t1)`, so `t_F = y_F / v_y + t1` (for Sec. 5.3.4:
//! `t1 = 4 s`, `t_F ≈ 19.87 s`). The formulas below are the printed ones
//! with that `t_F`; the tests check their continuity.

use super::{positive, PlanError, Profile, RefPoint};

/// Parameters of the transfer (Sec. 5.3.4: `l_D = 10`, `l_U = 4` m,
/// `v_R = 3`, `v_y = 0.63` m/s, `y_F = 10` m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransferProfile {
    /// `l_D`: rope length at the decks, m.
    pub lower_rope_m: f64,
    /// `l_U`: rope length while travelling, m.
    pub upper_rope_m: f64,
    /// `v_R`: peak hoisting rate, m/s.
    pub hoist_rate_m_s: f64,
    /// `v_y`: cart cruising speed, m/s.
    pub cart_speed_m_s: f64,
    /// `y_F`: cart travel, m.
    pub travel_m: f64,
}

/// Which coordinate of the transfer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TransferChannel {
    Cart,
    Rope,
}

impl TransferProfile {
    /// The Sec. 5.3.4 transfer.
    pub fn thesis() -> Self {
        Self {
            lower_rope_m: 10.0,
            upper_rope_m: 4.0,
            hoist_rate_m_s: 3.0,
            cart_speed_m_s: 0.63,
            travel_m: 10.0,
        }
    }

    pub fn validate(&self) -> Result<(), PlanError> {
        positive("upper_rope_m", self.upper_rope_m)?;
        positive("hoist_rate_m_s", self.hoist_rate_m_s)?;
        positive("cart_speed_m_s", self.cart_speed_m_s)?;
        positive("travel_m", self.travel_m)?;
        if !(self.lower_rope_m.is_finite() && self.lower_rope_m > self.upper_rope_m) {
            return Err(PlanError {
                field: "lower_rope_m",
                reason: format!(
                    "must exceed upper_rope_m ({}), got {}",
                    self.upper_rope_m, self.lower_rope_m
                ),
            });
        }
        Ok(())
    }

    /// `t1 = 2 (l_D − l_U) / v_R`, s.
    pub fn t1(&self) -> f64 {
        2.0 * (self.lower_rope_m - self.upper_rope_m) / self.hoist_rate_m_s
    }

    /// `t_F = y_F / v_y + t1`, s.
    pub fn t_final(&self) -> f64 {
        self.travel_m / self.cart_speed_m_s + self.t1()
    }

    /// The reference of one channel.
    pub fn channel(&self, channel: TransferChannel) -> TransferReference {
        TransferReference {
            profile: *self,
            channel,
        }
    }

    fn cart(&self, t: f64) -> RefPoint {
        let (t1, tf, vy, yf) = (
            self.t1(),
            self.t_final(),
            self.cart_speed_m_s,
            self.travel_m,
        );
        let t2 = tf - t1;
        let a = vy / t1;
        let (position, velocity, acceleration) = if t <= 0.0 {
            (0.0, 0.0, 0.0)
        } else if t <= t1 {
            (0.5 * a * t * t, a * t, a)
        } else if t <= t2 {
            (vy * t - vy * t1 / 2.0, vy, 0.0)
        } else if t <= tf {
            (
                -0.5 * a * t * t + vy * tf / t1 * t + yf - 0.5 * a * tf * tf,
                -a * t + vy * tf / t1,
                -a,
            )
        } else {
            (yf, 0.0, 0.0)
        };
        RefPoint {
            position,
            velocity,
            acceleration,
        }
    }

    fn rope(&self, t: f64) -> RefPoint {
        let (t1, tf, vr) = (self.t1(), self.t_final(), self.hoist_rate_m_s);
        let (ld, lu) = (self.lower_rope_m, self.upper_rope_m);
        let t2 = tf - t1;
        let b = 2.0 * vr / t1;
        let (position, velocity, acceleration) = if t <= 0.0 {
            (ld, 0.0, 0.0)
        } else if t <= t1 / 2.0 {
            (-0.5 * b * t * t + ld, -b * t, -b)
        } else if t <= t1 {
            (
                0.5 * b * t * t - 2.0 * vr * t + vr * t1 + lu,
                b * t - 2.0 * vr,
                b,
            )
        } else if t <= t2 {
            (lu, 0.0, 0.0)
        } else if t <= tf - t1 / 2.0 {
            (
                0.5 * b * t * t - b * t2 * t + vr / t1 * t2 * t2 + lu,
                b * t - b * t2,
                b,
            )
        } else if t <= tf {
            (
                -0.5 * b * t * t + b * tf * t - 0.5 * b * tf * tf + ld,
                -b * t + b * tf,
                -b,
            )
        } else {
            (ld, 0.0, 0.0)
        };
        RefPoint {
            position,
            velocity,
            acceleration,
        }
    }
}

/// One channel of a [`TransferProfile`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransferReference {
    profile: TransferProfile,
    channel: TransferChannel,
}

impl Profile for TransferReference {
    fn at(&self, t: f64) -> RefPoint {
        match self.channel {
            TransferChannel::Cart => self.profile.cart(t),
            TransferChannel::Rope => self.profile.rope(t),
        }
    }

    fn duration(&self) -> f64 {
        self.profile.t_final()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::testing::check_consistent;

    #[test]
    fn thesis_transfer_times() {
        let p = TransferProfile::thesis();
        assert!((p.t1() - 4.0).abs() < 1e-15);
        assert!((p.t_final() - (10.0 / 0.63 + 4.0)).abs() < 1e-12);
        assert!((p.t_final() - 19.873).abs() < 1e-3);
    }

    #[test]
    fn both_channels_are_continuous_and_reach_their_ends() {
        let p = TransferProfile::thesis();
        p.validate().unwrap();
        for ch in [TransferChannel::Cart, TransferChannel::Rope] {
            check_consistent(&p.channel(ch), 1e-4);
        }
        let cart = p.channel(TransferChannel::Cart);
        let rope = p.channel(TransferChannel::Rope);
        let tf = p.t_final();
        assert!((cart.at(tf).position - 10.0).abs() < 1e-12);
        assert!(cart.at(tf).velocity.abs() < 1e-12);
        assert!((rope.at(p.t1()).position - 4.0).abs() < 1e-12);
        assert!((rope.at(tf).position - 10.0).abs() < 1e-12);
        // Peak rates are v_y and v_R.
        let peak = |pr: &TransferReference| {
            (0..=20000)
                .map(|k| pr.at(tf * k as f64 / 20000.0).velocity.abs())
                .fold(0.0, f64::max)
        };
        assert!((peak(&cart) - 0.63).abs() < 1e-9);
        assert!((peak(&rope) - 3.0).abs() < 1e-3);
    }

    #[test]
    fn impossible_transfers_are_refused() {
        let mut p = TransferProfile::thesis();
        p.lower_rope_m = 3.0;
        assert_eq!(p.validate().unwrap_err().field, "lower_rope_m");
        let mut p = TransferProfile::thesis();
        p.cart_speed_m_s = 0.0;
        assert_eq!(p.validate().unwrap_err().field, "cart_speed_m_s");
    }
}
