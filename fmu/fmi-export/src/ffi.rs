//! The only module with `unsafe`: generic implementations of every FMI 2.0 C function (both
//! interfaces), instantiated per model by [`crate::export_fmi2!`].
//!
//! Each function: checks the instance pointer (NULL or foreign → `fmi2Error`), converts C
//! arrays to slices (`n == 0` accepts NULL, `n > 0` with NULL → logged `fmi2Error`), runs the
//! safe [`Instance`] method under `catch_unwind` (a panic → logged, state Fatal, `fmi2Fatal`)
//! while holding the instance's mutex (`try_lock`: concurrent use of one instance from two
//! threads is reported as an error instead of being a data race).
#![allow(unsafe_code)]

use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;
use std::sync::{Mutex, TryLockError};

pub use fmi_sys::fmi2 as sys;
use sys::{
    fmi2Boolean, fmi2Byte, fmi2CallbackFunctions, fmi2Component, fmi2ComponentEnvironment,
    fmi2EventInfo, fmi2FMUstate, fmi2Integer, fmi2Real, fmi2Status, fmi2StatusKind, fmi2String,
    fmi2Type, fmi2ValueReference,
};

use crate::core::{FmiVersion, Func, Instance, Snapshot, StatusKind};
use crate::logger::{LogSink, Logger, Status};
use crate::model::{FmuKind, FmuModel, ModelError, Severity};

pub(crate) const HANDLE_MAGIC: u64 = 0x5645_535f_464d_4932; // "VES_FMI2"

/// What an `fmi2Component` points to.
pub(crate) struct Handle<M: FmuModel> {
    pub(crate) magic: u64,
    pub(crate) logger: Logger,
    pub(crate) inner: Mutex<Instance<M>>,
    /// The C API the instance was created through (names in messages).
    pub(crate) version: FmiVersion,
}

type CLogger = unsafe extern "C" fn(
    fmi2ComponentEnvironment,
    fmi2String,
    fmi2Status,
    fmi2String,
    fmi2String,
    ...
);

/// The importer's logger callback.
struct CallbackSink {
    logger: CLogger,
    env: fmi2ComponentEnvironment,
    name: CString,
}

// SAFETY: `env` is an opaque pointer that is only handed back to the importer's callback; FMI
// requires the callback functions and their environment to stay valid for the lifetime of the
// instance, and an instance is used by one thread at a time (enforced by the instance mutex), so
// moving/sharing the sink between threads does not create data races on our side.
unsafe impl Send for CallbackSink {}
// SAFETY: see `Send` above; the sink holds no interior mutability.
unsafe impl Sync for CallbackSink {}

pub(crate) fn to_cstring_lossy(s: &str) -> CString {
    CString::new(s.replace('\0', "\\0")).expect("NUL bytes replaced")
}

impl LogSink for CallbackSink {
    fn log(&self, status: Status, category: &str, message: &str) {
        let category = to_cstring_lossy(category);
        let message = to_cstring_lossy(message);
        // SAFETY: the callback comes from the importer's fmi2CallbackFunctions (valid for the
        // instance's lifetime per FMI 2.0). All string arguments are NUL-terminated and live
        // across the call; the message is passed as the argument of a constant "%s" format, so
        // `%` in it is never interpreted.
        unsafe {
            (self.logger)(
                self.env,
                self.name.as_ptr(),
                status as fmi2Status,
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            )
        }
    }
}

pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_owned()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(non-string panic payload)".to_owned()
    }
}

/// # Safety
/// `c` must be NULL or a pointer returned by [`instantiate`] for the same `M` and not yet freed.
pub(crate) unsafe fn handle<'a, M: FmuModel>(c: fmi2Component) -> Option<&'a Handle<M>> {
    if c.is_null() || !(c as *const Handle<M>).is_aligned() {
        return None;
    }
    // SAFETY: per the function contract `c` points to a live `Handle<M>`; the magic check
    // catches some importer mistakes (double free, foreign pointers) but is not a guarantee.
    let h = unsafe { &*(c as *const Handle<M>) };
    (h.magic == HANDLE_MAGIC).then_some(h)
}

