//! The one variable table of `VesEndoscope`, its metadata and everything derived from it
//! (modelDescription.xml, GUID, HTML documentation).
//!
//! Value-reference layout (unique per base type; `N` = nodes the table provides for, see
//! [`Layout`]):
//!
//! | Real vr          | variables                                                        |
//! |------------------|------------------------------------------------------------------|
//! | 0–5              | inputs `insertion_depth` … `tip_angulation_lr`                    |
//! | 10–14            | parameters `mu_static` … `internal_step`                          |
//! | 15–18            | colon parameters `colon_bending_stiffness` … `colon_drag`         |
//! | 20–49            | scalar outputs (handle, pose, contact force, energies)            |
//! | 50–51            | colon outputs `max_tether_stretch`, `colon_elastic_energy`        |
//! | 60 + k           | trainee metric k of `METRIC_FIELDS` that is a Real (`tip_arc` …)   |
//! | 100 … 100+N−1    | `contact_force[1..N]`                                             |
//! | 1000 …           | continuous states `node_position[i,c]` (3N), `segment_roll[j]` (N−1) |
//! | 2000 …           | their derivatives                                                 |
//! | 3000 … 3000+3M−1 | outputs `colon_node_position[i,c]` (M colon nodes)                |
//!
//! Integer: 0 `drive_mode`, 1 `node_count` (calculated parameter), outputs 2
//! `contact_count`, 3 `solver_iterations`, 4 `solver_status`, 5 `halved_retries`, 6
//! `energy_retries`, 7 `energy_gain_steps`, 8 `colon_relayouts`, 9 `colon_node_count`
//! (calculated parameter), 20 + k trainee metric k of `METRIC_FIELDS` that is an Integer
//! (`advancing`, `loop_state`, `loop_count`, `paradoxical_count`, `wall_warning_count`,
//! `perforation_risk_count`, `pain_episode_count`). Boolean: 0 `use_scenario_program`. String: 0 `scenario` (generic
//! FMU only), 1 `live_address`.
//!
//! The deformable colon (`[colon.body]`, co-simulation only): the parameters override the
//! loaded scenario's colon body (set on a scenario with a rigid colon they are an error at
//! initialization naming them); the outputs read 0 for a rigid colon. The generic table
//! declares [`MAX_COLON_NODES`] colon nodes (padding reads 0); a scenario-exact FMU exactly
//! its scenario's colon nodes, and no colon rows at all when its colon is rigid.
//!
//! The trainee metrics (`ves_physics::metrics`) are the simulation's own tracker, updated once
//! per internal step (co-simulation) or per completed integrator step (model exchange, where
//! the Integer ones change only at events: a change requests a step event).
//!
//! Two layouts ([`Layout`]):
//! - the **generic** FMU: the scope discretization comes from the `scenario` parameter, but FMI
//!   needs a fixed variable set, so per-node variables are declared for [`MAX_NODES`] nodes:
//!   entries beyond the scenario's node count read 0, padded continuous states are 0 with
//!   derivative 0;
//! - a **scenario-exact** FMU (`ves fmu build --scenario FILE`): the scenario is baked in
//!   (`resources/baked_scenario.toml`, read at `fmi2Instantiate`), the table has exactly its
//!   nodes and segments (no padding), its start values and default experiment, and no
//!   `scenario` parameter.

use std::path::Path;
use std::sync::{Mutex, OnceLock};

use ves_fmi_export::meta::{units, ves_meta};
use ves_fmi_export::table::Access;
use ves_fmi_export::{Causality, Initial, ModelError, Table, Var, VarSpec, VarType, Variability};
use ves_modeldescription::{CoSimulationCaps, DefaultExperiment, FmuMeta, ModelExchangeCaps};
use ves_physics::metrics::METRIC_FIELDS;
use ves_physics::scenario::ColonBodySpec;
use ves_physics::{DriveMode, Scenario, StepOutputs};

use crate::model::{ColonParam, ContactParam, Endoscope};

/// `modelIdentifier` (names the shared library `binaries/linux64/VesEndoscope.so`).
pub const MODEL_IDENTIFIER: &str = "VesEndoscope";

/// Maximum number of scope nodes (handle … tip) the generic table provides for:
/// scenarios with `scope.segments <= MAX_NODES - 1` are accepted.
pub const MAX_NODES: usize = 128;
/// Maximum number of segments (`MAX_NODES - 1`).
pub const MAX_SEGMENTS: usize = MAX_NODES - 1;
/// Number of continuous states of the generic table (3 per node plus one roll per segment).
pub const N_STATES: usize = 3 * MAX_NODES + MAX_SEGMENTS;
/// Most nodes a scenario-exact FMU can have (its value references stay in their ranges:
/// 4·250 − 1 states from vr 1000 end before the derivatives at 2000).
pub const MAX_BAKED_NODES: usize = 250;
/// The file in `resources/` that makes an FMU scenario-exact.
pub const BAKED_SCENARIO: &str = "baked_scenario.toml";

/// Colon body nodes the generic table provides for (`colon_node_position[1..128, 1..3]`):
/// scenarios with `colon.body.elements <= MAX_COLON_NODES - 1` are accepted.
pub const MAX_COLON_NODES: usize = 128;
/// Most colon nodes a scenario-exact FMU can declare (keeps its model description bounded).
pub const MAX_BAKED_COLON_NODES: usize = 1000;

/// Nominal value of a node coordinate state (m).
pub const NOMINAL_POSITION: f64 = 0.1;
/// Nominal value of a segment roll state (rad).
pub const NOMINAL_ROLL: f64 = 1.0;

/// Default experiment of the generic FMU: the first 10 s of the default scenario (free
/// insertion, then the scope meets the colon wall at about 5 s). The step size is the default
/// scenario's internal step (5 ms), the communication step of co-simulation, which at this
/// step reproduces `ves run` exactly; model exchange's rates are stiff (explicit integrators
/// need steps below ~2e-4 s, see the crate docs), so its importers integrate with their own
/// (implicit) step control and use this as the output interval. The tolerance is 1e-6: the
/// handle force is EA times the scope's axial strain, whose displacements are micrometres
/// (CVode at rtol 1e-4 misses the force by 15 % of its peak on `motion_insertion.toml`, at
/// 1e-5 by 3 %, at 1e-6 by 0.3 %; tests/python/test_me_integrators.py).
pub const DEFAULT_START: f64 = 0.0;
pub const DEFAULT_STOP: f64 = 10.0;
pub const DEFAULT_STEP: f64 = 0.005;
pub const DEFAULT_TOLERANCE: f64 = 1e-6;

