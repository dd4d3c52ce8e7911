//! Linearisation: exact Jacobians against the thesis's printed matrices and
//! against central finite differences of the nonlinear right-hand side.

// Matrix entries read best as indexed loops.
#![allow(clippy::needless_range_loop)]

mod common;

use cranetwin_dynamics::linearize::{jacobian, teixeira_zak, OperatingPoint};
use cranetwin_dynamics::model::{BoomCrane2dParams, GantryCrane2dParams};
use cranetwin_dynamics::vessel::{RegularWaves, Sinusoid, VesselMotion};
use cranetwin_dynamics::{CraneModel, Environment, Friction, Plant, VesselState, WindDrag};
use nalgebra::SVector;

fn gantry_2d_thesis() -> Plant<GantryCrane2dParams, 3> {
    let friction = Friction {
        viscous: [600.0, 200.0, 100.0],
        ..Friction::none()
    };
    Plant::with_forces(
        GantryCrane2dParams::default(),
        friction,
        WindDrag::thesis(12.0),
    )
    .unwrap()
}

/// Sec. 3.3.1 about x0 = [0, L, 0, 0, 0, 0], L = 7 m, u0 = [0, −m_p g]:
/// A = [0 I; A3 A4], B = [0; B2], D = [0; D2] as printed.
#[test]
fn gantry_2d_matches_printed_a3_a4_b2_d2() {
    let plant = gantry_2d_thesis();
    let p = &plant.model;
    let (mc, mp, g, big_l) = (p.cart_mass_kg, p.payload_mass_kg, p.gravity_m_s2, 7.0);
    let (kcy, kcl, kct) = (600.0, 200.0, 100.0);
    let op = OperatingPoint {
        q: [0.0, big_l, 0.0],
        qd: [0.0; 3],
        u: vec![0.0, -mp * g],
        vessel: VesselState::STILL,
        wind_velocity_m_s: [0.0; 2],
    };
    let lin = jacobian(&plant, &op).unwrap();
    // An equilibrium: f(x0, u0) = 0.
    assert!(lin.f0.amax() < 1e-9, "f0 = {}", lin.f0);
    let a3 = [
        [0.0, 0.0, mp * g / mc],
        [0.0, 0.0, 0.0],
        [0.0, 0.0, -(mc + mp) * g / (mc * big_l)],
    ];
    // The print has −K_cy/m_p for A4[1,1]; −M⁻¹K gives −K_cy/m_c (M⁻¹ at
    // θ = 0 has 1/m_c in its corner). See docs/models.md.
    let a4_printed_11 = -kcy / mp;
    let a4 = [
        [-kcy / mc, 0.0, kct / (mc * big_l)],
        [0.0, -kcl / mp, 0.0],
        [
            kcy / (mc * big_l),
            0.0,
            -(mc + mp) * kct / (mc * mp * big_l * big_l),
        ],
    ];
    let b2 = [[1.0 / mc, 0.0], [0.0, 1.0 / mp], [-1.0 / (mc * big_l), 0.0]];
    let d2 = [
        [-1.0 / mc, 0.0, 1.0 / (mc * big_l)],
        [0.0, -1.0 / mp, 0.0],
        [
            1.0 / (mc * big_l),
            0.0,
            -(mc + mp) / (mc * mp * big_l * big_l),
        ],
    ];
    let rel = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-6);
    for i in 0..3 {
        for j in 0..3 {
            assert!(rel(lin.a[(i, j)], 0.0), "upper-left block");
            assert!(
                rel(lin.a[(i, 3 + j)], (i == j) as u8 as f64),
                "upper-right block"
            );
            assert!(
                rel(lin.a[(3 + i, j)], a3[i][j]),
                "A3[{i}][{j}] = {} vs {}",
                lin.a[(3 + i, j)],
                a3[i][j]
            );
            assert!(
                rel(lin.a[(3 + i, 3 + j)], a4[i][j]),
                "A4[{i}][{j}] = {} vs {}",
                lin.a[(3 + i, 3 + j)],
                a4[i][j]
            );
            assert!(rel(lin.d[(3 + i, j)], d2[i][j]), "D2[{i}][{j}]");
        }
        for j in 0..2 {
            assert!(rel(lin.b[(3 + i, j)], b2[i][j]), "B2[{i}][{j}]");
            assert_eq!(lin.b[(i, j)], 0.0);
        }
    }
    assert!(!rel(lin.a[(3, 3)], a4_printed_11));
}

/// A sea with every degree of freedom moving.
fn sea() -> RegularWaves {
    let s = |a, w| vec![Sinusoid::new(a, w, 0.3)];
    RegularWaves {
        surge: s(0.2, 0.7),
        sway: s(0.3, 0.9),
        heave: s(0.8, 1.1),
        roll: s(0.06, 0.8),
        pitch: s(0.04, 1.3),
        yaw: s(0.03, 0.6),
    }
}

fn f<M: CraneModel<N>, const N: usize>(
    plant: &Plant<M, N>,
    x: &[f64],
    u: &[f64],
    d: &[f64],
    env: &Environment<N>,
) -> Vec<f64> {
    let q = SVector::<f64, N>::from_fn(|i, _| x[i]);
    let qd = SVector::<f64, N>::from_fn(|i, _| x[N + i]);
    let mut env = *env;
    env.disturbance = std::array::from_fn(|i| d[i]);
    // Coulomb friction is excluded from the linearisation: compare with it off.
    let qdd = plant.acceleration(0.0, &q, &qd, u, &env).unwrap();
    qd.iter().chain(qdd.iter()).copied().collect()
}

