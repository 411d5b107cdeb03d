//! `Simulator::check_numbers` (through `check_constants`, the full check) finds a number no
//! valid history leaves, by the field it lies in, and a load refuses one; a NaN in the
//! predictor's path fails the next step as damage instead of a quiet fallback. The numbers
//! are found in a live simulator's memory by their values (set through the API, so each is
//! distinctive) and overwritten there, as a C program's stray write would: the only unsafe
//! code here, reads and writes of `f64`s inside the simulator.

mod common;

use tendon_core::muscle::fes::Stimulation;
use tendon_core::muscle::thelen2003::Thelen2003;
use tendon_core::network::Network;
use tendon_core::posture::{Action, Joint};
use tendon_core::simulator::{FiberDynamics, Simulator, SimulatorSettings};
use tendon_core::Error;

type Sim = Simulator<f64, 4, 4, 2>;

/// ECRL-like fibers from a held origin (drawn at `origin`) to a free junction, a Thelen
/// tendon from there to a toe 0.31 m along x that a joint of moment arm `arm` moves along
/// +x; the muscle built at activation `activation`.
fn chain_at(origin: [f64; 2], arm: f64, activation: f64, settings: SimulatorSettings<f64>) -> Sim {
    let m = Thelen2003::new(304.9, 0.081, 0.224, 0.0).unwrap();
    let mut net = Network::<f64, 4, 4>::new();
    let [x, y] = origin;
    let o = net.add_node(x, y, true).unwrap();
    let junction = net.add_node(x + 0.081, y, false).unwrap();
    let toe = net.add_node(x + 0.224 + 0.081 * 1.05, y, true).unwrap();
    net.add_muscle(o, junction, m, activation, false).unwrap();
    net.add_thelen_tendon(junction, toe, 304.9, 0.224).unwrap();
    let joint = Joint::new(&net, toe, [1.0, 0.0], arm, Action::Extensor).unwrap();
    Sim::new(net, &[joint], settings).unwrap()
}

/// Force–velocity fibers with at most `substeps` solves per step.
fn force_velocity(substeps: u32) -> SimulatorSettings<f64> {
    let mut settings = SimulatorSettings {
        fiber_dynamics: FiberDynamics::ForceVelocity,
        ..SimulatorSettings::default()
    };
    settings.fiber_substeps.max_count = substeps;
    settings
}

/// [`chain_at`] from the origin, a 1 cm moment arm, one solve per step (so that a step's
/// length is the fibers' last step and the path's spacing).
fn chain() -> Sim {
    chain_at([0.0, 0.0], 0.01, 0.3, force_velocity(1))
}

/// A simulator after two steps of different lengths, the joint moved before each.
fn stepped() -> Sim {
    let mut sim = chain();
    sim.set_excitation(0, 0.35).unwrap();
    sim.set_joint_angle(0, 0.05).unwrap();
    sim.step(0.01).unwrap();
    sim.set_joint_angle(0, 0.123456789).unwrap();
    sim.step(0.0123456789).unwrap();
    sim
}

/// Drives the muscle by FES at a distinctive amplitude, 7.654321 mA.
fn stimulate(sim: &mut Sim) {
    let s = Stimulation {
        amplitude: 7.654321,
        pulse_width: 300.0,
        frequency: 40.0,
    };
    sim.set_stimulation(0, s).unwrap();
}

/// Byte offsets of every 8-aligned `f64` of `sim`'s value (not its padding, which may hold
/// any bytes) equal to `v` bit for bit.
fn occurrences(sim: &Sim, v: f64) -> Vec<usize> {
    let base = sim as *const Sim as *const u8;
    common::value_words(sim, 8)
        .into_iter()
        .filter(|&at| {
            // SAFETY: `at` starts an 8-aligned word of the value (`Sim` is 8-aligned):
            // an aligned read of eight bytes inside the value, compared as bits.
            let read = unsafe { base.add(at).cast::<u64>().read() };
            read == v.to_bits()
        })
        .collect()
}

