//! The FMU's variables, derived from a model file: one table that both the runtime (value
//! references → simulator inputs/outputs) and the modelDescription.xml generator use, so the
//! two cannot disagree.
//!
//! All values are SI (m, rad, N, N·m, A, s, Hz); angles display in degrees, FES amplitude in
//! mA and pulse width in µs. A model without `[units] length` is taken to be in metres.

use crate::instance::{MAX_ELEMENTS, MAX_NODES};
use tendon_core::muscle::activation::TIME_CONSTANT_RANGE;
use tendon_core::muscle::fes::{FesModel, FREQUENCY_CONSTANT_RANGE};
use tendon_core::spec::{Law, Parameter, Quantity, Units};
use tendon_model::{Id, Model};

/// The minimum of a quantity that must be positive: the smallest positive `f64`, so the
/// declared range (modelDescription.xml) is the range the runtime enforces.
pub const POSITIVE: f64 = f64::MIN_POSITIVE;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
/// A variable's FMI type.
pub enum Type {
    /// Real (FMI 3 Float64).
    Real,
    /// Integer (FMI 3 Int32).
    Integer,
    /// Boolean.
    Boolean,
    /// String.
    String,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
/// A variable's causality.
pub enum Causality {
    /// The time.
    Independent,
    /// Fixed after initialisation.
    Parameter,
    /// Set by the importer, held over a step.
    Input,
    /// Computed.
    Output,
}

/// What a value reference stands for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Source {
    /// The time.
    Time,
    /// Joint `.0`'s angle.
    JointAngle(usize),
    /// Position of a held node not placed by a joint (`[node, axis]`).
    EndpointPosition(usize, usize),
    /// Muscle `.0`'s excitation.
    Excitation(usize),
    /// Whether muscle `.0` is driven by FES.
    UseFes(usize),
    /// Muscle `.0`'s FES pulse amplitude.
    StimAmplitude(usize),
    /// Muscle `.0`'s FES pulse width.
    StimPulseWidth(usize),
    /// Muscle `.0`'s FES pulse frequency.
    StimFrequency(usize),
    /// Joint `.0`'s torque.
    JointTorque(usize),
    /// The force on held node `.0` along axis `.1`.
    EndpointForce(usize, usize),
    /// Element `.0`'s force.
    ElementForce(usize),
    /// Whether tendon `.0` is slack.
    ElementSlack(usize),
    /// Muscle `.0`'s fiber length.
    FiberLength(usize),
    /// Muscle `.0`'s activation.
    Activation(usize),
    /// The last equilibrium's Newton iterations.
    SolverIterations,
    /// Whether the last equilibrium converged.
    SolverConverged,
    /// The last equilibrium's residual.
    SolverResidual,
    /// A parameter applied when the simulator is built.
    Param(Param),
    /// The model file parameter.
    ModelFile,
}

#[derive(Clone, Copy, Debug, PartialEq)]
/// A parameter, applied when the simulator is built.
pub enum Param {
    /// A parameter of element `.0`'s law.
    Law(usize, Parameter),
    /// Activation time constant.
    ActivationTimeConstant,
    /// Deactivation time constant.
    DeactivationTimeConstant,
    /// FES recruitment threshold charge.
    FesThresholdCharge,
    /// FES saturation charge.
    FesSaturationCharge,
    /// FES force–frequency constant.
    FesFrequencyConstant,
    /// Fibers with force–velocity, or quasistatic.
    ForceVelocity,
    /// Equilibrium solves at most per step (fiber sub-steps).
    MaxFiberSubsteps,
    /// Newton iterations at most.
    MaxIterations,
    /// The solver's relative tolerance.
    RelativeTolerance,
}

