//! The one variable table of `VesRig` and everything derived from it (modelDescription.xml,
//! GUID, documentation/index.html).
//!
//! Value references (unique per base type):
//!
//! | type    | vr     | variables                                                              |
//! |---------|--------|------------------------------------------------------------------------|
//! | Real    | 0–5    | inputs `motor_voltage[1..2]`, `hand_position[1..2]`, `hand_force[1..2]` |
//! | Real    | 10     | parameter `internal_step`                                              |
//! | Real    | 20–33  | outputs (scope wrench and pose, hand wrench, motor currents and speeds) |
//! | Integer | 0      | parameter `hand_mode`                                                  |
//! | Integer | 10–11  | outputs `encoder_counts[1..2]`                                         |
//! | Integer | 20–25  | outputs `force_raw[1..6]`                                              |
//! | Integer | 30     | output `slipping_rollers`                                              |
//! | Boolean | 0, 1   | inputs `motor_enable[1..2]`                                            |
//! | String  | 0, 1   | parameters `hand_script`, `rig_config`                                 |

use std::sync::OnceLock;

use ves_device_bridge::RigConfig;
use ves_fmi_export::meta::co_simulation_only_meta;
use ves_fmi_export::{Causality, ModelError, Table, Var, VarSpec, VarType, Variability};

use crate::model::VesRigModel;
use ves_device_bridge::plant::REAL_OUTPUTS;
use ves_modeldescription::FmuMeta;

/// `modelIdentifier` (names `binaries/linux64/VesRig.so`).
pub const MODEL_IDENTIFIER: &str = "VesRig";

/// The embedded default rig configuration (`device-bridge/rig.toml`), `rig_config = ""`.
pub use ves_device_bridge::config::DEFAULT_RIG_TOML;
/// The embedded default hand script (`device-bridge/hand.toml`), `hand_script = ""`.
pub use ves_device_bridge::script::DEFAULT_HAND_TOML;

/// Default experiment: the 6 s of the default hand script at the 1 kHz servo rate.
pub const DEFAULT_START: f64 = 0.0;
pub const DEFAULT_STOP: f64 = 6.0;
pub const DEFAULT_STEP: f64 = 1e-3;

/// Default `internal_step` \[s\]: the rig model's own sub-step (`plant.max_step_s` of the
/// default configuration, 0.25 ms), so a 1 ms communication step is the four sub-steps the
/// virtual rig takes per 1 kHz status frame.
pub fn default_internal_step() -> f64 {
    RigConfig::default().plant.max_step_s
}

/// `hand_mode` values.
pub mod hand_mode {
    /// The hand follows `hand_script` (evaluated at the end of every internal step).
    pub const SCRIPT: i32 = 0;
    /// The hand pose is the `hand_position` inputs (through the rig's hand coupling).
    pub const POSITION: i32 = 1;
    /// The hand wrench is the `hand_force` inputs.
    pub const FORCE: i32 = 2;
}

/// Value references.
pub mod vr {
    // ---- Real inputs ----
    /// `motor_voltage[1..2]` = 0, 1.
    pub const MOTOR_VOLTAGE: u32 = 0;
    /// `hand_position[1..2]` = 2, 3.
    pub const HAND_POSITION: u32 = 2;
    /// `hand_force[1..2]` = 4, 5.
    pub const HAND_FORCE: u32 = 4;
    // ---- Real parameter ----
    pub const INTERNAL_STEP: u32 = 10;
    // ---- Real outputs ----
    pub const SCOPE_FORCE: u32 = 20;
    pub const SCOPE_TORQUE: u32 = 21;
    pub const SCOPE_DEPTH: u32 = 22;
    pub const SCOPE_ROLL: u32 = 23;
    pub const SCOPE_VELOCITY: u32 = 24;
    pub const SCOPE_ROLL_RATE: u32 = 25;
    pub const HAND_APPLIED_FORCE: u32 = 26;
    pub const HAND_APPLIED_TORQUE: u32 = 27;
    /// `motor_current[1..2]` = 28, 29.
    pub const MOTOR_CURRENT: u32 = 28;
    /// `motor_speed[1..2]` = 30, 31.
    pub const MOTOR_SPEED: u32 = 30;
    /// `applied_voltage[1..2]` = 32, 33.
    pub const APPLIED_VOLTAGE: u32 = 32;
    // ---- Integer ----
    pub const HAND_MODE: u32 = 0;
    /// `encoder_counts[1..2]` = 10, 11.
    pub const ENCODER_COUNTS: u32 = 10;
    /// `force_raw[1..6]` = 20..25.
    pub const FORCE_RAW: u32 = 20;
    pub const SLIPPING_ROLLERS: u32 = 30;
    // ---- Boolean inputs ----
    /// `motor_enable[1..2]` = 0, 1.
    pub const MOTOR_ENABLE: u32 = 0;
    // ---- String ----
    pub const HAND_SCRIPT: u32 = 0;
    pub const RIG_CONFIG: u32 = 1;
}