/// `sim` with the `f64` at byte offset `at` set to `v`.
fn overwritten(sim: &Sim, at: usize, v: f64) -> Sim {
    let mut copy = *sim;
    let base = &mut copy as *mut Sim as *mut u8;
    // SAFETY: as in `occurrences`; `at` is one of its offsets, where an `f64` lies.
    unsafe { base.add(at).cast::<f64>().write(v) };
    copy
}

/// The fields the full check names with `value` written over each occurrence of `found` in
/// turn (at least one occurrence is asserted), `None` where it finds nothing.
fn fields_found(sim: &Sim, found: f64, value: f64) -> Vec<Option<&'static str>> {
    let at = occurrences(sim, found);
    assert!(!at.is_empty(), "{found} is nowhere in the simulator");
    at.iter()
        .map(|&i| match overwritten(sim, i, value).check_constants() {
            Ok(()) => None,
            Err(Error::Damaged { field }) => Some(field),
            Err(e) => panic!("{found} -> {value} at {i}: {e:?}"),
        })
        .collect()
}

/// Asserts that `value` over some occurrence of `found` makes the full check name `field`.
fn named(sim: &Sim, found: f64, value: f64, field: &str) {
    let fields = fields_found(sim, found, value);
    assert!(
        fields.iter().flatten().any(|f| f.starts_with(field)),
        "{found} -> {value}: {fields:?}, not {field}"
    );
}

#[test]
fn a_live_simulator_passes_the_full_check() {
    // Fresh: the fibers at rest (their last step 0).
    assert_eq!(chain().check_constants(), Ok(()));
    let mut sim = stepped();
    assert_eq!(sim.check_constants(), Ok(()));
    stimulate(&mut sim);
    sim.step(0.02).unwrap();
    sim.set_activation(0, 0.8).unwrap();
    assert_eq!(sim.check_constants(), Ok(()));
    sim.reset().unwrap();
    assert_eq!(sim.check_constants(), Ok(()));
}

#[test]
fn each_number_out_of_its_range_is_named() {
    let sim = stepped();
    let out = *sim.outputs();
    named(&sim, 0.123456789, 4.0, "joint angle");
    named(&sim, 0.123456789, f64::NAN, "joint angle");
    named(&sim, 0.35, 1.5, "muscle drive");
    named(&sim, 0.35, 1.5, "output activation or excitation");
    let time = out.time.high;
    assert_eq!(time, 0.01 + 0.0123456789);
    for bad in [f64::NAN, -1.0, 2e9] {
        named(&sim, time, bad, "output time");
    }
    named(&sim, 0.0123456789, -0.5, "fiber step history");
    named(&sim, 0.0123456789, f64::NAN, "fiber step history");
    // The path's parameters: the older point's lies one step back.
    named(&sim, -0.0123456789, f64::NAN, "predictor path");
    // Each number of the equilibrium on its own.
    let equilibrium = [
        out.solution.residual,
        out.solution.energy,
        out.solution.positions.node(1)[0],
        out.solution.reaction.node(0)[0],
        out.solution.force[0],
        out.solution.length[0],
        out.solution.fiber_length[0],
    ];
    for v in equilibrium {
        named(&sim, v, f64::NAN, "output equilibrium");
    }
    named(&sim, out.joint_torque[0], f64::NAN, "output joint torque");
    // Finite but impossible: a negative residual, a muscle's fibers without length (in the
    // outputs, and in the history a step's anchor is made of).
    named(&sim, out.solution.residual, -1.0, "output residual");
    // The fiber length one step back (the history's older length) is the first step's.
    let mut first = chain();
    first.set_excitation(0, 0.35).unwrap();
    first.set_joint_angle(0, 0.05).unwrap();
    let before = first.step(0.01).unwrap().solution.fiber_length[0];
    for bad in [0.0, -1.0] {
        named(
            &sim,
            before,
            bad,
            "fiber length history (a muscle's fibers without length)",
        );
        named(
            &sim,
            out.solution.fiber_length[0],
            bad,
            "output fiber length",
        );
        named(
            &sim,
            out.solution.fiber_length[0],
            bad,
            "fiber length history (a muscle's fibers without length)",
        );
    }
    named(&sim, out.activation[0], 1.5, "network muscle activation");
    named(
        &sim,
        out.activation[0],
        1.5,
        "output activation or excitation",
    );
    named(
        &sim,
        out.solution.fiber_length[0],
        f64::NAN,
        "fiber length history",
    );
    let toe = out.solution.positions.node(2)[0];
    named(&sim, toe, f64::NAN, "network node positions");
    // Finite, but far beyond where a joint or an endpoint can move a held node.
    named(
        &sim,
        toe,
        1e6,
        "network node positions (a held node beyond its reach)",
    );
    let junction = out.solution.positions.node(1)[0];
    named(&sim, junction, f64::NAN, "predictor path");
}

