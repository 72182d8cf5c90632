//! Model features against analytic answers: torsion, roll transmission, tip angulation,
//! gravity sag, dynamic-mode vibration, full-length insertion, solver-failure handling.

use nalgebra::Vector3;
use ves_physics::scenario::{BendingSectionSpec, RadiusSpec};
use ves_physics::{DriveInputs, ModelMode, Scenario, Schedule, Simulation, StepError};

type V3 = Vector3<f64>;

/// A uniform scope clamped at the anus in a wide straight colon (no wall contact).
fn free_scope(segments: usize, length: f64) -> Scenario {
    Scenario::straight_lumen(segments, length, 0.03, 1.0, 2.0)
}

fn settle(sim: &mut Simulation, h: f64, inp: &DriveInputs, steps: usize) {
    for _ in 0..steps {
        sim.step(h, inp).unwrap();
    }
}

#[test]
fn torsion_of_the_shaft_matches_t_l_over_gj() {
    // Tip torque T on a shaft whose handle roll is held: the twist between the segment
    // centres of the first and last segment is T (L − ℓ) / GJ (linear, exact).
    let (n, l) = (20, 0.5);
    let sc = free_scope(n, l);
    let mut sim = Simulation::new(&sc).unwrap();
    let t = 0.01;
    sim.set_external_torque(n - 1, t);
    let inp = sim.inputs_at(0.0);
    settle(&mut sim, 1.0, &inp, 50);
    let th = &sim.state().theta;
    let expect = t * (l - l / n as f64) / 0.3;
    let got = th[n - 1] - th[0];
    assert!((got - expect).abs() < 1e-6 * expect, "{got} vs {expect}");
    // The hand holds the torque.
    assert!(
        (sim.outputs().handle_torque + t).abs() < 1e-6,
        "{}",
        sim.outputs().handle_torque
    );
}

#[test]
fn handle_roll_reaches_the_free_tip() {
    let (n, l) = (20, 0.5);
    let sc = free_scope(n, l);
    let mut sim = Simulation::new(&sc).unwrap();
    let inp = DriveInputs {
        insertion_depth: l,
        roll_angle: 1.0,
        ..DriveInputs::default()
    };
    settle(&mut sim, 0.1, &inp, 60);
    let th = &sim.state().theta;
    assert!((th[0] - 1.0).abs() < 1e-9);
    assert!((th[n - 1] - 1.0).abs() < 1e-6, "tip roll {}", th[n - 1]);
    assert!(sim.outputs().handle_torque.abs() < 1e-6);
}

#[test]
fn tip_angulation_bends_the_bending_section_by_the_commanded_angle() {
    let (n, l) = (30, 0.6);
    let mut sc = free_scope(n, l);
    sc.scope.bending_section = Some(BendingSectionSpec {
        length: 0.1,
        bending_stiffness: 0.01,
        max_up_down: None,
        max_left_right: None,
    });
    let mut sim = Simulation::new(&sc).unwrap();
    let phi = 1.0;
    let mut inp = DriveInputs {
        insertion_depth: l,
        angulation_ud: phi,
        ..DriveInputs::default()
    };
    settle(&mut sim, 0.5, &inp, 200);
    let d = sim.outputs().tip_direction;
    let angle = d.x.clamp(-1.0, 1.0).acos();
    assert!((angle - phi).abs() < 0.03 * phi, "tip angle {angle}");
    assert!(d.z > 0.8 * phi.sin() && d.y.abs() < 1e-6, "bends up: {d:?}");
    // Rolling the handle by +π/2 about the insertion axis (+x) turns "up" (+z) into −y.
    inp.roll_angle = std::f64::consts::FRAC_PI_2;
    settle(&mut sim, 0.1, &inp, 300);
    let d = sim.outputs().tip_direction;
    let angle = d.x.clamp(-1.0, 1.0).acos();
    assert!(
        (angle - phi).abs() < 0.03 * phi,
        "tip angle after roll {angle}"
    );
    assert!(
        d.y < -0.8 * phi.sin() && d.z.abs() < 0.05,
        "bends to −y: {d:?}"
    );
}

#[test]
fn gravity_sag_matches_w_l4_over_8ei() {
    let (n, l) = (20, 0.5);
    let mut sc = free_scope(n, l);
    sc.scope.mass_per_length = 0.002;
    sc.gravity = [0.0, 0.0, -9.81];
    let mut sim = Simulation::new(&sc).unwrap();
    let inp = sim.inputs_at(0.0);
    settle(&mut sim, 1.0, &inp, 50);
    let w = 0.002 * 9.81;
    let expect = w * l.powi(4) / (8.0 * 0.03);
    let got = -sim.outputs().tip_position.z;
    assert!((got - expect).abs() < 0.03 * expect, "{got} vs {expect}");
}

#[test]
fn dynamic_cantilever_vibrates_at_the_first_bending_frequency() {
    let (n, l, rho) = (20, 0.5, 0.2);
    // Quasi-static deflection under a small tip load gives the initial shape.
    let mut sc = free_scope(n, l);
    sc.scope.mass_per_length = rho;
    let mut qs = Simulation::new(&sc).unwrap();
    qs.set_external_force(n, V3::new(0.0, 0.002, 0.0));
    let inp = qs.inputs_at(0.0);
    settle(&mut qs, 1.0, &inp, 50);
    let mut dyn_sc = sc.clone();
    dyn_sc.mode = ModelMode::Dynamic;
    dyn_sc.scope.drag = 0.0;
    dyn_sc.scope.roll_drag = 0.0;
    let mut sim = Simulation::new(&dyn_sc).unwrap();
    let mut st = qs.state().clone();
    st.v.iter_mut().for_each(|v| *v = 0.0);
    sim.set_state(st).unwrap();
    let h = 5e-4;
    let mut crossings = Vec::new();
    let mut prev = sim.outputs().tip_position.y;
    for k in 0..8000 {
        let y = sim.step(h, &inp).unwrap().tip_position.y;
        if prev > 0.0 && y <= 0.0 || prev < 0.0 && y >= 0.0 {
            crossings.push((k as f64 + prev / (prev - y)) * h);
        }
        prev = y;
    }
    assert!(crossings.len() >= 4, "{crossings:?}");
    let period = 2.0 * (crossings[3] - crossings[1]) / 2.0;
    let omega = 1.875104f64.powi(2) * (0.03 / (rho * l.powi(4))).sqrt();
    let expect = 2.0 * std::f64::consts::PI / omega;
    assert!(
        (period - expect).abs() < 0.03 * expect,
        "period {period} vs {expect}"
    );
}

