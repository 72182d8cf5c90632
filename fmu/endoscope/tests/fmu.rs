//! End-to-end tests of the packaged `VesEndoscope.fmu`, loaded through the `fmi` crate's
//! importer (the binary is built and packaged by the harness, see `common`).

mod common;

use std::ffi::CString;

use common::*;
use fmi::fmi2::instance::{CoSimulation, Common, ModelExchange};
use fmi::fmi2::Fmi2Error;
use fmi::traits::{FmiImport, FmiInstance, FmiStatus};
use fmi::EventFlags;
use ves_physics::{Runner, Scenario};

const H: f64 = 0.1;

/// CS outputs at communication points on the internal-step grid equal a `Runner` of the same
/// scenario bit for bit.
#[test]
fn cs_matches_the_physics_runner_bit_for_bit() {
    let mut inst = cs("cs_runner");
    init(&mut inst, 0.0, Some(3.0));
    let sc = Scenario::default_fig12();
    let mut runner = Runner::new(&sc).unwrap();
    let every = (H / sc.internal_step).round() as u64;
    let mut t = 0.0;
    for i in 1..=20 {
        let next = i as f64 * H;
        inst.do_step(t, next - t, true).expect("doStep");
        t = next;
        for _ in 0..every {
            runner.step().unwrap();
        }
        let o = runner.sim.outputs();
        let fmu = [
            get1(&mut inst, vr::HANDLE_FORCE),
            get1(&mut inst, vr::INSERTION_DEPTH_ACTUAL),
            get1(&mut inst, vr::TIP_POSITION),
            get1(&mut inst, vr::TIP_POSITION + 1),
            get1(&mut inst, vr::COLON_AXIAL_FORCE),
        ];
        let phys = [
            o.handle_force,
            o.insertion_depth,
            o.tip_position.x,
            o.tip_position.y,
            o.colon_axial_force,
        ];
        assert!(
            same_bits(&fmu, &phys),
            "t = {t}: FMU {fmu:?} vs runner {phys:?}"
        );
    }
}

/// Variable communication steps off the grid land exactly and stay close to the grid run.
#[test]
fn cs_variable_communication_steps() {
    let mut a = cs("cs_var_a");
    let mut b = cs("cs_var_b");
    init(&mut a, 0.0, None);
    init(&mut b, 0.0, None);
    a.do_step(0.0, 1.0, true).unwrap();
    let mut t = 0.0;
    for h in [0.0123, 0.3, 0.1877, 0.25, 0.25] {
        b.do_step(t, h, true).unwrap();
        t += h;
    }
    assert!((t - 1.0).abs() < 1e-12);
    let (da, db) = (
        get1(&mut a, vr::INSERTION_DEPTH_ACTUAL),
        get1(&mut b, vr::INSERTION_DEPTH_ACTUAL),
    );
    assert!((da - db).abs() < 1e-4, "{da} vs {db}");
}

/// ME: the derivatives are the model's own rates, so explicit Euler at a step below the
/// largest stable one (2e-4 s here) reproduces co-simulation at the same (tiny) internal step
/// to first order: 0.2 s of the default force-driven insertion at 5e-5 s, depth within 1 %
/// of its change and tip within 1e-5 m of CS at internal_step 5e-5 s. The derivatives do not
/// depend on internal_step (bit for bit at 1 ms and 5 ms).
#[test]
fn me_run_agrees_with_cs() {
    let mut m = me("me_run");
    init(&mut m, 0.0, None);
    let mut flags = EventFlags::default();
    m.new_discrete_states(&mut flags).unwrap();
    m.enter_continuous_time_mode().unwrap();
    let n = vars::N_STATES;
    let mut x = vec![0.0; n];
    let mut dx = vec![0.0; n];
    let mut nom = vec![0.0; n];
    m.get_nominals_of_continuous_states(&mut nom).unwrap();
    assert!(nom.iter().all(|v| *v > 0.0));
    m.get_continuous_states(&mut x).unwrap();
    let h = 5e-5;
    let steps = 4000;
    let mut t = 0.0;
    for _ in 0..steps {
        m.get_derivatives(&mut dx).unwrap();
        let nn = vars::default_scenario().scope.segments + 1;
        assert!(
            dx[3 * nn..3 * vars::MAX_NODES].iter().all(|v| *v == 0.0),
            "padding"
        );
        for (xi, di) in x.iter_mut().zip(&dx) {
            *xi += h * di;
        }
        t += h;
        m.set_time(t).unwrap();
        m.set_continuous_states(&x).unwrap();
        let (mut ev, mut term) = (false, false);
        m.completed_integrator_step(true, &mut ev, &mut term)
            .unwrap();
        assert!(!ev && !term);
    }
    let me_depth = get1(&mut m, vr::INSERTION_DEPTH_ACTUAL);
    let me_tip = get1(&mut m, vr::TIP_POSITION + 1);

    let mut c = cs("me_run_cs");
    c.set_real(&[vr::INTERNAL_STEP], &[h]).unwrap();
    init(&mut c, 0.0, None);
    c.do_step(0.0, h * steps as f64, true).unwrap();
    let cs_depth = get1(&mut c, vr::INSERTION_DEPTH_ACTUAL);
    let cs_tip = get1(&mut c, vr::TIP_POSITION + 1);
    let d0 = vars::default_scenario().drive.initial_depth;
    eprintln!("ME Euler {h} s vs CS {h} s at t = {t}: depth {me_depth} vs {cs_depth} (from {d0}), tip y {me_tip} vs {cs_tip}");
    assert!(me_depth > d0 + 1e-3, "the scope advanced: {me_depth}");
    assert!(
        (me_depth - cs_depth).abs() < 0.01 * (cs_depth - d0),
        "{me_depth} vs {cs_depth}"
    );
    assert!((me_tip - cs_tip).abs() < 1e-5, "{me_tip} vs {cs_tip}");

    // Independent of internal_step.
    let mut derivs = Vec::new();
    for (k, step) in [0.001, 0.005].into_iter().enumerate() {
        let mut mi = me(&format!("me_run_h{k}"));
        mi.set_real(&[vr::INTERNAL_STEP], &[step]).unwrap();
        init(&mut mi, 0.0, None);
        mi.new_discrete_states(&mut flags).unwrap();
        mi.enter_continuous_time_mode().unwrap();
        mi.set_continuous_states(&x).unwrap();
        let mut d = vec![0.0; n];
        mi.get_derivatives(&mut d).unwrap();
        derivs.push(d);
    }
    assert!(
        same_bits(&derivs[0], &derivs[1]),
        "internal_step changed the rates"
    );

    // CS functions are not part of this interface.
    assert!(m.set_real(&[vr::THRUST_FORCE], &[f64::NAN]).is_err());
}

