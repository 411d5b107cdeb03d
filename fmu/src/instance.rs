//! One FMU instance, independent of the FMI version: the model, the simulator, the
//! variable values, the call-order state machine and logging. The `fmi2`/`fmi3` modules
//! only translate C calls into these methods. Nothing here is global: instances share no
//! state.

use std::path::{Path, PathBuf};

use tendon_core::error::Shown;
use tendon_core::muscle::fes::Stimulation;
use tendon_core::simulator::{FiberDynamics, Simulator, SimulatorSettings};
use tendon_core::spec::Quantity;
use tendon_model::Model;

use crate::variables::{token, variables, Causality, Param, Source, Type, Variable, POSITIVE};

/// Most nodes a packaged model may have.
pub const MAX_NODES: usize = 32;
/// Most elements a packaged model may have.
pub const MAX_ELEMENTS: usize = 64;
/// Most joints a packaged model may have.
pub const MAX_JOINTS: usize = 8;
/// The simulator an instance runs.
pub type Sim = Simulator<f64, MAX_NODES, MAX_ELEMENTS, MAX_JOINTS>;

/// FMI status, in both versions' order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    /// The call succeeded.
    Ok = 0,
    /// Succeeded, with something logged.
    Warning = 1,
    /// Refused without harm (a step without an equilibrium): the state is kept.
    Discard = 2,
    /// Refused: the instance enters its error phase.
    Error = 3,
    /// Not used (nothing is shared between instances).
    Fatal = 4,
}

/// A refused call: its status and the logged reason.
#[derive(Clone, Debug, PartialEq)]
pub struct Fail {
    /// The status the call returns.
    pub status: Status,
    /// Why, for the log.
    pub message: String,
}

/// An input that is part of a muscle's drive, handed to the simulator as one with the rest
/// of that drive.
fn is_drive(s: Source) -> bool {
    matches!(
        s,
        Source::Excitation(_)
            | Source::UseFes(_)
            | Source::StimAmplitude(_)
            | Source::StimPulseWidth(_)
            | Source::StimFrequency(_)
    )
}

/// A refusal that leaves the instance as it was and lets the importer go on.
fn discard(message: impl Into<String>) -> Fail {
    Fail {
        status: Status::Discard,
        message: message.into(),
    }
}

fn error(message: impl Into<String>) -> Fail {
    Fail {
        status: Status::Error,
        message: message.into(),
    }
}

/// Where in its life the instance is (FMI 2 co-simulation state machine; FMI 3 maps onto it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// After Instantiate or Reset.
    Instantiated,
    /// Between Enter- and ExitInitializationMode.
    Initialization,
    /// Stepping (FMI 2 stepComplete, FMI 3 Step mode).
    StepComplete,
    /// After Terminate.
    Terminated,
    /// After an Error: only Reset, SetFMUState and FreeInstance are accepted.
    Error,
}

/// The calls whose order the FMI state machines restrict.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Call {
    /// FMI 2 `SetupExperiment`.
    SetupExperiment,
    /// `EnterInitializationMode`.
    EnterInitializationMode,
    /// `ExitInitializationMode`.
    ExitInitializationMode,
    /// `Terminate`.
    Terminate,
    /// Set a Real, Integer or Boolean value.
    Set,
    /// Set a String value (the model file).
    SetString,
    /// Get a Real, Integer or Boolean value.
    Get,
    /// Get a String value.
    GetString,
    /// `DoStep`.
    DoStep,
}

/// Which call is allowed in which phase: the co-simulation state machines of FMI 2.0
/// (§4.2.4) and FMI 3.0 (§4.2.3) over the phases both have, in one table. Reset,
/// FreeInstance and the FMU-state calls are allowed in every phase and are not listed.
pub const ALLOWED: [(Call, &[Phase]); 9] = {
    use Phase::*;
    [
        (Call::SetupExperiment, &[Instantiated]),
        (Call::EnterInitializationMode, &[Instantiated]),
        (Call::ExitInitializationMode, &[Initialization]),
        (Call::Terminate, &[Initialization, StepComplete]),
        (Call::Set, &[Instantiated, Initialization, StepComplete]),
        (Call::SetString, &[Instantiated, Initialization]),
        (
            Call::Get,
            &[Instantiated, Initialization, StepComplete, Terminated],
        ),
        (
            Call::GetString,
            &[Instantiated, Initialization, StepComplete, Terminated],
        ),
        (Call::DoStep, &[StepComplete]),
    ]
};

