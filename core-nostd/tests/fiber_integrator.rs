//! The fiber integrator (`muscle::fiber_step`, `Simulator::step`'s sub-steps) against the
//! same simulator converged in its step (Richardson: a reference at a step 64× finer, one
//! BDF2 step each, whose own error is far below the differences tested): the order of one
//! BDF2 step per call, the accuracy of the sub-stepped 20 ms period, held and moving, in a
//! network where the muscle's tendon is a network element; the worst case in solves; a
//! fiber that stays put when nothing moves. The comparison with OpenSim's forward
//! dynamics is `tests/tests/thelen_opensim.rs`.

use tendon_core::muscle::fiber_step::{FiberSubsteps, MAX_SUBSTEPS, MIN_SUBSTEP};
use tendon_core::muscle::thelen2003::Thelen2003;
use tendon_core::network::Network;
use tendon_core::posture::{Action, Joint};
use tendon_core::simulator::{Simulator, SimulatorSettings};
use tendon_core::Error;

type Sim = Simulator<f64, 4, 4, 2>;

// ECRL (Holzbaur et al. 2005): F_max 304.9 N, l_opt 8.1 cm, tendon slack 22.4 cm.
const FMAX: f64 = 304.9;
const LOPT: f64 = 0.081;
const LTS: f64 = 0.224;
const T_END: f64 = 0.2;

/// Fibers from a fixed origin to a free junction, a Thelen tendon (a network element) from
/// the junction to a toe that a joint moves along +x, the sub-steps as `substeps` says,
/// activation 0.05 driven at 0.9.
fn chain_in(substeps: FiberSubsteps<f64>) -> Sim {
    let m = Thelen2003::new(FMAX, LOPT, LTS, 0.0).unwrap();
    let mut net = Network::<f64, 4, 4>::new();
    let origin = net.add_node(0.0, 0.0, true).unwrap();
    let junction = net.add_node(LOPT, 0.0, false).unwrap();
    let toe = net.add_node(LTS * 1.01 + LOPT, 0.0, true).unwrap();
    net.add_muscle(origin, junction, m, 0.05, false).unwrap();
    net.add_thelen_tendon(junction, toe, FMAX, LTS).unwrap();
    let joint = Joint::new(&net, toe, [1.0, 0.0], 0.01, Action::Extensor).unwrap();
    let settings = SimulatorSettings {
        fiber_substeps: substeps,
        ..SimulatorSettings::default()
    };
    let mut sim = Sim::new(net, &[joint], settings).unwrap();
    sim.set_excitation(0, 0.9).unwrap();
    sim
}

/// At most `max_count` solves a step, the other limits the defaults.
fn budget(max_count: u32) -> FiberSubsteps<f64> {
    FiberSubsteps {
        max_count,
        ..FiberSubsteps::default()
    }
}

/// One BDF2 step per call, whatever changes (limits that never ask for more).
fn plain_bdf2() -> FiberSubsteps<f64> {
    FiberSubsteps {
        max_count: 1,
        max_activation_change: 1e9,
        max_posture_change: 1e9,
        ..FiberSubsteps::default()
    }
}

/// The muscle's force at every multiple of 20 ms up to [`T_END`], stepped at `dt`, the toe
/// moved by `motion(t)` (m along x, through the joint angle at 1 cm moment arm), and the
/// most solves any step took.
fn run(substeps: FiberSubsteps<f64>, dt: f64, motion: &dyn Fn(f64) -> f64) -> (Vec<f64>, u32) {
    let mut sim = chain_in(substeps);
    let steps = (T_END / dt).round() as usize;
    let every = (0.02 / dt).round() as usize;
    let (mut forces, mut most) = (Vec::new(), 0);
    for k in 1..=steps {
        sim.set_joint_angle(0, motion(k as f64 * dt) / 0.01)
            .unwrap();
        let o = sim.step(dt).unwrap();
        most = most.max(o.solves);
        if k % every == 0 {
            forces.push(o.solution.force[0]);
        }
    }
    (forces, most)
}

