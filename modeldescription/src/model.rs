//! Serde types mirroring FMI 2.0 `modelDescription.xml` (`fmi2ModelDescription.xsd`).
//!
//! Field order in every struct follows the XSD declaration order (attributes, then
//! child elements), which is also the order in which [`crate::write`] emits them.
//! Attributes are `@`-prefixed serde names (the quick-xml convention). Only
//! `Deserialize` is derived: writing is done by a hand-written quick-xml event writer so
//! that order, omission rules and float formatting are exact (see [`crate::write`]).
//!
//! Not modelled (ignored when reading): `VendorAnnotations`, `Annotations`,
//! `SourceFiles`, `Enumeration` variables/types, `DisplayUnit` of type definitions.

use serde::{Deserialize, Deserializer};

use crate::table::{Causality, Initial, Variability};

/// `<fmiModelDescription>`: the root element.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(rename = "fmiModelDescription")]
pub struct ModelDescription {
    /// Always `"2.0"`.
    #[serde(rename = "@fmiVersion")]
    pub fmi_version: String,
    #[serde(rename = "@modelName")]
    pub model_name: String,
    /// `{8-4-4-4-12}` hex, derived from the content (see [`crate::guid`]).
    #[serde(rename = "@guid")]
    pub guid: String,
    #[serde(rename = "@description", default)]
    pub description: Option<String>,
    #[serde(rename = "@author", default)]
    pub author: Option<String>,
    #[serde(rename = "@version", default)]
    pub version: Option<String>,
    #[serde(rename = "@copyright", default)]
    pub copyright: Option<String>,
    #[serde(rename = "@license", default)]
    pub license: Option<String>,
    #[serde(rename = "@generationTool", default)]
    pub generation_tool: Option<String>,
    /// `xs:dateTime`, e.g. `2024-01-31T12:00:00Z`; excluded from the GUID.
    #[serde(rename = "@generationDateAndTime", default)]
    pub generation_date_and_time: Option<String>,
    #[serde(rename = "@variableNamingConvention", default)]
    pub variable_naming_convention: NamingConvention,
    #[serde(rename = "@numberOfEventIndicators", default)]
    pub number_of_event_indicators: Option<u32>,

    #[serde(rename = "ModelExchange", default)]
    pub model_exchange: Option<ModelExchange>,
    #[serde(rename = "CoSimulation", default)]
    pub co_simulation: Option<CoSimulation>,
    /// `<UnitDefinitions>`; omitted when empty.
    #[serde(rename = "UnitDefinitions", default, deserialize_with = "de_units")]
    pub unit_definitions: Vec<Unit>,
    /// `<TypeDefinitions>`; omitted when empty.
    #[serde(rename = "TypeDefinitions", default, deserialize_with = "de_types")]
    pub type_definitions: Vec<SimpleType>,
    /// `<LogCategories>`; omitted when empty.
    #[serde(rename = "LogCategories", default, deserialize_with = "de_categories")]
    pub log_categories: Vec<LogCategory>,
    #[serde(rename = "DefaultExperiment", default)]
    pub default_experiment: Option<DefaultExperiment>,
    /// `<ModelVariables>`; ScalarVariable index `i` (1-based) is `model_variables[i - 1]`.
    #[serde(rename = "ModelVariables", deserialize_with = "de_variables")]
    pub model_variables: Vec<ScalarVariable>,
    #[serde(rename = "ModelStructure")]
    pub model_structure: ModelStructure,
}

/// `variableNamingConvention`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum NamingConvention {
    /// XSD default.
    #[default]
    Flat,
    /// `a.b[1].c`, `der(x)`, ... (FMI 2.0 section 2.2.9).
    Structured,
}

impl NamingConvention {
    pub fn as_str(self) -> &'static str {
        match self {
            NamingConvention::Flat => "flat",
            NamingConvention::Structured => "structured",
        }
    }
}

/// `<ModelExchange>` (attributes in XSD order).
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
pub struct ModelExchange {
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    #[serde(rename = "@needsExecutionTool", default)]
    pub needs_execution_tool: bool,
    #[serde(rename = "@completedIntegratorStepNotNeeded", default)]
    pub completed_integrator_step_not_needed: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess", default)]
    pub can_be_instantiated_only_once_per_process: bool,
    #[serde(rename = "@canNotUseMemoryManagementFunctions", default)]
    pub can_not_use_memory_management_functions: bool,
    #[serde(rename = "@canGetAndSetFMUstate", default)]
    pub can_get_and_set_fmu_state: bool,
    #[serde(rename = "@canSerializeFMUstate", default)]
    pub can_serialize_fmu_state: bool,
    #[serde(rename = "@providesDirectionalDerivative", default)]
    pub provides_directional_derivative: bool,
}

