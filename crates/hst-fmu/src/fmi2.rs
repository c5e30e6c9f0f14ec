//! The FMI 2.0 Co-Simulation C functions (`fmi2Functions.h`), each a thin
//! shell around [`Instance`]: it checks its pointers, catches any panic
//! (which never crosses into the host), and reports every error through the
//! host's logger, naming the call and the reason.
//!
//! An `fmi2Component` is a `Box<Component>`; an `fmi2FMUstate` a
//! `Box<Instance>` (a clone: the state is plain data).

#![allow(non_snake_case)]

use crate::instance::{Fmu, Instance, Phase};
use crate::variables::Value;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::Arc;

type Status = c_int;
const OK: Status = 0;
const WARNING: Status = 1;
const ERROR: Status = 3;
const FATAL: Status = 4;
const CO_SIMULATION: c_int = 1;

/// `fmi2CallbackLogger`: variadic in C, its message a `printf` format.
/// Called with the message as the format, every `%` doubled, and no
/// arguments: a host that formats prints the message, one that does not
/// (FMPy without its proxy) still shows it.
type Logger =
    unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char, ...);

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct CallbackFunctions {
    logger: Option<Logger>,
    allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    step_finished: Option<unsafe extern "C" fn(*mut c_void, Status)>,
    component_environment: *mut c_void,
}

/// An instance with what it needs to talk to its host.
pub struct Component {
    name: CString,
    logger: Option<Logger>,
    environment: *mut c_void,
    logging_on: bool,
    instance: Instance,
}

impl Component {
    fn log(&self, status: Status, category: &str, message: &str) {
        if status < ERROR && !self.logging_on {
            return;
        }
        log_to(
            self.logger,
            self.environment,
            &self.name,
            status,
            category,
            message,
        );
    }
}

fn log_to(
    logger: Option<Logger>,
    environment: *mut c_void,
    name: &CStr,
    status: Status,
    category: &str,
    message: &str,
) {
    let Some(logger) = logger else { return };
    let clean = |s: &str| CString::new(s.replace('\0', " ")).unwrap_or_default();
    let (category, format) = (clean(category), clean(&message.replace('%', "%%")));
    // SAFETY: the host's logger, with NUL-terminated strings that live
    // over the call and a format that converts nothing.
    unsafe {
        logger(
            environment,
            name.as_ptr(),
            status,
            category.as_ptr(),
            format.as_ptr(),
        )
    }
}

/// A string argument, if not null and UTF-8.
///
/// # Safety
/// `p` is null or a NUL-terminated string.
unsafe fn text<'a>(p: *const c_char) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        CStr::from_ptr(p).to_str().ok()
    }
}

/// The folder of a `fmuResourceLocation` URI: `file:///path`,
/// `file://localhost/path` or `file:/path`, with `%XX` escapes decoded.
fn resource_folder(uri: &str) -> Result<PathBuf, String> {
    let rest = uri
        .strip_prefix("file://localhost/")
        .map(|r| format!("/{r}"))
        .or_else(|| uri.strip_prefix("file:///").map(|r| format!("/{r}")))
        .or_else(|| uri.strip_prefix("file:/").map(|r| format!("/{r}")))
        .ok_or_else(|| format!("fmuResourceLocation {uri:?} is not a file: URI"))?;
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok());
            match hex.and_then(|h| u8::from_str_radix(h, 16).ok()) {
                Some(b) => {
                    out.push(b);
                    i += 3;
                    continue;
                }
                None => return Err(format!("fmuResourceLocation {uri:?}: a bad %-escape")),
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    let path = String::from_utf8(out)
        .map_err(|_| format!("fmuResourceLocation {uri:?} is not UTF-8 once decoded"))?;
    Ok(PathBuf::from(path))
}