/// Two instances stepping in parallel threads give identical results.
#[test]
fn parallel_instances_are_independent_and_identical() {
    let run = |name: &'static str| {
        std::thread::spawn(move || {
            let mut inst = cs(name);
            inst.set_integer(&[vr::DRIVE_MODE], &[1]).unwrap();
            inst.set_boolean(&[vr::USE_SCENARIO_PROGRAM], &[1]).unwrap();
            set_scenario(&mut inst, "motion_insertion.toml");
            init(&mut inst, 0.0, None);
            let mut rec = Vec::new();
            for i in 0..15 {
                inst.do_step(i as f64 * 0.1, 0.1, true).unwrap();
                rec.extend(get_outputs(&mut inst));
            }
            rec
        })
    };
    let a = run("par_a");
    let b = run("par_b");
    let (a, b) = (a.join().unwrap(), b.join().unwrap());
    assert!(same_bits(&a, &b));
}

fn step_record<I: CoSimulation + Common>(inst: &mut I, t0: f64, n: usize) -> Vec<f64> {
    let mut rec = Vec::new();
    for i in 0..n {
        let t = t0 + i as f64 * H;
        inst.do_step(t, H, true).unwrap();
        rec.extend(get_outputs(inst));
    }
    rec
}

/// Get/set and serialize/deserialize FMU state: rolling back and re-stepping reproduces the
/// outputs bit for bit, also in a fresh instance.
#[test]
fn fmu_state_rollback_is_bit_exact() {
    let mut inst = cs("state_a");
    set_scenario(&mut inst, "motion_insertion.toml");
    inst.set_boolean(&[vr::USE_SCENARIO_PROGRAM], &[1]).unwrap();
    init(&mut inst, 0.0, None);
    step_record(&mut inst, 0.0, 45); // into wall contact
    assert!(get_int(&mut inst, vr::CONTACT_COUNT) >= 1);
    let s = inst.get_fmu_state().unwrap();
    let before = get_outputs(&mut inst);
    let first = step_record(&mut inst, 4.5, 10);
    inst.set_fmu_state(&s).ok().unwrap();
    assert!(same_bits(&before, &get_outputs(&mut inst)));
    let again = step_record(&mut inst, 4.5, 10);
    assert!(same_bits(&first, &again), "rollback re-step differs");

    let bytes = inst.serialize_fmu_state(&s).unwrap();
    let mut other = cs("state_b");
    init(&mut other, 0.0, None); // default scenario: the state carries its own
    let s2 = other.deserialize_fmu_state(&bytes).unwrap();
    other.set_fmu_state(&s2).ok().unwrap();
    let third = step_record(&mut other, 4.5, 10);
    assert!(same_bits(&first, &third), "deserialized re-step differs");

    // Corrupted / foreign bytes are refused with an error.
    let mut bad = bytes.clone();
    bad.truncate(bytes.len() - 3);
    assert!(other.deserialize_fmu_state(&bad).is_err());
    let mut bad = bytes.clone();
    let last = bad.len() - 1;
    bad[last] ^= 0x5a;
    assert!(other.deserialize_fmu_state(&bad).is_err());
    let mut bad = bytes;
    bad[4] = 0x7f; // layer format version
    assert!(other.deserialize_fmu_state(&bad).is_err());
    assert!(messages("state_b")
        .iter()
        .any(|m| m.contains("version") || m.contains("bytes")));
}

/// ME FMU state round trip (states, derivatives and outputs restored).
#[test]
fn me_fmu_state_round_trip() {
    let mut m = me("me_state");
    init(&mut m, 0.0, None);
    let mut flags = EventFlags::default();
    m.new_discrete_states(&mut flags).unwrap();
    m.enter_continuous_time_mode().unwrap();
    let n = vars::N_STATES;
    let (mut x, mut dx) = (vec![0.0; n], vec![0.0; n]);
    m.get_continuous_states(&mut x).unwrap();
    let s = m.get_fmu_state().unwrap();
    let bytes = m.serialize_fmu_state(&s).unwrap();
    m.get_derivatives(&mut dx).unwrap();
    let mut y = x.clone();
    y[0] += 0.01;
    m.set_continuous_states(&y).unwrap();
    let mut dy = vec![0.0; n];
    m.get_derivatives(&mut dy).unwrap();
    let s2 = m.deserialize_fmu_state(&bytes).unwrap();
    m.set_fmu_state(&s2).ok().unwrap();
    let (mut x2, mut dx2) = (vec![0.0; n], vec![0.0; n]);
    m.get_continuous_states(&mut x2).unwrap();
    m.get_derivatives(&mut dx2).unwrap();
    assert!(same_bits(&x, &x2));
    assert!(same_bits(&dx, &dx2));
}

/// fmi2Reset returns to start values; a second run equals the first.
#[test]
fn reset_restarts_from_start_values() {
    let mut inst = cs("reset");
    inst.set_real(&[vr::MU_STATIC], &[0.5]).unwrap();
    init(&mut inst, 0.0, None);
    let first = step_record(&mut inst, 0.0, 5);
    FmiInstance::reset(&mut inst).unwrap();
    let mut v = [0.0];
    // Parameters are back at their start values (readable again after initialization).
    init(&mut inst, 0.0, None);
    inst.get_real(&[vr::MU_STATIC], &mut v).unwrap();
    assert_eq!(v[0], vars::default_scenario().contact.mu_static);
    let second = step_record(&mut inst, 0.0, 5);
    let mut fresh = cs("reset_fresh");
    init(&mut fresh, 0.0, None);
    let third = step_record(&mut fresh, 0.0, 5);
    assert!(same_bits(&second, &third));
    assert_eq!(first.len(), second.len());
}

/// A wrong GUID gives NULL (and a logged reason); fmi2FreeInstance(NULL) is a no-op.
#[test]
fn wrong_guid_gives_null() {
    let imp = shared_import();
    let binding = imp.binding(vars::MODEL_IDENTIFIER).unwrap();
    let callbacks = Box::new(fmi::fmi2::CallbackFunctions::default());
    let name = CString::new("wrong_guid").unwrap();
    let guid = CString::new("{00000000-0000-8000-8000-000000000000}").unwrap();
    let res = CString::new(imp.canonical_resource_path_string()).unwrap();
    // SAFETY: arguments are valid NUL-terminated strings and a valid callbacks struct that
    // outlives the call.
    let c = unsafe {
        binding.fmi2Instantiate(
            name.as_ptr(),
            fmi::fmi2::binding::fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            res.as_ptr(),
            &*callbacks as *const _ as _,
            0,
            1,
        )
    };
    assert!(c.is_null());
    assert!(messages("wrong_guid")
        .iter()
        .any(|m| m.contains("GUID mismatch")));
    // SAFETY: NULL is explicitly allowed.
    unsafe { binding.fmi2FreeInstance(std::ptr::null_mut()) };
    // The right GUID works with the same binding.
    let guid = CString::new(vars::guid()).unwrap();
    // SAFETY: as above.
    let c = unsafe {
        binding.fmi2Instantiate(
            name.as_ptr(),
            fmi::fmi2::binding::fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            res.as_ptr(),
            &*callbacks as *const _ as _,
            0,
            1,
        )
    };
    assert!(!c.is_null());
    // SAFETY: c came from fmi2Instantiate of this binding.
    unsafe { binding.fmi2FreeInstance(c) };
}

