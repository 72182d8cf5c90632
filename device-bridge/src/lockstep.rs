//! The rig system run by the bridge's own parts in deterministic lockstep (no wall clock): the
//! same system `VesRigSystem.ssp` describes ([`crate::ssp`]), for comparison with fmpy.
//!
//! | SSP component | here |
//! |---|---|
//! | `Rig` (`VesRig.fmu`, scripted hand) | [`VirtualRig`] with the same [`RigConfig`] and [`HandScript`], fed command frames |
//! | `Controller` (`VesController.fmu`) | [`HostController`], fed status frames through the protocol's [`FrameReceiver`] |
//! | `Endoscope` (`VesEndoscope.fmu`) | the real FMU through the `fmi` importer, force-driven ([`FmuForceModel`]) |
//!
//! **Timing = fmpy 0.3.32's Jacobi master.** Every signal crosses one communication step late:
//! at step k (t = k·h) the rig applies the command the controller produced at step k−1, the
//! controller processes the status frame the rig produced at step k−1 and the endoscope
//! position of step k−1, and the endoscope is pushed with the load the controller measured at
//! step k−1 (0 until the controller's start-up tare is done). Before the first step every
//! connection carries 0 (fmpy initialises all connectors
//! to 0.0): the controller's first frame is all-zero counts at t = 0, the endoscope's first
//! thrust is 0 N and the controller's first model position is 0 m. The rig's first step runs
//! with the motors off (no command yet).
//!
//! Each [`LockstepRow`] holds the outputs *after* step k, at time `t_s` = (k+1)·h (fmpy labels
//! the same values with the step's start time k·h).

use std::io::Write as _;
use std::path::PathBuf;

use crate::config::RigConfig;
use crate::error::{BridgeError, Result};
use crate::fmu::{FmuForceModel, FmuOptions, ForceModelOutputs};
use crate::host::HostController;
use crate::protocol::{
    encode_command, encode_status, Frame, FrameReceiver, FrameType, StatusFrame,
};
use crate::safety::Fault;
use crate::script::HandScript;
use crate::servo::ServoMode;
use crate::virtual_rig::VirtualRig;

pub use crate::config::DEFAULT_RIG_TOML;
pub use crate::script::DEFAULT_HAND_TOML;

/// Options of [`run_lockstep`].
#[derive(Debug, Clone, PartialEq)]
pub struct LockstepOptions {
    /// Servo mode (model mode is the SSP's; free and elastic also run, the endoscope then just
    /// follows the measured load without acting back).
    pub mode: ServoMode,
    /// Simulated duration \[s\].
    pub duration_s: f64,
    /// Communication step \[s\] (None: the servo period 1/`servo.rate_hz`).
    pub step_s: Option<f64>,
    /// The endoscope FMU.
    pub fmu: PathBuf,
    /// How to instantiate it.
    pub fmu_options: FmuOptions,
    /// Write every step to this CSV file (header [`LockstepRow::CSV_HEADER`]).
    pub record: Option<PathBuf>,
}

/// The outputs of one communication step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LockstepRow {
    /// Step index k.
    pub k: u64,
    /// Time of these values, end of the step \[s\].
    pub t_s: f64,
    /// Rig: true scope depth (from the rig's start position) \[m\].
    pub scope_depth_m: f64,
    /// Rig: true scope roll \[rad\].
    pub scope_roll_rad: f64,
    /// Rig: true scope insertion speed \[m/s\].
    pub scope_velocity_m_s: f64,
    /// Rig: force of the rollers on the scope \[N\].
    pub roller_force_n: f64,
    /// Rig: force of the hand on the scope \[N\].
    pub hand_force_n: f64,
    /// Rig: number of slipping rollers.
    pub slipping_rollers: u32,
    /// Rig: encoder counts \[insertion, roll\].
    pub encoder_counts: [i64; 2],
    /// Controller: measured depth \[m\].
    pub depth_m: f64,
    /// Controller: measured roll \[rad\].
    pub roll_rad: f64,
    /// Controller: measured (filtered) thrust of the hand \[N\], 0 until the start-up tare is
    /// done; the endoscope's `thrust_force` one step later.
    pub thrust_n: f64,
    /// Controller: measured twist \[N·m\] (0 until tared).
    pub twist_nm: f64,
    /// Controller: motor voltages \[V\].
    pub volts: [f64; 2],
    /// Controller: motors enabled.
    pub enabled: bool,
    /// Controller: a fault is latched.
    pub fault: bool,
    /// Endoscope: `insertion_depth_actual` \[m\].
    pub endo_depth_m: f64,
    /// Endoscope: `roll_angle_actual` \[rad\].
    pub endo_roll_rad: f64,
    /// Endoscope: `handle_force` \[N\].
    pub endo_handle_force_n: f64,
}

