//! [`ModelDescription::from_table`]: table validation and ModelStructure derivation.

use std::collections::{BTreeSet, HashMap, HashSet};

use crate::error::Error;
use crate::meta::FmuMeta;
use crate::model::{
    BooleanVar, CoSimulation, IntegerVar, ModelDescription, ModelExchange, ModelStructure, RealVar,
    ScalarType, ScalarVariable, SimpleTypeKind, StringVar, Unknown,
};
use crate::names::check_name;
use crate::table::{Causality, Initial, VarSpec, VarType, Variability};

fn opt(s: &str) -> Option<String> {
    (!s.is_empty()).then(|| s.to_owned())
}

fn finite(context: impl FnOnce() -> String, v: Option<f64>) -> Result<(), Error> {
    match v {
        Some(x) if !x.is_finite() => Err(Error::NonFinite {
            context: context(),
            value: x,
        }),
        _ => Ok(()),
    }
}

fn is_c_identifier(s: &str) -> bool {
    let mut b = s.bytes();
    matches!(b.next(), Some(c) if c == b'_' || c.is_ascii_alphabetic())
        && b.all(|c| c == b'_' || c.is_ascii_alphanumeric())
}

impl ModelDescription {
    /// Builds (and validates) the complete model description from the metadata and the
    /// variable table. ScalarVariable indices are table positions + 1.
    ///
    /// ModelStructure is derived from the table:
    /// * `Outputs`: every `causality = output` variable, with its
    ///   [`VarSpec::dependencies`] as indices. Those must be knowns in Continuous-Time
    ///   Mode: inputs, continuous-time states or the independent variable.
    /// * `Derivatives`: every Real with `derivative_of`, dependencies as for outputs.
    /// * `InitialUnknowns` (FMI 2.0 section 2.2.8): outputs with (effective) initial
    ///   approx/calculated, calculated parameters, and continuous states and state
    ///   derivatives with initial approx/calculated, in index order. Their dependencies
    ///   are the table's dependencies when every listed variable is a known during
    ///   Initialization Mode (an input, the independent variable, or a non-constant
    ///   variable with initial exact); otherwise the attribute is omitted, which the
    ///   standard defines as "depends on all knowns" and is therefore always correct.
    ///
    /// The GUID is a hash of the resulting XML (see [`crate::guid`]).
    pub fn from_table(meta: &FmuMeta, vars: &[VarSpec]) -> Result<ModelDescription, Error> {
        validate_meta(meta)?;
        let ctx = validate_table(meta, vars)?;

        let model_variables: Vec<ScalarVariable> =
            vars.iter().map(|v| scalar_variable(v, &ctx)).collect();
        let model_structure = model_structure(vars, &ctx);

        let mut md = ModelDescription {
            fmi_version: "2.0".to_owned(),
            model_name: meta.model_name.clone(),
            guid: String::new(),
            description: opt(&meta.description),
            author: opt(&meta.author),
            version: opt(&meta.version),
            copyright: opt(&meta.copyright),
            license: opt(&meta.license),
            generation_tool: opt(&meta.generation_tool),
            generation_date_and_time: None,
            variable_naming_convention: meta.variable_naming_convention,
            number_of_event_indicators: Some(meta.number_of_event_indicators),
            model_exchange: meta.model_exchange.map(|c| ModelExchange {
                model_identifier: meta.model_identifier.clone(),
                needs_execution_tool: c.needs_execution_tool,
                completed_integrator_step_not_needed: c.completed_integrator_step_not_needed,
                can_be_instantiated_only_once_per_process: c
                    .can_be_instantiated_only_once_per_process,
                can_not_use_memory_management_functions: c.can_not_use_memory_management_functions,
                can_get_and_set_fmu_state: c.can_get_and_set_fmu_state,
                can_serialize_fmu_state: c.can_serialize_fmu_state,
                provides_directional_derivative: c.provides_directional_derivative,
            }),
            co_simulation: meta.co_simulation.map(|c| CoSimulation {
                model_identifier: meta.model_identifier.clone(),
                needs_execution_tool: c.needs_execution_tool,
                can_handle_variable_communication_step_size: c
                    .can_handle_variable_communication_step_size,
                can_interpolate_inputs: c.can_interpolate_inputs,
                max_output_derivative_order: c.max_output_derivative_order,
                can_run_asynchronuously: c.can_run_asynchronuously,
                can_be_instantiated_only_once_per_process: c
                    .can_be_instantiated_only_once_per_process,
                can_not_use_memory_management_functions: c.can_not_use_memory_management_functions,
                can_get_and_set_fmu_state: c.can_get_and_set_fmu_state,
                can_serialize_fmu_state: c.can_serialize_fmu_state,
                provides_directional_derivative: c.provides_directional_derivative,
            }),
            unit_definitions: meta.unit_definitions.clone(),
            type_definitions: meta.type_definitions.clone(),
            log_categories: meta.log_categories.clone(),
            default_experiment: meta.default_experiment,
            model_variables,
            model_structure,
        };
        md.guid = md.compute_guid()?;
        md.generation_date_and_time = meta.generation_date_and_time.clone();
        Ok(md)
    }
}

