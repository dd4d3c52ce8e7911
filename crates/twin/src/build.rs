//! From a scenario's data to the objects that run: references, the
//! environment signals and the sampled controller. Every error names the
//! field it is about.

use cranetwin_control::baseline::{Lqr, OpenLoop, Pid};
use cranetwin_control::controller::DesignReport;
use cranetwin_control::controller::{ActuatorLimits, Controller, Sampled};
use cranetwin_control::fuzzy::{AdaptiveFuzzySlidingMode, AfsmcGains, RuleBase};
use cranetwin_control::model_reference::law::{LinearSlidingMode, ReachingGains};
use cranetwin_control::model_reference::{
    lmi_surface, lqr_surface, LinearisationMethod, ReferenceInputGain, ReferenceModel,
};
use cranetwin_control::reference::{
    JerkLimited, PlanError, Profile, RefPoint, SmoothStep, TanhPath, TransferChannel,
    TransferProfile, ZeroVibration,
};
use cranetwin_control::second_order::{
    surface, SecondOrderGains, SecondOrderSlidingMode, SigmaM, SwayFrame,
};
use cranetwin_control::smc::{SlidingMode, SlidingModeGains};
use cranetwin_control::super_twisting::{
    ObserverGains, SuperTwisting, SuperTwistingGains, VelocityObserver,
};
use cranetwin_dynamics::signal::{Exogenous, Signal};
use cranetwin_dynamics::spec::AnyPlant;
use cranetwin_dynamics::vessel::{excursion_bound, StillVessel, DOF_NAMES};
use cranetwin_dynamics::{CraneModel, Friction, Plant};
use nalgebra::{DMatrix, DVector, SVector};
use thiserror::Error;

use crate::scenario::{
    ControllerSpec, InputGainSpec, LawSpec, LinearisationSpec, LmiSolutionSpec, ReferenceModelSpec,
    ReferenceSpec, Scenario, SeaSpec, SwayFrameSpec, TanhChannelSpec, TransferChannelSpec,
};
use crate::track::VesselTrack;

/// A scenario that cannot be run as written.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{field}: {reason}")]
pub struct BuildError {
    pub field: String,
    pub reason: String,
}

impl BuildError {
    pub fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

fn plan(field: String) -> impl FnOnce(PlanError) -> BuildError {
    move |e| BuildError::new(format!("{field}.{}", e.field), e.reason)
}

/// A profile started at `start_s`.
pub struct Delayed<P> {
    pub inner: P,
    pub start_s: f64,
}

impl<P: Profile> Profile for Delayed<P> {
    fn at(&self, t: f64) -> RefPoint {
        self.inner.at(t - self.start_s)
    }
    fn duration(&self) -> f64 {
        self.start_s + self.inner.duration()
    }
}

struct Constant(f64);

impl Profile for Constant {
    fn at(&self, _t: f64) -> RefPoint {
        RefPoint {
            position: self.0,
            ..Default::default()
        }
    }
    fn duration(&self) -> f64 {
        0.0
    }
}

pub type BoxedProfile = Box<dyn Profile + Send + Sync>;

fn delayed<P: Profile + Send + Sync + 'static>(p: P, start_s: f64) -> BoxedProfile {
    Box::new(Delayed { inner: p, start_s })
}

