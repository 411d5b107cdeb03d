//! A fixed-capacity planar tendon network: nodes, two-node elements, nodal loads.
//!
//! Capacities are const generics (`N` nodes, `E` elements), so memory use is known at
//! compile time and nothing allocates. Every mutator validates its input and returns a
//! typed [`Error`] without changing the network on failure.

use crate::bytes::ByteVisitor;
use crate::error::Error;
use crate::muscle::thelen2003::{FiberMotion, Thelen2003};
use crate::real::Real;

/// The positions of a network's held nodes, by node (`None` for a free node).
pub type HeldPositions<T, const N: usize> = [Option<[T; 2]>; N];

/// A network node. Fixed nodes (toe tips, muscle origins) do not move; their reactions
/// are the forces the network exerts on the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Node<T> {
    /// Position, x.
    pub x: T,
    /// Position, y.
    pub y: T,
    /// Held in place: reports its reaction.
    pub fixed: bool,
}

/// What an element is made of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ElementKind {
    /// Biological tendon.
    Tendon,
    /// The PDM implant (seed §4.2.2: stiffness 5000, "a rigid, strut-shaped implant").
    Strut,
    /// A muscle (its fibers, or fibers and tendon), pulling between its two nodes.
    Muscle,
}

/// What an element is and how its force depends on its length: one enum, so no element
/// can be a strut with a tendon's curve or a muscle with a stiffness.
///
/// `repr(u8)`: the variant is an explicit tag byte (0 tendon, 1 strut, 2 Thelen tendon,
/// 3 muscle), never a niche in the payload (Rust would otherwise keep it in the muscle's
/// `with_tendon` byte). A C program's stray write of the bytes 0 or 1 into a simulator's
/// storage then leaves a valid law (a linear one, whose payload any bytes are), where a
/// niche would have made a muscle of a tendon's payload.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(u8)]
pub enum Law<T> {
    /// Linear tendon, tension only: `T = stiffness·(l − slack_length)` when taut, 0 when
    /// slack (seed §3.2.1).
    Tendon {
        /// Force per unit extension.
        stiffness: T,
    },
    /// The PDM implant, tension and compression: `T = stiffness·(l − slack_length)`.
    Strut {
        /// Force per unit extension or compression.
        stiffness: T,
    },
    /// Thelen 2003 tendon force–strain curve (toe region + linear), scaled by
    /// `max_isometric_force`, strain `l/slack_length − 1`.
    Thelen2003Tendon {
        /// Force at the curve's 4 % strain, N.
        max_isometric_force: T,
    },
    /// Thelen 2003 muscle fibers at `activation`; the element's length is the fiber
    /// length along the line of action `l_m cos φ`. With `with_tendon`, the element is
    /// the whole muscle–tendon unit (its tendon's slack length in `muscle`). `motion`:
    /// isometric (statics) or one implicit time step of the fiber (force–velocity).
    Thelen2003Muscle {
        /// The muscle's parameters.
        muscle: Thelen2003<T>,
        /// Its activation (0…1).
        activation: T,
        /// The element includes the muscle's own tendon.
        with_tendon: bool,
        /// How the fiber moves during the next solve.
        motion: FiberMotion<T>,
    },
}

impl<T: Real> Element<T> {
    /// The element's material (its law's).
    pub fn kind(&self) -> ElementKind {
        self.law.kind()
    }

    /// A linear element's stiffness, force per unit extension (0 for the Thelen laws,
    /// which have no constant stiffness: the thesis replica's small-displacement matrices
    /// take it).
    pub fn stiffness(&self) -> T {
        match self.law {
            Law::Tendon { stiffness } | Law::Strut { stiffness } => stiffness,
            Law::Thelen2003Tendon { .. } | Law::Thelen2003Muscle { .. } => T::ZERO,
        }
    }
}

impl<T> Law<T> {
    /// The element's material.
    pub fn kind(&self) -> ElementKind {
        match self {
            Law::Tendon { .. } | Law::Thelen2003Tendon { .. } => ElementKind::Tendon,
            Law::Strut { .. } => ElementKind::Strut,
            Law::Thelen2003Muscle { .. } => ElementKind::Muscle,
        }
    }
}

/// A two-node axial element.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Element<T> {
    /// First node (a muscle's origin).
    pub from: usize,
    /// Second node.
    pub to: usize,
    /// Length at which the element carries no force: a tendon's slack length (it is
    /// slack, force 0, when shorter), a strut's natural length; for a muscle, its
    /// optimal fiber length (plus its tendon slack length), a length scale only.
    pub slack_length: T,
    /// How its force depends on its length.
    pub law: Law<T>,
}

