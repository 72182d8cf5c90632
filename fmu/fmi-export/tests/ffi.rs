//! End-to-end tests of the exported C API, against the `testmodel` example cdylib.
#![allow(unsafe_code)]

mod common;

use std::ffi::{c_char, CStr, CString};
use std::ptr;

use common::*;

const ALL_FMI2_SYMBOLS: [&str; 44] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep",
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetEventIndicators",
    "fmi2GetContinuousStates",
    "fmi2GetNominalsOfContinuousStates",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

#[test]
fn every_fmi2_symbol_is_exported() {
    let lib = library();
    for name in ALL_FMI2_SYMBOLS {
        let sym = format!("{name}\0");
        // SAFETY: only checks presence; the pointer is not called.
        let r = unsafe { lib.get::<*const ()>(sym.as_bytes()) };
        assert!(r.is_ok(), "{name} missing");
    }
    // SAFETY: functions without arguments returning static strings.
    unsafe {
        assert_eq!(
            CStr::from_ptr(fmu().fmi2GetVersion()).to_str().unwrap(),
            "2.0"
        );
        assert_eq!(
            CStr::from_ptr(fmu().fmi2GetTypesPlatform())
                .to_str()
                .unwrap(),
            "default"
        );
    }
}

#[test]
fn instantiate_rejects_bad_arguments() {
    let name = unique("badguid");
    assert!(Inst::try_new(CS, &name, "{00000000-bad}", false).is_none());
    assert!(has_message(&name, "GUID mismatch"), "{:?}", messages(&name));
    assert!(has_message(&name, "{00000000-bad}"));

    let name = unique("badtype");
    assert!(Inst::try_new(7, &name, &guid(), false).is_none());
    assert!(has_message(&name, "fmuType 7"), "{:?}", messages(&name));

    let g = CString::new(guid()).unwrap();
    // SAFETY: deliberately NULL arguments; the FMU must cope.
    unsafe {
        let c = fmu().fmi2Instantiate(ptr::null(), CS, g.as_ptr(), ptr::null(), callbacks(), 0, 0);
        assert!(c.is_null());
        let c = fmu().fmi2Instantiate(
            c"x".as_ptr(),
            CS,
            ptr::null(),
            ptr::null(),
            callbacks(),
            0,
            0,
        );
        assert!(c.is_null());
        let c = fmu().fmi2Instantiate(
            c"x".as_ptr(),
            CS,
            g.as_ptr(),
            ptr::null(),
            ptr::null(),
            0,
            0,
        );
        assert!(c.is_null());
        // NULL resource location and a non-file URI are accepted (warning only)
        let c = fmu().fmi2Instantiate(
            c"x".as_ptr(),
            ME,
            g.as_ptr(),
            ptr::null(),
            callbacks(),
            0,
            0,
        );
        assert!(!c.is_null());
        fmu().fmi2FreeInstance(c);
        let c = fmu().fmi2Instantiate(
            c"y".as_ptr(),
            ME,
            g.as_ptr(),
            c"http://h/x".as_ptr(),
            callbacks(),
            0,
            1,
        );
        assert!(!c.is_null());
        fmu().fmi2FreeInstance(c);
        assert!(has_message("y", "cannot use fmuResourceLocation"));
        // FreeInstance(NULL) is a no-op
        fmu().fmi2FreeInstance(ptr::null_mut());
    }
}

