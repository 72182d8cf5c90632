//! The picture of a `ves run` (`results.png` beside `results.csv`): the forces and the
//! positions over time, and the scope in the colon at a few instants — drawn with the
//! validation report's plotting code (`ves_validation::plot`, `ves_validation::scene`).

use std::path::Path;

use anyhow::{Context, Result};
use plotters::prelude::*;
use ves_physics::{DriveInputs, DriveMode, Simulation, StepOutputs};
use ves_validation::plot::{draw_panel, init_fonts, perr, Panel, Series, PALETTE};
use ves_validation::scene::{
    best_projection, bounds, draw_snapshots, force_scale, SceneStyle, Snapshot, CAPTION,
    LABEL_BOTTOM, LABEL_LEFT,
};
use ves_validation::trace::{Frame, Trace, TubeGeometry};

use crate::run_stats::RunStats;

/// Curve samples kept at most (the curves are decimated to this; the summary's peaks come
/// from every step).
const MAX_SAMPLES: u64 = 4000;
/// Instants of the scope pictures, as fractions of the duration.
const SNAPSHOT_FRACTIONS: [f64; 5] = [0.0, 0.25, 0.5, 0.75, 1.0];
/// Scope colours of the instants, light (early) to dark (the end).
const SNAPSHOT_COLORS: [RGBColor; 5] = [
    RGBColor(190, 186, 218),
    RGBColor(158, 154, 200),
    RGBColor(128, 125, 186),
    RGBColor(106, 81, 163),
    RGBColor(63, 0, 125),
];
/// Picture size [px].
const SIZE: (u32, u32) = (1500, 840);
/// Width of the curves column [px] (the scene takes the rest).
const CURVES_WIDTH: u32 = 820;
/// Height of the title band [px].
const TITLE_HEIGHT: u32 = 40;

/// One curve sample.
#[derive(Debug, Clone, Copy)]
struct Sample {
    t: f64,
    handle_force: f64,
    handle_torque: f64,
    reactive: f64,
    colon_force: f64,
    depth: f64,
    tip_s: f64,
    thrust: f64,
}

