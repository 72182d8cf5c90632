//! `ves calibrate SPEC.toml`: the poke test and parameter fit of the deformable colon
//! (`ves_validation::calibrate`), with progress on stderr, the fitted values as a scenario
//! fragment and a plot of fit against target; `ves calibrate-target` writes the closed-form
//! target curve from literature values.

use std::path::Path;
use std::sync::Mutex;
use std::time::Instant;

use anyhow::{Context, Result};
use ves_validation::calibrate::closed_form::LiteratureTarget;
use ves_validation::calibrate::fit::{self, FitResult, Progress};
use ves_validation::calibrate::poke::PokeParams;
use ves_validation::calibrate::spec::{self, Spec, TargetCurve, PARAMETERS};
use ves_validation::calibrate::{fragment, CalibrationError};
use ves_validation::plot::{draw_panels, Panel, Series, PALETTE};

/// Grid progress lines printed at most.
const GRID_LINES: usize = 20;

fn params_text(p: &PokeParams) -> String {
    format!(
        "EI {:.4e} N m^2, EA {:.4e} N, K_d {:.4e} N/m^2",
        p.bending_stiffness, p.axial_stiffness, p.wall_stiffness
    )
}

/// `ves calibrate`.
pub fn run(
    spec_path: &Path,
    grid: Option<usize>,
    iterations: Option<usize>,
    out: &Path,
    quiet: bool,
) -> Result<()> {
    let t0 = Instant::now();
    let (mut spec, target) = spec::load(spec_path)?;
    if let Some(n) = grid {
        spec = spec.with_grid_points(n)?;
    }
    if let Some(n) = iterations {
        spec.max_iterations = n;
    }
    let rows: usize = target.iter().map(|c| c.indentation.len()).sum();
    let total: usize = spec.params.iter().map(|p| p.values().len()).product();
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get().min(2));
    if !quiet {
        eprintln!(
            "target   {} ({rows} points at a = {})",
            spec.target_file.display(),
            target
                .iter()
                .map(|c| format!("{:.4} m", c.position))
                .collect::<Vec<_>>()
                .join(", ")
        );
        for (name, p) in PARAMETERS.iter().zip(&spec.params) {
            eprintln!("fit      {name}: {p:?}");
        }
        eprintln!(
            "grid     {total} points on {threads} threads, then up to {} LM iterations",
            spec.max_iterations
        );
    }
    let every = total.div_ceil(GRID_LINES).max(1);
    let last_line = Mutex::new(0usize);
    let progress = |p: &Progress| {
        if quiet {
            return;
        }
        match p {
            Progress::Grid {
                done,
                total,
                best_rms,
                best,
            } => {
                let mut l = last_line.lock().unwrap_or_else(|e| e.into_inner());
                if *done == *total || *done >= *l + every {
                    *l = *done;
                    eprintln!(
                        "grid     {done:>4}/{total}  best RMS {:>8.3} %  {}",
                        100.0 * best_rms,
                        best.as_ref().map_or_else(|| "-".into(), params_text)
                    );
                }
            }
            Progress::Iteration {
                iteration,
                rms,
                lambda,
                params,
                accepted,
            } => eprintln!(
                "LM {iteration:>3}   RMS {:>10.4e} %  lambda {lambda:.1e}  {}{}",
                100.0 * rms,
                params_text(params),
                if *accepted {
                    ""
                } else {
                    "  (no better step: stop)"
                }
            ),
        }
    };
    let result = fit::fit(&spec, &target, threads, &progress)?;
    let label = spec.target_file.display().to_string();
    let text = fragment(&spec, &label, &result);
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    std::fs::write(out, &text).with_context(|| format!("writing {}", out.display()))?;
    let png = out.with_extension("png");
    plot(&png, &spec, &target, &result)?;
    println!("{text}");
    println!(
        "fragment {}\nplot     {}\ntime     {:.1} s ({} rig runs)",
        out.display(),
        png.display(),
        t0.elapsed().as_secs_f64(),
        result.evaluations
    );
    Ok(())
}

/// The fit (lines, VES) against the target (points), per poke position, and the residuals.
fn plot(path: &Path, spec: &Spec, target: &[TargetCurve], result: &FitResult) -> Result<()> {
    let curves = fit::model_curves(&spec.rig, target, &result.params)
        .map_err(|e: CalibrationError| anyhow::anyhow!("fitted curves: {e}"))?;
    let mut force = Panel::new(
        format!(
            "Poke test: VES at the fit (RMS {:.2} % of the largest force)",
            100.0 * result.rms
        ),
        "indentation [mm]",
        "force [N]",
    );
    force.legend_left = true;
    let mut resid = Panel::new("Residual (VES − target)", "indentation [mm]", "force [N]");
    resid.legend_left = true;
    for (k, (c, m)) in target.iter().zip(&curves).enumerate() {
        let color = PALETTE[k % PALETTE.len()];
        let a = format!("a = {:.0} mm", 1e3 * c.position);
        force = force
            .with(Series::points(
                format!("target, {a}"),
                c.indentation
                    .iter()
                    .zip(&c.force)
                    .map(|(d, f)| (1e3 * d, *f))
                    .collect(),
                color,
            ))
            .with(Series::line(
                format!("VES fit, {a}"),
                m.indentation
                    .iter()
                    .zip(&m.force)
                    .map(|(d, f)| (1e3 * d, *f))
                    .collect(),
                color,
            ));
        let r: Vec<(f64, f64)> = c
            .indentation
            .iter()
            .zip(&c.force)
            .filter_map(|(d, f)| m.force_at(*d).ok().map(|fm| (1e3 * d, fm - f)))
            .collect();
        resid = resid.with(Series::line(a, r, color));
    }
    draw_panels(path, (1400, 600), 1, 2, &[force, resid])
        .with_context(|| format!("writing {}", path.display()))
}

/// `ves calibrate-target`: the closed-form target from the literature values.
pub fn target(out: &Path) -> Result<()> {
    let t = LiteratureTarget::literature();
    std::fs::write(out, t.to_csv()).with_context(|| format!("writing {}", out.display()))?;
    println!(
        "{}: {} rows (E = {} Pa, D = {} m, d = {} m, k = {} N/m, span {} m)",
        out.display(),
        t.rows().len(),
        t.wall.modulus,
        t.wall.outer_diameter,
        t.wall.inner_diameter,
        t.local_stiffness,
        t.span
    );
    Ok(())
}
