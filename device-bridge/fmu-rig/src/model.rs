//! [`VesRigModel`]: the [`FmuModel`] wrapping the rig plant on its time grid
//! ([`ves_device_bridge::plant::Plant`], the same stepping scheme as the virtual rig; the
//! tests replicate it with an in-process `Rig`).

use std::path::PathBuf;

pub use ves_device_bridge::plant::{plant_config, HandSource, Outputs, Plant, GRID_EPS};
use ves_device_bridge::script::HandScript;
use ves_device_bridge::RigConfig;
use ves_fmi_export::package::resource_text;
use ves_fmi_export::{
    Capabilities, Category, FmuModel, InstantiateContext, Logger, ModelError, StepResult, VarSpec,
};

use crate::vars::{self, hand_mode, vr};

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
    /// `motor_enable[1..2]`.
    pub motor_enable: [bool; 2],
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
            let source = match c.hand_mode {
                hand_mode::POSITION => HandSource::Position,
                hand_mode::FORCE => HandSource::Force,
                _ => HandSource::Script,
            };
            let p = Plant::new(
                &c.cfg,
                c.script.clone(),
                source,
                c.internal_step,
                c.start_time,
            )
            .map_err(|e| ModelError::error(format!("rig_config: {e}")))?;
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
                motor_enable: [true; 2],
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

    fn get_boolean(&mut self, r: u32) -> Result<bool, ModelError> {
        match r {
            r if (vr::MOTOR_ENABLE..vr::MOTOR_ENABLE + 2).contains(&r) => {
                Ok(self.core.motor_enable[(r - vr::MOTOR_ENABLE) as usize])
            }
            _ => Err(ModelError::error(format!("no Boolean variable {r}"))),
        }
    }

    fn set_boolean(&mut self, r: u32, value: bool) -> Result<(), ModelError> {
        match r {
            r if (vr::MOTOR_ENABLE..vr::MOTOR_ENABLE + 2).contains(&r) => {
                self.core.motor_enable[(r - vr::MOTOR_ENABLE) as usize] = value;
                Ok(())
            }
            _ => Err(ModelError::error(format!("Boolean {r} is not settable"))),
        }
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<StepResult, ModelError> {
        let u = self.core.inputs;
        let enable = self.core.motor_enable;
        let plant = self.ensure_plant()?;
        plant.rig.set_motor_enabled(enable);
        plant.do_step(t, h, &u);
        Ok(StepResult::Ok)
    }

    fn get_state(&self) -> Core {
        self.core.clone()
    }

    fn set_state(&mut self, s: &Core) -> Result<(), ModelError> {
        self.core = s.clone();
        Ok(())
    }
}
