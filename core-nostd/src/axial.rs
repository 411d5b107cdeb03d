//! Constitutive laws of the axial elements in the nonlinear mode.
//!
//! A tendon is tension-only: with slack length `L₀` and stiffness `k` (force per unit
//! extension, SPEC.md) its tension is `T = k·max(l − L₀, 0)` and its strain energy
//! `U = ½k·max(l − L₀, 0)²`. Because `t ↦ ½k·max(t, 0)²` is convex and non-decreasing
//! and `l = |x_to − x_from|` is convex in the node positions, `U` is convex: a network
//! of tendons under fixed loads has a convex total potential energy, which the solver
//! relies on (issue 3; Pellegrino's cable-net energy formulation). A strut (the PDM
//! implant) takes tension and compression, `T = k·(l − L₀)`; in compression its energy
//! is not convex, and the solver's shift handles the indefinite tangent.

use crate::network::{Element, ElementKind};
use crate::real::Real;

/// The state of one element at length `l`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxialState<T> {
    /// Axial force, tension positive.
    pub tension: T,
    /// `dT/dl`: the material part of the tangent stiffness.
    pub material_stiffness: T,
    /// Strain energy.
    pub energy: T,
    /// A tendon shorter than (or exactly at) its slack length carries nothing.
    pub slack: bool,
}

/// Evaluates the element's law at length `l`.
pub fn evaluate<T: Real>(e: &Element<T>, l: T) -> AxialState<T> {
    let extension = l - e.slack_length;
    let half = T::from_f64(0.5);
    match e.kind {
        ElementKind::Tendon if extension < T::ZERO => {
            AxialState { tension: T::ZERO, material_stiffness: T::ZERO, energy: T::ZERO, slack: true }
        }
        // Exactly at the slack length: no force, but the tangent takes the taut side's
        // stiffness (a valid generalised Hessian at the kink), so that a stress-free
        // start — every thesis posture — gets an exact first Newton step instead of a
        // zero-stiffness one.
        ElementKind::Tendon if extension == T::ZERO => {
            AxialState { tension: T::ZERO, material_stiffness: e.stiffness, energy: T::ZERO, slack: true }
        }
        ElementKind::Tendon | ElementKind::Strut => AxialState {
            tension: e.stiffness * extension,
            material_stiffness: e.stiffness,
            energy: half * e.stiffness * extension * extension,
            slack: false,
        },
    }
}
