//! The contact law: the single home of the wall's stiffness, damping and friction.
//!
//! The wall is given **per metre of scope**: K′ and D′. A contact slot stands for a
//! tributary length ℓ_s of scope (a quarter of each adjacent segment for a node, half its
//! segment for a segment's midpoint) and gets K = K′ ℓ_s, D = D′ ℓ_s, so the force per unit
//! length of a penetration δ does not change with the discretization. The cecum cap is a
//! point contact of the tip's end face with its own linear K [N/m] and D [N·s/m]; outside
//! the body the scope runs in a frictionless linear guide of its own per-length stiffness.
//!
//! ## Normal laws (`contact.law`), δ = −φ the penetration, δ̇ its rate
//! ```text
//!  linear               F = K δ + D δ̇                                 (VES eq. 8; default)
//!  hertz                F = K δⁿ                                      (no damping)
//!  kelvin_voigt         F = K δⁿ + D δ̇                                (n = 1: the linear law)
//!  lankarani_nikravesh  F = K δⁿ (1 + 3(1 − c_r²)/4 · δ̇/δ̇⁻)           δ̇⁻ the approach speed
//!  force_field          F = K δ²/(2b) + D s(δ/b) δ̇       for δ ≤ b    s(x) = 3x² − 2x³
//!                       F = K (δ − b/2) + D δ̇              for δ > b
//! ```
//! and F = 0 out of contact; the wall never pulls. For the power laws `wall_stiffness` is K′
//! in N/m^(n+1) per metre of scope. Lankarani and Nikravesh (1990, "A contact force model with
//! hysteresis damping for impact analysis of multibody systems") derive their damping from
//! the energy lost in an impact with coefficient of restitution c_r; δ̇⁻ is the normal
//! approach speed when the contact began, kept per slot in the state ([`SlotMemory`]; at
//! least [`MIN_APPROACH_SPEED`], so a contact that begins at rest is not infinitely damped).
//! The force field is the beam-element report's (Gupta and Agarwal 2019), after Khatait et
//! al. (2013, "Flexible multibody modeling of a surgical instrument inside an endoscope"): a
//! transition band of width b in which the indentation term is a second-order polynomial and
//! the damping term third order, then linear. The report gives no coefficients; the ones
//! above are the unique quadratic K δ²/(2b) (zero force and slope at δ = 0) that meets the
//! linear region K (δ − b/2) with the same value and slope at δ = b, and the cubic
//! smoothstep s that takes the damping from 0 to D with zero slope at both ends (so the force
//! is C¹ in δ and continuous in δ̇). The wall energy is the law's elastic potential
//! (K δⁿ⁺¹/(n+1), K δ³/(6b) in the band and K b²/6 + K (δ² − δ b)/2 beyond).
//!
//! ## The law in the step's conic program
//! The program is convex because the normal law enters as a compliance. The linear law
//! gives, exactly,
//!
//! ```text
//!  τ_d = D / K                             relaxation time of the wall
//!  R_n = 1 / (h K (h + τ_d))                normal compliance of the impulse
//!  v̂_n = −φ / (h + τ_d)                     target normal velocity (φ the signed gap)
//! ```
//!
//! so that, in contact, γ_n = h (K (−φ − h u_n) − D u_n): the spring–damper evaluated at the
//! end of the step. A nonlinear law enters as its **tangent compliance at the start-of-step
//! penetration** δ₀: with u_n the gap rate, δ₁ = δ₀ − h u_n the end-of-step penetration and
//! δ̇ = −u_n,
//!
//! ```text
//!  F ≈ A + k (δ₁ − δ₀) + d δ̇,    A = F_e(δ₀) if δ₀ > 0,  A = k δ₀ if δ₀ ≤ 0 (the gap part)
//!  γ_n = h F = h (A − (k h + d) u_n)
//!  ⇒ R_n = 1 / (h (k h + d)),   v̂_n = A / (k h + d)
//!  k = F_e′(max(δ₀, δ_r)),  d = c(max(δ₀, 0)),   δ_r = 0.1 mm
//! ```
//!
//! F_e the elastic part of the law and c(δ) its damping coefficient (0, D, K δⁿ·3(1 − c_r²)/
//! (4 δ̇⁻), D s(δ/b)). For the linear law A = −Kφ, k = K, d = D, which is the program above
//! (that code path is kept as it was). The floor δ_r ([`REFERENCE_PENETRATION`]) keeps the
//! compliance finite where the tangent vanishes (δ₀ → 0 for n > 1, the force field's band)
//! and before a contact begins (δ₀ ≤ 0: the affine model is then the spring of that
//! stiffness through δ = 0). The model is exact at δ₁ = δ₀, so a quasi-static contact settles
//! on the law itself; within a step it is the law's first-order expansion in δ, and its
//! damping is evaluated at the start of the step (the error grows with the penetration's
//! change per step; `tests/contact_laws.rs` measures it against the closed forms). The
//! step's numerical dissipation ½ h k u_n² and the damping power d u_n² are booked with the
//! same k and d.
//!
//! ## Friction (`contact.friction`)
//! `coulomb` (default; VES eqs. 10–11): μ_s while a contact sticks, μ_d once it slid in the
//! previous step. `stick_slip`, the beam-element report's continuous law of the slip speed v
//! with a threshold velocity v_th (read as the continuous function the report means: its
//! middle branch printed with v instead of v − v_th):
//!
//! ```text
//!  μ(v) = μ_s v / v_th                            v < v_th
//!       = μ_s − (μ_s − μ_d)(v − v_th)/(0.5 v_th)   v_th ≤ v ≤ 1.5 v_th
//!       = μ_d                                     v > 1.5 v_th
//! ```
//!
//! kept convex in the step: the cone's coefficient is μ_s while the slot's slip speed of the
//! previous step was below v_th and μ(v) of that speed above, and the slot's tangential
//! compliance is R_t = v_th / (μ_s γ_ref), γ_ref = h F_n with F_n the slot's normal force of
//! the previous step (the law's F_e(δ₀) when it had none). Inside the cone the friction
//! impulse is then −u_t / R_t, a force μ_s F_n v / v_th, and the cone's edge is reached at
//! v = v_th (at μ_cone/μ_s · v_th on the falling branch, beyond which the force stays
//! μ_cone F_n). What is approximated: F_n of the previous step stands for this step's, and
//! the falling branch lags by one step (a contact's first step uses μ_s). R_t is never below the Coulomb
//! regularization (σ_reg times the Delassus estimate); a slot without any normal force yet
//! uses the latter.

