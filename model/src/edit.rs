//! A model's numbers changed by name — `element.<id>.stiffness = 250` — for `tendon solve
//! --set` and the Python binding's `Model.with_values`.
//!
//! Each change is made in the model file's text — its layout and comments kept, only the
//! number changed — and the text is parsed again, so an edited model passes exactly the
//! checks, and is refused with exactly the messages, of a model file; the message then
//! names the change instead of a line. What the file leaves to its
//! drawing follows a change as it would in the file: a tendon without `slack_length` is
//! stress-free as drawn, so moving one of its nodes changes its slack length.
//!
//! Names:
//! - `node.<id>.<field>`, `element.<id>.<field>`, `joint.<id>.<field>`: the `[[node]]`,
//!   `[[element]]` or `[[joint]]` table with that id (the id as written: `3` finds both
//!   `id = 3` and `id = "3"`; an id may hold dots, the field is after the last one);
//! - `load.<node id>.<field>`: the `[[load]]` on that node (`fx`, `fy`);
//! - `solver.<field>`, `units.<field>`: those tables, made if the file has none.

use toml_edit::{DocumentMut, Item, Table, Value};

use crate::{quoted, Model, ModelError, Problem};

/// The model `text` (named `file` in errors) with every change made, in order, and its
/// text; `max_nodes`/`max_elements` as for [`Model::parse`]. The first change that names
/// nothing or makes the model invalid is refused, naming the change. The text keeps its
/// layout and comments: only the changed numbers differ.
pub fn with_values(
    text: &str,
    file: &str,
    changes: &[(&str, f64)],
    max_nodes: usize,
    max_elements: usize,
) -> Result<(Model, String), ModelError> {
    // All changes made at once and the model parsed once (a fit evaluates thousands of
    // changed models); when that is refused, the changes are made again one at a time,
    // so the refusal names the change that caused it.
    if !changes.is_empty() {
        let once = || -> Option<(Model, String)> {
            let mut doc = document(text).ok()?;
            for &(name, value) in changes {
                set(&mut doc, name, value).ok()?;
            }
            let edited = doc.to_string();
            let model = Model::parse(&edited, file, max_nodes, max_elements).ok()?;
            Some((model, edited))
        };
        if let Some(done) = once() {
            return Ok(done);
        }
    }
    one_at_a_time(text, file, changes, max_nodes, max_elements)
}

/// [`with_values`], each change made and checked in turn.
fn one_at_a_time(
    text: &str,
    file: &str,
    changes: &[(&str, f64)],
    max_nodes: usize,
    max_elements: usize,
) -> Result<(Model, String), ModelError> {
    let mut text = text.to_string();
    let mut model = Model::parse(&text, file, max_nodes, max_elements)?;
    for &(name, value) in changes {
        let refuse = |message: String, problem: Problem| ModelError {
            file: file.to_string(),
            line: 0,
            message: format!("{} = {}: {message}", quoted(name), shown(value)),
            problem,
        };
        let mut doc = document(&text).map_err(|m| refuse(m, Problem::File))?;
        set(&mut doc, name, value).map_err(|m| refuse(m, Problem::Invalid))?;
        let edited = doc.to_string();
        model = Model::parse(&edited, file, max_nodes, max_elements)
            .map_err(|e| refuse(e.message, e.problem))?;
        text = edited;
    }
    Ok((model, text))
}

/// A number as a message shows it (`250`, `0.1`, `nan`).
fn shown(value: f64) -> String {
    tendon_core::error::Shown(value).to_string()
}

/// The model file's text as an editable document (its layout and comments kept).
fn document(text: &str) -> Result<DocumentMut, String> {
    text.parse::<DocumentMut>()
        .map_err(|e| e.message().to_string())
}

