//! From a live feed's messages to the samples a twin's track takes: the
//! sensor's format decoded (`cranetwin-mru`), timestamps given to samples
//! that carry none, missing rates and accelerations estimated (with the
//! estimator's fitted pose: one local model), and the
//! heave moved from the MRU to the crane base (`lever_arm`). One pipeline
//! per twin, kept across runs (an estimator converges on the stream, not on
//! a run), rebuilt when the twin's motion source changes.
//!
//! Order of work for each message: decode → (the twin checks order and
//! duplicates) → [`SensorPipeline::condition`]: estimation on the
//! sensor's signal, then the lever arm on the estimate, so the rates moved
//! to the crane base are those of the moved heave.

use cranetwin_api::feed::{MotionAccelerations, MotionRates, MotionSample, RejectReason};
use cranetwin_api::rest::{MotionSource, SensorOptions};
use cranetwin_mru::differentiator::{
    ChannelBank, ChannelBankConfig, Estimator, EstimatorConfig, SavitzkyGolayConfig,
};
use cranetwin_mru::{Decoded, Decoder, Reading};
use cranetwin_twin::lever_arm::LeverArm;

/// A twin's sensor pipeline; see the module documentation.
#[derive(Debug)]
pub struct SensorPipeline {
    decoder: Option<Decoder>,
    bank: Option<ChannelBank<Estimator>>,
    /// What `bank` was built from (the twin's document shows it).
    estimator: Option<ChannelBankConfig>,
    lever: LeverArm,
    /// The estimators' time origin (sender time of the first sample they
    /// took), so that they work on seconds since then, not on 1.7e9 s.
    origin_s: Option<f64>,
    decoded: Vec<Decoded>,
}

/// The span of the default estimator of MRU formats, s: the order-3 fit over
/// 25 samples of TSS1 at 50 Hz (0.48 s) followed the sea best of those
/// measured (BENCHMARKS.md, "Live feeds with a playout delay").
pub const DEFAULT_MRU_SPAN_S: f64 = 0.5;

/// The estimator of an MRU format's samples without rates when the twin
/// names none: MRU outputs are quantised (TSS1 heave in 1 cm, angles in
/// 0.01°), which the parabola through three neighbouring samples turns into
/// rates off by tenths of m/s; an order-3 Savitzky-Golay fit over
/// [`DEFAULT_MRU_SPAN_S`] (so the same at any sample rate), heading
/// unwrapped.
fn default_mru_estimator() -> ChannelBankConfig {
    let sg = EstimatorConfig::SavitzkyGolay(SavitzkyGolayConfig::over_span(DEFAULT_MRU_SPAN_S, 3));
    ChannelBankConfig {
        heave: sg.clone(),
        roll: sg.clone(),
        pitch: sg.clone(),
        yaw: sg,
        yaw_unwrap_period: Some(std::f64::consts::TAU),
    }
}

impl SensorPipeline {
    /// The pipeline of a motion source (the default one for sources that
    /// are not live feeds). The error names the field.
    pub fn for_source(motion: &MotionSource) -> Result<Self, (String, String)> {
        match motion {
            MotionSource::Zenoh { sensor, .. } | MotionSource::Rest { sensor, .. } => {
                Self::new(sensor)
            }
            _ => Self::new(&SensorOptions::default()),
        }
    }

    /// The estimator that completes samples without rates, if any: the
    /// twin's `rate_estimator` or its format's default.
    pub fn rate_estimator(&self) -> Option<&ChannelBankConfig> {
        self.estimator.as_ref()
    }

    pub fn new(options: &SensorOptions) -> Result<Self, (String, String)> {
        let field = |f: &str| format!("motion.sensor.{f}");
        let decoder = match options.format.mru() {
            Some(format) => Some(Decoder::new(
                format,
                options.conventions.unwrap_or_default(),
            )),
            None if options.conventions.is_some() => return Err((
                field("conventions"),
                "sign conventions apply to MRU formats; the JSON format is in the feed convention"
                    .into(),
            )),
            None => None,
        };
        let estimator = match (&options.rate_estimator, &decoder) {
            (Some(c), _) => Some(c.clone()),
            (None, Some(_)) => Some(default_mru_estimator()),
            // cranetwin's JSON carries what its sender computed, unquantised:
            // the track's parabola through neighbouring samples.
            (None, None) => None,
        };
        let bank = estimator
            .as_ref()
            .map(|c| c.build())
            .transpose()
            .map_err(|e| (field("rate_estimator"), e.to_string()))?;
        let lever = LeverArm::new(options.lever_arm_m.unwrap_or([0.0; 3]));
        lever.validate().map_err(|m| (field("lever_arm_m"), m))?;
        Ok(Self {
            decoder,
            bank,
            estimator,
            lever,
            origin_s: None,
            decoded: Vec::new(),
        })
    }

