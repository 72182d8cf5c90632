//! Solver cross-check: a sample of the conic programs posed during runs
//! (`Simulation::last_problem`, the scaled program exactly as given to Clarabel, with
//! Clarabel's solution) is exported as JSON and solved independently by cvxpy + ECOS in the
//! project's Python venv (`scripts/setup-venv.sh`); objective, primal solution and the cone
//! duals (the contact impulses) must agree within 1e-5 relative.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context, Result};
use serde::Deserialize;
use ves_physics::ConicProblem;
use ves_physics::{Runner, Scenario};

use crate::case::{CaseOutput, Ctx, Metric};
use crate::plot::{draw_panels, Panel, Scale, Series, PALETTE};

/// The Python script (`validation/scripts/crosscheck.py`).
pub const SCRIPT: &str = include_str!("../../scripts/crosscheck.py");

/// Relative agreement required of the objective and of the contact impulses (the cone duals).
pub const TOL: f64 = 1e-5;
/// Relative agreement required of the primal solution (node coordinates, roll angles and
/// slot variables, scaled). The programs have λ_min(P) ~ 1e-6…1e-4 (weakly constrained
/// directions of an unloaded scope), so the primal is the least well conditioned part of the
/// answer; it is held to 1e-4 and reported.
pub const PRIMAL_TOL: f64 = 1e-4;

/// The venv's Python: `$VES_PYTHON`, else `.venv/bin/python` in the source checkout's root or
/// in the current directory or one of its parents.
#[must_use]
pub fn find_python() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("VES_PYTHON") {
        return Some(PathBuf::from(p));
    }
    let mut roots = vec![Path::new(env!("CARGO_MANIFEST_DIR")).join("..")];
    if let Ok(cwd) = std::env::current_dir() {
        roots.extend(cwd.ancestors().map(Path::to_path_buf));
    }
    roots
        .into_iter()
        .map(|r| r.join(".venv/bin/python"))
        .find(|p| p.exists())
}

/// Whether `python` can import cvxpy and ecos.
#[must_use]
pub fn python_ready(python: &Path) -> bool {
    Command::new(python)
        .args(["-c", "import cvxpy, ecos, numpy, scipy"])
        .output()
        .is_ok_and(|o| o.status.success())
}

/// One sampled program.
#[derive(Debug, Clone)]
pub struct Sample {
    pub label: String,
    pub problem: ConicProblem,
    /// Loaded contacts at that step.
    pub contacts: usize,
}

/// Runs `sc` and keeps the program of every `every`-th step.
pub fn sample_programs(sc: &Scenario, every: u64, label: &str) -> Result<Vec<Sample>> {
    let mut r = Runner::new(sc)?;
    let mut out = Vec::new();
    while !r.done() {
        r.step()?;
        let k = r.summary().steps;
        if k % every == 0 {
            out.push(Sample {
                label: format!("{label} t={:.2}s", r.sim.time()),
                problem: r.sim.last_problem(),
                contacts: r.sim.outputs().contact_count,
            });
        }
    }
    Ok(out)
}

/// The sample: the Fig. 12 run every 3 s (quasi-static, force-driven) and the convergence
/// scenario with 20 segments every 0.2 s (quasi-static, motion-driven, many contacts).
pub fn default_samples() -> Result<Vec<Sample>> {
    let mut s = sample_programs(&crate::cases::fig12::scenario(), 600, "fig12")?;
    let mut conv = crate::cases::convergence::scenario()?;
    conv.scope.segments = 20;
    s.extend(sample_programs(&conv, 200, "convergence N=20")?);
    Ok(s)
}

#[derive(Debug, Deserialize)]
struct Independent {
    status: String,
    objective: f64,
    x: Vec<f64>,
    z: Vec<f64>,
    stationarity_residual: f64,
    ecos_tolerance: f64,
}

/// Floor of the impulse norm in the relative comparison (scaled units; loaded contacts give
/// 1e-3…1e-1, a program without contacts leaves interior-point residue of ~1e-8).
pub const IMPULSE_FLOOR: f64 = 1e-6;

fn rel_floor(a: &[f64], b: &[f64], floor: f64) -> f64 {
    let d: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt();
    let n: f64 = b.iter().map(|y| y * y).sum::<f64>().sqrt();
    d / n.max(floor)
}

fn rel(a: &[f64], b: &[f64]) -> f64 {
    rel_floor(a, b, 1e-12)
}

/// A solution (x, z, objective).
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    pub x: Vec<f64>,
    pub z: Vec<f64>,
    pub objective: f64,
}

