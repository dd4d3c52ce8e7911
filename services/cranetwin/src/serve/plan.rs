//! From a twin and a request to the scenario a run executes. A transfer is
//! a scenario like any file under `scenarios/`: the run stores it, and
//! `cranetwin simulate` on it repeats a run on a synthetic sea bit for bit.

use cranetwin_api::rest::{
    FeedTiming, MotionSource, Pace, Planner, SwayReference, TransferRequest, TwinCreate,
};
use cranetwin_dynamics::model::CoordinateKind;
use cranetwin_dynamics::spec::AnyPlant;
use cranetwin_twin::build::{self, BuildError};
use cranetwin_twin::scenario::{InitialState, ReferenceSpec, Scenario, SeaSpec};
use cranetwin_twin::MAX_STEPS;

use super::error::ApiError;

/// Longest run the service plans, s (a day at sea), within the engine's
/// limit of [`MAX_STEPS`] steps.
pub const MAX_RUN_S: f64 = 86_400.0;

/// Slowest storage or telemetry rate, Hz.
pub const MIN_RATE_HZ: f64 = 0.01;

/// Shortest physics step of a twin, s: the thesis steps at 0.5 ms, and a
/// run at this step still lasts up to 100 s within [`MAX_STEPS`].
pub const MIN_STEP_S: f64 = 1e-5;

/// Maps a scenario field to the twin document's name for it, so that an
/// error names what the client sent.
pub fn twin_field(scenario_field: &str) -> String {
    if let Some(rest) = scenario_field.strip_prefix("initial.q") {
        return format!("initial_q{rest}");
    }
    if scenario_field == "initial" {
        return "initial_q".to_string();
    }
    if let Some(rest) = scenario_field
        .strip_prefix("sea.")
        .or_else(|| scenario_field.strip_prefix("feed."))
    {
        return format!("motion.{rest}");
    }
    scenario_field.to_string()
}

fn invalid(e: BuildError) -> ApiError {
    ApiError::invalid(twin_field(&e.field), e.reason)
}

/// The sea of a scenario for a twin's motion source (live sources step on
/// the feed, see `LiveFeed`).
fn sea(motion: &MotionSource) -> SeaSpec {
    match motion {
        MotionSource::Still
        | MotionSource::Zenoh { .. }
        | MotionSource::Rest { .. }
        | MotionSource::Recorded { .. } => SeaSpec::Still,
        MotionSource::Regular { waves } => SeaSpec::Regular {
            waves: waves.clone(),
        },
        MotionSource::Replay { samples } => SeaSpec::Replay {
            samples: samples.clone(),
        },
        MotionSource::Irregular {
            sea,
            crane_position_m,
        } => SeaSpec::Irregular {
            sea: sea.clone(),
            crane_position_m: *crane_position_m,
        },
    }
}

fn record_every(step_s: f64, record_hz: f64) -> usize {
    ((1.0 / (record_hz * step_s)).round() as usize).max(1)
}

/// A feed key the bus can subscribe to: a canonical Zenoh key expression
/// (non-empty chunks, so no `//`, no leading or trailing `/`) naming one
/// key, so no wildcard (`*`, `$*`) and none of Zenoh's reserved `?` `#`.
/// Checked here, before anything is stored, so that a twin never holds a
/// key that a restart could not subscribe to.
fn feed_key(k: &str) -> Result<(), ApiError> {
    let refuse = |why: String| Err(ApiError::invalid("motion.key", why));
    if k.len() > 1024 {
        return refuse("at most 1024 bytes".into());
    }
    if k.contains(['*', '$', '?', '#']) {
        return refuse("must name one Zenoh key, without wildcards or `?`, `#`".into());
    }
    match zenoh::key_expr::keyexpr::new(k) {
        Ok(_) => Ok(()),
        Err(e) => refuse(format!("not a Zenoh key expression: {e}")),
    }
}

