use ves_physics::{Scenario, Simulation};
fn main() {
    let sc = Scenario::default_fig12();
    let mut sim = Simulation::new(&sc).unwrap();
    println!("nodes {:?}", sim.state().x);
    let t0 = std::time::Instant::now();
    let nsteps: usize = std::env::args()
        .nth(1)
        .map(|a| a.parse().unwrap())
        .unwrap_or(20);
    for k in 0..nsteps {
        let o = sim.step_scripted(sc.internal_step).unwrap().clone();
        if k % (nsteps / 20).max(1) == 0 {
            println!(
                "t={:6.3} depth={:.4} F={:8.4} tip=({:.4},{:.4},{:.4}) nc={} fmax={:.3} it={} {:?} E={:.3e} st={:.2e}",
                o.time, o.insertion_depth, o.handle_force, o.tip_position.x, o.tip_position.y, o.tip_position.z,
                o.contact_count, o.max_contact_force, o.solver_iterations, o.solver_status, o.elastic_energy, o.solver_time
            );
        }
    }
    println!("{:?} wall {:?}", sim.stats(), t0.elapsed());
}
