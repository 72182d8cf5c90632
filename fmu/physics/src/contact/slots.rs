//! Contact slots: where the scope may touch the wall, and the geometry of each slot at the
//! start of a step (contact point, normal, tangents, signed gap, roll coupling).
//!
//! Slots are fixed for the whole run (see [`crate::conic::layout`]): every node and every
//! segment's midpoint against the tube wall, and the tip against the cecum cap. Sampling the
//! midpoints as well as the nodes keeps a segment from lying across a bend with its middle
//! deep in the wall while both ends are clear. A midpoint's reaction goes to the segment's
//! end nodes by its lever ratio (½, ½). Each sample point carries its tributary length of
//! scope (a quarter of each adjacent segment for a node, half the segment for a midpoint),
//! so the per-length law integrates the wall force along the scope (composite trapezoid rule
//! on half segments) and converges with the segment count. A slot far from the wall stays in
//! the program with a very negative target normal velocity and comes back with a zero
//! impulse.
//!
//! Why fixed midpoints rather than each segment's deepest point, found anew at every step:
//! a material point makes the wall force the gradient of a wall energy (so the step conserves
//! energy), and varies smoothly; a searched deepest point jumps between the ends of a segment
//! lying on a concave wall, which showed up as energy-guard retries and a slower convergence
//! with the segment count in a bend insertion. With midpoints the deepest point of every
//! segment stayed at a node in the tight-bend test (`tests/discretization.rs`).
//!
//! Wall slots: the contact point's nearest centreline point (local, warm-started search)
//! gives the outward normal n (centreline → point), the gap φ = (R(s) − r) − |p − foot| and
//! the tangents t1 (along the centreline, projected) and t2 = n × t1 (circumferential). The
//! cap slot is a plane at the far end of the centreline, with normal along its end tangent.
//!
//! Not in contact: the scope with itself.

use crate::colon::Tube;
use crate::colon_body::ColonBody;
use crate::conic::layout::{xdof, Layout, SlotKind, NONE};
use crate::contact::law::{SlotLaw, SlotMemory};
use crate::geometry::{perpendicular, V3};
use crate::scenario::ContactSpec;
use crate::scope::ScopeModel;

/// Gap assigned to slots far from the wall [m]; slots beyond it are not live.
pub const FAR_GAP: f64 = 1.0;
/// Half-span of the centreline tangent difference giving the wall's curvature [m].
const CURVATURE_SPAN: f64 = 5e-3;
/// The cap slot is live once the tip is within (R + r + this × r) of the cap.
const CAP_ACTIVE_MARGIN: f64 = 1.0;

/// Contact-slot geometry and law for the step.
#[derive(Debug, Clone, Copy, Default)]
pub struct SlotGeom {
    /// Contact point (node or segment midpoint) [m].
    pub point: V3,
    /// Lever ratios of the contact point on the stencil's nodes (1 for a node; 1 − ξ, ξ for
    /// the point ξ of a segment, ½ and ½ for its midpoint).
    pub w: [f64; 2],
    /// Position of a segment's contact point along the segment, ξ ∈ [0, 1] (½).
    pub xi: f64,
    /// Outward normal.
    pub n: V3,
    /// Tangent along the centreline.
    pub t1: V3,
    /// Circumferential tangent.
    pub t2: V3,
    /// Roll coupling [tangent row][roll column of the stencil]: tangential slip velocity per
    /// unit roll rate, weight × r (a × n)·t_k with a the scope axis at the point.
    pub roll: [[f64; 2]; 2],
    /// Signed gap at the start of the step [m] (negative = penetration).
    pub gap: f64,
    /// Distance of the contact point from the centreline [m] (wall slots).
    pub rho: f64,
    /// Centreline curvature at the foot point along the outward normal, κc = −κ n·N [1/m]
    /// (positive on the outer side of a bend).
    pub kappa_c: f64,
    /// The law of the slot in this step.
    pub law: SlotLaw,
    /// Arc length of the foot point [m].
    pub s: f64,
    /// Inside the body (not in the guide).
    pub inside: bool,
    /// Posed with its real gap (otherwise far: v̂_n from [`FAR_GAP`]).
    pub live: bool,
    /// Tangential regularization R_t of the last assembly (physical units).
    pub rt: f64,
    /// Target normal velocity v̂_n of the last assembly (physical units, Acary–Cadoux shift
    /// included): the slot's cone is u_n + R_n γ_n − v̂_n ≥ μ‖u_t + R_t γ_t‖.
    pub vhat_n: f64,
    /// Axial force on the contact point from the law's variation along the tube [N]
    /// (−½ dK/ds φ² ∇s; non-zero in the anal funnel).
    pub blend_force: V3,
    /// Deformable colon: the nodes of the wall point's element and their lever ratios (the
    /// wall point moves as Σ cw_b ẏ_{cn_b}); zero weights when the slot is clear of the wall
    /// by more than [`COLON_COUPLING_GAP`].
    pub cn: [usize; 2],
    pub cw: [f64; 2],
    /// Parameter of the wall point on its colon element (0 at node cn₀, 1 at cn₁).
    pub ceta: f64,
}

