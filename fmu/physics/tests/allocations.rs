//! Heap allocations of a step after warm-up (issue: "allocations per step (zero after
//! warm-up, checked by a counting allocator in a test — fix or work around the one in
//! Clarabel's timers").
//!
//! A counting global allocator over 200 steps after 50 warm-up steps, in two scenes: the Fig.
//! 12 case (rigid colon, in contact) and the FMU's deformable example held at its insertion
//! (deformable colon, no pattern rebuild). VES's own code allocates nothing; Clarabel 0.11
//! allocates once per solve: `DefaultInfo::reset` clears the "solve" timer, dropping its nested
//! timer maps, and the next solve's first nested timer re-creates one (clarabel
//! src/timers/timers.rs; the timers cannot be switched off through its settings, and the
//! project does not vendor third-party source). The check: allocations ≤ solves, and the
//! count per solve is exactly that one (so any allocation VES adds fails it).
//! One test in this binary: the counter is process-wide.

use std::sync::atomic::Ordering;

use ves_physics::{Runner, Scenario};

#[path = "support/counting.rs"]
mod counting;
use counting::{COUNT, ON};

/// Allocations and Clarabel solves over 200 steps after 50, with the inputs held at those of
/// the last warm-up step (`hold`) or following the scenario.
fn count(sc: &Scenario, hold: bool) -> (u64, u64, u64) {
    let mut runner = Runner::new(sc).unwrap();
    for _ in 0..50 {
        runner.step().unwrap();
    }
    let h = sc.internal_step;
    let u = runner.sim.state().drive;
    let before = runner.sim.stats();
    COUNT.store(0, Ordering::SeqCst);
    ON.store(true, Ordering::SeqCst);
    for _ in 0..200 {
        if hold {
            runner.sim.step(h, &u).unwrap();
        } else {
            runner.step().unwrap();
        }
    }
    ON.store(false, Ordering::SeqCst);
    let after = runner.sim.stats();
    (
        COUNT.load(Ordering::SeqCst),
        after.solves - before.solves,
        after.relayouts - before.relayouts,
    )
}

#[test]
fn a_step_allocates_only_clarabels_timer_table() {
    let fig12 = Scenario::case("fig12").unwrap();
    let (allocs, solves, _) = count(&fig12, false);
    eprintln!("fig12: {allocs} allocations in 200 steps, {solves} Clarabel solves");
    assert!(solves >= 200);
    assert_eq!(allocs, solves, "fig12: allocations beyond one per solve");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../endoscope/resources/deformable_bend.toml"
    ))
    .unwrap();
    let soft = Scenario::from_toml_str(&text).unwrap();
    let (allocs, solves, relayouts) = count(&soft, true);
    eprintln!(
        "deformable_bend held: {allocs} allocations in 200 steps, {solves} solves, {relayouts} relayouts"
    );
    assert_eq!(relayouts, 0);
    assert_eq!(
        allocs, solves,
        "deformable: allocations beyond one per solve"
    );
    // Clarabel alone, on a two-variable QP solved again and again: one allocation per solve.
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT::NonnegativeConeT,
    };
    let p = CscMatrix::new(2, 2, vec![0, 1, 2], vec![0, 1], vec![1.0, 1.0]);
    let a = CscMatrix::new(1, 2, vec![0, 1, 2], vec![0, 0], vec![-1.0, -1.0]);
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .unwrap();
    let mut solver = DefaultSolver::new(
        &p,
        &[1.0, 1.0],
        &a,
        &[-1.0],
        &[NonnegativeConeT(1)],
        settings,
    )
    .unwrap();
    solver.solve();
    COUNT.store(0, Ordering::SeqCst);
    ON.store(true, Ordering::SeqCst);
    for _ in 0..10 {
        solver.solve();
    }
    ON.store(false, Ordering::SeqCst);
    let bare = COUNT.load(Ordering::SeqCst);
    eprintln!("Clarabel alone: {bare} allocations in 10 solves");
    assert_eq!(bare, 10);
}
