//! Runs the fmpy suite (`tests/python/run.sh`: venv with fmpy 0.3.32, release build of `ves`
//! and the FMU, validation and simulation checks). Ignored by default because it installs
//! Python packages (network) and builds in release: `cargo test -p ves-endoscope-fmu --test
//! python -- --ignored`.

use std::path::Path;
use std::process::Command;

#[test]
#[ignore = "needs network for pip and a release build; run with --ignored"]
fn fmpy_suite() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let st = Command::new("bash")
        .arg(root.join("tests/python/run.sh"))
        .current_dir(&root)
        .status()
        .expect("run tests/python/run.sh");
    assert!(st.success(), "fmpy suite failed");
}
