//! The scripted expert: an insertion program that drives the proximal end (motion mode) by
//! the rules an experienced colonoscopist follows, reacting to what the run shows, so the
//! same program serves any colon (embedded, imported from a patient) without retuning.
//!
//! Every internal step the expert reads what an endoscopist sees and feels — the tip's arc
//! length along the (moving) centreline, the lumen ahead of the tip in the tip's own frame
//! (the camera view), the push felt at the handle, the scope length inside against the arc
//! length reached (a loop) — and sets the insertion depth, the roll and the two angulation
//! wheels:
//!
//! - **Advance** at `speed` while the push stays below `push_limit`; pause while it is above.
//! - **Steer**: the angulation points the bending section from its base at the lumen
//!   `lookahead` ahead of the tip (the up/down and left/right wheels are the components of
//!   that bend in the base's material frame), limited by the wheels' stops and turned at most
//!   at `steer_rate`.
//! - **Reduce a loop**: when the scope inside exceeds the arc length reached by `loop_limit`,
//!   or the push has stayed above the limit for `stall_time`, withdraw by `reduce_length` at
//!   `withdraw_speed` while rolling by `reduce_roll` (clockwise seen from the operator:
//!   "torque steering"), then advance again. A reduction that did not gain arc length since
//!   the last one (by `progress`) raises the allowed push by `push_step`, up to `max_push`,
//!   and the tolerated loop by `loop_step`, up to `max_loop` (an expert pushes harder
//!   through a flexure a withdrawal does not open); gaining `progress` resets both.
//! - **Stop** when the tip is within `target_gap` of the cecum (the end of the colon).
//!
//! The expert is a property of the drive, not of the physics: it only produces the inputs a
//! hand would ([`DriveInputs`]); every force still comes from the step.

use serde::{Deserialize, Serialize};

use crate::error::ScenarioError;
use crate::geometry::V3;
use crate::scope::chain::material_frames;
use crate::sim::{DriveInputs, Simulation};

/// Parameters of the scripted expert (`[drive.expert]`); every field has a default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpertSpec {
    /// Insertion speed while advancing [m/s].
    #[serde(default = "d_speed")]
    pub speed: f64,
    /// Withdrawal speed while reducing a loop [m/s].
    #[serde(default = "d_speed")]
    pub withdraw_speed: f64,
    /// Push [N] above which the expert stops advancing (Appleyard et al. 2000: colonoscopists
    /// exceed 9.8 N only ~5 % of the time).
    #[serde(default = "d_push_limit")]
    pub push_limit: f64,
    /// Increase of the allowed push after a reduction that gained no arc length [N].
    #[serde(default = "d_push_step")]
    pub push_step: f64,
    /// Largest push the expert ever allows [N] (below the 43 N peak of Appleyard et al. 2000).
    #[serde(default = "d_max_push")]
    pub max_push: f64,
    /// Scope length inside beyond the arc length reached that counts as a loop to reduce [m].
    #[serde(default = "d_loop_limit")]
    pub loop_limit: f64,
    /// Increase of the loop length tolerated after a reduction that gained no arc length [m].
    #[serde(default = "d_loop_step")]
    pub loop_step: f64,
    /// Largest loop length the expert ever tolerates [m].
    #[serde(default = "d_max_loop")]
    pub max_loop: f64,
    /// Arc length the tip must gain after a reduction for the limits to fall back to
    /// `push_limit` and `loop_limit` [m].
    #[serde(default = "d_progress")]
    pub progress: f64,
    /// Time the push may stay at the limit before a reduction [s].
    #[serde(default = "d_stall_time")]
    pub stall_time: f64,
    /// Withdrawal of one reduction [m].
    #[serde(default = "d_reduce_length")]
    pub reduce_length: f64,
    /// Roll during one reduction [rad] (positive: clockwise seen from the operator).
    #[serde(default = "d_reduce_roll")]
    pub reduce_roll: f64,
    /// Largest accumulated roll either way [rad].
    #[serde(default = "d_max_roll")]
    pub max_roll: f64,
    /// Distance ahead of the tip along the centreline the tip is pointed at [m].
    #[serde(default = "d_lookahead")]
    pub lookahead: f64,
    /// Fastest turn of an angulation wheel [rad/s].
    #[serde(default = "d_steer_rate")]
    pub steer_rate: f64,
    /// Largest bend the expert asks of the bending section [rad] (within the wheels' stops).
    #[serde(default = "d_max_bend")]
    pub max_bend: f64,
    /// The target: the tip within this arc length of the end of the colon [m].
    #[serde(default = "d_target_gap")]
    pub target_gap: f64,
    /// Time held at the target before the program ends the run [s].
    #[serde(default = "d_hold")]
    pub hold: f64,
}

