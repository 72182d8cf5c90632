//! Parameter sweeps (`ves sweep`): the spec, its samples and the scenario of each sample.
//!
//! A spec (TOML) names a base scenario (`case = "fig12"`, an embedded case as `ves run --case`,
//! or `scenario = "file.toml"`, relative to the spec's directory), an optional `duration`
//! override, the parameters (`[[parameter]]`: a dotted `path` into the scenario's TOML, with
//! `values = [...]` or `range = [min, max]`), the design (`[design]`: `kind = "grid"`, or
//! `kind = "lhs"` with `samples` and `seed`) and the `outputs` that go in the CSV. Nothing
//! here runs a simulation: [`Sweep::load`] checks the spec and builds and validates every
//! sample's scenario, [`crate::sweep_cmd`] runs them.
//!
//! Paths address the base scenario as written out in full ([`Scenario::to_toml_string`]:
//! defaults included), keys separated by dots and array entries by `[i]`, e.g.
//! `contact.mu_static`, `drive.thrust.value`, `colon.body.tethers[0].stiffness_per_length`,
//! `gravity[2]`.
//! A value replaces one of the same type (an integer may replace a float); a field the base
//! leaves at its unwritten default may be named too, its table's schema then checks the name.
//!
//! Designs: `grid` is the product of every parameter's levels (its `values`, or `levels`
//! equally spaced points of its `range`, ends included), the last parameter varying fastest.
//! `lhs` is a Latin hypercube of `samples` points (McKay, Beckman and Conover 1979): each
//! parameter's unit interval is cut into `samples` equal strata, a random permutation gives
//! each sample its stratum and a uniform draw its place inside it, so every stratum of every
//! parameter is hit exactly once; a `values` list is split into the same strata in order
//! (entry ⌊k·u⌋ of k entries at position u). The random numbers are SplitMix64 (Steele, Lea
//! and Flood 2014) seeded by `seed`: the same spec gives the same samples on every machine.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use serde::Deserialize;
use toml::Value;
use ves_physics::metrics::{MetricsSummary, METRIC_FIELDS};
use ves_physics::runner::RunSummary;
use ves_physics::Scenario;

use crate::run_stats::RunStats;

/// Loads a base scenario: a file, or an embedded case (`ves run`'s loader).
pub type LoadBase<'a> = &'a dyn Fn(Option<&Path>, Option<&str>) -> Result<Scenario>;

/// Most samples a sweep may have.
pub const MAX_SAMPLES: usize = 1_000_000;

/// The spec file as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecFile {
    case: Option<String>,
    scenario: Option<PathBuf>,
    duration: Option<f64>,
    design: DesignFile,
    #[serde(default, rename = "parameter")]
    parameters: Vec<ParameterFile>,
    outputs: Option<Vec<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DesignFile {
    kind: String,
    levels: Option<usize>,
    samples: Option<usize>,
    seed: Option<u64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ParameterFile {
    path: String,
    values: Option<Vec<Value>>,
    range: Option<[f64; 2]>,
    levels: Option<usize>,
}

/// The experimental design.
#[derive(Debug, Clone, PartialEq)]
pub enum Design {
    /// Every combination of the parameters' levels.
    Grid,
    /// A Latin hypercube of `samples` points drawn with `seed`.
    Lhs { samples: usize, seed: u64 },
}

/// What a parameter takes.
#[derive(Debug, Clone, PartialEq)]
pub enum Domain {
    /// These values (grid: each one; lhs: as equal strata of the unit interval).
    Values(Vec<Value>),
    /// A float in [min, max] (grid: `levels` equally spaced points).
    Range {
        min: f64,
        max: f64,
        levels: Option<usize>,
    },
}

/// A key of a parameter path: a table field or an array entry.
#[derive(Debug, Clone, PartialEq)]
enum Key {
    Field(String),
    Index(usize),
}

/// One swept scenario field.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// The dotted path as written in the spec.
    pub path: String,
    keys: Vec<Key>,
    pub domain: Domain,
}