/// Re-solves an exported program with Clarabel at tight tolerances (absolute and relative
/// gap 1e-14), to separate the posing of the program from the accuracy settings of the run.
pub fn resolve_tight(p: &ConicProblem) -> Result<Solution> {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
    };
    let pm = CscMatrix::new(
        p.n,
        p.n,
        p.p_colptr.clone(),
        p.p_rowval.clone(),
        p.p_nzval.clone(),
    );
    let am = CscMatrix::new(
        p.m,
        p.n,
        p.a_colptr.clone(),
        p.a_rowval.clone(),
        p.a_nzval.clone(),
    );
    let mut cones = vec![SupportedConeT::ZeroConeT(p.zero_cone)];
    cones.extend((0..p.soc3_cones).map(|_| SupportedConeT::SecondOrderConeT(3)));
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .tol_gap_abs(1e-14)
        .tol_gap_rel(1e-14)
        .max_iter(200)
        .build()
        .map_err(|e| anyhow::anyhow!("{e:?}"))?;
    let mut s = DefaultSolver::new(&pm, &p.q, &am, &p.b, &cones, settings)
        .map_err(|e| anyhow::anyhow!("{e:?}"))?;
    s.solve();
    if !matches!(
        s.solution.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    ) {
        bail!("tight re-solve: {:?}", s.solution.status);
    }
    Ok(Solution {
        x: s.solution.x.clone(),
        z: s.solution.z.clone(),
        objective: s.solution.obj_val,
    })
}

/// Relative duality gap sᵀz / |objective| of the exported (as-run) solution.
#[must_use]
pub fn relative_gap(p: &ConicProblem) -> f64 {
    let mut s = p.b.clone();
    for j in 0..p.n {
        for k in p.a_colptr[j]..p.a_colptr[j + 1] {
            s[p.a_rowval[k]] -= p.a_nzval[k] * p.x[j];
        }
    }
    let gap: f64 = s.iter().zip(&p.z).map(|(a, b)| a * b).sum();
    gap.abs() / p.objective.abs().max(1e-300)
}

/// Per-problem comparison of the independent (ECOS) solution with Clarabel's.
#[derive(Debug, Clone, PartialEq)]
pub struct Agreement {
    pub label: String,
    pub contacts: usize,
    /// vs Clarabel re-solved at tight tolerances: objective, primal, impulses.
    pub objective_rel: f64,
    pub x_rel: f64,
    /// Contact impulses (SOC duals), relative with floor [`IMPULSE_FLOOR`].
    pub impulse_rel: f64,
    /// vs Clarabel as run in the simulation (the physics core's settings).
    pub run_objective_rel: f64,
    pub run_x_rel: f64,
    pub run_impulse_rel: f64,
    /// Relative duality gap of the as-run solution.
    pub run_gap_rel: f64,
    pub status: String,
    pub residual: f64,
    /// ECOS abstol = reltol = feastol that ECOS reported as met.
    pub ecos_tolerance: f64,
}

/// Exports the samples into `dir`, runs the independent solver, compares.
pub fn cross_check(python: &Path, dir: &Path, samples: &[Sample]) -> Result<Vec<Agreement>> {
    std::fs::create_dir_all(dir)?;
    let script = dir.join("crosscheck.py");
    std::fs::write(&script, SCRIPT)?;
    let mut files = Vec::new();
    for (k, s) in samples.iter().enumerate() {
        let f = dir.join(format!("problem_{k:03}.json"));
        std::fs::write(&f, serde_json::to_string(&s.problem)?)?;
        files.push(f);
    }
    let result = dir.join("independent.json");
    let out = Command::new(python)
        .arg(&script)
        .arg(&result)
        .args(&files)
        .output()
        .with_context(|| format!("running {}", python.display()))?;
    if !out.status.success() {
        bail!(
            "cross-check script failed: {}",
            String::from_utf8_lossy(&out.stderr)
                .lines()
                .last()
                .unwrap_or("")
        );
    }
    let ind: Vec<Independent> = serde_json::from_str(&std::fs::read_to_string(&result)?)?;
    samples
        .iter()
        .zip(&ind)
        .map(|(s, i)| {
            let p = &s.problem;
            let nz = p.zero_cone;
            let t = resolve_tight(p)?;
            let orel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-300);
            Ok(Agreement {
                label: s.label.clone(),
                contacts: s.contacts,
                objective_rel: orel(i.objective, t.objective),
                x_rel: rel(&i.x, &t.x),
                impulse_rel: rel_floor(&i.z[nz..], &t.z[nz..], IMPULSE_FLOOR),
                run_objective_rel: orel(i.objective, p.objective),
                run_x_rel: rel(&i.x, &p.x),
                run_impulse_rel: rel_floor(&i.z[nz..], &p.z[nz..], IMPULSE_FLOOR),
                run_gap_rel: relative_gap(p),
                status: i.status.clone(),
                residual: i.stationarity_residual,
                ecos_tolerance: i.ecos_tolerance,
            })
        })
        .collect()
}

