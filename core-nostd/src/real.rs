//! The scalar type the core is generic over: `f32` (Cortex-M4F has a single-precision FPU)
//! or `f64` (hosts, reference runs).
//!
//! Transcendentals come from `libm` so the core stays `no_std`. With the `micromath`
//! feature, `f32` uses micromath's fast sin/cos/atan2 approximations instead (smaller, faster on an
//! M0/M4, less accurate: the measured error is stated in README.md and checked by the
//! `f32_vs_f64` tests). `f64` always uses `libm`.

use core::fmt::{Debug, Display};
use core::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// A real scalar usable by every solver in the core.
pub trait Real:
    Copy
    + Default
    + Debug
    + Display
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + crate::layout::Layout
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// Machine epsilon (distance from 1.0 to the next larger number).
    const EPSILON: Self;
    /// π.
    const PI: Self;

    /// Nearest representable value (rounding for `f32`).
    fn from_f64(x: f64) -> Self;
    /// The value as `f64` (exact).
    fn to_f64(self) -> f64;
    /// Exact for the small counts the core uses (indices, capacities).
    fn from_usize(n: usize) -> Self {
        Self::from_f64(n as f64)
    }

    /// Square root.
    fn sqrt(self) -> Self;
    /// Sine (radians).
    fn sin(self) -> Self;
    /// Cosine (radians).
    fn cos(self) -> Self;
    /// Four-quadrant arctangent of `self / x`.
    fn atan2(self, x: Self) -> Self;
    /// Largest integer not above.
    fn floor(self) -> Self;
    /// Nearest integer, halves away from zero.
    fn round(self) -> Self;
    /// e to the power.
    fn exp(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// Error function.
    fn erf(self) -> Self;
    /// Arcsine.
    fn asin(self) -> Self;
    /// Arccosine.
    fn acos(self) -> Self;

    /// Absolute value.
    fn abs(self) -> Self {
        if self < Self::ZERO {
            -self
        } else {
            self
        }
    }
    /// Neither NaN nor infinite.
    fn is_finite(self) -> bool {
        // NaN fails both comparisons; ±inf fails one.
        self.abs() <= Self::MAX_FINITE
    }
    /// Largest finite value.
    const MAX_FINITE: Self;
    /// Not a number: the start a solve is given to fail on (`continuation`).
    const NAN: Self;
    /// Bytes of one value (4 or 8).
    const BYTES: usize;
    /// Writes the value's little-endian bytes into the front of `out` (at least
    /// [`Real::BYTES`] long; shorter: nothing is written).
    fn write_le(self, out: &mut [u8]);
    /// The value of the little-endian bytes at the front of `bytes` (shorter than
    /// [`Real::BYTES`]: 0).
    fn read_le(bytes: &[u8]) -> Self;
    /// Largest of two values (NaN-naive: only called on finite values).
    fn max(self, other: Self) -> Self {
        if other > self {
            other
        } else {
            self
        }
    }
    /// Smallest of two values (NaN-naive: only called on finite values).
    fn min(self, other: Self) -> Self {
        if other < self {
            other
        } else {
            self
        }
    }
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const EPSILON: Self = f64::EPSILON;
    const PI: Self = core::f64::consts::PI;
    const MAX_FINITE: Self = f64::MAX;
    const NAN: Self = f64::NAN;
    const BYTES: usize = 8;
    fn write_le(self, out: &mut [u8]) {
        if let Some(b) = out.get_mut(..8) {
            b.copy_from_slice(&self.to_le_bytes());
        }
    }
    fn read_le(bytes: &[u8]) -> Self {
        bytes
            .get(..8)
            .and_then(|b| <[u8; 8]>::try_from(b).ok())
            .map_or(0.0, f64::from_le_bytes)
    }

    fn from_f64(x: f64) -> Self {
        x
    }
    fn to_f64(self) -> f64 {
        self
    }
    /// The sign bit cleared (one instruction, not a compare and branch).
    #[inline]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    fn sqrt(self) -> Self {
        libm::sqrt(self)
    }
    fn sin(self) -> Self {
        libm::sin(self)
    }
    fn cos(self) -> Self {
        libm::cos(self)
    }
    fn atan2(self, x: Self) -> Self {
        libm::atan2(self, x)
    }
    fn floor(self) -> Self {
        libm::floor(self)
    }
    fn round(self) -> Self {
        libm::round(self)
    }
    fn exp(self) -> Self {
        libm::exp(self)
    }
    fn ln(self) -> Self {
        libm::log(self)
    }
    fn erf(self) -> Self {
        libm::erf(self)
    }
    fn asin(self) -> Self {
        libm::asin(self)
    }
    fn acos(self) -> Self {
        libm::acos(self)
    }
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const EPSILON: Self = f32::EPSILON;
    const PI: Self = core::f32::consts::PI;
    const MAX_FINITE: Self = f32::MAX;
    const NAN: Self = f32::NAN;
    const BYTES: usize = 4;
    fn write_le(self, out: &mut [u8]) {
        if let Some(b) = out.get_mut(..4) {
            b.copy_from_slice(&self.to_le_bytes());
        }
    }
    fn read_le(bytes: &[u8]) -> Self {
        bytes
            .get(..4)
            .and_then(|b| <[u8; 4]>::try_from(b).ok())
            .map_or(0.0, f32::from_le_bytes)
    }

    fn from_f64(x: f64) -> Self {
        x as f32
    }
    fn to_f64(self) -> f64 {
        self as f64
    }
    /// Directly, not through `f64`: on an FPU without double precision (the Cortex-M4F)
    /// the detour is two software conversions. Equal for every count below 2²⁴.
    fn from_usize(n: usize) -> Self {
        n as f32
    }
    #[inline]
    fn abs(self) -> Self {
        f32::abs(self)
    }
    fn sqrt(self) -> Self {
        // Not micromath's: its sqrt is off by up to 6% (measured), and sqrt is exact and
        // a single instruction on FPUs anyway.
        libm::sqrtf(self)
    }
    fn sin(self) -> Self {
        #[cfg(feature = "micromath")]
        {
            micromath::F32Ext::sin(self)
        }
        #[cfg(not(feature = "micromath"))]
        {
            libm::sinf(self)
        }
    }
    fn cos(self) -> Self {
        #[cfg(feature = "micromath")]
        {
            micromath::F32Ext::cos(self)
        }
        #[cfg(not(feature = "micromath"))]
        {
            libm::cosf(self)
        }
    }
    fn atan2(self, x: Self) -> Self {
        #[cfg(feature = "micromath")]
        {
            micromath::F32Ext::atan2(self, x)
        }
        #[cfg(not(feature = "micromath"))]
        {
            libm::atan2f(self, x)
        }
    }
    fn floor(self) -> Self {
        libm::floorf(self)
    }
    fn round(self) -> Self {
        libm::roundf(self)
    }
    fn exp(self) -> Self {
        libm::expf(self)
    }
    fn ln(self) -> Self {
        libm::logf(self)
    }
    fn erf(self) -> Self {
        libm::erff(self)
    }
    fn asin(self) -> Self {
        libm::asinf(self)
    }
    fn acos(self) -> Self {
        libm::acosf(self)
    }
}
