//! The per-timestep simulator: activation step responses against the closed form of the
//! separable activation ODE, equilibrium outputs against independent one-dimensional
//! solutions of the same muscle–tendon chain, FES against the recruitment formula,
//! and bad input leaving the state as it was.

use tendon_core::muscle::activation::ActivationDynamics;
use tendon_core::muscle::fes::Stimulation;
use tendon_core::muscle::thelen2003::Thelen2003;
use tendon_core::network::Network;
use tendon_core::posture::{Action, Joint};
use tendon_core::simulator::{FiberDynamics, Simulator, SimulatorSettings};
use tendon_core::Error;

type Sim = Simulator<f64, 4, 4, 2>;

// ECRL (Holzbaur et al. 2005): F_max 304.9 N, l_opt 8.1 cm, tendon slack 22.4 cm.
const FMAX: f64 = 304.9;
const LOPT: f64 = 0.081;
const LTS: f64 = 0.224;
const MOMENT_ARM: f64 = 0.01;

/// Muscle fibers from a fixed origin to a free junction, a Thelen tendon from the
/// junction to a toe held by a joint that moves it along +x (away from the origin).
fn chain(activation: f64, length: f64) -> (Sim, Thelen2003<f64>) {
    chain_with(activation, length, FiberDynamics::Quasistatic)
}

fn chain_with(activation: f64, length: f64, fibers: FiberDynamics) -> (Sim, Thelen2003<f64>) {
    let settings = SimulatorSettings {
        fiber_dynamics: fibers,
        ..SimulatorSettings::default()
    };
    chain_in(activation, length, settings)
}

fn chain_in(
    activation: f64,
    length: f64,
    settings: SimulatorSettings<f64>,
) -> (Sim, Thelen2003<f64>) {
    try_chain_in(activation, length, settings).unwrap()
}

/// [`chain_in`], or why its initial equilibrium was not found.
fn try_chain_in(
    activation: f64,
    length: f64,
    settings: SimulatorSettings<f64>,
) -> Result<(Sim, Thelen2003<f64>), Error> {
    let m = Thelen2003::new(FMAX, LOPT, LTS, 0.0).unwrap();
    let mut net = Network::<f64, 4, 4>::new();
    let origin = net.add_node(0.0, 0.0, true).unwrap();
    let junction = net.add_node(LOPT, 0.0, false).unwrap();
    let toe = net.add_node(length, 0.0, true).unwrap();
    net.add_muscle(origin, junction, m, activation, false)
        .unwrap();
    net.add_thelen_tendon(junction, toe, FMAX, LTS).unwrap();
    let joint = Joint::new(&net, toe, [1.0, 0.0], MOMENT_ARM, Action::Extensor).unwrap();
    Ok((Sim::new(net, &[joint], settings)?, m))
}

/// The default settings with at most `max_iterations` per solve and `max_count` solves a
/// step.
fn limited(max_iterations: usize, max_count: u32) -> SimulatorSettings<f64> {
    let mut s = SimulatorSettings::default();
    s.solver.max_iterations = max_iterations;
    s.fiber_substeps.max_count = max_count;
    s
}

/// [`chain`] in f32, its tendon's toe 5 % beyond the unit's rest length: the network and
/// the toe node.
fn chain_f32(activation: f32) -> (Network<f32, 4, 4>, usize) {
    let m32 = Thelen2003::<f32>::new(FMAX as f32, LOPT as f32, LTS as f32, 0.0).unwrap();
    let mut net = Network::<f32, 4, 4>::new();
    let o = net.add_node(0.0, 0.0, true).unwrap();
    let j = net.add_node(LOPT as f32, 0.0, false).unwrap();
    let t = net.add_node((LTS + LOPT * 1.05) as f32, 0.0, true).unwrap();
    net.add_muscle(o, j, m32, activation, false).unwrap();
    net.add_thelen_tendon(j, t, FMAX as f32, LTS as f32)
        .unwrap();
    (net, t)
}

/// Elapsed time from `a0` to `a` at constant excitation `u`, from the closed-form
/// solution of the separable ODE (τ_act(0.5 + 1.5a) rising, τ_deact/(0.5 + 1.5a) falling).
fn elapsed(d: &ActivationDynamics<f64>, a0: f64, a: f64, u: f64) -> f64 {
    let c = 0.5 + 1.5 * u;
    if u > a0 {
        d.activation_time_constant * (-c * ((u - a) / (u - a0)).ln() - 1.5 * (a - a0))
    } else {
        d.deactivation_time_constant / c
            * (((0.5 + 1.5 * a) / (a - u)).ln() - ((0.5 + 1.5 * a0) / (a0 - u)).ln())
    }
}

#[test]
fn step_response_follows_the_closed_form_and_the_force_is_the_static_equilibrium() {
    let l = LTS + LOPT * 1.05;
    let (mut sim, m) = chain(0.01, l);
    let d = ActivationDynamics::<f64>::default();
    let dt = 0.001;
    let mut a_prev = 0.01;
    // Excitation steps to 1 for 60 ms, then to 0.2 for 120 ms.
    for k in 0..180 {
        let u = if k < 60 { 1.0 } else { 0.2 };
        sim.set_excitation(0, u).unwrap();
        let o = *sim.step(dt).unwrap();
        let a = o.activation[0];
        if (a - u).abs() > 1e-9 {
            let t = elapsed(&d, a_prev, a, u);
            assert!(
                (t - dt).abs() <= 1e-9,
                "step {k}: closed form says {t} s elapsed, not {dt}"
            );
        }
        a_prev = a;
        // The chain fibers + tendon is one muscle–tendon unit: its force is the unit's
        // isometric equilibrium at the toe's distance (a 1-D root of a different
        // function from the network's 2-D energy minimum).
        let unit = m.equilibrium(l, a).unwrap();
        let f = o.solution.force;
        assert!(
            (f[0] - unit.force).abs() <= 1e-7 * FMAX,
            "step {k}: muscle {} vs unit {}",
            f[0],
            unit.force
        );
        assert!(
            (f[1] - unit.force).abs() <= 1e-7 * FMAX,
            "step {k}: tendon {} vs unit {}",
            f[1],
            unit.force
        );
        assert!((o.solution.fiber_length[0] - unit.fiber_length).abs() <= 1e-7 * LOPT);
        // Torque = moment arm × tendon force (the toe is pulled back toward the origin).
        assert!((o.joint_torque[0] - MOMENT_ARM * f[1]).abs() <= 1e-9 * FMAX);
        let ep = sim.endpoint_force(2).unwrap();
        assert!(
            (ep[0] + f[1]).abs() <= 1e-9 * FMAX && ep[1].abs() <= 1e-9 * FMAX,
            "endpoint force {ep:?}"
        );
        assert!(!o.solution.slack[1]);
        assert!((o.time.seconds() - dt * (k + 1) as f64).abs() < 1e-12);
    }
    assert!(
        a_prev > 0.2 && a_prev < 0.3,
        "after 120 ms of u = 0.2 the activation is {a_prev}"
    );
}

