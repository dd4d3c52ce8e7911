//! The motion-feed format, version 1: one sample of a vessel's motion as a
//! motion reference unit (MRU) reports it. Sent as one JSON object per
//! Zenoh `put` on a feed key (see [`crate::bus`]), or in batches in the body
//! of `POST /api/v1/twins/{id}/feed`.
//!
//! Time is the sender's clock in seconds since the Unix epoch (the
//! service maps it to run time by its own clock, so sender and service need
//! synchronised clocks, as an MRU on a vessel network with NTP or PTP has).
//! Angles are radians, heave metres up. Rates and accelerations are
//! optional: when a sample has none the service estimates them from the
//! samples around it.

use serde::{Deserialize, Serialize};

/// The version this crate writes and the service reads.
pub const FEED_FORMAT_VERSION: u32 = 1;

/// How far a sample can be trusted, as the sensor says.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SampleStatus {
    /// Full accuracy.
    #[default]
    Ok,
    /// Usable with reduced accuracy (the sensor is settling, aiding lost).
    Degraded,
    /// Not usable: the service rejects it and counts it.
    Invalid,
}

/// Time derivatives of the four measured coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionRates {
    pub heave_m_s: f64,
    pub roll_rad_s: f64,
    pub pitch_rad_s: f64,
    pub yaw_rad_s: f64,
}

/// Second time derivatives of the four measured coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionAccelerations {
    pub heave_m_s2: f64,
    pub roll_rad_s2: f64,
    pub pitch_rad_s2: f64,
    pub yaw_rad_s2: f64,
}

/// One motion sample (format version 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionSample {
    /// Format version; must be [`FEED_FORMAT_VERSION`].
    pub version: u32,
    /// Sender's clock, s since the Unix epoch.
    pub time_s: f64,
    /// Heave, m, positive up.
    pub heave_m: f64,
    /// Roll, rad (thesis φ), positive starboard down.
    pub roll_rad: f64,
    /// Pitch, rad (thesis ψ), positive bow down.
    pub pitch_rad: f64,
    /// Yaw, rad, positive bow to port.
    #[serde(default)]
    pub yaw_rad: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rates: Option<MotionRates>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accelerations: Option<MotionAccelerations>,
    #[serde(default)]
    pub status: SampleStatus,
}

/// Why a sample was not accepted. Counted per twin and in `/metrics`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RejectReason {
    /// Not JSON, or not a version-1 sample.
    Malformed,
    UnsupportedVersion,
    /// A value is NaN or infinite.
    NotFinite,
    /// Older than the last accepted sample.
    OutOfOrder,
    /// Same time as the last accepted sample.
    Duplicate,
    /// The sensor marked it invalid.
    Invalid,
    /// MRU formats (`cranetwin_mru::RejectReason`): an NMEA checksum that
    /// does not match, or is missing.
    BadChecksum,
    MissingChecksum,
    /// A message cut short, or with the wrong number of fields.
    Truncated,
    WrongFieldCount,
    /// An NMEA sentence the feed's format does not use.
    UnknownSentence,
    /// A KM Binary datagram whose length field is wrong, bytes skipped to
    /// find the next one, or a line longer than any sentence.
    BadLength,
    Resync,
    Overlong,
    /// A message that decoded to no heave, roll, pitch or yaw.
    NoMotion,
    /// A pose no vessel takes: `|roll|` or `|pitch|` beyond a right angle,
    /// `|heave|` beyond 50 m (`cranetwin_dynamics::vessel` bounds): a
    /// sensor fault, not motion.
    OutOfRange,
    /// Timed more than the feed's timeout ahead of the service's clock:
    /// accepted, it would make every later true sample `out_of_order` and
    /// hide a silent feed from the staleness check.
    Future,
}

