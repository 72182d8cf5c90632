//! Packaging: the `VesEndoscope.fmu` archive.
//!
//! Layout (a deterministic zip written by the shared [`ves_fmi_export::package`] writer:
//! entries sorted by name, timestamps fixed at 1980-01-01 00:00, permissions 0644 / 0755 for
//! the binary, deflate):
//!
//! ```text
//! modelDescription.xml
//! binaries/linux64/VesEndoscope.so         copied from libves_endoscope_fmu.so
//! documentation/index.html                 generated variables table
//! documentation/VesEndoscope_ref.csv       reference result of the default experiment
//! resources/default.toml                   the embedded default scenario
//! resources/<example>.toml                 example scenarios (fmu/endoscope/resources/)
//! ```
//!
//! The reference result is computed in-process by driving [`crate::Endoscope`] exactly as a
//! co-simulation master would (default experiment, default parameters), so it equals what the
//! binary produces.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use ves_fmi_export::package::{self as pkg, perr, FmuArchive};
use ves_fmi_export::{FmuKind, FmuModel, InstantiateContext, Logger, StepResult};

use crate::vars::{self, vr};
use crate::Endoscope;

/// Example scenarios shipped in `resources/` (besides `default.toml`).
pub const EXAMPLE_SCENARIOS: &[(&str, &str)] = &[
    (
        "motion_insertion.toml",
        include_str!("../resources/motion_insertion.toml"),
    ),
    (
        "roll_and_angulation.toml",
        include_str!("../resources/roll_and_angulation.toml"),
    ),
];

/// File name of the reference result inside `documentation/`.
pub const REFERENCE_CSV: &str = "VesEndoscope_ref.csv";

/// Variables written to the reference result (besides `time`).
pub const REFERENCE_VARIABLES: &[&str] = &[
    "handle_force",
    "handle_torque",
    "insertion_depth_actual",
    "roll_angle_actual",
    "tip_position[1]",
    "tip_position[2]",
    "tip_position[3]",
    "tip_direction[1]",
    "tip_direction[2]",
    "tip_direction[3]",
    "contact_count",
    "max_contact_force",
    "colon_axial_force",
];

pub use ves_fmi_export::package::PackageError;

/// Cargo package name of the FMU crate.
pub const CRATE_NAME: &str = "ves-endoscope-fmu";
/// Stem of the shared library cargo builds (`libves_endoscope_fmu.so`).
pub const LIB_STEM: &str = "ves_endoscope_fmu";

/// What [`build_fmu`] wrote.
#[derive(Debug, Clone)]
pub struct PackageReport {
    pub path: PathBuf,
    pub bytes: u64,
    pub entries: Vec<String>,
    pub guid: String,
}

/// The reference result of the default experiment as CSV (`time` + [`REFERENCE_VARIABLES`]),
/// computed by stepping the model in-process from `DEFAULT_START` to `DEFAULT_STOP` with
/// communication step `DEFAULT_STEP`.
pub fn reference_csv() -> Result<String, PackageError> {
    let names = REFERENCE_VARIABLES;
    let refs: Vec<u32> = names
        .iter()
        .map(|n| {
            vars::table()
                .iter()
                .find(|v| v.name == *n)
                .map(|v| v.value_reference)
                .ok_or_else(|| perr(format!("reference variable {n} is not in the table")))
        })
        .collect::<Result<_, _>>()?;
    let ctx = InstantiateContext {
        instance_name: "reference".into(),
        kind: FmuKind::CoSimulation,
        resource_dir: None,
        resource_location: None,
        visible: false,
        logger: Logger::null(),
    };
    let e = |x: ves_fmi_export::ModelError| perr(format!("reference run: {x}"));
    let mut m = Endoscope::instantiate(&ctx).map_err(e)?;
    m.setup_experiment(
        Some(vars::DEFAULT_TOLERANCE),
        vars::DEFAULT_START,
        Some(vars::DEFAULT_STOP),
    )
    .map_err(e)?;
    m.enter_initialization().map_err(e)?;
    m.exit_initialization().map_err(e)?;
    let mut csv = String::new();
    csv.push_str("\"time\"");
    for n in names {
        let _ = write!(csv, ",\"{n}\"");
    }
    csv.push('\n');
    let n_steps = ((vars::DEFAULT_STOP - vars::DEFAULT_START) / vars::DEFAULT_STEP).round() as u64;
    let mut t = vars::DEFAULT_START;
    for i in 0..=n_steps {
        let _ = write!(csv, "{t}");
        for r in &refs {
            let _ = write!(csv, ",{}", m.get_real(*r).map_err(e)?);
        }
        csv.push('\n');
        if i == n_steps {
            break;
        }
        let next = vars::DEFAULT_START + (i + 1) as f64 * vars::DEFAULT_STEP;
        match m.do_step(t, next - t).map_err(e)? {
            StepResult::Ok => {}
            other => return Err(perr(format!("reference run: step at t = {t}: {other:?}"))),
        }
        t = next;
    }
    // Sanity: the handle force output exists in the table.
    debug_assert!(refs.contains(&vr::HANDLE_FORCE));
    Ok(csv)
}

