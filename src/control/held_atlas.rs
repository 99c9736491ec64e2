//! The closed-loop atlas: at each configuration, the default loop designed and its
//! sampled, delayed spectrum checked, with the extra latency it survives, as
//! `rotchain.control.held_atlas`; over many configurations in parallel.

use crate::control::feedback::{Check, Loop};
use crate::control::kalman::{kalman, Noise};
use crate::control::lqr::{design, Weights};
use crate::control::plant::plant;
use crate::control::reduction::Modes;
use crate::control::sampled::Sampling;
use crate::control::sensing::marker_rows;
use crate::error::{check_open, Result};
use crate::kinematics::shape::Configuration;
use crate::lumped::model::LumpedModel;
use rayon::prelude::*;

/// The growth rate (1/s) at or below which a loop holds, as the atlas's verdict.
pub const HOLDS_BELOW: f64 = 1e-6;
/// Magnitudes (1/s) below which the widest gap is not looked for: the top's own integrators
/// and the near-zero modes of an almost slack chain.
const GAP_FLOOR: f64 = 1.0;

/// The loop designed at every configuration: its sampling, weights, markers and noise, the
/// plant it is checked on, and, when `margin` is given as `(longest, resolution)` (s), the
/// extra latency looked for.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopDesign {
    pub sampling: Sampling,
    pub weights: Weights,
    pub arc_length: Vec<f64>,
    pub noise: Noise,
    pub check: Check,
    pub margin: Option<(f64, f64)>,
}

/// One configuration's verdict: the loop's growth rate (1/s), the input gain (s) of the
/// growing mode the top reaches least (infinite where none grows) and, where it holds and a
/// margin was asked, the extra latency (s) it survives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verdict {
    pub growth: f64,
    pub input_gain: f64,
    pub margin: Option<f64>,
}

/// The loop at `p` designed and checked; a margin is looked for near `hint` (s), a
/// neighbour's, where one is given.
pub fn verdict(model: &LumpedModel, p: &Configuration, loop_design: &LoopDesign, hint: Option<f64>) -> Result<Verdict> {
    let plant = plant(model, p)?;
    let modes = Modes::of(&plant)?;
    let gap = modes.widest_gap(GAP_FLOOR)?;
    let sampling = loop_design.sampling;
    let controller = design(&plant, &modes, gap, &loop_design.weights, &sampling)?;
    let estimator = kalman(&plant, &modes, gap, &marker_rows(&loop_design.arc_length, model.links)?, &loop_design.noise, &sampling)?;
    let input_gain = controller.input_gain;
    let lp = Loop::new(&plant, &modes, controller, estimator, sampling, loop_design.check)?;
    let growth = lp.growth(sampling.latency)?;
    let margin = match loop_design.margin {
        Some((longest, resolution)) if growth <= HOLDS_BELOW => {
            Some(delay_margin(|extra| Ok(lp.growth(sampling.latency + extra)? <= HOLDS_BELOW), longest, resolution, hint)?)
        }
        _ => None,
    };
    Ok(Verdict { growth, input_gain, margin })
}

/// The largest extra latency (s, to `resolution`, below `longest`) at which `holds(extra)`,
/// given that it holds at none: a bracket `[lo, hi]` (holding at `lo`, lost at `hi` or at
/// `longest`) is found by steps doubling away from `hint` and then halved. A neighbour's
/// margin as the hint closes the bracket in two checks where it is within a resolution;
/// the growth gives no slope to follow, since it stays flat, set by the modes the loop
/// leaves alone, until the latency turns one of its own.
pub fn delay_margin(holds: impl Fn(f64) -> Result<bool>, longest: f64, resolution: f64, hint: Option<f64>) -> Result<f64> {
    let (mut lo, mut hi) = (0.0, longest);
    if let Some(h) = hint.filter(|h| *h > 0.0 && *h < longest) {
        let mut step = resolution;
        if holds(h)? {
            lo = h;
            while lo + step < longest {
                if holds(lo + step)? {
                    lo += step;
                    step *= 2.0;
                } else {
                    hi = lo + step;
                    break;
                }
            }
        } else {
            hi = h;
            while hi - step > 0.0 {
                if holds(hi - step)? {
                    lo = hi - step;
                    break;
                }
                hi -= step;
                step *= 2.0;
            }
        }
    }
    while hi - lo > resolution {
        let mid = 0.5 * (lo + hi);
        if holds(mid)? {
            lo = mid
        } else {
            hi = mid
        }
    }
    Ok(lo)
}

/// Configurations taken one after another by one thread, each margin looked for near the
/// one before: neighbours along the grid's last axis, as an atlas lists them.
const RUN: usize = 16;

