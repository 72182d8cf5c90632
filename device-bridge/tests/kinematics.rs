//! Kinematics and statics of the roller/differential mechanism (paper eqs. 1–2).

// Index loops over parallel fixed-size arrays read clearer than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use proptest::prelude::*;
use ves_device_bridge::config::RigConfig;
use ves_device_bridge::mechanism::{HandInput, Rig, ScopeState};
use ves_device_bridge::roller::{Kinematics, ScopeRates, Unit, Wrench, ROLLERS};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

#[test]
fn surface_speed_formula_at_45_degrees() {
    let cfg = RigConfig::default();
    let k = Kinematics::new(&cfg);
    let r_s = cfg.scope.radius_m();
    let (v, w) = (0.05, 2.0);
    let u = k.roller_surface_speeds(ScopeRates {
        v_m_s: v,
        omega_rad_s: w,
    });
    let c = std::f64::consts::FRAC_1_SQRT_2;
    // u = v cos45 ± r_s ω sin45
    assert!(rel(u[0], v * c + r_s * w * c) < 1e-12);
    assert!(rel(u[1], v * c - r_s * w * c) < 1e-12);
    assert!(rel(u[2], v * c + r_s * w * c) < 1e-12);
    assert!(rel(u[3], v * c - r_s * w * c) < 1e-12);
}

#[test]
fn eq1_holds_and_each_motor_sees_one_axis() {
    let k = Kinematics::new(&RigConfig::default());
    let r = ScopeRates {
        v_m_s: 0.03,
        omega_rad_s: -1.5,
    };
    let t = k.tip_speeds(r);
    let c = k.carrier_speeds(r);
    // eq. (1): 2 ω_c = ω_a + ω_b for both units.
    assert!(rel(2.0 * c[0], t[0] + t[1]) < 1e-12);
    assert!(rel(2.0 * c[1], t[2] + t[3]) < 1e-12);
    let only_v = k.motor_speeds(ScopeRates {
        v_m_s: 0.03,
        omega_rad_s: 0.0,
    });
    let only_w = k.motor_speeds(ScopeRates {
        v_m_s: 0.0,
        omega_rad_s: -1.5,
    });
    assert!(
        only_v[1].abs() < 1e-15,
        "rotary motor must not see insertion"
    );
    assert!(only_w[0].abs() < 1e-15, "linear motor must not see roll");
}

#[test]
fn kinematic_locked_unit_counter_rotates_eq2() {
    let k = Kinematics::new(&RigConfig::default());
    // Pure insertion: rotary carrier still, its tips counter-rotate.
    let t = k.tip_speeds(ScopeRates {
        v_m_s: 0.05,
        omega_rad_s: 0.0,
    });
    assert!(rel(t[2], -t[3]) < 1e-12 && t[2].abs() > 1.0);
    // Pure roll: linear carrier still, its tips counter-rotate.
    let t = k.tip_speeds(ScopeRates {
        v_m_s: 0.0,
        omega_rad_s: 3.0,
    });
    assert!(rel(t[0], -t[1]) < 1e-12 && t[0].abs() > 0.1);
}

/// Dynamic plant: rotary motor locked, the linear motor drives the scope in; the rotary
/// rollers counter-rotate (eq. 2) and, frictionless along the roller axes (default), the
/// locked unit exerts no net thrust. Tolerances: 1e-6 relative for the counter-rotation (PGS
/// residual), 1e-6 N for the locked unit's thrust.
#[test]
fn dynamic_locked_rotary_motor_counter_rotates_and_exerts_no_thrust() {
    let cfg = RigConfig::default();
    let mut rig = Rig::new(&cfg).unwrap();
    rig.lock_motor(Unit::Rotary, true);
    let mut out = None;
    for _ in 0..500 {
        out = Some(rig.step(
            1e-3,
            [3.0, 0.0],
            HandInput::Force {
                force_n: 0.0,
                torque_nm: 0.0,
            },
        ));
    }
    let out = out.unwrap();
    assert!(
        out.scope.v_m_s > 0.01,
        "scope should move in: v = {}",
        out.scope.v_m_s
    );
    assert!(
        out.scope.omega_rad_s.abs() < 1e-9,
        "no roll: {}",
        out.scope.omega_rad_s
    );
    assert!(out.motor_speed_rad_s[1].abs() < 1e-12);
    let t = out.tip_speed_rad_s;
    assert!(t[2].abs() > 1.0, "rotary tips turn: {t:?}");
    assert!(rel(t[2], -t[3]) < 1e-6, "eq. 2: {} vs {}", t[2], -t[3]);
    assert!(
        out.rotary_unit_wrench.force_n.abs() < 1e-6,
        "locked unit thrust {}",
        out.rotary_unit_wrench.force_n
    );
    assert!(out.slipping.iter().all(|s| !s));
}

