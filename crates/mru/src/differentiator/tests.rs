//! Tests of the differentiators. The figures table of `docs/differentiator.md`
//! is printed by `figures_table` (run with `--nocapture`).
use std::f64::consts::{PI, TAU};

use rand::{rngs::SmallRng, Rng, SeedableRng};

use super::*;

/// Standard normal draw (Box-Muller), seeded through `rng`.
fn gauss(rng: &mut SmallRng) -> f64 {
    let u1: f64 = 1.0 - rng.gen::<f64>();
    let u2: f64 = rng.gen::<f64>();
    (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
}

fn levant(l: f64) -> Levant {
    Levant::new(LevantConfig::new(l)).unwrap()
}

fn sg(window: usize, order: u8) -> SavitzkyGolay {
    SavitzkyGolay::new(SavitzkyGolayConfig {
        window,
        order,
        span_s: None,
    })
    .unwrap()
}

/// `(f, f', f'')` of `a + b t + c t² + d t³`.
fn poly(t: f64, [a, b, c, d]: [f64; 4]) -> [f64; 3] {
    [
        a + t * (b + t * (c + t * d)),
        b + t * (2.0 * c + 3.0 * d * t),
        2.0 * c + 6.0 * d * t,
    ]
}

/// Jittered times: steps uniform in `dt · [1 − j, 1 + j]`.
fn jittered_times(n: usize, dt: f64, j: f64, seed: u64) -> Vec<f64> {
    let mut rng = SmallRng::seed_from_u64(seed);
    let mut t = 0.0;
    (0..n)
        .map(|_| {
            let now = t;
            t += dt * (1.0 + j * (2.0 * rng.gen::<f64>() - 1.0));
            now
        })
        .collect()
}

/// Max |error| of (value, rate, acceleration) over samples with `t ≥ from`.
fn max_errors<D: Differentiator>(
    d: &mut D,
    times: &[f64],
    f: impl Fn(f64) -> [f64; 3],
    from: f64,
) -> [f64; 3] {
    let mut worst = [0.0_f64; 3];
    for &t in times {
        let exact = f(t);
        let e = d.update(t, exact[0]).unwrap();
        if t >= from {
            let got = [e.value, e.rate, e.acceleration];
            for i in 0..3 {
                worst[i] = worst[i].max((got[i] - exact[i]).abs());
            }
        }
    }
    worst
}

// --- exactness -------------------------------------------------------------

#[test]
fn levant_is_exact_on_a_quadratic_after_convergence() {
    // f''' = 0, so any L is admissible; the discrete differentiator's
    // accuracy is then |z_i − f^(i)| ≤ μ_i L τ^{3−i} (floating-point rounding
    // keeps e from staying exactly 0, so the sign term still acts).
    let c = [0.3, 0.5, -0.2, 0.0];
    let tau = 0.01;
    for (l, seconds, from) in [(0.5, 60.0, 20.0), (5e-3, 600.0, 500.0)] {
        let times: Vec<f64> = (0..(seconds / tau) as usize)
            .map(|k| k as f64 * tau)
            .collect();
        let [e0, e1, e2] = max_errors(&mut levant(l), &times, |t| poly(t, c), from);
        assert!(e0 <= 5.0 * l * tau.powi(3), "L={l}: value error {e0:e}");
        assert!(e1 <= 5.0 * l * tau.powi(2), "L={l}: rate error {e1:e}");
        assert!(e2 <= 5.0 * l * tau, "L={l}: acceleration error {e2:e}");
    }
}

#[test]
fn levant_step_is_the_recursive_form_with_levants_gains() {
    // Levant 2003, n = 2, recursive: v0 = −λ2 L^{1/3}|z0−f|^{2/3}sgn + z1,
    // v1 = −λ1 L^{1/2}|z1−v0|^{1/2}sgn + z2, ż2 = −λ0 L sgn(z2 − v1), with
    // (λ0, λ1, λ2) = (1.1, 1.5, 2). One Euler step from a state with e ≠ 0
    // must match it (the implementation uses the equivalent e-only form).
    let sgn = |x: f64| {
        if x > 0.0 {
            1.0
        } else if x < 0.0 {
            -1.0
        } else {
            0.0
        }
    };
    let (l, tau) = (3.0_f64, 0.1);
    for (f0, f1) in [(0.2, 0.5), (0.2, -0.4)] {
        let mut d = Levant::new(LevantConfig {
            discretisation: Discretisation::Euler,
            ..LevantConfig::new(l)
        })
        .unwrap();
        d.update(0.0, f0).unwrap();
        d.update(tau, f1).unwrap(); // state (f0, 0, 0), correction e = f0 − f1
        let got = d.update(2.0 * tau, 0.0).unwrap();
        let (z0, z1, z2, f) = (f0, 0.0, 0.0, f1);
        let v0 = -2.0 * l.cbrt() * (z0 - f).abs().powf(2.0 / 3.0) * sgn(z0 - f) + z1;
        let v1 = -1.5 * l.sqrt() * (z1 - v0).abs().sqrt() * sgn(z1 - v0) + z2;
        let a2 = -1.1 * l * sgn(z2 - v1);
        let want = [z0 + tau * v0, z1 + tau * v1, z2 + tau * a2];
        for (g, w) in [got.value, got.rate, got.acceleration].iter().zip(want) {
            assert!((g - w).abs() < 1e-12, "{got:?} vs {want:?}");
        }
    }
    assert_eq!(DEFAULT_LAMBDA, [1.1, 1.5, 2.0]);
}

#[test]
fn levant_euler_discretisation_is_not_exact_on_a_quadratic() {
    // The reason for the homogeneous (Taylor-term) scheme: plain Euler leaves
    // a bias of order τ f'' in the rate.
    let c = [0.3, 0.5, -0.2, 0.0];
    let tau = 0.01;
    let times: Vec<f64> = (0..6000).map(|k| k as f64 * tau).collect();
    let mut cfg = LevantConfig::new(0.5);
    cfg.discretisation = Discretisation::Euler;
    let mut euler = Levant::new(cfg).unwrap();
    let [_, e1, _] = max_errors(&mut euler, &times, |t| poly(t, c), 20.0);
    let [_, h1, _] = max_errors(&mut levant(0.5), &times, |t| poly(t, c), 20.0);
    assert!(e1 > 1e-3, "Euler rate error {e1:e}");
    assert!(e1 > 5.0 * h1, "Euler {e1:e} vs homogeneous {h1:e}");
}

#[test]
fn levant_finite_difference_start_is_exact_from_the_third_sample() {
    let c = [1.0, -0.7, 0.4, 0.0];
    let times = jittered_times(400, 0.05, 0.4, 7);
    let mut cfg = LevantConfig::new(0.2);
    cfg.init = LevantInit::FiniteDifference;
    let mut d = Levant::new(cfg).unwrap();
    let [e0, e1, e2] = max_errors(&mut d, &times, |t| poly(t, c), times[2]);
    // Exact at the third sample; afterwards within the discrete accuracy for
    // the longest step (0.07 s).
    let tau: f64 = 0.07;
    assert!(e0 <= 5.0 * 0.2 * tau.powi(3), "value {e0:e}");
    assert!(e1 <= 5.0 * 0.2 * tau.powi(2), "rate {e1:e}");
    assert!(e2 <= 5.0 * 0.2 * tau, "acceleration {e2:e}");
    let mut d = Levant::new(LevantConfig {
        init: LevantInit::FiniteDifference,
        ..LevantConfig::new(0.2)
    })
    .unwrap();
    let [_, e1, e2] = max_errors(&mut d, &times[..3], |t| poly(t, c), times[2]);
    assert!(e1 < 1e-12 && e2 < 1e-11, "third sample: {e1:e} {e2:e}");
}

#[test]
fn savitzky_golay_is_exact_up_to_its_order_with_uneven_times() {
    let quad = [0.3, 0.5, -0.2, 0.0];
    let cubic = [0.3, 0.5, -0.2, 0.05];
    // An epoch-like clock offset must not cost accuracy (the fit is centred).
    for offset in [0.0, 1.7e9] {
        let times: Vec<f64> = jittered_times(300, 0.05, 0.45, 3)
            .iter()
            .map(|t| t + offset)
            .collect();
        let shift = |f: [f64; 4]| move |t: f64| poly(t - offset, f);
        let from = times[40];
        for (order, coeffs) in [(2u8, quad), (3, quad), (3, cubic)] {
            let mut d = sg(21, order);
            let [e0, e1, e2] = max_errors(&mut d, &times, shift(coeffs), from);
            assert!(
                e0 < 1e-9 && e1 < 1e-8 && e2 < 1e-7,
                "order {order} offset {offset}: {e0:e} {e1:e} {e2:e}"
            );
        }
        // Order 2 cannot follow a cubic: the test above can fail.
        let [_, _, e2] = max_errors(&mut sg(21, 2), &times, shift(cubic), from);
        assert!(e2 > 1e-2, "order 2 on a cubic: {e2:e}");
    }
}

#[test]
fn savitzky_golay_warm_up_fits_what_it_has() {
    // A line is exact from the second sample, a quadratic from the third.
    let c = [2.0, 3.0, 0.5, 0.0];
    let mut d = sg(10, 2);
    let e = d.update(1.0, poly(1.0, c)[0]).unwrap();
    assert_eq!(
        (e.value, e.rate, e.acceleration),
        (poly(1.0, c)[0], 0.0, 0.0)
    );
    d.update(1.1, poly(1.1, c)[0]).unwrap();
    let e = d.update(1.25, poly(1.25, c)[0]).unwrap();
    let exact = poly(1.25, c);
    assert!((e.rate - exact[1]).abs() < 1e-9 && (e.acceleration - exact[2]).abs() < 1e-7);
    assert_eq!(d.len(), 3);
}

#[test]
fn a_savitzky_golay_span_fits_the_samples_of_that_time_at_any_rate() {
    // 0.49 s at 50 Hz is 25 samples: the same fit as a window of 25, to the
    // bit, on a noisy sine.
    let mut rng = SmallRng::seed_from_u64(7);
    let mut by_span = SavitzkyGolay::new(SavitzkyGolayConfig::over_span(0.49, 3)).unwrap();
    let mut by_window = sg(25, 3);
    for k in 0..300 {
        let t = 1000.0 + k as f64 * 0.02;
        let f = 0.3 * (1.05 * t).sin() + 0.01 * gauss(&mut rng);
        let (a, b) = (
            by_span.update(t, f).unwrap(),
            by_window.update(t, f).unwrap(),
        );
        assert_eq!(a, b, "sample {k}");
    }
    // At 100 Hz the same span holds 50 samples: exact on a cubic.
    let c = [0.2, -0.4, 0.3, -0.05];
    let mut d = SavitzkyGolay::new(SavitzkyGolayConfig::over_span(0.49, 3)).unwrap();
    let mut e = Estimate::default();
    for k in 0..200 {
        let t = k as f64 * 0.01;
        e = d.update(t, poly(t, c)[0]).unwrap();
    }
    let exact = poly(1.99, c);
    assert!((e.rate - exact[1]).abs() < 1e-9, "{e:?} {exact:?}");
    assert!((e.acceleration - exact[2]).abs() < 1e-7, "{e:?} {exact:?}");
    // Samples further apart than the span: the order's minimum is fitted.
    let mut sparse = SavitzkyGolay::new(SavitzkyGolayConfig::over_span(0.1, 2)).unwrap();
    for k in 0..5 {
        let t = k as f64;
        e = sparse.update(t, poly(t, [1.0, 2.0, 0.5, 0.0])[0]).unwrap();
    }
    assert!((e.acceleration - 1.0).abs() < 1e-9, "{e:?}");
    for span in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            SavitzkyGolay::new(SavitzkyGolayConfig::over_span(span, 3)),
            Err(ConfigError::Span(_))
        ));
    }
    let parsed: EstimatorConfig =
        serde_json::from_str(r#"{"kind": "savitzky_golay", "span_s": 0.5, "order": 3}"#).unwrap();
    assert_eq!(
        parsed,
        EstimatorConfig::SavitzkyGolay(SavitzkyGolayConfig::over_span(0.5, 3))
    );
}

