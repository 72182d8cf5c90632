//! The simulated rig plant: scope, four friction rollers, two differentials, two DC motors,
//! encoders and force sensor, stepped by [`Rig::step`].
//!
//! # Model
//!
//! Generalised velocities (all SI):
//!
//! ```text
//!     u = [ v, ω, Ω_c,lin, Δ_lin, Ω_c,rot, Δ_rot ]
//! ```
//!
//! scope insertion speed and roll rate; for each unit the differential carrier speed Ω_c
//! (motor speed = N·Ω_c) and the differential's internal spin Δ, so the tip speeds are
//! `ω_a = Ω_c + Δ`, `ω_b = Ω_c − Δ` and eq. (1) `2Ω_c = ω_a + ω_b` holds by construction. The
//! mass matrix is diagonal: scope `m_s`, `J_s`; carrier `N²J_m + 2J_r`; spin `2J_r`.
//!
//! Each roller i contributes one friction row: slip speed along its rolling direction
//! `s_i = d_i·(v, r_s ω) − κ_i ρ ω_tip,i`, with a Coulomb bound on its tangential force
//! `|f_i| ≤ μ N_preload` where μ = μ_s while the roller sticks and μ_k while it slips
//! (event-based: a sticking roller starts to slip when its force saturates with a slip speed
//! above `stick_velocity_m_s`; a slipping roller sticks again once its slip speed falls below
//! it). With `axial_friction_coeff > 0` each roller gets a second row for sliding along its own
//! axis. Motor Coulomb friction is a row on the carrier, a locked motor an unbounded one.
//!
//! One step of length h is semi-implicit (backward) Euler at the velocity level: the hand
//! coupling spring–damper, motor back-EMF (via the implicit current update of
//! [`crate::motor::DcMotor::torque_law`]) and viscous terms are implicit; the friction impulses
//! are found by projected Gauss–Seidel (a small LCP); then positions are advanced with u⁺.
//! Stick is therefore exact (no regularisation stiffness), and the step is stable for any h.
//!
//! The force sensor sits beneath the whole mechanism; it sees the load the scope puts on the
//! rollers (minus the roller wrench on the scope), averaged over the sub-steps of one
//! [`Rig::step`]; reaction torques of accelerating rotors are internal to the mechanism and
//! neglected. The encoders read the true scope pose.

use serde::{Deserialize, Serialize};

use crate::config::RigConfig;
use crate::error::Result;
use crate::motor::DcMotor;
use crate::roller::{Kinematics, ScopeRates, Unit, Wrench, ROLLERS};
use crate::sensor::{scope_load_to_sensor_wrench, Encoders, ForceSensor};

const NDOF: usize = 6;

/// Number of continuous states of the rig ([`Rig::continuous_state`]).
pub const N_STATES: usize = 12;

/// Names and units of the continuous states, in the order of [`Rig::continuous_state`].
pub const STATE_NAMES: [(&str, &str); N_STATES] = [
    ("scope_depth", "m"),
    ("scope_roll", "rad"),
    ("scope_velocity", "m/s"),
    ("scope_roll_rate", "rad/s"),
    ("linear_carrier_speed", "rad/s"),
    ("linear_differential_spin", "rad/s"),
    ("rotary_carrier_speed", "rad/s"),
    ("rotary_differential_spin", "rad/s"),
    ("linear_carrier_angle", "rad"),
    ("rotary_carrier_angle", "rad"),
    ("motor_current[1]", "A"),
    ("motor_current[2]", "A"),
];

/// What the trainee's hand does during one step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum HandInput {
    /// Hand pose prescribed; it acts on the scope through the stiff hand coupling
    /// ([`crate::config::HandConfig`]). Values are those at the end of the step.
    Position {
        /// Hand insertion position \[m\].
        depth_m: f64,
        /// Hand roll angle \[rad\].
        roll_rad: f64,
        /// Hand insertion speed \[m/s\].
        v_m_s: f64,
        /// Hand roll rate \[rad/s\].
        omega_rad_s: f64,
    },
    /// Hand force and torque applied directly on the scope.
    Force {
        /// Axial force \[N\], positive pushes in.
        force_n: f64,
        /// Torque \[N·m\].
        torque_nm: f64,
    },
}

