//! The Clarabel call: a [`ConicProgram`] (data on the fixed [`Layout`]) in, a [`Solution`]
//! (velocities, impulses, status, iterations) or a typed [`SolveFailure`] out.
//!
//! The solver object is built on the first solve and afterwards only receives data updates
//! (`update_P/q/A/b`), so its symbolic factorisation is reused. Clarabel's settings are
//! chosen so that a solve depends only on the data (no equilibration carried between
//! solves): a restored state reproduces a run bit for bit.

use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use crate::conic::layout::Layout;
use crate::outputs::SolveStatus;
use crate::sparse::{restrict, Pattern};

/// Clarabel's duality-gap tolerance, absolute and relative, on the normalized program.
/// With β ≥ 1 ([`MAX_NORMALIZATION`]) the criterion on the unnormalized program is 1e-12 / β²
/// ≤ 1e-12: never looser than the absolute 1e-12 that the program was solved to before the
/// normalization, and tighter where the data are small. A looser 1e-10 saved one more
/// iteration but moved the FMU's finite-difference directional derivatives by 1.2e-4 of the
/// largest entry (`tests/python/test_linearize.py` holds them to 1e-4).
pub const GAP_TOLERANCE: f64 = 1e-12;

/// Bounds of the right-hand-side normalization β (`Restriction::gather`). At most 100: data
/// at round-off level (a scene at rest: |q| ~ 1e-14) are not blown up to O(1) — Clarabel
/// then reported a strictly convex program `DualInfeasible` (the free colon beam of
/// `deformable_colon.rs` at β ~ 4e13); the scenes measured have β = 46–87. At least 1: large
/// data are not scaled down, which would loosen the gap criterion in absolute terms.
pub const MAX_NORMALIZATION: f64 = 100.0;

/// Clarabel's settings for a step's program, with the interior-point iteration limit and the
/// duality-gap tolerance (absolute and relative; the physics core solves at [`GAP_TOLERANCE`]).
/// The one home of the solver's configuration: the step bench re-solves captured programs
/// with it at other tolerances.
#[must_use]
pub fn clarabel_settings(max_iterations: u32, gap_tolerance: f64) -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .max_iter(max_iterations)
        // Iterative refinement of the KKT solves costs ~30% of the solve time and is not
        // needed at the accuracy the (Jacobi-scaled) step problem requires; the analytic
        // and invariant tests are run with these settings.
        .iterative_refinement_enable(false)
        // The problem is Jacobi-scaled at every step. Clarabel's own equilibration would
        // be computed from the first problem and reused by every data update, making a
        // step depend on the history of the solver object; off, a step depends only on
        // (state, inputs, h), so a restored state reproduces a run bit for bit.
        .equilibrate_enable(false)
        // The right-hand sides are normalized (`Restriction::gather`, 1 ≤ β ≤ 100): the
        // iterates start at the scale of the solution. Against a 1e-15 solve of the same
        // program, the largest velocity / impulse error is 9.4e-6 / 2.3e-5 of its largest
        // value against 1.0e-3 / 1.3e-3 unnormalized (curved colon, 60 segments), 8.3e-14
        // against 6.2e-11 (deformable_bend), 2.4e-9 against 2.9e-7 (adult colonoscopy),
        // in 17 / 10 / 9 interior-point iterations instead of 19 / 13 / 13.
        .tol_gap_abs(gap_tolerance)
        .tol_gap_rel(gap_tolerance)
        .build()
        .expect("valid Clarabel settings")
}

/// A Clarabel solver for minimize ½zᵀPz + qᵀz subject to b − Az ∈ {0}^n_eq × SOC(3)^n_cones,
/// with P (its upper triangle) and A given as (pattern, values) and `cones` = (n_eq, n_cones).
pub(crate) fn new_solver(
    p: (&Pattern, &[f64]),
    q: &[f64],
    a: (&Pattern, &[f64]),
    b: &[f64],
    cones: (usize, usize),
    settings: DefaultSettings<f64>,
) -> Result<DefaultSolver<f64>, String> {
    let csc = |(pat, nz): (&Pattern, &[f64])| {
        CscMatrix::new(
            pat.m,
            pat.n,
            pat.colptr.clone(),
            pat.rowval.clone(),
            nz.to_vec(),
        )
    };
    let mut kinds = vec![SupportedConeT::ZeroConeT(cones.0)];
    kinds.extend((0..cones.1).map(|_| SupportedConeT::SecondOrderConeT(3)));
    DefaultSolver::new(&csc(p), q, &csc(a), b, &kinds, settings).map_err(|e| e.to_string())
}

