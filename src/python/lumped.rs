//! `rotchain._core.LumpedModel`: the lumped chain's equilibria, Jacobian and stability,
//! its simulations, the planner's leg checks and the atlas's sweeps.

use super::chain::PyChain;
use super::convert::{float_column, int_column, named, over_points, record_columns, rows, rows3, rows3_array, run_dict, run_inputs, unzip3};
use super::errors::{compute, internal, on_threads, to_py};
use crate::kinematics::continuation::Options;
use crate::stability::lumped::air::Air;
use crate::stability::lumped::model::{Linearisation, LumpedModel};
use crate::error::Result;
use crate::planning::legs::check_edges;
use crate::names::Named;
use crate::numerics::ode::Tolerance;
use crate::simulation::rods::Rods;
use crate::simulation::simulator::{simulate, Settings};
use crate::stability::dense::eigenvalues;
use crate::simulation::steady;
use crate::stability::lumped::friction::JointFriction;
use crate::stability::sweep::{converged_sweep, sweep, Converged, Convergence, Record, CONVERGED_FIELDS};
use nalgebra::Vector3;
use numpy::ndarray::{Array2, Array3, ShapeBuilder};
use numpy::{Complex64, IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The Rust side of `rotchain.LumpedModel`.
#[pyclass(name = "LumpedModel", module = "rotchain._core", frozen)]
pub struct PyLumpedModel {
    pub(super) inner: LumpedModel,
}

/// An equilibrium's positions `(N+1, 3)`, tensions, node mass, rest length, rotation
/// speed and residual, as a dict.
fn equilibrium_dict<'py>(py: Python<'py>, positions: &[Vector3<f64>], tensions: Vec<f64>, model: &LumpedModel, omega: f64, residual: f64) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("positions", rows3_array(py, positions)?)?;
    d.set_item("tensions", tensions.into_pyarray(py))?;
    d.set_item("mass", model.mass())?;
    d.set_item("rest_length", model.chain.length / model.links as f64)?;
    d.set_item("omega", omega)?;
    d.set_item("residual", residual)?;
    Ok(d)
}

/// The joints' friction from `(damping, coulomb, smoothing)`, checked; none without.
pub(super) fn friction_of(friction: Option<(f64, f64, f64)>) -> PyResult<JointFriction> {
    friction.map_or(Ok(JointFriction::NONE), |(b, c, s)| JointFriction::new(b, c, s).map_err(to_py))
}

