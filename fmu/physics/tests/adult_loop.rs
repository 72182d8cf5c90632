//! The adult colon's mobile sigmoid under a straight push, then a withdrawal with torque
//! (issue: "a straight push through the mobile sigmoid forms a loop ... withdrawing with torque
//! straightens it and restores the ratio above 0.8").
//!
//! The adult case (`fmu/physics/scenarios/adult_colonoscopy.toml`) driven by a table: a steady
//! 4 cm/s push to 0.53 m (the tip through the sigmoid's apex), a 15 cm withdrawal with 0.8 rad
//! of clockwise roll, and a push again. The advance ratio is the tip's advance along the
//! colon's material centreline over the shaft's, over 2 cm of shaft travel.

use ves_physics::schedule::Schedule;
use ves_physics::{Runner, Scenario};

struct Sample {
    t: f64,
    depth: f64,
    s_tip: f64,
    push: f64,
    stretch: f64,
}

fn run() -> Vec<Sample> {
    let mut sc = Scenario::case("adult").unwrap();
    sc.drive.expert = None;
    sc.drive.insertion = Schedule::Table {
        t: vec![0.0, 12.0, 15.0, 19.0],
        value: vec![0.05, 0.53, 0.38, 0.54],
    };
    sc.drive.roll = Schedule::Table {
        t: vec![0.0, 12.0, 15.0],
        value: vec![0.0, 0.0, 0.8],
    };
    sc.duration = 19.0;
    sc.validate().unwrap();
    let mut runner = Runner::new(&sc).unwrap();
    let mut hint = None;
    let mut out = Vec::new();
    while !runner.done() {
        let o = runner.step().unwrap().clone();
        let tube = runner.sim.tube();
        let p = match hint {
            Some(k) => tube.project_from(&o.tip_position, k),
            None => tube.project_global(&o.tip_position),
        };
        hint = Some(p.segment);
        out.push(Sample {
            t: o.time,
            depth: o.insertion_depth,
            s_tip: p.s,
            push: o.handle_force,
            stretch: o.max_tether_stretch,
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
fn sigmoid_push_loses_the_one_to_one_response_and_withdrawal_with_torque_restores_it() {
    let s = run();
    // Through the rectum: 1:1 (every 2 cm window within 0.7..1.3).
    let rectum = ratios(&s, 0.0, 3.0);
    assert!(
        rectum.iter().all(|r| (0.7..=1.3).contains(r)),
        "rectum ratios {rectum:?}"
    );
    // The push through the sigmoid's apex: the tip stalls (a window below 0.5) while the push
    // climbs by more than 3 N and the mesentery stretches by more than 2 cm.
    let apex = ratios(&s, 7.0, 10.5);
    let lowest = apex.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(lowest < 0.5, "sigmoid ratios {apex:?}");
    let (a, b) = (at(&s, 7.0), at(&s, 10.0));
    assert!(b.push > a.push + 3.0, "push {} N -> {} N", a.push, b.push);
    assert!(
        b.stretch > at(&s, 4.0).stretch + 0.02,
        "stretch {}",
        b.stretch
    );
    // The withdrawal with clockwise roll lets the sigmoid back (the stretch falls by > 5 mm).
    assert!(
        at(&s, 15.0).stretch < at(&s, 12.0).stretch - 0.005,
        "stretch {} -> {}",
        at(&s, 12.0).stretch,
        at(&s, 15.0).stretch
    );
    // Then a push again: after the first 2 cm of shaft travel (the slack the withdrawal left,
    // where the tip waits), the tip follows the shaft better than 0.8:1 over the remaining
    // 14 cm of the push (through the same apex that stalled it before).
    let (c, d) = (at(&s, 15.5), at(&s, 19.0));
    let again = (d.s_tip - c.s_tip) / (d.depth - c.depth);
    let (e, f) = (at(&s, 7.0), at(&s, 10.5));
    let first = (f.s_tip - e.s_tip) / (f.depth - e.depth);
    eprintln!(
        "rectum {rectum:?}\nsigmoid {apex:?}\npush {:.2} -> {:.2} N\nfirst push through the apex {first:.3}, after the withdrawal {again:.3}",
        a.push, b.push
    );
    assert!(again > 0.8, "re-advance ratio {again}");
}
