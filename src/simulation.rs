//! Time-domain simulation of the lumped chain in the inertial frame: the bottom node fixed,
//! the top node driven along a prescribed path, gravity, the link springs and still air.
//!
//! Velocity Verlet (leapfrog), which is symplectic: with no air and a fixed top the energy
//! error stays bounded instead of drifting. The stiff links set the step: the fastest axial
//! mode of a spring chain has angular frequency at most `2 sqrt(k / m)`, and leapfrog is
//! stable below `dt = 2 / omega_max`; the default step is a quarter of that limit. The air
//! force, which depends on the velocity, is evaluated with the half-step velocity (explicit,
//! first order in its tiny damping).

use crate::dynamics::{air_force, LumpedModel};
use crate::error::{check_open, Error, Result};
use nalgebra::Vector3;

/// The prescribed motion of the top node, `(r cos theta, r sin theta, h)`, from samples at
/// increasing times: `r` and `h` linear between them, `theta` the cubic Hermite
/// interpolant of `theta` and `theta' = omega` (interpolating the positions themselves
/// would cut the circle's chords and shake the chain at the sampling rate).
#[derive(Debug, Clone, PartialEq)]
pub struct Drive {
    /// Sample times, s, increasing.
    pub t: Vec<f64>,
    /// Signed radius of the top, m.
    pub r: Vec<f64>,
    /// Angle of the top, rad.
    pub theta: Vec<f64>,
    /// Its rate, rad/s.
    pub omega: Vec<f64>,
    /// Height of the top, m.
    pub h: Vec<f64>,
}

impl Drive {
    /// The drive holding a top at `top` still.
    pub fn still(top: Vector3<f64>, duration: f64) -> Drive {
        Drive { t: vec![0.0, duration], r: vec![top[0]; 2], theta: vec![0.0; 2], omega: vec![0.0; 2], h: vec![top[2]; 2] }
    }

    fn check(&self) -> Result<()> {
        let n = self.t.len();
        let same = [self.r.len(), self.theta.len(), self.omega.len(), self.h.len()].iter().all(|&m| m == n);
        let finite = [&self.t, &self.r, &self.theta, &self.omega, &self.h].iter().all(|v| v.iter().all(|x| x.is_finite()));
        if n < 2 || !same || !finite || self.t.windows(2).any(|w| !(w[1] > w[0])) {
            return Err(Error::InvalidParameter { name: "drive", value: n as f64, allowed: "at least two finite samples of equal length at increasing times".into() });
        }
        Ok(())
    }

    /// Angle and top position at `t`; `k` is a cursor that only moves forward.
    fn at(&self, t: f64, k: &mut usize) -> (f64, Vector3<f64>) {
        while *k + 2 < self.t.len() && self.t[*k + 1] <= t {
            *k += 1;
        }
        let i = *k;
        let dt = self.t[i + 1] - self.t[i];
        let s = ((t - self.t[i]) / dt).clamp(0.0, 1.0);
        let (h00, h10, h01, h11) = (2.0 * s.powi(3) - 3.0 * s * s + 1.0, s.powi(3) - 2.0 * s * s + s, -2.0 * s.powi(3) + 3.0 * s * s, s.powi(3) - s * s);
        let theta = h00 * self.theta[i] + h10 * dt * self.omega[i] + h01 * self.theta[i + 1] + h11 * dt * self.omega[i + 1];
        let r = self.r[i] + s * (self.r[i + 1] - self.r[i]);
        let h = self.h[i] + s * (self.h[i + 1] - self.h[i]);
        (theta, Vector3::new(r * theta.cos(), r * theta.sin(), h))
    }
}

/// A simulated run, sampled every output interval.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Sample times, s.
    pub t: Vec<f64>,
    /// Node positions `x_0 .. x_N` at each sample, m, flattened (sample, node, coordinate).
    pub positions: Vec<f64>,
    /// Mechanical energy (kinetic, spring, gravity) of the moving nodes and links, J.
    pub energy: Vec<f64>,
    /// Largest relative stretch `(|l| - l0) / l0` of a link at each sample.
    pub max_stretch: Vec<f64>,
    /// The drive's angle at each sample, rad: the rotating frame's.
    pub theta: Vec<f64>,
    /// The integration step used, s.
    pub dt: f64,
}

/// The stable leapfrog step limit `2 / omega_max`, `omega_max = 2 sqrt(k / m)`.
pub fn step_limit(model: &LumpedModel) -> f64 {
    1.0 / (model.stiffness / model.mass()).sqrt()
}

