//! The extension module `rotchain._core`: thin bindings that the Python package wraps.
//!
//! Every entry point releases the GIL while Rust computes, turns [`Error`] into
//! `ValueError` (bad input) or `rotchain.ConvergenceError` (a solver gave up), and catches
//! panics so that none crosses into Python. Arrays come back as numpy arrays that own the
//! Rust buffers (no copy).

use crate::chain::{Chain, Controls};
use crate::continuation::{fold_determinant, follow, Options, Outcome};
use crate::dynamics::{Air, Linearisation, LumpedModel};
use crate::legs::check_edges;
use crate::stability::{eigenvalues, Eigensolver};
use crate::sweep::{converged_sweep, sweep, Converged, Convergence, Record};
use crate::error::{Error, Result};
use crate::inverse::{solve_controls, Search};
use crate::lumped::{equilibrium, Masses};
use crate::ode::Tolerance;
use crate::shape::{profile, FixedEnd, Point};
use crate::ensemble::{ensemble, Perturbation};
use crate::rods::Rods;
use crate::steady;
use crate::simulation::{simulate, Drive, LinkModel, Run, Settings};
use crate::shooting::{shoot, Scan};
use numpy::ndarray::{Array2, ShapeBuilder};
use numpy::{Complex64, IntoPyArray, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};

pyo3::create_exception!(
    _core,
    ConvergenceError,
    PyRuntimeError,
    "A numerical method of rotchain did not converge; the message says which and where."
);

fn to_py(e: Error) -> PyErr {
    match e {
        Error::InvalidParameter { .. } => PyValueError::new_err(e.to_string()),
        Error::NotConverged(_) => ConvergenceError::new_err(e.to_string()),
    }
}

/// Runs `f` without the GIL; errors become Python exceptions and a panic a RuntimeError.
fn compute<T: Send>(py: Python<'_>, f: impl FnOnce() -> Result<T> + Send) -> PyResult<T> {
    match py.detach(|| catch_unwind(AssertUnwindSafe(f))) {
        Ok(r) => r.map_err(to_py),
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            Err(PyRuntimeError::new_err(format!("internal error in rotchain (please report): {what}")))
        }
    }
}

/// Runs `f` on a rayon pool of `threads` threads (`None`: the global pool).
fn on_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> Result<T> + Send) -> Result<T> {
    match threads {
        None => f(),
        Some(n) => {
            crate::error::check_count("threads", n, 1, 4096)?;
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| Error::NotConverged(format!("could not start {n} threads: {e}")))?;
            pool.install(f)
        }
    }
}

/// `f` over the points of three 1-D arrays with the tolerances `(rtol, atol)`, on
/// `threads` threads, without the GIL.
fn over_points<T: Send>(
    py: Python<'_>,
    arrays: [&PyReadonlyArray1<'_, f64>; 3],
    rtol: f64,
    atol: f64,
    threads: Option<usize>,
    f: impl Fn(&[f64], &[f64], &[f64], &Tolerance) -> Result<Vec<T>> + Send + Sync,
) -> PyResult<Vec<T>> {
    let [l, t, c] = [arrays[0].as_slice()?, arrays[1].as_slice()?, arrays[2].as_slice()?];
    compute(py, || {
        let tol = Tolerance::new(rtol, atol)?;
        on_threads(threads, || f(l, t, c, &tol))
    })
}

fn outcome_name(o: Outcome) -> &'static str {
    match o {
        Outcome::Reached => "reached",
        Outcome::Fold => "fold",
        Outcome::LeftCube => "left the cube",
    }
}

fn masses_of(name: &str) -> PyResult<Masses> {
    match name {
        "points" => Ok(Masses::Points),
        "rods" => Ok(Masses::Rods),
        other => Err(PyValueError::new_err(format!("mass = '{other}' is not one of 'points', 'rods'"))),
    }
}

fn fixed_end(name: &str) -> PyResult<FixedEnd> {
    match name {
        "bottom" => Ok(FixedEnd::Bottom),
        "top" => Ok(FixedEnd::Top),
        other => Err(PyValueError::new_err(format!("fixed_end = {other:?} is not one of 'bottom', 'top'"))),
    }
}

