//! Criterion benchmarks of the engine's hot path for every model: `M` and
//! `h` (inertial terms), `q̈` (one right-hand side) and one RK4 step, at the
//! exercise state on the chapter-6 sea. Figures: BENCHMARKS.md.

use std::hint::black_box;

use cranetwin_dynamics::exercise::{exercise_sea, Exercise};
use cranetwin_dynamics::integrate::Rk4;
use cranetwin_dynamics::model::*;
use cranetwin_dynamics::plant::vessel_arrays;
use cranetwin_dynamics::{Environment, Plant};
use criterion::{criterion_group, criterion_main, Criterion};

fn bench_model<M: Exercise<N>, const N: usize>(c: &mut Criterion, plant: Plant<M, N>) {
    let sea = exercise_sea::<M, N>();
    let t = 1.3;
    let state = plant.model.exercise_initial();
    let mut u = vec![0.0; M::ACTUATORS.len()];
    plant.model.exercise_input(t, &state.q, &state.qd, &mut u);
    let env = Environment::with_vessel(sea.state_at(t));
    let vessel = vessel_arrays(&plant.effective_vessel(t, &env.vessel).unwrap());
    let mut group = c.benchmark_group(M::KIND);
    group.bench_function("mass_matrix_and_bias", |b| {
        b.iter(|| plant.inertial_terms(black_box(&state.q), black_box(&state.qd), &vessel))
    });
    group.bench_function("acceleration", |b| {
        b.iter(|| plant.acceleration(t, black_box(&state.q), black_box(&state.qd), &u, &env))
    });
    group.bench_function("rk4_step", |b| {
        b.iter(|| {
            let mut s = state;
            let mut system = |ts: f64, q: &_, qd: &_| {
                let env = Environment::with_vessel(sea.state_at(ts));
                plant.acceleration(ts, q, qd, &u, &env)
            };
            Rk4.step(&mut system, t, 1e-3, black_box(&mut s)).unwrap();
            s
        })
    });
    group.finish();
}

fn engine(c: &mut Criterion) {
    bench_model(c, Plant::new(LabGantry2dParams::default()).unwrap());
    bench_model(c, Plant::new(LabGantry3dParams::default()).unwrap());
    bench_model(c, Plant::new(GantryCrane2dParams::default()).unwrap());
    bench_model(c, Plant::new(GantryCrane3dParams::default()).unwrap());
    bench_model(c, Plant::new(BoomCrane2dParams::default()).unwrap());
    bench_model(c, Plant::new(BoomCrane3dParams::default()).unwrap());
}

criterion_group!(benches, engine);
criterion_main!(benches);