/// The phases [`ALLOWED`] lists for `call`.
fn allowed(call: Call) -> &'static [Phase] {
    ALLOWED
        .iter()
        .find(|(c, _)| *c == call)
        .map_or(&[], |(_, phases)| phases)
}

/// The log categories (name, description), as modelDescription.xml lists them.
pub const LOG_CATEGORIES: [(&str, &str); 5] = [
    ("logStatusError", "Calls that return Error, with the reason"),
    (
        "logStatusDiscard",
        "Steps that return Discard (no equilibrium), with the reason",
    ),
    ("logStatusWarning", "Calls that return Warning"),
    ("logCalls", "Every call into the FMU"),
    (
        "logSolver",
        "Equilibrium iterations and residual of every step",
    ),
];

/// The importer's logger, wrapped: status, category, message.
pub type LogFn = Box<dyn Fn(Status, &str, &str)>;

/// What get/set FMU state keeps.
#[derive(Clone)]
pub struct Snapshot {
    values: Vec<f64>,
    model_file: String,
    phase: Phase,
    sim: Option<Box<Sim>>,
    dirty: bool,
    rebuild: bool,
    start_time: f64,
}

/// One FMU instance: its variables and their values, its phase, its simulator.
pub struct Instance {
    /// The instance name the importer gave.
    pub name: String,
    resources: PathBuf,
    base: Model,
    vars: Vec<Variable>,
    values: Vec<f64>,
    model_file: String,
    sim: Option<Box<Sim>>,
    /// Parameters changed since the simulator was built.
    rebuild: bool,
    /// Inputs changed since the outputs were computed.
    dirty: bool,
    /// A muscle's drive inputs (excitation, FES on/off and settings) changed since they
    /// were handed to the simulator: they are one setting together (a pulse no longer than
    /// its period), so they are handed over, and checked, at the next step.
    drives_pending: bool,
    /// Where the instance is in the FMI state machine.
    pub phase: Phase,
    start_time: f64,
    logger: Option<LogFn>,
    debug: [bool; LOG_CATEGORIES.len()],
}

/// Which files the `model` parameter may name: a `.toml` file, relative to the FMU's
/// resources folder (without `..`) or absolute; then, as every model file, a regular text
/// file of at most `tendon_model::MAX_FILE_BYTES` ([`read_model`]). Anything else is
/// refused before it is opened, so the parameter cannot make the FMU read, or write into
/// the importer's log, a file that is not a model (`/etc/shadow`, `/proc/self/environ`).
fn model_parameter_path(resources: &Path, value: &str) -> Result<PathBuf, Fail> {
    let p = Path::new(value);
    if p.extension().and_then(|e| e.to_str()) != Some("toml") {
        return Err(error("the model parameter must name a model file ending in .toml (in the FMU's resources folder, or an absolute path)".to_string()));
    }
    if p.is_absolute() {
        return Ok(p.to_path_buf());
    }
    if p.components().any(|c| {
        !matches!(
            c,
            std::path::Component::Normal(_) | std::path::Component::CurDir
        )
    }) {
        return Err(error(
            "a relative model parameter names a file inside the FMU's resources folder (no ..)"
                .to_string(),
        ));
    }
    Ok(resources.join(p))
}

fn read_model(path: &Path) -> Result<Model, Fail> {
    Model::from_file(path, MAX_NODES, MAX_ELEMENTS)
        .map_err(|e| error(format!("model file refused: {e}")))
}

impl Instance {
    /// A new instance reading `resources/model.toml`; `expected_token` is the importer's
    /// GUID / instantiation token, which must match the packaged model's.
    pub fn new(
        name: &str,
        resources: PathBuf,
        expected_token: Option<&str>,
        logger: Option<LogFn>,
        logging_on: bool,
    ) -> Result<Self, Fail> {
        let base = read_model(&resources.join("model.toml"))?;
        if base.joints.len() > MAX_JOINTS {
            return Err(error(format!(
                "model has {} joints; this FMU supports {MAX_JOINTS}",
                base.joints.len()
            )));
        }
        let vars = variables(&base);
        let own = token(&vars);
        if let Some(t) = expected_token {
            if t != own {
                return Err(error(format!(
                    "instantiation token {t} does not match this FMU's model ({own})"
                )));
            }
        }
        let values = vars.iter().map(|v| v.start).collect();
        Ok(Instance {
            name: name.to_string(),
            resources,
            base,
            vars,
            values,
            model_file: "model.toml".into(),
            sim: None,
            rebuild: true,
            dirty: true,
            drives_pending: false,
            phase: Phase::Instantiated,
            start_time: 0.0,
            logger,
            debug: [logging_on; LOG_CATEGORIES.len()],
        })
    }

