//! Roller kinematics and statics of the two differential-gear drive units (paper §3.2–3.3).
//!
//! # Geometry and derivation
//!
//! Unroll the scope surface at a roller's contact point into its tangent plane with the
//! orthonormal basis (e_z along the scope axis, e_θ around the circumference). A scope moving
//! at insertion speed `v` \[m/s\] and roll rate `ω` \[rad/s\] has the surface velocity
//! `V = (v, r_s·ω)` there (r_s = scope radius). A roller whose axis is inclined at ±α
//! (α = 45° on VES-II) can only *roll* along the direction perpendicular to its axis,
//! `d = (cos α, ±sin α)`; the velocity along its own axis, `a = (∓sin α, cos α)`, is not
//! transmitted by rolling. With no slip, the roller surface speed equals the projection
//!
//! ```text
//!     u± = d±·V = v·cos α ± r_s·ω·sin α            (for α = 45°: (v ± r_s ω)/√2)
//! ```
//!
//! and the roller turns at `Ω = u/ρ` (ρ = roller radius). The axial sliding speed `a·V` is
//! the one the paper's "coupled type" cancels in pairs.
//!
//! Each unit has a +α roller and a −α roller on the two output shafts ("tips" a, b) of one
//! differential whose carrier turns at `ω_c`, with eq. (1): `2 ω_c = ω_a + ω_b`. The two
//! units differ in how the rollers are geared to the tips (`κ = ±1`, the mirrored bevel):
//!
//! | roller | unit   | direction σ | tip | κ  | tip speed ω_tip = κ·u/ρ |
//! |--------|--------|-------------|-----|----|-------------------------|
//! | 0      | linear | +α          | a   | +1 | (c v + s r_s ω)/ρ       |
//! | 1      | linear | −α          | b   | +1 | (c v − s r_s ω)/ρ       |
//! | 2      | rotary | +α          | a   | +1 | (c v + s r_s ω)/ρ       |
//! | 3      | rotary | −α          | b   | −1 | −(c v − s r_s ω)/ρ      |
//!
//! (c = cos α, s = sin α.) Hence the carrier speeds are `ω_c,lin = c·v/ρ` and
//! `ω_c,rot = s·r_s·ω/ρ`, and with gearhead ratio N (motor turns N times per carrier turn) the
//! motor speeds are
//!
//! ```text
//!     ω_m,lin = N_lin·cos α·v/ρ        ω_m,rot = N_rot·sin α·r_s·ω/ρ.
//! ```
//!
//! The linear motor sees only insertion, the rotary motor only roll: a locked motor
//! (`ω_c = 0`) lets its rollers counter-rotate, `ω_a = −ω_b` (eq. 2), while the scope moves in
//! the other axis.
//!
//! # Statics
//!
//! An ideal (massless, lossless) differential splits the carrier torque `N·τ_m` equally onto
//! its tips. Roller i then pushes the scope along `d_i` with `f_i = κ_i·τ_tip/ρ`. Summing the
//! components along e_z and e_θ (times r_s):
//!
//! ```text
//!     F = cos α·N_lin·τ_lin/ρ              (the rotary unit's pair cancels axially)
//!     T = sin α·r_s·N_rot·τ_rot/ρ          (the linear unit's pair cancels in roll)
//! ```
//!
//! which is exactly the transpose of the velocity map (virtual work `F v + T ω = Σ τ_m ω_m`).
//! A locked unit's carrier can hold any torque, but equal tip torques with opposite κ·σ give
//! opposite roller forces: the locked rotary unit exerts **no net thrust**, whatever it holds.

use serde::{Deserialize, Serialize};

use crate::config::RigConfig;

/// The two drive units / motors. Index 0 = linear (insertion), 1 = rotary (roll).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Unit {
    /// Lower unit: drives insertion.
    Linear = 0,
    /// Upper unit: drives roll.
    Rotary = 1,
}

/// Fixed arrangement of one roller (see the table in the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollerSpec {
    /// Unit the roller belongs to.
    pub unit: Unit,
    /// Rolling direction d = (cos α, σ·sin α): σ = +1 or −1.
    pub sigma: f64,
    /// Tip of the differential: +1 = tip a (ω_a = ω_c + Δ), −1 = tip b (ω_b = ω_c − Δ).
    pub tip: f64,
    /// Gearing sign from roller to tip: ω_tip = κ·Ω_roller.
    pub kappa: f64,
}

