//! The beam-element report's setup (Gupta and Agarwal 2019, "Flexible Endoscopic Robot") in a
//! deformable, anchored colon, as the report has it: the 10-element 0.6 m scope pushed at
//! constant rear velocity into the 23-element 1.38 m planar colon (EA 500, EI 0.0025, mass
//! 0.08532 kg/m), anchored at three nodes, μ = 0.4, 5 s in 20,000 steps
//! (`validation/cases/seed2_deformable.toml`). Reports the push force, the colon's
//! deformation, the scope's bending stress over time, and both bodies at four instants.

use anyhow::Result;
use plotters::prelude::*;
use ves_physics::Scenario;

use crate::case::{CaseOutput, Ctx, Metric};
use crate::plot::{draw_panel, init_fonts, perr, Panel, Series, PALETTE};
use crate::scene::{
    bounds, draw_scene, force_scale, Projection, SceneStyle, CAPTION, LABEL_BOTTOM, LABEL_LEFT,
};
use crate::trace::{run_scenario, Frame};

/// The scenario file text (`validation/cases/seed2_deformable.toml`).
pub const SCENARIO_TOML: &str = include_str!("../../cases/seed2_deformable.toml");

/// The scenario.
pub fn scenario() -> Result<Scenario> {
    Ok(Scenario::from_toml_str(SCENARIO_TOML)?)
}

/// Largest displacement of a colon node from its position in the first frame [m].
#[must_use]
pub fn colon_displacement(first: &Frame, f: &Frame) -> f64 {
    f.colon_nodes
        .iter()
        .zip(&first.colon_nodes)
        .map(|(a, b)| {
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
        })
        .fold(0.0, f64::max)
}

/// Peak bending stress of the scope [Pa]: at every joint the discrete curvature
/// κ = 2 tan(φ/2) / l̄ (φ the turning angle, l̄ the mean of the adjacent segments), the moment
/// M = EI κ, and the stress of a homogeneous solid circular section of the scope's radius r,
/// σ = M r / I with I = π r⁴ / 4 (an idealization: the report's stress of its beam elements).
#[must_use]
pub fn peak_bending_stress(f: &Frame, ei: f64, r: f64) -> f64 {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let inertia = std::f64::consts::PI * r.powi(4) / 4.0;
    let mut peak = 0.0f64;
    for i in 1..f.nodes.len().saturating_sub(1) {
        let ea = sub(f.nodes[i], f.nodes[i - 1]);
        let eb = sub(f.nodes[i + 1], f.nodes[i]);
        let (la, lb) = (dot(ea, ea).sqrt(), dot(eb, eb).sqrt());
        let phi = (dot(ea, eb) / (la * lb)).clamp(-1.0, 1.0).acos();
        let kappa = 2.0 * (0.5 * phi).tan() / (0.5 * (la + lb));
        peak = peak.max(ei * kappa * r / inertia);
    }
    peak
}