/// The reference of coordinate `i`.
pub fn reference(i: usize, spec: &ReferenceSpec) -> Result<BoxedProfile, BuildError> {
    let field = format!("reference[{i}]");
    let start_ok = |s: f64| {
        if s.is_finite() && s >= 0.0 {
            Ok(())
        } else {
            Err(BuildError::new(
                format!("{field}.start_s"),
                format!("must be a non-negative finite number, got {s}"),
            ))
        }
    };
    Ok(match *spec {
        ReferenceSpec::Hold { value } => {
            if !value.is_finite() {
                return Err(BuildError::new(format!("{field}.value"), "must be finite"));
            }
            Box::new(Constant(value))
        }
        ReferenceSpec::SmoothStep {
            from,
            to,
            duration_s,
            start_s,
        } => {
            start_ok(start_s)?;
            delayed(
                SmoothStep::new(from, to, duration_s).map_err(plan(field.clone()))?,
                start_s,
            )
        }
        ReferenceSpec::JerkLimited {
            from,
            to,
            max_velocity,
            max_acceleration,
            max_jerk,
            zv_rope_length_m,
            gravity_m_s2,
            start_s,
        } => {
            start_ok(start_s)?;
            let p = JerkLimited::new(from, to, max_velocity, max_acceleration, max_jerk)
                .map_err(plan(field.clone()))?;
            match zv_rope_length_m {
                Some(l) => delayed(
                    ZeroVibration::for_pendulum(p, l, gravity_m_s2).map_err(plan(field.clone()))?,
                    start_s,
                ),
                None => delayed(p, start_s),
            }
        }
        ReferenceSpec::Transfer {
            channel,
            lower_rope_m,
            upper_rope_m,
            hoist_rate_m_s,
            cart_speed_m_s,
            travel_m,
            start_s,
        } => {
            start_ok(start_s)?;
            let t = TransferProfile {
                lower_rope_m,
                upper_rope_m,
                hoist_rate_m_s,
                cart_speed_m_s,
                travel_m,
            };
            t.validate().map_err(plan(field.clone()))?;
            let ch = match channel {
                TransferChannelSpec::Cart => TransferChannel::Cart,
                TransferChannelSpec::Rope => TransferChannel::Rope,
            };
            delayed(t.channel(ch), start_s)
        }
        ReferenceSpec::VesselRoll { gain } => {
            if !gain.is_finite() {
                return Err(BuildError::new(format!("{field}.gain"), "must be finite"));
            }
            // The runner overrides this coordinate with the roll (it knows
            // the sea); the profile itself is at rest.
            Box::new(Constant(0.0))
        }
        ReferenceSpec::TanhPath {
            channel,
            x_start_m,
            x_end_m,
            duration_s,
            steepness_per_m,
            start_s,
        } => {
            start_ok(start_s)?;
            let p = TanhPath {
                x_start_m,
                x_end_m,
                duration_s,
                steepness_per_m,
            };
            p.validate().map_err(plan(field.clone()))?;
            match channel {
                TanhChannelSpec::X => delayed(p.x(), start_s),
                TanhChannelSpec::Y => delayed(p.y(), start_s),
            }
        }
    })
}

