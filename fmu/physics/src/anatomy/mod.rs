//! Patient anatomy: a colon centreline with its lumen radius, read from a file.
//!
//! ```text
//!  bytes ──► parse (csv.rs | json.rs | vtp.rs, by file extension) ──► Anatomy (metres)
//!        ──► check: ≥ 3 points, finite, radius > 0, no zero-length segment
//!        ──► smooth (Gaussian in arc length) ──► resample (uniform arc-length spacing)
//!        ──► check: the lumen does not pass through itself
//! ```
//!
//! Formats (the first point is the anus; units `m` or `mm` for coordinates and radius alike):
//! * **CSV**: a header row naming the columns `x`, `y`, `z` and `r` (or `radius`), in any order,
//!   case-insensitive; other columns are ignored; `,`, `;` or tab separated; empty lines and
//!   lines starting with `#` are skipped.
//! * **JSON**: `{"units": "mm", "points": [[x, y, z], ...], "radius": [r, ...]}` — `units`
//!   optional (when present it must agree with the caller's units, if given), one radius per
//!   point.
//! * **VTP** (VTK XML PolyData, as VMTK's `vmtkcenterlines` and 3D Slicer write centrelines):
//!   the `Points`, the point-data array `MaximumInscribedSphereRadius`, and the connectivity of
//!   the longest cell of `<Lines>` (the first of equal ones) giving the point order; `ascii`,
//!   `binary` (base64, `UInt32`/`UInt64` headers, optionally `vtkZLibDataCompressor`) and
//!   `appended` (`raw` or `base64`) data, little- or big-endian.
//!
//! The physics core does no file I/O: callers hand over the bytes (see
//! [`crate::Scenario::resolve_files`]).

mod csv;
mod json;
mod vtp;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::scenario::{AnatomyCurve, CentrelineSpec, RadiusSpec};

/// Length unit of a file's coordinates and radii.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Units {
    #[serde(rename = "m")]
    Metre,
    #[serde(rename = "mm")]
    Millimetre,
}

impl Units {
    /// Metres per file unit.
    #[must_use]
    pub fn to_metres(self) -> f64 {
        match self {
            Units::Metre => 1.0,
            Units::Millimetre => 1e-3,
        }
    }

    /// The unit's name in files and scenarios (`m`, `mm`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Units::Metre => "m",
            Units::Millimetre => "mm",
        }
    }

    /// Parses `m` or `mm`.
    pub fn parse(s: &str) -> Option<Units> {
        match s {
            "m" => Some(Units::Metre),
            "mm" => Some(Units::Millimetre),
            _ => None,
        }
    }
}

/// File format of a centreline.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Csv,
    Json,
    Vtp,
}

impl Format {
    /// The format of a file name's extension (`.csv`, `.json`, `.vtp`; case-insensitive).
    #[must_use]
    pub fn from_name(name: &str) -> Option<Format> {
        let ext = name.rsplit_once('.')?.1.to_ascii_lowercase();
        match ext.as_str() {
            "csv" => Some(Format::Csv),
            "json" => Some(Format::Json),
            "vtp" => Some(Format::Vtp),
            _ => None,
        }
    }

    /// The format of a name `csv`, `json` or `vtp`.
    #[must_use]
    pub fn parse(s: &str) -> Option<Format> {
        Format::from_name(&format!(".{s}"))
    }
}

/// What is wrong with an anatomy file.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum Problem {
    /// The file cannot be read (the reader's message).
    #[error("cannot read: {0}")]
    Read(String),
    /// The bytes cannot be read as the format (syntax, missing element, wrong length).
    #[error("does not parse: {0}")]
    Parse(String),
    /// A feature of the format that is not supported.
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// No lumen radius in the file; the message names what was expected.
    #[error("no lumen radius: {0}")]
    NoRadius(String),
    /// The units are missing or contradict each other.
    #[error("units: {0}")]
    Units(String),
    /// A coordinate or radius is NaN or infinite.
    #[error("{what} of point {index} is not finite: {value}")]
    NonFinite {
        what: &'static str,
        index: usize,
        value: f64,
    },
    /// Fewer than three points.
    #[error("{count} point(s): at least 3 are needed")]
    TooFewPoints { count: usize },
    /// A lumen radius ≤ 0.
    #[error("radius of point {index} is {value}: it must be > 0")]
    NonPositiveRadius { index: usize, value: f64 },
    /// Two consecutive points coincide (a zero-length segment).
    #[error("points {} and {index} coincide at {point:?} (a zero-length segment)", index - 1)]
    DuplicatePoint { index: usize, point: [f64; 3] },
    /// The centreline passes closer to itself than the sum of the two lumen radii.
    #[error(
        "the centreline passes through its own lumen: points {i} (arc length {s_i:.4} m, radius \
         {r_i:.4} m) and {j} (arc length {s_j:.4} m, radius {r_j:.4} m) are {distance:.4} m apart, \
         less than the sum of the radii{after}"
    )]
    SelfIntersection {
        i: usize,
        j: usize,
        s_i: f64,
        s_j: f64,
        r_i: f64,
        r_j: f64,
        distance: f64,
        /// Empty, or a note that the points are those after smoothing/resampling.
        after: String,
    },
    /// A processing parameter (spacing, smoothing) out of range.
    #[error("{0}")]
    Parameter(String),
}

