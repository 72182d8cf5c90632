//! The time step: pose the conic program at the start-of-step state, solve it, read back the
//! impulses, integrate x ← x + h v, and report.
//!
//! ```text
//!  step(h):  chain + slot geometry → assemble f, H (+ wall curvature) → [assemble program →
//!            solve] (+ normal re-posing, + Acary–Cadoux passes) → read-back → integrate
//!  failures: a failed solve is retried as two half steps (up to MAX_HALVINGS levels), then
//!            a typed StepError; the energy guard redoes a step that gained energy as halves
//!            (counted: `SolverStats::energy_retries`), and a step accepted at the last level
//!            although it gained energy is counted too (`SolverStats::energy_gain_steps`).
//! ```

use crate::conic::assemble::{self, AssemblyInputs, HandleTargets, Horizon};
use crate::conic::layout::{tdof, xdof, SlotKind};
use crate::conic::SolveFailure;
use crate::contact::law::SlotMemory;
use crate::contact::slots;
use crate::drive;
use crate::error::StepError;
use crate::geometry::V3;
use crate::outputs::{ContactOutput, SolveStatus, StepOutputs};
use crate::scenario::{DriveMode, ModelMode};
use crate::scope::chain;
use crate::sim::{DriveInputs, Simulation};

/// Re-posings of contact normals per step (each one more solve).
const MAX_NORMAL_REFINEMENTS: usize = 3;
/// Relative part of the energy change a step may release beyond its quadratic model before
/// it is redone as halves.
const ENERGY_MODEL_TOLERANCE: f64 = 0.25;
/// ... and beyond this fraction of the stored energy.
const ENERGY_MODEL_FLOOR: f64 = 1e-3;
/// Most Acary–Cadoux passes of the rate problem (it iterates them to a fixed point).
const RATE_AC_PASSES: usize = 8;
/// Relative change of the Acary–Cadoux shifts at which the rate problem's passes stop.
const RATE_AC_TOLERANCE: f64 = 1e-4;
/// Step halvings (solver failure or energy guard) before giving up / accepting.
const MAX_HALVINGS: u32 = 3;

