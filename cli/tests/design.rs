//! `tendon design`: every emitted model evaluated again, independently, by `tendon solve`
//! at the scenario postures (the objective design.json claims must be what the model
//! gives), a one-value design against a brute-force grid of `tendon solve --set`, and bad
//! specifications refused by name.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use tendon_crosscheck::*;

fn tendon(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tendon"))
        .args(args)
        .output()
        .unwrap()
}

const FINGERS: [&str; 4] = ["index", "middle", "ring", "little"];

/// The five scenarios of the examples: each finger blocked at 20° while the others close to
/// 60°, and all at 40° — as (joint id, degrees).
fn scenarios() -> Vec<Vec<(String, f64)>> {
    let mut s: Vec<Vec<(String, f64)>> = (0..4)
        .map(|b| {
            FINGERS
                .iter()
                .enumerate()
                .map(|(k, f)| (format!("{f}_mcp"), if k == b { 20.0 } else { 60.0 }))
                .collect()
        })
        .collect();
    s.push(FINGERS.iter().map(|f| (format!("{f}_mcp"), 40.0)).collect());
    s
}

/// The FDP forces of `model` at each scenario, from `tendon solve`'s JSON (with `sets`).
fn solved_forces(model: &Path, sets: &[String]) -> Vec<[f64; 4]> {
    scenarios()
        .iter()
        .map(|s| {
            let mut args = vec!["solve".to_string(), model.display().to_string()];
            for (j, a) in s {
                args.push("--angle".into());
                args.push(format!("{j}={a}"));
            }
            for x in sets {
                args.push("--set".into());
                args.push(x.clone());
            }
            let o = Command::new(env!("CARGO_BIN_EXE_tendon"))
                .args(&args)
                .output()
                .unwrap();
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
            let force = |id: &str| {
                json["elements"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .find(|e| e["id"] == id)
                    .unwrap()["force"]
                    .as_f64()
                    .unwrap()
            };
            FINGERS.map(|f| force(&format!("fdp_{f}")))
        })
        .collect()
}

/// The worst scenario's weakest-over-strongest ratio, computed here.
fn worst_ratio(forces: &[[f64; 4]]) -> f64 {
    forces
        .iter()
        .map(|f| {
            f.iter().cloned().fold(f64::INFINITY, f64::min) / f.iter().cloned().fold(0.0, f64::max)
        })
        .fold(f64::INFINITY, f64::min)
}

fn design(spec: &Path, dir: &Path) -> serde_json::Value {
    let o = tendon(&[
        "design",
        spec.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_str(&std::fs::read_to_string(dir.join("design.json")).unwrap()).unwrap()
}

/// Both worked examples: the objective before (the model file as it is) and after (the
/// emitted model.toml), and every scenario's forces, are what `tendon solve` gives; the
/// design is feasible and no worse than the model it started from.
#[test]
fn the_claimed_objectives_are_what_tendon_solve_gives() {
    for (spec, model) in [
        ("human_pdm.toml", "ecrl_fdp_pdm.toml"),
        ("human_coupled.toml", "ecrl_fdp_coupled.toml"),
    ] {
        let dir = scratch(&format!("design-{spec}"));
        let json = design(&root().join("examples/design").join(spec), &dir);
        let fig = read_figure(&std::fs::read_to_string(dir.join("design.svg")).unwrap());
        fig.check_layout(spec); // before and after may coincide for a tendon
        assert_eq!(
            fig.legend.len(),
            10,
            "{spec}: five scenarios, before and after"
        );
        assert_eq!(
            fig.legend
                .values()
                .filter(|l| l.ends_with("(the worst)"))
                .count(),
            1
        );
        for f in FINGERS {
            assert!(
                fig.texts.iter().any(|t| *t == format!("fdp_{f}")),
                "{spec}: tick fdp_{f}"
            );
        }
        let before = solved_forces(&root().join("models/human").join(model), &[]);
        let after = solved_forces(&dir.join("model.toml"), &[]);
        let claimed = |k: &str| json[k].as_f64().unwrap();
        assert!(
            (worst_ratio(&before) - claimed("objective_before")).abs() <= 1e-12,
            "{spec}: before {} vs {json}",
            worst_ratio(&before)
        );
        assert!(
            (worst_ratio(&after) - claimed("objective_after")).abs() <= 1e-12,
            "{spec}: after {} vs {json}",
            worst_ratio(&after)
        );
        assert!(
            claimed("objective_after") >= claimed("objective_before"),
            "{spec}: {json}"
        );
        assert_eq!(json["feasible_after"], true);
        for (s, f) in json["scenarios"].as_array().unwrap().iter().zip(&after) {
            for (k, finger) in FINGERS.iter().enumerate() {
                let got = s["forces"][format!("fdp_{finger}")].as_f64().unwrap();
                assert!(
                    (got - f[k]).abs() <= 1e-12 * f[k],
                    "{spec} {}: {finger} {got} vs {}",
                    s["name"],
                    f[k]
                );
            }
        }
    }
}

/// One value, the index finger's suture tension of the coupled transfer: no point of a
/// 61-point grid of `tendon solve --set` over its range does better than the design (to the
/// grid's resolution), and the design's value is within one grid step of the grid's best.
#[test]
fn a_one_value_design_is_at_least_the_best_of_a_brute_force_grid() {
    let dir = scratch("design-grid");
    let spec = dir.join("spec.toml");
    let model = root().join("models/human/ecrl_fdp_coupled.toml");
    let mut text = format!(
        "model = {:?}\nforces = [\"fdp_index\", \"fdp_middle\", \"fdp_ring\", \"fdp_little\"]\n\
         [[value]]\nid = \"index\"\nlo = 0.188\nhi = 0.198\nset = [\"element.fdp_index.slack_length\"]\n",
        model.display().to_string()
    );
    for s in scenarios() {
        let angles: Vec<String> = s.iter().map(|(j, a)| format!("{j} = {a}")).collect();
        text += &format!("[[scenario]]\nangles = {{ {} }}\n", angles.join(", "));
    }
    std::fs::write(&spec, text).unwrap();
    let json = design(&spec, &dir.join("out"));
    let got = json["objective_after"].as_f64().unwrap();
    let value = json["values"]["index"].as_f64().unwrap();
    let (mut best, mut at) = (f64::NEG_INFINITY, 0.0);
    for i in 0..=60 {
        let v = 0.188 + 0.010 * i as f64 / 60.0;
        let r = worst_ratio(&solved_forces(
            &model,
            &[format!("element.fdp_index.slack_length={v}")],
        ));
        if r > best {
            (best, at) = (r, v);
        }
    }
    assert!(
        got >= best - 1e-9,
        "design {got} at {value}; grid best {best} at {at}"
    );
    assert!(
        (value - at).abs() <= 0.010 / 60.0 + 1e-9,
        "design at {value}, grid best at {at}"
    );
}

fn spec_with(dir: &Path, name: &str, body: &str) -> PathBuf {
    let p = dir.join(name);
    let model = root().join("models/human/ecrl_fdp_pdm.toml");
    std::fs::write(
        &p,
        format!("model = {:?}\n{body}", model.display().to_string()),
    )
    .unwrap();
    p
}

#[test]
fn bad_specifications_are_refused_by_name_and_write_nothing() {
    let dir = scratch("design-bad");
    let forces = "forces = [\"fdp_index\", \"fdp_middle\"]\n";
    let value = "[[value]]\nid = \"a\"\nlo = 0.002\nhi = 0.012\nset = [\"node.l1_radial.x\"]\n";
    let scenario = "[[scenario]]\nangles = { index_mcp = 20 }\n";
    for (body, says) in [
        (format!("{forces}{value}{scenario}colour = 1\n"), "unknown key `colour`"),
        (format!("forces = [\"fdp_thumb\", \"fdp_index\"]\n{value}{scenario}"), "no element \"fdp_thumb\""),
        (format!("forces = [\"fdp_index\"]\n{value}{scenario}"), "at least 2"),
        (format!("{forces}objective = \"best\"\n{value}{scenario}"), "expected \"worst_ratio\" or \"share_spread\""),
        (format!("{forces}{value}[[scenario]]\nangles = {{ knee = 20 }}\n"), "no joint \"knee\""),
        (format!("{forces}{value}[[scenario]]\nangles = {{ index_mcp = 200 }}\n"), "outside [-180, 180]"),
        (format!("{forces}{scenario}"), "no [[value]]"),
        (format!("{forces}{value}"), "no [[scenario]]"),
        (format!("{forces}[[value]]\nid = \"a\"\nlo = 0.012\nhi = 0.002\nset = [\"node.l1_radial.x\"]\n{scenario}"), "empty or inverted"),
        (format!("{forces}[[value]]\nid = \"a\"\nlo = 0.002\nhi = 0.012\nset = [\"node.nowhere.x\"]\n{scenario}"), "no node with id \"nowhere\""),
        (format!("{forces}[[value]]\nid = \"a\"\nlo = 0.002\nhi = 0.012\nset = [{{ name = \"node.l1_radial.x\", scale = 0 }}]\n{scenario}"), "scale = 0"),
        (format!("{forces}drawn = [\"element.nope.slack_length\"]\n{value}{scenario}"), "no element with id \"nope\""),
        (format!("{forces}[constraints]\nmax_size = 3\n{value}{scenario}"), "unknown key `max_size`"),
        (format!("{forces}[constraints]\nmargin = 0.7\n{value}{scenario}"), "margin = 0.7 must be in (0, 0.5)"),
        (format!("forces = [\"fdp_index\", \"fdp_index\"]\n{value}{scenario}"), "names \"fdp_index\" twice"),
        (format!("{forces}{value}[[value]]\nid = \"b\"\nlo = 0.002\nhi = 0.012\nset = [\"node.l1_radial.x\"]\n{scenario}"), "node.l1_radial.x is set twice"),
        (format!("{forces}[[value]]\nid = \"a\"\nlo = -0.1\nhi = 0.2\nset = [\"element.fdp_index.slack_length\"]\n{scenario}"), "at lo = -0.1, element.fdp_index.slack_length = -0.1 is refused"),
    ] {
        let spec = spec_with(&dir, "spec.toml", &body);
        let out = dir.join("never");
        let o = tendon(&["design", spec.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{body}: {err}");
        assert!(err.contains(says), "{says:?} not in: {err}\n{body}");
        assert!(!out.exists());
    }
}

/// Designed without a margin, the PDM's level-2 struts run onto the level-1 strut's nodes
/// (the apex offset of a differential goes to zero, its triangle to collinear): the design
/// says it sits on a knife edge, names the value, and the model written solves.
#[test]
fn a_design_on_a_knife_edge_says_so() {
    let dir = scratch("design-knife");
    let spec = root().join("examples/design/human_pdm.toml");
    let text = std::fs::read_to_string(&spec)
        .unwrap()
        .replace(
            "model = \"../../models/",
            &format!("model = \"{}/models/", root().display()),
        )
        .replace("lo = 0.010 ", "lo = 0.004 ");
    let wide = dir.join("wide.toml");
    std::fs::write(&wide, text.replace("[[value]]\nid = \"level1_half_length\"", "[[value]]\nid = \"level1_apex_offset\"\nlo = 0.002\nhi = 0.03\nset = [\"node.l1_radial.x\", \"node.l1_ulnar.x\"]\n\n[[value]]\nid = \"level1_half_length\"")).unwrap();
    let out = dir.join("out");
    let o = tendon(&[
        "design",
        wide.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("design.json")).unwrap()).unwrap();
    assert!(!json["fragile"].as_array().unwrap().is_empty(), "{json}");
    assert!(err.contains("sits on a knife edge"), "{err}");
    solved_forces(&out.join("model.toml"), &[]);
}
