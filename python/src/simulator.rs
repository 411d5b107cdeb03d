//! `tendon.Simulator`: a model stepped in time — activation dynamics, FES, the Thelen muscle
//! with force–velocity — with the C ABI's units (SI; FES amplitude mA, width µs).

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use tendon_core::muscle::fes::Stimulation;
use tendon_core::simulator::{FiberDynamics, SimulatorSettings};
use tendon_core::spec::{Quantity, Units};
use tendon_core::Error;

use crate::model::{id_object, index_of, joint_values, Model};
use crate::{value_error, NotConverged, MAX_ELEMENTS, MAX_JOINTS, MAX_NODES};

type Core = tendon_core::Simulator<f64, MAX_NODES, MAX_ELEMENTS, MAX_JOINTS>;

/// A core error as a Python exception: no equilibrium is `NotConverged`, the rest
/// `ValueError`, each with the core's message. A simulator keeps its state when a step
/// finds no equilibrium, so the exception's `solution` is `None` (`Model.solve`'s holds
/// the state reached).
fn raised(e: Error) -> PyErr {
    match e {
        Error::NotConverged { .. }
        | Error::WorkSpent { .. }
        | Error::StrutInverted { .. }
        | Error::MuscleWithoutEquilibrium { .. } => Python::attach(|py| {
            let err = NotConverged::new_err(e.to_string());
            match err.value(py).setattr("solution", py.None()) {
                Ok(()) => err,
                Err(other) => other,
            }
        }),
        e => value_error(e),
    }
}

/// A model stepped in time: set inputs (joint angles, excitations or FES, held node
/// positions), then `step(dt)`; read outputs (time, forces, torques, activations,
/// positions). Every refused call raises and changes nothing. Units: m, rad, N, N·m, s;
/// FES amplitude mA, pulse width µs, frequency Hz (as the C ABI).
#[pyclass(module = "tendon")]
pub struct Simulator {
    sim: Box<Core>,
    units: Units,
    model: tendon_model::Model,
}

/// [`raised`], the message prefixed with the call and the id it was given (the core's
/// messages count elements, nodes and joints by index).
fn named(e: Error, call: &str, id: &tendon_model::Id) -> PyErr {
    let message = format!("{call}({:?}): {e}", id.text());
    match e {
        Error::NotConverged { .. }
        | Error::WorkSpent { .. }
        | Error::StrutInverted { .. }
        | Error::MuscleWithoutEquilibrium { .. } => NotConverged::new_err(message),
        _ => value_error(message),
    }
}

impl Simulator {
    fn element(&self, id: &Bound<'_, PyAny>, what: &str) -> PyResult<usize> {
        index_of(&self.model.ids.elements, id, what)
    }
}

