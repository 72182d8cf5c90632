//! The rig's linear model (`device_bridge::linear`, `ves linearize --rig`) against the
//! nonlinear plant and a closed form.
//!
//! Operating point: the hand pushes the scope in with 4 N while it moves at 4 cm/s (the
//! lockstep run's steady push, README "Device bridge"), default `rig.toml`, 1 ms
//! communication step.
//!
//! 1. The operating point holds: the plant settled at the found voltages moves at the asked
//!    speed (to 1e-6 relative, the secant's tolerance; tested at 1e-4).
//! 2. The model predicts the plant's response to 1 % steps of the linear motor's voltage and
//!    of the hand's push, held 0.5 s from the operating point: error measure as the
//!    endoscope's (`fmu/physics/tests/linearize.rs`): the largest difference over the 500
//!    steps relative to the output's largest change, tolerance 5 % (the issue's).
//! 3. Steady-state gain volts → speed against the DC motor's closed form: with the hand's
//!    push held and no scope drag, a voltage change ΔV settles where the extra motor torque
//!    k_t·Δi, Δi = (ΔV − k_e·Δω_m)/R, meets the shaft's viscous friction b·Δω_m:
//!    Δω_m = k_t ΔV / (R b + k_t k_e), and Δv = Δω_m / J with J = N cos α / ρ the motor
//!    speed per scope speed. The linear model run 3 s under ΔV must give it within 1 %.

use ves_device_bridge::linear::{linearize_rig, settle, RigLinearModel, RigOperatingPoint};
use ves_device_bridge::{Kinematics, RigConfig};

const DT: f64 = 1e-3;

fn op() -> RigOperatingPoint {
    RigOperatingPoint {
        velocity_m_s: 0.04,
        hand_force_n: 4.0,
        hand_torque_nm: 0.0,
        depth_m: 0.1,
    }
}

const OUTPUTS: [&str; 5] = [
    "scope_velocity",
    "scope_force",
    "motor_current[1]",
    "encoder_counts[1]",
    "force_raw[1]",
];

fn model() -> RigLinearModel {
    let names: Vec<String> = OUTPUTS.iter().map(|s| s.to_string()).collect();
    linearize_rig(&RigConfig::default(), &op(), DT, &names).unwrap()
}

/// Linear model response (deviation outputs) to held input deviations `du` for `steps`.
fn simulate(m: &RigLinearModel, du: &[f64], steps: usize) -> Vec<Vec<f64>> {
    let n = m.x0.len();
    let mut x = vec![0.0; n];
    let mut ys = Vec::with_capacity(steps);
    let mv = |a: &Vec<Vec<f64>>, v: &[f64]| -> Vec<f64> {
        a.iter()
            .map(|r| r.iter().zip(v).map(|(p, q)| p * q).sum())
            .collect()
    };
    for _ in 0..steps {
        let (cx, dd) = (mv(&m.c, &x), mv(&m.d, du));
        ys.push(cx.iter().zip(&dd).map(|(p, q)| p + q).collect());
        let (ax, bu) = (mv(&m.a, &x), mv(&m.b, du));
        x = ax.iter().zip(&bu).map(|(p, q)| p + q).collect();
    }
    ys
}

#[test]
fn the_operating_point_holds() {
    let (p, u, notes) = settle(&RigConfig::default(), &op(), DT).unwrap();
    let v = p.rig.scope_state().v_m_s;
    eprintln!(
        "voltages {:?}, settled at {v} m/s; notes {notes:?}",
        &u[..2]
    );
    assert!((v - 0.04).abs() <= 1e-4 * 0.04, "settled at {v} m/s");
    assert_eq!(p.out.slipping, 0);
    // The rotary motor stands still: the model says its channel is stuck.
    assert!(
        notes.iter().any(|n| n.contains("rotary motor is at rest")),
        "{notes:?}"
    );
    assert!(
        !notes.iter().any(|n| n.contains("linear motor")),
        "{notes:?}"
    );
}

