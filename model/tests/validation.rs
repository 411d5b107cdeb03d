//! Every malformed model file is rejected with its line and the field.

use tendon_model::Model;

const GOOD: &str = r#"
[[node]]
id = "m"
x = 0.0
y = -5.0

[[node]]
id = "b"
x = 0.0
y = 0.0

[[node]]
id = 3
x = 0.5
y = 4.0
fixed = true

[[element]]
id = "t0"
from = "m"
to = "b"
kind = "tendon"
stiffness = 300.0

[[element]]
id = "t1"
from = "b"
to = 3
kind = "tendon"
stiffness = 300.0
slack_length = 3.9

[[load]]
node = "m"
fy = -10.0
"#;

fn err(text: &str) -> (usize, String) {
    let e = Model::parse(text, "bad.toml", 4, 3).unwrap_err();
    assert_eq!(e.file, "bad.toml");
    let s = e.to_string();
    assert!(s.starts_with(&format!("bad.toml:{}:", e.line)), "{s}");
    (e.line, e.message)
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .collect::<Vec<_>>()
        .iter()
        .rposition(|l| l.contains(needle))
        .unwrap()
        + 1
}

#[test]
fn good_model_parses_and_builds() {
    let m = Model::parse(GOOD, "good.toml", 4, 3).unwrap();
    assert_eq!(m.nodes.len(), 3);
    assert_eq!(
        m.elements[1].law,
        tendon_model::Law::Tendon {
            stiffness: 300.0,
            slack_length: 3.9
        }
    );
    assert_eq!(m.loads[0], [0.0, -10.0]);
    // Element 0 gives no slack length: it is the drawn distance, 5 (from y = -5 to 0).
    let (net, _) = m.build::<f64, 4, 3>().unwrap();
    assert_eq!(net.elements()[0].slack_length, 5.0);
}

#[test]
fn each_defect_names_line_and_field() {
    let cases: Vec<(String, &str, &str)> = vec![
        (GOOD.replace("fixed = true", "fixed = true\ncolour = \"red\""), "colour", "colour"),
        (GOOD.replace("id = \"b\"", "id = \"m\""), "id = \"m\"\nx = 0.0\ny = 0.0", "duplicate"),
        (GOOD.replace("id = \"t1\"", "id = \"t0\""), "id = \"t0\"\nfrom = \"b\"", "duplicate"),
        (GOOD.replacen("id = \"b\"\n", "", 1), "x = 0.0", "id"),
        (GOOD.replace("to = 3", "to = \"b\""), "to = \"b\"\nkind = \"tendon\"\nstiffness = 300.0\nslack", "itself"),
        (GOOD.replace("y = 4.0", "y = 0.0").replace("x = 0.5", "x = 0.0"), "id = \"t1\"", "zero length"),
        (GOOD.replace("stiffness = 300.0\nslack", "stiffness = -1.0\nslack"), "stiffness = -1.0", "stiffness"),
        (GOOD.replace("stiffness = 300.0\nslack", "stiffness = 0.0\nslack"), "stiffness = 0.0", "stiffness"),
        (GOOD.replace("slack_length = 3.9", "slack_length = 0.0"), "slack_length = 0.0", "slack_length"),
        (GOOD.replace("y = -5.0", "y = nan"), "y = nan", "node.y"),
        (GOOD.replace("fy = -10.0", "fy = inf"), "fy = inf", "load.fy"),
        (GOOD.replace("to = 3", "to = 7"), "to = 7", "names no node"),
        (GOOD.replace("node = \"m\"", "node = \"zz\""), "node = \"zz\"", "names no node"),
        (GOOD.replace("kind = \"tendon\"\nstiffness = 300.0\nslack", "kind = \"rope\"\nstiffness = 300.0\nslack"), "kind = \"rope\"", "rope"),
        (GOOD.replace("x = 0.5", "x = \"left\""), "x = \"left\"", "x = \"left\""),
        (GOOD.to_string() + "\n[[node]]\nid = 9\nx = 1.0\ny = 1.0\n[[node]]\nid = 10\nx = 2.0\ny = 1.0\n", "id = 10", "capacity of 4"),
        (GOOD.to_string() + "\n[[element]]\nid = \"t2\"\nfrom = \"m\"\nto = 3\nkind = \"strut\"\nstiffness = 1.0\n[[element]]\nid = \"t3\"\nfrom = \"m\"\nto = 3\nkind = \"strut\"\nstiffness = 1.0\n", "id = \"t3\"", "capacity of 3"),
        (GOOD.to_string() + "\n[solver]\nmax_iterations = 0\n", "max_iterations = 0", "max_iterations"),
        // A typo gets the field it is one or two edits from; another key the whole list.
        (GOOD.replace("stiffness = 300.0\nslack", "stifness = 300.0\nslack"), "stifness = 300.0", "did you mean `stiffness`?"),
        (GOOD.replace("stiffness = 300.0\nslack", "colour = 3\nstiffness = 300.0\nslack"), "colour = 3", "pennation_angle_at_optimal, tendon_slack_length ("),
    ];
    for (text, at, word) in &cases {
        let (line, msg) = err(text);
        let want = line_of(text, at.lines().next().unwrap());
        assert!(
            msg.contains(word),
            "case {at:?}: message {msg:?} lacks {word:?}"
        );
        // The error points at the offending line, or at the table that lacks a field.
        assert!(
            line == want || (word == &"id" && line <= want + 2 && line + 2 >= want),
            "case {at:?}: line {line}, expected {want} ({msg})"
        );
    }
}

