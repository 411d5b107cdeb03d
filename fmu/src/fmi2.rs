//! FMI 2.0 co-simulation entry points (types as in `fmi2TypesPlatform.h` /
//! `fmi2FunctionTypes.h`). Each function checks its pointers, catches panics, and turns a
//! refused call into `fmi2Error`/`fmi2Discard` with a logged reason. An `fmi2Error` moves the
//! instance to its error phase, from which `fmi2Reset` or `fmi2SetFMUstate` recover it.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::instance::{Fail, Instance, Phase, Status};
use crate::variables::Type;
use crate::{resource_dir, token_ok};

pub type Fmi2Status = c_int;
const OK: Fmi2Status = 0;
const ERROR: Fmi2Status = 3;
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

pub struct Component {
    inst: Instance,
    /// Keeps the strings `fmi2GetString` hands out alive until the next call.
    strings: Vec<CString>,
}

pub(crate) fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

pub(crate) unsafe fn text(p: *const c_char) -> Option<String> {
    if p.is_null() {
        None
    } else {
        Some(CStr::from_ptr(p).to_string_lossy().into_owned())
    }
}

pub(crate) unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        Some(std::slice::from_raw_parts(p, n))
    }
}

pub(crate) unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        Some(std::slice::from_raw_parts_mut(p, n))
    }
}

pub(crate) fn category(s: Status) -> &'static str {
    match s {
        Status::Discard => "logStatusDiscard",
        Status::Warning => "logStatusWarning",
        _ => "logStatusError",
    }
}

/// Runs `f` on the component behind `c`: null check, panic barrier, logging, error phase.
unsafe fn with(
    c: *mut c_void,
    call: &str,
    f: impl FnOnce(&mut Component) -> Result<(), Fail>,
) -> Fmi2Status {
    if c.is_null() {
        return ERROR;
    }
    let comp = &mut *(c as *mut Component);
    comp.inst.log(Status::Ok, "logCalls", call);
    let result = catch_unwind(AssertUnwindSafe(|| f(comp)));
    let fail = match result {
        Ok(Ok(())) => return OK,
        Ok(Err(fail)) => fail,
        Err(_) => Fail {
            status: Status::Error,
            message: format!("{call}: internal error (panic caught); please report it"),
        },
    };
    comp.inst.log(
        fail.status,
        category(fail.status),
        &format!("{call}: {}", fail.message),
    );
    if fail.status >= Status::Error {
        comp.inst.phase = Phase::Error;
    }
    fail.status as Fmi2Status
}