use serde::{Deserialize, Serialize};

use crate::scenario::{ContactSpec, FrictionLaw, NormalLaw};

/// Smallest relaxation time given to the guide [s] (keeps its compliance finite when the
/// wall has no damping).
const GUIDE_MIN_RELAXATION: f64 = 1e-3;

/// Penetration δ_r at and below which a nonlinear law's step model takes the tangent
/// stiffness at δ_r [m] (0.1 mm, a tenth of a typical wall penetration).
pub const REFERENCE_PENETRATION: f64 = 1e-4;

/// Smallest approach speed δ̇⁻ of the Lankarani–Nikravesh law [m/s].
pub const MIN_APPROACH_SPEED: f64 = 1e-3;

/// What a contact slot remembers from the steps before (part of the simulation state).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct SlotMemory {
    /// Normal approach speed δ̇⁻ of the contact [m/s]: the penetration rate of the last step
    /// that ended with the point out of the wall, held while it is in the wall (so it is the
    /// speed just before the current contact began; 0 if it was moving away).
    pub approach_speed: f64,
    /// Normal force of the last step [N] (0 when the slot carried none).
    pub normal_force: f64,
    /// Tangential speed of the contact point in the last step [m/s] (0 likewise).
    pub slip_speed: f64,
}

impl SlotMemory {
    /// The memory after a step that ended at gap `gap_end` with gap rate `u_n`, in which the
    /// slot was `active` (carried a normal impulse) with normal force `normal_force` and
    /// tangential speed `slip_speed`. The approach speed is tracked while the point is out of
    /// the wall and held while it is in; force and slip are reset once the slot is inactive.
    pub fn update(
        &mut self,
        gap_end: f64,
        u_n: f64,
        active: bool,
        normal_force: f64,
        slip_speed: f64,
    ) {
        if gap_end >= 0.0 {
            self.approach_speed = (-u_n).max(0.0);
        }
        if active {
            self.normal_force = normal_force;
            self.slip_speed = slip_speed;
        } else {
            self.normal_force = 0.0;
            self.slip_speed = 0.0;
        }
    }
}

