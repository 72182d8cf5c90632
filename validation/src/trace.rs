//! Recording a scenario run as a time series of frames (scalars, node positions, per-node
//! contact forces) plus the static colon geometry, for plots, goldens and VTK export.

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use ves_physics::metrics::MetricsOutputs;
use ves_physics::{Runner, Scenario, Simulation, SolverStats, StepOutputs};

/// One recorded instant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// Time [s].
    pub t: f64,
    /// Axial handle force [N] (positive = pushing in).
    pub handle_force: f64,
    /// Reactive force of the colon resisting insertion [N] (the paper's Fig. 12(c)).
    pub colon_axial_force: f64,
    /// Resultant colon force on the scope [N].
    pub colon_force: [f64; 3],
    /// Insertion depth [m].
    pub depth: f64,
    /// Tip position [m].
    pub tip: [f64; 3],
    /// Tip direction (unit).
    pub tip_dir: [f64; 3],
    /// Node positions [m], handle to tip.
    pub nodes: Vec<[f64; 3]>,
    /// Total contact force per node [N].
    pub node_force: Vec<[f64; 3]>,
    /// Loaded contacts inside the body.
    pub contact_count: usize,
    /// Largest wall penetration [m].
    pub max_penetration: f64,
    /// Deformable colon: node positions [m], from the anus (empty for a rigid colon).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub colon_nodes: Vec<[f64; 3]>,
    /// Deformable colon: largest tethered-node displacement from rest [m].
    #[serde(default)]
    pub max_tether_stretch: f64,
    /// The live trainee metrics of the step (tip arc, advance ratio, loop state, …).
    #[serde(default)]
    pub metrics: MetricsOutputs,
}

fn a3(v: &nalgebra::Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

impl Frame {
    /// Snapshot of a step's outputs.
    #[must_use]
    pub fn from_outputs(o: &StepOutputs) -> Frame {
        Frame {
            t: o.time,
            handle_force: o.handle_force,
            colon_axial_force: o.colon_axial_force,
            colon_force: a3(&o.colon_force),
            depth: o.insertion_depth,
            tip: a3(&o.tip_position),
            tip_dir: a3(&o.tip_direction),
            nodes: o.nodes.iter().map(a3).collect(),
            node_force: o.node_contact_force.iter().map(a3).collect(),
            contact_count: o.contact_count,
            max_penetration: o.max_penetration,
            colon_nodes: o.colon_nodes.iter().map(a3).collect(),
            max_tether_stretch: o.max_tether_stretch,
            metrics: o.metrics,
        }
    }
}

/// The colon (and guide) geometry: centreline vertices, arc length and tube radius.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TubeGeometry {
    /// Centreline vertices [m] (guide first, s < 0; the colon from s = 0).
    pub points: Vec<[f64; 3]>,
    /// Arc length of each vertex [m].
    pub s: Vec<f64>,
    /// Tube radius at each vertex [m].
    pub radius: Vec<f64>,
    /// Insertion axis (unit).
    pub axis: [f64; 3],
    /// Whether the far end is capped.
    pub capped: bool,
}

impl TubeGeometry {
    /// Geometry of a simulation's tube.
    #[must_use]
    pub fn of(sim: &Simulation) -> TubeGeometry {
        let tube = sim.tube();
        let s = tube.arc_lengths().to_vec();
        TubeGeometry {
            points: tube.points().iter().map(a3).collect(),
            radius: s.iter().map(|&si| tube.radius(si)).collect(),
            s,
            axis: a3(&tube.axis),
            capped: tube.capped(),
        }
    }

