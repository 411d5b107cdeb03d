//! The model's ids (as its file writes them: `3`, `toe1`), kept with the simulator so a C
//! program can find an item by id and name an item by index. A built-in model's are static
//! data; a model file's are copied into the storage (hosted builds only), NUL-terminated
//! for C.

use tendon_builtin as builtin;
#[cfg(feature = "std")]
use tendon_core::Error;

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

/// A model's ids. The copy is large by design: the storage holds it in place of an
/// allocation (nothing in the C ABI allocates).
#[allow(clippy::large_enum_variant)]
pub(crate) enum Ids {
    /// A built-in model's.
    Builtin(&'static builtin::Ids),
    /// A model file's, copied.
    #[cfg(feature = "std")]
    File(Pool),
}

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
    /// A model file's ids, or [`Error::CapacityExceeded`] if their text exceeds [`POOL`].
    #[cfg(feature = "std")]
    pub(crate) fn copied(ids: &::tendon_model::Ids) -> Result<Ids, Error> {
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
            return Err(Error::CapacityExceeded {
                field: "ids (bytes of text, each with its NUL)",
                count: needed,
                capacity: POOL,
            });
        }
        let mut end = 0;
        for (k, id) in lists.iter().flat_map(|l| l.iter()).enumerate() {
            let text = id.text();
            pool.at[k] = end as u16;
            pool.bytes[end..end + text.len()].copy_from_slice(text.as_bytes());
            end += text.len() + 1; // the NUL is already there
        }
        Ok(Ids::File(pool))
    }

    /// Item `index`'s id with its NUL, or `None` beyond the list.
    pub(crate) fn id(&self, item: Item, index: usize) -> Option<&[u8]> {
        match self {
            Ids::Builtin(ids) => {
                let list = match item {
                    Item::Node => ids.nodes,
                    Item::Element => ids.elements,
                    Item::Joint => ids.joints,
                };
                list.get(index).map(|s| s.as_bytes())
            }
            #[cfg(feature = "std")]
            Ids::File(pool) => {
                let (before, count) = match item {
                    Item::Node => (0, pool.counts[0]),
                    Item::Element => (pool.counts[0], pool.counts[1]),
                    Item::Joint => (pool.counts[0] + pool.counts[1], pool.counts[2]),
                };
                if index >= count {
                    return None;
                }
                let start = usize::from(*pool.at.get(before + index)?);
                let rest = pool.bytes.get(start..)?;
                let len = rest.iter().position(|&b| b == 0)?;
                rest.get(..=len)
            }
        }
    }

    /// The index of the item of `item`'s list whose id is `text` (without a NUL).
    pub(crate) fn find(&self, item: Item, text: &[u8]) -> Option<usize> {
        (0..)
            .map_while(|i| self.id(item, i).map(|id| (i, id)))
            .find(|(_, id)| id.strip_suffix(&[0]) == Some(text))
            .map(|(i, _)| i)
    }
}
