//! `f32` with its square root supplied by the caller: [`Single<S>`], a [`Real`] that is
//! `f32` in everything but `sqrt`, which [`SquareRoot`] `S` computes.
//!
//! Why: the core has no `unsafe`, so its `f32` takes `libm::sqrtf`, a correctly rounded
//! integer algorithm of about 50 Cortex-M4F instructions, where the FPU's `vsqrt.f32` is
//! one (plus the moves into and out of its register). A nonlinear step takes a square root
//! per element and evaluation: 18 on the thesis PDM's two-iteration postures. A shell that
//! may hold `unsafe` (the C ABI, a firmware) gives the instruction as `S`; the core stays
//! free of it. (Rust's `asm!` has no float register class on the Cortex-M targets: the
//! firmware template's `Fpu` borrows `s0`, docs/firmware.md section 7.) Both are correctly rounded (IEEE 754 §5.4.1), so `Single<S>` computes what
//! `f32` does bit for bit, on every target: the firmware tests compare the Cortex-M4F's
//! results with the host's `f32` ones and with the Cortex-M0's (software floats, `libm`).
//!
//! ```
//! use tendon_core::single::{Libm, Single};
//! use tendon_core::Real;
//!
//! let x = Single::<Libm>::from_f64(2.0);
//! assert_eq!(x.sqrt().get(), 2.0f32.sqrt());
//! ```

use core::fmt::{self, Debug, Display};
use core::marker::PhantomData;
use core::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

use crate::layout::{Layout, ValueVisitor};
use crate::real::Real;

/// A correctly rounded square root of an `f32` (the IEEE 754 one: NaN below −0).
pub trait SquareRoot {
    /// `√x`, correctly rounded.
    fn sqrt(x: f32) -> f32;
}

/// `libm::sqrtf`, what the core's own `f32` uses: `Single<Libm>` is `f32`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Libm;

impl SquareRoot for Libm {
    #[inline]
    fn sqrt(x: f32) -> f32 {
        libm::sqrtf(x)
    }
}

/// An `f32` whose square root is `S`'s; the same bits in memory (`repr(transparent)`).
#[repr(transparent)]
pub struct Single<S> {
    value: f32,
    // `fn() -> S`: no `S` is held, so `Single` is `Copy`, `Send` and `Sync` whatever `S`.
    root: PhantomData<fn() -> S>,
}

impl<S> Single<S> {
    /// The number `x`.
    #[inline]
    pub const fn new(x: f32) -> Self {
        Single {
            value: x,
            root: PhantomData,
        }
    }
    /// The `f32` it is.
    #[inline]
    pub const fn get(self) -> f32 {
        self.value
    }
}

impl<S> Clone for Single<S> {
    #[inline]
    fn clone(&self) -> Self {
        *self
    }
}
impl<S> Copy for Single<S> {}
impl<S> Default for Single<S> {
    #[inline]
    fn default() -> Self {
        Self::new(0.0)
    }
}
impl<S> Debug for Single<S> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        Debug::fmt(&self.value, f)
    }
}
impl<S> Display for Single<S> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        Display::fmt(&self.value, f)
    }
}
impl<S> PartialEq for Single<S> {
    #[inline]
    fn eq(&self, other: &Self) -> bool {
        self.value == other.value
    }
}
impl<S> PartialOrd for Single<S> {
    #[inline]
    fn partial_cmp(&self, other: &Self) -> Option<core::cmp::Ordering> {
        self.value.partial_cmp(&other.value)
    }
    // The comparisons themselves, so that each is one `vcmp` (not an `Ordering` built and
    // matched).
    #[inline]
    fn lt(&self, other: &Self) -> bool {
        self.value < other.value
    }
    #[inline]
    fn le(&self, other: &Self) -> bool {
        self.value <= other.value
    }
    #[inline]
    fn gt(&self, other: &Self) -> bool {
        self.value > other.value
    }
    #[inline]
    fn ge(&self, other: &Self) -> bool {
        self.value >= other.value
    }
}

/// The arithmetic operators and their assigning forms, each `f32`'s own.
macro_rules! arithmetic {
    ($($op:ident $f:ident $assign:ident $fa:ident),*) => {$(
        impl<S> $op for Single<S> {
            type Output = Self;
            #[inline]
            fn $f(self, rhs: Self) -> Self {
                Self::new($op::$f(self.value, rhs.value))
            }
        }
        impl<S> $assign for Single<S> {
            #[inline]
            fn $fa(&mut self, rhs: Self) {
                $assign::$fa(&mut self.value, rhs.value);
            }
        }
    )*};
}
arithmetic!(
    Add add AddAssign add_assign,
    Sub sub SubAssign sub_assign,
    Mul mul MulAssign mul_assign,
    Div div DivAssign div_assign
);

