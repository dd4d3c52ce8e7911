//! Every legible printed matrix entry of the thesis against the derived
//! equations, at random states. Where the print is wrong, the test pins the
//! thesis's error and the corrected entry (see `docs/models.md`).

// Matrix entries read best as indexed loops.
#![allow(clippy::needless_range_loop)]

mod common;

use cranetwin_dynamics::plant::vessel_arrays;
use cranetwin_dynamics::vessel::{Pose6, VesselState};
use cranetwin_dynamics::{CraneModel, Plant};
use nalgebra::{SMatrix, SVector};

fn terms<M: CraneModel<N>, const N: usize>(
    plant: &Plant<M, N>,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
    vessel: &VesselState,
) -> (SMatrix<f64, N, N>, SVector<f64, N>) {
    let t = plant.inertial_terms(q, qd, &vessel_arrays(vessel));
    (t.mass_matrix, t.bias)
}

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-10 * scale.max(1.0)
}

fn assert_matrix<const N: usize>(
    name: &str,
    derived: &SMatrix<f64, N, N>,
    printed: &SMatrix<f64, N, N>,
    skip: &[(usize, usize)],
) {
    let scale = printed.amax();
    for i in 0..N {
        for j in 0..N {
            if skip.contains(&(i, j)) {
                continue;
            }
            assert!(
                close(derived[(i, j)], printed[(i, j)], scale),
                "{name}: m{}{} derived {} printed {}",
                i + 1,
                j + 1,
                derived[(i, j)],
                printed[(i, j)]
            );
        }
    }
}

fn random_vessel(rng: &mut rand::rngs::SmallRng) -> VesselState {
    use rand::Rng;
    let mut p = || Pose6 {
        surge: 0.0,
        sway: 0.0,
        heave: rng.gen_range(-1.0..1.0),
        roll: rng.gen_range(-0.2..0.2),
        pitch: 0.0,
        yaw: 0.0,
    };
    VesselState {
        pose: p(),
        rate: p(),
        acceleration: p(),
    }
}

