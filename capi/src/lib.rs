//! The C ABI over `tendon-core`'s per-timestep simulator, for C/C++ simulators and for
//! Cortex-M stimulator firmware (the same static library, built `no_std` with
//! `--no-default-features --features single`).
//!
//! Caller-owned memory: the caller provides `TENDON_STORAGE_SIZE` bytes aligned to
//! `TENDON_STORAGE_ALIGN` (a static buffer on a microcontroller); nothing allocates. Every
//! function checks its pointers and inputs and returns a `tendon_status`; a refused call
//! changes nothing and leaves a message readable with `tendon_last_message`. No function
//! unwinds into C (hosted builds catch panics; the firmware build has no unwinding).
//! The API is `double` in SI units (m, rad, N, N·m, s; FES amplitude mA, width µs).
//! No physics lives here.
#![cfg_attr(not(feature = "std"), no_std)]
// `as f64` is needed in the `single` (f32) build, where `R` is f32; in the default build it is a no-op.
#![allow(clippy::unnecessary_cast)]
#![allow(non_camel_case_types)]
#![deny(unsafe_op_in_unsafe_fn, missing_docs)]

use core::ffi::c_char;
use core::fmt::Write as _;

use tendon_core::equilibrium::Settings;
use tendon_core::error::{End, Full};
use tendon_core::layout::ValueVisitor;
use tendon_core::muscle::activation::ActivationDynamics;
use tendon_core::muscle::fes::{FesModel, Stimulation};
use tendon_core::network::ElementKind;
use tendon_core::simulator::{FiberDynamics, Simulator, SimulatorSettings, Slot};
use tendon_core::spec::{ModelSpec, Quantity, Units};
use tendon_core::{Error, Real as _};

#[cfg(feature = "single")]
mod fpu;

/// Single precision, its square root the FPU's instruction where there is one.
#[cfg(feature = "single")]
type R = tendon_core::single::Single<fpu::Fpu>;
#[cfg(not(feature = "single"))]
type R = f64;

/// Most nodes a model may have.
#[cfg(not(feature = "small"))]
pub const TENDON_MAX_NODES: usize = 16;
/// Most elements a model may have.
#[cfg(not(feature = "small"))]
pub const TENDON_MAX_ELEMENTS: usize = 24;
/// Most joints a model may have.
#[cfg(not(feature = "small"))]
pub const TENDON_MAX_JOINTS: usize = 6;
/// Most nodes a model may have (the small build: the ECRL transfer and the thesis models).
#[cfg(feature = "small")]
pub const TENDON_MAX_NODES: usize = 8;
/// Most elements a model may have (the small build).
#[cfg(feature = "small")]
pub const TENDON_MAX_ELEMENTS: usize = 8;
/// Most joints a model may have (the small build).
#[cfg(feature = "small")]
pub const TENDON_MAX_JOINTS: usize = 2;

/// Bytes of caller-provided storage for one simulator: exactly the size every init
/// checks for (the double-precision build of the full capacity; define `TENDON_SINGLE`
/// and `TENDON_SMALL` as the library was built, `--features single` and `small`: a
/// mismatch is refused at init, never overrun).
#[cfg(all(not(feature = "single"), not(feature = "small")))]
pub const TENDON_STORAGE_SIZE: usize = 17280;
/// Bytes of caller-provided storage (the single-precision build of the full capacity).
#[cfg(all(feature = "single", not(feature = "small")))]
pub const TENDON_STORAGE_SIZE: usize = 9920;
/// Bytes of caller-provided storage (the double-precision build of the small capacity).
#[cfg(all(not(feature = "single"), feature = "small"))]
pub const TENDON_STORAGE_SIZE: usize = 7232;
/// Bytes of caller-provided storage (the single-precision build of the small capacity: a
/// small MCU's).
#[cfg(all(feature = "single", feature = "small"))]
pub const TENDON_STORAGE_SIZE: usize = 4480;
/// Alignment the storage must have.
pub const TENDON_STORAGE_ALIGN: usize = 8;

type Sim = Simulator<R, TENDON_MAX_NODES, TENDON_MAX_ELEMENTS, TENDON_MAX_JOINTS>;

use tendon_builtin as builtin;

mod ids;
use ids::{Ids, Item};

/// Built-in models (from `models/`): the ECRL transfer to two tendons (a Thelen muscle,
/// SI); the thesis' single, parallel (Y) and PDM networks with anatomical slack lengths (a
/// 100 N load as the muscle); the human ECRL-to-FDP transfer to four fingers, coupled and
/// with a hierarchical PDM (SI; joints index, middle, ring, little).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum tendon_model {
    /// `models/muscle/ecrl_to_two_tendons.toml`: an ECRL transfer to two tendons.
    TENDON_MODEL_ECRL_TO_TWO_TENDONS = 0,
    /// `models/thesis/single_anatomical.toml`: one tendon.
    TENDON_MODEL_THESIS_SINGLE = 1,
    /// `models/thesis/parallel_anatomical.toml`: two tendons coupled (Y).
    TENDON_MODEL_THESIS_PARALLEL = 2,
    /// `models/thesis/pdm_anatomical.toml`: two tendons through a PDM.
    TENDON_MODEL_THESIS_PDM = 3,
    /// `models/human/ecrl_fdp_coupled.toml`: four FDP tendons coupled.
    TENDON_MODEL_HUMAN_COUPLED = 4,
    /// `models/human/ecrl_fdp_pdm.toml`: four FDP tendons through a hierarchical PDM.
    TENDON_MODEL_HUMAN_PDM = 5,
}

// The header's numbers are the built-in table's indices (tendon_builtin::MODELS).
const _: () = assert!(
    tendon_model::TENDON_MODEL_ECRL_TO_TWO_TENDONS as u32 == builtin::ECRL_TO_TWO_TENDONS
        && tendon_model::TENDON_MODEL_THESIS_SINGLE as u32 == builtin::THESIS_SINGLE
        && tendon_model::TENDON_MODEL_THESIS_PARALLEL as u32 == builtin::THESIS_PARALLEL
        && tendon_model::TENDON_MODEL_THESIS_PDM as u32 == builtin::THESIS_PDM
        && tendon_model::TENDON_MODEL_HUMAN_COUPLED as u32 == builtin::HUMAN_COUPLED
        && tendon_model::TENDON_MODEL_HUMAN_PDM as u32 == builtin::HUMAN_PDM
        && builtin::COUNT == 6
);

/// Result of every call. Each failure has its own code; `tendon_status_message` names it
/// and `tendon_last_message` gives the field, value and limit of the last refusal.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum tendon_status {
    /// The call succeeded.
    TENDON_OK = 0,
    /// A pointer argument is NULL.
    TENDON_NULL_POINTER = 1,
    /// The storage is smaller than the library build's `TENDON_STORAGE_SIZE`
    /// (`tendon_build_storage_size()`).
    TENDON_STORAGE_TOO_SMALL = 2,
    /// The storage is not aligned to `TENDON_STORAGE_ALIGN`.
    TENDON_STORAGE_MISALIGNED = 3,
    /// The handle's storage holds no initialised simulator.
    TENDON_NOT_INITIALISED = 4,
    /// A value is NaN or infinite.
    TENDON_NOT_FINITE = 5,
    /// A value is outside its allowed range.
    TENDON_OUT_OF_RANGE = 6,
    /// An index is out of range, or names an element of the wrong kind.
    TENDON_INDEX_OUT_OF_RANGE = 7,
    /// No equilibrium was found; the state is unchanged.
    TENDON_NO_EQUILIBRIUM = 8,
    /// No built-in model has that number.
    TENDON_UNKNOWN_MODEL = 9,
    /// The model is invalid (the message says why).
    TENDON_INVALID_MODEL = 10,
    /// The model file cannot be read or does not parse.
    TENDON_MODEL_FILE = 11,
    /// The model exceeds `TENDON_MAX_NODES`, `_ELEMENTS` or `_JOINTS`.
    TENDON_CAPACITY = 12,
    /// An internal error (a bug: please report it).
    TENDON_INTERNAL = 13,
    /// A buffer is smaller than the call needs (`tendon_state_size()` for a saved state).
    TENDON_BUFFER_TOO_SMALL = 14,
    /// A saved state is not one this simulator can restore (other bytes, another build's
    /// precision or capacity, another model); the simulator is unchanged.
    TENDON_BAD_STATE = 15,
    /// No node, element or joint of the model has that id.
    TENDON_UNKNOWN_ID = 16,
    /// The storage was overwritten since init (its last bytes, a byte only some values
    /// are valid for, a count or index no call produces, or — found by
    /// `tendon_check_constants` and `tendon_reset` — a model constant): initialise it
    /// again. Nothing was changed.
    TENDON_STORAGE_DAMAGED = 17,
    /// The call spent its work budget (`tendon_settings.max_work`) before an equilibrium:
    /// nothing was changed. A larger budget, a shorter step or a smaller input change may
    /// find one.
    TENDON_WORK_SPENT = 18,
    /// A pointer argument's memory lies in the simulator's own storage (an output that
    /// would overwrite it, an input the call would read while writing it): nothing was
    /// changed.
    TENDON_ARGUMENT_IN_STORAGE = 19,
}
use tendon_status::*;

/// Opaque simulator handle (it lives in the caller's storage).
pub struct tendon_simulator {
    _private: [u8; 0],
}

/// Settings fixed at initialisation. `tendon_default_settings` fills the defaults.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct tendon_settings {
    /// 1: fiber length as a state with the force–velocity curve (BDF2 with sub-steps, docs/muscle-and-simulator.md); 0:
    /// isometric fibers at every step. A byte (not a C `bool`, which may not hold other
    /// values): any other value is refused with `TENDON_OUT_OF_RANGE`.
    pub force_velocity: u8,
    /// Thelen 2003 activation time constant (s), 1e-4 to 10.
    pub activation_time_constant: f64,
    /// Thelen 2003 deactivation time constant (s), 1e-4 to 10.
    pub deactivation_time_constant: f64,
    /// FES recruitment threshold pulse charge (nC), from 0 up to (not at) 2e6, the charge
    /// of the largest pulse accepted (200 mA for 10 000 µs), which leaves room for the
    /// saturation above it. The FES defaults are illustrative (Riener 1996 shapes). The
    /// charges, time constants and frequency constant are checked as given, in `double`,
    /// in both builds; the single build also refuses charges its `float` cannot keep in
    /// order (a saturation within rounding of the threshold).
    pub fes_threshold_charge: f64,
    /// FES pulse charge of full recruitment (nC), above the threshold and at most 2e6.
    pub fes_saturation_charge: f64,
    /// FES force–frequency constant (s), 1e-5 to 100.
    pub fes_frequency_constant: f64,
    /// Newton iterations at most per equilibrium, 1 to 10 000. Init solves the model's
    /// initial posture with it: too few (1 for the ECRL model) fail init with
    /// `TENDON_NO_EQUILIBRIUM`.
    pub max_iterations: u32,
    /// Equilibrium solves at most in one `tendon_step` with force–velocity, 1 to 64
    /// (default 16): the fiber sub-steps that keep the muscle force accurate at a
    /// stimulator's 20–50 ms period (docs/muscle-and-simulator.md). Without a work budget
    /// a step's worst case is this many solves (with one, `max_work` bounds it). 1 is one
    /// solve per call: BDF2, or backward Euler where the fiber's
    /// transient would ask for more (within 6e-2 of F_max at 20 ms instead of 4e-3).
    pub max_fiber_substeps: u32,
    /// Units of solver work at most in one call (init, step, refresh, load, reset), all its
    /// solves together: one unit per network evaluation, per tangent factorisation and per
    /// fiber sub-step.
    /// 1 to `UINT32_MAX` (the default: no limit but the solver's own loop bounds). A call
    /// costs at most a fixed part plus this many times the dearest unit, both stated per
    /// model in docs/firmware.md; one that would spend more stops with
    /// `TENDON_WORK_SPENT` and changes nothing. A step spends the budget on accuracy
    /// first: it cuts no more fiber sub-steps than it pays for.
    pub max_work: u32,
}

