//! Controllers in closed loop with the engine's plants.

use cranetwin_control::controller::{ActuatorLimits, Controller, Measurement, Sampled, Setpoint};
use cranetwin_control::reference::{Profile, SmoothStep};
use cranetwin_control::smc::{SlidingMode, SlidingModeGains};
use cranetwin_dynamics::integrate::{Rk4, State};
use cranetwin_dynamics::model::LabGantry2dParams;
use cranetwin_dynamics::spec::{AnyPlant, ModelSpec};
use cranetwin_dynamics::{Environment, Plant, VesselState};
use nalgebra::{DMatrix, SVector};

fn thesis_lab_2d() -> Plant<LabGantry2dParams, 2> {
    match ModelSpec::thesis("lab_gantry_2d").unwrap().build().unwrap() {
        AnyPlant::LabGantry2d(p) => p,
        _ => unreachable!(),
    }
}

struct Trace {
    t: Vec<f64>,
    q: Vec<[f64; 2]>,
    u: Vec<f64>,
    s: Vec<f64>,
}

fn run_lab_2d(law: Box<dyn Controller<2>>, reference: &dyn Profile, seconds: f64) -> Trace {
    let plant = thesis_lab_2d();
    let mut ctl = Sampled::new(law, 1e-3, ActuatorLimits::none(1));
    let mut state = State::new([0.0, 0.2], [0.0, 0.0]);
    let env = Environment::<2>::calm();
    let h = 1e-3;
    let mut trace = Trace {
        t: vec![],
        q: vec![],
        u: vec![],
        s: vec![],
    };
    for k in 0..(seconds / h) as usize {
        let t = k as f64 * h;
        let r = reference.at(t);
        let sp = Setpoint {
            q: SVector::from([r.position, 0.0]),
            qd: SVector::from([r.velocity, 0.0]),
            qdd: SVector::from([r.acceleration, 0.0]),
        };
        let m = Measurement {
            t,
            q: state.q,
            qd: state.qd,
            vessel: VesselState::STILL,
        };
        let u = ctl.output(&m, &sp).unwrap()[0];
        let mut sys = |t: f64, q: &_, qd: &_| plant.acceleration(t, q, qd, &[u], &env);
        Rk4.step(&mut sys, t, h, &mut state).unwrap();
        trace.t.push(t + h);
        trace.q.push([state.q[0], state.q[1]]);
        trace.u.push(u);
        trace.s.push(ctl.law().signals()[0]);
    }
    trace
}

/// Sec. 4.3 1-SMC on the laboratory gantry (4.28) with the thesis's
/// surface weights of Sec. 4.4.4 (Γa = 1, Γu = 0.5, Λa = 40, Λu = −10):
/// the nominal model has no friction, the plant has the thesis's viscous
/// and Coulomb friction (the uncertainty the switching term covers).
#[test]
fn smc_moves_the_lab_trolley_and_suppresses_the_initial_sway() {
    let mut nominal = thesis_lab_2d();
    nominal.friction = cranetwin_dynamics::Friction::none();
    let gains = SlidingModeGains {
        gamma: DMatrix::from_row_slice(1, 2, &[1.0, 0.5]),
        lambda: DMatrix::from_row_slice(1, 2, &[40.0, -10.0]),
        phi: DMatrix::from_element(1, 1, 20.0),
        uncertainty_bound: 2.0,
        eta: 0.5,
        boundary_layer: 0.02,
    };
    let reference = SmoothStep::new(0.0, 1.0, 4.0).unwrap();
    let tr = run_lab_2d(
        Box::new(SlidingMode::new(nominal, gains, false)),
        &reference,
        12.0,
    );
    let last = tr.q.last().unwrap();
    eprintln!(
        "final {last:?}, max u {}, s0 {}",
        tr.u.iter().fold(0.0_f64, |a, b| a.max(b.abs())),
        tr.s[0]
    );
    assert!((last[0] - 1.0).abs() < 0.01, "x = {}", last[0]);
    // Sway: from 0.2 rad to below 0.01 rad by the end, no NaN anywhere.
    assert!(last[1].abs() < 0.01, "phi = {}", last[1]);
    assert!(tr.q.iter().all(|q| q[0].is_finite() && q[1].is_finite()));
    // The sliding variable reaches the boundary layer and stays there.
    let reach =
        tr.s.iter()
            .position(|s| s.abs() < 0.02)
            .expect("reaches the surface");
    assert!(tr.t[reach] < 2.0, "reached at {} s", tr.t[reach]);
    assert!(tr.s[reach..].iter().all(|s| s.abs() < 0.05));
    assert!(tr.u.iter().all(|u| u.is_finite()));
}
