//! FMI 2.0 / 3.0 co-simulation FMU over `tendon-core`.
//!
//! Placeholder crate: the FMU lands with the per-timestep simulator (issue 5). It will be
//! a thin shell over the core; no physics lives here.
#![forbid(unsafe_code)]