// --- convergence, noise, uneven sampling --------------------------------------

#[test]
fn levant_converges_from_wrong_initial_values_on_a_sine() {
    // Heave-like sine; the first sample is off by a full amplitude, and the
    // rate and acceleration start at 0 instead of A ω cos 1, −A ω² sin 1.
    let (a, period) = (1.0, 8.0);
    let w = TAU / period;
    let l = suggested_lipschitz(a, period, 2.0);
    let f = |t: f64| {
        [
            a * (w * t + 1.0).sin(),
            a * w * (w * t + 1.0).cos(),
            -a * w * w * (w * t + 1.0).sin(),
        ]
    };
    let tau = 0.01;
    let mut d = levant(l);
    d.update(0.0, f(0.0)[0] + a).unwrap();
    let mut last_bad = 0.0;
    for k in 1..6000 {
        let t = k as f64 * tau;
        let e = d.update(t, f(t)[0]).unwrap();
        let x = f(t);
        if (e.rate - x[1]).abs() > 0.01 * a * w || (e.acceleration - x[2]).abs() > 0.1 * a * w * w {
            last_bad = t;
        }
    }
    println!("converged (rate < 1 %, acceleration < 10 % of amplitude) after {last_bad:.2} s");
    // Converged, and stays converged, well inside the run.
    assert!(last_bad < 20.0, "errors still large at t = {last_bad} s");
    assert!(
        last_bad > 0.5,
        "suspiciously fast convergence: {last_bad} s"
    );
}

