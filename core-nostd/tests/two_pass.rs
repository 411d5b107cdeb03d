//! The appendix's first pass, `X = pinv(K_free)·F_free`, on random networks, against the
//! defining (Penrose) properties of pinv — independent of which path (force method,
//! certified Cholesky, Jacobi) the solver takes. `K_free = B·diag(k)·Bᵀ` with `B` built
//! here from the node positions, one column per element; `range(K) = range(B)`.
//!
//! Half the networks have no more elements than free DOFs (statically determinate, the
//! force method's case, as the thesis Y and PDM); the others have more, or a doubled
//! element (redundant columns), which the force method must hand to the general path.

use tendon_core::network::{ElementKind, Network};
use tendon_core::thesis::{two_pass, FirstPassSign};

mod common;
use common::Rng;

const DOF: usize = 16;

/// Orthonormal basis (Gram–Schmidt, twice) of the span of `cols` (vectors of length `n`).
fn basis(cols: &[[f64; DOF]], n: usize) -> Vec<[f64; DOF]> {
    let mut q: Vec<[f64; DOF]> = Vec::new();
    for c in cols {
        let mut v = *c;
        let norm0: f64 = (0..n).map(|i| v[i] * v[i]).sum::<f64>().sqrt();
        for _ in 0..2 {
            for qq in &q {
                let d: f64 = (0..n).map(|i| qq[i] * v[i]).sum();
                for i in 0..n {
                    v[i] -= d * qq[i];
                }
            }
        }
        let nn: f64 = (0..n).map(|i| v[i] * v[i]).sum::<f64>().sqrt();
        if nn > 1e-7 * norm0 {
            for x in v.iter_mut() {
                *x /= nn;
            }
            q.push(v);
        }
    }
    q
}

#[test]
fn first_pass_is_pinv_on_random_networks() {
    let mut rng = Rng(0x2545f4914f6cdd1d);
    let (mut determinate, mut others) = (0, 0);
    for trial in 0..800 {
        let free = 1 + trial % 5;
        let held = 1 + trial % 2;
        let nodes = free + held;
        let mut net: Network<f64, 8, 16> = Network::new();
        let mut pos = Vec::new();
        for i in 0..nodes {
            let (mut x, y) = (rng.next() * 3.0, rng.next() * 3.0);
            // Some exactly vertical elements (c = 0 exactly, as in the thesis networks).
            if i > 0 && trial % 4 == 0 {
                x = pos.last().map_or(x, |p: &[f64; 2]| p[0]);
            }
            net.add_node(x, y, i >= free).unwrap();
            pos.push([x, y]);
        }
        // Element count: up to the free DOFs in even trials, beyond them in odd ones.
        let n = 2 * free;
        let count = if trial % 2 == 0 {
            1 + rng.below(n)
        } else {
            n + 1 + rng.below(3)
        };
        let mut elements = Vec::new();
        while elements.len() < count {
            let a = rng.below(nodes);
            let b = rng.below(nodes);
            if a == b || (a >= free && b >= free) {
                continue;
            }
            let k = 100.0 + 4900.0 * (rng.next() + 1.0) / 2.0;
            elements.push((a, b, k));
            // Sometimes the same element twice: two equal columns of B.
            if trial % 8 == 2 && elements.len() < count {
                elements.push((a, b, k * 0.5));
            }
        }
        for &(a, b, k) in &elements {
            net.add_element(a, b, k, ElementKind::Tendon).unwrap();
        }
        let mut f = [0.0f64; DOF];
        for i in 0..free {
            f[2 * i] = rng.next() * 100.0;
            f[2 * i + 1] = rng.next() * 100.0;
            net.set_load(i, f[2 * i], f[2 * i + 1]).unwrap();
        }

        // B, one column per element: +m at the first node's DOFs, −m at the second's.
        let cols: Vec<[f64; DOF]> = elements
            .iter()
            .map(|&(a, b, _)| {
                let (dx, dy) = (pos[b][0] - pos[a][0], pos[b][1] - pos[a][1]);
                let l = (dx * dx + dy * dy).sqrt();
                let mut c = [0.0; DOF];
                if a < free {
                    c[2 * a] = dx / l;
                    c[2 * a + 1] = dy / l;
                }
                if b < free {
                    c[2 * b] = -dx / l;
                    c[2 * b + 1] = -dy / l;
                }
                c
            })
            .collect();
        let range = basis(&cols, n);
        if range.len() == elements.len() && elements.len() <= n {
            determinate += 1;
        } else {
            others += 1;
        }

        let r = two_pass(&net, FirstPassSign::Usual).unwrap();
        let mut x = [0.0f64; DOF];
        for i in 0..free {
            let u = r.displacement.node(i);
            x[2 * i] = u[0];
            x[2 * i + 1] = u[1];
        }
        assert_eq!(r.rank, range.len(), "trial {trial}: rank");
        // K·x, K = Σ k·c·cᵀ.
        let mut kx = [0.0f64; DOF];
        for (c, &(_, _, k)) in cols.iter().zip(&elements) {
            let cx: f64 = (0..n).map(|i| c[i] * x[i]).sum();
            for i in 0..n {
                kx[i] += k * c[i] * cx;
            }
        }
        let fscale: f64 = (0..n).map(|i| f[i].abs()).sum::<f64>() + 1e-300;
        let xscale: f64 = (0..n).map(|i| x[i].abs()).sum::<f64>() + 1e-300;
        // Penrose 1: the residual f − Kx is orthogonal to range(K) = range(B).
        for q in &range {
            let p: f64 = (0..n).map(|i| q[i] * (f[i] - kx[i])).sum();
            assert!(
                p.abs() < 1e-9 * fscale,
                "trial {trial}: residual in range(K): {p:e}"
            );
        }
        // Penrose 2 (least norm): x lies in range(B), i.e. x equals its projection.
        let mut proj = [0.0f64; DOF];
        for q in &range {
            let d: f64 = (0..n).map(|i| q[i] * x[i]).sum();
            for i in 0..n {
                proj[i] += d * q[i];
            }
        }
        for i in 0..n {
            assert!(
                (proj[i] - x[i]).abs() < 1e-9 * xscale,
                "trial {trial}: x has a null component at {i}"
            );
        }
        // F.2.1's negated first pass is pinv(−K) = −pinv(K).
        let neg = two_pass(&net, FirstPassSign::Negated).unwrap();
        for i in 0..free {
            let (a, b) = (neg.displacement.node(i), r.displacement.node(i));
            assert!(
                (a[0] + b[0]).abs() + (a[1] + b[1]).abs() < 1e-9 * xscale,
                "trial {trial}: sign"
            );
        }
    }
    // Both kinds really occurred.
    assert!(
        determinate > 100 && others > 100,
        "{determinate} determinate, {others} others"
    );
}
