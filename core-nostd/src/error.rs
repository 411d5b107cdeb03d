//! Typed errors. Every fallible entry point of the core returns `Result<_, Error>`; nothing
//! panics on bad input. Each variant names the field, the offending value and the limit.

use core::fmt;

/// Why the core refused an input or could not produce a result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Error {
    /// A value that must be finite was NaN or infinite.
    NotFinite {
        /// What the value is.
        field: &'static str,
        /// Which one (element, node, joint or table index; `None` for a scalar).
        index: Option<usize>,
        /// The value given.
        value: f64,
    },
    /// A table needs at least `min` points.
    TooFewPoints {
        /// The table.
        field: &'static str,
        /// How many points it has.
        count: usize,
        /// How many it needs.
        min: usize,
    },
    /// More items than the compile-time capacity.
    CapacityExceeded {
        /// What there are too many of.
        field: &'static str,
        /// How many were asked for.
        count: usize,
        /// How many fit.
        capacity: usize,
    },
    /// Sample abscissae must increase strictly.
    NotIncreasing {
        /// The table.
        field: &'static str,
        /// Where it stops increasing.
        index: usize,
        /// The value before.
        previous: f64,
        /// The value there.
        value: f64,
    },
    /// An index (node, sweep point, pose) beyond its range.
    IndexOutOfRange {
        /// What the index is of.
        field: &'static str,
        /// The index given.
        index: usize,
        /// One past the largest allowed.
        limit: usize,
    },
    /// An element whose two end nodes coincide (no direction, no stiffness matrix).
    ZeroLengthElement {
        /// The element.
        element: usize,
    },
    /// A value outside its allowed interval.
    OutOfRange {
        /// What the value is.
        field: &'static str,
        /// The value given.
        value: f64,
        /// Smallest allowed.
        min: f64,
        /// Largest allowed.
        max: f64,
    },
    /// A value outside an interval that [`Error::OutOfRange`]'s closed one does not state:
    /// an end that is open (the limit itself refused) or another setting's value — an FES
    /// threshold below the most charge, a saturation above its threshold.
    OutOfInterval {
        /// What the value is.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The lower end.
        low: End,
        /// The upper end.
        high: End,
    },
    /// The equilibrium solver stopped without an equilibrium (a muscle stretched or
    /// shortened beyond any balance, a snap-through); nothing was changed.
    NotConverged {
        /// Newton iterations used.
        iterations: usize,
        /// Largest out-of-balance force left.
        residual: f64,
        /// The largest element force at that state: the residual is judged against it
        /// (a residual tiny in itself can be large against forces that are tinier).
        largest_force: f64,
    },
    /// The call spent its work budget (`solver.max_work`, [`crate::equilibrium::Work`])
    /// before an equilibrium was found; nothing was changed.
    WorkSpent {
        /// The budget, in units of work.
        budget: u32,
    },
    /// The forces balance, but a muscle element has no state of its own at its length:
    /// its muscle–tendon unit is shorter than its tendon slack length, its fibers would
    /// pass the pennation limit, or (fibers alone) their length would not be positive;
    /// nothing was changed.
    MuscleWithoutEquilibrium {
        /// The muscle element.
        element: usize,
        /// Why, as the muscle's own refusal names it.
        why: &'static str,
        /// The element's length (model units): the unit's, or the fibers' along the line.
        length: f64,
        /// The least length with a state.
        min: f64,
    },
    /// A joint's flexion direction contradicts its stated action (see
    /// [`crate::posture`]): `along` is the cosine between the direction and the tendons
    /// that end at `node` (outwards), which must be > 0 for an extensor and < 0 for a
    /// flexor (0: no tendon ends there, or the direction is perpendicular to it).
    JointAgainstTendon {
        /// The joint's node.
        node: usize,
        /// `"extensor"` or `"flexor"`.
        action: &'static str,
        /// The cosine (see above).
        along: f64,
    },
    /// The only balance the solver found flips a strut through a node joined to both its
    /// ends (an implant through its tendons, see `network::Triangle`), which the model
    /// forbids: no equilibrium; nothing was changed.
    StrutInverted {
        /// Newton iterations used.
        iterations: usize,
    },
    /// A strut and two elements joining its ends to one node are collinear as drawn: the
    /// triangle has no orientation for the solver to keep (see `network::Triangle`).
    CollinearTriangle {
        /// The strut element.
        strut: usize,
        /// One element joining its ends to the node.
        first: usize,
        /// The other.
        second: usize,
    },
    /// A muscle input or output (activation, excitation, stimulation, fiber length) for an
    /// element that is not a muscle.
    NotAMuscle {
        /// The element.
        element: usize,
    },
    /// A buffer too small for what is to be written into it or read from it.
    BufferTooSmall {
        /// The buffer.
        field: &'static str,
        /// Bytes or values needed.
        needed: usize,
        /// Bytes or values given.
        given: usize,
    },
    /// A saved state that does not belong to this simulator: `field` says why (another
    /// format version, precision, capacity or model, or damaged bytes).
    StateMismatch {
        /// What differs.
        field: &'static str,
    },
    /// A muscle added as a linear element: a muscle's force comes from the Thelen 2003 law
    /// (`Network::add_muscle`), not a stiffness.
    LinearMuscle,
    /// A node that exists but is of the wrong kind for the call (a free node where a held
    /// one is needed, a node a joint places where one it does not is needed).
    WrongNode {
        /// The node.
        node: usize,
        /// What it is, and what to do instead.
        why: &'static str,
    },
    /// A count or index that no method produces ([`crate::simulator::Simulator::check_integrity`]):
    /// the memory was overwritten from outside.
    Damaged {
        /// What holds the impossible value.
        field: &'static str,
    },
}