impl LockstepRow {
    /// CSV header of [`LockstepRow::csv_row`].
    pub const CSV_HEADER: &'static str = "k,t_s,scope_depth_m,scope_roll_rad,scope_velocity_m_s,roller_force_n,hand_force_n,slipping_rollers,encoder_insertion,encoder_roll,depth_m,roll_rad,thrust_n,twist_nm,volts_linear,volts_rotary,enabled,fault,endo_depth_m,endo_roll_rad,endo_handle_force_n";

    /// One CSV line (no newline); floats in shortest round-trip form.
    pub fn csv_row(&self) -> String {
        format!(
            "{},{:?},{:?},{:?},{:?},{:?},{:?},{},{},{},{:?},{:?},{:?},{:?},{:?},{:?},{},{},{:?},{:?},{:?}",
            self.k,
            self.t_s,
            self.scope_depth_m,
            self.scope_roll_rad,
            self.scope_velocity_m_s,
            self.roller_force_n,
            self.hand_force_n,
            self.slipping_rollers,
            self.encoder_counts[0],
            self.encoder_counts[1],
            self.depth_m,
            self.roll_rad,
            self.thrust_n,
            self.twist_nm,
            self.volts[0],
            self.volts[1],
            u8::from(self.enabled),
            u8::from(self.fault),
            self.endo_depth_m,
            self.endo_roll_rad,
            self.endo_handle_force_n,
        )
    }
}

/// Summary of a lockstep run.
#[derive(Debug, Clone, PartialEq)]
pub struct LockstepSummary {
    /// Steps run.
    pub steps: u64,
    /// Communication step \[s\].
    pub step_s: f64,
    /// Every fault latched, with its time.
    pub faults: Vec<(f64, Fault)>,
    /// Endoscope depth at t = 0 (after initialisation) \[m\].
    pub endo_initial_depth_m: f64,
    /// The last row.
    pub last: LockstepRow,
}

