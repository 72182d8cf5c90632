//! # ves-controller-fmu: the `VesController` FMI 2.0 co-simulation FMU
//!
//! The host side of the VES-II rig ([`ves_device_bridge::HostController`]: encoder zeroing and
//! force-sensor tare at start-up, safety limits and watchdogs, the servo of
//! [`ves_device_bridge::servo`], wrench → motor volts) as a controller FMU, so that a
//! co-simulation can wire `VesRig` + `VesController` + `VesEndoscope`, or swap in a
//! controller of one's own with the same variables. **Co-simulation only.**
//!
//! ## Variables
//! One table ([`vars::table`]) drives modelDescription.xml, the GUID and
//! documentation/index.html:
//!
//! * parameters `mode` (Integer: 1 free, 2 elastic, 3 impedance, 4 model — default),
//!   `rig_config` (String: "" = the embedded `device-bridge/rig.toml`, else a file in the
//!   FMU's `resources/` or an absolute path), `elastic_stiffness` (N/m),
//!   `elastic_contact_depth` (m), `servo_period` (s, default 1/`servo.rate_hz`),
//!   `depth_offset` (m, added to the `insertion_depth` output);
//! * inputs `encoder_counts[1..2]`, `force_raw[1..6]` (Integer, from `VesRig` or a real
//!   rig's status frame), `model_force`, `model_torque`, `model_dF_ddepth` (impedance mode:
//!   the motion-driven endoscope's `handle_force`, `handle_torque` and optionally its local
//!   stiffness), `model_depth`, `model_roll` (model mode: the force-driven endoscope's
//!   `insertion_depth_actual`, `roll_angle_actual`);
//! * outputs `motor_voltage[1..2]` (V), `insertion_depth` (m), `roll_angle` (rad) (measured,
//!   from the encoders), `thrust_force` (N), `twist_torque` (N.m) (measured hand load from
//!   the tared force sensor), `fault` (Integer, codes in [`vars::fault`]), `enabled`
//!   (Boolean), plus `theoretical_depth`/`theoretical_roll` and `command_force`/
//!   `command_torque` for inspection.
//!
//! Non-finite Real inputs are refused by the export layer with `fmi2Error` and a log message
//! naming the variable; implausible measurements (an encoder jump faster than the safety
//! speed limit, …) latch a safety fault: `fault` ≠ 0, the command ramps to zero, `enabled`
//! false.
//!
//! ## Timing
//! See [`model::Controller`]: one servo cycle at every `t_start + k·servo_period` inside the
//! communication step, inputs held; outputs at t + h are those of the last cycle (so with
//! h = servo_period the volts computed from the measurement at t reach the rig over
//! [t + h, t + 2h], one period of computation delay as on the real bridge).
//!
//! ## Model mode
//! The default: the paper's §4.1 loop with the full VES model. The measured load
//! (`thrust_force`/`twist_torque`) drives the force-driven endoscope outside the controller,
//! whose pose (`model_depth`/`model_roll`), offset so it equals the measured pose when the
//! motors enable, is the theoretical position of the PID loop
//! ([`ves_device_bridge::ServoMode::Model`]).
//!
//! ## Building
//! The `fmi2*` symbols are emitted only with the cargo feature `export`; [`package`] builds
//! with it and writes the `.fmu`; `ves fmu build --model controller` does both.
// `deny`, not `forbid`: the `export_fmi2!` expansion (fmi-export's FFI shims) carries its own
// `allow(unsafe_code)`; this crate itself has no `unsafe`.
#![deny(unsafe_code)]

pub mod model;
pub mod package;
pub mod vars;

pub use model::VesControllerModel;

#[cfg(feature = "export")]
ves_fmi_export::export_fmi2!(VesControllerModel);
