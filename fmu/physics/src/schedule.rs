//! Drive schedules: scalar signals over time for the drive inputs (constant, ramp,
//! piecewise-linear table, sine). ("Program" is reserved for the conic program of a step.)

use serde::{Deserialize, Serialize};

use crate::error::ScenarioError;

/// A scalar signal over time, as written in a scenario file.
///
/// ```toml
/// thrust = { kind = "constant", value = 0.8 }
/// insertion = { kind = "ramp", start = 0.05, rate = 0.01, t0 = 0.0 }
/// roll = { kind = "table", t = [0.0, 1.0, 2.0], value = [0.0, 0.5, 0.5] }
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Schedule {
    /// `value` at all times.
    Constant { value: f64 },
    /// `start` until `t0`, then `start + rate·(t − t0)`, optionally saturating at `end`.
    Ramp {
        start: f64,
        rate: f64,
        #[serde(default)]
        t0: f64,
        #[serde(default)]
        end: Option<f64>,
    },
    /// Piecewise-linear through `(t[k], value[k])`, held constant outside the table.
    Table { t: Vec<f64>, value: Vec<f64> },
    /// `offset + amplitude·sin(2π·frequency·t + phase)`.
    Sine {
        #[serde(default)]
        offset: f64,
        amplitude: f64,
        frequency: f64,
        #[serde(default)]
        phase: f64,
    },
}

impl Default for Schedule {
    fn default() -> Self {
        Schedule::Constant { value: 0.0 }
    }
}

impl Schedule {
    /// Value at time `t` [s].
    #[must_use]
    pub fn eval(&self, t: f64) -> f64 {
        match self {
            Schedule::Constant { value } => *value,
            Schedule::Ramp {
                start,
                rate,
                t0,
                end,
            } => {
                let v = start + rate * (t - t0).max(0.0);
                match end {
                    Some(e) if *rate >= 0.0 => v.min(*e),
                    Some(e) => v.max(*e),
                    None => v,
                }
            }
            Schedule::Table { t: ts, value } => {
                if t <= ts[0] {
                    return value[0];
                }
                let last = ts.len() - 1;
                if t >= ts[last] {
                    return value[last];
                }
                // ts is strictly increasing (validated); binary search for the interval.
                let k = ts.partition_point(|&x| x <= t) - 1;
                let w = (t - ts[k]) / (ts[k + 1] - ts[k]);
                value[k] + w * (value[k + 1] - value[k])
            }
            Schedule::Sine {
                offset,
                amplitude,
                frequency,
                phase,
            } => offset + amplitude * (2.0 * std::f64::consts::PI * frequency * t + phase).sin(),
        }
    }

    /// Rate of change d/dt at time `t` [unit/s]: the slope of the interval that starts at
    /// `t` where the signal has a kink (a ramp's start and saturation, a table's points), so
    /// that a signal integrated forward from `t` with this rate follows [`Self::eval`].
    #[must_use]
    pub fn rate(&self, t: f64) -> f64 {
        match self {
            Schedule::Constant { .. } => 0.0,
            Schedule::Ramp {
                start,
                rate,
                t0,
                end,
            } => {
                if t < *t0 {
                    return 0.0;
                }
                match end {
                    Some(e)
                        if (*rate >= 0.0 && start + rate * (t - t0) >= *e)
                            || (*rate < 0.0 && start + rate * (t - t0) <= *e) =>
                    {
                        0.0
                    }
                    _ => *rate,
                }
            }
            Schedule::Table { t: ts, value } => {
                let last = ts.len() - 1;
                if t < ts[0] || t >= ts[last] {
                    return 0.0;
                }
                let k = ts.partition_point(|&x| x <= t) - 1;
                (value[k + 1] - value[k]) / (ts[k + 1] - ts[k])
            }
            Schedule::Sine {
                amplitude,
                frequency,
                phase,
                ..
            } => {
                let w = 2.0 * std::f64::consts::PI * frequency;
                amplitude * w * (w * t + phase).cos()
            }
        }
    }

