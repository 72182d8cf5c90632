//! The FMI 3.0 C API on the same instances: generic implementations of every `fmi3*`
//! function (Model Exchange and Co-Simulation; Scheduled Execution is refused), instantiated
//! per model by [`crate::export_fmi3!`]. Like [`crate::ffi`], the only other module with
//! `unsafe`, it converts C arguments and calls the safe [`Instance`]; what is FMI 3.0 here:
//!
//! * value references are those of the table's [`Fmi3Layout`]: `0` is `time`, an array
//!   variable expands to its rows (row-major), `nValues` counts elements;
//! * `fmi3EnterInitializationMode` = `fmi2SetupExperiment` + `fmi2EnterInitializationMode`;
//!   `fmi3DoStep` returns `lastSuccessfulTime` and `terminateSimulation` itself;
//! * `resourcePath` is a directory path; `instantiationToken` is the table's GUID;
//! * the log callback is not variadic; `fmi3Boolean` is C `bool`;
//! * types the table has no variables of (Float32, the other integer widths, Binary, Clock)
//!   answer an empty request with OK and any value reference with an error naming it;
//!   clocks, configuration mode, adjoint derivatives, per-element dependencies and
//!   `fmi3EvaluateDiscreteStates` are not provided (the model description says so).
#![allow(unsafe_code)]

use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

pub use fmi_sys::fmi3 as sys;
use sys::{
    fmi3Boolean, fmi3Byte, fmi3FMUState, fmi3Float64, fmi3Instance, fmi3InstanceEnvironment,
    fmi3Int32, fmi3LogMessageCallback, fmi3Status, fmi3String, fmi3ValueReference,
};
use ves_modeldescription::fmi3::TIME_VR;
use ves_modeldescription::BaseType;

use crate::core::{FmiVersion, Func, Instance};
use crate::ffi::{
    self, c_str, handle, new_handle, out_ref, slice, slice_mut, to_cstring_lossy, with_instance,
};
use crate::logger::{LogSink, Logger, Status};
use crate::model::{FmuKind, FmuModel, ModelError, Severity};

/// The importer's FMI 3.0 log callback.
struct CallbackSink3 {
    logger: unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String),
    env: fmi3InstanceEnvironment,
}

// SAFETY: as for the FMI 2.0 sink: `env` is only handed back to the importer's callback, which
// FMI 3.0 requires to stay valid for the instance's lifetime; one thread at a time uses an
// instance (the instance mutex).
unsafe impl Send for CallbackSink3 {}
// SAFETY: see `Send`; no interior mutability.
unsafe impl Sync for CallbackSink3 {}

impl LogSink for CallbackSink3 {
    fn log(&self, status: Status, category: &str, message: &str) {
        let category = to_cstring_lossy(category);
        let message = to_cstring_lossy(message);
        // SAFETY: the callback and environment come from the importer's instantiate call
        // (valid for the instance's lifetime); both strings are NUL-terminated and outlive it.
        unsafe {
            (self.logger)(
                self.env,
                status as fmi3Status,
                category.as_ptr(),
                message.as_ptr(),
            )
        }
    }
}

pub fn get_version() -> *const c_char {
    sys::fmi3Version.as_ptr().cast()
}

/// # Safety
/// C contract of `fmi3InstantiateModelExchange` / `fmi3InstantiateCoSimulation`.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate<M: FmuModel>(
    kind: FmuKind,
    instance_name: fmi3String,
    token: fmi3String,
    resource_path: fmi3String,
    visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    env: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    let sink: Option<Box<dyn LogSink>> =
        log_message.map(|lg| Box::new(CallbackSink3 { logger: lg, env }) as Box<dyn LogSink>);
    let logger = Logger::new(sink, logging_on);
    let func = match kind {
        FmuKind::ModelExchange => "fmi3InstantiateModelExchange",
        FmuKind::CoSimulation => "fmi3InstantiateCoSimulation",
    };
    new_handle(&logger, func, FmiVersion::Fmi3, || {
        if instance_name.is_null() {
            return Err("instanceName is NULL".into());
        }
        // SAFETY: non-NULL C string from the importer.
        let name = unsafe { CStr::from_ptr(instance_name) }.to_string_lossy();
        if token.is_null() {
            return Err("instantiationToken is NULL".into());
        }
        // SAFETY: non-NULL C string from the importer.
        let token = unsafe { CStr::from_ptr(token) }.to_string_lossy();
        let resource = if resource_path.is_null() {
            None
        } else {
            // SAFETY: non-NULL C string from the importer.
            Some(unsafe { CStr::from_ptr(resource_path) }.to_string_lossy())
        };
        Ok(Instance::<M>::create_fmi3(
            &name,
            kind,
            &token,
            resource.as_deref(),
            visible,
            logger.clone(),
        ))
    })
}

