//! `VesRigSystem.ssp`: the SSP 1.0 system wiring `VesEndoscope` + `VesRig` + `VesController`
//! (cargo feature `ssp`, on by default; `ves fmu build` writes it next to the FMUs).
//!
//! The system is the paper's §4.1 loop in **model mode** (controller `mode` = 4):
//!
//! ```text
//!   Rig.encoder_counts[1..2], Rig.force_raw[1..6] ──► Controller (zero, tare, filters, servo)
//!   Controller.thrust_force / twist_torque (measured hand load) ──► Endoscope (force-driven)
//!   Endoscope.insertion_depth_actual / roll_angle_actual ──► Controller.model_depth / model_roll
//!   Controller.motor_voltage[1..2] ──► Rig
//! ```
//!
//! (Impedance mode needs a motion-driven endoscope, i.e. a different system: it is not wired
//! here.) The connection table is the controller slot, [`CONTROLLER_SLOT`] (see
//! [`connections`]); extra, unconnected output connectors ([`RECORDED_OUTPUTS`]) make fmpy
//! record the rig's true scope state and the controller's status. Every connector name is looked
//! up in the FMU's `modelDescription.xml`: a missing variable, a wrong causality or mismatched
//! types are errors naming the component, the FMU and the variable.
//!
//! **The controller slot.** [`CONTROLLER_SLOT`] is the contract of the `Controller`
//! component: each variable a controller must accept (encoder counts, raw force channels, the
//! endoscope's pose) or provide (motor voltages and enable, the measured hand load), with type,
//! unit, wiring and meaning, required or optional (recorded when present). It is the system's
//! connection table, the checks of a controller FMU ([`check_controller`]: a missing
//! variable is named, a wrong causality or type names variable, expected and found) and the
//! documentation: an `ssc:Annotation` of type [`SLOT_ANNOTATION_TYPE`] in the component, and
//! [`slot_table_markdown`] (`ves fmu slot`, the README). [`build_ssp_with_controller`]
//! (`ves fmu build --controller my.fmu`) writes `VesRigSystem_<modelIdentifier>.ssp` with a
//! user's co-simulation FMU in the slot.
//!
//! **Parameter bindings.** Each component carries an inline `ssv:ParameterSet` with the
//! parameters that select the model-mode system ([`PARAMETERS`]; they equal the FMUs' start
//! values). fmpy 0.3.32 reads them but does not apply them (`python -m fmpy.ssp.simulate` applies
//! none; only `fmpy.ssp.simulation.simulate_ssp(..., parameter_set=...)` does, and only
//! Real/Integer/Boolean ones), so the system runs as intended with every FMU at its defaults.
//!
//! **Master semantics** (what `tests/python/test_ssp.py` compares against
//! [`crate::lockstep`]): fmpy is a Jacobi master — all connectors start at 0.0, every component
//! steps from `t` to `t + h` with the values its inputs' sources produced at the end of the
//! previous step, so each connection delays its signal by one communication step.
//!
//! The archive is written by the workspace's deterministic zip writer
//! ([`ves_fmi_export::package::write_zip`]): entries sorted by name, fixed timestamps, deflate,
//! via a temporary file and rename.

use std::collections::BTreeMap;
use std::io::Read as _;
use std::path::{Path, PathBuf};

use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use quick_xml::Writer;
/// The model-description types the checks use (re-exported for callers and tests).
pub use ves_modeldescription::{Causality, ModelDescription, ScalarType};

/// Components: (SSD element name, FMU model identifier = file stem in `resources/`).
pub const COMPONENTS: [(&str, &str); 3] = [
    ("Endoscope", "VesEndoscope"),
    ("Rig", "VesRig"),
    ("Controller", "VesController"),
];

/// File name of the system.
pub const SSP_FILE_NAME: &str = "VesRigSystem.ssp";

/// One connection: (start element, start variable, end element, end variable).
pub type Connection = (&'static str, &'static str, &'static str, &'static str);

/// Direction of a controller-slot variable, seen from the controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SlotKind {
    /// The controller reads it (FMI causality `input`).
    Input,
    /// The controller writes it (FMI causality `output`).
    Output,
}

impl SlotKind {
    /// The FMI causality a controller FMU must declare for it.
    pub fn causality(self) -> Causality {
        match self {
            SlotKind::Input => Causality::Input,
            SlotKind::Output => Causality::Output,
        }
    }
}

