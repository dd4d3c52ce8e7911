//! Stepping runs of one plant together (one model, Coulomb law and drag
//! law; the payload mass, the friction coefficients and the drag's factor
//! may differ, and each run is in its own sea and wind), the plant's RK4
//! stages and the controllers' nominal pass over SIMD lanes.
//!
//! Each run still prepares its own step: its row, its references, its
//! controller's sample ([`Stepper::begin`], [`Stepper::finish`]). When the
//! four controllers' samples would each evaluate exactly the pass a plant
//! evaluates (a 2-SMC on the ground-frame sway whose nominal model is its
//! plant), that pass is evaluated once for the four, over lanes, and each
//! controller samples with its own lane (`Controller::control_given`).
//! Then the plant's four RK4 stages of all [`LANES`] runs go through one
//! pass over [`Lanes`](cranetwin_dynamics::lanes::Lanes), which costs
//! about what two `f64` passes do. Every lane holds exactly the bits its
//! run's own `f64` step gives, so grouping changes no number: the tests
//! step runs both ways and compare every row.
//!
//! The lanes are taken only when nothing in the step needs a run to
//! decide alone. Any of these makes the group step its runs one at a time,
//! from scratch, with nothing of the lane attempt kept: runs of different
//! plants (model or parameters other than the payload mass, the friction
//! coefficients and the drag's factor: the pass evaluates one model, with
//! those lane by lane); a run that does not integrate this
//! step (ended, faulted); runs of different steps; a stage that a run's
//! own step would refuse (a state outside the model, a non-finite input
//! or vessel, a singular mass matrix, a non-finite acceleration or
//! state); lanes with a vessel angle at rest in some and not in others
//! (the pass skips a still angle's terms only when it is still in every
//! lane). The one-at-a-time step is
//! then the run's ordinary step, with its ordinary errors. (The first
//! stage takes the controllers' `M` and `h` when all four have them, and
//! evaluates them for all four otherwise: the same bits either way.) The
//! controllers' pass is taken over lanes on the same terms, and only when
//! all four sample in this step; else each evaluates its own.

use cranetwin_control::controller::GivenPass;
use cranetwin_dynamics::integrate::State;
use cranetwin_dynamics::lanes::{gather, lane, Lanes};
use cranetwin_dynamics::model::*;
use cranetwin_dynamics::plant::lanes::{vessel_lanes, PlantLanes, TermsAndSwayLanes};
use cranetwin_dynamics::plant::{vessel_arrays, External, InertialTerms};
use cranetwin_dynamics::spec::AnyPlant;
use cranetwin_dynamics::{CraneModel, Environment, Plant};
use nalgebra::SVector;

use super::{Begun, Pending, Prepared, StepStatus, Stepper, TwinStepper};

/// Runs a group steps together: four, one AVX vector of `f64`.
pub const LANES: usize = 4;

/// What [`step_lanes`] did: each run's status, whether the plant's
/// stages ran over lanes (else one run at a time), and whether the
/// controllers' samples took their nominal pass from one pass over lanes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LaneStep {
    pub status: [StepStatus; LANES],
    pub in_lanes: bool,
    pub controls_in_lanes: bool,
}

type L = Lanes<LANES>;

/// Steps [`LANES`] runs one step each, as [`TwinStepper::step`] would one
/// after the other (the same rows, states and statuses, to the bit),
/// `rows[k]` taking run `k`'s row,
/// with the plant's RK4 stages of runs of one model over SIMD lanes when
/// the step allows (module doc).
pub fn step_lanes(
    runs: &mut [&mut dyn TwinStepper; LANES],
    rows: &mut [&mut [f64]; LANES],
) -> LaneStep {
    macro_rules! as_model {
        ($($params:ty, $n:literal);* $(;)?) => {
            $(
                if runs.iter_mut().all(|r| r.as_any_mut().is::<Stepper<$params, $n>>()) {
                    let typed = runs.each_mut().map(|r| {
                        r.as_any_mut()
                            .downcast_mut::<Stepper<$params, $n>>()
                            .expect("checked just above")
                    });
                    return step_group(typed, rows);
                }
            )*
        };
    }
    as_model!(
        LabGantry2dParams, 2;
        LabGantry3dParams, 4;
        GantryCrane2dParams, 3;
        GantryCrane3dParams, 4;
        BoomCrane2dParams, 3;
        BoomCrane3dParams, 5;
    );
    LaneStep {
        status: std::array::from_fn(|k| runs[k].step(rows[k])),
        in_lanes: false,
        controls_in_lanes: false,
    }
}