/// An instantiation this FMU refuses (Scheduled Execution; Co-Simulation with
/// `eventModeUsed`): `message` through the importer's callback, NULL.
///
/// # Safety
/// C contract of the FMI instantiate functions (`log_message` and `env` from the importer).
pub unsafe fn refuse_instantiation(
    env: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    message: &str,
) -> fmi3Instance {
    let sink: Option<Box<dyn LogSink>> =
        log_message.map(|lg| Box::new(CallbackSink3 { logger: lg, env }) as Box<dyn LogSink>);
    let _ = catch_unwind(AssertUnwindSafe(|| Logger::new(sink, true).error(message)));
    ptr::null_mut()
}

/// # Safety
/// C contract.
pub unsafe fn set_debug_logging<M: FmuModel>(
    c: fmi3Instance,
    logging_on: fmi3Boolean,
    n: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::SetDebugLogging, |i| {
            let ptrs = slice(categories, n, "categories")?;
            let mut names = Vec::with_capacity(n);
            for (k, &p) in ptrs.iter().enumerate() {
                names.push(c_str(p, &format!("categories[{k}]"))?);
            }
            i.set_debug_logging(logging_on, &names)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn enter_initialization_mode<M: FmuModel>(
    c: fmi3Instance,
    tolerance_defined: fmi3Boolean,
    tolerance: fmi3Float64,
    start: fmi3Float64,
    stop_defined: fmi3Boolean,
    stop: fmi3Float64,
) -> fmi3Status {
    // SAFETY: C contract.
    let s = unsafe {
        with_instance::<M>(c, Func::SetupExperiment, |i| {
            i.setup_experiment(
                tolerance_defined.then_some(tolerance),
                start,
                stop_defined.then_some(stop),
            )
        })
    };
    if s > Status::Warning as fmi3Status {
        return s;
    }
    // SAFETY: C contract.
    let s2 = unsafe { ffi::enter_initialization_mode::<M>(c) };
    s.max(s2)
}

/// Refuses a function the FMU does not provide: logs `"<name>: <why>"` and returns
/// `fmi3Error` (the instance enters the error state, as for any error).
///
/// # Safety
/// `c` as for [`handle`].
pub unsafe fn not_provided<M: FmuModel>(c: fmi3Instance, name: &str, why: &str) -> fmi3Status {
    // SAFETY: forwarded contract.
    let Some(h) = (unsafe { handle::<M>(c) }) else {
        return Status::Error as fmi3Status;
    };
    let _ = catch_unwind(AssertUnwindSafe(|| {
        h.logger.error(&format!("{name}: {why}"));
        let mut g = h.inner.lock().unwrap_or_else(|p| p.into_inner());
        g.fail(Severity::Error);
    }));
    Status::Error as fmi3Status
}

/// A get/set of a type the table has no variable of: an empty request is OK, a value
/// reference is an error naming it.
///
/// # Safety
/// `c` as for [`handle`]; `vr` valid for `nvr` elements.
pub unsafe fn no_such_type<M: FmuModel>(
    c: fmi3Instance,
    name: &str,
    ty: &str,
    vr: *const fmi3ValueReference,
    nvr: usize,
) -> fmi3Status {
    if nvr == 0 {
        // SAFETY: forwarded contract.
        return match unsafe { handle::<M>(c) } {
            Some(_) => Status::Ok as fmi3Status,
            None => Status::Error as fmi3Status,
        };
    }
    // SAFETY: forwarded contract.
    let first = unsafe { slice(vr, nvr, "valueReferences") }
        .ok()
        .and_then(|v| v.first().copied());
    let why = match first {
        Some(v) => format!("this FMU has no {ty} variables (value reference {v})"),
        None => "argument valueReferences is NULL".to_owned(),
    };
    // SAFETY: forwarded contract.
    unsafe { not_provided::<M>(c, name, &why) }
}

/// The FMI 2.0 value references (table rows) of FMI 3.0 value references of base type `ty`,
/// grouped per FMI 3.0 variable (`None` for `time`).
fn expand<M: FmuModel>(
    i: &Instance<M>,
    vrs: &[u32],
    ty: BaseType,
) -> Result<Vec<Option<Vec<u32>>>, ModelError> {
    let table = i.table();
    let layout = table.fmi3_layout();
    vrs.iter()
        .map(|&vr| {
            if vr == TIME_VR && ty == BaseType::Real {
                return Ok(None);
            }
            let v = layout.var(vr).filter(|v| v.base == ty).ok_or_else(|| {
                ModelError::error(format!(
                    "unknown {} value reference {vr}",
                    match ty {
                        BaseType::Real => "Float64",
                        BaseType::Integer => "Int32",
                        BaseType::Boolean => "Boolean",
                        BaseType::String => "String",
                    }
                ))
            })?;
            Ok(Some(
                v.rows
                    .iter()
                    .map(|&r| table.specs()[r].value_reference)
                    .collect(),
            ))
        })
        .collect()
}

fn n_elements(groups: &[Option<Vec<u32>>]) -> usize {
    groups.iter().map(|g| g.as_ref().map_or(1, Vec::len)).sum()
}

fn check_n(what: &str, got: usize, want: usize) -> Result<(), ModelError> {
    if got != want {
        return Err(ModelError::error(format!(
            "{what} = {got}, but the value references have {want} elements"
        )));
    }
    Ok(())
}

/// Flattens groups with no `time` in them (setters, Int32, Boolean, String).
fn flat(groups: Vec<Option<Vec<u32>>>, what: &str) -> Result<Vec<u32>, ModelError> {
    let mut out = Vec::new();
    for g in groups {
        match g {
            Some(v) => out.extend(v),
            None => {
                return Err(ModelError::error(format!(
                    "the independent variable time (value reference {TIME_VR}) cannot be {what}"
                )))
            }
        }
    }
    Ok(out)
}

/// # Safety
/// C contract.
pub unsafe fn get_float64<M: FmuModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::GetReal, |i| {
            let vr = slice(vr, nvr, "valueReferences")?;
            let groups = expand(i, vr, BaseType::Real)?;
            check_n("nValues", n_values, n_elements(&groups))?;
            let out = slice_mut(values, n_values, "values")?;
            let mut pos = 0;
            let mut status = Status::Ok;
            for g in &groups {
                match g {
                    None => {
                        out[pos] = i.time();
                        pos += 1;
                    }
                    Some(v) => {
                        status = status.max(i.get_real(v, &mut out[pos..pos + v.len()])?);
                        pos += v.len();
                    }
                }
            }
            Ok(status)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn set_float64<M: FmuModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::SetReal, |i| {
            let vr = slice(vr, nvr, "valueReferences")?;
            let vrs = flat(expand(i, vr, BaseType::Real)?, "set")?;
            check_n("nValues", n_values, vrs.len())?;
            i.set_real(&vrs, slice(values, n_values, "values")?)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn get_int32<M: FmuModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::GetInteger, |i| {
            let vr = slice(vr, nvr, "valueReferences")?;
            let vrs = flat(expand(i, vr, BaseType::Integer)?, "read as Int32")?;
            check_n("nValues", n_values, vrs.len())?;
            i.get_integer(&vrs, slice_mut(values, n_values, "values")?)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn set_int32<M: FmuModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::SetInteger, |i| {
            let vr = slice(vr, nvr, "valueReferences")?;
            let vrs = flat(expand(i, vr, BaseType::Integer)?, "set")?;
            check_n("nValues", n_values, vrs.len())?;
            i.set_integer(&vrs, slice(values, n_values, "values")?)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn get_boolean<M: FmuModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::GetBoolean, |i| {
            let vr = slice(vr, nvr, "valueReferences")?;
            let vrs = flat(expand(i, vr, BaseType::Boolean)?, "read as Boolean")?;
            check_n("nValues", n_values, vrs.len())?;
            i.get_boolean(&vrs, slice_mut(values, n_values, "values")?)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn set_boolean<M: FmuModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::SetBoolean, |i| {
            let vr = slice(vr, nvr, "valueReferences")?;
            let vrs = flat(expand(i, vr, BaseType::Boolean)?, "set")?;
            check_n("nValues", n_values, vrs.len())?;
            i.set_boolean(&vrs, slice(values, n_values, "values")?)
        })
    }
}

/// # Safety
/// C contract. The strings written are owned by the instance and valid until the next
/// `fmi3GetString` or `fmi3FreeInstance`.
pub unsafe fn get_string<M: FmuModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3String,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::GetString, |i| {
            let vr = slice(vr, nvr, "valueReferences")?;
            let vrs = flat(expand(i, vr, BaseType::String)?, "read as String")?;
            check_n("nValues", n_values, vrs.len())?;
            let out = slice_mut(values, n_values, "values")?;
            let s = i.get_string(&vrs)?;
            for (o, cs) in out.iter_mut().zip(&i.strings) {
                *o = cs.as_ptr();
            }
            Ok(s)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn set_string<M: FmuModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3String,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::SetString, |i| {
            let vr = slice(vr, nvr, "valueReferences")?;
            let vrs = flat(expand(i, vr, BaseType::String)?, "set")?;
            check_n("nValues", n_values, vrs.len())?;
            let ptrs = slice(values, n_values, "values")?;
            let mut strs: Vec<CString> = Vec::with_capacity(n_values);
            for (k, &p) in ptrs.iter().enumerate() {
                strs.push(CString::new(c_str(p, &format!("values[{k}]"))?).expect("no NUL"));
            }
            let refs: Vec<&str> = strs
                .iter()
                .map(|s| s.to_str().expect("was UTF-8"))
                .collect();
            i.set_string(&vrs, &refs)
        })
    }
}

// ---- FMU state ----

/// # Safety
/// C contract.
pub unsafe fn serialize_fmu_state<M: FmuModel>(
    c: fmi3Instance,
    state: fmi3FMUState,
    buf: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    // SAFETY: C contract; fmi3Byte and fmi2Byte are both one byte.
    unsafe { ffi::serialize_fmu_state::<M>(c, state, buf.cast(), size) }
}

/// # Safety
/// C contract.
pub unsafe fn deserialize_fmu_state<M: FmuModel>(
    c: fmi3Instance,
    buf: *const fmi3Byte,
    size: usize,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: C contract; fmi3Byte and fmi2Byte are both one byte.
    unsafe { ffi::deserialize_fmu_state::<M>(c, buf.cast(), size, state) }
}

/// # Safety
/// C contract.
#[allow(clippy::too_many_arguments)]
pub unsafe fn get_directional_derivative<M: FmuModel>(
    c: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    n_unknowns: usize,
    knowns: *const fmi3ValueReference,
    n_knowns: usize,
    seed: *const fmi3Float64,
    n_seed: usize,
    sensitivity: *mut fmi3Float64,
    n_sensitivity: usize,
) -> fmi3Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::GetDirectionalDerivative, |i| {
            let u = flat(
                expand(i, slice(unknowns, n_unknowns, "unknowns")?, BaseType::Real)?,
                "an unknown",
            )?;
            let k = flat(
                expand(i, slice(knowns, n_knowns, "knowns")?, BaseType::Real)?,
                "a known",
            )?;
            check_n("nSeed", n_seed, k.len())?;
            check_n("nSensitivity", n_sensitivity, u.len())?;
            let dk = slice(seed, n_seed, "seed")?;
            let du = slice_mut(sensitivity, n_sensitivity, "sensitivity")?;
            i.directional_derivative(&u, &k, dk, du)
        })
    }
}

