//! The rig plant's linear model around a steady motion, for controller design
//! (`ves linearize --rig`).
//!
//! ```text
//!  x_{k+1} = Φ(x_k, u_k)   one communication step dt of the plant from x_k, u_k held over it
//!                          (Plant::do_step: the VesRig FMU's step, hand_mode 2 = force)
//!  y_k     = g(x_k, u_k)   the outputs of that step (what VesRig reports at t_{k+1})
//!  δx_{k+1} = A δx_k + B δu_k,   δy_k = C δx_k + D δu_k      central differences at (x*, u*)
//! ```
//!
//! * x: [`Rig::continuous_state`](crate::Rig::continuous_state) ([`STATE_NAMES`](crate::mechanism::STATE_NAMES): scope depth and roll, the six
//!   generalised velocities, the carrier angles, the motor currents). Held at the operating
//!   point's: the rollers' stick/slip flags, the friction solver's warm start.
//! * u: [`INPUTS`] — the motor voltages and the hand's push and twist, named as VesRig's
//!   input variables.
//! * y: any of VesRig's Real outputs ([`REAL_OUTPUTS`]), and its Integer readings
//!   `encoder_counts[1..2]` and `force_raw[1..6]` as what they are before quantisation and
//!   noise (counts, as Reals: [`Encoders::continuous_counts`], [`ForceSensor::ideal_counts`]).
//!
//! **Operating point** ([`RigOperatingPoint`]): the scope moving steadily at `velocity_m_s`
//! under the hand's push and twist, without roll. The motor voltages that hold it come from
//! the statics (the rollers balance the hand and the scope's drag; V = R·τ/k_t + k_e·ω with
//! the motor's viscous and Coulomb friction at the shaft speed of that motion) and are refined
//! on the plant itself (secant on the settled velocity); the plant then settles for
//! [`SETTLE_S`] and its state there is x*. A motor at rest at the operating point (the rotary
//! one always, the linear one when `velocity_m_s` = 0) is held by its Coulomb friction against
//! small signals: its channel of the model is that of a stuck shaft ([`RigLinearModel::notes`]
//! says so).

use crate::config::RigConfig;
use crate::error::{BridgeError, Result};
use crate::mechanism::ScopeState;
use crate::mechanism::N_STATES;
use crate::motor::DcMotor;
use crate::plant::{HandSource, Plant, REAL_OUTPUTS};
use crate::roller::{ScopeRates, Wrench};
use crate::script::{HandScript, DEFAULT_HAND_TOML};
use crate::sensor::{scope_load_to_sensor_wrench, Encoders, ForceSensor};

/// Inputs of the model with their units: VesRig's `motor_voltage[1..2]` and `hand_force[1..2]`.
pub const INPUTS: [(&str, &str); 4] = [
    ("motor_voltage[1]", "V"),
    ("motor_voltage[2]", "V"),
    ("hand_force[1]", "N"),
    ("hand_force[2]", "N.m"),
];

/// Central-difference half-steps of the inputs: 0.1 mV, 0.1 mV, 0.1 mN, 1 µN·m.
pub const INPUT_DELTA: [f64; 4] = [1e-4, 1e-4, 1e-4, 1e-6];

/// Central-difference half-steps of the states ([`STATE_NAMES`](crate::mechanism::STATE_NAMES)): 0.1 µm and 0.1 µrad for
/// positions, 1 µm/s and 10 µrad/s for speeds, 10 µA for currents.
pub const STATE_DELTA: [f64; N_STATES] = [
    1e-7, 1e-7, 1e-6, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5, 1e-7, 1e-7, 1e-5, 1e-5,
];

/// How long the plant settles at the operating point's voltages before x* is taken \[s\].
pub const SETTLE_S: f64 = 0.5;

/// Where the rig is linearised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigOperatingPoint {
    /// Scope insertion speed \[m/s\].
    pub velocity_m_s: f64,
    /// The hand's push on the scope \[N\] (positive in).
    pub hand_force_n: f64,
    /// The hand's twist on the scope \[N·m\].
    pub hand_torque_nm: f64,
    /// Scope depth at the operating point \[m\] (the dynamics do not depend on it).
    pub depth_m: f64,
}

