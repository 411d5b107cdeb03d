//! FMI 3.0 co-simulation entry points (types as in `fmi3PlatformTypes.h` /
//! `fmi3FunctionTypes.h`). Every function of `fmi3Functions.h` is exported, the Model
//! Exchange and Scheduled Execution ones included (importers look them all up); those this
//! FMU does not support log why and return `fmi3Error`. Same guarantees as the FMI 2 layer:
//! pointer checks, a panic barrier, logged reasons, an error phase left by Reset.
#![allow(non_snake_case, clippy::too_many_arguments)]

use std::ffi::{c_char, c_int, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::ffi::{
    bad_pointer, c_string, entry_point, get_strings, get_values, set_strings, set_values, slice,
    slice_mut, text, with, Shell,
};
use crate::instance::{Fail, Instance, Status};
use crate::state;
use crate::variables::{Causality, Source, Type};
use crate::{resource_dir_from_path, token_ok};

/// `fmi3Status` (0 OK … 4 Fatal).
pub type Fmi3Status = c_int;

type LogMessage = unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char);
type Vr = u32;

/// FMI 3 passes each array with its length twice (`nValueReferences`, `nValues`); every
/// variable here is a scalar, so they must agree.
fn scalars(n: usize, nv: usize) -> Result<(), Fail> {
    if nv == n {
        return Ok(());
    }
    Err(Fail {
        status: Status::Error,
        message: format!("nValues = {nv} but {n} value references (all variables are scalars)"),
    })
}

fn unsupported(what: &str) -> Fail {
    Fail {
        status: Status::Error,
        message: format!("{what} is not supported by this co-simulation FMU"),
    }
}

#[no_mangle]
/// `fmi3GetVersion`: `"3.0"`.
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

entry_point! {
    /// `fmi3SetDebugLogging` (FMI 3.0).
    fn fmi3SetDebugLogging(on: bool, n: usize, categories: *const *const c_char)
    |shell| {
        let cats = slice(categories, n).ok_or_else(|| bad_pointer("categories"))?;
        let names: Vec<String> = cats.iter().map(|p| text(*p).unwrap_or_default()).collect();
        shell.inst.set_debug_logging(on, &names)
    }
}

/// `fmi3InstantiateCoSimulation` (FMI 3.0).
///
/// # Safety
/// FMI 3.0's contract for the importer: the instance pointer from `fmi3InstantiateCoSimulation` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instance_name: *const c_char,
    token: *const c_char,
    resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate: *const Vr,
    _n_required: usize,
    env: *mut c_void,
    log_message: Option<LogMessage>,
    _intermediate_update: *mut c_void,
) -> *mut c_void {
    catch_unwind(AssertUnwindSafe(|| {
        // SAFETY (this and the other C strings): FMI strings are null or NUL-terminated.
        let name = unsafe { text(instance_name) }.unwrap_or_else(|| "tendon".into());
        let log_fn = log_message.map(|l| {
            Box::new(move |s: Status, cat: &str, msg: &str| {
                let (cat, msg) = (c_string(cat), c_string(msg));
                // SAFETY: the importer's logger, called with its own environment and
                // NUL-terminated strings that outlive the call (FMI 3.0 §2.3.1).
                unsafe { l(env, s as c_int, cat.as_ptr(), msg.as_ptr()) };
            }) as crate::instance::LogFn
        });
        let report = |m: &str| {
            if let Some(l) = log_message {
                let msg = c_string(&format!("fmi3InstantiateCoSimulation: {m}"));
                // SAFETY: as the logger above.
                unsafe {
                    l(
                        env,
                        Status::Error as c_int,
                        c"logStatusError".as_ptr(),
                        msg.as_ptr(),
                    )
                };
            }
        };
        if event_mode_used {
            report("event mode is not supported (hasEventMode=false)");
            return std::ptr::null_mut();
        }
        let Some(dir) = unsafe { text(resource_path) }.and_then(|p| resource_dir_from_path(&p))
        else {
            report("resourcePath is missing or not an absolute path");
            return std::ptr::null_mut();
        };
        let token = unsafe { text(token) };
        if !token_ok(token.as_deref()) {
            report("instantiationToken is missing");
            return std::ptr::null_mut();
        }
        match Instance::new(&name, dir, token.as_deref(), log_fn, logging_on) {
            Ok(inst) => Shell::into_handle(inst),
            Err(fail) => {
                report(&fail.message);
                std::ptr::null_mut()
            }
        }
    }))
    .unwrap_or(std::ptr::null_mut())
}

