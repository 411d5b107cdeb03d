//! Built-in models: the project's model files (`models/`) as no_std Rust, generated at build
//! time by `build.rs` from the files themselves (the calls `tendon_model::Model::network`
//! makes), so the C ABI's and firmware's built-ins cannot drift from `tendon solve`'s.
#![no_std]
#![forbid(unsafe_code)]

use tendon_core::equilibrium::Settings;
use tendon_core::muscle::thelen2003::Thelen2003;
use tendon_core::network::{ElementKind, Network};
use tendon_core::posture::Joint;
use tendon_core::{Error, Real};

/// What building a built-in model yields besides the network.
pub struct Built<T> {
    /// Joints written to the front of the joint slice.
    pub joints: usize,
    /// Metres per model length unit (`[units] length`, 1 when absent).
    pub length_unit: T,
    /// Solver settings (the file's iteration bound; the precision's default tolerance).
    pub solver: Settings<T>,
}

/// The code `build.rs` writes: the model files' numbers as literals, some of which happen to
/// round to well-known constants (0.318, 1/√2) without being them.
#[allow(clippy::approx_constant)]
mod generated {
    use super::*;
    include!(concat!(env!("OUT_DIR"), "/builtin.rs"));
}
pub use generated::*;
