//! The safe trait a model implements, and the plain data types it exchanges with the layer.

use std::fmt;
use std::path::PathBuf;

use ves_modeldescription::table::VarSpec;

use crate::logger::Logger;

/// Which FMI interface an instance was created for (`fmi2Type`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FmuKind {
    ModelExchange,
    CoSimulation,
}

impl FmuKind {
    pub fn name(self) -> &'static str {
        match self {
            FmuKind::ModelExchange => "ModelExchange",
            FmuKind::CoSimulation => "CoSimulation",
        }
    }
}

/// Which interfaces the model supports; `fmi2Instantiate` rejects the others.
/// Must agree with the `<ModelExchange>` / `<CoSimulation>` elements of modelDescription.xml.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Capabilities {
    pub model_exchange: bool,
    pub co_simulation: bool,
}

impl Capabilities {
    pub fn supports(self, kind: FmuKind) -> bool {
        match kind {
            FmuKind::ModelExchange => self.model_exchange,
            FmuKind::CoSimulation => self.co_simulation,
        }
    }
}

/// Everything `fmi2Instantiate` learnt, handed to [`FmuModel::instantiate`] (and again to
/// [`FmuModel::reset`]).
#[derive(Clone)]
pub struct InstantiateContext {
    /// `instanceName` argument.
    pub instance_name: String,
    pub kind: FmuKind,
    /// `fmuResourceLocation` decoded to a local directory (see [`crate::uri::resource_dir_from_uri`]).
    /// `None` if the importer passed NULL or a URI that is not a local file URI (then
    /// `resource_location` holds the raw string and a warning was logged).
    pub resource_dir: Option<PathBuf>,
    /// The raw `fmuResourceLocation` string, if not NULL.
    pub resource_location: Option<String>,
    /// `visible` argument.
    pub visible: bool,
    /// Logging handle of this instance (cheap to clone; keep one in the model to log from any method).
    pub logger: Logger,
}

impl fmt::Debug for InstantiateContext {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("InstantiateContext")
            .field("instance_name", &self.instance_name)
            .field("kind", &self.kind)
            .field("resource_dir", &self.resource_dir)
            .field("resource_location", &self.resource_location)
            .field("visible", &self.visible)
            .finish_non_exhaustive()
    }
}

/// How bad a [`ModelError`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Severity {
    /// `fmi2Error`: this instance is unusable until `fmi2Reset` or `fmi2SetFMUstate`.
    Error,
    /// `fmi2Fatal`: the instance must be freed.
    Fatal,
}

/// An error returned by a model method. The layer logs `message` (category `logStatusError` /
/// `logStatusFatal`, always, whatever the debug-logging settings) and returns `fmi2Error` /
/// `fmi2Fatal`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelError {
    pub severity: Severity,
    pub message: String,
}

impl ModelError {
    pub fn error(message: impl Into<String>) -> Self {
        Self {
            severity: Severity::Error,
            message: message.into(),
        }
    }
    pub fn fatal(message: impl Into<String>) -> Self {
        Self {
            severity: Severity::Fatal,
            message: message.into(),
        }
    }
    /// The error for a function the model does not implement.
    pub fn unsupported(what: &str) -> Self {
        Self::error(format!("{what} is not supported by this model"))
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for ModelError {}

impl From<String> for ModelError {
    fn from(s: String) -> Self {
        Self::error(s)
    }
}

impl From<&str> for ModelError {
    fn from(s: &str) -> Self {
        Self::error(s)
    }
}

/// Outcome of a co-simulation step ([`FmuModel::do_step`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepResult {
    /// The step reached `t + h`.
    Ok,
    /// The step could not be completed; the model state is at `last_successful_time`
    /// (`t <= last_successful_time <= t + h`). `fmi2DoStep` returns `fmi2Discard`.
    Discard { last_successful_time: f64 },
    /// The step reached `t + h` and the model asks to end the simulation: `fmi2DoStep` returns
    /// `fmi2Discard` and `fmi2GetBooleanStatus(fmi2Terminated)` answers true.
    Terminated,
}

/// Result of [`FmuModel::event_update`] (`fmi2EventInfo` without the C ints).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EventInfo {
    pub new_discrete_states_needed: bool,
    pub terminate_simulation: bool,
    pub nominals_of_continuous_states_changed: bool,
    pub values_of_continuous_states_changed: bool,
    pub next_event_time: Option<f64>,
}

