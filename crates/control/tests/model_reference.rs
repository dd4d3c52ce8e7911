//! Chapter 5 design maths against the thesis's printed numbers and against
//! independent computations.

use cranetwin_control::model_reference::lmi_surface::{self, LmiSolution};
use cranetwin_control::model_reference::lqr_surface::{self, LqrSurfaceOptions};
use cranetwin_control::model_reference::{
    sliding_eigenvalues, LinearisationMethod, ReferenceInputGain, ReferenceModel,
};
use cranetwin_dynamics::model::{BoomCrane2dParams, GantryCrane2dParams};
use cranetwin_dynamics::{Friction, Plant, WindDrag};
use nalgebra::{DMatrix, DVector, SVector};

fn gantry(rope_m: f64) -> ReferenceModel {
    let friction = Friction {
        viscous: [600.0, 200.0, 100.0],
        ..Friction::none()
    };
    let plant = Plant::with_forces(
        GantryCrane2dParams::default(),
        friction,
        WindDrag::thesis(12.0),
    )
    .unwrap();
    ReferenceModel::design(
        &plant,
        &SVector::from([0.0, rope_m, 0.0]),
        LinearisationMethod::Taylor,
        ReferenceInputGain::Identity,
    )
    .unwrap()
}

/// The sliding motion of a surface, computed two ways: from a design's
/// reduced matrix and from the projected dynamics on null(S).
fn assert_same_real_parts(reduced: &DMatrix<f64>, rm: &ReferenceModel, s: &DMatrix<f64>, tol: f64) {
    let mut a: Vec<f64> = reduced.complex_eigenvalues().iter().map(|e| e.re).collect();
    let mut b: Vec<f64> = sliding_eigenvalues(rm, s)
        .unwrap()
        .iter()
        .map(|e| e.re)
        .collect();
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() < tol, "{a:?} vs {b:?}");
    }
}

fn printed_t() -> DMatrix<f64> {
    DMatrix::from_row_slice(
        6,
        6,
        &[
            0., 0., 1., 0., 0., 0., //
            0.5735, 0., 0., 0.6711, 0., 0.4698, //
            0., 1., 0., 0., 0., 0., //
            -0.8192, 0., 0., 0.4698, 0., 0.3289, //
            0., 0., 0., 0.5735, 0., -0.8192, //
            0., 0., 0., 0., 1., 0.,
        ],
    )
}

fn weights() -> LqrSurfaceOptions {
    LqrSurfaceOptions {
        state_weight: DMatrix::from_diagonal(&DVector::from_vec(vec![10., 10., 5., 1., 1., 1.])),
        s2: DMatrix::identity(2, 2),
        transform: None,
    }
}

/// Sec. 5.3.4: K = 1e5 × [0 0 −1.962 0.006 0 −0.0014; 0 0 0 0 0.002 0]
/// (one entry of the second row is lost in the print). The rule
/// K = −(E B)⁻¹ E A gives −m_p g, K_cy and K_cl exactly; the θ̇ entry is
/// −K_cθ / L, which prints as −0.0014e5 only for L = 0.7 m.
#[test]
fn gantry_k_reproduces_the_printed_entries() {
    let rm = gantry(7.0);
    let k = &rm.k;
    assert!((k[(0, 2)] + 20e3 * 9.81).abs() < 1e-6);
    assert!((k[(0, 3)] - 600.0).abs() < 1e-9);
    assert!((k[(1, 4)] - 200.0).abs() < 1e-9);
    assert!((k[(0, 5)] + 100.0 / 7.0).abs() < 1e-9);
    for (i, j) in [
        (0, 0),
        (0, 1),
        (0, 4),
        (1, 0),
        (1, 1),
        (1, 2),
        (1, 3),
        (1, 5),
    ] {
        assert!(k[(i, j)].abs() < 1e-6, "K[{i}][{j}] = {}", k[(i, j)]);
    }
    let k07 = gantry(0.7).k;
    assert_eq!((k07[(0, 5)] / 1e5 * 1e4).round() / 1e4, -0.0014);
    // A_d = A + B K: the actuated rows carry no state terms.
    for c in 0..6 {
        assert!(rm.a_d[(3, c)].abs() < 1e-12 && rm.a_d[(4, c)].abs() < 1e-12);
    }
}

