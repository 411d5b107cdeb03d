//! FMI 3.0 co-simulation entry points (types as in `fmi3PlatformTypes.h` /
//! `fmi3FunctionTypes.h`). Every function of `fmi3Functions.h` is exported, the Model
//! Exchange and Scheduled Execution ones included (importers look them all up); those this
//! FMU does not support log why and return `fmi3Error`. Same guarantees as the FMI 2 layer:
//! pointer checks, a panic barrier, logged reasons, an error phase left by Reset.
#![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]

use std::ffi::{c_char, c_int, c_void, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::fmi2::{bad_pointer, c_string, category, slice, slice_mut, text};
use crate::instance::{Fail, Instance, Phase, Status};
use crate::variables::{Causality, Source, Type};
use crate::{resource_dir, token_ok};

pub type Fmi3Status = c_int;
const OK: Fmi3Status = 0;
const ERROR: Fmi3Status = 3;

type LogMessage = unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char);
type Vr = u32;

pub struct Instance3 {
    inst: Instance,
    strings: Vec<CString>,
}

unsafe fn with(
    c: *mut c_void,
    call: &str,
    f: impl FnOnce(&mut Instance3) -> Result<(), Fail>,
) -> Fmi3Status {
    if c.is_null() {
        return ERROR;
    }
    let comp = &mut *(c as *mut Instance3);
    comp.inst.log(Status::Ok, "logCalls", call);
    let fail = match catch_unwind(AssertUnwindSafe(|| f(comp))) {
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
    fail.status as Fmi3Status
}

fn unsupported(what: &str) -> Fail {
    Fail {
        status: Status::Error,
        message: format!("{what} is not supported by this co-simulation FMU"),
    }
}

#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    c: *mut c_void,
    on: bool,
    n: usize,
    categories: *const *const c_char,
) -> Fmi3Status {
    with(c, "fmi3SetDebugLogging", |comp| {
        let cats = slice(categories, n).ok_or_else(|| bad_pointer("categories"))?;
        let names: Vec<String> = cats.iter().map(|p| text(*p).unwrap_or_default()).collect();
        comp.inst.set_debug_logging(on, &names)
    })
}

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
        let name = text(instance_name).unwrap_or_else(|| "tendon".into());
        let log_fn = log_message.map(|l| {
            Box::new(move |s: Status, cat: &str, msg: &str| {
                let (cat, msg) = (c_string(cat), c_string(msg));
                l(env, s as c_int, cat.as_ptr(), msg.as_ptr());
            }) as crate::instance::LogFn
        });
        let report = |m: &str| {
            if let Some(l) = log_message {
                let msg = c_string(&format!("fmi3InstantiateCoSimulation: {m}"));
                l(
                    env,
                    Status::Error as c_int,
                    c"logStatusError".as_ptr(),
                    msg.as_ptr(),
                );
            }
        };
        if event_mode_used {
            report("event mode is not supported (hasEventMode=false)");
            return std::ptr::null_mut();
        }
        let Some(dir) = text(resource_path).and_then(|p| resource_dir(&p)) else {
            report("resourcePath is missing or not an absolute path");
            return std::ptr::null_mut();
        };
        let token = text(token);
        if !token_ok(token.as_deref()) {
            report("instantiationToken is missing");
            return std::ptr::null_mut();
        }
        match Instance::new(&name, dir, token.as_deref(), log_fn, logging_on) {
            Ok(inst) => Box::into_raw(Box::new(Instance3 {
                inst,
                strings: Vec::new(),
            })) as *mut c_void,
            Err(fail) => {
                report(&fail.message);
                std::ptr::null_mut()
            }
        }
    }))
    .unwrap_or(std::ptr::null_mut())
}

