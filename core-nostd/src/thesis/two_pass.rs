//! The appendix's solution procedure (seed F.2.1/F.2.2), for any network:
//!
//! 1. element directions from the initial geometry (the code's `atan2d`, `cosd`, `sind`,
//!    computed as `(dx, dy)/length`, see [`Direction::thesis`]), stiffness
//!    matrices `k[m −m; −m m]`, assembly of the free block (the nodes that are not held);
//! 2. `X = pinv(K_free) · F_free` — the minimum-norm solution (see [`crate::linalg`]);
//!    when the elements on free nodes are fewer than the free DOFs and independent (the
//!    thesis Y and PDM are), by the force method without assembling `K_free`;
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
use crate::linalg::{
    certified_semidefinite_solve, check_finite, determinate_min_norm_solve, min_norm_solve,
    MinNormSolution, Square,
};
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

/// Pass 1's free block: the network, its element directions, each node's free slot
/// (`usize::MAX` for held nodes), the number of free nodes and the first pass's sign.
struct FreeBlock<'a, T, const N: usize, const E: usize> {
    net: &'a Network<T, N, E>,
    dirs: &'a [Direction<T>; E],
    slot: &'a [usize; N],
    free: usize,
    sign: T,
}

impl<T: Real, const N: usize, const E: usize> FreeBlock<'_, T, N, E> {
    /// Calls `add(p, q, block, sign)` for every 2×2 block of the free stiffness matrix: `p`,
    /// `q` are the free slots of an element's ends, `block` its `k·m`, with the first pass's
    /// sign on the diagonal blocks and the opposite one off the diagonal.
    fn assemble(&self, mut add: impl FnMut(usize, usize, &Block<T>, T)) {
        for (e, d) in self.net.elements().iter().zip(self.dirs.iter()) {
            let b = stiffness_block(e.stiffness(), *d);
            let sf = self.slot.get(e.from).copied().unwrap_or(usize::MAX);
            let st = self.slot.get(e.to).copied().unwrap_or(usize::MAX);
            if sf != usize::MAX {
                add(sf, sf, &b, self.sign);
            }
            if st != usize::MAX {
                add(st, st, &b, self.sign);
            }
            if sf != usize::MAX && st != usize::MAX {
                add(sf, st, &b, -self.sign);
                add(st, sf, &b, -self.sign);
            }
        }
    }

    /// Calls `set(slot, load)` for every free node's load.
    fn loads(&self, mut set: impl FnMut(usize, [T; 2])) {
        for (load, &s) in self.net.loads().iter().zip(self.slot.iter()) {
            if s != usize::MAX {
                set(s, *load);
            }
        }
    }

    /// `X = pinv(K_free)·F_free` by the force method when the elements on free nodes are
    /// independent columns of `K_free = sign·B·diag(k)·Bᵀ` (see
    /// [`determinate_min_norm_solve`]); `None` when they are not, or the rank is in doubt.
    /// `B`'s column for an element is `+m` at its first node's slot and `−m` at its
    /// second's (held ends have none), `m = (c, s)` its direction: `k·g·gᵀ` is exactly the
    /// element's blocks as [`FreeBlock::assemble`] adds them.
    fn solve_determinate(&self) -> Option<MinNormSolution<T, N>> {
        // The Gram matrix is sized to the columns (the thesis Y: 3, the PDM: 6).
        let slot = |n: usize| self.slot.get(n).copied().unwrap_or(usize::MAX);
        let columns = self
            .net
            .elements()
            .iter()
            .filter(|e| slot(e.from) != usize::MAX || slot(e.to) != usize::MAX)
            .count();
        match columns {
            0 => None,
            1..=4 => self.solve_determinate_in::<4>(),
            5..=6 => self.solve_determinate_in::<6>(),
            7..=8 => self.solve_determinate_in::<8>(),
            9..=16 => self.solve_determinate_in::<16>(),
            _ => None,
        }
    }

    fn solve_determinate_in<const D: usize>(&self) -> Option<MinNormSolution<T, N>> {
        // Each column: the free slots of its ends (usize::MAX if held), its direction.
        let mut ends = [(usize::MAX, usize::MAX); D];
        let mut dir = [[T::ZERO; 2]; D];
        let mut inv_k = [T::ZERO; D];
        let mut bt_f = [T::ZERO; D];
        let mut m = 0;
        let loads = self.net.loads();
        let load = |node: usize| loads.get(node).copied().unwrap_or([T::ZERO; 2]);
        for (e, d) in self.net.elements().iter().zip(self.dirs.iter()) {
            let sf = self.slot.get(e.from).copied().unwrap_or(usize::MAX);
            let st = self.slot.get(e.to).copied().unwrap_or(usize::MAX);
            if sf == usize::MAX && st == usize::MAX {
                continue;
            }
            // More columns than fit (so more than DOFs), or a stiffness that is not a
            // positive weight: the general path decides.
            if m >= D || !(e.stiffness() > T::ZERO) {
                return None;
            }
            let (c, s) = (d.c, d.s);
            let mut r = T::ZERO;
            if sf != usize::MAX {
                let f = load(e.from);
                r += c * f[0] + s * f[1];
            }
            if st != usize::MAX {
                let f = load(e.to);
                r -= c * f[0] + s * f[1];
            }
            ends[m] = (sf, st);
            dir[m] = [c, s];
            inv_k[m] = T::ONE / e.stiffness();
            bt_f[m] = r;
            m += 1;
        }
        // G = BᵀB: columns meet only at shared free slots, with the product of their signs.
        // A held end is given a slot number no other end has (from the top of the range),
        // so the off-diagonal terms need no test for held ends.
        let mut trace_k = T::ZERO;
        let mut g: Square<T, D> = [[T::ZERO; D]; D];
        for (j, e) in ends.iter_mut().enumerate().take(m) {
            let free_ends = usize::from(e.0 != usize::MAX) + usize::from(e.1 != usize::MAX);
            if e.0 == usize::MAX {
                e.0 = usize::MAX - 2 * j;
            }
            if e.1 == usize::MAX {
                e.1 = usize::MAX - 2 * j - 1;
            }
            let d = dir[j];
            g[j][j] = T::from_usize(free_ends) * (d[0] * d[0] + d[1] * d[1]);
            trace_k += g[j][j] / inv_k[j];
        }
        for i in 1..m.min(D) {
            let (fi, ti) = ends[i];
            for j in 0..i {
                let (fj, tj) = ends[j];
                let same = usize::from(fi == fj) + usize::from(ti == tj);
                let opposite = usize::from(fi == tj) + usize::from(ti == fj);
                if same + opposite != 0 {
                    let dot = dir[i][0] * dir[j][0] + dir[i][1] * dir[j][1];
                    let v = (T::from_usize(same) - T::from_usize(opposite)) * dot;
                    g[i][j] = v;
                    g[j][i] = v;
                }
            }
        }
        let z = determinate_min_norm_solve(&mut g, &bt_f, &inv_k, m, 2 * self.free, trace_k)?;
        // X = sign·B·z.
        let mut x: DofVector<T, N> = DofVector::filled(T::ZERO);
        for ((&(sf, st), d), &zj) in ends.iter().zip(dir.iter()).zip(z.iter()).take(m) {
            let u = [self.sign * d[0] * zj, self.sign * d[1] * zj];
            if sf < self.free {
                let p = x.node(sf);
                x.set_node(sf, [p[0] + u[0], p[1] + u[1]]);
            }
            if st < self.free {
                let p = x.node(st);
                x.set_node(st, [p[0] - u[0], p[1] - u[1]]);
            }
        }
        Some(MinNormSolution { x, rank: m })
    }

    /// `X = pinv(K_free)·F_free` in a dense `D × D` square, `D ≥ 2·free` (zero padding is
    /// exact, see [`crate::linalg`]) by a certified pivoted Cholesky, or
    /// [`FreeBlock::solve_blocks`] (Jacobi) when it cannot certify the rank. The solution
    /// is indexed by free slot.
    fn solve_dense<const D: usize>(&self) -> Result<MinNormSolution<T, N>, Error> {
        let n = 2 * self.free;
        let mut k: Square<T, D> = [[T::ZERO; D]; D];
        self.assemble(|p, q, b, sg| {
            for (r, brow) in b.iter().enumerate() {
                if let Some(row) = k.get_mut(2 * p + r) {
                    for (c, v) in brow.iter().enumerate() {
                        if let Some(dst) = row.get_mut(2 * q + c) {
                            *dst += sg * *v;
                        }
                    }
                }
            }
        });
        let mut f = [T::ZERO; D];
        self.loads(|s, load| {
            for (c, v) in load.iter().enumerate() {
                if let Some(dst) = f.get_mut(2 * s + c) {
                    *dst = *v;
                }
            }
        });
        // A NaN or infinity anywhere makes the sum non-finite; only then (or when finite
        // entries overflow it) is each entry checked, to name the first bad one.
        let mut sum = T::ZERO;
        for (row, fi) in k.iter().zip(f.iter()) {
            for v in row.iter() {
                sum += *v;
            }
            sum += *fi;
        }
        if !sum.is_finite() {
            check_finite(n, |i, j| k[i % D][j % D], |i| f[i % D])?;
        }
        if let Some((x, rank)) = certified_semidefinite_solve(&mut k, &f, n) {
            let mut out: DofVector<T, N> = DofVector::filled(T::ZERO);
            for (i, v) in x.iter().enumerate().take(n) {
                out.set(i, *v);
            }
            return Ok(MinNormSolution { x: out, rank });
        }
        // The rank is in doubt (never on the thesis sweeps): `pinv`'s own decision by
        // Jacobi, on the block matrix assembled again (the factorisation overwrote `k`).
        self.solve_blocks()
    }

    /// `X = pinv(K_free)·F_free` in node blocks, by [`min_norm_solve`]: for more than 16
    /// free DOFs, and when the dense path cannot certify the rank.
    fn solve_blocks(&self) -> Result<MinNormSolution<T, N>, Error> {
        let mut k: DofMatrix<T, N> = DofMatrix::filled(T::ZERO);
        self.assemble(|p, q, b, sg| {
            if let Some(dst) = k.block_mut(p, q) {
                for r in 0..2 {
                    for c in 0..2 {
                        dst[r][c] += sg * b[r][c];
                    }
                }
            }
        });
        let mut f: DofVector<T, N> = DofVector::filled(T::ZERO);
        self.loads(|s, load| f.set_node(s, load));
        min_norm_solve(&mut k, &f, 2 * self.free)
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
    for (s, n) in slot.iter_mut().zip(nodes.iter()) {
        if !n.fixed {
            *s = free;
            free += 1;
        }
    }
    let mut pos: DofVector<T, N> = DofVector::filled(T::ZERO);
    for i in 0..nodes.len() {
        pos.set_node(i, net.position(i));
    }

    // Pass 1: pinv of the free block times the free loads — by the force method when the
    // block is statically determinate (the thesis networks), otherwise assembled into a
    // dense matrix sized at compile time to the smallest square that holds it, so that its
    // loops unroll and it costs no capacity-sized fill.
    let dirs = directions(net, &pos)?;
    let sign = match first_pass {
        FirstPassSign::Usual => T::ONE,
        FirstPassSign::Negated => -T::ONE,
    };
    let block = FreeBlock {
        net,
        dirs: &dirs,
        slot: &slot,
        free,
        sign,
    };
    let sol = match (block.solve_determinate(), 2 * free) {
        (Some(sol), _) => sol,
        (None, 0..=4) => block.solve_dense::<4>()?,
        (None, 5..=8) => block.solve_dense::<8>()?,
        (None, 9..=16) => block.solve_dense::<16>()?,
        (None, _) => block.solve_blocks()?,
    };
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
    // are the off-diagonal blocks −k·m' times the free node's displacement. Only elements
    // from a held to a free node enter (two of the PDM's six), so only their directions
    // are taken.
    let mut reaction: DofVector<T, N> = DofVector::filled(T::ZERO);
    for (i, e) in net.elements().iter().enumerate() {
        let held_from = slot.get(e.from).is_none_or(|s| *s == usize::MAX);
        let held_to = slot.get(e.to).is_none_or(|s| *s == usize::MAX);
        let (held, other) = match (held_from, held_to) {
            (true, false) => (e.from, e.to),
            (false, true) => (e.to, e.from),
            _ => continue,
        };
        let d = Direction::thesis(pos.node(e.from), pos.node(e.to))
            .ok_or(Error::ZeroLengthElement { element: i })?;
        let b = stiffness_block(e.stiffness(), d);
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
    Ok(TwoPassResult {
        displacement,
        reaction,
        rank: sol.rank,
    })
}
