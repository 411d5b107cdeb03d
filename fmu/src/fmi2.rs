//! FMI 2.0 co-simulation entry points (types as in `fmi2TypesPlatform.h` /
//! `fmi2FunctionTypes.h`). Each function checks its pointers, catches panics, and turns a
//! refused call into `fmi2Error`/`fmi2Discard` with a logged reason. An `fmi2Error` moves the
//! instance to its error phase, from which `fmi2Reset` or `fmi2SetFMUstate` recover it.
#![allow(non_snake_case)]

use std::ffi::{c_char, c_int, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::ffi::{
    bad_pointer, c_string, code, entry_point, get_strings, get_values, set_strings, set_values,
    slice, text, Shell,
};
use crate::instance::{Fail, Instance, Status};
use crate::state;
use crate::variables::Type;
use crate::{resource_dir_from_uri, token_ok};

/// `fmi2Status` (0 OK … 5 Pending).
pub type Fmi2Status = c_int;
const FMI2_COSIMULATION: c_int = 1;

type Logger =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);

#[repr(C)]
/// `fmi2CallbackFunctions`: what the importer passes to `fmi2Instantiate`.
pub struct CallbackFunctions {
    /// The importer's logger.
    pub logger: Option<Logger>,
    /// The importer's allocator (unused: this FMU allocates with Rust's).
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    /// The importer's deallocator (unused).
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    /// Asynchronous step callback (unused: steps are synchronous).
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    /// Passed back to the logger.
    pub component_environment: *mut c_void,
}