/// Sizes of the loaded network.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct tendon_counts {
    /// Nodes.
    pub nodes: u32,
    /// Elements.
    pub elements: u32,
    /// Joints.
    pub joints: u32,
}

/// The last equilibrium's solver status.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct tendon_solver_info {
    /// The force balance holds to the solver's tolerance.
    pub converged: bool,
    /// Newton iterations used.
    pub iterations: u32,
    /// Largest out-of-balance force (N).
    pub residual: f64,
    /// Equilibrium solves the last step took (its fiber sub-steps and any finer tries; at
    /// most `tendon_settings.max_fiber_substeps`, and under a work budget also the shorter
    /// tries before them, 1, 2, 4, … sub-steps below the count the step asked: fewer than
    /// three times the setting in all). 1 after init or a refresh.
    pub solves: u32,
    /// Units of work the last call spent (at most `tendon_settings.max_work`): with the
    /// per-unit cost in docs/firmware.md, a bound on its instructions.
    pub work: u32,
}

/// The storage holds a live simulator.
const MAGIC: u32 = 0x7e6d_0a11;
/// The storage holds only the message of an init that failed: [`MAGIC`] with every bit
/// flipped, so that no stray write of fewer than all four bytes turns one into the other
/// (a live simulator read as a failed init, or a failed init's leftovers as alive).
const FAILED: u32 = !MAGIC;
/// Bytes of a message, its NUL included.
const MESSAGE: usize = 256;

/// What a handle points to. `repr(C)` with the magic and the message first: a failed init
/// writes just those two (the simulator's bytes are never formed), and
/// `tendon_last_message` reads them whatever the rest holds.
#[repr(C)]
struct Storage {
    magic: u32,
    message: Message,
    sim: Sim,
    units: Units,
    ids: Ids,
    /// [`shell_checksum`] of the units and ids at init: a stray write into them shows as a
    /// mismatch, never as another model's ids or units.
    shell: u64,
    /// [`MAGIC`] again: an overrun from the memory after the storage (or a storage given
    /// shorter than it was) shows here.
    tail: u32,
}

/// Zeroes the storage's padding: every byte from `p` up to `end` that holds no value —
/// between the storage's fields, in the simulator (as `walk` lists its values:
/// [`Simulator::visit_value_bytes`], or [`Simulator::visit_state_value_bytes`] where only
/// the state was rewritten) and the ids, and after the storage up to `end` — so that
/// every byte a C program may read
/// (a CRC or a `memcmp` of the storage, valgrind) is defined and follows from the calls
/// made, not from what a copy left there.
///
/// # Safety
/// `p` is aligned and writable for `end ≥ size_of::<Storage>()` bytes and holds a whole
/// `Storage` whose restricted bytes are valid (just written, or checked by [`with`]); no
/// reference into it is in use.
unsafe fn zero_padding(p: *mut Storage, end: usize, walk: fn(&mut dyn ValueVisitor)) {
    use core::mem::{offset_of, size_of};
    let mut zero = ZeroGaps {
        base: p as *mut u8,
        cursor: 0,
    };
    // `repr(C)`: the fields in declaration order.
    zero.value(offset_of!(Storage, magic), size_of::<u32>());
    zero.value(offset_of!(Storage, message), size_of::<Message>());
    walk(&mut Within {
        zero: &mut zero,
        base: offset_of!(Storage, sim),
    });
    zero.value(offset_of!(Storage, units), size_of::<Units>());
    Ids::visit_value_bytes(&mut zero, offset_of!(Storage, ids));
    zero.value(offset_of!(Storage, shell), size_of::<u64>());
    zero.value(offset_of!(Storage, tail), size_of::<u32>());
    zero.value(end, 0);
    // Every field is listed above.
    let _complete = |s: &Storage| {
        let Storage {
            magic: _,
            message: _,
            sim: _,
            units: _,
            ids: _,
            shell: _,
            tail: _,
        } = s;
    };
    const { assert!(size_of::<Message>() == MESSAGE + size_of::<u32>()) };
    const { assert!(size_of::<Units>() == size_of::<f64>()) };
}

/// The visitor that zeroes the bytes between the values it is shown (in increasing order).
struct ZeroGaps {
    base: *mut u8,
    /// The end of the last value.
    cursor: usize,
}

impl ValueVisitor for ZeroGaps {
    fn value(&mut self, offset: usize, len: usize) {
        if offset > self.cursor {
            // SAFETY: `[cursor, offset)` lies inside the storage ([`zero_padding`]'s
            // contract: the walk's offsets are the storage's fields, and `end` is within
            // the caller's bytes; [`rezero_slot`]'s: the core's slot inside the
            // simulator) and holds no value: padding, which any bytes may fill.
            unsafe { core::ptr::write_bytes(self.base.add(self.cursor), 0, offset - self.cursor) };
        }
        self.cursor = self.cursor.max(offset + len);
    }
    fn tag(&mut self, offset: usize) -> u8 {
        // SAFETY: an enum's tag inside the storage, initialised and valid
        // ([`zero_padding`]'s contract).
        unsafe { self.base.add(offset).read() }
    }
}

/// [`ZeroGaps`] for a value at `base` in the storage.
struct Within<'z> {
    zero: &'z mut ZeroGaps,
    base: usize,
}

impl ValueVisitor for Within<'_> {
    fn value(&mut self, offset: usize, len: usize) {
        self.zero.value(self.base + offset, len);
    }
    fn tag(&mut self, offset: usize) -> u8 {
        self.zero.tag(self.base + offset)
    }
}

/// [`zero_padding`] of a live storage after a call that wrote whole values into it, over
/// the values `walk` lists.
fn rezero(s: &mut Storage, walk: fn(&mut dyn ValueVisitor)) {
    let p: *mut Storage = s;
    // SAFETY: `p` is the live storage `s` (whose restricted bytes `with` checked and the
    // call kept valid), exclusively borrowed here and not used beside `p`; its own size.
    unsafe { zero_padding(p, core::mem::size_of::<Storage>(), walk) };
}

/// Zeroes the padding of the enum in `slot` of the simulator in `s` ([`Slot`]) after a
/// call that may have switched its variant (a write of a variant may fill the bytes it
/// does not hold with any), so that the storage's bytes keep following from the calls.
fn rezero_slot(s: &mut Storage, slot: Slot) {
    let p: *mut Storage = s;
    let mut zero = ZeroGaps {
        base: p
            .cast::<u8>()
            .wrapping_add(core::mem::offset_of!(Storage, sim)),
        cursor: slot.offset,
    };
    // The walk's offsets lie inside the slot and the slot inside the simulator (the
    // core's contract, `Slot`), so `ZeroGaps` writes only padding of the live storage
    // `s`, exclusively borrowed here and not used beside `p`.
    (slot.walk)(&mut zero, slot.offset);
    zero.value(slot.offset + slot.size, 0);
}

/// [`rezero_slot`] of each muscle's fiber motion, which every step and refresh set (and a
/// refused one puts back).
fn rezero_fiber_motions(s: &mut Storage) {
    if !s.sim.has_muscles() {
        return;
    }
    for e in 0..s.sim.network().elements().len() {
        if s.sim.network().elements()[e].kind() == ElementKind::Muscle {
            rezero_slot(s, Sim::fiber_motion_slot(e));
        }
    }
}

/// FNV-1a (64-bit) of the units and the model's ids (what the storage keeps beside the
/// simulator, which checks its own).
fn shell_checksum(units: &Units, ids: &Ids) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for b in units.length_m.to_bits().to_le_bytes() {
        h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
    }
    ids.checksum(h)
}

// The storage size is the simulator's (on a 64-bit host; a 32-bit target's is a little
// smaller, by its narrower counts and indices), rounded up to 64 bytes.
const _: () = assert!(core::mem::size_of::<Storage>() <= TENDON_STORAGE_SIZE);
#[cfg(target_pointer_width = "64")]
const _: () =
    assert!(TENDON_STORAGE_SIZE - core::mem::size_of::<Storage>() < 64 + TENDON_STORAGE_SIZE / 8);
const _: () = assert!(core::mem::align_of::<Storage>() <= TENDON_STORAGE_ALIGN);

/// The message of the last refused call, sealed with a checksum of its text: a stray write
/// into it then reads as "(the message was overwritten)" in `tendon_last_message`, not as
/// the stray bytes in the middle of a message.
#[repr(C)]
struct Message {
    text: [u8; MESSAGE],
    /// [`text_checksum`] of `text` when it was written.
    check: u32,
}

impl Message {
    /// No message yet: the empty text, sealed.
    fn empty() -> Self {
        let text = [0; MESSAGE];
        Message {
            check: text_checksum(&text).unwrap_or(0),
            text,
        }
    }

    /// Writes `args` and seals it.
    fn set(&mut self, args: core::fmt::Arguments<'_>) {
        set_message(&mut self.text, args);
        self.check = text_checksum(&self.text).unwrap_or(0);
    }

    /// The NUL-terminated text as written, or `None` if any byte of it (or of the checksum)
    /// changed since.
    fn text(&self) -> Option<&[u8; MESSAGE]> {
        (text_checksum(&self.text) == Some(self.check)).then_some(&self.text)
    }
}

/// FNV-1a (32-bit) of `text` up to and with its first NUL; `None` if it has none. Read only
/// where a message is written or handed out, never on a call's path.
fn text_checksum(text: &[u8; MESSAGE]) -> Option<u32> {
    let end = text.iter().position(|&b| b == 0)?;
    Some(text.iter().take(end + 1).fold(0x811c_9dc5u32, |h, &b| {
        (h ^ u32::from(b)).wrapping_mul(0x0100_0193)
    }))
}

/// Writes a message into a fixed buffer, always NUL-terminated; a message too long for it
/// ends in "..." (cut at a character boundary, so the bytes stay UTF-8).
struct MessageWriter<'a> {
    buf: &'a mut [u8; MESSAGE],
    len: usize,
    cut: bool,
}

impl core::fmt::Write for MessageWriter<'_> {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        if self.cut {
            return Ok(());
        }
        // Room for the text, "..." and the NUL; a text too long is cut at the last
        // character boundary that fits. One copy per piece: a refusal's message is part of
        // what a call the work budget stopped costs.
        let room = MESSAGE.saturating_sub(self.len + 4);
        let mut take = s.len().min(room);
        while !s.is_char_boundary(take) {
            take -= 1;
        }
        self.cut = take < s.len();
        if let (Some(to), Some(from)) = (
            self.buf.get_mut(self.len..self.len + take),
            s.as_bytes().get(..take),
        ) {
            to.copy_from_slice(from);
            self.len += take;
        }
        Ok(())
    }
}

