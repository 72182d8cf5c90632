//! The contact law: the single home of the wall's stiffness, damping and friction.
//!
//! The wall is a spring–damper (VES eq. 8) with Coulomb friction (eqs. 10–11), given **per
//! metre of scope**: K′ [N/m²] and D′ [N·s/m²]. A contact slot stands for a tributary length
//! ℓ_s of scope (a quarter of each adjacent segment for a node, half its segment for a
//! segment's midpoint) and gets K = K′ ℓ_s, D = D′ ℓ_s, so the force per unit length of a
//! penetration δ is K′ δ whatever the discretization. The cecum cap is a point contact of
//! the tip's end face with its own K [N/m] and D [N·s/m].
//!
//! In the step's conic program the spring–damper becomes the normal compliance of the slot's
//! impulse:
//!
//! ```text
//!  τ_d = D / K                             relaxation time of the wall
//!  R_n = 1 / (h K (h + τ_d))                normal compliance of the impulse
//!  v̂_n = −φ / (h + τ_d)                     target normal velocity (φ the signed gap)
//! ```
//!
//! so that, in contact, γ_n = h (K (−φ − h u_n) − D u_n): the spring–damper evaluated at the
//! end of the step. Friction uses μ_s while a contact sticks and μ_d once it slides.
//! Outside the body the scope runs in a frictionless guide of its own per-length stiffness.

use crate::scenario::ContactSpec;

/// Smallest relaxation time given to the guide [s] (keeps its compliance finite when the
/// wall has no damping).
const GUIDE_MIN_RELAXATION: f64 = 1e-3;

/// The law acting in one contact slot during a step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SlotLaw {
    /// Stiffness [N/m].
    pub k: f64,
    /// Damping [N·s/m].
    pub d: f64,
    /// Friction coefficient of the step.
    pub mu: f64,
}

impl SlotLaw {
    /// The colon wall along `length` of scope (the slot's tributary length): the per-length
    /// stiffness and damping times the length; μ_d if the slot slid in the previous step, μ_s
    /// otherwise.
    #[must_use]
    pub fn wall(c: &ContactSpec, length: f64, sliding: bool) -> SlotLaw {
        SlotLaw {
            k: c.wall_stiffness * length,
            d: c.wall_damping * length,
            mu: if sliding { c.mu_kinetic } else { c.mu_static },
        }
    }

    /// The cecum cap against the tip's end face: a point contact of its own stiffness and
    /// damping, with the wall's friction.
    #[must_use]
    pub fn cap(c: &ContactSpec, sliding: bool) -> SlotLaw {
        SlotLaw {
            k: c.cap_stiffness,
            d: c.cap_damping,
            mu: if sliding { c.mu_kinetic } else { c.mu_static },
        }
    }

    /// The frictionless guide outside the body along `length` of scope; its damping keeps the
    /// wall's relaxation time (at least [`GUIDE_MIN_RELAXATION`]).
    #[must_use]
    pub fn guide(c: &ContactSpec, length: f64) -> SlotLaw {
        let tau_d = c.wall_damping / c.wall_stiffness;
        let k = c.guide_stiffness * length;
        SlotLaw {
            k,
            d: k * tau_d.max(GUIDE_MIN_RELAXATION),
            mu: 0.0,
        }
    }

    /// The law at weight `w` between the guide (0) and the colon wall (1) — the anal funnel
    /// (see [`crate::colon::Tube::wall_weight`]): stiffness, damping and friction blended
    /// linearly, so a point in contact sliding through the funnel sees a continuous law.
    #[must_use]
    pub fn blended(c: &ContactSpec, length: f64, sliding: bool, w: f64) -> SlotLaw {
        if w <= 0.0 {
            return SlotLaw::guide(c, length);
        }
        let wall = SlotLaw::wall(c, length, sliding);
        if w >= 1.0 {
            return wall;
        }
        let guide = SlotLaw::guide(c, length);
        SlotLaw {
            k: guide.k + w * (wall.k - guide.k),
            d: guide.d + w * (wall.d - guide.d),
            mu: w * wall.mu,
        }
    }

