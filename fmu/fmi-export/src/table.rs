//! The one variable table of a model: every row is a variable's FMI metadata ([`VarSpec`]:
//! name, value reference, causality, variability, initial, type with start/unit/bounds,
//! description, dependencies) **and** its accessors (a getter, and a setter where the
//! causality allows setting). The table also carries the model-level metadata ([`FmuMeta`]),
//! so that everything FMI is derived from it:
//!
//! - `fmi2Get*`/`fmi2Set*`: the layer looks the value reference up in the table and calls the
//!   row's accessor; a value reference without a row is an error, nothing else is answered;
//! - modelDescription.xml, the GUID and documentation/index.html ([`Table::description`],
//!   validated by [`ModelDescription::from_table`] when the table is built);
//! - the interfaces and capability flags the layer enforces ([`Table::capabilities`]);
//! - the continuous states (the rows that a `derivative_of` points to, in table order) and the
//!   structure used by the finite-difference directional derivatives (declared
//!   `dependencies`, per-row finite-difference steps).
//!
//! [`Table::new`] refuses a table whose accessor types differ from the declared types, or
//! whose setters do not match the FMI rules of "settable" (a setter exactly for the rows that
//! may be set in some state: inputs, parameters, `initial = exact/approx` variables).

use std::collections::HashMap;
use std::fmt;

use ves_modeldescription::fmi3::Fmi3Layout;
use ves_modeldescription::{BaseType, FmuMeta, ModelDescription, VarSpec, VarType};

use crate::core::{settable, Mode};
use crate::model::{FmuKind, ModelError};

/// A getter of a value of type `T` from model `M`.
pub type Getter<M, T> = Box<dyn Fn(&mut M) -> Result<T, ModelError> + Send + Sync>;
/// A setter of a value of type `T` on model `M`.
pub type Setter<M, T> = Box<dyn Fn(&mut M, T) -> Result<(), ModelError> + Send + Sync>;
/// A setter of a String value.
pub type StrSetter<M> = Box<dyn Fn(&mut M, &str) -> Result<(), ModelError> + Send + Sync>;

/// The accessors of a row, by base type.
pub enum Access<M> {
    Real(Getter<M, f64>, Option<Setter<M, f64>>),
    Integer(Getter<M, i32>, Option<Setter<M, i32>>),
    Boolean(Getter<M, bool>, Option<Setter<M, bool>>),
    String(Getter<M, String>, Option<StrSetter<M>>),
}

impl<M> Access<M> {
    fn base_type(&self) -> BaseType {
        match self {
            Access::Real(..) => BaseType::Real,
            Access::Integer(..) => BaseType::Integer,
            Access::Boolean(..) => BaseType::Boolean,
            Access::String(..) => BaseType::String,
        }
    }
    fn has_setter(&self) -> bool {
        match self {
            Access::Real(_, s) => s.is_some(),
            Access::Integer(_, s) => s.is_some(),
            Access::Boolean(_, s) => s.is_some(),
            Access::String(_, s) => s.is_some(),
        }
    }
}

/// One row: metadata and accessors.
pub struct Var<M> {
    pub spec: VarSpec,
    pub access: Access<M>,
    /// Half-step of the central differences with respect to this variable (Real inputs and
    /// states); `None` = `1e-6 · max(1, |nominal|)`.
    pub fd_delta: Option<f64>,
}

impl<M> fmt::Debug for Var<M> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Var")
            .field("spec", &self.spec)
            .field("base_type", &self.access.base_type())
            .field("settable", &self.access.has_setter())
            .field("fd_delta", &self.fd_delta)
            .finish()
    }
}