fn set_message(buf: &mut [u8; MESSAGE], args: core::fmt::Arguments<'_>) {
    let mut w = MessageWriter {
        buf,
        len: 0,
        cut: false,
    };
    let _ = w.write_fmt(args);
    let (len, cut) = (w.len, w.cut);
    if cut {
        buf[len..len + 3].copy_from_slice(b"...");
    }
    buf[len + if cut { 3 } else { 0 }] = 0;
}

/// Why a call was refused: its status and what the message says.
enum Refusal {
    /// The core refused an input: its error names the field, value and limit.
    Core(Error),
    /// The named pointer argument is NULL.
    Null(&'static str),
    /// A saved state was refused: the core's error says why.
    BadState(Error),
    /// No built-in model has the number: the core's error gives it and the limit.
    UnknownModel(Error),
    /// No item of the list has the id (its first bytes, and how many of them).
    UnknownId(Item, [u8; 64], usize),
    /// The model has no equilibrium at its initial posture (every joint at 0).
    Initial(Error),
    /// A panic was caught: a bug in tendon.
    Internal,
    /// The named `bool` argument holds a byte other than 0 or 1.
    NotABool(&'static str, u8),
    /// The named pointer argument's memory overlaps the simulator's storage.
    InStorage(&'static str),
    /// The named setting, accepted as given, is refused once rounded to the single
    /// build's precision (the core's error on the rounded values).
    Rounded(&'static str, f64, Error),
    /// A model file was refused (hosted builds): the status and the model's message.
    #[cfg(feature = "std")]
    Model(tendon_status, ::tendon_model::ModelError),
}

impl Refusal {
    fn status(&self) -> tendon_status {
        match self {
            Refusal::Core(e) | Refusal::Initial(e) => status_of(e),
            Refusal::Null(_) => TENDON_NULL_POINTER,
            Refusal::BadState(_) => TENDON_BAD_STATE,
            Refusal::UnknownModel(_) => TENDON_UNKNOWN_MODEL,
            Refusal::UnknownId(..) => TENDON_UNKNOWN_ID,
            Refusal::Internal => TENDON_INTERNAL,
            Refusal::NotABool(..) | Refusal::Rounded(..) => TENDON_OUT_OF_RANGE,
            Refusal::InStorage(_) => TENDON_ARGUMENT_IN_STORAGE,
            #[cfg(feature = "std")]
            Refusal::Model(status, _) => *status,
        }
    }

    fn write(&self, buf: &mut Message) {
        match self {
            Refusal::Core(e) | Refusal::UnknownModel(e) => buf.set(format_args!("{e}")),
            Refusal::BadState(e) => buf.set(format_args!("the state is refused: {e}")),
            Refusal::Internal => buf.set(format_args!("{}", text(TENDON_INTERNAL))),
            Refusal::Rounded(field, given, e) => buf.set(format_args!(
                "{field} = {} in single precision: {e}",
                Full(*given)
            )),
            Refusal::Initial(e) => buf.set(format_args!(
                "at the model's initial posture (every joint at 0): {e}"
            )),
            Refusal::UnknownId(item, id, len) => {
                let id = core::str::from_utf8(&id[..*len]).unwrap_or("(not UTF-8)");
                let what = item.name();
                buf.set(format_args!(
                    "{what} id \"{id}\" names no {what} of the model"
                ))
            }
            Refusal::Null(field) => buf.set(format_args!("{field} is NULL")),
            Refusal::InStorage(field) => buf.set(format_args!(
                "{field} points into the simulator's own storage (the call would write or read the simulator through it)"
            )),
            Refusal::NotABool(field, v) => {
                buf.set(format_args!("{field} = {v} is not a bool (0 or 1)"))
            }
            #[cfg(feature = "std")]
            Refusal::Model(_, e) => {
                // A long path would crowd out the reason: its end is what tells files apart.
                let mut file = e.file.as_str();
                let mut cut = "";
                while file.len() > 60 {
                    cut = "...";
                    let next = file.char_indices().nth(1).map_or(file.len(), |(i, _)| i);
                    file = &file[next..];
                }
                match e.line {
                    0 => buf.set(format_args!("{cut}{file}: {}", e.message)),
                    line => buf.set(format_args!("{cut}{file}:{line}: {}", e.message)),
                }
            }
        }
    }
}

impl From<Error> for Refusal {
    fn from(e: Error) -> Self {
        Refusal::Core(e)
    }
}

/// `Ok` if `p` is not NULL and its `len` bytes lie outside the storage `[start, start +
/// size)`, else the refusal naming `field`. A call writing an output into its own storage
/// would change the simulator it is working on (and a reference to it would alias the
/// output: undefined behaviour in Rust), and one reading an input from there would read
/// what it writes; a C program that passes such a pointer has its buffers mixed up.
fn outside<P>(
    p: *const P,
    len: usize,
    (start, size): (usize, usize),
    field: &'static str,
) -> Result<(), Refusal> {
    non_null(p, field)?;
    let (from, to) = (p as usize, (p as usize).saturating_add(len.max(1)));
    if from < start.saturating_add(size) && start < to {
        Err(Refusal::InStorage(field))
    } else {
        Ok(())
    }
}

/// [`outside`] for one value of `P` beside the storage `s` (every call's outputs).
fn beside<P>(s: &Storage, p: *const P, field: &'static str) -> Result<(), Refusal> {
    outside(p, core::mem::size_of::<P>(), span(s), field)
}

/// The storage's address and size (the `TENDON_STORAGE_SIZE` bytes an init was given at
/// least: the simulator and the bytes after it up to that size).
fn span(s: &Storage) -> (usize, usize) {
    (s as *const Storage as usize, TENDON_STORAGE_SIZE)
}

/// `Ok` if `p` is not NULL, else the refusal naming `field`.
fn non_null<P>(p: *const P, field: &'static str) -> Result<(), Refusal> {
    if p.is_null() {
        Err(Refusal::Null(field))
    } else {
        Ok(())
    }
}

fn status_of(e: &Error) -> tendon_status {
    match e {
        Error::NotFinite { .. } => TENDON_NOT_FINITE,
        Error::OutOfRange { .. } | Error::OutOfInterval { .. } => TENDON_OUT_OF_RANGE,
        Error::IndexOutOfRange { .. } | Error::NotAMuscle { .. } | Error::WrongNode { .. } => {
            TENDON_INDEX_OUT_OF_RANGE
        }
        Error::NotConverged { .. }
        | Error::StrutInverted { .. }
        | Error::MuscleWithoutEquilibrium { .. } => TENDON_NO_EQUILIBRIUM,
        Error::WorkSpent { .. } => TENDON_WORK_SPENT,
        Error::CapacityExceeded { .. } => TENDON_CAPACITY,
        Error::BufferTooSmall { .. } => TENDON_BUFFER_TOO_SMALL,
        Error::StateMismatch { .. } => TENDON_BAD_STATE,
        Error::Damaged { .. } => TENDON_STORAGE_DAMAGED,
        Error::TooFewPoints { .. }
        | Error::NotIncreasing { .. }
        | Error::ZeroLengthElement { .. }
        | Error::JointAgainstTendon { .. }
        | Error::CollinearTriangle { .. }
        | Error::LinearMuscle => TENDON_INVALID_MODEL,
    }
}

/// Runs `f` on the initialised storage behind `sim` behind the panic barrier; a refusal is
/// recorded as the message. The one wrapper of every call on a handle.
///
/// # Safety
/// `sim` is NULL or points to storage that was passed to an init function and is alive.
unsafe fn with(
    sim: *mut tendon_simulator,
    f: impl FnOnce(&mut Storage) -> Result<(), Refusal>,
) -> tendon_status {
    if sim.is_null() {
        return TENDON_NULL_POINTER;
    }
    if !aligned(sim as usize) {
        return TENDON_STORAGE_MISALIGNED;
    }
    let p = sim as *mut Storage;
    // SAFETY: non-null and aligned (checked above), and by the contract the caller's live
    // storage of at least `size_of::<Storage>()` bytes (the init functions checked its
    // size); the magic, the first field, is read through a raw pointer, so no reference to
    // storage that holds no simulator (raw bytes, a failed init) is formed.
    if unsafe { core::ptr::addr_of!((*p).magic).read() } != MAGIC {
        return TENDON_NOT_INITIALISED;
    }
    // The bytes only some values are valid for (bools, enum tags) are checked where they
    // lie before the storage is read as a simulator: a stray write of another value there
    // would make that read undefined (a crash, or a wrong branch taken).
    if let Err(e) = restricted_bytes(p) {
        // SAFETY: as above; only the message field is formed, and any bytes are a message.
        let message = unsafe { &mut *core::ptr::addr_of_mut!((*p).message) };
        Refusal::Core(e).write(message);
        return TENDON_STORAGE_DAMAGED;
    }
    // SAFETY: as above, the magic says a successful init wrote a whole `Storage`, and every
    // byte with restricted values holds a valid one (checked above).
    let s = unsafe { &mut *p };
    // The guard against stray writes from the rest of the program: the storage's ends and
    // the simulator's counts and indices (not its numbers, which any value may be).
    let damage = if s.tail != MAGIC {
        Some(Error::Damaged {
            field: "the storage's last bytes",
        })
    } else {
        s.sim.check_integrity().err()
    };
    if let Some(e) = damage {
        Refusal::Core(e).write(&mut s.message);
        return TENDON_STORAGE_DAMAGED;
    }
    let refused = guard(|| f(&mut *s).err(), || Some(Refusal::Internal));
    match refused {
        None => TENDON_OK,
        Some(refusal) => {
            // A refusal is rare, so it can afford the full check: a call that fails on a
            // stray write into a constant or a number (a NaN time refused as out of range, a
            // NaN position as no equilibrium) reports the damage, not the failure it led to.
            // A refused call changed nothing, so this checks the state the call found. Not
            // a call its work budget stopped: that is a tight budget's expected answer, and
            // its cost is what the budget bounds (`tendon_check_constants` checks on demand).
            let spent = matches!(refusal, Refusal::Core(Error::WorkSpent { .. }));
            if let Err(e) = if spent { Ok(()) } else { full_check(s) } {
                Refusal::Core(e).write(&mut s.message);
                return TENDON_STORAGE_DAMAGED;
            }
            refusal.write(&mut s.message);
            refusal.status()
        }
    }
}

/// The full check behind a refusal, out of line: one copy for every entry point, as
/// [`restricted_bytes`].
#[inline(never)]
fn full_check(s: &Storage) -> Result<(), Error> {
    guard(|| s.sim.check_constants(), || Ok(()))?;
    ids_sound(s)
}

/// `Err(Error::Damaged)` if the model's units or ids changed since init.
fn ids_sound(s: &Storage) -> Result<(), Error> {
    if shell_checksum(&s.units, &s.ids) == s.shell {
        Ok(())
    } else {
        Err(Error::Damaged {
            field: "the model's units or ids (their checksum differs from the one at init)",
        })
    }
}

/// The check of the simulator's restricted bytes in the storage at `p`, out of line: one
/// copy for every entry point (inlined into each, it cost 45 KB of firmware flash).
#[inline(never)]
fn restricted_bytes(p: *const Storage) -> Result<(), Error> {
    Sim::check_bytes(|i| simulator_byte(p, i))
}

/// Byte `i` of the simulator in the storage at `p`: `i` is an offset the core lists, inside
/// the simulator (`Simulator::check_bytes`'s contract, which
/// `core-nostd/tests/restricted_bytes.rs` asserts for every offset in both precisions).
#[inline(always)]
fn simulator_byte(p: *const Storage, i: usize) -> u8 {
    let at = core::mem::offset_of!(Storage, sim) + i;
    // SAFETY: `p` is the non-null, aligned handle of live storage of at least
    // `size_of::<Storage>()` bytes (checked by `with` and by init), and `at` lies inside
    // its simulator (the contract above); the bytes the core visits are fields, all
    // written by init, and any initialised byte is a valid `u8`.
    unsafe { (p as *const u8).add(at).read() }
}

/// The panic barrier: `f()`, or `on_panic()` if it panics (hosted builds; the firmware
/// build has no unwinding). No panic is expected: every input is validated.
#[cfg(feature = "std")]
fn guard<T>(f: impl FnOnce() -> T, on_panic: impl FnOnce() -> T) -> T {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).unwrap_or_else(|_| on_panic())
}
#[cfg(not(feature = "std"))]
fn guard<T>(f: impl FnOnce() -> T, _on_panic: impl FnOnce() -> T) -> T {
    f()
}

/// A static, NUL-terminated description of `status` ("unknown status" for a number that is
/// no `tendon_status`). Takes an `int`, not the enum: a C caller may pass any value, and an
/// enum outside its variants is undefined behaviour on the Rust side.
#[no_mangle]
pub extern "C" fn tendon_status_message(status: core::ffi::c_int) -> *const c_char {
    let text = STATUSES
        .iter()
        .find(|s| **s as core::ffi::c_int == status)
        .map_or(&b"unknown status\0"[..], |s| status_text(*s));
    text.as_ptr() as *const c_char
}

// Every status is in the list (they are numbered 0, 1, … in order).
const _: () = assert!(STATUSES.len() == TENDON_ARGUMENT_IN_STORAGE as usize + 1);

/// Every status, for `tendon_status_message`'s lookup.
const STATUSES: [tendon_status; 20] = [
    TENDON_OK,
    TENDON_NULL_POINTER,
    TENDON_STORAGE_TOO_SMALL,
    TENDON_STORAGE_MISALIGNED,
    TENDON_NOT_INITIALISED,
    TENDON_NOT_FINITE,
    TENDON_OUT_OF_RANGE,
    TENDON_INDEX_OUT_OF_RANGE,
    TENDON_NO_EQUILIBRIUM,
    TENDON_UNKNOWN_MODEL,
    TENDON_INVALID_MODEL,
    TENDON_MODEL_FILE,
    TENDON_CAPACITY,
    TENDON_INTERNAL,
    TENDON_BUFFER_TOO_SMALL,
    TENDON_BAD_STATE,
    TENDON_UNKNOWN_ID,
    TENDON_STORAGE_DAMAGED,
    TENDON_WORK_SPENT,
    TENDON_ARGUMENT_IN_STORAGE,
];

/// `status`'s description, without its NUL (the text before it is ASCII).
fn text(status: tendon_status) -> &'static str {
    status_text(status)
        .split_last()
        .map_or("", |(_, text)| core::str::from_utf8(text).unwrap_or(""))
}

/// The one list of status descriptions, each NUL-terminated for C.
fn status_text(status: tendon_status) -> &'static [u8] {
    match status {
        TENDON_OK => b"ok\0",
        TENDON_NULL_POINTER => b"a pointer argument is NULL\0",
        TENDON_STORAGE_TOO_SMALL => {
            b"the storage is smaller than the library's TENDON_STORAGE_SIZE (tendon_build_storage_size(); do TENDON_SINGLE and TENDON_SMALL match its build?)\0"
        }
        TENDON_STORAGE_MISALIGNED => b"the storage is not aligned to TENDON_STORAGE_ALIGN\0",
        TENDON_NOT_INITIALISED => {
            b"the simulator was not initialised (call tendon_init_builtin or tendon_init_file)\0"
        }
        TENDON_NOT_FINITE => b"a value is NaN or infinite\0",
        TENDON_OUT_OF_RANGE => b"a value is outside its allowed range\0",
        TENDON_INDEX_OUT_OF_RANGE => {
            b"an index (joint, element, node) is out of range or of the wrong kind\0"
        }
        TENDON_NO_EQUILIBRIUM => {
            b"no equilibrium: the state is unchanged; try a smaller step or other inputs\0"
        }
        TENDON_UNKNOWN_MODEL => b"unknown built-in model\0",
        TENDON_INVALID_MODEL => b"the model is invalid\0",
        TENDON_MODEL_FILE => b"the model file cannot be read or does not parse\0",
        TENDON_CAPACITY => {
            b"the model exceeds the library's capacity (TENDON_MAX_NODES/ELEMENTS/JOINTS)\0"
        }
        TENDON_INTERNAL => {
            b"internal error: a bug in tendon, not in the call (re-initialise the simulator)\0"
        }
        TENDON_BUFFER_TOO_SMALL => b"the buffer is smaller than the call needs\0",
        TENDON_BAD_STATE => {
            b"the saved state does not belong to this simulator (precision, capacity or model)\0"
        }
        TENDON_UNKNOWN_ID => b"no node, element or joint of the model has that id\0",
        TENDON_STORAGE_DAMAGED => {
            b"the storage was overwritten since init: initialise the simulator again\0"
        }
        TENDON_WORK_SPENT => {
            b"the call spent its work budget (settings.max_work) before an equilibrium: the state is unchanged\0"
        }
        TENDON_ARGUMENT_IN_STORAGE => {
            b"a pointer argument points into the simulator's own storage: nothing was changed\0"
        }
    }
}

/// The message of the last refused call on `sim` (field, value and limit; it stays until
/// another call is refused), or "" if none;
/// after a failed init, why it failed. Valid until the next call on `sim`. NULL if `sim`
/// is NULL, misaligned or storage no init was called on. A message a stray write changed
/// since it was written (it is sealed with a checksum) reads "(the message was
/// overwritten)".
///
/// # Safety
/// `sim` is NULL or a handle whose storage is still alive.
#[no_mangle]
pub unsafe extern "C" fn tendon_last_message(sim: *const tendon_simulator) -> *const c_char {
    if sim.is_null() || !aligned(sim as usize) {
        return core::ptr::null();
    }
    // SAFETY: non-null and aligned (checked above), live by the contract.
    let p = sim as *const Storage;
    // SAFETY: as above; only the magic and the message (the `repr(C)` storage's first
    // fields, written by every init) are read, through raw field pointers: after a failed
    // init the rest is not a simulator.
    unsafe {
        let magic = core::ptr::addr_of!((*p).magic).read();
        if magic != MAGIC && magic != FAILED {
            return core::ptr::null();
        }
        // A message with a byte changed since it was written (its checksum differs, or no
        // NUL is left) is not handed to C.
        match (*core::ptr::addr_of!((*p).message)).text() {
            Some(text) => text.as_ptr() as *const c_char,
            None => c"(the message was overwritten)".as_ptr(),
        }
    }
}

/// Fills `out` with the default settings.
///
/// # Safety
/// `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn tendon_default_settings(out: *mut tendon_settings) -> tendon_status {
    if out.is_null() {
        return TENDON_NULL_POINTER;
    }
    // SAFETY: non-null (checked above) and writable by the contract.
    unsafe { *out = defaults() };
    TENDON_OK
}