/// `<CoSimulation>` (attributes in XSD order).
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
pub struct CoSimulation {
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    #[serde(rename = "@needsExecutionTool", default)]
    pub needs_execution_tool: bool,
    #[serde(rename = "@canHandleVariableCommunicationStepSize", default)]
    pub can_handle_variable_communication_step_size: bool,
    #[serde(rename = "@canInterpolateInputs", default)]
    pub can_interpolate_inputs: bool,
    #[serde(rename = "@maxOutputDerivativeOrder", default)]
    pub max_output_derivative_order: u32,
    /// (sic: the XSD spells it "Asynchronuously")
    #[serde(rename = "@canRunAsynchronuously", default)]
    pub can_run_asynchronuously: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess", default)]
    pub can_be_instantiated_only_once_per_process: bool,
    #[serde(rename = "@canNotUseMemoryManagementFunctions", default)]
    pub can_not_use_memory_management_functions: bool,
    #[serde(rename = "@canGetAndSetFMUstate", default)]
    pub can_get_and_set_fmu_state: bool,
    #[serde(rename = "@canSerializeFMUstate", default)]
    pub can_serialize_fmu_state: bool,
    #[serde(rename = "@providesDirectionalDerivative", default)]
    pub provides_directional_derivative: bool,
}

/// `<Unit>` of `<UnitDefinitions>`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct Unit {
    #[serde(rename = "@name")]
    pub name: String,
    /// SI base-unit exponents; `None` = no `<BaseUnit>` element.
    #[serde(rename = "BaseUnit", default)]
    pub base_unit: Option<BaseUnit>,
    #[serde(rename = "DisplayUnit", default)]
    pub display_units: Vec<DisplayUnit>,
}

impl Unit {
    /// A unit with the given SI base unit.
    pub fn new(name: impl Into<String>, base_unit: BaseUnit) -> Self {
        Unit {
            name: name.into(),
            base_unit: Some(base_unit),
            display_units: Vec::new(),
        }
    }
}

/// `<BaseUnit>`: `value_SI = factor * value + offset`, unit = kg^kg · m^m · s^s · ...
///
/// Exponents equal to 0, `factor == 1` and `offset == 0` (the XSD defaults) are not written.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
pub struct BaseUnit {
    #[serde(rename = "@kg", default)]
    pub kg: i32,
    #[serde(rename = "@m", default)]
    pub m: i32,
    #[serde(rename = "@s", default)]
    pub s: i32,
    #[serde(rename = "@A", default)]
    pub a: i32,
    #[serde(rename = "@K", default)]
    pub k: i32,
    #[serde(rename = "@mol", default)]
    pub mol: i32,
    #[serde(rename = "@cd", default)]
    pub cd: i32,
    #[serde(rename = "@rad", default)]
    pub rad: i32,
    #[serde(rename = "@factor", default = "one")]
    pub factor: f64,
    #[serde(rename = "@offset", default)]
    pub offset: f64,
}

impl Default for BaseUnit {
    /// Dimensionless, factor 1, offset 0.
    fn default() -> Self {
        BaseUnit {
            kg: 0,
            m: 0,
            s: 0,
            a: 0,
            k: 0,
            mol: 0,
            cd: 0,
            rad: 0,
            factor: 1.0,
            offset: 0.0,
        }
    }
}

fn one() -> f64 {
    1.0
}

/// `<DisplayUnit>` of a `<Unit>`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct DisplayUnit {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@factor", default = "one")]
    pub factor: f64,
    #[serde(rename = "@offset", default)]
    pub offset: f64,
}

/// `<SimpleType>` of `<TypeDefinitions>`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct SimpleType {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@description", default)]
    pub description: Option<String>,
    #[serde(rename = "$value")]
    pub kind: SimpleTypeKind,
}

/// The base type of a `<SimpleType>`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub enum SimpleTypeKind {
    Real(RealTypeDef),
    Integer(IntegerTypeDef),
    Boolean(Empty),
    String(Empty),
}

/// An element without attributes or children.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
pub struct Empty {}