/// An end of [`Error::OutOfInterval`]'s interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct End {
    /// Where it lies.
    pub at: f64,
    /// Whether `at` itself is refused.
    pub open: bool,
    /// The setting whose value `at` is, if it is one.
    pub of: Option<&'static str>,
}

impl End {
    /// A fixed limit, `open` or not.
    pub const fn limit(at: f64, open: bool) -> Self {
        End { at, open, of: None }
    }
}

impl Error {
    /// What the error is about, as static text (no number formatting): for firmware that
    /// reports errors without pulling in float formatting.
    pub fn field(&self) -> &'static str {
        match *self {
            Error::NotFinite { field, .. }
            | Error::TooFewPoints { field, .. }
            | Error::CapacityExceeded { field, .. }
            | Error::NotIncreasing { field, .. }
            | Error::IndexOutOfRange { field, .. }
            | Error::OutOfRange { field, .. }
            | Error::OutOfInterval { field, .. } => field,
            Error::ZeroLengthElement { .. } => "element (zero length)",
            Error::NotConverged { .. } => "equilibrium (not converged)",
            Error::WorkSpent { .. } => "solver.max_work (spent)",
            Error::MuscleWithoutEquilibrium { .. } => {
                "equilibrium (a muscle shorter than its tendon slack length)"
            }
            Error::JointAgainstTendon { .. } => "joint.direction (against its action)",
            Error::CollinearTriangle { .. } => "strut triangle (collinear as drawn)",
            Error::StrutInverted { .. } => "equilibrium (only with a strut inverted)",
            Error::NotAMuscle { .. } => "element (not a muscle)",
            Error::LinearMuscle => "element.kind (a muscle needs add_muscle)",
            Error::WrongNode { .. } => "node (of the wrong kind)",
            Error::BufferTooSmall { field, .. }
            | Error::StateMismatch { field }
            | Error::Damaged { field } => field,
        }
    }
}

impl core::error::Error for Error {}

/// `value` when it is finite, else [`Error::NotFinite`] naming the scalar `field`: the first
/// check of every validated setting, so a NaN or infinity is reported as such and not as a
/// value out of range.
pub(crate) fn finite<T: crate::Real>(field: &'static str, value: T) -> Result<T, Error> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::NotFinite {
            field,
            index: None,
            value: value.to_f64(),
        })
    }
}

/// `value` when it is finite and above zero: else [`Error::NotFinite`] (NaN, ∞) or
/// [`Error::OutOfRange`] (zero or below; the range shown is `[MIN_POSITIVE, MAX]`), naming
/// the scalar `field`. The check of every setting that must be positive.
pub(crate) fn positive<T: crate::Real>(field: &'static str, value: T) -> Result<T, Error> {
    if finite(field, value)? > T::ZERO {
        Ok(value)
    } else {
        Err(Error::OutOfRange {
            field,
            value: value.to_f64(),
            min: f64::MIN_POSITIVE,
            max: f64::MAX,
        })
    }
}

