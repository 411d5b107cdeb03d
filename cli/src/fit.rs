//! `tendon fit`: calibrates named values of a model file to measured postures
//! (`tendon-fit`), and writes the fitted model, the numbers of the fit and a figure of the
//! measured against the fitted values.

use std::path::Path;

use serde_json::{json, Map, Value};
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
        serde_json::to_string_pretty(&report(&params, &fit)).map_err(|e| e.to_string())? + "\n";
    let figure = figure(&model, &data, &fit);
    std::fs::create_dir_all(out)
        .map_err(|e| format!("{}: cannot make the folder: {e}", out.display()))?;
    crate::write_atomic(&out.join("model.toml"), fit.model_text.as_bytes())?;
    crate::write_atomic(&out.join("fit.json"), report.as_bytes())?;
    crate::write_atomic(&out.join("fit.svg"), figure.as_bytes())?;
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

/// `fit.json`.
fn report(params: &[Param], fit: &Fit) -> Value {
    let mut values = Map::new();
    let mut errors = Map::new();
    for ((p, &v), e) in params.iter().zip(&fit.values).zip(&fit.standard_errors) {
        values.insert(p.name.clone(), json!(v));
        errors.insert(p.name.clone(), e.map_or(Value::Null, |e| json!(e)));
    }
    let at_bound: Vec<&str> = params
        .iter()
        .zip(&fit.at_bound)
        .filter(|(_, b)| **b)
        .map(|(p, _)| p.name.as_str())
        .collect();
    json!({
        "parameters": values,
        "standard_errors": errors,
        "at_bound": at_bound,
        "rms_residual": fit.rms_residual,
        "converged": fit.converged,
        "message": fit.message,
        "evaluations": fit.evaluations,
    })
}

/// Measured values (symbols) and the fitted model's (lines) against the angle of the joint
/// with the most distinct angles in the data, a curve per measured column and setting of
/// the other joints (at most six settings; more are drawn as one curve per column).
fn figure(model: &Model, data: &Data, fit: &Fit) -> String {
    let postures = data.postures();
    let distinct = |j: usize| {
        let mut a: Vec<f64> = postures.iter().map(|p| p.angles[j]).collect();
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
                // Degrees as the data gave them, not their round trip through radians.
                let deg = (postures[posture].angles[j].to_degrees() * 1e6).round() / 1e6;
                format!("{} {deg}°", model.ids.joints[j].text())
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
    if settings.len() > 6 {
        settings = vec![String::new()];
    }
    let grouped = settings.len() > 1 || settings.first().is_some_and(|s| !s.is_empty());
    let mut series = Vec::new();
    for column in data.columns() {
        for set in &settings {
            let k = series.len() / 2;
            let color = svg::COLORS[k % svg::COLORS.len()];
            let dashed = k >= svg::COLORS.len();
            let picked: Vec<(f64, f64, f64)> = data
                .measurements()
                .iter()
                .zip(&fit.fitted)
                .filter(|(m, _)| &m.column == column && (!grouped || &setting(m.posture) == set))
                .map(|(m, &f)| (x(m.posture), m.value, f))
                .collect();
            if picked.is_empty() {
                continue;
            }
            let name = if grouped {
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
                line: true,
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
    svg::Plot {
        title: format!(
            "Measured and fitted (rms residual {:.3e})",
            fit.rms_residual
        ),
        x_label,
        y_label: "torque (N·m with [units] length) or force (N)".into(),
        x_ticks: Vec::new(),
        series,
        bands: Vec::new(),
    }
    .render()
}
