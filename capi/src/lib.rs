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
use tendon_core::muscle::fes::Stimulation;
use tendon_core::network::ElementKind;
use tendon_core::simulator::{FiberDynamics, Simulator, SimulatorSettings};
use tendon_core::spec::{ModelSpec, Quantity, Units};
use tendon_core::Error;

#[cfg(feature = "single")]
type R = f32;
#[cfg(not(feature = "single"))]
type R = f64;

/// Most nodes a model may have.
pub const TENDON_MAX_NODES: usize = 16;
/// Most elements a model may have.
pub const TENDON_MAX_ELEMENTS: usize = 24;
/// Most joints a model may have.
pub const TENDON_MAX_JOINTS: usize = 6;
/// Bytes of caller-provided storage for one simulator (enough for either precision).
pub const TENDON_STORAGE_SIZE: usize = 16384;
/// Alignment the storage must have.
pub const TENDON_STORAGE_ALIGN: usize = 8;

type Sim = Simulator<R, TENDON_MAX_NODES, TENDON_MAX_ELEMENTS, TENDON_MAX_JOINTS>;

use tendon_builtin as builtin;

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
    /// The storage is smaller than `TENDON_STORAGE_SIZE`.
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
    /// Fiber length as a state with the force–velocity curve (backward Euler); false:
    /// isometric fibers at every step.
    pub force_velocity: bool,
    /// Thelen 2003 activation time constant (s).
    pub activation_time_constant: f64,
    /// Thelen 2003 deactivation time constant (s).
    pub deactivation_time_constant: f64,
    /// FES recruitment threshold pulse charge (nC). The FES defaults are illustrative
    /// (Riener 1996 shapes).
    pub fes_threshold_charge: f64,
    /// FES pulse charge of full recruitment (nC).
    pub fes_saturation_charge: f64,
    /// FES force–frequency constant (s).
    pub fes_frequency_constant: f64,
    /// Newton iterations at most per equilibrium.
    pub max_iterations: u32,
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
}

const MAGIC: u32 = 0x7e6d_0a11;
const MESSAGE: usize = 160;

struct Storage {
    magic: u32,
    sim: Sim,
    units: Units,
    message: [u8; MESSAGE],
}

const _: () = assert!(core::mem::size_of::<Storage>() <= TENDON_STORAGE_SIZE);
const _: () = assert!(core::mem::align_of::<Storage>() <= TENDON_STORAGE_ALIGN);

/// Writes a message into a fixed buffer, truncating, always NUL-terminated.
struct MessageWriter<'a> {
    buf: &'a mut [u8; MESSAGE],
    len: usize,
}

impl core::fmt::Write for MessageWriter<'_> {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        for b in s.bytes() {
            if self.len + 1 < MESSAGE {
                self.buf[self.len] = b;
                self.len += 1;
            }
        }
        self.buf[self.len] = 0;
        Ok(())
    }
}

fn set_message(buf: &mut [u8; MESSAGE], args: core::fmt::Arguments<'_>) {
    buf[0] = 0;
    let mut w = MessageWriter { buf, len: 0 };
    let _ = w.write_fmt(args);
}

fn status_of(e: &Error) -> tendon_status {
    match e {
        Error::NotFinite { .. } => TENDON_NOT_FINITE,
        Error::OutOfRange { .. } => TENDON_OUT_OF_RANGE,
        Error::IndexOutOfRange { .. } | Error::NotAMuscle { .. } => TENDON_INDEX_OUT_OF_RANGE,
        Error::NotConverged { .. } | Error::StrutInverted { .. } => TENDON_NO_EQUILIBRIUM,
        Error::CapacityExceeded { .. } => TENDON_CAPACITY,
        _ => TENDON_INVALID_MODEL,
    }
}

