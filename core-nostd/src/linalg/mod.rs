//! The linear algebra behind the two modes: [`pinv`], the minimum-norm solve of the
//! thesis replica (MATLAB's `pinv(A) * b`), and [`ldlt`], the block `LDLᵀ` factorisation of
//! the nonlinear mode's Newton steps.

pub mod ldlt;
pub mod pinv;

pub use ldlt::{ldlt_blocks, ldlt_blocks_solve};
pub(crate) use pinv::{
    certified_semidefinite_solve, check_finite, determinate_min_norm_solve, Square,
};
pub use pinv::{min_norm_solve, MinNormSolution, MAX_SWEEPS};
