//! The safe, generic FMI 2.0 instance: state machine, argument and variable checks, CS time
//! keeping, FMU-state snapshots. [`crate::ffi`] only converts C pointers to slices and calls into
//! this module through [`Instance::call`].

use std::collections::HashSet;
use std::ffi::CString;

use ves_modeldescription::table::{BaseType, Causality, Initial, VarSpec, VarType, Variability};

use crate::logger::{Category, Logger, Status};
use crate::model::{
    EventInfo, FmuKind, FmuModel, InstantiateContext, ModelError, Severity, StepEvent, StepResult,
};
use crate::state::{ByteReader, ByteWriter};
use crate::table::{InterfaceCaps, Table};
use crate::uri::resource_dir_from_uri;

/// FMI 2.0 instance states (Reference-FMUs naming).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Mode {
    Instantiated = 0,
    InitializationMode = 1,
    EventMode = 2,
    ContinuousTimeMode = 3,
    StepComplete = 4,
    StepInProgress = 5,
    StepFailed = 6,
    StepCanceled = 7,
    Terminated = 8,
    Error = 9,
    Fatal = 10,
}

impl Mode {
    /// Every state.
    pub const ALL: [Mode; 11] = [
        Mode::Instantiated,
        Mode::InitializationMode,
        Mode::EventMode,
        Mode::ContinuousTimeMode,
        Mode::StepComplete,
        Mode::StepInProgress,
        Mode::StepFailed,
        Mode::StepCanceled,
        Mode::Terminated,
        Mode::Error,
        Mode::Fatal,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Mode::Instantiated => "Instantiated",
            Mode::InitializationMode => "InitializationMode",
            Mode::EventMode => "EventMode",
            Mode::ContinuousTimeMode => "ContinuousTimeMode",
            Mode::StepComplete => "StepComplete",
            Mode::StepInProgress => "StepInProgress",
            Mode::StepFailed => "StepFailed",
            Mode::StepCanceled => "StepCanceled",
            Mode::Terminated => "Terminated",
            Mode::Error => "Error",
            Mode::Fatal => "Fatal",
        }
    }

    const fn bit(self) -> u16 {
        1 << (self as u16)
    }

    fn from_u8(b: u8) -> Option<Mode> {
        Mode::ALL.into_iter().find(|m| *m as u8 == b)
    }
}

const I: u16 = Mode::Instantiated.bit();
const IM: u16 = Mode::InitializationMode.bit();
const EM: u16 = Mode::EventMode.bit();
const CT: u16 = Mode::ContinuousTimeMode.bit();
const SC: u16 = Mode::StepComplete.bit();
const SIP: u16 = Mode::StepInProgress.bit();
const SF: u16 = Mode::StepFailed.bit();
const SCA: u16 = Mode::StepCanceled.bit();
const T: u16 = Mode::Terminated.bit();
const E: u16 = Mode::Error.bit();

const MASK_FREE: u16 = I | IM | EM | CT | SC | SF | SCA | T | E;
const MASK_GET: u16 = IM | EM | CT | SC | SF | SCA | T | E;
const MASK_STATUS: u16 = SC | SIP | SF | T;

/// Every fmi2 function that takes an instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Func {
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominalsOfContinuousStates,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
    /// FMI 3.0 only.
    GetNumberOfContinuousStates,
    /// FMI 3.0 only.
    GetNumberOfEventIndicators,
}