/// `fmi2RealAttributes` of a `<SimpleType><Real>`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
pub struct RealTypeDef {
    #[serde(rename = "@quantity", default)]
    pub quantity: Option<String>,
    #[serde(rename = "@unit", default)]
    pub unit: Option<String>,
    #[serde(rename = "@displayUnit", default)]
    pub display_unit: Option<String>,
    #[serde(rename = "@relativeQuantity", default)]
    pub relative_quantity: Option<bool>,
    #[serde(rename = "@min", default)]
    pub min: Option<f64>,
    #[serde(rename = "@max", default)]
    pub max: Option<f64>,
    #[serde(rename = "@nominal", default)]
    pub nominal: Option<f64>,
    #[serde(rename = "@unbounded", default)]
    pub unbounded: Option<bool>,
}

/// `fmi2IntegerAttributes` of a `<SimpleType><Integer>`.
#[derive(Debug, Clone, PartialEq, Eq, Default, Deserialize)]
pub struct IntegerTypeDef {
    #[serde(rename = "@quantity", default)]
    pub quantity: Option<String>,
    #[serde(rename = "@min", default)]
    pub min: Option<i32>,
    #[serde(rename = "@max", default)]
    pub max: Option<i32>,
}

/// `<Category>` of `<LogCategories>`.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
pub struct LogCategory {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@description", default)]
    pub description: Option<String>,
}

impl LogCategory {
    pub fn new(name: impl Into<String>, description: impl Into<String>) -> Self {
        LogCategory {
            name: name.into(),
            description: Some(description.into()),
        }
    }

    /// The conventional categories `logStatusError`, `logStatusWarning`,
    /// `logStatusDiscard`, `logStatusFatal`, `logEvents`, `logSolver`, `logAll`
    /// (a model may extend or replace this list).
    pub fn standard() -> Vec<LogCategory> {
        vec![
            LogCategory::new("logStatusError", "Log messages with status fmi2Error"),
            LogCategory::new("logStatusWarning", "Log messages with status fmi2Warning"),
            LogCategory::new("logStatusDiscard", "Log messages with status fmi2Discard"),
            LogCategory::new("logStatusFatal", "Log messages with status fmi2Fatal"),
            LogCategory::new("logEvents", "Log events (state changes, contact events)"),
            LogCategory::new("logSolver", "Log solver diagnostics"),
            LogCategory::new("logAll", "Log everything"),
        ]
    }
}

/// `<DefaultExperiment>`; `None` fields are omitted.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
pub struct DefaultExperiment {
    #[serde(rename = "@startTime", default)]
    pub start_time: Option<f64>,
    #[serde(rename = "@stopTime", default)]
    pub stop_time: Option<f64>,
    #[serde(rename = "@tolerance", default)]
    pub tolerance: Option<f64>,
    #[serde(rename = "@stepSize", default)]
    pub step_size: Option<f64>,
}

/// `<ScalarVariable>`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct ScalarVariable {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@valueReference")]
    pub value_reference: u32,
    #[serde(rename = "@description", default)]
    pub description: Option<String>,
    #[serde(rename = "@causality", default)]
    pub causality: Causality,
    #[serde(rename = "@variability", default)]
    pub variability: Variability,
    #[serde(rename = "@initial", default)]
    pub initial: Option<Initial>,
    #[serde(rename = "@canHandleMultipleSetPerTimeInstant", default)]
    pub can_handle_multiple_set_per_time_instant: Option<bool>,
    /// The `Real`/`Integer`/`Boolean`/`String` child.
    #[serde(rename = "$value")]
    pub ty: ScalarType,
}

/// The type child of a `<ScalarVariable>`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub enum ScalarType {
    Real(RealVar),
    Integer(IntegerVar),
    Boolean(BooleanVar),
    String(StringVar),
}

/// `<Real>` of a ScalarVariable.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
pub struct RealVar {
    #[serde(rename = "@declaredType", default)]
    pub declared_type: Option<String>,
    #[serde(rename = "@quantity", default)]
    pub quantity: Option<String>,
    #[serde(rename = "@unit", default)]
    pub unit: Option<String>,
    #[serde(rename = "@displayUnit", default)]
    pub display_unit: Option<String>,
    #[serde(rename = "@relativeQuantity", default)]
    pub relative_quantity: Option<bool>,
    #[serde(rename = "@min", default)]
    pub min: Option<f64>,
    #[serde(rename = "@max", default)]
    pub max: Option<f64>,
    #[serde(rename = "@nominal", default)]
    pub nominal: Option<f64>,
    #[serde(rename = "@unbounded", default)]
    pub unbounded: Option<bool>,
    #[serde(rename = "@start", default)]
    pub start: Option<f64>,
    /// 1-based ScalarVariable **index** of the state (not a value reference).
    #[serde(rename = "@derivative", default)]
    pub derivative: Option<u32>,
    #[serde(rename = "@reinit", default)]
    pub reinit: Option<bool>,
}

