//! A network wholly slack, its forces at rounding level, still balances (a new user's
//! trial found every step of the ECRL model refused there: the relative test cannot pass
//! against forces of 1e-13 N). Through the C ABI: every step is accepted and reports a
//! residual within the contract, at 5 ms steps and at 2 ms (where a trial of the `single`
//! build found every step refused, the forces under 1 N and the residual under the muscle's
//! resolution); `builtin/tests/posture_jumps.rs` re-derives the balance from the positions
//! and forces, which the C ABI does not give.
use tendon::tendon_status::*;
use tendon::*;

#[repr(C, align(8))]
struct Buffer([u8; TENDON_STORAGE_SIZE]);

#[test]
fn every_tendon_slack_is_an_equilibrium() {
    for dt in [0.005, 0.002] {
        after_a_jump(dt);
    }
}

/// Both ECRL joints 1.5 rad on after 20 ms at excitation 0.2, then 30 steps of `dt`.
fn after_a_jump(dt: f64) {
    let mut buf = Box::new(Buffer([0; TENDON_STORAGE_SIZE]));
    let mut sim = std::ptr::null_mut();
    let m = tendon_model::TENDON_MODEL_ECRL_TO_TWO_TENDONS as u32;
    let st = unsafe {
        tendon_init_builtin(
            buf.0.as_mut_ptr().cast(),
            TENDON_STORAGE_SIZE,
            m,
            std::ptr::null(),
            &mut sim,
        )
    };
    assert_eq!(st, TENDON_OK);
    // Excited at 0.2 for 20 ms, then both joints 1.5 rad on: the muscle–tendon unit
    // shortens faster than the fiber can follow, and every tendon goes slack.
    unsafe {
        assert_eq!(tendon_set_excitation(sim, 0, 0.2), TENDON_OK);
        assert_eq!(tendon_step(sim, 0.02), TENDON_OK);
        assert_eq!(tendon_set_joint_angle(sim, 0, 1.5), TENDON_OK);
        assert_eq!(tendon_set_joint_angle(sim, 1, 1.5), TENDON_OK);
    }
    let mut slack_steps = 0;
    for k in 0..30 {
        let s = unsafe { tendon_step(sim, dt) };
        let mut f = 0.0;
        unsafe { tendon_get_element_force(sim, 0, &mut f) };
        assert_eq!(s, TENDON_OK, "{dt} s, step {k}");
        let mut info = tendon_solver_info::default();
        assert_eq!(unsafe { tendon_get_solver_info(sim, &mut info) }, TENDON_OK);
        // Within the convergence test's cap (1e-6 in f64, 1e-3 in the `single` build, plus
        // the tolerance) of the largest force acting or, where that is larger, of the
        // muscle's F_max (304.9 N: an unloaded network); and 256ε of that F_max (ε of the
        // build's precision) is the muscle's resolution, within which a step is wholly slack.
        let mut largest = f.abs();
        for e in 1..3 {
            let mut g = 0.0;
            assert_eq!(
                unsafe { tendon_get_element_force(sim, e, &mut g) },
                TENDON_OK
            );
            largest = largest.max(g.abs());
        }
        let (eps, cap) = if cfg!(feature = "single") {
            (f32::EPSILON as f64, 1.01e-3)
        } else {
            (f64::EPSILON, 1.00001e-6)
        };
        let floor = 256.0 * eps * 304.9;
        assert!(
            info.converged && info.residual <= (cap * largest.max(304.9)).max(floor),
            "{dt} s, step {k}: {info:?}"
        );
        if largest <= floor {
            slack_steps += 1;
        }
    }
    assert!(slack_steps >= 1, "no step was wholly slack");
}
