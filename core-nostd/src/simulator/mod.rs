//! The per-timestep simulator: what an FMU, the C ABI and stimulator firmware call.
//!
//! State: each muscle's activation, the time, and the last equilibria (the next solve
//! starts from their extrapolation, [`crate::continuation`]). Inputs, held until changed (zero-order hold): joint angles or the
//! positions of held nodes, and per muscle an excitation or an FES stimulation.
//! [`Simulator::step`] advances the activations over `dt` *exactly* (the activation ODE
//! is separable at constant excitation, see [`crate::muscle::activation`]) and then finds
//! the network's equilibrium at the new activations and posture. With
//! [`FiberDynamics::ForceVelocity`] (the default) each muscle's fiber length is a state
//! too: the step is one implicit step of the fiber, its active force scaled by the Thelen
//! force–velocity multiplier at the step's end velocity — variable-step BDF2, started from
//! rest by the trapezoidal rule ([`crate::muscle::fiber_step`]): one equilibrium solve per
//! step as backward Euler, second order, stable at any `dt` (a stimulator's 20–50 ms
//! control period included), and exactly the isometric equilibrium when nothing moves. With
//! [`FiberDynamics::Quasistatic`] the fibers are at their isometric equilibrium at every
//! step (`f_v = 1`).
//!
//! Every method validates its input first and changes nothing when it returns `Err`; a
//! step whose equilibrium the solver cannot find (a muscle stretched beyond any
//! equilibrium, a snap-through) is an `Err` too, with the state as before the call, so no
//! force from a non-equilibrium ever reaches an output.

mod joints;
mod layout;
pub use layout::Slot;
mod numbers;
mod restricted;
mod snapshot;

use crate::continuation::Path;
use crate::dofs::DofVector;
use crate::equilibrium::{evaluate_at, solve_within, Settings, Solution, Work};
use crate::error::finite;
use crate::error::Error;
use crate::muscle::activation::ActivationDynamics;
use crate::muscle::fes::{FesModel, Stimulation};
use crate::muscle::fiber_step::{self, FiberSubsteps};
use crate::muscle::thelen2003::FiberMotion;
use crate::network::{ElementKind, HeldPositions, Law, Network};
use crate::posture::Joint;
use crate::real::Real;
use crate::spec::ModelSpec;
use joints::Joints;

/// What drives one muscle. `repr(u8)`: an explicit tag, 0 or 1, never a niche in the
/// payload, so a C program's stray write of the bytes 0 or 1 leaves a valid value (see
/// `network::Law`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(u8)]
pub enum Drive<T> {
    /// Neural excitation `u` in [0, 1].
    Excitation(T),
    /// FES pulses, turned into an excitation by the simulator's [`FesModel`].
    Stimulation(Stimulation<T>),
}

impl<T: Real> Drive<T> {
    /// Becomes `Excitation(u)`: in place when it is one already, so that the bytes its
    /// variant leaves unused keep what they held (a whole new value would bring the bytes
    /// of its copy there; `crate::layout`).
    fn set_excitation(&mut self, u: T) {
        match self {
            Drive::Excitation(v) => *v = u,
            other => *other = Drive::Excitation(u),
        }
    }

    /// Becomes `Stimulation(s)`, in place when it is one already (as
    /// [`Drive::set_excitation`]).
    fn set_stimulation(&mut self, s: Stimulation<T>) {
        match self {
            Drive::Stimulation(v) => {
                v.amplitude = s.amplitude;
                v.pulse_width = s.pulse_width;
                v.frequency = s.frequency;
            }
            other => *other = Drive::Stimulation(s),
        }
    }
}

/// How the fibers move between steps (`repr(u8)`, as [`crate::posture::Action`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum FiberDynamics {
    /// Isometric equilibrium at every step (`f_v = 1`).
    Quasistatic,
    /// Fiber length as a state, force–velocity active, variable-step BDF2.
    ForceVelocity,
}

/// Models and numerical settings of a simulator.
#[derive(Clone, Copy, Debug)]
pub struct SimulatorSettings<T> {
    /// Equilibrium solver settings.
    pub solver: Settings<T>,
    /// Activation dynamics of every muscle.
    pub activation: ActivationDynamics<T>,
    /// How stimulation becomes excitation.
    pub fes: FesModel<T>,
    /// Fibers quasistatic or with force–velocity.
    pub fiber_dynamics: FiberDynamics,
    /// How finely a step is cut into fiber sub-steps (with force–velocity).
    pub fiber_substeps: FiberSubsteps<T>,
}

impl<T: Real> Default for SimulatorSettings<T> {
    fn default() -> Self {
        SimulatorSettings {
            solver: Settings::default(),
            activation: ActivationDynamics::default(),
            fes: FesModel::default(),
            fiber_dynamics: FiberDynamics::ForceVelocity,
            fiber_substeps: FiberSubsteps::default(),
        }
    }
}

/// Simulation time as an unevaluated sum `high + low` of two `T`s (a double-word number):
/// each step is added exactly (Knuth's two-sum), so time keeps about twice `T`'s precision.
/// In f32 a plain sum would stop advancing at 262 144 s of 10 ms steps (a step below half
/// an ulp of the time rounds away); this one resolves 10 ms steps for 10⁹ s. Two `T`s and
/// not an f64, so the f32 firmware needs no software double arithmetic and the simulator
/// keeps `T`'s alignment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Time<T> {
    /// The leading part (the time rounded to `T`).
    pub high: T,
    /// What rounding the leading part left off.
    pub low: T,
}

impl<T: Real> Time<T> {
    /// Time 0.
    pub const ZERO: Self = Time {
        high: T::ZERO,
        low: T::ZERO,
    };

    /// A time from its two parts (as [`Simulator::save`] writes them), normalised.
    pub fn from_parts(high: T, low: T) -> Self {
        let (h, l) = two_sum(high, low);
        Time { high: h, low: l }
    }

    /// This time plus `dt`, the rounding of the sum kept in `low`.
    pub fn advanced(self, dt: T) -> Self {
        let (h, l) = two_sum(self.high, dt);
        let (h, l) = two_sum(h, l + self.low);
        Time { high: h, low: l }
    }

    /// The time in seconds (f64: the double-word value to f64's precision).
    pub fn seconds(&self) -> f64 {
        self.high.to_f64() + self.low.to_f64()
    }
}

/// `a + b` as `(s, e)` with `s = fl(a + b)` and `s + e = a + b` exactly (Knuth, TAOCP vol. 2,
/// §4.2.2; no ordering of `a`, `b` needed).
fn two_sum<T: Real>(a: T, b: T) -> (T, T) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// Where the held nodes are through a step (see `Simulator::posture_motion`): at the
/// fraction `s` of the step, `start + s·change + s(s − 1)·curvature` for each held node.
struct PostureMotion<T, const N: usize> {
    start: HeldPositions<T, N>,
    change: [[T; 2]; N],
    curvature: [[T; 2]; N],
}

impl<T: Real, const N: usize> PostureMotion<T, N> {
    /// The largest distance a held node moves over the step (along x or y).
    fn largest_move(&self) -> T {
        let mut m = T::ZERO;
        for (p, d) in self.start.iter().zip(&self.change) {
            if p.is_some() {
                m = m.max(d[0].abs()).max(d[1].abs());
            }
        }
        m
    }
    fn at(&self, s: T) -> HeldPositions<T, N> {
        let mut held = self.start;
        for ((p, d), c) in held.iter_mut().zip(&self.change).zip(&self.curvature) {
            if let Some(p) = p {
                for k in 0..2 {
                    p[k] += s * d[k] + s * (s - T::ONE) * c[k];
                }
            }
        }
        held
    }
}

/// What one step's sub-steps share: its length, the activations and excitations it
/// starts from, and the posture's motion to its end.
struct Substeps<'a, T, const N: usize, const E: usize> {
    dt: T,
    from: &'a [T; E],
    /// The activations at the step's end (one sub-step takes them as they are).
    to: &'a [T; E],
    excitation: &'a [T; E],
    posture: &'a PostureMotion<T, N>,
    target: &'a HeldPositions<T, N>,
    /// Which elements were slack at the path's newest point (copied before the first try
    /// solves into the outputs that may hold them).
    slack: &'a [bool; E],
}

/// What a completed try of a step left, to fall back to ([`Simulator::completed`]).
struct Completed<T, const N: usize, const E: usize, const J: usize> {
    solution: Solution<T, N, E>,
    torque: [T; J],
    activation: [T; E],
    drives: [Option<(T, FiberMotion<T>)>; E],
    fibers: ([T; E], [T; E], T, Path<T, N>),
}

/// What a step produced.
#[derive(Clone, Copy, Debug)]
pub struct Outputs<T, const N: usize, const E: usize, const J: usize> {
    /// Simulation time at the end of the last step ([`Time::seconds`]).
    pub time: Time<T>,
    /// The equilibrium: element forces, lengths, slack flags, fiber lengths, node
    /// positions, support reactions, and the solver's iterations and residual.
    pub solution: Solution<T, N, E>,
    /// Torque of each joint (force × model length), positive in the joint's own action
    /// (`posture::Joint::torque`): an extensor's when the network pulls its node back
    /// against flexion, a flexor's when it pulls the node along flexion.
    pub joint_torque: [T; J],
    /// Activation of each element (0 for elements that are not muscles).
    pub activation: [T; E],
    /// Excitation each muscle was driven with over the last step.
    pub excitation: [T; E],
    /// Equilibrium solves behind these outputs: a step's fiber sub-steps and those of any
    /// try cut finer before it ([`fiber_step::FiberSubsteps`]); 1 for the start, a
    /// refresh, and a step of a network without muscles.
    pub solves: u32,
    /// Units of work behind these outputs, all their solves and tries together
    /// ([`crate::equilibrium::Work`]; at most the budget of the call that made them).
    pub work: u32,
}

