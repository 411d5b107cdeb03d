//! The fiber integrator: which implicit step a muscle's fiber takes over the next `dt`.
//!
//! The fiber length `l` obeys `dl/dt = v(a, l_mt, l)` (Thelen 2003 eqs. 6–7, the velocity
//! at which the fiber force balances the tendon). Every method here has the form of one
//! backward-Euler step, `v(t + dt) = (l − l_anchor)/h`, so the network's equilibrium solve
//! (and the force–velocity energy its line search needs) is the same for all of them; only
//! the anchor `l_anchor` and the time scale `h` change ([`FiberMotion::Implicit`]):
//!
//! - **BDF2** with variable steps (Hairer, Nørsett & Wanner, *Solving ODEs I*, III.5,
//!   eq. 5.10 with `k = 2`): with `ω = dt/dt_prev`,
//!   `l_{n+1} − l_n − ω²/(1+2ω)·(l_n − l_{n−1}) = (1+ω)/(1+2ω)·dt·v_{n+1}`, so
//!   `l_anchor = l_n + ω²/(1+2ω)·(l_n − l_{n−1})` and `h = dt·(1+ω)/(1+2ω)`. Second order,
//!   A- and L-stable at constant steps, zero-stable while `ω < 1 + √2` (Grigorieff 1983);
//!   this module takes it up to [`MAX_STEP_RATIO`].
//! - **From rest** (the initial isometric equilibrium, `v_n = 0`): the trapezoidal rule
//!   with the known zero velocity, `l_anchor = l_n`, `h = dt/2` — the limit `ω → ∞` of
//!   BDF2, exact for a start `l = l_n + c·t²`. Second order for one step; the next is BDF2.
//! - **Backward Euler** (`l_anchor = l_n`, `h = dt`, first order) after a jump in the
//!   state that leaves no smooth history (an activation set directly, a restored state
//!   without history) and when the step grows by more than [`MAX_STEP_RATIO`].
//!
//! Every form is exactly isometric when nothing moves: `l_n = l_{n−1}` gives `l_anchor =
//! l_n`, where `f_v = 1`.
//!
//! Inputs set before a step (joint angles, endpoints) are taken as the posture at the
//! step's end of a smooth motion sampled at the steps: the method is second order for
//! such a motion. A true jump of an input is resolved over the next steps (the method is
//! L-stable, so the transient decays), to first order at the jump.

use crate::error::{positive, Error};
use crate::muscle::thelen2003::{FiberMotion, Thelen2003};
use crate::real::Real;

/// How finely a simulator step is cut into fiber sub-steps (each one equilibrium solve):
/// enough that within one no muscle's activation changes by more than
/// `max_activation_change` and no held node moves by more than `max_posture_change` times
/// the shortest optimal fiber length, at most `max_count`. One BDF2 step of a 20 ms
/// control period cannot follow the fiber's fast transient after an excitation change
/// (10–30 ms, the activation time constants): there the step is cut; in between it is
/// one solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FiberSubsteps<T> {
    /// Largest activation change within a sub-step (default 0.05).
    pub max_activation_change: T,
    /// Largest move of a held node within a sub-step, in optimal fiber lengths of the
    /// shortest muscle (default 0.02).
    pub max_posture_change: T,
    /// Most equilibrium solves in one step, sub-steps and tries together: 1 to
    /// [`MAX_SUBSTEPS`] (default 16; 1 is one BDF2 step). The worst case of a step is this
    /// many solves.
    pub max_count: u32,
    /// Largest estimated force error of one sub-step, as a fraction of the muscle's F_max
    /// (default 3e-4): a step whose sub-steps exceed it is taken again in twice as many,
    /// while the solves of all its tries stay within `max_count`.
    pub max_force_error: T,
}

/// The most sub-steps [`FiberSubsteps::max_count`] may allow.
pub const MAX_SUBSTEPS: u32 = 64;

impl<T: Real> Default for FiberSubsteps<T> {
    fn default() -> Self {
        FiberSubsteps {
            max_activation_change: T::from_f64(0.05),
            max_posture_change: T::from_f64(0.01),
            max_count: 16,
            max_force_error: T::from_f64(3e-4),
        }
    }
}