/// Convert a C array to a slice.
///
/// # Safety
/// If `n > 0` and `p` is not NULL, `p` must point to `n` initialised `T` valid for `'a`.
pub(crate) unsafe fn slice<'a, T>(
    p: *const T,
    n: usize,
    what: &str,
) -> Result<&'a [T], ModelError> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() || !p.is_aligned() {
        return Err(ModelError::error(format!(
            "argument {what} is NULL or misaligned with length {n}"
        )));
    }
    // SAFETY: non-NULL, aligned, and by contract valid for `n` elements.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// # Safety
/// If `n > 0` and `p` is not NULL, `p` must point to `n` writable `T` valid for `'a` and not
/// aliased by any other reference.
pub(crate) unsafe fn slice_mut<'a, T>(
    p: *mut T,
    n: usize,
    what: &str,
) -> Result<&'a mut [T], ModelError> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() || !p.is_aligned() {
        return Err(ModelError::error(format!(
            "argument {what} is NULL or misaligned with length {n}"
        )));
    }
    // SAFETY: non-NULL, aligned, and by contract valid and exclusive for `n` elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// # Safety
/// `p` must be NULL or point to a writable, aligned `T`.
pub(crate) unsafe fn out_ref<'a, T>(p: *mut T, what: &str) -> Result<&'a mut T, ModelError> {
    if p.is_null() || !p.is_aligned() {
        return Err(ModelError::error(format!("argument {what} is NULL")));
    }
    // SAFETY: non-NULL and aligned; validity is the caller's contract.
    Ok(unsafe { &mut *p })
}

/// # Safety
/// `p` must be NULL or a NUL-terminated string valid for `'a`.
pub(crate) unsafe fn c_str<'a>(p: *const c_char, what: &str) -> Result<&'a str, ModelError> {
    if p.is_null() {
        return Err(ModelError::error(format!("argument {what} is NULL")));
    }
    // SAFETY: non-NULL and NUL-terminated by contract.
    unsafe { CStr::from_ptr(p) }
        .to_str()
        .map_err(|_| ModelError::error(format!("argument {what} is not valid UTF-8")))
}