#[test]
fn illegal_call_sequences_are_errors_with_exact_message() {
    let i = Inst::new(CS, "illegal");
    assert_eq!(i.step(0.0, 0.1), ERROR);
    assert!(
        i.messages().iter().any(|(l, t)| *l == log::Level::Error
            && t == "illegal call sequence: fmi2DoStep in state Instantiated"),
        "{:?}",
        i.messages()
    );
    // now in Error: only reset & friends
    assert_eq!(i.enter_init(), ERROR);
    assert!(i.has_message("illegal call sequence: fmi2EnterInitializationMode in state Error"));
    assert_eq!(i.reset(), OK);
    assert_eq!(i.exit_init(), ERROR);
    assert!(
        i.has_message("illegal call sequence: fmi2ExitInitializationMode in state Instantiated")
    );
    assert_eq!(i.reset(), OK);
    assert_eq!(i.setup(Some(1.0)), OK);
    assert_eq!(i.enter_init(), OK);
    assert_eq!(i.setup(Some(1.0)), ERROR);
    assert!(i.has_message("illegal call sequence: fmi2SetupExperiment in state InitializationMode"));

    let i = Inst::initialized(CS, "illegal2", None);
    // SAFETY: live instance.
    assert_eq!(unsafe { fmu().fmi2CancelStep(i.c) }, ERROR);
    assert!(i.has_message("illegal call sequence: fmi2CancelStep in state StepComplete"));

    let i = Inst::initialized(CS, "illegal3", None);
    assert_eq!(i.terminate(), OK);
    assert_eq!(i.step(0.0, 0.1), ERROR);
    assert!(i.has_message("illegal call sequence: fmi2DoStep in state Terminated"));

    // ME function on a CS instance and vice versa
    let i = Inst::initialized(CS, "illegal4", None);
    // SAFETY: live instance.
    assert_eq!(unsafe { fmu().fmi2SetTime(i.c, 1.0) }, ERROR);
    assert!(i.has_message("fmi2SetTime is a ModelExchange function"));
    let i = Inst::initialized(ME, "illegal5", None);
    assert_eq!(i.step(0.0, 0.1), ERROR);
    assert!(i.has_message("fmi2DoStep is a CoSimulation function"));
    // ME: continuous states only in ContinuousTimeMode
    let i = Inst::initialized(ME, "illegal6", None);
    let x = [0.0, 0.0];
    // SAFETY: live instance, 2 states.
    assert_eq!(
        unsafe { fmu().fmi2SetContinuousStates(i.c, x.as_ptr(), 2) },
        ERROR
    );
    assert!(i.has_message("illegal call sequence: fmi2SetContinuousStates in state EventMode"));
}

#[test]
fn null_pointers_and_empty_arrays() {
    let i = Inst::initialized(CS, "nulls", None);
    // SAFETY: nvr == 0 with NULL pointers is legal; NULL with nvr > 0 must be rejected.
    unsafe {
        let f = fmu();
        assert_eq!(f.fmi2GetReal(i.c, ptr::null(), 0, ptr::null_mut()), OK);
        assert_eq!(f.fmi2SetReal(i.c, ptr::null(), 0, ptr::null()), OK);
        assert_eq!(f.fmi2GetInteger(i.c, ptr::null(), 0, ptr::null_mut()), OK);
        assert_eq!(f.fmi2SetInteger(i.c, ptr::null(), 0, ptr::null()), OK);
        assert_eq!(f.fmi2GetBoolean(i.c, ptr::null(), 0, ptr::null_mut()), OK);
        assert_eq!(f.fmi2SetBoolean(i.c, ptr::null(), 0, ptr::null()), OK);
        assert_eq!(f.fmi2GetString(i.c, ptr::null(), 0, ptr::null_mut()), OK);
        assert_eq!(f.fmi2SetString(i.c, ptr::null(), 0, ptr::null()), OK);
        assert_eq!(f.fmi2SetDebugLogging(i.c, 0, 0, ptr::null()), OK);
        assert_eq!(
            f.fmi2GetDirectionalDerivative(
                i.c,
                ptr::null(),
                0,
                ptr::null(),
                0,
                ptr::null(),
                ptr::null_mut()
            ),
            OK
        );
        // NULL instance
        assert_eq!(
            f.fmi2GetReal(ptr::null_mut(), ptr::null(), 0, ptr::null_mut()),
            ERROR
        );
        assert_eq!(f.fmi2DoStep(ptr::null_mut(), 0.0, 0.1, 0), ERROR);
        assert_eq!(f.fmi2Reset(ptr::null_mut()), ERROR);
        // NULL array with nvr > 0
        let r = vr::X;
        assert_eq!(f.fmi2GetReal(i.c, &r, 1, ptr::null_mut()), ERROR);
        assert!(
            i.has_message("argument value is NULL"),
            "{:?}",
            i.messages()
        );
        assert_eq!(i.reset(), OK);
        assert_eq!(
            f.fmi2SetReal(i.c, ptr::null(), 2, [1.0, 2.0].as_ptr()),
            ERROR
        );
        assert!(i.has_message("fmi2SetReal: argument vr is NULL"));
        assert_eq!(i.reset(), OK);
        let mut st: fmi2Status = 99;
        assert_eq!(
            f.fmi2GetStatus(i.c, fmi2StatusKind_fmi2DoStepStatus, &mut st),
            ERROR
        ); // Instantiated
        assert_eq!(st, 99);
    }
}