impl Simulation {
    /// Advances by `h` using the scenario's drive schedules.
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
        let mut saved = std::mem::take(&mut self.ws.step_backup);
        saved.copy_from(&self.state);
        let t0 = self.state.time;
        let d0 = self.state.drive;
        self.ws.iters_this_step = 0;
        self.ws.solve_time_this_step = 0.0;
        self.ws.step_energy = [0.0; 3];
        let r = self.step_adaptive(h, &d0, inputs, t0, MAX_HALVINGS);
        if r.is_err() {
            self.state.copy_from(&saved);
            self.ws.slots_fresh = false;
            let d = self.state.drive;
            self.update_chain(&d);
            self.update_slots();
            self.compute_outputs_static();
        }
        self.ws.step_backup = saved;
        r?;
        self.state.drive = *inputs;
        // Powers averaged over the step's accepted sub-steps (halved retries).
        let [w_in, w_diss, w_int] = self.ws.step_energy;
        self.outputs.input_power = w_in / h;
        self.outputs.dissipated_power = w_diss / h;
        self.outputs.integrator_dissipation = w_int / h;
        self.outputs.halved_retries = self.stats.halved_retries;
        self.outputs.energy_retries = self.stats.energy_retries;
        self.outputs.energy_gain_steps = self.stats.energy_gain_steps;
        self.update_metrics();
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
            Err(StepError::EnergyGain { .. }) | Err(StepError::EnergyModel { .. }) => {
                // Energy guard: the linearized step gained energy, or released much more than
                // its quadratic model accounts for; redo it as two halves.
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

    /// One step of `h`. A step whose total energy rises by more than the work done by the
    /// hand (beyond round-off) is undone and reported as [`StepError::EnergyGain`] when
    /// `can_retry`, so that the caller retries it as two halves; otherwise it is accepted and
    /// counted. The contact geometry (posed as flat walls, with the wall-curvature stiffness)
    /// and the bending stiffness are linearized at the start of the step; the guard catches
    /// what that misses.
    fn step_once(
        &mut self,
        h: f64,
        inputs: &DriveInputs,
        can_retry: bool,
    ) -> Result<(), StepError> {
        let e0 = self.total_energy(inputs);
        let mut before = std::mem::take(&mut self.ws.guard_backup);
        before.copy_from(&self.state);
        let r = self.solve_velocity(h, inputs);
        if let Err(e) = r {
            self.ws.guard_backup = before;
            return Err(e);
        }
        self.finish_step(Horizon::Step(h), inputs, true);
        // The end-of-step geometry: the guard's energy, the outputs' energies, and the start
        // of the next step.
        self.ws.slots_fresh = false;
        let e1 = self.total_energy(inputs);
        self.compute_outputs_static();
        let axis = self.tube.axis;
        let w = &self.outputs.handle_wrench;
        let f_hand = V3::new(w[0], w[1], w[2]);
        // Work of the hand over the step (in force mode the thrust/twist work is part of the
        // total energy as a load potential; what remains is the hand's admittance and the
        // lateral pin).
        let dx0 = self.state.x[0] - before.x[0];
        let dth0 = self.state.theta[0] - before.theta[0];
        let mut work = f_hand.dot(&dx0) + self.outputs.handle_torque * dth0;
        if self.scenario.drive.mode == DriveMode::Force {
            work -= inputs.thrust_force * axis.dot(&dx0) + inputs.twist_torque * dth0;
        }
        let tol = 1e-7 * (e0.abs() + work.abs()) + 1e-12;
        // The step's own energy budget: what its quadratic model says was dissipated.
        let lost = (self.outputs.dissipated_power + self.outputs.integrator_dissipation) * h;
        let mismatch = (e1 - e0) - (work - lost);
        let gained = e1 - e0 > work + tol;
        // Energy released beyond the model (a snap-through resolved in one implicit step):
        // the step is too coarse for the event.
        let floor = ENERGY_MODEL_FLOOR * e0.abs();
        let inaccurate = mismatch < -(ENERGY_MODEL_TOLERANCE * (e1 - e0).abs() + floor + tol);
        if gained || inaccurate {
            if can_retry {
                self.state.copy_from(&before);
                self.ws.slots_fresh = false;
                self.ws.guard_backup = before;
                if gained {
                    return Err(StepError::EnergyGain {
                        time: self.state.time,
                        gain: e1 - e0 - work,
                    });
                }
                return Err(StepError::EnergyModel {
                    time: self.state.time,
                    mismatch,
                });
            }
            if gained {
                self.stats.energy_gain_steps += 1;
            }
        }
        let o = &self.outputs;
        self.ws.step_energy[0] += o.input_power * h;
        self.ws.step_energy[1] += o.dissipated_power * h;
        self.ws.step_energy[2] += o.integrator_dissipation * h;
        self.ws.guard_backup = before;
        Ok(())
    }

    /// Total mechanical energy for the guard: elastic + wall + gravity + kinetic, minus the
    /// work potential of the constant loads (external forces, and thrust/twist in force
    /// mode).
    fn total_energy(&mut self, inputs: &DriveInputs) -> f64 {
        self.update_chain(inputs);
        self.update_slots();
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
            e += self.colon_kinetic_energy(&self.state.v);
        }
        if self.body.is_some() {
            e += self.colon_elastic_energy() + self.colon_load_potential();
        }
        e
    }

    /// Solves the conic program of a step of size `h` at the current state, leaving the
    /// velocities in `state.v` (no integration).
    pub(crate) fn solve_velocity(&mut self, h: f64, inputs: &DriveInputs) -> Result<(), StepError> {
        self.solve_program(Horizon::Step(h), inputs)
    }

    /// Solves the rate problem at the current state ([`Horizon::Rate`]; the handle's motion
    /// targets' rates in `ws.drive_rates`), leaving the rates in `state.v`.
    pub(crate) fn solve_rate_problem(&mut self, inputs: &DriveInputs) -> Result<(), StepError> {
        self.solve_program(Horizon::Rate, inputs)
    }

