//! The Thelen 2003 force–velocity relation, as OpenSim's `Thelen2003Muscle` evaluates it.
//!
//! Thelen (2003), *Adjustment of muscle mechanics model parameters to simulate dynamic
//! contractions in older adults*, J Biomech Eng 125:70–77, eqs. 6–7, gives the fiber
//! velocity as a function of the fiber force `F = a f_al f_v` (all normalised, the
//! velocity in units of `V_max l_opt`):
//!
//! `v = (0.25 + 0.75a)(F − a f_al)/b`, with `b = a f_al + F/A_f` when shortening
//! (`F ≤ a f_al`) and `b = (2 + 2/A_f)(a f_al F_len − F)/(F_len − 1)` when lengthening.
//!
//! OpenSim (`Thelen2003Muscle::calcdlceN`) extends it linearly, with the slope at the end
//! point, below `F = 0` and above `F = threshold·F_len·a f_al` (`fv_linear_extrap_threshold`),
//! so that every force has a velocity. [`ForceVelocity::velocity`] is that function;
//! [`ForceVelocity::multiplier`] is its exact inverse `f_v(v)`, which is what a
//! length-driven (network) model needs. Because the relation is homogeneous of degree
//! 0 in `(F, a f_al)`, `f_v` depends on the velocity and the activation only.

use crate::error::Error;
use crate::error::{finite, positive};
use crate::real::Real;

#[derive(Clone, Copy, Debug, PartialEq)]
/// The Thelen 2003 force–velocity curve's parameters (OpenSim's defaults).
pub struct ForceVelocity<T> {
    /// `Af`, the shape factor of the concentric branch (OpenSim default 0.25).
    pub af: T,
    /// `Flen`, the normalised asymptotic force when lengthening (OpenSim default 1.4).
    pub flen: T,
    /// `fv_linear_extrap_threshold`, where the eccentric branch turns linear (0.95).
    pub linear_extrapolation_threshold: T,
}

impl<T: Real> Default for ForceVelocity<T> {
    fn default() -> Self {
        ForceVelocity {
            af: T::from_f64(0.25),
            flen: T::from_f64(1.4),
            linear_extrapolation_threshold: T::from_f64(0.95),
        }
    }
}

impl<T: Real> ForceVelocity<T> {
    /// Refuses `Af ≤ 0`, `Flen ≤ 1`, an extrapolation threshold outside (1/`Flen`, 1), and
    /// any non-finite value.
    pub fn validate(&self) -> Result<(), Error> {
        positive("Af", self.af)?;
        if !(finite("Flen", self.flen)? > T::ONE) {
            return Err(Error::OutOfRange {
                field: "Flen",
                value: self.flen.to_f64(),
                min: 1.0,
                max: f64::MAX,
            });
        }
        // OpenSim: the threshold must exceed 1/Flen, so that the linear part starts above
        // the isometric force; below 1 so that it starts before the asymptote.
        let t = finite(
            "fv_linear_extrap_threshold",
            self.linear_extrapolation_threshold,
        )?;
        if !(t * self.flen > T::ONE) || !(t < T::ONE) {
            return Err(Error::OutOfRange {
                field: "fv_linear_extrap_threshold",
                value: t.to_f64(),
                min: (T::ONE / self.flen).to_f64(),
                max: 1.0,
            });
        }
        Ok(())
    }

    /// `0.25 + 0.75a`: Thelen's activation scaling of the maximum velocity.
    fn k(a: T) -> T {
        T::from_f64(0.25) + T::from_f64(0.75) * a
    }
    /// `(2 + 2/A_f)/(F_len − 1)`, the eccentric-branch constant.
    fn c(&self) -> T {
        (T::from_f64(2.0) + T::from_f64(2.0) / self.af) / (self.flen - T::ONE)
    }
    /// Normalised force where the eccentric branch turns linear.
    fn f_threshold(&self) -> T {
        self.linear_extrapolation_threshold * self.flen
    }
    /// Velocity at the eccentric threshold, and the slope `dv/df_v` of the linear part.
    fn eccentric_join(&self, k: T) -> (T, T) {
        let c = self.c();
        let ft = self.f_threshold();
        let v = k * (ft - T::ONE) / (c * (self.flen - ft));
        let d = self.flen - ft;
        (v, k * (self.flen - T::ONE) / (c * d * d))
    }

    /// The two velocities where [`Self::multiplier`] changes formula away from `v = 0`
    /// (its linear extensions begin): `(−k, v_threshold)`, `k = 0.25 + 0.75a`. Between
    /// them and 0 the curve is analytic; `f_v` is continuous with a continuous slope at
    /// both, while at `v = 0` its slope jumps (Thelen's curve has a kink at isometric).
    pub fn joints(&self, a: T) -> (T, T) {
        let k = Self::k(a);
        (-k, self.eccentric_join(k).0)
    }

    /// Distance in `v` from `v = 0` to the pole of the rational branch on the side of the
    /// motion (concentric: at `v = k·A_f`; eccentric: at `v = −k/c`), which sets how finely
    /// a quadrature of `f_v` from `v = 0` must be cut.
    pub(crate) fn pole_distance(&self, a: T, lengthening: bool) -> T {
        let k = Self::k(a);
        if lengthening {
            k / self.c()
        } else {
            k * self.af
        }
    }