#[pymethods]
impl PyLumpedModel {
    /// `air` is `(density, c_f, c_n)` or `None`; `with_air` linearises about the exact
    /// equilibrium with air instead of the drag-free one; `eigensolver` and `mass` are
    /// names of `EIGENSOLVERS` and `MASSES`; `friction` is `(damping, coulomb, smoothing)`
    /// between the links, or `None`.
    #[new]
    #[pyo3(signature = (chain, links, stiffness, air=None, with_air=false, eigensolver="auto", mass="points", friction=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(chain: PyRef<'_, PyChain>, links: usize, stiffness: f64, air: Option<(f64, f64, f64)>, with_air: bool, eigensolver: &str, mass: &str, friction: Option<(f64, f64, f64)>) -> PyResult<Self> {
        let air = air.map(|(d, f, n)| Air::new(d, f, n)).transpose().map_err(to_py)?;
        let model = LumpedModel::new(chain.inner, links, stiffness, air).map_err(to_py)?;
        let lin = if with_air { Linearisation::WithAir } else { Linearisation::DragFree };
        let model = model.linearised_about(lin).solved_by(named(eigensolver)?).with_masses(named(mass)?);
        Ok(PyLumpedModel { inner: model.with_friction(friction_of(friction)?).map_err(to_py)? })
    }

    /// The exact equilibrium with air: positions `(N+1, 3)`, stretch tensions, residual.
    fn air_equilibrium<'py>(&self, py: Python<'py>, lbar: f64, tbar: f64, c: f64) -> PyResult<Bound<'py, PyDict>> {
        let model = self.inner;
        let (state, tensions, omega) = compute(py, || model.air_equilibrium(&model.chain.point(lbar, tbar, c)?))?;
        let residual = model.residual(omega, &state, &tensions);
        equilibrium_dict(py, &state.positions, tensions, &model, omega, residual)
    }

    /// The Jacobian at the drag-free equilibrium, a Fortran-ordered array (no copy).
    fn jacobian<'py>(&self, py: Python<'py>, lbar: f64, tbar: f64, c: f64) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let model = self.inner;
        let jac = compute(py, || model.equilibrium_jacobian(&model.chain.point(lbar, tbar, c)?))?;
        let n = jac.nrows();
        let data: Vec<f64> = (0..n).flat_map(|j| jac.col_as_slice(j).to_vec()).collect();
        Ok(Array2::from_shape_vec((n, n).f(), data).map_err(internal)?.into_pyarray(py))
    }

    /// Eigenvalues of that Jacobian.
    fn eigenvalues<'py>(&self, py: Python<'py>, lbar: f64, tbar: f64, c: f64) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
        let model = self.inner;
        let ev = compute(py, || eigenvalues(&model.equilibrium_jacobian(&model.chain.point(lbar, tbar, c)?)?))?;
        Ok(ev.into_iter().map(|(re, im)| Complex64::new(re, im)).collect::<Vec<_>>().into_pyarray(py))
    }

    /// `lambda_max` at one cube point.
    fn lambda_max(&self, py: Python<'_>, lbar: f64, tbar: f64, c: f64) -> PyResult<f64> {
        let model = self.inner;
        compute(py, || model.lambda_max_at(&model.chain.point(lbar, tbar, c)?))
    }

    /// Time-domain run from node positions and velocities `(N+1, 3)`, the top following
    /// `(r cos theta, r sin theta, h)` from samples `drive` = `(t, r, r_dot, theta, omega,
    /// h, h_dot)`; `link_model` is a name of `LINK_MODELS`; `friction` the joints'
    /// `(damping, coulomb, smoothing)`. A dict with `t`, `theta`, `positions`
    /// `(frames, N+1, 3)`, `energy`, `max_stretch`, `dt`, `steps`.
    #[pyo3(signature = (x0, v0, drive, duration, output_dt, link_model, dt=None, rtol=1e-6, atol=1e-8, windows=None, friction=None))]
    #[allow(clippy::too_many_arguments)]
    fn simulate<'py>(&self, py: Python<'py>, x0: PyReadonlyArray2<'py, f64>, v0: PyReadonlyArray2<'py, f64>, drive: [PyReadonlyArray1<'py, f64>; 7], duration: f64, output_dt: f64, link_model: &str, dt: Option<f64>, rtol: f64, atol: f64, windows: Option<Vec<(f64, f64)>>, friction: Option<(f64, f64, f64)>) -> PyResult<Bound<'py, PyDict>> {
        let friction = friction_of(friction)?;
        let (x, v, drive, settings) = run_inputs(&x0, &v0, &drive, Settings { output_dt, dt, rtol, atol, windows, friction, ..Settings::rods(output_dt) }, link_model)?;
        let model = self.inner;
        let run = compute(py, || simulate(&model, &x, &v, &drive, duration, &settings))?;
        run_dict(py, run, model.links)
    }

    /// The air force on each rod (N, rows per link) at node positions `x` and velocities
    /// `v` `(N+1, 3)`: the project's model of a link at the airspeed of its middle.
    fn rod_air<'py>(&self, py: Python<'py>, x: PyReadonlyArray2<'py, f64>, v: PyReadonlyArray2<'py, f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (x, v) = (rows3(&x, "x")?, rows3(&v, "v")?);
        if x.len() != v.len() || x.len() < 2 {
            return Err(PyValueError::new_err(format!("x and v must hold the same nodes, at least two ({} and {})", x.len(), v.len())));
        }
        rows3_array(py, &Rods::new(&self.inner).air(&x, &v))
    }

    /// The steady shapes `(n, N+1, 3)` of the configurations `points` (rows `(Lbar, Tbar,
    /// c)`) moved so that the lumped top is at `tops` (rows `(signed r, h)`), in parallel.
    /// With `rods`, the rod chain's steady shapes instead.
    #[pyo3(signature = (points, tops, rods=false))]
    fn steady_shapes<'py>(&self, py: Python<'py>, points: PyReadonlyArray2<'py, f64>, tops: PyReadonlyArray2<'py, f64>, rods: bool) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let (cube, tops) = (self::rows::<3>(&points, "points")?, self::rows::<2>(&tops, "tops")?);
        if cube.len() != tops.len() {
            return Err(PyValueError::new_err(format!("points ({}) and tops ({}) must be equally long", cube.len(), tops.len())));
        }
        let model = self.inner;
        let shapes = compute(py, || {
            let points = cube.iter().enumerate().map(|(i, q)| model.chain.point(q[0], q[1], q[2]).map_err(|e| e.at_element(i))).collect::<Result<Vec<_>>>()?;
            steady::shapes(&model, &points, &tops, rods)
        })?;
        let flat: Vec<f64> = shapes.iter().flat_map(|s| s.iter().flat_map(|x| [x[0], x[1], x[2]])).collect();
        Ok(Array3::from_shape_vec((cube.len(), model.links + 1, 3), flat).map_err(internal)?.into_pyarray(py))
    }

    /// The planner's edge checks: from each `starts` row `(Lbar, Tbar, c)` along the straight
    /// control segment to the `targets` row `(r, omega, h)` (`r` signed); a dict with `outcome` (list of
    /// names of `OUTCOMES`), `end` `(n, 3)`, `max_lambda`, `points`, `lag_gain`,
    /// `transient_gain`, `slowest`, and per leg its branch: `t` (path parameter), `branch`
    /// (rows `(Lbar, Tbar, c)`) and `lambda_along`; a leg's eigenvalues stop at its first
    /// point over `give_up_above`.
    #[pyo3(signature = (starts, targets, max_step, tbar_max, rtol, atol, give_up_above, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn check_edges<'py>(&self, py: Python<'py>, starts: PyReadonlyArray2<'py, f64>, targets: PyReadonlyArray2<'py, f64>, max_step: f64, tbar_max: f64, rtol: f64, atol: f64, give_up_above: f64, threads: Option<usize>) -> PyResult<Bound<'py, PyDict>> {
        let (s, t) = (rows::<3>(&starts, "starts")?, rows::<3>(&targets, "targets")?);
        if s.len() != t.len() {
            return Err(PyValueError::new_err(format!("starts ({}) and targets ({}) must be equally long", s.len(), t.len())));
        }
        let model = self.inner;
        let checks = compute(py, || {
            let tol = Tolerance::new(rtol, atol)?;
            let edges = s.iter().zip(&t).enumerate().map(|(i, (p, w))| Ok((model.chain.point(p[0], p[1], p[2]).map_err(|e| e.at_element(i))?, *w))).collect::<Result<Vec<_>>>()?;
            on_threads(threads, || check_edges(&model, &edges, &Options::new(max_step, tbar_max), &tol, give_up_above))
        })?;
        let d = PyDict::new(py);
        d.set_item("outcome", checks.iter().map(|c| c.branch.outcome.name()).collect::<Vec<_>>())?;
        let end: Vec<Vector3<f64>> = checks.iter().map(|c| c.end()).map(|e| Vector3::new(e.lbar, e.tbar, e.c)).collect();
        d.set_item("end", rows3_array(py, &end)?)?;
        float_column(&d, &checks, "max_lambda", |c| c.max_lambda)?;
        int_column(&d, &checks, "points", |c| c.branch.points.len() as u32)?;
        float_column(&d, &checks, "lag_gain", |c| c.lag_gain)?;
        float_column(&d, &checks, "transient_gain", |c| c.transient_gain)?;
        float_column(&d, &checks, "slowest", |c| c.slowest)?;
        // Each leg's branch, and lambda_max along the part of it evaluated.
        let branches = checks.iter().map(|c| {
            let cube: Vec<Vector3<f64>> = c.branch.points.iter().map(|p| Vector3::new(p.lbar, p.tbar, p.c)).collect();
            Ok((c.branch.t.clone().into_pyarray(py), rows3_array(py, &cube)?, c.lambda.clone().into_pyarray(py)))
        });
        let (t, cube, lambda) = unzip3(branches.collect::<PyResult<Vec<_>>>()?);
        d.set_item("t", t)?;
        d.set_item("branch", cube)?;
        d.set_item("lambda_along", lambda)?;
        Ok(d)
    }

    /// The atlas records of the points `(lbar[i], tbar[i], c[i])`; a dict of arrays.
    #[pyo3(signature = (lbar, tbar, c, rtol, atol, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn sweep<'py>(&self, py: Python<'py>, lbar: PyReadonlyArray1<'py, f64>, tbar: PyReadonlyArray1<'py, f64>, c: PyReadonlyArray1<'py, f64>, rtol: f64, atol: f64, threads: Option<usize>) -> PyResult<Bound<'py, PyDict>> {
        let model = self.inner;
        let out: Vec<Record> = over_points(py, [&lbar, &tbar, &c], (rtol, atol), threads, |l, t, cc, tol| sweep(&model, l, t, cc, tol))?;
        let d = PyDict::new(py);
        record_columns(&d, &out, |q| q)?;
        Ok(d)
    }

    /// [`PyLumpedModel::sweep`] with links doubled per point from `min_links` until the
    /// record converges; also the `CONVERGED_FIELDS` per point.
    #[pyo3(signature = (lbar, tbar, c, rtol, atol, min_links, max_links, lambda_rtol, lambda_atol, stable_below, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn converged_sweep<'py>(&self, py: Python<'py>, lbar: PyReadonlyArray1<'py, f64>, tbar: PyReadonlyArray1<'py, f64>, c: PyReadonlyArray1<'py, f64>, rtol: f64, atol: f64, min_links: usize, max_links: usize, lambda_rtol: f64, lambda_atol: f64, stable_below: f64, threads: Option<usize>) -> PyResult<Bound<'py, PyDict>> {
        let model = self.inner;
        let convergence = Convergence { min_links, max_links, lambda_rtol, lambda_atol, stable_below };
        let out: Vec<Converged> = over_points(py, [&lbar, &tbar, &c], (rtol, atol), threads, |l, t, cc, tol| converged_sweep(&model, l, t, cc, tol, &convergence))?;
        let d = PyDict::new(py);
        record_columns(&d, &out, |q| &q.record)?;
        int_column(&d, &out, CONVERGED_FIELDS[0], |q| q.links as u32)?;
        d.set_item(CONVERGED_FIELDS[1], out.iter().map(|q| q.converged).collect::<Vec<bool>>().into_pyarray(py))?;
        Ok(d)
    }
}
