//! The simulator's bytes that only some values are valid for ([`crate::bytes`]), and the
//! check a shell runs on a simulator's memory before it reads that memory as one.

use super::joints::Joints;
use super::{Outputs, Simulator, SimulatorSettings};
use crate::bytes::{ByteVisitor, Check, FirstBad, Within};
use crate::equilibrium::Solution;
use crate::error::Error;
use crate::network::Network;
use crate::posture::Joint;
use crate::real::Real;

/// `Drive`'s variants (`Excitation`, `Stimulation`), `Action`'s and `FiberDynamics`'.
const DRIVE_VARIANTS: u8 = 2;
const ACTION_VARIANTS: u8 = 2;
const FIBER_DYNAMICS_VARIANTS: u8 = 2;

impl<T: Real, const N: usize, const E: usize, const J: usize> Simulator<T, N, E, J> {
    /// Visits every byte of a simulator's memory whose type allows only some values — a
    /// `bool`, an enum's tag — at its offset from the simulator's start (both networks',
    /// each joint's action, each muscle drive's tag, the fiber dynamics setting, each
    /// output buffer's solver flags, the simulator's two flags). Every other byte is part
    /// of a number, which any bits are, or of a count or index, which
    /// [`Simulator::check_integrity`] checks.
    pub fn visit_restricted_bytes(v: &mut impl ByteVisitor) {
        use core::mem::{offset_of, size_of};
        for base in [offset_of!(Self, network), offset_of!(Self, initial)] {
            Network::<T, N, E>::visit_restricted_bytes(&mut Within { visitor: v, base });
        }
        let actions = offset_of!(Self, joints)
            + offset_of!(Joints<T, J>, slots)
            + offset_of!(Joint<T>, action);
        for j in 0..J {
            let at = actions + j * size_of::<Joint<T>>();
            v.restricted(at, ACTION_VARIANTS, "joint action");
        }
        let drives = offset_of!(Self, drive);
        for e in 0..E {
            let at = drives + e * size_of::<super::Drive<T>>();
            v.restricted(at, DRIVE_VARIANTS, "muscle drive");
        }
        let dynamics =
            offset_of!(Self, settings) + offset_of!(SimulatorSettings<T>, fiber_dynamics);
        v.restricted(dynamics, FIBER_DYNAMICS_VARIANTS, "fiber dynamics setting");
        let solutions = offset_of!(Self, outputs) + offset_of!(Outputs<T, N, E, J>, solution);
        for k in 0..2 {
            let s = solutions + k * size_of::<Outputs<T, N, E, J>>();
            v.restricted(
                s + offset_of!(Solution<T, N, E>, converged),
                2,
                "output converged flag",
            );
            v.restricted(
                s + offset_of!(Solution<T, N, E>, inverted),
                2,
                "output inverted flag",
            );
            for e in 0..E {
                let at = s + offset_of!(Solution<T, N, E>, slack) + e;
                v.restricted(at, 2, "output slack flag");
            }
        }
        v.restricted(offset_of!(Self, stepped), 2, "stepped flag");
        v.restricted(offset_of!(Self, has_muscles), 2, "muscle flag");
    }

    /// `Err(Error::Damaged)` naming the first byte of a simulator's memory that holds a
    /// value its type does not allow ([`Simulator::visit_restricted_bytes`]), `read(i)`
    /// giving the byte `i` bytes from the simulator's start (`i` below
    /// `size_of::<Simulator>()`). For a shell that keeps the simulator where a C program's
    /// stray write can reach it: it checks the memory with this before reading it as a
    /// simulator, then [`Simulator::check_integrity`] on the simulator.
    pub fn check_bytes(read: impl Fn(usize) -> u8) -> Result<(), Error> {
        let mut check = Check::new(read);
        Self::visit_restricted_bytes(&mut check);
        if !check.out_of_range() {
            return Ok(());
        }
        let mut first = FirstBad {
            read: check.read,
            bad: None,
        };
        Self::visit_restricted_bytes(&mut first);
        Err(Error::Damaged {
            field: first.bad.unwrap_or("a restricted byte"),
        })
    }
}
