//! The colon: a viscoelastic tube around a centreline (eq. 5) with radius R = φ(s) (eq. 6),
//! entered through a straight frictionless guide, closed at the far end by a flat cap.
//!
//! The centreline is held as a polyline with an arc-length table. Arc length `s` is measured
//! from the anus (s = 0); the guide occupies `s < 0` along the backward extension of the
//! initial tangent, so the whole scope — the part outside the body included — always lies in
//! one tube and no length ever "pops" into the colon.
//!
//! Nearest-point search (the contact judgement of eqs. 8–9) is *local*: each scope node keeps
//! the polyline segment it projected to at the previous step and walks from there to the
//! nearest local minimum of the distance. A colon folding back on itself (sigmoid, flexures)
//! therefore never snaps a contact to the wrong, geometrically close but topologically far,
//! segment.

use nalgebra::Vector3;

use crate::scenario::{CentrelineSpec, ColonSpec, RadiusSpec};

type V3 = Vector3<f64>;

/// Projection of a point on the centreline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Polyline segment index.
    pub segment: usize,
    /// Arc length of the foot point [m].
    pub s: f64,
    /// Foot point on the centreline.
    pub foot: V3,
    /// Unit centreline tangent at the foot point.
    pub tangent: V3,
    /// Parameter of the foot point on the polyline segment (0 at its start, 1 at its end;
    /// beyond [0, 1] only on the guide's and the last segment's extensions).
    pub param: f64,
}

/// The tube: guide (s < 0) + colon (0 ≤ s ≤ s_end).
#[derive(Debug, Clone)]
pub struct Tube {
    pts: Vec<V3>,
    s: Vec<f64>,
    radius: RadiusSpec,
    guide_radius: f64,
    funnel_length: f64,
    cap: bool,
    /// The colon's vertices move (deformable colon): `s` holds their material arc lengths.
    moving: bool,
    /// Insertion axis (unit initial tangent of the centreline).
    pub axis: V3,
}

fn v(p: &[f64; 3]) -> V3 {
    V3::new(p[0], p[1], p[2])
}

/// Length of a centreline as the tube samples it [m]; `None` for an anatomy file not yet
/// resolved.
#[must_use]
pub fn centreline_length(spec: &CentrelineSpec, ds: f64) -> Option<f64> {
    let pts = sample_centreline(spec, ds);
    (pts.len() >= 2).then(|| pts.windows(2).map(|w| (w[1] - w[0]).norm()).sum())
}

