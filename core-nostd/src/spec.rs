//! A model as plain data, and the one way it becomes a [`Network`].
//!
//! A [`ModelSpec`] borrows slices of nodes, elements, loads and joints, so the same type
//! describes a model parsed from a file at run time (`tendon-model` owns the vectors) and a
//! built-in model compiled into flash as `const` data (`tendon-builtin`). Its numbers are
//! `f64`, as written in the model file, in the file's length unit; [`ModelSpec::build`] is
//! the only place they are narrowed to the network's precision `T`, and [`Units`] is the
//! only place a model length is converted to or from metres.
//!
//! ```
//! use tendon_core::network::Network;
//! use tendon_core::posture::{Action, Joint};
//! use tendon_core::spec::{ElementSpec, JointSpec, Law, ModelSpec, NodeSpec, SolverSpec, Units};
//!
//! // A muscle node pulled down by 100 N, held by one tendon to a fixed tip above it.
//! const NODES: [NodeSpec; 2] = [
//!     NodeSpec { x: 0.0, y: -5.0, fixed: false },
//!     NodeSpec { x: 0.0, y: 0.0, fixed: true },
//! ];
//! const ELEMENTS: [ElementSpec; 1] = [ElementSpec {
//!     from: 0,
//!     to: 1,
//!     law: Law::Tendon { stiffness: 300.0, slack_length: 4.5 },
//! }];
//! const LOADS: [[f64; 2]; 1] = [[0.0, -100.0]];
//! const JOINTS: [JointSpec; 1] = [JointSpec {
//!     node: 1,
//!     moment_arm: 2.5,
//!     direction: [0.0, 1.0],
//!     action: Action::Extensor,
//! }];
//! let spec = ModelSpec {
//!     nodes: &NODES,
//!     elements: &ELEMENTS,
//!     loads: &LOADS,
//!     joints: &JOINTS,
//!     units: Units::default(),
//!     solver: SolverSpec::default(),
//! };
//! let mut net = Network::<f64, 4, 4>::new();
//! let mut joints: [Option<Joint<f64>>; 1] = [None];
//! let built = spec.build(&mut net, &mut joints)?;
//! assert_eq!((net.nodes().len(), net.elements().len(), built.joints), (2, 1, 1));
//! assert_eq!(built.solver.max_iterations, 100);
//! # Ok::<(), tendon_core::Error>(())
//! ```

use crate::equilibrium::Settings;
use crate::error::Error;
use crate::muscle::thelen2003::Thelen2003;
use crate::network::{ElementKind, Network};
use crate::posture::{Action, Joint};
use crate::real::Real;

/// A node: its drawn position (model length units) and whether it is held.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeSpec {
    /// Drawn position, x.
    pub x: f64,
    /// Drawn position, y.
    pub y: f64,
    /// Held in place (toe tips, muscle origins): reports its reaction.
    pub fixed: bool,
}

/// What an element is and how its force depends on its length (one enum: the material
/// decides the law, so no element can be a strut with a tendon's curve).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Law {
    /// Linear tendon, tension only: `T = stiffness·(l − slack_length)` when stretched, 0
    /// when slack (seed §3.2.1).
    Tendon {
        /// Force per model length unit of extension.
        stiffness: f64,
        /// Length at which it starts to carry force.
        slack_length: f64,
    },
    /// The PDM implant, tension and compression (seed §4.2.2: "a rigid, strut-shaped
    /// implant").
    Strut {
        /// Force per model length unit of extension or compression.
        stiffness: f64,
        /// Natural length.
        slack_length: f64,
    },
    /// Tendon with the Thelen 2003 force–strain curve, strain `l/slack_length − 1`.
    Thelen2003Tendon {
        /// Force at 4 % strain (the curve's scale), N.
        max_isometric_force: f64,
        /// Length at which it starts to carry force.
        slack_length: f64,
    },
    /// Thelen 2003 muscle (the network's only active element). With
    /// `tendon_slack_length` the element is the whole muscle–tendon unit; without, its
    /// fibers only, the tendon being other elements.
    Thelen2003Muscle {
        /// Maximum isometric force, N.
        max_isometric_force: f64,
        /// Optimal fiber length, model length units.
        optimal_fiber_length: f64,
        /// Pennation angle at the optimal fiber length, radians.
        pennation_angle_at_optimal: f64,
        /// Activation at the start (0…1).
        activation: f64,
        /// Its own tendon's slack length, if the element includes it.
        tendon_slack_length: Option<f64>,
    },
}

