//! Trainee metrics, computed live from the step outputs: what a colonoscopy trainer reports
//! (time to cecum, loops, force envelope, wall-force and pain warnings).
//!
//! ```text
//!  Metrics::new(spec, scope rest lengths, tube, initial outputs)
//!  every step:  update(tube, colon body, StepOutputs)  →  outputs(): MetricsOutputs (live)
//!  end of run:  summary(): MetricsSummary (episodes, events, envelope)
//! ```
//!
//! Pure (no I/O) and allocation-free per step after construction: the sample ring, the
//! slot intervals and the episode records are sized when the tracker is built (episodes
//! beyond [`MAX_RECORDED`] are counted, not recorded).
//!
//! - **Tip arc** s_tip: arc length of the centreline point nearest the tip (warm-started
//!   local search, as the contact judgement), material arc length for a deformable colon
//!   (the tube's vertices keep their rest arc lengths). Time to cecum: the first time
//!   s_tip ≥ colon length − `cecum_tolerance`; **−1 until reached**.
//! - **Advance ratio** Δs_tip / Δdepth over the last `advance_window` of shaft travel (ring of
//!   (time, depth, s_tip) samples), defined while that travel took at most
//!   `advance_time_limit`; otherwise the last value is held and `advancing` is false
//!   (1 before the shaft has moved a window).
//! - **Loops**: the excess length (insertion depth − s_tip, less its value at the start, so
//!   a scope following the centreline reads ≈ 0), the extra turning (∫|κ|ds of the scope
//!   inside the body minus that of the centreline over [0, s_tip]) and the writhe of the
//!   scope inside the body (Gauss double integral, exact per segment pair: Klenin and
//!   Langowski, "Computation of writhe in modeling of supercoiled DNA", 2000). N-loop: the
//!   excess at or above `loop_excess`, |writhe| < `alpha_writhe` — scope pushed in that the
//!   tip's anatomical position does not account for, stored in a bowed, stretched mobile
//!   segment (the clinical sign: more scope inserted than the segment reached needs);
//!   alpha-loop: |writhe| ≥ `alpha_writhe` (a loop that crosses itself has |Wr| ≈ 1). A loop
//!   ends when the quantity that made it falls below `loop_release` × its threshold
//!   (hysteresis). The extra turning is reported, not thresholded: a scope that cuts the
//!   corners of a tortuous lumen (or straightens a mobile one) turns less than its
//!   centreline, by more than a loop adds (−100…−200° through the adult sigmoid), so it
//!   cannot tell a loop by its sign.
//! - **Paradoxical tip motion**: the shaft advanced by ≥ `paradox_advance` (within the time
//!   limit) while the tip went back by ≥ `paradox_retreat`; one event per onset.
//! - **Handle force**: peak push and pull, time-weighted mean |force|, peak |torque|, and the
//!   fraction of time the push exceeds `push_threshold` (linear between samples).
//! - **Local wall force**: the largest resultant of the contact forces on any `patch_length`
//!   of scope. Each slot's force is spread over its tributary length (a quarter of each
//!   adjacent segment for a node, half its segment for a midpoint; the cap force is a point
//!   at the tip), so the patch force of a line load does not depend on the segment count.
//!   Warning episodes at ≥ `wall_warning`, perforation-risk episodes at ≥ `perforation`.
//! - **Pain index**: the largest mesenteric-tether stretch of a deformable colon divided by
//!   `pain_stretch` (≥ 1: stretched enough to hurt); sustained episodes when it stays ≥ 1 for
//!   `pain_duration`. The summed tether force Σ k_i |y_i − y_i⁰| is reported beside it.
//!   A rigid colon reads 0.

use serde::{Deserialize, Serialize};

use crate::colon::Tube;
use crate::colon_body::ColonBody;
use crate::error::ScenarioError;
use crate::geometry::V3;
use crate::outputs::StepOutputs;

/// Episodes and events recorded in full per kind (more are counted).
pub const MAX_RECORDED: usize = 64;
/// Samples of the advance ring.
const RING: usize = 64;
/// A sample is stored when the depth moved by this fraction of the shorter lookback, or the
/// time by this fraction of the time limit.
const RING_RESOLUTION: f64 = 1.0 / 16.0;

/// Thresholds of the trainee metrics (`[metrics]` of a scenario). Literature values carry
/// their source; the loop and pain thresholds are detector choices of VES, not literature.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MetricsSpec {
    /// The cecum is reached when the tip's arc length is within this distance of the colon's
    /// end [m] (detector choice: 3 cm, about a lumen radius of the cecum).
    pub cecum_tolerance: f64,
    /// Shaft travel over which the advance ratio is measured [m] (detector choice: 2 cm).
    pub advance_window: f64,
    /// Longest time that travel may take for the ratio to count as live [s] (detector
    /// choice: 2 s); a slower shaft is "not advancing" and the last ratio is held.
    pub advance_time_limit: f64,
    /// Excess length of an N-loop [m] (detector choice: 5 cm).
    pub loop_excess: f64,
    /// |writhe| of an alpha loop (detector choice: 0.5; a loop crossing itself has ≈ 1).
    pub alpha_writhe: f64,
    /// A loop ends when its quantities fall below this fraction of their thresholds
    /// (hysteresis; detector choice: 0.7).
    pub loop_release: f64,
    /// Shaft advance of a paradoxical-motion event [m] (detector choice: 1 cm).
    pub paradox_advance: f64,
    /// Tip retreat along the centreline of a paradoxical-motion event [m] (detector choice:
    /// 3 mm).
    pub paradox_retreat: f64,
    /// Push force that real colonoscopies exceed only ~5 % of the time [N] (9.8 N: Appleyard
    /// et al., "The measurement of forces exerted during colonoscopy", 2000).
    pub push_threshold: f64,
    /// Length of scope over which the local wall force is summed [m] (3 cm: about a
    /// bending-section tip; detector choice).
    pub patch_length: f64,
    /// Local wall force of a warning episode [N] (≈14 N: perforation force with a straight
    /// tip, Johnson et al. 2019, porcine colon).
    pub wall_warning: f64,
    /// Local wall force of a perforation-risk episode [N] (≈47 N: perforation force with the
    /// tip bent 90°, Johnson et al. 2019).
    pub perforation: f64,
    /// Largest tether (mesentery) stretch that makes the pain index 1 [m] (detector choice:
    /// 3 cm).
    pub pain_stretch: f64,
    /// Time the pain index must stay ≥ 1 for a sustained-stretch episode [s] (2 s).
    pub pain_duration: f64,
}

impl Default for MetricsSpec {
    fn default() -> Self {
        MetricsSpec {
            cecum_tolerance: 0.03,
            advance_window: 0.02,
            advance_time_limit: 2.0,
            loop_excess: 0.05,
            alpha_writhe: 0.5,
            loop_release: 0.7,
            paradox_advance: 0.01,
            paradox_retreat: 0.003,
            push_threshold: 9.8,
            patch_length: 0.03,
            wall_warning: 14.0,
            perforation: 47.0,
            pain_stretch: 0.03,
            pain_duration: 2.0,
        }
    }
}

impl MetricsSpec {
    /// Whether every value is the default (the table is then left out of a written scenario).
    #[must_use]
    pub fn is_default(&self) -> bool {
        *self == MetricsSpec::default()
    }

