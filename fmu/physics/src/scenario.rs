//! Scenario files (TOML): scope, colon, contact law, drive program, run control.
//!
//! All quantities are SI (m, s, N, rad, kg). Every table denies unknown fields, and
//! [`Scenario::validate`] rejects out-of-range values with an error that names the
//! field, the value and the allowed range. See `fmu/physics/scenarios/fig12.toml`
//! for a documented example (it is the embedded default scenario).

use serde::{Deserialize, Serialize};

use crate::anatomy::{self, AnatomyError, Format, ImportOptions, Problem, Units};
use crate::error::ScenarioError;
pub use crate::metrics::MetricsSpec;
use crate::schedule::Schedule;

/// The VES paper's Fig. 12 scenario (embedded; the FMU's default scenario).
pub const FIG12_SCENARIO_TOML: &str = include_str!("../scenarios/fig12.toml");

/// The main job: a scripted expert colonoscopy of an adult colon (`ves run` without a
/// scenario).
pub const ADULT_SCENARIO_TOML: &str = include_str!("../scenarios/adult_colonoscopy.toml");

/// The novice of the adult colonoscopy: an overlay on [`ADULT_SCENARIO_TOML`] whose
/// top-level keys and tables replace the adult case's.
pub const ADULT_NOVICE_OVERLAY_TOML: &str = include_str!("../scenarios/adult_novice.toml");

/// The embedded cases by name, with a one-line description; the first is the main job.
pub const CASES: &[(&str, &str)] = &[
    (
        "adult",
        "scripted expert colonoscopy to the cecum: 1.69 m colonoscope, 1.47 m deformable adult colon (the main job)",
    ),
    (
        "adult_novice",
        "the adult colon with a novice's steady push, no steering, torque or loop reduction",
    ),
    (
        "fig12",
        "the VES paper's Fig. 12: a 5-link scope pushed by a constant thrust into a cubic-parabola colon",
    ),
];

/// Largest number of elements of a deformable colon.
pub const MAX_COLON_ELEMENTS: usize = 4000;

/// A complete simulation scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Free text shown in summaries.
    #[serde(default)]
    pub name: String,
    /// Simulated duration [s].
    pub duration: f64,
    /// Internal (physics) time step [s].
    pub internal_step: f64,
    /// `quasi_static` (the paper's eq. 7: inertia dropped, viscous term kept) or `dynamic`.
    #[serde(default)]
    pub mode: ModelMode,
    /// Planar mode: every node of the scope (but the handle, pinned laterally anyway) and of
    /// a deformable colon moves in the x–y plane only (the second source document's SPACAR
    /// setup); the rolls stay free.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub planar: bool,
    pub scope: ScopeSpec,
    pub colon: ColonSpec,
    pub contact: ContactSpec,
    pub drive: DriveSpec,
    /// Gravity vector [m/s²] (the G(q) term of eq. 7); acts only if `scope.mass_per_length > 0`.
    #[serde(default = "default_gravity")]
    pub gravity: [f64; 3],
    #[serde(default)]
    pub solver: SolverSpec,
    #[serde(default)]
    pub output: OutputSpec,
    /// Thresholds of the trainee metrics ([`crate::metrics`]); every one has a default.
    #[serde(default, skip_serializing_if = "MetricsSpec::is_default")]
    pub metrics: MetricsSpec,
}

fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

/// Quasi-static (eq. 7) or dynamic (eq. 3 with lumped mass) time stepping.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelMode {
    #[default]
    QuasiStatic,
    Dynamic,
}

/// The endoscope: a chain of segments, numbered from the handle (root) to the tip.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScopeSpec {
    /// Working length [m] (handle to tip).
    pub length: f64,
    /// Number of segments (links); nodes = segments + 1.
    pub segments: usize,
    /// Ratio root-segment length / tip-segment length (1 = uniform; the paper grows links
    /// from tip to root, so values ≥ 1 are typical). Lengths form a geometric progression.
    #[serde(default = "one")]
    pub grading: f64,
    /// Outer radius [m].
    pub radius: f64,
    /// Flexural rigidity EI of the shaft [N·m²].
    pub bending_stiffness: f64,
    /// Torsional rigidity GJ [N·m²/rad].
    pub torsional_stiffness: f64,
    /// Axial rigidity EA [N]; large values approximate an inextensible scope.
    pub axial_stiffness: f64,
    /// Bending viscosity [N·m²·s] (moment = this × curvature rate).
    pub bending_damping: f64,
    /// Torsional viscosity [N·m²·s/rad].
    #[serde(default)]
    pub torsional_damping: f64,
    /// Axial viscosity [N·s].
    #[serde(default)]
    pub axial_damping: f64,
    /// Translational viscous drag per unit length [N·s/m²] (lubricated lumen).
    pub drag: f64,
    /// Roll viscous drag per unit length [N·m·s/(rad·m)].
    pub roll_drag: f64,
    /// Mass per unit length [kg/m] (0 = massless: no gravity; not allowed in dynamic mode).
    #[serde(default)]
    pub mass_per_length: f64,
    /// Distal bending section with its own EI and the tip-angulation rest curvature.
    #[serde(default)]
    pub bending_section: Option<BendingSectionSpec>,
    /// Handle "up" direction (defines the material frame for up/down angulation).
    #[serde(default = "default_up")]
    pub up: [f64; 3],
}

fn one() -> f64 {
    1.0
}
fn default_up() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

/// The distal bending section of a colonoscope.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BendingSectionSpec {
    /// Length from the tip [m].
    pub length: f64,
    /// Flexural rigidity EI of the bending section [N·m²].
    pub bending_stiffness: f64,
    /// Largest up/down angulation either way [rad] (the wheel's stop; adult colonoscopes:
    /// 180° up and down). Absent: unlimited. Drive programs beyond it are rejected.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_up_down: Option<f64>,
    /// Largest left/right angulation either way [rad] (adult colonoscopes: 160°).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_left_right: Option<f64>,
}

/// The colon: a tube around a centreline, entered through a straight guide.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColonSpec {
    /// The centreline S(r) = 0 (eq. 5). It starts at the anus; the insertion axis is its
    /// initial tangent.
    pub centreline: CentrelineSpec,
    /// Lumen radius R = φ(s) (eq. 6), s = arc length from the anus [m]. May be left out with
    /// a `kind = "anatomy"` centreline: the radius then comes from the same file.
    #[serde(default = "anatomy_radius")]
    pub radius: RadiusSpec,
    /// Named stretches of the colon by arc length (`[[colon.segments]]`), which the anchors
    /// and tethers of `[colon.body]` may name instead of a node or an arc-length range.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub segments: Vec<SegmentSpec>,
    /// Close the far end with a flat cap (the cecum).
    #[serde(default = "yes")]
    pub cap: bool,
    /// Radial clearance of the straight, frictionless guide outside the body [m].
    #[serde(default = "default_clearance")]
    pub guide_clearance: f64,
    /// Length over which the guide widens to the lumen radius inside the anus [m].
    #[serde(default = "default_funnel")]
    pub funnel_length: f64,
    /// Spacing of the polyline sampled from analytic centrelines [m].
    #[serde(default = "default_sample")]
    pub sample_spacing: f64,
    /// A deformable, anchored colon: the centreline becomes a chain of beam elements that
    /// moves under the contact forces (see [`crate::colon_body`]). Absent: a rigid tube.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body: Option<ColonBodySpec>,
}

fn anatomy_radius() -> RadiusSpec {
    RadiusSpec::Anatomy
}