/// A slot further from the wall than this [m] is posed against a wall held still for the
/// step (it can meet no wall that moves in one step less than this).
pub const COLON_COUPLING_GAP: f64 = 5e-3;

/// Tributary length of scope of each wall sample point [m]: nodes 0…N (a quarter of each
/// adjacent segment), then segment midpoints 0…N−1 (half the segment). They sum to the
/// scope's length.
#[must_use]
pub fn tributary_lengths(model: &ScopeModel) -> Vec<f64> {
    let n = model.n_seg;
    let mut out = vec![0.0; 2 * n + 1];
    for j in 0..n {
        let l = model.rest_len[j];
        out[j] += 0.25 * l;
        out[j + 1] += 0.25 * l;
        out[n + 1 + j] = 0.5 * l;
    }
    out
}

/// Index of a wall slot's sample point in the warm-start and tributary-length tables.
#[must_use]
pub fn point_index(kind: SlotKind, n_seg: usize) -> usize {
    match kind {
        SlotKind::Node(i) => i,
        SlotKind::Segment(j) => n_seg + 1 + j,
        SlotKind::Cap => n_seg,
    }
}

/// Scope axis at a slot's contact point: the segment's tangent for a midpoint, the mean of
/// the adjacent segments' tangents for an interior node.
fn axis_at(tangents: &[V3], kind: SlotKind) -> V3 {
    let last = tangents.len();
    match kind {
        SlotKind::Node(0) => tangents[0],
        SlotKind::Node(i) if i == last => tangents[last - 1],
        SlotKind::Node(i) => (tangents[i - 1] + tangents[i]).normalize(),
        SlotKind::Segment(j) => tangents[j],
        SlotKind::Cap => tangents[last - 1],
    }
}

/// Inputs of the slot-geometry update.
pub struct GeometryInputs<'a> {
    pub tube: &'a Tube,
    pub model: &'a ScopeModel,
    pub layout: &'a Layout,
    pub contact: &'a ContactSpec,
    /// Tributary length of each sample point ([`tributary_lengths`]).
    pub lengths: &'a [f64],
    /// Segment tangents of the chain at the start of the step.
    pub tangents: &'a [V3],
    /// Node positions.
    pub x: &'a [V3],
    /// Friction state of each slot (true = sliding).
    pub sliding: &'a [bool],
    /// The deformable colon, if any (the tube's vertices are its nodes).
    pub body: Option<&'a ColonBody>,
    /// What each slot remembers from the steps before (approach speed, normal force, slip).
    pub memory: &'a [SlotMemory],
}

/// Velocity of a slot's contact point (lever ratios of `g`) from generalized velocities `v`.
#[must_use]
pub fn point_velocity(layout: &Layout, sl: usize, g: &SlotGeom, v: &[f64]) -> V3 {
    let s = &layout.slots[sl];
    let mut u = V3::zeros();
    for a in 0..s.n_nodes {
        let k = xdof(s.nodes[a]);
        u += V3::new(v[k], v[k + 1], v[k + 2]) * g.w[a];
    }
    for b in 0..2 {
        if g.cw[b] != 0.0 {
            let k = layout.cdof(g.cn[b]);
            u -= V3::new(v[k], v[k + 1], v[k + 2]) * g.cw[b];
        }
    }
    u
}

