//! `tendon.fit`: `tendon fit` from Python — the same calibration (`tendon-fit`), the data
//! as a CSV file or a mapping of columns, the parameters as a mapping of bounds.

use std::path::PathBuf;

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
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
    starts: i64,
) -> PyResult<FitResult> {
    let starts = usize::try_from(starts)
        .map_err(|_| value_error(format!("starts = {starts} must be ≥ 1")))?;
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

    /// What to know about the fit: values the data do not determine, a start moved into
    /// its range, as many values as measurements (the CLI prints them as warnings).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.fit.warnings.clone()
    }

    /// The values' correlation matrix, (n × n) in `parameters` order, or `None` where the
    /// standard errors are undefined.
    #[getter]
    fn correlations<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        let n = self.names.len();
        self.fit
            .correlations
            .as_ref()
            .map(|c| {
                Array2::from_shape_vec((n, n), c.clone())
                    .map(|a| a.into_pyarray(py))
                    .map_err(value_error)
            })
            .transpose()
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

/// Designs implant and surgical values as `tendon design` does (docs/design.md), from a
/// SPEC.toml path (its `model` relative to the spec's folder). Raises `ValueError` for a
/// refused specification; a design without a feasible point is returned with `feasible`
/// false and its `message`.
#[pyfunction]
#[pyo3(signature = (spec, *, starts = 3))]
pub fn design(py: Python<'_>, spec: PathBuf, starts: i64) -> PyResult<DesignResult> {
    let starts = usize::try_from(starts)
        .map_err(|_| value_error(format!("starts = {starts} must be ≥ 1")))?;
    let file = spec.display().to_string();
    if !spec.is_file() {
        return Err(pyo3::exceptions::PyFileNotFoundError::new_err(format!(
            "{file}: no such file"
        )));
    }
    let text = tendon_model::read_text_file(&spec, &file).map_err(value_error)?;
    let folder = spec.parent().map(PathBuf::from).unwrap_or_default();
    let spec = tendon_fit::design::Spec::parse::<MAX_NODES, MAX_ELEMENTS>(&text, &file, |m| {
        let path = folder.join(m);
        let name = path.display().to_string();
        tendon_model::read_text_file(&path, &name)
            .map(|t| (t, name))
            .map_err(|e| e.to_string())
    })
    .map_err(value_error)?;
    let d = py
        .detach(|| tendon_fit::design::design::<MAX_NODES, MAX_ELEMENTS>(&spec, starts, 400))
        .map_err(value_error)?;
    let json = serde_json::to_string(&d.to_json(&spec)).map_err(value_error)?;
    let model = Model::new(
        d.model_text.clone(),
        format!("{} (designed)", spec.model_file),
    )?;
    Ok(DesignResult {
        json,
        values: spec
            .values
            .iter()
            .map(|v| v.id.clone())
            .zip(d.values.iter().copied())
            .collect(),
        objective_before: d.before.objective,
        objective_after: d.after.objective,
        feasible: d.after.feasible(spec.no_slack),
        warnings: d.warnings.clone(),
        model: Py::new(py, model)?,
    })
}

/// The outcome of `tendon.design`.
#[pyclass(frozen, module = "tendon")]
pub struct DesignResult {
    /// `design.json`'s text.
    json: String,
    values: Vec<(String, f64)>,
    objective_before: Option<f64>,
    objective_after: Option<f64>,
    feasible: bool,
    warnings: Vec<String>,
    model: Py<Model>,
}

#[pymethods]
impl DesignResult {
    /// `design.json` as a dict: values, at_bound, objective_before/after,
    /// feasible_before/after, scenarios (name, angles, forces, forces_before, slack),
    /// evaluations, message.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("json")?
            .call_method1("loads", (self.json.as_str(),))
    }

    /// The designed model (a `tendon.Model`; `model.to_toml()` is its file).
    #[getter]
    fn model(&self, py: Python<'_>) -> Py<Model> {
        self.model.clone_ref(py)
    }

    /// The designed values: dict id → value.
    #[getter]
    fn values<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in &self.values {
            d.set_item(k, v)?;
        }
        Ok(d)
    }

    /// The objective of the model as it is (`None`: a scenario without equilibrium).
    #[getter]
    fn objective_before(&self) -> Option<f64> {
        self.objective_before
    }

    /// The objective of the designed model.
    #[getter]
    fn objective_after(&self) -> Option<f64> {
        self.objective_after
    }

    /// Whether the designed model meets the constraints in every scenario.
    #[getter]
    fn feasible(&self) -> bool {
        self.feasible
    }

    /// What to know: values at a bound, starts moved into the bounds, a design no better
    /// than the model as it is, why no design is feasible (the CLI prints them).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }

    fn __repr__(&self) -> String {
        format!(
            "tendon.DesignResult(objective {:?} → {:?}, feasible={}, {} warnings)",
            self.objective_before,
            self.objective_after,
            if self.feasible { "True" } else { "False" },
            self.warnings.len()
        )
    }
}