/// A network with up to `N` nodes, `E` elements and `J` joints, stepped in time.
#[derive(Clone, Copy, Debug)]
pub struct Simulator<T, const N: usize, const E: usize, const J: usize> {
    network: Network<T, N, E>,
    joints: Joints<T, J>,
    joint_angle: [T; J],
    drive: [Drive<T>; E],
    settings: SimulatorSettings<T>,
    /// The outputs, double-buffered: a step or refresh solves into the spare one and makes
    /// it current only on success, so a failed step leaves the outputs untouched without a
    /// buffer to copy from (on the Cortex-M4F the copy and the buffer's zeroing were ~750
    /// of a warm step's 15 400 instructions).
    outputs: [Outputs<T, N, E, J>; 2],
    /// Index (0 or 1) of the current outputs.
    current: usize,
    /// Index (0 or 1) of the outputs that hold the equilibrium at the path's newest point:
    /// the last step's, which a refresh after it does not replace, so that its slack
    /// flags, not the refresh's, decide whether the next step restarts the path (reading
    /// outputs then leaves the trajectory bit for bit as it was).
    path_outputs: usize,
    /// The network as given to [`Simulator::new`], for [`Simulator::reset`].
    initial: Network<T, N, E>,
    /// The dynamic state at the end of the last step (or of the initial equilibrium):
    /// fiber lengths and node positions. A [`Simulator::refresh`] after a step changes the
    /// outputs, not this, so reading outputs never changes the trajectory.
    fiber_state: [T; E],
    /// The fiber lengths one step before `fiber_state`, and that step (s), or
    /// [`fiber_step::AT_REST`] or [`fiber_step::NO_HISTORY`]: the fiber's history for BDF2.
    fiber_before: [T; E],
    fiber_dt: T,
    /// The equilibria the last steps ended at (node positions), by time: the next step
    /// starts from their extrapolation ([`crate::continuation`]), one Newton iteration
    /// fewer on a smooth path. Never empty after [`Simulator::new`]; its newest point is
    /// the position state.
    path: Path<T, N>,
    /// The held nodes' positions at the start of the last step with muscles, and that
    /// step's length (s; 0: none on record, the next step moves from rest): the sample
    /// before the last, through which the posture moves over the next step
    /// ([`Simulator::posture_motion`]). A sample, not a point of the path: the path's
    /// points are sub-steps, whose slope is the last step's own interpolation.
    posture_before: DofVector<T, N>,
    posture_dt: T,
    stepped: bool,
    /// The network has muscle elements (fixed at construction): without any, a step skips
    /// the excitation, activation and fiber bookkeeping.
    has_muscles: bool,
    /// Checksum of every constant as built ([`Simulator::check_constants`]).
    constants: u64,
}

/// The equilibrium of `net` into `out`, and the joint torques, spending from the call's
/// `work`; `Err` (and `out` unusable) when it does not converge. A function of the
/// simulator's parts, not a method, so that `out` can be one of its own output buffers.
fn equilibrium<T: Real, const N: usize, const E: usize, const J: usize>(
    settings: &SimulatorSettings<T>,
    joints: &[Joint<T>],
    net: &Network<T, N, E>,
    warm: Option<&DofVector<T, N>>,
    work: &mut Work,
    out: &mut Solution<T, N, E>,
) -> Result<[T; J], Error> {
    solve_within(net, warm, &settings.solver, work, out)?;
    if !out.converged && work.is_spent() {
        return Err(Error::WorkSpent {
            budget: settings.solver.max_work,
        });
    }
    if out.inverted {
        return Err(Error::StrutInverted {
            iterations: out.iterations,
        });
    }
    if !out.converged {
        return Err(
            muscle_without_equilibrium(net, out).unwrap_or(Error::NotConverged {
                iterations: out.iterations,
                residual: out.residual.to_f64(),
                largest_force: out
                    .force
                    .iter()
                    .take(net.elements().len())
                    .fold(0.0, |m: f64, f| m.max(f.abs().to_f64())),
            }),
        );
    }
    Ok(joint_torques(joints, &out.reaction))
}

/// Each joint's torque from the reactions at the held nodes.
fn joint_torques<T: Real, const N: usize, const J: usize>(
    joints: &[Joint<T>],
    reaction: &DofVector<T, N>,
) -> [T; J] {
    let mut torque = [T::ZERO; J];
    for (t, j) in torque.iter_mut().zip(joints) {
        *t = j.torque(reaction);
    }
    torque
}

/// The first muscle element with no internal equilibrium at the length `out` left it at
/// (the solver refuses such a state however small its residual), as the muscle's own
/// refusal names it: a cause a user can act on, where "not converged" is none.
fn muscle_without_equilibrium<T: Real, const N: usize, const E: usize>(
    net: &Network<T, N, E>,
    out: &Solution<T, N, E>,
) -> Option<Error> {
    net.elements()
        .iter()
        .zip(out.length.iter())
        .enumerate()
        .find_map(|(element, (e, length))| match e.law {
            Law::Thelen2003Muscle {
                muscle,
                activation,
                with_tendon,
                motion,
            } => match if with_tendon {
                muscle.equilibrium_moving(*length, activation, motion)
            } else {
                muscle.fibers_moving(*length, activation, motion)
            } {
                Err(Error::OutOfRange {
                    field, value, min, ..
                }) => Some(Error::MuscleWithoutEquilibrium {
                    element,
                    why: field,
                    length: value,
                    min,
                }),
                _ => None,
            },
            _ => None,
        })
}

/// Whether any of `net`'s elements is a muscle: what `Simulator::has_muscles` caches.
fn has_muscle_elements<T: Real, const N: usize, const E: usize>(net: &Network<T, N, E>) -> bool {
    net.elements().iter().any(|e| is_muscle(&e.law))
}

fn is_muscle<T>(law: &Law<T>) -> bool {
    matches!(law, Law::Thelen2003Muscle { .. })
}

impl<T: Real, const N: usize, const E: usize, const J: usize> Simulator<T, N, E, J> {
    /// A simulator at time 0, with every muscle at the activation the network gives it,
    /// its excitation equal to that activation (a steady state), every joint at 0°, and
    /// the initial equilibrium solved. `Err` when a joint or a setting is invalid or no
    /// initial equilibrium is found.
    pub fn new(
        network: Network<T, N, E>,
        joints: &[Joint<T>],
        settings: SimulatorSettings<T>,
    ) -> Result<Self, Error> {
        if joints.len() > J {
            return Err(Error::CapacityExceeded {
                field: "joints",
                count: joints.len(),
                capacity: J,
            });
        }
        let mut js = [None; J];
        for (slot, j) in js.iter_mut().zip(joints) {
            *slot = Some(*j);
        }
        Self::build(network, Joints::from_options(&js), settings)
    }

    /// A simulator for the model `spec` ([`ModelSpec::build`], the one path from a model to
    /// a network), as [`Simulator::new`] makes it; `settings.solver` is used as given (the
    /// model's own is `spec.solver.settings()`).
    ///
    /// ```
    /// use tendon_core::spec::{ElementSpec, Law, ModelSpec, NodeSpec, SolverSpec, Units};
    /// use tendon_core::{Simulator, SimulatorSettings};
    ///
    /// let nodes = [
    ///     NodeSpec { x: 0.0, y: -0.10, fixed: true },
    ///     NodeSpec { x: 0.0, y: -0.05, fixed: false },
    ///     NodeSpec { x: 0.0, y: 0.0, fixed: true },
    /// ];
    /// let elements = [
    ///     ElementSpec { from: 0, to: 1, law: Law::Thelen2003Muscle {
    ///         max_isometric_force: 100.0, optimal_fiber_length: 0.05,
    ///         pennation_angle_at_optimal: 0.0, activation: 0.5, tendon_slack_length: None } },
    ///     ElementSpec { from: 1, to: 2, law: Law::Tendon { stiffness: 2e4, slack_length: 0.05 } },
    /// ];
    /// let spec = ModelSpec { nodes: &nodes, elements: &elements, loads: &[], joints: &[],
    ///     units: Units::default(), solver: SolverSpec::default() };
    /// let settings = SimulatorSettings { solver: spec.solver.settings(), ..Default::default() };
    /// let sim = Simulator::<f32, 4, 4, 1>::from_spec(&spec, settings)?;
    /// assert!(sim.outputs().solution.converged);
    /// # Ok::<(), tendon_core::Error>(())
    /// ```
    pub fn from_spec(spec: &ModelSpec<'_>, settings: SimulatorSettings<T>) -> Result<Self, Error> {
        let mut network = Network::new();
        let mut joints = [None; J];
        spec.build(&mut network, &mut joints)?;
        Self::build(network, Joints::from_options(&joints), settings)
    }

    fn build(
        network: Network<T, N, E>,
        joints: Joints<T, J>,
        settings: SimulatorSettings<T>,
    ) -> Result<Self, Error> {
        settings.solver.validate()?;
        settings.activation.validate()?;
        settings.fes.validate()?;
        settings.fiber_substeps.validate()?;
        let mut placed = network;
        for j in joints.held() {
            let node = network.nodes().get(j.node).ok_or(Error::IndexOutOfRange {
                field: "joint.node",
                index: j.node,
                limit: network.nodes().len(),
            })?;
            if !node.fixed {
                return Err(Error::IndexOutOfRange {
                    field: "joint.node (must be a fixed node)",
                    index: j.node,
                    limit: network.nodes().len(),
                });
            }
            j.place(&mut placed, T::ZERO)?;
        }
        let mut activation = [T::ZERO; E];
        let mut drive = [Drive::Excitation(T::ZERO); E];
        let floor = settings.activation.minimum_activation;
        for (i, ((act, d), e)) in activation
            .iter_mut()
            .zip(drive.iter_mut())
            .zip(network.elements())
            .enumerate()
        {
            if let Law::Thelen2003Muscle { activation: a, .. } = e.law {
                // Activation never goes below the floor (OpenSim clamps it there too): a
                // model's 0 starts at the floor, not at 0 for the first step only.
                let a = a.max(floor);
                placed.set_activation(i, a)?;
                *act = a;
                *d = Drive::Excitation(a);
            }
        }
        let mut sim = Simulator {
            network: placed,
            joints,
            joint_angle: [T::ZERO; J],
            drive,
            settings,
            outputs: [Outputs {
                time: Time::ZERO,
                solution: Solution::empty(),
                joint_torque: [T::ZERO; J],
                activation,
                excitation: [T::ZERO; E],
                solves: 1,
                work: 0,
            }; 2],
            current: 0,
            path_outputs: 0,
            initial: network,
            fiber_state: [T::ZERO; E],
            fiber_before: [T::ZERO; E],
            fiber_dt: T::from_f64(fiber_step::AT_REST),
            path: Path::new(),
            posture_before: DofVector::filled(T::ZERO),
            posture_dt: T::ZERO,
            stepped: false,
            has_muscles: has_muscle_elements(&network),
            constants: 0,
        };
        sim.constants = sim.constants_checksum();
        let mut work = Work::new(sim.settings.solver.max_work);
        let torque = equilibrium(
            &sim.settings,
            sim.joints.held(),
            &sim.network,
            None,
            &mut work,
            &mut sim.outputs[0].solution,
        )?;
        let excitation = sim.excitations()?;
        let first = &mut sim.outputs[0];
        first.work = work.spent();
        first.joint_torque = torque;
        first.excitation = excitation;
        sim.fiber_state = first.solution.fiber_length;
        sim.fiber_before = first.solution.fiber_length;
        sim.path = Path::starting_at(T::ZERO, &first.solution.positions);
        Ok(sim)
    }