/// The case.
pub fn run(ctx: &Ctx) -> Result<CaseOutput> {
    init_fonts();
    let sc = scenario()?;
    let tr = run_scenario(&sc, 0.01)?;
    let mut out = CaseOutput::default();
    let first = tr.frames.first().expect("frames");
    let last = tr.frames.last().expect("frames");
    let (ei, r) = (sc.scope.bending_stiffness, sc.scope.radius);
    let max_of =
        |g: &dyn Fn(&Frame) -> f64| tr.frames.iter().map(g).fold(f64::NEG_INFINITY, f64::max);
    let peak = max_of(&|f| f.handle_force);
    let mean = tr.frames.iter().map(|f| f.handle_force).sum::<f64>() / tr.frames.len() as f64;
    let moved = max_of(&|f| colon_displacement(first, f));
    let stress = max_of(&|f| peak_bending_stress(f, ei, r));
    let anchors: Vec<usize> = sc
        .colon
        .body
        .as_ref()
        .map(|b| b.anchors.iter().filter_map(|a| a.node).collect())
        .unwrap_or_default();
    let anchor_drift = tr
        .frames
        .iter()
        .flat_map(|f| {
            anchors.iter().map(move |&i| {
                let (a, b) = (f.colon_nodes[i], first.colon_nodes[i]);
                ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
            })
        })
        .fold(0.0, f64::max);
    let out_of_plane = tr
        .frames
        .iter()
        .flat_map(|f| f.nodes.iter().chain(&f.colon_nodes).map(|p| p[2].abs()))
        .fold(0.0, f64::max);
    let m = &mut out.metrics;
    m.push(Metric::between(
        "steps (report: 20,000 in 5 s)",
        tr.steps as f64,
        "",
        20_000.0,
        20_000.0,
    ));
    m.push(Metric::at_most(
        "solver failures",
        tr.stats.failures as f64,
        "",
        0.0,
    ));
    m.push(Metric::between(
        "peak push force (plausibility: hand forces > 9.8 N are rare, Appleyard et al. 2000)",
        peak,
        "N",
        1e-3,
        9.8,
    ));
    m.push(Metric::info("mean push force", mean, "N"));
    m.push(Metric::at_least(
        "largest colon node displacement (the colon moves)",
        moved,
        "m",
        1e-3,
    ));
    m.push(Metric::at_most(
        "largest anchor displacement",
        anchor_drift,
        "m",
        0.0,
    ));
    m.push(Metric::at_most(
        "largest out-of-plane coordinate (planar mode)",
        out_of_plane,
        "m",
        1e-12,
    ));
    m.push(Metric::info(
        "peak scope bending stress (solid section of the scope's radius)",
        stress,
        "Pa",
    ));
    m.push(Metric::info(
        "program pattern rebuilds (contacts changing colon element)",
        tr.stats.relayouts as f64,
        "",
    ));
    out.notes.push(format!(
        "{} steps in {:.1} s wall time; the colon's largest node displacement {:.1} mm; the three \
         anchors (nodes {anchors:?}) are assumed (the report shows them only in its Fig. 9).",
        tr.steps,
        tr.wall_seconds,
        1e3 * moved
    ));

    // Figure 1: forces, colon deformation and scope stress over time.
    let file = "seed2_deformable.png";
    let path = ctx.path(file);
    let (w, h) = (1500u32, 560u32);
    let root = BitMapBackend::new(&path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(perr)?;
    let areas = root.split_evenly((1, 3));
    draw_panel(
        &areas[0],
        &Panel {
            legend_left: true,
            ..Panel::new("Push force at the rear end", "time [s]", "force [N]")
                .with(Series::line(
                    "push force (handle)",
                    tr.series(|f| f.handle_force),
                    PALETTE[0],
                ))
                .with(Series::dashed(
                    "colon reactive force (axial)",
                    tr.series(|f| f.colon_axial_force),
                    PALETTE[1],
                ))
        },
    )?;
    draw_panel(
        &areas[1],
        &Panel::new(
            "Colon deformation",
            "time [s]",
            "largest node displacement [mm]",
        )
        .with(Series::line(
            "colon",
            tr.series(|f| 1e3 * colon_displacement(first, f)),
            PALETTE[2],
        )),
    )?;
    draw_panel(
        &areas[2],
        &Panel::new("Scope bending stress", "time [s]", "peak stress [kPa]").with(Series::line(
            "scope (solid section)",
            tr.series(|f| 1e-3 * peak_bending_stress(f, ei, r)),
            PALETTE[3],
        )),
    )?;
    root.present().map_err(perr)?;
    out.plots.push(file.into());

    // Figure 2: both bodies at four instants.
    let file = "seed2_deformable_bodies.png";
    let path = ctx.path(file);
    let (w, h) = (1500u32, 1100u32);
    let root = BitMapBackend::new(&path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(perr)?;
    let cells = root.split_evenly((2, 2));
    let style = SceneStyle {
        force_scale: force_scale(&tr, 0.04),
        circle_spacing: 0.01,
        range: bounds(
            &tr,
            Projection::Xy,
            f64::from(w / 2 - LABEL_LEFT - 20),
            f64::from(h / 2 - LABEL_BOTTOM - CAPTION),
        ),
    };
    let t_end = last.t;
    for (k, cell) in cells.iter().enumerate() {
        let f = tr.frame_at(t_end * (k as f64 + 1.0) / 4.0);
        let at = tr.at_frame(f);
        draw_scene(
            cell,
            &at,
            f,
            Projection::Xy,
            &style,
            &format!(
                "t = {:.2} s: colon moved up to {:.1} mm",
                f.t,
                1e3 * colon_displacement(first, f)
            ),
            &[],
        )?;
    }
    root.present().map_err(perr)?;
    out.plots.push(file.into());
    Ok(out)
}