/// [`step_lanes`] over four owners of a run and its row (a worker's jobs,
/// a probe's twins): `split` lends each one's run and row.
pub fn step_lanes_of<T>(
    group: &mut [T; LANES],
    split: fn(&mut T) -> (&mut dyn TwinStepper, &mut [f64]),
) -> LaneStep {
    let mut rows: [Option<&mut [f64]>; LANES] = Default::default();
    let mut owners = group.iter_mut();
    let mut runs: [&mut dyn TwinStepper; LANES] = std::array::from_fn(|k| {
        let (run, row) = split(owners.next().expect("LANES owners"));
        rows[k] = Some(row);
        run
    });
    let mut rows = rows.map(|r| r.expect("filled with the runs"));
    step_lanes(&mut runs, &mut rows)
}

fn step_group<M: CraneModel<N>, const N: usize>(
    mut runs: [&mut Stepper<M, N>; LANES],
    rows: &mut [&mut [f64]; LANES],
) -> LaneStep
where
    Plant<M, N>: TryFrom<AnyPlant, Error = AnyPlant>,
{
    let begun = runs.each_mut().map(|r| r.begin());
    // Payload changes happen in `begin`: the plants are compared after.
    let plant = Plant::lanes(std::array::from_fn(|k| &runs[k].plant));
    let given = plant
        .as_ref()
        .and_then(|plant| controller_passes(plant, &runs, &begun));
    let prepared: [Prepared<N>; LANES] = std::array::from_fn(|k| match &begun[k] {
        Err(ended) => Prepared::Ended(*ended),
        Ok(b) => runs[k].finish(
            rows[k],
            b,
            given.as_ref().map(|g| GivenPass {
                terms: &g.per_twin[k].0,
                sway: &g.per_twin[k].1,
            }),
        ),
    });
    let pending = prepared.each_ref().map(|p| match p {
        Prepared::Integrate(p) => Some(p),
        Prepared::Ended(_) => None,
    });
    let all_integrate = pending.iter().all(Option::is_some);
    let done = plant.as_ref().filter(|_| all_integrate).and_then(|plant| {
        integrate_lanes(
            plant,
            &runs,
            pending.map(|p| p.expect("all integrate")),
            given.as_ref().map(|g| &g.in_lanes),
        )
    });
    if let Some(done) = done {
        for (run, (state, carried)) in runs.iter_mut().zip(done) {
            run.state = state;
            run.carried = Some(carried);
            run.k += 1;
        }
        return LaneStep {
            status: [StepStatus::Continue; LANES],
            in_lanes: true,
            controls_in_lanes: given.is_some(),
        };
    }
    let mut status = [StepStatus::Continue; LANES];
    for ((run, p), s) in runs.iter_mut().zip(prepared).zip(&mut status) {
        *s = match p {
            Prepared::Ended(ended) => ended,
            Prepared::Integrate(p) => run.integrate(p),
        };
    }
    LaneStep {
        status,
        in_lanes: false,
        controls_in_lanes: given.is_some(),
    }
}