/// A network of at most `N` nodes and `E` elements.
#[derive(Clone, Copy, Debug)]
pub struct Network<T, const N: usize, const E: usize> {
    nodes: [Node<T>; N],
    node_count: usize,
    elements: [Element<T>; E],
    element_count: usize,
    loads: [[T; 2]; N],
    /// What the solver asks of the network at every solve, kept as the network is built
    /// (nodes and elements are only ever added): the free nodes, whether any element's
    /// law is not linear, whether any element is a strut.
    free_count: usize,
    nonlinear_law: bool,
    strut: bool,
    /// Every triangle a strut forms with two elements that join its ends to a common node
    /// (the PDM's implant with its two proximal tendons), with its drawn orientation: the
    /// solver keeps each one's orientation (see [`Triangle`]).
    triangles: [Triangle; E],
    triangle_count: usize,
}

/// A triangle a strut `p`–`q` forms with a node `r` joined to both its ends, and the sign of
/// `(q − p) × (r − p)` as drawn.
///
/// No real implant passes through its tendons: the strut cannot rotate through the node
/// that pulls on both its ends. The planar energy does not know that (the mirrored
/// configuration, implant flipped and its distal tendons crossed, is a local minimum too),
/// so the solver guarantees it: every state it accepts keeps every triangle's drawn
/// orientation, as finite-element codes refuse inverted elements.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Triangle {
    /// The strut's ends and the node joined to both (node indices; 16 bits keep the list
    /// small in the C ABI's storage).
    pub p: u16,
    /// The strut's other end.
    pub q: u16,
    /// The node joined to both its ends.
    pub r: u16,
    /// `(q − p) × (r − p) > 0` as drawn (counter-clockwise).
    pub counter_clockwise: bool,
}

impl Triangle {
    /// The three nodes `(p, q, r)` as indices.
    #[inline]
    pub fn nodes(&self) -> (usize, usize, usize) {
        (
            usize::from(self.p),
            usize::from(self.q),
            usize::from(self.r),
        )
    }

    /// Whether the positions `p`, `q`, `r` keep the drawn orientation (strictly: a
    /// degenerate, collinear triangle keeps none).
    #[inline]
    pub fn kept<T: Real>(&self, p: [T; 2], q: [T; 2], r: [T; 2]) -> bool {
        let c = (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]);
        if self.counter_clockwise {
            c > T::ZERO
        } else {
            c < T::ZERO
        }
    }
}

/// A fiber motion's step and anchor length are positive and finite.
fn check_fiber_motion<T: Real>(m: &FiberMotion<T>) -> Result<(), Error> {
    if let FiberMotion::Implicit {
        anchor_length,
        step,
    } = *m
    {
        crate::error::positive("fiber step (s)", step)?;
        crate::error::positive("fiber anchor length", anchor_length)?;
    }
    Ok(())
}

fn check_activation<T: Real>(a: T) -> Result<(), Error> {
    if !a.is_finite() || a < T::ZERO || a > T::ONE {
        return Err(Error::OutOfRange {
            field: "activation",
            value: a.to_f64(),
            min: 0.0,
            max: 1.0,
        });
    }
    Ok(())
}

/// Finds every triangle a strut `p`–`q` forms with a node `r` that two other elements join to
/// both its ends, with its drawn orientation, and hands each to `found` once. `ends(k)`:
/// element `k`'s `(from, to, is_strut)`; `position(i)`: node `i` as drawn. A collinear
/// triangle is refused ([`Error::CollinearTriangle`], naming the three elements): it has
/// no orientation to keep. Shared by [`Network`] and the model-file parser (which names
/// the elements by their ids).
pub fn strut_triangles<T: Real>(
    count: usize,
    ends: impl Fn(usize) -> Option<(usize, usize, bool)>,
    position: impl Fn(usize) -> [T; 2],
    mut found: impl FnMut(Triangle) -> Result<(), Error>,
) -> Result<(), Error> {
    for s in 0..count {
        let Some((p, q, true)) = ends(s) else {
            continue;
        };
        let mut last_r = usize::MAX;
        for first in 0..count {
            let Some((a, b, _)) = ends(first) else {
                continue;
            };
            let r = match (a, b) {
                (a, b) if a == p && b != q => b,
                (a, b) if b == p && a != q => a,
                _ => continue,
            };
            if first == s || r == last_r {
                continue;
            }
            let joins = |k: usize| {
                k != s
                    && k != first
                    && matches!(ends(k), Some((x, y, _)) if (x == r && y == q) || (y == r && x == q))
            };
            let Some(second) = (0..count).find(|&k| joins(k)) else {
                continue;
            };
            // A second element p–r (parallel to `first`) would close the same triangle.
            let earlier = (0..first).any(|k| k != s && matches!(ends(k), Some((x, y, _)) if (x == p && y == r) || (y == p && x == r)));
            if earlier {
                continue;
            }
            last_r = r;
            let (pa, pb, pc) = (position(p), position(q), position(r));
            let cross = (pb[0] - pa[0]) * (pc[1] - pa[1]) - (pb[1] - pa[1]) * (pc[0] - pa[0]);
            if cross == T::ZERO || !cross.is_finite() {
                return Err(Error::CollinearTriangle {
                    strut: s,
                    first,
                    second,
                });
            }
            let index = |i: usize| {
                u16::try_from(i).map_err(|_| Error::CapacityExceeded {
                    field: "nodes (strut triangles)",
                    count: i + 1,
                    capacity: usize::from(u16::MAX),
                })
            };
            found(Triangle {
                p: index(p)?,
                q: index(q)?,
                r: index(r)?,
                counter_clockwise: cross > T::ZERO,
            })?;
        }
    }
    Ok(())
}

