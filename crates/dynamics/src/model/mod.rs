//! Crane models. A model is its kinematics: the positions of its point
//! masses and the orientations of its rotational inertias as functions of
//! the generalised coordinates `q`, written once over a generic scalar.
//! [`crate::plant`] turns that into `M(q, t)`, `h(q, q̇, t)` and energies by
//! forward-mode automatic differentiation; no equation of motion is written
//! by hand. See `docs/models.md` for each model's derivation notes.

/// The `gravity`, `payload_mass` and `set_payload_mass` of a parameter
/// struct with `gravity_m_s2` and `payload_mass_kg` fields.
macro_rules! payload_and_gravity {
    () => {
        fn gravity(&self) -> f64 {
            self.gravity_m_s2
        }

        fn payload_mass(&self) -> f64 {
            self.payload_mass_kg
        }

        fn set_payload_mass(&mut self, kg: f64) -> Result<(), crate::error::ParamError> {
            super::positive("payload_mass_kg", kg)?;
            self.payload_mass_kg = kg;
            Ok(())
        }
    };
}

mod boom_2d;
mod boom_3d;
mod gantry_2d;
mod gantry_3d;
mod lab_gantry_2d;
mod lab_gantry_3d;

pub use boom_2d::BoomCrane2dParams;
pub use boom_3d::BoomCrane3dParams;
pub use gantry_2d::GantryCrane2dParams;
pub use gantry_3d::GantryCrane3dParams;
pub use lab_gantry_2d::LabGantry2dParams;
pub use lab_gantry_3d::LabGantry3dParams;

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use num_dual::DualNum;

use crate::error::ParamError;

/// Most point masses any model has.
pub const MAX_POINTS: usize = 3;
/// Most rotational inertias any model has.
pub const MAX_ROTORS: usize = 2;

/// A point mass. Its world position is
/// `p_W = r_WV + R_WV · in_vessel + in_world`: most points are fixed to the
/// vessel frame (`in_world = 0`); the thesis's 3-D gantry measures its
/// rope angles in the ground frame, so its payload adds a world-frame part.
#[derive(Debug, Clone, Copy)]
pub struct PointBody<S> {
    pub in_vessel: Vector3<S>,
    pub in_world: Vector3<S>,
}

/// A rigid body's orientation in the vessel frame; its world orientation is
/// `R_WV · in_vessel`. Its inertia (principal moments in its own frame) is
/// given by the model separately.
#[derive(Debug, Clone, Copy)]
pub struct RotorBody<S> {
    pub in_vessel: Matrix3<S>,
}

/// What a model's kinematics writes: its bodies, plus the two ends of the
/// rope (for the ground-frame sway) and a vessel-frame horizontal direction
/// whose ground projection is the crane's radial axis.
#[derive(Debug, Clone, Copy)]
pub struct Bodies<S> {
    pub points: [PointBody<S>; MAX_POINTS],
    pub rotors: [RotorBody<S>; MAX_ROTORS],
    /// Upper end of the rope (cart, boom tip).
    pub suspension: PointBody<S>,
    /// Vessel-frame vector pointing along the crane's radial axis.
    pub radial_in_vessel: Vector3<S>,
}

impl<S: DualNum<f64> + Copy> Bodies<S> {
    pub fn zeros() -> Self {
        let z = Vector3::from_element(S::zero());
        let point = PointBody {
            in_vessel: z,
            in_world: z,
        };
        Bodies {
            points: [point; MAX_POINTS],
            rotors: [RotorBody {
                in_vessel: Matrix3::identity(),
            }; MAX_ROTORS],
            suspension: point,
            radial_in_vessel: z,
        }
    }
}

/// What a coordinate is, which decides its physical limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CoordinateKind {
    /// A translation or slew/luff angle with no limit in the model.
    Free,
    /// A rope length: must stay positive.
    RopeLength,
    /// A payload swing angle: must stay within (-π/2, π/2).
    SwingAngle,
}

impl CoordinateKind {
    /// The limit in words, as reported by `cranetwin model describe`.
    pub fn limit(&self) -> &'static str {
        match self {
            CoordinateKind::Free => "none",
            CoordinateKind::RopeLength => "positive",
            CoordinateKind::SwingAngle => "below pi/2 in magnitude",
        }
    }
}

/// A generalised coordinate: name, unit and kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Coordinate {
    pub name: &'static str,
    pub unit: &'static str,
    pub kind: CoordinateKind,
    pub actuated: bool,
}

pub(crate) const fn coord(
    name: &'static str,
    unit: &'static str,
    kind: CoordinateKind,
    actuated: bool,
) -> Coordinate {
    Coordinate {
        name,
        unit,
        kind,
        actuated,
    }
}

/// How a model uses the vessel's motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VesselCoupling {
    /// On the laboratory floor: the vessel must be still.
    FixedBase,
    /// A planar model in the vessel's transverse plane: only sway, heave and
    /// roll act on it (surge, pitch and yaw are out of its plane).
    TransversePlane,
    /// All six degrees of freedom act.
    Full,
}

/// An actuator input: name and unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Actuator {
    pub name: &'static str,
    pub unit: &'static str,
}

