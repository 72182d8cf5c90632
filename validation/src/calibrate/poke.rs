//! The poke test simulated with VES: a simply supported colon span indented by a stiff
//! scope's tip.
//!
//! ```text
//!            guide          anus (node 0, held)                          node M (held)
//!  ══════════════════════════╤════════════════════════════════════════════╤══  rest centreline
//!   handle ─── shaft ─── joint ╲                                          │     (the x axis)
//!                              ╲ poker (the last segment, angulated by φ)
//!  ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ●─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─ ─   wall at R − r
//!                              tip at x = a, pressed in by δ
//! ```
//!
//! The colon body is the span alone: `elements` beam elements of length L/M on a straight
//! centreline from the anus, held at its first and last node. Its two end nodes carry no
//! bending spring, so the span is **simply supported**, as in the second source document's
//! poke of one beam element (a point load between two simple supports). Both bodies are
//! planar (the document's SPACAR setup), quasi-static, frictionless.
//!
//! The poker is the scope's last segment (length ℓ_p), turned about the joint behind it by the
//! tip angulation (the bending section spans that joint only; scope and bending section are
//! stiff, so the poker is a rigid lever). Motion-driven: each sample sets the angulation for
//! the tip's lateral target and corrects the insertion depth so that the tip stays at axial
//! position a; the sample is then settled with a few more steps at the same inputs
//! (quasi-static steps are Newton steps of the equilibrium). What is measured:
//!
//! - indentation δ = (distance of the tip from the rest centreline) − (R − r): how far the tip
//!   has gone past the undeformed wall, i.e. the wall's contact penetration **plus** the
//!   span's deflection at a (the scope's own deflection is measured out);
//! - force F = |resultant contact force of the colon on the scope| (one contact, the tip's).
//!
//! The contact stiffness in the poke is the wall law's K_d [N/m²] times the tip slot's
//! tributary length ℓ_p/4 ([`ves_physics::contact::law`]). The rig's lumen radius only sets
//! where contact begins; it is wide so the span can deflect without touching the shaft. A
//! sample where anything but the tip touches the colon is an error, not a data point.

use ves_physics::scenario::{AnchorSpec, BendingSectionSpec, ColonBodySpec};
use ves_physics::{DriveInputs, Scenario, Simulation};

use super::CalibrationError;

/// The fixed part of the poke setup.
#[derive(Debug, Clone, PartialEq)]
pub struct PokeRig {
    /// Span length L between the two simple supports [m].
    pub span: f64,
    /// Beam elements of the span.
    pub elements: usize,
    /// Lumen radius R of the rig [m].
    pub lumen_radius: f64,
    /// Scope (poker) radius r [m].
    pub scope_radius: f64,
    /// Length of the poker, the scope's last segment ℓ_p [m].
    pub poker_length: f64,
    /// Samples along one indentation ramp.
    pub samples: usize,
    /// Extra steps at fixed inputs per sample.
    pub settle_steps: usize,
    /// Viscous drag of the colon per length [N·s/m²] (the quasi-static rate term).
    pub colon_drag: f64,
    /// Internal step [s].
    pub step: f64,
}

impl Default for PokeRig {
    fn default() -> PokeRig {
        PokeRig {
            span: 0.25,
            elements: 10,
            lumen_radius: 0.04,
            scope_radius: 0.005,
            poker_length: 0.075,
            samples: 40,
            settle_steps: 2,
            colon_drag: 1e-3,
            step: 0.01,
        }
    }
}

/// The three constants the poke test calibrates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PokeParams {
    /// Colon flexural rigidity EI [N·m²] (`colon.body.bending_stiffness`).
    pub bending_stiffness: f64,
    /// Colon axial rigidity EA [N] (`colon.body.axial_stiffness`).
    pub axial_stiffness: f64,
    /// Wall stiffness per metre of scope K_d [N/m²] (`contact.wall_stiffness`).
    pub wall_stiffness: f64,
}