#[test]
fn set_real_validates_values_and_causality() {
    let i = Inst::initialized(CS, "nan", None);
    assert_eq!(i.set_real(vr::U, f64::NAN), ERROR);
    assert!(
        i.messages().iter().any(|(l, t)| *l == log::Level::Error
            && t.contains("\"u\"")
            && t.contains("NaN is not finite")),
        "{:?}",
        i.messages()
    );
    assert_eq!(i.step(0.0, 0.1), ERROR); // in Error state now
    assert_eq!(i.reset(), OK);
    assert_eq!(i.setup(None), OK);
    assert_eq!(i.set_real(vr::M, 0.0), ERROR);
    assert!(
        i.has_message("\"m\" (vr 7): value 0 outside [0.000001, inf]"),
        "{:?}",
        i.messages()
    );
    assert_eq!(i.reset(), OK);
    assert_eq!(i.set_real(vr::U, f64::INFINITY), ERROR);
    assert!(i.has_message("value inf is not finite"));
    assert_eq!(i.reset(), OK);
    // usable again after reset
    assert_eq!(i.set_real(vr::K, 9.0), OK); // fixed parameter before init: fine
    assert_eq!(i.enter_init(), OK);
    assert_eq!(i.exit_init(), OK);
    assert_eq!(i.step(0.0, 0.1), OK);
    assert_eq!(i.get_real(vr::K), 9.0);
    // fixed parameter after init: refused, naming the variable; tunable: fine
    assert_eq!(i.set_real(vr::C, 0.5), OK);
    assert_eq!(i.set_real(vr::K, 1.0), ERROR);
    assert!(i.has_message("variable \"k\" (vr 5, causality parameter, variability fixed) cannot be set in state StepComplete"));
    assert_eq!(i.reset(), OK);
    // unknown value reference; output that may not be set
    assert_eq!(i.set_real(99, 1.0), ERROR);
    assert!(i.has_message("unknown Real value reference 99"));
    assert_eq!(i.reset(), OK);
    assert_eq!(i.set_real(vr::ENERGY, 1.0), ERROR);
    assert!(i.has_message("\"energy\""));
    assert_eq!(i.reset(), OK);
    assert_eq!(i.set_integer(vr::FAIL_MODE, 9), ERROR);
    assert!(i.has_message("\"fail_mode\" (vr 1): value 9 outside [0, 4]"));
}

#[test]
fn boolean_is_c_int_and_strings_are_owned() {
    let b = Inst::new(CS, "bool");
    assert_eq!(b.set_boolean_raw(vr::FLAG, 42), OK);
    assert_eq!(b.setup(None), OK);
    assert_eq!(b.enter_init(), OK);
    assert_eq!(b.get_boolean_raw(vr::FLAG), 1);
    assert_eq!(b.exit_init(), OK);
    assert_eq!(b.set_boolean_raw(vr::FLAG, 0), OK); // tunable
    assert_eq!(b.get_boolean_raw(vr::FLAG), 0);
    assert_eq!(b.set_boolean_raw(vr::FLAG, -1), OK);
    assert_eq!(b.get_boolean_raw(vr::FLAG), 1);
    assert_eq!(b.get_boolean_raw(vr::POSITIVE), 1);

    let i = Inst::new(CS, "string");

    let s = CString::new("50% done, %s %n").unwrap();
    let p = s.as_ptr();
    // SAFETY: one vr, one valid string.
    assert_eq!(unsafe { fmu().fmi2SetString(i.c, &vr::LABEL, 1, &p) }, OK);
    assert_eq!(i.setup(None), OK);
    assert_eq!(i.enter_init(), OK);
    drop(s); // the FMU must have copied it
    let vrs = [vr::LABEL, vr::LABEL];
    let mut out: [fmi2String; 2] = [ptr::null(); 2];
    // SAFETY: two vrs, two output slots; read before the next call.
    unsafe {
        assert_eq!(
            fmu().fmi2GetString(i.c, vrs.as_ptr(), 2, out.as_mut_ptr()),
            OK
        );
        assert_eq!(CStr::from_ptr(out[0]).to_str().unwrap(), "50% done, %s %n");
        assert_eq!(CStr::from_ptr(out[1]).to_str().unwrap(), "50% done, %s %n");
    }
    // NULL element in a string array
    let ps: [*const c_char; 1] = [ptr::null()];
    // SAFETY: one vr, one (NULL) element.
    assert_eq!(
        unsafe { fmu().fmi2SetString(i.c, &vr::LABEL, 1, ps.as_ptr()) },
        ERROR
    );
    assert!(i.has_message("value[0] is NULL"));
}