    /// Checks every value; the error names the field, the value and the allowed range.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let pos = |f: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ScenarioError::invalid(
                    format!("metrics.{f}"),
                    v,
                    "a finite number > 0",
                ))
            }
        };
        pos("cecum_tolerance", self.cecum_tolerance)?;
        pos("advance_window", self.advance_window)?;
        pos("advance_time_limit", self.advance_time_limit)?;
        pos("loop_excess", self.loop_excess)?;
        pos("alpha_writhe", self.alpha_writhe)?;
        pos("paradox_advance", self.paradox_advance)?;
        pos("paradox_retreat", self.paradox_retreat)?;
        pos("push_threshold", self.push_threshold)?;
        pos("patch_length", self.patch_length)?;
        pos("wall_warning", self.wall_warning)?;
        pos("perforation", self.perforation)?;
        pos("pain_stretch", self.pain_stretch)?;
        pos("pain_duration", self.pain_duration)?;
        if !(self.loop_release > 0.0 && self.loop_release <= 1.0) {
            return Err(ScenarioError::invalid(
                "metrics.loop_release",
                self.loop_release,
                "a number in (0, 1]",
            ));
        }
        if self.perforation < self.wall_warning {
            return Err(ScenarioError::invalid(
                "metrics.perforation",
                self.perforation,
                format!(">= metrics.wall_warning ({})", self.wall_warning),
            ));
        }
        Ok(())
    }
}

/// Loop state of the scope.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LoopState {
    #[default]
    None,
    /// Excess length, not crossing itself (the sigmoid N-loop).
    N,
    /// The scope crosses itself (|writhe| ≈ 1).
    Alpha,
}

impl LoopState {
    /// Numeric code of the FMU and CSV outputs: 0 none, 1 N-loop, 2 alpha-loop.
    #[must_use]
    pub fn code(self) -> i32 {
        match self {
            LoopState::None => 0,
            LoopState::N => 1,
            LoopState::Alpha => 2,
        }
    }

    /// `none`, `N`, `alpha`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            LoopState::None => "none",
            LoopState::N => "N",
            LoopState::Alpha => "alpha",
        }
    }
}

/// Live values of the metrics after a step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MetricsOutputs {
    /// Tip's arc length along the centreline (material for a deformable colon) [m].
    pub tip_arc: f64,
    /// Largest tip arc length so far [m].
    pub arc_reached: f64,
    /// First time the tip reached the cecum [s]; −1 until then.
    pub time_to_cecum: f64,
    /// Δs_tip/Δdepth over the last advance window of shaft travel (1 = 1:1 response).
    pub advance_ratio: f64,
    /// Whether the ratio is live (the shaft travelled the window within the time limit).
    pub advancing: bool,
    /// Insertion depth − tip arc length, less its value at the start [m].
    pub loop_excess: f64,
    /// Turning of the scope inside the body minus the centreline's over [0, s_tip] [rad].
    pub extra_turning: f64,
    /// Writhe of the scope inside the body.
    pub writhe: f64,
    pub loop_state: LoopState,
    /// Loop episodes begun so far.
    pub loop_count: u32,
    /// Fraction of the elapsed time spent in a loop.
    pub loop_time_fraction: f64,
    /// Paradoxical tip motion events so far.
    pub paradoxical_count: u32,
    /// Largest push (positive handle force) so far [N] (0 before any).
    pub peak_push: f64,
    /// Largest pull (negative handle force, as a magnitude) so far [N].
    pub peak_pull: f64,
    /// Time-weighted mean |handle force| [N].
    pub mean_force: f64,
    /// Largest |handle torque| so far [N·m].
    pub peak_torque: f64,
    /// Fraction of the elapsed time with the push above the push threshold.
    pub push_over_fraction: f64,
    /// Largest resultant contact force on any patch of scope now [N].
    pub wall_patch_force: f64,
    /// Largest patch force so far [N].
    pub wall_patch_peak: f64,
    /// Wall-force warning and perforation-risk episodes begun so far.
    pub wall_warning_count: u32,
    pub perforation_risk_count: u32,
    /// Largest tether stretch / pain stretch (0 for a rigid colon).
    pub pain_index: f64,
    /// Summed tether force Σ k_i |y_i − y_i⁰| [N] (0 for a rigid colon).
    pub mesentery_force: f64,
    /// Sustained-stretch episodes so far and their total time [s].
    pub pain_episode_count: u32,
    pub pain_time: f64,
}

impl Default for MetricsOutputs {
    fn default() -> Self {
        MetricsOutputs {
            tip_arc: 0.0,
            arc_reached: 0.0,
            time_to_cecum: -1.0,
            advance_ratio: 1.0,
            advancing: false,
            loop_excess: 0.0,
            extra_turning: 0.0,
            writhe: 0.0,
            loop_state: LoopState::None,
            loop_count: 0,
            loop_time_fraction: 0.0,
            paradoxical_count: 0,
            peak_push: 0.0,
            peak_pull: 0.0,
            mean_force: 0.0,
            peak_torque: 0.0,
            push_over_fraction: 0.0,
            wall_patch_force: 0.0,
            wall_patch_peak: 0.0,
            wall_warning_count: 0,
            perforation_risk_count: 0,
            pain_index: 0.0,
            mesentery_force: 0.0,
            pain_episode_count: 0,
            pain_time: 0.0,
        }
    }
}

/// One column / FMU output of [`MetricsOutputs`]: every front end takes the names, units and
/// meanings from [`METRIC_FIELDS`] and the values from [`MetricsOutputs::value`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MetricField {
    pub name: &'static str,
    /// SI unit (FMI spelling), `None` for a ratio, count or code.
    pub unit: Option<&'static str>,
    /// A count, flag or state code (an FMI Integer), else a Real.
    pub integer: bool,
    pub description: &'static str,
}

const fn field(
    name: &'static str,
    unit: Option<&'static str>,
    integer: bool,
    description: &'static str,
) -> MetricField {
    MetricField {
        name,
        unit,
        integer,
        description,
    }
}

/// The live metrics, in [`MetricsOutputs::value`] order.
pub const METRIC_FIELDS: [MetricField; 25] = [
    field("tip_arc", Some("m"), false, "Arc length of the tip along the colon centreline (material arc length for a deformable colon; negative: still in the guide)"),
    field("arc_reached", Some("m"), false, "Largest tip arc length so far"),
    field("time_to_cecum", Some("s"), false, "First time the tip came within metrics.cecum_tolerance of the colon's end; -1 until then"),
    field("advance_ratio", None, false, "Tip advance along the centreline per shaft advance over the last metrics.advance_window of shaft travel (1 = 1:1 response); held while the shaft is not moving"),
    field("advancing", None, true, "1 while advance_ratio is live (the shaft travelled the window within metrics.advance_time_limit), else 0"),
    field("loop_excess", Some("m"), false, "Excess length: insertion depth minus tip arc length, less its value at the start (about 0 while the scope follows the centreline)"),
    field("extra_turning", Some("rad"), false, "Total turning of the scope inside the body minus that of the centreline up to the tip (a deformable colon's rest centreline)"),
    field("writhe", None, false, "Writhe of the scope inside the body (Gauss double integral; about +-1 for a loop crossing itself)"),
    field("loop_state", None, true, "Loop state: 0 none, 1 N-loop (excess length >= metrics.loop_excess), 2 alpha-loop (|writhe| >= metrics.alpha_writhe)"),
    field("loop_count", None, true, "Loop episodes begun so far"),
    field("loop_time_fraction", None, false, "Fraction of the elapsed time spent in a loop"),
    field("paradoxical_count", None, true, "Paradoxical tip motion events so far (the shaft advanced metrics.paradox_advance while the tip went back metrics.paradox_retreat)"),
    field("peak_push", Some("N"), false, "Largest push (positive handle force) so far"),
    field("peak_pull", Some("N"), false, "Largest pull (negative handle force, as a magnitude) so far"),
    field("mean_force", Some("N"), false, "Time-weighted mean |handle force| so far"),
    field("peak_torque", Some("N.m"), false, "Largest |handle torque| so far"),
    field("push_over_fraction", None, false, "Fraction of the elapsed time with the push above metrics.push_threshold (9.8 N: exceeded ~5 % of the time in real colonoscopy, Appleyard et al. 2000)"),
    field("wall_patch_force", Some("N"), false, "Largest resultant of the contact forces on any metrics.patch_length of scope inside the body (the cap force with the tip)"),
    field("wall_patch_peak", Some("N"), false, "Largest wall_patch_force so far"),
    field("wall_warning_count", None, true, "Episodes of wall_patch_force >= metrics.wall_warning (14 N, Johnson et al. 2019)"),
    field("perforation_risk_count", None, true, "Episodes of wall_patch_force >= metrics.perforation (47 N, Johnson et al. 2019)"),
    field("pain_index", None, false, "Largest mesenteric tether stretch / metrics.pain_stretch (>= 1: painful; 0 for a rigid colon)"),
    field("mesentery_force", Some("N"), false, "Summed mesenteric tether force of the deformable colon (0 for a rigid colon)"),
    field("pain_episode_count", None, true, "Sustained-stretch episodes (pain_index >= 1 for metrics.pain_duration) so far"),
    field("pain_time", Some("s"), false, "Total time of the sustained-stretch episodes"),
];