#[test]
fn levant_noise_errors_scale_as_theory() {
    // Bounded (uniform) noise ε: |z1 − f'| ∝ L^{1/3} ε^{2/3},
    // |z2 − f''| ∝ L^{2/3} ε^{1/3}. Eightfold noise → 4× rate, 2× acceleration
    // errors. Sampling at 1 kHz so L τ³ ≪ ε (noise-dominated regime).
    let case = SineCase {
        amplitude: 1.0,
        period_s: 8.0,
        sample_rate_hz: 1000.0,
        settle_s: 30.0,
        periods: 4,
    };
    let l = suggested_lipschitz(1.0, 8.0, 2.0);
    let run = |eps: f64| {
        let mut rng = SmallRng::seed_from_u64(11);
        measure_sine(&mut levant(l), &case, || {
            eps * (2.0 * rng.gen::<f64>() - 1.0)
        })
        .unwrap()
    };
    let small = run(1e-4);
    let large = run(8e-4);
    let rate_ratio = large.rate_rms_error / small.rate_rms_error;
    let acc_ratio = large.acceleration_rms_error / small.acceleration_rms_error;
    println!(
        "noise ×8: rate error ×{rate_ratio:.2} (theory 4), acceleration ×{acc_ratio:.2} (theory 2)"
    );
    assert!(
        (2.8..=5.7).contains(&rate_ratio),
        "rate ratio {rate_ratio} (theory 4)"
    );
    assert!(
        (1.4..=2.9).contains(&acc_ratio),
        "acceleration ratio {acc_ratio} (theory 2)"
    );
}