    fn out(&self) -> &Outputs<T, N, E, J> {
        &self.outputs[self.current & 1]
    }

    fn out_mut(&mut self) -> &mut Outputs<T, N, E, J> {
        &mut self.outputs[self.current & 1]
    }

    /// Index of the spare outputs, which a step or refresh solves into.
    fn spare(&self) -> usize {
        (self.current + 1) & 1
    }

    /// Completes the spare outputs, whose solution was just solved, and makes them current:
    /// with the muscles' new activations and excitations, or — `None`, a network without
    /// muscles — the activations carried over (a restored state may hold any) and no
    /// excitation.
    fn publish(
        &mut self,
        time: Time<T>,
        joint_torque: [T; J],
        muscles: Option<(&[T; E], &[T; E])>,
        solves: u32,
        work: &Work,
    ) -> &Outputs<T, N, E, J> {
        let spare = self.spare();
        let elements = self.network.elements().len();
        let [a, b] = &mut self.outputs;
        let (now, next) = if spare == 1 { (&*a, b) } else { (&*b, a) };
        next.time = time;
        next.joint_torque = joint_torque;
        next.solves = solves;
        next.work = work.spent();
        // The network's elements only: the entries beyond stay zero in both buffers, and
        // copying all `E` of each array cost ~200 instructions per step on the Cortex-M4F.
        let pairs = next
            .activation
            .iter_mut()
            .zip(next.excitation.iter_mut())
            .take(elements);
        match muscles {
            Some((activation, excitation)) => {
                for ((a, u), (&na, &nu)) in pairs.zip(activation.iter().zip(excitation.iter())) {
                    *a = na;
                    *u = nu;
                }
            }
            None => {
                for ((a, u), &na) in pairs.zip(now.activation.iter()) {
                    *a = na;
                    *u = T::ZERO;
                }
            }
        }
        self.current = spare;
        self.out()
    }

    /// Which elements were slack at the path's newest point: in the outputs of the step
    /// that made it, whatever a refresh published since.
    fn path_slack(&self) -> [bool; E] {
        self.outputs[self.path_outputs & 1].solution.slack
    }

    /// The equilibrium in the spare outputs, `h` after the path's newest point, onto the
    /// path; or the path starts afresh at it where a linear tendon went slack or taut
    /// since (`slack`: which elements were slack at the newest point, then at the new
    /// one). A linear tendon's stiffness jumps from 0 to its own at its slack length: a
    /// kink of the path, past which a polynomial through points on both sides predicts
    /// with the old slope (`continuation`). On the thesis PDM swept 1° per step in f32, a
    /// tendon going slack at 24° cost the next two postures two Newton iterations each;
    /// now the first takes two, from the newest equilibrium alone, and the second one. A
    /// Thelen tendon's toe region starts at a fraction of its stiffness, and restarting
    /// there cost more than it saved: the closed-loop FES controller's worst control
    /// period rose 4.5 % (`cargo xtask size-report --insns`).
    fn extend_path(&mut self, h: T, spare: usize, slack: &mut [bool; E]) {
        let solution = &self.outputs[spare].solution;
        // (The flags compared whole first: they rarely change.)
        let kinked = solution.slack != *slack
            && self
                .network
                .elements()
                .iter()
                .zip(solution.slack.iter().zip(slack.iter()))
                .any(|(e, (now, was))| now != was && matches!(e.law, Law::Tendon { .. }));
        if kinked {
            self.path = Path::starting_at(T::ZERO, &solution.positions);
        } else {
            self.path.advance(h, &solution.positions);
        }
        *slack = solution.slack;
    }

    /// The fiber lengths the spare outputs' solution ended at become the fiber state, after
    /// a step of `dt` (the state before it becomes the history) or, `None`, at rest (an
    /// isometric equilibrium: no history but the lengths themselves).
    fn keep_fiber_state(&mut self, spare: usize, dt: Option<T>) {
        let elements = self.network.elements().len();
        for ((f, b), &l) in self
            .fiber_state
            .iter_mut()
            .zip(self.fiber_before.iter_mut())
            .zip(self.outputs[spare].solution.fiber_length.iter())
            .take(elements)
        {
            *b = if dt.is_some() { *f } else { l };
            *f = l;
        }
        self.fiber_dt = dt.unwrap_or(T::from_f64(fiber_step::AT_REST));
    }

    fn excitations(&self) -> Result<[T; E], Error> {
        let mut u = [T::ZERO; E];
        for ((u, e), d) in u.iter_mut().zip(self.network.elements()).zip(&self.drive) {
            if is_muscle(&e.law) {
                *u = match *d {
                    Drive::Excitation(x) => x,
                    Drive::Stimulation(s) => self.settings.fes.excitation(&s)?,
                };
            }
        }
        Ok(u)
    }

    fn muscle_index(&self, element: usize) -> Result<(), Error> {
        let count = self.network.elements().len();
        match self.network.elements().get(element) {
            Some(e) if is_muscle(&e.law) => Ok(()),
            Some(_) => Err(Error::NotAMuscle { element }),
            None => Err(Error::IndexOutOfRange {
                field: "element",
                index: element,
                limit: count,
            }),
        }
    }

    /// Drives muscle `element` with excitation `u` (0…1) from the next step on.
    pub fn set_excitation(&mut self, element: usize, u: T) -> Result<(), Error> {
        self.muscle_index(element)?;
        if finite("excitation", u)? < T::ZERO || u > T::ONE {
            return Err(Error::OutOfRange {
                field: "excitation",
                value: u.to_f64(),
                min: 0.0,
                max: 1.0,
            });
        }
        self.drive[element].set_excitation(u);
        Ok(())
    }

    /// Drives muscle `element` by FES from the next step on (amplitude mA, pulse width
    /// µs, frequency Hz; none negative).
    pub fn set_stimulation(&mut self, element: usize, s: Stimulation<T>) -> Result<(), Error> {
        self.muscle_index(element)?;
        self.settings.fes.excitation(&s)?;
        self.drive[element].set_stimulation(s);
        Ok(())
    }

    /// Sets a muscle's activation state directly (0…1, raised to the minimum activation as
    /// the activation dynamics keep it), e.g. to start from a measured state; the
    /// equilibrium follows at the next step.
    pub fn set_activation(&mut self, element: usize, a: T) -> Result<(), Error> {
        self.muscle_index(element)?;
        self.network.set_activation(element, a)?;
        let a = a.max(self.settings.activation.minimum_activation);
        self.network.set_activation(element, a)?;
        self.out_mut().activation[element] = a;
        // A jump of the activation is a jump of the fiber velocity: the fibers' history no
        // longer extrapolates, so the next step is backward Euler.
        self.fiber_dt = T::from_f64(fiber_step::NO_HISTORY);
        Ok(())
    }

    /// Sets joint `joint` to `angle` radians (flexion positive, at most
    /// [`MAX_JOINT_ANGLE`] either way), from the next step on.
    pub fn set_joint_angle(&mut self, joint: usize, angle: T) -> Result<(), Error> {
        let j = self
            .joints
            .get(joint)
            .copied()
            .ok_or(Error::IndexOutOfRange {
                field: "joint",
                index: joint,
                limit: self.joint_count(),
            })?;
        if !angle.is_finite() {
            return Err(Error::NotFinite {
                field: "joint angle (rad)",
                index: Some(joint),
                value: angle.to_f64(),
            });
        }
        if !(angle.abs() <= T::from_f64(MAX_JOINT_ANGLE)) {
            return Err(Error::OutOfRange {
                field: "joint angle (rad)",
                value: angle.to_f64(),
                min: -MAX_JOINT_ANGLE,
                max: MAX_JOINT_ANGLE,
            });
        }
        j.place(&mut self.network, angle)?;
        self.joint_angle[joint] = angle;
        Ok(())
    }

    /// Moves a held node (an endpoint) to `(x, y)`, from the next step on, at most
    /// [`MAX_REACH`] times the network's drawn extent from where the model draws it along
    /// either axis. A node that a joint places is moved by its joint angle instead.
    pub fn set_endpoint_position(&mut self, node: usize, x: T, y: T) -> Result<(), Error> {
        let count = self.network.nodes().len();
        let n = self
            .network
            .nodes()
            .get(node)
            .ok_or(Error::IndexOutOfRange {
                field: "node",
                index: node,
                limit: count,
            })?;
        if !n.fixed {
            return Err(Error::WrongNode {
                node,
                why: "is not a held node (free nodes are solved for, not moved)",
            });
        }
        if self.joints.held().iter().any(|j| j.node == node) {
            return Err(Error::WrongNode {
                node,
                why: "is placed by a joint (set its joint angle instead)",
            });
        }
        let x = finite("endpoint x", x)?;
        let y = finite("endpoint y", y)?;
        let drawn = self
            .initial
            .nodes()
            .get(node)
            .map_or([x, y], |n| [n.x, n.y]);
        let reach = reach(&self.initial);
        for (field, v, d) in [("endpoint x", x, drawn[0]), ("endpoint y", y, drawn[1])] {
            if !((v - d).abs() <= reach) {
                return Err(Error::OutOfRange {
                    field,
                    value: v.to_f64(),
                    min: (d - reach).to_f64(),
                    max: (d + reach).to_f64(),
                });
            }
        }
        self.network.set_position(node, x, y)
    }

