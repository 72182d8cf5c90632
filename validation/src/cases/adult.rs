//! The main job checked against the literature: the adult colonoscopy
//! (`fmu/physics/scenarios/adult_colonoscopy.toml`) with the scripted expert and with the
//! novice's steady push, against the handle forces measured in real colonoscopies (Appleyard et
//! al. 2000: peak push 43 N; pushes above 9.8 N only ~5 % of the time). Reports force,
//! advance ratio, loop excess and the detector's loop state, and mesentery stretch over time and both scope shapes.

use anyhow::Result;
use plotters::prelude::*;
use ves_physics::Scenario;

use crate::case::{CaseOutput, Ctx, Metric};
use crate::plot::{draw_panel, init_fonts, perr, Panel, Series, PALETTE};
use crate::scene::{
    bounds, draw_scene, force_scale, Projection, SceneStyle, CAPTION, LABEL_BOTTOM, LABEL_LEFT,
};
use crate::trace::{run_scenario, Trace};

/// Peak push measured at the handle in real colonoscopies [N] (Appleyard et al. 2000).
pub const PEAK_PUSH_LITERATURE: f64 = 43.0;
/// The push that colonoscopists exceed only ~5 % of the time [N] (Appleyard et al. 2000).
pub const PUSH_THRESHOLD: f64 = 9.8;
/// A run of one of the two drivers; every derived quantity is the run's own live trainee
/// metrics, carried by each frame (`Frame::metrics`).
pub struct Driven {
    pub trace: Trace,
    /// Time at which the tip first came within the cecum tolerance of the end of the colon [s].
    pub cecum_at: Option<f64>,
}

/// Runs `scenario` (frames every 0.1 s).
pub fn drive(scenario: &Scenario) -> Result<Driven> {
    let trace = run_scenario(scenario, 0.1)?;
    let cecum_at = trace
        .frames
        .last()
        .map(|f| f.metrics.time_to_cecum)
        .filter(|&t| t >= 0.0);
    Ok(Driven { trace, cecum_at })
}

