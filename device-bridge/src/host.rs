//! The host side of the bridge loop, transport-agnostic: status frame in, command frame out.
//!
//! [`HostController`] owns the conversion from counts to SI (encoder zero, sensor tare and
//! calibration, velocity and force filters), the [`Servo`], the [`SafetySupervisor`] and the
//! [`Actuation`]. The bridge process calls, per cycle:
//!
//! 1. [`HostController::on_status`] for every status frame the [`crate::protocol::FrameReceiver`]
//!    accepted,
//! 2. [`HostController::on_local_model`] whenever the physics (FMU) produced an update,
//! 3. [`HostController::cycle`] once per servo period, and sends the returned
//!    [`CommandFrame`] with [`crate::protocol::encode_command`].
//!
//! The start-up sequence runs by itself on the first frames: the first frame zeroes the
//! encoders, the next `safety.tare_samples` frames (motors off, hand off the scope) tare the
//! force sensor; only then can [`HostController::request_enable`] energise the motors.

use serde::{Deserialize, Serialize};

use crate::config::RigConfig;
use crate::error::Result;
use crate::protocol::{
    CommandFrame, StatusFrame, CMD_ENABLE_LINEAR, CMD_ENABLE_ROTARY, CMD_ESTOP, CMD_FAULT_RESET,
    STATUS_ESTOP_LATCHED, STATUS_FAULT_LATCHED,
};
use crate::roller::{ScopeRates, Wrench};
use crate::safety::{Fault, Filtered, SafetySupervisor, StartupPhase};
use crate::sensor::{Encoders, ForceCalibration};
use crate::servo::{
    Actuation, LocalModel, LowPass, Measurement, Servo, ServoMode, VelocityEstimator,
};

/// What one control cycle decided (for logging and tests).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct CycleReport {
    /// Host time of the cycle \[s\].
    pub now_s: f64,
    /// Servo output before safety \[N, N·m\].
    pub servo_wrench: Wrench,
    /// After clamping / ramping.
    pub filtered: Filtered,
    /// Voltages sent \[V\].
    pub voltages_v: [f64; 2],
    /// Latched fault.
    pub fault: Option<Fault>,
}

/// Host-side controller: measurement → servo → safety → volts.
#[derive(Debug, Clone)]
pub struct HostController {
    cfg: RigConfig,
    encoders: Encoders,
    calib: ForceCalibration,
    vel: [VelocityEstimator; 2],
    load_filter: [LowPass; 2],
    servo: Servo,
    actuation: Actuation,
    safety: SafetySupervisor,
    zero_counts: [i64; 2],
    meas: Option<Measurement>,
    enable_requested: bool,
    was_running: bool,
    reset_frames: u32,
    cmd_seq: u32,
    last_status_seq: u32,
    last_cycle_s: Option<f64>,
    report: CycleReport,
}

impl HostController {
    /// Controller for a validated rig configuration, in free mode, motors off.
    pub fn new(cfg: &RigConfig) -> Result<Self> {
        cfg.validate()?;
        let dt = 1.0 / cfg.servo.rate_hz;
        Ok(Self {
            encoders: Encoders::new(&cfg.encoders, cfg.scope.radius_m()),
            calib: ForceCalibration::new(&cfg.force_sensor),
            vel: [VelocityEstimator::new(cfg.servo.velocity_filter_hz, dt); 2],
            load_filter: [LowPass::new(cfg.servo.force_filter_hz, dt); 2],
            servo: Servo::new(cfg),
            actuation: Actuation::new(cfg),
            safety: SafetySupervisor::new(&cfg.safety),
            zero_counts: [0; 2],
            meas: None,
            enable_requested: false,
            was_running: false,
            reset_frames: 0,
            cmd_seq: 0,
            last_status_seq: 0,
            last_cycle_s: None,
            report: CycleReport::default(),
            cfg: cfg.clone(),
        })
    }

    /// Latest measurement in SI.
    pub fn measurement(&self) -> Option<&Measurement> {
        self.meas.as_ref()
    }

    /// The servo (mode, theoretical position, impedance damping).
    pub fn servo(&self) -> &Servo {
        &self.servo
    }

    /// The safety supervisor (fault, log, start-up phase).
    pub fn safety(&self) -> &SafetySupervisor {
        &self.safety
    }

    /// Mutable access to the supervisor (e.g. to trip a fault from outside).
    pub fn safety_mut(&mut self) -> &mut SafetySupervisor {
        &mut self.safety
    }

    /// The force calibration with its tared offset.
    pub fn calibration(&self) -> &ForceCalibration {
        &self.calib
    }

    /// The last cycle's decisions.
    pub fn last_report(&self) -> &CycleReport {
        &self.report
    }

    /// Whether start-up (zero + tare) is done.
    pub fn started(&self) -> bool {
        self.safety.startup_phase() == StartupPhase::Done
    }

    /// Ask for the motors to be energised (effective once start-up is done and no fault).
    pub fn request_enable(&mut self, on: bool) {
        self.enable_requested = on;
    }

    /// Change servo mode; impedance and model mode arm the physics watchdog.
    pub fn set_mode(&mut self, mode: ServoMode) {
        self.safety
            .set_physics_required(matches!(mode, ServoMode::Impedance | ServoMode::Model));
        self.servo.set_mode(mode);
    }

