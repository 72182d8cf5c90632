//! VES Fig. 12: constant-thrust insertion into a cubic-parabola colon (the embedded default
//! scenario). Position–time and reactive-force–time curves and the paper's described
//! behaviour: the tip slows where it meets the bend, the reactive force peaks there and falls
//! after the tip has turned into the centreline direction (paper: between 30 and 40 s), and
//! the final state follows the centreline.

use anyhow::Result;
use ves_physics::Scenario;

use crate::case::{CaseOutput, Ctx, Metric};
use crate::geom::{angle, curvature, norm, project, sub};
use crate::plot::{draw_panels, Panel, Series, PALETTE};
use crate::trace::Trace;

/// The Fig. 12 scenario: the embedded default (`fmu/physics/scenarios/fig12.toml`).
#[must_use]
pub fn scenario() -> Scenario {
    Scenario::default_fig12()
}

/// Key instants and numbers of a Fig. 12 run.
#[derive(Debug, Clone, PartialEq)]
pub struct Fig12Analysis {
    /// Arc-length span of the bend (centreline curvature > 50 % of its maximum) [m].
    pub bend: (f64, f64),
    /// First time the reactive force exceeds 10 % of its peak [s].
    pub t_meet: f64,
    /// Time of the peak reactive force [s].
    pub t_peak: f64,
    /// Peak reactive force [N].
    pub peak: f64,
    /// First time after the peak when the tip has passed the bend [s].
    pub t_turn: f64,
    /// Mean tip speed before the bend [m/s].
    pub v_approach: f64,
    /// Slowest tip speed (2 s window) between meeting the bend and turning [m/s].
    pub v_bend_min: f64,
    /// Mean tip speed over the last 10 s [m/s].
    pub v_end: f64,
    /// Smallest reactive force after the turn [N].
    pub min_after_turn: f64,
    /// Tip arc length at the peak [m].
    pub s_tip_at_peak: f64,
    /// Final tip arc length [m].
    pub s_tip_final: f64,
    /// Final angle between the tip direction and the centreline tangent [deg].
    pub final_tip_angle_deg: f64,
    /// Largest excursion of a node beyond the lumen (distance − (R − r)) at the end [m].
    pub final_max_excess: f64,
    /// Length of the tip link [m].
    pub tip_link: f64,
}

fn tip_speed(tr: &Trace, t0: f64, t1: f64) -> f64 {
    let a = tr.frame_at(t0);
    let b = tr.frame_at(t1);
    if b.t <= a.t {
        return f64::NAN;
    }
    // Path length of the tip between the two frames.
    let mut len = 0.0;
    let mut prev = a.tip;
    for f in tr.frames.iter().filter(|f| f.t > a.t && f.t <= b.t) {
        len += norm(sub(f.tip, prev));
        prev = f.tip;
    }
    len / (b.t - a.t)
}

/// Derives the Fig. 12 behaviour numbers from a run.
#[must_use]
pub fn analyse(tr: &Trace) -> Fig12Analysis {
    let kappa = curvature(&tr.tube);
    let kmax = kappa.iter().copied().fold(0.0, f64::max);
    let curved: Vec<f64> = (0..kappa.len())
        .filter(|&k| kappa[k] > 0.5 * kmax && tr.tube.s[k] > 0.0)
        .map(|k| tr.tube.s[k])
        .collect();
    let bend = (
        curved.first().copied().unwrap_or(0.0),
        curved.last().copied().unwrap_or(0.0),
    );
    let (mut peak, mut t_peak) = (f64::NEG_INFINITY, 0.0);
    for f in &tr.frames {
        if f.colon_axial_force > peak {
            peak = f.colon_axial_force;
            t_peak = f.t;
        }
    }
    let t_meet = tr
        .frames
        .iter()
        .find(|f| f.colon_axial_force > 0.1 * peak)
        .map_or(f64::NAN, |f| f.t);
    let s_tip = |f: &crate::trace::Frame| project(&tr.tube, f.tip).s;
    let t_end = tr.frames.last().map_or(0.0, |f| f.t);
    let t_turn = tr
        .frames
        .iter()
        .find(|f| f.t > t_peak && s_tip(f) >= bend.1)
        .map_or(t_end, |f| f.t);
    let v_approach = tip_speed(tr, 1.0, t_meet);
    let mut v_bend_min = f64::INFINITY;
    let mut t = t_meet;
    while t + 2.0 <= t_turn {
        v_bend_min = v_bend_min.min(tip_speed(tr, t, t + 2.0));
        t += 0.5;
    }
    let v_end = tip_speed(tr, t_end - 10.0, t_end);
    let min_after_turn = tr
        .frames
        .iter()
        .filter(|f| f.t >= t_turn)
        .map(|f| f.colon_axial_force)
        .fold(f64::INFINITY, f64::min);
    let last = tr.frames.last().expect("frames");
    let foot = project(&tr.tube, last.tip);
    let final_max_excess = last
        .nodes
        .iter()
        .map(|&x| {
            let ft = project(&tr.tube, x);
            if ft.s > 0.0 {
                ft.dist - (ft.radius - tr.scope_radius)
            } else {
                f64::NEG_INFINITY
            }
        })
        .fold(f64::NEG_INFINITY, f64::max);
    let n = last.nodes.len();
    let tip_link = {
        let (a, b) = (last.nodes[n - 2], last.nodes[n - 1]);
        ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2) + (b[2] - a[2]).powi(2)).sqrt()
    };
    Fig12Analysis {
        tip_link,
        bend,
        t_meet,
        t_peak,
        peak,
        t_turn,
        v_approach,
        v_bend_min,
        v_end,
        min_after_turn,
        s_tip_at_peak: s_tip(tr.frame_at(t_peak)),
        s_tip_final: foot.s,
        final_tip_angle_deg: angle(last.tip_dir, foot.tangent).to_degrees(),
        final_max_excess,
    }
}