    /// Decodes one message (a Zenoh payload, or a raw REST body: lines or
    /// datagrams) into samples and rejections, in order. Samples without a
    /// timestamp get `received_unix_s`; a time of day takes the date that
    /// puts it nearest to `received_unix_s`.
    ///
    /// `spacing_s`: for a batch (a REST body) of samples without
    /// timestamps, the sensor's output period: the last of them gets the
    /// arrival time and each earlier one `spacing_s` less. Without it they
    /// all get the arrival time (and all but the first are duplicates).
    pub fn decode(
        &mut self,
        bytes: &[u8],
        received_unix_s: f64,
        spacing_s: Option<f64>,
        out: &mut Vec<Result<MotionSample, RejectReason>>,
    ) {
        let Some(decoder) = &mut self.decoder else {
            out.push(MotionSample::from_json(bytes));
            return;
        };
        self.decoded.clear();
        decoder.push_bytes_into(bytes, &mut self.decoded);
        // A line-based message without its final newline (one NMEA
        // sentence per Zenoh put) is complete when the message ends.
        if !bytes.ends_with(b"\n") && decoder.format() != cranetwin_mru::Format::Kmb {
            decoder.push_bytes_into(b"\r\n", &mut self.decoded);
        }
        let untimed = self
            .decoded
            .iter()
            .filter(|d| d.sample().is_some_and(|r| r.time.is_none()))
            .count();
        let mut later = untimed;
        for d in self.decoded.drain(..) {
            match d {
                Decoded::Sample(r) => {
                    let mut at = received_unix_s;
                    if let (None, Some(dt)) = (r.time, spacing_s) {
                        later -= 1;
                        at -= later as f64 * dt;
                    }
                    out.push(sample_of(&r, at))
                }
                Decoded::Rejected(r) => out.push(Err(RejectReason::from_mru(r.reason))),
                Decoded::Quality(_) | Decoded::Heave { .. } => {}
            }
        }
    }

    /// Estimates what the sample lacks and moves it to the crane base. The
    /// twin has checked that its time is after the previous sample's.
    pub fn condition(&mut self, mut s: MotionSample) -> MotionSample {
        if let Some(bank) = &mut self.bank {
            let origin = *self.origin_s.get_or_insert(s.time_s);
            let values = [s.heave_m, s.roll_rad, s.pitch_rad, s.yaw_rad];
            // The estimators take every sample (they follow the stream);
            // their output fills only what the sample does not carry.
            if let Ok(e) = bank.update(s.time_s - origin, values) {
                if s.rates.is_none() {
                    // Pose, rate and acceleration of one fitted local
                    // model. The raw pose between estimated derivatives is
                    // not a motion: a TSS1 heave quantised to 1 cm steps
                    // by 1 cm between two samples 20 ms apart whose rates
                    // say it hardly moves, and the track's Hermite segment
                    // through them peaks near 0.9 m/s and 140 m/s², which
                    // the plant takes as the vessel's motion.
                    s.heave_m = e[0].value;
                    s.roll_rad = e[1].value;
                    s.pitch_rad = e[2].value;
                    s.yaw_rad = e[3].value;
                    s.rates = Some(MotionRates {
                        heave_m_s: e[0].rate,
                        roll_rad_s: e[1].rate,
                        pitch_rad_s: e[2].rate,
                        yaw_rad_s: e[3].rate,
                    });
                }
                if s.accelerations.is_none() {
                    s.accelerations = Some(MotionAccelerations {
                        heave_m_s2: e[0].acceleration,
                        roll_rad_s2: e[1].acceleration,
                        pitch_rad_s2: e[2].acceleration,
                        yaw_rad_s2: e[3].acceleration,
                    });
                }
            }
        }
        let mut pose = [s.heave_m, s.roll_rad, s.pitch_rad, s.yaw_rad];
        let mut rate = s
            .rates
            .map(|r| [r.heave_m_s, r.roll_rad_s, r.pitch_rad_s, r.yaw_rad_s]);
        let mut acc = s
            .accelerations
            .map(|a| [a.heave_m_s2, a.roll_rad_s2, a.pitch_rad_s2, a.yaw_rad_s2]);
        self.lever.transfer(&mut pose, rate.as_mut(), acc.as_mut());
        s.heave_m = pose[0];
        if let (Some(r), Some(v)) = (&mut s.rates, rate) {
            r.heave_m_s = v[0];
        }
        if let (Some(a), Some(v)) = (&mut s.accelerations, acc) {
            a.heave_m_s2 = v[0];
        }
        s
    }
}

