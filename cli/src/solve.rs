//! `tendon solve MODEL.toml [--angle JOINT=DEG]… [--set NAME=VALUE]… [--postures FILE.csv]`:
//! model file (or `-`, standard input) → its numbers changed by name → fixed-size network
//! → nonlinear equilibrium at the joint angles → the JSON of docs/cli.md on stdout, or one
//! CSV row per posture of a batch.

use std::io::Write;
use std::path::Path;

use tendon_core::dofs::DofVector;
use tendon_model::solve::{tidy, Posable, Solved};
use tendon_model::{edit, read_text_file, Model};

/// Compiled capacity of the networks the CLI solves.
pub const MAX_NODES: usize = 32;
pub const MAX_ELEMENTS: usize = 64;

/// Exit status of `tendon solve` when the output was printed but holds no equilibrium
/// (`"converged": false`, or a batch row that did not converge); 1 is every other failure
/// (bad input, unreadable file).
pub const EXIT_NOT_CONVERGED: u8 = 2;

/// Whether the printed output holds an equilibrium (every posture's, for a batch).
pub enum Outcome {
    Converged,
    NotConverged,
}

/// What `tendon solve` was asked.
pub struct Request<'a> {
    /// The model file, or `-` for standard input.
    pub model: &'a Path,
    /// `JOINT=DEG`: the joint angles (the others at 0°).
    pub angles: &'a [String],
    /// `NAME=VALUE`: numbers of the model changed by name (`element.<id>.stiffness`, …).
    pub sets: &'a [String],
    /// A CSV of postures (a header of joint ids, one row of degrees per posture).
    pub postures: Option<&'a Path>,
}

/// `NAME=VALUE` split, the value a number; `what` names the option in errors.
fn assignment<'s>(what: &str, text: &'s str) -> Result<(&'s str, f64), String> {
    let (name, value) = text
        .split_once('=')
        .ok_or(format!("{what} {text:?}: expected NAME=VALUE"))?;
    let v: f64 = value
        .trim()
        .parse()
        .map_err(|_| format!("{what} {text:?}: {value:?} is not a number"))?;
    Ok((name.trim(), v))
}

/// The model of the request: read, parsed, its numbers changed as `--set` says.
fn model(request: &Request<'_>) -> Result<(Model, String), String> {
    let file = if request.model == Path::new("-") {
        "<stdin>".to_string()
    } else {
        request.model.display().to_string()
    };
    let text = if request.model == Path::new("-") {
        let mut text = String::new();
        std::io::Read::read_to_string(&mut std::io::stdin().lock(), &mut text)
            .map_err(|e| format!("{file}: cannot read standard input: {e}"))?;
        text
    } else {
        read_text_file(request.model, &file).map_err(|e| e.to_string())?
    };
    let sets = request
        .sets
        .iter()
        .map(|s| assignment("--set", s))
        .collect::<Result<Vec<_>, _>>()?;
    let (model, _) = edit::with_values(&text, &file, &sets, MAX_NODES, MAX_ELEMENTS)
        .map_err(|e| e.to_string())?;
    Ok((model, file))
}

/// The index of the joint with id `id` (as written), or why there is none.
fn joint(model: &Model, what: &str, id: &str) -> Result<usize, String> {
    model
        .ids
        .joints
        .iter()
        .position(|j| j.text() == id)
        .ok_or_else(|| {
            let known: Vec<String> = model.ids.joints.iter().map(|j| j.text()).collect();
            if known.is_empty() {
                format!("{what}: the model has no joints")
            } else {
                format!(
                    "{what}: no joint {id:?} (the model's joints: {})",
                    known.join(", ")
                )
            }
        })
}

pub fn run(request: &Request<'_>) -> Result<Outcome, String> {
    let (model, file) = model(request)?;
    let mut degrees = vec![0.0; model.joints.len()];
    for a in request.angles {
        let (id, deg) = assignment("--angle", a)?;
        degrees[joint(&model, &format!("--angle {a:?}"), id)?] = deg;
    }
    let mut posable =
        Posable::<MAX_NODES, MAX_ELEMENTS>::new(&model, &file).map_err(|e| e.to_string())?;
    match request.postures {
        Some(csv) => batch(&model, &file, &mut posable, &degrees, csv),
        None => one(&model, &file, &mut posable, &degrees),
    }
}

fn radians(degrees: &[f64]) -> Vec<f64> {
    degrees.iter().map(|d| d.to_radians()).collect()
}

