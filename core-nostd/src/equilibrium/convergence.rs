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
    /// The strongest muscle's F_max (0 without muscles), found at the first verdict that
    /// needs it (once a solve, not once an iteration): the muscles' resolution and the
    /// balance of a network whose forces all fell far below it scale with it.
    pub(super) strongest_muscle: Option<T>,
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
            strongest_muscle: None,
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
        // A force or residual that overflowed (coordinates near the float range) is never an
        // equilibrium, however the comparison below would read. (The floor is finite here:
        // capped by a finite multiple of the forces.)
        if !res.is_finite() || !scale.is_finite() {
            return Verdict::Overflowed;
        }
        if res <= tolerance + rounding.min(cap) || scale == T::ZERO || kink_limited {
            return Verdict::Balanced;
        }
        let strongest = *self
            .strongest_muscle
            .get_or_insert_with(|| strongest_muscle(net));
        // Without muscles nothing else excuses a residual (one compare for the thesis
        // networks, not the two tests below).
        if strongest == T::ZERO {
            return Verdict::Unbalanced;
        }
        // A muscle's force is F_max times its curves and its fiber balance is solved to
        // 64ε·F_max, so it is known no closer however small it is: a network whose forces
        // are all at that level (every tendon slack, the fiber shortening after it) is
        // balanced to its rounding, which the relative test above cannot see; and so is
        // any network to within it (in f32, 256ε·F_max is 9 mN for a 300 N muscle, whose
        // force near slack is known to no better: a step after a joint jump, every force
        // under 1 N, was refused at every step length).
        if res <= T::from_f64(super::MUSCLE_FLOOR) * T::EPSILON * strongest {
            return Verdict::Balanced;
        }
        // A network whose forces all fell far below what its muscles can pull (every
        // tendon slack or at its slack length, a floating implant's struts at theirs) has
        // no force acting to be balanced against, and its kinks are everywhere: Newton
        // stalls with residuals as large as the forces, from 1e-11 to 2e-8 N on the human
        // PDM after its joints jumped towards ±π, where a step was refused. Stalled (or,
        // the solve's caller asks, still creeping when its iterations are spent), it is
        // unloaded: balanced to the same fraction of the strongest muscle's F_max as the
        // rounding floor may be excused of the forces acting.
        if (self.stalled >= 3 || self.idle >= 3) && self.unloaded(ev) {
            return Verdict::Balanced;
        }
        Verdict::Unbalanced
    }

    /// Whether every force of `ev` and its residual lie within the cap of the strongest
    /// muscle's F_max, as the last verdict found it (a cap of 0 before one or without
    /// muscles, which only a network with no force at all is within): an unloaded network. The human PDM with its joints jumping between ±3 rad at every
    /// 20 ms step had Newton still creeping there when its 100 iterations were spent (1 %
    /// of the steps refused).
    pub(super) fn unloaded<const P: usize, const F: usize>(
        &self,
        ev: &Evaluation<T, P, F>,
    ) -> bool {
        let unloaded = self.floor_cap * self.strongest_muscle.unwrap_or(T::ZERO);
        ev.largest_force <= unloaded && ev.residual <= unloaded
    }
}

/// The largest maximum isometric force of `net`'s muscles (0 without any).
fn strongest_muscle<T: Real, const N: usize, const E: usize>(net: &Network<T, N, E>) -> T {
    let mut strongest = T::ZERO;
    for e in net.elements() {
        if let crate::network::Law::Thelen2003Muscle { muscle, .. } = &e.law {
            strongest = strongest.max(muscle.max_isometric_force);
        }
    }
    strongest
}

#[cfg(test)]
mod tests {
    //! The convergence test's rules, one at a time, on hand-set evaluations of a network of
    //! one tendon along x (its tangent's largest diagonal entry is its stiffness).
    use super::super::evaluate::ElementState;
    use super::*;
    use crate::axial::AxialState;

    const TOL: f64 = 1e-11;
    const EPS16: f64 = 16.0 * f64::EPSILON;

