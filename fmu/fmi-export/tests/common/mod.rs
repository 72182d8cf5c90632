//! Shared harness: builds the `testmodel` example cdylib, loads it with `fmi-sys`'s
//! libloading binding and calls the C functions directly. Log messages reach the test through
//! fmi-sys's C variadic logger (`callback_logger_handler`, the same shape importers use) and
//! the `log` crate, keyed by instance name.
#![allow(dead_code, unsafe_code)]

use std::ffi::{c_char, CStr, CString};
use std::path::PathBuf;
use std::process::Command;
use std::ptr;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, Once, OnceLock};

pub use ves_fmi_export::ffi::sys::*;

pub const OK: fmi2Status = fmi2Status_fmi2OK;
pub const WARNING: fmi2Status = fmi2Status_fmi2Warning;
pub const DISCARD: fmi2Status = fmi2Status_fmi2Discard;
pub const ERROR: fmi2Status = fmi2Status_fmi2Error;
pub const FATAL: fmi2Status = fmi2Status_fmi2Fatal;
pub const ME: fmi2Type = fmi2Type_fmi2ModelExchange;
pub const CS: fmi2Type = fmi2Type_fmi2CoSimulation;

pub mod vr {
    pub const X: u32 = 0;
    pub const V: u32 = 1;
    pub const DER_X: u32 = 2;
    pub const DER_V: u32 = 3;
    pub const U: u32 = 4;
    pub const K: u32 = 5;
    pub const C: u32 = 6;
    pub const M: u32 = 7;
    pub const ENERGY: u32 = 8;
    pub const CROSSINGS: u32 = 0;
    pub const FAIL_MODE: u32 = 1;
    pub const POSITIVE: u32 = 0;
    pub const FLAG: u32 = 1;
    pub const LABEL: u32 = 0;
}

/// Path of the built test model, building it (once per test binary) with the same cargo,
/// target dir and profile as this test.
pub fn model_path() -> PathBuf {
    static P: OnceLock<PathBuf> = OnceLock::new();
    P.get_or_init(|| {
        let exe = std::env::current_exe().expect("current_exe");
        let profile_dir = exe
            .parent()
            .and_then(|d| d.parent())
            .expect("target/<profile>/deps");
        let target_dir = profile_dir.parent().expect("target dir");
        let profile = profile_dir
            .file_name()
            .unwrap()
            .to_str()
            .unwrap()
            .to_owned();
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let mut cmd = Command::new(cargo);
        cmd.args([
            "build",
            "--quiet",
            "-p",
            "ves-fmi-export",
            "--example",
            "testmodel",
        ])
        .env("CARGO_TARGET_DIR", target_dir)
        .current_dir(env!("CARGO_MANIFEST_DIR"));
        match profile.as_str() {
            "debug" => {}
            "release" => {
                cmd.arg("--release");
            }
            other => {
                cmd.args(["--profile", other]);
            }
        }
        let st = cmd.status().expect("run cargo build --example testmodel");
        assert!(st.success(), "building the testmodel example failed");
        let p = profile_dir.join("examples").join(format!(
            "{}testmodel{}",
            std::env::consts::DLL_PREFIX,
            std::env::consts::DLL_SUFFIX
        ));
        assert!(p.exists(), "{} missing", p.display());
        p
    })
    .clone()
}

pub fn fmu() -> &'static Fmi2Binding {
    static B: OnceLock<Fmi2Binding> = OnceLock::new();
    B.get_or_init(|| {
        init_log();
        // SAFETY: loading our own test cdylib; its initialisers are Rust std only.
        unsafe { Fmi2Binding::new(model_path()) }.expect("load testmodel")
    })
}

pub fn guid() -> String {
    let lib = library();
    // SAFETY: symbol defined by the test model with this signature.
    unsafe {
        let f: libloading::Symbol<unsafe extern "C" fn() -> *const c_char> =
            lib.get(b"testmodel_guid\0").expect("testmodel_guid");
        CStr::from_ptr(f()).to_str().unwrap().to_owned()
    }
}

