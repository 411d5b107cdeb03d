//! Constitutive laws of the axial elements in the nonlinear mode.
//!
//! A tendon is tension-only: with slack length `L₀` and stiffness `k` (force per unit
//! extension) its tension is `T = k·max(l − L₀, 0)` and its strain energy
//! `U = ½k·max(l − L₀, 0)²`. Because `t ↦ ½k·max(t, 0)²` is convex and non-decreasing
//! and `l = |x_to − x_from|` is convex in the node positions, `U` is convex: a network
//! of tendons under fixed loads has a convex total potential energy, which the solver
//! relies on (issue 3; Pellegrino's cable-net energy formulation). A strut (the PDM
//! implant) takes tension and compression, `T = k·(l − L₀)`; in compression its energy
//! is not convex, and the solver's shift handles the indefinite tangent.

use crate::muscle::thelen2003::ThelenTendon;
use crate::network::{Element, Law};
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
    /// False when a muscle–tendon unit has no internal equilibrium at this length (it is
    /// shorter than its tendon slack length): it then pulls with nothing, and a solution
    /// in that state is reported as not converged.
    pub valid: bool,
    /// Fiber length of a muscle element (0 otherwise).
    pub fiber_length: T,
}

impl<T: Real> AxialState<T> {
    /// A slack element: no force, no stiffness, no energy.
    pub fn slack() -> Self {
        AxialState {
            tension: T::ZERO,
            material_stiffness: T::ZERO,
            energy: T::ZERO,
            slack: true,
            valid: true,
            fiber_length: T::ZERO,
        }
    }
}

/// Evaluates the element's law at length `l`.
#[inline]
pub(crate) fn evaluate<T: Real>(e: &Element<T>, l: T) -> AxialState<T> {
    // The linear law inline (a few flops: every element of the thesis networks, at every
    // evaluation of every Newton iteration), the Thelen laws out of line.
    match e.law {
        Law::Tendon { stiffness } => linear(e, stiffness, true, l),
        Law::Strut { stiffness } => linear(e, stiffness, false, l),
        _ => thelen(e, l),
    }
}

/// [`evaluate`] for a network whose laws are all linear (`Network::all_linear`): the
/// linear laws first, so the loop over elements keeps the Thelen call off its path.
#[inline(always)]
pub(crate) fn evaluate_linear<T: Real>(e: &Element<T>, l: T) -> AxialState<T> {
    match e.law {
        Law::Strut { stiffness } => linear(e, stiffness, false, l),
        Law::Tendon { stiffness } => linear(e, stiffness, true, l),
        // Not in an all-linear network; evaluated in full if it ever were.
        _ => thelen(e, l),
    }
}

/// A Thelen 2003 tendon or muscle–tendon unit (the linear laws go to [`linear`]).
#[inline(never)]
fn thelen<T: Real>(e: &Element<T>, l: T) -> AxialState<T> {
    let slack = AxialState::slack();
    match e.law {
        Law::Tendon { .. } | Law::Strut { .. } => {}
        Law::Thelen2003Tendon {
            max_isometric_force,
        } => {
            let curve = ThelenTendon::new(T::from_f64(0.04));
            let x = l / e.slack_length - T::ONE;
            if x < T::ZERO {
                return slack;
            }
            let (f, k, energy) = curve.state(x);
            // At exactly the slack length: the taut side's stiffness (as for linear tendons).
            let k = if x == T::ZERO {
                curve.stiffness(T::EPSILON)
            } else {
                k
            };
            return AxialState {
                tension: max_isometric_force * f,
                material_stiffness: max_isometric_force / e.slack_length * k,
                energy: max_isometric_force * e.slack_length * energy,
                slack: x == T::ZERO,
                valid: true,
                fiber_length: T::ZERO,
            };
        }
        Law::Thelen2003Muscle {
            muscle,
            activation,
            with_tendon,
            motion,
        } => {
            let state = if with_tendon {
                muscle.equilibrium_moving(l, activation, motion)
            } else {
                muscle.fibers_moving(l, activation, motion)
            };
            return match state {
                Ok(m) => AxialState {
                    tension: m.force,
                    material_stiffness: m.stiffness,
                    energy: m.energy,
                    slack: false,
                    valid: true,
                    fiber_length: m.fiber_length,
                },
                Err(_) => AxialState {
                    valid: false,
                    ..slack
                },
            };
        }
    }
    slack
}