impl Func {
    pub fn name(self) -> &'static str {
        use Func::*;
        match self {
            SetDebugLogging => "fmi2SetDebugLogging",
            SetupExperiment => "fmi2SetupExperiment",
            EnterInitializationMode => "fmi2EnterInitializationMode",
            ExitInitializationMode => "fmi2ExitInitializationMode",
            Terminate => "fmi2Terminate",
            Reset => "fmi2Reset",
            GetReal => "fmi2GetReal",
            GetInteger => "fmi2GetInteger",
            GetBoolean => "fmi2GetBoolean",
            GetString => "fmi2GetString",
            SetReal => "fmi2SetReal",
            SetInteger => "fmi2SetInteger",
            SetBoolean => "fmi2SetBoolean",
            SetString => "fmi2SetString",
            GetFMUstate => "fmi2GetFMUstate",
            SetFMUstate => "fmi2SetFMUstate",
            FreeFMUstate => "fmi2FreeFMUstate",
            SerializedFMUstateSize => "fmi2SerializedFMUstateSize",
            SerializeFMUstate => "fmi2SerializeFMUstate",
            DeSerializeFMUstate => "fmi2DeSerializeFMUstate",
            GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            EnterEventMode => "fmi2EnterEventMode",
            NewDiscreteStates => "fmi2NewDiscreteStates",
            EnterContinuousTimeMode => "fmi2EnterContinuousTimeMode",
            CompletedIntegratorStep => "fmi2CompletedIntegratorStep",
            SetTime => "fmi2SetTime",
            SetContinuousStates => "fmi2SetContinuousStates",
            GetDerivatives => "fmi2GetDerivatives",
            GetEventIndicators => "fmi2GetEventIndicators",
            GetContinuousStates => "fmi2GetContinuousStates",
            GetNominalsOfContinuousStates => "fmi2GetNominalsOfContinuousStates",
            SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            DoStep => "fmi2DoStep",
            CancelStep => "fmi2CancelStep",
            GetStatus => "fmi2GetStatus",
            GetRealStatus => "fmi2GetRealStatus",
            GetIntegerStatus => "fmi2GetIntegerStatus",
            GetBooleanStatus => "fmi2GetBooleanStatus",
            GetStringStatus => "fmi2GetStringStatus",
            GetNumberOfContinuousStates => "fmi3GetNumberOfContinuousStates",
            GetNumberOfEventIndicators => "fmi3GetNumberOfEventIndicators",
        }
    }

    /// States in which the function may be called (Reference-FMUs `fmi2Functions.c` masks).
    pub fn mask(self) -> u16 {
        use Func::*;
        match self {
            SetDebugLogging => I | IM | EM | CT | SC | SIP | SF | SCA | T | E,
            SetupExperiment | EnterInitializationMode => I,
            ExitInitializationMode => IM,
            Terminate => EM | CT | SC | SF,
            Reset => MASK_FREE,
            GetReal | GetInteger | GetBoolean | GetString => MASK_GET,
            SetReal => I | IM | EM | CT | SC,
            SetInteger | SetBoolean | SetString => I | IM | EM | SC,
            GetFMUstate
            | SetFMUstate
            | FreeFMUstate
            | SerializedFMUstateSize
            | SerializeFMUstate
            | DeSerializeFMUstate => MASK_FREE,
            GetDirectionalDerivative => MASK_GET,
            EnterEventMode => EM | CT,
            NewDiscreteStates | EnterContinuousTimeMode => EM,
            CompletedIntegratorStep | SetContinuousStates => CT,
            SetTime => EM | CT,
            GetEventIndicators | GetContinuousStates => IM | EM | CT | T | E,
            GetDerivatives => EM | CT | T | E,
            GetNominalsOfContinuousStates => I | EM | CT | T | E,
            SetRealInputDerivatives => I | IM | SC,
            GetRealOutputDerivatives => SC | SF | SCA | T | E,
            DoStep => SC,
            CancelStep => SIP,
            GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => {
                MASK_STATUS
            }
            GetNumberOfContinuousStates | GetNumberOfEventIndicators => I | IM | EM | CT | T | E,
        }
    }

    /// The interface the function belongs to (`None` = both).
    pub fn interface(self) -> Option<FmuKind> {
        use Func::*;
        match self {
            EnterEventMode
            | NewDiscreteStates
            | EnterContinuousTimeMode
            | CompletedIntegratorStep
            | SetTime
            | SetContinuousStates
            | GetDerivatives
            | GetEventIndicators
            | GetContinuousStates
            | GetNominalsOfContinuousStates
            | GetNumberOfContinuousStates
            | GetNumberOfEventIndicators => Some(FmuKind::ModelExchange),
            SetRealInputDerivatives
            | GetRealOutputDerivatives
            | DoStep
            | CancelStep
            | GetStatus
            | GetRealStatus
            | GetIntegerStatus
            | GetBooleanStatus
            | GetStringStatus => Some(FmuKind::CoSimulation),
            _ => None,
        }
    }

    pub fn allowed_in(self, mode: Mode) -> bool {
        self.mask() & mode.bit() != 0
    }
}

/// Which FMI C API an instance was created through (names in messages follow it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum FmiVersion {
    #[default]
    Fmi2,
    Fmi3,
}

impl Func {
    /// The C name of the function in the FMI 3.0 API (where one FMI 2.0 function maps onto
    /// it; `fmi2SetupExperiment` is part of `fmi3EnterInitializationMode`).
    pub fn name3(self) -> &'static str {
        use Func::*;
        match self {
            SetDebugLogging => "fmi3SetDebugLogging",
            SetupExperiment | EnterInitializationMode => "fmi3EnterInitializationMode",
            ExitInitializationMode => "fmi3ExitInitializationMode",
            Terminate => "fmi3Terminate",
            Reset => "fmi3Reset",
            GetReal => "fmi3GetFloat64",
            GetInteger => "fmi3GetInt32",
            GetBoolean => "fmi3GetBoolean",
            GetString => "fmi3GetString",
            SetReal => "fmi3SetFloat64",
            SetInteger => "fmi3SetInt32",
            SetBoolean => "fmi3SetBoolean",
            SetString => "fmi3SetString",
            GetFMUstate => "fmi3GetFMUState",
            SetFMUstate => "fmi3SetFMUState",
            FreeFMUstate => "fmi3FreeFMUState",
            SerializedFMUstateSize => "fmi3SerializedFMUStateSize",
            SerializeFMUstate => "fmi3SerializeFMUState",
            DeSerializeFMUstate => "fmi3DeserializeFMUState",
            GetDirectionalDerivative => "fmi3GetDirectionalDerivative",
            EnterEventMode => "fmi3EnterEventMode",
            NewDiscreteStates => "fmi3UpdateDiscreteStates",
            EnterContinuousTimeMode => "fmi3EnterContinuousTimeMode",
            CompletedIntegratorStep => "fmi3CompletedIntegratorStep",
            SetTime => "fmi3SetTime",
            SetContinuousStates => "fmi3SetContinuousStates",
            GetDerivatives => "fmi3GetContinuousStateDerivatives",
            GetEventIndicators => "fmi3GetEventIndicators",
            GetContinuousStates => "fmi3GetContinuousStates",
            GetNominalsOfContinuousStates => "fmi3GetNominalsOfContinuousStates",
            SetRealInputDerivatives => "fmi3SetRealInputDerivatives",
            GetRealOutputDerivatives => "fmi3GetOutputDerivatives",
            DoStep => "fmi3DoStep",
            CancelStep => "fmi3CancelStep",
            GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => {
                "fmi3DoStep"
            }
            GetNumberOfContinuousStates => "fmi3GetNumberOfContinuousStates",
            GetNumberOfEventIndicators => "fmi3GetNumberOfEventIndicators",
        }
    }

    /// The C name of the function in `version`'s API.
    pub fn name_in(self, version: FmiVersion) -> &'static str {
        match version {
            FmiVersion::Fmi2 => self.name(),
            FmiVersion::Fmi3 => self.name3(),
        }
    }
}

/// `fmi2StatusKind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StatusKind {
    DoStepStatus,
    PendingStatus,
    LastSuccessfulTime,
    Terminated,
}

