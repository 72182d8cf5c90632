//! # ves-physics — the endoscope–colon contact model of VES
//!
//! Pure physics core (no FFI, no file I/O) of the virtual endoscope simulator. It follows
//! the VES paper (Ikuta et al., section 5, eqs. 3–11) in 3D, with the frictional contact of
//! every step posed as one small convex conic program solved by [Clarabel].
//!
//! ```text
//!  Scenario (TOML) ──► Simulation::new ──► step(h, DriveInputs) ──► StepOutputs
//!
//!  data      sim.rs        Simulation: scenario, ScopeModel, Tube, State; Workspace apart
//!  scope/    mod.rs        discretization (graded segments, per-joint stiffness, masses)
//!            chain.rs      chain mechanics: frames, elastic forces f, step matrix H, energies
//!  anatomy/                patient centrelines with radius: CSV, JSON, VTK .vtp (bytes in)
//!  colon.rs                the tube: guide + centreline + radius, nearest-point search
//!  colon_body.rs           the deformable, anchored colon: beam elements, anchors, tethers
//!  contact/  law.rs        the contact law (wall stiffness, damping, friction): one home
//!            slots.rs      contact slots and their geometry at the start of a step
//!  drive.rs                the hand: pin, prescribed motion or applied thrust, reaction
//!  conic/    layout.rs     the fixed sparsity layout of the step's conic program
//!            assemble.rs   P, q, A, b and the scaling from f, H, slots and drive targets
//!            solve.rs      the Clarabel call: program in, Solution (v, γ, status) out
//!  step.rs                 the step: solve, read back, integrate; halving and energy guard
//!  metrics.rs              trainee metrics, live: advance ratio, loops, force envelope
//!  runner.rs, schedule.rs  scripted runs; drive schedules over time
//! ```
//!
//! ## Model
//! **Endoscope.** A chain of N segments between nodes x₀ (handle) … x_N (tip), with one roll
//! angle θ_j per segment (measured from a frame parallel-transported along the chain, so the
//! discrete twist is θ_j − θ_{j−1}). Generalized coordinates are *node* coordinates
//! (maximal coordinates) so the stiffness stays banded and the contact Jacobian sparse.
//! The elastic energy is
//!
//! ```text
//!  E = Σ_j ½ (EA/ℓ_j)(|e_j| − ℓ_j)²                         axial
//!    + Σ_i ½ (EI_i/l̄_i) |κb_i − κ̄_i|²,  κb_i = 2 e_{i−1}×e_i /(|e_{i−1}||e_i| + e_{i−1}·e_i)
//!    + Σ_i ½ (GJ/l̄_i)(θ_i − θ_{i−1})²                        twist
//! ```
//!
//! where |κb| = 2 tan(φ/2) for the turning angle φ at the joint, joint 0 is the handle clamp
//! (a ghost segment along the insertion axis, l̄₀ = ℓ₀/2), and κ̄_i is the rest curvature of
//! the distal bending section set by the two tip-angulation inputs (up/down about the
//! material axis m₂, left/right about −m₁). Segment lengths may grow from tip to root
//! (geometric grading), as the paper prescribes. Gravity acts on lumped node masses (the
//! G(q) term); viscous terms are the drag per unit length along the whole scope and the
//! joints' bending, twist and axial viscosities (the paper's D q̇).
//!
//! **Quasi-static mode** (the paper's eq. 7): inertia and Coriolis terms dropped, viscous
//! term kept, so D v = f(x) + Jᵀλ. **Dynamic mode** adds lumped masses and roll inertia
//! (eq. 3 with M diagonal; the Coriolis term of a node chain vanishes).
//!
//! **Drive.** The whole scope is simulated; the part outside the body lies in a straight,
//! frictionless guide (the backward extension of the colon's initial tangent), so length
//! enters the colon continuously, with no popping or energy injection. The handle node is
//! pinned laterally; its axial position and roll are prescribed (*motion-driven*: handle
//! force and torque are the outputs) or its thrust force and twist torque are prescribed
//! (*force-driven*: insertion depth and roll are the outputs). What the hand feels is the
//! physical reaction of the scope: no damper of the root joint is part of it. In force mode
//! the hand is a force source with an admittance (`drive.hand_damping`: it applies
//! thrust − c_h v), a property of the hand model, and the handle force is what it applies.
//!
//! **Colon.** A tube around a centreline (eq. 5) with radius R = φ(s) (eq. 6), closed by a
//! flat cap (the cecum). Contact judgement (eqs. 8–9): for every node and every segment
//! midpoint, the distance l_i to the nearest centreline point (local, warm-started search) is
//! compared with R − r (a midpoint's reaction goes to its segment's ends by the lever ratio,
//! so no segment hides its middle in the wall); the tip's end face meets the cap. The wall is
//! a spring–damper **per metre of scope**, K_d [N/m²], D_d [N·s/m²]: each sample point carries
//! its tributary length, so results do not change with the segment count
//! ([`contact::law`]). Friction is Coulomb with a static coefficient μ_s governing stick and
//! a kinetic μ_d for the sliding force (eqs. 10–11): a contact that slid in the previous step
//! uses μ_d, otherwise μ_s. In contact: the scope with the tube (guide, colon wall, cap); not
//! in contact: the scope with itself. The scenario may choose the second source document's
//! laws instead: Hertz, Kelvin–Voigt, Lankarani–Nikravesh or the force field for the wall,
//! the continuous stick–slip law for friction ([`contact::law`]).
//!
//! **Deformable colon** (`[colon.body]`, [`colon_body`]): the centreline becomes a second body
//! of the same step — beam elements (EA, EI, mass, drag, viscosities) with anchored nodes and
//! mesenteric tethers toward the rest shape; the tube's radius rides on the material arc
//! length. Each contact's wall point moves with its colon element's two nodes by the lever
//! ratios (a corner region between elements projects to the node), the reaction acts equally
//! and oppositely on them, and the colon's velocities join the scope's in the one conic
//! program: friction stays a cone and the step one Clarabel call. `planar = true` holds every
//! node of both bodies in the x–y plane.
//!
//! ## The conic program of one step (step h)
//! ```text
//!  minimize    ½ vᵀ H v + qᵀ v + Σ_i ½ γ_iᵀ R_i γ_i
//!  subject to  S_i (J_i v + R_i γ_i − v̂_i) ∈ SOC(3)     S_i = diag(1, μ_i, μ_i)
//!              G v = g                                 handle constraints (zero cone)
//!
//!  H = M + h D + h² K      (M = 0 in quasi-static mode; K the Gauss–Newton elastic stiffness
//!                           plus the wall's curvature stiffness of each penetrating contact)
//!  q = −(M v⁻ + h f(x⁻))
//!  R_n = 1 / (h K_i (h + τ_d)),  K_i = K_d ℓ_i, τ_d = D_d / K_d;   R_t = σ · J diag(H)⁻¹ Jᵀ
//!  v̂_i = (−φ_i / (h + τ_d) − μ‖u_t‖, 0, 0),  φ_i the signed gap (Acary–Cadoux shift)
//!  (a nonlinear wall law: R_n = 1/(h (k h + d)), v̂_n = A/(k h + d) of its tangent model;
//!   stick–slip friction: R_t = v_th/(μ_s γ_n) — see [`contact::law`])
//! ```
//! The optimality conditions give γ = S y with y in the (self-dual) second-order cone, i.e.
//! ‖γ_t‖ ≤ μ γ_n, and, in contact, γ_n = h (K_d (−φ_i − h u_n) − D_d u_n): the wall
//! spring–damper of eq. 8 evaluated at the end of the step. The wall force is γ/h.
//!
//! Implementation notes: one contact slot per node and per segment midpoint plus one cap slot
//! on the tip, so the sparsity pattern never changes and every step only updates P, q, A, b
//! (presolve and zero dropping off) — with a deformable colon, while every contact's colon
//! element stays within its slot's window of three colon nodes (a contact moving on along the
//! colon re-centres its window and the pattern is rebuilt once: `SolverStats::relayouts`).
//! Clarabel is given the program restricted to the slots near the wall (`solver.prune_slots`,
//! [`contact::slots::is_candidate`]); after each solve every left-out slot is checked against
//! its cone with zero impulse and a violated one is added and the program solved again, so
//! the accepted solution is the full program's (`SolverStats::slot_set_changes`,
//! `slot_resolves`). The problem is non-dimensionalized by Jacobi scaling
//! (v = Σ ṽ with Σ = diag(H)^{−½}, γ scaled by R_n^{−½}); `AlmostSolved` is accepted and
//! counted. Each contact is posed as the wall's tangent plane at the start of the step, with
//! the wall curvature's stiffness in H; a contact that a solve carries through the wall in
//! another direction is re-posed at the predicted point. A failed solve is retried as two
//! half steps (three levels), then a typed [`StepError`] is returned; a step that gains
//! energy, or releases much more than its quadratic model accounts for, is redone as halves
//! too. Every retry is counted ([`SolverStats`]) and reported in the outputs; the outputs'
//! powers close the energy balance ∫ input = Δ stored + ∫ (dissipated + integrator).
//!
//! [Clarabel]: https://clarabel.org
#![forbid(unsafe_code)]
// Index loops over nodes, DOFs and contact slots mirror the equations (several arrays share
// one index); iterator rewrites would obscure them.
#![allow(clippy::needless_range_loop)]

pub mod anatomy;
pub mod colon;
pub mod colon_body;
pub mod conic;
pub mod contact;
pub mod drive;
pub mod error;
pub mod expert;
pub mod geometry;
pub mod linearize;
pub mod metrics;
pub mod outputs;
pub mod runner;
pub mod scenario;
pub mod schedule;
pub mod scope;
pub mod sim;
pub mod sparse;
pub mod step;

pub use conic::ConicProblem;
pub use error::{ScenarioError, StepError};
pub use metrics::{LoopState, Metrics, MetricsOutputs, MetricsSpec, MetricsSummary};
pub use outputs::{ContactOutput, SolveStatus, SolverStats, StepOutputs};
pub use runner::{RunSummary, Runner};
pub use scenario::{DriveMode, ModelMode, Scenario};
pub use schedule::Schedule;
pub use sim::{DriveInputs, Simulation, State};
