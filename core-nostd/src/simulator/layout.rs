//! Where a simulator's fields lie in its memory ([`crate::layout`]): the simulator, its
//! settings, outputs, joints and drives, and the muscle types inside a network's laws (the
//! network's own, with private fields, are in `network.rs`, `dofs.rs` and
//! `continuation.rs`).

use super::joints::Joints;
use super::{Drive, FiberDynamics, Outputs, Simulator, SimulatorSettings, Time};
use crate::continuation::Path;
use crate::dofs::DofVector;
use crate::equilibrium::{Settings, Solution};
use crate::layout::{
    dense_layout, layout, sorted, walk_fields, walk_tag, FieldWalk, Layout, OneField, TwoFields,
    ValueVisitor, Walk,
};
use crate::muscle::activation::ActivationDynamics;
use crate::muscle::fes::{FesModel, Stimulation};
use crate::muscle::fiber_step::FiberSubsteps;
use crate::muscle::force_velocity::ForceVelocity;
use crate::muscle::thelen2003::{FiberMotion, Thelen2003};
use crate::network::Network;
use crate::posture::{Action, Joint};
use crate::real::Real;

impl<T: Real, const N: usize, const E: usize, const J: usize> Simulator<T, N, E, J> {
    /// Visits the byte ranges of a simulator's memory that hold its value, in increasing
    /// order from the simulator's start ([`ValueVisitor`]); every other byte is padding.
    /// `v.tag` reads the enum tags (a muscle drive's, an element law's, a fiber motion's),
    /// which decide where the variant's fields lie: memory whose tags
    /// [`Simulator::check_bytes`] accepts. For a shell that keeps a simulator in memory a
    /// C program reads, to zero the padding.
    pub fn visit_value_bytes(v: &mut dyn ValueVisitor) {
        <Self as Layout>::walk(v, 0);
    }

    /// The slot of element `e`'s drive (excitation or stimulation), an enum that
    /// `set_excitation` and `set_stimulation` switch between variants: see [`Slot`].
    pub fn drive_slot(e: usize) -> Slot {
        use core::mem::{offset_of, size_of};
        Slot {
            offset: offset_of!(Self, drive) + e * size_of::<Drive<T>>(),
            size: size_of::<Drive<T>>(),
            walk: <Drive<T>>::walk,
        }
    }

    /// The slot of muscle element `e`'s fiber motion, an enum that each step and refresh
    /// switch between variants (isometric, implicit, steady): see [`Slot`]. Only for an
    /// element whose law is a muscle's; elsewhere the bytes there are another law's.
    pub fn fiber_motion_slot(e: usize) -> Slot {
        use core::mem::{offset_of, size_of};
        Slot {
            offset: offset_of!(Self, network) + Network::<T, N, E>::fiber_motion_offset(e),
            size: size_of::<FiberMotion<T>>(),
            walk: <FiberMotion<T>>::walk,
        }
    }
}

/// An enum in a simulator's memory that calls switch between variants after init. Its
/// write may fill the bytes its new variant does not hold (the padding after the tag, the
/// room a smaller variant leaves) with any bytes, as a copy of a whole value may: a shell
/// that keeps every byte of its memory following from the calls made zeroes them after
/// such a call, walking the slot ([`ValueVisitor`] from `offset`; every byte of
/// `offset..offset + size` it does not visit is padding).
#[derive(Clone, Copy)]
pub struct Slot {
    /// Where the enum lies from the simulator's start.
    pub offset: usize,
    /// Its size.
    pub size: usize,
    /// Its walk: `walk(v, offset)` visits its value bytes.
    pub walk: fn(&mut dyn ValueVisitor, usize),
}