impl HandInput {
    /// The hand lets go.
    pub const RELEASED: HandInput = HandInput::Force {
        force_n: 0.0,
        torque_nm: 0.0,
    };
}

/// True mechanical state of the scope.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ScopeState {
    /// Insertion depth \[m\].
    pub depth_m: f64,
    /// Insertion speed \[m/s\].
    pub v_m_s: f64,
    /// Roll angle \[rad\].
    pub roll_rad: f64,
    /// Roll rate \[rad/s\].
    pub omega_rad_s: f64,
}

/// Everything the plant reports after a step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RigOutputs {
    /// Simulated time at the end of the step \[s\].
    pub t_s: f64,
    /// Encoder counts \[insertion, roll\].
    pub encoder_counts: [i64; 2],
    /// Raw force-sensor channels \[counts\], order Fx, Fy, Fz, Mx, My, Mz.
    pub force_raw: [i32; 6],
    /// Wrench the rollers apply on the scope, averaged over the step \[N, N·m\].
    pub roller_wrench: Wrench,
    /// Wrench of the linear unit's rollers only \[N, N·m\].
    pub linear_unit_wrench: Wrench,
    /// Wrench of the rotary unit's rollers only \[N, N·m\].
    pub rotary_unit_wrench: Wrench,
    /// Wrench the hand applies on the scope at the end of the step \[N, N·m\].
    pub hand_wrench: Wrench,
    /// True scope state.
    pub scope: ScopeState,
    /// Roller slip flags (true = kinetic friction), order as [`ROLLERS`].
    pub slipping: [bool; 4],
    /// Slip speed along each rolling direction, scope surface minus roller surface \[m/s\].
    pub slip_velocity_m_s: [f64; 4],
    /// Roller angular speeds \[rad/s\].
    pub roller_speed_rad_s: [f64; 4],
    /// Differential tip speeds \[ω_a,lin, ω_b,lin, ω_a,rot, ω_b,rot\] \[rad/s\].
    pub tip_speed_rad_s: [f64; 4],
    /// Motor shaft speeds \[linear, rotary\] \[rad/s\].
    pub motor_speed_rad_s: [f64; 2],
    /// Motor currents \[A\].
    pub motor_current_a: [f64; 2],
    /// Voltages actually applied after clamping \[V\].
    pub motor_voltage_v: [f64; 2],
}

#[derive(Debug, Clone, Copy)]
struct Row {
    g: [f64; NDOF],
    bound: f64,
    lambda: f64,
}

/// The rig plant.
#[derive(Debug, Clone)]
pub struct Rig {
    cfg: RigConfig,
    kin: Kinematics,
    /// Generalised velocities, see module docs.
    u: [f64; NDOF],
    depth_m: f64,
    roll_rad: f64,
    carrier_angle_rad: [f64; 2],
    motors: [DcMotor; 2],
    locked: [bool; 2],
    enabled: [bool; 2],
    slipping: [bool; 4],
    warm: [f64; 14],
    prev_hand: Option<(f64, f64)>,
    sensor: ForceSensor,
    encoders: Encoders,
    t_s: f64,
}

impl Rig {
    /// A rig at rest with the scope at depth 0, roll 0. Validates the configuration.
    pub fn new(cfg: &RigConfig) -> Result<Self> {
        cfg.validate()?;
        Ok(Self {
            kin: Kinematics::new(cfg),
            u: [0.0; NDOF],
            depth_m: 0.0,
            roll_rad: 0.0,
            carrier_angle_rad: [0.0; 2],
            motors: [
                DcMotor::new(cfg.motors.linear.clone()),
                DcMotor::new(cfg.motors.rotary.clone()),
            ],
            locked: [false; 2],
            enabled: [true; 2],
            slipping: [false; 4],
            warm: [0.0; 14],
            prev_hand: None,
            sensor: ForceSensor::new(&cfg.force_sensor),
            encoders: Encoders::new(&cfg.encoders, cfg.scope.radius_m()),
            t_s: 0.0,
            cfg: cfg.clone(),
        })
    }

