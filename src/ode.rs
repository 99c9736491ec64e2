//! Adaptive Dormand–Prince 5(4) integration with dense output.
//!
//! The method, its error estimator, the step-size controller (with the PI stabilisation
//! of Gustafsson) and the 4th-order continuous extension follow Hairer, Nørsett & Wanner,
//! *Solving Ordinary Differential Equations I*, 2nd ed., section II.5–II.6 (code DOPRI5).
//! States are fixed-size `nalgebra` vectors so that a step allocates nothing.

use crate::error::{check_count, check_open, Error, Result};
use nalgebra::SVector;

/// Error tolerances of the adaptive integration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// Relative tolerance per step.
    pub rtol: f64,
    /// Absolute tolerance per step.
    pub atol: f64,
    /// Steps allowed before the integration is declared not converged.
    pub max_steps: usize,
}

impl Default for Tolerance {
    fn default() -> Self {
        Tolerance { rtol: 1e-10, atol: 1e-12, max_steps: 200_000 }
    }
}

impl Tolerance {
    /// Tolerances with the given `rtol` and `atol`, checked.
    pub fn new(rtol: f64, atol: f64) -> Result<Self> {
        // Below 1e-14 the error estimate is round-off; above 1e-2 it is meaningless.
        check_open("rtol", rtol, 1e-15, 0.1)?;
        check_open("atol", atol, 0.0, 1.0)?;
        Ok(Tolerance { rtol, atol, ..Default::default() })
    }

    /// The same tolerances with another step budget.
    pub fn with_max_steps(self, max_steps: usize) -> Result<Self> {
        check_count("max_steps", max_steps, 10, usize::MAX)?;
        Ok(Tolerance { max_steps, ..self })
    }
}

/// One accepted step, with its continuous extension.
#[derive(Debug, Clone)]
pub struct Step<const D: usize> {
    /// Start of the step.
    pub t0: f64,
    /// Length of the step.
    pub h: f64,
    /// State at the start.
    pub y0: SVector<f64, D>,
    /// State at the end.
    pub y1: SVector<f64, D>,
    /// Derivative at the start.
    pub f0: SVector<f64, D>,
    /// Derivative at the end.
    pub f1: SVector<f64, D>,
    dense: [SVector<f64, D>; 3],
}

impl<const D: usize> Step<D> {
    /// End of the step.
    pub fn t1(&self) -> f64 {
        self.t0 + self.h
    }

    /// State at `t` inside the step, by the 4th-order continuous extension.
    pub fn at(&self, t: f64) -> SVector<f64, D> {
        let th = (t - self.t0) / self.h;
        let th1 = 1.0 - th;
        let [r2, r3, r4] = &self.dense;
        let d = self.y1 - self.y0;
        // Hairer's CONTD5: y0 + th (d + th1 (r2 + th (r3 + th1 r4))), with r2 = h f0 - d.
        self.y0 + (d + (r2 + (r3 + r4 * th1) * th) * th1) * th
    }
}

// Dormand–Prince 5(4) tableau.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

// Step-size controller (Hairer's defaults for DOPRI5).
const SAFETY: f64 = 0.9;
const BETA: f64 = 0.04;
const EXPO: f64 = 0.2 - BETA * 0.75;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 10.0;

fn error_norm<const D: usize>(
    e: &SVector<f64, D>,
    y0: &SVector<f64, D>,
    y1: &SVector<f64, D>,
    tol: &Tolerance,
) -> f64 {
    let mut sum = 0.0;
    for i in 0..D {
        let sk = tol.atol + tol.rtol * y0[i].abs().max(y1[i].abs());
        sum += (e[i] / sk).powi(2);
    }
    (sum / D as f64).sqrt()
}

/// Hairer's starting step: a step whose explicit Euler error is about the tolerance.
fn initial_step<const D: usize, F>(f: &F, t0: f64, y0: &SVector<f64, D>, f0: &SVector<f64, D>, span: f64, tol: &Tolerance) -> f64
where
    F: Fn(f64, &SVector<f64, D>) -> SVector<f64, D>,
{
    let zero = SVector::<f64, D>::zeros();
    let d0 = error_norm(y0, y0, &zero, tol);
    let d1 = error_norm(f0, y0, &zero, tol);
    let h0 = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 } else { 0.01 * d0 / d1 }.min(span);
    let f1 = f(t0 + h0, &(y0 + f0 * h0));
    let d2 = error_norm(&(f1 - f0), y0, &zero, tol) / h0;
    let dm = d1.max(d2);
    let h1 = if dm <= 1e-15 { (h0 * 1e-3).max(1e-6) } else { (0.01 / dm).powf(0.2) };
    (100.0 * h0).min(h1).min(span)
}

