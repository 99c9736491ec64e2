//! The sampled linear-quadratic controller on the reduced plant with the loop's delay taken
//! in, weights in physical units, as `rotchain.control.lqr`: a mean node deviation of
//! `node` m, a top `top` m off its point sideways or `vertical` m above or below it, or an
//! acceleration of `acceleration` m/s^2 each cost one unit; the gain acts on
//! `[r_k, u_{k-1} .. u_{k-d-1}]`.

use crate::control::controllability::check_reachable;
use crate::control::plant::Plant;
use crate::control::reduction::{reduce, Modes, Reduced};
use crate::control::sampled::{sampled, Sampling};
use crate::error::{check_open, Result};
use crate::numerics::riccati::dare;
use faer::linalg::solvers::Solve;
use faer::{Mat, Scale};

/// What the cost weighs (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights {
    pub node: f64,
    pub top: f64,
    pub acceleration: f64,
    pub vertical: f64,
}

impl Weights {
    /// Checked: each weight positive and finite.
    pub fn new(node: f64, top: f64, acceleration: f64, vertical: f64) -> Result<Weights> {
        check_open("node", node, 0.0, f64::INFINITY)?;
        check_open("top", top, 0.0, f64::INFINITY)?;
        check_open("acceleration", acceleration, 0.0, f64::INFINITY)?;
        check_open("vertical", vertical, 0.0, f64::INFINITY)?;
        Ok(Weights { node, top, acceleration, vertical })
    }

    /// `(Q, R)` over the reduced state and the input.
    fn matrices(&self, reduced: &Reduced, nodes: usize) -> (Mat<f64>, Mat<f64>) {
        let k = reduced.states() - 6;
        let c = reduced.lift.as_ref().submatrix(0, 0, 3 * nodes, reduced.states());
        let mut q = c.transpose() * c * Scale(1.0 / (nodes as f64 * self.node * self.node));
        for (i, scale) in [self.top, self.top, self.vertical].into_iter().enumerate() {
            q[(k + i, k + i)] += 1.0 / (scale * scale);
        }
        let q = (&q + q.transpose()) * Scale(0.5);
        (q, Mat::<f64>::identity(3, 3) * Scale(1.0 / (self.acceleration * self.acceleration)))
    }
}

/// The controller: `u_k = -gain [r_k, u_{k-1} ..]` on its reduced plant, and the input
/// gain (s) of the growing mode among its plant's that the top reaches least (infinite
/// where none grows).
pub struct Controller {
    pub gain: Mat<f64>,
    pub reduced: Reduced,
    pub input_gain: f64,
}

/// The fastest modes (1/s) the loop acts on: `1 / (latency + T / 2)`, or twice the fastest
/// growing mode below the spectrum's widest gap where that is faster, never beyond the gap.
pub fn loop_cutoff(modes: &Modes, gap: f64, sampling: &Sampling) -> f64 {
    let growing = modes.values.iter().filter(|z| z.re > 0.0 && z.norm() < gap).map(|z| z.norm()).fold(0.0, f64::max);
    let bandwidth = 1.0 / (sampling.latency + 0.5 * sampling.period());
    gap.min(bandwidth.max(2.0 * growing))
}

/// The sampled LQR holding `plant`'s equilibrium on its modes below the loop's cutoff,
/// refusing a growing mode the top cannot reach.
pub fn design(plant: &Plant, modes: &Modes, gap: f64, weights: &Weights, sampling: &Sampling) -> Result<Controller> {
    let reduced = reduce(plant, modes, loop_cutoff(modes, gap, sampling))?;
    let input_gain = check_reachable(plant, modes, reduced.cutoff)?;
    let (phi, gamma) = sampled(&reduced.a, &reduced.b, sampling);
    let (q, r) = weights.matrices(&reduced, (plant.a.nrows() - 6) / 6);
    let t = sampling.period();
    let mut qd = Mat::<f64>::zeros(phi.nrows(), phi.nrows());
    qd.as_mut().submatrix_mut(0, 0, q.nrows(), q.nrows()).copy_from(&q * Scale(t));
    let rt = &r * Scale(t);
    let p = dare(&phi, &gamma, &qd, &rt)?;
    let gain = (&rt + gamma.transpose() * &p * &gamma).partial_piv_lu().solve(gamma.transpose() * &p * &phi);
    Ok(Controller { gain, reduced, input_gain })
}
