//! Sec. 4.5.4: the second-order sliding-mode velocity observer and the
//! observer-based super-twisting 2-SMC on the laboratory 3-D overhead
//! gantry, with the thesis's nominal parameters (which differ from the
//! plant's) and its tanh path (4.46).

use cranetwin_control::controller::{ActuatorLimits, Measurement, Sampled, Setpoint};
use cranetwin_control::reference::{Profile, TanhPath};
use cranetwin_control::super_twisting::{
    ObserverGains, SuperTwisting, SuperTwistingGains, VelocityObserver,
};
use cranetwin_dynamics::integrate::{Rk4, State};
use cranetwin_dynamics::model::LabGantry3dParams;
use cranetwin_dynamics::spec::{AnyPlant, ModelSpec};
use cranetwin_dynamics::{Environment, Friction, Plant, VesselState};
use nalgebra::{DMatrix, SVector};

/// The plant with the thesis's friction (D_x = 0.17, D_y = 0.04, P_x = 0.90, P_y = 0.45).
fn plant() -> Plant<LabGantry3dParams, 4> {
    match ModelSpec::thesis("lab_gantry_3d").unwrap().build().unwrap() {
        AnyPlant::LabGantry3d(p) => p,
        _ => unreachable!(),
    }
}

/// The thesis's nominal model: M̂x = 7, M̂y = 6, m̂p = 1 kg, l̂ = 0.75 m,
/// D̂x = 0.15, D̂y = 0.05, P̂x = 0.1, P̂y = 0.5.
fn nominal() -> Plant<LabGantry3dParams, 4> {
    let params = LabGantry3dParams {
        x_moving_mass_kg: 7.0,
        y_moving_mass_kg: 6.0,
        payload_mass_kg: 1.0,
        rope_length_m: 0.75,
        ..LabGantry3dParams::default()
    };
    let friction = Friction {
        viscous: [0.15, 0.05, 0.0, 0.0],
        coulomb: [0.1, 0.5, 0.0, 0.0],
        ..Friction::none()
    };
    Plant::with_forces(params, friction, Default::default()).unwrap()
}

fn observer(x1: SVector<f64, 4>, x2: SVector<f64, 4>) -> VelocityObserver<LabGantry3dParams, 4> {
    // Ψ_M = 60: γ = 1.5 √60, κ = 1.1 · 60.
    // Ten Euler substeps per 1 ms sample: the switching term κ sign(·)
    // chatters by about κ h per substep.
    VelocityObserver::new(nominal(), ObserverGains::from_bound(4, 60.0), x1, x2, 10)
}

#[test]
fn observer_estimates_converge_from_wrong_initial_values() {
    let plant = plant();
    let mut s = State::new([0.0, 0.0, 0.05, -0.05], [0.2, -0.1, 0.0, 0.0]);
    let mut obs = observer(s.q, SVector::from([-1.0, 1.0, 0.5, -0.5]));
    let env = Environment::<4>::calm();
    let h = 1e-3;
    let mut worst_after_1s: f64 = 0.0;
    let initial_error = (obs.estimates().1 - s.qd).amax();
    for k in 0..5000 {
        let t = k as f64 * h;
        let u = [3.0 * (1.3 * t).sin(), 2.0 * (0.8 * t).cos()];
        let m = Measurement {
            t,
            q: s.q,
            qd: s.qd,
            vessel: VesselState::STILL,
        };
        let est = obs.update(&m, &u).unwrap();
        if t >= 1.0 {
            worst_after_1s = worst_after_1s.max((est - s.qd).amax());
        }
        let mut sys = |t: f64, q: &_, qd: &_| plant.acceleration(t, q, qd, &u, &env);
        Rk4.step(&mut sys, t, h, &mut s).unwrap();
    }
    eprintln!(
        "velocity estimate error: initial {initial_error:.3}, worst after 1 s {worst_after_1s:.4}"
    );
    assert!(initial_error >= 1.0);
    assert!(worst_after_1s < 0.05, "{worst_after_1s}");
}

#[test]
fn observer_based_2smc_tracks_the_tanh_path() {
    let plant = plant();
    let path = TanhPath::thesis();
    let (px, py) = (path.x(), path.y());
    // Start at (−1, −1) as the thesis does, at rest; the observer believes
    // the crane is moving.
    let mut s = State::new([-1.0, -1.0, 0.0, 0.0], [0.0; 4]);
    let obs = observer(s.q, SVector::from([0.3, -0.3, 0.2, 0.2]));
    let gains = SuperTwistingGains {
        // Γa = I, Γu = 0.1 I, Λa = 10 I, Λu = −I; μ = 30, ρ = 15.
        gamma: DMatrix::from_row_slice(2, 4, &[1.0, 0.0, 0.1, 0.0, 0.0, 1.0, 0.0, 0.1]),
        lambda: DMatrix::from_row_slice(2, 4, &[10.0, 0.0, -1.0, 0.0, 0.0, 10.0, 0.0, -1.0]),
        rho: vec![15.0, 15.0],
        mu: vec![30.0, 30.0],
    };
    let law = SuperTwisting::with_observer(gains, obs);
    let mut ctl = Sampled::new(Box::new(law), 1e-3, ActuatorLimits::none(2));
    let env = Environment::<4>::calm();
    let h = 1e-3;
    let (mut worst_track, mut worst_sway): (f64, f64) = (0.0, 0.0);
    for k in 0..8000 {
        let t = k as f64 * h;
        let (rx, ry) = (px.at(t), py.at(t));
        let sp = Setpoint {
            q: SVector::from([rx.position, ry.position, 0.0, 0.0]),
            qd: SVector::from([rx.velocity, ry.velocity, 0.0, 0.0]),
            qdd: SVector::from([rx.acceleration, ry.acceleration, 0.0, 0.0]),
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
        if t >= 2.0 {
            let (rx, ry) = (px.at(t + h), py.at(t + h));
            worst_track = worst_track.max(
                (s.q[0] - rx.position)
                    .abs()
                    .max((s.q[1] - ry.position).abs()),
            );
        }
        worst_sway = worst_sway.max(s.q[2].abs().max(s.q[3].abs()));
    }
    eprintln!("tanh path: worst tracking error after 2 s {worst_track:.4} m, worst sway {worst_sway:.4} rad, final {:?}", s.q);
    // Measured: 0.047 m and 0.22 rad. The surface mixes sway into s
    // (Γu = 0.1, Λu = −1), so on s = 0 the cart error follows θ/10.
    assert!(worst_track < 0.06, "{worst_track}");
    assert!(worst_sway < 0.3, "{worst_sway}");
    assert!((s.q[0] - 1.0).abs() < 0.02 && (s.q[1] - 3f64.tanh()).abs() < 0.02);
}
