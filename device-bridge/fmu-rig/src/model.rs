//! [`VesRigModel`]: the [`FmuModel`] wrapping [`ves_device_bridge::Rig`] and the stepping
//! scheme ([`Plant`]) that the tests replicate with an in-process `Rig`.

use std::path::PathBuf;

use ves_device_bridge::mechanism::{HandInput, Rig, RigOutputs};
use ves_device_bridge::roller::Wrench;
use ves_device_bridge::script::HandScript;
use ves_device_bridge::sensor::{scope_load_to_sensor_wrench, ForceSensor};
use ves_device_bridge::RigConfig;
use ves_fmi_export::package::resource_text;
use ves_fmi_export::{
    Capabilities, Category, FmuModel, InstantiateContext, Logger, ModelError, StepResult, VarSpec,
};

use crate::vars::{self, hand_mode, vr};

/// Relative tolerance for "this internal step lands on the communication point".
pub const GRID_EPS: f64 = 1e-9;

/// What the FMU reports at a communication point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Outputs {
    pub encoder_counts: [i64; 2],
    pub force_raw: [i32; 6],
    /// Roller wrench on the scope averaged over the communication step.
    pub scope_wrench: Wrench,
    pub depth_m: f64,
    pub roll_rad: f64,
    pub v_m_s: f64,
    pub omega_rad_s: f64,
    pub hand_wrench: Wrench,
    pub slipping: i32,
    pub motor_current_a: [f64; 2],
    pub motor_speed_rad_s: [f64; 2],
    pub applied_voltage_v: [f64; 2],
}

/// The plant with its communication-step scheme:
///
/// * internal steps on the grid `t_start + k·h` (h = `internal_step`), the last one of a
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
    pub rig: Rig,
    pub sensor: ForceSensor,
    pub script: HandScript,
    pub hand_mode: i32,
    pub h: f64,
    pub t_start: f64,
    pub t: f64,
    pub k: u64,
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
        hand_mode: i32,
        h: f64,
        t_start: f64,
    ) -> Result<Self, String> {
        let rig = Rig::new(&plant_config(cfg)).map_err(|e| format!("rig_config: {e}"))?;
        let sensor = ForceSensor::new(&cfg.force_sensor);
        // Outputs at the start time: at rest, the sensor reading of zero load (taken on a
        // copy, so the noise stream of the run is that of a rig switched on at t_start).
        let force_raw = sensor.clone().measure(&scope_load_to_sensor_wrench(
            Wrench::default(),
            cfg.force_sensor.scope_axis_height_m,
        ));
        let s = rig.scope_state();
        let out = Outputs {
            encoder_counts: ves_device_bridge::sensor::Encoders::new(
                &cfg.encoders,
                cfg.scope.radius_m(),
            )
            .counts(s.depth_m, s.roll_rad),
            force_raw,
            ..Outputs::default()
        };
        Ok(Self {
            rig,
            sensor,
            script,
            hand_mode,
            h,
            t_start,
            t: t_start,
            k: 0,
            out,
            prev_pos: None,
        })
    }

    /// The hand during an internal step ending at `t_end`, from the held inputs.
    fn hand(&self, t_end: f64, u: &[f64; 6], v_hand: [f64; 2]) -> HandInput {
        match self.hand_mode {
            hand_mode::POSITION => HandInput::Position {
                depth_m: u[2],
                roll_rad: u[3],
                v_m_s: v_hand[0],
                omega_rad_s: v_hand[1],
            },
            hand_mode::FORCE => HandInput::Force {
                force_n: u[4],
                torque_nm: u[5],
            },
            _ => self.script.input_at(t_end),
        }
    }

    /// Advance from `t` (= the plant time) to `t + h_comm` with inputs `u` (vr order 0..5).
    pub fn do_step(&mut self, t: f64, h_comm: f64, u: &[f64; 6]) {
        let t_end = t + h_comm;
        let tol = GRID_EPS * self.h;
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
        loop {
            let grid = self.t_start + (self.k + 1) as f64 * self.h;
            let (target, on_grid) = if grid <= t_end + tol {
                (grid, true)
            } else {
                (t_end, false)
            };
            let dt = target - self.t;
            if dt <= tol {
                if on_grid {
                    self.k += 1;
                    continue;
                }
                break;
            }
            let hand = self.hand(target, u, v_hand);
            let o = self.rig.step(dt, volts, hand);
            acc.force_n += o.roller_wrench.force_n * dt;
            acc.torque_nm += o.roller_wrench.torque_nm * dt;
            acc_dt += dt;
            self.t = target;
            if on_grid {
                self.k += 1;
            }
            last = Some(o);
            if !on_grid || (target - t_end).abs() <= tol {
                break;
            }
        }
        let Some(o) = last else { return };
        let avg = Wrench {
            force_n: acc.force_n / acc_dt,
            torque_nm: acc.torque_nm / acc_dt,
        };
        let force_raw = self.sensor.measure(&scope_load_to_sensor_wrench(
            -avg,
            self.rig.config().force_sensor.scope_axis_height_m,
        ));
        self.out = outputs_of(&o, avg, force_raw);
    }
}

