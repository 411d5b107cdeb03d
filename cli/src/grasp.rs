//! `tendon grasp`: the adaptive grasp of the seed's Figure 1.1.1 on the human ECRL-to-FDP
//! transfer. All four fingers close together (MCP 0 → `--to` degrees) with the ECRL fully
//! active; one finger (`--blocked`) meets an object at `--block-at` degrees and stops while
//! the others keep closing. Each finger's tendon force, for the coupled transfer and for the
//! hierarchical PDM, shows whether the blocked finger keeps gripping. CSV + SVG.

use std::path::{Path, PathBuf};

use tendon_core::dofs::DofVector;
use tendon_core::equilibrium;
use tendon_model::Model;

use crate::solve::{MAX_ELEMENTS, MAX_NODES};
use crate::svg;

const COUPLED: &str = include_str!("../../models/human/ecrl_fdp_coupled.toml");
const PDM: &str = include_str!("../../models/human/ecrl_fdp_pdm.toml");

pub const FINGERS: [&str; 4] = ["index", "middle", "ring", "little"];

pub struct Row {
    pub network: &'static str,
    pub closing_deg: f64,
    pub angles: [f64; 4],
    /// Tension of each finger's FDP tendon (N).
    pub force: [f64; 4],
    pub slack: [bool; 4],
    pub muscle_force: f64,
    pub converged: bool,
}

fn load(path: &Option<PathBuf>, builtin: &str, name: &str) -> Result<Model, String> {
    let (text, file) = match path {
        Some(p) => (
            tendon_model::read_text_file(p, &p.display().to_string()).map_err(|e| e.to_string())?,
            p.display().to_string(),
        ),
        None => (builtin.to_string(), format!("built-in {name} model")),
    };
    let m = Model::parse(&text, &file, MAX_NODES, MAX_ELEMENTS).map_err(|e| e.to_string())?;
    for f in FINGERS {
        if m.joint_index(&tendon_model::Id::Str(format!("{f}_mcp")))
            .is_none()
        {
            return Err(format!("{file}: needs a [[joint]] \"{f}_mcp\""));
        }
        if m.element_index(&tendon_model::Id::Str(format!("fdp_{f}")))
            .is_none()
        {
            return Err(format!("{file}: needs an element \"fdp_{f}\""));
        }
    }
    Ok(m)
}

/// Closes all fingers from 0 to `to` degrees in `step`s, `blocked` stopping at `block_at`;
/// each posture warm-started from the previous one (the grasp is one continuous motion).
pub fn sweep(
    model: &Model,
    name: &'static str,
    blocked: usize,
    block_at: f64,
    to: f64,
    step: f64,
) -> Result<Vec<Row>, String> {
    let (mut net, joints) = model
        .build::<f64, MAX_NODES, MAX_ELEMENTS>()
        .map_err(|e| e.to_string())?;
    let joint_of = |f: &str| {
        model
            .joint_index(&tendon_model::Id::Str(format!("{f}_mcp")))
            .unwrap_or(0)
    };
    let tendon_of = |f: &str| {
        model
            .element_index(&tendon_model::Id::Str(format!("fdp_{f}")))
            .unwrap_or(0)
    };
    let muscle = model
        .elements
        .iter()
        .position(|e| matches!(e.law, tendon_model::Law::Thelen2003Muscle { .. }));
    let count = (to / step).round().max(1.0) as usize;
    let mut warm: Option<DofVector<f64, MAX_NODES>> = None;
    let mut rows = Vec::new();
    for i in 0..=count {
        let closing = to * i as f64 / count as f64;
        let mut angles = [closing; 4];
        angles[blocked] = closing.min(block_at);
        for (f, a) in FINGERS.iter().zip(angles) {
            joints[joint_of(f)]
                .place(&mut net, a.to_radians())
                .map_err(|e| e.to_string())?;
        }
        let s = equilibrium::solve(&net, warm.as_ref(), &model.solver.settings())
            .map_err(|e| e.to_string())?;
        let mut force = [0.0; 4];
        let mut slack = [false; 4];
        for (k, f) in FINGERS.iter().enumerate() {
            force[k] = s.force[tendon_of(f)];
            slack[k] = s.slack[tendon_of(f)];
        }
        rows.push(Row {
            network: name,
            closing_deg: closing,
            angles,
            force,
            slack,
            muscle_force: muscle.map_or(0.0, |m| s.force[m]),
            converged: s.converged,
        });
        if s.converged {
            warm = Some(s.positions);
        }
    }
    Ok(rows)
}