/// Sec. 3.3.1: M(q), C(q, q̇), G(q) of the 2-D offshore gantry; M at any
/// roll, C q̇ + G on a still vessel, and the vessel terms Δh.
#[test]
fn gantry_2d_printed_m_c_g_and_delta_h() {
    let plant = common::gantry_2d();
    let p = plant.model.clone();
    let (mc, mp, ht, g) = (
        p.cart_mass_kg,
        p.payload_mass_kg,
        p.cart_height_m,
        p.gravity_m_s2,
    );
    let mut rng = common::rng(11);
    for _ in 0..50 {
        let (q, qd) =
            common::random_state::<cranetwin_dynamics::model::GantryCrane2dParams, 3>(&mut rng);
        let vessel = random_vessel(&mut rng);
        let (y, l, th) = (q[0], q[1], q[2]);
        let (yd, ld, thd) = (qd[0], qd[1], qd[2]);
        let (s, c) = th.sin_cos();
        let printed_m = SMatrix::<f64, 3, 3>::new(
            mc + mp,
            mp * s,
            mp * l * c,
            mp * s,
            mp,
            0.0,
            mp * l * c,
            0.0,
            mp * l * l,
        );
        let (m, _) = terms(&plant, &q, &qd, &vessel);
        assert_matrix("gantry_2d M", &m, &printed_m, &[]);

        let printed_c = SMatrix::<f64, 3, 3>::new(
            0.0,
            mp * c * thd,
            mp * (ld * c - l * s * thd),
            0.0,
            0.0,
            -mp * l * thd,
            0.0,
            mp * l * thd,
            mp * l * ld,
        );
        let printed_g = SVector::<f64, 3>::new(0.0, -mp * g * c, mp * g * l * s);
        let (_, h_still) = terms(&plant, &q, &qd, &VesselState::STILL);
        let h_printed = printed_c * qd + printed_g;
        for i in 0..3 {
            assert!(
                close(h_still[i], h_printed[i], h_printed.amax()),
                "gantry_2d C q̇ + G row {i}"
            );
        }

        // Δh as printed, with y measured from the z_B axis (y + d_y).
        let (phi, phid, phidd) = (vessel.pose.roll, vessel.rate.roll, vessel.acceleration.roll);
        let zdd = vessel.acceleration.heave;
        let yy = y + p.cart_start_offset_m;
        let dh1 = (mc + mp) * (-yy * phid * phid + ht * phidd - (g + zdd) * phi.sin())
            + 2.0 * mp * (l * thd * phid * s - ld * phid * c)
            - mp * l * (s * phid * phid + c * phidd);
        let dh2 = mp
            * ((yy * c + ht * s) * phidd + 2.0 * yd * phid * c + 2.0 * l * thd * phid
                - (yy * s - ht * c + l) * phid * phid
                + g * c
                - (g + zdd) * (th - phi).cos());
        let dh3 = mp
            * (-2.0 * l * ld * phid
                - 2.0 * yd * phid * l * s
                - (yy * l * s - ht * l * c - l * l) * phidd
                - g * l * s
                + l * (yy * c + ht * s) * phid * phid
                + (g + zdd) * l * (th - phi).sin());
        let (_, h_moving) = terms(&plant, &q, &qd, &vessel);
        let dh = h_moving - h_still;
        let scale = dh.amax();
        assert!(
            close(dh[0], dh1, scale),
            "Δh1 derived {} printed {dh1}",
            dh[0]
        );
        assert!(
            close(dh[1], dh2, scale),
            "Δh2 derived {} printed {dh2}",
            dh[1]
        );
        // Δh3 as printed has two sign errors: the φ̈ coefficient must hold
        // −(… + l²), from ½ m_p l² (θ̇ − φ̇)², and the φ̇² term must be
        // −l (y cos θ + h_t sin θ) φ̇². With both corrected it matches.
        let dh3_corrected = mp
            * (-2.0 * l * ld * phid
                - 2.0 * yd * phid * l * s
                - (yy * l * s - ht * l * c + l * l) * phidd
                - g * l * s
                - l * (yy * c + ht * s) * phid * phid
                + (g + zdd) * l * (th - phi).sin());
        assert!(
            close(dh[2], dh3_corrected, scale),
            "Δh3 derived {} corrected {dh3_corrected}",
            dh[2]
        );
        if phid.abs() > 0.05 || phidd.abs() > 0.05 {
            assert!(!close(dh[2], dh3, scale), "printed Δh3 unexpectedly agrees");
        }
    }
}