// ---- Model exchange ----

/// # Safety
/// C contract.
#[allow(clippy::too_many_arguments)]
pub unsafe fn update_discrete_states<M: FmuModel>(
    c: fmi3Instance,
    discrete_states_need_update: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    nominals_changed: *mut fmi3Boolean,
    values_changed: *mut fmi3Boolean,
    next_event_time_defined: *mut fmi3Boolean,
    next_event_time: *mut fmi3Float64,
) -> fmi3Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::NewDiscreteStates, |i| {
            let a = out_ref(discrete_states_need_update, "discreteStatesNeedUpdate")?;
            let b = out_ref(terminate_simulation, "terminateSimulation")?;
            let n = out_ref(nominals_changed, "nominalsOfContinuousStatesChanged")?;
            let v = out_ref(values_changed, "valuesOfContinuousStatesChanged")?;
            let td = out_ref(next_event_time_defined, "nextEventTimeDefined")?;
            let t = out_ref(next_event_time, "nextEventTime")?;
            let e = i.new_discrete_states()?;
            *a = e.new_discrete_states_needed;
            *b = e.terminate_simulation;
            *n = e.nominals_of_continuous_states_changed;
            *v = e.values_of_continuous_states_changed;
            *td = e.next_event_time.is_some();
            *t = e.next_event_time.unwrap_or(0.0);
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn completed_integrator_step<M: FmuModel>(
    c: fmi3Instance,
    _no_set_fmu_state_prior: fmi3Boolean,
    enter_event_mode: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
) -> fmi3Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::CompletedIntegratorStep, |i| {
            let em = out_ref(enter_event_mode, "enterEventMode")?;
            let ts = out_ref(terminate_simulation, "terminateSimulation")?;
            let r = i.completed_integrator_step()?;
            *em = r.enter_event_mode;
            *ts = r.terminate_simulation;
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn get_number_of_continuous_states<M: FmuModel>(
    c: fmi3Instance,
    n: *mut usize,
) -> fmi3Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::GetNumberOfContinuousStates, |i| {
            *out_ref(n, "nContinuousStates")? = i.table().n_states();
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// C contract.
pub unsafe fn get_number_of_event_indicators<M: FmuModel>(
    c: fmi3Instance,
    n: *mut usize,
) -> fmi3Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::GetNumberOfEventIndicators, |i| {
            *out_ref(n, "nEventIndicators")? = i.n_event_indicators();
            Ok(Status::Ok)
        })
    }
}

