//! Rig configuration: every physical and control parameter in one TOML file.
//!
//! The file is `rig.toml` (an annotated example ships beside this crate's `Cargo.toml`). Every
//! section and every field is optional: a missing field takes the documented default of
//! [`RigConfig::default`]; an unknown field is an error (`deny_unknown_fields`), so a typo never
//! silently falls back to a default. After parsing, [`RigConfig::validate`] checks each value
//! against its allowed range and reports the first violation as
//! [`BridgeError::ConfigRange`] naming field, value and range.
//!
//! Units are SI throughout (m, kg, s, rad, N, N·m, V, A, Ω, H); the unit is in each field name.
//! The defaults describe a plausible VES-II-class rig: 30 mm rubber rollers on ±45° axes, a
//! 12 mm colonoscope, two small 24 V DC motors with gearheads, 10 000-count encoder wheels and a
//! 24-bit six-axis force sensor. They are engineering estimates (the paper gives no numbers),
//! chosen so the default rig can hold about 25 N of thrust before the rollers slip.

use serde::{Deserialize, Serialize};

use crate::error::{range_err, BridgeError, Result};

/// `device-bridge/rig.toml` (every value the documented default): the default rig
/// configuration of the lockstep run, `VesRig.fmu` and `VesController.fmu` (`rig_config` = "").
pub const DEFAULT_RIG_TOML: &str = include_str!("../rig.toml");

/// Scope diameters the roller spacing can be adjusted to \[m\] (paper §3.5): endoscopes.
pub const ENDOSCOPE_DIAMETER_RANGE_M: (f64, f64) = (0.008, 0.024);
/// Scope diameters reachable "with a little improvement" \[m\] (paper §3.5): catheters.
pub const CATHETER_DIAMETER_RANGE_M: (f64, f64) = (0.002, 0.003);

/// The complete rig description. See the module docs for the file format.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct RigConfig {
    /// The scope (or catheter) held in the rig.
    pub scope: ScopeConfig,
    /// The four rubber rollers and their contact with the scope.
    pub rollers: RollerConfig,
    /// The two drive motors.
    pub motors: MotorsConfig,
    /// The two encoders at the insertion hole.
    pub encoders: EncoderConfig,
    /// The six-axis force sensor beneath the mechanism.
    pub force_sensor: ForceSensorConfig,
    /// The trainee's hand coupling used by the simulated plant.
    pub hand: HandConfig,
    /// Plant integration settings.
    pub plant: PlantConfig,
    /// Host-side servo parameters.
    pub servo: ServoConfig,
    /// Safety limits and watchdogs.
    pub safety: SafetyConfig,
    /// Wire-protocol timing.
    pub protocol: ProtocolConfig,
}

/// The scope between the trainee's hand and the rollers, lumped to one rigid body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScopeConfig {
    /// Outer diameter \[m\]. Allowed 0.008–0.024 (endoscopes) or 0.002–0.003 (catheters).
    /// Default 0.012 (a typical adult colonoscope, 11–13 mm).
    pub diameter_m: f64,
    /// Lumped translating mass of the shaft between hand and rollers \[kg\]. Default 0.15.
    pub mass_kg: f64,
    /// Lumped roll inertia about the scope axis \[kg·m²\]. Default 1e-5.
    pub roll_inertia_kg_m2: f64,
    /// Viscous drag of the insertion hole on translation \[N·s/m\]. Default 0.
    pub insertion_damping_n_s_per_m: f64,
    /// Viscous drag of the insertion hole on roll \[N·m·s/rad\]. Default 0.
    pub roll_damping_nm_s_per_rad: f64,
}

impl Default for ScopeConfig {
    fn default() -> Self {
        Self {
            diameter_m: 0.012,
            mass_kg: 0.15,
            roll_inertia_kg_m2: 1e-5,
            insertion_damping_n_s_per_m: 0.0,
            roll_damping_nm_s_per_rad: 0.0,
        }
    }
}

impl ScopeConfig {
    /// Scope radius r_s \[m\].
    pub fn radius_m(&self) -> f64 {
        0.5 * self.diameter_m
    }
}

