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
            "reactions"
        ]
    );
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
