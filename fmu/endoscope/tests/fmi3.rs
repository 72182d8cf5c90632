//! The FMI 3.0 VesEndoscope (`ves fmu build --fmi 3`), loaded through the `fmi` crate's FMI 3.0
//! importer, against the FMI 2.0 FMU of the same binary and table: co-simulation and model
//! exchange runs equal bit for bit, every FMI 3.0 variable answers a get with its type and
//! element count, and the FMI 3.0-specific rules (value reference 0 = time, `nValues`
//! counts array elements, types without variables) hold.

mod common;

use std::ffi::CString;
use std::path::PathBuf;
use std::sync::OnceLock;

use common::*;
use fmi::fmi2::instance::{CoSimulation as _, Common as _, ModelExchange as _};
use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::instance::{InstanceCS, InstanceME};
use fmi::fmi3::{CoSimulation, Common, Fmi3Model, GetSet, ModelExchange};
use fmi::traits::FmiImport;
use ves_endoscope_fmu::package;
use ves_modeldescription::fmi3::{Fmi3Layout, TIME_VR};
use ves_modeldescription::BaseType;

fn fmi3_path() -> PathBuf {
    static P: OnceLock<PathBuf> = OnceLock::new();
    P.get_or_init(|| package::build_fmi3_for_tests("fmi3").expect("build the FMI 3.0 FMU"))
        .clone()
}

fn import3() -> &'static Fmi3Import {
    static I: OnceLock<Fmi3Import> = OnceLock::new();
    I.get_or_init(|| {
        init_log();
        fmi::import::from_path::<Fmi3Import>(fmi3_path()).expect("import the FMI 3.0 FMU")
    })
}

fn layout() -> &'static Fmi3Layout {
    vars::table().fmi3_layout()
}

/// FMI 3.0 value reference of the variable `name` (an FMI 3.0 name: arrays without index).
fn vr3(name: &str) -> u32 {
    layout()
        .vars
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no FMI 3.0 variable {name}"))
        .value_reference
}

fn cs3(name: &str) -> InstanceCS {
    import3()
        .instantiate_cs(name, false, true, false, false, &[])
        .expect("instantiate FMI 3.0 CS")
}

fn me3(name: &str) -> InstanceME {
    import3()
        .instantiate_me(name, false, true)
        .expect("instantiate FMI 3.0 ME")
}

fn f64s<I: GetSet>(inst: &mut I, vr: u32, n: usize) -> Vec<f64> {
    let mut v = vec![0.0; n];
    inst.get_float64(&[vr], &mut v).expect("fmi3GetFloat64");
    v
}

#[test]
fn model_description_is_fmi3_with_arrays_and_the_fmi2_token() {
    let md = import3().model_description();
    assert_eq!(md.fmi_version, "3.0");
    assert_eq!(md.instantiation_token, vars::table().guid());
    let l = layout();
    let tip = l.vars.iter().find(|v| v.name == "tip_position").unwrap();
    assert_eq!(tip.dims, vec![3]);
    let nodes = l.vars.iter().find(|v| v.name == "node_position").unwrap();
    assert_eq!(nodes.dims, vec![vars::table().n_states().div_ceil(4), 3]);
    let der = l
        .vars
        .iter()
        .find(|v| v.name == "der(node_position)")
        .unwrap();
    assert_eq!(der.dims, nodes.dims);
}