    /// Sets the work budget of each call from now on (`settings.solver.max_work`, at least
    /// 1 unit, [`crate::equilibrium::Work`]): an input like the posture, so that a
    /// stimulator can give each period what its schedule leaves. It changes no result a
    /// call reaches within its budget, and a saved state loads whatever the budget.
    ///
    /// ```
    /// # use tendon_core::network::{ElementKind, Network};
    /// # use tendon_core::simulator::{Simulator, SimulatorSettings};
    /// # use tendon_core::Error;
    /// let mut net: Network<f64, 2, 1> = Network::new();
    /// net.add_node(0.0, 0.0, true)?;
    /// net.add_node(0.0, -1.0, false)?;
    /// net.add_element_with_slack_length(0, 1, 100.0, ElementKind::Tendon, Some(0.9))?;
    /// net.set_load(1, 0.0, -5.0)?;
    /// let mut sim: Simulator<f64, 2, 1, 0> = Simulator::new(net, &[], SimulatorSettings::default())?;
    /// // At rest a step is its start's evaluation: one unit.
    /// sim.set_max_work(1)?;
    /// assert_eq!(sim.step(0.01)?.work, 1);
    /// // Moved, it needs Newton iterations: refused, and nothing changes.
    /// sim.set_endpoint_position(0, 0.0, 0.1)?;
    /// assert_eq!(sim.step(0.01).err(), Some(Error::WorkSpent { budget: 1 }));
    /// assert_eq!(sim.outputs().time.seconds(), 0.01);
    /// sim.set_max_work(20)?;
    /// assert!(sim.step(0.01)?.work <= 20);
    /// assert!(sim.set_max_work(0).is_err());
    /// # Ok::<(), Error>(())
    /// ```
    pub fn set_max_work(&mut self, units: u32) -> Result<(), Error> {
        if units == 0 {
            return Err(Error::OutOfRange {
                field: "solver.max_work",
                value: 0.0,
                min: 1.0,
                max: f64::from(u32::MAX),
            });
        }
        self.settings.solver.max_work = units;
        Ok(())
    }

    /// Advances time by `dt` seconds ([`MIN_DT`] to [`MAX_DT`], up to [`MAX_TIME`]):
    /// activations first (exact, at the excitation held over the step), then the
    /// equilibrium at the end of the step. On `Err` (bad `dt`, no equilibrium) nothing
    /// changes.
    pub fn step(&mut self, dt: T) -> Result<&Outputs<T, N, E, J>, Error> {
        let time = self.advanced_time(dt)?;
        let mut work = Work::new(self.settings.solver.max_work);
        if !self.has_muscles {
            // Nothing but the equilibrium moves with time: no excitation, activation or
            // fiber state to advance, keep or restore.
            let spare = self.spare();
            let mut slack = self.path_slack();
            let torque = self.solve_along_path(dt, spare, &mut work)?;
            self.extend_path(dt, spare, &mut slack);
            self.stepped = true;
            self.path_outputs = spare;
            return Ok(self.publish(time, torque, None, 1, &work));
        }
        let excitation = self.excitations()?;
        let from = self.out().activation;
        // The activations at the end of the step (fallible, so before anything changes).
        let mut activation = from;
        self.advance_activations(&mut activation, &excitation, dt)?;
        let target = self.network.held_positions();
        let posture = self.posture_motion(&target, dt);
        let (count, resolved) = self.substep_count(&from, &activation, &posture, dt);
        // The network is changed in place and put back if the step fails: what changes is
        // each muscle's activation and fiber motion, and a copy of the whole network
        // (2.5 KB at the firmware's capacities, f32) would cost more than the solve.
        let mut undo: [Option<(T, FiberMotion<T>)>; E] = [None; E];
        for (i, u) in undo
            .iter_mut()
            .enumerate()
            .take(self.network.elements().len())
        {
            *u = self.network.muscle_drive(i);
        }
        let kept = (
            self.fiber_state,
            self.fiber_before,
            self.fiber_dt,
            self.path,
        );
        let slack = self.path_slack();
        let steps = Substeps {
            dt,
            from: &from,
            to: &activation,
            excitation: &excitation,
            posture: &posture,
            target: &target,
            slack: &slack,
        };
        let (limit, tolerance) = (
            self.settings.fiber_substeps.most(dt) as usize,
            self.settings.fiber_substeps.max_force_error,
        );
        // The tries: `count` sub-steps (what the limits ask), then twice as many while a
        // sub-step's estimated error is above the tolerance and the solves of the tries
        // from `count` on stay within `max_count` (a step costs at most `max_count`
        // solves) and within `dt / MIN_SUBSTEP` (no sub-step is shorter than
        // `fiber_step::MIN_SUBSTEP`). Under a work budget they are preceded by one solve
        // over the whole step, then 2, 4, … sub-steps up to `count`: each try either
        // completes or is stopped, and a stopped try falls back to the last completed
        // one (a coarse try that finds no equilibrium gives way to the next, finer one),
        // so the sequence of tries does not depend on the budget — a larger budget
        // completes the same tries and perhaps more, never refuses a step a smaller one
        // accepts, and one that pays for them all gives the unbudgeted step's result.
        let budgeted = self.settings.solver.max_work != u32::MAX;
        let first = if budgeted { 1 } else { count };
        let (mut tried, mut planned, mut solves) = (first, 0, 0);
        let mut best: Option<Completed<T, N, E, J>> = None;
        let done = loop {
            solves += tried;
            if tried >= count {
                planned += tried;
            }
            // An error estimate only where a finer try could follow; without one the step
            // stands, whatever the tolerance holds (one overwritten to a negative number
            // would otherwise retry for ever).
            let estimate = tried >= count && planned + 2 * tried <= limit;
            let resolved = resolved && tried >= count;
            match self.take_substeps(&steps, tried, resolved, estimate, &mut work) {
                Ok((torque, activation, error)) => {
                    let finer = if tried < count {
                        (2 * tried).min(count)
                    } else if estimate && error > tolerance {
                        2 * tried
                    } else {
                        break Ok((torque, activation));
                    };
                    best = Some(self.completed(torque, activation));
                    self.roll_back(&undo, &target, kept);
                    tried = finer;
                }
                // A try short of the count the limits ask (a budget's coarse start) that
                // found no equilibrium: the finer ones may, as the unbudgeted step's do.
                Err(e) if tried < count && !matches!(e, Error::WorkSpent { .. }) => {
                    self.roll_back(&undo, &target, kept);
                    tried = (2 * tried).min(count);
                }
                Err(e) => match best {
                    Some(b) => {
                        self.roll_back(&undo, &target, kept);
                        self.restore_completed(&b);
                        break Ok((b.torque, b.activation));
                    }
                    None => break Err(e),
                },
            }
        };
        match done {
            Ok((torque, activation)) => {
                for (i, p) in posture.start.iter().enumerate() {
                    if let Some(p) = p {
                        self.posture_before.set_node(i, *p);
                    }
                }
                self.posture_dt = dt;
                self.stepped = true;
                let muscles = Some((&activation, &excitation));
                self.path_outputs = self.spare();
                Ok(self.publish(time, torque, muscles, solves as u32, &work))
            }
            Err(e) => {
                self.roll_back(&undo, &target, kept);
                Err(e)
            }
        }
    }

    /// What a completed try of a step left (its result in the spare outputs, the fiber
    /// state and history, the path, the muscles' drives), to fall back to when a finer try
    /// fails.
    fn completed(&self, torque: [T; J], activation: [T; E]) -> Completed<T, N, E, J> {
        let mut drives: [Option<(T, FiberMotion<T>)>; E] = [None; E];
        for (i, d) in drives
            .iter_mut()
            .enumerate()
            .take(self.network.elements().len())
        {
            *d = self.network.muscle_drive(i);
        }
        Completed {
            solution: self.outputs[self.spare()].solution,
            torque,
            activation,
            drives,
            fibers: (
                self.fiber_state,
                self.fiber_before,
                self.fiber_dt,
                self.path,
            ),
        }
    }

    /// Puts back the state a completed try left ([`Simulator::completed`]), after a roll
    /// back: its drives, fibers and path, and its solution into the spare outputs, field by
    /// field (a whole `Solution` written there would bring its copy's padding bytes,
    /// `crate::layout`).
    fn restore_completed(&mut self, b: &Completed<T, N, E, J>) {
        self.network.restore_muscle_drives(&b.drives);
        (
            self.fiber_state,
            self.fiber_before,
            self.fiber_dt,
            self.path,
        ) = b.fibers;
        let spare = self.spare();
        self.outputs[spare].solution.assign(&b.solution);
    }