impl RejectReason {
    pub const ALL: [RejectReason; 17] = [
        RejectReason::Malformed,
        RejectReason::UnsupportedVersion,
        RejectReason::NotFinite,
        RejectReason::OutOfOrder,
        RejectReason::Duplicate,
        RejectReason::Invalid,
        RejectReason::BadChecksum,
        RejectReason::MissingChecksum,
        RejectReason::Truncated,
        RejectReason::WrongFieldCount,
        RejectReason::UnknownSentence,
        RejectReason::BadLength,
        RejectReason::Resync,
        RejectReason::Overlong,
        RejectReason::NoMotion,
        RejectReason::OutOfRange,
        RejectReason::Future,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            RejectReason::Malformed => "malformed",
            RejectReason::UnsupportedVersion => "unsupported_version",
            RejectReason::NotFinite => "not_finite",
            RejectReason::OutOfOrder => "out_of_order",
            RejectReason::Duplicate => "duplicate",
            RejectReason::Invalid => "invalid",
            RejectReason::BadChecksum => "bad_checksum",
            RejectReason::MissingChecksum => "missing_checksum",
            RejectReason::Truncated => "truncated",
            RejectReason::WrongFieldCount => "wrong_field_count",
            RejectReason::UnknownSentence => "unknown_sentence",
            RejectReason::BadLength => "bad_length",
            RejectReason::Resync => "resync",
            RejectReason::Overlong => "overlong",
            RejectReason::NoMotion => "no_motion",
            RejectReason::OutOfRange => "out_of_range",
            RejectReason::Future => "future",
        }
    }

    /// The feed's name for an MRU decoder's rejection.
    pub fn from_mru(r: cranetwin_mru::RejectReason) -> Self {
        use cranetwin_mru::RejectReason as M;
        match r {
            M::BadChecksum => RejectReason::BadChecksum,
            M::MissingChecksum => RejectReason::MissingChecksum,
            M::Truncated => RejectReason::Truncated,
            M::NotFinite => RejectReason::NotFinite,
            M::Malformed => RejectReason::Malformed,
            M::WrongFieldCount => RejectReason::WrongFieldCount,
            M::UnknownSentence => RejectReason::UnknownSentence,
            M::BadLength => RejectReason::BadLength,
            M::UnsupportedVersion => RejectReason::UnsupportedVersion,
            M::Resync => RejectReason::Resync,
            M::Overlong => RejectReason::Overlong,
        }
    }
}

impl MotionSample {
    /// The checks that need no history: version, finiteness, status.
    pub fn check(&self) -> Result<(), RejectReason> {
        if self.version != FEED_FORMAT_VERSION {
            return Err(RejectReason::UnsupportedVersion);
        }
        let mut values = vec![
            self.time_s,
            self.heave_m,
            self.roll_rad,
            self.pitch_rad,
            self.yaw_rad,
        ];
        if let Some(r) = &self.rates {
            values.extend([r.heave_m_s, r.roll_rad_s, r.pitch_rad_s, r.yaw_rad_s]);
        }
        if let Some(a) = &self.accelerations {
            values.extend([a.heave_m_s2, a.roll_rad_s2, a.pitch_rad_s2, a.yaw_rad_s2]);
        }
        if values.iter().any(|v| !v.is_finite()) {
            return Err(RejectReason::NotFinite);
        }
        use cranetwin_dynamics::vessel::{MAX_EXCURSION_M, MAX_TILT_RAD};
        if self.roll_rad.abs() > MAX_TILT_RAD
            || self.pitch_rad.abs() > MAX_TILT_RAD
            || self.heave_m.abs() > MAX_EXCURSION_M
        {
            return Err(RejectReason::OutOfRange);
        }
        if self.status == SampleStatus::Invalid {
            return Err(RejectReason::Invalid);
        }
        Ok(())
    }

    /// A sample from an MRU decoder's reading (`cranetwin_mru`), with the
    /// time it gets: the sensor's (KM Binary's Unix time; `$PASHR`'s time
    /// of day on the UTC date nearest `received_unix_s`), else the arrival
    /// time. A quantity the format does not carry is zero (a VRU reports no
    /// heave; TSS1 no heading); rates and accelerations only when all four
    /// came. Only a reading without any motion is refused (`no_motion`):
    /// the caller runs [`Self::check`], which refuses invalid samples.
    pub fn from_reading(
        r: &cranetwin_mru::Reading,
        received_unix_s: f64,
    ) -> Result<MotionSample, RejectReason> {
        use cranetwin_mru::{Quality, SensorTime};
        if !r.has_motion() {
            return Err(RejectReason::NoMotion);
        }
        let time_s = match r.time {
            Some(SensorTime::UnixEpoch(t)) => t,
            Some(SensorTime::TimeOfDayUtc(tod)) => {
                let day = (received_unix_s / 86_400.0).floor() * 86_400.0;
                [day - 86_400.0, day, day + 86_400.0]
                    .map(|d| d + tod)
                    .into_iter()
                    .min_by(|a, b| {
                        (a - received_unix_s)
                            .abs()
                            .total_cmp(&(b - received_unix_s).abs())
                    })
                    .unwrap_or(received_unix_s)
            }
            None => received_unix_s,
        };
        let all = |v: &[Option<f64>; 4]| -> Option<[f64; 4]> { Some([v[0]?, v[1]?, v[2]?, v[3]?]) };
        Ok(MotionSample {
            version: FEED_FORMAT_VERSION,
            time_s,
            heave_m: r.heave_m.unwrap_or(0.0),
            roll_rad: r.roll_rad.unwrap_or(0.0),
            pitch_rad: r.pitch_rad.unwrap_or(0.0),
            yaw_rad: r.yaw_rad.unwrap_or(0.0),
            rates: all(&r.rates).map(|v| MotionRates {
                heave_m_s: v[0],
                roll_rad_s: v[1],
                pitch_rad_s: v[2],
                yaw_rad_s: v[3],
            }),
            accelerations: all(&r.accelerations).map(|v| MotionAccelerations {
                heave_m_s2: v[0],
                roll_rad_s2: v[1],
                pitch_rad_s2: v[2],
                yaw_rad_s2: v[3],
            }),
            status: match r.quality {
                Quality::Usable => SampleStatus::Ok,
                Quality::Degraded => SampleStatus::Degraded,
                Quality::Invalid => SampleStatus::Invalid,
            },
        })
    }