#[test]
fn a_drive_out_of_range_is_named() {
    let mut sim = stepped();
    stimulate(&mut sim);
    named(&sim, 7.654321, -1.0, "muscle drive");
    named(&sim, 7.654321, 1e9, "muscle drive");
}

/// What a load refuses: a finite number beyond its range, which the full check would find
/// in the simulator it made.
#[test]
fn a_load_holds_every_number_to_its_range() {
    let sim = stepped();
    let mut saved = vec![0.0; Sim::SAVED_LEN];
    sim.save(&mut saved).unwrap();
    // The layout of `Simulator::save`: the iterations at 5, the joint angles from 9.
    // Twice the solver's own limit is a possible count (a cold solve by load increments
    // after a direct one), one more is not.
    let limit = 2 * sim.settings().solver.max_iterations;
    let mut data = saved.clone();
    data[5] = limit as f64;
    assert_eq!(chain().load(&data), Ok(()));
    for (at, bad, field) in [
        (5, limit as f64 + 1.0, "output solver iterations"),
        (9, 4.0, "joint angle"),
    ] {
        let mut data = saved.clone();
        data[at] = bad;
        let mut target = sim;
        assert_eq!(
            target.load(&data),
            Err(Error::StateMismatch { field }),
            "{field}"
        );
    }
    let mut target = chain();
    assert_eq!(target.load(&saved), Ok(()));
}

/// A NaN over an older point of the predictor's path, where it holds the toe (a held node):
/// the extrapolation through it misses the toe, which would have fallen back to the newest
/// equilibrium and changed the answer without a trace; the next step fails as damage
/// instead, and changes nothing.
#[test]
fn a_nan_in_the_path_fails_the_next_step_as_damage() {
    let mut sim = chain();
    sim.set_joint_angle(0, 0.05).unwrap();
    sim.step(0.01).unwrap();
    // The toe where this step left it: after two more steps only the path's oldest point
    // keeps it.
    let toe = sim.outputs().solution.positions.node(2)[0];
    for angle in [0.07, 0.09] {
        sim.set_joint_angle(0, angle).unwrap();
        sim.step(0.01).unwrap();
    }
    let at = occurrences(&sim, toe);
    assert_eq!(at.len(), 1, "{at:?}");
    let mut damaged = overwritten(&sim, at[0], f64::NAN);
    damaged.set_joint_angle(0, 0.11).unwrap();
    let before = damaged.outputs().time;
    assert_eq!(
        damaged.step(0.01).map(|_| ()),
        Err(Error::Damaged {
            field: "predictor path (a point is not finite)"
        })
    );
    assert_eq!(damaged.outputs().time, before);
    // The same step on the intact simulator succeeds.
    sim.set_joint_angle(0, 0.11).unwrap();
    assert!(sim.step(0.01).is_ok());
}

/// The thesis PDM (its strut makes two triangles the solver keeps oriented) in a
/// simulator.
fn pdm() -> Simulator<f64, 8, 8, 2> {
    let (net, joints) = common::pdm();
    Simulator::new(net, &joints, SimulatorSettings::default()).unwrap()
}