/// Sets the value `name` names, keeping the comment written after it.
fn set(doc: &mut DocumentMut, name: &str, value: f64) -> Result<(), String> {
    // A whole number is written as a TOML integer, which a count (`max_iterations`) needs
    // and a length or force reads the same; every other number as a float.
    let new = if value.fract() == 0.0 && value.abs() < 9.007_199_254_740_992e15 {
        Value::from(value as i64)
    } else {
        Value::from(value)
    };
    let (t, field) = locate(doc, name)?;
    match t.get_mut(field).and_then(|i| i.as_value_mut()) {
        Some(old) => {
            let decor = old.decor().clone();
            *old = new;
            *old.decor_mut() = decor;
        }
        None => {
            t.insert(field, Item::Value(new));
        }
    }
    Ok(())
}

/// The number `name` names in the model file `text` (named `file` in errors), or `None`
/// when the file leaves that field to its default. A name that names no table, or a field
/// holding no number, is refused as [`with_values`] refuses it.
pub fn value_of(text: &str, file: &str, name: &str) -> Result<Option<f64>, ModelError> {
    let refuse = |message: String, problem: Problem| ModelError {
        file: file.to_string(),
        line: 0,
        message: format!("{}: {message}", quoted(name)),
        problem,
    };
    let mut doc = document(text).map_err(|m| refuse(m, Problem::File))?;
    let (t, field) = locate(&mut doc, name).map_err(|m| refuse(m, Problem::Invalid))?;
    match t.get(field) {
        None => Ok(None),
        Some(item) => match item.as_value() {
            Some(Value::Float(x)) => Ok(Some(*x.value())),
            Some(Value::Integer(i)) => Ok(Some(*i.value() as f64)),
            Some(other) => Err(refuse(
                format!("holds {}, not a number", other.type_name()),
                Problem::Invalid,
            )),
            None => Err(refuse(
                format!("holds {}, not a number", item.type_name()),
                Problem::Invalid,
            )),
        },
    }
}

/// The model file `text` (named `file` in errors) without the fields `names` names, so
/// that each takes its default: a slack length its drawn length (stress-free as drawn,
/// wherever its nodes are moved). A name that names nothing is refused, naming it.
pub fn without(text: &str, file: &str, names: &[&str]) -> Result<String, ModelError> {
    let mut doc = document(text).map_err(|message| ModelError {
        file: file.to_string(),
        line: 0,
        message,
        problem: Problem::File,
    })?;
    for &name in names {
        let (t, field) = locate(&mut doc, name).map_err(|m| ModelError {
            file: file.to_string(),
            line: 0,
            message: format!("{}: {m}", quoted(name)),
            problem: Problem::Invalid,
        })?;
        t.remove(field);
    }
    Ok(doc.to_string())
}

/// The table that holds the field `name` names (made, for `solver.` and `units.`, if the
/// file has none), and the field.
fn locate<'t, 'n>(
    doc: &'t mut DocumentMut,
    name: &'n str,
) -> Result<(&'t mut Table, &'n str), String> {
    let (group, rest) = name.split_once('.').ok_or_else(expected)?;
    match group {
        "solver" | "units" => {
            if rest.is_empty() || rest.contains('.') {
                return Err(expected());
            }
            let t = doc
                .entry(group)
                .or_insert(toml_edit::table())
                .as_table_mut()
                .ok_or(format!("[{group}] is not a table"))?;
            Ok((t, rest))
        }
        "node" | "element" | "joint" | "load" => {
            let (id, field) = rest.rsplit_once('.').ok_or_else(expected)?;
            if id.is_empty() || field.is_empty() {
                return Err(expected());
            }
            // A table is found by its `id`; a load by the node it is on.
            let key = if group == "load" { "node" } else { "id" };
            let list = doc
                .get_mut(group)
                .and_then(|l| l.as_array_of_tables_mut())
                .ok_or(format!("the model has no [[{group}]]"))?;
            let mut found = list.iter_mut().filter(|t| {
                t.get(key)
                    .and_then(|k| k.as_value())
                    .is_some_and(|k| same_id(k, id))
            });
            let Some(t) = found.next() else {
                return Err(format!("no {group} with {key} {}", quoted(id)));
            };
            if found.next().is_some() {
                return Err(format!(
                    "more than one [[{group}]] with {key} {}: name one change per table",
                    quoted(id)
                ));
            }
            Ok((t, field))
        }
        _ => Err(expected()),
    }
}

