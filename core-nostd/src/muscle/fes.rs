//! Functional electrical stimulation → excitation, for the stimulator use case.
//!
//! Following Riener, Quintern & Schmidt (1996), *Biomechanical model of the human knee
//! evaluated by neuromuscular stimulation*, J Biomech 29:1157–1167, the excitation is
//! the product of a recruitment curve and a force–frequency relation:
//!
//! - recruitment `r(Q)` of the pulse charge `Q = amplitude × pulse width` (mA·µs = nC):
//!   0 below the threshold charge, 1 above the saturation charge, and the smooth cubic
//!   `3s² − 2s³`, `s = (Q − Q_th)/(Q_sat − Q_th)`, between (the sigmoid shape of measured
//!   recruitment curves, Durfee & MacLean 1989);
//! - frequency `f(ν) = (λν)²/(1 + (λν)²)` (Riener 1996, eq. 5), `λ` in seconds.
//!
//! The defaults are ILLUSTRATIVE, chosen so that the thesis' stimulation (Table 3.2.1:
//! 5 mA, 500 µs, 50 Hz, "near-submaximal") gives an excitation of about 0.88; fit them
//! to the muscle and electrode at hand.

use crate::error::{finite, in_range};
use crate::error::{End, Error};
use crate::real::Real;

#[derive(Clone, Copy, Debug, PartialEq)]
/// Recruitment and force–frequency of a stimulated muscle (Riener 1996).
pub struct FesModel<T> {
    /// Charge per pulse at which recruitment starts (nC = mA·µs).
    pub threshold_charge: T,
    /// Charge per pulse at which every motor unit is recruited (nC).
    pub saturation_charge: T,
    /// Shape constant of the force–frequency relation (s).
    pub frequency_constant: T,
}

/// One stimulation setting.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stimulation<T> {
    /// Pulse amplitude (mA).
    pub amplitude: T,
    /// Pulse width (µs).
    pub pulse_width: T,
    /// Pulse frequency (Hz).
    pub frequency: T,
}

/// Largest pulse amplitude accepted (mA): above every stimulator's range (surface
/// stimulators reach about 150 mA, implanted ones tens of mA).
pub const MAX_AMPLITUDE: f64 = 200.0;

/// Largest pulse width accepted (µs): 10 ms, ten times the longest FES pulse in use.
pub const MAX_PULSE_WIDTH: f64 = 10_000.0;

/// Largest pulse frequency accepted (Hz): FES trains run at 1–100 Hz; kilohertz currents
/// block a nerve instead of recruiting it, which the force–frequency relation does not
/// describe.
pub const MAX_FREQUENCY: f64 = 1_000.0;

/// Largest recruitment charge accepted (nC): the charge of the largest pulse accepted,
/// [`MAX_AMPLITUDE`] × [`MAX_PULSE_WIDTH`]; a threshold or saturation beyond it is no
/// pulse's.
pub const MAX_CHARGE: f64 = MAX_AMPLITUDE * MAX_PULSE_WIDTH;

/// The force–frequency constants accepted (s): `λν` from 0.01 at 1 kHz at the smallest (an
/// excitation of 1e-4 at most) to 100 at 1 Hz at the largest (1 − 1e-4 at least), beyond
/// which the relation is a constant over every frequency accepted.
pub const FREQUENCY_CONSTANT_RANGE: [f64; 2] = [1e-5, 100.0];

/// Microseconds per second (a pulse of `w` µs at `ν` Hz fits its period when `w·ν ≤ 10⁶`).
const US_PER_S: f64 = 1e6;

/// Milliamperes per ampere.
const MA_PER_A: f64 = 1e3;