/// Sec. 5.3.2: an orthogonal regular form, the reduced Riccati equation
/// solved to 1e-9, and a Hurwitz sliding motion — computed twice: from the
/// partition (A11 − A12 L_s) and from the projected dynamics on null(S).
#[test]
fn lqr_surface_design_is_consistent() {
    let rm = gantry(7.0);
    let s = lqr_surface::design(&rm, &weights()).unwrap();
    let n = 6;
    assert!((&s.t * s.t.transpose() - DMatrix::<f64>::identity(n, n)).amax() < 1e-12);
    assert!(s.regular_form_residual < 1e-15);
    assert!(s.riccati_relative_residual < 1e-9);
    let a_bar = &s.t * &rm.a_d * s.t.transpose();
    let reduced = a_bar.view((0, 0), (4, 4)) - a_bar.view((0, 4), (4, 2)) * &s.l_s;
    assert_same_real_parts(&reduced.into_owned(), &rm, &s.s_x(), 1e-9);
    assert!(s.sliding_abscissa < 0.0);
}

/// The printed T is a regular form for L = 0.7 m (not for the stated
/// 7 m); used with the 7 m model and Q = T R Tᵀ, our Riccati design gives
/// the printed S̄ to the print's 4 digits, and the printed S̄ gives the
/// printed ball radius r0 = 13.1e-3 (γ = 40, ε = 0.01, ρ = 20).
#[test]
fn printed_transform_and_surface_are_reproduced() {
    let t = printed_t();
    let tb07 = &t * &gantry(0.7).b;
    let tb7 = &t * &gantry(7.0).b;
    let top = |m: &DMatrix<f64>| m.rows(0, 4).amax() / m.amax();
    assert!(top(&tb07) < 1e-3, "{}", top(&tb07));
    assert!(top(&tb7) > 0.1, "{}", top(&tb7));
    let rm = gantry(7.0);
    let opts = LqrSurfaceOptions {
        transform: Some(t),
        ..weights()
    };
    let s = lqr_surface::design(&rm, &opts).unwrap();
    let printed = DMatrix::from_row_slice(
        2,
        6,
        &[
            -1.9496, 4.9236, 0., -0.4135, 1., 0., 0., 0., 3.1623, 0., 0., 1.,
        ],
    );
    assert!((&s.s_bar - &printed).amax() < 5e-3, "ours {:.4}", s.s_bar);
    let norm = printed.singular_values().max();
    let r0 = (0.01 * 20.0 / (40.0 * norm * norm)).sqrt();
    assert!((r0 - 13.1e-3).abs() < 0.05e-3, "{r0}");
}

fn boom(gravity: f64) -> ReferenceModel {
    let friction = Friction {
        viscous: [2.0, 1.0, 1.0],
        ..Friction::none()
    };
    let params = BoomCrane2dParams {
        gravity_m_s2: gravity,
        ..Default::default()
    };
    let plant = Plant::with_forces(params, friction, WindDrag::thesis(0.004)).unwrap();
    ReferenceModel::design(
        &plant,
        &SVector::from([std::f64::consts::FRAC_PI_4, 1.0, 0.0]),
        LinearisationMethod::TeixeiraZak,
        ReferenceInputGain::ActuatedRows,
    )
    .unwrap()
}

