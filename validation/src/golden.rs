//! Golden CSV files (`validation/golden/*.csv`): regression references for the test suite.
//!
//! A golden is a CSV with a header line and numeric rows. [`check`] compares a freshly
//! produced CSV with the stored one column by column with a per-column tolerance
//! `|new − old| ≤ abs + rel·max|old column|`; with `VES_UPDATE_GOLDEN=1` in the environment it
//! rewrites the stored file instead (and passes).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

/// Tolerance of one column.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tol {
    /// Absolute part.
    pub abs: f64,
    /// Relative part, times the column's largest magnitude.
    pub rel: f64,
}

/// Directory of the goldens in the source tree.
#[must_use]
pub fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("golden")
}

/// Whether goldens should be rewritten (`VES_UPDATE_GOLDEN=1`).
#[must_use]
pub fn updating() -> bool {
    std::env::var("VES_UPDATE_GOLDEN").is_ok_and(|v| v == "1" || v == "true")
}

/// A parsed CSV table.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

/// Parses a numeric CSV with a header line.
pub fn parse(text: &str) -> Result<Table> {
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header: Vec<String> = lines
        .next()
        .context("empty CSV")?
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    let mut rows = Vec::new();
    for (k, l) in lines.enumerate() {
        let row: Vec<f64> = l
            .split(',')
            .map(|v| v.trim().parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .with_context(|| format!("row {}: {l:?}", k + 1))?;
        if row.len() != header.len() {
            bail!(
                "row {} has {} fields, header {}",
                k + 1,
                row.len(),
                header.len()
            );
        }
        rows.push(row);
    }
    Ok(Table { header, rows })
}

/// Compares `new` with the golden `name` (file in [`golden_dir`]); `tol(column)` gives each
/// column's tolerance. Returns the largest violation ratio (|Δ| / allowed, ≤ 1 passes) and a
/// description of the worst entry; errors on shape mismatch or a violation.
pub fn check(name: &str, new: &str, tol: impl Fn(&str) -> Tol) -> Result<f64> {
    let path = golden_dir().join(name);
    if updating() {
        std::fs::create_dir_all(golden_dir())?;
        std::fs::write(&path, new)?;
        eprintln!("golden {} written", path.display());
        return Ok(0.0);
    }
    let old = std::fs::read_to_string(&path).with_context(|| {
        format!(
            "missing golden {} (regenerate with VES_UPDATE_GOLDEN=1)",
            path.display()
        )
    })?;
    let (a, b) = (parse(&old)?, parse(new)?);
    if a.header != b.header {
        bail!("golden {name}: header {:?} != {:?}", a.header, b.header);
    }
    if a.rows.len() != b.rows.len() {
        bail!("golden {name}: {} rows, new {}", a.rows.len(), b.rows.len());
    }
    let mut worst = (0.0f64, String::new());
    for (c, col) in a.header.iter().enumerate() {
        let t = tol(col);
        let scale = a.rows.iter().map(|r| r[c].abs()).fold(0.0, f64::max);
        let allowed = t.abs + t.rel * scale;
        for (k, (ra, rb)) in a.rows.iter().zip(&b.rows).enumerate() {
            let d = (ra[c] - rb[c]).abs();
            let ratio = if allowed > 0.0 {
                d / allowed
            } else if d > 0.0 {
                f64::INFINITY
            } else {
                0.0
            };
            if ratio > worst.0 || ratio.is_nan() {
                worst = (
                    ratio,
                    format!(
                        "column {col} row {} (t = {}): golden {} new {} (allowed ±{allowed:.3e})",
                        k + 1,
                        ra[0],
                        ra[c],
                        rb[c]
                    ),
                );
            }
        }
    }
    if worst.0.is_nan() || worst.0 > 1.0 {
        bail!(
            "golden {name} differs: {} (regenerate with VES_UPDATE_GOLDEN=1 if intended)",
            worst.1
        );
    }
    Ok(worst.0)
}