/// A named stretch of the colon: rest arc length from the anus in [s_from, s_to] [m].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentSpec {
    /// Unique name (`rectum`, `sigmoid`, …).
    pub name: String,
    pub s_from: f64,
    pub s_to: f64,
}

/// The deformable colon centreline: `elements` beam elements of equal rest length along the
/// centreline, carrying the lumen radius of their material arc length.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColonBodySpec {
    /// Number of beam elements along the colon.
    pub elements: usize,
    /// Axial rigidity EA [N] (stretched).
    pub axial_stiffness: f64,
    /// Axial rigidity of a shortened colon [N]: the wall pleats (folds) under axial
    /// compression and shortens at a small fraction of the force that stretches it, which is
    /// what lets a withdrawal gather a mobile segment onto the scope. Absent: equal to
    /// `axial_stiffness`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub compression_stiffness: Option<f64>,
    /// Flexural rigidity EI [N·m²].
    pub bending_stiffness: f64,
    /// Mass per unit length [kg/m] (lumped at the nodes; inertia in dynamic mode, weight
    /// under gravity).
    #[serde(default)]
    pub mass_per_length: f64,
    /// Viscous drag of the surroundings per unit length [N·s/m²] (required > 0 in
    /// quasi-static mode, where it is the colon's only rate term besides the dampings).
    #[serde(default)]
    pub drag: f64,
    /// Axial viscosity [N·s] (axial force per unit strain rate).
    #[serde(default)]
    pub axial_damping: f64,
    /// Bending viscosity [N·m²·s] (moment per unit curvature rate).
    #[serde(default)]
    pub bending_damping: f64,
    /// Fixed nodes (by index or arc-length range). The first node (the anus) must be fixed.
    #[serde(default)]
    pub anchors: Vec<AnchorSpec>,
    /// Spring–damper tethers (mesentery) pulling nodes toward their rest positions.
    #[serde(default)]
    pub tethers: Vec<TetherSpec>,
}

/// Fixed colon nodes: node `node`, every node with rest arc length in [s_from, s_to], or every
/// node of the named `segment` (one of `colon.segments`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnchorSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub node: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub s_from: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub s_to: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub segment: Option<String>,
}

/// A tether toward the rest position: on node `node` with `stiffness` [N/m] and `damping`
/// [N·s/m], or on every node with rest arc length in [s_from, s_to] (or of the named
/// `segment`) with `stiffness_per_length` [N/m²] and `damping_per_length` [N·s/m²] times the
/// node's tributary length of colon. Tethers on the same node add up.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TetherSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub node: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub s_from: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub s_to: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub segment: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness_per_length: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_per_length: Option<f64>,
}

fn yes() -> bool {
    true
}
fn default_clearance() -> f64 {
    5e-4
}
fn default_funnel() -> f64 {
    0.02
}
fn default_sample() -> f64 {
    2e-3
}

/// Centreline shapes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum CentrelineSpec {
    /// The paper's cubic parabola: y = coefficient·x³ for 0 ≤ x ≤ length_x (in the x–y plane),
    /// followed by an optional straight run `tail` along the end tangent.
    CubicParabola {
        length_x: f64,
        coefficient: f64,
        #[serde(default)]
        tail: f64,
    },
    /// Straight line of the given length along +x.
    Straight { length: f64 },
    /// Polyline through the points [m] (first point = anus).
    Polyline { points: Vec<[f64; 3]> },
    /// Centripetal Catmull–Rom spline through the points [m].
    Spline { points: Vec<[f64; 3]> },
    /// Straight `lead` along +x, then a circular arc of `radius` turning by `angle` [rad] in
    /// the x–y plane, then a straight `tail`.
    Arc {
        #[serde(default)]
        lead: f64,
        radius: f64,
        angle: f64,
        #[serde(default)]
        tail: f64,
    },
    /// Helix around +x: `radius`, `pitch` [m/turn], `turns`, after a straight `lead`.
    Helix {
        #[serde(default)]
        lead: f64,
        radius: f64,
        pitch: f64,
        turns: f64,
    },
    /// A patient centreline with its lumen radius from a file (`.csv`, `.json` or VTK `.vtp`;
    /// formats in [`crate::anatomy`]), in `units` (`m` or `mm`; a JSON file may carry its
    /// own), optionally smoothed (Gaussian of standard deviation `smoothing` [m] in arc
    /// length) and resampled at `spacing` [m]. [`Scenario::resolve_files`] reads it and puts
    /// the explicit `curve` (`spline`, default, or `polyline`) in its place, and a radius
    /// `table` in place of `radius = { kind = "anatomy" }` (the default with this kind), so a
    /// resolved scenario is self-contained. [`crate::Simulation::new`] refuses an unresolved
    /// one.
    Anatomy {
        /// File name; relative names are resolved by the caller's reader (the `ves` CLI and
        /// the FMU: relative to the scenario file's directory).
        file: String,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        units: Option<Units>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        spacing: Option<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        smoothing: Option<f64>,
        #[serde(default, skip_serializing_if = "is_default")]
        curve: AnatomyCurve,
    },
}

/// The explicit centreline an anatomy file resolves to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AnatomyCurve {
    /// `kind = "spline"` through the (processed) points.
    #[default]
    Spline,
    /// `kind = "polyline"` through the (processed) points.
    Polyline,
}

/// Lumen radius profile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum RadiusSpec {
    Constant {
        value: f64,
    },
    /// Piecewise linear in arc length `s` [m], held constant outside.
    Table {
        s: Vec<f64>,
        value: Vec<f64>,
    },
    /// The lumen radius of a `kind = "anatomy"` centreline's file (replaced by a `table` when
    /// the file is resolved).
    Anatomy,
}

/// Contact law (eqs. 8–11), per metre of scope: see [`crate::contact::law`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    /// Wall elasticity K_d per metre of scope in contact [N/m²] (force per unit length per
    /// unit penetration).
    pub wall_stiffness: f64,
    /// Wall viscosity D_d per metre of scope in contact [N·s/m²].
    pub wall_damping: f64,
    /// Static friction coefficient μ_s (governs stick).
    pub mu_static: f64,
    /// Kinetic friction coefficient μ_d (sliding force), μ_d ≤ μ_s.
    pub mu_kinetic: f64,
    /// Stiffness of the frictionless guide outside the body per metre of scope [N/m²].
    #[serde(default = "default_guide_stiffness")]
    pub guide_stiffness: f64,
    /// Stiffness of the cecum cap against the tip's end face (a point contact) [N/m].
    #[serde(default = "default_cap_stiffness")]
    pub cap_stiffness: f64,
    /// Damping of the cecum cap against the tip's end face [N·s/m].
    #[serde(default = "default_cap_damping")]
    pub cap_damping: f64,
    /// Normal law of the colon wall (see [`crate::contact::law`]); `linear` (the VES eq. 8
    /// spring–damper) by default. The guide and the cecum cap stay linear.
    #[serde(default, skip_serializing_if = "is_default")]
    pub law: NormalLaw,
    /// Exponent n of the power laws K′ δⁿ (`hertz`, `kelvin_voigt`, `lankarani_nikravesh`);
    /// `wall_stiffness` is then in N/m^(n+1) per metre of scope.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exponent: Option<f64>,
    /// Coefficient of restitution c_r of `lankarani_nikravesh`, in (0, 1].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restitution: Option<f64>,
    /// Width b of the transition band of `force_field` [m].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub band: Option<f64>,
    /// Friction law: `coulomb` (μ_s while sticking, μ_d once sliding; default) or
    /// `stick_slip` (the beam-element report's continuous law of the slip speed).
    #[serde(default, skip_serializing_if = "is_default")]
    pub friction: FrictionLaw,
    /// Threshold velocity v_th of `stick_slip` [m/s].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threshold_velocity: Option<f64>,
}

