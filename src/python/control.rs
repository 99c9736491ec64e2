//! Control on `rotchain._core.LumpedModel`: the chain as a plant, its linearisation with
//! the top's acceleration as input, and runs with the loop closed.

use super::convert::{rows3_array, run_dict, run_inputs};
use super::errors::{compute, internal, on_threads, to_py};
use crate::error::Error;
use super::lumped::{friction_of, PyLumpedModel};
use crate::control::closed_loop::{simulate_closed, Discrete, Limits, Schedule, Sensing};
use crate::control::feedback::Check;
use crate::control::held_atlas::{held_sweep, LoopDesign};
use crate::control::kalman::Noise;
use crate::control::lqr::Weights;
use crate::control::plant::plant;
use crate::control::run_plants::run_plants;
use crate::control::sampled::Sampling;
use crate::simulation::simulator::Settings;
use faer::Mat;
use numpy::ndarray::{Array2, ShapeBuilder};
use nalgebra::Vector3;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A numpy matrix as a dense one.
fn matrix(a: &PyReadonlyArray2<'_, f64>) -> Mat<f64> {
    let a = a.as_array();
    Mat::from_fn(a.nrows(), a.ncols(), |r, c| a[(r, c)])
}

/// The controller `(A, B, C, D)` from numpy matrices.
type System<'py> = (PyReadonlyArray2<'py, f64>, PyReadonlyArray2<'py, f64>, PyReadonlyArray2<'py, f64>, PyReadonlyArray2<'py, f64>);

/// A dense matrix as a Fortran-ordered numpy array (no copy).
fn array<'py>(py: Python<'py>, m: &Mat<f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let data: Vec<f64> = (0..m.ncols()).flat_map(|j| m.col_as_slice(j).to_vec()).collect();
    Ok(Array2::from_shape_vec((m.nrows(), m.ncols()).f(), data).map_err(internal)?.into_pyarray(py))
}