/// Value references.
pub mod vr {
    // ---- Real inputs ----
    pub const INSERTION_DEPTH: u32 = 0;
    pub const ROLL_ANGLE: u32 = 1;
    pub const THRUST_FORCE: u32 = 2;
    pub const TWIST_TORQUE: u32 = 3;
    pub const TIP_ANGULATION_UD: u32 = 4;
    pub const TIP_ANGULATION_LR: u32 = 5;
    /// All Real inputs, in [`ves_physics::DriveInputs`] field order.
    pub const INPUTS: [u32; 6] = [0, 1, 2, 3, 4, 5];

    // ---- Real parameters ----
    pub const MU_STATIC: u32 = 10;
    pub const MU_KINETIC: u32 = 11;
    pub const WALL_STIFFNESS: u32 = 12;
    pub const WALL_DAMPING: u32 = 13;
    pub const INTERNAL_STEP: u32 = 14;
    /// Colon body parameters (rows only where the table has a colon).
    pub const COLON_BENDING_STIFFNESS: u32 = 15;
    pub const COLON_AXIAL_STIFFNESS: u32 = 16;
    pub const COLON_TETHER_SCALE: u32 = 17;
    pub const COLON_DRAG: u32 = 18;

    // ---- Real outputs ----
    pub const HANDLE_FORCE: u32 = 20;
    pub const HANDLE_TORQUE: u32 = 21;
    pub const INSERTION_DEPTH_ACTUAL: u32 = 22;
    pub const ROLL_ANGLE_ACTUAL: u32 = 23;
    /// `tip_position[1..3]` = 24, 25, 26.
    pub const TIP_POSITION: u32 = 24;
    /// `tip_direction[1..3]` = 27, 28, 29.
    pub const TIP_DIRECTION: u32 = 27;
    pub const MAX_CONTACT_FORCE: u32 = 31;
    /// `handle_wrench[1..6]` = 34..39.
    pub const HANDLE_WRENCH: u32 = 34;
    /// `colon_force[1..3]` = 40, 41, 42.
    pub const COLON_FORCE: u32 = 40;
    pub const COLON_AXIAL_FORCE: u32 = 43;
    pub const MAX_PENETRATION: u32 = 44;
    pub const ELASTIC_ENERGY: u32 = 45;
    pub const WALL_ENERGY: u32 = 46;
    pub const DISSIPATED_POWER: u32 = 47;
    pub const INPUT_POWER: u32 = 48;
    /// Deformable colon outputs.
    pub const MAX_TETHER_STRETCH: u32 = 50;
    pub const COLON_ELASTIC_ENERGY: u32 = 51;
    /// Trainee metric k of [`ves_physics::metrics::METRIC_FIELDS`] (a Real) = 60 + k.
    pub const METRICS_REAL: u32 = 60;
    /// `contact_force[1..N]` = 100 ...
    pub const CONTACT_FORCE: u32 = 100;
    /// `colon_node_position[i,c]` = `COLON_NODE_POSITION + 3 (i-1) + (c-1)`.
    pub const COLON_NODE_POSITION: u32 = 3000;

    /// First continuous state: `node_position[i,c]` = `STATES + 3 (i-1) + (c-1)`,
    /// `segment_roll[j]` = `STATES + 3 N + (j-1)` (N = [`super::Layout::nodes`]).
    pub const STATES: u32 = 1000;
    /// First state derivative (same layout as [`STATES`]).
    pub const DERIVATIVES: u32 = 2000;

    // ---- Integer ----
    pub const DRIVE_MODE: u32 = 0;
    pub const NODE_COUNT: u32 = 1;
    /// Outputs (discrete): number of loaded wall contacts, interior-point iterations and
    /// status code of the last solve.
    pub const CONTACT_COUNT: u32 = 2;
    pub const SOLVER_ITERATIONS: u32 = 3;
    pub const SOLVER_STATUS: u32 = 4;
    /// Outputs (discrete): step retries since the start (solver failure, energy guard) and
    /// steps accepted although they gained energy.
    pub const HALVED_RETRIES: u32 = 5;
    pub const ENERGY_RETRIES: u32 = 6;
    pub const ENERGY_GAIN_STEPS: u32 = 7;
    /// Output (discrete): rebuilds of the contact program's sparsity pattern (deformable
    /// colon), since the start.
    pub const COLON_RELAYOUTS: u32 = 8;
    /// Calculated parameter: colon body nodes of the loaded scenario (0 = rigid colon).
    pub const COLON_NODE_COUNT: u32 = 9;
    /// Trainee metric k of [`ves_physics::metrics::METRIC_FIELDS`] (an Integer) = 20 + k.
    pub const METRICS_INTEGER: u32 = 20;
    // ---- Boolean ----
    pub const USE_SCENARIO_PROGRAM: u32 = 0;
    // ---- String ----
    pub const SCENARIO: u32 = 0;
    pub const LIVE_ADDRESS: u32 = 1;
}

/// Central-difference half-steps δ used by the directional derivatives, per input (the
/// derivative w.r.t. input `k` is `(y(u + δ_k e_k) − y(u − δ_k e_k)) / (2 δ_k)`):
/// 1 µm, 10 µrad, 0.1 mN, 1 µN·m, 10 µrad, 10 µrad.
///
/// They are small on purpose: with the wall contacts sticking, the step response is only
/// linear over a few micrometres (a larger push starts the contacts slipping and the secant
/// stiffness drops — in the motion-driven example at 7 s the central difference falls from
/// 26.7 kN/m at δ ≤ 1 µm to 25.6 kN/m at 10 µm and 20.4 kN/m at 1 mm), while the contact
/// solver resolves forces to ~1e-6 relative (Clarabel's duality gap of 1e-12 on objectives
/// of 1e-5…1e-3), which at 1 µm is ~0.1% of the difference.
pub const FD_DELTA: [f64; 6] = [1e-6, 1e-5, 1e-4, 1e-6, 1e-5, 1e-5];

/// The embedded default scenario (parsed once).
pub fn default_scenario() -> &'static Scenario {
    static S: OnceLock<Scenario> = OnceLock::new();
    S.get_or_init(Scenario::default_fig12)
}

/// Start values of the six drive inputs: the default scenario's programs at t = 0 (in force
/// mode the position inputs hold the initial pose: depth `initial_depth`, roll 0).
pub fn default_inputs() -> [f64; 6] {
    initial_inputs(default_scenario(), 0.0)
}

/// The Integer outputs that count or code something about the last solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DiscreteOutput {
    ContactCount,
    SolverIterations,
    SolverStatus,
    HalvedRetries,
    EnergyRetries,
    EnergyGainSteps,
    /// Trainee metric k of [`ves_physics::metrics::METRIC_FIELDS`] (an Integer one).
    Metric(usize),
}