/// Integrates `y' = f(t, y)` from `t0` to `t1 > t0`, calling `observe` with every accepted
/// step in order. Returns the state at `t1`.
///
/// Fails with [`Error::NotConverged`] when the step budget runs out, the step size
/// underflows, or the solution stops being finite.
pub fn integrate<const D: usize, F, O>(
    f: F,
    t0: f64,
    y0: SVector<f64, D>,
    t1: f64,
    tol: &Tolerance,
    mut observe: O,
) -> Result<SVector<f64, D>>
where
    F: Fn(f64, &SVector<f64, D>) -> SVector<f64, D>,
    O: FnMut(&Step<D>),
{
    let span = t1 - t0;
    if span <= 0.0 {
        return Ok(y0);
    }
    let mut t = t0;
    let mut y = y0;
    let mut k1 = f(t, &y);
    let mut h = initial_step(&f, t, &y, &k1, span, tol);
    let mut fac_old: f64 = 1e-4;
    let mut rejected = false;
    for _ in 0..tol.max_steps {
        if 0.1 * h.abs() <= t.abs() * f64::EPSILON {
            return Err(Error::NotConverged(format!("step size underflow at t = {t}")));
        }
        let last = t + 1.01 * h >= t1;
        if last {
            h = t1 - t;
        }
        let k2 = f(t + C2 * h, &(y + k1 * (A21 * h)));
        let k3 = f(t + C3 * h, &(y + (k1 * A31 + k2 * A32) * h));
        let k4 = f(t + C4 * h, &(y + (k1 * A41 + k2 * A42 + k3 * A43) * h));
        let k5 = f(t + C5 * h, &(y + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h));
        let k6 = f(t + h, &(y + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h));
        let y_new = y + (k1 * A71 + k3 * A73 + k4 * A74 + k5 * A75 + k6 * A76) * h;
        let k7 = f(t + h, &y_new);
        let e = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h;
        let err = error_norm(&e, &y, &y_new, tol);
        if !err.is_finite() || !y_new.iter().all(|v| v.is_finite()) {
            // A non-finite trial is a too-large step unless the step is already tiny.
            if h < 1e-12 * span {
                return Err(Error::NotConverged(format!("solution is not finite at t = {t}")));
            }
            h *= FAC_MIN;
            rejected = true;
            continue;
        }
        let fac11 = err.powf(EXPO);
        if err <= 1.0 {
            let fac = (fac11 / fac_old.powf(BETA) / SAFETY).clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN);
            fac_old = err.max(1e-4);
            let d = y_new - y;
            let r2 = k1 * h - d;
            let r3 = d - k7 * h - r2;
            let r4 = (k1 * D1 + k3 * D3 + k4 * D4 + k5 * D5 + k6 * D6 + k7 * D7) * h;
            let step = Step { t0: t, h, y0: y, y1: y_new, f0: k1, f1: k7, dense: [r2, r3, r4] };
            observe(&step);
            t = if last { t1 } else { t + h };
            y = y_new;
            k1 = k7;
            if last {
                return Ok(y);
            }
            let mut h_new = h / fac;
            if rejected {
                h_new = h_new.min(h);
            }
            rejected = false;
            h = h_new;
        } else {
            h /= (fac11 / SAFETY).min(1.0 / FAC_MIN);
            rejected = true;
        }
    }
    Err(Error::NotConverged(format!(
        "{} integration steps were not enough to reach t = {t1} (stopped at t = {t})",
        tol.max_steps
    )))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    // Harmonic oscillator y'' = -y, exact solution (cos t, -sin t).
    fn oscillator(_t: f64, y: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new(y[1], -y[0])
    }

    #[test]
    fn meets_tolerance_on_the_oscillator() {
        for &rtol in &[1e-6, 1e-8, 1e-10, 1e-12] {
            let tol = Tolerance::new(rtol, rtol * 1e-2).unwrap();
            let y = integrate(oscillator, 0.0, Vector2::new(1.0, 0.0), 10.0, &tol, |_| {}).unwrap();
            let err = (y[0] - 10f64.cos()).abs().max((y[1] + 10f64.sin()).abs());
            assert!(err < 100.0 * rtol, "rtol {rtol}: error {err}");
        }
    }

    #[test]
    fn global_error_scales_like_fifth_order() {
        // Error per unit step ~ tol, so the global error should shrink ~ proportionally to tol.
        let err = |rtol: f64| {
            let tol = Tolerance::new(rtol, 1e-20).unwrap();
            let y = integrate(oscillator, 0.0, Vector2::new(1.0, 0.0), 5.0, &tol, |_| {}).unwrap();
            (y[0] - 5f64.cos()).abs()
        };
        let ratio = err(1e-6) / err(1e-9);
        assert!(ratio > 1e2 && ratio < 1e4, "ratio {ratio}");
    }

    #[test]
    fn dense_output_is_accurate_inside_steps() {
        let tol = Tolerance::new(1e-10, 1e-12).unwrap();
        let mut worst: f64 = 0.0;
        let mut steps = 0;
        integrate(oscillator, 0.0, Vector2::new(1.0, 0.0), 6.0, &tol, |s| {
            steps += 1;
            for k in 1..10 {
                let t = s.t0 + s.h * k as f64 / 10.0;
                let y = s.at(t);
                worst = worst.max((y[0] - t.cos()).abs()).max((y[1] + t.sin()).abs());
            }
            assert!((s.at(s.t1()) - s.y1).norm() < 1e-15);
        })
        .unwrap();
        assert!(steps > 5);
        assert!(worst < 1e-8, "dense output error {worst}");
    }

    #[test]
    fn reports_a_blow_up() {
        // y' = y^2, y(0) = 1 blows up at t = 1.
        let f = |_t: f64, y: &SVector<f64, 1>| SVector::<f64, 1>::new(y[0] * y[0]);
        let r = integrate(f, 0.0, SVector::<f64, 1>::new(1.0), 2.0, &Tolerance::default(), |_| {});
        assert!(matches!(r, Err(Error::NotConverged(_))));
    }

    #[test]
    fn step_budget_is_enforced() {
        let tol = Tolerance::default().with_max_steps(10).unwrap();
        let r = integrate(oscillator, 0.0, Vector2::new(1.0, 0.0), 100.0, &tol, |_| {});
        assert!(r.unwrap_err().to_string().contains("steps were not enough"));
    }

    #[test]
    fn rejects_bad_tolerances() {
        assert!(Tolerance::new(0.0, 1e-12).is_err());
        assert!(Tolerance::new(1e-10, -1.0).is_err());
        assert!(Tolerance::new(f64::NAN, 1e-12).is_err());
    }
}
