//! The F.2.2 procedure for the thesis PDM's own topology, without the generic network.
//!
//! [`super::two_pass`] solves any network: it builds one (validating each node and
//! element), finds the free slots, gathers the force method's columns and matches their
//! ends pairwise to assemble the Gram matrix. For the thesis PDM all of that is the same
//! at every posture — six elements, Node0, Node1, NodeA, NodeB free, the toes held, and
//! nine element pairs that share a free node — so here it is written out, and a posture
//! costs the geometry-dependent arithmetic only (~1 100 instead of ~3 250 x86 instructions).
//!
//! The arithmetic is the generic path's, operation for operation (element order, the
//! sums' order, the same [`determinate_min_norm_solve`] with its rank certificate), so the
//! toe forces are bit-identical to it: `tests/thesis_kernel.rs` checks all 300 postures
//! against the generic path, which the Octave cross-checks compare with the appendix code
//! itself. Anything out of the ordinary — a zero-length element, a rank the certificate
//! cannot vouch for — returns `None`, and the caller takes the generic path (which then
//! also reports the error).

use super::{pdm_posture, PdmPosture, ToeForces, PDM_ELEMENTS};
use crate::element::{stiffness_block, Direction};
use crate::linalg::{determinate_min_norm_solve, Square};
use crate::real::Real;

/// The Gram matrix `BᵀB`'s nonzero off-diagonal entries `(i, j, sign)`, `i > j`: columns
/// `i` and `j` share a free node, with sign + when it is the same end of both (`from` of
/// both or `to` of both) and − otherwise (the generic path's `same − opposite`).
const PAIRS: [(usize, usize, bool); 9] = [
    (1, 0, false), // Node1: to of Tendon0, from of Tendon1a
    (2, 0, false), // Node1: to of Tendon0, from of Tendon2a
    (2, 1, true),  // Node1: from of both
    (3, 1, false), // NodeA: to of Tendon1a, from of the implant
    (3, 2, true),  // NodeB: to of both
    (4, 1, false), // NodeA: to of Tendon1a, from of Tendon1b
    (4, 3, true),  // NodeA: from of both
    (5, 2, false), // NodeB: to of Tendon2a, from of Tendon2b
    (5, 3, false), // NodeB: to of the implant, from of Tendon2b
];

/// Free ends of each column (Tendon1b and Tendon2b end at a held toe).
const FREE_ENDS: [f64; 6] = [2.0, 2.0, 2.0, 2.0, 1.0, 1.0];

/// Toe forces of one PDM posture (index and pose already checked), or `None` for the
/// generic path.
pub(super) fn posture<T: Real>(index: usize, pose: usize, force: T) -> Option<ToeForces<T>> {
    // Geometry and stiffness as `build_pdm` gets them.
    let PdmPosture { positions: mut pos, stiffness } = pdm_posture::<T>(index, pose);
    let load = [T::ZERO, -force];

    // Pass 1 by the force method: columns, Bᵀf, 1/k, the Gram matrix and trace K.
    let mut dir = [[T::ZERO; 2]; 6];
    for (d, &(a, b, _)) in dir.iter_mut().zip(PDM_ELEMENTS.iter()) {
        let m = Direction::thesis(pos[a], pos[b])?;
        *d = [m.c, m.s];
    }
    let mut inv_k = [T::ZERO; 6];
    for (ik, &k) in inv_k.iter_mut().zip(stiffness.iter()) {
        *ik = T::ONE / k;
    }
    // Only Node0 is loaded, and it is the first end of Tendon0 alone (the other columns'
    // Bᵀf are sums of zero loads: +0).
    let mut bt_f = [T::ZERO; 6];
    bt_f[0] = T::ZERO + (dir[0][0] * load[0] + dir[0][1] * load[1]);
    let mut g: Square<T, 6> = [[T::ZERO; 6]; 6];
    let mut trace_k = T::ZERO;
    for j in 0..6 {
        let d = dir[j];
        g[j][j] = T::from_f64(FREE_ENDS[j]) * (d[0] * d[0] + d[1] * d[1]);
        trace_k += g[j][j] / inv_k[j];
    }
    for &(i, j, same) in PAIRS.iter() {
        let dot = dir[i][0] * dir[j][0] + dir[i][1] * dir[j][1];
        let v = if same { dot } else { -dot };
        g[i][j] = v;
        g[j][i] = v;
    }
    let z = determinate_min_norm_solve(&mut g, &bt_f, &inv_k, 6, 8, trace_k)?;
    // X = B·z, accumulated per node in column order as the generic path does.
    let mut x = [[T::ZERO; 2]; 4];
    for ((&(a, b, _), d), &zj) in PDM_ELEMENTS.iter().zip(dir.iter()).zip(z.iter()) {
        let u = [T::ONE * d[0] * zj, T::ONE * d[1] * zj];
        if let Some(p) = x.get_mut(a) {
            *p = [p[0] + u[0], p[1] + u[1]];
        }
        if let Some(p) = x.get_mut(b) {
            *p = [p[0] - u[0], p[1] - u[1]];
        }
    }
    for (p, u) in pos.iter_mut().zip(x.iter()) {
        *p = [p[0] + u[0], p[1] + u[1]];
    }

    // Pass 2: the reactions at the toes from Tendon1b (NodeA → Toe1) and Tendon2b (NodeB →
    // Toe2) on the displaced geometry.
    let mut toe = [T::ZERO; 2];
    for (t, (e, free)) in toe.iter_mut().zip([(4usize, 2usize), (5, 3)]) {
        let (a, b, _) = PDM_ELEMENTS[e];
        let d = Direction::thesis(pos[a], pos[b])?;
        let blk = stiffness_block(stiffness[e], d);
        let u = x[free];
        let r = [
            T::ZERO - (blk[0][0] * u[0] + blk[0][1] * u[1]),
            T::ZERO - (blk[1][0] * u[0] + blk[1][1] * u[1]),
        ];
        *t = (r[0] * r[0] + r[1] * r[1]).sqrt();
    }
    Some(ToeForces { toe1: toe[0], toe2: toe[1] })
}
