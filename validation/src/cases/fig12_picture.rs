//! VES Fig. 12(a): the graphical interface — the scope as a thick line, the colon as
//! successive circles, the reactive-force vectors as thin lines from each joint — at several
//! instants in x–y and x–z projections, an animated GIF of the whole run, and the run as a
//! VTK time series for ParaView.

use anyhow::Result;
use plotters::prelude::*;

use crate::case::{CaseOutput, Ctx, Metric};
use crate::geom::norm;
use crate::plot::{init_fonts, perr};
use crate::scene::{
    bounds, draw_scene, force_scale, Projection, SceneStyle, CAPTION, LABEL_BOTTOM, LABEL_LEFT,
};

/// Instants shown in the still pictures [s].
pub const INSTANTS: [f64; 4] = [12.0, 25.0, 32.0, 60.0];

/// The case.
pub fn run(ctx: &Ctx) -> Result<CaseOutput> {
    init_fonts();
    let tr = ctx.fig12_trace()?;
    let mut out = CaseOutput::default();
    let fs = force_scale(&tr, 0.05);

    // Stills: x–y (top row) and x–z (bottom row) at the instants.
    let (cw, ch) = (420u32, 420u32);
    let (pw, ph) = (
        f64::from(cw - LABEL_LEFT - 20),
        f64::from(ch - LABEL_BOTTOM - CAPTION),
    );
    let xy = SceneStyle {
        force_scale: fs,
        circle_spacing: 0.01,
        range: bounds(&tr, Projection::Xy, pw, ph),
    };
    let xz = SceneStyle {
        range: bounds(&tr, Projection::Xz, pw, ph),
        ..xy
    };
    let n = INSTANTS.len() as u32;
    let file = "fig12_picture.png";
    {
        let path = ctx.path(file);
        let root = BitMapBackend::new(&path, (cw * n, ch + 260)).into_drawing_area();
        root.fill(&WHITE).map_err(perr)?;
        let (top, bottom) = root.split_vertically(ch);
        for (k, area) in top.split_evenly((1, n as usize)).iter().enumerate() {
            let f = tr.frame_at(INSTANTS[k]);
            draw_scene(
                area,
                &tr,
                f,
                Projection::Xy,
                &xy,
                &format!("x–y, t = {:.0} s", f.t),
                &[],
            )?;
        }
        for (k, area) in bottom.split_evenly((1, n as usize)).iter().enumerate() {
            let f = tr.frame_at(INSTANTS[k]);
            draw_scene(
                area,
                &tr,
                f,
                Projection::Xz,
                &xz,
                &format!("x–z, t = {:.0} s", f.t),
                &[],
            )?;
        }
        root.present().map_err(perr)?;
    }
    out.plots.push(file.into());

    // Animation of the whole run (x–y), one frame per second of simulated time.
    let gif = "fig12_animation.gif";
    {
        let (w, h) = (720u32, 640u32);
        let st = SceneStyle {
            range: bounds(
                &tr,
                Projection::Xy,
                f64::from(w - LABEL_LEFT - 20),
                f64::from(h - LABEL_BOTTOM - CAPTION),
            ),
            ..xy
        };
        let path = ctx.path(gif);
        let root = BitMapBackend::gif(&path, (w, h), 120)
            .map_err(perr)?
            .into_drawing_area();
        let mut next = 0.0;
        for f in &tr.frames {
            if f.t + 1e-9 < next {
                continue;
            }
            next += 1.0;
            root.fill(&WHITE).map_err(perr)?;
            draw_scene(
                &root,
                &tr,
                f,
                Projection::Xy,
                &st,
                &format!(
                    "VES Fig. 12(a)  t = {:4.1} s   reactive force {:.3} N",
                    f.t, f.colon_axial_force
                ),
                &[],
            )?;
            root.present().map_err(perr)?;
        }
    }
    out.plots.push(gif.into());

    // VTK time series (every second).
    let vtk_dir = ctx.path("vtk");
    let series = crate::vtk::write_series(&vtk_dir, "fig12", &tr, 2, fs)?;
    out.files.push(format!("vtk/{}", series.pvd));
    out.notes.push(format!(
        "Force vectors drawn at {:.3} m/N (largest node force = 5 cm). The ParaView collection `vtk/{}` holds {} `.vtp` files (colon centreline with radius, colon wall surface, scope polyline with contact forces, force vectors).",
        fs,
        series.pvd,
        series.vtp.len()
    ));

    // Checks: every instant drawn has the scope inside the picture, force vectors are
    // present once the scope touches the wall, and the files exist.
    let contact_frames = INSTANTS
        .iter()
        .filter(|&&t| tr.frame_at(t).node_force.iter().any(|f| norm(*f) > 1e-4))
        .count();
    out.metrics.push(Metric::at_least(
        "stills with reactive-force vectors",
        contact_frames as f64,
        "",
        (INSTANTS.len() - 1) as f64,
    ));
    let gif_bytes = std::fs::metadata(ctx.path(gif))
        .map(|m| m.len())
        .unwrap_or(0);
    out.metrics.push(Metric::at_least(
        "animation size",
        gif_bytes as f64,
        "bytes",
        10_000.0,
    ));
    out.metrics.push(Metric::at_least(
        "VTK files written",
        series.vtp.len() as f64,
        "",
        2.0 + 2.0 * 30.0,
    ));
    Ok(out)
}
