//! The ECRL transfer after its joints jump, a posture held between the samples the inputs
//! set. Wholly slack (a jump of 1.5 rad that shortens the muscle–tendon unit faster than the
//! fiber can follow): every force is at rounding level, and each step must still balance,
//! re-derived here from the reported positions and forces: each free node's out-of-balance
//! force within 1e-6 of the largest force acting or, where that is smaller, of the muscle's
//! F_max (docs/nonlinear-mode.md); a step wholly slack has every force within the muscle's
//! resolution, `MUSCLE_FLOOR`·ε of its F_max. And a
//! smaller jump followed at 20 ms steps settles as it does at 1 ms steps, without ringing.

mod common;

use common::{built, imbalance, promise};
use tendon_core::equilibrium::MUSCLE_FLOOR;
use tendon_core::network::Law;
use tendon_core::simulator::Simulator;
use tendon_core::Real;

const N: usize = 16;
const E: usize = 24;
const J: usize = 4;

/// The ECRL model at rest in precision `T`, its muscle's index and F_max.
fn ecrl<T: Real>() -> (Simulator<T, N, E, J>, usize, f64) {
    let sim = built::<T, N, E, J>(tendon_builtin::ECRL_TO_TWO_TENDONS);
    let muscle = (0..sim.network().elements().len())
        .find(|&e| sim.is_muscle(e))
        .unwrap();
    let f_max = match &sim.network().elements()[muscle].law {
        Law::Thelen2003Muscle { muscle, .. } => muscle.max_isometric_force.to_f64(),
        _ => unreachable!(),
    };
    (sim, muscle, f_max)
}

/// Steps of `dt` after both ECRL joints jump 0 → `to` rad, the muscle excited at `u` for
/// 20 ms before (f64): each must be accepted and balanced, re-derived from the reported
/// positions and forces; returns how many were wholly slack (every force within the
/// muscle's resolution).
fn balanced_after_a_jump(u: f64, to: f64, dt: f64) -> usize {
    let (mut sim, muscle, f_max) = ecrl::<f64>();
    sim.set_excitation(muscle, u).unwrap();
    sim.step(0.02).unwrap();
    sim.set_joint_angle(0, to).unwrap();
    sim.set_joint_angle(1, to).unwrap();
    let mut slack_steps = 0;
    for k in 0..30 {
        let o = *sim
            .step(dt)
            .unwrap_or_else(|e| panic!("({u}, {to} rad, {dt} s) step {k} refused: {e}"));
        let (worst, largest) = imbalance(sim.network(), &o);
        eprintln!(
            "({u}, {to} rad, {dt} s) step {k}: muscle force {:.3e} N, largest force {largest:.3e} N, out of balance {worst:.3e} N",
            o.solution.force[muscle]
        );
        let promise = promise(largest, f_max);
        assert!(
            o.solution.converged && worst <= 1.01 * promise,
            "({u}, {to} rad, {dt} s) step {k}: reported converged {}, a node out of balance by {worst:.3e} N of {largest:.3e} N",
            o.solution.converged
        );
        if largest <= MUSCLE_FLOOR * f64::EPSILON * f_max {
            slack_steps += 1;
        }
    }
    slack_steps
}

#[test]
fn every_tendon_slack_is_an_equilibrium() {
    // The reproduction is the slack case: without it the test would not test the floor.
    assert!(
        balanced_after_a_jump(0.2, 1.5, 0.005) >= 1,
        "no step was wholly slack"
    );
}

#[test]
fn a_jump_followed_at_half_millisecond_steps_balances() {
    // Each 0.5 ms step cut into 16 sub-steps of 31 µs had a force–velocity stiffness
    // (growing as 1/h) whose rounding put every iterate above the convergence test: both
    // were refused at every step in f64. Sub-steps are now no shorter than
    // `MIN_SUBSTEP` (0.2 ms).
    for (u, to) in [(1.0, 1.0), (0.2, 3.0)] {
        balanced_after_a_jump(u, to, 0.0005);
    }
}

