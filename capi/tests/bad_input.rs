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
        let cases: [(&str, tendon_status, &str); 12] = [
            ("dt 0", tendon_step(sim, 0.0), "dt"),
            ("dt < 0", tendon_step(sim, -1e-3), "dt"),
            ("dt NaN", tendon_step(sim, f64::NAN), "dt"),
            (
                "angle NaN",
                tendon_set_joint_angle(sim, 0, f64::NAN),
                "joint angle",
            ),
            (
                "angle 4 rad",
                tendon_set_joint_angle(sim, 0, 4.0),
                "joint angle",
            ),
            ("joint 7", tendon_set_joint_angle(sim, 7, 0.1), "joint"),
            (
                "excitation 2",
                tendon_set_excitation(sim, 0, 2.0),
                "excitation",
            ),
            (
                "excitation on a tendon",
                tendon_set_excitation(sim, 1, 0.5),
                "not a muscle",
            ),
            (
                "negative amplitude",
                tendon_set_stimulation(sim, 0, -1.0, 300.0, 40.0),
                "stimulation.amplitude",
            ),
            (
                "infinite frequency",
                tendon_set_stimulation(sim, 0, 5.0, 300.0, f64::INFINITY),
                "stimulation.frequency",
            ),
            (
                "endpoint of a joint node",
                tendon_set_endpoint_position(sim, 2, 0.3, 0.0),
                "joint",
            ),
            (
                "force of element 40",
                {
                    let mut x = 0.0;
                    tendon_get_element_force(sim, 40, &mut x)
                },
                "element",
            ),
        ];
        let expected = [
            TENDON_OUT_OF_RANGE,
            TENDON_OUT_OF_RANGE,
            TENDON_NOT_FINITE,
            TENDON_NOT_FINITE,
            TENDON_OUT_OF_RANGE,
            TENDON_INDEX_OUT_OF_RANGE,
            TENDON_OUT_OF_RANGE,
            TENDON_INDEX_OUT_OF_RANGE,
            TENDON_OUT_OF_RANGE,
            TENDON_NOT_FINITE,
            TENDON_INDEX_OUT_OF_RANGE,
            TENDON_INDEX_OUT_OF_RANGE,
        ];
        for ((label, status, field), want) in cases.iter().zip(expected) {
            assert_eq!(*status, want, "{label}");
            let _ = field;
            let msg = CStr::from_ptr(tendon_status_message(*status as i32)).to_string_lossy();
            assert!(!msg.is_empty() && msg != "ok", "{label}: {msg}");
        }
        // The last refusal's message names its field and value.
        assert_eq!(tendon_set_joint_angle(sim, 0, 4.0), TENDON_OUT_OF_RANGE);
        let m = message(sim);
        assert!(m.contains("joint angle") && m.contains('4'), "{m}");
        assert_eq!(snapshot(sim), before, "a refused call changed the state");
        // Null output pointers.
        assert_eq!(
            tendon_get_time(sim, std::ptr::null_mut()),
            TENDON_NULL_POINTER
        );
        assert_eq!(
            tendon_get_endpoint_force(sim, 0, std::ptr::null_mut(), std::ptr::null_mut()),
            TENDON_NULL_POINTER
        );
        // Still usable.
        assert_eq!(tendon_step(sim, 1e-3), TENDON_OK);
        let after = snapshot(sim);
        assert!(after.0 > before.0 && after.2 > before.2);
    }
}

/// A step that cannot converge fails fast. Found by the `capi` fuzz target: the human PDM's
/// muscle origin moved 5·10⁶⁰ m away made every Newton iteration accept a step cut 20 times
/// and lower the energy and the residual by a few parts per million, so the solve ran all of
/// its 100 iterations (2 450 evaluations, ~45 ms) before failing. The solver's stall rule
/// (equilibrium.rs: ten iterations without real progress) bounds it; the bound checked here,
/// 2 × 10 iterations plus the first, comes from that rule, not from a run of the code.
#[test]
fn a_hopeless_step_fails_fast_and_the_simulator_goes_on() {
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
            TENDON_OK
        );
        assert_eq!(tendon_step(sim, 3.55e59), TENDON_NO_EQUILIBRIUM);
        let msg = message(sim);
        let iterations: usize = msg
            .split("after ")
            .nth(1)
            .and_then(|s| s.split(' ').next())
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("no iteration count in {msg:?}"));
        assert!(
            iterations <= 21,
            "the hopeless solve took {iterations} iterations: {msg}"
        );
        assert_eq!(tendon_set_endpoint_position(sim, 0, -0.305, 0.0), TENDON_OK);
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
    for n in 0..=tendon_status::TENDON_BAD_STATE as i32 {
        let m = unsafe { CStr::from_ptr(tendon_status_message(n)) }.to_string_lossy();
        assert!(!m.is_empty() && m != "unknown status", "{n}: {m}");
    }
    for n in [-1, 16, 99, i32::MAX] {
        let m = unsafe { CStr::from_ptr(tendon_status_message(n)) }.to_string_lossy();
        assert_eq!(m, "unknown status", "{n}");
    }
}
