//! Postures: joints that move held nodes (toe tips) with their joint angle.
//!
//! A joint is modelled by its tendon excursion (Landsmeer's model I, as in the thesis'
//! conversion `τ = r × F`, seed §3.2.1): turning the joint by `θ` moves the node by
//! `r·θ` along a fixed direction, `r` the moment arm. Flexion (θ > 0) moves a toe away
//! from the muscle and stretches its extensor tendon (seed §3.2.3: "flexed positions
//! translated to the node being positioned in the positive y direction, stretching the
//! tendon element"). The joint torque produced by the network is `r` times the
//! component of the support reaction along that direction — the extension torque the
//! thesis measures when it is positive.

use crate::dofs::DofVector;
use crate::error::Error;
use crate::network::Network;
use crate::real::Real;

/// A joint that places one held node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Joint<T> {
    pub node: usize,
    /// Position of the node at 0° (the neutral posture).
    pub neutral: [T; 2],
    /// Unit direction in which the node moves as the joint flexes.
    pub direction: [T; 2],
    /// Moment arm = excursion per radian, in model length units.
    pub moment_arm: T,
}

impl<T: Real> Joint<T> {
    /// A joint at `node`'s current position, moving along `direction` (normalised here).
    pub fn new<const N: usize, const E: usize>(
        net: &Network<T, N, E>,
        node: usize,
        direction: [T; 2],
        moment_arm: T,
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
        Ok(Joint {
            node,
            neutral: net.position(node),
            direction: [direction[0] / n, direction[1] / n],
            moment_arm,
        })
    }

    /// Moves the node to joint angle `angle_deg` (degrees).
    pub fn place<const N: usize, const E: usize>(
        &self,
        net: &mut Network<T, N, E>,
        angle_deg: T,
    ) -> Result<(), Error> {
        if !angle_deg.is_finite() {
            return Err(Error::NotFinite {
                field: "joint angle",
                index: self.node,
                value: angle_deg.to_f64(),
            });
        }
        let s = self.moment_arm * angle_deg * T::PI / T::from_f64(180.0);
        net.set_position(
            self.node,
            self.neutral[0] + s * self.direction[0],
            self.neutral[1] + s * self.direction[1],
        )
    }

    /// Joint torque from the support reaction at the node (force × model length),
    /// positive when the network pulls the node back against flexion (extension).
    pub fn torque<const N: usize>(&self, reaction: &DofVector<T, N>) -> T {
        let r = reaction.node(self.node);
        self.moment_arm * (r[0] * self.direction[0] + r[1] * self.direction[1])
    }
}