/// Samples a centreline spec into a polyline starting at its first point (empty for an
/// unresolved anatomy file).
fn sample_centreline(spec: &CentrelineSpec, ds: f64) -> Vec<V3> {
    let n_for = |len: f64| ((len / ds).ceil() as usize).max(1);
    let mut pts: Vec<V3> = Vec::new();
    let push = |p: V3, pts: &mut Vec<V3>| {
        if pts.last().is_none_or(|q| (p - q).norm() > 1e-12) {
            pts.push(p);
        }
    };
    match spec {
        CentrelineSpec::Straight { length } => {
            push(V3::zeros(), &mut pts);
            push(V3::new(*length, 0.0, 0.0), &mut pts);
        }
        CentrelineSpec::CubicParabola {
            length_x,
            coefficient,
            tail,
        } => {
            // Sample by x, finely enough for the arc length: ds / sqrt(1 + y'^2) spacing is
            // approximated by the max slope.
            let slope = 3.0 * coefficient.abs() * length_x * length_x;
            let n = n_for(length_x * (1.0 + slope * slope).sqrt());
            for k in 0..=n {
                let x = length_x * k as f64 / n as f64;
                push(V3::new(x, coefficient * x * x * x, 0.0), &mut pts);
            }
            if *tail > 0.0 {
                let t = V3::new(1.0, 3.0 * coefficient * length_x * length_x, 0.0).normalize();
                let end = *pts.last().unwrap();
                push(end + t * *tail, &mut pts);
            }
        }
        CentrelineSpec::Polyline { points } => {
            for p in points {
                push(v(p), &mut pts);
            }
        }
        CentrelineSpec::Spline { points } => {
            let p: Vec<V3> = points.iter().map(v).collect();
            if p.len() == 2 {
                push(p[0], &mut pts);
                push(p[1], &mut pts);
            } else {
                // Centripetal Catmull–Rom with mirrored end points.
                let m = p.len();
                let get = |i: isize| -> V3 {
                    if i < 0 {
                        p[0] * 2.0 - p[1]
                    } else if i as usize >= m {
                        p[m - 1] * 2.0 - p[m - 2]
                    } else {
                        p[i as usize]
                    }
                };
                for i in 0..m - 1 {
                    let (p0, p1, p2, p3) = (
                        get(i as isize - 1),
                        get(i as isize),
                        get(i as isize + 1),
                        get(i as isize + 2),
                    );
                    let tj = |a: V3, b: V3| (b - a).norm().sqrt().max(1e-9);
                    let t0 = 0.0;
                    let t1 = t0 + tj(p0, p1);
                    let t2 = t1 + tj(p1, p2);
                    let t3 = t2 + tj(p2, p3);
                    let n = n_for((p2 - p1).norm() * 1.2);
                    for k in 0..=n {
                        let t = t1 + (t2 - t1) * k as f64 / n as f64;
                        let a1 = p0 * ((t1 - t) / (t1 - t0)) + p1 * ((t - t0) / (t1 - t0));
                        let a2 = p1 * ((t2 - t) / (t2 - t1)) + p2 * ((t - t1) / (t2 - t1));
                        let a3 = p2 * ((t3 - t) / (t3 - t2)) + p3 * ((t - t2) / (t3 - t2));
                        let b1 = a1 * ((t2 - t) / (t2 - t0)) + a2 * ((t - t0) / (t2 - t0));
                        let b2 = a2 * ((t3 - t) / (t3 - t1)) + a3 * ((t - t1) / (t3 - t1));
                        let c = b1 * ((t2 - t) / (t2 - t1)) + b2 * ((t - t1) / (t2 - t1));
                        push(c, &mut pts);
                    }
                }
            }
        }
        CentrelineSpec::Arc {
            lead,
            radius,
            angle,
            tail,
        } => {
            push(V3::zeros(), &mut pts);
            let start = V3::new(*lead, 0.0, 0.0);
            push(start, &mut pts);
            let sign = angle.signum();
            let centre = start + V3::new(0.0, sign * radius, 0.0);
            let n = n_for(radius * angle.abs());
            for k in 1..=n {
                let a = angle.abs() * k as f64 / n as f64;
                let p = centre + V3::new(radius * a.sin(), -sign * radius * a.cos(), 0.0);
                push(p, &mut pts);
            }
            if *tail > 0.0 {
                let a = angle.abs();
                let t = V3::new(a.cos(), sign * a.sin(), 0.0);
                let end = *pts.last().unwrap();
                push(end + t * *tail, &mut pts);
            }
        }
        CentrelineSpec::Anatomy { .. } => {}
        CentrelineSpec::Helix {
            lead,
            radius,
            pitch,
            turns,
        } => {
            push(V3::zeros(), &mut pts);
            let c = pitch / (2.0 * std::f64::consts::PI);
            let phi_end = 2.0 * std::f64::consts::PI * turns;
            let len = phi_end * (radius * radius + c * c).sqrt();
            let n = n_for(len);
            for k in 0..=n {
                let phi = phi_end * k as f64 / n as f64;
                push(
                    V3::new(
                        lead + c * phi,
                        radius * phi.sin(),
                        radius * (1.0 - phi.cos()),
                    ),
                    &mut pts,
                );
            }
        }
    }
    pts
}

