//! `cranetwin bench engine`: a built-in speed test in the manner of
//! MuJoCo's `testspeed`. Simulates a model under its documented exercise
//! input (`cranetwin_dynamics::exercise`) with RK4, the controller input
//! held for each step, and reports per-RHS and per-step cost.

use std::hint::black_box;
use std::time::Instant;

use anyhow::{bail, Context};
use cranetwin_dynamics::exercise::{exercise_sea, Exercise};
use cranetwin_dynamics::integrate::Rk4;
use cranetwin_dynamics::spec::{AnyPlant, ModelSpec, MODEL_KINDS};
use cranetwin_dynamics::{Environment, Plant};
use nalgebra::SVector;
use serde::Serialize;

#[derive(Debug, Serialize)]
pub struct EngineReport {
    pub model: String,
    pub integrator: &'static str,
    pub simulated_s: f64,
    pub dt_s: f64,
    pub steps: usize,
    /// Right-hand-side evaluations (`q̈`), sea state given.
    pub ns_per_rhs: f64,
    /// One RK4 step: four RHS, the sea at the stage times, the state update.
    pub ns_per_rk4_step: f64,
    pub simulated_s_per_wall_s: f64,
    pub final_q: Vec<f64>,
    pub max_abs_coordinate_rate: f64,
}

pub fn engine(kind: &str, seconds: f64, dt: f64) -> anyhow::Result<EngineReport> {
    if !(seconds.is_finite() && seconds > 0.0) {
        bail!("--seconds must be positive, got {seconds}");
    }
    if !(dt.is_finite() && dt > 0.0 && dt <= seconds) {
        bail!("--dt must be positive and at most --seconds, got {dt}");
    }
    let Some(spec) = ModelSpec::thesis(kind) else {
        bail!(
            "unknown model {kind:?}; known models: {}",
            MODEL_KINDS.join(", ")
        );
    };
    let plant = spec.build()?;
    let report = match &plant {
        AnyPlant::LabGantry2d(p) => run(p, seconds, dt),
        AnyPlant::LabGantry3d(p) => run(p, seconds, dt),
        AnyPlant::Gantry2d(p) => run(p, seconds, dt),
        AnyPlant::Gantry3d(p) => run(p, seconds, dt),
        AnyPlant::Boom2d(p) => run(p, seconds, dt),
        AnyPlant::Boom3d(p) => run(p, seconds, dt),
    }
    .with_context(|| format!("the {kind} exercise faulted"))?;
    Ok(EngineReport {
        model: kind.to_string(),
        ..report
    })
}

fn run<M: Exercise<N>, const N: usize>(
    plant: &Plant<M, N>,
    seconds: f64,
    dt: f64,
) -> anyhow::Result<EngineReport> {
    let sea = exercise_sea::<M, N>();
    let steps = (seconds / dt).round() as usize;
    let mut state = plant.model.exercise_initial();
    let mut u = vec![0.0; M::ACTUATORS.len()];
    // Samples of (t, q, q̇, u, sea) for the RHS timing.
    let every = (steps / 1024).max(1);
    let mut samples = Vec::with_capacity(steps / every + 1);
    let mut max_rate: f64 = 0.0;
    // The sea at the last stage time: stages t+h/2 repeat, and a step's end
    // is the next step's start.
    let mut cached = (f64::NAN, Environment::<N>::calm());
    let started = Instant::now();
    for k in 0..steps {
        let t = k as f64 * dt;
        plant.model.exercise_input(t, &state.q, &state.qd, &mut u);
        if k % every == 0 {
            samples.push((t, state, u.clone()));
        }
        let mut system = |ts: f64, q: &SVector<f64, N>, qd: &SVector<f64, N>| {
            if ts != cached.0 {
                cached = (ts, Environment::with_vessel(sea.state_at(ts)));
            }
            plant.acceleration(ts, q, qd, &u, &cached.1)
        };
        Rk4.step(&mut system, t, dt, &mut state)?;
        max_rate = max_rate.max(state.qd.amax());
    }
    let wall = started.elapsed().as_secs_f64();

    // RHS alone, over states visited by the run.
    let envs: Vec<Environment<N>> = samples
        .iter()
        .map(|(t, _, _)| Environment::with_vessel(sea.state_at(*t)))
        .collect();
    let repeats = (200_000 / samples.len()).max(1);
    let rhs_started = Instant::now();
    for _ in 0..repeats {
        for ((t, s, u), env) in samples.iter().zip(envs.iter()) {
            black_box(plant.acceleration(*t, black_box(&s.q), black_box(&s.qd), u, env)?);
        }
    }
    let rhs_calls = repeats * samples.len();
    let rhs_wall = rhs_started.elapsed().as_secs_f64();

    Ok(EngineReport {
        model: M::KIND.to_string(),
        integrator: "rk4",
        simulated_s: steps as f64 * dt,
        dt_s: dt,
        steps,
        ns_per_rhs: rhs_wall / rhs_calls as f64 * 1e9,
        ns_per_rk4_step: wall / steps as f64 * 1e9,
        simulated_s_per_wall_s: steps as f64 * dt / wall,
        final_q: state.q.iter().copied().collect(),
        max_abs_coordinate_rate: max_rate,
    })
}
