//! Integrator behaviour on the crane models: RK4's fourth order, the
//! adaptive integrator against a tight reference, and faults instead of
//! panics or NaN when a model leaves its physical limits.

// Matrix entries read best as indexed loops.
#![allow(clippy::needless_range_loop)]

mod common;

use cranetwin_dynamics::exercise::Exercise;
use cranetwin_dynamics::integrate::{AdaptiveOptions, DormandPrince45, Rk4, State};
use cranetwin_dynamics::vessel::{RegularWaves, VesselMotion};
use cranetwin_dynamics::{CraneModel, Environment, Plant, StepError};

/// The 3-D boom on the chapter-6 sea with a constant luff torque.
fn boom_system(
    plant: &Plant<cranetwin_dynamics::model::BoomCrane3dParams, 5>,
) -> impl FnMut(
    f64,
    &nalgebra::SVector<f64, 5>,
    &nalgebra::SVector<f64, 5>,
) -> Result<nalgebra::SVector<f64, 5>, StepError>
       + '_ {
    let sea = RegularWaves::thesis_chapter6_boom();
    move |t, q, qd| {
        let env = Environment::with_vessel(sea.state_at(t));
        let mut u = [0.0; 3];
        plant.model.exercise_input(t, q, qd, &mut u);
        plant.acceleration(t, q, qd, &u, &env)
    }
}

fn boom_initial() -> State<5> {
    State::new([0.0, 0.5, 10.0, 0.05, -0.03], [0.1, 0.0, 0.0, 0.0, 0.0])
}

fn rk4_final(h: f64, t_end: f64) -> State<5> {
    let plant = common::boom_3d();
    let mut sys = boom_system(&plant);
    let mut s = boom_initial();
    let n = (t_end / h).round() as usize;
    for k in 0..n {
        Rk4.step(&mut sys, k as f64 * h, h, &mut s).unwrap();
    }
    s
}

fn reference(t_end: f64) -> State<5> {
    let plant = common::boom_3d();
    let mut sys = boom_system(&plant);
    let mut s = boom_initial();
    let dp = DormandPrince45::new(AdaptiveOptions {
        rtol: 1e-13,
        atol: 1e-13,
        ..Default::default()
    });
    dp.integrate(&mut sys, 0.0, t_end, &mut s, |_, _| {})
        .unwrap();
    s
}

fn error(a: &State<5>, b: &State<5>) -> f64 {
    ((a.q - b.q).norm_squared() + (a.qd - b.qd).norm_squared()).sqrt()
}

#[test]
fn rk4_is_fourth_order() {
    let t_end = 4.0;
    let reference = reference(t_end);
    let e1 = error(&rk4_final(0.02, t_end), &reference);
    let e2 = error(&rk4_final(0.01, t_end), &reference);
    let e3 = error(&rk4_final(0.005, t_end), &reference);
    let (r1, r2) = (e1 / e2, e2 / e3);
    eprintln!("RK4 errors {e1:e} {e2:e} {e3:e}, ratios {r1:.2} {r2:.2}");
    for r in [r1, r2] {
        assert!(
            (13.0..19.0).contains(&r),
            "halving h divided the error by {r}"
        );
    }
}

#[test]
fn adaptive_agrees_with_fine_rk4() {
    // RK4 at 0.5 ms has global error ~1e-10 here; the adaptive integrator at
    // rtol 1e-10 must land within 1e-7 of it.
    let t_end = 4.0;
    let plant = common::boom_3d();
    let mut sys = boom_system(&plant);
    let mut s = boom_initial();
    let stats = DormandPrince45::default()
        .integrate(&mut sys, 0.0, t_end, &mut s, |_, _| {})
        .unwrap();
    let fine = rk4_final(5e-4, t_end);
    assert!(error(&s, &fine) < 1e-7, "{:e}", error(&s, &fine));
    assert!(stats.accepted > 10 && stats.evaluations >= 6 * stats.accepted);
}

#[test]
fn leaving_a_limit_is_a_fault_and_leaves_the_state_unchanged() {
    // Hoisting hard: the rope shortens to zero and the step must fail.
    let plant = common::gantry_2d();
    let env = Environment::<3>::calm();
    let mut sys = |t: f64, q: &_, qd: &_| plant.acceleration(t, q, qd, &[0.0, -1.0e6], &env);
    let mut s = State::new([0.0, 0.5, 0.0], [0.0, -2.0, 0.0]);
    let mut fault = None;
    for k in 0..10_000 {
        let before = s;
        match Rk4.step(&mut sys, k as f64 * 1e-3, 1e-3, &mut s) {
            Ok(()) => assert!(s.q.iter().all(|v| v.is_finite())),
            Err(e) => {
                assert_eq!(s, before, "a failed step must not change the state");
                fault = Some(e);
                break;
            }
        }
    }
    match fault {
        Some(StepError::LimitLeft { coordinate, .. }) => assert_eq!(coordinate, "l"),
        other => panic!("expected a rope-length fault, got {other:?}"),
    }

    // A swing angle at π/2 is refused, NaN input is refused.
    let q = nalgebra::SVector::from([0.0, 5.0, 1.6]);
    let qd = nalgebra::SVector::zeros();
    assert!(matches!(
        plant.acceleration(0.0, &q, &qd, &[0.0, 0.0], &env),
        Err(StepError::LimitLeft {
            coordinate: "theta",
            ..
        })
    ));
    let q = nalgebra::SVector::from([0.0, 5.0, 0.1]);
    assert!(matches!(
        plant.acceleration(0.0, &q, &qd, &[f64::NAN, 0.0], &env),
        Err(StepError::NonFinite { .. })
    ));
}

#[test]
fn fixed_base_models_refuse_a_moving_vessel() {
    let plant = common::lab_2d();
    let mut env = Environment::<2>::calm();
    env.vessel.pose.heave = 0.1;
    let q = nalgebra::SVector::from([0.0, 0.1]);
    let r = plant.acceleration(0.0, &q, &nalgebra::SVector::zeros(), &[0.0], &env);
    assert!(matches!(r, Err(StepError::VesselOnFixedBase { .. })));
}

#[test]
fn payload_mass_change_is_validated_and_takes_effect() {
    let mut plant = common::gantry_2d();
    let q = nalgebra::SVector::from([0.0, 5.0, 0.1]);
    let qd = nalgebra::SVector::zeros();
    let env = Environment::<3>::calm();
    let before = plant.evaluate(0.0, &q, &qd, &[0.0, 0.0], &env).unwrap();
    assert!(plant.model.set_payload_mass(-1.0).is_err());
    assert!(plant.model.set_payload_mass(f64::NAN).is_err());
    assert_eq!(plant.model.payload_mass(), 20e3);
    plant.model.set_payload_mass(22e3).unwrap();
    let after = plant.evaluate(0.0, &q, &qd, &[0.0, 0.0], &env).unwrap();
    assert!((after.mass_matrix[(1, 1)] - 22e3).abs() < 1e-9);
    assert!((before.mass_matrix[(1, 1)] - 20e3).abs() < 1e-9);
}
