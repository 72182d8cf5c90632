//! The simulation: state, one time step as a Clarabel conic program, outputs.

use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use serde::{Deserialize, Serialize};

use crate::colon::Tube;
use crate::error::{ScenarioError, StepError};
use crate::geometry::{curvature_binormal, parallel_transport, perpendicular, M3, V3};
use crate::scenario::{DriveMode, ModelMode, Scenario};
use crate::scope::ScopeModel;
use crate::sparse::{add_upper_block, upper_block_indices, Pattern, PatternBuilder};

/// Values of the drive inputs for one step (targets at the end of the step).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct DriveInputs {
    /// Insertion depth [m] (motion mode).
    pub insertion_depth: f64,
    /// Roll angle [rad] (motion mode).
    pub roll_angle: f64,
    /// Thrust [N] (force mode).
    pub thrust_force: f64,
    /// Twist torque [N·m] (force mode).
    pub twist_torque: f64,
    /// Tip angulation up/down [rad].
    pub angulation_ud: f64,
    /// Tip angulation left/right [rad].
    pub angulation_lr: f64,
}

impl DriveInputs {
    fn check(&self) -> Result<(), StepError> {
        let vals = [
            ("insertion_depth", self.insertion_depth),
            ("roll_angle", self.roll_angle),
            ("thrust_force", self.thrust_force),
            ("twist_torque", self.twist_torque),
            ("tip_angulation_ud", self.angulation_ud),
            ("tip_angulation_lr", self.angulation_lr),
        ];
        for (name, value) in vals {
            if !value.is_finite() {
                return Err(StepError::NonFiniteInput { name, value });
            }
        }
        Ok(())
    }
}

/// The dynamic state of the scope; plain data, cloneable and serializable (FMU state).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct State {
    /// Time [s].
    pub time: f64,
    /// Node positions [m], handle (0) to tip (N).
    pub x: Vec<V3>,
    /// Segment roll angles [rad] relative to the parallel-transported frame.
    pub theta: Vec<f64>,
    /// Generalized velocities of the last step (node velocities and roll rates, interleaved).
    pub v: Vec<f64>,
    /// Warm-start polyline segment of each node's nearest-point search.
    pub proj_segment: Vec<usize>,
    /// Friction state of each contact slot (true = sliding, uses μ_d).
    pub sliding: Vec<bool>,
    /// Steps taken.
    pub steps: u64,
    /// Drive inputs of the last step (the start point of a halved-step retry).
    #[serde(default)]
    pub drive: DriveInputs,
}

impl State {
    /// Copies `other` into `self` reusing the allocations (no heap traffic once warm).
    pub fn copy_from(&mut self, other: &State) {
        self.time = other.time;
        self.x.clone_from(&other.x);
        self.theta.clone_from(&other.theta);
        self.v.clone_from(&other.v);
        self.proj_segment.clone_from(&other.proj_segment);
        self.sliding.clone_from(&other.sliding);
        self.steps = other.steps;
        self.drive = other.drive;
    }
}

/// Per-contact-slot output.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ContactOutput {
    /// Scope node the slot acts on.
    pub node: usize,
    /// Normal force on the scope [N] (world frame), = −n · `normal_force`.
    pub normal: V3,
    /// Signed normal force magnitude γ_n/h [N]; ≥ 0 (the wall only pushes).
    pub normal_force: f64,
    /// Outward contact normal n (from the centreline towards the wall, or along the tube
    /// into the cap).
    pub direction: V3,
    /// Friction force on the scope [N] (world frame).
    pub friction: V3,
    /// Signed gap at the end of the step [m] (negative = penetration).
    pub gap: f64,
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
    /// Contact slots (one per node on the wall, plus the cap slot on the tip).
    pub contacts: Vec<ContactOutput>,
    /// Total contact force per node (wall + cap) [N], world frame.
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
    /// Dissipated power (viscous + friction + wall damping) [W].
    pub dissipated_power: f64,
    /// Power delivered by the hand [W].
    pub input_power: f64,
    /// Interior-point iterations of the last solve (summed over retries/passes).
    pub solver_iterations: u32,
    /// Status of the last solve.
    pub solver_status: SolveStatus,
    /// Wall-clock time spent in Clarabel for this step [s].
    pub solver_time: f64,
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

/// A conic program as posed to Clarabel: minimize ½xᵀPx + qᵀx s.t. b − Ax ∈ K, with K =
/// {0}^zero_cone × SOC(3)^soc3_cones; P upper-triangular CSC. Includes Clarabel's solution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConicProblem {
    pub n: usize,
    pub m: usize,
    pub p_colptr: Vec<usize>,
    pub p_rowval: Vec<usize>,
    pub p_nzval: Vec<f64>,
    pub q: Vec<f64>,
    pub a_colptr: Vec<usize>,
    pub a_rowval: Vec<usize>,
    pub a_nzval: Vec<f64>,
    pub b: Vec<f64>,
    pub zero_cone: usize,
    pub soc3_cones: usize,
    /// Clarabel's primal solution.
    pub x: Vec<f64>,
    /// Clarabel's dual solution.
    pub z: Vec<f64>,
    /// Clarabel's primal objective.
    pub objective: f64,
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
}

// ---- index helpers -------------------------------------------------------------------

#[inline]
fn xdof(i: usize) -> usize {
    4 * i
}
#[inline]
fn tdof(j: usize) -> usize {
    4 * j + 3
}

/// Contact-slot geometry for the step.
#[derive(Debug, Clone, Copy, Default)]
struct SlotGeom {
    node: usize,
    n: V3,
    t1: V3,
    t2: V3,
    /// Roll coupling coefficients r (a × n)·t_k for the tangent rows, per adjacent segment.
    roll: [[f64; 2]; 2],
    gap: f64,
    k: f64,
    d: f64,
    mu: f64,
    s: f64,
    inside: bool,
    live: bool,
    /// Tangential regularization R_t of the last assembly (physical units).
    rt: f64,
}

/// Fixed structure of the conic program.
#[derive(Debug, Clone)]
struct Structure {
    n_v: usize,
    n_slots: usize,
    n_eq: usize,
    p_pat: Pattern,
    a_pat: Pattern,
    diag_idx: Vec<usize>,
    axial_idx: Vec<Vec<usize>>,
    bend_idx: Vec<Vec<usize>>,
    twist_idx: Vec<Vec<usize>>,
    /// A indices: eq rows (row, [(col, idx)]).
    eq_idx: Vec<Vec<(usize, usize)>>,
    /// A indices per slot: [row][x comp] then roll cols, gamma diag.
    slot_x_idx: Vec<[[usize; 3]; 3]>,
    slot_t_idx: Vec<[[usize; 2]; 2]>,
    slot_t_cols: Vec<[usize; 2]>,
    slot_g_idx: Vec<[usize; 3]>,
}

/// The endoscope–colon simulation.
pub struct Simulation {
    scenario: Scenario,
    model: ScopeModel,
    tube: Tube,
    state: State,
    st: Structure,
    solver: Option<DefaultSolver<f64>>,
    // scratch (allocated once)
    /// H = M + hD + h²K in physical units (P's velocity block before scaling).
    h_nz: Vec<f64>,
    p_nz: Vec<f64>,
    a_nz: Vec<f64>,
    q: Vec<f64>,
    b: Vec<f64>,
    f: Vec<f64>,
    sigma: Vec<f64>,
    slot_geom: Vec<SlotGeom>,
    edges: Vec<V3>,
    tangents: Vec<V3>,
    frames: Vec<V3>,
    rest_kappa: Vec<V3>,
    jt_gamma: Vec<f64>,
    hv: Vec<f64>,
    outputs: StepOutputs,
    stats: SolverStats,
    ext_force: Vec<V3>,
    ext_torque: Vec<f64>,
    vhat_shift: Vec<f64>,
    step_backup: State,
    guard_backup: State,
    pending_sliding: Vec<bool>,
    iters_this_step: u32,
    solve_time_this_step: f64,
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("time", &self.state.time)
            .field("nodes", &self.model.n_nodes())
            .finish()
    }
}

const CAP_ACTIVE_MARGIN: f64 = 1.0;
const MAX_NORMAL_REFINEMENTS: usize = 3;
/// Step halvings (solver failure or energy guard) before giving up / accepting.
const MAX_HALVINGS: u32 = 3;
const FAR_GAP: f64 = 1.0;

