//! The crate's error type.

use crate::table::{BaseType, Causality, Initial, Variability};

/// Everything that can go wrong building, writing or reading a model description.
///
/// Table-validation variants name the offending variable (`name`) and the problem, so
/// the message alone is enough to fix the table.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The variable table is empty (the XSD requires at least one `ScalarVariable`).
    #[error("the variable table is empty: ModelVariables needs at least one ScalarVariable")]
    EmptyTable,

    /// The FMI 3.0 variables cannot be formed from the table (see [`crate::fmi3`]).
    #[error("FMI 3.0 variable `{name}`: {reason}")]
    Fmi3Layout { name: String, reason: String },

    /// Neither ModelExchange nor CoSimulation capabilities were given.
    #[error("the FMU must support ModelExchange and/or CoSimulation, neither is given")]
    NoInterface,

    /// A metadata field is malformed (model identifier not a C identifier, ...).
    #[error("invalid model metadata `{field}`: {reason}")]
    InvalidMeta { field: &'static str, reason: String },

    /// A variable name is empty or not legal under the naming convention.
    #[error("variable `{name}`: illegal name: {reason}")]
    InvalidName { name: String, reason: String },

    /// Two variables share a name.
    #[error("variable `{name}`: duplicate variable name")]
    DuplicateName { name: String },

    /// Two variables of the same base type share a value reference.
    #[error(
        "variable `{name}`: value reference {value_reference} is already used by {base_type} variable `{other}`"
    )]
    DuplicateValueReference {
        name: String,
        other: String,
        base_type: BaseType,
        value_reference: u32,
    },

    /// The causality/variability combination is not allowed by FMI 2.0 (section 2.2.7).
    #[error(
        "variable `{name}`: causality={causality} with variability={variability} is not allowed"
    )]
    IllegalCausalityVariability {
        name: String,
        causality: Causality,
        variability: Variability,
    },

    /// The `initial` attribute is not allowed for this causality/variability.
    #[error(
        "variable `{name}`: initial={} is not allowed for causality={causality}, variability={variability}",
        initial.map(|i| i.as_str()).unwrap_or("<none>")
    )]
    IllegalInitial {
        name: String,
        causality: Causality,
        variability: Variability,
        initial: Option<Initial>,
    },

    /// More than one variable has causality=independent.
    #[error(
        "variable `{name}`: `{other}` is already the independent variable (at most one allowed)"
    )]
    MultipleIndependent { name: String, other: String },

    /// Only Real variables may be continuous.
    #[error("variable `{name}`: a {base_type} variable cannot have variability=continuous")]
    ContinuousNonReal { name: String, base_type: BaseType },

    /// A start value is required but missing.
    #[error("variable `{name}`: a start value is required ({reason})")]
    MissingStart { name: String, reason: &'static str },

    /// A start value is given but not allowed.
    #[error("variable `{name}`: a start value is not allowed ({reason})")]
    UnexpectedStart { name: String, reason: &'static str },

    /// min/max/start/nominal are inconsistent.
    #[error("variable `{name}`: {reason}")]
    InvalidBounds { name: String, reason: String },

    /// A float attribute is NaN or infinite.
    #[error(
        "{context}: value {value} is not finite (NaN/inf cannot be written as FMI attributes)"
    )]
    NonFinite { context: String, value: f64 },

    /// A unit is referenced (by a variable or type definition) but not declared.
    #[error("`{name}`: unit `{unit}` is not declared in the unit definitions")]
    UndeclaredUnit { name: String, unit: String },

    /// A name appears twice in the unit definitions, type definitions or log categories.
    #[error("duplicate {what} `{name}`")]
    DuplicateDefinition { what: &'static str, name: String },

    /// A dependency names a variable that does not exist.
    #[error("variable `{name}`: dependency `{dependency}` is not a variable of the table")]
    UnknownDependency { name: String, dependency: String },

    /// A dependency names a variable that is not a legal known for the unknown.
    #[error("variable `{name}`: illegal dependency `{dependency}`: {reason}")]
    IllegalDependency {
        name: String,
        dependency: String,
        reason: &'static str,
    },

    /// `derivative_of` is inconsistent (unknown state, not continuous, two derivatives, ...).
    #[error("variable `{name}`: invalid derivative: {reason}")]
    InvalidDerivative { name: String, reason: String },

    /// A string contains a character that XML 1.0 cannot represent.
    #[error("{context}: contains the character U+{code:04X}, which XML 1.0 cannot represent")]
    InvalidCharacter { context: String, code: u32 },

    /// The document is not FMI 2.0.
    #[error("unsupported fmiVersion `{0}` (expected 2.0)")]
    UnsupportedFmiVersion(String),

    /// I/O error from the XML writer.
    #[error("XML write error: {0}")]
    Io(#[from] std::io::Error),

    /// Error deserialising `modelDescription.xml`.
    #[error("XML read error: {0}")]
    De(#[from] quick_xml::DeError),
}
