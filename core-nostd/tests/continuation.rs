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

/// The held nodes of `three_nodes` at posture `q` on a line (node 0 at `(q, q/2)`, node 2 at
/// `(2 − q/4, q)`, uniform in `q`), the free node on the quadratic `1 + q − 3q²`,
/// `0.5q + q²` of it: an equilibrium that depends on the posture alone.
fn at_posture(q: f64) -> DofVector<f64, 4> {
    let mut x = DofVector::filled(0.0);
    x.set_node(0, [q, 0.5 * q]);
    x.set_node(1, [1.0 + q - 3.0 * q * q, 0.5 * q + q * q]);
    x.set_node(2, [2.0 - 0.25 * q, q]);
    x
}

/// Closed form: along the posture, the quadratic through three equilibria is the path
/// itself, whatever the time between them; a sweep that turns back at an equilibrium on
/// record is predicted as that one; no move predicts the newest.
#[test]
fn along_the_posture_the_path_is_interpolated_across_a_turn() {
    let mut net = three_nodes();
    let mut path = Path::new();
    // Postures 0.1, 0.2, 0.35 at times unrelated to them.
    for (t, q) in [(-7.0, 0.1), (-1.0, 0.2), (0.0, 0.35)] {
        path.push(t, &at_posture(q));
    }
    let hold = |net: &mut Network<f64, 4, 4>, q: f64| {
        for i in [0, 2] {
            let p = at_posture(q).node(i);
            net.set_position(i, p[0], p[1]).unwrap();
        }
    };
    let close = |x: &DofVector<f64, 4>, q: f64, what: &str| {
        let want = at_posture(q).node(1);
        for (c, (got, want)) in x.node(1).iter().zip(want).enumerate() {
            assert!((got - want).abs() <= 1e-13, "{what} {c}: {got} vs {want}");
        }
    };
    let mut x = DofVector::filled(f64::NAN);
    for (q, what) in [
        (0.5, "on, extrapolated"),
        (0.2, "turned back to the one before"),
    ] {
        hold(&mut net, q);
        assert_eq!(path.predict_along_posture_into(&net, &mut x), 3, "{what}");
        close(&x, q, what);
    }
    // Turned back between the last two: interpolated.
    hold(&mut net, 0.3);
    assert_eq!(path.predict_along_posture_into(&net, &mut x), 3);
    close(&x, 0.3, "between the last two");
    // No move: the newest itself.
    hold(&mut net, 0.35);
    assert_eq!(path.predict_along_posture_into(&net, &mut x), 1);
    assert_eq!(x.node(1), at_posture(0.35).node(1));
}

/// A network without muscles is predicted along its posture: sweeping Toe1 up and turning
/// back one degree, the turn's equilibrium is the one on record, balanced from the start
/// (no Newton iteration), where the extrapolation in time falls back to the newest.
#[test]
fn a_sweep_of_the_pdm_that_turns_back_starts_at_the_equilibrium_on_record() {
    let (net, joints) = pdm();
    let mut sim =
        Simulator::<f64, 8, 8, 2>::new(net, &joints, SimulatorSettings::default()).unwrap();
    for toe1 in [1.0f64, 2.0, 3.0, 4.0] {
        sim.set_joint_angle(0, toe1.to_radians()).unwrap();
        sim.step(1e-3).unwrap();
    }
    sim.set_joint_angle(0, 3.0f64.to_radians()).unwrap();
    assert_eq!(sim.step(1e-3).unwrap().solution.iterations, 0);
}

/// The path's record of which tendons were slack survives a save and load after a refresh:
/// swept to 23° (tendons 2a and 2b taut), then set to 26° and refreshed (the refresh's
/// outputs have them slack), saved and loaded into a fresh simulator, then stepped back
/// below 24° alike: the loaded one follows the path as the original does (no tendon
/// changed since the path's newest point, the last step's, not the refresh's), so the
/// steps are the same bit for bit, iterations too.
#[test]
fn a_refreshed_state_keeps_the_last_step_s_slack_tendons_for_the_path() {
    type Sim = Simulator<f64, 8, 8, 2>;
    let (net, joints) = pdm();
    let mut original = Sim::new(net, &joints, SimulatorSettings::default()).unwrap();
    for degrees in 0..=23 {
        original
            .set_joint_angle(0, f64::from(degrees).to_radians())
            .unwrap();
        original.step(0.01).unwrap();
    }
    let taut = original.outputs().solution.slack;
    original.set_joint_angle(0, 26f64.to_radians()).unwrap();
    original.refresh().unwrap();
    assert_ne!(
        original.outputs().solution.slack,
        taut,
        "the refresh saw them go slack"
    );
    let mut saved = vec![0.0; Sim::SAVED_LEN];
    original.save(&mut saved).unwrap();
    let (net, joints) = pdm();
    let mut loaded = Sim::new(net, &joints, SimulatorSettings::default()).unwrap();
    loaded.load(&saved).unwrap();
    // Back below 24°: no tendon changed since the path's newest point, so both go on
    // along the path (had the load taken the refresh's flags, it would start afresh).
    for degrees in [23.5, 23.0, 22.5] {
        for s in [&mut original, &mut loaded] {
            s.set_joint_angle(0, f64::to_radians(degrees)).unwrap();
        }
        let (a, b) = (*original.step(0.01).unwrap(), *loaded.step(0.01).unwrap());
        assert_eq!(a.solution.force, b.solution.force, "{degrees}°");
        assert_eq!(a.solution.iterations, b.solution.iterations, "{degrees}°");
    }
}

/// `equilibrium::evaluate_at` at a solved equilibrium writes that solve's outputs, bit for
/// bit (forces, lengths, reactions), with its verdict (balanced), no iteration, and one
/// unit of work as its own, whatever the budget had spent before.
#[test]
fn one_evaluation_at_a_solved_equilibrium_gives_its_outputs() {
    use tendon_core::equilibrium::{evaluate_at, Solution, Work};
    let (net, _) = pdm();
    let settings = Settings::default();
    let solved = solve(&net, None, &settings).unwrap();
    let mut work = Work::new(100);
    for _ in 0..3 {
        assert!(work.take());
    }
    let mut out = Solution::empty();
    evaluate_at(&net, &solved.positions, &settings, &mut work, &mut out);
    assert!(out.converged);
    assert_eq!(out.iterations, 0);
    assert_eq!(out.work, 1);
    assert_eq!(work.spent(), 4);
    assert_eq!(out.force, solved.force);
    assert_eq!(out.length, solved.length);
    assert_eq!(out.reaction, solved.reaction);
    assert_eq!(out.slack, solved.slack);
}