/// Checks what a twin document says beyond its syntax: names, rates, the
/// model's parameters, the controller's gains against the model, the
/// motion source. Nothing is created.
pub fn validate_twin(spec: &TwinCreate, current_q: &[f64]) -> Result<(), ApiError> {
    if spec.name.trim().is_empty() || spec.name.len() > 128 {
        return Err(ApiError::invalid("name", "must be 1 to 128 characters"));
    }
    if !cranetwin_api::bus::is_key_chunk(&spec.vessel) {
        return Err(ApiError::invalid(
            "vessel",
            "must be 1 to 128 letters, digits, '-', '_' or '.' (it is a Zenoh key chunk)",
        ));
    }
    for (field, v) in [
        ("step_s", spec.step_s),
        ("record_hz", spec.record_hz),
        ("telemetry_hz", spec.telemetry_hz),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(ApiError::invalid(
                field,
                format!("must be a positive finite number, got {v}"),
            ));
        }
    }
    if spec.step_s > 0.1 {
        return Err(ApiError::invalid(
            "step_s",
            "at most 0.1 s (RK4 on a swinging payload)",
        ));
    }
    if spec.step_s < MIN_STEP_S {
        return Err(ApiError::invalid(
            "step_s",
            format!("at least {MIN_STEP_S} s (a run takes at most {MAX_STEPS} steps)"),
        ));
    }
    for (field, v) in [
        ("record_hz", spec.record_hz),
        ("telemetry_hz", spec.telemetry_hz),
    ] {
        if v * spec.step_s > 1.0 {
            return Err(ApiError::invalid(
                field,
                format!("{v} Hz is faster than the physics step ({} s)", spec.step_s),
            ));
        }
    }
    for (field, v) in [
        ("record_hz", spec.record_hz),
        ("telemetry_hz", spec.telemetry_hz),
    ] {
        if v < MIN_RATE_HZ {
            return Err(ApiError::invalid(
                field,
                format!("at least {MIN_RATE_HZ} Hz (one sample in 100 s), got {v}"),
            ));
        }
    }
    if spec.record_hz > 1000.0 || spec.telemetry_hz > 100.0 {
        return Err(ApiError::invalid(
            if spec.record_hz > 1000.0 {
                "record_hz"
            } else {
                "telemetry_hz"
            },
            "at most 1000 Hz stored and 100 Hz of telemetry",
        ));
    }
    super::sensor::SensorPipeline::for_source(&spec.motion)
        .map_err(|(field, reason)| ApiError::invalid(field, reason))?;
    if let Some(timing) = spec.motion.feed_timing() {
        feed_timing(timing)?;
    }
    match &spec.motion {
        MotionSource::Zenoh { key: Some(k), .. } => feed_key(k)?,
        MotionSource::Recorded { run_id } if run_id.is_empty() || run_id.len() > 64 => {
            return Err(ApiError::invalid("motion.run_id", "must be a run id"));
        }
        _ => {}
    }
    if !(spec.planning.settle_s.is_finite() && spec.planning.settle_s >= 0.0) {
        return Err(ApiError::invalid(
            "planning.settle_s",
            "must be a non-negative finite number",
        ));
    }
    if spec.planning.settle_s > MAX_RUN_S || spec.planning.settle_s / spec.step_s > MAX_STEPS as f64
    {
        return Err(ApiError::invalid(
            "planning.settle_s",
            format!(
                "a run of {} s at step_s = {} s is longer than {MAX_RUN_S} s or {MAX_STEPS} steps",
                spec.planning.settle_s, spec.step_s
            ),
        ));
    }
    // The default planner, on a unit move: its own limits (positive
    // durations and bounds) are checked now rather than at every transfer.
    build::reference(
        0,
        &planner_reference(&spec.planning.planner, 0.0, 1.0, None),
    )
    .map_err(|e| {
        let leaf = e.field.rsplit('.').next().unwrap_or("planner");
        ApiError::invalid(format!("planning.planner.{leaf}"), e.reason)
    })?;
    // Build a run of one step at rest: this checks the model, the initial
    // state against the model's limits, the controller's gains against the
    // model and the sea.
    let plant = spec
        .model
        .build()
        .map_err(|e| ApiError::invalid(format!("model.{}", e.field), e.reason))?;
    let probe = scenario_from(
        spec,
        current_q,
        holds(&plant, current_q),
        spec.step_s,
        "validation",
    )?;
    cranetwin_twin::stepper(&probe, None).map_err(|e| match e {
        cranetwin_twin::RunError::Build(b) => invalid(b),
    })?;
    Ok(())
}