fn worst(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / FMAX
}

fn held(_: f64) -> f64 {
    0.0
}

/// A stretch of 5 mm at 2.5 Hz from rest: `5 mm · (1 − cos 2π·2.5 t)/2`.
fn moving(t: f64) -> f64 {
    0.0025 * (1.0 - (2.0 * std::f64::consts::PI * 2.5 * t).cos())
}

/// One BDF2 step per call is second order: halving the step quarters the difference from
/// the converged reference (observed order above 1.8 from 4 to 2 to 1 ms), held and moving.
#[test]
fn one_bdf2_step_per_call_converges_at_second_order() {
    for motion in [&held as &dyn Fn(f64) -> f64, &moving] {
        let reference = run(plain_bdf2(), 1e-3 / 64.0, motion).0;
        let e: Vec<f64> = [4e-3, 2e-3, 1e-3]
            .iter()
            .map(|&dt| worst(&run(plain_bdf2(), dt, motion).0, &reference))
            .collect();
        let orders = [(e[0] / e[1]).log2(), (e[1] / e[2]).log2()];
        eprintln!("one BDF2 step: worst error {e:.2?} at 4, 2, 1 ms, orders {orders:.2?}");
        assert!(
            orders.iter().all(|&p| p > 1.8 && p < 2.6),
            "orders {orders:?} ({e:?})"
        );
    }
}

/// At a stimulator's 20 ms period the sub-steps keep the force within 5e-3 of F_max of the
/// converged reference, held and moving, where one BDF2 step per period is off by more
/// than 5e-2; no step takes more solves than allowed, and 1 ms steps are one solve each
/// once the transient has passed.
#[test]
fn sub_steps_make_a_20_ms_period_accurate_within_its_budget_of_solves() {
    for motion in [&held as &dyn Fn(f64) -> f64, &moving] {
        let reference = run(plain_bdf2(), 1e-3 / 64.0, motion).0;
        let (cut, most) = run(budget(16), 0.02, motion);
        let (one, one_most) = run(budget(1), 0.02, motion);
        let (bdf2, _) = run(plain_bdf2(), 0.02, motion);
        let e_cut = worst(&cut, &reference);
        let (e_one, e_bdf2) = (worst(&one, &reference), worst(&bdf2, &reference));
        eprintln!("20 ms: sub-stepped {e_cut:.2e} ({most} solves at most); one solve a step {e_one:.2e} (backward Euler where the budget cuts the steps short), {e_bdf2:.2e} (BDF2 throughout)");
        assert!(e_cut < 5e-3, "sub-stepped: {e_cut:.2e}");
        assert!(
            e_one > 2e-2 && e_one < 0.8 * e_bdf2,
            "one solve: {e_one:.2e} vs {e_bdf2:.2e}"
        );
        assert!(most <= 16 && most > 4, "{most} solves");
        assert_eq!(one_most, 1);
        for cap in [2, 5] {
            let (_, m) = run(budget(cap), 0.02, motion);
            assert!(m <= cap && m >= cap - 1, "cap {cap}: {m} solves");
        }
    }
}

/// Nothing changing — excitation equal to activation, the toe held — the fiber stays at
/// its isometric equilibrium (to the solver's rounding), in one solve a step, at any step
/// size.
#[test]
fn a_muscle_at_rest_stays_exactly_where_it_is_in_one_solve() {
    let mut sim = chain_in(budget(16));
    sim.set_excitation(0, 0.05).unwrap();
    let start = sim.outputs().solution.fiber_length[0];
    for (k, dt) in [0.02, 0.02, 0.001, 0.05, 0.02].iter().enumerate() {
        let o = sim.step(*dt).unwrap();
        let moved = (o.solution.fiber_length[0] - start).abs();
        assert!(moved <= 1e-13 * LOPT, "step {k}: moved {moved:e} m");
        assert_eq!(o.solves, 1, "step {k}");
    }
}