/// The archive description: modelDescription.xml, the binary `library`
/// (`libves_endoscope_fmu.so`), documentation, reference result and scenarios.
pub fn archive(library: &Path) -> Result<FmuArchive, PackageError> {
    let mut extra: Vec<(String, Vec<u8>, u32)> = vec![
        (
            "documentation/index.html".into(),
            vars::documentation_html().into_bytes(),
            0o644,
        ),
        (
            format!("documentation/{REFERENCE_CSV}"),
            reference_csv()?.into_bytes(),
            0o644,
        ),
        (
            "resources/default.toml".into(),
            ves_physics::scenario::DEFAULT_SCENARIO_TOML
                .as_bytes()
                .to_vec(),
            0o644,
        ),
    ];
    for (name, text) in EXAMPLE_SCENARIOS {
        extra.push((format!("resources/{name}"), text.as_bytes().to_vec(), 0o644));
    }
    Ok(FmuArchive {
        model_identifier: vars::MODEL_IDENTIFIER.into(),
        model_description_xml: vars::model_description_xml(),
        library: library.to_owned(),
        extra,
    })
}

/// The files of the archive as `(name, bytes, mode)`, sorted by name.
pub fn archive_entries(library: &Path) -> Result<Vec<(String, Vec<u8>, u32)>, PackageError> {
    archive(library)?.entries()
}

/// Writes the FMU archive to `out` (via a temporary file and rename), from the built shared
/// library `library` (`libves_endoscope_fmu.so`).
pub fn build_fmu(library: &Path, out: &Path) -> Result<PackageReport, PackageError> {
    let r = archive(library)?.write(out)?;
    Ok(PackageReport {
        path: r.path,
        bytes: r.bytes,
        entries: r.entries,
        guid: vars::guid().to_owned(),
    })
}

/// Root of the cargo workspace this crate belongs to.
pub fn workspace_root() -> PathBuf {
    pkg::workspace_root()
}

/// The cargo target directory: `CARGO_TARGET_DIR` if set, else `<workspace>/target`.
pub fn target_dir() -> PathBuf {
    pkg::target_dir()
}

/// Default output path: `<target dir>/fmu/VesEndoscope.fmu`.
pub fn default_output(target_dir: &Path) -> PathBuf {
    pkg::default_output(target_dir, vars::MODEL_IDENTIFIER)
}

/// Path of the shared library cargo builds for `profile` ("debug", "release", ...).
pub fn library_path(target_dir: &Path, profile: &str) -> PathBuf {
    pkg::library_path(target_dir, profile, LIB_STEM)
}

/// For tests and benches: builds the FMU binary with the cargo target directory and profile
/// of the running executable (`<target>/<profile>/deps/x`) and packages it as
/// `<target>/fmu-test/<profile>/VesEndoscope-<tag>-<pid>.fmu`.
pub fn build_for_tests(tag: &str) -> Result<PathBuf, PackageError> {
    let (target, profile) = pkg::exe_target_and_profile();
    let lib = cargo_build(&profile, &target, true)?;
    let out = pkg::test_output(&target, &profile, vars::MODEL_IDENTIFIER, tag);
    build_fmu(&lib, &out)?;
    Ok(out)
}

/// Runs `$CARGO build -p ves-endoscope-fmu` (`cargo` if `CARGO` is unset) for `profile`
/// ("release", "debug"/"dev", or a custom profile) with the given target directory, and
/// returns the built library's path.
pub fn cargo_build(profile: &str, target_dir: &Path, quiet: bool) -> Result<PathBuf, PackageError> {
    pkg::cargo_build(CRATE_NAME, LIB_STEM, profile, target_dir, quiet)
}
