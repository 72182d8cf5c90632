//! The linear model of the step map predicts the nonlinear simulation's response to a small
//! input step (issue: "1 % of the operating point, within 5 % over 0.5 s, at three operating
//! points (free, in contact, in a bend)").
//!
//! Scenario: the endoscope FMU's `motion_insertion.toml` (5-link scope pushed at 3 cm/s into
//! the cubic-parabola colon with viscoelastic walls; 5 ms steps). The operating point: the
//! state reached at 1 s (free), 5 s (one wall contact) and 9 s (two contacts in the bend) on
//! the way in, with the inputs of its last step, u*, held from there on (the hand stops).
//! The run is linearized there ([`ves_physics::linearize::linearize`]); then, from that state,
//! the simulation runs 0.5 s twice — with u* and with the insertion depth raised by 1 % of
//! u* — and the difference of the two runs' outputs is compared with the linear model's
//! response to that held deviation. Error measure: the largest difference over the 100
//! steps, relative to the largest change of that output. Tolerance 5 % (the issue's).
//!
//! Measured (release, one run): free 5e-11 / 7e-11 / 8e-4 / 3e-11 (handle force, tip x, tip y,
//! depth); in contact 0.25 % / 0.16 % / 0.67 % / 2e-10; in the bend 1.24 % / 0.98 % / 4.88 % /
//! 5e-11. Where the model does not hold (not tested, reported): continuing the 3 cm/s ramp
//! instead of holding u* makes the operating point move along a changing contact set (85 %
//! on the handle force in the bend: the model is time-invariant, the run is not), and at a
//! state of rest every contact sticks, so the model describes micrometre motions only (a 0.1 %
//! step slips them: 900–5600 % off).

use ves_physics::linearize::{linearize, LinearModel};
use ves_physics::{DriveInputs, Runner, Scenario, StepOutputs};

const OUTPUTS: [&str; 4] = [
    "handle_force",
    "tip_position[1]",
    "tip_position[2]",
    "insertion_depth_actual",
];

fn scenario() -> Scenario {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../endoscope/resources/motion_insertion.toml"
    );
    Scenario::from_toml_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

struct Case {
    contacts: usize,
    max_rel_error: Vec<f64>,
    change: Vec<f64>,
}

fn case(t_op: f64) -> Case {
    let sc = scenario();
    let h = sc.internal_step;
    let mut runner = Runner::new(&sc).unwrap();
    while runner.sim.time() < t_op - 1e-9 {
        runner.step().unwrap();
    }
    // The operating point: the state reached at t_op on the way in, with the inputs of its
    // last step held from there on (the hand stops at u*).
    let u_star = runner.sim.state().drive;
    let contacts = runner.sim.outputs().contact_count;
    let start = runner.sim.state().clone();
    let steps = (0.5 / h).round() as usize;
    let schedule: Vec<DriveInputs> = vec![u_star; steps];
    let names: Vec<String> = OUTPUTS.iter().map(|s| s.to_string()).collect();
    let lin: LinearModel = linearize(&mut runner.sim, h, &u_star, &[0], &names).unwrap();
    let du = 0.01 * u_star.insertion_depth;
    let mut run = |offset: f64| -> Vec<StepOutputs> {
        runner.sim.set_state(start.clone()).unwrap();
        schedule
            .iter()
            .map(|u| {
                let mut u = *u;
                u.insertion_depth += offset;
                runner.sim.step(h, &u).unwrap().clone()
            })
            .collect()
    };
    let nominal = run(0.0);
    let stepped = run(du);
    let predicted = lin.simulate(&vec![vec![du]; steps]);
    let mut max_rel_error = Vec::new();
    let mut change = Vec::new();
    for (i, name) in OUTPUTS.iter().enumerate() {
        let dy: Vec<f64> = nominal
            .iter()
            .zip(&stepped)
            .map(|(a, b)| b.scalar(name).unwrap() - a.scalar(name).unwrap())
            .collect();
        let scale = dy.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let err = dy
            .iter()
            .zip(&predicted)
            .fold(0.0f64, |m, (d, p)| m.max((d - p[i]).abs()));
        max_rel_error.push(err / scale);
        change.push(scale);
    }
    Case {
        contacts,
        max_rel_error,
        change,
    }
}

fn check(t_op: f64, what: &str, contacts: impl Fn(usize) -> bool) {
    let c = case(t_op);
    eprintln!(
        "{what} (t = {t_op} s, {} contacts): largest change {:?}, relative error {:?}",
        c.contacts, c.change, c.max_rel_error
    );
    assert!(contacts(c.contacts), "{what}: {} contacts", c.contacts);
    for (name, e) in OUTPUTS.iter().zip(&c.max_rel_error) {
        assert!(*e <= 0.05, "{what}: {name} off by {:.2} %", 100.0 * e);
    }
}

#[test]
fn linear_model_predicts_a_one_percent_insertion_step_when_free() {
    check(1.0, "free", |n| n == 0);
}

#[test]
fn linear_model_predicts_a_one_percent_insertion_step_in_contact() {
    check(5.0, "in contact", |n| n > 0);
}

#[test]
fn linear_model_predicts_a_one_percent_insertion_step_in_the_bend() {
    check(9.0, "in the bend", |n| n > 0);
}
