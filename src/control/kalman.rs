//! The estimator: a steady-state Kalman filter of the plant's bending modes (all below the
//! spectrum's widest gap) seen through the markers and the robot's own reading of its top,
//! at the loop's rate with the commands on their way as known inputs, as
//! `rotchain.control.kalman`. Predictor form: the estimate for sample `k + 1` is made at
//! sample `k` from the frame of sample `k`.

use crate::control::plant::Plant;
use crate::control::reduction::{reduce, Modes, Reduced};
use crate::control::sampled::{sampled, Sampling};
use crate::error::{check_open, Result};
use crate::numerics::expm::held;
use crate::numerics::riccati::dare;
use faer::linalg::solvers::Solve;
use faer::{Mat, Scale};

/// What the filter expects of its measurements and of what pushes the chain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Noise {
    /// Each marker coordinate's noise, m (one standard deviation).
    pub markers: f64,
    /// The top's deviation as the robot's joints read it, m.
    pub top: f64,
    /// The random acceleration of every node, m/s^2 per coordinate, held over each period.
    pub disturbance: f64,
}

impl Noise {
    /// Checked: each level positive and finite.
    pub fn new(markers: f64, top: f64, disturbance: f64) -> Result<Noise> {
        check_open("noise", markers, 0.0, f64::INFINITY)?;
        check_open("top_noise", top, 0.0, f64::INFINITY)?;
        check_open("disturbance", disturbance, 0.0, f64::INFINITY)?;
        Ok(Noise { markers, top, disturbance })
    }
}

/// `r_{k+1} = phi r_k + phi_b b_k + gamma u_k + gain (y_k - c r_k)`, `b_k` the commands
/// on their way, `y_k` the measurement over the plant's state through `rows`.
pub struct Estimator {
    pub gain: Mat<f64>,
    pub phi: Mat<f64>,
    pub phi_b: Mat<f64>,
    pub gamma: Mat<f64>,
    pub c: Mat<f64>,
    pub rows: Mat<f64>,
    pub reduced: Reduced,
}

/// The steady-state filter of `plant`'s modes below `gap`, measuring `markers` (rows over
/// the plant's state, as [`crate::control::sensing::marker_rows`]) and the top.
pub fn kalman(plant: &Plant, modes: &Modes, gap: f64, markers: &Mat<f64>, noise: &Noise, sampling: &Sampling) -> Result<Estimator> {
    let reduced = reduce(plant, modes, gap)?;
    let (full, k) = (plant.a.nrows(), reduced.states());
    let n = (full - 6) / 6;
    let (phi_all, gamma_all) = sampled(&reduced.a, &reduced.b, sampling);
    let buffer = phi_all.ncols() - k;
    let mut rows = Mat::<f64>::zeros(markers.nrows() + 3, full);
    rows.as_mut().submatrix_mut(0, 0, markers.nrows(), full).copy_from(markers);
    for a in 0..3 {
        rows[(markers.nrows() + a, 6 * n + a)] = 1.0;
    }
    let c = &rows * &reduced.lift;
    // The nodes' random accelerations and the top's reach the reduced state through its projection.
    let mut pushes = Mat::<f64>::zeros(k, 3 * n + 3);
    pushes.as_mut().submatrix_mut(0, 0, k, 3 * n).copy_from(reduced.project.as_ref().submatrix(0, 3 * n, k, 3 * n));
    pushes.as_mut().submatrix_mut(0, 3 * n, k, 3).copy_from(reduced.project.as_ref().submatrix(0, 6 * n + 3, k, 3));
    let (_, g) = held(&reduced.a, &pushes, sampling.period());
    let w = &g * g.transpose() * Scale(noise.disturbance * noise.disturbance);
    let w = (&w + w.transpose()) * Scale(0.5);
    let v = Mat::from_fn(c.nrows(), c.nrows(), |i, j| match (i == j, i < markers.nrows()) {
        (false, _) => 0.0,
        (true, true) => noise.markers * noise.markers,
        (true, false) => noise.top * noise.top,
    });
    let phi = phi_all.as_ref().submatrix(0, 0, k, k).to_owned();
    let p = dare(&phi.transpose().to_owned(), &c.transpose().to_owned(), &w, &v)?;
    let innovation = &c * &p * c.transpose() + &v;
    let gain = innovation.partial_piv_lu().solve(&c * &p * phi.transpose()).transpose().to_owned();
    let phi_b = phi_all.as_ref().submatrix(0, k, k, buffer).to_owned();
    let gamma = gamma_all.as_ref().submatrix(0, 0, k, 3).to_owned();
    Ok(Estimator { gain, phi, phi_b, gamma, c, rows, reduced })
}
