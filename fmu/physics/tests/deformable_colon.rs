//! The deformable, anchored colon (`[colon.body]`): closed forms of the colon beam alone,
//! the rigid limit, and the momentum balance between scope and colon.

use ves_physics::geometry::V3;
use ves_physics::scenario::{
    AnchorSpec, CentrelineSpec, ColonBodySpec, FrictionLaw, NormalLaw, TetherSpec,
};
use ves_physics::{Scenario, ScenarioError, Schedule, Simulation};

fn anchor_node(i: usize) -> AnchorSpec {
    AnchorSpec {
        segment: None,
        node: Some(i),
        s_from: None,
        s_to: None,
    }
}

fn tether_range(s_from: f64, s_to: f64, k: f64, c: f64) -> TetherSpec {
    TetherSpec {
        segment: None,
        node: None,
        s_from: Some(s_from),
        s_to: Some(s_to),
        stiffness: None,
        damping: None,
        stiffness_per_length: Some(k),
        damping_per_length: Some(c),
    }
}

fn body(elements: usize, ea: f64, ei: f64) -> ColonBodySpec {
    ColonBodySpec {
        elements,
        compression_stiffness: None,
        axial_stiffness: ea,
        bending_stiffness: ei,
        mass_per_length: 0.0,
        drag: 1e-3,
        axial_damping: 0.0,
        bending_damping: 0.0,
        anchors: vec![anchor_node(0)],
        tethers: Vec::new(),
    }
}

/// A straight 0.5 m colon with the scope (0.3 m) parked in the guide, so nothing touches the
/// colon: the colon beam alone.
fn lone_colon(b: ColonBodySpec) -> Scenario {
    let mut sc = Scenario::straight_lumen(6, 0.3, 0.03, 0.02, 0.5);
    sc.drive.initial_depth = 0.0;
    sc.drive.insertion = Schedule::Constant { value: 0.0 };
    sc.internal_step = 0.05;
    sc.colon.body = Some(b);
    sc
}

/// A cantilever: the colon clamped by its first two nodes (element 0 held), a lateral load P
/// on the last node, small deflection (δ/L ≈ 0.4 %): tip deflection P L³ / (3 EI), L the free
/// length. The discrete rod is first order in the element length at the clamp (the joint at
/// the clamp carries a whole element's bending: δ_h = P l³ n(n+1)(2n+1)/(6 EI), +1.5/n):
/// within 3 % at 100 elements, and the error halves from 50 to 100 elements (±20 %).
#[test]
fn free_colon_beam_under_a_tip_load_matches_the_cantilever() {
    let (ei, p) = (0.0025, 1e-4);
    let deflection = |n: usize| {
        let mut b = body(n, 500.0, ei);
        b.anchors.push(anchor_node(1));
        let sc = lone_colon(b);
        let mut sim = Simulation::new(&sc).unwrap();
        let cb = sim.colon_body().unwrap().clone();
        let last = cb.n_el;
        sim.set_colon_external_force(last, V3::new(0.0, p, 0.0));
        for _ in 0..200 {
            sim.step_scripted(sc.internal_step).unwrap();
        }
        // Converged to rest: the last step moved the tip by < 1e-6 of the deflection.
        let k = 4 * sc.scope.segments + 3 + 3 * last;
        let step = sim.state().v[k + 1].abs() * sc.internal_step;
        let got = sim.outputs().colon_nodes[last].y - cb.rest[last].y;
        assert!(step < 1e-6 * got, "not at rest: {step}");
        let free = cb.rest_s[last] - cb.rest_s[1];
        (got, p * free.powi(3) / (3.0 * ei))
    };
    let (d50, e50) = deflection(50);
    let (d100, e100) = deflection(100);
    let (r50, r100) = ((d50 - e50) / e50, (d100 - e100) / e100);
    eprintln!(
        "cantilever: tip deflection {d50:.6e} m at 50 elements ({:+.2} %), {d100:.6e} m at 100 \
         ({:+.2} %); closed form {e100:.6e} m",
        100.0 * r50,
        100.0 * r100
    );
    assert!(r100.abs() <= 0.03, "{d100} vs {e100}");
    assert!(
        (r50 / r100 - 2.0).abs() <= 0.4,
        "first order: {r50} / {r100}"
    );
}

