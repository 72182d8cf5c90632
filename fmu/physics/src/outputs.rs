//! What the model reports: per-step outputs, per-slot contact outputs, solver status and
//! counters.

use serde::{Deserialize, Serialize};

use crate::geometry::V3;
use crate::metrics::MetricsOutputs;

/// Per-contact-slot output.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ContactOutput {
    /// Scope node the slot acts on (the first end node for a segment's point).
    pub node: usize,
    /// Position of the contact point along the scope, in segments from the handle: node i
    /// at `i`, the midpoint of segment j at `j + 0.5`.
    #[serde(default)]
    pub at: f64,
    /// Contact point [m] (world frame).
    #[serde(default)]
    pub point: V3,
    /// Normal force on the scope [N] (world frame), = −n · `normal_force`.
    pub normal: V3,
    /// Signed normal force magnitude γ_n/h [N]; ≥ 0 (the wall only pushes).
    pub normal_force: f64,
    /// Outward contact normal n (from the centreline towards the wall, or along the tube
    /// into the cap).
    pub direction: V3,
    /// Friction force on the scope [N] (world frame).
    pub friction: V3,
    /// Signed gap at the end of the step [m] (negative = penetration): the posed gap plus
    /// the step's normal displacement.
    pub gap: f64,
    /// Signed gap the step posed the contact with [m]: the geometric gap at the start of the
    /// step along `direction` (or, for a contact re-posed along the wall normal where a solve
    /// carried the point through the wall, the gap of that plane at the start point).
    #[serde(default)]
    pub posed_gap: f64,
    /// Contact is loaded (normal force > 0).
    pub active: bool,
    /// Sliding (force on the friction-cone boundary).
    pub slipping: bool,
    /// Arc length of the contact's foot point on the centreline [m].
    pub s: f64,
}

/// Everything the model reports after a step.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct StepOutputs {
    /// Time at the end of the step [s].
    pub time: f64,
    /// Axial force the hand applies along the insertion axis [N]; positive = pushing in,
    /// i.e. the force with which the scope resists insertion.
    pub handle_force: f64,
    /// Roll torque the hand applies about the insertion axis [N·m].
    pub handle_torque: f64,
    /// Full wrench applied by the hand on the scope at the handle, world frame:
    /// [Fx, Fy, Fz, Mx, My, Mz] [N, N·m].
    pub handle_wrench: [f64; 6],
    /// Insertion depth [m] (scope length beyond the anus).
    pub insertion_depth: f64,
    /// Roll angle of the handle [rad].
    pub roll_angle: f64,
    /// Tip position [m].
    pub tip_position: V3,
    /// Tip direction (unit).
    pub tip_direction: V3,
    /// Node positions [m], handle (0) to tip (N).
    pub nodes: Vec<V3>,
    /// Contact slots: one per node, then one per segment midpoint, then the cap slot on the
    /// tip (see [`crate::contact::slots`]).
    pub contacts: Vec<ContactOutput>,
    /// Total contact force per node (wall + cap) [N], world frame; a segment's contact is
    /// shared by its end nodes by the lever ratio of its contact point.
    pub node_contact_force: Vec<V3>,
    /// Resultant of all contact forces the colon (not the guide) exerts on the scope [N],
    /// world frame: the reactive force of the paper's Fig. 12(c).
    pub colon_force: V3,
    /// Component of [`Self::colon_force`] resisting insertion (−F·axis) [N].
    pub colon_axial_force: f64,
    /// Number of loaded contacts inside the body.
    pub contact_count: usize,
    /// Largest contact force magnitude inside the body [N].
    pub max_contact_force: f64,
    /// Largest wall penetration [m] (≥ 0).
    pub max_penetration: f64,
    /// Elastic energy of the scope (bending + twist + axial) [J].
    pub elastic_energy: f64,
    /// Elastic energy stored in the wall springs [J].
    pub wall_energy: f64,
    /// Gravitational potential energy [J].
    pub gravity_energy: f64,
    /// Kinetic energy (dynamic mode) [J].
    pub kinetic_energy: f64,
    /// Power dissipated in the scope and the wall (the scope's viscosities vᵀDv, friction,
    /// wall damping) [W].
    pub dissipated_power: f64,
    /// Power removed by the implicit time step beyond the physical dissipation [W]: from the
    /// step's quadratic model, ½ h vᵀKv (elastic stiffness K), ½ h K u_n² per wall spring in
    /// contact, ½ |Δv|²_M / h of the inertia; → 0 as h → 0. With the other powers it closes
    /// the energy balance: ∫ input = Δ(stored) + ∫ (dissipated + integrator).
    #[serde(default)]
    pub integrator_dissipation: f64,
    /// Power delivered by the hand to the scope [W] (force mode: (thrust − c_h v)·v).
    pub input_power: f64,
    /// Interior-point iterations of the last solve (summed over retries/passes).
    pub solver_iterations: u32,
    /// Status of the last solve.
    pub solver_status: SolveStatus,
    /// Wall-clock time spent in Clarabel for this step [s].
    pub solver_time: f64,
    /// Steps retried as halves after a solver failure, since the start.
    #[serde(default)]
    pub halved_retries: u64,
    /// Steps redone as halves because they gained energy, since the start.
    #[serde(default)]
    pub energy_retries: u64,
    /// Steps accepted although they gained energy (at the last halving level), since the
    /// start.
    #[serde(default)]
    pub energy_gain_steps: u64,
    /// Deformable colon: node positions [m] (empty for a rigid colon).
    #[serde(default)]
    pub colon_nodes: Vec<V3>,
    /// Deformable colon: contact force on each colon node from the step's impulses [N]
    /// (the reaction of the scope's contacts, by the lever ratios of the wall points).
    #[serde(default)]
    pub colon_contact_force: Vec<V3>,
    /// Deformable colon: the force the colon's own equations (elastic, tethers, drag,
    /// inertia, gravity, loads) need from contact at each free node, (H v + q)_c / h [N]; zero
    /// on anchored nodes. Equal to `colon_contact_force` at a solved step: an independent
    /// check of the momentum balance.
    #[serde(default)]
    pub colon_balance_force: Vec<V3>,
    /// Deformable colon: largest displacement of a tethered node from rest (mesentery
    /// stretch) [m].
    #[serde(default)]
    pub max_tether_stretch: f64,
    /// Deformable colon: elastic energy of the colon body (axial, bending, tethers) [J].
    #[serde(default)]
    pub colon_elastic_energy: f64,
    /// Trainee metrics after this step ([`crate::metrics`]; the simulation's tracker is
    /// updated once per accepted step).
    #[serde(default)]
    pub metrics: MetricsOutputs,
}