/// `value` when it is finite and within `[min, max]`: else [`Error::NotFinite`] or
/// [`Error::OutOfRange`] naming `field` and the range.
pub(crate) fn in_range<T: crate::Real>(
    field: &'static str,
    value: T,
    [min, max]: [f64; 2],
) -> Result<T, Error> {
    let v = finite(field, value)?;
    if v >= T::from_f64(min) && v <= T::from_f64(max) {
        Ok(v)
    } else {
        Err(Error::OutOfRange {
            field,
            value: v.to_f64(),
            min,
            max,
        })
    }
}

/// A number as a message shows it: plainly when that is short or a whole number below 10¹⁰
/// (a count), in exponent form when it is otherwise very large or small (never the 309 digits
/// of `f64::MAX`), `∞` for an infinity.
/// Other numbers are shown to 12 significant digits, so a limit computed in floating point
/// reads as the decimal it stands for, without its rounding noise.
/// Every message of the product shows its numbers this way.
///
/// ```
/// use tendon_core::error::Shown;
/// assert_eq!(Shown(2.5).to_string(), "2.5");
/// assert_eq!(Shown(1e308).to_string(), "1e308");
/// assert_eq!(Shown(4294967295.0).to_string(), "4294967295");
/// assert_eq!(Shown(f64::MAX).to_string(), "1.79769313486e308");
/// assert_eq!(Shown(-2.4480000000000004).to_string(), "-2.448");
/// assert_eq!(Shown(2.5000000000000004e-7).to_string(), "2.5e-7");
/// assert_eq!(Shown(0.123456789012345).to_string(), "0.123456789012");
/// ```
pub struct Shown(pub f64);

/// Whether `x` is a whole number a count or a 32-bit integer can hold (shown in full).
/// Whether a message shows `x` in exponent form: very large or small, and not a count.
fn in_exponent_form(x: f64) -> bool {
    x != 0.0 && !(1e-4..1e6).contains(&x.abs()) && !counts(x)
}

fn counts(x: f64) -> bool {
    x.abs() < 1e10 && x == (x as i64) as f64
}

/// A number's text in a fixed buffer (the core does not allocate).
struct Digits {
    buf: [u8; 40],
    len: usize,
}

impl Digits {
    /// `value` as `{value}` writes it, or `None` where it does not fit.
    fn of(value: impl fmt::Display) -> Option<Self> {
        let mut d = Digits {
            buf: [0; 40],
            len: 0,
        };
        fmt::write(&mut d, format_args!("{value}")).ok()?;
        Some(d)
    }

    fn text(&self) -> &[u8] {
        self.buf.get(..self.len).unwrap_or(&[])
    }
}

impl fmt::Write for Digits {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let end = self.len + s.len();
        self.buf
            .get_mut(self.len..end)
            .ok_or(fmt::Error)?
            .copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

/// `x` rounded to 12 significant digits (through its decimal form).
fn significant(x: f64) -> f64 {
    struct Exponent(f64);
    impl fmt::Display for Exponent {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            write!(f, "{:.11e}", self.0)
        }
    }
    Digits::of(Exponent(x))
        .and_then(|d| core::str::from_utf8(d.text()).ok()?.parse().ok())
        .unwrap_or(x)
}

/// Whether `a` and `b` differ but [`Shown`] shows them as the same number (π and
/// π + 1e-12 at 12 digits; f32's 1e-4, shown in its shortest f32 form "1e-4", and the
/// limit 1e-4, "0.0001"): a message then shows both in full.
fn shown_alike(a: f64, b: f64) -> bool {
    let read = |x: f64| {
        let d = Digits::of(Shown(x))?;
        core::str::from_utf8(d.text()).ok()?.parse::<f64>().ok()
    };
    a != b
        && match (read(a), read(b)) {
            (Some(x), Some(y)) => x == y,
            _ => false,
        }
}

/// A limit as a message shows it: `∞` for an unbounded one (infinite or `f64::MAX`), else
/// as [`Shown`], or in full (`full`: the shortest form that reads back as the same `f64`).
struct Bound(f64, bool);