impl<T: Real> Stimulation<T> {
    /// [`MAX_AMPLITUDE`], [`MAX_PULSE_WIDTH`] and [`MAX_FREQUENCY`] in SI (A, s, Hz), as
    /// an FMI importer's bounds.
    pub fn limits_si() -> (f64, f64, f64) {
        (
            MAX_AMPLITUDE / MA_PER_A,
            MAX_PULSE_WIDTH / US_PER_S,
            MAX_FREQUENCY,
        )
    }

    /// A stimulation given in SI (amplitude in A, pulse width in s, frequency in Hz), as an
    /// FMI importer passes it; the core's units are a stimulator's own, mA and µs. The one
    /// place these are converted.
    pub fn from_si(amplitude_a: T, pulse_width_s: T, frequency_hz: T) -> Self {
        Stimulation {
            amplitude: amplitude_a * T::from_f64(MA_PER_A),
            pulse_width: pulse_width_s * T::from_f64(US_PER_S),
            frequency: frequency_hz,
        }
    }
}

/// Nanocoulombs per coulomb: the FES charges are nC (mA·µs) in the core, C in SI.
const NC_PER_C: f64 = 1e9;

impl<T: Real> FesModel<T> {
    /// The recruitment threshold and saturation charges in coulombs (SI).
    pub fn charges_si(&self) -> (T, T) {
        let c = T::from_f64(1.0 / NC_PER_C);
        (self.threshold_charge * c, self.saturation_charge * c)
    }

    /// [`MAX_CHARGE`] in coulombs (SI), as an FMI importer's bound.
    pub fn max_charge_si() -> f64 {
        MAX_CHARGE / NC_PER_C
    }

    /// Sets the recruitment threshold and saturation charges from coulombs (SI).
    pub fn set_charges_si(&mut self, threshold_c: T, saturation_c: T) {
        let nc = T::from_f64(NC_PER_C);
        self.threshold_charge = threshold_c * nc;
        self.saturation_charge = saturation_c * nc;
    }
}

impl FesModel<f64> {
    /// This model in precision `T`, each constant rounded to it: for a shell that checks
    /// the values as its caller gave them, in f64, before they are rounded.
    pub fn in_precision<T: Real>(&self) -> FesModel<T> {
        FesModel {
            threshold_charge: T::from_f64(self.threshold_charge),
            saturation_charge: T::from_f64(self.saturation_charge),
            frequency_constant: T::from_f64(self.frequency_constant),
        }
    }
}

impl<T: Real> Default for FesModel<T> {
    fn default() -> Self {
        FesModel {
            threshold_charge: T::from_f64(250.0),
            saturation_charge: T::from_f64(3000.0),
            frequency_constant: T::from_f64(0.1),
        }
    }
}

impl<T: Real> FesModel<T> {
    /// Refuses a threshold outside `[0, MAX_CHARGE)` (at [`MAX_CHARGE`] no saturation
    /// could lie above it), a saturation not above the threshold or above [`MAX_CHARGE`], a
    /// frequency constant outside [`FREQUENCY_CONSTANT_RANGE`], and any non-finite value.
    pub fn validate(&self) -> Result<(), Error> {
        let th = finite("threshold_charge", self.threshold_charge)?;
        if !(th >= T::ZERO && th < T::from_f64(MAX_CHARGE)) {
            return Err(Error::OutOfInterval {
                field: "threshold_charge",
                value: th.to_f64(),
                low: End::limit(0.0, false),
                high: End::limit(MAX_CHARGE, true),
            });
        }
        let sat = finite("saturation_charge", self.saturation_charge)?;
        if !(sat > th) || sat > T::from_f64(MAX_CHARGE) {
            return Err(Error::OutOfInterval {
                field: "saturation_charge",
                value: sat.to_f64(),
                low: End {
                    at: th.to_f64(),
                    open: true,
                    of: Some("threshold_charge"),
                },
                high: End::limit(MAX_CHARGE, false),
            });
        }
        in_range(
            "frequency_constant",
            self.frequency_constant,
            FREQUENCY_CONSTANT_RANGE,
        )?;
        Ok(())
    }

