//! Model files: TOML descriptions of tendon networks (models/README.md), parsed and validated at
//! the boundary into `tendon-core`'s fixed-size [`Network`]. Hosted only (the core stays
//! `no_std`); the CLI, the FMU and the hosted C ABI share this crate.
//!
//! ```toml
//! [[node]]
//! id = "muscle"        # string or integer, unique
//! x = 0.0              # position (model length unit, see models/README.md)
//! y = -5.0
//! fixed = false        # optional, default false; fixed nodes report reactions
//!
//! [[element]]
//! id = "tendon0"
//! from = "muscle"
//! to = "bifurcation"
//! kind = "tendon"      # "tendon" (tension only) | "strut" (tension and compression)
//! stiffness = 300.0    # force per unit extension, > 0
//! slack_length = 4.5   # optional, > 0; default: the initial distance
//!
//! [[load]]
//! node = "muscle"
//! fx = 0.0
//! fy = -100.0          # several loads on one node add up
//!
//! [[joint]]            # optional extension: a joint that places a fixed node
//! id = "toe1_mtp"
//! node = "toe1"        # must be fixed, with a tendon ending there; its position above is the 0° posture
//! moment_arm = 2.547   # model length units (excursion per radian)
//! action = "extensor"  # required: "extensor" (flexion moves the node away from the muscle,
//!                      # stretching its tendon: the chicken EDL) | "flexor" (flexion moves it
//!                      # back along its tendon: the human FDP)
//! direction = [0.0, 1.0]  # optional: where the node moves as the joint flexes (+angle); must
//!                      # agree with `action`; default: along the tendon ending there
//!
//! [units]              # optional extension
//! length = 0.02326     # metres per model length unit (for torques in N·m)
//!
//! [solver]             # optional extension
//! max_iterations = 100
//! relative_tolerance = 1e-9
//! ```
//!
//! Every rejection names the file, the line, the field and the value: unknown fields,
//! missing or duplicate ids, unknown node references, an element joining a node to
//! itself or of zero length, non-finite numbers, non-positive stiffness or slack
//! length, more nodes or elements than the compiled capacity.
#![deny(missing_docs)]
#![allow(clippy::neg_cmp_op_on_partial_ord)] // `!(x > limit)` also refuses NaN, on purpose

pub mod edit;
pub mod muscle_csv;
pub mod solve;

use std::collections::HashMap;
use std::fmt;

use serde::Deserialize;
use tendon_core::error::Shown;
use tendon_core::network::{ElementKind, Network};
pub use tendon_core::posture::Action;
use tendon_core::posture::Joint;
use tendon_core::spec::{ModelSpec, Quantity};
use tendon_core::Real;
use toml::Spanned;

/// A node or element id as written in the file.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Deserialize, serde::Serialize)]
#[serde(untagged)]
pub enum Id {
    /// An integer id (`id = 3`).
    Int(i64),
    /// A string id (`id = "toe1"`).
    Str(String),
}

impl Id {
    /// The id as written in the file, without quotes: `3` or `toe1`.
    pub fn text(&self) -> String {
        match self {
            Id::Int(i) => i.to_string(),
            Id::Str(s) => s.clone(),
        }
    }
}