/// The sub-step count's limits, in closed form: the activation change over 0.05, the
/// largest move over 0.01 optimal lengths, the growth over 2× the last sub-step (while
/// something drives the fibers), and the cap.
#[test]
fn the_sub_step_count_follows_each_limit() {
    let s = FiberSubsteps::<f64>::default();
    let rest = 0.0;
    assert_eq!(s.count(0.0, 0.0, 0.1, 0.02, rest).0, 1);
    assert_eq!(s.count(0.05, 0.0, 0.1, 0.02, rest).0, 1);
    assert_eq!(s.count(0.23, 0.0, 0.1, 0.02, rest).0, 5);
    assert_eq!(s.count(0.25, 0.0, 0.1, 0.02, rest).0, 5);
    assert_eq!(s.count(0.251, 0.0, 0.1, 0.02, rest).0, 6);
    assert_eq!(s.count(0.0, 0.0035, 0.1, 0.02, rest).0, 4);
    assert_eq!(s.count(0.0, 0.0034, 0.05, 0.02, rest).0, 7);
    // After sub-steps of 2 ms a 20 ms step is cut into 5 (4 ms each, twice the last) while
    // something drives the fibers; at rest it is one.
    let a = 0.001;
    assert_eq!(s.count(a, 0.0, 0.1, 0.02, 0.0021).0, 5);
    assert_eq!(s.count(0.0, 1e-6, 0.1, 0.02, 0.0021).0, 5);
    assert_eq!(s.count(0.0, 0.0, 0.1, 0.02, 0.0021).0, 1);
    assert_eq!(s.count(a, 0.0, 0.1, 0.02, 0.01).0, 1);
    assert_eq!(s.count(a, 0.0, 0.1, 0.02, 0.0099).0, 2);
    assert_eq!(s.count(a, 0.0, 0.1, 0.02, -1.0).0, 1);
    assert_eq!(s.count(3.0, 0.0, 0.1, 0.02, rest).0, 16);
    let capped = FiberSubsteps { max_count: 3, ..s };
    assert_eq!(capped.count(0.23, 0.0, 0.1, 0.02, rest), (3, false));
    assert_eq!(capped.count(0.15, 0.0, 0.1, 0.02, rest), (3, true));
    assert_eq!(s.count(0.23, 0.0, 0.1, 0.02, rest), (5, true));
    assert_eq!(s.count(3.0, 0.0, 0.1, 0.02, rest), (16, false));
    // No sub-step shorter than MIN_SUBSTEP (0.2 ms): a 1 ms step is cut into 5 at most,
    // one of 0.4 ms into exactly 2 (a binary multiple), one of 0.2 ms or less not at all.
    assert_eq!(MIN_SUBSTEP, 2e-4);
    assert_eq!(s.most(0.02), 16);
    assert_eq!(s.most(1e-3), 5);
    assert_eq!(s.most(4e-4), 2);
    assert_eq!(s.most(3.9e-4), 1);
    assert_eq!(s.most(2e-4), 1);
    assert_eq!(s.most(1e-5), 1);
    assert_eq!(s.count(3.0, 0.0, 0.1, 1e-3, rest), (5, false));
    assert_eq!(s.count(0.2, 0.0, 0.1, 1e-3, rest), (4, true));
    assert_eq!(s.count(3.0, 0.0, 0.1, 1e-4, rest), (1, false));
    assert_eq!(FiberSubsteps { max_count: 3, ..s }.most(1e-3), 3);
    let coarse = FiberSubsteps {
        max_activation_change: 0.1,
        max_posture_change: 0.05,
        ..s
    };
    assert_eq!(coarse.count(0.23, 0.0, 0.1, 0.02, rest).0, 3);
    assert_eq!(coarse.count(0.0, 0.0035, 0.1, 0.02, rest).0, 1);
    assert_eq!(coarse.count(0.0, 0.0051, 0.1, 0.02, rest).0, 2);
    // At a limit exactly (binary fractions): that many sub-steps, not one more.
    let exact = FiberSubsteps {
        max_activation_change: 0.125,
        max_posture_change: 0.5,
        ..s
    };
    assert_eq!(exact.count(0.25, 0.0, 0.25, 0.02, rest).0, 2);
    assert_eq!(exact.count(0.0, 0.25, 0.25, 0.02, rest).0, 2);
    assert_eq!(exact.count(0.0, 0.25, 0.25, 4.0, 1.0).0, 2);
}