#[test]
fn one_long_step_equals_many_short_ones() {
    let l = LTS + LOPT;
    let (mut a, _) = chain(0.05, l);
    let (mut b, _) = chain(0.05, l);
    a.set_excitation(0, 0.8).unwrap();
    b.set_excitation(0, 0.8).unwrap();
    let long = *a.step(0.05).unwrap();
    let mut short = None;
    for _ in 0..50 {
        short = Some(*b.step(0.001).unwrap());
    }
    let short = short.unwrap();
    assert!((long.activation[0] - short.activation[0]).abs() <= 1e-12);
    assert!((long.solution.force[0] - short.solution.force[0]).abs() <= 1e-7 * FMAX);
    assert!((long.time.seconds() - short.time.seconds()).abs() <= 1e-12);
}

#[test]
fn joint_angle_moves_the_toe_and_changes_the_force() {
    let l = LTS + LOPT;
    let (mut sim, m) = chain(0.5, l);
    let before = sim.outputs().solution.force[1];
    sim.set_joint_angle(0, 20.0_f64.to_radians()).unwrap();
    let o = *sim.step(0.001).unwrap();
    let stretch = MOMENT_ARM * 20f64.to_radians();
    let unit = m.equilibrium(l + stretch, o.activation[0]).unwrap();
    assert!(
        (o.solution.force[1] - unit.force).abs() <= 1e-7 * FMAX,
        "{} vs {}",
        o.solution.force[1],
        unit.force
    );
    assert!(o.solution.force[1] > before);
    let toe = o.solution.positions.node(2);
    assert!((toe[0] - (l + stretch)).abs() < 1e-15);
}

#[test]
fn fes_stimulation_drives_the_excitation_through_the_recruitment_curve() {
    let (mut sim, _) = chain(0.01, LTS + LOPT);
    // The thesis' stimulation (seed Table 3.2.1): 5 mA, 500 µs, 50 Hz.
    sim.set_stimulation(
        0,
        Stimulation {
            amplitude: 5.0,
            pulse_width: 500.0,
            frequency: 50.0,
        },
    )
    .unwrap();
    let o = *sim.step(0.001).unwrap();
    let fes = sim.settings().fes;
    let s = (2500.0 - fes.threshold_charge) / (fes.saturation_charge - fes.threshold_charge);
    let x: f64 = fes.frequency_constant * 50.0;
    let expected = (3.0 * s * s - 2.0 * s * s * s) * x * x / (1.0 + x * x);
    assert!(
        (o.excitation[0] - expected).abs() <= 1e-15,
        "{} vs {expected}",
        o.excitation[0]
    );
    for _ in 0..500 {
        sim.step(0.001).unwrap();
    }
    assert!((sim.outputs().activation[0] - expected).abs() <= 1e-6);
    // Below threshold: no recruitment, the activation decays to its minimum.
    sim.set_stimulation(
        0,
        Stimulation {
            amplitude: 0.4,
            pulse_width: 500.0,
            frequency: 50.0,
        },
    )
    .unwrap();
    for _ in 0..1000 {
        sim.step(0.001).unwrap();
    }
    assert_eq!(sim.outputs().excitation[0], 0.0);
    assert!((sim.outputs().activation[0] - 0.01).abs() <= 1e-6);
}

#[test]
fn bad_input_is_an_error_and_changes_nothing() {
    let (mut sim, _) = chain(0.3, LTS + LOPT);
    sim.set_excitation(0, 0.9).unwrap();
    sim.step(0.002).unwrap();
    let before = *sim.outputs();
    let check = |sim: &Sim| {
        let now = sim.outputs();
        assert_eq!(now.time, before.time);
        assert_eq!(now.activation, before.activation);
        assert_eq!(now.solution.force, before.solution.force);
        assert_eq!(now.solution.positions, before.solution.positions);
    };
    for dt in [0.0, -1e-3, 1000.001, 1e300] {
        assert!(
            matches!(
                sim.step(dt),
                Err(Error::OutOfRange {
                    field: "dt (s)",
                    min: 1e-9,
                    max: 1e3,
                    ..
                })
            ),
            "dt = {dt}"
        );
        check(&sim);
    }
    for dt in [f64::NAN, f64::INFINITY] {
        assert!(
            matches!(
                sim.step(dt),
                Err(Error::NotFinite {
                    field: "dt (s)",
                    index: None,
                    ..
                })
            ),
            "dt = {dt}"
        );
        check(&sim);
    }
    // The limits themselves are accepted (and changed back below by the drive check).
    for u in [0.0, 1.0] {
        sim.set_excitation(0, u).unwrap();
    }
    sim.set_excitation(0, 0.9).unwrap();
    assert_eq!(
        sim.set_joint_angle(0, 3.5),
        Err(Error::OutOfRange {
            field: "joint angle (rad)",
            value: 3.5,
            min: -std::f64::consts::PI,
            max: std::f64::consts::PI
        })
    );
    for u in [-0.1, 1.5] {
        assert!(matches!(
            sim.set_excitation(0, u),
            Err(Error::OutOfRange {
                field: "excitation",
                ..
            })
        ));
    }
    assert!(matches!(
        sim.set_excitation(0, f64::NAN),
        Err(Error::NotFinite {
            field: "excitation",
            ..
        })
    ));
    for a in [-0.1, 1.01, f64::NAN] {
        assert!(sim.set_activation(0, a).is_err());
    }
    for s in [
        Stimulation {
            amplitude: -1.0,
            pulse_width: 300.0,
            frequency: 40.0,
        },
        Stimulation {
            amplitude: 5.0,
            pulse_width: -300.0,
            frequency: 40.0,
        },
        Stimulation {
            amplitude: 5.0,
            pulse_width: 300.0,
            frequency: f64::NAN,
        },
    ] {
        let e = sim.set_stimulation(0, s).unwrap_err();
        assert!(e.to_string().contains("stimulation."), "{e}");
    }
    assert!(sim.set_excitation(1, 0.5).is_err(), "element 1 is a tendon");
    assert!(sim.set_excitation(7, 0.5).is_err());
    assert!(sim.set_joint_angle(0, (f64::NAN).to_radians()).is_err());
    assert!(
        sim.set_joint_angle(1, 10.0_f64.to_radians()).is_err(),
        "only one joint"
    );
    assert_eq!(
        sim.set_endpoint_position(1, 0.1, 0.0)
            .unwrap_err()
            .to_string(),
        "node 1 is not a held node (free nodes are solved for, not moved)"
    );
    assert_eq!(
        sim.endpoint_force(1).unwrap_err().to_string(),
        "node 1 is not a held node (only a held node has a support reaction)"
    );
    assert_eq!(
        sim.set_endpoint_position(2, 0.1, 0.0),
        Err(Error::WrongNode {
            node: 2,
            why: "is placed by a joint (set its joint angle instead)"
        })
    );
    // The drive stayed as it was: the next step continues toward 0.9.
    check(&sim);
    let o = *sim.step(0.002).unwrap();
    assert_eq!(o.excitation[0], 0.9);
}

