//! FMI 3.0 `modelDescription.xml` from the same variable table.
//!
//! The FMI 2.0 table lists one row per scalar; FMI 3.0 has array variables. [`Fmi3Layout`]
//! groups the rows into FMI 3.0 variables:
//!
//! * consecutive rows named `base[1]` … `base[n]` (or `base[1,1]` … `base[n,m]`, row-major)
//!   with the same base type, causality, variability, initial, unit and nominal, all
//!   derivatives or none, become one array variable `base` with `<Dimension start="n"/>`
//!   (and `m`); any other row is a scalar variable of its own name;
//! * value references are unique across types in FMI 3.0: the independent variable `time`
//!   (which FMI 3.0 requires and the FMI 2.0 tables leave implicit) is 0, the variables
//!   follow in table order from 1;
//! * an array's elements are its rows in row-major order, so `fmi3GetFloat64` of an array
//!   returns the FMI 2.0 rows' values in that order.
//!
//! [`fmi3_xml`] writes the description from the table's validated FMI 2.0
//! [`ModelDescription`] (so the two versions cannot disagree on a type, a start value or a
//! dependency) and the layout; `instantiationToken` is the FMI 2.0 GUID, which is a hash of
//! the same table.

use quick_xml::events::{BytesDecl, Event};
use quick_xml::Writer;

use crate::error::Error;
use crate::model::{
    ModelDescription, RealVar, ScalarType, ScalarVariable, SimpleTypeKind, Unknown,
};
use crate::table::{BaseType, Causality, VarSpec, VarType};
use crate::write::{
    format_f64, write_default_experiment, write_log_categories, write_units, Out, Tag,
};

/// One FMI 3.0 variable: a scalar (`dims` empty, one row) or an array of table rows.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Fmi3Var {
    pub name: String,
    pub value_reference: u32,
    pub base: BaseType,
    /// Table rows of the elements, row-major.
    pub rows: Vec<usize>,
    /// Array dimensions (empty for a scalar).
    pub dims: Vec<usize>,
}

/// The FMI 3.0 variables of a table (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Fmi3Layout {
    /// In value-reference order: `vars[k].value_reference == k + 1`.
    pub vars: Vec<Fmi3Var>,
    /// For each table row: index into `vars`.
    pub var_of_row: Vec<usize>,
}

/// Value reference of the independent variable `time`.
pub const TIME_VR: u32 = 0;

/// Splits `name[i]` / `name[i,j]` (and `der(name[i])`) into the base name (`name`,
/// `der(name)`) and the 1-based indices.
fn split_index(name: &str) -> Option<(String, Vec<usize>)> {
    if let Some(inner) = name.strip_prefix("der(").and_then(|n| n.strip_suffix(')')) {
        let (b, idx) = split_index(inner)?;
        return Some((format!("der({b})"), idx));
    }
    let open = name.find('[')?;
    let inner = name[open + 1..].strip_suffix(']')?;
    let idx: Option<Vec<usize>> = inner.split(',').map(|p| p.trim().parse().ok()).collect();
    let idx = idx?;
    (!idx.is_empty() && idx.len() <= 2 && idx.iter().all(|&i| i >= 1))
        .then(|| (name[..open].to_owned(), idx))
}

/// What must be equal for two rows to be elements of one array.
fn element_key(v: &VarSpec) -> (BaseType, Causality, String, String, String, String, bool) {
    let (unit, nominal, derivative) = match &v.ty {
        VarType::Real {
            unit,
            nominal,
            derivative_of,
            ..
        } => (
            unit.clone().unwrap_or_default(),
            nominal.map(f64::to_bits).unwrap_or(0).to_string(),
            derivative_of.is_some(),
        ),
        _ => (String::new(), String::new(), false),
    };
    (
        v.ty.base_type(),
        v.causality,
        v.variability.as_str().to_owned(),
        v.initial.map_or("", |i| i.as_str()).to_owned(),
        unit,
        nominal,
        derivative,
    )
}