/// Sec. 3.4.1: M(q) and f(t, q, q̇) of the 2-D offshore boom, with
/// `J_b = M_b L_b² / 3` (the rod integral of the printed kinetic energy).
#[test]
fn boom_2d_printed_m_and_f() {
    let plant = common::boom_2d();
    let p = plant.model.clone();
    let (mp, lb, ht, g) = (
        p.payload_mass_kg,
        p.boom_length_m,
        p.tower_height_m,
        p.gravity_m_s2,
    );
    let jb = p.boom_inertia_kg_m2();
    assert!((jb - p.boom_mass_kg * lb * lb / 3.0).abs() < 1e-12);
    let mut rng = common::rng(12);
    for _ in 0..50 {
        let (q, qd) =
            common::random_state::<cranetwin_dynamics::model::BoomCrane2dParams, 3>(&mut rng);
        let vessel = random_vessel(&mut rng);
        let (b, l, th) = (q[0], q[1], q[2]);
        let (bd, ld, thd) = (qd[0], qd[1], qd[2]);
        let printed_m = SMatrix::<f64, 3, 3>::new(
            jb + mp * lb * lb,
            -mp * lb * (b - th).cos(),
            -mp * lb * l * (b - th).sin(),
            -mp * lb * (b - th).cos(),
            mp,
            0.0,
            -mp * lb * l * (b - th).sin(),
            0.0,
            mp * l * l,
        );
        let (m, h) = terms(&plant, &q, &qd, &vessel);
        assert_matrix("boom_2d M", &m, &printed_m, &[]);

        let (phi, phid, phidd) = (vessel.pose.roll, vessel.rate.roll, vessel.acceleration.roll);
        let gz = g + vessel.acceleration.heave;
        let f1 = 3.0 * jb / (2.0 * lb)
            * (gz * (b - phi).cos() - ht * (b.sin() * phidd + b.cos() * phid * phid))
            - jb * phidd
            + mp * lb
                * (l * (b - th).sin() * phidd - 2.0 * ld * (b - th).sin() * (thd - phid)
                    + l * (b - th).cos() * (thd - phid).powi(2)
                    - lb * phidd
                    + gz * (b - phi).cos()
                    - ht * (b.sin() * phidd + b.cos() * phid * phid));
        let f2 = mp
            * (lb * (b - th).cos() * phidd - l * (thd - phid).powi(2)
                + lb * (b - th).sin() * (bd - phid).powi(2)
                - gz * (th - phi).cos()
                + ht * (th.sin() * phidd + th.cos() * phid * phid));
        let f3 = mp
            * (lb * l * (b - th).sin() * phidd + 2.0 * l * ld * (thd - phid)
                - lb * l * (b - th).cos() * (bd - phid).powi(2)
                - l * l * phidd
                + gz * l * (th - phi).sin()
                + ht * l * (th.cos() * phidd - th.sin() * phid * phid));
        let printed = [f1, f2, f3];
        let scale = printed.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
        for i in 0..3 {
            assert!(
                close(h[i], printed[i], scale),
                "boom_2d f{} derived {} printed {}",
                i + 1,
                h[i],
                printed[i]
            );
        }
    }
}

/// Sec. 3.4.2: m11 … m55 of the 3-D offshore boom on a still vessel, and G.
#[test]
fn boom_3d_printed_m_and_g() {
    let plant = common::boom_3d();
    let p = plant.model.clone();
    let (ja, jb, mp, lb, g) = (
        p.tower_inertia_kg_m2,
        p.boom_inertia_kg_m2,
        p.payload_mass_kg,
        p.boom_length_m,
        p.gravity_m_s2,
    );
    let mut rng = common::rng(13);
    for _ in 0..50 {
        let (q, qd) =
            common::random_state::<cranetwin_dynamics::model::BoomCrane3dParams, 5>(&mut rng);
        let (_a, b, l, t1, t2) = (q[0], q[1], q[2], q[3], q[4]);
        let (sb, cb) = b.sin_cos();
        let (s1, c1) = t1.sin_cos();
        let (s2, c2) = t2.sin_cos();
        let m11 = ja + mp * l * l + mp * lb * lb * cb * cb + 2.0 * mp * lb * l * cb * s2
            - mp * l * l * c1 * c1 * c2 * c2;
        let m12 = mp * lb * l * sb * s1 * c2;
        let m13 = mp * lb * cb * s1 * c2;
        let m14 = mp * (lb * l * cb + l * l * s2) * c1 * c2;
        let m15 = -mp * (lb * l * cb * s2 + l * l) * s1;
        let m22 = jb + mp * lb * lb;
        let m23 = -mp * lb * (sb * s2 + cb * c1 * c2);
        let m24 = mp * lb * l * cb * s1 * c2;
        let m25_printed = mp * lb * (cb * s2 + cb * c1 * c2);
        let m33 = mp;
        let m44 = mp * l * l * c2 * c2;
        let m55 = mp * l * l;
        let printed = SMatrix::<f64, 5, 5>::from_row_slice(&[
            m11,
            m12,
            m13,
            m14,
            m15,
            m12,
            m22,
            m23,
            m24,
            m25_printed,
            m13,
            m23,
            m33,
            0.0,
            0.0,
            m14,
            m24,
            0.0,
            m44,
            0.0,
            m15,
            m25_printed,
            0.0,
            0.0,
            m55,
        ]);
        let (m, _) = terms(&plant, &q, &qd, &VesselState::STILL);
        // m25 = m52 disagrees with the derivation (docs/models.md).
        let wrong = [(1, 4), (4, 1)];
        assert_matrix("boom_3d M", &m, &printed, &wrong);
        let corrected = corrected_boom_3d(mp, lb, l, sb, cb, s1, c1, s2, c2);
        for (i, j, v) in corrected {
            assert!(
                close(m[(i, j)], v, printed.amax()),
                "boom_3d corrected m{}{}: derived {} corrected {v}",
                i + 1,
                j + 1,
                m[(i, j)]
            );
            assert!(
                !close(printed[(i, j)], v, printed.amax()),
                "printed m{}{} agrees",
                i + 1,
                j + 1
            );
        }
        // G(q) = m_p g [0, L_b cβ, −cθ1 cθ2, l sθ1 cθ2, l cθ1 sθ2] — the
        // derivation gives it with the base at p_B: independent of p_B.
        let (_, h) = terms(&plant, &q, &SVector::zeros(), &VesselState::STILL);
        let gp = [0.0, lb * cb, -c1 * c2, l * s1 * c2, l * c1 * s2].map(|x| x * mp * g);
        for i in 0..5 {
            assert!(
                close(h[i], gp[i], mp * g * lb),
                "boom_3d G{} derived {} printed {}",
                i + 1,
                h[i],
                gp[i]
            );
        }
    }
}

