//! The baselines in closed loop on the 2-D offshore gantry (Sec. 3.3.1,
//! thesis parameters and friction, still vessel): a 5 m cart move at a
//! 7 m rope. The anti-sway benefit of state feedback is a measured number.

use cranetwin_control::baseline::{Lqr, OpenLoop, Pid, PidGains};
use cranetwin_control::controller::{ActuatorLimits, Controller, Measurement, Sampled, Setpoint};
use cranetwin_control::reference::{Profile, SmoothStep};
use cranetwin_dynamics::integrate::{Rk4, State};
use cranetwin_dynamics::model::GantryCrane2dParams;
use cranetwin_dynamics::spec::{AnyPlant, ModelSpec};
use cranetwin_dynamics::{Environment, Plant, VesselState};
use nalgebra::{DMatrix, DVector, SVector};

fn plant() -> Plant<GantryCrane2dParams, 3> {
    match ModelSpec::thesis("gantry_2d").unwrap().build().unwrap() {
        AnyPlant::Gantry2d(p) => p,
        _ => unreachable!(),
    }
}

struct Outcome {
    final_y: f64,
    final_l: f64,
    /// Half the peak-to-peak swing from 7 s after the move (t ≥ 15 s): the
    /// oscillation left, without the small static offset that Coulomb
    /// friction on the cart leaves under any controller without integral
    /// action.
    residual_sway: f64,
    peak_sway: f64,
}

/// A 5 m cart move in 8 s (`travel_m = 5`) or a hold (`travel_m = 0`),
/// from a swing of `theta0` rad.
fn run(law: Box<dyn Controller<3>>, travel_m: f64, theta0: f64) -> Outcome {
    let plant = plant();
    let mut ctl = Sampled::new(law, 0.01, ActuatorLimits::none(2));
    let cart = SmoothStep::new(0.0, travel_m, 8.0).unwrap();
    let mut s = State::new([0.0, 7.0, theta0], [0.0; 3]);
    let env = Environment::<3>::calm();
    let h = 1e-3;
    let mut peak = 0.0_f64;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for k in 0..20_000 {
        let t = k as f64 * h;
        let r = cart.at(t);
        let sp = Setpoint {
            q: SVector::from([r.position, 7.0, 0.0]),
            qd: SVector::from([r.velocity, 0.0, 0.0]),
            qdd: SVector::from([r.acceleration, 0.0, 0.0]),
        };
        let m = Measurement {
            t,
            q: s.q,
            qd: s.qd,
            vessel: VesselState::STILL,
        };
        let u = ctl.output(&m, &sp).unwrap().to_vec();
        let mut sys = |t: f64, q: &_, qd: &_| plant.acceleration(t, q, qd, &u, &env);
        Rk4.step(&mut sys, t, h, &mut s).unwrap();
        peak = peak.max(s.q[2].abs());
        if t >= 15.0 {
            lo = lo.min(s.q[2]);
            hi = hi.max(s.q[2]);
        }
    }
    Outcome {
        final_y: s.q[0],
        final_l: s.q[1],
        residual_sway: 0.5 * (hi - lo),
        peak_sway: peak,
    }
}

fn nominal() -> Plant<GantryCrane2dParams, 3> {
    let mut p = plant();
    p.friction = cranetwin_dynamics::Friction::none();
    p
}

fn pid() -> Box<dyn Controller<3>> {
    Box::new(Pid::new(
        nominal(),
        vec![
            PidGains {
                kp: 2.6e4,
                ki: 2.0e3,
                kd: 4.7e4,
                integral_limit: 10.0,
            },
            PidGains {
                kp: 2.0e5,
                ki: 1.0e4,
                kd: 1.2e5,
                integral_limit: 1.0,
            },
        ],
    ))
}

fn lqr() -> Box<dyn Controller<3>> {
    // Bryson's rule: 0.1 m, 0.05 m, 0.005 rad; 1 m/s, 1 m/s, 0.03 rad/s;
    // 32 kN and 50 kN.
    let q = DMatrix::from_diagonal(&DVector::from_vec(vec![
        100.0, 400.0, 4.0e4, 1.0, 1.0, 1.1e3,
    ]));
    let r = DMatrix::from_diagonal(&DVector::from_vec(vec![1e-9, 4e-10]));
    Box::new(Lqr::design(nominal(), SVector::from([0.0, 7.0, 0.0]), &q, &r).unwrap())
}

#[test]
fn baselines_complete_the_move() {
    let pid = run(pid(), 5.0, 0.0);
    let lqr = run(lqr(), 5.0, 0.0);
    let open = run(Box::new(OpenLoop::new(nominal())), 5.0, 0.0);
    eprintln!(
        "5 m move: final y pid {:.3}, lqr {:.3}, open loop {:.3} m; peak sway pid {:.4}, lqr {:.4}, open loop {:.4} rad",
        pid.final_y, lqr.final_y, open.final_y, pid.peak_sway, lqr.peak_sway, open.peak_sway
    );
    for o in [&pid, &lqr] {
        assert!((o.final_y - 5.0).abs() < 0.05, "final y {}", o.final_y);
        assert!((o.final_l - 7.0).abs() < 0.05, "final l {}", o.final_l);
    }
    // Open loop: the nominal model has no friction, the plant has; without
    // feedback the cart stops short.
    assert!(
        open.final_y > 1.0 && open.final_y < 4.9,
        "open loop y {}",
        open.final_y
    );
    assert!(lqr.peak_sway < pid.peak_sway);
}

/// From an 8° swing (the initial sway of Sec. 5.3.4), holding position:
/// the PID never looks at the sway, LQR damps it.
#[test]
fn lqr_damps_the_sway_that_pid_leaves() {
    let theta0 = 8f64.to_radians();
    let pid = run(pid(), 0.0, theta0);
    let lqr = run(lqr(), 0.0, theta0);
    eprintln!(
        "8° swing, 15-20 s later: pid {:.5} rad, lqr {:.5} rad",
        pid.residual_sway, lqr.residual_sway
    );
    assert!(
        lqr.residual_sway < 0.1 * pid.residual_sway,
        "lqr {} vs pid {}",
        lqr.residual_sway,
        pid.residual_sway
    );
    assert!(pid.residual_sway > 1e-3);
}
