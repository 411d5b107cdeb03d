//! FES stimulator firmware sketch on a Cortex-M4F: the ECRL-to-two-tendons model (built
//! in, single precision) stepped at the stimulator's 50 Hz control period through a
//! stimulation schedule, printing each step's outputs over semihosting; then a nonlinear PDM
//! sweep in a simulator sized for that model and a thesis-mode sweep (checksums, and the
//! entry points `cargo xtask size-report --insns` counts); then the stack high-water mark
//! (painted stack) and the simulator's size, and exiting with a status.
//!
//! Floats are printed as their IEEE-754 bit patterns in hex: exact (the host test compares
//! them bit for bit with the host f32 build), and core's decimal float formatting, which
//! carries panic branches, stays out of the image.
#![no_std]
#![no_main]

use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use tendon_builtin as builtin;
use tendon_core::muscle::fes::Stimulation;
use tendon_core::simulator::{Simulator, SimulatorSettings};
use tendon_core::single::{Single, SquareRoot};
use tendon_core::spec::Quantity;

const N: usize = 16;
const E: usize = 24;
const J: usize = 6;
type Sim = Simulator<X, N, E, J>;

/// Single precision with the FPU's square root: `f32` bit for bit (both roots are
/// correctly rounded), at one instruction per root instead of `libm`'s ~50.
type X = Single<Fpu>;

/// `vsqrt.f32`.
struct Fpu;