/// Rubber rollers and the roller–scope friction contact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RollerConfig {
    /// Roller radius ρ \[m\]. Default 0.015.
    pub radius_m: f64,
    /// Inertia of one roller with its shaft up to the differential \[kg·m²\]. Default 2e-6.
    pub inertia_kg_m2: f64,
    /// Angle between each roller's rolling direction and the scope axis \[deg\]. Default 45.
    pub axis_angle_deg: f64,
    /// Normal force (preload) each roller presses on the scope with \[N\]. Default 20.
    pub preload_n: f64,
    /// Static (stick) friction coefficient μ_s roller–scope along the rolling direction. Default 0.9.
    pub static_friction_coeff: f64,
    /// Kinetic (slip) friction coefficient μ_k; must not exceed μ_s. Default 0.7.
    pub kinetic_friction_coeff: f64,
    /// Coulomb coefficient for sliding along the roller axis. 0 (default) models rollers whose
    /// axial direction carries no force (the "frictionless case" of the paper's argument).
    pub axial_friction_coeff: f64,
    /// A slipping roller re-sticks when its slip speed falls below this \[m/s\]. Default 1e-4.
    pub stick_velocity_m_s: f64,
}

impl Default for RollerConfig {
    fn default() -> Self {
        Self {
            radius_m: 0.015,
            inertia_kg_m2: 2e-6,
            axis_angle_deg: 45.0,
            preload_n: 20.0,
            static_friction_coeff: 0.9,
            kinetic_friction_coeff: 0.7,
            axial_friction_coeff: 0.0,
            stick_velocity_m_s: 1e-4,
        }
    }
}

/// The two motors: `linear` drives the lower (insertion) unit, `rotary` the upper (roll) unit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MotorsConfig {
    /// Motor of the linear-drive unit. Default: [`MotorConfig::default`] with gear ratio 4.
    pub linear: MotorConfig,
    /// Motor of the rotary-drive unit. Default: [`MotorConfig::default`] with gear ratio 8.
    pub rotary: MotorConfig,
}

impl Default for MotorsConfig {
    fn default() -> Self {
        Self {
            linear: MotorConfig::default(),
            rotary: MotorConfig {
                gear_ratio: 8.0,
                ..MotorConfig::default()
            },
        }
    }
}

/// A brushed DC motor with gearhead: V = R·i + L·di/dt + k_e·ω, τ = k_t·i.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MotorConfig {
    /// Armature resistance R \[Ω\]. Default 2.0.
    pub resistance_ohm: f64,
    /// Armature inductance L \[H\]; 0 makes the current algebraic. Default 2e-4.
    pub inductance_h: f64,
    /// Torque constant k_t \[N·m/A\]. Default 0.025.
    pub torque_constant_nm_per_a: f64,
    /// Back-EMF constant k_e \[V·s/rad\] (equal to k_t in SI for an ideal motor). Default 0.025.
    pub back_emf_v_s_per_rad: f64,
    /// Rotor inertia at the motor shaft \[kg·m²\]. Default 1.1e-6.
    pub rotor_inertia_kg_m2: f64,
    /// Viscous friction at the motor shaft \[N·m·s/rad\]. Default 1e-6.
    pub viscous_friction_nm_s_per_rad: f64,
    /// Coulomb friction at the motor shaft \[N·m\]. Default 2e-3.
    pub coulomb_friction_nm: f64,
    /// Reduction N from motor shaft to differential carrier (ω_motor = N·ω_carrier). Default 4.
    pub gear_ratio: f64,
    /// Supply limit; commands are clamped to ±this \[V\]. Default 24.
    pub max_voltage_v: f64,
}

impl Default for MotorConfig {
    fn default() -> Self {
        Self {
            resistance_ohm: 2.0,
            inductance_h: 2e-4,
            torque_constant_nm_per_a: 0.025,
            back_emf_v_s_per_rad: 0.025,
            rotor_inertia_kg_m2: 1.1e-6,
            viscous_friction_nm_s_per_rad: 1e-6,
            coulomb_friction_nm: 2e-3,
            gear_ratio: 4.0,
            max_voltage_v: 24.0,
        }
    }
}

/// Measuring-wheel encoders at the insertion hole (paper §3.4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EncoderConfig {
    /// Counts per wheel revolution of the insertion encoder (after quadrature). Default 10000.
    pub insertion_counts_per_rev: u32,
    /// Radius of the insertion measuring wheel rolling along the scope \[m\]. Default 0.008.
    pub insertion_wheel_radius_m: f64,
    /// Counts per wheel revolution of the roll encoder. Default 10000.
    pub roll_counts_per_rev: u32,
    /// Radius of the roll measuring wheel rolling around the scope circumference \[m\]. Default 0.008.
    pub roll_wheel_radius_m: f64,
}

