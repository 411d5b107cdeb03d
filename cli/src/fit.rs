//! `tendon fit`: calibrates named values of a model file to measured postures
//! (`tendon-fit`), and writes the fitted model, the numbers of the fit and a figure of the
//! measured against the fitted values.

use std::path::Path;

use tendon_fit::{Data, Fit, Options, Param};
use tendon_model::Model;

use crate::solve::{MAX_ELEMENTS, MAX_NODES};
use crate::svg;

/// Reads the model and the data, fits, and writes `out/model.toml`, `out/fit.json` and
/// `out/fit.svg` (all or nothing: each is rendered before any is written).
pub fn run(
    model_path: &Path,
    data_path: &Path,
    params: &[String],
    starts: usize,
    out: &Path,
) -> Result<(), String> {
    let file = model_path.display().to_string();
    let text = tendon_model::read_text_file(model_path, &file).map_err(|e| e.to_string())?;
    let model = Model::parse(&text, &file, MAX_NODES, MAX_ELEMENTS).map_err(|e| e.to_string())?;
    let data_file = data_path.display().to_string();
    let data_text =
        tendon_model::read_text_file(data_path, &data_file).map_err(|e| e.to_string())?;
    let data = Data::parse(&data_text, &data_file, &model).map_err(|e| e.to_string())?;
    let params: Vec<Param> = params
        .iter()
        .map(|p| Param::parse(p))
        .collect::<Result<_, _>>()
        .map_err(|e| e.to_string())?;
    let fit = tendon_fit::fit::<MAX_NODES, MAX_ELEMENTS>(
        &text,
        &file,
        &params,
        &data,
        Options {
            starts,
            ..Options::default()
        },
    )
    .map_err(|e| e.to_string())?;
    let report =
        serde_json::to_string_pretty(&fit.to_json(&params)).map_err(|e| e.to_string())? + "\n";
    // Torques and forces on axes of their own: fit.svg (the torques, or the forces when
    // only forces are measured) and fit-forces.svg (the forces, when both are).
    let torques = data.columns().iter().any(|c| c.starts_with("torque:"));
    let forces = data.columns().iter().any(|c| c.starts_with("force:"));
    let mut figures = vec![(
        "fit.svg",
        figure(
            &model,
            &data,
            &fit,
            if torques { "torque:" } else { "force:" },
        ),
    )];
    if torques && forces {
        figures.push(("fit-forces.svg", figure(&model, &data, &fit, "force:")));
    }
    std::fs::create_dir_all(out)
        .map_err(|e| format!("{}: cannot make the folder: {e}", out.display()))?;
    crate::write_atomic(&out.join("model.toml"), fit.model_text.as_bytes())?;
    crate::write_atomic(&out.join("fit.json"), report.as_bytes())?;
    for (name, svg) in &figures {
        crate::write_atomic(&out.join(name), svg.as_bytes())?;
    }
    for w in &fit.warnings {
        eprintln!("tendon: warning: {w}");
    }
    for (p, &b) in params.iter().zip(&fit.at_bound) {
        if b {
            eprintln!(
                "tendon: warning: {} ended at a bound of {}:{}; widen it if the model allows",
                p.name, p.lo, p.hi
            );
        }
    }
    if !fit.converged {
        eprintln!("tendon: warning: the fit did not converge: {}", fit.message);
    }
    Ok(())
}

/// The measured values of the columns starting with `kind` (symbols) and the fitted
/// model's (lines), against the angle of the joint with the most distinct angles in the
/// data: a curve per column and setting of the other joints (their angles to 0.1°), each in
/// increasing angle. With more than six settings, one set of points per column, measured
/// and fitted both as symbols (no line would join like postures).
fn figure(model: &Model, data: &Data, fit: &Fit, kind: &str) -> String {
    let postures = data.postures();
    let tenth = |rad: f64| (rad.to_degrees() * 10.0).round() / 10.0;
    let distinct = |j: usize| {
        let mut a: Vec<f64> = postures.iter().map(|p| tenth(p.angles[j])).collect();
        a.sort_by(f64::total_cmp);
        a.dedup();
        a.len()
    };
    let joint = (0..model.joints.len()).rev().max_by_key(|&j| distinct(j));
    let x =
        |posture: usize| joint.map_or(posture as f64, |j| postures[posture].angles[j].to_degrees());
    // The other joints' angles of a posture, as a label.
    let setting = |posture: usize| -> String {
        (0..model.joints.len())
            .filter(|&j| Some(j) != joint)
            .map(|j| {
                format!(
                    "{} {}°",
                    model.ids.joints[j].text(),
                    tenth(postures[posture].angles[j])
                )
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut settings: Vec<String> = Vec::new();
    for k in 0..postures.len() {
        let s = setting(k);
        if !settings.contains(&s) {
            settings.push(s);
        }
    }
    let grouped = settings.len() <= 6;
    if !grouped {
        settings = vec![String::new()];
    }
    let named = grouped && settings.iter().any(|s| !s.is_empty());
    let mut series = Vec::new();
    for column in data.columns().iter().filter(|c| c.starts_with(kind)) {
        for set in &settings {
            let k = series.len() / 2;
            let color = svg::COLORS[k % svg::COLORS.len()];
            let dashed = k >= svg::COLORS.len();
            let mut picked: Vec<(f64, f64, f64)> = data
                .measurements()
                .iter()
                .zip(&fit.fitted)
                .filter(|(m, _)| &m.column == column && (!grouped || &setting(m.posture) == set))
                .map(|(m, &f)| (x(m.posture), m.value, f))
                .collect();
            if picked.is_empty() {
                continue;
            }
            picked.sort_by(|a, b| a.0.total_cmp(&b.0));
            let name = if named {
                format!("{column}, {set}")
            } else {
                column.clone()
            };
            series.push(svg::Series {
                label: format!("{name}, measured"),
                color,
                dashed: false,
                line: false,
                shape: svg::SHAPES[(2 * k) % svg::SHAPES.len()],
                points: picked.iter().map(|p| (p.0, p.1)).collect(),
                marks: Vec::new(),
            });
            series.push(svg::Series {
                label: format!("{name}, fitted"),
                color,
                dashed,
                line: grouped,
                shape: svg::SHAPES[(2 * k + 1) % svg::SHAPES.len()],
                points: picked.iter().map(|p| (p.0, p.2)).collect(),
                marks: Vec::new(),
            });
        }
    }
    let x_label = match joint {
        Some(j) => format!("{} angle (deg)", model.ids.joints[j].text()),
        None => "posture (row)".to_string(),
    };
    let y_label = if kind == "torque:" {
        if model.length_unit_m.is_some() {
            "joint torque (N·m)"
        } else {
            "joint torque (N × model length unit)"
        }
    } else {
        "element force (N)"
    };
    svg::Plot {
        title: format!(
            "Measured and fitted (rms residual {:.3e} over all columns)",
            fit.rms_residual
        ),
        x_label,
        y_label: y_label.into(),
        x_ticks: Vec::new(),
        x_tick_labels: Vec::new(),
        series,
        bands: Vec::new(),
    }
    .render()
}
