//! The human ECRL-to-FDP models (`models/human/`) and `tendon grasp`, against closed-form
//! limits: mirror symmetry at equal postures; the force balance of the whole tree; the
//! moment balance of each differential about its apex (the split ratio
//! (d cos φ − h sin φ)/(d cos φ + h sin φ)); an ideal differential tree (tiny apex offsets,
//! rigid implant) giving F/4 to every finger at unequal postures; a rigid join of linear
//! tendons splitting as k_i/Σk. Variants are built by `models/human/make_models.py`.

use std::path::Path;
use std::process::Command;
use tendon_crosscheck::*;
use tendon_crosscheck::{root, run};

fn variant(dir: &Path, args: &[&str]) {
    run(Command::new("python3")
        .arg(root().join("models/human/make_models.py"))
        .args(args)
        .arg("--out-dir")
        .arg(dir));
}

fn solve(path: &Path) -> serde_json::Value {
    serde_json::from_str(&run(Command::new(env!("CARGO_BIN_EXE_tendon"))
        .arg("solve")
        .arg(path)))
    .unwrap()
}

/// `tendon grasp` rows: (network, closing angle, finger forces, muscle force).
fn grasp(dir: &Path, extra: &[&str]) -> Vec<(String, f64, [f64; 4], f64)> {
    let out = dir.join(format!("grasp{}.csv", extra.len()));
    run(Command::new(env!("CARGO_BIN_EXE_tendon"))
        .arg("grasp")
        .args(extra)
        .arg("--out")
        .arg(&out)
        .arg("--plot")
        .arg(dir.join("grasp.svg")));
    let fig = read_figure(&std::fs::read_to_string(dir.join("grasp.svg")).unwrap());
    fig.check(&format!("grasp {extra:?}"));
    assert_eq!(fig.curves.len(), 8, "two networks × four fingers");
    let text = std::fs::read_to_string(&out).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            assert_eq!(v[col("converged")], "true", "{l}");
            let f = |n: &str| v[col(n)].parse::<f64>().unwrap();
            (
                v[0].to_string(),
                f("closing_deg"),
                [
                    f("force_index_N"),
                    f("force_middle_N"),
                    f("force_ring_N"),
                    f("force_little_N"),
                ],
                f("muscle_force_N"),
            )
        })
        .collect()
}

/// Finger forces (index, middle, ring, little) and the muscle force at two postures of
/// the default grasp (index blocked at 20°): every finger at 20°, and the free fingers
/// closed to 60°; as README.md quotes them (N, to 0.1 N).
const README_FIGURES: [(&str, f64, [f64; 4], f64); 4] = [
    ("coupled", 20.0, [66.6, 68.6, 68.6, 66.6], 269.5),
    ("coupled", 60.0, [140.4, 31.7, 38.4, 42.7], 252.1),
    ("pdm", 20.0, [62.7, 62.7, 62.7, 62.7], 250.7),
    ("pdm", 60.0, [76.8, 47.5, 54.3, 54.4], 233.0),
];