/// Logs why an interface type is refused and returns no instance.
///
/// # Safety
/// `log_message` is null or the importer's logger for `env`.
unsafe fn refuse_instantiation(
    log_message: Option<LogMessage>,
    env: *mut c_void,
    what: &str,
) -> *mut c_void {
    if let Some(l) = log_message {
        let msg = c_string(&format!("{what}: this FMU supports co-simulation only"));
        // SAFETY: the importer's logger with its own environment (FMI 3.0 §2.3.1).
        unsafe {
            l(
                env,
                Status::Error as c_int,
                c"logStatusError".as_ptr(),
                msg.as_ptr(),
            )
        };
    }
    std::ptr::null_mut()
}

/// `fmi3InstantiateModelExchange` (FMI 3.0).
///
/// # Safety
/// FMI 3.0's contract for the importer: the instance pointer from `fmi3InstantiateCoSimulation` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    _name: *const c_char,
    _token: *const c_char,
    _res: *const c_char,
    _visible: bool,
    _logging: bool,
    env: *mut c_void,
    log: Option<LogMessage>,
) -> *mut c_void {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe { refuse_instantiation(log, env, "fmi3InstantiateModelExchange") }
}

/// `fmi3InstantiateScheduledExecution` (FMI 3.0).
///
/// # Safety
/// FMI 3.0's contract for the importer: the instance pointer from `fmi3InstantiateCoSimulation` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _name: *const c_char,
    _token: *const c_char,
    _res: *const c_char,
    _visible: bool,
    _logging: bool,
    env: *mut c_void,
    log: Option<LogMessage>,
    _clock_update: *mut c_void,
    _lock: *mut c_void,
    _unlock: *mut c_void,
) -> *mut c_void {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe { refuse_instantiation(log, env, "fmi3InstantiateScheduledExecution") }
}

/// `fmi3FreeInstance` (FMI 3.0).
///
/// # Safety
/// FMI 3.0's contract for the importer: the instance pointer from `fmi3InstantiateCoSimulation` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(c: *mut c_void) {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe { Shell::free(c) }
}

entry_point! {
    /// `fmi3EnterInitializationMode` (FMI 3.0).
    fn fmi3EnterInitializationMode(_tol_defined: bool, _tol: f64, start: f64, _stop_defined: bool, _stop: f64)
    |shell| {
        shell.inst.enter_initialization(start)
    }
}

entry_point! {
    /// `fmi3ExitInitializationMode` (FMI 3.0).
    fn fmi3ExitInitializationMode()
    |shell| {
        shell.inst.exit_initialization()
    }
}

entry_point! {
    /// `fmi3EnterEventMode` (FMI 3.0).
    fn fmi3EnterEventMode()
    |_| Err(unsupported("event mode"))
}

entry_point! {
    /// `fmi3Terminate` (FMI 3.0).
    fn fmi3Terminate()
    |shell| shell.inst.terminate()
}

entry_point! {
    /// `fmi3Reset` (FMI 3.0).
    fn fmi3Reset()
    |shell| {
        shell.inst.reset();
        Ok(())
    }
}

