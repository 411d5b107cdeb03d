//! Minimum-norm solution of a symmetric system, equal to MATLAB's `pinv(A) * b`
//! (seed appendix F.2: `X12 = pinv(glo_stiffmat(free, free)) * F(free)`).
//!
//! The free block of a tendon network is singular whenever a node has a zero-stiffness
//! mode: in the thesis networks Node0 hangs on one vertical tendon, so its lateral
//! motion has no stiffness, and in the PDM the whole triangle can slide sideways on its
//! vertical tendons. `pinv` picks the solution of least norm, which sets those modes to
//! zero (the load has no component along them).
//!
//! Method: `pinv` itself. For a symmetric matrix the singular values are the absolute
//! eigenvalues, so `A = V Λ Vᵀ` (cyclic Jacobi, Golub & Van Loan §8.5, run to machine
//! precision) gives `pinv(A) = Σ vᵢ vᵢᵀ / λᵢ` over the `|λᵢ| ≥ tol`, with MATLAB's and
//! Octave's default `tol = max(size(A)) · max|λ| · eps`. The rank decision is therefore
//! `pinv`'s own, not a pivot heuristic (a pivoted Cholesky's Schur complements carry more
//! rounding than an eigen-solver, and it mis-ranks exactly rank-deficient integer matrices
//! that `pinv` ranks correctly; see the tests).
//! Jacobi is accurate, needs no allocation, and works for either sign, including the
//! sign-flipped first pass of F.2.1.
//!
//! For the thesis matrices (measured with Octave over both sweeps) the null singular
//! values are < 0.06·tol and the smallest kept one > 6·10⁹·tol, so the rank is never
//! in doubt; the Octave tests check the results to 1e-9.
//!
//! Speed: the eigen-decomposition costs ~8 sweeps of n²/2 rotations. A semidefinite
//! matrix whose rank is beyond doubt — every thesis block — takes a pivoted Cholesky
//! instead, whose rank is *certified* to equal `pinv`'s by two eigenvalue bounds (see
//! `certified_semidefinite_solve`); Jacobi decides only when that certificate fails. A
//! block `B·diag(k)·Bᵀ` with independent columns `B` — a statically determinate network,
//! as the thesis Y and PDM — is solved before either by the force method
//! (`determinate_min_norm_solve`), which never forms it.

use crate::dofs::{DofMatrix, DofVector};
use crate::error::Error;
use crate::real::Real;

/// Bound on Jacobi sweeps. Convergence is quadratic; 8×8 stiffness blocks need 5–8.
pub const MAX_SWEEPS: usize = 50;

/// Result of [`min_norm_solve`].
#[derive(Clone, Copy, Debug)]
pub struct MinNormSolution<T, const N: usize> {
    /// `pinv(A)·b` in the leading `n` entries.
    pub x: DofVector<T, N>,
    /// Numerical rank of `A` (the number of singular values ≥ tol).
    pub rank: usize,
}

/// Solves `x = pinv(A)·b` for the leading `n × n` block of a symmetric `A`.
/// `a` is used as workspace and overwritten.
pub fn min_norm_solve<T: Real, const N: usize>(
    a: &mut DofMatrix<T, N>,
    b: &DofVector<T, N>,
    n: usize,
) -> Result<MinNormSolution<T, N>, Error> {
    if n > 2 * N {
        return Err(Error::CapacityExceeded {
            field: "degrees of freedom",
            count: n,
            capacity: 2 * N,
        });
    }
    check_finite(n, |i, j| a.get(i, j), |i| b.get(i))?;
    if let Some(fast) = certified_from_blocks(a, b, n) {
        return Ok(fast);
    }
    Ok(jacobi_min_norm(a, b, n))
}

/// Every entry of the leading `n × n` matrix and `n`-vector is finite, or the first that is
/// not, named.
pub(crate) fn check_finite<T: Real>(
    n: usize,
    a: impl Fn(usize, usize) -> T,
    b: impl Fn(usize) -> T,
) -> Result<(), Error> {
    for i in 0..n {
        for j in 0..n {
            let v = a(i, j);
            if !v.is_finite() {
                return Err(Error::NotFinite {
                    field: "stiffness matrix",
                    index: Some(i * n + j),
                    value: v.to_f64(),
                });
            }
        }
        if !b(i).is_finite() {
            return Err(Error::NotFinite {
                field: "load",
                index: Some(i),
                value: b(i).to_f64(),
            });
        }
    }
    Ok(())
}

