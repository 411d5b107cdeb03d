//! Bad input through the C ABI: each failure has its own status and a message naming the
//! field and value, and the simulator stays usable with its state unchanged.

use std::ffi::CStr;
use tendon::tendon_status::*;
use tendon::*;

#[repr(C, align(8))]
struct Buffer([u8; TENDON_STORAGE_SIZE + 8]);

fn message(sim: *const tendon_simulator) -> String {
    unsafe {
        CStr::from_ptr(tendon_last_message(sim))
            .to_string_lossy()
            .into_owned()
    }
}

#[test]
fn each_bad_input_has_its_status_and_message_and_changes_nothing() {
    let mut buf = Box::new(Buffer([0; TENDON_STORAGE_SIZE + 8]));
    let base = buf.0.as_mut_ptr();
    let mut sim = std::ptr::null_mut();
    unsafe {
        let m = tendon_model::TENDON_MODEL_ECRL_TO_TWO_TENDONS as u32;
        assert_eq!(
            tendon_init_builtin(
                std::ptr::null_mut(),
                TENDON_STORAGE_SIZE,
                m,
                std::ptr::null(),
                &mut sim
            ),
            TENDON_NULL_POINTER
        );
        assert_eq!(
            tendon_init_builtin(
                base.cast(),
                TENDON_STORAGE_SIZE,
                m,
                std::ptr::null(),
                std::ptr::null_mut()
            ),
            TENDON_NULL_POINTER
        );
        assert_eq!(
            tendon_init_builtin(base.cast(), 100, m, std::ptr::null(), &mut sim),
            TENDON_STORAGE_TOO_SMALL
        );
        assert_eq!(
            tendon_init_builtin(
                base.add(1).cast(),
                TENDON_STORAGE_SIZE,
                m,
                std::ptr::null(),
                &mut sim
            ),
            TENDON_STORAGE_MISALIGNED
        );
        assert_eq!(
            tendon_init_builtin(
                base.cast(),
                TENDON_STORAGE_SIZE,
                99,
                std::ptr::null(),
                &mut sim
            ),
            TENDON_UNKNOWN_MODEL
        );
        // Storage never initialised: refused, not read as a simulator.
        assert_eq!(tendon_step(base.cast(), 1e-3), TENDON_NOT_INITIALISED);
        let bad_path = std::ffi::CString::new("/no/such/model.toml").unwrap();
        assert_eq!(
            tendon_init_file(
                base.cast(),
                TENDON_STORAGE_SIZE,
                bad_path.as_ptr(),
                std::ptr::null(),
                &mut sim
            ),
            TENDON_MODEL_FILE
        );
        assert_eq!(
            tendon_init_builtin(
                base.cast(),
                TENDON_STORAGE_SIZE,
                m,
                std::ptr::null(),
                &mut sim
            ),
            TENDON_OK
        );
        assert_eq!(tendon_set_excitation(sim, 0, 0.9), TENDON_OK);
        assert_eq!(tendon_step(sim, 1e-3), TENDON_OK);
        let snapshot = |sim: *mut tendon_simulator| {
            let (mut t, mut f, mut a) = (0.0, 0.0, 0.0);
            tendon_get_time(sim, &mut t);
            tendon_get_element_force(sim, 0, &mut f);
            tendon_get_activation(sim, 0, &mut a);
            (t, f, a)
        };
        let before = snapshot(sim);
        // Each refusal: its status, and its message names the field, the value and the
        // limit (the limits are the core's: MIN_DT, MAX_DT, ±π, MAX_REACH = 10 times the
        // network's drawn extent, 0.318 m in models/muscle/ecrl_to_two_tendons.toml).
        let mut outputs = [0.0f64; 3];
        let [x, fx, fy]: [*mut f64; 3] = {
            let p = outputs.as_mut_ptr();
            [p, p.add(1), p.add(2)]
        };
        type Call<'a> = (
            &'a str,
            Box<dyn Fn() -> tendon_status + 'a>,
            tendon_status,
            &'a str,
        );
        let cases: Vec<Call> = vec![
            (
                "dt 0",
                Box::new(|| tendon_step(sim, 0.0)),
                TENDON_OUT_OF_RANGE,
                "dt (s) = 0 is outside [1e-9, 1000]",
            ),
            (
                "dt < 0",
                Box::new(|| tendon_step(sim, -1e-3)),
                TENDON_OUT_OF_RANGE,
                "dt (s) = -0.001 is outside",
            ),
            (
                "dt 1e300",
                Box::new(|| tendon_step(sim, 1e300)),
                TENDON_OUT_OF_RANGE,
                "dt (s) = 1e300 is outside [1e-9, 1000]",
            ),
            (
                "dt NaN",
                Box::new(|| tendon_step(sim, f64::NAN)),
                TENDON_NOT_FINITE,
                "dt (s) = NaN is not a finite number",
            ),
            (
                "angle NaN",
                Box::new(|| tendon_set_joint_angle(sim, 1, f64::NAN)),
                TENDON_NOT_FINITE,
                "joint angle (rad)[1] = NaN",
            ),
            (
                "angle 4 rad",
                Box::new(|| tendon_set_joint_angle(sim, 0, 4.0)),
                TENDON_OUT_OF_RANGE,
                "joint angle (rad) = 4 is outside [-3.14159",
            ),
            (
                "joint 7",
                Box::new(|| tendon_set_joint_angle(sim, 7, f64::NAN)),
                TENDON_INDEX_OUT_OF_RANGE,
                "joint = 7 is out of range (must be < 2)",
            ),
            (
                "excitation 2",
                Box::new(|| tendon_set_excitation(sim, 0, 2.0)),
                TENDON_OUT_OF_RANGE,
                "excitation = 2 is outside [0, 1]",
            ),
            (
                "excitation ∞",
                Box::new(|| tendon_set_excitation(sim, 0, f64::INFINITY)),
                TENDON_NOT_FINITE,
                "excitation = inf",
            ),
            // Beyond f32's range, refused by each field's own limits in both builds (the
            // single build's core sees the largest f32; the message, the caller's value).
            (
                "excitation 1e39",
                Box::new(|| tendon_set_excitation(sim, 0, 1e39)),
                TENDON_OUT_OF_RANGE,
                "excitation = 1e39 is outside [0, 1]",
            ),
            (
                "angle -1e39",
                Box::new(|| tendon_set_joint_angle(sim, 0, -1e39)),
                TENDON_OUT_OF_RANGE,
                "joint angle (rad) = -1e39 is outside [-3.14159265359, 3.14159265359]",
            ),
            (
                "pulse width 1e39",
                Box::new(|| tendon_set_stimulation(sim, 0, 5.0, 1e39, 40.0)),
                TENDON_OUT_OF_RANGE,
                "stimulation.pulse_width (us) = 1e39 is outside [0, 10000]",
            ),
            (
                "excitation on a tendon",
                Box::new(|| tendon_set_excitation(sim, 1, 0.5)),
                TENDON_INDEX_OUT_OF_RANGE,
                "element 1 is not a muscle",
            ),
            (
                "negative amplitude",
                Box::new(|| tendon_set_stimulation(sim, 0, -1.0, 300.0, 40.0)),
                TENDON_OUT_OF_RANGE,
                "stimulation.amplitude (mA) = -1",
            ),
            (
                "amplitude above a stimulator's",
                Box::new(|| tendon_set_stimulation(sim, 0, 250.0, 300.0, 40.0)),
                TENDON_OUT_OF_RANGE,
                "stimulation.amplitude (mA) = 250 is outside [0, 200]",
            ),
            (
                "pulse longer than 10 ms",
                Box::new(|| tendon_set_stimulation(sim, 0, 5.0, 20_000.0, 40.0)),
                TENDON_OUT_OF_RANGE,
                "stimulation.pulse_width (us) = 20000 is outside [0, 10000]",
            ),
            (
                "kilohertz frequency",
                Box::new(|| tendon_set_stimulation(sim, 0, 5.0, 300.0, 5000.0)),
                TENDON_OUT_OF_RANGE,
                "stimulation.frequency (Hz) = 5000 is outside [0, 1000]",
            ),
            (
                "pulse longer than its period",
                Box::new(|| tendon_set_stimulation(sim, 0, 5.0, 3000.0, 500.0)),
                TENDON_OUT_OF_RANGE,
                "at most the period 1/frequency) = 3000 is outside [0, 2000]",
            ),
            (
                "infinite frequency",
                Box::new(|| tendon_set_stimulation(sim, 0, 5.0, 300.0, f64::INFINITY)),
                TENDON_NOT_FINITE,
                "stimulation.frequency (Hz) = inf",
            ),
            (
                "endpoint of a joint node",
                Box::new(|| tendon_set_endpoint_position(sim, 2, 0.3, 0.0)),
                TENDON_INDEX_OUT_OF_RANGE,
                "placed by a joint",
            ),
            (
                "endpoint 1e300 m away",
                Box::new(|| tendon_set_endpoint_position(sim, 0, 0.0, 1e300)),
                TENDON_OUT_OF_RANGE,
                // The reach computed in the build's precision: 10 × 0.318 in f32 is
                // 3.1799998 (its shortest form).
                if cfg!(feature = "single") {
                    "endpoint y = 1e300 is outside [-3.1799998, 3.1799998]"
                } else {
                    "endpoint y = 1e300 is outside [-3.18, 3.18]"
                },
            ),
            (
                "endpoint NaN",
                Box::new(|| tendon_set_endpoint_position(sim, 0, f64::NAN, 0.0)),
                TENDON_NOT_FINITE,
                "endpoint x = NaN",
            ),
            (
                "force of element 40",
                Box::new(|| tendon_get_element_force(sim, 40, x)),
                TENDON_INDEX_OUT_OF_RANGE,
                "element = 40 is out of range (must be < 3)",
            ),
            (
                "time to NULL",
                Box::new(|| tendon_get_time(sim, std::ptr::null_mut())),
                TENDON_NULL_POINTER,
                "out is NULL",
            ),
            (
                "fx to NULL",
                Box::new(|| tendon_get_endpoint_force(sim, 0, std::ptr::null_mut(), fy)),
                TENDON_NULL_POINTER,
                "fx is NULL",
            ),
            (
                "fy to NULL",
                Box::new(|| tendon_get_endpoint_force(sim, 0, fx, std::ptr::null_mut())),
                TENDON_NULL_POINTER,
                "fy is NULL",
            ),
            (
                "state from NULL",
                Box::new(|| tendon_load_state(sim, std::ptr::null(), 8)),
                TENDON_NULL_POINTER,
                "bytes is NULL",
            ),
        ];
        for (label, call, want, says) in &cases {
            assert_eq!(call(), *want, "{label}");
            let m = message(sim);
            assert!(m.contains(says), "{label}: {m:?} does not say {says:?}");
            let text = CStr::from_ptr(tendon_status_message(*want as i32)).to_string_lossy();
            assert!(!text.is_empty() && text != "ok", "{label}: {text}");
        }
        drop(cases);
        assert_eq!(snapshot(sim), before, "a refused call changed the state");
        // Still usable.
        assert_eq!(tendon_step(sim, 1e-3), TENDON_OK);
        let after = snapshot(sim);
        assert!(after.0 > before.0 && after.2 > before.2);
    }
}