/// A NaN over a coordinate of a free node in the path of a network with strut triangles:
/// the step it starts fails as that damage (not as a solve that did not converge, and not
/// recovered from another start).
#[test]
fn a_nan_in_the_path_of_a_strut_network_fails_the_step_as_damage() {
    type Pdm = Simulator<f64, 8, 8, 2>;
    let mut sim = pdm();
    for k in 1..=3 {
        sim.set_joint_angle(0, 0.01 * f64::from(k)).unwrap();
        sim.step(0.01).unwrap();
    }
    sim.set_joint_angle(0, 0.04).unwrap();
    let y = sim.outputs().solution.positions.node(2)[1];
    let base = &sim as *const Pdm as *const u8;
    let mut outcomes = Vec::new();
    for at in common::value_words(&sim, 8) {
        // SAFETY: an aligned read of an `f64`'s bytes inside the simulator's value.
        if unsafe { base.add(at).cast::<u64>().read() } != y.to_bits() {
            continue;
        }
        let mut damaged = sim;
        let p = &mut damaged as *mut Pdm as *mut u8;
        // SAFETY: as above, a write of an `f64` where one lies.
        unsafe { p.add(at).cast::<f64>().write(f64::NAN) };
        outcomes.push(damaged.step(0.01).map(|_| ()));
    }
    assert!(
        outcomes.contains(&Err(Error::Damaged {
            field: "predictor path (a point is not finite)"
        })),
        "{outcomes:?}"
    );
    assert!(
        !outcomes
            .iter()
            .any(|o| matches!(o, Err(e) if !matches!(e, Error::Damaged { .. }))),
        "{outcomes:?}"
    );
}

/// The solves behind the outputs (a `u32`), found by their count after a step of many
/// sub-steps: none, or more than any step may take, is named.
#[test]
fn an_impossible_count_of_solves_is_named() {
    let mut sim = chain_at([0.0, 0.0], 0.01, 0.01, force_velocity(64));
    sim.set_excitation(0, 1.0).unwrap();
    sim.set_joint_angle(0, 0.3).unwrap();
    let solves = sim.step(0.05).unwrap().solves;
    assert!(solves > 4, "{solves}");
    let base = &sim as *const Sim as *const u8;
    let at: Vec<usize> = common::value_words(&sim, 4)
        .into_iter()
        // SAFETY: an aligned read of four bytes inside the simulator's value.
        .filter(|&i| unsafe { base.add(i).cast::<u32>().read() } == solves)
        .collect();
    // Up to twice the sub-step limit is a possible count (a budgeted step's shorter tries).
    for good in [128u32] {
        for &i in &at {
            let mut copy = sim;
            let p = &mut copy as *mut Sim as *mut u8;
            // SAFETY: as below, a write of four bytes where a `u32` may lie.
            unsafe { p.add(i).cast::<u32>().write(good) };
            assert_ne!(
                copy.check_output_numbers().err(),
                Some(Error::Damaged {
                    field: "output solves"
                }),
                "{good}"
            );
        }
    }
    for bad in [0u32, 129] {
        let fields: Vec<_> = at
            .iter()
            .map(|&i| {
                let mut copy = sim;
                let p = &mut copy as *mut Sim as *mut u8;
                // SAFETY: as above, a write of four bytes where a `u32` may lie.
                unsafe { p.add(i).cast::<u32>().write(bad) };
                copy.check_output_numbers().err()
            })
            .collect();
        assert!(
            fields.contains(&Some(Error::Damaged {
                field: "output solves"
            })),
            "{bad}: {fields:?}"
        );
    }
    assert_eq!(sim.check_output_numbers(), Ok(()));
}

/// Every setting and a muscle's initial drive are constants of the model: a changed one
/// (found by a distinctive value) is found by the full check.
#[test]
fn every_setting_and_the_initial_drive_are_constants() {
    let mut settings = force_velocity(16);
    settings.fiber_substeps.max_activation_change = 0.0314159;
    settings.fiber_substeps.max_posture_change = 0.0271828;
    settings.fiber_substeps.max_force_error = 0.00161803;
    let mut sim = chain_at([0.0, 0.0], 0.01, 0.3217, settings);
    sim.set_excitation(0, 0.9).unwrap();
    sim.step(0.01).unwrap();
    for v in [0.0314159, 0.0271828, 0.00161803] {
        named(&sim, v, v * 1.5, "a model constant");
    }
    // The activation the network was built with (the current one has moved on).
    named(&sim, 0.3217, 0.5, "a model constant");
}