/// Sets `dict[name] = [f(row) for row in rows]` as a float64 array (moved, not copied).
fn float_column<T>(d: &Bound<'_, PyDict>, rows: &[T], name: &str, f: impl Fn(&T) -> f64) -> PyResult<()> {
    d.set_item(name, rows.iter().map(f).collect::<Vec<f64>>().into_pyarray(d.py()))
}

/// Sets `dict[name]` as an int64 array.
fn int_column<T>(d: &Bound<'_, PyDict>, rows: &[T], name: &str, f: impl Fn(&T) -> u32) -> PyResult<()> {
    d.set_item(name, rows.iter().map(|r| f(r) as i64).collect::<Vec<i64>>().into_pyarray(d.py()))
}

/// Rows of three (node positions, cube points) as an `(n, 3)` array.
fn rows3_array<'py>(py: Python<'py>, x: &[nalgebra::Vector3<f64>]) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    let flat: Vec<f64> = x.iter().flat_map(|p| [p[0], p[1], p[2]]).collect();
    let arr = Array2::from_shape_vec((x.len(), 3), flat).map_err(|e| PyRuntimeError::new_err(format!("internal error in rotchain: {e}")))?;
    Ok(arr.into_pyarray(py))
}

/// The Rust side of `rotchain.Chain`.
#[pyclass(name = "Chain", module = "rotchain._core", frozen)]
struct PyChain {
    inner: Chain,
}

#[pymethods]
impl PyChain {
    #[new]
    fn new(length: f64, density: f64, diameter: f64, g: f64, fixed_end: &str) -> PyResult<Self> {
        let end = self::fixed_end(fixed_end)?;
        Ok(PyChain { inner: Chain::new(length, density, diameter, g, end).map_err(to_py)? })
    }

    /// `Lbar = L omega^2 / g`.
    fn lbar(&self, omega: f64) -> PyResult<f64> {
        self.inner.lbar(omega).map_err(to_py)
    }