    /// Recruited fraction for a pulse of `charge` nC.
    pub fn recruitment(&self, charge: T) -> T {
        if charge <= self.threshold_charge {
            T::ZERO
        } else if charge >= self.saturation_charge {
            T::ONE
        } else {
            let s =
                (charge - self.threshold_charge) / (self.saturation_charge - self.threshold_charge);
            s * s * (T::from_f64(3.0) - T::from_f64(2.0) * s)
        }
    }

    /// Force–frequency factor.
    pub fn frequency_factor(&self, frequency: T) -> T {
        let x = self.frequency_constant * frequency;
        let x2 = x * x;
        // Above 1 in the form 1/(1 + 1/x²): for a frequency whose square overflows it is 1,
        // where x²/(1 + x²) would be ∞/∞ = NaN.
        if x2 > T::ONE {
            T::ONE / (T::ONE + T::ONE / x2)
        } else {
            x2 / (T::ONE + x2)
        }
    }

    /// Excitation in [0, 1] for a stimulation. Refused: a value that is not finite,
    /// negative or above its limit ([`MAX_AMPLITUDE`] mA, [`MAX_PULSE_WIDTH`] µs,
    /// [`MAX_FREQUENCY`] Hz), and a pulse longer than the period between pulses.
    pub fn excitation(&self, s: &Stimulation<T>) -> Result<T, Error> {
        for (field, v, max) in [
            ("stimulation.amplitude (mA)", s.amplitude, MAX_AMPLITUDE),
            (
                "stimulation.pulse_width (us)",
                s.pulse_width,
                MAX_PULSE_WIDTH,
            ),
            ("stimulation.frequency (Hz)", s.frequency, MAX_FREQUENCY),
        ] {
            let v = finite(field, v)?;
            if !(v >= T::ZERO) || !(v <= T::from_f64(max)) {
                return Err(Error::OutOfRange {
                    field,
                    value: v.to_f64(),
                    min: 0.0,
                    max,
                });
            }
        }
        if s.pulse_width * s.frequency > T::from_f64(US_PER_S) {
            return Err(Error::OutOfRange {
                field: "stimulation.pulse_width (us, at most the period 1/frequency)",
                value: s.pulse_width.to_f64(),
                min: 0.0,
                max: US_PER_S / s.frequency.to_f64(),
            });
        }
        Ok(self.recruitment(s.amplitude * s.pulse_width) * self.frequency_factor(s.frequency))
    }
}

#[cfg(test)]
mod tests {
    //! Closed forms of Riener 1996's recruitment and force–frequency relations.
    use super::*;

    const DEFAULT: FesModel<f64> = FesModel {
        threshold_charge: 250.0,
        saturation_charge: 3000.0,
        frequency_constant: 0.1,
    };

    fn with(
        threshold_charge: f64,
        saturation_charge: f64,
        frequency_constant: f64,
    ) -> FesModel<f64> {
        FesModel {
            threshold_charge,
            saturation_charge,
            frequency_constant,
        }
    }

    #[test]
    fn the_defaults_are_the_documented_ones_and_valid() {
        assert_eq!(FesModel::<f64>::default(), DEFAULT);
        assert_eq!(DEFAULT.validate(), Ok(()));
        // A zero threshold is a muscle that answers any charge; the limits are accepted.
        assert_eq!(with(0.0, 1.0, 1e-5).validate(), Ok(()));
        assert_eq!(with(0.0, MAX_CHARGE, 100.0).validate(), Ok(()));
        assert_eq!(MAX_CHARGE, 2e6, "200 mA for 10 ms");
        // In SI: 2 mC.
        assert_eq!(FesModel::<f64>::max_charge_si(), 2e-3);
    }