/// The entries of the 3-D boom's M that the print gets wrong, as derived.
#[allow(clippy::too_many_arguments)]
fn corrected_boom_3d(
    mp: f64,
    lb: f64,
    l: f64,
    sb: f64,
    cb: f64,
    s1: f64,
    c1: f64,
    s2: f64,
    c2: f64,
) -> Vec<(usize, usize, f64)> {
    let _ = s1;
    // ∂p3/∂β · ∂p3/∂θ2: the print has m_p L_b (cβ sθ2 + cβ cθ1 cθ2) — no
    // factor l, and cβ where sβ belongs (as the THESIS-GUIDE suspected).
    let m25 = mp * lb * l * (cb * c1 * s2 - sb * c2);
    vec![(1, 4, m25), (4, 1, m25)]
}

/// Eq. (4.28), laboratory 2-D gantry. The printed Coriolis term of the
/// trolley row, `−m l sin φ ẋ φ̇`, is dimensionally a velocity product that
/// cannot arise from `T = ½(M+m)ẋ² + m l cos φ ẋ φ̇ + ½ m l² φ̇²`; the
/// derivation (and energy conservation) gives the centripetal `−m l sin φ φ̇²`.
#[test]
fn lab_gantry_2d_printed_m_and_f() {
    let plant = common::lab_2d();
    let p = plant.model.clone();
    let (big_m, m, l, g) = (
        p.trolley_mass_kg,
        p.payload_mass_kg,
        p.rope_length_m,
        p.gravity_m_s2,
    );
    let mut rng = common::rng(14);
    for _ in 0..50 {
        let (q, qd) =
            common::random_state::<cranetwin_dynamics::model::LabGantry2dParams, 2>(&mut rng);
        let (phi, xd, phid) = (q[1], qd[0], qd[1]);
        let (s, c) = phi.sin_cos();
        let printed_m = SMatrix::<f64, 2, 2>::new(big_m + m, m * l * c, m * l * c, m * l * l);
        let (mm, h) = terms(&plant, &q, &qd, &VesselState::STILL);
        assert_matrix("lab_gantry_2d M", &mm, &printed_m, &[]);
        let printed_f1 = -m * l * s * xd * phid;
        let corrected_f1 = -m * l * s * phid * phid;
        let f2 = m * g * l * s;
        assert!(
            close(h[0], corrected_f1, 1.0),
            "f1 derived {} corrected {corrected_f1}",
            h[0]
        );
        assert!(close(h[1], f2, 1.0), "f2 derived {} printed {f2}", h[1]);
        if (xd - phid).abs() > 1e-3 && s.abs() > 1e-3 {
            assert!(!close(h[0], printed_f1, 1.0));
        }
    }
}