impl Default for EncoderConfig {
    fn default() -> Self {
        Self {
            insertion_counts_per_rev: 10_000,
            insertion_wheel_radius_m: 0.008,
            roll_counts_per_rev: 10_000,
            roll_wheel_radius_m: 0.008,
        }
    }
}

/// Six-axis force sensor: wrench = C · (raw − offset).
///
/// Axes: x along the scope insertion direction, z up; the scope axis runs at height
/// `scope_axis_height_m` above the sensor origin. Channel order Fx, Fy, Fz, Mx, My, Mz.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ForceSensorConfig {
    /// Calibration matrix C, rows = wrench components \[N or N·m per count\]. Must be invertible.
    /// Default diag(1e-3, 1e-3, 1e-3, 1e-4, 1e-4, 1e-4): 1 mN and 0.1 mN·m per count.
    pub calibration: [[f64; 6]; 6],
    /// True zero-load offset of the raw channels \[counts\] (mechanism weight, bridge imbalance);
    /// simulated by the virtual rig and removed on the host by taring. Default
    /// \[120, −80, 2500, 10, −20, 5\].
    pub offset_counts: [f64; 6],
    /// Standard deviation of the Gaussian noise on each raw channel \[counts\]. Default 10 each.
    pub noise_std_counts: [f64; 6],
    /// Seed of the sensor's deterministic noise generator. Default 0x5EED.
    pub noise_seed: u64,
    /// Height of the scope axis above the sensor origin \[m\]. Default 0.05.
    pub scope_axis_height_m: f64,
    /// Raw channels saturate at ±this \[counts\] (24-bit ADC). Default 8388607.
    pub full_scale_counts: i32,
}

impl Default for ForceSensorConfig {
    fn default() -> Self {
        let mut c = [[0.0; 6]; 6];
        for (i, row) in c.iter_mut().enumerate() {
            row[i] = if i < 3 { 1e-3 } else { 1e-4 };
        }
        Self {
            calibration: c,
            offset_counts: [120.0, -80.0, 2500.0, 10.0, -20.0, 5.0],
            noise_std_counts: [10.0; 6],
            noise_seed: 0x5EED,
            scope_axis_height_m: 0.05,
            full_scale_counts: 8_388_607,
        }
    }
}

/// Coupling between the trainee's hand and the scope in the simulated plant. A
/// position-driven hand acts through this spring–damper; a force-driven hand bypasses it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HandConfig {
    /// Axial grip stiffness \[N/m\]. Default 3000 (a firm grip).
    pub stiffness_n_per_m: f64,
    /// Axial grip damping \[N·s/m\]. Default 30.
    pub damping_n_s_per_m: f64,
    /// Roll grip stiffness \[N·m/rad\]. Default 3.
    pub roll_stiffness_nm_per_rad: f64,
    /// Roll grip damping \[N·m·s/rad\]. Default 0.03.
    pub roll_damping_nm_s_per_rad: f64,
}

impl Default for HandConfig {
    fn default() -> Self {
        Self {
            stiffness_n_per_m: 3000.0,
            damping_n_s_per_m: 30.0,
            roll_stiffness_nm_per_rad: 3.0,
            roll_damping_nm_s_per_rad: 0.03,
        }
    }
}

/// Plant integration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantConfig {
    /// Largest internal step of the mechanism integrator \[s\]; `Rig::step` sub-steps. Default 2.5e-4.
    pub max_step_s: f64,
    /// Projected Gauss–Seidel iterations per step for the friction contacts. Default 60.
    pub solver_iterations: u32,
}

impl Default for PlantConfig {
    fn default() -> Self {
        Self {
            max_step_s: 2.5e-4,
            solver_iterations: 60,
        }
    }
}

