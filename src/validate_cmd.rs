//! `ves validate`: runs the validation suite (`ves-validation`) and writes the report.

use std::path::Path;
use std::sync::Mutex;
use std::time::Instant;

use anyhow::{bail, Result};
use ves_validation::{run_cases, Progress, Status};

/// Runs the cases matching `case` (all when `None`) into `out`; fails when a case fails.
pub fn run(case: Option<&str>, out: &Path) -> Result<()> {
    let t0 = Instant::now();
    let planned = Mutex::new(0usize);
    let done = Mutex::new(0usize);
    let progress = |p: &Progress| match p {
        Progress::Planned { cases } => {
            *planned.lock().expect("lock") = cases.len();
            eprintln!("validating {} case(s): {}", cases.len(), cases.join(", "));
        }
        Progress::Started { name } => {
            eprintln!("[{:>6.1} s] start  {name}", t0.elapsed().as_secs_f64());
        }
        Progress::Finished {
            name,
            status,
            seconds,
            summary,
        } => {
            let mut d = done.lock().expect("lock");
            *d += 1;
            eprintln!(
                "[{:>6.1} s] {status}   {name} ({seconds:.1} s) [{}/{}] {summary}",
                t0.elapsed().as_secs_f64(),
                *d,
                *planned.lock().expect("lock")
            );
        }
    };
    let report = run_cases(case, out, &progress)?;
    println!("report: {}", report.report_path.display());
    for r in &report.results {
        println!("{:<20} {}", r.name, r.status);
    }
    let failed: Vec<_> = report
        .results
        .iter()
        .filter(|r| r.status == Status::Fail)
        .map(|r| r.name)
        .collect();
    if !failed.is_empty() {
        bail!("{} case(s) failed: {}", failed.len(), failed.join(", "));
    }
    Ok(())
}