impl<T: Real, const N: usize, const E: usize, const J: usize> Simulator<T, N, E, J> {
    /// [`Simulator::visit_value_bytes`] with the parts only init and a reset write — the
    /// network as built, the joints, the settings, the constants' checksum — visited as
    /// whole ranges, not walked: for a shell that zeroes the padding again after a call
    /// that writes whole values into the rest (a load), with little more than half the
    /// ranges to visit.
    pub fn visit_state_value_bytes(v: &mut dyn ValueVisitor) {
        use core::mem::offset_of;
        /// A field taken as one range: its padding is left as it is.
        fn whole<F>(v: &mut dyn ValueVisitor, at: usize) {
            v.value(at, core::mem::size_of::<F>());
        }
        let fields: [FieldWalk; 18] = const {
            sorted([
                (offset_of!(Self, network), <Network<T, N, E>>::walk as Walk),
                (offset_of!(Self, joints), whole::<Joints<T, J>> as Walk),
                (offset_of!(Self, joint_angle), <[T; J]>::walk as Walk),
                (offset_of!(Self, drive), <[Drive<T>; E]>::walk as Walk),
                (
                    offset_of!(Self, settings),
                    whole::<SimulatorSettings<T>> as Walk,
                ),
                (
                    offset_of!(Self, outputs),
                    <[Outputs<T, N, E, J>; 2]>::walk as Walk,
                ),
                (offset_of!(Self, current), usize::walk as Walk),
                (offset_of!(Self, path_outputs), usize::walk as Walk),
                (offset_of!(Self, initial), whole::<Network<T, N, E>> as Walk),
                (offset_of!(Self, fiber_state), <[T; E]>::walk as Walk),
                (offset_of!(Self, fiber_before), <[T; E]>::walk as Walk),
                (offset_of!(Self, fiber_dt), T::walk as Walk),
                (offset_of!(Self, path), <Path<T, N>>::walk as Walk),
                (
                    offset_of!(Self, posture_before),
                    <DofVector<T, N>>::walk as Walk,
                ),
                (offset_of!(Self, posture_dt), T::walk as Walk),
                (offset_of!(Self, stepped), bool::walk as Walk),
                (offset_of!(Self, has_muscles), bool::walk as Walk),
                (offset_of!(Self, constants), u64::walk as Walk),
            ])
        };
        walk_fields(v, 0, &fields);
        // The same fields as the whole walk's.
        let _complete = |s: &Self| {
            let Self {
                network: _,
                joints: _,
                joint_angle: _,
                drive: _,
                settings: _,
                outputs: _,
                current: _,
                path_outputs: _,
                initial: _,
                fiber_state: _,
                fiber_before: _,
                fiber_dt: _,
                path: _,
                posture_before: _,
                posture_dt: _,
                stepped: _,
                has_muscles: _,
                constants: _,
            } = s;
        };
    }
}

layout!(impl[T: Real, const N: usize, const E: usize, const J: usize] Simulator<T, N, E, J> {
    network: Network<T, N, E>,
    joints: Joints<T, J>,
    joint_angle: [T; J],
    drive: [Drive<T>; E],
    settings: SimulatorSettings<T>,
    outputs: [Outputs<T, N, E, J>; 2],
    current: usize,
    path_outputs: usize,
    initial: Network<T, N, E>,
    fiber_state: [T; E],
    fiber_before: [T; E],
    fiber_dt: T,
    path: Path<T, N>,
    posture_before: DofVector<T, N>,
    posture_dt: T,
    stepped: bool,
    has_muscles: bool,
    constants: u64,
});

layout!(impl[T: Real, const J: usize] Joints<T, J> {
    slots: [Joint<T>; J],
    count: usize,
    count_check: usize,
});

layout!(impl[T: Real] Joint<T> {
    node: usize,
    neutral: [T; 2],
    direction: [T; 2],
    moment_arm: T,
    action: Action,
});

layout!(impl[T: Real] SimulatorSettings<T> {
    solver: Settings<T>,
    activation: ActivationDynamics<T>,
    fes: FesModel<T>,
    fiber_dynamics: FiberDynamics,
    fiber_substeps: FiberSubsteps<T>,
});

layout!(impl[T: Real] Settings<T> { max_iterations: usize, relative_tolerance: T, max_work: u32 });

layout!(impl[T: Real] FiberSubsteps<T> {
    max_activation_change: T,
    max_posture_change: T,
    max_count: u32,
    max_force_error: T,
});

layout!(impl[T: Real, const N: usize, const E: usize, const J: usize] Outputs<T, N, E, J> {
    time: Time<T>,
    solution: Solution<T, N, E>,
    joint_torque: [T; J],
    activation: [T; E],
    excitation: [T; E],
    solves: u32,
    work: u32,
});