/// A checked spec with its samples and their scenarios.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// Where the base scenario came from (`--case fig12`, or the file).
    pub base_name: String,
    pub design: Design,
    pub parameters: Vec<Parameter>,
    /// Output columns, in order (names of [`OUTPUTS`] or of the trainee metrics).
    pub outputs: Vec<String>,
    /// Every sample's values, one per parameter.
    pub samples: Vec<Vec<Value>>,
    /// Every sample's scenario, validated.
    pub scenarios: Vec<Scenario>,
    /// Hash of what determines the results: base scenario, samples, outputs.
    pub hash: String,
}

/// The result of one run, as the outputs are computed from it.
pub struct RunResult {
    pub stats: RunStats,
    pub summary: RunSummary,
    pub metrics: MetricsSummary,
}

/// An output column of the sweep CSV besides the trainee metrics: its name and how it is
/// computed from the run.
pub type Output = (&'static str, fn(&RunResult) -> f64);

/// The outputs besides the trainee metrics ([`METRIC_FIELDS`], their value at the end of the
/// run, may be named too). The first seven are the default columns: the run summary's numbers.
pub const OUTPUTS: &[Output] = &[
    // handle force of largest magnitude [N] (signed: a pull is negative)
    ("peak_handle_force", |r| r.stats.handle_force_peak.value),
    // time-weighted mean |handle force| [N]
    ("mean_handle_force", |r| r.stats.mean_handle_force()),
    // insertion depth at the end [m]
    ("final_depth", |r| r.stats.depth_end),
    // largest tip arc length along the centreline [m]
    ("arc_reached", |r| r.metrics.last.arc_reached),
    // first time the tip reached the cecum [s]; -1: not reached
    ("time_to_cecum", |r| r.metrics.last.time_to_cecum),
    // time spent in a loop [s]
    ("loop_time", |r| r.metrics.loop_time),
    // conic solves that failed and were retried with halved steps
    ("solver_failures", |r| r.summary.retries as f64),
    // internal steps taken
    ("steps", |r| r.summary.steps as f64),
    // simulated time [s]
    ("sim_time", |r| r.summary.sim_time),
    // largest |handle torque| [N.m]
    ("peak_handle_torque", |r| r.stats.handle_torque_peak.value),
    // largest single contact force inside the body [N]
    ("max_wall_force", |r| r.stats.wall_force_peak.value),
    // largest tether stretch of a deformable colon [m]
    ("max_tether_stretch", |r| r.stats.tether_stretch_peak.value),
    // solves accepted as almost solved
    ("almost_solved", |r| r.summary.almost_solved as f64),
    // steps redone in halves by the energy guard
    ("energy_retries", |r| r.summary.energy_retries as f64),
    // mean interior-point iterations per step
    ("mean_iterations", |r| r.summary.mean_iterations),
];

/// How many of [`OUTPUTS`] are the default columns.
const DEFAULT_OUTPUTS: usize = 7;

/// The value of output `name` (one of [`OUTPUTS`] or [`METRIC_FIELDS`]; checked by
/// [`Sweep::load`]).
#[must_use]
pub fn output_value(name: &str, r: &RunResult) -> f64 {
    if let Some((_, value)) = OUTPUTS.iter().find(|o| o.0 == name) {
        return value(r);
    }
    METRIC_FIELDS
        .iter()
        .position(|f| f.name == name)
        .map_or(f64::NAN, |k| r.metrics.last.value(k))
}

fn check_output(name: &str) -> Result<()> {
    if OUTPUTS.iter().any(|o| o.0 == name) || METRIC_FIELDS.iter().any(|f| f.name == name) {
        return Ok(());
    }
    let all: Vec<&str> = OUTPUTS
        .iter()
        .map(|o| o.0)
        .chain(METRIC_FIELDS.iter().map(|f| f.name))
        .collect();
    bail!(
        "invalid value for `outputs`: {name:?} (allowed: {})",
        all.join(", ")
    )
}

impl Sweep {
    /// Reads the spec file `path` and builds the sweep; the base scenario comes from
    /// `load_base(file, case)` (`ves run`'s loader).
    pub fn load(path: &Path, load_base: LoadBase) -> Result<Sweep> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read sweep spec {}", path.display()))?;
        Sweep::from_toml_str(&text, path.parent().unwrap_or(Path::new("")), load_base)
            .with_context(|| format!("in sweep spec {}", path.display()))
    }

    /// Builds the sweep of the spec `text`; a base scenario file is relative to `dir`.
    pub fn from_toml_str(text: &str, dir: &Path, load_base: LoadBase) -> Result<Sweep> {
        let spec: SpecFile = toml::from_str(text).map_err(|e| anyhow!("does not parse: {e}"))?;
        let (mut base, base_name) = match (&spec.case, &spec.scenario) {
            (Some(c), None) => (load_base(None, Some(c))?, format!("--case {c}")),
            (None, Some(f)) => {
                let f = dir.join(f);
                (load_base(Some(&f), None)?, f.display().to_string())
            }
            _ => bail!("give the base scenario as exactly one of `case` (an embedded case, `ves scenario list`) or `scenario` (a file)"),
        };
        if let Some(d) = spec.duration {
            base.duration = d;
            base.validate().context("`duration` override")?;
        }
        let design = match spec.design.kind.as_str() {
            "grid" => {
                if spec.design.samples.is_some() || spec.design.seed.is_some() {
                    bail!(
                        "`design.samples` and `design.seed` go with kind = \"lhs\", not \"grid\""
                    );
                }
                Design::Grid
            }
            "lhs" => {
                if spec.design.levels.is_some() {
                    bail!("`design.levels` goes with kind = \"grid\", not \"lhs\"");
                }
                let samples = spec
                    .design
                    .samples
                    .ok_or_else(|| anyhow!("kind = \"lhs\" needs `design.samples`"))?;
                if !(1..=MAX_SAMPLES).contains(&samples) {
                    bail!("invalid value for `design.samples`: {samples} (allowed: 1 ..= {MAX_SAMPLES})");
                }
                let seed = spec
                    .design
                    .seed
                    .ok_or_else(|| anyhow!("kind = \"lhs\" needs `design.seed`"))?;
                Design::Lhs { samples, seed }
            }
            k => bail!("invalid value for `design.kind`: {k:?} (allowed: \"grid\", \"lhs\")"),
        };
        if spec.parameters.is_empty() {
            bail!("no `[[parameter]]`: a sweep needs at least one");
        }
        let base_value: Value = toml::from_str::<toml::Table>(&base.to_toml_string())
            .map(Value::Table)
            .expect("a scenario writes valid TOML");
        let mut parameters = Vec::new();
        for p in spec.parameters {
            if parameters.iter().any(|q: &Parameter| q.path == p.path) {
                bail!("parameter {:?} is given twice", p.path);
            }
            let param = Parameter::new(p, &design, spec.design.levels)?;
            param.check_against(&base_value)?;
            parameters.push(param);
        }
        let outputs = match spec.outputs {
            None => OUTPUTS[..DEFAULT_OUTPUTS]
                .iter()
                .map(|o| o.0.to_owned())
                .collect(),
            Some(o) => {
                if o.is_empty() {
                    bail!("`outputs` is empty (omit it for the default columns)");
                }
                for name in &o {
                    check_output(name)?;
                    if parameters.iter().any(|p| &p.path == name) {
                        bail!("output {name:?} has the name of a parameter column");
                    }
                }
                if let Some(d) = o.iter().enumerate().find(|(i, n)| o[..*i].contains(n)) {
                    bail!("output {:?} is given twice", d.1);
                }
                o
            }
        };
        let samples = match &design {
            Design::Grid => grid(&parameters)?,
            Design::Lhs { samples, seed } => lhs(&parameters, *samples, *seed),
        };
        let mut scenarios = Vec::with_capacity(samples.len());
        for (i, values) in samples.iter().enumerate() {
            let s = sample_scenario(&base_value, &parameters, values).with_context(|| {
                format!(
                    "sample {i} ({})",
                    assignments(&parameters, values).join(", ")
                )
            })?;
            scenarios.push(s);
        }
        let hash = spec_hash(&base, &parameters, &outputs, &samples);
        Ok(Sweep {
            base_name,
            design,
            parameters,
            outputs,
            samples,
            scenarios,
            hash,
        })
    }
}

