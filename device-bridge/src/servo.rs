//! Servo and controller library (paper §4): free, elastic and impedance modes.
//!
//! # The paper's control, as implemented
//!
//! "The control system gets force information from the force sensor and calculates the value
//! of the theoretical position of the endoscope. Then it compares the theoretical position
//! with the current position measured, and decides what output voltage to supply." Here the
//! *model* is a virtual scope of mass m_v and damping b_v driven by the measured load F (the
//! push of the trainee, read by the six-axis sensor) and by the virtual environment:
//!
//! ```text
//!     m_v·ẍ_t + b_v·ẋ_t + F_env(x_t, ẋ_t) = F                      (admittance model)
//!     F_cmd = K_p·e + K_i·∫e dt + K_d·(ẋ_t − ẋ),  e = x_t − x      (PID position loop)
//!     V     = R·τ/k_t + k_e·ω_m,   τ = Jᵀ⁻¹·F_cmd                   (actuation, see [`Actuation`])
//! ```
//!
//! integrated with implicit Euler at the servo rate. The error e is clamped to
//! `max_position_error_m`, the output to a fraction of the rollers' static traction, and the
//! integral is held while the output saturates (anti-windup), so that after the rollers slip
//! the scope is brought back gently instead of at full force. **Free mode**: F_env = 0, so the scope
//! follows the hand and the reactive force stays at b_v·v + m_v·a ≈ 0. **Elastic mode**: a
//! Kelvin–Voigt wall acting beyond the contact depth x_c only, `F_env = k·(x_t − x_c) + b_c·ẋ_t`
//! with b_c = 2ζ√(k·m_v): in equilibrium `F = k·(x − x_c)`, and after the hand
//! lets go the model relaxes to x_c and the servo drives the scope back to where contact began
//! (an over-damped wall, ζ ≥ 1 counting the scope mass, avoids crossing x_c with speed and coasting on in free space). Roll works the same way with its own gains.
//!
//! **Impedance mode** renders a force computed by the endoscope model directly on the motors:
//! `F_cmd = F0 + ∂F/∂x·(x − x0) + ∂F/∂θ·(θ − θ0) − (B + b)·ẋ_f`, where the local linear model
//! ([`LocalModel`]) is refreshed whenever the (slower) physics delivers one and evaluated at
//! every servo tick, so the force loop runs at the servo rate (≥ 1 kHz) regardless of the
//! physics rate. `ẋ_f` is the low-pass-filtered encoder velocity, B the model's own damping,
//! and b the added damping chosen from the sampled-wall passivity condition (Colgate & Brown)
//! `b > K·T/2 + |B|` with K the local stiffness |∂F/∂x| and T the servo period: see
//! [`passivity_damping_bound`].
//!
//! **Model mode** is the paper's loop with the full VES model as "the model": the measured
//! load drives a force-driven endoscope *outside* the servo (the bridge's physics thread, or
//! the co-simulation master wiring `VesController.fmu`'s `thrust_force` to `VesEndoscope`),
//! whose depth and roll come back through [`Servo::set_model_position`] as the theoretical
//! position x_t (minus the model pose at mode entry plus the measured pose then, so the rig's
//! zeroed encoders and the model's initial insertion agree); ẋ_t is the difference quotient of
//! successive model poses; the PID loop above turns x_t − x into the roller wrench.

use serde::{Deserialize, Serialize};

use crate::config::{MotorConfig, RigConfig, ServoConfig};
use crate::error::Result;
use crate::motor::DcMotor;
use crate::roller::{Kinematics, ScopeRates, Wrench};

/// Minimum added damping for a passive sampled virtual wall: `K·T/2 + |B|`
/// (Colgate & Brown), with K the wall stiffness \[N/m or N·m/rad\], T the sample period \[s\] and B
/// the model's own (possibly negative) damping \[N·s/m or N·m·s/rad\].
#[must_use]
pub fn passivity_damping_bound(stiffness: f64, period_s: f64, model_damping: f64) -> f64 {
    stiffness.abs() * period_s / 2.0 + model_damping.abs()
}

/// First-order low-pass filter y' = (x − y)·2πf_c, discretised exactly for a fixed step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowPass {
    alpha: f64,
    y: Option<f64>,
}