#[derive(Clone, Debug, PartialEq)]
/// One row of the variable table.
pub struct Variable {
    /// Value reference (its index).
    pub vr: u32,
    /// Structured name.
    pub name: String,
    /// Description for modelDescription.xml.
    pub description: String,
    /// FMI type.
    pub ty: Type,
    /// Causality.
    pub causality: Causality,
    /// What it stands for.
    pub source: Source,
    /// Start value (Reals, Integers and Booleans as f64; Strings have `start_text`).
    pub start: f64,
    /// Start value of a String.
    pub start_text: String,
    /// SI unit.
    pub unit: Option<&'static str>,
    /// Display unit.
    pub display_unit: Option<&'static str>,
    /// Smallest allowed value (declared and enforced).
    pub min: Option<f64>,
    /// Largest allowed value (declared and enforced).
    pub max: Option<f64>,
}

impl Variable {
    /// Declares (and enforces) `[min, max]`: the core's physical limits of the value.
    fn within(&mut self, [min, max]: [f64; 2]) {
        (self.min, self.max) = (Some(min), Some(max));
    }
}

/// A name part: the id itself if it is an identifier, else quoted (FMI structured names).
pub fn name_part(id: &Id) -> String {
    let s = match id {
        Id::Int(i) => i.to_string(),
        Id::Str(s) => s.clone(),
    };
    let ident = s
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if ident {
        s
    } else {
        format!("'{}'", s.replace('\\', "\\\\").replace('\'', "\\'"))
    }
}

struct Table {
    vars: Vec<Variable>,
}

impl Table {
    #[allow(clippy::too_many_arguments)]
    fn add(
        &mut self,
        name: String,
        description: &str,
        ty: Type,
        causality: Causality,
        source: Source,
        start: f64,
        unit: Option<&'static str>,
        display_unit: Option<&'static str>,
    ) -> &mut Variable {
        let vr = self.vars.len() as u32;
        self.vars.push(Variable {
            vr,
            name,
            description: description.to_string(),
            ty,
            causality,
            source,
            start: decimal(start),
            start_text: String::new(),
            unit,
            display_unit,
            min: None,
            max: None,
        });
        let last = self.vars.len() - 1;
        &mut self.vars[last]
    }
}

/// `x` to 15 significant digits: a start value converted to SI (`250e-9` C from nC) is
/// written and held as the decimal it stands for (`2.5e-7`, not `2.5000000000000004e-7`).
fn decimal(x: f64) -> f64 {
    if x.is_finite() {
        format!("{x:.14e}").parse().unwrap_or(x)
    } else {
        x
    }
}