    /// Forward map over three equally long 1-D arrays; a dict of arrays.
    #[pyo3(signature = (lbar, tbar, c, rtol, atol, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn forward<'py>(
        &self,
        py: Python<'py>,
        lbar: PyReadonlyArray1<'py, f64>,
        tbar: PyReadonlyArray1<'py, f64>,
        c: PyReadonlyArray1<'py, f64>,
        rtol: f64,
        atol: f64,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let chain = self.inner;
        let out: Vec<Controls> = over_points(py, [&lbar, &tbar, &c], rtol, atol, threads, |l, t, cc, tol| chain.forward_many(l, t, cc, tol))?;
        let d = PyDict::new(py);
        float_column(&d, &out, "r", |q| q.r)?;
        float_column(&d, &out, "omega", |q| q.omega)?;
        float_column(&d, &out, "h", |q| q.h)?;
        float_column(&d, &out, "T", |q| q.t)?;
        float_column(&d, &out, "max_tension", |q| q.max_tension)?;
        int_column(&d, &out, "crossings", |q| q.crossings)?;
        int_column(&d, &out, "lobes", |q| q.lobes)?;
        Ok(d)
    }

    /// `det d(r, h) / d(Tbar, c)` (m^2) over three equally long 1-D arrays.
    #[pyo3(signature = (lbar, tbar, c, rtol, atol, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn fold_determinant<'py>(
        &self,
        py: Python<'py>,
        lbar: PyReadonlyArray1<'py, f64>,
        tbar: PyReadonlyArray1<'py, f64>,
        c: PyReadonlyArray1<'py, f64>,
        rtol: f64,
        atol: f64,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        let chain = self.inner;
        let out = over_points(py, [&lbar, &tbar, &c], rtol, atol, threads, |l, t, cc, tol| chain.map_points(l, t, cc, |p| fold_determinant(&chain, p, tol)))?;
        Ok(out.into_pyarray(py))
    }

    /// One configuration with its shape sampled at `n_points` arclengths; a dict.
    fn configuration<'py>(
        &self,
        py: Python<'py>,
        lbar: f64,
        tbar: f64,
        c: f64,
        n_points: usize,
        rtol: f64,
        atol: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let chain = self.inner;
        let (p, prof) = compute(py, || {
            let p = chain.point(lbar, tbar, c)?;
            Ok((p, profile(chain.fixed_end, &p, n_points, &Tolerance::new(rtol, atol)?)?))
        })?;
        let q = chain.controls(&p, &prof.summary);
        let (ls, fs) = (chain.length_scale(lbar), chain.force_scale(lbar));
        let scaled = |v: Vec<f64>, k: f64| v.into_iter().map(|x| x * k).collect::<Vec<f64>>().into_pyarray(py);
        let d = PyDict::new(py);
        d.set_item("omega", q.omega)?;
        d.set_item("T", q.t)?;
        d.set_item("r", q.r)?;
        d.set_item("h", q.h)?;
        d.set_item("crossings", q.crossings)?;
        d.set_item("lobes", q.lobes)?;
        d.set_item("max_tension", q.max_tension)?;
        d.set_item("s", scaled(prof.s, ls))?;
        d.set_item("rho", scaled(prof.rho, ls))?;
        d.set_item("z", scaled(prof.z, ls))?;
        d.set_item("tension", scaled(prof.tension, fs))?;
        Ok(d)
    }

    /// Every `Tbar` with attachment radius `r` at `omega` and bottom slope `c`.
    #[allow(clippy::too_many_arguments)]
    fn shoot(
        &self,
        py: Python<'_>,
        r: f64,
        omega: f64,
        c: f64,
        tbar_min: f64,
        tbar_max: f64,
        n_scan: usize,
        rtol: f64,
        atol: f64,
    ) -> PyResult<(f64, Vec<f64>)> {
        let chain = self.inner;
        compute(py, || {
            let lbar = chain.lbar(omega)?;
            let target = crate::error::check_open("r", r, f64::NEG_INFINITY, f64::INFINITY)? / chain.length_scale(lbar);
            let scan = Scan { tbar_min, tbar_max, n_scan };
            Ok((lbar, shoot(chain.fixed_end, lbar, target, c, &scan, &Tolerance::new(rtol, atol)?)?))
        })
    }

    /// Every `(Lbar, Tbar, c)` in the search box produced by the controls `(r, omega, h)`.
    #[allow(clippy::too_many_arguments)]
    fn solve_controls(
        &self,
        py: Python<'_>,
        r: f64,
        omega: f64,
        h: f64,
        tbar_min: f64,
        tbar_max: f64,
        c_min: f64,
        c_max: f64,
        n_tbar: usize,
        n_c: usize,
        rtol: f64,
        atol: f64,
    ) -> PyResult<Vec<(f64, f64, f64)>> {
        let chain = self.inner;
        compute(py, || {
            let lbar = chain.lbar(omega)?;
            crate::error::check_open("r", r, f64::NEG_INFINITY, f64::INFINITY)?;
            crate::error::check_open("h", h, f64::NEG_INFINITY, f64::INFINITY)?;
            let ls = chain.length_scale(lbar);
            let search = Search { tbar_min, tbar_max, c_min, c_max, n_tbar, n_c };
            let pts = solve_controls(chain.fixed_end, lbar, r / ls, h / ls, &search, &Tolerance::new(rtol, atol)?)?;
            Ok(pts.into_iter().map(|p: Point| (p.lbar, p.tbar, p.c)).collect())
        })
    }

    /// Follows the branch through `(lbar, tbar, c)` along the control path through
    /// `waypoints` (`(r, omega, h)` rows, `r` signed); `(t, Lbar, Tbar, c, outcome)`.
    #[allow(clippy::too_many_arguments, clippy::type_complexity)]
    fn follow(
        &self,
        py: Python<'_>,
        lbar: f64,
        tbar: f64,
        c: f64,
        waypoints: Vec<(f64, f64, f64)>,
        max_step: f64,
        min_step: f64,
        tbar_max: f64,
        rtol: f64,
        atol: f64,
    ) -> PyResult<(Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, &'static str)> {
        let chain = self.inner;
        let br = compute(py, || {
            let start = chain.point(lbar, tbar, c)?;
            let w: Vec<[f64; 3]> = waypoints.iter().map(|&(r, o, h)| [r, o, h]).collect();
            follow(&chain, &start, &w, &Options { max_step, min_step, tbar_max }, &Tolerance::new(rtol, atol)?)
        })?;
        let outcome = outcome_name(br.outcome);
        let col = |f: fn(&Point) -> f64| br.points.iter().map(f).collect::<Vec<f64>>();
        Ok((br.t.clone(), col(|p| p.lbar), col(|p| p.tbar), col(|p| p.c), outcome))
    }

    /// The drag-free lumped equilibrium with link masses `mass` (`points` or `rods`); a dict
    /// with positions `(N+1, 3)` and tensions `(N,)`.
    #[pyo3(signature = (lbar, tbar, c, links, stiffness, mass="points"))]
    fn lumped<'py>(&self, py: Python<'py>, lbar: f64, tbar: f64, c: f64, links: usize, stiffness: f64, mass: &str) -> PyResult<Bound<'py, PyDict>> {
        let chain = self.inner;
        let masses = masses_of(mass)?;
        let eq = compute(py, || equilibrium(&chain, &chain.point(lbar, tbar, c)?, links, stiffness, masses))?;
        let residual = eq.residual(&chain);
        let d = PyDict::new(py);
        d.set_item("positions", rows3_array(py, &eq.positions)?)?;
        d.set_item("tensions", eq.tensions().into_pyarray(py))?;
        d.set_item("mass", eq.mass)?;
        d.set_item("rest_length", eq.rest_length)?;
        d.set_item("omega", eq.omega)?;
        d.set_item("residual", residual)?;
        Ok(d)
    }
}