/// Found by the `capi` fuzz target: the human PDM's muscle origin moved 5·10⁶⁰ m away and a
/// step of 3.55·10⁵⁹ s made every Newton iteration cut its step 20 times for a few parts
/// per million of progress. Both inputs are beyond the stated limits (the origin may move
/// 10 drawn extents, the step at most 1000 s) and are refused before any solve.
#[test]
#[cfg_attr(
    feature = "small",
    ignore = "the human PDM exceeds the small build's capacity"
)]
fn inputs_far_beyond_the_network_are_refused_before_a_solve() {
    let mut buf = Box::new(Buffer([0; TENDON_STORAGE_SIZE + 8]));
    let mut sim = std::ptr::null_mut();
    unsafe {
        let m = tendon_model::TENDON_MODEL_HUMAN_PDM as u32;
        assert_eq!(
            tendon_init_builtin(
                buf.0.as_mut_ptr().cast(),
                TENDON_STORAGE_SIZE,
                m,
                std::ptr::null(),
                &mut sim
            ),
            TENDON_OK
        );
        // Node 0, the muscle origin, is held at (-0.305, 0) m in models/human/ecrl_fdp_pdm.toml.
        assert_eq!(
            tendon_set_endpoint_position(sim, 0, -3.875, 4.968e60),
            TENDON_OUT_OF_RANGE
        );
        assert!(message(sim).starts_with("endpoint y = 4.968e60 is outside"));
        assert_eq!(tendon_step(sim, 3.55e59), TENDON_OUT_OF_RANGE);
        assert!(message(sim).starts_with("dt (s) = 3.55e59 is outside"));
        assert_eq!(tendon_step(sim, 1e-3), TENDON_OK);
    }
}