/// The colon coupling of a wall slot whose foot lies on tube segment `seg` at parameter
/// `param` (tube segment k ≥ 1 is colon element k − 1; segment 0 is the fixed guide).
fn colon_coupling(
    body: &ColonBody,
    seg: usize,
    param: f64,
    gap: f64,
) -> ([usize; 2], [f64; 2], f64) {
    if seg == 0 || gap >= COLON_COUPLING_GAP {
        return ([NONE; 2], [0.0; 2], 0.0);
    }
    let e = (seg - 1).min(body.n_el - 1);
    let eta = param.clamp(0.0, 1.0);
    // Anchored nodes keep their weights: their velocities are held by the layout, and the
    // share of the reaction they take is what the anchor carries.
    ([e, e + 1], [1.0 - eta, eta], eta)
}

/// Arc-length step of the lumen radius' slope R′(s) (central difference) [m].
const SLOPE_SPAN: f64 = 1e-3;

/// Wall geometry of a contact point `p`: (normal, t1, t2, gap, distance ρ from the
/// centreline, arc length, projection segment, κc).
///
/// The gap function of the tube is φ(x) = R(s(x)) − r − ρ(x), with ∇ρ = n (radial, from the
/// nearest centreline point) and ∇s = t / (1 + κcρ); where the lumen radius varies (the anal
/// funnel, a radius table), ∇φ = −n + R′ t / (1 + κcρ) is not radial. The contact is posed
/// along the wall's true normal −∇φ/|∇φ| with the gap φ/|∇φ| (the distance to the wall to
/// first order), so the wall force is the gradient of the wall energy ½ K (φ/|∇φ|)² and a
/// scope sliding into a narrowing lumen is pushed back along the axis as well.
#[allow(clippy::type_complexity)]
fn wall_frame(
    tube: &Tube,
    r: f64,
    p: &V3,
    hint: usize,
) -> (V3, V3, V3, f64, f64, f64, usize, f64, f64) {
    let pr = tube.project_from(p, hint);
    let d = p - pr.foot;
    let dist = d.norm();
    let radial = if dist > 1e-12 {
        d / dist
    } else {
        perpendicular(&pr.tangent, &V3::z())
    };
    let kappa_c = if Tube::in_guide(pr.s) {
        0.0
    } else {
        -tube.curvature_at(pr.s, CURVATURE_SPAN).dot(&radial)
    };
    let slope =
        (tube.radius(pr.s + SLOPE_SPAN) - tube.radius(pr.s - SLOPE_SPAN)) / (2.0 * SLOPE_SPAN);
    let phi = (tube.radius(pr.s) - r) - dist;
    let grad = pr.tangent * (slope / (1.0 + kappa_c * dist).max(1e-3)) - radial;
    let g_norm = grad.norm();
    let nrm = -grad / g_norm;
    let t1 = perpendicular(&nrm, &pr.tangent);
    let t2 = nrm.cross(&t1);
    (
        nrm,
        t1,
        t2,
        phi / g_norm,
        dist,
        pr.s,
        pr.segment,
        kappa_c,
        pr.param,
    )
}

/// Roll coupling of a slot with normal `n` and tangents `t1`, `t2`.
fn roll_rows(
    layout: &Layout,
    sl: usize,
    tangents: &[V3],
    radius: f64,
    n: &V3,
    t1: &V3,
    t2: &V3,
) -> [[f64; 2]; 2] {
    let s = &layout.slots[sl];
    let mut out = [[0.0; 2]; 2];
    if s.n_rolls == 0 {
        return out;
    }
    let a = axis_at(tangents, s.kind);
    let axn = a.cross(n) * radius;
    let (c1, c2) = (axn.dot(t1), axn.dot(t2));
    for k in 0..s.n_rolls {
        out[0][k] = s.roll_w[k] * c1;
        out[1][k] = s.roll_w[k] * c2;
    }
    out
}

