//! Models chosen at run time: a serde description of a model (kind,
//! parameters, friction, wind exposure) and [`AnyPlant`], which dispatches
//! to the statically sized [`Plant`] of that kind. This is the form files,
//! the CLI and the API use; the stepping path stays monomorphic inside.
//!
//! Missing parameters, friction and wind take the thesis's values for that
//! model (see each `*Params::default` and [`thesis_friction`]).

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::error::{ParamError, StepError};
use crate::forces::{CoulombLaw, Friction, WindDrag};
use crate::linearize::{self, Linearization, OperatingPoint};
use crate::model::*;
use crate::plant::{Environment, Input, Plant};
use crate::vessel::VesselState;
use crate::CraneModel;

/// Friction as written in files: per-coordinate lists; a missing list takes
/// the model's thesis values.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionSpec {
    /// Viscous coefficients per coordinate (N·s/m or N·m·s/rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscous: Option<Vec<f64>>,
    /// Coulomb levels per coordinate (N or N·m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coulomb: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coulomb_law: Option<CoulombLaw>,
}

macro_rules! models {
    ($( $variant:ident ( $params:ty, $n:literal, $kind:literal ) ),* $(,)?) => {
        /// A model as described in files and requests, tagged by `kind`.
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
        pub enum ModelSpec {
            $(
                #[serde(rename = $kind)]
                $variant {
                    #[serde(default)]
                    params: $params,
                    #[serde(default, skip_serializing_if = "Option::is_none")]
                    friction: Option<FrictionSpec>,
                    #[serde(default, skip_serializing_if = "Option::is_none")]
                    wind: Option<WindDrag>,
                },
            )*
        }

        /// A plant of any kind.
        #[derive(Debug, Clone, PartialEq)]
        pub enum AnyPlant {
            $( $variant(Plant<$params, $n>), )*
        }

        /// Every model kind, in thesis order.
        pub const MODEL_KINDS: &[&str] = &[$($kind),*];

        impl ModelSpec {
            pub fn kind(&self) -> &'static str {
                match self { $( ModelSpec::$variant { .. } => $kind, )* }
            }

            /// The thesis model of a kind, with its thesis friction and wind.
            pub fn thesis(kind: &str) -> Option<ModelSpec> {
                match kind {
                    $( $kind => Some(ModelSpec::$variant {
                        params: <$params>::default(),
                        friction: None,
                        wind: None,
                    }), )*
                    _ => None,
                }
            }

            /// Validates and builds the plant.
            pub fn build(&self) -> Result<AnyPlant, ParamError> {
                match self {
                    $( ModelSpec::$variant { params, friction, wind } => {
                        let f = friction_from_spec::<$n>($kind, friction.as_ref())?;
                        let w = wind.unwrap_or_else(|| thesis_wind($kind));
                        Ok(AnyPlant::$variant(Plant::with_forces(params.clone(), f, w)?))
                    } )*
                }
            }
        }

        macro_rules! dispatch {
            ($self:expr, $p:ident => $body:expr) => {
                match $self { $( AnyPlant::$variant($p) => $body, )* }
            };
        }

        $(
            impl TryFrom<AnyPlant> for Plant<$params, $n> {
                type Error = AnyPlant;
                /// The statically typed plant, or the `AnyPlant` back if it
                /// is of another kind.
                fn try_from(p: AnyPlant) -> Result<Self, AnyPlant> {
                    match p {
                        AnyPlant::$variant(p) => Ok(p),
                        other => Err(other),
                    }
                }
            }
        )*

        impl AnyPlant {
            pub fn kind(&self) -> &'static str {
                match self { $( AnyPlant::$variant(_) => $kind, )* }
            }

            /// The model back as a spec, with its friction and wind explicit.
            pub fn spec(&self) -> ModelSpec {
                match self {
                    $( AnyPlant::$variant(p) => ModelSpec::$variant {
                        params: p.model.clone(),
                        friction: Some(FrictionSpec {
                            viscous: Some(p.friction.viscous.to_vec()),
                            coulomb: Some(p.friction.coulomb.to_vec()),
                            coulomb_law: Some(p.friction.coulomb_law),
                        }),
                        wind: Some(p.wind),
                    }, )*
                }
            }
        }
    };
}