/// A second handle on the same library (dlopen is reference counted).
pub fn library() -> &'static libloading::Library {
    static L: OnceLock<libloading::Library> = OnceLock::new();
    // SAFETY: as in `fmu`.
    L.get_or_init(|| unsafe { libloading::Library::new(model_path()) }.expect("load"))
}

// ---- log capture ----

pub struct Msg {
    pub instance: String,
    pub level: log::Level,
    pub text: String,
}

static MSGS: Mutex<Vec<Msg>> = Mutex::new(Vec::new());
static CAPTURE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(true);

/// Stop storing messages (they still go through the whole C logger path).
pub fn set_capture(on: bool) {
    CAPTURE.store(on, Ordering::Relaxed);
}

struct Capture;
impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, r: &log::Record) {
        if !CAPTURE.load(Ordering::Relaxed) {
            return;
        }
        MSGS.lock().unwrap().push(Msg {
            instance: r.target().to_owned(),
            level: r.level(),
            text: r.args().to_string(),
        });
    }
    fn flush(&self) {}
}

pub fn init_log() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        log::set_logger(&Capture).unwrap();
        log::set_max_level(log::LevelFilter::Trace);
    });
}

/// Messages logged so far by the instance `name`.
pub fn messages(name: &str) -> Vec<(log::Level, String)> {
    MSGS.lock()
        .unwrap()
        .iter()
        .filter(|m| m.instance == name)
        .map(|m| (m.level, m.text.clone()))
        .collect()
}

pub fn has_message(name: &str, needle: &str) -> bool {
    messages(name).iter().any(|(_, t)| t.contains(needle))
}

pub fn callbacks() -> *const fmi2CallbackFunctions {
    static CB: OnceLock<usize> = OnceLock::new();
    *CB.get_or_init(|| {
        let cb = Box::new(fmi2CallbackFunctions {
            logger: Some(ves_fmi_export::ffi::sys::logger::callback_logger_handler),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: ptr::null_mut(),
        });
        Box::into_raw(cb) as usize
    }) as *const fmi2CallbackFunctions
}

pub fn unique(prefix: &str) -> String {
    static N: AtomicUsize = AtomicUsize::new(0);
    format!("{prefix}-{}", N.fetch_add(1, Ordering::Relaxed))
}

// ---- instance wrapper ----

pub struct Inst {
    pub c: fmi2Component,
    pub name: String,
}

// SAFETY: an FMI instance may move between threads as long as one thread uses it at a time.
unsafe impl Send for Inst {}

impl Inst {
    pub fn try_new(kind: fmi2Type, name: &str, guid: &str, logging_on: bool) -> Option<Inst> {
        let n = CString::new(name).unwrap();
        let g = CString::new(guid).unwrap();
        // SAFETY: valid C strings and callbacks that outlive the instance.
        let c = unsafe {
            fmu().fmi2Instantiate(
                n.as_ptr(),
                kind,
                g.as_ptr(),
                c"file:///tmp/ves%20resources/".as_ptr(),
                callbacks(),
                0,
                logging_on as fmi2Boolean,
            )
        };
        (!c.is_null()).then(|| Inst {
            c,
            name: name.to_owned(),
        })
    }

    pub fn new(kind: fmi2Type, prefix: &str) -> Inst {
        Inst::try_new(kind, &unique(prefix), &guid(), false).expect("instantiate")
    }

    /// Instantiated, set up (start 0, stop `stop`) and initialised.
    pub fn initialized(kind: fmi2Type, prefix: &str, stop: Option<f64>) -> Inst {
        let i = Inst::new(kind, prefix);
        assert_eq!(i.setup(stop), OK);
        assert_eq!(i.enter_init(), OK);
        assert_eq!(i.exit_init(), OK);
        i
    }