/// Fills the wall part of a slot's geometry from its frame (normal, tangents, gap, distance
/// from the centreline, arc length) at sample point `k`.
fn set_wall(
    g: &mut SlotGeom,
    inp: &GeometryInputs<'_>,
    sl: usize,
    k: usize,
    frame: (V3, V3, V3, f64, f64, f64, f64),
) {
    let (nrm, t1, t2, gap, dist, s, kappa_c) = frame;
    g.n = nrm;
    g.t1 = t1;
    g.t2 = t2;
    g.gap = gap;
    g.rho = dist;
    g.s = s;
    g.kappa_c = kappa_c;
    g.inside = !Tube::in_guide(s);
    let (w, dw) = inp.tube.wall_weight(s);
    let memory = &inp.memory[sl];
    g.law = SlotLaw::blended(inp.contact, inp.lengths[k], inp.sliding[sl], w, memory, gap);
    g.blend_force = if gap < 0.0 && dw != 0.0 {
        // ∇s ≈ the centreline tangent, projected off the normal.
        if g.law.nonlinear.is_none() {
            let dk_ds = SlotLaw::blend_slope(inp.contact, inp.lengths[k]) * dw;
            t1 * (-0.5 * dk_ds * gap * gap)
        } else {
            let du_dw = SlotLaw::blend_potential_slope(inp.contact, inp.lengths[k], memory, gap);
            t1 * (-du_dw * dw)
        }
    } else {
        V3::zeros()
    };
    g.roll = roll_rows(
        inp.layout,
        sl,
        inp.tangents,
        inp.model.radius,
        &nrm,
        &t1,
        &t2,
    );
    g.live = g.gap < FAR_GAP;
}

/// The speed [m/s] of the candidate test's gap margin: a slot whose gap is below this speed
/// times the scenario's internal step ([`candidate_gap`]) is always in the step's program,
/// as if it could approach the wall at this speed beyond what its last relative velocity
/// predicts. Further away, a slot is in the program only if [`APPROACH_SAFETY`] times its
/// relative velocity of the last step would violate its cone (u_n − μ‖u_t‖ below the law's
/// target normal velocity v̂_n(φ)).
///
/// This only decides what is *tried*: after every solve, [`excluded_slot_violates`] checks
/// each left-out slot against its cone, and a violated one is added and the program solved
/// again, so the accepted solution is the solution of the program with every slot (to the
/// solver's tolerance). Not a physical parameter: results do not depend on it beyond the
/// solver's tolerance. It trades the size of the program against the re-solves.
///
/// The margin was a fixed gap of 0.4 mm, chosen on the adult colonoscopy (internal step 20
/// ms), where it equals 2 cm/s × 20 ms, so that case is unchanged. Measured there (`ves
/// run`, before the program's normalization): 0.2 mm and a factor 2 left 40 re-solves in
/// ~2400 steps (p99 step time 1.88 × median), 0.3 mm and 2 left 25 (1.81 ×), 0.4 mm and 3
/// left 6 (1.27 ×, median +2 % over 0.2 mm); without the friction term in the test, 1 mm left
/// none at a 7 % larger median. A fixed 0.4 mm is a margin of 0.4 m/s at a 1 ms step: there
/// it posed 79 cones per step for 47 contacts (the step bench's 60-segment scope held in a 10
/// mm lumen) and 44 on average in `validation/bench/mujoco_scene.toml`. Scaled with the step,
/// 49 and 20.9 are posed, with 0 re-solves in 300 steps and 2 in 3500, and the median step
/// time is 0.74 and 0.75 of the fixed margin's (three alternating runs of each build).
pub const CANDIDATE_APPROACH_SPEED: f64 = 0.02;

/// The candidate test's gap margin [m] for a scenario with internal step `h`:
/// [`CANDIDATE_APPROACH_SPEED`] × `h` (0.4 mm at 20 ms, 0.1 mm at 5 ms, 20 µm at 1 ms).
#[inline]
#[must_use]
pub fn candidate_gap(h: f64) -> f64 {
    CANDIDATE_APPROACH_SPEED * h
}

/// The candidate test's gap margin [m] in the rate problem (model exchange's derivatives),
/// which has no step: the former fixed margin, so that the posed set, and with it the rates
/// to the solver's tolerance, does not depend on the scenario's `internal_step`.
pub const RATE_CANDIDATE_GAP: f64 = 4e-4;

/// Factor on a slot's last relative velocity in the candidate test ([`is_candidate`]).
pub const APPROACH_SAFETY: f64 = 3.0;

/// Whether slot geometry `g` goes into the step's program to begin with, given its relative
/// velocity at the start of the step (normal `u_n`, positive away from the wall, and the
/// tangential speed `u_t`), the step `h` and the gap margin `margin` ([`candidate_gap`] of
/// the scenario's internal step in a step, [`RATE_CANDIDATE_GAP`] in the rate problem).
#[must_use]
pub fn is_candidate(g: &SlotGeom, u_n: f64, u_t: f64, h: f64, margin: f64) -> bool {
    g.live
        && (g.gap < margin
            || APPROACH_SAFETY * (u_n - g.law.mu * u_t) < g.law.target_normal_velocity(g.gap, h))
}

