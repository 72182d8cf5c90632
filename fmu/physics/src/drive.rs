//! The drive at the proximal end (the VES root joint): what the hand does to the scope.
//!
//! The handle node is pinned laterally in the guide. *Motion-driven*: its axial position and
//! the root segment's roll are prescribed (two equality rows: the velocity over the step
//! reaches the target); the hand's force and torque are the reactions. *Force-driven*: a
//! thrust force and a twist torque are applied; insertion depth and roll are outputs.
//!
//! What the hand feels is the physical reaction of the scope: in motion mode nothing but the
//! scope (its drag, elasticity and contacts) acts at the handle. In force mode the hand is
//! modelled as a force source with an admittance, `thrust − c_h v` (and `twist − c_r ω`):
//! `drive.hand_damping` c_h is a property of the hand model, and the handle force is the
//! force the hand actually applies, `thrust − c_h v`.

use crate::conic::layout::{tdof, Layout, NONE};
use crate::geometry::{curvature_binormal, V3};
use crate::scenario::{DriveMode, Scenario};
use crate::scope::chain::add_node;
use crate::scope::ScopeModel;
use crate::sim::DriveInputs;

/// Default time constant of the model-exchange drive servo
/// ([`crate::scenario::DriveSpec::servo_time_constant`]) [s]: 1 ms, a tenth of the 10 ms
/// the handle's fastest prescribed motions (a hand's 1–10 Hz) change over, and ten times
/// the scope's own axial relaxation time, so it adds no stiffer mode to the rates.
pub const SERVO_TIME_CONSTANT: f64 = 1e-3;

/// Rates of the motion drive's two targets (model exchange).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DriveRates {
    /// d/dt of the insertion depth [m/s].
    pub insertion: f64,
    /// d/dt of the roll angle [rad/s].
    pub roll: f64,
}

/// The handle's axial and roll velocities of the rate problem in motion mode: the
/// feed-forward rates `ff` plus the servo `(target − actual)/τ` towards the targets.
#[must_use]
pub fn servo_rates(
    tau: f64,
    targets: &DriveInputs,
    depth: f64,
    roll: f64,
    ff: &DriveRates,
) -> DriveRates {
    DriveRates {
        insertion: ff.insertion + (targets.insertion_depth - depth) / tau,
        roll: ff.roll + (targets.roll_angle - roll) / tau,
    }
}

/// Number of equality rows of the drive mode: the lateral pin (2) and the axial row, plus
/// the roll row in motion mode. In force mode only the lateral pin and (unused) axial slot
/// are posed as the first two rows.
#[must_use]
pub fn equality_rows(mode: DriveMode) -> usize {
    match mode {
        DriveMode::Motion => 4,
        DriveMode::Force => 2,
    }
}

/// In force mode: adds the hand's admittance (h c_h a aᵀ on the handle node, h c_r on the
/// root roll) to `h_nz` and the applied thrust and twist to `f`. Nothing in motion mode.
#[allow(clippy::too_many_arguments)]
pub fn assemble_root(
    sc: &Scenario,
    layout: &Layout,
    axis: &V3,
    inputs: &DriveInputs,
    h: f64,
    f: &mut [f64],
    h_nz: &mut [f64],
) {
    if sc.drive.mode != DriveMode::Force {
        return;
    }
    add_hand_admittance(sc, layout, axis, h, h_nz);
    add_node(f, 0, &(axis * inputs.thrust_force));
    f[tdof(0)] += inputs.twist_torque;
}

/// In force mode: adds `w` times the hand's admittance (c_h a aᵀ on the handle node, c_r on
/// the root roll) to `p_nz` (w = h for the step's H, 1 for the rate problem's D).
pub fn add_hand_admittance(sc: &Scenario, layout: &Layout, axis: &V3, w: f64, p_nz: &mut [f64]) {
    if sc.drive.mode != DriveMode::Force {
        return;
    }
    let d = &sc.drive;
    p_nz[layout.diag_idx[tdof(0)]] += w * d.hand_roll_damping;
    let aat = axis * axis.transpose();
    let idx0 = &layout.axial_idx[0];
    for r in 0..3 {
        for c in 0..3 {
            let id = idx0[r * 6 + c];
            if id != NONE {
                p_nz[id] += w * d.hand_damping * aat[(r, c)];
            }
        }
    }
}

/// The hand's reaction on the scope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandReaction {
    /// Axial force along the insertion axis [N].
    pub axial: f64,
    /// Roll torque about the insertion axis [N·m].
    pub torque: f64,
    /// Force vector [N], world frame.
    pub force: V3,
    /// Moment vector [N·m], world frame.
    pub moment: V3,
}

/// The hand's reaction from the optimality residual r = H v + q − Jᵀγ at the handle's
/// DOFs (physical units, divided by h: `resid` = [r_x, r_y, r_z, r_θ] / h): in motion mode
/// the whole residual (the force and torque the hand needs to impose the motion); in force
/// mode the lateral pin from the residual and, along the axis and about it, what the hand
/// applies: `thrust − c_h (a·v₀)` and `twist − c_r ω₀`. The moment adds the handle clamp's
/// bending moment (small-angle form k·κb of joint 0).
#[allow(clippy::too_many_arguments)]
#[must_use]
pub fn hand_reaction(
    sc: &Scenario,
    model: &ScopeModel,
    axis: &V3,
    x: &[V3],
    v0: &V3,
    omega0: f64,
    inputs: &DriveInputs,
    resid: &[f64; 4],
) -> HandReaction {
    let f_hand = V3::new(resid[0], resid[1], resid[2]);
    let (axial, torque) = match sc.drive.mode {
        DriveMode::Motion => (f_hand.dot(axis), resid[3]),
        DriveMode::Force => (
            inputs.thrust_force - sc.drive.hand_damping * axis.dot(v0),
            inputs.twist_torque - sc.drive.hand_roll_damping * omega0,
        ),
    };
    let f_total = f_hand + axis * (axial - f_hand.dot(axis));
    let (kb0, _, _) = curvature_binormal(&(axis * model.rest_len[0]), &(x[1] - x[0]));
    let m_clamp = kb0 * model.bend_k[0];
    let m_total = axis * torque + (m_clamp - axis * axis.dot(&m_clamp));
    HandReaction {
        axial,
        torque,
        force: f_total,
        moment: m_total,
    }
}

/// Power dissipated in the hand's admittance (force mode) [W]; not part of the scope.
#[must_use]
pub fn hand_dissipation(sc: &Scenario, axis: &V3, v0: &V3, omega0: f64) -> f64 {
    match sc.drive.mode {
        DriveMode::Motion => 0.0,
        DriveMode::Force => {
            sc.drive.hand_damping * axis.dot(v0).powi(2)
                + sc.drive.hand_roll_damping * omega0 * omega0
        }
    }
}
