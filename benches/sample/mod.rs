//! The benches' random points of the paper's cube.

/// Uniform points of the cube `Lbar` 1-40, `Tbar` from `tbar_min` to 21, `c` 0.01-0.999,
/// from Marsaglia's xorshift64 started at `state` (the same points on every run).
pub fn cube_points(count: usize, mut state: u64, tbar_min: f64) -> Vec<[f64; 3]> {
    let mut u = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..count).map(|_| [1.0 + 39.0 * u(), tbar_min + (21.0 - tbar_min) * u(), 0.01 + 0.989 * u()]).collect()
}