/// Pleating: the straight colon clamped at the anus, an axial load on its far end. Pulled, its
/// free length L lengthens by F L / EA; pushed (F below the Euler load of the straight, unperturbed column),
/// it shortens by F L / EA_−, the compression stiffness (0.1 % each; the Gauss–Newton step
/// takes the spring of its start, so the run goes on until it is at rest).
#[test]
fn colon_lengthens_by_its_axial_stiffness_and_shortens_by_its_compression_stiffness() {
    let (ea, ea_c, f) = (200.0, 10.0, 0.05);
    let change = |load: f64| {
        // Clamped by its first two nodes (element 0 held); EI 0.05 N·m²: the clamped-free
        // column's Euler load π²EI/(4L²) is 0.6 N, 12× F.
        let mut b = body(10, ea, 0.05);
        b.anchors.push(anchor_node(1));
        b.compression_stiffness = Some(ea_c);
        let sc = lone_colon(b);
        let mut sim = Simulation::new(&sc).unwrap();
        let cb = sim.colon_body().unwrap().clone();
        let last = cb.n_el;
        let axis = (cb.rest[last] - cb.rest[0]).normalize();
        sim.set_colon_external_force(last, axis * load);
        for _ in 0..400 {
            sim.step_scripted(sc.internal_step).unwrap();
        }
        let y = &sim.outputs().colon_nodes;
        let len = (y[last] - y[1]).dot(&axis);
        (
            len - (cb.rest[last] - cb.rest[1]).norm(),
            cb.rest_s[last] - cb.rest_s[1],
        )
    };
    let (stretch, l) = change(f);
    let (shorten, _) = change(-f);
    eprintln!(
        "axial: {stretch:.6e} m pulled (closed form {:.6e}), {shorten:.6e} m pushed ({:.6e})",
        f * l / ea,
        -f * l / ea_c
    );
    assert!((stretch / (f * l / ea) - 1.0).abs() <= 1e-3, "{stretch}");
    assert!((shorten / (-f * l / ea_c) - 1.0).abs() <= 1e-3, "{shorten}");
}

/// A tethered node between two anchored neighbours, loaded sideways: it moves load /
/// stiffness (1 %): the beam's bending (EI tiny) and the axial springs (no tension at rest,
/// so no first-order lateral stiffness) add nothing measurable.
#[test]
fn tethered_node_under_a_static_load_displaces_load_over_stiffness() {
    let (k, f) = (50.0, 0.02);
    // EA = 1 N: the membrane stiffening of the stretched neighbours, EA/l (δ/l)²/2 per side,
    // is 1e-5 of the tether's.
    let mut b = body(10, 1.0, 1e-9);
    for i in 0..=10 {
        if i != 5 {
            b.anchors.push(anchor_node(i));
        }
    }
    b.tethers.push(TetherSpec {
        segment: None,
        node: Some(5),
        s_from: None,
        s_to: None,
        stiffness: Some(k),
        damping: Some(0.1),
        stiffness_per_length: None,
        damping_per_length: None,
    });
    let sc = lone_colon(b);
    let mut sim = Simulation::new(&sc).unwrap();
    sim.set_colon_external_force(5, V3::new(0.0, 0.0, f));
    for _ in 0..100 {
        sim.step_scripted(sc.internal_step).unwrap();
    }
    let cb = sim.colon_body().unwrap();
    let d = sim.outputs().colon_nodes[5] - cb.rest[5];
    eprintln!("tethered node: {:.6e} m, F/k = {:.6e} m", d.z, f / k);
    assert!((d.z - f / k).abs() <= 0.01 * f / k, "{} vs {}", d.z, f / k);
    assert!((sim.outputs().max_tether_stretch - d.norm()).abs() < 1e-15);
}

