//! Built-in models: the project's model files (`models/`) as constant
//! [`ModelSpec`] data, written at build time by `build.rs` from the files themselves, so
//! the C ABI's and the firmware's built-ins are `tendon solve`'s models, built by the same
//! [`ModelSpec::build`].
//!
//! ```
//! use tendon_builtin::{build, MODELS, THESIS_PDM};
//! use tendon_core::network::Network;
//!
//! let mut net = Network::<f32, 16, 16>::new();
//! let mut joints = [None; 4];
//! let built = build(THESIS_PDM, &mut net, &mut joints)?;
//! assert_eq!(built.joints, MODELS[THESIS_PDM as usize].joints.len());
//! # Ok::<(), tendon_core::Error>(())
//! ```
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

use tendon_core::network::Network;
use tendon_core::posture::{Action, Joint};
use tendon_core::spec::{
    Built, ElementSpec, JointSpec, Law, ModelSpec, NodeSpec, SolverSpec, Units,
};
use tendon_core::{Error, Real};

/// The data `build.rs` writes: the model files' numbers as literals, some of which happen to
/// round to well-known constants (0.318, 1/√2) without being them.
#[allow(clippy::approx_constant)]
mod generated {
    use super::*;
    include!(concat!(env!("OUT_DIR"), "/builtin.rs"));
}
pub use generated::*;

/// A built-in model's ids as its file writes them (`3`, `toe1`), index `i` naming item `i`;
/// each string ends in a NUL (for the C ABI), which [`Ids::text`] leaves off.
#[derive(Clone, Copy, Debug)]
pub struct Ids {
    /// Node ids.
    pub nodes: &'static [&'static str],
    /// Element ids.
    pub elements: &'static [&'static str],
    /// Joint ids.
    pub joints: &'static [&'static str],
}

impl Ids {
    /// An id without its NUL.
    pub fn text(id: &'static str) -> &'static str {
        id.strip_suffix('\0').unwrap_or(id)
    }
}

/// Built-in model `index`'s ids; [`Error::IndexOutOfRange`] for an index ≥ [`COUNT`].
pub fn ids(index: u32) -> Result<&'static Ids, Error> {
    IDS.get(index as usize).ok_or(Error::IndexOutOfRange {
        field: "model",
        index: index as usize,
        limit: COUNT as usize,
    })
}

/// Builds built-in model `index` into `net` and the front of `joints`
/// ([`ModelSpec::build`]); [`Error::IndexOutOfRange`] for an index ≥ [`COUNT`].
pub fn build<T: Real, const N: usize, const E: usize>(
    index: u32,
    net: &mut Network<T, N, E>,
    joints: &mut [Option<Joint<T>>],
) -> Result<Built<T>, Error> {
    spec(index)?.build(net, joints)
}

/// Built-in model `index`; [`Error::IndexOutOfRange`] for an index ≥ [`COUNT`].
pub fn spec(index: u32) -> Result<&'static ModelSpec<'static>, Error> {
    MODELS.get(index as usize).ok_or(Error::IndexOutOfRange {
        field: "model",
        index: index as usize,
        limit: COUNT as usize,
    })
}
