//! Activation dynamics against closed forms and an independent numerical integration.

use tendon_core::muscle::activation::ActivationDynamics;
use tendon_core::muscle::fes::{FesModel, Stimulation};

/// RK4 with many small steps on OpenSim's derivative: an independent reference.
fn rk4(d: &ActivationDynamics<f64>, mut a: f64, u: f64, t: f64) -> f64 {
    let n = 200_000;
    let h = t / n as f64;
    for _ in 0..n {
        let k1 = d.derivative(a, u);
        let k2 = d.derivative(a + 0.5 * h * k1, u);
        let k3 = d.derivative(a + 0.5 * h * k2, u);
        let k4 = d.derivative(a + h * k3, u);
        a += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    a.max(d.minimum_activation)
}

#[test]
fn step_responses_match_the_closed_forms_and_rk4() {
    let d = ActivationDynamics::<f64>::default();
    for &(a0, u) in &[
        (0.01, 1.0),
        (0.2, 0.7),
        (0.9, 0.05),
        (1.0, 0.01),
        (0.5, 0.5),
    ] {
        for &t in &[0.001, 0.01, 0.05, 0.2] {
            let a = d.advance(a0, u, t).unwrap();
            // Closed forms of the separable ODE, evaluated at the computed a:
            let c = 0.5 + 1.5 * u;
            let elapsed = if u > a0 {
                d.activation_time_constant * (-c * ((u - a) / (u - a0)).ln() - 1.5 * (a - a0))
            } else if u < a0 {
                d.deactivation_time_constant / c
                    * (((0.5 + 1.5 * a) / (a - u)).ln() - ((0.5 + 1.5 * a0) / (a0 - u)).ln())
            } else {
                t
            };
            if (a - u).abs() > 1e-9 {
                assert!(
                    (elapsed - t).abs() <= 1e-9 * t.max(1e-3),
                    "a0 {a0} u {u} t {t}: closed form gives t = {elapsed}"
                );
            }
            let reference = rk4(&d, a0, u, t);
            assert!(
                (a - reference).abs() <= 1e-9,
                "a0 {a0} u {u} t {t}: exact {a} vs RK4 {reference}"
            );
            // Exactness: cutting the step does not change the result.
            let half = d
                .advance(d.advance(a0, u, t / 2.0).unwrap(), u, t / 2.0)
                .unwrap();
            assert!((a - half).abs() <= 1e-12, "step splitting: {a} vs {half}");
        }
    }
}

#[test]
fn activation_never_leaves_its_range_and_bad_input_is_refused() {
    let d = ActivationDynamics::<f64>::default();
    assert_eq!(d.advance(0.01, 0.0, 10.0).unwrap(), 0.01);
    assert!((d.advance(0.01, 1.0, 10.0).unwrap() - 1.0).abs() < 1e-12);
    assert!(d.advance(0.5, 1.2, 0.01).is_err());
    assert!(d.advance(0.5, -0.1, 0.01).is_err());
    assert!(d.advance(0.5, 0.5, 0.0).is_err());
    assert!(d.advance(0.5, 0.5, -1.0).is_err());
    assert!(d.advance(0.5, f64::NAN, 0.01).is_err());
    assert!(d.advance(0.5, 0.5, f64::NAN).is_err());
}

/// Regression (a new user's C program): a pulse frequency whose square overflows (1e200 Hz)
/// made the force–frequency factor ∞/∞ = NaN, accepted by `set_stimulation` and refused
/// at every later step. The factor tends to 1; closed form (λν)²/(1 + (λν)²). Such a
/// stimulation is now refused at `set_stimulation` (above 1000 Hz), and the factor
/// still saturates for any frequency.
#[test]
fn an_enormous_frequency_saturates_instead_of_nan() {
    let f = FesModel::<f64>::default();
    for nu in [1e3, 1e155, 1e200, f64::MAX] {
        let x = 0.1 * nu;
        let want = 1.0 / (1.0 + 1.0 / (x * x)); // = x²/(1 + x²), without the overflow
        let got = f.frequency_factor(nu);
        assert!(
            got.is_finite() && (got - want).abs() <= 1e-15,
            "ν = {nu}: {got}"
        );
    }
    let f32m = FesModel::<f32>::default();
    assert_eq!(f32m.frequency_factor(1e30), 1.0);
    // A stimulation that fast is refused, by name and limit, rather than saturated.
    let refused = f.excitation(&Stimulation {
        amplitude: 8.0,
        pulse_width: 300.0,
        frequency: 1e200,
    });
    assert!(
        matches!(
            refused,
            Err(tendon_core::Error::OutOfRange {
                field: "stimulation.frequency (Hz)",
                max: 1000.0,
                ..
            })
        ),
        "{refused:?}"
    );
}

/// A saturation charge's interval is (threshold, most charge]: open below, whichever side a
/// value misses, so the message names the threshold it must exceed; the threshold's is
/// [0, most charge), since at the most charge no saturation fits above it.
#[test]
fn a_saturation_not_above_its_threshold_names_the_threshold() {
    let with = |threshold_charge, saturation_charge| FesModel::<f64> {
        threshold_charge,
        saturation_charge,
        ..FesModel::default()
    };
    for (m, says) in [
        (
            with(250.0, 100.0),
            "saturation_charge = 100 must be above threshold_charge = 250 and at most 2000000",
        ),
        (
            with(250.0, 250.0),
            "saturation_charge = 250 must be above threshold_charge = 250 and at most 2000000",
        ),
        (
            with(250.0, 3e6),
            "saturation_charge = 3000000 must be above threshold_charge = 250 and at most 2000000",
        ),
        (
            with(2e6, 2e6),
            "threshold_charge = 2000000 must be at least 0 and below 2000000",
        ),
        (
            with(3e6, 4e6),
            "threshold_charge = 3000000 must be at least 0 and below 2000000",
        ),
        (
            with(-1.0, 4e6),
            "threshold_charge = -1 must be at least 0 and below 2000000",
        ),
        // Where 12 digits would show the value as an end, both in full.
        (
            with(250.0, 249.99999999999),
            "saturation_charge = 249.99999999999 must be above threshold_charge = 250 and at most 2000000",
        ),
        (
            with(250.0, 2e6f64.next_up()),
            "saturation_charge = 2.0000000000000002e6 must be above threshold_charge = 250 and at most 2000000",
        ),
        (
            with(2e6f64.next_down(), 2e6),
            "",
        ),
        (with(2e6 - 1.0, 2e6), ""),
    ] {
        let said = m
            .validate()
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert_eq!(said, says, "{m:?}");
    }
}

/// Settings checked in f64 by a shell, then taken in the build's precision: each constant
/// rounded to it, none left at its default.
#[test]
fn settings_in_another_precision_keep_each_constant_rounded() {
    let d = ActivationDynamics {
        activation_time_constant: 0.011,
        deactivation_time_constant: 0.047,
        minimum_activation: 0.02,
    };
    let s: ActivationDynamics<f32> = d.in_precision();
    assert_eq!(
        [
            s.activation_time_constant,
            s.deactivation_time_constant,
            s.minimum_activation
        ],
        [0.011f32, 0.047, 0.02]
    );
    let f = FesModel {
        threshold_charge: 120.5,
        saturation_charge: 2600.25,
        frequency_constant: 0.07,
    };
    let g: FesModel<f32> = f.in_precision();
    assert_eq!(
        [
            g.threshold_charge,
            g.saturation_charge,
            g.frequency_constant
        ],
        [120.5f32, 2600.25, 0.07]
    );
    assert_eq!(f.in_precision::<f64>(), f);
}
