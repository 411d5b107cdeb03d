//! The block LDLᵀ (Cholesky) factorisation of the Newton step against a closed form: for `A = B Bᵀ + I` built
//! from a known `B`, `A·x` is computed directly for a known `x`, and the factorisation must
//! return `x` from it (residual and error checked), for every network size up to the
//! capacity and with a shift; an indefinite matrix must be refused.
#![allow(clippy::needless_range_loop)]
use tendon_core::dofs::{DofMatrix, DofVector};
use tendon_core::linalg::{ldlt_blocks, ldlt_blocks_solve};

fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64) / ((1u64 << 53) as f64) - 0.5
}

#[test]
fn solves_symmetric_positive_definite_systems() {
    let mut seed = 7;
    for nodes in 1..=6usize {
        let n = 2 * nodes;
        let b: Vec<Vec<f64>> = (0..n)
            .map(|_| (0..n).map(|_| lcg(&mut seed)).collect())
            .collect();
        let x: Vec<f64> = (0..n).map(|_| lcg(&mut seed)).collect();
        let mu = 0.25;
        let mut a: DofMatrix<f64, 6> = DofMatrix::filled(f64::NAN); // outside the block: never read
        for i in 0..n {
            for j in 0..n {
                let v: f64 =
                    (0..n).map(|k| b[i][k] * b[j][k]).sum::<f64>() + if i == j { 1.0 } else { 0.0 };
                a.set(i, j, v);
            }
        }
        // rhs = (A + μI)·x
        let mut v: DofVector<f64, 6> = DofVector::filled(0.0);
        for i in 0..n {
            v.set(
                i,
                (0..n).map(|j| a.get(i, j) * x[j]).sum::<f64>() + mu * x[i],
            );
        }
        assert!(ldlt_blocks(&mut a, nodes, mu, 1e-12), "{nodes} nodes");
        ldlt_blocks_solve(&a, &mut v, nodes);
        for i in 0..n {
            assert!(
                (v.get(i) - x[i]).abs() < 1e-12,
                "{nodes} nodes, dof {i}: {} vs {}",
                v.get(i),
                x[i]
            );
        }
    }
}

#[test]
fn refuses_indefinite_matrices() {
    let mut a: DofMatrix<f64, 2> = DofMatrix::filled(0.0);
    // [[2, 0, 0, 0], [0, 1, 3, 0], [0, 3, 1, 0], [0, 0, 0, 1]] has eigenvalues 4 and −2.
    for (i, j, v) in [
        (0, 0, 2.0),
        (1, 1, 1.0),
        (2, 2, 1.0),
        (3, 3, 1.0),
        (1, 2, 3.0),
        (2, 1, 3.0),
    ] {
        a.set(i, j, v);
    }
    assert!(!ldlt_blocks(&mut a, 2, 0.0, 1e-12));
}

/// Sparse tangents, as networks make them: the stiffness `Σₑ Sₑ` of springs between nodes
/// (`Sₑ = s sᵀ + I/4`, symmetric positive definite, added at both ends and subtracted
/// between them) plus `I` (the held nodes), for a chain, a star, and a graph whose
/// elimination fills in zero blocks (node 0 joined to 3 and 5: eliminating it couples 3
/// and 5). Its solve must return `x` from `(A + μI)·x` computed directly, as above.
#[test]
fn solves_sparse_network_tangents_with_fill_in() {
    let mut seed = 11;
    let graphs: [&[(usize, usize)]; 3] = [
        &[(0, 1), (1, 2), (2, 3), (3, 4), (4, 5)],
        &[(0, 5), (1, 5), (2, 5), (3, 5), (4, 5)],
        &[(0, 3), (0, 5), (1, 2), (2, 4), (4, 5)],
    ];
    for edges in graphs {
        let (nodes, n, mu) = (6usize, 12usize, 0.25);
        let mut dense = vec![vec![0.0f64; n]; n];
        for i in 0..n {
            dense[i][i] = 1.0;
        }
        for &(p, q) in edges {
            let s = [lcg(&mut seed), lcg(&mut seed)];
            for r in 0..2 {
                for c in 0..2 {
                    let v = s[r] * s[c] + if r == c { 0.25 } else { 0.0 };
                    dense[2 * p + r][2 * p + c] += v;
                    dense[2 * q + r][2 * q + c] += v;
                    dense[2 * p + r][2 * q + c] -= v;
                    dense[2 * q + r][2 * p + c] -= v;
                }
            }
        }
        let mut a: DofMatrix<f64, 6> = DofMatrix::filled(0.0);
        let mut zero_blocks = 0;
        for i in 0..n {
            for j in 0..n {
                a.set(i, j, dense[i][j]);
            }
        }
        for p in 0..nodes {
            for q in 0..p {
                zero_blocks +=
                    usize::from((0..4).all(|k| dense[2 * p + k / 2][2 * q + k % 2] == 0.0));
            }
        }
        assert!(zero_blocks >= 10, "{edges:?}: {zero_blocks} zero blocks");
        let x: Vec<f64> = (0..n).map(|_| lcg(&mut seed)).collect();
        let mut v: DofVector<f64, 6> = DofVector::filled(0.0);
        for i in 0..n {
            v.set(
                i,
                (0..n).map(|j| dense[i][j] * x[j]).sum::<f64>() + mu * x[i],
            );
        }
        assert!(ldlt_blocks(&mut a, nodes, mu, 1e-12), "{edges:?}");
        ldlt_blocks_solve(&a, &mut v, nodes);
        for i in 0..n {
            assert!(
                (v.get(i) - x[i]).abs() < 1e-12,
                "{edges:?}, dof {i}: {} vs {}",
                v.get(i),
                x[i]
            );
        }
    }
}