/// The nominal passes of the four runs' controller samples, over lanes
/// ([`PlantLanes::inertial_terms_and_ground_sway`]), when every run's
/// sample takes one ([`Stepper::takes_given_pass`]) and the lanes give
/// each its own bits: every state inside the model, every vessel finite
/// and the lanes' vessels alike where the pass branches on them. Else
/// `None`, and each controller evaluates its own pass, with its own
/// errors. `plant` is the runs' plants over lanes.
fn controller_passes<M: CraneModel<N>, const N: usize>(
    plant: &PlantLanes<M, N, LANES>,
    runs: &[&mut Stepper<M, N>; LANES],
    begun: &[Result<Begun<N>, StepStatus>; LANES],
) -> Option<TermsAndSwayLanes<N, LANES>>
where
    Plant<M, N>: TryFrom<AnyPlant, Error = AnyPlant>,
{
    let mut vessels = [[[0.0; 6]; 3]; LANES];
    let mut measured = [None; LANES];
    for (k, run) in runs.iter().enumerate() {
        let b = begun[k].as_ref().ok()?;
        if !run.takes_given_pass(b) {
            return None;
        }
        let m = &b.m;
        run.plant.check_state(m.t, &m.q, &m.qd).ok()?;
        vessels[k] = vessel_arrays(&run.plant.effective_vessel(m.t, &m.vessel).ok()?);
        measured[k] = Some(m);
    }
    let vessel = vessel_lanes(&vessels)?;
    let m = measured.map(|m| m.expect("every run checked above"));
    let q = gather(m.map(|m| &m.q));
    let qd = gather(m.map(|m| &m.qd));
    Some(plant.inertial_terms_and_ground_sway(&q, &qd, &vessel))
}