fn d_speed() -> f64 {
    0.05
}
fn d_push_limit() -> f64 {
    8.0
}
fn d_push_step() -> f64 {
    4.0
}
fn d_max_push() -> f64 {
    30.0
}
fn d_loop_limit() -> f64 {
    0.10
}
fn d_loop_step() -> f64 {
    0.05
}
fn d_max_loop() -> f64 {
    0.30
}
fn d_progress() -> f64 {
    0.05
}
fn d_stall_time() -> f64 {
    1.0
}
fn d_reduce_length() -> f64 {
    0.10
}
fn d_reduce_roll() -> f64 {
    0.5
}
fn d_max_roll() -> f64 {
    std::f64::consts::PI
}
fn d_lookahead() -> f64 {
    0.04
}
fn d_steer_rate() -> f64 {
    2.0
}
fn d_max_bend() -> f64 {
    std::f64::consts::FRAC_PI_2
}
fn d_target_gap() -> f64 {
    0.03
}
fn d_hold() -> f64 {
    1.0
}

impl Default for ExpertSpec {
    fn default() -> Self {
        ExpertSpec {
            speed: d_speed(),
            withdraw_speed: d_speed(),
            push_limit: d_push_limit(),
            push_step: d_push_step(),
            max_push: d_max_push(),
            loop_limit: d_loop_limit(),
            loop_step: d_loop_step(),
            max_loop: d_max_loop(),
            progress: d_progress(),
            stall_time: d_stall_time(),
            reduce_length: d_reduce_length(),
            reduce_roll: d_reduce_roll(),
            max_roll: d_max_roll(),
            lookahead: d_lookahead(),
            steer_rate: d_steer_rate(),
            max_bend: d_max_bend(),
            target_gap: d_target_gap(),
            hold: d_hold(),
        }
    }
}

impl ExpertSpec {
    /// Checks the parameters against the scope's working length `scope_length` [m].
    pub fn validate(&self, scope_length: f64) -> Result<(), ScenarioError> {
        const F: &str = "drive.expert";
        let pos = [
            ("speed", self.speed),
            ("withdraw_speed", self.withdraw_speed),
            ("push_limit", self.push_limit),
            ("max_push", self.max_push),
            ("loop_limit", self.loop_limit),
            ("max_loop", self.max_loop),
            ("progress", self.progress),
            ("stall_time", self.stall_time),
            ("reduce_length", self.reduce_length),
            ("lookahead", self.lookahead),
            ("steer_rate", self.steer_rate),
            ("max_bend", self.max_bend),
            ("target_gap", self.target_gap),
        ];
        for (name, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return Err(ScenarioError::invalid(
                    format!("{F}.{name}"),
                    v,
                    "a finite number > 0",
                ));
            }
        }
        for (name, v) in [
            ("push_step", self.push_step),
            ("loop_step", self.loop_step),
            ("max_roll", self.max_roll),
            ("hold", self.hold),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ScenarioError::invalid(
                    format!("{F}.{name}"),
                    v,
                    "a finite number >= 0",
                ));
            }
        }
        if !self.reduce_roll.is_finite() {
            return Err(ScenarioError::invalid(
                format!("{F}.reduce_roll"),
                self.reduce_roll,
                "a finite number",
            ));
        }
        if self.max_push < self.push_limit {
            return Err(ScenarioError::invalid(
                format!("{F}.max_push"),
                self.max_push,
                format!(">= {F}.push_limit ({})", self.push_limit),
            ));
        }
        if self.max_loop < self.loop_limit {
            return Err(ScenarioError::invalid(
                format!("{F}.max_loop"),
                self.max_loop,
                format!(">= {F}.loop_limit ({})", self.loop_limit),
            ));
        }
        if self.reduce_length >= scope_length {
            return Err(ScenarioError::invalid(
                format!("{F}.reduce_length"),
                self.reduce_length,
                format!("< scope.length ({scope_length})"),
            ));
        }
        if self.max_bend > std::f64::consts::PI {
            return Err(ScenarioError::invalid(
                format!("{F}.max_bend"),
                self.max_bend,
                "<= pi [rad]",
            ));
        }
        Ok(())
    }
}

