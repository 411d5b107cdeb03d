//! Saved states through the C ABI: a state saved mid-run and loaded into a fresh simulator
//! of the same model continues bit for bit as the original does; a state of another model,
//! a damaged one (header or values) or a short buffer is refused with its own status,
//! changing nothing. A saved state's bytes are all written and are a function of the
//! state alone, so a CRC of them checks a state.

use tendon::*;

#[repr(C, align(8))]
struct Buffer([u8; TENDON_STORAGE_SIZE]);

fn init(model: u32) -> (Box<Buffer>, *mut tendon_simulator) {
    let mut buf = Box::new(Buffer([0; TENDON_STORAGE_SIZE]));
    let mut sim = std::ptr::null_mut();
    let status = unsafe {
        tendon_init_builtin(
            buf.0.as_mut_ptr().cast(),
            TENDON_STORAGE_SIZE,
            model,
            std::ptr::null(),
            &mut sim,
        )
    };
    assert_eq!(status, tendon_status::TENDON_OK);
    (buf, sim)
}

/// The ECRL model with `max_iterations` and `max_fiber_substeps` (the other settings the
/// defaults), in its own storage.
fn ecrl(max_iterations: u32, max_fiber_substeps: u32) -> (Box<Buffer>, *mut tendon_simulator) {
    let mut settings = unsafe { std::mem::zeroed::<tendon_settings>() };
    let status = unsafe { tendon_default_settings(&mut settings) };
    assert_eq!(status, tendon_status::TENDON_OK);
    settings.max_iterations = max_iterations;
    settings.max_fiber_substeps = max_fiber_substeps;
    let mut buf = Box::new(Buffer([0; TENDON_STORAGE_SIZE]));
    let mut sim = std::ptr::null_mut();
    let m = tendon_model::TENDON_MODEL_ECRL_TO_TWO_TENDONS as u32;
    let status = unsafe {
        tendon_init_builtin(
            buf.0.as_mut_ptr().cast(),
            TENDON_STORAGE_SIZE,
            m,
            &settings,
            &mut sim,
        )
    };
    assert_eq!(status, tendon_status::TENDON_OK);
    (buf, sim)
}

/// One step at posture `k` (Toe1 swept, the muscle's load fixed), returning every
/// element force's and the first joint torque's bits.
fn step(sim: *mut tendon_simulator, k: usize) -> Vec<u64> {
    let angle = 0.02 * k as f64;
    assert_eq!(
        unsafe { tendon_set_joint_angle(sim, 0, angle) },
        tendon_status::TENDON_OK
    );
    assert_eq!(unsafe { tendon_step(sim, 0.01) }, tendon_status::TENDON_OK);
    let mut counts = tendon_counts::default();
    unsafe { tendon_get_counts(sim, &mut counts) };
    let mut bits = Vec::new();
    for e in 0..counts.elements {
        let mut f = 0.0;
        unsafe { tendon_get_element_force(sim, e, &mut f) };
        bits.push(f.to_bits());
    }
    let (mut t, mut torque) = (0.0, 0.0);
    unsafe {
        tendon_get_time(sim, &mut t);
        tendon_get_joint_torque(sim, 0, &mut torque);
    }
    bits.push(t.to_bits());
    bits.push(torque.to_bits());
    bits
}

#[test]
fn a_loaded_state_continues_bit_for_bit() {
    let model = tendon_model::TENDON_MODEL_THESIS_PDM as u32;
    let (_a, original) = init(model);
    for k in 0..7 {
        step(original, k);
    }
    let mut state = vec![0u8; tendon_state_size()];
    let mut written = 0;
    let status =
        unsafe { tendon_save_state(original, state.as_mut_ptr(), state.len(), &mut written) };
    assert_eq!(status, tendon_status::TENDON_OK);
    assert_eq!(written, tendon_state_size());
    let (_b, copy) = init(model);
    assert_eq!(
        unsafe { tendon_load_state(copy, state.as_ptr(), written) },
        tendon_status::TENDON_OK
    );
    for k in 7..20 {
        assert_eq!(step(original, k), step(copy, k), "step {k}");
    }
}

