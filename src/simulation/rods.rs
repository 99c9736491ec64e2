//! The chain as rigid rods joined by ball joints, in the inertial frame: the dynamics that
//! a real chain's inextensible links have, with each link's mass spread along it.
//!
//! The coordinates are the node positions, the bottom node fixed at the origin and the top
//! node where the robot holds it. A uniform thin rod of mass `m` with end velocities `v_a`,
//! `v_b` has kinetic energy `m/6 (|v_a|^2 + v_a.v_b + |v_b|^2)` exactly (its spin about its
//! own axis aside), so the nodes carry the consistent mass matrix, `m/6 [[2, 1], [1, 2]]`
//! per link, block-tridiagonal (the project's model page, section 3). Gravity and the air
//! load of a rod act at its middle and so fall half on each end. The air force is the
//! project's model of a link (drag and lift) at the airspeed of the rod's middle; friction
//! between the rods, where there is any, acts as forces on the nodes
//! ([`crate::lumped::friction`]).
//!
//! The link lengths are holonomic constraints `phi_j = (|x_j - x_{j-1}|^2 - l0^2) / 2 = 0`
//! with multipliers `lambda_j` (the tension over the length). At every evaluation the
//! accelerations and multipliers come from the saddle-point system
//! `[[M, G^T], [G, 0]] [a; lambda] = [f; -gamma]` (`G = d phi / dx`, `gamma` the
//! constraints' second time derivative less `G a`). Ordered node by node it is
//! block-tridiagonal ([`crate::simulation::saddle`]), so one evaluation costs `O(N)`. Adaptive
//! Dormand–Prince steps ([`crate::numerics::dopri5`]) integrate it, and after each step the state
//! is projected back onto the constraints, positions and then velocities, in the metric of
//! `M`. The step follows the error control, not any spring's stiffness: there are none.

use crate::numerics::band_lu::Band;
use crate::simulation::saddle::Saddle;
use crate::lumped::air::{air_drag, Air};
use crate::lumped::model::LumpedModel;
use crate::error::{Error, Result};
use crate::robot::trajectory::TopState;
use crate::lumped::friction::{JointFriction, Joints};
use nalgebra::Vector3;

/// Sub- and super-diagonals of the saddle-point system ordered node by node.
const BAND: usize = 6;

/// A chain of rigid rods.
#[derive(Debug, Clone, Copy)]
pub struct Rods {
    /// Number of links `N`.
    pub links: usize,
    /// Length of a link, m.
    pub length: f64,
    /// Mass of a link, kg.
    pub mass: f64,
    /// Gravity along `z` on the chain, m/s^2 (negative: downward).
    gravity: f64,
    air: Option<Air>,
    diameter: f64,
    friction: JointFriction,
}

/// Column (and row) of multiplier `lambda_j`, `j = 1..N`.
fn lam(j: usize) -> usize {
    4 * (j - 1)
}

/// Column (and row) of coordinate `c` of interior node `i = 1..N-1`.
fn node(i: usize, c: usize) -> usize {
    4 * (i - 1) + 1 + c
}

impl Rods {
    /// The rod chain of a lumped model: its links, chain and air (its stiffness unused).
    pub fn new(model: &LumpedModel) -> Rods {
        let n = model.links;
        Rods {
            links: n,
            length: model.chain.length / n as f64,
            mass: model.mass(),
            gravity: -model.chain.fixed_end.sigma() * model.chain.g,
            air: model.air,
            diameter: model.chain.diameter,
            friction: JointFriction::NONE,
        }
    }

    /// The same rods with `friction` at the joints between them.
    pub fn with_friction(self, friction: JointFriction) -> Rods {
        Rods { friction, ..self }
    }

    /// Order of the saddle-point system.
    fn order(&self) -> usize {
        4 * self.links - 3
    }

    /// The air force on rod `j` (N), from nodes `j - 1`, `j` at positions `x` moving at
    /// `v`: the link's model at the airspeed of the rod's middle.
    fn air_on(&self, air: &Air, x: &[Vector3<f64>], v: &[Vector3<f64>], j: usize) -> Vector3<f64> {
        air_drag(air, self.diameter, &(x[j] - x[j - 1]), &((v[j] + v[j - 1]) * 0.5))
    }