/// What the expert is doing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Phase {
    /// Advancing (or pausing while the push is at the limit).
    Advance,
    /// Withdrawing to `to` [m] depth while rolling.
    Reduce { to: f64 },
    /// At the target since the given time [s].
    Done { since: f64 },
}

/// The expert's state during a run.
#[derive(Debug, Clone)]
pub struct Expert {
    spec: ExpertSpec,
    phase: Phase,
    inputs: DriveInputs,
    hint: Option<usize>,
    stall: f64,
    allowed_push: f64,
    allowed_loop: f64,
    arc_at_last_reduction: f64,
    reductions: u32,
    tangents: Vec<V3>,
    frames: Vec<V3>,
    /// The bending section's base segment (the segment before its first joint).
    base_segment: usize,
    /// Largest wheel angles [rad] (the scope's stops, else π).
    limits: (f64, f64),
}

impl Expert {
    /// The expert for the simulation's scenario, starting from the drive's initial inputs.
    #[must_use]
    pub fn new(spec: &ExpertSpec, sim: &Simulation) -> Expert {
        let sc = sim.scenario();
        let model = sim.scope();
        let n = model.n_seg;
        let first_joint = (1..n)
            .find(|&i| model.angulation_share[i] > 0.0)
            .unwrap_or(n);
        let (lud, llr) = sc.scope.bending_section.as_ref().map_or(
            (std::f64::consts::PI, std::f64::consts::PI),
            |b| {
                (
                    b.max_up_down.unwrap_or(std::f64::consts::PI),
                    b.max_left_right.unwrap_or(std::f64::consts::PI),
                )
            },
        );
        // Start from where the scope is (the drive's initial depth and roll), not from the
        // schedules the expert replaces.
        let mut inputs = sim.inputs_at(sim.time());
        inputs.insertion_depth = sim.insertion_depth();
        inputs.roll_angle = sim.state().theta[0];
        Expert {
            spec: spec.clone(),
            phase: Phase::Advance,
            inputs,
            hint: None,
            stall: 0.0,
            allowed_push: spec.push_limit,
            allowed_loop: spec.loop_limit,
            arc_at_last_reduction: f64::NEG_INFINITY,
            reductions: 0,
            tangents: vec![V3::zeros(); n],
            frames: vec![V3::zeros(); n],
            base_segment: first_joint.saturating_sub(1),
            limits: (lud, llr),
        }
    }

    /// Current phase.
    #[must_use]
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Loop reductions so far.
    #[must_use]
    pub fn reductions(&self) -> u32 {
        self.reductions
    }

    /// When the tip reached the target [s], if it did.
    #[must_use]
    pub fn reached_at(&self) -> Option<f64> {
        match self.phase {
            Phase::Done { since } => Some(since),
            _ => None,
        }
    }

    /// Whether the program has reached the target and held it.
    #[must_use]
    pub fn finished(&self, t: f64) -> bool {
        matches!(self.phase, Phase::Done { since } if t - since >= self.spec.hold)
    }