/// The certified fast path for a matrix in node blocks: copied into the smallest dense
/// square (4, 8 or 16) that holds it, zero-padded (padding adds exact null directions
/// `eᵢ`, whose projection leaves the rest unchanged).
fn certified_from_blocks<T: Real, const N: usize>(
    a: &DofMatrix<T, N>,
    b: &DofVector<T, N>,
    n: usize,
) -> Option<MinNormSolution<T, N>> {
    fn run<T: Real, const N: usize, const D: usize>(
        a: &DofMatrix<T, N>,
        b: &DofVector<T, N>,
        n: usize,
    ) -> Option<MinNormSolution<T, N>> {
        let mut w: Square<T, D> = [[T::ZERO; D]; D];
        let mut v = [T::ZERO; D];
        for i in 0..n.min(D) {
            for j in 0..n.min(D) {
                w[i][j] = a.get(i, j);
            }
            v[i] = b.get(i);
        }
        let (x, rank) = certified_semidefinite_solve(&mut w, &v, n)?;
        let mut out: DofVector<T, N> = DofVector::filled(T::ZERO);
        for (i, xi) in x.iter().enumerate().take(n) {
            out.set(i, *xi);
        }
        Some(MinNormSolution { x: out, rank })
    }
    match n {
        0 => None,
        1..=4 => run::<T, N, 4>(a, b, n),
        5..=8 => run::<T, N, 8>(a, b, n),
        9..=16 => run::<T, N, 16>(a, b, n),
        _ => None,
    }
}

/// `pinv(A)·b` by Jacobi's eigen-decomposition, `pinv`'s own rank decision (inputs
/// already checked finite). `a` is overwritten.
fn jacobi_min_norm<T: Real, const N: usize>(
    a: &mut DofMatrix<T, N>,
    b: &DofVector<T, N>,
    n: usize,
) -> MinNormSolution<T, N> {
    let mut v: DofMatrix<T, N> = DofMatrix::filled(T::ZERO);
    for i in 0..n {
        v.set(i, i, T::ONE);
    }
    jacobi(a, &mut v, n);

    let mut lmax = T::ZERO;
    for i in 0..n {
        lmax = lmax.max(a.get(i, i).abs());
    }
    let tol = T::from_usize(n) * lmax * T::EPSILON;
    let mut x: DofVector<T, N> = DofVector::filled(T::ZERO);
    let mut rank = 0;
    for k in 0..n {
        let lambda = a.get(k, k);
        // pinv keeps σ ≥ tol (Octave: `while (sigma(r) < tol) r--`); σ = 0 never.
        if lambda.abs() < tol || lambda == T::ZERO {
            continue;
        }
        rank += 1;
        let mut vb = T::ZERO;
        for i in 0..n {
            vb += v.get(i, k) * b.get(i);
        }
        let w = vb / lambda;
        for i in 0..n {
            x.set(i, x.get(i) + v.get(i, k) * w);
        }
    }
    MinNormSolution { x, rank }
}