    fn tendon(k: f64) -> Network<f64, 2, 1> {
        let mut net = Network::new();
        net.add_node(0.0, 0.0, true).unwrap();
        net.add_node(1.0, 0.0, false).unwrap();
        net.add_element(0, 1, k, crate::network::ElementKind::Tendon)
            .unwrap();
        net
    }

    /// An evaluation with this residual, largest force and energy; the stiffness bound and
    /// the diagonal are the tendon's `k`, the coordinates' size 1.
    fn state(k: f64, residual: f64, force: f64, energy: f64) -> Evaluation<f64, 2, 1> {
        let mut ev = Evaluation::empty();
        ev.elements[0] = ElementState {
            state: AxialState {
                tension: force,
                material_stiffness: k,
                energy: 0.0,
                slack: false,
                valid: true,
                fiber_length: 0.0,
            },
            length: 1.0,
            direction: [1.0, 0.0],
            geometric: 0.0,
        };
        ev.residual = residual;
        ev.largest_force = force;
        ev.energy = energy;
        ev.energy_magnitude = energy.abs();
        ev.stiffness_bound = k;
        ev.size = 1.0;
        ev.valid = true;
        ev
    }

    fn settings() -> Settings<f64> {
        Settings {
            max_iterations: 100,
            relative_tolerance: TOL,
            max_work: u32::MAX,
        }
    }

    fn verdict(k: f64, residual: f64, force: f64) -> Verdict {
        Progress::new().verdict(&tendon(k), &state(k, residual, force, 0.0), &settings())
    }

    #[test]
    fn balanced_means_the_residual_within_the_tolerance_of_the_forces() {
        assert!(verdict(1.0, 0.9e-11, 1.0) == Verdict::Balanced);
        assert!(verdict(1.0, 1.1e-11, 1.0) == Verdict::Unbalanced);
        assert!(verdict(1.0, 0.9e-8, 1e3) == Verdict::Balanced);
        assert!(verdict(1.0, 1.1e-8, 1e3) == Verdict::Unbalanced);
        // No force anywhere: nothing to balance.
        assert!(verdict(1.0, 1.0, 0.0) == Verdict::Balanced);
    }

    #[test]
    fn forces_at_a_muscles_rounding_are_balanced() {
        // The same tendon's node pulled by a muscle of F_max 300 N (fibers alone to a
        // held origin): a residual of 1.6e-11 N against forces of 1e-13 N is its rounding
        // (256ε·300 = 1.705e-11 N), not one without the muscle.
        let net = pulled();
        let ev = state(1.0, 1.6e-11, 1e-13, 0.0);
        assert!(Progress::new().verdict(&net, &ev, &settings()) == Verdict::Balanced);
        let above = state(1.0, 1.8e-11, 1e-13, 0.0);
        assert!(Progress::new().verdict(&net, &above, &settings()) == Verdict::Unbalanced);
        assert!(verdict(1.0, 1.6e-11, 1e-13) == Verdict::Unbalanced);
        // Forces above the floor: balanced to it all the same (the muscle's force is known
        // no closer), and not beyond it.
        let acting = state(1.0, 1.6e-11, 1e-3, 0.0);
        assert!(Progress::new().verdict(&net, &acting, &settings()) == Verdict::Balanced);
        let beyond = state(1.0, 1.8e-11, 1e-3, 0.0);
        assert!(Progress::new().verdict(&net, &beyond, &settings()) == Verdict::Unbalanced);
    }

    /// The tendon of [`tendon`] pulled by a muscle of F_max 300 N (fibers alone to a held
    /// origin): a network with muscles.
    fn pulled() -> Network<f64, 3, 2> {
        let mut net: Network<f64, 3, 2> = Network::new();
        net.add_node(0.0, 0.0, true).unwrap();
        net.add_node(1.0, 0.0, false).unwrap();
        net.add_element(0, 1, 1.0, crate::network::ElementKind::Tendon)
            .unwrap();
        let origin = net.add_node(2.0, 0.0, true).unwrap();
        let m = crate::muscle::thelen2003::Thelen2003::new(300.0, 0.1, 0.2, 0.0).unwrap();
        net.add_muscle(origin, 1, m, 0.2, true).unwrap();
        net
    }

