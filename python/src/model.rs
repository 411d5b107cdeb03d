//! `tendon.Model`, `tendon.Solution` and `tendon.Sweep`: a model file, its equilibrium at
//! one posture, and at many.

use std::path::PathBuf;
use std::sync::{Mutex, MutexGuard};

use numpy::ndarray::{Array2, Array3};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyString, PyTuple};
use tendon_core::dofs::DofVector;
use tendon_model::solve::{tidy, Posable, Report, Solved};
use tendon_model::{edit, read_text_file, Id};

use crate::{value_error, NotConverged, MAX_ELEMENTS, MAX_NODES};

/// A model file's model, parsed and checked as `tendon solve` checks it.
///
/// Build one with `Model.from_toml(path)` or `Model.from_str(text)`; change its numbers
/// with `with_values`, which returns a new model. Lengths are in the model's length unit
/// (see `models/README.md`), forces in N, angles in radians.
#[pyclass(frozen, module = "tendon")]
pub struct Model {
    /// The model file's text (changes are made in it, then checked again).
    text: String,
    /// How errors name the model.
    file: String,
    pub(crate) model: tendon_model::Model,
    /// The network and joints, built once and posed per solve.
    posable: Mutex<Posable<MAX_NODES, MAX_ELEMENTS>>,
}

/// A model id as Python sees it: an `int` for `id = 3`, a `str` for `id = "toe1"`.
pub(crate) fn id_object<'py>(py: Python<'py>, id: &Id) -> PyResult<Bound<'py, PyAny>> {
    Ok(match id {
        Id::Int(i) => i.into_pyobject(py)?.into_any(),
        Id::Str(s) => s.into_pyobject(py)?.into_any(),
    })
}

/// A key naming an id (`"toe1"`, or `3` for `id = 3`, also a NumPy integer), as written in
/// the file.
pub(crate) fn id_text(key: &Bound<'_, PyAny>, what: &str) -> PyResult<String> {
    if key.is_instance_of::<PyString>() {
        return key.extract::<String>();
    }
    if !key.is_instance_of::<PyBool>() && key.hasattr("__index__")? {
        return Ok(key.call_method0("__index__")?.extract::<i64>()?.to_string());
    }
    Err(value_error(format!(
        "{what}: an id is a str or an int, not {}",
        key.get_type().name()?
    )))
}

/// The index of the id named by `key` among `ids`, or a `ValueError` listing them.
pub(crate) fn index_of(ids: &[Id], key: &Bound<'_, PyAny>, what: &str) -> PyResult<usize> {
    let text = id_text(key, what)?;
    ids.iter().position(|i| i.text() == text).ok_or_else(|| {
        let known: Vec<String> = ids.iter().map(Id::text).collect();
        value_error(format!(
            "{what}: no {text:?} (the model's: {})",
            if known.is_empty() {
                "none".to_string()
            } else {
                known.join(", ")
            }
        ))
    })
}

/// A mapping (a `dict` or any `collections.abc.Mapping`) as a `dict`.
pub(crate) fn as_dict<'py>(value: &Bound<'py, PyAny>, what: &str) -> PyResult<Bound<'py, PyDict>> {
    if let Ok(d) = value.cast::<PyDict>() {
        return Ok(d.clone());
    }
    let dict = value.py().import("builtins")?.getattr("dict")?;
    match dict.call1((value,)) {
        Ok(d) => Ok(d.cast_into::<PyDict>()?),
        Err(_) => Err(value_error(format!(
            "{what}: a mapping of ids to numbers, not {value}"
        ))),
    }
}

/// The (joint index, radians) pairs of a mapping of joint ids to angles; a joint named
/// twice (`7` and `"7"`) is refused.
pub(crate) fn joint_values(
    ids: &[Id],
    mapping: &Bound<'_, PyAny>,
    what: &str,
) -> PyResult<Vec<(usize, f64)>> {
    let mut out: Vec<(usize, f64)> = Vec::new();
    for (k, v) in as_dict(mapping, what)?.iter() {
        let j = index_of(ids, &k, what)?;
        if out.iter().any(|(i, _)| *i == j) {
            return Err(value_error(format!(
                "{what}: joint {:?} named twice",
                ids[j].text()
            )));
        }
        out.push((j, number(&v, &format!("{what}[{k}]"))?));
    }
    Ok(out)
}