/// Host-side servo parameters (paper §4 control: force → theoretical position → PID → volts).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ServoConfig {
    /// Control rate \[Hz\]. Default 1000.
    pub rate_hz: f64,
    /// Virtual mass of the theoretical (model) scope in insertion \[kg\]. Default 0.3.
    pub virtual_mass_kg: f64,
    /// Virtual free-space damping in insertion \[N·s/m\]. Default 0.5.
    pub virtual_damping_n_s_per_m: f64,
    /// Virtual roll inertia \[kg·m²\]. Default 3e-4.
    pub virtual_roll_inertia_kg_m2: f64,
    /// Virtual free-space roll damping \[N·m·s/rad\]. Default 2e-3.
    pub virtual_roll_damping_nm_s_per_rad: f64,
    /// Position-loop proportional gain \[N/m\]. Default 6000.
    pub kp_n_per_m: f64,
    /// Position-loop integral gain \[N/(m·s)\]. Default 60000.
    pub ki_n_per_m_s: f64,
    /// Position-loop derivative gain \[N·s/m\]. Default 60.
    pub kd_n_s_per_m: f64,
    /// Anti-windup limit of the integral term \[N\]. Default 15.
    pub integral_limit_n: f64,
    /// The position error fed to the PID is clamped to ±this \[m\]. Default 1e-3.
    pub max_position_error_m: f64,
    /// The roll error fed to the PID is clamped to ±this \[rad\]. Default 0.05.
    pub max_roll_error_rad: f64,
    /// PID output limit as a fraction of the static roller traction. Default 0.9.
    pub traction_fraction: f64,
    /// Roll-loop proportional gain \[N·m/rad\]. Default 2.
    pub kp_nm_per_rad: f64,
    /// Roll-loop integral gain \[N·m/(rad·s)\]. Default 20.
    pub ki_nm_per_rad_s: f64,
    /// Roll-loop derivative gain \[N·m·s/rad\]. Default 0.02.
    pub kd_nm_s_per_rad: f64,
    /// Anti-windup limit of the roll integral term \[N·m\]. Default 0.1.
    pub integral_limit_nm: f64,
    /// Cut-off of the first-order filter on encoder-differentiated velocities \[Hz\]. Default 40.
    pub velocity_filter_hz: f64,
    /// Cut-off of the first-order filter on the measured force and torque \[Hz\]. Default 200.
    pub force_filter_hz: f64,
    /// Elastic mode: damping ratio ζ of the virtual wall (Kelvin–Voigt, eq. 8 of the paper),
    /// b_c = 2ζ·√(k·m_v). The measured load also contains the scope's own inertia, which adds
    /// to m_v during the return; ζ = 1.5 keeps the return over-damped for a scope mass up to
    /// 1.25·m_v, so the scope creeps back to the contact depth instead of crossing it with
    /// speed and coasting on in free space. Default 1.5.
    pub elastic_damping_ratio: f64,
    /// Impedance mode: rendered damping = margin × passivity bound (K·T/2 + |B|). Default 1.5.
    pub passivity_margin: f64,
    /// Impedance mode: floor of the rendered insertion damping \[N·s/m\]. Default 0.5.
    pub min_damping_n_s_per_m: f64,
    /// Impedance mode: floor of the rendered roll damping \[N·m·s/rad\]. Default 1e-3.
    pub min_roll_damping_nm_s_per_rad: f64,
}

impl Default for ServoConfig {
    fn default() -> Self {
        Self {
            rate_hz: 1000.0,
            virtual_mass_kg: 0.3,
            virtual_damping_n_s_per_m: 0.5,
            virtual_roll_inertia_kg_m2: 3e-4,
            virtual_roll_damping_nm_s_per_rad: 2e-3,
            kp_n_per_m: 6000.0,
            ki_n_per_m_s: 60_000.0,
            kd_n_s_per_m: 60.0,
            integral_limit_n: 15.0,
            max_position_error_m: 1e-3,
            max_roll_error_rad: 0.05,
            traction_fraction: 0.9,
            kp_nm_per_rad: 2.0,
            ki_nm_per_rad_s: 20.0,
            kd_nm_s_per_rad: 0.02,
            integral_limit_nm: 0.1,
            velocity_filter_hz: 40.0,
            force_filter_hz: 200.0,
            elastic_damping_ratio: 1.5,
            passivity_margin: 1.5,
            min_damping_n_s_per_m: 0.5,
            min_roll_damping_nm_s_per_rad: 1e-3,
        }
    }
}

