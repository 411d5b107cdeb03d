//! Shared by the fuzz targets that solve: "converged" checked from outside the solver.

use tendon_core::equilibrium::{Settings, Solution, FLOOR_CAP_F64, MUSCLE_FLOOR};
use tendon_core::network::{Law, Network};

/// "Converged" re-derived from outside the solver: at every free node the loads and the
/// reported element forces along the reported positions balance within the solver's
/// promise (the tolerance, or at most `FLOOR_CAP_F64` of the largest force where rounding
/// limits it or of the strongest muscle's F_max where the network is unloaded, or the
/// muscles' resolution, `MUSCLE_FLOOR`·ε of that F_max, where that is larger),
/// and every strut triangle keeps its drawn orientation.
pub fn assert_balanced<const N: usize, const E: usize>(
    net: &Network<f64, N, E>,
    s: &Solution<f64, N, E>,
    settings: &Settings<f64>,
) {
    let mut f: Vec<[f64; 2]> = net.loads().to_vec();
    let mut largest = f
        .iter()
        .fold(0.0f64, |m, l| m.max(l[0].abs()).max(l[1].abs()));
    for (k, e) in net.elements().iter().enumerate() {
        let (a, b) = (s.positions.node(e.from), s.positions.node(e.to));
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l = dx.hypot(dy);
        largest = largest.max(s.force[k].abs());
        if l > 0.0 {
            let t = s.force[k];
            f[e.from] = [f[e.from][0] + t * dx / l, f[e.from][1] + t * dy / l];
            f[e.to] = [f[e.to][0] - t * dx / l, f[e.to][1] - t * dy / l];
        }
    }
    let strongest = net.elements().iter().fold(0.0f64, |m, e| match &e.law {
        Law::Thelen2003Muscle { muscle, .. } => m.max(muscle.max_isometric_force),
        _ => m,
    });
    let promise = (FLOOR_CAP_F64.max(settings.relative_tolerance) * largest)
        .max(FLOOR_CAP_F64 * strongest)
        .max(MUSCLE_FLOOR * f64::EPSILON * strongest);
    for (i, node) in net.nodes().iter().enumerate() {
        if !node.fixed {
            let r = f[i][0].abs().max(f[i][1].abs());
            // The reported residual and this one sum the same terms in another order.
            assert!(
                r <= 1.01 * promise + 1e-9 * largest,
                "node {i}: out of balance by {r} with F = {largest}, reported converged"
            );
        }
    }
    for t in net.triangles() {
        assert!(
            {
                let (p, q, r) = t.nodes();
                t.kept(
                    s.positions.node(p),
                    s.positions.node(q),
                    s.positions.node(r),
                )
            },
            "converged with an inverted strut triangle {t:?}"
        );
    }
}