    /// The inputs of the step of length `h` ending at `t_end`, from the simulation's state
    /// at the start of the step.
    pub fn inputs(&mut self, t_end: f64, h: f64, sim: &Simulation) -> DriveInputs {
        let o = sim.outputs();
        let tube = sim.tube();
        let p = match self.hint {
            Some(k) => tube.project_from(&o.tip_position, k),
            None => tube.project_global(&o.tip_position),
        };
        self.hint = Some(p.segment);
        let s_tip = p.s;
        let depth = self.inputs.insertion_depth;
        let excess = depth - s_tip;
        let push = o.handle_force;
        let sp = &self.spec;
        let initial = sim.scenario().drive.initial_depth;
        let max_depth = sim.scope().length();
        match self.phase {
            Phase::Advance => {
                if s_tip >= tube.s_end() - sp.target_gap {
                    self.phase = Phase::Done { since: t_end };
                } else if excess >= self.allowed_loop || self.stall >= sp.stall_time {
                    self.start_reduction(s_tip, depth, initial);
                } else if push < self.allowed_push {
                    self.stall = 0.0;
                    self.inputs.insertion_depth = (depth + sp.speed * h).min(max_depth);
                } else {
                    self.stall += h;
                }
            }
            Phase::Reduce { to } => {
                let d = (depth - sp.withdraw_speed * h).max(to);
                let turn = sp.reduce_roll * (depth - d) / sp.reduce_length;
                self.inputs.insertion_depth = d;
                self.inputs.roll_angle =
                    (self.inputs.roll_angle + turn).clamp(-sp.max_roll, sp.max_roll);
                if d <= to {
                    self.phase = Phase::Advance;
                }
            }
            Phase::Done { .. } => {}
        }
        self.steer(sim, s_tip, h);
        self.inputs
    }

    fn start_reduction(&mut self, s_tip: f64, depth: f64, initial: f64) {
        let sp = &self.spec;
        if s_tip < self.arc_at_last_reduction + sp.progress {
            self.allowed_push = (self.allowed_push + sp.push_step).min(sp.max_push);
            self.allowed_loop = (self.allowed_loop + sp.loop_step).min(sp.max_loop);
        } else {
            self.allowed_push = sp.push_limit;
            self.allowed_loop = sp.loop_limit;
        }
        self.arc_at_last_reduction = s_tip;
        self.reductions += 1;
        self.stall = 0.0;
        self.phase = Phase::Reduce {
            to: (depth - sp.reduce_length).max(initial),
        };
    }

    /// Points the bending section from its base at the lumen ahead of the tip.
    fn steer(&mut self, sim: &Simulation, s_tip: f64, h: f64) {
        let x = &sim.state().x;
        let n = self.tangents.len();
        if n == 0 || self.base_segment + 1 >= n {
            return;
        }
        for j in 0..n {
            self.tangents[j] = (x[j + 1] - x[j]).normalize();
        }
        let up = V3::from(sim.scenario().scope.up);
        material_frames(
            &self.tangents,
            &sim.state().theta,
            &up,
            &sim.tube().axis,
            &mut self.frames,
        );
        let b = self.base_segment;
        let tb = self.tangents[b];
        let m1 = self.frames[b];
        let m2 = tb.cross(&m1);
        let tube = sim.tube();
        let tip = x[n];
        let (ahead, _) = tube.point_at((s_tip + self.spec.lookahead).min(tube.s_end()));
        let (mut ud, mut lr) = (0.0, 0.0);
        let d = ahead - tip;
        if d.norm() > 1e-6 && s_tip > 0.0 {
            let d = d.normalize();
            let (a1, a2) = (d.dot(&m1), d.dot(&m2));
            let lateral = (a1 * a1 + a2 * a2).sqrt();
            if lateral > 1e-9 {
                let phi = lateral.atan2(d.dot(&tb)).min(self.spec.max_bend);
                ud = phi * a1 / lateral;
                lr = phi * a2 / lateral;
            }
        }
        let (lud, llr) = self.limits;
        let step = self.spec.steer_rate * h;
        let cur = &mut self.inputs;
        cur.angulation_ud += (ud.clamp(-lud, lud) - cur.angulation_ud).clamp(-step, step);
        cur.angulation_lr += (lr.clamp(-llr, llr) - cur.angulation_lr).clamp(-step, step);
    }
}