models! {
    LabGantry2d(LabGantry2dParams, 2, "lab_gantry_2d"),
    LabGantry3d(LabGantry3dParams, 4, "lab_gantry_3d"),
    Gantry2d(GantryCrane2dParams, 3, "gantry_2d"),
    Gantry3d(GantryCrane3dParams, 4, "gantry_3d"),
    Boom2d(BoomCrane2dParams, 3, "boom_2d"),
    Boom3d(BoomCrane3dParams, 5, "boom_3d"),
}

/// The friction the thesis simulates each model with: `(viscous, coulomb)`.
pub fn thesis_friction(kind: &str) -> (Vec<f64>, Vec<f64>) {
    match kind {
        // Sec. 4.4.4: B_x = 0.17, B_φ = 0.04, P_x = 0.90 N, P_φ = 0.45 N·m.
        "lab_gantry_2d" => (vec![0.17, 0.04], vec![0.90, 0.45]),
        // Sec. 4.5.4: D_x = 0.17, D_y = 0.04, P_x = 0.90, P_y = 0.45.
        "lab_gantry_3d" => (vec![0.17, 0.04, 0.0, 0.0], vec![0.90, 0.45, 0.0, 0.0]),
        // Sec. 5.3.4: K_c = (600, 200, 100), P_c = (200, 150, 800).
        "gantry_2d" => (vec![600.0, 200.0, 100.0], vec![200.0, 150.0, 800.0]),
        // Sec. 6.3.1 gives no friction.
        "gantry_3d" => (vec![0.0; 4], vec![0.0; 4]),
        // Sec. 5.4.3: K_c = (2, 1, 1), P_c = (2, 1, 1).
        "boom_2d" => (vec![2.0, 1.0, 1.0], vec![2.0, 1.0, 1.0]),
        // Sec. 6.3.2: b = (0.1, 0.1, 0.2, 0.1, 0.1), viscous only.
        "boom_3d" => (vec![0.1, 0.1, 0.2, 0.1, 0.1], vec![0.0; 5]),
        _ => (vec![], vec![]),
    }
}

/// The wind exposure the thesis gives each model (payload area `S_p`).
pub fn thesis_wind(kind: &str) -> WindDrag {
    match kind {
        "gantry_2d" => WindDrag::thesis(12.0),
        "boom_2d" => WindDrag::thesis(40e-4),
        _ => WindDrag::default(),
    }
}

fn friction_from_spec<const N: usize>(
    kind: &str,
    spec: Option<&FrictionSpec>,
) -> Result<Friction<N>, ParamError> {
    let (tv, tc) = thesis_friction(kind);
    let pick =
        |field: &str, given: Option<&Vec<f64>>, thesis: Vec<f64>| -> Result<[f64; N], ParamError> {
            let v = given.cloned().unwrap_or(thesis);
            v.as_slice().try_into().map_err(|_| {
                ParamError::new(
                    format!("friction.{field}"),
                    format!("expected {N} values (one per coordinate), got {}", v.len()),
                )
            })
        };
    Ok(Friction {
        viscous: pick("viscous", spec.and_then(|s| s.viscous.as_ref()), tv)?,
        coulomb: pick("coulomb", spec.and_then(|s| s.coulomb.as_ref()), tc)?,
        coulomb_law: spec.and_then(|s| s.coulomb_law).unwrap_or_default(),
    })
}

/// A bad request to a run-time plant.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SpecError {
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error("{field}: expected {expected} values, got {got}")]
    Length {
        field: &'static str,
        expected: usize,
        got: usize,
    },
    #[error(transparent)]
    Step(#[from] StepError),
    #[error(
        "method: unknown linearisation method {0:?} (expected \"jacobian\" or \"teixeira_zak\")"
    )]
    Method(String),
}