    /// Emergency stop (latches until [`Self::reset_faults`]).
    pub fn emergency_stop(&mut self, now_s: f64) {
        self.safety.emergency_stop(now_s);
    }

    /// Clear latched faults (host and, via the next frames, firmware). Refused while the cause
    /// persists.
    pub fn reset_faults(&mut self, now_s: f64) -> Result<()> {
        self.safety.reset(now_s, self.meas.as_ref())?;
        self.reset_frames = 10;
        self.servo.resync();
        Ok(())
    }

    /// Process one accepted status frame received at host time `now_s`.
    pub fn on_status(&mut self, now_s: f64, st: &StatusFrame) {
        self.safety.on_rig_frame(now_s);
        self.last_status_seq = st.seq;
        if st.flags & (STATUS_FAULT_LATCHED | STATUS_ESTOP_LATCHED) != 0 && self.reset_frames == 0 {
            self.safety.trip(
                now_s,
                Fault::RigReported {
                    code: st.fault_code,
                },
            );
        }
        self.reset_frames = self.reset_frames.saturating_sub(1);
        match self.safety.startup_phase() {
            StartupPhase::ZeroEncoders => {
                self.zero_counts = st.encoder_counts;
                self.calib.begin_tare();
                self.safety
                    .set_startup_phase(StartupPhase::TareSensor { collected: 0 });
            }
            StartupPhase::TareSensor { .. } => {
                let n = self.calib.add_tare_sample(&st.force_raw);
                if n >= self.cfg.safety.tare_samples {
                    self.calib.finish_tare();
                    for f in &mut self.load_filter {
                        f.reset();
                    }
                    self.safety.set_startup_phase(StartupPhase::Done);
                } else {
                    self.safety
                        .set_startup_phase(StartupPhase::TareSensor { collected: n });
                }
            }
            StartupPhase::Done => {}
        }
        let t = st.timestamp_us as f64 * 1e-6;
        let (x, th) = self.encoders.position(st.encoder_counts, self.zero_counts);
        let load = self.calib.scope_load(&st.force_raw);
        self.meas = Some(Measurement {
            t_s: t,
            depth_m: x,
            roll_rad: th,
            v_m_s: self.vel[0].update(t, x),
            omega_rad_s: self.vel[1].update(t, th),
            load: Wrench {
                force_n: self.load_filter[0].update(load.force_n),
                torque_nm: self.load_filter[1].update(load.torque_nm),
            },
        });
    }

    /// Feed a physics update.
    pub fn on_local_model(&mut self, m: LocalModel) {
        self.safety.on_physics(m.t_s);
        self.servo.set_local_model(m);
    }

    /// Feed the force-driven model's pose (model mode, [`ServoMode::Model`]): depth \[m\] and
    /// roll \[rad\] at model time `t_s` (same clock as `now_s`); counts as a physics update
    /// for the watchdog.
    pub fn on_model_position(&mut self, t_s: f64, depth_m: f64, roll_rad: f64) {
        self.safety.on_physics(t_s);
        self.servo.set_model_position(t_s, depth_m, roll_rad);
    }

    /// Run one control cycle at host time `now_s`; returns the command to send.
    pub fn cycle(&mut self, now_s: f64) -> CommandFrame {
        let dt = match self.last_cycle_s {
            Some(t0) if now_s > t0 => (now_s - t0).min(0.1),
            _ => 1.0 / self.cfg.servo.rate_hz,
        };
        self.last_cycle_s = Some(now_s);
        let fault = self.safety.supervise(now_s, self.meas.as_ref());
        let may_run = fault.is_none() && self.started() && self.enable_requested;
        if may_run && !self.was_running {
            self.servo.resync();
        }
        self.was_running = may_run;
        let servo_wrench = match (&self.meas, may_run) {
            (Some(m), true) => self.servo.update(m, dt),
            _ => Wrench::default(),
        };
        let filtered = if may_run || fault.is_some() || !self.started() {
            self.safety.filter(dt, servo_wrench)
        } else {
            // Started, healthy, enable not requested: ramp down like a fault would.
            let mut f = self.safety.filter(dt, Wrench::default());
            f.enable = false;
            f
        };
        let rates = self
            .meas
            .map(|m| ScopeRates {
                v_m_s: m.v_m_s,
                omega_rad_s: m.omega_rad_s,
            })
            .unwrap_or_default();
        let voltages = if filtered.enable {
            self.actuation.voltages(filtered.wrench, rates)
        } else {
            [0.0; 2]
        };
        let mut flags = 0;
        if filtered.enable {
            flags |= CMD_ENABLE_LINEAR | CMD_ENABLE_ROTARY;
        }
        if matches!(self.safety.fault(), Some(Fault::EmergencyStop)) {
            flags |= CMD_ESTOP;
        }
        if self.reset_frames > 0 {
            flags |= CMD_FAULT_RESET;
        }
        self.cmd_seq = self.cmd_seq.wrapping_add(1);
        self.report = CycleReport {
            now_s,
            servo_wrench,
            filtered,
            voltages_v: voltages,
            fault: self.safety.fault(),
        };
        CommandFrame {
            seq: self.cmd_seq,
            timestamp_us: (now_s * 1e6).round() as u64,
            motor_voltage_v: [voltages[0] as f32, voltages[1] as f32],
            flags,
            last_status_seq: self.last_status_seq,
        }
    }
}