fn validate_meta(meta: &FmuMeta) -> Result<(), Error> {
    if meta.model_name.is_empty() {
        return Err(Error::InvalidMeta {
            field: "model_name",
            reason: "must not be empty".into(),
        });
    }
    if !is_c_identifier(&meta.model_identifier) {
        return Err(Error::InvalidMeta {
            field: "model_identifier",
            reason: format!(
                "`{}` is not a C identifier ([A-Za-z_][A-Za-z0-9_]*)",
                meta.model_identifier
            ),
        });
    }
    if meta.model_exchange.is_none() && meta.co_simulation.is_none() {
        return Err(Error::NoInterface);
    }

    let mut units = HashSet::new();
    for u in &meta.unit_definitions {
        if u.name.is_empty() {
            return Err(Error::InvalidMeta {
                field: "unit_definitions",
                reason: "a unit has an empty name".into(),
            });
        }
        if !units.insert(u.name.as_str()) {
            return Err(Error::DuplicateDefinition {
                what: "unit",
                name: u.name.clone(),
            });
        }
        if let Some(b) = &u.base_unit {
            finite(|| format!("unit `{}` factor", u.name), Some(b.factor))?;
            finite(|| format!("unit `{}` offset", u.name), Some(b.offset))?;
        }
        let mut display = HashSet::new();
        for d in &u.display_units {
            if !display.insert(d.name.as_str()) {
                return Err(Error::DuplicateDefinition {
                    what: "display unit",
                    name: format!("{} (of unit {})", d.name, u.name),
                });
            }
            finite(
                || format!("display unit `{}` factor", d.name),
                Some(d.factor),
            )?;
            finite(
                || format!("display unit `{}` offset", d.name),
                Some(d.offset),
            )?;
        }
    }

    let mut types = HashSet::new();
    for t in &meta.type_definitions {
        if !types.insert(t.name.as_str()) {
            return Err(Error::DuplicateDefinition {
                what: "type definition",
                name: t.name.clone(),
            });
        }
        if let SimpleTypeKind::Real(r) = &t.kind {
            for (what, v) in [("min", r.min), ("max", r.max), ("nominal", r.nominal)] {
                finite(|| format!("type definition `{}` {what}", t.name), v)?;
            }
            if let Some(unit) = &r.unit {
                if !units.contains(unit.as_str()) {
                    return Err(Error::UndeclaredUnit {
                        name: t.name.clone(),
                        unit: unit.clone(),
                    });
                }
            }
        }
    }

    let mut cats = HashSet::new();
    for c in &meta.log_categories {
        if !cats.insert(c.name.as_str()) {
            return Err(Error::DuplicateDefinition {
                what: "log category",
                name: c.name.clone(),
            });
        }
    }

    if let Some(de) = &meta.default_experiment {
        for (what, v) in [
            ("startTime", de.start_time),
            ("stopTime", de.stop_time),
            ("tolerance", de.tolerance),
            ("stepSize", de.step_size),
        ] {
            finite(|| format!("DefaultExperiment {what}"), v)?;
        }
        let bad = |reason: &str| Error::InvalidMeta {
            field: "default_experiment",
            reason: reason.into(),
        };
        if let (Some(t0), Some(t1)) = (de.start_time, de.stop_time) {
            if t1 < t0 {
                return Err(bad("stopTime is before startTime"));
            }
        }
        if de.tolerance.is_some_and(|t| t <= 0.0) {
            return Err(bad("tolerance must be > 0"));
        }
        if de.step_size.is_some_and(|h| h <= 0.0) {
            return Err(bad("stepSize must be > 0"));
        }
    }
    Ok(())
}

