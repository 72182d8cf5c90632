//! Heap allocations of a step after warm-up (issue: "allocations per step (zero after
//! warm-up, checked by a counting allocator in a test — fix or work around the one in
//! Clarabel's timers").
//!
//! A counting global allocator over 200 steps after 50 warm-up steps, in two scenes: the Fig.
//! 12 case (rigid colon, in contact) and the FMU's deformable example held at its insertion
//! (deformable colon). Counted are the steps that keep the program's pattern: a step whose set
//! of posed contact slots changes (`SolverStats::slot_set_changes`) or whose colon windows
//! move (`relayouts`) builds a new Clarabel solver, which allocates. VES's own code allocates nothing; Clarabel 0.11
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
#[path = "support/scenes.rs"]
mod scenes;
use counting::{COUNT, ON};

/// Allocations and Clarabel solves over the steps of 200 after 50 in which the program kept
/// its pattern (no slot-set change, no relayout: those build a new Clarabel solver), with the
/// inputs held at those of the last warm-up step (`hold`) or following the scenario; and the
/// number of such steps.
fn count(sc: &Scenario, hold: bool) -> (u64, u64, u64) {
    let mut runner = Runner::new(sc).unwrap();
    for _ in 0..50 {
        runner.step().unwrap();
    }
    let h = sc.internal_step;
    let u = runner.sim.state().drive;
    let (mut allocs, mut solves, mut steady) = (0, 0, 0);
    for _ in 0..200 {
        let before = runner.sim.stats();
        COUNT.store(0, Ordering::SeqCst);
        ON.store(true, Ordering::SeqCst);
        if hold {
            runner.sim.step(h, &u).unwrap();
        } else {
            runner.step().unwrap();
        }
        ON.store(false, Ordering::SeqCst);
        let after = runner.sim.stats();
        if after.slot_set_changes == before.slot_set_changes && after.relayouts == before.relayouts
        {
            allocs += COUNT.load(Ordering::SeqCst);
            solves += after.solves - before.solves;
            steady += 1;
        }
    }
    (allocs, solves, steady)
}

#[test]
fn a_step_allocates_only_clarabels_timer_table() {
    let fig12 = Scenario::case("fig12").unwrap();
    let (allocs, solves, steady) = count(&fig12, false);
    eprintln!(
        "fig12: {allocs} allocations in {steady} steady steps of 200, {solves} Clarabel solves"
    );
    assert!(steady >= 150 && solves >= steady);
    assert_eq!(allocs, solves, "fig12: allocations beyond one per solve");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../endoscope/resources/deformable_bend.toml"
    ))
    .unwrap();
    let soft = Scenario::from_toml_str(&text).unwrap();
    let (allocs, solves, steady) = count(&soft, true);
    eprintln!(
        "deformable_bend held: {allocs} allocations in {steady} steady steps of 200, {solves} solves"
    );
    assert!(steady >= 150 && solves >= steady);
    // Held clear of the wall, this scene poses no contact slot: Clarabel's program is the
    // handle's equality rows, and its timer table is not rebuilt (0 allocations measured).
    assert!(
        allocs <= solves,
        "deformable: allocations beyond one per solve"
    );
    // The bench's curved colon (20 segments), held with its 15 contacts established.
    let (allocs, solves, steady) = count(&scenes::curved(20), true);
    eprintln!(
        "curved 20 held: {allocs} allocations in {steady} steady steps of 200, {solves} solves"
    );
    assert!(steady >= 150 && solves >= steady);
    assert_eq!(allocs, solves, "curved: allocations beyond one per solve");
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