/// Every sub-step setting is refused beyond its range by name, and a simulator is not
/// built with it.
#[test]
fn sub_step_settings_are_refused_beyond_their_ranges() {
    let s = FiberSubsteps::<f64>::default();
    assert_eq!(s.validate(), Ok(()));
    for max_count in [1, MAX_SUBSTEPS] {
        assert_eq!(FiberSubsteps { max_count, ..s }.validate(), Ok(()));
    }
    let refused = |bad: FiberSubsteps<f64>, name: &str| match bad.validate() {
        Err(Error::OutOfRange { field, .. }) | Err(Error::NotFinite { field, .. }) => {
            assert_eq!(field, name, "{bad:?}")
        }
        other => panic!("{bad:?}: {other:?}"),
    };
    for max_count in [0, MAX_SUBSTEPS + 1, u32::MAX] {
        refused(FiberSubsteps { max_count, ..s }, "max_fiber_substeps");
    }
    for v in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        refused(
            FiberSubsteps {
                max_activation_change: v,
                ..s
            },
            "max_activation_change",
        );
        refused(
            FiberSubsteps {
                max_posture_change: v,
                ..s
            },
            "max_posture_change",
        );
        refused(
            FiberSubsteps {
                max_force_error: v,
                ..s
            },
            "max_force_error",
        );
    }
    let m = Thelen2003::new(FMAX, LOPT, LTS, 0.0).unwrap();
    let mut net = Network::<f64, 4, 4>::new();
    let o = net.add_node(0.0, 0.0, true).unwrap();
    let i = net.add_node(LTS + LOPT, 0.0, true).unwrap();
    net.add_muscle(o, i, m, 0.05, true).unwrap();
    let mut settings = SimulatorSettings::default();
    settings.fiber_substeps.max_count = 0;
    assert!(matches!(
        Sim::new(net, &[], settings),
        Err(Error::OutOfRange {
            field: "max_fiber_substeps",
            ..
        })
    ));
}

/// The schedule of tries, pinned: with the limits out of the way and a tolerance no step
/// meets, the step after the first (which, from rest, has no history to estimate its error
/// from) is taken in 1, 2, 4 and 8 sub-steps — 15 solves — while the next try would pass
/// the budget; a budget of 15 allows the same, one of 14 stops after 1 + 2 + 4.
#[test]
fn finer_tries_double_the_sub_steps_within_the_budget() {
    for (max_count, second) in [(16, 15), (15, 15), (14, 7), (3, 3), (2, 1)] {
        let mut sim = chain_in(FiberSubsteps {
            max_count,
            max_activation_change: 1e9,
            max_posture_change: 1e9,
            max_force_error: 1e-12,
        });
        assert_eq!(sim.step(0.02).unwrap().solves, 1, "budget {max_count}");
        assert_eq!(sim.step(0.02).unwrap().solves, second, "budget {max_count}");
    }
}