impl Law {
    /// The element's material, as the solver sees it.
    pub fn kind(&self) -> ElementKind {
        match self {
            Law::Tendon { .. } | Law::Thelen2003Tendon { .. } => ElementKind::Tendon,
            Law::Strut { .. } => ElementKind::Strut,
            Law::Thelen2003Muscle { .. } => ElementKind::Muscle,
        }
    }

    /// The value of `parameter` in model units, if this law has it.
    pub fn parameter(&self, parameter: Parameter) -> Option<f64> {
        let mut law = *self;
        law.parameter_mut(parameter).map(|v| *v)
    }

    /// Sets `parameter` (model units); `false` if this law has no such parameter.
    pub fn set_parameter(&mut self, parameter: Parameter, value: f64) -> bool {
        match self.parameter_mut(parameter) {
            Some(v) => {
                *v = value;
                true
            }
            None => false,
        }
    }

    /// The parameters this law has, in the order an FMU lists them.
    pub fn parameters(&self) -> &'static [Parameter] {
        use Parameter as P;
        match self {
            Law::Tendon { .. } | Law::Strut { .. } => &[P::Stiffness, P::SlackLength],
            Law::Thelen2003Tendon { .. } => &[P::MaxIsometricForce, P::SlackLength],
            Law::Thelen2003Muscle { .. } => {
                &[P::MaxIsometricForce, P::OptimalFiberLength, P::Activation]
            }
        }
    }

    /// The slot holding `parameter`, if this law has it.
    fn parameter_mut(&mut self, parameter: Parameter) -> Option<&mut f64> {
        use Parameter as P;
        match (self, parameter) {
            (Law::Tendon { stiffness, .. } | Law::Strut { stiffness, .. }, P::Stiffness) => {
                Some(stiffness)
            }
            (
                Law::Tendon { slack_length, .. }
                | Law::Strut { slack_length, .. }
                | Law::Thelen2003Tendon { slack_length, .. },
                P::SlackLength,
            ) => Some(slack_length),
            (
                Law::Thelen2003Tendon {
                    max_isometric_force,
                    ..
                }
                | Law::Thelen2003Muscle {
                    max_isometric_force,
                    ..
                },
                P::MaxIsometricForce,
            ) => Some(max_isometric_force),
            (
                Law::Thelen2003Muscle {
                    optimal_fiber_length,
                    ..
                },
                P::OptimalFiberLength,
            ) => Some(optimal_fiber_length),
            (Law::Thelen2003Muscle { activation, .. }, P::Activation) => Some(activation),
            _ => None,
        }
    }
}

/// A named, settable number of an element's law.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Parameter {
    /// Linear stiffness ([`Quantity::Stiffness`]).
    Stiffness,
    /// Slack or natural length ([`Quantity::Length`]).
    SlackLength,
    /// A Thelen curve's force scale ([`Quantity::Force`]).
    MaxIsometricForce,
    /// A muscle's optimal fiber length ([`Quantity::Length`]).
    OptimalFiberLength,
    /// A muscle's starting activation ([`Quantity::Fraction`]).
    Activation,
}

impl Parameter {
    /// What the parameter measures (what [`Units`] converts it by).
    pub fn quantity(self) -> Quantity {
        match self {
            Parameter::Stiffness => Quantity::Stiffness,
            Parameter::SlackLength | Parameter::OptimalFiberLength => Quantity::Length,
            Parameter::MaxIsometricForce => Quantity::Force,
            Parameter::Activation => Quantity::Fraction,
        }
    }
}

