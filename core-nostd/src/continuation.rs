//! The start of the next solve along a path of equilibria (time steps, a posture sweep):
//! the predictor of numerical continuation (Allgower & Georg, *Introduction to Numerical
//! Continuation Methods*, 1990, ch. 2 — there a tangent predictor; here the
//! extrapolation through the last equilibria, which costs no solve).
//!
//! Newton from the last equilibrium `x_k` starts an `O(h)` error away from the new one
//! (`h` the step of the path: a joint moved 1°, a millisecond of muscle force); the
//! quadratic through the last three starts `O(h³)` away. On the nonlinear thesis PDM
//! swept 1° per step the residual after the first Newton step is 3·10⁻² of the largest
//! force from the last equilibrium and 3·10⁻⁸–1.5·10⁻⁷ from the extrapolation: 3.02
//! against 2.03 Newton iterations per posture to the f64 tolerance, 1.85 against 0.89 in
//! f32 (`cargo run --release -p tendon-bench --example continuation`).
//!
//! Extrapolation is only a guess where the path is smooth: where it reverses (a sweep's
//! turning point) or jumps (an input set to a new value), it would start further away
//! than the last equilibrium, and with struts possibly near another branch. The held
//! nodes tell which: their new positions are known before the solve, so the extrapolation
//! is used only when it predicts them — each held node within half its actual move of where
//! it is (plus rounding) — and the last equilibrium otherwise. The quadratic is tried
//! first, then the secant through the last two.
//!
//! Without muscles an equilibrium depends on the held nodes alone, and the path can be
//! parametrised by them instead of time ([`Path::predict_along_posture_into`]): a sweep
//! that turns back then interpolates between equilibria on record instead of extrapolating
//! past the turn (on the thesis PDM swept 0→30→0° in f32, the posture after the turn takes
//! no Newton iteration instead of two).
//!
//! A linear tendon going slack or taut is a kink: its stiffness jumps between 0 and its
//! own, the path's slope changes there, and a polynomial through points on both sides
//! predicts with the old slope. The simulator starts its path afresh at the first
//! equilibrium past such a kink (`Simulator::step`); a Thelen tendon's toe region starts
//! at a fraction of its stiffness, and its path is kept.

use crate::dofs::DofVector;
use crate::network::Network;
use crate::real::Real;

/// The last (up to three) equilibria of a path, with their path parameter (e.g. time).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Path<T, const N: usize> {
    /// A ring: the newest point is at `newest`, the one before it at `newest + 2` (mod
    /// 3), … (a push writes one point instead of shifting all three).
    points: [(T, DofVector<T, N>); 3],
    newest: usize,
    len: usize,
}

impl<T: Real, const N: usize> Path<T, N> {
    /// Whether the path's bookkeeping is possible (at most three points, the newest one of
    /// them, every parameter finite): `false` means its memory was overwritten. (A NaN
    /// parameter would not fail a solve: it would only turn the extrapolation off, and
    /// change the answer within the tolerance without a trace.)
    pub fn is_sound(&self) -> bool {
        self.len <= self.points.len()
            && self.newest < self.points.len()
            && self.points.iter().all(|p| p.0.is_finite())
    }

    /// Every coordinate of every point finite: `false` means a stray write (no solve
    /// records a point that is not). Read only where a solve failed.
    pub fn is_finite(&self) -> bool {
        self.points.iter().all(|(_, x)| {
            x.nodes()
                .iter()
                .all(|c| c[0].is_finite() && c[1].is_finite())
        })
    }

    /// A path with no equilibrium on it yet.
    pub fn new() -> Self {
        Path {
            points: [(T::ZERO, DofVector::filled(T::ZERO)); 3],
            newest: 0,
            len: 0,
        }
    }

    /// A path that starts at the equilibrium `x` at parameter `s`.
    pub fn starting_at(s: T, x: &DofVector<T, N>) -> Self {
        let mut p = Self::new();
        p.push(s, x);
        p
    }

    /// Adds the equilibrium `x` at parameter `s` (after the others along the path).
    pub fn push(&mut self, s: T, x: &DofVector<T, N>) {
        self.newest = (self.newest + 1) % 3;
        if let Some(p) = self.points.get_mut(self.newest) {
            *p = (s, *x);
        }
        self.len = (self.len + 1).min(3);
    }