/// The report's stick–slip friction coefficient at slip speed `v` (see the module docs).
#[must_use]
pub fn stick_slip_mu(mu_s: f64, mu_d: f64, v_th: f64, v: f64) -> f64 {
    let v = v.abs();
    if v < v_th {
        mu_s * v / v_th
    } else if v <= 1.5 * v_th {
        mu_s - (mu_s - mu_d) * (v - v_th) / (0.5 * v_th)
    } else {
        mu_d
    }
}

/// The nonlinear part of a wall slot's normal law, scaled to the slot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nonlinear {
    /// Which law (never [`NormalLaw::Linear`]).
    pub kind: NormalLaw,
    /// K [N/mⁿ] (K′ ℓ_s, times the funnel's weight).
    pub k: f64,
    /// D [N·s/m] (`kelvin_voigt`, `force_field`), or the hysteresis factor
    /// 3(1 − c_r²)/(4 δ̇⁻) [s/m] (`lankarani_nikravesh`).
    pub d: f64,
    /// Exponent n of the power laws.
    pub n: f64,
    /// Band width b of the force field [m].
    pub band: f64,
}

impl Nonlinear {
    /// The wall's nonlinear law along `length` of scope, with the slot's memory.
    fn wall(c: &ContactSpec, length: f64, memory: &SlotMemory) -> Option<Nonlinear> {
        let n = c.exponent.unwrap_or(1.0);
        let k = c.wall_stiffness * length;
        let d = match c.law {
            NormalLaw::Linear => return None,
            NormalLaw::Hertz => 0.0,
            NormalLaw::KelvinVoigt | NormalLaw::ForceField => c.wall_damping * length,
            NormalLaw::LankaraniNikravesh => {
                let c_r = c.restitution.unwrap_or(1.0);
                0.75 * (1.0 - c_r * c_r) / memory.approach_speed.max(MIN_APPROACH_SPEED)
            }
        };
        Some(Nonlinear {
            kind: c.law,
            k,
            d,
            n,
            band: c.band.unwrap_or(1.0),
        })
    }

    /// This law with stiffness and damping times `w` (the funnel's weight).
    fn scaled(mut self, w: f64) -> Nonlinear {
        self.k *= w;
        if self.kind != NormalLaw::LankaraniNikravesh {
            self.d *= w;
        }
        self
    }

    /// Elastic force F_e(δ), its slope F_e′(δ) and its potential U(δ) at penetration δ ≥ 0.
    fn elastic(&self, delta: f64) -> (f64, f64, f64) {
        let d = delta.max(0.0);
        match self.kind {
            NormalLaw::ForceField => {
                let (k, b) = (self.k, self.band);
                if d <= b {
                    (k * d * d / (2.0 * b), k * d / b, k * d * d * d / (6.0 * b))
                } else {
                    (
                        k * (d - 0.5 * b),
                        k,
                        k * b * b / 6.0 + 0.5 * k * (d * d - d * b),
                    )
                }
            }
            _ => {
                let n = self.n;
                let pow = d.powf(n);
                let slope = if d > 0.0 { n * self.k * pow / d } else { 0.0 };
                (self.k * pow, slope, self.k * pow * d / (n + 1.0))
            }
        }
    }

    /// Damping coefficient c(δ) [N·s/m] at penetration δ ≥ 0.
    fn damping(&self, delta: f64) -> f64 {
        let d = delta.max(0.0);
        match self.kind {
            NormalLaw::Linear | NormalLaw::Hertz => 0.0,
            NormalLaw::KelvinVoigt => self.d,
            NormalLaw::LankaraniNikravesh => self.d * self.k * d.powf(self.n),
            NormalLaw::ForceField => {
                let x = (d / self.band).min(1.0);
                self.d * x * x * (3.0 - 2.0 * x)
            }
        }
    }
}