/// What a number measures, for converting it between model units and SI.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// A length: model units ↔ m.
    Length,
    /// Force per length: N per model unit ↔ N/m.
    Stiffness,
    /// A moment: N·model unit ↔ N·m.
    Torque,
    /// A force, N in both.
    Force,
    /// A number without unit (activation, excitation), the same in both.
    Fraction,
}

impl Quantity {
    /// The SI unit symbol, as FMI's unit definitions spell it.
    pub fn si_unit(self) -> Option<&'static str> {
        match self {
            Quantity::Length => Some("m"),
            Quantity::Stiffness => Some("N/m"),
            Quantity::Torque => Some("N.m"),
            Quantity::Force => Some("N"),
            Quantity::Fraction => None,
        }
    }
}

/// The model's length unit: the one place a length, stiffness or torque is converted
/// between the model's units and SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Units {
    /// Metres per model length unit (`[units] length`; 1 when the file gives none).
    pub length_m: f64,
}

impl Default for Units {
    fn default() -> Self {
        Units { length_m: 1.0 }
    }
}

impl Units {
    /// `value` (model units) in SI.
    pub fn to_si<T: Real>(&self, quantity: Quantity, value: T) -> T {
        let l = T::from_f64(self.length_m);
        match quantity {
            Quantity::Length | Quantity::Torque => value * l,
            Quantity::Stiffness => value / l,
            Quantity::Force | Quantity::Fraction => value,
        }
    }

    /// `value` (SI) in model units.
    pub fn from_si<T: Real>(&self, quantity: Quantity, value: T) -> T {
        let l = T::from_f64(self.length_m);
        match quantity {
            Quantity::Length | Quantity::Torque => value / l,
            Quantity::Stiffness => value * l,
            Quantity::Force | Quantity::Fraction => value,
        }
    }
}

/// An element between two nodes (indices into [`ModelSpec::nodes`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElementSpec {
    /// First node (a muscle's origin).
    pub from: usize,
    /// Second node (a muscle's insertion).
    pub to: usize,
    /// Material and force law.
    pub law: Law,
}

/// A joint that places a held node with its angle (see [`crate::posture`] for the sign
/// convention).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointSpec {
    /// The held node it moves.
    pub node: usize,
    /// Excursion per radian, model length units.
    pub moment_arm: f64,
    /// Where the node moves as the joint flexes (any length; it must agree with
    /// `action`, see [`Joint::new`]).
    pub direction: [f64; 2],
    /// Extensor or flexor.
    pub action: Action,
}

/// Solver settings as a model file states them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolverSpec {
    /// Newton iterations at most.
    pub max_iterations: usize,
    /// Relative force-balance tolerance; `None`: the precision's default
    /// ([`Settings::default`]).
    pub relative_tolerance: Option<f64>,
}

impl Default for SolverSpec {
    fn default() -> Self {
        SolverSpec {
            max_iterations: Settings::<f64>::default().max_iterations,
            relative_tolerance: None,
        }
    }
}

impl SolverSpec {
    /// The settings in precision `T`. A tolerance tighter than 100 ε of `T` is raised to
    /// it: below that the residual is rounding, and Newton could not reach it.
    pub fn settings<T: Real>(&self) -> Settings<T> {
        let default = Settings::<T>::default();
        let floor = T::from_f64(100.0) * T::EPSILON;
        Settings {
            max_iterations: self.max_iterations,
            relative_tolerance: match self.relative_tolerance {
                Some(t) => T::from_f64(t).max(floor),
                None => default.relative_tolerance,
            },
            max_work: default.max_work,
        }
    }
}