    /// The configuration in use.
    pub fn config(&self) -> &RigConfig {
        &self.cfg
    }

    /// The no-slip kinematic/static maps of this rig.
    pub fn kinematics(&self) -> &Kinematics {
        &self.kin
    }

    /// Simulated time \[s\].
    pub fn time_s(&self) -> f64 {
        self.t_s
    }

    /// True scope state.
    pub fn scope_state(&self) -> ScopeState {
        ScopeState {
            depth_m: self.depth_m,
            v_m_s: self.u[0],
            roll_rad: self.roll_rad,
            omega_rad_s: self.u[1],
        }
    }

    /// Place the scope (e.g. a trainee inserting it into the rig); rollers take the no-slip
    /// speeds of the given rates.
    pub fn set_scope_state(&mut self, s: ScopeState) {
        self.depth_m = s.depth_m;
        self.roll_rad = s.roll_rad;
        let r = ScopeRates {
            v_m_s: s.v_m_s,
            omega_rad_s: s.omega_rad_s,
        };
        let tips = self.kin.tip_speeds(r);
        self.u = [
            s.v_m_s,
            s.omega_rad_s,
            0.5 * (tips[0] + tips[1]),
            0.5 * (tips[0] - tips[1]),
            if self.locked[1] {
                0.0
            } else {
                0.5 * (tips[2] + tips[3])
            },
            0.5 * (tips[2] - tips[3]),
        ];
        if self.locked[0] {
            self.u[2] = 0.0;
        }
        self.prev_hand = None;
    }

    /// The continuous state, named by [`STATE_NAMES`]: scope depth and roll, the generalised
    /// velocities u (module docs), the two carrier angles and the two motor currents. The
    /// rollers' stick/slip flags, the friction solver's warm start and the hand memory are
    /// not in it.
    pub fn continuous_state(&self) -> [f64; N_STATES] {
        let u = &self.u;
        [
            self.depth_m,
            self.roll_rad,
            u[0],
            u[1],
            u[2],
            u[3],
            u[4],
            u[5],
            self.carrier_angle_rad[0],
            self.carrier_angle_rad[1],
            self.motors[0].current_a,
            self.motors[1].current_a,
        ]
    }

    /// Replaces the continuous state (layout of [`Self::continuous_state`]); everything else
    /// is kept. A locked motor's carrier stays at rest.
    pub fn set_continuous_state(&mut self, x: &[f64; N_STATES]) {
        self.depth_m = x[0];
        self.roll_rad = x[1];
        self.u.copy_from_slice(&x[2..8]);
        for k in 0..2 {
            if self.locked[k] {
                self.u[2 + 2 * k] = 0.0;
            }
        }
        self.carrier_angle_rad = [x[8], x[9]];
        self.motors[0].current_a = x[10];
        self.motors[1].current_a = x[11];
    }

    /// Lock (brake) or release a motor shaft.
    pub fn lock_motor(&mut self, unit: Unit, locked: bool) {
        self.locked[unit as usize] = locked;
        if locked {
            self.u[2 + 2 * unit as usize] = 0.0;
        }
    }

    /// Energise (true, default) or open-circuit (false: zero current, no torque, no back-EMF
    /// braking) the motors \[linear, rotary\], as the rig's H-bridges do on enable/disable.
    pub fn set_motor_enabled(&mut self, enabled: [bool; 2]) {
        self.enabled = enabled;
    }

