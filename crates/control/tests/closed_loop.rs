//! Controllers in closed loop with the engine's plants.

use cranetwin_control::controller::{ActuatorLimits, Controller, Measurement, Sampled, Setpoint};
use cranetwin_control::fuzzy::{AdaptiveFuzzySlidingMode, AfsmcGains, RuleBase};
use cranetwin_control::reference::{Profile, SmoothStep};
use cranetwin_control::smc::{SlidingMode, SlidingModeGains};
use cranetwin_dynamics::integrate::{Rk4, State};
use cranetwin_dynamics::model::LabGantry2dParams;
use cranetwin_dynamics::signal::{Exogenous, Signal};
use cranetwin_dynamics::spec::{AnyPlant, ModelSpec};
use cranetwin_dynamics::vessel::{Sinusoid, StillVessel};
use cranetwin_dynamics::{CraneModel, Plant, VesselState};
use nalgebra::{DMatrix, DVector, SVector};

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
    run_lab_2d_with(
        law,
        reference,
        seconds,
        &Exogenous::with_vessel(Box::new(StillVessel)),
        |_| None,
    )
}

/// As `run_lab_2d`, with disturbances and a payload mass schedule.
fn run_lab_2d_with(
    law: Box<dyn Controller<2>>,
    reference: &dyn Profile,
    seconds: f64,
    exo: &Exogenous<2>,
    payload_at: impl Fn(f64) -> Option<f64>,
) -> Trace {
    let mut plant = thesis_lab_2d();
    let mut ctl = Sampled::new(law, 1e-3, ActuatorLimits::none(1));
    let mut state = State::new([0.0, 0.2], [0.0, 0.0]);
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
        if let Some(kg) = payload_at(t) {
            plant.model.set_payload_mass(kg).unwrap();
        }
        let mut sys = |t: f64, q: &_, qd: &_| plant.acceleration(t, q, qd, &[u], &exo.at(t));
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

/// Sec. 4.4.4: the AFSMC with the thesis's gains, rule base and bounds on
/// the laboratory gantry, without and with the bounded disturbances
/// (|d_x| ≤ 10 N, |d_φ| ≤ 20 N·m) and with the payload changing from 1.00
/// to 2.25 kg.
fn afsmc() -> Box<dyn Controller<2>> {
    let p = LabGantry2dParams::default();
    let gains = AfsmcGains {
        gamma: DVector::from_vec(vec![1.0, 0.5]),
        lambda: DVector::from_vec(vec![40.0, -10.0]),
        gamma_f: 5000.0,
        gamma_g: 1000.0,
        g_lower: 1.0 / (p.trolley_mass_kg + p.payload_mass_kg),
        phi: 250.0,
        k: 100.0,
        theta_f_bounds: (-200.0, 200.0),
        theta_g_bounds: (50.0, 150.0),
        theta_f0: 0.0,
        theta_g0: 100.0,
        boundary_layer: 0.0,
    };
    Box::new(AdaptiveFuzzySlidingMode::new(RuleBase::thesis(), gains))
}

fn check_afsmc(tr: &Trace, label: &str) {
    let last = tr.q.last().unwrap();
    let late_sway = tr.q[tr.q.len() - 2000..]
        .iter()
        .map(|q| q[1].abs())
        .fold(0.0, f64::max);
    eprintln!(
        "AFSMC {label}: final x {:.4}, sway in the last 2 s ≤ {late_sway:.4} rad",
        last[0]
    );
    assert!((last[0] - 1.0).abs() < 0.02, "{label}: x = {}", last[0]);
    assert!(late_sway < 0.02, "{label}: sway {late_sway}");
    assert!(tr.u.iter().all(|u| u.is_finite()));
}

#[test]
fn afsmc_tracks_and_suppresses_sway_with_disturbances_and_payload_changes() {
    let reference = SmoothStep::new(0.0, 1.0, 4.0).unwrap();
    let calm = run_lab_2d(afsmc(), &reference, 12.0);
    check_afsmc(&calm, "no disturbance");

    let mut exo = Exogenous::<2>::with_vessel(Box::new(StillVessel));
    // High-frequency bounded disturbances (the thesis gives only the
    // bounds). A torque of 20 N·m at the pendulum's own frequency
    // (√(g/l) = 3.5 rad/s) would exceed the payload's gravity torque
    // (m g l = 17.5 N·m/rad) and swing it out whatever the trolley does:
    // no actuator reaches the swing directly.
    exo.disturbance[0] = Signal::Sines {
        components: vec![Sinusoid::new(6.0, 31.0, 0.0), Sinusoid::new(4.0, 53.0, 1.0)],
    };
    exo.disturbance[1] = Signal::Sines {
        components: vec![
            Sinusoid::new(12.0, 37.0, 0.3),
            Sinusoid::new(8.0, 61.0, 2.0),
        ],
    };
    assert_eq!(
        (exo.disturbance[0].bound(), exo.disturbance[1].bound()),
        (10.0, 20.0)
    );
    let disturbed = run_lab_2d_with(afsmc(), &reference, 12.0, &exo, |_| None);
    check_afsmc(&disturbed, "with disturbances");

    // Loading during the move: 1.00 kg, then 2.25 kg from t = 5 s.
    let loaded = run_lab_2d_with(
        afsmc(),
        &reference,
        12.0,
        &Exogenous::with_vessel(Box::new(StillVessel)),
        |t| Some(if t < 5.0 { 1.0 } else { 2.25 }),
    );
    check_afsmc(&loaded, "payload 1.00 → 2.25 kg");
}