/// Normal law of the colon wall, δ the penetration, δ̇ its rate (formulas in
/// [`crate::contact::law`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NormalLaw {
    /// K δ + D δ̇ (VES eq. 8).
    #[default]
    Linear,
    /// K δⁿ, no damping.
    Hertz,
    /// K δⁿ + D δ̇.
    KelvinVoigt,
    /// K δⁿ (1 + 3(1 − c_r²)/4 · δ̇/δ̇⁻): hysteresis damping from a coefficient of restitution.
    LankaraniNikravesh,
    /// A transition band of width b (quadratic elastic, cubic damping term) continuing C¹
    /// into a linear spring–damper.
    ForceField,
}

impl NormalLaw {
    /// The scenario name of the law.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            NormalLaw::Linear => "linear",
            NormalLaw::Hertz => "hertz",
            NormalLaw::KelvinVoigt => "kelvin_voigt",
            NormalLaw::LankaraniNikravesh => "lankarani_nikravesh",
            NormalLaw::ForceField => "force_field",
        }
    }
}

/// Friction law of the wall and the cap.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrictionLaw {
    /// Coulomb with μ_s (stick) and μ_d (sliding).
    #[default]
    Coulomb,
    /// μ rises with the slip speed v as μ_s v/v_th up to v_th, falls linearly to μ_d at
    /// 1.5 v_th and stays μ_d beyond.
    StickSlip,
}

fn is_default<T: Default + PartialEq>(v: &T) -> bool {
    *v == T::default()
}

/// Largest exponent of the power laws accepted (soft tissue is fitted with n ≈ 1–3).
pub const MAX_LAW_EXPONENT: f64 = 4.0;

/// 2e5 N/m² (2e4 N/m over a 10 cm link): stiff against the scope's bending, so the scope
/// runs straight in the guide.
fn default_guide_stiffness() -> f64 {
    2e5
}
/// 1000 N/m: local tissue indentation stiffness 0.7–2.4 N/mm (Johnson et al. 2019, porcine
/// colon), lower end.
fn default_cap_stiffness() -> f64 {
    1000.0
}
/// 5 N·s/m: relaxation time 5 ms with [`default_cap_stiffness`] (estimate).
fn default_cap_damping() -> f64 {
    5.0
}

/// How the proximal end is driven.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriveSpec {
    /// `motion` (insertion depth and roll prescribed) or `force` (thrust and twist prescribed).
    pub mode: DriveMode,
    /// Insertion depth [m] over time (motion mode).
    #[serde(default)]
    pub insertion: Schedule,
    /// Roll angle [rad] over time (motion mode).
    #[serde(default)]
    pub roll: Schedule,
    /// Thrust force [N] along the insertion axis (force mode).
    #[serde(default)]
    pub thrust: Schedule,
    /// Twist torque [N·m] about the insertion axis (force mode).
    #[serde(default)]
    pub twist: Schedule,
    /// Tip angulation up/down [rad] (total bending-section angle).
    #[serde(default)]
    pub angulation_ud: Schedule,
    /// Tip angulation left/right [rad].
    #[serde(default)]
    pub angulation_lr: Schedule,
    /// Insertion depth at t = 0 [m] (length of scope beyond the anus).
    #[serde(default)]
    pub initial_depth: f64,
    /// The hand's axial admittance in force mode [N·s/m]: the hand applies
    /// `thrust − hand_damping · v` (a hand that pushes with a set force slows its push as
    /// the scope speeds up). A property of the hand model, not of the scope; not used in
    /// motion mode, where the hand prescribes the motion.
    #[serde(default)]
    pub hand_damping: f64,
    /// The hand's roll admittance in force mode [N·m·s/rad]: the hand applies
    /// `twist − hand_roll_damping · ω`.
    #[serde(default)]
    pub hand_roll_damping: f64,
    /// The scripted expert (motion mode): insertion, roll and tip angulation come from the
    /// expert's rules reacting to the run (see [`crate::expert`]) instead of the schedules
    /// above, which must then be left out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expert: Option<crate::expert::ExpertSpec>,
    /// Model exchange, motion mode: time constant τ [s] of the servo through which the handle
    /// follows the insertion and roll targets, `ṡ = ṡ_program + (s_target − s)/τ` (the
    /// program's own rate fed forward when the scenario program drives; an FMU input is a
    /// position without a rate, so it is followed with the lag ṡ·τ). FMI 2.0 model exchange
    /// hands no input derivatives to the model, so a prescribed position needs this. Not used
    /// by co-simulation or `ves run`, whose every step reaches its target exactly. Default
    /// [`crate::drive::SERVO_TIME_CONSTANT`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub servo_time_constant: Option<f64>,
}

impl DriveSpec {
    /// [`Self::servo_time_constant`] or its default [s].
    #[must_use]
    pub fn servo_tau(&self) -> f64 {
        self.servo_time_constant
            .unwrap_or(crate::drive::SERVO_TIME_CONSTANT)
    }
}

/// Drive mode of the root joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DriveMode {
    Motion,
    Force,
}

/// Solver settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSpec {
    /// Tangential regularization σ (R_t = σ·w).
    #[serde(default = "default_sigma")]
    pub sigma: f64,
    /// Acary–Cadoux fixed-point passes within a step (each one more solve): a contact's
    /// target normal velocity is lowered by μ‖u_t‖ of the previous pass, which removes the
    /// "ride-high" μ‖u_t‖(h + τ) of the relaxed cone (0.06 mm at 3 cm/s, μ = 0.2,
    /// h + τ = 10 ms). Forces and force balance do not depend on it; penetrations and the
    /// normal law of sliding contacts do. Default 0: each pass doubles the solve cost.
    #[serde(default)]
    pub fixed_point_passes: usize,
    /// Interior-point iteration limit.
    #[serde(default = "default_max_iter")]
    pub max_iterations: u32,
    /// Relative slip speed [m/s] below which a sliding contact re-sticks.
    #[serde(default = "default_stick_speed")]
    pub stick_speed: f64,
    /// Leave the contact slots clear of the wall out of the conic program (and add back any
    /// that the solution then violates): the same solution, to the solver's tolerance, from
    /// a smaller program. `false` poses every slot at every solve.
    #[serde(default = "default_prune_slots")]
    pub prune_slots: bool,
}

fn default_sigma() -> f64 {
    1e-3
}
fn default_max_iter() -> u32 {
    100
}
fn default_stick_speed() -> f64 {
    1e-4
}
fn default_prune_slots() -> bool {
    true
}

impl Default for SolverSpec {
    fn default() -> Self {
        SolverSpec {
            sigma: default_sigma(),
            fixed_point_passes: 0,
            max_iterations: default_max_iter(),
            stick_speed: default_stick_speed(),
            prune_slots: default_prune_slots(),
        }
    }
}

/// What to write.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Write every n-th internal step.
    #[serde(default = "default_every")]
    pub every: usize,
    /// Column groups: any of `handle`, `wrench`, `tip`, `energy`, `solver`, `contacts`, `nodes`,
    /// `contact_vectors` (per-node contact force vector and stick/slip state, for the monitor),
    /// `colon` (deformable colon), `metrics` (the trainee metrics).
    #[serde(default = "default_fields")]
    pub fields: Vec<String>,
}