/// The rig's discrete-time linear model (row-major matrices, deviations from the operating
/// point).
#[derive(Debug, Clone, PartialEq)]
pub struct RigLinearModel {
    /// Sampling period = the communication step \[s\].
    pub dt: f64,
    /// Input names ([`INPUTS`]).
    pub inputs: Vec<String>,
    /// Their units.
    pub input_units: Vec<String>,
    /// Their operating values u*.
    pub u0: Vec<f64>,
    /// Output names ([`output_names`]).
    pub outputs: Vec<String>,
    /// Their units.
    pub output_units: Vec<String>,
    /// Their operating values y* = g(x*, u*).
    pub y0: Vec<f64>,
    /// The operating state x* ([`STATE_NAMES`](crate::mechanism::STATE_NAMES)).
    pub x0: Vec<f64>,
    /// A (n×n).
    pub a: Vec<Vec<f64>>,
    /// B (n×m).
    pub b: Vec<Vec<f64>>,
    /// C (p×n).
    pub c: Vec<Vec<f64>>,
    /// D (p×m).
    pub d: Vec<Vec<f64>>,
    /// What the user should know about this operating point (stuck motors, slipping rollers).
    pub notes: Vec<String>,
}

/// Every output the model can have, with its unit: [`REAL_OUTPUTS`], then the readings
/// `encoder_counts[1..2]` and `force_raw[1..6]` (counts).
pub fn output_names() -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = REAL_OUTPUTS
        .iter()
        .map(|o| (o.name.to_owned(), o.unit.to_owned()))
        .collect();
    v.extend((1..=2).map(|i| (format!("encoder_counts[{i}]"), String::new())));
    v.extend((1..=6).map(|i| (format!("force_raw[{i}]"), String::new())));
    v
}

/// The value of output `name` after the plant's last step (see the module docs).
fn output(plant: &Plant, name: &str) -> Option<f64> {
    let cfg = plant.rig.config();
    let o = &plant.out;
    if let Some(r) = REAL_OUTPUTS.iter().find(|r| r.name == name) {
        return Some((r.get)(o));
    }
    let index = |prefix: &str, n: usize| -> Option<usize> {
        let i: usize = name.strip_prefix(prefix)?.strip_suffix(']')?.parse().ok()?;
        (1..=n).contains(&i).then_some(i - 1)
    };
    if let Some(i) = index("encoder_counts[", 2) {
        let enc = Encoders::new(&cfg.encoders, cfg.scope.radius_m());
        return Some(enc.continuous_counts(o.depth_m, o.roll_rad)[i]);
    }
    let i = index("force_raw[", 6)?;
    let w = scope_load_to_sensor_wrench(-o.scope_wrench, cfg.force_sensor.scope_axis_height_m);
    Some(ForceSensor::new(&cfg.force_sensor).ideal_counts(&w)[i])
}

/// VesRig's held inputs (vr order 0..5) for motor voltages `v` and the hand wrench.
fn held(v: [f64; 2], op: &RigOperatingPoint) -> [f64; 6] {
    [v[0], v[1], 0.0, 0.0, op.hand_force_n, op.hand_torque_nm]
}

/// The plant started in steady motion at the operating point's speed, at `depth_m`.
fn started(cfg: &RigConfig, op: &RigOperatingPoint, depth_m: f64) -> Result<Plant> {
    let script = HandScript::from_toml_str(DEFAULT_HAND_TOML)?;
    let mut p = Plant::new(cfg, script, HandSource::Force, cfg.plant.max_step_s, 0.0)?;
    p.rig.set_scope_state(ScopeState {
        depth_m,
        v_m_s: op.velocity_m_s,
        roll_rad: 0.0,
        omega_rad_s: 0.0,
    });
    Ok(p)
}

/// Runs `plant` for `duration` \[s\] in steps of `dt` with inputs `u` held.
fn run(plant: &mut Plant, dt: f64, duration: f64, u: &[f64; 6]) {
    let n = (duration / dt).round().max(1.0) as usize;
    for _ in 0..n {
        let t = plant.t;
        plant.do_step(t, dt, u);
    }
}