    /// dK/dw of [`Self::blended`] along `length` of scope [N/m per unit weight]: with the
    /// weight's slope it gives the axial force −½ (dK/ds) φ² that a stiffness varying along
    /// the tube exerts on a penetrating point (the rest of ∇(½ K(s) φ²)).
    #[must_use]
    pub fn blend_slope(c: &ContactSpec, length: f64) -> f64 {
        (c.wall_stiffness - c.guide_stiffness) * length
    }

    /// Relaxation time τ = D/K [s].
    #[inline]
    #[must_use]
    pub fn relaxation_time(&self) -> f64 {
        self.d / self.k
    }

    /// Normal compliance of the impulse at the start-of-step gap φ, R_n = 1 / (h K (h + τ)).
    #[inline]
    #[must_use]
    pub fn normal_compliance(&self, _gap: f64, h: f64) -> f64 {
        let tau = self.relaxation_time();
        1.0 / (h * self.k * (h + tau))
    }

    /// Tangential compliance R_t of the slot's impulse, given the step's regularization
    /// `regularization` (σ_reg times the Delassus estimate).
    #[inline]
    #[must_use]
    pub fn tangential_compliance(&self, _h: f64, regularization: f64) -> f64 {
        regularization
    }

    /// Stiffness of the step's model of the law at the start-of-step gap φ [N/m] (what the
    /// implicit step's numerical dissipation ½ h k u_n² is computed with).
    #[inline]
    #[must_use]
    pub fn spring_rate(&self, _gap: f64) -> f64 {
        self.k
    }

    /// Damping of the step's model of the law at the start-of-step gap φ [N·s/m].
    #[inline]
    #[must_use]
    pub fn damping_rate(&self, _gap: f64) -> f64 {
        self.d
    }

    /// Elastic part of the normal force at gap φ [N]: K δ, δ = −φ (zero out of contact).
    #[inline]
    #[must_use]
    pub fn elastic_force(&self, gap: f64) -> f64 {
        if gap >= 0.0 {
            0.0
        } else {
            self.k * (-gap)
        }
    }

    /// Potential of the law's elastic force at gap φ [J]: ½ K φ² in contact, zero outside.
    #[inline]
    #[must_use]
    pub fn potential(&self, gap: f64) -> f64 {
        if gap < 0.0 {
            0.5 * self.k * gap * gap
        } else {
            0.0
        }
    }

    /// Target normal velocity v̂_n = −φ/(h + τ) for a signed gap φ.
    #[inline]
    #[must_use]
    pub fn target_normal_velocity(&self, gap: f64, h: f64) -> f64 {
        let tau = self.relaxation_time();
        -gap / (h + tau)
    }

    /// Normal force of the law at penetration δ = −φ and penetration rate δ̇ [N] (zero when
    /// not in contact): K δ + D δ̇, never pulling.
    #[must_use]
    pub fn normal_force(&self, gap: f64, gap_rate: f64) -> f64 {
        if gap >= 0.0 {
            0.0
        } else {
            (self.k * (-gap) - self.d * gap_rate).max(0.0)
        }
    }

    /// Stiffnesses of the wall force against tangential motion of a penetrating contact
    /// point [N/m], (circumferential t₂, axial t₁): the curvature part K φ ∇²φ of the wall
    /// energy's Hessian ∇²(½ K φ²) = K (∇φ∇φᵀ + φ ∇²φ). For a point at distance ρ from a
    /// centreline of curvature κ, ∇²φ = −t₂t₂ᵀ/ρ − κc/(1 + κρc) t₁t₁ᵀ with c = −n·N (1 on the
    /// outer side of a bend, −1 on the inner side; N towards the centre of curvature).
    /// Posing each contact as a flat wall along its start-of-step normal drops this term;
    /// adding its positive semidefinite part (the circumferential term always, the axial term
    /// on the outer side of a bend, where the wall curves around the point) keeps the step's
    /// quadratic model of the wall energy from underestimating it. Zero out of contact.
    #[must_use]
    pub fn curvature_stiffness(&self, gap: f64, rho: f64, kappa_c: f64) -> (f64, f64) {
        if gap >= 0.0 {
            return (0.0, 0.0);
        }
        let force = self.elastic_force(gap);
        let circ = if rho > 0.0 { force / rho } else { 0.0 };
        let axial = if kappa_c > 0.0 {
            force * kappa_c / (1.0 + kappa_c * rho)
        } else {
            0.0
        };
        (circ, axial)
    }
}