    /// Advance the plant by `dt` \[s\] (sub-stepped to `plant.max_step_s`) with the motor
    /// terminal voltages \[linear, rotary\] \[V\] (clamped to the supply) and the hand input.
    pub fn step(&mut self, dt: f64, motor_voltages: [f64; 2], hand: HandInput) -> RigOutputs {
        let v = [
            DcMotor::clamp_voltage(&self.cfg.motors.linear, motor_voltages[0]),
            DcMotor::clamp_voltage(&self.cfg.motors.rotary, motor_voltages[1]),
        ];
        let n = (dt / self.cfg.plant.max_step_s).ceil().max(1.0) as usize;
        let h = dt / n as f64;
        let start_hand = match (hand, self.prev_hand) {
            (HandInput::Position { .. }, Some(p)) => Some(p),
            (
                HandInput::Position {
                    depth_m, roll_rad, ..
                },
                None,
            ) => Some((depth_m, roll_rad)),
            _ => None,
        };
        let mut acc = [Wrench::default(); 3];
        let mut slip_v = [0.0; 4];
        for k in 0..n {
            let frac = (k + 1) as f64 / n as f64;
            let sub_hand = match (hand, start_hand) {
                (
                    HandInput::Position {
                        depth_m,
                        roll_rad,
                        v_m_s,
                        omega_rad_s,
                    },
                    Some((x0, r0)),
                ) => HandInput::Position {
                    depth_m: x0 + (depth_m - x0) * frac,
                    roll_rad: r0 + (roll_rad - r0) * frac,
                    v_m_s,
                    omega_rad_s,
                },
                (h, _) => h,
            };
            let (w, s) = self.substep(h, v, sub_hand);
            for j in 0..3 {
                acc[j] = acc[j] + w[j];
            }
            slip_v = s;
        }
        let inv_n = 1.0 / n as f64;
        let avg = acc.map(|w| Wrench {
            force_n: w.force_n * inv_n,
            torque_nm: w.torque_nm * inv_n,
        });
        self.prev_hand = match hand {
            HandInput::Position {
                depth_m, roll_rad, ..
            } => Some((depth_m, roll_rad)),
            HandInput::Force { .. } => None,
        };
        let hand_wrench = self.hand_wrench(hand);
        let sensor_w =
            scope_load_to_sensor_wrench(-avg[0], self.cfg.force_sensor.scope_axis_height_m);
        let force_raw = self.sensor.measure(&sensor_w);
        let tips = self.tip_speeds();
        RigOutputs {
            t_s: self.t_s,
            encoder_counts: self.encoders.counts(self.depth_m, self.roll_rad),
            force_raw,
            roller_wrench: avg[0],
            linear_unit_wrench: avg[1],
            rotary_unit_wrench: avg[2],
            hand_wrench,
            scope: self.scope_state(),
            slipping: self.slipping,
            slip_velocity_m_s: slip_v,
            roller_speed_rad_s: [0, 1, 2, 3].map(|i| ROLLERS[i].kappa * tips[i]),
            tip_speed_rad_s: tips,
            motor_speed_rad_s: [
                self.kin.gear_ratio[0] * self.u[2],
                self.kin.gear_ratio[1] * self.u[4],
            ],
            motor_current_a: [self.motors[0].current_a, self.motors[1].current_a],
            motor_voltage_v: v,
        }
    }

    fn tip_speeds(&self) -> [f64; 4] {
        [
            self.u[2] + self.u[3],
            self.u[2] - self.u[3],
            self.u[4] + self.u[5],
            self.u[4] - self.u[5],
        ]
    }

    fn hand_wrench(&self, hand: HandInput) -> Wrench {
        match hand {
            HandInput::Position {
                depth_m,
                roll_rad,
                v_m_s,
                omega_rad_s,
            } => {
                let hc = &self.cfg.hand;
                Wrench {
                    force_n: hc.stiffness_n_per_m * (depth_m - self.depth_m)
                        + hc.damping_n_s_per_m * (v_m_s - self.u[0]),
                    torque_nm: hc.roll_stiffness_nm_per_rad * (roll_rad - self.roll_rad)
                        + hc.roll_damping_nm_s_per_rad * (omega_rad_s - self.u[1]),
                }
            }
            HandInput::Force { force_n, torque_nm } => Wrench { force_n, torque_nm },
        }
    }

