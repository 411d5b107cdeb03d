//! Where a simulator's value lies in its memory: the byte ranges its fields hold, in
//! increasing order. Every other byte is padding — between fields, at a struct's end, and
//! the bytes an enum's variant does not use — which holds no part of the value and which
//! the language leaves undefined (a copy may carry any bytes there).
//!
//! A shell that keeps the simulator in memory a C program reads (a CRC of the storage, a
//! `memcmp` of two, valgrind) zeroes the padding with this walk, so that every byte of that
//! memory is defined and follows from the calls made. The walk lists every field of every
//! type: each struct's field list is checked complete by the compiler (a destructuring
//! pattern without `..`), each enum's variants by a `match`, and each variant's field
//! offsets follow from the `repr(u8)` layout (as in [`crate::bytes`]).

use core::mem::size_of;

/// What a walk over a value's memory does with each part of it that holds the value.
pub trait ValueVisitor {
    /// `len` bytes at `offset` from the start of the walked value hold part of it (`len`
    /// is 0 for an empty array). Calls come in increasing `offset` order and never
    /// overlap; the bytes between them, and after the last, are padding.
    fn value(&mut self, offset: usize, len: usize);
    /// The byte at `offset`, an enum's tag, as the memory holds it: the walk goes on into
    /// the variant it names (the tag is also visited as a value of one byte). A tag no
    /// variant has (memory the caller did not check first) is walked as a variant without
    /// fields.
    fn tag(&mut self, offset: usize) -> u8;
}

/// A type whose memory the walk knows: every type a [`crate::Simulator`] holds (and the
/// numbers [`crate::Real`] is, so that generic code walks them).
pub trait Layout {
    /// Whether every byte of the type holds its value (a number, an array of them, a
    /// struct of numbers of one type): the walk then visits it as one range.
    const DENSE: bool = false;
    /// Visits the value at `at` (from the start of the walked value).
    fn walk(v: &mut dyn ValueVisitor, at: usize);
}

/// A type's walk ([`Layout::walk`]) as a function pointer.
pub(crate) type Walk = fn(&mut dyn ValueVisitor, usize);

/// A walk over one field: where it lies in its struct, and its type's walk.
pub(crate) type FieldWalk = (usize, Walk);

/// Walks `fields` of a struct at `at`, given in memory order ([`sorted`]).
pub(crate) fn walk_fields(v: &mut dyn ValueVisitor, at: usize, fields: &[FieldWalk]) {
    for (offset, walk) in fields.iter() {
        walk(v, at + offset);
    }
}

/// `items` (each at an offset) in memory order, stably (items at one offset, zero-sized
/// fields, keep their order). The compiler reorders a struct's fields, so declaration
/// order is not memory order; a struct's field list is sorted at compile time
/// (`const { sorted(..) }`), so a walk sorts nothing. An insertion sort, for a handful of
/// fields (the core's general sort would add 6 KB to a firmware's flash).
pub const fn sorted<X: Copy, const K: usize>(mut items: [(usize, X); K]) -> [(usize, X); K] {
    let mut i = 1;
    while i < K {
        let mut j = i;
        while j > 0 && items[j - 1].0 > items[j].0 {
            let t = items[j - 1];
            items[j - 1] = items[j];
            items[j] = t;
            j -= 1;
        }
        i += 1;
    }
    items
}

/// Visits `ranges` (offset from `at`, length) of a value in memory order, whatever order
/// they are listed in: for a shell's own structs beside the simulator.
pub fn visit_ranges<const K: usize>(
    v: &mut dyn ValueVisitor,
    at: usize,
    ranges: [(usize, usize); K],
) {
    for (offset, len) in sorted(ranges) {
        v.value(at + offset, len);
    }
}

/// `Layout` for a struct from its fields: `layout!(impl[generics] Type<..> { field: Ty, .. })`.
/// The destructuring pattern in the never-called closure makes the compiler refuse a list
/// that misses a field (a missed field's bytes would be taken for padding).
macro_rules! layout {
    (impl[$($g:tt)*] $ty:ty { $($field:ident: $fty:ty),* $(,)? }) => {
        impl<$($g)*> $crate::layout::Layout for $ty {
            fn walk(v: &mut dyn $crate::layout::ValueVisitor, at: usize) {
                let _complete = |s: &Self| {
                    let Self { $($field: _),* } = s;
                };
                let fields: [$crate::layout::FieldWalk; $crate::layout::layout!(@count $($field)*)] =
                    const {
                        $crate::layout::sorted([$(
                            (
                                core::mem::offset_of!(Self, $field),
                                <$fty as $crate::layout::Layout>::walk as $crate::layout::Walk,
                            )
                        ),*])
                    };
                $crate::layout::walk_fields(v, at, &fields);
            }
        }
    };
    (@count) => { 0 };
    (@count $head:ident $($tail:ident)*) => { 1 + $crate::layout::layout!(@count $($tail)*) };
}
pub(crate) use layout;

/// `Layout` for a struct whose fields are all `T`: one range, checked dense (its size is
/// exactly its fields', so no byte of it is padding).
macro_rules! dense_layout {
    (impl[$($g:tt)*] $ty:ty, $t:ty, $count:expr) => {
        impl<$($g)*> $crate::layout::Layout for $ty {
            const DENSE: bool = true;
            fn walk(v: &mut dyn $crate::layout::ValueVisitor, at: usize) {
                const { assert!(core::mem::size_of::<Self>() == $count * core::mem::size_of::<$t>()) };
                v.value(at, core::mem::size_of::<Self>());
            }
        }
    };
}
pub(crate) use dense_layout;

