//! `tendon solve` against an independent solver (SciPy minimising the potential energy,
//! `tests/python/energy_min.py`) on random networks, and the JSON contract (docs/cli.md).

use std::process::Command;
use tendon_crosscheck::*;

fn solve(path: &std::path::Path) -> serde_json::Value {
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

/// `tendon solve`'s JSON whether or not it found an equilibrium (exit 0 or 2, matching).
fn solve_any(path: &std::path::Path) -> serde_json::Value {
    let o = Command::new(env!("CARGO_BIN_EXE_tendon"))
        .arg("solve")
        .arg(path)
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        o.status.code(),
        Some(if v["converged"] == true { 0 } else { 2 }),
        "{}",
        path.display()
    );
    v
}

fn compare_with_scipy(seed: u64, count: usize, struts: bool) {
    compare_with_scipy_shaped(seed, count, struts, &NetworkShape::default());
}

fn compare_with_scipy_shaped(seed: u64, count: usize, struts: bool, shape: &NetworkShape) {
    let dir = scratch(&format!("solve-scipy-{seed}"));
    let mut rng = Rng(seed);
    let (mut compared, mut worst_x, mut worst_f, mut inverted) = (0, 0.0f64, 0.0f64, 0);
    for case in 0..count {
        let toml = random_network_toml_with(&mut rng, struts, shape);
        let model = dir.join(format!("net{case}.toml"));
        std::fs::write(&model, &toml).unwrap();
        let reference = dir.join(format!("scipy{case}.json"));
        python(
            "energy_min.py",
            &[model.to_str().unwrap(), reference.to_str().unwrap()],
        );
        let r: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&reference).unwrap()).unwrap();
        if r["ok"] != true {
            // SciPy found no accurate minimum (e.g. a load that nothing taut resists);
            // such cases are not references.
            eprintln!(
                "case {case}: scipy not converged (gradient {}), skipped",
                r["gradient"]
            );
            continue;
        }
        if r["inverted"] == true {
            // The unconstrained minimum flips a strut through a node that pulls on both its
            // ends, which the model forbids (README, "The implant never passes through its
            // tendons"): no reference. Ours must then keep every triangle, or report no
            // equilibrium.
            let ours = solve_any(&model);
            if ours["converged"] == true {
                for t in r["triangles"].as_array().unwrap() {
                    let node = |k: usize| {
                        let n = &ours["nodes"][t[k].as_u64().unwrap() as usize];
                        [n["x"].as_f64().unwrap(), n["y"].as_f64().unwrap()]
                    };
                    let (p, q, s) = (node(0), node(1), node(2));
                    let c = (q[0] - p[0]) * (s[1] - p[1]) - (q[1] - p[1]) * (s[0] - p[0]);
                    assert!(
                        if t[3] == true { c > 0.0 } else { c < 0.0 },
                        "case {case}: converged with an inverted strut triangle {t}\n{toml}"
                    );
                }
            }
            inverted += 1;
            eprintln!(
                "case {case}: scipy's minimum inverts a strut triangle; ours converged: {}",
                ours["converged"]
            );
            continue;
        }
        let ours = solve(&model);
        assert_eq!(ours["converged"], true, "case {case}: {ours}\n{toml}");
        let scale = r["scale"].as_f64().unwrap();
        for (i, p) in r["positions"].as_array().unwrap().iter().enumerate() {
            let n = &ours["nodes"][i];
            for (c, key) in ["x", "y"].iter().enumerate() {
                let d = (n[key].as_f64().unwrap() - p[c].as_f64().unwrap()).abs() / scale;
                worst_x = worst_x.max(d);
                assert!(
                    d <= 1e-6,
                    "case {case} node {i} {key}: ours {} scipy {}\n{toml}",
                    n[key],
                    p[c]
                );
            }
        }
        let forces: Vec<f64> = r["forces"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| f.as_f64().unwrap())
            .collect();
        let fmax = forces.iter().fold(0.0f64, |m, f| m.max(f.abs()));
        for (e, f) in forces.iter().enumerate() {
            let el = &ours["elements"][e];
            let d = (el["force"].as_f64().unwrap() - f).abs() / f.abs().max(1e-3 * fmax);
            worst_f = worst_f.max(d);
            assert!(
                d <= 1e-6,
                "case {case} element {e}: ours {} scipy {f}\n{toml}",
                el["force"]
            );
            assert_eq!(
                el["slack"],
                *f == 0.0 && el["force"] == 0.0,
                "case {case} element {e}"
            );
        }
        compared += 1;
    }
    eprintln!("{compared}/{count} networks compared (struts: {struts}; {inverted} whose unconstrained minimum inverts a strut triangle); worst position {worst_x:.1e} of the model size, worst force {worst_f:.1e} relative");
    assert!(
        (compared + inverted) * 10 >= count * 9 && compared * 5 >= count * 3,
        "only {compared} of {count} references usable ({inverted} inverted)"
    );
}