/// The motor voltages of the operating point from the statics (see the module docs).
fn static_voltages(cfg: &RigConfig, op: &RigOperatingPoint) -> [f64; 2] {
    let kin = crate::Kinematics::new(cfg);
    let rates = ScopeRates {
        v_m_s: op.velocity_m_s,
        omega_rad_s: 0.0,
    };
    let omega_m = kin.motor_speeds(rates);
    // The wrench the rollers must apply: balance the hand and the scope's drag.
    let w = Wrench {
        force_n: cfg.scope.insertion_damping_n_s_per_m * op.velocity_m_s - op.hand_force_n,
        torque_nm: -op.hand_torque_nm,
    };
    let tau = kin.motor_torques_from_wrench(w);
    let motors = [&cfg.motors.linear, &cfg.motors.rotary];
    [0, 1].map(|k| {
        let m = motors[k];
        let friction = m.viscous_friction_nm_s_per_rad * omega_m[k]
            + m.coulomb_friction_nm * omega_m[k].signum() * f64::from(omega_m[k] != 0.0);
        DcMotor::voltage_for_torque(m, tau[k] + friction, omega_m[k])
    })
}

/// The plant settled at the operating point: the plant (time = the operating point's), the
/// held inputs (vr order 0..5), and what is to be known about it.
pub fn settle(
    cfg: &RigConfig,
    op: &RigOperatingPoint,
    dt: f64,
) -> Result<(Plant, [f64; 6], Vec<String>)> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(BridgeError::Model(format!(
            "rig linearisation: step {dt} s must be > 0"
        )));
    }
    for (what, v) in [
        ("velocity", op.velocity_m_s),
        ("hand force", op.hand_force_n),
        ("hand torque", op.hand_torque_nm),
        ("depth", op.depth_m),
    ] {
        if !v.is_finite() {
            return Err(BridgeError::Model(format!(
                "rig operating point: {what} {v} is not finite"
            )));
        }
    }
    let start_depth = op.depth_m - op.velocity_m_s * SETTLE_S;
    let settled_velocity = |v: [f64; 2]| -> Result<f64> {
        let mut p = started(cfg, op, start_depth)?;
        run(&mut p, dt, SETTLE_S, &held(v, op));
        Ok(p.rig.scope_state().v_m_s)
    };
    let mut v = static_voltages(cfg, op);
    if op.velocity_m_s != 0.0 {
        // Secant on the linear motor's voltage: the settled speed is affine in it while the
        // motor turns and the rollers stick.
        let tol = 1e-6 * op.velocity_m_s.abs();
        let mut e0 = settled_velocity(v)? - op.velocity_m_s;
        let mut v_prev = v;
        v[0] += 0.01 * v[0].abs().max(0.1);
        for _ in 0..12 {
            let e1 = settled_velocity(v)? - op.velocity_m_s;
            if e1.abs() <= tol || e1 == e0 {
                break;
            }
            let next = v[0] - e1 * (v[0] - v_prev[0]) / (e1 - e0);
            v_prev = v;
            e0 = e1;
            v[0] = next;
        }
    }
    let u = held(v, op);
    let mut p = started(cfg, op, start_depth)?;
    run(&mut p, dt, SETTLE_S, &u);
    let mut notes = Vec::new();
    let max_v = [
        cfg.motors.linear.max_voltage_v,
        cfg.motors.rotary.max_voltage_v,
    ];
    for k in 0..2 {
        if v[k].abs() > max_v[k] {
            return Err(BridgeError::Model(format!(
                "rig operating point: {} needs {:.3} V, beyond the supply's {} V",
                INPUTS[k].0, v[k], max_v[k]
            )));
        }
    }
    let o = p.out;
    if o.slipping > 0 {
        notes.push(format!(
            "{} roller(s) slip at the operating point: the model is that of a slipping drive",
            o.slipping
        ));
    }
    let speed = (o.v_m_s - op.velocity_m_s).abs();
    if speed > 1e-3 * op.velocity_m_s.abs().max(1e-4) {
        notes.push(format!(
            "the plant settled at {:.6} m/s instead of {:.6} m/s",
            o.v_m_s, op.velocity_m_s
        ));
    }
    // A shaft held by its Coulomb friction row is at rest to the mechanism solver's round-off
    // (1e-31 rad/s measured on the fig12 operating point), far below any speed it can drive.
    const AT_REST_RAD_S: f64 = 1e-12;
    for (k, unit) in ["linear", "rotary"].iter().enumerate() {
        if o.motor_speed_rad_s[k].abs() <= AT_REST_RAD_S {
            notes.push(format!(
                "the {unit} motor is at rest at the operating point: its Coulomb friction \
                 ({} N.m) holds small signals, so its channel is that of a stuck shaft",
                [&cfg.motors.linear, &cfg.motors.rotary][k].coulomb_friction_nm
            ));
        }
    }
    Ok((p, u, notes))
}