/// The body of a numeric getter: [`get_values`] for the importer's type `T` (every variable a scalar).
///
/// # Safety
/// Called by an entry point under FMI's contract (arrays valid for their lengths).
unsafe fn get_numeric<T>(
    ty: Type,
    vr: *const Vr,
    n: usize,
    values: *mut T,
    nv: usize,
    conv: impl Fn(f64) -> T,
) -> impl FnOnce(&mut Shell) -> Result<(), Fail> {
    move |shell| {
        scalars(n, nv)?;
        // SAFETY: the arrays are valid for `n` (the entry point's contract).
        unsafe { get_values(&mut shell.inst, ty, vr, n, values, conv) }
    }
}

/// The body of a numeric setter: [`set_values`] from the importer's type `T` (every variable a scalar).
///
/// # Safety
/// Called by an entry point under FMI's contract (arrays valid for their lengths).
unsafe fn set_numeric<T: Copy>(
    ty: Type,
    vr: *const Vr,
    n: usize,
    values: *const T,
    nv: usize,
    conv: impl Fn(T) -> f64,
) -> impl FnOnce(&mut Shell) -> Result<(), Fail> {
    move |shell| {
        scalars(n, nv)?;
        // SAFETY: the arrays are valid for `n` (the entry point's contract).
        unsafe { set_values(&mut shell.inst, ty, vr, n, values, conv) }
    }
}

entry_point! {
    /// `fmi3GetFloat64` (FMI 3.0).
    fn fmi3GetFloat64(vr: *const Vr, n: usize, values: *mut f64, nv: usize)
    get_numeric(Type::Real, vr, n, values, nv, |x| x)
}
entry_point! {
    /// `fmi3SetFloat64` (FMI 3.0).
    fn fmi3SetFloat64(vr: *const Vr, n: usize, values: *const f64, nv: usize)
    set_numeric(Type::Real, vr, n, values, nv, |x| x)
}
entry_point! {
    /// `fmi3GetInt32` (FMI 3.0).
    fn fmi3GetInt32(vr: *const Vr, n: usize, values: *mut i32, nv: usize)
    get_numeric(Type::Integer, vr, n, values, nv, |x| {
        x as i32
    })
}
entry_point! {
    /// `fmi3SetInt32` (FMI 3.0).
    fn fmi3SetInt32(vr: *const Vr, n: usize, values: *const i32, nv: usize)
    set_numeric(Type::Integer, vr, n, values, nv, |x| {
        x as f64
    })
}
entry_point! {
    /// `fmi3GetBoolean` (FMI 3.0).
    fn fmi3GetBoolean(vr: *const Vr, n: usize, values: *mut bool, nv: usize)
    get_numeric(Type::Boolean, vr, n, values, nv, |x| {
        x != 0.0
    })
}
entry_point! {
    /// `fmi3SetBoolean` (FMI 3.0).
    fn fmi3SetBoolean(vr: *const Vr, n: usize, values: *const bool, nv: usize)
    set_numeric(Type::Boolean, vr, n, values, nv, |x| {
        x as u8 as f64
    })
}

/// Getters and setters of types this FMU has no variables of: fine for zero references,
/// an error naming the first reference otherwise.
macro_rules! no_variables_of_type {
    ($($get:ident, $set:ident, $t:ty);* $(;)?) => {$(
        /// A getter or setter of a type without variables (FMI 3.0).
        ///
        /// # Safety
        /// FMI 3.0's contract for the importer: the instance pointer live, `vr` valid for `n`.
        #[no_mangle]
        pub unsafe extern "C" fn $get(c: *mut c_void, vr: *const Vr, n: usize, _values: *mut $t, _nv: usize) -> Fmi3Status {
            // SAFETY: the importer keeps FMI's contract (`c` live, `vr` of length `n`).
            unsafe { with(c, stringify!($get), |shell| no_such(shell, vr, n, stringify!($t))) }
        }
        /// A getter or setter of a type without variables (FMI 3.0).
        ///
        /// # Safety
        /// FMI 3.0's contract for the importer: the instance pointer live, `vr` valid for `n`.
        #[no_mangle]
        pub unsafe extern "C" fn $set(c: *mut c_void, vr: *const Vr, n: usize, _values: *const $t, _nv: usize) -> Fmi3Status {
            // SAFETY: the importer keeps FMI's contract (`c` live, `vr` of length `n`).
            unsafe { with(c, stringify!($set), |shell| no_such(shell, vr, n, stringify!($t))) }
        }
    )*};
}