/// Runs `f` on the component, its errors logged, a panic caught.
fn with<F: FnOnce(&mut Component) -> Result<Status, String>>(
    c: *mut c_void,
    call: &str,
    f: F,
) -> Status {
    if c.is_null() {
        return ERROR;
    }
    // SAFETY: a non-null fmi2Component is one fmi2Instantiate returned
    // (the standard's contract), not yet freed.
    let comp = unsafe { &mut *(c as *mut Component) };
    match catch_unwind(AssertUnwindSafe(|| f(comp))) {
        Ok(Ok(status)) => status,
        Ok(Err(message)) => {
            comp.log(ERROR, "logStatusError", &format!("{call}: {message}"));
            ERROR
        }
        Err(_) => {
            comp.instance.fail();
            comp.log(
                FATAL,
                "logStatusError",
                &format!("{call}: internal error (a bug in hst: please report it)"),
            );
            ERROR
        }
    }
}

/// As [`with`], for a call after which an error leaves the instance failed.
fn with_failing<F: FnOnce(&mut Instance) -> Result<(), String>>(
    c: *mut c_void,
    call: &str,
    f: F,
) -> Status {
    with(c, call, |comp| match f(&mut comp.instance) {
        Ok(()) => Ok(OK),
        Err(e) => {
            comp.instance.fail();
            Err(e)
        }
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// # Safety
/// The FMI contract: strings NUL-terminated or null, `functions` valid.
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
    let result = catch_unwind(|| {
        let (logger, environment) = match functions.as_ref() {
            Some(f) => (f.logger, f.component_environment),
            None => (None, std::ptr::null_mut()),
        };
        let name = CString::new(text(instance_name).unwrap_or("hst")).unwrap_or_default();
        let fail = |message: String| {
            log_to(
                logger,
                environment,
                &name,
                ERROR,
                "logStatusError",
                &format!("fmi2Instantiate: {message}"),
            );
            std::ptr::null_mut()
        };
        if fmu_type != CO_SIMULATION {
            return fail("this FMU is for co-simulation only (fmi2CoSimulation)".into());
        }
        let Some(location) = text(resource_location) else {
            return fail("fmuResourceLocation is missing".into());
        };
        let fmu = match resource_folder(location).and_then(|dir| Fmu::load(&dir)) {
            Ok(f) => f,
            Err(e) => return fail(e),
        };
        match text(guid) {
            Some(g) if g == fmu.guid => {}
            g => {
                return fail(format!(
                    "GUID {g:?} is not this FMU's {} (its modelDescription.xml and resources do not belong together)",
                    fmu.guid
                ))
            }
        }
        let comp = Box::new(Component {
            name: name.clone(),
            logger,
            environment,
            logging_on: logging_on != 0,
            instance: Instance::new(Arc::new(fmu)),
        });
        Box::into_raw(comp) as *mut c_void
    });
    result.unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// `c` is null or an instance not yet freed.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    if !c.is_null() {
        let _ = catch_unwind(|| drop(Box::from_raw(c as *mut Component)));
    }
}

/// # Safety
/// The FMI contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    logging_on: c_int,
    _n: usize,
    _categories: *const *const c_char,
) -> Status {
    with(c, "fmi2SetDebugLogging", |comp| {
        comp.logging_on = logging_on != 0;
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    _tolerance_defined: c_int,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: c_int,
    _stop_time: f64,
) -> Status {
    with_failing(c, "fmi2SetupExperiment", |i| i.setup(start_time))
}

#[no_mangle]
pub extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> Status {
    with_failing(
        c,
        "fmi2EnterInitializationMode",
        Instance::enter_initialization,
    )
}

#[no_mangle]
pub extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> Status {
    with_failing(
        c,
        "fmi2ExitInitializationMode",
        Instance::exit_initialization,
    )
}

#[no_mangle]
pub extern "C" fn fmi2Terminate(c: *mut c_void) -> Status {
    with_failing(c, "fmi2Terminate", Instance::terminate)
}

#[no_mangle]
pub extern "C" fn fmi2Reset(c: *mut c_void) -> Status {
    with(c, "fmi2Reset", |comp| {
        comp.instance.reset();
        Ok(OK)
    })
}

/// The `n` value references of a call whose `n` values are at `values`:
/// none for `n` = 0 (neither array read), an error if either is null.
///
/// # Safety
/// `vr` and `values` hold `n` elements (or `n` = 0).
unsafe fn value_references<'a, T>(
    vr: *const u32,
    n: usize,
    values: *const T,
) -> Result<&'a [u32], String> {
    if n == 0 {
        Ok(&[])
    } else if vr.is_null() || values.is_null() {
        Err("a null array".into())
    } else {
        Ok(std::slice::from_raw_parts(vr, n))
    }
}