#[test]
fn the_model_predicts_small_steps_of_the_plant() {
    let m = model();
    let cfg = RigConfig::default();
    let (plant, u0, _) = settle(&cfg, &op(), DT).unwrap();
    let steps = (0.5 / DT).round() as usize;
    // Input k of the model -> index into VesRig's held inputs.
    let vr = [0usize, 1, 4, 5];
    for k in [0usize, 2] {
        let du = 0.01 * m.u0[k];
        let run = |offset: f64| -> Vec<Vec<f64>> {
            let mut p = plant.clone();
            let mut u = u0;
            u[vr[k]] += offset;
            (0..steps)
                .map(|_| {
                    let t = p.t;
                    p.do_step(t, DT, &u);
                    // The same readings as the model's outputs (continuous counts).
                    linearize_rig_outputs(&p)
                })
                .collect()
        };
        let (nominal, stepped) = (run(0.0), run(du));
        let mut dv = vec![0.0; m.u0.len()];
        dv[k] = du;
        let predicted = simulate(&m, &dv, steps);
        for (i, name) in OUTPUTS.iter().enumerate() {
            let dy: Vec<f64> = nominal
                .iter()
                .zip(&stepped)
                .map(|(a, b)| b[i] - a[i])
                .collect();
            let scale = dy.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let err = dy
                .iter()
                .zip(&predicted)
                .fold(0.0f64, |a, (d, p)| a.max((d - p[i]).abs()));
            eprintln!(
                "{} step: {name}: largest change {scale:.4e}, relative error {:.3e}",
                m.inputs[k],
                err / scale
            );
            assert!(scale > 0.0, "{name} does not respond to {}", m.inputs[k]);
            assert!(
                err <= 0.05 * scale,
                "{name} off by {:.2} % on a {} step",
                100.0 * err / scale,
                m.inputs[k]
            );
        }
    }
}

/// The model's outputs read from the plant by an independent route: the FMU-facing
/// `Outputs` fields and the sensor/encoder maps written out here.
fn linearize_rig_outputs(p: &ves_device_bridge::plant::Plant) -> Vec<f64> {
    let cfg = p.rig.config();
    let o = &p.out;
    let enc = ves_device_bridge::sensor::Encoders::new(&cfg.encoders, cfg.scope.radius_m());
    let c_inv = ves_device_bridge::sensor::Matrix6(cfg.force_sensor.calibration)
        .inverse()
        .unwrap();
    // The sensor sees the load on the mechanism: minus the roller force, at the axis height.
    let fx = -o.scope_wrench.force_n;
    let w6 = [
        fx,
        0.0,
        0.0,
        -o.scope_wrench.torque_nm,
        cfg.force_sensor.scope_axis_height_m * fx,
        0.0,
    ];
    let raw1: f64 =
        (0..6).map(|j| c_inv.0[0][j] * w6[j]).sum::<f64>() + cfg.force_sensor.offset_counts[0];
    vec![
        o.v_m_s,
        o.scope_wrench.force_n,
        o.motor_current_a[0],
        o.depth_m / enc.insertion_m_per_count(),
        raw1,
    ]
}

#[test]
fn volts_to_speed_gain_matches_the_dc_motor() {
    let m = model();
    let cfg = RigConfig::default();
    let mc = &cfg.motors.linear;
    let j = Kinematics::new(&cfg).motor_jacobian()[0];
    let dv = 0.1;
    let expected = mc.torque_constant_nm_per_a * dv
        / (mc.resistance_ohm * mc.viscous_friction_nm_s_per_rad
            + mc.torque_constant_nm_per_a * mc.back_emf_v_s_per_rad)
        / j;
    let ys = simulate(&m, &[dv, 0.0, 0.0, 0.0], (3.0 / DT) as usize);
    let got = ys.last().unwrap()[0];
    eprintln!(
        "steady speed change for {dv} V: model {got:.9e} m/s, closed form {expected:.9e} m/s, \
         relative difference {:.2e}",
        (got - expected).abs() / expected.abs()
    );
    assert!(
        (got - expected).abs() <= 0.01 * expected.abs(),
        "model {got} vs closed form {expected}"
    );
}

#[test]
fn unknown_outputs_and_bad_points_are_refused() {
    let e = linearize_rig(
        &RigConfig::default(),
        &op(),
        DT,
        &["scope_speed".to_string()],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("unknown rig output \"scope_speed\""), "{e}");
    let mut bad = op();
    bad.hand_force_n = f64::NAN;
    let e = settle(&RigConfig::default(), &bad, DT)
        .unwrap_err()
        .to_string();
    assert!(e.contains("hand force NaN is not finite"), "{e}");
    let mut far = op();
    far.velocity_m_s = 50.0;
    let e = settle(&RigConfig::default(), &far, DT)
        .unwrap_err()
        .to_string();
    assert!(e.contains("beyond the supply"), "{e}");
}
