//! The bytes of a simulator's memory whose type allows only some values — a `bool` (0 or
//! 1), an enum's tag (one per variant) — so that a shell holding the simulator in memory a
//! C program shares (the C ABI's storage) can check them before it reads that memory as
//! a simulator: a stray write of any other value there would make the read undefined, a
//! crash or a wrong branch. Every other byte belongs to a number (any bits are one) or a
//! count or index (checked by value: `Simulator::check_integrity`).
//!
//! Each enum in a simulator is `repr(u8)`, so its tag is its first byte, numbered from 0 in
//! declaration order, and an enum with fields is laid out as a `repr(C)` union of
//! `repr(C)` structs, each the tag followed by that variant's fields (the Rust Reference,
//! "Primitive representation of enums with fields"): where a variant's own fields hold a
//! `bool` or another enum, their place follows from a `repr(C)` struct of the same fields.

/// What a walk over a value's restricted bytes does with each one.
pub trait ByteVisitor {
    /// The byte at `offset` from the start of the value, valid below `values` (2 for a
    /// `bool`, the number of variants for an enum's tag), named `field`. Returns the byte
    /// as the memory holds it: where it is a tag, the variant's own bytes are visited next.
    fn restricted(&mut self, offset: usize, values: u8, field: &'static str) -> u8;
}

/// The visitor that checks: reads each byte with `read` and notes whether any is out of
/// range, without a branch or a compare per byte (the fast path of a check that passes on
/// every call): `b + 256 − values` has bit 8 set exactly when `b ≥ values` (it is below
/// 512), so the OR of these sums has it set when any byte is out of range; a `bool` (2
/// values, most of the bytes) is ORed in as it is, out of range exactly when a bit above
/// the lowest is set (one instruction a byte fewer: `values` is a constant where the visit
/// is inlined, so the choice costs nothing).
pub(crate) struct Check<R> {
    pub(crate) read: R,
    pub(crate) sums: u16,
    pub(crate) bools: u8,
}

impl<R: Fn(usize) -> u8> Check<R> {
    /// A check of the bytes `read` gives, none visited yet.
    pub(crate) fn new(read: R) -> Self {
        Check {
            read,
            sums: 0,
            bools: 0,
        }
    }

    /// Some byte visited was out of range.
    pub(crate) fn out_of_range(&self) -> bool {
        self.sums & 0x100 != 0 || self.bools & !1 != 0
    }
}

impl<R: Fn(usize) -> u8> ByteVisitor for Check<R> {
    #[inline(always)]
    fn restricted(&mut self, offset: usize, values: u8, _field: &'static str) -> u8 {
        let b = (self.read)(offset);
        if values == 2 {
            self.bools |= b;
        } else {
            self.sums |= u16::from(b) + (256 - u16::from(values));
        }
        b
    }
}

/// The visitor that names: the first byte out of range (the slow path, after a
/// [`Check`] found one).
pub(crate) struct FirstBad<R> {
    pub(crate) read: R,
    pub(crate) bad: Option<&'static str>,
}

impl<R: Fn(usize) -> u8> ByteVisitor for FirstBad<R> {
    fn restricted(&mut self, offset: usize, values: u8, field: &'static str) -> u8 {
        let b = (self.read)(offset);
        if b >= values && self.bad.is_none() {
            self.bad = Some(field);
        }
        b
    }
}

/// A visitor that adds `base` to every offset: the bytes of a value inside another one.
pub(crate) struct Within<'v, V> {
    pub(crate) visitor: &'v mut V,
    pub(crate) base: usize,
}

impl<V: ByteVisitor> ByteVisitor for Within<'_, V> {
    #[inline]
    fn restricted(&mut self, offset: usize, values: u8, field: &'static str) -> u8 {
        self.visitor.restricted(self.base + offset, values, field)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_check_finds_a_byte_out_of_range_and_the_slow_walk_names_the_first() {
        let memory = [1u8, 0, 2, 7];
        let mut check = Check::new(|i: usize| memory[i]);
        assert_eq!(check.restricted(0, 2, "a bool"), 1);
        assert_eq!(check.restricted(2, 3, "a tag of three"), 2);
        assert_eq!(check.restricted(3, 8, "a tag of eight"), 7);
        assert!(!check.out_of_range());
        assert_eq!(check.restricted(2, 2, "a bool at 2"), 2);
        assert!(check.out_of_range());
        assert_eq!(check.restricted(1, 2, "a bool at 1"), 0);
        assert!(check.out_of_range(), "stays found");
        // Every byte against every count of values: out of range exactly when b ≥ values.
        for values in 1..=255u8 {
            for b in 0..=255u8 {
                let mut one = Check::new(|_| b);
                one.restricted(0, values, "b");
                assert_eq!(one.out_of_range(), b >= values, "{b} of {values}");
            }
        }
        let mut first = FirstBad {
            read: |i: usize| memory[i],
            bad: None,
        };
        assert_eq!(first.restricted(0, 2, "a bool"), 1);
        assert_eq!(first.bad, None);
        assert_eq!(first.restricted(2, 2, "a bool at 2"), 2);
        assert_eq!(first.restricted(3, 4, "a tag of four"), 7);
        assert_eq!(first.bad, Some("a bool at 2"));
        let mut inner = Within {
            visitor: &mut first,
            base: 1,
        };
        assert_eq!(inner.restricted(0, 2, "at 1"), 0);
        assert_eq!(inner.restricted(2, 8, "at 3"), 7);
    }
}
