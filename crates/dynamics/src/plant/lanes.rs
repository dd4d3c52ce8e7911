//! The plant's pass for several twins of one model at once, over
//! [`Lanes`]: each lane holds exactly the bits of its twin's own `f64`
//! call, so that a caller stepping a group of runs in lanes changes no
//! number (the tests below hold every lane to its `f64` pass).
//!
//! The pass is generic over [`Real`](crate::real::Real) (module doc of
//! [`super`]); what is here moves values in and out of lanes, and says
//! when lanes may not be used: the pass skips the terms of a vessel angle
//! at rest only when it is at rest in every lane, while the `f64` pass of
//! a twin skips them when at rest for that twin.

use nalgebra::{SMatrix, SVector};

use super::{External, GroundSwayJets, InertialTerms, Plant};
use crate::lanes::Lanes;
use crate::model::{CraneModel, MAX_POINTS};

/// The vessel arrays of `W` twins ([`super::vessel_arrays`]) as one set
/// over lanes, or `None` if a vessel angle is at rest (value, rate and
/// acceleration zero) in some lanes and not in others: the lanes' pass
/// would then not be each twin's own.
pub fn vessel_lanes<const W: usize>(vessels: &[[[f64; 6]; 3]; W]) -> Option<[[Lanes<W>; 6]; 3]> {
    let still = |v: &[[f64; 6]; 3], i: usize| (0..3).all(|r| v[r][i] == 0.0);
    for i in 3..6 {
        if vessels.iter().any(|v| still(v, i) != still(&vessels[0], i)) {
            return None;
        }
    }
    Some(std::array::from_fn(|r| {
        std::array::from_fn(|i| Lanes(std::array::from_fn(|k| vessels[k][r][i])))
    }))
}

impl<const N: usize, const W: usize> InertialTerms<Lanes<W>, N> {
    /// `W` twins' terms as one set over lanes.
    pub fn gather(terms: [&InertialTerms<f64, N>; W]) -> Self {
        let lanes = |f: &dyn Fn(&InertialTerms<f64, N>) -> f64| -> Lanes<W> {
            Lanes(std::array::from_fn(|k| f(terms[k])))
        };
        InertialTerms {
            mass_matrix: SMatrix::from_fn(|i, j| lanes(&|t| t.mass_matrix[(i, j)])),
            bias: SVector::from_fn(|i, _| lanes(&|t| t.bias[i])),
            payload_jacobian: SMatrix::from_fn(|i, j| lanes(&|t| t.payload_jacobian[(i, j)])),
            payload_velocity: std::array::from_fn(|c| lanes(&|t| t.payload_velocity[c])),
            kinetic: lanes(&|t| t.kinetic),
            potential: lanes(&|t| t.potential),
        }
    }

    /// Lane `k`'s terms.
    pub fn lane(&self, k: usize) -> InertialTerms<f64, N> {
        InertialTerms {
            mass_matrix: self.mass_matrix.map(|x| x.0[k]),
            bias: self.bias.map(|x| x.0[k]),
            payload_jacobian: self.payload_jacobian.map(|x| x.0[k]),
            payload_velocity: self.payload_velocity.map(|x| x.0[k]),
            kinetic: self.kinetic.0[k],
            potential: self.potential.0[k],
        }
    }
}

/// [`PlantLanes::inertial_terms_and_ground_sway`]: the `W` twins' terms
/// over lanes, as the pass left them (for a caller that goes on in
/// lanes), and each twin's terms and sway.
#[derive(Debug, Clone, Copy)]
pub struct TermsAndSwayLanes<const N: usize, const W: usize> {
    pub in_lanes: InertialTerms<Lanes<W>, N>,
    pub per_twin: [(InertialTerms<f64, N>, GroundSwayJets<N>); W],
}

