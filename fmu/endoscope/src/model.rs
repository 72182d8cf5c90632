//! [`Endoscope`]: the [`FmuModel`] implementation wrapping [`ves_physics::Simulation`].

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use ves_fmi_export::grid::Grid;
use ves_fmi_export::state::{ByteReader, ByteWriter};
use ves_fmi_export::{
    Category, EventInfo, FmuKind, FmuModel, InstantiateContext, Logger, ModelError, StepEvent,
    StepResult, Table,
};
use ves_physics::drive::DriveRates;
use ves_physics::metrics::{Metrics, METRIC_FIELDS};
use ves_physics::scenario::ColonBodySpec;
use ves_physics::{
    DriveInputs, DriveMode, ModelMode, Scenario, ScenarioError, Simulation, State, StepError,
    StepOutputs,
};

use crate::live::LiveLink;
use crate::me_guard::{self, StepGuard};
use crate::vars::{self, vr, DiscreteOutput, Variant, MAX_BAKED_NODES};

/// Magic and version of the model part of a serialized FMU state (the export layer wraps it
/// in its own `VESF` header with the GUID). Bump the version whenever [`Snapshot`] changes.
pub const STATE_MAGIC: [u8; 4] = *b"VESE";
pub const STATE_VERSION: u32 = 3;

/// Largest number of rate evaluations of one stable-step estimate (power iteration).
const STABILITY_PROBES: usize = 60;

/// Parameters as set by the importer (`None` = not set: the loaded scenario's value applies)
/// plus the loaded scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Config {
    /// Value of the `scenario` String parameter.
    pub scenario_param: String,
    /// The scenario it names, as parsed (before parameter overrides).
    pub base: Scenario,
    pub drive_mode: Option<i32>,
    pub mu_static: Option<f64>,
    pub mu_kinetic: Option<f64>,
    pub wall_stiffness: Option<f64>,
    pub wall_damping: Option<f64>,
    pub internal_step: Option<f64>,
    pub use_scenario_program: bool,
    /// Overrides of the deformable colon's constants (`[colon.body]`), in [`ColonParam`]
    /// order: EI, EA, tether stiffness scale, drag.
    #[serde(default)]
    pub colon: [Option<f64>; 4],
}

impl Config {
    fn new(base: &Scenario) -> Self {
        Config {
            scenario_param: String::new(),
            base: base.clone(),
            drive_mode: None,
            mu_static: None,
            mu_kinetic: None,
            wall_stiffness: None,
            wall_damping: None,
            internal_step: None,
            use_scenario_program: false,
            colon: [None; 4],
        }
    }

    fn mode(&self) -> DriveMode {
        match self.drive_mode {
            Some(1) => DriveMode::Motion,
            Some(_) => DriveMode::Force,
            None => self.base.drive.mode,
        }
    }

    /// Internal step (s).
    pub fn h(&self) -> f64 {
        self.internal_step.unwrap_or(self.base.internal_step)
    }

    /// The scenario with the parameter overrides applied.
    pub fn effective(&self) -> Scenario {
        let mut s = self.base.clone();
        s.drive.mode = self.mode();
        let c = &mut s.contact;
        c.mu_static = self.mu_static.unwrap_or(c.mu_static);
        c.mu_kinetic = self.mu_kinetic.unwrap_or(c.mu_kinetic);
        c.wall_stiffness = self.wall_stiffness.unwrap_or(c.wall_stiffness);
        c.wall_damping = self.wall_damping.unwrap_or(c.wall_damping);
        s.internal_step = self.h();
        s.duration = s.duration.max(s.internal_step);
        if let Some(b) = &mut s.colon.body {
            let [ei, ea, scale, drag] = self.colon;
            b.bending_stiffness = ei.unwrap_or(b.bending_stiffness);
            b.axial_stiffness = ea.unwrap_or(b.axial_stiffness);
            b.drag = drag.unwrap_or(b.drag);
            if let Some(k) = scale {
                for t in &mut b.tethers {
                    t.stiffness = t.stiffness.map(|v| v * k);
                    t.stiffness_per_length = t.stiffness_per_length.map(|v| v * k);
                }
            }
        }
        s
    }

    /// The colon parameters the importer set, by name.
    fn colon_overrides(&self) -> impl Iterator<Item = &'static str> + '_ {
        ColonParam::ALL
            .iter()
            .filter(|p| self.colon[**p as usize].is_some())
            .map(|p| p.name())
    }
}

/// A constant of the deformable colon (`[colon.body]`) the table exposes as a parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColonParam {
    /// `colon_bending_stiffness`: EI [N·m²] (> 0).
    BendingStiffness = 0,
    /// `colon_axial_stiffness`: EA \[N\] (> 0).
    AxialStiffness = 1,
    /// `colon_tether_scale`: factor on every tether's stiffness (≥ 0; dampings unchanged).
    TetherScale = 2,
    /// `colon_drag`: drag of the surroundings per unit length [N·s/m²] (≥ 0; > 0 in
    /// quasi-static mode).
    Drag = 3,
}

impl ColonParam {
    pub const ALL: [ColonParam; 4] = [
        ColonParam::BendingStiffness,
        ColonParam::AxialStiffness,
        ColonParam::TetherScale,
        ColonParam::Drag,
    ];

