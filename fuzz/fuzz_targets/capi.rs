//! The C ABI driven by call sequences decoded from the input, misuse included: NULL and
//! misaligned or uninitialised storage, unknown models, arbitrary indices and values
//! (NaN, ±inf, huge), steps of any size. Every call must return a valid status; a
//! successful getter returns a finite value.
#![no_main]
use libfuzzer_sys::fuzz_target;
use tendon::tendon_status::*;
use tendon::*;

#[repr(C, align(8))]
struct Buffer([u8; TENDON_STORAGE_SIZE + 16]);

fn real(b: &mut std::slice::Iter<u8>) -> f64 {
    let mut x = [0u8; 8];
    for v in x.iter_mut() {
        *v = *b.next().unwrap_or(&0);
    }
    match x[0] % 4 {
        0 => f64::from_le_bytes(x),
        _ => (x[1] as f64 - 128.0) / 32.0,
    }
}

fuzz_target!(|data: &[u8]| {
    let mut buf = Box::new(Buffer([0; TENDON_STORAGE_SIZE + 16]));
    let mut b = data.iter();
    let model = *b.next().unwrap_or(&0) as u32 % 8;
    let offset = if b.next().unwrap_or(&0) % 8 == 0 {
        4
    } else {
        0
    }; // sometimes misaligned
    let size = if b.next().unwrap_or(&0) % 16 == 0 {
        64
    } else {
        TENDON_STORAGE_SIZE
    };
    let mut sim: *mut tendon_simulator = std::ptr::null_mut();
    let status = unsafe {
        tendon_init_builtin(
            buf.0.as_mut_ptr().add(offset).cast(),
            size,
            model,
            std::ptr::null(),
            &mut sim,
        )
    };
    if status != TENDON_OK {
        assert!(sim.is_null() || offset == 0);
        // Calls on a handle that was never initialised are refused.
        assert_ne!(
            unsafe { tendon_step(buf.0.as_mut_ptr().add(offset).cast(), 1e-3) },
            TENDON_OK
        );
        return;
    }
    while let Some(op) = b.next() {
        let idx = *b.next().unwrap_or(&0) as u32 % 40;
        let x = real(&mut b);
        let s = unsafe {
            match op % 14 {
                0 => tendon_set_joint_angle(sim, idx, x),
                1 => tendon_set_excitation(sim, idx, x),
                2 => tendon_set_stimulation(sim, idx, x, real(&mut b), real(&mut b)),
                3 => tendon_set_endpoint_position(sim, idx, x, real(&mut b)),
                4 => tendon_step(sim, x),
                5 => tendon_refresh(sim),
                6 => tendon_reset(sim),
                7 => {
                    let mut v = 0.0;
                    let s = tendon_get_element_force(sim, idx, &mut v);
                    assert!(s != TENDON_OK || v.is_finite());
                    s
                }
                8 => {
                    let mut v = 0.0;
                    let s = tendon_get_joint_torque(sim, idx, &mut v);
                    assert!(s != TENDON_OK || v.is_finite());
                    s
                }
                9 => {
                    let (mut fx, mut fy) = (0.0, 0.0);
                    tendon_get_endpoint_force(sim, idx, &mut fx, &mut fy)
                }
                10 => tendon_get_time(sim, std::ptr::null_mut()),
                11 => {
                    // Save, flip one byte chosen by the input, load: a damaged state is
                    // refused or, if the flip lands where any value is valid, taken.
                    let mut state = vec![0u8; tendon_state_size()];
                    let mut n = 0;
                    let s = tendon_save_state(sim, state.as_mut_ptr(), state.len(), &mut n);
                    assert_eq!(s, TENDON_OK);
                    let at = (x.to_bits() as usize) % state.len();
                    state[at] ^= 1 << (idx % 8);
                    tendon_load_state(sim, state.as_ptr(), state.len())
                }
                12 => {
                    // Arbitrary bytes as a state: refused, never a crash.
                    let rest: Vec<u8> = b.by_ref().take(64).copied().collect();
                    tendon_load_state(sim, rest.as_ptr(), rest.len())
                }
                _ => {
                    let mut info = tendon_solver_info::default();
                    tendon_get_solver_info(sim, &mut info)
                }
            }
        };
        assert!((s as u32) <= TENDON_BAD_STATE as u32);
        assert_ne!(s, TENDON_INTERNAL, "internal error (a caught panic)");
        let _ = unsafe { tendon_last_message(sim) };
    }
});