/// One variable of the controller slot: what a controller FMU in the `Controller` component
/// must provide or accept, and what it is wired to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlotVariable {
    /// Variable name in the controller FMU.
    pub name: &'static str,
    /// Input or output of the controller.
    pub kind: SlotKind,
    /// Base type.
    pub ty: ConnectorType,
    /// Unit (`""`: counts or dimensionless).
    pub unit: &'static str,
    /// The other side, (element, variable): an input's one source; an output's destinations
    /// (none: only recorded).
    pub peers: &'static [(&'static str, &'static str)],
    /// Required in every controller FMU (`false`: recorded when present, e.g. a fault code).
    pub required: bool,
    /// What it means.
    pub meaning: &'static str,
}

const fn slot_in(
    name: &'static str,
    ty: ConnectorType,
    unit: &'static str,
    peer: &'static [(&'static str, &'static str)],
    meaning: &'static str,
) -> SlotVariable {
    SlotVariable {
        name,
        kind: SlotKind::Input,
        ty,
        unit,
        peers: peer,
        required: true,
        meaning,
    }
}

const fn slot_out(
    name: &'static str,
    ty: ConnectorType,
    unit: &'static str,
    peers: &'static [(&'static str, &'static str)],
    required: bool,
    meaning: &'static str,
) -> SlotVariable {
    SlotVariable {
        name,
        kind: SlotKind::Output,
        ty,
        unit,
        peers,
        required,
        meaning,
    }
}

use ConnectorType::{Boolean as B, Integer as I, Real as R};

/// The controller slot: every variable of the `Controller` component, its wiring and meaning.
/// It drives the connections of the SSD ([`connections`]), the checks of a controller FMU and
/// the slot's documentation. Every connection of the system goes through the controller.
pub const CONTROLLER_SLOT: &[SlotVariable] = &[
    slot_in(
        "encoder_counts[1]",
        I,
        "",
        &[("Rig", "encoder_counts[1]")],
        "insertion encoder counts (raw, not zeroed)",
    ),
    slot_in(
        "encoder_counts[2]",
        I,
        "",
        &[("Rig", "encoder_counts[2]")],
        "roll encoder counts (raw, not zeroed)",
    ),
    slot_in(
        "force_raw[1]",
        I,
        "",
        &[("Rig", "force_raw[1]")],
        "force-sensor channel Fx (raw counts, offset and noise included)",
    ),
    slot_in(
        "force_raw[2]",
        I,
        "",
        &[("Rig", "force_raw[2]")],
        "force-sensor channel Fy",
    ),
    slot_in(
        "force_raw[3]",
        I,
        "",
        &[("Rig", "force_raw[3]")],
        "force-sensor channel Fz",
    ),
    slot_in(
        "force_raw[4]",
        I,
        "",
        &[("Rig", "force_raw[4]")],
        "force-sensor channel Mx",
    ),
    slot_in(
        "force_raw[5]",
        I,
        "",
        &[("Rig", "force_raw[5]")],
        "force-sensor channel My",
    ),
    slot_in(
        "force_raw[6]",
        I,
        "",
        &[("Rig", "force_raw[6]")],
        "force-sensor channel Mz",
    ),
    slot_out(
        "motor_voltage[1]",
        R,
        "V",
        &[("Rig", "motor_voltage[1]")],
        true,
        "linear (insertion) motor voltage",
    ),
    slot_out(
        "motor_voltage[2]",
        R,
        "V",
        &[("Rig", "motor_voltage[2]")],
        true,
        "rotary (roll) motor voltage",
    ),
    // The motor drivers follow the controller's enable (open circuit while disabled, as the
    // virtual rig and the firmware; false before the first step, as fmpy's zero connectors).
    slot_out(
        "enabled",
        B,
        "",
        &[("Rig", "motor_enable[1]"), ("Rig", "motor_enable[2]")],
        true,
        "motor drivers enabled (false: open circuit)",
    ),
    slot_out(
        "thrust_force",
        R,
        "N",
        &[("Endoscope", "thrust_force")],
        true,
        "measured hand push on the scope, to the force-driven endoscope",
    ),
    slot_out(
        "twist_torque",
        R,
        "N.m",
        &[("Endoscope", "twist_torque")],
        true,
        "measured hand twist, to the force-driven endoscope",
    ),
    slot_in(
        "model_depth",
        R,
        "m",
        &[("Endoscope", "insertion_depth_actual")],
        "the endoscope's insertion depth (the position to render)",
    ),
    slot_in(
        "model_roll",
        R,
        "rad",
        &[("Endoscope", "roll_angle_actual")],
        "the endoscope's roll angle",
    ),
    slot_out(
        "insertion_depth",
        R,
        "m",
        &[],
        false,
        "measured insertion depth (recorded when present)",
    ),
    slot_out(
        "roll_angle",
        R,
        "rad",
        &[],
        false,
        "measured roll (recorded when present)",
    ),
    slot_out(
        "fault",
        I,
        "",
        &[],
        false,
        "latched fault code, 0 = none (recorded when present; the watchdog events of the \
         controller comparison)",
    ),
];