/// The dimensions of an index run if it is the complete row-major index set, else `None`.
fn dims_of(indices: &[Vec<usize>]) -> Option<Vec<usize>> {
    let rank = indices[0].len();
    if indices.iter().any(|i| i.len() != rank) {
        return None;
    }
    let dims: Vec<usize> = (0..rank)
        .map(|d| indices.iter().map(|i| i[d]).max().unwrap_or(0))
        .collect();
    if dims.iter().product::<usize>() != indices.len() {
        return None;
    }
    for (k, idx) in indices.iter().enumerate() {
        // Row-major position of the 1-based index.
        let pos = idx
            .iter()
            .zip(&dims)
            .fold(0, |acc, (&i, &n)| acc * n + (i - 1));
        if pos != k {
            return None;
        }
    }
    Some(dims)
}

impl Fmi3Layout {
    /// Groups `specs` into FMI 3.0 variables.
    pub fn from_specs(specs: &[VarSpec]) -> Fmi3Layout {
        let mut vars: Vec<Fmi3Var> = Vec::new();
        let mut var_of_row = vec![0; specs.len()];
        let mut r = 0;
        while r < specs.len() {
            let mut end = r + 1;
            if let Some((base, _)) = split_index(&specs[r].name).as_ref() {
                let key = element_key(&specs[r]);
                while end < specs.len()
                    && split_index(&specs[end].name).is_some_and(|(b, _)| b == *base)
                    && element_key(&specs[end]) == key
                {
                    end += 1;
                }
                let indices: Vec<Vec<usize>> = specs[r..end]
                    .iter()
                    .map(|s| split_index(&s.name).expect("checked").1)
                    .collect();
                // Every row of that base name is in the run (else the names stay scalar).
                let all = specs
                    .iter()
                    .filter(|s| split_index(&s.name).is_some_and(|(b, _)| b == *base))
                    .count()
                    == end - r;
                if let Some(dims) = dims_of(&indices).filter(|_| all) {
                    let k = vars.len();
                    vars.push(Fmi3Var {
                        name: base.clone(),
                        value_reference: k as u32 + 1,
                        base: specs[r].ty.base_type(),
                        rows: (r..end).collect(),
                        dims,
                    });
                    var_of_row[r..end].iter_mut().for_each(|v| *v = k);
                    r = end;
                    continue;
                }
                end = r + 1;
            }
            let k = vars.len();
            vars.push(Fmi3Var {
                name: specs[r].name.clone(),
                value_reference: k as u32 + 1,
                base: specs[r].ty.base_type(),
                rows: vec![r],
                dims: Vec::new(),
            });
            var_of_row[r] = k;
            r = end;
        }
        Fmi3Layout { vars, var_of_row }
    }

    /// The variable of FMI 3.0 value reference `vr` (`None` for `time` and unknown ones).
    pub fn var(&self, vr: u32) -> Option<&Fmi3Var> {
        let k = (vr as usize).checked_sub(1)?;
        self.vars.get(k)
    }

    /// The FMI 3.0 value reference of table row `row`'s variable.
    pub fn vr_of_row(&self, row: usize) -> u32 {
        self.vars[self.var_of_row[row]].value_reference
    }
}

/// The description of an array: what its elements' descriptions have in common (cut at a
/// word boundary, without a trailing "component" or punctuation).
fn array_description(elements: &[&str]) -> String {
    let first = elements[0];
    if elements.iter().all(|e| *e == first) {
        return first.to_owned();
    }
    let mut n = first.len();
    for e in &elements[1..] {
        n = n.min(
            first
                .char_indices()
                .zip(e.chars())
                .take_while(|((_, a), b)| a == b)
                .map(|((i, a), _)| i + a.len_utf8())
                .last()
                .unwrap_or(0),
        );
    }
    let mut s = &first[..n];
    if !first[n..].starts_with(' ') {
        s = s.rfind(' ').map_or("", |i| &s[..i]);
    }
    let mut s = s.trim_end();
    loop {
        let t = s
            .trim_end_matches([',', ';', ':', ' '])
            .trim_end_matches(" component");
        if t == s {
            break;
        }
        s = t;
    }
    let dims = elements.len();
    if s.is_empty() {
        format!("{dims} elements")
    } else {
        format!("{s} ({dims} elements)")
    }
}

