//! The thesis PDM's dedicated kernel (`thesis/pdm_kernel.rs`) against the generic
//! two-pass procedure on the same network (`thesis::pdm_network` + `thesis::two_pass`),
//! which the Octave cross-checks compare with the appendix code: bit-identical toe forces
//! at every posture of the sweep, in f64 and f32, over a range of muscle forces.

use tendon_core::real::Real;
use tendon_core::thesis::{pdm_kernel_posture, pdm_network, posture, two_pass, FirstPassSign, ThesisNetwork, SWEEP_POINTS, TOE2_POSES};

fn generic<T: Real>(index: usize, pose: usize, force: T) -> [T; 2] {
    let net = pdm_network::<T>(index, pose, force).unwrap();
    let r = two_pass(&net, FirstPassSign::Usual).unwrap();
    let m = |v: [T; 2]| (v[0] * v[0] + v[1] * v[1]).sqrt();
    [m(r.reaction.node(4)), m(r.reaction.node(5))]
}

/// Compares kernel and generic path where the kernel answers; returns how often it did.
fn check<T: Real>() -> usize {
    let (mut compared, mut kernel) = (0, 0);
    for force in [1.0, 100.0, 37.25, 1.0e4, 0.0] {
        let force = T::from_f64(force);
        for pose in 0..TOE2_POSES.len() {
            for index in 0..SWEEP_POINTS {
                let through = posture(ThesisNetwork::Pdm, index, pose, force).unwrap();
                compared += 1;
                // The kernel itself (`posture` falls back to the generic path where it
                // returns None).
                let Some(fast) = pdm_kernel_posture(index, pose, force) else {
                    continue;
                };
                kernel += 1;
                assert_eq!((through.toe1, through.toe2), (fast.toe1, fast.toe2));
                let want = generic(index, pose, force);
                assert!(
                    fast.toe1.to_f64().to_bits() == want[0].to_f64().to_bits() && fast.toe2.to_f64().to_bits() == want[1].to_f64().to_bits(),
                    "index {index}, pose {pose}, force {}: kernel ({}, {}) vs generic ({}, {})",
                    force.to_f64(),
                    fast.toe1.to_f64(),
                    fast.toe2.to_f64(),
                    want[0].to_f64(),
                    want[1].to_f64()
                );
            }
        }
    }
    assert_eq!(compared, 5 * 300);
    kernel
}

#[test]
fn the_pdm_kernel_gives_the_generic_paths_toe_forces_bit_for_bit_f64() {
    // In f64 the rank certificate vouches for every posture: the kernel takes them all.
    assert_eq!(check::<f64>(), 5 * 300);
}

#[test]
fn the_pdm_kernel_gives_the_generic_paths_toe_forces_bit_for_bit_f32() {
    let taken = check::<f32>();
    eprintln!("f32: the kernel took {taken} of 1500 postures");
    assert!(taken >= 1400, "{taken}");
}

#[test]
fn out_of_range_postures_are_refused_as_before() {
    assert!(posture::<f64>(ThesisNetwork::Pdm, SWEEP_POINTS, 0, 100.0).is_err());
    assert!(posture::<f64>(ThesisNetwork::Pdm, 0, TOE2_POSES.len(), 100.0).is_err());
    assert!(posture::<f64>(ThesisNetwork::Pdm, 0, 0, f64::NAN).is_err());
}