/// The variable table (built once): variables with their accessors, and [`meta`].
pub fn table() -> &'static Table<VesRigModel> {
    static T: OnceLock<Table<VesRigModel>> = OnceLock::new();
    T.get_or_init(|| {
        Table::new(meta(), build_table())
            .unwrap_or_else(|e| panic!("VesRig variable table is invalid: {e}"))
    })
}

/// The GUID (shared by modelDescription.xml and the binary).
pub fn guid() -> &'static str {
    table().guid()
}

/// modelDescription.xml.
pub fn model_description_xml() -> String {
    table()
        .model_description_xml()
        .unwrap_or_else(|e| panic!("cannot write modelDescription.xml: {e}"))
}

/// documentation/index.html.
pub fn documentation_html() -> String {
    table().documentation_html("VesRig FMU (co-simulation): model variables")
}

fn build_table() -> Vec<Var<VesRigModel>> {
    use Causality as C;
    use Variability as V;
    let cfg = RigConfig::default();
    let vmax = [
        cfg.motors.linear.max_voltage_v,
        cfg.motors.rotary.max_voltage_v,
    ];
    let unit_name = ["linear (insertion) unit", "rotary (roll) unit"];
    let mut t = Vec::new();
    for i in 0..2 {
        t.push(input(VarSpec::without_feedthrough(
            &format!("motor_voltage[{}]", i + 1),
            vr::MOTOR_VOLTAGE + i as u32,
            C::Input,
            V::Continuous,
            VarType::real(Some(0.0), "V", None, None),
            &format!(
                "Terminal voltage of the {} motor, held over the communication step and \
                 clamped to the supply (default +-{} V)",
                unit_name[i], vmax[i]
            ),
        )));
    }
    t.push(input(VarSpec::without_feedthrough(
        "hand_position[1]",
        vr::HAND_POSITION,
        C::Input,
        V::Continuous,
        VarType::real(Some(0.0), "m", None, None),
        "Hand insertion position (hand_mode = 1): pulls the scope through the hand coupling \
         ([hand] of the rig config); held over the communication step",
    )));
    t.push(input(VarSpec::without_feedthrough(
        "hand_position[2]",
        vr::HAND_POSITION + 1,
        C::Input,
        V::Continuous,
        VarType::real(Some(0.0), "rad", None, None),
        "Hand roll angle (hand_mode = 1)",
    )));
    t.push(input(VarSpec::without_feedthrough(
        "hand_force[1]",
        vr::HAND_FORCE,
        C::Input,
        V::Continuous,
        VarType::real(Some(0.0), "N", None, None),
        "Axial force of the hand on the scope, positive pushing in (hand_mode = 2); held",
    )));
    t.push(input(VarSpec::without_feedthrough(
        "hand_force[2]",
        vr::HAND_FORCE + 1,
        C::Input,
        V::Continuous,
        VarType::real(Some(0.0), "N.m", None, None),
        "Torque of the hand on the scope about its axis (hand_mode = 2); held",
    )));
    for (k, unit) in ["linear", "rotary"].iter().enumerate() {
        t.push(Var::boolean_rw(
            VarSpec::without_feedthrough(
                &format!("motor_enable[{}]", k + 1),
                vr::MOTOR_ENABLE + k as u32,
                C::Input,
                V::Discrete,
                VarType::Boolean { start: Some(true) },
                &format!(
                    "Motor driver of the {unit} unit enabled; false = open circuit (no current, \
                 motor_voltage ignored), as the rig firmware leaves a disabled motor"
                ),
            ),
            move |m: &mut VesRigModel| Ok(m.core.motor_enable[k]),
            move |m, v| {
                m.core.motor_enable[k] = v;
                Ok(())
            },
        ));
    }
    t.push(Var::real_rw(
        VarSpec::without_feedthrough(
            "internal_step",
            vr::INTERNAL_STEP,
            C::Parameter,
            V::Fixed,
            VarType::real(Some(default_internal_step()), "s", Some(1e-6), Some(0.01)),
            "Internal step of the rig plant: a communication step is split into steps of this \
         size on the grid start + k*internal_step (the last one shortened to land on the \
         communication point); the mechanism sub-steps further if it exceeds plant.max_step_s",
        ),
        |m: &mut VesRigModel| Ok(m.core.internal_step),
        |m, v| {
            m.core.internal_step = v;
            m.core.plant = None;
            Ok(())
        },
    ));
    t.push(Var::integer_rw(
        VarSpec::without_feedthrough(
            "hand_mode",
            vr::HAND_MODE,
            C::Parameter,
            V::Fixed,
            VarType::integer(Some(hand_mode::SCRIPT), Some(0), Some(2)),
            "What the trainee's hand does: 0 = scripted from hand_script (position or force \
         profile over simulation time), 1 = pose from the hand_position inputs, 2 = wrench \
         from the hand_force inputs",
        ),
        |m: &mut VesRigModel| Ok(m.core.hand_mode),
        |m, v| {
            m.core.hand_mode = v;
            m.core.plant = None;
            Ok(())
        },
    ));
    t.push(Var::string_rw(
        VarSpec::without_feedthrough(
            "hand_script",
            vr::HAND_SCRIPT,
            C::Parameter,
            V::Fixed,
            VarType::String {
                start: Some(String::new()),
            },
            "Hand script TOML (hand_mode = 0): empty = the embedded default (resources/hand.toml: \
         hold 0.5 s, push in to 12 cm, slow twist), else a file name in the FMU's resources/ \
         or an absolute path",
        ),
        |m: &mut VesRigModel| Ok(m.core.hand_script.clone()),
        |m, v| m.set_hand_script(v),
    ));
    t.push(Var::string_rw(
        VarSpec::without_feedthrough(
            "rig_config",
            vr::RIG_CONFIG,
            C::Parameter,
            V::Fixed,
            VarType::String {
                start: Some(String::new()),
            },
            "Rig configuration TOML: empty = the embedded default (resources/rig.toml), else a \
         file name in the FMU's resources/ or an absolute path",
        ),
        |m: &mut VesRigModel| Ok(m.core.rig_config.clone()),
        |m, v| m.set_rig_config(v),
    ));
    for (k, o) in REAL_OUTPUTS.iter().enumerate() {
        let get = o.get;
        t.push(Var::real(
            VarSpec::without_feedthrough(
                o.name,
                vr::SCOPE_FORCE + k as u32,
                C::Output,
                V::Continuous,
                VarType::real(None, o.unit, None, None),
                o.description,
            ),
            move |m: &mut VesRigModel| Ok(get(&m.outputs()?)),
        ));
    }
    let enc = [
        "Insertion encoder counts (floor of depth / resolution; 2*pi*r_wheel/cpr per count)",
        "Roll encoder counts (floor of roll / resolution)",
    ];
    for (i, d) in enc.iter().enumerate() {
        t.push(Var::integer(
            VarSpec::without_feedthrough(
                &format!("encoder_counts[{}]", i + 1),
                vr::ENCODER_COUNTS + i as u32,
                C::Output,
                V::Discrete,
                VarType::integer(None, None, None),
                d,
            ),
            move |m: &mut VesRigModel| {
                let c = m.outputs()?.encoder_counts[i];
                i32::try_from(c).map_err(|_| {
                    ModelError::error(format!(
                        "encoder_counts[{}]: {c} counts do not fit an FMI Integer",
                        i + 1
                    ))
                })
            },
        ));
    }
    let ch = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"];
    for (i, c) in ch.iter().enumerate() {
        t.push(Var::integer(
            VarSpec::without_feedthrough(
                &format!("force_raw[{}]", i + 1),
                vr::FORCE_RAW + i as u32,
                C::Output,
                V::Discrete,
                VarType::integer(None, None, None),
                &format!(
                "Raw six-axis force-sensor channel {c} (counts, untared: calibration, offset and \
                 noise of [force_sensor]), one sample of the load averaged over the \
                 communication step, as in the rig's status frame"
            ),
            ),
            move |m: &mut VesRigModel| Ok(m.outputs()?.force_raw[i]),
        ));
    }
    t.push(Var::integer(
        VarSpec::without_feedthrough(
            "slipping_rollers",
            vr::SLIPPING_ROLLERS,
            C::Output,
            V::Discrete,
            VarType::integer(None, None, None),
            "Number of rollers slipping (kinetic friction) at the communication point, 0..4",
        ),
        |m: &mut VesRigModel| Ok(m.outputs()?.slipping),
    ));
    t
}