/// One posture: its JSON on stdout, and a warning on stderr if it holds no equilibrium.
fn one(
    model: &Model,
    file: &str,
    posable: &mut Posable<MAX_NODES, MAX_ELEMENTS>,
    degrees: &[f64],
) -> Result<Outcome, String> {
    let solved = posable
        .solve(model, file, &radians(degrees), None)
        .map_err(|e| e.to_string())?;
    let report = solved.report(model);
    let out = serde_json::to_string(&report).map_err(|e| e.to_string())?;
    let outcome = if report.converged {
        Outcome::Converged
    } else {
        warn_not_converged(model, file, &solved, "");
        Outcome::NotConverged
    };
    print(&format!("{out}\n"))?;
    Ok(outcome)
}

/// Why a posture holds no equilibrium, on stderr.
fn warn_not_converged(
    model: &Model,
    file: &str,
    solved: &Solved<MAX_NODES, MAX_ELEMENTS>,
    at: &str,
) {
    if let Some(why) = solved.failure(model) {
        eprintln!("tendon: warning: {file}{at}: {why}; exit status {EXIT_NOT_CONVERGED}");
    }
}

/// Writes `text` to stdout; a closed pipe (`tendon solve m.toml | head`) is the reader's
/// choice, not an error.
fn print(text: &str) -> Result<(), String> {
    let mut stdout = std::io::stdout().lock();
    match stdout.write_all(text.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(format!("cannot write to stdout: {e}"))
        }
        _ => Ok(()),
    }
}

/// The postures of a CSV: a header naming joints (each once), then one row of degrees per
/// posture; the joints it does not name keep `degrees`.
fn postures(model: &Model, csv: &Path, degrees: &[f64]) -> Result<Vec<Vec<f64>>, String> {
    let name = csv.display().to_string();
    let text = read_text_file(csv, &name).map_err(|e| e.to_string())?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines
        .next()
        .ok_or(format!("{name}: empty (expected a header of joint ids)"))?;
    let mut columns = Vec::new();
    for id in header.split(',').map(str::trim) {
        let j = joint(model, &format!("{name}:1"), id)?;
        if columns.contains(&j) {
            return Err(format!("{name}:1: joint {id:?} named twice"));
        }
        columns.push(j);
    }
    let mut rows = Vec::new();
    for (i, line) in lines {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != columns.len() {
            return Err(format!(
                "{name}:{}: {} fields, the header has {}",
                i + 1,
                fields.len(),
                columns.len()
            ));
        }
        let mut row = degrees.to_vec();
        for (&j, f) in columns.iter().zip(&fields) {
            row[j] = f
                .parse()
                .map_err(|_| format!("{name}:{}: {f:?} is not a number of degrees", i + 1))?;
        }
        rows.push(row);
    }
    if rows.is_empty() {
        return Err(format!("{name}: no postures after the header"));
    }
    Ok(rows)
}

/// A batch: every posture of the CSV, each warm-started from the one before, as one CSV
/// row (angles in degrees, whether it converged, its iterations and residual, every
/// element's force and every joint's torque); a posture without equilibrium says so in its
/// row and on stderr, and the exit status is 2.
fn batch(
    model: &Model,
    file: &str,
    posable: &mut Posable<MAX_NODES, MAX_ELEMENTS>,
    degrees: &[f64],
    csv: &Path,
) -> Result<Outcome, String> {
    let rows = postures(model, csv, degrees)?;
    let ids = &model.ids;
    let mut out = String::new();
    let header: Vec<String> = ids
        .joints
        .iter()
        .map(|j| format!("{}_deg", j.text()))
        .chain(["converged", "iterations", "residual"].map(String::from))
        .chain(ids.elements.iter().map(|e| format!("force_{}", e.text())))
        .chain(ids.joints.iter().map(|j| format!("torque_{}", j.text())))
        .collect();
    out += &header.join(",");
    out.push('\n');
    let mut outcome = Outcome::Converged;
    let mut warm: Option<DofVector<f64, MAX_NODES>> = None;
    let mut solved = Solved::empty();
    for (k, row) in rows.iter().enumerate() {
        posable
            .solve_into(model, file, &radians(row), warm.as_ref(), &mut solved)
            .map_err(|e| e.to_string())?;
        let s = &solved.solution;
        if s.converged {
            warm = Some(s.positions);
        } else {
            warn_not_converged(model, file, &solved, &format!(" (posture {})", k + 1));
            outcome = Outcome::NotConverged;
        }
        let fields: Vec<String> = row
            .iter()
            .map(|d| d.to_string())
            .chain([
                s.converged.to_string(),
                s.iterations.to_string(),
                s.residual.to_string(),
            ])
            .chain(
                s.force
                    .iter()
                    .take(ids.elements.len())
                    .map(|&f| tidy(f).to_string()),
            )
            .chain(solved.torques.iter().map(|&t| tidy(t).to_string()))
            .collect();
        out += &fields.join(",");
        out.push('\n');
    }
    print(&out)?;
    Ok(outcome)
}
