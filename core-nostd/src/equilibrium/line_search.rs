//! The backtracking line search on the energy along a Newton step.

use super::evaluate::{evaluate_into, Evaluation, Laws, Loads};
use super::Work;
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
    /// `None` after 40 halvings or when `work` has no unit left for the next trial.
    #[inline]
    pub(super) fn run<const F: usize>(
        &self,
        x: &DofVector<T, P>,
        ev: &Evaluation<T, P, F>,
        trial: &mut DofVector<T, P>,
        trial_ev: &mut Evaluation<T, P, F>,
        work: &mut Work,
    ) -> Option<T> {
        let mut alpha = T::ONE;
        for _ in 0..40 {
            if !work.take() {
                return None;
            }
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

#[cfg(test)]
mod tests {
    //! A tendon along x pulled along itself: along a step `s` (in units of the Newton step)
    //! the energy is the quadratic `E(α) = E₀ − 10·s·α + 5·s²·α²`, so Armijo's condition
    //! with `c = 1e-4`, `E(α) ≤ E₀ + c·α·slope`, holds exactly for `α ≤ 2(1 − c)/s`.
    use super::*;
    use crate::network::ElementKind;

    /// The step factor the search accepts for a step `s` times the Newton step (+1 in x).
    fn accepted(s: f64) -> Option<f64> {
        // Held A at (0, 0); B at (5, 0), tendon k = 10, L₀ = 4 (tension 10), load 20 along
        // x: out of balance by 10, equilibrium at x = 6.
        let mut net: Network<f64, 2, 1> = Network::new();
        net.add_node(0.0, 0.0, true).unwrap();
        net.add_node(5.0, 0.0, false).unwrap();
        net.add_element_with_slack_length(0, 1, 10.0, ElementKind::Tendon, Some(4.0))
            .unwrap();
        net.set_load(1, 20.0, 0.0).unwrap();
        let loads = Loads::of(&net, 1.0);
        let mut x = DofVector::filled(0.0);
        x.set_node(1, [5.0, 0.0]);
        let mut ev: Evaluation<f64, 2, 1> = Evaluation::empty();
        evaluate_into(&net, &x, &loads, Laws::Linear, &mut ev);
        assert_eq!(ev.residual, 10.0);
        let mut step: DofVector<f64, 1> = DofVector::filled(0.0);
        step.set_node(0, [s, 0.0]);
        let search = LineSearch {
            net: &net,
            loads: &loads,
            laws: Laws::Linear,
            free_nodes: &[1],
            step: &step,
            slope: -10.0 * s,
        };
        let (mut trial, mut trial_ev) = (x, Evaluation::empty());
        search.run(&x, &ev, &mut trial, &mut trial_ev, &mut Work::new(u32::MAX))
    }

    #[test]
    fn the_newton_step_is_taken_whole() {
        assert_eq!(accepted(1.0), Some(1.0));
    }

    #[test]
    fn armijo_takes_the_whole_step_up_to_twice_newtons_less_c() {
        // 2(1 − 1e-4) = 1.9998: just below it the whole step, just above it half.
        assert_eq!(accepted(1.99975), Some(1.0));
        assert_eq!(accepted(1.99985), Some(0.5));
        // Four times: E(1/2) = E₀ (no decrease), E(1/4) the minimum.
        assert_eq!(accepted(4.0), Some(0.25));
    }

    #[test]
    fn an_uphill_step_is_refused_after_forty_halvings() {
        assert_eq!(accepted(-1.0), None);
    }
}