/// The default settings as the C struct.
fn defaults() -> tendon_settings {
    let d = SimulatorSettings::<f64>::default();
    tendon_settings {
        force_velocity: (d.fiber_dynamics == FiberDynamics::ForceVelocity) as u8,
        activation_time_constant: d.activation.activation_time_constant,
        deactivation_time_constant: d.activation.deactivation_time_constant,
        fes_threshold_charge: d.fes.threshold_charge,
        fes_saturation_charge: d.fes.saturation_charge,
        fes_frequency_constant: d.fes.frequency_constant,
        max_iterations: d.solver.max_iterations as u32,
        max_fiber_substeps: d.fiber_substeps.max_count,
        max_work: d.solver.max_work,
    }
}

/// The C settings in the core's terms. The activation and FES values are checked by the
/// core as the caller gave them, in f64, before they are rounded to the build's precision:
/// both builds refuse the same values with the same message (a value beyond f32's range is
/// refused by its field's limits, and one an ulp outside a limit is not rounded onto it).
/// The core checks the rest when the simulator is built.
fn to_settings(s: &tendon_settings, solver: Settings<R>) -> Result<SimulatorSettings<R>, Refusal> {
    let activation = ActivationDynamics::<f64> {
        activation_time_constant: s.activation_time_constant,
        deactivation_time_constant: s.deactivation_time_constant,
        ..ActivationDynamics::default()
    };
    let fes = FesModel::<f64> {
        threshold_charge: s.fes_threshold_charge,
        saturation_charge: s.fes_saturation_charge,
        frequency_constant: s.fes_frequency_constant,
    };
    activation
        .validate()
        .and_then(|()| fes.validate())
        .map_err(built)?;
    // The charges must stay apart in the build's precision too: a saturation within f32's
    // rounding of its threshold, or a threshold that rounds onto the most charge, is
    // refused saying so (in the double build nothing changes here).
    let narrowed = fes.in_precision::<R>();
    if let Err(e) = narrowed.validate() {
        let given = match e.field() {
            "threshold_charge" => s.fes_threshold_charge,
            "saturation_charge" => s.fes_saturation_charge,
            _ => s.fes_frequency_constant,
        };
        let e = c_named(e);
        return Err(Refusal::Rounded(e.field(), given, e));
    }
    let fiber_dynamics = match s.force_velocity {
        1 => FiberDynamics::ForceVelocity,
        0 => FiberDynamics::Quasistatic,
        v => return Err(Refusal::NotABool("settings.force_velocity", v)),
    };
    let mut out = SimulatorSettings::<R> {
        solver,
        activation: activation.in_precision(),
        fes: narrowed,
        fiber_dynamics,
        ..SimulatorSettings::default()
    };
    out.solver.max_iterations = s.max_iterations as usize;
    out.fiber_substeps.max_count = s.max_fiber_substeps;
    out.solver.max_work = s.max_work;
    Ok(out)
}

/// Whether an address is aligned for [`Storage`].
fn aligned(address: usize) -> bool {
    address % core::mem::align_of::<Storage>() == 0
}