impl fmt::Display for Bound {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let Bound(x, full) = *self;
        if x.is_infinite() || x.abs() == f64::MAX {
            write!(f, "{}∞", if x < 0.0 { "−" } else { "" })
        } else if full {
            write!(f, "{}", Full(x))
        } else {
            write!(f, "{}", Shown(x))
        }
    }
}

/// A number in full: the shortest form that reads back as the same `f64`, in exponent
/// form where [`Shown`] would use it (`1e-9`, not `0.000000001`).
///
/// ```
/// use tendon_core::error::Full;
/// assert_eq!(Full(1e-9).to_string(), "1e-9");
/// assert_eq!(Full(250.00000000000003).to_string(), "250.00000000000003");
/// ```
pub struct Full(pub f64);

impl fmt::Display for Full {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if in_exponent_form(x) {
            write!(f, "{x:e}")
        } else {
            write!(f, "{x}")
        }
    }
}

impl fmt::Display for Shown {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if x.is_infinite() {
            return write!(f, "{}∞", if x < 0.0 { "−" } else { "" });
        }
        let exponent = in_exponent_form;
        // A value an f32 holds exactly (every value of an f32 build) in its shortest f32
        // form: -0.001 as it was written, not -0.0010000000475 (its 12 digits in f64).
        let single = x as f32;
        if f64::from(single) == x && !counts(x) {
            return if exponent(x) {
                write!(f, "{single:e}")
            } else {
                write!(f, "{single}")
            };
        }
        // (A NaN goes through `significant` unchanged.)
        let x = if counts(x) { x } else { significant(x) };
        if exponent(x) {
            write!(f, "{x:e}")
        } else {
            write!(f, "{x}")
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::NotFinite { field, index: Some(i), value } => {
                write!(f, "{field}[{i}] = {value} is not a finite number")
            }
            Error::NotFinite { field, index: None, value } => {
                write!(f, "{field} = {value} is not a finite number")
            }
            Error::TooFewPoints { field, count, min } => {
                write!(f, "{field} has {count} points; at least {min} are needed")
            }
            Error::CapacityExceeded { field, count, capacity } => {
                write!(f, "{field} has {count} entries; the compiled capacity is {capacity}")
            }
            Error::NotIncreasing { field, index, previous, value } => write!(
                f,
                "{field}[{index}] = {value} does not increase strictly (previous value {previous})"
            ),
            Error::IndexOutOfRange { field, index, limit } => {
                write!(f, "{field} = {index} is out of range (must be < {limit})")
            }
            Error::ZeroLengthElement { element } => {
                write!(f, "element {element} has zero length (its two nodes coincide)")
            }
            Error::OutOfRange { field, value, min, max } => {
                // In full where 12 digits would show the value as its limit.
                let full = shown_alike(value, min) || shown_alike(value, max);
                let (lo, hi) = (Bound(min, full), Bound(max, full));
                let unbounded = max.is_infinite() || max == f64::MAX;
                if full {
                    write!(f, "{field} = {}", Full(value))?;
                } else {
                    write!(f, "{field} = {}", Shown(value))?;
                }
                if min == f64::MIN_POSITIVE && unbounded {
                    write!(f, " must be positive")
                } else if min == f64::MIN_POSITIVE {
                    write!(f, " must be positive and at most {hi}")
                } else {
                    // A value outside its range that equals a limit shows that the limit
                    // is not allowed: an open end, `(` or `)`; so is an unbounded one.
                    let open_low = if value == min { "(" } else { "[" };
                    let open_high = if unbounded || value == max { ")" } else { "]" };
                    write!(f, " is outside {open_low}{lo}, {hi}{open_high}")
                }
            }
            Error::OutOfInterval {
                field,
                value,
                low,
                high,
            } => {
                // In full where 12 digits would show the value as an end.
                let full = shown_alike(value, low.at) || shown_alike(value, high.at);
                let end = |f: &mut fmt::Formatter<'_>, e: End, words: [&str; 2]| {
                    write!(f, "{} ", words[usize::from(e.open)])?;
                    if let Some(of) = e.of {
                        write!(f, "{of} = ")?;
                    }
                    write!(f, "{}", Bound(e.at, full))
                };
                write!(f, "{field} = {} must be ", Bound(value, full))?;
                end(f, low, ["at least", "above"])?;
                write!(f, " and ")?;
                end(f, high, ["at most", "below"])
            }
            Error::NotConverged {
                iterations,
                residual,
                largest_force,
            } => write!(
                f,
                "no equilibrium found: the solver stopped after {iterations} iteration{} with an out-of-balance force of {} against element forces of at most {}",
                if iterations == 1 { "" } else { "s" },
                Shown(residual),
                Shown(largest_force)
            ),
            Error::WorkSpent { budget } => write!(
                f,
                "no equilibrium within the work budget: the call spent its max_work = {budget} units; nothing changed (a larger budget may find one)"
            ),
            Error::MuscleWithoutEquilibrium {
                element,
                why,
                length,
                min,
            } => write!(
                f,
                "no equilibrium: the forces balance, but muscle element {element} has no state of its own there ({why}: {}, at least {}); a smaller step or another posture may find one",
                Shown(length),
                Shown(min)
            ),
            Error::StrutInverted { iterations } => write!(
                f,
                "no equilibrium the model allows: after {iterations} iterations the only balance found flips a strut through a node joined to both its ends (an implant through its tendons)"
            ),
            Error::CollinearTriangle { strut, first, second } => write!(
                f,
                "strut element {strut} and elements {first} and {second} (which join its ends to one node) are collinear as drawn: an implant drawn through the node that pulls on it has no orientation to keep"
            ),
            Error::NotAMuscle { element } => {
                write!(f, "element {element} is not a muscle (only a muscle has an activation, excitation, stimulation or fiber length)")
            }
            Error::BufferTooSmall { field, needed, given } => {
                write!(f, "{field}: {given} given, {needed} needed")
            }
            Error::StateMismatch { field } => {
                write!(f, "the saved state does not belong to this simulator: {field}")
            }
            Error::WrongNode { node, why } => write!(f, "node {node} {why}"),
            Error::Damaged { field } => write!(
                f,
                "the simulator's memory was overwritten since it was initialised: {field} (initialise it again)"
            ),
            Error::LinearMuscle => write!(
                f,
                "a muscle element needs the Thelen 2003 law (add_muscle), not a stiffness"
            ),
            Error::JointAgainstTendon { node, action, along } => write!(
                f,
                "joint at node {node}: action = \"{action}\" but its direction makes cosine {along} with the tendon ending there (pointing from the tendon's far end to the node); an extensor's flexion moves the node away from the muscle (cosine > 0), a flexor's back along its tendon (cosine < 0), and a node needs a tendon ending there"
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Error, Shown};
    use core::fmt::{self, Write};