    /// The FMU variable's name.
    pub fn name(self) -> &'static str {
        match self {
            ColonParam::BendingStiffness => "colon_bending_stiffness",
            ColonParam::AxialStiffness => "colon_axial_stiffness",
            ColonParam::TetherScale => "colon_tether_scale",
            ColonParam::Drag => "colon_drag",
        }
    }

    /// The scenario field it overrides.
    pub fn field(self) -> &'static str {
        match self {
            ColonParam::BendingStiffness => "colon.body.bending_stiffness",
            ColonParam::AxialStiffness => "colon.body.axial_stiffness",
            ColonParam::TetherScale => "colon.body.tethers",
            ColonParam::Drag => "colon.body.drag",
        }
    }

    /// Its value in `body` (the tether scale of a scenario is 1).
    pub fn of(self, body: &ColonBodySpec) -> f64 {
        match self {
            ColonParam::BendingStiffness => body.bending_stiffness,
            ColonParam::AxialStiffness => body.axial_stiffness,
            ColonParam::TetherScale => 1.0,
            ColonParam::Drag => body.drag,
        }
    }
}

/// A contact-law parameter of the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ContactParam {
    MuStatic,
    MuKinetic,
    WallStiffness,
    WallDamping,
}

/// The running simulation and what the FMU tracks about it.
struct Run {
    sim: Simulation,
    /// Outputs reported by get: last internal step (CS) or last evaluation (ME).
    out: StepOutputs,
    /// The internal-step grid `t_start + k h` (t_start = the experiment's start time).
    grid: Grid,
    /// ME: derivatives (physics layout) valid for the current state/inputs/time.
    me_valid: bool,
    me_dx: Vec<f64>,
    /// Scratch in physics state layout.
    scratch: Vec<f64>,
    /// `colon_relayouts` = this + the simulation's own count (restoring an FMU state puts the
    /// snapshot's count back).
    relayouts_offset: i64,
}

/// Snapshot of the model for `fmi2GetFMUstate` (plain data, serde-serializable).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    pub config: Config,
    pub inputs: [f64; 6],
    pub inputs_set: [bool; 6],
    pub start_time: f64,
    pub initialized: bool,
    pub run: Option<RunSnapshot>,
    /// ME: the discrete outputs latched at the last event.
    pub latched: Option<Latched>,
}

/// The Integer outputs as latched at an event instant (model exchange: discrete variables
/// change only at events).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Latched {
    pub contact_count: i32,
    pub solver_iterations: i32,
    pub solver_status: i32,
    #[serde(default)]
    pub halved_retries: i32,
    #[serde(default)]
    pub energy_retries: i32,
    #[serde(default)]
    pub energy_gain_steps: i32,
    /// The Integer trainee metrics, by index in `METRIC_FIELDS` (0 for the Real ones).
    #[serde(default)]
    pub metrics: [i32; METRIC_FIELDS.len()],
}

impl Latched {
    fn of(o: &StepOutputs) -> Result<Latched, ModelError> {
        let int = |name: &str, v: u64| {
            i32::try_from(v)
                .map_err(|_| ModelError::error(format!("{name} = {v} does not fit an FMI Integer")))
        };
        let mut metrics = [0; METRIC_FIELDS.len()];
        for (k, f) in METRIC_FIELDS.iter().enumerate() {
            if f.integer {
                metrics[k] = int(f.name, o.metrics.value(k) as u64)?;
            }
        }
        Ok(Latched {
            metrics,
            contact_count: int("contact_count", o.contact_count as u64)?,
            solver_iterations: int("solver_iterations", u64::from(o.solver_iterations))?,
            solver_status: o.solver_status.code(),
            halved_retries: int("halved_retries", o.halved_retries)?,
            energy_retries: int("energy_retries", o.energy_retries)?,
            energy_gain_steps: int("energy_gain_steps", o.energy_gain_steps)?,
        })
    }

    fn get(&self, which: DiscreteOutput) -> i32 {
        match which {
            DiscreteOutput::ContactCount => self.contact_count,
            DiscreteOutput::SolverIterations => self.solver_iterations,
            DiscreteOutput::SolverStatus => self.solver_status,
            DiscreteOutput::HalvedRetries => self.halved_retries,
            DiscreteOutput::EnergyRetries => self.energy_retries,
            DiscreteOutput::EnergyGainSteps => self.energy_gain_steps,
            DiscreteOutput::Metric(k) => self.metrics.get(k).copied().unwrap_or(0),
        }
    }
}

/// The simulation part of a [`Snapshot`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSnapshot {
    pub state: State,
    pub out: StepOutputs,
    pub t_start: f64,
    pub k: u64,
    /// The `colon_relayouts` output at the snapshot.
    #[serde(default)]
    pub colon_relayouts: u64,
    /// The trainee-metrics tracker (history, not part of the physics `State`).
    #[serde(default)]
    pub metrics: Option<Metrics>,
}

/// The `VesEndoscope` model.
pub struct Endoscope {
    log: Logger,
    kind: FmuKind,
    /// The layout and table of this FMU (generic or scenario-exact).
    variant: &'static Variant,
    /// ME: the discrete outputs at the last event (`None` before the first).
    latched: Option<Latched>,
    /// ME: the last accepted point, to identify and bound explicit-Euler steps.
    guard: StepGuard,
    resource_dir: Option<PathBuf>,
    pub(crate) cfg: Config,
    pub(crate) inputs: [f64; 6],
    inputs_set: [bool; 6],
    start_time: f64,
    initialized: bool,
    run: Option<Run>,
    /// The `live_address` stream (not model state).
    live: LiveLink,
}

/// The inputs in value-reference order ([`DriveInputs::NAMES`]).
fn to_drive(u: &[f64; 6]) -> DriveInputs {
    let mut d = DriveInputs::default();
    for (k, v) in u.iter().enumerate() {
        d.set(k, *v);
    }
    d
}

/// Resolves the `scenario` parameter to a file: absolute paths as given, anything else
/// relative to the FMU's resources directory.
fn resolve_scenario(name: &str, resource_dir: Option<&Path>) -> Result<PathBuf, String> {
    let p = Path::new(name);
    if p.is_absolute() {
        return Ok(p.to_owned());
    }
    match resource_dir {
        Some(dir) => Ok(dir.join(p)),
        None => Err(format!(
            "scenario \"{name}\" is a relative name, but the importer gave no usable \
             fmuResourceLocation to resolve it in (pass an absolute path)"
        )),
    }
}

