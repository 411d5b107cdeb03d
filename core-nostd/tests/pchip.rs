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
    assert_eq!((p.len(), p.is_empty()), (5, false));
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
    let e = Pchip::<f64, 4>::new(&[0.0, 1.0, 0.5], &[1.0, 2.0, 3.0]).unwrap_err();
    assert_eq!(
        e,
        Error::NotIncreasing {
            field: "x",
            index: 2,
            previous: 1.0,
            value: 0.5
        }
    );
    let e = Pchip::<f64, 4>::new(&[0.0, 1.0], &[1.0, f64::NAN]).unwrap_err();
    assert!(matches!(e, Error::NotFinite { index: Some(1), .. }));
    let e = Pchip::<f64, 2>::new(&[0.0, 1.0, 2.0], &[1.0, 2.0, 3.0]).unwrap_err();
    assert!(matches!(e, Error::CapacityExceeded { capacity: 2, .. }));
}

/// Test vectors from GNU Octave's `pchip` (7.3.0): tables in `data/pchip_tables.csv`
/// (`set,x,y`: two- and three-point tables, flat runs, samples at zero between sign
/// changes, end slopes clamped to 0 and to three times the secant at either end, a steep step, random
/// tables), Octave's values at samples, midpoints, off-centre points and beyond both ends
/// in `data/pchip_octave.csv` (`set,xi,yi`), written by
/// `octave-cli tests/octave/pchip_eval.m data/pchip_tables.csv QUERY.csv data/pchip_octave.csv`.
/// The crosscheck test `committed_pchip_vectors_are_octaves` re-runs Octave on them.
#[test]
fn matches_octaves_test_vectors() {
    fn rows(text: &str) -> Vec<Vec<f64>> {
        text.lines()
            .skip(1)
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect()
    }
    let tables = rows(include_str!("data/pchip_tables.csv"));
    let values = rows(include_str!("data/pchip_octave.csv"));
    let sets = tables.last().unwrap()[0] as usize + 1;
    let mut checked = 0;
    for set in 0..sets {
        let (x, y): (Vec<f64>, Vec<f64>) = tables
            .iter()
            .filter(|r| r[0] as usize == set)
            .map(|r| (r[1], r[2]))
            .unzip();
        let p: Pchip<f64, 16> = Pchip::new(&x, &y).unwrap();
        let scale = y.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        for r in values.iter().filter(|r| r[0] as usize == set) {
            let (xi, yi) = (r[1], r[2]);
            let got = p.eval(xi);
            // Octave's operations in Octave's order: equal to a few roundings.
            assert!(
                (got - yi).abs() <= 8.0 * f64::EPSILON * scale,
                "set {set} at {xi}: {got} vs Octave's {yi}"
            );
            checked += 1;
        }
    }
    assert_eq!(checked, values.len());
    assert!(sets >= 20 && checked > 400, "{sets} sets, {checked} values");
}

/// The domain is the first and last sample, whatever the table's length.
#[test]
fn domain_is_the_first_and_last_sample() {
    let p = Pchip::<f64, 8>::new(&[-3.5, -1.0, 2.0, 7.25], &[1.0, 0.0, 4.0, 2.0]).unwrap();
    assert_eq!(p.domain(), (-3.5, 7.25));
    let two = Pchip::<f64, 8>::new(&[1.0, 2.0], &[5.0, 6.0]).unwrap();
    assert_eq!(two.domain(), (1.0, 2.0));
}