#[test]
fn random_tendon_networks_match_scipy_energy_minimum() {
    if !tendon_crosscheck::need(
        tendon_crosscheck::Tool::Python(&["numpy", "scipy"]),
        "random_tendon_networks_match_scipy_energy_minimum",
    ) {
        return;
    }
    compare_with_scipy(0x7e4d_0001, 40, false);
}

#[test]
fn random_networks_with_struts_match_scipy_energy_minimum() {
    if !tendon_crosscheck::need(
        tendon_crosscheck::Tool::Python(&["numpy", "scipy"]),
        "random_networks_with_struts_match_scipy_energy_minimum",
    ) {
        return;
    }
    compare_with_scipy(0x7e4d_0002, 30, true);
}

/// Harder tendon-only networks: up to 10 free nodes, loads up to 1000 against
/// stiffnesses down to 10 (large displacements), tendons up to 30% too long at the start.
/// The energy is convex, so the minimum is unique and must agree.
#[test]
fn large_displacement_tendon_networks_match_scipy_energy_minimum() {
    if !tendon_crosscheck::need(
        tendon_crosscheck::Tool::Python(&["numpy", "scipy"]),
        "large_displacement_tendon_networks_match_scipy_energy_minimum",
    ) {
        return;
    }
    let shape = NetworkShape {
        max_free: 10,
        stiffness: (10.0, 10000.0),
        load: 1000.0,
        slack_ratio: (1.0, 1.3),
    };
    compare_with_scipy_shaped(0x7e4d_0003, 30, false, &shape);
}

#[test]
fn json_follows_the_contract() {
    let dir = scratch("solve-json");
    let model = dir.join("y.toml");
    std::fs::write(
        &model,
        "[[node]]\nid = 0\nx = 0.0\ny = -5.0\n[[node]]\nid = \"toe\"\nx = 0.0\ny = 0.0\nfixed = true\n\
         [[element]]\nid = 7\nfrom = 0\nto = \"toe\"\nkind = \"tendon\"\nstiffness = 200.0\n[[load]]\nnode = 0\nfy = -50.0\n",
    )
    .unwrap();
    let v = solve(&model);
    let keys: Vec<&String> = v.as_object().unwrap().keys().collect();
    assert_eq!(
        keys,
        [
            "converged",
            "iterations",
            "residual",
            "nodes",
            "elements",
            "reactions",
            "torques"
        ]
    );
    assert_eq!(v["torques"], serde_json::json!([]), "no joints, no torques");
    assert_eq!(v["nodes"][0]["id"], 0);
    assert_eq!(v["nodes"][1]["id"], "toe");
    assert_eq!(v["elements"][0]["id"], 7);
    // Closed form: T = F, the node hangs 5 + F/k below the toe; the support holds F.
    assert!((v["elements"][0]["force"].as_f64().unwrap() - 50.0).abs() < 1e-9);
    assert!((v["elements"][0]["length"].as_f64().unwrap() - 5.25).abs() < 1e-9);
    assert!((v["nodes"][0]["y"].as_f64().unwrap() + 5.25).abs() < 1e-9);
    assert_eq!(v["elements"][0]["slack"], false);
    assert_eq!(v["reactions"].as_array().unwrap().len(), 1);
    assert_eq!(v["reactions"][0]["node"], "toe");
    assert!((v["reactions"][0]["fy"].as_f64().unwrap() - 50.0).abs() < 1e-9);
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[[node]]\nid = 0\nx = 0.0\ny = 0.0\nwidth = 3\n").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_tendon"))
        .arg("solve")
        .arg(&bad)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("bad.toml:5") && e.contains("width"), "{e}");
    assert!(o.stdout.is_empty());
}

