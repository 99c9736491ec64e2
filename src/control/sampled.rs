//! The plant as a sampled controller sees it: held inputs over each period and a loop
//! delay, exactly (zero-order hold, the delay as a buffer of past commands), as
//! `rotchain.control.sampled`. With `latency = (d + f) T`, `0 <= f < 1`, the period from
//! `kT` holds `u_{k-d-1}` for its first `f T` and `u_{k-d}` for the rest; the discrete
//! state is `[x_k, u_{k-1} .. u_{k-d-1}]`.

use crate::error::{check_non_negative, check_open, Error, Result};
use crate::numerics::expm::held;
use faer::Mat;

/// The loop's sample rate (Hz) and its latency (s), from a frame to the robot acting on it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sampling {
    pub rate: f64,
    pub latency: f64,
}

impl Sampling {
    /// Checked: a positive, finite rate and a non-negative, finite latency.
    pub fn new(rate: f64, latency: f64) -> Result<Sampling> {
        check_open("rate", rate, 0.0, f64::INFINITY)?;
        check_non_negative("latency", latency, false)?;
        Ok(Sampling { rate, latency })
    }

    /// `T = 1 / rate` (s).
    pub fn period(&self) -> f64 {
        1.0 / self.rate
    }

    /// `(d, f)`: the latency as `d` whole periods and a fraction `f` of one.
    pub fn delay(&self) -> (usize, f64) {
        let periods = self.latency / self.period();
        let d = (periods + 1e-12).floor();
        (d as usize, (periods - d).max(0.0))
    }

    /// The same rate at another latency.
    pub fn with_latency(&self, latency: f64) -> Sampling {
        Sampling { rate: self.rate, latency }
    }
}

/// `(Phi, Gamma)` of the sampled, delayed plant: `z_{k+1} = Phi z_k + Gamma u_k` over `z =
/// [x_k, u_{k-1} .. u_{k-d-1}]`.
pub fn sampled(a: &Mat<f64>, b: &Mat<f64>, sampling: &Sampling) -> (Mat<f64>, Mat<f64>) {
    let t = sampling.period();
    let (d, f) = sampling.delay();
    let (n, m) = (a.nrows(), b.ncols());
    let (late, first) = held(a, b, f * t);
    let (rest, then) = held(a, b, (1.0 - f) * t);
    let size = n + m * (d + 1);
    let (mut phi, mut gamma) = (Mat::<f64>::zeros(size, size), Mat::<f64>::zeros(size, m));
    phi.as_mut().submatrix_mut(0, 0, n, n).copy_from(&rest * &late);
    phi.as_mut().submatrix_mut(0, n + m * d, n, m).copy_from(&rest * &first);
    // The command held for the rest of the period: u_{k-d}, the buffer's d-th, or u_k itself.
    if d == 0 {
        gamma.as_mut().submatrix_mut(0, 0, n, m).copy_from(&then);
    } else {
        let mut into = phi.as_mut().submatrix_mut(0, n + m * (d - 1), n, m);
        let sum = into.to_owned() + &then;
        into.copy_from(&sum);
    }
    for i in 0..m {
        gamma[(n + i, i)] = 1.0;
        for j in 1..=d {
            phi[(n + m * j + i, n + m * (j - 1) + i)] = 1.0;
        }
    }
    (phi, gamma)
}

/// `phi` balanced, `D^-1 phi D` with `D` diagonal powers of two that even out each row's
/// and column's size (Parlett and Reinsch, as LAPACK's `gebal`): a loop's states span
/// metres to metres per second over a hundred periods, and without it the eigenvalues of
/// its lightly damped modes lose the digits that tell growth from decay.
fn balanced(phi: &Mat<f64>) -> Mat<f64> {
    let mut m = phi.clone();
    let n = m.nrows();
    // Each sweep at least halves some row's imbalance; forty sweeps reach any double's range.
    for _ in 0..40 {
        let mut changed = false;
        for i in 0..n {
            let c: f64 = (0..n).filter(|&j| j != i).map(|j| m[(j, i)].abs()).sum();
            let r: f64 = (0..n).filter(|&j| j != i).map(|j| m[(i, j)].abs()).sum();
            if !(c > 0.0 && r > 0.0 && c.is_finite() && r.is_finite()) {
                continue;
            }
            // The power of two nearest to sqrt(r / c) evens the two sums out.
            let f = 2f64.powi((0.5 * (r / c).log2()).round() as i32);
            if c * f + r / f < 0.95 * (c + r) {
                changed = true;
                for j in 0..n {
                    m[(i, j)] /= f;
                    m[(j, i)] *= f;
                }
            }
        }
        if !changed {
            break;
        }
    }
    m
}

/// The sampled loop's largest growth rate (1/s): `ln` of its spectral radius per period.
pub fn growth(phi: &Mat<f64>, period: f64) -> Result<f64> {
    if !phi.norm_l2().is_finite() {
        return Err(Error::NotConverged("the sampled loop's map is not finite".into()));
    }
    // nalgebra's Schur form, bounded in its iterations: faer's can cycle without end on
    // some of these loops' matrices.
    let b = balanced(phi);
    let n = b.nrows();
    let m = nalgebra::DMatrix::from_fn(n, n, |i, j| b[(i, j)]);
    let schur = nalgebra::linalg::Schur::try_new(m, f64::EPSILON, 100 * n.max(1));
    let values = schur.ok_or_else(|| Error::NotConverged(format!("the sampled loop's spectrum: no Schur form in {} iterations", 100 * n.max(1))))?.complex_eigenvalues();
    let radius = values.iter().map(|z| z.norm()).fold(0.0, f64::max);
    Ok(if radius > 0.0 { radius.ln() / period } else { f64::NEG_INFINITY })
}
