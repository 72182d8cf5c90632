//! The deformable colon (`[colon.body]`) through the packaged `VesEndoscope.fmu`, loaded with
//! the `fmi` crate's importer: the shipped example `deformable_bend.toml` runs in
//! co-simulation equal to the physics runner, its colon outputs move, the colon parameters
//! act on the colon body they name, and what cannot work is refused with the reason.

mod common;

use std::ffi::CString;

use common::*;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::Fmi2Error;
use fmi::traits::{FmiInstance, FmiStatus};
use ves_endoscope_fmu::package::{example_scenario, DEFORMABLE_EXAMPLE};
use ves_physics::geometry::V3;
use ves_physics::{Runner, Scenario};

/// Communication step [s] (20 internal steps).
const H: f64 = 0.1;
/// Simulated time of the runs [s]: the scope meets the bend at about 4 s.
const T_END: f64 = 7.0;

fn example() -> Scenario {
    Scenario::from_toml_str(example_scenario(DEFORMABLE_EXAMPLE).unwrap()).unwrap()
}

/// A CS instance running the example's own programs, with `params` (vr, value) set.
fn deformable(name: &str, params: &[(u32, f64)]) -> InstanceCS {
    let mut inst = cs(name);
    set_scenario(&mut inst, DEFORMABLE_EXAMPLE);
    inst.set_boolean(&[vr::USE_SCENARIO_PROGRAM], &[1]).unwrap();
    for &(r, v) in params {
        inst.set_real(&[r], &[v]).expect("set a colon parameter");
    }
    init(&mut inst, 0.0, None);
    inst
}

/// All `colon_node_position` outputs of the generic table (padded).
fn colon_positions<I: Common>(inst: &mut I) -> Vec<V3> {
    let refs: Vec<u32> = (0..3 * vars::MAX_COLON_NODES as u32)
        .map(|k| vr::COLON_NODE_POSITION + k)
        .collect();
    let mut v = vec![0.0; refs.len()];
    inst.get_real(&refs, &mut v).unwrap();
    v.chunks(3).map(|c| V3::new(c[0], c[1], c[2])).collect()
}

/// The colon outputs: stretch, energy, relayouts (as f64), then every node coordinate.
fn colon_record<I: Common>(inst: &mut I) -> Vec<f64> {
    let mut v = vec![
        get1(inst, vr::MAX_TETHER_STRETCH),
        get1(inst, vr::COLON_ELASTIC_ENERGY),
        f64::from(get_int(inst, vr::COLON_RELAYOUTS)),
        get1(inst, vr::HANDLE_FORCE),
    ];
    v.extend(colon_positions(inst).iter().flat_map(|p| [p.x, p.y, p.z]));
    v
}

fn step_to<I: CoSimulation>(inst: &mut I, t0: f64, t1: f64) {
    let n = ((t1 - t0) / H).round() as usize;
    for i in 0..n {
        let t = t0 + i as f64 * H;
        inst.do_step(t, H, true).expect("doStep");
    }
}

