//! Writes the built-in models (`$OUT_DIR/builtin.rs`) as constant data: each model file in
//! `models/` parsed by `tendon_model::Model::parse` and printed as the core's
//! `tendon_core::spec::ModelSpec`, every number with round-trip precision. The C ABI and
//! the firmware build these with `ModelSpec::build`, the same code `tendon solve` builds a
//! file with, so the two cannot drift.

use std::fmt::Write;
use tendon_model::{Law, Model};

const MODELS: [(&str, &str); 6] = [
    (
        "ECRL_TO_TWO_TENDONS",
        "models/muscle/ecrl_to_two_tendons.toml",
    ),
    ("THESIS_SINGLE", "models/thesis/single_anatomical.toml"),
    ("THESIS_PARALLEL", "models/thesis/parallel_anatomical.toml"),
    ("THESIS_PDM", "models/thesis/pdm_anatomical.toml"),
    ("HUMAN_COUPLED", "models/human/ecrl_fdp_coupled.toml"),
    ("HUMAN_PDM", "models/human/ecrl_fdp_pdm.toml"),
];

/// `x` as a Rust literal that parses back to the same `f64` (`{:?}` round-trips).
fn f(x: f64) -> String {
    format!("{x:?}")
}

fn opt(x: Option<f64>) -> String {
    x.map_or("None".into(), |v| format!("Some({})", f(v)))
}

fn law(l: &Law) -> String {
    match *l {
        Law::Tendon {
            stiffness,
            slack_length,
        } => format!(
            "Law::Tendon {{ stiffness: {}, slack_length: {} }}",
            f(stiffness),
            f(slack_length)
        ),
        Law::Strut {
            stiffness,
            slack_length,
        } => format!(
            "Law::Strut {{ stiffness: {}, slack_length: {} }}",
            f(stiffness),
            f(slack_length)
        ),
        Law::Thelen2003Tendon {
            max_isometric_force,
            slack_length,
        } => format!(
            "Law::Thelen2003Tendon {{ max_isometric_force: {}, slack_length: {} }}",
            f(max_isometric_force),
            f(slack_length)
        ),
        Law::Thelen2003Muscle {
            max_isometric_force,
            optimal_fiber_length,
            pennation_angle_at_optimal,
            activation,
            tendon_slack_length,
        } => format!(
            "Law::Thelen2003Muscle {{ max_isometric_force: {}, optimal_fiber_length: {}, pennation_angle_at_optimal: {}, activation: {}, tendon_slack_length: {} }}",
            f(max_isometric_force),
            f(optimal_fiber_length),
            f(pennation_angle_at_optimal),
            f(activation),
            opt(tendon_slack_length)
        ),
    }
}

/// One model as a `ModelSpec` expression (its arrays as `&[...]`, promoted to statics).
fn model(m: &Model) -> String {
    let mut s = String::from("ModelSpec {\n        nodes: &[\n");
    for n in &m.nodes {
        writeln!(
            s,
            "            NodeSpec {{ x: {}, y: {}, fixed: {} }},",
            f(n.x),
            f(n.y),
            n.fixed
        )
        .unwrap();
    }
    s.push_str("        ],\n        elements: &[\n");
    for e in &m.elements {
        writeln!(
            s,
            "            ElementSpec {{ from: {}, to: {}, law: {} }},",
            e.from,
            e.to,
            law(&e.law)
        )
        .unwrap();
    }
    s.push_str("        ],\n        loads: &[\n");
    // Only up to the last loaded node: the rest carry none.
    let loaded = m
        .loads
        .iter()
        .rposition(|l| *l != [0.0; 2])
        .map_or(0, |i| i + 1);
    for l in &m.loads[..loaded] {
        writeln!(s, "            [{}, {}],", f(l[0]), f(l[1])).unwrap();
    }
    s.push_str("        ],\n        joints: &[\n");
    for j in &m.joints {
        writeln!(
            s,
            "            JointSpec {{ node: {}, moment_arm: {}, direction: [{}, {}], action: Action::{:?} }},",
            j.node,
            f(j.moment_arm),
            f(j.direction[0]),
            f(j.direction[1]),
            j.action
        )
        .unwrap();
    }
    write!(
        s,
        "        ],\n        units: Units {{ length_m: {} }},\n        solver: SolverSpec {{ max_iterations: {}, relative_tolerance: {} }},\n    }}",
        f(m.units().length_m),
        m.solver.max_iterations,
        opt(m.solver.relative_tolerance)
    )
    .unwrap();
    s
}

/// A model's ids as an `Ids` expression: each id as written in the file, NUL-terminated
/// for C (the id itself holds no NUL: `Model::parse` refuses control characters).
fn ids(m: &Model) -> String {
    let list = |ids: &[tendon_model::Id]| {
        ids.iter()
            .map(|id| format!("{:?}", format!("{}\0", id.text())))
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "Ids {{ nodes: &[{}], elements: &[{}], joints: &[{}] }}",
        list(&m.ids.nodes),
        list(&m.ids.elements),
        list(&m.ids.joints)
    )
}

fn main() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut code =
        String::from("// Written by builtin/build.rs from the model files. Do not edit.\n\n");
    let mut table = String::new();
    let mut id_table = String::new();
    for (i, (name, path)) in MODELS.iter().enumerate() {
        let file = root.join(path);
        println!("cargo:rerun-if-changed={}", file.display());
        let text =
            std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        let m = Model::parse(&text, path, 64, 128).unwrap_or_else(|e| panic!("{e}"));
        writeln!(code, "/// Index of `{path}` in [`MODELS`].").unwrap();
        writeln!(code, "pub const {name}: u32 = {i};").unwrap();
        writeln!(table, "    // {path}\n    {},", model(&m)).unwrap();
        writeln!(id_table, "    // {path}\n    {},", ids(&m)).unwrap();
    }
    writeln!(
        code,
        "\n/// Number of built-in models.\npub const COUNT: u32 = {};\n\n/// The built-in models, by index.\npub static MODELS: [ModelSpec<'static>; {}] = [\n{table}];\n\n/// The built-in models' ids, by index.\npub static IDS: [Ids; {}] = [\n{id_table}];",
        MODELS.len(),
        MODELS.len(),
        MODELS.len()
    )
    .unwrap();
    let out = std::path::PathBuf::from(std::env::var("OUT_DIR").unwrap()).join("builtin.rs");
    std::fs::write(out, code).unwrap();
}