/// Rows of a `(n, 3)` array as vectors.
fn rows3(a: &PyReadonlyArray2<'_, f64>, name: &str) -> PyResult<Vec<nalgebra::Vector3<f64>>> {
    let a = a.as_array();
    if a.ncols() != 3 {
        return Err(PyValueError::new_err(format!("{name} must have 3 columns, has {}", a.ncols())));
    }
    Ok(a.rows().into_iter().map(|r| nalgebra::Vector3::new(r[0], r[1], r[2])).collect())
}

/// The drive from its seven sample columns `(t, r, r_dot, theta, omega, h, h_dot)`.
fn drive_of(columns: &[PyReadonlyArray1<'_, f64>; 7]) -> PyResult<Drive> {
    let col = |i: usize| -> PyResult<Vec<f64>> { Ok(columns[i].as_slice()?.to_vec()) };
    Ok(Drive { t: col(0)?, r: col(1)?, r_dot: col(2)?, theta: col(3)?, omega: col(4)?, h: col(5)?, h_dot: col(6)?, offsets: None })
}

/// A run's start, drive and settings from the binding's arguments.
type RunInputs = (Vec<nalgebra::Vector3<f64>>, Vec<nalgebra::Vector3<f64>>, Drive, Settings);

fn run_inputs(x0: &PyReadonlyArray2<'_, f64>, v0: &PyReadonlyArray2<'_, f64>, drive: &[PyReadonlyArray1<'_, f64>; 7], settings: Settings, link_model: &str) -> PyResult<RunInputs> {
    Ok((rows3(x0, "x0")?, rows3(v0, "v0")?, drive_of(drive)?, Settings { link_model: link_model_of(link_model)?, ..settings }))
}

fn link_model_of(name: &str) -> PyResult<LinkModel> {
    match name {
        "rods" => Ok(LinkModel::Rods),
        "springs" => Ok(LinkModel::Springs),
        other => Err(PyValueError::new_err(format!("link_model = {other:?} is not one of 'rods', 'springs'"))),
    }
}

/// A run as a dict of numpy arrays.
fn run_dict<'py>(py: Python<'py>, run: Run, links: usize) -> PyResult<Bound<'py, PyDict>> {
    let frames = run.t.len();
    let positions = numpy::ndarray::Array3::from_shape_vec((frames, links + 1, 3), run.positions)
        .map_err(|e| PyRuntimeError::new_err(format!("internal error in rotchain: {e}")))?;
    let d = PyDict::new(py);
    d.set_item("t", run.t.into_pyarray(py))?;
    d.set_item("theta", run.theta.into_pyarray(py))?;
    d.set_item("positions", positions.into_pyarray(py))?;
    d.set_item("energy", run.energy.into_pyarray(py))?;
    d.set_item("max_stretch", run.max_stretch.into_pyarray(py))?;
    d.set_item("dt", run.dt)?;
    d.set_item("steps", run.steps)?;
    Ok(d)
}

/// The Rust side of `rotchain.LumpedModel`.
#[pyclass(name = "LumpedModel", module = "rotchain._core", frozen)]
struct PyLumpedModel {
    inner: LumpedModel,
}