fn load_scenario(name: &str, resource_dir: Option<&Path>) -> Result<Scenario, String> {
    if name.is_empty() {
        return Ok(vars::default_scenario().clone());
    }
    let path = resolve_scenario(name, resource_dir)?;
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("scenario \"{name}\": cannot read {}: {e}", path.display()))?;
    let mut s = Scenario::from_toml_str(&text)
        .map_err(|e| format!("scenario \"{name}\" ({}): {e}", path.display()))?;
    // Files the scenario names (a patient centreline) are relative to its directory;
    // `resolve_files` validates the result.
    let dir = path.parent().unwrap_or(Path::new(""));
    s.resolve_files(&|file| {
        let f = dir.join(file);
        std::fs::read(&f).map_err(|e| format!("{}: {e}", f.display()))
    })
    .map_err(|e| format!("scenario \"{name}\" ({}): {e}", path.display()))?;
    Ok(s)
}

impl Endoscope {
    /// Builds the simulation from the current parameters if it does not exist yet.
    fn ensure_run(&mut self) -> Result<&mut Run, ModelError> {
        if self.run.is_none() {
            let sc = self.cfg.effective();
            let nodes = sc.scope.segments + 1;
            let max = self.variant.layout.nodes;
            if nodes > max {
                return Err(ModelError::error(format!(
                    "scenario has {} segments ({nodes} nodes); this FMU's variable table \
                     provides for at most {} segments ({max} nodes)",
                    sc.scope.segments,
                    max - 1
                )));
            }
            if self.kind == FmuKind::ModelExchange && sc.mode == ModelMode::Dynamic {
                return Err(ModelError::error(
                    "model exchange needs a quasi-static scenario (mode = \"quasi_static\"); \
                     the dynamic model has velocity states the ME interface does not expose: \
                     use co-simulation",
                ));
            }
            if self.kind == FmuKind::ModelExchange {
                sc.rates_defined().map_err(|e| {
                    ModelError::error(format!(
                        "model exchange needs the model's rates, which this scenario does not \
                         define: {e}; use co-simulation"
                    ))
                })?;
            }
            self.check_colon(&sc)?;
            if self.cfg.use_scenario_program && sc.drive.expert.is_some() {
                return Err(ModelError::error(
                    "use_scenario_program with a scenario whose drive is the scripted expert \
                     ([drive.expert]): the expert is a program of `ves run`, not a schedule the \
                     FMU replays; drive the insertion, roll and angulation inputs instead \
                     (use_scenario_program = false)",
                ));
            }
            if self.kind == FmuKind::ModelExchange && sc.colon.body.is_some() {
                return Err(ModelError::error(
                    "model exchange with a deformable colon ([colon.body]) is not supported: \
                     the colon's node positions are states this FMU's variable table does not \
                     declare; use co-simulation",
                ));
            }
            let mut sim = Simulation::new(&sc).map_err(|e| self.scenario_error(&e))?;
            sim.set_time(self.start_time);
            // Inputs the importer did not set take the scenario's values at the start time.
            let init = vars::initial_inputs(&self.cfg.base, self.start_time);
            for ((u, set), init) in self.inputs.iter_mut().zip(self.inputs_set).zip(init) {
                if !set {
                    *u = init;
                }
            }
            let n_phys = sim.n_states();
            self.run = Some(Run {
                out: sim.outputs().clone(),
                sim,
                grid: Grid::new(self.start_time, self.cfg.h()),
                me_valid: false,
                me_dx: vec![0.0; n_phys],
                scratch: vec![0.0; n_phys],
                relayouts_offset: 0,
            });
            if self.log.enabled(Category::Events) {
                self.log.event(&format!(
                    "built simulation: {} nodes, drive {:?}, internal step {} s",
                    nodes,
                    sc.drive.mode,
                    self.cfg.h()
                ));
            }
        }
        Ok(self.run.as_mut().expect("just built"))
    }

    fn invalidate_run(&mut self) {
        self.run = None;
    }

    /// The colon parameters act only on a deformable colon, and the table provides for a
    /// limited number of colon nodes.
    fn check_colon(&self, sc: &Scenario) -> Result<(), ModelError> {
        let max = self.variant.layout.colon_nodes;
        match &sc.colon.body {
            None => {
                let set: Vec<&str> = self.cfg.colon_overrides().collect();
                if !set.is_empty() {
                    return Err(ModelError::error(format!(
                        "parameter {} set, but the loaded scenario's colon is rigid (no \
                         [colon.body]): the colon parameters act only on a deformable colon",
                        set.join(", ")
                    )));
                }
            }
            Some(b) if b.elements + 1 > max => {
                return Err(ModelError::error(format!(
                    "scenario's deformable colon has {} nodes; this FMU's variable table \
                     provides for at most {max} colon nodes (a scenario-exact FMU, `ves fmu \
                     build --scenario FILE`, declares exactly the scenario's)",
                    b.elements + 1
                )));
            }
            Some(_) => {}
        }
        Ok(())
    }

    /// A scenario error of the effective scenario, naming the FMU parameter that set the
    /// offending value (if one did).
    fn scenario_error(&self, e: &ScenarioError) -> ModelError {
        let by = match e {
            ScenarioError::Invalid { field, .. } => ColonParam::ALL
                .iter()
                .find(|p| self.cfg.colon[**p as usize].is_some() && field.starts_with(p.field()))
                .map(|p| format!(" (set by the parameter {})", p.name())),
            ScenarioError::Parse(_) | ScenarioError::Anatomy(_) => None,
        };
        ModelError::error(format!("scenario: {e}{}", by.unwrap_or_default()))
    }

