//! Scripted "hand" for the virtual rig: position or force profiles over time, from TOML.
//!
//! ```toml
//! mode = "position"          # "position": insertion [m], roll [rad]; "force": [N], [N·m]
//! [insertion]
//! kind = "ramp"              # constant | ramp | table | sine
//! start = 0.0
//! rate_per_s = 0.05
//! t_start_s = 0.5
//! t_end_s = 2.5
//! [roll]
//! kind = "sine"
//! offset = 0.0
//! amplitude = 0.3
//! frequency_hz = 0.5
//! ```

use serde::{Deserialize, Serialize};

use crate::error::{range_err, BridgeError, Result};
use crate::mechanism::HandInput;

/// `device-bridge/hand.toml`: the default hand script of the lockstep run and of `VesRig.fmu`
/// (`hand_script` = "").
pub const DEFAULT_HAND_TOML: &str = include_str!("../hand.toml");

/// A scalar profile over time (value and analytic time derivative).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Profile {
    /// Constant value.
    Constant {
        /// Value.
        value: f64,
    },
    /// `start` until `t_start_s`, then rising at `rate_per_s`, held after `t_end_s`.
    Ramp {
        /// Initial value.
        start: f64,
        /// Slope \[unit/s\].
        rate_per_s: f64,
        /// Ramp start \[s\].
        #[serde(default)]
        t_start_s: f64,
        /// Ramp end \[s\] (default: never).
        #[serde(default = "inf")]
        t_end_s: f64,
    },
    /// Piecewise-linear through `\[t_s, value\]` points (strictly increasing t), held at the ends.
    Table {
        /// Points \[t_s, value\].
        points: Vec<[f64; 2]>,
    },
    /// `offset + amplitude·sin(2π f t + phase)`.
    Sine {
        /// Offset.
        #[serde(default)]
        offset: f64,
        /// Amplitude.
        amplitude: f64,
        /// Frequency \[Hz\].
        frequency_hz: f64,
        /// Phase \[rad\].
        #[serde(default)]
        phase_rad: f64,
    },
}

fn inf() -> f64 {
    f64::INFINITY
}

impl Default for Profile {
    fn default() -> Self {
        Profile::Constant { value: 0.0 }
    }
}

impl Profile {
    /// Value and time derivative at `t_s`.
    pub fn eval(&self, t: f64) -> (f64, f64) {
        match self {
            Profile::Constant { value } => (*value, 0.0),
            Profile::Ramp {
                start,
                rate_per_s,
                t_start_s,
                t_end_s,
            } => {
                let tt = t.clamp(*t_start_s, *t_end_s) - t_start_s;
                let moving = t > *t_start_s && t < *t_end_s;
                (
                    start + rate_per_s * tt,
                    if moving { *rate_per_s } else { 0.0 },
                )
            }
            Profile::Table { points } => {
                if points.is_empty() {
                    return (0.0, 0.0);
                }
                if t <= points[0][0] {
                    return (points[0][1], 0.0);
                }
                for w in points.windows(2) {
                    let ([t0, v0], [t1, v1]) = (w[0], w[1]);
                    if t < t1 {
                        let s = (v1 - v0) / (t1 - t0);
                        return (v0 + s * (t - t0), s);
                    }
                }
                (points[points.len() - 1][1], 0.0)
            }
            Profile::Sine {
                offset,
                amplitude,
                frequency_hz,
                phase_rad,
            } => {
                let w = std::f64::consts::TAU * frequency_hz;
                let a = w * t + phase_rad;
                (offset + amplitude * a.sin(), amplitude * w * a.cos())
            }
        }
    }

    fn validate(&self, field: &str) -> Result<()> {
        let fin = |name: &str, v: f64| -> Result<()> {
            if v.is_finite() {
                Ok(())
            } else {
                Err(range_err(&format!("{field}.{name}"), v, "finite"))
            }
        };
        match self {
            Profile::Constant { value } => fin("value", *value),
            Profile::Ramp {
                start,
                rate_per_s,
                t_start_s,
                t_end_s,
            } => {
                fin("start", *start)?;
                fin("rate_per_s", *rate_per_s)?;
                fin("t_start_s", *t_start_s)?;
                if t_end_s.is_nan() || *t_end_s < *t_start_s {
                    return Err(range_err(
                        &format!("{field}.t_end_s"),
                        t_end_s,
                        ">= t_start_s",
                    ));
                }
                Ok(())
            }
            Profile::Table { points } => {
                if points.is_empty() {
                    return Err(range_err(
                        &format!("{field}.points"),
                        "[]",
                        "at least one [t_s, value] point",
                    ));
                }
                for (i, p) in points.iter().enumerate() {
                    fin(&format!("points[{i}]"), p[0])?;
                    fin(&format!("points[{i}]"), p[1])?;
                    if i > 0 && p[0] <= points[i - 1][0] {
                        return Err(range_err(
                            &format!("{field}.points[{i}][0]"),
                            p[0],
                            "strictly greater than the previous point's time",
                        ));
                    }
                }
                Ok(())
            }
            Profile::Sine {
                offset,
                amplitude,
                frequency_hz,
                phase_rad,
            } => {
                fin("offset", *offset)?;
                fin("amplitude", *amplitude)?;
                fin("phase_rad", *phase_rad)?;
                if !(frequency_hz.is_finite() && *frequency_hz >= 0.0 && *frequency_hz <= 100.0) {
                    return Err(range_err(
                        &format!("{field}.frequency_hz"),
                        frequency_hz,
                        "0 ..= 100",
                    ));
                }
                Ok(())
            }
        }
    }
}

/// Whether the script prescribes the hand pose or the hand wrench.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum HandMode {
    /// Profiles are insertion \[m\] and roll \[rad\], through the hand coupling.
    #[default]
    Position,
    /// Profiles are force \[N\] and torque \[N·m\].
    Force,
}

/// The scripted hand.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct HandScript {
    /// Position or force driven.
    pub mode: HandMode,
    /// Insertion profile.
    pub insertion: Profile,
    /// Roll profile.
    pub roll: Profile,
}

impl HandScript {
    /// Parse and validate a TOML script.
    pub fn from_toml_str(s: &str) -> Result<Self> {
        let h: HandScript =
            toml::from_str(s).map_err(|e| BridgeError::ConfigParse(e.to_string()))?;
        h.insertion.validate("insertion")?;
        h.roll.validate("roll")?;
        Ok(h)
    }

    /// The hand input at time `t_s`.
    pub fn input_at(&self, t: f64) -> HandInput {
        let (x, v) = self.insertion.eval(t);
        let (r, w) = self.roll.eval(t);
        match self.mode {
            HandMode::Position => HandInput::Position {
                depth_m: x,
                roll_rad: r,
                v_m_s: v,
                omega_rad_s: w,
            },
            HandMode::Force => HandInput::Force {
                force_n: x,
                torque_nm: r,
            },
        }
    }
}
