//! The single table of FMI variables a model declares.
//!
//! One `Vec<VarSpec>` per model (built once, e.g. in a `OnceLock`) drives everything FMI: get/set dispatch in the
//! export layer, the `modelDescription.xml` writer, the generated documentation and
//! the GUID (derived from the table, so XML and binary cannot disagree).

/// FMI 2.0 causality.
///
/// `Default` is `Local`, the XSD default when the attribute is absent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    #[default]
    Local,
    Independent,
}

/// FMI 2.0 variability.
///
/// `Default` is `Continuous`, the XSD default when the attribute is absent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    #[default]
    Continuous,
}

/// FMI 2.0 `initial` attribute (`None` in [`VarSpec::initial`] means: omit the attribute).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

/// Type and start value of a variable.
#[derive(Debug, Clone, PartialEq)]
pub enum VarType {
    /// `unit` is a unit name declared in the model's unit definitions (e.g. "m", "N", "N.m", "rad").
    Real {
        start: Option<f64>,
        unit: Option<String>,
        min: Option<f64>,
        max: Option<f64>,
        nominal: Option<f64>,
        /// Value reference of the state this variable is the derivative of (ME `derivative` attribute).
        derivative_of: Option<u32>,
    },
    Integer {
        start: Option<i32>,
        min: Option<i32>,
        max: Option<i32>,
    },
    Boolean {
        start: Option<bool>,
    },
    String {
        start: Option<String>,
    },
}

/// One row of the variable table.
#[derive(Debug, Clone, PartialEq)]
pub struct VarSpec {
    /// Variable name; arrays are written as `name[i]` (1-based), e.g. `tip_position[1]`.
    pub name: String,
    /// Value reference, unique per base type.
    pub value_reference: u32,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub ty: VarType,
    pub description: String,
    /// For outputs / derivatives / initial unknowns: **names** of the variables it depends on
    /// (the writer turns them into 1-based ModelVariables indices). `None` = dependencies
    /// unknown, written without the attribute; `Some(vec![])` = depends on nothing, written
    /// as `dependencies=""`.
    pub dependencies: Option<Vec<String>>,
}

impl Causality {
    /// The attribute value as written in `modelDescription.xml`.
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        }
    }
}

impl Variability {
    /// The attribute value as written in `modelDescription.xml`.
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

impl Initial {
    /// The attribute value as written in `modelDescription.xml`.
    pub fn as_str(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
        }
    }
}

impl std::fmt::Display for Causality {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::fmt::Display for Variability {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::fmt::Display for Initial {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The four FMI 2.0 base types; value references are unique per base type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum BaseType {
    Real,
    Integer,
    Boolean,
    String,
}

impl BaseType {
    /// The element name (`Real`, `Integer`, `Boolean`, `String`).
    pub fn as_str(self) -> &'static str {
        match self {
            BaseType::Real => "Real",
            BaseType::Integer => "Integer",
            BaseType::Boolean => "Boolean",
            BaseType::String => "String",
        }
    }
}

impl std::fmt::Display for BaseType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl VarType {
    /// The base type of this variable (selects the `fmi2Get*`/`fmi2Set*` family).
    pub fn base_type(&self) -> BaseType {
        match self {
            VarType::Real { .. } => BaseType::Real,
            VarType::Integer { .. } => BaseType::Integer,
            VarType::Boolean { .. } => BaseType::Boolean,
            VarType::String { .. } => BaseType::String,
        }
    }

    /// A Real with a unit (`""` = none) and optional bounds, no nominal, not a derivative.
    pub fn real(start: Option<f64>, unit: &str, min: Option<f64>, max: Option<f64>) -> VarType {
        VarType::Real {
            start,
            unit: (!unit.is_empty()).then(|| unit.to_owned()),
            min,
            max,
            nominal: None,
            derivative_of: None,
        }
    }

    /// An Integer with optional start and bounds.
    pub fn integer(start: Option<i32>, min: Option<i32>, max: Option<i32>) -> VarType {
        VarType::Integer { start, min, max }
    }

    /// Whether a start value is given.
    pub fn has_start(&self) -> bool {
        match self {
            VarType::Real { start, .. } => start.is_some(),
            VarType::Integer { start, .. } => start.is_some(),
            VarType::Boolean { start } => start.is_some(),
            VarType::String { start } => start.is_some(),
        }
    }
}

impl VarSpec {
    /// A row of a co-simulation FMU without direct feedthrough: outputs at a communication
    /// point depend on the inputs only through the state (the inputs act over the next step),
    /// so an output gets `dependencies=""`; other causalities none. `initial` is the default.
    pub fn without_feedthrough(
        name: &str,
        value_reference: u32,
        causality: Causality,
        variability: Variability,
        ty: VarType,
        description: &str,
    ) -> VarSpec {
        VarSpec {
            name: name.into(),
            value_reference,
            causality,
            variability,
            initial: None,
            ty,
            description: description.into(),
            dependencies: (causality == Causality::Output).then(Vec::new),
        }
    }

    /// The effective `initial` value: the explicit one, or the FMI 2.0 default for this
    /// causality/variability combination (`None` where `initial` is not allowed at all:
    /// inputs and the independent variable). Assumes a legal combination.
    pub fn effective_initial(&self) -> Option<Initial> {
        if self.initial.is_some() {
            return self.initial;
        }
        default_initial(self.causality, self.variability)
    }
}

/// The FMI 2.0 default `initial` for a causality/variability combination (table in
/// section 2.2.7 of the standard); `None` for inputs/independent (no `initial` allowed)
/// and for illegal combinations.
pub fn default_initial(causality: Causality, variability: Variability) -> Option<Initial> {
    use Causality as C;
    use Variability as V;
    match (causality, variability) {
        (C::Output | C::Local, V::Constant) => Some(Initial::Exact),
        (C::Parameter, V::Fixed | V::Tunable) => Some(Initial::Exact),
        (C::CalculatedParameter | C::Local, V::Fixed | V::Tunable) => Some(Initial::Calculated),
        (C::Output | C::Local, V::Discrete | V::Continuous) => Some(Initial::Calculated),
        _ => None,
    }
}
