//! Loop-timing bench (not a unit test): N seconds of bridge ↔ virtual rig on loopback UDP at
//! 1 kHz with the real `VesEndoscope.fmu` in impedance mode, the scripted hand pushing the
//! scope in and out.
//!
//! ```text
//! cargo bench -p ves-device-bridge --bench loop_timing            # 60 s
//! cargo bench -p ves-device-bridge --bench loop_timing -- 10      # 10 s
//! VES_BENCH_SECONDS=10 cargo bench -p ves-device-bridge --bench loop_timing
//! VES_ENDOSCOPE_FMU=target/fmu/VesEndoscope.fmu cargo bench ...  # use a packaged FMU
//! ```
//!
//! Prints the achieved loop rate, the period jitter p50/p99/max, deadline misses (cycles
//! starting more than T/2 late), missed force updates (whole periods without a command),
//! status frames lost, physics rate and latency, and the real-time set-up obtained
//! (SCHED_FIFO / mlockall are requested for the loop and the rig threads). Target: p99 jitter
//! < 200 µs and zero missed force updates.

#[path = "../tests/support/fmu_path.rs"]
mod fmu_path;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread;
use std::time::Duration;

use ves_device_bridge::fmu::{FmuHapticModel, FmuOptions};
use ves_device_bridge::rt::RtPolicy;
use ves_device_bridge::script::{HandMode, HandScript, Profile};
use ves_device_bridge::transport::UdpTransport;
use ves_device_bridge::{
    run_bridge, BridgeOptions, HapticModel, RigConfig, ServoMode, VirtualRigServer,
};

fn seconds() -> f64 {
    let from_arg = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .find_map(|a| a.parse::<f64>().ok());
    from_arg
        .or_else(|| {
            std::env::var("VES_BENCH_SECONDS")
                .ok()
                .and_then(|s| s.parse().ok())
        })
        .unwrap_or(60.0)
}

fn main() {
    let secs = seconds();
    let fmu = fmu_path::endoscope_fmu();
    let cfg = RigConfig::default();
    // In and out along the first 12 cm of the colon: ±6 cm about 6 cm at 0.05 Hz.
    let hand = HandScript {
        mode: HandMode::Position,
        insertion: Profile::Sine {
            offset: 0.06,
            amplitude: 0.06,
            frequency_hz: 0.05,
            phase_rad: -std::f64::consts::FRAC_PI_2,
        },
        roll: Profile::Sine {
            offset: 0.0,
            amplitude: 0.3,
            frequency_hz: 0.1,
            phase_rad: 0.0,
        },
    };
    let server = VirtualRigServer::bind(&cfg, hand, "udp://127.0.0.1:0").expect("bind rig");
    let addr = server.local_addr().unwrap().to_string();
    let rig_stop = Arc::new(AtomicBool::new(false));
    let rig = {
        let stop = Arc::clone(&rig_stop);
        thread::spawn(move || {
            let rt = ves_device_bridge::rt::setup(RtPolicy {
                fifo_priority: 50,
                lock_memory: false,
            });
            (rt, server.run(None, &stop).expect("rig"))
        })
    };
    let opts = BridgeOptions {
        mode: ServoMode::Impedance,
        duration: Some(Duration::from_secs_f64(secs)),
        rt: RtPolicy::default(),
        status_interval: Duration::from_secs(5),
        ..BridgeOptions::default()
    };
    println!(
        "loop_timing: {secs} s, bridge ↔ virtual rig on {addr}, FMU {}",
        fmu.display()
    );
    let stop = AtomicBool::new(false);
    let stats = run_bridge(
        &cfg,
        &opts,
        Box::new(UdpTransport::connect(&addr).unwrap()),
        Box::new(move || {
            let o = FmuOptions {
                scenario: Some("motion_insertion.toml".into()),
                ..FmuOptions::default()
            };
            Ok(Box::new(FmuHapticModel::open(&fmu, &o)?) as Box<dyn HapticModel>)
        }),
        &stop,
        &mut |s| println!("  {s}"),
        &mut |_| {},
    )
    .expect("bridge");
    rig_stop.store(true, Ordering::Relaxed);
    let (rig_rt, rig_stats) = rig.join().unwrap();

    println!(
        "cycles                {} in {:.3} s",
        stats.cycles, stats.elapsed_s
    );
    println!(
        "achieved rate         {:.2} Hz (target 1000)",
        stats.rate_hz
    );
    println!(
        "period jitter         p50 {:.1} µs  p99 {:.1} µs  max {:.1} µs",
        stats.jitter_s[0] * 1e6,
        stats.jitter_s[1] * 1e6,
        stats.jitter_s[2] * 1e6
    );
    println!(
        "deadline misses       {} (start > T/2 late)",
        stats.deadline_misses
    );
    println!(
        "missed force updates  {} (periods without a command)",
        stats.missed_force_updates
    );
    println!(
        "status frames         {} accepted, {} lost; {} cycles without a new frame",
        stats.rx.accepted, stats.rx.lost, stats.cycles_without_frame
    );
    println!(
        "physics               {} updates ({:.1} Hz), max latency {:.1} ms",
        stats.physics_updates,
        stats.physics_updates as f64 / stats.elapsed_s,
        stats.max_physics_latency_s * 1e3
    );
    println!(
        "rig                   {} overruns, max lateness {:.1} µs, {} command timeouts",
        rig_stats.overruns,
        rig_stats.max_lateness_s * 1e6,
        rig_stats.command_timeouts
    );
    println!("real time (loop)      {}", stats.rt);
    println!("real time (rig)       {rig_rt}");
    println!("faults                {:?}", stats.faults);
    if let Some(e) = &stats.physics_error {
        println!("physics error         {e}");
    }
}