impl Driven {
    /// Largest push [N].
    #[must_use]
    pub fn peak_push(&self) -> f64 {
        self.trace
            .frames
            .iter()
            .map(|f| f.handle_force)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Fraction of the run's time with the push above `threshold` (frames are equally spaced).
    #[must_use]
    pub fn fraction_above(&self, threshold: f64) -> f64 {
        let n = self.trace.frames.len().max(1) as f64;
        self.trace
            .frames
            .iter()
            .filter(|f| f.handle_force > threshold)
            .count() as f64
            / n
    }

    /// Excess length of the loop detector at frame `k` [m].
    #[must_use]
    pub fn loop_length(&self, k: usize) -> f64 {
        self.trace.frames[k].metrics.loop_excess
    }

    /// Advance ratio at frame `k` (NaN while the shaft is not advancing).
    #[must_use]
    pub fn ratio(&self, k: usize) -> f64 {
        let m = &self.trace.frames[k].metrics;
        if m.advancing {
            m.advance_ratio
        } else {
            f64::NAN
        }
    }

    /// Fraction of the run's time in a loop (the detector's).
    #[must_use]
    pub fn loop_fraction(&self) -> f64 {
        self.trace
            .frames
            .last()
            .map_or(0.0, |f| f.metrics.loop_time_fraction)
    }
}

/// The detector's loop state at frame `k` drawn as a step line below zero [cm]: `base` without
/// a loop, one lower in an N-loop, two lower in an alpha loop.
fn loop_bar(d: &Driven, k: usize, base: f64) -> f64 {
    base - f64::from(d.trace.frames[k].metrics.loop_state.code())
}

/// The case.
pub fn run(ctx: &Ctx) -> Result<CaseOutput> {
    init_fonts();
    let expert = drive(&Scenario::case("adult")?)?;
    let novice = drive(&Scenario::case("adult_novice")?)?;
    let mut out = CaseOutput::default();
    let m = &mut out.metrics;
    m.push(Metric::flag(
        "expert reaches the cecum (tip within 3 cm of the end)",
        expert.cecum_at.is_some(),
    ));
    m.push(Metric::info(
        "expert: time to the cecum",
        expert.cecum_at.unwrap_or(f64::NAN),
        "s",
    ));
    m.push(Metric::at_most(
        "expert: peak push (Appleyard et al. 2000: 43 N)",
        expert.peak_push(),
        "N",
        PEAK_PUSH_LITERATURE,
    ));
    m.push(Metric::at_most(
        "expert: fraction of time with push > 9.8 N (Appleyard et al. 2000: ~5 %; a small \
         fraction: at most 15 %)",
        expert.fraction_above(PUSH_THRESHOLD),
        "",
        0.15,
    ));
    m.push(Metric::info(
        "novice: time to the cecum (NaN: not reached)",
        novice.cecum_at.unwrap_or(f64::NAN),
        "s",
    ));
    m.push(Metric::info("novice: peak push", novice.peak_push(), "N"));
    let (fe, fnov) = (
        expert.fraction_above(PUSH_THRESHOLD),
        novice.fraction_above(PUSH_THRESHOLD),
    );
    m.push(Metric::info(
        "novice: fraction of time with push > 9.8 N",
        fnov,
        "",
    ));
    m.push(Metric::flag(
        "the novice leaves the envelope: misses the cecum, exceeds 43 N, or pushes above 9.8 N \
         at least twice as long (relative to its run) as the expert",
        novice.cecum_at.is_none() || novice.peak_push() > PEAK_PUSH_LITERATURE || fnov >= 2.0 * fe,
    ));
    for (who, d) in [("expert", &expert), ("novice", &novice)] {
        m.push(Metric::at_most(
            format!("{who}: solver failures"),
            d.trace.stats.failures as f64,
            "",
            0.0,
        ));
        let worst_loop = (0..d.trace.frames.len())
            .map(|k| d.loop_length(k))
            .fold(f64::NEG_INFINITY, f64::max);
        m.push(Metric::info(
            format!("{who}: largest excess length (scope inside beyond the arc reached)"),
            worst_loop,
            "m",
        ));
        m.push(Metric::info(
            format!(
                "{who}: fraction of time in a loop (detector: excess >= 5 cm or |writhe| >= 0.5)"
            ),
            d.loop_fraction(),
            "",
        ));
        m.push(Metric::info(
            format!("{who}: largest mesentery stretch"),
            d.trace
                .frames
                .iter()
                .map(|f| f.max_tether_stretch)
                .fold(0.0, f64::max),
            "m",
        ));
    }
    out.notes.push(format!(
        "Expert: {} steps in {:.1} s wall time; novice: {} steps in {:.1} s. The advance ratio is \
         the tip's advance along the colon's material centreline over the shaft's over the last \
         {} cm of shaft travel (the live trainee metric).",
        expert.trace.steps,
        expert.trace.wall_seconds,
        novice.trace.steps,
        novice.trace.wall_seconds,
        100.0 * Scenario::case("adult")?.metrics.advance_window
    ));

    // Figure 1: force, advance ratio, loop excess and the detector's loop state, and mesentery stretch over time.
    let file = "adult_colonoscopy.png";
    let path = ctx.path(file);
    let root = BitMapBackend::new(&path, (1500u32, 1000u32)).into_drawing_area();
    root.fill(&WHITE).map_err(perr)?;
    let areas = root.split_evenly((2, 2));
    let series = |d: &Driven, g: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
        (0..d.trace.frames.len())
            .filter(|&k| g(k).is_finite())
            .map(|k| (d.trace.frames[k].t, g(k)))
            .collect()
    };
    let flat = |d: &Driven, v: f64| -> Vec<(f64, f64)> {
        let t_end = d.trace.frames.last().map_or(0.0, |f| f.t);
        vec![(0.0, v), (t_end, v)]
    };
    draw_panel(
        &areas[0],
        &Panel::new("Push at the handle", "time [s]", "force [N]")
            .with(Series::line(
                "expert",
                series(&expert, &|k| expert.trace.frames[k].handle_force),
                PALETTE[0],
            ))
            .with(Series::line(
                "novice",
                series(&novice, &|k| novice.trace.frames[k].handle_force),
                PALETTE[1],
            ))
            .with(Series::dashed(
                "9.8 N (exceeded ~5 % of the time, Appleyard et al. 2000)",
                flat(&novice, PUSH_THRESHOLD),
                PALETTE[3],
            )),
    )?;
    draw_panel(
        &areas[1],
        &Panel::new(
            "Advance ratio (tip / shaft, 2 cm window)",
            "time [s]",
            "ratio",
        )
        .with(Series::line(
            "expert",
            series(&expert, &|k| expert.ratio(k).clamp(-1.0, 2.0)),
            PALETTE[0],
        ))
        .with(Series::line(
            "novice",
            series(&novice, &|k| novice.ratio(k).clamp(-1.0, 2.0)),
            PALETTE[1],
        )),
    )?;
    draw_panel(
        &areas[2],
        &Panel::new(
            "Loop: excess length; below 0: the detector's state (step down = N, two = alpha)",
            "time [s]",
            "length [cm]",
        )
        .with(Series::line(
            "expert",
            series(&expert, &|k| 100.0 * expert.loop_length(k)),
            PALETTE[0],
        ))
        .with(Series::line(
            "novice",
            series(&novice, &|k| 100.0 * novice.loop_length(k)),
            PALETTE[1],
        ))
        .with(Series::line(
            "expert loop state",
            series(&expert, &|k| loop_bar(&expert, k, -1.0)),
            PALETTE[0],
        ))
        .with(Series::line(
            "novice loop state",
            series(&novice, &|k| loop_bar(&novice, k, -4.0)),
            PALETTE[1],
        ))
        .with(Series::dashed(
            "N-loop threshold (5 cm)",
            flat(
                &novice,
                100.0 * Scenario::case("adult")?.metrics.loop_excess,
            ),
            PALETTE[3],
        )),
    )?;
    draw_panel(
        &areas[3],
        &Panel::new(
            "Mesentery stretch (largest tethered-node displacement)",
            "time [s]",
            "stretch [mm]",
        )
        .with(Series::line(
            "expert",
            series(&expert, &|k| {
                1e3 * expert.trace.frames[k].max_tether_stretch
            }),
            PALETTE[0],
        ))
        .with(Series::line(
            "novice",
            series(&novice, &|k| {
                1e3 * novice.trace.frames[k].max_tether_stretch
            }),
            PALETTE[1],
        )),
    )?;
    root.present().map_err(perr)?;
    out.plots.push(file.into());