/// Co-simulation through FMI 3.0 equals co-simulation through FMI 2.0 bit for bit.
#[test]
fn cs_equals_fmi2_bit_for_bit() {
    let mut a = cs("fmi3_cs_ref");
    init(&mut a, 0.0, Some(2.0));
    let mut b = cs3("fmi3_cs");
    b.enter_initialization_mode(None, 0.0, Some(2.0))
        .expect("fmi3EnterInitializationMode");
    b.exit_initialization_mode()
        .expect("fmi3ExitInitializationMode");
    let (tip, force, count) = (
        vr3("tip_position"),
        vr3("handle_force"),
        vr3("contact_count"),
    );
    let mut t = 0.0;
    for k in 1..=20 {
        let next = k as f64 * 0.1;
        a.do_step(t, next - t, true).expect("fmi2DoStep");
        let (mut ev, mut ts, mut er, mut lst) = (true, true, true, 0.0);
        b.do_step(t, next - t, true, &mut ev, &mut ts, &mut er, &mut lst)
            .expect("fmi3DoStep");
        assert!(!ev && !ts && !er, "t = {next}: flags {ev} {ts} {er}");
        assert_eq!(lst, next);
        t = next;
        let fmi2 = [
            get1(&mut a, vr::HANDLE_FORCE),
            get1(&mut a, vr::TIP_POSITION),
            get1(&mut a, vr::TIP_POSITION + 1),
            get1(&mut a, vr::TIP_POSITION + 2),
        ];
        let mut fmi3 = f64s(&mut b, force, 1);
        fmi3.extend(f64s(&mut b, tip, 3));
        assert!(same_bits(&fmi2, &fmi3), "t = {t}: {fmi2:?} vs {fmi3:?}");
        let mut c = [0];
        b.get_int32(&[count], &mut c).expect("fmi3GetInt32");
        assert_eq!(c[0], get_int(&mut a, vr::CONTACT_COUNT));
        // Value reference 0 is the independent variable.
        assert_eq!(f64s(&mut b, TIME_VR, 1)[0], t);
    }
}

/// Model exchange through FMI 3.0 (explicit Euler at 0.1 ms, below the largest stable step of
/// 2e-4 s, on the motion-driven example)
/// equals the same loop through FMI 2.0 bit for bit, states and derivatives.
#[test]
fn me_equals_fmi2_bit_for_bit() {
    let mut a = me("fmi3_me_ref");
    let mut b = me3("fmi3_me");
    set_scenario(&mut a, "motion_insertion.toml");
    a.set_boolean(&[vr::USE_SCENARIO_PROGRAM], &[1]).unwrap();
    b.set_string(
        &[vr3("scenario")],
        &[CString::new("motion_insertion.toml").unwrap()],
    )
    .expect("fmi3SetString");
    b.set_boolean(&[vr3("use_scenario_program")], &[true])
        .expect("fmi3SetBoolean");
    init(&mut a, 0.0, Some(1.0));
    b.enter_initialization_mode(None, 0.0, Some(1.0)).unwrap();
    b.exit_initialization_mode().unwrap();
    let mut flags = fmi::EventFlags::default();
    a.new_discrete_states(&mut flags).unwrap();
    let mut flags3 = fmi::EventFlags::default();
    b.update_discrete_states(&mut flags3).unwrap();
    a.enter_continuous_time_mode().unwrap();
    b.enter_continuous_time_mode().unwrap();
    let n = b.get_number_of_continuous_states().expect("n states");
    assert_eq!(n, vars::table().n_states());
    let (mut x2, mut dx2) = (vec![0.0; n], vec![0.0; n]);
    let (mut x3, mut dx3) = (vec![0.0; n], vec![0.0; n]);
    let dt = 1e-4;
    for k in 1..=3000 {
        a.get_continuous_states(&mut x2).unwrap();
        a.get_derivatives(&mut dx2).unwrap();
        b.get_continuous_states(&mut x3).unwrap();
        b.get_continuous_state_derivatives(&mut dx3).unwrap();
        assert!(same_bits(&x2, &x3) && same_bits(&dx2, &dx3), "step {k}");
        let t = k as f64 * dt;
        for i in 0..n {
            x2[i] += dt * dx2[i];
            x3[i] += dt * dx3[i];
        }
        a.set_time(t).unwrap();
        b.set_time(t).unwrap();
        a.set_continuous_states(&x2).unwrap();
        b.set_continuous_states(&x3).unwrap();
        let (mut em, mut ts) = (false, false);
        a.completed_integrator_step(true, &mut em, &mut ts).unwrap();
        let (mut em3, mut ts3) = (false, false);
        b.completed_integrator_step(true, &mut em3, &mut ts3)
            .unwrap();
        assert_eq!((em, ts), (em3, ts3), "step {k}");
        if em {
            a.enter_event_mode().unwrap();
            b.enter_event_mode().unwrap();
            a.new_discrete_states(&mut flags).unwrap();
            b.update_discrete_states(&mut flags3).unwrap();
            a.enter_continuous_time_mode().unwrap();
            b.enter_continuous_time_mode().unwrap();
        }
    }
    let f2 = get1(&mut a, vr::HANDLE_FORCE);
    let f3 = f64s(&mut b, vr3("handle_force"), 1)[0];
    assert_eq!(f2.to_bits(), f3.to_bits());
    assert!(f2 > 0.0, "the scope pushes by 0.3 s: handle force {f2}");
}