fn list_f64(values: &[f64], context: &str) -> Result<String, Error> {
    values
        .iter()
        .map(|&x| {
            format_f64(x).ok_or_else(|| Error::NonFinite {
                context: context.to_owned(),
                value: x,
            })
        })
        .collect::<Result<Vec<_>, _>>()
        .map(|v| v.join(" "))
}

/// The FMI 3.0 element name of a base type.
fn element_name(b: BaseType) -> &'static str {
    match b {
        BaseType::Real => "Float64",
        BaseType::Integer => "Int32",
        BaseType::Boolean => "Boolean",
        BaseType::String => "String",
    }
}

/// Writes the FMI 3.0 `modelDescription.xml` of `md` (the table's FMI 2.0 description) with
/// the variables of `layout`. `instantiationToken` is `md.guid`.
pub fn fmi3_xml(md: &ModelDescription, layout: &Fmi3Layout) -> Result<String, Error> {
    let mut out = Out {
        w: Writer::new_with_indent(Vec::new(), b' ', 2),
    };
    out.w
        .write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
    let mut root = Tag::new("fmiModelDescription");
    root.s("fmiVersion", "3.0")?
        .s("modelName", &md.model_name)?
        .s("instantiationToken", &md.guid)?
        .os("description", &md.description)?
        .os("author", &md.author)?
        .os("version", &md.version)?
        .os("copyright", &md.copyright)?
        .os("license", &md.license)?
        .os("generationTool", &md.generation_tool)?
        .os("generationDateAndTime", &md.generation_date_and_time)?
        .enum_attr(
            "variableNamingConvention",
            md.variable_naming_convention.as_str(),
        );
    out.start(root)?;

    if let Some(me) = &md.model_exchange {
        let mut t = Tag::new("ModelExchange");
        t.s("modelIdentifier", &me.model_identifier)?
            .b("needsExecutionTool", me.needs_execution_tool)
            .b(
                "canBeInstantiatedOnlyOncePerProcess",
                me.can_be_instantiated_only_once_per_process,
            )
            .b("canGetAndSetFMUState", me.can_get_and_set_fmu_state)
            .b("canSerializeFMUState", me.can_serialize_fmu_state)
            .b(
                "providesDirectionalDerivatives",
                me.provides_directional_derivative,
            )
            .b(
                "needsCompletedIntegratorStep",
                !me.completed_integrator_step_not_needed,
            );
        out.empty(t)?;
    }
    if let Some(cs) = &md.co_simulation {
        let mut t = Tag::new("CoSimulation");
        t.s("modelIdentifier", &cs.model_identifier)?
            .b("needsExecutionTool", cs.needs_execution_tool)
            .b(
                "canBeInstantiatedOnlyOncePerProcess",
                cs.can_be_instantiated_only_once_per_process,
            )
            .b("canGetAndSetFMUState", cs.can_get_and_set_fmu_state)
            .b("canSerializeFMUState", cs.can_serialize_fmu_state)
            .b(
                "providesDirectionalDerivatives",
                cs.provides_directional_derivative,
            )
            .b(
                "canHandleVariableCommunicationStepSize",
                cs.can_handle_variable_communication_step_size,
            )
            .u("maxOutputDerivativeOrder", cs.max_output_derivative_order)
            .b("providesIntermediateUpdate", false)
            .b("hasEventMode", false);
        out.empty(t)?;
    }

    write_units(&mut out, &md.unit_definitions)?;

    let generated = generated_types(md, layout);
    if !md.type_definitions.is_empty() || !generated.is_empty() {
        out.open("TypeDefinitions")?;
        for (name, r) in &generated {
            let mut t = Tag::new("Float64Type");
            t.s("name", name)?
                .os("quantity", &r.quantity)?
                .os("unit", &r.unit)?
                .os("displayUnit", &r.display_unit)?
                .ob("relativeQuantity", r.relative_quantity)
                .ob("unbounded", r.unbounded)
                .of("nominal", r.nominal)?;
            out.empty(t)?;
        }
        for st in &md.type_definitions {
            let t = match &st.kind {
                SimpleTypeKind::Real(r) => {
                    let mut t = Tag::new("Float64Type");
                    t.s("name", &st.name)?
                        .os("description", &st.description)?
                        .os("quantity", &r.quantity)?
                        .os("unit", &r.unit)?
                        .os("displayUnit", &r.display_unit)?
                        .ob("relativeQuantity", r.relative_quantity)
                        .ob("unbounded", r.unbounded)
                        .of("min", r.min)?
                        .of("max", r.max)?
                        .of("nominal", r.nominal)?;
                    t
                }
                SimpleTypeKind::Integer(i) => {
                    let mut t = Tag::new("Int32Type");
                    t.s("name", &st.name)?
                        .os("description", &st.description)?
                        .os("quantity", &i.quantity)?
                        .oi("min", i.min)
                        .oi("max", i.max);
                    t
                }
                SimpleTypeKind::Boolean(_) => {
                    let mut t = Tag::new("BooleanType");
                    t.s("name", &st.name)?.os("description", &st.description)?;
                    t
                }
                SimpleTypeKind::String(_) => {
                    let mut t = Tag::new("StringType");
                    t.s("name", &st.name)?.os("description", &st.description)?;
                    t
                }
            };
            out.empty(t)?;
        }
        out.end("TypeDefinitions")?;
    }

    write_log_categories(&mut out, &md.log_categories)?;
    write_default_experiment(&mut out, &md.default_experiment)?;

    out.open("ModelVariables")?;
    {
        let mut t = Tag::new("Float64");
        t.s("name", "time")?
            .u("valueReference", TIME_VR)
            .s("description", "Simulation time")?
            .enum_attr("causality", "independent")
            .enum_attr("variability", "continuous");
        out.empty(t)?;
    }
    for v in &layout.vars {
        write_variable(&mut out, md, layout, &generated, v)?;
    }
    out.end("ModelVariables")?;

    // ModelStructure: the FMI 2.0 lists mapped to variables (an array once, its
    // dependencies the union of its elements').
    let ms = &md.model_structure;
    let mapped = |list: &[Unknown]| -> Vec<(u32, Option<Vec<u32>>)> {
        let mut res: Vec<(u32, Option<Vec<u32>>)> = Vec::new();
        for u in list {
            let vr = layout.vr_of_row(u.index as usize - 1);
            let deps = u.dependencies.as_ref().map(|d| {
                let mut v: Vec<u32> = d
                    .iter()
                    .map(|&i| layout.vr_of_row(i as usize - 1))
                    .collect();
                v.sort_unstable();
                v.dedup();
                v
            });
            match res.iter_mut().find(|(r, _)| *r == vr) {
                Some((_, acc)) => {
                    *acc = match (acc.take(), deps) {
                        (Some(mut a), Some(b)) => {
                            a.extend(b);
                            a.sort_unstable();
                            a.dedup();
                            Some(a)
                        }
                        _ => None,
                    }
                }
                None => res.push((vr, deps)),
            }
        }
        res
    };
    let sections = [
        ("Output", mapped(&ms.outputs)),
        ("ContinuousStateDerivative", mapped(&ms.derivatives)),
        ("InitialUnknown", mapped(&ms.initial_unknowns)),
    ];
    if sections.iter().all(|(_, l)| l.is_empty()) {
        out.empty(Tag::new("ModelStructure"))?;
    } else {
        out.open("ModelStructure")?;
        for (name, list) in &sections {
            for (vr, deps) in list {
                let mut t = Tag::new(name);
                t.u("valueReference", *vr);
                if let Some(d) = deps {
                    let s: Vec<String> = d.iter().map(u32::to_string).collect();
                    t.raw("dependencies", s.join(" "));
                }
                out.empty(t)?;
            }
        }
        out.end("ModelStructure")?;
    }
    out.end("fmiModelDescription")?;
    let mut s = String::from_utf8(out.w.into_inner())
        .expect("the writer only emits UTF-8 (all inputs are &str)");
    s.push('\n');
    Ok(s)
}