#[test]
fn the_blocked_finger_takes_the_coupled_force_and_the_pdm_shares_it() {
    if !tendon_crosscheck::need(
        tendon_crosscheck::Tool::Python(&["numpy", "scipy", "opensim"]),
        "the_blocked_finger_takes_the_coupled_force_and_the_pdm_shares_it",
    ) {
        return;
    }
    let dir = scratch("human-grasp");
    let rows = grasp(&dir, &[]);
    for (net, closing, f, muscle) in &rows {
        if *closing <= 20.0 {
            // Every finger at the same angle: the model is mirror-symmetric about y = 0.
            assert!(
                (f[0] - f[3]).abs() <= 1e-8 * muscle && (f[1] - f[2]).abs() <= 1e-8 * muscle,
                "{net} {closing}: {f:?}"
            );
        }
    }
    let at = |net: &str, c: f64| rows.iter().find(|r| r.0 == net && r.1 == c).unwrap();
    // The FDP is a flexor: the free fingers closing past the blocked one slacken their
    // tendons' paths, so the coupled transfer loads the blocked index (the clinical story
    // of the seed's Figure 1.1.1) and the free fingers lose force as they close.
    let (coupled, pdm) = (at("coupled", 60.0).2, at("pdm", 60.0).2);
    let free = |f: [f64; 4]| {
        f[1..]
            .iter()
            .fold((f64::MAX, 0.0f64), |(lo, hi), &x| (lo.min(x), hi.max(x)))
    };
    let (c_lo, c_hi) = free(coupled);
    let (p_lo, p_hi) = free(pdm);
    assert!(
        coupled[0] > 3.0 * c_hi,
        "coupled at 60°: the blocked index must carry most: {coupled:?}"
    );
    assert!(
        coupled[0] > 2.0 * at("coupled", 20.0).2[0],
        "coupled: the blocked index gains as the others close: {coupled:?}"
    );
    // The PDM shares it more evenly: a smaller ratio of largest to smallest finger force,
    // and every free finger keeps more than coupled.
    assert!(
        pdm[0] / p_lo < 0.5 * coupled[0] / c_lo,
        "PDM {pdm:?} vs coupled {coupled:?}"
    );
    assert!(
        p_lo > c_lo && p_hi > c_hi,
        "PDM {pdm:?} vs coupled {coupled:?}"
    );
    // README.md: "4.4× the weakest free finger … 1.6×".
    assert!(
        ((coupled[0] / c_lo) * 10.0).round() == 44.0 && ((pdm[0] / p_lo) * 10.0).round() == 16.0,
        "{coupled:?} {pdm:?}"
    );

    // Against the independent reference (tests/python/grasp_balance.py: SciPy's root of
    // the force balance with every element force from OpenSim itself, the tips placed
    // from anatomy), at the postures README.md quotes.
    let postures = r#"[{"index_mcp": 20, "middle_mcp": 20, "ring_mcp": 20, "little_mcp": 20},
                       {"index_mcp": 20, "middle_mcp": 60, "ring_mcp": 60, "little_mcp": 60}]"#;
    std::fs::write(dir.join("postures.json"), postures).unwrap();
    for (net, file) in [
        ("coupled", "ecrl_fdp_coupled.toml"),
        ("pdm", "ecrl_fdp_pdm.toml"),
    ] {
        let out = dir.join(format!("{net}-reference.json"));
        python(
            "grasp_balance.py",
            &[
                root().join("models/human").join(file).to_str().unwrap(),
                dir.join("postures.json").to_str().unwrap(),
                out.to_str().unwrap(),
            ],
        );
        let reference: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        for (k, closing) in [20.0, 60.0].into_iter().enumerate() {
            let r = &reference[k];
            assert_eq!(
                r["converged"], true,
                "{net} {closing}: the reference found no balance: {r}"
            );
            let row = at(net, closing);
            let muscle = r["forces"]["ecrl"].as_f64().unwrap();
            assert!(
                (row.3 - muscle).abs() <= 1e-5 * muscle,
                "{net} {closing}: muscle {} vs OpenSim reference {muscle}",
                row.3
            );
            let (_, _, quoted, quoted_muscle) = README_FIGURES
                .iter()
                .find(|q| q.0 == net && q.1 == closing)
                .unwrap();
            assert!((muscle - quoted_muscle).abs() <= 0.05, "{net} {closing}: README quotes the muscle at {quoted_muscle} N, the reference gives {muscle:.3}");
            for (i, finger) in ["index", "middle", "ring", "little"].iter().enumerate() {
                let want = r["forces"][format!("fdp_{finger}")].as_f64().unwrap();
                assert!(
                    (row.2[i] - want).abs() <= 1e-5 * muscle,
                    "{net} {closing} {finger}: {} vs OpenSim reference {want}",
                    row.2[i]
                );
                assert!(
                    (want - quoted[i]).abs() <= 0.05,
                    "{net} {closing} {finger}: README quotes {} N, the reference gives {want:.3}",
                    quoted[i]
                );
            }
        }
    }
    eprintln!("blocked index at 20°, others at 60°: coupled {coupled:.1?} N, PDM {pdm:.1?} N");
}