    /// Adds the equilibrium `x` a step `h` after the newest, with every parameter taken
    /// relative to it (the newest at 0, the others at minus their distance): parameters
    /// then stay small — a few steps — however far the path runs, so f32 keeps them exact
    /// where absolute times would stop resolving the steps.
    pub fn advance(&mut self, h: T, x: &DofVector<T, N>) {
        for p in self.points.iter_mut().take(3) {
            p.0 -= h;
        }
        self.push(T::ZERO, x);
    }

    /// How many equilibria are on record (at most 3).
    pub fn len(&self) -> usize {
        self.len
    }

    /// No equilibrium on record yet.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The `k`-th newest equilibrium (0: the newest) and its parameter.
    pub fn point(&self, k: usize) -> Option<&(T, DofVector<T, N>)> {
        if k >= self.len {
            return None;
        }
        self.points.get((self.newest + 3 - k % 3) % 3)
    }

    /// The start for the solve of `net` at parameter `s`, into `x`: the extrapolation of
    /// the path when it predicts `net`'s held nodes, else the newest equilibrium. Returns
    /// the points the extrapolation went through (3, 2, or 1: the newest itself; 0 and `x`
    /// untouched for an empty path).
    pub fn predict_into<const E: usize>(
        &self,
        s: T,
        net: &Network<T, N, E>,
        x: &mut DofVector<T, N>,
    ) -> usize {
        self.predict_at(net, x, |p| (s, [p[0].0, p[1].0, p[2].0]))
    }

    /// [`Path::predict_into`] with the path parametrised by the posture instead of its own
    /// parameters: for a network whose equilibrium depends on its held nodes alone (no
    /// muscle, so no time), each point's parameter is its held nodes' offset from the
    /// newest one's along the new move, and the new posture's is that move's length. A
    /// sweep that reverses then interpolates instead of extrapolating past the turn: back
    /// at a posture on record, the prediction is that equilibrium.
    pub fn predict_along_posture_into<const E: usize>(
        &self,
        net: &Network<T, N, E>,
        x: &mut DofVector<T, N>,
    ) -> usize {
        self.predict_at(net, x, |p| {
            // One pass over the held nodes: the move d from the newest point, |d|², and
            // each older point's offset from the newest along d (times |d|).
            let (mut squared, mut s1, mut s2) = (T::ZERO, T::ZERO, T::ZERO);
            let points = p[0]
                .1
                .nodes()
                .iter()
                .zip(p[1].1.nodes())
                .zip(p[2].1.nodes());
            for (node, ((a, b), c)) in net.nodes().iter().zip(points) {
                if node.fixed {
                    let d = [node.x - a[0], node.y - a[1]];
                    squared += d[0] * d[0] + d[1] * d[1];
                    s1 += (b[0] - a[0]) * d[0] + (b[1] - a[1]) * d[1];
                    s2 += (c[0] - a[0]) * d[0] + (c[1] - a[1]) * d[1];
                }
            }
            // No move: the parameters are 0/0, NaN, which the weights refuse (the newest
            // is taken).
            let length = squared.sqrt();
            (length, [T::ZERO, s1 / length, s2 / length])
        })
    }

    /// The prediction into `x` with the new parameter and the points' from `parameters`.
    fn predict_at<const E: usize>(
        &self,
        net: &Network<T, N, E>,
        x: &mut DofVector<T, N>,
        parameters: impl Fn([&(T, DofVector<T, N>); 3]) -> (T, [T; 3]),
    ) -> usize {
        let (Some(p0), Some(p1)) = (self.point(0), self.point(1)) else {
            if let Some((_, newest)) = self.point(0) {
                *x = *newest;
                return 1;
            }
            return 0;
        };
        // With two points the third weight is zero (and the second point stands in for
        // the third).
        let p2 = self.point(2).unwrap_or(p1);
        let (s, at_points) = parameters([p0, p1, p2]);
        for order in [3usize, 2] {
            if self.len < order {
                continue;
            }
            let Some(w) = lagrange_weights(s, at_points, order) else {
                continue;
            };
            let at = |i: usize| {
                let (a, b, c) = (p0.1.node(i), p1.1.node(i), p2.1.node(i));
                [
                    w[0] * a[0] + w[1] * b[0] + w[2] * c[0],
                    w[0] * a[1] + w[1] * b[1] + w[2] * c[1],
                ]
            };
            // One pass: the free nodes are written, the held ones decide (a refusal leaves
            // `x` partly written, and the next order or the fallback rewrites it).
            if fill_predicting_held_nodes(net, at, &p0.1, &w, x) {
                return order;
            }
        }
        *x = p0.1;
        1
    }
}

