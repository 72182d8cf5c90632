//! Safety supervision on the host: limits, watchdogs, emergency stop, start-up and reset.
//!
//! Every cycle the bridge calls, in order: [`SafetySupervisor::on_rig_frame`] for each valid
//! rig frame, [`SafetySupervisor::on_physics`] for each physics update, then
//! [`SafetySupervisor::supervise`] with the current time and measurement, and finally
//! [`SafetySupervisor::filter`] on the servo's wrench command. A detected fault **latches**:
//! the command ramps linearly to zero over `fault_ramp_s` (with the defaults: zero by the next
//! cycle), the motors are disabled once it is zero, and only [`SafetySupervisor::reset`] —
//! accepted only when the cause is gone — clears it. An emergency stop latches the same way.
//! Every fault is recorded with its time in [`SafetySupervisor::fault_log`].

use serde::{Deserialize, Serialize};

use crate::config::SafetyConfig;
use crate::error::{BridgeError, Result};
use crate::roller::Wrench;
use crate::servo::Measurement;

/// Why the rig was stopped.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Fault {
    /// No valid rig status frame for `age_s` (limit `limit_s`).
    RigFrameTimeout {
        /// Age of the last valid frame \[s\].
        age_s: f64,
        /// Configured limit \[s\].
        limit_s: f64,
    },
    /// The physics model has not delivered an update for `age_s` (impedance mode only).
    PhysicsStale {
        /// Age of the last local model \[s\].
        age_s: f64,
        /// Configured limit \[s\].
        limit_s: f64,
    },
    /// Scope insertion speed over the limit.
    OverSpeed {
        /// Measured speed \[m/s\].
        v_m_s: f64,
        /// Limit \[m/s\].
        limit_m_s: f64,
    },
    /// Scope roll rate over the limit.
    OverRollRate {
        /// Measured roll rate \[rad/s\].
        omega_rad_s: f64,
        /// Limit \[rad/s\].
        limit_rad_s: f64,
    },
    /// Operator or rig emergency stop.
    EmergencyStop,
    /// The rig firmware reported a latched fault with this code (see PROTOCOL.md).
    RigReported {
        /// Firmware fault code.
        code: u16,
    },
    /// The servo produced a non-finite command.
    NonFiniteCommand,
    /// Enabling was requested before the start-up sequence completed.
    StartupIncomplete,
}

impl std::fmt::Display for Fault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Fault::RigFrameTimeout { age_s, limit_s } => write!(
                f,
                "rig watchdog: no valid status frame for {:.1} ms (limit {:.1} ms)",
                age_s * 1e3,
                limit_s * 1e3
            ),
            Fault::PhysicsStale { age_s, limit_s } => write!(
                f,
                "physics watchdog: no model update for {:.1} ms (limit {:.1} ms)",
                age_s * 1e3,
                limit_s * 1e3
            ),
            Fault::OverSpeed { v_m_s, limit_m_s } => {
                write!(
                    f,
                    "insertion speed {v_m_s:.3} m/s exceeds limit {limit_m_s:.3} m/s"
                )
            }
            Fault::OverRollRate {
                omega_rad_s,
                limit_rad_s,
            } => {
                write!(
                    f,
                    "roll rate {omega_rad_s:.2} rad/s exceeds limit {limit_rad_s:.2} rad/s"
                )
            }
            Fault::EmergencyStop => write!(f, "emergency stop"),
            Fault::RigReported { code } => write!(f, "rig firmware fault code {code}"),
            Fault::NonFiniteCommand => write!(f, "servo produced a non-finite command"),
            Fault::StartupIncomplete => write!(
                f,
                "start-up sequence (encoder zero, sensor tare) not completed"
            ),
        }
    }
}

/// Start-up progress.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum StartupPhase {
    /// Waiting for the first rig frame to zero the encoders.
    ZeroEncoders,
    /// Averaging unloaded force-sensor samples (`collected` so far).
    TareSensor {
        /// Samples collected.
        collected: u32,
    },
    /// Start-up complete: the motors may be enabled.
    Done,
}

/// Result of filtering one command.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Filtered {
    /// The wrench to actuate \[N, N·m\].
    pub wrench: Wrench,
    /// True if the motors may be energised this cycle.
    pub enable: bool,
    /// The force limit clipped the command.
    pub force_clamped: bool,
    /// The torque limit clipped the command.
    pub torque_clamped: bool,
}

/// The host-side safety supervisor.
#[derive(Debug, Clone, PartialEq)]
pub struct SafetySupervisor {
    cfg: SafetyConfig,
    last_rig_frame_s: Option<f64>,
    last_physics_s: Option<f64>,
    physics_required: bool,
    latched: Option<Fault>,
    estop: bool,
    scale: f64,
    last_out: Wrench,
    phase: StartupPhase,
    log: Vec<(f64, Fault)>,
}

impl SafetySupervisor {
    /// Supervisor in the start-up phase.
    pub fn new(cfg: &SafetyConfig) -> Self {
        Self {
            cfg: cfg.clone(),
            last_rig_frame_s: None,
            last_physics_s: None,
            physics_required: false,
            latched: None,
            estop: false,
            scale: 0.0,
            last_out: Wrench::default(),
            phase: StartupPhase::ZeroEncoders,
            log: Vec::new(),
        }
    }

    /// Limits in use.
    pub fn config(&self) -> &SafetyConfig {
        &self.cfg
    }

    /// A valid rig frame arrived at host time `now_s`.
    pub fn on_rig_frame(&mut self, now_s: f64) {
        self.last_rig_frame_s = Some(now_s);
    }

    /// A physics update (local model) stamped `t_s` arrived.
    pub fn on_physics(&mut self, t_s: f64) {
        self.last_physics_s = Some(t_s);
    }