impl fmt::Display for Id {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Id::Int(i) => write!(f, "{i}"),
            Id::Str(s) => write!(f, "{s:?}"),
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NodeTable {
    id: Spanned<Id>,
    x: Spanned<f64>,
    y: Spanned<f64>,
    #[serde(default)]
    fixed: bool,
}

#[derive(Deserialize, Clone, Copy, PartialEq, Eq, Debug)]
#[serde(rename_all = "lowercase")]
enum KindSpec {
    Tendon,
    Strut,
    Muscle,
}

#[derive(Deserialize, Clone, Copy, PartialEq, Eq, Debug)]
#[serde(rename_all = "lowercase")]
enum CurveSpec {
    Linear,
    Thelen2003,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ElementTable {
    id: Spanned<Id>,
    from: Spanned<Id>,
    to: Spanned<Id>,
    kind: Spanned<KindSpec>,
    stiffness: Option<Spanned<f64>>,
    slack_length: Option<Spanned<f64>>,
    curve: Option<Spanned<CurveSpec>>,
    max_isometric_force: Option<Spanned<f64>>,
    model: Option<Spanned<CurveSpec>>,
    optimal_fiber_length: Option<Spanned<f64>>,
    activation: Option<Spanned<f64>>,
    pennation_angle_at_optimal: Option<Spanned<f64>>,
    tendon_slack_length: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LoadTable {
    node: Spanned<Id>,
    fx: Option<Spanned<f64>>,
    fy: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SolverTable {
    max_iterations: Option<Spanned<i64>>,
    relative_tolerance: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JointTable {
    id: Spanned<Id>,
    node: Spanned<Id>,
    moment_arm: Spanned<f64>,
    action: Spanned<String>,
    direction: Option<Spanned<[f64; 2]>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct UnitsTable {
    length: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileTable {
    #[serde(default)]
    node: Vec<NodeTable>,
    #[serde(default)]
    element: Vec<ElementTable>,
    #[serde(default)]
    load: Vec<LoadTable>,
    #[serde(default)]
    joint: Vec<JointTable>,
    units: Option<UnitsTable>,
    solver: Option<SolverTable>,
}

/// The largest magnitude of any number in a model file: beyond it (a kilometre-long
/// network drawn in micrometres, a giganewton load) no tendon network lies, and every
/// length, force and product the solver forms stays far from overflow.
pub const MAX_MAGNITUDE: f64 = 1e12;

/// The smallest stiffness a model file accepts (force per model length unit).
pub const MIN_STIFFNESS: f64 = 1e-12;

/// Why a model file was rejected.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelError {
    /// The file as the caller named it.
    pub file: String,
    /// 1-based line, 0 when the error concerns the whole file.
    pub line: usize,
    /// What is wrong: the field, the value and the limit.
    pub message: String,
    /// Which kind of problem it is (for callers that answer each with its own code).
    pub problem: Problem,
}

/// The kinds of [`ModelError`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Problem {
    /// The file cannot be read, is no TOML, or is not a model file.
    File,
    /// The file is a model file, but the model it describes is invalid (a value out of
    /// range, a duplicate or unknown id, a missing field).
    Invalid,
    /// The model has more nodes or elements than the capacity it is read for.
    Capacity,
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            write!(f, "{}: {}", self.file, self.message)
        } else {
            write!(f, "{}:{}: {}", self.file, self.line, self.message)
        }
    }
}

impl std::error::Error for ModelError {}

pub use tendon_core::spec::{ElementSpec, JointSpec, Law, NodeSpec, SolverSpec, Units};

/// The ids of a model's nodes, elements and joints, as written in the file (index `i` is
/// the id of item `i`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Ids {
    /// Node ids.
    pub nodes: Vec<Id>,
    /// Element ids.
    pub elements: Vec<Id>,
    /// Joint ids.
    pub joints: Vec<Id>,
}

/// A validated model file: the core's [`ModelSpec`] data, owned, with the file's ids.
///
/// Every default is resolved here, at the boundary: a linear element without
/// `slack_length` has its drawn length, a joint without `direction` moves along its
/// tendon, a muscle's lengths (metres in the file) are in model units.
#[derive(Clone, Debug)]
pub struct Model {
    /// Nodes (model length units).
    pub nodes: Vec<NodeSpec>,
    /// Elements, node references resolved to indices.
    pub elements: Vec<ElementSpec>,
    /// Summed load `[fx, fy]` per node.
    pub loads: Vec<[f64; 2]>,
    /// Joints (extension), each placing a held node with its angle.
    pub joints: Vec<JointSpec>,
    /// The ids as written.
    pub ids: Ids,
    /// Metres per model length unit (`[units] length`), if given.
    pub length_unit_m: Option<f64>,
    /// `[solver]` as given.
    pub solver: SolverSpec,
}

/// A string from a model file as a message quotes it: at most 40 characters, control
/// characters escaped, so a message never carries much of what it was given.
pub fn quoted(text: &str) -> String {
    format!("\"{}\"", excerpt(text, 40))
}

/// At most `max` characters of `text` (then `…`), control characters escaped so a message
/// stays one line; quotes kept as written, so an excerpt reads as the line does.
fn excerpt(text: &str, max: usize) -> String {
    let mut out = String::new();
    for c in text.chars().take(max) {
        if c.is_control() {
            out.extend(c.escape_debug());
        } else {
            out.push(c);
        }
    }
    if text.chars().count() > max {
        out.push('…');
    }
    out
}

/// The largest file the product reads (model files, muscle tables): 1 MiB. The largest
/// network the compiled capacities allow is a few kilobytes of TOML; a bound keeps a
/// wrong path (`/dev/zero`, a 1 GB log) from taking the host process's memory.
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// Reads a text file the product takes as input (a model file, a muscle table), safely:
/// only a regular file (not a directory, device, pipe or socket) of at most
/// [`MAX_FILE_BYTES`], read with that bound even where the size the system reports is
/// wrong (`/proc` files report 0), and only UTF-8 text without control characters other
/// than tab and line ends. No error quotes any of the file's content. `file` names the
/// path in errors.
pub fn read_text_file(path: &std::path::Path, file: &str) -> Result<String, ModelError> {
    use std::io::Read;
    let refuse = |message: String| ModelError {
        file: file.to_string(),
        line: 0,
        message,
        problem: Problem::File,
    };
    let meta =
        std::fs::metadata(path).map_err(|e| refuse(format!("cannot read: {}", io_reason(&e))))?;
    if !meta.is_file() {
        let what = if meta.is_dir() {
            "a directory"
        } else {
            "a device, pipe or socket"
        };
        return Err(refuse(format!("is {what}, not a regular file")));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(refuse(format!(
            "is {} bytes; at most {MAX_FILE_BYTES} are read",
            meta.len()
        )));
    }
    let f =
        std::fs::File::open(path).map_err(|e| refuse(format!("cannot read: {}", io_reason(&e))))?;
    let mut bytes = Vec::new();
    f.take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| refuse(format!("cannot read: {}", io_reason(&e))))?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(refuse(format!(
            "is more than {MAX_FILE_BYTES} bytes; at most that many are read"
        )));
    }
    if let Some(at) = bytes
        .iter()
        .position(|&b| b < 0x20 && !matches!(b, b'\t' | b'\n' | b'\r') || b == 0x7f)
    {
        return Err(refuse(format!(
            "is not a text file (a control byte at offset {at})"
        )));
    }
    String::from_utf8(bytes).map_err(|e| {
        refuse(format!(
            "is not UTF-8 text (offset {})",
            e.utf8_error().valid_up_to()
        ))
    })
}