/// A float from Python (an int or a NumPy number is accepted, a bool is not), named
/// `what` in errors.
pub(crate) fn number(value: &Bound<'_, PyAny>, what: &str) -> PyResult<f64> {
    if value.is_instance_of::<PyBool>() {
        return Err(value_error(format!(
            "{what}: a number, not the bool {value}"
        )));
    }
    if value.is_instance_of::<PyFloat>() || value.is_instance_of::<PyInt>() {
        return value.extract::<f64>();
    }
    value
        .extract::<f64>()
        .map_err(|_| value_error(format!("{what}: not a number: {value}")))
}

impl Model {
    /// The model file's text.
    pub(crate) fn text(&self) -> &str {
        &self.text
    }

    /// How errors name the model.
    pub(crate) fn file(&self) -> &str {
        &self.file
    }

    pub(crate) fn new(text: String, file: String) -> PyResult<Self> {
        let model = tendon_model::Model::parse(&text, &file, MAX_NODES, MAX_ELEMENTS)
            .map_err(value_error)?;
        Self::built(text, file, model)
    }

    fn built(text: String, file: String, model: tendon_model::Model) -> PyResult<Self> {
        let posable = Posable::new(&model, &file).map_err(value_error)?;
        Ok(Model {
            text,
            file,
            model,
            posable: Mutex::new(posable),
        })
    }

    /// Joint angles (radians, file order) from a mapping of joint id → angle; joints it
    /// does not name stay at 0.
    fn angles(&self, joint_angles: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<f64>> {
        let mut angles = vec![0.0; self.model.joints.len()];
        if let Some(d) = joint_angles {
            for (j, a) in joint_values(&self.model.ids.joints, d, "joint_angles")? {
                angles[j] = a;
            }
        }
        Ok(angles)
    }

    /// The model's network, to pose and solve: locked once per call (a sweep's rows share
    /// the lock), so threads solving one model take turns.
    fn network(&self) -> PyResult<MutexGuard<'_, Posable<MAX_NODES, MAX_ELEMENTS>>> {
        self.posable
            .lock()
            .map_err(|_| value_error("the model's network was poisoned by a panic"))
    }
}

#[pymethods]
impl Model {
    /// The model in the model file at `path` (TOML, `models/README.md`).
    #[staticmethod]
    fn from_toml(path: PathBuf) -> PyResult<Self> {
        let file = path.display().to_string();
        let text = read_text_file(&path, &file).map_err(value_error)?;
        Self::new(text, file)
    }

    /// The model in a model file's `text`; `name` names it in errors.
    #[staticmethod]
    #[pyo3(signature = (text, name = "<string>"))]
    fn from_str(text: &str, name: &str) -> PyResult<Self> {
        Self::new(text.to_string(), name.to_string())
    }

    /// The node ids, in file order (the rows of `Solution.positions`).
    #[getter]
    fn node_ids<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyAny>>> {
        self.model
            .ids
            .nodes
            .iter()
            .map(|i| id_object(py, i))
            .collect()
    }

    /// The element ids, in file order (the entries of `Solution.forces`).
    #[getter]
    fn element_ids<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyAny>>> {
        self.model
            .ids
            .elements
            .iter()
            .map(|i| id_object(py, i))
            .collect()
    }

    /// The joint ids, in file order (the columns of `sweep`'s angles).
    #[getter]
    fn joint_ids<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyAny>>> {
        self.model
            .ids
            .joints
            .iter()
            .map(|i| id_object(py, i))
            .collect()
    }