    #[test]
    fn a_stalled_network_whose_forces_fell_far_below_its_muscles_is_unloaded() {
        // The cap relative to F_max: 1e-6·300 = 3e-4 N. A look after `stalls` stalls (the
        // residual no smaller than the best) or `idle` idle iterations (no progress).
        fn look<const N: usize, const E: usize>(
            net: &Network<f64, N, E>,
            stalls: usize,
            idle: usize,
            res: f64,
            force: f64,
        ) -> Verdict {
            let mut p = Progress::new();
            (p.best_residual, p.stalled) = (0.0, stalls);
            (p.progress_residual, p.best_energy, p.idle) = (0.0, -1.0, idle);
            p.verdict(net, &state(1.0, res, force, 0.0), &settings())
        }
        let net = pulled();
        // The third stall or idle iteration decides; the second does not.
        assert!(look(&net, 2, 0, 1e-4, 1.5e-4) == Verdict::Balanced);
        assert!(look(&net, 0, 2, 1e-4, 1.5e-4) == Verdict::Balanced);
        assert!(look(&net, 1, 1, 1e-4, 1.5e-4) == Verdict::Unbalanced);
        // Neither: unloaded all the same, which the solve takes when its iterations are
        // spent; not before a verdict, nor without a muscle, nor above the cap.
        let ev = |res, force| state(1.0, res, force, 0.0);
        let mut p = Progress::new();
        assert!(!p.unloaded(&ev(1e-4, 1.5e-4)));
        assert!(p.verdict(&net, &ev(1e-4, 1.5e-4), &settings()) == Verdict::Unbalanced);
        assert!(p.unloaded(&ev(1e-4, 1.5e-4)));
        assert!(p.unloaded(&ev(3e-4, 3e-4)));
        assert!(!p.unloaded(&ev(3.1e-4, 1.5e-4)));
        assert!(!p.unloaded(&ev(1e-4, 3.1e-4)));
        let mut bare = Progress::new();
        assert!(bare.verdict(&tendon(1.0), &ev(1e-4, 1.5e-4), &settings()) == Verdict::Unbalanced);
        assert!(!bare.unloaded(&ev(1e-4, 1.5e-4)));
        // Every force and the residual within the cap, not beyond either.
        assert!(look(&net, 2, 2, 2.9e-4, 2.9e-4) == Verdict::Balanced);
        assert!(look(&net, 2, 2, 1e-4, 3.1e-4) == Verdict::Unbalanced);
        assert!(look(&net, 2, 2, 3.1e-4, 2.9e-4) == Verdict::Unbalanced);
        // Without a muscle there is nothing to be unloaded relative to.
        assert!(look(&tendon(1.0), 2, 2, 1e-4, 1.5e-4) == Verdict::Unbalanced);
    }

    #[test]
    fn stiff_elements_excuse_their_rounding_floor_up_to_the_cap() {
        // Floor 16ε·k·size: k = 1e6 gives 3.6e-9 above the tolerance of a 1 N force.
        let floor = EPS16 * 1e6;
        assert!(verdict(1e6, TOL + 0.9 * floor, 1.0) == Verdict::Balanced);
        assert!(verdict(1e6, TOL + 1.1 * floor, 1.0) == Verdict::Unbalanced);
        // The floor is the largest diagonal entry's, not its upper bound's: with the bound
        // 100× too high, a residual 1.1 floors above the tolerance stays unbalanced.
        let mut loose = state(1e6, TOL + 1.1 * floor, 1.0, 0.0);
        loose.stiffness_bound = 1e8;
        let v = Progress::new().verdict(&tendon(1e6), &loose, &settings());
        assert!(v == Verdict::Unbalanced);
        // k = 1e12: the floor (3.6e-3) is capped at 1e-6 of the largest force.
        assert!(verdict(1e12, TOL + 0.9e-6, 1.0) == Verdict::Balanced);
        assert!(verdict(1e12, TOL + 1.1e-6, 1.0) == Verdict::Unbalanced);
    }