/// Writes the Fig. 12 series as CSV (also the golden format).
pub fn write_series_csv(path: &std::path::Path, tr: &Trace, dt: f64) -> Result<()> {
    let mut s =
        String::from("time,handle_force,colon_axial_force,insertion_depth,tip_x,tip_y,tip_z\n");
    let mut next = 0.0;
    for f in &tr.frames {
        if f.t + 1e-9 >= next {
            s.push_str(&format!(
                "{:.3},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}\n",
                f.t, f.handle_force, f.colon_axial_force, f.depth, f.tip[0], f.tip[1], f.tip[2]
            ));
            next += dt;
        }
    }
    std::fs::write(path, s)?;
    Ok(())
}

/// The case.
pub fn run(ctx: &Ctx) -> Result<CaseOutput> {
    let tr = ctx.fig12_trace()?;
    let a = analyse(&tr);
    let mut out = CaseOutput::default();
    write_series_csv(&ctx.path("fig12_series.csv"), &tr, 0.5)?;
    out.files.push("fig12_series.csv".into());

    let m = &mut out.metrics;
    m.push(Metric::info("peak reactive force", a.peak, "N"));
    m.push(Metric::between(
        "time of the reactive-force peak (paper: 30–40 s, ±5 s)",
        a.t_peak,
        "s",
        25.0,
        45.0,
    ));
    m.push(Metric::info(
        "tip meets the bend (force > 10 % of peak)",
        a.t_meet,
        "s",
    ));
    m.push(Metric::info("tip has passed the bend", a.t_turn, "s"));
    m.push(Metric::at_most(
        "tip slows in the bend: slowest speed / approach speed",
        a.v_bend_min / a.v_approach,
        "",
        0.7,
    ));
    m.push(Metric::flag(
        "tip link lies in the bend at the force peak",
        a.s_tip_at_peak >= a.bend.0 && a.s_tip_at_peak <= a.bend.1 + a.tip_link,
    ));
    m.push(Metric::at_most(
        "reactive force falls after the turn: min after / peak",
        a.min_after_turn / a.peak,
        "",
        0.75,
    ));
    m.push(Metric::at_least(
        "scope keeps advancing after the turn: end speed / slowest bend speed",
        a.v_end / a.v_bend_min,
        "",
        1.1,
    ));
    m.push(Metric::flag(
        "final tip has turned into the straight part after the bend",
        a.s_tip_final > a.bend.1,
    ));
    m.push(Metric::at_most(
        "final tip direction vs centreline tangent",
        a.final_tip_angle_deg,
        "deg",
        15.0,
    ));
    m.push(Metric::at_most(
        // The wall law is per metre of scope (1e4 N/m²): the tip pressing about 0.5 N on the
        // wall with its last link sinks 2–3 mm; a node through the wall would be centimetres.
        "final nodes beyond the lumen (distance − (R − r))",
        a.final_max_excess,
        "m",
        4e-3,
    ));
    m.push(Metric::at_most(
        "solver failures",
        tr.stats.failures as f64,
        "",
        0.0,
    ));
    out.notes.push(format!(
        "Bend (centreline curvature > 50 % of max) spans s = {:.3}–{:.3} m. Approach speed {:.2} mm/s, slowest bend speed {:.2} mm/s, end speed {:.2} mm/s. {} steps in {:.1} s wall time.",
        a.bend.0,
        a.bend.1,
        a.v_approach * 1e3,
        a.v_bend_min * 1e3,
        a.v_end * 1e3,
        tr.steps,
        tr.wall_seconds
    ));

    let marks = vec![
        (a.t_meet, "meets bend".to_string()),
        (a.t_peak, "peak".to_string()),
        (a.t_turn, "turned".to_string()),
    ];
    let s_tip: Vec<(f64, f64)> = tr
        .frames
        .iter()
        .map(|f| (f.t, project(&tr.tube, f.tip).s))
        .collect();
    let pos = Panel {
        vlines: marks.clone(),
        ..Panel::new(
            "Fig. 12(b): position of the tip",
            "time [s]",
            "position [m]",
        )
        .with(Series::line("tip x", tr.series(|f| f.tip[0]), PALETTE[0]))
        .with(Series::line("tip y", tr.series(|f| f.tip[1]), PALETTE[1]))
        .with(Series::line("tip arc length s", s_tip, PALETTE[2]))
        .with(Series::dashed(
            "insertion depth",
            tr.series(|f| f.depth),
            PALETTE[6],
        ))
    };
    let force = Panel {
        vlines: marks,
        ..Panel::new(
            "Fig. 12(c): reactive force of the colon",
            "time [s]",
            "force [N]",
        )
        .with(Series::line(
            "axial reactive force (resisting insertion)",
            tr.series(|f| f.colon_axial_force),
            PALETTE[1],
        ))
        .with(Series::line(
            "|resultant colon force|",
            tr.series(|f| norm(f.colon_force)),
            PALETTE[0],
        ))
        .with(Series::dashed(
            "thrust",
            tr.series(|f| f.handle_force),
            PALETTE[6],
        ))
    };
    draw_panels(
        &ctx.path("fig12_curves.png"),
        (1000, 900),
        2,
        1,
        &[pos, force],
    )?;
    out.plots.push("fig12_curves.png".into());
    Ok(out)
}