#[test]
fn both_estimators_converge_with_jittered_sampling() {
    let (a, period) = (5.0, 8.0);
    let w = TAU / period;
    let f = |t: f64| {
        [
            a * (w * t).sin(),
            a * w * (w * t).cos(),
            -a * w * w * (w * t).sin(),
        ]
    };
    // 20 Hz nominal with ±40 % jitter (steps 0.03..0.07 s); compare with the
    // same estimator on an even grid at the longest step, so the tolerance is
    // about unevenness, not the (known) step-size dependence.
    let jittered = jittered_times(2400, 0.05, 0.4, 5);
    let even: Vec<f64> = (0..1700).map(|k| k as f64 * 0.07).collect();
    let l = suggested_lipschitz(a, period, 2.0);
    let mut estimators: Vec<(&str, Estimator)> = vec![
        ("levant", Estimator::Levant(levant(l))),
        ("sg", Estimator::SavitzkyGolay(Box::new(sg(31, 3)))),
    ];
    for (name, d) in &mut estimators {
        d.reset();
        let [_, je1, je2] = max_errors(d, &jittered, f, 40.0);
        d.reset();
        let [_, ee1, ee2] = max_errors(d, &even, f, 40.0);
        assert!(je1 < 0.05 * a * w, "{name}: jittered rate error {je1}");
        assert!(
            je2 < 0.4 * a * w * w,
            "{name}: jittered acceleration error {je2}"
        );
        assert!(je1 < 1.5 * ee1, "{name}: rate {je1} vs even {ee1}");
        assert!(je2 < 1.5 * ee2, "{name}: acc {je2} vs even {ee2}");
    }
}