/// Sec. 4.5.4, laboratory 3-D overhead gantry: M(q), C(q, q̇) q̇ and G(q).
#[test]
fn lab_gantry_3d_printed_m_c_g() {
    let plant = common::lab_3d();
    let p = plant.model.clone();
    let (mx, my, mp, l, g) = (
        p.x_moving_mass_kg,
        p.y_moving_mass_kg,
        p.payload_mass_kg,
        p.rope_length_m,
        p.gravity_m_s2,
    );
    let mut rng = common::rng(15);
    for _ in 0..50 {
        let (q, qd) =
            common::random_state::<cranetwin_dynamics::model::LabGantry3dParams, 4>(&mut rng);
        let (sx, cx) = q[2].sin_cos();
        let (sy, cy) = q[3].sin_cos();
        let (txd, tyd) = (qd[2], qd[3]);
        let printed_m = SMatrix::<f64, 4, 4>::from_row_slice(&[
            mx + mp,
            0.0,
            mp * l * cx * cy,
            -mp * l * sx * sy,
            0.0,
            my + mp,
            0.0,
            mp * l * cy,
            mp * l * cx * cy,
            0.0,
            mp * l * l * cy * cy,
            0.0,
            -mp * l * sx * sy,
            mp * l * cy,
            0.0,
            mp * l * l,
        ]);
        let printed_c = SMatrix::<f64, 4, 4>::from_row_slice(&[
            0.0,
            0.0,
            -mp * l * sx * cy * txd,
            -mp * l * (cx * sy * txd + sx * cy * tyd),
            0.0,
            0.0,
            0.0,
            -mp * l * sy * tyd,
            0.0,
            0.0,
            -mp * l * l * sy * cy * tyd,
            -mp * l * l * sy * cy * txd,
            0.0,
            0.0,
            mp * l * l * sy * cy * txd,
            0.0,
        ]);
        let printed_g = SVector::<f64, 4>::new(0.0, 0.0, sx * cy, cx * sy) * (mp * g * l);
        let (mm, h) = terms(&plant, &q, &qd, &VesselState::STILL);
        assert_matrix("lab_gantry_3d M", &mm, &printed_m, &[]);
        // The printed c13 = −m_p l sθx cθy θ̇x misses −m_p l cθx sθy θ̇y:
        // d/dt of the trolley's momentum holds 2 m_p l cθx sθy θ̇x θ̇y, the
        // print only one of them. With it, every row matches.
        let mut corrected_c = printed_c;
        corrected_c[(0, 2)] += -mp * l * cx * sy * tyd;
        let hp = corrected_c * qd + printed_g;
        let h_printed = printed_c * qd + printed_g;
        if (cx * sy * tyd * txd).abs() > 1e-3 {
            assert!(
                !close(h[0], h_printed[0], hp.amax()),
                "printed c13 unexpectedly agrees"
            );
        }
        for i in 0..4 {
            assert!(
                close(h[i], hp[i], hp.amax()),
                "lab_gantry_3d (C q̇ + G){} derived {} printed (c13 corrected) {}",
                i + 1,
                h[i],
                hp[i]
            );
        }
    }
}