pub(crate) fn bad_pointer(what: &str) -> Fail {
    Fail {
        status: Status::Error,
        message: format!("{what} is a null pointer"),
    }
}

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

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
        let name = text(instance_name).unwrap_or_else(|| "tendon".into());
        let (logger, env) = if functions.is_null() {
            (None, std::ptr::null_mut())
        } else {
            ((*functions).logger, (*functions).component_environment)
        };
        let cname = c_string(&name);
        let log_fn = logger.map(|l| {
            let cname = cname.clone();
            Box::new(move |s: Status, cat: &str, msg: &str| {
                // The message is the format string (FMI 2: printf-like), so '%' is doubled;
                // importers that print it raw (Python ones) then still show the text.
                let (cat, msg) = (c_string(cat), c_string(&msg.replace('%', "%%")));
                l(env, cname.as_ptr(), s as c_int, cat.as_ptr(), msg.as_ptr());
            }) as crate::instance::LogFn
        });
        let report = |m: &str| {
            if let Some(l) = logger {
                let msg = c_string(&format!("fmi2Instantiate: {m}").replace('%', "%%"));
                l(
                    env,
                    cname.as_ptr(),
                    Status::Error as c_int,
                    c"logStatusError".as_ptr(),
                    msg.as_ptr(),
                );
            }
        };
        if fmu_type != FMI2_COSIMULATION {
            report("this FMU supports co-simulation only (fmuType must be fmi2CoSimulation)");
            return std::ptr::null_mut();
        }
        let Some(dir) = text(resource_location).and_then(|u| resource_dir(&u)) else {
            report("fmuResourceLocation is missing or not a file URI");
            return std::ptr::null_mut();
        };
        let guid = text(guid);
        if !token_ok(guid.as_deref()) {
            report("fmuGUID is missing");
            return std::ptr::null_mut();
        }
        match Instance::new(&name, dir, guid.as_deref(), log_fn, logging_on != 0) {
            Ok(inst) => Box::into_raw(Box::new(Component {
                inst,
                strings: Vec::new(),
            })) as *mut c_void,
            Err(fail) => {
                report(&fail.message);
                std::ptr::null_mut()
            }
        }
    }));
    r.unwrap_or(std::ptr::null_mut())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    if !c.is_null() {
        let _ = catch_unwind(AssertUnwindSafe(|| {
            drop(Box::from_raw(c as *mut Component))
        }));
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    on: c_int,
    n: usize,
    categories: *const *const c_char,
) -> Fmi2Status {
    with(c, "fmi2SetDebugLogging", |comp| {
        let cats = slice(categories, n).ok_or_else(|| bad_pointer("categories"))?;
        let names: Vec<String> = cats.iter().map(|p| text(*p).unwrap_or_default()).collect();
        comp.inst.set_debug_logging(on != 0, &names)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    _tol_defined: c_int,
    _tol: f64,
    start: f64,
    _stop_defined: c_int,
    _stop: f64,
) -> Fmi2Status {
    with(c, "fmi2SetupExperiment", |comp| {
        comp.inst.setup_experiment(start)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> Fmi2Status {
    with(c, "fmi2EnterInitializationMode", |comp| {
        let t = comp.inst.time();
        comp.inst.enter_initialization(t)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> Fmi2Status {
    with(c, "fmi2ExitInitializationMode", |comp| {
        comp.inst.exit_initialization()
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> Fmi2Status {
    with(c, "fmi2Terminate", |comp| comp.inst.terminate())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> Fmi2Status {
    with(c, "fmi2Reset", |comp| {
        comp.inst.reset();
        Ok(())
    })
}

unsafe fn get_numeric<T: Copy>(
    c: *mut c_void,
    call: &str,
    ty: Type,
    vr: *const u32,
    n: usize,
    values: *mut T,
    conv: impl Fn(f64) -> T,
) -> Fmi2Status {
    with(c, call, |comp| {
        let vrs = slice(vr, n).ok_or_else(|| bad_pointer("vr"))?;
        let out = slice_mut(values, n).ok_or_else(|| bad_pointer("value"))?;
        let mut buf = vec![0.0; n];
        comp.inst.get(ty, vrs, &mut buf)?;
        for (o, x) in out.iter_mut().zip(buf) {
            *o = conv(x);
        }
        Ok(())
    })
}

unsafe fn set_numeric<T: Copy>(
    c: *mut c_void,
    call: &str,
    ty: Type,
    vr: *const u32,
    n: usize,
    values: *const T,
    conv: impl Fn(T) -> f64,
) -> Fmi2Status {
    with(c, call, |comp| {
        let vrs = slice(vr, n).ok_or_else(|| bad_pointer("vr"))?;
        let vals = slice(values, n).ok_or_else(|| bad_pointer("value"))?;
        let buf: Vec<f64> = vals.iter().map(|v| conv(*v)).collect();
        comp.inst.set(ty, vrs, &buf)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *mut f64,
) -> Fmi2Status {
    get_numeric(c, "fmi2GetReal", Type::Real, vr, n, values, |x| x)
}
#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *mut c_int,
) -> Fmi2Status {
    get_numeric(c, "fmi2GetInteger", Type::Integer, vr, n, values, |x| {
        x as c_int
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *mut c_int,
) -> Fmi2Status {
    get_numeric(c, "fmi2GetBoolean", Type::Boolean, vr, n, values, |x| {
        (x != 0.0) as c_int
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *const f64,
) -> Fmi2Status {
    set_numeric(c, "fmi2SetReal", Type::Real, vr, n, values, |x| x)
}
#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *const c_int,
) -> Fmi2Status {
    set_numeric(c, "fmi2SetInteger", Type::Integer, vr, n, values, |x| {
        x as f64
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *const c_int,
) -> Fmi2Status {
    set_numeric(c, "fmi2SetBoolean", Type::Boolean, vr, n, values, |x| {
        (x != 0) as u8 as f64
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *mut *const c_char,
) -> Fmi2Status {
    with(c, "fmi2GetString", |comp| {
        let vrs = slice(vr, n).ok_or_else(|| bad_pointer("vr"))?;
        let out = slice_mut(values, n).ok_or_else(|| bad_pointer("value"))?;
        comp.inst.require_phase(
            "fmi2GetString",
            &[
                Phase::Instantiated,
                Phase::Initialization,
                Phase::StepComplete,
                Phase::Terminated,
            ],
        )?;
        let mut strings = Vec::new();
        for vr in vrs {
            strings.push(c_string(&comp.inst.get_string(*vr)?));
        }
        for (o, s) in out.iter_mut().zip(&strings) {
            *o = s.as_ptr();
        }
        comp.strings = strings;
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *const *const c_char,
) -> Fmi2Status {
    with(c, "fmi2SetString", |comp| {
        let vrs = slice(vr, n).ok_or_else(|| bad_pointer("vr"))?;
        let vals = slice(values, n).ok_or_else(|| bad_pointer("value"))?;
        let mut strings = Vec::new();
        for p in vals {
            strings.push(text(*p).ok_or_else(|| bad_pointer("string value"))?);
        }
        comp.inst.set_string(vrs, &strings)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: *mut c_void,
    current: f64,
    h: f64,
    _no_set_prior: c_int,
) -> Fmi2Status {
    with(c, "fmi2DoStep", |comp| comp.inst.do_step(current, h))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: *mut c_void) -> Fmi2Status {
    with(c, "fmi2CancelStep", |_| {
        Err(Fail {
            status: Status::Error,
            message: "steps are synchronous (canRunAsynchronuously=false): nothing to cancel"
                .into(),
        })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: *mut c_void,
    kind: c_int,
    value: *mut c_int,
) -> Fmi2Status {
    with(c, "fmi2GetStatus", |_| {
        if value.is_null() {
            return Err(bad_pointer("value"));
        }
        if kind == 0 {
            *value = OK; // fmi2DoStepStatus: steps are synchronous, the last one is done.
            Ok(())
        } else {
            Err(Fail {
                status: Status::Discard,
                message: format!("status kind {kind} is not an fmi2Status query"),
            })
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: *mut c_void,
    kind: c_int,
    value: *mut f64,
) -> Fmi2Status {
    with(c, "fmi2GetRealStatus", |comp| {
        if value.is_null() {
            return Err(bad_pointer("value"));
        }
        if kind == 2 {
            *value = comp.inst.time(); // fmi2LastSuccessfulTime
            Ok(())
        } else {
            Err(Fail {
                status: Status::Discard,
                message: format!("status kind {kind} is not an fmi2Real status"),
            })
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: *mut c_void,
    kind: c_int,
    _value: *mut c_int,
) -> Fmi2Status {
    with(c, "fmi2GetIntegerStatus", |_| {
        Err(Fail {
            status: Status::Discard,
            message: format!("no integer status (kind {kind})"),
        })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: *mut c_void,
    kind: c_int,
    value: *mut c_int,
) -> Fmi2Status {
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

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: *mut c_void,
    kind: c_int,
    _value: *mut *const c_char,
) -> Fmi2Status {
    with(c, "fmi2GetStringStatus", |_| {
        Err(Fail {
            status: Status::Discard,
            message: format!("no string status (kind {kind}): steps are synchronous"),
        })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: *mut c_void,
    _vr: *const u32,
    _n: usize,
    _order: *const c_int,
    _v: *const f64,
) -> Fmi2Status {
    with(c, "fmi2SetRealInputDerivatives", |_| {
        Err(Fail {
            status: Status::Error,
            message: "inputs are held constant over a step (canInterpolateInputs=false)".into(),
        })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: *mut c_void,
    _vr: *const u32,
    _n: usize,
    _order: *const c_int,
    _v: *mut f64,
) -> Fmi2Status {
    with(c, "fmi2GetRealOutputDerivatives", |_| {
        Err(Fail {
            status: Status::Error,
            message: "no output derivatives (maxOutputDerivativeOrder=0)".into(),
        })
    })
}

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
    with(c, "fmi2GetDirectionalDerivative", |_| {
        Err(Fail {
            status: Status::Error,
            message:
                "directional derivatives are not provided (providesDirectionalDerivative=false)"
                    .into(),
        })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Fmi2Status {
    with(c, "fmi2GetFMUstate", |comp| {
        crate::state_ffi::get(&comp.inst, state)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: *mut c_void, state: *mut c_void) -> Fmi2Status {
    with(c, "fmi2SetFMUstate", |comp| {
        crate::state_ffi::set(&mut comp.inst, state)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Fmi2Status {
    with(c, "fmi2FreeFMUstate", |_| crate::state_ffi::free(state))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: *mut c_void,
    state: *mut c_void,
    size: *mut usize,
) -> Fmi2Status {
    with(c, "fmi2SerializedFMUstateSize", |comp| {
        crate::state_ffi::size(&comp.inst, state, size)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: *mut c_void,
    state: *mut c_void,
    bytes: *mut c_char,
    size: usize,
) -> Fmi2Status {
    with(c, "fmi2SerializeFMUstate", |comp| {
        crate::state_ffi::serialize(&comp.inst, state, bytes as *mut u8, size)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: *mut c_void,
    bytes: *const c_char,
    size: usize,
    state: *mut *mut c_void,
) -> Fmi2Status {
    with(c, "fmi2DeSerializeFMUstate", |comp| {
        crate::state_ffi::deserialize(&comp.inst, bytes as *const u8, size, state)
    })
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

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterEventMode(c: *mut c_void) -> Fmi2Status {
    with(c, "fmi2EnterEventMode", |_| {
        Err(model_exchange_only("fmi2EnterEventMode"))
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi2NewDiscreteStates(c: *mut c_void, _info: *mut c_void) -> Fmi2Status {
    with(c, "fmi2NewDiscreteStates", |_| {
        Err(model_exchange_only("fmi2NewDiscreteStates"))
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: *mut c_void) -> Fmi2Status {
    with(c, "fmi2EnterContinuousTimeMode", |_| {
        Err(model_exchange_only("fmi2EnterContinuousTimeMode"))
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    c: *mut c_void,
    _no_set: c_int,
    _enter: *mut c_int,
    _term: *mut c_int,
) -> Fmi2Status {
    with(c, "fmi2CompletedIntegratorStep", |_| {
        Err(model_exchange_only("fmi2CompletedIntegratorStep"))
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi2SetTime(c: *mut c_void, _t: f64) -> Fmi2Status {
    with(c, "fmi2SetTime", |_| {
        Err(model_exchange_only("fmi2SetTime"))
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi2SetContinuousStates(
    c: *mut c_void,
    _x: *const f64,
    _n: usize,
) -> Fmi2Status {
    with(c, "fmi2SetContinuousStates", |_| {
        Err(model_exchange_only("fmi2SetContinuousStates"))
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi2GetDerivatives(c: *mut c_void, _x: *mut f64, _n: usize) -> Fmi2Status {
    with(c, "fmi2GetDerivatives", |_| {
        Err(model_exchange_only("fmi2GetDerivatives"))
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi2GetEventIndicators(
    c: *mut c_void,
    _x: *mut f64,
    _n: usize,
) -> Fmi2Status {
    with(c, "fmi2GetEventIndicators", |_| {
        Err(model_exchange_only("fmi2GetEventIndicators"))
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi2GetContinuousStates(
    c: *mut c_void,
    _x: *mut f64,
    _n: usize,
) -> Fmi2Status {
    with(c, "fmi2GetContinuousStates", |_| {
        Err(model_exchange_only("fmi2GetContinuousStates"))
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
    c: *mut c_void,
    _x: *mut f64,
    _n: usize,
) -> Fmi2Status {
    with(c, "fmi2GetNominalsOfContinuousStates", |_| {
        Err(model_exchange_only("fmi2GetNominalsOfContinuousStates"))
    })
}