/// The four rollers of VES-II in index order.
pub const ROLLERS: [RollerSpec; 4] = [
    RollerSpec {
        unit: Unit::Linear,
        sigma: 1.0,
        tip: 1.0,
        kappa: 1.0,
    },
    RollerSpec {
        unit: Unit::Linear,
        sigma: -1.0,
        tip: -1.0,
        kappa: 1.0,
    },
    RollerSpec {
        unit: Unit::Rotary,
        sigma: 1.0,
        tip: 1.0,
        kappa: 1.0,
    },
    RollerSpec {
        unit: Unit::Rotary,
        sigma: -1.0,
        tip: -1.0,
        kappa: -1.0,
    },
];

/// Scope rates: insertion speed \[m/s\] and roll rate \[rad/s\].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ScopeRates {
    /// Insertion speed v \[m/s\], positive into the patient.
    pub v_m_s: f64,
    /// Roll rate ω \[rad/s\], positive right-handed about the insertion direction.
    pub omega_rad_s: f64,
}

/// Axial force and roll torque on the scope.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Wrench {
    /// Axial force \[N\], positive in the insertion direction.
    pub force_n: f64,
    /// Torque about the scope axis \[N·m\], positive with positive roll.
    pub torque_nm: f64,
}

impl std::ops::Add for Wrench {
    type Output = Wrench;
    fn add(self, o: Wrench) -> Wrench {
        Wrench {
            force_n: self.force_n + o.force_n,
            torque_nm: self.torque_nm + o.torque_nm,
        }
    }
}

impl std::ops::Neg for Wrench {
    type Output = Wrench;
    fn neg(self) -> Wrench {
        Wrench {
            force_n: -self.force_n,
            torque_nm: -self.torque_nm,
        }
    }
}

/// The no-slip kinematic and static maps of the mechanism.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    /// cos α.
    pub cos_a: f64,
    /// sin α.
    pub sin_a: f64,
    /// Scope radius r_s \[m\].
    pub scope_radius_m: f64,
    /// Roller radius ρ \[m\].
    pub roller_radius_m: f64,
    /// Gear ratios \[linear, rotary\] (motor turns per carrier turn).
    pub gear_ratio: [f64; 2],
}

impl Kinematics {
    /// Build from a (validated) rig configuration.
    pub fn new(cfg: &RigConfig) -> Self {
        let a = cfg.rollers.axis_angle_deg.to_radians();
        Self {
            cos_a: a.cos(),
            sin_a: a.sin(),
            scope_radius_m: cfg.scope.radius_m(),
            roller_radius_m: cfg.rollers.radius_m,
            gear_ratio: [cfg.motors.linear.gear_ratio, cfg.motors.rotary.gear_ratio],
        }
    }

    /// Rolling direction of roller `i` in (e_z, e_θ): (cos α, σ sin α).
    pub fn direction(&self, i: usize) -> (f64, f64) {
        (self.cos_a, ROLLERS[i].sigma * self.sin_a)
    }

    /// No-slip roller surface speeds u_i = v cos α + σ_i r_s ω sin α \[m/s\].
    pub fn roller_surface_speeds(&self, r: ScopeRates) -> [f64; 4] {
        let mut u = [0.0; 4];
        for (i, ui) in u.iter_mut().enumerate() {
            *ui = self.cos_a * r.v_m_s
                + ROLLERS[i].sigma * self.sin_a * self.scope_radius_m * r.omega_rad_s;
        }
        u
    }

    /// Sliding speeds along each roller's own axis, a_i·V \[m/s\] (not transmitted by rolling).
    pub fn roller_axial_slide_speeds(&self, r: ScopeRates) -> [f64; 4] {
        let mut w = [0.0; 4];
        for (i, wi) in w.iter_mut().enumerate() {
            *wi = -ROLLERS[i].sigma * self.sin_a * r.v_m_s
                + self.cos_a * self.scope_radius_m * r.omega_rad_s;
        }
        w
    }