#[allow(clippy::too_many_arguments)]
pub fn run(
    coupled: Option<PathBuf>,
    pdm: Option<PathBuf>,
    blocked: &str,
    block_at: f64,
    to: f64,
    step: f64,
    out: &Path,
    plot: Option<&Path>,
) -> Result<(), String> {
    let b = FINGERS
        .iter()
        .position(|f| *f == blocked)
        .ok_or_else(|| format!("--blocked {blocked:?} must be one of {FINGERS:?}"))?;
    if !(to > 0.0 && to <= 90.0) {
        return Err(format!("--to {to} must be in (0, 90] degrees"));
    }
    if !(0.0..=to).contains(&block_at) {
        return Err(format!(
            "--block-at {block_at} must be in [0, --to = {to}] degrees"
        ));
    }
    if !(step > 0.0 && step <= to) {
        return Err(format!("--step {step} must be in (0, --to] degrees"));
    }
    if to / step > 100_000.0 {
        return Err(format!(
            "--step {step} gives {:.0} postures from 0 to --to = {to} degrees; at most 100000",
            to / step
        ));
    }
    let cm = load(&coupled, COUPLED, "coupled")?;
    let pm = load(&pdm, PDM, "pdm")?;
    let mut rows = sweep(&cm, "coupled", b, block_at, to, step)?;
    rows.extend(sweep(&pm, "pdm", b, block_at, to, step)?);
    let mut csv = String::from("network,closing_deg");
    for f in FINGERS {
        csv += &format!(",angle_{f}_deg");
    }
    for f in FINGERS {
        csv += &format!(",force_{f}_N");
    }
    for f in FINGERS {
        csv += &format!(",slack_{f}");
    }
    csv += ",muscle_force_N,converged\n";
    for r in &rows {
        csv += &format!("{},{}", r.network, r.closing_deg);
        for a in r.angles {
            csv += &format!(",{a}");
        }
        for f in r.force {
            csv += &format!(",{f}");
        }
        for s in r.slack {
            csv += &format!(",{s}");
        }
        csv += &format!(",{},{}\n", r.muscle_force, r.converged);
    }
    let svg = plot.map(|_| {
        let mut series = Vec::new();
        for (net, dashed, label) in [("coupled", false, "coupled"), ("pdm", true, "PDM")] {
            for (k, f) in FINGERS.iter().enumerate() {
                let sel: Vec<&Row> = rows.iter().filter(|r| r.network == net).collect();
                series.push(svg::Series {
                    label: format!("{label}: {f}{}", if k == b { " (blocked)" } else { "" }),
                    color: svg::COLORS[k],
                    dashed,
                    line: true,
                    shape: svg::SHAPES[k],
                    points: sel.iter().map(|r| (r.closing_deg, r.force[k])).collect(),
                    marks: vec![svg::Marks {
                        label: "tendon slack".into(),
                        shape: svg::Shape::Circle,
                        points: sel
                            .iter()
                            .filter(|r| r.slack[k])
                            .map(|r| (r.closing_deg, r.force[k]))
                            .collect(),
                    }],
                });
            }
        }
        let ticks = (0..=((to / 10.0).floor() as usize))
            .map(|i| i as f64 * 10.0)
            .collect();
        svg::Plot {
            title: format!("FDP tendon forces, {blocked} blocked at {block_at}°"),
            x_label: "closing angle of the free fingers, MCP (deg)".into(),
            y_label: "tendon force (N)".into(),
            x_ticks: ticks,
            x_tick_labels: Vec::new(),
            series,
            bands: Vec::new(),
        }
        .render()
    });
    crate::write_atomic(out, csv.as_bytes())?;
    if let (Some(p), Some(s)) = (plot, svg) {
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