/// The sea, wind and disturbances.
pub fn exogenous<const N: usize>(s: &Scenario) -> Result<Exogenous<N>, BuildError> {
    let vessel: Box<dyn cranetwin_dynamics::VesselMotion + Send + Sync> = match &s.sea {
        SeaSpec::Still => Box::new(StillVessel),
        SeaSpec::Regular { waves } => {
            waves
                .validate(s.step_s)
                .map_err(|(field, reason)| BuildError::new(format!("sea.waves.{field}"), reason))?;
            Box::new(waves.clone())
        }
        SeaSpec::Replay { samples } => {
            if samples.len() < 2 {
                return Err(BuildError::new(
                    "sea.samples",
                    "a replay needs at least two samples",
                ));
            }
            for (i, r) in samples.iter().enumerate() {
                // [t, heave, roll, pitch, yaw] against the pose's bounds
                // (yaw, a heading, may be unwrapped past ±π).
                for (k, dof) in [2, 3, 4].into_iter().enumerate() {
                    let (bound, unit) = excursion_bound(dof);
                    if r[k + 1].abs() > bound {
                        return Err(BuildError::new(
                            format!("sea.samples[{i}]"),
                            format!(
                                "{} = {} {unit}; no vessel moves more than {bound} {unit}",
                                DOF_NAMES[dof],
                                r[k + 1]
                            ),
                        ));
                    }
                }
            }
            let track = VesselTrack::from_rows(samples)
                .map_err(|(i, e)| BuildError::new(format!("sea.samples[{i}]"), e.to_string()))?;
            // After its last row a track is extrapolated: a run longer than
            // the record would step on motion nobody measured.
            let end_s = samples[samples.len() - 1][0];
            if s.duration_s > end_s {
                return Err(BuildError::new(
                    "duration_s",
                    format!(
                        "the run lasts {} s, past the end of the replayed record at {end_s} s",
                        s.duration_s
                    ),
                ));
            }
            Box::new(track)
        }
        SeaSpec::Irregular {
            sea,
            crane_position_m,
        } => {
            let motion = sea
                .build()
                .map_err(|e| BuildError::new(format!("sea.sea.{}", e.field), e.reason))?;
            crate::lever_arm::LeverArm::new(*crane_position_m)
                .validate()
                .map_err(|m| BuildError::new("sea.crane_position_m", m))?;
            Box::new(crate::lever_arm::AtPoint {
                motion,
                point_m: *crane_position_m,
            })
        }
    };
    let mut x = Exogenous::with_vessel(vessel);
    if let Some(w) = &s.wind_velocity_m_s {
        x.wind_velocity_m_s = w.clone();
    }
    if let Some(w) = &s.wind {
        if s.wind_velocity_m_s.is_some() {
            return Err(BuildError::new(
                "wind",
                "give wind or wind_velocity_m_s, not both",
            ));
        }
        let wind = w
            .build()
            .map_err(|e| BuildError::new(format!("wind.{}", e.field), e.reason))?;
        x.wind_along = Some(wind.along());
    }
    if let Some(d) = &s.disturbance {
        if d.len() != N {
            return Err(BuildError::new(
                "disturbance",
                format!("expected {N} signals (one per coordinate), got {}", d.len()),
            ));
        }
        x.disturbance = std::array::from_fn(|i| d[i].clone());
    }
    x.validate()
        .map_err(|e| BuildError::new(e.field, e.reason))?;
    Ok(x)
}

fn matrix(field: &str, rows: &[Vec<f64>], r: usize, c: usize) -> Result<DMatrix<f64>, BuildError> {
    if rows.len() != r || rows.iter().any(|row| row.len() != c) {
        return Err(BuildError::new(
            field,
            format!("expected {r} rows of {c} values"),
        ));
    }
    if rows.iter().flatten().any(|v| !v.is_finite()) {
        return Err(BuildError::new(field, "values must be finite"));
    }
    Ok(DMatrix::from_fn(r, c, |i, j| rows[i][j]))
}

fn vector(field: &str, v: &[f64], n: usize) -> Result<DVector<f64>, BuildError> {
    if v.len() != n {
        return Err(BuildError::new(
            field,
            format!("expected {n} values, got {}", v.len()),
        ));
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err(BuildError::new(field, "values must be finite"));
    }
    Ok(DVector::from_column_slice(v))
}

pub(crate) fn positive(field: &str, v: f64) -> Result<(), BuildError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(BuildError::new(
            field,
            format!("must be a positive finite number, got {v}"),
        ))
    }
}

/// The controller's nominal model: the given spec (of the plant's kind) or
/// the plant itself without friction.
fn nominal<M: CraneModel<N>, const N: usize>(
    spec: &ControllerSpec,
    plant: &Plant<M, N>,
) -> Result<Plant<M, N>, BuildError>
where
    Plant<M, N>: TryFrom<AnyPlant, Error = AnyPlant>,
{
    match &spec.nominal {
        None => {
            let mut p = plant.clone();
            p.friction = Friction::none();
            Ok(p)
        }
        Some(ms) => {
            let any = ms.build().map_err(|e| {
                BuildError::new(format!("controller.nominal.{}", e.field), e.reason)
            })?;
            Plant::<M, N>::try_from(any).map_err(|other| {
                BuildError::new(
                    "controller.nominal.kind",
                    format!("must be the plant's kind {}, got {}", M::KIND, other.kind()),
                )
            })
        }
    }
}

