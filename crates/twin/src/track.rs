//! A vessel's motion from samples: a live sensor feed or a replayed time
//! series, turned into the smooth pose, rate and acceleration the physics
//! needs.
//!
//! Between two samples the pose is a Hermite interpolant: quintic when both
//! carry rates and accelerations, cubic when they carry rates, and cubic
//! with estimated rates otherwise. A missing rate is the derivative of the
//! parabola through the sample and its two neighbours (second-order
//! accurate on uneven spacing); the newest sample of a live feed has no
//! successor yet, so its rate is the one-sided three-point derivative.
//! Past the newest sample the pose is extrapolated with the newest rate and
//! acceleration; how long that may last is the caller's choice (a feed
//! timeout), see [`VesselTrack::newest_t`].
//!
//! A live feed's samples are often an estimator's, which fits each one's
//! pose, rate and acceleration from quantised values: neighbouring fits
//! disagree by a fraction of the quantum, and a Hermite segment that meets
//! both ends exactly turns that into accelerations many times the sea's (a
//! 1 cm heave quantum at 50 Hz, Savitzky-Golay over 15 samples: 16 m/s² rms
//! against 0.33 m/s² of sea, `bench/quantised_heave_between_samples.py`).
//! A live track ([`Between::LocalModels`]) instead blends the two samples'
//! own local models, `(p + v τ + a τ²/2, v + a τ, a)` from each end,
//! linearly across the segment: pose, rate and acceleration are each
//! continuous, the acceleration between two samples stays between theirs,
//! and at the newest sample the blend is that sample's model, which is the
//! extrapolation past it. A run behind its feed (a playout delay) spends
//! its time between samples; a prompt one does too whenever a sample ahead
//! of its time has arrived (a run stepped a little after its time).
//!
//! Only heave, roll, pitch and yaw are measured (what an MRU reports);
//! surge and sway stay zero.

use std::collections::VecDeque;

use cranetwin_dynamics::vessel::{Pose6, VesselMotion, VesselState};

/// Heave (m), roll, pitch, yaw (rad): the measured coordinates.
pub type Measured = [f64; 4];

/// One motion sample in run time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackSample {
    /// Run time, s.
    pub t: f64,
    pub pose: Measured,
    pub rate: Option<Measured>,
    pub acceleration: Option<Measured>,
}

/// Why a sample was not added.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum TrackReject {
    #[error("a value is not finite")]
    NotFinite,
    #[error("older than the newest sample")]
    OutOfOrder,
    #[error("same time as the newest sample")]
    Duplicate,
}

/// A sample with the derivatives the interpolation uses.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Knot {
    t: f64,
    p: Measured,
    v: Measured,
    a: Measured,
    /// Rates and accelerations came with the sample (quintic segments).
    measured_a: bool,
    /// Rates came with the sample (not re-estimated when a successor comes).
    measured_v: bool,
}

/// How a track moves the vessel between two samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Between {
    /// Hermite interpolation: quintic when both samples carry rates and
    /// accelerations, cubic otherwise; exact at the samples, and of high
    /// order for samples that are themselves exact.
    #[default]
    Hermite,
    /// A linear blend of the two samples' local models (module doc):
    /// robust to samples whose derivatives are estimates.
    LocalModels,
}

/// Samples in time order, with what is needed to evaluate between them.
#[derive(Debug, Clone, Default)]
pub struct VesselTrack {
    knots: VecDeque<Knot>,
    /// Knots older than this before the newest are dropped (live feeds keep
    /// a bounded window; replays keep everything).
    keep_s: Option<f64>,
    between: Between,
}

fn finite(v: &Measured) -> bool {
    v.iter().all(|x| x.is_finite())
}

impl VesselTrack {
    /// A track that keeps every sample (replay of a recorded series).
    pub fn replay() -> Self {
        Self::default()
    }

    /// A track that keeps only the last `keep_s` seconds (a live feed).
    pub fn live(keep_s: f64) -> Self {
        Self {
            knots: VecDeque::new(),
            keep_s: Some(keep_s),
            between: Between::Hermite,
        }
    }

    /// The same track, moving the vessel between samples as `between` says.
    pub fn between(self, between: Between) -> Self {
        Self { between, ..self }
    }

    /// A replay track from rows `[t_s, heave_m, roll_rad, pitch_rad,
    /// yaw_rad]`; the error names the offending row.
    pub fn from_rows(rows: &[[f64; 5]]) -> Result<Self, (usize, TrackReject)> {
        let mut track = Self::replay();
        for (i, r) in rows.iter().enumerate() {
            track
                .push(TrackSample {
                    t: r[0],
                    pose: [r[1], r[2], r[3], r[4]],
                    rate: None,
                    acceleration: None,
                })
                .map_err(|e| (i, e))?;
        }
        Ok(track)
    }

