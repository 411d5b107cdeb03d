//! The continuation predictor: its extrapolation against closed-form polynomial paths, its
//! fallback where the held nodes say the path reversed or jumped, and the simulator's
//! equilibria with it against cold solves of the same postures (which start from the drawn
//! configuration, so share no start with the predictor).

mod common;
use common::pdm;
use tendon_core::continuation::Path;
use tendon_core::dofs::DofVector;
use tendon_core::equilibrium::{solve, Settings};
use tendon_core::network::Network;
use tendon_core::simulator::{Simulator, SimulatorSettings};

/// A free node between two held ones (positions are all the predictor reads).
fn three_nodes() -> Network<f64, 4, 4> {
    let mut net = Network::new();
    net.add_node(0.0, 0.0, true).unwrap();
    net.add_node(1.0, 0.0, false).unwrap();
    net.add_node(2.0, 0.0, true).unwrap();
    net
}

/// Every node on the quadratic `x(s) = a + b·s + c·s²` (per node and coordinate).
fn on_quadratic(s: f64) -> DofVector<f64, 4> {
    let mut x = DofVector::filled(0.0);
    for i in 0..3 {
        let f = i as f64 + 1.0;
        x.set_node(
            i,
            [
                0.3 * f + 0.7 * s - 0.2 * f * s * s,
                -0.1 * f + 0.05 * s + 0.4 * s * s,
            ],
        );
    }
    x
}

#[test]
fn a_quadratic_path_is_extrapolated_exactly_and_a_straight_one_from_two_points() {
    let mut net = three_nodes();
    let mut path = Path::new();
    // Unequal steps: the Lagrange weights, not (3, −3, 1).
    for s in [0.0, 0.1, 0.25] {
        path.push(s, &on_quadratic(s));
    }
    let s = 0.4;
    let want = on_quadratic(s);
    for i in [0, 2] {
        let p = want.node(i);
        net.set_position(i, p[0], p[1]).unwrap();
    }
    let mut x = DofVector::filled(f64::NAN);
    assert_eq!(path.predict_into(s, &net, &mut x), 3);
    for i in 0..3 {
        for c in 0..2 {
            let (got, exact) = (x.node(i)[c], want.node(i)[c]);
            assert!(
                (got - exact).abs() <= 1e-14,
                "node {i}.{c}: {got} vs {exact}"
            );
        }
    }
    // Two points on a straight path: the secant is exact.
    let line = |s: f64| {
        let mut x = DofVector::filled(0.0);
        for i in 0..3 {
            x.set_node(i, [i as f64 + 2.0 * s, -s]);
        }
        x
    };
    let mut path = Path::new();
    path.push(1.0, &line(1.0));
    path.push(1.5, &line(1.5));
    let target = line(2.5);
    for i in [0, 2] {
        let p = target.node(i);
        net.set_position(i, p[0], p[1]).unwrap();
    }
    assert_eq!(path.predict_into(2.5, &net, &mut x), 2);
    assert!((x.node(1)[0] - target.node(1)[0]).abs() <= 1e-14);
    assert!((x.node(1)[1] - target.node(1)[1]).abs() <= 1e-14);
}

#[test]
fn a_reversal_or_a_jump_of_the_held_nodes_falls_back_to_the_last_equilibrium() {
    let mut net = three_nodes();
    let mut path = Path::new();
    let step = |s: f64| {
        let mut x = DofVector::filled(0.0);
        for i in 0..3 {
            x.set_node(i, [i as f64 + s, 0.1 * s]);
        }
        x
    };
    for s in [0.0, 1.0, 2.0] {
        path.push(s, &step(s));
    }
    let newest = step(2.0);
    let mut x = DofVector::filled(f64::NAN);
    // The held nodes go back to where they were at s = 1: the path turned.
    let back = step(1.0);
    for i in [0, 2] {
        let p = back.node(i);
        net.set_position(i, p[0], p[1]).unwrap();
    }
    assert_eq!(path.predict_into(3.0, &net, &mut x), 1);
    assert_eq!(x, newest);
    // They jump ten steps ahead in one: not the path the last points describe.
    let far = step(12.0);
    for i in [0, 2] {
        let p = far.node(i);
        net.set_position(i, p[0], p[1]).unwrap();
    }
    assert_eq!(path.predict_into(3.0, &net, &mut x), 1);
    // One held node keeps to the path, the other stays: the prediction is refused.
    let on = step(3.0);
    net.set_position(0, on.node(0)[0], on.node(0)[1]).unwrap();
    net.set_position(2, newest.node(2)[0], newest.node(2)[1])
        .unwrap();
    assert_eq!(path.predict_into(3.0, &net, &mut x), 1);
    // Held nodes that do not move (a muscle-driven path): the extrapolation is used.
    for i in [0, 2] {
        let p = newest.node(i);
        net.set_position(i, p[0], p[1]).unwrap();
    }
    let mut still = Path::new();
    for s in [0.0, 1.0, 2.0] {
        let mut x = newest;
        x.set_node(1, [1.0 + 0.01 * s, 0.0]);
        still.push(s, &x);
    }
    assert_eq!(still.predict_into(3.0, &net, &mut x), 3);
    assert!((x.node(1)[0] - 1.03).abs() <= 1e-14);
    // An empty path has nothing to offer; one point is the start itself.
    assert_eq!(Path::<f64, 4>::new().predict_into(1.0, &net, &mut x), 0);
    assert_eq!(
        Path::starting_at(0.0, &newest).predict_into(1.0, &net, &mut x),
        1
    );
}

