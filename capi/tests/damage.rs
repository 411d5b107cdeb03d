//! Stray writes into a live simulator's storage (a C program's buffer overrun) are caught
//! before they are read: the storage's last bytes, and every count and index (node and
//! element counts, element ends, joint nodes, the output buffer, the predictor's path).
//! The overwrites here write the 64-bit value 2³² (bytes 0 and 1 only, so every bool and
//! enum tag it lands on still holds a valid value: the state's enums keep their variant in
//! an explicit tag byte, `repr(u8)`, never in a niche of their payload): at a count or an index it is an
//! impossible one; at a number it is a possible (tiny) value, which no guard can tell from
//! a computed one — except a constant of the model, which the full check
//! (`tendon_check_constants`) compares with its checksum.

use std::ffi::CStr;
use tendon::tendon_status::*;
use tendon::*;

#[repr(C, align(8))]
#[derive(Clone)]
struct Buffer([u8; TENDON_STORAGE_SIZE]);

fn message(sim: *const tendon_simulator) -> String {
    unsafe { CStr::from_ptr(tendon_last_message(sim)) }
        .to_string_lossy()
        .into_owned()
}

fn live(model: tendon_model) -> Box<Buffer> {
    let mut buf = Box::new(Buffer([0; TENDON_STORAGE_SIZE]));
    let mut sim = std::ptr::null_mut();
    let st = unsafe {
        tendon_init_builtin(
            buf.0.as_mut_ptr().cast(),
            TENDON_STORAGE_SIZE,
            model as u32,
            std::ptr::null(),
            &mut sim,
        )
    };
    assert_eq!(st, TENDON_OK);
    assert_eq!(unsafe { tendon_step(sim, 1e-3) }, TENDON_OK);
    buf
}

#[test]
fn an_overrun_into_the_storages_last_bytes_is_damage() {
    let mut buf = live(tendon_model::TENDON_MODEL_THESIS_PDM);
    let end = tendon_storage_size();
    buf.0[end - 8..end].copy_from_slice(&[0xAA; 8]);
    let sim = buf.0.as_mut_ptr().cast();
    let mut counts = tendon_counts::default();
    assert_eq!(
        unsafe { tendon_get_counts(sim, &mut counts) },
        TENDON_STORAGE_DAMAGED
    );
    assert!(
        message(sim).contains("the storage's last bytes"),
        "{}",
        message(sim)
    );
    assert_eq!(unsafe { tendon_step(sim, 1e-3) }, TENDON_STORAGE_DAMAGED);
    assert_eq!(unsafe { tendon_reset(sim) }, TENDON_STORAGE_DAMAGED);
}

#[test]
fn no_overwrite_of_a_count_or_index_gives_ok_with_impossible_counts() {
    for model in [
        tendon_model::TENDON_MODEL_THESIS_PDM,
        tendon_model::TENDON_MODEL_HUMAN_PDM,
    ] {
        let pristine = live(model);
        let mut caught = 0;
        for at in (8..tendon_storage_size() - 8).step_by(8) {
            let mut buf = pristine.clone();
            buf.0[at..at + 8].copy_from_slice(&(1u64 << 32).to_le_bytes());
            let sim: *mut tendon_simulator = buf.0.as_mut_ptr().cast();
            let mut counts = tendon_counts::default();
            let status = unsafe { tendon_get_counts(sim, &mut counts) };
            match status {
                TENDON_OK => {
                    assert!(
                        counts.nodes as usize <= TENDON_MAX_NODES
                            && counts.elements as usize <= TENDON_MAX_ELEMENTS
                            && counts.joints as usize <= TENDON_MAX_JOINTS,
                        "offset {at}: OK with {counts:?}"
                    );
                    // The rest of a call sequence runs to a status, never a crash.
                    let mut f = 0.0;
                    unsafe {
                        let _ = tendon_step(sim, 1e-3);
                        let _ = tendon_get_element_force(sim, 0, &mut f);
                        let _ = tendon_reset(sim);
                    }
                }
                TENDON_STORAGE_DAMAGED => {
                    caught += 1;
                    assert!(message(sim).starts_with("the simulator's memory was overwritten"));
                }
                other => panic!("offset {at}: {other:?}"),
            }
        }
        // At least the node and element counts of the network and of the initial network,
        // and every element's two ends, are counts and indices.
        eprintln!(
            "{model:?}: {caught} of {} offsets caught",
            tendon_storage_size() / 8
        );
        assert!(caught >= 4, "{model:?}: only {caught} offsets caught");
    }
}

/// A message buffer overwritten to its last byte has no NUL: `tendon_last_message` hands C
/// a static text instead of reading past the storage.
#[test]
fn an_overwritten_message_is_not_read_past_its_end() {
    let mut buf = live(tendon_model::TENDON_MODEL_THESIS_PDM);
    // The message follows the 4-byte magic (the storage's layout is `repr(C)`).
    buf.0[4..4 + 256].copy_from_slice(&[b'x'; 256]);
    assert_eq!(
        message(buf.0.as_ptr().cast()),
        "(the message was overwritten)"
    );
}

/// A changed number is no crash and passes every call's check, but would give wrong
/// answers: the full check of the constants finds it in either copy of the network (as
/// given, and as solved), and finds nothing after a run of every kind of call on a model
/// with a muscle.
#[test]
fn a_changed_constant_is_found_by_the_full_check() {
    let pdm = live(tendon_model::TENDON_MODEL_THESIS_PDM);
    let sim = |b: &mut Buffer| -> *mut tendon_simulator { b.0.as_mut_ptr().cast() };
    // The implant's stiffness (5000 N per model unit, unique in the model), wherever it is.
    let stiffness = 5000.0f64.to_le_bytes();
    let at: Vec<usize> = (0..tendon_storage_size() - 8)
        .step_by(8)
        .filter(|&i| pdm.0[i..i + 8] == stiffness)
        .collect();
    assert!(at.len() >= 2, "the strut stiffness at {at:?}");
    for i in at {
        let mut buf = pdm.clone();
        buf.0[i..i + 8].copy_from_slice(&5001.0f64.to_le_bytes());
        let s = sim(&mut buf);
        assert_eq!(unsafe { tendon_step(s, 1e-3) }, TENDON_OK, "offset {i}");
        assert_eq!(
            unsafe { tendon_check_constants(s) },
            TENDON_STORAGE_DAMAGED,
            "offset {i}"
        );
        assert!(message(s).contains("model constants"), "{}", message(s));
    }
    let mut ecrl = live(tendon_model::TENDON_MODEL_ECRL_TO_TWO_TENDONS);
    let s = sim(&mut ecrl);
    let mut state = vec![0u8; tendon_state_size()];
    let mut written = 0;
    unsafe {
        assert_eq!(tendon_set_stimulation(s, 0, 6.0, 300.0, 40.0), TENDON_OK);
        assert_eq!(tendon_set_joint_angle(s, 0, 0.3), TENDON_OK);
        assert_eq!(tendon_step(s, 0.02), TENDON_OK);
        assert_eq!(tendon_set_excitation(s, 0, 0.4), TENDON_OK);
        assert_eq!(tendon_step(s, 0.02), TENDON_OK);
        assert_eq!(
            tendon_save_state(s, state.as_mut_ptr(), state.len(), &mut written),
            TENDON_OK
        );
        assert_eq!(tendon_refresh(s), TENDON_OK);
        assert_eq!(tendon_load_state(s, state.as_ptr(), written), TENDON_OK);
        assert_eq!(tendon_reset(s), TENDON_OK);
        assert_eq!(tendon_check_constants(s), TENDON_OK);
    }
}
