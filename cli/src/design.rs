//! `tendon design`: the implant and surgical values that share the muscle's force most
//! evenly over grasp scenarios (`tendon_fit::design`), written as the designed model, the
//! numbers of the design and a before/after figure.

use std::path::Path;

use tendon_fit::design::{self, Evaluation, Spec};

use crate::solve::{MAX_ELEMENTS, MAX_NODES};
use crate::svg;

/// Reads SPEC.toml (its `model` relative to the spec's folder), designs, and writes
/// `out/model.toml`, `out/design.json` and `out/design.svg`.
pub fn run(spec_path: &Path, starts: usize, out: &Path) -> Result<(), String> {
    let file = spec_path.display().to_string();
    let text = tendon_model::read_text_file(spec_path, &file).map_err(|e| e.to_string())?;
    let folder = spec_path.parent().unwrap_or(Path::new("."));
    let spec = Spec::parse::<MAX_NODES, MAX_ELEMENTS>(&text, &file, |m| {
        let path = folder.join(m);
        let name = path.display().to_string();
        tendon_model::read_text_file(&path, &name)
            .map(|t| (t, name))
            .map_err(|e| e.to_string())
    })
    .map_err(|e| e.to_string())?;
    let d =
        design::design::<MAX_NODES, MAX_ELEMENTS>(&spec, starts, 400).map_err(|e| e.to_string())?;
    let report = serde_json::to_string_pretty(&d.to_json(&spec)).map_err(|e| e.to_string())? + "\n";
    let figure = figure(&spec, &d.before, &d.after);
    std::fs::create_dir_all(out)
        .map_err(|e| format!("{}: cannot make the folder: {e}", out.display()))?;
    crate::write_atomic(&out.join("model.toml"), d.model_text.as_bytes())?;
    crate::write_atomic(&out.join("design.json"), report.as_bytes())?;
    crate::write_atomic(&out.join("design.svg"), figure.as_bytes())?;
    for w in &d.warnings {
        eprintln!("tendon: warning: {w}");
    }
    Ok(())
}

/// Each scenario's forces over the chosen elements (1 … n), before (dashed) and after.
fn figure(spec: &Spec, before: &Evaluation, after: &Evaluation) -> String {
    // The scenario that sets the objective after the design: the least even one.
    let unevenness = |f: &Vec<f64>| {
        let (lo, hi) = f
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        let sum: f64 = f.iter().sum();
        if spec.objective_name() == "worst_ratio" {
            -(lo / hi)
        } else {
            (hi - lo) / sum
        }
    };
    let worst = after
        .forces
        .iter()
        .enumerate()
        .max_by(|a, b| unevenness(a.1).total_cmp(&unevenness(b.1)))
        .map(|(k, _)| k);
    let mut series = Vec::new();
    for (k, s) in spec.scenarios.iter().enumerate() {
        let color = svg::COLORS[k % svg::COLORS.len()];
        for (e, tag, dashed) in [(before, "before", true), (after, "after", false)] {
            if let Some(f) = e.forces.get(k) {
                series.push(svg::Series {
                    label: format!(
                        "{}, {tag}{}",
                        s.name,
                        if !dashed && worst == Some(k) {
                            " (the worst)"
                        } else {
                            ""
                        }
                    ),
                    color,
                    dashed,
                    line: true,
                    shape: svg::SHAPES[(2 * k + usize::from(!dashed)) % svg::SHAPES.len()],
                    points: f
                        .iter()
                        .enumerate()
                        .map(|(i, &x)| (i as f64 + 1.0, x))
                        .collect(),
                    marks: Vec::new(),
                });
            }
        }
    }
    let show = |o: Option<f64>| o.map_or("none".to_string(), |v| format!("{v:.4}"));
    svg::Plot {
        title: format!(
            "{}: {} before, {} after",
            spec.objective_name(),
            show(before.objective),
            show(after.objective)
        ),
        x_label: "tendon".into(),
        y_label: "tendon force (N)".into(),
        x_ticks: (1..=spec.forces.len()).map(|i| i as f64).collect(),
        x_tick_labels: spec.forces.iter().map(|(_, id)| id.clone()).collect(),
        series,
        bands: Vec::new(),
    }
    .render()
}
