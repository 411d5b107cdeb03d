//! Postures: joints that move held nodes (toe tips, fingertips) with their joint angle.
//!
//! A joint is modelled by its tendon excursion (Landsmeer's model I, as in the thesis'
//! conversion `τ = r × F`, seed §3.2.1): turning the joint by `θ` moves the node by
//! `r·θ` along a fixed direction, `r` the moment arm.
//!
//! Sign convention: every joint states its [`Action`], which way flexion (θ > 0) moves its
//! node relative to the tendon that ends there.
//! - [`Action::Extensor`] (the chicken EDL of the thesis): flexion moves the node away from
//!   the muscle and stretches its tendon (seed §3.2.3: "flexed positions translated to the
//!   node being positioned in the positive y direction, stretching the tendon element").
//! - [`Action::Flexor`] (the human FDP): flexion shortens the tendon's path (excursion =
//!   moment arm × angle, taken up proximally), so the node moves back along its tendon,
//!   towards the muscle.
//!
//! The joint torque is the torque the network's pull on the node produces about the
//! joint, positive in the joint's own action: an extension torque for an extensor (what
//! the thesis measures), a flexion torque for a flexor. A tension-only tendon therefore
//! gives a torque ≥ 0 either way while it pulls its node back against the joint's line of
//! motion, as at the drawn posture. The node moves along a fixed line (the excursion
//! model linearises the joint), so a joint turned far enough takes its node past where its
//! tendon pulls along that line, and the torque turns negative: on a 5° grid of both toes
//! over ±π, the thesis PDM first at 100° (1 194 of the 5 329 postures beyond), the ECRL
//! transfer and the human PDM nowhere.

use crate::dofs::DofVector;
use crate::error::Error;
use crate::network::{ElementKind, Network};
use crate::real::Real;

/// Which way a joint's flexion moves its node relative to the tendon that ends there.
/// `repr(u8)`: its variant is a byte of known place and values, so a simulator's memory can
/// be checked for an impossible one (`Simulator::check_bytes`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Action {
    /// Flexion moves the node away from the muscle, stretching the tendon (chicken EDL).
    Extensor,
    /// Flexion moves the node back along the tendon, towards the muscle (human FDP).
    Flexor,
}

impl Action {
    /// The name used in model files (`action = "flexor"`).
    pub fn name(self) -> &'static str {
        match self {
            Action::Extensor => "extensor",
            Action::Flexor => "flexor",
        }
    }
}

/// A joint that places one held node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Joint<T> {
    /// The held node it places.
    pub node: usize,
    /// Position of the node at 0° (the neutral posture).
    pub neutral: [T; 2],
    /// Unit direction in which the node moves as the joint flexes.
    pub direction: [T; 2],
    /// Moment arm = excursion per radian, in model length units.
    pub moment_arm: T,
    /// Extensor or flexor: the sign of the torque (see the module doc).
    pub action: Action,
}

/// The sum of the unit vectors from the far end of every tendon or muscle element that
/// ends at `node` to `node` ("outwards" along its tendons), as drawn; `None` if no such
/// element ends there. `ends(k)`: element `k`'s `(from, to, is_strut)` for `k < count`;
/// `position(i)`: node `i`. Shared by [`Joint::new`] and the model-file parser.
pub fn outward_along_tendons<T: Real>(
    node: usize,
    count: usize,
    ends: impl Fn(usize) -> Option<(usize, usize, bool)>,
    position: impl Fn(usize) -> [T; 2],
) -> Option<[T; 2]> {
    let p = position(node);
    let mut sum = [T::ZERO; 2];
    let mut any = false;
    for k in 0..count {
        let Some((from, to, strut)) = ends(k) else {
            continue;
        };
        if strut || (from != node && to != node) {
            continue;
        }
        let q = position(if from == node { to } else { from });
        let d = [p[0] - q[0], p[1] - q[1]];
        let l = (d[0] * d[0] + d[1] * d[1]).sqrt();
        if l > T::ZERO {
            sum = [sum[0] + d[0] / l, sum[1] + d[1] / l];
            any = true;
        }
    }
    any.then_some(sum)
}

impl<T: Real> Joint<T> {
    /// A joint at `node`'s current position, moving along `direction` (normalised here) as
    /// it flexes. The direction must agree with `action`: its component along the tendons
    /// that end at the node (from their far ends to the node) positive for an extensor,
    /// negative for a flexor ([`Error::JointAgainstTendon`] otherwise); a node with no
    /// tendon ending there is refused too.
    pub fn new<const N: usize, const E: usize>(
        net: &Network<T, N, E>,
        node: usize,
        direction: [T; 2],
        moment_arm: T,
        action: Action,
    ) -> Result<Self, Error> {
        if node >= net.nodes().len() {
            return Err(Error::IndexOutOfRange {
                field: "joint.node",
                index: node,
                limit: net.nodes().len(),
            });
        }
        let n = (direction[0] * direction[0] + direction[1] * direction[1]).sqrt();
        if !(n > T::ZERO) || !n.is_finite() {
            return Err(Error::OutOfRange {
                field: "joint.direction length",
                value: n.to_f64(),
                min: f64::MIN_POSITIVE,
                max: f64::MAX,
            });
        }
        if !(moment_arm > T::ZERO) || !moment_arm.is_finite() {
            return Err(Error::OutOfRange {
                field: "joint.moment_arm",
                value: moment_arm.to_f64(),
                min: f64::MIN_POSITIVE,
                max: f64::MAX,
            });
        }
        let direction = [direction[0] / n, direction[1] / n];
        let ends = |k: usize| {
            net.elements()
                .get(k)
                .map(|e| (e.from, e.to, e.kind() == ElementKind::Strut))
        };
        let along =
            match outward_along_tendons(node, net.elements().len(), ends, |i| net.position(i)) {
                Some(u) => {
                    let m = (u[0] * u[0] + u[1] * u[1]).sqrt();
                    if m > T::ZERO {
                        (direction[0] * u[0] + direction[1] * u[1]) / m
                    } else {
                        T::ZERO
                    }
                }
                None => T::ZERO,
            };
        let agrees = match action {
            Action::Extensor => along > T::ZERO,
            Action::Flexor => along < T::ZERO,
        };
        if !agrees {
            return Err(Error::JointAgainstTendon {
                node,
                action: action.name(),
                along: along.to_f64(),
            });
        }
        Ok(Joint {
            node,
            neutral: net.position(node),
            direction,
            moment_arm,
            action,
        })
    }

    /// Moves the node to joint angle `angle` (radians, flexion positive): along
    /// `direction` by the excursion `moment_arm · angle`.
    pub fn place<const N: usize, const E: usize>(
        &self,
        net: &mut Network<T, N, E>,
        angle: T,
    ) -> Result<(), Error> {
        if !angle.is_finite() {
            return Err(Error::NotFinite {
                field: "joint angle",
                index: Some(self.node),
                value: angle.to_f64(),
            });
        }
        let s = self.moment_arm * angle;
        net.set_position(
            self.node,
            self.neutral[0] + s * self.direction[0],
            self.neutral[1] + s * self.direction[1],
        )
    }

    /// Joint torque from the support reaction at the node (force × model length),
    /// positive in the joint's action: the network pulls an extensor's node against
    /// flexion (the support pushes it along `direction`), a flexor's node along flexion.
    pub fn torque<const N: usize>(&self, reaction: &DofVector<T, N>) -> T {
        let r = reaction.node(self.node);
        let along = self.moment_arm * (r[0] * self.direction[0] + r[1] * self.direction[1]);
        match self.action {
            Action::Extensor => along,
            Action::Flexor => -along,
        }
    }
}
