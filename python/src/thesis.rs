//! `tendon.thesis_sweep`: the seed thesis' appendix sweep (F.2), as `tendon thesis-sweep`
//! computes it.

use std::path::PathBuf;

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use tendon_core::thesis::{self, ThesisNetwork};
use tendon_model::muscle_csv;

use crate::value_error;

/// The muscle table: the built-in illustrative one, a CSV file's (a path), or the rows of an
/// (n × 2) array of (Toe1 angle in degrees, torque) — each checked as the CLI checks a
/// `--muscle-csv` file.
fn curve(py: Python<'_>, table: Option<&Bound<'_, PyAny>>) -> PyResult<muscle_csv::MuscleCurve> {
    let Some(table) = table else {
        return muscle_csv::parse(
            muscle_csv::ILLUSTRATIVE_TABLE,
            "built-in illustrative table",
        )
        .map_err(value_error);
    };
    if table.is_instance_of::<PyString>() || table.hasattr("__fspath__")? {
        let path: PathBuf = table.extract()?;
        return muscle_csv::read(&path).map_err(value_error);
    }
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", "float64")?;
    let array = py
        .import("numpy")?
        .call_method("ascontiguousarray", (table,), Some(&kwargs))
        .map_err(|e| value_error(format!("muscle_table: a path or an (n × 2) array ({e})")))?;
    let array = array
        .cast::<PyArrayDyn<f64>>()
        .map_err(|_| value_error("muscle_table: a path or an (n × 2) array"))?;
    let shape = array.shape().to_vec();
    if shape.len() != 2 || shape[1] != 2 {
        return Err(value_error(format!(
            "muscle_table: an (n × 2) array of (Toe1 angle in degrees, torque), not shape {shape:?}"
        )));
    }
    // The rows as the CSV the CLI reads, so they are checked by the same rules; numbers in
    // their shortest exact form, so the table is the array's.
    let v: Vec<f64> = array.to_vec()?;
    let mut text = String::from("toe1_angle_deg,torque\n");
    for row in v.chunks(2) {
        text += &format!("{:?},{:?}\n", row[0], row[1]);
    }
    muscle_csv::parse(&text, "muscle_table").map_err(value_error)
}

/// The network named by `network`.
fn network_of(network: &str) -> PyResult<ThesisNetwork> {
    match network {
        "parallel" => Ok(ThesisNetwork::Parallel),
        "pdm" => Ok(ThesisNetwork::Pdm),
        other => Err(value_error(format!(
            "network {other:?}: \"parallel\" or \"pdm\""
        ))),
    }
}

/// `scale`, or the network's default, checked.
fn scale_of(network: ThesisNetwork, scale: Option<f64>) -> PyResult<f64> {
    let scale = scale.unwrap_or(network.default_scale());
    if !(scale.is_finite() && scale > 0.0) {
        return Err(value_error(format!(
            "scale {} must be a positive finite number (the muscle curve's factor)",
            tendon_core::error::Shown(scale)
        )));
    }
    Ok(scale)
}

/// The first `keep` rows of the thesis sweep of `network` as a (rows × W) array, each
/// row's numbers from `columns(row, muscle curve, scale)`.
fn sweep_array<'py, const W: usize>(
    py: Python<'py>,
    network: &str,
    muscle_table: Option<&Bound<'py, PyAny>>,
    scale: Option<f64>,
    keep: usize,
    columns: impl Fn(&thesis::SweepRow<f64>, &muscle_csv::MuscleCurve, f64) -> [f64; W],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let network = network_of(network)?;
    let curve = curve(py, muscle_table)?;
    let scale = scale_of(network, scale)?;
    if let Some(w) = muscle_csv::extrapolation_warning(&curve) {
        let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
        PyErr::warn(
            py,
            &category,
            &std::ffi::CString::new(w).map_err(value_error)?,
            1,
        )?;
    }
    let mut rows = Vec::with_capacity(keep * W);
    thesis::sweep(network, &curve, scale, |r| {
        if rows.len() < keep * W {
            rows.extend(columns(&r, &curve, scale));
        }
    })
    .map_err(|e| value_error(format!("thesis sweep ({}): {e}", network.name())))?;
    Array2::from_shape_vec((rows.len() / W, W), rows)
        .map(|a| a.into_pyarray(py))
        .map_err(value_error)
}

/// The muscle force the thesis sweep of `network` applies at each of its 100 muscle
/// lengths: a (100 × 2) array of (Toe1 angle in degrees, force), the same for every Toe2
/// pose. `muscle_table` and `scale` as for `thesis_sweep`.
#[pyfunction]
#[pyo3(signature = (network, muscle_table = None, scale = None))]
pub fn thesis_muscle<'py>(
    py: Python<'py>,
    network: &str,
    muscle_table: Option<&Bound<'py, PyAny>>,
    scale: Option<f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    sweep_array(
        py,
        network,
        muscle_table,
        scale,
        thesis::SWEEP_POINTS,
        |r, curve, scale| {
            [
                thesis::toe1_angle_deg(r.muscle_length),
                thesis::muscle_force(curve, scale, r.muscle_length),
            ]
        },
    )
}

/// The thesis sweep of `network` (`"parallel"` or `"pdm"`): a (300 × 5) array with the
/// columns of `tendon thesis-sweep`'s CSV — index, muscle_length, toe2_pose, force_toe1,
/// force_toe2 — Toe2 pose 2, 2.25, 4 (outer), sweep index 0…99 (inner). `muscle_table`:
/// a path to a CSV or an (n × 2) array (Toe1 angle in degrees, torque; default: the
/// built-in illustrative table); `scale`: the muscle curve's factor (default 1.0 for
/// parallel, 1.2 for pdm).
#[pyfunction]
#[pyo3(signature = (network, muscle_table = None, scale = None))]
pub fn thesis_sweep<'py>(
    py: Python<'py>,
    network: &str,
    muscle_table: Option<&Bound<'py, PyAny>>,
    scale: Option<f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    sweep_array(
        py,
        network,
        muscle_table,
        scale,
        thesis::SWEEP_ROWS,
        |r, _, _| {
            [
                r.index as f64,
                r.muscle_length,
                r.toe2_pose,
                r.forces.toe1,
                r.forces.toe2,
            ]
        },
    )
}
