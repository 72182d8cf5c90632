//! The model's own rates (model exchange, [`Simulation::rates`]): the quasi-static velocity
//! problem in the limit of a vanishing step. Checked against closed forms (a free scope
//! moved or pushed as a rigid body; the axial relaxation spectrum of a straight chain) and
//! against the step's velocities, which must converge to the rates at first order in h.

#[path = "support/scenes.rs"]
mod scenes;

use nalgebra::{DMatrix, SymmetricEigen};
use ves_physics::drive::DriveRates;
use ves_physics::{DriveInputs, DriveMode, Scenario, Schedule, Simulation};

/// A 0.5 m, 20-segment scope in a wide (5 cm radius) straight lumen, 10 cm inserted: no wall
/// contact anywhere (as in `hand_force.rs`).
fn free(drag: f64) -> Scenario {
    let mut sc = Scenario::straight_lumen(20, 0.5, 0.03, 0.05, 1.0);
    sc.scope.drag = drag;
    sc.scope.bending_damping = 0.003;
    sc.scope.torsional_damping = 0.01;
    sc.scope.axial_damping = 2.0;
    sc.drive.initial_depth = 0.1;
    sc
}

fn rates_of(sim: &mut Simulation, inputs: &DriveInputs, ff: &DriveRates) -> Vec<f64> {
    let mut out = vec![0.0; sim.n_states()];
    sim.rates(inputs, ff, &mut out).unwrap();
    out
}

/// Motion mode at steady insertion speed v (the scope's strain built up over 1 s of steps
/// at the program's ramp), on its target with the program's rate fed forward: every node
/// moves at v along the axis (to 1e-6 relative), and the hand feels the lumen drag
/// drag·L·v (to 1e-6 relative). No servo or solver constant enters.
#[test]
fn free_scope_moved_by_the_program_translates_rigidly_against_the_drag() {
    let (drag, length) = (2.0, 0.5);
    for speed in [0.01, 0.03, 0.1] {
        let mut sc = free(drag);
        sc.drive.insertion = Schedule::Ramp {
            start: 0.1,
            rate: speed,
            t0: 0.0,
            end: None,
        };
        let mut sim = Simulation::new(&sc).unwrap();
        for _ in 0..200 {
            sim.step_scripted(0.005).unwrap();
        }
        let t = sim.time();
        let inputs = sim.inputs_at(t);
        let ff = sim.program_rates_at(t);
        assert_eq!(ff.insertion, speed);
        let dx = rates_of(&mut sim, &inputs, &ff);
        let axis = sim.tube().axis;
        for i in 0..sim.scope().n_nodes() {
            for c in 0..3 {
                let want = axis[c] * speed;
                assert!(
                    (dx[3 * i + c] - want).abs() < 1e-6 * speed,
                    "v = {speed}: node {i} rate[{c}] = {} (want {want})",
                    dx[3 * i + c]
                );
            }
        }
        let f = sim.outputs().handle_force;
        let expect = drag * length * speed;
        eprintln!("v = {speed} m/s: handle force {f:.9} N, drag·L·v = {expect:.9} N");
        assert!((f - expect).abs() <= 1e-6 * expect, "{f} vs {expect}");
    }
}

/// Force mode at steady sliding (1 s of steps under the thrust F against the drag and the
/// hand's admittance c_h): the rates are the rigid slide v = F/(drag·L + c_h), and the hand
/// applies F − c_h v = drag·L·v (both to 1e-6 relative).
#[test]
fn free_scope_pushed_by_a_force_slides_at_the_force_over_the_damping() {
    let (drag, length, c_h, thrust) = (2.0, 0.5, 0.5, 0.08);
    let mut sc = free(drag);
    sc.drive.mode = DriveMode::Force;
    sc.drive.hand_damping = c_h;
    sc.drive.thrust = Schedule::Constant { value: thrust };
    let mut sim = Simulation::new(&sc).unwrap();
    for _ in 0..200 {
        sim.step_scripted(0.005).unwrap();
    }
    let inputs = sim.inputs_at(sim.time());
    let dx = rates_of(&mut sim, &inputs, &DriveRates::default());
    let v = thrust / (drag * length + c_h);
    let axis = sim.tube().axis;
    for i in 0..sim.scope().n_nodes() {
        let vi = axis.dot(&nalgebra::Vector3::new(
            dx[3 * i],
            dx[3 * i + 1],
            dx[3 * i + 2],
        ));
        assert!((vi - v).abs() <= 1e-6 * v, "node {i}: {vi} vs {v}");
    }
    let f = sim.outputs().handle_force;
    assert!((f - drag * length * v).abs() <= 1e-6 * f, "{f}");
}