fn write_variable(
    out: &mut Out,
    md: &ModelDescription,
    layout: &Fmi3Layout,
    generated: &[(String, RealVar)],
    v: &Fmi3Var,
) -> Result<(), Error> {
    let elems: Vec<&ScalarVariable> = v.rows.iter().map(|&r| &md.model_variables[r]).collect();
    let first = elems[0];
    let descriptions: Vec<&str> = elems
        .iter()
        .map(|e| e.description.as_deref().unwrap_or(""))
        .collect();
    let description = if v.dims.is_empty() {
        first.description.clone()
    } else {
        Some(array_description(&descriptions)).filter(|d| !d.is_empty())
    };
    let context = || format!("variable {}", v.name);
    let mut t = Tag::new(element_name(v.base));
    t.s("name", &v.name)?
        .u("valueReference", v.value_reference)
        .os("description", &description)?
        .enum_attr("causality", first.causality.as_str())
        .enum_attr("variability", first.variability.as_str());
    if let Some(i) = first.initial {
        t.enum_attr("initial", i.as_str());
    }
    let mut string_starts: Vec<String> = Vec::new();
    match &first.ty {
        ScalarType::Real(r) => {
            // Unit, quantity and nominal through the variable's type (see `generated_types`).
            let declared = r.declared_type.clone().or_else(|| {
                let key = type_key(r);
                generated
                    .iter()
                    .find(|(_, g)| type_key(g) == key)
                    .map(|(n, _)| n.clone())
            });
            t.os("declaredType", &declared)?;
            // Bounds of an array: the loosest of its elements' (none if one has none).
            let bound = |f: fn(&ScalarVariable) -> Option<f64>, pick: fn(f64, f64) -> f64| {
                elems
                    .iter()
                    .map(|e| f(e))
                    .try_fold(None::<f64>, |acc, x| {
                        x.map(|x| Some(acc.map_or(x, |a| pick(a, x))))
                    })
                    .flatten()
            };
            t.of("min", bound(|e| real_of(e).min, f64::min))?
                .of("max", bound(|e| real_of(e).max, f64::max))?;
            let starts: Option<Vec<f64>> = elems.iter().map(|e| real_of(e).start).collect();
            if let Some(s) = starts {
                t.raw("start", list_f64(&s, &context())?);
            }
            if let Some(d) = r.derivative {
                // Element k of the derivative is the derivative of element k of the state.
                let state = &layout.vars[layout.var_of_row[d as usize - 1]];
                let of: Vec<usize> = elems
                    .iter()
                    .map(|e| real_of(e).derivative.map_or(usize::MAX, |i| i as usize - 1))
                    .collect();
                if of != state.rows {
                    return Err(Error::Fmi3Layout {
                        name: v.name.clone(),
                        reason: format!(
                            "its elements are not the derivatives of {}'s elements in order",
                            state.name
                        ),
                    });
                }
                t.u("derivative", state.value_reference);
            }
            t.ob("reinit", r.reinit);
        }
        ScalarType::Integer(i) => {
            t.os("declaredType", &i.declared_type)?
                .os("quantity", &i.quantity)?
                .oi("min", i.min)
                .oi("max", i.max);
            let starts: Option<Vec<String>> = elems
                .iter()
                .map(|e| match &e.ty {
                    ScalarType::Integer(i) => i.start.map(|s| s.to_string()),
                    _ => None,
                })
                .collect();
            if let Some(s) = starts {
                t.raw("start", s.join(" "));
            }
        }
        ScalarType::Boolean(b) => {
            t.os("declaredType", &b.declared_type)?;
            let starts: Option<Vec<String>> = elems
                .iter()
                .map(|e| match &e.ty {
                    ScalarType::Boolean(b) => b.start.map(|s| s.to_string()),
                    _ => None,
                })
                .collect();
            if let Some(s) = starts {
                t.raw("start", s.join(" "));
            }
        }
        ScalarType::String(s) => {
            t.os("declaredType", &s.declared_type)?;
            string_starts = elems
                .iter()
                .filter_map(|e| match &e.ty {
                    ScalarType::String(s) => s.start.clone(),
                    _ => None,
                })
                .collect();
        }
    }
    if v.dims.is_empty() && string_starts.is_empty() {
        return out.empty(t);
    }
    out.start(t)?;
    for d in &v.dims {
        let mut t = Tag::new("Dimension");
        t.u("start", *d as u32);
        out.empty(t)?;
    }
    for s in &string_starts {
        let mut t = Tag::new("Start");
        t.s("value", s)?;
        out.empty(t)?;
    }
    out.end(element_name(v.base))
}