fn feed_timing(timing: FeedTiming) -> Result<(), ApiError> {
    let FeedTiming {
        timeout_s,
        playout_delay_s,
    } = timing;
    if !(timeout_s.is_finite() && timeout_s > 0.0 && timeout_s <= 60.0) {
        return Err(ApiError::invalid(
            "motion.timeout_s",
            "must be in (0, 60] s",
        ));
    }
    // A run further behind the feed than its timeout would fault on a
    // feed that is not silent.
    if !(playout_delay_s.is_finite() && (0.0..timeout_s).contains(&playout_delay_s)) {
        return Err(ApiError::invalid(
            "motion.playout_delay_s",
            format!("must be in [0, timeout_s = {timeout_s} s)"),
        ));
    }
    Ok(())
}

/// Every coordinate held where it is (swing angles at zero).
fn holds(plant: &AnyPlant, q: &[f64]) -> Vec<ReferenceSpec> {
    plant
        .coordinates()
        .iter()
        .enumerate()
        .map(|(i, c)| ReferenceSpec::Hold {
            value: if c.kind == CoordinateKind::SwingAngle {
                0.0
            } else {
                q.get(i).copied().unwrap_or(0.0)
            },
        })
        .collect()
}

fn scenario_from(
    spec: &TwinCreate,
    q: &[f64],
    reference: Vec<ReferenceSpec>,
    duration_s: f64,
    name: &str,
) -> Result<Scenario, ApiError> {
    Ok(Scenario {
        name: name.to_string(),
        description: format!("{} on {}", spec.name, spec.vessel),
        thesis: None,
        model: spec.model.clone(),
        initial: InitialState {
            q: q.to_vec(),
            q_dot: None,
        },
        duration_s,
        step_s: spec.step_s,
        sea: sea(&spec.motion),
        wind_velocity_m_s: spec.wind_velocity_m_s.clone(),
        wind: spec.wind.clone(),
        disturbance: None,
        payload_changes: Vec::new(),
        reference,
        controller: spec.controller.clone(),
        record_every: record_every(spec.step_s, spec.record_hz),
        surface_band: 1e-2,
    })
}

/// The reference of one coordinate moved from `from` to `to` by the
/// planner (`rope_end_m`: the rope length the transfer ends at, for
/// zero-vibration shaping).
fn planner_reference(
    planner: &Planner,
    from: f64,
    to: f64,
    rope_end_m: Option<f64>,
) -> ReferenceSpec {
    match planner {
        Planner::SmoothStep { duration_s } => ReferenceSpec::SmoothStep {
            from,
            to,
            duration_s: *duration_s,
            start_s: 0.0,
        },
        Planner::JerkLimited {
            max_velocity,
            max_acceleration,
            max_jerk,
            zv_shaping,
        } => ReferenceSpec::JerkLimited {
            from,
            to,
            max_velocity: *max_velocity,
            max_acceleration: *max_acceleration,
            max_jerk: *max_jerk,
            zv_rope_length_m: if *zv_shaping { rope_end_m } else { None },
            gravity_m_s2: 9.81,
            start_s: 0.0,
        },
    }
}