    pub fn len(&self) -> usize {
        self.knots.len()
    }

    pub fn is_empty(&self) -> bool {
        self.knots.is_empty()
    }

    /// Time of the newest sample, s.
    pub fn newest_t(&self) -> Option<f64> {
        self.knots.back().map(|k| k.t)
    }

    /// Time of the oldest sample kept, s.
    pub fn oldest_t(&self) -> Option<f64> {
        self.knots.front().map(|k| k.t)
    }

    /// Adds a sample after the newest one.
    pub fn push(&mut self, s: TrackSample) -> Result<(), TrackReject> {
        if !(s.t.is_finite()
            && finite(&s.pose)
            && s.rate.as_ref().is_none_or(finite)
            && s.acceleration.as_ref().is_none_or(finite))
        {
            return Err(TrackReject::NotFinite);
        }
        if let Some(last) = self.knots.back() {
            if s.t < last.t {
                return Err(TrackReject::OutOfOrder);
            }
            if s.t == last.t {
                return Err(TrackReject::Duplicate);
            }
        }
        self.knots.push_back(Knot {
            t: s.t,
            p: s.pose,
            v: s.rate.unwrap_or([0.0; 4]),
            a: s.acceleration.unwrap_or([0.0; 4]),
            measured_a: s.rate.is_some() && s.acceleration.is_some(),
            measured_v: s.rate.is_some(),
        });
        let n = self.knots.len();
        // The previous newest sample now has a successor: central estimate.
        if n >= 3 {
            self.estimate(n - 2);
        }
        self.estimate(n - 1);
        if let Some(keep) = self.keep_s {
            while self.knots.len() > 3 && s.t - self.knots[1].t > keep {
                self.knots.pop_front();
            }
        }
        Ok(())
    }

    /// Fills the rate and acceleration of knot `i` that the sample did not
    /// carry, from the parabola through its neighbours.
    fn estimate(&mut self, i: usize) {
        let n = self.knots.len();
        let (a, b, c) = if n < 2 {
            return;
        } else if n == 2 {
            // Two samples: a line (no curvature yet).
            let (k0, k1) = (self.knots[0], self.knots[1]);
            for j in [0, 1] {
                let k = &mut self.knots[j];
                if !k.measured_v {
                    for d in 0..4 {
                        k.v[d] = (k1.p[d] - k0.p[d]) / (k1.t - k0.t);
                    }
                }
                if !k.measured_a {
                    k.a = [0.0; 4];
                }
            }
            return;
        } else if i == 0 {
            (0, 1, 2)
        } else if i == n - 1 {
            (n - 3, n - 2, n - 1)
        } else {
            (i - 1, i, i + 1)
        };
        let (k0, k1, k2) = (self.knots[a], self.knots[b], self.knots[c]);
        let t = self.knots[i].t;
        let knot = &mut self.knots[i];
        for d in 0..4 {
            // Newton form of the parabola through the three samples.
            let f01 = (k1.p[d] - k0.p[d]) / (k1.t - k0.t);
            let f12 = (k2.p[d] - k1.p[d]) / (k2.t - k1.t);
            let f012 = (f12 - f01) / (k2.t - k0.t);
            let rate = f01 + f012 * ((t - k0.t) + (t - k1.t));
            if !knot.measured_v {
                knot.v[d] = rate;
            }
            if !knot.measured_a {
                knot.a[d] = 2.0 * f012;
            }
        }
    }

    /// Pose, rate and acceleration of the measured coordinates at `t`.
    pub fn measured_at(&self, t: f64) -> (Measured, Measured, Measured) {
        let n = self.knots.len();
        if n == 0 {
            return ([0.0; 4], [0.0; 4], [0.0; 4]);
        }
        let first = self.knots[0];
        if n == 1 || t <= first.t {
            if n == 1 || t == first.t {
                return (first.p, first.v, first.a);
            }
            // Before the first sample: hold it (a run starts on it).
            return (first.p, [0.0; 4], [0.0; 4]);
        }
        let last = self.knots[n - 1];
        if t >= last.t {
            let dt = t - last.t;
            let mut p = [0.0; 4];
            let mut v = [0.0; 4];
            for d in 0..4 {
                p[d] = last.p[d] + last.v[d] * dt + 0.5 * last.a[d] * dt * dt;
                v[d] = last.v[d] + last.a[d] * dt;
            }
            return (p, v, last.a);
        }
        // The segment [k0, k1] holding t.
        let j = self.knots.partition_point(|k| k.t <= t);
        let (k0, k1) = (self.knots[j - 1], self.knots[j]);
        match self.between {
            Between::Hermite => hermite(&k0, &k1, t),
            Between::LocalModels => blend(&k0, &k1, t),
        }
    }
}