/// Simulates `duration` seconds from interior positions and velocities `x0`, `v0` (nodes
/// `0..N`; those of the ends are ignored), the top following `drive`. Samples every
/// `output_dt`; `dt` defaults to a quarter of the stability limit and may not exceed it.
pub fn simulate(
    model: &LumpedModel,
    x0: &[Vector3<f64>],
    v0: &[Vector3<f64>],
    drive: &Drive,
    duration: f64,
    output_dt: f64,
    dt: Option<f64>,
) -> Result<Run> {
    let n = model.links;
    if x0.len() != n + 1 || v0.len() != n + 1 {
        return Err(Error::InvalidParameter { name: "start", value: x0.len() as f64, allowed: format!("{} node positions and velocities", n + 1) });
    }
    drive.check()?;
    check_open("duration", duration, 0.0, f64::INFINITY)?;
    check_open("output_dt", output_dt, 0.0, f64::INFINITY)?;
    let limit = 2.0 * step_limit(model);
    let dt = match dt {
        None => 0.25 * limit,
        Some(d) => check_open("dt", d, 0.0, limit)?,
    };
    let m = model.mass();
    let l0 = model.chain.length / n as f64;
    let (k, g) = (model.stiffness, model.chain.fixed_end.sigma() * model.chain.g);
    let mut x: Vec<Vector3<f64>> = x0.to_vec();
    let mut v: Vec<Vector3<f64>> = v0.to_vec();
    x[0] = Vector3::zeros();
    let mut cursor = 0;
    x[n] = drive.at(0.0, &mut cursor).1;

    // Accelerations of the interior nodes; `vel` is the velocity the air sees.
    let accelerations = |x: &[Vector3<f64>], vel: &[Vector3<f64>], acc: &mut [Vector3<f64>]| {
        for i in 1..=n {
            let l = x[i] - x[i - 1];
            let len = l.norm();
            let f = l * (k * (len - l0) / len);
            if i > 1 {
                acc[i - 1] += f / m;
            }
            if i < n {
                acc[i] = -f / m - Vector3::z() * g;
                if let Some(air) = &model.air {
                    acc[i] += air_force(air, model.chain.diameter, &l, &vel[i]).force / m;
                }
            }
        }
    };
    let energy = |x: &[Vector3<f64>], v: &[Vector3<f64>]| {
        let mut e = 0.0;
        for i in 1..=n {
            let s = (x[i] - x[i - 1]).norm() - l0;
            e += 0.5 * k * s * s;
            if i < n {
                e += 0.5 * m * v[i].norm_squared() + m * g * x[i][2];
            }
        }
        e
    };
    let stretch = |x: &[Vector3<f64>]| (1..=n).map(|i| ((x[i] - x[i - 1]).norm() - l0) / l0).fold(0.0, f64::max);

    let steps = (duration / dt).ceil() as usize;
    let every = ((output_dt / dt).round() as usize).max(1);
    let frames = steps / every + 1;
    let mut run = Run {
        t: Vec::with_capacity(frames),
        positions: Vec::with_capacity(frames * (n + 1) * 3),
        energy: Vec::with_capacity(frames),
        max_stretch: Vec::with_capacity(frames),
        theta: Vec::with_capacity(frames),
        dt,
    };
    let mut record = |t: f64, theta: f64, x: &[Vector3<f64>], v: &[Vector3<f64>]| {
        run.t.push(t);
        run.theta.push(theta);
        run.positions.extend(x.iter().flat_map(|p| [p[0], p[1], p[2]]));
        run.energy.push(energy(x, v));
        run.max_stretch.push(stretch(x));
    };
    record(0.0, drive.at(0.0, &mut cursor).0, &x, &v);
    let mut acc = vec![Vector3::zeros(); n + 1];
    accelerations(&x, &v, &mut acc);
    let mut half = v.clone();
    for step in 1..=steps {
        let t = step as f64 * dt;
        for i in 1..n {
            half[i] = v[i] + acc[i] * (0.5 * dt);
            x[i] += half[i] * dt;
        }
        let (theta, top) = drive.at(t, &mut cursor);
        x[n] = top;
        accelerations(&x, &half, &mut acc);
        for i in 1..n {
            v[i] = half[i] + acc[i] * (0.5 * dt);
        }
        if step % every == 0 {
            if !x.iter().all(|p| p.iter().all(|c| c.is_finite())) {
                return Err(Error::NotConverged(format!("the simulation blew up at t = {t} s")));
            }
            record(t, theta, &x, &v);
        }
    }
    Ok(run)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::Chain;
    use crate::dynamics::{lambda_max, Air};
    use crate::lumped::PAPER_STIFFNESS;
    use crate::shape::Point;

    fn model(links: usize, air: Option<Air>) -> LumpedModel {
        LumpedModel::new(Chain::default(), links, PAPER_STIFFNESS, air).unwrap()
    }

    /// The equilibrium at `p`, turning rigidly at omega, and the drive that turns its top.
    fn rotating(m: &LumpedModel, p: &Point, duration: f64) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>, Drive, f64) {
        let eq = m.equilibrium(p).unwrap();
        let w = eq.omega;
        let v: Vec<Vector3<f64>> = eq.positions.iter().map(|x| Vector3::new(-w * x[1], w * x[0], 0.0)).collect();
        let top = eq.top();
        let ts: Vec<f64> = (0..=(duration * 100.0).ceil() as usize).map(|i| i as f64 / 100.0).collect();
        let k = ts.len();
        let drive = Drive { theta: ts.iter().map(|t| w * t).collect(), t: ts, r: vec![top[0]; k], omega: vec![w; k], h: vec![top[2]; k] };
        (eq.positions.clone(), v, drive, w)
    }

    /// Largest distance of the interior nodes from the equilibrium, seen in the rotating frame.
    fn deviation(run: &Run, eq: &[Vector3<f64>], omega: f64, frame: usize) -> f64 {
        let n = eq.len();
        let th = -run.theta[frame];
        assert!((run.theta[frame] - omega * run.t[frame]).abs() < 1e-9);
        (1..n - 1)
            .map(|i| {
                let p = &run.positions[(frame * n + i) * 3..(frame * n + i) * 3 + 3];
                let rot = Vector3::new(p[0] * th.cos() - p[1] * th.sin(), p[0] * th.sin() + p[1] * th.cos(), p[2]);
                (rot - eq[i]).norm()
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn energy_is_conserved_without_air_and_with_the_top_at_rest() {
        // The rotating equilibrium released without its rotation swings under gravity.
        let m = model(10, None);
        let eq = m.equilibrium(&m.chain.point(3.0, 2.0, 0.3).unwrap()).unwrap();
        let drive = Drive::still(eq.top(), 10.0);
        let zero = vec![Vector3::zeros(); 11];
        let run = simulate(&m, &eq.positions, &zero, &drive, 1.0, 0.01, None).unwrap();
        let e0 = run.energy[0];
        let swing = m.mass() * m.chain.g * 0.05; // the potential energy at stake, about
        let drift = run.energy.iter().map(|e| (e - e0).abs()).fold(0.0, f64::max);
        assert!(drift < 1e-6 * swing, "energy drift {drift} J of {swing} J");
        assert!(run.max_stretch.iter().all(|s| s.abs() < 1e-5));
        assert_eq!(run.t.len(), 101);
    }

    #[test]
    fn a_stable_steady_rotation_is_held() {
        let m = model(10, None);
        let p = m.chain.point(3.0, 2.0, 0.3).unwrap();
        let (x, v, drive, w) = rotating(&m, &p, 2.0);
        let run = simulate(&m, &x, &v, &drive, 2.0, 0.05, None).unwrap();
        let worst = (0..run.t.len()).map(|f| deviation(&run, &x, w, f)).fold(0.0, f64::max);
        assert!(worst < 1e-6 * m.chain.length, "deviation {worst} m");
    }

    #[test]
    fn an_unstable_rotation_departs_at_the_rate_lambda_max() {
        // Time domain against eigenvalues: a small disturbance of an unstable configuration
        // grows like exp(lambda_max t).
        let m = model(10, None);
        let p = m.chain.point(12.0, 1.0, 0.5).unwrap();
        let lam = lambda_max(&m.equilibrium_jacobian(&p).unwrap()).unwrap();
        assert!(lam > 1.0, "lambda_max {lam}");
        let duration = 8.0 / lam;
        let (x, mut v, drive, w) = rotating(&m, &p, duration);
        for (i, vi) in v.iter_mut().enumerate().skip(1).take(9) {
            vi[1] += 1e-7 * ((i as f64) * 1.7).sin();
        }
        let run = simulate(&m, &x, &v, &drive, duration, 0.01, None).unwrap();
        // Fit log(deviation) over the middle of the run, past the transient and before the
        // disturbance is large.
        let pts: Vec<(f64, f64)> = (0..run.t.len())
            .filter(|&f| run.t[f] > 3.0 / lam && run.t[f] < 7.0 / lam)
            .map(|f| (run.t[f], deviation(&run, &x, w, f).ln()))
            .collect();
        let n = pts.len() as f64;
        let (mt, my) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
        let slope = pts.iter().map(|p| (p.0 - mt) * (p.1 - my)).sum::<f64>() / pts.iter().map(|p| (p.0 - mt).powi(2)).sum::<f64>();
        assert!((slope / lam - 1.0).abs() < 0.05, "growth {slope} 1/s against lambda_max {lam} 1/s");
    }

    #[test]
    fn rejects_bad_input() {
        let m = model(10, None);
        let eq = m.equilibrium(&m.chain.point(3.0, 2.0, 0.3).unwrap()).unwrap();
        let z = vec![Vector3::zeros(); 11];
        let drive = Drive::still(eq.top(), 1.0);
        assert!(simulate(&m, &eq.positions[..5], &z, &drive, 1.0, 0.01, None).is_err());
        assert!(simulate(&m, &eq.positions, &z, &Drive { t: vec![1.0, 0.0], ..drive.clone() }, 1.0, 0.01, None).is_err());
        assert!(simulate(&m, &eq.positions, &z, &Drive { h: vec![0.4], ..drive.clone() }, 1.0, 0.01, None).is_err());
        assert!(simulate(&m, &eq.positions, &z, &drive, -1.0, 0.01, None).is_err());
        assert!(simulate(&m, &eq.positions, &z, &drive, 1.0, 0.01, Some(1.0)).unwrap_err().to_string().contains("dt"));
    }
}