/// The drive inputs a scenario prescribes at time `t`, evaluated in the scenario's own drive
/// mode: in force mode the position inputs are the initial pose (`initial_depth`, roll 0).
pub fn initial_inputs(s: &Scenario, t: f64) -> [f64; 6] {
    let d = &s.drive;
    let (depth, roll) = match d.mode {
        DriveMode::Motion => (d.insertion.eval(t), d.roll.eval(t)),
        DriveMode::Force => (d.initial_depth, 0.0),
    };
    [
        depth,
        roll,
        d.thrust.eval(t),
        d.twist.eval(t),
        d.angulation_ud.eval(t),
        d.angulation_lr.eval(t),
    ]
}

/// What a table provides for: `nodes` scope nodes (3 position states each, a roll state per
/// segment between them), `colon_nodes` colon body nodes (0: no colon rows), and the
/// baked-in scenario of a scenario-exact FMU.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    pub nodes: usize,
    pub colon_nodes: usize,
    /// The scenario of a scenario-exact FMU (`None`: the generic FMU).
    pub baked: Option<Scenario>,
}

impl Layout {
    /// The generic FMU's layout: [`MAX_NODES`] nodes, any scenario up to that size.
    pub fn generic() -> Layout {
        Layout {
            nodes: MAX_NODES,
            colon_nodes: MAX_COLON_NODES,
            baked: None,
        }
    }

    /// The layout of a scenario-exact FMU for `s` (exactly its nodes).
    pub fn baked(s: Scenario) -> Result<Layout, String> {
        let nodes = s.scope.segments + 1;
        if nodes > MAX_BAKED_NODES {
            return Err(format!(
                "scenario has {} segments; a scenario-exact FMU provides for at most {}",
                s.scope.segments,
                MAX_BAKED_NODES - 1
            ));
        }
        let colon_nodes = s.colon.body.as_ref().map_or(0, |b| b.elements + 1);
        if colon_nodes > MAX_BAKED_COLON_NODES {
            return Err(format!(
                "scenario's deformable colon has {colon_nodes} nodes; a scenario-exact FMU \
                 provides for at most {MAX_BAKED_COLON_NODES}"
            ));
        }
        Ok(Layout {
            nodes,
            colon_nodes,
            baked: Some(s),
        })
    }

    /// The scenario the start values come from (baked, else the embedded default).
    pub fn scenario(&self) -> &Scenario {
        self.baked.as_ref().unwrap_or_else(|| default_scenario())
    }

    /// Number of continuous states (3 per node, 1 per segment).
    pub fn n_states(&self) -> usize {
        4 * self.nodes - 1
    }

    /// Name of continuous state `k` (0-based FMU state index).
    pub fn state_name(&self, k: usize) -> String {
        if k < 3 * self.nodes {
            format!("node_position[{},{}]", k / 3 + 1, k % 3 + 1)
        } else {
            format!("segment_roll[{}]", k - 3 * self.nodes + 1)
        }
    }

    /// FMU state index `k` → physics state index for a scope of `nn` nodes (`None` for
    /// padding).
    pub fn phys_index(&self, nn: usize, k: usize) -> Option<usize> {
        if k < 3 * self.nodes {
            (k < 3 * nn).then_some(k)
        } else {
            let j = k - 3 * self.nodes;
            (j < nn - 1).then_some(3 * nn + j)
        }
    }

    /// Maps the physics state vector (x₀…x_N, θ₀…θ_{N−1}) of `nn` nodes to the FMU layout.
    pub fn phys_to_fmu(&self, nn: usize, phys: &[f64], fmu: &mut [f64]) {
        fmu.fill(0.0);
        fmu[..3 * nn].copy_from_slice(&phys[..3 * nn]);
        let r = 3 * self.nodes;
        fmu[r..r + nn - 1].copy_from_slice(&phys[3 * nn..4 * nn - 1]);
    }

    /// Inverse of [`Layout::phys_to_fmu`] (padding ignored).
    pub fn fmu_to_phys(&self, nn: usize, fmu: &[f64], phys: &mut [f64]) {
        phys[..3 * nn].copy_from_slice(&fmu[..3 * nn]);
        let r = 3 * self.nodes;
        phys[3 * nn..4 * nn - 1].copy_from_slice(&fmu[r..r + nn - 1]);
    }
}

/// The colon body the colon parameters' start values come from: the baked scenario's (none
/// for a rigid one: no colon rows); for the generic FMU the default scenario's, or, its colon
/// being rigid, that of the shipped example [`crate::package::DEFORMABLE_EXAMPLE`].
pub fn colon_start(layout: &Layout) -> Option<ColonBodySpec> {
    if let Some(s) = &layout.baked {
        return s.colon.body.clone();
    }
    if let Some(b) = &default_scenario().colon.body {
        return Some(b.clone());
    }
    static EXAMPLE: OnceLock<ColonBodySpec> = OnceLock::new();
    Some(
        EXAMPLE
            .get_or_init(|| {
                let text = crate::package::example_scenario(crate::package::DEFORMABLE_EXAMPLE)
                    .expect("the deformable example is shipped");
                Scenario::from_toml_str(text)
                    .ok()
                    .and_then(|s| s.colon.body)
                    .expect("the shipped deformable example has a valid [colon.body]")
            })
            .clone(),
    )
}

/// A layout with its table: the generic FMU, or one scenario-exact FMU.
pub struct Variant {
    pub layout: Layout,
    pub table: Table<Endoscope>,
}

impl Variant {
    fn new(layout: Layout) -> Result<Variant, String> {
        let table = Table::new(meta(&layout), build_table(&layout))
            .map_err(|e| format!("VesEndoscope variable table is invalid: {e}"))?;
        Ok(Variant { layout, table })
    }
}

/// The generic FMU (built once).
pub fn generic() -> &'static Variant {
    static V: OnceLock<Variant> = OnceLock::new();
    V.get_or_init(|| Variant::new(Layout::generic()).unwrap_or_else(|e| panic!("{e}")))
}

/// The scenario-exact FMU for the scenario TOML `text` (built once per distinct text in a
/// process; each is kept for the life of the process, like the generic table).
pub fn baked(text: &str) -> Result<&'static Variant, String> {
    static CACHE: Mutex<Vec<(String, &'static Variant)>> = Mutex::new(Vec::new());
    let mut cache = CACHE.lock().unwrap_or_else(|p| p.into_inner());
    if let Some((_, v)) = cache.iter().find(|(t, _)| t == text) {
        return Ok(v);
    }
    let s = Scenario::from_toml_str(text).map_err(|e| format!("baked scenario: {e}"))?;
    s.validate().map_err(|e| format!("baked scenario: {e}"))?;
    let v: &'static Variant = Box::leak(Box::new(Variant::new(Layout::baked(s)?)?));
    cache.push((text.to_owned(), v));
    Ok(v)
}

