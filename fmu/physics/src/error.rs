//! Error types of the physics core.

use thiserror::Error;

use crate::anatomy::AnatomyError;

/// A scenario (or parameter set) that cannot be simulated.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum ScenarioError {
    /// The TOML text does not parse or does not match the schema (unknown field, wrong type…).
    #[error("scenario does not parse: {0}")]
    Parse(String),
    /// A value outside its allowed range.
    #[error("invalid value for `{field}`: {value} (allowed: {allowed})")]
    Invalid {
        field: String,
        value: String,
        allowed: String,
    },
    /// A file the scenario names (a patient centreline) cannot be read or used.
    #[error("{0}")]
    Anatomy(#[from] AnatomyError),
}

impl ScenarioError {
    /// `field` = `value` is not in `allowed`.
    pub fn invalid(field: impl Into<String>, value: f64, allowed: impl Into<String>) -> Self {
        ScenarioError::Invalid {
            field: field.into(),
            value: format!("{value}"),
            allowed: allowed.into(),
        }
    }
}

/// A time step that could not be taken.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum StepError {
    /// The conic program failed at the full step and at the halved retries.
    #[error("contact solver failed at t = {time} s with status {status} (after retrying with halved steps down to {min_step} s)")]
    SolverFailed {
        time: f64,
        status: String,
        min_step: f64,
    },
    /// Internal: a step gained energy and must be redone in halves (never returned by
    /// [`crate::Simulation::step`]).
    #[error("step at t = {time} s gained {gain} J")]
    EnergyGain { time: f64, gain: f64 },
    /// Internal: a step released more energy than its quadratic model accounts for and must
    /// be redone in halves (never returned by [`crate::Simulation::step`]).
    #[error("step at t = {time} s lost {mismatch} J beyond its model")]
    EnergyModel { time: f64, mismatch: f64 },
    /// An input (drive value, external load) is NaN or infinite.
    #[error("input `{name}` is not finite: {value}")]
    NonFiniteInput { name: &'static str, value: f64 },
    /// The state became non-finite (should not happen; reported rather than propagated).
    #[error("state became non-finite at t = {time} s")]
    NonFiniteState { time: f64 },
    /// The rate problem (model exchange) is not defined for this model or state.
    #[error("the model's rates are not defined at t = {time} s: {why}")]
    NoRates { time: f64, why: String },
    /// Setting up the solver failed (inconsistent problem dimensions).
    #[error("solver setup failed: {0}")]
    Setup(String),
}