impl Tube {
    /// Builds the tube from a validated colon spec. `scope_radius` sets the guide radius,
    /// `guide_length` how far the guide extends backwards from the anus [m].
    ///
    /// # Panics
    /// On a `kind = "anatomy"` centreline that [`crate::Scenario::resolve_files`] has not
    /// resolved ([`crate::Simulation::new`] refuses those with an error first).
    #[must_use]
    pub fn new(spec: &ColonSpec, scope_radius: f64, guide_length: f64) -> Tube {
        let colon = sample_centreline(&spec.centreline, spec.sample_spacing);
        assert!(
            colon.len() >= 2 && spec.radius != RadiusSpec::Anatomy,
            "Tube::new: an unresolved anatomy file (call Scenario::resolve_files first)"
        );
        let axis = (colon[1] - colon[0]).normalize();
        let origin = colon[0];
        // Guide: straight backward extension, sampled coarsely (it is straight).
        let mut pts = Vec::with_capacity(colon.len() + 2);
        pts.push(origin - axis * guide_length);
        pts.extend(colon.iter().copied());
        let mut s = Vec::with_capacity(pts.len());
        s.push(-guide_length);
        for k in 1..pts.len() {
            let ds = (pts[k] - pts[k - 1]).norm();
            s.push(s[k - 1] + ds);
        }
        // Make s = 0 exactly at the anus.
        s[1] = 0.0;
        for k in 2..pts.len() {
            s[k] = s[k - 1] + (pts[k] - pts[k - 1]).norm();
        }
        Tube {
            pts,
            s,
            radius: spec.radius.clone(),
            guide_radius: scope_radius + spec.guide_clearance,
            funnel_length: spec.funnel_length,
            cap: spec.cap,
            moving: false,
            axis,
        }
    }

    /// The same tube with its colon centreline through the nodes `nodes` (the first at the
    /// anus), whose vertices may then move ([`Self::move_colon_nodes`]) while keeping their
    /// arc lengths as material coordinates (the lumen radius moves with the material).
    #[must_use]
    pub fn with_colon_nodes(&self, nodes: &[V3]) -> Tube {
        let mut pts = Vec::with_capacity(nodes.len() + 1);
        pts.push(self.pts[0]);
        pts.extend_from_slice(nodes);
        let mut s = Vec::with_capacity(pts.len());
        s.push(self.s[0]);
        s.push(0.0);
        for k in 2..pts.len() {
            s.push(s[k - 1] + (pts[k] - pts[k - 1]).norm());
        }
        Tube {
            pts,
            s,
            radius: self.radius.clone(),
            guide_radius: self.guide_radius,
            funnel_length: self.funnel_length,
            cap: self.cap,
            moving: true,
            axis: self.axis,
        }
    }

    /// Moves the colon's vertices (built by [`Self::with_colon_nodes`]) to `nodes`; the guide
    /// stays where it is.
    pub fn move_colon_nodes(&mut self, nodes: &[V3]) {
        debug_assert!(self.moving && nodes.len() + 1 == self.pts.len());
        self.pts[1..].copy_from_slice(nodes);
    }

    /// Arc length of the far end (the cecum) [m].
    #[must_use]
    pub fn s_end(&self) -> f64 {
        *self.s.last().unwrap()
    }

    /// Whether the far end is capped.
    #[must_use]
    pub fn capped(&self) -> bool {
        self.cap
    }

    /// Guide start (most proximal) arc length [m].
    #[must_use]
    pub fn s_start(&self) -> f64 {
        self.s[0]
    }

    /// Number of polyline segments.
    #[must_use]
    pub fn n_segments(&self) -> usize {
        self.pts.len() - 1
    }

    /// Polyline vertices.
    #[must_use]
    pub fn points(&self) -> &[V3] {
        &self.pts
    }

    /// Arc length of every vertex.
    #[must_use]
    pub fn arc_lengths(&self) -> &[f64] {
        &self.s
    }

    /// Lumen radius of the colon itself at arc length `s ≥ 0` (eq. 6).
    #[must_use]
    pub fn colon_radius(&self, s: f64) -> f64 {
        match &self.radius {
            RadiusSpec::Constant { value } => *value,
            RadiusSpec::Anatomy => unreachable!("Tube::new refuses an unresolved anatomy radius"),
            RadiusSpec::Table { s: ss, value } => {
                if s <= ss[0] {
                    return value[0];
                }
                let last = ss.len() - 1;
                if s >= ss[last] {
                    return value[last];
                }
                let k = ss.partition_point(|&x| x <= s) - 1;
                let w = (s - ss[k]) / (ss[k + 1] - ss[k]);
                value[k] + w * (value[k + 1] - value[k])
            }
        }
    }

