//! The rig plant on a fixed time grid: the stepping scheme shared by the virtual rig (one
//! [`Plant::do_step`] per status frame) and the `VesRig` co-simulation FMU (one per
//! communication step), so that both run the same computation on the same grid.

use crate::config::RigConfig;
use crate::error::Result;
use crate::mechanism::{HandInput, Rig, RigOutputs};
use crate::roller::Wrench;
use crate::script::HandScript;
use crate::sensor::{scope_load_to_sensor_wrench, Encoders, ForceSensor};

/// Where the hand's action comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HandSource {
    /// The hand script, evaluated at the end of every internal step.
    Script,
    /// The hand pose inputs (`u[2..4]`: depth m, roll rad), through the rig's hand coupling.
    Position,
    /// The hand wrench inputs (`u[4..6]`: N, N·m).
    Force,
}

use ves_fmi_export::grid::Grid;
/// The relative grid tolerance, shared with every FMU of the workspace (see
/// [`ves_fmi_export::grid`]).
pub use ves_fmi_export::grid::GRID_EPS;

/// What the FMU reports at a communication point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Outputs {
    /// Encoder counts (insertion, roll) at the end of the step.
    pub encoder_counts: [i64; 2],
    /// Raw force-sensor channels: one sample of the averaged load.
    pub force_raw: [i32; 6],
    /// Roller wrench on the scope averaged over the communication step.
    pub scope_wrench: Wrench,
    /// Scope insertion depth \[m\].
    pub depth_m: f64,
    /// Scope roll \[rad\].
    pub roll_rad: f64,
    /// Scope insertion speed \[m/s\].
    pub v_m_s: f64,
    /// Scope roll rate \[rad/s\].
    pub omega_rad_s: f64,
    /// What the hand exerts on the scope at the end of the step.
    pub hand_wrench: Wrench,
    /// Number of rollers slipping at the end of the step.
    pub slipping: i32,
    /// Motor currents \[A\] (linear, rotary).
    pub motor_current_a: [f64; 2],
    /// Motor speeds \[rad/s\].
    pub motor_speed_rad_s: [f64; 2],
    /// Voltages applied to the motors after clamping \[V\].
    pub applied_voltage_v: [f64; 2],
}

/// A Real output of the plant at a communication point: its name as a `VesRig` variable,
/// unit, description and value. [`REAL_OUTPUTS`] is the one list of them: the FMU's variable
/// table and the rig's linear model (`ves linearize --rig`) both read it.
#[derive(Debug, Clone, Copy)]
pub struct RealOutput {
    /// Variable name.
    pub name: &'static str,
    /// Unit (FMI unit name).
    pub unit: &'static str,
    /// Description.
    pub description: &'static str,
    /// Its value in the outputs of a communication step.
    pub get: fn(&Outputs) -> f64,
}

const fn out(
    name: &'static str,
    unit: &'static str,
    description: &'static str,
    get: fn(&Outputs) -> f64,
) -> RealOutput {
    RealOutput {
        name,
        unit,
        description,
        get,
    }
}

