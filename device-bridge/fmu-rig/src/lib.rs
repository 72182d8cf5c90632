//! # ves-rig-fmu: the `VesRig` FMI 2.0 co-simulation FMU
//!
//! The VES-II roller rig mechanism ([`ves_device_bridge::Rig`]: scope between the hand and
//! four friction rollers, two differentials, two DC motors, encoders, six-axis force sensor)
//! as a **plant** for co-simulation: motor voltages and the trainee's hand in, encoder counts,
//! raw force-sensor channels and the wrench on the scope out. Pair it with `VesController`
//! (`ves-controller-fmu`, or your own controller FMU) and `VesEndoscope`.
//!
//! **Co-simulation only** (no model exchange: the mechanism's stick/slip friction is solved
//! per step as a small LCP, which has no smooth right-hand side to integrate).
//!
//! ## Variables
//! One table ([`vars::table`]) drives modelDescription.xml, the GUID and
//! documentation/index.html:
//!
//! * parameters `hand_mode` (Integer: 0 = scripted hand from `hand_script` (default), 1 =
//!   `hand_position` inputs, 2 = `hand_force` inputs), `hand_script` (String: "" = the embedded
//!   `device-bridge/hand.toml`, else a file in the FMU's `resources/` or an absolute path),
//!   `rig_config` (String, "" = the embedded `device-bridge/rig.toml`, same resolution),
//!   `internal_step` (s, default 0.25 ms = the mechanism's own sub-step);
//! * inputs (Real) `motor_voltage[1]` (linear unit, V), `motor_voltage[2]` (rotary unit, V),
//!   `hand_position[1]` (m), `hand_position[2]` (rad), `hand_force[1]` (N),
//!   `hand_force[2]` (N.m);
//! * outputs `encoder_counts[1..2]` (Integer, insertion/roll), `force_raw[1..6]` (Integer raw
//!   sensor channels Fx Fy Fz Mx My Mz, untared, as in the rig's status frame),
//!   `scope_force`, `scope_torque` (the wrench the rollers apply to the scope),
//!   `scope_depth`, `scope_roll`, `scope_velocity`, `scope_roll_rate` (true plant values),
//!   `hand_applied_force`, `hand_applied_torque`, `slipping_rollers` (Integer),
//!   `motor_current[1..2]`, `motor_speed[1..2]`, `applied_voltage[1..2]`.
//!
//! Outputs have no direct feedthrough (`dependencies=""`): inputs act over the next step.
//!
//! ## Stepping
//! See [`model::Plant`]: internal steps of `internal_step` on the grid `t_start + k·h`, the
//! last one shortened to land on the communication point; inputs held (zero-order hold); the
//! scripted hand evaluated at the end of every internal step; `force_raw` is one sensor sample
//! of the roller load averaged over the communication step. The scheme is deterministic (the
//! sensor noise is a seeded stream), so an in-process `Rig` stepped the same way gives the
//! same outputs bit for bit (tested).
//!
//! ## FMU state
//! `fmi2GetFMUstate`/`fmi2SetFMUstate` are supported (in-memory copies); serialization is not
//! (`canSerializeFMUstate = false`).
//!
//! ## Building
//! The `fmi2*` symbols are emitted only with the cargo feature `export` (so the rlib can be
//! linked next to the other FMU crates, e.g. into `ves`); [`package::cargo_build`] passes it
//! and [`package::build_fmu`] writes the `.fmu`. `ves fmu build --model rig` does both.
// `deny`, not `forbid`: the `export_fmi2!` expansion (fmi-export's FFI shims) carries its own
// `allow(unsafe_code)`; this crate itself has no `unsafe`.
#![deny(unsafe_code)]

pub mod model;
pub mod package;
pub mod vars;

pub use model::VesRigModel;

#[cfg(feature = "export")]
ves_fmi_export::export_fmi2!(VesRigModel);
