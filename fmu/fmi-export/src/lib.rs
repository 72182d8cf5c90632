//! # ves-fmi-export: the generic FMI 2.0 (and 3.0) export layer
//!
//! Every FMU of the project is a `cdylib` that implements [`FmuModel`] for its model type and
//! invokes [`export_fmi2!`]`(ModelType)` once. That emits all `fmi2*` C symbols of both the
//! Model Exchange and the Co-Simulation interface (fmpy looks up every one of them).
//! [`export_fmi3!`]`(ModelType)` beside it emits the `fmi3*` API on the same instances, state
//! machine and table ([`ffi3`]; the table's FMI 3.0 variables, arrays of its rows, are
//! [`Table::fmi3_layout`], its FMI 3.0 model description
//! [`Table::model_description_xml_fmi3`]).
//!
//! Architecture, outside in:
//! - [`export_fmi2!`] — `#[no_mangle] extern "C"` shims with the exact C names, signature-checked
//!   at compile time against the `fmi-sys` (bindgen of the official headers) function types.
//! - [`ffi`] (and [`ffi3`], the FMI 3.0 functions on top of it) — the **only** modules with
//!   `unsafe`: pointer/array checks (`n == 0` accepts NULL), `fmi2Boolean` as C int, strings owned by the instance, FMU-state boxes, the importer's
//!   variadic logger called with a constant `"%s"` format, `catch_unwind` on every call
//!   (panic → `fmi2Fatal`), one `Mutex` per instance (no globals, instances independent).
//! - [`core`] — safe and generic: the FMI 2.0 state machine (Reference-FMUs masks; an illegal
//!   call logs `illegal call sequence: <function> in state <state>` and returns `fmi2Error`),
//!   GUID/interface checks, get/set through the table's accessors and "settable now?" rules,
//!   refusal of what a capability flag says is not supported (FMU state, serialization,
//!   directional derivatives), NaN/inf/min/max rejection of inputs, CS time and stop-time enforcement, Discard /
//!   terminate status, versioned FMU-state (de)serialisation.
//! - [`Table`] — the one variable table of a model: every row is a variable's metadata *and*
//!   its getter/setter, plus the model metadata; get/set, modelDescription.xml, the GUID, the
//!   documentation, the capability flags and the ME state layout all come from it.
//! - [`FmuModel`] — what a model implements: plain Rust, no pointers, no FMI modes.
//! - [`fd`] — finite-difference directional derivatives through the table (the default).
//! - Packaging: [`package`] (deterministic `.fmu` zip, the per-FMU build/packaging descriptor
//!   [`package::FmuPackage`], target dirs) and [`meta`] (the metadata all VES FMUs share, SI
//!   units, the co-simulation-only capability set), shared by every FMU crate.
//! - [`grid`]: the internal-step grid of co-simulation steps (one tolerance for all FMUs).
//! - Helpers: [`logger`] (categories, `fmi2SetDebugLogging`), [`uri`] (resource location →
//!   path), [`state`] (versioned byte format for model states).
//!
//! Panics are caught only with `panic = "unwind"` (the default); do not build FMUs with
//! `panic = "abort"`.
#![deny(unsafe_code)]

pub mod core;
mod export;
mod export3;
pub mod fd;
pub mod ffi;
pub mod ffi3;
pub mod grid;
pub mod logger;
pub mod meta;
pub mod model;
pub mod package;
pub mod state;
pub mod table;
pub mod uri;

pub use crate::core::{FmiVersion, Func, Instance, Mode};
pub use crate::logger::{Category, LogSink, Logger, Status, LOG_CATEGORIES};
pub use crate::model::{
    EventInfo, FmuKind, FmuModel, InstantiateContext, ModelError, Severity, StepEvent, StepResult,
};
pub use crate::table::{Capabilities, InterfaceCaps, Table, TableError, Var};
pub use ves_modeldescription::table::{Causality, Initial, VarSpec, VarType, Variability};
