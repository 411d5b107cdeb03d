//! Property tests (proptest) of the nonlinear solver on random networks: 2–4 free nodes
//! tied by tendons (some initially slack) to 3–5 anchors on a circle and to each other,
//! with random loads. Whenever the solver reports convergence:
//! - every free node balances (recomputed from the reported forces and positions);
//! - loads and support reactions sum to zero (Newton's third law over the whole network);
//! - a slack element carries exactly zero force;
//! - the result does not depend on where the model sits (rigid motion);
//! - f32 agrees with f64 within the documented tolerance;
//! - warm and cold starts reach the same equilibrium (tendon networks: convex energy).

use proptest::prelude::*;
use tendon_core::equilibrium::{solve, Settings, Solution};
use tendon_core::network::{ElementKind, Network};

const N: usize = 12;
const E: usize = 24;

#[derive(Clone, Debug)]
struct Spec {
    anchors: Vec<[f64; 2]>,
    free: Vec<[f64; 2]>,
    /// (from, to, stiffness, slack factor × drawn length)
    elements: Vec<(usize, usize, f64, f64)>,
    loads: Vec<[f64; 2]>,
}

fn spec() -> impl Strategy<Value = Spec> {
    (3usize..=5, 2usize..=4).prop_flat_map(|(na, nf)| {
        let anchors = Just(
            (0..na)
                .map(|i| {
                    let t = std::f64::consts::TAU * i as f64 / na as f64;
                    [10.0 * t.cos(), 10.0 * t.sin()]
                })
                .collect::<Vec<_>>(),
        );
        let free = prop::collection::vec(prop::array::uniform2(-4.0f64..4.0), nf);
        // Each free node tied to two different anchors, plus one link to the next free node.
        let ties = prop::collection::vec(
            (
                0..na,
                1..na,
                10.0f64..1000.0,
                0.7f64..1.15,
                10.0f64..1000.0,
                0.7f64..1.15,
            ),
            nf,
        );
        let links = prop::collection::vec((10.0f64..1000.0, 0.8f64..1.2), nf);
        let loads = prop::collection::vec(prop::array::uniform2(-50.0f64..50.0), nf);
        (anchors, free, ties, links, loads).prop_map(move |(anchors, free, ties, links, loads)| {
            let mut elements = Vec::new();
            for (k, (a, off, k1, s1, k2, s2)) in ties.iter().enumerate() {
                let b = (a + off) % na;
                elements.push((na + k, *a, *k1, *s1));
                elements.push((na + k, b, *k2, *s2));
            }
            for (k, (kl, sl)) in links.iter().enumerate() {
                if nf > 1 && k + 1 < nf {
                    elements.push((na + k, na + k + 1, *kl, *sl));
                }
            }
            Spec {
                anchors,
                free,
                elements,
                loads,
            }
        })
    })
}

/// The network, moved rigidly by rotation `angle` and translation `shift`.
fn build<T: tendon_core::Real>(s: &Spec, angle: f64, shift: [f64; 2]) -> Option<Network<T, N, E>> {
    let (c, si) = (angle.cos(), angle.sin());
    let place = |p: [f64; 2]| {
        [
            c * p[0] - si * p[1] + shift[0],
            si * p[0] + c * p[1] + shift[1],
        ]
    };
    let mut net = Network::<T, N, E>::new();
    let all: Vec<([f64; 2], bool)> = s
        .anchors
        .iter()
        .map(|p| (*p, true))
        .chain(s.free.iter().map(|p| (*p, false)))
        .collect();
    for (p, fixed) in &all {
        let q = place(*p);
        net.add_node(T::from_f64(q[0]), T::from_f64(q[1]), *fixed)
            .ok()?;
    }
    for (a, b, k, f) in &s.elements {
        let (pa, pb) = (all[*a].0, all[*b].0);
        let d = ((pb[0] - pa[0]).powi(2) + (pb[1] - pa[1]).powi(2)).sqrt();
        if d < 1e-3 {
            return None;
        }
        net.add_element_with_slack_length(
            *a,
            *b,
            T::from_f64(*k),
            ElementKind::Tendon,
            Some(T::from_f64(d * f)),
        )
        .ok()?;
    }
    for (i, l) in s.loads.iter().enumerate() {
        let r = [c * l[0] - si * l[1], si * l[0] + c * l[1]];
        net.set_load(s.anchors.len() + i, T::from_f64(r[0]), T::from_f64(r[1]))
            .ok()?;
    }
    Some(net)
}

fn scale(s: &Solution<f64, N, E>, spec: &Spec) -> f64 {
    let f = s.force.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    spec.loads
        .iter()
        .fold(f, |m, l| m.max(l[0].abs()).max(l[1].abs()))
        .max(1.0)
}

