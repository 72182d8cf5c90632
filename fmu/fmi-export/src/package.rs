//! Packaging shared by every FMU of the workspace: the deterministic `.fmu` zip writer, the
//! `cargo build -p <crate> --lib` helper and the workspace / target-directory helpers.
//!
//! An FMU crate describes its archive as an [`FmuArchive`] (model identifier, the
//! modelDescription.xml text, the built shared library and any extra files) and calls
//! [`FmuArchive::write`]. The archive is a deterministic zip: entries sorted by name,
//! timestamps fixed at 1980-01-01 00:00, permissions 0644 (0755 for the binary), deflate; it is
//! written to a temporary file and renamed, so a reader never sees a half-written `.fmu`.
//!
//! ```text
//! modelDescription.xml
//! binaries/linux64/<modelIdentifier>.so     copied from the cargo-built cdylib
//!   (binaries/x86_64-linux/… for FMI 3.0, [`FmuArchive::into_fmi3`])
//! <extra files: documentation/…, resources/…>
//! ```

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

/// Error of a packaging step (message says what and where).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PackageError(pub String);

impl std::fmt::Display for PackageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for PackageError {}

/// A [`PackageError`] with `msg`.
pub fn perr(msg: impl Into<String>) -> PackageError {
    PackageError(msg.into())
}

/// Platform directory of the FMI 2.0 binary.
pub const FMI2_PLATFORM: &str = "linux64";
/// Platform directory of the FMI 3.0 binary (platform tuple `<arch>-<sys>`).
pub const FMI3_PLATFORM: &str = "x86_64-linux";

/// One archive entry: `(name, bytes, unix mode)`.
pub type Entry = (String, Vec<u8>, u32);

/// Everything an `.fmu` archive contains.
#[derive(Debug, Clone)]
pub struct FmuArchive {
    /// `modelIdentifier`: names `binaries/linux64/<id>.so`.
    pub model_identifier: String,
    /// Text of `modelDescription.xml`.
    pub model_description_xml: String,
    /// The built shared library (e.g. `target/release/libves_rig_fmu.so`).
    pub library: PathBuf,
    /// Further files (documentation, resources) as `(name, bytes, mode)`.
    pub extra: Vec<Entry>,
    /// The platform directory of the binary: `linux64` (FMI 2.0) or `x86_64-linux` (the
    /// FMI 3.0 platform tuple).
    pub platform: &'static str,
}

/// What [`FmuArchive::write`] wrote.
#[derive(Debug, Clone)]
pub struct ArchiveReport {
    /// The `.fmu` file.
    pub path: PathBuf,
    /// Its size in bytes.
    pub bytes: u64,
    /// Entry names, sorted.
    pub entries: Vec<String>,
}

impl FmuArchive {
    /// An archive with modelDescription.xml and the binary only.
    pub fn new(model_identifier: &str, model_description_xml: String, library: &Path) -> Self {
        FmuArchive {
            model_identifier: model_identifier.into(),
            model_description_xml,
            library: library.to_owned(),
            extra: Vec::new(),
            platform: FMI2_PLATFORM,
        }
    }

    /// The same archive as an FMI 3.0 FMU: `model_description_xml` (FMI 3.0) instead of the
    /// FMI 2.0 one, the binary under `binaries/x86_64-linux/`.
    pub fn into_fmi3(mut self, model_description_xml: String) -> Self {
        self.model_description_xml = model_description_xml;
        self.platform = FMI3_PLATFORM;
        self
    }

    /// Replaces the file `name` (or adds it, mode 0644).
    pub fn replacing_file(mut self, name: &str, bytes: impl Into<Vec<u8>>) -> Self {
        self.extra.retain(|e| e.0 != name);
        self.with_file(name, bytes)
    }

    /// Adds a file (mode 0644), e.g. `documentation/index.html` or `resources/x.toml`.
    pub fn with_file(mut self, name: impl Into<String>, bytes: impl Into<Vec<u8>>) -> Self {
        self.extra.push((name.into(), bytes.into(), 0o644));
        self
    }

