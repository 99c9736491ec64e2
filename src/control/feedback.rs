//! The loop closed: the plant, the controller and the estimator connected, and its spectrum
//! sampled and delayed, as `rotchain.control.feedback`. At sample `k` the estimator holds
//! `r_k`, the controller commands `u_k = -K [r_k, b_k]` from it, `b_k` the commands on
//! their way, and the frame of sample `k` corrects the estimate for `k + 1`. The combined
//! state is `[x_k, b_k, e_k]` with `e_k = r_k - P x_k` the estimate's error (`P` takes the
//! plant's state to the estimator's coordinates): where the estimator's model is the plant
//! checked, the error evolves by itself and the spectrum splits into the controller's and
//! the estimator's, each computed alone. Computed whole, every mode the loop leaves alone
//! would appear twice, in the chain and in its estimate, and such a pair's eigenvalues are
//! sensitive to rounding as its square root: about 1e-5 1/s of growth.
//!
//! The loop is checked on the full plant, or on a reduced one: the modes below the
//! estimator's cutoff or [`CHECKED_NYQUISTS`] times the sampling's Nyquist frequency,
//! whichever is higher, the faster ones following the rest quasi-statically. Those are the
//! stiff links' axial modes, which the loop neither sees (they lie beyond the filter's
//! modes, aliased many times over) nor pushes at their frequencies (its held commands reach
//! them through their static response), so they keep their open-loop decay, the open-loop
//! verdict's. Their real parts are not resolved in double precision anyway: at `|lambda|`
//! of 2.6e5 1/s (20 links), rounding of the chain's matrix, whose norm is `|lambda|^2`,
//! moves them by about 1e-5 1/s either way, so that a check on the full plant is
//! uncertain by as much wherever the loop's own modes decay more slowly than that.

use crate::control::kalman::Estimator;
use crate::control::lqr::Controller;
use crate::control::plant::Plant;
use crate::control::reduction::{reduce, Modes};
use crate::control::sampled::{growth, sampled, Sampling};
use crate::error::Result;
use faer::Mat;

/// The reduced check keeps the modes below this many Nyquist frequencies `pi rate`.
pub const CHECKED_NYQUISTS: f64 = 4.0;

/// The plant a loop is checked on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Check {
    /// Every mode of the lumped chain.
    Full,
    /// The modes below the estimator's cutoff or [`CHECKED_NYQUISTS`] Nyquist frequencies.
    Reduced,
}

/// The plant a loop is checked on: `d x/dt = a x + b u`, measured through `rows`, and the
/// map `to_estimate` of its state to the estimator's coordinates.
struct Truth {
    a: Mat<f64>,
    b: Mat<f64>,
    rows: Mat<f64>,
    to_estimate: Mat<f64>,
}

/// A controller fed by an estimator, on the plant both were designed for.
pub struct Loop {
    pub controller: Controller,
    pub estimator: Estimator,
    pub sampling: Sampling,
    truth: Truth,
}

impl Loop {
    /// The loop of `controller` and `estimator` on `plant` (whose modes are `modes`),
    /// checked as `check` says.
    pub fn new(plant: &Plant, modes: &Modes, controller: Controller, estimator: Estimator, sampling: Sampling, check: Check) -> Result<Loop> {
        let e = &estimator.reduced;
        let cutoff = e.cutoff.max(CHECKED_NYQUISTS * std::f64::consts::PI * sampling.rate);
        let left_out = modes.values.iter().any(|z| z.norm() >= cutoff);
        let beyond_filter = modes.values.iter().any(|z| z.norm() >= e.cutoff && z.norm() < cutoff);
        let truth = if check == Check::Full || !left_out {
            Truth { a: plant.a.clone(), b: plant.b.clone(), rows: estimator.rows.clone(), to_estimate: e.project.clone() }
        } else if !beyond_filter {
            let k = e.states();
            Truth { a: e.a.clone(), b: e.b.clone(), rows: estimator.c.clone(), to_estimate: Mat::identity(k, k) }
        } else {
            let r = reduce(plant, modes, cutoff)?;
            Truth { rows: &estimator.rows * &r.lift, to_estimate: &e.project * &r.lift, a: r.a, b: r.b }
        };
        Ok(Loop { controller, estimator, sampling, truth })
    }

