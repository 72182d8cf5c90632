//! The crate's single error type.

use crate::protocol::RejectReason;
use crate::safety::Fault;

/// Every fallible operation of this crate returns this error.
///
/// Bad configuration values always name the field, the offending value and the allowed range,
/// so the message can be shown to an operator as it is.
#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    /// A configuration value lies outside its allowed range.
    #[error("invalid configuration: `{field}` = {value} is out of range (allowed: {allowed})")]
    ConfigRange {
        /// Dotted path of the field, e.g. `scope.diameter_m`.
        field: String,
        /// The rejected value, as written.
        value: String,
        /// Human-readable allowed range.
        allowed: String,
    },
    /// A configuration file could not be parsed (syntax, unknown field, wrong type).
    #[error("cannot parse configuration: {0}")]
    ConfigParse(String),
    /// Operating-system I/O failure (file, socket).
    #[error("I/O error: {0}")]
    Io(#[from] std::io::Error),
    /// Serial port failure.
    #[error("serial port error: {0}")]
    Serial(String),
    /// A received frame was malformed; it was dropped.
    #[error("frame rejected: {0}")]
    Frame(RejectReason),
    /// The haptic model (physics source) failed to produce a local model.
    #[error("haptic model error: {0}")]
    Model(String),
    /// A safety fault is latched; the requested action is refused.
    #[error("safety fault latched: {0}")]
    Fault(Fault),
    /// A transport address could not be understood.
    #[error("bad address `{0}`: expected udp://HOST:PORT or serial:///dev/PATH[?baud=N]")]
    Address(String),
}

impl From<serialport::Error> for BridgeError {
    fn from(e: serialport::Error) -> Self {
        BridgeError::Serial(e.to_string())
    }
}

/// Shorthand result type of this crate.
pub type Result<T> = std::result::Result<T, BridgeError>;

/// Build a [`BridgeError::ConfigRange`].
pub(crate) fn range_err(field: &str, value: impl std::fmt::Display, allowed: &str) -> BridgeError {
    BridgeError::ConfigRange {
        field: field.to_owned(),
        value: value.to_string(),
        allowed: allowed.to_owned(),
    }
}
