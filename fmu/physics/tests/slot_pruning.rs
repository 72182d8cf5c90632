//! Slot pruning (`solver.prune_slots`, on by default) leaves the contact slots clear of the
//! wall out of the conic program and adds back any that the solution violates. The solution
//! must be the full program's: from the same state, a step with pruning on and a step with
//! every slot posed give the same hand force, wrench, tip and contact forces to the solver's
//! own accuracy. Tolerance: 1e-4 of the larger of the hand force, the largest contact force
//! and 10 mN (measured worst: 1.2e-5 curved, 1.3e-5 adult, 1.4e-8 deformable_bend; before the
//! right-hand-side normalization of the program the full program alone moved by 7e-5 of the
//! hand force between Clarabel's gap tolerances 1e-12 and 1e-14), and 1 µm for the tip.
//!
//! Scenes: the bench's curved colon (60 segments, tight lumen, 80+ contacts of 121 slots),
//! the deformable example (`deformable_bend.toml`, colon windows moving), and the first
//! seconds of the adult colonoscopy (deformable 1.5 m colon, the scope entering).

use ves_physics::{Scenario, Simulation};

#[path = "support/scenes.rs"]
mod scenes;

/// Runs `sc` with pruning for `steps` scripted steps; every `every` steps, also steps a
/// full-program twin from the same state with the same inputs and compares. Returns the
/// pruned run's (slot misses, slot-set changes, fewest slots posed, slots).
fn compare(name: &str, mut sc: Scenario, steps: usize, every: usize) -> (u64, u64, usize, usize) {
    sc.solver.prune_slots = true;
    let mut full_sc = sc.clone();
    full_sc.solver.prune_slots = false;
    let mut pruned = Simulation::new(&sc).unwrap();
    let mut full = Simulation::new(&full_sc).unwrap();
    let h = sc.internal_step;
    let slots = full
        .last_problem()
        .soc3_cones
        .max(pruned.outputs().contacts.len());
    let mut fewest = usize::MAX;
    let mut compared = 0;
    let mut worst: f64 = 0.0;
    for k in 0..steps {
        let inputs = pruned.inputs_at(pruned.time() + h);
        if k % every == 0 {
            full.set_state(pruned.state().clone()).unwrap();
            let a = pruned.step(h, &inputs).unwrap().clone();
            let b = full.step(h, &inputs).unwrap().clone();
            let mut fmax = a.handle_force.abs().max(b.handle_force.abs()).max(0.01);
            for (x, y) in a.node_contact_force.iter().zip(&b.node_contact_force) {
                fmax = fmax.max(x.norm()).max(y.norm());
            }
            let tol = 1e-4 * fmax;
            let dh = (a.handle_force - b.handle_force).abs();
            let dw = a
                .handle_wrench
                .iter()
                .zip(&b.handle_wrench)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            let dc = a
                .node_contact_force
                .iter()
                .zip(&b.node_contact_force)
                .map(|(x, y)| (x - y).norm())
                .fold(0.0, f64::max);
            let dt = (a.tip_position - b.tip_position).norm();
            worst = worst.max(dh.max(dc) / fmax);
            assert!(
                dh <= tol && dw <= tol && dc <= tol && dt <= 1e-6,
                "{name}, step {k} (t = {:.4} s): pruned vs full hand force {} vs {} N, \
                 wrench diff {dw:.3e}, contact force diff {dc:.3e} N (tolerance {tol:.3e}), \
                 tip diff {dt:.3e} m",
                a.time,
                a.handle_force,
                b.handle_force,
            );
            compared += 1;
        } else {
            pruned.step(h, &inputs).unwrap();
        }
        fewest = fewest.min(pruned.last_problem().soc3_cones);
    }
    let st = pruned.stats();
    eprintln!(
        "{name}: {compared} steps compared, worst difference {worst:.2e} of the largest force; \
         {} slot misses, {} slot-set changes, fewest slots posed {fewest} of {slots}",
        st.slot_misses, st.slot_set_changes
    );
    (st.slot_misses, st.slot_set_changes, fewest, slots)
}

#[test]
fn pruned_program_gives_the_full_programs_solution_in_a_tight_curved_colon() {
    let (misses, _, fewest, slots) = compare("curved 60", scenes::curved(60), 400, 10);
    assert!(fewest < slots, "some slots are left out");
    assert!(
        misses > 0,
        "the scene exercises the re-solve with a missed slot"
    );
}

#[test]
fn pruned_program_gives_the_full_programs_solution_on_a_deformable_colon() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../endoscope/resources/deformable_bend.toml"
    ))
    .unwrap();
    let sc = Scenario::from_toml_str(&text).unwrap();
    let steps = (sc.duration / sc.internal_step) as usize;
    let (_, _, fewest, slots) = compare("deformable_bend", sc, steps, 5);
    assert!(fewest < slots);
}

#[test]
fn pruned_program_gives_the_full_programs_solution_in_the_adult_colonoscopy() {
    let sc = Scenario::case("adult").unwrap();
    let (_, _, fewest, slots) = compare("adult", sc, 200, 10);
    assert!(fewest < slots);
}
