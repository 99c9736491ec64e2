//! The plant's slow part: the chain's modes below a cutoff, the rest held quasi-static
//! (singular perturbation, their static response kept), as `rotchain.control.reduction`
//! does with a sorted real Schur form. Here the split is made once from the chain's
//! eigenvectors, in a real basis (real and imaginary parts of each complex pair), so that
//! the one eigendecomposition serves the cutoffs, the reachability and both reductions.
//!
//! Reduced state `[w, delta, delta']`, `w` the slow modal coordinates.

use crate::control::plant::Plant;
use crate::error::{Error, Result};
use faer::linalg::solvers::{DenseSolveCore, Solve};
use faer::{c64, Mat};

/// The chain part's modes: eigenvalues, and the real basis of their eigenvectors with its
/// inverse (rows: the modal coordinates). Column `j` of `basis` belongs to `values[j]`;
/// a complex pair takes two columns (real, imaginary part), both with its eigenvalue of
/// positive imaginary part.
pub struct Modes {
    pub values: Vec<c64>,
    pub basis: Mat<f64>,
    pub coordinates: Mat<f64>,
}

impl Modes {
    /// The modes of the plant's chain part (its first `6n` states).
    pub fn of(plant: &Plant) -> Result<Modes> {
        let m = plant.a.nrows() - 6;
        let ac = plant.a.as_ref().submatrix(0, 0, m, m).to_owned();
        let eig = ac.eigen().map_err(|e| Error::NotConverged(format!("the chain's modes: {e:?}")))?;
        let (u, s) = (eig.U(), eig.S().column_vector());
        let (mut values, mut columns) = (Vec::with_capacity(m), Vec::with_capacity(m));
        for k in 0..m {
            if s[k].im > 0.0 {
                values.extend([s[k], s[k]]);
                columns.extend([(k, false), (k, true)]);
            } else if s[k].im == 0.0 {
                values.push(s[k]);
                columns.push((k, false));
            }
        }
        if columns.len() != m {
            return Err(Error::NotConverged(format!("the chain's modes: {} real directions for {m} states (unpaired complex eigenvalues)", columns.len())));
        }
        let basis = Mat::from_fn(m, m, |i, j| {
            let (k, imaginary) = columns[j];
            if imaginary { u[(i, k)].im } else { u[(i, k)].re }
        });
        let coordinates = basis.partial_piv_lu().inverse();
        if !coordinates.norm_l2().is_finite() {
            return Err(Error::NotConverged("the chain's modes: its eigenvectors are not independent".into()));
        }
        Ok(Modes { values, basis, coordinates })
    }

    /// The cutoff (1/s) at the widest gap between the eigenvalues' magnitudes above
    /// `floor`: the geometric mean of the magnitudes either side.
    pub fn widest_gap(&self, floor: f64) -> Result<f64> {
        let mut mags: Vec<f64> = self.values.iter().map(|z| z.norm()).filter(|&x| x > floor).collect();
        mags.sort_by(f64::total_cmp);
        mags.dedup();
        let k = (0..mags.len().saturating_sub(1)).max_by(|&i, &j| (mags[i + 1] / mags[i]).total_cmp(&(mags[j + 1] / mags[j])));
        k.map(|k| (mags[k] * mags[k + 1]).sqrt()).ok_or_else(|| Error::NotConverged(format!("the chain has fewer than two modes faster than {floor} 1/s: no gap to split its spectrum at")))
    }
}

/// `d r/dt = a r + b u` over `r = [w, delta, delta']`; the full state is `lift r` plus the
/// fast modes' static response to `u` (which no use here needs), and `r = project state`.
pub struct Reduced {
    pub a: Mat<f64>,
    pub b: Mat<f64>,
    pub lift: Mat<f64>,
    pub project: Mat<f64>,
    pub cutoff: f64,
}

impl Reduced {
    /// The reduced state's size.
    pub fn states(&self) -> usize {
        self.a.nrows()
    }
}

/// The plant's modes below `cutoff` (1/s), the faster ones quasi-static.
pub fn reduce(plant: &Plant, modes: &Modes, cutoff: f64) -> Result<Reduced> {
    let m = plant.a.nrows() - 6;
    let slow: Vec<usize> = (0..m).filter(|&j| modes.values[j].norm() < cutoff).collect();
    let fast: Vec<usize> = (0..m).filter(|&j| modes.values[j].norm() >= cutoff).collect();
    if fast.is_empty() {
        return Err(Error::InvalidParameter { name: "cutoff", value: cutoff, allowed: "below the chain's fastest mode".into() });
    }
    let k = slow.len();
    let v1 = Mat::from_fn(m, k, |i, j| modes.basis[(i, slow[j])]);
    let v2 = Mat::from_fn(m, fast.len(), |i, j| modes.basis[(i, fast[j])]);
    let w1 = Mat::from_fn(k, m, |i, j| modes.coordinates[(slow[i], j)]);
    let w2 = Mat::from_fn(fast.len(), m, |i, j| modes.coordinates[(fast[i], j)]);
    let ac = plant.a.as_ref().submatrix(0, 0, m, m);
    // The chain's columns in [delta, delta'] and in u.
    let drive = Mat::from_fn(m, 9, |i, j| if j < 6 { plant.a[(i, m + j)] } else { plant.b[(i, j - 6)] });
    let a_fast = &w2 * ac * &v2;
    let settled = &v2 * a_fast.partial_piv_lu().solve(&w2 * &drive) * faer::Scale(-1.0);
    let (slow_a, slow_drive) = (&w1 * ac * &v1, &w1 * &drive);
    Ok(assembled(plant, &slow_a, &slow_drive, &v1, &settled, &w1, cutoff))
}

/// The reduced plant from its slow block, its columns in `[delta, delta', u]`, the slow
/// basis, the fast modes' settled response and the slow coordinates' rows.
fn assembled(plant: &Plant, slow_a: &Mat<f64>, slow_drive: &Mat<f64>, v1: &Mat<f64>, settled: &Mat<f64>, w1: &Mat<f64>, cutoff: f64) -> Reduced {
    let (k, full) = (slow_a.nrows(), plant.a.nrows());
    let m = full - 6;
    let mut a = Mat::<f64>::zeros(k + 6, k + 6);
    a.as_mut().submatrix_mut(0, 0, k, k).copy_from(slow_a);
    a.as_mut().submatrix_mut(0, k, k, 6).copy_from(slow_drive.as_ref().submatrix(0, 0, k, 6));
    let mut b = Mat::<f64>::zeros(k + 6, 3);
    b.as_mut().submatrix_mut(0, 0, k, 3).copy_from(slow_drive.as_ref().submatrix(0, 6, k, 3));
    for i in 0..3 {
        a[(k + i, k + 3 + i)] = 1.0;
        b[(k + 3 + i, i)] = 1.0;
    }
    let mut lift = Mat::<f64>::zeros(full, k + 6);
    lift.as_mut().submatrix_mut(0, 0, m, k).copy_from(v1);
    lift.as_mut().submatrix_mut(0, k, m, 6).copy_from(settled.as_ref().submatrix(0, 0, m, 6));
    let mut project = Mat::<f64>::zeros(k + 6, full);
    project.as_mut().submatrix_mut(0, 0, k, m).copy_from(w1);
    for i in 0..6 {
        lift[(m + i, k + i)] = 1.0;
        project[(k + i, m + i)] = 1.0;
    }
    Reduced { a, b, lift, project, cutoff }
}