/// The local models of both ends, `(p + v τ + a τ²/2, v + a τ, a)`,
/// weighted linearly from `k0` (at its time) to `k1` (at its time).
fn blend(k0: &Knot, k1: &Knot, t: f64) -> (Measured, Measured, Measured) {
    let w = (t - k0.t) / (k1.t - k0.t);
    let (t0, t1) = (t - k0.t, t - k1.t);
    let mut p = [0.0; 4];
    let mut v = [0.0; 4];
    let mut a = [0.0; 4];
    for d in 0..4 {
        let p0 = k0.p[d] + k0.v[d] * t0 + 0.5 * k0.a[d] * t0 * t0;
        let p1 = k1.p[d] + k1.v[d] * t1 + 0.5 * k1.a[d] * t1 * t1;
        let v0 = k0.v[d] + k0.a[d] * t0;
        let v1 = k1.v[d] + k1.a[d] * t1;
        p[d] = (1.0 - w) * p0 + w * p1;
        v[d] = (1.0 - w) * v0 + w * v1;
        a[d] = (1.0 - w) * k0.a[d] + w * k1.a[d];
    }
    (p, v, a)
}

/// Hermite interpolation on one segment: quintic when both ends carry
/// measured accelerations, cubic otherwise (acceleration from the cubic).
fn hermite(k0: &Knot, k1: &Knot, t: f64) -> (Measured, Measured, Measured) {
    let h = k1.t - k0.t;
    let s = (t - k0.t) / h;
    let mut p = [0.0; 4];
    let mut v = [0.0; 4];
    let mut a = [0.0; 4];
    if k0.measured_a && k1.measured_a {
        let (s2, s3, s4, s5) = (s * s, s * s * s, s.powi(4), s.powi(5));
        // Quintic Hermite basis and its derivatives in s.
        let b = [
            1.0 - 10.0 * s3 + 15.0 * s4 - 6.0 * s5,
            s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5,
            0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5,
            10.0 * s3 - 15.0 * s4 + 6.0 * s5,
            -4.0 * s3 + 7.0 * s4 - 3.0 * s5,
            0.5 * s3 - s4 + 0.5 * s5,
        ];
        let db = [
            -30.0 * s2 + 60.0 * s3 - 30.0 * s4,
            1.0 - 18.0 * s2 + 32.0 * s3 - 15.0 * s4,
            s - 4.5 * s2 + 6.0 * s3 - 2.5 * s4,
            30.0 * s2 - 60.0 * s3 + 30.0 * s4,
            -12.0 * s2 + 28.0 * s3 - 15.0 * s4,
            1.5 * s2 - 4.0 * s3 + 2.5 * s4,
        ];
        let ddb = [
            -60.0 * s + 180.0 * s2 - 120.0 * s3,
            -36.0 * s + 96.0 * s2 - 60.0 * s3,
            1.0 - 9.0 * s + 18.0 * s2 - 10.0 * s3,
            60.0 * s - 180.0 * s2 + 120.0 * s3,
            -24.0 * s + 84.0 * s2 - 60.0 * s3,
            3.0 * s - 12.0 * s2 + 10.0 * s3,
        ];
        for d in 0..4 {
            let c = [
                k0.p[d],
                h * k0.v[d],
                h * h * k0.a[d],
                k1.p[d],
                h * k1.v[d],
                h * h * k1.a[d],
            ];
            let dot = |w: &[f64; 6]| w.iter().zip(&c).map(|(w, c)| w * c).sum::<f64>();
            p[d] = dot(&b);
            v[d] = dot(&db) / h;
            a[d] = dot(&ddb) / (h * h);
        }
    } else {
        let (s2, s3) = (s * s, s * s * s);
        let b = [
            2.0 * s3 - 3.0 * s2 + 1.0,
            s3 - 2.0 * s2 + s,
            -2.0 * s3 + 3.0 * s2,
            s3 - s2,
        ];
        let db = [
            6.0 * s2 - 6.0 * s,
            3.0 * s2 - 4.0 * s + 1.0,
            -6.0 * s2 + 6.0 * s,
            3.0 * s2 - 2.0 * s,
        ];
        let ddb = [
            12.0 * s - 6.0,
            6.0 * s - 4.0,
            -12.0 * s + 6.0,
            6.0 * s - 2.0,
        ];
        for d in 0..4 {
            let c = [k0.p[d], h * k0.v[d], k1.p[d], h * k1.v[d]];
            let dot = |w: &[f64; 4]| w.iter().zip(&c).map(|(w, c)| w * c).sum::<f64>();
            p[d] = dot(&b);
            v[d] = dot(&db) / h;
            a[d] = dot(&ddb) / (h * h);
        }
    }
    (p, v, a)
}