impl PokeParams {
    /// As an array in the order [EI, EA, K_d].
    #[must_use]
    pub fn to_array(self) -> [f64; 3] {
        [
            self.bending_stiffness,
            self.axial_stiffness,
            self.wall_stiffness,
        ]
    }
    /// From an array in the order [EI, EA, K_d].
    #[must_use]
    pub fn from_array(p: [f64; 3]) -> PokeParams {
        PokeParams {
            bending_stiffness: p[0],
            axial_stiffness: p[1],
            wall_stiffness: p[2],
        }
    }
}

/// One simulated force–indentation curve at one poke position.
#[derive(Debug, Clone, PartialEq)]
pub struct PokeCurve {
    /// Poke position a from the first support [m].
    pub position: f64,
    /// Indentation δ of each sample [m], increasing.
    pub indentation: Vec<f64>,
    /// Poke force of each sample [N].
    pub force: Vec<f64>,
    /// Rest arc length of the contact's foot on the centreline of each sample [m].
    pub foot: Vec<f64>,
    /// Steps taken.
    pub steps: usize,
}

impl PokeCurve {
    /// The force at indentation `d`, linear between samples (0 before contact).
    ///
    /// # Errors
    /// [`CalibrationError::Rig`] if `d` lies beyond the last sample.
    pub fn force_at(&self, d: f64) -> Result<f64, CalibrationError> {
        let n = self.indentation.len();
        if n == 0 || d > self.indentation[n - 1] {
            return Err(CalibrationError::Rig(format!(
                "indentation {d:.4e} m at a = {:.4} m lies beyond the simulated ramp (to {:.4e} m)",
                self.position,
                self.indentation.last().copied().unwrap_or(0.0)
            )));
        }
        let k = self.indentation.partition_point(|&x| x < d);
        if k == 0 {
            return Ok(if d <= 0.0 { 0.0 } else { self.force[0] });
        }
        let (d0, d1) = (self.indentation[k - 1], self.indentation[k]);
        let w = if d1 > d0 { (d - d0) / (d1 - d0) } else { 1.0 };
        Ok(self.force[k - 1] + w * (self.force[k] - self.force[k - 1]))
    }
}

/// Fraction of the wall gap R − r at which the ramp starts (just before contact).
const START_GAP: f64 = 0.9;
/// Largest poker angle [rad] (a steeper lever would push along itself).
const MAX_ANGLE: f64 = 1.35;
/// Stiffness of the scope and its bending section [N·m²]: a rigid lever beside the colon.
const SCOPE_EI: f64 = 10.0;
/// The joint must sit this far past the anal funnel [m].
const JOINT_MARGIN: f64 = 2e-3;

