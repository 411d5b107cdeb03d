//! A failed init says why: after the storage checks pass, the handle is written even on
//! failure, `tendon_last_message` on it gives the reason (field, value and limit; file and
//! line for a model file), and every other call on it is `TENDON_NOT_INITIALISED`.

use std::ffi::{CStr, CString};
use tendon::tendon_status::*;
use tendon::*;

#[repr(C, align(8))]
struct Buffer([u8; TENDON_STORAGE_SIZE]);

fn message(sim: *const tendon_simulator) -> String {
    let p = unsafe { tendon_last_message(sim) };
    assert!(!p.is_null(), "no message");
    unsafe { CStr::from_ptr(p) }.to_str().unwrap().to_owned()
}

/// Runs `init` on storage that holds a live simulator (which must stay usable: a refused
/// call changes nothing) and on fresh storage; returns the status and the message.
fn failed_init(
    init: impl Fn(*mut core::ffi::c_void, *mut *mut tendon_simulator) -> tendon_status,
) -> (tendon_status, String) {
    let mut buf = Box::new(Buffer([0; TENDON_STORAGE_SIZE]));
    let storage = buf.0.as_mut_ptr().cast();
    let mut live = std::ptr::null_mut();
    let m = tendon_model::TENDON_MODEL_THESIS_PDM as u32;
    let ok = unsafe {
        tendon_init_builtin(storage, TENDON_STORAGE_SIZE, m, std::ptr::null(), &mut live)
    };
    assert_eq!(ok, TENDON_OK);
    let mut sim = std::ptr::null_mut();
    let status = init(storage, &mut sim);
    assert_ne!(status, TENDON_OK);
    assert_eq!(sim, storage.cast(), "the handle is written on failure too");
    let said = message(sim);
    assert_eq!(unsafe { tendon_step(live, 1e-3) }, TENDON_OK, "{said}");
    // On fresh storage the failed handle answers NOT_INITIALISED and keeps the reason.
    let mut fresh = Box::new(Buffer([0; TENDON_STORAGE_SIZE]));
    let storage = fresh.0.as_mut_ptr().cast();
    let mut sim = std::ptr::null_mut();
    assert_eq!(init(storage, &mut sim), status);
    assert_eq!(sim, storage.cast(), "the handle is written on failure too");
    assert_eq!(message(sim), said);
    assert_eq!(unsafe { tendon_step(sim, 1e-3) }, TENDON_NOT_INITIALISED);
    assert_eq!(
        message(sim),
        said,
        "a call on the failed handle keeps the reason"
    );
    (status, said)
}

fn settings() -> tendon_settings {
    let mut s = unsafe { std::mem::zeroed::<tendon_settings>() };
    assert_eq!(unsafe { tendon_default_settings(&mut s) }, TENDON_OK);
    s
}

