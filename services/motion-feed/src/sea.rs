//! The seas the emulator sends: a regular sea (one sine per degree of
//! freedom, as the thesis drives its cranes) and an irregular sea (a
//! Pierson-Moskowitz spectrum sampled into sinusoids). Both come out as a
//! [`RegularWaves`] of the dynamics crate, which gives pose, rate and
//! acceleration analytically (`state_at`), so the rates and accelerations
//! in a sample are exact derivatives of its pose.
//!
//! # Regular sea
//!
//! `x(t) = A sin(2π t / T + φ0)` for heave, roll and pitch, each with its
//! own amplitude `A` (m or rad), period `T` (s) and phase `φ0` (rad). The
//! default is the sea of the thesis's Sec. 5.3.4 (the file
//! `scenarios/5.3.4-mr-smc-lqr-gantry-2d.json`): `ζ = −2 sin t` m,
//! `φ = 7° cos t`, no pitch.
//!
//! # Irregular sea — a stand-in until issue #5 brings RAOs
//!
//! The wave elevation at the vessel's reference point is the sum of `K`
//! sinusoids sampled from the two-parameter Pierson-Moskowitz spectrum
//!
//! `S(ω) = (5/16) Hs² ωp⁴ ω⁻⁵ exp(−(5/4) (ωp/ω)⁴)`, `ωp = 2π/Tp`,
//!
//! whose variance is `∫ S dω = (Hs/4)²`. The band `[0.5 ωp, 3 ωp]` (98.5 %
//! of that variance; `∫₀^ω S = (Hs/4)² exp(−(5/4)(ωp/ω)⁴)` in closed form)
//! is cut into `K` equal bins; bin `i` gives one sinusoid with amplitude
//! `aᵢ = √(2 ∫_bin S dω)` (the exact bin integral, so `Σ aᵢ²/2` is the
//! band's variance), a frequency drawn uniformly inside the bin (so the
//! record does not repeat every `2π/Δω`) and a phase drawn uniformly in
//! `[0, 2π)`. The draws come from `rand`'s `SmallRng` seeded with `--seed`:
//! the same seed gives the same sea (with the same `rand` version).
//!
//! The vessel response is **not** modelled. Heave is the wave elevation
//! and roll and pitch are the wave slope times a gain `G`, for long-crested
//! deep-water waves (`k = ω²/g`) travelling towards the heading `β`
//! (radians from the bow towards port):
//!
//! `η = Σ aᵢ sin(ωᵢ t − kᵢ ξ + φᵢ)`, `ξ = x cos β + y sin β`,
//! `roll = G ∂η/∂y`, `pitch = −G ∂η/∂x` (roll positive starboard down,
//! pitch positive bow down, both as the feed format defines them).
//!
//! `G = 1` is the limit of a raft that follows the surface, which a hull
//! only approaches for waves much longer than itself; a real vessel
//! filters the short waves and resonates near its natural periods. Issue
//! #5 replaces this with response amplitude operators (RAOs). Until then
//! the irregular sea is for exercising the service with realistic-looking,
//! non-periodic motion, not for judging a controller against a real ship.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use cranetwin_dynamics::vessel::{RegularWaves, Sinusoid};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

/// Gravity for the deep-water dispersion relation `k = ω²/g`, m/s².
pub const GRAVITY_M_S2: f64 = 9.81;

/// The sampled band of the irregular sea, in multiples of `ωp`.
pub const BAND_LOW: f64 = 0.5;
pub const BAND_HIGH: f64 = 3.0;

/// One degree of freedom of a regular sea: `A sin(2π t / T + φ0)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Harmonic {
    /// Amplitude `A`, m or rad (zero: the coordinate stays still).
    pub amplitude: f64,
    /// Period `T`, s, positive.
    pub period_s: f64,
    /// Phase `φ0` at sea time 0, rad.
    pub phase_rad: f64,
}

impl Harmonic {
    fn sinusoids(&self) -> Vec<Sinusoid> {
        if self.amplitude == 0.0 {
            return Vec::new();
        }
        vec![Sinusoid::new(
            self.amplitude,
            TAU / self.period_s,
            self.phase_rad,
        )]
    }
}

/// A regular sea: one harmonic each for heave, roll and pitch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegularSea {
    pub heave: Harmonic,
    pub roll: Harmonic,
    pub pitch: Harmonic,
}