    /// The variable table (value reference = index).
    pub fn variables(&self) -> &[Variable] {
        &self.vars
    }

    /// Logs `message`: statuses other than OK always reach the importer's logger; the
    /// `logCalls`/`logSolver` categories only when debug logging enables them.
    pub fn log(&self, status: Status, category: &str, message: &str) {
        if let (true, Some(l)) = (self.logs(status, category), &self.logger) {
            l(status, category, message);
        }
    }

    /// Whether a message of `status` in `category` would reach the importer (so that a
    /// message nobody reads is never formatted).
    pub fn logs(&self, status: Status, category: &str) -> bool {
        if self.logger.is_none() || (status == Status::Ok && !self.debug.contains(&true)) {
            return false;
        }
        let idx = LOG_CATEGORIES.iter().position(|(c, _)| *c == category);
        status != Status::Ok || idx.is_some_and(|i| self.debug[i])
    }

    /// Turns categories on or off; an empty list means all. Unknown names are an error.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Result<(), Fail> {
        if categories.is_empty() {
            self.debug = [on; LOG_CATEGORIES.len()];
            return Ok(());
        }
        // Unknown names are skipped with a Warning (the call is legal and the known ones
        // take effect), so a typo does not stop the simulation.
        let mut unknown = Vec::new();
        for c in categories {
            match LOG_CATEGORIES.iter().position(|(n, _)| n == c) {
                Some(i) => self.debug[i] = on,
                None => unknown.push(format!("{c:?}")),
            }
        }
        if unknown.is_empty() {
            return Ok(());
        }
        Err(Fail {
            status: Status::Warning,
            message: format!(
                "unknown log categor{} {} skipped (known: {})",
                if unknown.len() == 1 { "y" } else { "ies" },
                unknown.join(", "),
                LOG_CATEGORIES.map(|c| c.0).join(", ")
            ),
        })
    }

    /// Fails with the call-order error unless [`ALLOWED`] lets `call` run in this phase.
    pub fn require_phase(&self, call: Call) -> Result<(), Fail> {
        if allowed(call).contains(&self.phase) {
            return Ok(());
        }
        let hint = if self.phase == Phase::Error {
            "; after an error only Reset, SetFMUState or FreeInstance are allowed"
        } else {
            ""
        };
        Err(error(format!(
            "{call:?} is not allowed in phase {:?}{hint}",
            self.phase
        )))
    }

    fn var(&self, vr: u32) -> Result<&Variable, Fail> {
        self.vars.get(vr as usize).ok_or_else(|| {
            error(format!(
                "value reference {vr} does not exist (this FMU has 0…{})",
                self.vars.len() - 1
            ))
        })
    }

    /// FMI 2 `SetupExperiment`: the start time (tolerance and stop time are not used: the
    /// step is exact in the activation and the equilibrium is solved to its own tolerance).
    pub fn setup_experiment(&mut self, start_time: f64) -> Result<(), Fail> {
        self.require_phase(Call::SetupExperiment)?;
        if !start_time.is_finite() {
            return Err(error(format!(
                "start time {} is not finite",
                Shown(start_time)
            )));
        }
        self.start_time = start_time;
        Ok(())
    }

    /// `EnterInitializationMode` at `start_time`: builds the simulator from the parameters.
    pub fn enter_initialization(&mut self, start_time: f64) -> Result<(), Fail> {
        self.require_phase(Call::EnterInitializationMode)?;
        if !start_time.is_finite() {
            return Err(error(format!(
                "start time {} is not finite",
                Shown(start_time)
            )));
        }
        self.start_time = start_time;
        self.phase = Phase::Initialization;
        Ok(())
    }

    /// `ExitInitializationMode`: parameters are fixed from here on.
    pub fn exit_initialization(&mut self) -> Result<(), Fail> {
        self.require_phase(Call::ExitInitializationMode)?;
        self.fresh()?;
        self.phase = Phase::StepComplete;
        Ok(())
    }

    /// `Terminate`.
    pub fn terminate(&mut self) -> Result<(), Fail> {
        self.require_phase(Call::Terminate)?;
        self.phase = Phase::Terminated;
        Ok(())
    }

    /// Back to the state right after instantiation (start values, no simulator).
    pub fn reset(&mut self) {
        self.values = self.vars.iter().map(|v| v.start).collect();
        self.model_file = "model.toml".into();
        self.sim = None;
        self.rebuild = true;
        self.dirty = true;
        self.start_time = 0.0;
        self.phase = Phase::Instantiated;
    }

    /// The model with the parameters applied.
    fn parametrised_model(&self) -> Result<Model, Fail> {
        let mut m = if self.model_file == "model.toml" {
            self.base.clone()
        } else {
            let path = model_parameter_path(&self.resources, &self.model_file)?;
            let m = read_model(&path)?;
            if variables(&m)
                .iter()
                .map(|v| &v.name)
                .ne(self.vars.iter().map(|v| &v.name))
            {
                return Err(error(format!("model file {} has other nodes, elements or joints than the packaged model; build an FMU for it with `cargo xtask fmu --model`", path.display())));
            }
            m
        };
        let units = m.units();
        for (v, value) in self.vars.iter().zip(&self.values) {
            let Source::Param(p) = v.source else { continue };
            let x = *value;
            match p {
                Param::Law(e, q) => {
                    m.elements[e]
                        .law
                        .set_parameter(q, units.from_si(q.quantity(), x));
                }
                Param::MaxIterations => m.solver.max_iterations = x as usize,
                Param::RelativeTolerance => m.solver.relative_tolerance = Some(x),
                _ => {}
            }
        }
        Ok(m)
    }

    fn param(&self, p: Param) -> f64 {
        self.vars
            .iter()
            .zip(&self.values)
            .find(|(v, _)| v.source == Source::Param(p))
            .map_or(0.0, |(_, x)| *x)
    }

    fn build(&self) -> Result<Box<Sim>, Fail> {
        let m = self.parametrised_model()?;
        let (net, joints) = m
            .build::<f64, MAX_NODES, MAX_ELEMENTS>()
            .map_err(|e| error(format!("parameters make an invalid model: {e}")))?;
        let mut settings = SimulatorSettings::<f64> {
            solver: m.solver.settings(),
            ..SimulatorSettings::default()
        };
        settings.activation.activation_time_constant = self.param(Param::ActivationTimeConstant);
        settings.activation.deactivation_time_constant =
            self.param(Param::DeactivationTimeConstant);
        settings.fes.set_charges_si(
            self.param(Param::FesThresholdCharge),
            self.param(Param::FesSaturationCharge),
        );
        settings.fes.frequency_constant = self.param(Param::FesFrequencyConstant);
        settings.fiber_substeps.max_count = self.param(Param::MaxFiberSubsteps) as u32;
        settings.fiber_dynamics = if self.param(Param::ForceVelocity) != 0.0 {
            FiberDynamics::ForceVelocity
        } else {
            FiberDynamics::Quasistatic
        };
        let mut sim = Box::new(
            Sim::new(net, &joints, settings)
                .map_err(|e| error(format!("no initial equilibrium: {e}")))?,
        );
        for v in &self.vars {
            if v.causality == Causality::Input {
                self.push_input(&mut sim, v.vr, v.source)?;
            }
        }
        sim.refresh()
            .map_err(|e| error(format!("no initial equilibrium at the start inputs: {e}")))?;
        Ok(sim)
    }

    fn value_of(&self, s: Source) -> f64 {
        self.vars
            .iter()
            .zip(&self.values)
            .find(|(v, _)| v.source == s)
            .map_or(0.0, |(_, x)| *x)
    }

    /// Hands the input `vr` (whose source is `s`) to the simulator, with the inputs it is
    /// set together with (an endpoint's other axis, a muscle's FES settings).
    fn push_input(&self, sim: &mut Sim, vr: u32, s: Source) -> Result<(), Fail> {
        let units = self.base.units();
        let length = |n, axis| {
            units.from_si(
                Quantity::Length,
                self.value_of(Source::EndpointPosition(n, axis)),
            )
        };
        let r = match s {
            Source::JointAngle(j) => sim.set_joint_angle(j, self.values[vr as usize]),
            Source::EndpointPosition(n, _) => {
                sim.set_endpoint_position(n, length(n, 0), length(n, 1))
            }
            Source::Excitation(e)
            | Source::UseFes(e)
            | Source::StimAmplitude(e)
            | Source::StimPulseWidth(e)
            | Source::StimFrequency(e) => {
                if self.value_of(Source::UseFes(e)) != 0.0 {
                    sim.set_stimulation(
                        e,
                        Stimulation::from_si(
                            self.value_of(Source::StimAmplitude(e)),
                            self.value_of(Source::StimPulseWidth(e)),
                            self.value_of(Source::StimFrequency(e)),
                        ),
                    )
                } else {
                    sim.set_excitation(e, self.value_of(Source::Excitation(e)))
                }
            }
            _ => Ok(()),
        };
        r.map_err(|e| {
            let name = &self.vars[vr as usize].name;
            if is_drive(s) {
                let muscle = name.strip_suffix(".excitation").unwrap_or(name);
                discard(format!("{muscle}'s excitation and FES inputs refused: {e}"))
            } else {
                discard(format!(
                    "{name} = {} refused: {e}",
                    Shown(self.values[vr as usize])
                ))
            }
        })
    }

    /// Hands every muscle's drive inputs to the simulator if any changed: Discard when the
    /// model refuses a muscle's combination (the step is not taken, the values stay set
    /// for the importer to correct).
    fn push_drives(&mut self) -> Result<(), Fail> {
        if !self.drives_pending {
            return Ok(());
        }
        let Some(mut sim) = self.sim.take() else {
            return Ok(());
        };
        let mut result = Ok(());
        for v in self
            .vars
            .iter()
            .filter(|v| matches!(v.source, Source::Excitation(_)))
        {
            result = self.push_input(&mut sim, v.vr, v.source);
            if result.is_err() {
                break;
            }
        }
        self.sim = Some(sim);
        result?;
        self.drives_pending = false;
        Ok(())
    }

    /// Builds the simulator if parameters changed and re-solves if inputs changed.
    fn fresh(&mut self) -> Result<(), Fail> {
        if self.rebuild || self.sim.is_none() {
            self.sim = Some(self.build()?);
            self.rebuild = false;
            self.dirty = false;
        }
        if self.dirty {
            let sim = self.sim.as_mut().ok_or_else(|| error("no simulator"))?;
            sim.refresh().map_err(|e| Fail {
                status: Status::Discard,
                message: format!("at the new inputs: {e}"),
            })?;
            self.dirty = false;
        }
        Ok(())
    }

    /// Sets numeric values (Real/Integer/Boolean as f64). All values are checked before
    /// any is taken; a refused call changes nothing.
    pub fn set(&mut self, ty: Type, vrs: &[u32], values: &[f64]) -> Result<(), Fail> {
        self.require_phase(Call::Set)?;
        for (vr, x) in vrs.iter().zip(values) {
            let v = self.var(*vr)?;
            if v.ty != ty {
                return Err(error(format!("{} is {:?}, not {ty:?}", v.name, v.ty)));
            }
            match v.causality {
                Causality::Input => {}
                Causality::Parameter if self.phase != Phase::StepComplete => {}
                Causality::Parameter => {
                    return Err(error(format!(
                        "{} is a fixed parameter: set it before ExitInitializationMode",
                        v.name
                    )))
                }
                _ => {
                    return Err(error(format!(
                        "{} is an {:?} and cannot be set",
                        v.name, v.causality
                    )))
                }
            }
            // A legal call with a value the model refuses: Discard, the instance as it
            // was, and the importer may go on (FMI 2.0 §2.1.3 allows it for Set*, FMI 3.0
            // §2.2.4 names min/max violations as Discard's use).
            if !x.is_finite() {
                return Err(discard(format!(
                    "{} = {} is not a finite number",
                    v.name,
                    Shown(*x)
                )));
            }
            // The declared range is the enforced one; a positive minimum reads as such.
            if v.min.is_some_and(|m| *x < m) || v.max.is_some_and(|m| *x > m) {
                return Err(discard(if v.min == Some(POSITIVE) && v.max.is_none() {
                    format!("{} = {} must be positive", v.name, Shown(*x))
                } else {
                    format!(
                        "{} = {} is outside [{}, {}]",
                        v.name,
                        Shown(*x),
                        Shown(v.min.unwrap_or(f64::NEG_INFINITY)),
                        Shown(v.max.unwrap_or(f64::INFINITY))
                    )
                }));
            }
        }
        // Values equal to the current ones change nothing (importers set every input
        // before every step): the outputs stay those of the last step.
        if vrs
            .iter()
            .zip(values)
            .all(|(vr, x)| self.values[*vr as usize].to_bits() == x.to_bits())
        {
            return Ok(());
        }
        crate::ffi::scratch(vrs.len(), |before| self.take(vrs, values, before))
    }

    /// [`Instance::set`] once the values are checked: stores them and hands the inputs to
    /// the simulator; `before` (as long as `vrs`) keeps the values they replace, to put back
    /// if the simulator refuses one.
    fn take(&mut self, vrs: &[u32], values: &[f64], before: &mut [f64]) -> Result<(), Fail> {
        for ((vr, x), b) in vrs.iter().zip(values).zip(before.iter_mut()) {
            *b = self.values[*vr as usize];
            self.values[*vr as usize] = *x;
        }
        // Inputs go to a built simulator at once (it validates them against the model,
        // e.g. an FES setting); parameters wait for the next build.
        let mut params = false;
        if let Some(mut sim) = self.sim.take() {
            for (k, vr) in vrs.iter().enumerate() {
                let v = &self.vars[*vr as usize];
                match v.causality {
                    Causality::Input if is_drive(v.source) => self.drives_pending = true,
                    Causality::Input => {
                        if let Err(f) = self.push_input(&mut sim, *vr, v.source) {
                            // Back to the values before this call, in the simulator too:
                            // each was accepted before, so it is again (no copy of the
                            // simulator is kept for this).
                            for (vr, x) in vrs.iter().zip(before.iter()).rev() {
                                self.values[*vr as usize] = *x;
                            }
                            for vr in &vrs[..k] {
                                let source = self.vars[*vr as usize].source;
                                if !is_drive(source) {
                                    let _ = self.push_input(&mut sim, *vr, source);
                                }
                            }
                            self.sim = Some(sim);
                            return Err(f);
                        }
                    }
                    _ => params = true,
                }
            }
            self.sim = Some(sim);
        } else {
            params = vrs
                .iter()
                .any(|vr| self.vars[*vr as usize].causality == Causality::Parameter);
        }
        self.rebuild |= params;
        self.dirty = true;
        Ok(())
    }

    /// Sets String values (the model file; the simulator is rebuilt on the next need).
    pub fn set_string(&mut self, vrs: &[u32], values: &[String]) -> Result<(), Fail> {
        self.require_phase(Call::SetString)?;
        for (vr, s) in vrs.iter().zip(values) {
            let v = self.var(*vr)?;
            if v.source != Source::ModelFile {
                return Err(error(format!("{} is not a String variable", v.name)));
            }
            if s.is_empty() {
                return Err(error("model must name a model file"));
            }
        }
        if let Some(s) = values.last() {
            self.model_file = s.clone();
            self.rebuild = true;
        }
        Ok(())
    }

    /// The String value of `vr` (the model file).
    pub fn get_string(&self, vr: u32) -> Result<String, Fail> {
        self.require_phase(Call::GetString)?;
        let v = self.var(vr)?;
        if v.source != Source::ModelFile {
            return Err(error(format!("{} is not a String variable", v.name)));
        }
        Ok(self.model_file.clone())
    }

    /// Reads numeric values (as f64). Outputs are computed from the current inputs first.
    pub fn get(&mut self, ty: Type, vrs: &[u32], out: &mut [f64]) -> Result<(), Fail> {
        self.require_phase(Call::Get)?;
        let mut solved = false;
        for (vr, slot) in vrs.iter().zip(out.iter_mut()) {
            let v = self.var(*vr)?;
            if v.ty != ty {
                return Err(error(format!("{} is {:?}, not {ty:?}", v.name, v.ty)));
            }
            let source = v.source;
            *slot = match v.causality {
                Causality::Input | Causality::Parameter => self.values[*vr as usize],
                _ => {
                    if !solved {
                        if self.phase == Phase::Instantiated {
                            return Err(error(
                                "outputs are computed from EnterInitializationMode on",
                            ));
                        }
                        self.fresh()?;
                        solved = true;
                    }
                    self.output(source)?
                }
            };
        }
        Ok(())
    }

    /// The output `source` of the simulator as it stands, in SI units.
    fn output(&self, source: Source) -> Result<f64, Fail> {
        let sim = self.sim.as_deref().ok_or_else(|| error("no simulator"))?;
        let o = sim.outputs();
        let units = self.base.units();
        // `+ 0.0`: a zero reads as 0, not −0.
        Ok(0.0
            + match source {
                Source::Time => self.start_time + o.time.seconds(),
                Source::JointTorque(j) => units.to_si(Quantity::Torque, o.joint_torque[j]),
                Source::EndpointForce(n, axis) => {
                    sim.endpoint_force(n).map(|f| f[axis]).unwrap_or(0.0)
                }
                Source::ElementForce(e) => o.solution.force[e],
                Source::ElementSlack(e) => o.solution.slack[e] as u8 as f64,
                Source::FiberLength(e) => units.to_si(Quantity::Length, o.solution.fiber_length[e]),
                Source::Activation(e) => o.activation[e],
                Source::SolverIterations => o.solution.iterations as f64,
                Source::SolverConverged => o.solution.converged as u8 as f64,
                Source::SolverResidual => o.solution.residual,
                _ => 0.0,
            })
    }

    /// The current simulation time (the start time plus the simulator's).
    pub fn time(&self) -> f64 {
        self.start_time
            + self
                .sim
                .as_ref()
                .map_or(0.0, |s| s.outputs().time.seconds())
    }

    /// One communication step from `current` over `h`.
    pub fn do_step(&mut self, current: f64, h: f64) -> Result<(), Fail> {
        self.require_phase(Call::DoStep)?;
        if !h.is_finite() || h <= 0.0 {
            return Err(error(format!(
                "communication step size {} must be positive and finite",
                Shown(h)
            )));
        }
        let now = self.time();
        if !current.is_finite() || (current - now).abs() > 1e-9 * now.abs().max(1.0) {
            return Err(error(format!(
                "DoStep at time {}, but the FMU is at time {}",
                Shown(current),
                Shown(now)
            )));
        }
        // The step starts from the state the last step ended in and ends at the inputs
        // set since: no equilibrium at the new inputs is needed first. Before the first
        // step the inputs set the initial state, so that one is solved.
        if self.rebuild || !self.sim.as_ref().is_some_and(|s| s.has_stepped()) {
            self.fresh()?;
        }
        self.push_drives()?;
        let sim = self.sim.as_mut().ok_or_else(|| error("no simulator"))?;
        match sim.step(h) {
            Ok(o) => {
                let (t, iterations, residual) =
                    (o.time.seconds(), o.solution.iterations, o.solution.residual);
                self.dirty = false;
                if self.logs(Status::Ok, "logSolver") {
                    let msg = format!(
                        "t = {}: equilibrium in {iterations} iterations, residual {} N",
                        Shown(self.start_time + t),
                        Shown(residual)
                    );
                    self.log(Status::Ok, "logSolver", &msg);
                }
                Ok(())
            }
            Err(
                e @ (tendon_core::Error::NotConverged { .. }
                | tendon_core::Error::StrutInverted { .. }
                | tendon_core::Error::MuscleWithoutEquilibrium { .. }),
            ) => Err(Fail {
                status: Status::Discard,
                message: format!(
                    "step {} → {}: {e}; the state is kept at {}, retry with a smaller step or other inputs",
                    Shown(current),
                    Shown(current + h),
                    Shown(now)
                ),
            }),
            Err(e) => Err(error(format!("step refused: {e}"))),
        }
    }

    /// `GetFMUState`: everything the instance would need to come back here.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            values: self.values.clone(),
            model_file: self.model_file.clone(),
            phase: self.phase,
            sim: self.sim.clone(),
            dirty: self.dirty,
            rebuild: self.rebuild,
            start_time: self.start_time,
        }
    }

    /// `SetFMUState`: back to a snapshot.
    pub fn restore(&mut self, s: &Snapshot) {
        self.values = s.values.clone();
        self.model_file = s.model_file.clone();
        self.phase = s.phase;
        self.sim = s.sim.clone();
        self.dirty = s.dirty;
        self.rebuild = s.rebuild;
        // Handing the stored drives over again changes nothing if they were already.
        self.drives_pending = true;
        self.start_time = s.start_time;
    }

    /// Bytes of a snapshot: the FMU's header and variable values (little-endian `f64`s),
    /// the simulator's own versioned snapshot (`Simulator::snapshot`), the model file name.
    pub fn serialize(&self, s: &Snapshot) -> Vec<u8> {
        let mut f: Vec<f64> = vec![
            SERIAL_MAGIC,
            self.vars.len() as f64,
            phase_code(s.phase),
            s.start_time,
            s.dirty as u8 as f64,
            s.rebuild as u8 as f64,
        ];
        f.extend(&s.values);
        f.push(if s.sim.is_some() { 1.0 } else { 0.0 });
        let mut bytes: Vec<u8> = f.iter().flat_map(|x| x.to_le_bytes()).collect();
        if let Some(sim) = &s.sim {
            let mut saved = vec![0u8; Sim::SNAPSHOT_LEN];
            let _ = sim.snapshot(&mut saved);
            bytes.extend(saved);
        }
        bytes.extend(s.model_file.as_bytes());
        bytes
    }

    /// `DeSerializeFMUState`: a snapshot from [`Instance::serialize`]'s bytes, checked against this FMU.
    pub fn deserialize(&self, bytes: &[u8]) -> Result<Snapshot, Fail> {
        let n = self.vars.len();
        let head = 6 + n + 1;
        if bytes.len() < head * 8 {
            return Err(error(format!(
                "serialized state has {} bytes; at least {} expected",
                bytes.len(),
                head * 8
            )));
        }
        let num = |i: usize| {
            let mut b = [0u8; 8];
            b.copy_from_slice(&bytes[8 * i..8 * i + 8]);
            f64::from_le_bytes(b)
        };
        if num(0) != SERIAL_MAGIC || num(1) != n as f64 {
            return Err(error("serialized state is not from this FMU"));
        }
        let phase =
            code_phase(num(2)).ok_or_else(|| error("serialized state has an invalid phase"))?;
        let values: Vec<f64> = (6..6 + n).map(num).collect();
        let has_sim = num(6 + n) == 1.0;
        let end = head * 8 + if has_sim { Sim::SNAPSHOT_LEN } else { 0 };
        if bytes.len() < end {
            return Err(error("serialized state is truncated"));
        }
        let model_file = String::from_utf8(bytes[end..].to_vec())
            .map_err(|_| error("serialized model file name is not UTF-8"))?;
        let sim = if has_sim {
            let saved = &bytes[head * 8..end];
            let scratch = Instance {
                values: values.clone(),
                model_file: model_file.clone(),
                ..self.shallow()
            };
            let mut sim = scratch.build()?;
            sim.restore(saved)
                .map_err(|e| error(format!("serialized simulator state refused: {e}")))?;
            Some(sim)
        } else {
            None
        };
        Ok(Snapshot {
            values,
            model_file,
            phase,
            sim,
            dirty: num(4) != 0.0,
            rebuild: num(5) != 0.0,
            start_time: num(3),
        })
    }

    /// A copy without logger and simulator, to build a simulator from other values.
    fn shallow(&self) -> Instance {
        Instance {
            name: self.name.clone(),
            resources: self.resources.clone(),
            base: self.base.clone(),
            vars: self.vars.clone(),
            values: self.values.clone(),
            model_file: self.model_file.clone(),
            sim: None,
            rebuild: true,
            dirty: true,
            drives_pending: false,
            phase: self.phase,
            start_time: self.start_time,
            logger: None,
            debug: self.debug,
        }
    }
}