/// Reads `n` values into `out`, each converted by `convert`.
///
/// # Safety
/// `vr` and `out` hold `n` elements (or `n` = 0).
unsafe fn get_values<T>(
    c: *mut c_void,
    call: &str,
    vr: *const u32,
    n: usize,
    out: *mut T,
    convert: fn(Value) -> Option<T>,
) -> Status {
    with(c, call, |comp| {
        for (i, r) in value_references(vr, n, out)?.iter().enumerate() {
            let v = comp.instance.get(*r)?;
            *out.add(i) =
                convert(v).ok_or_else(|| format!("value reference {r} is of another type"))?;
        }
        Ok(OK)
    })
}

/// Sets `n` values from `values`, each converted by `convert`.
///
/// # Safety
/// `vr` and `values` hold `n` elements (or `n` = 0).
unsafe fn set_values<T: Copy>(
    c: *mut c_void,
    call: &str,
    vr: *const u32,
    n: usize,
    values: *const T,
    convert: fn(T) -> Value,
) -> Status {
    with(c, call, |comp| {
        for (i, r) in value_references(vr, n, values)?.iter().enumerate() {
            comp.instance.set(*r, convert(*values.add(i)))?;
        }
        Ok(OK)
    })
}

/// `fmi2GetString` and `fmi2SetString`: fine for no values, an error for
/// any (this FMU has no string variables).
///
/// # Safety
/// `vr` and `values` hold `n` elements (or `n` = 0).
unsafe fn no_strings<T>(
    c: *mut c_void,
    call: &str,
    vr: *const u32,
    n: usize,
    values: *const T,
) -> Status {
    with(c, call, |_| {
        match value_references(vr, n, values)?.first() {
            None => Ok(OK),
            Some(r) => Err(format!(
                "value reference {r}: this FMU has no string variables"
            )),
        }
    })
}

fn real(v: Value) -> Option<f64> {
    match v {
        Value::Real(x) => Some(x),
        _ => None,
    }
}
fn integer(v: Value) -> Option<c_int> {
    match v {
        Value::Integer(n) => Some(n),
        _ => None,
    }
}
fn boolean(v: Value) -> Option<c_int> {
    match v {
        Value::Boolean(b) => Some(c_int::from(b)),
        _ => None,
    }
}

/// # Safety
/// The FMI contract: arrays of `n` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    v: *mut f64,
) -> Status {
    get_values(c, "fmi2GetReal", vr, n, v, real)
}

/// # Safety
/// The FMI contract: arrays of `n` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    v: *mut c_int,
) -> Status {
    get_values(c, "fmi2GetInteger", vr, n, v, integer)
}

/// # Safety
/// The FMI contract: arrays of `n` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    v: *mut c_int,
) -> Status {
    get_values(c, "fmi2GetBoolean", vr, n, v, boolean)
}

/// # Safety
/// The FMI contract: arrays of `n` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    v: *mut *const c_char,
) -> Status {
    no_strings(c, "fmi2GetString", vr, n, v)
}

/// # Safety
/// The FMI contract: arrays of `n` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    v: *const f64,
) -> Status {
    set_values(c, "fmi2SetReal", vr, n, v, Value::Real)
}

/// # Safety
/// The FMI contract: arrays of `n` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    v: *const c_int,
) -> Status {
    set_values(c, "fmi2SetInteger", vr, n, v, Value::Integer)
}