    /// The air force on every rod (N), at node positions `x` and velocities `v` (nodes
    /// `0..N`); zero without air.
    pub fn air(&self, x: &[Vector3<f64>], v: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
        (1..x.len()).map(|j| self.air.as_ref().map_or(Vector3::zeros(), |air| self.air_on(air, x, v, j))).collect()
    }

    /// Gravity and air on the interior nodes `1..N-1` (index `i - 1`), at node positions
    /// `x` and velocities `v` (nodes `0..N`).
    fn forces(&self, x: &[Vector3<f64>], v: &[Vector3<f64>], out: &mut [Vector3<f64>]) {
        let n = self.links;
        out.iter_mut().for_each(|f| *f = Vector3::new(0.0, 0.0, self.mass * self.gravity));
        let Some(air) = &self.air else { return };
        for j in 1..=n {
            let half = self.air_on(air, x, v, j) * 0.5;
            if j > 1 {
                out[j - 2] += half;
            }
            if j < n {
                out[j - 1] += half;
            }
        }
    }

    /// Accelerations of the interior nodes (into `acc`, index `i - 1`) and the link
    /// tensions (into `tension`, N) at positions `x` and velocities `v` of nodes `0..N`,
    /// the top moving as `top`.
    pub fn accelerations(&self, x: &[Vector3<f64>], v: &[Vector3<f64>], top: &TopState, work: &mut Work) -> Result<()> {
        self.stabilised_accelerations(x, v, top, 0.0, work)
    }

    /// [`Rods::accelerations`] with the links' constraints pulled back at `rate` (1/s):
    /// each link's error `phi_j` obeys `phi'' + 2 rate phi' + rate^2 phi = 0` instead of
    /// `phi'' = 0`. On the constraints it is the same chain; off them, their errors decay
    /// critically damped rather than drift, so that a linearisation of the rods has the
    /// links' stretching as fast decaying modes, as springs' stiff axial ones are.
    pub fn stabilised_accelerations(&self, x: &[Vector3<f64>], v: &[Vector3<f64>], top: &TopState, rate: f64, work: &mut Work) -> Result<()> {
        let n = self.links;
        work.factor(x, self.mass)?;
        self.forces(x, v, &mut work.force);
        if !self.friction.is_none() {
            let friction = work.joints.forces(&self.friction, x, v)?;
            work.force.iter_mut().zip(friction).for_each(|(f, g)| *f += g);
        }
        let rhs = &mut work.rhs;
        for i in 1..n {
            let mut f = work.force[i - 1];
            if i + 1 == n {
                f -= top.acceleration * (self.mass / 6.0);
            }
            for c in 0..3 {
                rhs[node(i, c)] = f[c];
            }
        }
        for j in 1..=n {
            let dv = v[j] - v[j - 1];
            // The simulators' own evaluations (rate 0), their hot loop, skip the pull-back.
            rhs[lam(j)] = if rate == 0.0 {
                -dv.norm_squared()
            } else {
                let dx = x[j] - x[j - 1];
                let (phi, phi_dot) = (0.5 * (dx.norm_squared() - self.length * self.length), dx.dot(&dv));
                -dv.norm_squared() - 2.0 * rate * phi_dot - rate * rate * phi
            };
        }
        rhs[lam(n)] -= (x[n] - x[n - 1]).dot(&top.acceleration);
        work.saddle.solve(rhs);
        for i in 1..n {
            work.acc[i - 1] = Vector3::new(rhs[node(i, 0)], rhs[node(i, 1)], rhs[node(i, 2)]);
        }
        for j in 1..=n {
            work.tension[j - 1] = rhs[lam(j)] * self.length;
        }
        Ok(())
    }

