//! Controller design maths. Every routine states its equation, its
//! preconditions and each way it fails; its tests put the solution back
//! into the equation.

mod lyapunov;
mod riccati;

pub use lyapunov::{lyapunov, LyapunovError};
pub(crate) use riccati::abscissa;
pub use riccati::{care, eigenvalues, CareSolution, RiccatiError};
