//! The work budget through the C ABI: `tendon_settings.max_work` at init and
//! `tendon_set_max_work` between calls. A call that would spend more is refused with
//! `TENDON_WORK_SPENT` and changes nothing (its saved state is the same bytes); a call
//! within its budget reports its work and gives the unbounded simulator's answer bit for
//! bit; a budget of 0 is refused, naming the field.

use std::ffi::CStr;
use tendon::tendon_status::*;
use tendon::*;

#[repr(C, align(8))]
struct Buffer([u8; TENDON_STORAGE_SIZE]);

fn message(sim: *const tendon_simulator) -> String {
    let p = unsafe { tendon_last_message(sim) };
    unsafe { CStr::from_ptr(p) }.to_str().unwrap().to_owned()
}

fn settings() -> tendon_settings {
    let mut s = unsafe { std::mem::zeroed::<tendon_settings>() };
    assert_eq!(unsafe { tendon_default_settings(&mut s) }, TENDON_OK);
    s
}

fn pdm(buf: &mut Buffer, settings: &tendon_settings) -> (tendon_status, *mut tendon_simulator) {
    let mut sim = std::ptr::null_mut();
    let m = tendon_model::TENDON_MODEL_THESIS_PDM as u32;
    let status = unsafe {
        tendon_init_builtin(
            buf.0.as_mut_ptr().cast(),
            TENDON_STORAGE_SIZE,
            m,
            settings,
            &mut sim,
        )
    };
    (status, sim)
}

fn saved(sim: *mut tendon_simulator) -> Vec<u8> {
    let mut out = vec![0u8; tendon_state_size()];
    let mut written = 0;
    let st = unsafe { tendon_save_state(sim, out.as_mut_ptr(), out.len(), &mut written) };
    assert_eq!(st, TENDON_OK);
    out
}

fn info(sim: *mut tendon_simulator) -> tendon_solver_info {
    let mut i = tendon_solver_info::default();
    assert_eq!(unsafe { tendon_get_solver_info(sim, &mut i) }, TENDON_OK);
    i
}

fn torque(sim: *mut tendon_simulator) -> u64 {
    let mut t = 0.0;
    assert_eq!(
        unsafe { tendon_get_joint_torque(sim, 0, &mut t) },
        TENDON_OK
    );
    t.to_bits()
}

#[test]
fn the_default_budget_is_unlimited_and_zero_is_refused() {
    assert_eq!(settings().max_work, u32::MAX);
    let mut zero = settings();
    zero.max_work = 0;
    let mut buf = Box::new(Buffer([0; TENDON_STORAGE_SIZE]));
    let (status, sim) = pdm(&mut buf, &zero);
    assert_eq!(status, TENDON_OUT_OF_RANGE);
    assert!(
        message(sim).contains("settings.max_work"),
        "{}",
        message(sim)
    );
    let (status, sim) = pdm(&mut buf, &settings());
    assert_eq!(status, TENDON_OK);
    let before = saved(sim);
    assert_eq!(unsafe { tendon_set_max_work(sim, 0) }, TENDON_OUT_OF_RANGE);
    assert!(
        message(sim).contains("max_work (units) = 0"),
        "{}",
        message(sim)
    );
    assert_eq!(saved(sim), before);
    assert_eq!(
        unsafe { tendon_set_max_work(std::ptr::null_mut(), 5) },
        TENDON_NULL_POINTER
    );
}

