//! Two-node axial elements in the plane (seed §3.2.3, the direct stiffness method).
//!
//! In global coordinates an element of axial stiffness `k` and direction angle `θ` has
//! the 4×4 stiffness matrix `k [m −m; −m m]` with `m = [c² cs; cs s²]`, `c = cos θ`,
//! `s = sin θ`. Only the 2×2 block `k·m` is stored; assembly places it with the signs.

use crate::real::Real;

/// A 2×2 block `k·m` of an element stiffness matrix.
pub type Block<T> = [[T; 2]; 2];

/// Direction cosines `(c, s)` of an element.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Direction<T> {
    /// cos θ of the element's angle from the x axis.
    pub c: T,
    /// sin θ.
    pub s: T,
}

impl<T: Real> Direction<T> {
    /// The direction from `a` to `b`. The appendix code takes the angle by `atan2d` and
    /// then `cosd`/`sind` of it (seed F.2.1/F.2.2, `th = atan2d(...)`, `c = cosd(theta)`);
    /// that is `(dx, dy)/√(dx² + dy²)` exactly in real arithmetic, and computed so it
    /// differs from Octave's by a few ulps (the Octave tests bound the effect on the toe
    /// forces to 1e-9) at a fraction of the cost of three trigonometric calls. Vertical
    /// and horizontal elements get an exact `c = 0` or `s = 0`, as `cosd`/`sind` give.
    /// Returns `None` for coincident points.
    pub fn thesis(a: [T; 2], b: [T; 2]) -> Option<Self> {
        let dx = b[0] - a[0];
        let dy = b[1] - a[1];
        if dx == T::ZERO && dy == T::ZERO {
            return None;
        }
        let l = (dx * dx + dy * dy).sqrt();
        Some(Direction {
            c: dx / l,
            s: dy / l,
        })
    }
}

/// The block `k·[c² cs; cs s²]`.
#[inline]
pub(crate) fn stiffness_block<T: Real>(k: T, d: Direction<T>) -> Block<T> {
    let cs = k * (d.c * d.s);
    [[k * (d.c * d.c), cs], [cs, k * (d.s * d.s)]]
}
