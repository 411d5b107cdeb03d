//! First-order activation dynamics of OpenSim's `Thelen2003Muscle`
//! (`MuscleFirstOrderActivationDynamicModel`; Thelen 2003 eq. 1 after Winters 1995):
//!
//! `da/dt = (u − a)/τ`, `τ = τ_act·(0.5 + 1.5a)` when `u > a`, `τ_deact/(0.5 + 1.5a)`
//! otherwise, with `a` floored at the minimum activation (OpenSim 4.6 defaults:
//! `τ_act = 0.015 s`, `τ_deact = 0.050 s`, `a_min = 0.01`).
//!
//! [`ActivationDynamics::advance`] integrates it *exactly* over a step of constant
//! excitation (the ODE is separable):
//! - rising (`u > a`): with `w = u − a`, `−c·ln w + 1.5·w = t/τ_act + const`,
//!   `c = 0.5 + 1.5u` — solved for `w` by Newton in `ln w` (convex, monotone: 2–5
//!   iterations to machine precision);
//! - falling (`u < a`): `ln((0.5 + 1.5a)/(a − u)) = c·t/τ_deact + const`, explicit:
//!   `a = (0.5q + u)/(1 − 1.5q)`, `q = (a₀ − u)/(0.5 + 1.5a₀)·e^{−c t/τ_deact}`.
//!
//! So the result does not depend on how a stimulation schedule is cut into steps.

use crate::error::Error;
use crate::error::{finite, in_range};
use crate::real::Real;

#[derive(Clone, Copy, Debug, PartialEq)]
/// First-order activation dynamics (Thelen 2003; OpenSim's defaults).
pub struct ActivationDynamics<T> {
    /// Time constant while activation rises, s.
    pub activation_time_constant: T,
    /// Time constant while it falls, s.
    pub deactivation_time_constant: T,
    /// The floor activation never drops below.
    pub minimum_activation: T,
}

impl<T: Real> Default for ActivationDynamics<T> {
    fn default() -> Self {
        ActivationDynamics {
            activation_time_constant: T::from_f64(0.015),
            deactivation_time_constant: T::from_f64(0.050),
            minimum_activation: T::from_f64(0.01),
        }
    }
}

impl ActivationDynamics<f64> {
    /// These dynamics in precision `T`, each constant rounded to it: for a shell that
    /// checks the values as its caller gave them, in f64, before they are rounded.
    pub fn in_precision<T: Real>(&self) -> ActivationDynamics<T> {
        ActivationDynamics {
            activation_time_constant: T::from_f64(self.activation_time_constant),
            deactivation_time_constant: T::from_f64(self.deactivation_time_constant),
            minimum_activation: T::from_f64(self.minimum_activation),
        }
    }
}

/// The time constants accepted (s): a tenth of a millisecond to ten seconds, around the
/// physiological 5–200 ms (Thelen 2003: 15 ms and 50 ms) by orders of magnitude either way;
/// beyond them a constant is a unit mistake (1e300 froze the activation where it was).
pub const TIME_CONSTANT_RANGE: [f64; 2] = [1e-4, 10.0];

impl<T: Real> ActivationDynamics<T> {
    /// Refuses time constants outside [`TIME_CONSTANT_RANGE`] or not finite and a floor
    /// outside (0, 1).
    pub fn validate(&self) -> Result<(), Error> {
        for (field, v) in [
            ("activation_time_constant", self.activation_time_constant),
            (
                "deactivation_time_constant",
                self.deactivation_time_constant,
            ),
        ] {
            in_range(field, v, TIME_CONSTANT_RANGE)?;
        }
        let m = finite("minimum_activation", self.minimum_activation)?;
        if !(m > T::ZERO) || !(m < T::ONE) {
            return Err(Error::OutOfRange {
                field: "minimum_activation",
                value: m.to_f64(),
                min: 0.0,
                max: 1.0,
            });
        }
        Ok(())
    }

    /// `da/dt` as OpenSim evaluates it.
    pub fn derivative(&self, a: T, u: T) -> T {
        let ac = a.max(self.minimum_activation).min(T::ONE);
        let k = T::from_f64(0.5) + T::from_f64(1.5) * ac;
        if u > ac {
            (u - ac) / (self.activation_time_constant * k)
        } else {
            (u - ac) * k / self.deactivation_time_constant
        }
    }

