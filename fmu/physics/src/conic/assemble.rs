//! Assembly of the step's conic program on its fixed [`Layout`]: the objective from H and f,
//! one second-order-cone block per contact slot, the handle's equality rows, and the Jacobi
//! non-dimensionalization.
//!
//! ```text
//!  P = triu(blkdiag(H, R_1 … R_S)),  q = [−(M v⁻ + h f) ; 0]
//!  slot i rows:  −S_i (J_i v + R_i γ_i) + S_i v̂_i ∈ … i.e. b − A z ∈ SOC(3), S_i = diag(1, μ_i, μ_i)
//!  J_i = [−nᵀ ; t1ᵀ ; t2ᵀ] times the lever ratios on the slot's nodes (1 on a node; 1 − ξ, ξ
//!        on the end nodes of a segment for its point ξ), plus the roll coupling on the
//!        tangent rows
//!  R_i = diag(R_n, R_t, R_t),  R_t = σ_reg · ½ Σ_k t_kᵀ diag(H)⁻¹ t_k  (Delassus estimate)
//!  equality rows: the handle node's lateral velocity is zero; in motion mode its axial and
//!  roll velocities reach the targets over the step.
//!
//!  scaling: v = Σ_v ṽ with Σ_v = diag(H)^{−½};  γ_i = R_n^{−½} γ̃_i, each slot's rows scaled
//!  by the same factor (a uniform scaling keeps the cone).
//! ```
//!
//! **The rate problem** ([`Horizon::Rate`], model exchange) is the limit h → 0 of the step's
//! program divided by h (quasi-static model): H/h → D (the viscosities, the hand's
//! admittance), q/h → −f, the impulses γ → the forces λ = γ/h, h·R_n → 1/d of the law (its
//! damping), h·R_t → the creep or the regularization on diag(D), v̂_n → −φ/τ, the targets'
//! changes over the step → their rates. As in the step, a slot at a small positive gap
//! carries the law's force K δ + D δ̇ (δ = −φ < 0) when it approaches faster than φ/τ.

use crate::conic::layout::{tdof, xdof, Layout};
use crate::conic::solve::ConicProgram;
use crate::contact::slots::{SlotGeom, FAR_GAP};
use crate::geometry::{perpendicular, V3};
use crate::scope::ScopeModel;

/// Targets of the handle's equality rows for the step.
#[derive(Debug, Clone, Copy)]
pub struct HandleTargets {
    /// Insertion axis.
    pub axis: V3,
    /// Prescribed change of insertion depth over the step [m] (motion mode).
    pub depth_change: f64,
    /// Prescribed change of the root roll over the step [rad] (motion mode).
    pub roll_change: f64,
}

/// What the program describes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Horizon {
    /// One implicit step of h [s]: velocities over the step, impulses.
    Step(f64),
    /// The rates at the current state (the step's limit h → 0): velocities, forces.
    Rate,
}

impl Horizon {
    /// The step h [s]; 0 for the rates (what the laws' step models take in the limit).
    #[must_use]
    pub fn h(self) -> f64 {
        match self {
            Horizon::Step(h) => h,
            Horizon::Rate => 0.0,
        }
    }

    /// Impulse per force, and change per rate: h, or 1 for the rates.
    #[must_use]
    pub fn per(self) -> f64 {
        match self {
            Horizon::Step(h) => h,
            Horizon::Rate => 1.0,
        }
    }
}

/// Everything the assembly reads.
pub struct AssemblyInputs<'a> {
    pub layout: &'a Layout,
    /// H = M + hD + h²K in physical units, on `layout.p_pat` (velocity block); D (+ the
    /// hand's admittance) for the rates.
    pub h_nz: &'a [f64],
    /// Generalized forces f at the start of the step.
    pub f: &'a [f64],
    /// Masses and the previous velocities (dynamic mode).
    pub inertia: Option<(&'a ScopeModel, &'a [f64])>,
    /// Tangential regularization factor σ_reg.
    pub sigma_reg: f64,
    /// One step of h, or the rates.
    pub horizon: Horizon,
    pub targets: HandleTargets,
    /// Acary–Cadoux shift of each slot's target normal velocity (subtracted from v̂_n).
    pub vhat_shift: &'a [f64],
}

