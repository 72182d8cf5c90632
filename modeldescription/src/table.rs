//! The single table of FMI variables a model declares.
//!
//! One `Vec<VarSpec>` per model (built once, e.g. in a `OnceLock`) drives everything FMI: get/set dispatch in the
//! export layer, the `modelDescription.xml` writer, the generated documentation and
//! the GUID (derived from the table, so XML and binary cannot disagree).

/// FMI 2.0 causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

/// FMI 2.0 variability.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

/// FMI 2.0 `initial` attribute (`None` in [`VarSpec::initial`] means: omit the attribute).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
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