    /// Smallest and largest value over `0 ≤ t ≤ duration` (exact: the extremes of a ramp are
    /// at its ends, of a table at its points, of a sine at offset ± amplitude unless the
    /// duration is shorter than a half period, where the sampled bound is taken).
    #[must_use]
    pub fn bounds(&self, duration: f64) -> (f64, f64) {
        match self {
            Schedule::Constant { value } => (*value, *value),
            Schedule::Ramp { .. } => {
                let (a, b) = (self.eval(0.0), self.eval(duration));
                (a.min(b), a.max(b))
            }
            Schedule::Table { t, value } => {
                let mut lo = self.eval(0.0).min(self.eval(duration));
                let mut hi = self.eval(0.0).max(self.eval(duration));
                for (&tk, &vk) in t.iter().zip(value) {
                    if (0.0..=duration).contains(&tk) {
                        lo = lo.min(vk);
                        hi = hi.max(vk);
                    }
                }
                (lo, hi)
            }
            Schedule::Sine {
                offset,
                amplitude,
                frequency,
                ..
            } => {
                if frequency.abs() * duration >= 1.0 {
                    return (offset - amplitude.abs(), offset + amplitude.abs());
                }
                // Less than a period: sample finely (the bound is then within 1e-4 of the
                // amplitude).
                let n = 1000;
                let mut lo = f64::INFINITY;
                let mut hi = f64::NEG_INFINITY;
                for k in 0..=n {
                    let v = self.eval(duration * k as f64 / n as f64);
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
                (lo, hi)
            }
        }
    }

    /// Checks the program; `field` names it in errors (e.g. `drive.thrust`).
    pub fn validate(&self, field: &str) -> Result<(), ScenarioError> {
        let finite = |name: &str, v: f64| -> Result<(), ScenarioError> {
            if v.is_finite() {
                Ok(())
            } else {
                Err(ScenarioError::invalid(
                    format!("{field}.{name}"),
                    v,
                    "a finite number",
                ))
            }
        };
        match self {
            Schedule::Constant { value } => finite("value", *value),
            Schedule::Ramp {
                start,
                rate,
                t0,
                end,
            } => {
                finite("start", *start)?;
                finite("rate", *rate)?;
                finite("t0", *t0)?;
                if let Some(e) = end {
                    finite("end", *e)?;
                }
                Ok(())
            }
            Schedule::Table { t, value } => {
                if t.is_empty() || t.len() != value.len() {
                    return Err(ScenarioError::Invalid {
                        field: format!("{field}.t"),
                        value: format!("{} times, {} values", t.len(), value.len()),
                        allowed: "at least one point, as many times as values".into(),
                    });
                }
                for (k, (&tk, &vk)) in t.iter().zip(value).enumerate() {
                    finite(&format!("t[{k}]"), tk)?;
                    finite(&format!("value[{k}]"), vk)?;
                    if k > 0 && tk <= t[k - 1] {
                        return Err(ScenarioError::invalid(
                            format!("{field}.t[{k}]"),
                            tk,
                            "strictly increasing times",
                        ));
                    }
                }
                Ok(())
            }
            Schedule::Sine {
                offset,
                amplitude,
                frequency,
                phase,
            } => {
                finite("offset", *offset)?;
                finite("amplitude", *amplitude)?;
                finite("frequency", *frequency)?;
                finite("phase", *phase)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_interpolates_and_holds() {
        let p = Schedule::Table {
            t: vec![0.0, 1.0, 3.0],
            value: vec![0.0, 2.0, 0.0],
        };
        assert_eq!(p.eval(-1.0), 0.0);
        assert_eq!(p.eval(0.5), 1.0);
        assert_eq!(p.eval(2.0), 1.0);
        assert_eq!(p.eval(5.0), 0.0);
    }

    /// The rate is the slope of `eval` just after `t` (forward difference over 1e-7 s, to
    /// 1e-6 relative), kinks included: a ramp's start and saturation, a table's points.
    #[test]
    fn rate_is_the_forward_slope() {
        let all = [
            Schedule::Constant { value: 0.3 },
            Schedule::Ramp {
                start: 0.02,
                rate: 0.03,
                t0: 0.5,
                end: Some(0.08),
            },
            Schedule::Ramp {
                start: 0.0,
                rate: -0.5,
                t0: 0.0,
                end: Some(-1.0),
            },
            Schedule::Table {
                t: vec![0.0, 1.0, 3.0],
                value: vec![0.0, 2.0, 0.0],
            },
            Schedule::Sine {
                offset: 1.0,
                amplitude: 0.2,
                frequency: 0.7,
                phase: 0.3,
            },
        ];
        let eps = 1e-7;
        for sch in &all {
            for k in 0..=80 {
                let t = -0.5 + 0.05 * f64::from(k);
                let fd = (sch.eval(t + eps) - sch.eval(t)) / eps;
                let r = sch.rate(t);
                assert!(
                    (fd - r).abs() <= 1e-6 * r.abs().max(1.0),
                    "{sch:?} at t = {t}: rate {r}, forward slope {fd}"
                );
            }
        }
    }

    #[test]
    fn bounds_cover_the_run() {
        let r = Schedule::Ramp {
            start: 0.05,
            rate: 0.04,
            t0: 1.0,
            end: None,
        };
        assert_eq!(r.bounds(11.0), (0.05, 0.05 + 0.4));
        let t = Schedule::Table {
            t: vec![0.0, 2.0, 4.0],
            value: vec![0.1, 0.9, 0.3],
        };
        assert_eq!(t.bounds(10.0), (0.1, 0.9));
        assert_eq!(t.bounds(1.0), (0.1, 0.5));
        let s = Schedule::Sine {
            offset: 1.0,
            amplitude: -2.0,
            frequency: 1.0,
            phase: 0.0,
        };
        assert_eq!(s.bounds(3.0), (-1.0, 3.0));
    }

    #[test]
    fn ramp_saturates() {
        let p = Schedule::Ramp {
            start: 1.0,
            rate: 2.0,
            t0: 1.0,
            end: Some(4.0),
        };
        assert_eq!(p.eval(0.0), 1.0);
        assert_eq!(p.eval(2.0), 3.0);
        assert_eq!(p.eval(10.0), 4.0);
    }
}
