//! Numerical building blocks without physics: the Runge-Kutta integrators, the banded
//! linear solver, seeded random numbers, the matrix exponential and the Riccati equation.

pub(crate) mod band_lu;
mod dop853;
pub(crate) mod dopri5;
pub(crate) mod expm;
pub(crate) mod ode;
pub(crate) mod random;
pub(crate) mod riccati;
