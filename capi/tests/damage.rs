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

/// The largest built-in model the build holds: the human PDM, or in a small build (which
/// holds no human model) the ECRL transfer.
fn largest_model() -> tendon_model {
    if cfg!(feature = "small") {
        tendon_model::TENDON_MODEL_ECRL_TO_TWO_TENDONS
    } else {
        tendon_model::TENDON_MODEL_HUMAN_PDM
    }
}

/// The calls a program goes on with on a storage a stray write reached: the counts (which
/// must be possible when given), then, if they are given, a step, a force and (with
/// `reset`) a reset, each to a status, never a crash. The counts' status.
fn calls_after_overwrite(buf: &mut Buffer, what: &str, reset: bool) -> tendon_status {
    let sim: *mut tendon_simulator = buf.0.as_mut_ptr().cast();
    let mut counts = tendon_counts::default();
    let status = unsafe { tendon_get_counts(sim, &mut counts) };
    if status == TENDON_OK {
        assert!(
            counts.nodes as usize <= TENDON_MAX_NODES
                && counts.elements as usize <= TENDON_MAX_ELEMENTS
                && counts.joints as usize <= TENDON_MAX_JOINTS,
            "{what}: OK with {counts:?}"
        );
        // The solver's counts, when handed out, are possible ones.
        let mut info = tendon_solver_info::default();
        if unsafe { tendon_get_solver_info(sim, &mut info) } == TENDON_OK {
            assert!(
                info.iterations <= 10_000 && (1..=64).contains(&info.solves),
                "{what}: OK with {info:?}"
            );
        }
        let mut f = 0.0;
        unsafe {
            let _ = tendon_step(sim, 1e-3);
            let _ = tendon_get_element_force(sim, 0, &mut f);
            if reset {
                let _ = tendon_reset(sim);
            }
        }
    }
    status
}