/// `path = value` of each parameter of a sample.
#[must_use]
pub fn assignments(parameters: &[Parameter], values: &[Value]) -> Vec<String> {
    parameters
        .iter()
        .zip(values)
        .map(|(p, v)| format!("{} = {v}", p.path))
        .collect()
}

impl Parameter {
    fn new(p: ParameterFile, design: &Design, default_levels: Option<usize>) -> Result<Parameter> {
        let keys = parse_path(&p.path)?;
        let name = &p.path;
        let domain = match (p.values, p.range) {
            (Some(v), None) => {
                if p.levels.is_some() {
                    bail!("parameter {name:?}: `levels` goes with a `range`, not `values`");
                }
                if v.is_empty() {
                    bail!("parameter {name:?}: `values` is empty");
                }
                if let Some(bad) = v.iter().find(|x| !is_scalar(x)) {
                    bail!("parameter {name:?}: value {bad} is not a number, string or boolean");
                }
                Domain::Values(v)
            }
            (None, Some([min, max])) => {
                if !(min.is_finite() && max.is_finite() && min < max) {
                    bail!("parameter {name:?}: `range` [{min}, {max}]: expected finite min < max");
                }
                let levels = match design {
                    Design::Grid => {
                        let n = p.levels.or(default_levels).ok_or_else(|| {
                            anyhow!("parameter {name:?}: a `range` in a grid needs `levels` (here or in [design])")
                        })?;
                        if n < 2 {
                            bail!("parameter {name:?}: invalid value for `levels`: {n} (allowed: >= 2)");
                        }
                        Some(n)
                    }
                    Design::Lhs { .. } => {
                        if p.levels.is_some() {
                            bail!("parameter {name:?}: `levels` goes with a grid design, not lhs");
                        }
                        None
                    }
                };
                Domain::Range { min, max, levels }
            }
            _ => bail!("parameter {name:?}: give exactly one of `values` or `range`"),
        };
        Ok(Parameter {
            path: p.path,
            keys,
            domain,
        })
    }

