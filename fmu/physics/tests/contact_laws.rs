//! The wall's normal laws and the stick–slip friction law against their closed forms, with
//! penetrations and speeds taken from the geometry of the state (not from the solver):
//! quasi-static indentation (force against penetration, each law, 1 %), the wall energy as
//! the law's potential, a Lankarani–Nikravesh impact (separation over approach speed against
//! c_r, 5 %), stick–slip friction below and above the threshold velocity, and the scenario
//! errors of the law parameters.

use ves_physics::conic::layout::xdof;
use ves_physics::contact::law::{stick_slip_mu, MIN_APPROACH_SPEED};
use ves_physics::scenario::{FrictionLaw, NormalLaw, FIG12_SCENARIO_TOML};
use ves_physics::{ModelMode, Scenario, ScenarioError, Schedule, Simulation, StepOutputs};

type V3 = nalgebra::Vector3<f64>;

/// Scope radius and lumen radius of the straight test colon [m] (its centreline is the x axis).
const SCOPE_R: f64 = 0.005;

/// Penetration of a contact point `p` into the straight tube of lumen radius `lumen` [m]
/// (positive = in the wall), from the geometry.
fn penetration(p: &V3, lumen: f64) -> f64 {
    (p.y * p.y + p.z * p.z).sqrt() - (lumen - SCOPE_R)
}

/// Contact point of slot output `at` (node i = i, midpoint of segment j = j + ½).
fn contact_point(x: &[V3], at: f64) -> V3 {
    if at.fract() == 0.0 {
        x[at as usize]
    } else {
        let j = at.floor() as usize;
        (x[j] + x[j + 1]) * 0.5
    }
}

/// Tributary length of a wall slot at `at` on a uniform scope of `n` segments of length `l`.
fn tributary(at: f64, n: usize, l: f64) -> f64 {
    if at.fract() != 0.0 {
        0.5 * l
    } else if at == 0.0 || at == n as f64 {
        0.25 * l
    } else {
        0.5 * l
    }
}

/// The closed forms of the laws per metre of scope: (elastic force, damping coefficient,
/// potential) at penetration δ ≥ 0 (law module docs; `hyst` = 3(1 − c_r²)/(4 δ̇⁻)).
fn closed_form(law: NormalLaw, k: f64, d: f64, n: f64, b: f64, hyst: f64, delta: f64) -> [f64; 3] {
    let x = delta.max(0.0);
    match law {
        NormalLaw::Linear => [k * x, d, 0.5 * k * x * x],
        NormalLaw::Hertz => [k * x.powf(n), 0.0, k * x.powf(n + 1.0) / (n + 1.0)],
        NormalLaw::KelvinVoigt => [k * x.powf(n), d, k * x.powf(n + 1.0) / (n + 1.0)],
        NormalLaw::LankaraniNikravesh => [
            k * x.powf(n),
            hyst * k * x.powf(n),
            k * x.powf(n + 1.0) / (n + 1.0),
        ],
        NormalLaw::ForceField => {
            let s = (x / b).min(1.0);
            let damp = d * s * s * (3.0 - 2.0 * s);
            if x <= b {
                [k * x * x / (2.0 * b), damp, k * x * x * x / (6.0 * b)]
            } else {
                [
                    k * (x - 0.5 * b),
                    damp,
                    k * b * b / 6.0 + 0.5 * k * (x * x - x * b),
                ]
            }
        }
    }
}

struct Indented {
    worst: f64,
    worst_onset: f64,
    deepest: f64,
    energy_error: f64,
    slots: usize,
}

struct Indentation {
    law: NormalLaw,
    stiffness: f64,
    exponent: Option<f64>,
    restitution: Option<f64>,
    band: Option<f64>,
}