#[pymethods]
impl PyLumpedModel {
    /// `air` is `(density, c_f, c_n)` or `None`; `with_air` linearises about the exact
    /// equilibrium with air instead of the drag-free one; `eigensolver` is `dense`,
    /// `structured` or `auto`; `mass` is `points` or `rods`.
    #[new]
    #[pyo3(signature = (chain, links, stiffness, air=None, with_air=false, eigensolver="auto", mass="points"))]
    #[allow(clippy::too_many_arguments)]
    fn new(chain: PyRef<'_, PyChain>, links: usize, stiffness: f64, air: Option<(f64, f64, f64)>, with_air: bool, eigensolver: &str, mass: &str) -> PyResult<Self> {
        let air = air.map(|(d, f, n)| Air::new(d, f, n)).transpose().map_err(to_py)?;
        let model = LumpedModel::new(chain.inner, links, stiffness, air).map_err(to_py)?;
        let lin = if with_air { Linearisation::WithAir } else { Linearisation::DragFree };
        let solver = match eigensolver {
            "dense" => Eigensolver::Dense,
            "structured" => Eigensolver::Structured,
            "auto" => Eigensolver::Auto,
            other => return Err(PyValueError::new_err(format!("eigensolver = {other:?} is not one of dense, structured, auto"))),
        };
        Ok(PyLumpedModel { inner: model.linearised_about(lin).solved_by(solver).with_masses(masses_of(mass)?) })
    }

