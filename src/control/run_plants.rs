//! The chain as a plant along a run rather than at an equilibrium: the rods simulated open
//! loop along a trajectory, and at given times their dynamics linearised in the rotating
//! frame with the top as input, in the layout of [`crate::control::plant::Plant`].
//!
//! A moving chain's link tensions are not set by a stretch, as the springs' are at an
//! equilibrium: they are the rods' constraint forces, which follow the state through the
//! constraints, velocities included (a link turning pulls harder). So the plant is the
//! rods' own dynamics, linearised by central differences of their accelerations, with the
//! constraints pulled back at [`PULL_BACK`] so that a deviation off them decays fast, as a
//! stiff spring's stretch would, instead of drifting: fast modes, which the slow part
//! leaves quasi-static as it does the springs' axial ones. The rotating
//! frame's angular acceleration enters as the Euler force, the top's deviation as the
//! robot's correction does in the closed loop (`delta`, its rate and acceleration in the
//! rotating frame).

use crate::error::{Error, Result};
use crate::lumped::model::{LumpedModel, State};
use crate::robot::trajectory::{Following, TopPath, TopState, Trajectory};
use crate::simulation::rods::{Rods, Work};
use crate::simulation::simulator::{RodRun, Settings};
use faer::Mat;
use nalgebra::{Matrix3, Vector3};

/// The rate (1/s) at which the linearised rods' constraint errors decay: far above the
/// chain's bending modes that a loop acts on (at most hundreds of 1/s), so that the
/// spectrum's widest gap lies between them.
pub const PULL_BACK: f64 = 1e4;

/// The plant linearised about the state a run reached at time `t`.
#[derive(Debug, Clone)]
pub struct RunPlant {
    /// The time (s).
    pub t: f64,
    /// `d state / dt = A state + B u` about the run's state, as [`crate::control::plant::Plant`].
    pub a: Mat<f64>,
    pub b: Mat<f64>,
    /// The run's state then in the rotating frame: node positions and velocities `0 .. N`.
    pub state: State,
    /// The rods' link tensions then (N).
    pub tensions: Vec<f64>,
    /// The frame's rotation speed then (rad/s).
    pub omega: f64,
}

/// The frame turned by `-theta` about the axis.
fn back(theta: f64) -> Matrix3<f64> {
    let (c, s) = (theta.cos(), theta.sin());
    Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)
}

/// The plants of `model`'s rods simulated from `x0`, `v0` (inertial frame, nodes `0..N`)
/// along `trajectory` with `settings`' tolerances and friction, at `times` (s, ascending,
/// from 0 on); an error where the run is pulled taut before the last time.
pub fn run_plants(model: &LumpedModel, x0: &[Vector3<f64>], v0: &[Vector3<f64>], trajectory: &Trajectory, times: &[f64], settings: &Settings) -> Result<Vec<RunPlant>> {
    trajectory.check()?;
    if times.is_empty() || times[0] < 0.0 || times.windows(2).any(|w| !(w[1] > w[0])) || !times.iter().all(|t| t.is_finite()) {
        return Err(Error::InvalidParameter { name: "times", value: times.len() as f64, allowed: "at least one finite time, ascending from 0 s on".into() });
    }
    let duration = times[times.len() - 1].max(1e-9);
    let mut run = RodRun::new(model, x0, v0, duration, settings);
    let path = Following::new(trajectory);
    let rods = Rods::new(model).with_friction(settings.friction);
    let mut work = rods.work();
    let mut now = 0.0;
    let mut out = Vec::with_capacity(times.len());
    for &t in times {
        if t > now && !run.advance(&path, now, t)? {
            return Err(Error::InvalidParameter { name: "times", value: t, allowed: "times before the run is pulled taut".into() });
        }
        now = t;
        let top = path.top(t);
        let (mut x, mut v) = run.nodes(&top);
        // The integrator projects after each step, not at the start: where the top starts
        // moving, the start's velocities leave the constraints, and linearised there the
        // pull-back would read that error as a tension the run never has.
        rods.project(&mut x, &mut v, &top, &mut work)?;
        // Everything turned back to the frame's angle 0, where inertial and rotating axes agree.
        let turn = back(top.theta);
        let top = TopState { theta: 0.0, position: turn * top.position, velocity: turn * top.velocity, acceleration: turn * top.acceleration, ..top };
        let x: Vec<_> = x.iter().map(|p| turn * p).collect();
        let spin = Vector3::new(0.0, 0.0, top.omega);
        let state = State { velocities: x.iter().zip(&v).map(|(p, w)| turn * w - spin.cross(p)).collect(), positions: x };
        rods.accelerations(&state.positions, &inertial(&state, top.omega), &top, &mut work)?;
        let tensions = work.tension.clone();
        let (a, b) = linearised(&rods, &state, &top, &mut work)?;
        out.push(RunPlant { t, a, b, state, tensions, omega: top.omega });
    }
    Ok(out)
}

