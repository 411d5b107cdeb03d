//! MATLAB/Octave-compatible numerics used by *thesis mode*, so that the replica of the
//! appendix code agrees with GNU Octave running that code to rounding level.
//!
//! Each function reproduces the formula of GNU Octave 7.3 (Debian bookworm's `octave`),
//! the reference the tests run: `linspace` (liboctave `linspace`, filled symmetrically
//! from both ends), `atan2d`, `sind`, `cosd` (scripts/elfun/*.m) and `mod`
//! (liboctave `octave::math::mod`).

use crate::real::Real;

/// Element `i` (0-based) of Octave's `linspace(a, b, n)`.
///
/// Octave ≥ 7 builds the vector from both ends: `a + i·δ` for the first half,
/// `b − (n−1−i)·δ` for the second, `δ = (b − a)/(n − 1)`, the middle element of an odd
/// `n` is `(a + b)/2` (0 when `a == −b`). `i` must be `< n`; `n ≥ 2`.
pub fn linspace<T: Real>(a: T, b: T, n: usize, i: usize) -> T {
    if n < 2 {
        return b;
    }
    if i == 0 {
        return a;
    }
    if i + 1 >= n {
        return b;
    }
    let delta = (b - a) / T::from_usize(n - 1);
    let half = n / 2;
    if i < half {
        a + T::from_usize(i) * delta
    } else if n % 2 == 1 && i == half {
        if a == -b {
            T::ZERO
        } else {
            (a + b) / T::from_f64(2.0)
        }
    } else {
        b - T::from_usize(n - 1 - i) * delta
    }
}

/// Element `i` of `flip(linspace(a, b, n))`.
pub fn linspace_flipped<T: Real>(a: T, b: T, n: usize, i: usize) -> T {
    linspace(a, b, n, n - 1 - i)
}

/// Octave's `mod(x, y)`: `x − y·floor(x/y)`, exactly 0 when `x/y` is an integer.
pub fn modulo<T: Real>(x: T, y: T) -> T {
    if y == T::ZERO {
        return x;
    }
    let q = x / y;
    if q.round() == q {
        T::ZERO
    } else {
        x - y * q.floor()
    }
}

/// Octave's `atan2d(y, x) = 180 ./ pi .* atan2(y, x)`, in degrees.
pub fn atan2d<T: Real>(y: T, x: T) -> T {
    T::from_f64(180.0) / T::PI * y.atan2(x)
}

/// Octave's `sind(x)`: the angle is reduced to [−180, 180) first and `sind(±180) = 0`
/// exactly, so that vertical and horizontal elements get exact zeros.
pub fn sind<T: Real>(x: T) -> T {
    let d180 = T::from_f64(180.0);
    let r = modulo(x - d180, T::from_f64(360.0)) - d180;
    if r == -d180 {
        T::ZERO
    } else {
        (r / d180 * T::PI).sin()
    }
}

/// Octave's `cosd(x) = sind(x + 90)`.
pub fn cosd<T: Real>(x: T) -> T {
    sind(x + T::from_f64(90.0))
}