/// Facts about the table needed after validation.
struct Ctx<'a> {
    /// name -> 1-based index
    index: HashMap<&'a str, u32>,
    /// Real value reference -> 1-based index
    real_vr_index: HashMap<u32, u32>,
    /// 1-based indices of continuous-time states (targets of `derivative_of`)
    states: BTreeSet<u32>,
}

/// Legal `initial` values for a causality/variability combination, or `None` if the
/// combination itself is illegal (FMI 2.0 section 2.2.7, table of combinations and
/// cases A-E).
fn allowed_initials(c: Causality, v: Variability) -> Option<&'static [Initial]> {
    use Causality as C;
    use Initial as I;
    use Variability as V;
    const NONE: &[Initial] = &[];
    match (c, v) {
        // A: constants
        (C::Output | C::Local, V::Constant) => Some(&[I::Exact]),
        // B: independent parameters
        (C::Parameter, V::Fixed | V::Tunable) => Some(&[I::Exact]),
        // C: dependent parameters
        (C::CalculatedParameter | C::Local, V::Fixed | V::Tunable) => {
            Some(&[I::Approx, I::Calculated])
        }
        // D: inputs and the independent variable: no initial
        (C::Input, V::Discrete | V::Continuous) => Some(NONE),
        (C::Independent, V::Continuous) => Some(NONE),
        // E: outputs and locals
        (C::Output | C::Local, V::Discrete | V::Continuous) => {
            Some(&[I::Exact, I::Approx, I::Calculated])
        }
        _ => None,
    }
}

fn validate_table<'a>(meta: &FmuMeta, vars: &'a [VarSpec]) -> Result<Ctx<'a>, Error> {
    if vars.is_empty() {
        return Err(Error::EmptyTable);
    }
    let units: HashSet<&str> = meta
        .unit_definitions
        .iter()
        .map(|u| u.name.as_str())
        .collect();

    let mut index = HashMap::new();
    let mut vrs = HashMap::new();
    let mut real_vr_index = HashMap::new();
    let mut independent: Option<&str> = None;

    for (i, v) in vars.iter().enumerate() {
        let idx = u32::try_from(i + 1).expect("more than u32::MAX variables");
        let name = v.name.as_str();
        check_name(name, meta.variable_naming_convention).map_err(|reason| Error::InvalidName {
            name: v.name.clone(),
            reason,
        })?;
        if index.insert(name, idx).is_some() {
            return Err(Error::DuplicateName {
                name: v.name.clone(),
            });
        }
        let bt = v.ty.base_type();
        if let Some(other) = vrs.insert((bt, v.value_reference), name) {
            return Err(Error::DuplicateValueReference {
                name: v.name.clone(),
                other: other.to_owned(),
                base_type: bt,
                value_reference: v.value_reference,
            });
        }
        if matches!(v.ty, VarType::Real { .. }) {
            real_vr_index.insert(v.value_reference, idx);
        }

        validate_kind(v)?;
        if v.causality == Causality::Independent {
            if let Some(other) = independent {
                return Err(Error::MultipleIndependent {
                    name: v.name.clone(),
                    other: other.to_owned(),
                });
            }
            independent = Some(name);
        }
        validate_values(v, &units)?;
    }

    // Continuous states.
    let mut states = BTreeSet::new();
    let mut state_of: HashMap<u32, &str> = HashMap::new();
    for v in vars {
        if let VarType::Real {
            derivative_of: Some(vr),
            ..
        } = v.ty
        {
            let bad = |reason: String| Error::InvalidDerivative {
                name: v.name.clone(),
                reason,
            };
            let &sidx = real_vr_index
                .get(&vr)
                .ok_or_else(|| bad(format!("no Real variable has value reference {vr}")))?;
            let state = &vars[sidx as usize - 1];
            if state.name == v.name {
                return Err(bad("a variable cannot be its own derivative".into()));
            }
            if v.variability != Variability::Continuous {
                return Err(bad(
                    "a state derivative must have variability=continuous".into()
                ));
            }
            if state.variability != Variability::Continuous
                || !matches!(state.causality, Causality::Local | Causality::Output)
            {
                return Err(bad(format!(
                    "the state `{}` must be a continuous local or output variable",
                    state.name
                )));
            }
            if let Some(other) = state_of.insert(sidx, &v.name) {
                return Err(bad(format!(
                    "the state `{}` already has the derivative `{other}`",
                    state.name
                )));
            }
            states.insert(sidx);
        }
    }

    let ctx = Ctx {
        index,
        real_vr_index,
        states,
    };

    // Dependencies.
    for v in vars {
        let Some(deps) = &v.dependencies else {
            continue;
        };
        let in_ct_lists = v.causality == Causality::Output
            || matches!(
                v.ty,
                VarType::Real {
                    derivative_of: Some(_),
                    ..
                }
            );
        for d in deps {
            let &didx = ctx
                .index
                .get(d.as_str())
                .ok_or_else(|| Error::UnknownDependency {
                    name: v.name.clone(),
                    dependency: d.clone(),
                })?;
            let dep = &vars[didx as usize - 1];
            if in_ct_lists
                && !matches!(dep.causality, Causality::Input | Causality::Independent)
                && !ctx.states.contains(&didx)
            {
                return Err(Error::IllegalDependency {
                    name: v.name.clone(),
                    dependency: d.clone(),
                    reason: "outputs and state derivatives may only depend on inputs, \
                             continuous-time states and the independent variable",
                });
            }
        }
    }
    Ok(ctx)
}

