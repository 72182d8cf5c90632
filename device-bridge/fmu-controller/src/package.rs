//! Packaging of `VesController.fmu` with the shared writer of [`ves_fmi_export::package`]:
//!
//! ```text
//! modelDescription.xml
//! binaries/linux64/VesController.so   libves_controller_fmu.so built with `--features export`
//! documentation/index.html            generated variables table
//! resources/rig.toml                  the embedded default rig configuration
//! ```

use std::path::{Path, PathBuf};

use ves_fmi_export::package::{self as pkg, ArchiveReport, FmuArchive, PackageError};

use crate::vars;

/// Cargo package name.
pub const CRATE_NAME: &str = "ves-controller-fmu";
/// Stem of the shared library (`libves_controller_fmu.so`).
pub const LIB_STEM: &str = "ves_controller_fmu";

/// The archive description for the built library.
pub fn archive(library: &Path) -> FmuArchive {
    FmuArchive {
        model_identifier: vars::MODEL_IDENTIFIER.into(),
        model_description_xml: vars::model_description_xml(),
        library: library.to_owned(),
        extra: vec![
            (
                "documentation/index.html".into(),
                vars::documentation_html().into_bytes(),
                0o644,
            ),
            (
                "resources/rig.toml".into(),
                ves_device_bridge::config::DEFAULT_RIG_TOML
                    .as_bytes()
                    .to_vec(),
                0o644,
            ),
        ],
    }
}

/// Writes `VesController.fmu` to `out` from the built library.
pub fn build_fmu(library: &Path, out: &Path) -> Result<ArchiveReport, PackageError> {
    archive(library).write(out)
}

/// Builds the FMU binary (`cargo build -p ves-controller-fmu --lib --features export`).
pub fn cargo_build(profile: &str, target_dir: &Path, quiet: bool) -> Result<PathBuf, PackageError> {
    pkg::cargo_build_features(
        CRATE_NAME,
        LIB_STEM,
        &["export"],
        profile,
        target_dir,
        quiet,
    )
}

/// `<target dir>/fmu/VesController.fmu`.
pub fn default_output(target_dir: &Path) -> PathBuf {
    pkg::default_output(target_dir, vars::MODEL_IDENTIFIER)
}
