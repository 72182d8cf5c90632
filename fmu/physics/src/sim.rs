//! The simulation: its data (scenario, discretized scope, tube, [`State`]), the workspace
//! of the step kept apart from the state, accessors and the model-exchange view. The step
//! algorithm itself is in [`crate::step`].

use serde::{Deserialize, Serialize};

use crate::colon::Tube;
use crate::colon_body::ColonBody;
use crate::conic::assemble::Horizon;
use crate::conic::layout::{tdof, xdof, ColonLayout, SlotKind, COLON_WINDOW};
use crate::conic::{ConicProblem, ConicProgram, ConicSolver, Layout};
use crate::contact::law::SlotMemory;
use crate::contact::slots::{self, GeometryInputs, SlotGeom};
use crate::drive::{self, DriveRates};
use crate::error::{ScenarioError, StepError};
use crate::geometry::V3;
use crate::metrics::Metrics;
use crate::outputs::{ContactOutput, SolverStats, StepOutputs};
use crate::scenario::{DriveMode, ModelMode, Scenario};
use crate::scope::chain::{self, Chain};
use crate::scope::ScopeModel;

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
    /// Names of the six inputs, in the order of [`Self::get`] (the endoscope FMU's input
    /// variables have these names).
    pub const NAMES: [&'static str; 6] = [
        "insertion_depth",
        "roll_angle",
        "thrust_force",
        "twist_torque",
        "tip_angulation_ud",
        "tip_angulation_lr",
    ];

    /// Input `k` of [`Self::NAMES`].
    #[must_use]
    pub fn get(&self, k: usize) -> f64 {
        match k {
            0 => self.insertion_depth,
            1 => self.roll_angle,
            2 => self.thrust_force,
            3 => self.twist_torque,
            4 => self.angulation_ud,
            5 => self.angulation_lr,
            _ => f64::NAN,
        }
    }

    /// Sets input `k` of [`Self::NAMES`] (an index beyond them is ignored).
    pub fn set(&mut self, k: usize, v: f64) {
        match k {
            0 => self.insertion_depth = v,
            1 => self.roll_angle = v,
            2 => self.thrust_force = v,
            3 => self.twist_torque = v,
            4 => self.angulation_ud = v,
            5 => self.angulation_lr = v,
            _ => {}
        }
    }

    pub(crate) fn check(&self) -> Result<(), StepError> {
        for (k, name) in Self::NAMES.into_iter().enumerate() {
            let value = self.get(k);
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
    /// Warm-start polyline segment of each wall sample point's nearest-point search (nodes
    /// 0…N, then segment points 0…N−1).
    pub proj_segment: Vec<usize>,
    /// Friction state of each contact slot (true = sliding, uses μ_d).
    pub sliding: Vec<bool>,
    /// Steps taken.
    pub steps: u64,
    /// Drive inputs of the last step (the start point of a halved-step retry).
    #[serde(default)]
    pub drive: DriveInputs,
    /// Deformable colon: node positions [m] (empty for a rigid colon).
    #[serde(default)]
    pub y: Vec<V3>,
    /// Deformable colon: first colon node of each contact slot's window (the program's
    /// sparsity pattern; see [`crate::conic::layout::ColonLayout`]).
    #[serde(default)]
    pub colon_window: Vec<usize>,
    /// What each contact slot remembers from the steps before (the approach speed of the
    /// Lankarani–Nikravesh law, the normal force and slip speed of the stick–slip law);
    /// empty in states saved before it existed (then every slot starts afresh).
    #[serde(default)]
    pub contact_memory: Vec<SlotMemory>,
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
        self.y.clone_from(&other.y);
        self.colon_window.clone_from(&other.colon_window);
        self.contact_memory.clone_from(&other.contact_memory);
    }
}

/// Perturbation of the states in [`Simulation::rate_spectral_radius`] [m or rad]: small,
/// because sticking contacts keep the rates linear over micrometres only (as
/// [`crate::linearize::STATE_DELTA`]).
pub const RATE_PROBE_DELTA: f64 = 1e-7;

