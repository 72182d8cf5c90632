//! The second source document's closed-form poke estimate, used to build target curves.
//!
//! A beam of span L, simply supported at both ends, is poked to a deflection w at distance a
//! from one support (b = L − a from the other). The document's formula is lost in the text
//! we have; what it names is rebuilt here: the transverse force is the point load that
//! bends the simply supported beam to w at a, plus the transverse component of the axial
//! force from the stretched length,
//!
//! ```text
//!  F(w) = 3 E I L w / (a² b²)                               bending (simply supported, load at a)
//!       + E A (L′ − L)/L · (w/√(a² + w²) + w/√(b² + w²))    stretch, L′ = √(a² + w²) + √(b² + w²)
//!  I = π (D⁴ − d⁴)/64,  A = π (D² − d²)/4                   ring section, D outer, d inner diameter
//!  R₁ = F b/L,  R₂ = F a/L                                  the reactions on the two nodes
//! ```
//!
//! with E the wall's Young's modulus (the slope of its stress–stretch curve). The poker
//! presses on tissue of a local indentation stiffness k in series with the beam, so a
//! total indentation δ splits as δ = w + F(w)/k (solved for w by bisection; F is increasing
//! in w).

use std::f64::consts::PI;
use std::fmt::Write;

/// The colon wall as a beam of ring cross-section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallBeam {
    /// Young's modulus E [Pa].
    pub modulus: f64,
    /// Outer diameter D [m].
    pub outer_diameter: f64,
    /// Inner diameter d [m].
    pub inner_diameter: f64,
}

impl WallBeam {
    /// Second moment of area of the ring I = π (D⁴ − d⁴)/64 [m⁴].
    #[must_use]
    pub fn second_moment(&self) -> f64 {
        PI * (self.outer_diameter.powi(4) - self.inner_diameter.powi(4)) / 64.0
    }
    /// Cross-section area A = π (D² − d²)/4 [m²].
    #[must_use]
    pub fn area(&self) -> f64 {
        PI * (self.outer_diameter.powi(2) - self.inner_diameter.powi(2)) / 4.0
    }
    /// Flexural rigidity E I [N·m²].
    #[must_use]
    pub fn bending_stiffness(&self) -> f64 {
        self.modulus * self.second_moment()
    }
    /// Axial rigidity E A [N].
    #[must_use]
    pub fn axial_stiffness(&self) -> f64 {
        self.modulus * self.area()
    }
}

/// Transverse force [N] that deflects a simply supported beam (rigidities `ei` [N·m²], `ea`
/// [N], span `span` [m]) by `w` [m] at distance `a` [m] from the first support.
#[must_use]
pub fn beam_force(ei: f64, ea: f64, span: f64, a: f64, w: f64) -> f64 {
    let b = span - a;
    let bend = 3.0 * ei * span * w / (a * a * b * b);
    let (la, lb) = ((a * a + w * w).sqrt(), (b * b + w * w).sqrt());
    let tension = ea * (la + lb - span) / span;
    bend + tension * (w / la + w / lb)
}

/// The reactions on the two supports (nodes) of a point force `f` at `a` on a span: (f b/L,
/// f a/L).
#[must_use]
pub fn support_reactions(f: f64, span: f64, a: f64) -> (f64, f64) {
    (f * (span - a) / span, f * a / span)
}

/// The poke force [N] at total indentation `delta` [m]: the beam of [`beam_force`] in series
/// with a local contact stiffness `k_local` [N/m] (δ = w + F(w)/k).
#[must_use]
pub fn poke_force(ei: f64, ea: f64, k_local: f64, span: f64, a: f64, delta: f64) -> f64 {
    if delta <= 0.0 {
        return 0.0;
    }
    let g = |w: f64| w + beam_force(ei, ea, span, a, w) / k_local - delta;
    let (mut lo, mut hi) = (0.0, delta);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
        if hi - lo <= 1e-15 * delta {
            break;
        }
    }
    let w = 0.5 * (lo + hi);
    beam_force(ei, ea, span, a, w)
}

/// A target curve set built from literature values: the wall beam of [`WallBeam`] in series
/// with a local indentation stiffness, poked at several positions.
#[derive(Debug, Clone, PartialEq)]
pub struct LiteratureTarget {
    pub wall: WallBeam,
    /// Local tissue indentation stiffness k [N/m].
    pub local_stiffness: f64,
    /// Span L [m] between the simple supports (the poke rig's `rig.span`).
    pub span: f64,
    /// Poke positions as fractions a/L.
    pub positions: Vec<f64>,
    /// Largest indentation [m].
    pub max_indentation: f64,
    /// Indentations per position (equally spaced from max/points to max).
    pub points: usize,
}