    /// The loop's map over one period on `[x_k, b_k, r_k]` with the true `latency` (s), as
    /// its blocks `[[xx, xr], [rx, rr]]` (`x` the plant's state with the buffer); a buffer
    /// longer than designed holds commands the controller and the estimator ignore.
    fn blocks(&self, latency: f64) -> [Mat<f64>; 4] {
        let (c, e, truth) = (&self.controller, &self.estimator, &self.truth);
        let (phi, gamma) = sampled(&truth.a, &truth.b, &self.sampling.with_latency(latency));
        let (n, k, kc) = (truth.a.nrows(), e.phi.nrows(), c.reduced.states());
        let size = phi.nrows();
        let k_r = c.gain.as_ref().submatrix(0, 0, 3, kc) * &c.reduced.project * &e.reduced.lift;
        let used = (size - n).min(c.gain.ncols() - kc);
        let mut k_buffer = Mat::<f64>::zeros(3, size - n);
        k_buffer.as_mut().submatrix_mut(0, 0, 3, used).copy_from(c.gain.as_ref().submatrix(0, kc, 3, used));
        let mut xx = phi;
        let pushed = &gamma * &k_buffer;
        let mut buffer_columns = xx.as_mut().submatrix_mut(0, n, size, size - n);
        let less = buffer_columns.to_owned() - &pushed;
        buffer_columns.copy_from(&less);
        let mut rx = Mat::<f64>::zeros(k, size);
        let seen = (size - n).min(e.phi_b.ncols());
        rx.as_mut().submatrix_mut(0, 0, k, n).copy_from(&e.gain * &truth.rows);
        rx.as_mut().submatrix_mut(0, n, k, seen).copy_from(e.phi_b.as_ref().submatrix(0, 0, k, seen));
        let known = rx.as_ref().submatrix(0, n, k, size - n) - &e.gamma * &k_buffer;
        rx.as_mut().submatrix_mut(0, n, k, size - n).copy_from(&known);
        let xr = &gamma * &k_r * faer::Scale(-1.0);
        let rr = &e.phi - &e.gamma * &k_r - &e.gain * &e.c;
        [xx, xr, rx, rr]
    }

    /// [`Loop::blocks`] in the error's coordinates, `[x_k, b_k, e_k]`: `r = P x + e` substituted.
    fn error_blocks(&self, latency: f64) -> [Mat<f64>; 4] {
        let [xx, xr, rx, rr] = self.blocks(latency);
        let (s, k, n) = (xx.nrows(), rr.nrows(), self.truth.a.nrows());
        let mut p = Mat::<f64>::zeros(k, s);
        p.as_mut().submatrix_mut(0, 0, k, n).copy_from(&self.truth.to_estimate);
        let xx_e = &xx + &xr * &p;
        let rx_e = &rx + &rr * &p - &p * &xx_e;
        let rr_e = &rr - &p * &xr;
        [xx_e, xr, rx_e, rr_e]
    }

    /// The loop's largest growth rate (1/s) at `latency`: negative where it holds.
    pub fn growth(&self, latency: f64) -> Result<f64> {
        let [xx, xr, rx, rr] = self.error_blocks(latency);
        let period = self.sampling.period();
        // The error's own dynamics, exactly apart where the estimator models the plant checked.
        let scale = xx.norm_l2() + rr.norm_l2();
        if rx.norm_l2() <= 1e-12 * scale {
            Ok(growth(&xx, period)?.max(growth(&rr, period)?))
        } else {
            growth(&whole(&[xx, xr, rx, rr]), period)
        }
    }
}

/// The matrix of its four blocks `[[xx, xr], [rx, rr]]`.
fn whole([xx, xr, rx, rr]: &[Mat<f64>; 4]) -> Mat<f64> {
    let (s, k) = (xx.nrows(), rr.nrows());
    let mut m = Mat::<f64>::zeros(s + k, s + k);
    for (block, r, c) in [(xx, 0, 0), (xr, 0, s), (rx, s, 0), (rr, s, s)] {
        m.as_mut().submatrix_mut(r, c, block.nrows(), block.ncols()).copy_from(block);
    }
    m
}