impl LowPass {
    /// Filter with cut-off `cutoff_hz` sampled every `dt_s`.
    pub fn new(cutoff_hz: f64, dt_s: f64) -> Self {
        Self {
            alpha: 1.0 - (-std::f64::consts::TAU * cutoff_hz * dt_s).exp(),
            y: None,
        }
    }

    /// Feed one sample; the first sample initialises the output.
    pub fn update(&mut self, x: f64) -> f64 {
        let y = match self.y {
            None => x,
            Some(y) => y + self.alpha * (x - y),
        };
        self.y = Some(y);
        y
    }

    /// Current output (0 before the first sample).
    pub fn value(&self) -> f64 {
        self.y.unwrap_or(0.0)
    }

    /// Forget the state.
    pub fn reset(&mut self) {
        self.y = None;
    }
}

/// Velocity from successive quantised positions: finite difference, then [`LowPass`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityEstimator {
    filter: LowPass,
    last: Option<(f64, f64)>,
}

impl VelocityEstimator {
    /// Estimator with the given cut-off \[Hz\] at the nominal sample period \[s\].
    pub fn new(cutoff_hz: f64, dt_s: f64) -> Self {
        Self {
            filter: LowPass::new(cutoff_hz, dt_s),
            last: None,
        }
    }

    /// Feed position `x` at time `t_s`; returns the filtered velocity.
    pub fn update(&mut self, t_s: f64, x: f64) -> f64 {
        if let Some((t0, x0)) = self.last {
            let dt = t_s - t0;
            if dt > 0.0 {
                self.filter.update((x - x0) / dt);
            }
        } else {
            self.filter.update(0.0);
        }
        self.last = Some((t_s, x));
        self.filter.value()
    }
}

/// What the host knows about the scope after one rig frame, in SI.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Measurement {
    /// Rig time of the frame \[s\].
    pub t_s: f64,
    /// Insertion depth from the encoder, relative to start-up zero \[m\].
    pub depth_m: f64,
    /// Roll from the encoder, relative to start-up zero \[rad\].
    pub roll_rad: f64,
    /// Filtered insertion speed \[m/s\].
    pub v_m_s: f64,
    /// Filtered roll rate \[rad/s\].
    pub omega_rad_s: f64,
    /// Filtered load of the scope on the mechanism (≈ the trainee's push and twist) \[N, N·m\].
    pub load: Wrench,
}

/// A physics update linearised about (depth_m, roll_rad): the wrench the virtual colon exerts
/// on the scope at the handle (positive force pushes the scope *in*; a wall resisting insertion
/// gives a negative force and a negative ∂F/∂depth), with its directional derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct LocalModel {
    /// Model time of the update \[s\] (same clock as the servo's `now`).
    pub t_s: f64,
    /// Depth the model was evaluated at \[m\].
    pub depth_m: f64,
    /// Roll the model was evaluated at \[rad\].
    pub roll_rad: f64,
    /// Axial force on the scope F0 \[N\].
    pub force_n: f64,
    /// Torque on the scope T0 \[N·m\].
    pub torque_nm: f64,
    /// ∂F/∂depth \[N/m\].
    pub dF_ddepth: f64,
    /// ∂F/∂roll \[N/rad\].
    pub dF_droll: f64,
    /// ∂T/∂depth \[N·m/m\].
    pub dT_ddepth: f64,
    /// ∂T/∂roll \[N·m/rad\].
    pub dT_droll: f64,
    /// The model's own insertion damping B, rendered as −B·v \[N·s/m\] (0 if none).
    pub damping_n_s_per_m: f64,
    /// The model's own roll damping, rendered as −B_r·ω \[N·m·s/rad\] (0 if none).
    pub roll_damping_nm_s_per_rad: f64,
}

impl LocalModel {
    /// F(x) = F0 + ∂F/∂x·(x − x0) + ∂F/∂θ·(θ − θ0), and the same for T (stiffness part only).
    #[must_use]
    pub fn evaluate(&self, depth_m: f64, roll_rad: f64) -> Wrench {
        let dx = depth_m - self.depth_m;
        let dr = roll_rad - self.roll_rad;
        Wrench {
            force_n: self.force_n + self.dF_ddepth * dx + self.dF_droll * dr,
            torque_nm: self.torque_nm + self.dT_ddepth * dx + self.dT_droll * dr,
        }
    }

    /// Local insertion stiffness K = |∂F/∂depth| \[N/m\].
    pub fn insertion_stiffness(&self) -> f64 {
        self.dF_ddepth.abs()
    }