impl RegularSea {
    /// The sea of the thesis's Sec. 5.3.4: `ζ = −2 sin t` m (amplitude 2 m,
    /// phase π), `φ = 7° cos t` (0.12217 rad, phase π/2), period 2π s, no
    /// pitch. The CLI's defaults.
    pub const THESIS_5_3_4: RegularSea = RegularSea {
        heave: Harmonic {
            amplitude: 2.0,
            period_s: TAU,
            phase_rad: PI,
        },
        roll: Harmonic {
            amplitude: 7.0 * PI / 180.0,
            period_s: TAU,
            phase_rad: FRAC_PI_2,
        },
        pitch: Harmonic {
            amplitude: 0.0,
            period_s: TAU,
            phase_rad: 0.0,
        },
    };

    /// The sea as sinusoids per coordinate. Periods must be positive
    /// (the CLI checks them).
    pub fn waves(&self) -> RegularWaves {
        RegularWaves {
            heave: self.heave.sinusoids(),
            roll: self.roll.sinusoids(),
            pitch: self.pitch.sinusoids(),
            ..Default::default()
        }
    }
}

/// An irregular sea from the Pierson-Moskowitz spectrum (see the module
/// documentation for what it is and is not).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IrregularSea {
    /// Significant wave height `Hs`, m, non-negative.
    pub hs_m: f64,
    /// Peak period `Tp`, s, positive.
    pub tp_s: f64,
    /// Seed of the frequencies and phases.
    pub seed: u64,
    /// Number of sinusoids `K`, at least 1.
    pub components: usize,
    /// Gain `G` from wave slope to roll and pitch (1: the vessel follows
    /// the surface).
    pub slope_gain: f64,
    /// Direction the waves travel, rad from the bow towards port.
    pub heading_rad: f64,
}

impl IrregularSea {
    /// Peak angular frequency `ωp = 2π/Tp`, rad/s.
    pub fn peak_frequency_rad_s(&self) -> f64 {
        TAU / self.tp_s
    }

    /// The sampled band `[0.5 ωp, 3 ωp]`, rad/s.
    pub fn band_rad_s(&self) -> (f64, f64) {
        let wp = self.peak_frequency_rad_s();
        (BAND_LOW * wp, BAND_HIGH * wp)
    }

    /// The heave elevation components: `(amplitude m, ω rad/s, phase rad)`,
    /// one per bin, lowest frequency first. Same seed, same components.
    pub fn components(&self) -> Vec<Sinusoid> {
        let (lo, hi) = self.band_rad_s();
        let k = self.components.max(1);
        let width = (hi - lo) / k as f64;
        let mut rng = SmallRng::seed_from_u64(self.seed);
        (0..k)
            .map(|i| {
                let a = lo + width * i as f64;
                let b = if i + 1 == k { hi } else { a + width };
                let variance = pm_variance_below(self.hs_m, self.tp_s, b)
                    - pm_variance_below(self.hs_m, self.tp_s, a);
                let omega = rng.gen_range(a..b);
                let phase = rng.gen_range(0.0..TAU);
                Sinusoid::new((2.0 * variance.max(0.0)).sqrt(), omega, phase)
            })
            .collect()
    }

    /// Heave, roll and pitch as sinusoids (see the module documentation
    /// for the slope model).
    pub fn waves(&self) -> RegularWaves {
        let heave = self.components();
        let (sin_b, cos_b) = self.heading_rad.sin_cos();
        // ∂η/∂ξ = Σ a k sin(ω t + φ − π/2) at the origin.
        let slope = |gain: f64| -> Vec<Sinusoid> {
            heave
                .iter()
                .map(|s| {
                    let w = s.angular_frequency_rad_s;
                    let k = w * w / GRAVITY_M_S2;
                    Sinusoid::new(gain * s.amplitude * k, w, s.phase_rad - FRAC_PI_2)
                })
                .collect()
        };
        let roll = slope(self.slope_gain * sin_b);
        let pitch = slope(-self.slope_gain * cos_b);
        RegularWaves {
            heave,
            roll,
            pitch,
            ..Default::default()
        }
    }
}

/// `∫₀^ω S dω' = (Hs/4)² exp(−(5/4)(ωp/ω)⁴)`: the variance of the sea
/// below `ω`, m².
pub fn pm_variance_below(hs_m: f64, tp_s: f64, omega_rad_s: f64) -> f64 {
    if omega_rad_s <= 0.0 {
        return 0.0;
    }
    let wp = TAU / tp_s;
    (hs_m / 4.0).powi(2) * (-1.25 * (wp / omega_rad_s).powi(4)).exp()
}

#[cfg(test)]
mod tests {
    use super::*;
    use cranetwin_dynamics::vessel::VesselMotion;