fn default_every() -> usize {
    10
}
fn default_fields() -> Vec<String> {
    ["handle", "wrench", "tip", "energy", "solver"]
        .iter()
        .map(|s| s.to_string())
        .collect()
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec {
            every: default_every(),
            fields: default_fields(),
        }
    }
}

/// Known output groups (`colon`: the deformable colon's node positions, largest tether
/// stretch and elastic energy; only with `[colon.body]`; `metrics`: the trainee metrics).
pub const OUTPUT_GROUPS: &[&str] = &[
    "handle",
    "wrench",
    "tip",
    "energy",
    "solver",
    "contacts",
    "nodes",
    "contact_vectors",
    "colon",
    "metrics",
];

/// Fields of earlier scenario versions whose meaning moved, with what replaces them.
const REMOVED_FIELDS: &[(&str, &str, &str)] = &[
    (
        "scope",
        "thrust_damping",
        "removed: no damper of the root joint acts on the scope; in force mode the hand's \
         admittance is `drive.hand_damping` [N·s/m] (motion mode has none)",
    ),
    (
        "scope",
        "roll_damping",
        "removed: in force mode the hand's roll admittance is `drive.hand_roll_damping` \
         [N·m·s/rad] (motion mode has none)",
    ),
];

/// `base` with every top-level key of `over` replacing the base's (a table whole).
fn overlay(base: &str, over: &str) -> Result<String, ScenarioError> {
    let parse = |t: &str| {
        t.parse::<toml::Table>()
            .map_err(|e| ScenarioError::Parse(e.to_string()))
    };
    let mut b = parse(base)?;
    for (k, v) in parse(over)? {
        b.insert(k, v);
    }
    Ok(toml::to_string_pretty(&b).expect("a parsed table serializes"))
}

/// Reports a field of an earlier scenario version with what replaced it (rather than
/// serde's bare "unknown field").
fn check_removed_fields(text: &str) -> Result<(), ScenarioError> {
    let Ok(v) = text.parse::<toml::Table>() else {
        return Ok(()); // the typed parse reports the syntax error
    };
    for (table, field, why) in REMOVED_FIELDS {
        if let Some(value) = v.get(*table).and_then(|t| t.get(*field)) {
            return Err(ScenarioError::Invalid {
                field: format!("{table}.{field}"),
                value: value.to_string(),
                allowed: (*why).to_string(),
            });
        }
    }
    Ok(())
}

fn positive(field: &str, v: f64) -> Result<(), ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ScenarioError::invalid(field, v, "a finite number > 0"))
    }
}

fn non_negative(field: &str, v: f64) -> Result<(), ScenarioError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(ScenarioError::invalid(field, v, "a finite number >= 0"))
    }
}

fn finite_vec(field: &str, v: &[f64; 3]) -> Result<(), ScenarioError> {
    for (k, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(ScenarioError::invalid(
                format!("{field}[{k}]"),
                *x,
                "a finite number",
            ));
        }
    }
    Ok(())
}

impl ContactSpec {
    /// The parameters of the normal and friction laws: each law's own parameters present and
    /// in range, none that the chosen law does not use.
    fn validate_laws(&self) -> Result<(), ScenarioError> {
        let law = self.law;
        let power = matches!(
            law,
            NormalLaw::Hertz | NormalLaw::KelvinVoigt | NormalLaw::LankaraniNikravesh
        );
        let needs = [
            ("exponent", self.exponent, power),
            (
                "restitution",
                self.restitution,
                law == NormalLaw::LankaraniNikravesh,
            ),
            ("band", self.band, law == NormalLaw::ForceField),
        ];
        for (name, value, used) in needs {
            let field = format!("contact.{name}");
            match (value, used) {
                (None, true) => {
                    return Err(ScenarioError::Invalid {
                        field,
                        value: "missing".into(),
                        allowed: format!("required by contact.law = \"{}\"", law.name()),
                    })
                }
                (Some(v), false) => {
                    return Err(ScenarioError::invalid(
                        field,
                        v,
                        format!("not used by contact.law = \"{}\" (remove it)", law.name()),
                    ))
                }
                _ => {}
            }
        }
        if let Some(n) = self.exponent {
            if !(n.is_finite() && n > 0.0 && n <= MAX_LAW_EXPONENT) {
                return Err(ScenarioError::invalid(
                    "contact.exponent",
                    n,
                    format!("a finite number in (0, {MAX_LAW_EXPONENT}]"),
                ));
            }
        }
        if let Some(c_r) = self.restitution {
            if !(c_r.is_finite() && c_r > 0.0 && c_r <= 1.0) {
                return Err(ScenarioError::invalid(
                    "contact.restitution",
                    c_r,
                    "a coefficient of restitution in (0, 1]",
                ));
            }
        }
        if let Some(b) = self.band {
            positive("contact.band", b)?;
        }
        match (self.friction, self.threshold_velocity) {
            (FrictionLaw::StickSlip, None) => Err(ScenarioError::Invalid {
                field: "contact.threshold_velocity".into(),
                value: "missing".into(),
                allowed: "required by contact.friction = \"stick_slip\"".into(),
            }),
            (FrictionLaw::StickSlip, Some(v)) => positive("contact.threshold_velocity", v),
            (FrictionLaw::Coulomb, Some(v)) => Err(ScenarioError::invalid(
                "contact.threshold_velocity",
                v,
                "not used by contact.friction = \"coulomb\" (remove it)",
            )),
            (FrictionLaw::Coulomb, None) => Ok(()),
        }
    }
}

impl Scenario {
    /// The analytic test bench: a uniform scope of `segments` segments and `length` with
    /// bending stiffness `ei`, fully inserted and clamped at the anus (motion-driven, depth =
    /// length, roll 0), quasi-static, in a straight frictionless colon of radius `lumen` and
    /// length `colon_len`, no gravity, no damping beyond a small drag. Radius 5 mm, GJ 0.3,
    /// EA 1e5, wall 1e4 N/m² (1e3 N/m per 10 cm), cap 1000 N/m. The validation cases (cantilever, capstan, buckling, stick/slip)
    /// and the feature tests start from it and change what they study.
    #[must_use]
    pub fn straight_lumen(
        segments: usize,
        length: f64,
        ei: f64,
        lumen: f64,
        colon_len: f64,
    ) -> Scenario {
        Scenario {
            name: "straight lumen".into(),
            duration: 1.0,
            internal_step: 0.01,
            mode: ModelMode::QuasiStatic,
            scope: ScopeSpec {
                length,
                segments,
                grading: 1.0,
                radius: 0.005,
                bending_stiffness: ei,
                torsional_stiffness: 0.3,
                axial_stiffness: 1e5,
                bending_damping: 0.0,
                torsional_damping: 0.0,
                axial_damping: 0.0,
                drag: 1e-3,
                roll_drag: 1e-3,
                mass_per_length: 0.0,
                bending_section: None,
                up: [0.0, 0.0, 1.0],
            },
            colon: ColonSpec {
                centreline: CentrelineSpec::Straight { length: colon_len },
                radius: RadiusSpec::Constant { value: lumen },
                cap: true,
                guide_clearance: 5e-4,
                funnel_length: 1e-3,
                sample_spacing: 2e-3,
                body: None,
                segments: Vec::new(),
            },
            contact: ContactSpec {
                wall_stiffness: 1e4,
                wall_damping: 10.0,
                mu_static: 0.0,
                mu_kinetic: 0.0,
                guide_stiffness: 2e5,
                cap_stiffness: 1000.0,
                cap_damping: 1.0,
                law: NormalLaw::Linear,
                exponent: None,
                restitution: None,
                band: None,
                friction: FrictionLaw::Coulomb,
                threshold_velocity: None,
            },
            drive: DriveSpec {
                mode: DriveMode::Motion,
                insertion: Schedule::Constant { value: length },
                roll: Schedule::Constant { value: 0.0 },
                thrust: Schedule::default(),
                twist: Schedule::default(),
                angulation_ud: Schedule::default(),
                angulation_lr: Schedule::default(),
                initial_depth: length,
                hand_damping: 0.0,
                hand_roll_damping: 0.0,
                expert: None,
                servo_time_constant: None,
            },
            gravity: [0.0, 0.0, 0.0],
            solver: SolverSpec::default(),
            output: OutputSpec::default(),
            planar: false,
            metrics: MetricsSpec::default(),
        }
    }

