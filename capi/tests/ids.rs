//! Introspection: every node, element and joint of every built-in model, and of the same
//! model loaded from its file, is found by the id its file gives it and named by its index,
//! and each element's kind is the one its file states. The reference is the model file's
//! text itself, read here line by line (not through the library's parser).

use std::ffi::{CStr, CString};
use tendon::tendon_status::*;
use tendon::*;

#[repr(C, align(8))]
struct Buffer([u8; TENDON_STORAGE_SIZE]);

const FILES: [(tendon_model, &str); 6] = [
    (
        tendon_model::TENDON_MODEL_ECRL_TO_TWO_TENDONS,
        "models/muscle/ecrl_to_two_tendons.toml",
    ),
    (
        tendon_model::TENDON_MODEL_THESIS_SINGLE,
        "models/thesis/single_anatomical.toml",
    ),
    (
        tendon_model::TENDON_MODEL_THESIS_PARALLEL,
        "models/thesis/parallel_anatomical.toml",
    ),
    (
        tendon_model::TENDON_MODEL_THESIS_PDM,
        "models/thesis/pdm_anatomical.toml",
    ),
    (
        tendon_model::TENDON_MODEL_HUMAN_COUPLED,
        "models/human/ecrl_fdp_coupled.toml",
    ),
    (
        tendon_model::TENDON_MODEL_HUMAN_PDM,
        "models/human/ecrl_fdp_pdm.toml",
    ),
];

/// Each table's ids in file order, and each element's `kind`, from the file's lines: the
/// `id = …` line after a `[[node]]`, `[[element]]` or `[[joint]]` header (quotes and
/// comments stripped).
fn listed(text: &str) -> ([Vec<String>; 3], Vec<String>) {
    let (mut lists, mut kinds) = ([vec![], vec![], vec![]], vec![]);
    let mut table = None;
    for line in text.lines() {
        let line = line.split('#').next().unwrap().trim();
        match line {
            "[[node]]" => table = Some(0),
            "[[element]]" => table = Some(1),
            "[[joint]]" => table = Some(2),
            l if l.starts_with('[') => table = None,
            _ => {
                let Some((key, value)) = line.split_once('=') else {
                    continue;
                };
                let value = value.trim().trim_matches('"').to_string();
                match (key.trim(), table) {
                    ("id", Some(t)) => lists[t].push(value),
                    ("kind", Some(1)) => kinds.push(value),
                    _ => {}
                }
            }
        }
    }
    (lists, kinds)
}

type Find = unsafe extern "C" fn(
    *mut tendon_simulator,
    *const core::ffi::c_char,
    *mut u32,
) -> tendon_status;
type Name = unsafe extern "C" fn(
    *mut tendon_simulator,
    u32,
    *mut *const core::ffi::c_char,
) -> tendon_status;
const CALLS: [(Find, Name); 3] = [
    (tendon_find_node, tendon_get_node_id),
    (tendon_find_element, tendon_get_element_id),
    (tendon_find_joint, tendon_get_joint_id),
];

fn check(sim: *mut tendon_simulator, text: &str, label: &str) {
    let (lists, kinds) = listed(text);
    for (list, (find, name)) in lists.iter().zip(CALLS) {
        for (i, id) in list.iter().enumerate() {
            let c = CString::new(id.as_str()).unwrap();
            let mut index = u32::MAX;
            assert_eq!(
                unsafe { find(sim, c.as_ptr(), &mut index) },
                TENDON_OK,
                "{label} {id}"
            );
            assert_eq!(index as usize, i, "{label} {id}");
            let mut p = std::ptr::null();
            assert_eq!(unsafe { name(sim, i as u32, &mut p) }, TENDON_OK);
            assert_eq!(
                unsafe { CStr::from_ptr(p) }.to_str().unwrap(),
                id,
                "{label} {i}"
            );
        }
        let mut p = std::ptr::null();
        assert_eq!(
            unsafe { name(sim, list.len() as u32, &mut p) },
            TENDON_INDEX_OUT_OF_RANGE
        );
    }
    for (e, kind) in kinds.iter().enumerate() {
        let mut k = tendon_element_kind::TENDON_ELEMENT_STRUT;
        assert_eq!(
            unsafe { tendon_get_element_kind(sim, e as u32, &mut k) },
            TENDON_OK
        );
        let want = match kind.as_str() {
            "strut" => tendon_element_kind::TENDON_ELEMENT_STRUT,
            "muscle" => tendon_element_kind::TENDON_ELEMENT_MUSCLE,
            "tendon" => tendon_element_kind::TENDON_ELEMENT_TENDON,
            other => panic!("{label}: kind {other}"),
        };
        assert_eq!(k, want, "{label} element {e}");
    }
    assert_eq!(
        kinds.len(),
        lists[1].len(),
        "{label}: every element states its kind"
    );
}

#[test]
fn every_item_of_every_model_is_found_by_its_id_and_named_by_its_index() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    for (model, file) in FILES {
        let text = std::fs::read_to_string(root.join(file)).unwrap();
        let mut buf = Box::new(Buffer([0; TENDON_STORAGE_SIZE]));
        let mut sim = std::ptr::null_mut();
        let storage = buf.0.as_mut_ptr().cast();
        let st = unsafe {
            tendon_init_builtin(
                storage,
                TENDON_STORAGE_SIZE,
                model as u32,
                std::ptr::null(),
                &mut sim,
            )
        };
        // A small build holds the thesis networks and the ECRL transfer, not the human
        // four-finger models.
        if cfg!(feature = "small") && file.starts_with("models/human/") {
            assert_eq!(st, TENDON_CAPACITY, "{file}");
            continue;
        }
        assert_eq!(st, TENDON_OK);
        check(sim, &text, &format!("built-in {file}"));
        let path = CString::new(root.join(file).to_str().unwrap()).unwrap();
        let st = unsafe {
            tendon_init_file(
                storage,
                TENDON_STORAGE_SIZE,
                path.as_ptr(),
                std::ptr::null(),
                &mut sim,
            )
        };
        assert_eq!(st, TENDON_OK);
        check(sim, &text, file);
    }
}

