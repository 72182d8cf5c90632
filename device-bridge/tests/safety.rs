//! Safety: watchdogs (simulated time, no sleeping), limits, e-stop latch, reset, start-up.

// Index loops over parallel fixed-size arrays read clearer than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use ves_device_bridge::config::{RigConfig, SafetyConfig};
use ves_device_bridge::fig8::ClosedLoop;
use ves_device_bridge::mechanism::HandInput;
use ves_device_bridge::protocol::*;
use ves_device_bridge::roller::Wrench;
use ves_device_bridge::safety::{Fault, SafetySupervisor, StartupPhase};
use ves_device_bridge::servo::{Measurement, ServoMode};
use ves_device_bridge::virtual_rig::VirtualRig;
use ves_device_bridge::{BridgeError, HostController};

fn started(cfg: &SafetyConfig) -> SafetySupervisor {
    let mut s = SafetySupervisor::new(cfg);
    s.set_startup_phase(StartupPhase::Done);
    s.on_rig_frame(0.0);
    s
}

fn pushing_loop() -> ClosedLoop {
    let mut lp = ClosedLoop::new(&RigConfig::default()).unwrap();
    lp.start(ServoMode::Free);
    // The hand holds the scope against a commanded force so there is torque to remove.
    lp.host.set_mode(ServoMode::Elastic(
        ves_device_bridge::servo::ElasticParams {
            contact_depth_m: -0.01,
            stiffness_n_per_m: 300.0,
            roll_stiffness_nm_per_rad: 0.0,
        },
    ));
    for _ in 0..300 {
        lp.step(HandInput::Position {
            depth_m: 0.0,
            roll_rad: 0.0,
            v_m_s: 0.0,
            omega_rad_s: 0.0,
        });
    }
    lp
}

/// Frames stop at t_last: the watchdog (5 ms default) must trip within 10 ms, and the
/// commanded wrench and voltages must be zero (enable bits clear) within one further cycle.
#[test]
fn watchdog_trips_within_10ms_and_torque_zero_next_cycle() {
    let mut lp = pushing_loop();
    let r = *lp.host.last_report();
    assert!(
        r.filtered.enable && r.filtered.wrench.force_n.abs() > 1.0,
        "loop is driving: {r:?}"
    );
    let t_last = lp.rig.time_s();
    let dt = lp.dt();
    let mut trip_cycle = None;
    for k in 1..=30 {
        let now = t_last + k as f64 * dt;
        let cmd = lp.host.cycle(now);
        let rep = *lp.host.last_report();
        if trip_cycle.is_none() && rep.fault.is_some() {
            trip_cycle = Some(k);
            assert!(
                matches!(rep.fault, Some(Fault::RigFrameTimeout { .. })),
                "{:?}",
                rep.fault
            );
            assert!(
                now - t_last <= 0.010 + 1e-9,
                "tripped after {} ms",
                (now - t_last) * 1e3
            );
        }
        if let Some(kt) = trip_cycle {
            if k > kt {
                assert_eq!(rep.filtered.wrench, Wrench::default(), "cycle {k}");
                assert_eq!(cmd.motor_voltage_v, [0.0, 0.0]);
                assert_eq!(cmd.flags & (CMD_ENABLE_LINEAR | CMD_ENABLE_ROTARY), 0);
            }
        }
    }
    let kt = trip_cycle.expect("watchdog must trip");
    eprintln!(
        "watchdog tripped {:.1} ms after the last frame",
        kt as f64 * dt * 1e3
    );
    // Latched: a fresh frame does not clear it; reset does.
    let reason = lp.host.safety().fault().unwrap().to_string();
    assert!(reason.contains("rig watchdog"), "{reason}");
    lp.step(HandInput::RELEASED);
    assert!(lp.host.safety().fault().is_some());
    let now = lp.rig.time_s();
    lp.host.reset_faults(now).unwrap();
    assert!(lp.host.safety().fault().is_none());
    assert!(!lp.host.safety().fault_log().is_empty());
}

