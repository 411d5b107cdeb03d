//! Random walks of the built-in models with muscles: the excitations set afresh now and then,
//! each joint drifting and now and then jumping anywhere in −1 to 1.5 rad, and each step's
//! length drawn from 0.2 to 50 ms. A posture a slow approach reaches must be reached: every
//! step is accepted, in f64 and f32, and in f64 balanced, re-derived from the reported
//! positions and forces (each free node within 1e-6 of the largest force acting, or of the
//! strongest muscle's F_max where that is larger). Before the held nodes' path through a step
//! started from rest after a much shorter step, 20 such walks of 200 steps had 48 of the
//! human PDM's 4 000 steps refused in f64 and 70 in f32 (its implant flipped), and 3 of the
//! human coupled model's (a muscle shorter than its tendon's slack length): 8 of the 9
//! postures checked were reached by 50 small steps to them, and no walk at a fixed step
//! length had a refusal.

mod common;

use common::{built, imbalance, promise};
use tendon_core::network::Law;
use tendon_core::simulator::Simulator;
use tendon_core::Real;

const N: usize = 16;
const E: usize = 24;
const J: usize = 4;

/// The joints' jumps of the walks in both precisions, rad.
const PHYSIOLOGICAL: [f64; 2] = [-1.0, 1.5];

/// xorshift64: the walks' own generator, so they are the same on every machine.
struct Walk(u64);

impl Walk {
    /// Uniform in [0, 1).
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Built-in model `model` at rest in precision `T`, its muscles and the strongest F_max.
fn model<T: Real>(index: u32) -> (Simulator<T, N, E, J>, Vec<usize>, f64) {
    let sim = built::<T, N, E, J>(index);
    let muscles: Vec<usize> = (0..sim.network().elements().len())
        .filter(|&e| sim.is_muscle(e))
        .collect();
    let f_max = sim
        .network()
        .elements()
        .iter()
        .filter_map(|e| match &e.law {
            Law::Thelen2003Muscle { muscle, .. } => Some(muscle.max_isometric_force.to_f64()),
            _ => None,
        })
        .fold(0.0, f64::max);
    (sim, muscles, f_max)
}

/// `steps` steps of walk `seed` on built-in `index` in precision `T`, the joints jumping
/// anywhere in `reach` (rad): panics at a refused step, or (f64) at one out of balance.
fn walk<T: Real>(index: u32, seed: u64, steps: usize, reach: [f64; 2]) {
    let (mut sim, muscles, f_max) = model::<T>(index);
    let mut w = Walk(seed);
    let mut angles = vec![0.0; sim.joint_count()];
    for k in 0..steps {
        for &m in &muscles {
            if w.next() < 0.2 {
                sim.set_excitation(m, T::from_f64(0.01 + 0.99 * w.next()))
                    .unwrap();
            }
        }
        for (j, a) in angles.iter_mut().enumerate() {
            *a = if w.next() < 0.1 {
                reach[0] + (reach[1] - reach[0]) * w.next()
            } else {
                *a + 0.02 * (w.next() - 0.5)
            };
            sim.set_joint_angle(j, T::from_f64(*a)).unwrap();
        }
        let dt = [0.0002, 0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05][(w.next() * 8.0) as usize];
        let o = *sim.step(T::from_f64(dt)).unwrap_or_else(|e| {
            panic!("model {index}, walk {seed}, step {k} ({dt} s, joints at {angles:.3?}): {e}")
        });
        if T::EPSILON.to_f64() < 1e-10 {
            let (worst, largest) = imbalance(sim.network(), &o);
            let promise = promise(largest, f_max);
            assert!(
                o.solution.converged && worst <= 1.01 * promise,
                "model {index}, walk {seed}, step {k}: a node out of balance by {worst:.3e} N of {largest:.3e} N"
            );
        }
    }
}

#[test]
fn random_walks_are_followed_in_both_precisions() {
    for index in [
        tendon_builtin::ECRL_TO_TWO_TENDONS,
        tendon_builtin::HUMAN_COUPLED,
        tendon_builtin::HUMAN_PDM,
    ] {
        for seed in 1..=8u64 {
            walk::<f64>(index, seed * 7919, 200, PHYSIOLOGICAL);
            walk::<f32>(index, seed * 7919, 200, PHYSIOLOGICAL);
        }
    }
}

#[test]
fn the_human_pdm_follows_jumps_towards_half_a_turn() {
    // Joints jumping anywhere in ±3.1 rad leave every element of the implant slack or at
    // its slack length at times, its forces 1e-11 to 1e-4 N and Newton stalled with a
    // residual as large: an unloaded network, balanced within 1e-6 of the muscle's F_max.
    // Before that test 2 of these 4 000 steps were refused (in f64; in f32 the struts'
    // rounding still refuses some: docs/muscle-and-simulator.md).
    for seed in 1..=20u64 {
        walk::<f64>(tendon_builtin::HUMAN_PDM, seed * 7919, 200, [-3.1, 3.1]);
    }
}

#[test]
fn the_human_pdm_follows_its_joints_jumping_between_extremes_at_every_step() {
    // Every 20 ms each joint jumps to −3 or +3 rad and the excitation is drawn afresh (an
    // LCG, as a new user's trial drew them): the implant floats unloaded at times, its
    // Newton still creeping among kinks when the 100 iterations are spent; 3 of these 300
    // steps were refused so. Each must be accepted and balanced (f64).
    let (mut sim, muscles, f_max) = model::<f64>(tendon_builtin::HUMAN_PDM);
    assert_eq!(sim.settings().solver.max_iterations, 100);
    let mut state = 12345u64;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for k in 0..300 {
        for j in 0..sim.joint_count() {
            let angle = if next() < 0.5 { -3.0 } else { 3.0 };
            sim.set_joint_angle(j, angle).unwrap();
        }
        let u = next();
        for &m in &muscles {
            sim.set_excitation(m, u).unwrap();
        }
        let o = *sim
            .step(0.02)
            .unwrap_or_else(|e| panic!("step {k} refused: {e}"));
        let (worst, largest) = imbalance(sim.network(), &o);
        let promise = promise(largest, f_max);
        assert!(
            o.solution.converged && worst <= 1.01 * promise,
            "step {k}: a node out of balance by {worst:.3e} N of {largest:.3e} N"
        );
    }
}