/// An anatomy file that cannot be used, naming the file.
#[derive(Debug, Clone, Error, PartialEq)]
#[error("anatomy file {file}: {problem}")]
pub struct AnatomyError {
    pub file: String,
    pub problem: Problem,
}

/// A centreline with its lumen radius, in metres; the first point is the anus.
#[derive(Debug, Clone, PartialEq)]
pub struct Anatomy {
    pub points: Vec<[f64; 3]>,
    pub radius: Vec<f64>,
}

/// How to read and process a file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImportOptions {
    /// Units of the file (required for CSV and VTP; JSON may carry its own).
    pub units: Option<Units>,
    /// Resampling spacing in arc length [m] (`None`: keep the file's points).
    pub spacing: Option<f64>,
    /// Standard deviation in arc length of the Gaussian smoothing [m] (`None` or 0: none).
    pub smoothing: Option<f64>,
}

/// Parses, checks and processes an anatomy file: `name` (its extension chooses the format, and
/// it names the file in errors), `bytes` its content.
pub fn import(name: &str, bytes: &[u8], opts: &ImportOptions) -> Result<Anatomy, AnatomyError> {
    let err = |problem| AnatomyError {
        file: name.to_string(),
        problem,
    };
    let format = Format::from_name(name).ok_or_else(|| {
        err(Problem::Unsupported(
            "unknown extension (expected .csv, .json or .vtp)".into(),
        ))
    })?;
    let a = parse(format, bytes, opts.units).map_err(err)?;
    a.process(opts).map_err(err)
}

/// Parses bytes of a format into metres (no checks beyond the format's own).
pub fn parse(format: Format, bytes: &[u8], units: Option<Units>) -> Result<Anatomy, Problem> {
    let need_units =
        || units.ok_or_else(|| Problem::Units("not given (say `m` or `mm`)".to_string()));
    let (raw, units) = match format {
        Format::Csv => (csv::parse(bytes)?, need_units()?),
        Format::Vtp => (vtp::parse(bytes)?, need_units()?),
        Format::Json => {
            let (raw, own) = json::parse(bytes)?;
            let u = match (own, units) {
                (Some(a), Some(b)) if a != b => {
                    return Err(Problem::Units(format!(
                        "the file says \"{}\", the caller \"{}\"",
                        a.name(),
                        b.name()
                    )))
                }
                (Some(a), _) => a,
                (None, Some(b)) => b,
                (None, None) => {
                    return Err(Problem::Units(
                        "the file has no \"units\" and none were given (say `m` or `mm`)".into(),
                    ))
                }
            };
            (raw, u)
        }
    };
    // Check the radius sign in file units (so the message shows the file's value).
    check_basic(&raw)?;
    let k = units.to_metres();
    Ok(Anatomy {
        points: raw
            .points
            .iter()
            .map(|p| [p[0] * k, p[1] * k, p[2] * k])
            .collect(),
        radius: raw.radius.iter().map(|r| r * k).collect(),
    })
}