    /// Local roll stiffness |∂T/∂roll| \[N·m/rad\].
    pub fn roll_stiffness(&self) -> f64 {
        self.dT_droll.abs()
    }
}

/// A source of haptic physics: the FMU adaptor implements this later.
pub trait HapticModel {
    /// Advance/evaluate the model at the measured pose and time; return its local linear model.
    fn update(&mut self, depth_m: f64, roll_rad: f64, t_s: f64) -> Result<LocalModel>;
}

/// Analytic virtual wall: `F = −k·(x − x_wall)` for x > x_wall, else 0 (torque: optional
/// torsional spring about `roll_center_rad`). For tests and bring-up.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpringWall {
    /// Wall depth \[m\].
    pub wall_depth_m: f64,
    /// Wall stiffness \[N/m\].
    pub stiffness_n_per_m: f64,
    /// Torsional stiffness \[N·m/rad\] (0: no roll resistance).
    pub roll_stiffness_nm_per_rad: f64,
    /// Centre of the torsional spring \[rad\].
    pub roll_center_rad: f64,
    /// Number of updates served (for multirate tests).
    pub updates: u64,
}

impl SpringWall {
    /// Wall at `wall_depth_m` with stiffness `k` \[N/m\] and no roll spring.
    pub fn new(wall_depth_m: f64, k: f64) -> Self {
        Self {
            wall_depth_m,
            stiffness_n_per_m: k,
            roll_stiffness_nm_per_rad: 0.0,
            roll_center_rad: 0.0,
            updates: 0,
        }
    }

    /// Exact force at `depth_m` \[N\].
    pub fn force_at(&self, depth_m: f64) -> f64 {
        if depth_m > self.wall_depth_m {
            -self.stiffness_n_per_m * (depth_m - self.wall_depth_m)
        } else {
            0.0
        }
    }
}

impl HapticModel for SpringWall {
    fn update(&mut self, depth_m: f64, roll_rad: f64, t_s: f64) -> Result<LocalModel> {
        self.updates += 1;
        let inside = depth_m > self.wall_depth_m;
        Ok(LocalModel {
            t_s,
            depth_m,
            roll_rad,
            force_n: self.force_at(depth_m),
            torque_nm: -self.roll_stiffness_nm_per_rad * (roll_rad - self.roll_center_rad),
            dF_ddepth: if inside { -self.stiffness_n_per_m } else { 0.0 },
            dF_droll: 0.0,
            dT_ddepth: 0.0,
            dT_droll: -self.roll_stiffness_nm_per_rad,
            damping_n_s_per_m: 0.0,
            roll_damping_nm_s_per_rad: 0.0,
        })
    }
}

/// Parameters of the elastic mode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ElasticParams {
    /// Depth at which the scope touches the virtual colon \[m\].
    pub contact_depth_m: f64,
    /// Virtual spring stiffness beyond the contact \[N/m\].
    pub stiffness_n_per_m: f64,
    /// Optional torsional spring about the roll at mode entry \[N·m/rad\] (0: free roll).
    pub roll_stiffness_nm_per_rad: f64,
}

/// Servo operating mode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum ServoMode {
    /// No contact: render zero force.
    Free,
    /// Virtual spring beyond a contact depth.
    Elastic(ElasticParams),
    /// Render the [`LocalModel`] wrench with passivity damping.
    Impedance,
    /// The paper's §4.1 loop with an external, force-driven model: the theoretical position
    /// is the model's depth/roll ([`Servo::set_model_position`]), offset so that it equals the
    /// measured pose at mode entry; the PID position loop drives the scope to it.
    Model,
}

/// Virtual environment seen by one admittance axis.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Env {
    None,
    /// Wall at `x_c`: a Kelvin–Voigt element acting while x > x_c only.
    Wall {
        x_c: f64,
        k: f64,
        b: f64,
    },
    /// Two-sided spring about `x_c`.
    Spring {
        x_c: f64,
        k: f64,
        b: f64,
    },
}

/// One axis of the admittance (model) + PID position servo.
#[derive(Debug, Clone, Copy, PartialEq)]
struct AdmittanceAxis {
    e_max: f64,
    u_max: f64,
    m: f64,
    b: f64,
    kp: f64,
    ki: f64,
    kd: f64,
    i_lim: f64,
    x_t: f64,
    v_t: f64,
    integ: f64,
}