/// `tendon solve` on a model without an equilibrium: the JSON is printed, `converged` is
/// false, the exit status is 2 (README, `tendon solve`), and the warning tells why.
#[test]
fn no_equilibrium_prints_the_json_and_exits_2() {
    let dir = scratch("solve-no-equilibrium");
    // No fixed node: the loaded node pulls the whole network away.
    let p = dir.join("floating.toml");
    std::fs::write(&p, "[[node]]\nid = \"a\"\nx = 0.0\ny = 0.0\n\n[[node]]\nid = \"b\"\nx = 0.0\ny = 1.0\n\n[[element]]\nid = \"t\"\nfrom = \"a\"\nto = \"b\"\nkind = \"tendon\"\nstiffness = 100.0\n\n[[load]]\nnode = \"b\"\nfy = 10.0\n").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_tendon"))
        .arg("solve")
        .arg(&p)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["converged"], false, "{v}");
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("no equilibrium") && e.contains("exit status 2"),
        "{e}"
    );
    if v["iterations"].as_u64().unwrap() < 100 {
        assert!(!e.contains("all 100 iterations"), "{e}");
    }
}

/// A tendon of the largest stiffness a model file accepts (1e12) under a 10 N load:
/// whatever the solver reports, "converged" must mean the balance holds against the forces
/// acting, re-derived here from the JSON. Beyond 1e12 the file is refused, naming the line.
#[test]
fn converged_means_balanced_even_for_extreme_stiffness() {
    let dir = scratch("solve-stiff");
    for k in ["1e308", "1e200"] {
        let p = dir.join(format!("stiff-{k}.toml"));
        std::fs::write(&p, format!("[[node]]\nid = \"toe\"\nx = 0.0\ny = 0.0\nfixed = true\n\n[[node]]\nid = \"m\"\nx = 0.0\ny = -5.0\n\n[[element]]\nid = \"t\"\nfrom = \"m\"\nto = \"toe\"\nkind = \"tendon\"\nstiffness = {k}\nslack_length = 4.999\n")).unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_tendon"))
            .arg("solve")
            .arg(&p)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "k = {k}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(
            e.contains(&format!(":17: element.stiffness = {k} is beyond ±1e12")),
            "{e}"
        );
    }
    for k in ["1e12", "1e6"] {
        let p = dir.join(format!("stiff-{k}.toml"));
        std::fs::write(&p, format!("[[node]]\nid = \"toe\"\nx = 0.0\ny = 0.0\nfixed = true\n\n[[node]]\nid = \"m\"\nx = 0.0\ny = -5.0\n\n[[element]]\nid = \"t\"\nfrom = \"m\"\nto = \"toe\"\nkind = \"tendon\"\nstiffness = {k}\nslack_length = 4.999\n\n[[load]]\nnode = \"m\"\nfy = -10.0\n")).unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_tendon"))
            .arg("solve")
            .arg(&p)
            .output()
            .unwrap();
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let converged = v["converged"] == true;
        assert_eq!(
            o.status.code(),
            Some(if converged { 0 } else { 2 }),
            "k = {k}: {v}"
        );
        if converged {
            // The tendon carries the load and the support takes it.
            let f = v["elements"][0]["force"].as_f64().unwrap();
            let fy = v["reactions"][0]["fy"].as_f64().unwrap();
            assert!(
                (f - 10.0).abs() <= 1e-6 && (fy - 10.0).abs() <= 1e-6,
                "k = {k}: converged but unbalanced: {v}"
            );
        }
        eprintln!("k = {k}: converged {converged}, residual {}", v["residual"]);
    }
}

/// `tendon solve` with `args` (the model path among them), its stdout as text, and its exit
/// status; `stdin` is fed to it.
fn tendon_solve(args: &[&str], stdin: Option<&str>) -> (String, String, Option<i32>) {
    use std::io::Write;
    let mut child = Command::new(env!("CARGO_BIN_EXE_tendon"))
        .arg("solve")
        .args(args)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    if let Some(text) = stdin {
        child
            .stdin
            .take()
            .unwrap()
            .write_all(text.as_bytes())
            .unwrap();
    }
    drop(child.stdin.take());
    let o = child.wait_with_output().unwrap();
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        o.status.code(),
    )
}