/// Whether a slot left out of the program is violated by the solution: with zero impulse its
/// cone asks u_n − v̂_n ≥ μ‖u_t‖ of the relative velocity (u_n, u_t1, u_t2). If it holds for
/// every left-out slot, the solution with their impulses at zero satisfies every optimality
/// condition of the full program (they are feasible, and zero impulses are complementary to
/// any slack), so it is that program's solution.
#[must_use]
pub fn excluded_slot_violates(g: &SlotGeom, u_n: f64, u_t1: f64, u_t2: f64) -> bool {
    u_n - g.vhat_n < g.law.mu * u_t1.hypot(u_t2)
}

/// Geometry of every slot at the start of the step; updates each sample point's warm-start
/// segment.
pub fn update_geometry(inp: &GeometryInputs<'_>, proj_segment: &mut [usize], out: &mut [SlotGeom]) {
    let n = inp.model.n_seg;
    let r = inp.model.radius;
    let tube = inp.tube;
    for sl in 0..out.len() {
        let kind = inp.layout.slots[sl].kind;
        let mut g = SlotGeom::default();
        match kind {
            SlotKind::Node(i) => {
                let k = point_index(kind, n);
                let p = inp.x[i];
                let (nrm, t1, t2, gap, dist, s, seg, kc, param) =
                    wall_frame(tube, r, &p, proj_segment[k]);
                proj_segment[k] = seg;
                g.point = p;
                g.w = [1.0, 0.0];
                set_wall(&mut g, inp, sl, k, (nrm, t1, t2, gap, dist, s, kc));
                if let Some(b) = inp.body {
                    (g.cn, g.cw, g.ceta) = colon_coupling(b, seg, param, g.gap);
                }
            }
            SlotKind::Segment(j) => {
                let k = point_index(kind, n);
                let xi = 0.5;
                let p = inp.x[j] + (inp.x[j + 1] - inp.x[j]) * xi;
                let (nrm, t1, t2, gap, dist, s, seg, kc, param) =
                    wall_frame(tube, r, &p, proj_segment[k]);
                proj_segment[k] = seg;
                g.point = p;
                g.xi = xi;
                g.w = [1.0 - xi, xi];
                set_wall(&mut g, inp, sl, k, (nrm, t1, t2, gap, dist, s, kc));
                if let Some(b) = inp.body {
                    (g.cn, g.cw, g.ceta) = colon_coupling(b, seg, param, g.gap);
                }
            }
            SlotKind::Cap => {
                // Flat plane at the end of the centreline against the tip node.
                let x = inp.x[n];
                let s_end = tube.s_end();
                let (c_end, t_end) = tube.point_at(s_end);
                let s_tip = tube.project_from(&x, proj_segment[n]).s;
                g.point = x;
                g.w = [1.0, 0.0];
                g.n = t_end;
                g.t1 = perpendicular(&t_end, &V3::z());
                g.t2 = t_end.cross(&g.t1);
                g.s = s_end;
                g.inside = true;
                let reach = tube.radius(s_end) + r + CAP_ACTIVE_MARGIN * r;
                if s_tip > s_end - reach {
                    g.gap = (c_end - x).dot(&t_end) - r;
                    g.live = true;
                } else {
                    g.gap = FAR_GAP;
                    g.live = false;
                }
                // The cap moves with the colon's last node.
                if let Some(b) = inp.body {
                    let last = b.n_el;
                    if g.live {
                        g.cn = [last, NONE];
                        g.cw = [1.0, 0.0];
                    }
                }
                g.law = SlotLaw::cap(inp.contact, inp.sliding[sl], &inp.memory[sl], g.gap);
            }
        }
        if g.gap > FAR_GAP {
            g.gap = FAR_GAP;
        }
        out[sl] = g;
    }
}