    /// Normalised fiber velocity (`V_max l_opt` per second; positive lengthening) at which
    /// the fiber develops the active force `afalfv = a f_al f_v` — OpenSim's `calcdlceN`.
    pub fn velocity(&self, a: T, fal: T, afalfv: T) -> T {
        let k = Self::k(a);
        let afl = a * fal;
        let fm = afalfv;
        let asy_e = afl * self.flen;
        let thresh = self.linear_extrapolation_threshold;
        let two = T::from_f64(2.0);
        let branch_b = |f: T| -> (T, T) {
            if f <= afl {
                (afl + f / self.af, T::ONE / self.af)
            } else {
                (
                    (two + two / self.af) * (afl * self.flen - f) / (self.flen - T::ONE),
                    -(two + two / self.af) / (self.flen - T::ONE),
                )
            }
        };
        if fm > T::ZERO && fm < asy_e * thresh {
            let (b, _) = branch_b(fm);
            k * (fm - afl) / b
        } else {
            let f0 = if fm <= T::ZERO {
                T::ZERO
            } else {
                thresh * asy_e
            };
            let (b, db) = if fm <= T::ZERO {
                (afl + f0 / self.af, T::ONE / self.af)
            } else {
                branch_b(f0)
            };
            let v0 = k * (f0 - afl) / b;
            let slope = k / b - k * (f0 - afl) / (b * b) * db;
            v0 + slope * (fm - f0)
        }
    }

    /// The force–velocity multiplier `f_v` at normalised fiber velocity `v` and activation
    /// `a`: the inverse of [`Self::velocity`], branch by branch.
    pub fn multiplier(&self, a: T, v: T) -> T {
        self.evaluate(a, v).0
    }

    /// `(f_v, d f_v/dv)`.
    pub fn evaluate(&self, a: T, v: T) -> (T, T) {
        let k = Self::k(a);
        let inv_af = T::ONE / self.af;
        if v <= -k {
            // Linear below zero force: v = −k + k(1 + 1/A_f) f_v.
            let s = T::ONE / (k * (T::ONE + inv_af));
            ((v + k) * s, s)
        } else if v <= T::ZERO {
            // Concentric: f_v = (k + v)/(k − v/A_f).
            let d = k - v * inv_af;
            ((k + v) / d, k * (T::ONE + inv_af) / (d * d))
        } else {
            let c = self.c();
            let (v_t, slope) = self.eccentric_join(k);
            if v < v_t {
                // Eccentric: f_v = (k + v c F_len)/(k + v c).
                let d = k + v * c;
                (
                    (k + v * c * self.flen) / d,
                    c * k * (self.flen - T::ONE) / (d * d),
                )
            } else {
                (self.f_threshold() + (v - v_t) / slope, T::ONE / slope)
            }
        }
    }
}

#[cfg(test)]
mod validation {
    use super::ForceVelocity;
    use crate::Error;

    fn with(af: f64, flen: f64, threshold: f64) -> ForceVelocity<f64> {
        ForceVelocity {
            af,
            flen,
            linear_extrapolation_threshold: threshold,
        }
    }

    /// `Af > 0`, `Flen > 1`, and the threshold in (1/`Flen`, 1); NaN is not finite. At
    /// `Flen = 2` the lower limit is exactly 0.5.
    #[test]
    fn each_constant_is_refused_beyond_its_open_interval_and_accepted_inside() {
        assert_eq!(ForceVelocity::<f64>::default().validate(), Ok(()));
        for fv in [
            with(1e-300, 2.0, 0.75),
            with(0.25, 1.0 + 1e-12, 0.999_999_999_999_9),
            with(0.25, 2.0, 0.500_000_001),
        ] {
            assert_eq!(fv.validate(), Ok(()), "{fv:?}");
        }
        for (fv, field, min, max) in [
            (with(0.0, 2.0, 0.75), "Af", f64::MIN_POSITIVE, f64::MAX),
            (with(-1.0, 2.0, 0.75), "Af", f64::MIN_POSITIVE, f64::MAX),
            (with(0.25, 1.0, 0.75), "Flen", 1.0, f64::MAX),
            (with(0.25, 2.0, 0.5), "fv_linear_extrap_threshold", 0.5, 1.0),
            (with(0.25, 2.0, 0.4), "fv_linear_extrap_threshold", 0.5, 1.0),
            (with(0.25, 2.0, 1.0), "fv_linear_extrap_threshold", 0.5, 1.0),
        ] {
            match fv.validate() {
                Err(Error::OutOfRange {
                    field: f,
                    min: lo,
                    max: hi,
                    ..
                }) => assert_eq!((f, lo, hi), (field, min, max), "{fv:?}"),
                other => panic!("{fv:?}: {other:?}"),
            }
        }
        for (fv, field) in [
            (with(f64::NAN, 2.0, 0.75), "Af"),
            (with(0.25, f64::INFINITY, 0.75), "Flen"),
            (with(0.25, 2.0, f64::NAN), "fv_linear_extrap_threshold"),
        ] {
            assert!(
                matches!(fv.validate(), Err(Error::NotFinite { field: f, .. }) if f == field),
                "{fv:?}"
            );
        }
    }
}