// --- rejections --------------------------------------------------------------

fn assert_rejections_leave_state_unchanged(mut d: Estimator) {
    for k in 0..10 {
        let t = k as f64 * 0.1;
        d.update(t, (t * 0.7).sin()).unwrap();
    }
    let before = d.clone();
    let last = d.last_time().unwrap();
    let cases = [
        (
            last,
            0.1,
            DifferentiatorError::NonIncreasingTime {
                previous_s: last,
                t_s: last,
            },
        ),
        (
            last - 0.05,
            0.1,
            DifferentiatorError::NonIncreasingTime {
                previous_s: last,
                t_s: last - 0.05,
            },
        ),
        (
            last + 0.1,
            f64::INFINITY,
            DifferentiatorError::NonFiniteValue(f64::INFINITY),
        ),
        (
            f64::INFINITY,
            0.1,
            DifferentiatorError::NonFiniteTime(f64::INFINITY),
        ),
    ];
    for (t, v, want) in cases {
        assert_eq!(d.update(t, v), Err(want));
    }
    assert!(matches!(
        d.update(last + 0.1, f64::NAN),
        Err(DifferentiatorError::NonFiniteValue(_))
    ));
    assert!(matches!(
        d.update(f64::NAN, 0.1),
        Err(DifferentiatorError::NonFiniteTime(_))
    ));
    // Same next output as an estimator that never saw the bad samples.
    let mut twin = before;
    assert_eq!(d.last_time(), Some(last));
    assert_eq!(
        d.update(last + 0.1, 0.3).unwrap(),
        twin.update(last + 0.1, 0.3).unwrap()
    );
    assert_eq!(
        d.update(last + 0.2, 0.2).unwrap(),
        twin.update(last + 0.2, 0.2).unwrap()
    );
}

#[test]
fn rejected_samples_leave_levant_unchanged() {
    assert_rejections_leave_state_unchanged(Estimator::Levant(levant(1.0)));
    let mut cfg = LevantConfig::new(1.0);
    cfg.init = LevantInit::FiniteDifference;
    assert_rejections_leave_state_unchanged(Estimator::Levant(Levant::new(cfg).unwrap()));
}

#[test]
fn rejected_samples_leave_savitzky_golay_unchanged() {
    assert_rejections_leave_state_unchanged(Estimator::SavitzkyGolay(Box::new(sg(7, 2))));
    assert_rejections_leave_state_unchanged(Estimator::SavitzkyGolay(Box::new(sg(30, 3))));
}

#[test]
fn reset_forgets_everything() {
    for mut d in [
        Estimator::Levant(levant(1.0)),
        Estimator::SavitzkyGolay(Box::new(sg(9, 3))),
    ] {
        d.update(5.0, 1.0).unwrap();
        d.update(5.1, 1.2).unwrap();
        d.reset();
        assert_eq!(d.last_time(), None);
        // An earlier time is fine after a reset, and starts afresh.
        assert_eq!(
            d.update(1.0, 3.0).unwrap(),
            Estimate {
                value: 3.0,
                rate: 0.0,
                acceleration: 0.0
            }
        );
    }
}