/// The connections of the system, from [`CONTROLLER_SLOT`] (in its order; an output with
/// several destinations gives one connection each).
pub fn connections() -> Vec<Connection> {
    let mut c = Vec::new();
    for v in CONTROLLER_SLOT {
        for &(el, var) in v.peers {
            c.push(match v.kind {
                SlotKind::Input => (el, var, "Controller", v.name),
                SlotKind::Output => ("Controller", v.name, el, var),
            });
        }
    }
    c
}

/// Output connectors of the plant components declared without a connection, so that masters
/// record them (the controller's are the peerless outputs of [`CONTROLLER_SLOT`]).
pub const RECORDED_OUTPUTS: &[(&str, &str)] = &[
    ("Endoscope", "handle_force"),
    ("Endoscope", "handle_torque"),
    ("Rig", "scope_depth"),
    ("Rig", "scope_roll"),
    ("Rig", "scope_velocity"),
    ("Rig", "scope_force"),
    ("Rig", "scope_torque"),
    ("Rig", "hand_applied_force"),
    ("Rig", "hand_applied_torque"),
    ("Rig", "slipping_rollers"),
];

/// A parameter value of a binding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamValue {
    /// `ssv:Integer`.
    Integer(i32),
    /// `ssv:Real`.
    Real(f64),
    /// `ssv:Boolean`.
    Boolean(bool),
}

/// Inline parameter bindings: (element, variable, value). They select the model-mode system and
/// equal the FMUs' defaults (fmpy 0.3.32 ignores them, see the module docs).
pub const PARAMETERS: &[(&str, &str, ParamValue)] = &[
    ("Endoscope", "drive_mode", ParamValue::Integer(2)),
    ("Rig", "hand_mode", ParamValue::Integer(0)),
    ("Controller", "mode", ParamValue::Integer(4)),
];

/// Error of [`build_ssp`] / [`system_structure_xml`].
#[derive(Debug, thiserror::Error)]
pub enum SspError {
    /// An FMU could not be read.
    #[error("cannot read {path}: {msg}")]
    Fmu {
        /// The FMU.
        path: PathBuf,
        /// What went wrong.
        msg: String,
    },
    /// A connector or parameter does not match the FMU's model description.
    #[error("{0}")]
    Variable(String),
    /// A controller FMU does not fit the controller slot ([`CONTROLLER_SLOT`]).
    #[error("controller FMU {fmu} does not fit the controller slot of VesRigSystem:\n  {}", .problems.join("\n  "))]
    Slot {
        /// The FMU (file or model identifier).
        fmu: String,
        /// One line per problem, each naming the variable.
        problems: Vec<String>,
    },
    /// Writing the archive failed.
    #[error("writing {path}: {msg}")]
    Write {
        /// The output.
        path: PathBuf,
        /// What went wrong.
        msg: String,
    },
}

/// What [`build_ssp`] wrote.
#[derive(Debug, Clone)]
pub struct SspReport {
    /// The archive.
    pub path: PathBuf,
    /// Its size \[bytes\].
    pub bytes: u64,
    /// Entry names, in archive order.
    pub entries: Vec<String>,
    /// Number of connections.
    pub connections: usize,
}

/// Base type of a connector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConnectorType {
    /// `Real`.
    Real,
    /// `Integer`.
    Integer,
    /// `Boolean`.
    Boolean,
    /// `String`.
    String,
}