/// A crane model with `N` generalised coordinates.
///
/// Implementations are plain parameter structs; `kinematics` must be a pure
/// function of `q` so that it can be evaluated on dual numbers.
pub trait CraneModel<const N: usize>: Clone + PartialEq + Send + Sync + 'static {
    /// Stable identifier used in files and the API.
    const KIND: &'static str;
    /// The generalised coordinates, actuated ones first.
    const COORDINATES: [Coordinate; N];
    /// `COORDINATES` as a slice, for run-time dispatch.
    const COORDINATES_SLICE: [Coordinate; N] = Self::COORDINATES;
    /// The actuator inputs `u`; the generalised force is `τ = E(q) u + e0(q)`.
    const ACTUATORS: &'static [Actuator];
    /// How the vessel moves this model.
    const VESSEL: VesselCoupling;
    /// Number of entries of `Bodies::points` in use.
    const POINTS: usize;
    /// Number of entries of `Bodies::rotors` in use.
    const ROTORS: usize;
    /// Index of the payload in `Bodies::points` (wind acts on it).
    const PAYLOAD: usize;

    /// Check every parameter; the error names the field.
    fn validate(&self) -> Result<(), ParamError>;
    /// Masses of the points, kg.
    fn point_masses(&self) -> [f64; MAX_POINTS];
    /// Principal moments of inertia of the rotors in their own frames, kg·m².
    fn rotor_inertias(&self) -> [Vector3<f64>; MAX_ROTORS] {
        [Vector3::zeros(); MAX_ROTORS]
    }
    /// Gravitational acceleration, m/s².
    fn gravity(&self) -> f64;
    /// Current payload mass, kg.
    fn payload_mass(&self) -> f64;
    /// Change the payload mass (loading, the +10 % cases).
    fn set_payload_mass(&mut self, kg: f64) -> Result<(), ParamError>;

    /// Positions and orientations of the bodies in the vessel frame.
    fn kinematics<S: DualNum<f64> + Copy>(&self, q: &SVector<S, N>, out: &mut Bodies<S>);

    /// Generalised forces of the actuators: `τ = E(q) u + e0(q)`. Returns
    /// `E` (its first `ACTUATORS.len()` columns are used) and `e0`. The
    /// default maps actuator `k` onto coordinate `k`.
    fn input_map<S: DualNum<f64> + Copy>(
        &self,
        _q: &SVector<S, N>,
        _vessel_pose: &[S; 6],
    ) -> (SMatrix<S, N, N>, SVector<S, N>) {
        let mut e = SMatrix::<S, N, N>::from_element(S::zero());
        for k in 0..Self::ACTUATORS.len() {
            e[(k, k)] = S::one();
        }
        (e, SVector::from_element(S::zero()))
    }
}

/// The largest magnitude a parameter in the unit of `field` may have (by
/// the unit suffix of its name, an index like `[0]` ignored), and the
/// unit. Far beyond any crane afloat — the largest crane vessels lift
/// 20,000 t (2·10⁷ kg) with booms of about 150 m — and small enough that
/// no product in the equations of motion comes near overflow: a mass of
/// 10³⁰⁸ kg is refused, not turned into an infinite state.
pub fn magnitude_limit(field: &str) -> (f64, &'static str) {
    let name = field.split('[').next().unwrap_or(field);
    if name.ends_with("_kg_m2") {
        (1e14, "kg m²") // 10⁸ kg at 1 km
    } else if name.ends_with("_kg") {
        (1e8, "kg")
    } else if name.ends_with("_m_s2") {
        (100.0, "m/s²")
    } else if name.ends_with("_m") {
        (1e4, "m")
    } else if name.ends_with("_n") {
        (1e10, "N") // 10⁸ kg at 100 m/s²
    } else {
        (1e12, "")
    }
}

/// `v` within [`magnitude_limit`] of `field`.
pub(crate) fn within_limit(field: &str, v: f64) -> Result<(), ParamError> {
    let (limit, unit) = magnitude_limit(field);
    if v.abs() <= limit {
        Ok(())
    } else {
        let unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        Err(ParamError::new(
            field.to_string(),
            format!("must be at most {limit:e}{unit} in magnitude, got {v:?}"),
        ))
    }
}

pub(crate) fn positive(field: &'static str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() && v > 0.0 {
        within_limit(field, v)
    } else {
        Err(ParamError::new(
            field,
            format!("must be a positive finite number, got {v}"),
        ))
    }
}

pub(crate) fn non_negative(field: &'static str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() && v >= 0.0 {
        within_limit(field, v)
    } else {
        Err(ParamError::new(
            field,
            format!("must be a non-negative finite number, got {v}"),
        ))
    }
}

pub(crate) fn finite(field: &'static str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() {
        within_limit(field, v)
    } else {
        Err(ParamError::new(
            field,
            format!("must be a finite number, got {v}"),
        ))
    }
}

/// Rotation about the vessel-frame `z` axis (slew).
pub(crate) fn rot_z<S: DualNum<f64> + Copy>(a: S) -> Matrix3<S> {
    let (s, c) = a.sin_cos();
    let (o, z) = (S::one(), S::zero());
    Matrix3::new(c, -s, z, s, c, z, z, z, o)
}

pub(crate) fn v3<S: Copy>(x: S, y: S, z: S) -> Vector3<S> {
    Vector3::new(x, y, z)
}