impl<T: Real, const N: usize> Default for Path<T, N> {
    fn default() -> Self {
        Self::new()
    }
}

/// Weights of the Lagrange polynomial through the first `order` points evaluated at `s`;
/// `None` when two parameters coincide (in rounding) or the weights are large, i.e. the
/// new step is more than about three of the last ones long, where extrapolation
/// amplifies more than it predicts.
fn lagrange_weights<T: Real>(s: T, at: [T; 3], order: usize) -> Option<[T; 3]> {
    let mut w = [T::ZERO; 3];
    let mut magnitude = T::ZERO;
    let order = order.min(3); // (tells the optimiser every index is in range: no panic path)
    for j in 0..order {
        // One division per weight (numerator and denominator products first): the
        // divisions are independent, where dividing factor by factor chained them.
        let (mut num, mut den) = (T::ONE, T::ONE);
        for m in 0..order {
            if m != j {
                num *= s - at[m];
                den *= at[j] - at[m];
            }
        }
        let wj = num / den;
        if !wj.is_finite() {
            return None;
        }
        magnitude += wj.abs();
        w[j] = wj;
    }
    // Σ|w| is 7 for equal steps of a quadratic (3, −3, 1) and 3 for a secant (2, −1).
    if magnitude > T::from_f64(32.0) {
        return None;
    }
    Some(w)
}

/// Writes the prediction `at` of every free node into `x` (held nodes: where `net` holds
/// them) while checking that each held node's prediction is within half its actual move
/// (from `newest` to where `net` holds it) of its actual position, plus the rounding of the
/// weighted sum; false at the first held node that is not.
fn fill_predicting_held_nodes<T: Real, const N: usize, const E: usize>(
    net: &Network<T, N, E>,
    at: impl Fn(usize) -> [T; 2],
    newest: &DofVector<T, N>,
    w: &[T; 3],
    x: &mut DofVector<T, N>,
) -> bool {
    let weight = w[0].abs() + w[1].abs() + w[2].abs();
    for (i, node) in net.nodes().iter().enumerate() {
        if !node.fixed {
            x.set_node(i, at(i));
            continue;
        }
        let (p, a, n) = (at(i), net.position(i), newest.node(i));
        x.set_node(i, a);
        let miss = [p[0] - a[0], p[1] - a[1]];
        let moved = [a[0] - n[0], a[1] - n[1]];
        let scale = a[0].abs().max(a[1].abs()).max(n[0].abs()).max(n[1].abs());
        let rounding = T::from_f64(16.0) * T::EPSILON * weight * scale;
        let miss_sq = miss[0] * miss[0] + miss[1] * miss[1];
        let allowed =
            T::from_f64(0.25) * (moved[0] * moved[0] + moved[1] * moved[1]) + rounding * rounding;
        if !(miss_sq <= allowed) {
            // A miss (rare, so the scan is paid only here): a NaN prediction, which only a
            // stray write into the path makes, would have made it without a trace — the next
            // order or the newest equilibrium taken instead, the answer changed within the
            // tolerance. The start is made NaN instead, so that the solve fails on it and
            // the damage is reported.
            let nan = |j: usize| {
                let p = at(j);
                !(p[0].is_finite() && p[1].is_finite())
            };
            if (0..=i).any(nan) {
                *x = DofVector::filled(T::NAN);
                return true;
            }
            return false;
        }
    }
    true
}

crate::layout::layout!(impl[T: Real, const N: usize] Path<T, N> {
    points: [(T, DofVector<T, N>); 3],
    newest: usize,
    len: usize,
});

#[cfg(test)]
mod tests {
    use super::Path;

    #[test]
    fn a_path_is_sound_with_at_most_three_points_and_its_newest_among_them() {
        let path = Path::<f64, 2>::new();
        assert!(path.is_sound());
        for (len, newest, sound) in [(3, 2, true), (4, 0, false), (0, 3, false), (3, 3, false)] {
            let mut p = path;
            (p.len, p.newest) = (len, newest);
            assert_eq!(p.is_sound(), sound, "len {len}, newest {newest}");
        }
    }
}