/// The one path of every init: checks the storage, runs `make` (the simulator and its
/// units, or why not) behind the panic barrier and moves its result into `storage`. After
/// the storage checks pass, `*out` (when `out` is not NULL) is the handle whether or not
/// the init succeeds: on failure the storage holds only the message, which
/// `tendon_last_message` returns, and every other call answers `TENDON_NOT_INITIALISED`.
///
/// # Safety
/// `storage` is NULL or writable for `size` bytes; `out` is NULL or writable; `make` reads
/// only memory its caller vouches for.
unsafe fn init(
    storage: *mut core::ffi::c_void,
    size: usize,
    out: *mut *mut tendon_simulator,
    make: impl FnOnce((usize, usize)) -> Result<(Sim, Units, Ids), Refusal>,
) -> tendon_status {
    // Before these hold there is nowhere to write a message: the status says it all.
    if storage.is_null() {
        return TENDON_NULL_POINTER;
    }
    if size < TENDON_STORAGE_SIZE {
        return TENDON_STORAGE_TOO_SMALL;
    }
    if !aligned(storage as usize) {
        return TENDON_STORAGE_MISALIGNED;
    }
    let p = storage as *mut Storage;
    let span = (storage as usize, size);
    // Where the handle goes: not NULL, and not in the storage it would point to.
    let handle = outside(
        out,
        core::mem::size_of::<*mut tendon_simulator>(),
        span,
        "out (the handle's address)",
    );
    let handle_ok = handle.is_ok();
    let made = guard(
        || handle.and_then(|()| make(span)),
        || Err(Refusal::Internal),
    );
    match made {
        Ok((sim, units, ids)) => {
            let live = Storage {
                magic: MAGIC,
                message: Message::empty(),
                sim,
                shell: shell_checksum(&units, &ids),
                units,
                ids,
                tail: MAGIC,
            };
            // SAFETY: `p` is non-null, aligned and large enough (checked above) and
            // writable by the contract; `write` neither reads nor drops the old bytes;
            // `out` is non-null (checked by `make`'s guard) and writable by the contract.
            unsafe {
                core::ptr::write(p, live);
                *out = p as *mut tendon_simulator;
            }
            // SAFETY: `p` holds the whole storage just written and is writable for
            // `TENDON_STORAGE_SIZE` bytes (checked above); no reference into it exists.
            unsafe { zero_padding(p, TENDON_STORAGE_SIZE, Sim::visit_value_bytes) };
            TENDON_OK
        }
        Err(refusal) => {
            // SAFETY: as above; only the magic and the message (the first fields of the
            // `repr(C)` storage) are read and written, through raw field pointers, so no
            // reference to the rest (which may hold any bytes) is formed. A live
            // simulator there stays as it was (a refused call changes nothing): only its
            // message becomes the init's reason.
            // Telling a live simulator from other bytes means reading the magic, which in
            // memory never written is undefined (valgrind reports that one read; the docs
            // say to zero such memory first). Elsewhere the message is written whole, so
            // none of its bytes stays undefined.
            unsafe {
                let magic = core::ptr::addr_of_mut!((*p).magic);
                let message = core::ptr::addr_of_mut!((*p).message);
                if magic.read() != MAGIC {
                    magic.write(FAILED);
                    message.write(Message::empty());
                }
                refusal.write(&mut *message);
                if handle_ok {
                    *out = p as *mut tendon_simulator;
                }
            }
            refusal.status()
        }
    }
}

/// Builds `spec` ([`ModelSpec::build`]: the one path from a model to a network) into a
/// simulator with `settings` (NULL: the defaults; refused in the init's `storage`, which
/// the init overwrites), kept with the model's `ids`.
///
/// # Safety
/// `settings` is NULL or readable.
unsafe fn from_spec(
    spec: &ModelSpec<'_>,
    ids: Ids,
    settings: *const tendon_settings,
    storage: (usize, usize),
) -> Result<(Sim, Units, Ids), Refusal> {
    let s = if settings.is_null() {
        defaults()
    } else {
        outside(
            settings,
            core::mem::size_of::<tendon_settings>(),
            storage,
            "settings",
        )?;
        // SAFETY: non-null, and readable by the contract; every field's type takes any
        // bytes (`force_velocity` is a byte, checked by `to_settings`).
        unsafe { *settings }
    };
    let sim = Sim::from_spec(spec, to_settings(&s, spec.solver.settings())?).map_err(built)?;
    Ok((sim, spec.units, ids))
}

/// A setting's name as the C caller set it (`tendon_settings`' field), from the core's.
fn c_name(field: &'static str) -> &'static str {
    match field {
        "solver.max_iterations" => "settings.max_iterations",
        "activation_time_constant" => "settings.activation_time_constant",
        "deactivation_time_constant" => "settings.deactivation_time_constant",
        "threshold_charge" => "settings.fes_threshold_charge",
        "saturation_charge" => "settings.fes_saturation_charge",
        "frequency_constant" => "settings.fes_frequency_constant",
        "max_fiber_substeps" => "settings.max_fiber_substeps",
        "solver.max_work" => "settings.max_work",
        other => other,
    }
}

/// Why the simulator was not built, for C: no equilibrium at the initial posture says so,
/// and a setting is named as the C caller set it (`tendon_settings`' field).
fn built(e: Error) -> Refusal {
    match e {
        Error::NotConverged { .. }
        | Error::WorkSpent { .. }
        | Error::StrutInverted { .. }
        | Error::MuscleWithoutEquilibrium { .. } => Refusal::Initial(e),
        other => Refusal::Core(c_named(other)),
    }
}

/// A settings error with its fields named as the C caller set them ([`c_name`]).
fn c_named(e: Error) -> Error {
    let named = |e: End| End {
        of: e.of.map(c_name),
        ..e
    };
    match e {
        Error::NotFinite {
            field,
            index,
            value,
        } => Error::NotFinite {
            field: c_name(field),
            index,
            value,
        },
        Error::OutOfRange {
            field,
            value,
            min,
            max,
        } => Error::OutOfRange {
            field: c_name(field),
            value,
            min,
            max,
        },
        Error::OutOfInterval {
            field,
            value,
            low,
            high,
        } => Error::OutOfInterval {
            field: c_name(field),
            value,
            low: named(low),
            high: named(high),
        },
        other => other,
    }
}

/// Initialises a simulator for built-in `model` in `storage` (`size` bytes, at least
/// `TENDON_STORAGE_SIZE`, aligned to `TENDON_STORAGE_ALIGN`); `settings` may be NULL for
/// the defaults. The initial state is the model's equilibrium with every joint at 0 and
/// every muscle at its model-file activation (`TENDON_NO_EQUILIBRIUM` if the solver finds
/// none within `max_iterations`, twice: from the drawn state, then by load increments).
/// A successful init writes every one of the storage's `TENDON_STORAGE_SIZE` bytes, its
/// padding as zeros: each byte is then defined and follows from the calls made (a CRC or
/// a `memcmp` of the storage is meaningful, and valgrind finds no byte uninitialised).
///
/// `*out` is the handle (it points into `storage`) on success, and also on any failure
/// after the storage itself passed its checks (not NULL, large enough, aligned): then
/// `tendon_last_message(*out)` says why, and every other call on it answers
/// `TENDON_NOT_INITIALISED` — unless the storage held a live simulator, which a refused
/// init leaves as it was (only its message is the refusal's).
///
/// # Safety
/// `storage` is NULL or writable for `size` bytes and outlives the handle; `settings` is
/// NULL or readable; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn tendon_init_builtin(
    storage: *mut core::ffi::c_void,
    size: usize,
    model: u32,
    settings: *const tendon_settings,
    out: *mut *mut tendon_simulator,
) -> tendon_status {
    let make = |storage| {
        let spec = builtin::spec(model).map_err(Refusal::UnknownModel)?;
        let ids = Ids::builtin(model);
        // SAFETY: `settings` by the contract.
        unsafe { from_spec(spec, ids, settings, storage) }
    };
    // SAFETY: the contract above, passed on.
    unsafe { init(storage, size, out, make) }
}

/// Hosted builds: initialises a simulator from a model file (TOML, `models/README.md`),
/// as `tendon_init_builtin` does: a file that cannot be read or is no model file is
/// `TENDON_MODEL_FILE`, an invalid model `TENDON_INVALID_MODEL`, one beyond the capacity
/// `TENDON_CAPACITY`, each with the file, line and field in `tendon_last_message(*out)`.
///
/// # Safety
/// As [`tendon_init_builtin`]; `path` is NULL or a NUL-terminated string.
#[cfg(feature = "std")]
#[no_mangle]
pub unsafe extern "C" fn tendon_init_file(
    storage: *mut core::ffi::c_void,
    size: usize,
    path: *const c_char,
    settings: *const tendon_settings,
    out: *mut *mut tendon_simulator,
) -> tendon_status {
    let make = |storage| {
        non_null(path, "path")?;
        // SAFETY: non-null (checked above) and NUL-terminated by the contract.
        let path = unsafe { std::ffi::CStr::from_ptr(path) };
        // A path in the storage would be overwritten by the message that names it.
        outside(
            path.as_ptr(),
            path.to_bytes_with_nul().len(),
            storage,
            "path",
        )?;
        let path = path.to_string_lossy();
        let model = ::tendon_model::Model::from_file(
            std::path::Path::new(path.as_ref()),
            TENDON_MAX_NODES,
            TENDON_MAX_ELEMENTS,
        )
        .map_err(|e| {
            use ::tendon_model::Problem;
            let status = match e.problem {
                Problem::File => TENDON_MODEL_FILE,
                Problem::Invalid => TENDON_INVALID_MODEL,
                Problem::Capacity => TENDON_CAPACITY,
            };
            Refusal::Model(status, e)
        })?;
        // The C ABI's own capacities, named with the file as the model's are.
        let beyond = |message: String| {
            let e = ::tendon_model::ModelError {
                file: path.to_string(),
                line: 0,
                message,
                problem: ::tendon_model::Problem::Capacity,
            };
            Refusal::Model(TENDON_CAPACITY, e)
        };
        if model.joints.len() > TENDON_MAX_JOINTS {
            return Err(beyond(format!(
                "joint: {} joints exceed the compiled capacity of {TENDON_MAX_JOINTS}",
                model.joints.len()
            )));
        }
        let ids = Ids::copied(&model.ids).map_err(|needed| {
            beyond(format!(
                "ids: {needed} bytes of text (each id with its NUL) exceed the {} the C ABI keeps",
                ids::POOL
            ))
        })?;
        // SAFETY: `settings` by the contract.
        unsafe { from_spec(&model.spec(), ids, settings, storage) }
    };
    // SAFETY: the contract above, passed on.
    unsafe { init(storage, size, out, make) }
}

/// Counts of nodes, elements and joints.
///
/// # Safety
/// `sim` is NULL or a handle from `tendon_init_builtin` or `tendon_init_file` whose storage
/// is still alive and not in use by another thread; every output pointer is NULL or
/// writable.
#[no_mangle]
pub unsafe extern "C" fn tendon_get_counts(
    sim: *mut tendon_simulator,
    out: *mut tendon_counts,
) -> tendon_status {
    // SAFETY: the contract above; `with` checks `sim` for NULL, alignment and
    // initialisation before it is dereferenced.
    unsafe {
        with(sim, |s| {
            beside(s, out, "out")?;
            *out = tendon_counts {
                nodes: s.sim.network().nodes().len() as u32,
                elements: s.sim.network().elements().len() as u32,
                joints: s.sim.joint_count() as u32,
            };
            Ok(())
        })
    }
}