fn pose6(m: &Measured) -> Pose6 {
    Pose6 {
        surge: 0.0,
        sway: 0.0,
        heave: m[0],
        roll: m[1],
        pitch: m[2],
        yaw: m[3],
    }
}

impl VesselMotion for VesselTrack {
    fn state_at(&self, t: f64) -> VesselState {
        let (p, v, a) = self.measured_at(t);
        VesselState {
            pose: pose6(&p),
            rate: pose6(&v),
            acceleration: pose6(&a),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cranetwin_dynamics::vessel::{RegularWaves, Sinusoid};

    fn sea() -> RegularWaves {
        RegularWaves {
            heave: vec![Sinusoid::new(0.5, 0.8, 0.3)],
            roll: vec![Sinusoid::new(0.05, 1.0, 0.0)],
            pitch: vec![Sinusoid::new(0.02, 0.6, 1.0)],
            ..RegularWaves::default()
        }
    }

    fn sampled(rate_hz: f64, seconds: f64, with_rates: bool, with_acc: bool) -> VesselTrack {
        let w = sea();
        let mut track = VesselTrack::replay();
        let n = (seconds * rate_hz) as usize;
        for k in 0..=n {
            let t = k as f64 / rate_hz;
            let s = w.state_at(t);
            let m = |p: &Pose6| [p.heave, p.roll, p.pitch, p.yaw];
            track
                .push(TrackSample {
                    t,
                    pose: m(&s.pose),
                    rate: with_rates.then(|| m(&s.rate)),
                    acceleration: with_acc.then(|| m(&s.acceleration)),
                })
                .unwrap();
        }
        track
    }

    /// Largest error of heave pose, rate, acceleration against the analytic
    /// sea between the samples.
    fn errors(track: &VesselTrack, from: f64, to: f64) -> (f64, f64, f64) {
        let w = sea();
        let mut e = (0.0f64, 0.0f64, 0.0f64);
        let mut t = from;
        while t < to {
            let exact = w.state_at(t);
            let got = track.state_at(t);
            e.0 = e.0.max((got.pose.heave - exact.pose.heave).abs());
            e.1 = e.1.max((got.rate.heave - exact.rate.heave).abs());
            e.2 =
                e.2.max((got.acceleration.heave - exact.acceleration.heave).abs());
            t += 0.0037;
        }
        e
    }

    #[test]
    fn interpolation_converges_at_its_order() {
        // Pose only, rates estimated: halving the spacing cuts the pose
        // error by about 2³ or more (cubic with O(h²) rates).
        let coarse = errors(&sampled(10.0, 20.0, false, false), 1.0, 19.0);
        let fine = errors(&sampled(20.0, 20.0, false, false), 1.0, 19.0);
        assert!(fine.0 < coarse.0 / 6.0, "{coarse:?} {fine:?}");
        // At 20 Hz the heave (0.5 m at 0.8 rad/s) is within 0.1 mm, its rate
        // within 1 mm/s.
        assert!(fine.0 < 1e-4 && fine.1 < 1e-3, "{fine:?}");
        // With measured rates and accelerations (quintic), far closer.
        let quintic = errors(&sampled(20.0, 20.0, true, true), 1.0, 19.0);
        assert!(
            quintic.0 < 1e-9 && quintic.1 < 1e-7 && quintic.2 < 1e-5,
            "{quintic:?}"
        );
        let cubic = errors(&sampled(20.0, 20.0, true, false), 1.0, 19.0);
        assert!(cubic.0 < 1e-6, "{cubic:?}");
    }

    #[test]
    fn local_models_are_exact_on_a_parabola_and_close_on_the_sea() {
        // Both ends' local models are the same parabola: the blend is it.
        let mut track = VesselTrack::replay().between(Between::LocalModels);
        let f = |t: f64| (0.3 + 0.2 * t - 0.7 * t * t, 0.2 - 1.4 * t, -1.4);
        for k in 0..5 {
            let t = 0.05 * k as f64;
            let (p, v, a) = f(t);
            track
                .push(TrackSample {
                    t,
                    pose: [p, 0.0, 0.0, 0.0],
                    rate: Some([v, 0.0, 0.0, 0.0]),
                    acceleration: Some([a, 0.0, 0.0, 0.0]),
                })
                .unwrap();
        }
        for t in [0.013, 0.07, 0.149, 0.18] {
            let (p, v, a) = track.measured_at(t);
            let (ep, ev, ea) = f(t);
            assert!((p[0] - ep).abs() < 1e-15, "{t}: {} {ep}", p[0]);
            assert!((v[0] - ev).abs() < 1e-14, "{t}: {} {ev}", v[0]);
            assert!((a[0] - ea).abs() < 1e-14, "{t}: {} {ea}", a[0]);
        }
        // Exact samples of the sea at 20 Hz: each local model's Taylor
        // error bounds the blend's, with J the largest jerk (the heave is
        // 0.5 m at 0.8 rad/s: J = 0.256 m/s³): J h³/6 in pose, J h²/2 in
        // rate, J h in acceleration.
        let track = sampled(20.0, 20.0, true, true).between(Between::LocalModels);
        let (p, v, a) = errors(&track, 1.0, 19.0);
        let jerk = 0.5 * 0.8f64.powi(3);
        let h: f64 = 0.05;
        assert!(p <= jerk * h.powi(3) / 6.0, "{p}");
        assert!(v <= jerk * h * h / 2.0, "{v}");
        assert!(a <= jerk * h, "{a}");
    }

    #[test]
    fn local_models_keep_the_acceleration_between_the_samples_where_hermite_does_not() {
        // Samples of a nearly still vessel whose fitted poses disagree by
        // a fraction of a 1 cm quantum (what an estimator on quantised
        // heave gives), with estimated rates and accelerations near zero.
        let knots: Vec<TrackSample> = (0..10)
            .map(|k| TrackSample {
                t: 0.02 * k as f64,
                pose: [if k % 2 == 0 { 0.002 } else { -0.002 }, 0.0, 0.0, 0.0],
                rate: Some([0.01, 0.0, 0.0, 0.0]),
                acceleration: Some([if k % 3 == 0 { 0.1 } else { -0.1 }, 0.0, 0.0, 0.0]),
            })
            .collect();
        let peak = |between: Between| {
            let mut track = VesselTrack::replay().between(between);
            for s in &knots {
                track.push(*s).unwrap();
            }
            (0..1800)
                .map(|i| track.measured_at(0.0001 * i as f64).2[0].abs())
                .fold(0.0, f64::max)
        };
        let (blend, hermite) = (peak(Between::LocalModels), peak(Between::Hermite));
        assert!(blend <= 0.1 * (1.0 + 1e-12), "{blend}");
        // 4 mm of disagreement over 20 ms: tens of m/s².
        assert!(hermite > 50.0, "{hermite}");
    }

    #[test]
    fn samples_are_exact_at_their_times_and_extrapolated_after() {
        let track = sampled(20.0, 5.0, false, false);
        let w = sea();
        let s = track.state_at(2.5);
        assert_eq!(s.pose.heave, w.state_at(2.5).pose.heave);
        // 50 ms past the newest sample the extrapolation is still close.
        let t = 5.05;
        let e = (track.state_at(t).pose.heave - w.state_at(t).pose.heave).abs();
        assert!(e < 2e-3, "{e}");
    }

    #[test]
    fn rejects_what_cannot_be_used_and_keeps_a_window() {
        let mut live = VesselTrack::live(1.0);
        let s = |t: f64, h: f64| TrackSample {
            t,
            pose: [h, 0.0, 0.0, 0.0],
            rate: None,
            acceleration: None,
        };
        live.push(s(0.0, 0.0)).unwrap();
        assert_eq!(live.push(s(0.0, 1.0)), Err(TrackReject::Duplicate));
        assert_eq!(live.push(s(-0.1, 1.0)), Err(TrackReject::OutOfOrder));
        assert_eq!(live.push(s(0.1, f64::NAN)), Err(TrackReject::NotFinite));
        for k in 1..100 {
            live.push(s(k as f64 * 0.05, 0.0)).unwrap();
        }
        assert!(live.len() <= 23, "{}", live.len());
        assert_eq!(live.newest_t(), Some(99.0 * 0.05));
        let rows = [[0.0, 1.0, 0.0, 0.0, 0.0], [0.0, 2.0, 0.0, 0.0, 0.0]];
        assert_eq!(
            VesselTrack::from_rows(&rows).unwrap_err(),
            (1, TrackReject::Duplicate)
        );
    }
}