/// The plant's Real outputs, in the order of `VesRig`'s value references (20…33).
pub const REAL_OUTPUTS: [RealOutput; 14] = [
    out(
        "scope_force",
        "N",
        "Axial force the rollers apply to the scope, averaged over the communication step \
         (positive pushes in)",
        |o| o.scope_wrench.force_n,
    ),
    out(
        "scope_torque",
        "N.m",
        "Roll torque the rollers apply to the scope, averaged over the communication step",
        |o| o.scope_wrench.torque_nm,
    ),
    out(
        "scope_depth",
        "m",
        "True scope insertion depth (0 at the start)",
        |o| o.depth_m,
    ),
    out("scope_roll", "rad", "True scope roll angle", |o| o.roll_rad),
    out("scope_velocity", "m/s", "True scope insertion speed", |o| {
        o.v_m_s
    }),
    out("scope_roll_rate", "rad/s", "True scope roll rate", |o| {
        o.omega_rad_s
    }),
    out(
        "hand_applied_force",
        "N",
        "Axial force the hand exerts on the scope at the communication point",
        |o| o.hand_wrench.force_n,
    ),
    out(
        "hand_applied_torque",
        "N.m",
        "Torque the hand exerts on the scope at the communication point",
        |o| o.hand_wrench.torque_nm,
    ),
    out(
        "motor_current[1]",
        "A",
        "Current of the linear (insertion) unit motor",
        |o| o.motor_current_a[0],
    ),
    out(
        "motor_current[2]",
        "A",
        "Current of the rotary (roll) unit motor",
        |o| o.motor_current_a[1],
    ),
    out(
        "motor_speed[1]",
        "rad/s",
        "Shaft speed of the linear (insertion) unit motor",
        |o| o.motor_speed_rad_s[0],
    ),
    out(
        "motor_speed[2]",
        "rad/s",
        "Shaft speed of the rotary (roll) unit motor",
        |o| o.motor_speed_rad_s[1],
    ),
    out(
        "applied_voltage[1]",
        "V",
        "Voltage actually applied (after clamping) to the linear (insertion) unit motor",
        |o| o.applied_voltage_v[0],
    ),
    out(
        "applied_voltage[2]",
        "V",
        "Voltage actually applied (after clamping) to the rotary (roll) unit motor",
        |o| o.applied_voltage_v[1],
    ),
];

/// The plant with its communication-step scheme (`u` = the held inputs in the order motor
/// voltages `[0..2]`, hand pose `[2..4]`, hand wrench `[4..6]`):
///
/// * internal steps on the [`Grid`] `t_start + k·h` (h = `internal_step`), the last one of a
///   communication step shortened to land on the communication point (a communication point
///   within `GRID_EPS·h` of a grid point is that grid point); each internal step is one
///   [`Rig::step`] (which sub-steps further to `plant.max_step_s`);
/// * inputs held (zero-order hold) over the communication step; the scripted hand is
///   evaluated at the end of each internal step (as the virtual rig does per frame);
/// * in position mode the hand velocity seen by the grip damper is the difference quotient
///   of the `hand_position` inputs over the previous communication interval (0 on the first);
/// * `force_raw`: one force-sensor sample (own [`ForceSensor`] with the config's calibration,
///   offset and noise stream) of the roller wrench averaged (time-weighted) over the
///   communication step — what a status frame at the communication rate carries.
#[derive(Debug, Clone)]
pub struct Plant {
    /// The mechanism.
    pub rig: Rig,
    /// The force sensor sampled once per step (own noise stream).
    pub sensor: ForceSensor,
    /// The hand script ([`HandSource::Script`]).
    pub script: HandScript,
    /// Where the hand comes from.
    pub hand_source: HandSource,
    /// The internal-step grid (start, internal step h, grid points passed).
    pub grid: Grid,
    /// Plant time \[s\] (a grid point or a communication point).
    pub t: f64,
    /// Outputs of the last step.
    pub out: Outputs,
    prev_pos: Option<(f64, [f64; 2])>,
}

fn outputs_of(o: &RigOutputs, avg: Wrench, force_raw: [i32; 6]) -> Outputs {
    Outputs {
        encoder_counts: o.encoder_counts,
        force_raw,
        scope_wrench: avg,
        depth_m: o.scope.depth_m,
        roll_rad: o.scope.roll_rad,
        v_m_s: o.scope.v_m_s,
        omega_rad_s: o.scope.omega_rad_s,
        hand_wrench: o.hand_wrench,
        slipping: o.slipping.iter().filter(|s| **s).count() as i32,
        motor_current_a: o.motor_current_a,
        motor_speed_rad_s: o.motor_speed_rad_s,
        applied_voltage_v: o.motor_voltage_v,
    }
}

