//! The plant: a crane model with its friction and wind exposure, and the
//! equations of motion `M(q, t) q̈ + h(q, q̇, t) = τ` derived from the
//! model's kinematics.
//!
//! For point masses `m_k` at `p_k(q, t)` and rigid bodies with orientation
//! `R_r(q, t)` and body-frame inertia `I_r`:
//!
//! ```text
//! M = Σ m_k J_kᵀ J_k + Σ Ω_rᵀ I_r Ω_r
//! h = Σ m_k J_kᵀ (a0_k + g ẑ) + Σ Ω_rᵀ (I_r α0_r + ω_r × I_r ω_r)
//!     + friction(q̇) − J_pᵀ F_wind + d
//! ```
//!
//! with `J_k = ∂p_k/∂q`, `a0_k` the point's acceleration at `q̈ = 0` (it
//! carries Coriolis, centripetal and all vessel terms), `Ω_r` the
//! body-frame angular-velocity Jacobian `vee(Rᵀ ∂R/∂q_j)`, `ω_r` the body
//! angular velocity and `α0_r` its rate at `q̈ = 0`. This is d'Alembert's
//! principle in generalised coordinates, identical to Euler-Lagrange (3.1)
//! for `L = T − V`.
//!
//! One forward-mode pass gives everything exactly: the kinematics evaluated
//! on a [`PathJet`], which carries the gradient over `q` at the instant
//! (the Jacobians) and the first and second derivatives along the path
//! `(q + s q̇, t + s)`, whose second derivative is `a0` (and `d²R/ds²` for
//! the rotors). Each part follows the rules of the number type it stands
//! for (an `N`-wide `DualVec`, a `Dual2`) to the bit; sharing the real part
//! computes every sine and cosine of the angles once.

use nalgebra::{Const, Matrix3, SMatrix, SVector, Vector3, U1};
use num_dual::{Dual64, DualNum, DualVec};

use crate::error::{ParamError, StepError};
use crate::forces::{CoulombLaw, Friction, PerLane, WindDrag, WindLoad};
use crate::model::{Bodies, CoordinateKind, CraneModel, VesselCoupling, MAX_ROTORS};
use crate::path_jet::PathJet;
use crate::real::Real;
use crate::vessel::{pose_jets, rotation_zyx, Placement, VesselState};

pub mod lanes;

/// Everything outside the crane at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Environment<const N: usize> {
    pub vessel: VesselState,
    /// Horizontal wind velocity in the ground frame (x, y), m/s.
    pub wind_velocity_m_s: [f64; 2],
    /// External disturbance per coordinate, entering as `M q̈ + h + d = τ`
    /// (the sign of the thesis's (3.2)), N or N·m.
    pub disturbance: [f64; N],
}

impl<const N: usize> Environment<N> {
    /// Still vessel, no wind, no disturbance.
    pub fn calm() -> Self {
        Self {
            vessel: VesselState::STILL,
            wind_velocity_m_s: [0.0; 2],
            disturbance: [0.0; N],
        }
    }

    pub fn with_vessel(vessel: VesselState) -> Self {
        Self {
            vessel,
            ..Self::calm()
        }
    }
}

/// The environment over a generic scalar: vessel `[pose, rate,
/// acceleration]` (order of [`crate::vessel::Pose6::to_array`]),
/// disturbance, and the horizontal wind: one `f64` pair, or over lanes
/// one pair per lane ([`crate::forces::PerLane`]).
#[derive(Debug, Clone, Copy)]
pub struct External<S, const N: usize, Wind = f64> {
    pub vessel: [[S; 6]; 3],
    pub disturbance: SVector<S, N>,
    pub wind_velocity_m_s: [Wind; 2],
}

/// Mass matrix, inertial-and-gravity bias and energies, in a generic scalar.
#[derive(Debug, Clone, Copy)]
pub struct InertialTerms<S, const N: usize> {
    pub mass_matrix: SMatrix<S, N, N>,
    /// `h` without friction, wind and disturbance.
    pub bias: SVector<S, N>,
    /// World-frame Jacobian of the payload position, `∂p/∂q`.
    pub payload_jacobian: SMatrix<S, 3, N>,
    /// Ground-frame velocity of the payload, m/s (the relative wind).
    pub payload_velocity: [S; 3],
    /// Kinetic energy in the ground frame, J.
    pub kinetic: S,
    /// Gravitational potential energy (zero at z_W = 0), J.
    pub potential: S,
}

/// An `N`-wide dual number: value and gradient over `q`.
type Jet<S, const N: usize> = DualVec<S, f64, Const<N>>;

/// The ground-frame sway `δ` (rad), its rate `δ̇` (rad/s) and its
/// Jacobian `∂δ/∂q` (2 × N), exact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundSwayJets<const N: usize> {
    pub delta: [f64; 2],
    pub rate: [f64; 2],
    pub jacobian: SMatrix<f64, 2, N>,
}

/// The fused number of the plant's kinematics pass, over `S`.
type Fused<S, const N: usize> = PathJet<S, f64, Const<N>>;