impl AdmittanceAxis {
    fn resync(&mut self, x: f64, v: f64) {
        self.x_t = x;
        self.v_t = v;
        self.integ = 0.0;
    }

    /// Advance the model by `h` with measured load `f`, then the PID on (x, v).
    fn step(&mut self, h: f64, f: f64, x: f64, v: f64, env: Env) -> f64 {
        let solve = |k: f64, bc: f64, x_c: f64| -> f64 {
            (self.m * self.v_t / h + f - k * (self.x_t - x_c)) / (self.m / h + self.b + bc + h * k)
        };
        let v_new = match env {
            Env::None => solve(0.0, 0.0, 0.0),
            Env::Spring { x_c, k, b } => solve(k, b, x_c),
            Env::Wall { x_c, k, b } => {
                // In contact while the model is beyond the contact depth. The Kelvin–Voigt force
                // may turn slightly negative during a fast release (viscous drag of the tissue):
                // that is what brings the scope to rest at x_c instead of letting it coast on.
                if self.x_t > x_c {
                    solve(k, b, x_c)
                } else {
                    let vf = solve(0.0, 0.0, 0.0);
                    if self.x_t + h * vf > x_c {
                        solve(k, b, x_c)
                    } else {
                        vf
                    }
                }
            }
        };
        self.v_t = v_new;
        self.x_t += h * v_new;
        self.pid(h, x, v)
    }

    /// The PID position loop on the theoretical position (x_t, v_t) and the measured (x, v).
    fn pid(&mut self, h: f64, x: f64, v: f64) -> f64 {
        // Error clamp: after roller slip the scope can be far from the model; a clamped error
        // brings it back at about u_max/K_d instead of slamming it at full force.
        let e = (self.x_t - x).clamp(-self.e_max, self.e_max);
        let u = self.kp * e + self.integ + self.kd * (self.v_t - v);
        // Conditional integration (anti-windup): hold the integral while the output saturates
        // in the direction the error would push it further.
        if u.abs() < self.u_max || u.signum() != e.signum() {
            self.integ = (self.integ + self.ki * e * h).clamp(-self.i_lim, self.i_lim);
        }
        (self.kp * e + self.integ + self.kd * (self.v_t - v)).clamp(-self.u_max, self.u_max)
    }
}

/// Impedance renderer: local linear model + passivity damping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpedanceRenderer {
    period_s: f64,
    margin: f64,
    min_b: f64,
    min_b_roll: f64,
    model: Option<LocalModel>,
    b: f64,
    b_roll: f64,
}

impl ImpedanceRenderer {
    /// Renderer for the servo period and damping policy of `cfg`.
    pub fn new(cfg: &ServoConfig) -> Self {
        Self {
            period_s: 1.0 / cfg.rate_hz,
            margin: cfg.passivity_margin,
            min_b: cfg.min_damping_n_s_per_m,
            min_b_roll: cfg.min_roll_damping_nm_s_per_rad,
            model: None,
            b: cfg.min_damping_n_s_per_m,
            b_roll: cfg.min_roll_damping_nm_s_per_rad,
        }
    }

    /// Adopt a new local model and recompute the rendered damping from the passivity bound.
    pub fn set_model(&mut self, m: LocalModel) {
        let (bx, br) = Self::bounds_for(&m, self.period_s);
        self.b = (self.margin * bx).max(self.min_b);
        self.b_roll = (self.margin * br).max(self.min_b_roll);
        self.model = Some(m);
    }

    fn bounds_for(m: &LocalModel, t: f64) -> (f64, f64) {
        (
            passivity_damping_bound(m.insertion_stiffness(), t, m.damping_n_s_per_m),
            passivity_damping_bound(m.roll_stiffness(), t, m.roll_damping_nm_s_per_rad),
        )
    }

    /// The current local model, if any.
    pub fn model(&self) -> Option<&LocalModel> {
        self.model.as_ref()
    }

    /// Passivity bounds (K·T/2 + |B|) \[insertion N·s/m, roll N·m·s/rad\] for the current model.
    pub fn passivity_bound(&self) -> (f64, f64) {
        self.model
            .map(|m| Self::bounds_for(&m, self.period_s))
            .unwrap_or((0.0, 0.0))
    }

    /// Added damping actually rendered \[insertion N·s/m, roll N·m·s/rad\].
    pub fn damping(&self) -> (f64, f64) {
        (self.b, self.b_roll)
    }

