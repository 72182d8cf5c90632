//! Brushed DC motor with gearhead.
//!
//! ```text
//!     V = R·i + L·di/dt + k_e·ω_m        τ_m = k_t·i
//!     J_m·dω_m/dt = τ_m − b·ω_m − τ_c·sign(ω_m) − τ_load/N
//! ```
//!
//! The mechanical part is integrated together with the rollers in
//! [`crate::mechanism::Rig`]; this module holds the electrical part. The current is advanced
//! with implicit Euler so that `L = 0` (algebraic current) and small `L/R` time constants are
//! both stable at any step:
//!
//! ```text
//!     i⁺ = (L·i + h·(V − k_e·ω⁺)) / (L + h·R)
//! ```
//!
//! Substituted into τ = k_t·i⁺ this is an affine function of the end-of-step speed ω⁺,
//! `τ = τ_drive − b_emf·ω⁺`, which the plant folds into its implicit velocity update.

use crate::config::MotorConfig;

/// Electrical state and parameters of one motor.
#[derive(Debug, Clone, PartialEq)]
pub struct DcMotor {
    /// Parameters.
    pub params: MotorConfig,
    /// Armature current i \[A\].
    pub current_a: f64,
}

impl DcMotor {
    /// A motor at rest with zero current.
    pub fn new(params: MotorConfig) -> Self {
        Self {
            params,
            current_a: 0.0,
        }
    }

    /// For a step of length `h` \[s\] with terminal voltage `v` \[V\]: the affine torque law
    /// τ_m = `drive` − `damping`·ω⁺ \[N·m, N·m·s/rad\] in the end-of-step motor speed ω⁺.
    pub fn torque_law(&self, h: f64, v: f64) -> (f64, f64) {
        let p = &self.params;
        let den = p.inductance_h + h * p.resistance_ohm;
        let drive = p.torque_constant_nm_per_a * (p.inductance_h * self.current_a + h * v) / den;
        let damping = p.torque_constant_nm_per_a * p.back_emf_v_s_per_rad * h / den;
        (drive, damping)
    }

    /// Advance the current over a step of length `h` with voltage `v` given the end-of-step
    /// motor speed `omega` \[rad/s\]; returns the new current \[A\].
    pub fn advance_current(&mut self, h: f64, v: f64, omega: f64) -> f64 {
        let p = &self.params;
        self.current_a = (p.inductance_h * self.current_a
            + h * (v - p.back_emf_v_s_per_rad * omega))
            / (p.inductance_h + h * p.resistance_ohm);
        self.current_a
    }

    /// Motor torque k_t·i \[N·m\] at the present current.
    pub fn torque_nm(&self) -> f64 {
        self.params.torque_constant_nm_per_a * self.current_a
    }

    /// Quasi-static terminal voltage that produces motor torque `tau` \[N·m\] at speed `omega`
    /// \[rad/s\]: V = R·τ/k_t + k_e·ω (inductance neglected: L/R is well below a control period).
    pub fn voltage_for_torque(params: &MotorConfig, tau: f64, omega: f64) -> f64 {
        params.resistance_ohm * tau / params.torque_constant_nm_per_a
            + params.back_emf_v_s_per_rad * omega
    }

    /// Clamp a voltage to the supply limit ±`max_voltage_v`; NaN becomes 0.
    pub fn clamp_voltage(params: &MotorConfig, v: f64) -> f64 {
        if v.is_nan() {
            0.0
        } else {
            v.clamp(-params.max_voltage_v, params.max_voltage_v)
        }
    }
}