#[pymethods]
impl PyLumpedModel {
    /// The plant at a configuration: `a` and `b` of `d state/dt = a state + b u`, state
    /// `[x_1 .. x_n, xdot_1 .. xdot_n, delta, delta']`, `u` the top's acceleration; the
    /// equilibrium's `positions` `(N+1, 3)` and `omega`.
    fn plant<'py>(&self, py: Python<'py>, lbar: f64, tbar: f64, c: f64) -> PyResult<Bound<'py, PyDict>> {
        let model = self.inner;
        let pl = compute(py, || plant(&model, &model.chain.configuration(lbar, tbar, c)?))?;
        let d = PyDict::new(py);
        d.set_item("a", array(py, &pl.a)?)?;
        d.set_item("b", array(py, &pl.b)?)?;
        d.set_item("positions", rows3_array(py, &pl.equilibrium.positions)?)?;
        d.set_item("omega", pl.omega)?;
        Ok(d)
    }

    /// The plants along a run: the rods simulated open loop from `x0`, `v0` (inertial
    /// frame) along `trajectory` with `friction`, linearised at `times` (s, ascending from 0
    /// on). One dict per time: `t`, `a`, `b` (as [`plant`]), the run's rotating-frame
    /// `positions` and `velocities` `(N+1, 3)`, its link `tensions` (N) and `omega`.
    #[pyo3(signature = (x0, v0, trajectory, times, rtol=1e-6, atol=1e-8, friction=None))]
    #[allow(clippy::too_many_arguments)]
    fn run_plants<'py>(&self, py: Python<'py>, x0: PyReadonlyArray2<'py, f64>, v0: PyReadonlyArray2<'py, f64>, trajectory: [PyReadonlyArray1<'py, f64>; 7], times: Vec<f64>,
                       rtol: f64, atol: f64, friction: Option<(f64, f64, f64)>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let friction = friction_of(friction)?;
        let (x, v, trajectory, settings) = run_inputs(&x0, &v0, &trajectory, Settings { rtol, atol, friction, ..Settings::rods(1.0) }, "rods")?;
        let model = self.inner;
        let plants = compute(py, || run_plants(&model, &x, &v, &trajectory, &times, &settings))?;
        plants
            .into_iter()
            .map(|p| {
                let d = PyDict::new(py);
                d.set_item("t", p.t)?;
                d.set_item("a", array(py, &p.a)?)?;
                d.set_item("b", array(py, &p.b)?)?;
                d.set_item("positions", rows3_array(py, &p.state.positions)?)?;
                d.set_item("velocities", rows3_array(py, &p.state.velocities)?)?;
                d.set_item("tensions", PyArray1::from_vec(py, p.tensions))?;
                d.set_item("omega", p.omega)?;
                Ok(d)
            })
            .collect()
    }

    /// A run with the loop closed by `controllers` `(A, B, C, D)` in turn, each from its
    /// time in `starts` (s, ascending; before the first, open loop and no frames), the state carried from one to the next by
    /// `transfers`, through markers at `arc_length` seen at `rate` Hz after `latency` s with
    /// `noise` (m; `top_noise` for the top), their steady positions `steady` `(samples,
    /// markers, 3)` in the robot's frame at the times `steady_t` (linear between them); the
    /// robot's correction bounded by `acceleration` (m/s^2), the chain lost at a marker
    /// deviation of `lost` (m). The run's dict (as `simulate`) with the frames' `frame_t`,
    /// `deviation`, `rate`, `command`, and `saturated`, `lost` (NaN where they did not happen).
    #[pyo3(signature = (x0, v0, trajectory, duration, output_dt, link_model, controllers, starts, transfers, rate, latency, arc_length, noise, top_noise, seed, steady_t, steady, acceleration, lost, rtol=1e-6, atol=1e-8, friction=None))]
    #[allow(clippy::too_many_arguments)]
    fn simulate_closed<'py>(&self, py: Python<'py>, x0: PyReadonlyArray2<'py, f64>, v0: PyReadonlyArray2<'py, f64>, trajectory: [PyReadonlyArray1<'py, f64>; 7], duration: f64, output_dt: f64, link_model: &str,
                            controllers: Vec<System<'py>>, starts: Vec<f64>, transfers: Vec<PyReadonlyArray2<'py, f64>>, rate: f64, latency: f64, arc_length: Vec<f64>, noise: f64, top_noise: f64,
                            seed: u64, steady_t: Vec<f64>, steady: PyReadonlyArray3<'py, f64>, acceleration: f64, lost: f64, rtol: f64, atol: f64,
                            friction: Option<(f64, f64, f64)>) -> PyResult<Bound<'py, PyDict>> {
        let friction = friction_of(friction)?;
        let (x, v, trajectory, settings) = run_inputs(&x0, &v0, &trajectory, Settings { output_dt, rtol, atol, friction, ..Settings::rods(output_dt) }, link_model)?;
        let controllers = controllers.iter().map(|c| Discrete { a: matrix(&c.0), b: matrix(&c.1), c: matrix(&c.2), d: matrix(&c.3) }).collect();
        let sensing = Sensing { rate, latency, arc_length, noise, top_noise, seed };
        let steady = steady.as_array();
        if steady.shape()[2] != 3 {
            return Err(to_py(Error::InvalidParameter { name: "steady", value: steady.shape()[2] as f64, allowed: "3 coordinates per marker".into() }));
        }
        let reference = steady.outer_iter().map(|m| m.outer_iter().map(|p| Vector3::new(p[0], p[1], p[2])).collect()).collect();
        let schedule = Schedule { starts, controllers, transfers: transfers.iter().map(matrix).collect(), reference_t: steady_t, reference };
        let model = self.inner;
        let out = compute(py, || simulate_closed(&model, &x, &v, &trajectory, duration, &settings, &schedule, &sensing, Limits { acceleration, lost }))?;
        let d = run_dict(py, out.run, model.links)?;
        d.set_item("frame_t", out.t.into_pyarray(py))?;
        let rows = |r: &[[f64; 3]]| Array2::from_shape_vec((r.len(), 3), r.iter().flatten().copied().collect()).map_err(internal);
        d.set_item("deviation", rows(&out.deviation)?.into_pyarray(py))?;
        d.set_item("rate", rows(&out.rate)?.into_pyarray(py))?;
        d.set_item("command", rows(&out.command)?.into_pyarray(py))?;
        d.set_item("saturated", out.saturated.unwrap_or(f64::NAN))?;
        d.set_item("lost", out.lost.unwrap_or(f64::NAN))?;
        Ok(d)
    }

    /// The default loop designed and checked at each row `(Lbar, Tbar, c)` of
    /// `configurations`: its sampling (`rate` Hz, `latency` s), `weights` `(node, top,
    /// acceleration, vertical)` (m, m, m/s^2, m), markers at `arc_length` with `noise` `(markers, top,
    /// disturbance)` (m, m, m/s^2), checked on the `"full"` or `"reduced"` plant, and with
    /// `margin` `(longest, resolution)` (s) the extra latency each held one survives. Arrays
    /// `growth` (1/s), `input_gain` (s, of the growing mode the top reaches least; infinite
    /// where none grows) and `margin` (s), NaN where no loop could be designed (the reasons in
    /// `failures`, one per configuration, empty where it was designed) or no margin asked;
    /// on `threads` threads (`None`: all).
    #[pyo3(signature = (configurations, rate, latency, weights, arc_length, noise, check, margin=None, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn held_sweep<'py>(&self, py: Python<'py>, configurations: PyReadonlyArray2<'py, f64>, rate: f64, latency: f64, weights: (f64, f64, f64, f64), arc_length: Vec<f64>,
                       noise: (f64, f64, f64), check: &str, margin: Option<(f64, f64)>, threads: Option<usize>) -> PyResult<Bound<'py, PyDict>> {
        let check = match check {
            "full" => Check::Full,
            "reduced" => Check::Reduced,
            other => return Err(to_py(Error::UnknownName { name: "check", value: other.into(), allowed: vec!["full", "reduced"] })),
        };
        let q = configurations.as_array();
        if q.ncols() != 3 {
            return Err(to_py(Error::InvalidParameter { name: "configurations", value: q.ncols() as f64, allowed: "3 columns (Lbar, Tbar, c)".into() }));
        }
        let rows: Vec<[f64; 3]> = q.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect();
        let model = self.inner;
        let out = compute(py, || {
            let design = LoopDesign {
                sampling: Sampling::new(rate, latency)?,
                weights: Weights::new(weights.0, weights.1, weights.2, weights.3)?,
                arc_length: arc_length.clone(),
                noise: Noise::new(noise.0, noise.1, noise.2)?,
                check,
                margin,
            };
            on_threads(threads, || held_sweep(&model, &rows, &design))
        })?;
        let growth: Vec<f64> = out.iter().map(|h| h.as_ref().map_or(f64::NAN, |h| h.growth)).collect();
        let margins: Vec<f64> = out.iter().map(|h| h.as_ref().ok().and_then(|h| h.margin).unwrap_or(f64::NAN)).collect();
        let gains: Vec<f64> = out.iter().map(|h| h.as_ref().map_or(f64::NAN, |h| h.input_gain)).collect();
        let failures: Vec<String> = out.iter().map(|h| h.as_ref().err().map(|e| e.to_string()).unwrap_or_default()).collect();
        let d = PyDict::new(py);
        d.set_item("growth", PyArray1::from_vec(py, growth))?;
        d.set_item("margin", PyArray1::from_vec(py, margins))?;
        d.set_item("input_gain", PyArray1::from_vec(py, gains))?;
        d.set_item("failures", failures)?;
        Ok(d)
    }
}
