//! A fixed-capacity planar tendon network: nodes, two-node elements, nodal loads.
//!
//! Capacities are const generics (`N` nodes, `E` elements), so memory use is known at
//! compile time and nothing allocates. Every mutator validates its input and returns a
//! typed [`Error`] without changing the network on failure.

use crate::error::Error;
use crate::real::Real;

/// A network node. Fixed nodes (toe tips, muscle origins) do not move; their reactions
/// are the forces the network exerts on the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Node<T> {
    pub x: T,
    pub y: T,
    pub fixed: bool,
}

/// What an element is made of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ElementKind {
    /// Biological tendon.
    Tendon,
    /// The PDM implant (seed §4.2.2: stiffness 5000, "a rigid, strut-shaped implant").
    Strut,
}

/// A two-node axial element.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Element<T> {
    pub from: usize,
    pub to: usize,
    /// Axial stiffness, force per unit extension.
    pub stiffness: T,
    pub kind: ElementKind,
    /// Length at which the element carries no force: a tendon's slack length (it is
    /// slack, force 0, when shorter), a strut's natural length.
    pub slack_length: T,
}

/// A network of at most `N` nodes and `E` elements.
#[derive(Clone, Copy, Debug)]
pub struct Network<T, const N: usize, const E: usize> {
    nodes: [Node<T>; N],
    node_count: usize,
    elements: [Element<T>; E],
    element_count: usize,
    loads: [[T; 2]; N],
}

impl<T: Real, const N: usize, const E: usize> Default for Network<T, N, E> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Real, const N: usize, const E: usize> Network<T, N, E> {
    pub fn new() -> Self {
        Network {
            nodes: [Node { x: T::ZERO, y: T::ZERO, fixed: false }; N],
            node_count: 0,
            elements: [Element { from: 0, to: 0, stiffness: T::ZERO, kind: ElementKind::Tendon, slack_length: T::ZERO }; E],
            element_count: 0,
            loads: [[T::ZERO; 2]; N],
        }
    }

    /// Adds a node at `(x, y)` and returns its index.
    pub fn add_node(&mut self, x: T, y: T, fixed: bool) -> Result<usize, Error> {
        if self.node_count >= N {
            return Err(Error::CapacityExceeded { field: "nodes", count: self.node_count + 1, capacity: N });
        }
        let i = self.node_count;
        if !x.is_finite() {
            return Err(Error::NotFinite { field: "node.x", index: i, value: x.to_f64() });
        }
        if !y.is_finite() {
            return Err(Error::NotFinite { field: "node.y", index: i, value: y.to_f64() });
        }
        self.nodes[i] = Node { x, y, fixed };
        self.node_count += 1;
        Ok(i)
    }

    /// Adds an element between existing nodes, stress-free in the current geometry
    /// (slack length = the current distance), and returns its index.
    pub fn add_element(&mut self, from: usize, to: usize, stiffness: T, kind: ElementKind) -> Result<usize, Error> {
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
        let i = self.element_count;
        if i >= E {
            return Err(Error::CapacityExceeded { field: "elements", count: i + 1, capacity: E });
        }
        for node in [from, to] {
            if node >= self.node_count {
                return Err(Error::IndexOutOfRange { field: "element node", index: node, limit: self.node_count });
            }
        }
        let (a, b) = (self.position(from), self.position(to));
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let distance = (dx * dx + dy * dy).sqrt();
        if from == to || !(distance > T::ZERO) {
            return Err(Error::ZeroLengthElement { element: i });
        }
        if !stiffness.is_finite() {
            return Err(Error::NotFinite { field: "element.stiffness", index: i, value: stiffness.to_f64() });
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
            return Err(Error::NotFinite { field: "element.slack_length", index: i, value: slack_length.to_f64() });
        }
        if !(slack_length > T::ZERO) {
            return Err(Error::OutOfRange {
                field: "element.slack_length",
                value: slack_length.to_f64(),
                min: f64::MIN_POSITIVE,
                max: f64::INFINITY,
            });
        }
        self.elements[i] = Element { from, to, stiffness, kind, slack_length };
        self.element_count += 1;
        Ok(i)
    }

    /// Moves a node (e.g. a toe to a new posture). The elements keep their slack lengths.
    pub fn set_position(&mut self, node: usize, x: T, y: T) -> Result<(), Error> {
        if node >= self.node_count {
            return Err(Error::IndexOutOfRange { field: "node", index: node, limit: self.node_count });
        }
        if !x.is_finite() {
            return Err(Error::NotFinite { field: "node.x", index: node, value: x.to_f64() });
        }
        if !y.is_finite() {
            return Err(Error::NotFinite { field: "node.y", index: node, value: y.to_f64() });
        }
        self.nodes[node].x = x;
        self.nodes[node].y = y;
        Ok(())
    }

    /// Sets the external load on a node (replacing any previous one).
    pub fn set_load(&mut self, node: usize, fx: T, fy: T) -> Result<(), Error> {
        if node >= self.node_count {
            return Err(Error::IndexOutOfRange { field: "load node", index: node, limit: self.node_count });
        }
        if !fx.is_finite() {
            return Err(Error::NotFinite { field: "load.fx", index: node, value: fx.to_f64() });
        }
        if !fy.is_finite() {
            return Err(Error::NotFinite { field: "load.fy", index: node, value: fy.to_f64() });
        }
        self.loads[node] = [fx, fy];
        Ok(())
    }

    pub fn nodes(&self) -> &[Node<T>] {
        &self.nodes[..self.node_count]
    }
    pub fn elements(&self) -> &[Element<T>] {
        &self.elements[..self.element_count]
    }
    /// External load `[fx, fy]` on each node.
    pub fn loads(&self) -> &[[T; 2]] {
        &self.loads[..self.node_count]
    }
    pub fn position(&self, node: usize) -> [T; 2] {
        [self.nodes[node].x, self.nodes[node].y]
    }
}