/// Same with the linear motor locked and the rotary motor rolling the scope.
#[test]
fn dynamic_locked_linear_motor_counter_rotates_and_exerts_no_torque() {
    let cfg = RigConfig::default();
    let mut rig = Rig::new(&cfg).unwrap();
    rig.lock_motor(Unit::Linear, true);
    let mut out = None;
    for _ in 0..300 {
        out = Some(rig.step(1e-3, [0.0, 3.0], HandInput::RELEASED));
    }
    let out = out.unwrap();
    assert!(out.scope.omega_rad_s > 0.1);
    assert!(out.scope.v_m_s.abs() < 1e-9);
    let t = out.tip_speed_rad_s;
    assert!(rel(t[0], -t[1]) < 1e-6, "eq. 2: {} vs {}", t[0], -t[1]);
    assert!(out.linear_unit_wrench.torque_nm.abs() < 1e-9);
    assert!(out.linear_unit_wrench.force_n.abs() < 1e-6);
}

/// With friction along the roller axes the locked unit does drag (why the paper argues for
/// the frictionless case).
#[test]
fn axial_roller_friction_makes_locked_unit_drag() {
    let mut cfg = RigConfig::default();
    cfg.rollers.axial_friction_coeff = 0.05;
    let mut rig = Rig::new(&cfg).unwrap();
    rig.lock_motor(Unit::Rotary, true);
    rig.set_scope_state(ScopeState {
        v_m_s: 0.05,
        ..Default::default()
    });
    let out = rig.step(1e-3, [4.0, 0.0], HandInput::RELEASED);
    assert!(
        out.rotary_unit_wrench.force_n < -0.1,
        "drag {}",
        out.rotary_unit_wrench.force_n
    );
}

#[test]
fn no_slip_plant_matches_kinematics() {
    let cfg = RigConfig::default();
    let mut rig = Rig::new(&cfg).unwrap();
    let mut out = None;
    for _ in 0..200 {
        out = Some(rig.step(1e-3, [2.0, 1.5], HandInput::RELEASED));
    }
    let out = out.unwrap();
    let k = rig.kinematics();
    let r = ScopeRates {
        v_m_s: out.scope.v_m_s,
        omega_rad_s: out.scope.omega_rad_s,
    };
    let wm = k.motor_speeds(r);
    for i in 0..2 {
        assert!(
            rel(wm[i], out.motor_speed_rad_s[i]) < 1e-6,
            "{i}: {} vs {}",
            wm[i],
            out.motor_speed_rad_s[i]
        );
    }
    let om = k.roller_angular_speeds(r);
    for i in 0..4 {
        assert!(
            rel(om[i], out.roller_speed_rad_s[i]) < 1e-6,
            "roller {i} ({:?})",
            ROLLERS[i].unit
        );
    }
}