    /// Moves positions and then velocities of the interior nodes back onto the constraints
    /// (the nearest point in the metric of the mass matrix), the ends where `top` says.
    pub fn project(&self, x: &mut [Vector3<f64>], v: &mut [Vector3<f64>], top: &TopState, work: &mut Work) -> Result<()> {
        let n = self.links;
        let reach = top.position.norm() / (n as f64 * self.length);
        if reach >= 1.0 {
            return Err(Error::InvalidParameter { name: "trajectory", value: reach, allowed: "a top within the chain's length of the fixed end (reach below 1): a rigid chain cannot be pulled longer".into() });
        }
        let (x_end, v_end) = (top.position, top.velocity);
        x[0] = Vector3::zeros();
        v[0] = Vector3::zeros();
        x[n] = x_end;
        v[n] = v_end;
        let l2 = self.length * self.length;
        let error = |x: &[Vector3<f64>]| (1..=n).map(|j| ((x[j] - x[j - 1]).norm_squared() - l2).abs()).fold(0.0, f64::max);
        // A step's drift goes in one or two Newton steps; a start far from the constraints,
        // or a chain nearly taut (whose constraints are nearly dependent), takes more. Stop
        // at round-off: where Newton no longer halves the error.
        let mut last = f64::INFINITY;
        for _ in 0..50 {
            let worst = error(x);
            if worst <= 1e-14 * l2 || (worst > 0.5 * last && worst <= 1e-10 * l2) {
                break;
            }
            last = worst;
            work.factor(x, self.mass)?;
            work.rhs.iter_mut().for_each(|r| *r = 0.0);
            for j in 1..=n {
                work.rhs[lam(j)] = -0.5 * ((x[j] - x[j - 1]).norm_squared() - l2);
            }
            work.saddle.solve(&mut work.rhs);
            for i in 1..n {
                x[i] += Vector3::new(work.rhs[node(i, 0)], work.rhs[node(i, 1)], work.rhs[node(i, 2)]);
            }
        }
        let worst = error(x);
        if !(worst <= 1e-10 * l2) {
            return Err(Error::NotConverged(format!("the link lengths could not be restored (relative error {:.1e})", worst / l2)));
        }
        work.factor(x, self.mass)?;
        work.rhs.iter_mut().for_each(|r| *r = 0.0);
        for j in 1..=n {
            work.rhs[lam(j)] = -(x[j] - x[j - 1]).dot(&(v[j] - v[j - 1]));
        }
        work.saddle.solve(&mut work.rhs);
        for i in 1..n {
            v[i] += Vector3::new(work.rhs[node(i, 0)], work.rhs[node(i, 1)], work.rhs[node(i, 2)]);
        }
        Ok(())
    }

    /// Kinetic energy of the rods and their potential energy in gravity, J.
    pub fn energy(&self, x: &[Vector3<f64>], v: &[Vector3<f64>]) -> f64 {
        (1..=self.links)
            .map(|j| {
                let (a, b) = (v[j - 1], v[j]);
                self.mass / 6.0 * (a.norm_squared() + a.dot(&b) + b.norm_squared()) - self.mass * self.gravity * 0.5 * (x[j - 1][2] + x[j][2])
            })
            .sum()
    }

    /// Largest relative error `| |l| - l0 | / l0` of a link's length.
    pub fn length_error(&self, x: &[Vector3<f64>]) -> f64 {
        (1..=self.links).map(|j| ((x[j] - x[j - 1]).norm() - self.length).abs() / self.length).fold(0.0, f64::max)
    }

    /// The residual of steady rotation at `omega` about `z` with the top at `x[N]`: per
    /// interior node, `M a + G^T lambda - f` with the centripetal accelerations
    /// `a = -omega^2 (x, y, 0)` and the velocities `omega z x x` (N); per link,
    /// `phi_j / l0` (m). Unknowns and residuals are ordered as the saddle-point system.
    fn steady_residual(&self, omega: f64, top: Vector3<f64>, z: &[f64], out: &mut [f64], work: &mut Work) {
        let n = self.links;
        let x = &mut work.x;
        x[0] = Vector3::zeros();
        x[n] = top;
        for i in 1..n {
            x[i] = Vector3::new(z[node(i, 0)], z[node(i, 1)], z[node(i, 2)]);
        }
        let spin = |p: &Vector3<f64>| Vector3::new(-omega * p[1], omega * p[0], 0.0);
        let centripetal = |p: &Vector3<f64>| Vector3::new(p[0], p[1], 0.0) * (-omega * omega);
        for i in 0..=n {
            work.v[i] = spin(&x[i]);
        }
        self.forces(x, &work.v, &mut work.force);
        let (diag, off) = (2.0 * self.mass / 3.0, self.mass / 6.0);
        for i in 1..n {
            let inertia = centripetal(&x[i]) * diag + (centripetal(&x[i - 1]) + centripetal(&x[i + 1])) * off;
            let constraint = (x[i] - x[i - 1]) * z[lam(i)] - (x[i + 1] - x[i]) * z[lam(i + 1)];
            let r = inertia + constraint - work.force[i - 1];
            for c in 0..3 {
                out[node(i, c)] = r[c];
            }
        }
        for j in 1..=n {
            out[lam(j)] = 0.5 * ((x[j] - x[j - 1]).norm_squared() - self.length * self.length) / self.length;
        }
    }

