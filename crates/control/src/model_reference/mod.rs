//! Model-reference sliding-mode control on a linear model, chapter 5.
//!
//! The plant is linearised about an operating point (the engine's exact
//! Jacobian for an equilibrium, Sec. 3.3.1, or the Teixeira-Żak
//! approximation [134] about a non-equilibrium point, Sec. 3.4.1), giving
//! `ẋ = A x + B u + D ω` (5.1). A reference model `ẋ_d = A_d x_d + B_d r_d`
//! (5.2) is matched to it by `B K = A_d − A`, `B N = B_d` (5.3).
//!
//! The thesis does not say how it chose `A_d`. Its printed `K` (Sec. 5.3.4
//! and 5.4.3) reads as the rule implemented here: `K` cancels every state
//! term of the *actuated* coordinates' accelerations, `K = −(E B)⁻¹ E A`
//! with `E` selecting the actuated acceleration rows, so that in the
//! reference model the actuated coordinates are pure double integrators
//! and the unactuated swing keeps its own (pendulum) dynamics. For the 2-D
//! gantry this gives `K = [0 0 −m_p g K_cy 0 −K_cθ/L; 0 0 0 0 K_cl 0]`:
//! the printed `−1.962e5` (= −m_p g), `600` (K_cy) and `200` (K_cl)
//! (docs/control.md compares every entry).
//!
//! The sliding surfaces of [`lqr_surface`] (Sec. 5.3) and [`lmi_surface`]
//! (Sec. 5.4) share one law, [`law::LinearSlidingMode`].

pub mod law;
pub mod lmi_surface;
pub mod lqr_surface;

use cranetwin_dynamics::linearize::{jacobian, teixeira_zak, OperatingPoint};
use cranetwin_dynamics::{CraneModel, Plant, StepError, VesselState};
use nalgebra::{DMatrix, DVector, SVector};
use thiserror::Error;

use crate::controller::ControlError;
pub(crate) use crate::design::abscissa;
use crate::design::{LyapunovError, RiccatiError};
use crate::nominal::gravity_feedforward;

/// How the nonlinear model becomes `ẋ = A x + B u`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinearisationMethod {
    /// Exact Jacobian about an equilibrium `(q0, 0)` held by the gravity
    /// input `u0`; `x = [q − q0; q̇]`, the applied input is `u0 + u`
    /// (Sec. 3.3.1).
    Taylor,
    /// Teixeira-Żak about `(q0, 0)`, which need not be an equilibrium;
    /// absolute coordinates `x = [q; q̇]`, the applied input is `u`
    /// (Sec. 3.4.1).
    TeixeiraZak,
}

/// The input gain `N` of the reference model, `B_d = B N`.
#[derive(Debug, Clone, PartialEq)]
pub enum ReferenceInputGain {
    /// `N = I` (Sec. 5.3.4).
    Identity,
    /// `N = E B`, the actuated rows of `B` (the printed `N` of Sec. 5.4.3).
    ActuatedRows,
    /// Any `m × m` matrix.
    Matrix(DMatrix<f64>),
}