    /// Parses and validates a TOML scenario.
    pub fn from_toml_str(text: &str) -> Result<Scenario, ScenarioError> {
        check_removed_fields(text)?;
        let s: Scenario = toml::from_str(text).map_err(|e| ScenarioError::Parse(e.to_string()))?;
        s.validate()?;
        Ok(s)
    }

    /// The embedded VES Fig. 12 scenario (the FMU's default).
    #[must_use]
    pub fn default_fig12() -> Scenario {
        Scenario::from_toml_str(FIG12_SCENARIO_TOML).expect("embedded default scenario is valid")
    }

    /// The TOML text of the embedded case `name` (one of [`CASES`]); an overlay case is
    /// written out merged.
    pub fn case_toml(name: &str) -> Result<String, ScenarioError> {
        match name {
            "adult" => Ok(ADULT_SCENARIO_TOML.to_string()),
            "adult_novice" => overlay(ADULT_SCENARIO_TOML, ADULT_NOVICE_OVERLAY_TOML),
            "fig12" => Ok(FIG12_SCENARIO_TOML.to_string()),
            _ => Err(ScenarioError::Invalid {
                field: "case".into(),
                value: format!("{name:?}"),
                allowed: format!(
                    "one of {:?}",
                    CASES.iter().map(|(n, _)| *n).collect::<Vec<_>>()
                ),
            }),
        }
    }

    /// The embedded case `name` (one of [`CASES`]).
    pub fn case(name: &str) -> Result<Scenario, ScenarioError> {
        Scenario::from_toml_str(&Scenario::case_toml(name)?)
    }

    /// Serializes back to TOML.
    pub fn to_toml_string(&self) -> String {
        toml::to_string_pretty(self).expect("scenario serializes")
    }

    /// The file of a `kind = "anatomy"` centreline not yet read by [`Self::resolve_files`].
    #[must_use]
    pub fn unresolved_file(&self) -> Option<&str> {
        match &self.colon.centreline {
            CentrelineSpec::Anatomy { file, .. } => Some(file),
            _ => None,
        }
    }

    /// Reads the files the scenario names through `read` (a `kind = "anatomy"` centreline:
    /// `read(file)` gives its bytes, or a message why not) and puts their content in their
    /// place: the centreline becomes the explicit `spline` or `polyline` of the imported,
    /// processed points, and `radius = { kind = "anatomy" }` a `table` of the imported radius
    /// by arc length. Then validates the result. A scenario without files is only validated.
    pub fn resolve_files(
        &mut self,
        read: &dyn Fn(&str) -> Result<Vec<u8>, String>,
    ) -> Result<(), ScenarioError> {
        if let CentrelineSpec::Anatomy {
            file,
            units,
            spacing,
            smoothing,
            curve,
        } = &self.colon.centreline
        {
            let bytes = read(file).map_err(|e| AnatomyError {
                file: file.clone(),
                problem: Problem::Read(e),
            })?;
            let a = anatomy::import(
                file,
                &bytes,
                &ImportOptions {
                    units: *units,
                    spacing: *spacing,
                    smoothing: *smoothing,
                },
            )?;
            if self.colon.radius == RadiusSpec::Anatomy {
                self.colon.radius = a.radius_spec();
            }
            self.colon.centreline = a.centreline_spec(*curve);
        }
        self.validate()
    }

    /// Whether the model's rates ([`crate::Simulation::rates`], model exchange) are defined
    /// for this scenario: the quasi-static model (the dynamic one's velocities are states of
    /// their own) and every contact law with damping (the rate of an indentation is set by
    /// the wall's viscosity: an undamped law has none). `Err` names the field.
    pub fn rates_defined(&self) -> Result<(), ScenarioError> {
        let bad = |field: &str, value: String, allowed: &str| ScenarioError::Invalid {
            field: field.into(),
            value,
            allowed: allowed.into(),
        };
        if self.mode == ModelMode::Dynamic {
            return Err(bad(
                "mode",
                "dynamic".into(),
                "quasi_static (the dynamic model's velocities are states of their own)",
            ));
        }
        let c = &self.contact;
        let law = c.law.name();
        match c.law {
            NormalLaw::Hertz => {
                return Err(bad(
                    "contact.law",
                    law.into(),
                    "a wall law with damping (linear, kelvin_voigt, lankarani_nikravesh, \
                     force_field): the rates of an undamped wall are not defined",
                ))
            }
            NormalLaw::LankaraniNikravesh if c.restitution.unwrap_or(1.0) >= 1.0 => {
                return Err(bad(
                    "contact.restitution",
                    format!("{}", c.restitution.unwrap_or(1.0)),
                    "< 1 (restitution 1 leaves the wall undamped: its rates are not defined)",
                ))
            }
            NormalLaw::Linear | NormalLaw::KelvinVoigt | NormalLaw::ForceField
                if c.wall_damping <= 0.0 =>
            {
                return Err(bad(
                    "contact.wall_damping",
                    format!("{}", c.wall_damping),
                    "> 0 (the rates of an undamped wall are not defined)",
                ))
            }
            _ => {}
        }
        if self.colon.cap && c.cap_damping <= 0.0 {
            return Err(bad(
                "contact.cap_damping",
                format!("{}", c.cap_damping),
                "> 0 (the rates of an undamped cap are not defined)",
            ));
        }
        Ok(())
    }

