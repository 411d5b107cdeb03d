//! The sign of a joint torque: positive in the joint's own action while a taut tendon pulls
//! its node back against the joint's line of motion (core-nostd/src/posture.rs). The node
//! moves along a fixed line, so a joint turned far enough takes it past that: on a 5° grid
//! of two angles over ±π (the even joints at one, the odd at the other), each posture
//! balanced from the drawn one, the thesis PDM's torques are ≥ 0 within 100° of the drawn
//! posture and negative somewhere beyond, and the ECRL transfer's and the human PDM's
//! nowhere negative. The sign is read off the balanced state, not compared with a stored
//! answer.

mod common;

use common::built;

const N: usize = 16;
const E: usize = 24;
const J: usize = 4;

/// Over the grid: the smallest max(|θ₁|, |θ₂|) at which some torque of built-in `index`
/// is below −1e-9 N·m (`None`: nowhere), and how many postures balanced.
fn first_negative_torque(index: u32) -> (Option<f64>, usize) {
    let base = built::<f64, N, E, J>(index);
    let (mut first, mut balanced) = (None::<f64>, 0);
    let step = 5f64.to_radians();
    for a in -36..=36 {
        for b in -36..=36 {
            // Just inside ±π, where the joints are accepted.
            let (ta, tb) = (0.999 * step * a as f64, 0.999 * step * b as f64);
            let mut sim = base;
            for j in 0..sim.joint_count() {
                sim.set_joint_angle(j, if j % 2 == 0 { ta } else { tb })
                    .unwrap();
            }
            let joints = sim.joint_count();
            let Ok(o) = sim.refresh() else { continue };
            balanced += 1;
            if o.joint_torque[..joints].iter().any(|&t| t < -1e-9) {
                let reach = ta.abs().max(tb.abs());
                first = Some(first.map_or(reach, |f| f.min(reach)));
            }
        }
    }
    (first, balanced)
}

#[test]
fn a_taut_tendon_turns_its_joint_in_the_joint_s_own_action_within_its_range() {
    let (first, balanced) = first_negative_torque(tendon_builtin::THESIS_PDM);
    assert!(balanced > 5000, "{balanced} of 5 329 postures balanced");
    let first = first.expect("a negative torque beyond 100°").to_degrees();
    assert!(
        (99.0..100.0).contains(&first),
        "first negative torque at {first:.2}°"
    );
    for index in [
        tendon_builtin::ECRL_TO_TWO_TENDONS,
        tendon_builtin::HUMAN_PDM,
    ] {
        let (first, balanced) = first_negative_torque(index);
        assert!(
            balanced > 5000,
            "model {index}: {balanced} of 5 329 balanced"
        );
        assert_eq!(first, None, "model {index}");
    }
}