fn validate_kind(v: &VarSpec) -> Result<(), Error> {
    let bt = v.ty.base_type();
    if v.variability == Variability::Continuous && !matches!(v.ty, VarType::Real { .. }) {
        return Err(Error::ContinuousNonReal {
            name: v.name.clone(),
            base_type: bt,
        });
    }
    let allowed = allowed_initials(v.causality, v.variability).ok_or_else(|| {
        Error::IllegalCausalityVariability {
            name: v.name.clone(),
            causality: v.causality,
            variability: v.variability,
        }
    })?;
    let initial_ok = match v.initial {
        None => true,
        Some(i) => allowed.contains(&i),
    };
    if !initial_ok {
        return Err(Error::IllegalInitial {
            name: v.name.clone(),
            causality: v.causality,
            variability: v.variability,
            initial: v.initial,
        });
    }
    let has_start = v.ty.has_start();
    match (v.causality, v.effective_initial()) {
        (Causality::Input, _) if !has_start => Err(Error::MissingStart {
            name: v.name.clone(),
            reason: "causality=input",
        }),
        (Causality::Independent, _) if has_start => Err(Error::UnexpectedStart {
            name: v.name.clone(),
            reason: "causality=independent",
        }),
        (_, Some(Initial::Exact | Initial::Approx)) if !has_start => Err(Error::MissingStart {
            name: v.name.clone(),
            reason: "initial is exact or approx",
        }),
        (_, Some(Initial::Calculated)) if has_start => Err(Error::UnexpectedStart {
            name: v.name.clone(),
            reason: "initial=calculated",
        }),
        _ => Ok(()),
    }
}