    /// The exact equilibrium with air: positions `(N+1, 3)`, stretch tensions, residual.
    fn air_equilibrium<'py>(&self, py: Python<'py>, lbar: f64, tbar: f64, c: f64) -> PyResult<Bound<'py, PyDict>> {
        let model = self.inner;
        let (state, tensions, omega) = compute(py, || model.air_equilibrium(&model.chain.point(lbar, tbar, c)?))?;
        let residual = model.accelerations(omega, &state, &tensions).iter().map(|a| a.norm()).fold(0.0, f64::max) / model.chain.g;
        let d = PyDict::new(py);
        d.set_item("positions", rows3_array(py, &state.positions)?)?;
        d.set_item("tensions", tensions.into_pyarray(py))?;
        d.set_item("mass", model.mass())?;
        d.set_item("rest_length", model.chain.length / model.links as f64)?;
        d.set_item("omega", omega)?;
        d.set_item("residual", residual)?;
        Ok(d)
    }

    /// The Jacobian at the drag-free equilibrium, a Fortran-ordered array (no copy).
    fn jacobian<'py>(&self, py: Python<'py>, lbar: f64, tbar: f64, c: f64) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let model = self.inner;
        let jac = compute(py, || model.equilibrium_jacobian(&model.chain.point(lbar, tbar, c)?))?;
        let n = jac.nrows();
        let data: Vec<f64> = (0..n).flat_map(|j| jac.col_as_slice(j).to_vec()).collect();
        let arr = Array2::from_shape_vec((n, n).f(), data)
            .map_err(|e| PyRuntimeError::new_err(format!("internal error in rotchain: {e}")))?;
        Ok(arr.into_pyarray(py))
    }

    /// Eigenvalues of that Jacobian.
    fn eigenvalues<'py>(&self, py: Python<'py>, lbar: f64, tbar: f64, c: f64) -> PyResult<Bound<'py, numpy::PyArray1<Complex64>>> {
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
    /// h, h_dot)`; `link_model` is `rods` or `springs`. A dict with `t`, `theta`,
    /// `positions` `(frames, N+1, 3)`, `energy`, `max_stretch`, `dt`, `steps`.
    #[pyo3(signature = (x0, v0, drive, duration, output_dt, link_model, dt=None, rtol=1e-6, atol=1e-8, windows=None))]
    #[allow(clippy::too_many_arguments)]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        x0: PyReadonlyArray2<'py, f64>,
        v0: PyReadonlyArray2<'py, f64>,
        drive: [PyReadonlyArray1<'py, f64>; 7],
        duration: f64,
        output_dt: f64,
        link_model: &str,
        dt: Option<f64>,
        rtol: f64,
        atol: f64,
        windows: Option<Vec<(f64, f64)>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (x, v, drive, settings) = run_inputs(&x0, &v0, &drive, Settings { output_dt, dt, rtol, atol, windows, ..Settings::rods(output_dt) }, link_model)?;
        let model = self.inner;
        let run = compute(py, || simulate(&model, &x, &v, &drive, duration, &settings))?;
        run_dict(py, run, model.links)
    }

    /// `runs` perturbed simulations in parallel (see `simulate`); perturbations `velocity`
    /// (m/s), `timing` (relative), `controls` (m) at knots `knots` s apart. A list of the
    /// runs' dicts, each with its `timing` factor.
    #[pyo3(signature = (x0, v0, drive, duration, output_dt, link_model, runs, seed, velocity, timing, controls, knots, rtol=1e-6, atol=1e-8, windows=None, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn ensemble<'py>(
        &self,
        py: Python<'py>,
        x0: PyReadonlyArray2<'py, f64>,
        v0: PyReadonlyArray2<'py, f64>,
        drive: [PyReadonlyArray1<'py, f64>; 7],
        duration: f64,
        output_dt: f64,
        link_model: &str,
        runs: usize,
        seed: u64,
        velocity: f64,
        timing: f64,
        controls: f64,
        knots: f64,
        rtol: f64,
        atol: f64,
        windows: Option<Vec<(f64, f64)>>,
        threads: Option<usize>,
    ) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let (x, v, drive, settings) = run_inputs(&x0, &v0, &drive, Settings { output_dt, rtol, atol, windows, ..Settings::rods(output_dt) }, link_model)?;
        let p = Perturbation { velocity, timing, controls, knots };
        let model = self.inner;
        let members = compute(py, || on_threads(threads, || ensemble(&model, &x, &v, &drive, duration, &settings, &p, runs, seed)))?;
        members
            .into_iter()
            .map(|m| {
                let d = run_dict(py, m.run, model.links)?;
                d.set_item("timing", m.timing)?;
                Ok(d)
            })
            .collect()
    }

    /// The air force on each rod (N, rows per link) at node positions `x` and velocities
    /// `v` `(N+1, 3)`: the project's model of a link at the airspeed of its middle.
    fn rod_air<'py>(&self, py: Python<'py>, x: PyReadonlyArray2<'py, f64>, v: PyReadonlyArray2<'py, f64>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let (x, v) = (rows3(&x, "x")?, rows3(&v, "v")?);
        if x.len() != v.len() || x.len() < 2 {
            return Err(PyValueError::new_err(format!("x and v must hold the same nodes, at least two ({} and {})", x.len(), v.len())));
        }
        let rods = Rods::new(&self.inner);
        rows3_array(py, &rods.air(&x, &v))
    }

    /// The steady shapes `(n, N+1, 3)` of the configurations `points` (rows `(Lbar, Tbar,
    /// c)`) moved so that the lumped top is at `tops` (rows `(signed r, h)`), in parallel.
    /// With `rods`, the rod chain's steady shapes instead.
    #[pyo3(signature = (points, tops, rods=false))]
    fn steady_shapes<'py>(&self, py: Python<'py>, points: PyReadonlyArray2<'py, f64>, tops: PyReadonlyArray2<'py, f64>, rods: bool) -> PyResult<Bound<'py, numpy::PyArray3<f64>>> {
        let (p, top) = (points.as_array(), tops.as_array());
        if p.ncols() != 3 || top.ncols() != 2 || p.nrows() != top.nrows() {
            return Err(PyValueError::new_err(format!("points {:?} and tops {:?} must be equally long rows of 3 and 2", p.shape(), top.shape())));
        }
        let rows: Vec<[f64; 5]> = (0..p.nrows()).map(|i| [p[(i, 0)], p[(i, 1)], p[(i, 2)], top[(i, 0)], top[(i, 1)]]).collect();
        let model = self.inner;
        let shapes = compute(py, || {
            rows.par_iter()
                .enumerate()
                .map(|(i, q)| {
                    let shape = |pt: Point| if rods { steady::rods(&model, &pt, q[3], q[4]).map(|s| s.0) } else { steady::springs(&model, &pt, q[3], q[4]) };
                    model.chain.point(q[0], q[1], q[2]).and_then(shape).map_err(|e| e.at_element(i))
                })
                .collect::<Result<Vec<_>>>()
        })?;
        let flat: Vec<f64> = shapes.iter().flat_map(|s| s.iter().flat_map(|x| [x[0], x[1], x[2]])).collect();
        let arr = numpy::ndarray::Array3::from_shape_vec((rows.len(), model.links + 1, 3), flat)
            .map_err(|e| PyRuntimeError::new_err(format!("internal error in rotchain: {e}")))?;
        Ok(arr.into_pyarray(py))
    }

    /// The planner's edge checks: from each `starts` row `(Lbar, Tbar, c)` along the straight
    /// control segment to the `targets` row `(r, omega, h)` (`r` signed); a dict with `outcome` (list of
    /// str), `end` `(n, 3)`, `max_lambda`, `points`, `lag_gain`, `transient_gain`, `slowest`,
    /// and per leg its branch: `t` (path parameter), `branch` (rows `(Lbar, Tbar, c)`) and
    /// `lambda_along`; a leg's eigenvalues stop at its first point over `give_up_above`.
    #[pyo3(signature = (starts, targets, max_step, tbar_max, rtol, atol, give_up_above, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn check_edges<'py>(
        &self,
        py: Python<'py>,
        starts: PyReadonlyArray2<'py, f64>,
        targets: PyReadonlyArray2<'py, f64>,
        max_step: f64,
        tbar_max: f64,
        rtol: f64,
        atol: f64,
        give_up_above: f64,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (s, t) = (starts.as_array(), targets.as_array());
        if s.ncols() != 3 || t.ncols() != 3 || s.nrows() != t.nrows() {
            return Err(PyValueError::new_err(format!("starts {:?} and targets {:?} must be equally long rows of 3", s.shape(), t.shape())));
        }
        let model = self.inner;
        let rows: Vec<([f64; 3], [f64; 3])> = (0..s.nrows()).map(|i| ([s[(i, 0)], s[(i, 1)], s[(i, 2)]], [t[(i, 0)], t[(i, 1)], t[(i, 2)]])).collect();
        let checks = compute(py, || {
            let tol = Tolerance::new(rtol, atol)?;
            let edges = rows
                .iter()
                .enumerate()
                .map(|(i, (p, w))| Ok((model.chain.point(p[0], p[1], p[2]).map_err(|e| e.at_element(i))?, *w)))
                .collect::<Result<Vec<_>>>()?;
            let options = Options { max_step, min_step: 1e-7 * max_step, tbar_max };
            on_threads(threads, || check_edges(&model, &edges, &options, &tol, give_up_above))
        })?;
        let d = PyDict::new(py);
        d.set_item("outcome", checks.iter().map(|c| outcome_name(c.branch.outcome)).collect::<Vec<_>>())?;
        let end: Vec<nalgebra::Vector3<f64>> = checks.iter().map(|c| c.end()).map(|e| nalgebra::Vector3::new(e.lbar, e.tbar, e.c)).collect();
        d.set_item("end", rows3_array(py, &end)?)?;
        float_column(&d, &checks, "max_lambda", |c| c.max_lambda)?;
        int_column(&d, &checks, "points", |c| c.branch.points.len() as u32)?;
        // Each leg's branch, and lambda_max along the part of it evaluated.
        let branches = checks.iter().map(|c| {
            let cube: Vec<nalgebra::Vector3<f64>> = c.branch.points.iter().map(|p| nalgebra::Vector3::new(p.lbar, p.tbar, p.c)).collect();
            Ok((c.branch.t.clone().into_pyarray(py), rows3_array(py, &cube)?, c.lambda.clone().into_pyarray(py)))
        });
        let (t, cube, lambda): (Vec<_>, Vec<_>, Vec<_>) = unzip3(branches.collect::<PyResult<Vec<_>>>()?);
        d.set_item("t", t)?;
        d.set_item("branch", cube)?;
        d.set_item("lambda_along", lambda)?;
        float_column(&d, &checks, "lag_gain", |c| c.lag_gain)?;
        float_column(&d, &checks, "transient_gain", |c| c.transient_gain)?;
        float_column(&d, &checks, "slowest", |c| c.slowest)?;
        Ok(d)
    }

    /// The atlas records of the points `(lbar[i], tbar[i], c[i])`; a dict of arrays.
    #[pyo3(signature = (lbar, tbar, c, rtol, atol, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn sweep<'py>(
        &self,
        py: Python<'py>,
        lbar: PyReadonlyArray1<'py, f64>,
        tbar: PyReadonlyArray1<'py, f64>,
        c: PyReadonlyArray1<'py, f64>,
        rtol: f64,
        atol: f64,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let model = self.inner;
        let out: Vec<Record> = over_points(py, [&lbar, &tbar, &c], rtol, atol, threads, |l, t, cc, tol| sweep(&model, l, t, cc, tol))?;
        let d = PyDict::new(py);
        record_columns(&d, &out, |q| q)?;
        Ok(d)
    }

    /// [`PyLumpedModel::sweep`] with links doubled per point until the record converges;
    /// also `links` and `converged` per point.
    #[pyo3(signature = (lbar, tbar, c, rtol, atol, min_links, max_links, lambda_rtol, lambda_atol, stable_below, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn converged_sweep<'py>(
        &self,
        py: Python<'py>,
        lbar: PyReadonlyArray1<'py, f64>,
        tbar: PyReadonlyArray1<'py, f64>,
        c: PyReadonlyArray1<'py, f64>,
        rtol: f64,
        atol: f64,
        min_links: usize,
        max_links: usize,
        lambda_rtol: f64,
        lambda_atol: f64,
        stable_below: f64,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let model = self.inner;
        let convergence = Convergence { min_links, max_links, lambda_rtol, lambda_atol, stable_below };
        let out: Vec<Converged> = over_points(py, [&lbar, &tbar, &c], rtol, atol, threads, |l, t, cc, tol| converged_sweep(&model, l, t, cc, tol, &convergence))?;
        let d = PyDict::new(py);
        record_columns(&d, &out, |q| &q.record)?;
        int_column(&d, &out, "links", |q| q.links as u32)?;
        d.set_item("converged", out.iter().map(|q| q.converged).collect::<Vec<bool>>().into_pyarray(py))?;
        Ok(d)
    }
}