/// An I/O error's reason without the OS's wording of the path.
fn io_reason(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::NotFound => "no such file".to_string(),
        std::io::ErrorKind::PermissionDenied => "permission denied".to_string(),
        _ => e.to_string(),
    }
}

/// Text of a message derived from a parser's (toml, serde) wording: at most 160
/// characters ([`excerpt`]), since such wording can carry the file's own keys and values.
fn sanitised(message: &str) -> String {
    unknown_field(message).unwrap_or_else(|| excerpt(message, 160))
}

/// serde's "unknown field `k`, expected one of `a`, `b`, …" lists every field of the table,
/// which the 160-character cut would end mid-word. Instead: the key (clipped), and the
/// nearest field when the key is one or two edits from it (a typo), else the whole list
/// (the parser's own names, so safe to print in full).
fn unknown_field(message: &str) -> Option<String> {
    let rest = message.strip_prefix("unknown field `")?;
    let (key, rest) = rest.split_once('`')?;
    let fields: Vec<&str> = rest.split('`').skip(1).step_by(2).collect();
    let key_text = excerpt(key, 40);
    let nearest = fields
        .iter()
        .map(|f| (edit_distance(key, f), *f))
        .min()
        .filter(|(d, _)| *d <= 2);
    Some(match (nearest, fields.is_empty()) {
        (Some((_, f)), _) => format!("unknown field `{key_text}`; did you mean `{f}`?"),
        (None, true) => format!("unknown field `{key_text}`: this table takes no fields"),
        (None, false) => format!(
            "unknown field `{key_text}`; the fields here are {}",
            fields.join(", ")
        ),
    })
}

/// Levenshtein distance of two short strings (insertions, deletions, substitutions).
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = (above + 1)
                .min(row[j] + 1)
                .min(diagonal + usize::from(ca != *cb));
            diagonal = above;
        }
    }
    row[b.len()]
}

