//! What the live-feed tests share: the scenario they run and a sensor
//! whose samples arrive late.

use cranetwin_twin::scenario::SeaSpec;
use cranetwin_twin::track::TrackSample;
use cranetwin_twin::Scenario;

/// The vessel's motion in the sensor's samples, rad/s.
pub const W_RAD_S: f64 = 1.1;
/// The sensor's period, s (20 Hz).
pub const PERIOD_S: f64 = 0.05;

/// The 6.3.1 2-SMC on the 3-D gantry, on a still sea (the feed moves the
/// vessel), for 6 s.
pub fn smc2_gantry_3d() -> Scenario {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/6.3.1-smc2-gantry-3d.json"
    );
    let mut s: Scenario = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    s.sea = SeaSpec::Still;
    s.duration_s = 6.0;
    s
}

/// The sensor's sample `i` on its own clock, from `start_s`: heave 0.3 m,
/// roll 0.02 rad, pitch 0.01 rad at [`W_RAD_S`], without rates; and when
/// it arrives on the run's clock, late by `latency_s` and a jitter of up
/// to 30 ms.
pub fn sensor(i: usize, start_s: f64, latency_s: f64) -> (f64, TrackSample) {
    let t = start_s + i as f64 * PERIOD_S;
    let late = latency_s + 0.03 * (((i * 7919) % 13) as f64 / 13.0);
    let w = W_RAD_S;
    (
        t + late,
        TrackSample {
            t,
            pose: [
                0.3 * (w * t).sin(),
                0.02 * (w * t).cos(),
                0.01 * (w * t).sin(),
                0.0,
            ],
            rate: None,
            acceleration: None,
        },
    )
}