/// The scenario of a transfer from where the twin stands.
pub fn transfer(
    spec: &TwinCreate,
    current_q: &[f64],
    req: &TransferRequest,
    run_name: &str,
) -> Result<Scenario, ApiError> {
    if spec.motion.is_live() && req.pace == Pace::Fast {
        return Err(ApiError::invalid(
            "pace",
            "a live feed runs in real time; use \"realtime\"",
        ));
    }
    if req.target.is_empty() {
        return Err(ApiError::invalid(
            "target",
            "name at least one actuated coordinate",
        ));
    }
    let plant = spec
        .model
        .build()
        .map_err(|e| ApiError::invalid(format!("model.{}", e.field), e.reason))?;
    let coords = plant.coordinates();
    for (name, value) in &req.target {
        let field = format!("target.{name}");
        let Some(c) = coords.iter().find(|c| c.name == name) else {
            let names: Vec<&str> = coords
                .iter()
                .filter(|c| c.actuated)
                .map(|c| c.name)
                .collect();
            return Err(ApiError::invalid(
                field,
                format!(
                    "no such coordinate; the model's actuated ones are {}",
                    names.join(", ")
                ),
            ));
        };
        if !c.actuated {
            return Err(ApiError::invalid(
                field,
                "a swing angle is not a transfer target",
            ));
        }
        if !value.is_finite() {
            return Err(ApiError::invalid(field, "must be finite"));
        }
        if c.kind == CoordinateKind::RopeLength && *value <= 0.0 {
            return Err(ApiError::invalid(field, "a rope length must be positive"));
        }
    }
    let planner = req
        .planner
        .clone()
        .unwrap_or_else(|| spec.planning.planner.clone());
    let settle_s = req.settle_s.unwrap_or(spec.planning.settle_s);
    if !(settle_s.is_finite() && settle_s >= 0.0) {
        return Err(ApiError::invalid(
            "settle_s",
            "must be a non-negative finite number",
        ));
    }
    let sway = req.sway_reference.unwrap_or(spec.planning.sway_reference);
    // The rope length the transfer ends at, for zero-vibration shaping.
    let rope_end = coords
        .iter()
        .enumerate()
        .find(|(_, c)| c.kind == CoordinateKind::RopeLength)
        .map(|(i, c)| req.target.get(c.name).copied().unwrap_or(current_q[i]));
    let mut reference = Vec::with_capacity(coords.len());
    let mut end_s: f64 = 0.0;
    for (i, c) in coords.iter().enumerate() {
        let here = current_q[i];
        let r = match (req.target.get(c.name), c.kind) {
            (_, CoordinateKind::SwingAngle) => match sway {
                SwayReference::Zero => ReferenceSpec::Hold { value: 0.0 },
                SwayReference::VesselRoll => ReferenceSpec::VesselRoll { gain: 1.0 },
            },
            (Some(&to), _) => planner_reference(&planner, here, to, rope_end),
            (None, _) => ReferenceSpec::Hold { value: here },
        };
        if !matches!(
            r,
            ReferenceSpec::Hold { .. } | ReferenceSpec::VesselRoll { .. }
        ) {
            let profile = build::reference(i, &r).map_err(|e| {
                // `reference[i].duration_s` → the planner's field.
                let leaf = e.field.rsplit('.').next().unwrap_or("planner").to_string();
                ApiError::invalid(format!("planner.{leaf}"), e.reason)
            })?;
            end_s = end_s.max(profile.duration());
        }
        reference.push(r);
    }
    let duration_s = end_s + settle_s;
    if !(duration_s > 0.0 && duration_s <= MAX_RUN_S) {
        return Err(ApiError::invalid(
            "settle_s",
            format!("the run would last {duration_s} s; it must be in (0, {MAX_RUN_S}] s"),
        ));
    }
    if let MotionSource::Replay { samples } = &spec.motion {
        let end_s = samples.last().map_or(0.0, |r| r[0]);
        if duration_s > end_s {
            return Err(ApiError::invalid(
                "settle_s",
                format!(
                    "the run would last {duration_s} s, past the end of the twin's replayed series at {end_s} s"
                ),
            ));
        }
    }
    let steps = duration_s / spec.step_s;
    if steps > MAX_STEPS as f64 {
        // The planner's motion alone, or the settling after it.
        let field = if end_s / spec.step_s > MAX_STEPS as f64 {
            "planner"
        } else {
            "settle_s"
        };
        return Err(ApiError::invalid(
            field,
            format!(
                "the run would last {duration_s} s = {steps:.0} steps of the twin's step_s ({} s); at most {MAX_STEPS} steps",
                spec.step_s
            ),
        ));
    }
    scenario_from(spec, current_q, reference, duration_s, run_name)
}
