//! Statistics of a `ves run` for its summary: what happened physically, from the per-step
//! outputs of the physics core (nothing here feeds back into the simulation).
//!
//! Which quantities are outputs depends on the drive mode: force-driven, the hand's thrust
//! and twist are prescribed and the colon's reactive force, the insertion reached and where
//! the tip got to are the results; motion-driven, insertion and roll are prescribed and the
//! handle force and torque are the results. Contacts and wall forces are results in both.
//! A deformable colon (`[colon.body]`) adds how far its mesentery stretched, its elastic
//! energy and how often the contact program's sparsity pattern was rebuilt.

use std::io::Write;

use ves_physics::colon::Tube;
use ves_physics::{DriveInputs, DriveMode, StepOutputs};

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
    /// Keeps `v` at `t` if its magnitude is larger than the peak's so far.
    fn max_abs(&mut self, v: f64, t: f64) {
        if self.value.is_nan() || v.abs() > self.value.abs() {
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
    /// Handle force of largest magnitude [N].
    pub handle_force_peak: Peak,
    /// Handle torque of largest magnitude [N·m].
    pub handle_torque_peak: Peak,
    handle_force_sum: f64,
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
    /// Starts the statistics from the initial state `o` with tip arc length `tip_s` and the
    /// drive inputs `inp` at t = 0.
    #[must_use]
    pub fn new(mode: DriveMode, o: &StepOutputs, tip_s: f64, inp: &DriveInputs) -> RunStats {
        let tip = o.tip_position;
        let mut s = RunStats {
            mode,
            steps: 0,
            reactive_peak: Peak::default(),
            handle_force_peak: Peak::default(),
            handle_torque_peak: Peak::default(),
            handle_force_sum: 0.0,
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

    /// Adds one step: its outputs `o`, the tip's arc length `tip_s` and the drive inputs
    /// `inp` the step was taken with.
    pub fn record(&mut self, o: &StepOutputs, tip_s: f64, inp: &DriveInputs) {
        let t = o.time;
        self.steps += 1;
        self.reactive_peak.max(o.colon_axial_force, t);
        self.handle_force_peak.max_abs(o.handle_force, t);
        self.handle_torque_peak.max_abs(o.handle_torque, t);
        self.handle_force_sum += o.handle_force;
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

    /// Mean handle force over the steps [N].
    #[must_use]
    pub fn mean_handle_force(&self) -> f64 {
        self.handle_force_sum / (self.steps.max(1) as f64)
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
                writeln!(
                    o,
                    "handle force  peak {} N {}, mean {} N",
                    f4(self.handle_force_peak.value),
                    at(&self.handle_force_peak),
                    f4(self.mean_handle_force())
                )?;
                writeln!(
                    o,
                    "handle torque peak {} N.m {}, mean {} N.m",
                    f4(self.handle_torque_peak.value),
                    at(&self.handle_torque_peak),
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

/// Arc length of the tip along the tube's centreline, tracked with a warm-started local
/// search (the tip moves a little per step).
#[derive(Debug, Clone, Copy, Default)]
pub struct TipArc {
    hint: Option<usize>,
}

impl TipArc {
    /// Arc length [m] of the point of the centreline nearest to `o.tip_position`.
    pub fn of(&mut self, tube: &Tube, o: &StepOutputs) -> f64 {
        let p = match self.hint {
            Some(k) => tube.project_from(&o.tip_position, k),
            None => tube.project_global(&o.tip_position),
        };
        self.hint = Some(p.segment);
        p.s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ves_physics::ContactOutput;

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
        let mut s = RunStats::new(
            DriveMode::Motion,
            &out(0.0, 0.0, 0.0, 0.05, 0, 0.0),
            -0.01,
            &inp,
        );
        let steps = [
            (0.1, 1.0, 0.2, 0.06, 1, 0.3, 0.02),
            (0.2, -3.0, 0.5, 0.08, 3, 0.9, 0.05),
            (0.3, 2.0, 0.4, 0.07, 2, 0.1, 0.04),
        ];
        for (t, f, r, d, c, w, ts) in steps {
            s.record(&out(t, f, r, d, c, w), ts, &inp);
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
        assert!((s.mean_handle_force() - 0.0).abs() < 1e-15);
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
        assert_eq!(
            s.tip_s_max,
            Peak {
                value: 0.05,
                time: 0.2
            }
        );
        assert_eq!((s.tip_s_start, s.tip_s_end), (-0.01, 0.04));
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
        let o = out(0.0, 1.0, 0.0, 0.05, 0, 0.0);
        let inp = DriveInputs {
            thrust_force: 1.0,
            ..DriveInputs::default()
        };
        let mut force = RunStats::new(DriveMode::Force, &o, 0.0, &inp);
        let mut motion = RunStats::new(DriveMode::Motion, &o, 0.0, &inp);
        force.record(&out(0.1, 1.0, 0.3, 0.06, 1, 0.2), 0.01, &inp);
        motion.record(&out(0.1, 1.0, 0.3, 0.06, 1, 0.2), 0.01, &inp);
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
        assert!(m.contains("handle torque peak -0.5000 N.m"), "{m}");
        assert!(!m.contains("reactive force"), "{m}");
        for s in [&f, &m] {
            assert!(s.contains("up to 1 loaded at once"), "{s}");
            assert!(s.contains("largest 0.2000 N at t = 0.10 s, on node 3 at s = 0.200 m"));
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
        let mut s = RunStats::new(DriveMode::Motion, &colon(0.0, 0.0, 0.0), 0.0, &inp);
        for (t, st, e) in [(0.1, 0.002, 1e-4), (0.2, 0.0045, 3e-4), (0.3, 0.003, 2e-4)] {
            s.record(&colon(t, st, e), 0.0, &inp);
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
