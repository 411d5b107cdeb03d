//! Closed-form properties of the Octave-compatible numerics.

use tendon_core::octave::*;

#[test]
fn linspace_ends_and_symmetry() {
    // Closed form: the ends are exact and a symmetric range is antisymmetric.
    for n in [2usize, 3, 7, 100, 101] {
        assert_eq!(linspace(-2.0f64, 2.0, n, 0), -2.0);
        assert_eq!(linspace(-2.0f64, 2.0, n, n - 1), 2.0);
        for i in 0..n {
            assert_eq!(
                linspace(-2.0f64, 2.0, n, i),
                -linspace(-2.0f64, 2.0, n, n - 1 - i)
            );
        }
    }
    assert_eq!(linspace(-1.0f64, 1.0, 101, 50), 0.0);
}

#[test]
fn degree_trig_exact_zeros() {
    // Octave's sind/cosd return exact zeros at multiples of 180° / odd multiples of 90°.
    for k in -4i32..=4 {
        assert_eq!(sind(180.0f64 * k as f64), 0.0);
        assert_eq!(cosd(90.0f64 + 180.0 * k as f64), 0.0);
    }
    assert_eq!(atan2d(1.0f64, 0.0), 90.0);
    assert!((sind(30.0f64) - 0.5).abs() < 1e-15);
    assert!((cosd(60.0f64) - 0.5).abs() < 1e-15);
}
