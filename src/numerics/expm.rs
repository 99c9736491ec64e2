//! The matrix exponential by scaling and squaring with a degree-13 Padé approximant
//! (Higham, SIAM J. Matrix Anal. Appl. 26, 2005), and the maps of a linear system sampled
//! with its input held.

use faer::linalg::solvers::Solve;
use faer::{Mat, Scale};

/// The numerator's coefficients of the degree-13 Padé approximant of `e^x`.
const PADE13: [f64; 14] = [
    64764752532480000.0, 32382376266240000.0, 7771770303897600.0, 1187353796428800.0, 129060195264000.0, 10559470521600.0, 670442572800.0,
    33522128640.0, 1323241920.0, 40840800.0, 960960.0, 16380.0, 182.0, 1.0,
];
/// The largest 1-norm for which the approximant is accurate to double precision unscaled.
const THETA13: f64 = 5.371920351148152;

/// The largest column sum of `|a|`.
fn norm1(a: &Mat<f64>) -> f64 {
    (0..a.ncols()).map(|j| (0..a.nrows()).map(|i| a[(i, j)].abs()).sum::<f64>()).fold(0.0, f64::max)
}

/// `e^a` of a square matrix (NaN throughout where `a` is not finite).
pub fn expm(a: &Mat<f64>) -> Mat<f64> {
    let n = a.nrows();
    let norm = norm1(a);
    if !norm.is_finite() {
        return Mat::from_fn(n, n, |_, _| f64::NAN);
    }
    let squarings = if norm > THETA13 { (norm / THETA13).log2().ceil() as i32 } else { 0 };
    let a = a * Scale(0.5f64.powi(squarings));
    let id = Mat::<f64>::identity(n, n);
    let a2 = &a * &a;
    let a4 = &a2 * &a2;
    let a6 = &a4 * &a2;
    let b = PADE13;
    let inner_u = &a6 * (&a6 * Scale(b[13]) + &a4 * Scale(b[11]) + &a2 * Scale(b[9]));
    let u = &a * (inner_u + &a6 * Scale(b[7]) + &a4 * Scale(b[5]) + &a2 * Scale(b[3]) + &id * Scale(b[1]));
    let inner_v = &a6 * (&a6 * Scale(b[12]) + &a4 * Scale(b[10]) + &a2 * Scale(b[8]));
    let v = inner_v + &a6 * Scale(b[6]) + &a4 * Scale(b[4]) + &a2 * Scale(b[2]) + &id * Scale(b[0]);
    let mut r = (&v - &u).partial_piv_lu().solve(&v + &u);
    for _ in 0..squarings {
        r = &r * &r;
    }
    r
}

/// `(e^{a t}, int_0^t e^{a s} ds b)`: the state's map over `t` (s) and that of an input
/// held constant over it.
pub fn held(a: &Mat<f64>, b: &Mat<f64>, t: f64) -> (Mat<f64>, Mat<f64>) {
    let (n, m) = (a.nrows(), b.ncols());
    let mut block = Mat::<f64>::zeros(n + m, n + m);
    block.as_mut().submatrix_mut(0, 0, n, n).copy_from(a * Scale(t));
    block.as_mut().submatrix_mut(0, n, n, m).copy_from(b * Scale(t));
    let e = expm(&block);
    (e.as_ref().submatrix(0, 0, n, n).to_owned(), e.as_ref().submatrix(0, n, n, m).to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_and_jordan_block_are_exact() {
        // e^{[[0, w], [-w, 0]] t} is a rotation by w t; a Jordan block's is [[1, t], [0, 1]].
        let (w, t) = (40.0, 0.3);
        let a = Mat::from_fn(2, 2, |i, j| match (i, j) { (0, 1) => w, (1, 0) => -w, _ => 0.0 });
        let e = expm(&(&a * Scale(t)));
        let exact = [[(w * t).cos(), (w * t).sin()], [-(w * t).sin(), (w * t).cos()]];
        for i in 0..2 {
            for j in 0..2 {
                assert!((e[(i, j)] - exact[i][j]).abs() < 1e-13, "{i} {j}: {}", e[(i, j)]);
            }
        }
        let j = Mat::from_fn(2, 2, |i, k| if i == 0 && k == 1 { 1.0 } else { 0.0 });
        let (phi, gamma) = held(&j, &Mat::from_fn(2, 1, |i, _| if i == 1 { 1.0 } else { 0.0 }), 0.5);
        assert!((phi[(0, 1)] - 0.5).abs() < 1e-15 && (phi[(0, 0)] - 1.0).abs() < 1e-15);
        // A unit acceleration held for 0.5 s: moves 0.125 m, gains 0.5 m/s.
        assert!((gamma[(0, 0)] - 0.125).abs() < 1e-15 && (gamma[(1, 0)] - 0.5).abs() < 1e-15);
    }

    #[test]
    fn a_stiff_decay_is_scaled_and_squared_accurately() {
        // Eigenvalues -1e4 and -1: the fast one's exponential underflows to about 0.
        let a = Mat::from_fn(2, 2, |i, j| match (i, j) { (0, 0) => -1e4, (0, 1) => 1.0, (1, 1) => -1.0, _ => 0.0 });
        let e = expm(&(&a * Scale(0.005)));
        let slow = (-0.005f64).exp();
        assert!((e[(1, 1)] - slow).abs() < 1e-14);
        // The coupling term: (e^{-0.005} - e^{-50}) / (1e4 - 1).
        assert!((e[(0, 1)] - (slow - (-50.0f64).exp()) / (1e4 - 1.0)).abs() < 1e-16);
    }
}
