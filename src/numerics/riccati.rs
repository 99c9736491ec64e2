//! The discrete algebraic Riccati equation by the structure-preserving doubling algorithm
//! (Chu, Fan, Lin, Linear Algebra Appl. 396, 2005): quadratic convergence to the
//! stabilising solution, without the ordered generalised Schur form a Schur method needs,
//! and with `a` allowed singular (the delay's buffer makes it so).

use crate::error::{Error, Result};
use faer::linalg::solvers::Solve;
use faer::Mat;

/// The doubling steps allowed: convergence goes as `rho^(2^k)`, `rho` the closed loop's
/// spectral radius, so 60 steps reach double precision for any `rho < 1 - 1e-16`.
const STEPS: usize = 60;
/// The relative change of the solution at which it has converged.
const TOLERANCE: f64 = 1e-13;

/// The stabilising `P` of `P = a' P a - a' P b (r + b' P b)^-1 b' P a + q`, with `q`
/// symmetric positive semi-definite and `r` positive definite. Fails when the doubling
/// does not converge (no stabilising solution: a mode on or outside the unit circle that
/// `b` does not reach or `q` does not see).
pub fn dare(a: &Mat<f64>, b: &Mat<f64>, q: &Mat<f64>, r: &Mat<f64>) -> Result<Mat<f64>> {
    let n = a.nrows();
    let id = Mat::<f64>::identity(n, n);
    let mut ak = a.clone();
    let mut g = b * r.partial_piv_lu().solve(b.transpose());
    let mut h = q.clone();
    for _ in 0..STEPS {
        let w = (&id + &g * &h).partial_piv_lu();
        let (wa, wg) = (w.solve(&ak), w.solve(&g));
        let h_next = &h + ak.transpose() * &h * &wa;
        g = &g + &ak * &wg * ak.transpose();
        ak = &ak * &wa;
        let change = (&h_next - &h).norm_l2();
        h = h_next;
        if !change.is_finite() {
            break;
        }
        if change <= TOLERANCE * h.norm_l2() {
            return Ok((&h + h.transpose()) * faer::Scale(0.5));
        }
    }
    Err(Error::NotConverged(format!("Riccati equation of order {n}: the doubling did not settle in {STEPS} steps (no stabilising solution)")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solution_satisfies_the_equation_for_an_unstable_plant() {
        // A sampled double integrator with an unstable mode beside it.
        let t = 0.01;
        let a = Mat::from_fn(3, 3, |i, j| match (i, j) { (0, 0) | (1, 1) => 1.0, (0, 1) => t, (2, 2) => 1.05, _ => 0.0 });
        let b = Mat::from_fn(3, 1, |i, _| [0.5 * t * t, t, 0.2][i]);
        let q = Mat::from_fn(3, 3, |i, j| if i == j { [1.0, 0.1, 2.0][i] } else { 0.0 });
        let r = Mat::from_fn(1, 1, |_, _| 0.3);
        let p = dare(&a, &b, &q, &r).unwrap();
        let bpb = &r + b.transpose() * &p * &b;
        let k = bpb.partial_piv_lu().solve(b.transpose() * &p * &a);
        let residual = a.transpose() * &p * &a - a.transpose() * &p * &b * &k + &q - &p;
        assert!(residual.norm_l2() < 1e-9 * p.norm_l2(), "{}", residual.norm_l2());
        let closed = &a - &b * &k;
        let radius = closed.eigenvalues().unwrap().iter().map(|z| z.norm()).fold(0.0, f64::max);
        assert!(radius < 1.0, "{radius}");
    }

    #[test]
    fn an_unreachable_unstable_mode_is_reported() {
        let a = Mat::from_fn(2, 2, |i, j| if i == j { [1.1, 0.5][i] } else { 0.0 });
        let b = Mat::from_fn(2, 1, |i, _| [0.0, 1.0][i]);
        let q = Mat::<f64>::identity(2, 2);
        let r = Mat::<f64>::identity(1, 1);
        assert!(matches!(dare(&a, &b, &q, &r), Err(Error::NotConverged(_))));
    }
}