/// The data of one conic program on a [`Layout`], in Clarabel's scaled form: minimize
/// ½zᵀPz + qᵀz subject to b − Az ∈ {0}^n_eq × SOC(3)^n_slots, with z = Σ⁻¹ z_phys.
#[derive(Debug, Clone)]
pub struct ConicProgram {
    /// P values on `layout.p_pat` (scaled).
    pub p_nz: Vec<f64>,
    /// q (scaled).
    pub q: Vec<f64>,
    /// A values on `layout.a_pat` (scaled).
    pub a_nz: Vec<f64>,
    /// b (scaled).
    pub b: Vec<f64>,
    /// Scaling Σ: physical variable = σ_k × solver variable (and the cone row scaling of each
    /// slot is its γ scaling).
    pub sigma: Vec<f64>,
    /// Friction coefficient of each slot's cone (S = diag(1, μ, μ)).
    pub cone_mu: Vec<f64>,
}

impl ConicProgram {
    /// Zeroed data for `layout`.
    #[must_use]
    pub fn new(layout: &Layout) -> ConicProgram {
        ConicProgram {
            p_nz: vec![0.0; layout.p_pat.nnz()],
            q: vec![0.0; layout.n_z()],
            a_nz: vec![0.0; layout.a_pat.nnz()],
            b: vec![0.0; layout.n_rows()],
            sigma: vec![1.0; layout.n_z()],
            cone_mu: vec![0.0; layout.n_slots],
        }
    }
}

/// Outcome of a successful solve, in physical units. Borrowed from the [`ConicSolver`]
/// (valid until its next solve).
#[derive(Debug, Clone, Copy)]
pub struct Solution<'a> {
    /// Generalized velocities v.
    pub v: &'a [f64],
    /// Impulse (γ_n, γ_t1, γ_t2) of each slot, from the cone dual: γ = S y with y the
    /// unscaled dual, so ‖γ_t‖ ≤ μ γ_n and γ_n ≥ 0 hold exactly.
    pub impulses: &'a [[f64; 3]],
    /// Solved or almost solved.
    pub status: SolveStatus,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Wall-clock time of the solve (data update included) [s].
    pub solve_time: f64,
}

/// A solve that produced no usable solution.
#[derive(Debug, Clone, PartialEq)]
pub enum SolveFailure {
    /// Clarabel ended with this status (infeasible, iteration limit, …).
    Status {
        status: String,
        iterations: u32,
        solve_time: f64,
    },
    /// Clarabel reported success but the solution is not finite.
    NonFinite { iterations: u32, solve_time: f64 },
    /// Clarabel rejected the problem data (dimensions, settings).
    Setup(String),
}

/// The program as posed to Clarabel: the [`ConicProgram`] restricted to the slots that are
/// included in it (every velocity, the equality rows, and the variables and rows of the
/// included slots), with the gather maps from the full program. Rebuilt (and Clarabel's
/// symbolic factorisation with it) only when the set of included slots changes.
#[derive(Debug, Clone, Default)]
pub struct Restriction {
    /// Included slots (the key of this restriction).
    pub included: Vec<bool>,
    /// The full slot index of each included slot, in order.
    pub slot_of: Vec<usize>,
    pub p_pat: Pattern,
    pub a_pat: Pattern,
    /// Full-program index of every restricted entry / variable / row.
    p_gather: Vec<usize>,
    a_gather: Vec<usize>,
    z_keep: Vec<usize>,
    rows_keep: Vec<usize>,
    /// The right-hand-side normalization β of the last solve (Clarabel solves for β z, β y).
    pub beta: f64,
    /// Equality rows (first in b).
    n_eq: usize,
    /// The restricted data of the last solve (q and b normalized by β).
    pub p_nz: Vec<f64>,
    pub q: Vec<f64>,
    pub a_nz: Vec<f64>,
    pub b: Vec<f64>,
}

