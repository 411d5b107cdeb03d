//! The minimum-norm solve against the defining (Penrose) properties of pinv.
#![allow(clippy::needless_range_loop)]

use tendon_core::dofs::{DofMatrix, DofVector};
use tendon_core::linalg::min_norm_solve;
use tendon_core::Error;

mod common;
use common::Rng;

/// A = B Bᵀ with B n×r random: rank r, semidefinite. The defining properties of the
/// pseudo-inverse solution (Penrose): x lies in range(A) (⊥ null space), and
/// A x equals the projection of b onto range(A).
#[test]
fn penrose_conditions_on_random_rank_deficient_matrices() {
    let mut rng = Rng(0x9e3779b97f4a7c15);
    for trial in 0..200 {
        let n = 1 + trial % 8;
        let r = trial % (n + 1);
        let mut bm = [[0.0f64; 8]; 8];
        for i in 0..n {
            for j in 0..r {
                // Integer entries: B Bᵀ is then exact in floating point, so the
                // matrix really has rank r (as the thesis matrices, whose null
                // modes are exact: vertical elements have c = 0 exactly).
                bm[i][j] = (rng.next() * 100.0).round();
            }
        }
        let mut a: DofMatrix<f64, 4> = DofMatrix::filled(0.0);
        for i in 0..n {
            for j in 0..n {
                let s: f64 = (0..r).map(|k| bm[i][k] * bm[j][k]).sum();
                a.set(i, j, if trial % 3 == 0 { -s } else { s });
            }
        }
        let a0 = a;
        let mut b: DofVector<f64, 4> = DofVector::filled(0.0);
        for i in 0..n {
            b.set(i, rng.next() * 10.0);
        }
        let sol = min_norm_solve(&mut a, &b, n).unwrap();
        assert_eq!(sol.rank, r, "trial {trial}");
        // Residual b − A x must be orthogonal to range(A) = range(B): Bᵀ(b − Ax) = 0.
        let mut res = [0.0f64; 8];
        for i in 0..n {
            res[i] = b.get(i) - (0..n).map(|j| a0.get(i, j) * sol.x.get(j)).sum::<f64>();
        }
        let scale = 1.0 + (0..n).map(|i| b.get(i).abs()).sum::<f64>();
        for k in 0..r {
            let p: f64 = (0..n).map(|i| bm[i][k] * res[i]).sum();
            assert!(p.abs() < 1e-8 * scale * 100.0, "trial {trial}: {p}");
        }
        // x must lie in range(B): its component orthogonal to range(B) vanishes.
        // Check via A⁺A x = x ⇔ x ⊥ null(A): for any z in null(Bᵀ), zᵀx = 0.
        // Build null vectors by Gram–Schmidt against B's columns.
        for _ in 0..3 {
            let mut z = [0.0f64; 8];
            for i in 0..n {
                z[i] = rng.next();
            }
            // Project out range(B) with a small least-squares via repeated GS on columns.
            let mut q: [[f64; 8]; 8] = [[0.0; 8]; 8];
            let mut m = 0;
            for k in 0..r {
                let mut c = [0.0f64; 8];
                for i in 0..n {
                    c[i] = bm[i][k];
                }
                for qq in q.iter().take(m) {
                    let d: f64 = (0..n).map(|i| qq[i] * c[i]).sum();
                    for i in 0..n {
                        c[i] -= d * qq[i];
                    }
                }
                let nn: f64 = (0..n).map(|i| c[i] * c[i]).sum::<f64>().sqrt();
                if nn > 1e-9 {
                    for i in 0..n {
                        q[m][i] = c[i] / nn;
                    }
                    m += 1;
                }
            }
            for qq in q.iter().take(m) {
                let d: f64 = (0..n).map(|i| qq[i] * z[i]).sum();
                for i in 0..n {
                    z[i] -= d * qq[i];
                }
            }
            let zx: f64 = (0..n).map(|i| z[i] * sol.x.get(i)).sum();
            let xn: f64 = 1.0 + (0..n).map(|i| sol.x.get(i).abs()).sum::<f64>();
            assert!(zx.abs() < 1e-9 * xn, "trial {trial}: {zx}");
        }
    }
}

#[test]
fn zero_matrix_gives_zero_and_nan_is_an_error() {
    let mut a: DofMatrix<f64, 2> = DofMatrix::filled(0.0);
    let mut b: DofVector<f64, 2> = DofVector::filled(1.0);
    let s = min_norm_solve(&mut a, &b, 4).unwrap();
    assert_eq!(s.rank, 0);
    assert!((0..4).all(|i| s.x.get(i) == 0.0));
    b.set(2, f64::NAN);
    assert!(matches!(
        min_norm_solve(&mut a, &b, 4),
        Err(Error::NotFinite {
            field: "load",
            index: Some(2),
            ..
        })
    ));
}