    /// Checks that the path leads to a value of a matching type in the base scenario (or to
    /// an unwritten field of one of its tables, which the scenario's schema checks per sample).
    fn check_against(&self, base: &Value) -> Result<()> {
        let name = &self.path;
        let (parent, last) = self.keys.split_at(self.keys.len() - 1);
        let mut v = base;
        let mut at = String::new();
        for k in parent {
            v = child(v, k).ok_or_else(|| missing(name, &at, k, v))?;
            push_key(&mut at, k);
        }
        let target = match (child(v, &last[0]), &last[0], v) {
            (Some(t), ..) => t,
            // An unwritten default of a table: the scenario's schema checks the name.
            (None, Key::Field(_), Value::Table(_)) => return Ok(()),
            (None, k, _) => return Err(missing(name, &at, k, v)),
        };
        let want = type_name(target);
        if !is_scalar(target) {
            bail!("parameter {name:?}: the scenario's {name} is {want}, not a number, string or boolean (address a field inside it)");
        }
        match &self.domain {
            Domain::Range { .. } if !matches!(target, Value::Float(_)) => {
                bail!("parameter {name:?}: a `range` needs a float field, but {name} is {want} (list its `values`)")
            }
            Domain::Range { .. } => Ok(()),
            Domain::Values(vals) => {
                for x in vals {
                    let ok = match (target, x) {
                        (Value::Float(_), Value::Float(_) | Value::Integer(_)) => true,
                        (t, x) => std::mem::discriminant(t) == std::mem::discriminant(x),
                    };
                    if !ok {
                        bail!(
                            "parameter {name:?}: value {x} is {}, but the scenario's {name} is {want}",
                            type_name(x)
                        );
                    }
                }
                Ok(())
            }
        }
    }
}

fn is_scalar(v: &Value) -> bool {
    matches!(
        v,
        Value::Float(_) | Value::Integer(_) | Value::String(_) | Value::Boolean(_)
    )
}

fn type_name(v: &Value) -> &'static str {
    match v {
        Value::Float(_) => "a float",
        Value::Integer(_) => "an integer",
        Value::String(_) => "a string",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

fn push_key(at: &mut String, k: &Key) {
    match k {
        Key::Field(f) if at.is_empty() => at.push_str(f),
        Key::Field(f) => {
            at.push('.');
            at.push_str(f);
        }
        Key::Index(i) => {
            let _ = write!(at, "[{i}]");
        }
    }
}

fn child<'a>(v: &'a Value, k: &Key) -> Option<&'a Value> {
    match (v, k) {
        (Value::Table(t), Key::Field(f)) => t.get(f),
        (Value::Array(a), Key::Index(i)) => a.get(*i),
        _ => None,
    }
}