#[test]
fn panic_in_model_is_fatal_not_abort() {
    let i = Inst::initialized(CS, "panic", None);
    assert_eq!(i.set_integer(vr::FAIL_MODE, 2), OK);
    assert_eq!(i.step(0.0, 0.1), FATAL);
    assert!(
        i.messages().iter().any(|(l, t)| *l == log::Level::Error
            && t.contains("fmi2DoStep: panic in the model: testmodel: deliberate panic (fail_mode 2) with 100% certainty")),
        "{:?}",
        i.messages()
    );
    // Fatal: everything but FreeInstance is refused
    let mut x = 0.0;
    // SAFETY: one vr, one slot.
    assert_eq!(unsafe { fmu().fmi2GetReal(i.c, &vr::X, 1, &mut x) }, ERROR);
    assert_eq!(i.reset(), ERROR);
    assert!(i.has_message("illegal call sequence: fmi2Reset in state Fatal"));
    // other instances are unaffected
    let j = Inst::initialized(CS, "panic-other", None);
    assert_eq!(j.step(0.0, 0.1), OK);
}

#[test]
fn co_simulation_matches_analytic_solution() {
    let i = Inst::initialized(CS, "cs", Some(10.0));
    let h = 0.01;
    let mut max_err: f64 = 0.0;
    for n in 0..1000 {
        let t = n as f64 * h;
        assert_eq!(i.step(t, h), OK, "step {n}");
        let x = i.get_real(vr::X);
        max_err = max_err.max((x - analytic_x(t + h, 4.0, 0.4, 1.0)).abs());
    }
    assert!(max_err < 1e-9, "max error {max_err}");
    // 2 rad/s for 10 s: 20/pi = 6.37 -> 6 zero crossings
    assert_eq!(i.get_integer(vr::CROSSINGS), 6);
    // past stopTime
    assert_eq!(i.step(10.0, 0.01), ERROR);
    assert!(i.has_message("goes past stopTime 10"), "{:?}", i.messages());

    // wrong communication point / non-positive step
    let i = Inst::initialized(CS, "cs-t", None);
    assert_eq!(i.step(0.5, 0.1), ERROR);
    assert!(i.has_message("currentCommunicationPoint 0.5 differs from the FMU time 0"));
    let i = Inst::initialized(CS, "cs-h", None);
    assert_eq!(i.step(0.0, 0.0), ERROR);
    assert!(i.has_message("communicationStepSize 0 must be > 0"));
    // GetStatus answers
    let i = Inst::initialized(CS, "cs-status", None);
    assert_eq!(i.step(0.0, 0.25), OK);
    let (mut st, mut t, mut b) = (99 as fmi2Status, 0.0, 7 as fmi2Boolean);
    // SAFETY: live instance and valid out pointers.
    unsafe {
        assert_eq!(
            fmu().fmi2GetStatus(i.c, fmi2StatusKind_fmi2DoStepStatus, &mut st),
            OK
        );
        assert_eq!(st, OK);
        assert_eq!(
            fmu().fmi2GetRealStatus(i.c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut t),
            OK
        );
        assert_eq!(t, 0.25);
        assert_eq!(
            fmu().fmi2GetBooleanStatus(i.c, fmi2StatusKind_fmi2Terminated, &mut b),
            OK
        );
        assert_eq!(b, 0);
        let mut n = 0;
        assert_eq!(
            fmu().fmi2GetIntegerStatus(i.c, fmi2StatusKind_fmi2DoStepStatus, &mut n),
            DISCARD
        );
        let mut s: fmi2String = ptr::null();
        assert_eq!(
            fmu().fmi2GetStringStatus(i.c, fmi2StatusKind_fmi2PendingStatus, &mut s),
            OK
        );
        assert!(!s.is_null());
    }
    assert_eq!(
        i.step(0.25, 0.25),
        OK,
        "status queries must not disturb the instance"
    );
}