/// Whether `text` is recognisably a model file: it has a `[[node]]` table. Only then does a
/// syntax error quote (a short excerpt of) the offending line.
fn looks_like_a_model(text: &str) -> bool {
    text.lines().any(|l| l.trim_start().starts_with("[[node]]"))
}

struct Lines<'a> {
    text: &'a str,
    file: &'a str,
}

impl Lines<'_> {
    fn line(&self, offset: usize) -> usize {
        1 + self.text.as_bytes()[..offset.min(self.text.len())]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
    }
    fn err<T>(&self, span: std::ops::Range<usize>, message: String) -> Result<T, ModelError> {
        Err(ModelError {
            file: self.file.to_string(),
            line: self.line(span.start),
            message,
            problem: Problem::Invalid,
        })
    }
    /// A finite number of magnitude at most [`MAX_MAGNITUDE`].
    fn finite(&self, field: &str, v: &Spanned<f64>) -> Result<f64, ModelError> {
        let x = *v.get_ref();
        if !x.is_finite() {
            return self.err(v.span(), format!("{field} = {x} is not a finite number"));
        }
        if !(x.abs() <= MAX_MAGNITUDE) {
            return self.err(
                v.span(),
                format!(
                    "{field} = {} is beyond ±{} (no tendon network needs such a number, at any scale)",
                    Shown(x),
                    Shown(MAX_MAGNITUDE)
                ),
            );
        }
        Ok(x)
    }
    fn positive(&self, field: &str, v: &Spanned<f64>) -> Result<f64, ModelError> {
        let x = self.finite(field, v)?;
        if !(x > 0.0) {
            return self.err(v.span(), format!("{field} = {} must be > 0", Shown(x)));
        }
        Ok(x)
    }
    /// An id without control characters (a NUL would cut it short for C, which reads ids
    /// as NUL-terminated strings).
    fn id(&self, field: &str, v: &Spanned<Id>) -> Result<Id, ModelError> {
        let id = v.get_ref().clone();
        if let Id::Str(text) = &id {
            if text.chars().any(char::is_control) {
                return self.err(
                    v.span(),
                    format!("{field} = {id} holds a control character"),
                );
            }
        }
        Ok(id)
    }
    /// A stiffness: positive and at least [`MIN_STIFFNESS`] (a softer element stretches
    /// without bound under any load).
    fn stiffness(&self, field: &str, v: &Spanned<f64>) -> Result<f64, ModelError> {
        let x = self.positive(field, v)?;
        if x < MIN_STIFFNESS {
            return self.err(
                v.span(),
                format!("{field} = {} is below {}", Shown(x), Shown(MIN_STIFFNESS)),
            );
        }
        Ok(x)
    }
}

impl Model {
    /// Reads ([`read_text_file`]: a regular text file of bounded size) and parses a model
    /// file.
    pub fn from_file(
        path: &std::path::Path,
        max_nodes: usize,
        max_elements: usize,
    ) -> Result<Model, ModelError> {
        let file = path.display().to_string();
        let text = read_text_file(path, &file)?;
        Model::parse(&text, &file, max_nodes, max_elements)
    }