/// A held node moves at most `MAX_REACH` (10) times the network's drawn extent from where
/// it is drawn, along either axis: [`chain`]'s origin is drawn at (0, 0) and the network is
/// `length` long and flat, so x and y may each be within ±10·length.
#[test]
fn an_endpoint_moves_within_ten_extents_of_where_it_is_drawn() {
    let length = LTS + LOPT;
    let (mut sim, _) = chain(0.3, length);
    let reach = 10.0 * length;
    for (x, y, field) in [
        (1.000_001 * reach, 0.0, "endpoint x"),
        (-1.000_001 * reach, 0.0, "endpoint x"),
        (0.0, 1.000_001 * reach, "endpoint y"),
        (0.0, 1e300, "endpoint y"),
    ] {
        match sim.set_endpoint_position(0, x, y) {
            Err(Error::OutOfRange {
                field: f, min, max, ..
            }) => {
                assert_eq!(f, field);
                assert_eq!((min, max), (-reach, reach));
            }
            other => panic!("({x}, {y}): {other:?}"),
        }
        assert_eq!(sim.network().nodes()[0].x, 0.0, "unchanged");
    }
    assert!(matches!(
        sim.set_endpoint_position(0, f64::NAN, 0.0),
        Err(Error::NotFinite {
            field: "endpoint x",
            ..
        })
    ));
    sim.set_endpoint_position(0, -reach, 0.999 * reach).unwrap();
    assert_eq!(sim.network().nodes()[0].x, -reach);
}

/// The reach is measured from where the node is drawn, in the network's drawn extent (the
/// larger side of its bounding box): two held nodes at (1, 0) and (2, 0) and a free one at
/// (1.5, −2) are 1 wide and 2 tall, so (2, 0) may move along x within 2 ± 20 and along y
/// within ±20.
#[test]
fn the_reach_is_ten_extents_from_the_drawn_position_along_each_axis() {
    let mut net = Network::<f64, 4, 4>::new();
    let a = net.add_node(1.0, 0.0, true).unwrap();
    let b = net.add_node(2.0, 0.0, true).unwrap();
    let c = net.add_node(1.5, -2.0, false).unwrap();
    net.add_element(a, c, 10.0, tendon_core::network::ElementKind::Tendon)
        .unwrap();
    net.add_element(b, c, 10.0, tendon_core::network::ElementKind::Tendon)
        .unwrap();
    net.set_load(c, 0.0, -1.0).unwrap();
    let mut sim = Simulator::<f64, 4, 4, 2>::new(net, &[], SimulatorSettings::default()).unwrap();
    for (x, y, field, min, max) in [
        (22.5, 0.0, "endpoint x", -18.0, 22.0),
        (-18.5, 0.0, "endpoint x", -18.0, 22.0),
        (2.0, 20.5, "endpoint y", -20.0, 20.0),
    ] {
        assert_eq!(
            sim.set_endpoint_position(b, x, y),
            Err(Error::OutOfRange {
                field,
                value: if field == "endpoint x" { x } else { y },
                min,
                max
            })
        );
    }
    sim.set_endpoint_position(b, 22.0, -20.0).unwrap();
    sim.set_endpoint_position(b, -18.0, 20.0).unwrap();
}