/// `x` in the build's precision: the one place a C `double` becomes the core's number, for
/// the core to check. In the `single` build a finite value beyond f32's range becomes the
/// largest f32 of its sign (not ∞, which the core would call not finite): every input's
/// range refuses it, and [`as_given`] shows the caller's value in that refusal. NaN and ∞
/// pass on to the core, which refuses them naming the field.
fn narrow(x: f64) -> R {
    let max = R::MAX_FINITE.to_f64();
    // One compare (in software where the FPU has floats only), after the bit test.
    if x.is_finite() && x.abs() > max {
        R::from_f64(max.copysign(x))
    } else {
        R::from_f64(x)
    }
}

/// The core's refusal of inputs narrowed from the C values `given` ([`narrow`]), each field
/// by the start of its name, with the value the caller passed: the `single` build's core
/// saw it rounded to f32, or clamped to f32's range.
fn as_given<const K: usize>(e: Error, given: [(&'static str, f64); K]) -> Refusal {
    match e {
        Error::OutOfRange {
            field,
            value,
            min,
            max,
        } => {
            let caller = given.iter().find(|(f, _)| field.starts_with(f));
            Refusal::Core(Error::OutOfRange {
                field,
                value: caller.map_or(value, |&(_, x)| x),
                min,
                max,
            })
        }
        other => Refusal::Core(other),
    }
}

/// Sets joint `joint` to `angle` rad (flexion positive), −π…π. Applies from the next step
/// (and to `tendon_refresh`).
///
/// # Safety
/// `sim` is NULL or a handle from `tendon_init_builtin` or `tendon_init_file` whose storage
/// is still alive and not in use by another thread; every output pointer is NULL or
/// writable.
#[no_mangle]
pub unsafe extern "C" fn tendon_set_joint_angle(
    sim: *mut tendon_simulator,
    joint: u32,
    angle: f64,
) -> tendon_status {
    // SAFETY: the contract above; `with` checks `sim` for NULL, alignment and
    // initialisation before it is dereferenced.
    unsafe {
        with(sim, |s| {
            // The range is the core's (`simulator::MAX_JOINT_ANGLE`).
            s.sim
                .set_joint_angle(joint as usize, narrow(angle))
                .map_err(|e| as_given(e, [("joint angle (rad)", angle)]))
        })
    }
}

/// Sets the work budget of every call from now on (`units` ≥ 1; init took
/// `tendon_settings.max_work`): a step, refresh, load or reset that would spend more stops with
/// `TENDON_WORK_SPENT` and changes nothing. An input like a joint angle, not part of the
/// model: a state saved under one budget loads under another, and a result reached within
/// the budget is the same whatever the budget. A stimulator can give each period what its
/// schedule leaves (docs/firmware.md: a call's instructions per unit).
///
/// # Safety
/// `sim` is NULL or a handle from `tendon_init_builtin` or `tendon_init_file` whose storage
/// is still alive and not in use by another thread.
#[no_mangle]
pub unsafe extern "C" fn tendon_set_max_work(
    sim: *mut tendon_simulator,
    units: u32,
) -> tendon_status {
    // SAFETY: the contract above; `with` checks `sim` for NULL, alignment and
    // initialisation before it is dereferenced.
    unsafe {
        with(sim, |s| {
            s.sim.set_max_work(units).map_err(|e| match e {
                Error::OutOfRange {
                    value, min, max, ..
                } => Refusal::Core(Error::OutOfRange {
                    field: "max_work (units)",
                    value,
                    min,
                    max,
                }),
                other => Refusal::from(other),
            })
        })
    }
}

/// The work budget of every call (`tendon_set_max_work`, or `tendon_settings.max_work`
/// from init) into `out`. A stray write can change it to any other valid budget
/// (0 is refused as damage): a firmware that cannot rule that out sets it each period.
///
/// # Safety
/// `sim` is NULL or a handle from `tendon_init_builtin` or `tendon_init_file` whose storage
/// is still alive and not in use by another thread; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn tendon_get_max_work(
    sim: *mut tendon_simulator,
    out: *mut u32,
) -> tendon_status {
    // SAFETY: the contract above; `with` checks `sim` for NULL, alignment and
    // initialisation before it is dereferenced.
    unsafe {
        with(sim, |s| {
            beside(s, out, "out")?;
            // SAFETY: `out` is not NULL (checked above) and by the contract writable.
            *out = s.sim.settings().solver.max_work;
            Ok(())
        })
    }
}

/// Moves a held node that no joint places to (`x`, `y`) m, at most ten times the network's
/// drawn extent (its bounding box's larger side) from where the model draws it along
/// either axis; the refusal's message gives the allowed interval in metres.
///
/// # Safety
/// `sim` is NULL or a handle from `tendon_init_builtin` or `tendon_init_file` whose storage
/// is still alive and not in use by another thread; every output pointer is NULL or
/// writable.
#[no_mangle]
pub unsafe extern "C" fn tendon_set_endpoint_position(
    sim: *mut tendon_simulator,
    node: u32,
    x: f64,
    y: f64,
) -> tendon_status {
    // SAFETY: the contract above; `with` checks `sim` for NULL, alignment and
    // initialisation before it is dereferenced.
    unsafe {
        with(sim, |s| {
            let length = |v: R| s.units.from_si(Quantity::Length, v);
            // The core states its limits in model units; the message gives them in metres.
            let si = |v: f64| s.units.to_si(Quantity::Length, R::from_f64(v)).to_f64();
            s.sim
                .set_endpoint_position(node as usize, length(narrow(x)), length(narrow(y)))
                .map_err(|e| match e {
                    Error::OutOfRange {
                        field,
                        value,
                        min,
                        max,
                    } => Error::OutOfRange {
                        field,
                        value: si(value),
                        min: si(min),
                        max: si(max),
                    },
                    other => other,
                })
                .map_err(|e| as_given(e, [("endpoint x", x), ("endpoint y", y)]))
        })
    }
}

/// Drives muscle element `element` with excitation `u` (0…1).
///
/// # Safety
/// `sim` is NULL or a handle from `tendon_init_builtin` or `tendon_init_file` whose storage
/// is still alive and not in use by another thread; every output pointer is NULL or
/// writable.
#[no_mangle]
pub unsafe extern "C" fn tendon_set_excitation(
    sim: *mut tendon_simulator,
    element: u32,
    u: f64,
) -> tendon_status {
    // SAFETY: the contract above; `with` checks `sim` for NULL, alignment and
    // initialisation before it is dereferenced.
    unsafe {
        with(sim, |s| {
            s.sim
                .set_excitation(element as usize, narrow(u))
                .map_err(|e| as_given(e, [("excitation", u)]))?;
            rezero_slot(s, Sim::drive_slot(element as usize));
            Ok(())
        })
    }
}

/// Drives muscle element `element` by FES: pulse amplitude (mA, 0 to 200), pulse width
/// (µs, 0 to 10 000, and at most the period between pulses: width × frequency ≤ 10⁶),
/// frequency (Hz, 0 to 1000).
///
/// # Safety
/// `sim` is NULL or a handle from `tendon_init_builtin` or `tendon_init_file` whose storage
/// is still alive and not in use by another thread; every output pointer is NULL or
/// writable.
#[no_mangle]
pub unsafe extern "C" fn tendon_set_stimulation(
    sim: *mut tendon_simulator,
    element: u32,
    amplitude_ma: f64,
    pulse_width_us: f64,
    frequency_hz: f64,
) -> tendon_status {
    // SAFETY: the contract above; `with` checks `sim` for NULL, alignment and
    // initialisation before it is dereferenced.
    unsafe {
        with(sim, |s| {
            let stimulation = Stimulation {
                amplitude: narrow(amplitude_ma),
                pulse_width: narrow(pulse_width_us),
                frequency: narrow(frequency_hz),
            };
            s.sim
                .set_stimulation(element as usize, stimulation)
                .map_err(|e| {
                    as_given(
                        e,
                        [
                            ("stimulation.amplitude", amplitude_ma),
                            ("stimulation.pulse_width", pulse_width_us),
                            ("stimulation.frequency", frequency_hz),
                        ],
                    )
                })?;
            rezero_slot(s, Sim::drive_slot(element as usize));
            Ok(())
        })
    }
}

/// Advances `dt` seconds (1e-9 to 1000, and time at most 1e9 s): activations exactly, then
/// the equilibrium. On `TENDON_NO_EQUILIBRIUM` the state is as before the call.
///
/// # Safety
/// `sim` is NULL or a handle from `tendon_init_builtin` or `tendon_init_file` whose storage
/// is still alive and not in use by another thread; every output pointer is NULL or
/// writable.
#[no_mangle]
pub unsafe extern "C" fn tendon_step(sim: *mut tendon_simulator, dt: f64) -> tendon_status {
    // SAFETY: the contract above; `with` checks `sim` for NULL, alignment and
    // initialisation before it is dereferenced.
    unsafe {
        with(sim, |s| {
            let stepped = s.sim.step(narrow(dt)).map(|_| ());
            rezero_fiber_motions(s);
            stepped.map_err(|e| as_given(e, [("dt (s)", dt)]))
        })
    }
}

/// Re-solves the outputs for inputs changed since the last step, without advancing time:
/// the instant response, each muscle keeping its activation and fiber velocity (its
/// force–velocity factor frozen) while its fiber length settles. It depends on the state
/// and the inputs only, not on the last step's size; with unchanged inputs it gives the
/// last step's outputs again, to the solver's tolerance (it solves again). The
/// next `tendon_step` starts from the state the last step left,
/// whether or not a refresh came between. Before the first step it sets the initial state.
///
/// # Safety
/// `sim` is NULL or a handle from `tendon_init_builtin` or `tendon_init_file` whose storage
/// is still alive and not in use by another thread; every output pointer is NULL or
/// writable.
#[no_mangle]
pub unsafe extern "C" fn tendon_refresh(sim: *mut tendon_simulator) -> tendon_status {
    // SAFETY: the contract above; `with` checks `sim` for NULL, alignment and
    // initialisation before it is dereferenced.
    unsafe {
        with(sim, |s| {
            let refreshed = s.sim.refresh().map(|_| ());
            rezero_fiber_motions(s);
            refreshed.map_err(Refusal::from)
        })
    }
}

/// Back to the initial state: time 0, joints at 0 and held nodes where the model draws
/// them, the initial activations with excitations equal to them, the initial equilibrium.
///
/// # Safety
/// `sim` is NULL or a handle from `tendon_init_builtin` or `tendon_init_file` whose storage
/// is still alive and not in use by another thread; every output pointer is NULL or
/// writable.
#[no_mangle]
pub unsafe extern "C" fn tendon_reset(sim: *mut tendon_simulator) -> tendon_status {
    // SAFETY: the contract above; `with` checks `sim` for NULL, alignment and
    // initialisation before it is dereferenced.
    unsafe {
        with(sim, |s| {
            s.sim.reset().map_err(Refusal::from)?;
            // A reset writes a whole new simulator, with whatever padding its copy left.
            rezero(s, Sim::visit_value_bytes);
            Ok(())
        })
    }
}

/// The full check: every constant of the model — node layout and loads, element ends,
/// slack lengths and law constants, joints, settings, units and ids — against its checksum
/// at init, then every number of the state against its range (finite; activations within
/// 0…1, joint angles within ±π, time within 0…1e9 s, …): `TENDON_STORAGE_DAMAGED` if a
/// stray write changed one. Every call already checks what would make it crash (counts,
/// indices, the magic), and a refused or failed call runs this before it reports; a
/// changed constant or number would otherwise give wrong answers. A full pass over the
/// state (about 10 900 Cortex-M4F instructions for the built-in ECRL model, `cargo xtask
/// size-report --insns`), so call it as often as the safety case asks (each control
/// period, or in idle time), not before every call.
///
/// # Safety
/// `sim` is NULL or a handle from `tendon_init_builtin` or `tendon_init_file` whose storage
/// is still alive and not in use by another thread.
#[no_mangle]
pub unsafe extern "C" fn tendon_check_constants(sim: *mut tendon_simulator) -> tendon_status {
    // SAFETY: the contract above; `with` checks `sim` for NULL, alignment and
    // initialisation before it is dereferenced.
    unsafe { with(sim, |s| Ok(full_check(s)?)) }
}

/// Writes one output, computed by `f`, to `out`.
///
/// # Safety
/// As [`with`]; `out` is NULL or writable.
unsafe fn output(
    sim: *mut tendon_simulator,
    out: *mut f64,
    f: impl FnOnce(&Storage) -> Result<f64, Error>,
) -> tendon_status {
    let write = |s: &mut Storage| {
        beside(s, out, "out")?;
        // SAFETY: non-null (checked above) and writable by the contract.
        unsafe { *out = f(s)? };
        Ok(())
    };
    // SAFETY: the contract above, passed on.
    unsafe { with(sim, write) }
}

/// `e` as the index of a muscle element, or why it is not one.
fn muscle_index(s: &Storage, e: u32) -> Result<usize, Error> {
    let e = element_index(s, e)?;
    if s.sim.is_muscle(e) {
        Ok(e)
    } else {
        Err(Error::NotAMuscle { element: e })
    }
}

fn element_index(s: &Storage, e: u32) -> Result<usize, Error> {
    let n = s.sim.network().elements().len();
    if (e as usize) < n {
        Ok(e as usize)
    } else {
        Err(Error::IndexOutOfRange {
            field: "element",
            index: e as usize,
            limit: n,
        })
    }
}

/// Simulation time (s).
///
/// # Safety
/// `sim` is NULL or a handle from `tendon_init_builtin` or `tendon_init_file` whose storage
/// is still alive and not in use by another thread; every output pointer is NULL or
/// writable.
#[no_mangle]
pub unsafe extern "C" fn tendon_get_time(
    sim: *mut tendon_simulator,
    out: *mut f64,
) -> tendon_status {
    // SAFETY: the contract above; `with` checks `sim` for NULL, alignment and
    // initialisation before it is dereferenced.
    unsafe { output(sim, out, |s| Ok(s.sim.outputs().time.seconds())) }
}

/// Torque of joint `joint` (N·m), positive in the joint's own action: an extension torque
/// for an extensor joint (the thesis' chicken toes), a flexion torque for a flexor (the
/// human FDP models); a taut tendon gives a positive torque either way while it pulls its
/// node back against the joint's line of motion, as at the drawn posture (the thesis PDM's
/// toes within 100° of it; the ECRL and human models at every angle: models/README.md).
///
/// # Safety
/// `sim` is NULL or a handle from `tendon_init_builtin` or `tendon_init_file` whose storage
/// is still alive and not in use by another thread; every output pointer is NULL or
/// writable.
#[no_mangle]
pub unsafe extern "C" fn tendon_get_joint_torque(
    sim: *mut tendon_simulator,
    joint: u32,
    out: *mut f64,
) -> tendon_status {
    // SAFETY: the contract above; `with` checks `sim` for NULL, alignment and
    // initialisation before it is dereferenced.
    unsafe {
        output(sim, out, |s| {
            let n = s.sim.joint_count();
            if (joint as usize) >= n {
                return Err(Error::IndexOutOfRange {
                    field: "joint",
                    index: joint as usize,
                    limit: n,
                });
            }
            let torque = s.sim.outputs().joint_torque[joint as usize];
            Ok(s.units.to_si(Quantity::Torque, torque).to_f64())
        })
    }
}

/// Axial force of element `element` (N, tension positive).
///
/// # Safety
/// `sim` is NULL or a handle from `tendon_init_builtin` or `tendon_init_file` whose storage
/// is still alive and not in use by another thread; every output pointer is NULL or
/// writable.
#[no_mangle]
pub unsafe extern "C" fn tendon_get_element_force(
    sim: *mut tendon_simulator,
    element: u32,
    out: *mut f64,
) -> tendon_status {
    // SAFETY: the contract above; `with` checks `sim` for NULL, alignment and
    // initialisation before it is dereferenced.
    unsafe {
        output(sim, out, |s| {
            Ok(s.sim.outputs().solution.force[element_index(s, element)?].to_f64())
        })
    }
}

/// Whether element `element` is slack (a tendon carrying nothing).
///
/// # Safety
/// `sim` is NULL or a handle from `tendon_init_builtin` or `tendon_init_file` whose storage
/// is still alive and not in use by another thread; every output pointer is NULL or
/// writable.
#[no_mangle]
pub unsafe extern "C" fn tendon_get_element_slack(
    sim: *mut tendon_simulator,
    element: u32,
    out: *mut bool,
) -> tendon_status {
    // SAFETY: the contract above; `with` checks `sim` for NULL, alignment and
    // initialisation before it is dereferenced.
    unsafe {
        with(sim, |s| {
            beside(s, out, "out")?;
            let e = element_index(s, element).map_err(Refusal::from)?;
            *out = s.sim.outputs().solution.slack[e]
                && s.sim.network().elements()[e].kind() == ElementKind::Tendon;
            Ok(())
        })
    }
}

/// Fiber length of muscle element `element` (m).
///
/// # Safety
/// `sim` is NULL or a handle from `tendon_init_builtin` or `tendon_init_file` whose storage
/// is still alive and not in use by another thread; every output pointer is NULL or
/// writable.
#[no_mangle]
pub unsafe extern "C" fn tendon_get_fiber_length(
    sim: *mut tendon_simulator,
    element: u32,
    out: *mut f64,
) -> tendon_status {
    // SAFETY: the contract above; `with` checks `sim` for NULL, alignment and
    // initialisation before it is dereferenced.
    unsafe {
        output(sim, out, |s| {
            let e = muscle_index(s, element)?;
            let length = s.sim.outputs().solution.fiber_length[e];
            Ok(s.units.to_si(Quantity::Length, length).to_f64())
        })
    }
}

/// Activation of muscle element `element`.
///
/// # Safety
/// `sim` is NULL or a handle from `tendon_init_builtin` or `tendon_init_file` whose storage
/// is still alive and not in use by another thread; every output pointer is NULL or
/// writable.
#[no_mangle]
pub unsafe extern "C" fn tendon_get_activation(
    sim: *mut tendon_simulator,
    element: u32,
    out: *mut f64,
) -> tendon_status {
    // SAFETY: the contract above; `with` checks `sim` for NULL, alignment and
    // initialisation before it is dereferenced.
    unsafe {
        output(sim, out, |s| {
            let e = muscle_index(s, element)?;
            Ok(s.sim.outputs().activation[e].to_f64())
        })
    }
}

/// Force the network applies to held node `node` (N): what a force sensor there reads.
///
/// # Safety
/// `sim` is NULL or a handle from `tendon_init_builtin` or `tendon_init_file` whose storage
/// is still alive and not in use by another thread; every output pointer is NULL or
/// writable.
#[no_mangle]
pub unsafe extern "C" fn tendon_get_endpoint_force(
    sim: *mut tendon_simulator,
    node: u32,
    fx: *mut f64,
    fy: *mut f64,
) -> tendon_status {
    // SAFETY: the contract above; `with` checks `sim` for NULL, alignment and
    // initialisation before it is dereferenced.
    unsafe {
        with(sim, |s| {
            beside(s, fx, "fx")?;
            beside(s, fy, "fy")?;
            let f = s.sim.endpoint_force(node as usize).map_err(Refusal::from)?;
            *fx = f[0].to_f64();
            *fy = f[1].to_f64();
            Ok(())
        })
    }
}

/// The last equilibrium's iterations, residual and convergence; `TENDON_STORAGE_DAMAGED`
/// if a stray write made any of the outputs impossible (the counts included).
///
/// # Safety
/// `sim` is NULL or a handle from `tendon_init_builtin` or `tendon_init_file` whose storage
/// is still alive and not in use by another thread; every output pointer is NULL or
/// writable.
#[no_mangle]
pub unsafe extern "C" fn tendon_get_solver_info(
    sim: *mut tendon_simulator,
    out: *mut tendon_solver_info,
) -> tendon_status {
    // SAFETY: the contract above; `with` checks `sim` for NULL, alignment and
    // initialisation before it is dereferenced.
    unsafe {
        with(sim, |s| {
            beside(s, out, "out")?;
            // Counts are handed out as read: an impossible one is refused as damage.
            s.sim.check_output_numbers()?;
            let sol = &s.sim.outputs().solution;
            *out = tendon_solver_info {
                converged: sol.converged,
                iterations: sol.iterations as u32,
                residual: sol.residual.to_f64(),
                solves: s.sim.outputs().solves,
                work: s.sim.outputs().work,
            };
            Ok(())
        })
    }
}

/// The index of the item of `item`'s list with id `id` (a NUL-terminated string) into `out`.
///
/// # Safety
/// As [`with`]; `id` is NULL or NUL-terminated; `out` is NULL or writable.
unsafe fn find(
    sim: *mut tendon_simulator,
    item: Item,
    id: *const c_char,
    out: *mut u32,
) -> tendon_status {
    let find = |s: &mut Storage| {
        non_null(id, "id")?;
        beside(s, out, "index")?;
        // An id the library handed out lies in the storage (a model file's ids are kept
        // there): it is read through the storage's own reference, as the rest of the call
        // reads the storage; any other id through its own pointer.
        let (start, size) = span(s);
        let at = id as usize;
        let id = if (start..start.saturating_add(size)).contains(&at) {
            (s as *const Storage as *const u8).wrapping_add(at - start) as *const c_char
        } else {
            id
        };
        // SAFETY: non-null (checked above) and NUL-terminated by the contract; inside the
        // storage, a pointer derived from it to bytes of it.
        let text = unsafe { core::ffi::CStr::from_ptr(id) }.to_bytes();
        ids_sound(s)?;
        match s.ids.find(item, text) {
            Some(i) => {
                // SAFETY: non-null (checked above) and writable by the contract.
                unsafe { *out = i as u32 };
                Ok(())
            }
            None => {
                // The message quotes the id's first bytes, cut at a character boundary.
                let mut shown = [0u8; 64];
                let mut len = text.len().min(shown.len());
                while len > 0 && core::str::from_utf8(&text[..len]).is_err() {
                    len -= 1;
                }
                shown[..len].copy_from_slice(&text[..len]);
                // An id whose first bytes are no UTF-8 at all is not quoted as "".
                if len == 0 && !text.is_empty() {
                    let placeholder = b"(not UTF-8)";
                    shown[..placeholder.len()].copy_from_slice(placeholder);
                    len = placeholder.len();
                }
                Err(Refusal::UnknownId(item, shown, len))
            }
        }
    };
    // SAFETY: the contract above, passed on.
    unsafe { with(sim, find) }
}

/// The id of item `index` of `item`'s list into `out`: a NUL-terminated string that stays
/// valid while the storage holds this simulator.
///
/// # Safety
/// As [`with`]; `out` is NULL or writable.
unsafe fn id_of(
    sim: *mut tendon_simulator,
    item: Item,
    index: u32,
    out: *mut *const c_char,
) -> tendon_status {
    let id = |s: &mut Storage| {
        beside(s, out, "id")?;
        ids_sound(s)?;
        let limit = match item {
            Item::Node => s.sim.network().nodes().len(),
            Item::Element => s.sim.network().elements().len(),
            Item::Joint => s.sim.joint_count(),
        };
        let text = s
            .ids
            .id(item, index as usize)
            .ok_or(Error::IndexOutOfRange {
                field: item.name(),
                index: index as usize,
                limit,
            })?;
        // SAFETY: non-null (checked above) and writable by the contract.
        unsafe { *out = text.as_ptr() as *const c_char };
        Ok(())
    };
    // SAFETY: the contract above, passed on.
    unsafe { with(sim, id) }
}

/// The index of the node whose id (as the model file writes it: `3`, `"toe1"` without the
/// quotes) is `id`; `TENDON_UNKNOWN_ID` if none.
///
/// # Safety
/// `sim` as for every call on a handle; `id` is NULL or NUL-terminated; `index` is NULL or
/// writable.
#[no_mangle]
pub unsafe extern "C" fn tendon_find_node(
    sim: *mut tendon_simulator,
    id: *const c_char,
    index: *mut u32,
) -> tendon_status {
    // SAFETY: the contract above, passed on.
    unsafe { find(sim, Item::Node, id, index) }
}

/// The index of the element whose id is `id` (e.g. `"ecrl"`); `TENDON_UNKNOWN_ID` if none.
///
/// # Safety
/// As [`tendon_find_node`].
#[no_mangle]
pub unsafe extern "C" fn tendon_find_element(
    sim: *mut tendon_simulator,
    id: *const c_char,
    index: *mut u32,
) -> tendon_status {
    // SAFETY: the contract above, passed on.
    unsafe { find(sim, Item::Element, id, index) }
}

/// The index of the joint whose id is `id`; `TENDON_UNKNOWN_ID` if none.
///
/// # Safety
/// As [`tendon_find_node`].
#[no_mangle]
pub unsafe extern "C" fn tendon_find_joint(
    sim: *mut tendon_simulator,
    id: *const c_char,
    index: *mut u32,
) -> tendon_status {
    // SAFETY: the contract above, passed on.
    unsafe { find(sim, Item::Joint, id, index) }
}

/// The id of node `node` (NUL-terminated, valid while the storage holds this simulator).
///
/// # Safety
/// `sim` as for every call on a handle; `id` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn tendon_get_node_id(
    sim: *mut tendon_simulator,
    node: u32,
    id: *mut *const c_char,
) -> tendon_status {
    // SAFETY: the contract above, passed on.
    unsafe { id_of(sim, Item::Node, node, id) }
}