/// A 4-segment, 0.4 m scope clamped at the anus of a straight colon (lumen 20 mm) pressed
/// into the wall by lateral forces on its last two nodes rising slowly to `f_max` in all
/// (quasi-static, 1000 steps of 10 ms); every wall slot's normal force is compared with the
/// law at its geometric penetration and penetration rate, and the wall energy with the sum
/// of the law's potentials. Returns the largest relative force error of contacts carrying
/// 5 % of the load or more, the largest force error over all contacts as a fraction of the
/// load (including the first steps of a contact, where the step's first-order model of the
/// law is coarsest), the largest penetration reached, the largest relative energy error and
/// the number of slots checked.
fn indentation(case: &Indentation, f_max: f64) -> Indented {
    let (n, len, lumen) = (4, 0.4, 0.02);
    let l = len / n as f64;
    let mut sc = Scenario::straight_lumen(n, len, 0.05, lumen, 1.0);
    sc.contact.law = case.law;
    sc.contact.wall_stiffness = case.stiffness;
    sc.contact.wall_damping = 10.0;
    sc.contact.exponent = case.exponent;
    sc.contact.restitution = case.restitution;
    sc.contact.band = case.band;
    sc.internal_step = 0.01;
    sc.duration = 10.0;
    sc.validate().unwrap();
    let c = &sc.contact;
    let (k, d) = (c.wall_stiffness, c.wall_damping);
    let nexp = c.exponent.unwrap_or(1.0);
    let b = c.band.unwrap_or(1.0);
    let c_r = c.restitution.unwrap_or(1.0);
    let mut sim = Simulation::new(&sc).unwrap();
    let h = sc.internal_step;
    let steps = 1000;
    let n_slots = sim.outputs().contacts.len();
    let mut prev_pen = vec![f64::NAN; n_slots];
    let mut approach = vec![0.0f64; n_slots];
    let (mut worst, mut deepest, mut worst_energy) = (0.0f64, 0.0f64, 0.0f64);
    let mut worst_onset = 0.0f64;
    let mut checked = vec![false; n_slots];
    for step in 1..=steps {
        let f = f_max * step as f64 / steps as f64;
        sim.set_external_force(n - 1, V3::new(0.0, -0.5 * f, 0.0));
        sim.set_external_force(n, V3::new(0.0, -0.5 * f, 0.0));
        sim.step_scripted(h).unwrap();
        let o: &StepOutputs = sim.outputs();
        let x = &o.nodes;
        let mut energy = 0.0;
        for (sl, ct) in o.contacts.iter().enumerate() {
            if sl == n_slots - 1 {
                continue; // the cap, far away
            }
            let pen = penetration(&contact_point(x, ct.at), lumen);
            let rate = (pen - prev_pen[sl]) / h;
            let was_in = prev_pen[sl] > 0.0;
            prev_pen[sl] = pen;
            // δ̇⁻: the approach speed of the last step that ended out of the wall (its posed
            // gap and end gap along the posed normal: the step's own kinematics).
            if ct.gap >= 0.0 {
                approach[sl] = ((ct.posed_gap - ct.gap) / h).max(0.0);
            }
            if pen <= 0.0 {
                continue;
            }
            let ls = tributary(ct.at, n, l);
            let hyst = 0.75 * (1.0 - c_r * c_r) / approach[sl].max(MIN_APPROACH_SPEED);
            let [fe, damp, u] = closed_form(case.law, k * ls, d * ls, nexp, b, hyst, pen);
            energy += u;
            deepest = deepest.max(pen);
            // Loaded contacts that were already in the wall at the start of the step (the
            // step a contact begins in uses the law's reference stiffness).
            if was_in {
                let expect = fe + damp * rate;
                let err = (ct.normal_force - expect).abs() / expect;
                worst_onset = worst_onset.max((ct.normal_force - expect).abs() / f_max);
                if ct.normal_force > 0.05 * f_max {
                    worst = worst.max(err);
                    checked[sl] = true;
                }
            }
        }
        if o.wall_energy > 0.0 {
            worst_energy = worst_energy.max((o.wall_energy - energy).abs() / energy);
        }
    }
    Indented {
        worst,
        worst_onset,
        deepest,
        energy_error: worst_energy,
        slots: checked.iter().filter(|&&c| c).count(),
    }
}