#[test]
fn a_refused_builtin_init_names_the_setting_or_model() {
    let builtin = |model: u32, s: tendon_settings| {
        failed_init(move |storage, out| unsafe {
            tendon_init_builtin(storage, TENDON_STORAGE_SIZE, model, &s, out)
        })
    };
    let pdm = tendon_model::TENDON_MODEL_THESIS_PDM as u32;
    let with = |f: &dyn Fn(&mut tendon_settings)| {
        let mut s = settings();
        f(&mut s);
        s
    };
    for ((status, msg), (want, says)) in [
        (
            builtin(99, settings()),
            (
                TENDON_UNKNOWN_MODEL,
                "model = 99 is out of range (must be < 6)",
            ),
        ),
        (
            builtin(pdm, with(&|s| s.activation_time_constant = f64::NAN)),
            (
                TENDON_NOT_FINITE,
                "settings.activation_time_constant = NaN is not a finite number",
            ),
        ),
        (
            builtin(pdm, with(&|s| s.fes_frequency_constant = f64::INFINITY)),
            (TENDON_NOT_FINITE, "settings.fes_frequency_constant = inf"),
        ),
        (
            builtin(pdm, with(&|s| s.deactivation_time_constant = -1.0)),
            (
                TENDON_OUT_OF_RANGE,
                "settings.deactivation_time_constant = -1 is outside [0.0001, 10]",
            ),
        ),
        (
            builtin(pdm, with(&|s| s.activation_time_constant = 1e30)),
            (
                TENDON_OUT_OF_RANGE,
                "settings.activation_time_constant = 1e30 is outside [0.0001, 10]",
            ),
        ),
        (
            builtin(pdm, with(&|s| s.fes_saturation_charge = 3e6)),
            (
                TENDON_OUT_OF_RANGE,
                "settings.fes_saturation_charge = 3000000 must be above settings.fes_threshold_charge = 250 and at most 2000000",
            ),
        ),
        (
            builtin(pdm, with(&|s| s.fes_saturation_charge = 250.0)),
            (
                TENDON_OUT_OF_RANGE,
                "settings.fes_saturation_charge = 250 must be above settings.fes_threshold_charge = 250 and at most 2000000",
            ),
        ),
        (
            builtin(pdm, with(&|s| s.fes_saturation_charge = 100.0)),
            (
                TENDON_OUT_OF_RANGE,
                "settings.fes_saturation_charge = 100 must be above settings.fes_threshold_charge = 250 and at most 2000000",
            ),
        ),
        // At the most charge no saturation fits above the threshold: the threshold is
        // refused, that end open.
        (
            builtin(
                pdm,
                with(&|s| {
                    s.fes_threshold_charge = 2e6;
                    s.fes_saturation_charge = 2e6;
                }),
            ),
            (
                TENDON_OUT_OF_RANGE,
                "settings.fes_threshold_charge = 2000000 must be at least 0 and below 2000000",
            ),
        ),
        // Checked as given, before the single build rounds to f32: a value beyond f32's
        // range is refused by the field's own limits, and one an ulp below a limit is
        // refused (f32 would round it onto the limit), with the same text in both builds.
        (
            builtin(pdm, with(&|s| s.activation_time_constant = 1e39)),
            (
                TENDON_OUT_OF_RANGE,
                "settings.activation_time_constant = 1e39 is outside [0.0001, 10]",
            ),
        ),
        (
            builtin(pdm, with(&|s| s.fes_saturation_charge = -1e300)),
            (
                TENDON_OUT_OF_RANGE,
                "settings.fes_saturation_charge = -1e300 must be above settings.fes_threshold_charge = 250",
            ),
        ),
        (
            builtin(pdm, with(&|s| s.deactivation_time_constant = 1e-4f64.next_down())),
            (
                TENDON_OUT_OF_RANGE,
                "settings.deactivation_time_constant = 9.999999999999999e-5 is outside [0.0001, 10]",
            ),
        ),
        // f32's 1e-4 (a C `1e-4f`) is below the limit, and shown in full beside it.
        (
            builtin(
                pdm,
                with(&|s| s.activation_time_constant = f64::from(1e-4f32)),
            ),
            (
                TENDON_OUT_OF_RANGE,
                "settings.activation_time_constant = 9.999999747378752e-5 is outside [0.0001, 10]",
            ),
        ),
        (
            builtin(pdm, with(&|s| s.fes_frequency_constant = 1e-30)),
            (
                TENDON_OUT_OF_RANGE,
                "settings.fes_frequency_constant = 1e-30 is outside [1e-5, 100]",
            ),
        ),
        (
            builtin(pdm, with(&|s| s.force_velocity = 7)),
            (
                TENDON_OUT_OF_RANGE,
                "settings.force_velocity = 7 is not a bool (0 or 1)",
            ),
        ),
        (
            builtin(pdm, with(&|s| s.max_iterations = 0)),
            (
                TENDON_OUT_OF_RANGE,
                "settings.max_iterations = 0 is outside [1, 10000]",
            ),
        ),
        (
            builtin(0, with(&|s| s.max_iterations = 1)),
            (TENDON_NO_EQUILIBRIUM, "at the model's initial posture (every joint at 0): no equilibrium found: the solver stopped after 1 iteration with"),
        ),
        (
            builtin(pdm, with(&|s| s.max_iterations = u32::MAX)),
            (
                TENDON_OUT_OF_RANGE,
                "settings.max_iterations = 4294967295 is outside [1, 10000]",
            ),
        ),
        (
            builtin(pdm, with(&|s| s.max_fiber_substeps = 0)),
            (
                TENDON_OUT_OF_RANGE,
                "settings.max_fiber_substeps = 0 is outside [1, 64]",
            ),
        ),
        (
            builtin(pdm, with(&|s| s.max_fiber_substeps = 65)),
            (
                TENDON_OUT_OF_RANGE,
                "settings.max_fiber_substeps = 65 is outside [1, 64]",
            ),
        ),
    ] {
        assert_eq!(status, want, "{msg}");
        assert!(msg.contains(says), "{msg:?} does not say {says:?}");
    }
}