/// The sampled controller of a scenario.
///
/// `target_q` is where the references end (the default design point of
/// the laws that analyse their surface there).
pub fn controller<M: CraneModel<N>, const N: usize>(
    spec: &ControllerSpec,
    plant: &Plant<M, N>,
    initial_q: &SVector<f64, N>,
    target_q: &SVector<f64, N>,
) -> Result<Sampled<N>, BuildError>
where
    Plant<M, N>: TryFrom<AnyPlant, Error = AnyPlant>,
{
    let m = M::ACTUATORS.len();
    positive("controller.period_s", spec.period_s)?;
    let mut limits = ActuatorLimits::none(m);
    if let Some(v) = &spec.limits.magnitude {
        limits.magnitude = vector("controller.limits.magnitude", v, m)?
            .iter()
            .copied()
            .collect();
    }
    if let Some(v) = &spec.limits.rate_per_s {
        limits.rate_per_s = vector("controller.limits.rate_per_s", v, m)?
            .iter()
            .copied()
            .collect();
    }
    if limits
        .magnitude
        .iter()
        .chain(limits.rate_per_s.iter())
        .any(|v| *v <= 0.0)
    {
        return Err(BuildError::new(
            "controller.limits",
            "limits must be positive",
        ));
    }
    let nom = nominal(spec, plant)?;
    let law: Box<dyn Controller<N>> = match &spec.law {
        LawSpec::OpenLoop => Box::new(OpenLoop::new(nom)),
        LawSpec::Pid { gains } => {
            if gains.len() != m {
                return Err(BuildError::new(
                    "controller.law.gains",
                    format!("expected {m} gain sets, got {}", gains.len()),
                ));
            }
            Box::new(Pid::new(nom, gains.iter().map(|g| (*g).into()).collect()))
        }
        LawSpec::Lqr {
            operating_q,
            q_diag,
            r_diag,
        } => {
            let q0 = vector("controller.law.operating_q", operating_q, N)?;
            let qd = vector("controller.law.q_diag", q_diag, 2 * N)?;
            let rd = vector("controller.law.r_diag", r_diag, m)?;
            let lqr = Lqr::design(
                nom,
                SVector::from_fn(|i, _| q0[i]),
                &DMatrix::from_diagonal(&qd),
                &DMatrix::from_diagonal(&rd),
            )
            .map_err(|e| BuildError::new("controller.law", e.to_string()))?;
            Box::new(lqr)
        }
        LawSpec::Smc {
            gamma,
            lambda,
            phi,
            uncertainty_bound,
            eta,
            boundary_layer,
            use_vessel,
        } => {
            let gains = SlidingModeGains {
                gamma: matrix("controller.law.gamma", gamma, m, N)?,
                lambda: matrix("controller.law.lambda", lambda, m, N)?,
                phi: matrix("controller.law.phi", phi, m, m)?,
                uncertainty_bound: *uncertainty_bound,
                eta: *eta,
                boundary_layer: *boundary_layer,
            };
            Box::new(SlidingMode::new(nom, gains, *use_vessel))
        }
        LawSpec::Afsmc {
            gamma,
            lambda,
            gamma_f,
            gamma_g,
            g_lower,
            phi,
            k,
            theta_f_bounds,
            theta_g_bounds,
            theta_f0,
            theta_g0,
            boundary_layer,
        } => {
            if m != 1 {
                return Err(BuildError::new(
                    "controller.law.kind",
                    "afsmc drives one actuator (the thesis's case)",
                ));
            }
            positive("controller.law.g_lower", *g_lower)?;
            if theta_g_bounds[0] <= 0.0 || theta_g_bounds[0] > theta_g_bounds[1] {
                return Err(BuildError::new(
                    "controller.law.theta_g_bounds",
                    "must be [low, high] with 0 < low ≤ high",
                ));
            }
            let gains = AfsmcGains {
                gamma: vector("controller.law.gamma", gamma, N)?,
                lambda: vector("controller.law.lambda", lambda, N)?,
                gamma_f: *gamma_f,
                gamma_g: *gamma_g,
                g_lower: *g_lower,
                phi: *phi,
                k: *k,
                theta_f_bounds: (theta_f_bounds[0], theta_f_bounds[1]),
                theta_g_bounds: (theta_g_bounds[0], theta_g_bounds[1]),
                theta_f0: *theta_f0,
                theta_g0: *theta_g0,
                boundary_layer: *boundary_layer,
            };
            Box::new(AdaptiveFuzzySlidingMode::<N>::new(
                RuleBase::thesis(),
                gains,
            ))
        }
        LawSpec::SuperTwisting {
            gamma,
            lambda,
            rho,
            mu,
            observer,
        } => {
            let gains = SuperTwistingGains {
                gamma: matrix("controller.law.gamma", gamma, m, N)?,
                lambda: matrix("controller.law.lambda", lambda, m, N)?,
                rho: vector("controller.law.rho", rho, m)?
                    .iter()
                    .copied()
                    .collect(),
                mu: vector("controller.law.mu", mu, m)?
                    .iter()
                    .copied()
                    .collect(),
            };
            match observer {
                None => Box::new(SuperTwisting::<M, N>::new(gains)),
                Some(o) => {
                    positive("controller.law.observer.psi_m", o.psi_m)?;
                    let x2 = match &o.initial_velocity_estimate {
                        Some(v) => {
                            vector("controller.law.observer.initial_velocity_estimate", v, N)?
                        }
                        None => DVector::zeros(N),
                    };
                    // Positions are measured: the observer starts there.
                    let obs = VelocityObserver::new(
                        nom,
                        ObserverGains::from_bound(N, o.psi_m),
                        *initial_q,
                        SVector::from_fn(|i, _| x2[i]),
                        o.substeps,
                    );
                    Box::new(SuperTwisting::with_observer(gains, obs))
                }
            }
        }
        LawSpec::MrSmcLqr {
            reference_model,
            state_weight_diag,
            s2,
            transform,
            surface,
            convergence_rate,
            rho,
            epsilon,
            bounds,
        } => {
            let f = |name: &str| format!("controller.law.{name}");
            let rm = reference_model_design(reference_model, &nom)?;
            let n2 = 2 * N;
            let opts = lqr_surface::LqrSurfaceOptions {
                state_weight: DMatrix::from_diagonal(&vector(
                    &f("state_weight_diag"),
                    state_weight_diag,
                    n2,
                )?),
                s2: match s2 {
                    Some(rows) => matrix(&f("s2"), rows, m, m)?,
                    None => DMatrix::identity(m, m),
                },
                transform: transform
                    .as_ref()
                    .map(|rows| matrix(&f("transform"), rows, n2, n2))
                    .transpose()?,
            };
            let mut design = lqr_surface::design(&rm, &opts)
                .map_err(|e| BuildError::new(f("state_weight_diag"), e.to_string()))?;
            if let Some(rows) = surface {
                design.s_bar = matrix(&f("surface"), rows, m, n2)?;
            }
            positive(&f("convergence_rate"), *convergence_rate)?;
            positive(&f("epsilon"), *epsilon)?;
            let norm = design.s_bar_norm();
            let phi_min = convergence_rate * norm * norm;
            let mut report = DesignReport::default();
            report.matrix("T", &design.t);
            report.matrix("S_bar", &design.s_bar);
            report.matrix("L_s", &design.l_s);
            report.matrix("B2", &design.b2);
            report.scalar("regular_form_residual", design.regular_form_residual);
            report.scalar(
                "riccati_relative_residual",
                design.riccati_relative_residual,
            );
            report.scalar("s_bar_norm", norm);
            report.scalar("phi_min", phi_min);
            // (5.17)
            report.scalar("ball_radius_r0", (epsilon * rho / phi_min).sqrt());
            if let Some(b) = bounds {
                report.scalar(
                    "rho_bound_5_15",
                    lqr_surface::switching_gain_bound(&rm, &design, b.mu, b.omega_p, b.z_max),
                );
            }
            let s_x = design.s_x();
            let law = LinearSlidingMode::<N>::new(
                "mr_smc_lqr",
                rm,
                s_x,
                ReachingGains {
                    phi: DMatrix::identity(m, m) * phi_min,
                    rho: *rho,
                    epsilon: *epsilon,
                    unit_vector_metric: DMatrix::identity(m, m),
                },
            )
            .map_err(|e| BuildError::new("controller.law", e.to_string()))?;
            Box::new(law.with_report(report))
        }
        LawSpec::MrSmcLmi {
            reference_model,
            solution,
            phi_diag,
            rho,
            epsilon,
            disturbance_bound,
        } => {
            let f = |name: &str| format!("controller.law.{name}");
            let rm = reference_model_design(reference_model, &nom)?;
            let n2 = 2 * N;
            let sol = match solution {
                LmiSolutionSpec::Riccati {
                    state_weight_diag,
                    input_weight_diag,
                } => lmi_surface::LmiSolution::Riccati {
                    state_weight: DMatrix::from_diagonal(&vector(
                        &f("solution.state_weight_diag"),
                        state_weight_diag,
                        n2,
                    )?),
                    input_weight: DMatrix::from_diagonal(&vector(
                        &f("solution.input_weight_diag"),
                        input_weight_diag,
                        m,
                    )?),
                },
                LmiSolutionSpec::Given { p } => {
                    lmi_surface::LmiSolution::Given(matrix(&f("solution.p"), p, n2, n2)?)
                }
            };
            let design = lmi_surface::design(&rm, &sol)
                .map_err(|e| BuildError::new(f("solution"), e.to_string()))?;
            let phi_v = vector(&f("phi_diag"), phi_diag, m)?;
            if phi_v.iter().any(|v| *v <= 0.0) {
                return Err(BuildError::new(f("phi_diag"), "must be positive"));
            }
            positive(&f("epsilon"), *epsilon)?;
            let phi = DMatrix::from_diagonal(&phi_v);
            // P_r Φ + Φᵀ P_r = I (the reading with ṡ = −Φ s, docs/control.md).
            let p_r = cranetwin_control::design::lyapunov(&(-&phi), &DMatrix::identity(m, m))
                .map_err(|e| BuildError::new(f("phi_diag"), e.to_string()))?;
            let mut report = DesignReport::default();
            report.matrix("Theta", &design.theta);
            report.matrix("P", &design.p);
            report.matrix("Pi", &design.pi);
            report.matrix("S_lmi", &design.s);
            report.matrix("P_r", &p_r);
            report.scalar("p_min_eigenvalue", design.p_min_eigenvalue);
            report.scalar("lmi_max_eigenvalue", design.lmi_max_eigenvalue);
            if let Some(d_m) = disturbance_bound {
                report.scalar("rho_bound_5_28", design.switching_gain_bound(*d_m));
                report.scalar("ultimate_bound_delta_5_33", design.ultimate_bound(*d_m));
            }
            let law = LinearSlidingMode::<N>::new(
                "mr_smc_lmi",
                rm,
                design.s.clone(),
                ReachingGains {
                    phi,
                    rho: *rho,
                    epsilon: *epsilon,
                    unit_vector_metric: p_r,
                },
            )
            .map_err(|e| BuildError::new("controller.law", e.to_string()))?;
            Box::new(law.with_report(report))
        }
        LawSpec::Smc2 {
            gamma,
            lambda,
            surface_design,
            operating_q,
            lambda_w,
            xi_m,
            psi_m,
            eta,
            sigma_m,
            sigma_m_fixed,
            sway_frame,
            boundary_layer,
            substeps,
        } => {
            let f = |name: &str| format!("controller.law.{name}");
            let sm = vector(&f("sigma_m"), sigma_m, m)?;
            let sway = match sway_frame {
                SwayFrameSpec::Model => SwayFrame::Model,
                SwayFrameSpec::Ground => SwayFrame::Ground,
            };
            let q0 = match operating_q {
                Some(v) => {
                    let v = vector(&f("operating_q"), v, N)?;
                    SVector::from_fn(|i, _| v[i])
                }
                None => SVector::from_fn(|i, _| {
                    if M::COORDINATES[i].actuated {
                        target_q[i]
                    } else {
                        0.0
                    }
                }),
            };
            let mut report = DesignReport::default();
            let (gamma, lambda, analysis) = match (gamma, lambda, surface_design) {
                (Some(g), Some(l), None) => {
                    let (g, l) = (
                        matrix(&f("gamma"), g, m, N)?,
                        matrix(&f("lambda"), l, m, N)?,
                    );
                    // What s = 0 leaves to the sway, linearised at q0:
                    // reported, not enforced (the thesis's own gains are
                    // runnable variants).
                    let a = surface::analyse(&nom, &g, &l, sway, &q0)
                        .map_err(|e| BuildError::new(f("operating_q"), e.to_string()))?;
                    (g, l, a)
                }
                (None, None, Some(d)) => {
                    let designed =
                        surface::design_surface(&nom, sway, &q0, &d.state_weight_diag)
                            .map_err(|e| BuildError::new(f("surface_design"), e.to_string()))?;
                    report.scalar(
                        "riccati_relative_residual",
                        designed.riccati_relative_residual,
                    );
                    (designed.gamma, designed.lambda, designed.analysis)
                }
                _ => {
                    return Err(BuildError::new(
                        f("gamma"),
                        "give gamma and lambda, or surface_design (not both)",
                    ))
                }
            };
            report.matrix("sliding_eigenvalues_re_im", &analysis.eigenvalue_rows());
            report.scalar("sliding_abscissa", analysis.abscissa());
            report.scalar("sliding_min_damping_ratio", analysis.min_damping_ratio());
            report.matrix("Gamma", &gamma);
            report.matrix("Lambda", &lambda);
            report.matrix("operating_q", &DMatrix::from_row_slice(1, N, q0.as_slice()));
            let gains = SecondOrderGains {
                gamma,
                lambda,
                lambda_w: vector(&f("lambda_w"), lambda_w, m)?,
                xi_m: vector(&f("xi_m"), xi_m, m)?,
                psi_m: vector(&f("psi_m"), psi_m, m)?,
                eta: vector(&f("eta"), eta, m)?,
                sigma_m: if *sigma_m_fixed {
                    SigmaM::Fixed(sm)
                } else {
                    SigmaM::Extremal(sm)
                },
                sway,
                boundary_layer: *boundary_layer,
                substeps: *substeps,
            };
            Box::new(
                SecondOrderSlidingMode::new(nom, gains)
                    .map_err(|e| BuildError::new("controller.law", e))?
                    .with_report(report),
            )
        }
    };
    Ok(Sampled::new(law, spec.period_s, limits))
}