/// Sec. 5.4.3 prints K = [18.977 68.307 −20.803 2 0 2.8284; −9.3125
/// −2.4925 7.3549 0 1 0] ("010" in the print) and N = [0.0469 0.1326;
/// 0.1326 1.3750]. The same rule reproduces every entry — with
/// g = 9.8065 (the chapter-6 value) rather than the stated 9.81 — and N is
/// the actuated rows of B.
#[test]
fn boom_k_and_n_reproduce_the_print() {
    let rm = boom(9.8065);
    let printed: [[f64; 6]; 2] = [
        [18.977, 68.307, -20.803, 2.0, 0.0, 2.8284],
        [-9.3125, -2.4925, 7.3549, 0.0, 1.0, 0.0],
    ];
    for (i, row) in printed.iter().enumerate() {
        for (j, p) in row.iter().enumerate() {
            let tol = 5e-4 * p.abs().max(1.0);
            assert!(
                (rm.k[(i, j)] - p).abs() < tol,
                "K[{i}][{j}] = {} printed {p}",
                rm.k[(i, j)]
            );
        }
    }
    let n = [[0.0469, 0.1326], [0.1326, 1.3750]];
    for (i, row) in n.iter().enumerate() {
        for (j, p) in row.iter().enumerate() {
            assert!((rm.n[(i, j)] - p).abs() < 6e-5, "N[{i}][{j}]");
        }
    }
    // With the stated g = 9.81 the gravity columns differ by 0.04 %.
    let k981 = boom(9.81).k;
    assert!((k981[(0, 0)] / rm.k[(0, 0)] - 9.81 / 9.8065).abs() < 1e-4);
}

fn printed_p() -> DMatrix<f64> {
    DMatrix::from_row_slice(
        6,
        6,
        &[
            99.3640, 102.2222, -49.6839, -42.8032, -3.2398, -18.5619, //
            102.2222, 172.7351, -15.4513, -11.6871, -60.2023, 0.5128, //
            -49.6839, -15.4513, 246.5580, 7.5874, -11.6354, -60.0027, //
            -42.8032, -11.6871, 7.5874, 79.2209, 16.6665, 33.4700, //
            -3.2398, -60.2023, -11.6354, 16.6665, 311.1186, -111.3354, //
            -18.5619, 0.5128, -60.0027, 33.4700, -111.3354, 306.8052,
        ],
    )
}

/// Sec. 5.4.1: the Riccati construction satisfies (5.22) (checked by
/// eigenvalues), `S B = I`, `[Π; S] [PΘ B] = I`, a Hurwitz sliding motion
/// agreeing with the projected dynamics; the printed P also satisfies the
/// LMI for our A_d.
#[test]
fn lmi_surface_construction_and_printed_p() {
    let rm = boom(9.8065);
    for sol in [
        LmiSolution::Riccati {
            state_weight: DMatrix::identity(6, 6),
            input_weight: DMatrix::identity(2, 2),
        },
        LmiSolution::Given(printed_p()),
    ] {
        let d = lmi_surface::design(&rm, &sol).unwrap();
        assert!(d.p_min_eigenvalue > 0.0 && d.lmi_max_eigenvalue < 0.0);
        assert!((d.theta.transpose() * &rm.b).amax() < 1e-12);
        assert!((&d.s * &rm.b - DMatrix::<f64>::identity(2, 2)).amax() < 1e-9);
        let mut ts = DMatrix::zeros(6, 6);
        ts.view_mut((0, 0), (4, 6)).copy_from(&d.pi);
        ts.view_mut((4, 0), (2, 6)).copy_from(&d.s);
        let mut ts_inv = DMatrix::zeros(6, 6);
        ts_inv
            .view_mut((0, 0), (6, 4))
            .copy_from(&(&d.p * &d.theta));
        ts_inv.view_mut((0, 4), (6, 2)).copy_from(&rm.b);
        assert!((ts * ts_inv - DMatrix::<f64>::identity(6, 6)).amax() < 1e-9);
        assert_same_real_parts(&d.a1, &rm, &d.s, 1e-7);
        // (5.32) with Q1 = I.
        let res = &d.p1 * &d.a1 + d.a1.transpose() * &d.p1 + DMatrix::<f64>::identity(4, 4);
        assert!(res.amax() < 1e-9);
    }
}

/// A P that is not positive definite, or that violates (5.22), is refused.
#[test]
fn lmi_refuses_infeasible_p() {
    let rm = boom(9.8065);
    let bad = -printed_p();
    assert!(lmi_surface::design(&rm, &LmiSolution::Given(bad)).is_err());
}