    /// Whether the physics watchdog is required (true in impedance mode); it arms itself at the
    /// first local model received after this call.
    pub fn set_physics_required(&mut self, required: bool) {
        if required && !self.physics_required {
            self.last_physics_s = None;
        }
        self.physics_required = required;
    }

    /// Start-up phase.
    pub fn startup_phase(&self) -> StartupPhase {
        self.phase
    }

    /// Advance the start-up state machine (called by the bridge as it zeroes and tares).
    pub fn set_startup_phase(&mut self, p: StartupPhase) {
        self.phase = p;
    }

    /// The latched fault, if any.
    pub fn fault(&self) -> Option<Fault> {
        self.latched
    }

    /// Every fault ever latched, with its host time \[s\].
    pub fn fault_log(&self) -> &[(f64, Fault)] {
        &self.log
    }

    /// Latch `fault` now (first fault wins; later ones are still logged).
    pub fn trip(&mut self, now_s: f64, fault: Fault) {
        self.log.push((now_s, fault));
        if self.latched.is_none() {
            self.latched = Some(fault);
        }
    }

    /// Emergency stop: latches until [`Self::reset`].
    pub fn emergency_stop(&mut self, now_s: f64) {
        self.estop = true;
        self.trip(now_s, Fault::EmergencyStop);
    }

    /// Check watchdogs and limits at host time `now_s`; returns the latched fault, if any.
    pub fn supervise(&mut self, now_s: f64, meas: Option<&Measurement>) -> Option<Fault> {
        if let Some(f) = self.active_cause(now_s, meas) {
            if self.latched.is_none() {
                self.trip(now_s, f);
            }
        }
        self.latched
    }

    /// A condition that would trip now, ignoring the latch.
    fn active_cause(&self, now_s: f64, meas: Option<&Measurement>) -> Option<Fault> {
        if self.estop {
            return Some(Fault::EmergencyStop);
        }
        if self.phase != StartupPhase::ZeroEncoders {
            let age = self.last_rig_frame_s.map_or(f64::INFINITY, |t| now_s - t);
            if age > self.cfg.rig_frame_timeout_s {
                return Some(Fault::RigFrameTimeout {
                    age_s: age,
                    limit_s: self.cfg.rig_frame_timeout_s,
                });
            }
        }
        // Armed by the first local model: before it the impedance renderer outputs zero.
        if let (true, Some(t)) = (self.physics_required, self.last_physics_s) {
            let age = now_s - t;
            if age > self.cfg.physics_timeout_s {
                return Some(Fault::PhysicsStale {
                    age_s: age,
                    limit_s: self.cfg.physics_timeout_s,
                });
            }
        }
        if let Some(m) = meas {
            if m.v_m_s.abs() > self.cfg.max_speed_m_s {
                return Some(Fault::OverSpeed {
                    v_m_s: m.v_m_s,
                    limit_m_s: self.cfg.max_speed_m_s,
                });
            }
            if m.omega_rad_s.abs() > self.cfg.max_roll_rate_rad_s {
                return Some(Fault::OverRollRate {
                    omega_rad_s: m.omega_rad_s,
                    limit_rad_s: self.cfg.max_roll_rate_rad_s,
                });
            }
        }
        None
    }

    /// Clear a latched fault. Refused (with the persisting cause) while the cause is still
    /// present, e.g. frames still missing; an emergency stop is released by this call.
    pub fn reset(&mut self, now_s: f64, meas: Option<&Measurement>) -> Result<()> {
        self.estop = false;
        if let Some(f) = self.active_cause(now_s, meas) {
            return Err(BridgeError::Fault(f));
        }
        self.latched = None;
        self.scale = 0.0;
        Ok(())
    }

    /// Clamp and, when faulted or not started, ramp the servo's command over a cycle of `dt_s`.
    pub fn filter(&mut self, dt_s: f64, cmd: Wrench) -> Filtered {
        let mut out = Filtered::default();
        let finite = cmd.force_n.is_finite() && cmd.torque_nm.is_finite();
        if !finite && self.latched.is_none() {
            let t = self.last_rig_frame_s.unwrap_or(0.0);
            self.trip(t, Fault::NonFiniteCommand);
        }
        let running = self.latched.is_none() && self.phase == StartupPhase::Done;
        if running {
            let fmax = self.cfg.max_force_n;
            let tmax = self.cfg.max_torque_nm;
            out.force_clamped = cmd.force_n.abs() > fmax;
            out.torque_clamped = cmd.torque_nm.abs() > tmax;
            // Soft start after enable/reset: ramp up over the same time as the fault ramp.
            self.scale = if self.cfg.fault_ramp_s > 0.0 {
                (self.scale + dt_s / self.cfg.fault_ramp_s).min(1.0)
            } else {
                1.0
            };
            out.wrench = Wrench {
                force_n: cmd.force_n.clamp(-fmax, fmax) * self.scale,
                torque_nm: cmd.torque_nm.clamp(-tmax, tmax) * self.scale,
            };
            out.enable = true;
        } else {
            // Ramp the last output down to zero.
            let step = if self.cfg.fault_ramp_s > 0.0 {
                dt_s / self.cfg.fault_ramp_s
            } else {
                1.0
            };
            self.scale = (self.scale - step).max(0.0);
            let k = if self.scale > 0.0 {
                self.scale / (self.scale + step)
            } else {
                0.0
            };
            out.wrench = Wrench {
                force_n: self.last_out.force_n * k,
                torque_nm: self.last_out.torque_nm * k,
            };
            out.enable = out.wrench.force_n != 0.0 || out.wrench.torque_nm != 0.0;
        }
        self.last_out = out.wrench;
        out
    }
}