/// A held Real input `u[vr]` (the inputs are value references 0..5).
fn input(spec: VarSpec) -> Var<VesRigModel> {
    let k = spec.value_reference as usize;
    Var::real_rw(
        spec,
        move |m: &mut VesRigModel| Ok(m.core.inputs[k]),
        move |m, v| {
            m.core.inputs[k] = v;
            Ok(())
        },
    )
}

/// Model-level metadata (co-simulation only).
pub fn meta() -> FmuMeta {
    co_simulation_only_meta(
        MODEL_IDENTIFIER,
        "VES-II roller rig as a plant: scope between the trainee's hand and four friction \
         rollers driven through two differentials by two DC motors; encoders and six-axis \
         force sensor (co-simulation only)",
        env!("CARGO_PKG_NAME"),
        env!("CARGO_PKG_VERSION"),
        &["A", "N", "N.m", "V", "m", "m/s", "rad", "rad/s", "s"],
        (DEFAULT_START, DEFAULT_STOP, DEFAULT_STEP),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contract_names_exist() {
        let names: Vec<&str> = table().specs().iter().map(|v| v.name.as_str()).collect();
        for n in [
            "hand_mode",
            "hand_script",
            "rig_config",
            "internal_step",
            "motor_voltage[1]",
            "motor_voltage[2]",
            "hand_position[1]",
            "hand_position[2]",
            "hand_force[1]",
            "hand_force[2]",
            "encoder_counts[1]",
            "encoder_counts[2]",
            "force_raw[1]",
            "force_raw[6]",
            "scope_force",
            "scope_torque",
            "scope_depth",
            "scope_roll",
            "scope_velocity",
            "hand_applied_force",
            "hand_applied_torque",
            "slipping_rollers",
            "motor_current[1]",
            "motor_current[2]",
        ] {
            assert!(names.contains(&n), "{n} missing");
        }
    }

    #[test]
    fn table_is_valid_and_xml_round_trips() {
        let md = table().description();
        let xml = model_description_xml();
        assert_eq!(
            &ves_modeldescription::ModelDescription::from_xml_str(&xml).unwrap(),
            md
        );
        assert_eq!(md.compute_guid().unwrap(), guid());
    }

    #[test]
    fn embedded_defaults_are_the_documented_defaults() {
        assert_eq!(
            RigConfig::from_toml_str(DEFAULT_RIG_TOML).unwrap(),
            RigConfig::default()
        );
        ves_device_bridge::script::HandScript::from_toml_str(DEFAULT_HAND_TOML).unwrap();
    }
}