    fn invalidate_me(&mut self) {
        if let Some(r) = &mut self.run {
            r.me_valid = false;
        }
    }

    /// The drive inputs in effect at time `t`.
    fn inputs_at(&self, sim: &Simulation, t: f64) -> DriveInputs {
        if self.cfg.use_scenario_program {
            sim.inputs_at(t)
        } else {
            to_drive(&self.inputs)
        }
    }

    /// ME: the feed-forward rates of the drive targets at the simulation's time: the
    /// scenario program's when it drives, none for the position inputs.
    fn feed_forward(&self, sim: &Simulation) -> DriveRates {
        if self.cfg.use_scenario_program {
            sim.program_rates_at(sim.time())
        } else {
            DriveRates::default()
        }
    }

    /// ME: evaluates the rates at the current state/inputs/time if needed.
    fn ensure_me_eval(&mut self) -> Result<(), ModelError> {
        self.ensure_run()?;
        if self.run.as_ref().expect("built").me_valid {
            return Ok(());
        }
        let run = self.run.as_ref().expect("built");
        let inputs = self.inputs_at(&run.sim, run.sim.time());
        let ff = self.feed_forward(&run.sim);
        let run = self.run.as_mut().expect("built");
        let t = run.sim.time();
        let r = run.sim.rates(&inputs, &ff, &mut run.me_dx);
        match r {
            Ok(()) => {
                run.out = run.sim.outputs().clone();
                run.me_valid = true;
                Ok(())
            }
            // A state the contact problem has no solution for: the importer's step was too
            // large (ME has no step halving, so the physics' retry wording is wrong).
            Err(StepError::SolverFailed { status, .. }) => {
                let advice = me_guard::advice(self.stable_step());
                Err(ModelError::discard(format!(
                    "the contact solver found no solution (status {status}) for the state at \
                     t = {t} s; {advice}"
                )))
            }
            Err(e) => Err(ModelError::error(format!(
                "derivative evaluation failed: {e}"
            ))),
        }
    }

    /// ME: the largest stable explicit-Euler step at the simulation's state (cached in the
    /// guard until the next event or state restore), or why it could not be estimated.
    fn stable_step(&mut self) -> Result<f64, String> {
        if let Some(l) = self.guard.limit {
            return Ok(l);
        }
        let run = self.run.as_ref().ok_or("no simulation")?;
        let inputs = self.inputs_at(&run.sim, run.sim.time());
        let ff = self.feed_forward(&run.sim);
        let run = self.run.as_mut().expect("checked");
        let rho = run
            .sim
            .rate_spectral_radius(&inputs, &ff, STABILITY_PROBES)
            .map_err(|e| e.to_string())?;
        let l = me_guard::largest_stable_step(rho);
        self.guard.limit = Some(l);
        Ok(l)
    }

    /// ME: the current time, FMU state vector and derivative (evaluated if needed).
    fn me_point(&mut self) -> Result<(f64, Vec<f64>, Vec<f64>), ModelError> {
        self.ensure_me_eval()?;
        let n = self.variant.table.n_states();
        let mut x = vec![0.0; n];
        FmuModel::get_states(self, &mut x);
        let run = self.run.as_ref().expect("built");
        let mut dx = vec![0.0; n];
        self.variant
            .layout
            .phys_to_fmu(run.sim.scope().n_nodes(), &run.me_dx, &mut dx);
        Ok((run.sim.time(), x, dx))
    }

    /// CS outputs at the start time: no step has been taken yet, so the force outputs come
    /// from the velocity problem at the initial state (as in ME), evaluated on a throwaway
    /// simulation so that the run itself is not touched (its solver is created by its first
    /// step, exactly as in `ves run`, whose first CSV row has zero forces instead).
    fn initial_cs_outputs(&mut self) {
        let h = self.cfg.h();
        let sc = self.cfg.effective();
        let run = self.run.as_ref().expect("built");
        let inputs = self.inputs_at(&run.sim, run.sim.time());
        let state = run.sim.state().clone();
        let eval = Simulation::new(&sc)
            .map_err(|e| e.to_string())
            .and_then(|mut tmp| {
                tmp.set_state(state).map_err(|e| e.to_string())?;
                let mut dx = vec![0.0; tmp.n_states()];
                tmp.derivatives(h, &inputs, &mut dx)
                    .map_err(|e| e.to_string())?;
                Ok(tmp.outputs().clone())
            });
        match eval {
            Ok(o) => self.run.as_mut().expect("built").out = o,
            Err(e) => self.log.warning(&format!(
                "initial force outputs not available (reported as 0): {e}"
            )),
        }
    }

    /// Outputs current for a get: ME evaluates lazily, CS reports the last step.
    pub(crate) fn current_outputs(&mut self) -> Result<&StepOutputs, ModelError> {
        if self.kind == FmuKind::ModelExchange {
            self.ensure_me_eval()?;
        } else {
            self.ensure_run()?;
        }
        Ok(&self.run.as_ref().expect("built").out)
    }

    pub(crate) fn nodes(&self) -> usize {
        match &self.run {
            Some(r) => r.sim.scope().n_nodes(),
            None => self.cfg.base.scope.segments + 1,
        }
    }

    pub(crate) fn state_value(&mut self, k: usize) -> Result<f64, ModelError> {
        let variant = self.variant;
        let run = self.ensure_run()?;
        let s = run.sim.state();
        let nn = s.x.len();
        Ok(match variant.layout.phys_index(nn, k) {
            None => 0.0,
            Some(p) if p < 3 * nn => s.x[p / 3][p % 3],
            Some(p) => s.theta[p - 3 * nn],
        })
    }