/// Lock the instance, run `body` through [`Instance::call`], catch panics.
///
/// # Safety
/// `c` as for [`handle`]; `body` upholds the pointer contracts of the arguments it captures.
pub(crate) unsafe fn with_instance<M: FmuModel>(
    c: fmi2Component,
    f: Func,
    body: impl FnOnce(&mut Instance<M>) -> Result<Status, ModelError>,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    let Some(h) = (unsafe { handle::<M>(c) }) else {
        return Status::Error as fmi2Status;
    };
    let result = catch_unwind(AssertUnwindSafe(|| {
        let mut guard = match h.inner.try_lock() {
            Ok(g) => g,
            Err(TryLockError::Poisoned(p)) => p.into_inner(),
            Err(TryLockError::WouldBlock) => {
                h.logger.error(&format!(
                    "{}: instance is in use by another call (concurrent or re-entrant use of one \
                     instance is not allowed)",
                    f.name_in(h.version)
                ));
                return Status::Error;
            }
        };
        guard.call(f, body)
    }));
    match result {
        Ok(s) => s as fmi2Status,
        Err(payload) => {
            let msg = panic_message(&*payload);
            // Logging itself must not unwind out of here.
            let _ = catch_unwind(AssertUnwindSafe(|| {
                h.logger.fatal(&format!(
                    "{}: panic in the model: {msg}",
                    f.name_in(h.version)
                ));
                let mut g = h.inner.lock().unwrap_or_else(|p| p.into_inner());
                g.fail(Severity::Fatal);
            }));
            Status::Fatal as fmi2Status
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Common functions
// ---------------------------------------------------------------------------------------------

pub fn get_types_platform() -> *const c_char {
    sys::fmi2TypesPlatform.as_ptr().cast()
}

pub fn get_version() -> *const c_char {
    sys::fmi2Version.as_ptr().cast()
}

/// # Safety
/// C contract of `fmi2SetDebugLogging`.
pub unsafe fn set_debug_logging<M: FmuModel>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    // SAFETY: C contract of the FMI function.
    unsafe {
        with_instance::<M>(c, Func::SetDebugLogging, |i| {
            let ptrs = slice(categories, n, "categories")?;
            let mut names = Vec::with_capacity(n);
            for (k, &p) in ptrs.iter().enumerate() {
                names.push(c_str(p, &format!("categories[{k}]"))?);
            }
            i.set_debug_logging(logging_on != 0, &names)
        })
    }
}

/// # Safety
/// C contract of `fmi2Instantiate`.
pub unsafe fn instantiate<M: FmuModel>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    if functions.is_null() || !functions.is_aligned() {
        return ptr::null_mut();
    }
    // SAFETY: non-NULL, aligned; the importer passes a valid struct per FMI 2.0.
    let cb = unsafe { *functions };
    let name_owned = if instance_name.is_null() {
        None
    } else {
        // SAFETY: non-NULL C string from the importer.
        Some(
            unsafe { CStr::from_ptr(instance_name) }
                .to_string_lossy()
                .into_owned(),
        )
    };
    let sink: Option<Box<dyn LogSink>> = cb.logger.map(|lg| {
        Box::new(CallbackSink {
            logger: lg,
            env: cb.componentEnvironment,
            name: to_cstring_lossy(name_owned.as_deref().unwrap_or("")),
        }) as Box<dyn LogSink>
    });
    let logger = Logger::new(sink, logging_on != 0);
    new_handle(&logger, "fmi2Instantiate", FmiVersion::Fmi2, || {
        let name = name_owned.as_deref().ok_or("instanceName is NULL")?;
        let kind = match fmu_type {
            sys::fmi2Type_fmi2ModelExchange => FmuKind::ModelExchange,
            sys::fmi2Type_fmi2CoSimulation => FmuKind::CoSimulation,
            other => {
                return Err(format!(
                    "fmuType {other} is neither ModelExchange nor CoSimulation"
                ))
            }
        };
        if guid.is_null() {
            return Err("fmuGUID is NULL".into());
        }
        // SAFETY: non-NULL C string from the importer.
        let guid = unsafe { CStr::from_ptr(guid) }.to_string_lossy();
        let resource = if resource_location.is_null() {
            None
        } else {
            // SAFETY: non-NULL C string from the importer.
            Some(unsafe { CStr::from_ptr(resource_location) }.to_string_lossy())
        };
        Ok(Instance::<M>::create(
            name,
            kind,
            &guid,
            resource.as_deref(),
            visible != 0,
            logger.clone(),
        ))
    })
}

/// Runs `create` (an instance, `None` if it refused and logged why, or an error to log as
/// `"<func>: <error>"`) under `catch_unwind` and boxes the instance as the handle the importer
/// gets (NULL on refusal, error or panic). Shared by the FMI 2.0 and 3.0 instantiate functions.
pub(crate) fn new_handle<M: FmuModel>(
    logger: &Logger,
    func: &str,
    version: FmiVersion,
    create: impl FnOnce() -> Result<Option<Instance<M>>, String>,
) -> fmi2Component {
    let result = catch_unwind(AssertUnwindSafe(|| -> Result<fmi2Component, String> {
        let Some(inst) = create()? else {
            return Ok(ptr::null_mut()); // reason already logged
        };
        let h = Box::new(Handle {
            magic: HANDLE_MAGIC,
            logger: logger.clone(),
            inner: Mutex::new(inst),
            version,
        });
        Ok(Box::into_raw(h) as fmi2Component)
    }));
    match result {
        Ok(Ok(c)) => c,
        Ok(Err(msg)) => {
            logger.error(&format!("{func}: {msg}"));
            ptr::null_mut()
        }
        Err(payload) => {
            let msg = panic_message(&*payload);
            let _ = catch_unwind(AssertUnwindSafe(|| {
                logger.fatal(&format!("{func}: panic in the model: {msg}"))
            }));
            ptr::null_mut()
        }
    }
}

/// # Safety
/// C contract of `fmi2FreeInstance` (NULL is a no-op).
pub unsafe fn free_instance<M: FmuModel>(c: fmi2Component) {
    // SAFETY: C contract.
    if unsafe { handle::<M>(c) }.is_none() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: `c` came from `Box::into_raw` in `instantiate` (magic checked) and the importer
        // gives up the pointer with this call.
        let mut h = unsafe { Box::from_raw(c as *mut Handle<M>) };
        h.magic = 0;
        let mut inst = h.inner.into_inner().unwrap_or_else(|p| p.into_inner());
        for p in inst.live_states.drain() {
            // SAFETY: every address in `live_states` came from `Box::into_raw` of a
            // `Box<Snapshot<M>>` and was removed from the set when freed, so it is live.
            drop(unsafe { Box::from_raw(p as *mut Snapshot<M>) });
        }
    }));
}

