//! When a Newton iterate counts as balanced, and when a solve that makes no progress is
//! given up.

use super::evaluate::{stiffest_diagonal, Evaluation};
use super::{Settings, FLOOR_CAP_F32, FLOOR_CAP_F64};
use crate::network::Network;
use crate::real::Real;

/// What the convergence test finds of the current state.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Verdict {
    /// Balanced to the tolerance (plus the rounding floor, or at a kink).
    Balanced,
    /// A force or residual overflowed: never an equilibrium.
    Overflowed,
    /// Not balanced yet.
    Unbalanced,
}

/// What the Newton loop remembers to decide convergence and to give up.
pub(super) struct Progress<T> {
    /// The smallest residual so far, and the iterations since it last fell.
    pub(super) best_residual: T,
    pub(super) stalled: usize,
    /// The lowest energy so far, and the iterations without progress (neither the
    /// residual nor the energy, beyond its rounding, went down enough): the energy is what
    /// the line search lowers, the residual need not fall with it.
    pub(super) best_energy: T,
    pub(super) idle: usize,
    /// The line search's accepted step factor of the last iteration.
    pub(super) last_alpha: T,
    /// The residual the last iteration that counted as progress reached.
    pub(super) progress_residual: T,
    /// The rounding floor may excuse a residual above the tolerance only up to a fixed
    /// fraction of the forces acting, `FLOOR_CAP_F64`/`FLOOR_CAP_F32` of the largest load
    /// or element force: "converged" always means balanced to that, never to a quantity
    /// that grows with stiffness (a 1e308 N/m tendon would otherwise excuse any residual).
    pub(super) floor_cap: T,
}

impl<T: Real> Progress<T> {
    pub(super) fn new() -> Self {
        Progress {
            best_residual: T::MAX_FINITE,
            stalled: 0,
            best_energy: T::MAX_FINITE,
            idle: 0,
            last_alpha: T::ONE,
            progress_residual: T::MAX_FINITE,
            floor_cap: T::from_f64(if T::EPSILON.to_f64() < 1e-10 {
                FLOOR_CAP_F64
            } else {
                FLOOR_CAP_F32
            }),
        }
    }

    /// Records the state `ev` reached and tests its balance.
    #[inline]
    pub(super) fn verdict<const N: usize, const E: usize, const P: usize, const F: usize>(
        &mut self,
        net: &Network<T, N, E>,
        ev: &Evaluation<T, P, F>,
        settings: &Settings<T>,
    ) -> Verdict {
        let res = ev.residual;
        let scale = ev.largest_force;
        // The rounding floor of the residual: one unit of roundoff in a coordinate of
        // size X moves a node by ε·X, which a stiffness k answers with ε·k·X. Stiff
        // elements at small forces (a fiber resisting fast motion, a strut) can put the
        // floor above the relative tolerance in f32; no iteration can go below it.
        let size = ev.size;
        let sixteen_eps = T::from_f64(16.0) * T::EPSILON;
        let tolerance = settings.relative_tolerance * scale;
        // Stagnation at a kink: an equilibrium where a tendon ends within roundoff of its
        // slack length makes Newton flip between the taut and slack tangents; the steps
        // shrink to roundoff and the residual stays at stiffness × roundoff. Three
        // iterations without progress with the residual within 10× the tolerance (plus the
        // roundoff floor): that is the equilibrium, resolved as far as the kink allows.
        let lower_energy = ev.energy
            < self.best_energy - T::from_f64(64.0) * T::EPSILON * (ev.energy_magnitude + T::ONE);
        if res < self.best_residual {
            self.best_residual = res;
            self.stalled = 0;
        } else {
            self.stalled += 1;
        }
        // Progress, for giving up: a residual at least 2⁻¹⁰ of itself below the last
        // progress, or a lower energy from a step the line search cut by less than 2¹⁰.
        // Anything less is creeping: a network pulled towards a node 10⁶⁰ m away lowers its
        // energy and its residual by parts per million at every iteration of a line search
        // 20 halvings deep, and would spend all of `max_iterations` on it (2 450
        // evaluations, 45 ms per failing step of the human PDM; found by the `capi` fuzz
        // target).
        let creeping = self.last_alpha < T::from_f64(1.0 / 1024.0);
        let smaller_residual = res < self.progress_residual * T::from_f64(1.0 - 1.0 / 1024.0);
        if smaller_residual {
            self.progress_residual = res;
        }
        if smaller_residual || (lower_energy && !creeping) {
            self.idle = 0;
        } else {
            self.idle += 1;
        }
        self.best_energy = self.best_energy.min(ev.energy);
        // The rounding floor from the bound decides the test below unless the residual lies
        // between the tolerance and the tolerance plus that floor, or the kink test needs
        // it: only then is the largest diagonal entry summed (same decisions, less work).
        let mut rounding = sixteen_eps * ev.stiffness_bound * size;
        if self.stalled >= 3
            || !rounding.is_finite()
            || (res > tolerance && res <= tolerance + rounding)
        {
            rounding = sixteen_eps * stiffest_diagonal(net, ev) * size;
        }
        let cap = self.floor_cap * scale;
        let kink_limited = self.stalled >= 3
            && res <= T::from_f64(10.0) * tolerance + (T::from_f64(64.0) * rounding).min(cap);
        let rounding = rounding.min(cap);
        // A force or residual that overflowed (coordinates near the float range) is never an
        // equilibrium, however the comparison below would read.
        if !res.is_finite() || !scale.is_finite() || !rounding.is_finite() {
            return Verdict::Overflowed;
        }
        if res <= tolerance + rounding || scale == T::ZERO || kink_limited {
            return Verdict::Balanced;
        }
        Verdict::Unbalanced
    }
}
