//! `tendon solve MODEL.toml`: model file → fixed-size network → nonlinear equilibrium →
//! the JSON of docs/cli.md on stdout.

use std::path::Path;

use serde_json::{json, Value};
use tendon_core::equilibrium;
use tendon_model::Model;

/// Compiled capacity of the networks the CLI solves.
pub const MAX_NODES: usize = 32;
pub const MAX_ELEMENTS: usize = 64;

/// `x` with a negative zero made positive (`-0.0 + 0.0 = 0.0`): the JSON says `0.0`.
fn tidy(x: f64) -> f64 {
    x + 0.0
}

/// The solved model as the JSON object of docs/cli.md, and whether the only balance found inverts a
/// strut triangle (`Solution::inverted`, which the JSON does not carry).
pub fn solve_to_json(model: &Model) -> Result<(Value, bool), String> {
    let (net, _) = model
        .build::<f64, MAX_NODES, MAX_ELEMENTS>()
        .map_err(|e| e.to_string())?;
    let s = equilibrium::solve(&net, None, &model.solver.settings()).map_err(|e| e.to_string())?;
    let ids = &model.ids;
    let nodes: Vec<Value> = (0..model.nodes.len())
        .map(|i| {
            let p = s.positions.node(i);
            json!({"id": ids.nodes[i], "x": tidy(p[0]), "y": tidy(p[1])})
        })
        .collect();
    let elements: Vec<Value> = model
        .elements
        .iter()
        .enumerate()
        .map(|(i, e)| {
            let mut v = json!({"id": ids.elements[i], "force": tidy(s.force[i]), "length": s.length[i], "slack": s.slack[i]});
            if matches!(e.law, tendon_model::Law::Thelen2003Muscle { .. }) {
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
        .map(|(i, _)| {
            let r = s.reaction.node(i);
            json!({"node": ids.nodes[i], "fx": tidy(r[0]), "fy": tidy(r[1])})
        })
        .collect();
    Ok((
        json!({
            "converged": s.converged,
            "iterations": s.iterations,
            "residual": s.residual,
            "nodes": nodes,
            "elements": elements,
            "reactions": reactions,
        }),
        s.inverted,
    ))
}

/// Exit status of `tendon solve` when the JSON was printed but holds no equilibrium
/// (`"converged": false`); 1 is every other failure (bad input, unreadable file).
pub const EXIT_NOT_CONVERGED: u8 = 2;

/// Whether the printed JSON holds an equilibrium.
pub enum Outcome {
    Converged,
    NotConverged,
}

pub fn run(path: &Path) -> Result<Outcome, String> {
    let file = path.display().to_string();
    let model = Model::from_file(path, MAX_NODES, MAX_ELEMENTS).map_err(|e| e.to_string())?;
    let (out, inverted) = solve_to_json(&model).map_err(|e| format!("{file}: {e}"))?;
    let outcome = if out["converged"] == true {
        Outcome::Converged
    } else {
        Outcome::NotConverged
    };
    if let Outcome::NotConverged = outcome {
        let iterations = out["iterations"].as_u64().unwrap_or(0);
        let limit = model.solver.max_iterations as u64;
        let why = if inverted {
            "the only balance found flips a strut through a node that pulls on both its ends (an implant through its tendons), which the model forbids".to_string()
        } else if iterations >= limit {
            format!("the solver used all {limit} iterations")
        } else {
            format!("the solver stopped after {iterations} of {limit} iterations without progress")
        };
        let held = model.nodes.iter().any(|n| n.fixed);
        let hint = if held {
            ""
        } else {
            " (no node is fixed: nothing holds the network)"
        };
        if inverted {
            eprintln!("tendon: warning: {file}: no equilibrium: {why}{hint}; exit status {EXIT_NOT_CONVERGED}");
        } else {
            eprintln!("tendon: warning: {file}: no equilibrium: {why}{hint}; the out-of-balance force is {} (\"residual\"); exit status {EXIT_NOT_CONVERGED}", out["residual"]);
        }
    }
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    match writeln!(stdout, "{out}") {
        // A closed pipe (`tendon solve m.toml | head`) is the reader's choice, not an error.
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(format!("cannot write to stdout: {e}"))
        }
        _ => Ok(outcome),
    }
}