/// `tendon_init_file` on what is not a model file: refused at once with MODEL_FILE.
#[test]
fn init_file_refuses_devices_directories_huge_and_non_model_files() {
    let dir = std::env::temp_dir().join(format!("tendon-capi-reading-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("folder.toml")).unwrap();
    std::fs::File::create(dir.join("big.toml"))
        .unwrap()
        .set_len(1 << 30)
        .unwrap();
    std::fs::write(dir.join("shadow"), "root:x:19000:0:99999:7:::\n").unwrap();
    let mut buf = Box::new(Buffer([0; TENDON_STORAGE_SIZE + 8]));
    let mut sim = std::ptr::null_mut();
    for p in [
        dir.join("folder.toml"),
        dir.join("big.toml"),
        dir.join("shadow"),
        "/dev/zero".into(),
        "/proc/self/environ".into(),
    ] {
        if !p.exists() {
            eprintln!("skipped: {} does not exist", p.display());
            continue;
        }
        let c = std::ffi::CString::new(p.to_str().unwrap()).unwrap();
        let start = std::time::Instant::now();
        let status = unsafe {
            tendon_init_file(
                buf.0.as_mut_ptr().cast(),
                TENDON_STORAGE_SIZE,
                c.as_ptr(),
                std::ptr::null(),
                &mut sim,
            )
        };
        assert_eq!(status, TENDON_MODEL_FILE, "{}", p.display());
        assert!(
            start.elapsed() < std::time::Duration::from_secs(2),
            "{}: took {:?}",
            p.display(),
            start.elapsed()
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_status_number_has_a_message_and_others_are_unknown() {
    use std::ffi::CStr;
    for n in 0..=tendon_status::TENDON_ARGUMENT_IN_STORAGE as i32 {
        let m = unsafe { CStr::from_ptr(tendon_status_message(n)) }.to_string_lossy();
        assert!(!m.is_empty() && m != "unknown status", "{n}: {m}");
    }
    for n in [-1, 20, 99, i32::MAX] {
        let m = unsafe { CStr::from_ptr(tendon_status_message(n)) }.to_string_lossy();
        assert_eq!(m, "unknown status", "{n}");
    }
}

/// Storage with room on both sides: 64 bytes before it, 64 after.
#[repr(C, align(8))]
struct Wide([u8; 64 + TENDON_STORAGE_SIZE + 64]);

#[test]
fn a_pointer_into_the_simulator_s_own_storage_is_refused_and_changes_nothing() {
    // A C program that mixes up its buffers: each output (and the state a load reads) at
    // a place inside the storage the call works on, from its first bytes to its last, and
    // state buffers that run into it from before and from after. Each call is refused
    // with its status and a message naming the argument, and the state does not change;
    // outputs just beside it are written.
    let mut wide = Box::new(Wide([0; 64 + TENDON_STORAGE_SIZE + 64]));
    let end = TENDON_STORAGE_SIZE;
    let (before, base) = unsafe { (wide.0.as_mut_ptr(), wide.0.as_mut_ptr().add(64)) };
    let after = unsafe { base.add(end) };
    let mut sim = std::ptr::null_mut();
    unsafe {
        let m = tendon_model::TENDON_MODEL_ECRL_TO_TWO_TENDONS as u32;
        let handle_inside = base.add(64).cast::<*mut tendon_simulator>();
        let null = std::ptr::null();
        assert_eq!(
            tendon_init_builtin(base.cast(), end, m, null, handle_inside),
            TENDON_ARGUMENT_IN_STORAGE
        );
        let why = message(base.cast());
        assert!(
            why.contains("out (the handle's address) points into"),
            "{why}"
        );
        assert_eq!(
            tendon_init_builtin(base.cast(), end, m, null, &mut sim),
            TENDON_OK
        );
        assert_eq!(tendon_step(sim, 0.02), TENDON_OK);
        // The simulator's state (the storage but for the message a refusal writes).
        let state = |sim: *mut tendon_simulator| {
            let mut bytes = vec![0u8; tendon_state_size()];
            let mut written = 0;
            let s = tendon_save_state(sim, bytes.as_mut_ptr(), bytes.len(), &mut written);
            assert_eq!(s, TENDON_OK);
            bytes
        };
        let pristine = state(sim);
        // An init's inputs read from the storage it would overwrite: settings there, and
        // a path that is the storage's own message (`tendon_last_message`'s text). The
        // live simulator stays as it was.
        let (mut again, settings_inside) = (std::ptr::null_mut(), base.add(end / 2).cast());
        assert_eq!(
            tendon_init_builtin(base.cast(), end, m, settings_inside, &mut again),
            TENDON_ARGUMENT_IN_STORAGE
        );
        let why = message(sim);
        assert!(why.starts_with("settings points into"), "{why}");
        let path_inside = tendon_last_message(sim);
        assert_eq!(
            tendon_init_file(base.cast(), end, path_inside, null, &mut again),
            TENDON_ARGUMENT_IN_STORAGE
        );
        let why = message(sim);
        assert!(why.starts_with("path points into"), "{why}");
        assert_eq!(state(sim), pristine);
        for at in [0, 8, end / 2, end - 8] {
            let p = base.add(at);
            let refused = |status: tendon_status, call: &str| {
                assert_eq!(status, TENDON_ARGUMENT_IN_STORAGE, "{call} at byte {at}");
                let text = message(sim);
                assert!(
                    text.contains("points into the simulator's own storage"),
                    "{call}: {text}"
                );
            };
            refused(tendon_get_time(sim, p.cast()), "tendon_get_time");
            refused(
                tendon_get_joint_torque(sim, 0, p.cast()),
                "tendon_get_joint_torque",
            );
            refused(
                tendon_get_element_force(sim, 0, p.cast()),
                "tendon_get_element_force",
            );
            refused(
                tendon_get_element_slack(sim, 1, p.cast()),
                "tendon_get_element_slack",
            );
            refused(
                tendon_get_fiber_length(sim, 0, p.cast()),
                "tendon_get_fiber_length",
            );
            refused(
                tendon_get_activation(sim, 0, p.cast()),
                "tendon_get_activation",
            );
            refused(tendon_get_counts(sim, p.cast()), "tendon_get_counts");
            refused(tendon_get_max_work(sim, p.cast()), "tendon_get_max_work");
            refused(
                tendon_get_solver_info(sim, p.cast()),
                "tendon_get_solver_info",
            );
            refused(
                tendon_get_element_kind(sim, 0, p.cast()),
                "tendon_get_element_kind",
            );
            refused(
                tendon_get_element_id(sim, 0, p.cast()),
                "tendon_get_element_id",
            );
            refused(
                tendon_find_element(sim, c"ecrl".as_ptr(), p.cast()),
                "tendon_find_element",
            );
            let mut x = 0.0;
            refused(tendon_get_endpoint_force(sim, 2, p.cast(), &mut x), "fx");
            refused(tendon_get_endpoint_force(sim, 2, &mut x, p.cast()), "fy");
            let mut written = 0;
            refused(
                tendon_save_state(sim, p, 8, &mut written),
                "tendon_save_state",
            );
            refused(
                tendon_save_state(sim, before, 8, p.cast()),
                "tendon_save_state (written)",
            );
            refused(tendon_load_state(sim, p, 8), "tendon_load_state");
            assert!(state(sim) == pristine, "the state changed at {at}");
        }
        // State buffers that run into the storage from before it and from after it.
        let mut written = 0;
        let mut into = |at: *mut u8, size| tendon_save_state(sim, at, size, &mut written);
        assert_eq!(into(before, 65), TENDON_ARGUMENT_IN_STORAGE);
        assert_eq!(into(after.sub(1), 65), TENDON_ARGUMENT_IN_STORAGE);
        assert_eq!(
            tendon_load_state(sim, before, 65),
            TENDON_ARGUMENT_IN_STORAGE
        );
        assert!(state(sim) == pristine);
        // Just beside it, on either side: written.
        assert_eq!(tendon_get_time(sim, before.cast()), TENDON_OK);
        assert_eq!(tendon_get_time(sim, after.cast()), TENDON_OK);
        assert_eq!(tendon_step(sim, 0.02), TENDON_OK);
    }
}

#[cfg(feature = "std")]
#[test]
fn the_ids_a_model_file_s_simulator_hands_out_are_found_again() {
    // A model file's ids are kept in the storage: the id `tendon_get_*_id` gives points
    // into it, and passed back to `tendon_find_*` it names the same item (a find only
    // reads it), for every node, element and joint.
    let mut buf = Box::new(Buffer([0; TENDON_STORAGE_SIZE + 8]));
    let mut sim = std::ptr::null_mut();
    let path = std::ffi::CString::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/muscle/ecrl_to_two_tendons.toml"
    ))
    .unwrap();
    unsafe {
        let base = buf.0.as_mut_ptr().cast();
        let s = tendon_init_file(
            base,
            TENDON_STORAGE_SIZE,
            path.as_ptr(),
            std::ptr::null(),
            &mut sim,
        );
        assert_eq!(s, TENDON_OK, "{}", message(sim));
        let mut counts = tendon_counts::default();
        assert_eq!(tendon_get_counts(sim, &mut counts), TENDON_OK);
        type Get = unsafe extern "C" fn(
            *mut tendon_simulator,
            u32,
            *mut *const std::ffi::c_char,
        ) -> tendon_status;
        type Find = unsafe extern "C" fn(
            *mut tendon_simulator,
            *const std::ffi::c_char,
            *mut u32,
        ) -> tendon_status;
        let lists: [(Get, Find, u32); 3] = [
            (tendon_get_node_id, tendon_find_node, counts.nodes),
            (tendon_get_element_id, tendon_find_element, counts.elements),
            (tendon_get_joint_id, tendon_find_joint, counts.joints),
        ];
        for (get, find, count) in lists {
            for i in 0..count {
                let mut id = std::ptr::null();
                assert_eq!(get(sim, i, &mut id), TENDON_OK);
                let inside =
                    (id as usize).wrapping_sub(buf.0.as_ptr() as usize) < TENDON_STORAGE_SIZE;
                assert!(inside, "item {i}: the id is kept in the storage");
                let mut found = u32::MAX;
                assert_eq!(find(sim, id, &mut found), TENDON_OK, "{}", message(sim));
                assert_eq!(found, i);
            }
        }
    }
}

/// The edges of "in the storage" a new user found: an init refused for settings in a
/// fresh storage still hands out the handle (`*out` is written on any failure after the
/// storage checks), and a load reads, and checks, only the state's bytes of its buffer
/// (those after it may lie in the storage).
#[test]
fn only_what_a_call_reads_or_writes_is_checked_against_the_storage() {
    let n = tendon_state_size();
    let offset = n.next_multiple_of(8);
    let mut words = vec![0u64; (offset + TENDON_STORAGE_SIZE) / 8 + 1];
    let base = words.as_mut_ptr().cast::<u8>();
    let m = tendon_model::TENDON_MODEL_ECRL_TO_TWO_TENDONS as u32;
    unsafe {
        let storage = base.add(offset);
        let mut sim = std::ptr::null_mut();
        let settings_inside = storage.add(512).cast::<tendon_settings>();
        assert_eq!(
            tendon_init_builtin(
                storage.cast(),
                TENDON_STORAGE_SIZE,
                m,
                settings_inside,
                &mut sim
            ),
            TENDON_ARGUMENT_IN_STORAGE
        );
        assert_eq!(
            sim,
            storage.cast(),
            "the handle is written on this failure too"
        );
        assert!(
            message(sim).starts_with("settings points into"),
            "{}",
            message(sim)
        );
        assert_eq!(
            tendon_init_builtin(
                storage.cast(),
                TENDON_STORAGE_SIZE,
                m,
                std::ptr::null(),
                &mut sim
            ),
            TENDON_OK
        );
        assert_eq!(tendon_set_excitation(sim, 0, 0.7), TENDON_OK);
        assert_eq!(tendon_step(sim, 0.02), TENDON_OK);
        // The state saved just before the storage; a load given 16 bytes more, which lie in
        // the storage and are not read.
        let state = storage.sub(n);
        let mut written = 0;
        assert_eq!(tendon_save_state(sim, state, n, &mut written), TENDON_OK);
        assert_eq!(written, n);
        assert_eq!(tendon_load_state(sim, state, n + 16), TENDON_OK);
        // One byte of the state itself in the storage is refused.
        assert_eq!(
            tendon_load_state(sim, state.add(1), n + 16),
            TENDON_ARGUMENT_IN_STORAGE
        );
    }
}