    /// Metres per model length unit (`[units] length`), or `None` when the file gives none:
    /// torques are then N times the model's length unit, not N·m.
    #[getter]
    fn length_unit_m(&self) -> Option<f64> {
        self.model.length_unit_m
    }

    /// The model file's text (with any `with_values` changes made in it).
    fn to_toml(&self) -> String {
        self.text.clone()
    }

    /// A copy with numbers changed by name, checked as a model file is:
    /// `{"element.<id>.stiffness": 250.0, "node.<id>.x": 0.1, ...}` (also `joint.<id>.<field>`,
    /// `load.<node id>.<field>`, `solver.<field>`, `units.<field>`). This model is unchanged.
    fn with_values(&self, values: &Bound<'_, PyAny>) -> PyResult<Model> {
        let mut changes = Vec::new();
        for (k, v) in as_dict(values, "with_values")?.iter() {
            let name: String = k
                .extract()
                .map_err(|_| value_error(format!("with_values: a name is a str, not {k}")))?;
            let value = number(&v, &format!("with_values[{name:?}]"))?;
            changes.push((name, value));
        }
        let changes: Vec<(&str, f64)> = changes.iter().map(|(n, v)| (n.as_str(), *v)).collect();
        let (model, text) =
            edit::with_values(&self.text, &self.file, &changes, MAX_NODES, MAX_ELEMENTS)
                .map_err(value_error)?;
        Self::built(text, self.file.clone(), model)
    }

    /// The static equilibrium with the joints at `joint_angles` (dict joint id → radians;
    /// the others at 0, the drawn posture). Without an equilibrium it raises
    /// `NotConverged` (its `solution` attribute holds the state reached), unless `check`
    /// is false.
    #[pyo3(signature = (joint_angles = None, *, check = true))]
    fn solve(
        &self,
        py: Python<'_>,
        joint_angles: Option<&Bound<'_, PyAny>>,
        check: bool,
    ) -> PyResult<Solution> {
        let angles = self.angles(joint_angles)?;
        let solved = py.detach(|| {
            let mut out = Solved::empty();
            self.network()?
                .solve_into(&self.model, &self.file, &angles, None, &mut out)
                .map_err(value_error)
                .map(|()| out)
        })?;
        let solution = Solution::of(&self.model, &solved);
        if let (true, Some(why)) = (check, solved.failure(&self.model)) {
            let message = format!("{}: {why}", self.file);
            let err = NotConverged::new_err(message);
            err.value(py).setattr("solution", Py::new(py, solution)?)?;
            return Err(err);
        }
        Ok(solution)
    }

