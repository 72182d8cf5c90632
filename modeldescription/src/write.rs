//! The `modelDescription.xml` writer.
//!
//! A hand-written quick-xml event writer rather than `serde::Serialize`, because the
//! output has to be exact:
//! * elements **and attributes** in the order of the FMI 2.0 XSD;
//! * `None` attributes omitted, empty `UnitDefinitions`/`TypeDefinitions`/
//!   `LogCategories`/`Outputs`/`Derivatives`/`InitialUnknowns` omitted (the XSD requires
//!   at least one child in each of them), `dependencies=""` kept;
//! * floats in the shortest representation that parses back to the same `f64`
//!   ([`format_f64`]); NaN/infinity are errors;
//! * attribute values escaped such that newlines and tabs survive a round trip.
//!
//! The output is UTF-8, starts with an XML declaration, is indented by two spaces and
//! ends with a newline. It is a pure function of the [`ModelDescription`] value.

use std::borrow::Cow;

use quick_xml::events::attributes::Attribute;
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use quick_xml::name::QName;
use quick_xml::Writer;

use crate::error::Error;
use crate::model::{
    BaseUnit, DefaultExperiment, LogCategory, ModelDescription, RealTypeDef, ScalarType,
    SimpleTypeKind, Unit, Unknown,
};

/// Formats a finite `f64` so that it parses back (Rust `str::parse`, `xs:double`,
/// C `strtod`) to exactly the same value.
///
/// Rule (deterministic on every platform): `0`, and magnitudes in `[1e-2, 1e6)`, use
/// Rust's shortest plain decimal (`{}`: `0.5`, `-3`, `123456.75`); everything else uses
/// Rust's shortest scientific form (`{:e}`: `1e-3`, `2.5e-7`, `1e6`). Negative zero is
/// written `-0`. Returns `None` for NaN and infinities.
pub fn format_f64(x: f64) -> Option<String> {
    if !x.is_finite() {
        return None;
    }
    let a = x.abs();
    Some(if a == 0.0 || (1e-2..1e6).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    })
}

/// Escapes an attribute value for a `"`-quoted attribute. `\n`, `\r` and `\t` become
/// character references so that attribute-value normalisation does not turn them into
/// spaces. Characters XML 1.0 cannot represent are an error.
pub(crate) fn escape_attr(value: &str, context: impl FnOnce() -> String) -> Result<String, Error> {
    let mut out = String::with_capacity(value.len());
    for c in value.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            '\t' => out.push_str("&#9;"),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => {
                return Err(Error::InvalidCharacter {
                    context: context(),
                    code: c as u32,
                })
            }
            c => out.push(c),
        }
    }
    Ok(out)
}

/// An element under construction; attributes are appended in call order.
pub(crate) struct Tag {
    name: &'static str,
    start: BytesStart<'static>,
}

impl Tag {
    pub(crate) fn new(name: &'static str) -> Self {
        Tag {
            name,
            start: BytesStart::new(name),
        }
    }

    pub(crate) fn s(&mut self, key: &'static str, value: &str) -> Result<&mut Self, Error> {
        let escaped = escape_attr(value, || format!("<{}> attribute {key}", self.name))?;
        self.start.push_attribute(Attribute {
            key: QName(key),
            value: Cow::Owned(escaped),
        });
        Ok(self)
    }

    pub(crate) fn os(
        &mut self,
        key: &'static str,
        value: &Option<String>,
    ) -> Result<&mut Self, Error> {
        match value {
            Some(v) => self.s(key, v),
            None => Ok(self),
        }
    }

    pub(crate) fn raw(&mut self, key: &'static str, value: String) -> &mut Self {
        // Only for values that never need escaping (numbers, booleans, enum names).
        self.start.push_attribute(Attribute {
            key: QName(key),
            value: Cow::Owned(value),
        });
        self
    }

    pub(crate) fn b(&mut self, key: &'static str, value: bool) -> &mut Self {
        self.raw(key, value.to_string())
    }

    pub(crate) fn ob(&mut self, key: &'static str, value: Option<bool>) -> &mut Self {
        if let Some(v) = value {
            self.b(key, v);
        }
        self
    }

    pub(crate) fn u(&mut self, key: &'static str, value: u32) -> &mut Self {
        self.raw(key, value.to_string())
    }

    pub(crate) fn ou(&mut self, key: &'static str, value: Option<u32>) -> &mut Self {
        if let Some(v) = value {
            self.u(key, v);
        }
        self
    }