impl<S> Neg for Single<S> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self::new(-self.value)
    }
}

impl<S> Layout for Single<S> {
    const DENSE: bool = true;
    fn walk(v: &mut dyn ValueVisitor, at: usize) {
        <f32 as Layout>::walk(v, at);
    }
}

/// `f32`'s own function, of one argument or two.
macro_rules! like_f32 {
    ($($f:ident),*) => {$(
        #[inline]
        fn $f(self) -> Self {
            Self::new(<f32 as Real>::$f(self.value))
        }
    )*};
}

impl<S: SquareRoot> Real for Single<S> {
    const ZERO: Self = Self::new(0.0);
    const ONE: Self = Self::new(1.0);
    const EPSILON: Self = Self::new(f32::EPSILON);
    const PI: Self = Self::new(core::f32::consts::PI);
    const MAX_FINITE: Self = Self::new(f32::MAX);
    const NAN: Self = Self::new(f32::NAN);
    const BYTES: usize = 4;
    fn write_le(self, out: &mut [u8]) {
        self.value.write_le(out);
    }
    fn read_le(bytes: &[u8]) -> Self {
        Self::new(f32::read_le(bytes))
    }
    #[inline]
    fn from_f64(x: f64) -> Self {
        Self::new(<f32 as Real>::from_f64(x))
    }
    #[inline]
    fn to_f64(self) -> f64 {
        <f32 as Real>::to_f64(self.value)
    }
    #[inline]
    fn from_usize(n: usize) -> Self {
        Self::new(<f32 as Real>::from_usize(n))
    }
    #[inline]
    fn sqrt(self) -> Self {
        Self::new(S::sqrt(self.value))
    }
    like_f32!(abs, sin, cos, floor, round, exp, ln, erf, asin, acos);
    #[inline]
    fn atan2(self, x: Self) -> Self {
        Self::new(<f32 as Real>::atan2(self.value, x.value))
    }
    #[inline]
    fn is_finite(self) -> bool {
        <f32 as Real>::is_finite(self.value)
    }
    #[inline]
    fn max(self, other: Self) -> Self {
        Self::new(<f32 as Real>::max(self.value, other.value))
    }
    #[inline]
    fn min(self, other: Self) -> Self {
        Self::new(<f32 as Real>::min(self.value, other.value))
    }
}

#[cfg(test)]
mod tests {
    //! `Single<Libm>` against `f32` itself, bit for bit, for every operation on values that
    //! take each path (signs, zero, the range's ends, NaN, infinities).
    use super::{Libm, Single, SquareRoot};
    use crate::real::Real;

    type X = Single<Libm>;

    const VALUES: [f32; 14] = [
        0.0,
        -0.0,
        1.0,
        -2.5,
        0.3,
        3.75e-3,
        -7.0e5,
        1.0e-40,
        f32::MAX,
        -f32::MIN_POSITIVE,
        f32::EPSILON,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NAN,
    ];

    /// The same bits (NaNs compared as NaNs: their payloads are the platform's).
    fn same(a: X, b: f32, what: &str) {
        let a = a.get();
        assert!(
            a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
            "{what}: {a:e} vs {b:e}"
        );
    }

