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

/// Defines the accessors every VES FMU derives from its one variable table, in the module
/// that has `fn meta() -> FmuMeta` and `fn table() -> &'static [VarSpec]`:
/// `model_description()` (validated, built once), `guid()`, `model_description_xml()`,
/// `documentation_html()` (titled `$title`), plus a unit test that the table is valid, the XML
/// round-trips and the GUID is the one recomputed from the description.
///
/// ```text
/// ves_modeldescription::fmu_description!("VesRig", "VesRig FMU: model variables");
/// ```
#[macro_export]
macro_rules! fmu_description {
    ($model:literal, $title:expr) => {
        /// The model description (validated against the variable table, built once).
        pub fn model_description() -> &'static $crate::ModelDescription {
            static MD: ::std::sync::OnceLock<$crate::ModelDescription> =
                ::std::sync::OnceLock::new();
            MD.get_or_init(|| {
                $crate::ModelDescription::from_table(&meta(), table()).unwrap_or_else(|e| {
                    panic!(concat!($model, " variable table is invalid: {}"), e)
                })
            })
        }

        /// The GUID, derived from the model description (shared by the XML and the binary).
        pub fn guid() -> &'static str {
            model_description().guid()
        }

        /// modelDescription.xml text.
        pub fn model_description_xml() -> String {
            model_description()
                .to_xml_string()
                .unwrap_or_else(|e| panic!("cannot write modelDescription.xml: {e}"))
        }

        /// documentation/index.html text: the generated variables table.
        pub fn documentation_html() -> String {
            $crate::documentation::variables_html_titled($title, table())
        }

        #[cfg(test)]
        mod fmu_description_tests {
            #[test]
            fn table_is_valid_and_xml_round_trips() {
                let md = super::model_description();
                let xml = super::model_description_xml();
                assert_eq!(&$crate::ModelDescription::from_xml_str(&xml).unwrap(), md);
                assert_eq!(md.compute_guid().unwrap(), super::guid());
            }
        }
    };
}
