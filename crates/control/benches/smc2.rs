//! What one sample of the 2-SMC costs, and of what: the nominal model's
//! pass (with and without the ground-frame sway), the whole `control`
//! call with the capacity bench's 20 substeps, and with one; and four
//! twins' samples one at a time against their passes taken over SIMD
//! lanes, as the service's workers take them (after checking that both
//! give the same bits).
//!
//! The capacity bench of issue #4 (`bench/service-boom-3d-smc2.json`)
//! samples the 2-SMC at every step of the 3-D boom; this says where that
//! sample's time goes, on the bench's gains and the thesis's plant.
//!
//! ```sh
//! cargo bench -p cranetwin-control --bench smc2
//! ```
//!
//! A number after `--` sets the calls per variant (200 000 by default).

use std::hint::black_box;
use std::time::Instant;

use cranetwin_control::controller::{Controller, GivenPass, Measurement, Setpoint};
use cranetwin_control::nominal::{nominal_terms_and_ground_sway, nominal_terms_static};
use cranetwin_control::second_order::{
    SecondOrderGains, SecondOrderSlidingMode, SigmaM, SwayFrame,
};
use cranetwin_dynamics::exercise::{exercise_sea, Exercise};
use cranetwin_dynamics::lanes::gather;
use cranetwin_dynamics::model::BoomCrane3dParams;
use cranetwin_dynamics::plant::lanes::vessel_lanes;
use cranetwin_dynamics::plant::vessel_arrays;
use cranetwin_dynamics::spec::ModelSpec;
use cranetwin_dynamics::Plant;
use nalgebra::{DMatrix, DVector, SVector};

type Q = SVector<f64, 5>;

fn plant() -> Plant<BoomCrane3dParams, 5> {
    Plant::<BoomCrane3dParams, 5>::try_from(
        ModelSpec::thesis("boom_3d")
            .and_then(|spec| spec.build().ok())
            .expect("the thesis model builds"),
    )
    .unwrap_or_else(|_| unreachable!("a boom_3d spec builds a boom_3d plant"))
}

/// The gains of `bench/service-boom-3d-smc2.json`.
fn gains(substeps: usize) -> SecondOrderGains {
    SecondOrderGains {
        gamma: DMatrix::from_row_slice(
            3,
            5,
            &[
                1.0, 0.0, 0.0, 0.5, 0.0, //
                0.0, 1.0, 0.0, 0.0, -0.5, //
                0.0, 0.0, 1.0, 0.0, 0.0,
            ],
        ),
        lambda: DMatrix::from_row_slice(
            3,
            5,
            &[
                2.0, 0.0, 0.0, -1.0, 0.0, //
                0.0, 2.0, 0.0, 0.0, 1.0, //
                0.0, 0.0, 1.0, 0.0, 0.0,
            ],
        ),
        lambda_w: DVector::from_element(3, 1.0),
        xi_m: DVector::from_element(3, 200.0),
        psi_m: DVector::from_element(3, 500.0),
        eta: DVector::from_element(3, 30.0),
        sigma_m: SigmaM::Extremal(DVector::zeros(3)),
        sway: SwayFrame::Ground,
        boundary_layer: 0.0,
        substeps,
    }
}

