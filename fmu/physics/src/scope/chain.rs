//! Mechanics of the chain: configuration geometry (edges, tangents, material frames, rest
//! curvature of the bending section), elastic forces f and the step matrix H, energies.
//!
//! ```text
//!  E = Σ_j ½ (EA/ℓ_j)(|e_j| − ℓ_j)²                         axial
//!    + Σ_i ½ (EI_i/l̄_i) |κb_i − κ̄_i|²                      bending
//!    + Σ_i ½ (GJ/l̄_i)(θ_i − θ_{i−1})²                        twist
//!
//!  f = −∂E/∂x + gravity + external loads
//!  H = M + h D + h² K,   K the Gauss–Newton stiffness (k JᵀJ per term, plus the axial
//!                        spring's tension part k (1 − ℓ/|e|)₊ (I − t tᵀ)), D the viscosities
//! ```

use crate::conic::layout::{tdof, xdof, Layout};
use crate::geometry::{curvature_binormal, parallel_transport, perpendicular, M3, V3};
use crate::scenario::{ModelMode, Scenario};
use crate::scope::ScopeModel;
use crate::sparse::scatter_upper;

/// Configuration-dependent geometry of the chain.
#[derive(Debug, Clone)]
pub struct Chain {
    /// Segment vectors e_j = x_{j+1} − x_j.
    pub edges: Vec<V3>,
    /// Unit segment tangents.
    pub tangents: Vec<V3>,
    /// Material frame vector m1 of each segment.
    pub frames: Vec<V3>,
    /// Rest curvature binormal κ̄_i of each joint (the bending section's angulation).
    pub rest_kappa: Vec<V3>,
}

/// Adds `v` to the position entries of node `i` in a generalized vector.
#[inline]
pub fn add_node(f: &mut [f64], i: usize, v: &V3) {
    f[xdof(i)] += v.x;
    f[xdof(i) + 1] += v.y;
    f[xdof(i) + 2] += v.z;
}

impl Chain {
    /// Zeroed geometry of an `n_seg`-segment chain.
    #[must_use]
    pub fn new(n_seg: usize) -> Chain {
        Chain {
            edges: vec![V3::zeros(); n_seg],
            tangents: vec![V3::zeros(); n_seg],
            frames: vec![V3::zeros(); n_seg],
            rest_kappa: vec![V3::zeros(); n_seg],
        }
    }

    /// Updates the geometry for node positions `x`, segment rolls `theta`, the handle's
    /// `up` direction and insertion `axis`, and the tip angulation (up/down, left/right).
    ///
    /// The reference frame is the handle's "up" parallel-transported along the chain, then
    /// rotated by the segment roll θ_j (material frame m1). The angulation is a rest
    /// curvature of the bending section's joints, shared by length, about m₂ (up/down) and
    /// −m₁ (left/right) of the segment before each joint.
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        model: &ScopeModel,
        x: &[V3],
        theta: &[f64],
        up: &V3,
        axis: &V3,
        angulation_ud: f64,
        angulation_lr: f64,
    ) {
        let n = model.n_seg;
        for j in 0..n {
            self.edges[j] = x[j + 1] - x[j];
            self.tangents[j] = self.edges[j].normalize();
        }
        material_frames(&self.tangents, theta, up, axis, &mut self.frames);
        let total = (angulation_ud.powi(2) + angulation_lr.powi(2)).sqrt();
        for i in 0..n {
            let share = model.angulation_share[i];
            if share == 0.0 || total == 0.0 {
                self.rest_kappa[i] = V3::zeros();
                continue;
            }
            let t = self.tangents[i - 1];
            let m1 = self.frames[i - 1];
            let m2 = t.cross(&m1);
            let phi = total * share;
            let dir = (m2 * angulation_ud - m1 * angulation_lr) / total;
            self.rest_kappa[i] = dir * (2.0 * (0.5 * phi).tan());
        }
    }
}

/// Material frame vector m1 of the first `frames.len()` segments of tangents `tangents`:
/// the handle's `up` (made perpendicular to the insertion `axis`) parallel-transported along
/// the chain, then rotated about each segment's tangent by its roll θ_j.
pub fn material_frames(tangents: &[V3], theta: &[f64], up: &V3, axis: &V3, frames: &mut [V3]) {
    let mut u = perpendicular(axis, up);
    let mut t_prev = *axis;
    for (j, m1) in frames.iter_mut().enumerate() {
        u = parallel_transport(&u, &t_prev, &tangents[j]);
        u = (u - tangents[j] * tangents[j].dot(&u)).normalize();
        t_prev = tangents[j];
        let th = theta[j];
        *m1 = u * th.cos() + tangents[j].cross(&u) * th.sin();
    }
}