#[test]
fn each_normal_law_follows_its_closed_form_in_a_quasi_static_indentation() {
    let cases = [
        (
            "linear",
            Indentation {
                law: NormalLaw::Linear,
                stiffness: 1e4,
                exponent: None,
                restitution: None,
                band: None,
            },
        ),
        (
            "hertz n = 1.5",
            Indentation {
                law: NormalLaw::Hertz,
                stiffness: 5e5,
                exponent: Some(1.5),
                restitution: None,
                band: None,
            },
        ),
        (
            "hertz n = 2.5",
            Indentation {
                law: NormalLaw::Hertz,
                stiffness: 2e8,
                exponent: Some(2.5),
                restitution: None,
                band: None,
            },
        ),
        (
            "kelvin_voigt n = 1.5",
            Indentation {
                law: NormalLaw::KelvinVoigt,
                stiffness: 5e5,
                exponent: Some(1.5),
                restitution: None,
                band: None,
            },
        ),
        (
            "lankarani_nikravesh n = 1.5",
            Indentation {
                law: NormalLaw::LankaraniNikravesh,
                stiffness: 5e5,
                exponent: Some(1.5),
                restitution: Some(0.8),
                band: None,
            },
        ),
        (
            "force_field b = 1 mm",
            Indentation {
                law: NormalLaw::ForceField,
                stiffness: 1e4,
                exponent: None,
                restitution: None,
                band: Some(1e-3),
            },
        ),
    ];
    for (name, case) in &cases {
        let r = indentation(case, 3.0);
        println!(
            "{name}: {} slots, largest force error {:.3} % (from the first steps of contact on: \
             {:.3} % of the load), deepest {:.3} mm, wall energy error {:.2e}",
            r.slots,
            100.0 * r.worst,
            100.0 * r.worst_onset,
            1e3 * r.deepest,
            r.energy_error
        );
        assert!(
            r.deepest > 1e-3,
            "{name}: the test must reach 1 mm ({})",
            r.deepest
        );
        assert!(r.slots >= 2, "{name}: a node and a midpoint must be loaded");
        assert!(
            r.worst < 0.01,
            "{name}: force off the law by {:.3} %",
            100.0 * r.worst
        );
        let o = r.worst_onset;
        assert!(
            o < 0.01,
            "{name}: force off the law by {:.3} % of the load",
            100.0 * o
        );
        let e = r.energy_error;
        assert!(e < 1e-9, "{name}: wall energy off the potential by {e}");
    }
}

/// Separation over approach speed of the tip of a scope thrown against the wall (dynamic
/// mode) with the Lankarani–Nikravesh law of restitution `c_r`.
fn impact(c_r: f64, h: f64) -> (f64, f64, usize) {
    let (n, len, lumen) = (8, 0.4, 0.006);
    let mut sc = Scenario::straight_lumen(n, len, 1e-6, lumen, 1.0);
    sc.mode = ModelMode::Dynamic;
    sc.scope.mass_per_length = 0.1;
    sc.scope.drag = 0.0;
    sc.scope.roll_drag = 0.0;
    sc.contact.law = NormalLaw::LankaraniNikravesh;
    sc.contact.wall_stiffness = 1e4;
    sc.contact.exponent = Some(1.5);
    sc.contact.restitution = Some(c_r);
    sc.internal_step = h;
    sc.validate().unwrap();
    let mut sim = Simulation::new(&sc).unwrap();
    // Every node but the pinned handle node thrown sideways at v0.
    let v0 = 0.05;
    let mut st = sim.state().clone();
    for i in 1..=n {
        st.v[xdof(i) + 1] = -v0;
    }
    sim.set_state(st).unwrap();
    let mut prev = sim.state().x[n];
    let mut approach = f64::NAN;
    let mut in_contact = false;
    let mut steps = 0;
    for _ in 0..(0.2 / h) as usize {
        sim.step_scripted(h).unwrap();
        steps += 1;
        let x = sim.state().x[n];
        let vy = (x.y - prev.y) / h;
        prev = x;
        let pen = penetration(&x, lumen);
        if pen > 0.0 && !in_contact {
            in_contact = true;
        } else if !in_contact {
            approach = -vy;
        } else if pen < 0.0 {
            return (vy, approach, steps);
        }
    }
    panic!("no separation within 0.2 s (c_r = {c_r})");
}

/// Restitution of the exact Lankarani–Nikravesh law: the impact x″ = −xⁿ (1 + α x′),
/// x(0) = 0, x′(0) = 1 (mass, stiffness and approach speed scaled out), α = 3(1 − c_r²)/4,
/// integrated with RK4 until x returns to 0; returns −x′ then.
fn exact_restitution(c_r: f64, n: f64) -> f64 {
    let alpha = 0.75 * (1.0 - c_r * c_r);
    let acc = |x: f64, v: f64| -x.max(0.0).powf(n) * (1.0 + alpha * v);
    let (mut x, mut v, dt) = (0.0f64, 1.0f64, 1e-4);
    loop {
        let (k1x, k1v) = (v, acc(x, v));
        let (k2x, k2v) = (
            v + 0.5 * dt * k1v,
            acc(x + 0.5 * dt * k1x, v + 0.5 * dt * k1v),
        );
        let (k3x, k3v) = (
            v + 0.5 * dt * k2v,
            acc(x + 0.5 * dt * k2x, v + 0.5 * dt * k2v),
        );
        let (k4x, k4v) = (v + dt * k3v, acc(x + dt * k3x, v + dt * k3v));
        x += dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        v += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        if x < 0.0 {
            return -v;
        }
    }
}