impl StepOutputs {
    /// The scalar output named as the endoscope FMU's Real output of the same quantity
    /// (`handle_force`, `handle_torque`, `insertion_depth_actual`, `roll_angle_actual`,
    /// `tip_position[1..3]`, `tip_direction[1..3]`, `handle_wrench[1..6]`,
    /// `colon_force[1..3]`, `colon_axial_force`, `max_contact_force`, `max_penetration`,
    /// `elastic_energy`, `wall_energy`, `dissipated_power`, `input_power`,
    /// `max_tether_stretch`, `colon_elastic_energy`, and the Real trainee metrics by their
    /// names); `None` for any other name. The FMU's rows of these outputs read through it,
    /// so a name means one quantity everywhere (`ves linearize` selects outputs by it).
    #[must_use]
    pub fn scalar(&self, name: &str) -> Option<f64> {
        let indexed = |prefix: &str, n: usize| -> Option<usize> {
            let k: usize = name.strip_prefix(prefix)?.strip_suffix(']')?.parse().ok()?;
            (1..=n).contains(&k).then(|| k - 1)
        };
        if let Some(k) = indexed("tip_position[", 3) {
            return Some(self.tip_position[k]);
        }
        if let Some(k) = indexed("tip_direction[", 3) {
            return Some(self.tip_direction[k]);
        }
        if let Some(k) = indexed("handle_wrench[", 6) {
            return Some(self.handle_wrench[k]);
        }
        if let Some(k) = indexed("colon_force[", 3) {
            return Some(self.colon_force[k]);
        }
        Some(match name {
            "handle_force" => self.handle_force,
            "handle_torque" => self.handle_torque,
            "insertion_depth_actual" => self.insertion_depth,
            "roll_angle_actual" => self.roll_angle,
            "colon_axial_force" => self.colon_axial_force,
            "max_contact_force" => self.max_contact_force,
            "max_penetration" => self.max_penetration,
            "elastic_energy" => self.elastic_energy,
            "wall_energy" => self.wall_energy,
            "dissipated_power" => self.dissipated_power,
            "input_power" => self.input_power,
            "max_tether_stretch" => self.max_tether_stretch,
            "colon_elastic_energy" => self.colon_elastic_energy,
            _ => {
                let k = crate::metrics::METRIC_FIELDS
                    .iter()
                    .position(|f| f.name == name && !f.integer)?;
                self.metrics.value(k)
            }
        })
    }
}

/// Outcome of the last conic solve of a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum SolveStatus {
    /// No step taken yet.
    #[default]
    NotRun,
    /// Clarabel: `Solved`.
    Solved,
    /// Clarabel: `AlmostSolved` (reduced accuracy, accepted and counted).
    AlmostSolved,
}

impl SolveStatus {
    /// Numeric code used by the FMU and CSV output (0 not run, 1 solved, 2 almost solved).
    #[must_use]
    pub fn code(self) -> i32 {
        match self {
            SolveStatus::NotRun => 0,
            SolveStatus::Solved => 1,
            SolveStatus::AlmostSolved => 2,
        }
    }
}

/// Solver bookkeeping across the run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct SolverStats {
    pub solves: u64,
    pub solved: u64,
    pub almost_solved: u64,
    pub failures: u64,
    pub halved_retries: u64,
    /// Steps redone as halves because the linearized step gained energy.
    pub energy_retries: u64,
    /// Steps accepted at the last halving level although they gained energy.
    #[serde(default)]
    pub energy_gain_steps: u64,
    /// Extra solves re-posing contact normals along the end-of-step direction.
    #[serde(default)]
    pub normal_refinements: u64,
    /// Rebuilds of the program's sparsity pattern (a deformable colon's contact windows
    /// moved along the colon).
    #[serde(default)]
    pub relayouts: u64,
    /// Changes of the set of posed contact slots (see
    /// [`crate::contact::slots::is_candidate`]), each one a new Clarabel solver. The first
    /// build of the run and the first build after each relayout (which replaces the solver)
    /// are not counted: those are in `relayouts`.
    #[serde(default)]
    pub slot_set_changes: u64,
    /// Left-out slots that the solution violated (added back).
    #[serde(default)]
    pub slot_misses: u64,
    /// Solves redone because the solution violated left-out slots (included in `solves`).
    #[serde(default)]
    pub slot_resolves: u64,
}