fn validate_values(v: &VarSpec, units: &HashSet<&str>) -> Result<(), Error> {
    let bounds = |reason: String| Error::InvalidBounds {
        name: v.name.clone(),
        reason,
    };
    match &v.ty {
        VarType::Real {
            start,
            unit,
            min,
            max,
            nominal,
            ..
        } => {
            for (what, x) in [
                ("start", start),
                ("min", min),
                ("max", max),
                ("nominal", nominal),
            ] {
                finite(|| format!("variable `{}`: {what}", v.name), *x)?;
            }
            if let (Some(lo), Some(hi)) = (min, max) {
                if lo > hi {
                    return Err(bounds(format!("min {lo} > max {hi}")));
                }
            }
            if let Some(s) = start {
                if min.is_some_and(|lo| *s < lo) || max.is_some_and(|hi| *s > hi) {
                    return Err(bounds(format!("start {s} outside [min, max]")));
                }
            }
            if let Some(n) = nominal {
                if *n <= 0.0 {
                    return Err(bounds(format!("nominal {n} must be > 0")));
                }
            }
            if let Some(u) = unit {
                if !units.contains(u.as_str()) {
                    return Err(Error::UndeclaredUnit {
                        name: v.name.clone(),
                        unit: u.clone(),
                    });
                }
            }
        }
        VarType::Integer { start, min, max } => {
            if let (Some(lo), Some(hi)) = (min, max) {
                if lo > hi {
                    return Err(bounds(format!("min {lo} > max {hi}")));
                }
            }
            if let Some(s) = start {
                if min.is_some_and(|lo| *s < lo) || max.is_some_and(|hi| *s > hi) {
                    return Err(bounds(format!("start {s} outside [min, max]")));
                }
            }
        }
        VarType::Boolean { .. } | VarType::String { .. } => {}
    }
    Ok(())
}

fn scalar_variable(v: &VarSpec, ctx: &Ctx<'_>) -> ScalarVariable {
    let ty = match &v.ty {
        VarType::Real {
            start,
            unit,
            min,
            max,
            nominal,
            derivative_of,
        } => ScalarType::Real(RealVar {
            unit: unit.clone(),
            min: *min,
            max: *max,
            nominal: *nominal,
            start: *start,
            derivative: derivative_of.map(|vr| ctx.real_vr_index[&vr]),
            ..RealVar::default()
        }),
        VarType::Integer { start, min, max } => ScalarType::Integer(IntegerVar {
            min: *min,
            max: *max,
            start: *start,
            ..IntegerVar::default()
        }),
        VarType::Boolean { start } => ScalarType::Boolean(BooleanVar {
            declared_type: None,
            start: *start,
        }),
        VarType::String { start } => ScalarType::String(StringVar {
            declared_type: None,
            start: start.clone(),
        }),
    };
    ScalarVariable {
        name: v.name.clone(),
        value_reference: v.value_reference,
        description: opt(&v.description),
        causality: v.causality,
        variability: v.variability,
        initial: v.initial,
        can_handle_multiple_set_per_time_instant: None,
        ty,
    }
}

fn dep_indices(v: &VarSpec, ctx: &Ctx<'_>) -> Option<Vec<u32>> {
    v.dependencies.as_ref().map(|deps| {
        let set: BTreeSet<u32> = deps.iter().map(|d| ctx.index[d.as_str()]).collect();
        set.into_iter().collect()
    })
}

fn model_structure(vars: &[VarSpec], ctx: &Ctx<'_>) -> ModelStructure {
    let mut ms = ModelStructure::default();
    let is_derivative = |v: &VarSpec| {
        matches!(
            v.ty,
            VarType::Real {
                derivative_of: Some(_),
                ..
            }
        )
    };
    // Known during Initialization Mode.
    let init_known = |v: &VarSpec| {
        matches!(v.causality, Causality::Input | Causality::Independent)
            || (v.variability != Variability::Constant
                && v.effective_initial() == Some(Initial::Exact))
    };
    let unknown_initial = |v: &VarSpec| {
        matches!(
            v.effective_initial(),
            Some(Initial::Approx | Initial::Calculated)
        )
    };

    for (i, v) in vars.iter().enumerate() {
        let index = i as u32 + 1;
        if v.causality == Causality::Output {
            ms.outputs.push(Unknown {
                index,
                dependencies: dep_indices(v, ctx),
                dependencies_kind: None,
            });
        }
        if is_derivative(v) {
            ms.derivatives.push(Unknown {
                index,
                dependencies: dep_indices(v, ctx),
                dependencies_kind: None,
            });
        }
        let initial_unknown = (v.causality == Causality::Output && unknown_initial(v))
            || v.causality == Causality::CalculatedParameter
            || ((ctx.states.contains(&index) || is_derivative(v)) && unknown_initial(v));
        if initial_unknown {
            let dependencies = dep_indices(v, ctx)
                .filter(|deps| deps.iter().all(|&d| init_known(&vars[d as usize - 1])));
            ms.initial_unknowns.push(Unknown {
                index,
                dependencies,
                dependencies_kind: None,
            });
        }
    }
    ms
}