/// The place of `Law::Thelen2003Muscle`'s fields: `Law` is `repr(u8)`, so each variant is
/// laid out as this `repr(C)` struct of its tag and fields in their order
/// ([`crate::bytes`]). Never built; its offsets locate the variant's `bool` and enum.
#[repr(C)]
#[allow(dead_code)]
struct MuscleLawLayout<T> {
    tag: u8,
    muscle: Thelen2003<T>,
    activation: T,
    with_tendon: bool,
    motion: FiberMotion<T>,
}

impl<T: Real, const N: usize, const E: usize> Network<T, N, E> {
    /// Where element `e`'s fiber motion lies from the network's start, when its law is
    /// `Thelen2003Muscle` (elsewhere the bytes there are another law's).
    pub(crate) fn fiber_motion_offset(e: usize) -> usize {
        use core::mem::{offset_of, size_of};
        offset_of!(Self, elements)
            + e * size_of::<Element<T>>()
            + offset_of!(Element<T>, law)
            + offset_of!(MuscleLawLayout<T>, motion)
    }
}

/// `Law`'s variants (its tag values are 0 to 3 in this order) and `Thelen2003Muscle`'s tag.
const LAW_VARIANTS: u8 = 4;
const MUSCLE_LAW_TAG: u8 = 3;
/// `FiberMotion`'s variants: `Isometric`, `Implicit`, `Steady`.
const FIBER_MOTION_VARIANTS: u8 = 3;

impl<T: Real, const N: usize, const E: usize> Network<T, N, E> {
    /// Visits every byte of a network's memory whose type allows only some values
    /// ([`crate::bytes`]), at its offset from the network's start: each node's `fixed`,
    /// each element's law tag (and a muscle's `with_tendon` and fiber-motion tag), each
    /// triangle's orientation and the two flags — all `N` and `E` slots, not only those
    /// in use, since the whole value is read.
    pub fn visit_restricted_bytes(v: &mut impl ByteVisitor) {
        use core::mem::{offset_of, size_of};
        let nodes = offset_of!(Self, nodes) + offset_of!(Node<T>, fixed);
        for i in 0..N {
            v.restricted(nodes + i * size_of::<Node<T>>(), 2, "node held flag");
        }
        let laws = offset_of!(Self, elements) + offset_of!(Element<T>, law);
        for e in 0..E {
            let law = laws + e * size_of::<Element<T>>();
            if v.restricted(law, LAW_VARIANTS, "element law") == MUSCLE_LAW_TAG {
                let with_tendon = law + offset_of!(MuscleLawLayout<T>, with_tendon);
                v.restricted(with_tendon, 2, "muscle tendon flag");
                let motion = law + offset_of!(MuscleLawLayout<T>, motion);
                v.restricted(motion, FIBER_MOTION_VARIANTS, "muscle fiber motion");
            }
        }
        let turns = offset_of!(Self, triangles) + offset_of!(Triangle, counter_clockwise);
        for t in 0..E {
            v.restricted(
                turns + t * size_of::<Triangle>(),
                2,
                "strut triangle orientation",
            );
        }
        v.restricted(
            offset_of!(Self, nonlinear_law),
            2,
            "network nonlinear-law flag",
        );
        v.restricted(offset_of!(Self, strut), 2, "network strut flag");
    }
}

impl<T: Real, const N: usize, const E: usize> Default for Network<T, N, E> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Real, const N: usize, const E: usize> Network<T, N, E> {
    /// An empty network.
    pub fn new() -> Self {
        Network {
            nodes: [Node {
                x: T::ZERO,
                y: T::ZERO,
                fixed: false,
            }; N],
            node_count: 0,
            elements: [Element {
                from: 0,
                to: 0,
                slack_length: T::ZERO,
                law: Law::Tendon { stiffness: T::ZERO },
            }; E],
            element_count: 0,
            loads: [[T::ZERO; 2]; N],
            free_count: 0,
            nonlinear_law: false,
            strut: false,
            triangles: [Triangle {
                p: 0,
                q: 0,
                r: 0,
                counter_clockwise: false,
            }; E],
            triangle_count: 0,
        }
    }