impl StatusKind {
    pub fn from_raw(v: u32) -> Option<StatusKind> {
        Some(match v {
            0 => StatusKind::DoStepStatus,
            1 => StatusKind::PendingStatus,
            2 => StatusKind::LastSuccessfulTime,
            3 => StatusKind::Terminated,
            _ => return None,
        })
    }
}

/// The `initial` attribute in force: the explicit one, or the FMI 2.0 default for the
/// causality/variability combination.
pub fn effective_initial(v: &VarSpec) -> Option<Initial> {
    if v.initial.is_some() {
        return v.initial;
    }
    match (v.causality, v.variability) {
        (Causality::Parameter, _) => Some(Initial::Exact),
        (Causality::CalculatedParameter, _) => Some(Initial::Calculated),
        (Causality::Input, _) | (Causality::Independent, _) => None,
        (_, Variability::Constant) => Some(Initial::Exact),
        _ => Some(Initial::Calculated),
    }
}

fn variability_name(v: Variability) -> &'static str {
    match v {
        Variability::Constant => "constant",
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

/// May `v` be set in `mode`? (FMI 2.0 sections 3.2.3 / 4.2.4, "which variables can be set".)
pub fn settable(v: &VarSpec, mode: Mode) -> bool {
    if matches!(v.variability, Variability::Constant) || v.causality == Causality::Independent {
        return false;
    }
    let input = v.causality == Causality::Input;
    let init = effective_initial(v);
    match mode {
        Mode::Instantiated => input || matches!(init, Some(Initial::Exact | Initial::Approx)),
        Mode::InitializationMode => input || init == Some(Initial::Exact),
        Mode::EventMode | Mode::StepComplete => {
            input || (v.causality == Causality::Parameter && v.variability == Variability::Tunable)
        }
        Mode::ContinuousTimeMode => input && v.variability == Variability::Continuous,
        _ => false,
    }
}

/// A captured FMU state (`fmi2FMUstate` points to a `Box` of this).
pub struct Snapshot<M: FmuModel> {
    pub(crate) model: M::State,
    mode: Mode,
    kind: FmuKind,
    time: f64,
    last_successful_time: f64,
    terminated: bool,
    start_time: f64,
    stop_time: Option<f64>,
    tolerance: Option<f64>,
}

impl<M: FmuModel> Clone for Snapshot<M> {
    fn clone(&self) -> Self {
        Snapshot {
            model: self.model.clone(),
            ..*self
        }
    }
}

const SNAPSHOT_MAGIC: [u8; 4] = *b"VESF";
const SNAPSHOT_VERSION: u32 = 1;

fn kind_byte(k: FmuKind) -> u8 {
    match k {
        FmuKind::ModelExchange => 0,
        FmuKind::CoSimulation => 1,
    }
}

fn opt_f64(w: &mut ByteWriter, v: Option<f64>) {
    w.bool(v.is_some()).f64(v.unwrap_or(0.0));
}

fn read_opt_f64(r: &mut ByteReader<'_>) -> Result<Option<f64>, ModelError> {
    let some = r.bool()?;
    let v = r.f64()?;
    Ok(some.then_some(v))
}

type Outcome = Result<Status, ModelError>;

fn err<T>(msg: impl Into<String>) -> Result<T, ModelError> {
    Err(ModelError::error(msg))
}

fn time_eps(t: f64) -> f64 {
    1e-9 * t.abs().max(1.0)
}

/// One FMU instance: the model plus everything the layer tracks about it.
pub struct Instance<M: FmuModel> {
    ctx: InstantiateContext,
    model: M,
    mode: Mode,
    logger: Logger,
    table: &'static Table<M>,
    caps: InterfaceCaps,
    start_time: f64,
    stop_time: Option<f64>,
    tolerance: Option<f64>,
    time: f64,
    last_successful_time: f64,
    terminated: bool,
    /// Strings handed out by the last `fmi2GetString` (owned here, valid until the next one).
    pub(crate) strings: Vec<CString>,
    /// Addresses of the `Box<Snapshot<M>>` this instance handed out and has not freed yet.
    pub(crate) live_states: HashSet<usize>,
    /// The C API the instance was created through.
    version: FmiVersion,
}

impl<M: FmuModel> Instance<M> {
    /// `fmi2Instantiate` minus the C: checks GUID and interface, decodes the resource URI,
    /// instantiates the model. `None` (after logging why) on any failure.
    pub fn create(
        instance_name: &str,
        kind: FmuKind,
        guid: &str,
        resource_location: Option<&str>,
        visible: bool,
        logger: Logger,
    ) -> Option<Self> {
        if instance_name.is_empty() {
            logger.error("fmi2Instantiate: instanceName is empty");
            return None;
        }
        let resource_dir = match resource_location {
            None => None,
            Some(uri) => match resource_dir_from_uri(uri) {
                Ok(p) => Some(p),
                Err(e) => {
                    logger.warning(&format!(
                        "fmi2Instantiate: cannot use fmuResourceLocation: {e}"
                    ));
                    None
                }
            },
        };
        Self::create_in(
            FmiVersion::Fmi2,
            instance_name,
            kind,
            guid,
            resource_dir,
            resource_location,
            visible,
            logger,
        )
    }

    /// `fmi3InstantiateModelExchange` / `fmi3InstantiateCoSimulation` minus the C: as
    /// [`Self::create`], with FMI 3.0's `resourcePath` (a directory path, not a URI) and the
    /// `instantiationToken` (the table's GUID).
    pub fn create_fmi3(
        instance_name: &str,
        kind: FmuKind,
        token: &str,
        resource_path: Option<&str>,
        visible: bool,
        logger: Logger,
    ) -> Option<Self> {
        let dir = resource_path
            .filter(|p| !p.is_empty())
            .map(std::path::PathBuf::from);
        Self::create_in(
            FmiVersion::Fmi3,
            instance_name,
            kind,
            token,
            dir,
            resource_path,
            visible,
            logger,
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn create_in(
        version: FmiVersion,
        instance_name: &str,
        kind: FmuKind,
        guid: &str,
        resource_dir: Option<std::path::PathBuf>,
        resource_location: Option<&str>,
        visible: bool,
        logger: Logger,
    ) -> Option<Self> {
        let (func, token) = match (version, kind) {
            (FmiVersion::Fmi2, _) => ("fmi2Instantiate", "GUID"),
            (FmiVersion::Fmi3, FmuKind::ModelExchange) => {
                ("fmi3InstantiateModelExchange", "instantiationToken")
            }
            (FmiVersion::Fmi3, FmuKind::CoSimulation) => {
                ("fmi3InstantiateCoSimulation", "instantiationToken")
            }
        };
        if instance_name.is_empty() {
            logger.error(&format!("{func}: instanceName is empty"));
            return None;
        }
        let table = match M::table(resource_dir.as_deref()) {
            Ok(t) => t,
            Err(e) => {
                logger.error(&format!("{func}: {}", e.message));
                return None;
            }
        };
        if guid != table.guid() {
            logger.error(&format!(
                "{func}: {token} mismatch: importer passed \"{guid}\", this binary is \"{}\" \
                 (modelDescription.xml and binary from different builds, or resources missing?)",
                table.guid()
            ));
            return None;
        }
        let Some(caps) = table.capabilities().interface(kind) else {
            let what = match version {
                FmiVersion::Fmi2 => "fmuType ",
                FmiVersion::Fmi3 => "",
            };
            logger.error(&format!(
                "{func}: {what}{} is not supported by this FMU",
                kind.name()
            ));
            return None;
        };
        let ctx = InstantiateContext {
            instance_name: instance_name.to_owned(),
            kind,
            resource_dir,
            resource_location: resource_location.map(str::to_owned),
            visible,
            logger: logger.clone(),
        };
        let model = match M::instantiate(&ctx) {
            Ok(m) => m,
            Err(e) => {
                logger.error(&format!("{func}: {}", e.message));
                return None;
            }
        };
        logger.take_warned();
        Some(Instance {
            ctx,
            model,
            mode: Mode::Instantiated,
            logger,
            table,
            caps,
            start_time: 0.0,
            stop_time: None,
            tolerance: None,
            time: 0.0,
            last_successful_time: 0.0,
            terminated: false,
            strings: Vec::new(),
            live_states: HashSet::new(),
            version,
        })
    }

    pub fn mode(&self) -> Mode {
        self.mode
    }
    pub fn kind(&self) -> FmuKind {
        self.ctx.kind
    }
    pub fn logger(&self) -> &Logger {
        &self.logger
    }
    pub fn model(&self) -> &M {
        &self.model
    }
    pub fn table(&self) -> &'static Table<M> {
        self.table
    }
    /// The instance's time (CS: the last communication point; ME: the last `SetTime`).
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Whether the model asked to end the simulation.
    pub fn terminated(&self) -> bool {
        self.terminated
    }
    /// The end of the last successful (part of a) co-simulation step.
    pub fn last_successful_time(&self) -> f64 {
        self.last_successful_time
    }
    /// Number of ME event indicators of the model.
    pub fn n_event_indicators(&self) -> usize {
        self.model.n_event_indicators()
    }
    /// The C API the instance was created through.
    pub fn version(&self) -> FmiVersion {
        self.version
    }

    /// The capability flag a function needs, if it is false for this interface.
    fn missing_capability(&self, f: Func) -> Option<&'static str> {
        use Func::*;
        match f {
            GetFMUstate | SetFMUstate | FreeFMUstate if !self.caps.can_get_and_set_fmu_state => {
                Some("canGetAndSetFMUstate")
            }
            SerializedFMUstateSize | SerializeFMUstate | DeSerializeFMUstate
                if !self.caps.can_serialize_fmu_state =>
            {
                Some("canSerializeFMUstate")
            }
            GetDirectionalDerivative if !self.caps.provides_directional_derivative => {
                Some("providesDirectionalDerivative")
            }
            _ => None,
        }
    }

    /// Run `body` as FMI function `f`: state-machine check, error logging and the resulting
    /// state change (`fmi2Error` → Error, `fmi2Fatal` → Fatal), warning promotion.
    pub fn call(&mut self, f: Func, body: impl FnOnce(&mut Self) -> Outcome) -> Status {
        if let Some(k) = f.interface() {
            if k != self.ctx.kind {
                self.logger.error(&format!(
                    "{} is a {} function; this instance was instantiated as {}",
                    f.name_in(self.version),
                    k.name(),
                    self.ctx.kind.name()
                ));
                self.fail(Severity::Error);
                return Status::Error;
            }
        }
        if !f.allowed_in(self.mode) {
            self.logger.error(&format!(
                "illegal call sequence: {} in state {}",
                f.name_in(self.version),
                self.mode.name()
            ));
            self.fail(Severity::Error);
            return Status::Error;
        }
        if let Some(flag) = self.missing_capability(f) {
            self.logger.error(&format!(
                "{}: not supported: this FMU declares {flag}=\"false\" for {}",
                f.name_in(self.version),
                self.ctx.kind.name()
            ));
            self.fail(Severity::Error);
            return Status::Error;
        }
        self.logger.take_warned();
        let before = self.mode;
        let result = body(self);
        let warned = self.logger.take_warned();
        let status = match result {
            Ok(Status::Ok) if warned => Status::Warning,
            Ok(s) => s,
            Err(e) => {
                let sev = e.severity;
                let msg = format!("{}: {}", f.name_in(self.version), e.message);
                match sev {
                    Severity::Discard => self.logger.refused(&msg),
                    Severity::Error => self.logger.error(&msg),
                    Severity::Fatal => self.logger.fatal(&msg),
                }
                self.fail(sev);
                match sev {
                    Severity::Discard => Status::Discard,
                    Severity::Error => Status::Error,
                    Severity::Fatal => Status::Fatal,
                }
            }
        };
        if self.mode != before && self.logger.enabled(Category::Events) {
            self.logger.event(&format!(
                "{}: {} -> {}",
                f.name_in(self.version),
                before.name(),
                self.mode.name()
            ));
        }
        status
    }

    /// Enter Error/Fatal (never downgrading Fatal); a Discard keeps the state.
    pub(crate) fn fail(&mut self, sev: Severity) {
        self.mode = match (self.mode, sev) {
            (m, Severity::Discard) => m,
            (Mode::Fatal, _) | (_, Severity::Fatal) => Mode::Fatal,
            _ => Mode::Error,
        };
    }

    /// The table row of `(ty, vr)`: no row, no answer.
    fn row(&self, ty: BaseType, vr: u32) -> Result<usize, ModelError> {
        self.table.row(ty, vr).ok_or_else(|| {
            ModelError::error(format!("unknown {} value reference {vr}", ty.as_str()))
        })
    }

    fn spec(&self, ty: BaseType, vr: u32) -> Result<&'static VarSpec, ModelError> {
        Ok(&self.table.specs()[self.row(ty, vr)?])
    }

    fn check_set(&self, ty: BaseType, vr: u32) -> Result<usize, ModelError> {
        let row = self.row(ty, vr)?;
        let v = &self.table.specs()[row];
        if !settable(v, self.mode) {
            return err(format!(
                "variable \"{}\" (vr {vr}, causality {}, variability {}) cannot be set in state {}",
                v.name,
                v.causality.as_str(),
                variability_name(v.variability),
                self.mode.name()
            ));
        }
        Ok(row)
    }

    fn check_len(what: &str, got: usize, want: usize) -> Result<(), ModelError> {
        if got != want {
            return err(format!("{what} = {got}, but the model has {want}"));
        }
        Ok(())
    }

    // ---- common ----

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Outcome {
        self.logger.set_debug_logging(on, categories)?;
        Ok(Status::Ok)
    }

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Outcome {
        if !start.is_finite() {
            return err(format!("startTime {start} is not finite"));
        }
        if let Some(tol) = tolerance {
            if !(tol.is_finite() && tol > 0.0) {
                return err(format!("tolerance {tol} must be finite and > 0"));
            }
        }
        if let Some(stop) = stop {
            if !(stop.is_finite() && stop >= start) {
                return err(format!(
                    "stopTime {stop} must be finite and >= startTime {start}"
                ));
            }
        }
        self.model.setup_experiment(tolerance, start, stop)?;
        self.tolerance = tolerance;
        self.start_time = start;
        self.stop_time = stop;
        self.time = start;
        self.last_successful_time = start;
        Ok(Status::Ok)
    }

    pub fn enter_initialization_mode(&mut self) -> Outcome {
        self.model.enter_initialization()?;
        self.mode = Mode::InitializationMode;
        Ok(Status::Ok)
    }

    pub fn exit_initialization_mode(&mut self) -> Outcome {
        self.model.exit_initialization()?;
        self.mode = match self.ctx.kind {
            FmuKind::ModelExchange => Mode::EventMode,
            FmuKind::CoSimulation => Mode::StepComplete,
        };
        self.time = self.start_time;
        self.last_successful_time = self.start_time;
        Ok(Status::Ok)
    }

    pub fn terminate(&mut self) -> Outcome {
        self.model.terminate()?;
        self.mode = Mode::Terminated;
        Ok(Status::Ok)
    }

    /// Back to the freshly instantiated state (model via [`FmuModel::reset`]); debug-logging
    /// settings and handed-out FMU states are kept.
    pub fn reset(&mut self) -> Outcome {
        self.model.reset(&self.ctx)?;
        self.mode = Mode::Instantiated;
        self.start_time = 0.0;
        self.stop_time = None;
        self.tolerance = None;
        self.time = 0.0;
        self.last_successful_time = 0.0;
        self.terminated = false;
        Ok(Status::Ok)
    }

    // ---- get / set ----

    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Outcome {
        for (vr, o) in vrs.iter().zip(out) {
            let row = self.row(BaseType::Real, *vr)?;
            *o = self.table.get_real(&mut self.model, row)?;
        }
        Ok(Status::Ok)
    }

    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Outcome {
        for (vr, o) in vrs.iter().zip(out) {
            let row = self.row(BaseType::Integer, *vr)?;
            *o = self.table.get_integer(&mut self.model, row)?;
        }
        Ok(Status::Ok)
    }

    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Outcome {
        for (vr, o) in vrs.iter().zip(out) {
            let row = self.row(BaseType::Boolean, *vr)?;
            *o = self.table.get_boolean(&mut self.model, row)?;
        }
        Ok(Status::Ok)
    }

    /// Fills the instance-owned string buffer handed out by `fmi2GetString` (previous strings are
    /// dropped).
    pub fn get_string(&mut self, vrs: &[u32]) -> Outcome {
        let mut strings = Vec::with_capacity(vrs.len());
        for vr in vrs {
            let row = self.row(BaseType::String, *vr)?;
            let s = self.table.get_string(&mut self.model, row)?;
            strings.push(CString::new(s).map_err(|_| {
                ModelError::error(format!(
                    "value of \"{}\" contains a NUL byte",
                    self.table.specs()[row].name
                ))
            })?);
        }
        self.strings = strings;
        Ok(Status::Ok)
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Outcome {
        for (vr, &x) in vrs.iter().zip(values) {
            let row = self.check_set(BaseType::Real, *vr)?;
            let v = &self.table.specs()[row];
            if !x.is_finite() {
                return err(format!(
                    "variable \"{}\" (vr {vr}): value {x} is not finite",
                    v.name
                ));
            }
            if let VarType::Real { min, max, .. } = &v.ty {
                if min.is_some_and(|m| x < m) || max.is_some_and(|m| x > m) {
                    return err(format!(
                        "variable \"{}\" (vr {vr}): value {x} outside [{}, {}]",
                        v.name,
                        min.unwrap_or(f64::NEG_INFINITY),
                        max.unwrap_or(f64::INFINITY)
                    ));
                }
            }
            self.table.set_real(&mut self.model, row, x)?;
        }
        Ok(Status::Ok)
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Outcome {
        for (vr, &x) in vrs.iter().zip(values) {
            let row = self.check_set(BaseType::Integer, *vr)?;
            let v = &self.table.specs()[row];
            if let VarType::Integer { min, max, .. } = &v.ty {
                if min.is_some_and(|m| x < m) || max.is_some_and(|m| x > m) {
                    return err(format!(
                        "variable \"{}\" (vr {vr}): value {x} outside [{}, {}]",
                        v.name,
                        min.unwrap_or(i32::MIN),
                        max.unwrap_or(i32::MAX)
                    ));
                }
            }
            self.table.set_integer(&mut self.model, row, x)?;
        }
        Ok(Status::Ok)
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Outcome {
        for (vr, &x) in vrs.iter().zip(values) {
            let row = self.check_set(BaseType::Boolean, *vr)?;
            self.table.set_boolean(&mut self.model, row, x)?;
        }
        Ok(Status::Ok)
    }

    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Outcome {
        for (vr, x) in vrs.iter().zip(values) {
            let row = self.check_set(BaseType::String, *vr)?;
            self.table.set_string(&mut self.model, row, x)?;
        }
        Ok(Status::Ok)
    }

    // ---- FMU state ----

    pub fn snapshot(&self) -> Snapshot<M> {
        Snapshot {
            model: self.model.get_state(),
            mode: self.mode,
            kind: self.ctx.kind,
            time: self.time,
            last_successful_time: self.last_successful_time,
            terminated: self.terminated,
            start_time: self.start_time,
            stop_time: self.stop_time,
            tolerance: self.tolerance,
        }
    }

    /// Restore a snapshot, including the state-machine state it was taken in.
    pub fn restore(&mut self, s: &Snapshot<M>) -> Outcome {
        if s.kind != self.ctx.kind {
            return err(format!(
                "FMU state was taken from a {} instance, this one is {}",
                s.kind.name(),
                self.ctx.kind.name()
            ));
        }
        self.model.set_state(&s.model)?;
        self.mode = s.mode;
        self.time = s.time;
        self.last_successful_time = s.last_successful_time;
        self.terminated = s.terminated;
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
        self.tolerance = s.tolerance;
        Ok(Status::Ok)
    }

    /// Bytes of a snapshot: layer header (magic `VESF`, version), the GUID, the layer's own
    /// fields, then the model's bytes.
    pub fn serialize(&self, s: &Snapshot<M>) -> Result<Vec<u8>, ModelError> {
        let mut w = ByteWriter::new();
        w.str(self.table.guid())
            .u8(kind_byte(s.kind))
            .u8(s.mode as u8)
            .f64(s.time)
            .f64(s.last_successful_time)
            .bool(s.terminated)
            .f64(s.start_time);
        opt_f64(&mut w, s.stop_time);
        opt_f64(&mut w, s.tolerance);
        w.bytes(&M::serialize_state(&s.model)?);
        Ok(crate::state::encode(
            SNAPSHOT_MAGIC,
            SNAPSHOT_VERSION,
            &w.finish(),
        ))
    }

    pub fn deserialize(&self, bytes: &[u8]) -> Result<Snapshot<M>, ModelError> {
        let payload = crate::state::decode(SNAPSHOT_MAGIC, SNAPSHOT_VERSION, bytes)?;
        let mut r = ByteReader::new(payload);
        let guid = r.str()?;
        if guid != self.table.guid() {
            return err(format!(
                "serialized FMU state belongs to GUID {guid}, this FMU is {}",
                self.table.guid()
            ));
        }
        let kind = match r.u8()? {
            0 => FmuKind::ModelExchange,
            1 => FmuKind::CoSimulation,
            b => return err(format!("serialized FMU state: invalid interface byte {b}")),
        };
        let mode_b = r.u8()?;
        let mode = Mode::from_u8(mode_b)
            .ok_or_else(|| ModelError::error(format!("serialized FMU state: bad mode {mode_b}")))?;
        let time = r.f64()?;
        let last_successful_time = r.f64()?;
        let terminated = r.bool()?;
        let start_time = r.f64()?;
        let stop_time = read_opt_f64(&mut r)?;
        let tolerance = read_opt_f64(&mut r)?;
        let model = M::deserialize_state(r.bytes()?)?;
        r.finish()?;
        if kind != self.ctx.kind {
            return err(format!(
                "serialized FMU state was taken from a {} instance, this one is {}",
                kind.name(),
                self.ctx.kind.name()
            ));
        }
        Ok(Snapshot {
            model,
            mode,
            kind,
            time,
            last_successful_time,
            terminated,
            start_time,
            stop_time,
            tolerance,
        })
    }

    // ---- directional derivatives ----

    pub fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Outcome {
        let me = self.ctx.kind == FmuKind::ModelExchange;
        let mut u_rows = Vec::with_capacity(unknowns.len());
        for &vr in unknowns {
            let row = self.row(BaseType::Real, vr)?;
            let v = &self.table.specs()[row];
            let derivative = matches!(
                v.ty,
                VarType::Real {
                    derivative_of: Some(_),
                    ..
                }
            );
            if !(v.causality == Causality::Output || (me && derivative)) {
                return err(format!(
                    "unknown \"{}\" (vr {vr}) is not an output{}",
                    v.name,
                    if me { " or a state derivative" } else { "" }
                ));
            }
            u_rows.push(row);
        }
        let mut k_rows = Vec::with_capacity(knowns.len());
        for &vr in knowns {
            let row = self.row(BaseType::Real, vr)?;
            let v = &self.table.specs()[row];
            let state = me && self.table.state_index(vr).is_some();
            if !(v.causality == Causality::Input || state) {
                return err(format!(
                    "known \"{}\" (vr {vr}) is not an input{}",
                    v.name,
                    if me { " or a continuous state" } else { "" }
                ));
            }
            k_rows.push(row);
        }
        if let Some(x) = dv_known.iter().find(|x| !x.is_finite()) {
            return err(format!("dvKnown contains non-finite value {x}"));
        }
        self.model
            .directional_derivative(self.table, &u_rows, &k_rows, dv_known, dv_unknown)?;
        Ok(Status::Ok)
    }

    // ---- model exchange ----

    pub fn enter_event_mode(&mut self) -> Outcome {
        self.model.enter_event_mode()?;
        self.mode = Mode::EventMode;
        Ok(Status::Ok)
    }

    pub fn new_discrete_states(&mut self) -> Result<EventInfo, ModelError> {
        let info = self.model.event_update()?;
        if info.terminate_simulation {
            self.terminated = true;
        }
        if self.logger.enabled(Category::Events) {
            self.logger.event(&format!(
                "{} at t={}: {info:?}",
                Func::NewDiscreteStates.name_in(self.version),
                self.time
            ));
        }
        Ok(info)
    }

    pub fn enter_continuous_time_mode(&mut self) -> Outcome {
        self.model.enter_continuous_time_mode()?;
        self.mode = Mode::ContinuousTimeMode;
        Ok(Status::Ok)
    }

    pub fn completed_integrator_step(&mut self) -> Result<StepEvent, ModelError> {
        self.model.completed_integrator_step()
    }

    pub fn set_time(&mut self, t: f64) -> Outcome {
        if !t.is_finite() {
            return err(format!("time {t} is not finite"));
        }
        self.time = t;
        self.model.set_time(t);
        Ok(Status::Ok)
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> Outcome {
        Self::check_len("nx", x.len(), self.table.n_states())?;
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return err(format!("state x[{i}] = {} is not finite", x[i]));
        }
        self.model.set_states(x)?;
        Ok(Status::Ok)
    }

    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> Outcome {
        Self::check_len("nx", dx.len(), self.table.n_states())?;
        self.model.derivatives(dx)?;
        Ok(Status::Ok)
    }

    pub fn get_event_indicators(&mut self, z: &mut [f64]) -> Outcome {
        Self::check_len("ni", z.len(), self.model.n_event_indicators())?;
        self.model.event_indicators(z)?;
        Ok(Status::Ok)
    }

    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> Outcome {
        Self::check_len("nx", x.len(), self.table.n_states())?;
        self.model.get_states(x);
        Ok(Status::Ok)
    }

    pub fn get_nominals(&mut self, x: &mut [f64]) -> Outcome {
        Self::check_len("nx", x.len(), self.table.n_states())?;
        for (k, n) in x.iter_mut().enumerate() {
            *n = self.table.state_nominal(k);
        }
        Ok(Status::Ok)
    }

    // ---- co-simulation ----

    pub fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        order: &[i32],
        values: &[f64],
    ) -> Outcome {
        for ((vr, &o), &x) in vrs.iter().zip(order).zip(values) {
            let v = self.spec(BaseType::Real, *vr)?;
            if v.causality != Causality::Input {
                return err(format!("variable \"{}\" (vr {vr}) is not an input", v.name));
            }
            if o < 1 || !x.is_finite() {
                return err(format!(
                    "variable \"{}\": derivative order {o} must be >= 1 and value {x} finite",
                    v.name
                ));
            }
            self.model.set_real_input_derivative(*vr, o, x)?;
        }
        Ok(Status::Ok)
    }

    pub fn get_real_output_derivatives(
        &mut self,
        vrs: &[u32],
        order: &[i32],
        out: &mut [f64],
    ) -> Outcome {
        for ((vr, &o), x) in vrs.iter().zip(order).zip(out) {
            self.spec(BaseType::Real, *vr)?;
            if o < 1 {
                return err(format!("derivative order {o} must be >= 1"));
            }
            *x = self.model.get_real_output_derivative(*vr, o)?;
        }
        Ok(Status::Ok)
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> Outcome {
        if !(t.is_finite() && h.is_finite()) {
            return err(format!(
                "currentCommunicationPoint {t} and communicationStepSize {h} must be finite"
            ));
        }
        if h <= 0.0 {
            return err(format!("communicationStepSize {h} must be > 0"));
        }
        if (t - self.time).abs() > time_eps(self.time) {
            return err(format!(
                "currentCommunicationPoint {t} differs from the FMU time {}",
                self.time
            ));
        }
        if let Some(stop) = self.stop_time {
            if t + h > stop + time_eps(stop) {
                return err(format!(
                    "step from {t} by {h} to {} goes past stopTime {stop}",
                    t + h
                ));
            }
        }
        match self.model.do_step(t, h)? {
            StepResult::Ok => {
                self.time = t + h;
                self.last_successful_time = t + h;
                Ok(Status::Ok)
            }
            StepResult::Discard {
                last_successful_time: lst,
            } => {
                if !(lst >= t && lst <= t + h) {
                    return Err(ModelError::error(format!(
                        "model discarded the step from {t} to {} with last successful time {lst} \
                         outside the step",
                        t + h
                    )));
                }
                self.time = lst;
                self.last_successful_time = lst;
                self.mode = Mode::StepFailed;
                self.logger.discard(&format!(
                    "{}: step from {t} to {} discarded, last successful time {lst}",
                    Func::DoStep.name_in(self.version),
                    t + h
                ));
                Ok(Status::Discard)
            }
            StepResult::Terminated => {
                self.time = t + h;
                self.last_successful_time = t + h;
                self.terminated = true;
                self.mode = Mode::StepFailed;
                self.logger.discard(&format!(
                    "{}: model requested termination at {}",
                    Func::DoStep.name_in(self.version),
                    t + h
                ));
                Ok(Status::Discard)
            }
        }
    }

    fn status_unavailable(&self, f: Func, kind: StatusKind) -> Outcome {
        self.logger.discard(&format!(
            "{}: status kind {kind:?} is not available from this function",
            f.name()
        ));
        Ok(Status::Discard)
    }

    pub fn get_status(&mut self, kind: StatusKind, out: &mut Status) -> Outcome {
        match kind {
            // No asynchronous doStep: the last doStep has always finished.
            StatusKind::DoStepStatus => {
                *out = Status::Ok;
                Ok(Status::Ok)
            }
            _ => self.status_unavailable(Func::GetStatus, kind),
        }
    }

    pub fn get_real_status(&mut self, kind: StatusKind, out: &mut f64) -> Outcome {
        match kind {
            StatusKind::LastSuccessfulTime => {
                *out = self.last_successful_time;
                Ok(Status::Ok)
            }
            _ => self.status_unavailable(Func::GetRealStatus, kind),
        }
    }

    pub fn get_integer_status(&mut self, kind: StatusKind, _out: &mut i32) -> Outcome {
        self.status_unavailable(Func::GetIntegerStatus, kind)
    }

    pub fn get_boolean_status(&mut self, kind: StatusKind, out: &mut bool) -> Outcome {
        match kind {
            StatusKind::Terminated => {
                *out = self.terminated;
                Ok(Status::Ok)
            }
            _ => self.status_unavailable(Func::GetBooleanStatus, kind),
        }
    }

    /// The answer for `fmi2GetStringStatus(fmi2PendingStatus)`, or `None` (Discard).
    pub fn get_string_status(
        &mut self,
        kind: StatusKind,
    ) -> Result<Option<&'static std::ffi::CStr>, ModelError> {
        match kind {
            StatusKind::PendingStatus => Ok(Some(c"no asynchronous step pending")),
            _ => {
                self.status_unavailable(Func::GetStringStatus, kind)?;
                Ok(None)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn var(c: Causality, v: Variability, initial: Option<Initial>) -> VarSpec {
        VarSpec {
            name: "v".into(),
            value_reference: 0,
            causality: c,
            variability: v,
            initial,
            ty: VarType::Boolean { start: None },
            description: String::new(),
            dependencies: None,
        }
    }

    #[test]
    fn settable_rules() {
        use Causality::*;
        use Mode::*;
        use Variability::*;
        let fixed = var(Parameter, Fixed, None);
        let tunable = var(Parameter, Tunable, None);
        let input = var(Input, Continuous, None);
        let dinput = var(Input, Discrete, None);
        let state = var(Local, Continuous, Some(Initial::Exact));
        let approx = var(Output, Continuous, Some(Initial::Approx));
        let output = var(Output, Continuous, None);
        let constant = var(Output, Constant, None);
        for (v, modes) in [
            (&fixed, vec![Instantiated, InitializationMode]),
            (
                &tunable,
                vec![Instantiated, InitializationMode, EventMode, StepComplete],
            ),
            (
                &input,
                vec![
                    Instantiated,
                    InitializationMode,
                    EventMode,
                    StepComplete,
                    ContinuousTimeMode,
                ],
            ),
            (
                &dinput,
                vec![Instantiated, InitializationMode, EventMode, StepComplete],
            ),
            (&state, vec![Instantiated, InitializationMode]),
            (&approx, vec![Instantiated]),
            (&output, vec![]),
            (&constant, vec![]),
        ] {
            for m in Mode::ALL {
                assert_eq!(settable(v, m), modes.contains(&m), "{v:?} in {m:?}");
            }
        }
    }

    #[test]
    fn masks_follow_reference_fmus() {
        assert!(Func::DoStep.allowed_in(Mode::StepComplete));
        assert!(!Func::DoStep.allowed_in(Mode::StepFailed));
        assert!(Func::Terminate.allowed_in(Mode::StepFailed));
        assert!(!Func::Terminate.allowed_in(Mode::Error));
        assert!(Func::Reset.allowed_in(Mode::Error));
        for f in [
            Func::Reset,
            Func::GetReal,
            Func::SetFMUstate,
            Func::SetDebugLogging,
        ] {
            assert!(!f.allowed_in(Mode::Fatal), "{f:?}");
        }
        assert!(Func::GetNominalsOfContinuousStates.allowed_in(Mode::Instantiated));
        assert!(!Func::GetDerivatives.allowed_in(Mode::InitializationMode));
        assert!(!Func::SetInteger.allowed_in(Mode::ContinuousTimeMode));
        assert!(Func::SetReal.allowed_in(Mode::ContinuousTimeMode));
        assert!(!Func::CancelStep.allowed_in(Mode::StepComplete));
        assert_eq!(Func::GetRealStatus.interface(), Some(FmuKind::CoSimulation));
        assert_eq!(Func::SetTime.interface(), Some(FmuKind::ModelExchange));
        assert_eq!(Func::GetReal.interface(), None);
    }

    #[test]
    fn default_initial() {
        use Causality::*;
        use Variability::*;
        assert_eq!(
            effective_initial(&var(Parameter, Fixed, None)),
            Some(Initial::Exact)
        );
        assert_eq!(effective_initial(&var(Input, Continuous, None)), None);
        assert_eq!(
            effective_initial(&var(Output, Continuous, None)),
            Some(Initial::Calculated)
        );
        assert_eq!(
            effective_initial(&var(Local, Constant, None)),
            Some(Initial::Exact)
        );
        assert_eq!(
            effective_initial(&var(CalculatedParameter, Fixed, None)),
            Some(Initial::Calculated)
        );
    }
}