#[test]
fn no_overwrite_of_a_count_or_index_gives_ok_with_impossible_counts() {
    for model in [tendon_model::TENDON_MODEL_THESIS_PDM, largest_model()] {
        let pristine = live(model);
        let mut caught = 0;
        for at in (8..tendon_storage_size() - 8).step_by(8) {
            let mut buf = pristine.clone();
            buf.0[at..at + 8].copy_from_slice(&(1u64 << 32).to_le_bytes());
            let status = calls_after_overwrite(&mut buf, &format!("offset {at}"), true);
            let sim: *mut tendon_simulator = buf.0.as_mut_ptr().cast();
            match status {
                TENDON_OK => {}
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
    let (stiffness, width) = ((5000.0 as R).to_le_bytes(), std::mem::size_of::<R>());
    let at: Vec<usize> = (0..tendon_storage_size() - width)
        .step_by(width)
        .filter(|&i| pdm.0[i..i + width] == stiffness)
        .collect();
    assert!(at.len() >= 2, "the strut stiffness at {at:?}");
    for i in at {
        let mut buf = pdm.clone();
        buf.0[i..i + width].copy_from_slice(&(5001.0 as R).to_le_bytes());
        let s = sim(&mut buf);
        assert_eq!(unsafe { tendon_step(s, 1e-3) }, TENDON_OK, "offset {i}");
        assert_eq!(
            unsafe { tendon_check_constants(s) },
            TENDON_STORAGE_DAMAGED,
            "offset {i}"
        );
        assert!(message(s).contains("a model constant"), "{}", message(s));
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

#[cfg(not(feature = "single"))]
type R = f64;
#[cfg(feature = "single")]
type R = f32;
/// The simulator the storage holds (the library's own type).
type Sim = tendon_core::Simulator<R, TENDON_MAX_NODES, TENDON_MAX_ELEMENTS, TENDON_MAX_JOINTS>;

/// Where the simulator starts in the storage: the storage is `repr(C)`, a 4-byte magic
/// and the 256-byte message with its 4-byte checksum first.
fn sim_at() -> usize {
    (4 + 256 + 4usize).next_multiple_of(std::mem::align_of::<Sim>())
}

/// Every byte of the simulator in `buf` that only some values are valid for, as the core
/// lists them: (offset in the storage, how many values are valid, field, the byte).
fn restricted(buf: &Buffer) -> Vec<(usize, u8, &'static str, u8)> {
    struct List<'a>(&'a Buffer, Vec<(usize, u8, &'static str, u8)>);
    impl tendon_core::bytes::ByteVisitor for List<'_> {
        fn restricted(&mut self, offset: usize, values: u8, field: &'static str) -> u8 {
            let at = sim_at() + offset;
            let b = self.0 .0[at];
            self.1.push((at, values, field, b));
            b
        }
    }
    let mut list = List(buf, Vec::new());
    Sim::visit_restricted_bytes(&mut list);
    list.1
}

/// The bytes the core lists are where it says: in a live simulator each holds a valid
/// value, and the ones the C ABI can report agree with it — each element's law with its
/// kind, the slack flags of the current output with `tendon_get_element_slack` (in one of
/// the two buffers), a muscle's tendon flag (the ECRL model's fibers end at the suture, its
/// tendons are network elements; the human models' muscle has its own tendon) and fiber
/// motion (not isometric after a step with force–velocity), the simulator's flags.
#[test]
fn the_restricted_bytes_are_where_the_core_lists_them() {
    let models = [
        (tendon_model::TENDON_MODEL_THESIS_PDM, None),
        (tendon_model::TENDON_MODEL_ECRL_TO_TWO_TENDONS, Some(0)),
        (tendon_model::TENDON_MODEL_HUMAN_PDM, Some(1)),
    ];
    // (A small build holds no human model: no muscle with its own tendon there.)
    let fitting = if cfg!(feature = "small") { 2 } else { 3 };
    for (model, with_tendon) in models.into_iter().take(fitting) {
        let muscles = with_tendon.is_some();
        let mut buf = live(model);
        let list = restricted(&buf);
        let sim: *mut tendon_simulator = buf.0.as_mut_ptr().cast();
        let mut counts = tendon_counts::default();
        assert_eq!(unsafe { tendon_get_counts(sim, &mut counts) }, TENDON_OK);
        for &(at, values, field, b) in &list {
            assert!(b < values, "{model:?}: {field} at {at} holds {b}");
        }
        // Per network copy a node flag per node slot, a law tag and a triangle orientation
        // per element slot and two flags (and two bytes more per muscle); a joint action
        // per joint slot, a drive tag per element slot, the fiber-dynamics setting, two
        // flags and a slack flag per element slot in each output buffer, two flags.
        let (n, e, j) = (TENDON_MAX_NODES, TENDON_MAX_ELEMENTS, TENDON_MAX_JOINTS);
        let muscles_in_model = usize::from(with_tendon.is_some());
        let expected = 2 * (n + 2 * e + 2) + j + e + 1 + 2 * (2 + e) + 2 + 4 * muscles_in_model;
        assert_eq!(list.len(), expected, "{model:?}");
        eprintln!("{model:?}: {} restricted bytes", list.len());
        let named = |field: &str| -> Vec<u8> {
            list.iter().filter(|r| r.2 == field).map(|r| r.3).collect()
        };
        // Both networks' laws, each element's as the ABI reports its kind (a muscle's tag
        // is 3, a network tendon's 0 or 2, a strut's 1).
        let laws = named("element law");
        assert_eq!(laws.len(), 2 * TENDON_MAX_ELEMENTS, "{model:?}");
        for e in 0..counts.elements as usize {
            let mut kind = tendon_element_kind::TENDON_ELEMENT_TENDON;
            assert_eq!(
                unsafe { tendon_get_element_kind(sim, e as u32, &mut kind) },
                TENDON_OK
            );
            let want: &[u8] = match kind {
                tendon_element_kind::TENDON_ELEMENT_TENDON => &[0, 2],
                tendon_element_kind::TENDON_ELEMENT_STRUT => &[1],
                tendon_element_kind::TENDON_ELEMENT_MUSCLE => &[3],
            };
            for network in [0, 1] {
                let tag = laws[network * TENDON_MAX_ELEMENTS + e];
                assert!(
                    want.contains(&tag),
                    "{model:?}: element {e} {kind:?}: tag {tag}"
                );
            }
        }
        let slack = named("output slack flag");
        assert_eq!(slack.len(), 2 * TENDON_MAX_ELEMENTS);
        let reported: Vec<u8> = (0..counts.elements)
            .map(|e| {
                let mut s = false;
                assert_eq!(
                    unsafe { tendon_get_element_slack(sim, e, &mut s) },
                    TENDON_OK
                );
                u8::from(s)
            })
            .collect();
        let n = reported.len();
        assert!(
            slack[..n] == reported[..] || slack[TENDON_MAX_ELEMENTS..][..n] == reported[..],
            "{model:?}: slack bytes {slack:?}, the ABI's {reported:?}"
        );
        assert!(
            reported.contains(&0) || !muscles,
            "{model:?}: nothing taut?"
        );
        assert_eq!(named("stepped flag"), [1], "{model:?}");
        assert_eq!(named("muscle flag"), [u8::from(muscles)], "{model:?}");
        assert_eq!(
            named("fiber dynamics setting"),
            [1],
            "{model:?}: force–velocity"
        );
        if muscles {
            let flag = with_tendon.unwrap_or(2);
            assert_eq!(named("muscle tendon flag"), [flag, flag], "{model:?}");
            let motion = named("muscle fiber motion");
            assert_eq!(motion.len(), 2, "{model:?}");
            assert!(
                motion[0] != 0,
                "{model:?}: the solved network's fiber moves: {motion:?}"
            );
        } else {
            assert!(named("muscle tendon flag").is_empty());
        }
    }
}

/// A stray write of an impossible value into any byte the core lists is refused before
/// the storage is read as a simulator: every call gives `TENDON_STORAGE_DAMAGED` naming
/// the field, and with the byte put back the simulator goes on as if nothing happened.
#[test]
fn an_impossible_bool_or_enum_tag_is_damage_and_changes_nothing() {
    for model in [
        tendon_model::TENDON_MODEL_THESIS_PDM,
        tendon_model::TENDON_MODEL_ECRL_TO_TWO_TENDONS,
    ] {
        let pristine = live(model);
        let mut reference = pristine.clone();
        let mut want = 0.0;
        unsafe {
            let s = reference.0.as_mut_ptr().cast();
            assert_eq!(tendon_step(s, 1e-3), TENDON_OK);
            assert_eq!(tendon_get_element_force(s, 0, &mut want), TENDON_OK);
        }
        let list = restricted(&pristine);
        assert!(list.len() > 40, "{model:?}: {} bytes", list.len());
        for &(at, values, field, b) in &list {
            for bad in [values, 0x80, 0xFF] {
                let mut buf = pristine.clone();
                buf.0[at] = bad;
                let sim: *mut tendon_simulator = buf.0.as_mut_ptr().cast();
                let mut counts = tendon_counts::default();
                let mut f = 0.0;
                unsafe {
                    assert_eq!(
                        tendon_get_counts(sim, &mut counts),
                        TENDON_STORAGE_DAMAGED,
                        "{model:?}: {field} at {at} = {bad}"
                    );
                    assert!(message(sim).contains(field), "{}", message(sim));
                    assert_eq!(tendon_step(sim, 1e-3), TENDON_STORAGE_DAMAGED);
                    assert_eq!(tendon_reset(sim), TENDON_STORAGE_DAMAGED);
                    assert_eq!(buf.0[at], bad, "{model:?}: {field}: the byte was written");
                    buf.0[at] = b;
                    assert_eq!(tendon_step(sim, 1e-3), TENDON_OK, "{model:?}: {field}");
                    assert_eq!(tendon_get_element_force(sim, 0, &mut f), TENDON_OK);
                }
                assert_eq!(f.to_bits(), want.to_bits(), "{model:?}: {field} at {at}");
            }
        }
    }
}

/// Any byte of a live storage overwritten with a value that is neither 0 nor 1 (neither a
/// valid `bool` nor, for two-variant enums, a valid tag): every call returns a status,
/// never crashes, and the counts stay possible.
#[test]
fn no_single_byte_overwrite_crashes_a_call() {
    for model in [
        tendon_model::TENDON_MODEL_THESIS_PDM,
        tendon_model::TENDON_MODEL_ECRL_TO_TWO_TENDONS,
    ] {
        let pristine = live(model);
        let mut damaged = 0;
        for at in 0..tendon_storage_size() {
            for bad in [2u8, 0xFF] {
                let mut buf = pristine.clone();
                buf.0[at] = bad;
                let what = format!("{model:?}: byte {at} = {bad}");
                match calls_after_overwrite(&mut buf, &what, false) {
                    TENDON_OK => {}
                    TENDON_STORAGE_DAMAGED | TENDON_NOT_INITIALISED => damaged += 1,
                    other => panic!("{what}: {other:?}"),
                }
            }
        }
        eprintln!("{model:?}: {damaged} single-byte overwrites refused");
        assert!(damaged > 40, "{model:?}: {damaged}");
    }
}

/// The calls [`a_stray_nan_is_damage_never_another_failure`] makes on a storage, each with
/// its status, and the element force it reads.
fn calls_on(buf: &mut Buffer) -> ([(&'static str, tendon_status); 6], f64) {
    let s: *mut tendon_simulator = buf.0.as_mut_ptr().cast();
    let mut f = 0.0;
    let mut state = vec![0u8; tendon_state_size()];
    let mut written = 0;
    let statuses = unsafe {
        [
            ("step", tendon_step(s, 1e-3)),
            ("set_joint_angle", tendon_set_joint_angle(s, 0, 0.05)),
            ("step", tendon_step(s, 0.02)),
            ("get_element_force", tendon_get_element_force(s, 0, &mut f)),
            (
                "save_state",
                tendon_save_state(s, state.as_mut_ptr(), state.len(), &mut written),
            ),
            ("load_state", tendon_load_state(s, state.as_ptr(), written)),
        ]
    };
    (statuses, f)
}

/// A NaN (and an infinity) written over any number of a live simulator, one at a time: every call goes on to
/// `TENDON_OK` or `TENDON_STORAGE_DAMAGED`, never to the failure the NaN would lead to (no
/// equilibrium, a time or an angle out of range, a saved state refused); where a call fails
/// on it, or the full check runs, the damage is what is reported. Where neither a call nor
/// the full check finds it, the NaN lay where the simulator writes before it reads (the
/// spare output buffer, capacity beyond the model): the force read is then the pristine
/// storage's, bit for bit.
#[test]
fn a_stray_nan_is_damage_never_another_failure() {
    let width = std::mem::size_of::<R>();
    for (model, bad) in [
        (tendon_model::TENDON_MODEL_THESIS_PDM, R::NAN),
        (tendon_model::TENDON_MODEL_ECRL_TO_TWO_TENDONS, R::NAN),
        (tendon_model::TENDON_MODEL_THESIS_PDM, R::INFINITY),
        (tendon_model::TENDON_MODEL_ECRL_TO_TWO_TENDONS, R::INFINITY),
    ] {
        let nan = bad.to_le_bytes();
        let pristine = live(model);
        let (reference, force) = calls_on(&mut pristine.clone());
        assert!(reference.iter().all(|(_, st)| *st == TENDON_OK));
        let (mut found, mut harmless) = (0, 0);
        let sim_end = sim_at() + std::mem::size_of::<Sim>();
        for at in (sim_at()..sim_end).step_by(width) {
            let mut buf = pristine.clone();
            buf.0[at..at + width].copy_from_slice(&nan);
            let (statuses, f) = calls_on(&mut buf);
            let s: *mut tendon_simulator = buf.0.as_mut_ptr().cast();
            for (call, status) in statuses {
                assert!(
                    matches!(status, TENDON_OK | TENDON_STORAGE_DAMAGED),
                    "{model:?}: NaN at offset {at}: {call} gave {status:?}: {}",
                    message(s)
                );
            }
            let check = unsafe { tendon_check_constants(s) };
            let reported = statuses.iter().any(|(_, st)| *st != TENDON_OK);
            match check {
                // Found by a call (the NaN made it fail; a later step may have written over
                // it) or by the check.
                _ if reported => found += 1,
                TENDON_STORAGE_DAMAGED => found += 1,
                TENDON_OK => {
                    harmless += 1;
                    assert_eq!(
                        f.to_bits(),
                        force.to_bits(),
                        "{model:?}: NaN at offset {at}"
                    );
                }
                other => panic!("{model:?}: offset {at}: check gave {other:?}"),
            }
        }
        eprintln!("{model:?}: {bad} found at {found} offsets, harmless at {harmless}");
        assert!(found > 100, "{model:?}: {found}");
    }
}

/// A stray write into what the storage keeps beside the simulator (the units and the
/// model's ids, of a built-in model and of a model file): an id call either answers as
/// before or says `TENDON_STORAGE_DAMAGED`, never with another index or "unknown id", and
/// the full check finds every byte but padding.
#[test]
fn a_stray_write_into_the_ids_or_units_is_damage() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let path = std::ffi::CString::new(
        root.join("models/thesis/pdm_anatomical.toml")
            .to_str()
            .unwrap(),
    )
    .unwrap();
    let from_file = || {
        let mut buf = Box::new(Buffer([0; TENDON_STORAGE_SIZE]));
        let mut sim = std::ptr::null_mut();
        let st = unsafe {
            tendon_init_file(
                buf.0.as_mut_ptr().cast(),
                TENDON_STORAGE_SIZE,
                path.as_ptr(),
                std::ptr::null(),
                &mut sim,
            )
        };
        assert_eq!(st, TENDON_OK);
        buf
    };
    for (label, pristine) in [
        ("built-in", live(tendon_model::TENDON_MODEL_THESIS_PDM)),
        ("model file", from_file()),
    ] {
        let (start, end) = (
            sim_at() + std::mem::size_of::<Sim>(),
            tendon_storage_size() - 4,
        );
        let mut found = 0;
        for at in start..end {
            let mut buf = pristine.clone();
            buf.0[at] ^= 0x5A;
            let s: *mut tendon_simulator = buf.0.as_mut_ptr().cast();
            let mut index = u32::MAX;
            let status = unsafe { tendon_find_node(s, c"toe1".as_ptr(), &mut index) };
            match status {
                TENDON_OK => assert_eq!(index, 4, "{label}: byte {at}"),
                TENDON_STORAGE_DAMAGED => {}
                other => panic!("{label}: byte {at}: {other:?}"),
            }
            if unsafe { tendon_check_constants(s) } == TENDON_STORAGE_DAMAGED {
                found += 1;
            }
        }
        eprintln!("{label}: {found} of {} bytes found", end - start);
        // Everything but padding (at most 16 bytes): the units, the model number, the
        // checksum and (hosted builds) the pool's bytes, offsets and counts.
        assert!(
            found + 16 >= end - start,
            "{label}: {found} of {}",
            end - start
        );
    }
}