    /// Takes `count` equal sub-steps of the step `steps` describes (BDF2 where `resolved`,
    /// else backward Euler); returns the joint torques and activations at its end, and
    /// (with `estimate`, else 0) the largest estimated error of a sub-step
    /// ([`Simulator::fiber_error`]). On `Err` the simulator is part-way and must be rolled
    /// back ([`Simulator::roll_back`]).
    fn take_substeps(
        &mut self,
        steps: &Substeps<'_, T, N, E>,
        count: usize,
        resolved: bool,
        estimate: bool,
        work: &mut Work,
    ) -> Result<([T; J], [T; E], T), Error> {
        let h = steps.dt / T::from_usize(count);
        let spare = self.spare();
        let mut torque = [T::ZERO; J];
        let mut activation = *steps.from;
        let mut error = T::ZERO;
        // Which elements are slack at the path's newest point: the last step's end.
        let mut slack = *steps.slack;
        for j in 1..=count {
            // The sub-step's own work (activations, fiber motion, error estimate, the
            // predictor) is a unit, so that a call's cost is a fixed part and its units.
            if !work.take() {
                return Err(Error::WorkSpent {
                    budget: self.settings.solver.max_work,
                });
            }
            let mut predicted = [None; E];
            if estimate {
                for (i, p) in predicted
                    .iter_mut()
                    .enumerate()
                    .take(self.network.elements().len())
                {
                    *p = self.fiber_prediction(i, h);
                }
            }
            if count == 1 {
                activation = *steps.to;
            } else {
                self.advance_activations(&mut activation, steps.excitation, h)?;
            }
            if j < count {
                let at = steps.posture.at(T::from_usize(j) / T::from_usize(count));
                self.network.set_held_positions(&at)?;
            } else {
                // The last sub-step ends at the posture the inputs set, exactly.
                self.network.set_held_positions(steps.target)?;
            }
            self.drive_muscles(&activation, h, resolved)?;
            torque = self.solve_along_path(h, spare, work)?;
            error = error.max(self.fiber_error(&predicted, spare));
            self.keep_fiber_state(spare, Some(h));
            self.extend_path(h, spare, &mut slack);
        }
        Ok((torque, activation, error))
    }

    /// Muscle `element`'s fiber length `h` after the last sub-step as its history predicts
    /// it ([`fiber_step::predict`]), when that history is a BDF2 one.
    fn fiber_prediction(&self, element: usize, h: T) -> Option<T> {
        let (_, motion) = self.network.muscle_drive(element)?;
        fiber_step::predict(
            self.fiber_state[element],
            self.fiber_before[element],
            self.fiber_dt,
            motion,
            h,
        )
    }

    /// The largest estimated error of the sub-step just solved into the outputs `spare`
    /// ([`fiber_step::force_error`]), as a fraction of each muscle's F_max.
    fn fiber_error(&self, predicted: &[Option<T>; E], spare: usize) -> T {
        let mut worst = T::ZERO;
        for ((p, e), l) in predicted
            .iter()
            .zip(self.network.elements())
            .zip(self.outputs[spare].solution.fiber_length.iter())
        {
            if let (Some(p), Law::Thelen2003Muscle { muscle, .. }) = (p, &e.law) {
                worst = worst.max(fiber_step::force_error(muscle, *l, *p));
            }
        }
        worst
    }

    /// Puts back what a step changed: the muscles' drives, the posture the inputs set, the
    /// fiber state and history, and the path.
    fn roll_back(
        &mut self,
        drives: &[Option<(T, FiberMotion<T>)>; E],
        target: &HeldPositions<T, N>,
        kept: ([T; E], [T; E], T, Path<T, N>),
    ) {
        self.network.restore_muscle_drives(drives);
        // Positions the inputs set, valid when they were set: this cannot fail.
        let _ = self.network.set_held_positions(target);
        (
            self.fiber_state,
            self.fiber_before,
            self.fiber_dt,
            self.path,
        ) = kept;
    }

    /// Advances each muscle's activation in `activation` over `dt` at `excitation`.
    fn advance_activations(
        &self,
        activation: &mut [T; E],
        excitation: &[T; E],
        dt: T,
    ) -> Result<(), Error> {
        for ((act, u), e) in activation
            .iter_mut()
            .zip(excitation.iter())
            .zip(self.network.elements())
        {
            if is_muscle(&e.law) {
                *act = self.settings.activation.advance(*act, *u, dt)?;
            }
        }
        Ok(())
    }

    /// How many sub-steps a step of `dt` takes, and whether they resolve it
    /// ([`FiberSubsteps::count`]; one without force–velocity), when the activations go
    /// `from` → `to` and the held nodes move by `posture`.
    fn substep_count(
        &self,
        from: &[T; E],
        to: &[T; E],
        posture: &PostureMotion<T, N>,
        dt: T,
    ) -> (usize, bool) {
        if self.settings.fiber_dynamics != FiberDynamics::ForceVelocity {
            return (1, true);
        }
        let mut change = T::ZERO;
        for (a, b) in from.iter().zip(to.iter()) {
            change = change.max((*b - *a).abs());
        }
        let mut shortest = T::MAX_FINITE;
        for e in self.network.elements() {
            if let Law::Thelen2003Muscle { muscle, .. } = &e.law {
                shortest = shortest.min(muscle.optimal_fiber_length);
            }
        }
        let (count, resolved) = self.settings.fiber_substeps.count(
            change,
            posture.largest_move(),
            shortest,
            dt,
            self.fiber_dt,
        );
        (count as usize, resolved)
    }

    /// The held nodes' motion over a step of `dt` that ends at `target`: the inputs are
    /// taken as samples of a smooth motion, interpolated by the quadratic through the
    /// samples at the last two steps' starts and `target` (with none before the last, from
    /// rest: the last position and zero velocity there, the start of a motion from
    /// standstill; the same where this step is more than [`fiber_step::MAX_STEP_RATIO`]
    /// times the last, as for the fibers' BDF2). Samples, not the last sub-steps: a
    /// quadratic through the last sub-step would take the last step's end slope, its own
    /// interpolation's, as the next step's start, and a jump would swing the held nodes
    /// mid-step in alternating directions, decaying by (1 − r)/(1 + r) a step for
    /// sub-steps r of the step (7/9 for 8), a force that rang for a dozen steps.
    fn posture_motion(&self, target: &HeldPositions<T, N>, dt: T) -> PostureMotion<T, N> {
        let mut m = PostureMotion {
            start: *target,
            change: [[T::ZERO; 2]; N],
            curvature: [[T::ZERO; 2]; N],
        };
        let Some((_, last)) = self.path.point(0) else {
            return m;
        };
        // The sample before, r steps of `dt` earlier: none at rest (`posture_dt` 0, which
        // no `dt` is within twice of), and none after a step less than half this one. The
        // quadratic's start slope is the last step's move over r, so a jump within 0.2 ms
        // before a 20 ms step swung the joint 10 rad away mid-step, through postures where
        // the human PDM's implant flips (1.2 % of the steps of random walks with step
        // lengths from 0.2 to 50 ms refused in f64, none at any fixed length).
        let before = (dt <= T::from_f64(fiber_step::MAX_STEP_RATIO) * self.posture_dt)
            .then_some((self.posture_dt / dt, &self.posture_before));
        for (i, p) in m.start.iter_mut().enumerate() {
            if let Some(p) = p {
                let q = last.node(i);
                for k in 0..2 {
                    let d = p[k] - q[k];
                    m.change[i][k] = d;
                    // Newton's form through (−r, b), (0, q), (1, target) in units of the
                    // step: q + s·d + s(s − 1)·(d − (q − b)/r)/(1 + r); from rest the
                    // slope at 0 is zero: q + s²·d.
                    m.curvature[i][k] = match before {
                        Some((r, b)) => (d - (q[k] - b.node(i)[k]) / r) / (T::ONE + r),
                        None => d,
                    };
                    p[k] = q[k];
                }
            }
        }
        m
    }

    /// The time after a step of `dt`, or why `dt` is refused: at least [`MIN_DT`] (below it
    /// the fiber velocity, length change / dt, overflows), at most [`MAX_DT`], and not past
    /// [`MAX_TIME`] (the double-word time resolves 10 ms steps up to there, also in f32).
    fn advanced_time(&self, dt: T) -> Result<Time<T>, Error> {
        let dt = finite("dt (s)", dt)?;
        if !(dt >= T::from_f64(MIN_DT)) || !(dt <= T::from_f64(MAX_DT)) {
            return Err(Error::OutOfRange {
                field: "dt (s)",
                value: dt.to_f64(),
                min: MIN_DT,
                max: MAX_DT,
            });
        }
        let time = self.out().time.advanced(dt);
        if !(time.high <= T::from_f64(MAX_TIME)) {
            return Err(Error::OutOfRange {
                field: "time after the step (s)",
                value: time.seconds(),
                min: 0.0,
                max: MAX_TIME,
            });
        }
        Ok(time)
    }

    /// The equilibrium `dt` after the path's newest point, of the network as it now is,
    /// into the outputs `spare`: from the path's extrapolation when it predicts the held
    /// nodes; should that solve fail, once more from the last equilibrium (the start
    /// without a predictor), so the predictor never loses a step. The path's parameters
    /// are times relative to its newest point (0), so they stay exact in f32 however long
    /// the simulation runs.
    fn solve_along_path(&mut self, dt: T, spare: usize, work: &mut Work) -> Result<[T; J], Error> {
        let mut predicted = DofVector::filled(T::ZERO);
        let through = if self.has_muscles {
            self.path.predict_into(dt, &self.network, &mut predicted)
        } else {
            self.path
                .predict_along_posture_into(&self.network, &mut predicted)
        };
        let last = self.path.point(0).map(|p| &p.1);
        let start = if through > 1 { Some(&predicted) } else { last };
        let first = equilibrium(
            &self.settings,
            self.joints.held(),
            &self.network,
            start,
            work,
            &mut self.outputs[spare].solution,
        );
        if first.is_err() && through > 1 && !work.is_spent() {
            // A failed extrapolated start is tried again from the newest equilibrium, unless
            // the path holds a NaN (only a stray write makes one, and the predictor then
            // starts at NaN): that failure is the damage, not a start to recover from.
            if !self.path.is_finite() {
                return Err(Error::Damaged {
                    field: "predictor path (a point is not finite)",
                });
            }
            equilibrium(
                &self.settings,
                self.joints.held(),
                &self.network,
                last,
                work,
                &mut self.outputs[spare].solution,
            )
        } else {
            first
        }
    }