    fn solve_program(&mut self, horizon: Horizon, inputs: &DriveInputs) -> Result<(), StepError> {
        let passes = match horizon {
            Horizon::Step(_) => self.scenario.solver.fixed_point_passes,
            Horizon::Rate => RATE_AC_PASSES,
        };
        self.ws.step_start_v.copy_from_slice(&self.state.v);
        self.update_chain(inputs);
        self.update_slots();
        match horizon {
            Horizon::Step(h) => {
                self.assemble_forces(h, inputs);
                self.ws.vhat_shift.iter_mut().for_each(|v| *v = 0.0);
                self.select_slots(h, slots::candidate_gap(self.scenario.internal_step));
            }
            Horizon::Rate => {
                self.assemble_rate_forces(inputs)?;
                self.ws.vhat_shift.iter_mut().for_each(|v| *v = 0.0);
                self.select_slots(0.0, slots::RATE_CANDIDATE_GAP);
                for sl in 0..self.layout.n_slots {
                    let g = &self.ws.slots[sl];
                    self.ws.included[sl] &= g.law.rate_compliance(g.gap).is_finite();
                }
            }
        }
        let mut refinements = 0;
        let mut pass = 0;
        while pass <= passes {
            self.assemble_program(horizon, inputs);
            self.solve()?;
            // Contact normals are linearized at the start of the step. A point near the
            // centreline has an ill-defined normal; if the step carries it through the wall
            // in another direction, re-pose the contact along the end-of-step direction.
            // (The rates describe the current state: nothing to re-pose.)
            if let (Horizon::Step(h), true) = (horizon, refinements < MAX_NORMAL_REFINEMENTS) {
                let changed = slots::refine_normals(
                    &self.tube,
                    &self.model,
                    &self.layout,
                    &self.ws.chain.tangents,
                    &self.state.v,
                    &self.state.proj_segment,
                    h,
                    &mut self.ws.slots,
                );
                if changed > 0 {
                    refinements += 1;
                    self.stats.normal_refinements += 1;
                    continue;
                }
            }
            // Acary–Cadoux: lower v̂_n by μ‖u_t‖ and re-solve while passes remain. Every
            // slot: the relaxed cone asks u_n − v̂_n ≥ μ‖u_t‖ even of a point that only
            // approaches the wall, which the shift turns into the law's u_n ≥ v̂_n.
            if horizon == Horizon::Rate {
                // The rates take the exact law: passes until the shift is a fixed point. (The
                // relaxed cone would let a sliding point leave the wall at μ‖u_t‖ with no
                // indentation left, so the rates would chatter across φ = 0.)
                if pass == RATE_AC_PASSES || !self.update_vhat_shift(true) {
                    break;
                }
            } else if pass < passes {
                self.update_vhat_shift(false);
            }
            pass += 1;
        }
        Ok(())
    }

    /// Acary–Cadoux: sets each slot's shift to μ‖u_t‖ of the current solution (only the
    /// slots in the program if `included_only`); whether any shift changed by more than
    /// [`RATE_AC_TOLERANCE`] (relative to the largest shift, at least 1e-12 m/s).
    fn update_vhat_shift(&mut self, included_only: bool) -> bool {
        let mut change = 0.0f64;
        let mut largest = 0.0f64;
        for sl in 0..self.layout.n_slots {
            if included_only && !self.ws.included[sl] {
                continue;
            }
            let mu = self.ws.slots[sl].law.mu;
            let (_, ut1, ut2) = self.slot_velocity(sl);
            let shift = mu * (ut1 * ut1 + ut2 * ut2).sqrt();
            change = change.max((shift - self.ws.vhat_shift[sl]).abs());
            largest = largest.max(shift);
            self.ws.vhat_shift[sl] = shift;
        }
        change > (RATE_AC_TOLERANCE * largest).max(1e-12)
    }

    /// f and H of the step: the chain's elastic and viscous terms, body loads, the root.
    fn assemble_forces(&mut self, h: f64, inputs: &DriveInputs) {
        let ws = &mut self.ws;
        chain::assemble_elastic(
            &self.model,
            &ws.chain,
            &self.state.theta,
            &self.tube.axis,
            &self.layout,
            h,
            &mut ws.f,
            &mut ws.h_nz,
            &mut ws.d_nz,
        );
        chain::assemble_diagonal_and_loads(
            &self.model,
            &self.scenario,
            &self.layout,
            &self.ext_force,
            &self.ext_torque,
            h,
            &mut ws.f,
            &mut ws.h_nz,
            &mut ws.d_nz,
        );
        drive::assemble_root(
            &self.scenario,
            &self.layout,
            &self.tube.axis,
            inputs,
            h,
            &mut ws.f,
            &mut ws.h_nz,
        );
        if let Some(b) = &self.body {
            b.assemble(
                &self.scenario,
                &self.layout,
                &self.state.y,
                &self.colon_ext,
                &ws.step_start_v,
                h,
                &mut ws.f,
                &mut ws.h_nz,
                &mut ws.d_nz,
            );
        }
        slots::add_curvature_stiffness(&self.layout, &ws.slots, h, &mut ws.h_nz);
        slots::add_blend_forces(&self.layout, &ws.slots, &mut ws.f);
    }