/// The id of element `element` (NUL-terminated, valid while the storage holds this
/// simulator).
///
/// # Safety
/// As [`tendon_get_node_id`].
#[no_mangle]
pub unsafe extern "C" fn tendon_get_element_id(
    sim: *mut tendon_simulator,
    element: u32,
    id: *mut *const c_char,
) -> tendon_status {
    // SAFETY: the contract above, passed on.
    unsafe { id_of(sim, Item::Element, element, id) }
}

/// The id of joint `joint` (NUL-terminated, valid while the storage holds this simulator).
///
/// # Safety
/// As [`tendon_get_node_id`].
#[no_mangle]
pub unsafe extern "C" fn tendon_get_joint_id(
    sim: *mut tendon_simulator,
    joint: u32,
    id: *mut *const c_char,
) -> tendon_status {
    // SAFETY: the contract above, passed on.
    unsafe { id_of(sim, Item::Joint, joint, id) }
}

/// What an element is.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum tendon_element_kind {
    /// A tendon: tension only, slack below its slack length.
    TENDON_ELEMENT_TENDON = 0,
    /// A strut (the PDM implant): tension and compression.
    TENDON_ELEMENT_STRUT = 1,
    /// A muscle: its excitation and stimulation can be set, its activation and fiber
    /// length read.
    TENDON_ELEMENT_MUSCLE = 2,
}