/// A linear element of `stiffness`: a tendon (`tension_only`) or a strut.
#[inline(always)]
pub(crate) fn linear<T: Real>(
    e: &Element<T>,
    stiffness: T,
    tension_only: bool,
    l: T,
) -> AxialState<T> {
    let slack = AxialState::slack();
    let extension = l - e.slack_length;
    let half = T::from_f64(0.5);
    if tension_only && extension < T::ZERO {
        return slack;
    }
    if tension_only && extension == T::ZERO {
        // Exactly at the slack length: no force, but the tangent takes the taut side's
        // stiffness (a valid generalised Hessian at the kink), so that a stress-free
        // start — every thesis posture — gets an exact first Newton step instead of a
        // zero-stiffness one.
        return AxialState {
            material_stiffness: stiffness,
            ..slack
        };
    }
    AxialState {
        tension: stiffness * extension,
        material_stiffness: stiffness,
        energy: half * stiffness * extension * extension,
        slack: false,
        valid: true,
        fiber_length: T::ZERO,
    }
}

#[cfg(test)]
mod tests {
    //! Closed forms of each law at, below and above its slack length.
    use super::*;

    fn element(slack_length: f64, law: Law<f64>) -> Element<f64> {
        Element {
            from: 0,
            to: 1,
            slack_length,
            law,
        }
    }

    #[test]
    fn a_linear_tendon_is_slack_below_its_slack_length_and_linear_above() {
        let e = element(2.0, Law::Tendon { stiffness: 10.0 });
        for eval in [evaluate::<f64>, evaluate_linear::<f64>] {
            assert_eq!(eval(&e, 1.5), AxialState::slack());
            let at = eval(&e, 2.0);
            assert_eq!((at.tension, at.energy, at.slack), (0.0, 0.0, true));
            // The taut side's stiffness at the kink (the stress-free first step).
            assert_eq!(at.material_stiffness, 10.0);
            let taut = eval(&e, 2.5);
            assert_eq!((taut.tension, taut.material_stiffness), (5.0, 10.0));
            assert_eq!((taut.energy, taut.slack, taut.valid), (1.25, false, true));
        }
    }

    #[test]
    fn a_strut_pushes_when_shorter_than_its_natural_length() {
        let e = element(2.0, Law::Strut { stiffness: 10.0 });
        for eval in [evaluate::<f64>, evaluate_linear::<f64>] {
            let s = eval(&e, 1.5);
            assert_eq!(
                (s.tension, s.material_stiffness, s.energy),
                (-5.0, 10.0, 1.25)
            );
            assert!(!s.slack && s.valid);
            let at = eval(&e, 2.0);
            assert_eq!((at.tension, at.energy, at.slack), (0.0, 0.0, false));
        }
    }

    #[test]
    fn a_thelen_tendon_is_slack_when_short_and_stiff_from_its_slack_length_on() {
        let fmax = 100.0;
        let e = element(
            0.2,
            Law::Thelen2003Tendon {
                max_isometric_force: fmax,
            },
        );
        let short = evaluate(&e, 0.19);
        assert_eq!(short, AxialState::slack());
        // At the slack length: no force, the toe region's stiffness at 0⁺,
        // F·(1/l_s)·F_toe·k_toe/((e^k_toe − 1)·ε_toe) (Thelen 2003, eq. 4's derivative).
        let at = evaluate(&e, 0.2);
        assert_eq!((at.tension, at.energy, at.slack), (0.0, 0.0, true));
        let e0 = 0.04;
        let t1 = 3.0f64.exp();
        let e_toe = 99.0 * e0 * t1 / (166.0 * t1 - 67.0);
        let k0 = fmax / 0.2 * 0.33 * 3.0 / ((t1 - 1.0) * e_toe);
        assert!(
            (at.material_stiffness - k0).abs() < 1e-9 * k0,
            "{at:?} vs {k0}"
        );
        // Past the toe region: linear, F·(k_lin·(ε − ε_toe) + F_toe).
        let strain = 0.03;
        let taut = evaluate(&e, 0.2 * (1.0 + strain));
        let k_lin = 0.67 / (e0 - e_toe);
        let force = fmax * (k_lin * (strain - e_toe) + 0.33);
        assert!(
            (taut.tension - force).abs() < 1e-9 * force,
            "{taut:?} vs {force}"
        );
        assert!(!taut.slack && taut.valid);
    }
}
