//! The conic program of one step: its fixed sparsity [`layout`], its [`assemble`]y from the
//! scope's mechanics and the contact slots, and the Clarabel call ([`solve`]).
//!
//! ```text
//!  minimize    ½ vᵀ H v + qᵀ v + Σ_i ½ γ_iᵀ R_i γ_i
//!  subject to  S_i (J_i v + R_i γ_i − v̂_i) ∈ SOC(3)     S_i = diag(1, μ_i, μ_i)
//!              G v = g                                 handle constraints (zero cone)
//! ```
//! The optimality conditions give γ = S y with y in the (self-dual) second-order cone, i.e.
//! ‖γ_t‖ ≤ μ γ_n: each γ_i is the contact impulse of slot i over the step.

pub mod assemble;
pub mod layout;
pub mod solve;

use serde::{Deserialize, Serialize};

pub use layout::Layout;
pub use solve::{ConicProgram, ConicSolver, Restriction, Solution, SolveFailure};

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

impl ConicProblem {
    /// A Clarabel solver for this program with the step's settings
    /// ([`solve::clarabel_settings`]) at `gap_tolerance`, not yet solved: to re-solve a
    /// captured program (benchmarks, cross-checks).
    pub fn clarabel_solver(
        &self,
        max_iterations: u32,
        gap_tolerance: f64,
    ) -> Result<clarabel::solver::DefaultSolver<f64>, String> {
        let pattern = |m, n, colptr: &[usize], rowval: &[usize]| crate::sparse::Pattern {
            m,
            n,
            colptr: colptr.to_vec(),
            rowval: rowval.to_vec(),
        };
        solve::new_solver(
            (
                &pattern(self.n, self.n, &self.p_colptr, &self.p_rowval),
                &self.p_nzval,
            ),
            &self.q,
            (
                &pattern(self.m, self.n, &self.a_colptr, &self.a_rowval),
                &self.a_nzval,
            ),
            &self.b,
            (self.zero_cone, self.soc3_cones),
            solve::clarabel_settings(max_iterations, gap_tolerance),
        )
    }

    /// The program of `solver`'s last solve (`prog` on `layout`, restricted to its included
    /// slots) with that solve's solution.
    #[must_use]
    pub fn capture(layout: &Layout, solver: &ConicSolver) -> ConicProblem {
        let raw = solver.raw();
        let r = solver.restriction();
        ConicProblem {
            n: r.p_pat.n,
            m: r.a_pat.m,
            p_colptr: r.p_pat.colptr.clone(),
            p_rowval: r.p_pat.rowval.clone(),
            p_nzval: r.p_nz.clone(),
            q: r.q.clone(),
            a_colptr: r.a_pat.colptr.clone(),
            a_rowval: r.a_pat.rowval.clone(),
            a_nzval: r.a_nz.clone(),
            b: r.b.clone(),
            zero_cone: layout.n_eq,
            soc3_cones: r.slot_of.len(),
            x: raw.map(|r| r.0.to_vec()).unwrap_or_default(),
            z: raw.map(|r| r.1.to_vec()).unwrap_or_default(),
            objective: raw.map(|r| r.2).unwrap_or(f64::NAN),
        }
    }
}