    /// All entries (modelDescription.xml, the binary, the extras), sorted by name. Fails if
    /// the library cannot be read or two entries have the same name.
    pub fn entries(&self) -> Result<Vec<Entry>, PackageError> {
        let so = std::fs::read(&self.library).map_err(|err| {
            perr(format!(
                "cannot read FMU binary {}: {err}",
                self.library.display()
            ))
        })?;
        let mut entries: Vec<Entry> = vec![
            (
                "modelDescription.xml".into(),
                self.model_description_xml.clone().into_bytes(),
                0o644,
            ),
            (
                format!("binaries/{}/{}.so", self.platform, self.model_identifier),
                so,
                0o755,
            ),
        ];
        entries.extend(self.extra.iter().cloned());
        entries.sort_by(|a, b| a.0.cmp(&b.0));
        if let Some(w) = entries.windows(2).find(|w| w[0].0 == w[1].0) {
            return Err(perr(format!("duplicate archive entry {}", w[0].0)));
        }
        Ok(entries)
    }

    /// Writes the archive to `out` (parent directories created; via `<out>.tmp` and rename).
    pub fn write(&self, out: &Path) -> Result<ArchiveReport, PackageError> {
        let entries = self.entries()?;
        write_zip(&entries, out)?;
        let bytes = std::fs::metadata(out).map(|m| m.len()).unwrap_or(0);
        Ok(ArchiveReport {
            path: out.to_owned(),
            bytes,
            entries: entries.into_iter().map(|e| e.0).collect(),
        })
    }
}

/// How one FMU of the workspace is built and packaged: read by `ves fmu build`, the tests and
/// the benches, so every FMU is built the same way.
#[derive(Debug, Clone, Copy)]
pub struct FmuPackage {
    /// `modelIdentifier` (names the binary and the default output `<id>.fmu`).
    pub model_identifier: &'static str,
    /// Cargo package of the FMU crate.
    pub crate_name: &'static str,
    /// Stem of the shared library cargo builds (`lib<stem>.so`).
    pub lib_stem: &'static str,
    /// Cargo features the binary needs (e.g. `export`, which emits the `fmi2*` symbols of a
    /// crate whose rlib is also linked into other binaries).
    pub features: &'static [&'static str],
    /// The GUID of the FMU's table.
    pub guid: fn() -> &'static str,
    /// The archive for a built library.
    pub archive: fn(&Path) -> Result<FmuArchive, PackageError>,
}

impl FmuPackage {
    /// Runs `cargo build -p <crate> --lib` (with the features) for `profile` in `target_dir`;
    /// returns the built library.
    pub fn cargo_build(
        &self,
        profile: &str,
        target_dir: &Path,
        quiet: bool,
    ) -> Result<PathBuf, PackageError> {
        cargo_build_features(
            self.crate_name,
            self.lib_stem,
            self.features,
            profile,
            target_dir,
            quiet,
        )
    }

    /// The shared library cargo builds into `<target>/<profile_dir>/`.
    pub fn library_path(&self, target_dir: &Path, profile_dir: &str) -> PathBuf {
        library_path(target_dir, profile_dir, self.lib_stem)
    }

    /// `<target dir>/fmu/<id>.fmu`.
    pub fn default_output(&self, target_dir: &Path) -> PathBuf {
        default_output(target_dir, self.model_identifier)
    }

    /// Writes the `.fmu` for the built `library` to `out`.
    pub fn build_fmu(&self, library: &Path, out: &Path) -> Result<ArchiveReport, PackageError> {
        (self.archive)(library)?.write(out)
    }

    /// For tests and benches: builds the binary with the cargo target directory and profile
    /// of the running executable and packages it as
    /// `<target>/fmu-test/<profile>/<id>-<tag>-<pid>.fmu`.
    pub fn build_for_tests(&self, tag: &str) -> Result<PathBuf, PackageError> {
        let (target, profile) = exe_target_and_profile();
        let lib = self.cargo_build(&profile, &target, true)?;
        let out = test_output(&target, &profile, self.model_identifier, tag);
        self.build_fmu(&lib, &out)?;
        Ok(out)
    }
}