impl MetricsOutputs {
    /// Value of field `k` of [`METRIC_FIELDS`] (counts, flags and codes as numbers).
    #[must_use]
    pub fn value(&self, k: usize) -> f64 {
        match k {
            0 => self.tip_arc,
            1 => self.arc_reached,
            2 => self.time_to_cecum,
            3 => self.advance_ratio,
            4 => f64::from(u8::from(self.advancing)),
            5 => self.loop_excess,
            6 => self.extra_turning,
            7 => self.writhe,
            8 => f64::from(self.loop_state.code()),
            9 => f64::from(self.loop_count),
            10 => self.loop_time_fraction,
            11 => f64::from(self.paradoxical_count),
            12 => self.peak_push,
            13 => self.peak_pull,
            14 => self.mean_force,
            15 => self.peak_torque,
            16 => self.push_over_fraction,
            17 => self.wall_patch_force,
            18 => self.wall_patch_peak,
            19 => f64::from(self.wall_warning_count),
            20 => f64::from(self.perforation_risk_count),
            21 => self.pain_index,
            22 => self.mesentery_force,
            23 => f64::from(self.pain_episode_count),
            24 => self.pain_time,
            _ => f64::NAN,
        }
    }
}

/// One loop episode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LoopEpisode {
    /// The most severe state of the episode (alpha over N).
    pub kind: LoopState,
    /// Start time [s].
    pub start: f64,
    /// End time [s]; −1 while it lasts.
    pub end: f64,
    /// Largest excess length during it [m].
    pub max_excess: f64,
}

/// Episodes of a force (or index) above a threshold.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ThresholdEpisodes {
    /// Episodes begun.
    pub count: u32,
    /// Start of the first [s]; −1 if none.
    pub first: f64,
    /// Largest value during any [N].
    pub max: f64,
    /// Total time above [s].
    pub time: f64,
    #[serde(skip)]
    above: bool,
}

impl ThresholdEpisodes {
    fn new() -> Self {
        ThresholdEpisodes {
            first: -1.0,
            ..ThresholdEpisodes::default()
        }
    }

    fn update(&mut self, v: f64, threshold: f64, t: f64, dt: f64) {
        if v >= threshold {
            if !self.above {
                self.count += 1;
                if self.first < 0.0 {
                    self.first = t;
                }
            } else {
                self.time += dt;
            }
            self.above = true;
            self.max = self.max.max(v);
        } else {
            self.above = false;
        }
    }
}

/// Everything the metrics know at the end of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetricsSummary {
    /// The live values at the end.
    pub last: MetricsOutputs,
    /// Time covered [s].
    pub elapsed: f64,
    /// Colon length (tip arc of the cecum) [m].
    pub colon_length: f64,
    /// Loop episodes (the first [`MAX_RECORDED`]; `last.loop_count` counts all), total time
    /// in a loop [s] and the largest excess length [m].
    pub loops: Vec<LoopEpisode>,
    pub loop_time: f64,
    pub max_excess: f64,
    /// Times of the paradoxical-motion events (the first [`MAX_RECORDED`]).
    pub paradoxical_times: Vec<f64>,
    /// Smallest live advance ratio.
    pub min_advance_ratio: f64,
    /// Times of the peak push and pull [s] (−1: none).
    pub peak_push_time: f64,
    pub peak_pull_time: f64,
    /// Wall-force warnings (≥ `wall_warning`) and perforation risks (≥ `perforation`).
    pub wall_warnings: ThresholdEpisodes,
    pub perforation_risks: ThresholdEpisodes,
    /// Sustained-stretch episodes (pain index ≥ 1 for `pain_duration`): count, first start,
    /// largest index, total time.
    pub pain: ThresholdEpisodes,
    /// Largest pain index.
    pub pain_peak: f64,
    /// The thresholds in force.
    pub spec: MetricsSpec,
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
struct Sample {
    t: f64,
    depth: f64,
    s_tip: f64,
}

/// The live trainee-metrics tracker.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    spec: MetricsSpec,
    /// Scope length from the handle to node i [m].
    xi: Vec<f64>,
    /// Contact slots (output order) by position along the scope: `order`, and each slot's
    /// tributary interval [lo, hi] [m] (lo = hi: a point).
    order: Vec<usize>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// `hi` in `order` (sorted): window search.
    hi_sorted: Vec<f64>,
    colon_length: f64,
    tip_hint: Option<usize>,
    offset: f64,
    t_prev: f64,
    force_prev: f64,
    ring: Vec<Sample>,
    ring_head: usize,
    ring_len: usize,
    paradox_active: bool,
    force_abs_integral: f64,
    push_over_time: f64,
    loop_time: f64,
    elapsed: f64,
    max_excess: f64,
    loops: Vec<LoopEpisode>,
    paradoxical_times: Vec<f64>,
    /// Lowest advance ratio so far (None before the first: the FMU state is JSON, which has
    /// no infinity).
    min_ratio: Option<f64>,
    peak_push_time: f64,
    peak_pull_time: f64,
    warnings: ThresholdEpisodes,
    perforations: ThresholdEpisodes,
    pain: ThresholdEpisodes,
    pain_since: f64,
    pain_counted: bool,
    pain_peak: f64,
    out: MetricsOutputs,
}

