//! `tendon-core`: one muscle driving several tendons, solved with the direct stiffness
//! method on a fixed-size planar network.
//!
//! `#![no_std]`, no allocation, no `unsafe`; generic over `f32` and `f64` ([`Real`]).
//! Capacities are const generics, so memory use is static. Data flows one way: a model
//! description ([`ModelSpec`]) → a fixed-size [`Network`] → the equilibrium solver
//! ([`solve`]) or the per-timestep [`Simulator`] → outputs.
//!
//! # A network by hand, solved
//!
//! A muscle node hanging from two tendons to two fixed tips, pulled down by 100 N. By
//! symmetry each tendon carries `100 / (2 cos θ)` at its angle θ from the vertical.
//!
//! ```
//! use tendon_core::{solve, ElementKind, Network, Settings};
//!
//! let mut net = Network::<f64, 4, 4>::new();
//! let muscle = net.add_node(0.0, -4.0, false)?;
//! let left = net.add_node(-3.0, 0.0, true)?;
//! let right = net.add_node(3.0, 0.0, true)?;
//! for tip in [left, right] {
//!     // Slack 4.9 against a drawn length of 5: the tendons start taut.
//!     net.add_element_with_slack_length(muscle, tip, 1e5, ElementKind::Tendon, Some(4.9))?;
//! }
//! net.set_load(muscle, 0.0, -100.0)?;
//! let s = solve(&net, None, &Settings::default())?;
//! assert!(s.converged);
//! let [x, y] = s.positions.node(muscle);
//! assert!(x.abs() < 1e-12); // symmetric
//! let cos = -y / (9.0 + y * y).sqrt(); // each stretched tendon's angle from the vertical
//! assert!((s.force[0] - 100.0 / (2.0 * cos)).abs() < 1e-6);
//! # Ok::<(), tendon_core::Error>(())
//! ```
//!
//! # A model stepped in time
//!
//! [`ModelSpec`] is a whole model as data (what a model file or a built-in holds);
//! [`Simulator::from_spec`] builds it ([`ModelSpec::build`]) and steps activation dynamics,
//! joint angles (radians) and the equilibrium; [`Simulator::snapshot`] saves its state (see
//! the [`spec`] module for a spec with joints written out).
//!
//! ```
//! use tendon_core::spec::{ElementSpec, Law, ModelSpec, NodeSpec, SolverSpec, Units};
//! use tendon_core::{Simulator, SimulatorSettings};
//!
//! // A Thelen 2003 muscle (100 N, 5 cm fibers) from a fixed origin to a node held by a
//! // tendon to a fixed tip. Lengths in metres.
//! let nodes = [
//!     NodeSpec { x: 0.0, y: -0.10, fixed: true },
//!     NodeSpec { x: 0.0, y: -0.05, fixed: false },
//!     NodeSpec { x: 0.0, y: 0.0, fixed: true },
//! ];
//! let elements = [
//!     ElementSpec { from: 0, to: 1, law: Law::Thelen2003Muscle {
//!         max_isometric_force: 100.0, optimal_fiber_length: 0.05,
//!         pennation_angle_at_optimal: 0.0, activation: 0.01, tendon_slack_length: None } },
//!     ElementSpec { from: 1, to: 2, law: Law::Tendon { stiffness: 2e4, slack_length: 0.05 } },
//! ];
//! let spec = ModelSpec { nodes: &nodes, elements: &elements, loads: &[], joints: &[],
//!     units: Units::default(), solver: SolverSpec::default() };
//! // The model's own solver settings; `from_spec` builds the network and joints.
//! let settings = SimulatorSettings { solver: spec.solver.settings(), ..Default::default() };
//! let mut sim = Simulator::<f64, 4, 4, 1>::from_spec(&spec, settings)?;
//! let rest = sim.outputs().solution.force[1];
//! sim.set_excitation(0, 1.0)?;
//! for _ in 0..100 {
//!     sim.step(0.001)?; // 100 ms of full excitation
//! }
//! let o = sim.outputs();
//! assert!(o.activation[0] > 0.9 && o.solution.force[1] > rest);
//! // The muscle and the tendon pull on their shared node equally.
//! assert!((o.solution.force[0] - o.solution.force[1]).abs() < 1e-6 * o.solution.force[1]);
//! # Ok::<(), tendon_core::Error>(())
//! ```
//!
//! # The thesis sweep
//!
//! [`thesis`] reproduces the seed thesis' appendix F.2 code exactly (its quirks named);
//! [`pchip`] is MATLAB/Octave's `pchip` for the measured muscle table.
//!
//! ```
//! use tendon_core::pchip::Pchip;
//! use tendon_core::thesis::{sweep, ThesisNetwork, SWEEP_ROWS};
//!
//! // An illustrative muscle force–length table (muscle length → N).
//! let curve = Pchip::<f64, 4>::new(&[1.0, 3.0, 5.0, 7.0], &[0.0, 40.0, 60.0, 20.0])?;
//! let mut rows = 0;
//! sweep(ThesisNetwork::Pdm, &curve, 1.2, |row| {
//!     assert!(row.forces.toe1 >= 0.0 && row.forces.toe2 >= 0.0);
//!     rows += 1;
//! })?;
//! assert_eq!(rows, SWEEP_ROWS);
//! # Ok::<(), tendon_core::Error>(())
//! ```
#![no_std]
#![deny(missing_docs)]
#![forbid(unsafe_code)]
// `!(x > limit)` is how the core refuses NaN along with out-of-range values in one test
// (a NaN compares false); `partial_cmp` would hide that intent, not clarify it.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// The factorisations index several arrays by the same loop counters, as the algorithms are
// written (Golub & Van Loan); iterator chains over four arrays would obscure them.
#![allow(clippy::needless_range_loop)]

pub mod axial;
pub mod bytes;
pub mod continuation;
pub mod dofs;
pub mod element;
pub mod equilibrium;
pub mod error;
pub mod layout;
pub mod linalg;
pub mod muscle;
pub mod network;
pub mod octave;
pub mod pchip;
pub mod posture;
pub mod real;
pub mod simulator;
pub mod single;
pub mod spec;
pub mod thesis;

/// The README's example, run as a doctest so it stays true.
#[cfg(doctest)]
#[doc = include_str!("../../README.md")]
pub struct ReadmeDoctests;

pub use equilibrium::{solve, Settings, Solution};
pub use error::Error;
pub use network::{ElementKind, Network};
pub use posture::{Action, Joint};
pub use real::Real;
pub use simulator::{Outputs, Simulator, SimulatorSettings};
pub use spec::ModelSpec;