#[test]
fn lankarani_nikravesh_impact_restores_the_set_coefficient_of_restitution() {
    // The scope's nodes (8 segments, 0.1 kg/m, EI ≈ 0) thrown at 5 cm/s against the wall
    // (K′ = 1e4 N/m^2.5 per metre, n = 1.5: about 1 mm deep, 60 ms long, 600 steps of
    // 0.1 ms). Separation over approach speed of the tip node: within 5 % of c_r (the law's
    // own restitution is 1.5 % and 3.3 % above c_r at c_r = 0.9 and 0.85), and within 2 % of
    // the exact law's (the implicit step's first-order model costs about 1 %).
    for c_r in [0.9, 0.85] {
        let (sep, app, steps) = impact(c_r, 1e-4);
        let e = sep / app;
        let exact = exact_restitution(c_r, 1.5);
        println!(
            "c_r = {c_r}: approach {app:.5} m/s, separation {sep:.5} m/s, ratio {e:.4} \
             (exact law {exact:.4}) after {steps} steps"
        );
        assert!((e - c_r).abs() < 0.05 * c_r, "c_r = {c_r}: ratio {e}");
        assert!(
            (e - exact).abs() < 0.02 * exact,
            "c_r = {c_r}: ratio {e}, exact {exact}"
        );
    }
}

/// A scope lying on the floor of a straight colon under its weight, pushed in at `speed`
/// with stick–slip friction (μ_s 0.4, μ_d 0.3, v_th 1 cm/s): for every loaded contact after
/// the first 0.3 s, (slip speed from the geometry, friction force / normal force).
fn sliding_on_the_floor(speed: f64) -> Vec<(f64, f64)> {
    let (n, len, lumen) = (8, 0.4, 0.006);
    let mut sc = Scenario::straight_lumen(n, len, 0.01, lumen, 1.0);
    sc.scope.mass_per_length = 0.1;
    sc.gravity = [0.0, -9.81, 0.0];
    sc.contact.mu_static = 0.4;
    sc.contact.mu_kinetic = 0.3;
    sc.contact.friction = FrictionLaw::StickSlip;
    sc.contact.threshold_velocity = Some(0.01);
    sc.drive.initial_depth = 0.3;
    sc.drive.insertion = Schedule::Ramp {
        start: 0.3,
        rate: speed,
        t0: 0.0,
        end: None,
    };
    sc.internal_step = 0.005;
    sc.validate().unwrap();
    let h = sc.internal_step;
    let mut sim = Simulation::new(&sc).unwrap();
    let mut prev = sim.outputs().nodes.clone();
    let mut was_loaded = vec![false; sim.outputs().contacts.len()];
    let mut out = Vec::new();
    for step in 1..=200 {
        sim.step_scripted(h).unwrap();
        let o = sim.outputs();
        for (sl, ct) in o.contacts.iter().enumerate() {
            let loaded = ct.active && ct.s > 0.01 && ct.normal_force > 1e-3;
            let p0 = contact_point(&prev, ct.at);
            let p1 = contact_point(&o.nodes, ct.at);
            let u = (p1 - p0) / h;
            let radial = V3::new(0.0, p1.y, p1.z).normalize();
            let slip = (u - radial * radial.dot(&u)).norm();
            // The law's one-step lag: a contact's first step uses μ_s for its cone.
            if step > 60 && loaded && was_loaded[sl] {
                out.push((slip, ct.friction.norm() / ct.normal_force));
            }
            was_loaded[sl] = loaded;
        }
        prev.clone_from(&o.nodes);
    }
    assert!(!out.is_empty(), "no loaded contacts at {speed} m/s");
    out
}

