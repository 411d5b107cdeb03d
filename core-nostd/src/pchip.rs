//! Piecewise cubic Hermite interpolation, identical to MATLAB/Octave `pchip`.
//!
//! The thesis fits the measured active torque–angle table with a piecewise cubic
//! interpolant (seed §3.2.2, §3.3.1) and drives the network with it. The CLI contract (docs/cli.md) fixes that
//! interpolant as `pchip`. The slopes are SLATEC `DPCHIM` (Fritsch & Carlson 1980 with
//! the Brodlie modification of Butland's formula), which is what Octave's
//! `__pchip_deriv__` calls and what MATLAB's `pchip` computes; the end slopes use the
//! shape-preserving non-centred three-point formula. Coefficients and evaluation follow
//! Octave's `pchip.m`/`ppval.m` operation for operation (Horner form in the local
//! offset), so results agree with Octave to rounding. Outside the table the end cubics
//! are extrapolated, as `pchip` does.

use crate::error::Error;
use crate::real::Real;

/// A PCHIP interpolant over at most `M` samples, stored in fixed arrays.
#[derive(Clone, Copy, Debug)]
pub struct Pchip<T, const M: usize> {
    len: usize,
    x: [T; M],
    /// Per interval `i`: value, slope, and the quadratic and cubic Horner coefficients.
    f1: [T; M],
    d1: [T; M],
    c2: [T; M],
    c3: [T; M],
}

/// SLATEC `DPCHST`: the sign of `a·b` (0 when either is 0), without forming the product.
fn sign_product<T: Real>(a: T, b: T) -> T {
    let sa = if a > T::ZERO {
        T::ONE
    } else if a < T::ZERO {
        -T::ONE
    } else {
        T::ZERO
    };
    let sb = if b > T::ZERO {
        T::ONE
    } else if b < T::ZERO {
        -T::ONE
    } else {
        T::ZERO
    };
    sa * sb
}

impl<T: Real, const M: usize> Pchip<T, M> {
    /// Builds the interpolant of `ys` over strictly increasing, finite `xs`; errors
    /// name the columns `x` and `y` (see [`Pchip::with_names`]).
    pub fn new(xs: &[T], ys: &[T]) -> Result<Self, Error> {
        Self::with_names(xs, ys, "x", "y")
    }

    /// As [`Pchip::new`], naming the two columns in error messages.
    pub fn with_names(
        xs: &[T],
        ys: &[T],
        field_x: &'static str,
        field_y: &'static str,
    ) -> Result<Self, Error> {
        let n = xs.len();
        if ys.len() != n {
            return Err(Error::CapacityExceeded {
                field: field_y,
                count: ys.len(),
                capacity: n,
            });
        }
        if n < 2 {
            return Err(Error::TooFewPoints {
                field: field_x,
                count: n,
                min: 2,
            });
        }
        if n > M {
            return Err(Error::CapacityExceeded {
                field: field_x,
                count: n,
                capacity: M,
            });
        }
        for i in 0..n {
            if !xs[i].is_finite() {
                return Err(Error::NotFinite {
                    field: field_x,
                    index: Some(i),
                    value: xs[i].to_f64(),
                });
            }
            if !ys[i].is_finite() {
                return Err(Error::NotFinite {
                    field: field_y,
                    index: Some(i),
                    value: ys[i].to_f64(),
                });
            }
            if i > 0 && !(xs[i] > xs[i - 1]) {
                return Err(Error::NotIncreasing {
                    field: field_x,
                    index: i,
                    previous: xs[i - 1].to_f64(),
                    value: xs[i].to_f64(),
                });
            }
        }
        let mut d = [T::ZERO; M];
        slopes(&xs[..n], &ys[..n], &mut d[..n]);

        let mut p = Pchip {
            len: n,
            x: [T::ZERO; M],
            f1: [T::ZERO; M],
            d1: [T::ZERO; M],
            c2: [T::ZERO; M],
            c3: [T::ZERO; M],
        };
        p.x[..n].copy_from_slice(&xs[..n]);
        // Octave pchip.m ("taken from SLATEC"): per interval
        //   delta = Δy/h, del1 = (d1 − delta)/h, del2 = (d2 − delta)/h,
        //   c3 = (del1 + del2)/h, c2 = −(del1 + del2) − del1.
        for i in 0..n - 1 {
            let h = xs[i + 1] - xs[i];
            let delta = (ys[i + 1] - ys[i]) / h;
            let del1 = (d[i] - delta) / h;
            let del2 = (d[i + 1] - delta) / h;
            let c3 = del1 + del2;
            p.c2[i] = -c3 - del1;
            p.c3[i] = c3 / h;
            p.d1[i] = d[i];
            p.f1[i] = ys[i];
        }
        Ok(p)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.len
    }