    pub fn setup(&self, stop: Option<f64>) -> fmi2Status {
        // SAFETY: live instance.
        unsafe {
            fmu().fmi2SetupExperiment(
                self.c,
                0,
                0.0,
                0.0,
                stop.is_some() as fmi2Boolean,
                stop.unwrap_or(0.0),
            )
        }
    }
    pub fn enter_init(&self) -> fmi2Status {
        // SAFETY: live instance.
        unsafe { fmu().fmi2EnterInitializationMode(self.c) }
    }
    pub fn exit_init(&self) -> fmi2Status {
        // SAFETY: live instance.
        unsafe { fmu().fmi2ExitInitializationMode(self.c) }
    }
    pub fn reset(&self) -> fmi2Status {
        // SAFETY: live instance.
        unsafe { fmu().fmi2Reset(self.c) }
    }
    pub fn terminate(&self) -> fmi2Status {
        // SAFETY: live instance.
        unsafe { fmu().fmi2Terminate(self.c) }
    }
    pub fn step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: live instance.
        unsafe { fmu().fmi2DoStep(self.c, t, h, 1) }
    }
    pub fn get_real(&self, r: u32) -> f64 {
        let mut v = f64::NAN;
        // SAFETY: one vr, one output slot.
        let s = unsafe { fmu().fmi2GetReal(self.c, &r, 1, &mut v) };
        assert_eq!(s, OK, "fmi2GetReal({r})");
        v
    }
    pub fn set_real(&self, r: u32, v: f64) -> fmi2Status {
        // SAFETY: one vr, one value.
        unsafe { fmu().fmi2SetReal(self.c, &r, 1, &v) }
    }
    pub fn get_integer(&self, r: u32) -> i32 {
        let mut v = -1;
        // SAFETY: one vr, one output slot.
        let s = unsafe { fmu().fmi2GetInteger(self.c, &r, 1, &mut v) };
        assert_eq!(s, OK, "fmi2GetInteger({r})");
        v
    }
    pub fn set_integer(&self, r: u32, v: i32) -> fmi2Status {
        // SAFETY: one vr, one value.
        unsafe { fmu().fmi2SetInteger(self.c, &r, 1, &v) }
    }
    pub fn get_boolean_raw(&self, r: u32) -> fmi2Boolean {
        let mut v = -7;
        // SAFETY: one vr, one output slot.
        let s = unsafe { fmu().fmi2GetBoolean(self.c, &r, 1, &mut v) };
        assert_eq!(s, OK, "fmi2GetBoolean({r})");
        v
    }
    pub fn set_boolean_raw(&self, r: u32, v: fmi2Boolean) -> fmi2Status {
        // SAFETY: one vr, one value.
        unsafe { fmu().fmi2SetBoolean(self.c, &r, 1, &v) }
    }
    pub fn get_string(&self, r: u32) -> String {
        let mut p: fmi2String = ptr::null();
        // SAFETY: one vr, one output slot; the string is read before the next call.
        unsafe {
            assert_eq!(fmu().fmi2GetString(self.c, &r, 1, &mut p), OK);
            CStr::from_ptr(p).to_str().unwrap().to_owned()
        }
    }
    pub fn messages(&self) -> Vec<(log::Level, String)> {
        messages(&self.name)
    }
    pub fn has_message(&self, needle: &str) -> bool {
        has_message(&self.name, needle)
    }
}

impl Drop for Inst {
    fn drop(&mut self) {
        // SAFETY: instance created by fmi2Instantiate and freed only here.
        unsafe { fmu().fmi2FreeInstance(self.c) }
    }
}

/// Analytic free response of `x'' + c x' + k x = 0` (m = 1), x(0) = x0, v(0) = 0, underdamped.
pub fn analytic_x(t: f64, k: f64, c: f64, x0: f64) -> f64 {
    let w0 = k.sqrt();
    let zeta = c / (2.0 * w0);
    let wd = w0 * (1.0 - zeta * zeta).sqrt();
    (-zeta * w0 * t).exp() * x0 * ((wd * t).cos() + zeta * w0 / wd * (wd * t).sin())
}