/// The thesis PDM drawn with Node1 on the implant's line: the strut and its two proximal
/// tendons are collinear, so the triangle whose orientation the solver keeps has none;
/// refused at the strut's line, naming the three elements.
#[test]
fn a_strut_triangle_drawn_collinear_is_refused_with_the_element_names() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../models/thesis/pdm_anatomical.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let flat = text.replacen(
        "id = \"node1\"\nx = 0.0\ny = 0.0",
        "id = \"node1\"\nx = 0.0\ny = 0.5",
        1,
    );
    assert_ne!(flat, text, "the model's node1 lines changed");
    let e = tendon_model::Model::parse(&flat, "flat.toml", 16, 24).unwrap_err();
    let line = flat
        .lines()
        .position(|l| l.starts_with("id = \"implant\""))
        .unwrap()
        + 1;
    assert_eq!(e.line, line, "{e}");
    for id in ["implant", "tendon1a", "tendon2a"] {
        assert!(e.message.contains(id), "{e}");
    }
    assert!(tendon_model::Model::parse(&text, "pdm.toml", 16, 24).is_ok());
}

/// Each error says which kind of problem it is, so a caller (the C ABI) can answer a file
/// that is no model, an invalid model and one beyond its capacity with their own codes.
#[test]
fn each_error_names_its_kind_of_problem() {
    use tendon_model::Problem;
    let kind = |text: &str, nodes: usize, elements: usize| {
        Model::parse(text, "t.toml", nodes, elements)
            .unwrap_err()
            .problem
    };
    assert_eq!(kind("", 8, 8), Problem::File);
    assert_eq!(kind("[[node]\nid = 1", 8, 8), Problem::File);
    assert_eq!(kind("title = \"not a model\"\n", 8, 8), Problem::File);
    assert_eq!(
        kind(&GOOD.replace("300.0", "-300.0"), 8, 8),
        Problem::Invalid
    );
    assert_eq!(
        kind(&GOOD.replace("to = 3", "to = 4"), 8, 8),
        Problem::Invalid
    );
    assert_eq!(kind(GOOD, 2, 8), Problem::Capacity);
    assert_eq!(kind(GOOD, 8, 1), Problem::Capacity);
    let missing = Model::from_file(std::path::Path::new("/no/such/model.toml"), 8, 8);
    assert_eq!(missing.unwrap_err().problem, Problem::File);
}

/// Beyond ±1e12 no number describes a tendon network; a stiffness below 1e-12 stretches
/// without bound; an id holding a control character (a NUL would cut it short for C) is
/// refused. Each with its line and field.
#[test]
fn numbers_beyond_any_network_and_ids_with_control_characters_are_refused() {
    for (from, to, says) in [
        ("x = 0.5", "x = 1e300", "node.x = 1e300 is beyond ±1e12"),
        ("y = 4.0", "y = -2e12", "node.y = -2e12 is beyond ±1e12"),
        (
            "fy = -10.0",
            "fy = -1e13",
            "load.fy = -1e13 is beyond ±1e12",
        ),
        (
            "stiffness = 300.0\n\n[[element]]",
            "stiffness = 1e300\n\n[[element]]",
            "element.stiffness = 1e300 is beyond ±1e12",
        ),
        (
            "stiffness = 300.0\n\n[[element]]",
            "stiffness = 1e-300\n\n[[element]]",
            "element.stiffness = 1e-300 is below 1e-12",
        ),
        (
            "id = \"b\"",
            "id = \"b\\u0000a\"",
            "node.id = \"b\\0a\" holds a control character",
        ),
        (
            "id = \"t1\"",
            "id = \"t\\u0007\"",
            "element.id = \"t\\u{7}\" holds a control character",
        ),
    ] {
        assert!(GOOD.contains(from), "{from}");
        let text = GOOD.replacen(from, to, 1);
        let (line, message) = err(&text);
        assert!(message.contains(says), "{message:?} does not say {says:?}");
        assert_eq!(
            line,
            line_of(&text, to.lines().next().unwrap()),
            "{message}"
        );
    }
    // The limits themselves are accepted.
    let text = GOOD
        .replacen("x = 0.5", "x = 1e12", 1)
        .replacen("fy = -10.0", "fy = -1e12", 1);
    Model::parse(&text, "ok.toml", 4, 3).unwrap();
}
