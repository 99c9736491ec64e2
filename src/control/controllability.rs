//! How well the top reaches a mode: the modal input gain (s), a Popov-Belevitch-Hautus
//! test in physical units, as `rotchain.control.controllability`: for a mode's right
//! eigenvector `v` scaled to a largest node displacement of 1 m and its left eigenvector
//! `w` (`w^H v = 1`), `|w^H B|` over the whole plant, the top's double integrator included.

use crate::control::plant::Plant;
use crate::control::reduction::Modes;
use crate::error::{Error, Result};
use faer::c64;

/// The gain (s) below which a mode counts as out of the top's reach.
pub const UNREACHABLE: f64 = 1e-6;

/// The input gain (s) of the mode in columns `j` (and `j + 1` for a complex pair) of the
/// modes' basis.
pub fn input_gain(plant: &Plant, modes: &Modes, j: usize) -> f64 {
    let (m, lambda) = (plant.a.nrows() - 6, modes.values[j]);
    let pair = lambda.im != 0.0;
    let v = |i: usize| c64::new(modes.basis[(i, j)], if pair { modes.basis[(i, j + 1)] } else { 0.0 });
    // The pair's coordinates p, q give w^H = (p - i q) / 2, so that w^H v = 1.
    let w = |i: usize| if pair { c64::new(modes.coordinates[(j, i)], -modes.coordinates[(j + 1, i)]) * 0.5 } else { c64::new(modes.coordinates[(j, i)], 0.0) };
    let scale = (0..m / 6).map(|node| (0..3).map(|a| v(3 * node + a).norm_sqr()).sum::<f64>().sqrt()).fold(0.0, f64::max);
    // The top's part of the left eigenvector folds E's columns in: w^H (Bc + E_delta / lambda^2 + E_rate / lambda).
    let inv = c64::new(1.0, 0.0) / lambda;
    let inv2 = inv * inv;
    let reach: f64 = (0..3)
        .map(|k| (0..m).map(|i| w(i) * (c64::new(plant.b[(i, k)], 0.0) + inv2 * plant.a[(i, m + k)] + inv * plant.a[(i, m + 3 + k)])).sum::<c64>().norm_sqr())
        .sum();
    reach.sqrt() * scale
}

/// The growing mode slower than `cutoff` (1/s) that the top reaches least: its input gain
/// (s) and eigenvalue; `None` where no mode grows.
pub fn weakest_reach(plant: &Plant, modes: &Modes, cutoff: f64) -> Option<(f64, c64)> {
    let mut weakest: Option<(f64, c64)> = None;
    let mut j = 0;
    while j < modes.values.len() {
        let lambda = modes.values[j];
        if lambda.re > 0.0 && lambda.norm() < cutoff {
            let gain = input_gain(plant, modes, j);
            if weakest.map_or(true, |(g, _)| gain < g) {
                weakest = Some((gain, lambda));
            }
        }
        j += if lambda.im != 0.0 { 2 } else { 1 };
    }
    weakest
}

/// The input gain (s) of the growing mode slower than `cutoff` (1/s) that the top reaches
/// least, infinite where none grows; refused, naming the mode, where it is below
/// [`UNREACHABLE`]: no feedback through the top can hold it.
pub fn check_reachable(plant: &Plant, modes: &Modes, cutoff: f64) -> Result<f64> {
    match weakest_reach(plant, modes, cutoff) {
        Some((gain, lambda)) if gain < UNREACHABLE => Err(Error::InvalidParameter {
            name: "configuration",
            value: lambda.re,
            allowed: format!("a growing mode ({:.4}{:+.4}j 1/s) of input gain {gain:.3e} s, below {UNREACHABLE} s: out of the top's reach", lambda.re, lambda.im),
        }),
        weakest => Ok(weakest.map_or(f64::INFINITY, |(gain, _)| gain)),
    }
}