#[no_mangle]
/// `fmi2GetTypesPlatform`: `"default"`.
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
/// `fmi2GetVersion`: `"2.0"`.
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
        let Some(dir) = unsafe { text(resource_location) }.and_then(|u| resource_dir_from_uri(&u))
        else {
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

entry_point! {
    /// `fmi2SetDebugLogging` (FMI 2.0).
    fn fmi2SetDebugLogging(on: c_int, n: usize, categories: *const *const c_char)
    |shell| {
        let cats = slice(categories, n).ok_or_else(|| bad_pointer("categories"))?;
        let names: Vec<String> = cats.iter().map(|p| text(*p).unwrap_or_default()).collect();
        shell.inst.set_debug_logging(on != 0, &names)
    }
}

entry_point! {
    /// `fmi2SetupExperiment` (FMI 2.0).
    fn fmi2SetupExperiment(_tol_defined: c_int, _tol: f64, start: f64, _stop_defined: c_int, _stop: f64)
    |shell| {
        shell.inst.setup_experiment(start)
    }
}

entry_point! {
    /// `fmi2EnterInitializationMode` (FMI 2.0).
    fn fmi2EnterInitializationMode()
    |shell| {
        let t = shell.inst.time();
        shell.inst.enter_initialization(t)
    }
}

entry_point! {
    /// `fmi2ExitInitializationMode` (FMI 2.0).
    fn fmi2ExitInitializationMode()
    |shell| {
        shell.inst.exit_initialization()
    }
}

entry_point! {
    /// `fmi2Terminate` (FMI 2.0).
    fn fmi2Terminate()
    |shell| shell.inst.terminate()
}

entry_point! {
    /// `fmi2Reset` (FMI 2.0).
    fn fmi2Reset()
    |shell| {
        shell.inst.reset();
        Ok(())
    }
}

/// The body of a numeric getter: [`get_values`] for the importer's type `T`.
///
/// # Safety
/// Called by an entry point under FMI's contract (arrays valid for their lengths).
unsafe fn get_numeric<T>(
    ty: Type,
    vr: *const u32,
    n: usize,
    values: *mut T,
    conv: impl Fn(f64) -> T,
) -> impl FnOnce(&mut Shell) -> Result<(), Fail> {
    move |shell| {
        // SAFETY: the arrays are valid for `n` (the entry point's contract).
        unsafe { get_values(&mut shell.inst, ty, vr, n, values, conv) }
    }
}

/// The body of a numeric setter: [`set_values`] from the importer's type `T`.
///
/// # Safety
/// Called by an entry point under FMI's contract (arrays valid for their lengths).
unsafe fn set_numeric<T: Copy>(
    ty: Type,
    vr: *const u32,
    n: usize,
    values: *const T,
    conv: impl Fn(T) -> f64,
) -> impl FnOnce(&mut Shell) -> Result<(), Fail> {
    move |shell| {
        // SAFETY: the arrays are valid for `n` (the entry point's contract).
        unsafe { set_values(&mut shell.inst, ty, vr, n, values, conv) }
    }
}

entry_point! {
    /// `fmi2GetReal` (FMI 2.0).
    fn fmi2GetReal(vr: *const u32, n: usize, values: *mut f64)
    get_numeric(Type::Real, vr, n, values, |x| x)
}
entry_point! {
    /// `fmi2GetInteger` (FMI 2.0).
    fn fmi2GetInteger(vr: *const u32, n: usize, values: *mut c_int)
    get_numeric(Type::Integer, vr, n, values, |x| {
        x as c_int
    })
}
entry_point! {
    /// `fmi2GetBoolean` (FMI 2.0).
    fn fmi2GetBoolean(vr: *const u32, n: usize, values: *mut c_int)
    get_numeric(Type::Boolean, vr, n, values, |x| {
        (x != 0.0) as c_int
    })
}
entry_point! {
    /// `fmi2SetReal` (FMI 2.0).
    fn fmi2SetReal(vr: *const u32, n: usize, values: *const f64)
    set_numeric(Type::Real, vr, n, values, |x| x)
}
entry_point! {
    /// `fmi2SetInteger` (FMI 2.0).
    fn fmi2SetInteger(vr: *const u32, n: usize, values: *const c_int)
    set_numeric(Type::Integer, vr, n, values, |x| {
        x as f64
    })
}
entry_point! {
    /// `fmi2SetBoolean` (FMI 2.0).
    fn fmi2SetBoolean(vr: *const u32, n: usize, values: *const c_int)
    set_numeric(Type::Boolean, vr, n, values, |x| {
        (x != 0) as u8 as f64
    })
}

entry_point! {
    /// `fmi2GetString` (FMI 2.0).
    fn fmi2GetString(vr: *const u32, n: usize, values: *mut *const c_char)
    |shell| {
        get_strings(shell, vr, n, values)
    }
}

entry_point! {
    /// `fmi2SetString` (FMI 2.0).
    fn fmi2SetString(vr: *const u32, n: usize, values: *const *const c_char)
    |shell| {
        set_strings(&mut shell.inst, vr, n, values)
    }
}

entry_point! {
    /// `fmi2DoStep` (FMI 2.0).
    fn fmi2DoStep(current: f64, h: f64, _no_set_prior: c_int)
    |shell| shell.inst.do_step(current, h)
}

entry_point! {
    /// `fmi2CancelStep` (FMI 2.0).
    fn fmi2CancelStep()
    |_| {
        Err(Fail {
            status: Status::Error,
            message: "steps are synchronous (canRunAsynchronuously=false): nothing to cancel"
                .into(),
        })
    }
}

entry_point! {
    /// `fmi2GetStatus` (FMI 2.0).
    fn fmi2GetStatus(kind: c_int, value: *mut c_int)
    |_| {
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
    }
}

entry_point! {
    /// `fmi2GetRealStatus` (FMI 2.0).
    fn fmi2GetRealStatus(kind: c_int, value: *mut f64)
    |shell| {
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
    }
}

entry_point! {
    /// `fmi2GetIntegerStatus` (FMI 2.0).
    fn fmi2GetIntegerStatus(kind: c_int, _value: *mut c_int)
    |_| {
        Err(Fail {
            status: Status::Discard,
            message: format!("no integer status (kind {kind})"),
        })
    }
}

entry_point! {
    /// `fmi2GetBooleanStatus` (FMI 2.0).
    fn fmi2GetBooleanStatus(kind: c_int, value: *mut c_int)
    |_| {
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
    }
}

entry_point! {
    /// `fmi2GetStringStatus` (FMI 2.0).
    fn fmi2GetStringStatus(kind: c_int, _value: *mut *const c_char)
    |_| {
        Err(Fail {
            status: Status::Discard,
            message: format!("no string status (kind {kind}): steps are synchronous"),
        })
    }
}

entry_point! {
    /// `fmi2SetRealInputDerivatives` (FMI 2.0).
    fn fmi2SetRealInputDerivatives(_vr: *const u32, _n: usize, _order: *const c_int, _v: *const f64)
    |_| {
        Err(Fail {
            status: Status::Error,
            message: "inputs are held constant over a step (canInterpolateInputs=false)".into(),
        })
    }
}

entry_point! {
    /// `fmi2GetRealOutputDerivatives` (FMI 2.0).
    fn fmi2GetRealOutputDerivatives(_vr: *const u32, _n: usize, _order: *const c_int, _v: *mut f64)
    |_| {
        Err(Fail {
            status: Status::Error,
            message: "no output derivatives (maxOutputDerivativeOrder=0)".into(),
        })
    }
}

entry_point! {
    /// `fmi2GetDirectionalDerivative` (FMI 2.0).
    fn fmi2GetDirectionalDerivative(_u: *const u32, _nu: usize, _z: *const u32, _nz: usize, _dv: *const f64, _dz: *mut f64)
    |_| {
        Err(Fail {
            status: Status::Error,
            message:
                "directional derivatives are not provided (providesDirectionalDerivative=false)"
                    .into(),
        })
    }
}

entry_point! {
    /// `fmi2GetFMUstate` (FMI 2.0).
    fn fmi2GetFMUstate(state: *mut *mut c_void)
    |shell| state::get(&shell.inst, state)
}

entry_point! {
    /// `fmi2SetFMUstate` (FMI 2.0).
    fn fmi2SetFMUstate(state: *mut c_void)
    |shell| {
        state::set(&mut shell.inst, state)
    }
}

entry_point! {
    /// `fmi2FreeFMUstate` (FMI 2.0).
    fn fmi2FreeFMUstate(state: *mut *mut c_void)
    |_| state::free(state)
}

entry_point! {
    /// `fmi2SerializedFMUstateSize` (FMI 2.0).
    fn fmi2SerializedFMUstateSize(state: *mut c_void, size: *mut usize)
    |shell| {
        state::size(&shell.inst, state, size)
    }
}

entry_point! {
    /// `fmi2SerializeFMUstate` (FMI 2.0).
    fn fmi2SerializeFMUstate(state: *mut c_void, bytes: *mut c_char, size: usize)
    |shell| {
        state::serialize(&shell.inst, state, bytes as *mut u8, size)
    }
}

entry_point! {
    /// `fmi2DeSerializeFMUstate` (FMI 2.0).
    fn fmi2DeSerializeFMUstate(bytes: *const c_char, size: usize, state: *mut *mut c_void)
    |shell| {
        state::deserialize(&shell.inst, bytes as *const u8, size, state)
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

entry_point! {
    /// `fmi2EnterEventMode` (FMI 2.0).
    fn fmi2EnterEventMode()
    |_| {
        Err(model_exchange_only("fmi2EnterEventMode"))
    }
}
entry_point! {
    /// `fmi2NewDiscreteStates` (FMI 2.0).
    fn fmi2NewDiscreteStates(_info: *mut c_void)
    |_| {
        Err(model_exchange_only("fmi2NewDiscreteStates"))
    }
}
entry_point! {
    /// `fmi2EnterContinuousTimeMode` (FMI 2.0).
    fn fmi2EnterContinuousTimeMode()
    |_| {
        Err(model_exchange_only("fmi2EnterContinuousTimeMode"))
    }
}
entry_point! {
    /// `fmi2CompletedIntegratorStep` (FMI 2.0).
    fn fmi2CompletedIntegratorStep(_no_set: c_int, _enter: *mut c_int, _term: *mut c_int)
    |_| {
        Err(model_exchange_only("fmi2CompletedIntegratorStep"))
    }
}
entry_point! {
    /// `fmi2SetTime` (FMI 2.0).
    fn fmi2SetTime(_t: f64)
    |_| {
        Err(model_exchange_only("fmi2SetTime"))
    }
}
entry_point! {
    /// `fmi2SetContinuousStates` (FMI 2.0).
    fn fmi2SetContinuousStates(_x: *const f64, _n: usize)
    |_| {
        Err(model_exchange_only("fmi2SetContinuousStates"))
    }
}
entry_point! {
    /// `fmi2GetDerivatives` (FMI 2.0).
    fn fmi2GetDerivatives(_x: *mut f64, _n: usize)
    |_| {
        Err(model_exchange_only("fmi2GetDerivatives"))
    }
}
entry_point! {
    /// `fmi2GetEventIndicators` (FMI 2.0).
    fn fmi2GetEventIndicators(_x: *mut f64, _n: usize)
    |_| {
        Err(model_exchange_only("fmi2GetEventIndicators"))
    }
}
entry_point! {
    /// `fmi2GetContinuousStates` (FMI 2.0).
    fn fmi2GetContinuousStates(_x: *mut f64, _n: usize)
    |_| {
        Err(model_exchange_only("fmi2GetContinuousStates"))
    }
}
entry_point! {
    /// `fmi2GetNominalsOfContinuousStates` (FMI 2.0).
    fn fmi2GetNominalsOfContinuousStates(_x: *mut f64, _n: usize)
    |_| {
        Err(model_exchange_only("fmi2GetNominalsOfContinuousStates"))
    }
}