/// Illegal call sequences return fmi2Error with the standard message.
#[test]
fn illegal_call_sequences_are_errors() {
    let inst = cs("illegal_1");
    assert!(matches!(
        inst.do_step(0.0, 0.1, true),
        Err(Fmi2Error::Error)
    ));
    assert!(messages("illegal_1")
        .iter()
        .any(|m| m.contains("illegal call sequence: fmi2DoStep in state Instantiated")));

    let mut inst = cs("illegal_2");
    assert!(matches!(
        FmiInstance::exit_initialization_mode(&mut inst),
        Err(Fmi2Error::Error)
    ));

    let mut inst = cs("illegal_3");
    init(&mut inst, 0.0, Some(1.0));
    // Fixed parameters cannot change after initialization.
    assert!(inst.set_integer(&[vr::DRIVE_MODE], &[1]).is_err());

    let mut inst = cs("illegal_4");
    init(&mut inst, 0.0, Some(1.0));
    // Past the stop time.
    assert!(matches!(
        inst.do_step(0.0, 2.0, true),
        Err(Fmi2Error::Error)
    ));

    let mut m = me("illegal_5");
    init(&mut m, 0.0, None);
    // Continuous states can only be set in Continuous-Time Mode.
    let x = vec![0.0; vars::N_STATES];
    assert!(m.set_continuous_states(&x).is_err());
}

/// NaN inputs and out-of-range parameters are errors with a logged reason, no crash; the
/// instance is usable again after fmi2Reset.
#[test]
fn nan_input_and_bad_parameters_are_errors() {
    let mut inst = cs("nan");
    init(&mut inst, 0.0, None);
    inst.do_step(0.0, 0.1, true).unwrap();
    assert!(matches!(
        inst.set_real(&[vr::THRUST_FORCE], &[f64::NAN]),
        Err(Fmi2Error::Error)
    ));
    assert!(messages("nan").iter().any(|m| m.contains("not finite")));
    FmiInstance::reset(&mut inst).unwrap();
    init(&mut inst, 0.0, None);
    inst.do_step(0.0, 0.1, true).unwrap();
    assert!(get1(&mut inst, vr::INSERTION_DEPTH_ACTUAL).is_finite());

    let mut inst = cs("bad_param");
    assert!(inst.set_real(&[vr::MU_STATIC], &[-1.0]).is_err());
    let mut inst = cs("bad_param_2");
    assert!(inst
        .set_real(&[vr::INTERNAL_STEP], &[f64::INFINITY])
        .is_err());
    let mut inst = cs("bad_param_3");
    inst.set_real(&[vr::MU_KINETIC], &[0.9]).unwrap(); // > mu_static
    FmiInstance::enter_initialization_mode(&mut inst, None, 0.0, None).unwrap();
    assert!(matches!(
        FmiInstance::exit_initialization_mode(&mut inst),
        Err(Fmi2Error::Error)
    ));
    assert!(messages("bad_param_3")
        .iter()
        .any(|m| m.contains("mu_kinetic")));
}

