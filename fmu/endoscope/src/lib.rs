//! # ves-endoscope-fmu: the `VesEndoscope` FMI 2.0 FMU
//!
//! The VES physics core ([`ves_physics`]) exported as one FMU implementing both **Co-Simulation**
//! and **Model Exchange** through the generic export layer ([`ves_fmi_export`]). The crate is a
//! `cdylib` (the FMU binary) and an `rlib` (the [`package`] builder, the variable table and the
//! model, used by the CLI and the tests).
//!
//! ## Variables
//! One table ([`vars::table`], a [`ves_fmi_export::Table`]: every row is a variable's metadata
//! and its getter/setter) drives get/set (in the export layer), `modelDescription.xml`,
//! `documentation/index.html`, the GUID, the ME state layout and nominals, and the
//! finite-difference directional derivatives. The contract:
//!
//! * inputs `insertion_depth` (m), `roll_angle` (rad) (motion-driven), `thrust_force` (N),
//!   `twist_torque` (N.m) (force-driven), `tip_angulation_ud`, `tip_angulation_lr` (rad). Start
//!   values: the default scenario's programs at t = 0. Inputs never set by the importer take
//!   the *loaded* scenario's values at the start time when the simulation is built.
//! * parameters `drive_mode` (Integer, 1 = motion, 2 = force), `scenario` (String: a file in the
//!   FMU's `resources/`, or an absolute path; empty = embedded default), `mu_static`,
//!   `mu_kinetic`, `wall_stiffness` (N/m2, per metre of scope), `wall_damping` (N.s/m2) (tunable), `internal_step` (s),
//!   `use_scenario_program` (Boolean: replay the scenario's programs, ignore the inputs).
//!   Start values are the default scenario's. A parameter the importer **sets** overrides the
//!   loaded scenario; one it does not set keeps the scenario's value (so `scenario =
//!   "motion_insertion.toml"` alone gives that file's drive mode and contact law).
//! * outputs `handle_force`, `handle_torque`, `insertion_depth_actual`, `roll_angle_actual`,
//!   `tip_position[1..3]`, `tip_direction[1..3]`, `max_contact_force`,
//!   `contact_force[1..128]`, plus `handle_wrench[1..6]`, `colon_force[1..3]`,
//!   `colon_axial_force`, energies and powers (Real); the counts and codes are **Integer**
//!   discrete outputs: `contact_count` (loaded wall contacts), `solver_iterations`,
//!   `solver_status` (0 = not run yet, 1 = solved, 2 = almost solved). In co-simulation they
//!   are those of the last internal step; in model exchange they change only at events:
//!   `fmi2NewDiscreteStates` latches them, and `fmi2CompletedIntegratorStep` asks for a step
//!   event when the contact count at the accepted state differs from the latched one.
//! * trainee-metric outputs (the simulation's tracker, `ves_physics::metrics`, the same
//!   numbers as the `metrics` CSV group and the `ves run` summary): Reals `tip_arc`,
//!   `arc_reached`, `time_to_cecum` (−1 until reached), `advance_ratio`, `loop_excess`,
//!   `extra_turning`, `writhe`, `loop_time_fraction`, `peak_push`, `peak_pull`, `mean_force`,
//!   `peak_torque`, `push_over_fraction`, `wall_patch_force`, `wall_patch_peak`, `pain_index`,
//!   `mesentery_force`, `pain_time`; Integers `advancing`, `loop_state` (0 none, 1 N, 2 alpha),
//!   `loop_count`, `paradoxical_count`, `wall_warning_count`, `perforation_risk_count`,
//!   `pain_episode_count` (in model exchange latched at events; a change at a completed
//!   integrator step asks for a step event). They are restored with the FMU state.
//! * calculated parameter `node_count`.
//! * parameter `live_address` (String, empty = off): streams the instance to the VES monitor
//!   (`ves view --live`) at that address ([`live`]); I/O beside the model, not in its state.
//! * the deformable colon (`[colon.body]`; co-simulation only, model exchange refuses it):
//!   fixed parameters `colon_bending_stiffness` (N.m2), `colon_axial_stiffness` (N),
//!   `colon_tether_scale` (factor on every tether's stiffness), `colon_drag` (N.s/m2), which
//!   override the loaded scenario's colon body and are an error at initialization (naming
//!   them) on a scenario whose colon is rigid; outputs `colon_node_position[i,1..3]` (m;
//!   [`vars::MAX_COLON_NODES`] = 128 colon nodes in the generic table, padding and a rigid
//!   colon read 0), `max_tether_stretch` (m), `colon_elastic_energy` (J), the Integer
//!   `colon_relayouts` (rebuilds of the contact program's sparsity pattern since the start,
//!   restored with the FMU state) and the calculated parameter `colon_node_count`. A
//!   scenario-exact FMU declares exactly its colon nodes, and none of these for a rigid colon.
//!
//! **Generic and scenario-exact FMUs.** The scope discretization comes from the scenario, but
//! FMI needs a fixed variable set: the generic table provides for [`vars::MAX_NODES`] = 128
//! nodes (127 segments). `contact_force[i]` beyond the scenario's node count reads 0. The ME
//! state vector has [`vars::N_STATES`] = 511 entries, `node_position[i,1..3]` (i = 1..128)
//! then `segment_roll[j]` (j = 1..127); entries beyond the scenario's nodes/segments are
//! padding: they read 0, setting them has no effect and their derivatives are 0. A scenario
//! with more than 127 segments is refused with `fmi2Error`. `ves fmu build --scenario FILE`
//! writes a **scenario-exact** FMU instead ([`package::build_scenario_fmu`]): the same binary
//! with the scenario baked into `resources/baked_scenario.toml`, read at `fmi2Instantiate`
//! ([`vars::for_resources`]); its table has exactly the scenario's nodes (4·nodes − 1 states,
//! 23 for the default's 6 nodes), its start values and duration, and no `scenario`
//! parameter.
//!
//! ## Co-Simulation
//! A communication step is split into internal steps of `internal_step` on the grid
//! `t_start + k·h` (the last one shortened to land exactly on the communication point; a
//! communication point within 1e-9·h of a grid point is that grid point), so communication
//! points on the grid reproduce `ves run` exactly. Inputs are held over the communication
//! step. A [`ves_physics::StepError`] (solver failure after the core's halved retries) ends
//! the step with `fmi2Discard`, the state at the last successful internal step and
//! `fmi2GetRealStatus(fmi2LastSuccessfulTime)` reporting its time. Outputs at a communication
//! point are those of the last internal step; at the start time (no step yet) the force
//! outputs are those of the velocity problem of a first internal step from the initial state
//! (`ves run` writes zero forces in its first row; ME reports the rates there).
//!
//! ## Model Exchange
//! States are the node positions and segment rolls; derivatives are the model's own rates
//! (the quasi-static velocity problem in the limit of a vanishing step, solved at the state:
//! [`ves_physics::Simulation::rates`]). Evaluations are
//! cached: setting states that differ only in padding, or re-reading, costs nothing.
//! `fmi2CompletedIntegratorStep` accepts the friction stick/slip state and the contact
//! memory (the stick–slip law's slip speed and normal force, the Lankarani–Nikravesh approach
//! speed) of the accepted point. Nominals (declared in the table, returned by `fmi2GetNominalsOfContinuousStates`):
//! 0.1 m for positions, 1 rad for rolls. No event indicators; a change of the contact count
//! is a step event (see Variables). Only quasi-static scenarios are accepted in ME (the
//! dynamic model has velocity states).
//!
//! **Which integrators and steps work.** The derivatives are the model's own rates at the
//! current state ([`ves_physics::Simulation::rates`]: the quasi-static velocity problem in
//! the limit of a vanishing step; `internal_step` plays no part). In motion mode the handle
//! follows the `insertion_depth`/`roll_angle` targets as a servo of time constant
//! `[drive] servo_time_constant` (default 1 ms), with the scenario program's own rate fed
//! forward when `use_scenario_program` is set. The rates are stiff: the spectral radius ρ of
//! their Jacobian is the scope's axial relaxation rate EA/c_EA (~1e4 1/s in the shipped
//! scenarios), see [`me_guard`]:
//! * implicit / stiff integrators (CVode BDF, as fmpy uses it): any step their error control
//!   chooses; at rtol 1e-6 the handle force equals co-simulation at internal_step 0.1 ms
//!   within 0.3 % of its peak (tests/python/test_me_integrators.py); the default
//!   experiment's tolerance is 1e-6 for that reason (see [`vars::DEFAULT_TOLERANCE`]);
//! * fixed-step explicit Euler: steps below 2/ρ (2e-4 s on `motion_insertion.toml`); a
//!   larger step is refused at its first `fmi2CompletedIntegratorStep` with `fmi2Discard`
//!   and a message naming the largest stable step ([`me_guard::StepGuard`], ρ by power
//!   iteration at the state), before any diverged state is used;
//! * other explicit methods: steps below about 2/ρ (Heun) to 2.8/ρ (RK4); they are not
//!   identified, but a state outside the physically possible set (non-finite, depth beyond
//!   the scope, a node more than 5 cm (or 4 lumen radii) beyond the wall, a segment stretched
//!   threefold) is refused by `fmi2SetContinuousStates` with `fmi2Discard` naming the cause and
//!   the largest stable step ([`me_guard::check_state`]), and a state the contact problem
//!   cannot be solved for is `fmi2Discard` from the evaluation, never OK with garbage.
//!
//! Scenarios whose rates are undefined are refused at the first evaluation with a message
//! naming the field ([`ves_physics::Scenario::rates_defined`]: the dynamic model, a wall or
//! cap law without damping). The `DefaultExperiment` step size is the internal step (5 ms):
//! co-simulation's communication step and model exchange's output interval (FMI 2.0 has one
//! default experiment; a fixed-step explicit ME importer needs the step above instead).
//!
//! ## FMU state
//! `fmi2GetFMUstate`/`SetFMUstate` snapshot [`model::Snapshot`]: parameters, loaded scenario,
//! inputs, physics [`ves_physics::State`], current outputs and the step grid position.
//! Serialized form (inside the export layer's `VESF` header with the GUID): magic `VESE`,
//! format version [`model::STATE_VERSION`], payload length, then the model identifier and
//! the JSON of the snapshot (`serde_json` with `float_roundtrip`, so values restore bit for
//! bit). A wrong magic, version, length or model is refused with a message saying which.
//!
//! ## Directional derivatives
//! With respect to the six inputs (and, in ME, the states), of every output and (ME) state
//! derivative, by the export layer's central finite differences along the seed
//! ([`ves_fmi_export::fd`]) with the per-input [`vars::FD_DELTA`] as the table's
//! finite-difference steps (1 µm, 10 µrad, 0.1 mN, 1 µN·m, 10 µrad, 10 µrad; small, because
//! with sticking wall contacts the step response is linear only over micrometres); the model
//! supplies only the evaluation ([`FmuModel::evaluate_perturbed`](ves_fmi_export::FmuModel)):
//! * CS: `y` = outputs of the next internal step taken from the current state
//!   ([`ves_physics::Simulation::probe`], side-effect free) — the local haptic stiffness
//!   ∂handle_force/∂insertion_depth, ∂handle_torque/∂roll_angle and cross terms, equal to a
//!   finite difference of `fmi2DoStep(t, internal_step)` at perturbed inputs;
//! * ME: `y` = outputs/derivatives of the rates at the current state.
//!
//! Zero exactly where the declared `dependencies` say so (the layer reads them from the
//! table): outputs of the velocity problem (forces, torques, wrench, contact forces, powers)
//! and state derivatives depend on all states and all inputs; pose outputs
//! (`insertion_depth_actual`, `roll_angle_actual`, `tip_*`, `max_penetration`,
//! `wall_energy`) on the states only and report 0; `elastic_energy` on the states and the
//! angulation inputs. With `use_scenario_program` the inputs are ignored and all derivatives
//! with respect to them are 0.
//!
//! ## Packaging
//! [`package::PACKAGE`] (an [`ves_fmi_export::package::FmuPackage`]) builds the binary and
//! writes the `.fmu` (deterministic zip); [`package::build_scenario_fmu`] the scenario-exact
//! one; `ves fmu build [--scenario FILE]` runs them.
#![deny(unsafe_code)]

pub mod live;
pub mod me_guard;
pub mod model;
pub mod package;
pub mod vars;

pub use model::Endoscope;

ves_fmi_export::export_fmi2!(Endoscope);
// The FMI 3.0 API on the same instances and table (`ves fmu build --fmi 3`).
ves_fmi_export::export_fmi3!(Endoscope);