impl Simulation {
    /// Builds a simulation from a scenario (validated here again).
    pub fn new(scenario: &Scenario) -> Result<Simulation, ScenarioError> {
        scenario.validate()?;
        let model = ScopeModel::new(&scenario.scope);
        let len = model.length();
        let tube = Tube::new(&scenario.colon, scenario.scope.radius, len + 0.05);
        let n = model.n_seg;
        let n_nodes = n + 1;
        let n_v = 4 * n + 3;
        let n_slots = n_nodes + usize::from(tube.capped());
        let n_eq = match scenario.drive.mode {
            DriveMode::Motion => 4,
            DriveMode::Force => 2,
        };

        // Initial configuration: the scope laid along the tube centreline, the tip at depth
        // `initial_depth`: node positions on the centreline with chords equal to the rest
        // lengths (each found by bisection on the arc length beyond the previous node).
        let d0 = scenario.drive.initial_depth;
        let mut x = Vec::with_capacity(n_nodes);
        let mut proj_segment = Vec::with_capacity(n_nodes);
        let mut s_prev = d0 - len;
        x.push(tube.point_at(s_prev).0);
        proj_segment.push(tube.segment_at(s_prev));
        for i in 1..n_nodes {
            let l = model.rest_len[i - 1];
            let prev = x[i - 1];
            let (mut lo, mut hi) = (s_prev, s_prev + l);
            // The chord is at most the arc: extend `hi` until the chord reaches `l`
            // (beyond the cap the centreline continues straight, so this terminates).
            while (tube.point_at(hi).0 - prev).norm() < l {
                hi += l;
            }
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if (tube.point_at(mid).0 - prev).norm() < l {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            s_prev = 0.5 * (lo + hi);
            x.push(tube.point_at(s_prev).0);
            proj_segment.push(tube.segment_at(s_prev));
        }
        let state = State {
            time: 0.0,
            x,
            theta: vec![0.0; n],
            v: vec![0.0; n_v],
            proj_segment,
            sliding: vec![false; n_slots],
            steps: 0,
            drive: DriveInputs::default(),
        };

        let st = Self::structure(n, n_slots, n_eq);
        let mut sim = Simulation {
            scenario: scenario.clone(),
            h_nz: vec![0.0; st.p_pat.nnz()],
            p_nz: vec![0.0; st.p_pat.nnz()],
            a_nz: vec![0.0; st.a_pat.nnz()],
            q: vec![0.0; n_v + 3 * n_slots],
            b: vec![0.0; n_eq + 3 * n_slots],
            f: vec![0.0; n_v],
            sigma: vec![1.0; n_v + 3 * n_slots],
            slot_geom: vec![SlotGeom::default(); n_slots],
            edges: vec![V3::zeros(); n],
            tangents: vec![V3::zeros(); n],
            frames: vec![V3::zeros(); n],
            rest_kappa: vec![V3::zeros(); n],
            jt_gamma: vec![0.0; n_v],
            hv: vec![0.0; n_v],
            outputs: StepOutputs::default(),
            stats: SolverStats::default(),
            ext_force: vec![V3::zeros(); n_nodes],
            ext_torque: vec![0.0; n],
            model,
            tube,
            state,
            st,
            solver: None,
            vhat_shift: vec![0.0; n_slots],
            step_backup: State::default(),
            guard_backup: State::default(),
            pending_sliding: Vec::new(),
            iters_this_step: 0,
            solve_time_this_step: 0.0,
        };
        sim.state.drive = sim.inputs_at(0.0);
        sim.refresh_projections();
        sim.compute_outputs_static();
        Ok(sim)
    }

    fn structure(n: usize, n_slots: usize, n_eq: usize) -> Structure {
        let n_nodes = n + 1;
        let n_v = 4 * n + 3;
        let nx = |i: usize| [xdof(i), xdof(i) + 1, xdof(i) + 2];
        let mut pb = PatternBuilder::default();
        let mut axial_dofs = Vec::new();
        let mut bend_dofs = Vec::new();
        let mut twist_dofs = Vec::new();
        for j in 0..n {
            let d: Vec<usize> = nx(j).into_iter().chain(nx(j + 1)).collect();
            add_upper_block(&mut pb, &d);
            axial_dofs.push(d);
        }
        // Bending joint 0 (clamp): nodes 0, 1. Joints i ≥ 1: nodes i-1, i, i+1.
        bend_dofs.push(nx(0).into_iter().chain(nx(1)).collect::<Vec<_>>());
        for i in 1..n {
            bend_dofs.push(
                nx(i - 1)
                    .into_iter()
                    .chain(nx(i))
                    .chain(nx(i + 1))
                    .collect(),
            );
        }
        for d in &bend_dofs {
            add_upper_block(&mut pb, d);
        }
        twist_dofs.push(vec![tdof(0)]);
        for i in 1..n {
            twist_dofs.push(vec![tdof(i - 1), tdof(i)]);
        }
        for d in &twist_dofs {
            add_upper_block(&mut pb, d);
        }
        for k in 0..n_v {
            pb.add(k, k);
        }
        for k in 0..3 * n_slots {
            pb.add(n_v + k, n_v + k);
        }
        let n_z = n_v + 3 * n_slots;
        let p_pat = pb.build(n_z, n_z);
        let diag_idx = (0..n_z).map(|k| p_pat.index(k, k)).collect();
        let axial_idx = axial_dofs
            .iter()
            .map(|d| upper_block_indices(&p_pat, d))
            .collect();
        let bend_idx = bend_dofs
            .iter()
            .map(|d| upper_block_indices(&p_pat, d))
            .collect();
        let twist_idx = twist_dofs
            .iter()
            .map(|d| upper_block_indices(&p_pat, d))
            .collect();

        // A: eq rows then 3 rows per slot.
        let mut ab = PatternBuilder::default();
        let mut eq_cols: Vec<Vec<usize>> = Vec::new();
        for r in 0..n_eq {
            let cols: Vec<usize> = if r < 3 { nx(0).to_vec() } else { vec![tdof(0)] };
            for &c in &cols {
                ab.add(r, c);
            }
            eq_cols.push(cols);
        }
        let mut slot_t_cols = Vec::with_capacity(n_slots);
        for sl in 0..n_slots {
            let node = if sl < n_nodes { sl } else { n };
            let r0 = n_eq + 3 * sl;
            for r in 0..3 {
                for c in nx(node) {
                    ab.add(r0 + r, c);
                }
                ab.add(r0 + r, n_v + 3 * sl + r);
            }
            // Roll coupling on the tangent rows (wall slots only).
            let cols = if sl < n_nodes {
                let a = if node > 0 { tdof(node - 1) } else { tdof(0) };
                let b = if node < n { tdof(node) } else { tdof(n - 1) };
                [a, b]
            } else {
                [usize::MAX, usize::MAX]
            };
            if cols[0] != usize::MAX {
                for r in 1..3 {
                    ab.add(r0 + r, cols[0]);
                    ab.add(r0 + r, cols[1]);
                }
            }
            slot_t_cols.push(cols);
        }
        let m = n_eq + 3 * n_slots;
        let a_pat = ab.build(m, n_z);
        let eq_idx = eq_cols
            .iter()
            .enumerate()
            .map(|(r, cols)| cols.iter().map(|&c| (c, a_pat.index(r, c))).collect())
            .collect();
        let mut slot_x_idx = Vec::with_capacity(n_slots);
        let mut slot_t_idx = Vec::with_capacity(n_slots);
        let mut slot_g_idx = Vec::with_capacity(n_slots);
        for sl in 0..n_slots {
            let node = if sl < n_nodes { sl } else { n };
            let r0 = n_eq + 3 * sl;
            let mut xi = [[0usize; 3]; 3];
            let mut gi = [0usize; 3];
            for r in 0..3 {
                for (c, col) in nx(node).into_iter().enumerate() {
                    xi[r][c] = a_pat.index(r0 + r, col);
                }
                gi[r] = a_pat.index(r0 + r, n_v + 3 * sl + r);
            }
            let cols = slot_t_cols[sl];
            let mut ti = [[usize::MAX; 2]; 2];
            if cols[0] != usize::MAX {
                for r in 0..2 {
                    ti[r][0] = a_pat.index(r0 + 1 + r, cols[0]);
                    ti[r][1] = a_pat.index(r0 + 1 + r, cols[1]);
                }
            }
            slot_x_idx.push(xi);
            slot_t_idx.push(ti);
            slot_g_idx.push(gi);
        }
        Structure {
            n_v,
            n_slots,
            n_eq,
            p_pat,
            a_pat,
            diag_idx,
            axial_idx,
            bend_idx,
            twist_idx,
            eq_idx,
            slot_x_idx,
            slot_t_idx,
            slot_t_cols,
            slot_g_idx,
        }
    }

    // ---- accessors ---------------------------------------------------------------------

    /// The scenario this simulation runs.
    #[must_use]
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    /// Discretized scope.
    #[must_use]
    pub fn scope(&self) -> &ScopeModel {
        &self.model
    }
    /// The tube (guide + colon).
    #[must_use]
    pub fn tube(&self) -> &Tube {
        &self.tube
    }
    /// Current state.
    #[must_use]
    pub fn state(&self) -> &State {
        &self.state
    }
    /// Replaces the state (e.g. FMU state restore). The state must come from a simulation of
    /// the same scenario.
    pub fn set_state(&mut self, s: State) -> Result<(), StepError> {
        if s.x.len() != self.state.x.len()
            || s.theta.len() != self.state.theta.len()
            || s.v.len() != self.state.v.len()
            || s.sliding.len() != self.state.sliding.len()
            || s.proj_segment.len() != self.state.proj_segment.len()
        {
            return Err(StepError::Setup(
                "state does not match this scenario's discretization".into(),
            ));
        }
        if s.x.iter().any(|p| !p.iter().all(|c| c.is_finite()))
            || s.theta.iter().any(|t| !t.is_finite())
        {
            return Err(StepError::NonFiniteState { time: s.time });
        }
        self.state = s;
        self.compute_outputs_static();
        Ok(())
    }
    /// Outputs of the last step (or of the initial state).
    #[must_use]
    pub fn outputs(&self) -> &StepOutputs {
        &self.outputs
    }
    /// Solver counters.
    #[must_use]
    pub fn stats(&self) -> SolverStats {
        self.stats
    }
    /// Current time [s].
    #[must_use]
    pub fn time(&self) -> f64 {
        self.state.time
    }
    /// Adds an external point force on a node [N] (held until changed); used by analytic
    /// validation cases.
    pub fn set_external_force(&mut self, node: usize, f: V3) {
        self.ext_force[node] = f;
    }
    /// Adds an external torque about the axis of segment `seg` [N·m] (held until changed);
    /// used by analytic validation cases.
    pub fn set_external_torque(&mut self, seg: usize, t: f64) {
        self.ext_torque[seg] = t;
    }

    /// Contact parameters may be changed between steps (FMU tunable parameters).
    pub fn set_contact_law(
        &mut self,
        wall_stiffness: f64,
        wall_damping: f64,
        mu_static: f64,
        mu_kinetic: f64,
    ) -> Result<(), ScenarioError> {
        let mut sc = self.scenario.clone();
        sc.contact.wall_stiffness = wall_stiffness;
        sc.contact.wall_damping = wall_damping;
        sc.contact.mu_static = mu_static;
        sc.contact.mu_kinetic = mu_kinetic;
        sc.validate()?;
        self.scenario = sc;
        Ok(())
    }

    /// Drive inputs from the scenario's programs at time `t`.
    #[must_use]
    pub fn inputs_at(&self, t: f64) -> DriveInputs {
        let d = &self.scenario.drive;
        DriveInputs {
            insertion_depth: match d.mode {
                DriveMode::Motion => d.insertion.eval(t),
                DriveMode::Force => self.insertion_depth(),
            },
            roll_angle: match d.mode {
                DriveMode::Motion => d.roll.eval(t),
                DriveMode::Force => self.state.theta[0],
            },
            thrust_force: d.thrust.eval(t),
            twist_torque: d.twist.eval(t),
            angulation_ud: d.angulation_ud.eval(t),
            angulation_lr: d.angulation_lr.eval(t),
        }
    }

    /// Insertion depth [m] = scope length beyond the anus, from the handle position.
    #[must_use]
    pub fn insertion_depth(&self) -> f64 {
        self.tube.axis.dot(&self.state.x[0]) + self.model.length()
    }

    /// Advances by `h` using the scenario's drive programs.
    pub fn step_scripted(&mut self, h: f64) -> Result<&StepOutputs, StepError> {
        let inp = self.inputs_at(self.state.time + h);
        self.step(h, &inp)
    }

    /// Advances by `h` [s] with the given drive inputs (targets at the end of the step).
    /// On a solver failure the step is retried as two halves (twice), then a typed error
    /// is returned and the state is left unchanged.
    pub fn step(&mut self, h: f64, inputs: &DriveInputs) -> Result<&StepOutputs, StepError> {
        inputs.check()?;
        if !(h.is_finite() && h > 0.0) {
            return Err(StepError::NonFiniteInput {
                name: "step size",
                value: h,
            });
        }
        let mut saved = std::mem::take(&mut self.step_backup);
        saved.copy_from(&self.state);
        let t0 = self.state.time;
        let d0 = self.state.drive;
        self.iters_this_step = 0;
        self.solve_time_this_step = 0.0;
        let r = self.step_adaptive(h, &d0, inputs, t0, MAX_HALVINGS);
        if r.is_err() {
            self.state.copy_from(&saved);
            self.compute_outputs_static();
        }
        self.step_backup = saved;
        r?;
        self.state.drive = *inputs;
        Ok(&self.outputs)
    }

    fn step_adaptive(
        &mut self,
        h: f64,
        from: &DriveInputs,
        to: &DriveInputs,
        t_start: f64,
        depth: u32,
    ) -> Result<(), StepError> {
        match self.step_once(h, to, depth > 0) {
            Ok(()) => Ok(()),
            Err(StepError::EnergyGain { .. }) => {
                // Energy guard: the linearized step gained energy; redo it as two halves.
                self.stats.energy_retries += 1;
                let half = h / 2.0;
                let mid = lerp_inputs(from, to, 0.5);
                self.step_adaptive(half, from, &mid, t_start, depth - 1)?;
                self.step_adaptive(half, &mid, to, t_start + half, depth - 1)
            }
            Err(StepError::SolverFailed { status, .. }) if depth > 0 => {
                self.stats.halved_retries += 1;
                let half = h / 2.0;
                let mid = lerp_inputs(from, to, 0.5);
                self.step_adaptive(half, from, &mid, t_start, depth - 1)
                    .and_then(|()| self.step_adaptive(half, &mid, to, t_start + half, depth - 1))
                    .map_err(|e| match e {
                        StepError::SolverFailed { .. } => StepError::SolverFailed {
                            time: t_start,
                            status: status.clone(),
                            min_step: half / 2f64.powi(depth as i32 - 1),
                        },
                        other => other,
                    })
            }
            Err(e) => Err(e),
        }
    }

    fn refresh_projections(&mut self) {
        for i in 0..self.state.x.len() {
            let p = self
                .tube
                .project_from(&self.state.x[i], self.state.proj_segment[i]);
            self.state.proj_segment[i] = p.segment;
        }
    }

    /// Geometry of the chain: edges, tangents, material frames and rest curvature.
    fn chain_geometry(&mut self, inputs: &DriveInputs) {
        let n = self.model.n_seg;
        let x = &self.state.x;
        for j in 0..n {
            self.edges[j] = x[j + 1] - x[j];
            self.tangents[j] = self.edges[j].normalize();
        }
        // Reference frame: handle "up" parallel-transported along the chain, then rotated
        // by the segment roll θ_j (material frame m1).
        let up = V3::new(
            self.scenario.scope.up[0],
            self.scenario.scope.up[1],
            self.scenario.scope.up[2],
        );
        let axis = self.tube.axis;
        let mut u = perpendicular(&axis, &up);
        let mut t_prev = axis;
        for j in 0..n {
            u = parallel_transport(&u, &t_prev, &self.tangents[j]);
            u = (u - self.tangents[j] * self.tangents[j].dot(&u)).normalize();
            t_prev = self.tangents[j];
            let th = self.state.theta[j];
            self.frames[j] = u * th.cos() + self.tangents[j].cross(&u) * th.sin();
        }
        let total = (inputs.angulation_ud.powi(2) + inputs.angulation_lr.powi(2)).sqrt();
        for i in 0..n {
            let share = self.model.angulation_share[i];
            if share == 0.0 || total == 0.0 {
                self.rest_kappa[i] = V3::zeros();
                continue;
            }
            let t = self.tangents[i - 1];
            let m1 = self.frames[i - 1];
            let m2 = t.cross(&m1);
            let phi = total * share;
            let dir = (m2 * inputs.angulation_ud - m1 * inputs.angulation_lr) / total;
            self.rest_kappa[i] = dir * (2.0 * (0.5 * phi).tan());
        }
    }

    /// Roll coupling of a contact at `node` with normal `n` and tangents `t1`, `t2`: the
    /// tangential slip velocity per unit roll rate, r·(a × n)·t_k, with a the scope axis at
    /// the node (mean of the adjacent segments' tangents); the two columns (the adjacent
    /// segments' roll angles) share it equally.
    fn roll_coupling(&self, node: usize, n: &V3, t1: &V3, t2: &V3) -> [[f64; 2]; 2] {
        let last = self.model.n_seg;
        let a = if node == 0 {
            self.tangents[0]
        } else if node == last {
            self.tangents[last - 1]
        } else {
            (self.tangents[node - 1] + self.tangents[node]).normalize()
        };
        let axn = a.cross(n) * (0.5 * self.model.radius);
        let (c1, c2) = (axn.dot(t1), axn.dot(t2));
        [[c1, c1], [c2, c2]]
    }

    /// Contact geometry of every slot at the start of the step.
    fn contact_geometry(&mut self) {
        let n = self.model.n_seg;
        let r = self.model.radius;
        let ct = &self.scenario.contact;
        let tau_d = ct.wall_damping / ct.wall_stiffness;
        let n_nodes = n + 1;
        for sl in 0..self.st.n_slots {
            let mut g = SlotGeom::default();
            if sl < n_nodes {
                let i = sl;
                let x = self.state.x[i];
                let p = self.tube.project_from(&x, self.state.proj_segment[i]);
                self.state.proj_segment[i] = p.segment;
                let d = x - p.foot;
                let dist = d.norm();
                let nrm = if dist > 1e-12 {
                    d / dist
                } else {
                    perpendicular(&p.tangent, &V3::z())
                };
                let t1 = perpendicular(&nrm, &p.tangent);
                let t2 = nrm.cross(&t1);
                g.node = i;
                g.n = nrm;
                g.t1 = t1;
                g.t2 = t2;
                g.gap = (self.tube.radius(p.s) - r) - dist;
                g.s = p.s;
                g.inside = !Tube::in_guide(p.s);
                if g.inside {
                    g.k = ct.wall_stiffness;
                    g.d = ct.wall_damping;
                    g.mu = if self.state.sliding[sl] {
                        ct.mu_kinetic
                    } else {
                        ct.mu_static
                    };
                } else {
                    g.k = ct.guide_stiffness;
                    g.d = ct.guide_stiffness * tau_d.max(1e-3);
                    g.mu = 0.0;
                }
                g.roll = self.roll_coupling(i, &nrm, &t1, &t2);
                g.live = g.gap < FAR_GAP;
            } else {
                // Cap slot on the tip node: flat plane at the end of the centreline.
                let x = self.state.x[n];
                let s_end = self.tube.s_end();
                let (c_end, t_end) = self.tube.point_at(s_end);
                let s_tip = self.tube.project_from(&x, self.state.proj_segment[n]).s;
                g.node = n;
                g.n = t_end;
                g.t1 = perpendicular(&t_end, &V3::z());
                g.t2 = t_end.cross(&g.t1);
                g.s = s_end;
                g.inside = true;
                g.k = ct.wall_stiffness;
                g.d = ct.wall_damping;
                g.mu = if self.state.sliding[sl] {
                    ct.mu_kinetic
                } else {
                    ct.mu_static
                };
                let reach = self.tube.radius(s_end) + r + CAP_ACTIVE_MARGIN * r;
                if s_tip > s_end - reach {
                    g.gap = (c_end - x).dot(&t_end) - r;
                    g.live = true;
                } else {
                    g.gap = FAR_GAP;
                    g.live = false;
                }
            }
            if g.gap > FAR_GAP {
                g.gap = FAR_GAP;
            }
            self.slot_geom[sl] = g;
        }
    }

    /// Assembles forces f, H (into p_nz, physical units) and returns nothing; also the
    /// elastic energy of the current configuration.
    fn assemble_elastic(&mut self, h: f64, inputs: &DriveInputs) {
        let n = self.model.n_seg;
        let m = &self.model;
        let sc = &self.scenario;
        let dynamic = sc.mode == ModelMode::Dynamic;
        let (hk, hd) = (h * h, h);
        self.f.iter_mut().for_each(|v| *v = 0.0);
        self.h_nz.iter_mut().for_each(|v| *v = 0.0);
        let add_f = |f: &mut [f64], i: usize, v: &V3| {
            f[xdof(i)] += v.x;
            f[xdof(i) + 1] += v.y;
            f[xdof(i) + 2] += v.z;
        };
        // Axial springs.
        let mut kloc = [0.0f64; 81];
        for j in 0..n {
            let e = self.edges[j];
            let len = e.norm();
            let t = self.tangents[j];
            let k = m.axial_k[j];
            let tension = k * (len - m.rest_len[j]);
            add_f(&mut self.f, j, &(t * tension));
            add_f(&mut self.f, j + 1, &(t * -tension));
            let ttt = t * t.transpose();
            let geo = k * (1.0 - m.rest_len[j] / len).max(0.0);
            let bmat: M3 = ttt * (hk * k + hd * m.axial_c[j]) + (M3::identity() - ttt) * (hk * geo);
            for a in 0..6 {
                for bb in 0..6 {
                    let sgn = if (a < 3) == (bb < 3) { 1.0 } else { -1.0 };
                    kloc[a * 6 + bb] = sgn * bmat[(a % 3, bb % 3)];
                }
            }
            crate::sparse::scatter_upper(&mut self.h_nz, &self.st.axial_idx[j], &kloc[..36], 1.0);
        }
        // Bending joints (Gauss–Newton stiffness k JᵀJ, damping c JᵀJ).
        let axis = self.tube.axis;
        for i in 0..n {
            let (ea, eb) = if i == 0 {
                (axis * m.rest_len[0], self.edges[0])
            } else {
                (self.edges[i - 1], self.edges[i])
            };
            let (kb, ga, gb) = curvature_binormal(&ea, &eb);
            let res = kb - self.rest_kappa[i];
            let k = m.bend_k[i];
            // Jacobian blocks w.r.t. the nodes involved.
            let blocks: [M3; 3];
            let nb;
            if i == 0 {
                blocks = [-gb, gb, M3::zeros()];
                nb = 2;
            } else {
                blocks = [-ga, ga - gb, gb];
                nb = 3;
            }
            let first = if i == 0 { 0 } else { i - 1 };
            for (bi, jb) in blocks.iter().take(nb).enumerate() {
                let fi = jb.transpose() * res * -k;
                add_f(&mut self.f, first + bi, &fi);
            }
            let w = hk * k + hd * m.bend_c[i];
            let d = 3 * nb;
            for a in 0..nb {
                for bb in 0..nb {
                    let blk = blocks[a].transpose() * blocks[bb] * w;
                    for r in 0..3 {
                        for c in 0..3 {
                            kloc[(3 * a + r) * d + 3 * bb + c] = blk[(r, c)];
                        }
                    }
                }
            }
            crate::sparse::scatter_upper(&mut self.h_nz, &self.st.bend_idx[i], &kloc[..d * d], 1.0);
        }
        // Twist joints.
        for i in 1..n {
            let k = m.twist_k[i];
            let tau = k * (self.state.theta[i] - self.state.theta[i - 1]);
            self.f[tdof(i - 1)] += tau;
            self.f[tdof(i)] -= tau;
            let w = hk * k + hd * m.twist_c[i];
            let kl = [w, -w, -w, w];
            crate::sparse::scatter_upper(&mut self.h_nz, &self.st.twist_idx[i], &kl, 1.0);
        }
        // Diagonal terms: drag, mass, roll drag, root joint damping.
        let g = V3::new(sc.gravity[0], sc.gravity[1], sc.gravity[2]);
        for i in 0..=n {
            let c = sc.scope.drag * m.node_len[i];
            let mass = if dynamic { m.node_mass[i] } else { 0.0 };
            for c3 in 0..3 {
                self.h_nz[self.st.diag_idx[xdof(i) + c3]] += hd * c + mass;
            }
            add_f(&mut self.f, i, &(g * m.node_mass[i]));
            add_f(&mut self.f, i, &self.ext_force[i]);
        }
        for j in 0..n {
            self.f[tdof(j)] += self.ext_torque[j];
            let c = sc.scope.roll_drag * m.rest_len[j];
            let inertia = if dynamic { m.seg_inertia[j] } else { 0.0 };
            self.h_nz[self.st.diag_idx[tdof(j)]] += hd * c + inertia;
        }
        self.h_nz[self.st.diag_idx[tdof(0)]] += hd * sc.scope.roll_damping;
        // Thrust damping along the axis at the root (a aᵀ).
        let aat = axis * axis.transpose();
        let idx0 = &self.st.axial_idx[0];
        for r in 0..3 {
            for c in 0..3 {
                let id = idx0[r * 6 + c];
                if id != usize::MAX {
                    self.h_nz[id] += hd * sc.scope.thrust_damping * aat[(r, c)];
                }
            }
        }
        if sc.drive.mode == DriveMode::Force {
            add_f(&mut self.f, 0, &(axis * inputs.thrust_force));
            self.f[tdof(0)] += inputs.twist_torque;
        }
    }

    /// Elastic, wall and gravity energies of the current configuration.
    fn energies(&self) -> (f64, f64, f64) {
        let n = self.model.n_seg;
        let m = &self.model;
        let x = &self.state.x;
        let mut el = 0.0;
        for j in 0..n {
            let len = (x[j + 1] - x[j]).norm();
            el += 0.5 * m.axial_k[j] * (len - m.rest_len[j]).powi(2);
        }
        for i in 0..n {
            let (ea, eb) = if i == 0 {
                (self.tube.axis * m.rest_len[0], x[1] - x[0])
            } else {
                (x[i] - x[i - 1], x[i + 1] - x[i])
            };
            let (kb, _, _) = curvature_binormal(&ea, &eb);
            el += 0.5 * m.bend_k[i] * (kb - self.rest_kappa[i]).norm_squared();
        }
        for i in 1..n {
            el += 0.5 * m.twist_k[i] * (self.state.theta[i] - self.state.theta[i - 1]).powi(2);
        }
        let mut wall = 0.0;
        for g in &self.slot_geom {
            if g.gap < 0.0 {
                wall += 0.5 * g.k * g.gap * g.gap;
            }
        }
        let gv = V3::new(
            self.scenario.gravity[0],
            self.scenario.gravity[1],
            self.scenario.gravity[2],
        );
        let grav: f64 = (0..=n).map(|i| -m.node_mass[i] * gv.dot(&x[i])).sum();
        (el, wall, grav)
    }

    /// Potential energy of the current state (elastic + wall + gravity − work potential of
    /// the constant external loads), evaluated with fresh contact geometry. Used by the
    /// energy invariants.
    pub fn potential_energy(&mut self) -> f64 {
        let inp = self.state.drive;
        self.chain_geometry(&inp);
        self.contact_geometry();
        let (el, wall, grav) = self.energies();
        let ext: f64 = (0..self.state.x.len())
            .map(|i| -self.ext_force[i].dot(&self.state.x[i]))
            .sum();
        el + wall + grav + ext
    }

    /// One step of `h`. With `guard`, a step whose total energy rises by more than the
    /// work done by the hand (beyond round-off) is undone and reported as
    /// [`StepError::EnergyGain`], so that the caller retries it as two halves. The
    /// linearization of the contact geometry and of the bending stiffness is exact only to
    /// first order in the step; this guard makes every accepted step dissipative.
    fn step_once(&mut self, h: f64, inputs: &DriveInputs, guard: bool) -> Result<(), StepError> {
        let e0 = if guard {
            self.total_energy(inputs)
        } else {
            0.0
        };
        let mut before = std::mem::take(&mut self.guard_backup);
        if guard {
            before.copy_from(&self.state);
        }
        let r = self.solve_velocity(h, inputs);
        if let Err(e) = r {
            self.guard_backup = before;
            return Err(e);
        }
        self.finish_step(h, inputs, true);
        if guard {
            let e1 = self.total_energy(inputs);
            let axis = self.tube.axis;
            let w = &self.outputs.handle_wrench;
            let f_hand = V3::new(w[0], w[1], w[2]);
            let (thrust_mode, applied_f, applied_t) = match self.scenario.drive.mode {
                DriveMode::Force => (true, inputs.thrust_force, inputs.twist_torque),
                DriveMode::Motion => (false, 0.0, 0.0),
            };
            // Work of the hand over the step (in force mode the thrust/twist work is part of
            // the total energy as a load potential, only the lateral pin remains).
            let dx0 = self.state.x[0] - before.x[0];
            let dth0 = self.state.theta[0] - before.theta[0];
            let mut work = f_hand.dot(&dx0) + self.outputs.handle_torque * dth0;
            if thrust_mode {
                work -= applied_f * axis.dot(&dx0) + applied_t * dth0;
            }
            let tol = 1e-7 * (e0.abs() + work.abs()) + 1e-12;
            if e1 - e0 > work + tol {
                self.state.copy_from(&before);
                self.guard_backup = before;
                return Err(StepError::EnergyGain {
                    time: self.state.time,
                    gain: e1 - e0 - work,
                });
            }
        }
        self.guard_backup = before;
        Ok(())
    }

    /// Total mechanical energy for the guard: elastic + wall + gravity + kinetic, minus the
    /// work potential of the constant loads (external forces, and thrust/twist in force
    /// mode).
    fn total_energy(&mut self, inputs: &DriveInputs) -> f64 {
        self.chain_geometry(inputs);
        self.contact_geometry();
        let (el, wall, grav) = self.energies();
        let mut e = el + wall + grav;
        for i in 0..self.state.x.len() {
            e -= self.ext_force[i].dot(&self.state.x[i]);
        }
        for j in 0..self.state.theta.len() {
            e -= self.ext_torque[j] * self.state.theta[j];
        }
        if self.scenario.drive.mode == DriveMode::Force {
            e -= inputs.thrust_force * self.tube.axis.dot(&self.state.x[0])
                + inputs.twist_torque * self.state.theta[0];
        }
        if self.scenario.mode == ModelMode::Dynamic {
            let m = &self.model;
            for i in 0..m.n_nodes() {
                for c in 0..3 {
                    e += 0.5 * m.node_mass[i] * self.state.v[xdof(i) + c].powi(2);
                }
            }
            for j in 0..m.n_seg {
                e += 0.5 * m.seg_inertia[j] * self.state.v[tdof(j)].powi(2);
            }
        }
        e
    }

    /// Solves the conic program of a step of size `h` at the current state, leaving the
    /// velocities in `state.v` (no integration).
    fn solve_velocity(&mut self, h: f64, inputs: &DriveInputs) -> Result<(), StepError> {
        let passes = self.scenario.solver.fixed_point_passes;
        self.chain_geometry(inputs);
        self.contact_geometry();
        self.assemble_elastic(h, inputs);
        self.vhat_shift.iter_mut().for_each(|v| *v = 0.0);
        let mut refinements = 0;
        let mut pass = 0;
        while pass <= passes {
            let shift = std::mem::take(&mut self.vhat_shift);
            self.assemble_contacts(h, inputs, &shift);
            self.vhat_shift = shift;
            self.solve()?;
            // Contact normals are linearized at the start of the step. A node near the
            // centreline has an ill-defined normal; if the step carries it through the wall
            // in another direction, re-pose the contact along the end-of-step direction.
            if refinements < MAX_NORMAL_REFINEMENTS && self.refine_normals(h) {
                refinements += 1;
                continue;
            }
            if pass < passes {
                // Acary–Cadoux: shift v̂_n by μ‖u_t‖ of sliding contacts and re-solve.
                for sl in 0..self.st.n_slots {
                    let mu = self.slot_geom[sl].mu;
                    let (_, ut1, ut2) = self.slot_velocity(sl);
                    self.vhat_shift[sl] = mu * (ut1 * ut1 + ut2 * ut2).sqrt();
                }
            }
            pass += 1;
        }
        Ok(())
    }

    /// Re-poses wall contacts whose end-of-step position penetrates the wall deeper than the
    /// linearized gap predicted (by more than 10% of the clearance and 10 µm): the normal is
    /// replaced by the direction of the predicted position. Returns whether any changed.
    fn refine_normals(&mut self, h: f64) -> bool {
        let r = self.model.radius;
        let n_nodes = self.model.n_nodes();
        let mut changed = false;
        for sl in 0..n_nodes {
            let g = self.slot_geom[sl];
            let i = g.node;
            let vi = V3::new(
                self.state.v[xdof(i)],
                self.state.v[xdof(i) + 1],
                self.state.v[xdof(i) + 2],
            );
            let x0 = self.state.x[i];
            let x1 = x0 + vi * h;
            let p1 = self.tube.project_from(&x1, self.state.proj_segment[i]);
            let d1 = x1 - p1.foot;
            let dist1 = d1.norm();
            let clearance = self.tube.radius(p1.s) - r;
            let true_gap = clearance - dist1;
            let lin_gap = g.gap + h * (-g.n.dot(&vi));
            if true_gap < 0.0 && true_gap < lin_gap - (0.1 * clearance).max(1e-5) && dist1 > 1e-12 {
                let n_new = d1 / dist1;
                if n_new.dot(&g.n) > 0.9999 {
                    continue;
                }
                let p0 = self.tube.project_from(&x0, self.state.proj_segment[i]);
                let t1 = perpendicular(&n_new, &p0.tangent);
                let t2 = n_new.cross(&t1);
                let roll = self.roll_coupling(i, &n_new, &t1, &t2);
                let geo = &mut self.slot_geom[sl];
                geo.n = n_new;
                geo.t1 = t1;
                geo.t2 = t2;
                geo.gap = (self.tube.radius(p0.s) - r) - n_new.dot(&(x0 - p0.foot));
                geo.roll = roll;
                geo.live = true;
                changed = true;
            }
        }
        changed
    }

    /// Takes a step of `h` with `inputs` and returns its outputs, then restores the state,
    /// the outputs and the counters as they were: a side-effect-free "what if" used for
    /// finite-difference haptic stiffness (directional derivatives).
    pub fn probe(&mut self, h: f64, inputs: &DriveInputs) -> Result<StepOutputs, StepError> {
        let state = self.state.clone();
        let outputs = self.outputs.clone();
        let stats = self.stats;
        let r = self.step(h, inputs).cloned();
        self.state = state;
        self.outputs = outputs;
        self.stats = stats;
        r
    }

    /// The conic program of the last solve, in Clarabel's (scaled) form, as plain data: for
    /// cross-checking with an independent solver.
    #[must_use]
    pub fn last_problem(&self) -> ConicProblem {
        let s = self.solver.as_ref();
        ConicProblem {
            n: self.st.p_pat.n,
            m: self.st.a_pat.m,
            p_colptr: self.st.p_pat.colptr.clone(),
            p_rowval: self.st.p_pat.rowval.clone(),
            p_nzval: self.p_nz.clone(),
            q: self.q.clone(),
            a_colptr: self.st.a_pat.colptr.clone(),
            a_rowval: self.st.a_pat.rowval.clone(),
            a_nzval: self.a_nz.clone(),
            b: self.b.clone(),
            zero_cone: self.st.n_eq,
            soc3_cones: self.st.n_slots,
            x: s.map(|s| s.solution.x.clone()).unwrap_or_default(),
            z: s.map(|s| s.solution.z.clone()).unwrap_or_default(),
            objective: s.map(|s| s.solution.obj_val).unwrap_or(f64::NAN),
        }
    }

    // ---- model-exchange view ------------------------------------------------------------

    /// Number of continuous states: node positions (3 per node) and segment rolls.
    #[must_use]
    pub fn n_states(&self) -> usize {
        3 * self.model.n_nodes() + self.model.n_seg
    }

    /// Writes the continuous states (x₀…x_N, then θ₀…θ_{N−1}).
    pub fn get_continuous_states(&self, out: &mut [f64]) {
        let nn = self.model.n_nodes();
        for i in 0..nn {
            out[3 * i..3 * i + 3].copy_from_slice(self.state.x[i].as_slice());
        }
        out[3 * nn..3 * nn + self.model.n_seg].copy_from_slice(&self.state.theta);
    }

    /// Overwrites the continuous states (layout of [`Self::get_continuous_states`]).
    pub fn set_continuous_states(&mut self, xs: &[f64]) -> Result<(), StepError> {
        if xs.len() != self.n_states() {
            return Err(StepError::Setup(format!(
                "expected {} states, got {}",
                self.n_states(),
                xs.len()
            )));
        }
        if xs.iter().any(|v| !v.is_finite()) {
            return Err(StepError::NonFiniteState {
                time: self.state.time,
            });
        }
        let nn = self.model.n_nodes();
        for i in 0..nn {
            self.state.x[i] = V3::new(xs[3 * i], xs[3 * i + 1], xs[3 * i + 2]);
        }
        self.state
            .theta
            .copy_from_slice(&xs[3 * nn..3 * nn + self.model.n_seg]);
        Ok(())
    }

    /// Sets the time (model exchange).
    pub fn set_time(&mut self, t: f64) {
        self.state.time = t;
    }

    /// State derivatives of the quasi-static velocity problem: the same conic program as a
    /// step of size `h` (h sets the implicitness of the wall law and the servo time constant
    /// of prescribed motion), solved at the current state without advancing it. Outputs
    /// (forces, contacts) are updated; the friction stick/slip state is updated only by
    /// [`Self::completed_integrator_step`].
    pub fn derivatives(
        &mut self,
        h: f64,
        inputs: &DriveInputs,
        out: &mut [f64],
    ) -> Result<(), StepError> {
        inputs.check()?;
        let sliding = self.state.sliding.clone();
        self.iters_this_step = 0;
        self.solve_time_this_step = 0.0;
        self.solve_velocity(h, inputs)?;
        self.finish_step(h, inputs, false);
        self.pending_sliding.clone_from(&self.state.sliding);
        self.state.sliding = sliding;
        let nn = self.model.n_nodes();
        for i in 0..nn {
            for c in 0..3 {
                out[3 * i + c] = self.state.v[xdof(i) + c];
            }
        }
        for j in 0..self.model.n_seg {
            out[3 * nn + j] = self.state.v[tdof(j)];
        }
        self.state.drive = *inputs;
        Ok(())
    }

    /// Accepts the friction state of the last [`Self::derivatives`] evaluation.
    pub fn completed_integrator_step(&mut self) {
        if self.pending_sliding.len() == self.state.sliding.len() {
            self.state.sliding.clone_from(&self.pending_sliding);
        }
    }

    /// Relative velocity (u_n, u_t1, u_t2) of slot `sl` from the current solution.
    fn slot_velocity(&self, sl: usize) -> (f64, f64, f64) {
        let g = &self.slot_geom[sl];
        let vi = V3::new(
            self.state.v[xdof(g.node)],
            self.state.v[xdof(g.node) + 1],
            self.state.v[xdof(g.node) + 2],
        );
        let un = -g.n.dot(&vi);
        let mut ut1 = g.t1.dot(&vi);
        let mut ut2 = g.t2.dot(&vi);
        let cols = self.st.slot_t_cols[sl];
        if cols[0] != usize::MAX {
            ut1 += g.roll[0][0] * self.state.v[cols[0]] + g.roll[0][1] * self.state.v[cols[1]];
            ut2 += g.roll[1][0] * self.state.v[cols[0]] + g.roll[1][1] * self.state.v[cols[1]];
        }
        (un, ut1, ut2)
    }

    /// Fills the contact part of P, A, q, b and the scaling; then scales everything.
    fn assemble_contacts(&mut self, h: f64, inputs: &DriveInputs, vhat_shift: &[f64]) {
        let n_v = self.st.n_v;
        let n_eq = self.st.n_eq;
        let sc = &self.scenario;
        let dynamic = sc.mode == ModelMode::Dynamic;
        // q = -(M v⁻ + h f) in physical units.
        for k in 0..n_v {
            self.q[k] = -h * self.f[k];
        }
        if dynamic {
            let m = &self.model;
            for i in 0..m.n_nodes() {
                for c in 0..3 {
                    self.q[xdof(i) + c] -= m.node_mass[i] * self.state.v[xdof(i) + c];
                }
            }
            for j in 0..m.n_seg {
                self.q[tdof(j)] -= m.seg_inertia[j] * self.state.v[tdof(j)];
            }
        }
        // Start from the physical H; the R block and the scaling are applied below.
        self.p_nz.copy_from_slice(&self.h_nz);
        // Velocity scaling from diag(H).
        for k in 0..n_v {
            let d = self.p_nz[self.st.diag_idx[k]];
            self.sigma[k] = 1.0 / d.max(1e-300).sqrt();
        }
        // Contact rows.
        let sigma_reg = sc.solver.sigma;
        for sl in 0..self.st.n_slots {
            let g = self.slot_geom[sl];
            let node = g.node;
            let tau = g.d / g.k;
            let rn_phys = 1.0 / (h * g.k * (h + tau));
            // Delassus-diagonal estimate w = J diag(H)^-1 Jᵀ for the tangent rows.
            let inv_h = |k: usize| self.sigma[k] * self.sigma[k];
            let xs = [xdof(node), xdof(node) + 1, xdof(node) + 2];
            let cols = self.st.slot_t_cols[sl];
            let mut w_t = 0.0;
            let mut w_n = 0.0;
            for (row, tv) in [g.t1, g.t2].iter().enumerate() {
                let mut w = 0.0;
                for c in 0..3 {
                    w += tv[c] * tv[c] * inv_h(xs[c]);
                }
                if cols[0] != usize::MAX {
                    w += g.roll[row][0].powi(2) * inv_h(cols[0]);
                    w += g.roll[row][1].powi(2) * inv_h(cols[1]);
                }
                w_t += 0.5 * w;
            }
            for c in 0..3 {
                w_n += g.n[c] * g.n[c] * inv_h(xs[c]);
            }
            // Floor R_n near the rigid limit relative to the Delassus estimate.
            let rn = rn_phys.max(1e-8 * w_n);
            let rt = sigma_reg * w_t;
            self.slot_geom[sl].rt = rt;
            let sg = 1.0 / rn.sqrt();
            let gbase = n_v + 3 * sl;
            self.sigma[gbase] = sg;
            self.sigma[gbase + 1] = sg;
            self.sigma[gbase + 2] = sg;
            // P: R diagonal (scaled later together with everything else).
            self.p_nz[self.st.diag_idx[gbase]] = rn;
            self.p_nz[self.st.diag_idx[gbase + 1]] = rt;
            self.p_nz[self.st.diag_idx[gbase + 2]] = rt;
            self.q[gbase] = 0.0;
            self.q[gbase + 1] = 0.0;
            self.q[gbase + 2] = 0.0;
            // A rows: −S J and −S R; rows are scaled by e = sg (uniform per cone).
            let mu = g.mu;
            let e = sg;
            let xi = self.st.slot_x_idx[sl];
            let gi = self.st.slot_g_idx[sl];
            let rows = [(-g.n, 1.0, rn), (g.t1, mu, rt), (g.t2, mu, rt)];
            for (r, (dir, s, rr)) in rows.iter().enumerate() {
                for c in 0..3 {
                    self.a_nz[xi[r][c]] = -e * s * dir[c] * self.sigma[xs[c]];
                }
                self.a_nz[gi[r]] = -e * s * rr * sg;
            }
            let ti = self.st.slot_t_idx[sl];
            if cols[0] != usize::MAX {
                for r in 0..2 {
                    self.a_nz[ti[r][0]] = -e * mu * g.roll[r][0] * self.sigma[cols[0]];
                    self.a_nz[ti[r][1]] = -e * mu * g.roll[r][1] * self.sigma[cols[1]];
                }
            }
            let vhat_n = if g.live {
                -g.gap / (h + tau) + vhat_shift[sl]
            } else {
                -FAR_GAP / (h + tau)
            };
            let r0 = n_eq + 3 * sl;
            self.b[r0] = -e * vhat_n;
            self.b[r0 + 1] = 0.0;
            self.b[r0 + 2] = 0.0;
        }
        // Equality rows: lateral pin of the root, and the prescribed axial/roll velocity.
        let axis = self.tube.axis;
        let u1 = perpendicular(&axis, &V3::z());
        let u2 = axis.cross(&u1);
        let depth_now = self.insertion_depth();
        let dirs = [u1, u2, axis];
        for r in 0..n_eq {
            if r < 3 {
                let dir = dirs[r];
                let s0 = (self.sigma[0] + self.sigma[1] + self.sigma[2]) / 3.0;
                let e = 1.0 / s0;
                for (c, &(col, id)) in self.st.eq_idx[r].iter().enumerate() {
                    self.a_nz[id] = e * dir[c] * self.sigma[col];
                }
                self.b[r] = if r == 2 {
                    e * (inputs.insertion_depth - depth_now) / h
                } else {
                    0.0
                };
            } else {
                let col = tdof(0);
                let e = 1.0 / self.sigma[col];
                self.a_nz[self.st.eq_idx[r][0].1] = e * self.sigma[col];
                self.b[r] = e * (inputs.roll_angle - self.state.theta[0]) / h;
            }
        }
        // Scale P symmetrically and q.
        let p = &self.st.p_pat;
        for c in 0..p.n {
            for k in p.colptr[c]..p.colptr[c + 1] {
                let r = p.rowval[k];
                self.p_nz[k] *= self.sigma[r] * self.sigma[c];
            }
        }
        for k in 0..self.q.len() {
            self.q[k] *= self.sigma[k];
        }
    }

    fn settings(&self) -> DefaultSettings<f64> {
        DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .max_iter(self.scenario.solver.max_iterations)
            // Iterative refinement of the KKT solves costs ~30% of the solve time and is not
            // needed at the accuracy the (Jacobi-scaled) step problem requires; the analytic
            // and invariant tests are run with these settings.
            .iterative_refinement_enable(false)
            // The problem is Jacobi-scaled here at every step. Clarabel's own equilibration
            // would be computed from the first problem and reused by every data update,
            // making a step depend on the history of the solver object; off, a step depends
            // only on (state, inputs, h), so a restored state reproduces a run bit for bit.
            .equilibrate_enable(false)
            // The scaled objectives are small (1e-5..1e-3) and Clarabel's relative gap is
            // |gap| / max(1, |objective|), i.e. absolute here: 1e-12 keeps objective and impulses
            // within ~1e-6 relative of an independent solver (validation `solver_crosscheck`:
            // as run vs cvxpy + ECOS, objective 3e-8, impulses 1.3e-6), for ~1 more interior-point
            // iteration per step than 1e-10 (16.9 vs 15.9 on the default scenario).
            .tol_gap_abs(1e-12)
            .tol_gap_rel(1e-12)
            .build()
            .expect("valid Clarabel settings")
    }

    fn solve(&mut self) -> Result<(), StepError> {
        let t0 = Instant::now();
        if let Some(s) = self.solver.as_mut() {
            s.update_P(&self.p_nz)
                .and_then(|()| s.update_q(&self.q))
                .and_then(|()| s.update_A(&self.a_nz))
                .and_then(|()| s.update_b(&self.b))
                .map_err(|e| StepError::Setup(e.to_string()))?;
        } else {
            let p = CscMatrix::new(
                self.st.p_pat.m,
                self.st.p_pat.n,
                self.st.p_pat.colptr.clone(),
                self.st.p_pat.rowval.clone(),
                self.p_nz.clone(),
            );
            let a = CscMatrix::new(
                self.st.a_pat.m,
                self.st.a_pat.n,
                self.st.a_pat.colptr.clone(),
                self.st.a_pat.rowval.clone(),
                self.a_nz.clone(),
            );
            let mut cones = vec![SupportedConeT::ZeroConeT(self.st.n_eq)];
            for _ in 0..self.st.n_slots {
                cones.push(SupportedConeT::SecondOrderConeT(3));
            }
            let solver = DefaultSolver::new(&p, &self.q, &a, &self.b, &cones, self.settings())
                .map_err(|e| StepError::Setup(e.to_string()))?;
            self.solver = Some(solver);
        }
        let s = self.solver.as_mut().unwrap();
        s.solve();
        let sol = &s.solution;
        self.stats.solves += 1;
        self.iters_this_step += sol.iterations;
        self.solve_time_this_step += t0.elapsed().as_secs_f64();
        let status = sol.status;
        let code = match status {
            SolverStatus::Solved => {
                self.stats.solved += 1;
                SolveStatus::Solved
            }
            SolverStatus::AlmostSolved => {
                self.stats.almost_solved += 1;
                SolveStatus::AlmostSolved
            }
            _ => {
                self.stats.failures += 1;
                return Err(StepError::SolverFailed {
                    time: self.state.time,
                    status: format!("{status:?}"),
                    min_step: 0.0,
                });
            }
        };
        if sol.x.iter().any(|v| !v.is_finite()) {
            self.stats.failures += 1;
            return Err(StepError::SolverFailed {
                time: self.state.time,
                status: "non-finite solution".into(),
                min_step: 0.0,
            });
        }
        // Unscale into state.v and the impulse buffer (kept in q's tail temporarily: use
        // hv as the impulse holder for slots).
        let n_v = self.st.n_v;
        for k in 0..n_v {
            self.state.v[k] = self.sigma[k] * sol.x[k];
        }
        self.outputs.solver_status = code;
        Ok(())
    }

    /// Impulse of slot `sl` (γ_n, γ_t1, γ_t2) from the last solve, physical units, taken
    /// from the cone dual: γ = S y with y = E ỹ the unscaled dual. Clarabel's iterates stay
    /// in the interior of the cone, so ‖γ_t‖ ≤ μ γ_n and γ_n ≥ 0 hold exactly (the primal γ
    /// satisfies γ = S y only up to the solver tolerance).
    fn slot_impulse(&self, sl: usize) -> (f64, f64, f64) {
        let s = self.solver.as_ref().expect("solved");
        let z = &s.solution.z;
        let row = self.st.n_eq + 3 * sl;
        let e = self.sigma[self.st.n_v + 3 * sl];
        let mu = self.slot_geom[sl].mu;
        (e * z[row], mu * e * z[row + 1], mu * e * z[row + 2])
    }

    fn finish_step(&mut self, h: f64, inputs: &DriveInputs, integrate: bool) {
        let n = self.model.n_seg;
        let n_v = self.st.n_v;
        // Generalized contact impulse Jᵀγ and per-slot outputs.
        self.jt_gamma.iter_mut().for_each(|v| *v = 0.0);
        let mut contacts = std::mem::take(&mut self.outputs.contacts);
        contacts.resize(self.st.n_slots, ContactOutput::default());
        let mut node_force = std::mem::take(&mut self.outputs.node_contact_force);
        node_force.resize(n + 1, V3::zeros());
        node_force.iter_mut().for_each(|f| *f = V3::zeros());
        let mut friction_power = 0.0;
        let mut wall_damp_power = 0.0;
        let (mut count, mut fmax, mut pen) = (0usize, 0.0f64, 0.0f64);
        let mut colon_force = V3::zeros();
        let stick_speed = self.scenario.solver.stick_speed;
        for sl in 0..self.st.n_slots {
            let g = self.slot_geom[sl];
            let (gn, gt1, gt2) = self.slot_impulse(sl);
            let (un, ut1, ut2) = self.slot_velocity(sl);
            let fn_vec = -g.n * (gn / h);
            let ft_vec = (g.t1 * gt1 + g.t2 * gt2) / h;
            let i = g.node;
            for c in 0..3 {
                self.jt_gamma[xdof(i) + c] += -g.n[c] * gn + g.t1[c] * gt1 + g.t2[c] * gt2;
            }
            let cols = self.st.slot_t_cols[sl];
            if cols[0] != usize::MAX {
                self.jt_gamma[cols[0]] += g.roll[0][0] * gt1 + g.roll[1][0] * gt2;
                self.jt_gamma[cols[1]] += g.roll[0][1] * gt1 + g.roll[1][1] * gt2;
            }
            let gt = (gt1 * gt1 + gt2 * gt2).sqrt();
            let active = gn > 1e-7 * h;
            let on_cone = active && g.mu > 0.0 && gt >= g.mu * gn * (1.0 - 1e-3);
            // True slip: the tangential velocity beyond the regularized creep R_t γ_t (zero
            // for a sticking contact, whose cone slack vanishes).
            let (st1, st2) = (ut1 + g.rt * gt1, ut2 + g.rt * gt2);
            let slip_speed = (st1 * st1 + st2 * st2).sqrt();
            // Friction state for the next step (static → kinetic on breakaway, back on stop).
            let was = self.state.sliding[sl];
            self.state.sliding[sl] = if !active {
                false
            } else if was {
                slip_speed > stick_speed
            } else {
                on_cone && slip_speed > stick_speed
            };
            friction_power += -(gt1 * ut1 + gt2 * ut2) / h;
            if active {
                wall_damp_power += g.d * un * un;
            }
            let gap_end = g.gap + h * un;
            contacts[sl] = ContactOutput {
                node: i,
                normal: fn_vec,
                normal_force: gn / h,
                direction: g.n,
                friction: ft_vec,
                gap: gap_end,
                active,
                slipping: on_cone && slip_speed > stick_speed,
                s: g.s,
            };
            node_force[i] += fn_vec + ft_vec;
            if g.inside {
                colon_force += fn_vec + ft_vec;
            }
            if g.inside && active {
                count += 1;
                fmax = fmax.max((fn_vec + ft_vec).norm());
                pen = pen.max(-gap_end);
            }
        }
        // Integrate.
        for i in (0..=n).filter(|_| integrate) {
            let dv = V3::new(
                self.state.v[xdof(i)],
                self.state.v[xdof(i) + 1],
                self.state.v[xdof(i) + 2],
            );
            self.state.x[i] += dv * h;
        }
        for j in (0..n).filter(|_| integrate) {
            self.state.theta[j] += h * self.state.v[tdof(j)];
        }
        // Hand reaction from the residual of the unconstrained optimality condition:
        // r = H v + q − Jᵀγ (physical units) at the root DOFs.
        self.hv.iter_mut().for_each(|v| *v = 0.0);
        let p = &self.st.p_pat;
        for c in 0..n_v {
            for k in p.colptr[c]..p.colptr[c + 1] {
                let r = p.rowval[k];
                if r >= n_v {
                    continue;
                }
                // Unscale P entry back to physical units.
                let val = self.p_nz[k] / (self.sigma[r] * self.sigma[c]);
                self.hv[r] += val * self.state.v[c];
                if r != c {
                    self.hv[c] += val * self.state.v[r];
                }
            }
        }
        let mut resid = [0.0f64; 4];
        for (k, dof) in [xdof(0), xdof(0) + 1, xdof(0) + 2, tdof(0)]
            .iter()
            .enumerate()
        {
            let qk = self.q[*dof] / self.sigma[*dof];
            resid[k] = (self.hv[*dof] + qk - self.jt_gamma[*dof]) / h;
        }
        let axis = self.tube.axis;
        let f_hand = V3::new(resid[0], resid[1], resid[2]);
        let (mut axial, mut torque) = (f_hand.dot(&axis), resid[3]);
        if self.scenario.drive.mode == DriveMode::Force {
            axial += inputs.thrust_force;
            torque += inputs.twist_torque;
        }
        let f_total = f_hand + axis * (axial - f_hand.dot(&axis));
        // Clamp moment of the handle (bending joint 0), small-angle form k·κb.
        let (kb0, _, _) = curvature_binormal(
            &(axis * self.model.rest_len[0]),
            &(self.state.x[1] - self.state.x[0]),
        );
        let m_clamp = kb0 * self.model.bend_k[0];
        let m_total = axis * torque + (m_clamp - axis * axis.dot(&m_clamp));

        // Power bookkeeping.
        let mut visc = 0.0;
        // vᵀ (hD) v / h ≈ vᵀ D v: use H without the h²K part is not separable here, so
        // report viscous power from the damping terms explicitly.
        let m = &self.model;
        let sc = &self.scenario;
        for i in 0..=n {
            let vi = V3::new(
                self.state.v[xdof(i)],
                self.state.v[xdof(i) + 1],
                self.state.v[xdof(i) + 2],
            );
            visc += sc.scope.drag * m.node_len[i] * vi.norm_squared();
        }
        for j in 0..n {
            visc += sc.scope.roll_drag * m.rest_len[j] * self.state.v[tdof(j)].powi(2);
        }
        let v0 = V3::new(self.state.v[0], self.state.v[1], self.state.v[2]);
        visc += sc.scope.thrust_damping * axis.dot(&v0).powi(2);
        visc += sc.scope.roll_damping * self.state.v[tdof(0)].powi(2);
        let input_power = f_total.dot(&v0) + torque * self.state.v[tdof(0)];

        if integrate {
            self.state.time += h;
            self.state.steps += 1;
        }
        self.outputs.contacts = contacts;
        self.outputs.node_contact_force = node_force;
        self.outputs.colon_force = colon_force;
        self.outputs.colon_axial_force = -colon_force.dot(&self.tube.axis);
        self.outputs.contact_count = count;
        self.outputs.max_contact_force = fmax;
        self.outputs.max_penetration = pen.max(0.0);
        self.outputs.handle_force = axial;
        self.outputs.handle_torque = torque;
        self.outputs.handle_wrench = [
            f_total.x, f_total.y, f_total.z, m_total.x, m_total.y, m_total.z,
        ];
        self.outputs.dissipated_power = visc + friction_power + wall_damp_power;
        self.outputs.input_power = input_power;
        self.outputs.solver_iterations = self.iters_this_step;
        self.outputs.solver_time = self.solve_time_this_step;
        self.compute_outputs_static();
    }

    /// Configuration-only outputs (pose, energies).
    fn compute_outputs_static(&mut self) {
        let n = self.model.n_seg;
        let x = &self.state.x;
        self.outputs.time = self.state.time;
        self.outputs.nodes.clone_from(x);
        self.outputs.tip_position = x[n];
        self.outputs.tip_direction = (x[n] - x[n - 1]).normalize();
        self.outputs.insertion_depth = self.insertion_depth();
        self.outputs.roll_angle = self.state.theta[0];
        let (el, wall, grav) = self.energies();
        self.outputs.elastic_energy = el;
        self.outputs.wall_energy = wall;
        self.outputs.gravity_energy = grav;
        let m = &self.model;
        let mut ke = 0.0;
        if self.scenario.mode == ModelMode::Dynamic {
            for i in 0..=n {
                for c in 0..3 {
                    ke += 0.5 * m.node_mass[i] * self.state.v[xdof(i) + c].powi(2);
                }
            }
            for j in 0..n {
                ke += 0.5 * m.seg_inertia[j] * self.state.v[tdof(j)].powi(2);
            }
        }
        self.outputs.kinetic_energy = ke;
        if self.outputs.contacts.is_empty() {
            self.outputs.contacts = vec![ContactOutput::default(); self.st.n_slots];
            self.outputs.node_contact_force = vec![V3::zeros(); n + 1];
        }
    }
}

fn lerp_inputs(a: &DriveInputs, b: &DriveInputs, w: f64) -> DriveInputs {
    let l = |x: f64, y: f64| x + w * (y - x);
    DriveInputs {
        insertion_depth: l(a.insertion_depth, b.insertion_depth),
        roll_angle: l(a.roll_angle, b.roll_angle),
        thrust_force: l(a.thrust_force, b.thrust_force),
        twist_torque: l(a.twist_torque, b.twist_torque),
        angulation_ud: l(a.angulation_ud, b.angulation_ud),
        angulation_lr: l(a.angulation_lr, b.angulation_lr),
    }
}