/// # Safety
/// The FMI contract: arrays of `n` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    v: *const c_int,
) -> Status {
    set_values(c, "fmi2SetBoolean", vr, n, v, |b| Value::Boolean(b != 0))
}

/// # Safety
/// The FMI contract: arrays of `n` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    v: *const *const c_char,
) -> Status {
    no_strings(c, "fmi2SetString", vr, n, v)
}

/// # Safety
/// The FMI contract: `state` points to a state slot (null or one this
/// instance gave).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Status {
    with(c, "fmi2GetFMUstate", |comp| {
        if state.is_null() {
            return Err("a null state pointer".into());
        }
        let snapshot = Box::new(comp.instance.clone());
        if (*state).is_null() {
            *state = Box::into_raw(snapshot) as *mut c_void;
        } else {
            // a state given before: overwritten in place
            *(*state as *mut Instance) = *snapshot;
        }
        Ok(OK)
    })
}

/// # Safety
/// The FMI contract: `state` one that `fmi2GetFMUstate` of this FMU gave.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: *mut c_void, state: *mut c_void) -> Status {
    with(c, "fmi2SetFMUstate", |comp| {
        if state.is_null() {
            return Err("a null state".into());
        }
        comp.instance = (*(state as *const Instance)).clone();
        Ok(OK)
    })
}

/// # Safety
/// The FMI contract: `state` points to a slot holding null or a state of
/// this FMU.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Status {
    with(c, "fmi2FreeFMUstate", |_| {
        if !state.is_null() && !(*state).is_null() {
            drop(Box::from_raw(*state as *mut Instance));
            *state = std::ptr::null_mut();
        }
        Ok(OK)
    })
}

const NO_SERIALIZATION: &str = "this FMU cannot serialise its state (canSerializeFMUstate = false)";

#[no_mangle]
pub extern "C" fn fmi2SerializedFMUstateSize(
    c: *mut c_void,
    _s: *mut c_void,
    _size: *mut usize,
) -> Status {
    with(c, "fmi2SerializedFMUstateSize", |_| {
        Err(NO_SERIALIZATION.into())
    })
}

#[no_mangle]
pub extern "C" fn fmi2SerializeFMUstate(
    c: *mut c_void,
    _s: *mut c_void,
    _b: *mut c_char,
    _n: usize,
) -> Status {
    with(c, "fmi2SerializeFMUstate", |_| Err(NO_SERIALIZATION.into()))
}