/// Why a chapter-5 controller could not be designed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DesignError {
    #[error("operating point: {0}")]
    Linearisation(#[from] StepError),
    #[error("operating point: {0}")]
    Control(#[from] ControlError),
    #[error("{what}: expected {expected}, got {got}")]
    Shape {
        what: &'static str,
        expected: String,
        got: String,
    },
    #[error("{0} is singular")]
    Singular(&'static str),
    #[error(transparent)]
    Riccati(#[from] RiccatiError),
    #[error(transparent)]
    Lyapunov(#[from] LyapunovError),
    #[error("{what} is not negative definite (largest eigenvalue {largest})")]
    NotNegativeDefinite { what: &'static str, largest: f64 },
    #[error("{what} is not Hurwitz (spectral abscissa {abscissa})")]
    NotHurwitz { what: &'static str, abscissa: f64 },
    #[error("{0} must be finite and positive")]
    NotPositive(&'static str),
}

/// The linear model of the plant and its matched reference model.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceModel {
    pub method: LinearisationMethod,
    /// `A`, `B`, `D` of (5.1), `2n × 2n`, `2n × m`, `2n × n`.
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub d: DMatrix<f64>,
    /// `K` (`m × 2n`) and `N` (`m × m`) of (5.3).
    pub k: DMatrix<f64>,
    pub n: DMatrix<f64>,
    /// `A_d = A + B K`, `B_d = B N`.
    pub a_d: DMatrix<f64>,
    pub b_d: DMatrix<f64>,
    /// Subtracted from `q` to form `x` (zero for Teixeira-Żak).
    pub q_offset: DVector<f64>,
    /// Added to the law's `u` to form the actuator input (zero for
    /// Teixeira-Żak).
    pub u_offset: DVector<f64>,
}

impl ReferenceModel {
    /// Linearises `model` (the controller's nominal model, still vessel,
    /// no wind) about `(q0, 0)` and matches the reference model.
    pub fn design<M: CraneModel<N>, const N: usize>(
        model: &Plant<M, N>,
        q0: &SVector<f64, N>,
        method: LinearisationMethod,
        input_gain: ReferenceInputGain,
    ) -> Result<Self, DesignError> {
        let m = M::ACTUATORS.len();
        let u0 = match method {
            LinearisationMethod::Taylor => gravity_feedforward(model, 0.0, q0)?,
            LinearisationMethod::TeixeiraZak => DVector::zeros(m),
        };
        let op = OperatingPoint {
            q: (*q0).into(),
            qd: [0.0; N],
            u: u0.iter().copied().collect(),
            vessel: VesselState::STILL,
            wind_velocity_m_s: [0.0; 2],
        };
        let lin = match method {
            LinearisationMethod::Taylor => jacobian(model, &op)?,
            LinearisationMethod::TeixeiraZak => teixeira_zak(model, &op)?,
        };
        let actuated: Vec<usize> = (0..N)
            .filter(|i| M::COORDINATES[*i].actuated)
            .map(|i| N + i)
            .collect();
        if actuated.len() != m {
            return Err(DesignError::Shape {
                what: "actuated coordinates",
                expected: format!("{m} (one per actuator)"),
                got: actuated.len().to_string(),
            });
        }
        let eb = lin.b.select_rows(actuated.iter());
        let ea = lin.a.select_rows(actuated.iter());
        let eb_lu = eb.clone().lu();
        let k = -eb_lu
            .solve(&ea)
            .ok_or(DesignError::Singular("E B (the actuated rows of B)"))?;
        let n = match input_gain {
            ReferenceInputGain::Identity => DMatrix::identity(m, m),
            ReferenceInputGain::ActuatedRows => eb.clone(),
            ReferenceInputGain::Matrix(n) => {
                if n.shape() != (m, m) || !n.iter().all(|v| v.is_finite()) {
                    return Err(DesignError::Shape {
                        what: "N",
                        expected: format!("finite {m}×{m}"),
                        got: format!("{}×{}", n.nrows(), n.ncols()),
                    });
                }
                n
            }
        };
        let a_d = &lin.a + &lin.b * &k;
        let b_d = &lin.b * &n;
        let q_offset = match method {
            LinearisationMethod::Taylor => DVector::from_column_slice(q0.as_slice()),
            LinearisationMethod::TeixeiraZak => DVector::zeros(N),
        };
        Ok(Self {
            method,
            a: lin.a,
            b: lin.b,
            d: lin.d,
            k,
            n,
            a_d,
            b_d,
            q_offset,
            u_offset: u0,
        })
    }

    /// States `2n`.
    pub fn states(&self) -> usize {
        self.a.nrows()
    }

    /// Inputs `m`.
    pub fn inputs(&self) -> usize {
        self.b.ncols()
    }
}

/// Largest eigenvalue of a symmetric matrix.
pub(crate) fn largest_symmetric_eigenvalue(m: &DMatrix<f64>) -> f64 {
    let sym = (m + m.transpose()) * 0.5;
    sym.symmetric_eigenvalues()
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The spectral norm (largest singular value).
pub(crate) fn spectral_norm(m: &DMatrix<f64>) -> f64 {
    m.singular_values().iter().copied().fold(0.0, f64::max)
}

/// The motion a surface `S x_e = 0` leaves, for the linear reference
/// model: with the equivalent control, `ẋ = (I − B (S B)⁻¹ S) A_d x` on
/// the null space of `S`. Returns that `(2n − m) × (2n − m)` matrix in an
/// orthonormal basis of the null space — valid for any `S` (designed or
/// printed), regular form or not.
pub fn sliding_motion(rm: &ReferenceModel, s: &DMatrix<f64>) -> Result<DMatrix<f64>, DesignError> {
    let n = rm.states();
    let m = rm.inputs();
    let lambda_inv = (s * &rm.b)
        .try_inverse()
        .ok_or(DesignError::Singular("Λ = S B"))?;
    let projector = DMatrix::<f64>::identity(n, n) - &rm.b * lambda_inv * s;
    // Orthonormal basis of null(S) = the complement of range(Sᵀ): the
    // first 2n − m rows of the regular-form transform of Sᵀ.
    let basis = lqr_surface::regular_form_transform(&s.transpose())
        .rows(0, n - m)
        .transpose();
    Ok(basis.transpose() * projector * &rm.a_d * &basis)
}

/// Eigenvalues of the sliding motion, sorted by real part (largest first).
pub fn sliding_eigenvalues(
    rm: &ReferenceModel,
    s: &DMatrix<f64>,
) -> Result<Vec<nalgebra::Complex<f64>>, DesignError> {
    let a = sliding_motion(rm, s)?;
    let mut e = crate::design::eigenvalues(&a).ok_or(DesignError::Singular(
        "the sliding motion (its eigenvalues did not converge)",
    ))?;
    e.sort_by(|a, b| b.re.total_cmp(&a.re).then(b.im.total_cmp(&a.im)));
    Ok(e)
}
