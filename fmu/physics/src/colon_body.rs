//! The deformable, anchored colon: its centreline as a second body of the step.
//!
//! ```text
//!  y₀ … y_M      node positions (3 DOFs each), y₀ at the anus; element e between y_e, y_{e+1}
//!  E_c = Σ_e ½ (EA_±/L_e)(|y_{e+1} − y_e| − L_e)²                      axial (EA_+ stretched,
//!                                                                     EA_− shortened)
//!      + Σ_i ½ (EI/L̄_i)(|κb_i| − |κ̄b_i|)²,  κb_i = 2 e_{i−1}×e_i/(|e_{i−1}||e_i| + e_{i−1}·e_i)
//!      + Σ_i ½ k_i |y_i − y_i⁰|²                                      tethers (mesentery)
//!  D_c:  drag c ℓ_i per node, axial viscosity c_a/L_e, bending viscosity c_b/L̄_i,
//!        tether dampers;  M_c: lumped masses m ℓ_i (dynamic mode); gravity on them
//! ```
//!
//! The rest shape is the scenario's centreline resampled into `elements` elements of equal
//! arc length (L_e their chords). The lumen radius moves with the material: a point on element
//! e at parameter η has the rest arc length s_e + η (s_{e+1} − s_e). The bending energy
//! measures the turning angle against the rest turning angle (|κb| = 2 tan(φ/2)), not the
//! curvature vector: the colon's centreline has no torsional stiffness, and a twist-free
//! naturally curved rod may turn each joint's bending plane freely; with a straight rest
//! shape it is the scope's |κb − κ̄|² law. Anchored nodes are held (their velocities are
//! eliminated from the step's program); tethers pull toward the rest position.
//!
//! Contact with the scope: a scope point whose nearest centreline point lies on element e at
//! η moves relative to the wall point (1 − η) y_e + η y_{e+1}; its reaction acts on the two
//! nodes by those lever ratios. A point whose foot falls on a vertex between two elements
//! (the corner region of the second source document) projects to the node itself and its
//! reaction goes to that node alone (the document's nearest-node fallback).

use crate::colon::Tube;
use crate::conic::layout::Layout;
use crate::geometry::{curvature_binormal, M3, V3};
use crate::scenario::{ColonBodySpec, ModelMode, Scenario, SegmentSpec};
use crate::sparse::scatter_upper;

/// The discretized colon body (constant data; the positions are in the state).
#[derive(Debug, Clone)]
pub struct ColonBody {
    /// Number of elements M.
    pub n_el: usize,
    /// Rest node positions y⁰ [m].
    pub rest: Vec<V3>,
    /// Rest (material) arc length of each node from the anus [m].
    pub rest_s: Vec<f64>,
    /// Rest chord length of each element [m].
    pub rest_len: Vec<f64>,
    /// Axial spring EA/L_e [N/m] (stretched) and viscosity c_a/L_e [N·s/m] per element.
    pub axial_k: Vec<f64>,
    /// Axial spring of a shortened element EA_−/L_e [N/m] (the wall's pleating).
    pub axial_kc: Vec<f64>,
    pub axial_c: Vec<f64>,
    /// Bending spring EI/L̄_i [N·m] and viscosity c_b/L̄_i per node (0 at the two ends).
    pub bend_k: Vec<f64>,
    pub bend_c: Vec<f64>,
    /// Rest |κb| of each node (0 at the two ends).
    pub rest_kb: Vec<f64>,
    /// Tributary length of colon of each node [m].
    pub node_len: Vec<f64>,
    /// Lumped mass of each node [kg].
    pub node_mass: Vec<f64>,
    /// Drag of the surroundings of each node [N·s/m].
    pub drag_c: Vec<f64>,
    /// Tether stiffness [N/m] and damping [N·s/m] of each node.
    pub tether_k: Vec<f64>,
    pub tether_c: Vec<f64>,
    /// Anchored (fixed) nodes.
    pub fixed: Vec<bool>,
}