    /// f and D (+ the hand's admittance) of the rate problem, D in `ws.h_nz`: the terms of
    /// [`Self::assemble_forces`] at h = 0. Undefined (an error naming why) in the dynamic
    /// model (inertia makes velocities states) and where an indented contact has no damping.
    fn assemble_rate_forces(&mut self, inputs: &DriveInputs) -> Result<(), StepError> {
        if self.scenario.mode == ModelMode::Dynamic {
            return Err(StepError::NoRates {
                time: self.state.time,
                why: "the dynamic model's velocities are states of their own".into(),
            });
        }
        for (sl, g) in self.ws.slots.iter().enumerate() {
            let rc = g.law.rate_compliance(g.gap);
            // (At zero indentation an undamped law has no force: that slot is left out.)
            if g.live && g.gap < 0.0 && !(rc.is_finite() && rc > 0.0) {
                return Err(StepError::NoRates {
                    time: self.state.time,
                    why: format!(
                        "contact slot {sl} is indented {:.3e} m into a wall law without damping",
                        -g.gap
                    ),
                });
            }
        }
        // h = 0: the elastic forces, loads and D; H = h D + h² K + M vanishes (M = 0).
        self.assemble_forces(0.0, inputs);
        let ws = &mut self.ws;
        ws.h_nz.copy_from_slice(&ws.d_nz);
        // The hand's admittance (force mode; its loads are in f already).
        drive::add_hand_admittance(
            &self.scenario,
            &self.layout,
            &self.tube.axis,
            1.0,
            &mut ws.h_nz,
        );
        Ok(())
    }

    /// The conic program of the step from f, H, the slots and the drive targets.
    fn assemble_program(&mut self, horizon: Horizon, inputs: &DriveInputs) {
        let depth_now = self.insertion_depth();
        let dynamic = self.scenario.mode == ModelMode::Dynamic;
        let (depth_change, roll_change) = match horizon {
            Horizon::Step(_) => (
                inputs.insertion_depth - depth_now,
                inputs.roll_angle - self.state.theta[0],
            ),
            Horizon::Rate => (self.ws.drive_rates.insertion, self.ws.drive_rates.roll),
        };
        let ws = &mut self.ws;
        let inp = AssemblyInputs {
            layout: &self.layout,
            h_nz: &ws.h_nz,
            f: &ws.f,
            inertia: dynamic.then_some((&self.model, &ws.step_start_v[..])),
            sigma_reg: self.scenario.solver.sigma,
            horizon,
            targets: HandleTargets {
                axis: self.tube.axis,
                depth_change,
                roll_change,
            },
            vhat_shift: &ws.vhat_shift,
        };
        assemble::assemble(&inp, &mut ws.slots, &mut ws.program);
    }

    /// The slots that the program starts with ([`slots::is_candidate`] with the gap `margin`,
    /// from the velocities at the start of the step); every slot if pruning is off.
    fn select_slots(&mut self, h: f64, margin: f64) {
        let prune = self.scenario.solver.prune_slots;
        for sl in 0..self.layout.n_slots {
            let keep = !prune || {
                let (un, ut1, ut2) = self.slot_velocity(sl);
                slots::is_candidate(&self.ws.slots[sl], un, ut1.hypot(ut2), h, margin)
            };
            self.ws.included[sl] = keep;
        }
    }