fn child_mut<'a>(v: &'a mut Value, k: &Key) -> Option<&'a mut Value> {
    match (v, k) {
        (Value::Table(t), Key::Field(f)) => t.get_mut(f),
        (Value::Array(a), Key::Index(i)) => a.get_mut(*i),
        _ => None,
    }
}

/// The error of a path that leaves the scenario at key `k` below `at` (value `v`).
fn missing(name: &str, at: &str, k: &Key, v: &Value) -> anyhow::Error {
    let here = if at.is_empty() {
        "the scenario".to_owned()
    } else {
        format!("the scenario's {at}")
    };
    let what = match (v, k) {
        (Value::Table(t), Key::Field(f)) => format!(
            "{here} has no field {f:?} (it has: {})",
            t.keys().map(String::as_str).collect::<Vec<_>>().join(", ")
        ),
        (Value::Array(a), Key::Index(i)) => {
            format!("{here} has {} entries, no entry [{i}]", a.len())
        }
        (v, Key::Field(f)) => format!("{here} is {}, it has no field {f:?}", type_name(v)),
        (v, Key::Index(i)) => format!("{here} is {}, it has no entry [{i}]", type_name(v)),
    };
    anyhow!("parameter {name:?} does not exist: {what}")
}

/// `a.b[2].c` → fields a, b, entry 2, field c.
fn parse_path(path: &str) -> Result<Vec<Key>> {
    let bad = |why: &str| {
        anyhow!("parameter path {path:?}: {why} (expected e.g. `contact.mu_static` or `colon.body.tethers[0].stiffness_per_length`)")
    };
    let mut keys = Vec::new();
    for part in path.split('.') {
        let (name, mut rest) = part.split_at(part.find('[').unwrap_or(part.len()));
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(bad(&format!("{part:?} is not a field name")));
        }
        keys.push(Key::Field(name.to_owned()));
        while !rest.is_empty() {
            let close = rest
                .find(']')
                .filter(|_| rest.starts_with('['))
                .ok_or_else(|| bad(&format!("{part:?}: unclosed or stray bracket")))?;
            let i: usize = rest[1..close]
                .parse()
                .map_err(|_| bad(&format!("{part:?}: {:?} is not an index", &rest[1..close])))?;
            keys.push(Key::Index(i));
            rest = &rest[close + 1..];
        }
    }
    Ok(keys)
}

/// The grid: every combination of the parameters' levels, the last one fastest.
fn grid(parameters: &[Parameter]) -> Result<Vec<Vec<Value>>> {
    let levels: Vec<Vec<Value>> = parameters
        .iter()
        .map(|p| match &p.domain {
            Domain::Values(v) => v.clone(),
            Domain::Range { min, max, levels } => {
                let n = levels.expect("a grid range has levels");
                (0..n)
                    .map(|i| {
                        Value::Float(if i + 1 == n {
                            *max
                        } else {
                            min + (max - min) * i as f64 / (n - 1) as f64
                        })
                    })
                    .collect()
            }
        })
        .collect();
    let total = levels
        .iter()
        .try_fold(1usize, |a, l| a.checked_mul(l.len()))
        .filter(|&n| n <= MAX_SAMPLES)
        .ok_or_else(|| anyhow!("the grid has more than {MAX_SAMPLES} samples"))?;
    Ok((0..total)
        .map(|mut k| {
            let mut v = vec![Value::Boolean(false); levels.len()];
            for (j, l) in levels.iter().enumerate().rev() {
                v[j] = l[k % l.len()].clone();
                k /= l.len();
            }
            v
        })
        .collect())
}

/// SplitMix64 (Steele, Lea and Flood 2014): a tiny generator with a fixed, documented output.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1) with 53 random bits.
    fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in 0..n (multiply-shift; the bias is below n / 2⁶⁴).
    fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next_u64()) * n as u128) >> 64) as usize
    }
}