/// # Safety
/// C contract.
pub unsafe fn setup_experiment<M: FmuModel>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start: fmi2Real,
    stop_defined: fmi2Boolean,
    stop: fmi2Real,
) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::SetupExperiment, |i| {
            i.setup_experiment(
                (tolerance_defined != 0).then_some(tolerance),
                start,
                (stop_defined != 0).then_some(stop),
            )
        })
    }
}

macro_rules! simple {
    ($(#[$m:meta])* $fn_name:ident, $func:ident, $method:ident) => {
        $(#[$m])*
        /// # Safety
        /// C contract of the FMI function.
        pub unsafe fn $fn_name<M: FmuModel>(c: fmi2Component) -> fmi2Status {
            // SAFETY: C contract.
            unsafe { with_instance::<M>(c, Func::$func, |i| i.$method()) }
        }
    };
}

simple!(
    enter_initialization_mode,
    EnterInitializationMode,
    enter_initialization_mode
);
simple!(
    exit_initialization_mode,
    ExitInitializationMode,
    exit_initialization_mode
);
simple!(terminate, Terminate, terminate);
simple!(reset, Reset, reset);
simple!(enter_event_mode, EnterEventMode, enter_event_mode);
simple!(
    enter_continuous_time_mode,
    EnterContinuousTimeMode,
    enter_continuous_time_mode
);

// ---------------------------------------------------------------------------------------------
// Get / set
// ---------------------------------------------------------------------------------------------

/// # Safety
/// C contract.
pub unsafe fn get_real<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::GetReal, |i| {
            let vr = slice(vr, nvr, "vr")?;
            let out = slice_mut(value, nvr, "value")?;
            i.get_real(vr, out)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn get_integer<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::GetInteger, |i| {
            let vr = slice(vr, nvr, "vr")?;
            let out = slice_mut(value, nvr, "value")?;
            i.get_integer(vr, out)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn get_boolean<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::GetBoolean, |i| {
            let vr = slice(vr, nvr, "vr")?;
            let out = slice_mut(value, nvr, "value")?;
            let mut tmp = vec![false; nvr];
            let s = i.get_boolean(vr, &mut tmp)?;
            for (o, b) in out.iter_mut().zip(tmp) {
                *o = b as fmi2Boolean;
            }
            Ok(s)
        })
    }
}

/// # Safety
/// C contract. The strings written to `value` are owned by the instance and valid until the
/// next `fmi2GetString` or `fmi2FreeInstance`.
pub unsafe fn get_string<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::GetString, |i| {
            let vr = slice(vr, nvr, "vr")?;
            let out = slice_mut(value, nvr, "value")?;
            let s = i.get_string(vr)?;
            for (o, cs) in out.iter_mut().zip(&i.strings) {
                *o = cs.as_ptr();
            }
            Ok(s)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn set_real<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::SetReal, |i| {
            let vr = slice(vr, nvr, "vr")?;
            let v = slice(value, nvr, "value")?;
            i.set_real(vr, v)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn set_integer<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::SetInteger, |i| {
            let vr = slice(vr, nvr, "vr")?;
            let v = slice(value, nvr, "value")?;
            i.set_integer(vr, v)
        })
    }
}