/// Result of [`FmuModel::completed_integrator_step`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StepEvent {
    pub enter_event_mode: bool,
    pub terminate_simulation: bool,
}

/// A model exported through FMI 2.0.
///
/// The layer ([`crate::ffi`], via [`crate::export_fmi2!`]) does everything generic before a method is
/// called: the state machine, pointer and array-length checks, value-reference lookup and type
/// check against [`FmuModel::variables`], "may this variable be set now" (causality/variability/
/// initial), NaN/inf and min/max rejection of Real inputs, GUID and interface checks, stop-time
/// enforcement, panic catching and logging. So a model method only sees value references that
/// exist in its table with the right base type, and finite values.
///
/// Methods with default bodies are the ones a model may not need: ME-only methods default to
/// "no states, no event indicators", CS `do_step` and directional derivatives default to an
/// "unsupported" error.
pub trait FmuModel: Sized + Send + 'static {
    /// Snapshot of the whole model state, for `fmi2GetFMUstate` / `fmi2SetFMUstate`.
    type State: Clone + Send + 'static;

    /// The interfaces this model implements.
    const CAPABILITIES: Capabilities;

    /// The one variable table (build it once, e.g. in a `OnceLock`).
    fn variables() -> &'static [VarSpec];

    /// The GUID written into modelDescription.xml; `fmi2Instantiate` refuses any other.
    /// Derive it from the table (e.g. [`crate::guid::guid_from_table`] cached in a `OnceLock`).
    fn guid() -> &'static str;

    /// Create the model with every variable at its start value.
    fn instantiate(ctx: &InstantiateContext) -> Result<Self, ModelError>;

    /// Back to start values (`fmi2Reset`). Default: instantiate again.
    fn reset(&mut self, ctx: &InstantiateContext) -> Result<(), ModelError> {
        *self = Self::instantiate(ctx)?;
        Ok(())
    }

    /// `fmi2SetupExperiment`. The layer remembers `start`/`stop` itself (CS time, stop-time check).
    fn setup_experiment(
        &mut self,
        _tolerance: Option<f64>,
        _start: f64,
        _stop: Option<f64>,
    ) -> Result<(), ModelError> {
        Ok(())
    }
    fn enter_initialization(&mut self) -> Result<(), ModelError> {
        Ok(())
    }
    fn exit_initialization(&mut self) -> Result<(), ModelError> {
        Ok(())
    }
    fn terminate(&mut self) -> Result<(), ModelError> {
        Ok(())
    }

    fn get_real(&mut self, vr: u32) -> Result<f64, ModelError>;
    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), ModelError>;
    fn get_integer(&mut self, vr: u32) -> Result<i32, ModelError> {
        Err(ModelError::error(format!("no Integer variable {vr}")))
    }
    fn set_integer(&mut self, vr: u32, _value: i32) -> Result<(), ModelError> {
        Err(ModelError::error(format!("no Integer variable {vr}")))
    }
    fn get_boolean(&mut self, vr: u32) -> Result<bool, ModelError> {
        Err(ModelError::error(format!("no Boolean variable {vr}")))
    }
    fn set_boolean(&mut self, vr: u32, _value: bool) -> Result<(), ModelError> {
        Err(ModelError::error(format!("no Boolean variable {vr}")))
    }
    /// Strings must not contain NUL bytes (the layer reports an error if one does).
    fn get_string(&mut self, vr: u32) -> Result<String, ModelError> {
        Err(ModelError::error(format!("no String variable {vr}")))
    }
    fn set_string(&mut self, vr: u32, _value: &str) -> Result<(), ModelError> {
        Err(ModelError::error(format!("no String variable {vr}")))
    }

    // ---- Co-simulation ----

    /// Advance from `t` to `t + h` (`h > 0`; the layer checks `t` against the FMU time and `t + h`
    /// against the stop time).
    fn do_step(&mut self, _t: f64, _h: f64) -> Result<StepResult, ModelError> {
        Err(ModelError::unsupported("fmi2DoStep"))
    }
    /// `fmi2SetRealInputDerivatives` (capability `canInterpolateInputs`).
    fn set_real_input_derivative(
        &mut self,
        _vr: u32,
        _order: i32,
        _value: f64,
    ) -> Result<(), ModelError> {
        Err(ModelError::unsupported("fmi2SetRealInputDerivatives"))
    }
    /// `fmi2GetRealOutputDerivatives` (capability `maxOutputDerivativeOrder`).
    fn get_real_output_derivative(&mut self, _vr: u32, _order: i32) -> Result<f64, ModelError> {
        Err(ModelError::unsupported("fmi2GetRealOutputDerivatives"))
    }

    // ---- Model exchange ----

    /// Number of continuous states; default: the number of `derivative_of` rows in the table.
    fn n_states(&self) -> usize {
        Self::variables()
            .iter()
            .filter(|v| {
                matches!(
                    v.ty,
                    ves_modeldescription::table::VarType::Real {
                        derivative_of: Some(_),
                        ..
                    }
                )
            })
            .count()
    }
    /// Number of event indicators (`numberOfEventIndicators`).
    fn n_event_indicators(&self) -> usize {
        0
    }
    fn set_time(&mut self, _t: f64) {}
    /// `x.len() == n_states()` (checked by the layer).
    fn get_states(&mut self, _x: &mut [f64]) {}
    fn set_states(&mut self, _x: &[f64]) -> Result<(), ModelError> {
        Ok(())
    }
    fn derivatives(&mut self, _dx: &mut [f64]) -> Result<(), ModelError> {
        Ok(())
    }
    /// Default: all nominals 1.
    fn nominals(&self, x: &mut [f64]) {
        x.fill(1.0);
    }
    fn event_indicators(&mut self, _z: &mut [f64]) -> Result<(), ModelError> {
        Ok(())
    }
    fn enter_event_mode(&mut self) -> Result<(), ModelError> {
        Ok(())
    }
    /// One `fmi2NewDiscreteStates` iteration.
    fn event_update(&mut self) -> Result<EventInfo, ModelError> {
        Ok(EventInfo::default())
    }
    fn enter_continuous_time_mode(&mut self) -> Result<(), ModelError> {
        Ok(())
    }
    fn completed_integrator_step(&mut self) -> Result<StepEvent, ModelError> {
        Ok(StepEvent::default())
    }

    // ---- FMU state ----

    fn get_state(&self) -> Self::State;
    fn set_state(&mut self, state: &Self::State) -> Result<(), ModelError>;
    /// Bytes for `fmi2SerializeFMUstate`; use [`crate::state::encode`] for a versioned header.
    /// The default, for FMUs declaring `canSerializeFMUstate = false`, writes no model bytes.
    fn serialize_state(_state: &Self::State) -> Vec<u8> {
        Vec::new()
    }
    /// Inverse of [`FmuModel::serialize_state`]; reject foreign or old formats with a clear error
    /// ([`crate::state::decode`] does the header part). The default refuses: the FMU does not
    /// serialize its state.
    fn deserialize_state(_bytes: &[u8]) -> Result<Self::State, ModelError> {
        Err(ModelError::error(
            "this FMU does not serialize FMU states (canSerializeFMUstate = false); use \
             fmi2GetFMUstate/fmi2SetFMUstate",
        ))
    }

    /// `fmi2GetDirectionalDerivative`: `dv_unknown[i] = sum_j d unknown_i / d known_j * dv_known[j]`.
    /// All references are Real value references present in the table (checked by the layer).
    fn directional_derivative(
        &mut self,
        _unknowns: &[u32],
        _knowns: &[u32],
        _dv_known: &[f64],
        _dv_unknown: &mut [f64],
    ) -> Result<(), ModelError> {
        Err(ModelError::unsupported("fmi2GetDirectionalDerivative"))
    }
}