/// The unit-cube positions of a Latin hypercube: `n` points, `dims` coordinates each; point
/// i's coordinate j lies in stratum `perm_j[i]` of n (Fisher–Yates permutation per dimension).
fn lhs_unit(dims: usize, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = SplitMix64(seed);
    let mut points = vec![vec![0.0; dims]; n];
    for j in 0..dims {
        let mut perm: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            perm.swap(i, rng.below(i + 1));
        }
        for (i, p) in points.iter_mut().enumerate() {
            p[j] = (perm[i] as f64 + rng.next_f64()) / n as f64;
        }
    }
    points
}

/// The Latin hypercube samples of the parameters.
fn lhs(parameters: &[Parameter], n: usize, seed: u64) -> Vec<Vec<Value>> {
    lhs_unit(parameters.len(), n, seed)
        .into_iter()
        .map(|u| {
            parameters
                .iter()
                .zip(u)
                .map(|(p, u)| match &p.domain {
                    Domain::Range { min, max, .. } => Value::Float(min + (max - min) * u),
                    Domain::Values(v) => {
                        v[((u * v.len() as f64) as usize).min(v.len() - 1)].clone()
                    }
                })
                .collect()
        })
        .collect()
}

/// The base scenario with a sample's values set, parsed and validated as a scenario file is
/// (and with the insertion range `ves run` checks).
fn sample_scenario(base: &Value, parameters: &[Parameter], values: &[Value]) -> Result<Scenario> {
    let mut v = base.clone();
    for (p, x) in parameters.iter().zip(values) {
        let (parent, last) = p.keys.split_at(p.keys.len() - 1);
        let mut at = &mut v;
        for k in parent {
            at = child_mut(at, k).expect("checked by Parameter::check_against");
        }
        let x = match (child(at, &last[0]), x) {
            (Some(Value::Float(_)), Value::Integer(i)) => Value::Float(*i as f64),
            _ => x.clone(),
        };
        match (at, &last[0]) {
            (Value::Table(t), Key::Field(f)) => {
                t.insert(f.clone(), x);
            }
            (Value::Array(a), Key::Index(i)) => a[*i] = x,
            _ => unreachable!("checked by Parameter::check_against"),
        }
    }
    let text = toml::to_string(&v).expect("a TOML value serializes");
    let s = Scenario::from_toml_str(&text)?;
    s.check_insertion_range()?;
    Ok(s)
}

/// FNV-1a, 64 bits: a stable fingerprint (not a security hash) of what decides the results.
fn spec_hash(
    base: &Scenario,
    parameters: &[Parameter],
    outputs: &[String],
    samples: &[Vec<Value>],
) -> String {
    let mut text = String::from("ves sweep 1\n");
    text.push_str(&base.to_toml_string());
    for p in parameters {
        let _ = writeln!(text, "parameter {}", p.path);
    }
    let _ = writeln!(text, "outputs {}", outputs.join(","));
    for (i, s) in samples.iter().enumerate() {
        let _ = writeln!(text, "{i} {}", assignments(parameters, s).join(" "));
    }
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// A number as the CSV writes it: the shortest text that reads back as the same f64.
#[must_use]
pub fn format_f64(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() || (1e-4..1e15).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// A CSV field: quoted when it holds a comma, a quote or a line break.
#[must_use]
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

/// A parameter value as a CSV field.
#[must_use]
pub fn value_field(v: &Value) -> String {
    match v {
        Value::Float(x) => format_f64(*x),
        Value::String(s) => csv_field(s),
        v => v.to_string(),
    }
}

/// Splits a CSV line into its fields (quotes as [`csv_field`] writes them).
#[must_use]
pub fn split_csv(line: &str) -> Vec<String> {
    let mut fields = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        let f = fields.last_mut().expect("one field at least");
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                f.push('"');
                chars.next();
            }
            '"' => quoted = !quoted,
            ',' if !quoted => fields.push(String::new()),
            c => f.push(c),
        }
    }
    fields
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load_case(file: Option<&Path>, case: Option<&str>) -> Result<Scenario> {
        assert!(file.is_none(), "tests use embedded cases");
        Ok(Scenario::case(case.unwrap_or("fig12"))?)
    }

    fn sweep(text: &str) -> Result<Sweep> {
        Sweep::from_toml_str(text, Path::new(""), &load_case)
    }

    fn err(text: &str) -> String {
        format!("{:#}", sweep(text).expect_err("spec must be refused"))
    }

    const LHS: &str = r#"