/// `<Integer>` of a ScalarVariable.
#[derive(Debug, Clone, PartialEq, Eq, Default, Deserialize)]
pub struct IntegerVar {
    #[serde(rename = "@declaredType", default)]
    pub declared_type: Option<String>,
    #[serde(rename = "@quantity", default)]
    pub quantity: Option<String>,
    #[serde(rename = "@min", default)]
    pub min: Option<i32>,
    #[serde(rename = "@max", default)]
    pub max: Option<i32>,
    #[serde(rename = "@start", default)]
    pub start: Option<i32>,
}

/// `<Boolean>` of a ScalarVariable.
#[derive(Debug, Clone, PartialEq, Eq, Default, Deserialize)]
pub struct BooleanVar {
    #[serde(rename = "@declaredType", default)]
    pub declared_type: Option<String>,
    #[serde(rename = "@start", default)]
    pub start: Option<bool>,
}

/// `<String>` of a ScalarVariable.
#[derive(Debug, Clone, PartialEq, Eq, Default, Deserialize)]
pub struct StringVar {
    #[serde(rename = "@declaredType", default)]
    pub declared_type: Option<String>,
    #[serde(rename = "@start", default)]
    pub start: Option<String>,
}

/// `<ModelStructure>`. An empty list means the element is omitted (the XSD requires
/// at least one `<Unknown>` in each present element).
#[derive(Debug, Clone, PartialEq, Eq, Default, Deserialize)]
pub struct ModelStructure {
    #[serde(rename = "Outputs", default, deserialize_with = "de_unknowns")]
    pub outputs: Vec<Unknown>,
    #[serde(rename = "Derivatives", default, deserialize_with = "de_unknowns")]
    pub derivatives: Vec<Unknown>,
    #[serde(rename = "InitialUnknowns", default, deserialize_with = "de_unknowns")]
    pub initial_unknowns: Vec<Unknown>,
}

/// `<Unknown index=".." dependencies=".." dependenciesKind=".."/>`.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
pub struct Unknown {
    /// 1-based ScalarVariable index.
    #[serde(rename = "@index")]
    pub index: u32,
    /// 1-based indices of the knowns it depends on. `None`: attribute absent (depends on
    /// all knowns); `Some(vec![])`: `dependencies=""` (depends on none).
    #[serde(rename = "@dependencies", default)]
    pub dependencies: Option<Vec<u32>>,
    #[serde(rename = "@dependenciesKind", default)]
    pub dependencies_kind: Option<Vec<DependencyKind>>,
}

/// Entries of `dependenciesKind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum DependencyKind {
    Dependent,
    Constant,
    Fixed,
    Tunable,
    Discrete,
}

impl DependencyKind {
    pub fn as_str(self) -> &'static str {
        match self {
            DependencyKind::Dependent => "dependent",
            DependencyKind::Constant => "constant",
            DependencyKind::Fixed => "fixed",
            DependencyKind::Tunable => "tunable",
            DependencyKind::Discrete => "discrete",
        }
    }
}

// ---- wrapper-element helpers: `<X><Item/>...</X>` <-> `Vec<Item>` ----

macro_rules! wrapper_de {
    ($fn:ident, $wrapper:ident, $item:ty, $tag:literal) => {
        #[derive(Deserialize)]
        struct $wrapper {
            #[serde(rename = $tag, default)]
            items: Vec<$item>,
        }
        fn $fn<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<$item>, D::Error> {
            Ok($wrapper::deserialize(d)?.items)
        }
    };
}

wrapper_de!(de_units, UnitsWrapper, Unit, "Unit");
wrapper_de!(de_types, TypesWrapper, SimpleType, "SimpleType");
wrapper_de!(de_categories, CategoriesWrapper, LogCategory, "Category");
wrapper_de!(
    de_variables,
    VariablesWrapper,
    ScalarVariable,
    "ScalarVariable"
);
wrapper_de!(de_unknowns, UnknownsWrapper, Unknown, "Unknown");