impl Metrics {
    /// A tracker for a scope of segment rest lengths `rest_len` (handle to tip) in `tube`,
    /// starting from the outputs `initial` (their excess length is the loop-free offset).
    #[must_use]
    pub fn new(spec: &MetricsSpec, rest_len: &[f64], tube: &Tube, initial: &StepOutputs) -> Self {
        let n = rest_len.len();
        let mut xi = Vec::with_capacity(n + 1);
        xi.push(0.0);
        for l in rest_len {
            xi.push(xi.last().copied().unwrap_or(0.0) + l);
        }
        // Slots in output order: nodes 0..=n, midpoints 0..n, the cap (a point at the tip).
        let n_slots = 2 * n + 2;
        let mut lo = vec![0.0; n_slots];
        let mut hi = vec![0.0; n_slots];
        for i in 0..=n {
            let before = if i > 0 { rest_len[i - 1] } else { 0.0 };
            let after = if i < n { rest_len[i] } else { 0.0 };
            lo[i] = xi[i] - 0.25 * before;
            hi[i] = xi[i] + 0.25 * after;
        }
        for j in 0..n {
            lo[n + 1 + j] = xi[j] + 0.25 * rest_len[j];
            hi[n + 1 + j] = xi[j + 1] - 0.25 * rest_len[j];
        }
        lo[2 * n + 1] = xi[n];
        hi[2 * n + 1] = xi[n];
        let mut order = Vec::with_capacity(n_slots);
        for i in 0..n {
            order.extend([i, n + 1 + i]);
        }
        order.extend([n, 2 * n + 1]);
        let hi_sorted = order.iter().map(|&k| hi[k]).collect();
        let mut m = Metrics {
            spec: spec.clone(),
            xi,
            order,
            lo,
            hi,
            hi_sorted,
            colon_length: tube.s_end(),
            tip_hint: None,
            offset: 0.0,
            t_prev: initial.time,
            force_prev: initial.handle_force,
            ring: vec![Sample::default(); RING],
            ring_head: 0,
            ring_len: 0,
            paradox_active: false,
            force_abs_integral: 0.0,
            push_over_time: 0.0,
            loop_time: 0.0,
            elapsed: 0.0,
            max_excess: 0.0,
            loops: Vec::with_capacity(MAX_RECORDED),
            paradoxical_times: Vec::with_capacity(MAX_RECORDED),
            min_ratio: None,
            peak_push_time: -1.0,
            peak_pull_time: -1.0,
            warnings: ThresholdEpisodes::new(),
            perforations: ThresholdEpisodes::new(),
            pain: ThresholdEpisodes::new(),
            pain_since: -1.0,
            pain_counted: false,
            pain_peak: 0.0,
            out: MetricsOutputs::default(),
        };
        let s_tip = m.project_tip(tube, &initial.tip_position);
        m.offset = initial.insertion_depth - s_tip;
        m.out.tip_arc = s_tip;
        m.out.arc_reached = s_tip;
        m
    }

    /// The thresholds in force.
    #[must_use]
    pub fn spec(&self) -> &MetricsSpec {
        &self.spec
    }

    /// The live values.
    #[must_use]
    pub fn outputs(&self) -> MetricsOutputs {
        self.out
    }

    fn project_tip(&mut self, tube: &Tube, tip: &V3) -> f64 {
        let p = match self.tip_hint {
            Some(k) => tube.project_from(tip, k),
            None => tube.project_global(tip),
        };
        self.tip_hint = Some(p.segment);
        p.s
    }

    /// Adds the step whose outputs are `o` (time `o.time`), with the tube as it is at the end
    /// of the step and the deformable colon's body, if any. A repeated time adds no duration.
    pub fn update(&mut self, tube: &Tube, body: Option<&ColonBody>, o: &StepOutputs) {
        let t = o.time;
        let dt = (t - self.t_prev).max(0.0);
        let sp = self.spec.clone();
        let depth = o.insertion_depth;
        let s_tip = self.project_tip(tube, &o.tip_position);
        let out = &mut self.out;
        out.tip_arc = s_tip;
        out.arc_reached = out.arc_reached.max(s_tip);
        if out.time_to_cecum < 0.0 && s_tip >= self.colon_length - sp.cecum_tolerance {
            out.time_to_cecum = t;
        }
        self.elapsed += dt;

        // Advance ratio and paradoxical motion from the sample ring.
        self.push_sample(Sample { t, depth, s_tip });
        if let Some(k) = self.lookback(t, depth, sp.advance_window, false) {
            let r = (s_tip - k.s_tip) / (depth - k.depth);
            self.out.advance_ratio = r;
            self.out.advancing = true;
            self.min_ratio = Some(self.min_ratio.map_or(r, |m| m.min(r)));
        } else {
            self.out.advancing = false;
        }
        let paradox = self
            .lookback(t, depth, sp.paradox_advance, true)
            .is_some_and(|k| s_tip - k.s_tip <= -sp.paradox_retreat);
        if paradox && !self.paradox_active {
            self.out.paradoxical_count += 1;
            if self.paradoxical_times.len() < MAX_RECORDED {
                self.paradoxical_times.push(t);
            }
        }
        self.paradox_active = paradox;

        // Loops.
        let out = &mut self.out;
        out.loop_excess = depth - s_tip - self.offset;
        let entry = self.xi[self.xi.len() - 1] - depth;
        // Against the anatomy's own course: a deformable colon's rest centreline (a loop of
        // the mobile sigmoid carries the colon with it, so the moved centreline turns with
        // the scope), else the tube's.
        let reference = match body {
            Some(b) => centreline_turning(&b.rest, &b.rest_s, s_tip),
            None => centreline_turning(tube.points(), tube.arc_lengths(), s_tip),
        };
        out.extra_turning = scope_turning(&o.nodes, &self.xi, entry) - reference;
        out.writhe = writhe(&o.nodes, &self.xi, entry);
        self.max_excess = self.max_excess.max(out.loop_excess);
        let before = out.loop_state;
        out.loop_state = classify(&sp, before, out.loop_excess, out.writhe);
        if before == LoopState::None && out.loop_state != LoopState::None {
            out.loop_count += 1;
            if self.loops.len() < MAX_RECORDED {
                self.loops.push(LoopEpisode {
                    kind: out.loop_state,
                    start: t,
                    end: -1.0,
                    max_excess: out.loop_excess,
                });
            }
        }
        if out.loop_state != LoopState::None {
            self.loop_time += dt;
            if let Some(e) = self.loops.last_mut().filter(|e| e.end < 0.0) {
                e.max_excess = e.max_excess.max(out.loop_excess);
                if out.loop_state == LoopState::Alpha {
                    e.kind = LoopState::Alpha;
                }
            }
        } else if before != LoopState::None {
            if let Some(e) = self.loops.last_mut().filter(|e| e.end < 0.0) {
                e.end = t;
            }
        }
        out.loop_time_fraction = fraction(self.loop_time, self.elapsed);

        // Handle force envelope.
        let f = o.handle_force;
        if f > out.peak_push {
            out.peak_push = f;
            self.peak_push_time = t;
        }
        if -f > out.peak_pull {
            out.peak_pull = -f;
            self.peak_pull_time = t;
        }
        out.peak_torque = out.peak_torque.max(o.handle_torque.abs());
        if dt > 0.0 {
            self.force_abs_integral += dt * abs_mean(self.force_prev, f);
            self.push_over_time += dt * time_above(self.force_prev, f, sp.push_threshold);
        }
        out.mean_force = if self.elapsed > 0.0 {
            self.force_abs_integral / self.elapsed
        } else {
            f.abs()
        };
        out.push_over_fraction = fraction(self.push_over_time, self.elapsed);

        // Local wall force.
        let w = self.patch_force(o);
        self.out.wall_patch_force = w;
        self.out.wall_patch_peak = self.out.wall_patch_peak.max(w);
        self.warnings.update(w, sp.wall_warning, t, dt);
        self.perforations.update(w, sp.perforation, t, dt);
        self.out.wall_warning_count = self.warnings.count;
        self.out.perforation_risk_count = self.perforations.count;

        // Pain.
        let (stretch, mesentery_force) = match body {
            Some(b) if o.colon_nodes.len() == b.n_nodes() => tether_load(b, &o.colon_nodes),
            _ => (0.0, 0.0),
        };
        let index = stretch / sp.pain_stretch;
        self.out.pain_index = index;
        self.out.mesentery_force = mesentery_force;
        self.pain_peak = self.pain_peak.max(index);
        self.update_pain(index, t, dt);

        self.t_prev = t;
        self.force_prev = f;
    }

