//! Statistics of a `ves run` for its summary: what happened physically, from the per-step
//! outputs of the physics core (nothing here feeds back into the simulation).
//!
//! Which quantities are outputs depends on the drive mode: force-driven, the hand's thrust
//! and twist are prescribed and the colon's reactive force, the insertion reached and where
//! the tip got to are the results; motion-driven, insertion and roll are prescribed and the
//! handle force and torque are the results. Contacts and wall forces are results in both.
//! A deformable colon (`[colon.body]`) adds how far its mesentery stretched, its elastic
//! energy and how often the contact program's sparsity pattern was rebuilt.
//!
//! The tip's arc length and the handle-force envelope come from the simulation's trainee
//! metrics (`StepOutputs::metrics`, [`ves_physics::metrics`]): one computation for the FMU, the
//! CSV and this summary, whose "Trainee metrics" block ([`write_metrics`]) prints the tracker's
//! end-of-run summary.

use std::io::Write;

use anyhow::{Context, Result};
use ves_physics::colon::Tube;
use ves_physics::metrics::{LoopState, MetricsSummary};
use ves_physics::{DriveInputs, DriveMode, Runner, StepOutputs};

/// A running peak: the value of largest magnitude (or largest value) and when it occurred.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// Value at the peak (signed).
    pub value: f64,
    /// Time of the peak [s].
    pub time: f64,
}

impl Default for Peak {
    fn default() -> Self {
        Peak {
            value: f64::NAN,
            time: f64::NAN,
        }
    }
}

impl Peak {
    /// Keeps `v` at `t` if it is larger than the peak so far (first occurrence wins ties).
    fn max(&mut self, v: f64, t: f64) {
        if self.value.is_nan() || v > self.value {
            *self = Peak { value: v, time: t };
        }
    }
}

/// Range of a prescribed input over the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    pub min: f64,
    pub max: f64,
}