    /// Activation after `dt` seconds of constant excitation `u`, from `a`.
    pub fn advance(&self, a: T, u: T, dt: T) -> Result<T, Error> {
        if !dt.is_finite() || !(dt > T::ZERO) {
            return Err(Error::OutOfRange {
                field: "dt",
                value: dt.to_f64(),
                min: f64::MIN_POSITIVE,
                max: f64::MAX,
            });
        }
        if !u.is_finite() || u < T::ZERO || u > T::ONE {
            return Err(Error::OutOfRange {
                field: "excitation",
                value: u.to_f64(),
                min: 0.0,
                max: 1.0,
            });
        }
        if !a.is_finite() || a < T::ZERO || a > T::ONE {
            return Err(Error::OutOfRange {
                field: "activation",
                value: a.to_f64(),
                min: 0.0,
                max: 1.0,
            });
        }
        let amin = self.minimum_activation;
        let a0 = a.max(amin);
        let half = T::from_f64(0.5);
        let k15 = T::from_f64(1.5);
        let c = half + k15 * u;
        let next = if u > a0 {
            // −c·y + 1.5·e^y = R with y = ln(u − a); f decreasing and convex in y.
            let w0 = u - a0;
            let y0 = w0.ln();
            let r = dt / self.activation_time_constant - c * y0 + k15 * w0;
            let mut y = y0;
            for _ in 0..60 {
                let ey = y.exp();
                let f = -c * y + k15 * ey - r;
                let df = -c + k15 * ey;
                let step = f / df;
                y -= step;
                if step.abs() <= T::EPSILON * (T::ONE + y.abs()) {
                    break;
                }
            }
            (u - y.exp()).min(u)
        } else if u < a0 {
            let q =
                (a0 - u) / (half + k15 * a0) * (-(c * dt / self.deactivation_time_constant)).exp();
            (half * q + u) / (T::ONE - k15 * q)
        } else {
            a0
        };
        Ok(next.max(amin).min(T::ONE))
    }
}

#[cfg(test)]
mod tests {
    //! Closed forms: the ODE's right-hand side, and its two first integrals.
    use super::*;

