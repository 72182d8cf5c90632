//! The [`export_fmi2!`](crate::export_fmi2) macro.

/// Emit the complete FMI 2.0 C API (Model Exchange and Co-Simulation, every `fmi2*` symbol) for
/// a model type implementing [`FmuModel`](crate::FmuModel). Invoke it once, at the top level
/// of a `cdylib` crate:
///
/// ```ignore
/// struct MyModel { /* ... */ }
/// impl ves_fmi_export::FmuModel for MyModel { /* ... */ }
/// ves_fmi_export::export_fmi2!(MyModel);
/// ```
///
/// Every symbol is also checked at compile time against the function-pointer type bindgen
/// generated from the official `fmi2FunctionTypes.h` (via `fmi-sys`), so a signature mismatch
/// does not compile.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        #[allow(unsafe_code, non_snake_case, clippy::missing_safety_doc)]
        const _: () = {
            use ::std::os::raw::c_char;
            use $crate::ffi as __ffi;
            use $crate::ffi::sys as __s;

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                __ffi::get_types_platform()
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetVersion() -> *const c_char {
                __ffi::get_version()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: __s::fmi2Component,
                logging_on: __s::fmi2Boolean,
                n: usize,
                categories: *const __s::fmi2String,
            ) -> __s::fmi2Status {
                unsafe { __ffi::set_debug_logging::<$model>(c, logging_on, n, categories) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Instantiate(
                instance_name: __s::fmi2String,
                fmu_type: __s::fmi2Type,
                guid: __s::fmi2String,
                resource_location: __s::fmi2String,
                functions: *const __s::fmi2CallbackFunctions,
                visible: __s::fmi2Boolean,
                logging_on: __s::fmi2Boolean,
            ) -> __s::fmi2Component {
                unsafe {
                    __ffi::instantiate::<$model>(
                        instance_name,
                        fmu_type,
                        guid,
                        resource_location,
                        functions,
                        visible,
                        logging_on,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeInstance(c: __s::fmi2Component) {
                unsafe { __ffi::free_instance::<$model>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: __s::fmi2Component,
                tolerance_defined: __s::fmi2Boolean,
                tolerance: __s::fmi2Real,
                start_time: __s::fmi2Real,
                stop_time_defined: __s::fmi2Boolean,
                stop_time: __s::fmi2Real,
            ) -> __s::fmi2Status {
                unsafe {
                    __ffi::setup_experiment::<$model>(
                        c,
                        tolerance_defined,
                        tolerance,
                        start_time,
                        stop_time_defined,
                        stop_time,
                    )
                }
            }
            $crate::__fmi2_simple!($model,
                fmi2EnterInitializationMode => enter_initialization_mode,
                fmi2ExitInitializationMode => exit_initialization_mode,
                fmi2Terminate => terminate,
                fmi2Reset => reset,
                fmi2EnterEventMode => enter_event_mode,
                fmi2EnterContinuousTimeMode => enter_continuous_time_mode,
                fmi2CancelStep => cancel_step
            );
            $crate::__fmi2_array!($model,
                fmi2GetReal => get_real(*mut __s::fmi2Real),
                fmi2GetInteger => get_integer(*mut __s::fmi2Integer),
                fmi2GetBoolean => get_boolean(*mut __s::fmi2Boolean),
                fmi2GetString => get_string(*mut __s::fmi2String),
                fmi2SetReal => set_real(*const __s::fmi2Real),
                fmi2SetInteger => set_integer(*const __s::fmi2Integer),
                fmi2SetBoolean => set_boolean(*const __s::fmi2Boolean),
                fmi2SetString => set_string(*const __s::fmi2String)
            );
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetFMUstate(
                c: __s::fmi2Component,
                state: *mut __s::fmi2FMUstate,
            ) -> __s::fmi2Status {
                unsafe { __ffi::get_fmu_state::<$model>(c, state) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetFMUstate(
                c: __s::fmi2Component,
                state: __s::fmi2FMUstate,
            ) -> __s::fmi2Status {
                unsafe { __ffi::set_fmu_state::<$model>(c, state) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: __s::fmi2Component,
                state: *mut __s::fmi2FMUstate,
            ) -> __s::fmi2Status {
                unsafe { __ffi::free_fmu_state::<$model>(c, state) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: __s::fmi2Component,
                state: __s::fmi2FMUstate,
                size: *mut usize,
            ) -> __s::fmi2Status {
                unsafe { __ffi::serialized_fmu_state_size::<$model>(c, state, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: __s::fmi2Component,
                state: __s::fmi2FMUstate,
                buf: *mut __s::fmi2Byte,
                size: usize,
            ) -> __s::fmi2Status {
                unsafe { __ffi::serialize_fmu_state::<$model>(c, state, buf, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: __s::fmi2Component,
                buf: *const __s::fmi2Byte,
                size: usize,
                state: *mut __s::fmi2FMUstate,
            ) -> __s::fmi2Status {
                unsafe { __ffi::deserialize_fmu_state::<$model>(c, buf, size, state) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: __s::fmi2Component,
                unknown: *const __s::fmi2ValueReference,
                n_unknown: usize,
                known: *const __s::fmi2ValueReference,
                n_known: usize,
                dv_known: *const __s::fmi2Real,
                dv_unknown: *mut __s::fmi2Real,
            ) -> __s::fmi2Status {
                unsafe {
                    __ffi::get_directional_derivative::<$model>(
                        c, unknown, n_unknown, known, n_known, dv_known, dv_unknown,
                    )
                }
            }
            // ---- Model Exchange ----
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2NewDiscreteStates(
                c: __s::fmi2Component,
                info: *mut __s::fmi2EventInfo,
            ) -> __s::fmi2Status {
                unsafe { __ffi::new_discrete_states::<$model>(c, info) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
                c: __s::fmi2Component,
                no_set_prior: __s::fmi2Boolean,
                enter_event_mode: *mut __s::fmi2Boolean,
                terminate_simulation: *mut __s::fmi2Boolean,
            ) -> __s::fmi2Status {
                unsafe {
                    __ffi::completed_integrator_step::<$model>(
                        c,
                        no_set_prior,
                        enter_event_mode,
                        terminate_simulation,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetTime(
                c: __s::fmi2Component,
                time: __s::fmi2Real,
            ) -> __s::fmi2Status {
                unsafe { __ffi::set_time::<$model>(c, time) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetContinuousStates(
                c: __s::fmi2Component,
                x: *const __s::fmi2Real,
                nx: usize,
            ) -> __s::fmi2Status {
                unsafe { __ffi::set_continuous_states::<$model>(c, x, nx) }
            }
            $crate::__fmi2_vec!($model,
                fmi2GetDerivatives => get_derivatives,
                fmi2GetEventIndicators => get_event_indicators,
                fmi2GetContinuousStates => get_continuous_states,
                fmi2GetNominalsOfContinuousStates => get_nominals_of_continuous_states
            );
            // ---- Co-Simulation ----
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: __s::fmi2Component,
                vr: *const __s::fmi2ValueReference,
                nvr: usize,
                order: *const __s::fmi2Integer,
                value: *const __s::fmi2Real,
            ) -> __s::fmi2Status {
                unsafe { __ffi::set_real_input_derivatives::<$model>(c, vr, nvr, order, value) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: __s::fmi2Component,
                vr: *const __s::fmi2ValueReference,
                nvr: usize,
                order: *const __s::fmi2Integer,
                value: *mut __s::fmi2Real,
            ) -> __s::fmi2Status {
                unsafe { __ffi::get_real_output_derivatives::<$model>(c, vr, nvr, order, value) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DoStep(
                c: __s::fmi2Component,
                t: __s::fmi2Real,
                h: __s::fmi2Real,
                no_set_prior: __s::fmi2Boolean,
            ) -> __s::fmi2Status {
                unsafe { __ffi::do_step::<$model>(c, t, h, no_set_prior) }
            }
            $crate::__fmi2_status!($model,
                fmi2GetStatus => get_status(__s::fmi2Status),
                fmi2GetRealStatus => get_real_status(__s::fmi2Real),
                fmi2GetIntegerStatus => get_integer_status(__s::fmi2Integer),
                fmi2GetBooleanStatus => get_boolean_status(__s::fmi2Boolean),
                fmi2GetStringStatus => get_string_status(__s::fmi2String)
            );

            // Compile-time signature check against the header-generated function types.
            const _: () = {
                let _: __s::fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);
                let _: __s::fmi2GetVersionTYPE = Some(fmi2GetVersion);
                let _: __s::fmi2SetDebugLoggingTYPE = Some(fmi2SetDebugLogging);
                let _: __s::fmi2InstantiateTYPE = Some(fmi2Instantiate);
                let _: __s::fmi2FreeInstanceTYPE = Some(fmi2FreeInstance);
                let _: __s::fmi2SetupExperimentTYPE = Some(fmi2SetupExperiment);
                let _: __s::fmi2EnterInitializationModeTYPE = Some(fmi2EnterInitializationMode);
                let _: __s::fmi2ExitInitializationModeTYPE = Some(fmi2ExitInitializationMode);
                let _: __s::fmi2TerminateTYPE = Some(fmi2Terminate);
                let _: __s::fmi2ResetTYPE = Some(fmi2Reset);
                let _: __s::fmi2GetRealTYPE = Some(fmi2GetReal);
                let _: __s::fmi2GetIntegerTYPE = Some(fmi2GetInteger);
                let _: __s::fmi2GetBooleanTYPE = Some(fmi2GetBoolean);
                let _: __s::fmi2GetStringTYPE = Some(fmi2GetString);
                let _: __s::fmi2SetRealTYPE = Some(fmi2SetReal);
                let _: __s::fmi2SetIntegerTYPE = Some(fmi2SetInteger);
                let _: __s::fmi2SetBooleanTYPE = Some(fmi2SetBoolean);
                let _: __s::fmi2SetStringTYPE = Some(fmi2SetString);
                let _: __s::fmi2GetFMUstateTYPE = Some(fmi2GetFMUstate);
                let _: __s::fmi2SetFMUstateTYPE = Some(fmi2SetFMUstate);
                let _: __s::fmi2FreeFMUstateTYPE = Some(fmi2FreeFMUstate);
                let _: __s::fmi2SerializedFMUstateSizeTYPE = Some(fmi2SerializedFMUstateSize);
                let _: __s::fmi2SerializeFMUstateTYPE = Some(fmi2SerializeFMUstate);
                let _: __s::fmi2DeSerializeFMUstateTYPE = Some(fmi2DeSerializeFMUstate);
                let _: __s::fmi2GetDirectionalDerivativeTYPE = Some(fmi2GetDirectionalDerivative);
                let _: __s::fmi2EnterEventModeTYPE = Some(fmi2EnterEventMode);
                let _: __s::fmi2NewDiscreteStatesTYPE = Some(fmi2NewDiscreteStates);
                let _: __s::fmi2EnterContinuousTimeModeTYPE = Some(fmi2EnterContinuousTimeMode);
                let _: __s::fmi2CompletedIntegratorStepTYPE = Some(fmi2CompletedIntegratorStep);
                let _: __s::fmi2SetTimeTYPE = Some(fmi2SetTime);
                let _: __s::fmi2SetContinuousStatesTYPE = Some(fmi2SetContinuousStates);
                let _: __s::fmi2GetDerivativesTYPE = Some(fmi2GetDerivatives);
                let _: __s::fmi2GetEventIndicatorsTYPE = Some(fmi2GetEventIndicators);
                let _: __s::fmi2GetContinuousStatesTYPE = Some(fmi2GetContinuousStates);
                let _: __s::fmi2GetNominalsOfContinuousStatesTYPE =
                    Some(fmi2GetNominalsOfContinuousStates);
                let _: __s::fmi2SetRealInputDerivativesTYPE = Some(fmi2SetRealInputDerivatives);
                let _: __s::fmi2GetRealOutputDerivativesTYPE = Some(fmi2GetRealOutputDerivatives);
                let _: __s::fmi2DoStepTYPE = Some(fmi2DoStep);
                let _: __s::fmi2CancelStepTYPE = Some(fmi2CancelStep);
                let _: __s::fmi2GetStatusTYPE = Some(fmi2GetStatus);
                let _: __s::fmi2GetRealStatusTYPE = Some(fmi2GetRealStatus);
                let _: __s::fmi2GetIntegerStatusTYPE = Some(fmi2GetIntegerStatus);
                let _: __s::fmi2GetBooleanStatusTYPE = Some(fmi2GetBooleanStatus);
                let _: __s::fmi2GetStringStatusTYPE = Some(fmi2GetStringStatus);
            };
        };
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_simple {
    ($model:ty, $($name:ident => $f:ident),* $(,)?) => {$(
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(c: $crate::ffi::sys::fmi2Component) -> $crate::ffi::sys::fmi2Status {
            unsafe { $crate::ffi::$f::<$model>(c) }
        }
    )*};
}

#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_array {
    ($model:ty, $($name:ident => $f:ident($vt:ty)),* $(,)?) => {$(
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: $crate::ffi::sys::fmi2Component,
            vr: *const $crate::ffi::sys::fmi2ValueReference,
            nvr: usize,
            value: $vt,
        ) -> $crate::ffi::sys::fmi2Status {
            unsafe { $crate::ffi::$f::<$model>(c, vr, nvr, value) }
        }
    )*};
}

#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_vec {
    ($model:ty, $($name:ident => $f:ident),* $(,)?) => {$(
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: $crate::ffi::sys::fmi2Component,
            x: *mut $crate::ffi::sys::fmi2Real,
            n: usize,
        ) -> $crate::ffi::sys::fmi2Status {
            unsafe { $crate::ffi::$f::<$model>(c, x, n) }
        }
    )*};
}

#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_status {
    ($model:ty, $($name:ident => $f:ident($vt:ty)),* $(,)?) => {$(
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: $crate::ffi::sys::fmi2Component,
            s: $crate::ffi::sys::fmi2StatusKind,
            value: *mut $vt,
        ) -> $crate::ffi::sys::fmi2Status {
            unsafe { $crate::ffi::$f::<$model>(c, s, value) }
        }
    )*};
}