fn main() {
    let calls: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(200_000);
    let sea = exercise_sea::<BoomCrane3dParams, 5>();
    let base = plant().model.exercise_initial();
    let h = 1e-3;
    // The measurement at sample k: the exercise state drifting a little,
    // the sea at its time.
    let measurement = |k: usize| {
        let t = 1.3 + k as f64 * h;
        let s = (k % 1000) as f64 * 1e-3;
        Measurement {
            t,
            q: base.q + Q::from([0.02 * s, -0.01 * s, 0.1 * s, 0.01 * s, -0.01 * s]),
            qd: base.qd + Q::from([0.001, 0.0005, -0.01 * s, 0.01, -0.005]),
            vessel: sea.state_at(t),
        }
    };
    let setpoint = Setpoint::hold(Q::from([0.05, 1.0, 15.0, 0.0, 0.0]));
    let ms: Vec<_> = (0..calls).map(measurement).collect();
    let model = plant();

    let mut law20 = SecondOrderSlidingMode::new(plant(), gains(20)).expect("the gains");
    let mut law1 = SecondOrderSlidingMode::new(plant(), gains(1)).expect("the gains");
    let four_laws = || {
        std::array::from_fn(|_| SecondOrderSlidingMode::new(plant(), gains(20)).expect("the gains"))
    };
    let (mut alone, mut lanes): ([SecondOrderSlidingMode<BoomCrane3dParams, 5>; 4], _) =
        (four_laws(), four_laws());
    let mut u = [0.0; 3];
    // Four twins' samples through one pass over lanes, as the service's
    // workers take them (cranetwin_twin::step_lanes).
    let group = Plant::lanes([&model; 4]).expect("one plant");
    let in_lanes = |laws: &mut [SecondOrderSlidingMode<BoomCrane3dParams, 5>; 4],
                    four: &[Measurement<5>],
                    u: &mut [[f64; 3]; 4]| {
        let vessels: [[[f64; 6]; 3]; 4] = std::array::from_fn(|k| {
            vessel_arrays(
                &model
                    .effective_vessel(four[k].t, &four[k].vessel)
                    .expect("a sea"),
            )
        });
        let vessel = vessel_lanes(&vessels).expect("the sea moves every angle");
        let q = gather(std::array::from_fn(|k| &four[k].q));
        let qd = gather(std::array::from_fn(|k| &four[k].qd));
        let passes = group.inertial_terms_and_ground_sway(&q, &qd, &vessel);
        for (k, (terms, sway)) in passes.per_twin.iter().enumerate() {
            laws[k]
                .control_given(&four[k], &setpoint, &mut u[k], GivenPass { terms, sway })
                .expect("a sample");
        }
    };
    // The two ways give the same bits (on laws of their own).
    {
        let (mut a, mut b) = (four_laws(), four_laws());
        let (mut ua, mut ub) = ([[0.0; 3]; 4], [[0.0; 3]; 4]);
        for four in ms.chunks_exact(4).take(100) {
            for k in 0..4 {
                a[k].control(&four[k], &setpoint, &mut ua[k])
                    .expect("a sample");
            }
            in_lanes(&mut b, four, &mut ub);
            assert_eq!(
                ua.map(|u| u.map(f64::to_bits)),
                ub.map(|u| u.map(f64::to_bits)),
                "the lanes' samples are not the samples alone"
            );
        }
    }
    let mut u4 = [[0.0; 3]; 4];
    let names = [
        "nominal pass (M, h, E)",
        "nominal pass with the ground-frame sway",
        "control, 20 substeps",
        "control, 1 substep",
        "control, four twins one at a time",
        "control, four twins, the pass over lanes",
    ];
    // Each variant takes four samples (one of four twins, or four of one).
    let mut run = |variant: usize, four: &[Measurement<5>]| match variant {
        0 => {
            for m in four {
                black_box(nominal_terms_static(&model, black_box(m), true).expect("a sample"));
            }
        }
        1 => {
            for m in four {
                black_box(
                    nominal_terms_and_ground_sway(&model, black_box(m), true).expect("a sample"),
                );
            }
        }
        2 | 3 => {
            let law = if variant == 2 { &mut law20 } else { &mut law1 };
            for m in four {
                law.control(black_box(m), &setpoint, &mut u)
                    .expect("a sample");
                black_box(&u);
            }
        }
        4 => {
            for (law, m) in alone.iter_mut().zip(four) {
                law.control(black_box(m), &setpoint, &mut u)
                    .expect("a sample");
                black_box(&u);
            }
        }
        _ => {
            in_lanes(&mut lanes, black_box(four), &mut u4);
            black_box(&u4);
        }
    };
    // The host's speed drifts within minutes: the variants take turns,
    // round after round, and each is read by its fastest round.
    let rounds = 5;
    let mut ns = [[0.0; 5]; 6];
    for round in 0..rounds {
        for (variant, row) in ns.iter_mut().enumerate() {
            for four in ms.chunks_exact(4).take(calls / 40) {
                run(variant, four);
            }
            let start = Instant::now();
            for four in ms.chunks_exact(4) {
                run(variant, four);
            }
            row[round] = start.elapsed().as_secs_f64() * 1e9 / (calls / 4 * 4) as f64;
        }
    }
    println!("2-SMC on the 3-D boom, {calls} samples a variant and round, ns a sample:");
    println!("| variant | fastest | rounds |");
    println!("|---|---|---|");
    for (name, row) in names.iter().zip(ns) {
        let fastest = row.iter().copied().fold(f64::INFINITY, f64::min);
        let all: Vec<String> = row.iter().map(|v| format!("{v:.0}")).collect();
        println!("| {name} | {fastest:.0} | {} |", all.join(", "));
    }
}
