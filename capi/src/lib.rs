//! C ABI over `tendon-core`, for C/C++ simulators and Cortex-M firmware.
//!
//! Placeholder crate: the C ABI lands with the per-timestep simulator (issue 6). It will be
//! a thin shell over the core; no physics lives here.
#![no_std]