#[test]
fn statics_is_transpose_of_kinematics_and_split_is_equal() {
    let k = Kinematics::new(&RigConfig::default());
    let tau = [0.013, -0.021];
    let w = k.wrench_from_motor_torques(tau);
    // Virtual work: F v + T ω = Σ τ ω_m for any rates.
    let r = ScopeRates {
        v_m_s: 0.07,
        omega_rad_s: -0.9,
    };
    let wm = k.motor_speeds(r);
    let p_scope = w.force_n * r.v_m_s + w.torque_nm * r.omega_rad_s;
    let p_motor = tau[0] * wm[0] + tau[1] * wm[1];
    assert!(rel(p_scope, p_motor) < 1e-12);
    // Roller forces from the differential's equal split sum to the same wrench.
    let f = k.roller_forces_from_motor_torques(tau);
    let w2 = k.wrench_from_roller_forces(f);
    assert!(rel(w.force_n, w2.force_n) < 1e-12 && rel(w.torque_nm, w2.torque_nm) < 1e-12);
    // Each unit acts in its own axis only.
    let wl = k.unit_wrench_from_roller_forces(Unit::Linear, f);
    let wr = k.unit_wrench_from_roller_forces(Unit::Rotary, f);
    assert!(wl.torque_nm.abs() < 1e-15 && wr.force_n.abs() < 1e-15);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// Thrust/torque → motor torques → thrust/torque is exact to 1e-12 relative, for any
    /// scope diameter, roller radius, axis angle and gear ratio.
    #[test]
    fn thrust_torque_round_trip(
        f in -50.0f64..50.0, t in -1.0f64..1.0,
        d in 0.008f64..0.024, rho in 0.005f64..0.03, ang in 20.0f64..70.0,
        nl in 1.0f64..50.0, nr in 1.0f64..50.0,
    ) {
        let mut cfg = RigConfig::default();
        cfg.scope.diameter_m = d;
        cfg.rollers.radius_m = rho;
        cfg.rollers.axis_angle_deg = ang;
        cfg.motors.linear.gear_ratio = nl;
        cfg.motors.rotary.gear_ratio = nr;
        let k = Kinematics::new(&cfg);
        let w = Wrench { force_n: f, torque_nm: t };
        let back = k.wrench_from_motor_torques(k.motor_torques_from_wrench(w));
        prop_assert!(rel(back.force_n, f) <= 1e-12 || f == 0.0);
        prop_assert!(rel(back.torque_nm, t) <= 1e-12 || t == 0.0);
        let tau = [f * 1e-3, t * 1e-2];
        let back = k.motor_torques_from_wrench(k.wrench_from_motor_torques(tau));
        prop_assert!(rel(back[0], tau[0]) <= 1e-12 || tau[0] == 0.0);
        prop_assert!(rel(back[1], tau[1]) <= 1e-12 || tau[1] == 0.0);
        let r = ScopeRates { v_m_s: f * 1e-3, omega_rad_s: t };
        let rb = k.scope_rates_from_motor_speeds(k.motor_speeds(r));
        prop_assert!(rel(rb.v_m_s, r.v_m_s) <= 1e-12 || r.v_m_s == 0.0);
        prop_assert!(rel(rb.omega_rad_s, r.omega_rad_s) <= 1e-12 || r.omega_rad_s == 0.0);
    }
}

/// Coulomb stick/slip at the rollers: both motors locked, hand force below the static
/// capacity 2·cos α·μ_s·N (25.46 N with defaults) sticks; above it the linear-unit rollers
/// slip and transmit the kinetic force 2·cos α·μ_k·N (19.80 N). Tolerance 1e-6 relative.
#[test]
fn roller_stick_slip_with_locked_motors() {
    let cfg = RigConfig::default();
    let c45 = std::f64::consts::FRAC_1_SQRT_2;
    let f_static = 2.0 * c45 * cfg.rollers.static_friction_coeff * cfg.rollers.preload_n;
    let f_kinetic = 2.0 * c45 * cfg.rollers.kinetic_friction_coeff * cfg.rollers.preload_n;
    let mut rig = Rig::new(&cfg).unwrap();
    rig.lock_motor(Unit::Linear, true);
    rig.lock_motor(Unit::Rotary, true);
    let out = rig.step(
        1e-3,
        [0.0, 0.0],
        HandInput::Force {
            force_n: 0.95 * f_static,
            torque_nm: 0.0,
        },
    );
    assert!(out.slipping.iter().all(|s| !s));
    assert!(out.scope.v_m_s.abs() < 1e-9);
    assert!(rel(out.roller_wrench.force_n, -0.95 * f_static) < 1e-6);
    let mut out = out;
    for _ in 0..20 {
        out = rig.step(
            1e-3,
            [0.0, 0.0],
            HandInput::Force {
                force_n: 1.2 * f_static,
                torque_nm: 0.0,
            },
        );
    }
    assert!(
        out.slipping[0] && out.slipping[1],
        "linear rollers slip: {:?}",
        out.slipping
    );
    assert!(
        !out.slipping[2] && !out.slipping[3],
        "rotary rollers roll (differential)"
    );
    assert!(out.slip_velocity_m_s[0] > 0.0);
    // The linear unit transmits exactly the kinetic force; the rotary unit adds only the
    // inertia of its counter-rotating rollers (J_r·(cos α/ρ)²·2 ≈ 8.9 g equivalent mass).
    let w = out.linear_unit_wrench.force_n;
    assert!(rel(w, -f_kinetic) < 1e-6, "{w} vs {}", -f_kinetic);
    // Hand lets go: kinetic friction decelerates the scope, then it sticks again.
    for _ in 0..200 {
        out = rig.step(1e-3, [0.0, 0.0], HandInput::RELEASED);
    }
    assert!(out.slipping.iter().all(|s| !s));
    assert!(out.scope.v_m_s.abs() < 1e-9);
}