#[test]
fn simulator_steps_started_from_the_extrapolation_reach_the_cold_equilibria() {
    let (net, joints) = pdm();
    let mut sim =
        Simulator::<f64, 8, 8, 2>::new(net, &joints, SimulatorSettings::default()).unwrap();
    let settings = Settings::default();
    let mut reference = net;
    // Toe1 swept up, back down past the start (two turning points), Toe2 then moved too.
    let postures: Vec<(f64, f64)> = (1..=40)
        .map(|k| (k as f64, 0.0))
        .chain((0..=70).map(|k| (40.0 - k as f64, 0.0)))
        .chain((1..=30).map(|k| (-30.0, 2.0 * k as f64)))
        .collect();
    for (k, &(toe1, toe2)) in postures.iter().enumerate() {
        sim.set_joint_angle(0, toe1.to_radians()).unwrap();
        sim.set_joint_angle(1, toe2.to_radians()).unwrap();
        let out = *sim.step(1e-3).unwrap();
        joints[0].place(&mut reference, toe1.to_radians()).unwrap();
        joints[1].place(&mut reference, toe2.to_radians()).unwrap();
        let cold = solve(&reference, None, &settings).unwrap();
        // (Positions are not compared: with a toe far enough flexed its tendon goes slack
        // and the PDM is free to turn, so the equilibrium positions are a set; the forces
        // are unique.)
        assert!(cold.converged && out.solution.converged, "posture {k}");
        let largest = cold.force.iter().fold(0.0f64, |a, f| a.max(f.abs()));
        for (e, (f, c)) in out
            .solution
            .force
            .iter()
            .zip(cold.force.iter())
            .enumerate()
            .take(6)
        {
            assert!(
                (f - c).abs() <= 1e-9 * largest,
                "posture {k} ({toe1}°, {toe2}°), element {e}: {f} vs {c}"
            );
        }
    }
}

#[test]
fn on_a_smooth_sweep_the_simulator_takes_fewer_newton_iterations_than_the_last_equilibrium_would() {
    let (net, joints) = pdm();
    let mut sim =
        Simulator::<f64, 8, 8, 2>::new(net, &joints, SimulatorSettings::default()).unwrap();
    let settings = Settings::default();
    let mut reference = net;
    let mut warm = solve(&reference, None, &settings).unwrap().positions;
    let (mut with_path, mut from_last) = (0, 0);
    for k in 1..=20 {
        let toe1 = k as f64;
        sim.set_joint_angle(0, toe1.to_radians()).unwrap();
        with_path += sim.step(1e-3).unwrap().solution.iterations;
        joints[0].place(&mut reference, toe1.to_radians()).unwrap();
        let plain = solve(&reference, Some(&warm), &settings).unwrap();
        from_last += plain.iterations;
        warm = plain.positions;
    }
    // The figure docs/muscle-and-simulator.md quotes (`-- --nocapture` prints it): one
    // iteration fewer per step, 2.0 instead of 3.0.
    let per_step = |n: usize| n as f64 / 20.0;
    eprintln!(
        "Newton iterations per step: {} from the path's extrapolation, {} from the last equilibrium",
        per_step(with_path),
        per_step(from_last)
    );
    assert!(
        with_path + 20 <= from_last,
        "{with_path} iterations with the path, {from_last} without"
    );
}
