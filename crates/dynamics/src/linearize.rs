//! Linearisation of `ẋ = f(x, u, d)`, `x = [q; q̇]`, about an operating
//! point, with exact Jacobians (forward-mode dual numbers through the whole
//! right-hand side, mass-matrix solve included).
//!
//! Two forms:
//! - [`jacobian`]: `ẋ ≈ f0 + A (x − x0) + B (u − u0) + D d` — the Taylor
//!   form the thesis uses for the 2-D gantry (3.9) about an equilibrium.
//! - [`teixeira_zak`]: the method of [134] (Teixeira & Żak, 1999) used in
//!   Sec. 3.4.1 when `x0` is not an equilibrium: constant `A`, `B` with
//!   `F(x) + G(x) u ≈ A x + B u` near `x0`, in absolute coordinates, where
//!   `A = ∇F(x0) + (F(x0) − ∇F(x0) x0) x0ᵀ / ‖x0‖²`, `B = G(x0)`, `D = H(x0)`;
//!   `A x0 = F(x0)` holds exactly.
//!
//! Coulomb friction is not linearised: as in the thesis it belongs to the
//! disturbance `ω`. Viscous friction is part of `A`.

use nalgebra::{DMatrix, DVector, SVector};
use num_dual::Dual64;

use crate::error::StepError;
use crate::model::CraneModel;
use crate::plant::{vessel_arrays, External, Plant};
use crate::vessel::VesselState;

/// Where to linearise.
#[derive(Debug, Clone, PartialEq)]
pub struct OperatingPoint<const N: usize> {
    pub q: [f64; N],
    pub qd: [f64; N],
    /// Actuator inputs, one per actuator.
    pub u: Vec<f64>,
    pub vessel: VesselState,
    pub wind_velocity_m_s: [f64; 2],
}

/// A linear model. Matrices are row-major `nalgebra` matrices of sizes
/// `2N × 2N`, `2N × m`, `2N × N`.
#[derive(Debug, Clone, PartialEq)]
pub struct Linearization {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub d: DMatrix<f64>,
    /// `f(x0, u0, 0)`: zero at an equilibrium.
    pub f0: DVector<f64>,
}

/// `(q̇, q̈)` values and their derivatives along the seeded direction.
type Directional<const N: usize> = (
    SVector<f64, N>,
    SVector<f64, N>,
    SVector<f64, N>,
    SVector<f64, N>,
);

/// Evaluates `f` with one dual direction seeded: `k < 2N` a state, then the
/// inputs, then the disturbances.
fn directional<M: CraneModel<N>, const N: usize>(
    plant: &Plant<M, N>,
    op: &OperatingPoint<N>,
    vessel: &[[f64; 6]; 3],
    k: Option<usize>,
) -> Result<Directional<N>, StepError> {
    let m = plant.inputs();
    let seed = |idx: usize, v: f64| {
        if k == Some(idx) {
            Dual64::from_re(v).derivative()
        } else {
            Dual64::from_re(v)
        }
    };
    let q: SVector<Dual64, N> = SVector::from_fn(|i, _| seed(i, op.q[i]));
    let qd: SVector<Dual64, N> = SVector::from_fn(|i, _| seed(N + i, op.qd[i]));
    let u: Vec<Dual64> = (0..m).map(|i| seed(2 * N + i, op.u[i])).collect();
    let d: SVector<Dual64, N> = SVector::from_fn(|i, _| seed(2 * N + m + i, 0.0));
    let vd = vessel.map(|row| row.map(Dual64::from_re));
    let ext = External {
        vessel: vd,
        disturbance: d,
        wind_velocity_m_s: op.wind_velocity_m_s,
    };
    let qdd = plant
        .acceleration_generic(&q, &qd, &u, &ext, false)
        .ok_or(StepError::SingularMassMatrix { t: 0.0 })?;
    Ok((
        qd.map(|x| x.re),
        qdd.map(|x| x.re),
        qd.map(|x| x.eps),
        qdd.map(|x| x.eps),
    ))
}

fn check<M: CraneModel<N>, const N: usize>(
    plant: &Plant<M, N>,
    op: &OperatingPoint<N>,
) -> Result<[[f64; 6]; 3], StepError> {
    let q = SVector::from(op.q);
    let qd = SVector::from(op.qd);
    plant.check_state(0.0, &q, &qd)?;
    if op.u.len() != plant.inputs() || !op.u.iter().all(|v| v.is_finite()) {
        return Err(StepError::NonFinite {
            t: 0.0,
            quantity: "input",
        });
    }
    let v = plant.effective_vessel(0.0, &op.vessel)?;
    Ok(vessel_arrays(&v))
}

/// Exact Jacobians `A = ∂f/∂x`, `B = ∂f/∂u`, `D = ∂f/∂d` at the operating point.
pub fn jacobian<M: CraneModel<N>, const N: usize>(
    plant: &Plant<M, N>,
    op: &OperatingPoint<N>,
) -> Result<Linearization, StepError> {
    let vessel = check(plant, op)?;
    let m = plant.inputs();
    let n2 = 2 * N;
    let mut a = DMatrix::zeros(n2, n2);
    let mut b = DMatrix::zeros(n2, m);
    let mut d = DMatrix::zeros(n2, N);
    let (qd0, qdd0, _, _) = directional(plant, op, &vessel, None)?;
    let f0 = DVector::from_iterator(n2, qd0.iter().chain(qdd0.iter()).copied());
    for k in 0..(n2 + m + N) {
        let (_, _, dq, dqdd) = directional(plant, op, &vessel, Some(k))?;
        let col = dq.iter().chain(dqdd.iter()).copied();
        for (r, v) in col.enumerate() {
            if k < n2 {
                a[(r, k)] = v;
            } else if k < n2 + m {
                b[(r, k - n2)] = v;
            } else {
                d[(r, k - n2 - m)] = v;
            }
        }
    }
    if !(a
        .iter()
        .chain(b.iter())
        .chain(d.iter())
        .all(|v| v.is_finite()))
    {
        return Err(StepError::NonFinite {
            t: 0.0,
            quantity: "linearisation",
        });
    }
    Ok(Linearization { a, b, d, f0 })
}

/// The linear approximation of [134] about a point that need not be an
/// equilibrium. The drift `F` is `f` at `u = 0`, so `op.u` is ignored for
/// `A` (it is used nowhere: `B = G(x0)` does not depend on `u` for these
/// input-affine models). Fails if `x0 = 0`.
pub fn teixeira_zak<M: CraneModel<N>, const N: usize>(
    plant: &Plant<M, N>,
    op: &OperatingPoint<N>,
) -> Result<Linearization, StepError> {
    let drift_op = OperatingPoint {
        u: vec![0.0; plant.inputs()],
        ..op.clone()
    };
    let lin = jacobian(plant, &drift_op)?;
    let x0 = DVector::from_iterator(2 * N, op.q.iter().chain(op.qd.iter()).copied());
    let n2 = x0.norm_squared();
    if n2 == 0.0 {
        return Err(StepError::NonFinite {
            t: 0.0,
            quantity: "operating point (x0 = 0 has no Teixeira-Zak approximation)",
        });
    }
    let residual = &lin.f0 - &lin.a * &x0;
    let a = &lin.a + residual * x0.transpose() / n2;
    Ok(Linearization {
        a,
        b: lin.b,
        d: lin.d,
        f0: lin.f0,
    })
}