/// Three lists from a list of triples.
fn unzip3<A, B, C>(rows: Vec<(A, B, C)>) -> (Vec<A>, Vec<B>, Vec<C>) {
    let mut out = (Vec::with_capacity(rows.len()), Vec::with_capacity(rows.len()), Vec::with_capacity(rows.len()));
    for (a, b, c) in rows {
        out.0.push(a);
        out.1.push(b);
        out.2.push(c);
    }
    out
}

/// The atlas's columns of records (MODEL.md section 4), one array each.
fn record_columns<T>(d: &Bound<'_, PyDict>, rows: &[T], get: impl Fn(&T) -> &Record) -> PyResult<()> {
    float_column(d, rows, "lambda_max", |q| get(q).lambda_max)?;
    int_column(d, rows, "crossings", |q| get(q).crossings)?;
    int_column(d, rows, "lobes", |q| get(q).lobes)?;
    float_column(d, rows, "r", |q| get(q).r)?;
    float_column(d, rows, "h", |q| get(q).h)?;
    float_column(d, rows, "r_discrete", |q| get(q).r_discrete)?;
    float_column(d, rows, "h_discrete", |q| get(q).h_discrete)?;
    float_column(d, rows, "omega", |q| get(q).omega)?;
    float_column(d, rows, "T", |q| get(q).t)?;
    float_column(d, rows, "max_tension", |q| get(q).max_tension)
}