// ---- Co-simulation ----

/// # Safety
/// C contract.
pub unsafe fn get_output_derivatives<M: FmuModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    orders: *const fmi3Int32,
    values: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::GetRealOutputDerivatives, |i| {
            let vr = slice(vr, nvr, "valueReferences")?;
            let orders = slice(orders, nvr, "orders")?;
            let groups = expand(i, vr, BaseType::Real)?;
            let mut vrs = Vec::new();
            let mut ord = Vec::new();
            for (g, &o) in groups.into_iter().zip(orders) {
                let g = flat(vec![g], "differentiated")?;
                ord.extend(std::iter::repeat_n(o, g.len()));
                vrs.extend(g);
            }
            check_n("nValues", n_values, vrs.len())?;
            i.get_real_output_derivatives(&vrs, &ord, slice_mut(values, n_values, "values")?)
        })
    }
}

/// # Safety
/// C contract.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: FmuModel>(
    c: fmi3Instance,
    t: fmi3Float64,
    h: fmi3Float64,
    _no_set_fmu_state_prior: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    // SAFETY: C contract.
    unsafe {
        with_instance::<M>(c, Func::DoStep, |i| {
            let ev = out_ref(event_handling_needed, "eventHandlingNeeded")?;
            let ts = out_ref(terminate_simulation, "terminateSimulation")?;
            let er = out_ref(early_return, "earlyReturn")?;
            let lst = out_ref(last_successful_time, "lastSuccessfulTime")?;
            let r = i.do_step(t, h);
            *ev = false;
            *er = false;
            *ts = i.terminated();
            *lst = i.last_successful_time();
            match r? {
                // The model asked to end the simulation after a complete step: FMI 3.0 says
                // so with terminateSimulation, not with a discarded step.
                Status::Discard if i.terminated() => Ok(Status::Ok),
                s => Ok(s),
            }
        })
    }
}
