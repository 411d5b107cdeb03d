//! The backtracking line search on the energy along a Newton step.

use super::evaluate::{evaluate_into, Evaluation, Laws, Loads};
use crate::dofs::DofVector;
use crate::network::Network;
use crate::real::Real;

/// A backtracking line search along one Newton step (Nocedal & Wright §3.1): what stays
/// the same over its trials.
pub(super) struct LineSearch<'a, T, const N: usize, const E: usize, const M: usize, const P: usize>
{
    pub(super) net: &'a Network<T, N, E>,
    pub(super) loads: &'a Loads<T, P>,
    pub(super) laws: Laws,
    pub(super) free_nodes: &'a [usize],
    pub(super) step: &'a DofVector<T, M>,
    /// The energy's slope along `step`.
    pub(super) slope: T,
}

impl<T: Real, const N: usize, const E: usize, const M: usize, const P: usize>
    LineSearch<'_, T, N, E, M, P>
{
    /// Halves the step factor from 1 until the trial state decreases the energy enough
    /// (Armijo, `c = 1e-4`) or, where the energy is flat to its rounding, has a smaller
    /// residual; leaves that state in `trial` and `trial_ev` and returns its factor, or
    /// `None` after 40 halvings.
    #[inline]
    pub(super) fn run<const F: usize>(
        &self,
        x: &DofVector<T, P>,
        ev: &Evaluation<T, P, F>,
        trial: &mut DofVector<T, P>,
        trial_ev: &mut Evaluation<T, P, F>,
    ) -> Option<T> {
        let mut alpha = T::ONE;
        for _ in 0..40 {
            for (s, &i) in self.step.nodes().iter().zip(self.free_nodes) {
                let p = x.node(i);
                trial.set_node(i, [p[0] + alpha * s[0], p[1] + alpha * s[1]]);
            }
            evaluate_into(self.net, trial, self.loads, self.laws, trial_ev);
            let armijo = trial_ev.energy <= ev.energy + T::from_f64(1e-4) * alpha * self.slope;
            let energy_noise = T::from_f64(64.0)
                * T::EPSILON
                * (ev.energy_magnitude + trial_ev.energy_magnitude + T::ONE);
            let flat = (trial_ev.energy - ev.energy).abs() <= energy_noise;
            let smaller = trial_ev.residual < ev.residual;
            if armijo || (flat && smaller) {
                return Some(alpha);
            }
            alpha *= T::from_f64(0.5);
        }
        None
    }
}