// --- configuration -------------------------------------------------------------

#[test]
fn invalid_configurations_are_refused() {
    for l in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            Levant::new(LevantConfig::new(l)),
            Err(ConfigError::Lipschitz(_))
        ));
    }
    let mut cfg = LevantConfig::new(1.0);
    cfg.lambda = [1.1, 0.0, 2.0];
    assert!(matches!(Levant::new(cfg), Err(ConfigError::Lambda(_))));
    let bad = |window, order| {
        SavitzkyGolay::new(SavitzkyGolayConfig {
            window,
            order,
            span_s: None,
        })
        .err()
    };
    assert_eq!(
        bad(MAX_WINDOW + 1, 2),
        Some(ConfigError::Window {
            window: MAX_WINDOW + 1,
            min: 3,
            max: MAX_WINDOW
        })
    );
    assert_eq!(
        bad(3, 3),
        Some(ConfigError::Window {
            window: 3,
            min: 4,
            max: MAX_WINDOW
        })
    );
    assert_eq!(bad(10, 4), Some(ConfigError::Order(4)));
    assert_eq!(bad(10, 1), Some(ConfigError::Order(1)));
    assert!(bad(MAX_WINDOW, 3).is_none() && bad(3, 2).is_none());
}

#[test]
fn configurations_parse_and_refuse_unknown_fields() {
    let c: EstimatorConfig = serde_json::from_str(
        r#"{"kind": "levant", "lipschitz": 0.5, "init": "finite_difference"}"#,
    )
    .unwrap();
    let EstimatorConfig::Levant(l) = &c else {
        panic!("{c:?}")
    };
    assert_eq!(
        (l.lipschitz, l.init, l.discretisation, l.lambda),
        (
            0.5,
            LevantInit::FiniteDifference,
            Discretisation::Homogeneous,
            DEFAULT_LAMBDA
        )
    );
    let c: EstimatorConfig =
        serde_json::from_str(r#"{"kind": "savitzky_golay", "window": 31, "order": 3}"#).unwrap();
    assert_eq!(
        c,
        EstimatorConfig::SavitzkyGolay(SavitzkyGolayConfig {
            window: 31,
            order: 3,
            span_s: None,
        })
    );
    for bad in [
        r#"{"kind": "levant", "lipschitz": 0.5, "lipshitz": 1}"#,
        r#"{"kind": "savitzky_golay", "window": 31, "widow": 3}"#,
        r#"{"kind": "kalman", "window": 31}"#,
        r#"{"kind": "levant"}"#,
    ] {
        assert!(
            serde_json::from_str::<EstimatorConfig>(bad).is_err(),
            "{bad}"
        );
    }
    assert!(serde_json::from_str::<LevantConfig>(r#"{"lipschitz": 1, "extra": 0}"#).is_err());
    // Parses, but build() refuses the value.
    let c: EstimatorConfig =
        serde_json::from_str(r#"{"kind": "levant", "lipschitz": -1}"#).unwrap();
    assert!(c.build().is_err());
    let bank: ChannelBankConfig = serde_json::from_str(
        r#"{"heave": {"kind": "levant", "lipschitz": 1.0},
            "roll": {"kind": "levant", "lipschitz": 5.0},
            "pitch": {"kind": "savitzky_golay", "window": 31, "order": 3},
            "yaw": {"kind": "savitzky_golay", "window": 21},
            "yaw_unwrap_period": 360}"#,
    )
    .unwrap();
    bank.build().unwrap();
    assert!(serde_json::from_str::<ChannelBankConfig>(r#"{"heave": {"kind": "levant", "lipschitz": 1.0}, "roll": {"kind": "levant", "lipschitz": 1.0}, "pitch": {"kind": "levant", "lipschitz": 1.0}, "yaw": {"kind": "levant", "lipschitz": 1.0}, "surge": 1}"#).is_err());
}

// --- bank -----------------------------------------------------------------------

fn bank() -> ChannelBank<Estimator> {
    ChannelBank::new([
        Estimator::Levant(levant(1.0)),
        Estimator::Levant(levant(5.0)),
        Estimator::SavitzkyGolay(Box::new(sg(21, 3))),
        Estimator::SavitzkyGolay(Box::new(sg(21, 2))),
    ])
}

#[test]
fn bank_rejects_a_sample_set_atomically() {
    let mut b = bank();
    for k in 0..20 {
        let t = k as f64 * 0.05;
        b.update(t, [t.sin(), 2.0 * t.cos(), 0.1 * t, 90.0])
            .unwrap();
    }
    let mut twin = b.clone();
    let err = b.update(1.0, [0.1, f64::NAN, 0.2, 90.0]).unwrap_err();
    assert_eq!(err.channel, Channel::Roll);
    assert!(matches!(err.error, DifferentiatorError::NonFiniteValue(_)));
    let last = b.estimator(Channel::Heave).last_time().unwrap();
    let err = b.update(last, [0.1, 0.1, 0.2, 90.0]).unwrap_err();
    assert_eq!(
        (err.channel, err.error.clone()),
        (
            Channel::Heave,
            DifferentiatorError::NonIncreasingTime {
                previous_s: last,
                t_s: last
            }
        )
    );
    let x = [0.8, 1.1, 0.1, 90.0];
    assert_eq!(b.update(1.0, x).unwrap(), twin.update(1.0, x).unwrap());
    assert_eq!(b.estimator(Channel::Pitch).last_time(), Some(1.0));
}

#[test]
fn bank_unwraps_heading() {
    // Heading turning at 12°/s through north: 354, 354.6, ..., 359.4, 0.0, ...
    let mut b = bank().with_unwrap(Channel::Yaw, 360.0).unwrap();
    let mut last = Estimate::default();
    for k in 0..400 {
        let t = k as f64 * 0.05;
        let heading = (300.0 + 12.0 * t).rem_euclid(360.0);
        last = b.update(t, [0.0, 0.0, 0.0, heading]).unwrap()[Channel::Yaw.index()];
        if t > 2.0 {
            assert!(
                (last.rate - 12.0).abs() < 1e-6,
                "t={t}: yaw rate {}",
                last.rate
            );
        }
    }
    assert!(
        (last.value - (300.0 + 12.0 * 19.95)).abs() < 1e-6,
        "continuous yaw {}",
        last.value
    );
    assert!(bank().with_unwrap(Channel::Yaw, 0.0).is_err());
    // Without unwrapping the wrap is a 360° step and the rate is garbage.
    let mut plain = bank();
    let worst = (0..400)
        .map(|k| {
            let t = k as f64 * 0.05;
            let h = (300.0 + 12.0 * t).rem_euclid(360.0);
            plain.update(t, [0.0, 0.0, 0.0, h]).unwrap()[3].rate
        })
        .fold(0.0_f64, |m, r| m.max((r - 12.0).abs()));
    assert!(worst > 100.0);
}

// --- documented figures ------------------------------------------------------------

/// One row of the documented table.
struct Row {
    signal: &'static str,
    unit: &'static str,
    amplitude: f64,
    noise: f64,
    rate_hz: f64,
}

/// The estimators of the table for a row: Levant with L = 2 A ω³, and a cubic
/// Savitzky-Golay over a 1.5 s span.
fn table_estimators(row: &Row) -> Vec<(String, Estimator)> {
    let l = suggested_lipschitz(row.amplitude, 8.0, 2.0);
    let w = (1.5 * row.rate_hz) as usize + 1;
    vec![
        (format!("Levant L={l:.3}"), Estimator::Levant(levant(l))),
        (
            format!("SG p=3 W={w}"),
            Estimator::SavitzkyGolay(Box::new(sg(w, 3))),
        ),
    ]
}

fn table_rows() -> Vec<Row> {
    let mut rows = Vec::new();
    for (signal, unit, amplitude, noise) in [("roll", "deg", 5.0, 0.01), ("heave", "m", 1.0, 0.01)]
    {
        for rate_hz in [20.0, 100.0] {
            for noise in [0.0, noise] {
                rows.push(Row {
                    signal,
                    unit,
                    amplitude,
                    noise,
                    rate_hz,
                });
            }
        }
    }
    rows
}

fn run_row(row: &Row, d: &mut Estimator) -> SineFigures {
    let case = SineCase {
        amplitude: row.amplitude,
        period_s: 8.0,
        sample_rate_hz: row.rate_hz,
        settle_s: 40.0,
        periods: 10,
    };
    let mut rng = SmallRng::seed_from_u64(2024);
    measure_sine(d, &case, || row.noise * gauss(&mut rng)).unwrap()
}

/// Prints the table of `docs/differentiator.md` and checks its headline
/// claims: `cargo test -p cranetwin-mru differentiator::tests::figures_table -- --nocapture`.
#[test]
fn figures_table() {
    println!("| signal | rate | noise σ | estimator | rate RMS err | rate err % | rate lag ms | acc RMS err | acc err % | acc lag ms | acc gain |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for row in table_rows() {
        for (name, mut d) in table_estimators(&row) {
            let f = run_row(&row, &mut d);
            println!(
                "| {} {} {} | {} Hz | {} {} | {} | {:.2e} | {:.2} | {:.1} | {:.2e} | {:.1} | {:.0} | {:.3} |",
                row.signal, row.amplitude, row.unit, row.rate_hz, row.noise, row.unit, name,
                f.rate_rms_error, 100.0 * f.rate_rms_error / f.rate_amplitude, 1e3 * f.rate_lag_s,
                f.acceleration_rms_error, 100.0 * f.acceleration_rms_error / f.acceleration_amplitude,
                1e3 * f.acceleration_lag_s, f.acceleration_gain,
            );
            let rel_rate = f.rate_rms_error / f.rate_amplitude;
            let rel_acc = f.acceleration_rms_error / f.acceleration_amplitude;
            // Headline claims of the doc (loose, so noise seeds do not matter).
            if row.noise == 0.0 {
                assert!(
                    rel_rate < 0.02 && rel_acc < 0.12,
                    "{name}: {rel_rate} {rel_acc}"
                );
                assert!(
                    f.rate_lag_s.abs() < 0.03,
                    "{name}: rate lag {}",
                    f.rate_lag_s
                );
            } else {
                assert!(
                    rel_rate < 0.1 && rel_acc < 0.4,
                    "{name}: {rel_rate} {rel_acc}"
                );
            }
        }
    }
    // Euler versus homogeneous discretisation, noise-free heave at 20 Hz.
    let row = Row {
        signal: "heave",
        unit: "m",
        amplitude: 1.0,
        noise: 0.0,
        rate_hz: 20.0,
    };
    let l = suggested_lipschitz(1.0, 8.0, 2.0);
    let mut cfg = LevantConfig::new(l);
    cfg.discretisation = Discretisation::Euler;
    let euler = run_row(&row, &mut Estimator::Levant(Levant::new(cfg).unwrap()));
    let homogeneous = run_row(&row, &mut Estimator::Levant(levant(l)));
    println!(
        "\nheave 20 Hz noise-free, rate RMS error: homogeneous {:.2e} m/s (lag {:.1} ms), Euler {:.2e} m/s (lag {:.1} ms)",
        homogeneous.rate_rms_error, 1e3 * homogeneous.rate_lag_s, euler.rate_rms_error, 1e3 * euler.rate_lag_s
    );
    assert!(euler.rate_rms_error > 1.5 * homogeneous.rate_rms_error);
}

#[test]
fn suggested_lipschitz_is_a_omega_cubed() {
    let w: f64 = PI / 4.0;
    assert!((suggested_lipschitz(5.0, 8.0, 1.0) - 5.0 * w.powi(3)).abs() < 1e-12);
    assert!((suggested_lipschitz(1.0, 8.0, 2.0) - 2.0 * w.powi(3)).abs() < 1e-12);
}