/// Refuses `n` value references of type `ty`, none of which exist (fine for `n = 0`).
///
/// # Safety
/// `vr` is null or valid for `n` elements.
unsafe fn no_such(comp: &Shell, vr: *const Vr, n: usize, ty: &str) -> Result<(), Fail> {
    // SAFETY: `vr` is null or valid for `n` (the caller's contract).
    let vrs = unsafe { slice(vr, n) }.ok_or_else(|| bad_pointer("valueReferences"))?;
    match vrs.first() {
        None => Ok(()),
        Some(v) => {
            let name = comp
                .inst
                .variables()
                .get(*v as usize)
                .map_or("no variable".to_string(), |x| x.name.clone());
            Err(Fail { status: Status::Error, message: format!("value reference {v} ({name}) is not of type {ty}; this FMU has no such variables") })
        }
    }
}

no_variables_of_type! {
    fmi3GetFloat32, fmi3SetFloat32, f32;
    fmi3GetInt8, fmi3SetInt8, i8;
    fmi3GetUInt8, fmi3SetUInt8, u8;
    fmi3GetInt16, fmi3SetInt16, i16;
    fmi3GetUInt16, fmi3SetUInt16, u16;
    fmi3GetUInt32, fmi3SetUInt32, u32;
    fmi3GetInt64, fmi3SetInt64, i64;
    fmi3GetUInt64, fmi3SetUInt64, u64;
}

entry_point! {
    /// `fmi3GetString` (FMI 3.0).
    fn fmi3GetString(vr: *const Vr, n: usize, values: *mut *const c_char, nv: usize)
    |shell| {
        scalars(n, nv)?;
        get_strings(shell, vr, n, values)
    }
}

entry_point! {
    /// `fmi3SetString` (FMI 3.0).
    fn fmi3SetString(vr: *const Vr, n: usize, values: *const *const c_char, nv: usize)
    |shell| {
        scalars(n, nv)?;
        set_strings(&mut shell.inst, vr, n, values)
    }
}

entry_point! {
    /// `fmi3GetBinary` (FMI 3.0).
    fn fmi3GetBinary(vr: *const Vr, n: usize, _sizes: *mut usize, _values: *mut *const u8, _nv: usize)
    |shell| no_such(shell, vr, n, "Binary")
}
entry_point! {
    /// `fmi3SetBinary` (FMI 3.0).
    fn fmi3SetBinary(vr: *const Vr, n: usize, _sizes: *const usize, _values: *const *const u8, _nv: usize)
    |shell| no_such(shell, vr, n, "Binary")
}
entry_point! {
    /// `fmi3GetClock` (FMI 3.0).
    fn fmi3GetClock(vr: *const Vr, n: usize, _values: *mut bool)
    |shell| no_such(shell, vr, n, "Clock")
}
entry_point! {
    /// `fmi3SetClock` (FMI 3.0).
    fn fmi3SetClock(vr: *const Vr, n: usize, _values: *const bool)
    |shell| no_such(shell, vr, n, "Clock")
}

fn posture_inputs(inst: &Instance) -> Vec<Vr> {
    inst.variables()
        .iter()
        .filter(|v| {
            matches!(
                v.source,
                Source::JointAngle(_) | Source::EndpointPosition(..)
            )
        })
        .map(|v| v.vr)
        .collect()
}

fn dependencies(inst: &Instance, vr: Vr) -> Result<Vec<Vr>, Fail> {
    let v = inst.variables().get(vr as usize).ok_or_else(|| Fail {
        status: Status::Error,
        message: format!("value reference {vr} does not exist"),
    })?;
    Ok(
        if v.causality == Causality::Output && !matches!(v.source, Source::Activation(_)) {
            posture_inputs(inst)
        } else {
            Vec::new()
        },
    )
}