    fn update_pain(&mut self, index: f64, t: f64, dt: f64) {
        let dur = self.spec.pain_duration;
        if index >= 1.0 {
            if self.pain_since < 0.0 {
                self.pain_since = t;
            }
            if !self.pain_counted && t - self.pain_since >= dur * (1.0 - 1e-9) {
                self.pain_counted = true;
                self.pain.count += 1;
                if self.pain.first < 0.0 {
                    self.pain.first = self.pain_since;
                }
                self.pain.time += t - self.pain_since;
            } else if self.pain_counted {
                self.pain.time += dt;
            }
            if self.pain_counted {
                self.pain.max = self.pain.max.max(index);
            }
        } else {
            self.pain_since = -1.0;
            self.pain_counted = false;
        }
        self.out.pain_episode_count = self.pain.count;
        self.out.pain_time = self.pain.time;
    }

    fn push_sample(&mut self, s: Sample) {
        if self.ring_len > 0 {
            let last = self.ring[(self.ring_head + RING - 1) % RING];
            let step = RING_RESOLUTION * self.spec.advance_window.min(self.spec.paradox_advance);
            if (s.depth - last.depth).abs() < step
                && s.t - last.t < RING_RESOLUTION * self.spec.advance_time_limit
            {
                return;
            }
        }
        self.ring[self.ring_head] = s;
        self.ring_head = (self.ring_head + 1) % RING;
        self.ring_len = (self.ring_len + 1).min(RING);
    }

    /// The most recent stored sample at least `dist` of shaft travel away from `depth`
    /// (deeper by it when `advance_only`: the shaft went in), within the time limit.
    fn lookback(&self, t: f64, depth: f64, dist: f64, advance_only: bool) -> Option<Sample> {
        for k in 1..=self.ring_len {
            let s = self.ring[(self.ring_head + RING - k) % RING];
            if t - s.t > self.spec.advance_time_limit {
                return None;
            }
            let d = depth - s.depth;
            let moved = if advance_only { d } else { d.abs() };
            if moved >= dist {
                return Some(s);
            }
        }
        None
    }

    /// Largest resultant of the contact forces inside the body on any patch of scope of the
    /// patch length (each slot's force spread over its tributary interval).
    fn patch_force(&self, o: &StepOutputs) -> f64 {
        if o.contacts.len() != self.lo.len()
            || !o.contacts.iter().any(|c| c.active && !Tube::in_guide(c.s))
        {
            return 0.0;
        }
        let len = self.spec.patch_length;
        let mut best = 0.0f64;
        // The resultant is piecewise linear in the window's start: its magnitude peaks where
        // the window's start or end meets an interval boundary.
        for &k in &self.order {
            for a in [self.lo[k], self.hi[k] - len] {
                best = best.max(self.window_force(o, a, a + len).norm());
            }
        }
        best
    }

    fn window_force(&self, o: &StepOutputs, a: f64, b: f64) -> V3 {
        let start = self.hi_sorted.partition_point(|&h| h < a);
        let mut sum = V3::zeros();
        for &k in &self.order[start..] {
            let (lo, hi) = (self.lo[k], self.hi[k]);
            if lo > b {
                break;
            }
            let c = &o.contacts[k];
            if !c.active || Tube::in_guide(c.s) {
                continue;
            }
            let w = if hi - lo <= 0.0 {
                1.0
            } else {
                ((hi.min(b) - lo.max(a)) / (hi - lo)).clamp(0.0, 1.0)
            };
            sum += (c.normal + c.friction) * w;
        }
        sum
    }

    /// Everything at the end of the run.
    #[must_use]
    pub fn summary(&self) -> MetricsSummary {
        MetricsSummary {
            last: self.out,
            elapsed: self.elapsed,
            colon_length: self.colon_length,
            loops: self.loops.clone(),
            loop_time: self.loop_time,
            max_excess: self.max_excess,
            paradoxical_times: self.paradoxical_times.clone(),
            min_advance_ratio: self.min_ratio.unwrap_or(self.out.advance_ratio),
            peak_push_time: self.peak_push_time,
            peak_pull_time: self.peak_pull_time,
            wall_warnings: self.warnings.clone(),
            perforation_risks: self.perforations.clone(),
            pain: self.pain.clone(),
            pain_peak: self.pain_peak,
            spec: self.spec.clone(),
        }
    }
}

fn fraction(part: f64, whole: f64) -> f64 {
    if whole > 0.0 {
        part / whole
    } else {
        0.0
    }
}

/// Mean of |f| over a step where f varies linearly from `a` to `b`.
fn abs_mean(a: f64, b: f64) -> f64 {
    if a * b >= 0.0 {
        0.5 * (a.abs() + b.abs())
    } else {
        0.5 * (a * a + b * b) / (a.abs() + b.abs())
    }
}

/// Fraction of a step where f varies linearly from `a` to `b` with f > `thr`.
fn time_above(a: f64, b: f64, thr: f64) -> f64 {
    match (a > thr, b > thr) {
        (true, true) => 1.0,
        (false, false) => 0.0,
        (true, false) => (a - thr) / (a - b),
        (false, true) => (b - thr) / (b - a),
    }
}

/// Turning angle between two directions [rad] (accurate for small angles).
fn angle(a: &V3, b: &V3) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// Total turning ∫|κ|ds of the scope inside the body: the turning angles at the nodes beyond
/// scope length `entry` from the handle (the anus).
fn scope_turning(nodes: &[V3], xi: &[f64], entry: f64) -> f64 {
    let n = nodes.len().min(xi.len());
    let mut sum = 0.0;
    for i in 1..n.saturating_sub(1) {
        if xi[i] > entry {
            sum += angle(&(nodes[i] - nodes[i - 1]), &(nodes[i + 1] - nodes[i]));
        }
    }
    sum
}

/// Total turning of the centreline polyline `pts` (arc lengths `s`) over (0, s_tip).
fn centreline_turning(pts: &[V3], s: &[f64], s_tip: f64) -> f64 {
    let mut sum = 0.0;
    for k in 1..pts.len().saturating_sub(1) {
        if s[k] >= s_tip {
            break;
        }
        if s[k] > 0.0 {
            sum += angle(&(pts[k] - pts[k - 1]), &(pts[k + 1] - pts[k]));
        }
    }
    sum
}

/// Writhe of the segments of the polyline `nodes` that start beyond scope length `entry`
/// (Gauss double integral, each segment pair's exact solid angle; Klenin and Langowski 2000).
#[must_use]
pub fn writhe(nodes: &[V3], xi: &[f64], entry: f64) -> f64 {
    let n = nodes.len().min(xi.len());
    let first = (0..n).find(|&i| xi[i] >= entry).unwrap_or(n);
    let mut sum = 0.0;
    for i in first..n.saturating_sub(1) {
        for j in i + 2..n - 1 {
            sum += pair_solid_angle(&nodes[i], &nodes[i + 1], &nodes[j], &nodes[j + 1]);
        }
    }
    sum / (2.0 * std::f64::consts::PI)
}