/// Positions and forces of one solved model, by id.
struct Solved(serde_json::Value);

impl Solved {
    fn pos(&self, id: &str) -> [f64; 2] {
        let n = self.0["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|n| n["id"] == id)
            .unwrap();
        [n["x"].as_f64().unwrap(), n["y"].as_f64().unwrap()]
    }
    fn force(&self, id: &str) -> f64 {
        self.0["elements"]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e["id"] == id)
            .unwrap()["force"]
            .as_f64()
            .unwrap()
    }
}

/// The PDM file posed with the given finger angles (degrees), solved.
fn posed_pdm(dir: &Path, file: &Path, angles: [f64; 4], tag: &str) -> Solved {
    let text = std::fs::read_to_string(file).unwrap();
    let fingers = ["index", "middle", "ring", "little"];
    let mut out = String::new();
    let mut current = String::new();
    for line in text.lines() {
        if let Some(id) = line.strip_prefix("id = \"") {
            current = id.split('"').next().unwrap().to_string();
        }
        match fingers.iter().position(|f| current == format!("tip_{f}")) {
            Some(k) if line.starts_with("x = ") => {
                let x: f64 = line[4..].parse().unwrap();
                // A flexor: flexing moves the tip back along its tendon (−x here).
                out += &format!("x = {:?}\n", x - 0.01 * angles[k].to_radians());
            }
            _ => {
                out += line;
                out.push('\n');
            }
        }
    }
    let p = dir.join(format!("posed-{tag}.toml"));
    std::fs::write(&p, out).unwrap();
    let s = solve(&p);
    assert_eq!(s["converged"], true, "{tag}: {s}");
    Solved(s)
}

#[test]
fn each_differential_balances_its_moment_about_its_apex() {
    let dir = scratch("human-apex");
    let s = posed_pdm(
        &dir,
        &root().join("models/human/ecrl_fdp_pdm.toml"),
        [15.0, 45.0, 40.0, 30.0],
        "apex",
    );
    for (apex, a, b) in [
        ("l1_radial", "index", "middle"),
        ("l1_ulnar", "ring", "little"),
    ] {
        let p = s.pos(apex);
        // The strut with its two FDP tendons: the connectors act through the apex, so the
        // tendons' moments about it cancel.
        let moment = |f: &str| {
            let end = s.pos(&format!("l2_{f}"));
            let tip = s.pos(&format!("tip_{f}"));
            let l = ((tip[0] - end[0]).powi(2) + (tip[1] - end[1]).powi(2)).sqrt();
            let t = s.force(&format!("fdp_{f}"));
            let (fx, fy) = (t * (tip[0] - end[0]) / l, t * (tip[1] - end[1]) / l);
            (end[0] - p[0]) * fy - (end[1] - p[1]) * fx
        };
        let (ma, mb) = (moment(a), moment(b));
        let scale = s.force(&format!("fdp_{a}")) * 0.008;
        assert!(
            (ma + mb).abs() <= 1e-6 * scale,
            "{apex}: moments {ma} + {mb} do not cancel"
        );
    }
}