/// The top's motion along the drive `(t, r, r_dot, theta, omega, h, h_dot)` at `times`:
/// positions and velocities `(n, 3)` and the drive's angle, as the simulations see it.
#[pyfunction]
fn top_motion<'py>(
    py: Python<'py>,
    drive: [PyReadonlyArray1<'py, f64>; 7],
    times: PyReadonlyArray1<'py, f64>,
) -> PyResult<(Bound<'py, numpy::PyArray2<f64>>, Bound<'py, numpy::PyArray2<f64>>, Bound<'py, numpy::PyArray1<f64>>)> {
    let drive = drive_of(&drive)?;
    let times = times.as_slice()?.to_vec();
    let motion = compute(py, || {
        drive.check()?;
        let (mut k, mut ko) = (0, 0);
        Ok(times.iter().map(|&t| drive.at(t, &mut k, &mut ko)).collect::<Vec<_>>())
    })?;
    let positions: Vec<_> = motion.iter().map(|m| m.position).collect();
    let velocities: Vec<_> = motion.iter().map(|m| m.velocity).collect();
    let theta: Vec<f64> = motion.iter().map(|m| m.theta).collect();
    Ok((rows3_array(py, &positions)?, rows3_array(py, &velocities)?, theta.into_pyarray(py)))
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(top_motion, m)?)?;
    m.add_class::<PyChain>()?;
    m.add_class::<PyLumpedModel>()?;
    m.add("ConvergenceError", m.py().get_type::<ConvergenceError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