/// The example runs in co-simulation bit for bit like the physics runner (`ves run`): colon
/// node positions, largest tether stretch, colon elastic energy and relayout count. The colon
/// moves (by millimetres where the scope presses the bend), the stretch output is the largest
/// displacement of a tethered node recomputed from the position outputs, and padding reads 0.
#[test]
fn deformable_colon_runs_in_cs_like_the_runner_and_its_outputs_move() {
    let sc = example();
    let mut inst = deformable("colon_cs", &[]);
    let m = sc.colon.body.as_ref().unwrap().elements + 1;
    assert_eq!(get_int(&mut inst, vr::COLON_NODE_COUNT) as usize, m);
    let mut runner = Runner::new(&sc).unwrap();
    let body = runner.sim.colon_body().unwrap().clone();
    let rest = colon_positions(&mut inst);
    for (i, (got, want)) in rest.iter().zip(&body.rest).enumerate() {
        assert_eq!(got, want, "colon node {} at rest", i + 1);
    }
    assert!(
        rest[m..].iter().all(|p| *p == V3::zeros()),
        "padding reads 0"
    );
    let every = (H / sc.internal_step).round() as u64;
    let mut t = 0.0;
    let mut moved = 0.0f64;
    let mut peak_stretch = 0.0f64;
    while t < T_END - 1e-9 {
        inst.do_step(t, H, true).expect("doStep");
        t += H;
        for _ in 0..every {
            runner.step().unwrap();
        }
        let o = runner.sim.outputs();
        let fmu = colon_record(&mut inst);
        let mut phys = vec![
            o.max_tether_stretch,
            o.colon_elastic_energy,
            runner.sim.stats().relayouts as f64,
            o.handle_force,
        ];
        phys.extend(
            (0..vars::MAX_COLON_NODES)
                .map(|i| o.colon_nodes.get(i).copied().unwrap_or_default())
                .flat_map(|p| [p.x, p.y, p.z]),
        );
        assert!(same_bits(&fmu, &phys), "t = {t}: FMU and runner differ");
        let y = colon_positions(&mut inst);
        let stretch = (0..m)
            .filter(|&i| body.tether_k[i] > 0.0)
            .map(|i| (y[i] - body.rest[i]).norm())
            .fold(0.0, f64::max);
        assert!(
            (stretch - fmu[0]).abs() <= 1e-15,
            "t = {t}: max_tether_stretch {} vs recomputed {stretch}",
            fmu[0]
        );
        for (i, (p, r)) in y.iter().zip(&body.rest).enumerate() {
            let d = (p - r).norm();
            if body.fixed[i] {
                assert_eq!(d, 0.0, "anchored node {} moved", i + 1);
            }
            moved = moved.max(d);
        }
        peak_stretch = peak_stretch.max(fmu[0]);
    }
    let relayouts = get_int(&mut inst, vr::COLON_RELAYOUTS);
    let energy = get1(&mut inst, vr::COLON_ELASTIC_ENERGY);
    eprintln!(
        "deformable_bend in CS to {T_END} s: largest colon node displacement {moved:.3e} m, \
         largest tether stretch {peak_stretch:.3e} m, colon elastic energy {energy:.3e} J at \
         the end, {relayouts} relayouts"
    );
    assert!(
        moved > 1e-3,
        "the colon must move by more than 1 mm: {moved}"
    );
    assert!(energy > 0.0);
    assert!(relayouts >= 1, "the contact windows follow the scope");
}

