//! The F.2.2 procedure for the thesis PDM's own topology, without the generic network.
//!
//! [`super::two_pass()`] solves any network: it builds one (validating each node and
//! element), finds the free slots, gathers the force method's columns and matches their
//! ends pairwise to assemble the Gram matrix. For the thesis PDM all of that is the same
//! at every posture — six elements, Node0, Node1, NodeA, NodeB free, the toes held, and
//! nine element pairs that share a free node — so here it is written out, and a posture
//! costs the geometry-dependent arithmetic only (~870 instead of ~3 250 x86 instructions).
//!
//! Up to the Gram matrix the arithmetic is the generic path's, operation for operation
//! (element order, the sums' order). The force method's solve is then written for the
//! PDM's sparsity ([`gram_solve`], same rank certificate as
//! [`crate::linalg::determinate_min_norm_solve`]) and the toe force as `k·|n·u|`, so the
//! toe forces agree with the generic path to rounding, not bit for bit:
//! `tests/thesis_kernel.rs` checks all 300 postures against the generic path, which the
//! Octave cross-checks compare with the appendix code itself (and they run through this
//! kernel too). Anything out of the ordinary — a zero-length element, a rank the
//! certificate cannot vouch for — returns `None`, and the caller takes the generic path
//! (which then also reports the error).

use super::{pdm_posture, PdmPosture, ToeForces, PDM_ELEMENTS};
use crate::element::Direction;
use crate::linalg::Square;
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
    let PdmPosture {
        positions: mut pos,
        stiffness,
    } = pdm_posture::<T>(index, pose);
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
    // The diagonal is each column's count of free ends: a column of B is the unit
    // direction ±n at each free end, and |n|² = 1 (computing c² + s² would only add its
    // rounding). Known before the directions are, so the pivots of Tendon0, Tendon1b and
    // Tendon2b (2, 1, 1) leave the critical path ([`gram_solve`]).
    for j in 0..6 {
        g[j][j] = T::from_f64(FREE_ENDS[j]);
        trace_k += g[j][j] * stiffness[j];
    }
    for &(i, j, same) in PAIRS.iter() {
        let dot = dir[i][0] * dir[j][0] + dir[i][1] * dir[j][1];
        let v = if same { dot } else { -dot };
        g[i][j] = v;
        g[j][i] = v;
    }
    let z = gram_solve(&g, &bt_f, &inv_k, trace_k)?;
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
    // Toe2) on the displaced geometry. The appendix takes the norm of `K_e·u` with `K_e =
    // k·n nᵀ`, which is `k·|n·u|` (|n| = 1): one square root and one division per toe,
    // where forming the block and the reaction vector chained a second square root
    // behind them (the same value to rounding; the Octave tests bound it to 1e-9).
    let mut toe = [T::ZERO; 2];
    for (t, (e, free)) in toe.iter_mut().zip([(4usize, 2usize), (5, 3)]) {
        let (a, b, _) = PDM_ELEMENTS[e];
        let (dx, dy) = (pos[b][0] - pos[a][0], pos[b][1] - pos[a][1]);
        if dx == T::ZERO && dy == T::ZERO {
            return None;
        }
        let u = x[free];
        *t = stiffness[e] * (dx * u[0] + dy * u[1]).abs() / (dx * dx + dy * dy).sqrt();
    }
    Some(ToeForces {
        toe1: toe[0],
        toe2: toe[1],
    })
}

