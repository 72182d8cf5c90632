//! The case model: a case is a scenario (where one applies), a reference, metrics with
//! tolerances, and plots.

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

use serde::Serialize;

use crate::trace::Trace;

/// Acceptance rule of a metric.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Check {
    /// value ≤ limit.
    AtMost(f64),
    /// value ≥ limit.
    AtLeast(f64),
    /// lo ≤ value ≤ hi.
    Between(f64, f64),
    /// Reported, not checked.
    Info,
}

impl Check {
    /// Whether `v` passes.
    #[must_use]
    pub fn accepts(self, v: f64) -> bool {
        match self {
            Check::AtMost(l) => v <= l,
            Check::AtLeast(l) => v >= l,
            Check::Between(lo, hi) => v >= lo && v <= hi,
            Check::Info => true,
        }
    }
}

fn num(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e4 || v.abs() < 1e-3 {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}

impl fmt::Display for Check {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Check::AtMost(l) => write!(f, "≤ {}", num(*l)),
            Check::AtLeast(l) => write!(f, "≥ {}", num(*l)),
            Check::Between(lo, hi) => write!(f, "{} … {}", num(*lo), num(*hi)),
            Check::Info => write!(f, "(info)"),
        }
    }
}

/// A measured quantity with its tolerance.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metric {
    pub name: String,
    pub value: f64,
    pub unit: String,
    pub check: Check,
    pub passed: bool,
}

impl Metric {
    /// A checked metric (a NaN value fails unless the check is `Info`).
    pub fn new(
        name: impl Into<String>,
        value: f64,
        unit: impl Into<String>,
        check: Check,
    ) -> Metric {
        let passed = check == Check::Info || (value.is_finite() && check.accepts(value));
        Metric {
            name: name.into(),
            value,
            unit: unit.into(),
            check,
            passed,
        }
    }
    /// value ≤ limit.
    pub fn at_most(
        name: impl Into<String>,
        value: f64,
        unit: impl Into<String>,
        limit: f64,
    ) -> Metric {
        Metric::new(name, value, unit, Check::AtMost(limit))
    }
    /// value ≥ limit.
    pub fn at_least(
        name: impl Into<String>,
        value: f64,
        unit: impl Into<String>,
        limit: f64,
    ) -> Metric {
        Metric::new(name, value, unit, Check::AtLeast(limit))
    }
    /// lo ≤ value ≤ hi.
    pub fn between(
        name: impl Into<String>,
        value: f64,
        unit: impl Into<String>,
        lo: f64,
        hi: f64,
    ) -> Metric {
        Metric::new(name, value, unit, Check::Between(lo, hi))
    }
    /// Reported only.
    pub fn info(name: impl Into<String>, value: f64, unit: impl Into<String>) -> Metric {
        Metric::new(name, value, unit, Check::Info)
    }
    /// A boolean condition (1 = true), required true.
    pub fn flag(name: impl Into<String>, ok: bool) -> Metric {
        Metric::new(name, f64::from(u8::from(ok)), "", Check::AtLeast(1.0))
    }
    /// The value formatted for the report.
    #[must_use]
    pub fn value_text(&self) -> String {
        num(self.value)
    }
}

/// What a case produced.
#[derive(Debug, Clone, Default)]
pub struct CaseOutput {
    pub metrics: Vec<Metric>,
    /// Plot files, relative to the output directory.
    pub plots: Vec<String>,
    /// Other files written (CSV, VTK, JSON), relative to the output directory.
    pub files: Vec<String>,
    /// Free-text findings for the report.
    pub notes: Vec<String>,
    /// Set when the case could not run in this environment (e.g. no Python venv); a skipped
    /// case does not fail the run.
    pub skipped: Option<String>,
}

/// Outcome of one case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Status {
    Pass,
    Fail,
    Skip,
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Status::Pass => "PASS",
            Status::Fail => "FAIL",
            Status::Skip => "SKIP",
        })
    }
}

/// A case's full result.
#[derive(Debug, Clone)]
pub struct CaseResult {
    pub name: &'static str,
    pub title: &'static str,
    pub reference: &'static str,
    pub scenario: Option<&'static str>,
    pub status: Status,
    pub output: CaseOutput,
    /// Error that stopped the case (status Fail).
    pub error: Option<String>,
    pub seconds: f64,
}

/// Shared state of one validation run: output directory and runs reused by several cases.
#[derive(Debug)]
pub struct Ctx {
    pub out_dir: PathBuf,
    fig12: OnceLock<Result<Arc<Trace>, String>>,
    log: Mutex<Vec<String>>,
}

impl Ctx {
    /// A context writing into `out_dir` (created).
    pub fn new(out_dir: &Path) -> std::io::Result<Ctx> {
        std::fs::create_dir_all(out_dir)?;
        Ok(Ctx {
            out_dir: out_dir.to_path_buf(),
            fig12: OnceLock::new(),
            log: Mutex::new(Vec::new()),
        })
    }

    /// The Fig. 12 run (default scenario, frames every 0.5 s), computed once and shared by
    /// the Fig. 12 curve and picture cases.
    pub fn fig12_trace(&self) -> anyhow::Result<Arc<Trace>> {
        self.fig12
            .get_or_init(|| {
                crate::trace::run_scenario(&crate::cases::fig12::scenario(), 0.5)
                    .map(Arc::new)
                    .map_err(|e| format!("{e:#}"))
            })
            .clone()
            .map_err(|e| anyhow::anyhow!(e))
    }

    /// Path of a file in the output directory.
    #[must_use]
    pub fn path(&self, name: &str) -> PathBuf {
        self.out_dir.join(name)
    }

    /// Appends a line to the run log.
    pub fn log(&self, line: String) {
        self.log.lock().expect("log lock").push(line);
    }
}

/// A catalogue entry.
#[derive(Clone, Copy)]
pub struct CaseSpec {
    /// Short name (`--case NAME`).
    pub name: &'static str,
    pub title: &'static str,
    /// Reference and its provenance.
    pub reference: &'static str,
    /// Scenario file in the repository, where one applies.
    pub scenario: Option<&'static str>,
    /// Part of the fast set run by the test suite.
    pub fast: bool,
    /// Rough relative cost (schedules expensive cases first).
    pub cost: u32,
    pub run: fn(&Ctx) -> anyhow::Result<CaseOutput>,
}

impl fmt::Debug for CaseSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("CaseSpec")
            .field("name", &self.name)
            .finish()
    }
}