    /// A value's `Display` text in a fixed buffer: the crate has no allocator, in its tests
    /// too.
    struct Text {
        buf: [u8; 256],
        len: usize,
    }

    impl Write for Text {
        fn write_str(&mut self, s: &str) -> fmt::Result {
            let end = self.len + s.len();
            let room = self.buf.get_mut(self.len..end).ok_or(fmt::Error)?;
            room.copy_from_slice(s.as_bytes());
            self.len = end;
            Ok(())
        }
    }

    impl PartialEq<&str> for Text {
        fn eq(&self, other: &&str) -> bool {
            self.buf.get(..self.len) == Some(other.as_bytes())
        }
    }

    impl fmt::Debug for Text {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            let text = self.buf.get(..self.len).unwrap_or(&[]);
            write!(f, "{:?}", core::str::from_utf8(text))
        }
    }

    fn text(value: impl fmt::Display) -> Text {
        let mut t = Text {
            buf: [0; 256],
            len: 0,
        };
        // A text longer than the buffer fails the comparison, as it should.
        let _ = write!(t, "{value}");
        t
    }

    #[test]
    fn numbers_show_plainly_when_short_in_full_when_whole_and_in_exponent_form_otherwise() {
        for (x, shown) in [
            (2.5, "2.5"),
            (0.0, "0"),
            (-0.001, "-0.001"),
            (1e-4, "0.0001"),
            (9.9e-5, "9.9e-5"),
            (999_999.5, "999999.5"),
            (1_000_000.5, "1.0000005e6"),
            (4_294_967_295.0, "4294967295"),
            (-3e7, "-30000000"),
            (9_999_999_999.0, "9999999999"),
            (1e10, "1e10"),
            (1e300, "1e300"),
            (f64::MAX, "1.79769313486e308"),
            (-f64::MAX, "-1.79769313486e308"),
            (f64::INFINITY, "∞"),
            (f64::NEG_INFINITY, "−∞"),
            (f64::NAN, "NaN"),
            // Rounding noise of a computed value is gone at 12 significant digits.
            (-2.4480000000000004, "-2.448"),
            (2.5000000000000004e-7, "2.5e-7"),
            (0.30000000000000004, "0.3"),
            (0.123456789012345, "0.123456789012"),
            // A value an f32 holds exactly, as an f32 build has it: its shortest f32 form.
            (f64::from(-0.001f32), "-0.001"),
            (f64::from(0.3f32), "0.3"),
            (f64::from(1e-7f32), "1e-7"),
            (1_000_000.123456789, "1.00000012346e6"),
            (-1.3393537262133997e-12, "-1.33935372621e-12"),
        ] {
            assert_eq!(text(Shown(x)), shown, "{x:e}");
        }
    }

    #[test]
    fn an_out_of_range_value_shows_its_limits() {
        let e = |value, min, max| {
            text(Error::OutOfRange {
                field: "dt (s)",
                value,
                min,
                max,
            })
        };
        assert_eq!(
            e(1e300, 1e-9, 1e3),
            "dt (s) = 1e300 is outside [1e-9, 1000]"
        );
        // f32's 1e-4 reads "1e-4" in its shortest f32 form, the limit "0.0001": the same
        // number to the reader, so both are shown in full.
        assert_eq!(
            e(f64::from(1e-4f32), 1e-4, 10.0),
            "dt (s) = 9.999999747378752e-5 is outside [0.0001, 10]"
        );
        assert_eq!(
            e(-1.0, f64::MIN_POSITIVE, f64::MAX),
            "dt (s) = -1 must be positive"
        );
        assert_eq!(
            e(-1.0, f64::MIN_POSITIVE, 2.0),
            "dt (s) = -1 must be positive and at most 2"
        );
        // The largest finite value is a value, not an unbounded limit.
        assert_eq!(
            e(f64::MAX, 1e-9, 1e3),
            "dt (s) = 1.79769313486e308 is outside [1e-9, 1000]"
        );
        // A value equal to a limit yet outside: that end is open; so is an unbounded one.
        assert_eq!(
            e(3000.0, 3000.0, f64::MAX),
            "dt (s) = 3000 is outside (3000, ∞)"
        );
        assert_eq!(
            e(0.0, 250.0, f64::INFINITY),
            "dt (s) = 0 is outside [250, ∞)"
        );
        assert_eq!(e(2.0, -1.0, 2.0), "dt (s) = 2 is outside [-1, 2)");
        // Where 12 digits show the value as its limit, both in full.
        let pi = core::f64::consts::PI;
        assert_eq!(
            e(pi + 1e-12, -pi, pi),
            "dt (s) = 3.141592653590793 is outside [-3.141592653589793, 3.141592653589793]"
        );
    }

    #[test]
    fn each_error_names_its_field_as_static_text() {
        for (e, field) in [
            (
                Error::NotFinite {
                    field: "dt (s)",
                    index: None,
                    value: f64::NAN,
                },
                "dt (s)",
            ),
            (
                Error::ZeroLengthElement { element: 3 },
                "element (zero length)",
            ),
            (
                Error::NotConverged {
                    iterations: 5,
                    residual: 1.0,
                    largest_force: 2.0,
                },
                "equilibrium (not converged)",
            ),
            (Error::WorkSpent { budget: 8 }, "solver.max_work (spent)"),
            (Error::NotAMuscle { element: 1 }, "element (not a muscle)"),
            (Error::StateMismatch { field: "model" }, "model"),
            (
                Error::Damaged {
                    field: "joint nodes",
                },
                "joint nodes",
            ),
            (
                Error::LinearMuscle,
                "element.kind (a muscle needs add_muscle)",
            ),
            (
                Error::WrongNode {
                    node: 1,
                    why: "is free",
                },
                "node (of the wrong kind)",
            ),
        ] {
            assert_eq!(e.field(), field, "{e:?}");
        }
    }
}