/// Adds the wall-curvature stiffness h² Jᵀ(c₂ t₂t₂ᵀ + c₁ t₁t₁ᵀ)J of every penetrating wall
/// slot to `h_nz` (see [`SlotLaw::curvature_stiffness`]); J is the slot's stencil, so a
/// midpoint couples the blocks of its two nodes by its lever ratios.
pub fn add_curvature_stiffness(layout: &Layout, slots: &[SlotGeom], h: f64, h_nz: &mut [f64]) {
    for (sl, g) in slots.iter().enumerate() {
        let s = &layout.slots[sl];
        if s.kind == SlotKind::Cap || !g.live {
            continue;
        }
        let (c2, c1) = g.law.curvature_stiffness(g.gap, g.rho, g.kappa_c);
        if c1 == 0.0 && c2 == 0.0 {
            continue;
        }
        let tt = g.t2 * g.t2.transpose() * c2 + g.t1 * g.t1.transpose() * c1;
        for a in 0..s.n_nodes {
            for b in 0..s.n_nodes {
                if s.nodes[a] > s.nodes[b] {
                    continue;
                }
                let w = h * h * g.w[a] * g.w[b];
                let idx = &s.h_idx[a][b];
                for r in 0..3 {
                    for q in 0..3 {
                        let id = idx[3 * r + q];
                        if id != NONE {
                            h_nz[id] += w * tt[(r, q)];
                        }
                    }
                }
            }
        }
    }
}

/// Adds each slot's [`SlotGeom::blend_force`] to the generalized forces `f` (by the lever
/// ratios of its contact point).
pub fn add_blend_forces(layout: &Layout, slots: &[SlotGeom], f: &mut [f64]) {
    for (sl, g) in slots.iter().enumerate() {
        if g.blend_force == V3::zeros() {
            continue;
        }
        let s = &layout.slots[sl];
        for a in 0..s.n_nodes {
            let k = xdof(s.nodes[a]);
            for c in 0..3 {
                f[k + c] += g.w[a] * g.blend_force[c];
            }
        }
    }
}

/// Wall energy stored in the slots' springs, the potential of each slot's law (½ k φ² for
/// the linear law) over penetrating slots [J].
#[must_use]
pub fn wall_energy(slots: &[SlotGeom]) -> f64 {
    let mut wall = 0.0;
    for g in slots {
        if g.gap < 0.0 {
            wall += g.law.potential(g.gap);
        }
    }
    wall
}

/// Re-poses wall contacts whose end-of-step point (p + h u) penetrates the wall deeper than
/// the linearized gap predicted (by more than 10% of the clearance and 10 µm): the contact
/// is re-posed along the wall normal at the end-of-step point, with the gap of the linear
/// model through that point. The start-of-step normal of a point near the centreline is
/// ill-defined (it may point away from where the step takes the point); the wall-curvature
/// stiffness does not cover that case. Returns how many changed.
#[allow(clippy::too_many_arguments)]
pub fn refine_normals(
    tube: &Tube,
    model: &ScopeModel,
    layout: &Layout,
    tangents: &[V3],
    v: &[f64],
    proj_segment: &[usize],
    h: f64,
    slots: &mut [SlotGeom],
) -> usize {
    let r = model.radius;
    let n = model.n_seg;
    let mut changed = 0;
    for (sl, geo) in slots.iter_mut().enumerate() {
        let kind = layout.slots[sl].kind;
        if kind == SlotKind::Cap {
            continue;
        }
        let g = *geo;
        let hint = proj_segment[point_index(kind, n)];
        let ui = point_velocity(layout, sl, &g, v);
        let x0 = g.point;
        let x1 = x0 + ui * h;
        let (n1, t1, t2, gap1, dist1, s1, _, kc1, _) = wall_frame(tube, r, &x1, hint);
        let clearance = tube.radius(s1) - r;
        let lin_gap = g.gap + h * (-g.n.dot(&ui));
        if gap1 < 0.0 && gap1 < lin_gap - (0.1 * clearance).max(1e-5) && dist1 > 1e-12 {
            if n1.dot(&g.n) > 0.9999 {
                continue;
            }
            geo.roll = roll_rows(layout, sl, tangents, r, &n1, &t1, &t2);
            geo.n = n1;
            geo.t1 = t1;
            geo.t2 = t2;
            geo.gap = gap1 + n1.dot(&(x1 - x0));
            geo.kappa_c = kc1;
            geo.live = true;
            changed += 1;
        }
    }
    changed
}