#[pymethods]
impl Simulator {
    /// A simulator of `model`, at its initial equilibrium. Keywords: `force_velocity`
    /// (fibers with the force–velocity curve, default true; false: quasistatic),
    /// `max_iterations` and `relative_tolerance` (default: the model file's `[solver]`),
    /// `activation_time_constant`, `deactivation_time_constant` (s, 1e-4 to 10), and the
    /// FES model's `fes_threshold_charge`, `fes_saturation_charge` (nC, at most 2e6, the
    /// saturation above the threshold) and `fes_frequency_constant` (s, 1e-5 to 100), and `max_fiber_substeps` (equilibrium solves at most per step, 1 to 64, default
    /// 16: the fiber sub-steps that keep the force accurate at 20–50 ms steps), and
    /// `max_work` (units of work at most per call, default no limit: the `max_work`
    /// attribute); each default is the C ABI's (`tendon_default_settings`).
    #[new]
    #[pyo3(signature = (model, *, force_velocity = true, max_iterations = None, relative_tolerance = None,
        activation_time_constant = None, deactivation_time_constant = None,
        fes_threshold_charge = None, fes_saturation_charge = None, fes_frequency_constant = None,
        max_fiber_substeps = None, max_work = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        model: &Model,
        force_velocity: bool,
        max_iterations: Option<usize>,
        relative_tolerance: Option<f64>,
        activation_time_constant: Option<f64>,
        deactivation_time_constant: Option<f64>,
        fes_threshold_charge: Option<f64>,
        fes_saturation_charge: Option<f64>,
        fes_frequency_constant: Option<f64>,
        max_fiber_substeps: Option<u32>,
        max_work: Option<u32>,
    ) -> PyResult<Self> {
        let model = model.model.clone();
        let mut settings = SimulatorSettings::<f64> {
            solver: model.solver.settings(),
            ..SimulatorSettings::default()
        };
        settings.fiber_dynamics = if force_velocity {
            FiberDynamics::ForceVelocity
        } else {
            FiberDynamics::Quasistatic
        };
        if let Some(m) = max_iterations {
            settings.solver.max_iterations = m;
        }
        if let Some(m) = max_fiber_substeps {
            settings.fiber_substeps.max_count = m;
        }
        if let Some(m) = max_work {
            settings.solver.max_work = m;
        }
        let set = |slot: &mut f64, v: Option<f64>| {
            if let Some(v) = v {
                *slot = v;
            }
        };
        set(&mut settings.solver.relative_tolerance, relative_tolerance);
        set(
            &mut settings.activation.activation_time_constant,
            activation_time_constant,
        );
        set(
            &mut settings.activation.deactivation_time_constant,
            deactivation_time_constant,
        );
        set(&mut settings.fes.threshold_charge, fes_threshold_charge);
        set(&mut settings.fes.saturation_charge, fes_saturation_charge);
        set(&mut settings.fes.frequency_constant, fes_frequency_constant);
        let sim = Core::from_spec(&model.spec(), settings).map_err(raised)?;
        Ok(Simulator {
            sim: Box::new(sim),
            units: model.units(),
            model,
        })
    }

    /// Sets joint angles from a dict joint id → radians (flexion positive), from the next
    /// step on. All are checked before any is set.
    fn set_joint_angles(&mut self, angles: &Bound<'_, PyAny>) -> PyResult<()> {
        let set = joint_values(&self.model.ids.joints, angles, "set_joint_angles")?;
        // Set in turn; on a refusal, the ones set before it go back to their old angles.
        let old: Vec<f64> = set.iter().map(|&(j, _)| self.sim.joint_angle(j)).collect();
        for (k, &(j, a)) in set.iter().enumerate() {
            if let Err(e) = self.sim.set_joint_angle(j, a) {
                for (&(j, _), &was) in set[..k].iter().zip(&old).rev() {
                    let _ = self.sim.set_joint_angle(j, was);
                }
                return Err(named(e, "set_joint_angles", &self.model.ids.joints[j]));
            }
        }
        Ok(())
    }

    /// Drives muscle `muscle` (its element id) by the neural excitation `u` (0…1).
    fn set_excitation(&mut self, muscle: &Bound<'_, PyAny>, u: f64) -> PyResult<()> {
        let e = self.element(muscle, "set_excitation")?;
        let id = &self.model.ids.elements[e];
        self.sim
            .set_excitation(e, u)
            .map_err(|err| named(err, "set_excitation", id))
    }

    /// Drives muscle `muscle` by FES: pulse amplitude (mA), pulse width (µs) and frequency
    /// (Hz), within a stimulator's limits (200 mA, 10 000 µs, 1000 Hz, the pulse no longer
    /// than its period).
    fn set_stimulation(
        &mut self,
        muscle: &Bound<'_, PyAny>,
        amplitude_ma: f64,
        pulse_width_us: f64,
        frequency_hz: f64,
    ) -> PyResult<()> {
        let e = self.element(muscle, "set_stimulation")?;
        let id = &self.model.ids.elements[e];
        self.sim
            .set_stimulation(
                e,
                Stimulation {
                    amplitude: amplitude_ma,
                    pulse_width: pulse_width_us,
                    frequency: frequency_hz,
                },
            )
            .map_err(|err| named(err, "set_stimulation", id))
    }

    /// Sets muscle `muscle`'s activation state (0…1) directly.
    fn set_activation(&mut self, muscle: &Bound<'_, PyAny>, a: f64) -> PyResult<()> {
        let e = self.element(muscle, "set_activation")?;
        let id = &self.model.ids.elements[e];
        self.sim
            .set_activation(e, a)
            .map_err(|err| named(err, "set_activation", id))
    }

    /// Moves held node `node` (its id; one no joint places) to `(x, y)`, m.
    fn set_endpoint_position(&mut self, node: &Bound<'_, PyAny>, x: f64, y: f64) -> PyResult<()> {
        let n = index_of(&self.model.ids.nodes, node, "set_endpoint_position")?;
        let (x, y) = (
            self.units.from_si(Quantity::Length, x),
            self.units.from_si(Quantity::Length, y),
        );
        let id = &self.model.ids.nodes[n];
        self.sim
            .set_endpoint_position(n, x, y)
            .map_err(|err| named(err, "set_endpoint_position", id))
    }

    /// Advances `dt` seconds: activations exactly, then the equilibrium. Raises
    /// `NotConverged` (the state unchanged) if there is none.
    fn step(&mut self, py: Python<'_>, dt: f64) -> PyResult<()> {
        let sim = &mut self.sim;
        py.detach(|| sim.step(dt).map(|_| ())).map_err(raised)
    }

    /// The equilibrium at the current inputs without advancing time (outputs only).
    fn refresh(&mut self) -> PyResult<()> {
        self.sim.refresh().map(|_| ()).map_err(raised)
    }

    /// Back to the state at construction.
    fn reset(&mut self) -> PyResult<()> {
        self.sim.reset().map_err(raised)
    }

    /// The whole state (time, posture, drives, activations, fiber states, equilibrium,
    /// predictor), as the bytes `tendon_save_state` writes: the same state gives the same
    /// bytes.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let mut out = vec![0u8; Core::SNAPSHOT_LEN];
        let n = self.sim.snapshot(&mut out).map_err(raised)?;
        Ok(PyBytes::new(py, &out[..n]))
    }

    /// Restores a state `state()` returned (of this model and settings).
    fn set_state(&mut self, state: &[u8]) -> PyResult<()> {
        self.sim.restore(state).map_err(raised)
    }

    /// Time, s.
    #[getter]
    fn time(&self) -> f64 {
        self.sim.outputs().time.seconds()
    }

    /// Element forces, N (tension positive), in `Model.element_ids` order.
    #[getter]
    fn forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let n = self.model.elements.len();
        self.sim.outputs().solution.force[..n]
            .to_vec()
            .into_pyarray(py)
    }

    /// Element activations (0 for elements that are not muscles).
    #[getter]
    fn activations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let n = self.model.elements.len();
        self.sim.outputs().activation[..n].to_vec().into_pyarray(py)
    }

    /// Joint torques: dict joint id → N·m.
    #[getter]
    fn torques<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (i, id) in self.model.ids.joints.iter().enumerate() {
            let t = self.sim.outputs().joint_torque[i];
            d.set_item(id_object(py, id)?, self.units.to_si(Quantity::Torque, t))?;
        }
        Ok(d)
    }

    /// Node positions, (n × 2) m, rows in `Model.node_ids` order.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let s = &self.sim.outputs().solution;
        let n = self.model.nodes.len();
        let flat: Vec<f64> = (0..n)
            .flat_map(|i| s.positions.node(i))
            .map(|v| self.units.to_si(Quantity::Length, v))
            .collect();
        Array2::from_shape_vec((n, 2), flat)
            .map(|a| a.into_pyarray(py))
            .map_err(value_error)
    }

    /// Newton iterations of the last equilibrium.
    #[getter]
    fn iterations(&self) -> usize {
        self.sim.outputs().solution.iterations
    }

    /// The work budget of every call from now on, in units (a network evaluation, a
    /// tangent factorisation or a fiber sub-step each; at least 1): a step, refresh, reset
    /// or state load that would spend more raises `NotConverged` and changes nothing. What a
    /// stimulator's firmware bounds a period with (docs/firmware.md), to try here.
    #[getter]
    fn max_work(&self) -> u32 {
        self.sim.settings().solver.max_work
    }

    #[setter]
    fn set_max_work(&mut self, units: u32) -> PyResult<()> {
        self.sim.set_max_work(units).map_err(raised)
    }

    /// Units of work the last call spent, all its solves together (at most `max_work`).
    #[getter]
    fn work(&self) -> u32 {
        self.sim.outputs().work
    }

    /// Largest out-of-balance force of the last equilibrium, N.
    #[getter]
    fn residual(&self) -> f64 {
        self.sim.outputs().solution.residual
    }

    fn __repr__(&self) -> String {
        format!("tendon.Simulator(t={} s)", self.time())
    }
}