    /// Indices of the colon part (s ≥ 0).
    pub fn colon_indices(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.s.len()).filter(|&k| self.s[k] >= 0.0)
    }

    /// Centreline point and tube radius at arc length `s` (linear between vertices, clamped).
    #[must_use]
    pub fn at(&self, s: f64) -> ([f64; 3], f64) {
        let n = self.s.len();
        if n == 0 {
            return ([0.0; 3], 0.0);
        }
        let k = self.s.partition_point(|&x| x <= s).clamp(1, n.max(2) - 1);
        let (s0, s1) = (self.s[k - 1], self.s[k]);
        let w = if s1 > s0 {
            ((s - s0) / (s1 - s0)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (a, b) = (self.points[k - 1], self.points[k]);
        (
            [
                a[0] + w * (b[0] - a[0]),
                a[1] + w * (b[1] - a[1]),
                a[2] + w * (b[2] - a[2]),
            ],
            self.radius[k - 1] + w * (self.radius[k] - self.radius[k - 1]),
        )
    }

    /// The same colon with its vertices (from s = 0) moved to `nodes`: a deformable colon at
    /// one instant (its vertices are the colon body's nodes, whose arc length and lumen radius
    /// are material: they move with the nodes). The guide stays. `None` if `nodes` does not
    /// have one position per colon vertex.
    #[must_use]
    pub fn moved(&self, nodes: &[[f64; 3]]) -> Option<TubeGeometry> {
        let idx: Vec<usize> = self.colon_indices().collect();
        if idx.len() != nodes.len() {
            return None;
        }
        let mut t = self.clone();
        for (&k, p) in idx.iter().zip(nodes) {
            t.points[k] = *p;
        }
        Some(t)
    }

    /// Length of the colon centreline [m].
    #[must_use]
    pub fn colon_length(&self) -> f64 {
        *self.s.last().unwrap_or(&0.0)
    }
}

/// A recorded run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trace {
    /// Scenario name.
    pub name: String,
    /// Frames at the sampling interval (first = initial state, last = end of the run).
    pub frames: Vec<Frame>,
    /// Colon geometry.
    pub tube: TubeGeometry,
    /// Scope outer radius [m].
    pub scope_radius: f64,
    /// Internal steps taken.
    pub steps: u64,
    /// Solver counters.
    #[serde(skip)]
    pub stats: SolverStats,
    /// Wall-clock time of the run [s].
    pub wall_seconds: f64,
}

/// Runs `scenario` to its end, recording a frame every `sample_dt` seconds (rounded to a
/// whole number of internal steps) and at the end.
pub fn run_scenario(scenario: &Scenario, sample_dt: f64) -> Result<Trace> {
    let t0 = std::time::Instant::now();
    let mut runner = Runner::new(scenario).context("building the simulation")?;
    let every = (sample_dt / scenario.internal_step).round().max(1.0) as u64;
    let tube = TubeGeometry::of(&runner.sim);
    let mut frames = vec![Frame::from_outputs(runner.sim.outputs())];
    while !runner.done() {
        let k = runner.summary().steps + 1;
        runner
            .step()
            .with_context(|| format!("{}: step {k} failed", scenario.name))?;
        if k % every == 0 || runner.done() {
            frames.push(Frame::from_outputs(runner.sim.outputs()));
        }
    }
    Ok(Trace {
        name: scenario.name.clone(),
        frames,
        tube,
        scope_radius: scenario.scope.radius,
        steps: runner.summary().steps,
        stats: runner.sim.stats(),
        wall_seconds: t0.elapsed().as_secs_f64(),
    })
}

impl Trace {
    /// (t, f(frame)) pairs.
    pub fn series(&self, f: impl Fn(&Frame) -> f64) -> Vec<(f64, f64)> {
        self.frames.iter().map(|fr| (fr.t, f(fr))).collect()
    }

    /// The trace without frames, its tube moved to frame `f`'s colon nodes (a deformable
    /// colon; a rigid one stays): what a picture of that instant draws.
    #[must_use]
    pub fn at_frame(&self, f: &Frame) -> Trace {
        Trace {
            frames: Vec::new(),
            tube: self
                .tube
                .moved(&f.colon_nodes)
                .unwrap_or_else(|| self.tube.clone()),
            name: self.name.clone(),
            scope_radius: self.scope_radius,
            steps: self.steps,
            stats: self.stats,
            wall_seconds: self.wall_seconds,
        }
    }

    /// The frame nearest to time `t`.
    #[must_use]
    pub fn frame_at(&self, t: f64) -> &Frame {
        self.frames
            .iter()
            .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
            .expect("a trace has frames")
    }
}