impl Default for Range {
    fn default() -> Self {
        Range {
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }
}

impl Range {
    fn add(&mut self, v: f64) {
        self.min = self.min.min(v);
        self.max = self.max.max(v);
    }
    /// `1.0000 N` for a constant, `0.0200 .. 0.3500 m` otherwise.
    fn text(&self, unit: &str) -> String {
        if self.min > self.max {
            "-".into()
        } else if (self.max - self.min).abs() <= 1e-12 * (1.0 + self.max.abs()) {
            format!("{} {unit}", f4(self.max))
        } else {
            format!("{} .. {} {unit}", f4(self.min), f4(self.max))
        }
    }
}

/// `v` with four decimals, without a minus sign on a value that rounds to zero.
fn f4(v: f64) -> String {
    let s = format!("{v:.4}");
    if s == "-0.0000" {
        "0.0000".into()
    } else {
        s
    }
}

/// Statistics of a run, accumulated step by step ([`RunStats::record`]).
#[derive(Debug, Clone, PartialEq)]
pub struct RunStats {
    /// Drive mode of the run.
    pub mode: DriveMode,
    /// Steps recorded (the initial state is not a step).
    pub steps: u64,
    /// Largest reactive force of the colon resisting insertion (`colon_axial_force`) [N].
    pub reactive_peak: Peak,
    /// Handle force of largest magnitude [N] (signed: a pull is negative), from the metrics'
    /// peak push and pull.
    pub handle_force_peak: Peak,
    /// Largest |handle torque| [N·m], from the metrics.
    pub handle_torque_peak: Peak,
    /// Time-weighted mean |handle force| [N], from the metrics.
    pub handle_force_mean: f64,
    handle_torque_sum: f64,
    /// Insertion depth at the start and at the end [m].
    pub depth_start: f64,
    pub depth_end: f64,
    /// Deepest insertion [m].
    pub depth_max: Peak,
    /// Tip arc length along the centreline (negative: still in the guide) at the start and
    /// the end [m], and the farthest it got.
    pub tip_s_start: f64,
    pub tip_s_end: f64,
    pub tip_s_max: Peak,
    /// Final tip position [m].
    pub tip_end: [f64; 3],
    /// Most loaded contacts inside the body at once, and when.
    pub contacts_max: Peak,
    /// Loaded contacts at the end.
    pub contacts_end: usize,
    /// Largest single contact force inside the body [N], when, and where.
    pub wall_force_peak: Peak,
    /// Node and centreline arc length [m] of the largest wall force.
    pub wall_force_at: Option<(usize, f64)>,
    /// Prescribed inputs over the run: thrust [N] and twist [N·m] (force mode), or insertion
    /// [m] and roll [rad] (motion mode).
    pub input_a: Range,
    pub input_b: Range,
    /// Deformable colon: largest tether (mesentery) stretch [m] and when, the stretch at the
    /// end, and the largest elastic energy of the colon body [J] and when.
    pub tether_stretch_peak: Peak,
    pub tether_stretch_end: f64,
    pub colon_energy_peak: Peak,
}

impl RunStats {
    /// Starts the statistics from the initial state `o` and the drive inputs `inp` at t = 0.
    #[must_use]
    pub fn new(mode: DriveMode, o: &StepOutputs, inp: &DriveInputs) -> RunStats {
        let tip = o.tip_position;
        let tip_s = o.metrics.tip_arc;
        let mut s = RunStats {
            mode,
            steps: 0,
            reactive_peak: Peak::default(),
            handle_force_peak: Peak::default(),
            handle_torque_peak: Peak::default(),
            handle_force_mean: 0.0,
            handle_torque_sum: 0.0,
            depth_start: o.insertion_depth,
            depth_end: o.insertion_depth,
            depth_max: Peak {
                value: o.insertion_depth,
                time: o.time,
            },
            tip_s_start: tip_s,
            tip_s_end: tip_s,
            tip_s_max: Peak {
                value: tip_s,
                time: o.time,
            },
            tip_end: [tip.x, tip.y, tip.z],
            contacts_max: Peak::default(),
            contacts_end: o.contact_count,
            wall_force_peak: Peak::default(),
            wall_force_at: None,
            input_a: Range::default(),
            input_b: Range::default(),
            tether_stretch_peak: Peak {
                value: o.max_tether_stretch,
                time: o.time,
            },
            tether_stretch_end: o.max_tether_stretch,
            colon_energy_peak: Peak {
                value: o.colon_elastic_energy,
                time: o.time,
            },
        };
        s.add_inputs(inp);
        s
    }

    /// Starts the statistics of `runner`'s run at its initial state; also returns the drive
    /// inputs at t = 0 (the schedules', with a scripted expert's starting depth).
    #[must_use]
    pub fn start(runner: &Runner) -> (RunStats, DriveInputs) {
        let o = runner.sim.outputs();
        let mut inp = runner.sim.inputs_at(o.time);
        if runner.expert().is_some() {
            inp.insertion_depth = runner.sim.insertion_depth();
        }
        let mode = runner.sim.scenario().drive.mode;
        (RunStats::new(mode, o, &inp), inp)
    }

    /// Takes `runner`'s next step and records it (the statistics only read the run; the
    /// runner's drive program decides the step). Returns the drive inputs the step used (a
    /// scripted expert's, or the schedules').
    pub fn step(&mut self, runner: &mut Runner) -> Result<DriveInputs> {
        let next = runner.summary().steps + 1;
        runner
            .step()
            .with_context(|| format!("step {next} failed"))?;
        let inp = runner.sim.state().drive;
        self.record(runner.sim.outputs(), &inp);
        Ok(inp)
    }

    fn add_inputs(&mut self, inp: &DriveInputs) {
        match self.mode {
            DriveMode::Force => {
                self.input_a.add(inp.thrust_force);
                self.input_b.add(inp.twist_torque);
            }
            DriveMode::Motion => {
                self.input_a.add(inp.insertion_depth);
                self.input_b.add(inp.roll_angle);
            }
        }
    }