/// # Safety
/// C contract. Any nonzero `fmi2Boolean` is true.
pub unsafe fn set_boolean<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::SetBoolean, |i| {
            let vr = slice(vr, nvr, "vr")?;
            let v: Vec<bool> = slice(value, nvr, "value")?
                .iter()
                .map(|&b| b != 0)
                .collect();
            i.set_boolean(vr, &v)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn set_string<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::SetString, |i| {
            let vr = slice(vr, nvr, "vr")?;
            let ptrs = slice(value, nvr, "value")?;
            let mut v = Vec::with_capacity(nvr);
            for (k, &p) in ptrs.iter().enumerate() {
                v.push(c_str(p, &format!("value[{k}]"))?);
            }
            i.set_string(vr, &v)
        })
    }
}

// ---------------------------------------------------------------------------------------------
// FMU state
// ---------------------------------------------------------------------------------------------

/// Store `snap` into `*state`: overwrite the state it already points to (FMI: "if *FMUstate !=
/// NULL, the FMU overwrites it") or allocate a new one.
///
/// # Safety
/// `state` must be valid for reads and writes of one `fmi2FMUstate`.
unsafe fn store_state<M: FmuModel>(
    i: &mut Instance<M>,
    state: *mut fmi2FMUstate,
    snap: Snapshot<M>,
) -> Result<Status, ModelError> {
    // SAFETY: forwarded contract.
    let slot = unsafe { out_ref(state, "FMUstate") }?;
    if slot.is_null() {
        let p = Box::into_raw(Box::new(snap));
        i.live_states.insert(p as usize);
        *slot = p as fmi2FMUstate;
    } else {
        if !i.live_states.contains(&(*slot as usize)) {
            return Err(ModelError::error(
                "*FMUstate is neither NULL nor a live FMU state of this instance",
            ));
        }
        // SAFETY: the address is in `live_states`, so it is a live `Box<Snapshot<M>>` allocation
        // owned by this instance; the instance mutex is held, so no other reference exists.
        unsafe { *(*slot as *mut Snapshot<M>) = snap };
    }
    Ok(Status::Ok)
}

/// # Safety
/// `state` is any pointer value; it is only dereferenced if it is in `live_states`.
unsafe fn live_state<'a, M: FmuModel>(
    i: &Instance<M>,
    state: fmi2FMUstate,
) -> Result<&'a Snapshot<M>, ModelError> {
    if state.is_null() || !i.live_states.contains(&(state as usize)) {
        return Err(ModelError::error(
            "FMUstate is NULL or not a live FMU state of this instance",
        ));
    }
    // SAFETY: addresses in `live_states` are live `Box<Snapshot<M>>` allocations; they are only
    // freed through this instance, which is locked for the duration of the call.
    Ok(unsafe { &*(state as *const Snapshot<M>) })
}