/// `pinv(A)·b` for a semidefinite `A` (either sign) whose rank is beyond doubt, in
/// O(n³/6) instead of Jacobi's ~8 sweeps of n²/2 rotations; `None` when the rank is in
/// doubt, so that the caller lets [`jacobi`] decide it as `pinv` does. `w` holds `A` in its
/// leading `n × n` block, zeros elsewhere, and is overwritten (by reference: a copy of the
/// 8×8 thesis block cost more than its pivot search); the solution comes back in `A`'s order.
///
/// Method: Cholesky with diagonal pivoting, `P A Pᵀ = [L₁₁; L₂₁][L₁₁; L₂₁]ᵀ + [0 0; 0 S]`,
/// stopped at step `r` when the largest remaining diagonal entry of the Schur complement
/// `S` is below `tol/4` (`tol` = `pinv`'s `n·λmax·ε`, bounded below by `n·max diag·ε`).
/// The rank is then certified to be `pinv`'s: by Weyl, `λ_{r+1}(A) ≤ λmax(S) ≤ trace S <
/// tol` (checked), and by interlacing `λ_r(A) ≥ λmin(A₁₁) ≥ 1/trace(A₁₁⁻¹)`, required to be
/// `≥ 2·tol` with `tol` bounded above by `n·trace(A)·ε` — otherwise `None`. The null space
/// of the factored matrix is spanned by the columns of `Z = [−L₁₁⁻ᵀL₂₁ᵀ; I]`; with `Π` the
/// projector onto its orthogonal complement (`Π = I − Z(ZᵀZ)⁻¹Zᵀ`, `ZᵀZ` of size `n−r`),
/// `pinv(A)·b = Π·[A₁₁⁻¹ (Πb)₁; 0]` (Golub & Van Loan §5.5.4, rank-deficient least
/// squares via a basic solution and the null space). Error ≈ ε·κ(A₁₁), the conditioning of
/// the kept part only.
pub(crate) fn certified_semidefinite_solve<T: Real, const D: usize>(
    w: &mut Square<T, D>,
    b: &[T; D],
    n: usize,
) -> Option<([T; D], usize)> {
    if n == 0 || n > D {
        return None;
    }
    // Loops run over all of `0..D` (a compile-time bound: unrolled, no bounds checks);
    // the entries beyond `n` are zero, exact null directions. `n` sets `pinv`'s tolerance.
    // Sign: F.2.1's first pass is negative semidefinite.
    let (mut any_pos, mut any_neg) = (false, false);
    for (i, row) in w.iter().enumerate() {
        any_pos |= row[i] > T::ZERO;
        any_neg |= row[i] < T::ZERO;
    }
    let sign = match (any_pos, any_neg) {
        (true, false) => T::ONE,
        (false, true) => -T::ONE,
        _ => return None,
    };
    let (mut maxdiag, mut trace) = (T::ZERO, T::ZERO);
    for (i, row) in w.iter_mut().enumerate() {
        if sign < T::ZERO {
            for v in row.iter_mut() {
                *v = -*v;
            }
        }
        maxdiag = maxdiag.max(row[i]);
        trace += row[i];
    }
    let nf = T::from_usize(n);
    let tol_lo = nf * maxdiag * T::EPSILON;
    let tol_hi = nf * trace * T::EPSILON;
    // A remaining pivot below a quarter of `tol` is rounding of a null direction (the
    // thesis matrices' null eigenvalues are < 0.06·tol, their smallest kept > 6·10⁹·tol).
    let stop = tol_lo / T::from_f64(4.0);

    // Pivoted Cholesky, in place (lower triangle), with the permutation in `perm`.
    let mut perm = [0usize; D];
    for (i, p) in perm.iter_mut().enumerate() {
        *p = i;
    }
    let mut r = D;
    for k in 0..D {
        let mut p = k;
        for i in k + 1..D {
            if w[i][i] > w[p][p] {
                p = i;
            }
        }
        if !(w[p][p] > stop) {
            r = k;
            break;
        }
        if p != k {
            w.swap(k, p);
            for row in w.iter_mut() {
                row.swap(k, p);
            }
            perm.swap(k, p);
        }
        dense_cholesky_column(w, k, D);
    }
    // The Schur complement's diagonal must be negligible as a whole (the loop stopped on
    // its largest entry; a non-PSD rounding would show as negative entries).
    let mut rest = T::ZERO;
    for (i, row) in w.iter().enumerate().skip(r) {
        rest += row[i].abs();
    }
    if !(rest < tol_lo) {
        return None;
    }
    let inv_trace = inverse_trace(w, r);
    if !(inv_trace.is_finite() && T::ONE >= T::from_f64(2.0) * tol_hi * inv_trace) {
        return None;
    }

    // Zᵀ (one row per null direction m − r): Z = [−L₁₁⁻ᵀL₂₁ᵀ; I].
    let nz = D - r;
    let mut zt: Square<T, D> = [[T::ZERO; D]; D];
    for (c, zrow) in zt.iter_mut().enumerate().take(nz) {
        let m = r + c;
        // L₁₁ᵀ y = −(row m of L₂₁)ᵀ, back substitution.
        for i in (0..r).rev() {
            let mut s = -w[m][i];
            for j in i + 1..r {
                s -= w[j][i] * zrow[j];
            }
            zrow[i] = s / w[i][i];
        }
        zrow[m] = T::ONE;
    }
    // ZᵀZ and its Cholesky factor (it contains I, so it is well conditioned).
    let mut g: Square<T, D> = [[T::ZERO; D]; D];
    for p in 0..nz {
        for q in 0..=p {
            let mut s = T::ZERO;
            for i in 0..D {
                s += zt[p][i] * zt[q][i];
            }
            g[p][q] = s;
            g[q][p] = s;
        }
    }
    for k in 0..nz {
        if !(g[k][k] > T::ZERO) {
            return None;
        }
        dense_cholesky_column(&mut g, k, nz);
    }
    // v ← Π v = v − Z (ZᵀZ)⁻¹ Zᵀ v.
    let project = |v: &mut [T; D]| {
        let mut t = [T::ZERO; D];
        for (tp, zrow) in t.iter_mut().zip(zt.iter()).take(nz) {
            let mut s = T::ZERO;
            for i in 0..D {
                s += zrow[i] * v[i];
            }
            *tp = s;
        }
        dense_cholesky_solve(&g, &mut t, nz);
        for (tp, zrow) in t.iter().zip(zt.iter()).take(nz) {
            for i in 0..D {
                v[i] -= zrow[i] * *tp;
            }
        }
    };

    let mut x = [T::ZERO; D];
    for (xi, &p) in x.iter_mut().zip(perm.iter()) {
        *xi = sign * b.get(p).copied().unwrap_or(T::ZERO);
    }
    if nz > 0 {
        project(&mut x);
    }
    // Basic solution [A₁₁⁻¹ (Πb)₁; 0].
    dense_cholesky_solve(w, &mut x, r);
    for v in x.iter_mut().skip(r) {
        *v = T::ZERO;
    }
    if nz > 0 {
        project(&mut x);
    }
    let mut out = [T::ZERO; D];
    for (xi, &p) in x.iter().zip(perm.iter()) {
        if !xi.is_finite() {
            return None;
        }
        if let Some(o) = out.get_mut(p) {
            *o = *xi;
        }
    }
    Some((out, r))
}