/// Runs `f` on the initialised storage behind `sim` behind the panic barrier; a refusal is
/// recorded as the message. The one wrapper of every call on a handle.
///
/// # Safety
/// `sim` is NULL or points to storage that was passed to an init function and is alive.
unsafe fn with(
    sim: *mut tendon_simulator,
    f: impl FnOnce(&mut Storage) -> Result<(), (tendon_status, Option<Error>)>,
) -> tendon_status {
    if sim.is_null() {
        return TENDON_NULL_POINTER;
    }
    if !aligned(sim as usize) {
        return TENDON_STORAGE_MISALIGNED;
    }
    // SAFETY: non-null and aligned (checked above), and by the contract the caller's live
    // storage of at least `size_of::<Storage>()` bytes (the init functions checked its size);
    // the magic tells an initialised one from raw bytes.
    let s = unsafe { &mut *(sim as *mut Storage) };
    if s.magic != MAGIC {
        return TENDON_NOT_INITIALISED;
    }
    guard(move || match f(s) {
        Ok(()) => TENDON_OK,
        Err((status, err)) => {
            match err {
                Some(e) => set_message(&mut s.message, format_args!("{e}")),
                None => set_message(&mut s.message, format_args!("{}", message_of(status))),
            }
            status
        }
    })
}

#[cfg(feature = "std")]
fn guard(f: impl FnOnce() -> tendon_status) -> tendon_status {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).unwrap_or(TENDON_INTERNAL)
}
#[cfg(not(feature = "std"))]
fn guard(f: impl FnOnce() -> tendon_status) -> tendon_status {
    f()
}

fn core_err(e: Error) -> (tendon_status, Option<Error>) {
    (status_of(&e), Some(e))
}

fn message_of(s: tendon_status) -> &'static str {
    // Each entry ends in its NUL; the text before it is ASCII.
    status_text(s)
        .split_last()
        .map_or("", |(_, text)| core::str::from_utf8(text).unwrap_or(""))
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
const _: () = assert!(STATUSES.len() == TENDON_BAD_STATE as usize + 1);

/// Every status, for `tendon_status_message`'s lookup.
const STATUSES: [tendon_status; 16] = [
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
];

/// The one list of status descriptions, each NUL-terminated for C.
fn status_text(status: tendon_status) -> &'static [u8] {
    match status {
        TENDON_OK => b"ok\0",
        TENDON_NULL_POINTER => b"a pointer argument is NULL\0",
        TENDON_STORAGE_TOO_SMALL => b"the storage is smaller than TENDON_STORAGE_SIZE\0",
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
        TENDON_INTERNAL => b"internal error (please report it)\0",
        TENDON_BUFFER_TOO_SMALL => b"the buffer is smaller than the call needs\0",
        TENDON_BAD_STATE => {
            b"the saved state does not belong to this simulator (precision, capacity or model)\0"
        }
    }
}

/// The message of the last refused call on `sim` (field, value and limit), or "" if none.
/// Valid until the next call on `sim`. NULL if `sim` is NULL or not initialised.
///
/// # Safety
/// `sim` is NULL or a handle whose storage is still alive.
#[no_mangle]
pub unsafe extern "C" fn tendon_last_message(sim: *const tendon_simulator) -> *const c_char {
    if sim.is_null() || !aligned(sim as usize) {
        return core::ptr::null();
    }
    // SAFETY: non-null and aligned (checked above), live by the contract.
    let s = unsafe { &*(sim as *const Storage) };
    if s.magic != MAGIC {
        return core::ptr::null();
    }
    s.message.as_ptr() as *const c_char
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
        force_velocity: d.fiber_dynamics == FiberDynamics::ForceVelocity,
        activation_time_constant: d.activation.activation_time_constant,
        deactivation_time_constant: d.activation.deactivation_time_constant,
        fes_threshold_charge: d.fes.threshold_charge,
        fes_saturation_charge: d.fes.saturation_charge,
        fes_frequency_constant: d.fes.frequency_constant,
        max_iterations: d.solver.max_iterations as u32,
    }
}