/// Motion-driven insertion into a 90° bend (the discretization test's bend, 5 mm colon
/// elements, 30 scope segments).
fn bend(colon: Option<ColonBodySpec>) -> Scenario {
    let mut sc = Scenario::straight_lumen(30, 0.4, 0.03, 0.012, 0.5);
    sc.scope.radius = 0.006;
    sc.scope.drag = 2.0;
    sc.scope.bending_damping = 0.003;
    sc.scope.axial_damping = 2.0;
    sc.colon.centreline = CentrelineSpec::Arc {
        lead: 0.08,
        radius: 0.06,
        angle: std::f64::consts::FRAC_PI_2,
        tail: 0.25,
    };
    sc.colon.funnel_length = 0.02;
    sc.colon.sample_spacing = 1e-3;
    sc.contact.wall_stiffness = 1e4;
    sc.contact.wall_damping = 50.0;
    sc.contact.mu_static = 0.3;
    sc.contact.mu_kinetic = 0.3;
    sc.internal_step = 0.005;
    sc.duration = 5.0;
    sc.drive.initial_depth = 0.03;
    sc.drive.insertion = Schedule::Ramp {
        start: 0.03,
        rate: 0.03,
        t0: 0.0,
        end: None,
    };
    sc.colon.body = colon;
    sc
}

/// A colon held at every node by stiff tethers (10⁴ × the wall's per-length stiffness)
/// reproduces the rigid colon: peak and mean handle force within 1 %.
#[test]
fn colon_tethered_stiffly_everywhere_reproduces_the_rigid_colon() {
    let rigid = bend(None);
    let s_end = 0.08 + 0.06 * std::f64::consts::FRAC_PI_2 + 0.25;
    let mut b = body((s_end / 0.005).round() as usize, 500.0, 0.0025);
    b.tethers.push(tether_range(0.0, s_end, 1e8, 0.0));
    let soft = bend(Some(b));
    let run = |sc: &Scenario| {
        let mut sim = Simulation::new(sc).unwrap();
        let steps = (sc.duration / sc.internal_step).round() as usize;
        let (mut peak, mut sum, mut stretch) = (0.0f64, 0.0, 0.0f64);
        for _ in 0..steps {
            let o = sim.step_scripted(sc.internal_step).unwrap();
            peak = peak.max(o.handle_force);
            sum += o.handle_force;
            stretch = stretch.max(o.max_tether_stretch);
        }
        (peak, sum / steps as f64, stretch, sim.stats().relayouts)
    };
    let (p0, m0, _, _) = run(&rigid);
    let (p1, m1, st, relayouts) = run(&soft);
    eprintln!(
        "rigid: peak {p0:.5} N mean {m0:.5} N; tethered colon: peak {p1:.5} N ({:+.3} %) mean \
         {m1:.5} N ({:+.3} %), largest tether stretch {st:.2e} m, {relayouts} relayouts",
        100.0 * (p1 - p0) / p0,
        100.0 * (m1 - m0) / m0
    );
    assert!((p1 - p0).abs() <= 0.01 * p0, "peak {p1} vs {p0}");
    assert!((m1 - m0).abs() <= 0.01 * m0, "mean {m1} vs {m0}");
}