impl<T: Real> FiberSubsteps<T> {
    /// Refuses a change limit that is not positive and finite, and a count outside
    /// 1…[`MAX_SUBSTEPS`].
    pub fn validate(&self) -> Result<(), Error> {
        for (field, v) in [
            ("max_activation_change", self.max_activation_change),
            ("max_posture_change", self.max_posture_change),
            ("max_force_error", self.max_force_error),
        ] {
            positive(field, v)?;
        }
        if !(1..=MAX_SUBSTEPS).contains(&self.max_count) {
            return Err(Error::OutOfRange {
                field: "max_fiber_substeps",
                value: f64::from(self.max_count),
                min: 1.0,
                max: f64::from(MAX_SUBSTEPS),
            });
        }
        Ok(())
    }

    /// The most sub-steps a step of `dt` may take: [`FiberSubsteps::max_count`], and none
    /// shorter than [`MIN_SUBSTEP`] (at least one).
    pub fn most(&self, dt: T) -> u32 {
        let shortest = T::from_f64(MIN_SUBSTEP);
        // A step long enough for every sub-step at once (3.2 ms for 16, the firmware's
        // periods): one multiply and compare rather than a loop of 16.
        if T::from_usize(self.max_count as usize) * shortest <= dt {
            return self.max_count;
        }
        // Below `max_count` then: the loop ends before it.
        let mut most = 1;
        while T::from_usize(most as usize + 1) * shortest <= dt {
            most += 1;
        }
        most
    }

    /// The sub-steps of a step of `dt` in which activations change by up to
    /// `activation_change`, held nodes move by up to `posture_change` (m) and the shortest
    /// muscle's optimal fiber length is `shortest_fiber` (m), after a last sub-step of
    /// `dt_prev` (BDF2's history, or [`AT_REST`]/[`NO_HISTORY`]): the count the limits
    /// ask, raised so that the sub-step grows at most [`MAX_STEP_RATIO`]-fold over the last
    /// (BDF2 stays second order) while activations or the posture change, and capped at
    /// [`FiberSubsteps::most`]; and whether that count meets the limits (`false`: the cap
    /// cut it short, and the sub-steps are backward Euler, which stays robust where BDF2
    /// would not follow).
    pub fn count(
        &self,
        activation_change: T,
        posture_change: T,
        shortest_fiber: T,
        dt: T,
        dt_prev: T,
    ) -> (u32, bool) {
        // The growth limit only where something drives the fibers: at rest a step of any
        // size is one solve.
        let driven = activation_change > T::ZERO || posture_change > T::ZERO;
        let needs = |count: u32| {
            let c = T::from_usize(count as usize);
            activation_change > self.max_activation_change * c
                || posture_change > self.max_posture_change * shortest_fiber * c
                || driven && dt_prev > T::ZERO && dt > T::from_f64(MAX_STEP_RATIO) * dt_prev * c
        };
        let most = self.most(dt);
        let mut count = 1;
        while count < most && needs(count) {
            count += 1;
        }
        (count, !needs(count))
    }
}

/// The shortest fiber sub-step (s): 0.2 ms, a fiftieth of the fastest transient the
/// sub-steps resolve (activation, 10 ms). A fiber stepped over `h` resists a change of
/// length with a force–velocity stiffness that grows as `1/h`, and with it the rounding
/// floor of the network's residual, until no iterate meets the convergence test: sub-steps
/// of 31 µs (a 0.5 ms step cut in 16) after a joint jump of the ECRL transfer were refused
/// at every step, in f64 and f32 alike, where 0.1 ms ones balance.
pub const MIN_SUBSTEP: f64 = 2e-4;

/// The largest step ratio `dt/dt_prev` BDF2 is taken at (zero-stability needs `< 1 + √2`);
/// beyond it the step is backward Euler.
pub const MAX_STEP_RATIO: f64 = 2.0;

