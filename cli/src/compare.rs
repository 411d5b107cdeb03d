//! `tendon compare-networks`: how evenly the muscle force splits between the toes with
//! and without the PDM, across Toe1/Toe2 postures, in the nonlinear mode with
//! anatomical slack lengths (tendons can go slack). CSV + SVG.

use std::path::{Path, PathBuf};

use tendon_core::dofs::DofVector;
use tendon_core::equilibrium;
use tendon_core::spec::Quantity;
use tendon_model::Model;

use crate::solve::{MAX_ELEMENTS, MAX_NODES};
use crate::svg;

const PARALLEL: &str = include_str!("../../models/thesis/parallel_anatomical.toml");
const PDM: &str = include_str!("../../models/thesis/pdm_anatomical.toml");

/// Toe2 MTP angles of the thesis experiments (seed §3.2.1).
pub const TOE2_ANGLES: [f64; 3] = [-30.0, 0.0, 60.0];

pub struct Row {
    pub network: String,
    pub toe1_deg: f64,
    pub toe2_deg: f64,
    pub force: [f64; 2],
    pub torque: [f64; 2],
    pub slack: [bool; 2],
    pub converged: bool,
    pub iterations: usize,
    pub residual: f64,
}

impl Row {
    pub fn share_toe1(&self) -> f64 {
        let total = self.force[0] + self.force[1];
        if total > 0.0 {
            self.force[0] / total
        } else {
            f64::NAN
        }
    }
}

fn load(path: &Option<PathBuf>, builtin: &str, name: &str) -> Result<(Model, String), String> {
    let (text, file) = match path {
        Some(p) => (
            tendon_model::read_text_file(p, &p.display().to_string()).map_err(|e| e.to_string())?,
            p.display().to_string(),
        ),
        None => (builtin.to_string(), format!("built-in {name} model")),
    };
    let m = Model::parse(&text, &file, MAX_NODES, MAX_ELEMENTS).map_err(|e| e.to_string())?;
    if m.joints.len() != 2 {
        return Err(format!(
            "{file}: needs exactly two [[joint]]s (Toe1, then Toe2); it has {}",
            m.joints.len()
        ));
    }
    Ok((m, file))
}

/// Sweeps Toe1 over −30…60° (`step` degrees) for each Toe2 angle, warm-starting each
/// posture from the previous one.
pub fn sweep(model: &Model, name: &str, step: f64) -> Result<Vec<Row>, String> {
    let (mut net, joints) = model
        .build::<f64, MAX_NODES, MAX_ELEMENTS>()
        .map_err(|e| e.to_string())?;
    let units = model.units();
    let mut rows = Vec::new();
    let count = (90.0 / step).round() as usize;
    for &toe2 in &TOE2_ANGLES {
        let mut warm: Option<DofVector<f64, MAX_NODES>> = None;
        for i in 0..=count {
            let toe1 = -30.0 + 90.0 * i as f64 / count as f64;
            joints[0]
                .place(&mut net, toe1.to_radians())
                .map_err(|e| e.to_string())?;
            joints[1]
                .place(&mut net, toe2.to_radians())
                .map_err(|e| e.to_string())?;
            let s = equilibrium::solve(&net, warm.as_ref(), &model.solver.settings())
                .map_err(|e| e.to_string())?;
            let mut force = [0.0; 2];
            let mut torque = [0.0; 2];
            let mut slack = [true; 2];
            for (t, j) in joints.iter().enumerate() {
                let r = s.reaction.node(j.node);
                force[t] = (r[0] * r[0] + r[1] * r[1]).sqrt();
                torque[t] = units.to_si(Quantity::Torque, j.torque(&s.reaction));
                slack[t] = net
                    .elements()
                    .iter()
                    .enumerate()
                    .filter(|(_, e)| e.from == j.node || e.to == j.node)
                    .all(|(k, _)| s.slack[k]);
            }
            rows.push(Row {
                network: name.to_string(),
                toe1_deg: toe1,
                toe2_deg: toe2,
                force,
                torque,
                slack,
                converged: s.converged,
                iterations: s.iterations,
                residual: s.residual,
            });
            warm = Some(s.positions);
        }
    }
    Ok(rows)
}

const NETWORKS: [(&str, bool, &str); 2] =
    [("parallel", false, "coupled (Y)"), ("pdm", true, "PDM")];

/// One series per network and Toe2 angle of `value` against the Toe1 angle; the series of
/// network `n` and Toe2 angle `k` has colour `k` and symbol `3n + k`.
fn series_by_posture(
    rows: &[Row],
    value: impl Fn(&Row) -> f64,
    marks: impl Fn(&[&Row], &dyn Fn(&Row) -> f64) -> Vec<svg::Marks>,
) -> Vec<svg::Series> {
    let mut series = Vec::new();
    for (n, (net, dashed, label)) in NETWORKS.into_iter().enumerate() {
        for (k, &toe2) in TOE2_ANGLES.iter().enumerate() {
            let sel: Vec<&Row> = rows
                .iter()
                .filter(|r| r.network == net && r.toe2_deg == toe2)
                .collect();
            series.push(svg::Series {
                label: format!("{label}, Toe2 {toe2}°"),
                color: svg::COLORS[k],
                dashed,
                line: true,
                shape: svg::SHAPES[3 * n + k],
                points: sel.iter().map(|r| (r.toe1_deg, value(r))).collect(),
                marks: marks(&sel, &value),
            });
        }
    }
    series
}