    /// Adds one step: its outputs `o` (with the metrics after it) and the drive inputs `inp`
    /// the step was taken with.
    pub fn record(&mut self, o: &StepOutputs, inp: &DriveInputs) {
        let t = o.time;
        let m = &o.metrics;
        let tip_s = m.tip_arc;
        self.steps += 1;
        self.reactive_peak.max(o.colon_axial_force, t);
        // The metrics' envelope: a new peak push or pull happened at this step.
        let largest = if m.peak_push >= m.peak_pull {
            m.peak_push
        } else {
            -m.peak_pull
        };
        if largest != 0.0 && largest != self.handle_force_peak.value {
            self.handle_force_peak = Peak {
                value: largest,
                time: t,
            };
        }
        if m.peak_torque > 0.0 && m.peak_torque != self.handle_torque_peak.value {
            self.handle_torque_peak = Peak {
                value: m.peak_torque,
                time: t,
            };
        }
        self.handle_force_mean = m.mean_force;
        self.handle_torque_sum += o.handle_torque;
        self.depth_end = o.insertion_depth;
        self.depth_max.max(o.insertion_depth, t);
        self.tip_s_end = tip_s;
        self.tip_s_max.max(tip_s, t);
        self.tip_end = [o.tip_position.x, o.tip_position.y, o.tip_position.z];
        self.contacts_max.max(o.contact_count as f64, t);
        self.contacts_end = o.contact_count;
        let before = self.wall_force_peak;
        self.wall_force_peak.max(o.max_contact_force, t);
        if self.wall_force_peak != before {
            // The slot that carries it: loaded, inside the body (as `max_contact_force`).
            self.wall_force_at = o
                .contacts
                .iter()
                .filter(|c| c.active && !Tube::in_guide(c.s))
                .map(|c| ((c.normal + c.friction).norm(), c))
                .max_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(_, c)| (c.node, c.s));
        }
        self.tether_stretch_peak.max(o.max_tether_stretch, t);
        self.tether_stretch_end = o.max_tether_stretch;
        self.colon_energy_peak.max(o.colon_elastic_energy, t);
        self.add_inputs(inp);
    }

    /// Time-weighted mean |handle force| [N] (the metrics').
    #[must_use]
    pub fn mean_handle_force(&self) -> f64 {
        self.handle_force_mean
    }

    /// Mean handle torque over the steps [N·m].
    #[must_use]
    pub fn mean_handle_torque(&self) -> f64 {
        self.handle_torque_sum / (self.steps.max(1) as f64)
    }

