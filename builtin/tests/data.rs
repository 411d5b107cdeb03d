//! Each built-in model is its model file: `tendon_model::Model::parse` of the file, read
//! here at test time, gives the same nodes, elements (laws and numbers), loads, joints,
//! units and solver settings as the constant data `build.rs` printed, bit for bit (the
//! printing must round-trip every `f64`).

use tendon_builtin::{spec, COUNT, HUMAN_COUPLED, HUMAN_PDM, THESIS_PDM};
use tendon_builtin::{ECRL_TO_TWO_TENDONS, THESIS_PARALLEL, THESIS_SINGLE};

const FILES: [(u32, &str); 6] = [
    (
        ECRL_TO_TWO_TENDONS,
        "models/muscle/ecrl_to_two_tendons.toml",
    ),
    (THESIS_SINGLE, "models/thesis/single_anatomical.toml"),
    (THESIS_PARALLEL, "models/thesis/parallel_anatomical.toml"),
    (THESIS_PDM, "models/thesis/pdm_anatomical.toml"),
    (HUMAN_COUPLED, "models/human/ecrl_fdp_coupled.toml"),
    (HUMAN_PDM, "models/human/ecrl_fdp_pdm.toml"),
];

#[test]
fn every_builtin_is_its_model_file() {
    assert_eq!(COUNT as usize, FILES.len());
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    for (index, file) in FILES {
        let text = std::fs::read_to_string(root.join(file)).unwrap();
        let m = tendon_model::Model::parse(&text, file, 64, 128).unwrap();
        let b = spec(index).unwrap();
        let f = m.spec();
        assert_eq!(b.nodes, f.nodes, "{file}: nodes");
        assert_eq!(b.elements, f.elements, "{file}: elements");
        assert_eq!(b.joints, f.joints, "{file}: joints");
        assert_eq!(b.units, f.units, "{file}: units");
        assert_eq!(b.solver, f.solver, "{file}: solver");
        // The built-in lists loads up to the last loaded node; the file, one per node.
        assert_eq!(b.loads, &f.loads[..b.loads.len()], "{file}: loads");
        assert!(f.loads[b.loads.len()..].iter().all(|l| *l == [0.0; 2]));
    }
}

#[test]
fn an_unknown_index_is_refused_by_name() {
    let e = spec(COUNT).unwrap_err();
    assert_eq!(
        e,
        tendon_core::Error::IndexOutOfRange {
            field: "model",
            index: COUNT as usize,
            limit: COUNT as usize
        }
    );
}