/// Safety limits and watchdogs (host side).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SafetyConfig {
    /// Commanded thrust is clamped to ±this \[N\]. Default 20 (perforation ≈ 14–47 N).
    pub max_force_n: f64,
    /// Commanded roll torque is clamped to ±this \[N·m\]. Default 0.5.
    pub max_torque_nm: f64,
    /// Scope insertion speed above this trips a fault \[m/s\]. Default 0.5.
    pub max_speed_m_s: f64,
    /// Scope roll rate above this trips a fault \[rad/s\]. Default 20.
    pub max_roll_rate_rad_s: f64,
    /// No valid rig frame for longer than this trips the watchdog \[s\]. Default 0.005.
    pub rig_frame_timeout_s: f64,
    /// A local model older than this trips the physics watchdog (impedance mode) \[s\]. Default 0.05.
    pub physics_timeout_s: f64,
    /// On a fault the command ramps linearly to zero over this time \[s\]; at most one control
    /// period with the defaults. Default 0.001.
    pub fault_ramp_s: f64,
    /// Force-sensor samples averaged for the start-up tare. Default 100.
    pub tare_samples: u32,
}

impl Default for SafetyConfig {
    fn default() -> Self {
        Self {
            max_force_n: 20.0,
            max_torque_nm: 0.5,
            max_speed_m_s: 0.5,
            max_roll_rate_rad_s: 20.0,
            rig_frame_timeout_s: 0.005,
            physics_timeout_s: 0.05,
            fault_ramp_s: 0.001,
            tare_samples: 100,
        }
    }
}

/// Wire-protocol timing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ProtocolConfig {
    /// Rate at which the rig sends status frames \[Hz\]. Default 1000.
    pub status_rate_hz: f64,
    /// Rig-side watchdog: no valid command for this long de-energises the motors \[s\]. Default 0.02.
    pub command_timeout_s: f64,
}

impl Default for ProtocolConfig {
    fn default() -> Self {
        Self {
            status_rate_hz: 1000.0,
            command_timeout_s: 0.02,
        }
    }
}

fn within(field: &str, v: f64, lo: f64, hi: f64) -> Result<()> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(range_err(field, v, &format!("{lo} ..= {hi}")))
    }
}

fn positive(field: &str, v: f64, hi: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 && v <= hi {
        Ok(())
    } else {
        Err(range_err(field, v, &format!("> 0 and <= {hi}")))
    }
}

/// Validate a scope diameter \[m\] against the adjustable roller spacing (paper §3.5).
pub fn validate_scope_diameter(field: &str, d: f64) -> Result<()> {
    let (elo, ehi) = ENDOSCOPE_DIAMETER_RANGE_M;
    let (clo, chi) = CATHETER_DIAMETER_RANGE_M;
    let ok = d.is_finite() && ((elo..=ehi).contains(&d) || (clo..=chi).contains(&d));
    if ok {
        Ok(())
    } else {
        Err(range_err(
            field,
            d,
            "0.008 ..= 0.024 m (endoscope) or 0.002 ..= 0.003 m (catheter)",
        ))
    }
}

impl RigConfig {
    /// Parse a TOML document and validate it.
    pub fn from_toml_str(s: &str) -> Result<Self> {
        let cfg: RigConfig =
            toml::from_str(s).map_err(|e| BridgeError::ConfigParse(e.to_string()))?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Read, parse and validate a TOML file.
    pub fn from_toml_file(path: &std::path::Path) -> Result<Self> {
        Self::from_toml_str(&std::fs::read_to_string(path)?)
    }

    /// Serialise to TOML (all fields, defaults included).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("RigConfig serialises")
    }