    // Figure 2: the scope and the moved colon, frontal (x-y) view, at three instants each.
    let file = "adult_colonoscopy_shapes.png";
    let path = ctx.path(file);
    let (w, h) = (1500u32, 1000u32);
    let root = BitMapBackend::new(&path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(perr)?;
    let cells = root.split_evenly((2, 3));
    for (row, (who, d)) in [("expert", &expert), ("novice", &novice)]
        .into_iter()
        .enumerate()
    {
        let tr = &d.trace;
        let style = SceneStyle {
            force_scale: force_scale(tr, 0.03),
            circle_spacing: 0.02,
            range: bounds(
                tr,
                Projection::Xy,
                f64::from(w / 3 - LABEL_LEFT - 20),
                f64::from(h / 2 - LABEL_BOTTOM - CAPTION),
            ),
        };
        let t_end = tr.frames.last().map_or(0.0, |f| f.t);
        for col in 0..3 {
            let f = tr.frame_at(t_end * (col as f64 + 1.0) / 3.0);
            let at = tr.at_frame(f);
            draw_scene(
                &cells[row * 3 + col],
                &at,
                f,
                Projection::Xy,
                &style,
                &format!(
                    "{who}, t = {:.1} s: depth {:.2} m, push {:.1} N",
                    f.t, f.depth, f.handle_force
                ),
                &[],
            )?;
        }
    }
    root.present().map_err(perr)?;
    out.plots.push(file.into());
    Ok(out)
}