/// What a fiber's last steps leave for the next: the step that ended at the current fiber
/// length, as a number (a plain `T`, so that no byte of a simulator's storage has an
/// invalid value): `dt_prev > 0` (BDF2 from the length before), [`AT_REST`] or
/// [`NO_HISTORY`].
pub const AT_REST: f64 = 0.0;
/// See [`AT_REST`]: the next step is backward Euler.
pub const NO_HISTORY: f64 = -1.0;

/// The implicit step over `dt` from the fiber length `now`, with `before` the length one
/// step earlier and `dt_prev` that step ([`AT_REST`] and [`NO_HISTORY`] as above).
///
/// ```
/// use tendon_core::muscle::fiber_step::{motion, AT_REST, NO_HISTORY};
/// use tendon_core::muscle::thelen2003::FiberMotion;
///
/// // Constant steps: the anchor is (4 l_n − l_{n−1})/3 and the time scale 2 dt/3.
/// let m = motion(0.10_f64, 0.13, 0.01, 0.01);
/// let FiberMotion::Implicit { anchor_length, step } = m else { unreachable!() };
/// assert!((anchor_length - 0.09).abs() < 1e-15 && (step - 0.02 / 3.0).abs() < 1e-15);
/// // From rest, the trapezoidal rule; without history, backward Euler.
/// assert_eq!(motion(0.1, 0.1, AT_REST, 0.01), FiberMotion::Implicit { anchor_length: 0.1, step: 0.005 });
/// assert_eq!(motion(0.1, 0.2, NO_HISTORY, 0.01), FiberMotion::Implicit { anchor_length: 0.1, step: 0.01 });
/// ```
pub fn motion<T: Real>(now: T, before: T, dt_prev: T, dt: T) -> FiberMotion<T> {
    let backward_euler = FiberMotion::Implicit {
        anchor_length: now,
        step: dt,
    };
    if dt_prev == T::from_f64(AT_REST) {
        return FiberMotion::Implicit {
            anchor_length: now,
            step: T::from_f64(0.5) * dt,
        };
    }
    if !(dt_prev > T::ZERO) || !(dt <= T::from_f64(MAX_STEP_RATIO) * dt_prev) {
        return backward_euler;
    }
    let w = dt / dt_prev;
    let d = T::ONE + w + w;
    let anchor = now + w * w / d * (now - before);
    // A shortening so fast that the anchor would pass zero (a fiber losing three quarters
    // of its length in one step) has no smooth history worth extrapolating.
    if !(anchor > T::ZERO) {
        return backward_euler;
    }
    FiberMotion::Implicit {
        anchor_length: anchor,
        step: dt * (T::ONE + w) / d,
    }
}

/// The fiber length `h` after `now`, extrapolated from its history: the quadratic through
/// `before` (`dt_prev` earlier) and `now` with the velocity `motion` gave at `now` (Hermite).
/// This is Milne's device's predictor, whose distance from the BDF2 result estimates that
/// step's error ([`force_error`]); `None` without a BDF2 history (`dt_prev` not positive,
/// or an isometric motion).
///
/// ```
/// use tendon_core::muscle::fiber_step::predict;
/// use tendon_core::muscle::thelen2003::FiberMotion;
///
/// // l(t) = 0.1 + 0.2 t − 3 t², velocity 0.2 − 6t: exact for a quadratic.
/// let l = |t: f64| 0.1 + 0.2 * t - 3.0 * t * t;
/// let (t0, t1, h) = (0.0, 0.01, 0.02);
/// let v1 = 0.2 - 6.0 * t1;
/// let motion = FiberMotion::Implicit { anchor_length: l(t1) - 0.005 * v1, step: 0.005 };
/// let p = predict(l(t1), l(t0), t1 - t0, motion, h).unwrap();
/// assert!((p - l(t1 + h)).abs() < 1e-15);
/// ```
pub fn predict<T: Real>(now: T, before: T, dt_prev: T, motion: FiberMotion<T>, h: T) -> Option<T> {
    if !(dt_prev > T::ZERO) {
        return None;
    }
    let FiberMotion::Implicit {
        anchor_length,
        step,
    } = motion
    else {
        return None;
    };
    let v = (now - anchor_length) / step;
    let c = (before - now + v * dt_prev) / (dt_prev * dt_prev);
    Some(now + v * h + c * h * h)
}