/// Toe1 swept 0…30° on two simulators, one unbounded and one whose budget starts at 1
/// unit for each posture and grows by one after each refusal: each refused step changes
/// nothing, the first accepted one spends at most its budget and gives the unbounded
/// torque bit for bit, and the budget it needed is the unbounded step's work.
#[test]
fn a_step_over_budget_is_refused_and_changes_nothing() {
    let (mut a, mut b) = (
        Box::new(Buffer([0; TENDON_STORAGE_SIZE])),
        Box::new(Buffer([0; TENDON_STORAGE_SIZE])),
    );
    let ((sa, free), (sb, tight)) = (pdm(&mut a, &settings()), pdm(&mut b, &settings()));
    assert_eq!((sa, sb), (TENDON_OK, TENDON_OK));
    let mut refusals = 0;
    for k in 0..=30 {
        let angle = f64::from(k).to_radians();
        for sim in [free, tight] {
            assert_eq!(unsafe { tendon_set_joint_angle(sim, 0, angle) }, TENDON_OK);
        }
        assert_eq!(unsafe { tendon_step(free, 0.02) }, TENDON_OK);
        let needed = info(free).work;
        assert!(needed >= 1);
        for budget in 1.. {
            assert_eq!(unsafe { tendon_set_max_work(tight, budget) }, TENDON_OK);
            let before = saved(tight);
            match unsafe { tendon_step(tight, 0.02) } {
                TENDON_WORK_SPENT => {
                    assert!(
                        budget < needed,
                        "posture {k}: refused at {budget} of {needed}"
                    );
                    assert_eq!(
                        saved(tight),
                        before,
                        "posture {k}: a refusal changed the state"
                    );
                    let said = message(tight);
                    assert!(
                        said.contains(&format!("max_work = {budget} units")),
                        "{said}"
                    );
                    refusals += 1;
                }
                TENDON_OK => {
                    assert_eq!(budget, needed, "posture {k}");
                    assert!(info(tight).work <= budget);
                    assert_eq!(torque(tight), torque(free), "posture {k}");
                    break;
                }
                other => panic!("posture {k}, budget {budget}: {other:?} {}", message(tight)),
            }
        }
    }
    assert!(refusals > 31, "{refusals} refusals");
    assert_eq!(saved(tight), saved(free));
}

#[test]
fn the_budget_is_read_back_as_set() {
    let mut buf = Box::new(Buffer([0; TENDON_STORAGE_SIZE]));
    let mut s = settings();
    s.max_work = 1000;
    let (status, sim) = pdm(&mut buf, &s);
    assert_eq!(status, TENDON_OK);
    let mut got = 0u32;
    assert_eq!(unsafe { tendon_get_max_work(sim, &mut got) }, TENDON_OK);
    assert_eq!(got, 1000);
    assert_eq!(unsafe { tendon_set_max_work(sim, 7) }, TENDON_OK);
    assert_eq!(unsafe { tendon_get_max_work(sim, &mut got) }, TENDON_OK);
    assert_eq!(got, 7);
    assert_eq!(
        unsafe { tendon_get_max_work(sim, std::ptr::null_mut()) },
        TENDON_NULL_POINTER
    );
}

/// A new user's case: the ECRL model with `max_iterations = 5` and `max_fiber_substeps =
/// 15`, one step from a new posture and excitation. Unbudgeted the step takes the
/// sub-steps the limits ask and succeeds; under a budget it never comes near (1000 units,
/// `UINT32_MAX - 1`) it starts from one solve over the whole step, which finds no
/// equilibrium in 5 iterations, and it was refused there. The coarse try now gives way to
/// the finer ones, and every budget that pays for them gives the unbudgeted step.
#[test]
fn a_coarse_try_without_equilibrium_gives_way_to_the_finer_ones() {
    let mut s = settings();
    s.max_iterations = 5;
    s.max_fiber_substeps = 15;
    let run = |budget: u32| {
        let mut buf = Box::new(Buffer([0; TENDON_STORAGE_SIZE]));
        let mut sim = std::ptr::null_mut();
        let m = tendon_model::TENDON_MODEL_ECRL_TO_TWO_TENDONS as u32;
        unsafe {
            let init = tendon_init_builtin(
                buf.0.as_mut_ptr().cast(),
                TENDON_STORAGE_SIZE,
                m,
                &s,
                &mut sim,
            );
            assert_eq!(init, TENDON_OK);
            assert_eq!(tendon_set_max_work(sim, budget), TENDON_OK);
            tendon_set_joint_angle(sim, 0, 0.2347375781902752);
            tendon_set_joint_angle(sim, 1, 0.4118130192681275);
            tendon_set_excitation(sim, 0, 0.08733613327487191);
            tendon_set_endpoint_position(sim, 0, -0.0013197966624609175, -0.024581385252336687);
            let status = tendon_step(sim, 0.02);
            let mut f = 0.0;
            tendon_get_element_force(sim, 0, &mut f);
            (status, f.to_bits(), buf)
        }
    };
    let (status, force, _keep) = run(u32::MAX);
    assert_eq!(status, TENDON_OK);
    for budget in [u32::MAX - 1, 1000] {
        let (s, f, _keep) = run(budget);
        assert_eq!((s, f), (status, force), "budget {budget}");
    }
}