/// The variable table of `model` (value reference = index).
pub fn variables(model: &Model) -> Vec<Variable> {
    use Causality::*;
    use Type::*;
    let units = model.units();
    let settings = tendon_core::simulator::SimulatorSettings::<f64>::default();
    let mut t = Table { vars: Vec::new() };
    t.add(
        "time".into(),
        "Simulation time",
        Real,
        Independent,
        Source::Time,
        0.0,
        Some("s"),
        None,
    );
    t.add("model_file".into(), "Model file with the same ids as the packaged one: a regular .toml file of at most 1 MiB, in the FMU's resources folder (a relative path without ..) or absolute", String, Parameter, Source::ModelFile, 0.0, None, None).start_text = "model.toml".into();
    for (j, id) in model.ids.joints.iter().enumerate() {
        let v = t.add(
            format!("joint.{}.angle", name_part(id)),
            "Joint angle (flexion positive; 0 = the posture drawn in the model)",
            Real,
            Input,
            Source::JointAngle(j),
            0.0,
            Some("rad"),
            Some("deg"),
        );
        v.min = Some(-tendon_core::simulator::MAX_JOINT_ANGLE);
        v.max = Some(tendon_core::simulator::MAX_JOINT_ANGLE);
    }
    let placed: Vec<usize> = model.joints.iter().map(|j| j.node).collect();
    // The simulator's own bound on a held node's move, declared as min/max.
    let reach = model
        .build::<f64, MAX_NODES, MAX_ELEMENTS>()
        .map(|(net, _)| tendon_core::simulator::reach(&net))
        .ok();
    for (n, node) in model.nodes.iter().enumerate() {
        if node.fixed && !placed.contains(&n) {
            for (axis, (c, x)) in [("x", node.x), ("y", node.y)].into_iter().enumerate() {
                let v = t.add(
                    format!("node.{}.{c}", name_part(&model.ids.nodes[n])),
                    "Position of a held node (at most 10 drawn extents of the network from where it is drawn)",
                    Real,
                    Input,
                    Source::EndpointPosition(n, axis),
                    units.to_si(Quantity::Length, x),
                    Some("m"),
                    None,
                );
                if let Some(r) = reach {
                    v.min = Some(decimal(units.to_si(Quantity::Length, x - r)));
                    v.max = Some(decimal(units.to_si(Quantity::Length, x + r)));
                }
            }
        }
    }
    for (e, el) in model.elements.iter().enumerate() {
        let p = name_part(&model.ids.elements[e]);
        match el.law {
            Law::Thelen2003Muscle { activation, .. } => {
                let v = t.add(
                    format!("muscle.{p}.excitation"),
                    "Neural excitation (used when use_fes is false)",
                    Real,
                    Input,
                    Source::Excitation(e),
                    activation,
                    None,
                    None,
                );
                v.min = Some(0.0);
                v.max = Some(1.0);
                t.add(
                    format!("muscle.{p}.use_fes"),
                    "Drive the muscle by the FES inputs instead of the excitation",
                    Boolean,
                    Input,
                    Source::UseFes(e),
                    0.0,
                    None,
                    None,
                );
                let limits = tendon_core::muscle::fes::Stimulation::<f64>::limits_si();
                let v = t.add(
                    format!("muscle.{p}.fes.amplitude"),
                    "FES pulse amplitude",
                    Real,
                    Input,
                    Source::StimAmplitude(e),
                    0.0,
                    Some("A"),
                    Some("mA"),
                );
                v.min = Some(0.0);
                v.max = Some(limits.0);
                let v = t.add(
                    format!("muscle.{p}.fes.pulse_width"),
                    "FES pulse width",
                    Real,
                    Input,
                    Source::StimPulseWidth(e),
                    0.0,
                    Some("s"),
                    Some("us"),
                );
                v.min = Some(0.0);
                v.max = Some(limits.1);
                let v = t.add(
                    format!("muscle.{p}.fes.frequency"),
                    "FES pulse frequency",
                    Real,
                    Input,
                    Source::StimFrequency(e),
                    0.0,
                    Some("Hz"),
                    None,
                );
                v.min = Some(0.0);
                v.max = Some(limits.2);
                t.add(
                    format!("muscle.{p}.force"),
                    "Muscle force (tension positive)",
                    Real,
                    Output,
                    Source::ElementForce(e),
                    0.0,
                    Some("N"),
                    None,
                );
                t.add(
                    format!("muscle.{p}.fiber_length"),
                    "Fiber length",
                    Real,
                    Output,
                    Source::FiberLength(e),
                    0.0,
                    Some("m"),
                    None,
                );
                t.add(
                    format!("muscle.{p}.activation"),
                    "Activation",
                    Real,
                    Output,
                    Source::Activation(e),
                    0.0,
                    None,
                    None,
                );
                law_parameters(&mut t, e, &format!("muscle.{p}"), &el.law, units);
            }
            Law::Thelen2003Tendon { .. } => {
                t.add(
                    format!("tendon.{p}.force"),
                    "Tendon force (tension positive)",
                    Real,
                    Output,
                    Source::ElementForce(e),
                    0.0,
                    Some("N"),
                    None,
                );
                t.add(
                    format!("tendon.{p}.slack"),
                    "The tendon is slack (carries nothing)",
                    Boolean,
                    Output,
                    Source::ElementSlack(e),
                    0.0,
                    None,
                    None,
                );
                law_parameters(&mut t, e, &format!("tendon.{p}"), &el.law, units);
            }
            Law::Tendon { .. } | Law::Strut { .. } => {
                let kind = if matches!(el.law, Law::Strut { .. }) {
                    "strut"
                } else {
                    "tendon"
                };
                t.add(
                    format!("{kind}.{p}.force"),
                    "Axial force (tension positive)",
                    Real,
                    Output,
                    Source::ElementForce(e),
                    0.0,
                    Some("N"),
                    None,
                );
                if kind == "tendon" {
                    t.add(
                        format!("{kind}.{p}.slack"),
                        "The tendon is slack (carries nothing)",
                        Boolean,
                        Output,
                        Source::ElementSlack(e),
                        0.0,
                        None,
                        None,
                    );
                }
                law_parameters(&mut t, e, &format!("{kind}.{p}"), &el.law, units);
            }
        }
    }
    for (j, id) in model.ids.joints.iter().enumerate() {
        t.add(
            format!("joint.{}.torque", name_part(id)),
            "Joint torque from the network (positive = extension, pulling against flexion)",
            Real,
            Output,
            Source::JointTorque(j),
            0.0,
            Some("N.m"),
            None,
        );
    }
    for (n, node) in model.nodes.iter().enumerate() {
        if node.fixed {
            for (axis, c) in ["x", "y"].into_iter().enumerate() {
                t.add(
                    format!("node.{}.force_{c}", name_part(&model.ids.nodes[n])),
                    "Force the network applies to this held node (what a force sensor there reads)",
                    Real,
                    Output,
                    Source::EndpointForce(n, axis),
                    0.0,
                    Some("N"),
                    None,
                );
            }
        }
    }
    t.add(
        "solver.iterations".into(),
        "Newton iterations of the last equilibrium",
        Integer,
        Output,
        Source::SolverIterations,
        0.0,
        None,
        None,
    );
    t.add(
        "solver.converged".into(),
        "The last equilibrium converged (a step without one is refused)",
        Boolean,
        Output,
        Source::SolverConverged,
        0.0,
        None,
        None,
    );
    t.add(
        "solver.residual".into(),
        "Largest out-of-balance force of the last equilibrium",
        Real,
        Output,
        Source::SolverResidual,
        0.0,
        Some("N"),
        None,
    );
    let a = settings.activation;
    t.add(
        "activation.time_constant".into(),
        "Activation time constant (Thelen 2003, OpenSim default)",
        Real,
        Parameter,
        Source::Param(Param::ActivationTimeConstant),
        a.activation_time_constant,
        Some("s"),
        None,
    )
    .within(TIME_CONSTANT_RANGE);
    t.add(
        "activation.deactivation_time_constant".into(),
        "Deactivation time constant",
        Real,
        Parameter,
        Source::Param(Param::DeactivationTimeConstant),
        a.deactivation_time_constant,
        Some("s"),
        None,
    )
    .within(TIME_CONSTANT_RANGE);
    let f = settings.fes;
    let (threshold_c, saturation_c) = f.charges_si();
    t.add(
        "fes.threshold_charge".into(),
        "Pulse charge where recruitment starts (Riener 1996 recruitment; ILLUSTRATIVE default)",
        Real,
        Parameter,
        Source::Param(Param::FesThresholdCharge),
        threshold_c,
        Some("C"),
        Some("nC"),
    )
    .within([0.0, FesModel::<f64>::max_charge_si()]);
    t.add(
        "fes.saturation_charge".into(),
        "Pulse charge of full recruitment (ILLUSTRATIVE default)",
        Real,
        Parameter,
        Source::Param(Param::FesSaturationCharge),
        saturation_c,
        Some("C"),
        Some("nC"),
    )
    .within([0.0, FesModel::<f64>::max_charge_si()]);
    t.add(
        "fes.frequency_constant".into(),
        "Force-frequency shape constant (Riener 1996)",
        Real,
        Parameter,
        Source::Param(Param::FesFrequencyConstant),
        f.frequency_constant,
        Some("s"),
        None,
    )
    .within(FREQUENCY_CONSTANT_RANGE);
    t.add("fibers.force_velocity".into(), "Fiber length as a state with the force-velocity curve (BDF2 with sub-steps); false: isometric at every step", Boolean, Parameter, Source::Param(Param::ForceVelocity), 1.0, None, None);
    let v = t.add(
        "fibers.max_substeps".into(),
        "Equilibrium solves at most per communication step with force-velocity: the fiber sub-steps that keep the muscle force accurate at 20-50 ms steps; 1 is one BDF2 step",
        Integer,
        Parameter,
        Source::Param(Param::MaxFiberSubsteps),
        f64::from(tendon_core::muscle::fiber_step::FiberSubsteps::<f64>::default().max_count),
        None,
        None,
    );
    v.min = Some(1.0);
    v.max = Some(f64::from(tendon_core::muscle::fiber_step::MAX_SUBSTEPS));
    let v = t.add(
        "solver.max_iterations".into(),
        "Newton iterations at most per equilibrium",
        Integer,
        Parameter,
        Source::Param(Param::MaxIterations),
        model.solver.max_iterations as f64,
        None,
        None,
    );
    v.min = Some(1.0);
    v.max = Some(tendon_core::Settings::<f64>::MAX_ITERATIONS as f64);
    t.add(
        "solver.relative_tolerance".into(),
        "Residual tolerance relative to the largest force",
        Real,
        Parameter,
        Source::Param(Param::RelativeTolerance),
        model.solver.settings::<f64>().relative_tolerance,
        None,
        None,
    )
    .min = Some(POSITIVE);
    t.vars
}