/// The inertial velocities at the frame's angle 0 of the rotating-frame `state`.
fn inertial(state: &State, omega: f64) -> Vec<Vector3<f64>> {
    let spin = Vector3::new(0.0, 0.0, omega);
    state.positions.iter().zip(&state.velocities).map(|(p, w)| w + spin.cross(p)).collect()
}

/// The moving nodes' accelerations in the rotating frame at `state` (the top's entries of
/// `state` are `top`'s, turned into the frame), the constraints pulled back.
fn rotating_accelerations(rods: &Rods, state: &State, top: &TopState, work: &mut Work) -> Result<Vec<Vector3<f64>>> {
    rods.stabilised_accelerations(&state.positions, &inertial(state, top.omega), top, PULL_BACK, work)?;
    let (spin, spun) = (Vector3::new(0.0, 0.0, top.omega), Vector3::new(0.0, 0.0, top.omega_dot));
    Ok(work.acc.iter().enumerate().map(|(i, a)| {
        let (p, w) = (state.positions[i + 1], state.velocities[i + 1]);
        a - spin.cross(&w) * 2.0 - spin.cross(&spin.cross(&p)) - spun.cross(&p)
    }).collect())
}

/// The state and top moved along column `col` of the plant's state and input (`0 .. 6n`
/// the moving nodes' positions and velocities, then the top's deviation and its rate, then
/// its acceleration) by `h`, the top's inertial motion as the correction moves it.
fn moved(state: &State, top: &TopState, col: usize, h: f64) -> (State, TopState) {
    let (mut s, mut t) = (state.clone(), *top);
    let n = state.positions.len() - 2;
    let (spin, spun) = (Vector3::new(0.0, 0.0, top.omega), Vector3::new(0.0, 0.0, top.omega_dot));
    let e = Vector3::ith(col % 3, h);
    match col / 3 {
        k if k < n => s.positions[k + 1] += e,
        k if k < 2 * n => s.velocities[k - n + 1] += e,
        k if k == 2 * n => {
            t.position += e;
            t.velocity += spin.cross(&e);
            t.acceleration += spin.cross(&spin.cross(&e)) + spun.cross(&e);
        }
        k if k == 2 * n + 1 => {
            t.velocity += e;
            t.acceleration += spin.cross(&e) * 2.0;
        }
        _ => t.acceleration += e,
    }
    s.positions[n + 1] = t.position;
    s.velocities[n + 1] = t.velocity - spin.cross(&t.position);
    (s, t)
}