/// The posture limit, pinned: the toe moved 3 mm a step (its joint's 1 cm arm turned by
/// 0.3 rad), the muscle at rest and no error estimate asking for more, makes every step
/// 4 sub-steps (3 mm over 0.01 of l_opt = 0.81 mm is 3.7); 0.5 mm a step, one once the
/// sub-steps have grown back.
#[test]
fn a_moving_posture_is_cut_by_the_distance_its_held_nodes_move() {
    let mut sim = chain_in(FiberSubsteps {
        max_count: 64,
        max_activation_change: 1e9,
        max_force_error: 1e9,
        ..FiberSubsteps::default()
    });
    sim.set_excitation(0, 0.05).unwrap();
    for k in 1..=5 {
        sim.set_joint_angle(0, 0.3 * k as f64).unwrap();
        assert_eq!(sim.step(0.02).unwrap().solves, 4, "step {k}");
    }
    // 0.5 mm a step: the growth limit takes the sub-steps from 5 to 10 to 20 ms.
    for (k, solves) in [(1, 2), (2, 1), (3, 1)] {
        sim.set_joint_angle(0, 1.5 + 0.05 * k as f64).unwrap();
        assert_eq!(sim.step(0.02).unwrap().solves, solves, "0.5 mm, step {k}");
    }
}

/// A simulator like [`chain_in`]'s with the default sub-steps and a work budget of
/// `max_work` units; `Err` when its initial equilibrium needs more.
fn budgeted(max_work: u32) -> Result<Sim, Error> {
    let sim = chain_in(FiberSubsteps::default());
    let mut settings = *sim.settings();
    settings.solver.max_work = max_work;
    let net = *sim.network();
    let joint = Joint::new(&net, 2, [1.0, 0.0], 0.01, Action::Extensor).unwrap();
    let mut sim = Sim::new(net, &[joint], settings)?;
    sim.set_excitation(0, 0.9).unwrap();
    Ok(sim)
}

/// A step spends at most its work budget (`solver.max_work`), all its tries together:
/// through the transient of the 20 ms period, held and moving, every step's work is within
/// the budget; a step that finds the budget spent is refused with `WorkSpent`, the
/// simulator unchanged (its snapshot and outputs as before). A budget that lets every step
/// through buys accuracy with its work: the force is never further from the converged
/// reference than one solve a step; one that pays for all the tries leaves the trajectory
/// the unbudgeted one's bit for bit.
#[test]
fn a_step_spends_at_most_its_work_budget() {
    for motion in [&held as &dyn Fn(f64) -> f64, &moving] {
        let (mut free, mut most) = (budgeted(u32::MAX).unwrap(), 0);
        // The initial equilibrium spends from a budget of its own.
        let start = free.outputs().work;
        assert!(start > 1 && start <= free.outputs().solution.work);
        assert_eq!(
            budgeted(start - 1).err(),
            Some(Error::WorkSpent { budget: start - 1 })
        );
        let mut trajectory = Vec::new();
        for k in 1..=10 {
            free.set_joint_angle(0, motion(k as f64 * 0.02) / 0.01)
                .unwrap();
            let o = free.step(0.02).unwrap();
            most = most.max(o.work);
            trajectory.push(o.solution.force[0].to_bits());
        }
        assert!(most > 3 * 4, "the unbudgeted steps spent at most {most}");
        eprintln!("initial equilibrium: {start} units; the unbudgeted steps at most {most}");
        let reference = run(plain_bdf2(), 1e-3 / 64.0, motion).0;
        let one_solve = worst(&run(budget(1), 0.02, motion).0, &reference);
        for b in [start, 2 * start, 4 * start, most / 2, most, 4 * most] {
            let (mut sim, mut refused, mut forces) = (budgeted(b).unwrap(), 0, Vec::new());
            for k in 1..=10 {
                sim.set_joint_angle(0, motion(k as f64 * 0.02) / 0.01)
                    .unwrap();
                let mut before = vec![0u8; Sim::SNAPSHOT_LEN];
                sim.snapshot(&mut before).unwrap();
                let outputs = *sim.outputs();
                match sim.step(0.02) {
                    Ok(o) => {
                        assert!(o.work <= b, "budget {b}: {o:?}");
                        forces.push(o.solution.force[0].to_bits());
                    }
                    Err(e) => {
                        assert_eq!(e, Error::WorkSpent { budget: b });
                        let mut after = vec![0u8; Sim::SNAPSHOT_LEN];
                        sim.snapshot(&mut after).unwrap();
                        assert!(
                            before == after,
                            "budget {b}: a refused step changed the state"
                        );
                        assert_eq!(format!("{outputs:?}"), format!("{:?}", sim.outputs()));
                        refused += 1;
                    }
                }
            }
            if b == 4 * most {
                assert_eq!(forces, trajectory, "budget {b}");
            }
            if refused == 0 {
                let f: Vec<f64> = forces.iter().map(|&b| f64::from_bits(b)).collect();
                let e = worst(&f, &reference);
                eprintln!(
                    "budget {b}: force within {e:.2e} of F_max (one solve a step: {one_solve:.2e})"
                );
                assert!(
                    e <= one_solve * (1.0 + 1e-9),
                    "budget {b}: {e:.2e} against {one_solve:.2e}"
                );
            } else {
                eprintln!("budget {b}: {refused} of 10 steps refused");
            }
            assert!(b > start || refused > 0, "budget {b}");
        }
    }
}

