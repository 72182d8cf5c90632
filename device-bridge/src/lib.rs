//! # ves-device-bridge — the VES-II roller rig, in pure Rust
//!
//! Everything between the endoscope physics (an FMU, plugged in later through
//! [`servo::HapticModel`]) and the haptic training rig of the VES paper (§3–4): four rubber
//! rollers on ±45° axes driven through two differential gears by two DC motors, a six-axis
//! force sensor beneath the mechanism and two encoders at the insertion hole.
//!
//! ```text
//!                 host (bridge process)                       │        rig (firmware or virtual)
//!  HapticModel ──LocalModel──┐                                │
//!  (FMU, later; SpringWall)  ▼                                │
//!   Measurement ─► servo::Servo ─► safety ─► servo::Actuation │   virtual_rig::VirtualRig
//!        ▲         free/elastic/   limits,    wrench → volts  │     command watchdog, latches
//!        │         impedance       watchdogs        │         │            │
//!   host::HostController ◄── StatusFrame ◄─ protocol ◄─ transport ◄─ mechanism::Rig (plant)
//!   (zero, tare, filters) ──► CommandFrame ─► protocol ─► transport ─►  roller, motor, sensor
//! ```
//!
//! * Plant ([`mechanism::Rig`]): scope as a lumped mass/inertia between the hand and the
//!   rollers; roller kinematics/statics ([`roller`]), Coulomb stick/slip at each roller with
//!   preload, DC motor electrics and friction ([`motor`]), encoders and force sensor
//!   ([`sensor`]). Stepped by `Rig::step(dt, volts, hand)`.
//! * Control ([`servo`], [`safety`], [`host`]): the paper's force → theoretical position →
//!   PID → voltage loop (free and elastic modes) and an impedance mode rendering a local linear
//!   model of the physics with passivity damping b > K·T/2 + |B|.
//! * Wire ([`protocol`], [`transport`], `PROTOCOL.md`): versioned little-endian frames with
//!   CRC-32 and sequence checks over UDP or SLIP-framed serial.
//! * Time grid ([`plant::Plant`]): the plant stepped in fixed internal steps with the hand
//!   evaluated at every one and one sensor sample per frame; the virtual rig and the `VesRig`
//!   co-simulation FMU both run it, so they compute the same thing.
//! * Without hardware: [`virtual_rig::run_virtual_rig`] serves the plant behind the protocol
//!   with a scripted hand ([`script`]); [`fig8`] reproduces the paper's Fig. 8 in-process.
//! * Bridge process ([`bridge::run_bridge`], behind `ves bridge`): the 1 kHz host loop over a
//!   transport with the physics on its own thread, live status, CSV recording, stop with
//!   torque ramp-down; real-time set-up in [`rt`] (SCHED_FIFO, mlockall, reported).
//! * The endoscope FMU as a [`HapticModel`]: `fmu::FmuHapticModel` (cargo feature `fmu`, on
//!   by default) loads `VesEndoscope.fmu` through the `fmi` crate's importer and builds the
//!   [`LocalModel`] from `fmi2GetDirectionalDerivative`; `fmu::FmuForceModel` runs it
//!   force-driven for the model mode.
//! * Co-simulation: `ssp::build_ssp` (feature `ssp`) writes `VesRigSystem.ssp` (VesEndoscope +
//!   VesRig + VesController); `lockstep::run_lockstep` runs the same system with the bridge's
//!   own parts (virtual rig, host controller, the FMU through the importer) under the same
//!   Jacobi timing, without a wall clock, for comparison.
//!
//! # The bridge loop in a few lines
//!
//! The same [`HostController`] drives hardware, the UDP virtual rig or, as here, a
//! [`VirtualRig`] in-process; only the bytes' path differs.
//!
//! ```
//! use ves_device_bridge::protocol::{encode_command, encode_status, Frame, FrameReceiver, FrameType};
//! use ves_device_bridge::{HostController, RigConfig, ServoMode, VirtualRig};
//!
//! let cfg = RigConfig::default();
//! let mut rig = VirtualRig::new(&cfg, Default::default())?; // scripted hand: at rest
//! let mut host = HostController::new(&cfg)?;
//! let mut rx = FrameReceiver::new(FrameType::Status);
//! host.set_mode(ServoMode::Free);
//! host.request_enable(true);
//! let dt = 1.0 / cfg.servo.rate_hz;
//! for k in 0..200 {
//!     let (_, status) = rig.tick(dt);                       // rig: sample, send status
//!     if let Ok(Frame::Status(st)) = rx.accept(&encode_status(&status)) {
//!         host.on_status(k as f64 * dt, &st);               // host: counts → SI, tare, filters
//!     }
//!     let cmd = host.cycle(k as f64 * dt);                  // servo → safety → volts
//!     rig.handle_bytes(&encode_command(&cmd));              // rig: validate, apply
//! }
//! assert!(host.started() && host.safety().fault().is_none());
//! # Ok::<(), ves_device_bridge::BridgeError>(())
//! ```
//!
//! All quantities are SI inside (m, rad, s, N, N·m, V, A); counts, microseconds and f32
//! volts exist only at the protocol edge. All parameters live in one TOML file
//! ([`config::RigConfig`], example `rig.toml`).

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod bridge;
pub mod config;
pub mod error;
pub mod fig8;
#[cfg(feature = "fmu")]
pub mod fmu;
pub mod host;
pub mod linear;
#[cfg(feature = "fmu")]
pub mod lockstep;
pub mod mechanism;
pub mod motor;
pub mod plant;
pub mod protocol;
pub mod roller;
pub mod rt;
pub mod safety;
pub mod script;
pub mod sensor;
pub mod servo;
#[cfg(feature = "ssp")]
pub mod ssp;
pub mod transport;
pub mod virtual_rig;

pub use bridge::{run_bridge, BridgeOptions, BridgeStats, CycleRecord, LiveStatus};
pub use config::RigConfig;
pub use error::{BridgeError, Result};
pub use host::HostController;
pub use mechanism::{HandInput, Rig, RigOutputs};
pub use roller::{Kinematics, ScopeRates, Wrench};
pub use safety::{Fault, SafetySupervisor};
pub use servo::{HapticModel, LocalModel, Servo, ServoMode, SpringWall};
pub use virtual_rig::{run_virtual_rig, VirtualRig, VirtualRigServer, VirtualRigStats};
