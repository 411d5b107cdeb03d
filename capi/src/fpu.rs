//! The single build's square root: the FPU's own instruction where the target has one.
//! `libm::sqrtf`, which the core's `f32` uses, is about 50 Cortex-M4F instructions;
//! `vsqrt.f32` is one, and both are correctly rounded, so the answers are the same bits
//! (`tendon_core::single`).

use tendon_core::single::SquareRoot;

/// `vsqrt.f32` on an Arm target with the hard-float ABI (an FPU with single precision,
/// which every VFP has), `libm` elsewhere.
pub(crate) struct Fpu;

impl SquareRoot for Fpu {
    #[inline]
    fn sqrt(x: f32) -> f32 {
        #[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
        {
            let root: u32;
            // SAFETY: `vsqrt.f32` works in `s0`, which is saved and restored around it
            // (the compiler offers no float register to this target's `asm!`, so one is
            // borrowed: 4 bytes of stack, hence no `nostack`); the only registers left
            // changed are the general ones named as operands. It reads no memory, sets no
            // APSR flag, and raises only FPSCR's cumulative exception flags, as every
            // float operation does. The hard-float ABI means an enabled FPU, which every
            // `f32` operation of this build already needs.
            unsafe {
                core::arch::asm!(
                    "vpush {{s0}}",
                    "vmov s0, {x}",
                    "vsqrt.f32 s0, s0",
                    "vmov {root}, s0",
                    "vpop {{s0}}",
                    x = in(reg) x.to_bits(),
                    root = lateout(reg) root,
                    options(pure, nomem, preserves_flags),
                )
            };
            f32::from_bits(root)
        }
        #[cfg(not(all(target_arch = "arm", target_abi = "eabihf")))]
        {
            tendon_core::single::Libm::sqrt(x)
        }
    }
}