/// (3.18): the 3-D boom's ground-frame sways from `T_G^0 = T_G^B T_B^0`, as
/// printed. The printed `δ1` divides by `(p3 − p2)·ẑ`, negative for a
/// hanging payload, so it is the negative of ours (docs/models.md); `δ2`
/// is the same.
#[test]
fn boom_3d_ground_sway_matches_3_18() {
    use cranetwin_dynamics::vessel::rotation_zyx;
    use nalgebra::Vector3;
    let plant = common::boom_3d();
    let p = plant.model.clone();
    let mut rng = common::rng(16);
    for _ in 0..50 {
        let (q, _) =
            common::random_state::<cranetwin_dynamics::model::BoomCrane3dParams, 5>(&mut rng);
        let mut vessel = random_vessel(&mut rng);
        vessel.pose.pitch = 0.1 * vessel.pose.roll - 0.05;
        let (a, b, l, t1, t2) = (q[0], q[1], q[2], q[3], q[4]);
        let (sa, ca) = a.sin_cos();
        let (sb, cb) = b.sin_cos();
        let (s1, c1) = t1.sin_cos();
        let (s2, c2) = t2.sin_cos();
        let (lb, ht) = (p.boom_length_m, p.tower_height_m);
        let p1 = Vector3::new(0.0, 0.0, ht);
        let p2 = Vector3::new(lb * ca * cb, lb * sa * cb, ht + lb * sb);
        let p3 = p2 + Vector3::new(-sa * s1 * c2 + ca * s2, ca * s1 * c2 + sa * s2, -c1 * c2) * l;
        let rot = rotation_zyx(vessel.pose.roll, vessel.pose.pitch, 0.0);
        let base = Vector3::from(p.base_position_m);
        let to_g = |x: Vector3<f64>| rot * (base + x) + Vector3::new(0.0, 0.0, vessel.pose.heave);
        let (g1, g2, g3) = (to_g(p1), to_g(p2), to_g(p3));
        let rho = |x: Vector3<f64>| Vector3::new(x[0], x[1], 0.0);
        let r_hat = (rho(g2) - rho(g1)).normalize();
        let t_hat = Vector3::z().cross(&r_hat);
        let d = g3 - g2;
        let delta1_printed = (d.dot(&t_hat) / d.dot(&Vector3::z())).atan();
        let delta2_printed = (d.dot(&r_hat) / l).asin();
        let ours = plant.ground_sway(&q, &vessel);
        assert!(
            (ours[0] + delta1_printed).abs() < 1e-12,
            "δ1 {} vs printed {delta1_printed}",
            ours[0]
        );
        assert!(
            (ours[1] - delta2_printed).abs() < 1e-12,
            "δ2 {} vs printed {delta2_printed}",
            ours[1]
        );
    }
}

/// Sec. 3.3.2: the auxiliary ropes give `τ_δ = (d1 − d2) F_δ0 + (d1 + d2) F_δ`
/// on the lateral sway `δ`, with the printed lever arms `d1`, `d2`.
#[test]
fn gantry_3d_auxiliary_rope_torque() {
    use cranetwin_dynamics::plant::Environment;
    let plant = common::gantry_3d();
    let p = plant.model.clone();
    let (a, b, f0) = (
        p.spreader_half_width_m,
        p.pulley_half_width_m,
        p.auxiliary_rope_pretension_n,
    );
    let mut rng = common::rng(17);
    for _ in 0..50 {
        let (q, qd) =
            common::random_state::<cranetwin_dynamics::model::GantryCrane3dParams, 4>(&mut rng);
        let mut vessel = random_vessel(&mut rng);
        vessel.pose.pitch = 0.3 * vessel.pose.roll;
        let (l, delta, psi) = (q[1], q[2], vessel.pose.pitch);
        let root = |sign: f64| {
            ((b - a).powi(2) + l * l + sign * 2.0 * l * (b - a) * (psi - delta).sin()).sqrt()
        };
        let d1 = b * l * (psi - delta).cos() / root(1.0);
        let d2 = b * l * (psi - delta).cos() / root(-1.0);
        let f_delta = 1234.0;
        let env = Environment::with_vessel(vessel);
        let e = plant
            .evaluate(0.0, &q, &qd, &[10.0, -20.0, f_delta], &env)
            .unwrap();
        let expected = (d1 - d2) * f0 + (d1 + d2) * f_delta;
        assert!((e.tau[2] - expected).abs() < 1e-9 * expected.abs().max(1.0));
        assert_eq!((e.tau[0], e.tau[1], e.tau[3]), (10.0, -20.0, 0.0));
    }
}