/// Working memory of the step (allocated once, never part of the state): chain geometry,
/// slot geometry, the assembled program and the solver.
#[derive(Debug)]
pub(crate) struct Workspace {
    pub chain: Chain,
    pub slots: Vec<SlotGeom>,
    /// H = M + hD + h²K in physical units (P's velocity block before scaling).
    pub h_nz: Vec<f64>,
    /// The scope's viscosities D alone (physical units), on H's pattern.
    pub d_nz: Vec<f64>,
    /// Generalized forces at the start of the step.
    pub f: Vec<f64>,
    pub program: ConicProgram,
    pub solver: ConicSolver,
    /// Velocities at the start of the step (v⁻ of the inertia term).
    pub step_start_v: Vec<f64>,
    /// Jᵀγ of the last solve.
    pub jt_gamma: Vec<f64>,
    /// H v of the last solve.
    pub hv: Vec<f64>,
    /// Acary–Cadoux shift of each slot's target normal velocity.
    pub vhat_shift: Vec<f64>,
    /// Slots in the step's program (the others are checked after each solve).
    pub included: Vec<bool>,
    pub step_backup: State,
    pub guard_backup: State,
    pub pending_sliding: Vec<bool>,
    /// The contact memory an evaluation without integration proposes (accepted with the
    /// stick/slip proposal by [`Simulation::completed_integrator_step`]).
    pub pending_memory: Vec<SlotMemory>,
    /// Rates of the handle's motion targets in the rate problem ([`Simulation::rates`]).
    pub drive_rates: DriveRates,
    pub iters_this_step: u32,
    pub solve_time_this_step: f64,
    /// `slots` describe the current state (set by [`Simulation::update_slots`], cleared
    /// whenever the state changes), so a step reuses the end-of-step geometry of the last.
    pub slots_fresh: bool,
    /// Work of the hand, dissipated and integrator energy over the accepted sub-steps of the
    /// current step [J].
    pub step_energy: [f64; 3],
}

/// The endoscope–colon simulation.
pub struct Simulation {
    pub(crate) scenario: Scenario,
    pub(crate) model: ScopeModel,
    pub(crate) tube: Tube,
    pub(crate) layout: Layout,
    /// Tributary length of scope of each wall sample point [m].
    pub(crate) point_len: Vec<f64>,
    pub(crate) state: State,
    /// External point forces on nodes and torques on segments (validation loads).
    pub(crate) ext_force: Vec<V3>,
    pub(crate) ext_torque: Vec<f64>,
    pub(crate) ws: Workspace,
    pub(crate) outputs: StepOutputs,
    pub(crate) stats: SolverStats,
    /// The deformable colon, if any.
    pub(crate) body: Option<ColonBody>,
    /// External point forces on colon nodes (validation loads).
    pub(crate) colon_ext: Vec<V3>,
    /// Held velocities of the layout (anchored colon nodes, planar mode).
    pub(crate) frozen: Vec<usize>,
    /// Trainee metrics, updated once per accepted step (history: not part of [`State`]).
    pub(crate) metrics: Metrics,
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("time", &self.state.time)
            .field("nodes", &self.model.n_nodes())
            .finish()
    }
}