#[test]
fn an_unknown_id_or_index_is_refused_by_name() {
    let mut buf = Box::new(Buffer([0; TENDON_STORAGE_SIZE]));
    let mut sim = std::ptr::null_mut();
    let m = tendon_model::TENDON_MODEL_ECRL_TO_TWO_TENDONS as u32;
    unsafe {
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
        let message = || {
            CStr::from_ptr(tendon_last_message(sim))
                .to_str()
                .unwrap()
                .to_owned()
        };
        let mut index = 7;
        let id = CString::new("ecrlx").unwrap();
        assert_eq!(
            tendon_find_element(sim, id.as_ptr(), &mut index),
            TENDON_UNKNOWN_ID
        );
        assert_eq!(
            message(),
            "element id \"ecrlx\" names no element of the model"
        );
        assert_eq!(index, 7, "unchanged");
        // A node's id is not an element's.
        let id = CString::new("suture").unwrap();
        assert_eq!(
            tendon_find_element(sim, id.as_ptr(), &mut index),
            TENDON_UNKNOWN_ID
        );
        assert_eq!(tendon_find_node(sim, id.as_ptr(), &mut index), TENDON_OK);
        assert_eq!(index, 1);
        assert_eq!(
            tendon_find_joint(sim, std::ptr::null(), &mut index),
            TENDON_NULL_POINTER
        );
        assert_eq!(message(), "id is NULL");
        assert_eq!(
            tendon_find_joint(sim, id.as_ptr(), std::ptr::null_mut()),
            TENDON_NULL_POINTER
        );
        assert_eq!(message(), "index is NULL");
        let mut p = std::ptr::null();
        assert_eq!(
            tendon_get_joint_id(sim, 9, &mut p),
            TENDON_INDEX_OUT_OF_RANGE
        );
        assert_eq!(message(), "joint = 9 is out of range (must be < 2)");
        let mut k = tendon_element_kind::TENDON_ELEMENT_TENDON;
        assert_eq!(
            tendon_get_element_kind(sim, 3, &mut k),
            TENDON_INDEX_OUT_OF_RANGE
        );
        assert_eq!(
            tendon_get_element_kind(sim, 0, std::ptr::null_mut()),
            TENDON_NULL_POINTER
        );
        assert_eq!(message(), "kind is NULL");
    }
}

/// A model file's ids are kept in the storage: 640 bytes in all, each with its NUL.
#[test]
fn ids_beyond_the_storage_are_refused_at_init() {
    let id = |c: char| c.to_string().repeat(250);
    let text = format!(
        "[[node]]\nid = \"{}\"\nx = 0.0\ny = 0.0\nfixed = true\n[[node]]\nid = \"{}\"\nx = 1.0\ny = 0.0\n[[element]]\nid = \"{}\"\nfrom = \"{}\"\nto = \"{}\"\nkind = \"tendon\"\nstiffness = 1.0\n[[load]]\nnode = \"{}\"\nfx = 1.0\n",
        id('a'), id('b'), id('c'), id('a'), id('b'), id('b')
    );
    let path = std::env::temp_dir().join(format!("tendon-long-ids-{}.toml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    let c = CString::new(path.to_str().unwrap()).unwrap();
    let mut buf = Box::new(Buffer([0; TENDON_STORAGE_SIZE]));
    let mut sim = std::ptr::null_mut();
    let st = unsafe {
        tendon_init_file(
            buf.0.as_mut_ptr().cast(),
            TENDON_STORAGE_SIZE,
            c.as_ptr(),
            std::ptr::null(),
            &mut sim,
        )
    };
    assert_eq!(st, TENDON_CAPACITY);
    let m = unsafe { CStr::from_ptr(tendon_last_message(sim)) }
        .to_str()
        .unwrap()
        .to_owned();
    assert!(
        m.ends_with(
            ".toml: ids: 753 bytes of text (each id with its NUL) exceed the 640 the C ABI keeps"
        ),
        "{m}"
    );
    let _ = std::fs::remove_file(&path);
}

/// An id that is not UTF-8 from its first byte is named as such in the message, not as "".
#[test]
fn an_id_that_is_not_utf8_is_named_as_such() {
    let mut buf = Box::new(Buffer([0; TENDON_STORAGE_SIZE]));
    let mut sim = std::ptr::null_mut();
    let m = tendon_model::TENDON_MODEL_THESIS_PDM as u32;
    let st = unsafe {
        tendon_init_builtin(
            buf.0.as_mut_ptr().cast(),
            TENDON_STORAGE_SIZE,
            m,
            std::ptr::null(),
            &mut sim,
        )
    };
    assert_eq!(st, TENDON_OK);
    let mut index = 0;
    let id = c"\xff\xfe\x80";
    assert_eq!(
        unsafe { tendon_find_node(sim, id.as_ptr(), &mut index) },
        TENDON_UNKNOWN_ID
    );
    let message = unsafe { CStr::from_ptr(tendon_last_message(sim)) };
    assert_eq!(
        message.to_str().unwrap(),
        "node id \"(not UTF-8)\" names no node of the model"
    );
}