impl Restriction {
    fn build(layout: &Layout, included: &[bool]) -> Restriction {
        let n_v = layout.n_v;
        let slot_of: Vec<usize> = (0..layout.n_slots).filter(|&sl| included[sl]).collect();
        let mut z_keep: Vec<usize> = (0..n_v).collect();
        let mut rows_keep: Vec<usize> = (0..layout.n_eq).collect();
        for &sl in &slot_of {
            z_keep.extend((0..3).map(|c| n_v + 3 * sl + c));
            rows_keep.extend((0..3).map(|c| layout.n_eq + 3 * sl + c));
        }
        let mut scratch = Vec::new();
        let (p_pat, p_gather) = restrict(&layout.p_pat, &z_keep, &z_keep, &mut scratch);
        let (a_pat, a_gather) = restrict(&layout.a_pat, &rows_keep, &z_keep, &mut scratch);
        Restriction {
            included: included.to_vec(),
            slot_of,
            beta: 1.0,
            n_eq: layout.n_eq,
            p_nz: vec![0.0; p_gather.len()],
            q: vec![0.0; z_keep.len()],
            a_nz: vec![0.0; a_gather.len()],
            b: vec![0.0; rows_keep.len()],
            p_pat,
            a_pat,
            p_gather,
            a_gather,
            z_keep,
            rows_keep,
        }
    }

    fn gather(&mut self, prog: &ConicProgram) {
        for (d, &k) in self.p_nz.iter_mut().zip(&self.p_gather) {
            *d = prog.p_nz[k];
        }
        for (d, &k) in self.a_nz.iter_mut().zip(&self.a_gather) {
            *d = prog.a_nz[k];
        }
        for (d, &k) in self.q.iter_mut().zip(&self.z_keep) {
            *d = prog.q[k];
        }
        for (d, &k) in self.b.iter_mut().zip(&self.rows_keep) {
            *d = prog.b[k];
        }
        // Normalize the right-hand sides by β, so the solution (β z, β y) and the interior-point
        // iterates are O(1) from the start: β = 1 / the largest datum that drives the solution
        // — |q| (forces and momenta), the equality rows' |b| (prescribed motion) and the cone
        // rows' −b > 0 (a target normal velocity away from the wall: penetration to recover).
        // A cone row's b > 0 (room to approach the wall) only bounds the solution; a slot far
        // from the wall would otherwise set the scale. Clamped to [1, MAX_NORMALIZATION].
        let (eq, cone) = self.b.split_at(self.n_eq);
        let big = self
            .q
            .iter()
            .chain(eq)
            .map(|v| v.abs())
            .chain(cone.iter().map(|v| -v))
            .fold(0.0_f64, f64::max);
        self.beta = if big > 0.0 && big.is_finite() {
            (1.0 / big).clamp(1.0, MAX_NORMALIZATION)
        } else {
            1.0
        };
        let beta = self.beta;
        self.q
            .iter_mut()
            .chain(self.b.iter_mut())
            .for_each(|v| *v *= beta);
    }
}

/// Owns the Clarabel solver and the unscaled solution buffers (the workspace of the solve).
pub struct ConicSolver {
    solver: Option<DefaultSolver<f64>>,
    max_iterations: u32,
    restriction: Restriction,
    /// Times the restriction (and the solver with it) was rebuilt.
    rebuilds: u64,
    v: Vec<f64>,
    impulses: Vec<[f64; 3]>,
}

impl std::fmt::Debug for ConicSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ConicSolver")
            .field("built", &self.solver.is_some())
            .field("max_iterations", &self.max_iterations)
            .field("included_slots", &self.restriction.slot_of.len())
            .finish()
    }
}

impl ConicSolver {
    /// A solver for programs on `layout` with the interior-point iteration limit.
    #[must_use]
    pub fn new(layout: &Layout, max_iterations: u32) -> ConicSolver {
        ConicSolver {
            solver: None,
            max_iterations,
            restriction: Restriction::default(),
            rebuilds: 0,
            v: vec![0.0; layout.n_v],
            impulses: vec![[0.0; 3]; layout.n_slots],
        }
    }

    fn settings(&self) -> DefaultSettings<f64> {
        clarabel_settings(self.max_iterations, GAP_TOLERANCE)
    }