    /// Check every value against its allowed range.
    pub fn validate(&self) -> Result<()> {
        let s = &self.scope;
        validate_scope_diameter("scope.diameter_m", s.diameter_m)?;
        positive("scope.mass_kg", s.mass_kg, 10.0)?;
        positive("scope.roll_inertia_kg_m2", s.roll_inertia_kg_m2, 1.0)?;
        within(
            "scope.insertion_damping_n_s_per_m",
            s.insertion_damping_n_s_per_m,
            0.0,
            1e3,
        )?;
        within(
            "scope.roll_damping_nm_s_per_rad",
            s.roll_damping_nm_s_per_rad,
            0.0,
            10.0,
        )?;

        let r = &self.rollers;
        within("rollers.radius_m", r.radius_m, 0.002, 0.1)?;
        positive("rollers.inertia_kg_m2", r.inertia_kg_m2, 1e-2)?;
        within("rollers.axis_angle_deg", r.axis_angle_deg, 10.0, 80.0)?;
        within("rollers.preload_n", r.preload_n, 0.0, 500.0)?;
        within(
            "rollers.static_friction_coeff",
            r.static_friction_coeff,
            0.0,
            3.0,
        )?;
        within(
            "rollers.kinetic_friction_coeff",
            r.kinetic_friction_coeff,
            0.0,
            r.static_friction_coeff,
        )?;
        within(
            "rollers.axial_friction_coeff",
            r.axial_friction_coeff,
            0.0,
            3.0,
        )?;
        positive("rollers.stick_velocity_m_s", r.stick_velocity_m_s, 0.1)?;

        for (name, m) in [
            ("motors.linear", &self.motors.linear),
            ("motors.rotary", &self.motors.rotary),
        ] {
            positive(&format!("{name}.resistance_ohm"), m.resistance_ohm, 1e3)?;
            within(&format!("{name}.inductance_h"), m.inductance_h, 0.0, 1.0)?;
            positive(
                &format!("{name}.torque_constant_nm_per_a"),
                m.torque_constant_nm_per_a,
                10.0,
            )?;
            within(
                &format!("{name}.back_emf_v_s_per_rad"),
                m.back_emf_v_s_per_rad,
                0.0,
                10.0,
            )?;
            positive(
                &format!("{name}.rotor_inertia_kg_m2"),
                m.rotor_inertia_kg_m2,
                1.0,
            )?;
            within(
                &format!("{name}.viscous_friction_nm_s_per_rad"),
                m.viscous_friction_nm_s_per_rad,
                0.0,
                1.0,
            )?;
            within(
                &format!("{name}.coulomb_friction_nm"),
                m.coulomb_friction_nm,
                0.0,
                10.0,
            )?;
            within(&format!("{name}.gear_ratio"), m.gear_ratio, 0.1, 1000.0)?;
            positive(&format!("{name}.max_voltage_v"), m.max_voltage_v, 100.0)?;
        }

        let e = &self.encoders;
        if !(16..=1 << 24).contains(&e.insertion_counts_per_rev) {
            return Err(range_err(
                "encoders.insertion_counts_per_rev",
                e.insertion_counts_per_rev,
                "16 ..= 16777216",
            ));
        }
        if !(16..=1 << 24).contains(&e.roll_counts_per_rev) {
            return Err(range_err(
                "encoders.roll_counts_per_rev",
                e.roll_counts_per_rev,
                "16 ..= 16777216",
            ));
        }
        within(
            "encoders.insertion_wheel_radius_m",
            e.insertion_wheel_radius_m,
            0.001,
            0.1,
        )?;
        within(
            "encoders.roll_wheel_radius_m",
            e.roll_wheel_radius_m,
            0.001,
            0.1,
        )?;

        let f = &self.force_sensor;
        for (i, row) in f.calibration.iter().enumerate() {
            for (j, &c) in row.iter().enumerate() {
                if !c.is_finite() || c.abs() > 1.0 {
                    return Err(range_err(
                        &format!("force_sensor.calibration[{i}][{j}]"),
                        c,
                        "finite, |c| <= 1 (N or N·m per count)",
                    ));
                }
            }
        }
        if crate::sensor::Matrix6(f.calibration).inverse().is_none() {
            return Err(range_err(
                "force_sensor.calibration",
                format!("{:?}", f.calibration),
                "an invertible 6x6 matrix (condition number < 1e12)",
            ));
        }
        for i in 0..6 {
            within(
                &format!("force_sensor.offset_counts[{i}]"),
                f.offset_counts[i],
                -1e7,
                1e7,
            )?;
            within(
                &format!("force_sensor.noise_std_counts[{i}]"),
                f.noise_std_counts[i],
                0.0,
                1e6,
            )?;
        }
        within(
            "force_sensor.scope_axis_height_m",
            f.scope_axis_height_m,
            -1.0,
            1.0,
        )?;
        if !(1000..=i32::MAX).contains(&f.full_scale_counts) {
            return Err(range_err(
                "force_sensor.full_scale_counts",
                f.full_scale_counts,
                "1000 ..= 2147483647",
            ));
        }

        let h = &self.hand;
        within("hand.stiffness_n_per_m", h.stiffness_n_per_m, 0.0, 1e6)?;
        within("hand.damping_n_s_per_m", h.damping_n_s_per_m, 0.0, 1e4)?;
        within(
            "hand.roll_stiffness_nm_per_rad",
            h.roll_stiffness_nm_per_rad,
            0.0,
            1e4,
        )?;
        within(
            "hand.roll_damping_nm_s_per_rad",
            h.roll_damping_nm_s_per_rad,
            0.0,
            1e2,
        )?;

        positive("plant.max_step_s", self.plant.max_step_s, 0.01)?;
        if !(1..=10_000).contains(&self.plant.solver_iterations) {
            return Err(range_err(
                "plant.solver_iterations",
                self.plant.solver_iterations,
                "1 ..= 10000",
            ));
        }

        let v = &self.servo;
        within("servo.rate_hz", v.rate_hz, 100.0, 20_000.0)?;
        positive("servo.virtual_mass_kg", v.virtual_mass_kg, 100.0)?;
        within(
            "servo.virtual_damping_n_s_per_m",
            v.virtual_damping_n_s_per_m,
            0.0,
            1e4,
        )?;
        positive(
            "servo.virtual_roll_inertia_kg_m2",
            v.virtual_roll_inertia_kg_m2,
            10.0,
        )?;
        within(
            "servo.virtual_roll_damping_nm_s_per_rad",
            v.virtual_roll_damping_nm_s_per_rad,
            0.0,
            1e2,
        )?;
        within("servo.kp_n_per_m", v.kp_n_per_m, 0.0, 1e7)?;
        within("servo.ki_n_per_m_s", v.ki_n_per_m_s, 0.0, 1e9)?;
        within("servo.kd_n_s_per_m", v.kd_n_s_per_m, 0.0, 1e5)?;
        within("servo.integral_limit_n", v.integral_limit_n, 0.0, 1e3)?;
        positive("servo.max_position_error_m", v.max_position_error_m, 0.1)?;
        positive("servo.max_roll_error_rad", v.max_roll_error_rad, 1.0)?;
        within("servo.traction_fraction", v.traction_fraction, 0.05, 1.0)?;
        within("servo.kp_nm_per_rad", v.kp_nm_per_rad, 0.0, 1e4)?;
        within("servo.ki_nm_per_rad_s", v.ki_nm_per_rad_s, 0.0, 1e6)?;
        within("servo.kd_nm_s_per_rad", v.kd_nm_s_per_rad, 0.0, 1e2)?;
        within("servo.integral_limit_nm", v.integral_limit_nm, 0.0, 1e2)?;
        within(
            "servo.velocity_filter_hz",
            v.velocity_filter_hz,
            1.0,
            0.5 * v.rate_hz,
        )?;
        within(
            "servo.force_filter_hz",
            v.force_filter_hz,
            1.0,
            0.5 * v.rate_hz,
        )?;
        within(
            "servo.elastic_damping_ratio",
            v.elastic_damping_ratio,
            0.0,
            10.0,
        )?;
        within("servo.passivity_margin", v.passivity_margin, 1.0, 100.0)?;
        within(
            "servo.min_damping_n_s_per_m",
            v.min_damping_n_s_per_m,
            0.0,
            1e4,
        )?;
        within(
            "servo.min_roll_damping_nm_s_per_rad",
            v.min_roll_damping_nm_s_per_rad,
            0.0,
            1e2,
        )?;

        let sf = &self.safety;
        positive("safety.max_force_n", sf.max_force_n, 200.0)?;
        positive("safety.max_torque_nm", sf.max_torque_nm, 10.0)?;
        positive("safety.max_speed_m_s", sf.max_speed_m_s, 10.0)?;
        positive("safety.max_roll_rate_rad_s", sf.max_roll_rate_rad_s, 1000.0)?;
        within(
            "safety.rig_frame_timeout_s",
            sf.rig_frame_timeout_s,
            1e-4,
            0.1,
        )?;
        within("safety.physics_timeout_s", sf.physics_timeout_s, 1e-4, 1.0)?;
        within("safety.fault_ramp_s", sf.fault_ramp_s, 0.0, 0.05)?;
        if !(1..=100_000).contains(&sf.tare_samples) {
            return Err(range_err(
                "safety.tare_samples",
                sf.tare_samples,
                "1 ..= 100000",
            ));
        }

        let p = &self.protocol;
        within("protocol.status_rate_hz", p.status_rate_hz, 10.0, 20_000.0)?;
        within("protocol.command_timeout_s", p.command_timeout_s, 1e-3, 1.0)?;
        Ok(())
    }
}
