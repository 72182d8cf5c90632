//! Locating the packaged `VesEndoscope.fmu` for the tests and the loop-timing bench.
//!
//! `VES_ENDOSCOPE_FMU=/path/to/VesEndoscope.fmu` uses that file; otherwise the FMU binary is
//! built with the same cargo, target directory and profile as the running executable by the
//! endoscope crate's own packaging code
//! ([`ves_endoscope_fmu::package::build_for_tests`]), under `<target>/fmu-test/<profile>/`.

use std::path::PathBuf;
use std::sync::OnceLock;

/// The packaged FMU (built once per process).
pub fn endoscope_fmu() -> PathBuf {
    static P: OnceLock<PathBuf> = OnceLock::new();
    P.get_or_init(|| {
        if let Some(p) = std::env::var_os("VES_ENDOSCOPE_FMU") {
            return PathBuf::from(p);
        }
        ves_endoscope_fmu::package::build_for_tests("bridge").expect("build and package the FMU")
    })
    .clone()
}