case = "fig12"
duration = 1.0
design = { kind = "lhs", samples = 7, seed = 42 }
[[parameter]]
path = "contact.mu_static"
range = [0.2, 0.5]
[[parameter]]
path = "drive.thrust.value"
range = [0.5, 2.0]
[[parameter]]
path = "solver.fixed_point_passes"
values = [0, 1, 2]
"#;

    #[test]
    fn lhs_hits_every_stratum_of_every_parameter_exactly_once() {
        for (n, seed) in [(1, 0), (2, 1), (7, 42), (100, 9), (1000, 12345)] {
            let pts = lhs_unit(4, n, seed);
            assert_eq!(pts.len(), n);
            for j in 0..4 {
                let mut hit = vec![0; n];
                for p in &pts {
                    assert!((0.0..1.0).contains(&p[j]));
                    hit[(p[j] * n as f64) as usize] += 1;
                }
                assert!(hit.iter().all(|&h| h == 1), "n {n} dim {j}: {hit:?}");
            }
        }
        // Through the spec, on the scenario's values: strata of [min, max].
        let s = sweep(LHS).unwrap();
        assert_eq!(s.samples.len(), 7);
        for (j, (min, max)) in [(0.2, 0.5), (0.5, 2.0)].into_iter().enumerate() {
            let mut strata: Vec<usize> = s
                .samples
                .iter()
                .map(|v| ((v[j].as_float().unwrap() - min) / (max - min) * 7.0) as usize)
                .collect();
            strata.sort_unstable();
            assert_eq!(strata, (0..7).collect::<Vec<_>>(), "parameter {j}");
        }
        // The values actually reach the scenarios.
        for (v, sc) in s.samples.iter().zip(&s.scenarios) {
            assert_eq!(Value::Float(sc.contact.mu_static), v[0]);
            assert_eq!(Value::Integer(sc.solver.fixed_point_passes as i64), v[2]);
            assert_eq!(sc.duration, 1.0);
        }
        // A list in equal strata: 7 samples over 3 entries hit each 2 or 3 times.
        for passes in 0..3 {
            let k = s
                .samples
                .iter()
                .filter(|v| v[2].as_integer() == Some(passes))
                .count();
            assert!((2..=3).contains(&k), "{passes}: {k}");
        }
    }

    #[test]
    fn lhs_is_reproducible_and_the_seed_matters() {
        let a = sweep(LHS).unwrap();
        let b = sweep(LHS).unwrap();
        assert_eq!(a.samples, b.samples);
        assert_eq!(a.hash, b.hash);
        let c = sweep(&LHS.replace("seed = 42", "seed = 43")).unwrap();
        assert_ne!(a.samples, c.samples);
        assert_ne!(a.hash, c.hash);
        // SplitMix64's published first output for seed 0 (the reference implementation).
        assert_eq!(SplitMix64(0).next_u64(), 0xe220_a839_7b1d_cdaf);
    }

    #[test]
    fn grid_is_the_product_of_the_levels_last_parameter_fastest() {
        let s = sweep(
            r#"
case = "fig12"
design = { kind = "grid", levels = 3 }
[[parameter]]
path = "solver.max_iterations"
values = [50, 80]
[[parameter]]
path = "contact.mu_kinetic"
range = [0.1, 0.2]
"#,
        )
        .unwrap();
        let f = |x: f64| Value::Float(x);
        let i = |x: i64| Value::Integer(x);
        assert_eq!(
            s.samples,
            vec![
                vec![i(50), f(0.1)],
                vec![i(50), f(0.1 + 0.1 * 0.5)],
                vec![i(50), f(0.2)],
                vec![i(80), f(0.1)],
                vec![i(80), f(0.1 + 0.1 * 0.5)],
                vec![i(80), f(0.2)],
            ]
        );
        assert_eq!(s.scenarios[4].solver.max_iterations, 80);
        assert_eq!(s.scenarios[4].contact.mu_kinetic, 0.15000000000000002);
        assert_eq!(s.outputs.len(), DEFAULT_OUTPUTS);
    }

    #[test]
    fn an_unchanged_scenario_round_trips_exactly() {
        // A sample of the base's own value is the base scenario (so a sweep sample equals
        // `ves run` of the same scenario).
        let s = sweep(
            r#"
case = "fig12"
design = { kind = "grid" }
[[parameter]]
path = "contact.mu_static"
values = [0.3]
"#,
        )
        .unwrap();
        assert_eq!(s.scenarios[0], Scenario::case("fig12").unwrap());
    }

    #[test]
    fn bad_paths_types_and_samples_are_named() {
        let grid = |path: &str, dom: &str| {
            format!("case = \"fig12\"\ndesign = {{ kind = \"grid\", levels = 2 }}\n[[parameter]]\npath = \"{path}\"\n{dom}\n")
        };
        let lhs_outputs = LHS.replace(
            "duration = 1.0",
            "duration = 1.0\noutputs = [\"peak_force\"]",
        );
        let cases = [
            (grid("contakt.mu_static", "values = [0.1]"), vec!["\"contakt.mu_static\" does not exist: the scenario has no field \"contakt\""]),
            (grid("contact.mu_static.x", "values = [0.1]"), vec!["the scenario's contact.mu_static is a float, it has no field \"x\""]),
            (grid("gravity[3]", "values = [0.1]"), vec!["the scenario's gravity has 3 entries, no entry [3]"]),
            (grid("contact", "values = [0.1]"), vec!["contact is a table, not a number"]),
            (grid("contact.mu_static", "values = [\"high\"]"), vec!["value \"high\" is a string, but the scenario's contact.mu_static is a float"]),
            (grid("scope.segments", "range = [3, 8]"), vec!["a `range` needs a float field, but scope.segments is an integer"]),
            (grid("contact.mu_static[", "values = [0.1]"), vec!["unclosed or stray bracket"]),
            // A field the base leaves unwritten: the scenario's schema names a wrong one.
            (grid("contact.mu_s", "values = [0.1]"), vec!["sample 0 (contact.mu_s = 0.1)", "unknown field `mu_s`"]),
            // A sample the scenario's validation refuses: named with its values.
            (grid("contact.mu_kinetic", "values = [0.1, 0.4]"), vec!["sample 1 (contact.mu_kinetic = 0.4)", "mu_kinetic"]),
            (grid("gravity[2]", "range = [-1.0, 1.0]\nlevels = 1"), vec!["invalid value for `levels`: 1"]),
            (grid("gravity[2]", "range = [-1.0, 1.0]").replace(", levels = 2", ""), vec!["a `range` in a grid needs `levels`"]),
            (grid("gravity[2]", "range = [1.0, -1.0]"), vec!["expected finite min < max"]),
            (grid("gravity[2]", "values = [1.0]\nrange = [0.0, 1.0]"), vec!["exactly one of `values` or `range`"]),
            (grid("gravity[2]", "values = [1.0]").replace("case = \"fig12\"\n", ""), vec!["exactly one of `case`"]),
            ("case = \"fig12\"\ndesign = { kind = \"lhs\", samples = 3 }\n[[parameter]]\npath = \"contact.mu_static\"\nrange = [0.1, 0.3]\n".to_owned(), vec!["needs `design.seed`"]),
            (lhs_outputs, vec!["invalid value for `outputs`: \"peak_force\"", "arc_reached"]),
            (LHS.replace("duration = 1.0", "duration = -1.0"), vec!["`duration` override", "duration"]),
        ];
        for (spec, wanted) in cases {
            let e = err(&spec);
            for w in wanted {
                assert!(e.contains(w), "lacks {w:?}: {e}\n{spec}");
            }
        }
    }

    #[test]
    fn csv_fields_round_trip() {
        for x in [0.1, 1.0, -2.5e-7, 1e300, 0.15000000000000002, 0.0, -1.0] {
            assert_eq!(format_f64(x).parse::<f64>().unwrap(), x);
        }
        let fields = ["1", "a, b", "say \"hi\"", ""];
        let line: Vec<String> = fields.iter().map(|f| csv_field(f)).collect();
        assert_eq!(split_csv(&line.join(",")), fields);
    }
}