/// Run the system for `opts.duration_s` (see the module docs). `on_row` is called after every
/// step.
pub fn run_lockstep(
    cfg: &RigConfig,
    hand: &HandScript,
    opts: &LockstepOptions,
    on_row: &mut dyn FnMut(&LockstepRow),
) -> Result<LockstepSummary> {
    if matches!(opts.mode, ServoMode::Impedance) {
        return Err(BridgeError::Model(
            "lockstep runs the force-driven endoscope: modes free, elastic and model \
             (impedance mode needs the motion-driven FMU of `ves bridge`)"
                .into(),
        ));
    }
    let h = opts.step_s.unwrap_or(1.0 / cfg.servo.rate_hz);
    if !(h.is_finite() && h > 0.0) {
        return Err(BridgeError::Model(format!(
            "lockstep step {h} s must be > 0"
        )));
    }
    if !(opts.duration_s.is_finite() && opts.duration_s >= 0.0) {
        return Err(BridgeError::Model(format!(
            "lockstep duration {} s must be >= 0",
            opts.duration_s
        )));
    }
    let mut rig = VirtualRig::new(cfg, hand.clone())?;
    let mut host = HostController::new(cfg)?;
    host.set_mode(opts.mode);
    host.request_enable(true);
    let mut endo = FmuForceModel::open(&opts.fmu, &opts.fmu_options)?;
    let endo_initial_depth_m = endo.outputs().depth_m;
    let mut rx = FrameReceiver::new(FrameType::Status);
    let mut csv = match &opts.record {
        Some(p) => {
            let f = std::fs::File::create(p).map_err(|e| {
                BridgeError::Io(std::io::Error::new(
                    e.kind(),
                    format!("cannot create {}: {e}", p.display()),
                ))
            })?;
            let mut w = std::io::BufWriter::new(f);
            writeln!(w, "{}", LockstepRow::CSV_HEADER)?;
            Some(w)
        }
        None => None,
    };

    // Connector values at the end of the previous step; 0 before the first (as fmpy).
    let mut status = StatusFrame::default();
    let mut command = None;
    let mut endo_out = ForceModelOutputs::default();
    let mut load = (0.0, 0.0);

    let n = (opts.duration_s / h).round() as u64;
    let mut last = LockstepRow::default();
    for k in 0..n {
        let t = k as f64 * h;
        // ---- Rig: apply the previous command, advance by h.
        if let Some(c) = &command {
            if !rig.handle_bytes(&encode_command(c)) {
                return Err(BridgeError::Model(format!(
                    "lockstep step {k}: the virtual rig rejected command frame {}",
                    c.seq
                )));
            }
        }
        let (out, st) = rig.tick(h);
        // ---- Controller: the previous status frame (all zero before the first step, as
        // fmpy's connectors) and endoscope position. Only that all-zero frame may be refused.
        match rx.accept(&encode_status(&status)) {
            Ok(Frame::Status(s)) => host.on_status(t, &s),
            Ok(_) => {
                return Err(BridgeError::Model(format!(
                    "lockstep step {k}: a status receiver returned another frame type"
                )))
            }
            Err(r) if k > 0 => return Err(BridgeError::Frame(r)),
            Err(_) => {}
        }
        host.on_model_position(t, endo_out.depth_m, endo_out.roll_rad);
        let cmd = host.cycle(t);
        let rep = *host.last_report();
        let meas = host.measurement().copied().unwrap_or_default();
        // The measured load drives the model only once the sensor is tared (as the
        // controller FMU's `thrust_force` output).
        let (thrust, twist) = if host.started() {
            (meas.load.force_n, meas.load.torque_nm)
        } else {
            (0.0, 0.0)
        };
        // ---- Endoscope: the previous measured load.
        let e = endo.step(load.0, load.1, h)?;

        // ---- Connections (outputs of this step become the next step's inputs).
        status = st;
        command = Some(cmd);
        endo_out = e;
        load = (thrust, twist);

        last = LockstepRow {
            k,
            t_s: t + h,
            scope_depth_m: out.scope.depth_m,
            scope_roll_rad: out.scope.roll_rad,
            scope_velocity_m_s: out.scope.v_m_s,
            roller_force_n: out.roller_wrench.force_n,
            hand_force_n: out.hand_wrench.force_n,
            slipping_rollers: out.slipping.iter().filter(|s| **s).count() as u32,
            encoder_counts: out.encoder_counts,
            depth_m: meas.depth_m,
            roll_rad: meas.roll_rad,
            thrust_n: thrust,
            twist_nm: twist,
            volts: rep.voltages_v,
            enabled: rep.filtered.enable,
            fault: rep.fault.is_some(),
            endo_depth_m: e.depth_m,
            endo_roll_rad: e.roll_rad,
            endo_handle_force_n: e.handle_force_n,
        };
        on_row(&last);
        if let Some(w) = &mut csv {
            writeln!(w, "{}", last.csv_row())?;
        }
    }
    if let Some(mut w) = csv {
        w.flush()?;
    }
    Ok(LockstepSummary {
        steps: n,
        step_s: h,
        faults: host.safety().fault_log().to_vec(),
        endo_initial_depth_m,
        last,
    })
}