#[test]
fn stick_slip_friction_rises_with_slip_speed_below_the_threshold_and_is_kinetic_above() {
    let (mu_s, mu_d, v_th) = (0.4, 0.3, 0.01);
    for speed in [0.002, 0.005, 0.0125, 0.03] {
        let samples = sliding_on_the_floor(speed);
        let mut worst = 0.0f64;
        for &(v, ratio) in &samples {
            let expect = stick_slip_mu(mu_s, mu_d, v_th, v);
            worst = worst.max((ratio - expect).abs() / expect);
        }
        let (v_mean, r_mean) = samples
            .iter()
            .fold((0.0, 0.0), |(a, b), &(v, r)| (a + v, b + r));
        let m = samples.len() as f64;
        println!(
            "push {speed} m/s: {} samples, mean slip {:.5} m/s, mean F_t/F_n {:.4}, largest error against mu(v) {:.2} %",
            samples.len(),
            v_mean / m,
            r_mean / m,
            100.0 * worst
        );
        assert!(
            worst < 0.03,
            "push {speed} m/s: F_t/F_n off mu(v) by {:.2} %",
            100.0 * worst
        );
    }
}

#[test]
fn kelvin_voigt_with_exponent_one_is_the_linear_law() {
    // The default scenario (VES Fig. 12) for 1 s: the tangent model of K δ¹ + D δ̇ is the
    // linear law's program, so the runs agree to round-off.
    let mut linear = Scenario::default_fig12();
    linear.duration = 1.0;
    let mut kv = linear.clone();
    kv.contact.law = NormalLaw::KelvinVoigt;
    kv.contact.exponent = Some(1.0);
    kv.validate().unwrap();
    let (mut a, mut b) = (
        Simulation::new(&linear).unwrap(),
        Simulation::new(&kv).unwrap(),
    );
    let h = linear.internal_step;
    let mut largest = 0.0f64;
    for _ in 0..(linear.duration / h).round() as usize {
        let fa = a.step_scripted(h).unwrap().clone();
        let fb = b.step_scripted(h).unwrap();
        for (ca, cb) in fa.contacts.iter().zip(&fb.contacts) {
            largest = largest.max((ca.normal_force - cb.normal_force).abs());
        }
        assert!((fa.insertion_depth - fb.insertion_depth).abs() < 1e-9);
    }
    println!("largest normal force difference {largest:.3e} N");
    assert!(largest < 1e-6, "{largest}");
}

/// The default scenario with `lines` added to its `[contact]` table.
fn with_contact(lines: &str) -> String {
    FIG12_SCENARIO_TOML.replacen("[contact]\n", &format!("[contact]\n{lines}\n"), 1)
}

fn invalid(text: &str) -> (String, String, String) {
    match Scenario::from_toml_str(text) {
        Err(ScenarioError::Invalid {
            field,
            value,
            allowed,
        }) => (field, value, allowed),
        other => panic!("expected an Invalid error, got {other:?}"),
    }
}

#[test]
fn every_law_with_its_parameters_is_accepted() {
    for lines in [
        "law = \"linear\"",
        "law = \"hertz\"\nexponent = 1.5",
        "law = \"kelvin_voigt\"\nexponent = 1.0",
        "law = \"lankarani_nikravesh\"\nexponent = 1.5\nrestitution = 1.0",
        "law = \"force_field\"\nband = 0.001",
        "friction = \"stick_slip\"\nthreshold_velocity = 0.005",
    ] {
        let sc = Scenario::from_toml_str(&with_contact(lines))
            .unwrap_or_else(|e| panic!("{lines}: {e}"));
        // What `ves run` writes beside its results reads back as the same scenario.
        let back = Scenario::from_toml_str(&sc.to_toml_string()).unwrap();
        assert_eq!(back, sc, "{lines}");
    }
}

#[test]
fn an_unknown_law_is_rejected_naming_the_known_ones() {
    for (lines, known) in [
        ("law = \"hooke\"", "lankarani_nikravesh"),
        ("friction = \"viscous\"", "stick_slip"),
    ] {
        match Scenario::from_toml_str(&with_contact(lines)) {
            Err(ScenarioError::Parse(msg)) => {
                assert!(msg.contains(known), "{lines}: {msg}");
            }
            other => panic!("{lines}: expected a parse error, got {other:?}"),
        }
    }
}

