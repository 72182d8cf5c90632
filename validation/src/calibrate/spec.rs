//! The calibration spec (`ves calibrate SPEC.toml`) and its target curve.
//!
//! ```toml
//! [target]
//! file = "colon_wall_target.csv"   # relative to the spec; columns indentation_m, force_n and
//!                                  # position_fraction (a/L) or position_m (a)
//! [rig]                            # the fixed rest of the poke setup (all optional, see PokeRig)
//! span = 0.25
//! elements = 10
//! [fit]                            # each of the three: a log-spaced grid, or a fixed value
//! bending_stiffness = { min = 0.01, max = 0.2, points = 5 }   # colon.body [N m^2]
//! axial_stiffness = { min = 50.0, max = 2000.0, points = 5 }  # colon.body [N]
//! wall_stiffness = { value = 8.0e4 }                          # contact [N/m^2]
//! [refine]
//! max_iterations = 30              # Levenberg–Marquardt iterations after the grid (0 = none)
//! ```
//!
//! Every table denies unknown fields; values out of range are errors naming the field.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::poke::PokeRig;
use super::CalibrationError;

/// Names of the three parameters, in the order of [`super::poke::PokeParams::to_array`].
pub const PARAMETERS: [&str; 3] = ["bending_stiffness", "axial_stiffness", "wall_stiffness"];
/// Where each parameter goes in a scenario.
pub const PARAMETER_TABLES: [&str; 3] = ["colon.body", "colon.body", "contact"];
/// Units of each parameter.
pub const PARAMETER_UNITS: [&str; 3] = ["N m^2", "N", "N/m^2"];
/// Largest grid per parameter.
pub const MAX_POINTS: usize = 50;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecFile {
    target: TargetTable,
    #[serde(default)]
    rig: RigTable,
    fit: FitTable,
    #[serde(default)]
    refine: RefineTable,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct TargetTable {
    file: PathBuf,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RigTable {
    span: Option<f64>,
    elements: Option<usize>,
    lumen_radius: Option<f64>,
    scope_radius: Option<f64>,
    poker_length: Option<f64>,
    samples: Option<usize>,
    settle_steps: Option<usize>,
    colon_drag: Option<f64>,
    step: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct FitTable {
    bending_stiffness: ParamTable,
    axial_stiffness: ParamTable,
    wall_stiffness: ParamTable,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ParamTable {
    min: Option<f64>,
    max: Option<f64>,
    points: Option<usize>,
    value: Option<f64>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RefineTable {
    max_iterations: Option<usize>,
}

/// One parameter: fitted over a log-spaced grid, or fixed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Param {
    Grid { min: f64, max: f64, points: usize },
    Fixed(f64),
}

impl Param {
    /// The grid values (log-spaced from min to max; one point = their geometric mean), or
    /// the fixed value.
    #[must_use]
    pub fn values(&self) -> Vec<f64> {
        match *self {
            Param::Fixed(v) => vec![v],
            Param::Grid { min, max, points } => {
                if points == 1 {
                    return vec![(min * max).sqrt()];
                }
                let (l0, l1) = (min.ln(), max.ln());
                (0..points)
                    .map(|k| (l0 + (l1 - l0) * k as f64 / (points - 1) as f64).exp())
                    .collect()
            }
        }
    }
    /// Whether the parameter is fitted.
    #[must_use]
    pub fn fitted(&self) -> bool {
        matches!(self, Param::Grid { .. })
    }
}

/// A validated spec.
#[derive(Debug, Clone, PartialEq)]
pub struct Spec {
    /// Target CSV (resolved against the spec's directory).
    pub target_file: PathBuf,
    pub rig: PokeRig,
    /// [EI, EA, K_d].
    pub params: [Param; 3],
    /// Levenberg–Marquardt iterations after the grid.
    pub max_iterations: usize,
}

impl Spec {
    /// Replaces every grid's point count (`ves calibrate --grid N`).
    ///
    /// # Errors
    /// [`CalibrationError::Spec`] on `--grid` out of 1..=[`MAX_POINTS`].
    pub fn with_grid_points(mut self, n: usize) -> Result<Spec, CalibrationError> {
        if !(1..=MAX_POINTS).contains(&n) {
            return Err(CalibrationError::spec(
                "--grid",
                n,
                format!("an integer in 1..={MAX_POINTS}"),
            ));
        }
        for p in &mut self.params {
            if let Param::Grid { points, .. } = p {
                *points = n;
            }
        }
        Ok(self)
    }
}

fn positive(field: &str, v: f64) -> Result<f64, CalibrationError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(CalibrationError::spec(field, v, "a finite number > 0"))
    }
}

fn param(name: &str, t: &ParamTable) -> Result<Param, CalibrationError> {
    let f = format!("fit.{name}");
    match (t.min, t.max, t.points, t.value) {
        (None, None, None, Some(v)) => Ok(Param::Fixed(positive(&format!("{f}.value"), v)?)),
        (Some(min), Some(max), Some(points), None) => {
            positive(&format!("{f}.min"), min)?;
            positive(&format!("{f}.max"), max)?;
            if max < min {
                return Err(CalibrationError::spec(
                    format!("{f}.max"),
                    max,
                    format!(">= {f}.min ({min})"),
                ));
            }
            if !(1..=MAX_POINTS).contains(&points) {
                return Err(CalibrationError::spec(
                    format!("{f}.points"),
                    points,
                    format!("an integer in 1..={MAX_POINTS} (an empty grid fits nothing)"),
                ));
            }
            if points > 1 && max == min {
                return Err(CalibrationError::spec(
                    format!("{f}.max"),
                    max,
                    format!("> {f}.min for a grid of {points} points"),
                ));
            }
            Ok(Param::Grid { min, max, points })
        }
        _ => Err(CalibrationError::Spec {
            field: f,
            value: format!(
                "min = {:?}, max = {:?}, points = {:?}, value = {:?}",
                t.min, t.max, t.points, t.value
            ),
            allowed: "either `min`, `max` and `points` (a log-spaced grid) or `value` (fixed)"
                .into(),
        }),
    }
}

/// Parses and validates a spec; `dir` is the spec's directory (the target file is relative
/// to it), `file` its name for messages.
///
/// # Errors
/// [`CalibrationError::Parse`] (syntax, unknown or missing field), [`CalibrationError::Spec`]
/// naming the field.
pub fn parse_spec(text: &str, dir: &Path, file: &str) -> Result<Spec, CalibrationError> {
    let s: SpecFile = toml::from_str(text).map_err(|e| CalibrationError::Parse {
        file: file.to_string(),
        message: e.to_string(),
    })?;
    let d = PokeRig::default();
    let r = &s.rig;
    let rig = PokeRig {
        span: r.span.unwrap_or(d.span),
        elements: r.elements.unwrap_or(d.elements),
        lumen_radius: r.lumen_radius.unwrap_or(d.lumen_radius),
        scope_radius: r.scope_radius.unwrap_or(d.scope_radius),
        poker_length: r.poker_length.unwrap_or(d.poker_length),
        samples: r.samples.unwrap_or(d.samples),
        settle_steps: r.settle_steps.unwrap_or(d.settle_steps),
        colon_drag: r.colon_drag.unwrap_or(d.colon_drag),
        step: r.step.unwrap_or(d.step),
    };
    rig.validate()?;
    let params = [
        param(PARAMETERS[0], &s.fit.bending_stiffness)?,
        param(PARAMETERS[1], &s.fit.axial_stiffness)?,
        param(PARAMETERS[2], &s.fit.wall_stiffness)?,
    ];
    if !params.iter().any(Param::fitted) {
        return Err(CalibrationError::Spec {
            field: "fit".into(),
            value: "every parameter fixed".into(),
            allowed: "at least one parameter with a grid (`min`, `max`, `points`)".into(),
        });
    }
    let max_iterations = s.refine.max_iterations.unwrap_or(30);
    if max_iterations > 1000 {
        return Err(CalibrationError::spec(
            "refine.max_iterations",
            max_iterations,
            "an integer in 0..=1000",
        ));
    }
    if s.target.file.as_os_str().is_empty() {
        return Err(CalibrationError::spec(
            "target.file",
            "\"\"",
            "a CSV file name",
        ));
    }
    Ok(Spec {
        target_file: dir.join(&s.target.file),
        rig,
        params,
        max_iterations,
    })
}

/// One target curve: force against indentation at one poke position.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetCurve {
    /// Poke position a [m].
    pub position: f64,
    /// Indentations [m], strictly increasing, > 0.
    pub indentation: Vec<f64>,
    /// Forces [N].
    pub force: Vec<f64>,
}

/// Parses a target CSV (comment lines start with `#`): a header `indentation_m,force_n,`
/// then `position_fraction` (a/L, with `span` the rig's) or `position_m`. Rows of the same
/// position form one curve, in the order of the file; its indentations must increase.
///
/// # Errors
/// [`CalibrationError::Spec`] naming `target.file` and the row and column.
pub fn parse_target(
    text: &str,
    span: f64,
    file: &str,
) -> Result<Vec<TargetCurve>, CalibrationError> {
    let field = |row: usize, col: &str| format!("target.file ({file}) line {row} `{col}`");
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((hline, header)) = lines.next() else {
        return Err(CalibrationError::spec(
            format!("target.file ({file})"),
            "no header",
            "a header `indentation_m,force_n,position_fraction` (or `position_m`) and rows",
        ));
    };
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    let fraction =
        match cols.as_slice() {
            ["indentation_m", "force_n", "position_fraction"] => true,
            ["indentation_m", "force_n", "position_m"] => false,
            _ => return Err(CalibrationError::spec(
                format!("target.file ({file}) line {hline}"),
                format!("header {header:?}"),
                "`indentation_m,force_n,position_fraction` or `indentation_m,force_n,position_m`",
            )),
        };
    let pos_col = cols[2];
    let mut curves: Vec<TargetCurve> = Vec::new();
    for (row, line) in lines {
        let vals: Vec<&str> = line.split(',').map(str::trim).collect();
        if vals.len() != 3 {
            return Err(CalibrationError::spec(
                format!("target.file ({file}) line {row}"),
                format!("{} columns", vals.len()),
                "3 columns",
            ));
        }
        let num = |k: usize| -> Result<f64, CalibrationError> {
            vals[k]
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    CalibrationError::spec(
                        field(row, cols[k]),
                        format!("{:?}", vals[k]),
                        "a finite number",
                    )
                })
        };
        let (d, f, p) = (num(0)?, num(1)?, num(2)?);
        if d <= 0.0 {
            return Err(CalibrationError::spec(
                field(row, "indentation_m"),
                d,
                "> 0",
            ));
        }
        if f < 0.0 {
            return Err(CalibrationError::spec(
                field(row, "force_n"),
                f,
                ">= 0 (the wall pushes)",
            ));
        }
        let a = if fraction {
            if !(p > 0.0 && p < 1.0) {
                return Err(CalibrationError::spec(
                    field(row, pos_col),
                    p,
                    "0 < a/L < 1",
                ));
            }
            p * span
        } else {
            if !(p > 0.0 && p < span) {
                return Err(CalibrationError::spec(
                    field(row, pos_col),
                    p,
                    format!("0 < a < rig.span ({span} m)"),
                ));
            }
            p
        };
        match curves
            .iter_mut()
            .find(|c| (c.position - a).abs() <= 1e-12 * span)
        {
            Some(c) => {
                let last = *c.indentation.last().unwrap_or(&0.0);
                if d <= last {
                    return Err(CalibrationError::spec(
                        field(row, "indentation_m"),
                        d,
                        format!(
                            "> {last} (the previous row at a = {a} m): indentations must increase \
                             along each position's curve"
                        ),
                    ));
                }
                c.indentation.push(d);
                c.force.push(f);
            }
            None => curves.push(TargetCurve {
                position: a,
                indentation: vec![d],
                force: vec![f],
            }),
        }
    }
    if curves.is_empty() {
        return Err(CalibrationError::spec(
            format!("target.file ({file})"),
            "no rows",
            "at least one row",
        ));
    }
    Ok(curves)
}

/// Reads and validates the spec at `path` and its target file.
///
/// # Errors
/// [`CalibrationError::Io`] for a file that cannot be read (`spec` or `target.file`), and the
/// errors of [`parse_spec`] and [`parse_target`].
pub fn load(path: &Path) -> Result<(Spec, Vec<TargetCurve>), CalibrationError> {
    let io = |field: &str, p: &Path, e: std::io::Error| CalibrationError::Io {
        field: field.to_string(),
        path: p.display().to_string(),
        message: e.to_string(),
    };
    let text = std::fs::read_to_string(path).map_err(|e| io("spec", path, e))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let spec = parse_spec(&text, dir, &path.display().to_string())?;
    let csv = std::fs::read_to_string(&spec.target_file)
        .map_err(|e| io("target.file", &spec.target_file, e))?;
    let target = parse_target(&csv, spec.rig.span, &spec.target_file.display().to_string())?;
    Ok((spec, target))
}