/// Elastic forces into `f`, h²K + hD of the axial, bending and twist terms into `h_nz` and
/// their viscosities D alone into `d_nz` (all overwritten), for a step of `h`.
#[allow(clippy::too_many_arguments)]
pub fn assemble_elastic(
    model: &ScopeModel,
    chain: &Chain,
    theta: &[f64],
    axis: &V3,
    layout: &Layout,
    h: f64,
    f: &mut [f64],
    h_nz: &mut [f64],
    d_nz: &mut [f64],
) {
    let n = model.n_seg;
    let m = model;
    let (hk, hd) = (h * h, h);
    f.iter_mut().for_each(|v| *v = 0.0);
    h_nz.iter_mut().for_each(|v| *v = 0.0);
    d_nz.iter_mut().for_each(|v| *v = 0.0);
    let mut dloc = [0.0f64; 81];
    // Axial springs.
    let mut kloc = [0.0f64; 81];
    for j in 0..n {
        let e = chain.edges[j];
        let len = e.norm();
        let t = chain.tangents[j];
        let k = m.axial_k[j];
        let tension = k * (len - m.rest_len[j]);
        add_node(f, j, &(t * tension));
        add_node(f, j + 1, &(t * -tension));
        let ttt = t * t.transpose();
        let geo = k * (1.0 - m.rest_len[j] / len).max(0.0);
        let bmat: M3 = ttt * (hk * k + hd * m.axial_c[j]) + (M3::identity() - ttt) * (hk * geo);
        let dmat: M3 = ttt * m.axial_c[j];
        for a in 0..6 {
            for bb in 0..6 {
                let sgn = if (a < 3) == (bb < 3) { 1.0 } else { -1.0 };
                kloc[a * 6 + bb] = sgn * bmat[(a % 3, bb % 3)];
                dloc[a * 6 + bb] = sgn * dmat[(a % 3, bb % 3)];
            }
        }
        scatter_upper(h_nz, &layout.axial_idx[j], &kloc[..36], 1.0);
        scatter_upper(d_nz, &layout.axial_idx[j], &dloc[..36], 1.0);
    }
    // Bending joints (Gauss–Newton stiffness k JᵀJ, damping c JᵀJ).
    for i in 0..n {
        let (ea, eb) = if i == 0 {
            (axis * m.rest_len[0], chain.edges[0])
        } else {
            (chain.edges[i - 1], chain.edges[i])
        };
        let (kb, ga, gb) = curvature_binormal(&ea, &eb);
        let res = kb - chain.rest_kappa[i];
        let k = m.bend_k[i];
        // Jacobian blocks w.r.t. the nodes involved.
        let blocks: [M3; 3];
        let nb;
        if i == 0 {
            blocks = [-gb, gb, M3::zeros()];
            nb = 2;
        } else {
            blocks = [-ga, ga - gb, gb];
            nb = 3;
        }
        let first = if i == 0 { 0 } else { i - 1 };
        for (bi, jb) in blocks.iter().take(nb).enumerate() {
            let fi = jb.transpose() * res * -k;
            add_node(f, first + bi, &fi);
        }
        let w = hk * k + hd * m.bend_c[i];
        let d = 3 * nb;
        for a in 0..nb {
            for bb in 0..nb {
                let jtj = blocks[a].transpose() * blocks[bb];
                for r in 0..3 {
                    for c in 0..3 {
                        kloc[(3 * a + r) * d + 3 * bb + c] = jtj[(r, c)] * w;
                        dloc[(3 * a + r) * d + 3 * bb + c] = jtj[(r, c)] * m.bend_c[i];
                    }
                }
            }
        }
        scatter_upper(h_nz, &layout.bend_idx[i], &kloc[..d * d], 1.0);
        scatter_upper(d_nz, &layout.bend_idx[i], &dloc[..d * d], 1.0);
    }
    // Twist joints.
    for i in 1..n {
        let k = m.twist_k[i];
        let tau = k * (theta[i] - theta[i - 1]);
        f[tdof(i - 1)] += tau;
        f[tdof(i)] -= tau;
        let w = hk * k + hd * m.twist_c[i];
        let kl = [w, -w, -w, w];
        scatter_upper(h_nz, &layout.twist_idx[i], &kl, 1.0);
        let c = m.twist_c[i];
        scatter_upper(d_nz, &layout.twist_idx[i], &[c, -c, -c, c], 1.0);
    }
}

