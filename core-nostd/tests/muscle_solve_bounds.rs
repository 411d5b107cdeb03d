//! Bounds on the fiber-length solve of the Thelen muscle at states a fuzzer reached (the
//! `capi` target: the ECRL muscle of models/muscle/ stretched to ~4 m, full activation, a
//! step of 3.6e59 s). There the tendon force is ~1e160 N on the exponential part of the
//! curve, where Newton moves by a fixed 1/k_toe per step; it used to take all 200
//! iterations of every fiber solve, for every evaluation of every Newton iteration of the
//! network solve (milliseconds per call). What must hold: the solve ends in a bounded
//! number of iterations with the root bracketed to roundoff, and the result is finite.
use tendon_core::muscle::thelen2003::{FiberMotion, Thelen2003};

#[test]
fn a_far_stretched_muscle_solves_in_few_iterations() {
    let m: Thelen2003<f64> = Thelen2003::new(304.9, 0.081, 0.224, 0.0).unwrap();
    for (stretch, dt) in [
        (3.72f64, 3.552593421376493e59f64),
        (4.51, 5.8052255498043304e54),
        (3.31, 33.439460784605274),
        (0.5, 1e-3),
        (0.05, 1e-3),
    ] {
        let motion = FiberMotion::Implicit {
            anchor_length: 0.0598833527007506,
            step: dt,
        };
        let s = m.equilibrium_moving(0.224 + stretch, 1.0, motion).unwrap();
        assert!(
            s.iterations <= 100,
            "stretch {stretch} m: {} iterations",
            s.iterations
        );
        assert!(
            s.force.is_finite() && s.fiber_length.is_finite(),
            "stretch {stretch} m: {s:?}"
        );
        // The fiber and tendon lengths add up to the unit's length (no pennation here).
        assert!(
            (s.fiber_length + s.tendon_length - (0.224 + stretch)).abs()
                <= 1e-12 * (0.224 + stretch)
        );
    }
}
