//! Two-node axial elements in the plane (seed §3.2.3, the direct stiffness method).
//!
//! In global coordinates an element of axial stiffness `k` and direction angle `θ` has
//! the 4×4 stiffness matrix `k [m −m; −m m]` with `m = [c² cs; cs s²]`, `c = cos θ`,
//! `s = sin θ`. Only the 2×2 block `k·m` is stored; assembly places it with the signs.

use crate::octave::{atan2d, cosd, sind};
use crate::real::Real;

/// A 2×2 block `k·m` of an element stiffness matrix.
pub type Block<T> = [[T; 2]; 2];

/// Direction cosines `(c, s)` of an element.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Direction<T> {
    pub c: T,
    pub s: T,
}

impl<T: Real> Direction<T> {
    /// The direction from `a` to `b` as the appendix code computes it: the angle by
    /// `atan2d`, then `cosd`/`sind` of it (seed F.2.1/F.2.2, `th = atan2d(...)`,
    /// `c = cosd(theta)`). Rounding matches Octave, and vertical elements get an exact
    /// `c = 0`. Returns `None` for coincident points.
    pub fn thesis(a: [T; 2], b: [T; 2]) -> Option<Self> {
        let dx = b[0] - a[0];
        let dy = b[1] - a[1];
        if dx == T::ZERO && dy == T::ZERO {
            return None;
        }
        let theta = atan2d(dy, dx);
        Some(Direction {
            c: cosd(theta),
            s: sind(theta),
        })
    }
}

/// The block `k·[c² cs; cs s²]`.
#[inline]
pub fn stiffness_block<T: Real>(k: T, d: Direction<T>) -> Block<T> {
    let cs = k * (d.c * d.s);
    [[k * (d.c * d.c), cs], [cs, k * (d.s * d.s)]]
}
