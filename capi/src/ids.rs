//! The model's ids (as its file writes them: `3`, `toe1`), kept with the simulator so a C
//! program can find an item by id and name an item by index. A built-in model's are static
//! data; a model file's are copied into the storage (hosted builds only), NUL-terminated
//! for C.

use tendon_builtin as builtin;
use tendon_core::layout::ValueVisitor;

/// Which list of the model an id is in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Item {
    Node,
    Element,
    Joint,
}

impl Item {
    /// The list's name, for messages.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Item::Node => "node",
            Item::Element => "element",
            Item::Joint => "joint",
        }
    }
}

/// Bytes a model file's ids may take together (each with its NUL).
#[cfg(feature = "std")]
pub(crate) const POOL: usize = 640;

/// Most ids of a model file: one per node, element and joint.
#[cfg(feature = "std")]
const MOST: usize = crate::TENDON_MAX_NODES + crate::TENDON_MAX_ELEMENTS + crate::TENDON_MAX_JOINTS;

/// A model's ids: a built-in model's by its number (looked up, bounds-checked, on each
/// use: no pointer in the storage that an overwrite could send astray), a model file's
/// copied into the storage.
pub(crate) struct Ids {
    /// The built-in model's number, or [`FROM_FILE`].
    builtin: u32,
    /// A model file's ids (empty for a built-in model).
    #[cfg(feature = "std")]
    pool: Pool,
}

/// [`Ids::builtin`] of a model file's ids.
#[cfg(feature = "std")]
const FROM_FILE: u32 = u32::MAX;

/// A model file's ids in one buffer: node ids, then element ids, then joint ids, each
/// NUL-terminated, `at[k]` the start of the `k`-th.
#[cfg(feature = "std")]
pub(crate) struct Pool {
    bytes: [u8; POOL],
    at: [u16; MOST],
    /// How many nodes, elements and joints.
    counts: [usize; 3],
}

impl Ids {
    /// The byte ranges of the ids at `at` in the storage that hold their value, in order
    /// ([`tendon_core::layout::ValueVisitor`]); the rest is padding.
    pub(crate) fn visit_value_bytes(v: &mut dyn ValueVisitor, at: usize) {
        use core::mem::{offset_of, size_of};
        #[cfg(feature = "std")]
        let pool = offset_of!(Ids, pool);
        let ranges = [
            (offset_of!(Ids, builtin), size_of::<u32>()),
            #[cfg(feature = "std")]
            (pool + offset_of!(Pool, bytes), POOL),
            #[cfg(feature = "std")]
            (pool + offset_of!(Pool, at), size_of::<[u16; MOST]>()),
            #[cfg(feature = "std")]
            (pool + offset_of!(Pool, counts), size_of::<[usize; 3]>()),
        ];
        tendon_core::layout::visit_ranges(v, at, ranges);
        // Every field is listed above.
        let _complete = |ids: &Ids| {
            #[cfg(feature = "std")]
            let Ids {
                builtin: _,
                pool: _,
            } = ids;
            #[cfg(not(feature = "std"))]
            let Ids { builtin: _ } = ids;
            #[cfg(feature = "std")]
            let Pool {
                bytes: _,
                at: _,
                counts: _,
            } = &ids.pool;
        };
    }

    /// Built-in model `model`'s ids.
    pub(crate) fn builtin(model: u32) -> Ids {
        Ids {
            builtin: model,
            #[cfg(feature = "std")]
            pool: Pool {
                bytes: [0; POOL],
                at: [0; MOST],
                counts: [0; 3],
            },
        }
    }

    /// FNV-1a (64-bit), continued from `h`, of the model number and, for a model file,
    /// every byte, offset and count of its pool: a pass over about 800 bytes, taken only by
    /// the calls that read ids and by the full check.
    pub(crate) fn checksum(&self, mut h: u64) -> u64 {
        let mut eat = |bytes: &[u8]| {
            for &b in bytes {
                h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
            }
        };
        eat(&self.builtin.to_le_bytes());
        #[cfg(feature = "std")]
        {
            eat(&self.pool.bytes);
            for a in self.pool.at {
                eat(&a.to_le_bytes());
            }
            for c in self.pool.counts {
                eat(&(c as u64).to_le_bytes());
            }
        }
        h
    }

    /// A model file's ids, or the bytes they need (each with its NUL) if that exceeds
    /// [`POOL`].
    #[cfg(feature = "std")]
    pub(crate) fn copied(ids: &::tendon_model::Ids) -> Result<Ids, usize> {
        let lists = [&ids.nodes, &ids.elements, &ids.joints];
        let mut pool = Pool {
            bytes: [0; POOL],
            at: [0; MOST],
            counts: lists.map(|l| l.len()),
        };
        let needed: usize = lists
            .iter()
            .flat_map(|l| l.iter())
            .map(|id| id.text().len() + 1)
            .sum();
        let count: usize = pool.counts.iter().sum();
        if needed > POOL || count > MOST {
            return Err(needed);
        }
        let mut end = 0;
        for (k, id) in lists.iter().flat_map(|l| l.iter()).enumerate() {
            let text = id.text();
            pool.at[k] = end as u16;
            pool.bytes[end..end + text.len()].copy_from_slice(text.as_bytes());
            end += text.len() + 1; // the NUL is already there
        }
        Ok(Ids {
            builtin: FROM_FILE,
            pool,
        })
    }

    /// Item `index`'s id with its NUL, or `None` beyond the list.
    pub(crate) fn id(&self, item: Item, index: usize) -> Option<&[u8]> {
        #[cfg(feature = "std")]
        if self.builtin == FROM_FILE {
            return self.pool.id(item, index);
        }
        let ids = builtin::ids(self.builtin).ok()?;
        let list = match item {
            Item::Node => ids.nodes,
            Item::Element => ids.elements,
            Item::Joint => ids.joints,
        };
        list.get(index).map(|s| s.as_bytes())
    }

    /// The index of the item of `item`'s list whose id is `text` (without a NUL).
    pub(crate) fn find(&self, item: Item, text: &[u8]) -> Option<usize> {
        (0..)
            .map_while(|i| self.id(item, i).map(|id| (i, id)))
            .find(|(_, id)| id.strip_suffix(&[0]) == Some(text))
            .map(|(i, _)| i)
    }
}

#[cfg(feature = "std")]
impl Pool {
    /// Item `index`'s id with its NUL, or `None` beyond the list (or wherever an
    /// overwritten offset or count points outside the pool).
    fn id(&self, item: Item, index: usize) -> Option<&[u8]> {
        let [nodes, elements, joints] = self.counts;
        let (before, count) = match item {
            Item::Node => (0, nodes),
            Item::Element => (nodes, elements),
            Item::Joint => (nodes.checked_add(elements)?, joints),
        };
        if index >= count {
            return None;
        }
        let start = usize::from(*self.at.get(before.checked_add(index)?)?);
        let rest = self.bytes.get(start..)?;
        let len = rest.iter().position(|&b| b == 0)?;
        rest.get(..=len)
    }
}
