//! # ves-validation — the VES validation suite
//!
//! Shows, side by side with the source documents and closed-form answers, that the physics
//! core (`ves-physics`) and the rig model (`ves-device-bridge`) get them right.
//!
//! Each case of the [catalogue](cases::catalogue) is a scenario (a file under
//! `validation/cases/*.toml`, or the embedded default for Fig. 12), a reference (analytic
//! formula, the paper's described behaviour, or the source's parameter tables, with its
//! provenance), metrics with tolerances ([`Metric`]), and one or more plots.
//!
//! | case | reference | what is checked |
//! |---|---|---|
//! | `fig12` | VES paper Fig. 12(b)(c) | tip slows in the bend, reactive-force peak there (30–40 s), fall after the turn, final state follows the centreline |
//! | `fig12_picture` | VES paper Fig. 12(a) | scope, colon circles and reactive-force vectors in x–y / x–z projections, animated GIF, VTK time series |
//! | `fig8` | VES paper Fig. 8(a)(b) | free mode force ≈ 0; elastic mode slope = k for three k; slip makes it diverge; return to the contact depth |
//! | `seed2` | beam-element report (Gupta and Agarwal 2019) tables 2–3 | 10-element scope in a rigid 1.38 m planar colon, constant rear velocity, 5 s in 20,000 steps: push force and tip path |
//! | `seed2_deformable` | beam-element report (Gupta and Agarwal 2019) tables 2–3 | the same in a deformable 23-element colon anchored at three nodes, planar: push force, colon deformation, scope stress, both bodies at four instants |
//! | `analytic` | cantilever, capstan, Euler buckling, stick/slip | simulated vs formula, relative error |
//! | `convergence` | self-convergence | handle force and tip path vs segment count and step; the discretization where changes drop below 2 % |
//! | `solver_crosscheck` | cvxpy + ECOS (independent) | objective, primal and impulses of sampled conic programs agree within 1e-5 relative |
//!
//! The source documents: the VES paper (Ikuta, Takeichi and Namiki 1998, "Virtual Endoscope
//! System with Force Sensation") and the beam-element report (Gupta and Agarwal 2019,
//! "Flexible Endoscopic Robot", the second source document, hence `seed2`); full references
//! in the README's References section.
//!
//! [`run_cases`] runs a selection in parallel (two worker threads), writes
//! `report.md`, one PNG per plot, CSV/VTK/JSON side files into the output directory
//! (`target/validation` from the CLI `ves validate`), and returns pass/fail per case.
//!
//! Plots use `plotters`' bitmap backend with text rendered through `ab_glyph` and the bundled
//! DejaVu Sans (`assets/`), so no system font libraries are needed. The solver cross-check
//! needs the Python venv of `scripts/setup-venv.sh` (cvxpy, ecos, numpy); without it the case
//! is skipped (the test suite requires it when `CI` is set).
#![forbid(unsafe_code)]

pub mod analytic;
pub mod calibrate;
pub mod case;
pub mod cases;
pub mod geom;
pub mod golden;
pub mod plot;
pub mod report;
pub mod scene;
pub mod trace;
pub mod vtk;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

pub use case::{CaseOutput, CaseResult, CaseSpec, Check, Ctx, Metric, Status};