/// The linear model of the rig at `op` with communication step `dt` and the given outputs
/// (names of [`output_names`]).
pub fn linearize_rig(
    cfg: &RigConfig,
    op: &RigOperatingPoint,
    dt: f64,
    outputs: &[String],
) -> Result<RigLinearModel> {
    let known = output_names();
    let mut output_units = Vec::with_capacity(outputs.len());
    for name in outputs {
        match known.iter().find(|(n, _)| n == name) {
            Some((_, unit)) => output_units.push(unit.clone()),
            None => {
                let list: Vec<&str> = known.iter().map(|(n, _)| n.as_str()).collect();
                return Err(BridgeError::Model(format!(
                    "unknown rig output \"{name}\" (outputs: {})",
                    list.join(", ")
                )));
            }
        }
    }
    let (plant, u, notes) = settle(cfg, op, dt)?;
    let x0 = plant.rig.continuous_state();
    let u0 = [u[0], u[1], u[4], u[5]];
    // One probed step: (x⁺, y) from (x, u), the plant itself untouched.
    let probe = |x: &[f64; N_STATES], uu: &[f64; 4]| -> (Vec<f64>, Vec<f64>) {
        let mut p = plant.clone();
        p.rig.set_continuous_state(x);
        let t = p.t;
        p.do_step(t, dt, &[uu[0], uu[1], 0.0, 0.0, uu[2], uu[3]]);
        let y = outputs
            .iter()
            .map(|n| output(&p, n).expect("names checked above"))
            .collect();
        (p.rig.continuous_state().to_vec(), y)
    };
    let (_, y0) = probe(&x0, &u0);
    let (n, m, q) = (N_STATES, INPUTS.len(), outputs.len());
    let mut a = vec![vec![0.0; n]; n];
    let mut b = vec![vec![0.0; m]; n];
    let mut c = vec![vec![0.0; n]; q];
    let mut d = vec![vec![0.0; m]; q];
    // Column j of [A; C] or [B; D]: central difference of the probes at (xp, up) and (xm, um).
    let column = |(xp, up), (xm, um), delta: f64| {
        let ((fp, gp), (fm, gm)) = (probe(&xp, &up), probe(&xm, &um));
        let diff = |p: &[f64], m: &[f64]| -> Vec<f64> {
            p.iter()
                .zip(m)
                .map(|(a, b)| (a - b) / (2.0 * delta))
                .collect()
        };
        (diff(&fp, &fm), diff(&gp, &gm))
    };
    for j in 0..n {
        let (mut xp, mut xm) = (x0, x0);
        xp[j] += STATE_DELTA[j];
        xm[j] -= STATE_DELTA[j];
        let (f, g) = column((xp, u0), (xm, u0), STATE_DELTA[j]);
        for i in 0..n {
            a[i][j] = f[i];
        }
        for i in 0..q {
            c[i][j] = g[i];
        }
    }
    for j in 0..m {
        let (mut up, mut um) = (u0, u0);
        up[j] += INPUT_DELTA[j];
        um[j] -= INPUT_DELTA[j];
        let (f, g) = column((x0, up), (x0, um), INPUT_DELTA[j]);
        for i in 0..n {
            b[i][j] = f[i];
        }
        for i in 0..q {
            d[i][j] = g[i];
        }
    }
    Ok(RigLinearModel {
        dt,
        inputs: INPUTS.iter().map(|(n, _)| (*n).to_owned()).collect(),
        input_units: INPUTS.iter().map(|(_, u)| (*u).to_owned()).collect(),
        u0: u0.to_vec(),
        outputs: outputs.to_vec(),
        output_units,
        y0,
        x0: x0.to_vec(),
        a,
        b,
        c,
        d,
        notes,
    })
}
