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

use ves_fmi_export::package::{perr, ArchiveReport, FmuArchive, FmuPackage};
use ves_fmi_export::{FmuKind, FmuModel, InstantiateContext, Logger, StepResult};

use crate::vars;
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
    (
        DEFORMABLE_EXAMPLE,
        include_str!("../resources/deformable_bend.toml"),
    ),
    (ADULT_EXAMPLE, ves_physics::scenario::ADULT_SCENARIO_TOML),
];

/// The adult colonoscopy of `ves run` (77 nodes, a deformable colon; co-simulation only). Its
/// scripted expert is a program of `ves run`: in the FMU the inputs drive the scope.
pub const ADULT_EXAMPLE: &str = "adult_colonoscopy.toml";

/// The shipped example with a deformable colon (`[colon.body]`; co-simulation only).
pub const DEFORMABLE_EXAMPLE: &str = "deformable_bend.toml";

/// The text of the shipped example scenario `name` (see [`EXAMPLE_SCENARIOS`]).
#[must_use]
pub fn example_scenario(name: &str) -> Option<&'static str> {
    EXAMPLE_SCENARIOS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, t)| *t)
}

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
    "max_contact_force",
    "colon_axial_force",
];

pub use ves_fmi_export::package::PackageError;

/// How `VesEndoscope.fmu` is built (`cargo build -p ves-endoscope-fmu --lib`) and packaged.
pub const PACKAGE: FmuPackage = FmuPackage {
    model_identifier: vars::MODEL_IDENTIFIER,
    crate_name: "ves-endoscope-fmu",
    lib_stem: "ves_endoscope_fmu",
    features: &[],
    guid: vars::guid,
    archive,
};

/// Sampling interval of the reference result \[s\].
pub const REFERENCE_INTERVAL: f64 = 0.1;