/// Progress events of [`run_cases`].
#[derive(Debug, Clone)]
pub enum Progress {
    /// The selection is known.
    Planned { cases: Vec<&'static str> },
    /// A case started.
    Started { name: &'static str },
    /// A case finished.
    Finished {
        name: &'static str,
        status: Status,
        seconds: f64,
        summary: String,
    },
}

/// The result of a validation run.
#[derive(Debug, Clone)]
pub struct Report {
    /// Per case, in catalogue order.
    pub results: Vec<CaseResult>,
    /// The written Markdown report.
    pub report_path: PathBuf,
    /// Wall time [s].
    pub seconds: f64,
}

impl Report {
    /// True when no case failed (skipped cases do not fail the run).
    #[must_use]
    pub fn passed(&self) -> bool {
        self.results.iter().all(|r| r.status != Status::Fail)
    }
}

/// Selects cases by exact name, or else by substring; `None` = all.
pub fn select(filter: Option<&str>) -> anyhow::Result<Vec<CaseSpec>> {
    let all = cases::catalogue();
    let Some(f) = filter else { return Ok(all) };
    let exact: Vec<_> = all.iter().copied().filter(|c| c.name == f).collect();
    if !exact.is_empty() {
        return Ok(exact);
    }
    let sub: Vec<_> = all.iter().copied().filter(|c| c.name.contains(f)).collect();
    if sub.is_empty() {
        anyhow::bail!(
            "no case matches {f:?}; cases: {}",
            all.iter().map(|c| c.name).collect::<Vec<_>>().join(", ")
        );
    }
    Ok(sub)
}

/// Runs one case (catching panics and errors) in a context.
pub fn run_one(spec: &CaseSpec, ctx: &Ctx) -> CaseResult {
    let t0 = Instant::now();
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| (spec.run)(ctx)));
    let (status, output, error) = match r {
        Ok(Ok(out)) => {
            let st = if out.skipped.is_some() {
                Status::Skip
            } else if out.metrics.iter().all(|m| m.passed) {
                Status::Pass
            } else {
                Status::Fail
            };
            (st, out, None)
        }
        Ok(Err(e)) => (Status::Fail, CaseOutput::default(), Some(format!("{e:#}"))),
        Err(p) => {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| (*s).to_string()))
                .unwrap_or_else(|| "panic".into());
            (
                Status::Fail,
                CaseOutput::default(),
                Some(format!("panicked: {msg}")),
            )
        }
    };
    CaseResult {
        name: spec.name,
        title: spec.title,
        reference: spec.reference,
        scenario: spec.scenario,
        status,
        output,
        error,
        seconds: t0.elapsed().as_secs_f64(),
    }
}

fn summary_line(r: &CaseResult) -> String {
    if let Some(e) = &r.error {
        return e.lines().next().unwrap_or("").to_string();
    }
    if let Some(s) = &r.output.skipped {
        return s.clone();
    }
    let failed: Vec<_> = r
        .output
        .metrics
        .iter()
        .filter(|m| !m.passed)
        .map(|m| format!("{} = {} ({})", m.name, m.value_text(), m.check))
        .collect();
    if failed.is_empty() {
        let n = r
            .output
            .metrics
            .iter()
            .filter(|m| m.check != Check::Info)
            .count();
        format!("{n} checks passed")
    } else {
        format!("failed: {}", failed.join("; "))
    }
}

/// Runs the selected cases (all when `filter` is `None`) on up to two worker threads,
/// writes `out_dir/report.md` and the plots, and returns the per-case results.
pub fn run_cases(
    filter: Option<&str>,
    out_dir: &Path,
    progress: &(dyn Fn(&Progress) + Sync),
) -> anyhow::Result<Report> {
    run_selected(&select(filter)?, out_dir, 2, progress)
}

/// Runs the given cases on `workers` threads (longest first) and writes the report.
pub fn run_selected(
    specs: &[CaseSpec],
    out_dir: &Path,
    workers: usize,
    progress: &(dyn Fn(&Progress) + Sync),
) -> anyhow::Result<Report> {
    let t0 = Instant::now();
    let ctx = Ctx::new(out_dir)?;
    progress(&Progress::Planned {
        cases: specs.iter().map(|c| c.name).collect(),
    });
    let mut order: Vec<usize> = (0..specs.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(specs[i].cost));
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<CaseResult>>> = Mutex::new(vec![None; specs.len()]);
    std::thread::scope(|s| {
        for _ in 0..workers.clamp(1, specs.len().max(1)) {
            s.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::SeqCst);
                let Some(&i) = order.get(k) else { break };
                let spec = &specs[i];
                progress(&Progress::Started { name: spec.name });
                let r = run_one(spec, &ctx);
                progress(&Progress::Finished {
                    name: spec.name,
                    status: r.status,
                    seconds: r.seconds,
                    summary: summary_line(&r),
                });
                results.lock().expect("results lock")[i] = Some(r);
            });
        }
    });
    let results: Vec<CaseResult> = results
        .into_inner()
        .expect("results lock")
        .into_iter()
        .map(|r| r.expect("every case ran"))
        .collect();
    let seconds = t0.elapsed().as_secs_f64();
    let report_path = out_dir.join("report.md");
    std::fs::write(&report_path, report::render(&results, seconds))?;
    Ok(Report {
        results,
        report_path,
        seconds,
    })
}
