//! The appendix's solution procedure (seed F.2.1/F.2.2), for any network:
//!
//! 1. element directions from the initial geometry (the code's `atan2d`, `cosd`, `sind`,
//!    computed as `(dx, dy)/length`, see [`Direction::thesis`]), stiffness
//!    matrices `k[m −m; −m m]`, assembly of the free block (the nodes that are not held);
//! 2. `X = pinv(K_free) · F_free` — the minimum-norm solution (see [`crate::linalg`]);
//! 3. the nodes are moved by `X`, the directions recomputed on the displaced geometry
//!    and the stiffness reassembled with the *same* `k`;
//! 4. the reactions at the held nodes are `K_p[held, free] · X`.
//!
//! This is small-displacement theory with one geometry update, *not* an equilibrium —
//! reproduced because thesis mode must match the published code. Each posture starts
//! stress-free.

use crate::dofs::{DofMatrix, DofVector};
use crate::element::{stiffness_block, Block, Direction};
use crate::error::Error;
use crate::linalg::min_norm_solve;
use crate::network::Network;
use crate::real::Real;

/// Sign of the element matrices in the first pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FirstPassSign {
    /// `k[m −m; −m m]`, as in F.2.2.
    Usual,
    /// THESIS QUIRK (F.2.1): the first pass multiplies by
    /// `neg = [-ones(2,2), ones(2,2); ones(2,2), -ones(2,2)]`, i.e. `k[−m m; m −m]`, so
    /// the computed displacement points *against* the load. The second pass (the
    /// reactions) uses the usual sign.
    Negated,
}

/// What the two passes produce.
#[derive(Clone, Copy, Debug)]
pub struct TwoPassResult<T, const N: usize> {
    /// Displacement of every node (zero for held nodes).
    pub displacement: DofVector<T, N>,
    /// Reaction `[fx, fy]` at every held node (zero for free nodes).
    pub reaction: DofVector<T, N>,
    /// Numerical rank of the free block.
    pub rank: usize,
}

fn directions<T: Real, const N: usize, const E: usize>(
    net: &Network<T, N, E>,
    pos: &DofVector<T, N>,
) -> Result<[Direction<T>; E], Error> {
    let mut dirs = [Direction {
        c: T::ZERO,
        s: T::ZERO,
    }; E];
    for (i, e) in net.elements().iter().enumerate() {
        dirs[i] = Direction::thesis(pos.node(e.from), pos.node(e.to))
            .ok_or(Error::ZeroLengthElement { element: i })?;
    }
    Ok(dirs)
}

fn add_block<T: Real>(dst: Option<&mut Block<T>>, src: &Block<T>, sign: T) {
    let Some(dst) = dst else { return };
    for r in 0..2 {
        for c in 0..2 {
            dst[r][c] += sign * src[r][c];
        }
    }
}

/// Runs the appendix procedure on `net` with its loads.
pub fn solve<T: Real, const N: usize, const E: usize>(
    net: &Network<T, N, E>,
    first_pass: FirstPassSign,
) -> Result<TwoPassResult<T, N>, Error> {
    let nodes = net.nodes();
    // Compact index of each free node in the free block (usize::MAX for held nodes).
    let mut slot = [usize::MAX; N];
    let mut free = 0;
    for (i, n) in nodes.iter().enumerate() {
        if !n.fixed {
            slot[i] = free;
            free += 1;
        }
    }
    let mut pos: DofVector<T, N> = DofVector::filled(T::ZERO);
    for i in 0..nodes.len() {
        pos.set_node(i, net.position(i));
    }

    // Pass 1: assemble the free block and the free loads.
    let dirs = directions(net, &pos)?;
    let sign = match first_pass {
        FirstPassSign::Usual => T::ONE,
        FirstPassSign::Negated => -T::ONE,
    };
    let mut k_free: DofMatrix<T, N> = DofMatrix::filled(T::ZERO);
    for (e, d) in net.elements().iter().zip(dirs.iter()) {
        let b = stiffness_block(e.stiffness, *d);
        let (sf, st) = (slot[e.from], slot[e.to]);
        if sf != usize::MAX {
            add_block(k_free.block_mut(sf, sf), &b, sign);
        }
        if st != usize::MAX {
            add_block(k_free.block_mut(st, st), &b, sign);
        }
        if sf != usize::MAX && st != usize::MAX {
            add_block(k_free.block_mut(sf, st), &b, -sign);
            add_block(k_free.block_mut(st, sf), &b, -sign);
        }
    }
    let mut f_free: DofVector<T, N> = DofVector::filled(T::ZERO);
    for (i, load) in net.loads().iter().enumerate() {
        if slot[i] != usize::MAX {
            f_free.set_node(slot[i], *load);
        }
    }
    let sol = min_norm_solve(&mut k_free, &f_free, 2 * free)?;

    // Move the free nodes.
    let mut displacement: DofVector<T, N> = DofVector::filled(T::ZERO);
    for i in 0..nodes.len() {
        if slot[i] != usize::MAX {
            let u = sol.x.node(slot[i]);
            displacement.set_node(i, u);
            let p = pos.node(i);
            pos.set_node(i, [p[0] + u[0], p[1] + u[1]]);
        }
    }

    // Pass 2: directions on the displaced geometry, usual sign; reactions at held nodes
    // are the off-diagonal blocks −k·m' times the free node's displacement.
    let dirs_p = directions(net, &pos)?;
    let mut reaction: DofVector<T, N> = DofVector::filled(T::ZERO);
    for (e, d) in net.elements().iter().zip(dirs_p.iter()) {
        let b = stiffness_block(e.stiffness, *d);
        for (held, other) in [(e.from, e.to), (e.to, e.from)] {
            if slot[held] == usize::MAX && slot[other] != usize::MAX {
                let u = displacement.node(other);
                let r = reaction.node(held);
                reaction.set_node(
                    held,
                    [
                        r[0] - (b[0][0] * u[0] + b[0][1] * u[1]),
                        r[1] - (b[1][0] * u[0] + b[1][1] * u[1]),
                    ],
                );
            }
        }
    }
    Ok(TwoPassResult {
        displacement,
        reaction,
        rank: sol.rank,
    })
}