impl ConnectorType {
    fn tag(self) -> &'static str {
        match self {
            ConnectorType::Real => "ssc:Real",
            ConnectorType::Integer => "ssc:Integer",
            ConnectorType::Boolean => "ssc:Boolean",
            ConnectorType::String => "ssc:String",
        }
    }
}

/// The model descriptions of the three components, by element name.
pub type Descriptions = BTreeMap<&'static str, ModelDescription>;

/// Read `modelDescription.xml` from an FMU archive.
pub fn read_model_description(fmu: &Path) -> Result<ModelDescription, SspError> {
    let e = |msg: String| SspError::Fmu {
        path: fmu.to_owned(),
        msg,
    };
    let file = std::fs::File::open(fmu).map_err(|x| e(x.to_string()))?;
    let mut zip = zip::ZipArchive::new(file).map_err(|x| e(x.to_string()))?;
    let mut xml = String::new();
    zip.by_name("modelDescription.xml")
        .map_err(|x| e(format!("modelDescription.xml: {x}")))?
        .read_to_string(&mut xml)
        .map_err(|x| e(format!("modelDescription.xml: {x}")))?;
    ModelDescription::from_xml_str(&xml).map_err(|x| e(format!("modelDescription.xml: {x}")))
}

/// Which controller sits in the `Controller` component.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ControllerChoice {
    /// The project's `VesController` (`VesRigSystem.ssp`, with its parameter bindings).
    Ves,
    /// A user-given controller FMU (`VesRigSystem_<modelIdentifier>.ssp`, no bindings).
    External {
        /// Its co-simulation `modelIdentifier` (the file stem in `resources/`).
        model_identifier: String,
    },
}

impl ControllerChoice {
    /// The controller's model identifier.
    pub fn model_identifier(&self) -> &str {
        match self {
            ControllerChoice::Ves => "VesController",
            ControllerChoice::External { model_identifier } => model_identifier,
        }
    }

    /// The system's name (`VesRigSystem` or `VesRigSystem_<modelIdentifier>`).
    pub fn system_name(&self) -> String {
        match self {
            ControllerChoice::Ves => "VesRigSystem".to_owned(),
            ControllerChoice::External { model_identifier } => {
                format!("VesRigSystem_{model_identifier}")
            }
        }
    }

    /// The archive's file name (`<system name>.ssp`).
    pub fn file_name(&self) -> String {
        format!("{}.ssp", self.system_name())
    }

    fn model_identifier_of(&self, element: &str) -> &str {
        if element == "Controller" {
            return self.model_identifier();
        }
        COMPONENTS
            .iter()
            .find(|c| c.0 == element)
            .map_or("?", |c| c.1)
    }
}

fn connector_type(ty: &ScalarType) -> ConnectorType {
    match ty {
        ScalarType::Real(_) => ConnectorType::Real,
        ScalarType::Integer(_) => ConnectorType::Integer,
        ScalarType::Boolean(_) => ConnectorType::Boolean,
        ScalarType::String(_) => ConnectorType::String,
    }
}

/// Check a controller FMU's model description against [`CONTROLLER_SLOT`]: it supports
/// co-simulation, has every required slot variable, and every slot variable it has is of the
/// slot's causality and type. All problems are reported at once, each naming the variable
/// (and, for a mismatch, what the slot expects and what the FMU declares). `fmu` names the
/// FMU in the message.
pub fn check_controller(md: &ModelDescription, fmu: &str) -> Result<(), SspError> {
    let mut problems = Vec::new();
    if md.co_simulation.is_none() {
        problems.push("no <CoSimulation> element: the slot needs a co-simulation FMU".to_owned());
    }
    for s in CONTROLLER_SLOT {
        let want = s.kind.causality();
        let unit = if s.unit.is_empty() {
            String::new()
        } else {
            format!(" [{}]", s.unit)
        };
        match md.model_variables.iter().find(|v| v.name == s.name) {
            None if s.required => problems.push(format!(
                "missing variable `{}` ({} {:?}{unit}: {})",
                s.name,
                want.as_str(),
                s.ty,
                s.meaning
            )),
            None => {}
            Some(v) => {
                if v.causality != want {
                    problems.push(format!(
                        "variable `{}`: causality expected {}, found {}",
                        s.name,
                        want.as_str(),
                        v.causality.as_str()
                    ));
                }
                let found = connector_type(&v.ty);
                if found != s.ty {
                    problems.push(format!(
                        "variable `{}`: type expected {:?}, found {found:?}",
                        s.name, s.ty
                    ));
                }
            }
        }
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(SspError::Slot {
            fmu: fmu.to_owned(),
            problems,
        })
    }
}