impl<M> Var<M> {
    fn with(spec: VarSpec, access: Access<M>) -> Self {
        Var {
            spec,
            access,
            fd_delta: None,
        }
    }
    /// A Real row that can only be read.
    pub fn real(
        spec: VarSpec,
        get: impl Fn(&mut M) -> Result<f64, ModelError> + Send + Sync + 'static,
    ) -> Self {
        Self::with(spec, Access::Real(Box::new(get), None))
    }
    /// A Real row that can be read and set.
    pub fn real_rw(
        spec: VarSpec,
        get: impl Fn(&mut M) -> Result<f64, ModelError> + Send + Sync + 'static,
        set: impl Fn(&mut M, f64) -> Result<(), ModelError> + Send + Sync + 'static,
    ) -> Self {
        Self::with(spec, Access::Real(Box::new(get), Some(Box::new(set))))
    }
    /// An Integer row that can only be read.
    pub fn integer(
        spec: VarSpec,
        get: impl Fn(&mut M) -> Result<i32, ModelError> + Send + Sync + 'static,
    ) -> Self {
        Self::with(spec, Access::Integer(Box::new(get), None))
    }
    /// An Integer row that can be read and set.
    pub fn integer_rw(
        spec: VarSpec,
        get: impl Fn(&mut M) -> Result<i32, ModelError> + Send + Sync + 'static,
        set: impl Fn(&mut M, i32) -> Result<(), ModelError> + Send + Sync + 'static,
    ) -> Self {
        Self::with(spec, Access::Integer(Box::new(get), Some(Box::new(set))))
    }
    /// A Boolean row that can only be read.
    pub fn boolean(
        spec: VarSpec,
        get: impl Fn(&mut M) -> Result<bool, ModelError> + Send + Sync + 'static,
    ) -> Self {
        Self::with(spec, Access::Boolean(Box::new(get), None))
    }
    /// A Boolean row that can be read and set.
    pub fn boolean_rw(
        spec: VarSpec,
        get: impl Fn(&mut M) -> Result<bool, ModelError> + Send + Sync + 'static,
        set: impl Fn(&mut M, bool) -> Result<(), ModelError> + Send + Sync + 'static,
    ) -> Self {
        Self::with(spec, Access::Boolean(Box::new(get), Some(Box::new(set))))
    }
    /// A String row that can only be read.
    pub fn string(
        spec: VarSpec,
        get: impl Fn(&mut M) -> Result<String, ModelError> + Send + Sync + 'static,
    ) -> Self {
        Self::with(spec, Access::String(Box::new(get), None))
    }
    /// A String row that can be read and set.
    pub fn string_rw(
        spec: VarSpec,
        get: impl Fn(&mut M) -> Result<String, ModelError> + Send + Sync + 'static,
        set: impl Fn(&mut M, &str) -> Result<(), ModelError> + Send + Sync + 'static,
    ) -> Self {
        Self::with(spec, Access::String(Box::new(get), Some(Box::new(set))))
    }
    /// The central-difference half-step for derivatives with respect to this variable.
    pub fn with_fd_delta(mut self, delta: f64) -> Self {
        self.fd_delta = Some(delta);
        self
    }
}

/// Why a table was refused.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    /// The table or the metadata violate an FMI 2.0 rule (see [`ModelDescription::from_table`]).
    #[error("{0}")]
    Description(#[from] ves_modeldescription::Error),
    /// A row's accessor has another base type than the row declares.
    #[error("variable \"{name}\" is declared {declared} but its accessor is {accessor}")]
    AccessorType {
        name: String,
        declared: BaseType,
        accessor: BaseType,
    },
    /// A row has a setter although it can never be set, or none although it can.
    #[error(
        "variable \"{name}\" ({causality}, {variability}) {}",
        if *has_setter { "has a setter but can never be set" } else { "can be set but has no setter" }
    )]
    Setter {
        name: String,
        causality: ves_modeldescription::Causality,
        variability: ves_modeldescription::Variability,
        has_setter: bool,
    },
}

/// What an interface of the FMU declares it can do (from `<ModelExchange>` /
/// `<CoSimulation>`); the layer refuses the corresponding calls when a flag is false.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InterfaceCaps {
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivative: bool,
}

/// The interfaces the FMU implements, with their flags (`None` = not implemented:
/// `fmi2Instantiate` refuses that `fmuType`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Capabilities {
    pub model_exchange: Option<InterfaceCaps>,
    pub co_simulation: Option<InterfaceCaps>,
}