/// The law acting in one contact slot during a step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SlotLaw {
    /// Stiffness [N/m] (all of the law when [`Self::nonlinear`] is `None`; the guide's part in
    /// the anal funnel otherwise).
    pub k: f64,
    /// Damping [N·s/m] (likewise).
    pub d: f64,
    /// Friction coefficient of the step.
    pub mu: f64,
    /// The wall's nonlinear law (`None`: the linear law K δ + D δ̇).
    pub nonlinear: Option<Nonlinear>,
    /// Creep of the stick–slip law: tangential speed per unit friction force,
    /// v_th / (μ_s F_ref) [m/(N·s)] (0: Coulomb).
    pub creep: f64,
}

/// Friction coefficient and creep ([`SlotLaw::creep`]) of a slot whose law predicts the
/// normal force `f_ref` at the start of the step (used when the slot has no normal force of
/// the previous step).
fn friction(c: &ContactSpec, sliding: bool, memory: &SlotMemory, f_ref: f64) -> (f64, f64) {
    match (c.friction, c.threshold_velocity) {
        (FrictionLaw::StickSlip, Some(v_th)) => {
            let v = memory.slip_speed;
            let mu = if v < v_th {
                c.mu_static
            } else {
                stick_slip_mu(c.mu_static, c.mu_kinetic, v_th, v)
            };
            let f = if memory.normal_force > 0.0 {
                memory.normal_force
            } else {
                f_ref
            };
            let creep = if c.mu_static > 0.0 && f > 0.0 {
                v_th / (c.mu_static * f)
            } else {
                0.0
            };
            (mu, creep)
        }
        _ => (if sliding { c.mu_kinetic } else { c.mu_static }, 0.0),
    }
}

impl SlotLaw {
    /// The colon wall along `length` of scope (the slot's tributary length) at start-of-step
    /// gap `gap`: the per-length stiffness and damping times the length, the scenario's
    /// normal law; friction μ_d if the slot slid in the previous step and μ_s otherwise
    /// (Coulomb), or the stick–slip law from the slot's memory.
    #[must_use]
    pub fn wall(
        c: &ContactSpec,
        length: f64,
        sliding: bool,
        memory: &SlotMemory,
        gap: f64,
    ) -> SlotLaw {
        match Nonlinear::wall(c, length, memory) {
            None => {
                let mut law = SlotLaw {
                    k: c.wall_stiffness * length,
                    d: c.wall_damping * length,
                    mu: 0.0,
                    nonlinear: None,
                    creep: 0.0,
                };
                (law.mu, law.creep) = friction(c, sliding, memory, law.elastic_force(gap));
                law
            }
            Some(nl) => {
                let mut law = SlotLaw {
                    k: 0.0,
                    d: 0.0,
                    mu: 0.0,
                    nonlinear: Some(nl),
                    creep: 0.0,
                };
                (law.mu, law.creep) = friction(c, sliding, memory, law.elastic_force(gap));
                law
            }
        }
    }