/// The controller slot as a Markdown table (the README's and `ves fmu slot`'s documentation).
pub fn slot_table_markdown() -> String {
    let mut s = String::from(
        "| controller variable | causality | type | unit | connected to | required | meaning |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for v in CONTROLLER_SLOT {
        let peers: Vec<String> = v.peers.iter().map(|(e, n)| format!("`{e}.{n}`")).collect();
        s.push_str(&format!(
            "| `{}` | {} | {:?} | {} | {} | {} | {} |\n",
            v.name,
            v.kind.causality().as_str(),
            v.ty,
            if v.unit.is_empty() { "–" } else { v.unit },
            if peers.is_empty() {
                "(recorded)".to_owned()
            } else {
                peers.join(", ")
            },
            if v.required { "yes" } else { "no" },
            v.meaning
        ));
    }
    s
}

/// Look a variable up; check causality and CS support.
fn lookup(
    mds: &Descriptions,
    ctl: &ControllerChoice,
    element: &str,
    var: &str,
    want: Causality,
    role: &str,
) -> Result<ConnectorType, SspError> {
    let md = mds.get(element).ok_or_else(|| {
        SspError::Variable(format!("no model description for component `{element}`"))
    })?;
    let fmu = ctl.model_identifier_of(element);
    let v = md
        .model_variables
        .iter()
        .find(|v| v.name == var)
        .ok_or_else(|| {
            SspError::Variable(format!(
                "{fmu}.fmu has no variable `{var}` (needed as {role} of component `{element}`)"
            ))
        })?;
    if v.causality != want {
        return Err(SspError::Variable(format!(
            "{fmu}.fmu variable `{var}` has causality {:?}, but the {role} of component \
             `{element}` needs {want:?}",
            v.causality
        )));
    }
    Ok(connector_type(&v.ty))
}

/// The start value of a parameter in its FMU's model description.
fn start_value(mds: &Descriptions, element: &str, var: &str) -> Option<ParamValue> {
    let v = mds
        .get(element)?
        .model_variables
        .iter()
        .find(|v| v.name == var)?;
    match &v.ty {
        ScalarType::Real(r) => r.start.map(ParamValue::Real),
        ScalarType::Integer(i) => i.start.map(ParamValue::Integer),
        ScalarType::Boolean(b) => b.start.map(ParamValue::Boolean),
        ScalarType::String(_) => None,
    }
}

type Xw = Writer<Vec<u8>>;

fn xml_err(e: impl std::fmt::Display) -> SspError {
    SspError::Variable(format!("XML writer: {e}"))
}

fn start(w: &mut Xw, name: &str, attrs: &[(&str, &str)]) -> Result<(), SspError> {
    let mut t = BytesStart::new(name);
    for a in attrs {
        t.push_attribute(*a);
    }
    w.write_event(Event::Start(t)).map_err(xml_err)
}

fn empty(w: &mut Xw, name: &str, attrs: &[(&str, &str)]) -> Result<(), SspError> {
    let mut t = BytesStart::new(name);
    for a in attrs {
        t.push_attribute(*a);
    }
    w.write_event(Event::Empty(t)).map_err(xml_err)
}

fn end(w: &mut Xw, name: &str) -> Result<(), SspError> {
    w.write_event(Event::End(BytesEnd::new(name)))
        .map_err(xml_err)
}

/// The `SystemStructure.ssd` document of `VesRigSystem.ssp` for the given model descriptions
/// (checked against them).
pub fn system_structure_xml(mds: &Descriptions) -> Result<String, SspError> {
    system_structure_xml_for(mds, &ControllerChoice::Ves)
}

