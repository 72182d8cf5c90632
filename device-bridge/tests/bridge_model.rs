//! Model mode in the real-time bridge loop (wall clock, loopback UDP): the virtual rig with a
//! pushing hand, the physics thread advancing the force-driven `VesEndoscope.fmu` under the
//! measured load, the servo driving the rig's scope to the endoscope's depth.
#![cfg(feature = "fmu")]

#[path = "support/fmu_path.rs"]
mod fmu_path;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread;
use std::time::Duration;

use ves_device_bridge::bridge::{run_bridge_physics, ForceDrivenModel, Physics};
use ves_device_bridge::fmu::{FmuForceModel, FmuOptions};
use ves_device_bridge::rt::RtPolicy;
use ves_device_bridge::script::{HandMode, HandScript, Profile};
use ves_device_bridge::transport::UdpTransport;
use ves_device_bridge::{BridgeOptions, CycleRecord, RigConfig, ServoMode, VirtualRigServer};

/// SCHED_FIFO when permitted (as the other real-time tests), no memory locking.
fn rt() -> RtPolicy {
    RtPolicy {
        fifo_priority: 50,
        lock_memory: false,
    }
}

#[test]
fn model_mode_in_real_time_follows_the_force_driven_fmu() {
    let cfg = RigConfig::default();
    let path = fmu_path::endoscope_fmu(); // build first: the rig must not wait for cargo
    let physics = Physics::ForceDriven(Box::new(move || {
        Ok(
            Box::new(FmuForceModel::open(&path, &FmuOptions::default())?)
                as Box<dyn ForceDrivenModel>,
        )
    }));
    // Hand at rest for 0.3 s (zero, tare), then pushing in at 4 cm/s.
    let hand = HandScript {
        mode: HandMode::Position,
        insertion: Profile::Ramp {
            start: 0.0,
            rate_per_s: 0.04,
            t_start_s: 0.3,
            t_end_s: f64::INFINITY,
        },
        roll: Profile::Constant { value: 0.0 },
    };
    let server = VirtualRigServer::bind(&cfg, hand, "udp://127.0.0.1:0").expect("bind rig");
    let addr = server.local_addr().unwrap().to_string();
    let rig_stop = Arc::new(AtomicBool::new(false));
    let s2 = Arc::clone(&rig_stop);
    let rig = thread::spawn(move || {
        let _ = ves_device_bridge::rt::setup(rt());
        server.run(Some(Duration::from_secs(60)), &s2).unwrap()
    });

    let opts = BridgeOptions {
        mode: ServoMode::Model,
        duration: Some(Duration::from_secs(2)),
        rt: rt(),
        ..BridgeOptions::default()
    };
    let stop = AtomicBool::new(false);
    let mut trace: Vec<CycleRecord> = Vec::with_capacity(3000);
    let stats = run_bridge_physics(
        &cfg,
        &opts,
        Box::new(UdpTransport::connect(&addr).unwrap()),
        physics,
        &stop,
        &mut |_| {},
        &mut |r| trace.push(*r),
    )
    .expect("bridge");
    rig_stop.store(true, Ordering::Relaxed);
    rig.join().unwrap();

    assert!(stats.physics_error.is_none(), "{:?}", stats.physics_error);
    assert!(stats.faults.is_empty(), "faults: {:?}", stats.faults);
    assert!(stats.physics_updates >= 100, "{}", stats.physics_updates);
    let last = trace
        .iter()
        .rev()
        .find(|r| r.enable)
        .expect("enabled cycles");
    // The model moved with the push, and the rig's measured depth advanced with it over the
    // same interval (from the first cycle with a model pose: the FMU's start-up time, while the
    // hand may already push, is not part of the comparison).
    let first = trace
        .iter()
        .find(|r| r.model_depth_m.is_finite())
        .expect("model poses");
    let advance = last.model_depth_m - first.model_depth_m;
    let rig_advance = last.depth_m - first.depth_m;
    eprintln!(
        "real-time model mode: {} cycles, {} physics updates; depth {:.4} m (first model pose at \
         {:.4} m), rig advance {rig_advance:.4} m, model advance {advance:.4} m, load {:.3} N",
        stats.cycles, stats.physics_updates, last.depth_m, first.depth_m, last.load_force_n
    );
    assert!(last.depth_m > 0.04, "depth {}", last.depth_m);
    assert!(
        (rig_advance - advance).abs() < 3e-3,
        "rig advance {rig_advance} m vs model advance {advance} m"
    );
    assert!(
        last.load_force_n > 1.0,
        "the hand pushes: {} N",
        last.load_force_n
    );
}
