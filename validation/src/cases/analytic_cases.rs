//! Analytic cases (`crate::analytic`, run on the physics core): cantilever, capstan for
//! several μ and Θ, Euler buckling, stick/slip threshold, straight lumen — simulated versus
//! formula, with the relative errors plotted against their tolerances.

use std::f64::consts::{FRAC_PI_2, PI};

use anyhow::Result;

use crate::analytic;
use crate::case::{CaseOutput, Ctx, Metric};
use crate::plot::{draw_panels, Panel, Scale, Series, PALETTE};

/// Capstan (μ, Θ) pairs.
pub const CAPSTAN: [(f64, f64); 5] = [
    (0.1, FRAC_PI_2),
    (0.3, FRAC_PI_2),
    (0.5, FRAC_PI_2),
    (0.3, PI),
    (0.5, PI),
];
/// Cantilever segment counts.
pub const CANTILEVER_N: [usize; 4] = [5, 10, 20, 40];

/// The case.
pub fn run(ctx: &Ctx) -> Result<CaseOutput> {
    let mut out = CaseOutput::default();
    // (label, rel. error, tolerance) for the summary panel.
    let mut errs: Vec<(String, f64, f64)> = Vec::new();
    let push = |out: &mut CaseOutput,
                label: String,
                rel: f64,
                tol: f64,
                errs: &mut Vec<(String, f64, f64)>| {
        out.metrics.push(Metric::at_most(
            format!("{label}: relative error"),
            rel,
            "",
            tol,
        ));
        errs.push((label, rel, tol));
    };

    // Cantilever: δ = F L³ / (3 EI), tip rotation F L² / (2 EI).
    let mut cant = Vec::new();
    for n in CANTILEVER_N {
        let c = analytic::cantilever(n)?;
        if n >= 20 {
            push(
                &mut out,
                format!("cantilever N={n} deflection"),
                c.deflection.rel_error(),
                0.03,
                &mut errs,
            );
            push(
                &mut out,
                format!("cantilever N={n} rotation"),
                c.rotation.rel_error(),
                0.03,
                &mut errs,
            );
        } else {
            out.metrics.push(Metric::info(
                format!("cantilever N={n} deflection: relative error"),
                c.deflection.rel_error(),
                "",
            ));
        }
        cant.push((n, c));
    }
    let converging = cant
        .windows(2)
        .all(|w| w[1].1.deflection.rel_error() <= w[0].1.deflection.rel_error() + 1e-4);
    out.metrics.push(Metric::flag(
        "cantilever error decreases with N",
        converging,
    ));

    // Capstan: T_pull / T_hold = e^{μΘ}.
    let mut cap = Vec::new();
    for (mu, theta) in CAPSTAN {
        let c = analytic::capstan(mu, theta)?;
        push(
            &mut out,
            format!("capstan μ={mu} Θ={:.0}°", theta.to_degrees()),
            c.ratio.rel_error(),
            0.02,
            &mut errs,
        );
        cap.push((mu, theta, c));
    }

    // Stick/slip threshold μ_s N, sliding friction μ_d N.
    let ss = analytic::stick_slip(0.3, 0.2)?;
    push(
        &mut out,
        "stick/slip static friction".into(),
        ss.static_friction.rel_error(),
        0.02,
        &mut errs,
    );
    push(
        &mut out,
        "stick/slip kinetic friction".into(),
        ss.kinetic_friction.rel_error(),
        0.02,
        &mut errs,
    );
    out.metrics.push(Metric::at_most(
        "stick/slip: displacement at 0.9 μ_s N (holds)",
        ss.stick_displacement.abs(),
        "m",
        1e-4,
    ));
    out.metrics.push(Metric::at_least(
        "stick/slip: displacement at 1.1 μ_s N (slides)",
        ss.slip_displacement,
        "m",
        1e-2,
    ));

    // Euler buckling P_cr = π² EI / (4 L²).
    let b = analytic::euler_buckling()?;
    push(
        &mut out,
        "Euler buckling P_cr".into(),
        b.critical.rel_error(),
        0.05,
        &mut errs,
    );
    out.metrics.push(Metric::at_least(
        "buckling: lateral deflection at 1.2 P_cr",
        b.post_buckling_deflection,
        "m",
        0.01,
    ));

    // Straight lumen: tip advance = shaft advance, handle force = μ × normal load.
    let sl = analytic::straight_lumen()?;
    push(
        &mut out,
        "straight lumen friction μN".into(),
        sl.friction.rel_error(),
        0.02,
        &mut errs,
    );
    out.metrics.push(Metric::at_least(
        "straight lumen tip/shaft advance",
        sl.advance_ratio,
        "",
        0.99,
    ));

    out.notes.push(format!(
        "Capstan: {}. Buckling: P_cr simulated {:.4} N vs π²EI/(4L²) = {:.4} N. Stick/slip: normal {:.4} N for a {:.4} N load.",
        cap.iter()
            .map(|(mu, th, c)| format!(
                "μ={mu}, Θ={:.0}°: {:.4} vs e^(μΘ) = {:.4}",
                th.to_degrees(),
                c.ratio.simulated,
                c.ratio.reference
            ))
            .collect::<Vec<_>>()
            .join("; "),
        b.critical.simulated,
        b.critical.reference,
        ss.normal,
        ss.load
    ));

    // Plots.
    let p_cant = Panel {
        x_scale: Scale::Log,
        y_scale: Scale::Log,
        hlines: vec![(0.03, "tolerance 3 % (N ≥ 20)".into())],
        ..Panel::new(
            "Cantilever: relative error vs segments",
            "segments N",
            "relative error",
        )
        .with(Series::points(
            "tip deflection",
            cant.iter()
                .map(|(n, c)| (*n as f64, c.deflection.rel_error().max(1e-7)))
                .collect(),
            PALETTE[0],
        ))
        .with(Series::line(
            "",
            cant.iter()
                .map(|(n, c)| (*n as f64, c.deflection.rel_error().max(1e-7)))
                .collect(),
            PALETTE[0],
        ))
        .with(Series::points(
            "tip rotation",
            cant.iter()
                .map(|(n, c)| (*n as f64, c.rotation.rel_error().max(1e-7)))
                .collect(),
            PALETTE[1],
        ))
    };
    let emax = cap.iter().map(|c| c.2.ratio.reference).fold(1.0, f64::max) * 1.1;
    let p_cap = Panel::new(
        "Capstan: T_pull/T_hold vs e^(μΘ)",
        "e^(μΘ)",
        "simulated ratio",
    )
    .with(Series::line(
        "identity",
        vec![(1.0, 1.0), (emax, emax)],
        PALETTE[6],
    ))
    .with(Series::points(
        "simulated (μ, Θ) pairs",
        cap.iter()
            .map(|c| (c.2.ratio.reference, c.2.ratio.simulated))
            .collect(),
        PALETTE[1],
    ));
    let pc = b.critical.reference;
    let (p1, d1) = b.samples.first().copied().unwrap_or((0.0, 0.0));
    let amp: Vec<(f64, f64)> = (0..=80)
        .map(|i| f64::from(i) / 80.0 * 0.9 * pc)
        .map(|p| (p, d1 * (1.0 - p1 / pc) / (1.0 - p / pc)))
        .collect();
    let p_buck = Panel {
        vlines: vec![(pc, "P_cr = π²EI/(4L²)".into())],
        x_range: Some((0.0, 1.1 * pc)),
        ..Panel::new(
            "Euler buckling: pre-buckling equilibria",
            "thrust P [N]",
            "lateral tip deflection [m]",
        )
        .with(Series::points("simulated", b.samples.clone(), PALETTE[2]))
        .with(Series::dashed(
            "δ₁(1 − P₁/P_cr)/(1 − P/P_cr)",
            amp,
            PALETTE[6],
        ))
    };
    let p_err = Panel {
        y_scale: Scale::Log,
        ..Panel::new(
            "All analytic cases: relative error vs tolerance",
            "sub-case #",
            "relative error",
        )
        .with(Series::points(
            "relative error",
            errs.iter()
                .enumerate()
                .map(|(k, e)| (k as f64 + 1.0, e.1.max(1e-7)))
                .collect(),
            PALETTE[0],
        ))
        .with(Series::points(
            "tolerance",
            errs.iter()
                .enumerate()
                .map(|(k, e)| (k as f64 + 1.0, e.2))
                .collect(),
            PALETTE[1],
        ))
    };
    draw_panels(
        &ctx.path("analytic.png"),
        (1200, 900),
        2,
        2,
        &[p_cant, p_cap, p_buck, p_err],
    )?;
    out.plots.push("analytic.png".into());
    out.notes.push(format!(
        "Sub-cases in the error panel: {}.",
        errs.iter()
            .enumerate()
            .map(|(k, e)| format!("{} {}", k + 1, e.0))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    Ok(out)
}