#[test]
fn discard_terminate_and_error_from_do_step() {
    let i = Inst::initialized(CS, "discard", None);
    assert_eq!(i.step(0.0, 0.5), OK);
    assert_eq!(i.set_integer(vr::FAIL_MODE, 1), OK);
    assert_eq!(i.step(0.5, 0.5), DISCARD);
    let (mut t, mut b) = (0.0, 7 as fmi2Boolean);
    // SAFETY: live instance and valid out pointers.
    unsafe {
        assert_eq!(
            fmu().fmi2GetRealStatus(i.c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut t),
            OK
        );
        assert_eq!(
            fmu().fmi2GetBooleanStatus(i.c, fmi2StatusKind_fmi2Terminated, &mut b),
            OK
        );
    }
    assert_eq!(t, 0.75);
    assert_eq!(b, 0);
    assert!((i.get_real(vr::X) - analytic_x(0.75, 4.0, 0.4, 1.0)).abs() < 1e-9);
    assert_eq!(i.step(0.75, 0.25), ERROR);
    assert!(i.has_message("illegal call sequence: fmi2DoStep in state StepFailed"));

    let i = Inst::initialized(CS, "terminated", None);
    assert_eq!(i.set_integer(vr::FAIL_MODE, 3), OK);
    assert_eq!(i.step(0.0, 0.5), DISCARD);
    let (mut t, mut b) = (0.0, 0 as fmi2Boolean);
    // SAFETY: as above.
    unsafe {
        assert_eq!(
            fmu().fmi2GetRealStatus(i.c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut t),
            OK
        );
        assert_eq!(
            fmu().fmi2GetBooleanStatus(i.c, fmi2StatusKind_fmi2Terminated, &mut b),
            OK
        );
    }
    assert_eq!((t, b), (0.5, 1));
    assert_eq!(i.terminate(), OK);

    let i = Inst::initialized(CS, "modelerror", None);
    assert_eq!(i.set_integer(vr::FAIL_MODE, 4), OK);
    assert_eq!(i.step(0.0, 0.5), ERROR);
    assert!(i.has_message("fmi2DoStep: testmodel: deliberate error (fail_mode 4)"));
    assert_eq!(i.reset(), OK);
}