/// The thesis PDM with anatomical slack lengths posed by `--angle` against the same model
/// posed by hand: each joint's node moved, in the file, to `neutral + moment_arm · θ ·
/// direction` (models/README.md's joint), and solved at 0°. Positions and forces agree to
/// rounding, and each torque is re-derived from the printed reaction at its node:
/// `moment_arm · (reaction · direction)` (an extensor's sign), in N·m through `[units]
/// length`.
#[test]
fn an_angle_poses_the_joint_as_moving_its_node_by_hand_and_the_torque_is_the_reactions_moment() {
    let file = root().join("models/thesis/pdm_anatomical.toml");
    let text = std::fs::read_to_string(&file).unwrap();
    let doc: toml::Table = text.parse().unwrap();
    let unit = doc["units"]["length"].as_float().unwrap();
    let (toe1, toe2) = (25.0f64, -15.0f64);
    let (out, err, code) = tendon_solve(
        &[
            file.to_str().unwrap(),
            "--angle",
            &format!("toe1_mtp={toe1}"),
            "--angle",
            &format!("toe2_mtp={toe2}"),
        ],
        None,
    );
    assert_eq!(code, Some(0), "{err}");
    let posed: serde_json::Value = serde_json::from_str(&out).unwrap();
    // The same posture by hand.
    let mut by_hand = doc.clone();
    let mut arms = Vec::new();
    for (joint, deg) in [("toe1_mtp", toe1), ("toe2_mtp", toe2)] {
        let j = doc["joint"]
            .as_array()
            .unwrap()
            .iter()
            .find(|j| j["id"].as_str() == Some(joint))
            .unwrap();
        let node = j["node"].as_str().unwrap();
        let arm = j["moment_arm"].as_float().unwrap();
        assert_eq!(j["action"].as_str(), Some("extensor"));
        let dir: Vec<f64> = j["direction"]
            .as_array()
            .unwrap()
            .iter()
            .map(|d| d.as_float().or(d.as_integer().map(|i| i as f64)).unwrap())
            .collect();
        let excursion = arm * deg.to_radians();
        for n in by_hand["node"].as_array_mut().unwrap() {
            if n["id"].as_str() == Some(node) {
                let t = n.as_table_mut().unwrap();
                let (x, y) = (t["x"].as_float().unwrap(), t["y"].as_float().unwrap());
                t.insert("x".into(), (x + excursion * dir[0]).into());
                t.insert("y".into(), (y + excursion * dir[1]).into());
            }
        }
        arms.push((node.to_string(), arm, dir));
    }
    by_hand.remove("joint");
    let hand = scratch("solve-angle").join("by_hand.toml");
    std::fs::write(&hand, toml::to_string(&by_hand).unwrap()).unwrap();
    let reference = solve(&hand);
    for (a, b) in posed["elements"]
        .as_array()
        .unwrap()
        .iter()
        .zip(reference["elements"].as_array().unwrap())
    {
        let (fa, fb) = (a["force"].as_f64().unwrap(), b["force"].as_f64().unwrap());
        assert!((fa - fb).abs() <= 1e-9 * 100.0, "{a} vs {b}");
    }
    for ((node, arm, dir), t) in arms.iter().zip(posed["torques"].as_array().unwrap()) {
        let r = posed["reactions"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["node"].as_str() == Some(node))
            .unwrap();
        let along = r["fx"].as_f64().unwrap() * dir[0] + r["fy"].as_f64().unwrap() * dir[1];
        let want = arm * along * unit;
        let got = t["torque"].as_f64().unwrap();
        assert!(
            (got - want).abs() <= 1e-12 * want.abs().max(1.0),
            "{t}: {want}"
        );
    }
}

