//! Integrators for the second-order systems `q̈ = f(t, q, q̇)`.
//!
//! [`Rk4`] is the twin's fixed-step integrator (classical fourth order,
//! default 1 ms). [`DormandPrince45`] is an adaptive embedded 5(4) pair
//! with error control for offline accuracy. Both advance a [`State`] and
//! leave it unchanged when a stage fails.

mod dopri;
mod rk4;

pub use dopri::{AdaptiveOptions, AdaptiveStats, DormandPrince45};
pub use rk4::Rk4;

use nalgebra::SVector;

use crate::error::StepError;

/// Positions and velocities of the generalised coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State<const N: usize> {
    pub q: SVector<f64, N>,
    pub qd: SVector<f64, N>,
}

impl<const N: usize> State<N> {
    pub fn new(q: [f64; N], qd: [f64; N]) -> Self {
        Self {
            q: SVector::from(q),
            qd: SVector::from(qd),
        }
    }
}

/// A second-order ODE: given time and state, write `q̈`.
pub trait SecondOrderSystem<const N: usize> {
    fn acceleration(
        &mut self,
        t: f64,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>, StepError>;
}

impl<const N: usize, F> SecondOrderSystem<N> for F
where
    F: FnMut(f64, &SVector<f64, N>, &SVector<f64, N>) -> Result<SVector<f64, N>, StepError>,
{
    fn acceleration(
        &mut self,
        t: f64,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>, StepError> {
        self(t, q, qd)
    }
}