    /// Wrench the rollers should exert on the scope now.
    pub fn render(&self, meas: &Measurement) -> Wrench {
        let Some(m) = self.model else {
            return Wrench::default();
        };
        let w = m.evaluate(meas.depth_m, meas.roll_rad);
        Wrench {
            force_n: w.force_n - (m.damping_n_s_per_m + self.b) * meas.v_m_s,
            torque_nm: w.torque_nm - (m.roll_damping_nm_s_per_rad + self.b_roll) * meas.omega_rad_s,
        }
    }
}

/// The servo: mode logic on top of two admittance axes and the impedance renderer. Output is
/// the wrench the rollers should apply on the scope; [`Actuation`] turns it into volts.
#[derive(Debug, Clone, PartialEq)]
pub struct Servo {
    cfg: ServoConfig,
    mode: ServoMode,
    lin: AdmittanceAxis,
    rot: AdmittanceAxis,
    roll_center_rad: f64,
    imp: ImpedanceRenderer,
    synced: bool,
    traction_limit: Wrench,
    model_pos: Option<ModelPosition>,
    model_rate: (f64, f64),
    model_offset: Option<(f64, f64)>,
}

/// A pose of the external model ([`ServoMode::Model`]), in the model's own coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ModelPosition {
    /// Model time \[s\].
    pub t_s: f64,
    /// Model insertion depth \[m\].
    pub depth_m: f64,
    /// Model roll \[rad\].
    pub roll_rad: f64,
}

impl Servo {
    /// A servo in free mode. The position-loop output is limited to `traction_fraction` of the
    /// rollers' static traction (thrust 2·cos α·μ_s·N, torque 2·sin α·r_s·μ_s·N) so the motors
    /// themselves never break the rollers loose.
    pub fn new(rig: &RigConfig) -> Self {
        let cfg = &rig.servo;
        let r = &rig.rollers;
        let a = r.axis_angle_deg.to_radians();
        let traction = 2.0 * r.static_friction_coeff * r.preload_n;
        let f_lim = (cfg.traction_fraction * traction * a.cos()).max(1e-3);
        let t_lim = (cfg.traction_fraction * traction * a.sin() * rig.scope.radius_m()).max(1e-6);
        let lin = AdmittanceAxis {
            e_max: cfg.max_position_error_m,
            u_max: f_lim,
            m: cfg.virtual_mass_kg,
            b: cfg.virtual_damping_n_s_per_m,
            kp: cfg.kp_n_per_m,
            ki: cfg.ki_n_per_m_s,
            kd: cfg.kd_n_s_per_m,
            i_lim: cfg.integral_limit_n,
            x_t: 0.0,
            v_t: 0.0,
            integ: 0.0,
        };
        let rot = AdmittanceAxis {
            e_max: cfg.max_roll_error_rad,
            u_max: t_lim,
            m: cfg.virtual_roll_inertia_kg_m2,
            b: cfg.virtual_roll_damping_nm_s_per_rad,
            kp: cfg.kp_nm_per_rad,
            ki: cfg.ki_nm_per_rad_s,
            kd: cfg.kd_nm_s_per_rad,
            i_lim: cfg.integral_limit_nm,
            ..lin
        };
        Self {
            cfg: cfg.clone(),
            mode: ServoMode::Free,
            lin,
            rot,
            roll_center_rad: 0.0,
            imp: ImpedanceRenderer::new(cfg),
            synced: false,
            traction_limit: Wrench {
                force_n: f_lim,
                torque_nm: t_lim,
            },
            model_pos: None,
            model_rate: (0.0, 0.0),
            model_offset: None,
        }
    }

    /// Output limit of the position loop \[N, N·m\] (fraction of the static roller traction).
    pub fn traction_limit(&self) -> Wrench {
        self.traction_limit
    }

    /// Current mode.
    pub fn mode(&self) -> ServoMode {
        self.mode
    }

    /// Switch mode; the model state is re-synchronised bumplessly at the next update.
    pub fn set_mode(&mut self, mode: ServoMode) {
        if mode != self.mode {
            self.mode = mode;
            self.synced = false;
        }
    }

    /// Re-synchronise the theoretical position to the measurement at the next update (call on
    /// enable or after a fault reset).
    pub fn resync(&mut self) {
        self.synced = false;
    }

    /// Feed a physics update (used in impedance mode).
    pub fn set_local_model(&mut self, m: LocalModel) {
        self.imp.set_model(m);
    }