#[test]
fn model_exchange_derivatives_events_and_jacobian() {
    let i = Inst::new(ME, "me");
    assert_eq!(i.setup(None), OK);
    assert_eq!(i.enter_init(), OK);
    let f = fmu();
    let mut x = [0.0; 2];
    let mut dx = [0.0; 2];
    let mut z = [0.0; 1];
    // SAFETY: arrays sized as the model declares (2 states, 1 indicator).
    unsafe {
        assert_eq!(f.fmi2GetContinuousStates(i.c, x.as_mut_ptr(), 2), OK);
        assert_eq!(x, [1.0, 0.0]);
        assert_eq!(f.fmi2GetContinuousStates(i.c, x.as_mut_ptr(), 3), ERROR);
        assert!(i.has_message("nx = 3, but the model has 2"));
    }
    assert_eq!(i.reset(), OK);
    assert_eq!(i.setup(None), OK);
    assert_eq!(i.enter_init(), OK);
    assert_eq!(i.exit_init(), OK); // -> EventMode
                                   // SAFETY: as above.
    unsafe {
        let mut info = fmi2EventInfo {
            newDiscreteStatesNeeded: 1,
            ..Default::default()
        };
        assert_eq!(f.fmi2NewDiscreteStates(i.c, &mut info), OK);
        assert_eq!(info.newDiscreteStatesNeeded, 0);
        assert_eq!(f.fmi2EnterContinuousTimeMode(i.c), OK);
        assert_eq!(f.fmi2GetDerivatives(i.c, dx.as_mut_ptr(), 2), OK);
        assert_eq!(dx, [0.0, -4.0]);
        let xs = [0.5, 1.0];
        assert_eq!(f.fmi2SetContinuousStates(i.c, xs.as_ptr(), 2), OK);
        assert_eq!(f.fmi2GetDerivatives(i.c, dx.as_mut_ptr(), 2), OK);
        assert_eq!(dx, [1.0, -(0.4 * 1.0 + 4.0 * 0.5)]);
        assert_eq!(f.fmi2GetEventIndicators(i.c, z.as_mut_ptr(), 1), OK);
        assert_eq!(z, [0.5]);
        let mut nom = [0.0; 2];
        assert_eq!(
            f.fmi2GetNominalsOfContinuousStates(i.c, nom.as_mut_ptr(), 2),
            OK
        );
        assert_eq!(nom, [1.0, 1.0]);
        // Jacobian column d(der)/dx and d(der_v)/du
        let unknown = [vr::DER_X, vr::DER_V];
        let known = [vr::X];
        let mut out = [0.0; 2];
        assert_eq!(
            f.fmi2GetDirectionalDerivative(
                i.c,
                unknown.as_ptr(),
                2,
                known.as_ptr(),
                1,
                [1.0].as_ptr(),
                out.as_mut_ptr()
            ),
            OK
        );
        assert_eq!(out, [0.0, -4.0]);
        let known = [vr::U, vr::V];
        assert_eq!(
            f.fmi2GetDirectionalDerivative(
                i.c,
                unknown.as_ptr(),
                2,
                known.as_ptr(),
                2,
                [2.0, 1.0].as_ptr(),
                out.as_mut_ptr()
            ),
            OK
        );
        assert_eq!(out, [1.0, 2.0 - 0.4]);
        let nan = [f64::NAN];
        assert_eq!(
            f.fmi2SetContinuousStates(i.c, nan.as_ptr().cast::<f64>(), 1),
            ERROR
        );
    }

    // A small explicit-Euler ME simulation with event handling, like an importer does.
    let i = Inst::new(ME, "me-sim");
    assert_eq!(i.setup(Some(3.0)), OK);
    assert_eq!(i.enter_init(), OK);
    assert_eq!(i.exit_init(), OK);
    let h = 1e-4;
    let mut t = 0.0;
    let mut x = [0.0; 2];
    let mut z_prev = [1.0];
    // SAFETY: arrays sized as declared; instance live.
    unsafe {
        let mut info = fmi2EventInfo::default();
        assert_eq!(f.fmi2NewDiscreteStates(i.c, &mut info), OK);
        assert_eq!(f.fmi2EnterContinuousTimeMode(i.c), OK);
        assert_eq!(f.fmi2GetContinuousStates(i.c, x.as_mut_ptr(), 2), OK);
        for _ in 0..30000 {
            assert_eq!(f.fmi2GetDerivatives(i.c, dx.as_mut_ptr(), 2), OK);
            t += h;
            x[0] += h * dx[0];
            x[1] += h * dx[1];
            assert_eq!(f.fmi2SetTime(i.c, t), OK);
            assert_eq!(f.fmi2SetContinuousStates(i.c, x.as_ptr(), 2), OK);
            let (mut em, mut term) = (7, 7);
            assert_eq!(
                f.fmi2CompletedIntegratorStep(i.c, 1, &mut em, &mut term),
                OK
            );
            assert_eq!(term, 0);
            let mut z = [0.0];
            assert_eq!(f.fmi2GetEventIndicators(i.c, z.as_mut_ptr(), 1), OK);
            if (z[0] > 0.0) != (z_prev[0] > 0.0) || em != 0 {
                assert_eq!(f.fmi2EnterEventMode(i.c), OK);
                assert_eq!(f.fmi2NewDiscreteStates(i.c, &mut info), OK);
                assert_eq!(f.fmi2EnterContinuousTimeMode(i.c), OK);
            }
            z_prev = z;
        }
    }
    assert!(
        (x[0] - analytic_x(t, 4.0, 0.4, 1.0)).abs() < 2e-3,
        "{} vs {}",
        x[0],
        analytic_x(t, 4.0, 0.4, 1.0)
    );
    // 2 rad/s for 3 s: zero crossings at ~0.79, 2.36 -> 2
    assert_eq!(i.get_integer(vr::CROSSINGS), 2);
    assert_eq!(i.terminate(), OK);
}