/// The muscle force after each of `n` steps of `dt` once both joints jump 0 → `to` rad,
/// the muscle excited at 0.2 for 200 ms before.
fn after_a_jump(to: f64, dt: f64, n: usize) -> Vec<f64> {
    let (mut sim, muscle, _) = ecrl::<f64>();
    sim.set_excitation(muscle, 0.2).unwrap();
    for _ in 0..10 {
        sim.step(0.02).unwrap();
    }
    sim.set_joint_angle(0, to).unwrap();
    sim.set_joint_angle(1, to).unwrap();
    (0..n)
        .map(|_| sim.step(dt).unwrap().solution.force[muscle])
        .collect()
}

#[test]
fn a_posture_jump_settles_without_ringing() {
    // Held after the jump, the posture is constant: a fiber length obeys a first-order
    // equation and the activation settles monotonically, so the force settles with at
    // most one turn. Followed at 20 ms steps the held nodes move along the quadratic
    // through the samples, which overshoots the jump by an eighth of it mid-way through
    // the next step: one more turn, a step's dip or peak. Followed at 1 ms steps the jump
    // is over after the first millisecond and the path between samples no longer
    // matters: the reference. The held nodes' path through a 20 ms step once fed its own
    // end slope back as the next step's start (a swing that alternated in sign, 2 % of
    // F_max 60 ms on, a dozen turns).
    let (_, _, f_max) = ecrl::<f64>();
    for to in [0.3, -0.3] {
        let coarse = after_a_jump(to, 0.02, 20);
        let fine = after_a_jump(to, 0.001, 400);
        let turns = coarse
            .windows(3)
            .filter(|w| (w[1] - w[0]) * (w[2] - w[1]) < 0.0)
            .count();
        let off = |from: usize| {
            (from..20)
                .map(|k| (coarse[k] - fine[20 * k + 19]).abs() / f_max)
                .fold(0.0f64, f64::max)
        };
        let (first, settled) = (off(0), off(9));
        eprintln!(
            "jump to {to} rad: the force turned {turns} times at 20 ms steps; off the 1 ms steps by at most {first:.1e} of F_max, {settled:.1e} from 200 ms on"
        );
        assert!(
            turns <= 2,
            "{to}: the force turned {turns} times: {coarse:?}"
        );
        assert!(
            settled <= 2e-3,
            "{to}: {settled:.2e} of F_max from 200 ms on"
        );
    }
}

/// Steps of `dt` refused out of 30 after both ECRL joints jump 0 → `to` rad, the muscle
/// excited at `u` for 20 ms before, in precision `T`.
fn refusals<T: Real>(u: f64, to: f64, dt: f64) -> usize {
    let (mut sim, muscle, _) = ecrl::<T>();
    sim.set_excitation(muscle, T::from_f64(u)).unwrap();
    sim.step(T::from_f64(0.02)).unwrap();
    sim.set_joint_angle(0, T::from_f64(to)).unwrap();
    sim.set_joint_angle(1, T::from_f64(to)).unwrap();
    (0..30)
        .filter(|_| sim.step(T::from_f64(dt)).is_err())
        .count()
}

#[test]
fn joint_jumps_are_followed_in_both_precisions() {
    // Jumps of both joints from −2 to 3 rad within 0.2 to 20 ms, weakly and fully excited:
    // the tendons go slack and taut again, the forces near a muscle's resolution. A trial
    // of the single build found every step refused at (0.2, 1.5 rad, 2 ms), (1, 1 rad,
    // 2 ms), (0.6, 2 rad, 2 and 5 ms) and (0.01, 1.5 rad, 5 and 10 ms), every force under
    // 1 N and the residual under what the muscle resolves; at 0.2 to 1 ms steps, cut into
    // sub-steps shorter than `MIN_SUBSTEP`, 37 of 225 jumps were refused at every step.
    for u in [0.01, 0.2, 0.6, 1.0] {
        for to in [-2.0, -1.0, 1.0, 1.5, 2.0, 3.0] {
            for dt in [0.0002, 0.0005, 0.001, 0.002, 0.005, 0.01, 0.02] {
                let (f64s, f32s) = (refusals::<f64>(u, to, dt), refusals::<f32>(u, to, dt));
                assert!(
                    f64s == 0 && f32s == 0,
                    "excitation {u}, jump to {to} rad, {dt} s steps: {f64s} steps refused in f64, {f32s} in f32"
                );
            }
        }
    }
}