impl ColonBody {
    /// The body of a validated spec along the rigid tube's colon centreline (s ∈ [0, s_end]);
    /// `segments` are the colon's named segments that anchors and tethers may name.
    #[must_use]
    pub fn new(spec: &ColonBodySpec, segments: &[SegmentSpec], tube: &Tube) -> ColonBody {
        let m = spec.elements;
        let s_end = tube.s_end();
        let rest_s: Vec<f64> = (0..=m).map(|k| s_end * k as f64 / m as f64).collect();
        let rest: Vec<V3> = rest_s.iter().map(|&s| tube.point_at(s).0).collect();
        let rest_len: Vec<f64> = (0..m).map(|e| (rest[e + 1] - rest[e]).norm()).collect();
        let axial_k = rest_len.iter().map(|l| spec.axial_stiffness / l).collect();
        let ea_c = spec.compression_stiffness.unwrap_or(spec.axial_stiffness);
        let axial_kc = rest_len.iter().map(|l| ea_c / l).collect();
        let axial_c = rest_len.iter().map(|l| spec.axial_damping / l).collect();
        let mut bend_k = vec![0.0; m + 1];
        let mut bend_c = vec![0.0; m + 1];
        let mut rest_kb = vec![0.0; m + 1];
        for i in 1..m {
            let lbar = 0.5 * (rest_len[i - 1] + rest_len[i]);
            bend_k[i] = spec.bending_stiffness / lbar;
            bend_c[i] = spec.bending_damping / lbar;
            let (kb, _, _) = curvature_binormal(&(rest[i] - rest[i - 1]), &(rest[i + 1] - rest[i]));
            rest_kb[i] = kb.norm();
        }
        let mut node_len = vec![0.0; m + 1];
        for e in 0..m {
            let l = rest_s[e + 1] - rest_s[e];
            node_len[e] += 0.5 * l;
            node_len[e + 1] += 0.5 * l;
        }
        let node_mass = node_len.iter().map(|l| l * spec.mass_per_length).collect();
        let drag_c = node_len.iter().map(|l| l * spec.drag).collect();
        let in_range = |i: usize, a: f64, z: f64| rest_s[i] >= a - 1e-12 && rest_s[i] <= z + 1e-12;
        // A named segment stands for its arc-length range (validated to exist).
        let range = |s_from: Option<f64>, s_to: Option<f64>, segment: &Option<String>| match (
            s_from, s_to, segment,
        ) {
            (Some(lo), Some(hi), _) => Some((lo, hi)),
            (_, _, Some(name)) => segments
                .iter()
                .find(|g| &g.name == name)
                .map(|g| (g.s_from, g.s_to)),
            _ => None,
        };
        let mut fixed = vec![false; m + 1];
        for a in &spec.anchors {
            let r = range(a.s_from, a.s_to, &a.segment);
            for (i, f) in fixed.iter_mut().enumerate() {
                *f |= match (a.node, r) {
                    (Some(n), _) => n == i,
                    (None, Some((lo, hi))) => in_range(i, lo, hi),
                    _ => false,
                };
            }
        }
        let mut tether_k = vec![0.0; m + 1];
        let mut tether_c = vec![0.0; m + 1];
        for t in &spec.tethers {
            let r = range(t.s_from, t.s_to, &t.segment);
            for i in 0..=m {
                match (t.node, r) {
                    (Some(n), _) if n == i => {
                        tether_k[i] += t.stiffness.unwrap_or(0.0);
                        tether_c[i] += t.damping.unwrap_or(0.0);
                    }
                    (None, Some((lo, hi))) if in_range(i, lo, hi) => {
                        tether_k[i] += t.stiffness_per_length.unwrap_or(0.0) * node_len[i];
                        tether_c[i] += t.damping_per_length.unwrap_or(0.0) * node_len[i];
                    }
                    _ => {}
                }
            }
        }
        ColonBody {
            n_el: m,
            rest,
            rest_s,
            rest_len,
            axial_k,
            axial_kc,
            axial_c,
            bend_k,
            bend_c,
            rest_kb,
            node_len,
            node_mass,
            drag_c,
            tether_k,
            tether_c,
            fixed,
        }
    }