/// A dynamically sized [`crate::Evaluation`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DynEvaluation {
    /// `M`, row-major, `n × n`.
    pub mass_matrix: Vec<f64>,
    pub bias: Vec<f64>,
    pub bias_inertial: Vec<f64>,
    pub bias_friction: Vec<f64>,
    pub wind_force: Vec<f64>,
    pub tau: Vec<f64>,
    pub q_ddot: Vec<f64>,
    pub kinetic_energy_j: f64,
    pub potential_energy_j: f64,
    pub ground_sway_rad: [f64; 2],
}

fn fixed<const N: usize>(field: &'static str, v: &[f64]) -> Result<[f64; N], SpecError> {
    v.try_into().map_err(|_| SpecError::Length {
        field,
        expected: N,
        got: v.len(),
    })
}

fn inputs_ok(expected: usize, u: &[f64]) -> Result<(), SpecError> {
    if u.len() == expected {
        Ok(())
    } else {
        Err(SpecError::Length {
            field: "u",
            expected,
            got: u.len(),
        })
    }
}

/// The input of a run-time evaluation.
#[derive(Debug, Clone, Copy)]
pub enum DynInput<'a> {
    /// Actuator values, one per actuator.
    Actuators(&'a [f64]),
    /// Generalised forces, one per coordinate.
    GeneralizedForces(&'a [f64]),
}

#[allow(clippy::too_many_arguments)]
fn evaluate_static<M: CraneModel<N>, const N: usize>(
    plant: &Plant<M, N>,
    t: f64,
    q: &[f64],
    qd: &[f64],
    input: DynInput<'_>,
    vessel: &VesselState,
    wind: [f64; 2],
    disturbance: &[f64],
) -> Result<DynEvaluation, SpecError> {
    let q = nalgebra::SVector::from(fixed::<N>("q", q)?);
    let qd = nalgebra::SVector::from(fixed::<N>("q_dot", qd)?);
    let tau_fixed;
    let input = match input {
        DynInput::Actuators(u) => {
            inputs_ok(plant.inputs(), u)?;
            Input::Actuators(u)
        }
        DynInput::GeneralizedForces(tau) => {
            tau_fixed = nalgebra::SVector::from(fixed::<N>("tau", tau)?);
            Input::GeneralizedForces(&tau_fixed)
        }
    };
    let env = Environment {
        vessel: *vessel,
        wind_velocity_m_s: wind,
        disturbance: fixed::<N>("disturbance", disturbance)?,
    };
    if !(wind
        .iter()
        .chain(env.disturbance.iter())
        .all(|v| v.is_finite()))
    {
        return Err(StepError::NonFinite {
            t,
            quantity: "wind or disturbance",
        }
        .into());
    }
    let e = plant.evaluate_input(t, &q, &qd, input, &env)?;
    let row_major = (0..N)
        .flat_map(|i| (0..N).map(move |j| (i, j)))
        .map(|(i, j)| e.mass_matrix[(i, j)])
        .collect();
    Ok(DynEvaluation {
        mass_matrix: row_major,
        bias: e.bias.iter().copied().collect(),
        bias_inertial: e.bias_inertial.iter().copied().collect(),
        bias_friction: e.bias_friction.iter().copied().collect(),
        wind_force: e.wind_force.iter().copied().collect(),
        tau: e.tau.iter().copied().collect(),
        q_ddot: e.acceleration.iter().copied().collect(),
        kinetic_energy_j: e.kinetic_energy_j,
        potential_energy_j: e.potential_energy_j,
        ground_sway_rad: e.ground_sway_rad,
    })
}

/// Which linear model to build.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LinearizationMethod {
    /// Exact Jacobians: `ẋ ≈ f0 + A (x − x0) + B (u − u0) + D d`.
    #[default]
    Jacobian,
    /// The method of [134] (Sec. 3.4.1): `ẋ ≈ A x + B u + D d`.
    TeixeiraZak,
}

