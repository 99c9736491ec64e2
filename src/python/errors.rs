//! How Rust's outcomes reach Python: [`Error`] as `ValueError` (bad input) or
//! `rotchain.ConvergenceError` (a solver gave up), a panic as `RuntimeError`, never across
//! the boundary; and the threads a call runs on.

use crate::error::{check_count, Error, Result};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Most threads a call may ask for.
pub const MAX_THREADS: usize = 4096;

pyo3::create_exception!(
    rotchain,
    ConvergenceError,
    PyRuntimeError,
    "A numerical method of rotchain did not converge; the message says which and where."
);

pub fn to_py(e: Error) -> PyErr {
    match e {
        Error::InvalidParameter { .. } | Error::UnknownName { .. } => PyValueError::new_err(e.to_string()),
        Error::NotConverged(_) => ConvergenceError::new_err(e.to_string()),
    }
}

/// A `RuntimeError` for what should not happen, asking for a report.
pub fn internal(what: impl std::fmt::Display) -> PyErr {
    PyRuntimeError::new_err(format!("internal error in rotchain (please report): {what}"))
}

/// Runs `f` without the GIL; errors become Python exceptions and a panic a RuntimeError.
pub fn compute<T: Send>(py: Python<'_>, f: impl FnOnce() -> Result<T> + Send) -> PyResult<T> {
    match py.detach(|| catch_unwind(AssertUnwindSafe(f))) {
        Ok(r) => r.map_err(to_py),
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            Err(internal(what))
        }
    }
}

/// Runs `f` on a rayon pool of `threads` threads (`None`: the global pool).
pub fn on_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> Result<T> + Send) -> Result<T> {
    match threads {
        None => f(),
        Some(n) => {
            check_count("threads", n, 1, MAX_THREADS)?;
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| Error::NotConverged(format!("could not start {n} threads: {e}")))?;
            pool.install(f)
        }
    }
}
