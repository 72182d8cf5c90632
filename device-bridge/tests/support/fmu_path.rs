//! Locating the packaged `VesEndoscope.fmu` for the tests and the loop-timing bench.
//!
//! `VES_ENDOSCOPE_FMU=/path/to/VesEndoscope.fmu` uses that file; otherwise the FMU binary is
//! built with the same cargo, target directory and profile as the running executable
//! (`<target>/<profile>/deps/x` for tests, `<target>/<profile>/deps/x` for benches too) by the
//! endoscope crate's own packaging code, and packaged under `<target>/fmu-test/<profile>/`.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use ves_endoscope_fmu::package;

/// `(target dir, profile dir name)` of the running executable.
fn target_and_profile() -> (PathBuf, String) {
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

/// The packaged FMU (built once per process).
pub fn endoscope_fmu() -> PathBuf {
    static P: OnceLock<PathBuf> = OnceLock::new();
    P.get_or_init(|| {
        if let Some(p) = std::env::var_os("VES_ENDOSCOPE_FMU") {
            return PathBuf::from(p);
        }
        let (target, profile) = target_and_profile();
        // Benches run from the release profile (`bench` builds into `release`).
        let lib = package::cargo_build(&profile, &target, true).expect("build the FMU binary");
        let out = target
            .join("fmu-test")
            .join(&profile)
            .join(format!("VesEndoscope-bridge-{}.fmu", std::process::id()));
        package::build_fmu(&lib, &out).expect("package the FMU");
        out
    })
    .clone()
}