/// Writes `entries` (in the given order) as a deterministic zip to `out`, via a temporary
/// file and rename.
pub fn write_zip(entries: &[Entry], out: &Path) -> Result<(), PackageError> {
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir)
            .map_err(|e| perr(format!("cannot create {}: {e}", dir.display())))?;
    }
    // A temporary name of this process next to the output, renamed into place when complete:
    // readers never see a partial archive, and concurrent writers do not share a file.
    let tmp = {
        let mut name = out.file_name().unwrap_or_default().to_os_string();
        name.push(format!(".{}.tmp", std::process::id()));
        out.with_file_name(name)
    };
    let file = std::fs::File::create(&tmp)
        .map_err(|e| perr(format!("cannot create {}: {e}", tmp.display())))?;
    let mut zip = ZipWriter::new(std::io::BufWriter::new(file));
    let zerr = |e: zip::result::ZipError| perr(format!("writing {}: {e}", tmp.display()));
    for (name, data, mode) in entries {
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
    })
}

/// Root of the cargo workspace (this crate is `fmu/fmi-export`, two levels below it).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .expect("fmu/fmi-export is two levels below the workspace root")
        .to_owned()
}

/// The cargo target directory: `CARGO_TARGET_DIR` if set (relative = to the workspace root),
/// else `<workspace>/target`.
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

/// Default output path of an FMU: `<target dir>/fmu/<model_identifier>.fmu`.
pub fn default_output(target_dir: &Path, model_identifier: &str) -> PathBuf {
    target_dir
        .join("fmu")
        .join(format!("{model_identifier}.fmu"))
}

/// Path of the shared library `lib_stem` (e.g. `ves_rig_fmu`) cargo builds into the profile
/// directory `profile_dir` ("debug", "release", ...).
pub fn library_path(target_dir: &Path, profile_dir: &str, lib_stem: &str) -> PathBuf {
    target_dir.join(profile_dir).join(format!(
        "{}{lib_stem}{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    ))
}

/// Runs `$CARGO build -p <crate_name> --lib` (`cargo` if `CARGO` is unset) for `profile`
/// ("release", "debug"/"dev", or a custom profile) in the given target directory and returns
/// the path of the built shared library `lib_stem`.
pub fn cargo_build(
    crate_name: &str,
    lib_stem: &str,
    profile: &str,
    target_dir: &Path,
    quiet: bool,
) -> Result<PathBuf, PackageError> {
    cargo_build_features(crate_name, lib_stem, &[], profile, target_dir, quiet)
}

/// [`cargo_build`] with `--features <features>` (e.g. the `export` feature that emits the
/// `fmi2*` symbols of a crate whose rlib is also linked into other binaries).
pub fn cargo_build_features(
    crate_name: &str,
    lib_stem: &str,
    features: &[&str],
    profile: &str,
    target_dir: &Path,
    quiet: bool,
) -> Result<PathBuf, PackageError> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(&cargo);
    cmd.args(["build", "-p", crate_name, "--lib"])
        .env("CARGO_TARGET_DIR", target_dir)
        .current_dir(workspace_root());
    if !features.is_empty() {
        cmd.arg("--features").arg(features.join(","));
    }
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
            "cargo build -p {crate_name} ({profile}) failed: {st}"
        )));
    }
    let lib = library_path(target_dir, dir, lib_stem);
    if !lib.exists() {
        return Err(perr(format!(
            "cargo succeeded but {} is missing",
            lib.display()
        )));
    }
    Ok(lib)
}

/// `(target dir, profile dir name)` of the running executable, for tests and benches that
/// build an FMU with the same cargo profile and target directory as themselves (test and
/// bench binaries live in `<target>/<profile>/deps/`).
pub fn exe_target_and_profile() -> (PathBuf, String) {
    let exe = std::env::current_exe().expect("current_exe");
    let profile_dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("executable lives in <target>/<profile>/deps");
    let target = profile_dir.parent().expect("target dir").to_owned();
    let profile = profile_dir
        .file_name()
        .and_then(|s| s.to_str())
        .expect("profile dir name")
        .to_owned();
    (target, profile)
}