/// The `SystemStructure.ssd` document with the given controller in the `Controller`
/// component: its model description (`mds["Controller"]`) is checked against the slot
/// ([`check_controller`]) before the connections are resolved. The parameter bindings
/// ([`PARAMETERS`]) of the `Controller` are VesController's and are left out for another
/// controller.
pub fn system_structure_xml_for(
    mds: &Descriptions,
    ctl: &ControllerChoice,
) -> Result<String, SspError> {
    if let Some(md) = mds.get("Controller") {
        check_controller(md, &format!("{}.fmu", ctl.model_identifier()))?;
    }
    let params: Vec<&(&str, &str, ParamValue)> = PARAMETERS
        .iter()
        .filter(|p| p.0 != "Controller" || *ctl == ControllerChoice::Ves)
        .collect();
    // Connectors per element, in first-use order: (name, kind, type).
    let mut connectors: BTreeMap<&str, Vec<(&str, &str, ConnectorType)>> = BTreeMap::new();
    let mut add = |el: &'static str, var: &'static str, kind: &'static str, ty: ConnectorType| {
        let list = connectors.entry(el).or_default();
        if !list.iter().any(|c| c.0 == var) {
            list.push((var, kind, ty));
        }
    };
    let conns = connections();
    for &(se, sv, ee, ev) in &conns {
        let ts = lookup(mds, ctl, se, sv, Causality::Output, "connection start")?;
        let te = lookup(mds, ctl, ee, ev, Causality::Input, "connection end")?;
        if ts != te {
            return Err(SspError::Variable(format!(
                "connection {se}.{sv} → {ee}.{ev}: type {ts:?} does not match {te:?}"
            )));
        }
        add(se, sv, "output", ts);
        add(ee, ev, "input", te);
    }
    // The controller's optional outputs are recorded when it has them (checked by
    // check_controller).
    let has = |el: &str, var: &str| {
        mds.get(el)
            .is_some_and(|md| md.model_variables.iter().any(|v| v.name == var))
    };
    let slot_recorded = CONTROLLER_SLOT
        .iter()
        .filter(|v| v.kind == SlotKind::Output && v.peers.is_empty())
        .filter(|v| v.required || has("Controller", v.name))
        .map(|v| ("Controller", v.name));
    for (el, var) in RECORDED_OUTPUTS.iter().copied().chain(slot_recorded) {
        let t = lookup(mds, ctl, el, var, Causality::Output, "recorded output")?;
        add(el, var, "output", t);
    }
    for &&(el, var, val) in &params {
        let t = lookup(mds, ctl, el, var, Causality::Parameter, "parameter binding")?;
        let ok = matches!(
            (t, val),
            (ConnectorType::Integer, ParamValue::Integer(_))
                | (ConnectorType::Real, ParamValue::Real(_))
                | (ConnectorType::Boolean, ParamValue::Boolean(_))
        );
        if !ok {
            return Err(SspError::Variable(format!(
                "parameter {el}.{var}: binding {val:?} does not match the FMU's type {t:?}"
            )));
        }
        // fmpy 0.3.32 applies no bindings: the system must be the intended one at the FMUs'
        // defaults, so a binding that differs from the start value is an error.
        let start = start_value(mds, el, var);
        if start != Some(val) {
            return Err(SspError::Variable(format!(
                "parameter {el}.{var}: binding {val:?} differs from the FMU's start value \
                 {start:?} (importers that ignore bindings would run a different system)"
            )));
        }
    }

    let system_name = ctl.system_name();
    let description = match ctl {
        ControllerChoice::Ves => "VES-II rig in model mode: VesController drives VesRig from the \
                                  force-driven VesEndoscope's position (paper section 4.1)"
            .to_owned(),
        ControllerChoice::External { model_identifier } => format!(
            "VES-II rig in model mode with the external controller {model_identifier} in the \
             controller slot: it drives VesRig from the force-driven VesEndoscope's position"
        ),
    };
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))
        .map_err(xml_err)?;
    start(
        &mut w,
        "ssd:SystemStructureDescription",
        &[
            (
                "xmlns:ssc",
                "http://ssp-standard.org/SSP1/SystemStructureCommon",
            ),
            (
                "xmlns:ssd",
                "http://ssp-standard.org/SSP1/SystemStructureDescription",
            ),
            (
                "xmlns:ssv",
                "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
            ),
            ("version", "1.0"),
            ("name", &system_name),
            ("description", &description),
            ("generationTool", "ves fmu build"),
        ],
    )?;
    start(&mut w, "ssd:System", &[("name", &system_name)])?;
    start(&mut w, "ssd:Elements", &[])?;
    for (el, _) in COMPONENTS {
        let fmu = ctl.model_identifier_of(el);
        let source = format!("resources/{fmu}.fmu");
        start(
            &mut w,
            "ssd:Component",
            &[
                ("name", el),
                ("type", "application/x-fmu-sharedlibrary"),
                ("source", &source),
            ],
        )?;
        start(&mut w, "ssd:Connectors", &[])?;
        for (name, kind, ty) in connectors.get(el).map(Vec::as_slice).unwrap_or(&[]) {
            start(&mut w, "ssd:Connector", &[("name", name), ("kind", kind)])?;
            empty(&mut w, ty.tag(), &[])?;
            end(&mut w, "ssd:Connector")?;
        }
        end(&mut w, "ssd:Connectors")?;
        let params: Vec<_> = params.iter().filter(|p| p.0 == el).collect();
        if !params.is_empty() {
            start(&mut w, "ssd:ParameterBindings", &[])?;
            start(&mut w, "ssd:ParameterBinding", &[])?;
            start(&mut w, "ssd:ParameterValues", &[])?;
            start(
                &mut w,
                "ssv:ParameterSet",
                &[("version", "1.0"), ("name", &format!("{el}Parameters"))],
            )?;
            start(&mut w, "ssv:Parameters", &[])?;
            for (_, var, val) in params {
                start(&mut w, "ssv:Parameter", &[("name", var)])?;
                let (tag, v) = match val {
                    ParamValue::Integer(i) => ("ssv:Integer", i.to_string()),
                    ParamValue::Real(x) => ("ssv:Real", format!("{x:?}")),
                    ParamValue::Boolean(b) => ("ssv:Boolean", b.to_string()),
                };
                empty(&mut w, tag, &[("value", &v)])?;
                end(&mut w, "ssv:Parameter")?;
            }
            end(&mut w, "ssv:Parameters")?;
            end(&mut w, "ssv:ParameterSet")?;
            end(&mut w, "ssd:ParameterValues")?;
            end(&mut w, "ssd:ParameterBinding")?;
            end(&mut w, "ssd:ParameterBindings")?;
        }
        if el == "Controller" {
            write_slot_annotation(&mut w)?;
        }
        end(&mut w, "ssd:Component")?;
    }
    end(&mut w, "ssd:Elements")?;
    start(&mut w, "ssd:Connections", &[])?;
    for (se, sv, ee, ev) in &conns {
        empty(
            &mut w,
            "ssd:Connection",
            &[
                ("startElement", se),
                ("startConnector", sv),
                ("endElement", ee),
                ("endConnector", ev),
            ],
        )?;
    }
    end(&mut w, "ssd:Connections")?;
    end(&mut w, "ssd:System")?;
    empty(
        &mut w,
        "ssd:DefaultExperiment",
        &[("startTime", "0"), ("stopTime", "6")],
    )?;
    end(&mut w, "ssd:SystemStructureDescription")?;
    let mut s = String::from_utf8(w.into_inner()).map_err(xml_err)?;
    s.push('\n');
    Ok(s)
}