/// First value of a serialized FMU state, as a format check (7 464 110.2 before the
/// simulator's part became its versioned snapshot).
const SERIAL_MAGIC: f64 = 7_464_110.3;

fn phase_code(p: Phase) -> f64 {
    match p {
        Phase::Instantiated => 0.0,
        Phase::Initialization => 1.0,
        Phase::StepComplete => 2.0,
        Phase::Terminated => 3.0,
        Phase::Error => 4.0,
    }
}

fn code_phase(c: f64) -> Option<Phase> {
    Some(match c as i64 {
        0 => Phase::Instantiated,
        1 => Phase::Initialization,
        2 => Phase::StepComplete,
        3 => Phase::Terminated,
        4 => Phase::Error,
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_call_is_in_the_phase_table_once() {
        use Call::*;
        for call in [
            SetupExperiment,
            EnterInitializationMode,
            ExitInitializationMode,
            Terminate,
            Set,
            SetString,
            Get,
            GetString,
            DoStep,
        ] {
            let rows = ALLOWED.iter().filter(|(c, _)| *c == call).count();
            assert_eq!(rows, 1, "{call:?}");
            // After an error only Reset and SetFMUState (not in the table) lead out.
            assert!(!allowed(call).contains(&Phase::Error), "{call:?}");
        }
        assert_eq!(allowed(DoStep), &[Phase::StepComplete]);
    }
}
