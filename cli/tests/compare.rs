//! `tendon compare-networks`: symmetry, slack and single-path closed forms, and the
//! claim it exists to show (the PDM keeps both toes loaded over a wider range).

use std::process::Command;
use tendon_crosscheck::*;

struct Row {
    network: String,
    toe1: f64,
    toe2: f64,
    f: [f64; 2],
    share: f64,
    slack: [bool; 2],
    converged: bool,
}

fn run(step: &str) -> Vec<Row> {
    let dir = scratch(&format!("compare-{step}"));
    let out = dir.join("cmp.csv");
    let svg = dir.join("cmp.svg");
    let torque_svg = dir.join("torque.svg");
    let o = Command::new(env!("CARGO_BIN_EXE_tendon"))
        .args([
            "compare-networks",
            "--step",
            step,
            "--out",
            out.to_str().unwrap(),
            "--plot",
            svg.to_str().unwrap(),
            "--torque-plot",
            torque_svg.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for (what, path) in [("share", &svg), ("torque", &torque_svg)] {
        let fig = read_figure(&std::fs::read_to_string(path).unwrap());
        fig.check(what);
        assert_eq!(
            fig.curves.len(),
            6,
            "{what}: two networks × three Toe2 angles"
        );
        for toe2 in ["-30", "0", "60"] {
            for net in ["coupled (Y)", "PDM"] {
                let label = format!("{net}, Toe2 {toe2}°");
                assert!(
                    fig.legend.values().any(|l| l.starts_with(&label)),
                    "{what}: {label}"
                );
            }
        }
        // Which toe is slack is told apart: the default sweep has postures of each.
        for key in ["Toe1's tendon slack", "Toe2's tendon slack"] {
            assert!(
                fig.keys.iter().any(|k| k == key),
                "{what}: key {key:?} in {:?}",
                fig.keys
            );
        }
    }
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "network,toe1_angle_deg,toe2_angle_deg,force_toe1,force_toe2,share_toe1,torque_toe1_nm,torque_toe2_nm,slack_toe1,slack_toe2,converged,iterations,residual"
    );
    lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            let n = |i: usize| c[i].parse::<f64>().unwrap();
            Row {
                network: c[0].to_string(),
                toe1: n(1),
                toe2: n(2),
                f: [n(3), n(4)],
                share: n(5),
                slack: [c[8] == "true", c[9] == "true"],
                converged: c[10] == "true",
            }
        })
        .collect()
}

#[test]
fn postures_converge_and_obey_closed_forms() {
    let rows = run("5");
    assert_eq!(rows.len(), 2 * 3 * 19);
    let muscle = 100.0; // the models' load on Node0
    for r in &rows {
        assert!(r.converged, "{} at {}°/{}°", r.network, r.toe1, r.toe2);
        for t in 0..2 {
            if r.slack[t] {
                // A slack tendon carries exactly nothing ...
                assert_eq!(r.f[t], 0.0, "{} {}°/{}°", r.network, r.toe1, r.toe2);
                // ... and then one path carries the whole muscle force (vertical balance
                // of a single chain: the toe's reaction equals the load).
                assert!(
                    (r.f[1 - t] - muscle).abs() < 1e-6,
                    "{} {}°/{}°: {:?}",
                    r.network,
                    r.toe1,
                    r.toe2,
                    r.f
                );
            }
        }
        if r.toe1 == 0.0 && r.toe2 == 0.0 {
            // Symmetric network in its symmetric posture: an even split.
            assert!(
                (r.share - 0.5).abs() < 1e-9,
                "{}: share {}",
                r.network,
                r.share
            );
        }
    }
    // Slack really happens in the coupled network (the thesis' explanation of its results).
    assert!(rows.iter().any(|r| r.network == "parallel" && r.slack[1]));
    assert!(rows.iter().any(|r| r.network == "parallel" && r.slack[0]));
}

#[test]
fn the_pdm_keeps_both_toes_loaded_over_a_wider_range() {
    let rows = run("2.5");
    let balanced = |net: &str| {
        rows.iter()
            .filter(|r| r.network == net && (0.25..=0.75).contains(&r.share))
            .count()
    };
    let both_taut = |net: &str| {
        rows.iter()
            .filter(|r| r.network == net && !r.slack[0] && !r.slack[1])
            .count()
    };
    eprintln!(
        "postures with share in [0.25, 0.75]: Y {}, PDM {}",
        balanced("parallel"),
        balanced("pdm")
    );
    eprintln!(
        "postures with both tendons taut: Y {}, PDM {}",
        both_taut("parallel"),
        both_taut("pdm")
    );
    assert!(balanced("pdm") >= 2 * balanced("parallel"));
    assert!(both_taut("pdm") > both_taut("parallel"));
}