    #[test]
    fn each_bad_parameter_is_refused_by_name() {
        for (m, field) in [
            (with(-1.0, 3000.0, 0.1), "threshold_charge"),
            (with(f64::NAN, 3000.0, 0.1), "threshold_charge"),
            (with(f64::INFINITY, 3000.0, 0.1), "threshold_charge"),
            (with(250.0, 250.0, 0.1), "saturation_charge"),
            (with(250.0, 100.0, 0.1), "saturation_charge"),
            (with(250.0, f64::INFINITY, 0.1), "saturation_charge"),
            (with(250.0, f64::NAN, 0.1), "saturation_charge"),
            (with(250.0, 3000.0, 0.0), "frequency_constant"),
            (with(250.0, 3000.0, -0.1), "frequency_constant"),
            (with(250.0, 3000.0, f64::INFINITY), "frequency_constant"),
            (with(250.0, 3000.0, f64::NAN), "frequency_constant"),
            // Beyond the physical limits: no pulse carries the charge, or the relation is
            // flat over every frequency accepted.
            (with(2.1e6, 3e6, 0.1), "threshold_charge"),
            (with(MAX_CHARGE, MAX_CHARGE, 0.1), "threshold_charge"),
            (with(250.0, 2.1e6, 0.1), "saturation_charge"),
            (with(250.0, f64::MAX, 0.1), "saturation_charge"),
            (with(250.0, 3000.0, 0.99e-5), "frequency_constant"),
            (with(250.0, 3000.0, 5e-324), "frequency_constant"),
            (with(250.0, 3000.0, 101.0), "frequency_constant"),
        ] {
            // NaN and ∞ are reported as not finite, the rest as out of range.
            match m.validate() {
                Err(Error::OutOfRange {
                    field: f, value, ..
                })
                | Err(Error::OutOfInterval {
                    field: f, value, ..
                }) if value.is_finite() => {
                    assert_eq!(f, field, "{m:?}")
                }
                Err(Error::NotFinite {
                    field: f,
                    index: None,
                    value,
                }) if !value.is_finite() => {
                    assert_eq!(f, field, "{m:?}")
                }
                other => panic!("{m:?}: {other:?}"),
            }
        }
    }

    #[test]
    fn recruitment_is_the_smoothstep_between_threshold_and_saturation() {
        let f = DEFAULT;
        assert_eq!(f.recruitment(250.0), 0.0);
        assert_eq!(f.recruitment(3000.0), 1.0);
        assert_eq!(f.recruitment(1e9), 1.0);
        // s = 1/4: 3s² − 2s³ = 5/32; s = 3/4: 27/32.
        for (s, r) in [(0.25, 5.0 / 32.0), (0.75, 27.0 / 32.0)] {
            let q = 250.0 + s * 2750.0;
            assert!((f.recruitment(q) - r).abs() < 1e-15, "{s}");
        }
    }

    #[test]
    fn frequency_factor_is_riener_eq_5_on_both_sides_of_one() {
        let f = DEFAULT;
        // λν = ½, 1, 2: ¼/(5/4), ½, 4/5.
        for (nu, want) in [(0.0, 0.0), (5.0, 0.2), (10.0, 0.5), (20.0, 0.8)] {
            assert!((f.frequency_factor(nu) - want).abs() < 1e-15, "{nu}");
        }
    }