    /// Writes the physical part of the summary: what was prescribed and what came out.
    pub fn write_physics(&self, o: &mut impl Write, n_nodes: usize) -> std::io::Result<()> {
        let at = |p: &Peak| format!("at t = {:.2} s", p.time);
        match self.mode {
            DriveMode::Force => {
                writeln!(
                    o,
                    "drive         force-driven: thrust {} and twist {} prescribed",
                    self.input_a.text("N"),
                    self.input_b.text("N.m")
                )?;
                writeln!(
                    o,
                    "colon force   reactive force resisting insertion: peak {} N {}",
                    f4(self.reactive_peak.value),
                    at(&self.reactive_peak)
                )?;
                writeln!(
                    o,
                    "insertion     reached {} m (from {} m; deepest {} m {})",
                    f4(self.depth_end),
                    f4(self.depth_start),
                    f4(self.depth_max.value),
                    at(&self.depth_max)
                )?;
            }
            DriveMode::Motion => {
                writeln!(
                    o,
                    "drive         motion-driven: insertion {} and roll {} prescribed",
                    self.input_a.text("m"),
                    self.input_b.text("rad")
                )?;
                // A peak that no step set: the quantity was exactly zero throughout (a planar
                // run has no handle torque at all).
                let peak = |p: &Peak, unit: &str| {
                    if p.value.is_nan() {
                        format!("0.0000 {unit} (zero at every step)")
                    } else {
                        format!("{} {unit} {}", f4(p.value), at(p))
                    }
                };
                writeln!(
                    o,
                    "handle force  peak {}, mean |F| {} N (time-weighted)",
                    peak(&self.handle_force_peak, "N"),
                    f4(self.mean_handle_force())
                )?;
                writeln!(
                    o,
                    "handle torque peak |T| {}, mean {} N.m",
                    peak(&self.handle_torque_peak, "N.m"),
                    f4(self.mean_handle_torque())
                )?;
            }
        }
        writeln!(
            o,
            "tip           arc length {} m along the centreline (from {} m; farthest {} m {})",
            f4(self.tip_s_end),
            f4(self.tip_s_start),
            f4(self.tip_s_max.value),
            at(&self.tip_s_max)
        )?;
        writeln!(
            o,
            "final tip     ({}, {}, {}) m",
            f4(self.tip_end[0]),
            f4(self.tip_end[1]),
            f4(self.tip_end[2])
        )?;
        if self.contacts_max.value > 0.0 {
            writeln!(
                o,
                "contacts      up to {} loaded at once ({}), {} at the end",
                self.contacts_max.value as usize,
                at(&self.contacts_max),
                self.contacts_end
            )?;
        } else {
            writeln!(o, "contacts      none (no loaded contact inside the body)")?;
        }
        if self.wall_force_peak.value > 0.0 {
            let place = match self.wall_force_at {
                Some((node, s)) if node + 1 == n_nodes => format!(", on the tip at s = {s:.3} m"),
                Some((node, s)) => format!(", on node {node} at s = {s:.3} m"),
                None => String::new(),
            };
            writeln!(
                o,
                "wall force    largest {} N {}{place}",
                f4(self.wall_force_peak.value),
                at(&self.wall_force_peak)
            )?;
        } else {
            writeln!(o, "wall force    none (the scope never touched the wall)")?;
        }
        Ok(())
    }

    /// Writes the deformable colon's part of the summary (a colon body of `n_colon_nodes`
    /// nodes; `relayouts` rebuilds of the program's sparsity pattern).
    pub fn write_colon(
        &self,
        o: &mut impl Write,
        n_colon_nodes: usize,
        relayouts: u64,
    ) -> std::io::Result<()> {
        writeln!(
            o,
            "colon body    {n_colon_nodes} nodes; largest tether stretch {:.2} mm at t = {:.2} s \
             ({:.2} mm at the end), elastic energy up to {:.3e} J at t = {:.2} s; {relayouts} \
             relayouts",
            1e3 * self.tether_stretch_peak.value,
            self.tether_stretch_peak.time,
            1e3 * self.tether_stretch_end,
            self.colon_energy_peak.value,
            self.colon_energy_peak.time,
        )
    }
}