    pub(crate) fn i(&mut self, key: &'static str, value: i32) -> &mut Self {
        self.raw(key, value.to_string())
    }

    pub(crate) fn oi(&mut self, key: &'static str, value: Option<i32>) -> &mut Self {
        if let Some(v) = value {
            self.i(key, v);
        }
        self
    }

    pub(crate) fn f(&mut self, key: &'static str, value: f64) -> Result<&mut Self, Error> {
        let s = format_f64(value).ok_or_else(|| Error::NonFinite {
            context: format!("<{}> attribute {key}", self.name),
            value,
        })?;
        Ok(self.raw(key, s))
    }

    pub(crate) fn of(&mut self, key: &'static str, value: Option<f64>) -> Result<&mut Self, Error> {
        match value {
            Some(v) => self.f(key, v),
            None => Ok(self),
        }
    }

    pub(crate) fn enum_attr(&mut self, key: &'static str, value: &'static str) -> &mut Self {
        self.raw(key, value.to_owned())
    }
}

pub(crate) struct Out {
    pub(crate) w: Writer<Vec<u8>>,
}

impl Out {
    pub(crate) fn empty(&mut self, tag: Tag) -> Result<(), Error> {
        self.w.write_event(Event::Empty(tag.start))?;
        Ok(())
    }

    pub(crate) fn start(&mut self, tag: Tag) -> Result<(), Error> {
        self.w.write_event(Event::Start(tag.start))?;
        Ok(())
    }

    pub(crate) fn open(&mut self, name: &'static str) -> Result<(), Error> {
        self.start(Tag::new(name))
    }

    pub(crate) fn end(&mut self, name: &'static str) -> Result<(), Error> {
        self.w.write_event(Event::End(BytesEnd::new(name)))?;
        Ok(())
    }
}

fn real_attributes(t: &mut Tag, r: &RealTypeDef) -> Result<(), Error> {
    // fmi2RealAttributes, XSD order.
    t.os("quantity", &r.quantity)?
        .os("unit", &r.unit)?
        .os("displayUnit", &r.display_unit)?
        .ob("relativeQuantity", r.relative_quantity)
        .of("min", r.min)?
        .of("max", r.max)?
        .of("nominal", r.nominal)?
        .ob("unbounded", r.unbounded);
    Ok(())
}

pub(crate) fn base_unit(t: &mut Tag, b: &BaseUnit) -> Result<(), Error> {
    for (key, e) in [
        ("kg", b.kg),
        ("m", b.m),
        ("s", b.s),
        ("A", b.a),
        ("K", b.k),
        ("mol", b.mol),
        ("cd", b.cd),
        ("rad", b.rad),
    ] {
        if e != 0 {
            t.i(key, e);
        }
    }
    if b.factor != 1.0 {
        t.f("factor", b.factor)?;
    }
    if b.offset != 0.0 {
        t.f("offset", b.offset)?;
    }
    Ok(())
}

/// `<UnitDefinitions>` (omitted when empty; FMI 2.0 and 3.0 write it alike).
pub(crate) fn write_units(out: &mut Out, units: &[Unit]) -> Result<(), Error> {
    if units.is_empty() {
        return Ok(());
    }
    out.open("UnitDefinitions")?;
    for u in units {
        let mut t = Tag::new("Unit");
        t.s("name", &u.name)?;
        if u.base_unit.is_none() && u.display_units.is_empty() {
            out.empty(t)?;
            continue;
        }
        out.start(t)?;
        if let Some(b) = &u.base_unit {
            let mut t = Tag::new("BaseUnit");
            base_unit(&mut t, b)?;
            out.empty(t)?;
        }
        for d in &u.display_units {
            let mut t = Tag::new("DisplayUnit");
            t.s("name", &d.name)?;
            if d.factor != 1.0 {
                t.f("factor", d.factor)?;
            }
            if d.offset != 0.0 {
                t.f("offset", d.offset)?;
            }
            out.empty(t)?;
        }
        out.end("Unit")?;
    }
    out.end("UnitDefinitions")
}

/// `<LogCategories>` (omitted when empty; FMI 2.0 and 3.0 write it alike).
pub(crate) fn write_log_categories(out: &mut Out, categories: &[LogCategory]) -> Result<(), Error> {
    if categories.is_empty() {
        return Ok(());
    }
    out.open("LogCategories")?;
    for c in categories {
        let mut t = Tag::new("Category");
        t.s("name", &c.name)?.os("description", &c.description)?;
        out.empty(t)?;
    }
    out.end("LogCategories")
}

