//! What the robot sees: markers at arc lengths along the chain, each on the straight link
//! between the nodes either side, as `rotchain.control.sensing`; the measurement rows over
//! the plant's state (the fixed end's deviation is zero, the top's is `delta`).

use crate::error::{Error, Result};
use faer::Mat;

/// The rows `(3 markers, 6n + 6)` of the markers' deviations over the plant's state of a
/// chain of `links` links, markers at `arc_length` (fractions of its length, in (0, 1]).
pub fn marker_rows(arc_length: &[f64], links: usize) -> Result<Mat<f64>> {
    if arc_length.is_empty() || arc_length.len() > links {
        return Err(Error::InvalidParameter { name: "markers", value: arc_length.len() as f64, allowed: format!("[1, {links}] for a chain of {links} links") });
    }
    let n = links - 1;
    let mut rows = Mat::<f64>::zeros(3 * arc_length.len(), 6 * n + 6);
    for (k, &s) in arc_length.iter().enumerate() {
        if !(s > 0.0 && s <= 1.0) {
            return Err(Error::InvalidParameter { name: "arc_length", value: s, allowed: "(0, 1]".into() });
        }
        let at = s * links as f64;
        let i = (at.floor() as usize).min(links - 1);
        let f = at - i as f64;
        // Node j's coordinate a sits at row 3 (j - 1) + a of the state; the top's at 6n + a.
        let column = |j: usize, a: usize| if j == links { 6 * n + a } else { 3 * (j - 1) + a };
        for a in 0..3 {
            if i > 0 {
                rows[(3 * k + a, column(i, a))] += 1.0 - f;
            }
            rows[(3 * k + a, column(i + 1, a))] += f;
        }
    }
    Ok(rows)
}