fn to_settings(s: &tendon_settings, solver: Settings<R>) -> SimulatorSettings<R> {
    let mut out = SimulatorSettings::<R> {
        solver,
        ..SimulatorSettings::default()
    };
    out.solver.max_iterations = s.max_iterations as usize;
    out.activation.activation_time_constant = s.activation_time_constant as R;
    out.activation.deactivation_time_constant = s.deactivation_time_constant as R;
    out.fes.threshold_charge = s.fes_threshold_charge as R;
    out.fes.saturation_charge = s.fes_saturation_charge as R;
    out.fes.frequency_constant = s.fes_frequency_constant as R;
    out.fiber_dynamics = if s.force_velocity {
        FiberDynamics::ForceVelocity
    } else {
        FiberDynamics::Quasistatic
    };
    out
}

/// Whether an address is aligned for [`Storage`].
fn aligned(address: usize) -> bool {
    address % core::mem::align_of::<Storage>() == 0
}

/// Checks the storage; on success the storage is ready to be written.
fn check_storage(
    storage: *mut core::ffi::c_void,
    size: usize,
    out: *mut *mut tendon_simulator,
) -> Result<(), tendon_status> {
    if storage.is_null() || out.is_null() {
        return Err(TENDON_NULL_POINTER);
    }
    if size < core::mem::size_of::<Storage>() {
        return Err(TENDON_STORAGE_TOO_SMALL);
    }
    if !aligned(storage as usize) {
        return Err(TENDON_STORAGE_MISALIGNED);
    }
    Ok(())
}

/// Moves the simulator into `storage` and hands out the handle.
///
/// # Safety
/// `storage` and `out` passed [`check_storage`] and are writable.
unsafe fn finish(
    storage: *mut core::ffi::c_void,
    out: *mut *mut tendon_simulator,
    sim: Sim,
    units: Units,
) -> tendon_status {
    let p = storage as *mut Storage;
    let storage = Storage {
        magic: MAGIC,
        sim,
        units,
        message: [0; MESSAGE],
    };
    // SAFETY: `p` is non-null, aligned and large enough (check_storage), writable by the
    // contract; `write` does not read or drop the bytes that were there.
    unsafe {
        core::ptr::write(p, storage);
        *out = p as *mut tendon_simulator;
    }
    TENDON_OK
}

/// Initialises a simulator for built-in `model` in `storage` (`size` bytes, at least
/// `TENDON_STORAGE_SIZE`, aligned to `TENDON_STORAGE_ALIGN`); `settings` may be NULL for
/// the defaults. On success `*out` is the handle (it points into `storage`). The initial
/// state is the model's equilibrium with every joint at 0 and every muscle at its
/// model-file activation.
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
    if let Err(s) = check_storage(storage, size, out) {
        return s;
    }
    let Ok(spec) = builtin::spec(model) else {
        return TENDON_UNKNOWN_MODEL;
    };
    // SAFETY: `storage` and `out` passed check_storage; `settings` by the contract.
    guard(|| unsafe { init_spec(storage, out, spec, settings) })
}

/// Builds `spec` ([`ModelSpec::build`]: the one path from a model to a network) and
/// starts the simulator in `storage`.
///
/// # Safety
/// `storage` and `out` passed [`check_storage`]; `settings` is NULL or readable.
unsafe fn init_spec(
    storage: *mut core::ffi::c_void,
    out: *mut *mut tendon_simulator,
    spec: &ModelSpec<'_>,
    settings: *const tendon_settings,
) -> tendon_status {
    if spec.joints.len() > TENDON_MAX_JOINTS {
        return TENDON_CAPACITY;
    }
    let s = if settings.is_null() {
        defaults()
    } else {
        // SAFETY: non-null, and readable by the contract.
        unsafe { *settings }
    };
    match Sim::from_spec(spec, to_settings(&s, spec.solver.settings())) {
        // SAFETY: the contract above, passed on.
        Ok(sim) => unsafe { finish(storage, out, sim, spec.units) },
        Err(e) => status_of(&e),
    }
}