    /// No-slip roller angular speeds Ω_i = u_i/ρ \[rad/s\].
    pub fn roller_angular_speeds(&self, r: ScopeRates) -> [f64; 4] {
        self.roller_surface_speeds(r)
            .map(|u| u / self.roller_radius_m)
    }

    /// Differential output-shaft (tip) speeds κ_i Ω_i \[rad/s\], order as [`ROLLERS`].
    pub fn tip_speeds(&self, r: ScopeRates) -> [f64; 4] {
        let om = self.roller_angular_speeds(r);
        [0, 1, 2, 3].map(|i| ROLLERS[i].kappa * om[i])
    }

    /// Differential carrier speeds \[linear, rotary\] from eq. (1): ω_c = (ω_a + ω_b)/2 \[rad/s\].
    pub fn carrier_speeds(&self, r: ScopeRates) -> [f64; 2] {
        let t = self.tip_speeds(r);
        [0.5 * (t[0] + t[1]), 0.5 * (t[2] + t[3])]
    }

    /// Motor shaft speeds \[linear, rotary\] = N·ω_c \[rad/s\].
    pub fn motor_speeds(&self, r: ScopeRates) -> [f64; 2] {
        let c = self.carrier_speeds(r);
        [self.gear_ratio[0] * c[0], self.gear_ratio[1] * c[1]]
    }

    /// d(motor speed)/d(scope rate): \[linear: rad/m, rotary: rad/rad\].
    pub fn motor_jacobian(&self) -> [f64; 2] {
        [
            self.gear_ratio[0] * self.cos_a / self.roller_radius_m,
            self.gear_ratio[1] * self.sin_a * self.scope_radius_m / self.roller_radius_m,
        ]
    }

    /// Inverse of [`Self::motor_speeds`] (no slip).
    pub fn scope_rates_from_motor_speeds(&self, wm: [f64; 2]) -> ScopeRates {
        let j = self.motor_jacobian();
        ScopeRates {
            v_m_s: wm[0] / j[0],
            omega_rad_s: wm[1] / j[1],
        }
    }

    /// Thrust and torque the rollers apply on the scope for motor torques \[linear, rotary\] \[N·m\]
    /// (no slip, ideal differential): the transpose of the velocity map.
    pub fn wrench_from_motor_torques(&self, tau: [f64; 2]) -> Wrench {
        let j = self.motor_jacobian();
        Wrench {
            force_n: j[0] * tau[0],
            torque_nm: j[1] * tau[1],
        }
    }

    /// Motor torques \[N·m\] that produce the wrench `w` on the scope; exact inverse of
    /// [`Self::wrench_from_motor_torques`].
    pub fn motor_torques_from_wrench(&self, w: Wrench) -> [f64; 2] {
        let j = self.motor_jacobian();
        [w.force_n / j[0], w.torque_nm / j[1]]
    }

    /// Tangential force of each roller on the scope along its rolling direction \[N\] for the
    /// given motor torques, from the equal torque split of the ideal differential.
    pub fn roller_forces_from_motor_torques(&self, tau: [f64; 2]) -> [f64; 4] {
        let mut f = [0.0; 4];
        for (i, fi) in f.iter_mut().enumerate() {
            let u = ROLLERS[i].unit as usize;
            let tip_torque = 0.5 * self.gear_ratio[u] * tau[u];
            *fi = ROLLERS[i].kappa * tip_torque / self.roller_radius_m;
        }
        f
    }

    /// Resultant wrench on the scope of tangential roller forces `f` (along each d_i) \[N\].
    pub fn wrench_from_roller_forces(&self, f: [f64; 4]) -> Wrench {
        let mut w = Wrench::default();
        for (i, fi) in f.iter().enumerate() {
            let (dz, dt) = self.direction(i);
            w.force_n += dz * fi;
            w.torque_nm += dt * self.scope_radius_m * fi;
        }
        w
    }

    /// Wrench of the roller forces of one unit only.
    pub fn unit_wrench_from_roller_forces(&self, unit: Unit, f: [f64; 4]) -> Wrench {
        let mut g = [0.0; 4];
        for i in 0..4 {
            if ROLLERS[i].unit == unit {
                g[i] = f[i];
            }
        }
        self.wrench_from_roller_forces(g)
    }
}
