//! The Newton solver's factorisation: block `LDLᵀ` of a shifted symmetric stiffness matrix,
//! and its solve (Golub & Van Loan §4.1.2, §4.2.9).

use crate::dofs::{DofMatrix, DofVector};
use crate::real::Real;

/// Factorisation `A + μI = L D Lᵀ` (`L` unit lower triangular, `D` diagonal) of the leading
/// `nodes × nodes` node blocks of a symmetric `a`, in place: the Newton step's solve. Worked
/// by 2×2 node blocks, the storage's own unit, so each update is a register-sized product
/// rather than a scalar access (Golub & Van Loan §4.1.2 and §4.2.9, LDLᵀ and block
/// Cholesky). `LDLᵀ` rather than `LLᵀ`: the pivots are the same numbers (`dᵢ` is the
/// square of Cholesky's `lᵢᵢ`), so the positive-definiteness test is unchanged, but there
/// are no square roots — two per node per Newton iteration, each ~50 instructions of
/// software `sqrtf` on the Cortex-M4F. Storage: diagonal block `k` holds
/// `[[1/d₀, ·], [l₁₀, 1/d₁]]` (reciprocals, so the solve multiplies), the blocks below
/// the diagonal `L`; the strict upper block triangle is neither read nor written (an
/// assembly may leave it empty), nor is entry `[0][1]` of a diagonal block. Returns false —
/// `a` then partly overwritten — if a pivot is not above `floor` (not positive definite
/// to working precision).
pub fn ldlt_blocks<T: Real, const N: usize>(
    a: &mut DofMatrix<T, N>,
    nodes: usize,
    mu: T,
    floor: T,
) -> bool {
    let nodes = nodes.min(N); // (tells the optimiser every block index is in range)
    for k in 0..nodes {
        let Some(d) = a.block(k, k).copied() else {
            return false;
        };
        // The 2×2 diagonal block [[a, b], [b, c]]: d₀ = a, d₁ = c − b²/a = det/a. The
        // reciprocals 1/a and a/det are independent divisions, where 1/d₁ after 1/a chained
        // them (the pivots are the factorisation's critical path); if a·c overflows, the
        // chained form.
        let d0 = d[0][0] + mu;
        if !(d0 > floor) {
            return false;
        }
        let c = d[1][1] + mu;
        let det = d0 * c - d[1][0] * d[1][0];
        let r0 = T::ONE / d0;
        let l10 = d[1][0] * r0;
        let (d1, r1) = if det.is_finite() {
            (det * r0, d0 / det)
        } else {
            let d1 = c - l10 * d[1][0];
            (d1, T::ONE / d1)
        };
        if !(d1 > floor) {
            return false;
        }
        if let Some(dst) = a.block_mut(k, k) {
            *dst = [[r0, d[0][1]], [l10, r1]];
        }
        // The column below: A_ik = L_ik D_k L_kkᵀ, so a row [a₀, a₁] of A_ik gives the row
        // [a₀/d₀, (a₁ − l₁₀a₀)/d₁] of L_ik.
        for i in k + 1..nodes {
            if let Some(blk) = a.block_mut(i, k) {
                for row in blk.iter_mut() {
                    *row = [row[0] * r0, (row[1] - l10 * row[0]) * r1];
                }
            }
        }
        // The trailing lower triangle: A_ij −= L_ik D_k L_jkᵀ.
        for j in k + 1..nodes {
            let Some(ljk) = a.block(j, k).copied() else {
                continue;
            };
            let wjk = [
                [ljk[0][0] * d0, ljk[0][1] * d1],
                [ljk[1][0] * d0, ljk[1][1] * d1],
            ];
            for i in j..nodes {
                let Some(lik) = a.block(i, k).copied() else {
                    continue;
                };
                if let Some(dst) = a.block_mut(i, j) {
                    for r in 0..2 {
                        for c in 0..2 {
                            dst[r][c] -= lik[r][0] * wjk[c][0] + lik[r][1] * wjk[c][1];
                        }
                    }
                }
            }
        }
    }
    true
}

/// Solves `L D Lᵀ x = v` in place with the factor of [`ldlt_blocks`].
pub fn ldlt_blocks_solve<T: Real, const N: usize>(
    l: &DofMatrix<T, N>,
    v: &mut DofVector<T, N>,
    nodes: usize,
) {
    // A full matrix (the usual case: the solver sizes it to the free nodes) gets loops of
    // compile-time length, which unroll (a third fewer instructions at 4 nodes; the
    // factorisation itself came out longer that way, so it is left alone).
    if nodes >= N {
        ldlt_blocks_solve_leading(l, v, N)
    } else {
        ldlt_blocks_solve_leading(l, v, nodes)
    }
}

#[inline(always)]
fn ldlt_blocks_solve_leading<T: Real, const N: usize>(
    l: &DofMatrix<T, N>,
    v: &mut DofVector<T, N>,
    nodes: usize,
) {
    let nodes = nodes.min(N); // (tells the optimiser every block index is in range)
    let zero = [[T::ZERO; 2]; 2];
    // L y = v, then z = D⁻¹ y (stored in v).
    for i in 0..nodes {
        let mut s = v.node(i);
        for j in 0..i {
            let lij = l.block(i, j).copied().unwrap_or(zero);
            let y = v.node(j);
            s = [
                s[0] - lij[0][0] * y[0] - lij[0][1] * y[1],
                s[1] - lij[1][0] * y[0] - lij[1][1] * y[1],
            ];
        }
        let d = l.block(i, i).copied().unwrap_or(zero);
        let y0 = s[0];
        let y1 = s[1] - d[1][0] * y0;
        v.set_node(i, [y0, y1]);
    }
    for i in 0..nodes {
        let d = l.block(i, i).copied().unwrap_or(zero);
        let y = v.node(i);
        v.set_node(i, [y[0] * d[0][0], y[1] * d[1][1]]);
    }
    // Lᵀ x = z.
    for i in (0..nodes).rev() {
        let mut s = v.node(i);
        for j in i + 1..nodes {
            let lji = l.block(j, i).copied().unwrap_or(zero);
            let x = v.node(j);
            s = [
                s[0] - lji[0][0] * x[0] - lji[1][0] * x[1],
                s[1] - lji[0][1] * x[0] - lji[1][1] * x[1],
            ];
        }
        let d = l.block(i, i).copied().unwrap_or(zero);
        let x1 = s[1];
        let x0 = s[0] - d[1][0] * x1;
        v.set_node(i, [x0, x1]);
    }
}