/// Fewer than 3 points, non-finite values, radius ≤ 0, zero-length segments.
fn check_basic(a: &Anatomy) -> Result<(), Problem> {
    if a.points.len() != a.radius.len() {
        return Err(Problem::Parse(format!(
            "{} points but {} radii",
            a.points.len(),
            a.radius.len()
        )));
    }
    for (index, (p, &r)) in a.points.iter().zip(&a.radius).enumerate() {
        for (c, &x) in p.iter().enumerate() {
            if !x.is_finite() {
                return Err(Problem::NonFinite {
                    what: ["x", "y", "z"][c],
                    index,
                    value: x,
                });
            }
        }
        if !r.is_finite() {
            return Err(Problem::NonFinite {
                what: "radius",
                index,
                value: r,
            });
        }
        if r <= 0.0 {
            return Err(Problem::NonPositiveRadius { index, value: r });
        }
    }
    if a.points.len() < 3 {
        return Err(Problem::TooFewPoints {
            count: a.points.len(),
        });
    }
    for index in 1..a.points.len() {
        if dist(&a.points[index], &a.points[index - 1]) <= 1e-12 * (1.0 + norm(&a.points[index])) {
            return Err(Problem::DuplicatePoint {
                index,
                point: a.points[index],
            });
        }
    }
    Ok(())
}

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn norm(a: &[f64; 3]) -> f64 {
    dist(a, &[0.0; 3])
}

impl Anatomy {
    /// Arc length of every point from the first [m].
    #[must_use]
    pub fn arc_lengths(&self) -> Vec<f64> {
        let mut s = Vec::with_capacity(self.points.len());
        let mut acc = 0.0;
        for k in 0..self.points.len() {
            if k > 0 {
                acc += dist(&self.points[k], &self.points[k - 1]);
            }
            s.push(acc);
        }
        s
    }

    /// Polyline length [m].
    #[must_use]
    pub fn length(&self) -> f64 {
        self.arc_lengths().last().copied().unwrap_or(0.0)
    }