/// The variant of the FMU whose resources are in `resource_dir`: scenario-exact if it ships
/// [`BAKED_SCENARIO`], else generic.
pub fn for_resources(resource_dir: Option<&Path>) -> Result<&'static Variant, String> {
    let Some(p) = resource_dir.map(|d| d.join(BAKED_SCENARIO)) else {
        return Ok(generic());
    };
    match std::fs::read_to_string(&p) {
        Ok(text) => baked(&text).map_err(|e| format!("{}: {e}", p.display())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(generic()),
        Err(e) => Err(format!("cannot read {}: {e}", p.display())),
    }
}

fn real(start: Option<f64>, unit: Option<&str>) -> VarType {
    VarType::Real {
        start,
        unit: unit.map(str::to_owned),
        min: None,
        max: None,
        nominal: None,
        derivative_of: None,
    }
}

fn bounded(start: f64, unit: Option<&str>, min: Option<f64>, max: Option<f64>) -> VarType {
    VarType::Real {
        start: Some(start),
        unit: unit.map(str::to_owned),
        min,
        max,
        nominal: None,
        derivative_of: None,
    }
}

struct Row {
    name: String,
    vr: u32,
    causality: Causality,
    variability: Variability,
    initial: Option<Initial>,
    ty: VarType,
    description: String,
    deps: Option<Vec<String>>,
    access: Access<Endoscope>,
}

impl Row {
    fn var(self) -> Var<Endoscope> {
        Var {
            spec: VarSpec {
                name: self.name,
                value_reference: self.vr,
                causality: self.causality,
                variability: self.variability,
                initial: self.initial,
                ty: self.ty,
                description: self.description,
                dependencies: self.deps,
            },
            access: self.access,
            fd_delta: None,
        }
    }
}

/// A read-only Real row reading the current outputs.
fn output(get: impl Fn(&StepOutputs) -> f64 + Send + Sync + 'static) -> Access<Endoscope> {
    Access::Real(Box::new(move |m| Ok(get(m.current_outputs()?))), None)
}

/// A read-write Real parameter of the configuration.
fn real_param(
    get: impl Fn(&Endoscope) -> f64 + Send + Sync + 'static,
    set: impl Fn(&mut Endoscope, f64) -> Result<(), ModelError> + Send + Sync + 'static,
) -> Access<Endoscope> {
    Access::Real(Box::new(move |m| Ok(get(m))), Some(Box::new(set)))
}

/// The six drive inputs, named and ordered as the physics core's (value references follow
/// this order).
const INPUT_NAMES: [&str; 6] = ves_physics::DriveInputs::NAMES;

/// Names of the inputs, in value-reference order.
pub fn input_names() -> [&'static str; 6] {
    INPUT_NAMES
}

/// The generic FMU's variable table: every variable's metadata and accessors, and the model
/// metadata ([`meta`]).
pub fn table() -> &'static Table<Endoscope> {
    &generic().table
}

/// The GUID (shared by modelDescription.xml and the binary).
pub fn guid() -> &'static str {
    table().guid()
}

/// modelDescription.xml.
pub fn model_description_xml() -> String {
    table()
        .model_description_xml()
        .unwrap_or_else(|e| panic!("cannot write modelDescription.xml: {e}"))
}

/// documentation/index.html: the generated variables table.
pub fn documentation_html() -> String {
    table().documentation_html("VesEndoscope FMU: model variables")
}

