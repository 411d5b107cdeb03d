//! Measured postures (`tendon fit --data DATA.csv`): a header, then one row per posture.
//!
//! Columns, in any order: `angle:<joint id>` (degrees, flexion positive; a joint without a
//! column stays at 0°), `torque:<joint id>` (the joint's torque in the units `tendon solve`
//! reports: N·m with `[units] length`), `force:<element id>` (N, tension positive), and
//! `weight` (> 0, default 1). An empty measurement cell is a value not measured. Rows are
//! solved in file order, each warm-started from the one before, so a sweep of postures in
//! order is the natural layout.

use tendon_model::{Id, Model};

use crate::{element_list, joint_list, FitError};

/// What a measurement measures: a joint's torque or an element's axial force.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Measured {
    Torque(usize),
    Force(usize),
}

/// One measured number.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    /// The posture (row) it was measured at.
    pub posture: usize,
    pub what: Measured,
    /// Its column's name.
    pub column: String,
    pub value: f64,
    pub weight: f64,
}

/// One row's posture.
#[derive(Debug, Clone, PartialEq)]
pub struct Posture {
    /// Every joint's angle, radians, in the model's joint order.
    pub angles: Vec<f64>,
    /// The file's line.
    pub line: usize,
}

impl Posture {
    /// `toe1_mtp = 30°, toe2_mtp = 0°`.
    pub fn describe(&self, model: &Model) -> String {
        model
            .ids
            .joints
            .iter()
            .zip(&self.angles)
            .map(|(id, a)| {
                format!(
                    "{} = {}°",
                    id.text(),
                    tendon_core::error::Shown(a.to_degrees())
                )
            })
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// The measured postures of a data file, checked against a model.
#[derive(Debug, Clone, PartialEq)]
pub struct Data {
    postures: Vec<Posture>,
    measurements: Vec<Measurement>,
    /// The measurement columns, in file order.
    columns: Vec<String>,
}

enum Column {
    Angle(usize),
    Measure(Measured),
    Weight,
}

fn find(ids: &[Id], id: &str) -> Option<usize> {
    ids.iter().position(|i| i.text() == id)
}

impl Data {
    /// Reads `text` (named `file` in errors) against `model`'s joints and elements.
    pub fn parse(text: &str, file: &str, model: &Model) -> Result<Data, FitError> {
        // A spreadsheet's "CSV UTF-8" starts with a byte-order mark: not part of a name.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let (_, header) = lines.next().ok_or_else(|| {
            FitError(format!(
                "{file}: empty; expected a header line, then one row per posture"
            ))
        })?;
        let names: Vec<String> = header.split(',').map(|c| c.trim().to_string()).collect();
        let mut columns = Vec::with_capacity(names.len());
        for (k, name) in names.iter().enumerate() {
            if names[..k].contains(name) {
                return Err(FitError(format!("{file}:1: column {name:?} appears twice")));
            }
            let column = match name.split_once(':') {
                Some(("angle", id)) => Column::Angle(find(&model.ids.joints, id).ok_or_else(|| {
                    FitError(format!("{file}:1: column {name:?}: no joint {id:?} (the model's: {})", joint_list(model)))
                })?),
                Some(("torque", id)) => Column::Measure(Measured::Torque(find(&model.ids.joints, id).ok_or_else(|| {
                    FitError(format!("{file}:1: column {name:?}: no joint {id:?} (the model's: {})", joint_list(model)))
                })?)),
                Some(("force", id)) => Column::Measure(Measured::Force(find(&model.ids.elements, id).ok_or_else(|| {
                    FitError(format!(
                        "{file}:1: column {name:?}: no element {id:?} (the model's: {})",
                        element_list(model)
                    ))
                })?)),
                None if name == "weight" => Column::Weight,
                _ => {
                    return Err(FitError(format!(
                        "{file}:1: column {name:?}: expected angle:<joint id>, torque:<joint id>, force:<element id> or weight"
                    )))
                }
            };
            columns.push(column);
        }
        if !columns.iter().any(|c| matches!(c, Column::Measure(_))) {
            return Err(FitError(format!(
                "{file}:1: no torque:<joint id> or force:<element id> column: nothing is measured"
            )));
        }
        let mut data = Data {
            postures: Vec::new(),
            measurements: Vec::new(),
            columns: names
                .iter()
                .zip(&columns)
                .filter(|(_, c)| matches!(c, Column::Measure(_)))
                .map(|(n, _)| n.clone())
                .collect(),
        };
        for (i, line) in lines {
            let at = i + 1;
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            if cells.len() != names.len() {
                return Err(FitError(format!(
                    "{file}:{at}: {} cells for the header's {} columns",
                    cells.len(),
                    names.len()
                )));
            }
            let posture = data.postures.len();
            let mut angles = vec![0.0; model.joints.len()];
            let mut weight = 1.0;
            let mut row = Vec::new();
            for ((cell, name), column) in cells.iter().zip(&names).zip(&columns) {
                let number = || -> Result<f64, FitError> {
                    let v: f64 = cell.parse().map_err(|_| {
                        FitError(format!("{file}:{at}: {name} = {cell:?} is not a number"))
                    })?;
                    if !v.is_finite() {
                        return Err(FitError(format!(
                            "{file}:{at}: {name} = {cell} is not a finite number"
                        )));
                    }
                    Ok(v)
                };
                match column {
                    Column::Angle(j) => {
                        if cell.is_empty() {
                            return Err(FitError(format!(
                                "{file}:{at}: {name} is empty: every row needs its angles"
                            )));
                        }
                        let deg = number()?;
                        if deg.abs() > 180.0 {
                            return Err(FitError(format!(
                                "{file}:{at}: {name} = {cell} is outside [-180, 180] degrees"
                            )));
                        }
                        angles[*j] = deg.to_radians();
                    }
                    Column::Weight if !cell.is_empty() => {
                        weight = number()?;
                        if weight <= 0.0 {
                            return Err(FitError(format!(
                                "{file}:{at}: weight = {cell} must be > 0"
                            )));
                        }
                    }
                    Column::Weight => {}
                    Column::Measure(what) if !cell.is_empty() => {
                        row.push((*what, name.clone(), number()?))
                    }
                    Column::Measure(_) => {}
                }
            }
            data.measurements
                .extend(row.into_iter().map(|(what, column, value)| Measurement {
                    posture,
                    what,
                    column,
                    value,
                    weight,
                }));
            data.postures.push(Posture { angles, line: at });
        }
        if data.measurements.is_empty() {
            return Err(FitError(format!("{file}: no measured value in any row")));
        }
        Ok(data)
    }

    /// The postures, in file order.
    pub fn postures(&self) -> &[Posture] {
        &self.postures
    }

    /// The measured numbers, posture by posture, in column order within a posture.
    pub fn measurements(&self) -> &[Measurement] {
        &self.measurements
    }

    /// The measurement columns' names, in file order.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }
}
