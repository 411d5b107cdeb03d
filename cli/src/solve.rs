//! `tendon solve MODEL.toml`: model file → fixed-size network → nonlinear equilibrium →
//! SPEC.md's JSON on stdout.

use std::path::Path;

use serde_json::{json, Value};
use tendon_core::equilibrium;
use tendon_model::Model;

/// Compiled capacity of the networks the CLI solves.
pub const MAX_NODES: usize = 32;
pub const MAX_ELEMENTS: usize = 64;

/// The solved model as SPEC.md's JSON object.
pub fn solve_to_json(model: &Model) -> Result<Value, String> {
    let net = model
        .network::<MAX_NODES, MAX_ELEMENTS>()
        .map_err(|e| e.to_string())?;
    let s = equilibrium::solve(&net, None, &model.settings).map_err(|e| e.to_string())?;
    let nodes: Vec<Value> = model
        .nodes
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let p = s.positions.node(i);
            json!({"id": n.id, "x": p[0], "y": p[1]})
        })
        .collect();
    let elements: Vec<Value> = model
        .elements
        .iter()
        .enumerate()
        .map(|(i, e)| {
            let mut v = json!({"id": e.id, "force": s.force[i], "length": s.length[i], "slack": s.slack[i]});
            if matches!(e.law, tendon_model::LawDesc::Thelen2003Muscle { .. }) {
                v["fiber_length"] = json!(s.fiber_length[i]);
            }
            v
        })
        .collect();
    let reactions: Vec<Value> = model
        .nodes
        .iter()
        .enumerate()
        .filter(|(_, n)| n.fixed)
        .map(|(i, n)| {
            let r = s.reaction.node(i);
            json!({"node": n.id, "fx": r[0], "fy": r[1]})
        })
        .collect();
    Ok(json!({
        "converged": s.converged,
        "iterations": s.iterations,
        "residual": s.residual,
        "nodes": nodes,
        "elements": elements,
        "reactions": reactions,
    }))
}

pub fn run(path: &Path) -> Result<(), String> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| format!("{file}: cannot read: {e}"))?;
    let model = Model::parse(&text, &file, MAX_NODES, MAX_ELEMENTS).map_err(|e| e.to_string())?;
    let out = solve_to_json(&model).map_err(|e| format!("{file}: {e}"))?;
    if out["converged"] == false {
        eprintln!(
            "tendon: warning: {file}: no equilibrium within the iteration limit (see \"residual\")"
        );
    }
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    match writeln!(stdout, "{out}") {
        // A closed pipe (`tendon solve m.toml | head`) is the reader's choice, not an error.
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(format!("cannot write to stdout: {e}"))
        }
        _ => Ok(()),
    }
}