impl<const N: usize> GroundSwayJets<N> {
    /// From the sway evaluated on the fused pass: value, Jacobian (its
    /// gradient) and rate (its first derivative along the motion), each
    /// number read by `f64_of` (the number itself over `f64`, one lane's
    /// value over lanes).
    fn from_path<S: Real>(d: &[Fused<S, N>; 2], f64_of: impl Fn(S) -> f64) -> Self {
        let mut jacobian = SMatrix::<f64, 2, N>::zeros();
        for (r, x) in d.iter().enumerate() {
            for k in 0..N {
                jacobian[(r, k)] = f64_of(x.grad[k]);
            }
        }
        GroundSwayJets {
            delta: [f64_of(d[0].re), f64_of(d[1].re)],
            rate: [f64_of(d[0].v1), f64_of(d[1].v1)],
            jacobian,
        }
    }

    /// From the sway evaluated on an `N`-wide jet over `q` (value and
    /// Jacobian) and on a first-order jet along the motion (rate).
    fn from_jets(over_q: &[Jet<f64, N>; 2], along: &[Dual64; 2]) -> Self {
        let mut jacobian = SMatrix::<f64, 2, N>::zeros();
        for (r, d) in over_q.iter().enumerate() {
            let e = d.eps.unwrap_generic(Const::<N>, U1);
            for k in 0..N {
                jacobian[(r, k)] = e[k];
            }
        }
        GroundSwayJets {
            delta: [over_q[0].re, over_q[1].re],
            rate: [along[0].eps, along[1].eps],
            jacobian,
        }
    }
}

/// How the input of an evaluation is given.
#[derive(Debug, Clone, Copy)]
pub enum Input<'a, const N: usize> {
    /// Actuator values `u`, mapped by `τ = E(q) u + e0(q)`.
    Actuators(&'a [f64]),
    /// Generalised forces `τ` directly, one per coordinate.
    GeneralizedForces(&'a SVector<f64, N>),
}

/// One full evaluation of the equations of motion at a state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation<const N: usize> {
    pub mass_matrix: SMatrix<f64, N, N>,
    /// Total bias `h` (inertial, gravity, vessel, friction, wind, disturbance).
    pub bias: SVector<f64, N>,
    /// Inertial, centrifugal, Coriolis, vessel and gravity part of `h`.
    pub bias_inertial: SVector<f64, N>,
    /// Friction part of `h` (opposes motion).
    pub bias_friction: SVector<f64, N>,
    /// Generalised force of the wind on the payload (enters `h` with a minus).
    pub wind_force: SVector<f64, N>,
    /// Generalised actuator force `τ = E(q) u + e0(q)`.
    pub tau: SVector<f64, N>,
    /// `q̈ = M⁻¹ (τ − h)`.
    pub acceleration: SVector<f64, N>,
    pub kinetic_energy_j: f64,
    pub potential_energy_j: f64,
    /// Ground-frame sway (δ1 tangential, δ2 radial), rad; see [`Plant::ground_sway`].
    pub ground_sway_rad: [f64; 2],
}

/// A crane model, its friction and its exposure to wind.
#[derive(Debug, Clone, PartialEq)]
pub struct Plant<M, const N: usize> {
    pub model: M,
    pub friction: Friction<N>,
    pub wind: WindDrag,
}

impl<M: CraneModel<N>, const N: usize> Plant<M, N> {
    /// A frictionless plant without wind exposure.
    pub fn new(model: M) -> Result<Self, ParamError> {
        Self::with_forces(model, Friction::none(), WindDrag::default())
    }

    pub fn with_forces(
        model: M,
        friction: Friction<N>,
        wind: WindDrag,
    ) -> Result<Self, ParamError> {
        model.validate().map_err(|e| e.within("params"))?;
        friction.validate()?;
        wind.validate()?;
        Ok(Self {
            model,
            friction,
            wind,
        })
    }

    pub fn inputs(&self) -> usize {
        M::ACTUATORS.len()
    }