/// Parameters and held inputs, plus the plant once initialized.
#[derive(Debug, Clone)]
pub struct Core {
    pub hand_mode: i32,
    pub hand_script: String,
    pub rig_config: String,
    pub internal_step: f64,
    pub cfg: RigConfig,
    pub script: HandScript,
    pub inputs: [f64; 6],
    pub start_time: f64,
    pub plant: Option<Plant>,
}

/// The `VesRig` model.
pub struct VesRigModel {
    log: Logger,
    resource_dir: Option<PathBuf>,
    core: Core,
}

/// The embedded default hand script.
pub fn default_script() -> HandScript {
    HandScript::from_toml_str(vars::DEFAULT_HAND_TOML).expect("embedded hand.toml is valid")
}

impl VesRigModel {
    fn ensure_plant(&mut self) -> Result<&mut Plant, ModelError> {
        let c = &mut self.core;
        if c.plant.is_none() {
            let p = Plant::new(
                &c.cfg,
                c.script.clone(),
                c.hand_mode,
                c.internal_step,
                c.start_time,
            )
            .map_err(ModelError::error)?;
            if self.log.enabled(Category::Events) {
                self.log.event(&format!(
                    "rig built: hand_mode {}, internal step {} s, scope {} mm",
                    c.hand_mode,
                    c.internal_step,
                    c.cfg.scope.diameter_m * 1e3
                ));
            }
            c.plant = Some(p);
        }
        Ok(c.plant.as_mut().expect("just built"))
    }

    fn outputs(&mut self) -> Result<Outputs, ModelError> {
        Ok(self.ensure_plant()?.out)
    }
}

impl FmuModel for VesRigModel {
    type State = Core;

    const CAPABILITIES: Capabilities = Capabilities {
        model_exchange: false,
        co_simulation: true,
    };