/// Adds the diagonal terms to `h_nz` (lumen drag and roll drag, h D; lumped masses and roll
/// inertia in dynamic mode), the drags to `d_nz`, and the body loads to `f` (gravity on the
/// lumped masses, external node forces and segment torques).
#[allow(clippy::too_many_arguments)]
pub fn assemble_diagonal_and_loads(
    model: &ScopeModel,
    sc: &Scenario,
    layout: &Layout,
    ext_force: &[V3],
    ext_torque: &[f64],
    h: f64,
    f: &mut [f64],
    h_nz: &mut [f64],
    d_nz: &mut [f64],
) {
    let n = model.n_seg;
    let m = model;
    let dynamic = sc.mode == ModelMode::Dynamic;
    let hd = h;
    let g = V3::new(sc.gravity[0], sc.gravity[1], sc.gravity[2]);
    for i in 0..=n {
        let c = sc.scope.drag * m.node_len[i];
        let mass = if dynamic { m.node_mass[i] } else { 0.0 };
        for c3 in 0..3 {
            h_nz[layout.diag_idx[xdof(i) + c3]] += hd * c + mass;
            d_nz[layout.diag_idx[xdof(i) + c3]] += c;
        }
        add_node(f, i, &(g * m.node_mass[i]));
        add_node(f, i, &ext_force[i]);
    }
    for j in 0..n {
        f[tdof(j)] += ext_torque[j];
        let c = sc.scope.roll_drag * m.rest_len[j];
        let inertia = if dynamic { m.seg_inertia[j] } else { 0.0 };
        h_nz[layout.diag_idx[tdof(j)]] += hd * c + inertia;
        d_nz[layout.diag_idx[tdof(j)]] += c;
    }
}

/// Elastic energy (axial + bending + twist) of the configuration `x`, `theta` with the rest
/// curvature `rest_kappa` [J].
#[must_use]
pub fn elastic_energy(
    model: &ScopeModel,
    x: &[V3],
    theta: &[f64],
    axis: &V3,
    rest_kappa: &[V3],
) -> f64 {
    let n = model.n_seg;
    let m = model;
    let mut el = 0.0;
    for j in 0..n {
        let len = (x[j + 1] - x[j]).norm();
        el += 0.5 * m.axial_k[j] * (len - m.rest_len[j]).powi(2);
    }
    for i in 0..n {
        let (ea, eb) = if i == 0 {
            (axis * m.rest_len[0], x[1] - x[0])
        } else {
            (x[i] - x[i - 1], x[i + 1] - x[i])
        };
        let (kb, _, _) = curvature_binormal(&ea, &eb);
        el += 0.5 * m.bend_k[i] * (kb - rest_kappa[i]).norm_squared();
    }
    for i in 1..n {
        el += 0.5 * m.twist_k[i] * (theta[i] - theta[i - 1]).powi(2);
    }
    el
}

/// vᵀ A v for a symmetric A stored as its upper triangle on `pattern` (velocity block:
/// rows and columns below `n_v`).
#[must_use]
pub fn quadratic_form(
    pattern: &crate::sparse::Pattern,
    a_nz: &[f64],
    v: &[f64],
    n_v: usize,
) -> f64 {
    let mut s = 0.0;
    for c in 0..n_v {
        for k in pattern.colptr[c]..pattern.colptr[c + 1] {
            let r = pattern.rowval[k];
            if r >= n_v {
                continue;
            }
            let t = a_nz[k] * v[r] * v[c];
            s += if r == c { t } else { 2.0 * t };
        }
    }
    s
}

/// Gravitational potential energy of the lumped masses [J].
#[must_use]
pub fn gravity_energy(model: &ScopeModel, x: &[V3], gravity: &[f64; 3]) -> f64 {
    let gv = V3::new(gravity[0], gravity[1], gravity[2]);
    (0..=model.n_seg)
        .map(|i| -model.node_mass[i] * gv.dot(&x[i]))
        .sum()
}

/// Kinetic energy of the lumped masses and segment roll inertias for velocities `v` [J].
#[must_use]
pub fn kinetic_energy(model: &ScopeModel, v: &[f64]) -> f64 {
    let mut e = 0.0;
    for i in 0..model.n_nodes() {
        for c in 0..3 {
            e += 0.5 * model.node_mass[i] * v[xdof(i) + c].powi(2);
        }
    }
    for j in 0..model.n_seg {
        e += 0.5 * model.seg_inertia[j] * v[tdof(j)].powi(2);
    }
    e
}