    /// One implicit sub-step. Returns the \[all, linear unit, rotary unit\] roller wrenches on
    /// the scope and the roller slip speeds.
    fn substep(&mut self, h: f64, volts: [f64; 2], hand: HandInput) -> ([Wrench; 3], [f64; 4]) {
        let c = &self.cfg;
        let kin = self.kin;
        let rs = kin.scope_radius_m;
        let rho = kin.roller_radius_m;
        let jr = c.rollers.inertia_kg_m2;

        // --- implicit diagonal "mass" and momentum-plus-impulse of the free motion ---
        let mut m_eff = [0.0; NDOF];
        let mut p = [0.0; NDOF];
        let (m_s, j_s) = (c.scope.mass_kg, c.scope.roll_inertia_kg_m2);
        m_eff[0] = m_s + h * c.scope.insertion_damping_n_s_per_m;
        m_eff[1] = j_s + h * c.scope.roll_damping_nm_s_per_rad;
        p[0] = m_s * self.u[0];
        p[1] = j_s * self.u[1];
        match hand {
            HandInput::Position {
                depth_m,
                roll_rad,
                v_m_s,
                omega_rad_s,
            } => {
                let hc = &c.hand;
                m_eff[0] += h * hc.damping_n_s_per_m + h * h * hc.stiffness_n_per_m;
                p[0] += h
                    * (hc.stiffness_n_per_m * (depth_m - self.depth_m)
                        + hc.damping_n_s_per_m * v_m_s);
                m_eff[1] += h * hc.roll_damping_nm_s_per_rad + h * h * hc.roll_stiffness_nm_per_rad;
                p[1] += h
                    * (hc.roll_stiffness_nm_per_rad * (roll_rad - self.roll_rad)
                        + hc.roll_damping_nm_s_per_rad * omega_rad_s);
            }
            HandInput::Force { force_n, torque_nm } => {
                p[0] += h * force_n;
                p[1] += h * torque_nm;
            }
        }
        for un in 0..2 {
            let mp = &self.motors[un].params;
            let n = mp.gear_ratio;
            let (drive, damp) = if self.enabled[un] {
                self.motors[un].torque_law(h, volts[un])
            } else {
                (0.0, 0.0)
            };
            let mc = n * n * mp.rotor_inertia_kg_m2 + 2.0 * jr;
            m_eff[2 + 2 * un] = mc + h * n * n * (damp + mp.viscous_friction_nm_s_per_rad);
            p[2 + 2 * un] = mc * self.u[2 + 2 * un] + h * n * drive;
            m_eff[3 + 2 * un] = 2.0 * jr;
            p[3 + 2 * un] = 2.0 * jr * self.u[3 + 2 * un];
        }
        let inv_m = m_eff.map(|m| 1.0 / m);
        let mut u = [0.0; NDOF];
        for i in 0..NDOF {
            u[i] = p[i] * inv_m[i];
        }

        // --- friction / constraint rows ---
        let mut rows: [Row; 14] = [Row {
            g: [0.0; NDOF],
            bound: 0.0,
            lambda: 0.0,
        }; 14];
        let mut active = [false; 14];
        let preload = c.rollers.preload_n;
        for (i, r) in ROLLERS.iter().enumerate() {
            let un = r.unit as usize;
            let (dz, dt) = kin.direction(i);
            let mut g = [0.0; NDOF];
            g[0] = dz;
            g[1] = dt * rs;
            g[2 + 2 * un] = -r.kappa * rho;
            g[3 + 2 * un] = -r.kappa * rho * r.tip;
            let mu = if self.slipping[i] {
                c.rollers.kinetic_friction_coeff
            } else {
                c.rollers.static_friction_coeff
            };
            rows[i] = Row {
                g,
                bound: mu * preload * h,
                lambda: self.warm[i],
            };
            active[i] = true;
            if c.rollers.axial_friction_coeff > 0.0 {
                let mut ga = [0.0; NDOF];
                ga[0] = -r.sigma * kin.sin_a;
                ga[1] = kin.cos_a * rs;
                rows[4 + i] = Row {
                    g: ga,
                    bound: c.rollers.axial_friction_coeff * preload * h,
                    lambda: self.warm[4 + i],
                };
                active[4 + i] = true;
            }
        }
        for un in 0..2 {
            let mp = &self.motors[un].params;
            let mut g = [0.0; NDOF];
            g[2 + 2 * un] = 1.0;
            if self.locked[un] {
                rows[8 + un] = Row {
                    g,
                    bound: f64::INFINITY,
                    lambda: self.warm[8 + un],
                };
                active[8 + un] = true;
            } else if mp.coulomb_friction_nm > 0.0 {
                rows[10 + un] = Row {
                    g,
                    bound: mp.gear_ratio * mp.coulomb_friction_nm * h,
                    lambda: self.warm[10 + un],
                };
                active[10 + un] = true;
            }
        }
        // Warm start.
        for (j, row) in rows.iter_mut().enumerate() {
            if !active[j] {
                continue;
            }
            row.lambda = row.lambda.clamp(-row.bound, row.bound);
            for d in 0..NDOF {
                u[d] += inv_m[d] * row.g[d] * row.lambda;
            }
        }
        let diag: [f64; 14] = std::array::from_fn(|j| {
            (0..NDOF)
                .map(|d| rows[j].g[d] * rows[j].g[d] * inv_m[d])
                .sum()
        });
        for _ in 0..c.plant.solver_iterations {
            let mut change = 0.0f64;
            for j in 0..14 {
                if !active[j] {
                    continue;
                }
                let row = &mut rows[j];
                let vel: f64 = (0..NDOF).map(|d| row.g[d] * u[d]).sum();
                let new = (row.lambda - vel / diag[j]).clamp(-row.bound, row.bound);
                let dl = new - row.lambda;
                if dl != 0.0 {
                    row.lambda = new;
                    for d in 0..NDOF {
                        u[d] += inv_m[d] * row.g[d] * dl;
                    }
                }
                change = change.max(dl.abs());
            }
            if change < 1e-15 {
                break;
            }
        }

        // --- results ---
        let mut w = [Wrench::default(); 3];
        let mut slip = [0.0; 4];
        for j in 0..8 {
            if !active[j] {
                continue;
            }
            let f = Wrench {
                force_n: rows[j].g[0] * rows[j].lambda / h,
                torque_nm: rows[j].g[1] * rows[j].lambda / h,
            };
            w[0] = w[0] + f;
            w[1 + ROLLERS[j % 4].unit as usize] = w[1 + ROLLERS[j % 4].unit as usize] + f;
        }
        let vstick = c.rollers.stick_velocity_m_s;
        for i in 0..4 {
            let s: f64 = (0..NDOF).map(|d| rows[i].g[d] * u[d]).sum();
            slip[i] = s;
            let saturated = rows[i].lambda.abs() >= rows[i].bound * (1.0 - 1e-9);
            if self.slipping[i] {
                if s.abs() < vstick {
                    self.slipping[i] = false;
                }
            } else if saturated && s.abs() > vstick {
                self.slipping[i] = true;
            }
        }
        for j in 0..14 {
            self.warm[j] = if active[j] { rows[j].lambda } else { 0.0 };
        }
        for un in 0..2 {
            let n = self.motors[un].params.gear_ratio;
            if self.enabled[un] {
                self.motors[un].advance_current(h, volts[un], n * u[2 + 2 * un]);
            } else {
                self.motors[un].current_a = 0.0;
            }
            self.carrier_angle_rad[un] += h * u[2 + 2 * un];
        }
        self.u = u;
        self.depth_m += h * u[0];
        self.roll_rad += h * u[1];
        self.t_s += h;
        (w, slip)
    }
}
