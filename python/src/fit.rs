//! `tendon.fit`: `tendon fit` from Python — the same calibration (`tendon-fit`), the data
//! as a CSV file or a mapping of columns, the parameters as a mapping of bounds.

use std::path::PathBuf;

use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use tendon_fit::{Data, Options, Param};

use crate::model::{as_dict, number, Model};
use crate::{value_error, MAX_ELEMENTS, MAX_NODES};

/// The data as the CSV text `tendon fit --data` reads: a path's contents, or the columns of
/// a mapping (column name → sequence of numbers, `None` for a value not measured).
fn data_text(data: &Bound<'_, PyAny>) -> PyResult<(String, String)> {
    if data.is_instance_of::<PyString>() || data.hasattr("__fspath__")? {
        let path: PathBuf = data.extract()?;
        let file = path.display().to_string();
        let text = tendon_model::read_text_file(&path, &file).map_err(value_error)?;
        return Ok((text, file));
    }
    let columns = as_dict(data, "data")?;
    let mut names = Vec::new();
    let mut cells: Vec<Vec<String>> = Vec::new();
    for (k, v) in columns.iter() {
        let name: String = k
            .extract()
            .map_err(|_| value_error(format!("data: column names are strings, not {k}")))?;
        let values: Vec<Bound<'_, PyAny>> = v
            .try_iter()
            .map_err(|_| value_error(format!("data[{name:?}]: a sequence of numbers")))?
            .collect::<PyResult<_>>()?;
        let column: Vec<String> = values
            .iter()
            .map(|x| -> PyResult<String> {
                if x.is_none() {
                    Ok(String::new())
                } else {
                    Ok(format!("{:?}", number(x, &format!("data[{name:?}]"))?))
                }
            })
            .collect::<PyResult<_>>()?;
        if let Some(first) = cells.first() {
            if first.len() != column.len() {
                return Err(value_error(format!(
                    "data[{name:?}] has {} values, data[{:?}] {}: every column needs one per posture",
                    column.len(),
                    names[0],
                    first.len()
                )));
            }
        }
        names.push(name);
        cells.push(column);
    }
    let rows = cells.first().map_or(0, Vec::len);
    let mut text = names.join(",") + "\n";
    for r in 0..rows {
        let row: Vec<&str> = cells.iter().map(|c| c[r].as_str()).collect();
        text += &(row.join(",") + "\n");
    }
    Ok((text, "data".to_string()))
}

/// The parameters: name → (lo, hi) or (lo, hi, start).
fn params_of(params: &Bound<'_, PyAny>) -> PyResult<Vec<Param>> {
    let d = as_dict(params, "params")?;
    d.iter()
        .map(|(k, v)| {
            let name: String = k
                .extract()
                .map_err(|_| value_error(format!("params: names are strings, not {k}")))?;
            let what = format!("params[{name:?}]");
            let bounds: Vec<Bound<'_, PyAny>> = v
                .try_iter()
                .map_err(|_| value_error(format!("{what}: (lo, hi) or (lo, hi, start)")))?
                .collect::<PyResult<_>>()?;
            if !(2..=3).contains(&bounds.len()) {
                return Err(value_error(format!(
                    "{what}: (lo, hi) or (lo, hi, start), not {} numbers",
                    bounds.len()
                )));
            }
            let p = Param {
                name,
                lo: number(&bounds[0], &what)?,
                hi: number(&bounds[1], &what)?,
                start: bounds.get(2).map(|s| number(s, &what)).transpose()?,
            };
            p.check().map_err(value_error)?;
            Ok(p)
        })
        .collect()
}

/// Calibrates `params` of `model` to `data` (see `tendon fit`, docs/fit.md): a path to a
/// CSV or a mapping of columns (`angle:<joint>` in degrees, `torque:<joint>`,
/// `force:<element>`, `weight`; `None` for a value not measured), and a mapping of names to
/// `(lo, hi)` or `(lo, hi, start)`. Raises `ValueError` for refused input; a fit that does
/// not converge is returned with `converged` false and its `message`.
#[pyfunction]
#[pyo3(signature = (model, data, params, *, starts = 3))]
pub fn fit(
    py: Python<'_>,
    model: &Model,
    data: &Bound<'_, PyAny>,
    params: &Bound<'_, PyAny>,
    starts: usize,
) -> PyResult<FitResult> {
    let (text, file) = data_text(data)?;
    let data = Data::parse(&text, &file, &model.model).map_err(value_error)?;
    let params = params_of(params)?;
    let options = Options {
        starts,
        ..Options::default()
    };
    let result = py
        .detach(|| {
            tendon_fit::fit::<MAX_NODES, MAX_ELEMENTS>(
                model.text(),
                model.file(),
                &params,
                &data,
                options,
            )
        })
        .map_err(value_error)?;
    let fitted = Model::new(
        result.model_text.clone(),
        format!("{} (fitted)", model.file()),
    )?;
    Ok(FitResult {
        names: params.iter().map(|p| p.name.clone()).collect(),
        fit: result,
        model: Py::new(py, fitted)?,
    })
}

/// The outcome of `tendon.fit`.
#[pyclass(frozen, module = "tendon")]
pub struct FitResult {
    names: Vec<String>,
    fit: tendon_fit::Fit,
    model: Py<Model>,
}

#[pymethods]
impl FitResult {
    /// The fitted values: dict name → value.
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (n, v) in self.names.iter().zip(&self.fit.values) {
            d.set_item(n, v)?;
        }
        Ok(d)
    }

    /// Their standard errors: dict name → value, or `None` where undefined.
    #[getter]
    fn standard_errors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (n, e) in self.names.iter().zip(&self.fit.standard_errors) {
            d.set_item(n, *e)?;
        }
        Ok(d)
    }

    /// The names whose values ended at a bound.
    #[getter]
    fn at_bound<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let at: Vec<&str> = self
            .names
            .iter()
            .zip(&self.fit.at_bound)
            .filter(|(_, b)| **b)
            .map(|(n, _)| n.as_str())
            .collect();
        PyList::new(py, at)
    }

    /// `sqrt(Σ w (model − measured)² / m)`.
    #[getter]
    fn rms_residual(&self) -> f64 {
        self.fit.rms_residual
    }

    /// Whether the optimiser converged.
    #[getter]
    fn converged(&self) -> bool {
        self.fit.converged
    }

    /// Why it stopped.
    #[getter]
    fn message(&self) -> &str {
        &self.fit.message
    }

    /// Model evaluations, over all starts and differences.
    #[getter]
    fn evaluations(&self) -> usize {
        self.fit.evaluations
    }

    /// The fitted model (a `tendon.Model`; `model.to_toml()` is its file).
    #[getter]
    fn model(&self, py: Python<'_>) -> Py<Model> {
        self.model.clone_ref(py)
    }

    /// The fitted model's value at each measurement, in the data's order (row by row,
    /// columns in order within a row).
    #[getter]
    fn fitted<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.fit.fitted.clone().into_pyarray(py)
    }

    fn __repr__(&self) -> String {
        format!(
            "tendon.FitResult({} parameters, rms residual {:e}, converged={})",
            self.names.len(),
            self.fit.rms_residual,
            if self.fit.converged { "True" } else { "False" }
        )
    }
}
