//! `ves calibrate`'s library: the poke test simulated with VES against its closed form, the
//! recovery of known parameters from a synthetic VES curve, and the spec's errors.

use std::path::Path;
use std::time::Instant;

use ves_validation::calibrate::closed_form::{poke_force, LiteratureTarget};
use ves_validation::calibrate::fit::{fit, model_curves, Progress};
use ves_validation::calibrate::poke::{PokeParams, PokeRig};
use ves_validation::calibrate::spec::{parse_spec, parse_target, Param, Spec, TargetCurve};
use ves_validation::calibrate::CalibrationError;

/// A coarser rig than the shipped spec's (fewer samples), to keep the test short.
fn quick_rig() -> PokeRig {
    PokeRig {
        samples: 24,
        settle_steps: 1,
        ..PokeRig::default()
    }
}

/// Synthetic target: VES's own poke curves at `truth`, sampled at `points` indentations.
fn synthetic(
    rig: &PokeRig,
    truth: &PokeParams,
    positions: &[f64],
    points: usize,
) -> Vec<TargetCurve> {
    let top = 0.02;
    let skeleton: Vec<TargetCurve> = positions
        .iter()
        .map(|&a| TargetCurve {
            position: a,
            indentation: (1..=points)
                .map(|k| top * k as f64 / points as f64)
                .collect(),
            force: vec![0.0; points],
        })
        .collect();
    let curves = model_curves(rig, &skeleton, truth).unwrap();
    skeleton
        .into_iter()
        .zip(curves)
        .map(|(mut c, m)| {
            c.force = c
                .indentation
                .iter()
                .map(|&d| m.force_at(d).unwrap())
                .collect();
            c
        })
        .collect()
}

/// Calibration recovers known parameters from a synthetic curve made with them, within 2 %:
/// the curve is VES's poke at (EI, EA, K_d) = (0.04 N m², 300 N, 8e4 N/m²) at a/L = 0.3 and
/// 0.5; the grid (3 log-spaced points per parameter) contains none of them.
#[test]
fn calibration_recovers_known_parameters_from_a_synthetic_curve() {
    let rig = quick_rig();
    let truth = PokeParams {
        bending_stiffness: 0.04,
        axial_stiffness: 300.0,
        wall_stiffness: 8.0e4,
    };
    let target = synthetic(&rig, &truth, &[0.3 * rig.span, 0.5 * rig.span], 8);
    let spec = Spec {
        target_file: "synthetic".into(),
        rig,
        params: [
            Param::Grid {
                min: 0.01,
                max: 0.2,
                points: 3,
            },
            Param::Grid {
                min: 80.0,
                max: 1400.0,
                points: 3,
            },
            Param::Grid {
                min: 2.5e4,
                max: 3.0e5,
                points: 3,
            },
        ],
        max_iterations: 30,
    };
    for (p, t) in spec.params.iter().zip(truth.to_array()) {
        assert!(
            p.values().iter().all(|v| (v / t - 1.0).abs() > 0.05),
            "{p:?} contains {t}"
        );
    }
    let t0 = Instant::now();
    let iterations = std::sync::Mutex::new(Vec::new());
    let r = fit(&spec, &target, 2, &|p| {
        if let Progress::Iteration { rms, .. } = p {
            iterations.lock().unwrap().push(*rms);
        }
    })
    .unwrap();
    let got = r.params.to_array();
    let err: Vec<f64> = got
        .iter()
        .zip(truth.to_array())
        .map(|(g, t)| g / t - 1.0)
        .collect();
    eprintln!(
        "recovery: EI {:.6e} ({:+.3} %), EA {:.6e} ({:+.3} %), K_d {:.6e} ({:+.3} %); grid best \
         {:?} at RMS {:.3e}; final RMS {:.3e} after {} LM iterations, {} rig runs, {:.1} s",
        got[0],
        100.0 * err[0],
        got[1],
        100.0 * err[1],
        got[2],
        100.0 * err[2],
        r.grid_best.to_array(),
        r.grid_rms,
        r.rms,
        r.iterations,
        r.evaluations,
        t0.elapsed().as_secs_f64()
    );
    assert_eq!(r.grid_points, 27);
    assert!(
        r.grid_rms > 10.0 * r.rms,
        "the refinement must improve on the grid"
    );
    for e in err {
        assert!(e.abs() <= 0.02, "{e}");
    }
    // The iterations printed decrease.
    let it = iterations.into_inner().unwrap();
    assert!(it.windows(2).all(|w| w[1] <= w[0]), "{it:?}");
}