    /// Number of nodes M + 1.
    #[must_use]
    pub fn n_nodes(&self) -> usize {
        self.n_el + 1
    }

    /// Elastic forces into `f`, h²K + hD (+ M in dynamic mode) into `h_nz`, D into `d_nz`
    /// (added to the scope's, on the colon blocks of `layout`), body loads (gravity, external
    /// node forces `ext`) into `f`, and in dynamic mode the momentum of the previous
    /// velocities `v_prev` as M v⁻/h (so that q = −h f carries −M v⁻). K is the Gauss–Newton
    /// stiffness plus the positive part of each spring's transverse (tension) stiffness.
    #[allow(clippy::too_many_arguments)]
    pub fn assemble(
        &self,
        sc: &Scenario,
        layout: &Layout,
        y: &[V3],
        ext: &[V3],
        v_prev: &[f64],
        h: f64,
        f: &mut [f64],
        h_nz: &mut [f64],
        d_nz: &mut [f64],
    ) {
        let m = self.n_el;
        let (hk, hd) = (h * h, h);
        let add = |f: &mut [f64], i: usize, v: &V3| {
            let k = layout.cdof(i);
            f[k] += v.x;
            f[k + 1] += v.y;
            f[k + 2] += v.z;
        };
        let mut kloc = [0.0f64; 81];
        let mut dloc = [0.0f64; 81];
        for e in 0..m {
            let d = y[e + 1] - y[e];
            let len = d.norm();
            let t = d / len;
            let k = self.axial_spring(e, len);
            let tension = k * (len - self.rest_len[e]);
            add(f, e, &(t * tension));
            add(f, e + 1, &(t * -tension));
            let ttt = t * t.transpose();
            let geo = k * (1.0 - self.rest_len[e] / len).max(0.0);
            let c = self.axial_c[e];
            let bmat: M3 = ttt * (hk * k + hd * c) + (M3::identity() - ttt) * (hk * geo);
            let dmat: M3 = ttt * c;
            for a in 0..6 {
                for b in 0..6 {
                    let sgn = if (a < 3) == (b < 3) { 1.0 } else { -1.0 };
                    kloc[a * 6 + b] = sgn * bmat[(a % 3, b % 3)];
                    dloc[a * 6 + b] = sgn * dmat[(a % 3, b % 3)];
                }
            }
            scatter_upper(h_nz, &layout.colon_axial_idx[e], &kloc[..36], 1.0);
            scatter_upper(d_nz, &layout.colon_axial_idx[e], &dloc[..36], 1.0);
        }
        for i in 1..m {
            let (kb, ga, gb) = curvature_binormal(&(y[i] - y[i - 1]), &(y[i + 1] - y[i]));
            let mag = kb.norm();
            let k = self.bend_k[i];
            let rest = self.rest_kb[i];
            // Direction of the bending measure: κb/|κb| (the vector law when straight at rest).
            let (res, u, transverse) = if rest == 0.0 {
                (kb, None, 0.0)
            } else if mag > 1e-12 {
                let u = kb / mag;
                (u * (mag - rest), Some(u), (1.0 - rest / mag).max(0.0))
            } else {
                (V3::zeros(), None, 0.0)
            };
            let blocks = [-ga, ga - gb, gb];
            for (b, jb) in blocks.iter().enumerate() {
                add(f, i - 1 + b, &(jb.transpose() * res * -k));
            }
            // Gauss–Newton: k Jᵀ P J with P = u uᵀ + transverse (I − u uᵀ) (P = I straight).
            let proj: M3 = match u {
                Some(u) => u * u.transpose() + (M3::identity() - u * u.transpose()) * transverse,
                None => M3::identity(),
            };
            let c = self.bend_c[i];
            for a in 0..3 {
                for b in 0..3 {
                    let jpj = blocks[a].transpose() * proj * blocks[b];
                    let jtj = blocks[a].transpose() * blocks[b];
                    for r in 0..3 {
                        for q in 0..3 {
                            kloc[(3 * a + r) * 9 + 3 * b + q] =
                                hk * k * jpj[(r, q)] + hd * c * jtj[(r, q)];
                            dloc[(3 * a + r) * 9 + 3 * b + q] = c * jtj[(r, q)];
                        }
                    }
                }
            }
            scatter_upper(h_nz, &layout.colon_bend_idx[i - 1], &kloc[..81], 1.0);
            scatter_upper(d_nz, &layout.colon_bend_idx[i - 1], &dloc[..81], 1.0);
        }
        let dynamic = sc.mode == ModelMode::Dynamic;
        let g = V3::new(sc.gravity[0], sc.gravity[1], sc.gravity[2]);
        for i in 0..=m {
            let c = self.drag_c[i] + self.tether_c[i];
            let k = self.tether_k[i];
            let mass = if dynamic { self.node_mass[i] } else { 0.0 };
            for c3 in 0..3 {
                let id = layout.diag_idx[layout.cdof(i) + c3];
                h_nz[id] += hd * c + hk * k + mass;
                d_nz[id] += c;
            }
            add(
                f,
                i,
                &((self.rest[i] - y[i]) * k + g * self.node_mass[i] + ext[i]),
            );
            if dynamic {
                let kd = layout.cdof(i);
                let p = V3::new(v_prev[kd], v_prev[kd + 1], v_prev[kd + 2]) * (mass / h);
                add(f, i, &p);
            }
        }
    }