/// The reference model of chapter 5 on the nominal model.
fn reference_model_design<M: CraneModel<N>, const N: usize>(
    spec: &ReferenceModelSpec,
    nom: &Plant<M, N>,
) -> Result<ReferenceModel, BuildError> {
    let field = "controller.law.reference_model";
    let q0 = vector(&format!("{field}.operating_q"), &spec.operating_q, N)?;
    let m = M::ACTUATORS.len();
    let gain = match &spec.input_gain {
        InputGainSpec::Identity => ReferenceInputGain::Identity,
        InputGainSpec::ActuatedRows => ReferenceInputGain::ActuatedRows,
        InputGainSpec::Matrix(rows) => {
            ReferenceInputGain::Matrix(matrix(&format!("{field}.input_gain"), rows, m, m)?)
        }
    };
    let method = match spec.linearisation {
        LinearisationSpec::Taylor => LinearisationMethod::Taylor,
        LinearisationSpec::TeixeiraZak => LinearisationMethod::TeixeiraZak,
    };
    ReferenceModel::design(nom, &SVector::from_fn(|i, _| q0[i]), method, gain)
        .map_err(|e| BuildError::new(format!("{field}.operating_q"), e.to_string()))
}

/// Zero signals, for coordinates without a disturbance.
pub fn zero_signals<const N: usize>() -> [Signal; N] {
    std::array::from_fn(|_| Signal::zero())
}