/// The annotation type of the controller-slot documentation in the SSD.
pub const SLOT_ANNOTATION_TYPE: &str = "org.ves.controller-slot";

/// `<ssd:Annotations>` of the `Controller` component: [`CONTROLLER_SLOT`] as XML, so that a
/// user of the archive sees which variables a controller in this component must have.
fn write_slot_annotation(w: &mut Xw) -> Result<(), SspError> {
    start(w, "ssd:Annotations", &[])?;
    start(w, "ssc:Annotation", &[("type", SLOT_ANNOTATION_TYPE)])?;
    start(
        w,
        "ves:ControllerSlot",
        &[
            ("xmlns:ves", "urn:ves:controller-slot:1"),
            (
                "description",
                "The controller slot: a co-simulation FMU in this component must have every \
                 required variable below with this causality and type (ves fmu build \
                 --controller checks it); the optional outputs are recorded when present",
            ),
        ],
    )?;
    for v in CONTROLLER_SLOT {
        let peers: Vec<String> = v.peers.iter().map(|(e, n)| format!("{e}.{n}")).collect();
        let ty = format!("{:?}", v.ty);
        let mut attrs = vec![
            ("name", v.name),
            ("causality", v.kind.causality().as_str()),
            ("type", &ty),
        ];
        if !v.unit.is_empty() {
            attrs.push(("unit", v.unit));
        }
        let peers = peers.join(" ");
        if !peers.is_empty() {
            attrs.push(("connectedTo", &peers));
        }
        attrs.push(("required", if v.required { "true" } else { "false" }));
        attrs.push(("description", v.meaning));
        empty(w, "ves:Variable", &attrs)?;
    }
    end(w, "ves:ControllerSlot")?;
    end(w, "ssc:Annotation")?;
    end(w, "ssd:Annotations")
}

