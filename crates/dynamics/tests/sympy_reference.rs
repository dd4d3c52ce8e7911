//! The 3-D offshore boom on a moving vessel against an independent SymPy
//! derivation (symbolic time derivatives, not dual numbers), committed as
//! `tests/reference/boom_3d_sympy.json` with its generator beside it.

// Matrix entries read best as indexed loops.
#![allow(clippy::needless_range_loop)]

mod common;

use cranetwin_dynamics::exercise::Exercise;
use cranetwin_dynamics::integrate::Rk4;
use cranetwin_dynamics::plant::vessel_arrays;
use cranetwin_dynamics::spec::{AnyPlant, ModelSpec};
use cranetwin_dynamics::vessel::{Pose6, RegularWaves, VesselMotion, VesselState};
use cranetwin_dynamics::Environment;
use nalgebra::SVector;
use serde_json::Value;

fn reference() -> Value {
    serde_json::from_str(include_str!("reference/boom_3d_sympy.json")).unwrap()
}

fn vec_of(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn heave_roll_pitch(v: &[f64]) -> Pose6 {
    Pose6 {
        heave: v[0],
        roll: v[1],
        pitch: v[2],
        ..Pose6::default()
    }
}

#[test]
fn mass_matrix_and_bias_match_sympy() {
    let plant = common::boom_3d();
    let r = reference();
    for s in r["states"].as_array().unwrap() {
        let q = SVector::<f64, 5>::from_vec(vec_of(&s["q"]));
        let qd = SVector::<f64, 5>::from_vec(vec_of(&s["q_dot"]));
        let vessel = VesselState {
            pose: heave_roll_pitch(&vec_of(&s["heave_roll_pitch"])),
            rate: heave_roll_pitch(&vec_of(&s["rates"])),
            acceleration: heave_roll_pitch(&vec_of(&s["accelerations"])),
        };
        let t = plant.inertial_terms(&q, &qd, &vessel_arrays(&vessel));
        let m_ref = vec_of(&s["mass_matrix"]);
        let h_ref = vec_of(&s["bias_inertial"]);
        let m_scale = m_ref.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
        let h_scale = h_ref.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
        for i in 0..5 {
            for j in 0..5 {
                let d = (t.mass_matrix[(i, j)] - m_ref[5 * i + j]).abs();
                assert!(
                    d < 1e-12 * m_scale,
                    "m{}{}: {} vs {}",
                    i + 1,
                    j + 1,
                    t.mass_matrix[(i, j)],
                    m_ref[5 * i + j]
                );
            }
            let d = (t.bias[i] - h_ref[i]).abs();
            assert!(
                d < 1e-11 * h_scale,
                "h{}: {} vs {}",
                i + 1,
                t.bias[i],
                h_ref[i]
            );
        }
    }
}

#[test]
fn exercise_trajectory_matches_sympy_rk4() {
    // With the thesis's viscous friction, as the generator integrates it.
    let plant = match ModelSpec::thesis("boom_3d").unwrap().build().unwrap() {
        AnyPlant::Boom3d(p) => p,
        _ => unreachable!(),
    };
    let r = reference();
    let run = &r["exercise_rk4"];
    let dt = run["dt_s"].as_f64().unwrap();
    let steps = run["steps"].as_u64().unwrap() as usize;
    let sea = RegularWaves::thesis_chapter6_boom();
    let mut s = plant.model.exercise_initial();
    let mut u = [0.0; 3];
    for k in 0..steps {
        let t = k as f64 * dt;
        plant.model.exercise_input(t, &s.q, &s.qd, &mut u);
        let mut sys = |ts: f64, q: &_, qd: &_| {
            plant.acceleration(ts, q, qd, &u, &Environment::with_vessel(sea.state_at(ts)))
        };
        Rk4.step(&mut sys, t, dt, &mut s).unwrap();
    }
    let q_ref = vec_of(&run["final_q"]);
    for i in 0..5 {
        assert!(
            (s.q[i] - q_ref[i]).abs() < 1e-12,
            "q{i}: {} vs {}",
            s.q[i],
            q_ref[i]
        );
    }
}
