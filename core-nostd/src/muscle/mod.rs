//! Muscles: OpenSim's `Thelen2003Muscle` (Thelen 2003, J Biomech Eng 125:70–77) with its
//! OpenSim 4.6 defaults, force–velocity, first-order activation dynamics, and an FES front end.

pub mod activation;
pub mod fes;
pub mod fiber_step;
pub mod force_velocity;
pub mod thelen2003;