    #[test]
    fn an_overflowed_residual_or_force_is_never_balanced() {
        assert!(verdict(1.0, f64::INFINITY, 1.0) == Verdict::Overflowed);
        assert!(verdict(1.0, f64::NAN, 1.0) == Verdict::Overflowed);
        assert!(verdict(1.0, 0.0, f64::INFINITY) == Verdict::Overflowed);
        // A stiffness that overflowed only raises the floor to its cap: the residual and
        // the forces decide.
        let ev = state(f64::INFINITY, 2e-6, 1.0, 0.0);
        let v = Progress::new().verdict(&tendon(1.0), &ev, &settings());
        assert!(v == Verdict::Unbalanced);
    }

    #[test]
    fn three_stalled_iterations_near_the_tolerance_are_a_kink() {
        // The residual 5× the tolerance stays put: balanced at the fourth look (three
        // stalls), never at 20×.
        for (times, balanced_at) in [(5.0, Some(3)), (20.0, None)] {
            let (net, s) = (tendon(1.0), settings());
            let mut p = Progress::new();
            let ev = state(1.0, times * TOL, 1.0, 0.0);
            let first = (0..6).position(|_| p.verdict(&net, &ev, &s) == Verdict::Balanced);
            assert_eq!(first, balanced_at, "{times}× the tolerance");
            assert_eq!(p.stalled, first.unwrap_or(5));
        }
        // A stiff tendon (k = 1e3) widens it by 64× its rounding floor, 16ε·k·size:
        // 2e-10 (20× the tolerance) is then a kink, 3.5e-10 still not (10·1e-11 + 64·3.55e-12).
        for (residual, balanced_at) in [(2e-10, Some(3)), (3.5e-10, None)] {
            let (net, s) = (tendon(1e3), settings());
            let mut p = Progress::new();
            let ev = state(1e3, residual, 1.0, 0.0);
            let first = (0..6).position(|_| p.verdict(&net, &ev, &s) == Verdict::Balanced);
            assert_eq!(first, balanced_at, "{residual} at k = 1e3");
        }
    }

    #[test]
    fn progress_is_a_residual_2_to_the_minus_10_smaller_or_a_real_lower_energy() {
        let (net, s) = (tendon(1.0), settings());
        let mut p = Progress::new();
        let mut look = |residual: f64, energy: f64, alpha: f64| {
            p.last_alpha = alpha;
            p.verdict(&net, &state(1.0, residual, 1.0, energy), &s);
            (p.idle, p.stalled)
        };
        // The first look is progress; the same again is none.
        assert_eq!(look(1.0, 0.0, 1.0), (0, 0));
        assert_eq!(look(1.0, 0.0, 1.0), (1, 1));
        // Smaller, but by less than 2⁻¹⁰: a new best residual, still no progress.
        assert_eq!(look(0.9995, 0.0, 1.0), (2, 0));
        // 2⁻¹⁰ below the last progress (1.0): progress.
        assert_eq!(look(0.999, 0.0, 1.0), (0, 0));
        // A lower energy from a full step: progress, though the residual rose.
        assert_eq!(look(2.0, -1.0, 1.0), (0, 1));
        // A lower energy from a step cut 2¹¹-fold: creeping, no progress.
        assert_eq!(look(2.0, -2.0, 1.0 / 2048.0), (1, 2));
        // An energy lower by less than its rounding (64ε): no progress.
        assert_eq!(look(2.0, -2.0 - 1e-15, 1.0), (2, 3));
        // After a cut of exactly 2¹⁰, a lower energy counts again.
        assert_eq!(look(2.0, -3.0, 1.0 / 1024.0), (0, 4));
    }
}