/// The parameters of element `e`'s law, named `{prefix}.{name}`, in SI.
fn law_parameters(t: &mut Table, e: usize, prefix: &str, law: &Law, units: Units) {
    for &q in law.parameters() {
        let (name, description, max) = match (law, q) {
            (Law::Thelen2003Muscle { .. }, Parameter::MaxIsometricForce) => (
                "max_isometric_force",
                "Thelen 2003 maximum isometric force",
                None,
            ),
            (_, Parameter::MaxIsometricForce) => (
                "max_isometric_force",
                "Force scale of the Thelen 2003 tendon curve",
                None,
            ),
            (_, Parameter::OptimalFiberLength) => (
                "optimal_fiber_length",
                "Thelen 2003 optimal fiber length",
                None,
            ),
            (_, Parameter::Activation) => (
                "initial_activation",
                "Activation at the start (the initial state is the isometric equilibrium there)",
                Some(1.0),
            ),
            (_, Parameter::Stiffness) => ("stiffness", "Axial stiffness", None),
            (Law::Thelen2003Tendon { .. }, Parameter::SlackLength) => {
                ("slack_length", "Tendon slack length", None)
            }
            (_, Parameter::SlackLength) => ("slack_length", "Slack (natural) length", None),
        };
        let mut value = law.parameter(q).unwrap_or(0.0);
        // The simulator floors every activation at its minimum from the start.
        let floor = tendon_core::muscle::activation::ActivationDynamics::<f64>::default()
            .minimum_activation;
        if q == Parameter::Activation {
            value = value.max(floor);
        }
        let v = t.add(
            format!("{prefix}.{name}"),
            description,
            Type::Real,
            Causality::Parameter,
            Source::Param(Param::Law(e, q)),
            units.to_si(q.quantity(), value),
            q.quantity().si_unit(),
            None,
        );
        v.min = Some(if q == Parameter::Activation {
            floor
        } else {
            POSITIVE
        });
        v.max = max;
    }
}

/// A deterministic token identifying the variable table (FMI 2 `guid`, FMI 3
/// `instantiationToken`): an FNV-1a hash of every name, type, causality and start.
pub fn token(vars: &[Variable]) -> String {
    fn eat(h: &mut u64, bytes: &[u8]) {
        for b in bytes {
            *h ^= *b as u64;
            *h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for v in vars {
        eat(&mut h, v.name.as_bytes());
        eat(
            &mut h,
            format!("{:?}{:?}{:e}", v.ty, v.causality, v.start).as_bytes(),
        );
    }
    let a = h;
    eat(&mut h, b"tendon");
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        (h >> 48) & 0xffff,
        h & 0xffff_ffff_ffff
    )
}
