//! `ves run`: scenario → CSV and plot, with progress bar and a summary of what happened
//! physically (`run_stats`); `--live` also streams the run to the monitor (`ves view
//! --live`), paced to real time.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use ves_live::Publisher;
use ves_physics::{Runner, Scenario};

use crate::csv_out::{self, CsvWriter};
use crate::run_plot::Recorder;
use crate::run_stats::{self, RunStats};

/// Loads a scenario file, or the embedded case `case` (default: the main job, `adult`) when
/// `path` is `None`.
pub fn load_scenario(path: Option<&Path>, case: Option<&str>) -> Result<Scenario> {
    match path {
        None => {
            let name = case.unwrap_or(ves_physics::scenario::CASES[0].0);
            Scenario::case(name).with_context(|| format!("embedded case {name}"))
        }
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read scenario {}", p.display()))?;
            let mut s = Scenario::from_toml_str(&text)
                .with_context(|| format!("in scenario {}", p.display()))?;
            // Files it names (a patient centreline) are relative to the scenario's directory.
            let dir = p.parent().unwrap_or(Path::new(""));
            s.resolve_files(&|name| {
                let f = dir.join(name);
                std::fs::read(&f).map_err(|e| format!("{}: {e}", f.display()))
            })
            .with_context(|| format!("in scenario {}", p.display()))?;
            check_output_groups(&s).with_context(|| format!("in scenario {}", p.display()))?;
            Ok(s)
        }
    }
}

/// Output groups that need something the scenario does not have: `colon` needs a deformable
/// colon.
fn check_output_groups(s: &Scenario) -> Result<()> {
    if s.colon.body.is_none() && s.output.fields.iter().any(|f| f == csv_out::COLON) {
        bail!(
            "invalid value for `output.fields`: \"{}\" (allowed: only with a deformable colon, \
             [colon.body]; this scenario's colon is rigid)",
            csv_out::COLON
        );
    }
    Ok(())
}

/// Where the picture of a run goes: beside the CSV, same name, `.png`.
pub fn plot_path(csv: &Path) -> Result<PathBuf> {
    let png = csv.with_extension("png");
    if png == csv {
        bail!(
            "--out {} would be overwritten by the plot; give the CSV another extension or pass --no-plot",
            csv.display()
        );
    }
    Ok(png)
}