macro_rules! scalar_layout {
    ($($t:ty),*) => {$(
        impl Layout for $t {
            const DENSE: bool = true;
            fn walk(v: &mut dyn ValueVisitor, at: usize) {
                v.value(at, size_of::<Self>());
            }
        }
    )*};
}
scalar_layout!(f32, f64, usize, u64, u32, u16, u8, bool);

impl<X: Layout, const K: usize> Layout for [X; K] {
    const DENSE: bool = X::DENSE;
    fn walk(v: &mut dyn ValueVisitor, at: usize) {
        if X::DENSE {
            v.value(at, size_of::<Self>());
            return;
        }
        for i in 0..K {
            X::walk(v, at + i * size_of::<X>());
        }
    }
}

impl<A: Layout, B: Layout> Layout for (A, B) {
    fn walk(v: &mut dyn ValueVisitor, at: usize) {
        let fields: [FieldWalk; 2] = const {
            sorted([
                (core::mem::offset_of!(Self, 0), A::walk as Walk),
                (core::mem::offset_of!(Self, 1), B::walk as Walk),
            ])
        };
        walk_fields(v, at, &fields);
    }
}

/// A `repr(u8)` enum variant with one field (`repr(C)`: the tag, then the field).
#[repr(C)]
#[allow(dead_code)]
pub(crate) struct OneField<F> {
    tag: u8,
    field: F,
}

/// A `repr(u8)` enum variant with two fields of one type.
#[repr(C)]
#[allow(dead_code)]
pub(crate) struct TwoFields<F> {
    tag: u8,
    first: F,
    second: F,
}

impl<F: Layout> OneField<F> {
    /// Walks the variant at `at` (its tag visited already).
    pub(crate) fn walk_field(v: &mut dyn ValueVisitor, at: usize) {
        F::walk(v, at + core::mem::offset_of!(Self, field));
    }
}

impl<F: Layout> TwoFields<F> {
    /// Walks the variant at `at` (its tag visited already).
    pub(crate) fn walk_fields(v: &mut dyn ValueVisitor, at: usize) {
        F::walk(v, at + core::mem::offset_of!(Self, first));
        F::walk(v, at + core::mem::offset_of!(Self, second));
    }
}

/// Visits an enum's tag at `at` and returns it.
pub(crate) fn walk_tag(v: &mut dyn ValueVisitor, at: usize) -> u8 {
    let tag = v.tag(at);
    v.value(at, 1);
    tag
}

/// A visitor for the core's unit tests: records the ranges visited, in order, and answers
/// every tag with `tag` (the core has no `Vec`, and reads no memory).
#[cfg(test)]
#[derive(Default)]
pub(crate) struct Record {
    pub(crate) tag: u8,
    got: [(usize, usize); 8],
    count: usize,
}

#[cfg(test)]
impl Record {
    /// Walks a `X` at offset 0 whose tags read `tag`; returns the ranges visited.
    pub(crate) fn walk<X: Layout>(tag: u8) -> ([(usize, usize); 8], usize) {
        let mut r = Record {
            tag,
            ..Record::default()
        };
        X::walk(&mut r, 0);
        (r.got, r.count)
    }

    pub(crate) fn visited(&self) -> &[(usize, usize)] {
        &self.got[..self.count]
    }
}

#[cfg(test)]
impl ValueVisitor for Record {
    fn value(&mut self, offset: usize, len: usize) {
        self.got[self.count] = (offset, len);
        self.count += 1;
    }
    fn tag(&mut self, _offset: usize) -> u8 {
        self.tag
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_are_visited_in_memory_order_from_where_the_value_lies() {
        let mut r = Record::default();
        visit_ranges(&mut r, 100, [(16, 8), (0, 4), (8, 2)]);
        assert_eq!(r.visited(), [(100, 4), (108, 2), (116, 8)]);
    }

    #[test]
    fn the_sort_keeps_the_order_of_items_at_one_offset() {
        let items = [(8, 'a'), (0, 'b'), (8, 'c'), (0, 'd'), (4, 'e')];
        assert_eq!(
            sorted(items),
            [(0, 'b'), (0, 'd'), (4, 'e'), (8, 'a'), (8, 'c')]
        );
    }

    #[test]
    fn fields_are_sorted_by_offset_at_compile_time_keeping_the_order_at_one_offset() {
        fn one(v: &mut dyn ValueVisitor, at: usize) {
            v.value(at, 1);
        }
        fn two(v: &mut dyn ValueVisitor, at: usize) {
            v.value(at, 2);
        }
        fn three(v: &mut dyn ValueVisitor, at: usize) {
            v.value(at, 3);
        }
        let fields: [FieldWalk; 4] = const {
            sorted([
                (8, one as Walk),
                (0, two as Walk),
                (8, three as Walk),
                (4, one as Walk),
            ])
        };
        let mut r = Record::default();
        walk_fields(&mut r, 100, &fields);
        assert_eq!(r.visited(), [(100, 2), (104, 1), (108, 1), (108, 3)]);
    }

    #[test]
    fn an_empty_array_is_an_empty_range() {
        let mut r = Record::default();
        <[f64; 0]>::walk(&mut r, 24);
        assert_eq!(r.visited(), [(24, 0)]);
    }
}
