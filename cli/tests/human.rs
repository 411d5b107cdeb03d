//! The human ECRL-to-FDP models (`models/human/`) and `tendon grasp`, against closed-form
//! limits: mirror symmetry at equal postures; the force balance of the whole tree; the
//! moment balance of each differential about its apex (the split ratio
//! (d cos φ − h sin φ)/(d cos φ + h sin φ)); an ideal differential tree (tiny apex offsets,
//! rigid implant) giving F/4 to every finger at unequal postures; a rigid join of linear
//! tendons splitting as k_i/Σk. Variants are built by `models/human/make_models.py`.

use std::path::{Path, PathBuf};
use std::process::Command;
use tendon_crosscheck::*;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn run(cmd: &mut Command) -> String {
    let o = cmd.output().unwrap_or_else(|e| panic!("{cmd:?}: {e}"));
    assert!(
        o.status.success(),
        "{cmd:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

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

#[test]
fn equal_postures_split_by_symmetry_and_the_blocked_finger_keeps_more_with_the_pdm() {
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
    let at = |net: &str, c: f64| rows.iter().find(|r| r.0 == net && r.1 == c).unwrap().2;
    // Blocked at 20°, the others at 60°: the coupled transfer all but drops the index
    // finger; the PDM keeps most of its force.
    let (coupled, pdm) = (at("coupled", 60.0), at("pdm", 60.0));
    assert!(
        coupled[0] < 0.15 * at("coupled", 20.0)[0],
        "coupled index at 60°: {coupled:?}"
    );
    assert!(
        pdm[0] > 0.6 * at("pdm", 20.0)[0] && pdm[0] > 5.0 * coupled[0],
        "PDM index at 60°: {pdm:?} vs coupled {coupled:?}"
    );
    eprintln!("index finger force blocked at 20°, others at 60°: coupled {:.1} N, PDM {:.1} N (at 20°: {:.1} / {:.1} N)", coupled[0], pdm[0], at("coupled", 20.0)[0], at("pdm", 20.0)[0]);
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
                out += &format!("x = {:?}\n", x + 0.01 * angles[k].to_radians());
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