    /// Solves the assembled program with the included slots, adds every left-out slot that
    /// the solution violates and solves again until none is: the velocities (those of the
    /// program with every slot) go to `state.v`.
    fn solve(&mut self) -> Result<(), StepError> {
        loop {
            let before = self.ws.solver.rebuilds();
            let r = self.solve_included();
            self.stats.slot_set_changes += self.ws.solver.rebuilds() - before;
            r?;
            let mut missed = 0;
            for sl in 0..self.layout.n_slots {
                if self.ws.included[sl] {
                    continue;
                }
                let (un, ut1, ut2) = self.slot_velocity(sl);
                if slots::excluded_slot_violates(&self.ws.slots[sl], un, ut1, ut2) {
                    self.ws.included[sl] = true;
                    missed += 1;
                }
            }
            if missed == 0 {
                return Ok(());
            }
            self.stats.slot_misses += missed;
            self.stats.slot_resolves += 1;
        }
    }

    /// One solve of the assembled program with the included slots.
    fn solve_included(&mut self) -> Result<(), StepError> {
        self.stats.solves += 1;
        let time = self.state.time;
        let r = self
            .ws
            .solver
            .solve(&self.layout, &self.ws.program, &self.ws.included);
        match r {
            Ok(sol) => {
                self.ws.iters_this_step += sol.iterations;
                self.ws.solve_time_this_step += sol.solve_time;
                match sol.status {
                    SolveStatus::AlmostSolved => self.stats.almost_solved += 1,
                    _ => self.stats.solved += 1,
                }
                self.state.v.copy_from_slice(sol.v);
                self.outputs.solver_status = sol.status;
                Ok(())
            }
            Err(SolveFailure::Status {
                status,
                iterations,
                solve_time,
            }) => {
                self.ws.iters_this_step += iterations;
                self.ws.solve_time_this_step += solve_time;
                self.stats.failures += 1;
                Err(StepError::SolverFailed {
                    time,
                    status,
                    min_step: 0.0,
                })
            }
            Err(SolveFailure::NonFinite {
                iterations,
                solve_time,
            }) => {
                self.ws.iters_this_step += iterations;
                self.ws.solve_time_this_step += solve_time;
                self.stats.failures += 1;
                Err(StepError::SolverFailed {
                    time,
                    status: "non-finite solution".into(),
                    min_step: 0.0,
                })
            }
            Err(SolveFailure::Setup(e)) => Err(StepError::Setup(e)),
        }
    }

    /// Relative velocity (u_n, u_t1, u_t2) of slot `sl` from the current solution.
    pub(crate) fn slot_velocity(&self, sl: usize) -> (f64, f64, f64) {
        let g = &self.ws.slots[sl];
        let st = &self.layout.slots[sl];
        let v = &self.state.v;
        let u = slots::point_velocity(&self.layout, sl, g, v);
        let un = -g.n.dot(&u);
        let mut ut1 = g.t1.dot(&u);
        let mut ut2 = g.t2.dot(&u);
        for k in 0..st.n_rolls {
            ut1 += g.roll[0][k] * v[st.rolls[k]];
            ut2 += g.roll[1][k] * v[st.rolls[k]];
        }
        (un, ut1, ut2)
    }