/// Hosted builds: initialises a simulator from a model file (TOML, `models/README.md`).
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
    if let Err(s) = check_storage(storage, size, out) {
        return s;
    }
    if path.is_null() {
        return TENDON_NULL_POINTER;
    }
    guard(|| {
        // SAFETY: non-null (checked above) and NUL-terminated by the contract.
        let path = unsafe { std::ffi::CStr::from_ptr(path) }
            .to_string_lossy()
            .into_owned();
        let Ok(m) = ::tendon_model::Model::from_file(
            std::path::Path::new(&path),
            TENDON_MAX_NODES,
            TENDON_MAX_ELEMENTS,
        ) else {
            return TENDON_MODEL_FILE;
        };
        // SAFETY: `storage` and `out` passed check_storage; `settings` by the contract.
        unsafe { init_spec(storage, out, &m.spec(), settings) }
    })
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
            if out.is_null() {
                return Err((TENDON_NULL_POINTER, None));
            }
            *out = tendon_counts {
                nodes: s.sim.network().nodes().len() as u32,
                elements: s.sim.network().elements().len() as u32,
                joints: s.sim.joint_count() as u32,
            };
            Ok(())
        })
    }
}

fn finite(field: &'static str, x: f64) -> Result<(), (tendon_status, Option<Error>)> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(core_err(Error::NotFinite {
            field,
            index: 0,
            value: x,
        }))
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
                .set_joint_angle(joint as usize, angle as R)
                .map_err(core_err)
        })
    }
}

/// Moves a held node that no joint places to (`x`, `y`) m.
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
            finite("endpoint x", x)?;
            finite("endpoint y", y)?;
            let length = |v: f64| s.units.from_si(Quantity::Length, v as R);
            s.sim
                .set_endpoint_position(node as usize, length(x), length(y))
                .map_err(core_err)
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
            finite("excitation", u)?;
            s.sim
                .set_excitation(element as usize, u as R)
                .map_err(core_err)
        })
    }
}

/// Drives muscle element `element` by FES: pulse amplitude (mA), pulse width (µs),
/// frequency (Hz), none negative.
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
            finite("stimulation.amplitude", amplitude_ma)?;
            finite("stimulation.pulse_width", pulse_width_us)?;
            finite("stimulation.frequency", frequency_hz)?;
            s.sim
                .set_stimulation(
                    element as usize,
                    Stimulation {
                        amplitude: amplitude_ma as R,
                        pulse_width: pulse_width_us as R,
                        frequency: frequency_hz as R,
                    },
                )
                .map_err(core_err)
        })
    }
}

/// Advances `dt` seconds (at least 1e-9): activations exactly, then the equilibrium. On
/// `TENDON_NO_EQUILIBRIUM` the state is as before the call.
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
            finite("dt", dt)?;
            s.sim.step(dt as R).map(|_| ()).map_err(core_err)
        })
    }
}

/// Re-solves the outputs for inputs changed since the last step, without advancing time.
///
/// # Safety
/// `sim` is NULL or a handle from `tendon_init_builtin` or `tendon_init_file` whose storage
/// is still alive and not in use by another thread; every output pointer is NULL or
/// writable.
#[no_mangle]
pub unsafe extern "C" fn tendon_refresh(sim: *mut tendon_simulator) -> tendon_status {
    // SAFETY: the contract above; `with` checks `sim` for NULL, alignment and
    // initialisation before it is dereferenced.
    unsafe { with(sim, |s| s.sim.refresh().map(|_| ()).map_err(core_err)) }
}