#[test]
fn an_ideal_differential_tree_gives_each_finger_a_quarter() {
    if !tendon_crosscheck::need(
        tendon_crosscheck::Tool::Python(&["numpy", "scipy", "opensim"]),
        "an_ideal_differential_tree_gives_each_finger_a_quarter",
    ) {
        return;
    }
    let dir = scratch("human-ideal");
    // Apex offsets 100× smaller, implant 1000× stiffer: the struts rock about points on
    // their own lines, so every finger gets F/4 whatever the postures (within range).
    variant(
        &dir,
        &[
            "--apex1",
            "0.0004",
            "--apex2",
            "0.0002",
            "--strut-k",
            "1e9",
            "--connector-k",
            "1e8",
        ],
    );
    let s = posed_pdm(
        &dir,
        &dir.join("ecrl_fdp_pdm.toml"),
        [10.0, 20.0, 25.0, 15.0],
        "ideal",
    );
    let f: Vec<f64> = ["index", "middle", "ring", "little"]
        .iter()
        .map(|n| s.force(&format!("fdp_{n}")))
        .collect();
    let total: f64 = f.iter().sum();
    for (k, x) in f.iter().enumerate() {
        assert!(
            (x / total - 0.25).abs() <= 0.01,
            "finger {k}: share {} of {f:?}",
            x / total
        );
    }
    // And the shipped design is far from ideal at the same postures (its apexes are 20×
    // farther from the strut lines).
    let real = posed_pdm(
        &dir,
        &root().join("models/human/ecrl_fdp_pdm.toml"),
        [10.0, 20.0, 25.0, 15.0],
        "real",
    );
    let g: Vec<f64> = ["index", "middle", "ring", "little"]
        .iter()
        .map(|n| real.force(&format!("fdp_{n}")))
        .collect();
    let gt: f64 = g.iter().sum();
    assert!(g.iter().any(|x| (x / gt - 0.25).abs() > 0.015), "{g:?}");
}

#[test]
fn a_rigid_join_of_linear_tendons_splits_by_stiffness() {
    if !tendon_crosscheck::need(
        tendon_crosscheck::Tool::Python(&["numpy", "scipy", "opensim"]),
        "a_rigid_join_of_linear_tendons_splits_by_stiffness",
    ) {
        return;
    }
    let dir = scratch("human-join");
    // Long (5 m) linear FDP tendons from the one suture node: nearly parallel, all
    // stretched by the suture's displacement, so tension_i / Σ = k_i / Σk.
    let k = [1000.0, 2000.0, 3000.0, 4000.0];
    variant(
        &dir,
        &["--linear-fdp", "1000,2000,3000,4000", "--fdp-length", "5.0"],
    );
    let s = Solved(solve(&dir.join("ecrl_fdp_coupled.toml")));
    assert_eq!(s.0["converged"], true);
    let f: Vec<f64> = ["index", "middle", "ring", "little"]
        .iter()
        .map(|n| s.force(&format!("fdp_{n}")))
        .collect();
    let (tf, tk): (f64, f64) = (f.iter().sum(), k.iter().sum());
    for i in 0..4 {
        assert!(
            (f[i] / tf - k[i] / tk).abs() <= 1e-4,
            "finger {i}: {} vs {}",
            f[i] / tf,
            k[i] / tk
        );
    }
    assert!(
        (tf - s.force("ecrl")).abs() <= 1e-3 * tf,
        "the tendons carry the muscle's force: {tf} vs {}",
        s.force("ecrl")
    );
}

/// The grasp figure with the ring finger blocked, where the PDM's ring and little fingers
/// carry nearly the same force: every curve still shows (`Figure::check`: a symbol of each
/// where no other has one), each has its legend entry, and slack tendons have a key.
#[test]
fn grasp_figure_tells_overlapping_fingers_apart() {
    let dir = scratch("human-grasp-figure");
    let rows = grasp(&dir, &["--blocked", "ring", "--block-at", "30"]);
    let near = rows
        .iter()
        .filter(|r| r.0 == "pdm")
        .filter(|r| (r.2[2] - r.2[3]).abs() < 0.05 * r.2[3])
        .count();
    assert!(
        near > rows.len() / 4,
        "the PDM's ring and little forces lie close ({near} postures)"
    );
    let fig = read_figure(&std::fs::read_to_string(dir.join("grasp.svg")).unwrap());
    assert!(
        fig.legend.values().any(|l| l == "PDM: ring (blocked)"),
        "{:?}",
        fig.legend
    );
}