impl PokeRig {
    /// Checks the geometry; the error names the field.
    ///
    /// # Errors
    /// [`CalibrationError::Spec`] naming the offending `rig.*` field.
    pub fn validate(&self) -> Result<(), CalibrationError> {
        let pos = |f: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(CalibrationError::spec(
                    format!("rig.{f}"),
                    v,
                    "a finite number > 0",
                ))
            }
        };
        pos("span", self.span)?;
        pos("lumen_radius", self.lumen_radius)?;
        pos("scope_radius", self.scope_radius)?;
        pos("poker_length", self.poker_length)?;
        pos("colon_drag", self.colon_drag)?;
        pos("step", self.step)?;
        if self.scope_radius >= self.lumen_radius {
            return Err(CalibrationError::spec(
                "rig.scope_radius",
                self.scope_radius,
                format!("< rig.lumen_radius ({})", self.lumen_radius),
            ));
        }
        if !(2..=400).contains(&self.elements) {
            return Err(CalibrationError::spec(
                "rig.elements",
                self.elements as f64,
                "an integer in 2..=400",
            ));
        }
        if !(4..=2000).contains(&self.samples) {
            return Err(CalibrationError::spec(
                "rig.samples",
                self.samples as f64,
                "an integer in 4..=2000",
            ));
        }
        if self.settle_steps > 50 {
            return Err(CalibrationError::spec(
                "rig.settle_steps",
                self.settle_steps as f64,
                "an integer in 0..=50",
            ));
        }
        Ok(())
    }

    /// Wall gap R − r [m].
    #[must_use]
    pub fn gap(&self) -> f64 {
        self.lumen_radius - self.scope_radius
    }

    /// Checks that the poker can press the tip `max_indentation` in at position `a`; the
    /// error says which rig field to change.
    ///
    /// # Errors
    /// [`CalibrationError::Rig`].
    pub fn check_reach(&self, a: f64, max_indentation: f64) -> Result<(), CalibrationError> {
        let lp = self.poker_length;
        if !(a > 0.0 && a < self.span) {
            return Err(CalibrationError::Rig(format!(
                "poke position a = {a} m lies outside the span (0, {}) m",
                self.span
            )));
        }
        let deepest = self.gap() + max_indentation;
        if deepest > lp * MAX_ANGLE.sin() {
            return Err(CalibrationError::Rig(format!(
                "rig.poker_length {lp} m is too short to press {max_indentation} m past a wall \
                 gap of {} m (needs > {:.4} m)",
                self.gap(),
                deepest / MAX_ANGLE.sin()
            )));
        }
        let first = START_GAP * self.gap();
        let joint = a - (lp * lp - first * first).sqrt();
        if joint < self.funnel() + JOINT_MARGIN {
            return Err(CalibrationError::Rig(format!(
                "poke position a = {a:.4} m is too close to the anus for rig.poker_length {lp} m \
                 (the joint would be at x = {joint:.4} m, inside the guide); use a shorter \
                 poker, a smaller lumen gap or a position > {:.4} m",
                a - joint + self.funnel() + JOINT_MARGIN
            )));
        }
        Ok(())
    }

    fn funnel(&self) -> f64 {
        1e-3
    }

    /// The VES scenario of the rig at `params` (before the drive is applied).
    #[must_use]
    pub fn scenario(&self, params: &PokeParams) -> Scenario {
        let lp = self.poker_length;
        let segments = 4;
        let mut sc = Scenario::straight_lumen(
            segments,
            segments as f64 * lp,
            SCOPE_EI,
            self.lumen_radius,
            self.span,
        );
        sc.name = "calibration poke rig".into();
        sc.planar = true;
        sc.internal_step = self.step;
        sc.duration = 1e6;
        sc.scope.radius = self.scope_radius;
        sc.scope.bending_section = Some(BendingSectionSpec {
            length: 1.01 * lp,
            bending_stiffness: SCOPE_EI,
            max_up_down: None,
            max_left_right: None,
        });
        sc.colon.cap = false;
        sc.colon.funnel_length = self.funnel();
        sc.contact.wall_stiffness = params.wall_stiffness;
        sc.contact.wall_damping = 0.0;
        let hold = |i| AnchorSpec {
            node: Some(i),
            s_from: None,
            s_to: None,
            segment: None,
        };
        sc.colon.body = Some(ColonBodySpec {
            elements: self.elements,
            compression_stiffness: None,
            axial_stiffness: params.axial_stiffness,
            bending_stiffness: params.bending_stiffness,
            mass_per_length: 0.0,
            drag: self.colon_drag,
            axial_damping: 0.0,
            bending_damping: 0.0,
            anchors: vec![hold(0), hold(self.elements)],
            tethers: Vec::new(),
        });
        sc
    }

    /// Simulates the poke at position `a` [m] up to indentation `max_indentation` [m].
    ///
    /// # Errors
    /// [`CalibrationError::Rig`] for a geometry the poker cannot reach or a sample where
    /// something but the tip touches the colon; [`CalibrationError::Scenario`] /
    /// [`CalibrationError::Step`] from the physics core (bad parameters, failed step).
    pub fn poke(
        &self,
        params: &PokeParams,
        a: f64,
        max_indentation: f64,
    ) -> Result<PokeCurve, CalibrationError> {
        self.validate()?;
        self.check_reach(a, max_indentation)?;
        let sc = self.scenario(params);
        sc.validate()?;
        let lp = self.poker_length;
        let gap = self.gap();
        let lateral0 = START_GAP * gap;
        let phi0 = (lateral0 / lp).asin();
        let mut sc = sc;
        sc.drive.initial_depth = a - lp * phi0.cos() + lp;
        sc.drive.insertion = ves_physics::Schedule::Constant {
            value: sc.drive.initial_depth,
        };
        let mut sim = Simulation::new(&sc)?;
        let h = self.step;
        let mut steps = 0;
        let mut inputs = DriveInputs {
            insertion_depth: sc.drive.initial_depth,
            ..DriveInputs::default()
        };
        // Turn the poker to just short of the wall, the tip held at x = a.
        let turn = (phi0 / 0.05).ceil().max(1.0) as usize;
        for k in 1..=turn {
            inputs.angulation_lr = phi0 * k as f64 / turn as f64;
            for _ in 0..=self.settle_steps {
                let tip_x = sim.outputs().tip_position.x;
                if steps > 0 {
                    inputs.insertion_depth += a - tip_x;
                }
                sim.step(h, &inputs)?;
                steps += 1;
            }
        }
        // Ramp the tip's lateral target in equal increments until the indentation passes
        // `max_indentation` (the scope's small deflection makes δ lag the target a little).
        let increment = (gap + max_indentation - lateral0) / self.samples as f64;
        let reach = lp * MAX_ANGLE.sin();
        let mut curve = PokeCurve {
            position: a,
            indentation: Vec::with_capacity(self.samples + 4),
            force: Vec::with_capacity(self.samples + 4),
            foot: Vec::with_capacity(self.samples + 4),
            steps: 0,
        };
        let mut phi_prev = phi0;
        let mut lateral = lateral0;
        while curve
            .indentation
            .last()
            .is_none_or(|&d| d < max_indentation)
        {
            lateral += increment;
            if lateral > reach {
                return Err(CalibrationError::Rig(format!(
                    "at a = {a:.4} m the poker reached its largest angle before the indentation \
                     reached {max_indentation} m (lengthen rig.poker_length)"
                )));
            }
            let phi = (lateral / lp).asin();
            inputs.angulation_lr = phi;
            inputs.insertion_depth += lp * (phi_prev.cos() - phi.cos());
            phi_prev = phi;
            for s in 0..=self.settle_steps {
                if s > 0 {
                    inputs.insertion_depth += a - sim.outputs().tip_position.x;
                }
                sim.step(h, &inputs)?;
                steps += 1;
            }
            let o = sim.outputs();
            let tip = o.tip_position;
            let d = (tip.y * tip.y + tip.z * tip.z).sqrt() - gap;
            if o.contact_count > 1 {
                return Err(CalibrationError::Rig(format!(
                    "at a = {a:.4} m, indentation {d:.4e} m: {} contacts with the colon (only the \
                     tip may touch it; widen rig.lumen_radius or shorten the indentation range)",
                    o.contact_count
                )));
            }
            // The tip's wall contact (guide slots have s < 0).
            let Some(active) = o
                .contacts
                .iter()
                .filter(|c| c.active && c.s > 0.0)
                .max_by(|x, y| x.normal_force.total_cmp(&y.normal_force))
            else {
                continue;
            };
            if d <= 0.0 {
                continue;
            }
            if let Some(&last) = curve.indentation.last() {
                if d <= last {
                    return Err(CalibrationError::Rig(format!(
                        "at a = {a:.4} m the indentation went back from {last:.4e} m to \
                         {d:.4e} m: the poke is not quasi-static (raise rig.samples or \
                         rig.settle_steps)"
                    )));
                }
            }
            curve.indentation.push(d);
            curve.force.push(o.colon_force.norm());
            curve.foot.push(active.s);
        }
        curve.steps = steps;
        Ok(curve)
    }
}