/// A whole model as borrowed data.
#[derive(Clone, Copy, Debug)]
pub struct ModelSpec<'a> {
    /// Nodes, in index order.
    pub nodes: &'a [NodeSpec],
    /// Elements, in index order.
    pub elements: &'a [ElementSpec],
    /// Load `[fx, fy]` (N) on node `i` at index `i`; may be shorter than `nodes` (the rest
    /// carry none).
    pub loads: &'a [[f64; 2]],
    /// Joints, in index order.
    pub joints: &'a [JointSpec],
    /// Metres per model length unit.
    pub units: Units,
    /// Solver settings.
    pub solver: SolverSpec,
}

/// What [`ModelSpec::build`] yields besides the network.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Built<T> {
    /// Joints written to the front of the joint slice.
    pub joints: usize,
    /// Solver settings in the network's precision.
    pub solver: Settings<T>,
}

impl ModelSpec<'_> {
    /// Builds the model into `net` (emptied first) and its joints into the front of
    /// `joints`, narrowing every number to `T` here and nowhere else.
    ///
    /// Fails with the network's own error for an invalid value or too small a capacity,
    /// and with [`Error::CapacityExceeded`] if `joints` is too short.
    pub fn build<T: Real, const N: usize, const E: usize>(
        &self,
        net: &mut Network<T, N, E>,
        joints: &mut [Option<Joint<T>>],
    ) -> Result<Built<T>, Error> {
        *net = Network::new();
        for n in self.nodes {
            net.add_node(T::from_f64(n.x), T::from_f64(n.y), n.fixed)?;
        }
        for e in self.elements {
            add_element(net, e)?;
        }
        for (i, l) in self.loads.iter().enumerate() {
            net.set_load(i, T::from_f64(l[0]), T::from_f64(l[1]))?;
        }
        if self.joints.len() > joints.len() {
            return Err(Error::CapacityExceeded {
                field: "joints",
                count: self.joints.len(),
                capacity: joints.len(),
            });
        }
        for (slot, j) in joints.iter_mut().zip(self.joints) {
            *slot = Some(joint(net, j)?);
        }
        Ok(Built {
            joints: self.joints.len(),
            solver: self.solver.settings(),
        })
    }
}

/// One element into `net`.
fn add_element<T: Real, const N: usize, const E: usize>(
    net: &mut Network<T, N, E>,
    e: &ElementSpec,
) -> Result<usize, Error> {
    let t = T::from_f64;
    match e.law {
        Law::Tendon {
            stiffness,
            slack_length,
        }
        | Law::Strut {
            stiffness,
            slack_length,
        } => net.add_element_with_slack_length(
            e.from,
            e.to,
            t(stiffness),
            e.law.kind(),
            Some(t(slack_length)),
        ),
        Law::Thelen2003Tendon {
            max_isometric_force,
            slack_length,
        } => net.add_thelen_tendon(e.from, e.to, t(max_isometric_force), t(slack_length)),
        Law::Thelen2003Muscle {
            max_isometric_force,
            optimal_fiber_length,
            pennation_angle_at_optimal,
            activation,
            tendon_slack_length,
        } => {
            // Without its own tendon the slack length is unused by the fibers; any
            // positive value keeps the parameters valid.
            let lts = tendon_slack_length.unwrap_or(optimal_fiber_length);
            let m = Thelen2003::new(
                t(max_isometric_force),
                t(optimal_fiber_length),
                t(lts),
                t(pennation_angle_at_optimal),
            )?;
            net.add_muscle(
                e.from,
                e.to,
                m,
                t(activation),
                tendon_slack_length.is_some(),
            )
        }
    }
}

/// One joint, bound to `net`.
fn joint<T: Real, const N: usize, const E: usize>(
    net: &Network<T, N, E>,
    j: &JointSpec,
) -> Result<Joint<T>, Error> {
    let t = T::from_f64;
    let d = [t(j.direction[0]), t(j.direction[1])];
    Joint::new(net, j.node, d, t(j.moment_arm), j.action)
}
