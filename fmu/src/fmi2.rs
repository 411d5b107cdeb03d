//! FMI 2.0 co-simulation entry points (types as in `fmi2TypesPlatform.h` /
//! `fmi2FunctionTypes.h`). Each function checks its pointers, catches panics, and turns a
//! refused call into `fmi2Error`/`fmi2Discard` with a logged reason. An `fmi2Error` moves the
//! instance to its error phase, from which `fmi2Reset` or `fmi2SetFMUstate` recover it.
#![allow(non_snake_case)]

use std::ffi::{c_char, c_int, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::ffi::{
    bad_pointer, c_string, code, get_strings, get_values, set_strings, set_values, slice, text,
    with, Shell,
};
use crate::instance::{Fail, Instance, Status};
use crate::state;
use crate::variables::Type;
use crate::{resource_dir, token_ok};

pub type Fmi2Status = c_int;
const FMI2_COSIMULATION: c_int = 1;

type Logger =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);

#[repr(C)]
pub struct CallbackFunctions {
    pub logger: Option<Logger>,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    pub component_environment: *mut c_void,
}

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// `fmi2Instantiate` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: c_int,
    logging_on: c_int,
) -> *mut c_void {
    let r = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY (this and the other C strings): FMI strings are null or NUL-terminated.
        let name = unsafe { text(instance_name) }.unwrap_or_else(|| "tendon".into());
        let (logger, env) = if functions.is_null() {
            (None, std::ptr::null_mut())
        } else {
            // SAFETY: non-null; the importer's callback struct outlives the instance.
            let f = unsafe { &*functions };
            (f.logger, f.component_environment)
        };
        let cname = c_string(&name);
        let log_fn = logger.map(|l| {
            let cname = cname.clone();
            Box::new(move |s: Status, cat: &str, msg: &str| {
                // The message is the format string (FMI 2: printf-like), so '%' is doubled;
                // importers that print it raw (Python ones) then still show the text.
                let (cat, msg) = (c_string(cat), c_string(&msg.replace('%', "%%")));
                // SAFETY: the importer's logger, called with its own environment and
                // NUL-terminated strings that outlive the call (FMI 2.0 §2.1.5).
                unsafe { l(env, cname.as_ptr(), s as c_int, cat.as_ptr(), msg.as_ptr()) };
            }) as crate::instance::LogFn
        });
        let report = |m: &str| {
            if let Some(l) = logger {
                let msg = c_string(&format!("fmi2Instantiate: {m}").replace('%', "%%"));
                // SAFETY: as the logger above.
                unsafe {
                    l(
                        env,
                        cname.as_ptr(),
                        Status::Error as c_int,
                        c"logStatusError".as_ptr(),
                        msg.as_ptr(),
                    )
                };
            }
        };
        if fmu_type != FMI2_COSIMULATION {
            report("this FMU supports co-simulation only (fmuType must be fmi2CoSimulation)");
            return std::ptr::null_mut();
        }
        let Some(dir) = unsafe { text(resource_location) }.and_then(|u| resource_dir(&u)) else {
            report("fmuResourceLocation is missing or not a file URI");
            return std::ptr::null_mut();
        };
        let guid = unsafe { text(guid) };
        if !token_ok(guid.as_deref()) {
            report("fmuGUID is missing");
            return std::ptr::null_mut();
        }
        match Instance::new(&name, dir, guid.as_deref(), log_fn, logging_on != 0) {
            Ok(inst) => Shell::into_handle(inst),
            Err(fail) => {
                report(&fail.message);
                std::ptr::null_mut()
            }
        }
    }));
    r.unwrap_or(std::ptr::null_mut())
}

/// `fmi2FreeInstance` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe { Shell::free(c) }
}

/// `fmi2SetDebugLogging` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    on: c_int,
    n: usize,
    categories: *const *const c_char,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2SetDebugLogging", |shell| {
            let cats = slice(categories, n).ok_or_else(|| bad_pointer("categories"))?;
            let names: Vec<String> = cats.iter().map(|p| text(*p).unwrap_or_default()).collect();
            shell.inst.set_debug_logging(on != 0, &names)
        })
    }
}