    /// The Pierson-Moskowitz spectral density `S(ω)`, m²·s/rad, for
    /// significant height `hs_m` and peak period `tp_s` (zero at `ω ≤ 0`).
    /// The sampler uses its closed-form integral, [`pm_variance_below`];
    /// the tests check one against the other.
    fn pierson_moskowitz(hs_m: f64, tp_s: f64, omega_rad_s: f64) -> f64 {
        if omega_rad_s <= 0.0 {
            return 0.0;
        }
        let wp = TAU / tp_s;
        let r4 = (wp / omega_rad_s).powi(4);
        5.0 / 16.0 * hs_m * hs_m * r4 / omega_rad_s * (-1.25 * r4).exp()
    }

    fn sea(seed: u64) -> IrregularSea {
        IrregularSea {
            hs_m: 2.5,
            tp_s: 9.0,
            seed,
            components: 120,
            slope_gain: 1.0,
            heading_rad: 0.6,
        }
    }

    #[test]
    fn default_regular_sea_is_the_thesis_5_3_4_scenario() {
        // The waves of the scenario file, read as the simulator reads them.
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/5.3.4-mr-smc-lqr-gantry-2d.json"
        );
        let scenario: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        let thesis: RegularWaves =
            serde_json::from_value(scenario["sea"]["waves"].clone()).unwrap();
        let ours = RegularSea::THESIS_5_3_4.waves();
        for i in 0..200 {
            let t = 0.137 * i as f64;
            let (a, b) = (ours.state_at(t), thesis.state_at(t));
            let (pa, pb) = (a.pose.to_array(), b.pose.to_array());
            let (va, vb) = (a.rate.to_array(), b.rate.to_array());
            let (aa, ab) = (a.acceleration.to_array(), b.acceleration.to_array());
            for j in 0..6 {
                assert!((pa[j] - pb[j]).abs() < 1e-12, "pose {j} at {t}");
                assert!((va[j] - vb[j]).abs() < 1e-12, "rate {j} at {t}");
                assert!((aa[j] - ab[j]).abs() < 1e-12, "acceleration {j} at {t}");
            }
        }
    }

    #[test]
    fn regular_sea_is_one_sinusoid_per_coordinate() {
        let sea = RegularSea {
            heave: Harmonic {
                amplitude: 0.5,
                period_s: 8.0,
                phase_rad: 0.3,
            },
            roll: Harmonic {
                amplitude: 0.05,
                period_s: 10.0,
                phase_rad: 0.0,
            },
            pitch: Harmonic {
                amplitude: 0.02,
                period_s: 6.0,
                phase_rad: -1.0,
            },
        };
        let waves = sea.waves();
        let t = 3.7;
        let s = waves.state_at(t);
        assert!((s.pose.heave - 0.5 * (TAU * t / 8.0 + 0.3).sin()).abs() < 1e-15);
        assert!((s.pose.roll - 0.05 * (TAU * t / 10.0).sin()).abs() < 1e-15);
        assert!((s.pose.pitch - 0.02 * (TAU * t / 6.0 - 1.0).sin()).abs() < 1e-15);
        assert_eq!(s.pose.yaw, 0.0);
        assert_eq!(s.pose.surge, 0.0);
    }

    #[test]
    fn same_seed_same_sea_other_seed_other_sea() {
        let (a, b, c) = (sea(7).waves(), sea(7).waves(), sea(8).waves());
        assert_eq!(a, b);
        let mut largest_difference: f64 = 0.0;
        for i in 0..400 {
            let t = 0.25 * i as f64;
            let (sa, sb, sc) = (a.state_at(t), b.state_at(t), c.state_at(t));
            assert_eq!(sa.pose.heave.to_bits(), sb.pose.heave.to_bits());
            assert_eq!(sa.pose.roll.to_bits(), sb.pose.roll.to_bits());
            largest_difference = largest_difference.max((sa.pose.heave - sc.pose.heave).abs());
        }
        // Hs = 2.5 m: two independent seas differ by metres somewhere in 100 s.
        assert!(largest_difference > 0.5, "{largest_difference}");
    }

    #[test]
    fn components_carry_the_spectrum_variance() {
        let s = sea(3);
        let m0 = (s.hs_m / 4.0).powi(2);
        let components = s.components();
        assert_eq!(components.len(), 120);
        let variance: f64 = components.iter().map(|c| c.amplitude.powi(2) / 2.0).sum();
        // Exactly the band's share of the closed-form integral ...
        let (lo, hi) = s.band_rad_s();
        let band = pm_variance_below(s.hs_m, s.tp_s, hi) - pm_variance_below(s.hs_m, s.tp_s, lo);
        assert!((variance - band).abs() < 1e-12 * m0);
        // ... which is within 2 % of (Hs/4)².
        assert!((variance / m0 - 1.0).abs() < 0.02, "{}", variance / m0);
        // Every frequency inside its bin, in the band.
        let width = (hi - lo) / 120.0;
        for (i, c) in components.iter().enumerate() {
            let w = c.angular_frequency_rad_s;
            assert!(w >= lo + width * i as f64 - 1e-12 && w <= lo + width * (i + 1) as f64 + 1e-12);
            assert!((0.0..TAU).contains(&c.phase_rad));
        }
    }

    #[test]
    fn closed_form_variance_is_the_integral_of_the_density() {
        // Trapezoid rule on S(ω) against the closed form ∫₀^ω S.
        let (hs, tp) = (3.0, 10.0);
        let (a, b, n) = (0.2, 2.5, 200_000);
        let h = (b - a) / n as f64;
        let mut integral = 0.5 * (pierson_moskowitz(hs, tp, a) + pierson_moskowitz(hs, tp, b));
        for i in 1..n {
            integral += pierson_moskowitz(hs, tp, a + h * i as f64);
        }
        integral *= h;
        let closed = pm_variance_below(hs, tp, b) - pm_variance_below(hs, tp, a);
        assert!((integral - closed).abs() < 1e-8, "{integral} vs {closed}");
        // The density peaks at ωp.
        let wp = TAU / tp;
        assert!(pierson_moskowitz(hs, tp, wp) > pierson_moskowitz(hs, tp, 0.95 * wp));
        assert!(pierson_moskowitz(hs, tp, wp) > pierson_moskowitz(hs, tp, 1.05 * wp));
    }

    #[test]
    fn heave_record_has_the_spectrum_variance() {
        // A 6-hour record at 0.5 s: its sample variance is (Hs/4)² (times
        // the band's 98.5 %) within a few percent.
        let s = sea(11);
        let waves = s.waves();
        let m0 = (s.hs_m / 4.0).powi(2);
        let n = 43_200;
        let (mut sum, mut sum2) = (0.0, 0.0);
        for i in 0..n {
            let h = waves.state_at(0.5 * i as f64).pose.heave;
            sum += h;
            sum2 += h * h;
        }
        let mean = sum / n as f64;
        let variance = sum2 / n as f64 - mean * mean;
        assert!((variance / m0 - 1.0).abs() < 0.05, "{}", variance / m0);
    }

    #[test]
    fn rates_are_the_derivatives_of_the_pose() {
        let waves = sea(5).waves();
        let h = 1e-5;
        for i in 0..50 {
            let t = 1.3 * i as f64;
            let (m, c, p) = (
                waves.state_at(t - h),
                waves.state_at(t),
                waves.state_at(t + h),
            );
            let (pm, pp) = (m.pose.to_array(), p.pose.to_array());
            let (vm, vc, vp) = (m.rate.to_array(), c.rate.to_array(), p.rate.to_array());
            let ac = c.acceleration.to_array();
            for j in [2, 3, 4] {
                let dv = (pp[j] - pm[j]) / (2.0 * h);
                let da = (vp[j] - vm[j]) / (2.0 * h);
                let scale_v = 1.0 + vc[j].abs();
                let scale_a = 1.0 + ac[j].abs();
                assert!((dv - vc[j]).abs() < 1e-6 * scale_v, "rate {j} at {t}");
                assert!(
                    (da - ac[j]).abs() < 1e-6 * scale_a,
                    "acceleration {j} at {t}"
                );
            }
        }
    }

    #[test]
    fn slope_gives_roll_and_pitch_by_heading() {
        // Waves travelling to port (β = π/2) roll the vessel and do not
        // pitch it; along the bow (β = 0) the reverse.
        let beam = IrregularSea {
            heading_rad: FRAC_PI_2,
            ..sea(2)
        }
        .waves();
        let head = IrregularSea {
            heading_rad: 0.0,
            ..sea(2)
        }
        .waves();
        for i in 0..20 {
            let t = 2.1 * i as f64;
            let (b, h) = (beam.state_at(t), head.state_at(t));
            assert!(h.pose.roll.abs() < 1e-12);
            assert!(b.pose.pitch.abs() < 1e-12);
            // Same slope series, so the beam roll equals minus the head pitch.
            assert!((b.pose.roll + h.pose.pitch).abs() < 1e-12);
        }
        // Slope of one wave: a k at most, with k = ω²/g.
        let one = IrregularSea {
            components: 1,
            heading_rad: FRAC_PI_2,
            ..sea(2)
        };
        let c = one.components()[0];
        let w = one.waves();
        let k = c.angular_frequency_rad_s.powi(2) / GRAVITY_M_S2;
        assert!((w.roll[0].amplitude - c.amplitude * k).abs() < 1e-15);
    }
}