#[test]
fn a_jump_within_a_short_step_does_not_swing_the_next_long_one() {
    // The held nodes follow the quadratic through the last samples, whose start slope is the
    // last step's move over that step: a joint of the human PDM that jumped 0.4 rad within
    // 0.2 ms swung 10 rad away mid-way through the 20 ms step after (a start slope 100 times
    // the jump), the implant flipped, and that step was refused at every try. A step more
    // than twice the last now starts from rest, as the fibers' BDF2 does.
    let mut sim = built::<f64, N, E, J>(tendon_builtin::HUMAN_PDM);
    let muscle = (0..sim.network().elements().len())
        .find(|&e| sim.is_muscle(e))
        .unwrap();
    sim.set_excitation(muscle, 0.5).unwrap();
    sim.step(0.02).unwrap();
    let little = sim.joint_count() - 1;
    sim.set_joint_angle(little, -0.4).unwrap();
    sim.step(0.0002).unwrap();
    for k in 0..5 {
        let o = *sim
            .step(0.02)
            .unwrap_or_else(|e| panic!("20 ms step {k} after the jump refused: {e}"));
        let (worst, largest) = imbalance(sim.network(), &o);
        assert!(
            o.solution.converged && worst <= 1.01e-6 * largest,
            "step {k}: a node out of balance by {worst:.3e} N of {largest:.3e} N"
        );
    }
}

#[test]
fn reading_the_outputs_between_steps_changes_nothing() {
    // A refresh (what an FMU does when its outputs are read after an input change) solves
    // the equilibrium at the new inputs and publishes it. The next step used to take the
    // slack flags it compares with to decide whether to restart its path from those
    // outputs, the refresh's: across the thesis PDM's slack tendons and the human PDM's
    // jumps the two runs then differed in the last bits, and a step at the edge of refusal
    // could go either way. Two runs, one reading after every input change: the same bits.
    for model in [tendon_builtin::THESIS_PDM, tendon_builtin::HUMAN_PDM] {
        let (mut plain, mut read) = (built::<f64, N, E, J>(model), built::<f64, N, E, J>(model));
        let muscle = (0..plain.network().elements().len()).find(|&e| plain.is_muscle(e));
        for sim in [&mut plain, &mut read] {
            if let Some(m) = muscle {
                sim.set_excitation(m, 0.5).unwrap();
            }
        }
        let last = plain.joint_count() - 1;
        for k in 0..61 {
            // 0 → 30° and back in 1° steps, with a 0.4 rad jump up and back on the way.
            let degrees = if k <= 30 { k } else { 60 - k } as f64;
            let jump = if (20..25).contains(&k) { 0.4 } else { 0.0 };
            for (i, sim) in [&mut plain, &mut read].into_iter().enumerate() {
                sim.set_joint_angle(0, degrees.to_radians()).unwrap();
                sim.set_joint_angle(last, jump).unwrap();
                if i == 1 {
                    sim.refresh().unwrap();
                }
                sim.step(0.02).unwrap();
            }
            let (a, b) = (plain.outputs().solution, read.outputs().solution);
            let elements = plain.network().elements().len();
            for e in 0..elements {
                assert_eq!(
                    a.force[e].to_bits(),
                    b.force[e].to_bits(),
                    "model {model}, posture {k}, element {e}: {} N against {} N read between",
                    a.force[e],
                    b.force[e]
                );
            }
        }
    }
}