#[test]
fn reset_is_refused_while_frames_are_missing() {
    let cfg = SafetyConfig::default();
    let mut s = started(&cfg);
    assert!(s.supervise(0.004, None).is_none());
    assert!(matches!(
        s.supervise(0.006, None),
        Some(Fault::RigFrameTimeout { .. })
    ));
    match s.reset(0.007, None) {
        Err(BridgeError::Fault(Fault::RigFrameTimeout { .. })) => {}
        other => panic!("expected refusal, got {other:?}"),
    }
    s.on_rig_frame(0.008);
    s.reset(0.008, None).unwrap();
    assert!(s.fault().is_none());
}

#[test]
fn force_and_torque_limits_clamp() {
    let cfg = SafetyConfig {
        fault_ramp_s: 0.0,
        ..SafetyConfig::default()
    };
    let mut s = started(&cfg);
    let f = s.filter(
        0.001,
        Wrench {
            force_n: 100.0,
            torque_nm: -3.0,
        },
    );
    assert_eq!(
        f.wrench,
        Wrench {
            force_n: cfg.max_force_n,
            torque_nm: -cfg.max_torque_nm
        }
    );
    assert!(f.force_clamped && f.torque_clamped && f.enable);
    let f = s.filter(
        0.001,
        Wrench {
            force_n: -1.0,
            torque_nm: 0.1,
        },
    );
    assert_eq!(
        f.wrench,
        Wrench {
            force_n: -1.0,
            torque_nm: 0.1
        }
    );
    assert!(!f.force_clamped && !f.torque_clamped);
}

#[test]
fn velocity_limit_trips() {
    let cfg = SafetyConfig::default();
    let mut s = started(&cfg);
    let m = Measurement {
        v_m_s: 0.8,
        ..Default::default()
    };
    let f = s.supervise(0.001, Some(&m)).unwrap();
    assert!(matches!(f, Fault::OverSpeed { .. }));
    assert!(f.to_string().contains("0.800 m/s"), "{f}");
    let m = Measurement {
        omega_rad_s: -25.0,
        ..Default::default()
    };
    let mut s = started(&cfg);
    assert!(matches!(
        s.supervise(0.001, Some(&m)),
        Some(Fault::OverRollRate { .. })
    ));
}

#[test]
fn emergency_stop_latches_until_reset() {
    let cfg = SafetyConfig::default();
    let mut s = started(&cfg);
    let _ = s.filter(
        0.001,
        Wrench {
            force_n: 5.0,
            torque_nm: 0.0,
        },
    );
    assert!(
        s.filter(
            0.001,
            Wrench {
                force_n: 5.0,
                torque_nm: 0.0
            }
        )
        .enable
    );
    s.emergency_stop(0.002);
    for k in 0..50 {
        let t = 0.002 + k as f64 * 1e-3;
        s.on_rig_frame(t);
        assert_eq!(s.supervise(t, None), Some(Fault::EmergencyStop));
        let f = s.filter(
            0.001,
            Wrench {
                force_n: 5.0,
                torque_nm: 0.0,
            },
        );
        assert_eq!(f.wrench, Wrench::default());
        assert!(!f.enable);
    }
    s.on_rig_frame(0.06);
    s.reset(0.06, None).unwrap();
    assert!(s.supervise(0.06, None).is_none());
    // Soft restart: ramps back up over fault_ramp_s.
    let f = s.filter(
        0.001,
        Wrench {
            force_n: 5.0,
            torque_nm: 0.0,
        },
    );
    assert!(f.enable && (f.wrench.force_n - 5.0).abs() < 1e-12);
    assert_eq!(Fault::EmergencyStop.to_string(), "emergency stop");
}

#[test]
fn physics_watchdog_in_impedance_mode() {
    let cfg = SafetyConfig::default();
    let mut s = started(&cfg);
    s.set_physics_required(true);
    s.on_physics(0.0);
    s.on_rig_frame(0.04);
    assert!(s.supervise(0.04, None).is_none());
    s.on_rig_frame(0.06);
    let f = s.supervise(0.06, None).unwrap();
    assert!(matches!(f, Fault::PhysicsStale { .. }), "{f}");
    assert!(f.to_string().contains("physics watchdog"));
}

#[test]
fn non_finite_command_faults() {
    let mut s = started(&SafetyConfig::default());
    let f = s.filter(
        0.001,
        Wrench {
            force_n: f64::NAN,
            torque_nm: 0.0,
        },
    );
    assert_eq!(f.wrench, Wrench::default());
    assert_eq!(s.fault(), Some(Fault::NonFiniteCommand));
}