/// The plants of `W` twins as one plant over lanes: one model, Coulomb
/// law and drag law, and lane by lane the point masses, the friction
/// coefficients and the drag's factor `½ ρ c_d S_p`. A fleet's cranes of
/// one type carry different payloads (of their own mass and area), a
/// transfer may pick one up or set it down, and each crane's friction is
/// identified on its own: plants that differ in these alone still share a
/// pass, each lane with its own ([`Plant::lanes`]). The wind itself is the
/// environment's, and may be each lane's own
/// ([`Self::acceleration_generic`]).
#[derive(Debug, Clone)]
pub struct PlantLanes<M, const N: usize, const W: usize> {
    plant: Plant<M, N>,
    masses: [Lanes<W>; MAX_POINTS],
    viscous: [Lanes<W>; N],
    coulomb: [Lanes<W>; N],
    drag_factor: Lanes<W>,
}

impl<M: CraneModel<N>, const N: usize> Plant<M, N> {
    /// `W` plants as one over lanes, or `None` unless they are one plant
    /// but for the payload mass, the friction coefficients and the drag's
    /// factor (the pass evaluates one model, Coulomb law and drag law;
    /// [`PlantLanes`]).
    pub fn lanes<const W: usize>(plants: [&Plant<M, N>; W]) -> Option<PlantLanes<M, N, W>> {
        let first = plants[0];
        if !plants[1..].iter().all(|p| first.shares_lanes_with(p)) {
            return None;
        }
        let per_twin = plants.map(|p| p.model.point_masses());
        let lanes_of = |f: fn(&Plant<M, N>) -> &[f64; N]| {
            std::array::from_fn(|i| Lanes(std::array::from_fn(|k| f(plants[k])[i])))
        };
        Some(PlantLanes {
            plant: first.clone(),
            masses: std::array::from_fn(|i| Lanes(std::array::from_fn(|k| per_twin[k][i]))),
            viscous: lanes_of(|p| &p.friction.viscous),
            coulomb: lanes_of(|p| &p.friction.coulomb),
            drag_factor: Lanes(std::array::from_fn(|k| plants[k].wind.factor())),
        })
    }

    /// Whether `other` is this plant, or this plant with another payload
    /// mass, other friction coefficients or another air density, drag
    /// coefficient or payload area (the Coulomb law and the drag law the
    /// same): whether the two may share a pass over lanes
    /// ([`Plant::lanes`]).
    pub fn shares_lanes_with(&self, other: &Self) -> bool {
        if other == self {
            return true;
        }
        let mut other = other.clone();
        other.friction.viscous = self.friction.viscous;
        other.friction.coulomb = self.friction.coulomb;
        other.wind.air_density_kg_m3 = self.wind.air_density_kg_m3;
        other.wind.drag_coefficient = self.wind.drag_coefficient;
        other.wind.payload_area_m2 = self.wind.payload_area_m2;
        other
            .model
            .set_payload_mass(self.model.payload_mass())
            .is_ok()
            && other == *self
    }
}

impl<M: CraneModel<N>, const N: usize, const W: usize> PlantLanes<M, N, W> {
    /// The first twin's plant: the model, Coulomb law and drag law of all
    /// `W`.
    pub fn plant(&self) -> &Plant<M, N> {
        &self.plant
    }

    /// [`Plant::inertial_terms`] of the `W` twins, lane `k` twin `k`'s.
    pub fn inertial_terms(
        &self,
        q: &SVector<Lanes<W>, N>,
        qd: &SVector<Lanes<W>, N>,
        vessel: &[[Lanes<W>; 6]; 3],
    ) -> InertialTerms<Lanes<W>, N> {
        self.plant
            .evaluate_pass_with::<Lanes<W>, Lanes<W>, false>(q, qd, vessel, self.masses)
            .0
    }