/// A model file's refusal has its own status by kind: no file or no model file
/// (`MODEL_FILE`), an invalid model (`INVALID_MODEL`), beyond the capacity of 16 nodes and
/// 24 elements (`CAPACITY`); the message names the file and the line.
#[test]
fn a_refused_model_file_has_the_status_of_its_problem_and_says_where() {
    let dir = std::env::temp_dir().join(format!("tendon-capi-init-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let chain = |nodes: usize, elements: usize| {
        let mut t = String::new();
        for i in 0..nodes {
            t += &format!(
                "[[node]]\nid = {i}\nx = {i}.0\ny = 0.0\nfixed = {}\n",
                i == 0
            );
        }
        for i in 0..elements {
            t += &format!(
                "[[element]]\nid = {i}\nfrom = {}\nto = {}\nkind = \"tendon\"\nstiffness = 1.0\n",
                i % (nodes - 1),
                i % (nodes - 1) + 1
            );
        }
        t
    };
    let file = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let (n, e, j) = (TENDON_MAX_NODES, TENDON_MAX_ELEMENTS, TENDON_MAX_JOINTS);
    let too_many = |count: usize, what: &str, cap: usize| {
        format!("{count} {what} exceed the compiled capacity of {cap}")
    };
    let (nodes, elements) = (too_many(n + 1, "nodes", n), too_many(e + 1, "elements", e));
    let joints = format!("joints.toml: joint: {}", too_many(j + 1, "joints", j));
    let cases = [
        (
            file("empty.toml", ""),
            TENDON_MODEL_FILE,
            "empty.toml: is empty",
        ),
        (
            dir.join("missing.toml"),
            TENDON_MODEL_FILE,
            "missing.toml: cannot read",
        ),
        (
            file("notes.toml", "title = 1\n"),
            TENDON_MODEL_FILE,
            "is not a model file",
        ),
        (
            file("nodes.toml", &chain(n + 1, n)),
            TENDON_CAPACITY,
            nodes.as_str(),
        ),
        (
            file("elements.toml", &chain(4, e + 1)),
            TENDON_CAPACITY,
            elements.as_str(),
        ),
        (
            file("joints.toml", &joints_beyond_capacity()),
            TENDON_CAPACITY,
            joints.as_str(),
        ),
        (
            file(
                "negative.toml",
                &chain(3, 2).replace("stiffness = 1.0", "stiffness = -1.0"),
            ),
            TENDON_INVALID_MODEL,
            "negative.toml:21: element.stiffness = -1 must be > 0",
        ),
    ];
    for (path, want, says) in cases {
        let c = CString::new(path.to_str().unwrap()).unwrap();
        let (status, msg) = failed_init(|storage, out| unsafe {
            tendon_init_file(
                storage,
                TENDON_STORAGE_SIZE,
                c.as_ptr(),
                std::ptr::null(),
                out,
            )
        });
        assert_eq!(status, want, "{msg}");
        assert!(msg.contains(says), "{msg:?} does not say {says:?}");
    }
    let (status, msg) = failed_init(|storage, out| unsafe {
        tendon_init_file(
            storage,
            TENDON_STORAGE_SIZE,
            std::ptr::null(),
            std::ptr::null(),
            out,
        )
    });
    assert_eq!(
        (status, msg.as_str()),
        (TENDON_NULL_POINTER, "path is NULL")
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A muscle origin, a free junction and one held tip more than the build has joints for, each
/// tendon's tip on a joint.
fn joints_beyond_capacity() -> String {
    let mut t = String::from(
        "[[node]]\nid = \"o\"\nx = 0.0\ny = 0.0\nfixed = true\n[[node]]\nid = \"j\"\nx = 1.0\ny = 0.0\n[[element]]\nid = \"m\"\nfrom = \"o\"\nto = \"j\"\nkind = \"tendon\"\nstiffness = 100.0\n",
    );
    for i in 0..TENDON_MAX_JOINTS + 1 {
        t += &format!(
            "[[node]]\nid = \"t{i}\"\nx = 2.0\ny = {}\nfixed = true\n[[element]]\nid = \"e{i}\"\nfrom = \"j\"\nto = \"t{i}\"\nkind = \"tendon\"\nstiffness = 100.0\n[[joint]]\nid = \"q{i}\"\nnode = \"t{i}\"\nmoment_arm = 0.01\naction = \"extensor\"\n",
            0.1 * i as f64 - 0.3
        );
    }
    t
}

/// A long path in a message is cut at its start (the reason stays); a NULL `out` leaves its
/// message in the storage (the handle is the storage's address).
#[test]
fn a_long_path_is_cut_at_its_start_and_a_null_out_is_named() {
    let mut buf = Box::new(Buffer([0; TENDON_STORAGE_SIZE]));
    let storage = buf.0.as_mut_ptr().cast::<core::ffi::c_void>();
    let long = format!("/{}é/model.toml", "ü".repeat(200));
    let c = CString::new(long).unwrap();
    let mut sim = std::ptr::null_mut();
    let status = unsafe {
        tendon_init_file(
            storage,
            TENDON_STORAGE_SIZE,
            c.as_ptr(),
            std::ptr::null(),
            &mut sim,
        )
    };
    assert_eq!(status, TENDON_MODEL_FILE);
    // A long path is cut at its start, so the reason and the path's end show.
    let msg = message(sim);
    assert!(msg.starts_with("...üü"), "{msg}");
    assert!(msg.contains("üé/model.toml: cannot read: "), "{msg}");
    // The path's last 60 bytes at most: "é/model.toml" (13) and 23 two-byte "ü".
    assert_eq!(msg.chars().filter(|&c| c == 'ü').count(), 23, "{msg}");
    let m = tendon_model::TENDON_MODEL_THESIS_PDM as u32;
    let status = unsafe {
        tendon_init_builtin(
            storage,
            TENDON_STORAGE_SIZE,
            m,
            std::ptr::null(),
            std::ptr::null_mut(),
        )
    };
    assert_eq!(status, TENDON_NULL_POINTER);
    assert_eq!(
        message(storage.cast()),
        "out (the handle's address) is NULL"
    );
    // Storage no init was called on has no message.
    let fresh = Box::new(Buffer([0; TENDON_STORAGE_SIZE]));
    assert!(unsafe { tendon_last_message(fresh.0.as_ptr().cast()) }.is_null());
}

/// The first four bytes tell a live simulator from a failed init's message (and from any
/// other bytes): the two marks differ in every byte, so no stray write into fewer than all
/// four turns a live storage into one that reads as a failed init (with a message), or a
/// failed init's leftovers — a simulator that lived there before — into a live one.
#[test]
fn no_stray_byte_turns_a_live_storage_into_a_failed_init_or_back() {
    let pdm = tendon_model::TENDON_MODEL_THESIS_PDM as u32;
    let mut buf = Box::new(Buffer([0; TENDON_STORAGE_SIZE]));
    let storage: *mut core::ffi::c_void = buf.0.as_mut_ptr().cast();
    let mut sim = std::ptr::null_mut();
    let init = |model: u32, sim: &mut *mut tendon_simulator| unsafe {
        tendon_init_builtin(storage, TENDON_STORAGE_SIZE, model, std::ptr::null(), sim)
    };
    assert_eq!(init(pdm, &mut sim), TENDON_OK);
    let live: [u8; 4] = buf.0[..4].try_into().unwrap();
    let mut counts = tendon_counts::default();
    for (i, &was) in live.iter().enumerate() {
        for v in 0..=255u8 {
            if v == was {
                continue;
            }
            buf.0[i] = v;
            assert_eq!(
                unsafe { tendon_get_counts(sim, &mut counts) },
                TENDON_NOT_INITIALISED
            );
            assert!(
                unsafe { tendon_last_message(sim) }.is_null(),
                "byte {i} = {v}: reads as a failed init"
            );
        }
        buf.0[i] = was;
    }
    assert_eq!(unsafe { tendon_get_counts(sim, &mut counts) }, TENDON_OK);
    // The live simulator's first byte overwritten, then an init that fails there: the
    // failed mark is written over what is no live simulator any more.
    buf.0[0] ^= 0xff;
    assert_eq!(init(99, &mut sim), TENDON_UNKNOWN_MODEL);
    let failed: [u8; 4] = buf.0[..4].try_into().unwrap();
    assert!((0..4).all(|i| failed[i] != live[i]), "{failed:?} {live:?}");
    for (i, &was) in failed.iter().enumerate() {
        for v in 0..=255u8 {
            buf.0[i] = v;
            assert_ne!(
                unsafe { tendon_get_counts(sim, &mut counts) },
                TENDON_OK,
                "byte {i} = {v}: the simulator that lived there is back"
            );
        }
        buf.0[i] = was;
    }
}

/// Charges accepted as given, whose order the single build's f32 cannot keep: a saturation
/// an f64 ulp above its threshold, a threshold an f64 ulp below the most charge. The
/// double build initialises with them; the single build refuses them saying so, with the
/// value given and the check on the rounded values.
#[test]
fn charges_f32_cannot_keep_apart_are_refused_by_the_single_build_saying_so() {
    let cases = [
        (
            250.0,
            250f64.next_up(),
            "settings.fes_saturation_charge = 250.00000000000003 in single precision: settings.fes_saturation_charge = 250 must be above settings.fes_threshold_charge = 250 and at most 2000000",
        ),
        (
            2e6f64.next_down(),
            2e6,
            "settings.fes_threshold_charge = 1.9999999999999998e6 in single precision: settings.fes_threshold_charge = 2000000 must be at least 0 and below 2000000",
        ),
    ];
    let pdm = tendon_model::TENDON_MODEL_THESIS_PDM as u32;
    for (threshold, saturation, says) in cases {
        let mut s = settings();
        s.fes_threshold_charge = threshold;
        s.fes_saturation_charge = saturation;
        let init = move |storage: *mut core::ffi::c_void, out: *mut *mut tendon_simulator| unsafe {
            tendon_init_builtin(storage, TENDON_STORAGE_SIZE, pdm, &s, out)
        };
        if cfg!(feature = "single") {
            let (status, msg) = failed_init(init);
            assert_eq!(status, TENDON_OUT_OF_RANGE, "{msg}");
            assert_eq!(msg, says);
        } else {
            let mut buf = Box::new(Buffer([0; TENDON_STORAGE_SIZE]));
            let mut sim = std::ptr::null_mut();
            assert_eq!(init(buf.0.as_mut_ptr().cast(), &mut sim), TENDON_OK);
        }
    }
}