proptest! {
    // A fixed seed: the same 200 cases every run, so CI is reproducible (a failure found
    // with another seed becomes a regression test, not a flaky run).
    #![proptest_config(ProptestConfig { cases: 200, rng_seed: proptest::test_runner::RngSeed::Fixed(0x7e6d_0a11), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn converged_means_balanced_and_slack_means_zero(s in spec()) {
        let Some(net) = build::<f64>(&s, 0.0, [0.0, 0.0]) else { return Ok(()) };
        let sol = solve(&net, None, &Settings::default()).unwrap();
        prop_assume!(sol.converged);
        let sc = scale(&sol, &s);
        // Balance of every free node from the reported forces and positions.
        let mut net_force = vec![[0.0f64; 2]; net.nodes().len()];
        for (i, e) in net.elements().iter().enumerate() {
            let (a, b) = (sol.positions.node(e.from), sol.positions.node(e.to));
            let l = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
            let t = sol.force[i];
            let u = [(b[0] - a[0]) / l, (b[1] - a[1]) / l];
            net_force[e.from][0] += t * u[0];
            net_force[e.from][1] += t * u[1];
            net_force[e.to][0] -= t * u[0];
            net_force[e.to][1] -= t * u[1];
            if sol.slack[i] {
                prop_assert_eq!(t, 0.0, "slack element {} carries {}", i, t);
            }
            // Tension only: a tendon never pushes.
            prop_assert!(t >= 0.0);
        }
        let mut total = [0.0f64; 2];
        for (n, node) in net.nodes().iter().enumerate() {
            let load = net.loads()[n];
            let r = sol.reaction.node(n);
            for c in 0..2 {
                let residual = net_force[n][c] + load[c] + r[c];
                prop_assert!(residual.abs() <= 1e-9 * sc, "node {} ({}) out of balance by {}", n, if node.fixed { "held" } else { "free" }, residual);
                total[c] += load[c] + r[c];
            }
        }
        prop_assert!(total[0].abs() <= 1e-9 * sc && total[1].abs() <= 1e-9 * sc, "loads + reactions = {:?}", total);
    }

    #[test]
    fn rigid_motion_changes_nothing(s in spec(), angle in 0.0f64..std::f64::consts::TAU, dx in -100.0f64..100.0, dy in -100.0f64..100.0) {
        let (Some(a), Some(b)) = (build::<f64>(&s, 0.0, [0.0, 0.0]), build::<f64>(&s, angle, [dx, dy])) else { return Ok(()) };
        let (sa, sb) = (solve(&a, None, &Settings::default()).unwrap(), solve(&b, None, &Settings::default()).unwrap());
        prop_assume!(sa.converged && sb.converged);
        let sc = scale(&sa, &s);
        for i in 0..a.elements().len() {
            prop_assert!((sa.force[i] - sb.force[i]).abs() <= 1e-7 * sc, "element {}: {} vs {}", i, sa.force[i], sb.force[i]);
            prop_assert_eq!(sa.slack[i], sb.slack[i]);
        }
    }

    #[test]
    fn f32_agrees_with_f64(s in spec()) {
        let (Some(a), Some(b)) = (build::<f64>(&s, 0.0, [0.0, 0.0]), build::<f32>(&s, 0.0, [0.0, 0.0])) else { return Ok(()) };
        let (sa, sb) = (solve(&a, None, &Settings::default()).unwrap(), solve(&b, None, &Settings::default()).unwrap());
        prop_assume!(sa.converged && sb.converged);
        let sc = scale(&sa, &s);
        for i in 0..a.elements().len() {
            // README, "Precision": f32 tendon networks to 1e-3 of the largest force (the
            // f32 residual tolerance 1e-5 amplified by stiffness ratios up to 100).
            prop_assert!((sa.force[i] - sb.force[i] as f64).abs() <= 1e-3 * sc, "element {}: f64 {} f32 {}", i, sa.force[i], sb.force[i]);
        }
    }

    #[test]
    fn warm_and_cold_starts_agree(s in spec(), jitter in prop::collection::vec(prop::array::uniform2(-1.0f64..1.0), 4)) {
        let Some(net) = build::<f64>(&s, 0.0, [0.0, 0.0]) else { return Ok(()) };
        let cold = solve(&net, None, &Settings::default()).unwrap();
        prop_assume!(cold.converged);
        let mut warm_start = cold.positions;
        for (k, j) in jitter.iter().enumerate().take(s.free.len()) {
            let i = s.anchors.len() + k;
            let p = warm_start.node(i);
            warm_start.set_node(i, [p[0] + j[0], p[1] + j[1]]);
        }
        let warm = solve(&net, Some(&warm_start), &Settings::default()).unwrap();
        prop_assert!(warm.converged);
        let sc = scale(&cold, &s);
        for i in 0..net.elements().len() {
            prop_assert!((cold.force[i] - warm.force[i]).abs() <= 1e-7 * sc, "element {}: cold {} warm {}", i, cold.force[i], warm.force[i]);
        }
    }
}