    /// [`Plant::inertial_terms_and_ground_sway`] of `W` twins from one
    /// pass over lanes: lane `k` of `q`, `q̇` and `vessel` is twin `k`'s
    /// state, and entry `k` of `per_twin` its terms and sway, the bits of
    /// its own call. `vessel` comes from [`vessel_lanes`], which refuses
    /// lanes the pass would not treat alike.
    pub fn inertial_terms_and_ground_sway(
        &self,
        q: &SVector<Lanes<W>, N>,
        qd: &SVector<Lanes<W>, N>,
        vessel: &[[Lanes<W>; 6]; 3],
    ) -> TermsAndSwayLanes<N, W> {
        let (terms, sway) =
            self.plant
                .evaluate_pass_with::<Lanes<W>, Lanes<W>, true>(q, qd, vessel, self.masses);
        let sway = sway.expect("asked for the sway");
        TermsAndSwayLanes {
            in_lanes: terms,
            per_twin: std::array::from_fn(|k| {
                (
                    terms.lane(k),
                    GroundSwayJets::from_path(&sway, |x: Lanes<W>| x.0[k]),
                )
            }),
        }
    }

    /// [`Plant::acceleration_generic`] of the `W` twins, each in its own
    /// wind.
    pub fn acceleration_generic(
        &self,
        q: &SVector<Lanes<W>, N>,
        qd: &SVector<Lanes<W>, N>,
        u: &[Lanes<W>],
        ext: &External<Lanes<W>, N, Lanes<W>>,
        include_coulomb: bool,
    ) -> Option<SVector<Lanes<W>, N>> {
        let terms = self.inertial_terms(q, qd, &ext.vessel);
        self.acceleration_from_terms(&terms, q, qd, u, ext, include_coulomb)
    }

    /// [`Plant::acceleration_from_terms`] of the `W` twins, each lane
    /// with its own friction and drag factor, in its own wind. Past `M`
    /// and `h` no mass enters.
    pub fn acceleration_from_terms(
        &self,
        terms: &InertialTerms<Lanes<W>, N>,
        q: &SVector<Lanes<W>, N>,
        qd: &SVector<Lanes<W>, N>,
        u: &[Lanes<W>],
        ext: &External<Lanes<W>, N, Lanes<W>>,
        include_coulomb: bool,
    ) -> Option<SVector<Lanes<W>, N>> {
        let friction =
            self.plant
                .friction_force_with(qd, include_coulomb, &self.viscous, &self.coulomb);
        self.plant
            .acceleration_given_forces(terms, q, u, ext, &friction, self.drag_factor)
    }
}

/// The pass over [`Lanes`](crate::lanes::Lanes) against the pass over
/// `f64`, lane by lane, to the bit: every model, both Coulomb laws with
/// each lane's own friction, both drag laws with each lane in its own
/// wind, a moving and a still vessel, lanes on different sides of the
/// pass's branches (a coordinate at rest, moving forwards and backwards;
/// the air still relative to the payload in one lane only).
#[cfg(test)]
mod tests {
    use super::super::*;
    use super::*;
    use crate::exercise::Exercise;
    use crate::forces::AirVelocity;
    use crate::lanes::Lanes;
    use crate::model::*;

    const W: usize = 4;

    fn gather<const N: usize, const X: usize>(
        per_lane: &[SVector<f64, N>; X],
    ) -> SVector<Lanes<X>, N> {
        crate::lanes::gather(per_lane.each_ref())
    }

    fn same_bits<const X: usize>(what: &str, lanes: Lanes<X>, k: usize, want: f64) {
        assert_eq!(
            lanes.0[k].to_bits(),
            want.to_bits(),
            "{what}, lane {k}: {} against {want}",
            lanes.0[k]
        );
    }