/// The attributes of a Float64 variable that its FMI 3.0 type carries.
fn type_key(r: &RealVar) -> RealVar {
    RealVar {
        quantity: r.quantity.clone(),
        unit: r.unit.clone(),
        display_unit: r.display_unit.clone(),
        relative_quantity: r.relative_quantity,
        unbounded: r.unbounded,
        nominal: r.nominal,
        ..RealVar::default()
    }
}

/// One `Float64Type` per distinct unit/quantity/nominal of the Float64 variables without a
/// declared type, named after the unit (and the nominal): the variables refer to it with
/// `declaredType`. The standard also allows these attributes on the variable itself; through
/// a type the description also reads in importers whose schema is strict about the
/// variable's attributes (the `fmi` crate's `fmi-schema` 0.8 rejects `unit` there).
fn generated_types(md: &ModelDescription, layout: &Fmi3Layout) -> Vec<(String, RealVar)> {
    let mut out: Vec<(String, RealVar)> = Vec::new();
    for v in &layout.vars {
        let ScalarType::Real(r) = &md.model_variables[v.rows[0]].ty else {
            continue;
        };
        let key = type_key(r);
        if r.declared_type.is_some() || key == RealVar::default() {
            continue;
        }
        if out.iter().any(|(_, g)| *g == key) {
            continue;
        }
        let mut name = key
            .unit
            .clone()
            .or_else(|| key.quantity.clone())
            .unwrap_or_else(|| "Float64".into());
        if let Some(n) = key.nominal {
            name = format!("{name}, nominal {}", format_f64(n).unwrap_or_default());
        }
        while out.iter().any(|(n, _)| *n == name)
            || md.type_definitions.iter().any(|t| t.name == name)
        {
            name.push('\'');
        }
        out.push((name, key));
    }
    out
}