impl SquareRoot for Fpu {
    #[inline]
    fn sqrt(x: f32) -> f32 {
        let root: u32;
        // SAFETY: `vsqrt.f32` works in `s0`, saved and restored around it (`asm!` offers
        // no float register on this target, so one is borrowed: 4 bytes of stack); only
        // the general registers named as operands are left changed. It reads no memory,
        // sets no APSR flag and only FPSCR's cumulative exception flags, as every float
        // operation does; cortex-m-rt enables the FPU before `main`.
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
}

include!("../../schedule.rs");

const PAINT: u32 = 0x5a5a_a5a5;

extern "C" {
    static mut __sheap: u32;
    static _stack_start: u32;
}

/// Paints the unused stack below the current stack pointer (leaving a margin for this
/// function itself) so that the deepest use can be read back afterwards.
fn paint_stack() {
    let sp = cortex_m::register::msp::read() as usize;
    let bottom = core::ptr::addr_of_mut!(__sheap) as usize;
    let mut p = bottom;
    while p < sp - 64 {
        // SAFETY: [bottom, sp − 64) is unused RAM between the heap start and the stack.
        unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
}

/// Bytes of stack ever used: from the top down to the lowest word not still painted.
fn stack_high_water() -> usize {
    let bottom = core::ptr::addr_of_mut!(__sheap) as usize;
    let top = core::ptr::addr_of!(_stack_start) as usize;
    let mut p = bottom;
    // SAFETY: reading painted RAM below the stack.
    while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
        p += 4;
    }
    top - p
}

/// `Fpu`'s root against `libm`'s (`Libm`, what `f32` takes) on 2¹⁶ bit patterns spread
/// over every positive `f32` (subnormals, infinity and NaNs among them) and their
/// negatives; prints how many differ (NaNs count as equal whatever their payload), which
/// the host test requires to be 0.
fn sqrt_check() {
    use tendon_core::single::Libm;
    let mut differ = 0u32;
    for k in 0..=0xffffu32 {
        let bits = (k << 15) | (k.wrapping_mul(0x9e37) & 0x7fff);
        for x in [f32::from_bits(bits), -f32::from_bits(bits)] {
            let (a, b) = (Fpu::sqrt(x), Libm::sqrt(x));
            differ += u32::from(a.to_bits() != b.to_bits() && !(a.is_nan() && b.is_nan()));
        }
    }
    hprintln!("sqrt_differ={}", differ);
}

/// A simulator for built-in model `index` with the model's own solver settings.
fn simulator<const N: usize, const E: usize, const J: usize>(
    index: u32,
) -> Result<Simulator<X, N, E, J>, tendon_core::Error> {
    let spec = builtin::spec(index)?;
    let settings = SimulatorSettings::<X> {
        solver: spec.solver.settings(),
        ..SimulatorSettings::default()
    };
    Simulator::from_spec(spec, settings)
}

fn run() -> Result<(), tendon_core::Error> {
    let mut sim: Sim = simulator(builtin::ECRL_TO_TWO_TENDONS)?;
    let units = builtin::spec(builtin::ECRL_TO_TWO_TENDONS)?.units;
    let torque = |t: X| units.to_si(Quantity::Torque, t).get();
    hprintln!("step,time,amplitude_mA,index_angle_rad,activation,muscle_force_N,index_torque_Nm,middle_torque_Nm,iterations (f32 bits in hex)");
    for k in 0..STEPS {
        let (amplitude, pulse_width, frequency, angle) = schedule(k);
        let stim = Stimulation {
            amplitude: X::new(amplitude),
            pulse_width: X::new(pulse_width),
            frequency: X::new(frequency),
        };
        sim.set_stimulation(0, stim)?;
        sim.set_joint_angle(0, X::new(angle))?;
        let o = sim.step(X::new(DT))?;
        let first = |a: &[X]| a.first().copied().unwrap_or_default();
        let second = |a: &[X]| a.get(1).copied().unwrap_or_default();
        hprintln!(
            "{},{:08x},{:08x},{:08x},{:08x},{:08x},{:08x},{:08x},{}",
            k,
            (o.time.seconds() as f32).to_bits(),
            amplitude.to_bits(),
            angle.to_bits(),
            first(&o.activation).get().to_bits(),
            first(&o.solution.force).get().to_bits(),
            torque(first(&o.joint_torque)).to_bits(),
            torque(second(&o.joint_torque)).to_bits(),
            o.solution.iterations
        );
    }
    Ok(())
}

/// The nonlinear PDM (the built-in thesis network with anatomical slack lengths: 6 nodes,
/// 6 elements, 2 joints) in a simulator sized for it, 8 nodes and 8 elements, instead of
/// the C ABI's fixed 16/24/6: what a firmware built for its model pays per posture
/// (`cargo xtask size-report --insns` counts `pdm_step_fitted`; the C firmware's `pdm_step`
/// is the same posture through the C ABI).
type PdmSim = Simulator<X, 8, 8, 2>;

/// One nonlinear PDM posture: Toe1 moved to `toe1` (rad), the equilibrium re-solved warm from
/// the previous posture. Not inlined, for `cargo xtask size-report --insns` (pdm_step_fitted).
#[inline(never)]
#[no_mangle]
fn pdm_step_fitted(sim: &mut PdmSim, toe1: f32) -> Result<f32, tendon_core::Error> {
    sim.set_joint_angle(0, X::new(toe1))?;
    Ok(sim.step(X::new(DT))?.joint_torque[0].get())
}

/// Toe1 from 0° to 30° and back in 1° steps, as the C firmware's PDM sweep; prints the sum
/// of the Toe1 torques (as bits), which the host test compares with the host f32 build.
fn pdm_sweep_fitted() -> Result<(), tendon_core::Error> {
    let mut sim: PdmSim = simulator(builtin::THESIS_PDM)?;
    let mut sum = 0.0f32;
    for k in 0..61u8 {
        let degrees = if k <= 30 { k } else { 60 - k };
        sum += pdm_step_fitted(&mut sim, f32::from(degrees).to_radians())?;
    }
    hprintln!("pdm_fitted_torque_sum_bits={:08x}", sum.to_bits());
    Ok(())
}

/// One posture of the seed's PDM network in thesis mode (F.2.2's two-pass linear solve),
/// not inlined, so that `cargo xtask size-report --insns` (thesis_pdm_posture) counts exactly one posture.
/// Thesis mode is the desktop replica of the appendix code, not part of a control loop: its
/// array indexing keeps Rust's bounds checks, so it is left out of the `panic-never` build,
/// whose proof covers the simulator, solver and muscle.
#[cfg(not(feature = "panic-never"))]
#[inline(never)]
#[no_mangle]
fn thesis_pdm_posture(index: usize, pose: usize, force: f32) -> f32 {
    tendon_core::thesis::posture::<f32>(tendon_core::thesis::ThesisNetwork::Pdm, index, pose, force)
        .map_or(f32::NAN, |f| f.toe1 + f.toe2)
}

/// The 300 postures of a thesis PDM sweep at a fixed muscle force; prints a checksum (as
/// bits: see the top of the file) so that the work cannot be optimised away.
#[cfg(not(feature = "panic-never"))]
fn thesis_sweep() {
    let mut sum = 0.0f32;
    // One loop, so one call site: `cargo xtask size-report --insns` times from the `bl` to its return,
    // and an unrolled pose loop would have made three.
    for k in 0..300 {
        sum += thesis_pdm_posture(k % 100, k / 100, 100.0);
    }
    hprintln!("thesis_pdm_checksum_bits={:08x}", sum.to_bits());
}

#[entry]
fn main() -> ! {
    paint_stack();
    sqrt_check();
    let status = run().and_then(|()| pdm_sweep_fitted());
    #[cfg(not(feature = "panic-never"))]
    thesis_sweep();
    hprintln!("stack_high_water_bytes={}", stack_high_water());
    hprintln!("simulator_state_bytes={}", core::mem::size_of::<Sim>());
    match status {
        Ok(()) => debug::exit(debug::EXIT_SUCCESS),
        Err(e) => {
            hprintln!("error: {}", e.field());
            debug::exit(debug::EXIT_FAILURE)
        }
    }
    loop {}
}

// With `--features panic-never` the image links only if no panic path is left (the
// `panic-never` crate's handler is an undefined symbol); that build is the proof.
#[cfg(feature = "panic-never")]
use panic_never as _;

#[cfg(not(feature = "panic-never"))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    hprintln!("panic");
    debug::exit(debug::EXIT_FAILURE);
    loop {}
}