/// The spectral radius of the rates' Jacobian, estimated by power iteration, against the
/// largest generalized eigenvalue of the straight chain's axial stiffness and damping written
/// out here from the scenario's numbers: K = (EA/ℓ)·L, D = (c_EA/ℓ)·L + drag·diag(ℓ_i) +
/// c_h e₀e₀ᵀ (L the path Laplacian, ℓ_i the nodes' tributary lengths). Bending (EI/c_EI =
/// 10 1/s) and twist (GJ/c_GJ = 30 1/s) are far slower than the axial relaxation (~1e4 1/s),
/// so ρ is the axial one. Within 2 %.
#[test]
fn power_iteration_finds_the_axial_relaxation_rate() {
    let (drag, c_h) = (2.0, 0.5);
    let mut sc = free(drag);
    sc.drive.mode = DriveMode::Force;
    sc.drive.hand_damping = c_h;
    let n = sc.scope.segments;
    let l = sc.scope.length / n as f64;
    let (ea, c_ea) = (sc.scope.axial_stiffness, sc.scope.axial_damping);
    let mut k = DMatrix::<f64>::zeros(n + 1, n + 1);
    let mut d = DMatrix::<f64>::zeros(n + 1, n + 1);
    for j in 0..n {
        for (a, b, s) in [
            (j, j, 1.0),
            (j + 1, j + 1, 1.0),
            (j, j + 1, -1.0),
            (j + 1, j, -1.0),
        ] {
            k[(a, b)] += s * ea / l;
            d[(a, b)] += s * c_ea / l;
        }
    }
    for i in 0..=n {
        let trib = if i == 0 || i == n { l / 2.0 } else { l };
        d[(i, i)] += drag * trib;
    }
    d[(0, 0)] += c_h;
    let chol = d.clone().cholesky().unwrap();
    let linv = chol.l().try_inverse().unwrap();
    let s = &linv * &k * linv.transpose();
    let lam = SymmetricEigen::new(s).eigenvalues.max();

    let mut sim = Simulation::new(&sc).unwrap();
    let inputs = sim.inputs_at(0.0);
    let before = sim.state().clone();
    let rho = sim
        .rate_spectral_radius(&inputs, &DriveRates::default(), 200)
        .unwrap();
    eprintln!("axial relaxation: closed form {lam:.2} 1/s, power iteration {rho:.2} 1/s");
    assert!((rho - lam).abs() <= 0.02 * lam, "{rho} vs {lam}");
    assert_eq!(sim.state().x, before.x, "the probe moved the state");
}

/// The step's velocities converge to the rates at first order: on the curved colon with 15
/// wall contacts (friction, some sliding), the difference between the velocities of a step
/// of h (the root held in both) and the rates falls by 1.5–2.5 with each halving of h (first
/// order: the factor tends to 2; 1.59, 1.68, 1.75 measured), from 1e-4 s down to 1.25e-5 s,
/// and is below 1 % of the rates at the smallest h.
#[test]
fn step_velocities_converge_to_the_rates() {
    let mut sc = scenes::curved(20);
    // The rates take the Acary–Cadoux correction to its fixed point; so does the step here.
    sc.solver.fixed_point_passes = 5;
    let mut sim = Simulation::new(&sc).unwrap();
    for _ in 0..300 {
        sim.step_scripted(sc.internal_step).unwrap();
    }
    assert!(
        sim.outputs().contact_count >= 10,
        "{}",
        sim.outputs().contact_count
    );
    let inputs = sim.inputs_at(sim.time());
    let rate = rates_of(&mut sim, &inputs, &DriveRates::default());
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut errs = Vec::new();
    for h in [1e-4, 5e-5, 2.5e-5, 1.25e-5] {
        let mut v = vec![0.0; sim.n_states()];
        sim.derivatives(h, &inputs, &mut v).unwrap();
        let e: Vec<f64> = v.iter().zip(&rate).map(|(a, b)| a - b).collect();
        errs.push(norm(&e));
        eprintln!(
            "h = {h:e}: |v_step − rates| = {:.4e} (|rates| = {:.4e})",
            norm(&e),
            norm(&rate)
        );
    }
    for w in errs.windows(2) {
        let ratio = w[0] / w[1];
        assert!((1.5..2.5).contains(&ratio), "not first order: {errs:?}");
    }
    assert!(errs[3] < 0.01 * norm(&rate), "{errs:?}");
}

/// The rates are refused, naming the field, where the model does not define them: the
/// dynamic model, and a wall or cap law without damping; a non-finite feed-forward rate is an
/// error naming it.
#[test]
fn rates_are_refused_where_undefined() {
    use ves_physics::scenario::NormalLaw;
    use ves_physics::{ModelMode, ScenarioError, StepError};
    let field = |sc: &Scenario| match sc.rates_defined() {
        Err(ScenarioError::Invalid { field, .. }) => field,
        other => panic!("{other:?}"),
    };
    let base = free(2.0);
    assert!(base.rates_defined().is_ok());
    let mut sc = base.clone();
    sc.mode = ModelMode::Dynamic;
    sc.scope.mass_per_length = 0.2;
    assert_eq!(field(&sc), "mode");
    let mut sim = Simulation::new(&sc).unwrap();
    let inputs = sim.inputs_at(0.0);
    let mut out = vec![0.0; sim.n_states()];
    assert!(matches!(
        sim.rates(&inputs, &DriveRates::default(), &mut out),
        Err(StepError::NoRates { .. })
    ));
    let mut sc = base.clone();
    sc.contact.law = NormalLaw::Hertz;
    sc.contact.exponent = Some(1.5);
    assert_eq!(field(&sc), "contact.law");
    let mut sc = base.clone();
    sc.contact.wall_damping = 0.0;
    assert_eq!(field(&sc), "contact.wall_damping");
    let mut sc = base.clone();
    sc.contact.cap_damping = 0.0;
    assert_eq!(field(&sc), "contact.cap_damping");

    let mut sim = Simulation::new(&base).unwrap();
    let inputs = sim.inputs_at(0.0);
    let bad = DriveRates {
        insertion: f64::NAN,
        roll: 0.0,
    };
    let e = sim.rates(&inputs, &bad, &mut out).unwrap_err();
    assert!(e.to_string().contains("insertion rate"), "{e}");
}