/// Start-up: motors stay off until the encoders are zeroed and the sensor is tared; the tare
/// removes the sensor's offset (default Fz offset 2500 counts = 2.5 N) to within 3σ/√n.
#[test]
fn startup_zeroes_and_tares_before_enabling() {
    let cfg = RigConfig::default();
    let mut lp = ClosedLoop::new(&cfg).unwrap();
    lp.host.request_enable(true);
    for k in 0..cfg.safety.tare_samples {
        let _ = lp.step(HandInput::RELEASED);
        assert!(
            !lp.host.last_report().filtered.enable,
            "enabled during start-up at {k}"
        );
    }
    lp.step(HandInput::RELEASED);
    assert!(lp.host.started());
    let off = lp.host.calibration().offset_counts;
    for i in 0..6 {
        let want = cfg.force_sensor.offset_counts[i];
        let tol = 3.0 * cfg.force_sensor.noise_std_counts[i]
            / (cfg.safety.tare_samples as f64).sqrt()
            + 0.5;
        assert!(
            (off[i] - want).abs() < tol,
            "channel {i}: {} vs {want}",
            off[i]
        );
    }
    lp.step(HandInput::RELEASED);
    assert!(lp.host.last_report().filtered.enable);
}

#[test]
fn host_latches_a_fault_reported_by_the_rig() {
    let cfg = RigConfig::default();
    let mut host = HostController::new(&cfg).unwrap();
    let st = StatusFrame {
        seq: 1,
        flags: STATUS_FAULT_LATCHED,
        fault_code: FAULT_DRIVER,
        ..Default::default()
    };
    host.on_status(0.0, &st);
    let _ = host.cycle(0.0);
    assert_eq!(
        host.safety().fault(),
        Some(Fault::RigReported { code: FAULT_DRIVER })
    );
}

/// Firmware side: no command for longer than the command timeout de-energises the motors and
/// latches fault code 1; a FAULT_RESET rising edge clears it.
#[test]
fn virtual_rig_command_watchdog() {
    let cfg = RigConfig::default();
    let mut vr = VirtualRig::new(&cfg, Default::default()).unwrap();
    let cmd = |seq, flags| {
        encode_command(&CommandFrame {
            seq,
            motor_voltage_v: [2.0, 0.0],
            flags,
            ..Default::default()
        })
    };
    assert!(vr.handle_bytes(&cmd(1, CMD_ENABLE_LINEAR)));
    let (_, st) = vr.tick(1e-3);
    assert_ne!(st.flags & STATUS_LINEAR_ENABLED, 0);
    let mut tripped_at = None;
    for k in 0..40 {
        let (_, st) = vr.tick(1e-3);
        if st.flags & STATUS_COMMAND_TIMEOUT != 0 && tripped_at.is_none() {
            tripped_at = Some(k);
            assert_eq!(st.fault_code, FAULT_COMMAND_TIMEOUT);
            assert_eq!(st.flags & STATUS_LINEAR_ENABLED, 0);
        }
    }
    let k = tripped_at.expect("firmware watchdog");
    assert!((18..=22).contains(&k), "tripped after {k} ms");
    // Reset edge with fresh commands clears it.
    assert!(vr.handle_bytes(&cmd(2, CMD_ENABLE_LINEAR)));
    assert!(vr.handle_bytes(&cmd(3, CMD_ENABLE_LINEAR | CMD_FAULT_RESET)));
    let (_, st) = vr.tick(1e-3);
    assert_eq!(st.fault_code, FAULT_NONE);
    assert_ne!(st.flags & STATUS_LINEAR_ENABLED, 0);
    // An e-stop command latches.
    assert!(vr.handle_bytes(&cmd(4, CMD_ENABLE_LINEAR | CMD_ESTOP)));
    assert!(vr.handle_bytes(&cmd(5, CMD_ENABLE_LINEAR)));
    let (_, st) = vr.tick(1e-3);
    assert_ne!(st.flags & STATUS_ESTOP_LATCHED, 0);
    assert_eq!(st.flags & STATUS_LINEAR_ENABLED, 0);
}
