//! The fit: a grid search over the log-spaced grids of the spec (the second source
//! document's method), spread over worker threads, then a Levenberg–Marquardt refinement on
//! the logarithms of the fitted parameters with a forward-difference Jacobian.
//!
//! ```text
//!  residual  r_i = (F_VES(δ_i; a_i, EI, EA, K_d) − F_i) / max_j F_j      every target row
//!  cost      ½ Σ r_i²;  reported as the RMS of r (relative to the largest target force)
//!  LM        x = ln p (fitted ones);  (JᵀJ + λ diag JᵀJ) Δx = −Jᵀr;  λ ÷ 3 on success, × 4 else
//! ```
//!
//! A parameter set the rig cannot simulate (the poke touches the colon elsewhere, a failed
//! step) counts as an infinite cost: a grid point is skipped, an LM trial step is rejected.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use nalgebra::{DMatrix, DVector};

use super::poke::{PokeCurve, PokeParams, PokeRig};
use super::spec::{Spec, TargetCurve};
use super::CalibrationError;

/// Relative change of a log-parameter for the forward differences.
const FD_STEP: f64 = 1e-4;
/// Relative cost decrease below which an accepted LM step ends the refinement (the
/// forward differences and the curve's sampling leave no more to gain).
const GAIN_TOLERANCE: f64 = 1e-5;

/// Progress of a fit.
#[derive(Debug, Clone, PartialEq)]
pub enum Progress {
    /// A grid point finished.
    Grid {
        done: usize,
        total: usize,
        /// Best RMS relative residual so far (∞ until a point succeeded).
        best_rms: f64,
        best: Option<PokeParams>,
    },
    /// An LM iteration finished.
    Iteration {
        iteration: usize,
        rms: f64,
        lambda: f64,
        params: PokeParams,
        /// Whether the iteration found a better point.
        accepted: bool,
    },
}

/// The outcome of a fit.
#[derive(Debug, Clone, PartialEq)]
pub struct FitResult {
    /// The fitted (and fixed) parameters.
    pub params: PokeParams,
    /// RMS residual relative to the largest target force.
    pub rms: f64,
    /// RMS residual [N].
    pub rms_force: f64,
    /// Largest target force [N] (the residuals' scale).
    pub force_scale: f64,
    /// Grid points run, and those the rig could not simulate.
    pub grid_points: usize,
    pub grid_failures: usize,
    /// Best grid point and its RMS.
    pub grid_best: PokeParams,
    pub grid_rms: f64,
    /// LM iterations taken.
    pub iterations: usize,
    /// Rig simulations run in all.
    pub evaluations: usize,
}

/// The largest target force [N].
#[must_use]
pub fn force_scale(target: &[TargetCurve]) -> f64 {
    target
        .iter()
        .flat_map(|c| c.force.iter().copied())
        .fold(0.0, f64::max)
}

/// The VES curves of the rig at `params`, one per target position, to its largest
/// indentation.
///
/// # Errors
/// Those of [`PokeRig::poke`].
pub fn model_curves(
    rig: &PokeRig,
    target: &[TargetCurve],
    params: &PokeParams,
) -> Result<Vec<PokeCurve>, CalibrationError> {
    target
        .iter()
        .map(|c| {
            let top = c.indentation.last().copied().unwrap_or(0.0);
            rig.poke(params, c.position, top)
        })
        .collect()
}

/// Residuals of every target row at `params` (see the module docs).
///
/// # Errors
/// Those of [`PokeRig::poke`].
pub fn residuals(
    rig: &PokeRig,
    target: &[TargetCurve],
    params: &PokeParams,
) -> Result<Vec<f64>, CalibrationError> {
    let scale = force_scale(target).max(f64::MIN_POSITIVE);
    let curves = model_curves(rig, target, params)?;
    let mut r = Vec::new();
    for (c, m) in target.iter().zip(&curves) {
        for (d, f) in c.indentation.iter().zip(&c.force) {
            r.push((m.force_at(*d)? - f) / scale);
        }
    }
    Ok(r)
}

fn rms(r: &[f64]) -> f64 {
    (r.iter().map(|x| x * x).sum::<f64>() / r.len().max(1) as f64).sqrt()
}

/// Runs `jobs` on `threads` workers; `done` is called after each with its index.
fn parallel<T: Send>(
    threads: usize,
    jobs: usize,
    work: &(dyn Fn(usize) -> T + Sync),
    done: &(dyn Fn(usize, &T) + Sync),
) -> Vec<T> {
    let next = AtomicUsize::new(0);
    let out: Mutex<Vec<Option<T>>> = Mutex::new((0..jobs).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..threads.clamp(1, jobs.max(1)) {
            s.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                if k >= jobs {
                    break;
                }
                let v = work(k);
                done(k, &v);
                out.lock().unwrap_or_else(|e| e.into_inner())[k] = Some(v);
            });
        }
    });
    out.into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .map(|v| v.expect("every job ran"))
        .collect()
}