    pub(crate) fn derivative_value(&mut self, k: usize) -> Result<f64, ModelError> {
        let variant = self.variant;
        if self.kind == FmuKind::ModelExchange {
            self.ensure_me_eval()?;
            let run = self.run.as_ref().expect("built");
            let nn = run.sim.scope().n_nodes();
            return Ok(self
                .variant
                .layout
                .phys_index(nn, k)
                .map_or(0.0, |p| run.me_dx[p]));
        }
        // CS: the generalized velocities of the last internal step (interleaved layout:
        // node i at 4i..4i+3, roll of segment j at 4j+3).
        let run = self.ensure_run()?;
        let s = run.sim.state();
        let nn = s.x.len();
        Ok(match variant.layout.phys_index(nn, k) {
            None => 0.0,
            Some(p) if p < 3 * nn => s.v.get(4 * (p / 3) + p % 3).copied().unwrap_or(0.0),
            Some(p) => s.v.get(4 * (p - 3 * nn) + 3).copied().unwrap_or(0.0),
        })
    }

    // ---- accessors of the variable table (vars.rs) ----

    /// An Integer output: in co-simulation that of the last step; in model exchange the
    /// value latched at the last event (discrete variables change only at events), or the
    /// current one before the first event (initialization).
    pub(crate) fn discrete_value(&mut self, which: DiscreteOutput) -> Result<i32, ModelError> {
        if self.kind == FmuKind::ModelExchange {
            if let Some(l) = self.latched {
                return Ok(l.get(which));
            }
        }
        Ok(Latched::of(self.current_outputs()?)?.get(which))
    }

    /// Sets drive input `k` (vr order).
    pub(crate) fn set_input(&mut self, k: usize, v: f64) {
        self.inputs[k] = v;
        self.inputs_set[k] = true;
        self.invalidate_me();
    }

    pub(crate) fn mu_static(&self) -> f64 {
        self.cfg
            .mu_static
            .unwrap_or(self.cfg.base.contact.mu_static)
    }
    pub(crate) fn mu_kinetic(&self) -> f64 {
        self.cfg
            .mu_kinetic
            .unwrap_or(self.cfg.base.contact.mu_kinetic)
    }
    pub(crate) fn wall_stiffness(&self) -> f64 {
        self.cfg
            .wall_stiffness
            .unwrap_or(self.cfg.base.contact.wall_stiffness)
    }
    pub(crate) fn wall_damping(&self) -> f64 {
        self.cfg
            .wall_damping
            .unwrap_or(self.cfg.base.contact.wall_damping)
    }

    /// Sets a contact-law parameter: before initialization it rebuilds the simulation, after
    /// (tunable) it is handed to the running simulation, and refused (nothing changed) if the
    /// simulation refuses it.
    pub(crate) fn set_contact_param(
        &mut self,
        p: ContactParam,
        value: f64,
    ) -> Result<(), ModelError> {
        let old = self.cfg.clone();
        let slot = match p {
            ContactParam::MuStatic => &mut self.cfg.mu_static,
            ContactParam::MuKinetic => &mut self.cfg.mu_kinetic,
            ContactParam::WallStiffness => &mut self.cfg.wall_stiffness,
            ContactParam::WallDamping => &mut self.cfg.wall_damping,
        };
        set_opt(slot, value);
        if self.initialized {
            if let Err(e) = self.push_contact_law() {
                self.cfg = old;
                return Err(e);
            }
        } else {
            self.invalidate_run();
        }
        Ok(())
    }

    /// A colon parameter: as set, else the loaded scenario's, else (rigid colon) the table's
    /// start value.
    pub(crate) fn colon_param(&self, p: ColonParam) -> f64 {
        self.cfg.colon[p as usize].unwrap_or_else(|| match &self.cfg.base.colon.body {
            Some(b) => p.of(b),
            None => vars::colon_start(&self.variant.layout).map_or(0.0, |b| p.of(&b)),
        })
    }

    /// Sets a colon parameter (fixed: the colon body is built with the simulation).
    pub(crate) fn set_colon_param(&mut self, p: ColonParam, v: f64) -> Result<(), ModelError> {
        let positive = matches!(p, ColonParam::BendingStiffness | ColonParam::AxialStiffness);
        if positive && v <= 0.0 {
            return Err(ModelError::error(format!(
                "{} = {v}: must be > 0 ({})",
                p.name(),
                p.field()
            )));
        }
        set_opt(&mut self.cfg.colon[p as usize], v);
        self.invalidate_run();
        Ok(())
    }

    /// Number of colon body nodes of the loaded scenario (0: a rigid colon).
    pub(crate) fn colon_nodes(&self) -> usize {
        self.cfg
            .base
            .colon
            .body
            .as_ref()
            .map_or(0, |b| b.elements + 1)
    }

    /// Rebuilds of the contact program's sparsity pattern since the start (the deformable
    /// colon's contact windows moved along the colon).
    pub(crate) fn colon_relayouts(&mut self) -> Result<i32, ModelError> {
        let run = self.ensure_run()?;
        let n = run.relayouts_offset + run.sim.stats().relayouts as i64;
        i32::try_from(n.max(0)).map_err(|_| {
            ModelError::error(format!("colon_relayouts = {n} does not fit an FMI Integer"))
        })
    }

    pub(crate) fn set_internal_step(&mut self, h: f64) {
        set_opt(&mut self.cfg.internal_step, h);
        self.invalidate_run();
    }

    /// `drive_mode`: 1 = motion, 2 = force.
    /// The `live_address` parameter.
    pub(crate) fn live_address(&self) -> &str {
        self.live.address()
    }