/// Time stops at `MAX_TIME` (10⁹ s): a step past it is refused and changes nothing.
#[test]
fn no_step_goes_past_the_latest_time() {
    let (mut sim, _) = chain(0.3, LTS + LOPT);
    let mut saved = vec![0.0f64; Sim::SAVED_LEN];
    sim.save(&mut saved).unwrap();
    saved[4] = 1e9 - 0.5; // the time (the slot after it holds the rest: 0)
    sim.load(&saved).unwrap();
    match sim.step(1.0) {
        Err(Error::OutOfRange { field, max, .. }) => {
            assert_eq!((field, max), ("time after the step (s)", 1e9))
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(sim.outputs().time.seconds(), 1e9 - 0.5);
    assert_eq!(sim.step(0.5).unwrap().time.seconds(), 1e9);
}

/// A saved state steps on bit for bit only in a simulator with the same joints and
/// settings as well as the same network: another moment arm, activation time constant or
/// fiber dynamics is another model, and so is a time outside 0…`MAX_TIME`.
#[test]
fn a_state_is_refused_by_other_joints_or_settings_and_at_an_impossible_time() {
    let l = LTS + LOPT;
    let (mut a, _) = chain_with(0.1, l, FiberDynamics::ForceVelocity);
    a.set_excitation(0, 1.0).unwrap();
    a.step(0.002).unwrap();
    let mut bytes = vec![0u8; Sim::SNAPSHOT_LEN];
    a.snapshot(&mut bytes).unwrap();
    let make = |arm: f64, settings: SimulatorSettings<f64>| {
        let m = Thelen2003::new(FMAX, LOPT, LTS, 0.0).unwrap();
        let mut net = Network::<f64, 4, 4>::new();
        let origin = net.add_node(0.0, 0.0, true).unwrap();
        let junction = net.add_node(LOPT, 0.0, false).unwrap();
        let toe = net.add_node(l, 0.0, true).unwrap();
        net.add_muscle(origin, junction, m, 0.1, false).unwrap();
        net.add_thelen_tendon(junction, toe, FMAX, LTS).unwrap();
        let joint = Joint::new(&net, toe, [1.0, 0.0], arm, Action::Extensor).unwrap();
        Sim::new(net, &[joint], settings).unwrap()
    };
    let same = SimulatorSettings {
        fiber_dynamics: FiberDynamics::ForceVelocity,
        ..SimulatorSettings::default()
    };
    let mut twin = make(MOMENT_ARM, same);
    twin.restore(&bytes).unwrap();
    assert_eq!(twin.outputs().solution.force, a.outputs().solution.force);
    let mut slower = same;
    slower.activation.activation_time_constant = 0.5;
    for (label, mut other) in [
        ("moment arm", make(1.1 * MOMENT_ARM, same)),
        ("activation time constant", make(MOMENT_ARM, slower)),
        (
            "fiber dynamics",
            make(
                MOMENT_ARM,
                SimulatorSettings {
                    fiber_dynamics: FiberDynamics::Quasistatic,
                    ..same
                },
            ),
        ),
    ] {
        assert_eq!(
            other.restore(&bytes),
            Err(Error::StateMismatch {
                field: "another model (its network, joints or settings differ)"
            }),
            "{label}"
        );
    }
    // A time of −1 s or past 10⁹ s, saved as numbers, is refused on loading.
    let mut saved = vec![0.0f64; Sim::SAVED_LEN];
    a.save(&mut saved).unwrap();
    for t in [-1.0, 2e9] {
        let mut bad = saved.clone();
        bad[4] = t;
        match twin.load(&bad) {
            Err(Error::OutOfRange { field, .. }) => assert_eq!(field, "saved time (s)"),
            other => panic!("{t}: {other:?}"),
        }
    }
}

/// A whole muscle–tendon unit (fibers and tendon, activation 0.5) straight from a fixed
/// origin to a toe held by a joint, at its optimal-plus-slack length.
fn unit_to_toe(settings: SimulatorSettings<f64>) -> (Sim, Thelen2003<f64>) {
    let m = Thelen2003::new(FMAX, LOPT, LTS, 0.2).unwrap();
    let mut net = Network::<f64, 4, 4>::new();
    let origin = net.add_node(0.0, 0.0, true).unwrap();
    let toe = net.add_node(LTS + LOPT, 0.0, true).unwrap();
    net.add_muscle(origin, toe, m, 0.5, true).unwrap();
    let joint = Joint::new(&net, toe, [1.0, 0.0], UNIT_MOMENT_ARM, Action::Extensor).unwrap();
    (Sim::new(net, &[joint], settings).unwrap(), m)
}

/// The moment arm of [`unit_to_toe`]'s joint: large enough that shortening the unit below
/// its tendon slack length is a joint angle within ±π.
const UNIT_MOMENT_ARM: f64 = 0.05;

#[test]
fn no_equilibrium_is_an_error_and_the_state_stays() {
    // Shortening the unit below its tendon slack length leaves no fiber length that
    // balances the tendon: the error names that cause (the element, its length, and the
    // shortest length with an equilibrium: the slack length plus the shortest fiber the
    // pennation limit allows), not "not converged".
    let (mut sim, m) = unit_to_toe(SimulatorSettings::default());
    sim.step(0.001).unwrap();
    let before = *sim.outputs();
    let reach = -(LOPT * 1.2) / UNIT_MOMENT_ARM; // rad
    sim.set_joint_angle(0, reach).unwrap();
    // A new excitation, so that the failed step would have changed the activation too.
    sim.set_excitation(0, 1.0).unwrap();
    let network_before = *sim.network();
    match sim.step(0.001) {
        Err(Error::MuscleWithoutEquilibrium {
            element: 0,
            length,
            min,
            ..
        }) => {
            // Fixed-width pennation (width l_opt sin 0.2) at Thelen's limit acos 0.1: the
            // shortest fiber, and 0.1 of it along the tendon, with the tendon just slack.
            let shortest_fiber = LOPT * 0.2f64.sin() / 0.1f64.acos().sin();
            let along = shortest_fiber * 0.1;
            assert!((min - (LTS + along)).abs() <= 1e-12, "{min}");
            assert!(length < min, "{length} {min}");
        }
        other => panic!("{other:?}"),
    }
    let message = sim.step(0.001).unwrap_err().to_string();
    assert!(message.contains("muscle element 0"), "{message}");
    assert_eq!(sim.outputs().time, before.time);
    assert_eq!(sim.outputs().solution.force, before.solution.force);
    // The step changed the muscle's activation and fiber motion in place; both are back.
    assert_eq!(sim.network().elements(), network_before.elements());
    sim.set_excitation(0, 0.5).unwrap(); // the steady excitation of the start
                                         // Back in reach, stepping goes on.
    sim.set_joint_angle(0, 0.0_f64.to_radians()).unwrap();
    let o = *sim.step(0.001).unwrap();
    let unit = m.equilibrium(LTS + LOPT, o.activation[0]).unwrap();
    assert!((o.solution.force[0] - unit.force).abs() <= 1e-9 * FMAX);
    assert!((o.time.seconds() - 0.002).abs() < 1e-15);
}

/// A failed step or refresh leaves no trace: stepping on after it gives, bit for bit, what
/// stepping without it gives. (The simulator solves into a spare output buffer and makes it
/// current only on success; a failed solve must leak neither into the outputs nor into the
/// state the next step starts from — here the fiber length that force–velocity integrates.)
#[test]
fn a_failed_step_leaves_no_trace_in_the_trajectory() {
    let build = || {
        let settings = SimulatorSettings {
            fiber_dynamics: FiberDynamics::ForceVelocity,
            ..SimulatorSettings::default()
        };
        let (mut sim, _) = unit_to_toe(settings);
        sim.set_excitation(0, 0.8).unwrap();
        sim.step(0.001).unwrap();
        sim
    };
    let (mut a, mut b) = (build(), build());
    // Shorter than the tendon's slack length: no fiber length balances it, so a step and a
    // refresh there fail.
    let reach = -(LOPT * 1.2) / UNIT_MOMENT_ARM; // rad
    a.set_joint_angle(0, reach).unwrap();
    assert!(a.step(0.001).is_err());
    assert!(a.refresh().is_err());
    a.set_joint_angle(0, 0.0_f64.to_radians()).unwrap();
    for k in 0..5 {
        let (oa, ob) = (*a.step(0.001).unwrap(), *b.step(0.001).unwrap());
        assert_eq!(oa.time, ob.time, "step {k}");
        assert_eq!(oa.activation, ob.activation, "step {k}");
        assert_eq!(oa.solution.force, ob.solution.force, "step {k}");
        assert_eq!(
            oa.solution.fiber_length, ob.solution.fiber_length,
            "step {k}"
        );
    }
}

#[test]
fn warm_start_and_reset() {
    let (mut sim, _) = chain(0.4, LTS + LOPT * 1.1);
    let first = sim.outputs().solution.iterations;
    // Steady input: the previous equilibrium already balances, so the solve is trivial.
    let o = *sim.step(0.001).unwrap();
    assert!(
        o.solution.iterations <= 1,
        "warm-started steady step took {} iterations (cold start: {first})",
        o.solution.iterations
    );
    sim.set_excitation(0, 1.0).unwrap();
    sim.set_joint_angle(0, 15.0_f64.to_radians()).unwrap();
    for _ in 0..20 {
        sim.step(0.001).unwrap();
    }
    sim.reset().unwrap();
    let r = sim.outputs();
    assert_eq!(r.time.seconds(), 0.0);
    assert_eq!(r.activation[0], 0.4);
    assert_eq!(sim.joint_angle(0), 0.0);
    let (fresh, _) = chain(0.4, LTS + LOPT * 1.1);
    assert_eq!(r.solution.force, fresh.outputs().solution.force);
}

#[test]
fn f32_simulator_tracks_f64() {
    let (net, t) = chain_f32(0.01);
    let joint = Joint::new(&net, t, [1.0, 0.0], MOMENT_ARM as f32, Action::Extensor).unwrap();
    let mut s32 =
        Simulator::<f32, 4, 4, 2>::new(net, &[joint], SimulatorSettings::default()).unwrap();
    let (mut s64, _) = chain_with(0.01, LTS + LOPT * 1.05, FiberDynamics::ForceVelocity);
    s32.set_excitation(0, 1.0).unwrap();
    s64.set_excitation(0, 1.0).unwrap();
    let mut worst: f64 = 0.0;
    for _ in 0..50 {
        let a = s32
            .step(0.001)
            .unwrap_or_else(|e| panic!("f32: {e}"))
            .solution
            .force[1] as f64;
        let b = s64.step(0.001).unwrap().solution.force[1];
        // f32 resolves a fiber length of 8 cm to ~1e-8 m, so a velocity over a 1 ms step
        // to ~1e-5 V_max: f_v to ~1e-4 per step, and the fiber-length state carries it on.
        assert!((a - b).abs() <= 1e-3 * FMAX, "f32 {a} vs f64 {b}");
        worst = worst.max((a - b).abs() / FMAX);
    }
    eprintln!("f32 vs f64 simulator (force-velocity, 1 ms steps): worst {worst:.1e} of F_max");
}

#[test]
fn refresh_makes_outputs_follow_a_new_posture_without_advancing_time() {
    let l = LTS + LOPT;
    let (mut sim, m) = chain(0.5, l);
    sim.step(0.001).unwrap();
    let t = sim.outputs().time;
    sim.set_joint_angle(0, 25.0_f64.to_radians()).unwrap();
    let o = *sim.refresh().unwrap();
    assert_eq!(o.time, t);
    let unit = m
        .equilibrium(l + MOMENT_ARM * 25f64.to_radians(), o.activation[0])
        .unwrap();
    assert!(
        (o.solution.force[1] - unit.force).abs() <= 1e-7 * FMAX,
        "{} vs {}",
        o.solution.force[1],
        unit.force
    );
}

/// After a step, a refresh is the instant response: the fiber keeps its velocity (its
/// `f_v` frozen) and activation, and its length settles where the fibers balance the
/// tendon. Re-derived here from the public curves: after a backward-Euler step (the first
/// after an activation is set, one solve per step) the velocity is the fiber's change over
/// the step, read from the outputs; the refreshed fiber force must be the passive force
/// plus the active force scaled by `f_v` at that velocity, and equal the tendon's.
#[test]
fn a_refresh_keeps_each_fiber_velocity_and_balances_the_tendon() {
    let l = LTS + LOPT;
    let mut one_solve = SimulatorSettings::default();
    one_solve.fiber_substeps.max_count = 1;
    let (mut sim, m) = chain_in(0.2, l, one_solve);
    let h = 0.002;
    sim.set_activation(0, 0.9).unwrap();
    let before = sim.outputs().solution.fiber_length[0];
    let after = sim.step(h).unwrap().solution.fiber_length[0];
    let velocity = (after - before) / h;
    assert!(velocity < -0.01, "the fiber shortens: {velocity} m/s");
    let angle = -10.0_f64.to_radians();
    sim.set_joint_angle(0, angle).unwrap();
    let o = *sim.refresh().unwrap();
    let (lm, a) = (o.solution.fiber_length[0], o.activation[0]);
    let passive = m.fibers(lm, 0.0).unwrap().force;
    let active = m.fibers(lm, a).unwrap().force - passive;
    let f_v = m
        .force_velocity
        .multiplier(a, velocity / (m.max_contraction_velocity * LOPT));
    assert!(f_v > 0.2 && f_v < 0.99, "a shortening fiber's f_v: {f_v}");
    let expected = passive + active * f_v;
    assert!(
        (o.solution.force[0] - expected).abs() <= 1e-7 * FMAX,
        "fiber force {} vs {expected} (f_v {f_v})",
        o.solution.force[0]
    );
    let tendon = FMAX * m.tendon_force_length((l + MOMENT_ARM * angle - lm) / LTS - 1.0);
    assert!(
        (o.solution.force[1] - tendon).abs() <= 1e-7 * FMAX,
        "tendon force {} vs {tendon}",
        o.solution.force[1]
    );
    assert!((o.solution.force[0] - o.solution.force[1]).abs() <= 1e-7 * FMAX);
}

/// With the inputs as the last step left them, a refresh gives that step's outputs again:
/// the frozen `f_v` balances at the length the step ended with.
#[test]
fn a_refresh_at_unchanged_inputs_repeats_the_last_step() {
    let (mut sim, _) = chain_with(0.1, LTS + LOPT, FiberDynamics::ForceVelocity);
    sim.set_excitation(0, 1.0).unwrap();
    for k in 0..12 {
        sim.set_joint_angle(0, (2.0 * k as f64).to_radians())
            .unwrap();
        let stepped = *sim.step(0.004).unwrap();
        let again = *sim.refresh().unwrap();
        for (e, (x, y)) in stepped
            .solution
            .force
            .iter()
            .zip(again.solution.force.iter())
            .enumerate()
        {
            assert!(
                (x - y).abs() <= 1e-8 * FMAX,
                "step {k}, element {e}: {x} then {y}"
            );
        }
        assert_eq!(stepped.time, again.time);
    }
}

/// What a refresh shows after an input change does not depend on the size of the steps
/// that led to the state: two simulators driven the same way with 20 ms and 1 ms steps,
/// then bent to the same new angle, read the same forces to within their integration error
/// (1 % of F_max here), the same as their step outputs before the change.
#[test]
fn a_refresh_does_not_depend_on_the_last_step_size() {
    let run = |h: f64| {
        let (mut sim, _) = chain_with(0.05, LTS + LOPT, FiberDynamics::ForceVelocity);
        sim.set_excitation(0, 1.0).unwrap();
        let steps = (0.2 / h).round() as usize;
        let mut last = sim.outputs().solution;
        for k in 1..=steps {
            let angle = 15.0 * (k as f64 * h / 0.2);
            sim.set_joint_angle(0, angle.to_radians()).unwrap();
            last = sim.step(h).unwrap().solution;
        }
        sim.set_joint_angle(0, -15.0_f64.to_radians()).unwrap();
        (last, sim.refresh().unwrap().solution)
    };
    let (coarse_step, coarse) = run(0.02);
    let (fine_step, fine) = run(0.001);
    let step_gap = (coarse_step.force[1] - fine_step.force[1]).abs();
    assert!(
        (coarse.force[1] - fine.force[1]).abs() <= 0.01 * FMAX,
        "refreshed: {} N after 20 ms steps, {} N after 1 ms (the steps themselves differ by {step_gap} N)",
        coarse.force[1],
        fine.force[1]
    );
    // The bend reaches the muscle: its fiber takes most of the 5 mm.
    let moved = (coarse.fiber_length[0] - coarse_step.fiber_length[0]).abs();
    assert!(moved > 3e-3, "the fiber moves by {moved} m");
    eprintln!(
        "refreshed after 20 ms and 1 ms steps: {} and {} N (steps before: {} and {} N)",
        coarse.force[1], fine.force[1], coarse_step.force[1], fine_step.force[1]
    );
}

#[test]
fn saved_state_restores_exactly_into_another_simulator() {
    let l = LTS + LOPT * 1.1;
    let (mut a, _) = chain_with(0.05, l, FiberDynamics::ForceVelocity);
    a.set_stimulation(
        0,
        Stimulation {
            amplitude: 4.0,
            pulse_width: 400.0,
            frequency: 40.0,
        },
    )
    .unwrap();
    for k in 0..30 {
        a.set_joint_angle(0, (k as f64).to_radians()).unwrap();
        a.step(0.001).unwrap();
    }
    let mut saved = [0.0; Sim::SAVED_LEN];
    assert_eq!(a.save(&mut saved).unwrap(), Sim::SAVED_LEN);
    let (mut b, _) = chain_with(0.05, l, FiberDynamics::ForceVelocity);
    let pristine = *b.outputs();
    // A corrupted buffer is refused and changes nothing.
    let mut bad = saved;
    bad[0] = 1.0;
    assert!(b.load(&bad).is_err());
    let mut bad = saved;
    bad[20] = f64::NAN;
    assert!(b.load(&bad).is_err());
    assert_eq!(b.outputs().solution.force, pristine.solution.force);
    b.load(&saved).unwrap();
    assert_eq!(b.outputs().solution.force, a.outputs().solution.force);
    assert_eq!(
        b.outputs().solution.iterations,
        a.outputs().solution.iterations
    );
    assert_eq!(b.outputs().time, a.outputs().time);
    for k in 30..60 {
        a.set_joint_angle(0, (k as f64).to_radians()).unwrap();
        b.set_joint_angle(0, (k as f64).to_radians()).unwrap();
        let (oa, ob) = (*a.step(0.001).unwrap(), *b.step(0.001).unwrap());
        assert_eq!(oa.solution.force, ob.solution.force, "step {k}");
        assert_eq!(oa.activation, ob.activation);
        assert_eq!(oa.joint_torque, ob.joint_torque);
    }
}

/// A state saved with inputs set since the last step (a new joint angle and excitation,
/// pending), and one saved after one to three refreshes, restores the outputs the simulator
/// had, bit for bit, and the pending inputs with them: the load re-solves at the posture its outputs
/// were solved at (balanced from the start), not at the pending one, and the next steps
/// are the same.
#[test]
fn a_state_saved_with_inputs_pending_restores_its_outputs_and_its_inputs() {
    let l = LTS + LOPT * 1.1;
    for refreshes in 0..4 {
        let (mut a, _) = chain_with(0.05, l, FiberDynamics::ForceVelocity);
        a.set_excitation(0, 0.8).unwrap();
        for k in 0..10 {
            a.set_joint_angle(0, (2.0 * k as f64).to_radians()).unwrap();
            a.step(0.005).unwrap();
        }
        // Inputs the next step will take: far from the last step's.
        a.set_joint_angle(0, 40f64.to_radians()).unwrap();
        a.set_excitation(0, 0.1).unwrap();
        // Refreshed up to three times, the inputs moved between (a refresh after a refresh
        // solves into the buffer that held the last step's outputs).
        for k in 0..refreshes {
            a.refresh().unwrap();
            a.set_joint_angle(0, (40.0 - 3.0 * k as f64).to_radians())
                .unwrap();
        }
        let before = *a.outputs();
        let mut saved = [0.0; Sim::SAVED_LEN];
        a.save(&mut saved).unwrap();
        let mut untouched = a;
        let (mut b, _) = chain_with(0.05, l, FiberDynamics::ForceVelocity);
        b.load(&saved).unwrap();
        let after = *b.outputs();
        assert_eq!(
            after.solution.force, before.solution.force,
            "{refreshes} refreshes"
        );
        assert_eq!(after.solution.positions, before.solution.positions);
        assert_eq!(after.joint_torque, before.joint_torque);
        // The same simulator loads its own state back, and both go on alike.
        a.load(&saved).unwrap();
        assert_eq!(a.outputs().solution.force, before.solution.force);
        let (mut c, _) = chain_with(0.05, l, FiberDynamics::ForceVelocity);
        c.load(&saved).unwrap();
        for k in 0..5 {
            let ou = *untouched.step(0.005).unwrap();
            for s in [&mut a, &mut c] {
                let o = *s.step(0.005).unwrap();
                assert_eq!(o.solution.force, ou.solution.force, "step {k}");
                assert_eq!(o.solution.iterations, ou.solution.iterations, "step {k}");
            }
        }
    }
}

#[test]
fn refreshing_outputs_never_changes_the_trajectory() {
    let l = LTS + LOPT;
    let (mut a, _) = chain_with(0.1, l, FiberDynamics::ForceVelocity);
    let (mut b, _) = chain_with(0.1, l, FiberDynamics::ForceVelocity);
    a.set_excitation(0, 1.0).unwrap();
    b.set_excitation(0, 1.0).unwrap();
    for k in 0..40 {
        let angle = 20.0 * (k as f64 / 7.0).sin();
        a.set_joint_angle(0, angle.to_radians()).unwrap();
        b.set_joint_angle(0, angle.to_radians()).unwrap();
        b.refresh().unwrap(); // an importer reading outputs before the step
        let (fa, fb) = (
            a.step(0.001).unwrap().solution.force,
            b.step(0.001).unwrap().solution.force,
        );
        assert_eq!(fa, fb, "step {k}");
    }
}

/// Regression (found by the `fmu` fuzz target): a step of 2e-320 s made the fiber velocity
/// (length change / dt) overflow to NaN forces, which the solver's max-based residual let
/// through as converged. Steps below 1 ns are refused, and a NaN force is never converged.
#[test]
fn subnormal_steps_are_refused() {
    let (mut sim, _) = chain_with(0.5, LTS + LOPT, FiberDynamics::ForceVelocity);
    sim.set_excitation(0, 1.0).unwrap();
    let before = *sim.outputs();
    for dt in [2e-320, 1e-12, 9.9e-10] {
        assert!(
            matches!(
                sim.step(dt),
                Err(Error::OutOfRange {
                    field: "dt (s)",
                    ..
                })
            ),
            "dt = {dt}"
        );
    }
    assert_eq!(sim.outputs().solution.force, before.solution.force);
    let o = *sim.step(tendon_core::simulator::MIN_DT).unwrap();
    assert!(o.solution.force.iter().all(|f| f.is_finite()));
}

/// f32 keeps time exactly: restored at 262 144 s (where an f32 time would no longer
/// resolve a 10 ms step: half its ulp is 15.6 ms), the simulator still advances 10 ms per
/// step and its predictor still follows the path (the same equilibria as at time 0).
#[test]
fn f32_time_advances_after_262144_seconds() {
    let (net, t) = chain_f32(0.5);
    let joint = Joint::new(&net, t, [1.0, 0.0], MOMENT_ARM as f32, Action::Extensor).unwrap();
    let make =
        || Simulator::<f32, 4, 4, 2>::new(net, &[joint], SimulatorSettings::default()).unwrap();
    let (mut early, mut late) = (make(), make());
    type S32 = Simulator<f32, 4, 4, 2>;
    let mut saved = vec![0.0f32; S32::SAVED_LEN];
    late.save(&mut saved).unwrap();
    saved[4] = 262_144.0; // the time's nearest f32 (the slot before the last holds the rest: 0)
    late.load(&saved).unwrap();
    assert_eq!(late.outputs().time.seconds(), 262_144.0);
    for k in 1..=20 {
        let angle = k as f32 * 0.5;
        for s in [&mut early, &mut late] {
            s.set_joint_angle(0, angle.to_radians()).unwrap();
        }
        let a = *early.step(0.01).unwrap();
        let b = *late.step(0.01).unwrap();
        // The step is the f32 nearest 0.01 s, added exactly.
        assert!(
            (b.time.seconds() - (262_144.0 + f64::from(0.01f32) * k as f64)).abs() < 1e-9,
            "step {k}: time {}",
            b.time.seconds()
        );
        assert_eq!(
            a.solution.force, b.solution.force,
            "step {k}: the path depends on the absolute time"
        );
    }
}

/// A snapshot (the versioned bytes the FMU and the C ABI carry) restored into a fresh
/// simulator continues bit for bit; an f64 snapshot is refused by an f32 simulator and by
/// one of other capacities, naming the header field, and changes nothing.
#[test]
fn snapshots_continue_bit_for_bit_and_refuse_other_precisions() {
    let l = LTS + LOPT;
    let (mut a, _) = chain_with(0.1, l, FiberDynamics::ForceVelocity);
    a.set_excitation(0, 1.0).unwrap();
    for k in 0..5 {
        a.set_joint_angle(0, 0.01 * k as f64).unwrap();
        a.step(0.002).unwrap();
    }
    let mut bytes = vec![0u8; Sim::SNAPSHOT_LEN];
    assert_eq!(a.snapshot(&mut bytes).unwrap(), Sim::SNAPSHOT_LEN);
    assert_eq!(&bytes[..6], b"TNDN\x06\x08");
    let (mut b, _) = chain_with(0.1, l, FiberDynamics::ForceVelocity);
    b.restore(&bytes).unwrap();
    for k in 5..15 {
        for s in [&mut a, &mut b] {
            s.set_joint_angle(0, 0.01 * k as f64).unwrap();
            s.step(0.002).unwrap();
        }
        let (oa, ob) = (a.outputs(), b.outputs());
        assert_eq!(oa.time, ob.time, "step {k}");
        let bits = |f: &[f64]| f.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(&oa.solution.force),
            bits(&ob.solution.force),
            "step {k}"
        );
        assert_eq!(bits(&oa.activation), bits(&ob.activation), "step {k}");
    }
    // Refused: an f64 snapshot by an f32 simulator, and by one with another joint capacity.
    let (net, _) = chain_f32(0.5);
    let mut s32 = Simulator::<f32, 4, 4, 2>::new(net, &[], SimulatorSettings::default()).unwrap();
    let before = *s32.outputs();
    match s32.restore(&bytes) {
        Err(Error::StateMismatch { field }) => assert!(field.contains("precision"), "{field}"),
        other => panic!("{other:?}"),
    }
    assert_eq!(s32.outputs().solution.force, before.solution.force);
    let (c, _) = chain(0.1, l);
    let mut other =
        Simulator::<f64, 4, 4, 3>::new(*c.network(), &[], SimulatorSettings::default()).unwrap();
    let mut padded = bytes.clone();
    padded.resize(Simulator::<f64, 4, 4, 3>::SNAPSHOT_LEN, 0);
    match other.restore(&padded) {
        Err(Error::StateMismatch { field }) => assert!(field.contains("capacity"), "{field}"),
        r => panic!("{r:?}"),
    }
    // Cut short: the header still says it is another capacity's; this simulator's own
    // state cut short is too short.
    assert!(matches!(
        other.restore(&bytes[..14]),
        Err(Error::StateMismatch { .. })
    ));
    assert!(matches!(
        b.restore(&bytes[..bytes.len() - 1]),
        Err(Error::BufferTooSmall { .. })
    ));
    // A smaller capacity's state, unpadded, is refused as another capacity.
    match other.restore(&bytes) {
        Err(Error::StateMismatch { field }) => assert!(field.contains("capacity"), "{field}"),
        r => panic!("{r:?}"),
    }
    // The same model with one stiffness changed is another model; one flipped bit of a
    // value is damage.
    let m = Thelen2003::new(FMAX, LOPT, LTS, 0.0).unwrap();
    let mut net = Network::<f64, 4, 4>::new();
    let origin = net.add_node(0.0, 0.0, true).unwrap();
    let junction = net.add_node(LOPT, 0.0, false).unwrap();
    let toe = net.add_node(l, 0.0, true).unwrap();
    net.add_muscle(origin, junction, m, 0.1, false).unwrap();
    net.add_thelen_tendon(junction, toe, 1.1 * FMAX, LTS)
        .unwrap();
    let joint = Joint::new(&net, toe, [1.0, 0.0], MOMENT_ARM, Action::Extensor).unwrap();
    let settings = SimulatorSettings {
        fiber_dynamics: FiberDynamics::ForceVelocity,
        ..SimulatorSettings::default()
    };
    let mut stiffer = Sim::new(net, &[joint], settings).unwrap();
    assert_eq!(
        stiffer.restore(&bytes),
        Err(Error::StateMismatch {
            field: "another model (its network, joints or settings differ)"
        })
    );
    let mut flipped = bytes.clone();
    flipped[100] ^= 1;
    assert_eq!(
        b.restore(&flipped),
        Err(Error::StateMismatch {
            field: "damaged bytes (the checksum differs)"
        })
    );
}

/// A model's activation below the minimum (0.01, OpenSim's floor) starts at the floor, as
/// the activation dynamics keep it afterwards: the initial force is the unit's isometric
/// equilibrium at 0.01 (the muscle's own one-dimensional solve), and an activation set to
/// 0 directly is raised to 0.01 too.
#[test]
fn an_activation_below_the_floor_starts_at_the_floor() {
    let l = LTS + LOPT * 1.05;
    let (mut sim, m) = chain(0.0, l);
    let o = *sim.outputs();
    assert_eq!(o.activation[0], 0.01);
    let unit = m.equilibrium(l, 0.01).unwrap();
    assert!(
        (o.solution.force[1] - unit.force).abs() <= 1e-9 * FMAX,
        "{} vs {}",
        o.solution.force[1],
        unit.force
    );
    sim.set_activation(0, 0.5).unwrap();
    sim.set_activation(0, 0.0).unwrap();
    assert_eq!(sim.outputs().activation[0], 0.01);
    let o = *sim.step(0.001).unwrap();
    assert!(o.activation[0] >= 0.01, "{}", o.activation[0]);
    assert!((o.solution.force[1] - unit.force).abs() <= 1e-9 * FMAX);
}

/// A saved state's fiber history step (the value before the posture sample's, its step and
/// the 2 × 4 coordinates) must be "none" (−1), "at rest" (0) or a step of at most 1000 s,
/// and the posture sample's step 0 (none) or a step of at most 1000 s: anything else is
/// refused by name and changes nothing.
#[test]
fn a_saved_fiber_history_step_is_checked() {
    let l = LTS + LOPT;
    let (mut sim, _) = chain_with(0.1, l, FiberDynamics::ForceVelocity);
    sim.set_excitation(0, 1.0).unwrap();
    sim.step(0.002).unwrap();
    let mut saved = vec![0.0; Sim::SAVED_LEN];
    sim.save(&mut saved).unwrap();
    // Before the posture sample's 2 × 4 coordinates, the refresh flag and the 4 slack flags.
    let (fiber_at, posture_at) = (Sim::SAVED_LEN - 15, Sim::SAVED_LEN - 14);
    // The last sub-step of the 2 ms step (cut, the activation rising fast), and the step.
    let last = saved[fiber_at];
    assert!(last > 0.0 && last <= 0.002, "{last}");
    assert_eq!(saved[posture_at], 0.002);
    let cases = [
        (
            fiber_at,
            &[-1.0, 0.0, 0.002, 1000.0][..],
            &[-0.5, -1e-9, 1000.5, -2.0][..],
            "saved fiber step (s)",
        ),
        (
            posture_at,
            &[0.0, 0.002, 1000.0][..],
            &[-1.0, -1e-9, 1000.5][..],
            "saved posture step (s)",
        ),
    ];
    for (at, good, bad, name) in cases {
        for ok in good {
            let mut s = saved.clone();
            s[at] = *ok;
            let (mut fresh, _) = chain_with(0.1, l, FiberDynamics::ForceVelocity);
            assert_eq!(fresh.load(&s), Ok(()), "{ok}");
        }
        for bad in bad {
            let mut s = saved.clone();
            s[at] = *bad;
            let (mut fresh, _) = chain_with(0.1, l, FiberDynamics::ForceVelocity);
            let before = *fresh.outputs();
            match fresh.load(&s) {
                Err(Error::OutOfRange { field, .. }) => assert_eq!(field, name),
                other => panic!("{bad}: {other:?}"),
            }
            assert_eq!(fresh.outputs().time, before.time);
        }
    }
}

/// `has_stepped` tells whether a refresh still sets the initial state: not before the
/// first step or after a reset, and from the first step on.
#[test]
fn has_stepped_follows_the_first_step_and_a_reset() {
    let (mut sim, _) = chain_with(0.1, LTS + LOPT, FiberDynamics::ForceVelocity);
    assert!(!sim.has_stepped());
    sim.refresh().unwrap();
    assert!(!sim.has_stepped());
    sim.step(0.001).unwrap();
    assert!(sim.has_stepped());
    sim.refresh().unwrap();
    assert!(sim.has_stepped());
    sim.reset().unwrap();
    assert!(!sim.has_stepped());
}

/// A solve stopped short names the forces its residual is judged against: the largest
/// element force of the state it stopped at, positive and of the muscle's order here.
#[test]
fn a_solve_stopped_short_names_the_forces_it_balances() {
    let mut settings = SimulatorSettings::default();
    settings.solver.max_iterations = 4; // enough for the start, not for the bend
    let (mut sim, _) = chain_in(0.5, LTS + LOPT, settings);
    sim.set_joint_angle(0, 40.0_f64.to_radians()).unwrap();
    match sim.step(0.001) {
        Err(e @ Error::NotConverged { largest_force, .. }) => {
            assert!(
                largest_force > 1.0 && largest_force < 10.0 * FMAX,
                "{largest_force}"
            );
            assert!(
                e.to_string().contains("against element forces of at most"),
                "{e}"
            );
        }
        other => panic!("{other:?}"),
    }
}

/// A budget that pays for every try gives the unbudgeted step, also where the budget's
/// coarse first tries (one solve over the whole step, then 2, 4, … sub-steps) find no
/// equilibrium in few iterations: they give way to the finer ones. Over a grid of tight
/// iteration limits and jumps of the excitation and the posture, every step under a
/// budget of `u32::MAX − 1` units has the unbudgeted step's status and forces, bit for bit.
#[test]
fn a_budget_that_pays_for_every_try_gives_the_unbudgeted_step() {
    let l = LTS + LOPT;
    let mut coarse_failures = 0;
    for max_iterations in [6, 7, 8] {
        for excitation in [0.5, 1.0] {
            for degrees in [-170.0, -90.0, 90.0, 170.0] {
                let settings = limited(max_iterations, 15);
                let run = |budget: u32| {
                    let (mut s, _) = chain_in(0.05, l, settings);
                    s.set_max_work(budget).unwrap();
                    s.set_excitation(0, excitation).unwrap();
                    s.set_joint_angle(0, f64::to_radians(degrees)).unwrap();
                    s.step(0.05).map(|o| (o.solution.force, o.solves))
                };
                let (free, budgeted) = (run(u32::MAX), run(u32::MAX - 1));
                let case = format!("{max_iterations} iterations, u = {excitation}, {degrees}°");
                assert_eq!(free.map(|f| f.0), budgeted.map(|b| b.0), "{case}");
                // The budget's extra solves are its coarse tries, 1, 2, 4, …: 2^k − 1.
                if let (Ok((_, a)), Ok((_, b))) = (free, budgeted) {
                    let extra = b - a;
                    assert!(
                        extra > 0 && (extra + 1).is_power_of_two(),
                        "{case}: {a}, {b} solves"
                    );
                }
                // How often the whole-step try alone finds nothing where the step succeeds.
                let whole = {
                    let mut one = settings;
                    one.fiber_substeps.max_count = 1;
                    let (mut s, _) = chain_in(0.05, l, one);
                    s.set_excitation(0, excitation).unwrap();
                    s.set_joint_angle(0, f64::to_radians(degrees)).unwrap();
                    s.step(0.05).is_err()
                };
                coarse_failures += usize::from(whole && free.is_ok());
            }
        }
    }
    assert!(
        coarse_failures > 0,
        "no case where the coarse try alone fails"
    );
}

/// A state a step left balanced as an unloaded network (the muscle slack, the solver
/// stalled at forces near zero: its last evaluation accepted only once the stall showed)
/// loads with those outputs, bit for bit: the load evaluates where the step ended, it does
/// not solve on from there. Over a grid of slack postures with few iterations.
#[test]
fn a_state_balanced_as_unloaded_loads_with_its_outputs() {
    let mut unloaded = 0;
    for max_iterations in [6, 8] {
        for length in [0.6, 0.8, 1.0] {
            for degrees in [-90.0, -60.0, -30.0] {
                let settings = limited(max_iterations, 2);
                // (Some postures have no initial equilibrium in so few iterations.)
                let Ok((mut a, _)) = try_chain_in(0.05, LTS + LOPT * length, settings) else {
                    continue;
                };
                a.set_excitation(0, 0.14).unwrap();
                a.set_joint_angle(0, f64::to_radians(degrees)).unwrap();
                if a.step(0.02).is_err() {
                    continue;
                }
                let before = *a.outputs();
                unloaded += usize::from(before.solution.force[0].abs() < 1e-3);
                let mut saved = [0.0; Sim::SAVED_LEN];
                a.save(&mut saved).unwrap();
                let (mut b, _) = chain_in(0.05, LTS + LOPT * length, settings);
                b.load(&saved).unwrap();
                assert_eq!(
                    b.outputs().solution.force,
                    before.solution.force,
                    "{max_iterations} iterations, length {length}, {degrees}°"
                );
            }
        }
    }
    assert!(unloaded > 0, "no step ended unloaded");
}
