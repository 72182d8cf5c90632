//! `ves sweep`: runs the samples of a sweep spec ([`crate::sweep`]) on all cores into one CSV.
//!
//! One row per sample: `sample`, the parameter values, the outputs, `spec_hash` (what decided
//! the results: base scenario, samples, outputs) and `error` (empty, or why the run failed: the
//! row of a failed run has no outputs and the sweep goes on). Rows are appended and flushed as
//! samples finish, in the order they finish; once every sample has its row the file is
//! rewritten sorted by sample index. `--resume` keeps the rows of an interrupted sweep (after
//! checking the header, each row's spec hash and inputs) and runs only the missing samples, so
//! an interrupted and resumed sweep ends byte-identical to an uninterrupted one. Every run is
//! single-threaded and deterministic: the numbers do not depend on `--jobs`.

use std::fs::File;
use std::io::{IsTerminal, Write};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use ves_physics::{Runner, Scenario};

use crate::run_cmd;
use crate::run_stats::RunStats;
use crate::sweep::{self, Design, RunResult, Sweep};

/// Arguments of `ves sweep`.
#[derive(clap::Args)]
pub struct Args {
    /// Sweep spec TOML (e.g. validation/sweeps/fig12_friction.toml).
    pub spec: PathBuf,
    /// Output CSV.
    #[arg(long, default_value = "sweep.csv")]
    pub out: PathBuf,
    /// Samples run at once (default: the available cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Continue the sweep in --out: keep its rows (same spec), run only the missing samples.
    #[arg(long)]
    pub resume: bool,
    /// Run at most N of the missing samples, then stop (the CSV stays resumable).
    #[arg(long, value_name = "N")]
    pub stop_after: Option<usize>,
    /// Write every sample's scenario to DIR/sample_NNNNN.toml instead of running (for the
    /// FMU sweep, scripts/sweep_dask.py).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["resume", "stop_after"])]
    pub scenarios: Option<PathBuf>,
    /// No progress bar or progress lines.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs a scenario to its end (as `ves run` does, without writing anything).
pub fn run_scenario(s: &Scenario) -> Result<RunResult> {
    let mut runner = Runner::new(s)?;
    let (mut stats, _) = RunStats::start(&runner);
    while !runner.done() {
        stats.step(&mut runner)?;
    }
    Ok(RunResult {
        stats,
        summary: runner.summary(),
        metrics: runner.sim.metrics().summary(),
    })
}

/// The CSV header line (without the line break).
fn header(sw: &Sweep) -> String {
    let mut cols = vec!["sample".to_owned()];
    cols.extend(sw.parameters.iter().map(|p| p.path.clone()));
    cols.extend(sw.outputs.iter().cloned());
    cols.extend(["spec_hash".to_owned(), "error".to_owned()]);
    cols.join(",")
}

/// The start of sample `i`'s row: its index and inputs.
fn row_inputs(sw: &Sweep, i: usize) -> String {
    let mut f = vec![i.to_string()];
    f.extend(sw.samples[i].iter().map(sweep::value_field));
    f.join(",")
}

/// Runs sample `i` and gives its row (with the line break).
fn run_row(sw: &Sweep, i: usize) -> (String, bool) {
    let result =
        catch_unwind(AssertUnwindSafe(|| run_scenario(&sw.scenarios[i]))).unwrap_or_else(|p| {
            let msg = p
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            Err(anyhow::anyhow!("the run panicked: {msg}"))
        });
    let (outputs, error) = match &result {
        Ok(r) => (
            sw.outputs
                .iter()
                .map(|o| sweep::format_f64(sweep::output_value(o, r)))
                .collect(),
            String::new(),
        ),
        Err(e) => (
            vec![String::new(); sw.outputs.len()],
            format!("{e:#}").replace(['\n', '\r'], " "),
        ),
    };
    let row = format!(
        "{},{},{},{}\n",
        row_inputs(sw, i),
        outputs.join(","),
        sw.hash,
        sweep::csv_field(&error)
    );
    (row, result.is_err())
}

/// Reads the rows of an interrupted sweep's CSV into `done`; a last line without its line
/// break (a write cut short) is cut off the file. Refuses a CSV of another spec.
fn read_existing(out: &Path, sw: &Sweep, header: &str, done: &mut [Option<String>]) -> Result<()> {
    let text =
        std::fs::read_to_string(out).with_context(|| format!("cannot read {}", out.display()))?;
    let mut lines = text.split_inclusive('\n');
    let first = lines.next().unwrap_or("");
    if first.trim_end_matches('\n') != header {
        bail!(
            "{}: its header is not this spec's, so it holds another sweep (header {:?}, this spec's {:?})",
            out.display(),
            first.trim_end(),
            header
        );
    }
    let n_cols = header.split(',').count();
    let mut complete = first.len();
    for (k, line) in lines.enumerate() {
        let row = k + 2;
        let Some(body) = line.strip_suffix('\n') else {
            eprintln!(
                "note: {} line {row} is incomplete (a write cut short); it is dropped and its sample runs again",
                out.display()
            );
            break;
        };
        let fields = sweep::split_csv(body);
        if fields.len() != n_cols {
            bail!(
                "{} line {row}: {} fields, the header has {n_cols}",
                out.display(),
                fields.len()
            );
        }
        let i: usize = fields[0]
            .parse()
            .ok()
            .filter(|&i| i < sw.samples.len())
            .with_context(|| {
                format!(
                    "{} line {row}: sample {:?} is not one of this spec's 0..{}",
                    out.display(),
                    fields[0],
                    sw.samples.len()
                )
            })?;
        let hash = &fields[n_cols - 2];
        if hash != &sw.hash {
            bail!(
                "{} line {row} (sample {i}) was written by another spec (spec hash {hash}, this spec's {})",
                out.display(),
                sw.hash
            );
        }
        if !body.starts_with(&format!("{},", row_inputs(sw, i))) {
            bail!(
                "{} line {row}: sample {i}'s inputs are not this spec's ({})",
                out.display(),
                sweep::assignments(&sw.parameters, &sw.samples[i]).join(", ")
            );
        }
        if done[i].is_some() {
            bail!("{} line {row}: sample {i} appears twice", out.display());
        }
        done[i] = Some(line.to_owned());
        complete += line.len();
    }
    if complete < text.len() {
        File::options()
            .write(true)
            .open(out)
            .and_then(|f| f.set_len(complete as u64))
            .with_context(|| format!("cannot cut the incomplete line off {}", out.display()))?;
    }
    Ok(())
}

/// Writes every sample's scenario to `dir/sample_NNNNN.toml` (for another engine, e.g. the
/// FMU's `scenario` parameter).
fn write_scenarios(sw: &Sweep, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    for (i, s) in sw.scenarios.iter().enumerate() {
        let f = dir.join(format!("sample_{i:05}.toml"));
        std::fs::write(&f, s.to_toml_string())
            .with_context(|| format!("cannot write {}", f.display()))?;
    }
    println!(
        "scenarios     {} sample scenario(s) in {} (spec hash {})",
        sw.scenarios.len(),
        dir.display(),
        sw.hash
    );
    Ok(())
}

/// `ves sweep`.
pub fn run(a: Args) -> Result<()> {
    let sw = Sweep::load(&a.spec, &run_cmd::load_scenario)?;
    if let Some(dir) = &a.scenarios {
        return write_scenarios(&sw, dir);
    }
    let jobs = match a.jobs {
        Some(0) => bail!("--jobs 0: expected at least 1"),
        Some(j) => j,
        None => std::thread::available_parallelism().map_or(1, usize::from),
    };
    let n = sw.samples.len();
    let header = header(&sw);
    let mut done: Vec<Option<String>> = vec![None; n];
    let existing = std::fs::metadata(&a.out).is_ok_and(|m| m.len() > 0);
    if existing && !a.resume {
        bail!(
            "{} exists: pass --resume to continue that sweep, or remove it",
            a.out.display()
        );
    }
    if existing {
        read_existing(&a.out, &sw, &header, &mut done)?;
    } else {
        std::fs::write(&a.out, format!("{header}\n"))
            .with_context(|| format!("cannot create {}", a.out.display()))?;
    }
    let had = done.iter().filter(|d| d.is_some()).count();
    let pending: Vec<usize> = (0..n)
        .filter(|&i| done[i].is_none())
        .take(a.stop_after.unwrap_or(usize::MAX))
        .collect();
    let mut file = File::options()
        .append(true)
        .open(&a.out)
        .with_context(|| format!("cannot open {}", a.out.display()))?;
    let pb = if a.quiet {
        ProgressBar::hidden()
    } else {
        let pb = ProgressBar::new(pending.len() as u64);
        pb.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} samples  {msg}  eta {eta}")
                .expect("valid template"),
        );
        pb
    };
    let log_lines = !a.quiet && !std::io::stderr().is_terminal();
    let wall = Instant::now();
    let workers = jobs.min(pending.len()).max(1);
    let mut failed = 0;
    let next = AtomicUsize::new(0);
    std::thread::scope(|scope| -> Result<()> {
        let (tx, rx) = mpsc::channel();
        for _ in 0..workers {
            let tx = tx.clone();
            let (sw, pending, next) = (&sw, &pending, &next);
            scope.spawn(move || {
                while let Some(&i) = pending.get(next.fetch_add(1, Ordering::Relaxed)) {
                    if tx.send((i, run_row(sw, i))).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        for (k, (i, (row, err))) in rx.iter().enumerate() {
            // One write per row, flushed: an interruption leaves whole rows.
            file.write_all(row.as_bytes())
                .and_then(|()| file.flush())
                .with_context(|| format!("cannot write {}", a.out.display()))?;
            done[i] = Some(row);
            failed += usize::from(err);
            pb.inc(1);
            pb.set_message(format!("{failed} failed"));
            if log_lines {
                eprintln!(
                    "sweep: sample {i} done ({}/{} this run, {failed} failed, {:.1} s)",
                    k + 1,
                    pending.len(),
                    wall.elapsed().as_secs_f64()
                );
            }
        }
        Ok(())
    })?;
    pb.finish_and_clear();
    let elapsed = wall.elapsed().as_secs_f64();
    let complete = done.iter().all(Option::is_some);
    if complete {
        // Sorted by sample index: the same file however the sweep was split up.
        let mut text = format!("{header}\n");
        for row in done.iter().flatten() {
            text.push_str(row);
        }
        let tmp = a.out.with_extension("csv.partial");
        std::fs::write(&tmp, text)
            .and_then(|()| std::fs::rename(&tmp, &a.out))
            .with_context(|| format!("cannot rewrite {} sorted", a.out.display()))?;
    }
    let design = match &sw.design {
        Design::Grid => "grid".to_owned(),
        Design::Lhs { seed, .. } => format!("Latin hypercube, seed {seed}"),
    };
    println!(
        "sweep         {n} samples ({design}) of {} over {} parameter(s); spec hash {}",
        sw.base_name,
        sw.parameters.len(),
        sw.hash
    );
    println!(
        "ran           {} sample(s) now ({failed} failed) with {workers} job(s) in {elapsed:.2} s; {had} from the CSV",
        pending.len()
    );
    let left = done.iter().filter(|d| d.is_none()).count();
    if complete {
        println!(
            "results       {} (complete, sorted by sample)",
            a.out.display()
        );
    } else {
        println!(
            "results       {} ({left} of {n} samples missing: run again with --resume)",
            a.out.display()
        );
    }
    Ok(())
}