    /// Smallest and largest lumen radius [m].
    #[must_use]
    pub fn radius_range(&self) -> (f64, f64) {
        self.radius
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &r| {
                (lo.min(r), hi.max(r))
            })
    }

    /// The checks of [`import`] on points already in metres, then the smoothing and resampling
    /// of `opts`, then the self-approach check on the result.
    pub fn process(self, opts: &ImportOptions) -> Result<Anatomy, Problem> {
        check_basic(&self)?;
        self.check_self_approach("")?;
        let mut a = self;
        if let Some(sigma) = opts.smoothing {
            if !(sigma.is_finite() && sigma >= 0.0) {
                return Err(Problem::Parameter(format!(
                    "smoothing = {sigma}: a finite length >= 0 [m]"
                )));
            }
            if sigma > 0.0 {
                a = a.smoothed(sigma);
            }
        }
        if let Some(ds) = opts.spacing {
            let len = a.length();
            if !(ds.is_finite() && ds > 0.0 && ds <= len / 2.0) {
                return Err(Problem::Parameter(format!(
                    "spacing = {ds}: a finite length > 0 and <= half the centreline ({len:.4} m) [m]"
                )));
            }
            a = a.resampled(ds);
        }
        if opts.smoothing.is_some_and(|s| s > 0.0) || opts.spacing.is_some() {
            check_basic(&a)?;
            a.check_self_approach(
                " (after smoothing/resampling; indices of the processed points)",
            )?;
        }
        Ok(a)
    }

    /// The lumen must not pass through itself: two points i < j farther apart along the
    /// centreline than π (r_i + r_j) (half the circumference of a bend that just closes) must
    /// be at least r_i + r_j apart. Checked on the points (O(n²)), so the spacing should be
    /// below the radius.
    pub fn check_self_approach(&self, after: &str) -> Result<(), Problem> {
        let s = self.arc_lengths();
        let n = self.points.len();
        for i in 0..n {
            for j in i + 1..n {
                let sum = self.radius[i] + self.radius[j];
                if s[j] - s[i] <= std::f64::consts::PI * sum {
                    continue;
                }
                let d = dist(&self.points[i], &self.points[j]);
                if d < sum {
                    return Err(Problem::SelfIntersection {
                        i,
                        j,
                        s_i: s[i],
                        s_j: s[j],
                        r_i: self.radius[i],
                        r_j: self.radius[j],
                        distance: d,
                        after: after.to_string(),
                    });
                }
            }
        }
        Ok(())
    }

    /// Gaussian smoothing of points and radii in arc length, standard deviation `sigma` [m],
    /// truncated at 3σ; the window shrinks symmetrically near the ends, so the end points stay
    /// where they are and a straight line stays straight.
    #[must_use]
    pub fn smoothed(&self, sigma: f64) -> Anatomy {
        let s = self.arc_lengths();
        let n = s.len();
        // Trapezoid weight of each point (its share of arc length), for uneven spacing.
        let w: Vec<f64> = (0..n)
            .map(|k| {
                let a = if k > 0 { s[k] - s[k - 1] } else { 0.0 };
                let b = if k + 1 < n { s[k + 1] - s[k] } else { 0.0 };
                0.5 * (a + b)
            })
            .collect();
        let len = s[n - 1];
        let mut out = self.clone();
        let mut lo = 0;
        for i in 0..n {
            let half = (3.0 * sigma).min(s[i]).min(len - s[i]);
            if half <= 0.0 {
                continue;
            }
            while s[lo] < s[i] - half - 1e-15 {
                lo += 1;
            }
            let (mut acc, mut r, mut wsum) = ([0.0; 3], 0.0, 0.0);
            let mut j = lo;
            while j < n && s[j] <= s[i] + half + 1e-15 {
                let d = (s[j] - s[i]) / sigma;
                let g = (-0.5 * d * d).exp() * w[j];
                for c in 0..3 {
                    acc[c] += g * self.points[j][c];
                }
                r += g * self.radius[j];
                wsum += g;
                j += 1;
            }
            if wsum > 0.0 {
                out.points[i] = [acc[0] / wsum, acc[1] / wsum, acc[2] / wsum];
                out.radius[i] = r / wsum;
            }
        }
        out
    }

    /// Resampled at uniform arc-length spacing close to `spacing` [m] (the length divided into
    /// round(length / spacing) ≥ 2 equal parts), points and radii linear along the polyline.
    #[must_use]
    pub fn resampled(&self, spacing: f64) -> Anatomy {
        let s = self.arc_lengths();
        let len = s[s.len() - 1];
        let m = ((len / spacing).round() as usize).max(2);
        let mut out = Anatomy {
            points: Vec::with_capacity(m + 1),
            radius: Vec::with_capacity(m + 1),
        };
        let mut k = 0;
        for q in 0..=m {
            let t = len * q as f64 / m as f64;
            while k + 2 < s.len() && s[k + 1] < t {
                k += 1;
            }
            let seg = s[k + 1] - s[k];
            let u = ((t - s[k]) / seg).clamp(0.0, 1.0);
            let (a, b) = (self.points[k], self.points[k + 1]);
            out.points.push([
                a[0] + u * (b[0] - a[0]),
                a[1] + u * (b[1] - a[1]),
                a[2] + u * (b[2] - a[2]),
            ]);
            out.radius
                .push(self.radius[k] + u * (self.radius[k + 1] - self.radius[k]));
        }
        out
    }

    /// The explicit centreline through the points.
    #[must_use]
    pub fn centreline_spec(&self, curve: AnatomyCurve) -> CentrelineSpec {
        let points = self.points.clone();
        match curve {
            AnatomyCurve::Spline => CentrelineSpec::Spline { points },
            AnatomyCurve::Polyline => CentrelineSpec::Polyline { points },
        }
    }

    /// The radius table by arc length along the points.
    #[must_use]
    pub fn radius_spec(&self) -> RadiusSpec {
        RadiusSpec::Table {
            s: self.arc_lengths(),
            value: self.radius.clone(),
        }
    }

    /// A scenario fragment with `colon.centreline` and `colon.radius` of this anatomy (what
    /// [`crate::Scenario::resolve_files`] puts in a scenario), as TOML.
    #[must_use]
    pub fn colon_fragment(&self, curve: AnatomyCurve) -> String {
        #[derive(Serialize)]
        struct Colon {
            centreline: CentrelineSpec,
            radius: RadiusSpec,
        }
        #[derive(Serialize)]
        struct Fragment {
            colon: Colon,
        }
        toml::to_string(&Fragment {
            colon: Colon {
                centreline: self.centreline_spec(curve),
                radius: self.radius_spec(),
            },
        })
        .expect("a centreline and radius table serialize")
    }

    /// The anatomy in a format, in `units` (VTP as ASCII); [`import`] reads it back.
    #[must_use]
    pub fn write(&self, format: Format, units: Units) -> String {
        let k = 1.0 / units.to_metres();
        let scaled = Anatomy {
            points: self
                .points
                .iter()
                .map(|p| [p[0] * k, p[1] * k, p[2] * k])
                .collect(),
            radius: self.radius.iter().map(|r| r * k).collect(),
        };
        match format {
            Format::Csv => csv::write(&scaled),
            Format::Json => json::write(&scaled, units),
            Format::Vtp => vtp::write_ascii(&scaled),
        }
    }
}

#[cfg(test)]
mod tests;