fn expected() -> String {
    "expected node.<id>.<field>, element.<id>.<field>, joint.<id>.<field>, load.<node id>.<field>, solver.<field> or units.<field>".to_string()
}

/// Whether a file's id (a string or an integer) is `id` as written in a name.
fn same_id(value: &Value, id: &str) -> bool {
    match value {
        Value::String(s) => s.value() == id,
        Value::Integer(i) => i.value().to_string() == id,
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::with_values;
    use crate::{Id, Problem};

    const PDM: &str = include_str!("../../models/thesis/pdm.toml");

    fn edit(changes: &[(&str, f64)]) -> Result<crate::Model, crate::ModelError> {
        with_values(PDM, "pdm.toml", changes, 32, 64).map(|(m, _)| m)
    }

    #[test]
    fn each_kind_of_name_changes_its_number_and_nothing_else() -> Result<(), crate::ModelError> {
        let plain = edit(&[])?;
        let m = edit(&[
            ("element.implant.stiffness", 4000.0),
            ("element.tendon1b.slack_length", 3.6),
            ("node.node_a.x", -0.6),
            ("load.node0.fy", -120.0),
            ("solver.relative_tolerance", 1e-9),
            ("solver.max_iterations", 40.0),
            ("units.length", 0.02),
        ])?;
        let index = |ids: &[Id], id: &str| ids.iter().position(|i| i.text() == id);
        let (implant, t1b, a) = (
            index(&m.ids.elements, "implant"),
            index(&m.ids.elements, "tendon1b"),
            index(&m.ids.nodes, "node_a"),
        );
        let (Some(implant), Some(t1b), Some(a)) = (implant, t1b, a) else {
            panic!("ids: {:?}", m.ids);
        };
        use crate::Law::{Strut, Tendon};
        assert!(matches!(m.elements[implant].law, Strut { stiffness, .. } if stiffness == 4000.0));
        assert!(matches!(m.elements[t1b].law, Tendon { slack_length, .. } if slack_length == 3.6));
        assert_eq!(m.nodes[a].x, -0.6);
        assert_eq!(m.loads[0], [0.0, -120.0]);
        assert_eq!(m.solver.relative_tolerance, Some(1e-9));
        assert_eq!(m.solver.max_iterations, 40);
        assert_eq!(m.length_unit_m, Some(0.02));
        // Everything else as the file has it, but for the slack lengths the file leaves
        // to the drawing: those of the tendons at the moved node follow it.
        for (i, (e, p)) in m.elements.iter().zip(&plain.elements).enumerate() {
            if i != implant && i != t1b && e.from != a && e.to != a {
                assert_eq!(e, p, "element {i}");
            }
        }
        let t1a = index(&m.ids.elements, "tendon1a").unwrap_or(99);
        let drawn = (0.6f64 * 0.6 + 0.5 * 0.5).sqrt();
        assert!(
            matches!(m.elements[t1a].law, Tendon { slack_length, .. } if (slack_length - drawn).abs() < 1e-15)
        );
        assert_eq!(m.nodes.len(), plain.nodes.len());
        Ok(())
    }

    #[test]
    fn a_change_the_model_file_would_refuse_is_refused_with_its_message() {
        for (change, problem, says) in [
            (
                ("element.implant.stiffness", -1.0),
                Problem::Invalid,
                "stiffness",
            ),
            (
                ("element.implant.stiffness", f64::NAN),
                Problem::Invalid,
                "NaN is not a finite",
            ),
            (
                ("element.implant.stifness", 1.0),
                Problem::File,
                "stiffness",
            ),
            (
                ("element.nope.stiffness", 1.0),
                Problem::Invalid,
                "no element with id \"nope\"",
            ),
            (
                ("tendon.implant.stiffness", 1.0),
                Problem::Invalid,
                "expected node.<id>",
            ),
            (
                ("element.implant", 1.0),
                Problem::Invalid,
                "expected node.<id>",
            ),
            (
                ("load.toe1.fy", 1.0),
                Problem::Invalid,
                "no load with node \"toe1\"",
            ),
            (("node.toe1.x", 1e300), Problem::Invalid, "1e300"),
            (("solver.max_iterations", 2.5), Problem::File, "2.5"),
        ] {
            match edit(&[change]) {
                Err(e) => {
                    assert_eq!(e.problem, problem, "{change:?}: {e}");
                    assert!(
                        e.message.starts_with(&format!("\"{}\" = ", change.0)),
                        "{e}"
                    );
                    assert!(e.message.contains(says), "{change:?}: {e}");
                    assert_eq!(e.line, 0, "{e}");
                }
                Ok(_) => panic!("{change:?} accepted"),
            }
        }
    }
}

#[cfg(test)]
mod value_tests {
    use super::*;

    const TEXT: &str = "[[node]]\nid = \"a\"\nx = 0.0\ny = 0.0\nfixed = true\n\
                        [[node]]\nid = 3\nx = 2\ny = 0.5\n\
                        [[element]]\nid = \"t\"\nfrom = \"a\"\nto = 3\nkind = \"tendon\"\nstiffness = 10.5\n";

    #[test]
    fn a_value_is_read_as_written_and_an_absent_one_is_none() {
        assert_eq!(
            value_of(TEXT, "m", "element.t.stiffness").unwrap(),
            Some(10.5)
        );
        assert_eq!(value_of(TEXT, "m", "node.3.x").unwrap(), Some(2.0));
        assert_eq!(value_of(TEXT, "m", "element.t.slack_length").unwrap(), None);
        assert_eq!(value_of(TEXT, "m", "solver.max_iterations").unwrap(), None);
    }

    #[test]
    fn a_change_keeps_the_files_layout_and_comments() {
        let text = format!("# a model\n{TEXT}");
        let text = text.replace("stiffness = 10.5\n", "stiffness = 10.5  # N per unit\n");
        let (_, edited) = with_values(
            &text,
            "m",
            &[
                ("element.t.stiffness", 20.25),
                ("solver.max_iterations", 50.0),
            ],
            4,
            4,
        )
        .unwrap();
        assert!(
            edited.starts_with("# a model\n[[node]]\nid = \"a\"\n"),
            "{edited}"
        );
        assert!(
            edited.contains("stiffness = 20.25  # N per unit\n"),
            "{edited}"
        );
        assert!(
            edited.contains("[solver]\nmax_iterations = 50\n"),
            "{edited}"
        );
        assert_eq!(
            edited
                .replace("20.25", "10.5")
                .replace("\n[solver]\nmax_iterations = 50\n", ""),
            text
        );
    }

    #[test]
    fn a_field_left_out_takes_its_default() {
        let text = without(TEXT, "m", &["element.t.stiffness"]).unwrap();
        assert_eq!(value_of(&text, "m", "element.t.stiffness").unwrap(), None);
        assert_eq!(value_of(&text, "m", "node.3.x").unwrap(), Some(2.0));
        let e = without(TEXT, "m", &["element.u.stiffness"]).unwrap_err();
        assert_eq!(
            e.message,
            "\"element.u.stiffness\": no element with id \"u\""
        );
    }

    #[test]
    fn a_name_of_nothing_or_of_no_number_is_refused() {
        let e = value_of(TEXT, "m", "element.nope.stiffness").unwrap_err();
        assert_eq!(
            e.message,
            "\"element.nope.stiffness\": no element with id \"nope\""
        );
        let e = value_of(TEXT, "m", "element.t.kind").unwrap_err();
        assert_eq!(e.message, "\"element.t.kind\": holds string, not a number");
        assert!(value_of(TEXT, "m", "stiffness").is_err());
    }
}