fn build_table(layout: &Layout) -> Vec<Var<Endoscope>> {
    use Causality as C;
    use Variability as V;
    let sc = layout.scenario();
    let u0 = initial_inputs(sc, 0.0);
    let nodes = layout.nodes;
    let states: Vec<String> = (0..layout.n_states())
        .map(|k| layout.state_name(k))
        .collect();
    let inputs: Vec<String> = INPUT_NAMES.iter().map(|s| (*s).to_owned()).collect();
    // Outputs of the velocity problem (forces, contacts, solver): all states and all inputs.
    let solve_deps =
        || -> Option<Vec<String>> { Some(states.iter().chain(inputs.iter()).cloned().collect()) };
    // Pose outputs: functions of the configuration only.
    let pose_deps = || -> Option<Vec<String>> { Some(states.clone()) };
    // Elastic energy also depends on the rest curvature set by the tip angulation.
    let elastic_deps = || -> Option<Vec<String>> {
        Some(
            states
                .iter()
                .cloned()
                .chain(["tip_angulation_ud".into(), "tip_angulation_lr".into()])
                .collect(),
        )
    };

    let mut rows: Vec<Row> = Vec::new();
    let input_desc = [
        ("m", "Commanded insertion depth (scope length beyond the anus); used in motion-driven mode (drive_mode = 1)"),
        ("rad", "Commanded roll angle of the handle; used in motion-driven mode"),
        ("N", "Thrust force on the handle along the insertion axis; used in force-driven mode (drive_mode = 2)"),
        ("N.m", "Twist torque on the handle about the insertion axis; used in force-driven mode"),
        ("rad", "Tip angulation up/down: turning angle of the distal bending section, positive towards the handle's up direction (rolls with the handle)"),
        ("rad", "Tip angulation left/right: turning angle of the distal bending section, positive to the right (towards insertion axis x up, seen from the handle)"),
    ];
    for (k, name) in INPUT_NAMES.iter().enumerate() {
        rows.push(Row {
            name: (*name).into(),
            vr: vr::INPUTS[k],
            causality: C::Input,
            variability: V::Continuous,
            initial: None,
            ty: real(Some(u0[k]), Some(input_desc[k].0)),
            description: format!(
                "{}. Start value: the default scenario at t = 0; when not set, the loaded \
                 scenario's value at the start time",
                input_desc[k].1
            ),
            deps: None,
            access: Access::Real(
                Box::new(move |m| Ok(m.inputs[k])),
                Some(Box::new(move |m, v| {
                    m.set_input(k, v);
                    Ok(())
                })),
            ),
        });
    }

    let c = &sc.contact;
    let param = |name: &str, vr: u32, var: V, ty: VarType, d: &str, access| Row {
        name: name.into(),
        vr,
        causality: C::Parameter,
        variability: var,
        initial: None,
        ty,
        description: d.into(),
        deps: None,
        access,
    };
    let scen = "; not set = the loaded scenario's value";
    rows.push(param(
        "mu_static",
        vr::MU_STATIC,
        V::Tunable,
        bounded(c.mu_static, None, Some(0.0), None),
        &format!("Static Coulomb friction coefficient of the colon wall{scen}"),
        real_param(
            |m| m.mu_static(),
            |m, v| m.set_contact_param(ContactParam::MuStatic, v),
        ),
    ));
    rows.push(param(
        "mu_kinetic",
        vr::MU_KINETIC,
        V::Tunable,
        bounded(c.mu_kinetic, None, Some(0.0), None),
        &format!("Kinetic Coulomb friction coefficient (<= mu_static){scen}"),
        real_param(
            |m| m.mu_kinetic(),
            |m, v| m.set_contact_param(ContactParam::MuKinetic, v),
        ),
    ));
    rows.push(param(
        "wall_stiffness",
        vr::WALL_STIFFNESS,
        V::Tunable,
        bounded(c.wall_stiffness, Some("N/m2"), Some(0.0), None),
        &format!(
            "Wall spring stiffness K_d per metre of scope in contact (force per unit length per \
             unit penetration){scen}"
        ),
        real_param(
            |m| m.wall_stiffness(),
            |m, v| m.set_contact_param(ContactParam::WallStiffness, v),
        ),
    ));
    rows.push(param(
        "wall_damping",
        vr::WALL_DAMPING,
        V::Tunable,
        bounded(c.wall_damping, Some("N.s/m2"), Some(0.0), None),
        &format!("Wall damping D_d per metre of scope in contact{scen}"),
        real_param(
            |m| m.wall_damping(),
            |m, v| m.set_contact_param(ContactParam::WallDamping, v),
        ),
    ));
    rows.push(param(
        "internal_step",
        vr::INTERNAL_STEP,
        V::Fixed,
        bounded(sc.internal_step, Some("s"), Some(1e-6), Some(0.1)),
        &format!(
            "Internal physics step: co-simulation splits each communication step into steps of \
             this size (the last one shortened to land on the communication point); model \
             exchange does not use it (its derivatives are the model's rates){scen}"
        ),
        real_param(
            |m| m.cfg.h(),
            |m, v| {
                m.set_internal_step(v);
                Ok(())
            },
        ),
    ));
    // The deformable colon's constants (only where the table has a colon).
    if let Some(body) = colon_start(layout).filter(|_| layout.colon_nodes > 0) {
        let start = if layout.baked.is_some() {
            "baked-in scenario's value"
        } else if default_scenario().colon.body.is_some() {
            "default scenario's value"
        } else {
            "value of the shipped example deformable_bend.toml"
        };
        let colon_rule = format!(
            "; start: the {start}; not set = the loaded scenario's value; fixed (the colon body \
             is built at initialization); setting it on a scenario whose colon is rigid (no \
             [colon.body]) is an error at initialization"
        );
        let colon_rows: [(ColonParam, u32, Option<&str>, &str); 4] = [
            (
                ColonParam::BendingStiffness,
                vr::COLON_BENDING_STIFFNESS,
                Some("N.m2"),
                "Flexural rigidity EI of the deformable colon's centreline beam (> 0; \
                 colon.body.bending_stiffness)",
            ),
            (
                ColonParam::AxialStiffness,
                vr::COLON_AXIAL_STIFFNESS,
                Some("N"),
                "Axial rigidity EA of the deformable colon's centreline beam (> 0; \
                 colon.body.axial_stiffness)",
            ),
            (
                ColonParam::TetherScale,
                vr::COLON_TETHER_SCALE,
                None,
                "Factor on the stiffness of every mesenteric tether of the deformable colon \
                 (colon.body.tethers: stiffness and stiffness_per_length; their dampings \
                 unchanged); 1 = the scenario's tethers",
            ),
            (
                ColonParam::Drag,
                vr::COLON_DRAG,
                Some("N.s/m2"),
                "Viscous drag of the surroundings per metre of deformable colon \
                 (colon.body.drag; > 0 in quasi-static mode)",
            ),
        ];
        for (p, r, unit, d) in colon_rows {
            rows.push(param(
                p.name(),
                r,
                V::Fixed,
                bounded(p.of(&body), unit, Some(0.0), None),
                &format!("{d}{colon_rule}"),
                real_param(
                    move |m| m.colon_param(p),
                    move |m, v| m.set_colon_param(p, v),
                ),
            ));
        }
    }
    rows.push(param(
        "drive_mode",
        vr::DRIVE_MODE,
        V::Fixed,
        VarType::Integer {
            start: Some(match sc.drive.mode {
                DriveMode::Motion => 1,
                DriveMode::Force => 2,
            }),
            min: Some(1),
            max: Some(2),
        },
        "Root joint drive: 1 = motion-driven (insertion_depth, roll_angle prescribed; handle \
         force/torque are outputs), 2 = force-driven (thrust_force, twist_torque prescribed); \
         not set = the loaded scenario's mode",
        Access::Integer(
            Box::new(|m| Ok(m.drive_mode_code())),
            Some(Box::new(|m, v| {
                m.set_drive_mode(v);
                Ok(())
            })),
        ),
    ));
    if layout.baked.is_none() {
        rows.push(param(
            "scenario",
            vr::SCENARIO,
            V::Fixed,
            VarType::String {
                start: Some(String::new()),
            },
            "Scenario TOML: a file name in the FMU's resources/ directory (e.g. \
         motion_insertion.toml), or an absolute path; empty = the embedded default scenario",
            Access::String(
                Box::new(|m| Ok(m.cfg.scenario_param.clone())),
                Some(Box::new(|m, v| m.set_scenario(v))),
            ),
        ));
    }
    rows.push(param(
        "live_address",
        vr::LIVE_ADDRESS,
        V::Fixed,
        VarType::String {
            start: Some(String::new()),
        },
        "Stream the simulation to a VES monitor (`ves view --live`) at HOST:PORT or \
         ws://HOST:PORT/ingest, at most 60 frames per second of wall time, without blocking or \
         changing the simulation; empty = no stream",
        Access::String(
            Box::new(|m| Ok(m.live_address().to_owned())),
            Some(Box::new(|m, v| m.set_live_address(v))),
        ),
    ));
    rows.push(param(
        "use_scenario_program",
        vr::USE_SCENARIO_PROGRAM,
        V::Fixed,
        VarType::Boolean { start: Some(false) },
        "true: the drive follows the scenario's time programs and the inputs are ignored \
         (replays `ves run`); false: the inputs drive the scope",
        Access::Boolean(
            Box::new(|m| Ok(m.cfg.use_scenario_program)),
            Some(Box::new(|m, v| {
                m.set_use_scenario_program(v);
                Ok(())
            })),
        ),
    ));
    rows.push(Row {
        name: "node_count".into(),
        vr: vr::NODE_COUNT,
        causality: C::CalculatedParameter,
        variability: V::Fixed,
        initial: Some(Initial::Calculated),
        ty: VarType::Integer {
            start: None,
            min: None,
            max: None,
        },
        description: if layout.baked.is_some() {
            format!("Number of scope nodes of the baked-in scenario ({nodes})")
        } else {
            format!(
                "Number of scope nodes of the loaded scenario (segments + 1, at most {nodes}); \
                 per-node variables beyond it read 0"
            )
        },
        deps: None,
        access: Access::Integer(Box::new(|m| Ok(m.nodes() as i32)), None),
    });
    let colon_nodes = layout.colon_nodes;
    if colon_nodes > 0 {
        rows.push(Row {
            name: "colon_node_count".into(),
            vr: vr::COLON_NODE_COUNT,
            causality: C::CalculatedParameter,
            variability: V::Fixed,
            initial: Some(Initial::Calculated),
            ty: VarType::Integer {
                start: None,
                min: None,
                max: None,
            },
            description: if layout.baked.is_some() {
                format!("Number of deformable colon nodes of the baked-in scenario ({colon_nodes})")
            } else {
                format!(
                    "Number of deformable colon nodes of the loaded scenario (colon.body.elements \
                     + 1, at most {colon_nodes}; 0 = a rigid colon); colon_node_position beyond \
                     it reads 0"
                )
            },
            deps: None,
            access: Access::Integer(Box::new(|m| Ok(m.colon_nodes() as i32)), None),
        });
    }

    let out = |name: &str,
               vr: u32,
               unit: Option<&str>,
               d: &str,
               deps: Option<Vec<String>>,
               access: Access<Endoscope>| Row {
        name: name.into(),
        vr,
        causality: C::Output,
        variability: V::Continuous,
        initial: None,
        ty: real(None, unit),
        description: d.into(),
        deps,
        access,
    };
    rows.push(out(
        "handle_force",
        vr::HANDLE_FORCE,
        Some("N"),
        "Axial force the hand applies to the handle (positive = pushing in)",
        solve_deps(),
        output(|o| o.handle_force),
    ));
    rows.push(out(
        "handle_torque",
        vr::HANDLE_TORQUE,
        Some("N.m"),
        "Torque the hand applies about the insertion axis",
        solve_deps(),
        output(|o| o.handle_torque),
    ));
    rows.push(out(
        "insertion_depth_actual",
        vr::INSERTION_DEPTH_ACTUAL,
        Some("m"),
        "Actual insertion depth (scope length beyond the anus)",
        pose_deps(),
        output(|o| o.insertion_depth),
    ));
    rows.push(out(
        "roll_angle_actual",
        vr::ROLL_ANGLE_ACTUAL,
        Some("rad"),
        "Actual roll angle of the handle",
        pose_deps(),
        output(|o| o.roll_angle),
    ));
    for i in 0..3 {
        rows.push(out(
            &format!("tip_position[{}]", i + 1),
            vr::TIP_POSITION + i as u32,
            Some("m"),
            &format!(
                "Tip position, component {} (world frame)",
                ["x", "y", "z"][i]
            ),
            pose_deps(),
            output(move |o| o.tip_position[i]),
        ));
    }
    for i in 0..3 {
        rows.push(out(
            &format!("tip_direction[{}]", i + 1),
            vr::TIP_DIRECTION + i as u32,
            None,
            &format!(
                "Unit tangent of the tip segment, component {}",
                ["x", "y", "z"][i]
            ),
            pose_deps(),
            output(move |o| o.tip_direction[i]),
        ));
    }
    rows.push(out(
        "max_contact_force",
        vr::MAX_CONTACT_FORCE,
        Some("N"),
        "Largest wall contact force magnitude",
        solve_deps(),
        output(|o| o.max_contact_force),
    ));
    let count = |name: &str, vr: u32, max: Option<i32>, d: &str, get: DiscreteOutput| Row {
        name: name.into(),
        vr,
        causality: C::Output,
        variability: V::Discrete,
        initial: None,
        ty: VarType::integer(None, Some(0), max),
        description: d.into(),
        deps: solve_deps(),
        access: Access::Integer(Box::new(move |m| m.discrete_value(get)), None),
    };
    rows.push(count(
        "contact_count",
        vr::CONTACT_COUNT,
        None,
        "Number of loaded wall contacts inside the body",
        DiscreteOutput::ContactCount,
    ));
    rows.push(count(
        "solver_iterations",
        vr::SOLVER_ITERATIONS,
        None,
        "Interior-point iterations of the last step / evaluation (summed over retries and \
         passes)",
        DiscreteOutput::SolverIterations,
    ));
    rows.push(count(
        "solver_status",
        vr::SOLVER_STATUS,
        Some(2),
        "Status of the last conic solve: 0 = not run yet, 1 = solved, 2 = almost solved \
         (reduced accuracy, accepted)",
        DiscreteOutput::SolverStatus,
    ));
    rows.push(count(
        "halved_retries",
        vr::HALVED_RETRIES,
        None,
        "Steps redone as two halves after a failed conic solve, since the start \
         (co-simulation; model exchange takes no internal steps)",
        DiscreteOutput::HalvedRetries,
    ));
    rows.push(count(
        "energy_retries",
        vr::ENERGY_RETRIES,
        None,
        "Steps redone as two halves by the energy guard (the step gained energy, or released \
         more than its quadratic model accounts for), since the start (co-simulation)",
        DiscreteOutput::EnergyRetries,
    ));
    rows.push(count(
        "energy_gain_steps",
        vr::ENERGY_GAIN_STEPS,
        None,
        "Steps accepted at the last halving level although they gained energy, since the \
         start (co-simulation); nonzero means the internal step is too coarse for the run",
        DiscreteOutput::EnergyGainSteps,
    ));
    if colon_nodes > 0 {
        rows.push(Row {
            name: "colon_relayouts".into(),
            vr: vr::COLON_RELAYOUTS,
            causality: C::Output,
            variability: V::Discrete,
            initial: None,
            ty: VarType::integer(None, Some(0), None),
            description: "Rebuilds of the contact program's sparsity pattern since the start: the \
                          deformable colon's contact windows followed the scope along the colon \
                          (co-simulation; 0 for a rigid colon)"
                .into(),
            deps: solve_deps(),
            access: Access::Integer(Box::new(|m| m.colon_relayouts()), None),
        });
    }
    let wrench = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"];
    for (i, w) in wrench.iter().enumerate() {
        rows.push(out(
            &format!("handle_wrench[{}]", i + 1),
            vr::HANDLE_WRENCH + i as u32,
            Some(if i < 3 { "N" } else { "N.m" }),
            &format!("Full 6-axis wrench the hand applies to the handle: {w} (world frame)"),
            solve_deps(),
            output(move |o| o.handle_wrench[i]),
        ));
    }
    for i in 0..3 {
        rows.push(out(
            &format!("colon_force[{}]", i + 1),
            vr::COLON_FORCE + i as u32,
            Some("N"),
            &format!(
                "Total reactive force of the scope on the colon, component {}",
                ["x", "y", "z"][i]
            ),
            solve_deps(),
            output(move |o| o.colon_force[i]),
        ));
    }
    rows.push(out(
        "colon_axial_force",
        vr::COLON_AXIAL_FORCE,
        Some("N"),
        "Colon reactive force along the insertion axis (positive = resisting insertion)",
        solve_deps(),
        output(|o| o.colon_axial_force),
    ));
    rows.push(out(
        "max_penetration",
        vr::MAX_PENETRATION,
        Some("m"),
        "Largest wall penetration depth",
        pose_deps(),
        output(|o| o.max_penetration),
    ));
    rows.push(out(
        "elastic_energy",
        vr::ELASTIC_ENERGY,
        Some("J"),
        "Elastic energy of the scope (axial, bending, twist)",
        elastic_deps(),
        output(|o| o.elastic_energy),
    ));
    rows.push(out(
        "wall_energy",
        vr::WALL_ENERGY,
        Some("J"),
        "Elastic energy stored in the wall springs",
        pose_deps(),
        output(|o| o.wall_energy),
    ));
    rows.push(out(
        "dissipated_power",
        vr::DISSIPATED_POWER,
        Some("W"),
        "Power dissipated by viscosity, friction and wall damping",
        solve_deps(),
        output(|o| o.dissipated_power),
    ));
    rows.push(out(
        "input_power",
        vr::INPUT_POWER,
        Some("W"),
        "Mechanical power delivered through the handle",
        solve_deps(),
        output(|o| o.input_power),
    ));
    for (k, f) in METRIC_FIELDS.iter().enumerate() {
        let d = format!("Trainee metric: {}", f.description);
        if f.integer {
            rows.push(count(
                f.name,
                vr::METRICS_INTEGER + k as u32,
                None,
                &d,
                DiscreteOutput::Metric(k),
            ));
        } else {
            rows.push(out(
                f.name,
                vr::METRICS_REAL + k as u32,
                f.unit,
                &d,
                solve_deps(),
                output(move |o| o.metrics.value(k)),
            ));
        }
    }
    if colon_nodes > 0 {
        rows.push(out(
            "max_tether_stretch",
            vr::MAX_TETHER_STRETCH,
            Some("m"),
            "Deformable colon: largest displacement of a tethered colon node from its rest \
             position (the mesentery's stretch; 0 for a rigid colon)",
            solve_deps(),
            output(|o| o.max_tether_stretch),
        ));
        rows.push(out(
            "colon_elastic_energy",
            vr::COLON_ELASTIC_ENERGY,
            Some("J"),
            "Deformable colon: elastic energy of the colon body (axial, bending, tethers; 0 for \
             a rigid colon)",
            solve_deps(),
            output(|o| o.colon_elastic_energy),
        ));
    }
    for i in 0..nodes {
        rows.push(out(
            &format!("contact_force[{}]", i + 1),
            vr::CONTACT_FORCE + i as u32,
            Some("N"),
            &format!(
                "Wall contact force magnitude on scope node {} (1 = handle{})",
                i + 1,
                if layout.baked.is_some() {
                    ""
                } else {
                    "; 0 beyond the scenario's node count"
                }
            ),
            solve_deps(),
            output(move |o| o.node_contact_force.get(i).map_or(0.0, |f| f.norm())),
        ));
    }

    for k in 0..3 * colon_nodes {
        let (i, c) = (k / 3, k % 3);
        rows.push(out(
            &format!("colon_node_position[{},{}]", i + 1, c + 1),
            vr::COLON_NODE_POSITION + k as u32,
            Some("m"),
            &format!(
                "Position of deformable colon node {} (1 = at the anus), component {}{}",
                i + 1,
                ["x", "y", "z"][c],
                if layout.baked.is_some() {
                    ""
                } else {
                    "; 0 for a rigid colon and beyond the scenario's colon node count"
                }
            ),
            solve_deps(),
            output(move |o| o.colon_nodes.get(i).map_or(0.0, |p| p[c])),
        ));
    }

    for (k, name) in states.iter().enumerate() {
        let pad = if layout.baked.is_some() {
            ""
        } else {
            "; 0 beyond the scenario's node count"
        };
        let (unit, nominal, desc) = if k < 3 * nodes {
            (
                "m",
                NOMINAL_POSITION,
                format!(
                    "Position of scope node {} (1 = handle), component {} (continuous state{pad})",
                    k / 3 + 1,
                    ["x", "y", "z"][k % 3]
                ),
            )
        } else {
            (
                "rad",
                NOMINAL_ROLL,
                format!(
                    "Roll angle of scope segment {} (continuous state{})",
                    k - 3 * nodes + 1,
                    if layout.baked.is_some() {
                        ""
                    } else {
                        "; 0 beyond the scenario's segment count"
                    }
                ),
            )
        };
        rows.push(Row {
            name: name.clone(),
            vr: vr::STATES + k as u32,
            causality: C::Local,
            variability: V::Continuous,
            initial: Some(Initial::Calculated),
            ty: VarType::Real {
                start: None,
                unit: Some(unit.into()),
                min: None,
                max: None,
                nominal: Some(nominal),
                derivative_of: None,
            },
            description: desc,
            deps: None,
            access: Access::Real(Box::new(move |m| m.state_value(k)), None),
        });
    }
    for (k, name) in states.iter().enumerate() {
        let unit = if k < 3 * nodes { "m/s" } else { "rad/s" };
        rows.push(Row {
            name: format!("der({name})"),
            vr: vr::DERIVATIVES + k as u32,
            causality: C::Local,
            variability: V::Continuous,
            initial: Some(Initial::Calculated),
            ty: VarType::Real {
                start: None,
                unit: Some(unit.into()),
                min: None,
                max: None,
                nominal: None,
                derivative_of: Some(vr::STATES + k as u32),
            },
            description: if layout.baked.is_some() {
                "Rate from the quasi-static velocity problem (limit of a vanishing step)".into()
            } else {
                "Rate from the quasi-static velocity problem (limit of a vanishing step; 0 for \
                 padded states)"
                    .into()
            },
            deps: solve_deps(),
            access: Access::Real(Box::new(move |m| m.derivative_value(k)), None),
        });
    }
    let mut vars: Vec<Var<Endoscope>> = rows.into_iter().map(Row::var).collect();
    for v in &mut vars {
        if let Some(k) = INPUT_NAMES.iter().position(|n| *n == v.spec.name) {
            v.fd_delta = Some(FD_DELTA[k]);
        }
    }
    vars
}

