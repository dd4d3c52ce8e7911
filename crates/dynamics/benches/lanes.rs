//! Stepping several twins in SIMD lanes: the plant's generic pass
//! (`Plant::acceleration_generic`, the code the stepper runs over `f64`)
//! over [`Lanes<W>`](cranetwin_dynamics::lanes::Lanes) against `W` calls
//! over `f64`, for the 3-D boom on a moving vessel with the thesis's
//! friction.
//!
//! The capacity bench of issue #4 at a 1 ms step asks for a step about
//! 1.5 × cheaper (BENCHMARKS.md); this measures what lanes give the plant.
//! It first checks that every lane's `q̈` equals its twin's `f64` call bit
//! for bit, and stops if not.
//!
//! ```sh
//! cargo bench -p cranetwin-dynamics --bench lanes
//! ```
//!
//! A number after `--` sets the calls per variant (2 000 000 by default).

fn main() {
    use std::hint::black_box;
    use std::time::Instant;

    use cranetwin_dynamics::exercise::{exercise_sea, Exercise};
    use cranetwin_dynamics::lanes::{gather, Lanes};
    use cranetwin_dynamics::model::BoomCrane3dParams;
    use cranetwin_dynamics::plant::{vessel_arrays, External};
    use cranetwin_dynamics::spec::ModelSpec;
    use cranetwin_dynamics::Plant;
    use nalgebra::SVector;

    type Q = SVector<f64, 5>;

    // The thesis's 3-D boom with its friction and wind exposure (Sec. 6.3.2).
    let plant = Plant::<BoomCrane3dParams, 5>::try_from(
        ModelSpec::thesis("boom_3d")
            .and_then(|spec| spec.build().ok())
            .expect("the thesis model builds"),
    )
    .unwrap_or_else(|_| unreachable!("a boom_3d spec builds a boom_3d plant"));
    let sea = exercise_sea::<BoomCrane3dParams, 5>();
    let t = 1.3;
    let base = plant.model.exercise_initial();
    let vessel = vessel_arrays(&plant.effective_vessel(t, &sea.state_at(t)).expect("a sea"));
    // Four twins near the exercise state, each its own q and q̇.
    let twins: [(Q, Q); 4] = std::array::from_fn(|k| {
        let k = k as f64;
        let dq = Q::from([
            0.02 * k,
            -0.01 * k,
            0.1 * k,
            0.015 * k - 0.02,
            0.01 - 0.01 * k,
        ]);
        let dqd = Q::from([0.001 * k, 0.0005, -0.01 * k, 0.01, -0.005 * k]);
        (base.q + dq, base.qd + dqd)
    });
    let u = [2.0e5, 1.0e5, 3.0e4];
    let ext = External::<f64, 5> {
        vessel,
        disturbance: Q::zeros(),
        wind_velocity_m_s: [0.0; 2],
    };
    let scalar_rhs = |q: &Q, qd: &Q| {
        plant
            .acceleration_generic(q, qd, &u, &ext, true)
            .expect("M positive definite")
    };

    // What W lanes of those twins take per twin and RHS, and a check that
    // every lane is its f64 call to the bit.
    fn lanes_rhs<const W: usize>(
        plant: &Plant<BoomCrane3dParams, 5>,
        twins: &[(Q, Q); 4],
        ext: &External<f64, 5>,
        u: &[f64; 3],
        scalar: &dyn Fn(&Q, &Q) -> Q,
        calls: usize,
    ) -> f64 {
        let q = gather::<5, W>(std::array::from_fn(|k| &twins[k].0));
        let qd = gather::<5, W>(std::array::from_fn(|k| &twins[k].1));
        let ext_l = External::<Lanes<W>, 5> {
            vessel: ext.vessel.map(|r| r.map(Lanes::splat)),
            disturbance: SVector::from_element(Lanes::splat(0.0)),
            wind_velocity_m_s: ext.wind_velocity_m_s,
        };
        let u_l = u.map(Lanes::<W>::splat);
        let a = plant
            .acceleration_generic(&q, &qd, &u_l, &ext_l, true)
            .expect("M positive definite");
        for (k, (qk, qdk)) in twins.iter().take(W).enumerate() {
            let want = scalar(qk, qdk);
            for i in 0..5 {
                assert_eq!(
                    want[i].to_bits(),
                    a[i].0[k].to_bits(),
                    "lane {k} of {W}, coordinate {i}: {} against {}",
                    a[i].0[k],
                    want[i]
                );
            }
        }
        let start = Instant::now();
        let mut sink = Lanes::<W>::splat(0.0);
        for c in 0..calls / W {
            let mut q = q;
            q[0] += Lanes::splat(1e-12 * (c & 1023) as f64);
            let a = plant
                .acceleration_generic(black_box(&q), black_box(&qd), &u_l, black_box(&ext_l), true)
                .expect("M positive definite");
            sink += a.sum();
        }
        black_box(sink);
        start.elapsed().as_secs_f64() / (calls / W * W) as f64
    }

    // `cargo bench` passes `--bench`; a number among the arguments sets
    // the calls per variant (fewer for callgrind).
    let calls = std::env::args()
        .find_map(|a| a.parse::<usize>().ok())
        .unwrap_or(2_000_000);
    println!("3-D boom, q̈ (Plant::acceleration_generic) at the exercise state, ns per twin:");
    println!("| round | f64 | 2 lanes | 4 lanes | 4 lanes against f64 |");
    println!("|---|---|---|---|---|");
    for round in 1..=3 {
        let start = Instant::now();
        let mut sink = 0.0;
        for c in 0..calls {
            let (q, qd) = &twins[c & 3];
            let mut q = *q;
            q[0] += 1e-12 * ((c >> 2) & 1023) as f64;
            sink += scalar_rhs(black_box(&q), black_box(qd)).sum();
        }
        black_box(sink);
        let f64_ns = 1e9 * start.elapsed().as_secs_f64() / calls as f64;
        let two = 1e9 * lanes_rhs::<2>(&plant, &twins, &ext, &u, &scalar_rhs, calls);
        let four = 1e9 * lanes_rhs::<4>(&plant, &twins, &ext, &u, &scalar_rhs, calls);
        println!(
            "| {round} | {f64_ns:.0} | {two:.0} | {four:.0} | {:.2} × |",
            f64_ns / four
        );
    }
}
