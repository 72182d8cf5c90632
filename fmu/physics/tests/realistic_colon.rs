//! A colonoscope-sized scope (1.6 m, 64 segments, graded) pushed at 3 cm/s into a curved 3D
//! colon with several bends of 3–6 cm radius (rectum, an S-shaped sigmoid, a flexure; rigid,
//! 22 mm lumen): the energy guard retries fewer than 1 % of the steps, and the interior-point
//! iterations per step stay regular (p99 ≤ 2 × median).

use ves_physics::scenario::{BendingSectionSpec, CentrelineSpec, RadiusSpec};
use ves_physics::{Scenario, Schedule, Simulation};

/// The colon: a polyline through bend centres, smoothed by the spline (bend radii 3–6 cm).
pub fn curved_3d_colon() -> Scenario {
    let mut sc = Scenario::straight_lumen(64, 1.6, 0.03, 0.011, 1.2);
    sc.name = "curved 3D colon".into();
    sc.scope.radius = 0.0064;
    sc.scope.grading = 2.0;
    sc.scope.torsional_stiffness = 0.4;
    sc.scope.bending_damping = 0.003;
    sc.scope.torsional_damping = 0.01;
    sc.scope.axial_stiffness = 2e4;
    sc.scope.axial_damping = 2.0;
    sc.scope.drag = 2.0;
    sc.scope.roll_drag = 0.01;
    sc.scope.bending_section = Some(BendingSectionSpec {
        length: 0.1,
        bending_stiffness: 0.01,
        max_up_down: None,
        max_left_right: None,
    });
    sc.colon.centreline = CentrelineSpec::Spline {
        points: vec![
            [0.0, 0.0, 0.0],
            [0.12, 0.0, 0.0],
            [0.2, 0.03, 0.02],
            [0.24, 0.09, 0.04],
            [0.2, 0.15, 0.06],
            [0.13, 0.17, 0.05],
            [0.08, 0.22, 0.03],
            [0.1, 0.29, 0.02],
            [0.17, 0.31, 0.03],
            [0.26, 0.3, 0.05],
            [0.33, 0.33, 0.06],
            [0.36, 0.4, 0.05],
            [0.34, 0.48, 0.03],
        ],
    };
    sc.colon.radius = RadiusSpec::Constant { value: 0.011 };
    sc.colon.funnel_length = 0.02;
    sc.colon.sample_spacing = 1e-3;
    sc.contact.wall_stiffness = 1e4;
    sc.contact.wall_damping = 50.0;
    sc.contact.mu_static = 0.2;
    sc.contact.mu_kinetic = 0.15;
    sc.internal_step = 0.005;
    sc.duration = 20.0;
    sc.drive.initial_depth = 0.05;
    sc.drive.insertion = Schedule::Ramp {
        start: 0.05,
        rate: 0.03,
        t0: 0.0,
        end: None,
    };
    sc
}

#[test]
fn long_scope_in_a_curved_colon_steps_regularly() {
    let sc = curved_3d_colon();
    let mut sim = Simulation::new(&sc).unwrap();
    let steps = (sc.duration / sc.internal_step).round() as usize;
    let mut iters = Vec::with_capacity(steps);
    let mut peak = 0.0f64;
    for _ in 0..steps {
        let o = sim.step_scripted(sc.internal_step).unwrap();
        iters.push(o.solver_iterations);
        peak = peak.max(o.handle_force);
    }
    let st = sim.stats();
    iters.sort_unstable();
    let median = iters[steps / 2];
    let p99 = iters[steps * 99 / 100];
    let o = sim.outputs();
    eprintln!(
        "{steps} steps: energy retries {} ({:.2} %), energy-gain steps {}, halved retries {}, normal re-posings {}; IPM iterations median {median}, p99 {p99}; peak handle force {peak:.3} N, final depth {:.3} m, {} contacts",
        st.energy_retries,
        100.0 * st.energy_retries as f64 / steps as f64,
        st.energy_gain_steps,
        st.halved_retries,
        st.normal_refinements,
        o.insertion_depth,
        o.contact_count
    );
    assert!(o.contact_count > 5, "the scope must be in the bends");
    assert!((st.energy_retries as f64) < 0.01 * steps as f64);
    assert!(p99 <= 2 * median, "p99 {p99} vs median {median}");
}