/// Where a test binary packages its copy of an FMU:
/// `<target>/fmu-test/<profile>/<model_identifier>-<tag>-<pid>.fmu`.
pub fn test_output(target: &Path, profile: &str, model_identifier: &str, tag: &str) -> PathBuf {
    target.join("fmu-test").join(profile).join(format!(
        "{model_identifier}-{tag}-{}.fmu",
        std::process::id()
    ))
}

/// The text a file-valued String parameter names, resolved the way every VES FMU resolves
/// them: `""` = `embedded` (the default shipped in the binary), an absolute path as given,
/// anything else a file in the FMU's `resources/` directory (`resource_dir`, from
/// `fmuResourceLocation`). Errors name the parameter, the value and the path tried.
pub fn resource_text(
    parameter: &str,
    value: &str,
    resource_dir: Option<&Path>,
    embedded: &str,
) -> Result<String, String> {
    if value.is_empty() {
        return Ok(embedded.to_owned());
    }
    let p = Path::new(value);
    let path = if p.is_absolute() {
        p.to_owned()
    } else {
        match resource_dir {
            Some(dir) => dir.join(p),
            None => {
                return Err(format!(
                    "{parameter} \"{value}\" is a relative name, but the importer gave no \
                     usable fmuResourceLocation to resolve it in (pass an absolute path)"
                ))
            }
        }
    };
    std::fs::read_to_string(&path).map_err(|e| {
        format!(
            "{parameter} \"{value}\": cannot read {}: {e}",
            path.display()
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn archive_is_sorted_deterministic_and_rejects_duplicates() {
        let dir = std::env::temp_dir().join(format!("ves-pkg-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let lib = dir.join("libfake.so");
        std::fs::write(&lib, b"\x7fELF fake").unwrap();
        let mut a = FmuArchive {
            model_identifier: "Fake".into(),
            model_description_xml: "<fmiModelDescription/>".into(),
            library: lib.clone(),
            extra: vec![
                ("resources/b.txt".into(), b"b".to_vec(), 0o644),
                (
                    "documentation/index.html".into(),
                    b"<html/>".to_vec(),
                    0o644,
                ),
            ],
            platform: FMI2_PLATFORM,
        };
        let r1 = a.write(&dir.join("one.fmu")).unwrap();
        let r2 = a.write(&dir.join("two.fmu")).unwrap();
        assert_eq!(
            r1.entries,
            [
                "binaries/linux64/Fake.so",
                "documentation/index.html",
                "modelDescription.xml",
                "resources/b.txt"
            ]
        );
        assert_eq!(
            std::fs::read(&r1.path).unwrap(),
            std::fs::read(&r2.path).unwrap(),
            "same input, same bytes"
        );
        a.extra
            .push(("modelDescription.xml".into(), Vec::new(), 0o644));
        assert!(a
            .write(&dir.join("dup.fmu"))
            .unwrap_err()
            .0
            .contains("duplicate"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn resource_text_resolution() {
        assert_eq!(resource_text("p", "", None, "emb").unwrap(), "emb");
        let e = resource_text("rig_config", "x.toml", None, "").unwrap_err();
        assert!(e.contains("rig_config") && e.contains("relative"), "{e}");
        let dir = std::env::temp_dir().join(format!("ves-res-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("x.toml"), "a = 1").unwrap();
        assert_eq!(
            resource_text("p", "x.toml", Some(&dir), "").unwrap(),
            "a = 1"
        );
        let abs = dir.join("x.toml");
        assert_eq!(
            resource_text("p", abs.to_str().unwrap(), None, "").unwrap(),
            "a = 1"
        );
        let e = resource_text("p", "missing.toml", Some(&dir), "").unwrap_err();
        assert!(
            e.contains("missing.toml") && e.contains("cannot read"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