/// `ves run`: runs the scenario, writes the CSV (and the plot unless `plot` is false),
/// streams to a monitor at `live`, and prints the summary.
pub fn run(
    path: Option<&Path>,
    case: Option<&str>,
    out: &Path,
    quiet: bool,
    plot: bool,
    live: Option<&str>,
    pace: Option<f64>,
) -> Result<()> {
    let scenario = load_scenario(path, case)?;
    let png = if plot { Some(plot_path(out)?) } else { None };
    let mut runner = Runner::new(&scenario)?;
    let pace = pace.unwrap_or(if live.is_some() { 1.0 } else { 0.0 });
    if !(pace.is_finite() && pace >= 0.0) {
        bail!("--pace {pace}: expected a factor >= 0 (0 = as fast as possible)");
    }
    let n_nodes = runner.sim.scope().n_nodes();
    let mut publisher = match live {
        Some(addr) => {
            let source = format!(
                "ves run {}",
                path.map_or_else(
                    || format!(
                        "--case {}",
                        case.unwrap_or(ves_physics::scenario::CASES[0].0)
                    ),
                    |p| p.display().to_string(),
                )
            );
            let scene = ves_live::capture::scene_of(&runner.sim, &source);
            let p = Publisher::start(addr, scene, ves_live::DEFAULT_RATE_HZ)?;
            eprintln!(
                "live: streaming to {} at up to {} frames/s{}",
                p.target().url,
                ves_live::DEFAULT_RATE_HZ,
                if pace > 0.0 {
                    format!(", paced to {pace}x real time")
                } else {
                    String::new()
                }
            );
            Some(p)
        }
        None => None,
    };
    let file = File::create(out).with_context(|| format!("cannot create {}", out.display()))?;
    let n_colon_nodes = runner.sim.colon_body().map_or(0, |b| b.n_nodes());
    let mut csv = CsvWriter::new(
        BufWriter::new(file),
        &scenario.output.fields,
        n_nodes,
        n_colon_nodes,
    );
    csv.header()?;
    // The scenario beside the results: the monitor (`ves view RUN.csv`) takes the colon
    // geometry from it, and it documents the run.
    let sidecar = ves_live::columns::sidecar_scenario(out);
    std::fs::write(&sidecar, scenario.to_toml_string())
        .with_context(|| format!("cannot write {}", sidecar.display()))?;
    let total = runner.total_steps();
    let pb = if quiet || total < 2000 {
        ProgressBar::hidden()
    } else {
        let pb = ProgressBar::new(total);
        pb.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} steps  t = {msg}  eta {eta}")
                .expect("valid template"),
        );
        pb
    };
    let every = scenario.output.every as u64;
    let wall = Instant::now();
    let o = runner.sim.outputs();
    let (mut stats, inp) = RunStats::start(&runner);
    let mut recorder = png.as_ref().map(|_| Recorder::new(&runner.sim, total));
    if let Some(r) = recorder.as_mut() {
        r.record(0, o, o.metrics.tip_arc, &inp, false);
    }
    csv.row(o)?;
    // Wall time of every step (the spread a real-time user cares about: median and p99).
    let mut step_times: Vec<f64> = Vec::with_capacity(total as usize);
    while !runner.done() {
        let t_step = Instant::now();
        let inp = stats.step(&mut runner)?;
        step_times.push(t_step.elapsed().as_secs_f64());
        let steps = runner.summary().steps;
        let out = runner.sim.outputs();
        if let Some(r) = recorder.as_mut() {
            r.record(steps, out, out.metrics.tip_arc, &inp, runner.done());
        }
        if let Some(p) = &mut publisher {
            if p.due() {
                p.offer(ves_live::capture::frame_of(out, n_nodes));
            }
        }
        if pace > 0.0 {
            // Real-time pacing: wait until the wall clock catches up with simulated time.
            let ahead = out.time / pace - wall.elapsed().as_secs_f64();
            if ahead > 0.002 {
                std::thread::sleep(Duration::from_secs_f64(ahead));
            }
        }
        if steps.is_multiple_of(every) || runner.done() {
            csv.row(out)?;
        }
        if steps.is_multiple_of(100) {
            pb.set_position(steps);
            pb.set_message(format!("{:.2} s", out.time));
        }
    }
    pb.finish_and_clear();
    csv.flush()?;
    let live_status = publisher.take().map(|p| {
        let url = p.target().url.clone();
        let last = runner.sim.outputs();
        (
            url,
            p.finish(Some(ves_live::capture::frame_of(last, n_nodes)), last.time),
        )
    });
    let elapsed = wall.elapsed().as_secs_f64();
    if let (Some(r), Some(png)) = (&recorder, &png) {
        r.write_png(png, &stats)
            .with_context(|| format!("writing the plot {}", png.display()))?;
    }
    let s = runner.summary();
    let mut o = std::io::stdout().lock();
    writeln!(
        o,
        "scenario      {}",
        if scenario.name.is_empty() {
            "(unnamed)"
        } else {
            &scenario.name
        }
    )?;
    writeln!(
        o,
        "steps         {} x {} s = {:.3} s simulated",
        s.steps, scenario.internal_step, s.sim_time
    )?;
    stats.write_physics(&mut o, n_nodes)?;
    if let Some(e) = runner.expert() {
        match e.reached_at() {
            Some(t) => writeln!(
                o,
                "expert        reached the cecum at t = {t:.2} s after {} loop reduction(s)",
                e.reductions()
            )?,
            None => writeln!(
                o,
                "expert        did NOT reach the cecum within {} s ({} loop reduction(s))",
                scenario.duration,
                e.reductions()
            )?,
        }
    }
    if n_colon_nodes > 0 {
        stats.write_colon(&mut o, n_colon_nodes, runner.sim.stats().relayouts)?;
    }
    run_stats::write_metrics(&mut o, &runner.sim.metrics().summary())?;
    writeln!(
        o,
        "solver        {:.1} iterations/step, {} almost-solved, {} halved retries (solver), {} energy retries, {} accepted steps that gained energy",
        s.mean_iterations, s.almost_solved, s.retries, s.energy_retries, s.energy_gain_steps
    )?;
    let st = runner.sim.stats();
    writeln!(
        o,
        "program       {} changes of the set of posed contact slots, {} solves redone for {} \
         left-out slots the solution violated ({} solves in all)",
        st.slot_set_changes, st.slot_resolves, st.slot_misses, st.solves
    )?;
    writeln!(
        o,
        "wall time     {:.3} s, real-time factor {:.2}",
        elapsed,
        s.sim_time / elapsed.max(1e-9)
    )?;
    if !step_times.is_empty() {
        step_times.sort_by(f64::total_cmp);
        let n = step_times.len();
        let (median, p99, max) = (
            step_times[n / 2],
            step_times[((n as f64 * 0.99).ceil() as usize).clamp(1, n) - 1],
            step_times[n - 1],
        );
        writeln!(
            o,
            "step time     median {:.3} ms, p99 {:.3} ms ({:.2} x median), max {:.3} ms",
            median * 1e3,
            p99 * 1e3,
            p99 / median.max(1e-12),
            max * 1e3
        )?;
    }
    writeln!(o, "results       {}", out.display())?;
    if let Some(png) = &png {
        writeln!(o, "plot          {}", png.display())?;
    }
    writeln!(o, "scenario file {}", sidecar.display())?;
    if let Some((url, st)) = live_status {
        if st.connects > 0 {
            writeln!(
                o,
                "live          {} frames sent to {url} ({} dropped, {} connection(s))",
                st.frames_sent, st.frames_dropped, st.connects
            )?;
        } else {
            writeln!(
                o,
                "live          no monitor at {url}: {}",
                st.last_error.as_deref().unwrap_or("never connected")
            )?;
        }
    }
    Ok(())
}
