//! Model-level metadata: everything in `modelDescription.xml` that is not a variable.

use crate::model::{DefaultExperiment, LogCategory, NamingConvention, SimpleType, Unit};

/// Description of the model as a whole; together with the variable table it determines
/// the complete `modelDescription.xml` (and therefore the GUID).
///
/// Empty strings in the optional text fields (`description`, `author`, ...) mean
/// "omit the attribute".
#[derive(Debug, Clone, PartialEq)]
pub struct FmuMeta {
    pub model_name: String,
    /// C identifier; names the shared library (`binaries/<platform>/<id>.so`) and is the
    /// `modelIdentifier` of both ModelExchange and CoSimulation.
    pub model_identifier: String,
    pub description: String,
    pub author: String,
    pub version: String,
    pub copyright: String,
    pub license: String,
    pub generation_tool: String,
    /// `xs:dateTime` (e.g. `2024-01-31T12:00:00Z`). Not part of the GUID, so a rebuild
    /// of an unchanged model keeps its GUID. `None` omits the attribute.
    pub generation_date_and_time: Option<String>,
    /// VES uses [`NamingConvention::Structured`] (`tip_position[1]`).
    pub variable_naming_convention: NamingConvention,
    pub number_of_event_indicators: u32,
    /// `None`: the FMU does not implement Model Exchange.
    pub model_exchange: Option<ModelExchangeCaps>,
    /// `None`: the FMU does not implement Co-Simulation.
    pub co_simulation: Option<CoSimulationCaps>,
    /// Every unit referenced by a variable or type definition must be declared here.
    pub unit_definitions: Vec<Unit>,
    /// Optional `<TypeDefinitions>` (written as given).
    pub type_definitions: Vec<SimpleType>,
    /// Log categories accepted by `fmi2SetDebugLogging`; see [`LogCategory::standard`].
    pub log_categories: Vec<LogCategory>,
    pub default_experiment: Option<DefaultExperiment>,
}

impl FmuMeta {
    /// Metadata with the given name/identifier, structured naming, both interfaces with
    /// the default capabilities, the standard log categories and nothing else.
    pub fn new(model_name: impl Into<String>, model_identifier: impl Into<String>) -> Self {
        FmuMeta {
            model_name: model_name.into(),
            model_identifier: model_identifier.into(),
            description: String::new(),
            author: String::new(),
            version: String::new(),
            copyright: String::new(),
            license: String::new(),
            generation_tool: String::new(),
            generation_date_and_time: None,
            variable_naming_convention: NamingConvention::Structured,
            number_of_event_indicators: 0,
            model_exchange: Some(ModelExchangeCaps::default()),
            co_simulation: Some(CoSimulationCaps::default()),
            unit_definitions: Vec::new(),
            type_definitions: Vec::new(),
            log_categories: LogCategory::standard(),
            default_experiment: None,
        }
    }
}

/// Capability flags of `<ModelExchange>`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ModelExchangeCaps {
    pub needs_execution_tool: bool,
    pub completed_integrator_step_not_needed: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub can_not_use_memory_management_functions: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivative: bool,
}

impl Default for ModelExchangeCaps {
    /// VES defaults: no execution tool, many instances per process, no use of the
    /// environment's memory functions, FMU state get/set/serialize supported, no
    /// directional derivatives, `fmi2CompletedIntegratorStep` needed.
    fn default() -> Self {
        ModelExchangeCaps {
            needs_execution_tool: false,
            completed_integrator_step_not_needed: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: false,
        }
    }
}

/// Capability flags of `<CoSimulation>`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CoSimulationCaps {
    pub needs_execution_tool: bool,
    pub can_handle_variable_communication_step_size: bool,
    pub can_interpolate_inputs: bool,
    pub max_output_derivative_order: u32,
    pub can_run_asynchronuously: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub can_not_use_memory_management_functions: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivative: bool,
}

impl Default for CoSimulationCaps {
    /// VES defaults: variable communication step size, no input interpolation, no
    /// output derivatives, synchronous, many instances per process, no use of the
    /// environment's memory functions, FMU state get/set/serialize supported, no
    /// directional derivatives.
    fn default() -> Self {
        CoSimulationCaps {
            needs_execution_tool: false,
            can_handle_variable_communication_step_size: true,
            can_interpolate_inputs: false,
            max_output_derivative_order: 0,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: false,
        }
    }
}
