//! Impedance mode: rendering a physics model through the local linear model at the servo
//! rate, with physics updates slower than the force loop; passivity damping bound.

use ves_device_bridge::config::RigConfig;
use ves_device_bridge::fig8::ClosedLoop;
use ves_device_bridge::mechanism::HandInput;
use ves_device_bridge::safety::Fault;
use ves_device_bridge::servo::{
    passivity_damping_bound, HapticModel, LocalModel, ServoMode, SpringWall,
};

#[test]
fn passivity_bound_formula() {
    assert_eq!(passivity_damping_bound(2000.0, 1e-3, 0.0), 1.0);
    assert_eq!(passivity_damping_bound(-2000.0, 1e-3, -0.5), 1.5);
}

#[test]
fn spring_wall_local_model_matches_finite_differences() {
    let mut w = SpringWall::new(0.01, 800.0);
    let m = w.update(0.015, 0.0, 0.0).unwrap();
    assert!((m.force_n + 4.0).abs() < 1e-12);
    let h = 1e-6;
    let fd = (w.force_at(0.015 + h) - w.force_at(0.015 - h)) / (2.0 * h);
    assert!((m.dF_ddepth - fd).abs() < 1e-6);
    // The linear model is exact inside the wall.
    assert!((m.evaluate(0.02, 0.0).force_n - w.force_at(0.02)).abs() < 1e-12);
    let free = w.update(0.0, 0.0, 0.0).unwrap();
    assert_eq!((free.force_n, free.dF_ddepth), (0.0, 0.0));
}

struct Run {
    max_err_n: f64,
    final_err_n: f64,
    bound: f64,
    damping: f64,
    updates: u64,
    rms_v_hold: f64,
}

/// Hand pushes at 1 cm/s into a 2000 N/m wall at 10 mm, 5 mm deep, then holds. Physics
/// updates every `every` servo cycles.
fn run_wall(every: usize) -> Run {
    let cfg = RigConfig::default();
    let mut lp = ClosedLoop::new(&cfg).unwrap();
    lp.start(ServoMode::Impedance);
    let mut wall = SpringWall::new(0.01, 2000.0);
    let dt = lp.dt();
    let (mut max_err, mut final_err) = (0.0f64, 0.0);
    let mut v_hold = Vec::new();
    let n = 3000;
    for k in 0..n {
        let t = lp.rig.time_s();
        if k % every == 0 {
            let m = *lp.host.measurement().unwrap();
            let lm = wall.update(m.depth_m, m.roll_rad, t).unwrap();
            lp.host.on_local_model(lm);
        }
        let xh = (0.01 * (k as f64 * dt)).min(0.0155);
        let s = lp.step(HandInput::Position {
            depth_m: xh,
            roll_rad: 0.0,
            v_m_s: 0.0,
            omega_rad_s: 0.0,
        });
        assert!(
            lp.host.safety().fault().is_none(),
            "{:?}",
            lp.host.safety().fault()
        );
        let depth = lp.rig.scope_state().depth_m;
        // The trainee should feel the wall: hand force = −(wall force at the true depth).
        let err = (s.hand_force_n + wall.force_at(depth)).abs();
        if k > 200 {
            max_err = max_err.max(err);
        }
        if k > n - 500 {
            final_err = err;
            v_hold.push(lp.rig.scope_state().v_m_s);
        }
    }
    let rms_v = (v_hold.iter().map(|v| v * v).sum::<f64>() / v_hold.len() as f64).sqrt();
    let imp = lp.host.servo().impedance();
    Run {
        max_err_n: max_err,
        final_err_n: final_err,
        bound: imp.passivity_bound().0,
        damping: imp.damping().0,
        updates: wall.updates,
        rms_v_hold: rms_v,
    }
}

/// Tolerances: rendered force within 0.6 N of the analytic wall during the push (the motor
/// Coulomb friction reflected to the scope is 0.38 N, damping at 1 cm/s adds 0.015 N) and
/// within 0.45 N at rest; no oscillation at rest (RMS speed < 1 mm/s); the damping respects
/// the bound b > K·T/2 = 1 N·s/m. The same holds with physics at 100 Hz and 1 kHz.
#[test]
fn impedance_renders_wall_with_slow_physics() {
    for every in [1usize, 10] {
        let r = run_wall(every);
        eprintln!(
            "physics every {every} servo cycles ({} updates): max |F_hand − F_wall| {:.3} N, at rest {:.3} N, rest RMS speed {:.2e} m/s, damping {:.3} > bound {:.3} N·s/m",
            r.updates, r.max_err_n, r.final_err_n, r.rms_v_hold, r.damping, r.bound
        );
        assert!(r.max_err_n < 0.6, "every {every}: {}", r.max_err_n);
        assert!(r.final_err_n < 0.45, "every {every}: {}", r.final_err_n);
        assert!(r.rms_v_hold < 1e-3);
        assert!((r.bound - 1.0).abs() < 1e-12);
        assert!(r.damping > r.bound);
    }
}

#[test]
fn impedance_mode_trips_on_stale_physics() {
    let cfg = RigConfig::default();
    let mut lp = ClosedLoop::new(&cfg).unwrap();
    lp.start(ServoMode::Impedance);
    let t0 = lp.rig.time_s();
    lp.host.on_local_model(LocalModel {
        t_s: t0,
        ..Default::default()
    });
    let mut tripped = None;
    for _ in 0..100 {
        lp.step(HandInput::RELEASED);
        if let Some(f) = lp.host.safety().fault() {
            tripped = Some((f, lp.rig.time_s() - t0));
            break;
        }
    }
    let (f, age) = tripped.expect("physics watchdog");
    assert!(matches!(f, Fault::PhysicsStale { .. }), "{f}");
    assert!(age <= cfg.safety.physics_timeout_s + 2e-3, "{age}");
}