/// The force method's `z = G⁻¹·diag(1/k)·G⁻¹·Bᵀf` for the PDM's Gram matrix (what
/// [`crate::linalg::determinate_min_norm_solve`] computes for any network, with the same
/// rank certificate), by blocks. Tendon0, Tendon1b and Tendon2b (`P`) share no free node
/// with each other (no `PAIRS` entry between them), so their block `D` of `G` is
/// diagonal; the Schur complement `S = G_QQ − Cᵀ·D⁻¹·C` on Tendon1a, Tendon2a and the
/// implant (`Q`) is 3×3, inverted by its adjugate (Golub & Van Loan §3.2.10 for the
/// block elimination). Why: a posture is bound by the latency of dependent divisions and
/// multiply–adds, not by their number — the column-order LDLᵀ of `G` chained six pivots
/// (a division each) and each triangular solve six rows; here there are three
/// independent divisions and one for `det S`, and a solve is three dependent steps
/// (172 → 107 ns a posture). `S` is positive definite exactly when its leading minors
/// are positive (Sylvester's criterion), which replaces the LDLᵀ's pivot test. The
/// rounding differs from the column order's in the last bits, by more at the sweep's
/// nearly singular postures; `tests/thesis_kernel.rs` bounds the difference in f64 and
/// checks that in f32 the kernel is as accurate as the generic path.
fn gram_solve<T: Real>(
    g: &Square<T, 6>,
    bt_f: &[T; 6],
    inv_k: &[T; 6],
    trace_k: T,
) -> Option<[T; 6]> {
    // The three independent pivots and their columns (rows 1, 2, 3 only: PAIRS).
    let (d0, d4, d5) = (g[0][0], g[4][4], g[5][5]);
    if !(d0 > T::ZERO && d4 > T::ZERO && d5 > T::ZERO) {
        return None;
    }
    let (r0, r4, r5) = (T::ONE / d0, T::ONE / d4, T::ONE / d5);
    let (l10, l20) = (g[1][0] * r0, g[2][0] * r0);
    let (l14, l34) = (g[4][1] * r4, g[4][3] * r4);
    let (l25, l35) = (g[5][2] * r5, g[5][3] * r5);
    // S = G_QQ − Cᵀ·D⁻¹·C on Tendon1a, Tendon2a, the implant: [[a, b, c], [b, d, e], [c, e, f]].
    let a = g[1][1] - g[1][0] * l10 - g[4][1] * l14;
    let b = g[2][1] - g[2][0] * l10;
    let d = g[2][2] - g[2][0] * l20 - g[5][2] * l25;
    let c = g[3][1] - g[4][3] * l14;
    let e = g[3][2] - g[5][3] * l25;
    let f = g[3][3] - g[4][3] * l34 - g[5][3] * l35;
    // S⁻¹ by its adjugate: one division, where an LDLᵀ of S chains three.
    let (a11, a12, a13) = (d * f - e * e, c * e - b * f, b * e - c * d);
    let (a22, a23, a33) = (a * f - c * c, b * c - a * e, a * d - b * b);
    let det_s = a * a11 + b * a12 + c * a13;
    if !(a > T::ZERO && a33 > T::ZERO && det_s > T::ZERO) {
        return None;
    }
    let inv_det = T::ONE / det_s;
    let (s11, s12, s13) = (a11 * inv_det, a12 * inv_det, a13 * inv_det);
    let (s22, s23, s33) = (a22 * inv_det, a23 * inv_det, a33 * inv_det);
    // The rank certificate of `determinate_min_norm_solve` (m = 6 columns, n = 8 DOFs):
    // λmin(G) ≥ det G · (5 / trace G)⁵ must reach 2·n·trace K·ε·max(1/k).
    let det = d0 * d4 * d5 * det_s;
    let trace_g = g[0][0] + g[1][1] + g[2][2] + g[3][3] + g[4][4] + g[5][5];
    let mut max_inv_k = T::ZERO;
    for v in inv_k.iter() {
        max_inv_k = max_inv_k.max(*v);
    }
    let need = T::from_f64(2.0 * 8.0) * trace_k * T::EPSILON * max_inv_k;
    let ratio = T::from_f64(5.0) / trace_g;
    let ratio2 = ratio * ratio;
    let lower = det * (ratio2 * ratio2 * ratio);
    if !(need.is_finite() && lower >= need) {
        return None;
    }
    // G·z = v: y = D⁻¹·v_P, z_Q = S⁻¹·(v_Q − Cᵀy), z_P = y − D⁻¹·C·z_Q.
    let solve = |v: [T; 6]| -> [T; 6] {
        let (y0, y4, y5) = (v[0] * r0, v[4] * r4, v[5] * r5);
        let q1 = v[1] - g[1][0] * y0 - g[4][1] * y4;
        let q2 = v[2] - g[2][0] * y0 - g[5][2] * y5;
        let q3 = v[3] - g[4][3] * y4 - g[5][3] * y5;
        let z1 = s11 * q1 + s12 * q2 + s13 * q3;
        let z2 = s12 * q1 + s22 * q2 + s23 * q3;
        let z3 = s13 * q1 + s23 * q2 + s33 * q3;
        let z0 = y0 - l10 * z1 - l20 * z2;
        let z4 = y4 - l14 * z1 - l34 * z3;
        let z5 = y5 - l25 * z2 - l35 * z3;
        [z0, z1, z2, z3, z4, z5]
    };
    let mut z = solve(*bt_f);
    let mut check = T::ZERO;
    for (zi, w) in z.iter_mut().zip(inv_k.iter()) {
        *zi *= *w;
        check += *zi;
    }
    let z = solve(z);
    for zi in z.iter() {
        check += *zi;
    }
    check.is_finite().then_some(z)
}
