//! The [`export_fmi3!`](crate::export_fmi3) macro.

/// Emit the complete FMI 3.0 C API (every `fmi3*` symbol of Model Exchange, Co-Simulation
/// and Scheduled Execution, the last refused) for a model type implementing
/// [`FmuModel`](crate::FmuModel), on the same instances and table as
/// [`export_fmi2!`](crate::export_fmi2): invoke both in one `cdylib` and the binary serves
/// an FMI 2.0 and an FMI 3.0 model description. Every symbol is checked at compile time
/// against the function-pointer type bindgen generated from the official
/// `fmi3FunctionTypes.h` (via `fmi-sys`).
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        #[allow(unsafe_code, non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
        const _: () = {
            use ::std::os::raw::c_char;
            use $crate::ffi as __f2;
            use $crate::ffi3 as __f3;
            use $crate::ffi3::sys as __s;
            type I = __s::fmi3Instance;
            type S = __s::fmi3Status;
            type Vr = __s::fmi3ValueReference;

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi3GetVersion() -> *const c_char {
                __f3::get_version()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetDebugLogging(
                c: I,
                on: __s::fmi3Boolean,
                n: usize,
                categories: *const __s::fmi3String,
            ) -> S {
                unsafe { __f3::set_debug_logging::<$model>(c, on, n, categories) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(
                name: __s::fmi3String,
                token: __s::fmi3String,
                resource_path: __s::fmi3String,
                visible: __s::fmi3Boolean,
                logging_on: __s::fmi3Boolean,
                env: __s::fmi3InstanceEnvironment,
                log: __s::fmi3LogMessageCallback,
            ) -> I {
                unsafe {
                    __f3::instantiate::<$model>(
                        $crate::FmuKind::ModelExchange,
                        name, token, resource_path, visible, logging_on, env, log,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
                name: __s::fmi3String,
                token: __s::fmi3String,
                resource_path: __s::fmi3String,
                visible: __s::fmi3Boolean,
                logging_on: __s::fmi3Boolean,
                event_mode_used: __s::fmi3Boolean,
                _early_return_allowed: __s::fmi3Boolean,
                _required_intermediate: *const Vr,
                _n_required_intermediate: usize,
                env: __s::fmi3InstanceEnvironment,
                log: __s::fmi3LogMessageCallback,
                _intermediate_update: __s::fmi3IntermediateUpdateCallback,
            ) -> I {
                // providesIntermediateUpdate is false and no step returns early: the
                // intermediate variables and earlyReturnAllowed have no effect. hasEventMode
                // is false: eventModeUsed = true is refused.
                if event_mode_used {
                    return unsafe {
                        __f3::refuse_instantiation(
                            env,
                            log,
                            "fmi3InstantiateCoSimulation: eventModeUsed = true, but this FMU \
                             declares hasEventMode=\"false\"",
                        )
                    };
                }
                unsafe {
                    __f3::instantiate::<$model>(
                        $crate::FmuKind::CoSimulation,
                        name, token, resource_path, visible, logging_on, env, log,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
                _name: __s::fmi3String,
                _token: __s::fmi3String,
                _resource_path: __s::fmi3String,
                _visible: __s::fmi3Boolean,
                _logging_on: __s::fmi3Boolean,
                env: __s::fmi3InstanceEnvironment,
                log: __s::fmi3LogMessageCallback,
                _clock_update: __s::fmi3ClockUpdateCallback,
                _lock: __s::fmi3LockPreemptionCallback,
                _unlock: __s::fmi3UnlockPreemptionCallback,
            ) -> I {
                unsafe {
                    __f3::refuse_instantiation(
                        env,
                        log,
                        "fmi3InstantiateScheduledExecution: this FMU implements Model Exchange \
                         and Co-Simulation only",
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeInstance(c: I) {
                unsafe { __f2::free_instance::<$model>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(
                c: I,
                tolerance_defined: __s::fmi3Boolean,
                tolerance: f64,
                start: f64,
                stop_defined: __s::fmi3Boolean,
                stop: f64,
            ) -> S {
                unsafe {
                    __f3::enter_initialization_mode::<$model>(
                        c, tolerance_defined, tolerance, start, stop_defined, stop,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(c: I) -> S {
                unsafe { __f2::exit_initialization_mode::<$model>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterEventMode(c: I) -> S {
                unsafe { __f2::enter_event_mode::<$model>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Terminate(c: I) -> S {
                unsafe { __f2::terminate::<$model>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Reset(c: I) -> S {
                unsafe { __f2::reset::<$model>(c) }
            }

            // ---- get / set ----
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat64(
                c: I, vr: *const Vr, nvr: usize, v: *mut f64, n: usize,
            ) -> S {
                unsafe { __f3::get_float64::<$model>(c, vr, nvr, v, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat64(
                c: I, vr: *const Vr, nvr: usize, v: *const f64, n: usize,
            ) -> S {
                unsafe { __f3::set_float64::<$model>(c, vr, nvr, v, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt32(
                c: I, vr: *const Vr, nvr: usize, v: *mut i32, n: usize,
            ) -> S {
                unsafe { __f3::get_int32::<$model>(c, vr, nvr, v, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt32(
                c: I, vr: *const Vr, nvr: usize, v: *const i32, n: usize,
            ) -> S {
                unsafe { __f3::set_int32::<$model>(c, vr, nvr, v, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBoolean(
                c: I, vr: *const Vr, nvr: usize, v: *mut bool, n: usize,
            ) -> S {
                unsafe { __f3::get_boolean::<$model>(c, vr, nvr, v, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBoolean(
                c: I, vr: *const Vr, nvr: usize, v: *const bool, n: usize,
            ) -> S {
                unsafe { __f3::set_boolean::<$model>(c, vr, nvr, v, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetString(
                c: I, vr: *const Vr, nvr: usize, v: *mut __s::fmi3String, n: usize,
            ) -> S {
                unsafe { __f3::get_string::<$model>(c, vr, nvr, v, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetString(
                c: I, vr: *const Vr, nvr: usize, v: *const __s::fmi3String, n: usize,
            ) -> S {
                unsafe { __f3::set_string::<$model>(c, vr, nvr, v, n) }
            }
            $crate::__fmi3_no_type!($model,
                fmi3GetFloat32 => "Float32"(*mut f32),
                fmi3SetFloat32 => "Float32"(*const f32),
                fmi3GetInt8 => "Int8"(*mut i8),
                fmi3SetInt8 => "Int8"(*const i8),
                fmi3GetUInt8 => "UInt8"(*mut u8),
                fmi3SetUInt8 => "UInt8"(*const u8),
                fmi3GetInt16 => "Int16"(*mut i16),
                fmi3SetInt16 => "Int16"(*const i16),
                fmi3GetUInt16 => "UInt16"(*mut u16),
                fmi3SetUInt16 => "UInt16"(*const u16),
                fmi3GetUInt32 => "UInt32"(*mut u32),
                fmi3SetUInt32 => "UInt32"(*const u32),
                fmi3GetInt64 => "Int64"(*mut i64),
                fmi3SetInt64 => "Int64"(*const i64),
                fmi3GetUInt64 => "UInt64"(*mut u64),
                fmi3SetUInt64 => "UInt64"(*const u64)
            );
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBinary(
                c: I, vr: *const Vr, nvr: usize, _sizes: *mut usize,
                _v: *mut __s::fmi3Binary, _n: usize,
            ) -> S {
                unsafe { __f3::no_such_type::<$model>(c, "fmi3GetBinary", "Binary", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBinary(
                c: I, vr: *const Vr, nvr: usize, _sizes: *const usize,
                _v: *const __s::fmi3Binary, _n: usize,
            ) -> S {
                unsafe { __f3::no_such_type::<$model>(c, "fmi3SetBinary", "Binary", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetClock(
                c: I, vr: *const Vr, nvr: usize, _v: *mut __s::fmi3Clock,
            ) -> S {
                unsafe { __f3::no_such_type::<$model>(c, "fmi3GetClock", "Clock", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetClock(
                c: I, vr: *const Vr, nvr: usize, _v: *const __s::fmi3Clock,
            ) -> S {
                unsafe { __f3::no_such_type::<$model>(c, "fmi3SetClock", "Clock", vr, nvr) }
            }

            // ---- dependencies ----
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
                c: I, _vr: Vr, _n: *mut usize,
            ) -> S {
                unsafe {
                    __f3::not_provided::<$model>(
                        c,
                        "fmi3GetNumberOfVariableDependencies",
                        "not provided (providesPerElementDependencies=\"false\"; the \
                         dependencies are in modelDescription.xml)",
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetVariableDependencies(
                c: I, _dependent: Vr, _ei: *mut usize, _independents: *mut Vr,
                _eii: *mut usize, _kinds: *mut __s::fmi3DependencyKind, _n: usize,
            ) -> S {
                unsafe {
                    __f3::not_provided::<$model>(
                        c,
                        "fmi3GetVariableDependencies",
                        "not provided (providesPerElementDependencies=\"false\"; the \
                         dependencies are in modelDescription.xml)",
                    )
                }
            }

            // ---- FMU state ----
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFMUState(c: I, s: *mut __s::fmi3FMUState) -> S {
                unsafe { __f2::get_fmu_state::<$model>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFMUState(c: I, s: __s::fmi3FMUState) -> S {
                unsafe { __f2::set_fmu_state::<$model>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeFMUState(c: I, s: *mut __s::fmi3FMUState) -> S {
                unsafe { __f2::free_fmu_state::<$model>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
                c: I, s: __s::fmi3FMUState, size: *mut usize,
            ) -> S {
                unsafe { __f2::serialized_fmu_state_size::<$model>(c, s, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializeFMUState(
                c: I, s: __s::fmi3FMUState, buf: *mut __s::fmi3Byte, size: usize,
            ) -> S {
                unsafe { __f3::serialize_fmu_state::<$model>(c, s, buf, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(
                c: I, buf: *const __s::fmi3Byte, size: usize, s: *mut __s::fmi3FMUState,
            ) -> S {
                unsafe { __f3::deserialize_fmu_state::<$model>(c, buf, size, s) }
            }

            // ---- derivatives ----
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
                c: I, u: *const Vr, nu: usize, k: *const Vr, nk: usize,
                seed: *const f64, ns: usize, sens: *mut f64, nsens: usize,
            ) -> S {
                unsafe {
                    __f3::get_directional_derivative::<$model>(c, u, nu, k, nk, seed, ns, sens, nsens)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetAdjointDerivative(
                c: I, _u: *const Vr, _nu: usize, _k: *const Vr, _nk: usize,
                _seed: *const f64, _ns: usize, _sens: *mut f64, _nsens: usize,
            ) -> S {
                unsafe {
                    __f3::not_provided::<$model>(
                        c,
                        "fmi3GetAdjointDerivative",
                        "not provided (providesAdjointDerivatives=\"false\")",
                    )
                }
            }

            // ---- configuration mode, clocks (none) ----
            $crate::__fmi3_not_provided!($model,
                fmi3EnterConfigurationMode => "this FMU has no structural parameters",
                fmi3ExitConfigurationMode => "this FMU has no structural parameters",
                fmi3EvaluateDiscreteStates => "not provided (providesEvaluateDiscreteStates=\"false\")",
                fmi3EnterStepMode => "not provided: hasEventMode=\"false\" (Step Mode follows fmi3ExitInitializationMode)"
            );
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalDecimal(
                c: I, _vr: *const Vr, _n: usize, _i: *mut f64,
                _q: *mut __s::fmi3IntervalQualifier,
            ) -> S {
                unsafe { __f3::not_provided::<$model>(c, "fmi3GetIntervalDecimal", "this FMU has no clocks") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalFraction(
                c: I, _vr: *const Vr, _n: usize, _cn: *mut u64, _r: *mut u64,
                _q: *mut __s::fmi3IntervalQualifier,
            ) -> S {
                unsafe { __f3::not_provided::<$model>(c, "fmi3GetIntervalFraction", "this FMU has no clocks") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftDecimal(
                c: I, _vr: *const Vr, _n: usize, _s: *mut f64,
            ) -> S {
                unsafe { __f3::not_provided::<$model>(c, "fmi3GetShiftDecimal", "this FMU has no clocks") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftFraction(
                c: I, _vr: *const Vr, _n: usize, _cn: *mut u64, _r: *mut u64,
            ) -> S {
                unsafe { __f3::not_provided::<$model>(c, "fmi3GetShiftFraction", "this FMU has no clocks") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalDecimal(
                c: I, _vr: *const Vr, _n: usize, _i: *const f64,
            ) -> S {
                unsafe { __f3::not_provided::<$model>(c, "fmi3SetIntervalDecimal", "this FMU has no clocks") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalFraction(
                c: I, _vr: *const Vr, _n: usize, _cn: *const u64, _r: *const u64,
            ) -> S {
                unsafe { __f3::not_provided::<$model>(c, "fmi3SetIntervalFraction", "this FMU has no clocks") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftDecimal(
                c: I, _vr: *const Vr, _n: usize, _s: *const f64,
            ) -> S {
                unsafe { __f3::not_provided::<$model>(c, "fmi3SetShiftDecimal", "this FMU has no clocks") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftFraction(
                c: I, _vr: *const Vr, _n: usize, _cn: *const u64, _r: *const u64,
            ) -> S {
                unsafe { __f3::not_provided::<$model>(c, "fmi3SetShiftFraction", "this FMU has no clocks") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ActivateModelPartition(c: I, _clock: Vr, _t: f64) -> S {
                unsafe {
                    __f3::not_provided::<$model>(c, "fmi3ActivateModelPartition", "Scheduled Execution is not supported")
                }
            }

            // ---- Model Exchange ----
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
                c: I,
                a: *mut bool, b: *mut bool, n: *mut bool, v: *mut bool, td: *mut bool, t: *mut f64,
            ) -> S {
                unsafe { __f3::update_discrete_states::<$model>(c, a, b, n, v, td, t) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(c: I) -> S {
                unsafe { __f2::enter_continuous_time_mode::<$model>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
                c: I, no_set: bool, em: *mut bool, ts: *mut bool,
            ) -> S {
                unsafe { __f3::completed_integrator_step::<$model>(c, no_set, em, ts) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetTime(c: I, t: f64) -> S {
                unsafe { __f2::set_time::<$model>(c, t) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetContinuousStates(c: I, x: *const f64, n: usize) -> S {
                unsafe { __f2::set_continuous_states::<$model>(c, x, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(c: I, x: *mut f64, n: usize) -> S {
                unsafe { __f2::get_derivatives::<$model>(c, x, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetEventIndicators(c: I, x: *mut f64, n: usize) -> S {
                unsafe { __f2::get_event_indicators::<$model>(c, x, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStates(c: I, x: *mut f64, n: usize) -> S {
                unsafe { __f2::get_continuous_states::<$model>(c, x, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(c: I, x: *mut f64, n: usize) -> S {
                unsafe { __f2::get_nominals_of_continuous_states::<$model>(c, x, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(c: I, n: *mut usize) -> S {
                unsafe { __f3::get_number_of_event_indicators::<$model>(c, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(c: I, n: *mut usize) -> S {
                unsafe { __f3::get_number_of_continuous_states::<$model>(c, n) }
            }

            // ---- Co-Simulation ----
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetOutputDerivatives(
                c: I, vr: *const Vr, nvr: usize, orders: *const i32, v: *mut f64, n: usize,
            ) -> S {
                unsafe { __f3::get_output_derivatives::<$model>(c, vr, nvr, orders, v, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DoStep(
                c: I, t: f64, h: f64, no_set: bool,
                ev: *mut bool, ts: *mut bool, er: *mut bool, lst: *mut f64,
            ) -> S {
                unsafe { __f3::do_step::<$model>(c, t, h, no_set, ev, ts, er, lst) }
            }

            // Compile-time signature check against the header-generated function types.
            const _: () = {
                let _: __s::fmi3GetVersionTYPE = Some(fmi3GetVersion);
                let _: __s::fmi3SetDebugLoggingTYPE = Some(fmi3SetDebugLogging);
                let _: __s::fmi3InstantiateModelExchangeTYPE = Some(fmi3InstantiateModelExchange);
                let _: __s::fmi3InstantiateCoSimulationTYPE = Some(fmi3InstantiateCoSimulation);
                let _: __s::fmi3InstantiateScheduledExecutionTYPE =
                    Some(fmi3InstantiateScheduledExecution);
                let _: __s::fmi3FreeInstanceTYPE = Some(fmi3FreeInstance);
                let _: __s::fmi3EnterInitializationModeTYPE = Some(fmi3EnterInitializationMode);
                let _: __s::fmi3ExitInitializationModeTYPE = Some(fmi3ExitInitializationMode);
                let _: __s::fmi3EnterEventModeTYPE = Some(fmi3EnterEventMode);
                let _: __s::fmi3TerminateTYPE = Some(fmi3Terminate);
                let _: __s::fmi3ResetTYPE = Some(fmi3Reset);
                let _: __s::fmi3GetFloat32TYPE = Some(fmi3GetFloat32);
                let _: __s::fmi3GetFloat64TYPE = Some(fmi3GetFloat64);
                let _: __s::fmi3GetInt8TYPE = Some(fmi3GetInt8);
                let _: __s::fmi3GetUInt8TYPE = Some(fmi3GetUInt8);
                let _: __s::fmi3GetInt16TYPE = Some(fmi3GetInt16);
                let _: __s::fmi3GetUInt16TYPE = Some(fmi3GetUInt16);
                let _: __s::fmi3GetInt32TYPE = Some(fmi3GetInt32);
                let _: __s::fmi3GetUInt32TYPE = Some(fmi3GetUInt32);
                let _: __s::fmi3GetInt64TYPE = Some(fmi3GetInt64);
                let _: __s::fmi3GetUInt64TYPE = Some(fmi3GetUInt64);
                let _: __s::fmi3GetBooleanTYPE = Some(fmi3GetBoolean);
                let _: __s::fmi3GetStringTYPE = Some(fmi3GetString);
                let _: __s::fmi3GetBinaryTYPE = Some(fmi3GetBinary);
                let _: __s::fmi3GetClockTYPE = Some(fmi3GetClock);
                let _: __s::fmi3SetFloat32TYPE = Some(fmi3SetFloat32);
                let _: __s::fmi3SetFloat64TYPE = Some(fmi3SetFloat64);
                let _: __s::fmi3SetInt8TYPE = Some(fmi3SetInt8);
                let _: __s::fmi3SetUInt8TYPE = Some(fmi3SetUInt8);
                let _: __s::fmi3SetInt16TYPE = Some(fmi3SetInt16);
                let _: __s::fmi3SetUInt16TYPE = Some(fmi3SetUInt16);
                let _: __s::fmi3SetInt32TYPE = Some(fmi3SetInt32);
                let _: __s::fmi3SetUInt32TYPE = Some(fmi3SetUInt32);
                let _: __s::fmi3SetInt64TYPE = Some(fmi3SetInt64);
                let _: __s::fmi3SetUInt64TYPE = Some(fmi3SetUInt64);
                let _: __s::fmi3SetBooleanTYPE = Some(fmi3SetBoolean);
                let _: __s::fmi3SetStringTYPE = Some(fmi3SetString);
                let _: __s::fmi3SetBinaryTYPE = Some(fmi3SetBinary);
                let _: __s::fmi3SetClockTYPE = Some(fmi3SetClock);
                let _: __s::fmi3GetNumberOfVariableDependenciesTYPE =
                    Some(fmi3GetNumberOfVariableDependencies);
                let _: __s::fmi3GetVariableDependenciesTYPE = Some(fmi3GetVariableDependencies);
                let _: __s::fmi3GetFMUStateTYPE = Some(fmi3GetFMUState);
                let _: __s::fmi3SetFMUStateTYPE = Some(fmi3SetFMUState);
                let _: __s::fmi3FreeFMUStateTYPE = Some(fmi3FreeFMUState);
                let _: __s::fmi3SerializedFMUStateSizeTYPE = Some(fmi3SerializedFMUStateSize);
                let _: __s::fmi3SerializeFMUStateTYPE = Some(fmi3SerializeFMUState);
                let _: __s::fmi3DeserializeFMUStateTYPE = Some(fmi3DeserializeFMUState);
                let _: __s::fmi3GetDirectionalDerivativeTYPE = Some(fmi3GetDirectionalDerivative);
                let _: __s::fmi3GetAdjointDerivativeTYPE = Some(fmi3GetAdjointDerivative);
                let _: __s::fmi3EnterConfigurationModeTYPE = Some(fmi3EnterConfigurationMode);
                let _: __s::fmi3ExitConfigurationModeTYPE = Some(fmi3ExitConfigurationMode);
                let _: __s::fmi3GetIntervalDecimalTYPE = Some(fmi3GetIntervalDecimal);
                let _: __s::fmi3GetIntervalFractionTYPE = Some(fmi3GetIntervalFraction);
                let _: __s::fmi3GetShiftDecimalTYPE = Some(fmi3GetShiftDecimal);
                let _: __s::fmi3GetShiftFractionTYPE = Some(fmi3GetShiftFraction);
                let _: __s::fmi3SetIntervalDecimalTYPE = Some(fmi3SetIntervalDecimal);
                let _: __s::fmi3SetIntervalFractionTYPE = Some(fmi3SetIntervalFraction);
                let _: __s::fmi3SetShiftDecimalTYPE = Some(fmi3SetShiftDecimal);
                let _: __s::fmi3SetShiftFractionTYPE = Some(fmi3SetShiftFraction);
                let _: __s::fmi3EvaluateDiscreteStatesTYPE = Some(fmi3EvaluateDiscreteStates);
                let _: __s::fmi3UpdateDiscreteStatesTYPE = Some(fmi3UpdateDiscreteStates);
                let _: __s::fmi3EnterContinuousTimeModeTYPE = Some(fmi3EnterContinuousTimeMode);
                let _: __s::fmi3CompletedIntegratorStepTYPE = Some(fmi3CompletedIntegratorStep);
                let _: __s::fmi3SetTimeTYPE = Some(fmi3SetTime);
                let _: __s::fmi3SetContinuousStatesTYPE = Some(fmi3SetContinuousStates);
                let _: __s::fmi3GetContinuousStateDerivativesTYPE =
                    Some(fmi3GetContinuousStateDerivatives);
                let _: __s::fmi3GetEventIndicatorsTYPE = Some(fmi3GetEventIndicators);
                let _: __s::fmi3GetContinuousStatesTYPE = Some(fmi3GetContinuousStates);
                let _: __s::fmi3GetNominalsOfContinuousStatesTYPE =
                    Some(fmi3GetNominalsOfContinuousStates);
                let _: __s::fmi3GetNumberOfEventIndicatorsTYPE = Some(fmi3GetNumberOfEventIndicators);
                let _: __s::fmi3GetNumberOfContinuousStatesTYPE =
                    Some(fmi3GetNumberOfContinuousStates);
                let _: __s::fmi3EnterStepModeTYPE = Some(fmi3EnterStepMode);
                let _: __s::fmi3GetOutputDerivativesTYPE = Some(fmi3GetOutputDerivatives);
                let _: __s::fmi3DoStepTYPE = Some(fmi3DoStep);
                let _: __s::fmi3ActivateModelPartitionTYPE = Some(fmi3ActivateModelPartition);
            };
        };
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_no_type {
    ($model:ty, $($name:ident => $ty:literal($vt:ty)),* $(,)?) => {$(
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: $crate::ffi3::sys::fmi3Instance,
            vr: *const $crate::ffi3::sys::fmi3ValueReference,
            nvr: usize,
            _values: $vt,
            _n: usize,
        ) -> $crate::ffi3::sys::fmi3Status {
            unsafe { $crate::ffi3::no_such_type::<$model>(c, stringify!($name), $ty, vr, nvr) }
        }
    )*};
}

#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_not_provided {
    ($model:ty, $($name:ident => $why:literal),* $(,)?) => {$(
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: $crate::ffi3::sys::fmi3Instance,
        ) -> $crate::ffi3::sys::fmi3Status {
            unsafe { $crate::ffi3::not_provided::<$model>(c, stringify!($name), $why) }
        }
    )*};
}
