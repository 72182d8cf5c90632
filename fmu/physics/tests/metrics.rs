//! Trainee metrics through a real simulation: the tracker the simulation updates per step.

use ves_physics::schedule::Schedule;
use ves_physics::{LoopState, Scenario, Simulation};

#[test]
fn pushing_into_a_straight_rigid_tube_advances_one_to_one_without_a_loop() {
    // A 0.5 m, 20-segment scope pushed from 0.2 m to 0.4 m depth at 0.1 m/s into a straight
    // 1 m lumen (radius 1 cm, frictionless, capped far beyond the tip).
    let mut sc = Scenario::straight_lumen(20, 0.5, 0.03, 0.01, 1.0);
    sc.drive.initial_depth = 0.2;
    sc.drive.insertion = Schedule::Ramp {
        start: 0.2,
        rate: 0.1,
        t0: 0.0,
        end: None,
    };
    sc.duration = 2.0;
    let mut sim = Simulation::new(&sc).unwrap();
    let m0 = sim.outputs().metrics;
    assert!((m0.tip_arc - 0.2).abs() < 1e-6, "{}", m0.tip_arc);
    let mut live = 0;
    for _ in 0..200 {
        let o = sim.step_scripted(0.01).unwrap();
        let m = o.metrics;
        if m.advancing {
            live += 1;
            assert!(
                (m.advance_ratio - 1.0).abs() < 0.02,
                "t = {}: ratio {}",
                o.time,
                m.advance_ratio
            );
        }
        assert_eq!(m.loop_state, LoopState::None, "t = {}", o.time);
        assert!(
            m.loop_excess.abs() < 5e-3,
            "t = {}: {}",
            o.time,
            m.loop_excess
        );
        assert!(m.writhe.abs() < 1e-6);
        // The live values in the outputs are the tracker's.
        assert_eq!(m, sim.metrics().outputs());
    }
    assert!(live > 150, "ratio live in {live} of 200 steps");
    let s = sim.metrics().summary();
    assert!((s.last.tip_arc - 0.4).abs() < 5e-3, "{}", s.last.tip_arc);
    assert!((s.last.arc_reached - s.last.tip_arc).abs() < 1e-9);
    assert_eq!(s.last.time_to_cecum, -1.0);
    assert_eq!((s.last.loop_count, s.last.paradoxical_count), (0, 0));
    assert!((s.elapsed - 2.0).abs() < 1e-9);
}

#[test]
fn metrics_thresholds_are_validated_by_name() {
    let text = Scenario::default_fig12().to_toml_string() + "\n[metrics]\npatch_length = -0.01\n";
    let e = Scenario::from_toml_str(&text).unwrap_err().to_string();
    assert!(
        e.contains("metrics.patch_length") && e.contains("-0.01"),
        "{e}"
    );
    let text = Scenario::default_fig12().to_toml_string() + "\n[metrics]\npatch = 0.01\n";
    let e = Scenario::from_toml_str(&text).unwrap_err().to_string();
    assert!(e.contains("patch"), "{e}");
    let text = Scenario::default_fig12().to_toml_string() + "\n[metrics]\nwall_warning = 20.0\n";
    let s = Scenario::from_toml_str(&text).unwrap();
    assert_eq!(s.metrics.wall_warning, 20.0);
    assert_eq!(s.metrics.perforation, 47.0);
    // A non-default table is written back; the default one is left out.
    assert!(s.to_toml_string().contains("[metrics]"));
    assert!(!Scenario::default_fig12()
        .to_toml_string()
        .contains("[metrics]"));
}