entry_point! {
    /// `fmi3GetNumberOfVariableDependencies` (FMI 3.0).
    fn fmi3GetNumberOfVariableDependencies(vr: Vr, n: *mut usize)
    |shell| {
        if n.is_null() {
            return Err(bad_pointer("nDependencies"));
        }
        *n = dependencies(&shell.inst, vr)?.len();
        Ok(())
    }
}

entry_point! {
    /// `fmi3GetVariableDependencies` (FMI 3.0).
    fn fmi3GetVariableDependencies(dependent: Vr, element_dependent: *mut usize, independents: *mut Vr, element_independents: *mut usize, kinds: *mut c_int, n: usize)
    |shell| {
        let deps = dependencies(&shell.inst, dependent)?;
        if n != deps.len() {
            return Err(Fail {
                status: Status::Error,
                message: format!("nDependencies = {n}, but the variable has {}", deps.len()),
            });
        }
        let (ed, ind, ei, k) = (
            slice_mut(element_dependent, n)
                .ok_or_else(|| bad_pointer("elementIndicesOfDependent"))?,
            slice_mut(independents, n).ok_or_else(|| bad_pointer("independents"))?,
            slice_mut(element_independents, n)
                .ok_or_else(|| bad_pointer("elementIndicesOfIndependents"))?,
            slice_mut(kinds, n).ok_or_else(|| bad_pointer("dependencyKinds"))?,
        );
        for (i, d) in deps.iter().enumerate() {
            ed[i] = 0;
            ind[i] = *d;
            ei[i] = 0;
            k[i] = 5; // fmi3Dependent
        }
        Ok(())
    }
}

entry_point! {
    /// `fmi3GetFMUState` (FMI 3.0).
    fn fmi3GetFMUState(state: *mut *mut c_void)
    |shell| state::get(&shell.inst, state)
}

entry_point! {
    /// `fmi3SetFMUState` (FMI 3.0).
    fn fmi3SetFMUState(state: *mut c_void)
    |shell| {
        state::set(&mut shell.inst, state)
    }
}

entry_point! {
    /// `fmi3FreeFMUState` (FMI 3.0).
    fn fmi3FreeFMUState(state: *mut *mut c_void)
    |_| state::free(state)
}

entry_point! {
    /// `fmi3SerializedFMUStateSize` (FMI 3.0).
    fn fmi3SerializedFMUStateSize(state: *mut c_void, size: *mut usize)
    |shell| {
        state::size(&shell.inst, state, size)
    }
}

entry_point! {
    /// `fmi3SerializeFMUState` (FMI 3.0).
    fn fmi3SerializeFMUState(state: *mut c_void, bytes: *mut u8, size: usize)
    |shell| {
        state::serialize(&shell.inst, state, bytes, size)
    }
}

entry_point! {
    /// `fmi3DeserializeFMUState` (FMI 3.0).
    fn fmi3DeserializeFMUState(bytes: *const u8, size: usize, state: *mut *mut c_void)
    |shell| {
        state::deserialize(&shell.inst, bytes, size, state)
    }
}