/// The configuration the plant's [`Rig`] runs with: `cfg` with `plant.max_step_s` raised by
/// the relative grid tolerance [`GRID_EPS`], so that an internal step that is a multiple of
/// the mechanism's sub-step up to rounding (0.25 ms computed as a difference of grid times)
/// is not split into one extra, vanishing sub-step.
pub fn plant_config(cfg: &RigConfig) -> RigConfig {
    let mut c = cfg.clone();
    c.plant.max_step_s *= 1.0 + GRID_EPS;
    c
}

impl Plant {
    /// A plant at rest at `t_start`.
    pub fn new(
        cfg: &RigConfig,
        script: HandScript,
        hand_source: HandSource,
        h: f64,
        t_start: f64,
    ) -> Result<Self> {
        let rig = Rig::new(&plant_config(cfg))?;
        let sensor = ForceSensor::new(&cfg.force_sensor);
        // Outputs at the start time: at rest, the sensor reading of zero load (taken on a
        // copy, so the noise stream of the run is that of a rig switched on at t_start).
        let force_raw = sensor.clone().measure(&scope_load_to_sensor_wrench(
            Wrench::default(),
            cfg.force_sensor.scope_axis_height_m,
        ));
        let s = rig.scope_state();
        let out = Outputs {
            encoder_counts: Encoders::new(&cfg.encoders, cfg.scope.radius_m())
                .counts(s.depth_m, s.roll_rad),
            force_raw,
            ..Outputs::default()
        };
        Ok(Self {
            rig,
            sensor,
            script,
            hand_source,
            grid: Grid::new(t_start, h),
            t: t_start,
            out,
            prev_pos: None,
        })
    }

    /// The hand during an internal step ending at `t_end`, from the held inputs.
    fn hand(&self, t_end: f64, u: &[f64; 6], v_hand: [f64; 2]) -> HandInput {
        match self.hand_source {
            HandSource::Position => HandInput::Position {
                depth_m: u[2],
                roll_rad: u[3],
                v_m_s: v_hand[0],
                omega_rad_s: v_hand[1],
            },
            HandSource::Force => HandInput::Force {
                force_n: u[4],
                torque_nm: u[5],
            },
            HandSource::Script => self.script.input_at(t_end),
        }
    }

    /// Advance from `t` (= the plant time) to `t + h_comm` with inputs `u` (vr order 0..5).
    /// Returns the last internal step's [`RigOutputs`] with `force_raw` replaced by the
    /// plant's sensor sample of the averaged load ([`Plant::out`] has the same), or `None`
    /// when the step was too short to take (within `GRID_EPS·h` of the plant time).
    pub fn do_step(&mut self, t: f64, h_comm: f64, u: &[f64; 6]) -> Option<RigOutputs> {
        let t_end = t + h_comm;
        let pos = [u[2], u[3]];
        let v_hand = match self.prev_pos {
            Some((tp, p)) if t > tp => [(pos[0] - p[0]) / (t - tp), (pos[1] - p[1]) / (t - tp)],
            _ => [0.0; 2],
        };
        self.prev_pos = Some((t, pos));
        let volts = [u[0], u[1]];
        let mut acc = Wrench::default();
        let mut acc_dt = 0.0;
        let mut last: Option<RigOutputs> = None;
        let mut grid = self.grid;
        let _ = grid.advance::<std::convert::Infallible>(self.t, t_end, |s| {
            let hand = self.hand(s.t1, u, v_hand);
            let o = self.rig.step(s.dt(), volts, hand);
            acc.force_n += o.roller_wrench.force_n * s.dt();
            acc.torque_nm += o.roller_wrench.torque_nm * s.dt();
            acc_dt += s.dt();
            self.t = s.t1;
            last = Some(o);
            Ok(())
        });
        self.grid = grid;
        let o = last?;
        let avg = Wrench {
            force_n: acc.force_n / acc_dt,
            torque_nm: acc.torque_nm / acc_dt,
        };
        let force_raw = self.sensor.measure(&scope_load_to_sensor_wrench(
            -avg,
            self.rig.config().force_sensor.scope_axis_height_m,
        ));
        self.out = outputs_of(&o, avg, force_raw);
        Some(RigOutputs { force_raw, ..o })
    }
}