    /// The rods turning steadily at `omega` with the top at `top`, near the node positions
    /// `guess` (nodes `0..N`): Newton's method with a banded central-difference Jacobian.
    /// Returns the node positions and link tensions (N); with air, drag makes the chain
    /// trail out of its plane. Fails when the residual does not fall below `1e-9` of a
    /// link's weight.
    pub fn steady(&self, omega: f64, guess: &[Vector3<f64>], work: &mut Work) -> Result<(Vec<Vector3<f64>>, Vec<f64>)> {
        let n = self.links;
        let top = guess[n];
        let dim = self.order();
        let mut z = vec![0.0; dim];
        let mut x: Vec<Vector3<f64>> = guess.to_vec();
        let start = TopState { theta: 0.0, omega, omega_dot: 0.0, position: top, velocity: Vector3::new(-omega * top[1], omega * top[0], 0.0), acceleration: Vector3::new(top[0], top[1], 0.0) * (-omega * omega) };
        let mut v: Vec<Vector3<f64>> = x.iter().map(|p| Vector3::new(-omega * p[1], omega * p[0], 0.0)).collect();
        self.project(&mut x, &mut v, &start, work)?;
        // The multipliers that hold the rigidly turning guess on its constraints.
        self.accelerations(&x, &v, &start, work)?;
        for i in 1..n {
            for c in 0..3 {
                z[node(i, c)] = x[i][c];
            }
        }
        for j in 1..=n {
            z[lam(j)] = work.tension[j - 1] / self.length;
        }
        let weight = self.mass * self.gravity.abs();
        let (mut r, mut plus, mut minus) = (vec![0.0; dim], vec![0.0; dim], vec![0.0; dim]);
        let mut best = f64::INFINITY;
        for _ in 0..40 {
            self.steady_residual(omega, top, &z, &mut r, work);
            let worst = (1..n).flat_map(|i| (0..3).map(move |c| node(i, c))).map(|k| r[k].abs()).fold(0.0, f64::max) / weight;
            let stretch = (1..=n).map(|j| r[lam(j)].abs()).fold(0.0, f64::max) / self.length;
            if worst < 1e-9 && stretch < 1e-13 {
                let tensions = (1..=n).map(|j| z[lam(j)] * self.length).collect();
                return Ok((work.x.clone(), tensions));
            }
            if !(worst < 10.0 * best) {
                break;
            }
            best = best.min(worst);
            let mut jac = Band::zeros(dim, BAND, BAND);
            let width = 2 * BAND + 1;
            for color in 0..width {
                let cols: Vec<usize> = (color..dim).step_by(width).collect();
                let step = |k: usize| if k % 4 == 0 { 1e-6 * z[k].abs().max(weight / self.length) } else { 1e-7 * self.length };
                let mut zp = z.clone();
                let mut zm = z.clone();
                for &k in &cols {
                    zp[k] += step(k);
                    zm[k] -= step(k);
                }
                self.steady_residual(omega, top, &zp, &mut plus, work);
                self.steady_residual(omega, top, &zm, &mut minus, work);
                for &k in &cols {
                    for row in k.saturating_sub(BAND)..=(k + BAND).min(dim - 1) {
                        jac.add(row, k, (plus[row] - minus[row]) / (2.0 * step(k)));
                    }
                }
            }
            let mut delta: Vec<f64> = r.iter().map(|v| -v).collect();
            jac.factor()?.solve(&mut delta);
            z.iter_mut().zip(&delta).for_each(|(a, d)| *a += d);
        }
        Err(Error::NotConverged(format!("the steady rotation of the rod chain at omega = {omega} rad/s after 40 Newton steps")))
    }