/// The estimated force error of a BDF2 step that ended at the fiber length `solved` where
/// [`predict`] gave `predicted`, as a fraction of `muscle`'s F_max: `0.4·|solved −
/// predicted|` (Milne's device: BDF2's error constant 2/9 over 2/9 + 1/3, the predictor's
/// being 1/3, at constant steps), times the muscle's linear tendon stiffness over F_max
/// (`k_lin/l_s`: how much tendon force a fiber length error moves).
pub fn force_error<T: Real>(muscle: &Thelen2003<T>, solved: T, predicted: T) -> T {
    let stiffness = muscle.tendon().linear_stiffness() / muscle.tendon_slack_length;
    T::from_f64(0.4) * (solved - predicted).abs() * stiffness
}

#[cfg(test)]
mod tests {
    use super::{motion, AT_REST, MAX_STEP_RATIO, NO_HISTORY};
    use crate::muscle::thelen2003::FiberMotion;

    fn parts(m: FiberMotion<f64>) -> (f64, f64) {
        match m {
            FiberMotion::Implicit {
                anchor_length,
                step,
            } => (anchor_length, step),
            FiberMotion::Isometric | FiberMotion::Steady { .. } => (f64::NAN, f64::NAN),
        }
    }

    /// BDF2 is exact on quadratics: for `l(t) = 1 + 2t + 3t²` sampled at uneven times, the
    /// velocity `(l(t₂) − anchor)/h` is `l'(t₂)` (a closed form, not the code's own).
    #[test]
    fn bdf2_differentiates_a_quadratic_exactly_at_every_step_ratio() {
        let l = |t: f64| 1.0 + 2.0 * t + 3.0 * t * t;
        let dl = |t: f64| 2.0 + 6.0 * t;
        for (dt_prev, dt) in [(0.01, 0.01), (0.02, 0.01), (0.01, 0.02), (0.01, 0.001)] {
            let (t0, t1, t2) = (0.3, 0.3 + dt_prev, 0.3 + dt_prev + dt);
            let (anchor, h) = parts(motion(l(t1), l(t0), dt_prev, dt));
            let v = (l(t2) - anchor) / h;
            assert!(
                (v - dl(t2)).abs() < 1e-9,
                "{dt_prev} {dt}: {v} vs {}",
                dl(t2)
            );
        }
    }

    /// The predictor is exact on quadratics at uneven steps, and absent without history.
    #[test]
    fn the_predictor_extrapolates_a_quadratic_exactly() {
        use super::predict;
        let l = |t: f64| 0.08 - 0.4 * t + 7.0 * t * t;
        let dl = |t: f64| -0.4 + 14.0 * t;
        for (dt_prev, h, step) in [
            (0.01, 0.01, 0.004),
            (0.002, 0.005, 0.001),
            (0.02, 0.003, 0.02),
        ] {
            let (t0, t1) = (0.1, 0.1 + dt_prev);
            let motion = FiberMotion::Implicit {
                anchor_length: l(t1) - step * dl(t1),
                step,
            };
            let p = predict(l(t1), l(t0), dt_prev, motion, h).unwrap();
            assert!(
                (p - l(t1 + h)).abs() < 1e-14,
                "{dt_prev} {h}: {p} vs {}",
                l(t1 + h)
            );
        }
        let moving = FiberMotion::Implicit {
            anchor_length: 0.07,
            step: 0.01,
        };
        assert_eq!(predict(0.08, 0.079, AT_REST, moving, 0.01), None);
        assert_eq!(predict(0.08, 0.079, NO_HISTORY, moving, 0.01), None);
        assert_eq!(
            predict(0.08, 0.079, 0.01, FiberMotion::Isometric, 0.01),
            None
        );
    }

