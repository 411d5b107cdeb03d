//! End-to-end checks of the `tendon` binary: the contract (docs/cli.md) of `thesis-sweep`
//! against GNU Octave running the appendix code, the plot, and bad input.

use std::path::Path;
use std::process::{Command, Output};
use tendon_crosscheck::*;

fn tendon(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tendon"))
        .args(args)
        .output()
        .unwrap()
}

fn sweep(dir: &Path, network: &str, table: &Path, extra: &[&str]) -> (Output, std::path::PathBuf) {
    let out = dir.join(format!("{network}.csv"));
    let mut args = vec![
        "thesis-sweep",
        "--network",
        network,
        "--muscle-csv",
        table.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    (tendon(&args), out)
}

#[test]
fn thesis_sweep_matches_octave_for_both_networks() {
    if !tendon_crosscheck::need(
        tendon_crosscheck::Tool::Octave,
        "thesis_sweep_matches_octave_for_both_networks",
    ) {
        return;
    }
    let dir = scratch("cli-octave");
    let mut rng = Rng(0xc11_0c7a);
    for network in ["parallel", "pdm"] {
        let table = random_table(&mut rng);
        let csv = dir.join(format!("muscle-{network}.csv"));
        write_table(&csv, &table);
        // Default scale: 1.0 for parallel, 1.2 for pdm (docs/cli.md).
        let scale = if network == "pdm" { "1.2" } else { "1.0" };
        let (o, out) = sweep(&dir, network, &csv, &[]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let reference = dir.join(format!("octave-{network}.csv"));
        octave(
            "thesis_sweep.m",
            &[
                network,
                csv.to_str().unwrap(),
                scale,
                reference.to_str().unwrap(),
            ],
        );
        let (h1, ours) = read_csv(&out);
        let (h2, theirs) = read_csv(&reference);
        assert_eq!(h1, "index,muscle_length,toe2_pose,force_toe1,force_toe2");
        assert_eq!(h1, h2);
        assert_eq!(ours.len(), 300);
        // Toe2 pose outer (2, 2.25, 4), index 0…99 inner.
        for (i, r) in ours.iter().enumerate() {
            assert_eq!(r[0], (i % 100) as f64);
            assert_eq!(r[2], [2.0, 2.25, 4.0][i / 100]);
        }
        let (d, row, col) = max_rel_diff(&ours, &theirs);
        assert!(
            d <= 1e-9,
            "{network}: row {row} col {col}: {} vs {} ({d:e})",
            ours[row][col],
            theirs[row][col]
        );

        // An explicit --scale is honoured (the geometry update makes the forces
        // nonlinear in the scale, so compare with Octave again).
        let (o, out) = sweep(&dir, network, &csv, &["--scale", "0.7"]);
        assert!(o.status.success());
        octave(
            "thesis_sweep.m",
            &[
                network,
                csv.to_str().unwrap(),
                "0.7",
                reference.to_str().unwrap(),
            ],
        );
        let (d, ..) = max_rel_diff(&read_csv(&out).1, &read_csv(&reference).1);
        assert!(d <= 1e-9, "{network} scale 0.7: {d:e}");
    }
}

/// The thesis figures: three Toe2 curves and the muscle input, the x axis in degrees, and
/// (for the PDM) the near-collinear postures left out of the curves under a labelled band,
/// never drawn as values on the frame.
#[test]
fn plot_draws_three_toe2_curves_in_degrees_and_marks_what_it_leaves_out() {
    let dir = scratch("cli-plot");
    // The illustrative table's largest value: PCHIP does not overshoot its data, so the
    // muscle force never exceeds scale × this.
    let table =
        std::fs::read_to_string(root().join("models/thesis/muscle_illustrative.csv")).unwrap();
    let table_max = table
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').nth(1)?.trim().parse::<f64>().ok())
        .fold(0.0f64, f64::max);
    for (network, scale, bands) in [("parallel", 1.0, 0), ("pdm", 1.2, 1)] {
        let svg = dir.join(format!("{network}.svg"));
        let out = dir.join(format!("{network}.csv"));
        let o = tendon(&[
            "thesis-sweep",
            "--network",
            network,
            "--out",
            out.to_str().unwrap(),
            "--plot",
            svg.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let s = std::fs::read_to_string(&svg).unwrap();
        let fig = read_figure(&s);
        fig.check(network);
        assert_eq!(
            fig.curves.len(),
            4,
            "three Toe2 curves and the muscle input"
        );
        assert_eq!(fig.bands, bands, "{network}: shaded bands");
        for label in ["Toe2 at -30°", "Toe2 at 0°", "Toe2 at 60°"] {
            assert!(fig.legend.values().any(|l| l == label), "missing {label}");
        }
        assert!(fig.texts.iter().any(|t| t == "Toe1 MTP angle (deg)"));
        assert!(fig.texts.iter().any(|t| t.contains("illustrative")));
        for tick in ["-30", "-15", "0", "15", "30", "45", "60"] {
            assert!(fig.texts.iter().any(|t| t == tick), "missing x tick {tick}");
        }
        // Of the 300 forces, those far above the muscle's are left out, those near it drawn.
        let forces: Vec<f64> = read_csv(&out).1.iter().map(|r| r[3].abs()).collect();
        let huge = forces
            .iter()
            .filter(|f| **f > 3.0 * scale * table_max)
            .count();
        let modest = forces
            .iter()
            .filter(|f| **f <= 2.0 * scale * table_max)
            .count();
        let drawn = fig.points() - 100; // the muscle curve has all 100
        assert!(
            drawn >= modest && drawn <= 300 - huge,
            "{network}: {drawn} forces drawn; {modest} are within 2× the muscle, {huge} beyond 3×"
        );
        if network == "pdm" {
            assert!(huge > 0, "the appendix PDM has near-collinear postures");
            let band = fig.keys.iter().find(|k| k.contains("not drawn")).unwrap();
            let worst = forces.iter().fold(0.0f64, |a, f| a.max(*f));
            assert!(
                band.contains(&format!("{worst:.0}")),
                "{band} names the largest force {worst}"
            );
            assert!(
                fig.pieces.values().any(|&p| p > 1),
                "the left-out postures break a curve"
            );
        } else {
            assert_eq!(drawn, 300);
        }
    }
}

#[test]
fn help_labels_the_builtin_table_illustrative() {
    let o = tendon(&["thesis-sweep", "--help"]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout).contains("ILLUSTRATIVE"));
}

#[test]
fn bad_muscle_tables_are_rejected_with_file_line_and_value_and_leave_no_output() {
    let dir = scratch("cli-bad");
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "one_row.csv",
            "toe1_angle_deg,torque\n0,50\n",
            &["one_row.csv", "at least 2"],
        ),
        (
            "empty.csv",
            "toe1_angle_deg,torque\n",
            &["empty.csv", "at least 2"],
        ),
        (
            "not_increasing.csv",
            "toe1_angle_deg,torque\n-30,1\n0,2\n0,3\n",
            &["not_increasing.csv:4", "0"],
        ),
        (
            "decreasing.csv",
            "toe1_angle_deg,torque\n-30,1\n10,2\n5,3\n",
            &["decreasing.csv:4", "5"],
        ),
        (
            "nan.csv",
            "toe1_angle_deg,torque\n-30,1\n0,NaN\n60,3\n",
            &["nan.csv:3", "NaN"],
        ),
        (
            "inf.csv",
            "toe1_angle_deg,torque\n-30,1\ninf,2\n",
            &["inf.csv:3", "inf"],
        ),
        (
            "text.csv",
            "toe1_angle_deg,torque\n-30,1\n0,abc\n60,3\n",
            &["text.csv:3", "abc"],
        ),
        (
            "no_header.csv",
            "-30,1\n0,2\n60,3\n",
            &["no_header.csv:1", "header"],
        ),
        (
            "fields.csv",
            "toe1_angle_deg,torque\n-30,1,7\n0,2\n",
            &["fields.csv:2", "2 fields"],
        ),
    ];
    for (name, text, expect) in cases {
        let table = dir.join(name);
        std::fs::write(&table, text).unwrap();
        for network in ["parallel", "pdm"] {
            let out = dir.join(format!("{name}.{network}.out.csv"));
            let o = tendon(&[
                "thesis-sweep",
                "--network",
                network,
                "--muscle-csv",
                table.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ]);
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(!o.status.success(), "{name}: accepted");
            for e in *expect {
                assert!(err.contains(e), "{name}: stderr {err:?} lacks {e:?}");
            }
            assert!(!out.exists(), "{name}: partial output left behind");
        }
    }
    // A failing run leaves an existing output untouched, and no temporary files.
    let out = dir.join("keep.csv");
    std::fs::write(&out, "previous\n").unwrap();
    let o = tendon(&[
        "thesis-sweep",
        "--network",
        "pdm",
        "--muscle-csv",
        dir.join("nan.csv").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "previous\n");
    let o = tendon(&[
        "thesis-sweep",
        "--network",
        "pdm",
        "--scale",
        "NaN",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--scale"));
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "previous\n");
    let missing = tendon(&[
        "thesis-sweep",
        "--network",
        "pdm",
        "--muscle-csv",
        "/nonexistent/m.csv",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&missing.stderr).contains("/nonexistent/m.csv"));
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

/// Every refused argument or file exits 1 (docs/cli.md), including the ones the argument
/// parser refuses; help exits 0; a negative or overflowing scale, negative grasp angles, an
/// empty model and no arguments are refused by name; no `-0.0` reaches the JSON.
#[test]
fn refusals_exit_1_and_the_json_has_no_negative_zero() {
    let dir = tendon_crosscheck::scratch("cli_refusals");
    for args in [
        vec!["solve"],
        vec!["solve", "a.toml", "b.toml"],
        vec!["thesis-sweep", "--network", "foo", "--out", "x.csv"],
    ] {
        let o = tendon(&args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
    }
    assert_eq!(tendon(&["--help"]).status.code(), Some(0));
    let out = dir.join("s.csv");
    for scale in ["-1", "0", "nan", "1e308"] {
        let o = tendon(&[
            "thesis-sweep",
            "--network",
            "pdm",
            "--scale",
            scale,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(1), "--scale {scale}");
        assert!(String::from_utf8_lossy(&o.stderr).contains("--scale"));
        assert!(!out.exists());
    }
    // Negative numbers are values, refused by name (not taken for flags).
    let grasp = dir.join("g.csv");
    for (command, flag, value) in [
        ("grasp", "--step", "-5"),
        ("grasp", "--block-at", "-10"),
        ("grasp", "--to", "-30"),
        ("compare-networks", "--step", "-1"),
    ] {
        let o = tendon(&[command, flag, value, "--out", grasp.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(1), "{flag} {value}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(&format!("{flag} {value} must be")), "{err}");
        assert!(!grasp.exists());
    }
    let empty = dir.join("empty.toml");
    std::fs::write(&empty, "").unwrap();
    let o = tendon(&["solve", empty.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("empty.toml: is empty"));
    let root = tendon_crosscheck::root();
    for m in [
        "models/thesis/pdm_anatomical.toml",
        "models/human/ecrl_fdp_pdm.toml",
    ] {
        let o = tendon(&["solve", root.join(m).to_str().unwrap()]);
        assert!(!String::from_utf8_lossy(&o.stdout).contains("-0.0,"), "{m}");
    }
}

/// A table narrower than the sweep's −30…60° is used (extrapolated, as Octave's `pchip`),
/// with a warning naming its span and, here, the negative torque it extrapolates to (SciPy's
/// `PchipInterpolator` of these rows: −20.0 at 40°); a table spanning the sweep warns nothing.
#[test]
fn a_narrow_muscle_table_warns_of_its_extrapolation() {
    let dir = scratch("cli-narrow-table");
    let table = dir.join("narrow.csv");
    std::fs::write(&table, "angle,torque\n-10,60\n0,80\n10,70\n20,40\n").unwrap();
    let out = dir.join("out.csv");
    let o = tendon(&[
        "thesis-sweep",
        "--network",
        "parallel",
        "--muscle-csv",
        table.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("warning: the muscle table spans -10…20°")
            && err.contains("falls to -20.000 at 40.0°"),
        "{err}"
    );
    let o = tendon(&[
        "thesis-sweep",
        "--network",
        "parallel",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        o.status.success() && o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}
