//! A second, independent formulation of every model's equations of motion:
//! the Lagrangian `L(q, q̇, t) = T − V` is built from the kinematics alone,
//! and Euler-Lagrange (3.1) is applied with hyper-dual second derivatives:
//!
//! `M_L = ∂²L/∂q̇²`,  `h_L = ∂²L/∂q̇∂q · q̇ + ∂²L/∂q̇∂t − ∂L/∂q`.
//!
//! The engine instead projects point accelerations (`Σ m Jᵀ a0`) and
//! Euler's rigid-body equations (`Ωᵀ(Iα0 + ω×Iω)`). Both must agree to
//! rounding on a vessel moving in all six degrees of freedom.

// Matrix entries read best as indexed loops.
#![allow(clippy::needless_range_loop)]

mod common;

use cranetwin_dynamics::model::{Bodies, CraneModel, VesselCoupling};
use cranetwin_dynamics::plant::vessel_arrays;
use cranetwin_dynamics::vessel::{rotation_zyx, RegularWaves, Sinusoid, VesselMotion};
use cranetwin_dynamics::Plant;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use num_dual::{Dual, DualNum, HyperDual64};

/// A sea moving every degree of freedom at different frequencies.
fn sea() -> RegularWaves {
    let s = |a, w, p| vec![Sinusoid::new(a, w, p)];
    RegularWaves {
        surge: s(0.3, 0.7, 0.1),
        sway: s(0.4, 0.9, 0.5),
        heave: s(1.2, 1.1, 0.2),
        roll: s(0.08, 0.8, 0.3),
        pitch: s(0.05, 1.3, 0.9),
        yaw: s(0.04, 0.6, 1.7),
    }
}

/// The pose at generic time `t`, restricted as the model feels it.
fn pose_at<M: CraneModel<N>, const N: usize, S: DualNum<f64> + Copy>(
    sea: &RegularWaves,
    t: S,
) -> [S; 6] {
    let chans = [
        &sea.surge, &sea.sway, &sea.heave, &sea.roll, &sea.pitch, &sea.yaw,
    ];
    let keep = |i: usize| match M::VESSEL {
        VesselCoupling::Full => true,
        VesselCoupling::TransversePlane => matches!(i, 1..=3),
        VesselCoupling::FixedBase => false,
    };
    std::array::from_fn(|i| {
        let mut v = S::zero();
        if keep(i) {
            for c in chans[i].iter() {
                v += (t * c.angular_frequency_rad_s + c.phase_rad).sin() * c.amplitude;
            }
        }
        v
    })
}

fn lagrangian<M: CraneModel<N>, const N: usize, S: DualNum<f64> + Copy>(
    plant: &Plant<M, N>,
    q: &SVector<S, N>,
    qd: &SVector<S, N>,
    t: S,
    sea: &RegularWaves,
) -> S {
    // An inner dual along time gives velocities: d/dt p(q(t), t).
    let qi: SVector<Dual<S, f64>, N> = SVector::from_fn(|i, _| Dual::new(q[i], qd[i]));
    let ti = Dual::new(t, S::one());
    let pose = pose_at::<M, N, _>(sea, ti);
    let rot = rotation_zyx(pose[3], pose[4], pose[5]);
    let r = Vector3::new(pose[0], pose[1], pose[2]);
    let mut b = Bodies::zeros();
    plant.model.kinematics(&qi, &mut b);
    let g = plant.model.gravity();
    let masses = plant.model.point_masses();
    let inertias = plant.model.rotor_inertias();
    let mut l = S::zero();
    for k in 0..M::POINTS {
        let p = r + rot * b.points[k].in_vessel + b.points[k].in_world;
        let v = p.map(|c| c.eps);
        l += v.dot(&v) * (0.5 * masses[k]) - p[2].re * (masses[k] * g);
    }
    for k in 0..M::ROTORS {
        let rw = rot * b.rotors[k].in_vessel;
        let r0: Matrix3<S> = rw.map(|c| c.re);
        let r1: Matrix3<S> = rw.map(|c| c.eps);
        let w = r0.transpose() * r1;
        let omega = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
        for a in 0..3 {
            l += omega[a] * omega[a] * (0.5 * inertias[k][a]);
        }
    }
    l
}

type H = HyperDual64;

fn euler_lagrange<M: CraneModel<N>, const N: usize>(
    plant: &Plant<M, N>,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
    t: f64,
    sea: &RegularWaves,
) -> (SMatrix<f64, N, N>, SVector<f64, N>) {
    let c = |x: f64| H::new(x, 0.0, 0.0, 0.0);
    let mut m = SMatrix::<f64, N, N>::zeros();
    let mut h = SVector::<f64, N>::zeros();
    for i in 0..N {
        for j in 0..N {
            let qh = q.map(c);
            let qdh = SVector::from_fn(|k, _| {
                H::new(qd[k], (k == i) as u8 as f64, (k == j) as u8 as f64, 0.0)
            });
            m[(i, j)] = lagrangian(plant, &qh, &qdh, c(t), sea).eps1eps2;
        }
        // d/dt ∂L/∂q̇_i at q̈ = 0: eps1 on q̇_i, eps2 along (q̇, 0, 1).
        let qh = SVector::from_fn(|k, _| H::new(q[k], 0.0, qd[k], 0.0));
        let qdh = SVector::from_fn(|k, _| H::new(qd[k], (k == i) as u8 as f64, 0.0, 0.0));
        let ddt = lagrangian(plant, &qh, &qdh, H::new(t, 0.0, 1.0, 0.0), sea).eps1eps2;
        // ∂L/∂q_i.
        let qh = SVector::from_fn(|k, _| H::new(q[k], (k == i) as u8 as f64, 0.0, 0.0));
        let dq = lagrangian(plant, &qh, &qd.map(c), c(t), sea).eps1;
        h[i] = ddt - dq;
    }
    (m, h)
}

fn check<M: CraneModel<N>, const N: usize>(plant: &Plant<M, N>) {
    let sea = sea();
    let mut rng = common::rng(7);
    for trial in 0..25 {
        let (q, qd) = common::random_state::<M, N>(&mut rng);
        let t = 0.37 * trial as f64;
        let vessel = plant
            .effective_vessel(t, &sea.state_at(t))
            .unwrap_or_default();
        let terms = plant.inertial_terms(&q, &qd, &vessel_arrays(&vessel));
        let (m_l, h_l) = euler_lagrange(plant, &q, &qd, t, &sea);
        let scale_m = m_l.norm();
        let scale_h = h_l.norm().max(scale_m * 1e-3);
        let em = (terms.mass_matrix - m_l).norm() / scale_m;
        let eh = (terms.bias - h_l).norm() / scale_h;
        assert!(em < 1e-12, "{}: M differs by {em:e} at q = {q:?}", M::KIND);
        assert!(
            eh < 1e-10,
            "{}: h differs by {eh:e} at q = {q:?}, t = {t}",
            M::KIND
        );

        // M is symmetric positive definite.
        let mm = terms.mass_matrix;
        assert_eq!(mm, mm.transpose());
        let eig = nalgebra::SymmetricEigen::new(nalgebra::DMatrix::from_iterator(
            N,
            N,
            mm.iter().copied(),
        ))
        .eigenvalues;
        assert!(
            eig.iter().all(|e| *e > 0.0),
            "{}: eigenvalues {eig:?}",
            M::KIND
        );
    }
}

#[test]
fn derived_equations_match_euler_lagrange_on_a_moving_vessel() {
    for_each_plant!(|plant| {
        check(&plant);
    });
}