    /// Tube radius at arc length `s`: guide radius for s < 0, a smooth funnel over
    /// `funnel_length`, then the colon radius.
    #[must_use]
    pub fn radius(&self, s: f64) -> f64 {
        if s <= 0.0 {
            self.guide_radius
        } else if s < self.funnel_length {
            let w = s / self.funnel_length;
            let w = w * w * (3.0 - 2.0 * w);
            let r = self.colon_radius(self.funnel_length);
            self.guide_radius + w * (r - self.guide_radius)
        } else {
            self.colon_radius(s)
        }
    }

    /// Weight w(s) of the colon wall against the guide and its slope dw/ds: 0 in the guide,
    /// rising smoothly (the funnel's smoothstep) to 1 at the end of the anal funnel. The
    /// contact law blends from the guide's to the wall's with it, so that no law changes
    /// abruptly under a point in contact.
    #[must_use]
    pub fn wall_weight(&self, s: f64) -> (f64, f64) {
        if s <= 0.0 {
            (0.0, 0.0)
        } else if s < self.funnel_length {
            let u = s / self.funnel_length;
            (
                u * u * (3.0 - 2.0 * u),
                6.0 * u * (1.0 - u) / self.funnel_length,
            )
        } else {
            (1.0, 0.0)
        }
    }

    /// Whether arc length `s` lies in the guide (outside the body).
    #[must_use]
    pub fn in_guide(s: f64) -> bool {
        s < 0.0
    }

    /// Point and unit tangent at arc length `s` (clamped to the tube, extended straight
    /// beyond the cap).
    #[must_use]
    pub fn point_at(&self, s: f64) -> (V3, V3) {
        let n = self.n_segments();
        let k = if s <= self.s[0] {
            0
        } else if s >= self.s[n] {
            n - 1
        } else {
            self.s
                .partition_point(|&x| x <= s)
                .saturating_sub(1)
                .min(n - 1)
        };
        let a = self.pts[k];
        let b = self.pts[k + 1];
        let len = self.s[k + 1] - self.s[k];
        if self.moving {
            return (a + (b - a) * ((s - self.s[k]) / len), (b - a).normalize());
        }
        let t = (b - a) / len;
        (a + t * (s - self.s[k]), t)
    }

    /// Curvature vector κN of the centreline at arc length `s` [1/m] (N the unit normal
    /// towards the centre of curvature), from the change of the polyline tangent over ±`ds`
    /// (zero in the guide and on straight parts).
    #[must_use]
    pub fn curvature_at(&self, s: f64, ds: f64) -> V3 {
        let (lo, hi) = ((s - ds).max(0.0), (s + ds).min(self.s_end()));
        if hi - lo <= 1e-12 {
            return V3::zeros();
        }
        let (_, ta) = self.point_at(lo);
        let (_, tb) = self.point_at(hi);
        (tb - ta) / (hi - lo)
    }

    /// Segment index containing arc length `s`.
    #[must_use]
    pub fn segment_at(&self, s: f64) -> usize {
        let n = self.n_segments();
        if s <= self.s[0] {
            0
        } else if s >= self.s[n] {
            n - 1
        } else {
            self.s
                .partition_point(|&x| x <= s)
                .saturating_sub(1)
                .min(n - 1)
        }
    }

    /// Squared distance from `x` to polyline segment `k`, and the clamped parameter.
    fn seg_dist2(&self, x: &V3, k: usize) -> (f64, f64) {
        let a = self.pts[k];
        let d = self.pts[k + 1] - a;
        let len2 = d.norm_squared();
        let mut w = (x - a).dot(&d) / len2;
        let n = self.n_segments();
        // The first and last segments extend beyond their ends (guide start, past the cap).
        let lo = if k == 0 { f64::NEG_INFINITY } else { 0.0 };
        let hi = if k == n - 1 { f64::INFINITY } else { 1.0 };
        w = w.clamp(lo, hi);
        ((a + d * w - x).norm_squared(), w)
    }