    /// Adds a node at `(x, y)` and returns its index.
    pub fn add_node(&mut self, x: T, y: T, fixed: bool) -> Result<usize, Error> {
        if self.node_count >= N {
            return Err(Error::CapacityExceeded {
                field: "nodes",
                count: self.node_count + 1,
                capacity: N,
            });
        }
        let i = self.node_count;
        if !x.is_finite() {
            return Err(Error::NotFinite {
                field: "node.x",
                index: Some(i),
                value: x.to_f64(),
            });
        }
        if !y.is_finite() {
            return Err(Error::NotFinite {
                field: "node.y",
                index: Some(i),
                value: y.to_f64(),
            });
        }
        *self.nodes.get_mut(i).ok_or(Error::CapacityExceeded {
            field: "nodes",
            count: i + 1,
            capacity: N,
        })? = Node { x, y, fixed };
        self.node_count += 1;
        self.free_count += usize::from(!fixed);
        Ok(i)
    }

    /// Adds an element between existing nodes, stress-free in the current geometry
    /// (slack length = the current distance), and returns its index.
    pub fn add_element(
        &mut self,
        from: usize,
        to: usize,
        stiffness: T,
        kind: ElementKind,
    ) -> Result<usize, Error> {
        self.add_element_with_slack_length(from, to, stiffness, kind, None)
    }

    /// Adds an element with an explicit slack length (`None`: the current distance).
    pub fn add_element_with_slack_length(
        &mut self,
        from: usize,
        to: usize,
        stiffness: T,
        kind: ElementKind,
        slack_length: Option<T>,
    ) -> Result<usize, Error> {
        if kind == ElementKind::Muscle {
            return Err(Error::LinearMuscle);
        }
        let (i, distance) = self.check_new_element(from, to)?;
        if !stiffness.is_finite() {
            return Err(Error::NotFinite {
                field: "element.stiffness",
                index: Some(i),
                value: stiffness.to_f64(),
            });
        }
        if !(stiffness > T::ZERO) {
            return Err(Error::OutOfRange {
                field: "element.stiffness",
                value: stiffness.to_f64(),
                min: f64::MIN_POSITIVE,
                max: f64::INFINITY,
            });
        }
        let slack_length = slack_length.unwrap_or(distance);
        if !slack_length.is_finite() {
            return Err(Error::NotFinite {
                field: "element.slack_length",
                index: Some(i),
                value: slack_length.to_f64(),
            });
        }
        if !(slack_length > T::ZERO) {
            return Err(Error::OutOfRange {
                field: "element.slack_length",
                value: slack_length.to_f64(),
                min: f64::MIN_POSITIVE,
                max: f64::INFINITY,
            });
        }
        *self.element_slot(i)? = Element {
            from,
            to,
            slack_length,
            law: if kind == ElementKind::Strut {
                Law::Strut { stiffness }
            } else {
                Law::Tendon { stiffness }
            },
        };
        self.commit_element()?;
        self.strut |= kind == ElementKind::Strut;
        Ok(i)
    }

    /// Counts the element just written past the end, and finds the triangles it closes;
    /// on an error (a collinear triangle as drawn) the element is not added. Out of line:
    /// a built-in model's builder calls it once per element.
    #[inline(never)]
    fn commit_element(&mut self) -> Result<(), Error> {
        self.element_count += 1;
        if let Err(e) = self.find_triangles() {
            self.element_count -= 1;
            let _ = self.find_triangles();
            return Err(e);
        }
        Ok(())
    }

    /// Every triangle of the network ([`strut_triangles`]), kept for the solver.
    fn find_triangles(&mut self) -> Result<(), Error> {
        let mut found = [Triangle {
            p: 0,
            q: 0,
            r: 0,
            counter_clockwise: false,
        }; E];
        let mut count = 0;
        let ends = |k: usize| {
            self.elements()
                .get(k)
                .map(|e| (e.from, e.to, e.kind() == ElementKind::Strut))
        };
        strut_triangles(
            self.element_count,
            ends,
            |i| self.position(i),
            |t| {
                let slot = found.get_mut(count).ok_or(Error::CapacityExceeded {
                    field: "strut triangles",
                    count: count + 1,
                    capacity: E,
                })?;
                *slot = t;
                count += 1;
                Ok(())
            },
        )?;
        self.triangles = found;
        self.triangle_count = count;
        Ok(())
    }

    /// The triangles the solver keeps oriented as drawn ([`Triangle`]).
    pub fn triangles(&self) -> &[Triangle] {
        self.triangles.get(..self.triangle_count).unwrap_or(&[])
    }