/// `trace((L Lᵀ)⁻¹) = ‖L⁻¹‖²_F` for the lower factor `L` in the leading `r × r` block,
/// column by column of `L⁻¹` (forward substitution): `1/trace` bounds the smallest
/// eigenvalue of `L Lᵀ` from below.
fn inverse_trace<T: Real, const D: usize>(l: &Square<T, D>, r: usize) -> T {
    let r = r.min(D);
    let mut inv_trace = T::ZERO;
    let mut col = [T::ZERO; D];
    for c in 0..r {
        for i in c..r {
            let mut s = if i == c { T::ONE } else { T::ZERO };
            for j in c..i {
                s -= l[i][j] * col[j];
            }
            col[i] = s / l[i][i];
            inv_trace += col[i] * col[i];
        }
    }
    inv_trace
}

/// The force method: `pinv(K)·f` for `K = B·diag(k)·Bᵀ` (`n × n`) whose `m ≤ n` columns
/// `B` are independent, as when a free block's elements are fewer than its DOFs and none
/// is redundant (the thesis Y and PDM: 3 elements on 4 DOFs, 6 on 8). Takes the Gram
/// matrix `G = BᵀB` in the leading `m × m` block of `g`, zeros elsewhere (overwritten by
/// its LDLᵀ factors), `Bᵀf` in `bt_f` and `1/k` in `inv_k` (all > 0; both zero beyond
/// `m`) and `trace K = Σ k·G_jj`; returns
/// `z = G⁻¹·diag(1/k)·G⁻¹·Bᵀf`, so that `pinv(K)·f = B·z`, or `None` when the rank is in
/// doubt or the result is not finite (the caller then takes the general path).
///
/// Why it is `pinv`: with `B⁺ = G⁻¹Bᵀ` (full column rank, `B⁺B = I`), `M = B⁺ᵀ diag(1/k)
/// B⁺` satisfies the four Penrose conditions for `K` (`KMK = K`, `MKM = M`, `KM = BB⁺`
/// and `MK` symmetric), so `M = pinv(K)`. Physically: `s = B⁺f` are the element forces of
/// the load's equilibrium part, `s/k` the elongations, and `B⁺ᵀ(s/k)` the least-norm
/// displacement that produces them. Cost: one `m × m` LDLᵀ and four triangular solves,
/// against the pivoted factorisation, null-space basis and two projections of
/// [`certified_semidefinite_solve`] (~7× fewer instructions on the PDM block).
///
/// Rank certificate, as there: `K`'s `n − m` null directions are structural (exact zeros
/// of `B D Bᵀ`; their computed eigenvalues are the assembly's rounding, which `pinv`'s
/// `tol = n·λmax·ε` exists to discard), and its smallest kept eigenvalue is
/// `λmin(D^½ G D^½) ≥ min k · λmin(G)`, required to be `≥ 2·tol` with `tol ≤
/// n·trace(K)·ε`, `λmin(G)` bounded below from `det G` and `trace G`.
pub(crate) fn determinate_min_norm_solve<T: Real, const D: usize>(
    g: &mut Square<T, D>,
    bt_f: &[T; D],
    inv_k: &[T; D],
    m: usize,
    n: usize,
    trace_k: T,
) -> Option<[T; D]> {
    if m == 0 || m > n || m > D {
        return None;
    }
    // Padded to D × D with an identity block (exact: it factors to itself, uncoupled), so
    // every loop runs over the compile-time `0..D` and unrolls. The padding's unit
    // eigenvalues enter the bound below, which stays a lower bound for G's own: the padded
    // matrix's smallest eigenvalue is min(λmin(G), 1).
    let mut trace_g = T::ZERO;
    for (i, row) in g.iter_mut().enumerate() {
        if i >= m {
            row[i] = T::ONE;
        }
        trace_g += row[i];
    }
    // LDLᵀ, lower triangle, no pivoting (G is positive definite, or the rank is in doubt):
    // no square roots, and the reciprocal pivots are stored on the diagonal, so that the
    // solves multiply instead of waiting on a division per row.
    let mut det = T::ONE;
    for k in 0..D {
        let d = g[k][k];
        if !(d > T::ZERO) {
            return None;
        }
        det *= d;
        let r = T::ONE / d;
        for j in k + 1..D {
            let ljk = g[j][k] * r;
            for i in j..D {
                g[i][j] -= g[i][k] * ljk;
            }
        }
        for i in k + 1..D {
            g[i][k] *= r;
        }
        g[k][k] = r;
    }
    let mut max_inv_k = T::ZERO;
    for v in inv_k.iter() {
        max_inv_k = max_inv_k.max(*v);
    }
    // Required: λmin(G) ≥ 2·tol·max(1/k). The bound λmin ≥ det G · ((D−1)/trace G)^(D−1)
    // (AM–GM on the other D−1 eigenvalues) costs O(D); when it is too loose (G far from
    // well conditioned, never on the thesis networks) the certified general path decides.
    let need = T::from_f64(2.0) * T::from_usize(n) * trace_k * T::EPSILON * max_inv_k;
    let ratio = T::from_usize(D - 1) / trace_g;
    let mut lower = det;
    for _ in 1..D {
        lower *= ratio;
    }
    if !(need.is_finite() && lower >= need) {
        return None;
    }
    // z = G⁻¹·diag(1/k)·G⁻¹·Bᵀf, G = L·diag(d)·Lᵀ.
    let solve = |z: &mut [T; D]| {
        for i in 0..D {
            let mut s = z[i];
            for j in 0..i {
                s -= g[i][j] * z[j];
            }
            z[i] = s;
        }
        for i in 0..D {
            z[i] *= g[i][i];
        }
        for i in (0..D).rev() {
            let mut s = z[i];
            for j in i + 1..D {
                s -= g[j][i] * z[j];
            }
            z[i] = s;
        }
    };
    let mut z = *bt_f;
    solve(&mut z);
    let mut check = T::ZERO;
    for (zi, w) in z.iter_mut().zip(inv_k.iter()) {
        *zi *= *w;
        check += *zi;
    }
    solve(&mut z);
    for zi in z.iter() {
        check += *zi;
    }
    check.is_finite().then_some(z)
}