    /// Sets the `live_address` parameter (checked; the stream starts at initialization).
    pub(crate) fn set_live_address(&mut self, value: &str) -> Result<(), ModelError> {
        self.live.set_address(value).map_err(ModelError::error)
    }

    pub(crate) fn drive_mode_code(&self) -> i32 {
        match self.cfg.mode() {
            DriveMode::Motion => 1,
            DriveMode::Force => 2,
        }
    }

    pub(crate) fn set_drive_mode(&mut self, code: i32) {
        self.cfg.drive_mode = Some(code);
        self.invalidate_run();
    }

    pub(crate) fn set_use_scenario_program(&mut self, on: bool) {
        self.cfg.use_scenario_program = on;
        self.invalidate_run();
    }

    /// Loads the scenario named by the `scenario` parameter.
    pub(crate) fn set_scenario(&mut self, value: &str) -> Result<(), ModelError> {
        let s = load_scenario(value, self.resource_dir.as_deref()).map_err(ModelError::error)?;
        self.cfg.scenario_param = value.to_owned();
        self.cfg.base = s;
        self.invalidate_run();
        if self.log.enabled(Category::Events) {
            self.log.event(&format!("scenario \"{value}\" loaded"));
        }
        Ok(())
    }

    /// The contact law changed after initialization: hand it to the simulation.
    fn push_contact_law(&mut self) -> Result<(), ModelError> {
        let sc = self.cfg.effective();
        if let Some(run) = &mut self.run {
            let c = &sc.contact;
            run.sim
                .set_contact_law(c.wall_stiffness, c.wall_damping, c.mu_static, c.mu_kinetic)
                .map_err(|e| ModelError::error(format!("contact law: {e}")))?;
            run.me_valid = false;
        }
        Ok(())
    }

    /// Size and end time of the next internal step as `do_step` would take it (for
    /// derivatives).
    fn next_internal(&self, run: &Run) -> (f64, f64) {
        let s = run.grid.next_step(run.sim.time());
        (s.dt(), s.t1)
    }
}

fn set_opt(slot: &mut Option<f64>, v: f64) {
    *slot = Some(v);
}

impl FmuModel for Endoscope {
    type State = Snapshot;

