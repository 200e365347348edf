//! The exhaustive reference: every position of the sample, the Jacobian of
//! [`crate::kinematics::Geometry::jacobian`] and its SVD ([`crate::kinematics::inverse_condition_number`]).
//! No symmetry, no analytic feasibility test, no closed form: this is what the fast atlas is
//! tested against.

use super::Sample;
use crate::kinematics::{Geometry, inverse_condition_number};
use nalgebra::Vector3;

/// `(Cmin, Cmax)` of the pair `(L, D)` over the whole sample, or `(0, 0)` when any position is
/// unreachable (2.1.2: "the value assigned to all conditioning numbers … was set to 0").
///
/// The geometry is built as `s = 2D`, `b = D` so that `s − b` is exactly `D` in floating point.
pub fn exhaustive_extremes(link: f64, offset: f64, sample: &Sample) -> (f64, f64) {
    let Ok(g) = Geometry::new(2.0 * offset, offset, link) else {
        // L ≤ D: the centre itself is out of reach.
        return (0.0, 0.0);
    };
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for &(x, y) in &sample.points {
        match g.jacobian(&Vector3::new(x, y, 0.0)) {
            Ok(j) => {
                let c = inverse_condition_number(&j);
                lo = lo.min(c);
                hi = hi.max(c);
            }
            Err(_) => return (0.0, 0.0),
        }
    }
    (lo, hi)
}