/// Signed solid angle Ω of segment pair (p1p2, p3p4): the Gauss integral of the pair times
/// 4π.
fn pair_solid_angle(p1: &V3, p2: &V3, p3: &V3, p4: &V3) -> f64 {
    let (r13, r14, r23, r24) = (p3 - p1, p4 - p1, p3 - p2, p4 - p2);
    let unit = |v: V3| {
        let l = v.norm();
        (l > 1e-300).then(|| v / l)
    };
    let (Some(n1), Some(n2), Some(n3), Some(n4)) = (
        unit(r13.cross(&r14)),
        unit(r14.cross(&r24)),
        unit(r24.cross(&r23)),
        unit(r23.cross(&r13)),
    ) else {
        return 0.0;
    };
    let asin = |x: f64| x.clamp(-1.0, 1.0).asin();
    let omega = asin(n1.dot(&n2)) + asin(n2.dot(&n3)) + asin(n3.dot(&n4)) + asin(n4.dot(&n1));
    let sign = (p4 - p3).cross(&(p2 - p1)).dot(&r13);
    if sign > 0.0 {
        omega
    } else if sign < 0.0 {
        -omega
    } else {
        0.0
    }
}

/// Next loop state from the excess length, the extra turning [rad] and the writhe, with
/// hysteresis: a state is kept until its quantities fall below the release fraction.
fn classify(sp: &MetricsSpec, now: LoopState, excess: f64, wr: f64) -> LoopState {
    let rel = sp.loop_release;
    let alpha_on = wr.abs() >= sp.alpha_writhe;
    let alpha_hold = wr.abs() >= rel * sp.alpha_writhe;
    let n_on = excess >= sp.loop_excess;
    let n_hold = excess >= rel * sp.loop_excess;
    match now {
        _ if alpha_on => LoopState::Alpha,
        LoopState::Alpha if alpha_hold => LoopState::Alpha,
        LoopState::None if n_on => LoopState::N,
        LoopState::N | LoopState::Alpha if n_hold => LoopState::N,
        _ => LoopState::None,
    }
}