/// Write `VesRigSystem_<modelIdentifier>.ssp` (or `out`): the system with the controller FMU
/// `controller` in the controller slot, next to `VesEndoscope.fmu` and `VesRig.fmu` from
/// `fmu_dir`. The controller's model description is checked against [`CONTROLLER_SLOT`] (an
/// error names every missing or mis-declared variable). Returns the report and the choice
/// (with the controller's model identifier).
pub fn build_ssp_with_controller(
    fmu_dir: &Path,
    controller: &Path,
    out: Option<&Path>,
) -> Result<(SspReport, ControllerChoice), SspError> {
    let (md, ctl) = check_controller_fmu(controller)?;
    let out = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| fmu_dir.join(ctl.file_name()));
    let r = write_system(fmu_dir, Some((controller, md)), &ctl, &out)?;
    Ok((r, ctl))
}

/// Read a controller FMU's model description and check it against [`CONTROLLER_SLOT`]
/// ([`check_controller`]; also: its `modelIdentifier` must not be another component's).
pub fn check_controller_fmu(
    controller: &Path,
) -> Result<(ModelDescription, ControllerChoice), SspError> {
    let md = read_model_description(controller)?;
    let id = md
        .co_simulation
        .as_ref()
        .map(|c| c.model_identifier.clone())
        .ok_or_else(|| SspError::Slot {
            fmu: controller.display().to_string(),
            problems: vec!["no <CoSimulation> element: the slot needs a co-simulation FMU".into()],
        })?;
    if COMPONENTS.iter().any(|c| c.0 != "Controller" && c.1 == id) {
        return Err(SspError::Slot {
            fmu: controller.display().to_string(),
            problems: vec![format!(
                "modelIdentifier `{id}` is that of another component of the system"
            )],
        });
    }
    check_controller(&md, &controller.display().to_string())?;
    let ctl = ControllerChoice::External {
        model_identifier: id,
    };
    Ok((md, ctl))
}

/// Read the three FMUs from `fmu_dir` (`<id>.fmu`), check the connection table against their
/// model descriptions and write `out` (`VesRigSystem.ssp`) via a temporary file and rename.
pub fn build_ssp(fmu_dir: &Path, out: &Path) -> Result<SspReport, SspError> {
    write_system(fmu_dir, None, &ControllerChoice::Ves, out)
}

fn write_system(
    fmu_dir: &Path,
    mut controller: Option<(&Path, ModelDescription)>,
    ctl: &ControllerChoice,
    out: &Path,
) -> Result<SspReport, SspError> {
    let mut mds = Descriptions::new();
    let mut files = Vec::new();
    for (el, id) in COMPONENTS {
        let (p, md) = match controller.take_if(|_| el == "Controller") {
            Some((p, md)) => (p.to_path_buf(), md),
            None => {
                let p = fmu_dir.join(format!("{id}.fmu"));
                let md = read_model_description(&p)?;
                (p, md)
            }
        };
        let id = ctl.model_identifier_of(el);
        mds.insert(el, md);
        let bytes = std::fs::read(&p).map_err(|e| SspError::Fmu {
            path: p.clone(),
            msg: e.to_string(),
        })?;
        files.push((format!("resources/{id}.fmu"), bytes, 0o644));
    }
    let ssd = system_structure_xml_for(&mds, ctl)?;
    let mut entries = vec![("SystemStructure.ssd".to_owned(), ssd.into_bytes(), 0o644)];
    entries.extend(files);
    entries.sort_by(|a, b| a.0.cmp(&b.0));
    ves_fmi_export::package::write_zip(&entries, out).map_err(|e| SspError::Write {
        path: out.to_owned(),
        msg: e.to_string(),
    })?;
    let bytes = std::fs::metadata(out).map(|m| m.len()).unwrap_or(0);
    Ok(SspReport {
        path: out.to_owned(),
        bytes,
        entries: entries.into_iter().map(|e| e.0).collect(),
        connections: connections().len(),
    })
}
