//! Convergence in the number of links of the two lumped models, point masses and rods:
//! `lambda_max` and the verdict at N = 10, 20, 40, 80 and 160 links over random points of
//! the paper's cube and a few chosen configurations, each pinned either by its cube point
//! `(Lbar, Tbar, c)` (the atlas's lumped equilibrium) or by its controls (the lumped
//! equilibrium whose top is the continuous shape's, where the robot holds it). Prints, per
//! model and doubling, the share of verdicts that change and the median and 90th
//! percentile of `|delta lambda_max|`. Run with `cargo bench --bench convergence`
//! (`ROTCHAIN_CONVERGENCE_POINTS` points, default 300).

use rayon::prelude::*;
use rotchain::dynamics::{Air, LumpedModel};
use rotchain::lumped::{with_top, Masses, PAPER_STIFFNESS};
use rotchain::{Chain, Point, Tolerance};

const LINKS: [usize; 5] = [10, 20, 40, 80, 160];
const STABLE_BELOW: f64 = 1e-6;

mod sample;

/// `lambda_max` at every N, or `None` where a model has no equilibrium there.
fn ladder(chain: Chain, masses: Masses, by_controls: bool, q: [f64; 3]) -> Option<Vec<f64>> {
    let p = chain.point(q[0], q[1], q[2]).ok()?;
    let top = chain.forward(&p, &Tolerance::default()).ok()?;
    LINKS
        .iter()
        .map(|&n| {
            // The chain's axial stiffness k l0 stays that of the paper's 10 links.
            let model = LumpedModel::new(chain, n, PAPER_STIFFNESS * n as f64 / 10.0, Some(Air::default())).ok()?.with_masses(masses);
            let at: Point = if by_controls { with_top(&chain, &p, n, model.stiffness, masses, top.r, top.h).ok()? } else { p };
            model.lambda_max_at(&at).ok()
        })
        .collect()
}

fn quantile(mut v: Vec<f64>, q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(((v.len() as f64 - 1.0) * q).round() as usize).copied().unwrap_or(f64::NAN)
}

fn main() {
    let count = std::env::var("ROTCHAIN_CONVERGENCE_POINTS").ok().and_then(|s| s.parse().ok()).unwrap_or(300);
    let chain = Chain::default();
    let points = sample::cube_points(count, 0x5EED, 0.42);
    let chosen = [[35.0, 2.78, 0.693], [31.33, 10.4, 0.436], [31.33, 5.37, 0.693], [16.67, 0.386, 0.95], [17.0, 0.5, 0.4], [5.0, 1.0, 0.3]];
    for by_controls in [false, true] {
        println!("\npinned by its {}", if by_controls { "controls (r, h)" } else { "cube point (Lbar, Tbar, c)" });
        println!("{:>7} {:>9} {:>6} {:>10} {:>12} {:>12}", "model", "doubling", "points", "verdicts", "median |d|", "p90 |d|");
        for masses in [Masses::Points, Masses::Rods] {
            let rows: Vec<Vec<f64>> = points.par_iter().filter_map(|&q| ladder(chain, masses, by_controls, q)).collect();
            for k in 0..LINKS.len() - 1 {
                let changed = rows.iter().filter(|r| (r[k] <= STABLE_BELOW) != (r[k + 1] <= STABLE_BELOW)).count();
                let d: Vec<f64> = rows.iter().map(|r| (r[k + 1] - r[k]).abs()).collect();
                println!(
                    "{:>7} {:>9} {:>6} {:>9.1}% {:>12.2e} {:>12.2e}",
                    format!("{masses:?}").to_lowercase(),
                    format!("{}-{}", LINKS[k], LINKS[k + 1]),
                    rows.len(),
                    100.0 * changed as f64 / rows.len() as f64,
                    quantile(d.clone(), 0.5),
                    quantile(d, 0.9)
                );
            }
        }
        for q in chosen {
            let show = |m: Masses| ladder(chain, m, by_controls, q).map_or("no equilibrium".into(), |v| v.iter().map(|x| format!("{x:.3}")).collect::<Vec<_>>().join(" / "));
            println!("  {q:?}: points {}; rods {}", show(Masses::Points), show(Masses::Rods));
        }
    }
}