/// `fmi2SetupExperiment` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    _tol_defined: c_int,
    _tol: f64,
    start: f64,
    _stop_defined: c_int,
    _stop: f64,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2SetupExperiment", |shell| {
            shell.inst.setup_experiment(start)
        })
    }
}

/// `fmi2EnterInitializationMode` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2EnterInitializationMode", |shell| {
            let t = shell.inst.time();
            shell.inst.enter_initialization(t)
        })
    }
}

/// `fmi2ExitInitializationMode` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2ExitInitializationMode", |shell| {
            shell.inst.exit_initialization()
        })
    }
}

/// `fmi2Terminate` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe { with(c, "fmi2Terminate", |shell| shell.inst.terminate()) }
}

/// `fmi2Reset` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2Reset", |shell| {
            shell.inst.reset();
            Ok(())
        })
    }
}

/// Gets numeric values behind the barrier ([`get_values`]).
///
/// # Safety
/// The calling entry point's FMI contract (`c` live, arrays valid for their lengths).
unsafe fn get_numeric<T>(
    c: *mut c_void,
    call: &str,
    ty: Type,
    vr: *const u32,
    n: usize,
    values: *mut T,
    conv: impl Fn(f64) -> T,
) -> Fmi2Status {
    // SAFETY: the calling entry point's FMI contract, passed on.
    unsafe {
        with(c, call, |shell| {
            get_values(&mut shell.inst, ty, vr, n, values, conv)
        })
    }
}

/// Sets numeric values behind the barrier ([`set_values`]).
///
/// # Safety
/// The calling entry point's FMI contract (`c` live, arrays valid for their lengths).
unsafe fn set_numeric<T: Copy>(
    c: *mut c_void,
    call: &str,
    ty: Type,
    vr: *const u32,
    n: usize,
    values: *const T,
    conv: impl Fn(T) -> f64,
) -> Fmi2Status {
    // SAFETY: the calling entry point's FMI contract, passed on.
    unsafe {
        with(c, call, |shell| {
            set_values(&mut shell.inst, ty, vr, n, values, conv)
        })
    }
}

/// `fmi2GetReal` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *mut f64,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe { get_numeric(c, "fmi2GetReal", Type::Real, vr, n, values, |x| x) }
}
/// `fmi2GetInteger` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *mut c_int,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        get_numeric(c, "fmi2GetInteger", Type::Integer, vr, n, values, |x| {
            x as c_int
        })
    }
}
/// `fmi2GetBoolean` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *mut c_int,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        get_numeric(c, "fmi2GetBoolean", Type::Boolean, vr, n, values, |x| {
            (x != 0.0) as c_int
        })
    }
}
/// `fmi2SetReal` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *const f64,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe { set_numeric(c, "fmi2SetReal", Type::Real, vr, n, values, |x| x) }
}
/// `fmi2SetInteger` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *const c_int,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        set_numeric(c, "fmi2SetInteger", Type::Integer, vr, n, values, |x| {
            x as f64
        })
    }
}
/// `fmi2SetBoolean` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *const c_int,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        set_numeric(c, "fmi2SetBoolean", Type::Boolean, vr, n, values, |x| {
            (x != 0) as u8 as f64
        })
    }
}

/// `fmi2GetString` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *mut *const c_char,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2GetString", |shell| {
            get_strings(shell, vr, n, values)
        })
    }
}

/// `fmi2SetString` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *const *const c_char,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2SetString", |shell| {
            set_strings(&mut shell.inst, vr, n, values)
        })
    }
}

/// `fmi2DoStep` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: *mut c_void,
    current: f64,
    h: f64,
    _no_set_prior: c_int,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe { with(c, "fmi2DoStep", |shell| shell.inst.do_step(current, h)) }
}

/// `fmi2CancelStep` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: *mut c_void) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2CancelStep", |_| {
            Err(Fail {
                status: Status::Error,
                message: "steps are synchronous (canRunAsynchronuously=false): nothing to cancel"
                    .into(),
            })
        })
    }
}

