//! Model exchange under any importer's integrator: the states an importer hands over are
//! checked against the physically possible set, and an explicit-Euler step that cannot be
//! stable is stopped, each with `fmi2Discard` and a message naming the cause and the largest
//! stable step. Nothing here changes the physics; it reads the simulation's own data.
//!
//! **Largest stable explicit step.** The ME derivatives are the model's own rates
//! ([`ves_physics::Simulation::rates`]: the quasi-static velocity problem in the limit of a
//! vanishing step, independent of `internal_step`). Their Jacobian's eigenvalues are the
//! viscous relaxation rates of the scope and its contacts: the axial one EA/c_EA (1e4 1/s
//! in the shipped scenarios, the stiffest), the walls' K/D (200 1/s), the guide's, the drive
//! servo's 1/τ (1e3 1/s), bending EI/c_EI (10 1/s). Explicit Euler with step `Δ` is stable
//! iff `Δ·ρ < 2` for the spectral radius ρ: [`largest_stable_step`] = 2/ρ, with ρ estimated
//! at the state by power iteration on finite differences of the rates
//! ([`ves_physics::Simulation::rate_spectral_radius`], ~20–60 evaluations, only when an
//! explicit-Euler step is seen or a state is refused; cached until the next event or state
//! restore).
//!
//! **Explicit-Euler detection.** At every `fmi2CompletedIntegratorStep` the accepted state
//! `x_n` is compared with `x_{n−1} + Δ·f(x_{n−1})` from the previous accepted point: equality
//! (to rounding) identifies a forward-Euler step, and if `Δ ≥ 2/ρ` and the derivative at the
//! new state differs from the previous one the step is refused before its state is ever
//! used. (A derivative that did not change — steady motion — makes every integrator's step
//! coincide with an Euler step, which is then exact and harmless: not refused.) Other
//! explicit methods (Heun, RK4, …) are not identified; a step of theirs that diverges is
//! stopped by the state check once the state leaves the possible set (their stability
//! limits are of the same order: 2/ρ for Heun, 2.8/ρ for RK4).
//!
//! **Physically possible set** ([`check_state`]): finite values (checked by the export layer),
//! insertion depth within `[−L, L]` (L = scope length), no node more than
//! [`FAR_BEYOND_WALL`] (5 cm, or 4 lumen radii where that is more) beyond the wall, no
//! segment stretched to more than 3 or compressed to less than 1/3 of its rest length (EA is
//! ~10⁴ N: that would take tens of kilonewtons). The bounds are generous on purpose: an
//! implicit integrator's Newton iterations and rejected trial steps visit states millimetres
//! into the wall (CVode at rtol 1e-4 reaches 7 mm into the 6.5 mm guide), which must still be
//! evaluated; a diverging explicit integrator leaves them by metres within a few steps.

use ves_physics::geometry::V3;
use ves_physics::Simulation;

/// How far beyond the lumen wall a node may be before the state is refused \[m\] (at least; 4
/// local lumen radii where that is more).
pub const FAR_BEYOND_WALL: f64 = 0.05;

/// Largest step with which explicit Euler is stable on rates whose Jacobian has the
/// spectral radius `rho` [1/s] (see the module docs).
pub fn largest_stable_step(rho: f64) -> f64 {
    if rho > 0.0 {
        2.0 / rho
    } else {
        f64::INFINITY
    }
}

/// The advice appended to every refusal: the largest stable explicit step at the state, if
/// it could be estimated (`Err` says why not).
pub fn advice(limit: Result<f64, String>) -> String {
    let bound = match limit {
        Ok(l) => format!(
            "explicit integrators need steps below the largest stable step {l:.3e} s \
             (explicit Euler: 2/rho, rho = {:.4e} 1/s the spectral radius of the rates' \
             Jacobian at the state: the scope's viscous relaxation rates)",
            2.0 / l
        ),
        Err(why) => {
            format!("the largest stable explicit step could not be estimated at this state ({why})")
        }
    };
    format!(
        "the model-exchange derivatives are the model's own rates, which are stiff: {bound}; \
         use a smaller step, an implicit integrator (CVode/BDF), or co-simulation"
    )
}