#[test]
fn full_length_insertion_is_smooth_and_injects_no_energy() {
    // From depth 0 to the full working length of 1.5 m along a straight colon.
    let (n, l) = (30, 1.5);
    let mut sc = free_scope(n, l);
    sc.scope.grading = 3.0;
    sc.scope.drag = 1.0;
    sc.colon.radius = RadiusSpec::Constant { value: 0.012 };
    sc.colon.funnel_length = 0.02;
    sc.contact.mu_static = 0.2;
    sc.contact.mu_kinetic = 0.2;
    sc.drive.initial_depth = 0.0;
    sc.drive.insertion = Schedule::Ramp {
        start: 0.0,
        rate: 0.1,
        t0: 0.0,
        end: Some(l),
    };
    let mut sim = Simulation::new(&sc).unwrap();
    let h = 0.01;
    let mut prev_f: Option<f64> = None;
    let mut max_jump = 0.0f64;
    let mut max_energy = 0.0f64;
    for k in 0..1600 {
        let o = sim.step_scripted(h).unwrap();
        // Skip the velocity steps at the start and end of the ramp (drag jumps there).
        let interior = (2..1498).contains(&k);
        if let (Some(p), true) = (prev_f, interior) {
            max_jump = max_jump.max((o.handle_force - p).abs());
        }
        prev_f = Some(o.handle_force);
        max_energy = max_energy.max(o.elastic_energy + o.wall_energy);
    }
    let o = sim.outputs();
    assert!(
        (o.insertion_depth - l).abs() < 1e-6,
        "depth {}",
        o.insertion_depth
    );
    // Drag of the moving scope: 1 N·s/m² × 1.5 m × 0.1 m/s = 0.15 N at most.
    assert!(max_jump < 2e-3, "handle force jumps by {max_jump} N");
    assert!(max_energy < 1e-6, "stored energy reached {max_energy} J");
}

#[test]
fn solver_failure_returns_a_typed_error_and_leaves_the_state() {
    let mut sc = Scenario::default_fig12();
    sc.solver.max_iterations = 1;
    // Every slot posed: the first step of Fig. 12 has none near the wall, and a program of
    // the handle's equality rows alone is solved in one iteration.
    sc.solver.prune_slots = false;
    let mut sim = Simulation::new(&sc).unwrap();
    let before = sim.state().clone();
    match sim.step_scripted(sc.internal_step) {
        Err(StepError::SolverFailed { status, .. }) => assert!(status.contains("MaxIterations")),
        other => panic!("expected SolverFailed, got {other:?}"),
    }
    assert_eq!(sim.state(), &before);
    assert!(sim.stats().halved_retries >= 1);
    assert!(sim.outputs().handle_force.is_finite());
    // NaN inputs are rejected before any work.
    let bad = DriveInputs {
        thrust_force: f64::NAN,
        ..DriveInputs::default()
    };
    assert!(matches!(
        sim.step(0.01, &bad),
        Err(StepError::NonFiniteInput {
            name: "thrust_force",
            ..
        })
    ));
}

#[test]
fn probe_leaves_no_trace_on_the_following_steps() {
    // A probe (the FMU's finite-difference "what if") at perturbed inputs, in wall contact,
    // must leave state, workspace geometry and outputs as they were: the steps after it are
    // bit-identical to the steps of a run that never probed, and two identical probes agree.
    let text = include_str!("../../endoscope/resources/motion_insertion.toml");
    let sc = Scenario::from_toml_str(text).unwrap();
    let h = sc.internal_step;
    let run = |probe: bool| {
        let mut sim = Simulation::new(&sc).unwrap();
        let mut probes = Vec::new();
        let mut rec = Vec::new();
        for k in 0..1400 {
            let inp = sim.inputs_at(k as f64 * h);
            if probe && k % 100 == 99 {
                let mut up = inp;
                up.insertion_depth += 2e-3;
                let a = sim.probe(h, &up).unwrap().handle_force;
                let b = sim.probe(h, &up).unwrap().handle_force;
                probes.push((a, b));
            }
            let o = sim.step(h, &inp).unwrap();
            rec.push((
                o.handle_force,
                o.contact_count,
                sim.state().x.last().copied(),
            ));
        }
        assert!(sim.outputs().contact_count > 0, "needs wall contact");
        (rec, probes)
    };
    let (plain, _) = run(false);
    let (probed, probes) = run(true);
    assert_eq!(plain.len(), probed.len());
    for (k, (a, b)) in plain.iter().zip(&probed).enumerate() {
        assert!(
            a.0.to_bits() == b.0.to_bits() && a.1 == b.1 && a.2 == b.2,
            "step {k}: {a:?} vs {b:?}"
        );
    }
    for (a, b) in probes {
        assert_eq!(a.to_bits(), b.to_bits(), "repeated probe {a} vs {b}");
    }
}
