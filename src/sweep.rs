//! The stability sweep: everything the atlas records about one point of the cube, and the
//! same over many points in parallel (MODEL.md section 4).

use crate::dynamics::LumpedModel;
use crate::error::{check_open, Result};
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
        lambda_max: model.lambda_max(&model.blocks_from(&eq, p)?)?,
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

/// When a record counts as converged in the number of links.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Convergence {
    /// The most links to try.
    pub max_links: usize,
    /// `lambda_max` has converged when it changes by at most
    /// `max(lambda_atol, lambda_rtol |lambda_max|)` on doubling the links.
    pub lambda_rtol: f64,
    /// See `lambda_rtol`, 1/s.
    pub lambda_atol: f64,
    /// A configuration is stable when `lambda_max` is at most this, 1/s.
    pub stable_below: f64,
}

/// A record with enough links.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Converged {
    /// The record with the most links computed.
    pub record: Record,
    /// Its links.
    pub links: usize,
    /// Whether the last doubling kept the verdict and `lambda_max` (to the tolerance).
    pub converged: bool,
}

/// The record of one cube point with links doubled from `model.links` until the verdict
/// and `lambda_max` stop changing, or `convergence.max_links` is reached.
pub fn converged_record(model: &LumpedModel, p: &Point, tol: &Tolerance, convergence: &Convergence) -> Result<Converged> {
    let mut links = model.links;
    let mut last = record(model, p, tol)?;
    while 2 * links <= convergence.max_links {
        let finer = model.with_links(2 * links)?;
        let next = record(&finer, p, tol)?;
        let verdict = (last.lambda_max <= convergence.stable_below) == (next.lambda_max <= convergence.stable_below);
        let change = (next.lambda_max - last.lambda_max).abs();
        (links, last) = (2 * links, next);
        if verdict && change <= convergence.lambda_atol.max(convergence.lambda_rtol * next.lambda_max.abs()) {
            return Ok(Converged { record: last, links, converged: true });
        }
    }
    Ok(Converged { record: last, links, converged: false })
}

/// [`converged_record`] of the points `(lbar[i], tbar[i], c[i])`, in parallel.
pub fn converged_sweep(model: &LumpedModel, lbar: &[f64], tbar: &[f64], c: &[f64], tol: &Tolerance, convergence: &Convergence) -> Result<Vec<Converged>> {
    crate::error::check_count("max_links", convergence.max_links, model.links, crate::lumped::MAX_LINKS)?;
    check_open("lambda_rtol", convergence.lambda_rtol, 0.0, f64::INFINITY)?;
    check_open("lambda_atol", convergence.lambda_atol, 0.0, f64::INFINITY)?;
    model.chain.map_points(lbar, tbar, c, |p| converged_record(model, p, tol, convergence))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::Chain;
    use crate::dynamics::{lambda_max, Air};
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
    fn converged_records_double_the_links_until_nothing_changes() {
        let m = LumpedModel::new(Chain::default(), 10, PAPER_STIFFNESS, Some(Air::default())).unwrap();
        let tol = Tolerance::default();
        let conv = Convergence { max_links: 80, lambda_rtol: 0.05, lambda_atol: 1e-3, stable_below: 1e-6 };
        // A stable bow: its lambda_max (about -1e-4 1/s) moves by less than 1e-3 at once.
        let p = m.chain.point(3.0, 2.0, 0.3).unwrap();
        let bow = converged_record(&m, &p, &tol, &conv).unwrap();
        assert_eq!((bow.links, bow.converged), (20, true));
        // The same chain at 20 links: its links twice as stiff, each half as long.
        let at20 = m.with_links(20).unwrap();
        assert_eq!(at20.stiffness, 2.0 * PAPER_STIFFNESS);
        assert_eq!(bow.record, record(&at20, &p, &tol).unwrap());
        // A boundary layer that 10 links miss (MODEL.md): the verdict or lambda_max moves on.
        let q = m.chain.point(12.0, 0.42, 0.15).unwrap();
        let layer = converged_record(&m, &q, &tol, &conv).unwrap();
        assert!(layer.links > 20, "{layer:?}");
        let strict = Convergence { max_links: 20, lambda_rtol: 0.0, lambda_atol: 1e-300, ..conv };
        assert!(!converged_record(&m, &q, &tol, &strict).unwrap().converged);
        assert!(converged_sweep(&m, &[3.0], &[2.0], &[0.3], &tol, &Convergence { max_links: 5, ..conv }).is_err());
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
