//! Calibration of the deformable colon: the second source document's poke test and
//! parameter fit (Gupta and Agarwal 2019, "Adjusting model parameters").
//!
//! ```text
//!  spec.rs         the SPEC.toml of `ves calibrate` and its target CSV, validated
//!  closed_form.rs  the document's poke estimate (simply supported beam + stretch) as a target
//!  poke.rs         the poke test simulated with VES (a simply supported span, a stiff poker)
//!  fit.rs          grid search (the document's method, both cores) + Levenberg–Marquardt
//! ```
//!
//! The fitted constants are the colon's flexural rigidity EI (`colon.body.bending_stiffness`),
//! axial rigidity EA (`colon.body.axial_stiffness`) and the wall's contact stiffness K_d
//! (`contact.wall_stiffness`, per metre of scope): the poke's indentation is carried by the
//! contact compliance in series with the span's bending and stretching, so the three are
//! fitted together against force–indentation curves at one or more poke positions.
//! Everything here is computation on data; [`spec::load`] reads the two files, the `ves`
//! binary writes the results.

pub mod closed_form;
pub mod fit;
pub mod poke;
pub mod spec;

use thiserror::Error;
use ves_physics::{ScenarioError, StepError};

/// Why a calibration could not be set up or run.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum CalibrationError {
    /// A spec or target value outside its allowed range.
    #[error("invalid value for `{field}`: {value} (allowed: {allowed})")]
    Spec {
        field: String,
        value: String,
        allowed: String,
    },
    /// The spec or target file does not parse.
    #[error("{file}: {message}")]
    Parse { file: String, message: String },
    /// A file named by the spec cannot be read.
    #[error("`{field}`: cannot read {path}: {message}")]
    Io {
        field: String,
        path: String,
        message: String,
    },
    /// The poke rig cannot produce the requested curve.
    #[error("poke rig: {0}")]
    Rig(String),
    /// The rig's scenario is invalid (a parameter out of range).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A step of the rig failed.
    #[error(transparent)]
    Step(#[from] StepError),
}

impl CalibrationError {
    /// `field` = `value` is not in `allowed`.
    pub fn spec(
        field: impl Into<String>,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> CalibrationError {
        CalibrationError::Spec {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

/// The fitted values as a scenario fragment (`[colon.body]` and `[contact]` entries), the
/// residual and the rig in comments.
#[must_use]
pub fn fragment(spec: &spec::Spec, target_label: &str, result: &fit::FitResult) -> String {
    use std::fmt::Write;
    let p = result.params;
    let rig = &spec.rig;
    let state = |i: usize| {
        if spec.params[i].fitted() {
            "fitted"
        } else {
            "fixed"
        }
    };
    let tip_length = rig.poker_length / 4.0;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# ves calibrate: poke test fitted to {target_label}\n\
         # residual: RMS {:.4e} N = {:.3} % of the largest target force ({:.4} N), after a grid \
         of {} points ({} not simulable; best RMS {:.3} %) and {} Levenberg-Marquardt iterations \
         ({} rig runs)\n\
         # poke rig: span {} m in {} elements, simply supported; lumen radius {} m, poker {} m \
         (radius {} m); the tip's contact stands for {} m of scope, so the point stiffness of \
         the poke is wall_stiffness x {} m = {:.4e} N/m\n\
         # merge into a scenario: [colon.body] needs its elements and anchors as well",
        result.rms_force,
        100.0 * result.rms,
        result.force_scale,
        result.grid_points,
        result.grid_failures,
        100.0 * result.grid_rms,
        result.iterations,
        result.evaluations,
        rig.span,
        rig.elements,
        rig.lumen_radius,
        rig.poker_length,
        rig.scope_radius,
        tip_length,
        tip_length,
        p.wall_stiffness * tip_length,
    );
    let _ = writeln!(
        s,
        "\n[colon.body]\nbending_stiffness = {:e}   # [N m^2] EI, {}\naxial_stiffness = {:e}   \
         # [N] EA, {}\n\n[contact]\nwall_stiffness = {:e}   # [N/m^2] K_d per metre of scope, {}",
        p.bending_stiffness,
        state(0),
        p.axial_stiffness,
        state(1),
        p.wall_stiffness,
        state(2),
    );
    s
}