    /// The equilibrium at each row of `angles` (a k × joints array of radians, columns in
    /// `joint_ids` order), each started from the last row that converged, with the
    /// interpreter lock released. A row without equilibrium is flagged in
    /// `Sweep.converged`; it raises nothing.
    fn sweep(&self, py: Python<'_>, angles: &Bound<'_, PyAny>) -> PyResult<Sweep> {
        let joints = self.model.joints.len();
        let shape_error = |got: String| {
            let ids: Vec<String> = self.model.ids.joints.iter().map(Id::text).collect();
            value_error(format!(
                "sweep: angles must be a (k × {joints}) array of radians, one column per joint ({}); got {got}",
                ids.join(", ")
            ))
        };
        let np = py.import("numpy")?;
        if np.call_method1("iscomplexobj", (angles,))?.is_truthy()? {
            return Err(shape_error("complex numbers".into()));
        }
        let kwargs = PyDict::new(py);
        kwargs.set_item("dtype", "float64")?;
        let array = np
            .call_method("ascontiguousarray", (angles,), Some(&kwargs))
            .map_err(|e| shape_error(format!("no array of numbers ({e})")))?;
        let array = array
            .cast::<PyArrayDyn<f64>>()
            .map_err(|_| shape_error("no array".into()))?;
        let shape = array.shape().to_vec();
        if shape.len() != 2 || shape[1] != joints {
            return Err(shape_error(format!("shape {shape:?}")));
        }
        let rows: Vec<f64> = array.to_vec()?;
        let k = shape[0];
        let elements = self.model.elements.len();
        let result = py.detach(|| -> PyResult<SweepData> {
            let mut data = SweepData::new(k, elements, joints);
            let mut warm: Option<DofVector<f64, MAX_NODES>> = None;
            let mut solved = Solved::empty();
            let mut network = self.network()?;
            for r in 0..k {
                let row = &rows[r * joints..(r + 1) * joints];
                network
                    .solve_into(&self.model, &self.file, row, warm.as_ref(), &mut solved)
                    .map_err(|e| value_error(format!("sweep row {r}: {e}")))?;
                let s = &solved.solution;
                for (d, &f) in data.forces[r * elements..(r + 1) * elements]
                    .iter_mut()
                    .zip(&s.force[..elements])
                {
                    *d = tidy(f);
                }
                data.slack[r * elements..(r + 1) * elements].copy_from_slice(&s.slack[..elements]);
                for (d, j) in data.joint_reactions[r * joints * 2..(r + 1) * joints * 2]
                    .chunks_mut(2)
                    .zip(&self.model.joints)
                {
                    let f = s.reaction.node(j.node);
                    d.copy_from_slice(&[tidy(f[0]), tidy(f[1])]);
                }
                for (d, &t) in data.torques[r * joints..(r + 1) * joints]
                    .iter_mut()
                    .zip(&solved.torques)
                {
                    *d = tidy(t);
                }
                data.converged[r] = s.converged;
                data.iterations[r] = s.iterations as u64;
                data.residual[r] = s.residual;
                if s.converged {
                    warm = Some(s.positions);
                }
            }
            Ok(data)
        })?;
        Ok(Sweep {
            angles: rows,
            joints,
            elements,
            data: result,
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "tendon.Model({:?}: {} nodes, {} elements, {} joints)",
            self.file,
            self.model.nodes.len(),
            self.model.elements.len(),
            self.model.joints.len()
        )
    }
}

/// An equilibrium (or, with `converged` false, the state the solver reached).
#[pyclass(frozen, module = "tendon")]
pub struct Solution {
    report: Report,
}

impl Solution {
    fn of(model: &tendon_model::Model, solved: &Solved<MAX_NODES, MAX_ELEMENTS>) -> Self {
        Solution {
            report: solved.report(model),
        }
    }
}

#[pymethods]
impl Solution {
    /// Whether the force balance holds to the solver's tolerance.
    #[getter]
    fn converged(&self) -> bool {
        self.report.converged
    }

    /// Newton iterations used.
    #[getter]
    fn iterations(&self) -> usize {
        self.report.iterations
    }

    /// Largest out-of-balance force component, N.
    #[getter]
    fn residual(&self) -> f64 {
        self.report.residual
    }

    /// Node positions, an (n × 2) array, rows in `Model.node_ids` order.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat: Vec<f64> = self.report.nodes.iter().flat_map(|n| [n.x, n.y]).collect();
        Array2::from_shape_vec((self.report.nodes.len(), 2), flat)
            .map(|a| a.into_pyarray(py))
            .map_err(value_error)
    }

    /// Element axial forces, N (tension positive), in `Model.element_ids` order.
    #[getter]
    fn forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.report.elements.iter().map(|e| e.force).collect();
        v.into_pyarray(py)
    }

    /// Element lengths, model length units.
    #[getter]
    fn lengths<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.report.elements.iter().map(|e| e.length).collect();
        v.into_pyarray(py)
    }

    /// Whether each element is at or below its slack length.
    #[getter]
    fn slack<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        let v: Vec<bool> = self.report.elements.iter().map(|e| e.slack).collect();
        v.into_pyarray(py)
    }

    /// The force each held node's support applies: dict node id → (fx, fy), N.
    #[getter]
    fn reactions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for r in &self.report.reactions {
            d.set_item(id_object(py, &r.node)?, PyTuple::new(py, [r.fx, r.fy])?)?;
        }
        Ok(d)
    }

    /// Each joint's torque: dict joint id → N·m (with `[units] length`; else N times the
    /// model's length unit), positive in the joint's action.
    #[getter]
    fn torques<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for t in &self.report.torques {
            d.set_item(id_object(py, &t.joint)?, t.torque)?;
        }
        Ok(d)
    }

    /// The solution as `tendon solve` prints it: the same dict as `json.loads` of its
    /// output for the same model and angles.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.report).map_err(value_error)?;
        py.import("json")?.call_method1("loads", (text,))
    }

    fn __repr__(&self) -> String {
        format!(
            "tendon.Solution(converged={}, iterations={}, residual={:e})",
            if self.report.converged {
                "True"
            } else {
                "False"
            },
            self.report.iterations,
            self.report.residual
        )
    }
}