fn check_fd<M: CraneModel<N>, const N: usize>(plant: &Plant<M, N>) {
    let mut rng = common::rng(21);
    let sea = sea();
    for trial in 0..10 {
        let (q, qd) = common::random_state::<M, N>(&mut rng);
        let vessel = plant
            .effective_vessel(0.0, &sea.state_at(0.7 * trial as f64))
            .unwrap_or_default();
        let u: Vec<f64> = (0..plant.inputs())
            .map(|k| 100.0 * (k as f64 + 1.0))
            .collect();
        let env = Environment {
            vessel,
            wind_velocity_m_s: [4.0, -2.0],
            disturbance: [0.0; N],
        };
        let op = OperatingPoint {
            q: q.into(),
            qd: qd.into(),
            u: u.clone(),
            vessel,
            wind_velocity_m_s: env.wind_velocity_m_s,
        };
        let lin = jacobian(plant, &op).unwrap();
        let x0: Vec<f64> = q.iter().chain(qd.iter()).copied().collect();
        let d0 = vec![0.0; N];
        let f0 = f(plant, &x0, &u, &d0, &env);
        for r in 0..2 * N {
            assert!((lin.f0[r] - f0[r]).abs() < 1e-9 * f0[r].abs().max(1.0));
        }
        let fd = |perturb: &dyn Fn(f64) -> Vec<f64>, h: f64| -> Vec<f64> {
            let p = perturb(h);
            let m = perturb(-h);
            p.iter()
                .zip(m.iter())
                .map(|(a, b)| (a - b) / (2.0 * h))
                .collect()
        };
        for k in 0..2 * N {
            let col = fd(
                &|h| {
                    let mut x = x0.clone();
                    x[k] += h;
                    f(plant, &x, &u, &d0, &env)
                },
                1e-6,
            );
            for r in 0..2 * N {
                let exact = lin.a[(r, k)];
                assert!(
                    (exact - col[r]).abs() <= 1e-5 * exact.abs().max(1.0),
                    "{}: A[{r},{k}] exact {exact} fd {}",
                    M::KIND,
                    col[r]
                );
            }
        }
        for k in 0..plant.inputs() {
            let col = fd(
                &|h| {
                    let mut uu = u.clone();
                    uu[k] += h;
                    f(plant, &x0, &uu, &d0, &env)
                },
                1e-3,
            );
            for r in 0..2 * N {
                assert!(
                    (lin.b[(r, k)] - col[r]).abs() <= 1e-7 * lin.b[(r, k)].abs() + 1e-9,
                    "{}: B[{r},{k}] exact {} fd {}",
                    M::KIND,
                    lin.b[(r, k)],
                    col[r]
                );
            }
        }
        for k in 0..N {
            let col = fd(
                &|h| {
                    let mut d = d0.clone();
                    d[k] += h;
                    f(plant, &x0, &u, &d, &env)
                },
                1e-3,
            );
            for r in 0..2 * N {
                assert!(
                    (lin.d[(r, k)] - col[r]).abs() <= 1e-7 * lin.d[(r, k)].abs() + 1e-9,
                    "{}: D[{r},{k}]",
                    M::KIND
                );
            }
        }
    }
}

#[test]
fn exact_jacobians_match_finite_differences_for_every_model() {
    for_each_plant!(|plant| {
        let mut plant = plant;
        plant.friction.viscous = [0.3; _];
        plant.wind = WindDrag::thesis(2.0);
        check_fd(&plant);
    });
}

/// The method of [134] in Sec. 3.4.1: `A x0 = F(x0)` exactly, and for the
/// 2-D boom about x0 = [π/4, 1, 0, 0, 0, 0] the printed A3.
#[test]
fn teixeira_zak_boom_2d_against_printed_a3() {
    let friction = Friction {
        viscous: [2.0, 1.0, 1.0],
        ..Friction::none()
    };
    let plant = Plant::with_forces(
        BoomCrane2dParams::default(),
        friction,
        WindDrag::thesis(0.004),
    )
    .unwrap();
    let x0 = [std::f64::consts::FRAC_PI_4, 1.0, 0.0, 0.0, 0.0, 0.0];
    let op = OperatingPoint {
        q: [x0[0], x0[1], x0[2]],
        qd: [0.0; 3],
        u: vec![0.0, 0.0],
        vessel: VesselState::STILL,
        wind_velocity_m_s: [0.0; 2],
    };
    let lin = teixeira_zak(&plant, &op).unwrap();
    let ax0 = &lin.a * nalgebra::DVector::from_column_slice(&x0);
    for r in 0..6 {
        assert!((ax0[r] - lin.f0[r]).abs() < 1e-12 * lin.f0.amax().max(1.0));
    }
    let pi = std::f64::consts::PI;
    let g = 9.81;
    let lb = 4.0;
    let k = pi * pi + 16.0;
    let s2 = 2f64.sqrt();
    let a3 = [
        [
            -3.0 * s2 * (pi - 4.0) * g / (k * lb),
            -3.0 * s2 * (pi + 4.0) * g / (k * lb),
            0.0,
        ],
        [
            (pi + 24.0) * g / k,
            -2.0 * (3.0 * pi - 2.0) * g / k,
            -3.0 * g / 4.0,
        ],
        [
            -6.0 * pi * g / k,
            3.0 * (pi * pi - 16.0) * g / (4.0 * k),
            -g / 4.0,
        ],
    ];
    for i in 0..3 {
        for j in 0..3 {
            let ours = lin.a[(3 + i, j)];
            assert!(
                (ours - a3[i][j]).abs() < 1e-12 * g,
                "A3[{i}][{j}] = {ours}, printed {}",
                a3[i][j]
            );
        }
    }
}