    /// Feed the external model's pose (used in [`ServoMode::Model`]): depth \[m\] and roll
    /// \[rad\] at model time `t_s`, in the model's coordinates (e.g. the force-driven
    /// endoscope's `insertion_depth_actual` / `roll_angle_actual`). The model's rates (for the
    /// loop's D term) are the difference quotients between successive poses.
    pub fn set_model_position(&mut self, t_s: f64, depth_m: f64, roll_rad: f64) {
        if let Some(p) = self.model_pos {
            let dt = t_s - p.t_s;
            if dt > 0.0 {
                self.model_rate = ((depth_m - p.depth_m) / dt, (roll_rad - p.roll_rad) / dt);
            }
        }
        self.model_pos = Some(ModelPosition {
            t_s,
            depth_m,
            roll_rad,
        });
    }

    /// The last model pose fed with [`Servo::set_model_position`].
    pub fn model_position(&self) -> Option<ModelPosition> {
        self.model_pos
    }

    /// Model mode: measured pose minus model pose latched at mode entry \[m, rad\] (the
    /// theoretical position is model pose + offset), once latched.
    pub fn model_offset(&self) -> Option<(f64, f64)> {
        self.model_offset
    }

    /// The impedance renderer (damping bound, current model).
    pub fn impedance(&self) -> &ImpedanceRenderer {
        &self.imp
    }

    /// Theoretical (model) depth x_t \[m\] and roll \[rad\].
    pub fn theoretical_position(&self) -> (f64, f64) {
        (self.lin.x_t, self.rot.x_t)
    }

    /// One servo tick of length `h` \[s\]: the wrench the rollers should exert on the scope.
    pub fn update(&mut self, meas: &Measurement, h: f64) -> Wrench {
        if !self.synced {
            self.lin.resync(meas.depth_m, meas.v_m_s);
            self.rot.resync(meas.roll_rad, meas.omega_rad_s);
            self.roll_center_rad = meas.roll_rad;
            self.model_offset = None;
            self.synced = true;
        }
        let zeta = self.cfg.elastic_damping_ratio;
        let (env_l, env_r) = match self.mode {
            ServoMode::Impedance => return self.imp.render(meas),
            ServoMode::Model => return self.model_update(meas, h),
            ServoMode::Free => (Env::None, Env::None),
            ServoMode::Elastic(p) => {
                let bl = 2.0 * zeta * (p.stiffness_n_per_m * self.lin.m).sqrt();
                let br = 2.0 * zeta * (p.roll_stiffness_nm_per_rad * self.rot.m).sqrt();
                (
                    Env::Wall {
                        x_c: p.contact_depth_m,
                        k: p.stiffness_n_per_m,
                        b: bl,
                    },
                    if p.roll_stiffness_nm_per_rad > 0.0 {
                        Env::Spring {
                            x_c: self.roll_center_rad,
                            k: p.roll_stiffness_nm_per_rad,
                            b: br,
                        }
                    } else {
                        Env::None
                    },
                )
            }
        };
        Wrench {
            force_n: self
                .lin
                .step(h, meas.load.force_n, meas.depth_m, meas.v_m_s, env_l),
            torque_nm: self.rot.step(
                h,
                meas.load.torque_nm,
                meas.roll_rad,
                meas.omega_rad_s,
                env_r,
            ),
        }
    }
}

impl Servo {
    /// [`ServoMode::Model`]: theoretical position = model pose + the offset latched at mode
    /// entry (so the scope does not jump), then the PID position loop. No model pose yet:
    /// zero wrench.
    fn model_update(&mut self, meas: &Measurement, h: f64) -> Wrench {
        let Some(p) = self.model_pos else {
            return Wrench::default();
        };
        let (ox, or) = *self
            .model_offset
            .get_or_insert((meas.depth_m - p.depth_m, meas.roll_rad - p.roll_rad));
        self.lin.x_t = p.depth_m + ox;
        self.lin.v_t = self.model_rate.0;
        self.rot.x_t = p.roll_rad + or;
        self.rot.v_t = self.model_rate.1;
        Wrench {
            force_n: self.lin.pid(h, meas.depth_m, meas.v_m_s),
            torque_nm: self.rot.pid(h, meas.roll_rad, meas.omega_rad_s),
        }
    }
}

