//! `tendon fit`: hidden values recovered from synthetic measurements, the fit's claims
//! re-derived from outside (the emitted model solved again by `tendon solve`), standard
//! errors that follow the noise, bounds flagged, and bad input refused by name.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use tendon_crosscheck::*;

fn tendon(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tendon"))
        .args(args)
        .output()
        .unwrap()
}

fn pdm() -> PathBuf {
    root().join("models/thesis/pdm_anatomical.toml")
}

/// `tendon solve MODEL --postures` of `postures` (degrees), with `sets`: the CSV rows as
/// (header, rows).
fn batch(
    model: &Path,
    postures: &[(f64, f64)],
    sets: &[String],
    dir: &Path,
) -> (Vec<String>, Vec<Vec<String>>) {
    let table = dir.join("postures.csv");
    let mut text = String::from("toe1_mtp,toe2_mtp\n");
    for (a, b) in postures {
        text += &format!("{a},{b}\n");
    }
    std::fs::write(&table, text).unwrap();
    let mut args = vec![
        "solve".to_string(),
        model.display().to_string(),
        "--postures".into(),
        table.display().to_string(),
    ];
    for s in sets {
        args.push("--set".into());
        args.push(s.clone());
    }
    let o = Command::new(env!("CARGO_BIN_EXE_tendon"))
        .args(&args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8(o.stdout).unwrap();
    let mut lines = out.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    (
        header,
        lines
            .map(|l| l.split(',').map(String::from).collect())
            .collect(),
    )
}

fn column(header: &[String], name: &str) -> usize {
    header.iter().position(|h| h == name).unwrap()
}

fn postures() -> Vec<(f64, f64)> {
    let mut p = Vec::new();
    for toe2 in [-30.0, 0.0, 60.0] {
        for i in 0..17 {
            p.push((-30.0 + 90.0 * i as f64 / 16.0, toe2));
        }
    }
    p
}

/// Writes DATA.csv of both toes' torques at `postures` from the model with `sets`, each
/// torque plus `noise(k)`.
fn synthetic(dir: &Path, sets: &[String], noise: &mut dyn FnMut() -> f64) -> PathBuf {
    let p = postures();
    let (h, rows) = batch(&pdm(), &p, sets, dir);
    let (t1, t2) = (column(&h, "torque_toe1_mtp"), column(&h, "torque_toe2_mtp"));
    let mut text = String::from("angle:toe1_mtp,angle:toe2_mtp,torque:toe1_mtp,torque:toe2_mtp\n");
    for ((a, b), r) in p.iter().zip(&rows) {
        let x: f64 = r[t1].parse().unwrap();
        let y: f64 = r[t2].parse().unwrap();
        text += &format!("{a},{b},{:?},{:?}\n", x + noise(), y + noise());
    }
    let data = dir.join("data.csv");
    std::fs::write(&data, text).unwrap();
    data
}

fn fit(dir: &Path, data: &Path, params: &[&str]) -> (Output, serde_json::Value) {
    let out = dir.join("fit");
    let model = pdm();
    let mut args = vec![
        "fit",
        model.to_str().unwrap(),
        "--data",
        data.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    for p in params {
        args.push("--param");
        args.push(p);
    }
    let o = tendon(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json =
        serde_json::from_str(&std::fs::read_to_string(out.join("fit.json")).unwrap()).unwrap();
    (o, json)
}

const PARAMS: [&str; 3] = [
    "element.tendon1b.slack_length=3:4",
    "element.tendon2b.slack_length=3:4",
    "load.node0.fy=-150:-50",
];

/// Values drawn at random (a seed, no number chosen by hand), measured without noise: each
/// is recovered to 1e-8 of its range, and the fit says it converged.
#[test]
fn hidden_values_are_recovered_from_exact_measurements() {
    let mut rng = Rng(0x05ee_df17);
    for trial in 0..3 {
        let dir = scratch(&format!("fit-recover-{trial}"));
        let hidden = [
            rng.range(3.1, 3.9),
            rng.range(3.1, 3.9),
            rng.range(-140.0, -60.0),
        ];
        let names = [
            "element.tendon1b.slack_length",
            "element.tendon2b.slack_length",
            "load.node0.fy",
        ];
        let sets: Vec<String> = names
            .iter()
            .zip(hidden)
            .map(|(n, v)| format!("{n}={v:?}"))
            .collect();
        let data = synthetic(&dir, &sets, &mut || 0.0);
        let (_, json) = fit(&dir, &data, &PARAMS);
        assert_eq!(json["converged"], true, "{json}");
        for ((n, v), span) in names.iter().zip(hidden).zip([1.0, 1.0, 100.0]) {
            let got = json["parameters"][n].as_f64().unwrap();
            assert!(
                (got - v).abs() <= 1e-8 * span,
                "trial {trial} {n}: {got} for {v}"
            );
        }
        assert!(json["rms_residual"].as_f64().unwrap() < 1e-9, "{json}");
        assert_eq!(json["at_bound"], serde_json::json!([]));
    }
}

/// The claims of fit.json checked from outside: DIR/model.toml holds the fitted values,
/// and `tendon solve DIR/model.toml --postures` reproduces the rms residual it states; the
/// standard errors follow the noise (about ten times larger for ten times the noise), and
/// the hidden values lie within four of them.
#[test]
fn the_fits_claims_hold_when_its_model_is_solved_again() {
    let names = [
        "element.tendon1b.slack_length",
        "element.tendon2b.slack_length",
        "load.node0.fy",
    ];
    let hidden = [3.57, 3.44, -92.0];
    let sets: Vec<String> = names
        .iter()
        .zip(hidden)
        .map(|(n, v)| format!("{n}={v:?}"))
        .collect();
    let mut errors = Vec::new();
    for (k, sigma) in [0.002, 0.02].into_iter().enumerate() {
        let dir = scratch(&format!("fit-noise-{k}"));
        let mut rng = Rng(0xabcdef + k as u64);
        // Gaussian noise by Box–Muller.
        let data = synthetic(&dir, &sets, &mut || {
            let (u, v) = (rng.unit().max(1e-300), rng.unit());
            sigma * (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        });
        let (_, json) = fit(&dir, &data, &PARAMS);
        let fitted = dir.join("fit/model.toml");
        let text = std::fs::read_to_string(&fitted).unwrap();
        let table: toml::Table = text.parse().unwrap();
        let element = |id: &str| {
            table["element"]
                .as_array()
                .unwrap()
                .iter()
                .find(|e| e["id"].as_str() == Some(id))
                .unwrap()["slack_length"]
                .as_float()
                .unwrap()
        };
        assert_eq!(
            element("tendon1b"),
            json["parameters"][names[0]].as_f64().unwrap()
        );
        assert_eq!(
            element("tendon2b"),
            json["parameters"][names[1]].as_f64().unwrap()
        );
        // The rms residual, re-derived by solving the emitted model at the data's postures.
        let (h, rows) = batch(&fitted, &postures(), &[], &dir);
        let measured: Vec<Vec<f64>> = read_csv(&data).1;
        let mut sum = 0.0;
        for (r, m) in rows.iter().zip(&measured) {
            for (c, mc) in [("torque_toe1_mtp", 2), ("torque_toe2_mtp", 3)] {
                let x: f64 = r[column(&h, c)].parse().unwrap();
                sum += (x - m[mc]).powi(2);
            }
        }
        let rms = (sum / (2 * rows.len()) as f64).sqrt();
        let claimed = json["rms_residual"].as_f64().unwrap();
        assert!(
            (rms - claimed).abs() <= 1e-9 * claimed.max(1e-12),
            "rms {rms} vs fit.json {claimed}"
        );
        assert!(
            rms > 0.5 * sigma && rms < 2.0 * sigma,
            "rms {rms} for noise {sigma}"
        );
        let se: Vec<f64> = names
            .iter()
            .map(|n| json["standard_errors"][n].as_f64().unwrap())
            .collect();
        for ((n, v), s) in names.iter().zip(hidden).zip(&se) {
            let got = json["parameters"][n].as_f64().unwrap();
            assert!(
                (got - v).abs() <= 4.0 * s,
                "{n}: {got} ± {s} for {v} (noise {sigma})"
            );
        }
        errors.push(se);
    }
    for (i, (small, large)) in errors[0].iter().zip(&errors[1]).enumerate() {
        let ratio = large / small;
        assert!(
            (5.0..20.0).contains(&ratio),
            "standard error {i} grew {ratio}× for 10× the noise"
        );
    }
}

/// A hidden value outside the bounds: the fit ends at the bound, says so in fit.json and on
/// stderr.
#[test]
fn a_value_pressed_against_its_bound_is_flagged() {
    let dir = scratch("fit-bound");
    let data = synthetic(&dir, &["load.node0.fy=-120".to_string()], &mut || 0.0);
    let (o, json) = fit(&dir, &data, &["load.node0.fy=-100:-50"]);
    assert_eq!(
        json["at_bound"],
        serde_json::json!(["load.node0.fy"]),
        "{json}"
    );
    assert!(
        (json["parameters"]["load.node0.fy"].as_f64().unwrap() + 100.0).abs() < 1e-6,
        "{json}"
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("load.node0.fy ended at a bound"));
}

#[test]
fn bad_input_is_refused_by_name_and_writes_nothing() {
    let dir = scratch("fit-bad");
    let data = synthetic(&dir, &[], &mut || 0.0);
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    };
    let nan = write("nan.csv", "angle:toe1_mtp,torque:toe1_mtp\n0,1.5\n10,nan\n");
    let knee = write("knee.csv", "angle:knee,torque:toe1_mtp\n0,1\n");
    let what = write("what.csv", "angle:toe1_mtp,stiffness:tendon0\n0,1\n");
    let none = write("none.csv", "angle:toe1_mtp\n0\n");
    let d = data.display().to_string();
    for (data, param, says) in [
        (
            d.as_str(),
            "element.nope.stiffness=1:2",
            "no element with id \"nope\"",
        ),
        (
            d.as_str(),
            "element.tendon0.stiffness=5:5",
            "is empty or inverted",
        ),
        (
            d.as_str(),
            "element.tendon0.stiffness=500:100",
            "is empty or inverted",
        ),
        (
            d.as_str(),
            "element.tendon0.stiffness=nan:100",
            "must be finite",
        ),
        (
            d.as_str(),
            "element.tendon0.stiffness=100",
            "expected NAME=LO:HI",
        ),
        (
            d.as_str(),
            "element.tendon0.stiffness=100:200:300",
            "start 300 is outside 100:200",
        ),
        (
            nan.as_str(),
            "element.tendon0.stiffness=100:500",
            "nan.csv:3: torque:toe1_mtp = nan is not a finite number",
        ),
        (
            knee.as_str(),
            "element.tendon0.stiffness=100:500",
            "column \"angle:knee\": no joint \"knee\"",
        ),
        (
            what.as_str(),
            "element.tendon0.stiffness=100:500",
            "expected angle:<joint id>, torque:<joint id>, force:<element id> or weight",
        ),
        (
            none.as_str(),
            "element.tendon0.stiffness=100:500",
            "nothing is measured",
        ),
        // A load pulling the toes the wrong way: the model's own values have no equilibrium.
        (d.as_str(), "load.node0.fy=1e9:2e9", "posture 1"),
    ] {
        let out = dir.join("never");
        let o = tendon(&[
            "fit",
            pdm().to_str().unwrap(),
            "--data",
            data,
            "--param",
            param,
            "--out",
            out.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{param}: {err}");
        assert!(err.contains(says), "{param} with {data}: {err}");
        assert!(!out.exists(), "{param}: wrote {}", out.display());
    }
}

/// A range holding values the model may not have is refused before any fit; a value the
/// data do not determine (Tendon0's stiffness: a force load sets its tension whatever it is)
/// is warned of; fewer measured values than fitted ones are refused; a spreadsheet's
/// byte-order mark is no part of a column's name; the figure passes the figures' checks.
#[test]
fn ranges_undetermined_values_and_spreadsheet_files() {
    let dir = scratch("fit-checks");
    let data = synthetic(&dir, &[], &mut || 0.0);
    let model = pdm();
    let run = |data: &Path, params: &[&str]| {
        let mut args = vec![
            "fit",
            model.to_str().unwrap(),
            "--data",
            data.to_str().unwrap(),
        ];
        let out = dir.join("out");
        let out = out.to_str().unwrap().to_string();
        for p in params {
            args.push("--param");
            args.push(p);
        }
        let mut args: Vec<String> = args.into_iter().map(String::from).collect();
        args.push("--out".into());
        args.push(out);
        Command::new(env!("CARGO_BIN_EXE_tendon"))
            .args(&args)
            .output()
            .unwrap()
    };
    let o = run(&data, &["element.tendon1b.stiffness=-100:100"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("element.tendon1b.stiffness: the range's LO = -100 is refused")
            && err.contains("must be > 0"),
        "{err}"
    );

    let o = run(
        &data,
        &[
            "element.tendon0.stiffness=100:1000",
            "load.node0.fy=-150:-50",
        ],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{:?} {err}", o.status);
    assert!(
        err.contains("warning: element.tendon0.stiffness: the measured values hardly depend on it"),
        "{err}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out/fit.json")).unwrap()).unwrap();
    assert_eq!(json["warnings"].as_array().unwrap().len(), 1, "{json}");
    let c = &json["correlations"];
    assert!(
        c.is_null() || (c[0][0].as_f64().unwrap() - 1.0).abs() < 1e-9,
        "{json}"
    );

    let two = dir.join("two.csv");
    std::fs::write(&two, "angle:toe1_mtp,torque:toe1_mtp\n0,1.0\n").unwrap();
    let o = run(
        &two,
        &[
            "element.tendon1b.slack_length=3:4",
            "load.node0.fy=-150:-50",
        ],
    );
    assert!(String::from_utf8_lossy(&o.stderr)
        .contains("1 measured values cannot determine 2 model values"));

    let bom = dir.join("bom.csv");
    std::fs::write(
        &bom,
        format!("\u{feff}{}", std::fs::read_to_string(&data).unwrap()),
    )
    .unwrap();
    let o = run(&bom, &["load.node0.fy=-150:-50"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let fig = read_figure(&std::fs::read_to_string(dir.join("out/fit.svg")).unwrap());
    fig.check_layout("fit.svg"); // fitted lines on their measured points, by design
    assert_eq!(
        fig.legend.len(),
        12,
        "two columns × three Toe2 settings × measured and fitted"
    );
}