    /// The force error: 0.4 of the length difference times the linear tendon stiffness
    /// over the slack length (Thelen's `k_lin = 0.67/(ε₀ − ε_toe)`, `ε_toe = 99ε₀e³/(166e³ − 67)`
    /// with `ε₀ = 0.04`: a closed form), either sign of the difference.
    #[test]
    fn the_force_error_scales_the_length_error_by_the_tendon_stiffness() {
        use super::force_error;
        use crate::muscle::thelen2003::Thelen2003;
        let m = Thelen2003::new(300.0, 0.08, 0.25, 0.1).unwrap();
        let e3 = 3.0f64.exp();
        let e_toe = 99.0 * 0.04 * e3 / (166.0 * e3 - 67.0);
        let k = 0.67 / (0.04 - e_toe) / 0.25;
        for (solved, predicted) in [(0.0801f64, 0.08), (0.08, 0.0801), (0.08, 0.08)] {
            let want = 0.4 * (solved - predicted).abs() * k;
            let got = force_error(&m, solved, predicted);
            assert!(
                (got - want).abs() <= 1e-12 * want.max(1e-300),
                "{got} vs {want}"
            );
        }
    }

    /// From rest the step is exact for `l = l₀ + c t²` (zero velocity at the start).
    #[test]
    fn from_rest_the_step_is_exact_for_a_start_with_zero_velocity() {
        let (l0, c, dt) = (0.07, 0.4, 0.02);
        let (anchor, h) = parts(motion(l0, l0, AT_REST, dt));
        let v = (l0 + c * dt * dt - anchor) / h;
        assert!((v - 2.0 * c * dt).abs() < 1e-14, "{v}");
    }

    /// Nothing moving: every form anchors at the current length.
    #[test]
    fn a_fiber_at_rest_stays_anchored_where_it_is() {
        for dt_prev in [0.01, AT_REST, NO_HISTORY, 0.004] {
            let (anchor, _) = parts(motion(0.081, 0.081, dt_prev, 0.01));
            assert_eq!(anchor, 0.081, "{dt_prev}");
        }
    }

    /// Beyond the stable ratio, without history, or with an anchor at or below zero, the
    /// step is backward Euler; at the ratio itself it is still BDF2.
    #[test]
    fn backward_euler_where_bdf2_would_be_unstable_or_meaningless() {
        let be = (0.1, 0.01);
        assert_eq!(parts(motion(0.1, 0.09, 0.01 / 2.001, 0.01)), be);
        assert_eq!(parts(motion(0.1, 0.09, NO_HISTORY, 0.01)), be);
        assert_eq!(parts(motion(0.1, 0.09, -3.0, 0.01)), be);
        assert_eq!(parts(motion(0.1, 0.09, f64::NAN, 0.01)), be);
        // ω = 1: anchor = l_n + (l_n − l_{n−1})/3 > 0 needs l_{n−1} < 4 l_n.
        assert_eq!(parts(motion(0.1, 0.41, 0.01, 0.01)), be);
        // ω = 1.5 exactly (0.5625 = ω²/(1 + 2ω)): an anchor of exactly zero is refused too.
        assert_eq!(parts(motion(0.5625, 1.5625, 2.0, 3.0)), (0.5625, 3.0));
        let (anchor, h) = parts(motion(0.5625, 1.5, 2.0, 3.0));
        assert!((anchor - 0.035_156_25).abs() < 1e-15 && (h - 1.875).abs() < 1e-15);
        let (anchor, h) = parts(motion(0.1, 0.39, 0.01, 0.01));
        assert!((anchor - (0.1 - 0.29 / 3.0)).abs() < 1e-15 && (h - 0.02 / 3.0).abs() < 1e-15);
        let (dt_prev, dt) = (0.01, 0.01 * MAX_STEP_RATIO);
        let (anchor, h) = parts(motion(0.1, 0.09, dt_prev, dt));
        // ω = 2: anchor = l_n + 4/5 (l_n − l_{n−1}), h = 3/5 dt.
        assert!((anchor - 0.108).abs() < 1e-15 && (h - 0.6 * dt).abs() < 1e-15);
    }
}
