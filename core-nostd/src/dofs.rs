//! Fixed-capacity storage indexed by degree of freedom.
//!
//! A planar node has two degrees of freedom (x, y). Stable Rust cannot size an array by
//! `2 * N` for a const generic `N`, so vectors are stored per node (`[[T; 2]; N]`) and
//! matrices as `N × N` 2×2 blocks; the flat DOF index `i` maps to node `i / 2`,
//! component `i % 2`. Memory use is `4·N²` scalars per matrix, known at compile time.
//!
//! Accessors never panic (the firmware links with `panic-never`): an index beyond the
//! capacity reads as the default value and a write there is dropped. Callers index only
//! within the network's counts, which are at most the capacity.

/// A vector of `2·N` degrees of freedom.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DofVector<X, const N: usize> {
    v: [[X; 2]; N],
}

impl<X: Copy + Default, const N: usize> DofVector<X, N> {
    /// Every component `x`.
    pub fn filled(x: X) -> Self {
        DofVector { v: [[x; 2]; N] }
    }
    #[inline]
    /// Component `i` (node `i / 2`, axis `i % 2`); the default beyond the capacity.
    pub fn get(&self, i: usize) -> X {
        self.v.get(i >> 1).map_or(X::default(), |b| b[i & 1])
    }
    #[inline]
    /// Sets component `i` (dropped beyond the capacity).
    pub fn set(&mut self, i: usize, x: X) {
        if let Some(b) = self.v.get_mut(i >> 1) {
            b[i & 1] = x;
        }
    }
    /// The two components of node `n`.
    #[inline]
    pub fn node(&self, n: usize) -> [X; 2] {
        self.v.get(n).copied().unwrap_or([X::default(); 2])
    }
    /// All `N` nodes' components, in order.
    #[inline]
    pub fn nodes(&self) -> &[[X; 2]; N] {
        &self.v
    }
    #[inline]
    /// All `N` nodes' components, to write.
    pub(crate) fn nodes_mut(&mut self) -> &mut [[X; 2]; N] {
        &mut self.v
    }
    #[inline]
    /// Sets both components of node `n` (dropped beyond the capacity).
    pub fn set_node(&mut self, n: usize, x: [X; 2]) {
        if let Some(b) = self.v.get_mut(n) {
            *b = x;
        }
    }
}

/// A square matrix of `2·N × 2·N` degrees of freedom, stored as 2×2 node blocks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DofMatrix<T, const N: usize> {
    b: [[[[T; 2]; 2]; N]; N],
}

impl<T: Copy + Default, const N: usize> DofMatrix<T, N> {
    /// Every entry `x`.
    pub fn filled(x: T) -> Self {
        DofMatrix {
            b: [[[[x; 2]; 2]; N]; N],
        }
    }
    #[inline]
    /// Entry `(i, j)`; the default beyond the capacity.
    pub fn get(&self, i: usize, j: usize) -> T {
        self.b
            .get(i >> 1)
            .and_then(|row| row.get(j >> 1))
            .map_or(T::default(), |blk| blk[i & 1][j & 1])
    }
    #[inline]
    /// Sets entry `(i, j)` (dropped beyond the capacity).
    pub fn set(&mut self, i: usize, j: usize, x: T) {
        if let Some(blk) = self.b.get_mut(i >> 1).and_then(|row| row.get_mut(j >> 1)) {
            blk[i & 1][j & 1] = x;
        }
    }
    /// Block `(r, c)`: the coupling of node `r`'s DOFs with node `c`'s (`None` beyond
    /// the capacity).
    #[inline]
    pub(crate) fn block_mut(&mut self, r: usize, c: usize) -> Option<&mut [[T; 2]; 2]> {
        self.b.get_mut(r).and_then(|row| row.get_mut(c))
    }
    #[inline]
    /// Block `(r, c)` to read (`None` beyond the capacity).
    pub fn block(&self, r: usize, c: usize) -> Option<&[[T; 2]; 2]> {
        self.b.get(r).and_then(|row| row.get(c))
    }
    /// Zeroes the blocks on and below the diagonal of the leading `nodes × nodes` ones,
    /// leaving the rest: what a symmetric assembly for [`crate::linalg::ldlt_blocks`]
    /// (which reads only those) needs, at half the work.
    pub(crate) fn clear_lower_leading(&mut self, nodes: usize) {
        for (r, row) in self.b.iter_mut().enumerate().take(nodes) {
            for blk in row.iter_mut().take(r + 1) {
                *blk = [[T::default(); 2]; 2];
            }
        }
    }
}

crate::layout::layout!(impl[X: crate::layout::Layout, const N: usize] DofVector<X, N> { v: [[X; 2]; N] });
