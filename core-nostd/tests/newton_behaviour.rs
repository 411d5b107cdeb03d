//! How the Newton solver gets to an answer, not only the answer: quadratic convergence
//! near the solution, an energy that falls at every iteration (the line search's
//! sufficient decrease), the exact first step from a stress-free start (the taut-side
//! tangent at the kink), the regularisation of a zero-stiffness mode, and the iteration
//! counts on reference problems. Stopping the solve after `k ≥ 1` iterations
//! (`Settings::max_iterations = k`) exposes its iterates through the public API; the start
//! (`k = 0`, which the solver does not take as a bound) is computed here by hand.

use tendon_core::{solve, ElementKind, Network, Settings, Solution};

/// A node hanging from two tendons to two anchors, drawn off its equilibrium and pulled
/// sideways and down: a large-displacement problem with geometric stiffness.
fn hanging() -> Network<f64, 4, 4> {
    let mut net = Network::new();
    let m = net.add_node(0.5, -3.0, false).unwrap();
    let a = net.add_node(-3.0, 0.0, true).unwrap();
    let b = net.add_node(3.0, 0.0, true).unwrap();
    for tip in [a, b] {
        net.add_element_with_slack_length(m, tip, 300.0, ElementKind::Tendon, Some(3.5))
            .unwrap();
    }
    net.set_load(m, 20.0, -100.0).unwrap();
    net
}

/// [`hanging`] as drawn: its residual (the largest out-of-balance component) and its
/// energy relative to itself (the tendons' strain energy ½k·(l − L₀)²; no load work yet).
fn hanging_start() -> (f64, f64) {
    let (m, k, l0) = ([0.5f64, -3.0], 300.0, 3.5);
    let (mut f, mut energy) = ([20.0f64, -100.0], 0.0);
    for tip in [[-3.0f64, 0.0], [3.0, 0.0]] {
        let d = [tip[0] - m[0], tip[1] - m[1]];
        let l = d[0].hypot(d[1]);
        let t = k * (l - l0);
        f = [f[0] + t * d[0] / l, f[1] + t * d[1] / l];
        energy += 0.5 * k * (l - l0) * (l - l0);
    }
    (f[0].abs().max(f[1].abs()), energy)
}

/// The solve stopped after `k` iterations.
fn after(net: &Network<f64, 4, 4>, k: usize) -> Solution<f64, 4, 4> {
    let settings = Settings {
        max_iterations: k,
        ..Settings::default()
    };
    solve(net, None, &settings).unwrap()
}

#[test]
fn convergence_is_quadratic_near_the_solution() {
    let net = hanging();
    let full = after(&net, 100);
    assert!(full.converged);
    let n = full.iterations;
    // Residuals relative to the load, iterate by iterate.
    let r: Vec<f64> = core::iter::once(hanging_start().0 / 100.0)
        .chain((1..=n).map(|k| after(&net, k).residual / 100.0))
        .collect();
    // The last two steps above the rounding floor: each squares the relative residual
    // (exponent ≥ 1.8; a tangent without its geometric part gives about 1).
    let tail: Vec<&f64> = r.iter().filter(|x| **x > 1e-13).collect();
    assert!(tail.len() >= 3, "{r:?}");
    eprintln!("relative residuals by iteration: {r:?}");
    for w in tail.windows(2).rev().take(2) {
        let order = w[1].ln() / w[0].ln();
        assert!(*w[0] < 0.1 && order >= 1.8, "not quadratic: {r:?}");
    }
}

#[test]
fn the_energy_falls_at_every_iteration() {
    let net = hanging();
    let n = after(&net, 100).iterations;
    let e: Vec<f64> = core::iter::once(hanging_start().1)
        .chain((1..=n).map(|k| after(&net, k).energy))
        .collect();
    for (k, w) in e.windows(2).enumerate() {
        assert!(
            w[1] < w[0] || (w[1] - w[0]).abs() < 1e-12 * w[0].abs().max(1.0),
            "iteration {}: {e:?}",
            k + 1
        );
    }
    assert!(e[n] < e[0]);
}

#[test]
fn a_stress_free_start_takes_one_exact_step_and_a_free_mode_stays_put() {
    // A cable hanging straight down, stress-free as drawn, loaded along itself: the first
    // iteration, with the taut-side stiffness at the kink, is the exact answer but for the
    // shift μ = 1e-10·max diag K (a relative error of that size, which the second iteration
    // removes); its lateral mode has no stiffness (the shift regularises it) and no load,
    // so the node does not move sideways at all.
    let mut net = Network::<f64, 4, 4>::new();
    let m = net.add_node(0.0, -5.0, false).unwrap();
    let top = net.add_node(0.0, 0.0, true).unwrap();
    net.add_element(m, top, 200.0, ElementKind::Tendon).unwrap();
    net.set_load(m, 0.0, -10.0).unwrap();
    let one = solve(
        &net,
        None,
        &Settings {
            max_iterations: 1,
            ..Settings::default()
        },
    )
    .unwrap();
    assert!(one.residual / 10.0 < 1e-9, "{}", one.residual);
    let s = solve(&net, None, &Settings::default()).unwrap();
    assert!(s.converged);
    assert_eq!(s.iterations, 2);
    let [x, y] = s.positions.node(m);
    assert_eq!(x, 0.0);
    assert!((y - (-5.0 - 10.0 / 200.0)).abs() < 1e-12, "{y}");
}

#[test]
fn iteration_counts_on_the_reference_problems() {
    // Pinned: a change in how many iterations these take is a change in the solver's
    // behaviour, to be made on purpose (and this count updated with the reason).
    let net = hanging();
    assert_eq!(after(&net, 100).iterations, PINNED_HANGING);
}

const PINNED_HANGING: usize = 4;