/// Get, serialize, deserialize and set the FMU state; results are bit-identical.
#[test]
fn fmu_state_round_trip_is_bit_exact() {
    let f = fmu();
    let i = Inst::initialized(CS, "state", None);
    assert_eq!(i.set_real(vr::U, 0.3), OK);
    for n in 0..100 {
        assert_eq!(i.step(n as f64 * 0.01, 0.01), OK);
    }
    let x1 = i.get_real(vr::X);
    let mut s: fmi2FMUstate = ptr::null_mut();
    // SAFETY: state pointers only come from and go to this FMU.
    unsafe {
        assert_eq!(f.fmi2GetFMUstate(i.c, &mut s), OK);
        assert!(!s.is_null());
    }
    for n in 100..200 {
        assert_eq!(i.step(n as f64 * 0.01, 0.01), OK);
    }
    let x2 = i.get_real(vr::X);
    let crossings2 = i.get_integer(vr::CROSSINGS);
    let mut size = 0usize;
    let mut bytes;
    // SAFETY: as above; the buffer has `size` bytes.
    unsafe {
        assert_eq!(f.fmi2SetFMUstate(i.c, s), OK);
        assert_eq!(i.get_real(vr::X).to_bits(), x1.to_bits());
        assert_eq!(f.fmi2SerializedFMUstateSize(i.c, s, &mut size), OK);
        assert!(size > 16);
        bytes = vec![0u8; size];
        assert_eq!(
            f.fmi2SerializeFMUstate(i.c, s, bytes.as_mut_ptr().cast(), size),
            OK
        );
        assert_eq!(
            f.fmi2SerializeFMUstate(i.c, s, bytes.as_mut_ptr().cast(), size - 1),
            ERROR
        );
        assert!(i.has_message("too small"));
        assert_eq!(i.reset(), OK);
        assert_eq!(f.fmi2SetFMUstate(i.c, s), OK); // restores StepComplete too
    }
    for n in 100..200 {
        assert_eq!(i.step(n as f64 * 0.01, 0.01), OK);
    }
    assert_eq!(i.get_real(vr::X).to_bits(), x2.to_bits());

    // deserialize into a fresh instance
    let j = Inst::new(CS, "state-copy");
    let mut s2: fmi2FMUstate = ptr::null_mut();
    // SAFETY: as above.
    unsafe {
        assert_eq!(
            f.fmi2DeSerializeFMUstate(j.c, bytes.as_ptr().cast(), size, &mut s2),
            OK
        );
        assert_eq!(f.fmi2SetFMUstate(j.c, s2), OK);
    }
    assert_eq!(j.get_real(vr::X).to_bits(), x1.to_bits());
    assert_eq!(j.get_real(vr::U), 0.3);
    for n in 100..200 {
        assert_eq!(j.step(n as f64 * 0.01, 0.01), OK);
    }
    assert_eq!(j.get_real(vr::X).to_bits(), x2.to_bits());
    assert_eq!(j.get_integer(vr::CROSSINGS), crossings2);
    // re-serialising the deserialised state gives the same bytes
    // SAFETY: as above.
    unsafe {
        let mut size2 = 0;
        assert_eq!(f.fmi2SerializedFMUstateSize(j.c, s2, &mut size2), OK);
        let mut b2 = vec![0u8; size2];
        assert_eq!(
            f.fmi2SerializeFMUstate(j.c, s2, b2.as_mut_ptr().cast(), size2),
            OK
        );
        assert_eq!(b2, bytes);
        // GetFMUstate into an existing state overwrites it
        let before = s2;
        assert_eq!(f.fmi2GetFMUstate(j.c, &mut s2), OK);
        assert_eq!(s2, before);
        // a state of another instance is refused
        assert_eq!(f.fmi2SetFMUstate(j.c, s), ERROR);
        assert!(j.has_message("not a live FMU state of this instance"));
        assert_eq!(j.reset(), OK);
        // corrupted / foreign bytes are refused with a reason
        let mut bad = bytes.clone();
        bad[0] = b'X';
        let mut s3: fmi2FMUstate = ptr::null_mut();
        assert_eq!(
            f.fmi2DeSerializeFMUstate(j.c, bad.as_ptr().cast(), size, &mut s3),
            ERROR
        );
        assert!(j.has_message("magic"));
        assert!(s3.is_null());
        assert_eq!(j.reset(), OK);
        assert_eq!(
            f.fmi2DeSerializeFMUstate(j.c, bytes.as_ptr().cast(), size - 3, &mut s3),
            ERROR
        );
        assert_eq!(j.reset(), OK);
        // CS state into an ME instance
        let m = Inst::new(ME, "state-me");
        assert_eq!(
            f.fmi2DeSerializeFMUstate(m.c, bytes.as_ptr().cast(), size, &mut s3),
            ERROR
        );
        assert!(m.has_message("taken from a CoSimulation instance"));
        // free
        assert_eq!(f.fmi2FreeFMUstate(i.c, &mut s), OK);
        assert!(s.is_null());
        assert_eq!(f.fmi2FreeFMUstate(i.c, &mut s), OK); // *state == NULL: no-op
        assert_eq!(f.fmi2FreeFMUstate(j.c, &mut s2), OK);
    }
    // a state left allocated is freed with its instance (checked for leaks by the RSS test)
    let k = Inst::initialized(CS, "state-leftover", None);
    let mut s4: fmi2FMUstate = ptr::null_mut();
    // SAFETY: as above.
    assert_eq!(unsafe { f.fmi2GetFMUstate(k.c, &mut s4) }, OK);
}