    /// Axial spring of element `e` at chord length `len`: EA_+/L_e stretched, EA_−/L_e
    /// shortened (the energy ½ k (len − L)² is then convex and C¹ at the rest length; a step
    /// takes the spring of its start).
    #[must_use]
    pub fn axial_spring(&self, e: usize, len: f64) -> f64 {
        if len < self.rest_len[e] {
            self.axial_kc[e]
        } else {
            self.axial_k[e]
        }
    }

    /// Elastic energy (axial + bending + tethers) of positions `y` [J].
    #[must_use]
    pub fn elastic_energy(&self, y: &[V3]) -> f64 {
        let m = self.n_el;
        let mut e = 0.0;
        for el in 0..m {
            let len = (y[el + 1] - y[el]).norm();
            e += 0.5 * self.axial_spring(el, len) * (len - self.rest_len[el]).powi(2);
        }
        for i in 1..m {
            let (kb, _, _) = curvature_binormal(&(y[i] - y[i - 1]), &(y[i + 1] - y[i]));
            let d = if self.rest_kb[i] == 0.0 {
                kb.norm_squared()
            } else {
                (kb.norm() - self.rest_kb[i]).powi(2)
            };
            e += 0.5 * self.bend_k[i] * d;
        }
        for i in 0..=m {
            e += 0.5 * self.tether_k[i] * (y[i] - self.rest[i]).norm_squared();
        }
        e
    }

    /// Gravitational potential energy of the lumped masses [J].
    #[must_use]
    pub fn gravity_energy(&self, y: &[V3], gravity: &[f64; 3]) -> f64 {
        let g = V3::new(gravity[0], gravity[1], gravity[2]);
        (0..=self.n_el)
            .map(|i| -self.node_mass[i] * g.dot(&y[i]))
            .sum()
    }

    /// Largest displacement of a tethered node from its rest position (the mesentery's
    /// stretch) [m].
    #[must_use]
    pub fn max_tether_stretch(&self, y: &[V3]) -> f64 {
        (0..=self.n_el)
            .filter(|&i| self.tether_k[i] > 0.0)
            .map(|i| (y[i] - self.rest[i]).norm())
            .fold(0.0, f64::max)
    }
}