    const D: ActivationDynamics<f64> = ActivationDynamics {
        activation_time_constant: 0.015,
        deactivation_time_constant: 0.050,
        minimum_activation: 0.01,
    };

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * (1.0 + b.abs())
    }

    #[test]
    fn the_defaults_are_opensims() {
        assert_eq!(ActivationDynamics::<f64>::default(), D);
        assert_eq!(D.validate(), Ok(()));
        // The limits themselves are accepted.
        let [lo, hi] = TIME_CONSTANT_RANGE;
        for (a, d) in [(lo, hi), (hi, lo)] {
            let at = ActivationDynamics {
                activation_time_constant: a,
                deactivation_time_constant: d,
                minimum_activation: 0.01,
            };
            assert_eq!(at.validate(), Ok(()), "{a}, {d}");
        }
    }

    #[test]
    fn each_bad_parameter_is_refused_by_name() {
        let t = |activation_time_constant, deactivation_time_constant, minimum_activation| {
            ActivationDynamics {
                activation_time_constant,
                deactivation_time_constant,
                minimum_activation,
            }
        };
        for (d, field) in [
            (t(0.0, 0.05, 0.01), "activation_time_constant"),
            (t(-0.015, 0.05, 0.01), "activation_time_constant"),
            (t(f64::INFINITY, 0.05, 0.01), "activation_time_constant"),
            (t(0.015, 0.0, 0.01), "deactivation_time_constant"),
            (t(0.015, f64::NAN, 0.01), "deactivation_time_constant"),
            // Beyond the physical limits (a tenth of a millisecond, ten seconds).
            (t(0.99e-4, 0.05, 0.01), "activation_time_constant"),
            (t(1e300, 0.05, 0.01), "activation_time_constant"),
            (t(0.015, 10.5, 0.01), "deactivation_time_constant"),
            (t(0.015, 5e-324, 0.01), "deactivation_time_constant"),
            (t(0.015, 0.05, 0.0), "minimum_activation"),
            (t(0.015, 0.05, 1.0), "minimum_activation"),
            (t(0.015, 0.05, f64::NAN), "minimum_activation"),
            (t(0.015, 0.05, f64::INFINITY), "minimum_activation"),
        ] {
            // NaN and ∞ are reported as not finite, the rest as out of range.
            match d.validate() {
                Err(Error::OutOfRange {
                    field: f, value, ..
                }) if value.is_finite() => {
                    assert_eq!(f, field, "{d:?}")
                }
                Err(Error::NotFinite {
                    field: f,
                    index: None,
                    value,
                }) if !value.is_finite() => {
                    assert_eq!(f, field, "{d:?}")
                }
                other => panic!("{d:?}: {other:?}"),
            }
        }
    }

    #[test]
    fn the_derivative_is_thelens_eq_1() {
        // Rising: (u − a)/(τ_act·(0.5 + 1.5a)); falling: (u − a)·(0.5 + 1.5a)/τ_deact.
        assert!(close(D.derivative(0.3, 0.8), 0.5 / (0.015 * 0.95), 1e-15));
        assert!(close(D.derivative(0.6, 0.1), -0.5 * 1.4 / 0.05, 1e-15));
        assert_eq!(D.derivative(0.4, 0.4), 0.0);
        // Activation is taken within [a_min, 1].
        assert!(close(D.derivative(0.0, 0.5), 0.49 / (0.015 * 0.515), 1e-15));
        // a = 1.5 is taken as 1: (0 − 1)·2/τ_deact.
        assert!(close(D.derivative(1.5, 0.0), -2.0 / 0.05, 1e-15));
    }

    #[test]
    fn a_rising_step_keeps_its_first_integral() {
        // With w = u − a and c = 0.5 + 1.5u: −c·ln w + 1.5·w grows by exactly dt/τ_act.
        for (a, u, dt) in [
            (0.01, 1.0, 0.002),
            (0.2, 0.6, 0.01),
            (0.5, 0.51, 0.001),
            (0.0, 0.9, 0.03),
        ] {
            let next = D.advance(a, u, dt).unwrap();
            let (c, a0) = (0.5 + 1.5 * u, f64::max(a, 0.01));
            let h = |a: f64| -c * (u - a).ln() + 1.5 * (u - a);
            assert!(next > a0 && next < u, "{a} {u} {dt}: {next}");
            assert!(
                close(h(next) - h(a0), dt / 0.015, 1e-10),
                "{a} {u} {dt}: {next}"
            );
        }
    }

    #[test]
    fn a_falling_step_keeps_its_first_integral() {
        // ln((0.5 + 1.5a)/(a − u)) grows by exactly c·dt/τ_deact.
        for (a, u, dt) in [(1.0, 0.0, 0.01), (0.6, 0.2, 0.05), (0.3, 0.29, 0.001)] {
            let next = D.advance(a, u, dt).unwrap();
            let c = 0.5 + 1.5 * u;
            let g = |a: f64| ((0.5 + 1.5 * a) / (a - u)).ln();
            assert!(next < a && next > u, "{a} {u} {dt}: {next}");
            assert!(
                close(g(next) - g(a), c * dt / 0.05, 1e-10),
                "{a} {u} {dt}: {next}"
            );
        }
    }

    #[test]
    fn a_steady_excitation_holds_and_the_floor_holds() {
        assert_eq!(D.advance(0.4, 0.4, 0.01), Ok(0.4));
        // Below the floor, activation is raised to it, never lowered past it.
        assert_eq!(D.advance(0.0, 0.0, 0.01), Ok(0.01));
        assert_eq!(D.advance(0.005, 0.0, 10.0), Ok(0.01));
        assert_eq!(D.advance(1.0, 1.0, 1.0), Ok(1.0));
        for (a, u, dt, field) in [
            (0.5, 0.5, 0.0, "dt"),
            (0.5, 0.5, f64::INFINITY, "dt"),
            (0.5, 1.0 + 1e-12, 0.01, "excitation"),
            (0.5, -1e-12, 0.01, "excitation"),
            (1.0 + 1e-12, 0.5, 0.01, "activation"),
            (-1e-12, 0.5, 0.01, "activation"),
            (f64::NAN, 0.5, 0.01, "activation"),
        ] {
            match D.advance(a, u, dt) {
                Err(Error::OutOfRange { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{a} {u} {dt}: {other:?}"),
            }
        }
    }
}