/// Checks the physics state vector `phys` (layout of
/// [`Simulation::get_continuous_states`]) against the physically possible set; `Err` names
/// the first violation.
pub fn check_state(sim: &Simulation, phys: &[f64]) -> Result<(), String> {
    let scope = sim.scope();
    let tube = sim.tube();
    let nn = scope.n_nodes();
    let node = |i: usize| V3::new(phys[3 * i], phys[3 * i + 1], phys[3 * i + 2]);
    let length = scope.length();
    let depth = tube.axis.dot(&node(0)) + length;
    if !(-length..=length * (1.0 + 1e-6)).contains(&depth) {
        return Err(format!(
            "insertion depth {depth:.4} m is outside [-{length}, {length}] m (the scope is \
             {length} m long)"
        ));
    }
    for i in 0..nn - 1 {
        let len = (node(i + 1) - node(i)).norm();
        let rest = scope.rest_len[i];
        if !(rest / 3.0..=3.0 * rest).contains(&len) {
            return Err(format!(
                "segment {} is {len:.4} m long, rest length {rest:.4} m",
                i + 1
            ));
        }
    }
    for i in 0..nn {
        let x = node(i);
        let p = tube.project_global(&x);
        let r = tube.radius(p.s);
        let beyond = (x - p.foot).norm() + scope.radius - r;
        let far = FAR_BEYOND_WALL.max(4.0 * r);
        if beyond > far {
            return Err(format!(
                "node {} is {beyond:.4} m beyond the lumen wall (lumen radius {r:.4} m there; \
                 more than {far} m is not a state the wall allows)",
                i + 1
            ));
        }
    }
    Ok(())
}

/// The last accepted point of an ME integration: time, FMU state vector, derivative there.
#[derive(Debug, Clone, Default)]
pub struct StepGuard {
    last: Option<(f64, Vec<f64>, Vec<f64>)>,
    /// The largest stable explicit step estimated since the last reset.
    pub limit: Option<f64>,
}

impl StepGuard {
    /// Forget the last point and the estimated limit (events, state restores: the next step
    /// starts afresh).
    pub fn reset(&mut self) {
        self.last = None;
        self.limit = None;
    }

    /// Remember the accepted point `(t, x, dx)`.
    pub fn record(&mut self, t: f64, x: &[f64], dx: &[f64]) {
        match &mut self.last {
            Some((t0, x0, d0)) => {
                *t0 = t;
                x0.clone_from_slice(x);
                d0.clone_from_slice(dx);
            }
            None => self.last = Some((t, x.to_vec(), dx.to_vec())),
        }
    }

    /// Whether the derivative `dx` at the new point differs from the last point's (relative
    /// 1e-9 of their size): an unstable mode changes it at every step.
    pub fn derivative_changed(&self, dx: &[f64]) -> bool {
        let Some((_, _, d0)) = &self.last else {
            return false;
        };
        let scale: f64 = d0.iter().chain(dx).map(|v| v.abs()).fold(0.0, f64::max);
        d0.iter().zip(dx).any(|(a, b)| (a - b).abs() > 1e-9 * scale)
    }

    /// The step from the last point to the accepted state `x` at `t`, if it is an explicit
    /// Euler step: its size.
    pub fn euler_step(&self, t: f64, x: &[f64]) -> Option<f64> {
        let (t0, x0, d0) = self.last.as_ref()?;
        let dt = t - t0;
        if dt.is_nan() || dt <= 0.0 || x0.len() != x.len() {
            return None;
        }
        let mut moved = false;
        for ((xi, x0i), di) in x.iter().zip(x0).zip(d0) {
            let pred = x0i + dt * di;
            let tol = 1e-12 * (x0i.abs() + (dt * di).abs()) + 1e-300;
            if (xi - pred).abs() > tol {
                return None;
            }
            moved |= *di != 0.0;
        }
        moved.then_some(dt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identifies_explicit_euler_steps_only() {
        let mut g = StepGuard::default();
        let x0 = [1.0, 2.0];
        let d0 = [0.5, -1.0];
        g.record(0.0, &x0, &d0);
        let h = 0.01;
        let euler = [x0[0] + h * d0[0], x0[1] + h * d0[1]];
        assert_eq!(g.euler_step(h, &euler), Some(h));
        assert!(!g.derivative_changed(&d0), "steady motion");
        assert!(g.derivative_changed(&[0.5, -0.9]));
        let other = [euler[0] + 1e-7, euler[1]];
        assert_eq!(g.euler_step(h, &other), None, "not the Euler prediction");
        g.reset();
        assert_eq!(g.euler_step(h, &euler), None);
        assert_eq!(largest_stable_step(1e4), 2e-4);
        assert_eq!(largest_stable_step(0.0), f64::INFINITY);
    }
}
