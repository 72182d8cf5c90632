//! The adult colon's mobile sigmoid under a straight push, then a withdrawal with torque
//! (issue: "a straight push through the mobile sigmoid forms a loop: the detector flags it,
//! the advance ratio falls below 0.5, handle force climbs; withdrawing with torque
//! straightens it and restores the ratio above 0.8").
//!
//! The adult case (`fmu/physics/scenarios/adult_colonoscopy.toml`) driven by a table: a steady
//! 4 cm/s push to 0.78 m (the tip through the sigmoid to its junction with the fixed
//! descending colon, 0.63 m of material arc, where the N-loop of the clinical texts forms),
//! a 15 cm withdrawal with 0.8 rad of clockwise roll, and a push again. Every quantity is the
//! live trainee metric of the step (`StepOutputs::metrics`): the tip's material arc length,
//! the loop detector's state and excess length; the advance ratio is recomputed here over
//! chosen stretches of the run from the tip arc and the depth.

use ves_physics::metrics::LoopState;
use ves_physics::schedule::Schedule;
use ves_physics::{Runner, Scenario};

struct Sample {
    t: f64,
    depth: f64,
    s_tip: f64,
    push: f64,
    excess: f64,
    state: LoopState,
}

const PUSH_END: f64 = 17.0;
const WITHDRAWN: f64 = 20.0;
const END: f64 = 27.5;

fn run() -> Vec<Sample> {
    let mut sc = Scenario::case("adult").unwrap();
    sc.drive.expert = None;
    sc.drive.insertion = Schedule::Table {
        t: vec![0.0, PUSH_END, WITHDRAWN, END],
        value: vec![0.05, 0.73, 0.60, 0.90],
    };
    sc.drive.roll = Schedule::Table {
        t: vec![0.0, PUSH_END, WITHDRAWN],
        value: vec![0.0, 0.0, 0.8],
    };
    sc.duration = END;
    sc.validate().unwrap();
    let mut runner = Runner::new(&sc).unwrap();
    let mut out = Vec::new();
    while !runner.done() {
        let o = runner.step().unwrap();
        out.push(Sample {
            t: o.time,
            depth: o.insertion_depth,
            s_tip: o.metrics.tip_arc,
            push: o.handle_force,
            excess: o.metrics.loop_excess,
            state: o.metrics.loop_state,
        });
    }
    out
}

/// Advance ratios over successive 2 cm of shaft travel within [t0, t1].
fn ratios(s: &[Sample], t0: f64, t1: f64) -> Vec<f64> {
    let w: Vec<&Sample> = s.iter().filter(|x| x.t >= t0 && x.t <= t1).collect();
    let mut r = Vec::new();
    let mut j = 0;
    for k in 0..w.len() {
        if (w[k].depth - w[j].depth).abs() >= 0.02 {
            r.push((w[k].s_tip - w[j].s_tip) / (w[k].depth - w[j].depth));
            j = k;
        }
    }
    r
}

fn at(s: &[Sample], t: f64) -> &Sample {
    s.iter()
        .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
        .unwrap()
}

#[test]
fn sigmoid_push_forms_an_n_loop_and_withdrawal_with_torque_straightens_it() {
    let s = run();
    // Through the rectum: 1:1 (every 2 cm window within 0.7..1.3), no loop.
    let rectum = ratios(&s, 0.0, 3.0);
    assert!(
        rectum.iter().all(|r| (0.7..=1.3).contains(r)),
        "rectum ratios {rectum:?}"
    );
    assert!(s
        .iter()
        .filter(|x| x.t <= 3.0)
        .all(|x| x.state == LoopState::None));
    // The push through the sigmoid to the descending junction: the detector flags an
    // N-loop, a 2 cm window falls below 0.5 and the push climbs by more than 3 N.
    let flagged = s
        .iter()
        .find(|x| x.t <= PUSH_END && x.state == LoopState::N)
        .map(|x| x.t);
    let push = ratios(&s, 7.0, PUSH_END);
    let lowest = push.iter().copied().fold(f64::INFINITY, f64::min);
    let (a, b) = (at(&s, 5.0), at(&s, PUSH_END));
    eprintln!(
        "rectum {rectum:?}\nsigmoid {push:?}\nN-loop flagged at {flagged:?} s, excess {:.4} m at the end of the push; push {:.2} -> {:.2} N",
        b.excess, a.push, b.push
    );
    assert!(flagged.is_some(), "no loop flagged during the push");
    assert!(lowest < 0.5, "sigmoid ratios {push:?}");
    assert!(b.push > a.push + 3.0, "push {} N -> {} N", a.push, b.push);
    // The withdrawal with clockwise roll straightens it: the loop is released before the
    // withdrawal ends and the excess falls below the detector's release level.
    let released = s
        .iter()
        .find(|x| x.t > PUSH_END && x.state == LoopState::None)
        .map(|x| x.t);
    eprintln!(
        "released at {released:?} s, excess {:.4} m at the end of the withdrawal",
        at(&s, WITHDRAWN).excess
    );
    assert!(released.is_some_and(|t| t <= WITHDRAWN), "{released:?}");
    // Then a push again, 32 cm at 4 cm/s: once the tip is back where the first push left it
    // (the slack the withdrawal left is taken up), it follows the shaft better than 0.8:1 over
    // the rest of the push, through the junction that stalled it before.
    let back = s
        .iter()
        .find(|x| x.t > WITHDRAWN && x.s_tip >= at(&s, PUSH_END).s_tip)
        .expect("the tip never came back");
    let d = at(&s, END);
    let again = (d.s_tip - back.s_tip) / (d.depth - back.depth);
    eprintln!(
        "back at t = {:.2} s (depth {:.3} m); re-advance ratio {again:.3} over {:.3} m; windows {:?}",
        back.t,
        back.depth,
        d.depth - back.depth,
        ratios(&s, back.t, END)
    );
    assert!(d.depth - back.depth > 0.1, "{}", back.depth);
    assert!(again > 0.8, "re-advance ratio {again}");
}