/// Model-level metadata (units, capabilities, log categories, default experiment) of a
/// layout: the generic FMU's default experiment is [`DEFAULT_START`]…[`DEFAULT_STOP`] at
/// [`DEFAULT_STEP`]; a scenario-exact FMU's is its scenario's duration at its internal step.
pub fn meta(layout: &Layout) -> FmuMeta {
    let description = match &layout.baked {
        None => "VES virtual endoscope: a flexible endoscope inserted into a colon with \
                 frictional wall contact (Ikuta et al.), quasi-static conic-program physics"
            .to_owned(),
        Some(s) => format!(
            "VES virtual endoscope, scenario-exact: \"{}\" baked in ({} nodes)",
            s.name, layout.nodes
        ),
    };
    let mut m = ves_meta(
        MODEL_IDENTIFIER,
        &description,
        env!("CARGO_PKG_NAME"),
        env!("CARGO_PKG_VERSION"),
    );
    m.model_exchange = Some(ModelExchangeCaps {
        provides_directional_derivative: true,
        ..ModelExchangeCaps::default()
    });
    m.co_simulation = Some(CoSimulationCaps {
        can_handle_variable_communication_step_size: true,
        provides_directional_derivative: true,
        ..CoSimulationCaps::default()
    });
    m.unit_definitions = units(&[
        "J", "N", "N.m", "N.m2", "N.s/m", "N.s/m2", "N/m", "N/m2", "W", "m", "m/s", "rad", "rad/s",
        "s",
    ]);
    m.default_experiment = Some(match &layout.baked {
        None => DefaultExperiment {
            start_time: Some(DEFAULT_START),
            stop_time: Some(DEFAULT_STOP),
            tolerance: Some(DEFAULT_TOLERANCE),
            step_size: Some(DEFAULT_STEP),
        },
        Some(s) => DefaultExperiment {
            start_time: Some(0.0),
            stop_time: Some(s.duration),
            tolerance: Some(DEFAULT_TOLERANCE),
            step_size: Some(s.internal_step),
        },
    });
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_derivative_per_state() {
        assert_eq!(
            table().description().model_structure.derivatives.len(),
            N_STATES
        );
        assert_eq!(table().n_states(), N_STATES);
    }

    #[test]
    fn table_is_valid_and_xml_round_trips() {
        let md = table().description();
        let xml = model_description_xml();
        assert_eq!(
            &ves_modeldescription::ModelDescription::from_xml_str(&xml).unwrap(),
            md
        );
        assert_eq!(md.compute_guid().unwrap(), guid());
    }

    #[test]
    fn contract_names_exist() {
        let names: Vec<&str> = table().specs().iter().map(|v| v.name.as_str()).collect();
        for n in [
            "insertion_depth",
            "roll_angle",
            "thrust_force",
            "twist_torque",
            "tip_angulation_ud",
            "tip_angulation_lr",
            "drive_mode",
            "scenario",
            "mu_static",
            "mu_kinetic",
            "wall_stiffness",
            "wall_damping",
            "internal_step",
            "handle_force",
            "handle_torque",
            "insertion_depth_actual",
            "roll_angle_actual",
            "tip_position[3]",
            "tip_direction[1]",
            "contact_count",
            "max_contact_force",
            "contact_force[1]",
            "contact_force[128]",
            "solver_iterations",
            "tip_arc",
            "advance_ratio",
            "loop_state",
            "loop_count",
            "wall_warning_count",
            "perforation_risk_count",
            "paradoxical_count",
            "pain_index",
            "colon_bending_stiffness",
            "colon_axial_stiffness",
            "colon_tether_scale",
            "colon_drag",
            "colon_node_count",
            "colon_relayouts",
            "max_tether_stretch",
            "colon_elastic_energy",
            "colon_node_position[1,1]",
            "colon_node_position[128,3]",
        ] {
            assert!(names.contains(&n), "{n} missing");
        }
        assert!(!names.contains(&"colon_node_position[129,1]"));
        assert!(!names.contains(&"contact_force[129]"));
    }

    #[test]
    fn scenario_exact_layout_has_no_padding() {
        let text = ves_physics::scenario::FIG12_SCENARIO_TOML;
        let v = baked(text).unwrap();
        let nodes = default_scenario().scope.segments + 1;
        assert_eq!(v.layout.nodes, nodes);
        assert_eq!(v.table.n_states(), 4 * nodes - 1);
        let names: Vec<&str> = v.table.specs().iter().map(|s| s.name.as_str()).collect();
        assert!(names.contains(&format!("contact_force[{nodes}]").as_str()));
        assert!(!names.contains(&format!("contact_force[{}]", nodes + 1).as_str()));
        assert!(!names.contains(&"scenario"));
        assert_ne!(v.table.guid(), guid());
        assert!(std::ptr::eq(v, baked(text).unwrap()), "cached per text");
        // A rigid colon: no colon rows at all.
        assert!(!names.iter().any(|n| n.starts_with("colon_node")
            || n.contains("tether")
            || *n == "colon_relayouts"));
    }

    #[test]
    fn scenario_exact_layout_declares_exactly_its_colon_nodes() {
        let text = crate::package::example_scenario(crate::package::DEFORMABLE_EXAMPLE).unwrap();
        let v = baked(text).unwrap();
        let m = Scenario::from_toml_str(text)
            .unwrap()
            .colon
            .body
            .unwrap()
            .elements
            + 1;
        assert_eq!(v.layout.colon_nodes, m);
        let names: Vec<&str> = v.table.specs().iter().map(|s| s.name.as_str()).collect();
        assert!(names.contains(&format!("colon_node_position[{m},3]").as_str()));
        assert!(!names.contains(&format!("colon_node_position[{},1]", m + 1).as_str()));
        for n in [
            "colon_drag",
            "colon_tether_scale",
            "max_tether_stretch",
            "colon_relayouts",
        ] {
            assert!(names.contains(&n), "{n} missing");
        }
    }

    #[test]
    fn default_inputs_follow_the_default_scenario() {
        let u = default_inputs();
        assert_eq!(u[0], default_scenario().drive.initial_depth);
        assert_eq!(u[2], default_scenario().drive.thrust.eval(0.0));
    }
}