    /// Every lane of a `WIDTH`-lane pass against its own `f64` pass. Four
    /// lanes take AVX's packed instructions and two SSE2's; three take the
    /// lane-by-lane loop, which is what every width runs on a build
    /// without those (another architecture, an x86-64 build below AVX).
    fn check<M: Exercise<N>, const N: usize, const WIDTH: usize>(model: M) {
        let moving = [
            [0.0, 0.0, 0.3, 0.02, -0.015, 0.01],
            [0.0, 0.0, 0.2, -0.01, 0.02, 0.004],
            [0.0, 0.0, -0.4, 0.03, 0.01, -0.002],
        ];
        let offshore = M::VESSEL != VesselCoupling::FixedBase;
        let vessels: &[[[f64; 6]; 3]] = if offshore {
            &[moving, [[0.0; 6]; 3]]
        } else {
            &[[[0.0; 6]; 3]]
        };
        let base = model.exercise_initial();
        let m = M::ACTUATORS.len();
        // Lane 0 at rest, lane 1 moving forwards, lane 2 backwards, lane 3
        // mixed; positions apart by a few hundredths.
        let q: [SVector<f64, N>; WIDTH] = std::array::from_fn(|k| {
            base.q + SVector::from_fn(|i, _| 0.01 * (k as f64) * (1.0 + i as f64).sin())
        });
        let qd: [SVector<f64, N>; WIDTH] = std::array::from_fn(|k| {
            SVector::from_fn(|i, _| match k {
                0 => 0.0,
                1 => 0.05 + 0.01 * i as f64,
                2 => -0.04 - 0.02 * i as f64,
                _ => 0.03 * if i % 2 == 0 { 1.0 } else { -1.0 },
            })
        });
        let u: [Vec<f64>; WIDTH] = std::array::from_fn(|k| {
            (0..m)
                .map(|j| 10.0 * (k + 1) as f64 - 3.0 * j as f64)
                .collect()
        });
        let d: [SVector<f64, N>; WIDTH] =
            std::array::from_fn(|k| SVector::from_fn(|i, _| 0.1 * (k as f64 - i as f64)));
        let laws = [
            CoulombLaw::Sign,
            CoulombLaw::Tanh {
                velocity_scale: 0.02,
            },
        ];
        let airs = [AirVelocity::RelativeToPayload, AirVelocity::Absolute];
        for (law, air) in laws.into_iter().flat_map(|l| airs.map(|a| (l, a))) {
            let friction = Friction {
                viscous: [0.3; N],
                coulomb: [0.7; N],
                coulomb_law: law,
            };
            let wind = WindDrag {
                payload_area_m2: 2.0,
                air_velocity: air,
                ..WindDrag::default()
            };
            let plant = Plant::with_forces(model.clone(), friction, wind).unwrap();
            // Each lane its own payload, friction and wind exposure (lane 0
            // without a Coulomb term, beside lanes with one): the group's
            // pass takes the masses and the coefficients lane by lane.
            let plants: [Plant<M, N>; WIDTH] = std::array::from_fn(|k| {
                let mut p = plant.clone();
                let kg = plant.model.payload_mass() * (1.0 + 0.25 * k as f64);
                p.model.set_payload_mass(kg).unwrap();
                for i in 0..N {
                    p.friction.viscous[i] = 0.3 * (1.0 + 0.2 * k as f64) + 0.05 * i as f64;
                    p.friction.coulomb[i] = 0.7 * k as f64 * (1.0 + 0.1 * i as f64);
                }
                // Payloads of their own area and drag, the last one not
                // exposed (beside lanes that are).
                p.wind.payload_area_m2 = if k == WIDTH - 1 {
                    0.0
                } else {
                    2.0 + 0.5 * k as f64
                };
                p.wind.drag_coefficient = 1.05 + 0.1 * k as f64;
                p
            });
            let group = Plant::lanes(plants.each_ref())
                .expect("plants apart in payload, friction and exposure only");
            for vessel in vessels {
                // Each lane in its own wind. On a still vessel, lane 0's
                // payload is at rest in still air: the drag's zero-speed
                // branch, beside lanes in moving air.
                let still = vessel.iter().flatten().all(|x| *x == 0.0);
                let winds: [[f64; 2]; WIDTH] = std::array::from_fn(|k| {
                    if still && k == 0 {
                        [0.0, 0.0]
                    } else {
                        [4.0 - 1.5 * k as f64, -1.5 + 0.7 * k as f64]
                    }
                });
                let ext = |k: usize| External::<f64, N> {
                    vessel: *vessel,
                    disturbance: d[k],
                    wind_velocity_m_s: winds[k],
                };
                let ext_l = External::<Lanes<WIDTH>, N, Lanes<WIDTH>> {
                    vessel: vessel.map(|row| row.map(Lanes::splat)),
                    disturbance: gather(&d),
                    wind_velocity_m_s: std::array::from_fn(|c| {
                        Lanes(std::array::from_fn(|k| winds[k][c]))
                    }),
                };
                let (ql, qdl) = (gather(&q), gather(&qd));
                let ul: Vec<Lanes<WIDTH>> = (0..m)
                    .map(|j| Lanes(std::array::from_fn(|k| u[k][j])))
                    .collect();
                let name = format!("{} {law:?} {air:?} still={still}", M::KIND);

                let a = group
                    .acceleration_generic(&ql, &qdl, &ul, &ext_l, true)
                    .unwrap();
                let (terms, sway) = plant.evaluate_pass_with::<Lanes<WIDTH>, Lanes<WIDTH>, true>(
                    &ql,
                    &qdl,
                    &ext_l.vessel,
                    group.masses,
                );
                let sway = sway.unwrap();
                for k in 0..WIDTH {
                    let want = plants[k]
                        .acceleration_generic(&q[k], &qd[k], &u[k], &ext(k), true)
                        .unwrap();
                    let (t, s) = plants[k].evaluate_pass::<f64, true>(&q[k], &qd[k], vessel);
                    let s = s.unwrap();
                    for i in 0..N {
                        same_bits(&format!("{name} q̈[{i}]"), a[i], k, want[i]);
                        same_bits(&format!("{name} h[{i}]"), terms.bias[i], k, t.bias[i]);
                        for j in 0..N {
                            same_bits(
                                &format!("{name} M[{i},{j}]"),
                                terms.mass_matrix[(i, j)],
                                k,
                                t.mass_matrix[(i, j)],
                            );
                        }
                    }
                    for c in 0..3 {
                        same_bits(
                            &format!("{name} ṗ[{c}]"),
                            terms.payload_velocity[c],
                            k,
                            t.payload_velocity[c],
                        );
                    }
                    same_bits(&format!("{name} T"), terms.kinetic, k, t.kinetic);
                    same_bits(&format!("{name} V"), terms.potential, k, t.potential);
                    for r in 0..2 {
                        let (l, f) = (&sway[r], &s[r]);
                        same_bits(&format!("{name} δ{r}"), l.re, k, f.re);
                        same_bits(&format!("{name} δ̇{r}"), l.v1, k, f.v1);
                        same_bits(&format!("{name} δ̈{r}"), l.v2, k, f.v2);
                        for i in 0..N {
                            same_bits(&format!("{name} ∂δ{r}/∂q{i}"), l.grad[i], k, f.grad[i]);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn every_lane_is_its_own_f64_pass_to_the_bit() {
        check::<_, 2, W>(LabGantry2dParams::default());
        check::<_, 4, W>(LabGantry3dParams::default());
        check::<_, 3, W>(GantryCrane2dParams::default());
        check::<_, 4, W>(GantryCrane3dParams::default());
        check::<_, 3, W>(BoomCrane2dParams::default());
        check::<_, 5, W>(BoomCrane3dParams::default());
    }

    /// The widths whose arithmetic is not AVX's: SSE2's two lanes, and the
    /// loop over lanes of any other width, which is what every width runs
    /// on a build without those instructions.
    #[test]
    fn lanes_of_other_widths_are_each_their_own_f64_pass_to_the_bit() {
        check::<_, 5, 2>(BoomCrane3dParams::default());
        check::<_, 5, 3>(BoomCrane3dParams::default());
        check::<_, 4, 3>(GantryCrane3dParams::default());
        check::<_, 2, 3>(LabGantry2dParams::default());
    }

    #[test]
    fn a_nan_in_one_lane_stays_in_it_and_fails_the_solve() {
        let plant = Plant::new(BoomCrane3dParams::default()).unwrap();
        let base = plant.model.exercise_initial();
        let mut q = [base.q; W];
        q[2][3] = f64::NAN;
        let qd = [base.qd; W];
        let vessel = [[0.0, 0.0, 0.3, 0.02, -0.015, 0.0], [0.0; 6], [0.0; 6]];
        let vl = vessel.map(|row| row.map(Lanes::<W>::splat));
        let terms = plant.inertial_terms(&gather(&q), &gather(&qd), &vl);
        let want = plant.inertial_terms(&base.q, &base.qd, &vessel);
        for k in [0, 1, 3] {
            for i in 0..5 {
                same_bits("h", terms.bias[i], k, want.bias[i]);
            }
        }
        assert!(terms.bias.iter().any(|h| h.0[2].is_nan()));
        let ext = External::<Lanes<W>, 5> {
            vessel: vl,
            disturbance: SVector::from_element(Lanes::splat(0.0)),
            wind_velocity_m_s: [0.0; 2],
        };
        let u = [Lanes::splat(0.0); 3];
        assert!(plant
            .acceleration_generic(&gather(&q), &gather(&qd), &u, &ext, false)
            .is_none());
    }

    /// The public lane call, four twins with four payloads on four
    /// different vessels: each entry is its twin's own
    /// `inertial_terms_and_ground_sway`.
    #[test]
    fn the_terms_and_sway_of_four_twins_on_four_vessels_are_each_their_own() {
        let plants: [Plant<BoomCrane3dParams, 5>; W] = std::array::from_fn(|k| {
            Plant::new(BoomCrane3dParams {
                payload_mass_kg: 10.0e3 - 1.5e3 * k as f64,
                ..Default::default()
            })
            .unwrap()
        });
        let base = plants[0].model.exercise_initial();
        let q: [SVector<f64, 5>; W] =
            std::array::from_fn(|k| base.q + SVector::from_element(0.01 * k as f64));
        let qd: [SVector<f64, 5>; W] =
            std::array::from_fn(|k| base.qd + SVector::from_element(0.02 - 0.01 * k as f64));
        let vessels: [[[f64; 6]; 3]; W] = std::array::from_fn(|k| {
            let k = k as f64;
            [
                [0.0, 0.0, 0.3 * k, 0.02 - 0.01 * k, -0.015, 0.01 * k],
                [0.0, 0.0, 0.2, -0.01 * k, 0.02, 0.004],
                [0.0, 0.0, -0.4, 0.03, 0.01 * k, -0.002],
            ]
        });
        let vl = vessel_lanes(&vessels).expect("every angle moves in every lane");
        let got = Plant::lanes(plants.each_ref())
            .expect("plants apart in payload only")
            .inertial_terms_and_ground_sway(&gather(&q), &gather(&qd), &vl)
            .per_twin;
        for k in 0..W {
            let (t, s) = plants[k].inertial_terms_and_ground_sway(&q[k], &qd[k], &vessels[k]);
            let (gt, gs) = &got[k];
            let bits = |a: &[f64], b: &[f64]| {
                a.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
                    == b.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
            };
            assert!(
                bits(gt.mass_matrix.as_slice(), t.mass_matrix.as_slice()),
                "M, lane {k}"
            );
            assert!(bits(gt.bias.as_slice(), t.bias.as_slice()), "h, lane {k}");
            assert!(bits(
                gt.payload_jacobian.as_slice(),
                t.payload_jacobian.as_slice()
            ));
            assert!(bits(&gt.payload_velocity, &t.payload_velocity));
            assert!(bits(&[gt.kinetic, gt.potential], &[t.kinetic, t.potential]));
            assert!(bits(&gs.delta, &s.delta), "δ, lane {k}");
            assert!(bits(&gs.rate, &s.rate), "δ̇, lane {k}");
            assert!(
                bits(gs.jacobian.as_slice(), s.jacobian.as_slice()),
                "∂δ/∂q, lane {k}"
            );
        }
        // Gathered back, the terms are the lanes' own.
        let again = InertialTerms::gather(got.each_ref().map(|(t, _)| t));
        for (k, (terms, _)) in got.iter().enumerate() {
            assert_eq!(again.lane(k).mass_matrix, terms.mass_matrix);
            assert_eq!(again.lane(k).bias, terms.bias);
        }
    }

    /// One pass evaluates one model, Coulomb law and drag law: plants that
    /// differ in anything but the payload mass, the friction coefficients
    /// and the drag's factor do not share lanes.
    #[test]
    fn plants_apart_in_more_than_payload_friction_and_exposure_do_not_share_lanes() {
        let boom = |f: fn(&mut BoomCrane3dParams)| {
            let mut p = BoomCrane3dParams::default();
            f(&mut p);
            Plant::new(p).unwrap()
        };
        let base = boom(|_| {});
        let payload = boom(|p| p.payload_mass_kg = 4.0e3);
        let mut rubbing = payload.clone();
        rubbing.friction.viscous[0] = 0.5;
        rubbing.friction.coulomb[2] = 40.0;
        assert!(Plant::lanes([&base, &base, &base, &base]).is_some());
        assert!(Plant::lanes([&base, &payload, &base, &payload]).is_some());
        assert!(Plant::lanes([&base, &payload, &rubbing, &base]).is_some());
        let longer = boom(|p| p.boom_length_m = 22.0);
        let both = boom(|p| {
            p.payload_mass_kg = 4.0e3;
            p.tower_height_m = 11.0;
        });
        let mut exposed = rubbing.clone();
        exposed.wind.payload_area_m2 = 3.0;
        exposed.wind.drag_coefficient = 1.2;
        assert!(Plant::lanes([&base, &exposed, &payload, &rubbing]).is_some());
        let mut other_law = rubbing.clone();
        other_law.friction.coulomb_law = CoulombLaw::Sign;
        let mut sway_only = exposed.clone();
        sway_only.wind.load = WindLoad::SwayOnly;
        let mut absolute = exposed.clone();
        absolute.wind.air_velocity = AirVelocity::Absolute;
        for other in [&longer, &both, &other_law, &sway_only, &absolute] {
            assert!(Plant::lanes([&base, &base, other, &base]).is_none());
            assert!(Plant::lanes([other, &base, &base, &base]).is_none());
        }
    }

    #[test]
    fn lanes_with_an_angle_still_in_some_and_moving_in_others_are_refused() {
        let moving = [[0.0, 0.0, 0.3, 0.02, -0.015, 0.01], [0.0; 6], [0.0; 6]];
        let mut no_yaw = moving;
        no_yaw[0][5] = 0.0;
        assert!(vessel_lanes(&[moving; W]).is_some());
        assert!(vessel_lanes(&[no_yaw; W]).is_some());
        assert!(vessel_lanes(&[moving, moving, no_yaw, moving]).is_none());
        // Heave (not an angle) may differ: the pass masks only angles.
        let mut calm_heave = moving;
        calm_heave[0][2] = 0.0;
        assert!(vessel_lanes(&[moving, calm_heave, moving, moving]).is_some());
    }

    /// The ground sway's three degenerate cases, each in one lane beside a
    /// lane that is not degenerate: a radial axis with no horizontal part
    /// (lane 1), a payload at its suspension point (lane 2), a rope level
    /// with the suspension along the radial axis, where `asin` meets ±1
    /// (lane 3). Over lanes, `Real::choose` evaluates both sides of each
    /// branch and blends them; every part of every lane (value, gradient,
    /// path derivatives) must be what the `f64` pass takes on its branch.
    /// The pass's own states never reach these cases.
    #[test]
    fn the_sways_degenerate_cases_are_each_lanes_own_to_the_bit() {
        type J<S> = PathJet<S, f64, nalgebra::Const<5>>;
        /// The suspension, the payload and the radial axis in the vessel
        /// frame.
        type Case = ([f64; 3], [f64; 3], [f64; 3]);
        let cases: [Case; W] = [
            ([0.0, 0.0, 10.0], [0.5, -0.3, 0.0], [1.0, 0.2, 0.0]),
            ([0.0, 0.0, 10.0], [0.4, 0.6, 1.0], [0.0, 0.0, 1.0]),
            ([1.0, 2.0, 10.0], [1.0, 2.0, 10.0], [1.0, 0.0, 0.0]),
            ([0.0, 0.0, 10.0], [2.0, 0.0, 10.0], [1.0, 0.0, 0.0]),
        ];
        let rates = [0.3, -0.2, 0.1];
        fn bodies<S: Real>(
            top: [S; 3],
            bottom: [S; 3],
            radial: [S; 3],
            rate: impl Fn(usize) -> S,
        ) -> Bodies<J<S>> {
            let mut b = Bodies::<J<S>>::zeros();
            for c in 0..3 {
                b.suspension.in_vessel[c] = J::from_re(top[c]);
                b.points[BoomCrane3dParams::PAYLOAD].in_vessel[c] =
                    J::coordinate(c, bottom[c], rate(c));
                b.radial_in_vessel[c] = J::from_re(radial[c]);
            }
            b
        }
        let rot = |one: J<Lanes<W>>| {
            nalgebra::Matrix3::from_fn(|i, j| if i == j { one } else { one - one })
        };
        let gather3 = |f: fn(&Case) -> [f64; 3]| -> [Lanes<W>; 3] {
            std::array::from_fn(|c| Lanes(std::array::from_fn(|k| f(&cases[k])[c])))
        };
        let lanes = bodies(gather3(|c| c.0), gather3(|c| c.1), gather3(|c| c.2), |c| {
            Lanes::splat(rates[c])
        });
        let got = sway_from_bodies::<_, BoomCrane3dParams, 5>(
            &lanes,
            &rot(J::from_re(Lanes::splat(1.0))),
        );
        let same = |what: &str, a: f64, b: f64| {
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "{what}: {a} against {b}"
            );
        };
        for (k, (top, bottom, radial)) in cases.iter().enumerate() {
            let one = bodies(*top, *bottom, *radial, |c| rates[c]);
            let rot_f = nalgebra::Matrix3::<J<f64>>::from_fn(|i, j| {
                J::from_re(if i == j { 1.0 } else { 0.0 })
            });
            let want = sway_from_bodies::<_, BoomCrane3dParams, 5>(&one, &rot_f);
            for r in 0..2 {
                let (l, f) = (&got[r], &want[r]);
                same(&format!("δ{r}, lane {k}"), l.re.0[k], f.re);
                same(&format!("δ̇{r}, lane {k}"), l.v1.0[k], f.v1);
                same(&format!("δ̈{r}, lane {k}"), l.v2.0[k], f.v2);
                for i in 0..5 {
                    same(&format!("∂δ{r}/∂q{i}, lane {k}"), l.grad[i].0[k], f.grad[i]);
                }
            }
            // Each lane took the branch it is there for.
            match k {
                2 => assert_eq!(want[1].re, 0.0, "no rope: no radial sway"),
                3 => assert_eq!(want[1].re, std::f64::consts::FRAC_PI_2, "level rope"),
                _ => assert!(want[1].re.abs() < 1.0, "lane {k}: {}", want[1].re),
            }
        }
    }
}
