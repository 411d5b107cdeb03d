//! What the FMI 2 and FMI 3 entry points share: the importer's handle ([`Shell`]), the one
//! barrier every call runs behind ([`with`]), and the pointer-to-slice and C-string helpers.
//!
//! Every `unsafe` of the FMU's C surface that is not a signature lives here or in
//! [`crate::state`], each block with the reason it is sound.

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::instance::{Fail, Instance, Phase, Status};
use crate::variables::Type;

/// What the importer's opaque instance pointer points to: one per `Instantiate`, freed by
/// `FreeInstance`.
pub struct Shell {
    /// The FMU instance (phases, variables, simulator).
    pub inst: Instance,
    /// Keeps the strings `GetString` hands out alive until the next call.
    pub strings: Vec<CString>,
}

impl Shell {
    /// A new shell, boxed and leaked as the importer's handle.
    pub(crate) fn into_handle(inst: Instance) -> *mut c_void {
        Box::into_raw(Box::new(Shell {
            inst,
            strings: Vec::new(),
        })) as *mut c_void
    }

    /// Frees a handle from [`Shell::into_handle`] (null: nothing to free).
    ///
    /// # Safety
    /// `c` is null or a handle from [`Shell::into_handle`] not freed before.
    pub(crate) unsafe fn free(c: *mut c_void) {
        if c.is_null() {
            return;
        }
        let _ = catch_unwind(AssertUnwindSafe(|| {
            // SAFETY: the caller passes a live handle, which `into_handle` made from a Box.
            drop(unsafe { Box::from_raw(c as *mut Shell) })
        }));
    }
}

/// The status code FMI 2 and FMI 3 both give each [`Status`] (0 OK … 4 Fatal).
pub(crate) fn code(s: Status) -> c_int {
    s as c_int
}

/// Runs `f` on the shell behind `c`: null check, call log, panic barrier, logged reason, and
/// the error phase after an error (from which only Reset, SetFMUState or FreeInstance lead).
///
/// # Safety
/// `c` is null or a live handle from [`Shell::into_handle`], not used by another thread
/// during the call (FMI: an instance is not called concurrently).
pub(crate) unsafe fn with(
    c: *mut c_void,
    call: &str,
    f: impl FnOnce(&mut Shell) -> Result<(), Fail>,
) -> c_int {
    if c.is_null() {
        return code(Status::Error);
    }
    // SAFETY: non-null, and by the contract above a live, unaliased Shell.
    let shell = unsafe { &mut *(c as *mut Shell) };
    shell.inst.log(Status::Ok, "logCalls", call);
    let fail = match catch_unwind(AssertUnwindSafe(|| f(shell))) {
        Ok(Ok(())) => return code(Status::Ok),
        Ok(Err(fail)) => fail,
        Err(_) => Fail {
            status: Status::Error,
            message: format!("{call}: internal error (panic caught); please report it"),
        },
    };
    shell.inst.log(
        fail.status,
        category(fail.status),
        &format!("{call}: {}", fail.message),
    );
    if fail.status >= Status::Error {
        shell.inst.phase = Phase::Error;
    }
    code(fail.status)
}

/// Reads `n` values of type `ty` into `values`, converted by `conv` (the importer's type).
///
/// # Safety
/// `vr` and `values` are null or valid for `n` elements (FMI's array arguments).
pub(crate) unsafe fn get_values<T>(
    inst: &mut Instance,
    ty: Type,
    vr: *const u32,
    n: usize,
    values: *mut T,
    conv: impl Fn(f64) -> T,
) -> Result<(), Fail> {
    // SAFETY: the caller's contract for both arrays.
    let vrs = unsafe { slice(vr, n) }.ok_or_else(|| bad_pointer("valueReferences"))?;
    let out = unsafe { slice_mut(values, n) }.ok_or_else(|| bad_pointer("values"))?;
    scratch(n, |buf| {
        inst.get(ty, vrs, buf)?;
        for (o, x) in out.iter_mut().zip(buf.iter()) {
            *o = conv(*x);
        }
        Ok(())
    })
}

/// Runs `f` on `n` zeros: on the stack for the few values a call usually carries, so the
/// per-step Get and Set calls do not allocate.
pub(crate) fn scratch<R>(n: usize, f: impl FnOnce(&mut [f64]) -> R) -> R {
    const ON_STACK: usize = 16;
    if n <= ON_STACK {
        let mut buf = [0.0; ON_STACK];
        f(&mut buf[..n])
    } else {
        f(&mut vec![0.0; n])
    }
}