fn real_of(e: &ScalarVariable) -> &RealVar {
    match &e.ty {
        ScalarType::Real(r) => r,
        _ => unreachable!("one base type per variable"),
    }
}

/// The FMI 3.0 variables as a self-contained HTML page (the FMI 3.0 FMU's
/// `documentation/index.html`): one row per FMI 3.0 variable with its value reference, type,
/// dimensions, causality, variability, initial, start (all elements), unit and description,
/// the independent variable first.
pub fn documentation_html(title: &str, specs: &[VarSpec], layout: &Fmi3Layout) -> String {
    use crate::documentation::{escape_html, page_head};
    use std::fmt::Write as _;
    let mut h = page_head(title);
    h.push_str(
        "<p>FMI 3.0 value references are unique across types; an array's elements are in \
         row-major order (<code>nValues</code> counts elements).</p>\n<table>\n<thead>\n\
         <tr><th>Name</th><th>Value reference</th><th>Type</th><th>Dimensions</th>\
         <th>Causality</th><th>Variability</th><th>Initial</th><th>Start</th><th>Unit</th>\
         <th>Description</th></tr>\n</thead>\n<tbody>\n",
    );
    let _ = writeln!(
        h,
        "<tr><td><code>time</code></td><td class=\"num\">{TIME_VR}</td><td>Float64</td>\
         <td></td><td>independent</td><td>continuous</td><td></td><td></td><td>s</td>\
         <td>Simulation time</td></tr>"
    );
    for v in &layout.vars {
        let first = &specs[v.rows[0]];
        let initial = match (first.initial, first.effective_initial()) {
            (Some(i), _) => i.as_str().to_owned(),
            (None, Some(i)) => format!("{i} (default)"),
            (None, None) => String::new(),
        };
        let starts: Vec<String> = v
            .rows
            .iter()
            .filter_map(|&r| match &specs[r].ty {
                VarType::Real { start, .. } => start.and_then(format_f64),
                VarType::Integer { start, .. } => start.map(|s| s.to_string()),
                VarType::Boolean { start } => start.map(|s| s.to_string()),
                VarType::String { start } => start.as_ref().map(|s| format!("\"{s}\"")),
            })
            .collect();
        let unit = match &first.ty {
            VarType::Real { unit, .. } => unit.clone().unwrap_or_default(),
            _ => String::new(),
        };
        let description = if v.dims.is_empty() {
            first.description.clone()
        } else {
            let d: Vec<&str> = v
                .rows
                .iter()
                .map(|&r| specs[r].description.as_str())
                .collect();
            array_description(&d)
        };
        let dims: Vec<String> = v.dims.iter().map(usize::to_string).collect();
        let _ = writeln!(
            h,
            "<tr><td><code>{}</code></td><td class=\"num\">{}</td><td>{}</td><td>{}</td>\
             <td>{}</td><td>{}</td><td>{}</td><td class=\"num\">{}</td><td>{}</td><td>{}</td></tr>",
            escape_html(&v.name),
            v.value_reference,
            element_name(v.base),
            dims.join(" × "),
            first.causality,
            first.variability,
            escape_html(&initial),
            escape_html(&starts.join(" ")),
            escape_html(&unit),
            escape_html(&description),
        );
    }
    h.push_str("</tbody>\n</table>\n</body>\n</html>\n");
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::{Causality, Variability};
    use crate::{BaseUnit, FmuMeta, Unit};

    fn real(name: &str, vr: u32, causality: Causality, deriv: Option<u32>) -> VarSpec {
        VarSpec {
            name: name.into(),
            value_reference: vr,
            causality,
            variability: Variability::Continuous,
            initial: None,
            ty: VarType::Real {
                start: None,
                unit: Some("m".into()),
                min: None,
                max: None,
                nominal: None,
                derivative_of: deriv,
            },
            description: format!("{name} component"),
            dependencies: (causality == Causality::Output).then(Vec::new),
        }
    }

    #[test]
    fn groups_complete_row_major_runs_into_arrays() {
        let specs = vec![
            real("a[1]", 0, Causality::Output, None),
            real("a[2]", 1, Causality::Output, None),
            real("b[1,1]", 2, Causality::Output, None),
            real("b[1,2]", 3, Causality::Output, None),
            real("b[2,1]", 4, Causality::Output, None),
            real("b[2,2]", 5, Causality::Output, None),
            real("c[2]", 6, Causality::Output, None), // not starting at 1: scalar
            real("d", 7, Causality::Output, None),
        ];
        let l = Fmi3Layout::from_specs(&specs);
        let names: Vec<(&str, &[usize])> = l
            .vars
            .iter()
            .map(|v| (v.name.as_str(), v.dims.as_slice()))
            .collect();
        assert_eq!(
            names,
            vec![
                ("a", &[2][..]),
                ("b", &[2, 2][..]),
                ("c[2]", &[][..]),
                ("d", &[][..])
            ]
        );
        assert_eq!(l.vars[1].rows, vec![2, 3, 4, 5]);
        assert_eq!(l.var(2).unwrap().name, "b");
        assert!(l.var(TIME_VR).is_none());
        assert!(l.var(5).is_none());
        assert_eq!(l.vr_of_row(7), 4);
    }

    #[test]
    fn out_of_order_or_mixed_runs_stay_scalars() {
        let mut specs = vec![
            real("a[2]", 0, Causality::Output, None),
            real("a[1]", 1, Causality::Output, None),
        ];
        assert_eq!(Fmi3Layout::from_specs(&specs).vars.len(), 2);
        specs[0].name = "a[1]".into();
        specs[1].name = "a[2]".into();
        specs[1].causality = Causality::Local;
        let l = Fmi3Layout::from_specs(&specs);
        assert_eq!(l.vars.len(), 2);
        assert_eq!(l.vars[0].name, "a[1]");
    }

    #[test]
    fn writes_arrays_states_and_structure() {
        let mut meta = FmuMeta::new("Demo", "demo");
        meta.unit_definitions.push(Unit::new(
            "m",
            BaseUnit {
                m: 1,
                ..BaseUnit::default()
            },
        ));
        let mut specs = vec![
            real("x[1]", 0, Causality::Local, None),
            real("x[2]", 1, Causality::Local, None),
            real("der(x[1])", 2, Causality::Local, Some(0)),
            real("der(x[2])", 3, Causality::Local, Some(1)),
            real("y", 4, Causality::Output, None),
        ];
        for s in &mut specs[..2] {
            s.initial = Some(crate::table::Initial::Exact);
            s.ty = VarType::Real {
                start: Some(0.5),
                unit: Some("m".into()),
                min: None,
                max: None,
                nominal: None,
                derivative_of: None,
            };
        }
        specs[4].dependencies = Some(vec!["x[2]".into()]);
        let md = ModelDescription::from_table(&meta, &specs).unwrap();
        let l = Fmi3Layout::from_specs(&specs);
        let xml = fmi3_xml(&md, &l).unwrap();
        assert!(xml.contains(r#"fmiVersion="3.0""#), "{xml}");
        assert!(xml.contains(&format!(r#"instantiationToken="{}""#, md.guid)));
        assert!(xml.contains(r#"<Float64 name="time" valueReference="0""#));
        assert!(xml.contains(r#"name="x" valueReference="1""#), "{xml}");
        assert!(xml.contains(r#"start="0.5 0.5""#), "{xml}");
        assert!(xml.contains(r#"<Float64Type name="m" unit="m"/>"#), "{xml}");
        assert!(xml.contains(r#"declaredType="m""#), "{xml}");
        assert!(!xml.contains(r#" unit="m" start"#), "{xml}");
        assert!(xml.contains(r#"<Dimension start="2"/>"#));
        assert!(xml.contains(r#"name="der(x)" valueReference="2""#), "{xml}");
        assert!(xml.contains(r#"derivative="1""#), "{xml}");
        assert!(
            xml.contains(r#"<Output valueReference="3" dependencies="1"/>"#),
            "{xml}"
        );
        assert!(
            xml.contains(r#"<ContinuousStateDerivative valueReference="2""#),
            "{xml}"
        );
    }

    #[test]
    fn documentation_lists_the_fmi3_variables() {
        let specs = vec![
            real("a[1]", 0, Causality::Output, None),
            real("a[2]", 1, Causality::Output, None),
            real("d", 7, Causality::Output, None),
        ];
        let l = Fmi3Layout::from_specs(&specs);
        let html = documentation_html("T", &specs, &l);
        assert!(
            html.contains("<code>time</code></td><td class=\"num\">0</td>"),
            "{html}"
        );
        assert!(
            html.contains("<code>a</code></td><td class=\"num\">1</td><td>Float64</td><td>2</td>"),
            "{html}"
        );
        assert!(
            html.contains("<code>d</code></td><td class=\"num\">2</td>"),
            "{html}"
        );
    }

    #[test]
    fn array_descriptions_keep_the_common_words() {
        assert_eq!(
            array_description(&[
                "Tip position, component x (world frame)",
                "Tip position, component y (world frame)",
                "Tip position, component z (world frame)",
            ]),
            "Tip position (3 elements)"
        );
        assert_eq!(
            array_description(&[
                "Wall contact force magnitude on scope node 1 (1 = handle)",
                "Wall contact force magnitude on scope node 2",
            ]),
            "Wall contact force magnitude on scope node (2 elements)"
        );
    }
}
