//! Analytic cases of the physics core, with the tolerances that are the acceptance
//! criteria of the physics issue.

use ves_validation::analytic;

#[test]
fn cantilever_within_3_percent_for_20_segments_and_converging() {
    let mut errs = Vec::new();
    for n in [5, 10, 20, 40] {
        let c = analytic::cantilever(n).unwrap();
        println!(
            "N={n}: deflection {:.6e} vs {:.6e} ({:.3}%), rotation {:.6e} vs {:.6e} ({:.3}%)",
            c.deflection.simulated,
            c.deflection.reference,
            100.0 * c.deflection.rel_error(),
            c.rotation.simulated,
            c.rotation.reference,
            100.0 * c.rotation.rel_error()
        );
        if n >= 20 {
            assert!(c.deflection.rel_error() < 0.03, "deflection N={n}");
            assert!(c.rotation.rel_error() < 0.03, "rotation N={n}");
        }
        errs.push(c.deflection.rel_error());
    }
    assert!(
        errs.windows(2).all(|w| w[1] <= w[0] + 1e-4),
        "converges: {errs:?}"
    );
}

#[test]
fn capstan_ratio_within_2_percent() {
    for (mu, theta) in [
        (0.3, std::f64::consts::FRAC_PI_2),
        (0.5, std::f64::consts::PI),
    ] {
        let c = analytic::capstan(mu, theta).unwrap();
        println!(
            "mu={mu} theta={theta:.4}: pull {:.4} N hold {:.4} N ratio {:.4} vs {:.4} ({:.2}%)",
            c.pull,
            c.hold,
            c.ratio.simulated,
            c.ratio.reference,
            100.0 * c.ratio.rel_error()
        );
        assert!(c.ratio.rel_error() < 0.02);
    }
}

#[test]
fn stick_below_mu_s_and_slide_with_mu_d_above() {
    let r = analytic::stick_slip(0.3, 0.2).unwrap();
    println!("{r:?}");
    // Part of the lateral load is carried by bending near the clamped handle; the friction
    // law is checked against the normal force the wall actually carries.
    assert!(
        (r.normal - r.load).abs() < 0.05 * r.load,
        "wall carries the load"
    );
    assert!(
        r.stick_displacement.abs() < 1e-4,
        "holds still: {}",
        r.stick_displacement
    );
    assert!(
        r.slip_displacement > 1e-2,
        "slides: {}",
        r.slip_displacement
    );
    assert!(r.static_friction.rel_error() < 0.02);
    assert!(r.kinetic_friction.rel_error() < 0.02);
}

#[test]
fn straight_lumen_tip_follows_shaft() {
    let r = analytic::straight_lumen().unwrap();
    println!("{r:?}");
    assert!(r.advance_ratio > 0.99);
    assert!(r.normal > 0.5 * r.weight_inside && r.normal < 1.001 * r.weight_inside);
    assert!(r.friction.rel_error() < 0.02);
}

#[test]
fn euler_buckling_onset_within_5_percent() {
    let b = analytic::euler_buckling().unwrap();
    println!("{b:?}");
    assert!(b.critical.rel_error() < 0.05);
    assert!(b.post_buckling_deflection > 0.01, "buckled above P_cr");
}