/// The y range of a panel's data (and marker lines), zero included, spanning at least
/// `min_span` (so numerical noise of a quantity that stays zero is drawn flat), with 35 %
/// headroom above, where the legend goes.
fn headroom(p: &Panel, min_span: f64) -> (f64, f64) {
    let values = p
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|q| q.1))
        .chain(p.hlines.iter().map(|h| h.0))
        .filter(|v| v.is_finite());
    let (mut lo, mut hi) = values.fold((0.0f64, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if hi - lo < min_span {
        let pad = 0.5 * (min_span - (hi - lo));
        (lo, hi) = (lo - pad, hi + pad);
    }
    let span = hi - lo;
    (lo - 0.05 * span, hi + 0.35 * span)
}

/// Puts a panel's legend on the side away from its marker line (whose label is at the top).
fn legend_away_from_marker(p: &mut Panel, duration: f64) {
    if let Some((t, _)) = p.vlines.first() {
        p.legend_left = *t > 0.5 * duration;
    }
}

/// Collects what the picture needs while the run goes on.
#[derive(Debug)]
pub struct Recorder {
    mode: DriveMode,
    name: String,
    every: u64,
    duration: f64,
    samples: Vec<Sample>,
    snapshots: Vec<Frame>,
    tube: TubeGeometry,
    scope_radius: f64,
}

impl Recorder {
    /// A recorder for the run of `sim` over `total_steps` steps.
    #[must_use]
    pub fn new(sim: &Simulation, total_steps: u64) -> Recorder {
        let sc = sim.scenario();
        Recorder {
            mode: sc.drive.mode,
            name: sc.name.clone(),
            every: total_steps.div_ceil(MAX_SAMPLES).max(1),
            duration: total_steps as f64 * sc.internal_step,
            samples: Vec::new(),
            snapshots: Vec::new(),
            tube: TubeGeometry::of(sim),
            scope_radius: sc.scope.radius,
        }
    }

    /// Records step `step` (0 = the initial state); `last` marks the final step.
    pub fn record(
        &mut self,
        step: u64,
        o: &StepOutputs,
        tip_s: f64,
        inp: &DriveInputs,
        last: bool,
    ) {
        if step.is_multiple_of(self.every) || last {
            self.samples.push(Sample {
                t: o.time,
                handle_force: o.handle_force,
                handle_torque: o.handle_torque,
                reactive: o.colon_axial_force,
                colon_force: o.colon_force.norm(),
                depth: o.insertion_depth,
                tip_s,
                thrust: inp.thrust_force,
            });
        }
        let next = self.snapshots.len();
        if next < SNAPSHOT_FRACTIONS.len() {
            // The first step at or after the instant (the last fraction is the last step).
            let due = SNAPSHOT_FRACTIONS[next] * self.duration;
            if last || o.time + 1e-9 >= due {
                self.snapshots.push(Frame::from_outputs(o));
            }
        }
    }

    fn series(&self, f: impl Fn(&Sample) -> f64) -> Vec<(f64, f64)> {
        self.samples.iter().map(|s| (s.t, f(s))).collect()
    }

    /// The time panels: forces (and torque in motion mode) and positions.
    fn panels(&self, stats: &RunStats) -> Vec<Panel> {
        let mut panels = Vec::new();
        match self.mode {
            DriveMode::Force => {
                let peak = stats.reactive_peak;
                panels.push(Panel {
                    vlines: vec![(peak.time, format!(" peak {:.3} N", peak.value))],
                    ..Panel::new(
                        "Force of the colon on the scope (output)",
                        "time [s]",
                        "force [N]",
                    )
                    // The resultant first: where the two coincide (no lateral part) the
                    // reactive force, the output the summary reports, stays visible.
                    .with(Series::line(
                        "|resultant colon force|",
                        self.series(|s| s.colon_force),
                        PALETTE[0],
                    ))
                    .with(Series::line(
                        "reactive force resisting insertion",
                        self.series(|s| s.reactive),
                        PALETTE[1],
                    ))
                    .with(Series::dashed(
                        "thrust of the hand, prescribed",
                        self.series(|s| s.thrust),
                        PALETTE[6],
                    ))
                });
            }
            DriveMode::Motion => {
                let peak = stats.handle_force_peak;
                panels.push(Panel {
                    vlines: vec![(peak.time, format!(" peak {:.3} N", peak.value))],
                    ..Panel::new("Force at the handle (output)", "time [s]", "force [N]")
                        .with(Series::line(
                            "handle force (what the hand feels)",
                            self.series(|s| s.handle_force),
                            PALETTE[0],
                        ))
                        .with(Series::line(
                            "reactive force of the colon resisting insertion",
                            self.series(|s| s.reactive),
                            PALETTE[1],
                        ))
                });
                panels.push(
                    Panel::new("Torque at the handle (output)", "time [s]", "torque [N·m]").with(
                        Series::line(
                            "handle torque",
                            self.series(|s| s.handle_torque),
                            PALETTE[3],
                        ),
                    ),
                );
            }
        }
        let depth_label = match self.mode {
            DriveMode::Force => "insertion depth, output",
            DriveMode::Motion => "insertion depth, prescribed",
        };
        panels.push(Panel {
            hlines: vec![(self.tube.colon_length(), " end of the colon".into())],
            ..Panel::new(
                "How far the scope got",
                "time [s]",
                "length along the colon [m]",
            )
            .with(Series::line(
                "tip arc length along the centreline",
                self.series(|s| s.tip_s),
                PALETTE[2],
            ))
            .with(Series::dashed(
                depth_label,
                self.series(|s| s.depth),
                PALETTE[6],
            ))
        });
        for p in &mut panels {
            // Smallest spans drawn: 10 mN, 10 mN·m, 1 cm.
            let min_span = 1e-2;
            p.y_range = Some(headroom(p, min_span));
            legend_away_from_marker(p, self.duration);
        }
        panels
    }

    /// Writes the picture to `path`.
    pub fn write_png(&self, path: &Path, stats: &RunStats) -> Result<()> {
        init_fonts();
        // A deformable colon is drawn where it is at the last snapshot (a rigid one stays).
        let end = self.snapshots.last();
        let moved = end.and_then(|f| self.tube.moved(&f.colon_nodes));
        let tr = Trace {
            name: self.name.clone(),
            frames: self.snapshots.clone(),
            tube: moved.clone().unwrap_or_else(|| self.tube.clone()),
            scope_radius: self.scope_radius,
            steps: stats.steps,
            stats: Default::default(),
            wall_seconds: 0.0,
        };
        let root = BitMapBackend::new(path, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(perr)?;
        let mode = match self.mode {
            DriveMode::Force => "force-driven",
            DriveMode::Motion => "motion-driven",
        };
        // The run's own length: a scripted expert ends the run before the scenario's duration.
        let ran = self.samples.last().map_or(self.duration, |s| s.t);
        let title = format!("{}  ({mode}, {ran:.1} s)", self.name);
        let (band, body) = root.split_vertically(TITLE_HEIGHT);
        band.draw(&Text::new(
            title,
            (12, 10),
            ("sans-serif", 20).into_font().color(&BLACK),
        ))
        .map_err(perr)?;
        let (left, right) = body.split_horizontally(CURVES_WIDTH);
        let panels = self.panels(stats);
        for (area, panel) in left.split_evenly((panels.len(), 1)).iter().zip(&panels) {
            draw_panel(area, panel)?;
        }
        let (w, h) = right.dim_in_pixel();
        let p = best_projection(&tr);
        let style = SceneStyle {
            force_scale: force_scale(&tr, 0.05),
            circle_spacing: 0.01,
            range: bounds(
                &tr,
                p,
                f64::from(w.saturating_sub(LABEL_LEFT + 20)),
                f64::from(h.saturating_sub(LABEL_BOTTOM + CAPTION)),
            ),
        };
        let labels: Vec<String> = self
            .snapshots
            .iter()
            .map(|f| format!("scope at t = {:.1} s", f.t))
            .collect();
        let snaps: Vec<Snapshot<'_>> = self
            .snapshots
            .iter()
            .zip(&labels)
            .enumerate()
            .map(|(k, (frame, label))| Snapshot {
                frame,
                color: SNAPSHOT_COLORS[k.min(SNAPSHOT_COLORS.len() - 1)],
                label,
            })
            .collect();
        let title = match (&moved, end) {
            (Some(_), Some(f)) => format!(
                "The scope in the colon as it lies at t = {:.1} s (red: wall forces then)",
                f.t
            ),
            _ => "The scope in the colon (red: wall forces at the end)".to_string(),
        };
        draw_snapshots(&right, &tr, &snaps, p, &style, &title)?;
        root.present()
            .map_err(perr)
            .with_context(|| format!("cannot write {}", path.display()))?;
        Ok(())
    }
}