    /// The node and element counts, for tests that overwrite them as a stray write would.
    #[cfg(test)]
    pub(crate) fn counts_mut(&mut self) -> (&mut usize, &mut usize) {
        (&mut self.node_count, &mut self.element_count)
    }

    /// The nodes and triangles, for tests that overwrite them as a stray write would.
    #[cfg(test)]
    pub(crate) fn nodes_and_triangles_mut(&mut self) -> (&mut [Node<T>], &mut [Triangle]) {
        (&mut self.nodes[..], &mut self.triangles[..])
    }

    /// The field of the first of the network's changing numbers (node positions, muscle
    /// activations and fiber motions) that no valid use leaves as it is — a position not
    /// finite, an activation outside 0…1 — or `None`. Its constants are `Simulator::check_constants`'
    /// business, its counts [`Network::damage`]'s (which this relies on).
    pub fn number_damage(&self) -> Option<&'static str> {
        if self
            .nodes()
            .iter()
            .any(|n| !n.x.is_finite() || !n.y.is_finite())
        {
            return Some("network node positions");
        }
        self.muscle_number_damage()
    }

    /// The muscles' part of [`Network::number_damage`]: each activation within 0…1, each
    /// fiber motion's step and anchor positive and finite. What a step reads first (the
    /// sub-step count from the motion) and a simulator with muscles checks every call.
    pub fn muscle_number_damage(&self) -> Option<&'static str> {
        for e in self.elements() {
            if let Law::Thelen2003Muscle {
                activation, motion, ..
            } = e.law
            {
                if check_activation(activation).is_err() {
                    return Some("network muscle activation");
                }
                if check_fiber_motion(&motion).is_err() {
                    return Some("network muscle fiber motion");
                }
            }
        }
        None
    }

    /// The first of the network's counts and indices that is impossible — a count beyond
    /// the capacity, an element end, triangle corner or free-node count beyond the nodes —
    /// or `None`: what the network's own methods never produce, so `Some` means its memory
    /// was overwritten. (Numbers: [`Network::number_damage`].)
    pub fn damage(&self) -> Option<&'static str> {
        let nodes = self.node_count;
        if nodes > N {
            return Some("network node count");
        }
        if self.element_count > E {
            return Some("network element count");
        }
        if self.free_count > nodes {
            return Some("network free-node count");
        }
        if self.triangle_count > E {
            return Some("network triangle count");
        }
        if self
            .elements()
            .iter()
            .any(|e| e.from >= nodes || e.to >= nodes)
        {
            return Some("network element ends");
        }
        let corner = |i: u16| usize::from(i) >= nodes;
        if self
            .triangles()
            .iter()
            .any(|t| corner(t.p) || corner(t.q) || corner(t.r))
        {
            return Some("network triangle corners");
        }
        None
    }

    fn element_slot(&mut self, i: usize) -> Result<&mut Element<T>, Error> {
        self.elements.get_mut(i).ok_or(Error::CapacityExceeded {
            field: "elements",
            count: i + 1,
            capacity: E,
        })
    }

    fn check_new_element(&self, from: usize, to: usize) -> Result<(usize, T), Error> {
        let i = self.element_count;
        if i >= E {
            return Err(Error::CapacityExceeded {
                field: "elements",
                count: i + 1,
                capacity: E,
            });
        }
        for node in [from, to] {
            if node >= self.node_count {
                return Err(Error::IndexOutOfRange {
                    field: "element node",
                    index: node,
                    limit: self.node_count,
                });
            }
        }
        let (a, b) = (self.position(from), self.position(to));
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let distance = (dx * dx + dy * dy).sqrt();
        if from == to || !(distance > T::ZERO) {
            return Err(Error::ZeroLengthElement { element: i });
        }
        Ok((i, distance))
    }

    /// Adds a tendon with the Thelen 2003 force–strain curve.
    pub fn add_thelen_tendon(
        &mut self,
        from: usize,
        to: usize,
        max_isometric_force: T,
        slack_length: T,
    ) -> Result<usize, Error> {
        let (i, _) = self.check_new_element(from, to)?;
        for (field, v) in [
            ("element.max_isometric_force", max_isometric_force),
            ("element.slack_length", slack_length),
        ] {
            if !v.is_finite() || !(v > T::ZERO) {
                return Err(Error::OutOfRange {
                    field,
                    value: v.to_f64(),
                    min: f64::MIN_POSITIVE,
                    max: f64::MAX,
                });
            }
        }
        *self.element_slot(i)? = Element {
            from,
            to,
            slack_length,
            law: Law::Thelen2003Tendon {
                max_isometric_force,
            },
        };
        self.commit_element()?;
        self.nonlinear_law = true;
        Ok(i)
    }

    /// Adds a Thelen 2003 muscle between `from` (its origin) and `to`; with
    /// `with_tendon` the element includes the muscle's own tendon
    /// (`muscle.tendon_slack_length`), otherwise it is the fibers only and the tendon is
    /// modelled by network elements.
    pub fn add_muscle(
        &mut self,
        from: usize,
        to: usize,
        muscle: Thelen2003<T>,
        activation: T,
        with_tendon: bool,
    ) -> Result<usize, Error> {
        let (i, _) = self.check_new_element(from, to)?;
        muscle.validate()?;
        check_activation(activation)?;
        let scale = muscle.optimal_fiber_length
            + if with_tendon {
                muscle.tendon_slack_length
            } else {
                T::ZERO
            };
        *self.element_slot(i)? = Element {
            from,
            to,
            slack_length: scale,
            law: Law::Thelen2003Muscle {
                muscle,
                activation,
                with_tendon,
                motion: FiberMotion::Isometric,
            },
        };
        self.commit_element()?;
        self.nonlinear_law = true;
        Ok(i)
    }

    /// Sets a muscle element's activation (0…1).
    pub fn set_activation(&mut self, element: usize, a: T) -> Result<(), Error> {
        if element >= self.element_count {
            return Err(Error::IndexOutOfRange {
                field: "element",
                index: element,
                limit: self.element_count,
            });
        }
        check_activation(a)?;
        match &mut self.element_slot(element)?.law {
            Law::Thelen2003Muscle { activation, .. } => {
                *activation = a;
                Ok(())
            }
            _ => Err(Error::NotAMuscle { element }),
        }
    }

    /// Sets how a muscle element's fiber moves in the next solve (see [`FiberMotion`]).
    pub(crate) fn set_fiber_motion(
        &mut self,
        element: usize,
        m: FiberMotion<T>,
    ) -> Result<(), Error> {
        if element >= self.element_count {
            return Err(Error::IndexOutOfRange {
                field: "element",
                index: element,
                limit: self.element_count,
            });
        }
        check_fiber_motion(&m)?;
        match &mut self.element_slot(element)?.law {
            Law::Thelen2003Muscle { motion, .. } => {
                motion.assign(m);
                Ok(())
            }
            _ => Err(Error::NotAMuscle { element }),
        }
    }

    /// A muscle element's activation and fiber motion (`None` for other elements): what
    /// a step changes, so that a failed step can put it back ([`Network::restore_muscle_drive`]).
    pub(crate) fn muscle_drive(&self, element: usize) -> Option<(T, FiberMotion<T>)> {
        match self.elements().get(element)?.law {
            Law::Thelen2003Muscle {
                activation, motion, ..
            } => Some((activation, motion)),
            _ => None,
        }
    }

    /// Puts back what [`Network::muscle_drive`] returned (values this network held, so
    /// not validated again); other elements are left alone.
    pub(crate) fn restore_muscle_drive(&mut self, element: usize, drive: (T, FiberMotion<T>)) {
        if let Some(Element {
            law: Law::Thelen2003Muscle {
                activation, motion, ..
            },
            ..
        }) = self
            .elements
            .get_mut(..self.element_count)
            .and_then(|e| e.get_mut(element))
        {
            *activation = drive.0;
            motion.assign(drive.1);
        }
    }

    /// [`Network::restore_muscle_drive`] of each drive kept (`None`: left alone).
    pub(crate) fn restore_muscle_drives(&mut self, drives: &[Option<(T, FiberMotion<T>)>; E]) {
        for (i, d) in drives.iter().enumerate() {
            if let Some(d) = d {
                self.restore_muscle_drive(i, *d);
            }
        }
    }

    /// The position of every held node (`None` for free nodes and beyond the network):
    /// the posture, as [`Network::set_held_positions`] puts it back.
    pub(crate) fn held_positions(&self) -> HeldPositions<T, N> {
        let mut held = [None; N];
        for (h, n) in held.iter_mut().zip(self.nodes()) {
            if n.fixed {
                *h = Some([n.x, n.y]);
            }
        }
        held
    }

    /// Moves every held node to its position in `held` (free nodes are left alone).
    pub(crate) fn set_held_positions(&mut self, held: &HeldPositions<T, N>) -> Result<(), Error> {
        for (i, h) in held.iter().enumerate().take(self.node_count) {
            if let Some([x, y]) = *h {
                self.set_position(i, x, y)?;
            }
        }
        Ok(())
    }

    /// Moves a node (e.g. a toe to a new posture). The elements keep their slack lengths.
    pub fn set_position(&mut self, node: usize, x: T, y: T) -> Result<(), Error> {
        if node >= self.node_count {
            return Err(Error::IndexOutOfRange {
                field: "node",
                index: node,
                limit: self.node_count,
            });
        }
        if !x.is_finite() {
            return Err(Error::NotFinite {
                field: "node.x",
                index: Some(node),
                value: x.to_f64(),
            });
        }
        if !y.is_finite() {
            return Err(Error::NotFinite {
                field: "node.y",
                index: Some(node),
                value: y.to_f64(),
            });
        }
        let n = self.nodes.get_mut(node).ok_or(Error::IndexOutOfRange {
            field: "node",
            index: node,
            limit: N,
        })?;
        n.x = x;
        n.y = y;
        Ok(())
    }

    /// Sets the external load on a node (replacing any previous one).
    pub fn set_load(&mut self, node: usize, fx: T, fy: T) -> Result<(), Error> {
        if node >= self.node_count {
            return Err(Error::IndexOutOfRange {
                field: "load node",
                index: node,
                limit: self.node_count,
            });
        }
        if !fx.is_finite() {
            return Err(Error::NotFinite {
                field: "load.fx",
                index: Some(node),
                value: fx.to_f64(),
            });
        }
        if !fy.is_finite() {
            return Err(Error::NotFinite {
                field: "load.fy",
                index: Some(node),
                value: fy.to_f64(),
            });
        }
        *self.loads.get_mut(node).ok_or(Error::IndexOutOfRange {
            field: "load node",
            index: node,
            limit: N,
        })? = [fx, fy];
        Ok(())
    }

    // The accessors below never panic (counts never exceed the capacity; `get` makes
    // that visible to the compiler, so the firmware links with `panic-never`).
    /// The nodes added so far, in index order.
    pub fn nodes(&self) -> &[Node<T>] {
        self.nodes.get(..self.node_count).unwrap_or(&[])
    }
    /// The elements added so far, in index order.
    pub fn elements(&self) -> &[Element<T>] {
        self.elements.get(..self.element_count).unwrap_or(&[])
    }
    /// External load `[fx, fy]` on each node.
    pub fn loads(&self) -> &[[T; 2]] {
        self.loads.get(..self.node_count).unwrap_or(&[])
    }
    /// How many nodes are free (not held).
    pub(crate) fn free_node_count(&self) -> usize {
        self.free_count
    }
    /// Every element's law is linear ([`Law::Tendon`] or [`Law::Strut`]).
    pub(crate) fn all_linear(&self) -> bool {
        !self.nonlinear_law
    }
    /// Some element is a strut (which takes compression).
    pub(crate) fn has_strut(&self) -> bool {
        self.strut
    }
    /// Position of `node` (`[0, 0]` beyond the node count).
    pub fn position(&self, node: usize) -> [T; 2] {
        self.nodes().get(node).map_or([T::ZERO; 2], |n| [n.x, n.y])
    }
}

