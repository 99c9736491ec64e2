//! The stability sweep: everything the atlas records about one point of the cube, and the
//! same over many points in parallel (MODEL.md section 4).

use crate::dynamics::{lambda_max, LumpedModel};
use crate::error::Result;
use crate::ode::Tolerance;
use crate::shape::Point;

/// What the atlas records at one point of the cube, in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Record {
    /// Largest real part of the Jacobian's eigenvalues at the lumped equilibrium, 1/s.
    pub lambda_max: f64,
    /// Axis crossings of the continuous shape.
    pub crossings: u32,
    /// Half-waves of the continuous shape.
    pub lobes: u32,
    /// Signed attachment radius of the continuous shape, m.
    pub r: f64,
    /// Height of the continuous shape's top, m.
    pub h: f64,
    /// Signed attachment radius of the lumped equilibrium, m.
    pub r_discrete: f64,
    /// Height of the lumped equilibrium's top, m.
    pub h_discrete: f64,
    /// Rotation speed, rad/s.
    pub omega: f64,
    /// Vertical force at the fixed end, N.
    pub t: f64,
    /// Largest tension of the continuous shape, N.
    pub max_tension: f64,
}

/// The record of one cube point.
pub fn record(model: &LumpedModel, p: &Point, tol: &Tolerance) -> Result<Record> {
    let q = model.chain.forward(p, tol)?;
    let eq = model.equilibrium(p)?;
    let top = eq.top();
    Ok(Record {
        lambda_max: lambda_max(&model.jacobian_from(&eq, p)?)?,
        crossings: q.crossings,
        lobes: q.lobes,
        r: q.r,
        h: q.h,
        r_discrete: top[0],
        h_discrete: top[2],
        omega: q.omega,
        t: q.t,
        max_tension: q.max_tension,
    })
}

/// Records of the points `(lbar[i], tbar[i], c[i])`, in parallel on the current rayon
/// pool (see [`crate::chain::Chain::map_points`]).
pub fn sweep(model: &LumpedModel, lbar: &[f64], tbar: &[f64], c: &[f64], tol: &Tolerance) -> Result<Vec<Record>> {
    model.chain.map_points(lbar, tbar, c, |p| record(model, p, tol))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::Chain;
    use crate::dynamics::Air;
    use crate::lumped::PAPER_STIFFNESS;

    #[test]
    fn records_agree_with_their_parts() {
        let m = LumpedModel::new(Chain::default(), 10, PAPER_STIFFNESS, Some(Air::default())).unwrap();
        let p = m.chain.point(3.0, 2.0, 0.3).unwrap();
        let r = record(&m, &p, &Tolerance::default()).unwrap();
        let q = m.chain.forward(&p, &Tolerance::default()).unwrap();
        assert_eq!((r.r, r.h, r.crossings, r.lobes, r.omega, r.t), (q.r, q.h, q.crossings, q.lobes, q.omega, q.t));
        assert!((r.r_discrete - q.r).abs() < 0.05 * q.r.abs() && (r.h_discrete - q.h).abs() < 0.01 * q.h);
        assert_eq!(r.lambda_max, lambda_max(&m.equilibrium_jacobian(&p).unwrap()).unwrap());
    }

    #[test]
    fn sweep_does_not_depend_on_the_threads() {
        let m = LumpedModel::new(Chain::default(), 10, PAPER_STIFFNESS, Some(Air::default())).unwrap();
        let n = 40;
        let lbar: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
        let tbar: Vec<f64> = (0..n).map(|i| 0.2 + 0.5 * i as f64).collect();
        let c: Vec<f64> = (0..n).map(|i| 0.01 + 0.024 * i as f64).collect();
        let tol = Tolerance::default();
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| sweep(&m, &lbar, &tbar, &c, &tol)).unwrap();
        let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap().install(|| sweep(&m, &lbar, &tbar, &c, &tol)).unwrap();
        assert_eq!(one, two);
        let e = sweep(&m, &[1.0, 2.0], &[1.0, 1.0], &[0.5, 1.0], &tol).unwrap_err().to_string();
        assert!(e.contains("c = 1") && e.contains("element 1"), "{e}");
    }
}