/// Grid search then LM refinement of the spec's fitted parameters against `target`, on
/// `threads` worker threads, reporting through `progress`.
///
/// # Errors
/// [`CalibrationError::Rig`] if no grid point could be simulated (with the first reason).
pub fn fit(
    spec: &Spec,
    target: &[TargetCurve],
    threads: usize,
    progress: &(dyn Fn(&Progress) + Sync),
) -> Result<FitResult, CalibrationError> {
    let rig = &spec.rig;
    for c in target {
        rig.check_reach(c.position, *c.indentation.last().unwrap_or(&0.0))?;
    }
    let axes: Vec<Vec<f64>> = spec.params.iter().map(|p| p.values()).collect();
    let total = axes.iter().map(Vec::len).product::<usize>();
    let point = |k: usize| {
        let (i, j, l) = (
            k % axes[0].len(),
            (k / axes[0].len()) % axes[1].len(),
            k / (axes[0].len() * axes[1].len()),
        );
        PokeParams::from_array([axes[0][i], axes[1][j], axes[2][l]])
    };
    let evaluations = AtomicUsize::new(0);
    let eval = |p: &PokeParams| {
        evaluations.fetch_add(1, Ordering::Relaxed);
        residuals(rig, target, p)
    };
    // Grid.
    let best: Mutex<(f64, Option<PokeParams>, usize)> = Mutex::new((f64::INFINITY, None, 0));
    let results = parallel(
        threads,
        total,
        &|k| eval(&point(k)).map(|r| rms(&r)),
        &|k, r| {
            let mut b = best.lock().unwrap_or_else(|e| e.into_inner());
            b.2 += 1;
            if let Ok(v) = r {
                if *v < b.0 {
                    *b = (*v, Some(point(k)), b.2);
                }
            }
            progress(&Progress::Grid {
                done: b.2,
                total,
                best_rms: b.0,
                best: b.1,
            });
        },
    );
    let failures = results.iter().filter(|r| r.is_err()).count();
    let (grid_rms, grid_best) = {
        let b = best.lock().unwrap_or_else(|e| e.into_inner());
        match b.1 {
            Some(p) => (b.0, p),
            None => {
                let first = results.into_iter().find_map(Result::err);
                return Err(CalibrationError::Rig(format!(
                    "no grid point could be simulated; the first failure: {}",
                    first.map_or_else(|| "none".into(), |e| e.to_string())
                )));
            }
        }
    };
    // Levenberg–Marquardt on the logarithms of the fitted parameters.
    let fitted: Vec<usize> = (0..3).filter(|&i| spec.params[i].fitted()).collect();
    let to_params = |x: &DVector<f64>| {
        let mut a = grid_best.to_array();
        for (k, &i) in fitted.iter().enumerate() {
            a[i] = x[k].exp();
        }
        PokeParams::from_array(a)
    };
    let mut x = DVector::from_iterator(
        fitted.len(),
        fitted.iter().map(|&i| grid_best.to_array()[i].ln()),
    );
    let mut r = DVector::from_vec(eval(&to_params(&x))?);
    let mut cost = 0.5 * r.norm_squared();
    let mut lambda = 1e-3;
    let mut iterations = 0;
    for it in 1..=spec.max_iterations {
        iterations = it;
        let cols = parallel(
            threads,
            fitted.len(),
            &|k| {
                let mut xk = x.clone();
                xk[k] += FD_STEP;
                eval(&to_params(&xk))
            },
            &|_, _| {},
        );
        let mut jac = DMatrix::zeros(r.len(), fitted.len());
        let mut jac_ok = true;
        for (k, c) in cols.into_iter().enumerate() {
            match c {
                Ok(rk) => {
                    for (i, v) in rk.iter().enumerate() {
                        jac[(i, k)] = (v - r[i]) / FD_STEP;
                    }
                }
                Err(_) => jac_ok = false,
            }
        }
        if !jac_ok {
            break;
        }
        let jtj = jac.transpose() * &jac;
        let g = jac.transpose() * &r;
        let mut accepted = false;
        for _ in 0..12 {
            let mut a = jtj.clone();
            for k in 0..fitted.len() {
                a[(k, k)] += lambda * jtj[(k, k)].max(1e-12);
            }
            let Some(dx) = a.cholesky().map(|c| c.solve(&(-&g))) else {
                lambda *= 4.0;
                continue;
            };
            let xt = &x + &dx;
            match eval(&to_params(&xt)) {
                Ok(rt) => {
                    let rt = DVector::from_vec(rt);
                    let ct = 0.5 * rt.norm_squared();
                    if ct < cost {
                        let gain = (cost - ct) / cost.max(f64::MIN_POSITIVE);
                        x = xt;
                        r = rt;
                        cost = ct;
                        lambda = (lambda / 3.0).max(1e-9);
                        accepted = true;
                        progress(&Progress::Iteration {
                            iteration: it,
                            rms: (2.0 * cost / r.len() as f64).sqrt(),
                            lambda,
                            params: to_params(&x),
                            accepted,
                        });
                        if gain < GAIN_TOLERANCE || dx.amax() < 1e-7 {
                            return Ok(finish(
                                to_params(&x),
                                &r,
                                target,
                                total,
                                failures,
                                grid_best,
                                grid_rms,
                                it,
                                &evaluations,
                            ));
                        }
                        break;
                    }
                    lambda *= 4.0;
                }
                Err(_) => lambda *= 4.0,
            }
        }
        if !accepted {
            progress(&Progress::Iteration {
                iteration: it,
                rms: (2.0 * cost / r.len() as f64).sqrt(),
                lambda,
                params: to_params(&x),
                accepted,
            });
            break;
        }
    }
    Ok(finish(
        to_params(&x),
        &r,
        target,
        total,
        failures,
        grid_best,
        grid_rms,
        iterations,
        &evaluations,
    ))
}

#[allow(clippy::too_many_arguments)]
fn finish(
    params: PokeParams,
    r: &DVector<f64>,
    target: &[TargetCurve],
    grid_points: usize,
    grid_failures: usize,
    grid_best: PokeParams,
    grid_rms: f64,
    iterations: usize,
    evaluations: &AtomicUsize,
) -> FitResult {
    let scale = force_scale(target);
    let rel = rms(r.as_slice());
    FitResult {
        params,
        rms: rel,
        rms_force: rel * scale,
        force_scale: scale,
        grid_points,
        grid_failures,
        grid_best,
        grid_rms,
        iterations,
        evaluations: evaluations.load(Ordering::Relaxed),
    }
}