    /// Sets each muscle's activation and, with force–velocity, its fiber motion over a step
    /// of `dt` from the fiber lengths the last steps ended at ([`fiber_step::motion`]), or,
    /// not `resolved`, by backward Euler.
    fn drive_muscles(&mut self, activation: &[T; E], dt: T, resolved: bool) -> Result<(), Error> {
        for (i, ((act, now), before)) in activation
            .iter()
            .zip(self.fiber_state.iter())
            .zip(self.fiber_before.iter())
            .enumerate()
            .take(self.network.elements().len())
        {
            if self.network.muscle_drive(i).is_none() {
                continue;
            }
            self.network.set_activation(i, *act)?;
            if self.settings.fiber_dynamics == FiberDynamics::ForceVelocity {
                let history = if resolved {
                    self.fiber_dt
                } else {
                    T::from_f64(fiber_step::NO_HISTORY)
                };
                let motion = fiber_step::motion(*now, *before, history, dt);
                self.network.set_fiber_motion(i, motion)?;
            }
        }
        Ok(())
    }

    /// Re-solves the equilibrium at the current time after inputs changed (a joint angle,
    /// an endpoint position, an activation) without advancing time: the outputs then
    /// reflect the inputs, as a co-simulation importer expects before the next step.
    ///
    /// What it solves is the instant response: each muscle keeps its activation and, with
    /// force–velocity, its fiber velocity at the end of the last step (`f_v` frozen,
    /// [`FiberMotion::Steady`]); the fiber length settles elastically. So it is a function
    /// of the state and the inputs alone, not of the last step's size, and with the inputs
    /// unchanged it gives the last step's outputs again (the same balance). Before the
    /// first step it is the isometric equilibrium, and it sets the initial state there;
    /// after a step only the outputs change — the next step still starts from the state
    /// the last step ended in, so reading outputs never alters the trajectory. An
    /// excitation acts only through the activation ODE, at the next step. On `Err` nothing
    /// changes.
    pub fn refresh(&mut self) -> Result<&Outputs<T, N, E, J>, Error> {
        let warm = self.out().solution.positions;
        let spare = self.spare();
        // Refreshed again since the last step: the spare outputs are the path's (the last
        // step's), whose slack flags this solve overwrites; they move to the outputs it
        // leaves (the last refresh's), or back if it fails.
        let path_flags = (spare == self.path_outputs).then(|| self.path_slack());
        let (solved, work) = self.solve_into(&warm, spare, true);
        if let Some(flags) = path_flags {
            let keeper = if solved.is_ok() { self.current } else { spare };
            self.outputs[keeper].solution.slack = flags;
            self.path_outputs = keeper;
        }
        let torque = solved?;
        if !self.stepped {
            self.keep_fiber_state(spare, None);
            self.path = Path::starting_at(T::ZERO, &self.outputs[spare].solution.positions);
            self.path_outputs = spare;
        }
        let (time, activation, excitation) = (
            self.out().time,
            self.out().activation,
            self.out().excitation,
        );
        Ok(self.publish(time, torque, Some((&activation, &excitation)), 1, &work))
    }

    /// The equilibrium at the inputs as they are into the outputs `into` (in place: a whole
    /// new `Solution` written there would bring its copy's padding, `crate::layout`), from
    /// `warm`, each muscle's fiber moving as it is set or, with `steady`, steadily as a
    /// refresh solves ([`Simulator::steady_fibers`], the drives put back after); the torques
    /// and the work spent.
    pub(super) fn solve_into(
        &mut self,
        warm: &DofVector<T, N>,
        into: usize,
        steady: bool,
    ) -> (Result<[T; J], Error>, Work) {
        let kept = if steady {
            self.steady_fibers()
        } else {
            [None; E]
        };
        let mut work = Work::new(self.settings.solver.max_work);
        let solved = equilibrium(
            &self.settings,
            self.joints.held(),
            &self.network,
            Some(warm),
            &mut work,
            &mut self.outputs[into].solution,
        );
        self.network.restore_muscle_drives(&kept);
        (solved, work)
    }

    /// The outputs `into` as one evaluation at `positions` gives them ([`evaluate_at`]: a
    /// restored state's, whose positions a solve reached), each muscle's fiber as set or,
    /// with `steady`, as a refresh solved it; the torques and the work spent (one unit).
    pub(super) fn evaluate_into(
        &mut self,
        positions: &DofVector<T, N>,
        into: usize,
        steady: bool,
    ) -> ([T; J], Work) {
        let kept = if steady {
            self.steady_fibers()
        } else {
            [None; E]
        };
        let mut work = Work::new(self.settings.solver.max_work);
        let out = &mut self.outputs[into].solution;
        evaluate_at(
            &self.network,
            positions,
            &self.settings.solver,
            &mut work,
            out,
        );
        self.network.restore_muscle_drives(&kept);
        let torque = joint_torques(self.joints.held(), &self.outputs[into].solution.reaction);
        (torque, work)
    }

    /// Sets each muscle's fiber moving steadily at the velocity its last sub-step ended
    /// with (its f_v's argument), as a refresh solves; returns the drives it replaced, for
    /// [`Network::restore_muscle_drives`] after the solve.
    pub(super) fn steady_fibers(&mut self) -> [Option<(T, FiberMotion<T>)>; E] {
        let mut kept: [Option<(T, FiberMotion<T>)>; E] = [None; E];
        for (i, k) in kept
            .iter_mut()
            .enumerate()
            .take(self.network.elements().len())
        {
            if let Some(
                drive @ (
                    a,
                    FiberMotion::Implicit {
                        anchor_length,
                        step,
                    },
                ),
            ) = self.network.muscle_drive(i)
            {
                let velocity = (self.fiber_state[i] - anchor_length) / step;
                self.network
                    .restore_muscle_drive(i, (a, FiberMotion::Steady { velocity }));
                *k = Some(drive);
            }
        }
        kept
    }

    /// Whether a step has been taken since the simulator was made, reset or loaded at
    /// time 0: before it, [`Simulator::refresh`] sets the initial state from the inputs.
    pub fn has_stepped(&self) -> bool {
        self.stepped
    }

    /// Back to the state [`Simulator::new`] made (time 0, initial activations and
    /// excitations, joints at 0°, the initial equilibrium). The model's constants are
    /// checked first ([`Simulator::check_constants`]): a reset rebuilds from them and
    /// takes their checksum again, so one from a changed constant would make the change
    /// the model for good.
    pub fn reset(&mut self) -> Result<(), Error> {
        self.check_constants()?;
        *self = Self::build(self.initial, self.joints, self.settings)?;
        Ok(())
    }

    /// The outputs of the last step (or of the start).
    pub fn outputs(&self) -> &Outputs<T, N, E, J> {
        self.out()
    }
    /// The network in its current posture.
    pub fn network(&self) -> &Network<T, N, E> {
        &self.network
    }
    /// Whether the network has a muscle (then a step advances activations and fibers).
    pub fn has_muscles(&self) -> bool {
        self.has_muscles
    }
    /// The settings it was built with.
    pub fn settings(&self) -> &SimulatorSettings<T> {
        &self.settings
    }
    /// Number of joints.
    pub fn joint_count(&self) -> usize {
        self.joints.held().len()
    }
    /// Joint `joint`'s angle as last set, radians (0 beyond the joint count).
    pub fn joint_angle(&self, joint: usize) -> T {
        self.joint_angle.get(joint).copied().unwrap_or(T::ZERO)
    }
    /// The force one held node receives from the network (the negative of its support
    /// reaction): what a force sensor at that endpoint reads.
    pub fn endpoint_force(&self, node: usize) -> Result<[T; 2], Error> {
        let count = self.network.nodes().len();
        match self.network.nodes().get(node) {
            Some(n) if n.fixed => {
                let r = self.out().solution.reaction.node(node);
                Ok([-r[0], -r[1]])
            }
            Some(_) => Err(Error::WrongNode {
                node,
                why: "is not a held node (only a held node has a support reaction)",
            }),
            None => Err(Error::IndexOutOfRange {
                field: "node",
                index: node,
                limit: count,
            }),
        }
    }
    /// `Err(Error::Damaged)` naming the first impossible count or index in the simulator —
    /// in its network or initial network, their node and element counts differing, the
    /// joint count, a joint's node beyond the nodes, the solver's iteration or work limit or
    /// the fiber sub-step limit outside its range, the current output buffer other than 0 or 1,
    /// the predictor's path — else `Ok`. No method produces one: it means the simulator's
    /// memory was overwritten (a stray write from elsewhere in a C program), and every
    /// other method may then give wrong answers. Cheap (a pass over the elements), so a
    /// caller that shares memory with other code can check before each call, as the C ABI
    /// does. Numbers are not checked: any value is a possible one.
    pub fn check_integrity(&self) -> Result<(), Error> {
        let damaged = |field| Err(Error::Damaged { field });
        if let Some(field) = self.network.damage().or(self.initial.damage()) {
            return damaged(field);
        }
        let (nodes, elements) = (self.network.nodes().len(), self.network.elements().len());
        if nodes != self.initial.nodes().len() || elements != self.initial.elements().len() {
            return damaged("network counts (differ from the initial network's)");
        }
        if !self.joints.is_sound() {
            return damaged("joint count");
        }
        // The two work bounds of a step: overwritten beyond their range, a step could run
        // for hours instead of failing.
        if !(1..=Settings::<T>::MAX_ITERATIONS).contains(&self.settings.solver.max_iterations) {
            return damaged("solver iteration limit");
        }
        if !(1..=fiber_step::MAX_SUBSTEPS).contains(&self.settings.fiber_substeps.max_count) {
            return damaged("fiber sub-step limit");
        }
        if self.settings.solver.max_work == 0 {
            return damaged("solver work limit");
        }
        if self.joints.held().iter().any(|j| j.node >= nodes) {
            return damaged("joint nodes");
        }
        if self.current > 1 {
            return damaged("current output buffer");
        }
        if self.path_outputs > 1 {
            return damaged("path's output buffer");
        }
        if !self.path.is_sound() {
            return damaged("predictor path");
        }
        self.check_output_time()?;
        if self.has_muscles {
            if let Some(field) = self.network.muscle_number_damage() {
                return damaged(field);
            }
            self.check_fiber_history(self.network.elements().len())?;
        }
        Ok(())
    }

