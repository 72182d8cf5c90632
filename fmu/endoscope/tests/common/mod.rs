//! Shared harness of the FMU tests: builds the `VesEndoscope` binary with the same cargo,
//! target directory and profile as the running test, packages the `.fmu` (the real packaging
//! code), imports it through the `fmi` crate and captures the FMU's log messages.
#![allow(dead_code)]

use std::path::PathBuf;
use std::sync::{Mutex, Once, OnceLock};

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{Common, InstanceCS, InstanceME};
use fmi::traits::FmiInstance;
use ves_endoscope_fmu::package;

pub use ves_endoscope_fmu::vars::{self, vr};

/// The packaged FMU, built once per test binary.
pub fn fmu_path() -> PathBuf {
    static P: OnceLock<PathBuf> = OnceLock::new();
    P.get_or_init(|| package::build_for_tests("test").expect("build and package the FMU"))
        .clone()
}

/// A fresh import (own temporary directory, own copy of the shared library).
pub fn import() -> Fmi2Import {
    init_log();
    fmi::import::from_path(fmu_path()).expect("import VesEndoscope.fmu")
}

/// One import shared by the tests of a binary.
pub fn shared_import() -> &'static Fmi2Import {
    static I: OnceLock<Fmi2Import> = OnceLock::new();
    I.get_or_init(import)
}

pub fn cs(name: &str) -> InstanceCS {
    shared_import()
        .instantiate_cs(name, false, true)
        .expect("instantiate CS")
}

pub fn me(name: &str) -> InstanceME {
    shared_import()
        .instantiate_me(name, false, true)
        .expect("instantiate ME")
}

/// setupExperiment + enter/exit initialization.
pub fn init<I: FmiInstance>(inst: &mut I, start: f64, stop: Option<f64>) {
    inst.enter_initialization_mode(None, start, stop)
        .expect("setup + enter initialization");
    inst.exit_initialization_mode()
        .expect("exit initialization");
}

pub fn get1<I: Common>(inst: &mut I, r: u32) -> f64 {
    let mut v = [0.0];
    inst.get_real(&[r], &mut v).expect("get_real");
    v[0]
}

pub fn get_int<I: Common>(inst: &mut I, r: u32) -> i32 {
    let mut v = [0];
    inst.get_integer(&[r], &mut v).expect("get_integer");
    v[0]
}

pub fn set_scenario<I: Common>(inst: &mut I, name: &str) {
    inst.set_string(&[vr::SCENARIO], &[std::ffi::CString::new(name).unwrap()])
        .expect("set scenario");
}

/// The outputs compared by the bit-for-bit tests.
pub fn output_refs() -> Vec<u32> {
    let mut v = vec![
        vr::HANDLE_FORCE,
        vr::HANDLE_TORQUE,
        vr::INSERTION_DEPTH_ACTUAL,
        vr::ROLL_ANGLE_ACTUAL,
        vr::MAX_CONTACT_FORCE,
        vr::COLON_AXIAL_FORCE,
        vr::ELASTIC_ENERGY,
    ];
    v.extend(vr::TIP_POSITION..vr::TIP_POSITION + 6);
    v.extend(vr::HANDLE_WRENCH..vr::HANDLE_WRENCH + 6);
    v.extend(vr::CONTACT_FORCE..vr::CONTACT_FORCE + 6); // the 6 nodes of the shipped scenarios
    v
}

/// The Real outputs of [`output_refs`], then the Integer outputs (contact count, solver
/// iterations and status) as f64.
pub fn get_outputs<I: Common>(inst: &mut I) -> Vec<f64> {
    let refs = output_refs();
    let mut v = vec![0.0; refs.len()];
    inst.get_real(&refs, &mut v).expect("get outputs");
    let ints = [vr::CONTACT_COUNT, vr::SOLVER_ITERATIONS, vr::SOLVER_STATUS];
    let mut n = [0; 3];
    inst.get_integer(&ints, &mut n)
        .expect("get Integer outputs");
    v.extend(n.iter().map(|&x| f64::from(x)));
    v
}

/// Bitwise comparison of two output records.
pub fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

// ---- log capture (the fmi crate forwards FMU messages to `log`, target = instance name) ----

struct Capture;

static LOG: Mutex<Vec<(String, String)>> = Mutex::new(Vec::new());

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata<'_>) -> bool {
        true
    }
    fn log(&self, record: &log::Record<'_>) {
        if record.module_path() == Some("logger") {
            LOG.lock()
                .unwrap()
                .push((record.target().to_owned(), record.args().to_string()));
        } else if record.module_path() == Some("fmu") {
            // The FMI 3.0 importer's callback: target = category, no instance name.
            LOG.lock()
                .unwrap()
                .push((FMI3.to_owned(), record.args().to_string()));
        }
    }
    fn flush(&self) {}
}

pub fn init_log() {
    static O: Once = Once::new();
    O.call_once(|| {
        log::set_boxed_logger(Box::new(Capture)).expect("logger");
        log::set_max_level(log::LevelFilter::Trace);
    });
}

/// The instance name under which [`messages`] files what FMI 3.0 instances logged (the `fmi`
/// crate's FMI 3.0 importer does not pass the instance name on).
pub const FMI3: &str = "<fmi3>";

/// Messages logged so far by the instance called `name`.
pub fn messages(name: &str) -> Vec<String> {
    LOG.lock()
        .unwrap()
        .iter()
        .filter(|(t, _)| t == name)
        .map(|(_, m)| m.clone())
        .collect()
}