/// Sets `n` values of type `ty` from `values`, converted by `conv` to the instance's f64.
///
/// # Safety
/// `vr` and `values` are null or valid for `n` elements.
pub(crate) unsafe fn set_values<T: Copy>(
    inst: &mut Instance,
    ty: Type,
    vr: *const u32,
    n: usize,
    values: *const T,
    conv: impl Fn(T) -> f64,
) -> Result<(), Fail> {
    // SAFETY: the caller's contract for both arrays.
    let vrs = unsafe { slice(vr, n) }.ok_or_else(|| bad_pointer("valueReferences"))?;
    let vals = unsafe { slice(values, n) }.ok_or_else(|| bad_pointer("values"))?;
    scratch(n, |buf| {
        for (b, v) in buf.iter_mut().zip(vals) {
            *b = conv(*v);
        }
        inst.set(ty, vrs, buf)
    })
}

/// Hands out the model-file strings of `n` value references as C strings that stay valid
/// until the next call on this instance.
///
/// # Safety
/// `vr` and `values` are null or valid for `n` elements.
pub(crate) unsafe fn get_strings(
    shell: &mut Shell,
    vr: *const u32,
    n: usize,
    values: *mut *const c_char,
) -> Result<(), Fail> {
    // SAFETY: the caller's contract for both arrays.
    let vrs = unsafe { slice(vr, n) }.ok_or_else(|| bad_pointer("valueReferences"))?;
    let out = unsafe { slice_mut(values, n) }.ok_or_else(|| bad_pointer("values"))?;
    let mut strings = Vec::new();
    for vr in vrs {
        strings.push(c_string(&shell.inst.get_string(*vr)?));
    }
    for (o, s) in out.iter_mut().zip(&strings) {
        *o = s.as_ptr();
    }
    shell.strings = strings;
    Ok(())
}

/// Sets string values (the model file) from `n` C strings.
///
/// # Safety
/// `vr` and `values` are null or valid for `n` elements; each string is null or
/// NUL-terminated.
pub(crate) unsafe fn set_strings(
    inst: &mut Instance,
    vr: *const u32,
    n: usize,
    values: *const *const c_char,
) -> Result<(), Fail> {
    // SAFETY: the caller's contract for both arrays and the strings.
    let vrs = unsafe { slice(vr, n) }.ok_or_else(|| bad_pointer("valueReferences"))?;
    let vals = unsafe { slice(values, n) }.ok_or_else(|| bad_pointer("values"))?;
    let mut strings = Vec::new();
    for p in vals {
        strings.push(unsafe { text(*p) }.ok_or_else(|| bad_pointer("string value"))?);
    }
    inst.set_string(vrs, &strings)
}

/// A Rust string as a C string (an interior NUL becomes a space).
pub(crate) fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

/// The text of a C string, `None` for null.
///
/// # Safety
/// `p` is null or NUL-terminated and readable up to its NUL.
pub(crate) unsafe fn text(p: *const c_char) -> Option<String> {
    if p.is_null() {
        return None;
    }
    // SAFETY: non-null and NUL-terminated by the contract above.
    Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
}

/// `n` elements at `p` as a slice: empty for `n = 0` (FMI allows null then), `None` for a
/// null pointer with `n > 0`.
///
/// # Safety
/// `p` is null or valid for reading `n` elements for the lifetime `'a`.
pub(crate) unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: non-null and valid for `n` reads by the contract above.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// As [`slice`], for writing.
///
/// # Safety
/// `p` is null or valid for writing `n` elements, unaliased, for the lifetime `'a`.
pub(crate) unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: non-null, valid for `n` writes and unaliased by the contract above.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// The log category FMI names for a status.
pub(crate) fn category(s: Status) -> &'static str {
    match s {
        Status::Discard => "logStatusDiscard",
        Status::Warning => "logStatusWarning",
        _ => "logStatusError",
    }
}

/// The refusal of a null pointer where FMI requires one.
pub(crate) fn bad_pointer(what: &str) -> Fail {
    Fail {
        status: Status::Error,
        message: format!("{what} is a null pointer"),
    }
}

/// Declares an FMI entry point `name(c, args…) -> status`: its C signature, its `# Safety`
/// contract and a body `|shell| …` run behind [`with`] — the one shape of every FMI 2 and
/// FMI 3 call on an instance, so each layer is a table of signatures.
macro_rules! entry_point {
    ($(#[doc = $doc:literal])* fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $body:expr) => {
        $(#[doc = $doc])*
        ///
        /// # Safety
        /// FMI's contract for the importer: the instance pointer `c` from Instantiate and
        /// not yet freed, every array valid for its length, every string NUL-terminated.
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: *mut c_void, $($arg: $ty),*) -> std::ffi::c_int {
            // SAFETY: the contract above, on which `with` and the body's pointer accesses
            // rely; the body checks each pointer for null before it uses it.
            unsafe { $crate::ffi::with(c, stringify!($name), $body) }
        }
    };
}
pub(crate) use entry_point;