/// `fmi2GetStatus` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: *mut c_void,
    kind: c_int,
    value: *mut c_int,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2GetStatus", |_| {
            if value.is_null() {
                return Err(bad_pointer("value"));
            }
            if kind == 0 {
                *value = code(Status::Ok); // fmi2DoStepStatus: steps are synchronous, the last one is done.
                Ok(())
            } else {
                Err(Fail {
                    status: Status::Discard,
                    message: format!("status kind {kind} is not an fmi2Status query"),
                })
            }
        })
    }
}

/// `fmi2GetRealStatus` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: *mut c_void,
    kind: c_int,
    value: *mut f64,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2GetRealStatus", |shell| {
            if value.is_null() {
                return Err(bad_pointer("value"));
            }
            if kind == 2 {
                *value = shell.inst.time(); // fmi2LastSuccessfulTime
                Ok(())
            } else {
                Err(Fail {
                    status: Status::Discard,
                    message: format!("status kind {kind} is not an fmi2Real status"),
                })
            }
        })
    }
}

/// `fmi2GetIntegerStatus` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: *mut c_void,
    kind: c_int,
    _value: *mut c_int,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2GetIntegerStatus", |_| {
            Err(Fail {
                status: Status::Discard,
                message: format!("no integer status (kind {kind})"),
            })
        })
    }
}

/// `fmi2GetBooleanStatus` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: *mut c_void,
    kind: c_int,
    value: *mut c_int,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2GetBooleanStatus", |_| {
            if value.is_null() {
                return Err(bad_pointer("value"));
            }
            if kind == 3 {
                *value = 0; // fmi2Terminated: the FMU never asks to stop.
                Ok(())
            } else {
                Err(Fail {
                    status: Status::Discard,
                    message: format!("status kind {kind} is not an fmi2Boolean status"),
                })
            }
        })
    }
}

/// `fmi2GetStringStatus` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: *mut c_void,
    kind: c_int,
    _value: *mut *const c_char,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2GetStringStatus", |_| {
            Err(Fail {
                status: Status::Discard,
                message: format!("no string status (kind {kind}): steps are synchronous"),
            })
        })
    }
}

/// `fmi2SetRealInputDerivatives` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: *mut c_void,
    _vr: *const u32,
    _n: usize,
    _order: *const c_int,
    _v: *const f64,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2SetRealInputDerivatives", |_| {
            Err(Fail {
                status: Status::Error,
                message: "inputs are held constant over a step (canInterpolateInputs=false)".into(),
            })
        })
    }
}

/// `fmi2GetRealOutputDerivatives` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: *mut c_void,
    _vr: *const u32,
    _n: usize,
    _order: *const c_int,
    _v: *mut f64,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2GetRealOutputDerivatives", |_| {
            Err(Fail {
                status: Status::Error,
                message: "no output derivatives (maxOutputDerivativeOrder=0)".into(),
            })
        })
    }
}

/// `fmi2GetDirectionalDerivative` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: *mut c_void,
    _u: *const u32,
    _nu: usize,
    _z: *const u32,
    _nz: usize,
    _dv: *const f64,
    _dz: *mut f64,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2GetDirectionalDerivative", |_| {
            Err(Fail {
                status: Status::Error,
                message:
                    "directional derivatives are not provided (providesDirectionalDerivative=false)"
                        .into(),
            })
        })
    }
}

/// `fmi2GetFMUstate` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe { with(c, "fmi2GetFMUstate", |shell| state::get(&shell.inst, state)) }
}

/// `fmi2SetFMUstate` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: *mut c_void, state: *mut c_void) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2SetFMUstate", |shell| {
            state::set(&mut shell.inst, state)
        })
    }
}

/// `fmi2FreeFMUstate` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe { with(c, "fmi2FreeFMUstate", |_| state::free(state)) }
}

