//! The FMUs (`cargo xtask fmu`) in fmpy, the independent FMI importer
//! (`tests/python/fmu_check.py`), both FMI 2.0 and FMI 3.0: `fmpy validate` finds no
//! problem; a posture sweep on postures drawn at random matches `tendon solve` on the
//! same postures, both right after the angles are set and after a step; FMU state get/set
//! and serialize/deserialize (into another instance) replay bit-identically; two
//! instances stepping interleaved equal each alone; bad input and wrong call order fail
//! with a logged reason and the instance works again after Reset.

use std::path::{Path, PathBuf};
use std::process::Command;
use tendon_crosscheck::root;
use tendon_crosscheck::*;

fn build_fmus() {
    let s = Command::new(env!("CARGO"))
        .args(["xtask", "fmu"])
        .current_dir(root())
        .status()
        .expect("cargo xtask fmu");
    assert!(s.success(), "cargo xtask fmu failed");
}

fn solve(path: &Path) -> serde_json::Value {
    let o = Command::new(env!("CARGO_BIN_EXE_tendon"))
        .arg("solve")
        .arg(path)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{}: {}",
        path.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

/// The packaged example with its two fingertips moved by their joints (flexors, 1 cm moment
/// arm, along −x), for `tendon solve`.
fn posed_model(dir: &Path, k: usize, angles: &[f64]) -> PathBuf {
    let text =
        std::fs::read_to_string(root().join("models/muscle/ecrl_to_two_tendons.toml")).unwrap();
    let mut moved = 0;
    let out: Vec<String> = text
        .lines()
        .map(|line| {
            match [("x = 0.315", angles[0]), ("x = 0.318", angles[1])]
                .iter()
                .find(|(old, _)| line == *old)
            {
                Some((old, a)) => {
                    moved += 1;
                    format!("x = {:?}", old[4..].parse::<f64>().unwrap() - 0.01 * a)
                }
                None => line.to_string(),
            }
        })
        .collect();
    assert_eq!(moved, 2, "the example's fingertip lines changed");
    let out = out.join("\n");
    let p = dir.join(format!("posture{k}.toml"));
    std::fs::write(&p, out).unwrap();
    p
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale
}

fn check(version: u32) {
    let dir = scratch(&format!("fmu-fmpy-{version}"));
    let mut rng = Rng(0xf00d + version as u64);
    let postures: Vec<[f64; 2]> = (0..8)
        .map(|_| [rng.range(-0.6, 0.8), rng.range(-0.6, 0.8)])
        .collect();
    let fmu = root().join(format!("target/fmu/fmi{version}/TendonNetwork.fmu"));
    let q = serde_json::json!({
        "fmu": fmu, "version": version,
        "postures": postures,
        "parameters": {"fibers.force_velocity": false},
    });
    std::fs::write(dir.join("q.json"), q.to_string()).unwrap();
    python(
        "fmu_check.py",
        &[
            dir.join("q.json").to_str().unwrap(),
            dir.join("out.json").to_str().unwrap(),
        ],
    );
    let out: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out.json")).unwrap()).unwrap();
    assert_eq!(
        out["problems"],
        serde_json::json!([]),
        "fmpy validate (FMI {version})"
    );

    // The sweep: the muscle is held at its steady activation with isometric fibers, so
    // each posture's outputs are that posture's static equilibrium.
    let mut worst: f64 = 0.0;
    for (k, p) in postures.iter().enumerate() {
        let reference = solve(&posed_model(&dir, k, p));
        assert_eq!(reference["converged"], true);
        let el = |i: usize| reference["elements"][i]["force"].as_f64().unwrap();
        let reaction = |id: &str, c: &str| {
            reference["reactions"]
                .as_array()
                .unwrap()
                .iter()
                .find(|r| r["node"] == id)
                .unwrap()[c]
                .as_f64()
                .unwrap()
        };
        for when in ["before_step", "after_step"] {
            let o = &out[when][k];
            let f = |n: &str| {
                o[n].as_f64()
                    .unwrap_or_else(|| panic!("{n} missing in {o}"))
            };
            let pairs = [
                (f("muscle.ecrl.force"), el(0)),
                (f("tendon.tendon_index.force"), el(1)),
                (f("tendon.tendon_middle.force"), el(2)),
                (
                    f("muscle.ecrl.fiber_length") * 1e3,
                    reference["elements"][0]["fiber_length"].as_f64().unwrap() * 1e3,
                ),
                // Torque = moment arm × the reaction along the joint's direction (+x).
                (
                    f("joint.index_mcp.torque") * 100.0,
                    0.01 * reaction("tip_index", "fx") * 100.0,
                ),
                (
                    f("joint.middle_mcp.torque") * 100.0,
                    0.01 * reaction("tip_middle", "fx") * 100.0,
                ),
                // The force on the endpoint is the negative of the support reaction.
                (f("node.tip_index.force_y"), -reaction("tip_index", "fy")),
                (f("node.origin.force_x"), -reaction("origin", "fx")),
            ];
            for (j, (ours, theirs)) in pairs.iter().enumerate() {
                let d = rel(*ours, *theirs, 304.9);
                worst = worst.max(d);
                assert!(d <= 1e-9, "FMI {version} posture {k} ({when}) quantity {j}: FMU {ours} vs tendon solve {theirs}");
            }
            assert_eq!(o["solver.converged"], true);
        }
    }
    eprintln!(
        "FMI {version}: {} postures, worst difference from tendon solve {worst:.1e} of F_max",
        postures.len()
    );

    let s = &out["state"];
    assert_eq!(
        s["first"], s["after_set"],
        "FMI {version}: get/set FMU state does not replay"
    );
    assert_eq!(
        s["first"], s["after_deserialize_elsewhere"],
        "FMI {version}: serialized state does not replay in another instance"
    );
    let first: Vec<f64> = s["first"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(
        first.windows(2).any(|w| w[0] != w[1]),
        "the replayed run must be dynamic"
    );
    assert_eq!(
        out["interleaved"], out["separate"],
        "FMI {version}: instances interfere"
    );

    let lg = &out["logging"];
    assert_eq!(
        lg["quiet"], 0,
        "FMI {version}: debug logging off, yet messages"
    );
    assert!(
        lg["calls"]
            .as_array()
            .unwrap()
            .iter()
            .any(|m| m.as_str().unwrap().contains("DoStep")),
        "FMI {version}: logCalls on, no DoStep message: {lg}"
    );
    assert_eq!(lg["solver"], 0, "FMI {version}: logSolver was not enabled");
    // An unknown category is skipped with a Warning (fmpy raises only above it).
    assert_eq!(lg["unknown"], "ok");
    assert!(
        lg["unknown_logged"]
            .as_array()
            .unwrap()
            .iter()
            .any(|m| m[0] == 1 && m[1].as_str().unwrap().contains("noSuchCategory")),
        "FMI {version}: {lg}"
    );

    let drive = &out["drive"];
    assert!(
        drive["too_long"].as_str().unwrap().contains("(discard)"),
        "FMI {version}: a pulse longer than its period: {drive}"
    );
    assert!(
        drive["logged"]
            .as_array()
            .unwrap()
            .iter()
            .any(|m| m.as_str().unwrap().contains("FES inputs refused")),
        "FMI {version}: {drive}"
    );
    assert_eq!(drive["corrected"], "ok", "FMI {version}: {drive}");
    assert_eq!(drive["reordered"], "ok", "FMI {version}: {drive}");

    for b in out["bad"].as_array().unwrap() {
        let label = b["case"].as_str().unwrap();
        assert_ne!(b["status"], "ok", "FMI {version}: {label} was accepted");
        // A value the model refuses is Discard: the instance goes on without a Reset.
        let value = ["NaN joint angle", "excitation 1.5", "negative pulse width"].contains(&label);
        let status = b["status"].as_str().unwrap();
        assert_eq!(
            status.contains("status 2") || status.contains("(discard)"),
            value,
            "FMI {version}: {label}: {status}"
        );
        if value {
            assert_eq!(
                b["went_on"], "ok",
                "FMI {version}: {label}: the instance stopped"
            );
        } else {
            assert_ne!(
                b["went_on"], "ok",
                "FMI {version}: {label}: went on after an Error"
            );
        }
        assert!(
            !b["logged"].as_array().unwrap().is_empty(),
            "FMI {version}: {label}: no reason logged"
        );
        assert_eq!(
            b["recovered"], "ok",
            "FMI {version}: {label}: instance not usable after Reset"
        );
        // A file that is not a model file is never quoted: not its lines, not the
        // environment behind /proc/self/environ.
        for m in b["logged"].as_array().unwrap() {
            let m = m.as_str().unwrap();
            assert!(
                !m.contains("TENDON_SECRET_LINE"),
                "FMI {version}: {label}: the message quotes the file: {m}"
            );
            for e in out["environment"].as_array().unwrap() {
                assert!(
                    !m.contains(e.as_str().unwrap()),
                    "FMI {version}: {label}: the message quotes the environment: {m}"
                );
            }
        }
        eprintln!("FMI {version}: {label}: {}", b["logged"][0]);
    }
}

#[test]
fn fmus_in_fmpy() {
    if !tendon_crosscheck::need(
        tendon_crosscheck::Tool::Python(&["fmpy", "numpy"]),
        "fmus_in_fmpy",
    ) {
        return;
    }
    build_fmus();
    check(2);
    check(3);
}

/// The FMU built for the human hierarchical-PDM model (`cargo xtask fmu --model
/// models/human/ecrl_fdp_pdm.toml`): fmpy validates both versions, and at a posture drawn
/// at random its finger forces equal `tendon solve` on the same posture.
#[test]
fn human_pdm_fmu_matches_tendon_solve() {
    if !tendon_crosscheck::need(
        tendon_crosscheck::Tool::Python(&["fmpy", "numpy"]),
        "human_pdm_fmu_matches_tendon_solve",
    ) {
        return;
    }
    let dir = scratch("fmu-human");
    let model = root().join("models/human/ecrl_fdp_pdm.toml");
    let s = Command::new(env!("CARGO"))
        .args(["xtask", "fmu", "--model"])
        .arg(&model)
        .arg("--out")
        .arg(&dir)
        .current_dir(root())
        .status()
        .unwrap();
    assert!(s.success());
    let mut rng = Rng(0x4a4d);
    let angles: Vec<f64> = (0..4).map(|_| rng.range(-0.2, 0.9)).collect();
    let fingers = ["index", "middle", "ring", "little"];
    // The posture as a model file: each fingertip moved back along its tendon (a flexor) by
    // 1 cm × angle.
    let text = std::fs::read_to_string(&model).unwrap();
    let (mut posed, mut current) = (String::new(), String::new());
    for line in text.lines() {
        if let Some(id) = line.strip_prefix("id = \"") {
            current = id.split('"').next().unwrap().to_string();
        }
        match fingers.iter().position(|f| current == format!("tip_{f}")) {
            Some(k) if line.starts_with("x = ") => {
                posed += &format!(
                    "x = {:?}\n",
                    line[4..].parse::<f64>().unwrap() - 0.01 * angles[k]
                )
            }
            _ => posed += &format!("{line}\n"),
        }
    }
    std::fs::write(dir.join("posed.toml"), posed).unwrap();
    let reference = solve(&dir.join("posed.toml"));
    for version in [2, 3] {
        // Its own identifier, so it does not overwrite the default model's FMU.
        assert!(!dir.join(format!("fmi{version}/TendonNetwork.fmu")).exists());
        let fmu = dir.join(format!("fmi{version}/TendonEcrlFdpPdm.fmu"));
        let script = format!(
            "import json, fmpy\nfrom fmpy.validation import validate_fmu\np = {fmu:?}\nmd = fmpy.read_model_description(p)\nprint(json.dumps({{'id': md.coSimulation.modelIdentifier, 'about': [md.version, md.author, md.license, md.copyright], 'problems': [str(x) for x in validate_fmu(p)], 'r': fmpy.simulate_fmu(p, stop_time=0.001, step_size=0.001, start_values={{{}, 'fibers.force_velocity': False}}, output=[{}])[-1].tolist()}}))",
            fingers.iter().zip(&angles).map(|(f, a)| format!("'joint.{f}_mcp.angle': {a:?}")).collect::<Vec<_>>().join(", "),
            fingers.iter().map(|f| format!("'tendon.fdp_{f}.force'")).collect::<Vec<_>>().join(", ")
        );
        let o = Command::new(root().join(".venv/bin/python"))
            .arg("-c")
            .arg(&script)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(
            o.stdout
                .split(|b| *b == b'\n')
                .rfind(|l| l.starts_with(b"{"))
                .unwrap(),
        )
        .unwrap();
        assert_eq!(v["problems"], serde_json::json!([]), "FMI {version}");
        assert_eq!(v["id"], "TendonEcrlFdpPdm", "FMI {version}");
        let about = v["about"].as_array().unwrap();
        assert_eq!(about[0], env!("CARGO_PKG_VERSION"));
        assert_eq!(about[2], "MIT OR Apache-2.0");
        assert!(
            about
                .iter()
                .all(|a| a.as_str().is_some_and(|a| !a.is_empty())),
            "version, author, license, copyright: {about:?}"
        );
        for (k, f) in fingers.iter().enumerate() {
            let ours = v["r"][1 + k].as_f64().unwrap();
            let theirs = reference["elements"]
                .as_array()
                .unwrap()
                .iter()
                .find(|e| e["id"] == format!("fdp_{f}"))
                .unwrap()["force"]
                .as_f64()
                .unwrap();
            assert!(
                (ours - theirs).abs() <= 1e-9 * 304.9,
                "FMI {version} {f}: FMU {ours} vs tendon solve {theirs}"
            );
        }
    }
}