entry_point! {
    /// `fmi3GetDirectionalDerivative` (FMI 3.0).
    fn fmi3GetDirectionalDerivative(_u: *const Vr, _nu: usize, _k: *const Vr, _nk: usize, _seed: *const f64, _ns: usize, _sens: *mut f64, _nsens: usize)
    |_| {
        Err(unsupported(
            "directional derivatives (providesDirectionalDerivatives=false)",
        ))
    }
}
entry_point! {
    /// `fmi3GetAdjointDerivative` (FMI 3.0).
    fn fmi3GetAdjointDerivative(_u: *const Vr, _nu: usize, _k: *const Vr, _nk: usize, _seed: *const f64, _ns: usize, _sens: *mut f64, _nsens: usize)
    |_| {
        Err(unsupported(
            "adjoint derivatives (providesAdjointDerivatives=false)",
        ))
    }
}
entry_point! {
    /// `fmi3EnterConfigurationMode` (FMI 3.0).
    fn fmi3EnterConfigurationMode()
    |_| {
        Err(unsupported("configuration mode (no structural parameters)"))
    }
}
entry_point! {
    /// `fmi3ExitConfigurationMode` (FMI 3.0).
    fn fmi3ExitConfigurationMode()
    |_| {
        Err(unsupported("configuration mode (no structural parameters)"))
    }
}
entry_point! {
    /// `fmi3GetIntervalDecimal` (FMI 3.0).
    fn fmi3GetIntervalDecimal(_vr: *const Vr, _n: usize, _i: *mut f64, _q: *mut c_int)
    |_| Err(unsupported("clocks"))
}
entry_point! {
    /// `fmi3GetIntervalFraction` (FMI 3.0).
    fn fmi3GetIntervalFraction(_vr: *const Vr, _n: usize, _cnt: *mut u64, _res: *mut u64, _q: *mut c_int)
    |_| Err(unsupported("clocks"))
}
entry_point! {
    /// `fmi3GetShiftDecimal` (FMI 3.0).
    fn fmi3GetShiftDecimal(_vr: *const Vr, _n: usize, _s: *mut f64)
    |_| Err(unsupported("clocks"))
}
entry_point! {
    /// `fmi3GetShiftFraction` (FMI 3.0).
    fn fmi3GetShiftFraction(_vr: *const Vr, _n: usize, _cnt: *mut u64, _res: *mut u64)
    |_| Err(unsupported("clocks"))
}
entry_point! {
    /// `fmi3SetIntervalDecimal` (FMI 3.0).
    fn fmi3SetIntervalDecimal(_vr: *const Vr, _n: usize, _i: *const f64)
    |_| Err(unsupported("clocks"))
}
entry_point! {
    /// `fmi3SetIntervalFraction` (FMI 3.0).
    fn fmi3SetIntervalFraction(_vr: *const Vr, _n: usize, _cnt: *const u64, _res: *const u64)
    |_| Err(unsupported("clocks"))
}
entry_point! {
    /// `fmi3SetShiftDecimal` (FMI 3.0).
    fn fmi3SetShiftDecimal(_vr: *const Vr, _n: usize, _s: *const f64)
    |_| Err(unsupported("clocks"))
}
entry_point! {
    /// `fmi3SetShiftFraction` (FMI 3.0).
    fn fmi3SetShiftFraction(_vr: *const Vr, _n: usize, _cnt: *const u64, _res: *const u64)
    |_| Err(unsupported("clocks"))
}
entry_point! {
    /// `fmi3EvaluateDiscreteStates` (FMI 3.0).
    fn fmi3EvaluateDiscreteStates()
    |_| {
        Err(unsupported("event mode"))
    }
}
entry_point! {
    /// `fmi3UpdateDiscreteStates` (FMI 3.0).
    fn fmi3UpdateDiscreteStates(_a: *mut bool, _b: *mut bool, _d: *mut bool, _e: *mut bool, _f: *mut bool, _t: *mut f64)
    |_| {
        Err(unsupported("event mode"))
    }
}
entry_point! {
    /// `fmi3EnterContinuousTimeMode` (FMI 3.0).
    fn fmi3EnterContinuousTimeMode()
    |_| {
        Err(unsupported("model exchange"))
    }
}
entry_point! {
    /// `fmi3CompletedIntegratorStep` (FMI 3.0).
    fn fmi3CompletedIntegratorStep(_no_set: bool, _enter: *mut bool, _term: *mut bool)
    |_| {
        Err(unsupported("model exchange"))
    }
}
entry_point! {
    /// `fmi3SetTime` (FMI 3.0).
    fn fmi3SetTime(_t: f64)
    |_| Err(unsupported("model exchange"))
}
entry_point! {
    /// `fmi3SetContinuousStates` (FMI 3.0).
    fn fmi3SetContinuousStates(_x: *const f64, _n: usize)
    |_| {
        Err(unsupported("model exchange"))
    }
}
entry_point! {
    /// `fmi3GetContinuousStateDerivatives` (FMI 3.0).
    fn fmi3GetContinuousStateDerivatives(_x: *mut f64, _n: usize)
    |_| {
        Err(unsupported("model exchange"))
    }
}
entry_point! {
    /// `fmi3GetEventIndicators` (FMI 3.0).
    fn fmi3GetEventIndicators(_x: *mut f64, _n: usize)
    |_| {
        Err(unsupported("model exchange"))
    }
}
entry_point! {
    /// `fmi3GetContinuousStates` (FMI 3.0).
    fn fmi3GetContinuousStates(_x: *mut f64, _n: usize)
    |_| {
        Err(unsupported("model exchange"))
    }
}
entry_point! {
    /// `fmi3GetNominalsOfContinuousStates` (FMI 3.0).
    fn fmi3GetNominalsOfContinuousStates(_x: *mut f64, _n: usize)
    |_| {
        Err(unsupported("model exchange"))
    }
}
entry_point! {
    /// `fmi3GetNumberOfEventIndicators` (FMI 3.0).
    fn fmi3GetNumberOfEventIndicators(n: *mut usize)
    |_| {
        if n.is_null() {
            return Err(bad_pointer("nEventIndicators"));
        }
        *n = 0;
        Ok(())
    }
}
entry_point! {
    /// `fmi3GetNumberOfContinuousStates` (FMI 3.0).
    fn fmi3GetNumberOfContinuousStates(n: *mut usize)
    |_| {
        if n.is_null() {
            return Err(bad_pointer("nContinuousStates"));
        }
        *n = 0;
        Ok(())
    }
}
entry_point! {
    /// `fmi3EnterStepMode` (FMI 3.0).
    fn fmi3EnterStepMode()
    |_| {
        Err(unsupported(
            "event mode (step mode is entered by ExitInitializationMode)",
        ))
    }
}
entry_point! {
    /// `fmi3GetOutputDerivatives` (FMI 3.0).
    fn fmi3GetOutputDerivatives(_vr: *const Vr, _n: usize, _orders: *const i32, _v: *mut f64, _nv: usize)
    |_| {
        Err(unsupported(
            "output derivatives (maxOutputDerivativeOrder=0)",
        ))
    }
}