/// Each colon parameter reaches the colon body field it names: an instance with all four set
/// equals, bit for bit, the runner of the scenario edited the same way, and differs from the
/// unedited example; get returns the value set (and the scenario's before). A stiffer
/// mesentery stretches less.
#[test]
fn colon_parameters_act_on_the_colon_body() {
    let mut probe = cs("colon_get");
    set_scenario(&mut probe, DEFORMABLE_EXAMPLE);
    let sc = example();
    let b = sc.colon.body.as_ref().unwrap();
    let mut v = [0.0; 4];
    let refs = [
        vr::COLON_BENDING_STIFFNESS,
        vr::COLON_AXIAL_STIFFNESS,
        vr::COLON_TETHER_SCALE,
        vr::COLON_DRAG,
    ];
    FmiInstance::enter_initialization_mode(&mut probe, None, 0.0, None).unwrap();
    probe.get_real(&refs, &mut v).unwrap();
    assert_eq!(v, [b.bending_stiffness, b.axial_stiffness, 1.0, b.drag]);

    let set = [0.01, 800.0, 4.0, 3.0];
    let params: Vec<(u32, f64)> = refs.iter().copied().zip(set).collect();
    let mut a = deformable("colon_params", &params);
    a.get_real(&refs, &mut v).unwrap();
    assert_eq!(v, set);
    let mut base = deformable("colon_params_base", &[]);
    let mut edited = sc.clone();
    let eb = edited.colon.body.as_mut().unwrap();
    eb.bending_stiffness = set[0];
    eb.axial_stiffness = set[1];
    for t in &mut eb.tethers {
        t.stiffness = t.stiffness.map(|k| k * set[2]);
        t.stiffness_per_length = t.stiffness_per_length.map(|k| k * set[2]);
    }
    eb.drag = set[3];
    let mut runner = Runner::new(&edited).unwrap();
    step_to(&mut a, 0.0, T_END);
    step_to(&mut base, 0.0, T_END);
    while !runner.done() && runner.sim.time() < T_END - 1e-9 {
        runner.step().unwrap();
    }
    let o = runner.sim.outputs();
    let ra = colon_record(&mut a);
    let rb = colon_record(&mut base);
    assert!(
        same_bits(&ra[..2], &[o.max_tether_stretch, o.colon_elastic_energy]),
        "FMU with parameters {ra:?} vs runner of the edited scenario"
    );
    assert_eq!(ra[3].to_bits(), o.handle_force.to_bits());
    eprintln!(
        "colon parameters EI {} EA {} tether x{} drag {}: largest tether stretch {:.3e} m \
         (example: {:.3e} m), colon elastic energy {:.3e} J (example: {:.3e} J)",
        set[0], set[1], set[2], set[3], ra[0], rb[0], ra[1], rb[1]
    );

    // One parameter at a time changes the run (each is read); four times stiffer tethers
    // alone stretch clearly less (not fourfold: the prescribed insertion sets how far the
    // colon must give way, shared between the wall spring and the tethers).
    for (k, &r) in refs.iter().enumerate() {
        let mut one = deformable(&format!("colon_one_{k}"), &[(r, set[k])]);
        step_to(&mut one, 0.0, T_END);
        let ro = colon_record(&mut one);
        assert!(!same_bits(&ro, &rb), "setting vr {r} alone changed nothing");
        if r == vr::COLON_TETHER_SCALE {
            eprintln!(
                "colon_tether_scale 4: largest tether stretch {:.3e} m (example: {:.3e} m)",
                ro[0], rb[0]
            );
            assert!(ro[0] < 0.8 * rb[0], "stiffer tethers stretch less");
        }
    }
}

/// Colon parameters on a rigid colon, colon parameters out of range and model exchange with a
/// deformable colon are errors naming the cause.
#[test]
fn colon_errors_name_the_variable() {
    // The default scenario's colon is rigid: the parameter is refused at initialization.
    let mut inst = cs("colon_rigid");
    inst.set_real(&[vr::COLON_DRAG], &[1.0]).unwrap();
    FmiInstance::enter_initialization_mode(&mut inst, None, 0.0, None).unwrap();
    assert!(matches!(
        FmiInstance::exit_initialization_mode(&mut inst),
        Err(Fmi2Error::Error)
    ));
    assert!(
        messages("colon_rigid")
            .iter()
            .any(|m| m.contains("colon_drag") && m.contains("rigid")),
        "{:?}",
        messages("colon_rigid")
    );
    // Set before the scenario is loaded: the order of the set calls does not matter.
    let mut inst = cs("colon_order");
    inst.set_real(&[vr::COLON_TETHER_SCALE], &[2.0]).unwrap();
    set_scenario(&mut inst, DEFORMABLE_EXAMPLE);
    init(&mut inst, 0.0, None);
    assert_eq!(get1(&mut inst, vr::COLON_TETHER_SCALE), 2.0);

    // Out of range: refused at set, the variable named.
    let mut inst = cs("colon_zero_ei");
    assert!(inst
        .set_real(&[vr::COLON_BENDING_STIFFNESS], &[0.0])
        .is_err());
    assert!(messages("colon_zero_ei")
        .iter()
        .any(|m| m.contains("colon_bending_stiffness")));
    let mut inst = cs("colon_neg_scale");
    assert!(inst.set_real(&[vr::COLON_TETHER_SCALE], &[-1.0]).is_err());
    assert!(messages("colon_neg_scale")
        .iter()
        .any(|m| m.contains("colon_tether_scale")));
    // No drag in a quasi-static scenario: the scenario check's error, with the parameter.
    let mut inst = cs("colon_no_drag");
    set_scenario(&mut inst, DEFORMABLE_EXAMPLE);
    inst.set_real(&[vr::COLON_DRAG], &[0.0]).unwrap();
    FmiInstance::enter_initialization_mode(&mut inst, None, 0.0, None).unwrap();
    assert!(FmiInstance::exit_initialization_mode(&mut inst).is_err());
    assert!(
        messages("colon_no_drag")
            .iter()
            .any(|m| m.contains("colon.body.drag") && m.contains("colon_drag")),
        "{:?}",
        messages("colon_no_drag")
    );

    // Model exchange with a deformable colon stays refused, with the reason.
    let mut m = me("colon_me");
    m.set_string(
        &[vr::SCENARIO],
        &[CString::new(DEFORMABLE_EXAMPLE).unwrap()],
    )
    .unwrap();
    FmiInstance::enter_initialization_mode(&mut m, None, 0.0, None).unwrap();
    assert!(FmiInstance::exit_initialization_mode(&mut m).is_err());
    assert!(messages("colon_me")
        .iter()
        .any(|s| s.contains("model exchange with a deformable colon")));
}