#[test]
fn a_missing_or_unused_law_parameter_is_rejected() {
    let (f, v, a) = invalid(&with_contact("law = \"hertz\""));
    assert_eq!((f.as_str(), v.as_str()), ("contact.exponent", "missing"));
    assert!(a.contains("hertz"), "{a}");
    let (f, _, a) = invalid(&with_contact(
        "law = \"lankarani_nikravesh\"\nexponent = 1.5",
    ));
    assert_eq!(f, "contact.restitution");
    assert!(a.contains("required"), "{a}");
    let (f, _, a) = invalid(&with_contact(
        "law = \"hertz\"\nexponent = 1.5\nband = 0.001",
    ));
    assert_eq!(f, "contact.band");
    assert!(a.contains("not used"), "{a}");
    let (f, v, _) = invalid(&with_contact("friction = \"stick_slip\""));
    assert_eq!(
        (f.as_str(), v.as_str()),
        ("contact.threshold_velocity", "missing")
    );
    let (f, _, a) = invalid(&with_contact("threshold_velocity = 0.01"));
    assert_eq!(f, "contact.threshold_velocity");
    assert!(a.contains("coulomb"), "{a}");
}

#[test]
fn a_non_positive_or_absurd_exponent_is_rejected() {
    for value in ["0.0", "-1.5", "12.0"] {
        let (f, v, a) = invalid(&with_contact(&format!(
            "law = \"hertz\"\nexponent = {value}"
        )));
        assert_eq!(f, "contact.exponent");
        assert_eq!(v.parse::<f64>().unwrap(), value.parse::<f64>().unwrap());
        assert!(a.contains("(0, 4]"), "{a}");
    }
}

#[test]
fn a_restitution_outside_zero_one_is_rejected() {
    for value in ["0.0", "-0.5", "1.2"] {
        let (f, _, a) = invalid(&with_contact(&format!(
            "law = \"lankarani_nikravesh\"\nexponent = 1.5\nrestitution = {value}"
        )));
        assert_eq!(f, "contact.restitution");
        assert!(a.contains("(0, 1]"), "{a}");
    }
}

#[test]
fn a_non_positive_band_or_threshold_velocity_is_rejected() {
    for value in ["0.0", "-0.001"] {
        let (f, _, a) = invalid(&with_contact(&format!(
            "law = \"force_field\"\nband = {value}"
        )));
        assert_eq!(f, "contact.band");
        assert!(a.contains("> 0"), "{a}");
        let (f, _, _) = invalid(&with_contact(&format!(
            "friction = \"stick_slip\"\nthreshold_velocity = {value}"
        )));
        assert_eq!(f, "contact.threshold_velocity");
    }
}

#[test]
fn a_nan_law_parameter_is_rejected() {
    for (lines, field) in [
        ("law = \"hertz\"\nexponent = nan", "contact.exponent"),
        (
            "law = \"lankarani_nikravesh\"\nexponent = 1.5\nrestitution = nan",
            "contact.restitution",
        ),
        ("law = \"force_field\"\nband = nan", "contact.band"),
        (
            "friction = \"stick_slip\"\nthreshold_velocity = nan",
            "contact.threshold_velocity",
        ),
    ] {
        let (f, v, _) = invalid(&with_contact(lines));
        assert_eq!((f.as_str(), v.as_str()), (field, "NaN"), "{lines}");
    }
}

#[test]
fn a_state_saved_without_contact_memory_is_restored() {
    // States saved before the per-slot memory existed deserialize with an empty one: the
    // slots start afresh (a contact's approach speed is then the floor).
    let mut sc = Scenario::straight_lumen(4, 0.4, 0.05, 0.02, 1.0);
    sc.contact.law = NormalLaw::LankaraniNikravesh;
    sc.contact.wall_stiffness = 5e5;
    sc.contact.exponent = Some(1.5);
    sc.contact.restitution = Some(0.8);
    let mut sim = Simulation::new(&sc).unwrap();
    sim.set_external_force(4, V3::new(0.0, -1.0, 0.0));
    for _ in 0..30 {
        sim.step_scripted(sc.internal_step).unwrap();
    }
    let mut st = sim.state().clone();
    assert!(st.contact_memory.iter().any(|m| m.normal_force > 0.0));
    st.contact_memory = Vec::new(); // what `#[serde(default)]` gives such a state
    sim.set_state(st).unwrap();
    assert_eq!(sim.state().contact_memory.len(), sim.state().sliding.len());
    let f = sim
        .outputs()
        .contacts
        .iter()
        .map(|c| c.normal_force)
        .sum::<f64>();
    sim.step_scripted(sc.internal_step).unwrap();
    let g = sim
        .outputs()
        .contacts
        .iter()
        .map(|c| c.normal_force)
        .sum::<f64>();
    assert!((f - g).abs() < 0.05 * f, "{f} vs {g}");
}