    /// Workspace for [`Rods::accelerations`], [`Rods::project`] and [`Rods::steady`].
    pub fn work(&self) -> Work {
        let n = self.links;
        Work {
            saddle: Saddle::new(n),
            factored: vec![Vector3::repeat(f64::NAN); n + 1],
            rhs: vec![0.0; self.order()],
            force: vec![Vector3::zeros(); n - 1],
            acc: vec![Vector3::zeros(); n - 1],
            tension: vec![0.0; n],
            x: vec![Vector3::zeros(); n + 1],
            v: vec![Vector3::zeros(); n + 1],
            joints: Joints::new(n),
        }
    }
}

impl Work {
    /// Factors the saddle-point matrix at `x`, unless the factors are those of `x`
    /// already: a step's projection and the derivative after it share one.
    fn factor(&mut self, x: &[Vector3<f64>], mass: f64) -> Result<()> {
        if self.factored.as_slice() != x {
            self.saddle.factor(x, mass)?;
            self.factored.copy_from_slice(x);
        }
        Ok(())
    }
}

/// Buffers reused from one evaluation to the next, so that a step allocates nothing.
pub struct Work {
    saddle: Saddle,
    /// The positions the saddle-point factors were made at.
    factored: Vec<Vector3<f64>>,
    rhs: Vec<f64>,
    force: Vec<Vector3<f64>>,
    /// Accelerations of the interior nodes from the last [`Rods::accelerations`], m/s^2.
    pub acc: Vec<Vector3<f64>>,
    /// Link tensions from the last [`Rods::accelerations`], N.
    pub tension: Vec<f64>,
    x: Vec<Vector3<f64>>,
    v: Vec<Vector3<f64>>,
    joints: Joints,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::chain::Chain;
    use crate::lumped::equilibrium::PAPER_STIFFNESS;

    /// The saddle-point matrix at positions `x` (nodes `0..N`), as a band matrix.
    fn banded(rods: &Rods, x: &[Vector3<f64>]) -> Band<f64> {
        let n = rods.links;
        let mut band = Band::zeros(rods.order(), BAND, BAND);
        let (diag, off) = (2.0 * rods.mass / 3.0, rods.mass / 6.0);
        for i in 1..n {
            for c in 0..3 {
                band.add(node(i, c), node(i, c), diag);
                if i > 1 {
                    band.add(node(i, c), node(i - 1, c), off);
                }
                if i + 1 < n {
                    band.add(node(i, c), node(i + 1, c), off);
                }
            }
        }
        for j in 1..=n {
            let l = x[j] - x[j - 1];
            for c in 0..3 {
                if j < n {
                    band.add(lam(j), node(j, c), l[c]);
                    band.add(node(j, c), lam(j), l[c]);
                }
                if j > 1 {
                    band.add(lam(j), node(j - 1, c), -l[c]);
                    band.add(node(j - 1, c), lam(j), -l[c]);
                }
            }
        }
        band
    }

    #[test]
    fn block_elimination_agrees_with_pivoted_band_elimination() {
        for (links, point) in [(2, (3.0, 2.0, 0.3)), (7, (11.0, 1.0, 0.6)), (40, (31.33, 5.37, 0.693)), (40, (0.999, 0.0017186, 0.0720724))] {
            let model = LumpedModel::new(Chain::default(), links, PAPER_STIFFNESS, None).unwrap();
            let p = model.chain.configuration(point.0, point.1, point.2).unwrap();
            // A shape bent out of its plane, so that every entry counts.
            let x: Vec<Vector3<f64>> = model.equilibrium(&p).unwrap().positions.iter().enumerate().map(|(i, q)| q + Vector3::new(0.0, 1e-3 * (i as f64).sin(), 0.0)).collect();
            let rods = Rods::new(&model);
            let mut saddle = Saddle::new(links);
            saddle.factor(&x, rods.mass).unwrap();
            let rhs: Vec<f64> = (0..rods.order()).map(|k| ((k * 7 % 13) as f64 - 6.0) * 1e-3).collect();
            let (mut a, mut b) = (rhs.clone(), rhs.clone());
            saddle.solve(&mut a);
            banded(&rods, &x).factor().unwrap().solve(&mut b);
            let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let err = a.iter().zip(&b).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
            assert!(err < 1e-9 * scale, "{links} links at {point:?}: difference {err} of {scale}");
        }
    }
}