/// `<DefaultExperiment>` if any (FMI 2.0 and 3.0 write it alike).
pub(crate) fn write_default_experiment(
    out: &mut Out,
    de: &Option<DefaultExperiment>,
) -> Result<(), Error> {
    if let Some(de) = de {
        let mut t = Tag::new("DefaultExperiment");
        t.of("startTime", de.start_time)?
            .of("stopTime", de.stop_time)?
            .of("tolerance", de.tolerance)?
            .of("stepSize", de.step_size)?;
        out.empty(t)?;
    }
    Ok(())
}

fn unknowns(out: &mut Out, name: &'static str, list: &[Unknown]) -> Result<(), Error> {
    if list.is_empty() {
        return Ok(());
    }
    out.open(name)?;
    for u in list {
        let mut t = Tag::new("Unknown");
        t.u("index", u.index);
        if let Some(deps) = &u.dependencies {
            let s: Vec<String> = deps.iter().map(u32::to_string).collect();
            t.raw("dependencies", s.join(" "));
        }
        if let Some(kinds) = &u.dependencies_kind {
            let s: Vec<&str> = kinds.iter().map(|k| k.as_str()).collect();
            t.raw("dependenciesKind", s.join(" "));
        }
        out.empty(t)?;
    }
    out.end(name)
}