#[test]
fn foreign_damaged_or_short_states_are_refused_and_change_nothing() {
    let pdm = tendon_model::TENDON_MODEL_THESIS_PDM as u32;
    let single = tendon_model::TENDON_MODEL_THESIS_SINGLE as u32;
    let (_a, other) = init(single);
    step(other, 3);
    let mut state = vec![0u8; tendon_state_size()];
    let mut written = 0;
    unsafe { tendon_save_state(other, state.as_mut_ptr(), state.len(), &mut written) };

    let (_b, sim) = init(pdm);
    let before = step(sim, 1);
    let refused = |bytes: &[u8]| unsafe { tendon_load_state(sim, bytes.as_ptr(), bytes.len()) };
    // Another model's state.
    assert_eq!(refused(&state), tendon_status::TENDON_BAD_STATE);
    // This model's state with a damaged header (the precision byte) or cut short.
    let mut own = vec![0u8; tendon_state_size()];
    unsafe { tendon_save_state(sim, own.as_mut_ptr(), own.len(), &mut written) };
    let mut damaged = own.clone();
    damaged[5] ^= 0x0c; // 4 ↔ 8 bytes per number
    let message = || {
        let m = unsafe { std::ffi::CStr::from_ptr(tendon_last_message(sim)) };
        m.to_string_lossy().into_owned()
    };
    assert_eq!(refused(&damaged), tendon_status::TENDON_BAD_STATE);
    assert!(message().contains("another precision"), "{}", message());
    assert_eq!(
        refused(&own[..own.len() - 1]),
        tendon_status::TENDON_BAD_STATE
    );
    assert!(message().contains("needed"), "{}", message());
    // A buffer too small to save into.
    let mut small = vec![0u8; tendon_state_size() - 1];
    written = 0;
    assert_eq!(
        unsafe { tendon_save_state(sim, small.as_mut_ptr(), small.len(), &mut written) },
        tendon_status::TENDON_BUFFER_TOO_SMALL
    );
    assert_eq!(written, tendon_state_size(), "the size needed");
    // A damaged value (one bit of the time), not the header: the checksum refuses it.
    let mut flipped = own.clone();
    flipped[40] ^= 0x10;
    assert_eq!(refused(&flipped), tendon_status::TENDON_BAD_STATE);
    // Nothing changed: the next step is the one an untouched simulator takes.
    let (_c, untouched) = init(pdm);
    assert_eq!(step(untouched, 1), before);
    assert_eq!(step(sim, 2), step(untouched, 2));
}

/// Every byte of a saved state is written (buffers filled with 0x00 and 0xFF beforehand
/// come back equal) and the bytes depend only on the state: two simulators taken through
/// the same calls, and a third loaded from one of them, save the same bytes.
#[test]
fn a_saved_state_is_the_same_bytes_for_the_same_state() {
    let model = tendon_model::TENDON_MODEL_THESIS_PDM as u32;
    let (_a, first) = init(model);
    let (_b, second) = init(model);
    for k in 0..5 {
        step(first, k);
        step(second, k);
    }
    let save = |sim, fill: u8| {
        let mut bytes = vec![fill; tendon_state_size()];
        let mut written = 0;
        let status =
            unsafe { tendon_save_state(sim, bytes.as_mut_ptr(), bytes.len(), &mut written) };
        assert_eq!((status, written), (tendon_status::TENDON_OK, bytes.len()));
        bytes
    };
    let state = save(first, 0x00);
    assert!(save(first, 0xff) == state, "a byte left unwritten");
    assert!(save(second, 0x5a) == state, "the same calls, other bytes");
    let (_c, loaded) = init(model);
    assert_eq!(
        unsafe { tendon_load_state(loaded, state.as_ptr(), state.len()) },
        tendon_status::TENDON_OK
    );
    assert!(
        save(loaded, 0xa5) == state,
        "a loaded state saves other bytes"
    );
}

