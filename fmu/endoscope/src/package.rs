//! Packaging: the `VesEndoscope.fmu` archive.
//!
//! Layout (a deterministic zip: entries sorted by name, timestamps fixed at 1980-01-01 00:00,
//! permissions 0644 / 0755 for the binary, deflate):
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
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use ves_fmi_export::{FmuKind, FmuModel, InstantiateContext, Logger, StepResult};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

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

/// Error of the packaging step.
#[derive(Debug)]
pub struct PackageError(pub String);

impl std::fmt::Display for PackageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for PackageError {}

fn perr(msg: impl Into<String>) -> PackageError {
    PackageError(msg.into())
}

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

/// The files of the archive as `(name, bytes, mode)`, sorted by name.
pub fn archive_entries(library: &Path) -> Result<Vec<(String, Vec<u8>, u32)>, PackageError> {
    let so = std::fs::read(library).map_err(|err| {
        perr(format!(
            "cannot read FMU binary {}: {err}",
            library.display()
        ))
    })?;
    let mut entries: Vec<(String, Vec<u8>, u32)> = vec![
        (
            "modelDescription.xml".into(),
            vars::model_description_xml().into_bytes(),
            0o644,
        ),
        (
            format!("binaries/linux64/{}.so", vars::MODEL_IDENTIFIER),
            so,
            0o755,
        ),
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
        entries.push((format!("resources/{name}"), text.as_bytes().to_vec(), 0o644));
    }
    entries.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(entries)
}

/// Writes the FMU archive to `out` (via a temporary file and rename), from the built shared
/// library `library` (`libves_endoscope_fmu.so`).
pub fn build_fmu(library: &Path, out: &Path) -> Result<PackageReport, PackageError> {
    let entries = archive_entries(library)?;
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir)
            .map_err(|e| perr(format!("cannot create {}: {e}", dir.display())))?;
    }
    let tmp = out.with_extension("fmu.tmp");
    let file = std::fs::File::create(&tmp)
        .map_err(|e| perr(format!("cannot create {}: {e}", tmp.display())))?;
    let mut zip = ZipWriter::new(std::io::BufWriter::new(file));
    let zerr = |e: zip::result::ZipError| perr(format!("writing {}: {e}", tmp.display()));
    for (name, data, mode) in &entries {
        let opts = SimpleFileOptions::default()
            .compression_method(CompressionMethod::Deflated)
            .last_modified_time(DateTime::DEFAULT)
            .unix_permissions(*mode);
        zip.start_file(name.as_str(), opts).map_err(zerr)?;
        zip.write_all(data)
            .map_err(|e| perr(format!("writing {name}: {e}")))?;
    }
    let mut w = zip.finish().map_err(zerr)?;
    w.flush()
        .map_err(|e| perr(format!("writing {}: {e}", tmp.display())))?;
    drop(w);
    std::fs::rename(&tmp, out).map_err(|e| {
        perr(format!(
            "cannot move {} to {}: {e}",
            tmp.display(),
            out.display()
        ))
    })?;
    let bytes = std::fs::metadata(out).map(|m| m.len()).unwrap_or(0);
    Ok(PackageReport {
        path: out.to_owned(),
        bytes,
        entries: entries.into_iter().map(|e| e.0).collect(),
        guid: vars::guid().to_owned(),
    })
}

/// Root of the cargo workspace this crate belongs to.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .expect("fmu/endoscope is two levels below the workspace root")
        .to_owned()
}

/// The cargo target directory: `CARGO_TARGET_DIR` if set, else `<workspace>/target`.
pub fn target_dir() -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(d) if !d.is_empty() => {
            let p = PathBuf::from(d);
            if p.is_absolute() {
                p
            } else {
                workspace_root().join(p)
            }
        }
        _ => workspace_root().join("target"),
    }
}

/// Default output path: `<target dir>/fmu/VesEndoscope.fmu`.
pub fn default_output(target_dir: &Path) -> PathBuf {
    target_dir
        .join("fmu")
        .join(format!("{}.fmu", vars::MODEL_IDENTIFIER))
}

/// Path of the shared library cargo builds for `profile` ("debug", "release", ...).
pub fn library_path(target_dir: &Path, profile: &str) -> PathBuf {
    target_dir.join(profile).join(format!(
        "{}ves_endoscope_fmu{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    ))
}

/// Runs `$CARGO build -p ves-endoscope-fmu` (`cargo` if `CARGO` is unset) for `profile`
/// ("release", "debug"/"dev", or a custom profile) with the given target directory, and
/// returns the built library's path.
pub fn cargo_build(profile: &str, target_dir: &Path, quiet: bool) -> Result<PathBuf, PackageError> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(&cargo);
    cmd.args(["build", "-p", "ves-endoscope-fmu", "--lib"])
        .env("CARGO_TARGET_DIR", target_dir)
        .current_dir(workspace_root());
    if quiet {
        cmd.arg("--quiet");
    }
    let dir = match profile {
        "debug" | "dev" => "debug",
        "release" => {
            cmd.arg("--release");
            "release"
        }
        other => {
            cmd.args(["--profile", other]);
            other
        }
    };
    let st = cmd
        .status()
        .map_err(|e| perr(format!("cannot run {}: {e}", Path::new(&cargo).display())))?;
    if !st.success() {
        return Err(perr(format!(
            "cargo build -p ves-endoscope-fmu ({profile}) failed: {st}"
        )));
    }
    let lib = library_path(target_dir, dir);
    if !lib.exists() {
        return Err(perr(format!(
            "cargo succeeded but {} is missing",
            lib.display()
        )));
    }
    Ok(lib)
}