/// Writes the "Trainee metrics" block of the summary from the tracker's end-of-run summary.
pub fn write_metrics(o: &mut impl Write, m: &MetricsSummary) -> std::io::Result<()> {
    let l = &m.last;
    let sp = &m.spec;
    let pct = |f: f64| format!("{:.1} %", 100.0 * f);
    writeln!(o, "Trainee metrics")?;
    if l.time_to_cecum >= 0.0 {
        writeln!(
            o,
            "  time to cecum  {:.2} s (tip within {} m of the colon's end)",
            l.time_to_cecum,
            f4(sp.cecum_tolerance)
        )?;
    } else {
        writeln!(o, "  time to cecum  not reached")?;
    }
    writeln!(
        o,
        "  arc reached    {} m of {} m ({})",
        f4(l.arc_reached),
        f4(m.colon_length),
        pct(l.arc_reached / m.colon_length)
    )?;
    let mut eps = Vec::new();
    for e in &m.loops {
        let end = if e.end >= 0.0 {
            format!("{:.2} s", e.end)
        } else {
            "end".into()
        };
        eps.push(format!(
            "{} {:.2} s .. {end} (excess up to {} m)",
            e.kind.name(),
            e.start,
            f4(e.max_excess)
        ));
    }
    writeln!(
        o,
        "  loops          {} of the time in a loop, {} episode(s){}{}; now {}",
        pct(l.loop_time_fraction),
        l.loop_count,
        if eps.is_empty() { "" } else { ": " },
        eps.join(", "),
        l.loop_state.name()
    )?;
    writeln!(
        o,
        "  advance ratio  {} at the end{}, lowest {}",
        f4(l.advance_ratio),
        if l.advancing {
            ""
        } else {
            " (held: shaft not moving)"
        },
        f4(m.min_advance_ratio)
    )?;
    let push_at = if m.peak_push_time >= 0.0 {
        format!(" at t = {:.2} s", m.peak_push_time)
    } else {
        String::new()
    };
    writeln!(
        o,
        "  push           peak {} N{push_at}, mean |F| {} N, pull up to {} N; push > {} N for {} of \
         the time",
        f4(l.peak_push),
        f4(l.mean_force),
        f4(l.peak_pull),
        sp.push_threshold,
        pct(l.push_over_fraction)
    )?;
    writeln!(o, "  torque         peak |T| {} N.m", f4(l.peak_torque))?;
    let first = |e: &ves_physics::metrics::ThresholdEpisodes| {
        if e.count > 0 {
            format!(" (first at t = {:.2} s)", e.first)
        } else {
            String::new()
        }
    };
    writeln!(
        o,
        "  wall force     largest {} N on {} m of scope; {} warning(s) >= {} N{}, {} perforation \
         risk(s) >= {} N{}",
        f4(l.wall_patch_peak),
        sp.patch_length,
        m.wall_warnings.count,
        sp.wall_warning,
        first(&m.wall_warnings),
        m.perforation_risks.count,
        sp.perforation,
        first(&m.perforation_risks)
    )?;
    writeln!(
        o,
        "  pain           index up to {} (tether stretch / {} m); {} sustained-stretch episode(s) \
         (>= {} s), {:.2} s in all",
        f4(m.pain_peak),
        sp.pain_stretch,
        m.pain.count,
        sp.pain_duration,
        m.pain.time
    )?;
    let times: Vec<String> = m
        .paradoxical_times
        .iter()
        .map(|t| format!("{t:.2} s"))
        .collect();
    writeln!(
        o,
        "  paradoxical    {} tip-motion event(s){}{}",
        l.paradoxical_count,
        if times.is_empty() { "" } else { " at " },
        times.join(", ")
    )?;
    if l.loop_state != LoopState::None {
        writeln!(o, "  (the run ended in a loop)")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use ves_physics::scenario::{CentrelineSpec, ColonSpec, RadiusSpec};
    use ves_physics::{ContactOutput, Metrics, MetricsSpec};

    /// A metrics tracker on a straight 1 m tube along x (the tip's arc length is its x).
    struct Tracker {
        tube: Tube,
        m: Option<Metrics>,
    }

    impl Tracker {
        fn new() -> Self {
            let spec = ColonSpec {
                centreline: CentrelineSpec::Straight { length: 1.0 },
                radius: RadiusSpec::Constant { value: 0.02 },
                cap: true,
                guide_clearance: 5e-4,
                funnel_length: 0.02,
                sample_spacing: 1e-3,
                body: None,
                segments: Vec::new(),
            };
            Tracker {
                tube: Tube::new(&spec, 0.006, 1.0),
                m: None,
            }
        }
        /// `o` with the tracker's metrics after it (the first call starts the tracker).
        fn feed(&mut self, mut o: StepOutputs) -> StepOutputs {
            match &mut self.m {
                None => {
                    let m = Metrics::new(&MetricsSpec::default(), &[0.1; 5], &self.tube, &o);
                    o.metrics = m.outputs();
                    self.m = Some(m);
                }
                Some(m) => {
                    m.update(&self.tube, None, &o);
                    o.metrics = m.outputs();
                }
            }
            o
        }
    }

    fn out(t: f64, f: f64, reactive: f64, depth: f64, contacts: usize, wall: f64) -> StepOutputs {
        StepOutputs {
            time: t,
            handle_force: f,
            handle_torque: -0.5 * f,
            colon_axial_force: reactive,
            insertion_depth: depth,
            contact_count: contacts,
            max_contact_force: wall,
            contacts: vec![ContactOutput {
                node: 3,
                normal: ves_physics::geometry::V3::new(0.0, wall, 0.0),
                active: wall > 0.0,
                s: 0.2,
                ..ContactOutput::default()
            }],
            ..StepOutputs::default()
        }
    }

    #[test]
    fn peaks_means_and_their_times() {
        let inp = DriveInputs {
            insertion_depth: 0.1,
            ..DriveInputs::default()
        };
        let mut tr = Tracker::new();
        let tip = |mut o: StepOutputs, ts: f64| {
            o.tip_position = ves_physics::geometry::V3::new(ts, 0.0, 0.0);
            o
        };
        let mut s = RunStats::new(
            DriveMode::Motion,
            &tr.feed(tip(out(0.0, 0.0, 0.0, 0.05, 0, 0.0), -0.01)),
            &inp,
        );
        let steps = [
            (0.1, 1.0, 0.2, 0.06, 1, 0.3, 0.02),
            (0.2, -3.0, 0.5, 0.08, 3, 0.9, 0.05),
            (0.3, 2.0, 0.4, 0.07, 2, 0.1, 0.04),
        ];
        for (t, f, r, d, c, w, ts) in steps {
            s.record(&tr.feed(tip(out(t, f, r, d, c, w), ts)), &inp);
        }
        assert_eq!(s.steps, 3);
        assert_eq!(
            s.handle_force_peak,
            Peak {
                value: -3.0,
                time: 0.2
            }
        );
        assert_eq!(
            s.handle_torque_peak,
            Peak {
                value: 1.5,
                time: 0.2
            }
        );
        // Time-weighted |F| with F linear between the samples 0, 1, −3, 2 N at 0.1 s spacing:
        // (0.5 + (1 + 9)/8 + (9 + 4)/10) / 3.
        let mean = (0.5 + 1.25 + 1.3) / 3.0;
        assert!((s.mean_handle_force() - mean).abs() < 1e-12);
        assert_eq!(
            s.reactive_peak,
            Peak {
                value: 0.5,
                time: 0.2
            }
        );
        assert_eq!(
            s.depth_max,
            Peak {
                value: 0.08,
                time: 0.2
            }
        );
        assert_eq!((s.depth_start, s.depth_end), (0.05, 0.07));
        assert!((s.tip_s_max.value - 0.05).abs() < 1e-12 && s.tip_s_max.time == 0.2);
        // The tip's arc length from the metrics' projection on the tube (guide included).
        assert!((s.tip_s_start + 0.01).abs() < 1e-12 && (s.tip_s_end - 0.04).abs() < 1e-12);
        assert_eq!(
            s.contacts_max,
            Peak {
                value: 3.0,
                time: 0.2
            }
        );
        assert_eq!(s.contacts_end, 2);
        assert_eq!(
            s.wall_force_peak,
            Peak {
                value: 0.9,
                time: 0.2
            }
        );
        assert_eq!(s.wall_force_at, Some((3, 0.2)));
        assert_eq!(s.input_a.text("m"), "0.1000 m");
    }

    #[test]
    fn summary_names_the_outputs_of_the_drive_mode() {
        let mut tr = Tracker::new();
        let o = tr.feed(out(0.0, 1.0, 0.0, 0.05, 0, 0.0));
        let inp = DriveInputs {
            thrust_force: 1.0,
            ..DriveInputs::default()
        };
        let mut force = RunStats::new(DriveMode::Force, &o, &inp);
        let mut motion = RunStats::new(DriveMode::Motion, &o, &inp);
        let o = tr.feed(out(0.1, 1.0, 0.3, 0.06, 1, 0.2));
        force.record(&o, &inp);
        motion.record(&o, &inp);
        let text = |s: &RunStats| {
            let mut b = Vec::new();
            s.write_physics(&mut b, 6).unwrap();
            String::from_utf8(b).unwrap()
        };
        let f = text(&force);
        assert!(f.contains("force-driven: thrust 1.0000 N"), "{f}");
        assert!(f.contains("reactive force resisting insertion: peak 0.3000 N at t = 0.10 s"));
        assert!(f.contains("insertion     reached 0.0600 m"), "{f}");
        assert!(!f.contains("handle force"), "{f}");
        let m = text(&motion);
        assert!(
            m.contains("handle force  peak 1.0000 N at t = 0.10 s"),
            "{m}"
        );
        assert!(m.contains("handle torque peak |T| 0.5000 N.m"), "{m}");
        // No step with torque: no NaN, the peak is reported as zero throughout.
        let still = RunStats::new(DriveMode::Motion, &o, &inp);
        let z = text(&still);
        assert!(
            z.contains("handle torque peak |T| 0.0000 N.m (zero at every step)")
                && !z.contains("NaN"),
            "{z}"
        );
        assert!(!m.contains("reactive force"), "{m}");
        for s in [&f, &m] {
            assert!(s.contains("up to 1 loaded at once"), "{s}");
            assert!(s.contains("largest 0.2000 N at t = 0.10 s, on node 3 at s = 0.200 m"));
        }
    }

    #[test]
    fn trainee_metrics_block_reports_the_trackers_summary() {
        let mut tr = Tracker::new();
        let inp = DriveInputs::default();
        let mut s = RunStats::new(
            DriveMode::Motion,
            &tr.feed(out(0.0, 0.0, 0.0, 0.05, 0, 0.0)),
            &inp,
        );
        for (t, f) in [(1.0, 20.0), (2.0, 0.0)] {
            s.record(&tr.feed(out(t, f, 0.0, 0.05, 0, 0.0)), &inp);
        }
        let mut b = Vec::new();
        write_metrics(&mut b, &tr.m.as_ref().unwrap().summary()).unwrap();
        let text = String::from_utf8(b).unwrap();
        for key in [
            "Trainee metrics",
            "time to cecum  not reached",
            "of 1.0000 m",
            "0.0 % of the time in a loop, 0 episode(s); now none",
            // F ramps 0 → 20 → 0 N: above 9.8 N for 51 % of the 2 s.
            "push           peak 20.0000 N at t = 1.00 s, mean |F| 10.0000 N, pull up to 0.0000 N; push > 9.8 N for 51.0 % of the time",
            "0 warning(s) >= 14 N, 0 perforation risk(s) >= 47 N",
            "pain           index up to 0.0000",
            "paradoxical    0 tip-motion event(s)",
        ] {
            assert!(text.contains(key), "lacks {key}:\n{text}");
        }
    }

    #[test]
    fn colon_summary_reports_the_largest_stretch_and_the_relayouts() {
        let inp = DriveInputs::default();
        let colon = |t: f64, stretch: f64, energy: f64| StepOutputs {
            max_tether_stretch: stretch,
            colon_elastic_energy: energy,
            ..out(t, 0.0, 0.0, 0.05, 0, 0.0)
        };
        let mut s = RunStats::new(DriveMode::Motion, &colon(0.0, 0.0, 0.0), &inp);
        for (t, st, e) in [(0.1, 0.002, 1e-4), (0.2, 0.0045, 3e-4), (0.3, 0.003, 2e-4)] {
            s.record(&colon(t, st, e), &inp);
        }
        let mut b = Vec::new();
        s.write_colon(&mut b, 35, 7).unwrap();
        let text = String::from_utf8(b).unwrap();
        assert_eq!(
            text.trim_end(),
            "colon body    35 nodes; largest tether stretch 4.50 mm at t = 0.20 s (3.00 mm at \
             the end), elastic energy up to 3.000e-4 J at t = 0.20 s; 7 relayouts"
        );
    }
}