fn linearize_static<M: CraneModel<N>, const N: usize>(
    plant: &Plant<M, N>,
    method: LinearizationMethod,
    q: &[f64],
    qd: &[f64],
    u: &[f64],
    vessel: &VesselState,
    wind: [f64; 2],
) -> Result<Linearization, SpecError> {
    inputs_ok(plant.inputs(), u)?;
    let op = OperatingPoint {
        q: fixed::<N>("q", q)?,
        qd: fixed::<N>("q_dot", qd)?,
        u: u.to_vec(),
        vessel: *vessel,
        wind_velocity_m_s: wind,
    };
    Ok(match method {
        LinearizationMethod::Jacobian => linearize::jacobian(plant, &op)?,
        LinearizationMethod::TeixeiraZak => linearize::teixeira_zak(plant, &op)?,
    })
}

impl AnyPlant {
    /// Number of generalised coordinates.
    pub fn dof(&self) -> usize {
        self.coordinates().len()
    }

    pub fn coordinates(&self) -> &'static [Coordinate] {
        fn c<M: CraneModel<N>, const N: usize>(_: &Plant<M, N>) -> &'static [Coordinate] {
            &M::COORDINATES_SLICE
        }
        dispatch!(self, p => c(p))
    }

    pub fn actuators(&self) -> &'static [Actuator] {
        fn a<M: CraneModel<N>, const N: usize>(_: &Plant<M, N>) -> &'static [Actuator] {
            M::ACTUATORS
        }
        dispatch!(self, p => a(p))
    }

    /// [`Plant::schematic`] at coordinates `q` (one per coordinate) and a
    /// vessel state: base, rope top and payload in the ground frame.
    pub fn schematic(
        &self,
        q: &[f64],
        vessel: &crate::VesselState,
    ) -> Result<[[f64; 3]; 3], SpecError> {
        fn go<M: CraneModel<N>, const N: usize>(
            p: &Plant<M, N>,
            q: &[f64],
            vessel: &crate::VesselState,
        ) -> Result<[[f64; 3]; 3], SpecError> {
            if q.len() != N {
                return Err(SpecError::Length {
                    field: "q",
                    expected: N,
                    got: q.len(),
                });
            }
            Ok(p.schematic(&nalgebra::SVector::from_column_slice(q), vessel))
        }
        dispatch!(self, p => go(p, q, vessel))
    }

    pub fn vessel_coupling(&self) -> VesselCoupling {
        fn v<M: CraneModel<N>, const N: usize>(_: &Plant<M, N>) -> VesselCoupling {
            M::VESSEL
        }
        dispatch!(self, p => v(p))
    }

    /// Evaluates the equations of motion at one state.
    #[allow(clippy::too_many_arguments)]
    pub fn evaluate(
        &self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        input: DynInput<'_>,
        vessel: &VesselState,
        wind_velocity_m_s: [f64; 2],
        disturbance: &[f64],
    ) -> Result<DynEvaluation, SpecError> {
        dispatch!(self, p => evaluate_static(p, t, q, qd, input, vessel, wind_velocity_m_s, disturbance))
    }

    /// Linearises about an operating point.
    pub fn linearize(
        &self,
        method: LinearizationMethod,
        q: &[f64],
        qd: &[f64],
        u: &[f64],
        vessel: &VesselState,
        wind_velocity_m_s: [f64; 2],
    ) -> Result<Linearization, SpecError> {
        dispatch!(self, p => linearize_static(p, method, q, qd, u, vessel, wind_velocity_m_s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_parse_with_thesis_defaults_and_reject_typos() {
        let s: ModelSpec = serde_json::from_str(r#"{"kind": "boom_3d"}"#).unwrap();
        let p = s.build().unwrap();
        assert_eq!(p.kind(), "boom_3d");
        assert_eq!(p.dof(), 5);
        let s: ModelSpec =
            serde_json::from_str(r#"{"kind": "boom_3d", "params": {"payload_mass_kg": 11000}}"#)
                .unwrap();
        match &s {
            ModelSpec::Boom3d { params, .. } => {
                assert_eq!(params.payload_mass_kg, 11000.0);
                assert_eq!(params.boom_length_m, 21.0);
            }
            _ => unreachable!(),
        }
        assert!(serde_json::from_str::<ModelSpec>(
            r#"{"kind": "boom_3d", "params": {"payload_mass": 1}}"#
        )
        .is_err());
        assert!(serde_json::from_str::<ModelSpec>(r#"{"kind": "boom_9d"}"#).is_err());
        assert!(
            serde_json::from_str::<ModelSpec>(r#"{"kind": "boom_3d", "frction": {}}"#).is_err()
        );
    }

    #[test]
    fn non_physical_parameters_name_the_field() {
        let s: ModelSpec =
            serde_json::from_str(r#"{"kind": "gantry_2d", "params": {"payload_mass_kg": -5}}"#)
                .unwrap();
        let e = s.build().unwrap_err();
        assert_eq!(e.field, "params.payload_mass_kg");
        let s: ModelSpec =
            serde_json::from_str(r#"{"kind": "gantry_2d", "friction": {"viscous": [1, 2]}}"#)
                .unwrap();
        assert_eq!(s.build().unwrap_err().field, "friction.viscous");
        for kind in MODEL_KINDS {
            ModelSpec::thesis(kind).unwrap().build().unwrap();
        }
    }

    /// Every parameter of every model, set far beyond any crane (10³⁰⁰ of
    /// its unit), is refused by name; at its limit it is still taken.
    #[test]
    fn parameters_beyond_any_crane_name_the_field() {
        use crate::model::magnitude_limit;
        for kind in MODEL_KINDS {
            let spec = serde_json::to_value(ModelSpec::thesis(kind).unwrap()).unwrap();
            let params = spec["params"].as_object().unwrap().clone();
            assert!(!params.is_empty(), "{kind}");
            for (name, value) in &params {
                let indices: Vec<Option<usize>> = match value {
                    serde_json::Value::Array(a) => (0..a.len()).map(Some).collect(),
                    _ => vec![None],
                };
                for index in indices {
                    let field = match index {
                        Some(i) => format!("{name}[{i}]"),
                        None => name.clone(),
                    };
                    let set = |v: f64| {
                        let mut s = spec.clone();
                        let slot = match index {
                            Some(i) => &mut s["params"][name][i],
                            None => &mut s["params"][name],
                        };
                        *slot = serde_json::json!(v);
                        serde_json::from_value::<ModelSpec>(s).unwrap().build()
                    };
                    let e = set(1e300).unwrap_err();
                    assert_eq!(e.field, format!("params.{field}"), "{kind}");
                    assert!(e.reason.contains("at most"), "{kind} {field}: {}", e.reason);
                    assert!(e.reason.ends_with("got 1e300"), "{}", e.reason);
                    let (limit, _) = magnitude_limit(&field);
                    assert!(limit >= 100.0, "{field}");
                    // Geometry may tie one length to another (a rope
                    // longer than the tower is fine, a tower below the
                    // boom's pivot may not be): only the limit itself is
                    // checked to be accepted where the model takes any
                    // value of that size.
                    if let Err(e) = set(limit) {
                        assert!(
                            !e.reason.contains("at most"),
                            "{kind} {field}: {}",
                            e.reason
                        );
                    }
                }
            }
        }
        let s: ModelSpec = serde_json::from_str(
            r#"{"kind": "gantry_2d", "friction": {"viscous": [1e300, 0, 0]}}"#,
        )
        .unwrap();
        assert_eq!(s.build().unwrap_err().field, "friction.viscous[0]");
    }

    #[test]
    fn spec_round_trips() {
        for kind in MODEL_KINDS {
            let p = ModelSpec::thesis(kind).unwrap().build().unwrap();
            let json = serde_json::to_string(&p.spec()).unwrap();
            let back: ModelSpec = serde_json::from_str(&json).unwrap();
            assert_eq!(back.build().unwrap(), p);
        }
    }
}