    /// [`Simulator::check_integrity`], then every constant of the model against its
    /// checksum at construction: node layout and loads, element ends, slack lengths and law
    /// constants (of the network as given and of the one solved), joints and settings.
    /// `Err(Error::Damaged)` means a stray write changed one, which would give wrong
    /// answers rather than a crash; a full pass over the model (a 64-bit FNV-1a of every
    /// constant), so a caller runs it as often as its safety case asks, not before every
    /// call. Last, every number of the state within its range
    /// ([`Simulator::check_numbers`]).
    pub fn check_constants(&self) -> Result<(), Error> {
        self.check_integrity()?;
        if self.constants_checksum() != self.constants {
            return Err(Error::Damaged {
                field: "a model constant (the constants' checksum differs from the one at construction)",
            });
        }
        if self.has_muscles != has_muscle_elements(&self.network) {
            return Err(Error::Damaged {
                field: "muscle flag (differs from the network's elements)",
            });
        }
        self.check_numbers()
    }

    /// Whether `element` is a muscle.
    pub fn is_muscle(&self, element: usize) -> bool {
        self.network
            .elements()
            .get(element)
            .is_some_and(|e| e.kind() == ElementKind::Muscle)
    }
}

/// Largest joint angle either way, rad (half a turn: a joint beyond it has wrapped).
pub const MAX_JOINT_ANGLE: f64 = core::f64::consts::PI;

/// Smallest time step `step` accepts (s).
pub const MIN_DT: f64 = 1e-9;

/// Largest time step `step` accepts (s): a thousand seconds between two equilibria is
/// longer than any stimulation or experiment steps, and bounds how far time can jump.
pub const MAX_DT: f64 = 1e3;

/// Latest time a step may reach (s, about 32 years): up to it the simulator's double-word
/// time resolves a 10 ms step in f32 and f64 alike ([`Time`]).
pub const MAX_TIME: f64 = 1e9;

/// How far a held node may be moved from where the model draws it, in multiples of the
/// network's drawn extent (its bounding box's larger side): a tendon stretched beyond ten
/// times the whole network is no posture, and the bound keeps every length and force the
/// solver forms finite.
pub const MAX_REACH: f64 = 10.0;

/// How far a held node may move from where `drawn` (the network as built) draws it,
/// along either axis: [`MAX_REACH`] times the drawn extent (model units). The interval
/// [`Simulator::set_endpoint_position`] enforces, for a shell to declare.
///
/// ```
/// use tendon_core::network::Network;
/// let mut net = Network::<f64, 4, 4>::new();
/// net.add_node(0.0, 0.0, true).unwrap();
/// net.add_node(0.3, 0.1, true).unwrap();
/// assert_eq!(tendon_core::simulator::reach(&net), 3.0);
/// ```
pub fn reach<T: Real, const N: usize, const E: usize>(drawn: &Network<T, N, E>) -> T {
    T::from_f64(MAX_REACH) * drawn_extent(drawn)
}

/// The larger side of the bounding box of `net`'s nodes (0 for a single node).
fn drawn_extent<T: Real, const N: usize, const E: usize>(net: &Network<T, N, E>) -> T {
    let mut nodes = net.nodes().iter();
    let Some(first) = nodes.next() else {
        return T::ZERO;
    };
    let (mut lo, mut hi) = ([first.x, first.y], [first.x, first.y]);
    for n in nodes {
        lo = [lo[0].min(n.x), lo[1].min(n.y)];
        hi = [hi[0].max(n.x), hi[1].max(n.y)];
    }
    (hi[0] - lo[0]).max(hi[1] - lo[1])
}

#[cfg(test)]
mod tests {
    use super::{Simulator, SimulatorSettings};
    use crate::network::{ElementKind, Network};
    use crate::posture::{Action, Joint};
    use crate::Error;

    /// A load hung from two held nodes by two tendons (a V), with no joint.
    /// The held nodes through a step move along the quadratic through the samples at the
    /// last two steps' starts and the target (Lagrange's form, written out here), and from
    /// rest (or after a step less than half this one) along `q + s²·d`; free nodes are not
    /// held.
    #[test]
    fn the_posture_moves_along_the_quadratic_through_the_last_samples() -> Result<(), Error> {
        let mut sim = hanging()?;
        let (dt0, dt1) = (0.01, 0.004);
        let xs = [2.0, 2.3, 2.45, 2.9];
        // The held node b moves along a line from where it is drawn, (2, 0).
        let y = |x: f64| 0.25 * (x - 2.0);
        let held = |sim: &Simulator<f64, 4, 4, 2>, x: f64| {
            let mut t = sim.network.held_positions();
            t[1] = Some([x, y(x)]);
            t
        };
        // From rest: one equilibrium on record.
        let target = held(&sim, xs[1]);
        let m = sim.posture_motion(&target, dt0);
        for s in [0.0, 0.25, 0.5, 1.0] {
            let p = m.at(s)[1].ok_or(Error::NotAMuscle { element: 1 })?;
            let want = xs[0] + s * s * (xs[1] - xs[0]);
            assert!((p[0] - want).abs() < 1e-15 && (p[1] - y(want)).abs() < 1e-15);
            assert_eq!(m.at(s)[0], Some([0.0, 0.0]));
            assert_eq!(m.at(s)[2], None);
        }
        assert!((m.largest_move() - (xs[1] - xs[0])).abs() < 1e-15);
        // Two steps on (a network without muscles: one solve each), then the quadratic
        // through the samples at the last two steps' starts (at −dt1 and 0) and the
        // target. Without muscles a step keeps no sample (it takes no sub-steps for the
        // posture to move through): set here as a step with muscles leaves it.
        sim.set_endpoint_position(1, xs[1], y(xs[1]))?;
        sim.step(dt0)?;
        sim.set_endpoint_position(1, xs[2], y(xs[2]))?;
        sim.step(dt1)?;
        assert_eq!(sim.posture_dt, 0.0);
        sim.posture_before.set_node(1, [xs[1], y(xs[1])]);
        sim.posture_dt = dt1;
        let (t_prev, t_now) = (-dt1, 0.0);
        let target = held(&sim, xs[3]);
        let lagrange = |t: f64, t_next: f64| {
            let (a, b, c) = (t_prev, t_now, t_next);
            xs[1] * (t - b) * (t - c) / ((a - b) * (a - c))
                + xs[2] * (t - a) * (t - c) / ((b - a) * (b - c))
                + xs[3] * (t - a) * (t - b) / ((c - a) * (c - b))
        };
        // Up to twice the last step (0.008 exactly) the quadratic; beyond it from rest
        // again, `q + s²·d` (the last step's move over a step so much shorter would be a
        // start slope that swings the node far past the samples).
        for (t_next, quadratic) in [(0.007, true), (0.008, true), (0.0081, false)] {
            let m = sim.posture_motion(&target, t_next);
            for s in [0.0, 0.3, 0.5, 0.9, 1.0] {
                let p = m.at(s)[1].ok_or(Error::NotAMuscle { element: 1 })?;
                let want = if quadratic {
                    lagrange(s * t_next, t_next)
                } else {
                    xs[2] + s * s * (xs[3] - xs[2])
                };
                assert!(
                    (p[0] - want).abs() < 1e-13,
                    "{t_next} {s}: {} vs {want}",
                    p[0]
                );
                assert!(
                    (p[1] - y(want)).abs() < 1e-13,
                    "{t_next} {s}: {} vs {}",
                    p[1],
                    y(want)
                );
            }
        }
        Ok(())
    }

    fn hanging() -> Result<Simulator<f64, 4, 4, 2>, Error> {
        let mut net = Network::new();
        let a = net.add_node(0.0, 0.0, true)?;
        let b = net.add_node(2.0, 0.0, true)?;
        let c = net.add_node(1.0, -1.0, false)?;
        net.add_element(a, c, 10.0, ElementKind::Tendon)?;
        net.add_element(b, c, 10.0, ElementKind::Tendon)?;
        net.set_load(c, 0.0, -1.0)?;
        Simulator::new(net, &[], SimulatorSettings::default())
    }

    /// The path starts afresh where a linear tendon goes slack or taut (a kink of the
    /// path) and grows to its three points while none does: the V's held node `b` moved
    /// in a line, then below the load (which then hangs from `a` alone, tendon b–c
    /// slack), then back. A Thelen tendon, whose stiffness starts small, keeps the path.
    #[test]
    fn the_path_starts_afresh_where_a_linear_tendon_goes_slack_or_taut() -> Result<(), Error> {
        // The same V with a Thelen tendon b–c (5 N at 4 % strain), a–c linear and taut.
        let mut thelen = Network::new();
        let (a, b) = (
            thelen.add_node(0.0, 0.0, true)?,
            thelen.add_node(2.0, 0.0, true)?,
        );
        let c = thelen.add_node(1.0, -1.0, false)?;
        thelen.add_element(a, c, 10.0, ElementKind::Tendon)?;
        thelen.add_thelen_tendon(b, c, 5.0, 2.0f64.sqrt())?;
        thelen.set_load(c, 0.0, -1.0)?;
        let moves = [
            ([1.9, 0.0], false, [2, 2]),
            ([1.8, 0.0], false, [3, 3]),
            ([1.7, 0.0], false, [3, 3]),
            ([0.0, -0.5], true, [1, 3]),
            ([0.0, -0.45], true, [2, 3]),
            ([0.0, -0.4], true, [3, 3]),
            ([1.7, 0.0], false, [1, 3]),
        ];
        let mut sims = [
            hanging()?,
            Simulator::new(thelen, &[], SimulatorSettings::default())?,
        ];
        for (law, sim) in sims.iter_mut().enumerate() {
            assert_eq!(sim.path.len(), 1);
            for (b, slack, points) in moves {
                sim.set_endpoint_position(1, b[0], b[1])?;
                let out = sim.step(0.01)?;
                assert_eq!(out.solution.slack[..2], [false, slack], "b at {b:?}");
                assert_eq!(sim.path.len(), points[law], "b at {b:?}");
            }
        }
        Ok(())
    }