/// Largest tether stretch [m] and summed tether force [N] of colon positions `y`.
fn tether_load(b: &ColonBody, y: &[V3]) -> (f64, f64) {
    let mut stretch = 0.0f64;
    let mut force = 0.0;
    for i in 0..b.n_nodes() {
        if b.tether_k[i] > 0.0 {
            let d = (y[i] - b.rest[i]).norm();
            stretch = stretch.max(d);
            force += b.tether_k[i] * d;
        }
    }
    (stretch, force)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::outputs::ContactOutput;
    use crate::scenario::{CentrelineSpec, ColonSpec, RadiusSpec};
    use std::f64::consts::PI;

    /// A straight tube along x from the anus (x = 0), `len` long.
    fn straight_tube(len: f64) -> Tube {
        tube(CentrelineSpec::Straight { length: len })
    }

    /// A tube of 2 cm lumen radius along `centreline`.
    fn tube(centreline: CentrelineSpec) -> Tube {
        let spec = ColonSpec {
            centreline,
            radius: RadiusSpec::Constant { value: 0.02 },
            cap: true,
            guide_clearance: 5e-4,
            funnel_length: 0.02,
            sample_spacing: 1e-3,
            body: None,
            segments: Vec::new(),
        };
        Tube::new(&spec, 0.006, 2.0)
    }

    /// Outputs of a scope with nodes `nodes` at time `t`, insertion depth `depth`, handle force
    /// `f`, no contacts.
    fn outputs(t: f64, nodes: &[V3], depth: f64, f: f64) -> StepOutputs {
        StepOutputs {
            time: t,
            nodes: nodes.to_vec(),
            tip_position: *nodes.last().unwrap(),
            insertion_depth: depth,
            handle_force: f,
            ..StepOutputs::default()
        }
    }

    /// Rest lengths of the polyline `nodes` (its chords).
    fn chords(nodes: &[V3]) -> Vec<f64> {
        nodes.windows(2).map(|w| (w[1] - w[0]).norm()).collect()
    }

    /// A straight scope of `n` segments of length `l` along x with the tip at x = `depth`.
    fn straight_scope(n: usize, l: f64, depth: f64) -> Vec<V3> {
        (0..=n)
            .map(|i| V3::new(depth - (n - i) as f64 * l, 0.0, 0.0))
            .collect()
    }

    #[test]
    fn every_field_has_a_value_and_the_integers_are_whole() {
        let o = MetricsOutputs {
            loop_state: LoopState::Alpha,
            loop_count: 3,
            advancing: true,
            ..MetricsOutputs::default()
        };
        for (k, f) in METRIC_FIELDS.iter().enumerate() {
            let v = o.value(k);
            assert!(v.is_finite(), "{}", f.name);
            if f.integer {
                assert_eq!(v, v.round(), "{}", f.name);
            }
        }
        assert!(o.value(METRIC_FIELDS.len()).is_nan());
        assert_eq!((o.value(8), o.value(9), o.value(4)), (2.0, 3.0, 1.0));
    }

    #[test]
    fn straight_scope_in_a_straight_tube_advances_one_to_one_without_a_loop() {
        let tube = straight_tube(1.0);
        let (n, l) = (20, 0.025);
        let first = outputs(0.0, &straight_scope(n, l, 0.1), 0.1, 0.0);
        let mut m = Metrics::new(&MetricsSpec::default(), &vec![l; n], &tube, &first);
        for k in 1..=40 {
            let t = 0.1 * k as f64;
            let d = 0.1 + 0.005 * k as f64;
            m.update(&tube, None, &outputs(t, &straight_scope(n, l, d), d, 1.0));
        }
        let o = m.outputs();
        assert!(o.advancing);
        assert!((o.advance_ratio - 1.0).abs() < 1e-9, "{}", o.advance_ratio);
        assert!(o.loop_excess.abs() < 1e-9, "{}", o.loop_excess);
        assert!(o.writhe.abs() < 1e-9, "{}", o.writhe);
        assert!(o.extra_turning.abs() < 1e-9, "{}", o.extra_turning);
        assert_eq!(o.loop_state, LoopState::None);
        assert_eq!((o.loop_count, o.paradoxical_count), (0, 0));
        assert!((o.tip_arc - 0.3).abs() < 1e-9 && (o.arc_reached - 0.3).abs() < 1e-9);
        assert_eq!(o.time_to_cecum, -1.0);
        // Held still: the ratio is held, no longer live.
        for k in 41..=80 {
            let t = 0.1 * k as f64;
            m.update(
                &tube,
                None,
                &outputs(t, &straight_scope(n, l, 0.3), 0.3, 1.0),
            );
        }
        let o = m.outputs();
        assert!(!o.advancing);
        assert!((o.advance_ratio - 1.0).abs() < 1e-9);
    }

    /// The scope of a planar U/N-shaped excursion: straight along x to the anus, then a
    /// sine bump y = A sin(π (x − a)/w) over x ∈ [a, a + w], then straight to the tip at
    /// x = `tip`, resampled at arc-length spacing `ds`. Returns the nodes and the insertion
    /// depth (the polyline length beyond x = 0).
    fn n_shape(amp: f64, a: f64, w: f64, tip: f64, guide: f64, ds: f64) -> (Vec<V3>, f64) {
        let y = |x: f64| {
            if x > a && x < a + w {
                amp * (PI * (x - a) / w).sin()
            } else {
                0.0
            }
        };
        // Fine polyline, then resampling by arc length.
        let fine: Vec<V3> = (0..=200_000)
            .map(|k| {
                let x = -guide + (tip + guide) * k as f64 / 200_000.0;
                V3::new(x, y(x), 0.0)
            })
            .collect();
        let mut nodes = vec![fine[0]];
        let mut acc = 0.0;
        let mut depth = 0.0;
        for p in fine.windows(2) {
            let d = (p[1] - p[0]).norm();
            acc += d;
            if p[1].x > 0.0 {
                depth += d;
            }
            if acc >= ds {
                nodes.push(p[1]);
                acc = 0.0;
            }
        }
        if acc > 0.5 * ds {
            nodes.push(*fine.last().unwrap());
        } else {
            *nodes.last_mut().unwrap() = *fine.last().unwrap();
        }
        (nodes, depth)
    }

    #[test]
    fn planar_n_shape_with_extra_length_is_an_n_loop_with_zero_writhe() {
        let tube = straight_tube(1.0);
        let (nodes, depth) = n_shape(0.1, 0.05, 0.3, 0.4, 0.3, 0.01);
        let rest = chords(&nodes);
        let total: f64 = rest.iter().sum();
        // Start: the same scope lying straight, tip at x = 0.3 (in the tube, no excess).
        let straight: Vec<V3> = (0..nodes.len())
            .map(|i| V3::new(0.3 - total + rest[..i].iter().sum::<f64>(), 0.0, 0.0))
            .collect();
        let first = outputs(0.0, &straight, 0.3, 0.0);
        let mut m = Metrics::new(&MetricsSpec::default(), &rest, &tube, &first);
        m.update(&tube, None, &outputs(0.1, &nodes, depth, 5.0));
        let o = m.outputs();
        // Excess: the polyline length inside minus the tip's arc length 0.4 (the chords
        // lose a little against the curve: ≤ 1 mm at 1 cm spacing).
        assert!(
            (o.loop_excess - (depth - 0.4)).abs() < 1e-3,
            "{} vs {}",
            o.loop_excess,
            depth - 0.4
        );
        assert!(o.loop_excess > 0.06, "{}", o.loop_excess);
        // Turning of the bump: four turns of atan(A π / w) each (the two kinks and the
        // two slopes' swing), within the polyline's resolution.
        let expect = 4.0 * (0.1 * PI / 0.3f64).atan();
        assert!(
            (o.extra_turning - expect).abs() < 0.05 * expect,
            "{} vs {expect}",
            o.extra_turning
        );
        assert!(o.writhe.abs() < 1e-9, "{}", o.writhe);
        assert_eq!(o.loop_state, LoopState::N);
        assert_eq!(o.loop_count, 1);
        // Straightened: the loop ends (and with it the episode).
        let tip = 0.4;
        m.update(
            &tube,
            None,
            &outputs(
                0.2,
                &straight
                    .iter()
                    .map(|p| p + V3::new(tip - 0.3, 0.0, 0.0))
                    .collect::<Vec<_>>(),
                tip,
                5.0,
            ),
        );
        let s = m.summary();
        assert_eq!(s.last.loop_state, LoopState::None);
        assert_eq!(s.loops.len(), 1);
        assert_eq!(s.loops[0].kind, LoopState::N);
        assert_eq!((s.loops[0].start, s.loops[0].end), (0.1, 0.2));
        assert!((s.loops[0].max_excess - (depth - 0.4)).abs() < 1e-3);
        assert!((s.last.loop_time_fraction - 0.5).abs() < 1e-12);
    }

    /// The same N shape in a tortuous lumen: a zigzag centreline (±2 mm every 1 cm) turns
    /// ~0.76 rad per centimetre, far more than the scope, so the extra turning is large and
    /// negative; the excess length alone (the zigzag's arc factor cancels in the start
    /// offset, to its 8 mm change over the 10 cm advance) makes it an N-loop.
    #[test]
    fn an_n_loop_in_a_tortuous_lumen_is_told_by_its_excess_length_not_its_turning() {
        let points: Vec<[f64; 3]> = (0..=100)
            .map(|k| {
                [
                    0.01 * k as f64,
                    if k % 2 == 0 { 0.002 } else { -0.002 },
                    0.0,
                ]
            })
            .collect();
        let tube = tube(CentrelineSpec::Polyline { points });
        let (nodes, depth) = n_shape(0.1, 0.05, 0.3, 0.4, 0.3, 0.01);
        let rest = chords(&nodes);
        let total: f64 = rest.iter().sum();
        let straight: Vec<V3> = (0..nodes.len())
            .map(|i| V3::new(0.3 - total + rest[..i].iter().sum::<f64>(), 0.0, 0.0))
            .collect();
        let mut m = Metrics::new(
            &MetricsSpec::default(),
            &rest,
            &tube,
            &outputs(0.0, &straight, 0.3, 0.0),
        );
        m.update(&tube, None, &outputs(0.1, &nodes, depth, 5.0));
        let o = m.outputs();
        let factor = (1.0f64 + 0.4f64.powi(2)).sqrt();
        let expect = depth - 0.3 - (factor * 0.1);
        assert!(
            (o.loop_excess - expect).abs() < 2e-3,
            "{} vs {expect}",
            o.loop_excess
        );
        assert!(o.extra_turning < -10.0, "{}", o.extra_turning);
        assert_eq!(o.loop_state, LoopState::N);
    }

    /// A prolate cycloid x = t − b sin t, y = −b cos t (b = 2: one loop about t = 0 for
    /// t ∈ [−π, π]), lifted by z = ε t so that it passes over itself, with straight tails of
    /// length `tail` along x at both ends.
    fn alpha_curve(eps: f64, tail: f64, n: usize) -> Vec<V3> {
        let b = 2.0;
        let c = |t: f64| V3::new(t - b * t.sin(), -b * t.cos(), eps * t);
        let mut p = vec![c(-PI) - V3::new(tail, 0.0, eps * tail / 3.0)];
        p.extend((0..=n).map(|k| c(-PI + 2.0 * PI * k as f64 / n as f64)));
        p.push(c(PI) + V3::new(tail, 0.0, eps * tail / 3.0));
        p
    }

    #[test]
    fn a_loop_crossing_itself_has_writhe_one_and_is_an_alpha_loop() {
        let nodes = alpha_curve(0.02, 5.0, 400);
        let xi: Vec<f64> = std::iter::once(0.0)
            .chain(chords(&nodes).iter().scan(0.0, |a, l| {
                *a += l;
                Some(*a)
            }))
            .collect();
        let wr = writhe(&nodes, &xi, 0.0);
        assert!((wr.abs() - 1.0).abs() < 0.1, "writhe {wr}");
        // Mirrored lift (the other strand on top): the opposite sign.
        let mirrored: Vec<V3> = nodes.iter().map(|p| V3::new(p.x, p.y, -p.z)).collect();
        assert!((writhe(&mirrored, &xi, 0.0) + wr).abs() < 1e-9);
        // Converged with the discretization.
        let coarse = alpha_curve(0.02, 5.0, 100);
        let xc: Vec<f64> = std::iter::once(0.0)
            .chain(chords(&coarse).iter().scan(0.0, |a, l| {
                *a += l;
                Some(*a)
            }))
            .collect();
        assert!((writhe(&coarse, &xc, 0.0) - wr).abs() < 0.02);
        // The tracker classifies it as an alpha loop.
        let scale = 0.05; // a loop of ~20 cm in a 2 m tube
        let scope: Vec<V3> = nodes.iter().map(|p| (p - nodes[0]) * scale).collect();
        let tube = straight_tube(2.0);
        let rest = chords(&scope);
        let len: f64 = rest.iter().sum();
        let first = outputs(
            0.0,
            &straight_scope(rest.len(), len / rest.len() as f64, len),
            len,
            0.0,
        );
        let mut m = Metrics::new(&MetricsSpec::default(), &rest, &tube, &first);
        m.update(&tube, None, &outputs(0.1, &scope, len, 0.0));
        let o = m.outputs();
        assert!((o.writhe.abs() - 1.0).abs() < 0.1, "{}", o.writhe);
        assert_eq!(o.loop_state, LoopState::Alpha);
        assert_eq!(m.summary().loops[0].kind, LoopState::Alpha);
    }

    /// A uniform line load `q` [N/m] (along y) on every slot of a scope of `n` equal segments
    /// of total length `len` (each slot carries q times its tributary length; the cap none).
    fn line_load(n: usize, len: f64, q: f64) -> (Vec<f64>, StepOutputs) {
        let l = len / n as f64;
        let rest = vec![l; n];
        let mut contacts = Vec::new();
        for i in 0..=n {
            let trib = if i == 0 || i == n { 0.25 * l } else { 0.5 * l };
            contacts.push((i as f64, trib));
        }
        for j in 0..n {
            contacts.push((j as f64 + 0.5, 0.5 * l));
        }
        contacts.push((n as f64, 0.0));
        let contacts = contacts
            .into_iter()
            .map(|(at, trib)| ContactOutput {
                at,
                normal: V3::new(0.0, q * trib, 0.0),
                normal_force: q * trib,
                active: true,
                s: 0.2,
                ..ContactOutput::default()
            })
            .collect();
        let nodes = straight_scope(n, l, len);
        let mut o = outputs(0.1, &nodes, len, 0.0);
        o.contacts = contacts;
        (rest, o)
    }

    #[test]
    fn patch_force_of_a_line_load_does_not_depend_on_the_segment_count() {
        let tube = straight_tube(2.0);
        let (q, len) = (200.0, 1.0);
        let patch = MetricsSpec::default().patch_length;
        let mut slot_max = Vec::new();
        for n in [10, 25, 40, 100, 400] {
            let (rest, o) = line_load(n, len, q);
            let first = outputs(0.0, &o.nodes, len, 0.0);
            let mut m = Metrics::new(&MetricsSpec::default(), &rest, &tube, &first);
            m.update(&tube, None, &o);
            let f = m.outputs().wall_patch_force;
            assert!((f - q * patch).abs() < 0.05 * q * patch, "n = {n}: {f} N");
            slot_max.push(
                o.contacts
                    .iter()
                    .map(|c| c.normal_force)
                    .fold(0.0, f64::max),
            );
        }
        // A per-slot force does not converge: it falls with the segment length.
        assert!(slot_max[0] > 30.0 * slot_max[4]);
    }

    #[test]
    fn cap_force_counts_with_the_tip_and_episodes_are_counted_once() {
        let tube = straight_tube(2.0);
        let (rest, mut o) = line_load(40, 1.0, 0.0);
        let first = outputs(0.0, &o.nodes, 1.0, 0.0);
        let mut m = Metrics::new(&MetricsSpec::default(), &rest, &tube, &first);
        // 10 N on the cap plus 6 N on the tip node: 16 N on the tip patch (> 14 N warning).
        let cap = o.contacts.len() - 1;
        let tip = 40;
        o.contacts[cap].normal = V3::new(10.0, 0.0, 0.0);
        o.contacts[tip].normal = V3::new(6.0, 0.0, 0.0);
        for k in 0..3 {
            o.time = 0.1 * (k + 1) as f64;
            m.update(&tube, None, &o);
        }
        assert!((m.outputs().wall_patch_force - 16.0).abs() < 1e-12);
        let s = m.summary();
        assert_eq!((s.wall_warnings.count, s.perforation_risks.count), (1, 0));
        assert!((s.wall_warnings.first - 0.1).abs() < 1e-12);
        o.contacts[cap].normal = V3::new(50.0, 0.0, 0.0);
        o.time = 0.4;
        m.update(&tube, None, &o);
        o.contacts[cap].normal = V3::zeros();
        o.contacts[tip].normal = V3::zeros();
        o.time = 0.5;
        m.update(&tube, None, &o);
        o.contacts[cap].normal = V3::new(20.0, 0.0, 0.0);
        o.time = 0.6;
        m.update(&tube, None, &o);
        let s = m.summary();
        assert_eq!((s.wall_warnings.count, s.perforation_risks.count), (2, 1));
        assert!((s.perforation_risks.max - 56.0).abs() < 1e-12);
        assert!((s.perforation_risks.first - 0.4).abs() < 1e-12);
    }

    #[test]
    fn push_above_threshold_is_time_weighted() {
        let tube = straight_tube(1.0);
        let nodes = straight_scope(10, 0.05, 0.2);
        let rest = vec![0.05; 10];
        // A ramp F = 20 t over 1 s: above 9.8 N for 51 % of the time, whatever the sampling.
        for dt in [0.1, 0.013] {
            let mut m = Metrics::new(
                &MetricsSpec::default(),
                &rest,
                &tube,
                &outputs(0.0, &nodes, 0.2, 0.0),
            );
            let steps = (1.0f64 / dt).round() as usize;
            for k in 1..=steps {
                let t = if k == steps { 1.0 } else { k as f64 * dt };
                m.update(&tube, None, &outputs(t, &nodes, 0.2, 20.0 * t));
            }
            let o = m.outputs();
            assert!(
                (o.push_over_fraction - 0.51).abs() < 1e-12,
                "{}",
                o.push_over_fraction
            );
            assert!((o.mean_force - 10.0).abs() < 1e-12);
            assert!((o.peak_push - 20.0).abs() < 1e-12);
        }
        // 15 N for 0.1 s in 10 steps, then 5 N for 0.9 s in one step: time-weighted, not
        // per sample (10 of 11 samples are above).
        let mut m = Metrics::new(
            &MetricsSpec::default(),
            &rest,
            &tube,
            &outputs(0.0, &nodes, 0.2, 15.0),
        );
        for k in 1..=10 {
            m.update(&tube, None, &outputs(0.01 * k as f64, &nodes, 0.2, 15.0));
        }
        m.update(&tube, None, &outputs(0.101, &nodes, 0.2, 5.0));
        m.update(&tube, None, &outputs(1.001, &nodes, 0.2, 5.0));
        let expect = (0.1 + 0.001 * (15.0 - 9.8) / 10.0) / 1.001;
        assert!((m.outputs().push_over_fraction - expect).abs() < 1e-12);
        // Pull and torque.
        let mut o = outputs(1.1, &nodes, 0.2, -7.0);
        o.handle_torque = -0.8;
        m.update(&tube, None, &o);
        let o = m.outputs();
        assert_eq!((o.peak_pull, o.peak_torque), (7.0, 0.8));
    }

    #[test]
    fn paradoxical_motion_is_counted_per_onset() {
        let tube = straight_tube(1.0);
        let (n, l) = (10, 0.05);
        let rest = vec![l; n];
        let mut m = Metrics::new(
            &MetricsSpec::default(),
            &rest,
            &tube,
            &outputs(0.0, &straight_scope(n, l, 0.2), 0.2, 0.0),
        );
        // The shaft goes in 3 cm while the tip slides back 1.5 cm (the nodes as a rigid line
        // whose tip retreats: the polyline is only read for the tip and the loop shape).
        for k in 1..=30 {
            let t = 0.05 * k as f64;
            let depth = 0.2 + 0.001 * k as f64;
            let tip = 0.2 - 0.0005 * k as f64;
            m.update(
                &tube,
                None,
                &outputs(t, &straight_scope(n, l, tip), depth, 0.0),
            );
        }
        let s = m.summary();
        assert_eq!(s.last.paradoxical_count, 1);
        assert!(
            (s.last.advance_ratio + 0.5).abs() < 1e-9,
            "{}",
            s.last.advance_ratio
        );
        assert_eq!(s.paradoxical_times.len(), 1);
    }
}