    /// Parses one Zenoh payload. JSON cannot carry NaN, so a sensor that
    /// lost a value sends `null`, which is malformed here.
    pub fn from_json(bytes: &[u8]) -> Result<MotionSample, RejectReason> {
        let s: MotionSample = serde_json::from_slice(bytes).map_err(|_| RejectReason::Malformed)?;
        s.check()?;
        Ok(s)
    }

    /// [`Self::from_json`] for one sample of an already parsed batch.
    pub fn from_json_value(v: serde_json::Value) -> Result<MotionSample, RejectReason> {
        let s: MotionSample = serde_json::from_value(v).map_err(|_| RejectReason::Malformed)?;
        s.check()?;
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> MotionSample {
        MotionSample {
            version: 1,
            time_s: 1_765_000_000.25,
            heave_m: 0.5,
            roll_rad: 0.02,
            pitch_rad: -0.01,
            yaw_rad: 0.0,
            rates: None,
            accelerations: None,
            status: SampleStatus::Ok,
        }
    }

    #[test]
    fn round_trips_and_names_its_rejections() {
        let s = sample();
        let json = serde_json::to_vec(&s).unwrap();
        assert_eq!(MotionSample::from_json(&json), Ok(s));
        assert_eq!(MotionSample::from_json(b"{"), Err(RejectReason::Malformed));
        let null_roll =
            br#"{"version":1,"time_s":1.0,"heave_m":0.0,"roll_rad":null,"pitch_rad":0.0}"#;
        assert_eq!(
            MotionSample::from_json(null_roll),
            Err(RejectReason::Malformed)
        );
        let v2 = MotionSample { version: 2, ..s };
        assert_eq!(v2.check(), Err(RejectReason::UnsupportedVersion));
        let nan = MotionSample {
            heave_m: f64::NAN,
            ..s
        };
        assert_eq!(nan.check(), Err(RejectReason::NotFinite));
        let bad = MotionSample {
            status: SampleStatus::Invalid,
            ..s
        };
        assert_eq!(bad.check(), Err(RejectReason::Invalid));
        // A capsized or flying vessel is a sensor fault; the thesis's 60°
        // roll is motion.
        let capsized = MotionSample {
            roll_rad: -1.6,
            ..s
        };
        assert_eq!(capsized.check(), Err(RejectReason::OutOfRange));
        let flying = MotionSample { heave_m: 60.0, ..s };
        assert_eq!(flying.check(), Err(RejectReason::OutOfRange));
        let rolled = MotionSample {
            roll_rad: 60f64.to_radians(),
            ..s
        };
        assert_eq!(rolled.check(), Ok(()));
    }

    #[test]
    fn a_time_of_day_takes_the_nearest_date() {
        let r = cranetwin_mru::Reading {
            time: Some(cranetwin_mru::SensorTime::TimeOfDayUtc(86_399.5)),
            roll_rad: Some(0.01),
            ..Default::default()
        };
        // Received just after midnight: the sample is from the day before.
        let received = 20_000.0 * 86_400.0 + 0.2;
        let s = MotionSample::from_reading(&r, received).unwrap();
        assert_eq!(s.time_s, 20_000.0 * 86_400.0 - 0.5);
        assert_eq!((s.heave_m, s.yaw_rad, s.rates), (0.0, 0.0, None));
        let nothing = cranetwin_mru::Reading::default();
        assert_eq!(
            MotionSample::from_reading(&nothing, received),
            Err(RejectReason::NoMotion)
        );
    }
}