layout!(impl[T: Real, const N: usize, const E: usize] Solution<T, N, E> {
    converged: bool,
    iterations: usize,
    work: u32,
    residual: T,
    positions: crate::dofs::DofVector<T, N>,
    force: [T; E],
    length: [T; E],
    slack: [bool; E],
    fiber_length: [T; E],
    reaction: crate::dofs::DofVector<T, N>,
    energy: T,
    inverted: bool,
});

dense_layout!(impl[T: Real] Time<T>, T, 2);
dense_layout!(impl[T: Real] ActivationDynamics<T>, T, 3);
dense_layout!(impl[T: Real] FesModel<T>, T, 3);
dense_layout!(impl[T: Real] Stimulation<T>, T, 3);
dense_layout!(impl[T: Real] ForceVelocity<T>, T, 3);
// Ten numbers and the force–velocity curve's three.
dense_layout!(impl[T: Real] Thelen2003<T>, T, 13);

/// An enum without fields: its one byte is its tag.
macro_rules! tag_only {
    ($($t:ty),*) => {$(
        impl Layout for $t {
            const DENSE: bool = true;
            fn walk(v: &mut dyn ValueVisitor, at: usize) {
                const { assert!(core::mem::size_of::<$t>() == 1) };
                v.value(at, 1);
            }
        }
    )*};
}
tag_only!(Action, FiberDynamics);

impl<T: Real> Layout for Drive<T> {
    fn walk(v: &mut dyn ValueVisitor, at: usize) {
        // Tags 0 and 1 in declaration order; every variant is walked below.
        let _complete = |d: &Self| match d {
            Drive::Excitation(_) | Drive::Stimulation(_) => {}
        };
        match walk_tag(v, at) {
            0 => OneField::<T>::walk_field(v, at),
            1 => OneField::<Stimulation<T>>::walk_field(v, at),
            _ => {}
        }
    }
}

impl<T: Real> Layout for FiberMotion<T> {
    fn walk(v: &mut dyn ValueVisitor, at: usize) {
        // Tags 0 to 2 in declaration order; every variant and field is walked below.
        let _complete = |m: &Self| match m {
            FiberMotion::Isometric => {}
            FiberMotion::Implicit {
                anchor_length: _,
                step: _,
            } => {}
            FiberMotion::Steady { velocity: _ } => {}
        };
        match walk_tag(v, at) {
            1 => TwoFields::<T>::walk_fields(v, at),
            2 => OneField::<T>::walk_field(v, at),
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    //! Each enum's variants where the `repr(u8)` layout puts them: a `repr(C)` struct of the
    //! tag and the variant's fields (the Rust Reference, "Primitive representation of
    //! enums with fields"), so a field of `T` after the one-byte tag starts at `T`'s size;
    //! a tag no variant has is the tag alone.
    use super::*;
    use crate::layout::Record;

    fn ranges<X: Layout>(tag: u8) -> [(usize, usize); 8] {
        let (got, count) = Record::walk::<X>(tag);
        let mut padded = [(0, 0); 8];
        padded[..count].copy_from_slice(&got[..count]);
        padded
    }

    fn expect(list: &[(usize, usize)]) -> [(usize, usize); 8] {
        let mut padded = [(0, 0); 8];
        padded[..list.len()].copy_from_slice(list);
        padded
    }

    #[test]
    fn fiber_motions_are_laid_out_by_their_tag() {
        assert_eq!(ranges::<FiberMotion<f64>>(0), expect(&[(0, 1)]));
        assert_eq!(
            ranges::<FiberMotion<f64>>(1),
            expect(&[(0, 1), (8, 8), (16, 8)])
        );
        assert_eq!(ranges::<FiberMotion<f64>>(2), expect(&[(0, 1), (8, 8)]));
        assert_eq!(ranges::<FiberMotion<f32>>(2), expect(&[(0, 1), (4, 4)]));
        assert_eq!(ranges::<FiberMotion<f64>>(3), expect(&[(0, 1)]));
    }

    #[test]
    fn drives_are_laid_out_by_their_tag() {
        assert_eq!(ranges::<Drive<f64>>(0), expect(&[(0, 1), (8, 8)]));
        assert_eq!(ranges::<Drive<f64>>(1), expect(&[(0, 1), (8, 24)]));
        assert_eq!(ranges::<Drive<f32>>(1), expect(&[(0, 1), (4, 12)]));
        assert_eq!(ranges::<Drive<f64>>(2), expect(&[(0, 1)]));
    }
}