impl LiteratureTarget {
    /// The shipped target (`validation/calibration/colon_wall_target.csv`): E = 1.5 MPa (wall
    /// modulus 0.6–5 MPa, Christensen et al. 2015, Massalou et al. 2019; middle of the 1–2 MPa
    /// of low strain rates), the sigmoid-like ring of the second source document's table 3
    /// (inner diameter 30 mm, wall 2 mm: D = 34 mm, d = 30 mm), local indentation stiffness
    /// 1.5 N/mm (0.7–2.4 N/mm, Johnson et al. 2019, porcine), span 0.25 m poked at 30 % and
    /// 50 % of it, to 25 mm in 10 steps.
    #[must_use]
    pub fn literature() -> LiteratureTarget {
        LiteratureTarget {
            wall: WallBeam {
                modulus: 1.5e6,
                outer_diameter: 0.034,
                inner_diameter: 0.030,
            },
            local_stiffness: 1500.0,
            span: 0.25,
            positions: vec![0.3, 0.5],
            max_indentation: 0.025,
            points: 10,
        }
    }

    /// Rows (indentation [m], force [N], position a/L).
    #[must_use]
    pub fn rows(&self) -> Vec<(f64, f64, f64)> {
        let (ei, ea) = (self.wall.bending_stiffness(), self.wall.axial_stiffness());
        let mut rows = Vec::new();
        for &frac in &self.positions {
            for k in 1..=self.points {
                let d = self.max_indentation * k as f64 / self.points as f64;
                let f = poke_force(ei, ea, self.local_stiffness, self.span, frac * self.span, d);
                rows.push((d, f, frac));
            }
        }
        rows
    }

    /// The target CSV with its provenance in a comment header.
    #[must_use]
    pub fn to_csv(&self) -> String {
        let w = &self.wall;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# Poke target for `ves calibrate`: force against indentation of a colon wall span,\n\
             # simply supported, poked at a = position x span; the second source document's\n\
             # closed form (Gupta and Agarwal 2019, \"Adjusting model parameters\"): bending of the\n\
             # simply supported beam under a point load at a plus the transverse part of the\n\
             # axial force from the stretched length sqrt(a^2+w^2) + sqrt(b^2+w^2), in series\n\
             # with the tissue's local indentation stiffness (ves_validation::calibrate::closed_form).\n\
             #\n\
             # E = {:e} Pa: colon wall modulus 0.6-5 MPa (Christensen et al. 2015; Massalou et al.\n\
             #   2019), the middle of the 1-2 MPa measured at low strain rates\n\
             # D = {} m, d = {} m: ring section of the document's table 3 (inner diameter 30 mm,\n\
             #   wall 2 mm; sigmoid-like); I = {:.6e} m^4, A = {:.6e} m^2,\n\
             #   EI = {:.6e} N m^2, EA = {:.6e} N\n\
             # k = {:e} N/m: local tissue indentation stiffness 0.7-2.4 N/mm (Johnson et al. 2019,\n\
             #   porcine colon)\n\
             # span = {} m, positions a/span = {:?}, indentations {} .. {} m in {} steps\n\
             # Regenerate: ves calibrate-target validation/calibration/colon_wall_target.csv",
            w.modulus,
            w.outer_diameter,
            w.inner_diameter,
            w.second_moment(),
            w.area(),
            w.bending_stiffness(),
            w.axial_stiffness(),
            self.local_stiffness,
            self.span,
            self.positions,
            self.max_indentation / self.points as f64,
            self.max_indentation,
            self.points,
        );
        s.push_str("indentation_m,force_n,position_fraction\n");
        for (d, f, p) in self.rows() {
            let _ = writeln!(s, "{d:.6e},{f:.9e},{p}");
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Small deflection at mid-span: the bending term alone, P = 48 EI w / L³.
    #[test]
    fn small_deflection_is_the_simply_supported_point_load() {
        let (ei, l, w) = (0.04, 0.25, 1e-6);
        let f = beam_force(ei, 0.0, l, 0.5 * l, w);
        assert!((f - 48.0 * ei * w / l.powi(3)).abs() < 1e-12 * f);
        // The stretch adds EA (L′ − L)/L · 2w/√(a²+w²) ≈ 8 EA w³ / L³ at mid-span.
        let (ea, w) = (300.0, 1e-3);
        let s = beam_force(0.0, ea, l, 0.5 * l, w);
        assert!(
            (s / (8.0 * ea * w.powi(3) / l.powi(3)) - 1.0).abs() < 1e-3,
            "{s}"
        );
    }

    #[test]
    fn series_contact_splits_the_indentation() {
        let (ei, ea, k, l, a) = (0.04, 300.0, 1500.0, 0.25, 0.075);
        let d = 0.02;
        let f = poke_force(ei, ea, k, l, a, d);
        let w = d - f / k;
        assert!((beam_force(ei, ea, l, a, w) - f).abs() < 1e-9 * f);
        let (r1, r2) = support_reactions(f, l, a);
        assert!((r1 + r2 - f).abs() < 1e-12 && (r1 / r2 - (l - a) / a).abs() < 1e-12);
    }
}
