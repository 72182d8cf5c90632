//! VES Fig. 8: the force simulation ability of the VES-II rig, from the device bridge's
//! closed-loop reproduction (`ves_device_bridge::fig8`): free mode (a) and elastic mode (b)
//! for three virtual spring stiffnesses, with the rollers sticking and, with a low roller
//! preload, slipping.

use anyhow::Result;
use ves_device_bridge::config::RigConfig;
use ves_device_bridge::fig8::{self, ElasticCurve, ElasticModeParams, FreeModeParams};

use crate::case::{CaseOutput, Ctx, Metric};
use crate::plot::{draw_panels, Panel, Series, PALETTE};

fn elastic_panel(title: &str, curves: &[ElasticCurve]) -> Panel {
    let mut p = Panel::new(title, "deformation [mm]", "reactive force [N]");
    for (k, c) in curves.iter().enumerate() {
        let col = PALETTE[k % PALETTE.len()];
        let step = (c.curve.len() / 400).max(1);
        p.series.push(Series::points(
            format!("measured, k = {} N/m", c.stiffness_n_per_m),
            c.curve
                .iter()
                .step_by(step)
                .map(|&(d, f)| (d * 1e3, f))
                .collect(),
            col,
        ));
        let dmax = c.curve.iter().fold(0.0f64, |m, q| m.max(q.0));
        p.series.push(Series::line(
            "",
            vec![(0.0, 0.0), (dmax * 1e3, c.stiffness_n_per_m * dmax)],
            col,
        ));
    }
    if let Some(s) = p.series.iter_mut().find(|s| s.label.is_empty()) {
        s.label = "theory F = k·d (solid lines)".into();
        s.color = PALETTE[0];
    }
    for s in &mut p.series {
        if let crate::plot::Style::Points(_) = s.style {
            s.style = crate::plot::Style::Points(2);
        }
    }
    p
}

/// The case.
pub fn run(ctx: &Ctx) -> Result<CaseOutput> {
    let mut out = CaseOutput::default();
    let free = fig8::free_mode(&FreeModeParams::default())?;
    let stick = fig8::elastic_mode(&ElasticModeParams::default())?;
    let mut slip_cfg = RigConfig::default();
    // As the device-bridge test: a low roller preload (static thrust capacity ≈ 5.7 N < 8 N
    // peak) and a position loop allowed the full static traction, like the paper's untuned servo.
    slip_cfg.rollers.preload_n = 4.5;
    slip_cfg.servo.traction_fraction = 1.0;
    let slip = fig8::elastic_mode(&ElasticModeParams {
        config: slip_cfg,
        ..ElasticModeParams::default()
    })?;
    fig8::write_samples_csv(&ctx.path("fig8_free_mode.csv"), &free.samples)?;
    fig8::write_elastic_csv(&ctx.path("fig8_elastic_mode.csv"), &stick)?;
    fig8::write_elastic_csv(&ctx.path("fig8_elastic_mode_slip.csv"), &slip)?;
    out.files.extend(
        [
            "fig8_free_mode.csv",
            "fig8_elastic_mode.csv",
            "fig8_elastic_mode_slip.csv",
        ]
        .map(String::from),
    );

    let m = &mut out.metrics;
    m.push(Metric::at_most(
        "free mode: RMS hand force during the move (paper: \"almost zero\")",
        free.rms_hand_force_n,
        "N",
        0.1,
    ));
    m.push(Metric::at_most(
        "free mode: RMS measured (sensor) force",
        free.rms_measured_force_n,
        "N",
        0.1,
    ));
    m.push(Metric::info(
        "free mode: peak hand force",
        free.peak_hand_force_n,
        "N",
    ));
    for c in &stick {
        let k = c.stiffness_n_per_m;
        m.push(Metric::at_most(
            format!("elastic k = {k} N/m: |slope − k| / k"),
            c.slope_error_rel.abs(),
            "",
            0.05,
        ));
        m.push(Metric::at_most(
            format!("elastic k = {k} N/m: |return to contact depth error|"),
            c.return_error_m.abs(),
            "m",
            5e-4,
        ));
        m.push(Metric::at_most(
            format!("elastic k = {k} N/m: slip fraction (rollers stick)"),
            c.slip_fraction,
            "",
            0.0,
        ));
    }
    for c in &slip {
        let k = c.stiffness_n_per_m;
        m.push(Metric::at_least(
            format!("slip, k = {k} N/m: max deviation from F = k·d / peak (paper: diverges)"),
            c.max_line_deviation_rel,
            "",
            0.15,
        ));
        m.push(Metric::at_most(
            format!("slip, k = {k} N/m: |return to contact depth error|"),
            c.return_error_m.abs(),
            "m",
            5e-4,
        ));
    }
    out.notes.push(
        "Paper Fig. 8(a): \"the reactive force is almost zero\"; Fig. 8(b): the force rises with deformation for three \
         stiffnesses and diverges from the theoretical line when the static friction between rollers and endoscope is \
         overcome; the endoscope returns to where contact began. Tolerances as in `device-bridge/tests/fig8.rs`."
            .into(),
    );

    // Plots.
    let t0 = free.samples.first().map_or(0.0, |s| s.t_s);
    let fa_depth = Panel::new("Fig. 8(a) free mode: depth", "time [s]", "depth [mm]")
        .with(Series::dashed(
            "hand",
            free.samples
                .iter()
                .map(|s| (s.t_s - t0, s.hand_depth_m * 1e3))
                .collect(),
            PALETTE[6],
        ))
        .with(Series::line(
            "scope",
            free.samples
                .iter()
                .map(|s| (s.t_s - t0, s.scope_depth_m * 1e3))
                .collect(),
            PALETTE[0],
        ));
    let fa_force = Panel {
        y_range: Some((-1.0, 1.0)),
        ..Panel::new(
            "Fig. 8(a) free mode: reactive force",
            "time [s]",
            "force [N]",
        )
        .with(Series::line(
            "hand force (true)",
            free.samples
                .iter()
                .map(|s| (s.t_s - t0, s.hand_force_n))
                .collect(),
            PALETTE[1],
        ))
        .with(Series::line(
            "sensor force (measured)",
            free.samples
                .iter()
                .map(|s| (s.t_s - t0, s.measured_force_n))
                .collect(),
            PALETTE[2],
        ))
    };
    draw_panels(
        &ctx.path("fig8a_free_mode.png"),
        (1000, 700),
        2,
        1,
        &[fa_depth, fa_force],
    )?;
    out.plots.push("fig8a_free_mode.png".into());
    let fb = elastic_panel("Fig. 8(b) elastic mode, rollers stick", &stick);
    let fb_slip = elastic_panel("Fig. 8(b) elastic mode, low preload: rollers slip", &slip);
    draw_panels(
        &ctx.path("fig8b_elastic_mode.png"),
        (1000, 900),
        2,
        1,
        &[fb, fb_slip],
    )?;
    out.plots.push("fig8b_elastic_mode.png".into());
    Ok(out)
}
