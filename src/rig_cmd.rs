//! `ves rig-sim`: the virtual VES-II rig (mechanism model + scripted hand) served in real time
//! behind the wire protocol on UDP, so `ves bridge` runs without hardware.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use anyhow::{Context, Result};
use ves_device_bridge::script::HandScript;
use ves_device_bridge::{RigConfig, VirtualRigServer};

/// Load the rig configuration (`None`: documented defaults).
pub fn load_rig(path: Option<&Path>) -> Result<RigConfig> {
    match path {
        None => Ok(RigConfig::default()),
        Some(p) => {
            RigConfig::from_toml_file(p).with_context(|| format!("rig file {}", p.display()))
        }
    }
}

/// Load the hand script (`None`: hand at rest).
pub fn load_hand(path: Option<&Path>) -> Result<HandScript> {
    match path {
        None => Ok(HandScript::default()),
        Some(p) => {
            let s = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read hand script {}", p.display()))?;
            HandScript::from_toml_str(&s).with_context(|| format!("hand script {}", p.display()))
        }
    }
}

/// Run until `duration` (None: until Ctrl-C).
pub fn run(
    listen: &str,
    rig: Option<&Path>,
    hand: Option<&Path>,
    duration: Option<f64>,
) -> Result<()> {
    let cfg = load_rig(rig)?;
    let script = load_hand(hand)?;
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = Arc::clone(&stop);
        ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed))
            .context("installing the Ctrl-C handler")?;
    }
    let server = VirtualRigServer::bind(&cfg, script, listen)?;
    let rt = ves_device_bridge::rt::setup(ves_device_bridge::rt::RtPolicy::default());
    eprintln!(
        "virtual rig listening on udp://{} ({rt}); Ctrl-C stops",
        server.local_addr()?
    );
    let stats = server.run(duration.map(Duration::from_secs_f64), &stop)?;
    eprintln!(
        "virtual rig: {:.3} s simulated, {} status frames sent, {} commands accepted \
         ({} lost, {} rejected), {} command timeouts, {} overruns, max lateness {:.1} µs",
        stats.sim_time_s,
        stats.status_sent,
        stats.rx.accepted,
        stats.rx.lost,
        stats.rx.bad_length
            + stats.rx.bad_magic
            + stats.rx.bad_version
            + stats.rx.bad_type
            + stats.rx.bad_crc
            + stats.rx.bad_value
            + stats.rx.out_of_order,
        stats.command_timeouts,
        stats.overruns,
        stats.max_lateness_s * 1e6
    );
    Ok(())
}