/// Back to the initial state (time 0, joints at 0, initial activations).
///
/// # Safety
/// `sim` is NULL or a handle from `tendon_init_builtin` or `tendon_init_file` whose storage
/// is still alive and not in use by another thread; every output pointer is NULL or
/// writable.
#[no_mangle]
pub unsafe extern "C" fn tendon_reset(sim: *mut tendon_simulator) -> tendon_status {
    // SAFETY: the contract above; `with` checks `sim` for NULL, alignment and
    // initialisation before it is dereferenced.
    unsafe { with(sim, |s| s.sim.reset().map_err(core_err)) }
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
        if out.is_null() {
            return Err((TENDON_NULL_POINTER, None));
        }
        // SAFETY: non-null (checked above) and writable by the contract.
        unsafe { *out = f(s).map_err(core_err)? };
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
/// human FDP models); a taut tendon gives a positive torque either way.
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
            Ok(s.units.to_si(Quantity::Torque, torque) as f64)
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
            Ok(s.sim.outputs().solution.force[element_index(s, element)?] as f64)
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
            if out.is_null() {
                return Err((TENDON_NULL_POINTER, None));
            }
            let e = element_index(s, element).map_err(core_err)?;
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
            Ok(s.units.to_si(Quantity::Length, length) as f64)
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
            Ok(s.sim.outputs().activation[e] as f64)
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
            if fx.is_null() || fy.is_null() {
                return Err((TENDON_NULL_POINTER, None));
            }
            let f = s.sim.endpoint_force(node as usize).map_err(core_err)?;
            *fx = f[0] as f64;
            *fy = f[1] as f64;
            Ok(())
        })
    }
}

/// The last equilibrium's iterations, residual and convergence.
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
            if out.is_null() {
                return Err((TENDON_NULL_POINTER, None));
            }
            let sol = &s.sim.outputs().solution;
            *out = tendon_solver_info {
                converged: sol.converged,
                iterations: sol.iterations as u32,
                residual: sol.residual as f64,
            };
            Ok(())
        })
    }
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
/// simulator of the same model and build restores it, and stepping on from there gives
/// the same outputs, bit for bit, as stepping on from here.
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
        if out.is_null() || written.is_null() {
            return Err((TENDON_NULL_POINTER, None));
        }
        if size < Sim::SNAPSHOT_LEN {
            // SAFETY: non-null (checked above) and writable by the contract.
            unsafe { *written = Sim::SNAPSHOT_LEN };
            let e = Error::BufferTooSmall {
                field: "state buffer (bytes)",
                needed: Sim::SNAPSHOT_LEN,
                given: size,
            };
            return Err((TENDON_BUFFER_TOO_SMALL, Some(e)));
        }
        // SAFETY: non-null and writable for `size` bytes (the contract above).
        let bytes = unsafe { core::slice::from_raw_parts_mut(out, size) };
        let n = s.sim.snapshot(bytes).map_err(core_err)?;
        // SAFETY: non-null (checked above) and writable by the contract.
        unsafe { *written = n };
        Ok(())
    };
    // SAFETY: the contract above; `with` checks `sim` before it is dereferenced.
    unsafe { with(sim, save) }
}

/// Restores a state `tendon_save_state` wrote (`size` bytes). A state of another model,
/// precision or capacity, or damaged bytes, is refused with `TENDON_BAD_STATE` and the
/// simulator is unchanged.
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
        if bytes.is_null() {
            return Err((TENDON_NULL_POINTER, None));
        }
        // SAFETY: non-null and readable for `size` bytes (the contract above).
        let data = unsafe { core::slice::from_raw_parts(bytes, size) };
        s.sim.restore(data).map_err(|e| (TENDON_BAD_STATE, Some(e)))
    };
    // SAFETY: the contract above; `with` checks `sim` before it is dereferenced.
    unsafe { with(sim, load) }
}

/// Bytes the simulator object needs in this build (≤ `TENDON_STORAGE_SIZE`).
#[no_mangle]
pub extern "C" fn tendon_storage_size() -> usize {
    core::mem::size_of::<Storage>()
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