fn simulate(prefix: &str) -> Vec<u64> {
    let i = Inst::initialized(CS, prefix, None);
    assert_eq!(i.set_real(vr::U, 0.7), OK);
    let mut out = Vec::new();
    for n in 0..500 {
        assert_eq!(i.step(n as f64 * 0.01, 0.01), OK);
        out.push(i.get_real(vr::X).to_bits());
        out.push(i.get_real(vr::ENERGY).to_bits());
    }
    out
}

#[test]
fn parallel_instances_are_independent_and_identical() {
    let a = std::thread::spawn(|| simulate("par-a"));
    let b = std::thread::spawn(|| simulate("par-b"));
    let (a, b) = (a.join().unwrap(), b.join().unwrap());
    assert_eq!(a, b);
    assert_eq!(a, simulate("par-c"));
}

#[test]
fn reset_returns_to_start_values() {
    let i = Inst::new(CS, "reset");
    assert_eq!(i.set_real(vr::K, 9.0), OK);
    assert_eq!(i.setup(Some(5.0)), OK);
    assert_eq!(i.enter_init(), OK);
    assert_eq!(i.exit_init(), OK);
    assert_eq!(i.step(0.0, 1.0), OK);
    assert_eq!(i.reset(), OK);
    assert_eq!(i.enter_init(), OK);
    assert_eq!(i.get_real(vr::K), 4.0);
    assert_eq!(i.get_real(vr::X), 1.0);
    assert_eq!(i.get_string(vr::LABEL), "oscillator");
    assert_eq!(i.exit_init(), OK);
    // the old stop time is gone with the reset: stepping to 6 is fine
    assert_eq!(i.step(0.0, 6.0), OK);
    assert_eq!(i.get_real(vr::X).to_bits(), {
        let j = Inst::initialized(CS, "reset-ref", None);
        assert_eq!(j.step(0.0, 6.0), OK);
        j.get_real(vr::X).to_bits()
    });
}

#[test]
fn debug_logging_categories() {
    let i = Inst::initialized(CS, "logging", None);
    let cats = [c"logEvents".as_ptr(), c"logBogus".as_ptr()];
    // SAFETY: valid array of C strings.
    assert_eq!(
        unsafe { fmu().fmi2SetDebugLogging(i.c, 1, 2, cats.as_ptr()) },
        ERROR
    );
    assert!(i.has_message("unknown log category \"logBogus\""));
    assert_eq!(i.reset(), OK);
    assert_eq!(i.setup(None), OK);
    assert_eq!(i.enter_init(), OK);
    assert_eq!(i.exit_init(), OK);
    assert_eq!(i.step(0.0, 0.1), OK);
    assert!(!i.has_message("stepped to"));
    let cats = [c"logSolver".as_ptr()];
    // SAFETY: valid array of C strings.
    assert_eq!(
        unsafe { fmu().fmi2SetDebugLogging(i.c, 1, 1, cats.as_ptr()) },
        OK
    );
    assert_eq!(i.step(0.1, 0.1), OK);
    assert!(i.has_message("stepped to t=0.2"));
    assert!(!i.has_message("fmi2Terminate: StepComplete -> Terminated"));
    let cats = [c"logEvents".as_ptr()];
    // SAFETY: valid array of C strings.
    assert_eq!(
        unsafe { fmu().fmi2SetDebugLogging(i.c, 1, 1, cats.as_ptr()) },
        OK
    );
    assert_eq!(i.terminate(), OK);
    assert!(i.has_message("fmi2Terminate: StepComplete -> Terminated"));
    // loggingOn = true at instantiation: everything, including warnings -> fmi2Warning status
    let name = unique("logging-on");
    let j = Inst::try_new(CS, &name, &guid(), true).unwrap();
    assert_eq!(j.setup(None), OK);
    assert_eq!(j.enter_init(), OK);
    assert_eq!(j.exit_init(), OK);
    assert_eq!(j.set_integer(vr::FAIL_MODE, 1), OK);
    assert_eq!(j.step(0.0, 0.1), DISCARD);
    assert!(j
        .messages()
        .iter()
        .any(|(l, t)| *l == log::Level::Warn && t.contains("discarding half-way")));
    assert!(j.has_message("discarded, last successful time 0.05"));
}