/// The case.
pub fn run(ctx: &Ctx) -> Result<CaseOutput> {
    let mut out = CaseOutput::default();
    let Some(python) = find_python().filter(|p| python_ready(p)) else {
        out.skipped = Some(
            "no Python venv with cvxpy + ecos (run scripts/setup-venv.sh, or set VES_PYTHON)"
                .into(),
        );
        return Ok(out);
    };
    let samples = default_samples()?;
    let ag = cross_check(&python, &ctx.path("crosscheck"), &samples)?;
    let worst = |f: fn(&Agreement) -> f64| ag.iter().map(f).fold(0.0, f64::max);
    let m = &mut out.metrics;
    m.push(Metric::info("programs cross-checked", ag.len() as f64, ""));
    m.push(Metric::info(
        "programs with loaded contacts",
        ag.iter().filter(|a| a.contacts > 0).count() as f64,
        "",
    ));
    m.push(Metric::at_most(
        "posed program, ECOS vs Clarabel (tight re-solve): objective",
        worst(|a| a.objective_rel),
        "",
        TOL,
    ));
    m.push(Metric::at_most(
        "posed program, ECOS vs Clarabel (tight re-solve): primal x (2-norm)",
        worst(|a| a.x_rel),
        "",
        PRIMAL_TOL,
    ));
    m.push(Metric::at_most(
        "posed program, ECOS vs Clarabel (tight re-solve): impulses (2-norm)",
        worst(|a| a.impulse_rel),
        "",
        TOL,
    ));
    m.push(Metric::at_most(
        "as run, ECOS vs the simulation's Clarabel solution: objective",
        worst(|a| a.run_objective_rel),
        "",
        TOL,
    ));
    m.push(Metric::at_most(
        "as run, ECOS vs the simulation's Clarabel solution: primal x (2-norm)",
        worst(|a| a.run_x_rel),
        "",
        PRIMAL_TOL,
    ));
    m.push(Metric::at_most(
        "as run, ECOS vs the simulation's Clarabel solution: impulses (2-norm)",
        worst(|a| a.run_impulse_rel),
        "",
        TOL,
    ));
    m.push(Metric::info(
        "as run: largest relative duality gap sᵀz/|objective| of Clarabel's solution",
        worst(|a| a.run_gap_rel),
        "",
    ));
    m.push(Metric::info(
        "loosest ECOS tolerance needed (abstol = reltol = feastol)",
        worst(|a| a.ecos_tolerance),
        "",
    ));
    m.push(Metric::flag(
        "ECOS status optimal for every program",
        ag.iter().all(|a| a.status == "optimal"),
    ));
    out.notes.push(format!(
        "Independent solver: cvxpy + ECOS via `{}`; programs and results in `crosscheck/`. The independent side \
         rebuilds each exported program, writes 1/2 xᵀPx as 1/2 |Lᵀx|² with its own Cholesky factor, scales the \
         objective by 1/|f*| of the unconstrained minimum f* = −qᵀP⁻¹q/2 (ECOS's tolerances are absolute and the \
         programs' objectives are only 1e-5…1e-3) and solves at the tightest of 1e-11/1e-10/1e-9 that ECOS reports \
         as met. Impulses are compared in the solver's scaled units (as posed to Clarabel), relative with a norm \
         floor of 1e-6 (programs without contacts). \"Posed program\" re-solves each exported program with Clarabel \
         at 1e-14 gap tolerances; \"as run\" compares with the solution the simulation itself used (the physics \
         core's settings: right-hand sides normalized, absolute and relative gap 1e-10, feasibility 1e-8). Both are held to 1e-5 for objective and \
         impulses and to 1e-4 for the primal (the least well conditioned part: λ_min(P) ~ 1e-6…1e-4 in the weakly \
         constrained directions of an unloaded scope).",
        python.display()
    ));
    out.files.push("crosscheck/independent.json".into());
    let idx = |f: fn(&Agreement) -> f64| -> Vec<(f64, f64)> {
        ag.iter()
            .enumerate()
            .map(|(k, a)| (k as f64, f(a).max(1e-16)))
            .collect()
    };
    let p = Panel {
        y_scale: Scale::Log,
        hlines: vec![(TOL, "tolerance 1e-5".into())],
        ..Panel::new(
            "Clarabel vs cvxpy+ECOS: relative differences per sampled program",
            "program # (0–19 Fig. 12 run, 20– convergence scenario)",
            "relative difference",
        )
        .with(Series::points(
            "objective (tight re-solve)",
            idx(|a| a.objective_rel),
            PALETTE[0],
        ))
        .with(Series::points(
            "primal x (tight re-solve)",
            idx(|a| a.x_rel),
            PALETTE[1],
        ))
        .with(Series::points(
            "impulses (tight re-solve)",
            idx(|a| a.impulse_rel),
            PALETTE[2],
        ))
        .with(Series::line(
            "objective (as run)",
            idx(|a| a.run_objective_rel),
            PALETTE[0],
        ))
        .with(Series::line(
            "primal x (as run)",
            idx(|a| a.run_x_rel),
            PALETTE[1],
        ))
        .with(Series::line(
            "impulses (as run)",
            idx(|a| a.run_impulse_rel),
            PALETTE[2],
        ))
    };
    draw_panels(&ctx.path("solver_crosscheck.png"), (1000, 550), 1, 1, &[p])?;
    out.plots.push("solver_crosscheck.png".into());
    Ok(out)
}