/// Scope and colon exchange equal and opposite forces at every step: the force on the scope
/// from the colon wall (from the impulses, scope side) plus what the colon's own equations
/// require from contact at its free nodes ((H v + q)/h, independent of the impulses' read-back)
/// plus what the anchors carry, sums to zero, to the solver's tolerance (1e-6 of the force
/// scale), in a soft colon on mesenteric tethers that visibly moves — with the linear wall law
/// and Coulomb friction, and with the Hertz law (n = 1.5) and stick–slip friction.
#[test]
fn contact_forces_on_scope_and_colon_balance_at_every_step() {
    let s_end = 0.08 + 0.06 * std::f64::consts::FRAC_PI_2 + 0.25;
    let mut b = body(40, 50.0, 0.0025);
    b.drag = 0.5;
    b.anchors.push(AnchorSpec {
        segment: None,
        node: None,
        s_from: Some(0.0),
        s_to: Some(0.04),
    });
    b.tethers.push(tether_range(0.04, s_end, 200.0, 1.0));
    let linear = bend(Some(b));
    let mut hertz = linear.clone();
    hertz.contact.law = NormalLaw::Hertz;
    hertz.contact.exponent = Some(1.5);
    // K′ δ^1.5 equal to the linear law's K′ δ at δ = 1 mm.
    hertz.contact.wall_stiffness = linear.contact.wall_stiffness / 1e-3f64.sqrt();
    hertz.contact.wall_damping = 0.0;
    hertz.contact.friction = FrictionLaw::StickSlip;
    hertz.contact.threshold_velocity = Some(0.01);
    for (name, sc) in [
        ("linear, Coulomb", &linear),
        ("Hertz 1.5, stick-slip", &hertz),
    ] {
        let mut sim = Simulation::new(sc).unwrap();
        let fixed = sim.colon_body().unwrap().fixed.clone();
        let mut worst = 0.0f64;
        let mut moved = 0.0f64;
        let mut peak_force = 0.0f64;
        for _ in 0..800 {
            let o = sim.step_scripted(sc.internal_step).unwrap();
            let mut sum = o.colon_force;
            let mut scale = o.colon_force.norm();
            for (i, fx) in fixed.iter().enumerate() {
                let f = if *fx {
                    o.colon_contact_force[i]
                } else {
                    o.colon_balance_force[i]
                };
                sum += f;
                scale = scale.max(f.norm());
            }
            peak_force = peak_force.max(o.colon_force.norm());
            if scale > 1e-3 {
                worst = worst.max(sum.norm() / scale);
            }
            moved = moved.max(o.max_tether_stretch);
        }
        eprintln!(
            "momentum ({name}): worst |Σ F| / scale = {worst:.2e}, peak colon force \
             {peak_force:.3} N, largest tether stretch {moved:.2e} m, {} relayouts",
            sim.stats().relayouts
        );
        assert!(
            peak_force > 0.05,
            "{name}: the scope must press on the colon"
        );
        assert!(moved > 1e-4, "{name}: the colon must move");
        assert!(worst < 1e-6, "{name}: {worst}");
    }
}

fn expect_field(sc: &Scenario, field: &str) {
    match sc.validate() {
        Err(ScenarioError::Invalid { field: f, .. }) => assert_eq!(f, field),
        other => panic!("expected an error on {field}, got {other:?}"),
    }
}

#[test]
fn bad_colon_bodies_are_rejected_with_the_field_named() {
    let base = || lone_colon(body(10, 500.0, 0.0025));
    base().validate().unwrap();
    let mut sc = base();
    sc.colon.body.as_mut().unwrap().elements = 1;
    expect_field(&sc, "colon.body.elements");
    let mut sc = base();
    sc.colon.body.as_mut().unwrap().bending_stiffness = f64::NAN;
    expect_field(&sc, "colon.body.bending_stiffness");
    let mut sc = base();
    sc.colon.body.as_mut().unwrap().axial_stiffness = -1.0;
    expect_field(&sc, "colon.body.axial_stiffness");
    let mut sc = base();
    sc.colon.body.as_mut().unwrap().drag = 0.0;
    expect_field(&sc, "colon.body.drag");
    let mut sc = base();
    sc.colon.body.as_mut().unwrap().compression_stiffness = Some(600.0);
    expect_field(&sc, "colon.body.compression_stiffness");
    let mut sc = base();
    sc.colon.body.as_mut().unwrap().compression_stiffness = Some(0.0);
    expect_field(&sc, "colon.body.compression_stiffness");
    // Anchors: none at the anus; a node beyond the colon; both selectors; an inverted range.
    let mut sc = base();
    sc.colon.body.as_mut().unwrap().anchors = vec![anchor_node(3)];
    expect_field(&sc, "colon.body.anchors");
    let mut sc = base();
    sc.colon
        .body
        .as_mut()
        .unwrap()
        .anchors
        .push(anchor_node(11));
    expect_field(&sc, "colon.body.anchors[1].node");
    let mut sc = base();
    sc.colon.body.as_mut().unwrap().anchors.push(AnchorSpec {
        segment: None,
        node: Some(2),
        s_from: Some(0.1),
        s_to: None,
    });
    expect_field(&sc, "colon.body.anchors[1]");
    let mut sc = base();
    sc.colon.body.as_mut().unwrap().anchors.push(AnchorSpec {
        segment: None,
        node: None,
        s_from: Some(0.3),
        s_to: Some(0.1),
    });
    expect_field(&sc, "colon.body.anchors[1].s_to");
    // Tethers: missing stiffness, a per-length stiffness on a node, a negative damping.
    let mut sc = base();
    let mut t = tether_range(0.1, 0.2, 10.0, 0.0);
    t.stiffness_per_length = None;
    sc.colon.body.as_mut().unwrap().tethers.push(t);
    expect_field(&sc, "colon.body.tethers[0].stiffness_per_length");
    let mut sc = base();
    let mut t = tether_range(0.1, 0.2, 10.0, 0.0);
    t.node = Some(3);
    t.s_from = None;
    t.s_to = None;
    sc.colon.body.as_mut().unwrap().tethers.push(t);
    expect_field(&sc, "colon.body.tethers[0]");
    let mut sc = base();
    sc.colon
        .body
        .as_mut()
        .unwrap()
        .tethers
        .push(tether_range(0.1, 0.2, 10.0, -1.0));
    expect_field(&sc, "colon.body.tethers[0].damping_per_length");
    // Unknown fields in the TOML table are a parse error naming the field.
    let text = base()
        .to_toml_string()
        .replace("axial_stiffness = 500.0", "axial_stiffnes = 500.0");
    match Scenario::from_toml_str(&text) {
        Err(ScenarioError::Parse(m)) => assert!(m.contains("axial_stiffnes"), "{m}"),
        other => panic!("{other:?}"),
    }
}

