//! `cranetwin bench engine`: a built-in speed test in the manner of
//! MuJoCo's `testspeed`. Simulates a model under its documented exercise
//! input (`cranetwin_dynamics::exercise`) with RK4, the controller input
//! held for each step, and reports per-RHS and per-step cost.

use std::hint::black_box;
use std::time::Instant;

use anyhow::{bail, Context};
use cranetwin_dynamics::exercise::{exercise_sea, Exercise};
use cranetwin_dynamics::integrate::{AdaptiveOptions, DormandPrince45, Rk4};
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
    /// Accepted steps.
    pub steps: usize,
    /// Right-hand-side evaluations during the run.
    pub rhs_evaluations: usize,
    /// Wall time of the run, s.
    pub wall_s: f64,
    /// Right-hand-side evaluations (`q̈`), sea state given.
    pub ns_per_rhs: f64,
    /// One RK4 step: four RHS, the sea at the stage times, the state update.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ns_per_rk4_step: Option<f64>,
    pub simulated_s_per_wall_s: f64,
    pub final_q: Vec<f64>,
    pub max_abs_coordinate_rate: f64,
}

pub fn engine(
    kind: &str,
    seconds: f64,
    dt: f64,
    integrator: &str,
    tol: f64,
) -> anyhow::Result<EngineReport> {
    let adaptive = match integrator {
        "rk4" => None,
        "dopri45" if tol.is_finite() && tol > 0.0 => Some(tol),
        "dopri45" => bail!("--tol must be positive, got {tol}"),
        other => bail!("unknown --integrator {other:?} (expected rk4 or dopri45)"),
    };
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
        AnyPlant::LabGantry2d(p) => run(p, seconds, dt, adaptive),
        AnyPlant::LabGantry3d(p) => run(p, seconds, dt, adaptive),
        AnyPlant::Gantry2d(p) => run(p, seconds, dt, adaptive),
        AnyPlant::Gantry3d(p) => run(p, seconds, dt, adaptive),
        AnyPlant::Boom2d(p) => run(p, seconds, dt, adaptive),
        AnyPlant::Boom3d(p) => run(p, seconds, dt, adaptive),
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
    adaptive: Option<f64>,
) -> anyhow::Result<EngineReport> {
    if let Some(tol) = adaptive {
        return run_adaptive(plant, seconds, tol);
    }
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
        rhs_evaluations: 4 * steps,
        wall_s: wall,
        ns_per_rhs: rhs_wall / rhs_calls as f64 * 1e9,
        ns_per_rk4_step: Some(wall / steps as f64 * 1e9),
        simulated_s_per_wall_s: steps as f64 * dt / wall,
        final_q: state.q.iter().copied().collect(),
        max_abs_coordinate_rate: max_rate,
    })
}

/// The same exercise with the adaptive Dormand-Prince 5(4) pair (the method
/// of SciPy's `solve_ivp(method="RK45")`), the input a continuous function
/// of the state.
fn run_adaptive<M: Exercise<N>, const N: usize>(
    plant: &Plant<M, N>,
    seconds: f64,
    tol: f64,
) -> anyhow::Result<EngineReport> {
    let sea = exercise_sea::<M, N>();
    let mut state = plant.model.exercise_initial();
    let mut u = vec![0.0; M::ACTUATORS.len()];
    let mut system = |t: f64, q: &SVector<f64, N>, qd: &SVector<f64, N>| {
        plant.model.exercise_input(t, q, qd, &mut u);
        plant.acceleration(t, q, qd, &u, &Environment::with_vessel(sea.state_at(t)))
    };
    let dp = DormandPrince45::new(AdaptiveOptions {
        rtol: tol,
        atol: tol,
        max_step: seconds,
        ..AdaptiveOptions::default()
    });
    let mut max_rate: f64 = 0.0;
    let started = Instant::now();
    let stats = dp.integrate(&mut system, 0.0, seconds, &mut state, |_, s| {
        max_rate = max_rate.max(s.qd.amax());
    })?;
    let wall = started.elapsed().as_secs_f64();
    Ok(EngineReport {
        model: M::KIND.to_string(),
        integrator: "dopri45",
        simulated_s: seconds,
        dt_s: seconds / stats.accepted.max(1) as f64,
        steps: stats.accepted,
        rhs_evaluations: stats.evaluations,
        wall_s: wall,
        ns_per_rhs: wall / stats.evaluations.max(1) as f64 * 1e9,
        ns_per_rk4_step: None,
        simulated_s_per_wall_s: seconds / wall,
        final_q: state.q.iter().copied().collect(),
        max_abs_coordinate_rate: max_rate,
    })
}