    #[test]
    fn excitation_is_recruitment_times_frequency_factor() {
        let f = DEFAULT;
        // The thesis' 5 mA, 500 µs, 50 Hz: Q = 2500 nC, s = 2250/2750, λν = 5.
        let s: f64 = 2250.0 / 2750.0;
        let want = s * s * (3.0 - 2.0 * s) * (25.0 / 26.0);
        let u = f
            .excitation(&Stimulation {
                amplitude: 5.0,
                pulse_width: 500.0,
                frequency: 50.0,
            })
            .unwrap();
        assert!((u - want).abs() < 1e-15, "{u} vs {want}");
        let off = Stimulation {
            amplitude: 0.0,
            pulse_width: 500.0,
            frequency: 50.0,
        };
        assert_eq!(f.excitation(&off), Ok(0.0));
        // Each limit itself is accepted, and so is a pulse exactly as long as its period.
        for (amplitude, pulse_width, frequency) in [
            (200.0, 500.0, 50.0),
            (5.0, 10_000.0, 100.0),
            (5.0, 1000.0, 1000.0),
            (5.0, 2000.0, 500.0),
        ] {
            let at = Stimulation {
                amplitude,
                pulse_width,
                frequency,
            };
            assert!(f.excitation(&at).is_ok(), "{at:?}");
        }
        for (bad, field) in [
            (
                Stimulation {
                    amplitude: -1e-9,
                    ..off
                },
                "stimulation.amplitude (mA)",
            ),
            (
                Stimulation {
                    pulse_width: f64::INFINITY,
                    ..off
                },
                "stimulation.pulse_width (us)",
            ),
            (
                Stimulation {
                    frequency: -50.0,
                    ..off
                },
                "stimulation.frequency (Hz)",
            ),
            (
                Stimulation {
                    amplitude: 200.0 + 1e-12,
                    ..off
                },
                "stimulation.amplitude (mA)",
            ),
            (
                Stimulation {
                    pulse_width: 10_000.0 + 1e-9,
                    frequency: 1.0,
                    ..off
                },
                "stimulation.pulse_width (us)",
            ),
            (
                Stimulation {
                    frequency: 1000.0 + 1e-10,
                    pulse_width: 1.0,
                    ..off
                },
                "stimulation.frequency (Hz)",
            ),
            (
                Stimulation {
                    pulse_width: 2000.0 + 1e-9,
                    frequency: 500.0,
                    ..off
                },
                "stimulation.pulse_width (us, at most the period 1/frequency)",
            ),
        ] {
            match f.excitation(&bad) {
                Err(Error::OutOfRange {
                    field: got, value, ..
                }) if value.is_finite() => {
                    assert_eq!(got, field)
                }
                Err(Error::NotFinite {
                    field: got, value, ..
                }) if !value.is_finite() => {
                    assert_eq!(got, field)
                }
                other => panic!("{bad:?}: {other:?}"),
            }
        }
        // The limit a pulse too long for its period is given: the period, 1/500 s = 2000 µs.
        let long = Stimulation {
            pulse_width: 2500.0,
            frequency: 500.0,
            ..off
        };
        assert!(
            matches!(f.excitation(&long), Err(Error::OutOfRange { min, max, .. }) if min == 0.0 && max == 2000.0),
            "{:?}",
            f.excitation(&long)
        );
    }

    #[test]
    fn si_units_convert_to_milliamps_microseconds_and_nanocoulombs() {
        // The limits in SI are the limits the core checks, converted.
        let (a, w, nu) = Stimulation::<f64>::limits_si();
        let max = Stimulation::<f64>::from_si(a, w, nu);
        assert!((max.amplitude - MAX_AMPLITUDE).abs() < 1e-12, "{max:?}");
        assert!((max.pulse_width - MAX_PULSE_WIDTH).abs() < 1e-9, "{max:?}");
        assert_eq!(max.frequency, MAX_FREQUENCY);
        let s = Stimulation::<f64>::from_si(0.005, 500e-6, 50.0);
        assert!((s.amplitude - 5.0).abs() < 1e-15 && (s.pulse_width - 500.0).abs() < 1e-12);
        assert_eq!(s.frequency, 50.0);
        let mut f = DEFAULT;
        let (th, sat) = f.charges_si();
        assert!((th - 250e-9).abs() < 1e-22 && (sat - 3e-6).abs() < 1e-21);
        f.set_charges_si(1e-7, 2e-6);
        assert!((f.threshold_charge - 100.0).abs() < 1e-12);
        assert!((f.saturation_charge - 2000.0).abs() < 1e-12);
    }
}