unsafe fn refuse_instantiation(
    log_message: Option<LogMessage>,
    env: *mut c_void,
    what: &str,
) -> *mut c_void {
    if let Some(l) = log_message {
        let msg = c_string(&format!("{what}: this FMU supports co-simulation only"));
        l(
            env,
            Status::Error as c_int,
            c"logStatusError".as_ptr(),
            msg.as_ptr(),
        );
    }
    std::ptr::null_mut()
}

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
    refuse_instantiation(log, env, "fmi3InstantiateModelExchange")
}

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
    refuse_instantiation(log, env, "fmi3InstantiateScheduledExecution")
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(c: *mut c_void) {
    if !c.is_null() {
        let _ = catch_unwind(AssertUnwindSafe(|| {
            drop(Box::from_raw(c as *mut Instance3))
        }));
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    c: *mut c_void,
    _tol_defined: bool,
    _tol: f64,
    start: f64,
    _stop_defined: bool,
    _stop: f64,
) -> Fmi3Status {
    with(c, "fmi3EnterInitializationMode", |comp| {
        comp.inst.enter_initialization(start)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(c: *mut c_void) -> Fmi3Status {
    with(c, "fmi3ExitInitializationMode", |comp| {
        comp.inst.exit_initialization()
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterEventMode(c: *mut c_void) -> Fmi3Status {
    with(c, "fmi3EnterEventMode", |_| Err(unsupported("event mode")))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(c: *mut c_void) -> Fmi3Status {
    with(c, "fmi3Terminate", |comp| comp.inst.terminate())
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(c: *mut c_void) -> Fmi3Status {
    with(c, "fmi3Reset", |comp| {
        comp.inst.reset();
        Ok(())
    })
}

unsafe fn get_numeric<T: Copy>(
    c: *mut c_void,
    call: &str,
    ty: Type,
    vr: *const Vr,
    n: usize,
    values: *mut T,
    nv: usize,
    conv: impl Fn(f64) -> T,
) -> Fmi3Status {
    with(c, call, |comp| {
        if nv != n {
            return Err(Fail {
                status: Status::Error,
                message: format!(
                    "nValues = {nv} but {n} value references (all variables are scalars)"
                ),
            });
        }
        let vrs = slice(vr, n).ok_or_else(|| bad_pointer("valueReferences"))?;
        let out = slice_mut(values, n).ok_or_else(|| bad_pointer("values"))?;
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
    vr: *const Vr,
    n: usize,
    values: *const T,
    nv: usize,
    conv: impl Fn(T) -> f64,
) -> Fmi3Status {
    with(c, call, |comp| {
        if nv != n {
            return Err(Fail {
                status: Status::Error,
                message: format!(
                    "nValues = {nv} but {n} value references (all variables are scalars)"
                ),
            });
        }
        let vrs = slice(vr, n).ok_or_else(|| bad_pointer("valueReferences"))?;
        let vals = slice(values, n).ok_or_else(|| bad_pointer("values"))?;
        let buf: Vec<f64> = vals.iter().map(|v| conv(*v)).collect();
        comp.inst.set(ty, vrs, &buf)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(
    c: *mut c_void,
    vr: *const Vr,
    n: usize,
    values: *mut f64,
    nv: usize,
) -> Fmi3Status {
    get_numeric(c, "fmi3GetFloat64", Type::Real, vr, n, values, nv, |x| x)
}
#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(
    c: *mut c_void,
    vr: *const Vr,
    n: usize,
    values: *const f64,
    nv: usize,
) -> Fmi3Status {
    set_numeric(c, "fmi3SetFloat64", Type::Real, vr, n, values, nv, |x| x)
}
#[no_mangle]
pub unsafe extern "C" fn fmi3GetInt32(
    c: *mut c_void,
    vr: *const Vr,
    n: usize,
    values: *mut i32,
    nv: usize,
) -> Fmi3Status {
    get_numeric(c, "fmi3GetInt32", Type::Integer, vr, n, values, nv, |x| {
        x as i32
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi3SetInt32(
    c: *mut c_void,
    vr: *const Vr,
    n: usize,
    values: *const i32,
    nv: usize,
) -> Fmi3Status {
    set_numeric(c, "fmi3SetInt32", Type::Integer, vr, n, values, nv, |x| {
        x as f64
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi3GetBoolean(
    c: *mut c_void,
    vr: *const Vr,
    n: usize,
    values: *mut bool,
    nv: usize,
) -> Fmi3Status {
    get_numeric(c, "fmi3GetBoolean", Type::Boolean, vr, n, values, nv, |x| {
        x != 0.0
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi3SetBoolean(
    c: *mut c_void,
    vr: *const Vr,
    n: usize,
    values: *const bool,
    nv: usize,
) -> Fmi3Status {
    set_numeric(c, "fmi3SetBoolean", Type::Boolean, vr, n, values, nv, |x| {
        x as u8 as f64
    })
}

/// Getters and setters of types this FMU has no variables of: fine for zero references,
/// an error naming the first reference otherwise.
macro_rules! no_variables_of_type {
    ($($get:ident, $set:ident, $t:ty);* $(;)?) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $get(c: *mut c_void, vr: *const Vr, n: usize, _values: *mut $t, _nv: usize) -> Fmi3Status {
            with(c, stringify!($get), |comp| no_such(comp, vr, n, stringify!($t)))
        }
        #[no_mangle]
        pub unsafe extern "C" fn $set(c: *mut c_void, vr: *const Vr, n: usize, _values: *const $t, _nv: usize) -> Fmi3Status {
            with(c, stringify!($set), |comp| no_such(comp, vr, n, stringify!($t)))
        }
    )*};
}

unsafe fn no_such(comp: &Instance3, vr: *const Vr, n: usize, ty: &str) -> Result<(), Fail> {
    let vrs = slice(vr, n).ok_or_else(|| bad_pointer("valueReferences"))?;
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

#[no_mangle]
pub unsafe extern "C" fn fmi3GetString(
    c: *mut c_void,
    vr: *const Vr,
    n: usize,
    values: *mut *const c_char,
    nv: usize,
) -> Fmi3Status {
    with(c, "fmi3GetString", |comp| {
        if nv != n {
            return Err(Fail {
                status: Status::Error,
                message: format!("nValues = {nv} but {n} value references"),
            });
        }
        let vrs = slice(vr, n).ok_or_else(|| bad_pointer("valueReferences"))?;
        let out = slice_mut(values, n).ok_or_else(|| bad_pointer("values"))?;
        comp.inst.require_phase(
            "fmi3GetString",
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
pub unsafe extern "C" fn fmi3SetString(
    c: *mut c_void,
    vr: *const Vr,
    n: usize,
    values: *const *const c_char,
    nv: usize,
) -> Fmi3Status {
    with(c, "fmi3SetString", |comp| {
        if nv != n {
            return Err(Fail {
                status: Status::Error,
                message: format!("nValues = {nv} but {n} value references"),
            });
        }
        let vrs = slice(vr, n).ok_or_else(|| bad_pointer("valueReferences"))?;
        let vals = slice(values, n).ok_or_else(|| bad_pointer("values"))?;
        let mut strings = Vec::new();
        for p in vals {
            strings.push(text(*p).ok_or_else(|| bad_pointer("string value"))?);
        }
        comp.inst.set_string(vrs, &strings)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetBinary(
    c: *mut c_void,
    vr: *const Vr,
    n: usize,
    _sizes: *mut usize,
    _values: *mut *const u8,
    _nv: usize,
) -> Fmi3Status {
    with(c, "fmi3GetBinary", |comp| no_such(comp, vr, n, "Binary"))
}
#[no_mangle]
pub unsafe extern "C" fn fmi3SetBinary(
    c: *mut c_void,
    vr: *const Vr,
    n: usize,
    _sizes: *const usize,
    _values: *const *const u8,
    _nv: usize,
) -> Fmi3Status {
    with(c, "fmi3SetBinary", |comp| no_such(comp, vr, n, "Binary"))
}
#[no_mangle]
pub unsafe extern "C" fn fmi3GetClock(
    c: *mut c_void,
    vr: *const Vr,
    n: usize,
    _values: *mut bool,
) -> Fmi3Status {
    with(c, "fmi3GetClock", |comp| no_such(comp, vr, n, "Clock"))
}
#[no_mangle]
pub unsafe extern "C" fn fmi3SetClock(
    c: *mut c_void,
    vr: *const Vr,
    n: usize,
    _values: *const bool,
) -> Fmi3Status {
    with(c, "fmi3SetClock", |comp| no_such(comp, vr, n, "Clock"))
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

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
    c: *mut c_void,
    vr: Vr,
    n: *mut usize,
) -> Fmi3Status {
    with(c, "fmi3GetNumberOfVariableDependencies", |comp| {
        if n.is_null() {
            return Err(bad_pointer("nDependencies"));
        }
        *n = dependencies(&comp.inst, vr)?.len();
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetVariableDependencies(
    c: *mut c_void,
    dependent: Vr,
    element_dependent: *mut usize,
    independents: *mut Vr,
    element_independents: *mut usize,
    kinds: *mut c_int,
    n: usize,
) -> Fmi3Status {
    with(c, "fmi3GetVariableDependencies", |comp| {
        let deps = dependencies(&comp.inst, dependent)?;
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
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(c: *mut c_void, state: *mut *mut c_void) -> Fmi3Status {
    with(c, "fmi3GetFMUState", |comp| {
        crate::state_ffi::get(&comp.inst, state)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(c: *mut c_void, state: *mut c_void) -> Fmi3Status {
    with(c, "fmi3SetFMUState", |comp| {
        crate::state_ffi::set(&mut comp.inst, state)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(c: *mut c_void, state: *mut *mut c_void) -> Fmi3Status {
    with(c, "fmi3FreeFMUState", |_| crate::state_ffi::free(state))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    c: *mut c_void,
    state: *mut c_void,
    size: *mut usize,
) -> Fmi3Status {
    with(c, "fmi3SerializedFMUStateSize", |comp| {
        crate::state_ffi::size(&comp.inst, state, size)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    c: *mut c_void,
    state: *mut c_void,
    bytes: *mut u8,
    size: usize,
) -> Fmi3Status {
    with(c, "fmi3SerializeFMUState", |comp| {
        crate::state_ffi::serialize(&comp.inst, state, bytes, size)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    c: *mut c_void,
    bytes: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> Fmi3Status {
    with(c, "fmi3DeserializeFMUState", |comp| {
        crate::state_ffi::deserialize(&comp.inst, bytes, size, state)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
    c: *mut c_void,
    _u: *const Vr,
    _nu: usize,
    _k: *const Vr,
    _nk: usize,
    _seed: *const f64,
    _ns: usize,
    _sens: *mut f64,
    _nsens: usize,
) -> Fmi3Status {
    with(c, "fmi3GetDirectionalDerivative", |_| {
        Err(unsupported(
            "directional derivatives (providesDirectionalDerivatives=false)",
        ))
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi3GetAdjointDerivative(
    c: *mut c_void,
    _u: *const Vr,
    _nu: usize,
    _k: *const Vr,
    _nk: usize,
    _seed: *const f64,
    _ns: usize,
    _sens: *mut f64,
    _nsens: usize,
) -> Fmi3Status {
    with(c, "fmi3GetAdjointDerivative", |_| {
        Err(unsupported(
            "adjoint derivatives (providesAdjointDerivatives=false)",
        ))
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterConfigurationMode(c: *mut c_void) -> Fmi3Status {
    with(c, "fmi3EnterConfigurationMode", |_| {
        Err(unsupported("configuration mode (no structural parameters)"))
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi3ExitConfigurationMode(c: *mut c_void) -> Fmi3Status {
    with(c, "fmi3ExitConfigurationMode", |_| {
        Err(unsupported("configuration mode (no structural parameters)"))
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi3GetIntervalDecimal(
    c: *mut c_void,
    _vr: *const Vr,
    _n: usize,
    _i: *mut f64,
    _q: *mut c_int,
) -> Fmi3Status {
    with(c, "fmi3GetIntervalDecimal", |_| Err(unsupported("clocks")))
}
#[no_mangle]
pub unsafe extern "C" fn fmi3GetIntervalFraction(
    c: *mut c_void,
    _vr: *const Vr,
    _n: usize,
    _cnt: *mut u64,
    _res: *mut u64,
    _q: *mut c_int,
) -> Fmi3Status {
    with(c, "fmi3GetIntervalFraction", |_| Err(unsupported("clocks")))
}
#[no_mangle]
pub unsafe extern "C" fn fmi3GetShiftDecimal(
    c: *mut c_void,
    _vr: *const Vr,
    _n: usize,
    _s: *mut f64,
) -> Fmi3Status {
    with(c, "fmi3GetShiftDecimal", |_| Err(unsupported("clocks")))
}
#[no_mangle]
pub unsafe extern "C" fn fmi3GetShiftFraction(
    c: *mut c_void,
    _vr: *const Vr,
    _n: usize,
    _cnt: *mut u64,
    _res: *mut u64,
) -> Fmi3Status {
    with(c, "fmi3GetShiftFraction", |_| Err(unsupported("clocks")))
}
#[no_mangle]
pub unsafe extern "C" fn fmi3SetIntervalDecimal(
    c: *mut c_void,
    _vr: *const Vr,
    _n: usize,
    _i: *const f64,
) -> Fmi3Status {
    with(c, "fmi3SetIntervalDecimal", |_| Err(unsupported("clocks")))
}
#[no_mangle]
pub unsafe extern "C" fn fmi3SetIntervalFraction(
    c: *mut c_void,
    _vr: *const Vr,
    _n: usize,
    _cnt: *const u64,
    _res: *const u64,
) -> Fmi3Status {
    with(c, "fmi3SetIntervalFraction", |_| Err(unsupported("clocks")))
}
#[no_mangle]
pub unsafe extern "C" fn fmi3SetShiftDecimal(
    c: *mut c_void,
    _vr: *const Vr,
    _n: usize,
    _s: *const f64,
) -> Fmi3Status {
    with(c, "fmi3SetShiftDecimal", |_| Err(unsupported("clocks")))
}
#[no_mangle]
pub unsafe extern "C" fn fmi3SetShiftFraction(
    c: *mut c_void,
    _vr: *const Vr,
    _n: usize,
    _cnt: *const u64,
    _res: *const u64,
) -> Fmi3Status {
    with(c, "fmi3SetShiftFraction", |_| Err(unsupported("clocks")))
}
#[no_mangle]
pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(c: *mut c_void) -> Fmi3Status {
    with(c, "fmi3EvaluateDiscreteStates", |_| {
        Err(unsupported("event mode"))
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
    c: *mut c_void,
    _a: *mut bool,
    _b: *mut bool,
    _d: *mut bool,
    _e: *mut bool,
    _f: *mut bool,
    _t: *mut f64,
) -> Fmi3Status {
    with(c, "fmi3UpdateDiscreteStates", |_| {
        Err(unsupported("event mode"))
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(c: *mut c_void) -> Fmi3Status {
    with(c, "fmi3EnterContinuousTimeMode", |_| {
        Err(unsupported("model exchange"))
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
    c: *mut c_void,
    _no_set: bool,
    _enter: *mut bool,
    _term: *mut bool,
) -> Fmi3Status {
    with(c, "fmi3CompletedIntegratorStep", |_| {
        Err(unsupported("model exchange"))
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi3SetTime(c: *mut c_void, _t: f64) -> Fmi3Status {
    with(c, "fmi3SetTime", |_| Err(unsupported("model exchange")))
}
#[no_mangle]
pub unsafe extern "C" fn fmi3SetContinuousStates(
    c: *mut c_void,
    _x: *const f64,
    _n: usize,
) -> Fmi3Status {
    with(c, "fmi3SetContinuousStates", |_| {
        Err(unsupported("model exchange"))
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
    c: *mut c_void,
    _x: *mut f64,
    _n: usize,
) -> Fmi3Status {
    with(c, "fmi3GetContinuousStateDerivatives", |_| {
        Err(unsupported("model exchange"))
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi3GetEventIndicators(
    c: *mut c_void,
    _x: *mut f64,
    _n: usize,
) -> Fmi3Status {
    with(c, "fmi3GetEventIndicators", |_| {
        Err(unsupported("model exchange"))
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi3GetContinuousStates(
    c: *mut c_void,
    _x: *mut f64,
    _n: usize,
) -> Fmi3Status {
    with(c, "fmi3GetContinuousStates", |_| {
        Err(unsupported("model exchange"))
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
    c: *mut c_void,
    _x: *mut f64,
    _n: usize,
) -> Fmi3Status {
    with(c, "fmi3GetNominalsOfContinuousStates", |_| {
        Err(unsupported("model exchange"))
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
    c: *mut c_void,
    n: *mut usize,
) -> Fmi3Status {
    with(c, "fmi3GetNumberOfEventIndicators", |_| {
        if n.is_null() {
            return Err(bad_pointer("nEventIndicators"));
        }
        *n = 0;
        Ok(())
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
    c: *mut c_void,
    n: *mut usize,
) -> Fmi3Status {
    with(c, "fmi3GetNumberOfContinuousStates", |_| {
        if n.is_null() {
            return Err(bad_pointer("nContinuousStates"));
        }
        *n = 0;
        Ok(())
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterStepMode(c: *mut c_void) -> Fmi3Status {
    with(c, "fmi3EnterStepMode", |_| {
        Err(unsupported(
            "event mode (step mode is entered by ExitInitializationMode)",
        ))
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi3GetOutputDerivatives(
    c: *mut c_void,
    _vr: *const Vr,
    _n: usize,
    _orders: *const i32,
    _v: *mut f64,
    _nv: usize,
) -> Fmi3Status {
    with(c, "fmi3GetOutputDerivatives", |_| {
        Err(unsupported(
            "output derivatives (maxOutputDerivativeOrder=0)",
        ))
    })
}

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
    let status = with(c, "fmi3DoStep", |comp| {
        if event_handling_needed.is_null()
            || terminate_simulation.is_null()
            || early_return.is_null()
            || last_successful_time.is_null()
        {
            return Err(bad_pointer("an output argument of fmi3DoStep"));
        }
        comp.inst.do_step(current, h)
    });
    if !c.is_null() {
        let comp = &*(c as *const Instance3);
        if !event_handling_needed.is_null() {
            *event_handling_needed = false;
        }
        if !terminate_simulation.is_null() {
            *terminate_simulation = false;
        }
        if !early_return.is_null() {
            *early_return = false;
        }
        if !last_successful_time.is_null() {
            *last_successful_time = comp.inst.time();
        }
    }
    status
}

#[no_mangle]
pub unsafe extern "C" fn fmi3ActivateModelPartition(
    c: *mut c_void,
    _clock: Vr,
    _t: f64,
) -> Fmi3Status {
    with(c, "fmi3ActivateModelPartition", |_| {
        Err(unsupported("scheduled execution"))
    })
}
