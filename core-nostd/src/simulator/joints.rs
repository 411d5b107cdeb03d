//! A simulator's joints as it stores them: slots and a count, not `Option`s. Rust fixes no
//! layout for an `Option` (its `None` hides in a niche of the payload, wherever the
//! compiler puts it), so a C program's stray write could not be told from a valid joint;
//! a count is checked like every other count ([`Joints::is_sound`]), and the one enum in a
//! joint, its [`Action`], keeps its variant in a tag byte of known place (`repr(u8)`).

use crate::posture::{Action, Joint};
use crate::real::Real;

/// Up to `J` joints: the first `count` slots hold them, the rest an unused joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Joints<T, const J: usize> {
    pub(super) slots: [Joint<T>; J],
    pub(super) count: usize,
    /// `!count`: a count overwritten with another one within the slots disagrees with it
    /// (one compare per call, where the count alone would pass).
    pub(super) count_check: usize,
}

impl<T: Real, const J: usize> Joints<T, J> {
    /// The joints of `options` that hold one, in order (a model builds them at the front).
    pub(super) fn from_options(options: &[Option<Joint<T>>; J]) -> Self {
        let unused = Joint {
            node: 0,
            neutral: [T::ZERO; 2],
            direction: [T::ZERO; 2],
            moment_arm: T::ZERO,
            action: Action::Extensor,
        };
        let mut joints = Joints {
            slots: [unused; J],
            count: 0,
            count_check: 0, // (set below, once the count is known)
        };
        for j in options.iter().flatten() {
            if let Some(slot) = joints.slots.get_mut(joints.count) {
                *slot = *j;
                joints.count += 1;
            }
        }
        joints.count_check = !joints.count;
        joints
    }

    /// The joints held (none if the count was overwritten beyond the slots).
    pub(super) fn held(&self) -> &[Joint<T>] {
        self.slots.get(..self.count).unwrap_or(&[])
    }

    /// Joint `index`, if there is one.
    pub(super) fn get(&self, index: usize) -> Option<&Joint<T>> {
        self.held().get(index)
    }

    /// The count is possible (at most `J`) and agrees with its copy: `false` means the
    /// memory was overwritten.
    pub(super) fn is_sound(&self) -> bool {
        self.count <= J && self.count_check == !self.count
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn joint(node: usize) -> Joint<f64> {
        Joint {
            node,
            neutral: [1.0, 0.0],
            direction: [0.0, 1.0],
            moment_arm: 0.5,
            action: Action::Flexor,
        }
    }

    #[test]
    fn the_joints_held_are_the_options_that_hold_one_in_order() {
        let joints = Joints::<f64, 3>::from_options(&[Some(joint(4)), None, Some(joint(7))]);
        assert_eq!(joints.count, 2);
        assert_eq!(joints.held(), &[joint(4), joint(7)]);
        assert_eq!(joints.get(1), Some(&joint(7)));
        assert_eq!(joints.get(2), None);
        assert!(joints.is_sound());
        let none = Joints::<f64, 2>::from_options(&[None, None]);
        assert_eq!((none.count, none.held().len()), (0, 0));
    }

    #[test]
    fn an_overwritten_count_holds_no_joint_and_is_not_sound() {
        let mut joints = Joints::<f64, 2>::from_options(&[Some(joint(1)), Some(joint(2))]);
        assert!(joints.is_sound());
        joints.count = 3;
        assert!(!joints.is_sound());
        assert_eq!(joints.held(), &[] as &[Joint<f64>]);
        assert_eq!(joints.get(0), None);
    }
}