/// What element `element` is, into `kind`.
///
/// # Safety
/// `sim` as for every call on a handle; `kind` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn tendon_get_element_kind(
    sim: *mut tendon_simulator,
    element: u32,
    kind: *mut tendon_element_kind,
) -> tendon_status {
    let get = |s: &mut Storage| {
        beside(s, kind, "kind")?;
        let e = element_index(s, element)?;
        let k = match s.sim.network().elements().get(e).map(|e| e.kind()) {
            Some(ElementKind::Strut) => tendon_element_kind::TENDON_ELEMENT_STRUT,
            Some(ElementKind::Muscle) => tendon_element_kind::TENDON_ELEMENT_MUSCLE,
            _ => tendon_element_kind::TENDON_ELEMENT_TENDON,
        };
        // SAFETY: non-null (checked above) and writable by the contract.
        unsafe { *kind = k };
        Ok(())
    };
    // SAFETY: the contract above, passed on.
    unsafe { with(sim, get) }
}

/// Bytes of a saved state in this build (the simulator's versioned snapshot: a 16-byte
/// header naming the format, the precision and the capacities, then the state).
#[no_mangle]
pub extern "C" fn tendon_state_size() -> usize {
    Sim::SNAPSHOT_LEN
}

/// Saves the simulator's whole state (time, posture, drives, activations, fiber states,
/// equilibrium, the predictor's path) into `out` (`size` bytes, at least
/// `tendon_state_size()`); `*written` is the number of bytes (with
/// `TENDON_BUFFER_TOO_SMALL`: the number needed). `tendon_load_state` on a
/// simulator of the same model and build restores it — the outputs as they are now (a
/// refresh's, if one came after the last step) and any inputs set since the last step,
/// pending — and stepping on from there gives the same outputs, bit for bit, as stepping
/// on from here. Every byte is written, and
/// the bytes are a function of the state alone: the same state (reached by the same calls,
/// or loaded) saves the same bytes, so a CRC of them checks a state. The storage's bytes
/// are all defined too, but follow from the calls made, not from the state alone (its
/// spare output buffer holds the step before's).
///
/// # Safety
/// `sim` as for every call on a handle; `out` is NULL or writable for `size` bytes;
/// `written` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn tendon_save_state(
    sim: *mut tendon_simulator,
    out: *mut u8,
    size: usize,
    written: *mut usize,
) -> tendon_status {
    let save = |s: &mut Storage| {
        outside(out, size, span(s), "out")?;
        beside(s, written, "written")?;
        if size < Sim::SNAPSHOT_LEN {
            // SAFETY: non-null (checked above) and writable by the contract.
            unsafe { *written = Sim::SNAPSHOT_LEN };
            let e = Error::BufferTooSmall {
                field: "state buffer (bytes)",
                needed: Sim::SNAPSHOT_LEN,
                given: size,
            };
            return Err(Refusal::Core(e));
        }
        // SAFETY: non-null and writable for `size` bytes (the contract above).
        let bytes = unsafe { core::slice::from_raw_parts_mut(out, size) };
        let n = s.sim.snapshot(bytes).map_err(Refusal::from)?;
        // SAFETY: non-null (checked above) and writable by the contract.
        unsafe { *written = n };
        Ok(())
    };
    // SAFETY: the contract above; `with` checks `sim` before it is dereferenced.
    unsafe { with(sim, save) }
}

/// Restores a state `tendon_save_state` wrote (`size` bytes; bytes after the state's
/// `tendon_state_size()` are not read). A state of another model (network, joints or
/// settings), precision or capacity, fewer bytes than the state, or damaged bytes, is
/// refused with `TENDON_BAD_STATE` and the simulator is unchanged.
///
/// # Safety
/// `sim` as for every call on a handle; `bytes` is NULL or readable for `size` bytes.
#[no_mangle]
pub unsafe extern "C" fn tendon_load_state(
    sim: *mut tendon_simulator,
    bytes: *const u8,
    size: usize,
) -> tendon_status {
    let load = |s: &mut Storage| {
        // Only the state's bytes are read (and checked against the storage).
        let read = size.min(Sim::SNAPSHOT_LEN);
        outside(bytes, read, span(s), "bytes")?;
        // SAFETY: non-null and readable for `size` ≥ `read` bytes (the contract above),
        // none of them in the storage (checked above).
        let data = unsafe { core::slice::from_raw_parts(bytes, read) };
        s.sim.restore(data).map_err(Refusal::BadState)?;
        // A load writes whole values into the state (a fiber motion of another variant
        // among them), with whatever padding their copies held; it leaves the constants.
        rezero(s, Sim::visit_state_value_bytes);
        Ok(())
    };
    // SAFETY: the contract above; `with` checks `sim` before it is dereferenced.
    unsafe { with(sim, load) }
}

/// Bytes of the storage the simulator uses in this build (at most the build's
/// `TENDON_STORAGE_SIZE`, which is what every init checks for:
/// `tendon_build_storage_size()`).
#[no_mangle]
pub extern "C" fn tendon_storage_size() -> usize {
    core::mem::size_of::<Storage>()
}

/// The library build's `TENDON_STORAGE_SIZE`: the bytes every init checks for. Compare it
/// with the header's `TENDON_STORAGE_SIZE` at start-up: they differ when the C program's
/// `TENDON_SINGLE` and `TENDON_SMALL` do not match the library's build.
#[no_mangle]
pub extern "C" fn tendon_build_storage_size() -> usize {
    TENDON_STORAGE_SIZE
}

#[cfg(test)]
mod tests {
    use super::{set_message, MESSAGE};

    #[test]
    fn a_message_too_long_for_its_buffer_ends_in_an_ellipsis_at_a_character_boundary() {
        let mut buf = [0xffu8; MESSAGE];
        let text = "ü".repeat(200); // 400 bytes
        set_message(&mut buf, format_args!("{text}"));
        let end = buf.iter().position(|&b| b == 0);
        let shown = end.and_then(|end| core::str::from_utf8(&buf[..end]).ok());
        // Room for the NUL and "...": 252 bytes, 126 two-byte characters.
        assert_eq!(shown, Some(format!("{}...", "ü".repeat(126)).as_str()));
        set_message(&mut buf, format_args!("short"));
        assert_eq!(&buf[..6], b"short\0");
        // Exactly the room there is: no ellipsis.
        let fits = "a".repeat(MESSAGE - 4);
        set_message(&mut buf, format_args!("{fits}"));
        assert_eq!(&buf[..MESSAGE - 3], format!("{fits}\0").as_bytes());
    }
}

#[cfg(all(not(feature = "std"), not(test)))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    // The firmware build has no unwinding: a panic (none is expected; every input is
    // validated) stops here rather than returning garbage.
    loop {
        core::hint::spin_loop();
    }
}