    /// Read-back of the solve: per-slot forces and friction state, Jᵀγ, the hand's reaction,
    /// powers; integrates x ← x + h v when `integrate`.
    pub(crate) fn finish_step(&mut self, horizon: Horizon, inputs: &DriveInputs, integrate: bool) {
        // Impulse per force (h, or 1 for the rates); the state moves over h_move (0 for them).
        let (h, h_move) = (horizon.per(), horizon.h());
        let n = self.model.n_seg;
        let n_v = self.layout.n_v;
        // Generalized contact impulse Jᵀγ and per-slot outputs.
        self.ws.jt_gamma.iter_mut().for_each(|v| *v = 0.0);
        if !integrate {
            // Sized here; every slot's entry is written in the loop below.
            self.ws
                .pending_memory
                .resize(self.layout.n_slots, SlotMemory::default());
        }
        let mut contacts = std::mem::take(&mut self.outputs.contacts);
        contacts.resize(self.layout.n_slots, ContactOutput::default());
        let mut node_force = std::mem::take(&mut self.outputs.node_contact_force);
        node_force.resize(n + 1, V3::zeros());
        node_force.iter_mut().for_each(|f| *f = V3::zeros());
        let mut friction_power = 0.0;
        let mut wall_damp_power = 0.0;
        let mut wall_spring_numeric = 0.0;
        let (mut count, mut fmax, mut pen) = (0usize, 0.0f64, 0.0f64);
        let mut colon_force = V3::zeros();
        let n_cn = self.state.y.len();
        let mut colon_force_nodes = std::mem::take(&mut self.outputs.colon_contact_force);
        colon_force_nodes.resize(n_cn, V3::zeros());
        colon_force_nodes.iter_mut().for_each(|f| *f = V3::zeros());
        let stick_speed = self.scenario.solver.stick_speed;
        for sl in 0..self.layout.n_slots {
            let g = self.ws.slots[sl];
            let st = &self.layout.slots[sl];
            let [gn, gt1, gt2] = self.ws.solver.impulses()[sl];
            let (un, ut1, ut2) = self.slot_velocity(sl);
            let fn_vec = -g.n * (gn / h);
            let ft_vec = (g.t1 * gt1 + g.t2 * gt2) / h;
            let imp = -g.n * gn + g.t1 * gt1 + g.t2 * gt2;
            for a in 0..st.n_nodes {
                let (i, w) = (st.nodes[a], g.w[a]);
                for c in 0..3 {
                    self.ws.jt_gamma[xdof(i) + c] += w * imp[c];
                }
                node_force[i] += (fn_vec + ft_vec) * w;
            }
            for k in 0..st.n_rolls {
                self.ws.jt_gamma[st.rolls[k]] += g.roll[0][k] * gt1 + g.roll[1][k] * gt2;
            }
            // Equal and opposite on the colon's wall point.
            for b in 0..2 {
                if g.cw[b] != 0.0 {
                    let k = self.layout.cdof(g.cn[b]);
                    for c in 0..3 {
                        self.ws.jt_gamma[k + c] -= g.cw[b] * imp[c];
                    }
                    colon_force_nodes[g.cn[b]] -= (fn_vec + ft_vec) * g.cw[b];
                }
            }
            let gt = (gt1 * gt1 + gt2 * gt2).sqrt();
            let active = gn > 1e-7 * h;
            let on_cone = active && g.law.mu > 0.0 && gt >= g.law.mu * gn * (1.0 - 1e-3);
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
            let gap_end = g.gap + h_move * un;
            let speed = (ut1 * ut1 + ut2 * ut2).sqrt();
            if integrate {
                self.state.contact_memory[sl].update(gap_end, un, active, gn / h, speed);
            } else {
                // An evaluation (model exchange): the memory the accepted point would leave.
                let mut m = self.state.contact_memory[sl];
                m.update(gap_end, un, active, gn / h, speed);
                self.ws.pending_memory[sl] = m;
            }
            if active {
                wall_damp_power += g.law.damping_rate(g.gap) * un * un;
                if g.gap < 0.0 && gap_end < 0.0 {
                    // The implicit spring's numerical dissipation ½ h K u_n² (per unit time).
                    wall_spring_numeric += 0.5 * h_move * g.law.spring_rate(g.gap) * un * un;
                }
            }
            let at = match st.kind {
                SlotKind::Node(i) => i as f64,
                SlotKind::Segment(j) => j as f64 + 0.5,
                SlotKind::Cap => n as f64,
            };
            contacts[sl] = ContactOutput {
                node: st.nodes[0],
                at,
                point: g.point,
                normal: fn_vec,
                normal_force: gn / h,
                direction: g.n,
                friction: ft_vec,
                gap: gap_end,
                posed_gap: g.gap,
                active,
                slipping: on_cone && slip_speed > stick_speed,
                s: g.s,
            };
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
        for i in (0..n_cn).filter(|_| integrate) {
            let k = self.layout.cdof(i);
            let v = &self.state.v;
            self.state.y[i] += V3::new(v[k], v[k + 1], v[k + 2]) * h;
        }
        // Hand reaction from the residual of the unconstrained optimality condition:
        // r = H v + q − Jᵀγ (physical units) at the root DOFs.
        self.ws.hv.iter_mut().for_each(|v| *v = 0.0);
        let p = &self.layout.p_pat;
        let prog = &self.ws.program;
        for c in 0..n_v {
            for k in p.colptr[c]..p.colptr[c + 1] {
                let r = p.rowval[k];
                if r >= n_v {
                    continue;
                }
                // Unscale P entry back to physical units.
                let val = prog.p_nz[k] / (prog.sigma[r] * prog.sigma[c]);
                self.ws.hv[r] += val * self.state.v[c];
                if r != c {
                    self.ws.hv[c] += val * self.state.v[r];
                }
            }
        }
        let mut resid = [0.0f64; 4];
        for (k, dof) in [xdof(0), xdof(0) + 1, xdof(0) + 2, tdof(0)]
            .iter()
            .enumerate()
        {
            let qk = prog.q[*dof] / prog.sigma[*dof];
            resid[k] = (self.ws.hv[*dof] + qk - self.ws.jt_gamma[*dof]) / h;
        }
        // The colon's own balance at its free nodes: (H v + q)_c / h.
        let mut balance = std::mem::take(&mut self.outputs.colon_balance_force);
        balance.resize(n_cn, V3::zeros());
        for i in 0..n_cn {
            let k = self.layout.cdof(i);
            let mut b = V3::zeros();
            if !self.body.as_ref().is_some_and(|bd| bd.fixed[i]) {
                for c in 0..3 {
                    b[c] = (self.ws.hv[k + c] + prog.q[k + c] / prog.sigma[k + c]) / h;
                }
            }
            balance[i] = b;
        }
        self.outputs.colon_balance_force = balance;
        self.outputs.colon_contact_force = colon_force_nodes;
        let axis = self.tube.axis;
        let v = &self.state.v;
        let v0 = V3::new(v[0], v[1], v[2]);
        let omega0 = v[tdof(0)];
        let hand = drive::hand_reaction(
            &self.scenario,
            &self.model,
            &axis,
            &self.state.x,
            &v0,
            omega0,
            inputs,
            &resid,
        );

        // Power bookkeeping: the scope's viscosities vᵀDv, friction and wall damping; the
        // step's own numerical dissipation from its quadratic model, ½ h vᵀKv with
        // h² vᵀKv = vᵀHv − vᵀMv − h vᵀ(D + D_hand)v, plus ½ h K u_n² of the wall springs and
        // ½ |Δv|²_M / h of the implicit inertia.
        let visc = chain::quadratic_form(p, &self.ws.d_nz, v, n_v);
        let vhv: f64 = (0..n_v).map(|k| v[k] * self.ws.hv[k]).sum();
        let hand_diss = drive::hand_dissipation(&self.scenario, &axis, &v0, omega0);
        let mut numeric = wall_spring_numeric;
        let mut kinetic_numeric = 0.0;
        let mut vmv = 0.0;
        if self.scenario.mode == ModelMode::Dynamic {
            let m = &self.model;
            let prev = &self.ws.step_start_v;
            for i in 0..=n {
                for c in 0..3 {
                    let k = xdof(i) + c;
                    vmv += m.node_mass[i] * v[k] * v[k];
                    kinetic_numeric += 0.5 * m.node_mass[i] * (v[k] - prev[k]).powi(2) / h;
                }
            }
            for j in 0..n {
                let k = tdof(j);
                vmv += m.seg_inertia[j] * v[k] * v[k];
                kinetic_numeric += 0.5 * m.seg_inertia[j] * (v[k] - prev[k]).powi(2) / h;
            }
            if let Some(b) = &self.body {
                for i in 0..n_cn {
                    for c in 0..3 {
                        let k = self.layout.cdof(i) + c;
                        vmv += b.node_mass[i] * v[k] * v[k];
                        kinetic_numeric += 0.5 * b.node_mass[i] * (v[k] - prev[k]).powi(2) / h;
                    }
                }
            }
        }
        numeric += ((vhv - vmv - h * (visc + hand_diss)) / (2.0 * h)).max(0.0) + kinetic_numeric;
        let input_power = hand.force.dot(&v0) + hand.torque * omega0;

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
        self.outputs.handle_force = hand.axial;
        self.outputs.handle_torque = hand.torque;
        self.outputs.handle_wrench = [
            hand.force.x,
            hand.force.y,
            hand.force.z,
            hand.moment.x,
            hand.moment.y,
            hand.moment.z,
        ];
        self.outputs.dissipated_power = visc + friction_power + wall_damp_power;
        self.outputs.integrator_dissipation = numeric;
        self.outputs.input_power = input_power;
        self.outputs.solver_iterations = self.ws.iters_this_step;
        self.outputs.solver_time = self.ws.solve_time_this_step;
        self.compute_outputs_static();
    }
}
/// Linear interpolation of drive inputs (the midpoint of a halved step).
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
