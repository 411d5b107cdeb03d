//! `tendon-core`: one muscle driving several tendons, solved with the direct stiffness
//! method on a fixed-size planar network.
//!
//! `#![no_std]`, no allocation, no `unsafe`; generic over `f32` and `f64` ([`Real`]).
//! Capacities are const generics, so memory use is static. Data flows one way: a
//! network description ([`network`]) → element stiffness ([`element`]) → assembly and a
//! minimum-norm solve ([`linalg`]) → outputs.
//!
//! [`thesis`] reproduces the seed thesis' appendix F.2 code exactly (its quirks named);
//! [`pchip`] is MATLAB/Octave's `pchip` for the measured muscle table.
//!
//! [`simulator`] is the per-timestep entry point (activation dynamics, FES, posture
//! inputs, equilibrium outputs) that the FMU, the C ABI and firmware call.
#![no_std]
#![forbid(unsafe_code)]
// `!(x > limit)` is how the core refuses NaN along with out-of-range values in one test
// (a NaN compares false); `partial_cmp` would hide that intent, not clarify it.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// The factorisations index several arrays by the same loop counters, as the algorithms are
// written (Golub & Van Loan); iterator chains over four arrays would obscure them.
#![allow(clippy::needless_range_loop)]

pub mod axial;
pub mod continuation;
pub mod dofs;
pub mod element;
pub mod equilibrium;
pub mod error;
pub mod linalg;
pub mod muscle;
pub mod network;
pub mod octave;
pub mod pchip;
pub mod posture;
pub mod real;
pub mod simulator;
pub mod spec;
pub mod thesis;

pub use error::Error;
pub use real::Real;
