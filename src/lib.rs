//! # rotchain
//!
//! Steady shapes, stability and manipulation planning of a chain rotating about a vertical
//! axis with its bottom end fixed on that axis. Symbols and conventions follow the
//! project's model page (`docs/model.md`): the configuration cube `(Lbar, Tbar, c)`, the
//! controls `(r, omega, h)`.
//!
//! ```
//! use rotchain::{Chain, Tolerance};
//! let chain = Chain::default(); // the paper's 0.5 m chain
//! let p = chain.point(17.0, 0.3, 0.4).unwrap();
//! let q = chain.forward(&p, &Tolerance::default()).unwrap();
//! assert!(q.h > 0.0 && q.h < chain.length);
//! ```

pub mod banded;
pub mod chain;
pub mod continuation;
pub mod dynamics;
pub mod ensemble;
mod dop853;
pub mod dopri5;
pub mod drive;
pub mod error;
pub mod grid;
pub mod inverse;
pub mod jacobian;
pub mod legs;
pub mod lumped;
pub mod names;
pub mod rods;
pub mod saddle;
pub mod ode;
pub mod shape;
pub mod shooting;
pub mod simulation;
pub mod steady;
pub mod spectrum;
pub mod stability;
pub mod sweep;

#[cfg(feature = "python")]
mod python;

pub use chain::{Chain, Controls};
pub use error::{Error, Result};
pub use ode::Tolerance;
pub use shape::{FixedEnd, Point};