/// From one state, a step is accepted at every budget from the least that accepts it on
/// (a larger budget completes the same tries and perhaps more), and its result depends on
/// the state alone: a simulator that loaded the state, or refreshed its outputs before,
/// gives the same step bit for bit at every budget.
#[test]
fn a_larger_budget_never_refuses_what_a_smaller_one_accepts() {
    let mut free = budgeted(u32::MAX).unwrap();
    for k in 1..=3 {
        free.set_joint_angle(0, moving(k as f64 * 0.02) / 0.01)
            .unwrap();
        free.step(0.02).unwrap();
    }
    let mut state = vec![0u8; Sim::SNAPSHOT_LEN];
    free.snapshot(&mut state).unwrap();
    free.set_joint_angle(0, moving(0.08) / 0.01).unwrap();
    let unbudgeted = free.step(0.02).unwrap().solution.force[0];
    let (mut accepted_from, mut last) = (None, None);
    for b in 9..=400 {
        let mut results = Vec::new();
        for refresh in [false, true] {
            let mut sim = budgeted(u32::MAX).unwrap();
            sim.restore(&state).unwrap();
            if refresh {
                sim.refresh().unwrap();
            }
            sim.set_max_work(b).unwrap();
            sim.set_joint_angle(0, moving(0.08) / 0.01).unwrap();
            results.push(sim.step(0.02).map(|o| o.solution.force[0].to_bits()));
        }
        assert_eq!(
            results[0], results[1],
            "budget {b}: a refresh before changed the step"
        );
        match results[0] {
            Ok(f) => {
                accepted_from.get_or_insert(b);
                last = Some(f);
            }
            Err(e) => {
                assert_eq!(e, Error::WorkSpent { budget: b });
                assert!(
                    accepted_from.is_none(),
                    "budget {b} refused, a smaller one accepted"
                );
            }
        }
    }
    assert!(accepted_from.is_some());
    assert_eq!(
        last,
        Some(unbudgeted.to_bits()),
        "400 units: the unbudgeted step"
    );
}

/// The budget is an input: `set_max_work` takes effect from the next call and refuses 0 by
/// name, the budget unchanged.
#[test]
fn the_work_budget_is_set_between_calls_and_zero_is_refused() {
    let mut sim = chain_in(FiberSubsteps::default());
    assert_eq!(sim.settings().solver.max_work, u32::MAX);
    sim.set_max_work(1).unwrap();
    assert_eq!(sim.settings().solver.max_work, 1);
    assert_eq!(sim.step(0.02).err(), Some(Error::WorkSpent { budget: 1 }));
    assert!(matches!(
        sim.set_max_work(0),
        Err(Error::OutOfRange {
            field: "solver.max_work",
            ..
        })
    ));
    assert_eq!(sim.settings().solver.max_work, 1);
    sim.set_max_work(500).unwrap();
    assert!(sim.step(0.02).unwrap().work <= 500);
}