    /// Local nearest-point search warm-started at segment `hint`: walks along the polyline
    /// while the distance decreases and returns the local minimum.
    #[must_use]
    pub fn project_from(&self, x: &V3, hint: usize) -> Projection {
        let n = self.n_segments();
        let mut k = hint.min(n - 1);
        let (mut best, _) = self.seg_dist2(x, k);
        // Walk towards decreasing distance (strictly, so the walk terminates); a foot point
        // on a shared vertex has equal distance on both sides and either side is correct.
        for _ in 0..n {
            if k + 1 < n {
                let (d, _) = self.seg_dist2(x, k + 1);
                if d < best {
                    k += 1;
                    best = d;
                    continue;
                }
            }
            if k > 0 {
                let (d, _) = self.seg_dist2(x, k - 1);
                if d < best {
                    k -= 1;
                    best = d;
                    continue;
                }
            }
            break;
        }
        let (_, w) = self.seg_dist2(x, k);
        let a = self.pts[k];
        let d = self.pts[k + 1] - a;
        let len = self.s[k + 1] - self.s[k];
        // A moving centreline keeps the material arc lengths of its vertices: its segments'
        // lengths are not their arc-length spans.
        let tangent = if self.moving { d.normalize() } else { d / len };
        Projection {
            segment: k,
            s: self.s[k] + w * len,
            foot: a + d * w,
            tangent,
            param: w,
        }
    }

    /// Global nearest point (brute force); used only for initialisation and tests.
    #[must_use]
    pub fn project_global(&self, x: &V3) -> Projection {
        let mut best = (f64::INFINITY, 0);
        for k in 0..self.n_segments() {
            let (d, _) = self.seg_dist2(x, k);
            if d < best.0 {
                best = (d, k);
            }
        }
        self.project_from(x, best.1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{CentrelineSpec, ColonSpec, RadiusSpec};

    fn spec(c: CentrelineSpec) -> ColonSpec {
        ColonSpec {
            centreline: c,
            radius: RadiusSpec::Constant { value: 0.02 },
            segments: Vec::new(),
            cap: true,
            guide_clearance: 5e-4,
            funnel_length: 0.02,
            sample_spacing: 1e-3,
            body: None,
        }
    }

    #[test]
    fn arc_length_of_arc_is_exact_within_sampling() {
        let t = Tube::new(
            &spec(CentrelineSpec::Arc {
                lead: 0.1,
                radius: 0.1,
                angle: std::f64::consts::PI,
                tail: 0.0,
            }),
            0.006,
            1.0,
        );
        let expect = 0.1 + 0.1 * std::f64::consts::PI;
        assert!((t.s_end() - expect).abs() < 1e-5, "{}", t.s_end());
        assert_eq!(t.s_start(), -1.0);
    }

    #[test]
    fn warm_started_search_does_not_jump_across_a_fold() {
        // A U-turn of radius 3 cm: the two legs are 6 cm apart. A point on the first leg,
        // 4 cm off the axis towards the second leg, is geometrically nearer the second leg
        // but must stay on the first when the search starts there.
        let t = Tube::new(
            &spec(CentrelineSpec::Arc {
                lead: 0.2,
                radius: 0.03,
                angle: std::f64::consts::PI,
                tail: 0.2,
            }),
            0.006,
            0.5,
        );
        let x = V3::new(0.1, 0.04, 0.0);
        let hint = t.segment_at(0.1);
        let local = t.project_from(&x, hint);
        assert!((local.s - 0.1).abs() < 1e-9, "local s = {}", local.s);
        let global = t.project_global(&x);
        assert!(
            global.s > 0.2,
            "global picks the other leg, s = {}",
            global.s
        );
    }

    #[test]
    fn funnel_is_continuous() {
        let t = Tube::new(&spec(CentrelineSpec::Straight { length: 0.5 }), 0.006, 1.0);
        assert!((t.radius(-0.01) - 0.0065).abs() < 1e-12);
        assert!((t.radius(1e-9) - 0.0065).abs() < 1e-6);
        assert!((t.radius(0.02) - 0.02).abs() < 1e-12);
        assert!((t.radius(0.3) - 0.02).abs() < 1e-12);
    }
}