/// [`verdict`] at every `(Lbar, Tbar, c)` of `configurations`, in parallel over runs of
/// [`RUN`], the design's margin and markers checked first; a configuration where no loop
/// can be designed (a mode out of reach, an equilibrium or a Riccati equation that does
/// not converge) gives its error in its place.
pub fn held_sweep(model: &LumpedModel, configurations: &[[f64; 3]], loop_design: &LoopDesign) -> Result<Vec<Result<Verdict>>> {
    if let Some((longest, resolution)) = loop_design.margin {
        check_open("longest", longest, 0.0, f64::INFINITY)?;
        check_open("resolution", resolution, 0.0, longest)?;
    }
    marker_rows(&loop_design.arc_length, model.links)?;
    let runs: Vec<Vec<Result<Verdict>>> = configurations
        .par_chunks(RUN)
        .map(|run| {
            let mut hint = None;
            run.iter()
                .map(|&[l, t, c]| {
                    let out = verdict(model, &model.chain.configuration(l, t, c)?, loop_design, hint);
                    hint = out.as_ref().ok().and_then(|h| h.margin).or(hint);
                    out
                })
                .collect()
        })
        .collect();
    Ok(runs.into_iter().flatten().collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::chain::Chain;
    use crate::lumped::air::Air;
    use crate::lumped::equilibrium::PAPER_STIFFNESS;
    use crate::lumped::masses::Masses;

    fn rods(links: usize) -> LumpedModel {
        LumpedModel::new(Chain::default(), links, PAPER_STIFFNESS, Some(Air::default())).unwrap().with_masses(Masses::Rods)
    }

    fn default_design(check: Check, margin: Option<(f64, f64)>) -> LoopDesign {
        LoopDesign {
            sampling: Sampling::new(200.0, 0.01).unwrap(),
            weights: Weights::new(1e-3, 2e-3, 0.3, 2e-3).unwrap(),
            arc_length: (1..=5).map(|k| k as f64 / 6.0).collect(),
            noise: Noise::new(2e-4, 1e-5, 0.05).unwrap(),
            check,
            margin,
        }
    }

    #[test]
    fn the_s_that_grows_alone_is_held_with_latency_to_spare() {
        let model = rods(10);
        let s = model.chain.configuration(11.0, 1.0, 0.6).unwrap();
        let open = crate::control::plant::plant(&model, &s).unwrap();
        assert!(Modes::of(&open).unwrap().values.iter().any(|z| z.re > 0.1));
        let reduced = verdict(&model, &s, &default_design(Check::Reduced, Some((0.05, 0.0015))), None).unwrap();
        let full = verdict(&model, &s, &default_design(Check::Full, None), None).unwrap();
        assert!(reduced.growth < -1e-6 && full.growth <= HOLDS_BELOW, "{reduced:?} {full:?}");
        // The S's growing mode is within the top's reach: 1.8896 s by the Python stage's modal reach.
        assert!((reduced.input_gain / 1.8896 - 1.0).abs() < 1e-4, "{}", reduced.input_gain);
        let margin = reduced.margin.unwrap();
        assert!(margin > 0.005 && margin < 0.05, "{margin}");
        // The same loop, its commands arriving later than designed: lost just beyond the margin.
        let d = default_design(Check::Reduced, None);
        let modes = Modes::of(&open).unwrap();
        let gap = modes.widest_gap(GAP_FLOOR).unwrap();
        let controller = design(&open, &modes, gap, &d.weights, &d.sampling).unwrap();
        let estimator = kalman(&open, &modes, gap, &marker_rows(&d.arc_length, 10).unwrap(), &d.noise, &d.sampling).unwrap();
        let lp = Loop::new(&open, &modes, controller, estimator, d.sampling, Check::Reduced).unwrap();
        assert!(lp.growth(0.01 + margin - 0.001).unwrap() <= HOLDS_BELOW && lp.growth(0.01 + margin + 0.003).unwrap() > HOLDS_BELOW);
    }

    #[test]
    fn a_margin_found_from_a_hint_brackets_the_same_loss() {
        // A loop lost beyond 12.34 ms: every start finds the bracket to the resolution.
        let holds = |x: f64| Ok(x <= 0.01234);
        for hint in [None, Some(0.0123), Some(0.0124), Some(0.001), Some(0.049), Some(0.5)] {
            let m = delay_margin(holds, 0.05, 0.0015, hint).unwrap();
            assert!(m <= 0.01234 && m > 0.01234 - 0.0015, "{hint:?}: {m}");
        }
        let calls = std::cell::Cell::new(0);
        let counted = |x: f64| {
            calls.set(calls.get() + 1);
            Ok(x <= 0.01234)
        };
        delay_margin(counted, 0.05, 0.0015, Some(0.0120)).unwrap();
        assert_eq!(calls.get(), 2);
        let always = delay_margin(|_| Ok(true), 0.05, 0.0015, Some(0.02)).unwrap();
        assert!(always > 0.05 - 0.0015 && always < 0.05, "{always}");
    }

    #[test]
    fn bad_designs_are_refused_and_failed_configurations_are_kept_in_place() {
        let model = rods(10);
        let q = [[11.0, 1.0, 0.6], [11.0, 1.0, 1.5]];
        assert!(matches!(held_sweep(&model, &q, &default_design(Check::Reduced, Some((0.01, 0.02)))), Err(crate::error::Error::InvalidParameter { name: "resolution", .. })));
        let mut many = default_design(Check::Reduced, None);
        many.arc_length = vec![0.5; 11];
        assert!(matches!(held_sweep(&model, &q, &many), Err(crate::error::Error::InvalidParameter { name: "markers", .. })));
        let out = held_sweep(&model, &q, &default_design(Check::Reduced, None)).unwrap();
        assert!(out[0].is_ok() && matches!(out[1], Err(crate::error::Error::InvalidParameter { name: "c", .. })));
        assert!(Sampling::new(0.0, 0.01).is_err() && Sampling::new(200.0, -1e-3).is_err() && Weights::new(1e-3, f64::NAN, 0.3, 2e-3).is_err() && Weights::new(1e-3, 2e-3, 0.3, 0.0).is_err() && Noise::new(2e-4, 0.0, 0.05).is_err());
    }
}