    /// Checks that `q` is inside the model's physical domain and finite.
    pub fn check_state(
        &self,
        t: f64,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> Result<(), StepError> {
        if !q.iter().all(|v| v.is_finite()) {
            return Err(StepError::NonFinite { t, quantity: "q" });
        }
        if !qd.iter().all(|v| v.is_finite()) {
            return Err(StepError::NonFinite {
                t,
                quantity: "q_dot",
            });
        }
        for (i, c) in M::COORDINATES.iter().enumerate() {
            match c.kind {
                CoordinateKind::Free => {}
                CoordinateKind::RopeLength if q[i] <= 0.0 => {
                    return Err(StepError::LimitLeft {
                        t,
                        coordinate: c.name,
                        value: q[i],
                        limit: "rope length must stay positive",
                    })
                }
                CoordinateKind::SwingAngle if q[i].abs() >= std::f64::consts::FRAC_PI_2 => {
                    return Err(StepError::LimitLeft {
                        t,
                        coordinate: c.name,
                        value: q[i],
                        limit: "swing angle must stay below π/2",
                    })
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// The vessel motion this model feels (see [`VesselCoupling`]).
    pub fn effective_vessel(&self, t: f64, vessel: &VesselState) -> Result<VesselState, StepError> {
        if !vessel.is_finite() {
            return Err(StepError::NonFinite {
                t,
                quantity: "vessel state",
            });
        }
        match M::VESSEL {
            VesselCoupling::Full => Ok(*vessel),
            VesselCoupling::TransversePlane => Ok(vessel.transverse_plane()),
            VesselCoupling::FixedBase if vessel.is_still() => Ok(*vessel),
            VesselCoupling::FixedBase => Err(StepError::VesselOnFixedBase { t }),
        }
    }

    /// `M`, the inertial-gravity part of `h`, the payload Jacobian and the
    /// energies, over any scalar (f64 on the stepping path, dual numbers for
    /// exact linearisation). `vessel` holds pose, rate and acceleration as
    /// arrays in the order of [`crate::vessel::Pose6::to_array`].
    pub fn inertial_terms<S: Real>(
        &self,
        q: &SVector<S, N>,
        qd: &SVector<S, N>,
        vessel: &[[S; 6]; 3],
    ) -> InertialTerms<S, N> {
        self.evaluate_pass::<S, false>(q, qd, vessel).0
    }

    /// [`Self::inertial_terms`] and the ground-frame sway with its rate
    /// and Jacobian ([`Self::ground_sway_jacobian`]), from the same
    /// kinematics pass: the sway needs nothing the inertial terms did not
    /// already evaluate (the rope's ends and the radial axis are bodies of
    /// the pass), so a controller that needs both pays for one.
    pub fn inertial_terms_and_ground_sway(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        vessel: &[[f64; 6]; 3],
    ) -> (InertialTerms<f64, N>, GroundSwayJets<N>) {
        let (terms, sway) = self.evaluate_pass::<f64, true>(q, qd, vessel);
        (
            terms,
            GroundSwayJets::from_path(&sway.expect("asked for the sway"), |x| x),
        )
    }

    /// The forward-mode pass of the module doc at one state, and what is
    /// made of it: the inertial terms, and with `SWAY` the ground-frame sway
    /// on the same numbers. One function, so that the pass's bodies (a few
    /// kB of jets) stay where they were built.
    fn evaluate_pass<S: Real, const SWAY: bool>(
        &self,
        q: &SVector<S, N>,
        qd: &SVector<S, N>,
        vessel: &[[S; 6]; 3],
    ) -> (InertialTerms<S, N>, Option<[Fused<S, N>; 2]>) {
        self.evaluate_pass_with::<S, f64, SWAY>(q, qd, vessel, self.model.point_masses())
    }

    /// [`Self::evaluate_pass`] with the point masses given: one value for
    /// every lane (`f64`, the model's own), or one per lane (the plants of
    /// a group of twins that differ only in their payload,
    /// [`lanes::PlantLanes`]). A product by a mass is the same IEEE
    /// product either way, so lane `k` of the second is twin `k`'s own
    /// pass to the bit.
    fn evaluate_pass_with<S, Mass, const SWAY: bool>(
        &self,
        q: &SVector<S, N>,
        qd: &SVector<S, N>,
        vessel: &[[S; 6]; 3],
        masses: [Mass; crate::model::MAX_POINTS],
    ) -> (InertialTerms<S, N>, Option<[Fused<S, N>; 2]>)
    where
        S: Real + std::ops::Mul<Mass, Output = S>,
        Mass: Copy + std::ops::Mul<f64, Output = Mass>,
    {
        let zero = S::zero();
        let g = self.model.gravity();
        let inertias = self.model.rotor_inertias();

        // The vessel's placement along (t + s): second-order jets of time.
        let jets = pose_jets(&vessel[0], &vessel[1], &vessel[2]);
        // The vessel arrays are constants of S (no derivative parts), so an
        // angle whose value, rate and acceleration are zero vanishes.
        // In lanes, an angle is masked only if it is still in every lane.
        let still = |i: usize| (0..3).all(|k| S::all(vessel[k][i].test(|r| r == 0.0)));
        let placement = Placement::at_instant_masked(&jets, [still(3), still(4), still(5)]);
        let rot: Matrix3<S> = placement.r_wv_rot.map(|x| x.re);
        // The crane in the vessel frame, over q at the instant and along
        // (q + s q̇).
        let q_f: SVector<Fused<S, N>, N> =
            SVector::from_fn(|i, _| Fused::coordinate(i, q[i], qd[i]));
        let mut bodies = Bodies::<Fused<S, N>>::zeros();
        self.model.kinematics(&q_f, &mut bodies);
        let path3 = |v: &Vector3<Fused<S, N>>| v.map(|x| x.path());

        let mut mass_matrix = SMatrix::<S, N, N>::from_element(zero);
        let mut bias = SVector::<S, N>::from_element(zero);
        let mut payload_jacobian = SMatrix::<S, 3, N>::from_element(zero);
        let mut payload_velocity = [zero; 3];
        let mut kinetic = zero;
        let mut potential = zero;

        for (k, &m) in masses.iter().enumerate().take(M::POINTS) {
            // J_W = R_WV ∂p_V/∂q + ∂p_world/∂q.
            let jv = grad_rows::<S, N>(&bodies.points[k].in_vessel);
            let jw = grad_rows::<S, N>(&bodies.points[k].in_world);
            let jac: SMatrix<S, 3, N> = rot * jv + jw;
            let pb = placement.r_wv
                + placement.r_wv_rot * path3(&bodies.points[k].in_vessel)
                + path3(&bodies.points[k].in_world);
            let vel = Vector3::new(pb[0].v1, pb[1].v1, pb[2].v1);
            let acc_g = Vector3::new(pb[0].v2, pb[1].v2, pb[2].v2 + S::from(g));
            // M += m JᵀJ, h += m Jᵀ (a0 + g ẑ).
            for i in 0..N {
                let ji = Vector3::new(jac[(0, i)], jac[(1, i)], jac[(2, i)]);
                bias[i] += ji.dot(&acc_g) * m;
                for j in i..N {
                    let jj = Vector3::new(jac[(0, j)], jac[(1, j)], jac[(2, j)]);
                    mass_matrix[(i, j)] += ji.dot(&jj) * m;
                }
            }
            // `m * 0.5`: IEEE products commute, so this is `0.5 * m`.
            kinetic += vel.dot(&vel) * (m * 0.5);
            potential += pb[2].re * (m * g);
            if k == M::PAYLOAD {
                payload_jacobian = jac;
                payload_velocity = [vel[0], vel[1], vel[2]];
            }
        }

        // The vessel's body angular velocity and acceleration (frame V).
        let (omega_v, alpha_v) = if M::ROTORS > 0 {
            let rv = &placement.r_wv_rot;
            let v0: Matrix3<S> = rv.map(|x| x.re);
            let v1: Matrix3<S> = rv.map(|x| x.v1);
            let v2: Matrix3<S> = rv.map(|x| x.v2);
            (
                vee_of_transpose_product(&v0, &v1),
                vee_of_transpose_product(&v0, &v2),
            )
        } else {
            (Vector3::from_element(zero), Vector3::from_element(zero))
        };
        for (r, inertia) in inertias.iter().enumerate().take(M::ROTORS.min(MAX_ROTORS)) {
            // Ω_j = vee(R_Vᵀ ∂R_V/∂q_j): the vessel's rotation cancels.
            let rf = &bodies.rotors[r].in_vessel;
            let r_re: Matrix3<S> = rf.map(|x| x.re);
            let mut d: [Matrix3<S>; N] = [Matrix3::from_element(zero); N];
            for a in 0..3 {
                for b in 0..3 {
                    for (dj, g) in d.iter_mut().zip(rf[(a, b)].grad.iter()) {
                        dj[(a, b)] = *g;
                    }
                }
            }
            let mut omega_jac = SMatrix::<S, 3, N>::from_element(zero);
            for j in 0..N {
                let w = vee_of_transpose_product(&r_re, &d[j]);
                for c in 0..3 {
                    omega_jac[(c, j)] = w[c];
                }
            }
            // Body rates of R_W = R_WV R_V without forming the product:
            // ω = R_Vᵀ ω_V + vee(R_Vᵀ Ṙ_V),
            // α0 = R_Vᵀ α_V + Ṙ_Vᵀ ω_V + vee(skew(R_Vᵀ R̈_V)).
            let r0 = r_re;
            let r1: Matrix3<S> = rf.map(|x| x.v1);
            let r2: Matrix3<S> = rf.map(|x| x.v2);
            let omega = r0.tr_mul(&omega_v) + vee_of_transpose_product(&r0, &r1);
            let alpha0 =
                r0.tr_mul(&alpha_v) + r1.tr_mul(&omega_v) + vee_of_transpose_product(&r0, &r2);
            let i_omega = Vector3::new(
                omega[0] * inertia[0],
                omega[1] * inertia[1],
                omega[2] * inertia[2],
            );
            let i_alpha = Vector3::new(
                alpha0[0] * inertia[0],
                alpha0[1] * inertia[1],
                alpha0[2] * inertia[2],
            );
            let wrench = i_alpha + omega.cross(&i_omega);
            for i in 0..N {
                let oi = Vector3::new(omega_jac[(0, i)], omega_jac[(1, i)], omega_jac[(2, i)]);
                bias[i] += oi.dot(&wrench);
                for j in i..N {
                    let oj = Vector3::new(omega_jac[(0, j)], omega_jac[(1, j)], omega_jac[(2, j)]);
                    mass_matrix[(i, j)] += oi[0] * oj[0] * inertia[0]
                        + oi[1] * oj[1] * inertia[1]
                        + oi[2] * oj[2] * inertia[2];
                }
            }
            kinetic += omega.dot(&i_omega) * 0.5;
        }

        for i in 0..N {
            for j in 0..i {
                mass_matrix[(i, j)] = mass_matrix[(j, i)];
            }
        }
        let sway = SWAY.then(|| {
            let rot_f: Matrix3<Fused<S, N>> = placement.r_wv_rot.map(Fused::along);
            sway_from_bodies::<_, M, N>(&bodies, &rot_f)
        });
        (
            InertialTerms {
                mass_matrix,
                bias,
                payload_jacobian,
                payload_velocity,
                kinetic,
                potential,
            },
            sway,
        )
    }

    /// Friction part of `h` at `q̇`.
    pub fn friction_force<S: Real>(
        &self,
        qd: &SVector<S, N>,
        include_coulomb: bool,
    ) -> SVector<S, N> {
        self.friction_force_with(
            qd,
            include_coulomb,
            &self.friction.viscous,
            &self.friction.coulomb,
        )
    }

    /// [`Self::friction_force`] with these coefficients: this plant's
    /// (`f64`), or one set per lane ([`lanes::PlantLanes`]), with this
    /// plant's Coulomb law. A lane whose Coulomb level is zero adds no
    /// Coulomb term, as its own pass does.
    fn friction_force_with<S: Real, C: PerLane<S>>(
        &self,
        qd: &SVector<S, N>,
        include_coulomb: bool,
        viscous: &[C; N],
        coulomb: &[C; N],
    ) -> SVector<S, N> {
        SVector::from_fn(|i, _| {
            let v = qd[i];
            let f = viscous[i].times(v);
            if !include_coulomb {
                return f;
            }
            let p = coulomb[i];
            S::choose(
                p.nonzero(),
                || {
                    f + match self.friction.coulomb_law {
                        CoulombLaw::Sign => p.signed_by(&v),
                        CoulombLaw::Tanh { velocity_scale } => p.times((v / velocity_scale).tanh()),
                    }
                },
                || f,
            )
        })
    }

    /// Generalised force of the wind on the payload, `J_pᵀ F`, from the
    /// payload's Jacobian and velocity in `terms`.
    pub fn wind_force<S: Real, Wind: PerLane<S>>(
        &self,
        terms: &InertialTerms<S, N>,
        wind_velocity_m_s: [Wind; 2],
    ) -> SVector<S, N> {
        self.wind_force_with(terms, Wind::from(self.wind.factor()), wind_velocity_m_s)
    }

    /// [`Self::wind_force`] with the drag's factor given: this plant's, or
    /// one per lane ([`lanes::PlantLanes`]).
    fn wind_force_with<S: Real, Wind: PerLane<S>>(
        &self,
        terms: &InertialTerms<S, N>,
        factor: Wind,
        wind_velocity_m_s: [Wind; 2],
    ) -> SVector<S, N> {
        let f = self
            .wind
            .force_on_with(factor, wind_velocity_m_s, &terms.payload_velocity);
        let payload_jacobian = &terms.payload_jacobian;
        SVector::from_fn(|i, _| {
            let keep = match self.wind.load {
                WindLoad::PointForce => true,
                WindLoad::SwayOnly => {
                    M::COORDINATES[i].kind == CoordinateKind::SwingAngle
                        && !M::COORDINATES[i].actuated
                }
            };
            if keep {
                payload_jacobian[(0, i)] * f[0]
                    + payload_jacobian[(1, i)] * f[1]
                    + payload_jacobian[(2, i)] * f[2]
            } else {
                S::zero()
            }
        })
    }

    /// Generalised actuator force `τ = E(q) u + e0(q)`; `u` has one entry
    /// per actuator.
    pub fn generalized_input<S: DualNum<f64> + Copy>(
        &self,
        q: &SVector<S, N>,
        vessel_pose: &[S; 6],
        u: &[S],
    ) -> SVector<S, N> {
        let (e, e0) = self.model.input_map(q, vessel_pose);
        let mut tau = e0;
        for (k, uk) in u.iter().enumerate().take(M::ACTUATORS.len()) {
            for i in 0..N {
                tau[i] += e[(i, k)] * *uk;
            }
        }
        tau
    }

    /// `q̈` over a generic scalar: `M⁻¹ (τ(u) − h − d)`. `None` if `M` is
    /// not positive definite.
    pub fn acceleration_generic<S: Real, Wind: PerLane<S>>(
        &self,
        q: &SVector<S, N>,
        qd: &SVector<S, N>,
        u: &[S],
        ext: &External<S, N, Wind>,
        include_coulomb: bool,
    ) -> Option<SVector<S, N>> {
        let terms = self.inertial_terms(q, qd, &ext.vessel);
        self.acceleration_from_terms(&terms, q, qd, u, ext, include_coulomb)
    }

    /// The rest of [`Self::acceleration_generic`] once `M` and `h` are known.
    pub fn acceleration_from_terms<S: Real, Wind: PerLane<S>>(
        &self,
        terms: &InertialTerms<S, N>,
        q: &SVector<S, N>,
        qd: &SVector<S, N>,
        u: &[S],
        ext: &External<S, N, Wind>,
        include_coulomb: bool,
    ) -> Option<SVector<S, N>> {
        let friction = self.friction_force(qd, include_coulomb);
        let drag_factor = Wind::from(self.wind.factor());
        self.acceleration_given_forces(terms, q, u, ext, &friction, drag_factor)
    }

    /// [`Self::acceleration_from_terms`] once the friction and the drag's
    /// factor are known too (this plant's, or each lane's).
    fn acceleration_given_forces<S: Real, Wind: PerLane<S>>(
        &self,
        terms: &InertialTerms<S, N>,
        q: &SVector<S, N>,
        u: &[S],
        ext: &External<S, N, Wind>,
        friction: &SVector<S, N>,
        drag_factor: Wind,
    ) -> Option<SVector<S, N>> {
        let tau = self.generalized_input(q, &ext.vessel[0], u);
        let rhs = tau - terms.bias - friction
            + self.wind_force_with(terms, drag_factor, ext.wind_velocity_m_s)
            - ext.disturbance;
        solve_spd(&terms.mass_matrix, &rhs)
    }

    /// `q̈` at a state: the right-hand side of the integrators.
    pub fn acceleration(
        &self,
        t: f64,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        u: &[f64],
        env: &Environment<N>,
    ) -> Result<SVector<f64, N>, StepError> {
        self.acceleration_given(t, q, qd, u, env, None)
    }

    /// [`Self::acceleration`] with `M` and `h` already computed at this
    /// `(q, q̇)` and this vessel ([`Self::inertial_terms`] of a model with
    /// the same parameters: a controller's nominal model that is the plant
    /// shares them, saving one of the five evaluations of a step).
    pub fn acceleration_given(
        &self,
        t: f64,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        u: &[f64],
        env: &Environment<N>,
        terms: Option<&InertialTerms<f64, N>>,
    ) -> Result<SVector<f64, N>, StepError> {
        self.check_state(t, q, qd)?;
        if !u.iter().all(|v| v.is_finite()) {
            return Err(StepError::NonFinite {
                t,
                quantity: "input",
            });
        }
        let vessel = self.effective_vessel(t, &env.vessel)?;
        let vessel = vessel_arrays(&vessel);
        let ext = External {
            vessel,
            disturbance: SVector::from(env.disturbance),
            wind_velocity_m_s: env.wind_velocity_m_s,
        };
        let qdd = match terms {
            Some(terms) => self.acceleration_from_terms(terms, q, qd, u, &ext, true),
            None => self.acceleration_generic(q, qd, u, &ext, true),
        }
        .ok_or(StepError::SingularMassMatrix { t })?;
        if !qdd.iter().all(|v| v.is_finite()) {
            return Err(StepError::NonFinite {
                t,
                quantity: "acceleration",
            });
        }
        Ok(qdd)
    }

    /// Full evaluation for inspection (`cranetwin model eval`).
    pub fn evaluate(
        &self,
        t: f64,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        u: &[f64],
        env: &Environment<N>,
    ) -> Result<Evaluation<N>, StepError> {
        self.evaluate_input(t, q, qd, Input::Actuators(u), env)
    }

    /// Full evaluation with the input given either as actuator values or
    /// directly as generalised forces `τ`.
    pub fn evaluate_input(
        &self,
        t: f64,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        input: Input<'_, N>,
        env: &Environment<N>,
    ) -> Result<Evaluation<N>, StepError> {
        self.check_state(t, q, qd)?;
        let vessel_state = self.effective_vessel(t, &env.vessel)?;
        let vessel = vessel_arrays(&vessel_state);
        let terms = self.inertial_terms(q, qd, &vessel);
        let tau = match input {
            Input::Actuators(u) => {
                if !u.iter().all(|v| v.is_finite()) {
                    return Err(StepError::NonFinite { t, quantity: "u" });
                }
                self.generalized_input(q, &vessel[0], u)
            }
            Input::GeneralizedForces(tau) => {
                if !tau.iter().all(|v| v.is_finite()) {
                    return Err(StepError::NonFinite { t, quantity: "tau" });
                }
                *tau
            }
        };
        let friction = self.friction_force(qd, true);
        let wind = self.wind_force(&terms, env.wind_velocity_m_s);
        let d = SVector::from(env.disturbance);
        let bias = terms.bias + friction - wind + d;
        let acceleration = solve_spd(&terms.mass_matrix, &(tau - bias))
            .ok_or(StepError::SingularMassMatrix { t })?;
        Ok(Evaluation {
            mass_matrix: terms.mass_matrix,
            bias,
            bias_inertial: terms.bias,
            bias_friction: friction,
            wind_force: wind,
            tau,
            acceleration,
            kinetic_energy_j: terms.kinetic,
            potential_energy_j: terms.potential,
            ground_sway_rad: self.ground_sway(q, &vessel_state),
        })
    }

    /// Total mechanical energy `T + V` in the ground frame, J.
    pub fn energy(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>, vessel: &VesselState) -> f64 {
        let terms = self.inertial_terms(q, qd, &vessel_arrays(vessel));
        terms.kinetic + terms.potential
    }

    /// Where the crane stands in the ground frame, for drawing it: the
    /// vessel-frame origin (the crane base), the rope's upper end and the
    /// payload, m (x forward, y port, z up), with the vessel this model
    /// feels ([`Self::effective_vessel`]: the 2-D models only roll).
    pub fn schematic(&self, q: &SVector<f64, N>, vessel: &VesselState) -> [[f64; 3]; 3] {
        let v = match M::VESSEL {
            VesselCoupling::TransversePlane => vessel.transverse_plane(),
            _ => *vessel,
        };
        let mut b = Bodies::<f64>::zeros();
        self.model.kinematics(q, &mut b);
        let pose = v.pose;
        let rot = rotation_zyx(pose.roll, pose.pitch, pose.yaw);
        let origin = Vector3::new(pose.surge, pose.sway, pose.heave);
        let top = origin + rot * b.suspension.in_vessel + b.suspension.in_world;
        let payload = &b.points[M::PAYLOAD];
        let bottom = origin + rot * payload.in_vessel + payload.in_world;
        [origin.into(), top.into(), bottom.into()]
    }

    /// Payload sway in the ground frame, generalising (3.18): with `r̂` the
    /// ground projection of the crane's radial axis, `t̂ = ẑ × r̂` and `Δp`
    /// the rope vector from its upper end to the payload,
    /// `δ1 = atan2(Δp·t̂, −Δp·ẑ)` (tangential) and `δ2 = asin(Δp·r̂ / |Δp|)`
    /// (radial). The printed (3.18) divides by `Δp·ẑ`, which is negative for
    /// a hanging payload; we divide by `−Δp·ẑ` so that `δ1` has the sign of
    /// the displacement along `t̂`.
    pub fn ground_sway(&self, q: &SVector<f64, N>, vessel: &VesselState) -> [f64; 2] {
        self.sway_of(q, &vessel.pose.to_array())
    }

    /// Ground-frame sway `δ`, its rate `δ̇` and its Jacobian `∂δ/∂q`
    /// (2 × N), exactly, by forward-mode AD: one pass with `N` directions
    /// for `∂δ/∂q` and one along the motion (`q̇`, the pose rate) for `δ̇`,
    /// instead of `2N + 3` evaluations of [`Self::ground_sway`] for central
    /// differences. The values agree with [`Self::ground_sway`] (tested).
    pub fn ground_sway_jacobian(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        vessel: &VesselState,
    ) -> ([f64; 2], [f64; 2], SMatrix<f64, 2, N>) {
        let pose = vessel.pose.to_array();
        let q_a: SVector<Jet<f64, N>, N> =
            SVector::from_fn(|i, _| Jet::from_re(q[i]).derivative(i));
        let pose_a: [Jet<f64, N>; 6] = std::array::from_fn(|i| Jet::from_re(pose[i]));
        let d_a = self.sway_of(&q_a, &pose_a);
        let rate = vessel.rate.to_array();
        let q_b: SVector<Dual64, N> = SVector::from_fn(|i, _| Dual64::new(q[i], qd[i]));
        let pose_b: [Dual64; 6] = std::array::from_fn(|i| Dual64::new(pose[i], rate[i]));
        let d_b = self.sway_of(&q_b, &pose_b);
        let jets = GroundSwayJets::from_jets(&d_a, &d_b);
        (jets.delta, jets.rate, jets.jacobian)
    }

    /// [`Self::ground_sway`] over any scalar: `f64` for the sway itself,
    /// dual numbers for its derivatives. An `asin` argument at or past ±1
    /// (rounding, a payload level with the suspension) gives ±π/2.
    fn sway_of<S: Real>(&self, q: &SVector<S, N>, pose: &[S; 6]) -> [S; 2] {
        let mut b = Bodies::<S>::zeros();
        self.model.kinematics(q, &mut b);
        let rot = rotation_zyx(pose[3], pose[4], pose[5]);
        sway_from_bodies::<S, M, N>(&b, &rot)
    }
}

/// The ground-frame sway of [`Plant::ground_sway`] from a model's bodies
/// and the vessel's rotation, over any scalar.
fn sway_from_bodies<S: Real, M: CraneModel<N>, const N: usize>(
    b: &Bodies<S>,
    rot: &Matrix3<S>,
) -> [S; 2] {
    let top = rot * b.suspension.in_vessel + b.suspension.in_world;
    let payload = &b.points[M::PAYLOAD];
    let bottom = rot * payload.in_vessel + payload.in_world;
    let dp = bottom - top;
    let radial = rot * b.radial_in_vessel;
    let (zero, one) = (S::zero(), S::one());
    let rn = (radial[0] * radial[0] + radial[1] * radial[1]).sqrt();
    let vertical = rn.test(|r| r < 1e-12);
    let rx = S::choose(vertical, || one, || radial[0] / rn);
    let ry = S::choose(vertical, || zero, || radial[1] / rn);
    // t̂ = ẑ × r̂.
    let (tx, ty) = (-ry, rx);
    let len = (dp[0] * dp[0] + dp[1] * dp[1] + dp[2] * dp[2]).sqrt();
    let delta1 = (dp[0] * tx + dp[1] * ty).atan2(-dp[2]);
    let delta2 = S::choose(
        len.test(|r| r > 0.0),
        || {
            let x = (dp[0] * rx + dp[1] * ry) / len;
            S::choose(
                x.test(|r| r.abs() < 1.0),
                || x.asin(),
                || x.map_real(|r| r.signum() * std::f64::consts::FRAC_PI_2),
            )
        },
        || zero,
    );
    [delta1, delta2]
}

/// `[pose, rate, acceleration]` as arrays.
pub fn vessel_arrays(v: &VesselState) -> [[f64; 6]; 3] {
    [
        v.pose.to_array(),
        v.rate.to_array(),
        v.acceleration.to_array(),
    ]
}

/// The gradients of a vector of fused numbers as a `3 × N` matrix.
fn grad_rows<S: DualNum<f64> + Copy, const N: usize>(v: &Vector3<Fused<S, N>>) -> SMatrix<S, 3, N> {
    let mut out = SMatrix::<S, 3, N>::from_element(S::zero());
    for r in 0..3 {
        for j in 0..N {
            out[(r, j)] = v[r].grad[j];
        }
    }
    out
}

/// Axial vector of the skew-symmetric part of `Aᵀ B`, without forming the
/// whole product (only its off-diagonal differences are needed).
fn vee_of_transpose_product<S: DualNum<f64> + Copy>(a: &Matrix3<S>, b: &Matrix3<S>) -> Vector3<S> {
    let w =
        |i: usize, j: usize| a[(0, i)] * b[(0, j)] + a[(1, i)] * b[(1, j)] + a[(2, i)] * b[(2, j)];
    Vector3::new(
        (w(2, 1) - w(1, 2)) * 0.5,
        (w(0, 2) - w(2, 0)) * 0.5,
        (w(1, 0) - w(0, 1)) * 0.5,
    )
}

/// Solves `M x = b` for symmetric positive definite `M` by `LDLᵀ`, over any
/// scalar; `None` if a pivot is not positive.
pub fn solve_spd<S: Real, const N: usize>(
    m: &SMatrix<S, N, N>,
    b: &SVector<S, N>,
) -> Option<SVector<S, N>> {
    let mut l = SMatrix::<S, N, N>::from_element(S::zero());
    let mut d = SVector::<S, N>::from_element(S::zero());
    for j in 0..N {
        let mut dj = m[(j, j)];
        for k in 0..j {
            dj -= l[(j, k)] * l[(j, k)] * d[k];
        }
        // Not `> 0` is also NaN; in lanes, one lane's bad pivot fails all.
        if !S::all(dj.test(|r| r > 0.0)) {
            return None;
        }
        d[j] = dj;
        let inv = dj.recip();
        for i in (j + 1)..N {
            let mut s = m[(i, j)];
            for k in 0..j {
                s -= l[(i, k)] * l[(j, k)] * d[k];
            }
            l[(i, j)] = s * inv;
        }
    }
    let mut x = *b;
    for i in 0..N {
        for k in 0..i {
            let lk = l[(i, k)];
            let xk = x[k];
            x[i] -= lk * xk;
        }
    }
    for i in 0..N {
        x[i] /= d[i];
    }
    for i in (0..N).rev() {
        for k in (i + 1)..N {
            let lk = l[(k, i)];
            let xk = x[k];
            x[i] -= lk * xk;
        }
    }
    Some(x)
}

#[cfg(test)]
mod sway_jacobian_tests {
    use super::*;
    use crate::spec::{AnyPlant, ModelSpec};
    use crate::vessel::Pose6;

    fn check<M: CraneModel<N>, const N: usize>(p: &Plant<M, N>, q: SVector<f64, N>) {
        let qd = SVector::<f64, N>::from_fn(|i, _| 0.1 + 0.05 * i as f64);
        let v = VesselState {
            pose: Pose6 {
                heave: 0.3,
                roll: 0.05,
                pitch: -0.03,
                yaw: 0.02,
                ..Pose6::ZERO
            },
            rate: Pose6 {
                heave: 0.2,
                roll: -0.04,
                pitch: 0.01,
                yaw: 0.0,
                ..Pose6::ZERO
            },
            acceleration: Pose6::ZERO,
        };
        let (d, dd, j) = p.ground_sway_jacobian(&q, &qd, &v);
        let d0 = p.ground_sway(&q, &v);
        // The sway taken from the inertial terms' own passes: the same
        // inertial terms to the bit, the same sway to rounding.
        let arrays = vessel_arrays(&v);
        let (terms, jets) = p.inertial_terms_and_ground_sway(&q, &qd, &arrays);
        let alone = p.inertial_terms(&q, &qd, &arrays);
        assert_eq!(terms.mass_matrix, alone.mass_matrix, "{}", M::KIND);
        assert_eq!(terms.bias, alone.bias, "{}", M::KIND);
        for r in 0..2 {
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-13 * (1.0 + b.abs());
            assert!(close(jets.delta[r], d[r]), "{} δ{}", M::KIND, r + 1);
            assert!(close(jets.rate[r], dd[r]), "{} δ̇{}", M::KIND, r + 1);
            for k in 0..N {
                assert!(
                    close(jets.jacobian[(r, k)], j[(r, k)]),
                    "{} ∂δ{}/∂q{k}: {} vs {}",
                    M::KIND,
                    r + 1,
                    jets.jacobian[(r, k)],
                    j[(r, k)]
                );
            }
        }
        for r in 0..2 {
            assert!(
                (d[r] - d0[r]).abs() < 1e-14,
                "{} δ{}: {} vs {}",
                M::KIND,
                r + 1,
                d[r],
                d0[r]
            );
        }
        // Central differences of the f64 sway, step 1e-6: agreement to 1e-8.
        let h = 1e-6;
        for k in 0..N {
            let (mut qp, mut qn) = (q, q);
            qp[k] += h;
            qn[k] -= h;
            let (a, b) = (p.ground_sway(&qp, &v), p.ground_sway(&qn, &v));
            for r in 0..2 {
                let fd = (a[r] - b[r]) / (2.0 * h);
                assert!(
                    (j[(r, k)] - fd).abs() < 1e-8,
                    "{} ∂δ{}/∂q{k}: {} vs {fd}",
                    M::KIND,
                    r + 1,
                    j[(r, k)]
                );
            }
        }
        let moved = |s: f64| {
            let mut w = v;
            w.pose = Pose6::from_array(std::array::from_fn(|i| {
                v.pose.to_array()[i] + s * h * v.rate.to_array()[i]
            }));
            p.ground_sway(&(q + qd * (s * h)), &w)
        };
        let (a, b) = (moved(1.0), moved(-1.0));
        for r in 0..2 {
            let fd = (a[r] - b[r]) / (2.0 * h);
            assert!(
                (dd[r] - fd).abs() < 1e-8,
                "{} δ̇{}: {} vs {fd}",
                M::KIND,
                r + 1,
                dd[r]
            );
        }
    }

    #[test]
    fn exact_sway_jacobian_agrees_with_the_sway_and_its_differences() {
        for kind in ["gantry_2d", "gantry_3d", "boom_2d", "boom_3d"] {
            match ModelSpec::thesis(kind).unwrap().build().unwrap() {
                AnyPlant::Gantry2d(p) => check(&p, SVector::from([1.0, 7.0, 0.1])),
                AnyPlant::Gantry3d(p) => check(&p, SVector::from([1.0, 7.0, 0.1, -0.05])),
                AnyPlant::Boom2d(p) => check(&p, SVector::from([0.8, 10.0, 0.1])),
                AnyPlant::Boom3d(p) => check(&p, SVector::from([0.3, 0.6, 10.0, 0.1, -0.05])),
                _ => unreachable!(),
            }
        }
    }
}