    /// Checks every value; the error names the field, the value and the allowed range.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        positive("duration", self.duration)?;
        positive("internal_step", self.internal_step)?;
        if self.internal_step > self.duration {
            return Err(ScenarioError::invalid(
                "internal_step",
                self.internal_step,
                format!("<= duration ({})", self.duration),
            ));
        }
        finite_vec("gravity", &self.gravity)?;
        let sc = &self.scope;
        positive("scope.length", sc.length)?;
        if sc.segments < 2 || sc.segments > 2000 {
            return Err(ScenarioError::invalid(
                "scope.segments",
                sc.segments as f64,
                "an integer in 2..=2000",
            ));
        }
        positive("scope.grading", sc.grading)?;
        positive("scope.radius", sc.radius)?;
        positive("scope.bending_stiffness", sc.bending_stiffness)?;
        positive("scope.torsional_stiffness", sc.torsional_stiffness)?;
        positive("scope.axial_stiffness", sc.axial_stiffness)?;
        non_negative("scope.bending_damping", sc.bending_damping)?;
        non_negative("scope.torsional_damping", sc.torsional_damping)?;
        non_negative("scope.axial_damping", sc.axial_damping)?;
        non_negative("scope.mass_per_length", sc.mass_per_length)?;
        if self.mode == ModelMode::QuasiStatic {
            positive("scope.drag", sc.drag)?;
            positive("scope.roll_drag", sc.roll_drag)?;
        } else {
            non_negative("scope.drag", sc.drag)?;
            non_negative("scope.roll_drag", sc.roll_drag)?;
            positive("scope.mass_per_length", sc.mass_per_length)?;
        }
        finite_vec("scope.up", &sc.up)?;
        if let Some(b) = &sc.bending_section {
            positive("scope.bending_section.length", b.length)?;
            if b.length >= sc.length {
                return Err(ScenarioError::invalid(
                    "scope.bending_section.length",
                    b.length,
                    format!("< scope.length ({})", sc.length),
                ));
            }
            positive(
                "scope.bending_section.bending_stiffness",
                b.bending_stiffness,
            )?;
            for (field, lim) in [
                ("scope.bending_section.max_up_down", b.max_up_down),
                ("scope.bending_section.max_left_right", b.max_left_right),
            ] {
                if let Some(v) = lim {
                    if !(v.is_finite() && v > 0.0 && v <= std::f64::consts::PI) {
                        return Err(ScenarioError::invalid(field, v, "0 < limit <= pi [rad]"));
                    }
                }
            }
        }
        let co = &self.colon;
        positive("colon.guide_clearance", co.guide_clearance)?;
        positive("colon.funnel_length", co.funnel_length)?;
        positive("colon.sample_spacing", co.sample_spacing)?;
        self.validate_centreline()?;
        self.validate_segments()?;
        match &co.radius {
            RadiusSpec::Anatomy => {
                if self.unresolved_file().is_none() {
                    return Err(ScenarioError::Invalid {
                        field: "colon.radius".into(),
                        value: "kind = \"anatomy\" (or no radius given)".into(),
                        allowed: "a `constant` or `table` radius; `anatomy` only with a \
                                  kind = \"anatomy\" centreline, whose file has the radius"
                            .into(),
                    });
                }
            }
            RadiusSpec::Constant { value } => {
                positive("colon.radius.value", *value)?;
                if *value <= sc.radius {
                    return Err(ScenarioError::invalid(
                        "colon.radius.value",
                        *value,
                        format!("> scope.radius ({})", sc.radius),
                    ));
                }
            }
            RadiusSpec::Table { s, value } => {
                if s.is_empty() || s.len() != value.len() {
                    return Err(ScenarioError::Invalid {
                        field: "colon.radius.s".into(),
                        value: format!("{} positions, {} radii", s.len(), value.len()),
                        allowed: "at least one point, as many positions as radii".into(),
                    });
                }
                for (k, (&sk, &rk)) in s.iter().zip(value).enumerate() {
                    if !sk.is_finite() || (k > 0 && sk <= s[k - 1]) {
                        return Err(ScenarioError::invalid(
                            format!("colon.radius.s[{k}]"),
                            sk,
                            "finite, strictly increasing positions",
                        ));
                    }
                    positive(&format!("colon.radius.value[{k}]"), rk)?;
                    if rk <= sc.radius {
                        return Err(ScenarioError::invalid(
                            format!("colon.radius.value[{k}]"),
                            rk,
                            format!("> scope.radius ({})", sc.radius),
                        ));
                    }
                }
            }
        }
        let ct = &self.contact;
        positive("contact.wall_stiffness", ct.wall_stiffness)?;
        non_negative("contact.wall_damping", ct.wall_damping)?;
        positive("contact.guide_stiffness", ct.guide_stiffness)?;
        positive("contact.cap_stiffness", ct.cap_stiffness)?;
        non_negative("contact.cap_damping", ct.cap_damping)?;
        non_negative("contact.mu_static", ct.mu_static)?;
        non_negative("contact.mu_kinetic", ct.mu_kinetic)?;
        if ct.mu_kinetic > ct.mu_static {
            return Err(ScenarioError::invalid(
                "contact.mu_kinetic",
                ct.mu_kinetic,
                format!("<= contact.mu_static ({})", ct.mu_static),
            ));
        }
        if let Some(b) = &self.colon.body {
            self.validate_colon_body(b)?;
        }
        ct.validate_laws()?;
        let d = &self.drive;
        d.insertion.validate("drive.insertion")?;
        d.roll.validate("drive.roll")?;
        d.thrust.validate("drive.thrust")?;
        d.twist.validate("drive.twist")?;
        d.angulation_ud.validate("drive.angulation_ud")?;
        d.angulation_lr.validate("drive.angulation_lr")?;
        self.validate_drive_ranges()?;
        non_negative("drive.hand_damping", d.hand_damping)?;
        non_negative("drive.hand_roll_damping", d.hand_roll_damping)?;
        if let Some(tau) = d.servo_time_constant {
            positive("drive.servo_time_constant", tau)?;
        }
        if !(d.initial_depth.is_finite() && d.initial_depth >= 0.0 && d.initial_depth <= sc.length)
        {
            return Err(ScenarioError::invalid(
                "drive.initial_depth",
                d.initial_depth,
                format!("0 ..= scope.length ({})", sc.length),
            ));
        }
        let so = &self.solver;
        positive("solver.sigma", so.sigma)?;
        positive("solver.stick_speed", so.stick_speed)?;
        if so.max_iterations == 0 {
            return Err(ScenarioError::invalid(
                "solver.max_iterations",
                0.0,
                "an integer >= 1",
            ));
        }
        if so.fixed_point_passes > 5 {
            return Err(ScenarioError::invalid(
                "solver.fixed_point_passes",
                so.fixed_point_passes as f64,
                "0..=5",
            ));
        }
        if self.output.every == 0 {
            return Err(ScenarioError::invalid(
                "output.every",
                0.0,
                "an integer >= 1",
            ));
        }
        for f in &self.output.fields {
            if !OUTPUT_GROUPS.contains(&f.as_str()) {
                return Err(ScenarioError::Invalid {
                    field: "output.fields".into(),
                    value: format!("{f:?}"),
                    allowed: format!("one of {OUTPUT_GROUPS:?}"),
                });
            }
        }
        self.metrics.validate()?;
        Ok(())
    }

    /// A motion-mode insertion schedule that leaves the scope's working length (the handle
    /// would enter the body) or goes below zero within `duration` — what a run to the end
    /// ([`crate::Runner`]) would prescribe. (Not part of [`Self::validate`]: a simulation
    /// stepped by its caller, an FMU, runs for as long as its caller says.)
    pub fn check_insertion_range(&self) -> Result<(), ScenarioError> {
        let d = &self.drive;
        let len = self.scope.length;
        if d.mode == DriveMode::Motion && d.expert.is_none() {
            let (lo, hi) = d.insertion.bounds(self.duration);
            if hi > len || lo < 0.0 {
                return Err(ScenarioError::Invalid {
                    field: "drive.insertion".into(),
                    value: format!("{lo} .. {hi} m over the run ({} s)", self.duration),
                    allowed: format!("within 0 ..= scope.length ({len} m)"),
                });
            }
        }
        Ok(())
    }

    /// Drive programs that leave what the device can do: an angulation beyond the wheels'
    /// stops; the expert's program and its exclusivity with the schedules.
    fn validate_drive_ranges(&self) -> Result<(), ScenarioError> {
        let d = &self.drive;
        let len = self.scope.length;
        if let Some(b) = &self.scope.bending_section {
            for (field, sched, lim) in [
                ("drive.angulation_ud", &d.angulation_ud, b.max_up_down),
                ("drive.angulation_lr", &d.angulation_lr, b.max_left_right),
            ] {
                let Some(lim) = lim else { continue };
                let (lo, hi) = sched.bounds(self.duration);
                if hi > lim + 1e-12 || lo < -lim - 1e-12 {
                    return Err(ScenarioError::Invalid {
                        field: field.into(),
                        value: format!("{lo} .. {hi} rad over the run"),
                        allowed: format!("within the bending section's stop ±{lim} rad"),
                    });
                }
            }
        }
        if let Some(e) = &d.expert {
            if d.mode != DriveMode::Motion {
                return Err(ScenarioError::Invalid {
                    field: "drive.expert".into(),
                    value: "with drive.mode = \"force\"".into(),
                    allowed: "only with drive.mode = \"motion\" (the expert prescribes the motion)"
                        .into(),
                });
            }
            for (field, sched) in [
                ("drive.insertion", &d.insertion),
                ("drive.roll", &d.roll),
                ("drive.angulation_ud", &d.angulation_ud),
                ("drive.angulation_lr", &d.angulation_lr),
            ] {
                if *sched != Schedule::default() {
                    return Err(ScenarioError::Invalid {
                        field: field.into(),
                        value: "a schedule".into(),
                        allowed: "left out with drive.expert (the expert drives it)".into(),
                    });
                }
            }
            e.validate(len)?;
        }
        Ok(())
    }

    fn validate_colon_body(&self, b: &ColonBodySpec) -> Result<(), ScenarioError> {
        const F: &str = "colon.body";
        if !(2..=MAX_COLON_ELEMENTS).contains(&b.elements) {
            return Err(ScenarioError::invalid(
                format!("{F}.elements"),
                b.elements as f64,
                format!("an integer in 2..={MAX_COLON_ELEMENTS}"),
            ));
        }
        positive(&format!("{F}.axial_stiffness"), b.axial_stiffness)?;
        positive(&format!("{F}.bending_stiffness"), b.bending_stiffness)?;
        if let Some(c) = b.compression_stiffness {
            positive(&format!("{F}.compression_stiffness"), c)?;
            if c > b.axial_stiffness {
                return Err(ScenarioError::invalid(
                    format!("{F}.compression_stiffness"),
                    c,
                    format!("<= {F}.axial_stiffness ({})", b.axial_stiffness),
                ));
            }
        }
        non_negative(&format!("{F}.mass_per_length"), b.mass_per_length)?;
        non_negative(&format!("{F}.drag"), b.drag)?;
        non_negative(&format!("{F}.axial_damping"), b.axial_damping)?;
        non_negative(&format!("{F}.bending_damping"), b.bending_damping)?;
        if self.mode == ModelMode::QuasiStatic && b.drag <= 0.0 {
            return Err(ScenarioError::invalid(
                format!("{F}.drag"),
                b.drag,
                "> 0 in quasi-static mode (the colon's rate term)",
            ));
        }
        if self.mode == ModelMode::Dynamic && b.mass_per_length <= 0.0 && b.drag <= 0.0 {
            return Err(ScenarioError::invalid(
                format!("{F}.mass_per_length"),
                b.mass_per_length,
                "> 0 (or colon.body.drag > 0) in dynamic mode",
            ));
        }
        let n_nodes = b.elements + 1;
        // Node / range / segment selectors shared by anchors and tethers.
        let segments = &self.colon.segments;
        let selector = |field: &str,
                        node: Option<usize>,
                        s_from: Option<f64>,
                        s_to: Option<f64>,
                        segment: Option<&str>|
         -> Result<(), ScenarioError> {
            match (node, s_from, s_to, segment) {
                (Some(i), None, None, None) => {
                    if i >= n_nodes {
                        return Err(ScenarioError::invalid(
                            format!("{field}.node"),
                            i as f64,
                            format!("a node index < {n_nodes} (colon.body.elements + 1)"),
                        ));
                    }
                    Ok(())
                }
                (None, Some(a), Some(z), None) => {
                    non_negative(&format!("{field}.s_from"), a)?;
                    if !(z.is_finite() && z >= a) {
                        return Err(ScenarioError::invalid(
                            format!("{field}.s_to"),
                            z,
                            format!(">= {field}.s_from ({a})"),
                        ));
                    }
                    Ok(())
                }
                (None, None, None, Some(name)) => {
                    if segments.iter().any(|g| g.name == name) {
                        Ok(())
                    } else {
                        let known: Vec<&str> = segments.iter().map(|g| g.name.as_str()).collect();
                        Err(ScenarioError::Invalid {
                            field: format!("{field}.segment"),
                            value: format!("{name:?}"),
                            allowed: format!("a name of colon.segments: {known:?}"),
                        })
                    }
                }
                _ => Err(ScenarioError::Invalid {
                    field: field.to_string(),
                    value: format!(
                        "node = {node:?}, s_from = {s_from:?}, s_to = {s_to:?}, segment = \
                         {segment:?}"
                    ),
                    allowed: "either `node`, or both `s_from` and `s_to`, or `segment`".into(),
                }),
            }
        };
        let mut first_fixed = false;
        for (k, a) in b.anchors.iter().enumerate() {
            selector(
                &format!("{F}.anchors[{k}]"),
                a.node,
                a.s_from,
                a.s_to,
                a.segment.as_deref(),
            )?;
            let from = a.s_from.or_else(|| {
                let name = a.segment.as_deref()?;
                segments.iter().find(|g| g.name == name).map(|g| g.s_from)
            });
            first_fixed |= a.node == Some(0) || from.is_some_and(|s| s <= 0.0);
        }
        if !first_fixed {
            return Err(ScenarioError::Invalid {
                field: format!("{F}.anchors"),
                value: format!("{} anchor(s), none at the first node", b.anchors.len()),
                allowed: "an anchor on node 0 (the anus, s = 0), where the guide joins".into(),
            });
        }
        for (k, t) in b.tethers.iter().enumerate() {
            let field = format!("{F}.tethers[{k}]");
            selector(&field, t.node, t.s_from, t.s_to, t.segment.as_deref())?;
            let (kname, dname, kv, dv, other) = if t.node.is_some() {
                (
                    "stiffness",
                    "damping",
                    t.stiffness,
                    t.damping,
                    t.stiffness_per_length.or(t.damping_per_length),
                )
            } else {
                (
                    "stiffness_per_length",
                    "damping_per_length",
                    t.stiffness_per_length,
                    t.damping_per_length,
                    t.stiffness.or(t.damping),
                )
            };
            if let Some(v) = other {
                return Err(ScenarioError::invalid(
                    field.clone(),
                    v,
                    format!(
                        "`{kname}`/`{dname}` only ({} tether)",
                        if t.node.is_some() {
                            "a node"
                        } else {
                            "a range"
                        }
                    ),
                ));
            }
            let Some(kv) = kv else {
                return Err(ScenarioError::Invalid {
                    field: format!("{field}.{kname}"),
                    value: "missing".into(),
                    allowed: "a finite number >= 0".into(),
                });
            };
            non_negative(&format!("{field}.{kname}"), kv)?;
            non_negative(&format!("{field}.{dname}"), dv.unwrap_or(0.0))?;
        }
        Ok(())
    }

    /// Named segments: unique names, 0 <= s_from < s_to, inside the colon (to 1 mm or 0.1 %
    /// beyond its sampled far end; checked once an anatomy file is resolved).
    fn validate_segments(&self) -> Result<(), ScenarioError> {
        let co = &self.colon;
        let length = crate::colon::centreline_length(&co.centreline, co.sample_spacing);
        for (k, g) in co.segments.iter().enumerate() {
            let field = format!("colon.segments[{k}]");
            if g.name.trim().is_empty() {
                return Err(ScenarioError::Invalid {
                    field: format!("{field}.name"),
                    value: format!("{:?}", g.name),
                    allowed: "a non-empty name".into(),
                });
            }
            if let Some(j) = co.segments[..k].iter().position(|h| h.name == g.name) {
                return Err(ScenarioError::Invalid {
                    field: format!("{field}.name"),
                    value: format!("{:?}", g.name),
                    allowed: format!("a name not used before (colon.segments[{j}] has it)"),
                });
            }
            non_negative(&format!("{field}.s_from"), g.s_from)?;
            if !(g.s_to.is_finite() && g.s_to > g.s_from) {
                return Err(ScenarioError::invalid(
                    format!("{field}.s_to"),
                    g.s_to,
                    format!("> {field}.s_from ({})", g.s_from),
                ));
            }
            if let Some(len) = length {
                if g.s_to > len + (1e-3f64).max(1e-3 * len) {
                    return Err(ScenarioError::invalid(
                        format!("{field}.s_to"),
                        g.s_to,
                        format!("<= the colon's length ({len:.4} m)"),
                    ));
                }
            }
        }
        Ok(())
    }

    fn validate_centreline(&self) -> Result<(), ScenarioError> {
        let check_points = |name: &str, pts: &[[f64; 3]]| -> Result<(), ScenarioError> {
            for (k, p) in pts.iter().enumerate() {
                finite_vec(&format!("colon.centreline.points[{k}]"), p)?;
            }
            let mut distinct = 1;
            for k in 1..pts.len() {
                let d = ((pts[k][0] - pts[k - 1][0]).powi(2)
                    + (pts[k][1] - pts[k - 1][1]).powi(2)
                    + (pts[k][2] - pts[k - 1][2]).powi(2))
                .sqrt();
                if d < 1e-9 {
                    return Err(ScenarioError::Invalid {
                        field: format!("colon.centreline.points[{k}]"),
                        value: format!("{:?} (same as point {})", pts[k], k - 1),
                        allowed: "no duplicate consecutive points".into(),
                    });
                }
                distinct += 1;
            }
            if distinct < 2 {
                return Err(ScenarioError::Invalid {
                    field: "colon.centreline.points".into(),
                    value: format!("{} point(s)", pts.len()),
                    allowed: format!("at least 2 distinct points for a {name}"),
                });
            }
            Ok(())
        };
        match &self.colon.centreline {
            CentrelineSpec::CubicParabola {
                length_x,
                coefficient,
                tail,
            } => {
                positive("colon.centreline.length_x", *length_x)?;
                if !coefficient.is_finite() {
                    return Err(ScenarioError::invalid(
                        "colon.centreline.coefficient",
                        *coefficient,
                        "a finite number",
                    ));
                }
                non_negative("colon.centreline.tail", *tail)
            }
            CentrelineSpec::Straight { length } => positive("colon.centreline.length", *length),
            CentrelineSpec::Polyline { points } => check_points("polyline", points),
            CentrelineSpec::Spline { points } => check_points("spline", points),
            CentrelineSpec::Arc {
                lead,
                radius,
                angle,
                tail,
            } => {
                non_negative("colon.centreline.lead", *lead)?;
                positive("colon.centreline.radius", *radius)?;
                if !(angle.is_finite()
                    && angle.abs() > 0.0
                    && angle.abs() <= 2.0 * std::f64::consts::PI)
                {
                    return Err(ScenarioError::invalid(
                        "colon.centreline.angle",
                        *angle,
                        "0 < |angle| <= 2π",
                    ));
                }
                non_negative("colon.centreline.tail", *tail)
            }
            CentrelineSpec::Helix {
                lead,
                radius,
                pitch,
                turns,
            } => {
                non_negative("colon.centreline.lead", *lead)?;
                positive("colon.centreline.radius", *radius)?;
                positive("colon.centreline.pitch", *pitch)?;
                positive("colon.centreline.turns", *turns)
            }
            CentrelineSpec::Anatomy {
                file,
                spacing,
                smoothing,
                ..
            } => {
                if Format::from_name(file).is_none() {
                    return Err(ScenarioError::Invalid {
                        field: "colon.centreline.file".into(),
                        value: format!("{file:?}"),
                        allowed: "a .csv, .json or .vtp file".into(),
                    });
                }
                if let Some(ds) = spacing {
                    positive("colon.centreline.spacing", *ds)?;
                }
                if let Some(w) = smoothing {
                    non_negative("colon.centreline.smoothing", *w)?;
                }
                Ok(())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_lumen_preset_is_valid_and_as_documented() {
        let sc = Scenario::straight_lumen(10, 0.5, 0.03, 0.02, 1.0);
        sc.validate().unwrap();
        assert_eq!(sc.scope.segments, 10);
        assert_eq!(sc.drive.mode, DriveMode::Motion);
        assert_eq!(sc.drive.initial_depth, 0.5);
        assert_eq!(sc.contact.mu_static, 0.0);
        // A preset that does not validate (0 segments) is reported, not silently fixed.
        assert!(Scenario::straight_lumen(0, 0.5, 0.03, 0.02, 1.0)
            .validate()
            .is_err());
    }

    #[test]
    fn default_scenario_parses() {
        Scenario::from_toml_str(FIG12_SCENARIO_TOML).unwrap();
    }

    #[test]
    fn every_case_parses_and_the_novice_replaces_the_drive_only() {
        for (name, _) in CASES {
            Scenario::case(name).unwrap_or_else(|e| panic!("case {name}: {e}"));
        }
        let adult = Scenario::case("adult").unwrap();
        let novice = Scenario::case("adult_novice").unwrap();
        assert!(adult.drive.expert.is_some() && novice.drive.expert.is_none());
        assert_eq!(adult.scope, novice.scope);
        assert_eq!(adult.colon, novice.colon);
        assert_eq!(adult.contact, novice.contact);
        let err = Scenario::case("adult_expert").unwrap_err().to_string();
        assert!(
            err.contains("adult_novice") && err.contains("fig12"),
            "{err}"
        );
    }

    #[test]
    fn insertion_beyond_the_scope_is_rejected() {
        let text = ADULT_SCENARIO_TOML.to_string();
        let over = "[drive]\nmode = \"motion\"\ninsertion = { kind = \"ramp\", start = 0.05, rate = 0.05 }\n";
        let long = Scenario::from_toml_str(&overlay(&text, over).unwrap()).unwrap();
        let err = long.check_insertion_range().unwrap_err().to_string();
        assert!(
            err.contains("drive.insertion") && err.contains("scope.length"),
            "{err}"
        );
        let err = crate::Runner::new(&long).unwrap_err().to_string();
        assert!(err.contains("drive.insertion"), "{err}");
        let over =
            "[drive]\nmode = \"motion\"\nangulation_ud = { kind = \"constant\", value = 3.5 }\n";
        let err = Scenario::from_toml_str(&overlay(&text, over).unwrap())
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("drive.angulation_ud") && err.contains("stop"),
            "{err}"
        );
    }
}