/// Wrench command → motor voltages, through the statics of [`Kinematics`] and the quasi-static
/// motor law V = R·τ/k_t + k_e·ω_m (back-EMF compensated with the motor speed implied by the
/// measured scope rates, assuming no slip).
#[derive(Debug, Clone, PartialEq)]
pub struct Actuation {
    kin: Kinematics,
    motors: [MotorConfig; 2],
}

impl Actuation {
    /// From the rig configuration.
    pub fn new(cfg: &RigConfig) -> Self {
        Self {
            kin: Kinematics::new(cfg),
            motors: [cfg.motors.linear.clone(), cfg.motors.rotary.clone()],
        }
    }

    /// Voltages \[linear, rotary\] \[V\], clamped to the supply.
    pub fn voltages(&self, cmd: Wrench, rates: ScopeRates) -> [f64; 2] {
        let tau = self.kin.motor_torques_from_wrench(cmd);
        let wm = self.kin.motor_speeds(rates);
        [0, 1].map(|i| {
            DcMotor::clamp_voltage(
                &self.motors[i],
                DcMotor::voltage_for_torque(&self.motors[i], tau[i], wm[i]),
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanism::{HandInput, Rig};

    /// Model mode closes the paper's loop around an external model: here a fake first-order
    /// "model" x_m' = (x_ref − x_m)/τ starting at 0.30 m (its own initial insertion) while the
    /// rig's zeroed encoder reads 0. At 1 kHz on the simulated rig (hand released) the scope
    /// does not jump at mode entry, follows x_m − 0.30 m within 1 mm while it moves, settles
    /// within 0.1 mm of the 20 mm step and comes to rest (stable loop, no growing oscillation).
    #[test]
    fn model_mode_tracks_an_external_first_order_model() {
        let cfg = RigConfig::default();
        let mut rig = Rig::new(&cfg).unwrap();
        let mut servo = Servo::new(&cfg);
        let act = Actuation::new(&cfg);
        servo.set_mode(ServoMode::Model);
        let dt = 1.0 / cfg.servo.rate_hz;
        let (x0, step, tau) = (0.30, 0.02, 0.2);
        let mut x_m = x0;
        let mut meas = Measurement::default();
        let mut max_err: f64 = 0.0;
        let mut first_wrench = None;
        let mut late_speed: f64 = 0.0;
        for k in 0..3000 {
            let t = k as f64 * dt;
            if t >= 0.1 {
                x_m += dt * (x0 + step - x_m) / tau;
            }
            servo.set_model_position(t, x_m, 0.0);
            let w = servo.update(&meas, dt);
            first_wrench.get_or_insert(w);
            let volts = act.voltages(
                w,
                ScopeRates {
                    v_m_s: meas.v_m_s,
                    omega_rad_s: meas.omega_rad_s,
                },
            );
            let o = rig.step(dt, volts, HandInput::RELEASED);
            meas = Measurement {
                t_s: t + dt,
                depth_m: o.scope.depth_m,
                roll_rad: o.scope.roll_rad,
                v_m_s: o.scope.v_m_s,
                omega_rad_s: o.scope.omega_rad_s,
                load: Wrench::default(),
            };
            if t > 0.1 {
                max_err = max_err.max((o.scope.depth_m - (x_m - x0)).abs());
            }
            if t > 2.5 {
                late_speed = late_speed.max(o.scope.v_m_s.abs());
            }
        }
        let w0 = first_wrench.unwrap();
        assert_eq!(servo.model_offset(), Some((-x0, 0.0)));
        assert!(w0.force_n.abs() < 1e-9, "bumpless entry: {w0:?}");
        let final_err = (meas.depth_m - step).abs();
        println!("model mode: max tracking error {max_err:.2e} m, final error {final_err:.2e} m, late speed {late_speed:.1e} m/s");
        assert!(max_err < 1e-3, "tracking error {max_err}");
        assert!(final_err < 1e-4, "final error {final_err}");
        assert!(late_speed < 1e-3, "not at rest: {late_speed} m/s");
    }

    /// Without a model pose, model mode commands nothing.
    #[test]
    fn model_mode_without_a_model_is_passive() {
        let cfg = RigConfig::default();
        let mut servo = Servo::new(&cfg);
        servo.set_mode(ServoMode::Model);
        let m = Measurement {
            depth_m: 0.01,
            ..Measurement::default()
        };
        assert_eq!(servo.update(&m, 1e-3), Wrench::default());
    }
}