/// The group's RK4 step over lanes, the same operations in the same order
/// as `Rk4::step` and `Plant::acceleration_given` per lane: each run's new
/// state and the environment of its last stage, or `None` (nothing
/// changed) where a run must step alone. `controllers_in_lanes` are the
/// controllers' `M` and `h` still in lanes, when their pass was taken over
/// lanes ([`controller_passes`]): the first stage then takes them as they
/// are rather than gathering each controller's copy back into lanes.
#[allow(clippy::type_complexity)]
fn integrate_lanes<M: CraneModel<N>, const N: usize>(
    plant: &PlantLanes<M, N, LANES>,
    runs: &[&mut Stepper<M, N>; LANES],
    pending: [&Pending<N>; LANES],
    controllers_in_lanes: Option<&InertialTerms<L, N>>,
) -> Option<[(State<N>, (f64, Environment<N>)); LANES]>
where
    Plant<M, N>: TryFrom<AnyPlant, Error = AnyPlant>,
{
    let h = runs[0].h;
    if runs.iter().any(|r| r.h != h) {
        return None;
    }
    // The controllers' `M` and `h` serve the first stage when every run
    // has them; when only some have (a run that picked up a payload no
    // longer shares its controller's), the first stage evaluates them for
    // all four, which gives the bits the controllers' passes gave (the
    // same pass at the same state).
    let first_terms = pending.iter().filter(|p| p.first_from_controller).count();
    let inputs = M::ACTUATORS.len();
    if runs.iter().any(|r| !r.u_held.iter().all(|v| v.is_finite())) {
        return None;
    }
    // A model has at most one actuator per coordinate (every model here):
    // an array, not a `Vec`, so that the step allocates nothing.
    if inputs > N {
        return None;
    }
    let u_lanes: [L; N] = std::array::from_fn(|j| {
        Lanes(std::array::from_fn(|k| {
            runs[k].u_held.get(j).copied().unwrap_or(0.0)
        }))
    });
    let u = &u_lanes[..inputs];
    let t: [f64; LANES] = std::array::from_fn(|k| pending[k].t);

    // The lanes' surroundings at their times `ts`: the vessel each plant
    // feels, the disturbance, and each lane's own wind (twins on other
    // vessels, gusts of other seeds). They depend on time alone, so the
    // two mid-point stages share one.
    let external =
        |ts: [f64; LANES], envs: &[Environment<N>; LANES]| -> Option<External<L, N, L>> {
            let mut vessels = [[[0.0; 6]; 3]; LANES];
            for k in 0..LANES {
                vessels[k] = vessel_arrays(
                    &runs[k]
                        .plant
                        .effective_vessel(ts[k], &envs[k].vessel)
                        .ok()?,
                );
            }
            Some(External {
                vessel: vessel_lanes(&vessels)?,
                disturbance: gather(
                    std::array::from_fn::<_, LANES, _>(|k| SVector::from(envs[k].disturbance))
                        .each_ref(),
                ),
                wind_velocity_m_s: std::array::from_fn(|c| {
                    Lanes(std::array::from_fn(|k| envs[k].wind_velocity_m_s[c]))
                }),
            })
        };
    // One stage at the lanes' times `ts` and states, in `ext`.
    let stage = |ts: [f64; LANES],
                 q: &SVector<L, N>,
                 qd: &SVector<L, N>,
                 ext: &External<L, N, L>,
                 terms: Option<InertialTerms<L, N>>|
     -> Option<SVector<L, N>> {
        for k in 0..LANES {
            runs[k]
                .plant
                .check_state(ts[k], &lane(q, k), &lane(qd, k))
                .ok()?;
        }
        let qdd = match terms {
            Some(terms) => plant.acceleration_from_terms(&terms, q, qd, u, ext, true),
            None => plant.acceleration_generic(q, qd, u, ext, true),
        }?;
        qdd.iter()
            .all(|a| a.0.iter().all(|x| x.is_finite()))
            .then_some(qdd)
    };

    let q = gather(runs.each_ref().map(|r| &r.state.q));
    let v = gather(runs.each_ref().map(|r| &r.state.qd));
    let envs1: [Environment<N>; LANES] = std::array::from_fn(|k| pending[k].env);
    let terms1 = if first_terms == LANES && controllers_in_lanes.is_some() {
        controllers_in_lanes.copied()
    } else if first_terms == LANES {
        let mut terms = [None; LANES];
        for (k, run) in runs.iter().enumerate() {
            terms[k] = Some(&run.ctl.law().inertial_terms()?.terms);
        }
        Some(InertialTerms::gather(
            terms.map(|t| t.expect("every lane's terms")),
        ))
    } else {
        None
    };
    let a1 = stage(t, &q, &v, &external(t, &envs1)?, terms1)?;
    let half = 0.5 * h;
    let half_l = L::splat(half);
    let q2 = q + v * half_l;
    let v2 = v + a1 * half_l;
    let t_half: [f64; LANES] = std::array::from_fn(|k| t[k] + half);
    // As the f64 step caches it: a stage at the time of the one before
    // takes that stage's environment.
    let env_at = |k: usize, ts: f64, before: (f64, &Environment<N>)| {
        if ts == before.0 {
            *before.1
        } else {
            Stepper::<M, N>::environment(&runs[k].exo, &runs[k].live, ts)
        }
    };
    let envs2: [Environment<N>; LANES] =
        std::array::from_fn(|k| env_at(k, t_half[k], (t[k], &envs1[k])));
    let ext2 = external(t_half, &envs2)?;
    let a2 = stage(t_half, &q2, &v2, &ext2, None)?;
    let q3 = q + v2 * half_l;
    let v3 = v + a2 * half_l;
    let a3 = stage(t_half, &q3, &v3, &ext2, None)?;
    let h_l = L::splat(h);
    let q4 = q + v3 * h_l;
    let v4 = v + a3 * h_l;
    let t_end: [f64; LANES] = std::array::from_fn(|k| t[k] + h);
    let envs4: [Environment<N>; LANES] =
        std::array::from_fn(|k| env_at(k, t_end[k], (t_half[k], &envs2[k])));
    let a4 = stage(t_end, &q4, &v4, &external(t_end, &envs4)?, None)?;
    let sixth = L::splat(h / 6.0);
    let two = L::splat(2.0);
    let q_new = q + (v + (v2 + v3) * two + v4) * sixth;
    let v_new = v + (a1 + (a2 + a3) * two + a4) * sixth;
    let finite = |x: &SVector<L, N>| x.iter().all(|l| l.0.iter().all(|x| x.is_finite()));
    if !(finite(&q_new) && finite(&v_new)) {
        return None;
    }
    Some(std::array::from_fn(|k| {
        (
            State {
                q: lane(&q_new, k),
                qd: lane(&v_new, k),
            },
            (t_end[k], envs4[k]),
        )
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::stepper;
    use crate::scenario::Scenario;

    fn scenario(path: &str, edit: impl Fn(&mut serde_json::Value)) -> Scenario {
        let file = format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR"));
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&file).expect(&file)).expect(&file);
        edit(&mut v);
        serde_json::from_value(v).expect(path)
    }

    /// Nudges coordinate `i` of the initial state.
    fn start_at(v: &mut serde_json::Value, i: usize, dq: f64) {
        let q = &mut v["initial"]["q"][i];
        *q = (q.as_f64().unwrap() + dq).into();
    }

    /// Steps the four scenarios alone and as a group (run `k` first alone
    /// for `offsets[k]` steps, so that the lanes are at different times),
    /// `steps` times, and compares every row and status to the bit.
    /// Returns how many group steps ran in lanes, in how many the
    /// controllers' passes did, and each run's last status.
    fn grouped_as_alone(
        scenarios: [Scenario; LANES],
        offsets: [usize; LANES],
        steps: usize,
    ) -> (usize, usize, [StepStatus; LANES]) {
        let build = || {
            scenarios
                .each_ref()
                .map(|s| stepper(s, None).expect("builds"))
        };
        let (mut alone, mut grouped) = (build(), build());
        let width = alone[0].layout().width();
        let mut want = vec![vec![]; LANES];
        let mut got = vec![vec![]; LANES];
        for k in 0..LANES {
            for _ in 0..offsets[k] + steps {
                let mut row = vec![0.0; alone[k].layout().width()];
                let status = alone[k].step(&mut row);
                want[k].push((row, status));
            }
            for _ in 0..offsets[k] {
                let mut row = vec![0.0; grouped[k].layout().width()];
                let status = grouped[k].step(&mut row);
                got[k].push((row, status));
            }
        }
        let (mut in_lanes, mut controls_in_lanes) = (0, 0);
        let mut buf = vec![vec![0.0; width.max(64)]; LANES];
        for _ in 0..steps {
            // A run past its end writes no row: start each from zeros, as
            // the alone runs' rows do.
            buf.iter_mut().for_each(|b| b.fill(0.0));
            let mut runs = grouped.each_mut().map(|r| &mut **r as &mut dyn TwinStepper);
            let widths = runs.each_ref().map(|r| r.layout().width());
            let mut rows = {
                let mut it = buf.iter_mut();
                std::array::from_fn(|k| &mut it.next().unwrap()[..widths[k]])
            };
            let step = step_lanes(&mut runs, &mut rows);
            in_lanes += usize::from(step.in_lanes);
            controls_in_lanes += usize::from(step.controls_in_lanes);
            for k in 0..LANES {
                got[k].push((rows[k].to_vec(), step.status[k]));
            }
        }
        for k in 0..LANES {
            assert_eq!(want[k].len(), got[k].len());
            for (n, ((wr, ws), (gr, gs))) in want[k].iter().zip(&got[k]).enumerate() {
                assert_eq!(ws, gs, "run {k}, row {n}: status");
                for (c, (w, g)) in wr.iter().zip(gr).enumerate() {
                    assert_eq!(
                        w.to_bits(),
                        g.to_bits(),
                        "run {k}, row {n}, column {c}: {g} against {w}"
                    );
                }
            }
        }
        (
            in_lanes,
            controls_in_lanes,
            std::array::from_fn(|k| got[k].last().expect("steps").1),
        )
    }

    const BENCH: &str = "bench/service-boom-3d-smc2.json";

    #[test]
    fn four_bench_twins_at_different_times_step_in_lanes_as_alone() {
        let scenarios = std::array::from_fn(|k| {
            scenario(BENCH, |v| {
                start_at(v, 0, 0.01 * k as f64);
                start_at(v, 3, 0.004 * k as f64 - 0.006);
            })
        });
        let (in_lanes, controls, last) = grouped_as_alone(scenarios, [0, 7, 130, 1001], 1500);
        assert_eq!(in_lanes, 1500, "every group step in lanes");
        assert_eq!(controls, 1500, "every controller pass in lanes");
        assert_eq!(last, [StepStatus::Continue; LANES]);
    }

    #[test]
    fn runs_ending_or_faulting_in_the_group_step_alone_from_then_on() {
        // Run 1 ends after 0.2 s; run 2 swings past its limit within
        // about 10 ms, in the middle of an RK4 stage over lanes.
        let scenarios = [
            scenario(BENCH, |_| {}),
            scenario(BENCH, |v| v["duration_s"] = 0.2.into()),
            scenario(BENCH, |v| {
                start_at(v, 3, 1.55);
                v["initial"]["q_dot"] = serde_json::json!([0.0, 0.0, 0.0, 2.0, 0.0]);
            }),
            scenario(BENCH, |v| start_at(v, 4, 0.01)),
        ];
        let (in_lanes, controls, last) = grouped_as_alone(scenarios, [3, 0, 0, 11], 400);
        assert!(in_lanes > 0 && in_lanes < 20, "{in_lanes} of 400 in lanes");
        assert!(
            controls > 0 && controls <= in_lanes + 1,
            "{controls} controls in lanes"
        );
        assert_eq!(
            last,
            [
                StepStatus::Continue,
                StepStatus::Finished,
                StepStatus::Faulted,
                StepStatus::Continue
            ]
        );
    }

    /// Twins of one model but another boom, or another Coulomb law: the
    /// lanes' pass evaluates one model, Coulomb law and drag law, so
    /// such a group steps one run at a time (before af2b4cd it ran with
    /// the first run's plant).
    #[test]
    fn runs_of_one_model_with_other_parameters_step_one_at_a_time() {
        let others: [fn(&mut serde_json::Value); 2] = [
            |v| v["model"]["params"] = serde_json::json!({ "boom_length_m": 22.0 }),
            |v| {
                v["model"]["friction"] = serde_json::json!({
                    "viscous": [0.0, 0.0, 10.0, 0.0, 0.0],
                    "coulomb": [0.0, 0.0, 0.0, 0.0, 0.0],
                    "coulomb_law": { "law": "sign" },
                })
            },
        ];
        for other in others {
            let scenarios = [
                scenario(BENCH, |_| {}),
                scenario(BENCH, other),
                scenario(BENCH, |_| {}),
                scenario(BENCH, |_| {}),
            ];
            let (in_lanes, controls, _) = grouped_as_alone(scenarios, [0; LANES], 50);
            assert_eq!((in_lanes, controls), (0, 0));
        }
        let alike = std::array::from_fn(|_| scenario(BENCH, |_| {}));
        assert_eq!(grouped_as_alone(alike, [0; LANES], 50).0, 50);
    }

    /// Twins of one crane, each with its own friction (identified crane by
    /// crane), one without a Coulomb term, under either Coulomb law: one
    /// pass over lanes, each lane with its own coefficients, every row the
    /// run's own. Until session 22 such runs stepped one at a time.
    #[test]
    fn runs_with_their_own_friction_step_in_lanes() {
        for law in [
            serde_json::json!({ "law": "sign" }),
            serde_json::json!({ "law": "tanh", "velocity_scale": 0.01 }),
        ] {
            let scenarios = std::array::from_fn(|k| {
                let law = law.clone();
                scenario(BENCH, move |v| {
                    let kf = k as f64;
                    let coulomb = if k == 2 { 0.0 } else { 200.0 + 100.0 * kf };
                    v["model"]["friction"] = serde_json::json!({
                        "viscous": [1.0e3 * kf, 0.0, 10.0 + 5.0 * kf, 0.5 * kf, 0.0],
                        "coulomb": [coulomb, 0.0, 50.0 * kf, 0.0, 0.0],
                        "coulomb_law": law,
                    });
                })
            });
            let (in_lanes, controls, _) = grouped_as_alone(scenarios, [0; LANES], 50);
            assert_eq!((in_lanes, controls), (50, 50), "{law}");
        }
    }

    /// Twins of one crane with four payloads (a fleet's cranes of one
    /// type carry different loads): one pass over lanes, each lane with
    /// its own masses, every row the run's own (`grouped_as_alone`
    /// compares them to the bit), the controllers' passes in lanes too.
    #[test]
    fn runs_of_one_crane_with_other_payloads_step_in_lanes() {
        let scenarios = std::array::from_fn(|k| {
            scenario(
                BENCH,
                |v| {
                    v["model"]["params"] =
                        serde_json::json!({ "payload_mass_kg": 10.0e3 - 1.5e3 * k as f64 })
                },
            )
        });
        let (in_lanes, controls, _) = grouped_as_alone(scenarios, [0; LANES], 50);
        assert_eq!((in_lanes, controls), (50, 50));
    }

    /// Twins of one crane, each in its own gusty wind (another mean speed,
    /// direction and seed: cranes on other vessels) and with a payload of
    /// its own area and drag, the last one not exposed: one pass over
    /// lanes, each lane's drag from its own wind and factor, every row the
    /// run's own. Until session 22 such runs stepped one at a time.
    #[test]
    fn runs_in_their_own_winds_step_in_lanes() {
        let scenarios = std::array::from_fn(|k| {
            scenario(BENCH, |v| {
                let area = if k == LANES - 1 {
                    0.0
                } else {
                    2.0 + 0.5 * k as f64
                };
                v["model"]["wind"] = serde_json::json!({
                    "payload_area_m2": area,
                    "drag_coefficient": 1.05 + 0.1 * k as f64,
                });
                v["wind"] = serde_json::json!({
                    "mean_speed_m_s": 8.0 + 2.0 * k as f64,
                    "direction_rad": 0.5 * k as f64,
                    "gust": { "kind": "npd" },
                    "components": 50,
                    "seed": k,
                });
            })
        });
        let (in_lanes, controls, _) = grouped_as_alone(scenarios, [0; LANES], 50);
        assert_eq!((in_lanes, controls), (50, 50));
    }

    /// Two of four twins pick up a heavier load mid-run: their plants
    /// change, and the group's plant stages stay in lanes, each with its
    /// own masses, every row the run's own. Their controllers' nominal
    /// models keep the old payload, so from the first pick-up the
    /// controllers sample alone.
    #[test]
    fn a_payload_picked_up_mid_run_keeps_the_group_in_lanes() {
        let scenarios = std::array::from_fn(|k| {
            scenario(BENCH, |v| {
                if k % 2 == 1 {
                    v["payload_changes"] =
                        serde_json::json!([{ "t_s": 0.02 + 0.005 * k as f64, "mass_kg": 12.0e3 }]);
                }
            })
        });
        let (in_lanes, controls, _) = grouped_as_alone(scenarios, [0; LANES], 50);
        assert_eq!(in_lanes, 50);
        assert!(
            (15..=30).contains(&controls),
            "{controls} controls in lanes"
        );
    }

    #[test]
    fn runs_of_different_models_step_one_at_a_time() {
        let scenarios = [
            scenario(BENCH, |_| {}),
            scenario("scenarios/6.3.1-smc2-gantry-3d.json", |_| {}),
            scenario(BENCH, |_| {}),
            scenario(BENCH, |_| {}),
        ];
        let (in_lanes, controls, _) = grouped_as_alone(scenarios, [0; LANES], 50);
        assert_eq!((in_lanes, controls), (0, 0));
    }

    #[test]
    fn every_model_steps_in_lanes_as_alone() {
        for path in [
            "scenarios/4.4.4-afsmc-lab-gantry-2d.json",
            "scenarios/4.5.4-observer-2smc-lab-gantry-3d.json",
            "scenarios/5.3.4-mr-smc-lqr-gantry-2d.json",
            "scenarios/6.3.1-smc2-gantry-3d-waves.json",
            "scenarios/5.4.3-mr-smc-lmi-boom-2d-moderate-sea.json",
            "scenarios/6.3.2-smc2-boom-3d-waves.json",
        ] {
            let scenarios =
                std::array::from_fn(|k| scenario(path, |v| start_at(v, 0, 0.01 * k as f64)));
            let (in_lanes, controls, _) = grouped_as_alone(scenarios, [0, 3, 5, 9], 300);
            assert!(in_lanes > 0, "{path}: no group step in lanes");
            // Of these laws only the 2-SMC on ground-frame sway (6.3.2)
            // asks for the pass a plant evaluates.
            let ground_sway = path.contains("6.3.2");
            assert_eq!(
                controls > 0,
                ground_sway,
                "{path}: {controls} controls in lanes"
            );
        }
    }
}
