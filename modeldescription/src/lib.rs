//! FMI 2.0 `modelDescription.xml` for VES, generated from one variable table.
//!
//! # Design
//!
//! A model declares its FMI interface exactly once, as a `Vec<`[`VarSpec`]`>` (the
//! variable table) plus an [`FmuMeta`] (name, identifier, capabilities, units, log
//! categories, default experiment). Everything else is derived from those two values,
//! so the XML, the binary's get/set dispatch, the documentation and the GUID cannot
//! disagree:
//!
//! * [`ModelDescription::from_table`] validates the table against the FMI 2.0 rules
//!   (unique names and per-base-type value references, legal
//!   causality/variability/initial combinations and start values, declared units,
//!   existing and legal dependencies, consistent `derivative_of`) and derives
//!   `ModelStructure` (`Outputs`, `Derivatives`, `InitialUnknowns`).
//! * [`ModelDescription`] and its children are plain data types mirroring the XSD
//!   (module [`model`]); they derive `serde::Deserialize` for quick-xml, which is the
//!   reader ([`ModelDescription::from_xml_str`]).
//! * The writer ([`ModelDescription::to_xml_string`], module [`mod@write`]) is a
//!   hand-written quick-xml event writer, because it must emit elements *and
//!   attributes* in XSD order, omit empty sections the XSD forbids, keep
//!   `dependencies=""`, and format floats so that they round-trip exactly.
//! * The GUID ([`ModelDescription::guid`], module [`mod@guid`]) is a 128-bit FNV-1a hash of
//!   the canonical XML without guid and timestamp: deterministic, and it changes
//!   whenever anything in the table or metadata changes.
//! * [`documentation::variables_html`] renders the table as a self-contained HTML page.
//!
//! # Example
//!
//! ```
//! use ves_modeldescription::*;
//!
//! let mut meta = FmuMeta::new("Demo", "demo");
//! meta.unit_definitions.push(Unit::new("m", BaseUnit { m: 1, ..BaseUnit::default() }));
//! let vars = vec![VarSpec {
//!     name: "x".into(),
//!     value_reference: 0,
//!     causality: Causality::Output,
//!     variability: Variability::Continuous,
//!     initial: None,
//!     ty: VarType::Real { start: None, unit: Some("m".into()), min: None, max: None,
//!                         nominal: None, derivative_of: None },
//!     description: "position".into(),
//!     dependencies: Some(vec![]),
//! }];
//! let md = ModelDescription::from_table(&meta, &vars).unwrap();
//! let xml = md.to_xml_string().unwrap();
//! assert!(xml.contains(r#"<Unknown index="1" dependencies=""/>"#));
//! assert_eq!(ModelDescription::from_xml_str(&xml).unwrap(), md);
//! assert!(md.guid().starts_with('{'));
//! ```
#![forbid(unsafe_code)]
#![warn(missing_debug_implementations)]

mod build;
pub mod documentation;
pub mod error;
pub mod fmi3;
pub mod guid;
pub mod meta;
pub mod model;
pub mod names;
pub mod table;
pub mod write;

pub use documentation::variables_html;
pub use error::Error;
pub use meta::{CoSimulationCaps, FmuMeta, ModelExchangeCaps};
pub use model::{
    BaseUnit, BooleanVar, CoSimulation, DefaultExperiment, DependencyKind, DisplayUnit, Empty,
    IntegerTypeDef, IntegerVar, LogCategory, ModelDescription, ModelExchange, ModelStructure,
    NamingConvention, RealTypeDef, RealVar, ScalarType, ScalarVariable, SimpleType, SimpleTypeKind,
    StringVar, Unit, Unknown,
};
pub use table::{BaseType, Causality, Initial, VarSpec, VarType, Variability};
pub use write::format_f64;
