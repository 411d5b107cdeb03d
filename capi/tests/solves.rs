//! The cost of a step is readable from C: `tendon_solver_info.solves` counts the
//! equilibrium solves of the last step — one at init, several for a 20 ms period after an
//! excitation jump (the fiber's sub-steps), never more than `max_fiber_substeps`, and one
//! where that budget is 1 — and the budget changes the force the step ends at.

use tendon::tendon_status::*;
use tendon::*;

#[repr(C, align(8))]
struct Buffer([u8; TENDON_STORAGE_SIZE]);

/// The ECRL model's muscle force and the step's solves, after 20 ms at full excitation,
/// with at most `budget` solves a step.
fn period(budget: u32) -> (f64, u32, u32) {
    let mut buf = Box::new(Buffer([0; TENDON_STORAGE_SIZE]));
    let storage = buf.0.as_mut_ptr().cast();
    let mut settings = unsafe { core::mem::zeroed::<tendon_settings>() };
    assert_eq!(unsafe { tendon_default_settings(&mut settings) }, TENDON_OK);
    assert_eq!(settings.max_fiber_substeps, 16);
    settings.max_fiber_substeps = budget;
    let mut sim = std::ptr::null_mut();
    let m = tendon_model::TENDON_MODEL_ECRL_TO_TWO_TENDONS as u32;
    let status =
        unsafe { tendon_init_builtin(storage, TENDON_STORAGE_SIZE, m, &settings, &mut sim) };
    assert_eq!(status, TENDON_OK);
    let mut info = unsafe { core::mem::zeroed::<tendon_solver_info>() };
    assert_eq!(unsafe { tendon_get_solver_info(sim, &mut info) }, TENDON_OK);
    let at_init = info.solves;
    assert_eq!(unsafe { tendon_set_excitation(sim, 0, 1.0) }, TENDON_OK);
    assert_eq!(unsafe { tendon_step(sim, 0.02) }, TENDON_OK);
    assert_eq!(unsafe { tendon_get_solver_info(sim, &mut info) }, TENDON_OK);
    assert!(info.converged);
    let mut force = 0.0;
    assert_eq!(
        unsafe { tendon_get_element_force(sim, 0, &mut force) },
        TENDON_OK
    );
    (force, at_init, info.solves)
}

#[test]
fn a_step_reports_its_solves_within_the_budget() {
    let (cut, init, solves) = period(16);
    assert_eq!(init, 1);
    assert!((2..=16).contains(&solves), "{solves} solves");
    let (one, _, solves) = period(1);
    assert_eq!(solves, 1);
    let (four, _, solves) = period(4);
    assert!((2..=4).contains(&solves), "{solves} solves");
    // The muscle's force differs with the budget: the sub-steps follow the activation's
    // rise, one backward-Euler step does not.
    assert!((cut - one).abs() > 1e-3 * cut.abs(), "{cut} vs {one}");
    assert!(
        (cut - four).abs() < (cut - one).abs(),
        "{cut}, {four}, {one}"
    );
}
