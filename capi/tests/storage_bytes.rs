//! Every byte of a storage is written by init, and follows from the calls made: two
//! storages filled with different bytes before init (0x00 and 0xff), then given the same
//! calls, are equal byte for byte after init and after each call — steps, refreshes, a
//! load, a reset, refused calls — for every built-in model the build holds and a model
//! file. So a CRC or a `memcmp` of a storage is meaningful (the C test under valgrind, in
//! `cli/tests/capi_examples.rs`, checks that no byte of it is undefined).

use std::ffi::CString;
use tendon::tendon_status::*;
use tendon::*;

#[repr(C, align(8))]
struct Buffer([u8; TENDON_STORAGE_SIZE]);

/// Both storages, initialised by `init` from a fill of 0x00 and of 0xff.
fn pair(
    init: impl Fn(*mut u8, *mut *mut tendon_simulator) -> tendon_status,
) -> Option<[(Box<Buffer>, *mut tendon_simulator); 2]> {
    let make = |fill: u8| {
        let mut buf = Box::new(Buffer([fill; TENDON_STORAGE_SIZE]));
        let mut sim = std::ptr::null_mut();
        (init(buf.0.as_mut_ptr(), &mut sim) == TENDON_OK).then_some((buf, sim))
    };
    Some([make(0x00)?, make(0xff)?])
}

/// The first byte where the two storages differ, after `what`.
fn same(pair: &[(Box<Buffer>, *mut tendon_simulator); 2], what: &str) {
    let (a, b) = (&pair[0].0 .0, &pair[1].0 .0);
    let differ = a.iter().zip(b.iter()).position(|(x, y)| x != y);
    assert_eq!(
        differ, None,
        "the storages differ (at that byte) after {what}"
    );
}

/// Fills 64 KB of stack with `byte` (the stack a call's temporaries then start from): a
/// call that copied stack bytes into the storage would copy different ones for each.
#[inline(never)]
fn dirty_stack(byte: u8) {
    let buf = [byte; 1 << 16];
    std::hint::black_box(&buf);
}

/// The same calls on both storages, each on a stack dirtied differently, compared after
/// each.
fn calls(pair: &[(Box<Buffer>, *mut tendon_simulator); 2], label: &str) {
    same(pair, &format!("{label}: init"));
    let state = vec![0u8; tendon_state_size()];
    let each = |what: &str, f: &dyn Fn(*mut tendon_simulator)| {
        for (k, (_, sim)) in pair.iter().enumerate() {
            dirty_stack([0x55, 0xaa][k]);
            f(*sim);
        }
        same(pair, &format!("{label}: {what}"));
    };
    // A state saved before any step, loaded (its fibers at rest: isometric motions).
    let initial = vec![0u8; tendon_state_size()];
    each("a load of the initial state", &|sim| unsafe {
        let mut written = 0;
        let p = initial.as_ptr() as *mut u8;
        assert_eq!(
            tendon_save_state(sim, p, initial.len(), &mut written),
            TENDON_OK
        );
        assert_eq!(tendon_load_state(sim, p, written), TENDON_OK);
    });
    let mut counts = tendon_counts::default();
    unsafe { tendon_get_counts(pair[0].1, &mut counts) };
    for k in 0..4 {
        each("inputs and a step", &|sim| unsafe {
            for j in 0..counts.joints {
                tendon_set_joint_angle(sim, j, 0.05 * k as f64);
            }
            for e in 0..counts.elements {
                // Refused for elements that are no muscles; the first muscle excited, the
                // second stimulated: both drives.
                if tendon_set_excitation(sim, e, 0.2 + 0.1 * k as f64) == TENDON_OK && e > 0 {
                    tendon_set_stimulation(sim, e, 3.0, 300.0, 40.0);
                }
            }
            tendon_step(sim, 0.01);
        });
    }
    each("a refresh", &|sim| unsafe {
        tendon_set_joint_angle(sim, 0, 0.3);
        tendon_refresh(sim);
    });
    each("refused calls", &|sim| unsafe {
        tendon_step(sim, -1.0);
        tendon_set_joint_angle(sim, 99, 0.0);
        tendon_set_joint_angle(sim, 0, f64::NAN);
    });
    each("a save, a step and a load", &|sim| unsafe {
        let mut written = 0;
        let p = state.as_ptr() as *mut u8;
        assert_eq!(
            tendon_save_state(sim, p, state.len(), &mut written),
            TENDON_OK
        );
        tendon_step(sim, 0.02);
        assert_eq!(tendon_load_state(sim, p, written), TENDON_OK);
    });
    each("a reset", &|sim| unsafe {
        assert_eq!(tendon_reset(sim), TENDON_OK);
    });
    each("a step after the reset and the full check", &|sim| unsafe {
        tendon_step(sim, 0.01);
        assert_eq!(tendon_check_constants(sim), TENDON_OK);
    });
}

#[test]
fn every_byte_of_a_storage_follows_from_the_calls() {
    let mut held = 0;
    for model in 0..6u32 {
        let init = |storage: *mut u8, out: *mut *mut tendon_simulator| unsafe {
            tendon_init_builtin(
                storage.cast(),
                TENDON_STORAGE_SIZE,
                model,
                std::ptr::null(),
                out,
            )
        };
        // A small build holds no human model.
        if let Some(pair) = pair(init) {
            calls(&pair, &format!("model {model}"));
            held += 1;
        }
    }
    assert!(held >= 4, "only {held} built-in models initialised");
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/thesis/pdm_anatomical.toml"
    );
    let path = CString::new(path).unwrap();
    let init = |storage: *mut u8, out: *mut *mut tendon_simulator| unsafe {
        tendon_init_file(
            storage.cast(),
            TENDON_STORAGE_SIZE,
            path.as_ptr(),
            std::ptr::null(),
            out,
        )
    };
    let pair = pair(init).expect("the model file initialises");
    calls(&pair, "the PDM model file");
}