    fn variables() -> &'static [VarSpec] {
        vars::table()
    }

    fn guid() -> &'static str {
        vars::guid()
    }

    fn instantiate(ctx: &InstantiateContext) -> Result<Self, ModelError> {
        Ok(Self {
            log: ctx.logger.clone(),
            resource_dir: ctx.resource_dir.clone(),
            core: Core {
                hand_mode: hand_mode::SCRIPT,
                hand_script: String::new(),
                rig_config: String::new(),
                internal_step: vars::default_internal_step(),
                cfg: RigConfig::default(),
                script: default_script(),
                inputs: [0.0; 6],
                start_time: 0.0,
                plant: None,
            },
        })
    }

    fn setup_experiment(
        &mut self,
        _tolerance: Option<f64>,
        start: f64,
        _stop: Option<f64>,
    ) -> Result<(), ModelError> {
        self.core.start_time = start;
        self.core.plant = None;
        Ok(())
    }

    fn exit_initialization(&mut self) -> Result<(), ModelError> {
        self.ensure_plant()?;
        Ok(())
    }

    fn get_real(&mut self, r: u32) -> Result<f64, ModelError> {
        if r < 6 {
            return Ok(self.core.inputs[r as usize]);
        }
        if r == vr::INTERNAL_STEP {
            return Ok(self.core.internal_step);
        }
        let o = self.outputs()?;
        let i = |base: u32| (r - base) as usize;
        Ok(match r {
            vr::SCOPE_FORCE => o.scope_wrench.force_n,
            vr::SCOPE_TORQUE => o.scope_wrench.torque_nm,
            vr::SCOPE_DEPTH => o.depth_m,
            vr::SCOPE_ROLL => o.roll_rad,
            vr::SCOPE_VELOCITY => o.v_m_s,
            vr::SCOPE_ROLL_RATE => o.omega_rad_s,
            vr::HAND_APPLIED_FORCE => o.hand_wrench.force_n,
            vr::HAND_APPLIED_TORQUE => o.hand_wrench.torque_nm,
            28 | 29 => o.motor_current_a[i(vr::MOTOR_CURRENT)],
            30 | 31 => o.motor_speed_rad_s[i(vr::MOTOR_SPEED)],
            32 | 33 => o.applied_voltage_v[i(vr::APPLIED_VOLTAGE)],
            _ => return Err(ModelError::error(format!("no Real variable {r}"))),
        })
    }

    fn set_real(&mut self, r: u32, value: f64) -> Result<(), ModelError> {
        match r {
            0..=5 => self.core.inputs[r as usize] = value,
            vr::INTERNAL_STEP => {
                self.core.internal_step = value;
                self.core.plant = None;
            }
            _ => return Err(ModelError::error(format!("Real {r} is not settable"))),
        }
        Ok(())
    }

    fn get_integer(&mut self, r: u32) -> Result<i32, ModelError> {
        if r == vr::HAND_MODE {
            return Ok(self.core.hand_mode);
        }
        let o = self.outputs()?;
        let narrow = |name: &str, c: i64| {
            i32::try_from(c).map_err(|_| {
                ModelError::error(format!("{name}: {c} counts do not fit an FMI Integer"))
            })
        };
        match r {
            10 => narrow("encoder_counts[1]", o.encoder_counts[0]),
            11 => narrow("encoder_counts[2]", o.encoder_counts[1]),
            20..=25 => Ok(o.force_raw[(r - vr::FORCE_RAW) as usize]),
            vr::SLIPPING_ROLLERS => Ok(o.slipping),
            _ => Err(ModelError::error(format!("no Integer variable {r}"))),
        }
    }

    fn set_integer(&mut self, r: u32, value: i32) -> Result<(), ModelError> {
        if r != vr::HAND_MODE {
            return Err(ModelError::error(format!("Integer {r} is not settable")));
        }
        self.core.hand_mode = value;
        self.core.plant = None;
        Ok(())
    }

    fn get_string(&mut self, r: u32) -> Result<String, ModelError> {
        match r {
            vr::HAND_SCRIPT => Ok(self.core.hand_script.clone()),
            vr::RIG_CONFIG => Ok(self.core.rig_config.clone()),
            _ => Err(ModelError::error(format!("no String variable {r}"))),
        }
    }

    fn set_string(&mut self, r: u32, value: &str) -> Result<(), ModelError> {
        let dir = self.resource_dir.as_deref();
        match r {
            vr::HAND_SCRIPT => {
                let text = resource_text("hand_script", value, dir, vars::DEFAULT_HAND_TOML)?;
                self.core.script = HandScript::from_toml_str(&text)
                    .map_err(|e| ModelError::error(format!("hand_script \"{value}\": {e}")))?;
                self.core.hand_script = value.to_owned();
            }
            vr::RIG_CONFIG => {
                let text = resource_text("rig_config", value, dir, vars::DEFAULT_RIG_TOML)?;
                self.core.cfg = RigConfig::from_toml_str(&text)
                    .map_err(|e| ModelError::error(format!("rig_config \"{value}\": {e}")))?;
                self.core.rig_config = value.to_owned();
            }
            _ => return Err(ModelError::error(format!("String {r} is not settable"))),
        }
        self.core.plant = None;
        if self.log.enabled(Category::Events) {
            self.log.event(&format!("loaded \"{value}\" (String {r})"));
        }
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<StepResult, ModelError> {
        let u = self.core.inputs;
        self.ensure_plant()?.do_step(t, h, &u);
        Ok(StepResult::Ok)
    }

    fn get_state(&self) -> Core {
        self.core.clone()
    }

    fn set_state(&mut self, s: &Core) -> Result<(), ModelError> {
        self.core = s.clone();
        Ok(())
    }

    fn serialize_state(_s: &Core) -> Vec<u8> {
        Vec::new()
    }

    fn deserialize_state(_bytes: &[u8]) -> Result<Core, ModelError> {
        Err(ModelError::error(
            "VesRig does not serialize FMU states (canSerializeFMUstate = false); use \
             fmi2GetFMUstate/fmi2SetFMUstate",
        ))
    }
}