#[no_mangle]
pub extern "C" fn fmi2DeSerializeFMUstate(
    c: *mut c_void,
    _b: *const c_char,
    _n: usize,
    _s: *mut *mut c_void,
) -> Status {
    with(c, "fmi2DeSerializeFMUstate", |_| {
        Err(NO_SERIALIZATION.into())
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetDirectionalDerivative(
    c: *mut c_void,
    _u: *const u32,
    _nu: usize,
    _z: *const u32,
    _nz: usize,
    _dv: *const f64,
    _dz: *mut f64,
) -> Status {
    with(c, "fmi2GetDirectionalDerivative", |_| {
        Err(
            "this FMU provides no directional derivatives (providesDirectionalDerivative = false)"
                .into(),
        )
    })
}

#[no_mangle]
pub extern "C" fn fmi2SetRealInputDerivatives(
    c: *mut c_void,
    _vr: *const u32,
    _n: usize,
    _order: *const c_int,
    _v: *const f64,
) -> Status {
    with(c, "fmi2SetRealInputDerivatives", |_| {
        Err("this FMU does not interpolate its inputs (canInterpolateInputs = false)".into())
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetRealOutputDerivatives(
    c: *mut c_void,
    _vr: *const u32,
    _n: usize,
    _order: *const c_int,
    _v: *mut f64,
) -> Status {
    with(c, "fmi2GetRealOutputDerivatives", |_| {
        Err("this FMU gives no output derivatives (maxOutputDerivativeOrder = 0)".into())
    })
}

#[no_mangle]
pub extern "C" fn fmi2DoStep(c: *mut c_void, t: f64, h: f64, _no_set_prior: c_int) -> Status {
    with_failing(c, "fmi2DoStep", |i| i.do_step(t, h))
}

#[no_mangle]
pub extern "C" fn fmi2CancelStep(c: *mut c_void) -> Status {
    with(c, "fmi2CancelStep", |comp| {
        comp.log(
            WARNING,
            "logStatusWarning",
            "fmi2CancelStep: fmi2DoStep never returns fmi2Pending",
        );
        Ok(WARNING)
    })
}

/// # Safety
/// `value` null or writable.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(c: *mut c_void, _kind: c_int, value: *mut Status) -> Status {
    with(c, "fmi2GetStatus", |comp| {
        if value.is_null() {
            return Err("a null pointer".into());
        }
        *value = if comp.instance.phase() == Phase::Failed {
            ERROR
        } else {
            OK
        };
        Ok(OK)
    })
}

/// The `fmi2StatusKind`s this FMU reports, with their names.
const LAST_SUCCESSFUL_TIME: (c_int, &str) = (2, "fmi2LastSuccessfulTime");
const TERMINATED: (c_int, &str) = (3, "fmi2Terminated");

/// The one status of its type this FMU reports, `(kind, name)`, into
/// `*value` by `get`; any other kind (or a null `value`) an error.
///
/// # Safety
/// `value` null or writable.
unsafe fn reported_status<T>(
    c: *mut c_void,
    call: &str,
    kind: c_int,
    value: *mut T,
    (reported, name): (c_int, &str),
    get: fn(&Instance) -> T,
) -> Status {
    with(c, call, |comp| {
        if kind != reported || value.is_null() {
            return Err(format!("status kind {kind} is not {name}"));
        }
        *value = get(&comp.instance);
        Ok(OK)
    })
}

/// # Safety
/// `value` null or writable.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(c: *mut c_void, kind: c_int, value: *mut f64) -> Status {
    let time = Instance::time_s;
    reported_status(
        c,
        "fmi2GetRealStatus",
        kind,
        value,
        LAST_SUCCESSFUL_TIME,
        time,
    )
}

/// # Safety
/// `value` null or writable.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: *mut c_void,
    kind: c_int,
    _value: *mut c_int,
) -> Status {
    with(c, "fmi2GetIntegerStatus", |_| {
        Err(format!("no integer status of kind {kind}"))
    })
}

/// # Safety
/// `value` null or writable.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: *mut c_void,
    kind: c_int,
    value: *mut c_int,
) -> Status {
    let terminated = |i: &Instance| c_int::from(i.phase() == Phase::Terminated);
    reported_status(
        c,
        "fmi2GetBooleanStatus",
        kind,
        value,
        TERMINATED,
        terminated,
    )
}

/// # Safety
/// `value` null or writable.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: *mut c_void,
    kind: c_int,
    _value: *mut *const c_char,
) -> Status {
    with(c, "fmi2GetStringStatus", |_| {
        Err(format!("no string status of kind {kind}"))
    })
}

#[cfg(test)]
mod tests {
    use super::resource_folder;

    #[test]
    fn resource_uris_of_every_form_name_the_folder() {
        for (uri, path) in [
            ("file:///tmp/a%20b/resources", "/tmp/a b/resources"),
            ("file://localhost/tmp/x/resources/", "/tmp/x/resources/"),
            ("file:/tmp/y/resources", "/tmp/y/resources"),
        ] {
            assert_eq!(
                resource_folder(uri).unwrap().to_str().unwrap(),
                path,
                "{uri}"
            );
        }
        for bad in ["http://x/y", "/tmp/z", "file:///a%2", "file:///a%zz"] {
            assert!(resource_folder(bad).is_err(), "{bad}");
        }
    }
}