/// Rings where Toe1's tendon is slack and crosses where Toe2's is.
fn slack_marks(sel: &[&Row], value: &dyn Fn(&Row) -> f64) -> Vec<svg::Marks> {
    [(0, svg::Shape::Circle), (1, svg::Shape::Cross)]
        .into_iter()
        .map(|(toe, shape)| svg::Marks {
            label: format!("Toe{}'s tendon slack", toe + 1),
            shape,
            points: sel
                .iter()
                .filter(|r| r.slack[toe])
                .map(|r| (r.toe1_deg, value(r)))
                .collect(),
        })
        .collect()
}

fn toe1_ticks() -> Vec<f64> {
    vec![-30.0, -15.0, 0.0, 15.0, 30.0, 45.0, 60.0]
}

/// Toe1's share of the two toe forces (undefined, so not drawn, where both are slack).
fn share_plot(rows: &[Row]) -> String {
    svg::Plot {
        title: "Toe1's share of the two toe forces".into(),
        x_label: "Toe1 MTP angle (deg)".into(),
        y_label: "Toe1 force / (Toe1 force + Toe2 force)".into(),
        x_ticks: toe1_ticks(),
        x_tick_labels: Vec::new(),
        series: series_by_posture(rows, Row::share_toe1, slack_marks),
        bands: Vec::new(),
    }
    .render()
}

/// The thesis' Figure 4.3.4 in the nonlinear mode: Toe1's joint torque against its angle,
/// one curve per Toe2 angle, for both networks.
fn torque_plot_svg(rows: &[Row], unit: &str) -> String {
    let unit = if unit == "nm" { "N·m" } else { "model units" };
    svg::Plot {
        title: "Toe1 torque–angle, nonlinear mode (Figure 4.3.4's form)".into(),
        x_label: "Toe1 MTP angle (deg)".into(),
        y_label: format!("Toe1 torque ({unit}, in the joint's action)"),
        x_ticks: toe1_ticks(),
        x_tick_labels: Vec::new(),
        series: series_by_posture(rows, |r| r.torque[0], slack_marks),
        bands: Vec::new(),
    }
    .render()
}

#[allow(clippy::too_many_arguments)]
pub fn run(
    parallel: Option<PathBuf>,
    pdm: Option<PathBuf>,
    step: f64,
    out: &Path,
    plot: Option<&Path>,
    torque_plot: Option<&Path>,
) -> Result<(), String> {
    if !(step > 0.0 && step <= 90.0) {
        return Err(format!("--step {step} must be in (0, 90] degrees"));
    }
    if 90.0 / step > 100_000.0 {
        return Err(format!(
            "--step {step} gives {:.0} Toe1 postures over -30…60 degrees; at most 100000",
            90.0 / step
        ));
    }
    let (ym, _) = load(&parallel, PARALLEL, "parallel")?;
    let (pm, _) = load(&pdm, PDM, "pdm")?;
    let mut rows = sweep(&ym, "parallel", step)?;
    rows.extend(sweep(&pm, "pdm", step)?);
    let torque_unit = if ym.length_unit_m.is_some() {
        "nm"
    } else {
        "model"
    };
    let mut csv = format!(
        "network,toe1_angle_deg,toe2_angle_deg,force_toe1,force_toe2,share_toe1,torque_toe1_{torque_unit},torque_toe2_{torque_unit},slack_toe1,slack_toe2,converged,iterations,residual\n"
    );
    for r in &rows {
        csv += &format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            r.network,
            r.toe1_deg,
            r.toe2_deg,
            r.force[0],
            r.force[1],
            r.share_toe1(),
            r.torque[0],
            r.torque[1],
            r.slack[0],
            r.slack[1],
            r.converged,
            r.iterations,
            r.residual
        );
    }
    let share_svg = plot.map(|_| share_plot(&rows));
    let torque_svg = torque_plot.map(|_| torque_plot_svg(&rows, torque_unit));
    crate::write_atomic(out, csv.as_bytes())?;
    if let (Some(p), Some(s)) = (plot, share_svg) {
        crate::write_atomic(p, s.as_bytes())?;
    }
    if let (Some(p), Some(s)) = (torque_plot, torque_svg) {
        crate::write_atomic(p, s.as_bytes())?;
    }
    let failed = rows.iter().filter(|r| !r.converged).count();
    if failed > 0 {
        eprintln!(
            "tendon: warning: {failed} postures did not converge (see the `converged` column)"
        );
    }
    Ok(())
}