    /// Solves `prog` (on `layout`) restricted to the slots with `included[sl]`: the others are
    /// left out of the program and get zero impulse (the caller checks that this is the
    /// solution of the full program, see [`crate::contact::slots::excluded_slot_violates`]).
    pub fn solve(
        &mut self,
        layout: &Layout,
        prog: &ConicProgram,
        included: &[bool],
    ) -> Result<Solution<'_>, SolveFailure> {
        let t0 = Instant::now();
        if self.restriction.included != included {
            // A change of the posed set of a built program; not the first build (of the run,
            // or after a relayout, which replaces this solver).
            if self.solver.is_some() {
                self.rebuilds += 1;
            }
            self.restriction = Restriction::build(layout, included);
            self.solver = None;
        }
        let settings = self.solver.is_none().then(|| self.settings());
        let r = &mut self.restriction;
        r.gather(prog);
        if let (Some(s), None) = (self.solver.as_mut(), &settings) {
            s.update_P(&r.p_nz)
                .and_then(|()| s.update_q(&r.q))
                .and_then(|()| s.update_A(&r.a_nz))
                .and_then(|()| s.update_b(&r.b))
                .map_err(|e| SolveFailure::Setup(e.to_string()))?;
        } else {
            let solver = new_solver(
                (&r.p_pat, &r.p_nz),
                &r.q,
                (&r.a_pat, &r.a_nz),
                &r.b,
                (layout.n_eq, r.slot_of.len()),
                settings.expect("settings are made when the solver is built"),
            )
            .map_err(SolveFailure::Setup)?;
            self.solver = Some(solver);
        }
        let s = self.solver.as_mut().expect("built above");
        s.solve();
        let sol = &s.solution;
        let iterations = sol.iterations;
        let solve_time = t0.elapsed().as_secs_f64();
        let status = match sol.status {
            SolverStatus::Solved => SolveStatus::Solved,
            SolverStatus::AlmostSolved => SolveStatus::AlmostSolved,
            other => {
                return Err(SolveFailure::Status {
                    status: format!("{other:?}"),
                    iterations,
                    solve_time,
                })
            }
        };
        if sol.x.iter().any(|v| !v.is_finite()) {
            return Err(SolveFailure::NonFinite {
                iterations,
                solve_time,
            });
        }
        // Unscale: velocities v = σ ṽ; impulses γ = S y with y = E ỹ (E the slot's scaling);
        // Clarabel's solution is β (ṽ, ỹ).
        let n_v = layout.n_v;
        let inv_beta = 1.0 / self.restriction.beta;
        for k in 0..n_v {
            self.v[k] = prog.sigma[k] * sol.x[k] * inv_beta;
        }
        let z = &sol.z;
        self.impulses.iter_mut().for_each(|g| *g = [0.0; 3]);
        for (k, &sl) in self.restriction.slot_of.iter().enumerate() {
            let row = layout.n_eq + 3 * k;
            let e = prog.sigma[n_v + 3 * sl] * inv_beta;
            let mu = prog.cone_mu[sl];
            self.impulses[sl] = [e * z[row], mu * e * z[row + 1], mu * e * z[row + 2]];
        }
        Ok(Solution {
            v: &self.v,
            impulses: &self.impulses,
            status,
            iterations,
            solve_time,
        })
    }

    /// Impulses of the last successful solve (physical units).
    #[must_use]
    pub fn impulses(&self) -> &[[f64; 3]] {
        &self.impulses
    }

    /// The program of the last solve as posed to Clarabel (restricted to its included slots).
    #[must_use]
    pub fn restriction(&self) -> &Restriction {
        &self.restriction
    }

    /// Times the set of included slots changed after the first build (each one a new
    /// Clarabel solver; the first build of this solver is not counted).
    #[must_use]
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }

    /// Clarabel's raw primal and dual solution and objective of the last solve (scaled, on
    /// [`Self::restriction`]), if any: for cross-checking with an independent solver.
    #[must_use]
    pub fn raw(&self) -> Option<(&[f64], &[f64], f64)> {
        self.solver
            .as_ref()
            .map(|s| (&s.solution.x[..], &s.solution.z[..], s.solution.obj_val))
    }
}