/// `fmi2SerializedFMUstateSize` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: *mut c_void,
    state: *mut c_void,
    size: *mut usize,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2SerializedFMUstateSize", |shell| {
            state::size(&shell.inst, state, size)
        })
    }
}

/// `fmi2SerializeFMUstate` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: *mut c_void,
    state: *mut c_void,
    bytes: *mut c_char,
    size: usize,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2SerializeFMUstate", |shell| {
            state::serialize(&shell.inst, state, bytes as *mut u8, size)
        })
    }
}

/// `fmi2DeSerializeFMUstate` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: *mut c_void,
    bytes: *const c_char,
    size: usize,
    state: *mut *mut c_void,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2DeSerializeFMUstate", |shell| {
            state::deserialize(&shell.inst, bytes as *const u8, size, state)
        })
    }
}

/// Model Exchange functions: exported so that importers which resolve every `fmi2*`
/// symbol can load the library; this FMU is co-simulation only, so each refuses.
fn model_exchange_only(call: &str) -> Fail {
    Fail {
        status: Status::Error,
        message: format!(
            "{call} is a Model Exchange function; this FMU supports co-simulation only"
        ),
    }
}

/// `fmi2EnterEventMode` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterEventMode(c: *mut c_void) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2EnterEventMode", |_| {
            Err(model_exchange_only("fmi2EnterEventMode"))
        })
    }
}
/// `fmi2NewDiscreteStates` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2NewDiscreteStates(c: *mut c_void, _info: *mut c_void) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2NewDiscreteStates", |_| {
            Err(model_exchange_only("fmi2NewDiscreteStates"))
        })
    }
}
/// `fmi2EnterContinuousTimeMode` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: *mut c_void) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2EnterContinuousTimeMode", |_| {
            Err(model_exchange_only("fmi2EnterContinuousTimeMode"))
        })
    }
}
/// `fmi2CompletedIntegratorStep` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    c: *mut c_void,
    _no_set: c_int,
    _enter: *mut c_int,
    _term: *mut c_int,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2CompletedIntegratorStep", |_| {
            Err(model_exchange_only("fmi2CompletedIntegratorStep"))
        })
    }
}
/// `fmi2SetTime` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetTime(c: *mut c_void, _t: f64) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2SetTime", |_| {
            Err(model_exchange_only("fmi2SetTime"))
        })
    }
}
/// `fmi2SetContinuousStates` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetContinuousStates(
    c: *mut c_void,
    _x: *const f64,
    _n: usize,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2SetContinuousStates", |_| {
            Err(model_exchange_only("fmi2SetContinuousStates"))
        })
    }
}
/// `fmi2GetDerivatives` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetDerivatives(c: *mut c_void, _x: *mut f64, _n: usize) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2GetDerivatives", |_| {
            Err(model_exchange_only("fmi2GetDerivatives"))
        })
    }
}
/// `fmi2GetEventIndicators` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetEventIndicators(
    c: *mut c_void,
    _x: *mut f64,
    _n: usize,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2GetEventIndicators", |_| {
            Err(model_exchange_only("fmi2GetEventIndicators"))
        })
    }
}
/// `fmi2GetContinuousStates` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetContinuousStates(
    c: *mut c_void,
    _x: *mut f64,
    _n: usize,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2GetContinuousStates", |_| {
            Err(model_exchange_only("fmi2GetContinuousStates"))
        })
    }
}
/// `fmi2GetNominalsOfContinuousStates` (FMI 2.0).
///
/// # Safety
/// FMI 2.0's contract for the importer: the instance pointer from `fmi2Instantiate` and
/// not yet freed, every array valid for its length, every string NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
    c: *mut c_void,
    _x: *mut f64,
    _n: usize,
) -> Fmi2Status {
    // SAFETY: the importer keeps FMI's contract for this call: `c` from Instantiate
    // and not yet freed, every array valid for its length.
    unsafe {
        with(c, "fmi2GetNominalsOfContinuousStates", |_| {
            Err(model_exchange_only("fmi2GetNominalsOfContinuousStates"))
        })
    }
}
