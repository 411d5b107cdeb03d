//! Reading a design spec (SPEC.toml): every key checked, every name resolved against the
//! model, every refusal naming the spec file, the key and the value.

use tendon_model::edit;
use tendon_model::Model;

use super::{DesignValue, Objective, Scenario, Spec};
use crate::{FitError, Param};

fn field<'t>(
    t: &'t toml::Table,
    key: &str,
    file: &str,
    what: &str,
) -> Result<&'t toml::Value, FitError> {
    t.get(key)
        .ok_or_else(|| FitError(format!("{file}: {what} needs `{key}`")))
}

/// A table holds only the `keys` it may.
fn only(t: &toml::Table, keys: &[&str], file: &str, what: &str) -> Result<(), FitError> {
    match t.keys().find(|k| !keys.contains(&k.as_str())) {
        Some(k) => Err(FitError(format!(
            "{file}: {what}: unknown key `{k}` (expected {})",
            keys.join(", ")
        ))),
        None => Ok(()),
    }
}

fn float(v: &toml::Value, file: &str, what: &str) -> Result<f64, FitError> {
    let x = match v {
        toml::Value::Float(x) => *x,
        toml::Value::Integer(i) => *i as f64,
        other => {
            return Err(FitError(format!(
                "{file}: {what} = {other} is not a number"
            )))
        }
    };
    if !x.is_finite() {
        return Err(FitError(format!(
            "{file}: {what} = {x} is not a finite number"
        )));
    }
    Ok(x)
}

fn strings(v: &toml::Value, file: &str, what: &str) -> Result<Vec<String>, FitError> {
    v.as_array()
        .ok_or_else(|| FitError(format!("{file}: {what} must be a list of strings")))?
        .iter()
        .map(|s| {
            s.as_str().map(String::from).ok_or_else(|| {
                FitError(format!("{file}: {what} must be a list of strings, not {s}"))
            })
        })
        .collect()
}