/// A dense `D × D` work matrix for the fast path: direct indexing, no block arithmetic,
/// and loop bounds known at compile time.
pub(crate) type Square<T, const D: usize> = [[T; D]; D];

/// Step `k` of a right-looking scalar Cholesky on the leading `n × n` block (pivot known
/// positive): column `k` of `L`, and the update of the trailing block — both of its
/// triangles, so that a pivoted caller's symmetric swaps stay valid.
fn dense_cholesky_column<T: Real, const D: usize>(a: &mut Square<T, D>, k: usize, n: usize) {
    let n = n.min(D);
    if k >= n {
        return;
    }
    let l = a[k][k].sqrt();
    a[k][k] = l;
    for i in k + 1..n {
        a[i][k] /= l;
    }
    for j in k + 1..n {
        let ljk = a[j][k];
        for i in j..n {
            let v = a[i][j] - a[i][k] * ljk;
            a[i][j] = v;
            a[j][i] = v;
        }
    }
}

/// Solves `L Lᵀ v = b` in place for the lower factor `L` in the leading `n × n` block.
fn dense_cholesky_solve<T: Real, const D: usize>(l: &Square<T, D>, v: &mut [T; D], n: usize) {
    let n = n.min(D);
    for i in 0..n {
        let mut s = v[i];
        for j in 0..i {
            s -= l[i][j] * v[j];
        }
        v[i] = s / l[i][i];
    }
    for i in (0..n).rev() {
        let mut s = v[i];
        for j in i + 1..n {
            s -= l[j][i] * v[j];
        }
        v[i] = s / l[i][i];
    }
}