/// `(A, B)` of the rods about `state` with the top at `top` (frame angle 0), by central
/// differences of [`rotating_accelerations`].
fn linearised(rods: &Rods, state: &State, top: &TopState, work: &mut Work) -> Result<(Mat<f64>, Mat<f64>)> {
    let n = rods.links - 1;
    let dim = 6 * n + 6;
    let (mut a, mut b) = (Mat::<f64>::zeros(dim, dim), Mat::<f64>::zeros(dim, 3));
    let length = rods.length;
    for col in 0..dim + 3 {
        // A millionth of a link, of its speed turning at omega and of its centripetal acceleration.
        let h = if col / 3 < n || col / 3 == 2 * n { 1e-6 * length } else if col < 6 * n + 6 { 1e-6 * length * top.omega.max(1.0) } else { 1e-6 * length * top.omega.max(1.0).powi(2) };
        let (sp, tp) = moved(state, top, col, h);
        let plus = rotating_accelerations(rods, &sp, &tp, work)?;
        let (sm, tm) = moved(state, top, col, -h);
        let minus = rotating_accelerations(rods, &sm, &tm, work)?;
        let target = if col < dim { &mut a } else { &mut b };
        let c = if col < dim { col } else { col - dim };
        for i in 0..n {
            for r in 0..3 {
                target[(3 * n + 3 * i + r, c)] = (plus[i][r] - minus[i][r]) / (2.0 * h);
            }
        }
    }
    for k in 0..3 * n {
        a[(k, 3 * n + k)] = 1.0;
    }
    for k in 0..3 {
        a[(6 * n + k, 6 * n + 3 + k)] = 1.0;
        b[(6 * n + 3 + k, k)] = 1.0;
    }
    Ok((a, b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::plant::{plant, Plant};
    use crate::kinematics::chain::Chain;
    use crate::lumped::equilibrium::PAPER_STIFFNESS;
    use crate::lumped::masses::Masses;
    use crate::simulation::steady;
    use crate::stability::dense::eigenvalues;

    /// The moduli of the eigenvalues of `a`'s moving nodes' block below `below` (1/s), sorted.
    fn slow(a: &Mat<f64>, n: usize, below: f64) -> Vec<f64> {
        let block = Mat::from_fn(6 * n, 6 * n, |r, c| a[(r, c)]);
        let mut m: Vec<f64> = eigenvalues(&block).unwrap().iter().map(|z| z.0.hypot(z.1)).filter(|&m| m < below).collect();
        m.sort_by(f64::total_cmp);
        m
    }

    /// Rods of 8 links resting on their steady S at `(11, 1, 0.6)`, turning rigidly: the
    /// model, the springs' plant at the equilibrium, and the rods' positions and velocities.
    fn resting_s() -> (LumpedModel, Plant, Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
        let model = LumpedModel::new(Chain::default(), 8, PAPER_STIFFNESS, None).unwrap().with_masses(Masses::Rods);
        let p = model.chain.configuration(11.0, 1.0, 0.6).unwrap();
        let at = plant(&model, &p).unwrap();
        let top = at.equilibrium.positions[model.links];
        let (x, _) = steady::rods(&model, &p, top.x, top.z).unwrap();
        let spin = Vector3::new(0.0, 0.0, at.omega);
        let v = x.iter().map(|q| spin.cross(q)).collect();
        (model, at, x, v)
    }

    /// Tolerances tight enough that a run resting on its shape stays there to round-off.
    fn tight() -> Settings {
        Settings { rtol: 1e-10, atol: 1e-12, ..Settings::rods(0.1) }
    }

    #[test]
    fn a_run_resting_on_a_steady_shape_has_the_slow_modes_of_that_shape() {
        // Rods turning steadily on their own steady shape stay on it, so the plant along the
        // run has the bending modes of the springs' plant at the equilibrium; its
        // constraints' modes sit at the pull-back rate, where the springs' axial ones lie
        // far higher.
        let (model, at, x, v) = resting_s();
        let top = at.equilibrium.positions[model.links];
        let trajectory = Trajectory::turning(top.x, top.z, at.omega, 2.0);
        let settings = tight();
        let along = run_plants(&model, &x, &v, &trajectory, &[0.0, 1.0], &settings).unwrap();
        let n = model.links - 1;
        let bending = slow(&at.a, n, 0.1 * PULL_BACK);
        for run_plant in &along {
            let moved = run_plant.state.positions.iter().zip(&x).map(|(a, b)| (a - b).norm()).fold(0.0, f64::max);
            assert!(moved < 1e-7, "at {} s the run is {moved} m off its shape", run_plant.t);
            let still = run_plant.state.velocities.iter().map(|w| w.norm()).fold(0.0, f64::max);
            assert!(still < 1e-6, "at {} s the run moves at {still} m/s in the rotating frame", run_plant.t);
            let mine = slow(&run_plant.a, n, 0.1 * PULL_BACK);
            assert_eq!(mine.len(), bending.len(), "at {} s: {mine:?} against {bending:?}", run_plant.t);
            for (a, b) in mine.iter().zip(&bending) {
                // The springs' stretch and lumped-mass share move the modes by about 1e-3.
                assert!((a - b).abs() <= 1e-2 * b, "at {} s: {mine:?} against {bending:?}", run_plant.t);
            }
            let fast: Vec<f64> = eigenvalues(&Mat::from_fn(6 * n, 6 * n, |r, c| run_plant.a[(r, c)])).unwrap().iter().map(|z| z.0.hypot(z.1)).filter(|&m| m >= 0.1 * PULL_BACK).collect();
            assert!(fast.iter().all(|m| (m / PULL_BACK - 1.0).abs() < 1e-2), "{fast:?}");
        }
    }

    #[test]
    fn a_run_whose_top_starts_moving_has_the_same_plant_at_its_start_as_just_after() {
        // The chain steady while its top starts down at 10 mm/s: the plant at 0 s is that
        // of the state the run holds from its first step on, not of the start's velocities.
        let (model, at, x, v) = resting_s();
        let top = at.equilibrium.positions[model.links];
        let (duration, fall) = (0.1, -0.01);
        let trajectory = Trajectory { h: vec![top.z, top.z + fall * duration], h_dot: vec![fall; 2], ..Trajectory::turning(top.x, top.z, at.omega, duration) };
        let settings = tight();
        let along = run_plants(&model, &x, &v, &trajectory, &[0.0, 1e-3], &settings).unwrap();
        let n = model.links - 1;
        let (start, after) = (slow(&along[0].a, n, 0.1 * PULL_BACK), slow(&along[1].a, n, 0.1 * PULL_BACK));
        assert_eq!(start.len(), after.len(), "{start:?} against {after:?}");
        for (a, b) in start.iter().zip(&after) {
            assert!((a - b).abs() <= 1e-2 * b, "{start:?} against {after:?}");
        }
    }

    #[test]
    fn times_must_ascend() {
        let model = LumpedModel::new(Chain::default(), 8, PAPER_STIFFNESS, None).unwrap();
        let p = model.chain.configuration(11.0, 1.0, 0.6).unwrap();
        let (x, _) = steady::rods(&model, &p, 0.01, 0.45).unwrap();
        let trajectory = Trajectory::turning(0.01, 0.45, 10.0, 2.0);
        let err = run_plants(&model, &x, &x, &trajectory, &[1.0, 0.5], &Settings::rods(0.1)).unwrap_err();
        assert!(format!("{err}").contains("times"), "{err}");
    }
}