/// The reference result of the default experiment as CSV (`time` + [`REFERENCE_VARIABLES`]),
/// computed by stepping the model in-process from `DEFAULT_START` to `DEFAULT_STOP` with
/// communication step [`REFERENCE_INTERVAL`].
pub fn reference_csv() -> Result<String, PackageError> {
    let names = REFERENCE_VARIABLES;
    let refs: Vec<usize> = names
        .iter()
        .map(|n| {
            vars::table()
                .row_by_name(n)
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
    let n_steps = ((vars::DEFAULT_STOP - vars::DEFAULT_START) / REFERENCE_INTERVAL).round() as u64;
    let mut t = vars::DEFAULT_START;
    for i in 0..=n_steps {
        let _ = write!(csv, "{t}");
        for r in &refs {
            let _ = write!(csv, ",{}", vars::table().get_real(&mut m, *r).map_err(e)?);
        }
        csv.push('\n');
        if i == n_steps {
            break;
        }
        let next = vars::DEFAULT_START + (i + 1) as f64 * REFERENCE_INTERVAL;
        match m.do_step(t, next - t).map_err(e)? {
            StepResult::Ok => {}
            other => return Err(perr(format!("reference run: step at t = {t}: {other:?}"))),
        }
        t = next;
    }
    Ok(csv)
}

/// The archive description: modelDescription.xml, the binary `library`
/// (`libves_endoscope_fmu.so`), documentation, reference result and scenarios.
pub fn archive(library: &Path) -> Result<FmuArchive, PackageError> {
    let mut a = FmuArchive::new(
        vars::MODEL_IDENTIFIER,
        vars::model_description_xml(),
        library,
    )
    .with_file("documentation/index.html", vars::documentation_html())
    .with_file(format!("documentation/{REFERENCE_CSV}"), reference_csv()?)
    .with_file(
        "resources/default.toml",
        ves_physics::scenario::FIG12_SCENARIO_TOML,
    );
    for (name, text) in EXAMPLE_SCENARIOS {
        a = a.with_file(format!("resources/{name}"), *text);
    }
    Ok(a)
}

/// The FMI 3.0 VesEndoscope (`ves fmu build --fmi 3`): the same binary (it exports the
/// `fmi3*` API beside the `fmi2*` one), the FMI 3.0 modelDescription.xml of the same table
/// (arrays as array variables, `instantiationToken` = the FMI 2.0 GUID), the binary under
/// `binaries/x86_64-linux/`, the FMI 3.0 variables as documentation, the same reference result
/// and scenarios.
pub fn archive_fmi3(library: &Path) -> Result<FmuArchive, PackageError> {
    let xml = vars::table()
        .model_description_xml_fmi3()
        .map_err(|e| perr(format!("FMI 3.0 modelDescription.xml: {e}")))?;
    Ok(archive(library)?.into_fmi3(xml).replacing_file(
        "documentation/index.html",
        vars::table().documentation_html_fmi3("VesEndoscope FMU (FMI 3.0): model variables"),
    ))
}

/// The scenario-exact FMU of [`scenario_archive`] as FMI 3.0 (`ves fmu build --fmi 3
/// --scenario FILE`).
pub fn scenario_archive_fmi3(
    library: &Path,
    scenario_text: &str,
) -> Result<FmuArchive, PackageError> {
    let v = vars::baked(scenario_text).map_err(perr)?;
    let xml = v
        .table
        .model_description_xml_fmi3()
        .map_err(|e| perr(format!("FMI 3.0 modelDescription.xml: {e}")))?;
    let name = v.layout.scenario().name.clone();
    Ok(scenario_archive(library, scenario_text)?
        .into_fmi3(xml)
        .replacing_file(
            "documentation/index.html",
            v.table.documentation_html_fmi3(&format!(
                "VesEndoscope FMU (FMI 3.0) for \"{name}\": model variables"
            )),
        ))
}

/// A scenario-exact FMU (`ves fmu build --scenario FILE`): the same binary, the table of
/// the scenario TOML `scenario_text` (exactly its nodes as states and per-node outputs, its
/// start values and default experiment, no `scenario` parameter), the scenario itself as
/// `resources/baked_scenario.toml` (the binary reads it at `fmi2Instantiate` to know its
/// table), documentation. No reference result (it would need a run of the whole scenario at
/// packaging time).
pub fn scenario_archive(library: &Path, scenario_text: &str) -> Result<FmuArchive, PackageError> {
    let v = vars::baked(scenario_text).map_err(perr)?;
    let xml = v
        .table
        .model_description_xml()
        .map_err(|e| perr(format!("modelDescription.xml: {e}")))?;
    let name = v.layout.scenario().name.clone();
    Ok(FmuArchive::new(vars::MODEL_IDENTIFIER, xml, library)
        .with_file(
            "documentation/index.html",
            v.table
                .documentation_html(&format!("VesEndoscope FMU for \"{name}\": model variables")),
        )
        .with_file(format!("resources/{}", vars::BAKED_SCENARIO), scenario_text))
}

/// Writes the scenario-exact FMU of [`scenario_archive`] to `out`; returns its GUID with the
/// report.
pub fn build_scenario_fmu(
    library: &Path,
    scenario_text: &str,
    out: &Path,
) -> Result<(ArchiveReport, &'static str), PackageError> {
    build_scenario_fmu_version(library, scenario_text, out, false)
}

/// [`build_scenario_fmu`], as FMI 3.0 if `fmi3` ([`scenario_archive_fmi3`]).
pub fn build_scenario_fmu_version(
    library: &Path,
    scenario_text: &str,
    out: &Path,
    fmi3: bool,
) -> Result<(ArchiveReport, &'static str), PackageError> {
    let a = if fmi3 {
        scenario_archive_fmi3(library, scenario_text)?
    } else {
        scenario_archive(library, scenario_text)?
    };
    let r = a.write(out)?;
    let guid = vars::baked(scenario_text).map_err(perr)?.table.guid();
    Ok((r, guid))
}

/// For tests and benches: [`FmuPackage::build_for_tests`] of [`PACKAGE`].
pub fn build_for_tests(tag: &str) -> Result<PathBuf, PackageError> {
    PACKAGE.build_for_tests(tag)
}

/// For tests: the FMI 3.0 FMU ([`archive_fmi3`]) of the binary built as in
/// [`build_for_tests`], at `<target>/fmu-test/<profile>/VesEndoscope-<tag>-<pid>.fmu`.
pub fn build_fmi3_for_tests(tag: &str) -> Result<PathBuf, PackageError> {
    let (target, profile) = ves_fmi_export::package::exe_target_and_profile();
    let lib = PACKAGE.cargo_build(&profile, &target, true)?;
    let out =
        ves_fmi_export::package::test_output(&target, &profile, PACKAGE.model_identifier, tag);
    archive_fmi3(&lib)?.write(&out)?;
    Ok(out)
}