    #[test]
    fn every_operation_is_f32s() {
        for a in VALUES {
            let x = X::new(a);
            same(x.sqrt(), libm::sqrtf(a), "sqrt");
            same(x.abs(), Real::abs(a), "abs");
            same(x.sin(), Real::sin(a), "sin");
            same(x.cos(), Real::cos(a), "cos");
            same(x.floor(), Real::floor(a), "floor");
            same(x.round(), Real::round(a), "round");
            same(x.exp(), Real::exp(a), "exp");
            same(x.ln(), Real::ln(a), "ln");
            same(x.erf(), Real::erf(a), "erf");
            same(x.asin(), Real::asin(a), "asin");
            same(x.acos(), Real::acos(a), "acos");
            same(-x, -a, "neg");
            assert_eq!(x.is_finite(), Real::is_finite(a), "is_finite {a}");
            same(
                X::from_f64(f64::from(a) * 3.0),
                (f64::from(a) * 3.0) as f32,
                "from_f64",
            );
            assert_eq!(x.to_f64().to_bits(), f64::from(a).to_bits(), "to_f64 {a}");
            let mut bytes = [0u8; 4];
            x.write_le(&mut bytes);
            assert_eq!(bytes, a.to_le_bytes(), "write_le {a}");
            same(X::read_le(&bytes), a, "read_le");
            for b in VALUES {
                let y = X::new(b);
                same(x + y, a + b, "add");
                same(x - y, a - b, "sub");
                same(x * y, a * b, "mul");
                same(x / y, a / b, "div");
                same(x.atan2(y), Real::atan2(a, b), "atan2");
                same(x.max(y), Real::max(a, b), "max");
                same(x.min(y), Real::min(a, b), "min");
                let (mut s, mut d, mut m, mut q) = (x, x, x, x);
                s += y;
                d -= y;
                m *= y;
                q /= y;
                same(s, a + b, "add_assign");
                same(d, a - b, "sub_assign");
                same(m, a * b, "mul_assign");
                same(q, a / b, "div_assign");
                assert_eq!(x == y, a == b, "eq {a} {b}");
                assert_eq!(x.partial_cmp(&y), a.partial_cmp(&b), "cmp {a} {b}");
                assert_eq!(
                    [x < y, x <= y, x > y, x >= y],
                    [a < b, a <= b, a > b, a >= b],
                    "comparisons {a} {b}"
                );
            }
        }
        for n in [0usize, 1, 7, 1 << 24] {
            same(X::from_usize(n), n as f32, "from_usize");
        }
    }

    #[test]
    fn its_constants_are_f32s() {
        for (c, f) in [
            (X::ZERO, 0.0),
            (X::ONE, 1.0),
            (X::EPSILON, f32::EPSILON),
            (X::PI, core::f32::consts::PI),
            (X::MAX_FINITE, f32::MAX),
        ] {
            same(c, f, "constant");
        }
        assert!(X::NAN.get().is_nan());
        assert_eq!(X::BYTES, 4);
        assert_eq!(X::default().get().to_bits(), 0);
        assert_eq!(
            (core::mem::size_of::<X>(), core::mem::align_of::<X>()),
            (4, 4)
        );
    }

    /// Text written into a fixed buffer (the crate has no allocator, its tests too).
    struct Text {
        bytes: [u8; 64],
        len: usize,
    }

    impl core::fmt::Write for Text {
        fn write_str(&mut self, s: &str) -> core::fmt::Result {
            let end = self.len + s.len();
            self.bytes
                .get_mut(self.len..end)
                .ok_or(core::fmt::Error)?
                .copy_from_slice(s.as_bytes());
            self.len = end;
            Ok(())
        }
    }

    fn text(args: core::fmt::Arguments<'_>) -> Text {
        let mut t = Text {
            bytes: [0; 64],
            len: 0,
        };
        core::fmt::write(&mut t, args).unwrap();
        t
    }

    /// Copies, text and memory are `f32`'s.
    #[test]
    fn it_copies_prints_and_lies_in_memory_as_f32() {
        use crate::layout::{Layout, ValueVisitor};
        let x = X::new(-2.5e-3);
        #[allow(clippy::clone_on_copy)]
        let copy = x.clone();
        assert_eq!(copy.get().to_bits(), (-2.5e-3f32).to_bits());
        let (single, float) = (
            text(format_args!("{x:?} {x}")),
            text(format_args!("{0:?} {0}", -2.5e-3f32)),
        );
        assert!(single.len > 0);
        assert_eq!(single.bytes[..single.len], float.bytes[..float.len]);
        /// Records the walk's calls (at most four).
        struct Record([(usize, usize); 4], usize);
        impl ValueVisitor for Record {
            fn value(&mut self, offset: usize, len: usize) {
                if let Some(slot) = self.0.get_mut(self.1) {
                    *slot = (offset, len);
                }
                self.1 += 1;
            }
            fn tag(&mut self, _: usize) -> u8 {
                0
            }
        }
        let (mut single, mut float) = (Record([(0, 0); 4], 0), Record([(0, 0); 4], 0));
        X::walk(&mut single, 8);
        <f32 as Layout>::walk(&mut float, 8);
        assert_eq!(single.0[..single.1], [(8, 4)]);
        assert_eq!((single.0, single.1), (float.0, float.1));
        const { assert!(X::DENSE) };
    }

    /// The square root is `S`'s, not `f32`'s: a root that answers 1 everywhere shows.
    #[test]
    fn the_square_root_is_the_callers() {
        struct One;
        impl SquareRoot for One {
            fn sqrt(_: f32) -> f32 {
                1.0
            }
        }
        assert_eq!(Single::<One>::new(9.0).sqrt().get(), 1.0);
        assert_eq!(Libm::sqrt(9.0), 3.0);
    }
}