impl Capabilities {
    /// The flags of interface `kind`, if implemented.
    pub fn interface(self, kind: FmuKind) -> Option<InterfaceCaps> {
        match kind {
            FmuKind::ModelExchange => self.model_exchange,
            FmuKind::CoSimulation => self.co_simulation,
        }
    }
}

/// The validated table of model `M` (see the module docs). Build it once (e.g. in a
/// `OnceLock`) and hand it out from [`crate::FmuModel::table`].
pub struct Table<M> {
    vars: Vec<Var<M>>,
    specs: Vec<VarSpec>,
    index: HashMap<(BaseType, u32), usize>,
    by_name: HashMap<String, usize>,
    /// Rows of the continuous states, in state order.
    states: Vec<usize>,
    meta: FmuMeta,
    description: ModelDescription,
    /// The FMI 3.0 variables (arrays of rows) of the same table.
    fmi3: Fmi3Layout,
}

impl<M> fmt::Debug for Table<M> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Table")
            .field("model", &self.meta.model_identifier)
            .field("rows", &self.vars.len())
            .field("states", &self.states.len())
            .field("guid", &self.description.guid())
            .finish_non_exhaustive()
    }
}

impl<M: 'static> Table<M> {
    /// Validates the rows and the metadata (FMI 2.0 rules, accessor types, setters) and
    /// derives the model description.
    pub fn new(meta: FmuMeta, vars: Vec<Var<M>>) -> Result<Self, TableError> {
        let specs: Vec<VarSpec> = vars.iter().map(|v| v.spec.clone()).collect();
        let description = ModelDescription::from_table(&meta, &specs)?;
        let mut index = HashMap::new();
        let mut by_name = HashMap::new();
        for (i, v) in vars.iter().enumerate() {
            let declared = v.spec.ty.base_type();
            let accessor = v.access.base_type();
            if declared != accessor {
                return Err(TableError::AccessorType {
                    name: v.spec.name.clone(),
                    declared,
                    accessor,
                });
            }
            let may_set = Mode::ALL.iter().any(|m| settable(&v.spec, *m));
            if may_set != v.access.has_setter() {
                return Err(TableError::Setter {
                    name: v.spec.name.clone(),
                    causality: v.spec.causality,
                    variability: v.spec.variability,
                    has_setter: v.access.has_setter(),
                });
            }
            // Unique per base type and name: checked by `from_table` above.
            index.insert((declared, v.spec.value_reference), i);
            by_name.insert(v.spec.name.clone(), i);
        }
        let states = specs
            .iter()
            .filter_map(|v| match v.ty {
                VarType::Real {
                    derivative_of: Some(of),
                    ..
                } => index.get(&(BaseType::Real, of)).copied(),
                _ => None,
            })
            .collect();
        let fmi3 = Fmi3Layout::from_specs(&specs);
        Ok(Table {
            vars,
            specs,
            index,
            by_name,
            states,
            meta,
            description,
            fmi3,
        })
    }

    /// The rows' metadata, in table order (what modelDescription.xml lists).
    pub fn specs(&self) -> &[VarSpec] {
        &self.specs
    }

    /// The rows.
    pub fn vars(&self) -> &[Var<M>] {
        &self.vars
    }

    /// The model-level metadata.
    pub fn meta(&self) -> &FmuMeta {
        &self.meta
    }

    /// The model description derived from the table.
    pub fn description(&self) -> &ModelDescription {
        &self.description
    }

    /// The GUID (written into modelDescription.xml; `fmi2Instantiate` refuses any other).
    pub fn guid(&self) -> &str {
        self.description.guid()
    }

    /// modelDescription.xml.
    pub fn model_description_xml(&self) -> Result<String, ves_modeldescription::Error> {
        self.description.to_xml_string()
    }

    /// The FMI 3.0 variables of the table ([`ves_modeldescription::fmi3`]).
    pub fn fmi3_layout(&self) -> &Fmi3Layout {
        &self.fmi3
    }

    /// The FMI 3.0 modelDescription.xml of the same table (`instantiationToken` = the GUID).
    pub fn model_description_xml_fmi3(&self) -> Result<String, ves_modeldescription::Error> {
        ves_modeldescription::fmi3::fmi3_xml(&self.description, &self.fmi3)
    }

    /// documentation/index.html of the FMI 3.0 FMU: its variables (value references of the
    /// FMI 3.0 layout) titled `title`.
    pub fn documentation_html_fmi3(&self, title: &str) -> String {
        ves_modeldescription::fmi3::documentation_html(title, &self.specs, &self.fmi3)
    }

    /// documentation/index.html: the variables table titled `title`.
    pub fn documentation_html(&self, title: &str) -> String {
        ves_modeldescription::documentation::variables_html_titled(title, &self.specs)
    }

    /// The interfaces and capability flags of the metadata.
    pub fn capabilities(&self) -> Capabilities {
        Capabilities {
            model_exchange: self.meta.model_exchange.map(|c| InterfaceCaps {
                can_get_and_set_fmu_state: c.can_get_and_set_fmu_state,
                can_serialize_fmu_state: c.can_serialize_fmu_state,
                provides_directional_derivative: c.provides_directional_derivative,
            }),
            co_simulation: self.meta.co_simulation.map(|c| InterfaceCaps {
                can_get_and_set_fmu_state: c.can_get_and_set_fmu_state,
                can_serialize_fmu_state: c.can_serialize_fmu_state,
                provides_directional_derivative: c.provides_directional_derivative,
            }),
        }
    }

    /// The row of `(base type, value reference)`.
    pub fn row(&self, ty: BaseType, vr: u32) -> Option<usize> {
        self.index.get(&(ty, vr)).copied()
    }

    /// The row named `name`.
    pub fn row_by_name(&self, name: &str) -> Option<usize> {
        self.by_name.get(name).copied()
    }

    /// The Real value reference of the variable named `name`.
    pub fn real_vr(&self, name: &str) -> Option<u32> {
        self.row_by_name(name)
            .map(|i| &self.specs[i])
            .filter(|v| v.ty.base_type() == BaseType::Real)
            .map(|v| v.value_reference)
    }

    /// Number of continuous states.
    pub fn n_states(&self) -> usize {
        self.states.len()
    }

    /// State index of the Real variable `vr`, if it is a continuous state.
    pub fn state_index(&self, vr: u32) -> Option<usize> {
        let row = self.row(BaseType::Real, vr)?;
        self.states.iter().position(|&r| r == row)
    }

    /// Nominal value of continuous state `k` (its `nominal`, else 1).
    pub fn state_nominal(&self, k: usize) -> f64 {
        match self.specs[self.states[k]].ty {
            VarType::Real {
                nominal: Some(n), ..
            } => n,
            _ => 1.0,
        }
    }

    // ---- dispatch ----

    fn real_access(&self, row: usize) -> (&Getter<M, f64>, Option<&Setter<M, f64>>) {
        match &self.vars[row].access {
            Access::Real(g, s) => (g, s.as_ref()),
            _ => unreachable!("row types are checked in Table::new"),
        }
    }

    /// Reads Real row `row`.
    pub fn get_real(&self, m: &mut M, row: usize) -> Result<f64, ModelError> {
        (self.real_access(row).0)(m)
    }

    /// Sets Real row `row` (the layer has checked that it may be set now).
    pub fn set_real(&self, m: &mut M, row: usize, x: f64) -> Result<(), ModelError> {
        match self.real_access(row).1 {
            Some(s) => s(m, x),
            None => Err(self.not_settable(row)),
        }
    }

    pub fn get_integer(&self, m: &mut M, row: usize) -> Result<i32, ModelError> {
        match &self.vars[row].access {
            Access::Integer(g, _) => g(m),
            _ => unreachable!("row types are checked in Table::new"),
        }
    }

    pub fn set_integer(&self, m: &mut M, row: usize, x: i32) -> Result<(), ModelError> {
        match &self.vars[row].access {
            Access::Integer(_, Some(s)) => s(m, x),
            _ => Err(self.not_settable(row)),
        }
    }

    pub fn get_boolean(&self, m: &mut M, row: usize) -> Result<bool, ModelError> {
        match &self.vars[row].access {
            Access::Boolean(g, _) => g(m),
            _ => unreachable!("row types are checked in Table::new"),
        }
    }

    pub fn set_boolean(&self, m: &mut M, row: usize, x: bool) -> Result<(), ModelError> {
        match &self.vars[row].access {
            Access::Boolean(_, Some(s)) => s(m, x),
            _ => Err(self.not_settable(row)),
        }
    }

    pub fn get_string(&self, m: &mut M, row: usize) -> Result<String, ModelError> {
        match &self.vars[row].access {
            Access::String(g, _) => g(m),
            _ => unreachable!("row types are checked in Table::new"),
        }
    }

    pub fn set_string(&self, m: &mut M, row: usize, x: &str) -> Result<(), ModelError> {
        match &self.vars[row].access {
            Access::String(_, Some(s)) => s(m, x),
            _ => Err(self.not_settable(row)),
        }
    }

    fn not_settable(&self, row: usize) -> ModelError {
        ModelError::error(format!(
            "variable \"{}\" cannot be set",
            self.specs[row].name
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ves_modeldescription::{Causality, Variability};

    struct M {
        x: f64,
    }

    fn spec(name: &str, vr: u32, c: Causality, v: Variability, ty: VarType) -> VarSpec {
        VarSpec {
            name: name.into(),
            value_reference: vr,
            causality: c,
            variability: v,
            initial: None,
            ty,
            description: String::new(),
            dependencies: None,
        }
    }

    fn meta() -> FmuMeta {
        FmuMeta::new("T", "T")
    }

    #[test]
    fn accessor_types_and_setters_are_checked() {
        let p = || {
            spec(
                "k",
                0,
                Causality::Parameter,
                Variability::Fixed,
                VarType::real(Some(1.0), "", None, None),
            )
        };
        let ok = Table::new(
            meta(),
            vec![Var::real_rw(
                p(),
                |m: &mut M| Ok(m.x),
                |m, x| {
                    m.x = x;
                    Ok(())
                },
            )],
        );
        assert!(ok.is_ok());
        let e = Table::new(meta(), vec![Var::real(p(), |m: &mut M| Ok(m.x))]).unwrap_err();
        assert!(
            e.to_string().contains("can be set but has no setter"),
            "{e}"
        );
        let e = Table::new(meta(), vec![Var::integer(p(), |_m: &mut M| Ok(1))]).unwrap_err();
        assert!(e.to_string().contains("declared Real"), "{e}");
        let out = spec(
            "y",
            1,
            Causality::Output,
            Variability::Continuous,
            VarType::real(None, "", None, None),
        );
        let e = Table::new(
            meta(),
            vec![Var::real_rw(out, |m: &mut M| Ok(m.x), |_, _| Ok(()))],
        )
        .unwrap_err();
        assert!(e.to_string().contains("can never be set"), "{e}");
    }

    #[test]
    fn guid_follows_the_table() {
        let t = |start: f64| {
            Table::new(
                meta(),
                vec![Var::real_rw(
                    spec(
                        "k",
                        0,
                        Causality::Parameter,
                        Variability::Fixed,
                        VarType::real(Some(start), "", None, None),
                    ),
                    |m: &mut M| Ok(m.x),
                    |m, x| {
                        m.x = x;
                        Ok(())
                    },
                )],
            )
            .unwrap()
        };
        assert_eq!(t(1.0).guid(), t(1.0).guid(), "same table, same GUID");
        assert_ne!(
            t(1.0).guid(),
            t(2.0).guid(),
            "a row changed, the GUID changed"
        );
        let mut m = M { x: 0.0 };
        let tab = t(1.0);
        tab.set_real(&mut m, 0, 3.5).unwrap();
        assert_eq!(tab.get_real(&mut m, 0).unwrap(), 3.5);
        assert_eq!(tab.row(BaseType::Real, 0), Some(0));
        assert_eq!(tab.row(BaseType::Integer, 0), None);
    }
}