/// A new user's case: the ECRL model with `max_iterations = 4`, one step, then inputs the
/// solver cannot reach in 4 iterations (three steps refused, the inputs left pending).
/// The state saved there loads back, into the same simulator and a fresh one, with the
/// outputs it had: the load solves again where the outputs were solved, not at the pending
/// inputs (which it had refused with `TENDON_BAD_STATE`).
#[test]
fn a_state_with_unreachable_inputs_pending_loads_with_its_outputs() {
    use tendon::tendon_status::*;
    let make = || ecrl(4, 16);
    let (_a, sim) = make();
    let angles = |a: f64, b: f64| unsafe {
        assert_eq!(tendon_set_joint_angle(sim, 0, a), TENDON_OK);
        assert_eq!(tendon_set_joint_angle(sim, 1, b), TENDON_OK);
    };
    let mut refused = 0;
    unsafe {
        assert_eq!(tendon_set_stimulation(sim, 0, 75.0, 200.0, 30.0), TENDON_OK);
        angles(0.75, -0.45);
        assert_eq!(tendon_step(sim, 0.02), TENDON_OK);
        for (k, (a, b)) in [(0.80, -0.48), (0.85, -0.51), (0.90, -0.54)]
            .into_iter()
            .enumerate()
        {
            let drive = if k % 2 == 0 {
                tendon_set_excitation(sim, 0, 0.58 + 0.03 * k as f64)
            } else {
                tendon_set_stimulation(sim, 0, 85.0, 200.0, 30.0)
            };
            assert_eq!(drive, TENDON_OK);
            angles(a, b);
            let status = tendon_step(sim, 0.02);
            assert!(
                matches!(status, TENDON_OK | TENDON_NO_EQUILIBRIUM),
                "{status:?}"
            );
            refused += usize::from(status == TENDON_NO_EQUILIBRIUM);
        }
    }
    // (The single build's rounding reaches some of them: the case is the double build's.)
    if !cfg!(feature = "single") {
        assert_eq!(
            refused, 3,
            "the steps the solver cannot reach in 4 iterations"
        );
    }
    let force = |sim| {
        let mut f = 0.0;
        unsafe { tendon_get_element_force(sim, 0, &mut f) };
        f.to_bits()
    };
    let before = force(sim);
    let mut state = vec![0u8; tendon_state_size()];
    let mut written = 0;
    unsafe {
        assert_eq!(
            tendon_save_state(sim, state.as_mut_ptr(), state.len(), &mut written),
            TENDON_OK
        );
        assert_eq!(tendon_load_state(sim, state.as_ptr(), written), TENDON_OK);
    }
    assert_eq!(force(sim), before);
    let (_b, fresh) = make();
    assert_eq!(
        unsafe { tendon_load_state(fresh, state.as_ptr(), written) },
        TENDON_OK
    );
    assert_eq!(force(fresh), before);
}

/// A new user's cases of a state saved right after a successful step, the ECRL muscle
/// nearly slack (`max_iterations = 6`, `max_fiber_substeps = 2`): the steps ended where the
/// solver stalled with forces near zero, balanced as an unloaded network. A load finds the
/// outputs there again by one evaluation (it solved again from there and went on to other
/// forces: 3e-14 N for 1.4e-4 N); the next steps are the original's too.
#[test]
fn a_state_balanced_as_unloaded_loads_with_its_outputs() {
    use tendon::tendon_status::*;
    let make = || ecrl(6, 2);
    let outputs = |sim| {
        let mut f = [0.0; 3];
        for (e, f) in f.iter_mut().enumerate() {
            unsafe { tendon_get_element_force(sim, e as u32, f) };
        }
        f.map(f64::to_bits)
    };
    type Calls = fn(*mut tendon_simulator) -> Vec<tendon_status>;
    let sequences: [Calls; 2] = [
        |s| unsafe {
            vec![
                tendon_set_excitation(s, 0, 0.21353114140219986),
                tendon_step(s, 0.02),
                tendon_set_joint_angle(s, 1, -1.531454212218523),
                tendon_step(s, 0.02),
                tendon_set_joint_angle(s, 1, 1.5498335301876067),
                tendon_set_excitation(s, 0, 0.14429405611008406),
                tendon_step(s, 0.02),
            ]
        },
        |s| unsafe {
            vec![
                tendon_set_endpoint_position(s, 0, -0.04116204848978669, 0.030819885968230668),
                tendon_step(s, 0.02),
                tendon_set_endpoint_position(s, 0, 0.039843545644544065, -0.007533922023139891),
                tendon_step(s, 0.001),
            ]
        },
    ];
    for (k, calls) in sequences.iter().enumerate() {
        let (_a, original) = make();
        // (Sequence 0 is the double build's case, 1 the single build's; a step the other
        // build refuses leaves its state as it was, which must load as well.)
        let statuses = calls(original);
        assert!(statuses.contains(&TENDON_OK), "sequence {k}");
        let before = outputs(original);
        let mut state = vec![0u8; tendon_state_size()];
        let mut written = 0;
        let (_b, loaded) = make();
        unsafe {
            assert_eq!(
                tendon_save_state(original, state.as_mut_ptr(), state.len(), &mut written),
                TENDON_OK
            );
            assert_eq!(
                tendon_load_state(loaded, state.as_ptr(), written),
                TENDON_OK
            );
        }
        assert_eq!(outputs(loaded), before, "sequence {k}");
        for _ in 0..3 {
            let statuses = [original, loaded].map(|s| unsafe { tendon_step(s, 0.02) });
            assert_eq!(statuses[0], statuses[1], "sequence {k}");
            assert_eq!(outputs(loaded), outputs(original), "sequence {k}");
        }
    }
}