/// The numbers of a sweep, row-major.
struct SweepData {
    forces: Vec<f64>,
    slack: Vec<bool>,
    joint_reactions: Vec<f64>,
    torques: Vec<f64>,
    converged: Vec<bool>,
    iterations: Vec<u64>,
    residual: Vec<f64>,
}

impl SweepData {
    fn new(k: usize, elements: usize, joints: usize) -> Self {
        SweepData {
            forces: vec![0.0; k * elements],
            slack: vec![false; k * elements],
            joint_reactions: vec![0.0; k * joints * 2],
            torques: vec![0.0; k * joints],
            converged: vec![false; k],
            iterations: vec![0; k],
            residual: vec![0.0; k],
        }
    }
}

/// The equilibria of `Model.sweep`, one row per posture.
#[pyclass(frozen, module = "tendon")]
pub struct Sweep {
    angles: Vec<f64>,
    joints: usize,
    elements: usize,
    data: SweepData,
}

impl Sweep {
    fn rows(&self) -> usize {
        self.data.converged.len()
    }
}

#[pymethods]
impl Sweep {
    /// The postures, (k × joints) radians.
    #[getter]
    fn angles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Array2::from_shape_vec((self.rows(), self.joints), self.angles.clone())
            .map(|a| a.into_pyarray(py))
            .map_err(value_error)
    }

    /// Element forces, (k × elements) N.
    #[getter]
    fn forces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Array2::from_shape_vec((self.rows(), self.elements), self.data.forces.clone())
            .map(|a| a.into_pyarray(py))
            .map_err(value_error)
    }

    /// Whether each element is slack, (k × elements).
    #[getter]
    fn slack<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<bool>>> {
        Array2::from_shape_vec((self.rows(), self.elements), self.data.slack.clone())
            .map(|a| a.into_pyarray(py))
            .map_err(value_error)
    }

    /// The reaction holding each joint's node, (k × joints × 2) N: x and y, the force
    /// `tendon solve` reports for that node (its size is the tension the joint's tendons
    /// pull the node with).
    #[getter]
    fn joint_reactions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        Array3::from_shape_vec(
            (self.rows(), self.joints, 2),
            self.data.joint_reactions.clone(),
        )
        .map(|a| a.into_pyarray(py))
        .map_err(value_error)
    }

    /// Joint torques, (k × joints).
    #[getter]
    fn torques<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Array2::from_shape_vec((self.rows(), self.joints), self.data.torques.clone())
            .map(|a| a.into_pyarray(py))
            .map_err(value_error)
    }

    /// Whether each row converged, (k,).
    #[getter]
    fn converged<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        self.data.converged.clone().into_pyarray(py)
    }

    /// Newton iterations per row, (k,).
    #[getter]
    fn iterations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        self.data.iterations.clone().into_pyarray(py)
    }

    /// Largest out-of-balance force per row, (k,) N.
    #[getter]
    fn residual<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.data.residual.clone().into_pyarray(py)
    }

    fn __len__(&self) -> usize {
        self.rows()
    }

    fn __repr__(&self) -> String {
        let ok = self.data.converged.iter().filter(|c| **c).count();
        format!("tendon.Sweep({} postures, {ok} converged)", self.rows())
    }
}