/// Getting and setting the FMU state restores the deformable colon bit for bit, the relayout
/// count included.
#[test]
fn fmu_state_restores_the_deformable_colon() {
    let mut inst = deformable("colon_state", &[]);
    step_to(&mut inst, 0.0, 4.5);
    let saved = inst.get_fmu_state().unwrap();
    step_to(&mut inst, 4.5, 5.5);
    let first = colon_record(&mut inst);
    inst.set_fmu_state(&saved).ok().unwrap();
    step_to(&mut inst, 4.5, 5.5);
    let again = colon_record(&mut inst);
    assert!(same_bits(&first, &again), "restored run differs");
    assert!(first[2] >= 1.0, "relayouts happened in between");
}

/// The adult colonoscopy (77 nodes, a 61-node deformable colon) fits the generic FMU and runs
/// in co-simulation driven by its inputs: 1 s at 4 cm/s moves the tip 4 cm along the colon
/// (within 5 mm: the rectum answers 1:1); its scripted expert is refused as a scenario
/// program, with the reason.
#[test]
fn adult_colonoscopy_fits_the_generic_fmu_and_runs_from_its_inputs() {
    use ves_endoscope_fmu::package::ADULT_EXAMPLE;
    use ves_physics::metrics::METRIC_FIELDS;
    let tip_arc = vr::METRICS_REAL
        + METRIC_FIELDS
            .iter()
            .position(|f| f.name == "tip_arc")
            .expect("tip_arc metric") as u32;
    let mut inst = cs("adult_cs");
    set_scenario(&mut inst, ADULT_EXAMPLE);
    inst.set_real(&[vr::INSERTION_DEPTH], &[0.05]).unwrap();
    init(&mut inst, 0.0, None);
    assert_eq!(get_int(&mut inst, vr::NODE_COUNT), 77);
    let s0 = get1(&mut inst, tip_arc);
    let h = 0.02;
    for k in 0..50 {
        let t = k as f64 * h;
        inst.set_real(&[vr::INSERTION_DEPTH], &[0.05 + 0.04 * (t + h)])
            .unwrap();
        inst.do_step(t, h, true).expect("doStep");
    }
    let s1 = get1(&mut inst, tip_arc);
    assert!(((s1 - s0) - 0.04).abs() <= 0.005, "tip arc {s0} -> {s1}");
    assert!(get1(&mut inst, vr::HANDLE_FORCE).is_finite());

    let mut inst = cs("adult_program");
    set_scenario(&mut inst, ADULT_EXAMPLE);
    inst.set_boolean(&[vr::USE_SCENARIO_PROGRAM], &[1]).unwrap();
    FmiInstance::enter_initialization_mode(&mut inst, None, 0.0, None).unwrap();
    assert!(FmiInstance::exit_initialization_mode(&mut inst).is_err());
    assert!(
        messages("adult_program")
            .iter()
            .any(|m| m.contains("drive.expert") && m.contains("use_scenario_program")),
        "{:?}",
        messages("adult_program")
    );
}