/// The soft tethered colon of the momentum test.
fn soft_bend() -> Scenario {
    let s_end = 0.08 + 0.06 * std::f64::consts::FRAC_PI_2 + 0.25;
    let mut b = body(40, 50.0, 0.0025);
    b.drag = 0.5;
    b.axial_damping = 0.5;
    b.bending_damping = 1e-4;
    b.anchors.push(AnchorSpec {
        segment: None,
        node: None,
        s_from: Some(0.0),
        s_to: Some(0.04),
    });
    b.tethers.push(tether_range(0.04, s_end, 200.0, 1.0));
    bend(Some(b))
}

/// Energy over a whole run with a moving colon: the hand's work equals the change of stored
/// energy (scope and colon elastic, tethers, wall, kinetic) plus what was dissipated (scope and
/// colon viscosities and drag, tether dampers, friction, wall damping, the implicit step),
/// within 1 %, quasi-static and dynamic. Every term is a separate output.
#[test]
fn deformable_colon_balances_its_energy() {
    let qs = soft_bend();
    let mut dy = soft_bend();
    dy.mode = ves_physics::ModelMode::Dynamic;
    dy.scope.mass_per_length = 0.2;
    dy.internal_step = 0.001;
    if let Some(b) = dy.colon.body.as_mut() {
        b.mass_per_length = 0.0853;
    }
    for (name, sc, steps) in [("quasi-static", &qs, 800), ("dynamic", &dy, 4000)] {
        let mut sim = Simulation::new(sc).unwrap();
        let h = sc.internal_step;
        let stored = |o: &ves_physics::StepOutputs| {
            o.elastic_energy
                + o.colon_elastic_energy
                + o.wall_energy
                + o.gravity_energy
                + o.kinetic_energy
        };
        let e0 = stored(sim.outputs());
        let (mut input, mut diss, mut num, mut colon_e) = (0.0, 0.0, 0.0, 0.0f64);
        for _ in 0..steps {
            let o = sim.step_scripted(h).unwrap();
            input += o.input_power * h;
            diss += o.dissipated_power * h;
            num += o.integrator_dissipation * h;
            colon_e = colon_e.max(o.colon_elastic_energy);
        }
        let de = stored(sim.outputs()) - e0;
        let residual = input - de - diss - num;
        eprintln!(
            "{name}: input {input:.6e} J = stored {de:.6e} + dissipated {diss:.6e} + integrator \
             {num:.6e} (residual {:.3} % of the input); colon elastic energy up to {colon_e:.3e} J",
            100.0 * residual / input
        );
        assert!(
            colon_e > 0.05 * input,
            "{name}: the colon must store energy"
        );
        assert!(
            residual.abs() <= 0.01 * input,
            "{name}: {residual} of {input}"
        );
    }
}