impl ModelDescription {
    /// Writes `modelDescription.xml` (see the [module docs](crate::write) for the exact
    /// format). Fails on NaN/infinite floats and on characters XML cannot represent.
    pub fn to_xml_string(&self) -> Result<String, Error> {
        let mut out = Out {
            w: Writer::new_with_indent(Vec::new(), b' ', 2),
        };
        out.w
            .write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;

        let mut root = Tag::new("fmiModelDescription");
        root.s("fmiVersion", &self.fmi_version)?
            .s("modelName", &self.model_name)?
            .s("guid", &self.guid)?
            .os("description", &self.description)?
            .os("author", &self.author)?
            .os("version", &self.version)?
            .os("copyright", &self.copyright)?
            .os("license", &self.license)?
            .os("generationTool", &self.generation_tool)?
            .os("generationDateAndTime", &self.generation_date_and_time)?
            .enum_attr(
                "variableNamingConvention",
                self.variable_naming_convention.as_str(),
            )
            .ou("numberOfEventIndicators", self.number_of_event_indicators);
        out.start(root)?;

        if let Some(me) = &self.model_exchange {
            let mut t = Tag::new("ModelExchange");
            t.s("modelIdentifier", &me.model_identifier)?
                .b("needsExecutionTool", me.needs_execution_tool)
                .b(
                    "completedIntegratorStepNotNeeded",
                    me.completed_integrator_step_not_needed,
                )
                .b(
                    "canBeInstantiatedOnlyOncePerProcess",
                    me.can_be_instantiated_only_once_per_process,
                )
                .b(
                    "canNotUseMemoryManagementFunctions",
                    me.can_not_use_memory_management_functions,
                )
                .b("canGetAndSetFMUstate", me.can_get_and_set_fmu_state)
                .b("canSerializeFMUstate", me.can_serialize_fmu_state)
                .b(
                    "providesDirectionalDerivative",
                    me.provides_directional_derivative,
                );
            out.empty(t)?;
        }

        if let Some(cs) = &self.co_simulation {
            let mut t = Tag::new("CoSimulation");
            t.s("modelIdentifier", &cs.model_identifier)?
                .b("needsExecutionTool", cs.needs_execution_tool)
                .b(
                    "canHandleVariableCommunicationStepSize",
                    cs.can_handle_variable_communication_step_size,
                )
                .b("canInterpolateInputs", cs.can_interpolate_inputs)
                .u("maxOutputDerivativeOrder", cs.max_output_derivative_order)
                .b("canRunAsynchronuously", cs.can_run_asynchronuously)
                .b(
                    "canBeInstantiatedOnlyOncePerProcess",
                    cs.can_be_instantiated_only_once_per_process,
                )
                .b(
                    "canNotUseMemoryManagementFunctions",
                    cs.can_not_use_memory_management_functions,
                )
                .b("canGetAndSetFMUstate", cs.can_get_and_set_fmu_state)
                .b("canSerializeFMUstate", cs.can_serialize_fmu_state)
                .b(
                    "providesDirectionalDerivative",
                    cs.provides_directional_derivative,
                );
            out.empty(t)?;
        }

        write_units(&mut out, &self.unit_definitions)?;

        if !self.type_definitions.is_empty() {
            out.open("TypeDefinitions")?;
            for st in &self.type_definitions {
                let mut t = Tag::new("SimpleType");
                t.s("name", &st.name)?.os("description", &st.description)?;
                out.start(t)?;
                match &st.kind {
                    SimpleTypeKind::Real(r) => {
                        let mut t = Tag::new("Real");
                        real_attributes(&mut t, r)?;
                        out.empty(t)?;
                    }
                    SimpleTypeKind::Integer(i) => {
                        let mut t = Tag::new("Integer");
                        t.os("quantity", &i.quantity)?
                            .oi("min", i.min)
                            .oi("max", i.max);
                        out.empty(t)?;
                    }
                    SimpleTypeKind::Boolean(_) => out.empty(Tag::new("Boolean"))?,
                    SimpleTypeKind::String(_) => out.empty(Tag::new("String"))?,
                }
                out.end("SimpleType")?;
            }
            out.end("TypeDefinitions")?;
        }

        write_log_categories(&mut out, &self.log_categories)?;
        write_default_experiment(&mut out, &self.default_experiment)?;

        out.open("ModelVariables")?;
        for v in &self.model_variables {
            let mut t = Tag::new("ScalarVariable");
            t.s("name", &v.name)?
                .u("valueReference", v.value_reference)
                .os("description", &v.description)?
                .enum_attr("causality", v.causality.as_str())
                .enum_attr("variability", v.variability.as_str());
            if let Some(i) = v.initial {
                t.enum_attr("initial", i.as_str());
            }
            t.ob(
                "canHandleMultipleSetPerTimeInstant",
                v.can_handle_multiple_set_per_time_instant,
            );
            out.start(t)?;
            match &v.ty {
                ScalarType::Real(r) => {
                    let mut t = Tag::new("Real");
                    t.os("declaredType", &r.declared_type)?;
                    real_attributes(
                        &mut t,
                        &RealTypeDef {
                            quantity: r.quantity.clone(),
                            unit: r.unit.clone(),
                            display_unit: r.display_unit.clone(),
                            relative_quantity: r.relative_quantity,
                            min: r.min,
                            max: r.max,
                            nominal: r.nominal,
                            unbounded: r.unbounded,
                        },
                    )?;
                    t.of("start", r.start)?
                        .ou("derivative", r.derivative)
                        .ob("reinit", r.reinit);
                    out.empty(t)?;
                }
                ScalarType::Integer(i) => {
                    let mut t = Tag::new("Integer");
                    t.os("declaredType", &i.declared_type)?
                        .os("quantity", &i.quantity)?
                        .oi("min", i.min)
                        .oi("max", i.max)
                        .oi("start", i.start);
                    out.empty(t)?;
                }
                ScalarType::Boolean(b) => {
                    let mut t = Tag::new("Boolean");
                    t.os("declaredType", &b.declared_type)?.ob("start", b.start);
                    out.empty(t)?;
                }
                ScalarType::String(s) => {
                    let mut t = Tag::new("String");
                    t.os("declaredType", &s.declared_type)?
                        .os("start", &s.start)?;
                    out.empty(t)?;
                }
            }
            out.end("ScalarVariable")?;
        }
        out.end("ModelVariables")?;

        let ms = &self.model_structure;
        if ms.outputs.is_empty() && ms.derivatives.is_empty() && ms.initial_unknowns.is_empty() {
            out.empty(Tag::new("ModelStructure"))?;
        } else {
            out.open("ModelStructure")?;
            unknowns(&mut out, "Outputs", &ms.outputs)?;
            unknowns(&mut out, "Derivatives", &ms.derivatives)?;
            unknowns(&mut out, "InitialUnknowns", &ms.initial_unknowns)?;
            out.end("ModelStructure")?;
        }

        out.end("fmiModelDescription")?;
        let mut s = String::from_utf8(out.w.into_inner())
            .expect("the writer only emits UTF-8 (all inputs are &str)");
        s.push('\n');
        Ok(s)
    }

    /// Reads a `modelDescription.xml` (as written by [`Self::to_xml_string`], or any
    /// FMI 2.0 file restricted to the modelled subset; unknown elements such as
    /// `VendorAnnotations` are ignored). Fails if `fmiVersion` is not `2.0`.
    pub fn from_xml_str(xml: &str) -> Result<ModelDescription, Error> {
        let md: ModelDescription = quick_xml::de::from_str(xml)?;
        if md.fmi_version != "2.0" {
            return Err(Error::UnsupportedFmiVersion(md.fmi_version));
        }
        Ok(md)
    }
}