mod layout {
    //! Where a network's fields lie in its memory ([`crate::layout`]).
    use super::{Element, Law, MuscleLawLayout, Network, Node, Triangle, MUSCLE_LAW_TAG};
    use crate::layout::{layout, walk_tag, Layout, OneField, ValueVisitor};
    use crate::real::Real;
    use core::mem::offset_of;

    layout!(impl[T: Real] Node<T> { x: T, y: T, fixed: bool });
    layout!(impl[T: Real] Element<T> { from: usize, to: usize, slack_length: T, law: Law<T> });
    layout!(impl[] Triangle { p: u16, q: u16, r: u16, counter_clockwise: bool });
    layout!(impl[T: Real, const N: usize, const E: usize] Network<T, N, E> {
        nodes: [Node<T>; N],
        node_count: usize,
        elements: [Element<T>; E],
        element_count: usize,
        loads: [[T; 2]; N],
        free_count: usize,
        nonlinear_law: bool,
        strut: bool,
        triangles: [Triangle; E],
        triangle_count: usize,
    });

    impl<T: Real> Layout for Law<T> {
        fn walk(v: &mut dyn ValueVisitor, at: usize) {
            // Every variant and field is walked below (tags 0 to 3 in declaration order).
            let _complete = |law: &Self| match law {
                Law::Tendon { stiffness: _ }
                | Law::Strut { stiffness: _ }
                | Law::Thelen2003Tendon {
                    max_isometric_force: _,
                } => {}
                Law::Thelen2003Muscle {
                    muscle: _,
                    activation: _,
                    with_tendon: _,
                    motion: _,
                } => {}
            };
            match walk_tag(v, at) {
                0..=2 => OneField::<T>::walk_field(v, at),
                MUSCLE_LAW_TAG => {
                    type M<T> = MuscleLawLayout<T>;
                    // `repr(C)`: declaration order is memory order.
                    <crate::muscle::thelen2003::Thelen2003<T>>::walk(
                        v,
                        at + offset_of!(M<T>, muscle),
                    );
                    T::walk(v, at + offset_of!(M<T>, activation));
                    bool::walk(v, at + offset_of!(M<T>, with_tendon));
                    <crate::muscle::thelen2003::FiberMotion<T>>::walk(
                        v,
                        at + offset_of!(M<T>, motion),
                    );
                }
                _ => {}
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::{ElementKind, Network, Triangle};
    use crate::Error;

    /// Two held nodes and a free one joined by two tendons and a strut (one triangle).
    pub(crate) fn triangle() -> Result<Network<f64, 4, 4>, Error> {
        let mut net = Network::new();
        let a = net.add_node(0.0, 0.0, true)?;
        let b = net.add_node(1.0, 0.0, true)?;
        let c = net.add_node(0.5, 1.0, false)?;
        net.add_element(a, c, 10.0, ElementKind::Tendon)?;
        net.add_element(b, c, 10.0, ElementKind::Tendon)?;
        net.add_element(a, b, 100.0, ElementKind::Strut)?;
        Ok(net)
    }

    #[test]
    fn a_built_network_is_undamaged_and_each_impossible_count_or_index_is_named(
    ) -> Result<(), Error> {
        let net = triangle()?;
        assert_eq!(net.damage(), None);
        assert_eq!(net.triangles().len(), 1);
        let damaged = |f: &dyn Fn(&mut Network<f64, 4, 4>)| {
            let mut n = net;
            f(&mut n);
            n.damage()
        };
        assert_eq!(damaged(&|n| n.node_count = 5), Some("network node count"));
        assert_eq!(
            damaged(&|n| n.element_count = 5),
            Some("network element count")
        );
        assert_eq!(
            damaged(&|n| n.free_count = 4),
            Some("network free-node count")
        );
        assert_eq!(
            damaged(&|n| n.triangle_count = 5),
            Some("network triangle count")
        );
        assert_eq!(
            damaged(&|n| n.elements[1].to = 3),
            Some("network element ends")
        );
        assert_eq!(
            damaged(&|n| n.elements[0].from = 3),
            Some("network element ends")
        );
        for corner in 0..3 {
            let mut n = net;
            let t = &mut n.triangles[0];
            *[&mut t.p, &mut t.q, &mut t.r][corner] = 3;
            assert_eq!(
                n.damage(),
                Some("network triangle corners"),
                "corner {corner}"
            );
        }
        // The limits themselves are possible: a full network, the last node as an end.
        assert_eq!(damaged(&|n| n.node_count = 4), None);
        assert_eq!(damaged(&|n| n.free_count = 3), None);
        assert_eq!(damaged(&|n| n.element_count = 4), None);
        assert_eq!(damaged(&|n| n.triangle_count = 4), None);
        assert_eq!(damaged(&|n| n.elements[1].to = 2), None);
        assert_eq!(
            damaged(&|n| n.triangles[0] = Triangle {
                p: 2,
                ..n.triangles[0]
            }),
            None
        );
        Ok(())
    }

    /// A node position or a muscle's activation or fiber motion that no valid use leaves:
    /// each named, one number at a time.
    #[test]
    fn each_impossible_number_is_named() -> Result<(), Error> {
        use crate::muscle::thelen2003::{FiberMotion, Thelen2003};
        let mut net = triangle()?;
        let m = Thelen2003::new(300.0, 0.08, 0.2, 0.0)?;
        let d = net.add_node(0.5, 2.0, true)?;
        net.add_muscle(2, d, m, 0.5, false)?;
        assert_eq!(net.number_damage(), None);
        let motion = |anchor_length, step| FiberMotion::Implicit {
            anchor_length,
            step,
        };
        for (activation, fiber, want) in [
            (0.5, motion(0.08, 0.01), None),
            (
                1.5,
                FiberMotion::Isometric,
                Some("network muscle activation"),
            ),
            (
                f64::NAN,
                FiberMotion::Isometric,
                Some("network muscle activation"),
            ),
            (
                0.5,
                motion(f64::NAN, 0.01),
                Some("network muscle fiber motion"),
            ),
            (
                0.5,
                motion(0.08, f64::INFINITY),
                Some("network muscle fiber motion"),
            ),
            (0.5, motion(-1.0, 0.01), Some("network muscle fiber motion")),
            (0.5, motion(0.08, 0.0), Some("network muscle fiber motion")),
            (0.5, motion(0.0, 0.01), Some("network muscle fiber motion")),
        ] {
            let mut n = net;
            n.restore_muscle_drive(3, (activation, fiber));
            assert_eq!(n.number_damage(), want, "{activation} {fiber:?}");
        }
        for (x, y) in [(f64::NAN, 1.0), (0.5, f64::INFINITY)] {
            let mut n = net;
            n.nodes[2].x = x;
            n.nodes[2].y = y;
            assert_eq!(n.number_damage(), Some("network node positions"));
        }
        Ok(())
    }
}