    /// The generic table, or the scenario-exact one if the FMU's resources carry
    /// [`vars::BAKED_SCENARIO`].
    fn table(resource_dir: Option<&Path>) -> Result<&'static Table<Self>, ModelError> {
        Ok(&vars::for_resources(resource_dir)
            .map_err(ModelError::error)?
            .table)
    }

    fn instantiate(ctx: &InstantiateContext) -> Result<Self, ModelError> {
        let variant =
            vars::for_resources(ctx.resource_dir.as_deref()).map_err(ModelError::error)?;
        Ok(Endoscope {
            log: ctx.logger.clone(),
            kind: ctx.kind,
            resource_dir: ctx.resource_dir.clone(),
            cfg: Config::new(variant.layout.scenario()),
            inputs: vars::initial_inputs(variant.layout.scenario(), 0.0),
            variant,
            latched: None,
            guard: StepGuard::default(),
            inputs_set: [false; 6],
            start_time: 0.0,
            initialized: false,
            run: None,
            live: LiveLink::default(),
        })
    }

    fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        _stop: Option<f64>,
    ) -> Result<(), ModelError> {
        self.start_time = start;
        self.invalidate_run();
        if let Some(tol) = tolerance {
            if self.log.enabled(Category::Solver) {
                self.log.solver(&format!(
                    "tolerance {tol} noted; the contact solver runs at its own fixed \
                     tolerances (co-simulation accuracy is set by internal_step)"
                ));
            }
        }
        Ok(())
    }

    fn exit_initialization(&mut self) -> Result<(), ModelError> {
        self.ensure_run()?;
        if let Err(e) = self.live.start(&self.run.as_ref().expect("built").sim) {
            self.log.warning(&format!("live_address: no stream: {e}"));
        }
        self.initialized = true;
        self.invalidate_me();
        if self.kind == FmuKind::CoSimulation {
            self.initial_cs_outputs();
        }
        Ok(())
    }

    // ---- co-simulation ----

    fn do_step(&mut self, t: f64, h_comm: f64) -> Result<StepResult, ModelError> {
        self.ensure_run()?;
        let t_end = t + h_comm;
        let use_program = self.cfg.use_scenario_program;
        let held = to_drive(&self.inputs);
        let run = self.run.as_mut().expect("built");
        let mut grid = run.grid;
        let r = grid.advance(run.sim.time(), t_end, |s| {
            // The step starts at the simulation's own clock (it accumulates its steps).
            let now = run.sim.time();
            let dt = s.t1 - now;
            let inputs = if use_program {
                run.sim.inputs_at(s.t1)
            } else {
                held
            };
            match run.sim.step(dt, &inputs) {
                Ok(o) => {
                    run.out.clone_from(o);
                    Ok(())
                }
                Err(e) => Err((now, dt, e)),
            }
        });
        run.grid = grid;
        let steps = match r {
            Ok(n) => n,
            Err((now, dt, e)) => {
                let lst = run.sim.time().clamp(t, t_end);
                self.log.warning(&format!(
                    "fmi2DoStep: internal step from t = {now} by {dt} s failed: {e}; \
                     discarding the rest of the communication step"
                ));
                return Ok(StepResult::Discard {
                    last_successful_time: lst,
                });
            }
        };
        {
            let run = self.run.as_ref().expect("built");
            self.live.offer(&run.out, run.sim.scope().n_nodes());
        }
        if self.log.enabled(Category::Solver) {
            let o = &self.run.as_ref().expect("built").out;
            self.log.solver(&format!(
                "doStep t = {t} + {h_comm}: {steps} internal steps, {} contacts, handle force \
                 {} N, {} iterations in the last step",
                o.contact_count, o.handle_force, o.solver_iterations
            ));
        }
        Ok(StepResult::Ok)
    }

    // ---- model exchange ----

    fn set_time(&mut self, t: f64) {
        if let Some(run) = &mut self.run {
            if run.sim.time() != t {
                run.sim.set_time(t);
                if self.cfg.use_scenario_program {
                    run.me_valid = false;
                }
            }
        }
    }

    fn get_states(&mut self, x: &mut [f64]) {
        let variant = self.variant;
        match self.ensure_run() {
            Ok(run) => {
                let nn = run.sim.scope().n_nodes();
                let mut phys = std::mem::take(&mut run.scratch);
                run.sim.get_continuous_states(&mut phys);
                variant.layout.phys_to_fmu(nn, &phys, x);
                run.scratch = phys;
            }
            Err(e) => {
                self.log.error(&format!("fmi2GetContinuousStates: {e}"));
                x.fill(0.0);
            }
        }
    }

    fn set_states(&mut self, x: &[f64]) -> Result<(), ModelError> {
        let variant = self.variant;
        let run = self.ensure_run()?;
        let nn = run.sim.scope().n_nodes();
        let mut cur = std::mem::take(&mut run.scratch);
        run.sim.get_continuous_states(&mut cur);
        let mut new = cur.clone();
        variant.layout.fmu_to_phys(nn, x, &mut new);
        let r = if new == cur {
            // Only padding changed (e.g. a finite-difference Jacobian column): cache stays.
            Ok(())
        } else if let Err(why) = me_guard::check_state(&run.sim, &new) {
            // Refused: the simulation keeps its (last valid) state, where the limit is taken.
            let t = run.sim.time();
            run.scratch = cur;
            let advice = me_guard::advice(self.stable_step());
            return Err(ModelError::discard(format!(
                "state at t = {t} s is outside the physically possible set: {why}; {advice}"
            )));
        } else {
            run.me_valid = false;
            run.sim
                .set_continuous_states(&new)
                .map_err(|e| ModelError::error(format!("fmi2SetContinuousStates: {e}")))
        };
        run.scratch = cur;
        r
    }

    fn derivatives(&mut self, dx: &mut [f64]) -> Result<(), ModelError> {
        self.ensure_me_eval()?;
        let run = self.run.as_ref().expect("built");
        self.variant
            .layout
            .phys_to_fmu(run.sim.scope().n_nodes(), &run.me_dx, dx);
        Ok(())
    }

    fn enter_event_mode(&mut self) -> Result<(), ModelError> {
        Ok(())
    }

    fn event_update(&mut self) -> Result<EventInfo, ModelError> {
        // Discrete outputs change at events only: latch them at the current state. The
        // contact set changed: the stable-step estimate is re-taken when next needed.
        self.guard.limit = None;
        self.ensure_me_eval()?;
        self.latched = Some(Latched::of(&self.run.as_ref().expect("built").out)?);
        Ok(EventInfo::default())
    }

    fn enter_continuous_time_mode(&mut self) -> Result<(), ModelError> {
        // The start point of the integration (the importer's first derivative call reuses it).
        let (t, x, dx) = self.me_point()?;
        self.guard.record(t, &x, &dx);
        Ok(())
    }

    fn completed_integrator_step(&mut self) -> Result<StepEvent, ModelError> {
        let (t, x, dx) = self.me_point()?;
        if let Some(dt) = self.guard.euler_step(t, &x) {
            if self.guard.derivative_changed(&dx) {
                let limit = self.stable_step();
                if limit.as_ref().is_ok_and(|l| dt >= l * (1.0 - 1e-9)) {
                    let l = limit.clone().expect("checked");
                    self.guard.reset();
                    return Err(ModelError::discard(format!(
                        "the explicit Euler step of {dt} s to t = {t} s is not stable: the \
                         largest stable step is {l:.3e} s; {}",
                        me_guard::advice(limit)
                    )));
                }
            }
        }
        // Accept the friction stick/slip proposal of the evaluation at the accepted state.
        let run = self.run.as_mut().expect("built");
        let count = Latched::of(&run.out)?.contact_count;
        run.sim.completed_integrator_step();
        run.me_valid = false;
        self.live.offer(&run.out, run.sim.scope().n_nodes());
        // The derivative with the accepted friction state: the start of the next step (the
        // importer's next fmi2GetDerivatives at this state reuses the evaluation).
        let (t, x, dx) = self.me_point()?;
        self.guard.record(t, &x, &dx);
        // The trainee metrics advanced with the accepted step (`Simulation::
        // completed_integrator_step`): a changed Integer metric is a step event too.
        let metrics = Latched::of(&self.run.as_ref().expect("built").out)?.metrics;
        // A contact made or lost is a step event: the importer enters event mode, where
        // fmi2NewDiscreteStates latches the new contact count.
        Ok(StepEvent {
            enter_event_mode: self
                .latched
                .is_some_and(|l| l.contact_count != count || l.metrics != metrics),
            terminate_simulation: false,
        })
    }

    // ---- FMU state ----

    fn get_state(&self) -> Snapshot {
        // The physics `State` is complete (the solver keeps no history that affects a step:
        // Clarabel's equilibration is off and the previous drive inputs are part of the state),
        // so restoring it into a fresh simulation continues the run bit for bit.
        Snapshot {
            config: self.cfg.clone(),
            inputs: self.inputs,
            inputs_set: self.inputs_set,
            start_time: self.start_time,
            initialized: self.initialized,
            latched: self.latched,
            run: self.run.as_ref().map(|r| RunSnapshot {
                state: r.sim.state().clone(),
                out: r.out.clone(),
                t_start: r.grid.t_start,
                k: r.grid.k,
                colon_relayouts: (r.relayouts_offset + r.sim.stats().relayouts as i64).max(0)
                    as u64,
                metrics: Some(r.sim.metrics().clone()),
            }),
        }
    }

    fn set_state(&mut self, s: &Snapshot) -> Result<(), ModelError> {
        self.cfg = s.config.clone();
        self.inputs = s.inputs;
        self.inputs_set = s.inputs_set;
        self.start_time = s.start_time;
        match &s.run {
            None => self.run = None,
            Some(rs) => {
                // Builds from the snapshot's config (this may reset unset inputs: restore
                // them), then puts the fresh simulation in the snapshot state.
                self.run = None;
                self.ensure_run()?;
                self.inputs = s.inputs;
                {
                    let run = self.run.as_mut().expect("built");
                    run.grid.t_start = rs.t_start;
                    run.grid.k = rs.k;
                    run.out = rs.out.clone();
                    run.sim
                        .set_state(rs.state.clone())
                        .map_err(|e| ModelError::error(format!("FMU state: {e}")))?;
                    if let Some(m) = &rs.metrics {
                        run.sim.set_metrics(m.clone());
                    }
                    // Restoring may rebuild the program's pattern: the count is the snapshot's.
                    run.relayouts_offset =
                        rs.colon_relayouts as i64 - run.sim.stats().relayouts as i64;
                }
            }
        }
        self.initialized = s.initialized;
        self.latched = s.latched;
        self.guard.reset();
        Ok(())
    }

    fn serialize_state(s: &Snapshot) -> Result<Vec<u8>, ModelError> {
        let json = serde_json::to_vec(s)
            .map_err(|e| ModelError::error(format!("cannot serialize the FMU state: {e}")))?;
        let mut w = ByteWriter::new();
        w.str(vars::MODEL_IDENTIFIER).bytes(&json);
        Ok(ves_fmi_export::state::encode(
            STATE_MAGIC,
            STATE_VERSION,
            &w.finish(),
        ))
    }

    fn deserialize_state(bytes: &[u8]) -> Result<Snapshot, ModelError> {
        let p = ves_fmi_export::state::decode(STATE_MAGIC, STATE_VERSION, bytes)?;
        let mut r = ByteReader::new(p);
        let id = r.str()?;
        if id != vars::MODEL_IDENTIFIER {
            return Err(ModelError::error(format!(
                "serialized state belongs to model \"{id}\", not {}",
                vars::MODEL_IDENTIFIER
            )));
        }
        let json = r.bytes()?;
        r.finish()?;
        let s: Snapshot = serde_json::from_slice(json)
            .map_err(|e| ModelError::error(format!("serialized state is corrupt: {e}")))?;
        if let Some(rs) = &s.run {
            let nn = rs.state.x.len();
            if nn > MAX_BAKED_NODES || nn != s.config.effective().scope.segments + 1 {
                return Err(ModelError::error(format!(
                    "serialized state has {nn} nodes, inconsistent with its scenario"
                )));
            }
        }
        Ok(s)
    }

    // ---- directional derivatives ----

    /// The default finite differences ([`ves_fmi_export::fd`]) evaluate the unknowns here:
    /// with perturbed drive inputs, CS takes the next internal step from the current state
    /// ([`Simulation::probe`], side-effect free) and ME solves the velocity problem at the
    /// current state; the unknowns are read through the table from those outputs. Knowns that
    /// are states (ME) go through the table's generic path (FMU-state snapshot).
    fn evaluate_perturbed(
        &mut self,
        table: &Table<Self>,
        knowns: &[usize],
        values: &[f64],
        unknowns: &[usize],
        out: &mut [f64],
    ) -> Result<(), ModelError> {
        let mut u = self.inputs;
        for (&row, &v) in knowns.iter().zip(values) {
            let r = table.specs()[row].value_reference as usize;
            if !vr::INPUTS.contains(&(r as u32)) {
                return ves_fmi_export::fd::evaluate_through_table(
                    self, table, knowns, values, unknowns, out,
                );
            }
            u[r] = v;
        }
        if self.cfg.use_scenario_program {
            // The inputs are ignored: every sensitivity to them is zero.
            u = self.inputs;
        }
        self.ensure_run()?;
        let fail = |e: ves_physics::StepError| {
            ModelError::error(format!("directional derivative: evaluation failed: {e}"))
        };
        match self.kind {
            FmuKind::CoSimulation => {
                let (h_next, _) = self.next_internal(self.run.as_ref().expect("built"));
                let run = self.run.as_mut().expect("built");
                let probe = run.sim.probe(h_next, &to_drive(&u)).map_err(fail)?;
                let nominal = std::mem::replace(&mut run.out, probe);
                let r = unknowns
                    .iter()
                    .zip(out.iter_mut())
                    .try_for_each(|(&row, o)| {
                        *o = table.get_real(self, row)?;
                        Ok(())
                    });
                self.run.as_mut().expect("built").out = nominal;
                r
            }
            FmuKind::ModelExchange => {
                {
                    let ff = self.feed_forward(&self.run.as_ref().expect("built").sim);
                    let run = self.run.as_mut().expect("built");
                    run.sim
                        .rates(&to_drive(&u), &ff, &mut run.me_dx)
                        .map_err(fail)?;
                    run.out = run.sim.outputs().clone();
                    run.me_valid = true;
                }
                let r = unknowns
                    .iter()
                    .zip(out.iter_mut())
                    .try_for_each(|(&row, o)| {
                        *o = table.get_real(self, row)?;
                        Ok(())
                    });
                // The cache (outputs, friction proposal) now holds the perturbed evaluation:
                // the next access re-evaluates at the importer's inputs.
                self.invalidate_me();
                r
            }
        }
    }
}