    /// The first and last sample's abscissa: [`Pchip::eval`] interpolates between them
    /// and extrapolates the end cubics outside.
    ///
    /// ```
    /// use tendon_core::pchip::Pchip;
    /// let p = Pchip::<f64, 4>::new(&[-10.0, 0.0, 20.0], &[1.0, 2.0, 0.5]).unwrap();
    /// assert_eq!(p.domain(), (-10.0, 20.0));
    /// ```
    pub fn domain(&self) -> (T, T) {
        (self.x[0], self.x[self.len - 1])
    }

    /// Always false: an interpolant has at least two samples.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The interpolant at `xi` (end cubics extrapolated, as `ppval` with `lookup(…,"lr")`).
    pub fn eval(&self, xi: T) -> T {
        let n = self.len;
        // lookup(x, xi, "lr"): largest i with x[i] <= xi, clamped to [0, n−2].
        let mut lo = 0usize;
        let mut hi = n - 1; // invariant: x[lo] <= xi < x[hi] (after clamping)
        if xi >= self.x[n - 1] {
            lo = n - 2;
        } else if xi > self.x[0] {
            while hi - lo > 1 {
                let mid = (lo + hi) / 2;
                if self.x[mid] <= xi {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
        }
        let dx = xi - self.x[lo];
        ((self.c3[lo] * dx + self.c2[lo]) * dx + self.d1[lo]) * dx + self.f1[lo]
    }
}

/// SLATEC `DPCHIM` slopes for `n ≥ 2` strictly increasing points.
fn slopes<T: Real>(x: &[T], f: &[T], d: &mut [T]) {
    let n = x.len();
    let three = T::from_f64(3.0);
    let mut h1 = x[1] - x[0];
    let mut del1 = (f[1] - f[0]) / h1;
    if n == 2 {
        // Linear interpolation.
        d[0] = del1;
        d[1] = del1;
        return;
    }
    let mut h2 = x[2] - x[1];
    let mut del2 = (f[2] - f[1]) / h2;
    // First point: non-centred three-point formula, adjusted to be shape-preserving.
    let mut hsum = h1 + h2;
    let w1 = (h1 + hsum) / hsum;
    let w2 = -h1 / hsum;
    d[0] = w1 * del1 + w2 * del2;
    if sign_product(d[0], del1) <= T::ZERO {
        d[0] = T::ZERO;
    } else if sign_product(del1, del2) < T::ZERO {
        let dmax = three * del1;
        if d[0].abs() > dmax.abs() {
            d[0] = dmax;
        }
    }
    // Interior points.
    for i in 1..n - 1 {
        if i > 1 {
            h1 = h2;
            h2 = x[i + 1] - x[i];
            hsum = h1 + h2;
            del1 = del2;
            del2 = (f[i + 1] - f[i]) / h2;
        }
        d[i] = T::ZERO;
        if sign_product(del1, del2) > T::ZERO {
            // Brodlie modification of the Butland formula.
            let hsumt3 = hsum + hsum + hsum;
            let w1 = (hsum + h1) / hsumt3;
            let w2 = (hsum + h2) / hsumt3;
            let dmax = del1.abs().max(del2.abs());
            let dmin = del1.abs().min(del2.abs());
            let drat1 = del1 / dmax;
            let drat2 = del2 / dmax;
            d[i] = dmin / (w1 * drat1 + w2 * drat2);
        }
    }
    // Last point: non-centred three-point formula, adjusted to be shape-preserving.
    let w1 = -h2 / hsum;
    let w2 = (h2 + hsum) / hsum;
    d[n - 1] = w1 * del1 + w2 * del2;
    if sign_product(d[n - 1], del2) <= T::ZERO {
        d[n - 1] = T::ZERO;
    } else if sign_product(del1, del2) < T::ZERO {
        let dmax = three * del2;
        if d[n - 1].abs() > dmax.abs() {
            d[n - 1] = dmax;
        }
    }
}
