//! The thesis PDM's dedicated kernel (`thesis/pdm_kernel.rs`) against the generic
//! two-pass procedure on the same network (`thesis::pdm_network` + `thesis::two_pass`),
//! which the Octave cross-checks compare with the appendix code, at every posture of the
//! sweep over a range of muscle forces. The kernel factors the Gram matrix by blocks and
//! the generic path column by column, so their last bits differ, by more near the sweep's
//! nearly singular postures (Toe1 forces of 25 000 N for a 100 N muscle):
//! - f64: the same toe forces to 2¹⁶ ε of the larger of the force and the muscle force
//!   (the largest difference is about 16 000 ε, 4·10⁻¹², at those postures);
//! - f32: the kernel is as accurate as the generic path, judged against the generic path
//!   in f64: its largest error over the sweep at most twice the generic path's (at a
//!   single posture either may be the luckier).

use tendon_core::real::Real;
use tendon_core::thesis::{
    pdm_kernel_posture, pdm_network, posture, two_pass, FirstPassSign, ThesisNetwork, SWEEP_POINTS,
    TOE2_POSES,
};

const FORCES: [f64; 5] = [1.0, 100.0, 37.25, 1.0e4, 0.0];

fn generic<T: Real>(index: usize, pose: usize, force: T) -> [T; 2] {
    let net = pdm_network::<T>(index, pose, force).unwrap();
    let r = two_pass(&net, FirstPassSign::Usual).unwrap();
    let m = |v: [T; 2]| (v[0] * v[0] + v[1] * v[1]).sqrt();
    [m(r.reaction.node(4)), m(r.reaction.node(5))]
}

/// The kernel's toe forces where it answers, checked to be what `posture` returns.
fn kernel<T: Real>(index: usize, pose: usize, force: T) -> Option<[T; 2]> {
    let through = posture(ThesisNetwork::Pdm, index, pose, force).unwrap();
    // `posture` falls back to the generic path where the kernel returns None.
    let fast = pdm_kernel_posture(index, pose, force)?;
    assert_eq!((through.toe1, through.toe2), (fast.toe1, fast.toe2));
    Some([fast.toe1, fast.toe2])
}

#[test]
fn the_pdm_kernel_gives_the_generic_paths_toe_forces_to_rounding_f64() {
    let mut worst: f64 = 0.0;
    for force in FORCES {
        for pose in 0..TOE2_POSES.len() {
            for index in 0..SWEEP_POINTS {
                // In f64 the rank certificate vouches for every posture: the kernel takes them all.
                let fast = kernel(index, pose, force)
                    .unwrap_or_else(|| panic!("index {index}, pose {pose}: no kernel answer"));
                let want = generic(index, pose, force);
                for (got, want) in fast.iter().zip(want) {
                    let scale = want.abs().max(force).max(1.0);
                    let off = (got - want).abs() / (f64::EPSILON * scale);
                    worst = worst.max(off);
                    assert!(off <= 65536.0, "index {index}, pose {pose}, force {force}: kernel {got} vs generic {want} ({off} ε)");
                }
            }
        }
    }
    eprintln!("f64: largest difference {worst:.0} ε");
}

#[test]
fn the_pdm_kernel_is_as_accurate_as_the_generic_path_f32() {
    let (mut taken, mut worst_kernel, mut worst_generic) = (0, 0.0f64, 0.0f64);
    for force in FORCES {
        for pose in 0..TOE2_POSES.len() {
            for index in 0..SWEEP_POINTS {
                let Some(fast) = kernel(index, pose, force as f32) else {
                    continue;
                };
                taken += 1;
                let slow = generic(index, pose, force as f32);
                let truth = generic(index, pose, force);
                for ((got, slow), truth) in fast.iter().zip(slow).zip(truth) {
                    let scale = truth.abs().max(force).max(1.0);
                    worst_kernel = worst_kernel.max((*got as f64 - truth).abs() / scale);
                    worst_generic = worst_generic.max((slow as f64 - truth).abs() / scale);
                }
            }
        }
    }
    eprintln!("f32: the kernel took {taken} of 1500 postures; largest error {worst_kernel:e} (generic path {worst_generic:e}) of the force");
    assert!(taken >= 1400, "{taken}");
    assert!(
        worst_kernel <= 2.0 * worst_generic,
        "kernel {worst_kernel:e} vs generic {worst_generic:e}"
    );
}

#[test]
fn out_of_range_postures_are_refused_as_before() {
    assert!(posture::<f64>(ThesisNetwork::Pdm, SWEEP_POINTS, 0, 100.0).is_err());
    assert!(posture::<f64>(ThesisNetwork::Pdm, 0, TOE2_POSES.len(), 100.0).is_err());
    assert!(posture::<f64>(ThesisNetwork::Pdm, 0, 0, f64::NAN).is_err());
}