/// A decoded reading as a checked feed sample (format v1).
fn sample_of(r: &Reading, received_unix_s: f64) -> Result<MotionSample, RejectReason> {
    let s = MotionSample::from_reading(r, received_unix_s)?;
    s.check()?;
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::serve::registry::track_sample;
    use cranetwin_api::rest::FeedFormat;

    fn tss1_pipeline() -> SensorPipeline {
        SensorPipeline::new(&SensorOptions {
            format: FeedFormat::Tss1,
            ..Default::default()
        })
        .unwrap()
    }

    #[test]
    fn a_tss1_line_becomes_a_stamped_sample_and_garbage_a_reason() {
        let mut p = tss1_pipeline();
        let line = cranetwin_mru::encode(
            cranetwin_mru::Format::Tss1,
            &Reading {
                heave_m: Some(0.25),
                roll_rad: Some(0.02),
                pitch_rad: Some(-0.01),
                ..Default::default()
            },
            &Default::default(),
        );
        let mut out = Vec::new();
        // One sentence per message, without its line end too.
        p.decode(&line, 1000.0, None, &mut out);
        p.decode(line.trim_ascii_end(), 1000.5, None, &mut out);
        p.decode(b":00000", 1001.0, None, &mut out);
        assert_eq!(out.len(), 3, "{out:?}");
        // A batch of three at 20 Hz: spaced back from the arrival.
        let batch = [line.clone(), line.clone(), line.clone()].concat();
        let mut timed = Vec::new();
        p.decode(&batch, 1002.0, Some(0.05), &mut timed);
        let times: Vec<f64> = timed.iter().map(|s| s.unwrap().time_s).collect();
        assert_eq!(times, [1002.0 - 0.1, 1002.0 - 0.05, 1002.0]);
        let s = out[0].unwrap();
        assert_eq!(s.time_s, 1000.0);
        assert!((s.heave_m - 0.25).abs() < 0.006 && (s.roll_rad - 0.02).abs() < 1e-4);
        assert_eq!(out[1].unwrap().time_s, 1000.5);
        assert!(out[2].is_err());
    }

    /// A TSS1 heave (1 cm steps) of a 0.3 m, 6 s sine at 50 Hz through a
    /// Savitzky-Golay estimator (window 15), then into a twin's track. The
    /// sea's peak heave rate is a·ω = 0.31 m/s. With the raw pose beside
    /// the estimated derivatives, the track's segments reach 0.91 m/s
    /// where the heave steps by 1 cm; with the estimator's fitted pose,
    /// 0.57 m/s (what is left is the fit's own noise at the newest sample;
    /// a longer window smooths more).
    #[test]
    fn estimated_rates_come_with_the_estimator_s_pose() {
        use cranetwin_twin::track::VesselTrack;
        let sg = serde_json::json!({"kind": "savitzky_golay", "window": 15});
        let options: SensorOptions = serde_json::from_value(serde_json::json!({
            "format": "tss1",
            "rate_estimator": {"heave": sg, "roll": sg, "pitch": sg, "yaw": sg}
        }))
        .unwrap();
        let mut p = SensorPipeline::new(&options).unwrap();
        let (a, w, dt, epoch) = (0.3, std::f64::consts::TAU / 6.0, 0.02, 1000.0);
        let mut conditioned = VesselTrack::live(60.0);
        let mut raw_pose = VesselTrack::live(60.0);
        for k in 0..500 {
            let t = k as f64 * dt;
            let line = cranetwin_mru::encode(
                cranetwin_mru::Format::Tss1,
                &Reading {
                    heave_m: Some(a * (w * t).sin()),
                    roll_rad: Some(0.0),
                    pitch_rad: Some(0.0),
                    ..Default::default()
                },
                &Default::default(),
            );
            let mut out = Vec::new();
            p.decode(&line, epoch + t, None, &mut out);
            let raw = out[0].unwrap();
            let c = p.condition(raw);
            conditioned.push(track_sample(&c, epoch)).unwrap();
            // The raw TSS1 pose with the same estimated derivatives.
            let mut r = c;
            r.heave_m = raw.heave_m;
            raw_pose.push(track_sample(&r, epoch)).unwrap();
        }
        // Inside the segments, past the estimator's first window.
        let peak = |track: &VesselTrack| {
            (500..9_000)
                .map(|i| track.measured_at(i as f64 * 1e-3).1[0].abs())
                .fold(0.0, f64::max)
        };
        let (smooth, stepped) = (peak(&conditioned), peak(&raw_pose));
        assert!(smooth < 0.7, "the track's peak heave rate {smooth} m/s");
        assert!(
            stepped > 0.8,
            "the raw pose's peak heave rate {stepped} m/s"
        );
        // And the pose stays on the sea.
        for i in 500..9_000 {
            let t = i as f64 * 1e-3;
            let (pose, ..) = conditioned.measured_at(t);
            assert!(
                (pose[0] - a * (w * t).sin()).abs() < 6e-3,
                "t={t}: {}",
                pose[0]
            );
        }
    }

    /// Without a `rate_estimator`, an MRU format's samples get rates and
    /// accelerations from the default fit; JSON samples go to the track
    /// as they came.
    #[test]
    fn mru_formats_default_to_the_span_fit_and_json_to_the_track() {
        let tss1: SensorOptions =
            serde_json::from_value(serde_json::json!({"format": "tss1"})).unwrap();
        let mut p = SensorPipeline::new(&tss1).unwrap();
        let mut last = None;
        for k in 0..100 {
            let t = k as f64 * 0.02;
            let line = cranetwin_mru::encode(
                cranetwin_mru::Format::Tss1,
                &Reading {
                    heave_m: Some(0.1 * t),
                    roll_rad: Some(0.0),
                    pitch_rad: Some(0.0),
                    ..Default::default()
                },
                &Default::default(),
            );
            let mut out = Vec::new();
            p.decode(&line, 1000.0 + t, None, &mut out);
            last = Some(p.condition(out[0].unwrap()));
        }
        // A heave rising at 0.1 m/s in 1 cm steps, a step every 5 samples:
        // the parabola through three of them says 0 or 0.25-0.5 m/s, the
        // fit over 0.5 s within a few cm/s.
        let rate = last.unwrap().rates.expect("estimated rates").heave_m_s;
        assert!((rate - 0.1).abs() < 0.03, "{rate}");
        assert!(last.unwrap().accelerations.is_some());
        // The pipeline says which estimator it applies: the default here, the
        // twin's own when it names one, none for JSON.
        let applied = p.rate_estimator().expect("the default estimator");
        assert_eq!(
            applied.heave,
            EstimatorConfig::SavitzkyGolay(SavitzkyGolayConfig::over_span(0.5, 3))
        );
        assert_eq!(applied.yaw_unwrap_period, Some(std::f64::consts::TAU));
        let named: SensorOptions = serde_json::from_value(serde_json::json!({"format": "tss1",
            "rate_estimator": {"heave": {"kind": "levant", "lipschitz": 2.0}, "roll": {"kind": "levant", "lipschitz": 2.0},
                               "pitch": {"kind": "levant", "lipschitz": 2.0}, "yaw": {"kind": "levant", "lipschitz": 2.0}}}))
        .unwrap();
        assert_eq!(
            SensorPipeline::new(&named).unwrap().rate_estimator(),
            named.rate_estimator.as_ref()
        );
        let mut json = SensorPipeline::new(&SensorOptions::default()).unwrap();
        assert!(json.rate_estimator().is_none());
        let mut out = Vec::new();
        json.decode(
            br#"{"version": 1, "time_s": 1000.0, "heave_m": 0.1, "roll_rad": 0.0, "pitch_rad": 0.0}"#,
            1000.0,
            None,
            &mut out,
        );
        let s = json.condition(out[0].unwrap());
        assert!(s.rates.is_none() && s.accelerations.is_none());
    }

    #[test]
    fn options_are_checked_and_named() {
        let bad = SensorOptions {
            lever_arm_m: Some([f64::NAN, 0.0, 0.0]),
            ..Default::default()
        };
        assert_eq!(
            SensorPipeline::new(&bad).unwrap_err().0,
            "motion.sensor.lever_arm_m"
        );
        let json_with_signs = SensorOptions {
            conventions: Some(Default::default()),
            ..Default::default()
        };
        assert_eq!(
            SensorPipeline::new(&json_with_signs).unwrap_err().0,
            "motion.sensor.conventions"
        );
    }
}