    /// The cecum cap against the tip's end face: a linear point contact of its own stiffness
    /// and damping, with the wall's friction law.
    #[must_use]
    pub fn cap(c: &ContactSpec, sliding: bool, memory: &SlotMemory, gap: f64) -> SlotLaw {
        let mut law = SlotLaw {
            k: c.cap_stiffness,
            d: c.cap_damping,
            mu: 0.0,
            nonlinear: None,
            creep: 0.0,
        };
        (law.mu, law.creep) = friction(c, sliding, memory, law.elastic_force(gap));
        law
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
            nonlinear: None,
            creep: 0.0,
        }
    }

    /// The law at weight `w` between the guide (0) and the colon wall (1) — the anal funnel
    /// (see [`crate::colon::Tube::wall_weight`]): stiffness, damping and friction blended
    /// linearly (a nonlinear wall law: the guide's linear law times 1 − w plus the wall's law
    /// times w), so a point in contact sliding through the funnel sees a continuous law.
    #[must_use]
    pub fn blended(
        c: &ContactSpec,
        length: f64,
        sliding: bool,
        w: f64,
        memory: &SlotMemory,
        gap: f64,
    ) -> SlotLaw {
        if w <= 0.0 {
            return SlotLaw::guide(c, length);
        }
        let wall = SlotLaw::wall(c, length, sliding, memory, gap);
        if w >= 1.0 {
            return wall;
        }
        let guide = SlotLaw::guide(c, length);
        match wall.nonlinear {
            None => SlotLaw {
                k: guide.k + w * (wall.k - guide.k),
                d: guide.d + w * (wall.d - guide.d),
                mu: w * wall.mu,
                nonlinear: None,
                creep: wall.creep / w,
            },
            Some(nl) => SlotLaw {
                k: (1.0 - w) * guide.k,
                d: (1.0 - w) * guide.d,
                mu: w * wall.mu,
                nonlinear: Some(nl.scaled(w)),
                creep: wall.creep / w,
            },
        }
    }

    /// dK/dw of [`Self::blended`] along `length` of scope [N/m per unit weight] for the
    /// linear law: with the weight's slope it gives the axial force −½ (dK/ds) φ² that a
    /// stiffness varying along the tube exerts on a penetrating point (the rest of
    /// ∇(½ K(s) φ²)).
    #[must_use]
    pub fn blend_slope(c: &ContactSpec, length: f64) -> f64 {
        (c.wall_stiffness - c.guide_stiffness) * length
    }

    /// dU/dw of [`Self::blended`] at gap φ for a nonlinear wall law [J per unit weight]: the
    /// wall's potential less the guide's; −(dw/ds) of it is the axial force on a penetrating
    /// point in the funnel (zero for the linear law, see [`Self::blend_slope`]).
    #[must_use]
    pub fn blend_potential_slope(
        c: &ContactSpec,
        length: f64,
        memory: &SlotMemory,
        gap: f64,
    ) -> f64 {
        match Nonlinear::wall(c, length, memory) {
            None => 0.0,
            Some(nl) => nl.elastic(-gap).2 - SlotLaw::guide(c, length).potential(gap),
        }
    }

    /// Relaxation time τ = D/K [s] (linear law).
    #[inline]
    #[must_use]
    pub fn relaxation_time(&self) -> f64 {
        self.d / self.k
    }

    /// The step's affine model of a nonlinear law at gap φ (module docs): (A, k, d) with
    /// F ≈ A + k (δ₁ − δ₀) + d δ̇.
    fn step_model(&self, nl: &Nonlinear, gap: f64) -> (f64, f64, f64) {
        let delta = -gap;
        let (_, slope, _) = nl.elastic(delta.max(REFERENCE_PENETRATION));
        let k = self.k + slope;
        let d = self.d + nl.damping(delta);
        let a = if delta > 0.0 {
            self.k * delta + nl.elastic(delta).0
        } else {
            k * delta
        };
        (a, k, d)
    }

    /// Normal compliance of the impulse at the start-of-step gap φ: R_n = 1 / (h K (h + τ))
    /// for the linear law, 1 / (h (k h + d)) of the tangent model for a nonlinear one.
    #[inline]
    #[must_use]
    pub fn normal_compliance(&self, gap: f64, h: f64) -> f64 {
        match &self.nonlinear {
            None => {
                let tau = self.relaxation_time();
                1.0 / (h * self.k * (h + tau))
            }
            Some(nl) => {
                let (_, k, d) = self.step_model(nl, gap);
                1.0 / (h * (k * h + d))
            }
        }
    }

    /// Target normal velocity for a start-of-step gap φ: v̂_n = −φ/(h + τ) for the linear
    /// law, A/(k h + d) of the tangent model for a nonlinear one.
    #[inline]
    #[must_use]
    pub fn target_normal_velocity(&self, gap: f64, h: f64) -> f64 {
        match &self.nonlinear {
            None => {
                let tau = self.relaxation_time();
                -gap / (h + tau)
            }
            Some(nl) => {
                let (a, k, d) = self.step_model(nl, gap);
                a / (k * h + d)
            }
        }
    }

    /// Normal compliance of the force in the rate problem at gap φ, the limit h → 0 of
    /// h·[`Self::normal_compliance`]: 1/D of the linear law, 1/d of a nonlinear one's
    /// tangent model (infinite for a law without damping, whose rate problem is undefined:
    /// checked by [`crate::Simulation::rates`]).
    #[inline]
    #[must_use]
    pub fn rate_compliance(&self, gap: f64) -> f64 {
        match &self.nonlinear {
            None => 1.0 / self.d,
            Some(nl) => 1.0 / self.step_model(nl, gap).2,
        }
    }

    /// Tangential compliance of the force in the rate problem, the limit h → 0 of
    /// h·[`Self::tangential_compliance`]: the stick–slip creep, at least `regularization`
    /// (σ_reg times the Delassus estimate on diag(D)).
    #[inline]
    #[must_use]
    pub fn tangential_rate_compliance(&self, regularization: f64) -> f64 {
        if self.creep > 0.0 {
            self.creep.max(regularization)
        } else {
            regularization
        }
    }

    /// Tangential compliance R_t of the slot's impulse, given the step's regularization
    /// `regularization` (σ_reg times the Delassus estimate): that regularization for Coulomb
    /// friction, the stick–slip creep v_th / (μ_s h F_ref) but at least it otherwise.
    #[inline]
    #[must_use]
    pub fn tangential_compliance(&self, h: f64, regularization: f64) -> f64 {
        if self.creep > 0.0 {
            (self.creep / h).max(regularization)
        } else {
            regularization
        }
    }

    /// Stiffness of the step's model of the law at the start-of-step gap φ [N/m] (what the
    /// implicit step's numerical dissipation ½ h k u_n² is computed with).
    #[inline]
    #[must_use]
    pub fn spring_rate(&self, gap: f64) -> f64 {
        match &self.nonlinear {
            None => self.k,
            Some(nl) => self.step_model(nl, gap).1,
        }
    }

    /// Damping of the step's model of the law at the start-of-step gap φ [N·s/m].
    #[inline]
    #[must_use]
    pub fn damping_rate(&self, gap: f64) -> f64 {
        match &self.nonlinear {
            None => self.d,
            Some(nl) => self.step_model(nl, gap).2,
        }
    }

    /// Elastic part of the normal force at gap φ [N]: K δ, δ = −φ, for the linear law, F_e(δ)
    /// of a nonlinear one (zero out of contact).
    #[inline]
    #[must_use]
    pub fn elastic_force(&self, gap: f64) -> f64 {
        if gap >= 0.0 {
            0.0
        } else {
            match &self.nonlinear {
                None => self.k * (-gap),
                Some(nl) => self.k * (-gap) + nl.elastic(-gap).0,
            }
        }
    }

    /// Potential of the law's elastic force at gap φ [J]: ½ K φ² in contact for the linear
    /// law, ∫ F_e dδ for a nonlinear one, zero outside.
    #[inline]
    #[must_use]
    pub fn potential(&self, gap: f64) -> f64 {
        if gap < 0.0 {
            match &self.nonlinear {
                None => 0.5 * self.k * gap * gap,
                Some(nl) => 0.5 * self.k * gap * gap + nl.elastic(-gap).2,
            }
        } else {
            0.0
        }
    }

    /// Normal force of the law at penetration δ = −φ and penetration rate δ̇ = −φ̇ [N] (zero
    /// when not in contact; never pulling): K δ + D δ̇ for the linear law, F_e(δ) + c(δ) δ̇ for
    /// a nonlinear one.
    #[must_use]
    pub fn normal_force(&self, gap: f64, gap_rate: f64) -> f64 {
        if gap >= 0.0 {
            0.0
        } else {
            let c = match &self.nonlinear {
                None => 0.0,
                Some(nl) => nl.damping(-gap),
            };
            (self.elastic_force(gap) - (self.d + c) * gap_rate).max(0.0)
        }
    }
    /// Stiffnesses of the wall force against tangential motion of a penetrating contact
    /// point [N/m], (circumferential t₂, axial t₁): the curvature part −F_e(δ) ∇²φ of the
    /// wall energy's Hessian ∇²U(φ) = U″ ∇φ∇φᵀ − F_e ∇²φ (K φ ∇²φ of ∇²(½ K φ²) for the
    /// linear law; F_e the law's elastic force at δ = −φ). For a point at distance ρ from a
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
