//! The C ABI's built-in models are its model files: the first outputs of each equal those
//! of the same file loaded through `tendon_init_file` (the data itself is compared in
//! `builtin/tests/data.rs`).

use tendon::*;

const FILES: [(u32, &str); 6] = [
    (
        tendon_model::TENDON_MODEL_ECRL_TO_TWO_TENDONS as u32,
        "models/muscle/ecrl_to_two_tendons.toml",
    ),
    (
        tendon_model::TENDON_MODEL_THESIS_SINGLE as u32,
        "models/thesis/single_anatomical.toml",
    ),
    (
        tendon_model::TENDON_MODEL_THESIS_PARALLEL as u32,
        "models/thesis/parallel_anatomical.toml",
    ),
    (
        tendon_model::TENDON_MODEL_THESIS_PDM as u32,
        "models/thesis/pdm_anatomical.toml",
    ),
    (
        tendon_model::TENDON_MODEL_HUMAN_COUPLED as u32,
        "models/human/ecrl_fdp_coupled.toml",
    ),
    (
        tendon_model::TENDON_MODEL_HUMAN_PDM as u32,
        "models/human/ecrl_fdp_pdm.toml",
    ),
];

#[repr(C, align(8))]
struct Buffer([u8; TENDON_STORAGE_SIZE]);

#[test]
fn builtin_models_equal_their_model_files() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    for (id, file) in FILES {
        let text = std::fs::read_to_string(root.join(file)).unwrap();
        // Parsed at the full capacity: a small build refuses the larger models at init.
        let m = ::tendon_model::Model::parse(&text, file, 16, 24).unwrap();
        let mut buf = Box::new(Buffer([0; TENDON_STORAGE_SIZE]));
        let mut sim = std::ptr::null_mut();
        let status = unsafe {
            tendon_init_builtin(
                buf.0.as_mut_ptr().cast(),
                TENDON_STORAGE_SIZE,
                id,
                std::ptr::null(),
                &mut sim,
            )
        };
        // A small build holds the thesis networks and the ECRL transfer, not the human
        // four-finger models: those are refused by capacity.
        if m.nodes.len() > TENDON_MAX_NODES
            || m.elements.len() > TENDON_MAX_ELEMENTS
            || m.joints.len() > TENDON_MAX_JOINTS
        {
            assert_eq!(status, tendon_status::TENDON_CAPACITY, "{file}");
            continue;
        }
        assert_eq!(status, tendon_status::TENDON_OK, "{file}");
        // The same model from the file through the hosted entry point.
        let mut buf2 = Box::new(Buffer([0; TENDON_STORAGE_SIZE]));
        let mut sim2 = std::ptr::null_mut();
        let path = std::ffi::CString::new(root.join(file).to_str().unwrap()).unwrap();
        assert_eq!(
            unsafe {
                tendon_init_file(
                    buf2.0.as_mut_ptr().cast(),
                    TENDON_STORAGE_SIZE,
                    path.as_ptr(),
                    std::ptr::null(),
                    &mut sim2,
                )
            },
            tendon_status::TENDON_OK
        );
        let mut counts = tendon_counts::default();
        unsafe { tendon_get_counts(sim, &mut counts) };
        assert_eq!(counts.nodes as usize, m.nodes.len());
        assert_eq!(counts.elements as usize, m.elements.len());
        assert_eq!(counts.joints as usize, m.joints.len());
        for e in 0..counts.elements {
            let (mut a, mut b) = (0.0, 0.0);
            unsafe {
                tendon_get_element_force(sim, e, &mut a);
                tendon_get_element_force(sim2, e, &mut b);
            }
            assert_eq!(a, b, "{file} element {e}: built-in vs file");
        }
    }
}

#[test]
fn storage_fits() {
    eprintln!(
        "storage: {} of {} bytes",
        tendon_storage_size(),
        TENDON_STORAGE_SIZE
    );
    assert!(tendon_storage_size() <= TENDON_STORAGE_SIZE);
    assert_eq!(tendon_build_storage_size(), TENDON_STORAGE_SIZE);
    // The header's number is the one checked: one byte less is refused.
    let mut buf = Box::new(Buffer([0; TENDON_STORAGE_SIZE]));
    let mut sim = std::ptr::null_mut();
    for (size, want) in [
        (
            TENDON_STORAGE_SIZE - 1,
            tendon_status::TENDON_STORAGE_TOO_SMALL,
        ),
        (TENDON_STORAGE_SIZE, tendon_status::TENDON_OK),
    ] {
        let st = unsafe {
            tendon_init_builtin(
                buf.0.as_mut_ptr().cast(),
                size,
                0,
                std::ptr::null(),
                &mut sim,
            )
        };
        assert_eq!(st, want, "{size} bytes");
    }
}