/// Cyclic Jacobi: on return the diagonal of `a` holds the eigenvalues and the columns
/// of `v` (which must enter as the identity) the eigenvectors.
fn jacobi<T: Real, const N: usize>(a: &mut DofMatrix<T, N>, v: &mut DofMatrix<T, N>, n: usize) {
    for sweep in 0..MAX_SWEEPS {
        let mut off = T::ZERO;
        for p in 0..n {
            for q in p + 1..n {
                off += a.get(p, q).abs();
            }
        }
        if off == T::ZERO {
            return;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = a.get(p, q);
                if apq == T::ZERO {
                    continue;
                }
                let app = a.get(p, p);
                let aqq = a.get(q, q);
                // After a few sweeps an off-diagonal entry below the rounding of both
                // diagonal entries is exactly negligible (Numerical Recipes §11.1).
                let g = T::from_f64(100.0) * apq.abs();
                if sweep > 3 && app.abs() + g == app.abs() && aqq.abs() + g == aqq.abs() {
                    a.set(p, q, T::ZERO);
                    a.set(q, p, T::ZERO);
                    continue;
                }
                // Golub & Van Loan Alg. 8.5.1 (sym.schur2).
                let tau = (aqq - app) / (T::from_f64(2.0) * apq);
                let t = if tau.abs() > T::ONE / T::EPSILON {
                    // τ² would overflow or lose everything: t ≈ 1/(2τ).
                    T::ONE / (T::from_f64(2.0) * tau)
                } else {
                    let sgn = if tau >= T::ZERO { T::ONE } else { -T::ONE };
                    sgn / (tau.abs() + (T::ONE + tau * tau).sqrt())
                };
                let c = T::ONE / (T::ONE + t * t).sqrt();
                let s = t * c;
                for k in 0..n {
                    let akp = a.get(k, p);
                    let akq = a.get(k, q);
                    a.set(k, p, c * akp - s * akq);
                    a.set(k, q, s * akp + c * akq);
                }
                for k in 0..n {
                    let apk = a.get(p, k);
                    let aqk = a.get(q, k);
                    a.set(p, k, c * apk - s * aqk);
                    a.set(q, k, s * apk + c * aqk);
                }
                a.set(p, q, T::ZERO);
                a.set(q, p, T::ZERO);
                for k in 0..n {
                    let vkp = v.get(k, p);
                    let vkq = v.get(k, q);
                    v.set(k, p, c * vkp - s * vkq);
                    v.set(k, q, s * vkp + c * vkq);
                }
            }
        }
    }
}