/// Every FMI 3.0 variable answers a get with its base type and its element count; a wrong
/// element count, an unknown value reference and a type without variables are errors.
#[test]
fn every_variable_answers_get_and_bad_requests_are_errors() {
    let mut b = cs3("fmi3_table");
    b.enter_initialization_mode(None, 0.0, None).unwrap();
    b.exit_initialization_mode().unwrap();
    for v in &layout().vars {
        let n = v.rows.len();
        let r = match v.base {
            BaseType::Real => b.get_float64(&[v.value_reference], &mut vec![0.0; n]),
            BaseType::Integer => b.get_int32(&[v.value_reference], &mut vec![0; n]),
            BaseType::Boolean => b.get_boolean(&[v.value_reference], &mut vec![false; n]),
            BaseType::String => {
                let mut s = vec![CString::default(); n];
                b.get_string(&[v.value_reference], &mut s)
                    .map(|_| fmi::fmi3::Fmi3Res::OK)
            }
        };
        assert!(r.is_ok(), "{} (vr {}): {r:?}", v.name, v.value_reference);
    }
    // Empty requests of types the FMU has no variables of are fine.
    b.get_float32(&[], &mut []).expect("empty fmi3GetFloat32");
    let last = layout().vars.last().unwrap().value_reference;
    let tip = vr3("tip_position");

    let mut c = cs3("fmi3_bad_count");
    c.enter_initialization_mode(None, 0.0, None).unwrap();
    c.exit_initialization_mode().unwrap();
    assert!(c.get_float64(&[tip], &mut [0.0; 2]).is_err());
    assert!(messages(FMI3).iter().any(|m| m.contains("fmi3GetFloat64")
        && m.contains("nValues = 2")
        && m.contains("3 elements")));

    let mut d = cs3("fmi3_bad_vr");
    d.enter_initialization_mode(None, 0.0, None).unwrap();
    assert!(d.get_float64(&[last + 1], &mut [0.0]).is_err());
    assert!(messages(FMI3)
        .iter()
        .any(|m| m.contains(&format!("unknown Float64 value reference {}", last + 1))));

    let mut e = cs3("fmi3_float32");
    e.enter_initialization_mode(None, 0.0, None).unwrap();
    assert!(e.get_float32(&[tip], &mut [0.0]).is_err());
    assert!(messages(FMI3)
        .iter()
        .any(|m| m.contains("fmi3GetFloat32") && m.contains("no Float32 variables")));
}

/// Co-simulation with `eventModeUsed` is refused (the FMU declares `hasEventMode="false"`),
/// with a message naming it; so is a second `fmi3EnterInitializationMode`.
#[test]
fn event_mode_and_out_of_order_calls_are_refused() {
    assert!(import3()
        .instantiate_cs("fmi3_event_mode", false, true, true, false, &[])
        .is_err());
    assert!(messages(FMI3)
        .iter()
        .any(|m| m.contains("eventModeUsed = true") && m.contains("hasEventMode")));
    let mut b = cs3("fmi3_twice");
    b.enter_initialization_mode(None, 0.0, None).unwrap();
    assert!(b.enter_initialization_mode(None, 0.0, None).is_err());
    assert!(messages(FMI3).iter().any(|m| m.contains(
        "illegal call sequence: fmi3EnterInitializationMode in state InitializationMode"
    )));
}