/// Fills `prog` (P, q, A, b, scaling, cone μ) and writes each slot's R_t into `slots`.
pub fn assemble(inp: &AssemblyInputs<'_>, slots: &mut [SlotGeom], prog: &mut ConicProgram) {
    let lay = inp.layout;
    let n_v = lay.n_v;
    let n_eq = lay.n_eq;
    let h = inp.horizon.per();
    // q = -(M v⁻ + h f) in physical units.
    for k in 0..n_v {
        prog.q[k] = -h * inp.f[k];
    }
    if let Some((m, v)) = inp.inertia {
        for i in 0..m.n_nodes() {
            for c in 0..3 {
                prog.q[xdof(i) + c] -= m.node_mass[i] * v[xdof(i) + c];
            }
        }
        for j in 0..m.n_seg {
            prog.q[tdof(j)] -= m.seg_inertia[j] * v[tdof(j)];
        }
    }
    // Start from the physical H; the R block and the scaling are applied below.
    prog.p_nz.copy_from_slice(inp.h_nz);
    // Velocity scaling from diag(H).
    for k in 0..n_v {
        let d = prog.p_nz[lay.diag_idx[k]];
        prog.sigma[k] = 1.0 / d.max(1e-300).sqrt();
    }
    // Contact rows.
    let sigma_reg = inp.sigma_reg;
    for sl in 0..lay.n_slots {
        let g = slots[sl];
        let st = &lay.slots[sl];
        // A law without damping at this (positive) gap has no force there and no rate
        // compliance: such a slot stays out of the rate problem (never included, never
        // violated); its placeholder rows are unused.
        let (rn_phys, undefined) = match inp.horizon {
            Horizon::Step(h) => (g.law.normal_compliance(g.gap, h), false),
            Horizon::Rate => {
                let c = g.law.rate_compliance(g.gap);
                if c.is_finite() {
                    (c, false)
                } else {
                    (1.0, true)
                }
            }
        };
        // Delassus-diagonal estimate w = J diag(H)^-1 Jᵀ for the normal and tangent rows.
        let sigma = &prog.sigma;
        let inv_h = |k: usize| sigma[k] * sigma[k];
        let mut w_t = 0.0;
        let mut w_n = 0.0;
        for (row, tv) in [g.t1, g.t2].iter().enumerate() {
            let mut w = 0.0;
            for a in 0..st.n_nodes {
                let (x0, wa) = (xdof(st.nodes[a]), g.w[a]);
                for c in 0..3 {
                    w += wa * wa * tv[c] * tv[c] * inv_h(x0 + c);
                }
            }
            for k in 0..st.n_rolls {
                w += g.roll[row][k].powi(2) * inv_h(st.rolls[k]);
            }
            w_t += 0.5 * w;
        }
        for a in 0..st.n_nodes {
            let (x0, wa) = (xdof(st.nodes[a]), g.w[a]);
            for c in 0..3 {
                w_n += wa * wa * g.n[c] * g.n[c] * inv_h(x0 + c);
            }
        }
        // The wall point's own mobility (deformable colon).
        for b in 0..2 {
            let wb = g.cw[b];
            if wb == 0.0 {
                continue;
            }
            let c0 = lay.cdof(g.cn[b]);
            for c in 0..3 {
                w_n += wb * wb * g.n[c] * g.n[c] * inv_h(c0 + c);
                w_t += 0.5 * wb * wb * (g.t1[c] * g.t1[c] + g.t2[c] * g.t2[c]) * inv_h(c0 + c);
            }
        }
        // Floor R_n near the rigid limit relative to the Delassus estimate.
        let rn = rn_phys.max(1e-8 * w_n);
        let rt = match inp.horizon {
            Horizon::Step(h) => g.law.tangential_compliance(h, sigma_reg * w_t),
            Horizon::Rate => g.law.tangential_rate_compliance(sigma_reg * w_t),
        };
        slots[sl].rt = rt;
        let sg = 1.0 / rn.sqrt();
        let gbase = n_v + 3 * sl;
        prog.sigma[gbase] = sg;
        prog.sigma[gbase + 1] = sg;
        prog.sigma[gbase + 2] = sg;
        // P: R diagonal (scaled later together with everything else).
        prog.p_nz[lay.diag_idx[gbase]] = rn;
        prog.p_nz[lay.diag_idx[gbase + 1]] = rt;
        prog.p_nz[lay.diag_idx[gbase + 2]] = rt;
        prog.q[gbase] = 0.0;
        prog.q[gbase + 1] = 0.0;
        prog.q[gbase + 2] = 0.0;
        // A rows: −S J and −S R; rows are scaled by e = sg (uniform per cone).
        let mu = g.law.mu;
        prog.cone_mu[sl] = mu;
        let e = sg;
        let rows = [(-g.n, 1.0, rn), (g.t1, mu, rt), (g.t2, mu, rt)];
        for (r, (dir, s, rr)) in rows.iter().enumerate() {
            for a in 0..st.n_nodes {
                let (x0, wa) = (xdof(st.nodes[a]), g.w[a]);
                for c in 0..3 {
                    prog.a_nz[st.x_idx[r][a][c]] = -e * s * wa * dir[c] * prog.sigma[x0 + c];
                }
            }
            prog.a_nz[st.g_idx[r]] = -e * s * rr * sg;
            // The wall point moves with the colon: the relative velocity is J v − J_c v_c.
            for k in 0..st.n_colon {
                for c in 0..3 {
                    prog.a_nz[st.c_idx[r][k][c]] = 0.0;
                }
            }
            for b in 0..2 {
                let wb = g.cw[b];
                if wb == 0.0 {
                    continue;
                }
                let k = lay
                    .window_position(sl, g.cn[b])
                    .expect("slot geometry keeps its colon nodes in the slot's window");
                let c0 = lay.cdof(g.cn[b]);
                for c in 0..3 {
                    prog.a_nz[st.c_idx[r][k][c]] = e * s * wb * dir[c] * prog.sigma[c0 + c];
                }
            }
        }
        for r in 0..2 {
            for k in 0..st.n_rolls {
                prog.a_nz[st.t_idx[r][k]] = -e * mu * g.roll[r][k] * prog.sigma[st.rolls[k]];
            }
        }
        let h_law = inp.horizon.h();
        let vhat_n = if undefined {
            f64::NEG_INFINITY
        } else if g.live {
            // Acary–Cadoux: the cone holds u_n + R_n γ_n − v̂_n ≥ μ‖u_t‖, so a sliding contact
            // rides high by μ‖u_t‖ unless v̂_n is lowered by it.
            g.law.target_normal_velocity(g.gap, h_law) - inp.vhat_shift[sl]
        } else {
            g.law.target_normal_velocity(FAR_GAP, h_law)
        };
        slots[sl].vhat_n = vhat_n;
        let r0 = n_eq + 3 * sl;
        prog.b[r0] = if undefined { 0.0 } else { -e * vhat_n };
        prog.b[r0 + 1] = 0.0;
        prog.b[r0 + 2] = 0.0;
    }
    // Equality rows: lateral pin of the root, and the prescribed axial/roll velocity.
    let axis = inp.targets.axis;
    let u1 = perpendicular(&axis, &V3::z());
    let u2 = axis.cross(&u1);
    let dirs = [u1, u2, axis];
    for r in 0..n_eq {
        if r < 3 {
            let dir = dirs[r];
            let s0 = (prog.sigma[0] + prog.sigma[1] + prog.sigma[2]) / 3.0;
            let e = 1.0 / s0;
            for (c, &(col, id)) in lay.eq_idx[r].iter().enumerate() {
                prog.a_nz[id] = e * dir[c] * prog.sigma[col];
            }
            prog.b[r] = if r == 2 {
                e * inp.targets.depth_change / h
            } else {
                0.0
            };
        } else {
            let col = tdof(0);
            let e = 1.0 / prog.sigma[col];
            prog.a_nz[lay.eq_idx[r][0].1] = e * prog.sigma[col];
            prog.b[r] = e * inp.targets.roll_change / h;
        }
    }
    // Held velocities: identity rows and columns in P, zero q and A columns.
    for &k in &lay.frozen_p {
        prog.p_nz[k] = 0.0;
    }
    for &k in &lay.frozen {
        prog.p_nz[lay.diag_idx[k]] = 1.0;
        prog.sigma[k] = 1.0;
        prog.q[k] = 0.0;
    }
    for &k in &lay.frozen_a {
        prog.a_nz[k] = 0.0;
    }
    // Scale P symmetrically and q.
    let p = &lay.p_pat;
    for c in 0..p.n {
        for k in p.colptr[c]..p.colptr[c + 1] {
            let r = p.rowval[k];
            prog.p_nz[k] *= prog.sigma[r] * prog.sigma[c];
        }
    }
    for k in 0..prog.q.len() {
        prog.q[k] *= prog.sigma[k];
    }
}