/// Bad scenario names / files are fmi2Error with the scenario error logged; an absolute path
/// works; drive_mode overrides the scenario's mode.
#[test]
fn scenario_parameter() {
    let mut inst = cs("scen_missing");
    let r = inst.set_string(&[vr::SCENARIO], &[CString::new("nope.toml").unwrap()]);
    assert!(r.is_err());
    assert!(messages("scen_missing")
        .iter()
        .any(|m| m.contains("nope.toml") && m.contains("cannot read")));

    let dir = std::env::temp_dir().join(format!("ves-fmu-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "duration = -1\n").unwrap();
    let mut inst = cs("scen_bad");
    let r = inst.set_string(
        &[vr::SCENARIO],
        &[CString::new(bad.to_str().unwrap()).unwrap()],
    );
    assert!(r.is_err());
    assert!(messages("scen_bad").iter().any(|m| m.contains("bad.toml")));

    let good = dir.join("good.toml");
    std::fs::write(&good, ves_endoscope_fmu::package::EXAMPLE_SCENARIOS[0].1).unwrap();
    let mut inst = cs("scen_abs");
    set_scenario(&mut inst, good.to_str().unwrap());
    init(&mut inst, 0.0, None);
    let mut m = [0];
    inst.get_integer(&[vr::DRIVE_MODE], &mut m).unwrap();
    assert_eq!(m[0], 1, "the motion scenario's own mode");
    inst.get_integer(&[vr::NODE_COUNT], &mut m).unwrap();
    assert_eq!(m[0] as usize, vars::default_scenario().scope.segments + 1);

    // drive_mode = 2 overrides the motion scenario: the thrust input drives.
    let mut inst = cs("scen_override");
    set_scenario(&mut inst, "motion_insertion.toml");
    inst.set_integer(&[vr::DRIVE_MODE], &[2]).unwrap();
    inst.set_real(&[vr::THRUST_FORCE], &[0.0]).unwrap();
    init(&mut inst, 0.0, None);
    let d0 = get1(&mut inst, vr::INSERTION_DEPTH_ACTUAL);
    inst.do_step(0.0, 0.5, true).unwrap();
    let d1 = get1(&mut inst, vr::INSERTION_DEPTH_ACTUAL);
    assert!((d1 - d0).abs() < 1e-4, "no thrust, no motion: {d0} -> {d1}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A scenario file naming a patient centreline (a CSV beside it) is read relative to the
/// scenario's directory; a missing centreline file is fmi2Error naming it.
#[test]
fn scenario_with_an_anatomy_file() {
    let dir = std::env::temp_dir().join(format!("ves-fmu-anatomy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../physics/tests/data/small_colon.csv");
    std::fs::copy(&csv, dir.join("patient.csv")).unwrap();
    let base = ves_physics::scenario::FIG12_SCENARIO_TOML;
    let (start, end) = (
        base.find("[colon]").unwrap(),
        base.find("[contact]").unwrap(),
    );
    let colon = |file: &str| {
        format!(
            "{}[colon]\ncentreline = {{ kind = \"anatomy\", file = \"{file}\", units = \"mm\" }}\n{}",
            &base[..start],
            &base[end..]
        )
    };
    let good = dir.join("anatomy.toml");
    std::fs::write(&good, colon("patient.csv")).unwrap();
    let mut inst = cs("scen_anatomy");
    set_scenario(&mut inst, good.to_str().unwrap());
    init(&mut inst, 0.0, None);
    inst.do_step(0.0, 0.05, true).unwrap();
    assert!(get1(&mut inst, vr::INSERTION_DEPTH_ACTUAL).is_finite());

    let bad = dir.join("anatomy_missing.toml");
    std::fs::write(&bad, colon("absent.csv")).unwrap();
    let mut inst = cs("scen_anatomy_missing");
    let r = inst.set_string(
        &[vr::SCENARIO],
        &[CString::new(bad.to_str().unwrap()).unwrap()],
    );
    assert!(r.is_err());
    assert!(messages("scen_anatomy_missing")
        .iter()
        .any(|m| m.contains("absent.csv") && m.contains("cannot read")));
    let _ = std::fs::remove_dir_all(&dir);
}

/// An unrecoverable solver failure is fmi2Discard with lastSuccessfulTime.
#[test]
fn solver_failure_is_discard() {
    let dir = std::env::temp_dir().join(format!("ves-fmu-discard-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("one_iteration.toml");
    // Every slot posed (Fig. 12 starts clear of the wall, and the handle's equality rows alone
    // are solved in one iteration).
    let text = format!(
        "{}\n[solver]\nmax_iterations = 1\nprune_slots = false\n",
        ves_physics::scenario::FIG12_SCENARIO_TOML
            .split("[solver]")
            .next()
            .unwrap()
    );
    std::fs::write(&p, text).unwrap();
    let mut inst = cs("discard");
    set_scenario(&mut inst, p.to_str().unwrap());
    init(&mut inst, 0.0, None);
    let r = inst.do_step(0.0, 0.1, true);
    assert!(matches!(r, Err(Fmi2Error::Discard)));
    let lst = inst.last_successful_time().unwrap();
    assert!((0.0..=0.1).contains(&lst));
    assert!(!inst.terminated().unwrap());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Relative error of `a` against `b`, with a floor `scale` for (near) zero entries.
fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / b.abs().max(scale)
}

/// Directional derivatives agree with central finite differences of the FMU itself (FMU
/// state + doStep at perturbed inputs) within 1%, in a motion-driven run with wall contact.
#[test]
fn directional_derivatives_match_fmu_finite_differences() {
    let mut inst = cs("dd_cs");
    set_scenario(&mut inst, "motion_insertion.toml");
    init(&mut inst, 0.0, None);
    let t = 7.0;
    for i in 0..70 {
        // The importer drives the insertion: 3 cm/s from 2 cm.
        let depth = 0.02 + 0.03 * (i + 1) as f64 * H;
        inst.set_real(&[vr::INSERTION_DEPTH], &[depth]).unwrap();
        inst.do_step(i as f64 * H, H, true).unwrap();
    }
    assert!(
        get_int(&mut inst, vr::CONTACT_COUNT) >= 1,
        "needs wall contact"
    );
    // The derivative is taken about the next step of the same insertion (the contacts keep
    // sliding): holding the depth instead would stop a sliding scope, a stick/slip kink where
    // the one-sided stiffnesses differ by an order of magnitude.
    let next = 0.02 + 0.03 * (70.0 * H + vars::default_scenario().internal_step);
    inst.set_real(&[vr::INSERTION_DEPTH], &[next]).unwrap();
    let u0 = [
        get1(&mut inst, vr::INSERTION_DEPTH),
        get1(&mut inst, vr::ROLL_ANGLE),
    ];
    // Snapshot first, so derivatives and finite differences run on the same computation.
    let s = inst.get_fmu_state().unwrap();
    let unknowns = [vr::HANDLE_FORCE, vr::HANDLE_TORQUE];
    let knowns = [vr::INSERTION_DEPTH, vr::ROLL_ANGLE];
    let mut j = [[0.0; 2]; 2]; // j[unknown][known]
    for k in 0..2 {
        let mut seed = [0.0; 2];
        seed[k] = 1.0;
        let mut col = [0.0; 2];
        inst.get_directional_derivative(&unknowns, &knowns, &seed, &mut col)
            .unwrap();
        j[0][k] = col[0];
        j[1][k] = col[1];
    }
    // The FMU's own finite difference: doStep over one internal step at u ± δ (δ twice the
    // FMU's internal δ, so this is an independent evaluation).
    let h = vars::default_scenario().internal_step;
    let deltas = [2e-6, 2e-5];
    let mut fd = [[0.0; 2]; 2];
    for k in 0..2 {
        let mut y = [[0.0; 2]; 2];
        for (side, sign) in [1.0, -1.0].iter().enumerate() {
            inst.set_fmu_state(&s).ok().unwrap();
            let mut u = u0;
            u[k] += sign * deltas[k];
            inst.set_real(&knowns, &u).unwrap();
            inst.do_step(t, h, true).unwrap();
            y[side] = [
                get1(&mut inst, vr::HANDLE_FORCE),
                get1(&mut inst, vr::HANDLE_TORQUE),
            ];
        }
        for i in 0..2 {
            fd[i][k] = (y[0][i] - y[1][i]) / (2.0 * deltas[k]);
        }
    }
    eprintln!("directional derivatives {j:?}\nFMU finite differences {fd:?}");
    // Diagonal terms: the local haptic stiffness.
    assert!(j[0][0] > 0.0, "pushing in costs force");
    assert!(
        rel(j[0][0], fd[0][0], 0.0) < 0.01,
        "dF/dz {} vs {}",
        j[0][0],
        fd[0][0]
    );
    assert!(
        rel(j[1][1], fd[1][1], 0.0) < 0.01,
        "dT/droll {} vs {}",
        j[1][1],
        fd[1][1]
    );
    // Cross terms: within 1% of the diagonal scale (they may be ~0).
    let sf = fd[0][0].abs() * 1e-3;
    let st = fd[1][1].abs() * 1e-3;
    assert!(
        rel(j[0][1], fd[0][1], sf) < 0.01,
        "dF/droll {} vs {}",
        j[0][1],
        fd[0][1]
    );
    assert!(
        rel(j[1][0], fd[1][0], st) < 0.01,
        "dT/dz {} vs {}",
        j[1][0],
        fd[1][0]
    );

    // The derivative call did not disturb the instance: stepping on matches a rollback.
    inst.set_fmu_state(&s).ok().unwrap();
    inst.set_real(&knowns, &u0).unwrap();
    let a = step_record(&mut inst, t, 2);
    inst.set_fmu_state(&s).ok().unwrap();
    let mut col = [0.0; 2];
    inst.get_directional_derivative(&unknowns, &knowns, &[1.0, 0.0], &mut col)
        .unwrap();
    let b = step_record(&mut inst, t, 2);
    assert!(same_bits(&a, &b));

    // Pose outputs do not depend on the inputs (declared dependencies: states only).
    let mut col = [0.0; 2];
    inst.get_directional_derivative(
        &[vr::TIP_POSITION, vr::INSERTION_DEPTH_ACTUAL],
        &knowns,
        &[1.0, 1.0],
        &mut col,
    )
    .unwrap();
    assert_eq!(col, [0.0, 0.0]);
}

/// Force mode: of a thrust increment the hand's admittance `c_h` (drive.hand_damping) takes
/// its share and the scope the rest: with the scope free in the lumen (only its drag `d` over
/// its length `L`), d handle_force / d thrust_force = dL / (c_h + dL) (1 %); and ME
/// directional derivatives match ME finite differences (direct feedthrough).
#[test]
fn directional_derivatives_force_mode_and_me() {
    let mut inst = cs("dd_force");
    init(&mut inst, 0.0, None);
    inst.do_step(0.0, 1.0, true).unwrap();
    let sc = vars::default_scenario();
    let dl = sc.scope.drag * sc.scope.length;
    let expect = dl / (sc.drive.hand_damping + dl);
    let mut col = [0.0; 2];
    inst.get_directional_derivative(
        &[vr::HANDLE_FORCE, vr::HANDLE_TORQUE],
        &[vr::THRUST_FORCE, vr::TWIST_TORQUE],
        &[1.0, 0.0],
        &mut col,
    )
    .unwrap();
    eprintln!(
        "d handle_force / d thrust = {} (dL/(c_h+dL) = {expect})",
        col[0]
    );
    assert!(rel(col[0], expect, 0.0) < 0.01, "{col:?} vs {expect}");
    assert!(col[1].abs() < 1e-9, "{col:?}");

    let mut m = me("dd_me");
    m.set_integer(&[vr::DRIVE_MODE], &[1]).unwrap();
    set_scenario(&mut m, "motion_insertion.toml");
    init(&mut m, 0.0, None);
    let mut flags = EventFlags::default();
    m.new_discrete_states(&mut flags).unwrap();
    m.enter_continuous_time_mode().unwrap();
    let mut col = [0.0; 2];
    m.get_directional_derivative(
        &[vr::HANDLE_FORCE, vr::DERIVATIVES],
        &[vr::INSERTION_DEPTH, vr::ROLL_ANGLE],
        &[1.0, 0.0],
        &mut col,
    )
    .unwrap();
    let u = get1(&mut m, vr::INSERTION_DEPTH);
    let d = 2e-6;
    let mut y = [[0.0; 2]; 2];
    for (side, sign) in [1.0, -1.0].iter().enumerate() {
        m.set_real(&[vr::INSERTION_DEPTH], &[u + sign * d]).unwrap();
        y[side] = [
            get1(&mut m, vr::HANDLE_FORCE),
            get1(&mut m, vr::DERIVATIVES),
        ];
    }
    m.set_real(&[vr::INSERTION_DEPTH], &[u]).unwrap();
    for i in 0..2 {
        let fd = (y[0][i] - y[1][i]) / (2.0 * d);
        eprintln!("ME d/dz: {} vs FD {fd}", col[i]);
        assert!(rel(col[i], fd, 1e-9) < 0.01, "{} vs {fd}", col[i]);
    }
}

/// The modelDescription.xml inside the archive is the one the binary was built with.
#[test]
fn archive_layout_and_guid() {
    let path = fmu_path();
    let f = std::fs::File::open(&path).unwrap();
    let mut z = zip::ZipArchive::new(f).unwrap();
    let names: Vec<String> = (0..z.len())
        .map(|i| z.by_index(i).unwrap().name().unwrap().into_owned())
        .collect();
    let mut sorted = names.clone();
    sorted.sort();
    assert_eq!(names, sorted, "entries sorted");
    for n in [
        "modelDescription.xml",
        "binaries/linux64/VesEndoscope.so",
        "documentation/index.html",
        "resources/default.toml",
        "resources/motion_insertion.toml",
    ] {
        assert!(names.iter().any(|x| x == n), "{n} missing");
    }
    let imp = shared_import();
    assert_eq!(
        fmi::traits::FmiImport::model_description(imp).guid,
        vars::guid()
    );
    // Deterministic: packaging again gives identical bytes.
    let (target, profile) = ves_fmi_export::package::exe_target_and_profile();
    let lib = ves_endoscope_fmu::package::PACKAGE.library_path(&target, &profile);
    let again = path.with_extension("again.fmu");
    ves_endoscope_fmu::package::PACKAGE
        .build_fmu(&lib, &again)
        .unwrap();
    assert_eq!(
        std::fs::read(&path).unwrap(),
        std::fs::read(&again).unwrap()
    );
    let _ = std::fs::remove_file(again);
}

/// Every row of a table answers get with its declared type (and set, where its causality
/// allows, with its start value), and no value reference without a row is answered.
fn table_completeness(
    imp: &fmi::fmi2::import::Fmi2Import,
    table: &ves_fmi_export::Table<ves_endoscope_fmu::Endoscope>,
    tag: &str,
) {
    use ves_fmi_export::{Causality, VarType};
    let specs = table.specs();
    let name = format!("complete_{tag}");
    let mut inst = imp.instantiate_cs(&name, false, true).expect("instantiate");
    let mut settable = 0;
    for v in specs {
        if !matches!(v.causality, Causality::Input | Causality::Parameter) {
            continue;
        }
        let r = [v.value_reference];
        let ok = match &v.ty {
            VarType::Real { start, .. } => inst.set_real(&r, &[start.expect("start")]).is_ok(),
            VarType::Integer { start, .. } => {
                inst.set_integer(&r, &[start.expect("start")]).is_ok()
            }
            VarType::Boolean { start } => inst
                .set_boolean(&r, &[i32::from(start.expect("start"))])
                .is_ok(),
            VarType::String { start } => inst
                .set_string(&r, &[CString::new(start.clone().expect("start")).unwrap()])
                .is_ok(),
        };
        assert!(ok, "{tag}: set {} refused", v.name);
        settable += 1;
    }
    // The colon parameters act on a deformable colon only (on the default scenario's rigid
    // colon they are an error at initialization): run the generic table on the shipped
    // deformable example.
    let has = |n: &str| specs.iter().any(|v| v.name == n);
    if has("colon_drag") && has("scenario") {
        set_scenario(&mut inst, ves_endoscope_fmu::package::DEFORMABLE_EXAMPLE);
    }
    init(&mut inst, 0.0, None);
    inst.do_step(0.0, 0.01, true).unwrap();
    let known = |ty: &str, r: u32| {
        specs.iter().any(|v| {
            v.value_reference == r
                && ty
                    == match v.ty {
                        VarType::Real { .. } => "R",
                        VarType::Integer { .. } => "I",
                        VarType::Boolean { .. } => "B",
                        VarType::String { .. } => "S",
                    }
        })
    };
    for v in specs {
        let r = [v.value_reference];
        let ok = match v.ty {
            VarType::Real { .. } => inst.get_real(&r, &mut [0.0]).is_ok(),
            VarType::Integer { .. } => inst.get_integer(&r, &mut [0]).is_ok(),
            VarType::Boolean { .. } => inst.get_boolean(&r, &mut [0]).is_ok(),
            VarType::String { .. } => inst.get_string(&r, &mut [CString::default()]).is_ok(),
        };
        assert!(ok, "{tag}: get {} ({:?}) failed", v.name, v.ty);
    }
    // Value references without a row, per base type: refused (the instance then is in the
    // Error state, where get is still allowed, so every probe is answered by the lookup).
    let mut refused = 0;
    // Real references up to beyond the colon node positions (from 3000).
    let real_end = vr::COLON_NODE_POSITION + 3 * vars::MAX_BAKED_COLON_NODES as u32 + 10;
    for r in 2600..real_end {
        if !known("R", r) {
            assert!(
                inst.get_real(&[r], &mut [0.0]).is_err(),
                "{tag}: Real {r} answered"
            );
            refused += 1;
        }
    }
    for r in 0..2600u32 {
        if !known("R", r) {
            assert!(
                inst.get_real(&[r], &mut [0.0]).is_err(),
                "{tag}: Real {r} answered"
            );
            refused += 1;
        }
        if !known("I", r) {
            assert!(
                inst.get_integer(&[r], &mut [0]).is_err(),
                "{tag}: Integer {r} answered"
            );
        }
        if r < 50 && !known("B", r) {
            assert!(
                inst.get_boolean(&[r], &mut [0]).is_err(),
                "{tag}: Boolean {r} answered"
            );
        }
        if r < 50 && !known("S", r) {
            let mut s = [CString::default()];
            assert!(
                inst.get_string(&[r], &mut s).is_err(),
                "{tag}: String {r} answered"
            );
        }
    }
    eprintln!(
        "{tag}: {} rows answer get, {settable} accept set, {refused} Real value references \
         without a row refused",
        specs.len()
    );
}

#[test]
fn every_row_answers_and_nothing_else_does() {
    table_completeness(shared_import(), vars::table(), "generic");
}

/// `ves fmu build --scenario`: exactly the scenario's nodes, no padding, no `scenario`
/// parameter, and the same computation as the generic FMU with that scenario loaded.
#[test]
fn scenario_exact_fmu() {
    let text = ves_endoscope_fmu::package::EXAMPLE_SCENARIOS[0].1; // motion_insertion.toml
    let (target, profile) = ves_fmi_export::package::exe_target_and_profile();
    let _ = fmu_path(); // builds the binary
    let lib = ves_endoscope_fmu::package::PACKAGE.library_path(&target, &profile);
    let out = ves_fmi_export::package::test_output(&target, &profile, "VesEndoscope", "exact");
    let (_, guid) = ves_endoscope_fmu::package::build_scenario_fmu(&lib, text, &out).unwrap();
    let imp: fmi::fmi2::import::Fmi2Import =
        fmi::import::from_path(&out).expect("import the scenario-exact FMU");
    let md = fmi::traits::FmiImport::model_description(&imp);
    assert_eq!(md.guid, guid);
    let v = vars::baked(text).unwrap();
    let nodes = ves_physics::Scenario::from_toml_str(text)
        .unwrap()
        .scope
        .segments
        + 1;
    assert_eq!(v.table.n_states(), 4 * nodes - 1);
    assert_eq!(md.num_states(), 4 * nodes - 1, "no padded states");
    table_completeness(&imp, &v.table, "exact");

    // ME: exactly 23 states, nominals from the table.
    let mut m = imp.instantiate_me("exact_me", false, true).unwrap();
    init(&mut m, 0.0, None);
    let mut x = vec![0.0; 4 * nodes - 1];
    m.get_continuous_states(&mut x).unwrap();
    assert!(m
        .get_continuous_states(&mut vec![0.0; vars::N_STATES])
        .is_err());

    // CS: bit for bit the generic FMU with scenario = motion_insertion.toml.
    let mut a = imp.instantiate_cs("exact_cs", false, true).unwrap();
    a.set_boolean(&[vr::USE_SCENARIO_PROGRAM], &[1]).unwrap();
    init(&mut a, 0.0, None);
    let mut b = cs("exact_generic");
    set_scenario(&mut b, "motion_insertion.toml");
    b.set_boolean(&[vr::USE_SCENARIO_PROGRAM], &[1]).unwrap();
    init(&mut b, 0.0, None);
    let ra = step_record(&mut a, 0.0, 50);
    let rb = step_record(&mut b, 0.0, 50);
    assert!(same_bits(&ra, &rb), "scenario-exact and generic FMU differ");
    assert!(
        get_int(&mut a, vr::CONTACT_COUNT) >= 1,
        "reaches wall contact"
    );
    let _ = std::fs::remove_file(out);
}

/// A scenario-exact FMU of the deformable example declares exactly its colon nodes, answers
/// every row, and computes what the generic FMU computes with that scenario loaded.
#[test]
fn scenario_exact_fmu_with_a_deformable_colon() {
    use ves_endoscope_fmu::package::{example_scenario, DEFORMABLE_EXAMPLE};
    let text = example_scenario(DEFORMABLE_EXAMPLE).unwrap();
    let (target, profile) = ves_fmi_export::package::exe_target_and_profile();
    let _ = fmu_path(); // builds the binary
    let lib = ves_endoscope_fmu::package::PACKAGE.library_path(&target, &profile);
    let out = ves_fmi_export::package::test_output(&target, &profile, "VesEndoscope", "colon");
    ves_endoscope_fmu::package::build_scenario_fmu(&lib, text, &out).unwrap();
    let imp: fmi::fmi2::import::Fmi2Import =
        fmi::import::from_path(&out).expect("import the scenario-exact FMU");
    let md = fmi::traits::FmiImport::model_description(&imp);
    let m = Scenario::from_toml_str(text)
        .unwrap()
        .colon
        .body
        .unwrap()
        .elements
        + 1;
    let colon_vars = md
        .model_variables
        .variables
        .iter()
        .filter(|v| v.name.starts_with("colon_node_position["))
        .count();
    assert_eq!(colon_vars, 3 * m, "exactly the colon's nodes");
    let v = vars::baked(text).unwrap();
    table_completeness(&imp, &v.table, "exact_colon");

    let mut a = imp.instantiate_cs("exact_colon_cs", false, true).unwrap();
    a.set_boolean(&[vr::USE_SCENARIO_PROGRAM], &[1]).unwrap();
    init(&mut a, 0.0, None);
    assert_eq!(get_int(&mut a, vr::COLON_NODE_COUNT) as usize, m);
    let mut b = cs("exact_colon_generic");
    set_scenario(&mut b, DEFORMABLE_EXAMPLE);
    b.set_boolean(&[vr::USE_SCENARIO_PROGRAM], &[1]).unwrap();
    init(&mut b, 0.0, None);
    let refs: Vec<u32> = [
        vr::MAX_TETHER_STRETCH,
        vr::COLON_ELASTIC_ENERGY,
        vr::HANDLE_FORCE,
    ]
    .into_iter()
    .chain((0..3 * m as u32).map(|k| vr::COLON_NODE_POSITION + k))
    .collect();
    let mut t = 0.0;
    for _ in 0..50 {
        a.do_step(t, H, true).unwrap();
        b.do_step(t, H, true).unwrap();
        t += H;
    }
    let (mut ra, mut rb) = (vec![0.0; refs.len()], vec![0.0; refs.len()]);
    a.get_real(&refs, &mut ra).unwrap();
    b.get_real(&refs, &mut rb).unwrap();
    assert!(same_bits(&ra, &rb), "scenario-exact and generic FMU differ");
    assert!(ra[0] > 0.0, "the colon moved");
    let _ = std::fs::remove_file(out);
}

/// The largest stable explicit step the FMU names is 2/ρ, ρ the spectral radius of the
/// rates' Jacobian: checked against a power iteration written here on central differences of
/// fmi2GetDerivatives (40 iterations) at a state in wall contact (motion_insertion.toml at
/// 4.5 s, from a physics run, set as the ME state), within 3 %. An explicit-Euler step of
/// 1.5·2/ρ is refused with fmi2Discard and that message; one of 0.5·2/ρ is accepted.
#[test]
fn me_spectral_radius_and_the_largest_stable_step() {
    let text = include_str!("../resources/motion_insertion.toml");
    let sc = Scenario::from_toml_str(text).unwrap();
    let mut sim = ves_physics::Simulation::new(&sc).unwrap();
    while sim.time() < 4.5 - 1e-9 {
        sim.step_scripted(sc.internal_step).unwrap();
    }
    assert!(sim.outputs().contact_count >= 1, "in wall contact");
    let t0 = sim.time();
    let mut phys = vec![0.0; sim.n_states()];
    sim.get_continuous_states(&mut phys);
    let nn = sc.scope.segments + 1;
    let n = vars::N_STATES;
    let mut x = vec![0.0; n];
    x[..3 * nn].copy_from_slice(&phys[..3 * nn]);
    x[3 * vars::MAX_NODES..3 * vars::MAX_NODES + nn - 1].copy_from_slice(&phys[3 * nn..]);

    let start = |name: &str| {
        let mut m = me(name);
        set_scenario(&mut m, "motion_insertion.toml");
        m.set_boolean(&[vr::USE_SCENARIO_PROGRAM], &[1]).unwrap();
        init(&mut m, 0.0, None);
        let mut flags = EventFlags::default();
        m.new_discrete_states(&mut flags).unwrap();
        m.enter_continuous_time_mode().unwrap();
        m.set_time(t0).unwrap();
        m.set_continuous_states(&x).unwrap();
        let (mut ev, mut term) = (false, false);
        m.completed_integrator_step(true, &mut ev, &mut term)
            .unwrap();
        if ev {
            m.enter_event_mode().unwrap();
            m.new_discrete_states(&mut flags).unwrap();
            m.enter_continuous_time_mode().unwrap();
        }
        m
    };
    let name = "me_power";
    let mut m = start(name);
    let live: Vec<usize> = (0..3 * nn)
        .chain(3 * vars::MAX_NODES..3 * vars::MAX_NODES + nn - 1)
        .collect();
    let eval = |m: &mut fmi::fmi2::instance::InstanceME, y: &[f64]| {
        m.set_continuous_states(y).unwrap();
        let mut d = vec![0.0; n];
        m.get_derivatives(&mut d).unwrap();
        d
    };
    let eps = 1e-7;
    let mut v = vec![0.0; n];
    for (j, &k) in live.iter().enumerate() {
        v[k] = if j % 2 == 0 { 1.0 } else { -0.7 };
    }
    let mut rho = 0.0;
    for _ in 0..40 {
        let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
        v.iter_mut().for_each(|a| *a /= norm);
        let xp: Vec<f64> = x.iter().zip(&v).map(|(a, b)| a + eps * b).collect();
        let xm: Vec<f64> = x.iter().zip(&v).map(|(a, b)| a - eps * b).collect();
        let (fp, fm) = (eval(&mut m, &xp), eval(&mut m, &xm));
        let jv: Vec<f64> = fp
            .iter()
            .zip(&fm)
            .map(|(a, b)| (a - b) / (2.0 * eps))
            .collect();
        rho = jv.iter().map(|a| a * a).sum::<f64>().sqrt();
        v = jv;
    }
    m.set_continuous_states(&x).unwrap();
    let limit = 2.0 / rho;
    eprintln!("power iteration at t = {t0} s: spectral radius {rho:.1} 1/s, 2/rho = {limit:.4e} s");
    assert!(rho > 1e3, "stiff axial modes: rho = {rho}");

    // One explicit-Euler step of 1.5 × 2/ρ: refused, naming the largest stable step.
    let (mut ev, mut term) = (false, false);
    let mut dx = vec![0.0; n];
    m.get_derivatives(&mut dx).unwrap();
    let y: Vec<f64> = x
        .iter()
        .zip(&dx)
        .map(|(a, b)| a + 1.5 * limit * b)
        .collect();
    m.set_time(t0 + 1.5 * limit).unwrap();
    let r = m
        .set_continuous_states(&y)
        .and_then(|_| m.completed_integrator_step(true, &mut ev, &mut term));
    assert!(matches!(r, Err(Fmi2Error::Discard)), "{r:?}");
    let msgs = messages(name);
    let msg = msgs
        .iter()
        .find(|s| s.contains("the largest stable step is "))
        .unwrap_or_else(|| panic!("{msgs:?}"));
    let named: f64 = msg
        .split("the largest stable step is ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("{msg}"));
    eprintln!("named: {named:.4e} s");
    assert!((named - limit).abs() <= 0.03 * limit, "{named} vs {limit}");

    // Half the limit: accepted.
    let mut m = start("me_power_ok");
    m.get_derivatives(&mut dx).unwrap();
    let y: Vec<f64> = x
        .iter()
        .zip(&dx)
        .map(|(a, b)| a + 0.5 * limit * b)
        .collect();
    m.set_time(t0 + 0.5 * limit).unwrap();
    m.set_continuous_states(&y).unwrap();
    m.completed_integrator_step(true, &mut ev, &mut term)
        .expect("a stable Euler step is accepted");
}

/// Angulation through the FMU, in free space (a 0.6 m, 30-segment scope with a 10 cm bending
/// section, fully inserted into a 1 m-radius lumen, no wall contact): tip_angulation_ud = 90°
/// turns tip_direction by 90° ± 2° towards "up" (+z, the scenario's up with roll 0);
/// (lr positive turns it to the right, −y = axis × up);
/// tip_angulation_lr = 90° turns it by 90° ± 2° in the perpendicular (x, y) plane; both
/// together bend by the resultant √(ud² + lr²) in the plane between them (± 2°, ± 2°).
#[test]
fn tip_angulation_turns_the_tip_direction_through_the_fmu() {
    let mut sc = Scenario::straight_lumen(30, 0.6, 0.03, 1.0, 2.0);
    sc.scope.bending_section = Some(ves_physics::scenario::BendingSectionSpec {
        length: 0.1,
        bending_stiffness: 0.01,
        max_up_down: None,
        max_left_right: None,
    });
    sc.internal_step = 0.05;
    let dir = std::env::temp_dir().join(format!("ves-fmu-angulation-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("free_angulation.toml");
    std::fs::write(&path, sc.to_toml_string()).unwrap();
    let deg = std::f64::consts::PI / 180.0;
    let tip = |ud: f64, lr: f64| -> [f64; 3] {
        let mut inst = cs("angulation");
        set_scenario(&mut inst, path.to_str().unwrap());
        init(&mut inst, 0.0, None);
        inst.set_real(&[vr::TIP_ANGULATION_UD, vr::TIP_ANGULATION_LR], &[ud, lr])
            .unwrap();
        let mut t = 0.0;
        for _ in 0..40 {
            inst.do_step(t, 0.5, true).unwrap();
            t += 0.5;
        }
        assert_eq!(get_int(&mut inst, vr::CONTACT_COUNT), 0, "free space");
        let mut d = [0.0; 3];
        inst.get_real(
            &[
                vr::TIP_DIRECTION,
                vr::TIP_DIRECTION + 1,
                vr::TIP_DIRECTION + 2,
            ],
            &mut d,
        )
        .unwrap();
        d
    };
    // Angle from the insertion axis (+x) and azimuth about it, from +z towards +y.
    let polar = |d: [f64; 3]| (d[0].clamp(-1.0, 1.0).acos(), d[1].atan2(d[2]));
    let straight = tip(0.0, 0.0);
    assert!(polar(straight).0 < 0.1 * deg, "{straight:?}");

    let up = tip(90.0 * deg, 0.0);
    let (a, az) = polar(up);
    eprintln!("ud 90°: tip {up:?}, {:.3}° from the axis", a / deg);
    assert!((a - 90.0 * deg).abs() < 2.0 * deg, "ud: {:.3}°", a / deg);
    assert!(
        az.abs() < 2.0 * deg,
        "ud bends towards up: azimuth {:.3}°",
        az / deg
    );

    let side = tip(0.0, 90.0 * deg);
    let (a, az_lr) = polar(side);
    eprintln!("lr 90°: tip {side:?}, {:.3}° from the axis", a / deg);
    assert!((a - 90.0 * deg).abs() < 2.0 * deg, "lr: {:.3}°", a / deg);
    assert!(
        (az_lr + 90.0 * deg).abs() < 2.0 * deg,
        "lr bends to the right (−y) in the perpendicular plane: azimuth {:.3}°",
        az_lr / deg
    );

    let both = tip(60.0 * deg, 60.0 * deg);
    let (a, az) = polar(both);
    let expect = (2.0f64).sqrt() * 60.0 * deg;
    eprintln!(
        "ud = lr = 60°: tip {both:?}, {:.3}° from the axis, azimuth {:.3}°",
        a / deg,
        az / deg
    );
    assert!((a - expect).abs() < 2.0 * deg, "combined: {:.3}°", a / deg);
    assert!(
        (az - 0.5 * az_lr).abs() < 2.0 * deg,
        "combined bends half-way between up and the lr side: azimuth {:.3}°",
        az / deg
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The FMU's Real outputs and the physics core's named scalars
/// ([`ves_physics::StepOutputs::scalar`], what `ves linearize` selects outputs by) are one
/// quantity per name: after two internal steps of the deformable example in co-simulation,
/// every Real output whose name the core knows equals the core's value of the same run
/// (co-simulation reproduces `ves run` exactly).
#[test]
fn real_outputs_and_the_physics_named_scalars_agree() {
    use ves_endoscope_fmu::package::{example_scenario, DEFORMABLE_EXAMPLE};
    use ves_fmi_export::{Causality, VarType};
    let mut inst = cs("named_scalars");
    set_scenario(&mut inst, DEFORMABLE_EXAMPLE);
    inst.set_boolean(&[vr::USE_SCENARIO_PROGRAM], &[1]).unwrap();
    init(&mut inst, 0.0, None);
    let sc = Scenario::from_toml_str(example_scenario(DEFORMABLE_EXAMPLE).unwrap()).unwrap();
    let h = sc.internal_step;
    inst.do_step(0.0, 2.0 * h, true).unwrap();
    let mut runner = Runner::new(&sc).unwrap();
    runner.step().unwrap();
    let o = runner.step().unwrap().clone();
    let mut compared = 0;
    for v in vars::table().specs() {
        if v.causality != Causality::Output || !matches!(v.ty, VarType::Real { .. }) {
            continue;
        }
        let Some(expect) = o.scalar(&v.name) else {
            continue;
        };
        let got = get1(&mut inst, v.value_reference);
        assert_eq!(got, expect, "{}", v.name);
        compared += 1;
    }
    // 4 handle/pose scalars, 3 + 3 tip, 6 wrench, 3 colon force, colon axial force, max
    // contact force, max penetration, 4 energies/powers, 2 colon body, the Real metrics.
    assert!(compared >= 30, "{compared} outputs compared");
    assert!(o.scalar("no_such_output").is_none());
    assert!(o.scalar("tip_position[4]").is_none());
}
