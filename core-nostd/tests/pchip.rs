//! Closed-form properties of PCHIP (Octave agreement: tests/tests/pchip_octave.rs).

use tendon_core::pchip::Pchip;
use tendon_core::Error;

#[test]
fn reproduces_samples_and_linear_data() {
    // Closed form: an interpolant passes through its samples, and PCHIP reproduces
    // straight lines exactly (all slopes equal the secant).
    let x = [-30.0f64, -10.0, 0.0, 25.0, 60.0];
    let y = [1.0, 5.0, -2.0, 3.0, 3.0];
    let p: Pchip<f64, 8> = Pchip::new(&x, &y).unwrap();
    for i in 0..x.len() {
        assert!((p.eval(x[i]) - y[i]).abs() < 1e-12);
    }
    let yl: [f64; 5] = core::array::from_fn(|i| 2.0 * x[i] - 7.0);
    let pl: Pchip<f64, 8> = Pchip::new(&x, &yl).unwrap();
    for k in 0..=200 {
        let xi = -40.0 + k as f64 * 0.5;
        assert!((pl.eval(xi) - (2.0 * xi - 7.0)).abs() < 1e-9);
    }
}

#[test]
fn monotone_data_stay_monotone() {
    // Shape preservation (Fritsch–Carlson): monotone data give a monotone interpolant.
    let x = [0.0f64, 1.0, 1.5, 4.0, 4.1, 9.0];
    let y = [0.0f64, 0.1, 5.0, 5.1, 9.0, 9.0];
    let p: Pchip<f64, 8> = Pchip::new(&x, &y).unwrap();
    let mut prev = p.eval(0.0);
    for k in 1..=900 {
        let v = p.eval(k as f64 * 0.01);
        assert!(v >= prev - 1e-12);
        prev = v;
    }
}

#[test]
fn rejects_bad_tables() {
    let e = Pchip::<f64, 4>::new(&[1.0], &[1.0]).unwrap_err();
    assert!(matches!(
        e,
        Error::TooFewPoints {
            count: 1,
            min: 2,
            ..
        }
    ));
    let e = Pchip::<f64, 4>::new(&[0.0, 1.0, 1.0], &[1.0, 2.0, 3.0]).unwrap_err();
    assert!(matches!(e, Error::NotIncreasing { index: 2, .. }));
    let e = Pchip::<f64, 4>::new(&[0.0, 1.0], &[1.0, f64::NAN]).unwrap_err();
    assert!(matches!(e, Error::NotFinite { index: 1, .. }));
    let e = Pchip::<f64, 2>::new(&[0.0, 1.0, 2.0], &[1.0, 2.0, 3.0]).unwrap_err();
    assert!(matches!(e, Error::CapacityExceeded { capacity: 2, .. }));
}