    /// A network of tendons has no muscle (its steps skip the muscles' bookkeeping); one
    /// muscle element makes one.
    #[test]
    fn the_muscle_flag_follows_the_elements() -> Result<(), Error> {
        let sim = hanging()?;
        assert!(!sim.has_muscles && !super::has_muscle_elements(&sim.network));
        let mut net = sim.network;
        let m = crate::muscle::thelen2003::Thelen2003::new(300.0, 0.08, 0.2, 0.0)?;
        let d = net.add_node(1.0, -2.0, true)?;
        net.add_muscle(2, d, m, 0.5, false)?;
        assert!(super::has_muscle_elements(&net));
        Ok(())
    }

    /// A reset rebuilds from the model's constants and takes their checksum again: after a
    /// stray write into one (here a load of the initial network) it refuses, instead of
    /// making the change the model for good.
    #[test]
    fn a_reset_does_not_make_a_changed_constant_the_model() -> Result<(), Error> {
        let mut sim = hanging()?;
        sim.step(1e-3)?;
        sim.reset()?;
        sim.initial.set_load(2, 0.0, -2.0)?;
        let damaged = Err(Error::Damaged {
            field:
                "a model constant (the constants' checksum differs from the one at construction)",
        });
        assert_eq!(sim.reset(), damaged);
        assert_eq!(sim.check_constants(), damaged);
        Ok(())
    }

    /// A step's tries stop where no finer one fits the budget, whatever the error tolerance
    /// holds: one overwritten to a negative number (no error is below it) gives steps of at
    /// most `max_count` solves, not endless retries.
    #[test]
    fn a_step_stays_within_its_budget_whatever_the_tolerance() -> Result<(), Error> {
        use crate::muscle::thelen2003::Thelen2003;
        let m = Thelen2003::new(300.0, 0.08, 0.2, 0.0)?;
        let mut net = Network::<f64, 4, 4>::new();
        let o = net.add_node(0.0, 0.0, true)?;
        let j = net.add_node(0.08, 0.0, false)?;
        let t = net.add_node(0.29, 0.0, true)?;
        net.add_muscle(o, j, m, 0.05, false)?;
        net.add_thelen_tendon(j, t, 300.0, 0.2)?;
        let mut sim = Simulator::<f64, 4, 4, 1>::new(net, &[], SimulatorSettings::default())?;
        sim.settings.fiber_substeps.max_force_error = -1.0;
        sim.set_excitation(0, 1.0)?;
        for _ in 0..3 {
            let solves = sim.step(0.02)?.solves;
            assert!((1..=16).contains(&solves), "{solves}");
        }
        Ok(())
    }

    /// Every method keeps the constants' checksum (they change only state), and a changed
    /// constant anywhere — a load, a drawn position, a slack length's element, a joint, a
    /// setting — is found, where the integrity check (counts and indices) finds none.
    #[test]
    fn the_constants_checksum_survives_every_method_and_finds_each_changed_constant(
    ) -> Result<(), Error> {
        let mut sim = hanging()?;
        assert_eq!(sim.check_constants(), Ok(()));
        sim.set_endpoint_position(1, 2.1, 0.1)?;
        sim.step(1e-3)?;
        sim.refresh()?;
        let mut state = [0u8; 4096];
        let n = sim.snapshot(&mut state)?;
        sim.step(1e-3)?;
        sim.restore(&state[..n])?;
        sim.reset()?;
        sim.step(1e-3)?;
        assert_eq!(sim.check_constants(), Ok(()));
        // The same hanging network with a stiffer second tendon, whose networks stand in
        // for a stray write into an element's law constant.
        let stiffer = {
            let mut net = Network::new();
            net.add_node(0.0, 0.0, true)?;
            net.add_node(2.0, 0.0, true)?;
            net.add_node(1.0, -1.0, false)?;
            net.add_element(0, 2, 10.0, ElementKind::Tendon)?;
            net.add_element(1, 2, 10.5, ElementKind::Tendon)?;
            net.set_load(2, 0.0, -1.0)?;
            Simulator::<f64, 4, 4, 2>::new(net, &[], SimulatorSettings::default())?
        };
        type Change<'a> = dyn Fn(&mut Simulator<f64, 4, 4, 2>) -> Result<(), Error> + 'a;
        let changed: [&Change<'_>; 7] = [
            &|s| {
                s.network = stiffer.network;
                Ok(())
            },
            &|s| {
                s.initial = stiffer.initial;
                Ok(())
            },
            &|s| s.network.set_load(2, 0.0, -1.5),
            &|s| s.initial.set_position(2, 1.0, -1.1),
            &|s| s.initial.set_load(2, 0.1, -1.0),
            &|s| {
                s.settings.solver.relative_tolerance *= 2.0;
                Ok(())
            },
            &|s| {
                s.settings.activation.activation_time_constant *= 2.0;
                Ok(())
            },
        ];
        for (i, change) in changed.iter().enumerate() {
            let mut s = sim;
            change(&mut s)?;
            assert_eq!(s.check_integrity(), Ok(()), "change {i}");
            assert!(
                matches!(s.check_constants(), Err(Error::Damaged { field }) if field.contains("constants")),
                "change {i}"
            );
        }
        Ok(())
    }

    /// The constants the full check holds beside the elements' laws: a strut triangle's
    /// corners and orientation (in either copy of the network), a free node's drawn
    /// coordinates; a valid other value in any of them is found.
    #[test]
    fn a_changed_triangle_or_drawn_free_node_is_found_by_the_full_check() -> Result<(), Error> {
        let net = crate::network::tests::triangle()?;
        let sim = Simulator::<f64, 4, 4, 2>::new(net, &[], SimulatorSettings::default())?;
        assert_eq!(sim.check_constants(), Ok(()));
        let found = |f: &dyn Fn(&mut Simulator<f64, 4, 4, 2>)| {
            let mut s = sim;
            f(&mut s);
            matches!(s.check_constants(), Err(Error::Damaged { .. }))
        };
        /// The triangle in the network as built or in the one solved.
        fn triangle(
            s: &mut Simulator<f64, 4, 4, 2>,
            initial: bool,
        ) -> &mut crate::network::Triangle {
            let n = if initial {
                &mut s.initial
            } else {
                &mut s.network
            };
            &mut n.nodes_and_triangles_mut().1[0]
        }
        for initial in [false, true] {
            assert!(found(&|s| {
                let t = triangle(s, initial);
                (t.p, t.q) = (t.q, t.p);
            }));
            assert!(found(&|s| {
                let t = triangle(s, initial);
                t.counter_clockwise = !t.counter_clockwise;
            }));
        }
        assert!(found(&|s| s.network.nodes_and_triangles_mut().0[2].x = 0.6));
        assert!(found(&|s| s.network.nodes_and_triangles_mut().0[2].y = 1.1));
        Ok(())
    }

    #[test]
    fn a_built_simulator_is_sound_and_each_impossible_count_or_index_is_named() -> Result<(), Error>
    {
        let mut sim = hanging()?;
        sim.step(1e-3)?;
        assert_eq!(sim.check_integrity(), Ok(()));
        let damaged = |f: &dyn Fn(&mut Simulator<f64, 4, 4, 2>)| {
            let mut s = sim;
            f(&mut s);
            match s.check_integrity() {
                Err(Error::Damaged { field }) => Some(field),
                Ok(()) => None,
                Err(e) => panic!("{e:?}"),
            }
        };
        assert_eq!(
            damaged(&|s| *s.network.counts_mut().0 = 5),
            Some("network node count")
        );
        assert_eq!(
            damaged(&|s| *s.initial.counts_mut().1 = 5),
            Some("network element count")
        );
        assert_eq!(
            damaged(&|s| *s.initial.counts_mut().0 = 2),
            Some("network element ends"),
            "the initial network's elements end at node 2"
        );
        assert_eq!(
            damaged(&|s| {
                *s.initial.counts_mut().0 = 4;
            }),
            Some("network counts (differ from the initial network's)")
        );
        assert_eq!(
            damaged(&|s| {
                *s.network.counts_mut().1 = 1;
            }),
            Some("network counts (differ from the initial network's)")
        );
        let joint = |node| Joint {
            node,
            neutral: [2.0, 0.0],
            direction: [0.0, 1.0],
            moment_arm: 1.0,
            action: Action::Extensor,
        };
        assert_eq!(
            damaged(&|s| {
                s.joints.slots[1] = joint(3);
                s.joints.count = 2;
                s.joints.count_check = !2;
            }),
            Some("joint nodes")
        );
        assert_eq!(
            damaged(&|s| {
                s.joints.slots[1] = joint(2);
                s.joints.count = 2;
                s.joints.count_check = !2;
            }),
            None
        );
        assert_eq!(damaged(&|s| s.joints.count = 3), Some("joint count"));
        // Within the slots too: the count disagrees with its copy.
        assert_eq!(
            damaged(&|s| s.joints.count = (s.joints.count + 1) % 2),
            Some("joint count")
        );
        for (n, field) in [
            (0, Some("solver iteration limit")),
            (10_000, None),
            (10_001, Some("solver iteration limit")),
        ] {
            assert_eq!(
                damaged(&|s| s.settings.solver.max_iterations = n),
                field,
                "{n}"
            );
        }
        assert_eq!(
            damaged(&|s| s.settings.solver.max_work = 0),
            Some("solver work limit")
        );
        for (n, field) in [
            (0, Some("fiber sub-step limit")),
            (64, None),
            (65, Some("fiber sub-step limit")),
        ] {
            assert_eq!(
                damaged(&|s| s.settings.fiber_substeps.max_count = n),
                field,
                "{n}"
            );
        }
        assert_eq!(damaged(&|s| s.current = 2), Some("current output buffer"));
        assert_eq!(damaged(&|s| s.current = 1), None);
        assert_eq!(
            damaged(&|s| s.path_outputs = 2),
            Some("path's output buffer")
        );
        assert_eq!(damaged(&|s| s.path_outputs = 1), None);
        Ok(())
    }
}