/// A held node may move as far as the reach (ten drawn extents) from where it is drawn, a
/// joint's node its joint's half turn along the moment arm more; the full check names a
/// held node beyond that, along either axis.
#[test]
fn a_held_node_beyond_its_reach_is_named() {
    // Drawn off both axes, so that a sum for a difference would show; a moment arm of
    // 1.2 m: half a turn moves the toe 1.2π m, beyond the reach of about 3.1 m.
    let arm = 1.2;
    let mut sim = chain_at([0.1, 0.2], arm, 0.3, SimulatorSettings::default());
    // As `chain_at` draws the toe; the drawn extent is its distance from the origin.
    let toe = 0.1 + 0.224 + 0.081 * 1.05;
    let reach = 10.0 * (toe - 0.1);
    sim.set_joint_angle(0, std::f64::consts::PI).unwrap();
    assert_eq!(sim.check_constants(), Ok(()));
    let beyond = "network node positions (a held node beyond its reach)";
    // The toe itself, where its joint placed it, about its limit: the reach and its
    // joint's travel.
    let at = toe + std::f64::consts::PI * arm;
    let limit = reach + std::f64::consts::PI * arm;
    for (factor, beyond_it) in [(0.95, false), (1.05, true)] {
        let fields = fields_found(&sim, at, toe + factor * limit);
        assert_eq!(
            fields.contains(&Some(beyond)),
            beyond_it,
            "{factor}: {fields:?}"
        );
    }
    held_to_reach(&sim, beyond, reach);
}

/// Asserts that the full check names `beyond` for the origin drawn at (0.1, 0.2) moved 5 %
/// past `reach` along either axis, either way, and not for one moved 5 % short of it.
fn held_to_reach(sim: &Sim, beyond: &str, reach: f64) {
    for (drawn, moved) in [(0.1, 0.95), (0.2, 0.95), (0.1, -0.95), (0.2, -0.95)] {
        let fields = fields_found(sim, drawn, drawn + moved * reach);
        assert!(
            !fields.contains(&Some(beyond)),
            "{drawn} {moved}: {fields:?}"
        );
        let fields = fields_found(sim, drawn, drawn + moved / 0.95 * 1.05 * reach);
        assert!(
            fields.contains(&Some(beyond)),
            "{drawn} {moved}: {fields:?}"
        );
    }
}

/// The posture's last sample (the held nodes at the last step's start) is held to the same
/// reach as the held nodes themselves, along either axis.
#[test]
fn a_posture_sample_beyond_its_reach_is_named() {
    // Drawn off both axes, so that a sum for a difference would show.
    let mut sim = chain_at([0.1, 0.2], 0.01, 0.3, SimulatorSettings::default());
    let reach = 10.0 * (0.224 + 0.081 * 1.05);
    sim.set_joint_angle(0, 0.05).unwrap();
    sim.step(0.01).unwrap();
    assert_eq!(sim.check_constants(), Ok(()));
    let beyond = "posture sample (a held node beyond its reach)";
    held_to_reach(&sim, beyond, reach);
}

/// The output time is checked by every call (`check_integrity`), not only by the full
/// check: a step advances it, and from a negative one would step on with `Ok`.
#[test]
fn every_call_checks_the_time() {
    let sim = stepped();
    let time = sim.outputs().time.high;
    for bad in [-5.0, f64::NAN, 2e9] {
        let at = occurrences(&sim, time);
        assert!(!at.is_empty());
        let found: Vec<_> = at
            .iter()
            .map(|&i| overwritten(&sim, i, bad).check_integrity())
            .collect();
        assert!(
            found.contains(&Err(Error::Damaged {
                field: "output time"
            })),
            "{bad}: {found:?}"
        );
    }
    // The time's low part (where `Time` puts it from its high part) far below zero: the
    // sum is negative.
    use tendon_core::simulator::Time;
    let (high, low) = (
        core::mem::offset_of!(Time<f64>, high),
        core::mem::offset_of!(Time<f64>, low),
    );
    let found: Vec<_> = occurrences(&sim, time)
        .iter()
        .map(|&i| overwritten(&sim, i - high + low, -1.0).check_integrity())
        .collect();
    assert!(
        found.contains(&Err(Error::Damaged {
            field: "output time"
        })),
        "{found:?}"
    );
}