impl Simulation {
    /// Builds a simulation from a scenario (validated here again).
    pub fn new(scenario: &Scenario) -> Result<Simulation, ScenarioError> {
        scenario.validate()?;
        if let Some(file) = scenario.unresolved_file() {
            return Err(ScenarioError::Invalid {
                field: "colon.centreline".into(),
                value: format!("kind = \"anatomy\", file = {file:?} (not read)"),
                allowed: "a resolved scenario: Scenario::resolve_files reads the file first \
                          (the `ves` CLI and the FMU do so when they load a scenario file)"
                    .into(),
            });
        }
        let model = ScopeModel::new(&scenario.scope);
        let len = model.length();
        let mut tube = Tube::new(&scenario.colon, scenario.scope.radius, len + 0.05);
        let n = model.n_seg;
        let n_nodes = n + 1;
        let n_eq = drive::equality_rows(scenario.drive.mode);
        let body = scenario
            .colon
            .body
            .as_ref()
            .map(|b| ColonBody::new(b, &scenario.colon.segments, &tube));
        if let Some(b) = &body {
            tube = tube.with_colon_nodes(&b.rest);
        }
        let n_slots_est = Layout::new(n, tube.capped(), n_eq).n_slots;
        let colon_window = if body.is_some() {
            vec![0; n_slots_est]
        } else {
            Vec::new()
        };
        let frozen = frozen_dofs(scenario, n, body.as_ref());
        let layout = Layout::build(
            n,
            tube.capped(),
            n_eq,
            body.as_ref().map(|b| ColonLayout {
                n_nodes: b.n_nodes(),
                windows: colon_window.clone(),
            }),
            &frozen,
        );
        let n_slots = layout.n_slots;
        let n_v = layout.n_v;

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
        // Segment points start from their first node's segment.
        for j in 0..n {
            proj_segment.push(proj_segment[j]);
        }
        let metrics = Metrics::new(
            &scenario.metrics,
            &model.rest_len,
            &tube,
            &StepOutputs {
                tip_position: x[n],
                insertion_depth: tube.axis.dot(&x[0]) + len,
                ..StepOutputs::default()
            },
        );
        let state = State {
            time: 0.0,
            x,
            theta: vec![0.0; n],
            v: vec![0.0; n_v],
            proj_segment,
            sliding: vec![false; n_slots],
            steps: 0,
            drive: DriveInputs::default(),
            y: body.as_ref().map(|b| b.rest.clone()).unwrap_or_default(),
            colon_window,
            contact_memory: vec![SlotMemory::default(); n_slots],
        };
        let ws = Workspace {
            chain: Chain::new(n),
            slots: vec![SlotGeom::default(); n_slots],
            h_nz: vec![0.0; layout.p_pat.nnz()],
            d_nz: vec![0.0; layout.p_pat.nnz()],
            f: vec![0.0; n_v],
            program: ConicProgram::new(&layout),
            solver: ConicSolver::new(&layout, scenario.solver.max_iterations),
            step_start_v: vec![0.0; n_v],
            jt_gamma: vec![0.0; n_v],
            hv: vec![0.0; n_v],
            vhat_shift: vec![0.0; n_slots],
            included: vec![true; n_slots],
            step_backup: State::default(),
            guard_backup: State::default(),
            drive_rates: DriveRates::default(),
            pending_sliding: Vec::new(),
            pending_memory: Vec::new(),
            iters_this_step: 0,
            solve_time_this_step: 0.0,
            slots_fresh: false,
            step_energy: [0.0; 3],
        };
        let mut sim = Simulation {
            scenario: scenario.clone(),
            point_len: slots::tributary_lengths(&model),
            model,
            tube,
            layout,
            state,
            ext_force: vec![V3::zeros(); n_nodes],
            ext_torque: vec![0.0; n],
            ws,
            outputs: StepOutputs::default(),
            stats: SolverStats::default(),
            colon_ext: vec![V3::zeros(); body.as_ref().map_or(0, ColonBody::n_nodes)],
            body,
            frozen,
            metrics,
        };
        sim.state.drive = sim.inputs_at(0.0);
        sim.refresh_projections();
        let inp = sim.state.drive;
        sim.update_chain(&inp);
        sim.update_slots();
        sim.compute_outputs_static();
        sim.outputs.metrics = sim.metrics.outputs();
        Ok(sim)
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
    pub fn set_state(&mut self, mut s: State) -> Result<(), StepError> {
        if s.x.len() != self.state.x.len()
            || s.y.len() != self.state.y.len()
            || s.colon_window.len() != self.state.colon_window.len()
            || s.theta.len() != self.state.theta.len()
            || s.v.len() != self.state.v.len()
            || s.sliding.len() != self.state.sliding.len()
            || s.proj_segment.len() != self.state.proj_segment.len()
        {
            return Err(StepError::Setup(
                "state does not match this scenario's discretization".into(),
            ));
        }
        if s.x
            .iter()
            .chain(&s.y)
            .any(|p| !p.iter().all(|c| c.is_finite()))
            || s.theta.iter().any(|t| !t.is_finite())
        {
            return Err(StepError::NonFiniteState { time: s.time });
        }
        if s.contact_memory.len() != s.sliding.len() {
            s.contact_memory = vec![SlotMemory::default(); s.sliding.len()];
        }
        self.state = s;
        self.ws.slots_fresh = false;
        self.update_chain(&self.state.drive.clone());
        self.update_slots();
        self.compute_outputs_static();
        Ok(())
    }
    /// Outputs of the last step (or of the initial state).
    #[must_use]
    pub fn outputs(&self) -> &StepOutputs {
        &self.outputs
    }
    /// The trainee-metrics tracker (its live values are also in [`StepOutputs::metrics`]).
    #[must_use]
    pub fn metrics(&self) -> &Metrics {
        &self.metrics
    }
    /// Replaces the metrics tracker (an FMU state restore: the tracker's history is not part
    /// of [`State`]). It must come from a simulation of the same scenario.
    pub fn set_metrics(&mut self, m: Metrics) {
        self.metrics = m;
        self.outputs.metrics = self.metrics.outputs();
    }
    /// Adds the current outputs to the metrics (once per accepted step).
    pub(crate) fn update_metrics(&mut self) {
        self.metrics
            .update(&self.tube, self.body.as_ref(), &self.outputs);
        self.outputs.metrics = self.metrics.outputs();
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
    /// The deformable colon, if the scenario has one.
    #[must_use]
    pub fn colon_body(&self) -> Option<&ColonBody> {
        self.body.as_ref()
    }
    /// Adds an external point force on colon node `node` [N] (held until changed); used by
    /// analytic validation cases. Ignored without a deformable colon.
    pub fn set_colon_external_force(&mut self, node: usize, f: V3) {
        if let Some(e) = self.colon_ext.get_mut(node) {
            *e = f;
        }
    }
    /// Adds an external torque about the axis of segment `seg` [N·m] (held until changed);
    /// used by analytic validation cases.
    pub fn set_external_torque(&mut self, seg: usize, t: f64) {
        self.ext_torque[seg] = t;
    }

    /// Contact parameters may be changed between steps (FMU tunable parameters): the wall
    /// law per metre of scope, `wall_stiffness` [N/m²] and `wall_damping` [N·s/m²], and the
    /// friction coefficients μ_s ≥ μ_d (validated as a scenario's).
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
        self.ws.slots_fresh = false;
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

    /// Re-projects every wall sample point on the centreline (warm starts of the
    /// nearest-point search).
    pub(crate) fn refresh_projections(&mut self) {
        let x = &self.state.x;
        let n = self.model.n_seg;
        for k in 0..self.state.proj_segment.len() {
            let p = if k <= n {
                x[k]
            } else {
                (x[k - n - 1] + x[k - n]) * 0.5
            };
            let pr = self.tube.project_from(&p, self.state.proj_segment[k]);
            self.state.proj_segment[k] = pr.segment;
        }
    }

    /// Chain geometry of the current state for the given angulation inputs.
    pub(crate) fn update_chain(&mut self, inputs: &DriveInputs) {
        let up = V3::new(
            self.scenario.scope.up[0],
            self.scenario.scope.up[1],
            self.scenario.scope.up[2],
        );
        self.ws.chain.update(
            &self.model,
            &self.state.x,
            &self.state.theta,
            &up,
            &self.tube.axis,
            inputs.angulation_ud,
            inputs.angulation_lr,
        );
    }

    /// Slot geometry of the current state (with the current chain tangents), unless it is
    /// already fresh.
    pub(crate) fn update_slots(&mut self) {
        if self.ws.slots_fresh {
            return;
        }
        self.ws.slots_fresh = true;
        if self.body.is_some() {
            self.tube.move_colon_nodes(&self.state.y);
            self.sync_layout();
        }
        let inp = GeometryInputs {
            tube: &self.tube,
            model: &self.model,
            layout: &self.layout,
            contact: &self.scenario.contact,
            lengths: &self.point_len,
            tangents: &self.ws.chain.tangents,
            x: &self.state.x,
            sliding: &self.state.sliding,
            body: self.body.as_ref(),
            memory: &self.state.contact_memory,
        };
        slots::update_geometry(&inp, &mut self.state.proj_segment, &mut self.ws.slots);
        if self.body.is_some() && self.assign_windows() {
            self.sync_layout();
        }
    }

    /// Re-centres the colon window of every slot coupled to the colon whose element has left
    /// its window; returns whether any window changed.
    fn assign_windows(&mut self) -> bool {
        let Some(body) = &self.body else {
            return false;
        };
        let n_cn = body.n_nodes();
        let mut changed = false;
        for sl in 0..self.layout.n_slots {
            let g = &self.ws.slots[sl];
            if self.layout.slots[sl].kind == SlotKind::Cap || (g.cw[0] == 0.0 && g.cw[1] == 0.0) {
                continue;
            }
            let inside = (0..2)
                .all(|b| g.cw[b] == 0.0 || self.layout.window_position(sl, g.cn[b]).is_some());
            if inside {
                continue;
            }
            let e = g.cn[0];
            // Centre the window on the element's nearer end (the foot's side).
            let start = (e + usize::from(g.ceta >= 0.5)).saturating_sub((COLON_WINDOW - 1) / 2);
            self.state.colon_window[sl] = start.min(n_cn - COLON_WINDOW);
            changed = true;
        }
        changed
    }

    /// Rebuilds the layout (and with it the program and the solver) when the state's colon
    /// windows differ from the layout's: the sparsity pattern changes only there.
    fn sync_layout(&mut self) {
        let Some(body) = &self.body else {
            return;
        };
        if self
            .layout
            .colon
            .as_ref()
            .is_some_and(|c| c.windows == self.state.colon_window)
        {
            return;
        }
        self.layout = Layout::build(
            self.model.n_seg,
            self.tube.capped(),
            self.layout.n_eq,
            Some(ColonLayout {
                n_nodes: body.n_nodes(),
                windows: self.state.colon_window.clone(),
            }),
            &self.frozen,
        );
        self.ws.program = ConicProgram::new(&self.layout);
        self.ws.solver = ConicSolver::new(&self.layout, self.scenario.solver.max_iterations);
        self.stats.relayouts += 1;
    }

    /// Elastic, wall and gravity energies of the current configuration (with the current
    /// chain and slot geometry).
    pub(crate) fn energies(&self) -> (f64, f64, f64) {
        let el = chain::elastic_energy(
            &self.model,
            &self.state.x,
            &self.state.theta,
            &self.tube.axis,
            &self.ws.chain.rest_kappa,
        );
        let wall = slots::wall_energy(&self.ws.slots);
        let mut grav = chain::gravity_energy(&self.model, &self.state.x, &self.scenario.gravity);
        if let Some(b) = &self.body {
            grav += b.gravity_energy(&self.state.y, &self.scenario.gravity);
        }
        (el, wall, grav)
    }

    /// Elastic energy of the deformable colon (axial, bending, tethers) [J]; 0 if rigid.
    pub(crate) fn colon_elastic_energy(&self) -> f64 {
        self.body
            .as_ref()
            .map_or(0.0, |b| b.elastic_energy(&self.state.y))
    }

    /// Kinetic energy of the deformable colon's lumped masses for velocities `v` [J].
    pub(crate) fn colon_kinetic_energy(&self, v: &[f64]) -> f64 {
        let Some(b) = &self.body else {
            return 0.0;
        };
        let mut e = 0.0;
        for i in 0..b.n_nodes() {
            let k = self.layout.cdof(i);
            for c in 0..3 {
                e += 0.5 * b.node_mass[i] * v[k + c].powi(2);
            }
        }
        e
    }

    /// Work potential of the external loads on colon nodes, −Σ F·y [J].
    pub(crate) fn colon_load_potential(&self) -> f64 {
        self.colon_ext
            .iter()
            .zip(&self.state.y)
            .map(|(f, y)| -f.dot(y))
            .sum()
    }

    /// Potential energy of the current state (elastic + wall + gravity − work potential of
    /// the constant external loads), evaluated with fresh contact geometry. Used by the
    /// energy invariants.
    pub fn potential_energy(&mut self) -> f64 {
        let inp = self.state.drive;
        self.update_chain(&inp);
        self.update_slots();
        let (el, wall, grav) = self.energies();
        let ext: f64 = (0..self.state.x.len())
            .map(|i| -self.ext_force[i].dot(&self.state.x[i]))
            .sum();
        el + wall + grav + ext + self.colon_elastic_energy() + self.colon_load_potential()
    }

    /// Takes a step of `h` with `inputs` and returns its outputs, then restores the state,
    /// the outputs and the counters as they were: a side-effect-free "what if" used for
    /// finite-difference haptic stiffness (directional derivatives).
    pub fn probe(&mut self, h: f64, inputs: &DriveInputs) -> Result<StepOutputs, StepError> {
        self.probe_with_state(h, inputs, None)
    }

    /// [`Self::probe`] that also writes the continuous states at the end of the probed step
    /// into `end` (layout of [`Self::get_continuous_states`]): one evaluation of the step
    /// map x_{k+1} = Φ(x_k, u_k) for linearization.
    pub fn probe_with_state(
        &mut self,
        h: f64,
        inputs: &DriveInputs,
        end: Option<&mut [f64]>,
    ) -> Result<StepOutputs, StepError> {
        let state = self.state.clone();
        let outputs = self.outputs.clone();
        let stats = self.stats;
        let metrics = self.metrics.clone();
        let r = self.step(h, inputs).cloned();
        if let (Ok(_), Some(end)) = (&r, end) {
            self.get_continuous_states(end);
        }
        self.state = state;
        self.outputs = outputs;
        self.stats = stats;
        self.metrics = metrics;
        // The workspace's chain and slot geometry now describe the probed end state: rebuild
        // them for the restored one, so the next step (or probe) starts where it would have.
        self.ws.slots_fresh = false;
        let d = self.state.drive;
        self.update_chain(&d);
        self.update_slots();
        r
    }

    /// The conic program of the last solve, in Clarabel's (scaled) form, as plain data: for
    /// cross-checking with an independent solver.
    #[must_use]
    pub fn last_problem(&self) -> ConicProblem {
        ConicProblem::capture(&self.layout, &self.ws.solver)
    }

    // ---- model-exchange view ------------------------------------------------------------

    /// Number of continuous states: node positions (3 per node) and segment rolls, then the
    /// deformable colon's node positions.
    #[must_use]
    pub fn n_states(&self) -> usize {
        3 * self.model.n_nodes() + self.model.n_seg + 3 * self.state.y.len()
    }

    /// Writes the continuous states (x₀…x_N, then θ₀…θ_{N−1}, then y₀…y_M).
    pub fn get_continuous_states(&self, out: &mut [f64]) {
        let nn = self.model.n_nodes();
        for i in 0..nn {
            out[3 * i..3 * i + 3].copy_from_slice(self.state.x[i].as_slice());
        }
        out[3 * nn..3 * nn + self.model.n_seg].copy_from_slice(&self.state.theta);
        let base = 3 * nn + self.model.n_seg;
        for (i, y) in self.state.y.iter().enumerate() {
            out[base + 3 * i..base + 3 * i + 3].copy_from_slice(y.as_slice());
        }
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
        let base = 3 * nn + self.model.n_seg;
        for (i, y) in self.state.y.iter_mut().enumerate() {
            let k = base + 3 * i;
            *y = V3::new(xs[k], xs[k + 1], xs[k + 2]);
        }
        self.ws.slots_fresh = false;
        Ok(())
    }

    /// Sets the time (model exchange).
    pub fn set_time(&mut self, t: f64) {
        self.state.time = t;
    }

    /// The velocities of the step of size `h` from the current state (the step's conic
    /// program, solved without advancing the state), in the layout of
    /// [`Self::get_continuous_states`]; outputs (forces, contacts) are updated, the friction
    /// stick/slip state only by [`Self::completed_integrator_step`]. What co-simulation
    /// reports at its start time.
    pub fn derivatives(
        &mut self,
        h: f64,
        inputs: &DriveInputs,
        out: &mut [f64],
    ) -> Result<(), StepError> {
        inputs.check()?;
        let sliding = self.state.sliding.clone();
        self.ws.iters_this_step = 0;
        self.ws.solve_time_this_step = 0.0;
        self.solve_velocity(h, inputs)?;
        self.finish_step(Horizon::Step(h), inputs, false);
        self.finish_evaluation(inputs, sliding, out);
        Ok(())
    }

    /// The model's own rates at the current state (model exchange): the quasi-static
    /// velocity problem in the limit of a vanishing step ([`Horizon::Rate`]: viscosities
    /// against elastic forces and loads, the walls' Kelvin–Voigt law λ = K δ + D δ̇ on the
    /// contact slots the step would pose, the Coulomb cone with the Acary–Cadoux shift at its
    /// fixed point), independent of any step size. In motion mode the
    /// handle moves at [`drive::servo_rates`] towards `inputs` with the feed-forward `ff`
    /// (the program's [`Self::program_rates_at`], or zero for a position input). Outputs
    /// (forces, contacts) are those of the rates; the stick/slip state changes only by
    /// [`Self::completed_integrator_step`]. Layout of [`Self::get_continuous_states`].
    pub fn rates(
        &mut self,
        inputs: &DriveInputs,
        ff: &DriveRates,
        out: &mut [f64],
    ) -> Result<(), StepError> {
        inputs.check()?;
        for (name, v) in [("insertion rate", ff.insertion), ("roll rate", ff.roll)] {
            if !v.is_finite() {
                return Err(StepError::NonFiniteInput { name, value: v });
            }
        }
        let sliding = self.state.sliding.clone();
        self.ws.iters_this_step = 0;
        self.ws.solve_time_this_step = 0.0;
        self.ws.drive_rates = drive::servo_rates(
            self.scenario.drive.servo_tau(),
            inputs,
            self.insertion_depth(),
            self.state.theta[0],
            ff,
        );
        self.solve_rate_problem(inputs)?;
        self.finish_step(Horizon::Rate, inputs, false);
        self.finish_evaluation(inputs, sliding, out);
        Ok(())
    }

    /// Spectral radius ρ of the Jacobian ∂rates/∂x at the current state, estimated by power
    /// iteration on forward differences of [`Self::rates`] (states perturbed by
    /// [`RATE_PROBE_DELTA`], the stick/slip state held; at most `max_iter` evaluations,
    /// stopping when two estimates agree to 0.1 %). Explicit Euler on the rates is stable
    /// for steps below 2/ρ (the rates' stiff modes are real: viscous relaxation). The state,
    /// outputs and stick/slip proposal are left as they were.
    pub fn rate_spectral_radius(
        &mut self,
        inputs: &DriveInputs,
        ff: &DriveRates,
        max_iter: usize,
    ) -> Result<f64, StepError> {
        let n = self.n_states();
        let state = self.state.clone();
        let outputs = self.outputs.clone();
        let pending = self.ws.pending_sliding.clone();
        let pending_memory = self.ws.pending_memory.clone();
        let mut x0 = vec![0.0; n];
        self.get_continuous_states(&mut x0);
        let mut f0 = vec![0.0; n];
        let mut f1 = vec![0.0; n];
        let mut x = vec![0.0; n];
        // Start vector: every state, alternating signs (excites the shortest modes).
        let mut w: Vec<f64> = (0..n)
            .map(|k| if k % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let r = (|| {
            self.rates(inputs, ff, &mut f0)?;
            let (mut rho, mut prev) = (0.0f64, f64::NAN);
            for _ in 0..max_iter {
                let wn = w.iter().map(|v| v * v).sum::<f64>().sqrt();
                if wn == 0.0 {
                    break;
                }
                for k in 0..n {
                    x[k] = x0[k] + RATE_PROBE_DELTA * w[k] / wn;
                }
                self.set_continuous_states(&x)?;
                self.state.sliding.clone_from(&state.sliding);
                self.rates(inputs, ff, &mut f1)?;
                for k in 0..n {
                    w[k] = (f1[k] - f0[k]) / RATE_PROBE_DELTA;
                }
                let est = w.iter().map(|v| v * v).sum::<f64>().sqrt();
                rho = rho.max(est);
                if (est - prev).abs() <= 1e-3 * est {
                    break;
                }
                prev = est;
            }
            Ok(rho)
        })();
        self.state = state;
        self.outputs = outputs;
        self.ws.pending_sliding = pending;
        self.ws.pending_memory = pending_memory;
        self.ws.slots_fresh = false;
        let d = self.state.drive;
        self.update_chain(&d);
        self.update_slots();
        r
    }

    /// Rates of the scenario's motion program at `t` (zero in force mode).
    #[must_use]
    pub fn program_rates_at(&self, t: f64) -> DriveRates {
        let d = &self.scenario.drive;
        match d.mode {
            DriveMode::Motion => DriveRates {
                insertion: d.insertion.rate(t),
                roll: d.roll.rate(t),
            },
            DriveMode::Force => DriveRates::default(),
        }
    }

    /// After an evaluation without integration: the stick/slip proposal kept for
    /// [`Self::completed_integrator_step`], the velocities to `out`.
    fn finish_evaluation(&mut self, inputs: &DriveInputs, sliding: Vec<bool>, out: &mut [f64]) {
        self.ws.pending_sliding.clone_from(&self.state.sliding);
        self.state.sliding = sliding;
        // The re-posed normals of this evaluation do not describe the state.
        self.ws.slots_fresh = false;
        let nn = self.model.n_nodes();
        for i in 0..nn {
            for c in 0..3 {
                out[3 * i + c] = self.state.v[xdof(i) + c];
            }
        }
        for j in 0..self.model.n_seg {
            out[3 * nn + j] = self.state.v[tdof(j)];
        }
        let base = 3 * nn + self.model.n_seg;
        for i in 0..self.state.y.len() {
            let k = self.layout.cdof(i);
            out[base + 3 * i..base + 3 * i + 3].copy_from_slice(&self.state.v[k..k + 3]);
        }
        self.state.drive = *inputs;
    }

    /// Accepts the friction state and the contact memory of the last evaluation
    /// ([`Self::rates`], [`Self::derivatives`]), and adds its outputs (at the accepted state)
    /// to the metrics.
    pub fn completed_integrator_step(&mut self) {
        if self.ws.pending_sliding.len() == self.state.sliding.len() {
            self.state.sliding.clone_from(&self.ws.pending_sliding);
            self.ws.slots_fresh = false;
        }
        if self.ws.pending_memory.len() == self.state.contact_memory.len() {
            self.state
                .contact_memory
                .clone_from(&self.ws.pending_memory);
            self.ws.slots_fresh = false;
        }
        self.update_metrics();
    }

    /// Configuration-only outputs (pose, energies; the wall energy from the slot geometry,
    /// which describes the current state after a step).
    pub(crate) fn compute_outputs_static(&mut self) {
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
        self.outputs.kinetic_energy = if self.scenario.mode == ModelMode::Dynamic {
            chain::kinetic_energy(&self.model, &self.state.v)
                + self.colon_kinetic_energy(&self.state.v)
        } else {
            0.0
        };
        self.outputs.colon_elastic_energy = self.colon_elastic_energy();
        if let Some(b) = &self.body {
            self.outputs.colon_nodes.clone_from(&self.state.y);
            self.outputs.max_tether_stretch = b.max_tether_stretch(&self.state.y);
        }
        if self.outputs.contacts.is_empty() {
            self.outputs.contacts = vec![ContactOutput::default(); self.layout.n_slots];
            self.outputs.node_contact_force = vec![V3::zeros(); n + 1];
        }
    }
}

/// Velocities held at zero: the anchored colon nodes, and in planar mode the z component of
/// every scope node but the handle (pinned laterally by its own rows) and of every colon node.
fn frozen_dofs(sc: &Scenario, n_seg: usize, body: Option<&ColonBody>) -> Vec<usize> {
    let n_scope_v = 4 * n_seg + 3;
    let mut out = Vec::new();
    if sc.planar {
        out.extend((1..=n_seg).map(|i| xdof(i) + 2));
    }
    if let Some(b) = body {
        for i in 0..b.n_nodes() {
            let k = n_scope_v + 3 * i;
            if b.fixed[i] {
                out.extend([k, k + 1, k + 2]);
            } else if sc.planar {
                out.push(k + 2);
            }
        }
    }
    out
}