/// # Safety
/// C contract.
pub unsafe fn get_fmu_state<M: FmuModel>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::GetFMUstate, |i| {
            let snap = i.snapshot();
            store_state(i, state, snap)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn set_fmu_state<M: FmuModel>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::SetFMUstate, |i| {
            let snap = live_state(i, state)?;
            i.restore(snap)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn free_fmu_state<M: FmuModel>(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::FreeFMUstate, |i| {
            let slot = out_ref(state, "FMUstate")?;
            if slot.is_null() {
                return Ok(Status::Ok);
            }
            if !i.live_states.remove(&(*slot as usize)) {
                return Err(ModelError::error(
                    "*FMUstate is not a live FMU state of this instance",
                ));
            }
            // SAFETY: it was in `live_states` (so a live Box) and has just been removed, so it
            // is freed exactly once.
            drop(Box::from_raw(*slot as *mut Snapshot<M>));
            *slot = ptr::null_mut();
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn serialized_fmu_state_size<M: FmuModel>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::SerializedFMUstateSize, |i| {
            let n = i.serialize(live_state(i, state)?)?.len();
            *out_ref(size, "size")? = n;
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn serialize_fmu_state<M: FmuModel>(
    c: fmi2Component,
    state: fmi2FMUstate,
    buf: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::SerializeFMUstate, |i| {
            let bytes = i.serialize(live_state(i, state)?)?;
            if size < bytes.len() {
                return Err(ModelError::error(format!(
                    "buffer of {size} bytes is too small, the state needs {} \
                     (fmi2SerializedFMUstateSize)",
                    bytes.len()
                )));
            }
            let out = slice_mut(buf.cast::<u8>(), bytes.len(), "serializedState")?;
            out.copy_from_slice(&bytes);
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn deserialize_fmu_state<M: FmuModel>(
    c: fmi2Component,
    buf: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::DeSerializeFMUstate, |i| {
            let bytes = slice(buf.cast::<u8>(), size, "serializedState")?;
            let snap = i.deserialize(bytes)?;
            store_state(i, state, snap)
        })
    }
}

/// # Safety
/// C contract.
#[allow(clippy::too_many_arguments)]
pub unsafe fn get_directional_derivative<M: FmuModel>(
    c: fmi2Component,
    unknown: *const fmi2ValueReference,
    n_unknown: usize,
    known: *const fmi2ValueReference,
    n_known: usize,
    dv_known: *const fmi2Real,
    dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::GetDirectionalDerivative, |i| {
            let u = slice(unknown, n_unknown, "vUnknown_ref")?;
            let k = slice(known, n_known, "vKnown_ref")?;
            let dk = slice(dv_known, n_known, "dvKnown")?;
            let du = slice_mut(dv_unknown, n_unknown, "dvUnknown")?;
            i.directional_derivative(u, k, dk, du)
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Model exchange
// ---------------------------------------------------------------------------------------------

/// # Safety
/// C contract.
pub unsafe fn new_discrete_states<M: FmuModel>(
    c: fmi2Component,
    info: *mut fmi2EventInfo,
) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::NewDiscreteStates, |i| {
            let out = out_ref(info, "fmi2eventInfo")?;
            let e = i.new_discrete_states()?;
            *out = fmi2EventInfo {
                newDiscreteStatesNeeded: e.new_discrete_states_needed as fmi2Boolean,
                terminateSimulation: e.terminate_simulation as fmi2Boolean,
                nominalsOfContinuousStatesChanged: e.nominals_of_continuous_states_changed
                    as fmi2Boolean,
                valuesOfContinuousStatesChanged: e.values_of_continuous_states_changed
                    as fmi2Boolean,
                nextEventTimeDefined: e.next_event_time.is_some() as fmi2Boolean,
                nextEventTime: e.next_event_time.unwrap_or(0.0),
            };
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn completed_integrator_step<M: FmuModel>(
    c: fmi2Component,
    _no_set_fmu_state_prior: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::CompletedIntegratorStep, |i| {
            let em = out_ref(enter_event_mode, "enterEventMode")?;
            let ts = out_ref(terminate_simulation, "terminateSimulation")?;
            let r = i.completed_integrator_step()?;
            *em = r.enter_event_mode as fmi2Boolean;
            *ts = r.terminate_simulation as fmi2Boolean;
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn set_time<M: FmuModel>(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    // SAFETY: C contract.
    unsafe { with_instance::<M>(c, Func::SetTime, |i| i.set_time(time)) }
}

/// # Safety
/// C contract.
pub unsafe fn set_continuous_states<M: FmuModel>(
    c: fmi2Component,
    x: *const fmi2Real,
    nx: usize,
) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::SetContinuousStates, |i| {
            i.set_continuous_states(slice(x, nx, "x")?)
        })
    }
}

macro_rules! get_vec {
    ($fn_name:ident, $func:ident, $method:ident, $what:literal) => {
        /// # Safety
        /// C contract of the FMI function.
        pub unsafe fn $fn_name<M: FmuModel>(
            c: fmi2Component,
            x: *mut fmi2Real,
            n: usize,
        ) -> fmi2Status {
            // SAFETY: C contract.
            unsafe { with_instance::<M>(c, Func::$func, |i| i.$method(slice_mut(x, n, $what)?)) }
        }
    };
}

get_vec!(
    get_derivatives,
    GetDerivatives,
    get_derivatives,
    "derivatives"
);
get_vec!(
    get_event_indicators,
    GetEventIndicators,
    get_event_indicators,
    "eventIndicators"
);
get_vec!(
    get_continuous_states,
    GetContinuousStates,
    get_continuous_states,
    "x"
);
get_vec!(
    get_nominals_of_continuous_states,
    GetNominalsOfContinuousStates,
    get_nominals,
    "x_nominal"
);

// ---------------------------------------------------------------------------------------------
// Co-simulation
// ---------------------------------------------------------------------------------------------

/// # Safety
/// C contract.
pub unsafe fn set_real_input_derivatives<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::SetRealInputDerivatives, |i| {
            let vr = slice(vr, nvr, "vr")?;
            let o = slice(order, nvr, "order")?;
            let v = slice(value, nvr, "value")?;
            i.set_real_input_derivatives(vr, o, v)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn get_real_output_derivatives<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::GetRealOutputDerivatives, |i| {
            let vr = slice(vr, nvr, "vr")?;
            let o = slice(order, nvr, "order")?;
            let v = slice_mut(value, nvr, "value")?;
            i.get_real_output_derivatives(vr, o, v)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn do_step<M: FmuModel>(
    c: fmi2Component,
    t: fmi2Real,
    h: fmi2Real,
    _no_set_fmu_state_prior: fmi2Boolean,
) -> fmi2Status {
    // SAFETY: C contract.
    unsafe { with_instance::<M>(c, Func::DoStep, |i| i.do_step(t, h)) }
}

/// # Safety
/// C contract. There is no asynchronous step, so this is always an illegal call.
pub unsafe fn cancel_step<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::CancelStep, |_| {
            Err(ModelError::error("no asynchronous step to cancel"))
        })
    }
}

fn status_kind(s: fmi2StatusKind) -> Result<StatusKind, ModelError> {
    StatusKind::from_raw(s).ok_or_else(|| ModelError::error(format!("unknown fmi2StatusKind {s}")))
}

/// # Safety
/// C contract.
pub unsafe fn get_status<M: FmuModel>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::GetStatus, |i| {
            let out = out_ref(value, "value")?;
            let mut st = Status::Ok;
            let r = i.get_status(status_kind(s)?, &mut st)?;
            if r == Status::Ok {
                *out = st as fmi2Status;
            }
            Ok(r)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn get_real_status<M: FmuModel>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::GetRealStatus, |i| {
            let out = out_ref(value, "value")?;
            i.get_real_status(status_kind(s)?, out)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn get_integer_status<M: FmuModel>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::GetIntegerStatus, |i| {
            let out = out_ref(value, "value")?;
            i.get_integer_status(status_kind(s)?, out)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn get_boolean_status<M: FmuModel>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::GetBooleanStatus, |i| {
            let out = out_ref(value, "value")?;
            let mut b = false;
            let r = i.get_boolean_status(status_kind(s)?, &mut b)?;
            if r == Status::Ok {
                *out = b as fmi2Boolean;
            }
            Ok(r)
        })
    }
}

/// # Safety
/// C contract. The string written is static.
pub unsafe fn get_string_status<M: FmuModel>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::GetStringStatus, |i| {
            let out = out_ref(value, "value")?;
            match i.get_string_status(status_kind(s)?)? {
                Some(cs) => {
                    *out = cs.as_ptr();
                    Ok(Status::Ok)
                }
                None => Ok(Status::Discard),
            }
        })
    }
}