impl Spec {
    /// Reads a SPEC.toml (`text`, named `file`); `read_model(path)` gives the text of the
    /// model file it names (relative paths are the caller's to resolve).
    pub fn parse<const N: usize, const E: usize>(
        text: &str,
        file: &str,
        read_model: impl Fn(&str) -> Result<(String, String), String>,
    ) -> Result<Spec, FitError> {
        let t: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            FitError(format!("{file}: {}", e.to_string().trim_end()))
        })?;
        for key in t.keys() {
            if ![
                "model",
                "forces",
                "objective",
                "drawn",
                "constraints",
                "value",
                "scenario",
            ]
            .contains(&key.as_str())
            {
                return Err(FitError(format!(
                    "{file}: unknown key `{key}` (expected model, forces, objective, drawn, constraints, [[value]], [[scenario]])"
                )));
            }
        }
        let model_path = field(&t, "model", file, "the spec")?
            .as_str()
            .ok_or_else(|| FitError(format!("{file}: model must be a path (a string)")))?;
        let (raw, model_file) = read_model(model_path)
            .map_err(|e| FitError(format!("{file}: model = {model_path:?}: {e}")))?;
        let drawn = match t.get("drawn") {
            Some(v) => strings(v, file, "drawn")?,
            None => Vec::new(),
        };
        let names: Vec<&str> = drawn.iter().map(String::as_str).collect();
        let model_text = edit::without(&raw, &model_file, &names)
            .map_err(|e| FitError(format!("{file}: drawn: {e}")))?;
        let model = Model::parse(&model_text, &model_file, N, E).map_err(|e| {
            if drawn.is_empty() {
                FitError(format!("{file}: model = {model_path:?}: {e}"))
            } else {
                FitError(format!(
                    "{file}: drawn: the model without those fields is refused: {e}"
                ))
            }
        })?;

        let forces = strings(field(&t, "forces", file, "the spec")?, file, "forces")?
            .into_iter()
            .map(
                |id| match model.ids.elements.iter().position(|e| e.text() == id) {
                    Some(i) => Ok((i, id)),
                    None => Err(FitError(format!(
                        "{file}: forces: no element {id:?} (the model's: {})",
                        crate::element_list(&model)
                    ))),
                },
            )
            .collect::<Result<Vec<_>, _>>()?;
        for (k, (_, id)) in forces.iter().enumerate() {
            if forces[..k].iter().any(|(_, other)| other == id) {
                return Err(FitError(format!("{file}: forces names {id:?} twice")));
            }
        }
        if forces.len() < 2 {
            return Err(FitError(format!(
                "{file}: forces names {} elements; evenness needs at least 2",
                forces.len()
            )));
        }
        let objective = match t.get("objective").map(|v| v.as_str()) {
            None | Some(Some("worst_ratio")) => Objective::WorstRatio,
            Some(Some("share_spread")) => Objective::ShareSpread,
            Some(other) => {
                return Err(FitError(format!(
                    "{file}: objective = {}: expected \"worst_ratio\" or \"share_spread\"",
                    other.map_or("a non-string".to_string(), |s| format!("{s:?}"))
                )))
            }
        };
        let (no_slack, margin) = match t.get("constraints") {
            None => (false, None),
            Some(c) => {
                let c = c
                    .as_table()
                    .ok_or_else(|| FitError(format!("{file}: constraints must be a table")))?;
                only(c, &["no_slack", "margin"], file, "constraints")?;
                let no_slack = c.get("no_slack").map_or(Ok(false), |v| {
                    v.as_bool().ok_or_else(|| {
                        FitError(format!(
                            "{file}: constraints.no_slack must be true or false"
                        ))
                    })
                })?;
                let margin = c
                    .get("margin")
                    .map(|v| float(v, file, "constraints.margin"))
                    .transpose()?;
                if let Some(m) = margin {
                    if !(m > 0.0 && m < 0.5) {
                        return Err(FitError(format!(
                            "{file}: constraints.margin = {} must be in (0, 0.5): a fraction of each value's range",
                            tendon_core::error::Shown(m)
                        )));
                    }
                }
                (no_slack, margin)
            }
        };
        let tables = |key: &str| -> Result<Vec<&toml::Table>, FitError> {
            t.get(key)
                .ok_or_else(|| FitError(format!("{file}: no [[{key}]]")))?
                .as_array()
                .ok_or_else(|| {
                    FitError(format!(
                        "{file}: {key} must be an array of tables ([[{key}]])"
                    ))
                })?
                .iter()
                .map(|v| {
                    v.as_table()
                        .ok_or_else(|| FitError(format!("{file}: each [[{key}]] must be a table")))
                })
                .collect()
        };
        let mut values = Vec::new();
        for (k, v) in tables("value")?.into_iter().enumerate() {
            let what = format!("[[value]] {}", k + 1);
            only(v, &["id", "lo", "hi", "set"], file, &what)?;
            let id = field(v, "id", file, &what)?
                .as_str()
                .ok_or_else(|| FitError(format!("{file}: {what}: id must be a string")))?
                .to_string();
            let what = format!("value {id:?}");
            let range = Param {
                name: id.clone(),
                lo: float(field(v, "lo", file, &what)?, file, &format!("{what}.lo"))?,
                hi: float(field(v, "hi", file, &what)?, file, &format!("{what}.hi"))?,
                start: None,
            };
            range
                .check()
                .map_err(|e| FitError(format!("{file}: {e}")))?;
            let entries = field(v, "set", file, &what)?.as_array().ok_or_else(|| {
                FitError(format!("{file}: {what}.set must be a list of names or {{ name, scale, offset }} tables"))
            })?;
            let mut set = Vec::new();
            for e in entries {
                set.push(match e {
                    toml::Value::String(n) => match n.strip_prefix('-') {
                        Some(m) => (m.to_string(), -1.0, 0.0),
                        None => (n.clone(), 1.0, 0.0),
                    },
                    toml::Value::Table(t) => {
                        for key in t.keys() {
                            if !["name", "scale", "offset"].contains(&key.as_str()) {
                                return Err(FitError(format!("{file}: {what}.set: unknown key `{key}` (expected name, scale, offset)")));
                            }
                        }
                        let name = field(t, "name", file, &format!("{what}.set"))?
                            .as_str()
                            .ok_or_else(|| FitError(format!("{file}: {what}.set: name must be a string")))?;
                        let scale = t.get("scale").map_or(Ok(1.0), |x| float(x, file, &format!("{what}.set.scale")))?;
                        let offset = t.get("offset").map_or(Ok(0.0), |x| float(x, file, &format!("{what}.set.offset")))?;
                        if scale == 0.0 {
                            return Err(FitError(format!("{file}: {what}.set: scale = 0 sets {name} to a constant")));
                        }
                        (name.to_string(), scale, offset)
                    }
                    other => return Err(FitError(format!("{file}: {what}.set: {other} is neither a name nor a table"))),
                });
            }
            if set.is_empty() {
                return Err(FitError(format!("{file}: {what}.set names no model value")));
            }
            for (k, (name, scale, offset)) in set.iter().enumerate() {
                edit::value_of(&model_text, &model_file, name)
                    .map_err(|e| FitError(format!("{file}: {what}: {e}")))?;
                let twice = set[..k].iter().any(|(n, ..)| n == name)
                    || values
                        .iter()
                        .any(|d: &DesignValue| d.set.iter().any(|(n, ..)| n == name));
                if twice {
                    return Err(FitError(format!("{file}: {what}: {name} is set twice (by one value or two): one value per model number")));
                }
                // Either end of the range must give a number the model file may hold in
                // that field (a length > 0); a geometry the other values, at their own
                // values, make invalid there (a strut turned collinear) is the design's
                // to avoid, not the spec's error.
                let field = name.rsplit('.').next().unwrap_or(name);
                for (end, v) in [("lo", range.lo), ("hi", range.hi)] {
                    let x = scale * v + offset;
                    if let Err(e) =
                        edit::with_values(&model_text, &model_file, &[(name.as_str(), x)], N, E)
                    {
                        let about_field = e.message.contains(&format!(".{field} ="))
                            || e.message.contains(&format!(" {field} "));
                        if about_field {
                            return Err(FitError(format!(
                                "{file}: {what}: at {end} = {}, {name} = {} is refused: {}",
                                tendon_core::error::Shown(v),
                                tendon_core::error::Shown(x),
                                e.message
                            )));
                        }
                    }
                }
            }
            if values.iter().any(|d: &DesignValue| d.id == id) {
                return Err(FitError(format!("{file}: two values with id {id:?}")));
            }
            values.push(DesignValue { id, range, set });
        }
        let mut scenarios = Vec::new();
        for (k, s) in tables("scenario")?.into_iter().enumerate() {
            let name = s
                .get("name")
                .and_then(|n| n.as_str())
                .map_or(format!("scenario {}", k + 1), String::from);
            let what = format!("scenario {name:?}");
            only(s, &["name", "angles"], file, &what)?;
            let given = field(s, "angles", file, &what)?.as_table().ok_or_else(|| {
                FitError(format!(
                    "{file}: {what}: angles must be a table of joint = degrees"
                ))
            })?;
            let mut angles = vec![0.0; model.joints.len()];
            let mut list = Vec::new();
            for (joint, v) in given {
                let j = model
                    .ids
                    .joints
                    .iter()
                    .position(|i| i.text() == *joint)
                    .ok_or_else(|| {
                        FitError(format!(
                            "{file}: {what}: no joint {joint:?} (the model's: {})",
                            crate::joint_list(&model)
                        ))
                    })?;
                let deg = float(v, file, &format!("{what}.angles.{joint}"))?;
                if deg.abs() > 180.0 {
                    return Err(FitError(format!(
                        "{file}: {what}.angles.{joint} = {deg} is outside [-180, 180] degrees"
                    )));
                }
                angles[j] = deg.to_radians();
                list.push((joint.clone(), deg));
            }
            scenarios.push(Scenario {
                name,
                angles,
                given: list,
            });
        }
        Ok(Spec {
            model_text,
            model_file,
            forces,
            values,
            scenarios,
            objective,
            no_slack,
            margin,
        })
    }
}