    /// Parses and validates a model file's text; `file` names it in errors.
    /// `max_nodes`/`max_elements`: the capacity of the network it will be built into.
    pub fn parse(
        text: &str,
        file: &str,
        max_nodes: usize,
        max_elements: usize,
    ) -> Result<Model, ModelError> {
        let lines = Lines { text, file };
        if text.trim().is_empty() {
            return Err(ModelError {
                file: file.to_string(),
                line: 0,
                message: "is empty (a model file has [[node]] and [[element]] tables; models/README.md describes the format)".into(),
                problem: Problem::File,
            });
        }
        let spec: FileTable = toml::from_str(text).map_err(|e| {
            let line = e.span().map_or(0, |s| lines.line(s.start));
            // toml's messages do not always name the key; a short excerpt of the line does,
            // in a file that is recognisably a model file (none of any other file is quoted).
            if !looks_like_a_model(text) {
                return ModelError { file: file.to_string(), line: 0, message: "is not a model file (no [[node]] table; models/README.md describes the format)".to_string(), problem: Problem::File };
            }
            let context = match text.lines().nth(line.wrapping_sub(1)) {
                Some(l) if line > 0 && !l.trim().is_empty() => format!(" (in {})", quoted(l.trim())),
                _ => String::new(),
            };
            ModelError { file: file.to_string(), line, message: format!("{}{context}", sanitised(e.message())), problem: Problem::File }
        })?;
        if spec.node.is_empty() || spec.element.is_empty() {
            return Err(ModelError {
                file: file.to_string(),
                line: 0,
                message: "a model needs at least one [[node]] and one [[element]]".into(),
                problem: Problem::Invalid,
            });
        }
        if spec.node.len() > max_nodes {
            let n = &spec.node[max_nodes];
            return lines
                .err(
                    n.id.span(),
                    format!(
                        "node: {} nodes exceed the compiled capacity of {max_nodes}",
                        spec.node.len()
                    ),
                )
                .map_err(|e| ModelError {
                    problem: Problem::Capacity,
                    ..e
                });
        }
        if spec.element.len() > max_elements {
            let e = &spec.element[max_elements];
            return lines
                .err(
                    e.id.span(),
                    format!(
                        "element: {} elements exceed the compiled capacity of {max_elements}",
                        spec.element.len()
                    ),
                )
                .map_err(|e| ModelError {
                    problem: Problem::Capacity,
                    ..e
                });
        }
        let mut index: HashMap<Id, usize> = HashMap::new();
        let mut nodes = Vec::new();
        let mut node_ids = Vec::new();
        for n in &spec.node {
            let id = lines.id("node.id", &n.id)?;
            if index.insert(id.clone(), nodes.len()).is_some() {
                return lines.err(n.id.span(), format!("node.id = {id} is a duplicate"));
            }
            node_ids.push(id);
            nodes.push(NodeSpec {
                x: lines.finite("node.x", &n.x)?,
                y: lines.finite("node.y", &n.y)?,
                fixed: n.fixed,
            });
        }
        let lookup = |field: &str, r: &Spanned<Id>| -> Result<usize, ModelError> {
            index.get(r.get_ref()).copied().ok_or_else(|| ModelError {
                file: file.to_string(),
                line: lines.line(r.span().start),
                message: format!("{field} = {} names no node", r.get_ref()),
                problem: Problem::Invalid,
            })
        };
        let mut seen: HashMap<Id, ()> = HashMap::new();
        let mut elements = Vec::new();
        let mut element_ids = Vec::new();
        for e in &spec.element {
            let id = lines.id("element.id", &e.id)?;
            if seen.insert(id.clone(), ()).is_some() {
                return lines.err(e.id.span(), format!("element.id = {id} is a duplicate"));
            }
            let from = lookup("element.from", &e.from)?;
            let to = lookup("element.to", &e.to)?;
            if from == to {
                return lines.err(
                    e.to.span(),
                    format!(
                        "element {id}: element.to = {} joins the node to itself",
                        e.to.get_ref()
                    ),
                );
            }
            let (a, b) = (&nodes[from], &nodes[to]);
            if a.x == b.x && a.y == b.y {
                return lines.err(
                    e.id.span(),
                    format!(
                        "element {id}: zero length (nodes {} and {} are both at ({}, {}))",
                        node_ids[from], node_ids[to], a.x, a.y
                    ),
                );
            }
            // The drawn length, as the core measures it (`Network::add_element`).
            let (dx, dy) = (b.x - a.x, b.y - a.y);
            let drawn = (dx * dx + dy * dy).sqrt();
            let kind = match *e.kind.get_ref() {
                KindSpec::Tendon => ElementKind::Tendon,
                KindSpec::Strut => ElementKind::Strut,
                KindSpec::Muscle => ElementKind::Muscle,
            };
            let curve = e.curve.as_ref().map_or(CurveSpec::Linear, |c| *c.get_ref());
            // Fields that a law does not use are errors, not silently ignored.
            let unused = |field: &str,
                          v: Option<std::ops::Range<usize>>,
                          law: &str|
             -> Result<(), ModelError> {
                match v {
                    Some(span) => {
                        lines.err(span, format!("element {id}: {field} is not used by {law}"))
                    }
                    None => Ok(()),
                }
            };
            let span_f = |v: &Option<Spanned<f64>>| v.as_ref().map(|x| x.span());
            let required =
                |field: &'static str, v: &Option<Spanned<f64>>| -> Result<f64, ModelError> {
                    match v {
                        Some(x) => lines.positive(field, x),
                        None => lines.err(
                            e.id.span(),
                            format!(
                                "element {id}: {field} is required for kind = {:?}",
                                e.kind.get_ref()
                            )
                            .to_lowercase(),
                        ),
                    }
                };
            let law = match (kind, curve) {
                (ElementKind::Muscle, _) => {
                    if !matches!(
                        e.model.as_ref().map(|m| *m.get_ref()),
                        Some(CurveSpec::Thelen2003)
                    ) {
                        return lines.err(
                            e.kind.span(),
                            format!("element {id}: kind = \"muscle\" needs model = \"thelen2003\""),
                        );
                    }
                    if !nodes[from].fixed {
                        return lines.err(e.from.span(), format!("element {id}: element.from = {} must be a fixed node (the muscle's origin)", e.from.get_ref()));
                    }
                    unused("stiffness", span_f(&e.stiffness), "a muscle")?;
                    unused(
                        "slack_length",
                        span_f(&e.slack_length),
                        "a muscle (use tendon_slack_length)",
                    )?;
                    unused("curve", e.curve.as_ref().map(|c| c.span()), "a muscle")?;
                    // A muscle's lengths are metres in the file (as OpenSim's), the
                    // network's are model units.
                    let units = Units {
                        length_m: spec
                            .units
                            .as_ref()
                            .and_then(|u| u.length.as_ref())
                            .map_or(1.0, |l| *l.get_ref()),
                    };
                    let length = |m: f64| units.from_si(Quantity::Length, m);
                    let activation = match &e.activation {
                        Some(a) => {
                            let v = lines.finite("element.activation", a)?;
                            if !(0.0..=1.0).contains(&v) {
                                return lines.err(
                                    a.span(),
                                    format!("element.activation = {v} is outside 0…1"),
                                );
                            }
                            v
                        }
                        None => {
                            return lines.err(
                                e.id.span(),
                                format!("element {id}: activation is required for a muscle"),
                            )
                        }
                    };
                    let pennation = match &e.pennation_angle_at_optimal {
                        Some(p) => {
                            let v = lines.finite("element.pennation_angle_at_optimal", p)?;
                            if !(0.0..1.47).contains(&v) {
                                return lines.err(p.span(), format!("element.pennation_angle_at_optimal = {v} rad is outside 0…1.47"));
                            }
                            v
                        }
                        None => 0.0,
                    };
                    Law::Thelen2003Muscle {
                        max_isometric_force: required(
                            "max_isometric_force",
                            &e.max_isometric_force,
                        )?,
                        optimal_fiber_length: length(required(
                            "optimal_fiber_length",
                            &e.optimal_fiber_length,
                        )?),
                        pennation_angle_at_optimal: pennation,
                        activation,
                        tendon_slack_length: match &e.tendon_slack_length {
                            Some(t) => {
                                Some(length(lines.positive("element.tendon_slack_length", t)?))
                            }
                            None => None,
                        },
                    }
                }
                (ElementKind::Tendon, CurveSpec::Thelen2003) => {
                    unused("stiffness", span_f(&e.stiffness), "curve = \"thelen2003\"")?;
                    for (f, v) in [
                        ("model", e.model.as_ref().map(|m| m.span())),
                        ("optimal_fiber_length", span_f(&e.optimal_fiber_length)),
                        ("activation", span_f(&e.activation)),
                        (
                            "pennation_angle_at_optimal",
                            span_f(&e.pennation_angle_at_optimal),
                        ),
                        ("tendon_slack_length", span_f(&e.tendon_slack_length)),
                    ] {
                        unused(f, v, "a tendon")?;
                    }
                    Law::Thelen2003Tendon {
                        max_isometric_force: required(
                            "max_isometric_force",
                            &e.max_isometric_force,
                        )?,
                        slack_length: required("slack_length", &e.slack_length)?,
                    }
                }
                (ElementKind::Strut, CurveSpec::Thelen2003) => {
                    return lines.err(
                        e.curve.as_ref().map_or(e.id.span(), |c| c.span()),
                        format!("element {id}: curve = \"thelen2003\" is for tendons, not struts"),
                    );
                }
                (_, CurveSpec::Linear) => {
                    for (f, v) in [
                        ("max_isometric_force", span_f(&e.max_isometric_force)),
                        ("model", e.model.as_ref().map(|m| m.span())),
                        ("optimal_fiber_length", span_f(&e.optimal_fiber_length)),
                        ("activation", span_f(&e.activation)),
                        (
                            "pennation_angle_at_optimal",
                            span_f(&e.pennation_angle_at_optimal),
                        ),
                        ("tendon_slack_length", span_f(&e.tendon_slack_length)),
                    ] {
                        unused(f, v, "a linear element")?;
                    }
                    let stiffness = match &e.stiffness {
                        Some(k) => lines.stiffness("element.stiffness", k)?,
                        None => return lines.err(e.id.span(), format!("element {id}: element.stiffness is required (or curve = \"thelen2003\")")),
                    };
                    let slack_length = match &e.slack_length {
                        Some(sl) => lines.positive("element.slack_length", sl)?,
                        None => drawn,
                    };
                    if kind == ElementKind::Strut {
                        Law::Strut {
                            stiffness,
                            slack_length,
                        }
                    } else {
                        Law::Tendon {
                            stiffness,
                            slack_length,
                        }
                    }
                }
            };
            element_ids.push(id);
            elements.push(ElementSpec { from, to, law });
        }
        // The solver keeps every triangle a strut forms with two elements to one node
        // oriented as drawn (tendon_core::network::Triangle); a collinear one has no
        // orientation, so the model is refused here, naming the elements.
        let ends = |k: usize| {
            elements
                .get(k)
                .map(|e: &ElementSpec| (e.from, e.to, e.law.kind() == ElementKind::Strut))
        };
        let position = |i: usize| nodes.get(i).map_or([0.0; 2], |n: &NodeSpec| [n.x, n.y]);
        if let Err(tendon_core::Error::CollinearTriangle {
            strut,
            first,
            second,
        }) = tendon_core::network::strut_triangles(elements.len(), ends, position, |_| Ok(()))
        {
            let id = |k: usize| element_ids[k].clone();
            return lines.err(
                spec.element[strut].id.span(),
                format!(
                    "element {}: the strut and elements {} and {}, which join its ends to one node, are collinear as drawn; the solver keeps the implant on the side of that node it is drawn on, so it must be drawn off the line",
                    id(strut),
                    id(first),
                    id(second)
                ),
            );
        }
        let mut loads = vec![[0.0; 2]; nodes.len()];
        for l in &spec.load {
            let n = lookup("load.node", &l.node)?;
            if let Some(fx) = &l.fx {
                loads[n][0] += lines.finite("load.fx", fx)?;
            }
            if let Some(fy) = &l.fy {
                loads[n][1] += lines.finite("load.fy", fy)?;
            }
        }
        let mut joints = Vec::new();
        let mut joint_ids: Vec<Id> = Vec::new();
        for j in &spec.joint {
            let id = lines.id("joint.id", &j.id)?;
            if joint_ids.contains(&id) {
                return lines.err(j.id.span(), format!("joint.id = {id} is a duplicate"));
            }
            let node = lookup("joint.node", &j.node)?;
            if !nodes[node].fixed {
                return lines.err(
                    j.node.span(),
                    format!(
                        "joint.node = {} is not a fixed node (a joint places a held node)",
                        j.node.get_ref()
                    ),
                );
            }
            let moment_arm = lines.positive("joint.moment_arm", &j.moment_arm)?;
            let action = match j.action.get_ref().as_str() {
                "extensor" => Action::Extensor,
                "flexor" => Action::Flexor,
                other => {
                    return lines.err(j.action.span(), format!("joint.action = {} must be \"extensor\" (flexion moves the node away from the muscle, stretching its tendon) or \"flexor\" (flexion moves it back along its tendon)", quoted(other)))
                }
            };
            // The tendons that end at the node, outwards (from their far ends to the node).
            let ends = |k: usize| {
                elements
                    .get(k)
                    .map(|e: &ElementSpec| (e.from, e.to, e.law.kind() == ElementKind::Strut))
            };
            let outward =
                tendon_core::posture::outward_along_tendons(node, elements.len(), ends, |i| {
                    nodes.get(i).map_or([0.0; 2], |n: &NodeSpec| [n.x, n.y])
                });
            let Some(outward) = outward else {
                return lines.err(j.node.span(), format!("joint.node = {} has no tendon or muscle ending there (a joint moves a tendon's insertion)", j.node.get_ref()));
            };
            let sign = if action == Action::Extensor {
                1.0
            } else {
                -1.0
            };
            let direction = match &j.direction {
                None => [sign * outward[0], sign * outward[1]],
                Some(dir) => {
                    let d = *dir.get_ref();
                    if !d.iter().all(|v| v.is_finite()) || d == [0.0, 0.0] {
                        return lines.err(
                            dir.span(),
                            format!("joint.direction = {d:?} must be a finite, non-zero vector"),
                        );
                    }
                    let along = (d[0] * outward[0] + d[1] * outward[1]) / d[0].hypot(d[1]);
                    if !(sign * along > 0.0) {
                        let (want, way) = if action == Action::Extensor {
                            ("> 0", "away from the muscle")
                        } else {
                            ("< 0", "back along its tendon, towards the muscle")
                        };
                        return lines.err(dir.span(), format!("joint.direction = {d:?} makes cosine {along:.3} with the tendon ending at the node; action = \"{}\" needs {want} (flexion moves the node {way})", action.name()));
                    }
                    d
                }
            };
            joint_ids.push(id);
            joints.push(JointSpec {
                node,
                moment_arm,
                direction,
                action,
            });
        }
        let length_unit_m = match spec.units.as_ref().and_then(|u| u.length.as_ref()) {
            Some(l) => Some(lines.positive("units.length", l)?),
            None => None,
        };
        let mut solver = SolverSpec::default();
        if let Some(s) = &spec.solver {
            if let Some(m) = &s.max_iterations {
                let v = *m.get_ref();
                let most = tendon_core::Settings::<f64>::MAX_ITERATIONS;
                if !(1..=most as i64).contains(&v) {
                    return lines.err(
                        m.span(),
                        format!("solver.max_iterations = {v} is outside 1…{most}"),
                    );
                }
                solver.max_iterations = v as usize;
            }
            if let Some(t) = &s.relative_tolerance {
                let v = lines.positive("solver.relative_tolerance", t)?;
                if !(v < 1.0) {
                    return lines.err(
                        t.span(),
                        format!("solver.relative_tolerance = {v} must be < 1"),
                    );
                }
                solver.relative_tolerance = Some(v);
            }
        }
        Ok(Model {
            nodes,
            elements,
            loads,
            joints,
            ids: Ids {
                nodes: node_ids,
                elements: element_ids,
                joints: joint_ids,
            },
            length_unit_m,
            solver,
        })
    }

    /// The model as the core's borrowed description.
    pub fn spec(&self) -> ModelSpec<'_> {
        ModelSpec {
            nodes: &self.nodes,
            elements: &self.elements,
            loads: &self.loads,
            joints: &self.joints,
            units: self.units(),
            solver: self.solver,
        }
    }

    /// Metres per model length unit (1 when the file gives none).
    pub fn units(&self) -> Units {
        Units {
            length_m: self.length_unit_m.unwrap_or(1.0),
        }
    }

    /// Index of the node with id `id`.
    pub fn node_index(&self, id: &Id) -> Option<usize> {
        self.ids.nodes.iter().position(|n| n == id)
    }

    /// Index of the element with id `id`.
    pub fn element_index(&self, id: &Id) -> Option<usize> {
        self.ids.elements.iter().position(|n| n == id)
    }

    /// Index of the joint with id `id`.
    pub fn joint_index(&self, id: &Id) -> Option<usize> {
        self.ids.joints.iter().position(|n| n == id)
    }

    /// Builds the fixed-size network in precision `T` and the joints bound to it
    /// ([`ModelSpec::build`]; capacity checked by [`Model::parse`]).
    pub fn build<T: Real, const N: usize, const E: usize>(
        &self,
    ) -> Result<(Network<T, N, E>, Vec<Joint<T>>), tendon_core::Error> {
        let mut net = Network::new();
        let mut joints = vec![None; self.joints.len()];
        self.spec().build(&mut net, &mut joints)?;
        Ok((net, joints.into_iter().flatten().collect()))
    }
}