/// `fmi3DoStep` (FMI 3.0).
///
/// # Safety
/// FMI 3.0's contract for the importer: the instance pointer from `fmi3InstantiateCoSimulation` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    c: *mut c_void,
    current: f64,
    h: f64,
    _no_set_prior: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> Fmi3Status {
    let step = |shell: &mut Shell| {
        if event_handling_needed.is_null()
            || terminate_simulation.is_null()
            || early_return.is_null()
            || last_successful_time.is_null()
        {
            return Err(bad_pointer("an output argument of fmi3DoStep"));
        }
        let result = shell.inst.do_step(current, h);
        // SAFETY: the four output arguments are non-null (checked above) and, by FMI 3.0
        // §4.2.3, point to the importer's writable variables.
        unsafe {
            *event_handling_needed = false;
            *terminate_simulation = false;
            *early_return = false;
            *last_successful_time = shell.inst.time();
        }
        result
    };
    // SAFETY: `c` from Instantiate and not yet freed (FMI's contract for this call).
    unsafe { with(c, "fmi3DoStep", step) }
}

entry_point! {
    /// `fmi3ActivateModelPartition` (FMI 3.0).
    fn fmi3ActivateModelPartition(_clock: Vr, _t: f64)
    |_| {
        Err(unsupported("scheduled execution"))
    }
}
