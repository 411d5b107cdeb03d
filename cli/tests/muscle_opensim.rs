//! `tendon solve` on muscle models against OpenSim 4.6's `Thelen2003Muscle` equilibrium
//! (`tests/python/opensim_thelen.py`): the same muscle–tendon path written three ways —
//! fibers + a `curve = "thelen2003"` tendon meeting at a free node, one muscle element
//! with its own tendon, and a branched path (fibers → junction → two parallel tendons of
//! half the force each, which together are OpenSim's tendon). ≤ 1e-6 relative.

use std::process::Command;
use tendon_crosscheck::*;

fn solve(path: &std::path::Path) -> serde_json::Value {
    let o = Command::new(env!("CARGO_BIN_EXE_tendon"))
        .arg("solve")
        .arg(path)
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap_or_else(|e| {
        panic!(
            "{}: {e}: {}",
            path.display(),
            String::from_utf8_lossy(&o.stderr)
        )
    });
    // Exit 0 with an equilibrium, 2 without one (the JSON printed either way).
    let want = if v["converged"] == true { 0 } else { 2 };
    assert_eq!(
        o.status.code(),
        Some(want),
        "{}: {}",
        path.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    v
}

fn node(id: &str, x: f64, fixed: bool) -> String {
    format!("[[node]]\nid = \"{id}\"\nx = {x:?}\ny = 0.0\nfixed = {fixed}\n\n")
}

#[test]
fn muscle_paths_match_opensim_equilibrium() {
    if !tendon_crosscheck::need(
        tendon_crosscheck::Tool::Python(&["numpy", "opensim"]),
        "muscle_paths_match_opensim_equilibrium",
    ) {
        return;
    }
    let dir = scratch("muscle-opensim");
    let mut rng = Rng(0x0915_1a2e);
    // (Fmax N, l_opt m, l_ts m, pennation rad): Holzbaur et al. 2005 ECRL, FDP2, and others.
    let muscles = [
        (304.9, 0.081, 0.224, 0.0),
        (81.2, 0.0749, 0.2724, 0.1222),
        (1000.0, 0.1, 0.2, 0.3),
        (20.0, 0.02, 0.05, 0.45),
    ];
    let mut cases = Vec::new();
    for &(f, lo, ls, p) in &muscles {
        for _ in 0..4 {
            cases.push((
                f,
                lo,
                ls,
                p,
                ls * 1.01 + lo * rng.range(0.7, 1.4),
                rng.range(0.05, 1.0),
            ));
        }
    }
    let q = format!(
        "{{\"equilibria\":[{}]}}",
        cases
            .iter()
            .map(|(f, lo, ls, p, l, a)| format!("{{\"muscle\":{{\"fmax\":{f:?},\"lopt\":{lo:?},\"lts\":{ls:?},\"pennation\":{p:?}}},\"mtu_length\":{l:?},\"activation\":{a:?}}}"))
            .collect::<Vec<_>>()
            .join(",")
    );
    std::fs::write(dir.join("q.json"), q).unwrap();
    python(
        "opensim_thelen.py",
        &[
            dir.join("q.json").to_str().unwrap(),
            dir.join("out.json").to_str().unwrap(),
        ],
    );
    let out: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out.json")).unwrap()).unwrap();
    let mut worst: f64 = 0.0;
    for (k, &(f, lo, ls, p, l, a)) in cases.iter().enumerate() {
        let r = &out["equilibria"][k];
        assert_eq!(r["ok"], true, "OpenSim found no equilibrium for case {k}");
        let (force, fiber) = (
            r["tendon_force"].as_f64().unwrap(),
            r["fiber_length"].as_f64().unwrap(),
        );
        let muscle = format!(
            "kind = \"muscle\"\nmodel = \"thelen2003\"\nmax_isometric_force = {f:?}\noptimal_fiber_length = {lo:?}\npennation_angle_at_optimal = {p:?}\nactivation = {a:?}\n"
        );
        // Start the junction anywhere from a slack tendon to a short fiber.
        let start = l * rng.range(0.15, 0.6);
        let models = [
            node("o", 0.0, true) + &node("j", start, false) + &node("i", l, true)
                + &format!("[[element]]\nid = \"m\"\nfrom = \"o\"\nto = \"j\"\n{muscle}\n")
                + &format!("[[element]]\nid = \"t\"\nfrom = \"j\"\nto = \"i\"\nkind = \"tendon\"\ncurve = \"thelen2003\"\nmax_isometric_force = {f:?}\nslack_length = {ls:?}\n"),
            node("o", 0.0, true) + &node("i", l, true) + &format!("[[element]]\nid = \"m\"\nfrom = \"o\"\nto = \"i\"\n{muscle}tendon_slack_length = {ls:?}\n"),
            node("o", 0.0, true) + &node("j", start, false) + &node("i1", l, true) + &node("i2", l, true)
                + &format!("[[element]]\nid = \"m\"\nfrom = \"o\"\nto = \"j\"\n{muscle}\n")
                + &format!("[[element]]\nid = \"t1\"\nfrom = \"j\"\nto = \"i1\"\nkind = \"tendon\"\ncurve = \"thelen2003\"\nmax_isometric_force = {:?}\nslack_length = {ls:?}\n", f / 2.0)
                + &format!("[[element]]\nid = \"t2\"\nfrom = \"j\"\nto = \"i2\"\nkind = \"tendon\"\ncurve = \"thelen2003\"\nmax_isometric_force = {:?}\nslack_length = {ls:?}\n", f / 2.0),
        ];
        for (form, text) in models.iter().enumerate() {
            let path = dir.join(format!("case{k}-form{form}.toml"));
            std::fs::write(&path, text).unwrap();
            let v = solve(&path);
            assert_eq!(v["converged"], true, "case {k} form {form}: {v}");
            let ours = v["elements"][0]["force"].as_f64().unwrap();
            let lm = v["elements"][0]["fiber_length"].as_f64().unwrap();
            let df = (ours - force).abs() / force.abs().max(1e-3 * f);
            let dl = (lm - fiber).abs() / fiber;
            worst = worst.max(df).max(dl);
            assert!(
                df <= 1e-6 && dl <= 1e-6,
                "case {k} form {form}: ours F {ours} lm {lm}; OpenSim F {force} lm {fiber}"
            );
            // The insertion holds the muscle's pull.
            let hold: f64 = v["reactions"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|r| r["node"] != "o")
                .map(|r| r["fx"].as_f64().unwrap())
                .sum();
            assert!(
                (hold - force).abs() <= 1e-6 * force.max(1e-3 * f),
                "case {k} form {form}: reactions {hold}"
            );
        }
    }
    eprintln!(
        "{} muscle paths × 3 forms: worst relative difference from OpenSim {worst:.1e}",
        cases.len()
    );
}

#[test]
fn a_muscle_shorter_than_its_tendon_reports_no_equilibrium() {
    let dir = scratch("muscle-short");
    let text = node("o", 0.0, true) + &node("i", 0.15, true)
        + "[[element]]\nid = \"m\"\nfrom = \"o\"\nto = \"i\"\nkind = \"muscle\"\nmodel = \"thelen2003\"\nmax_isometric_force = 100.0\noptimal_fiber_length = 0.1\nactivation = 0.5\ntendon_slack_length = 0.2\n";
    let path = dir.join("short.toml");
    std::fs::write(&path, text).unwrap();
    let v = solve(&path);
    assert_eq!(v["converged"], false, "{v}");
    assert_eq!(v["elements"][0]["force"], 0.0);
}

/// The shipped example (`models/muscle/ecrl_to_two_tendons.toml`): every element force is
/// OpenSim's curve at the length `tendon solve` reports, and the suture node balances.
#[test]
fn shipped_muscle_example_agrees_with_opensim_curves() {
    if !tendon_crosscheck::need(
        tendon_crosscheck::Tool::Python(&["numpy", "opensim"]),
        "shipped_muscle_example_agrees_with_opensim_curves",
    ) {
        return;
    }
    let dir = scratch("muscle-example");
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../models/muscle/ecrl_to_two_tendons.toml");
    let v = solve(&path);
    assert_eq!(v["converged"], true, "{v}");
    let el = |i: usize, k: &str| v["elements"][i][k].as_f64().unwrap();
    let (fmax, lopt, lts, a) = (304.9, 0.081, 0.224, 0.6);
    let lm = el(0, "fiber_length");
    // OpenSim state queries: the fibers at lm (any tendon), and each tendon at its length
    // (a muscle whose tendon has that slack length and force scale, fibers at l_opt).
    let q = format!(
        "{{\"curves\":[{{\"muscle\":{{\"fmax\":{fmax:?},\"lopt\":{lopt:?},\"lts\":{lts:?},\"pennation\":0.0}},\"mtu_length\":{:?},\"fiber_length\":{lm:?},\"activation\":{a:?}}},{}]}}",
        lts + lm,
        [1, 2]
            .iter()
            .map(|&i| format!(
                "{{\"muscle\":{{\"fmax\":152.45,\"lopt\":{lopt:?},\"lts\":{lts:?},\"pennation\":0.0}},\"mtu_length\":{:?},\"fiber_length\":{lopt:?},\"activation\":0.5}}",
                el(i, "length") + lopt
            ))
            .collect::<Vec<_>>()
            .join(",")
    );
    std::fs::write(dir.join("q.json"), q).unwrap();
    python(
        "opensim_thelen.py",
        &[
            dir.join("q.json").to_str().unwrap(),
            dir.join("out.json").to_str().unwrap(),
        ],
    );
    let out: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out.json")).unwrap()).unwrap();
    let c = &out["curves"];
    let muscle = fmax * (a * c[0]["fal"].as_f64().unwrap() + c[0]["fpe"].as_f64().unwrap());
    for (i, reference) in [
        (0, muscle),
        (1, c[1]["tendon_force"].as_f64().unwrap()),
        (2, c[2]["tendon_force"].as_f64().unwrap()),
    ] {
        let ours = el(i, "force");
        assert!(
            (ours - reference).abs() <= 1e-9 * reference,
            "element {i}: ours {ours}, OpenSim curve {reference}"
        );
    }
    // Balance at the suture: the muscle's pull equals the two tendons' pulls.
    let p = |i: usize| {
        [
            v["nodes"][i]["x"].as_f64().unwrap(),
            v["nodes"][i]["y"].as_f64().unwrap(),
        ]
    };
    let unit = |a: [f64; 2], b: [f64; 2]| {
        let l = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        [(b[0] - a[0]) / l, (b[1] - a[1]) / l]
    };
    let (o, s, t1, t2) = (p(0), p(1), p(2), p(3));
    let (u0, u1, u2) = (unit(s, o), unit(s, t1), unit(s, t2));
    for k in 0..2 {
        let sum = el(0, "force") * u0[k] + el(1, "force") * u1[k] + el(2, "force") * u2[k];
        assert!(
            sum.abs() <= 1e-9 * fmax,
            "suture out of balance by {sum} N in direction {k}"
        );
    }
    assert!(
        el(1, "force") > 1.0 && el(2, "force") > 1.0,
        "both tendons taut"
    );
}