/// `--set` gives the JSON of the model file edited by hand, `-` reads the model from
/// standard input, and a refused change or angle names itself and prints nothing.
#[test]
fn set_and_stdin_are_the_file_edited_by_hand_and_refusals_name_the_change() {
    let file = root().join("models/thesis/pdm.toml");
    let text = std::fs::read_to_string(&file).unwrap();
    let edited = text.replace("stiffness = 5000.0", "stiffness = 4000.0");
    assert_ne!(edited, text);
    let hand = scratch("solve-set").join("edited.toml");
    std::fs::write(&hand, &edited).unwrap();
    let (want, _, _) = tendon_solve(&[hand.to_str().unwrap()], None);
    let (set, err, code) = tendon_solve(
        &[
            file.to_str().unwrap(),
            "--set",
            "element.implant.stiffness=4000",
        ],
        None,
    );
    assert_eq!((set.as_str(), code), (want.as_str(), Some(0)), "{err}");
    let (piped, err, code) = tendon_solve(&["-"], Some(&edited));
    assert_eq!((piped.as_str(), code), (want.as_str(), Some(0)), "{err}");
    for (args, says) in [
        (
            vec!["--set", "element.implant.stiffness=-4"],
            "\"element.implant.stiffness\" = -4: element.stiffness = -4 must be > 0",
        ),
        (
            vec!["--set", "element.nope.stiffness=4"],
            "no element with id \"nope\"",
        ),
        (
            vec!["--set", "element.implant.stiffness"],
            "expected NAME=VALUE",
        ),
        (vec!["--angle", "toe9=3"], "the model has no joints"),
    ] {
        let mut all = vec![file.to_str().unwrap()];
        all.extend(args.iter());
        let (out, err, code) = tendon_solve(&all, None);
        assert_eq!((out.as_str(), code), ("", Some(1)), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
    let anatomical = root().join("models/thesis/pdm_anatomical.toml");
    let (out, err, code) = tendon_solve(
        &[anatomical.to_str().unwrap(), "--angle", "toe1_mtp=200"],
        None,
    );
    assert_eq!((out.as_str(), code), ("", Some(1)));
    assert!(
        err.contains("joint \"toe1_mtp\" angle = 3.49") && err.contains("outside"),
        "{err}"
    );
}

/// A batch of postures gives, row by row, what one solve at each posture gives (to the
/// solver's tolerance: each row starts from the one before), with the joints the file
/// does not name at `--angle`'s value.
#[test]
fn a_batch_row_is_the_single_solve_of_its_posture() {
    let file = root().join("models/thesis/pdm_anatomical.toml");
    let model = file.to_str().unwrap();
    let csv = scratch("solve-batch").join("postures.csv");
    std::fs::write(&csv, "toe1_mtp\n-20\n0\n15\n40\n").unwrap();
    let (out, err, code) = tendon_solve(
        &[
            model,
            "--postures",
            csv.to_str().unwrap(),
            "--angle",
            "toe2_mtp=10",
        ],
        None,
    );
    assert_eq!(code, Some(0), "{err}");
    let mut lines = out.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        &header[..5],
        [
            "toe1_mtp_deg",
            "toe2_mtp_deg",
            "converged",
            "iterations",
            "residual"
        ]
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 4);
    for (row, toe1) in rows.iter().zip(["-20", "0", "15", "40"]) {
        assert_eq!((row[0], row[1], row[2]), (toe1, "10", "true"));
        let (one, _, _) = tendon_solve(
            &[
                model,
                "--angle",
                &format!("toe1_mtp={toe1}"),
                "--angle",
                "toe2_mtp=10",
            ],
            None,
        );
        let v: serde_json::Value = serde_json::from_str(&one).unwrap();
        let forces = v["elements"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| e["force"].as_f64().unwrap());
        let torques = v["torques"]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| t["torque"].as_f64().unwrap());
        for (i, want) in forces.chain(torques).enumerate() {
            let got: f64 = row[5 + i].parse().unwrap();
            assert!(
                (got - want).abs() <= 1e-8 * 100.0,
                "toe1 {toe1}, column {}: {got} vs {want}",
                header[5 + i]
            );
        }
    }
}

/// A muscle–tendon unit shorter than its tendon's slack length has no internal equilibrium:
/// the forces balance (residual 0) but there is no equilibrium, and the warning says which
/// of the reasons it is rather than "no progress".
#[test]
fn a_muscle_without_internal_equilibrium_is_named_as_the_reason() {
    let file = root().join("models/human/ecrl_fdp_pdm.toml");
    let (out, err, code) = tendon_solve(
        &[
            file.to_str().unwrap(),
            "--set",
            "element.ecrl.tendon_slack_length=0.4",
        ],
        None,
    );
    assert_eq!(code, Some(2), "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["converged"], false);
    assert!(
        err.contains("a muscle has no internal equilibrium") && !err.contains("without progress"),
        "{err}"
    );
}
