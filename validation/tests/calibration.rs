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

/// At small indentation VES's simply supported span and the closed form agree (the rig is
/// the document's poke): within 3 % at 2.5 mm at both positions, with the same EI, EA and
/// contact stiffness K_d × ℓ_p/4.
#[test]
fn ves_poke_matches_the_closed_form_at_small_indentation() {
    let rig = quick_rig();
    let p = PokeParams {
        bending_stiffness: 0.0388,
        axial_stiffness: 301.6,
        wall_stiffness: 8.0e4,
    };
    for frac in [0.3, 0.5] {
        let a = frac * rig.span;
        let c = rig.poke(&p, a, 0.003).unwrap();
        let d = 0.0025;
        let k = p.wall_stiffness * rig.poker_length / 4.0;
        let cf = poke_force(p.bending_stiffness, p.axial_stiffness, k, rig.span, a, d);
        let ves = c.force_at(d).unwrap();
        eprintln!(
            "a/L = {frac}: VES {ves:.5} N, closed form {cf:.5} N ({:+.2} %)",
            100.0 * (ves / cf - 1.0)
        );
        assert!((ves / cf - 1.0).abs() < 0.03, "{ves} vs {cf}");
    }
}

/// The shipped target is the closed form of the values its header states.
#[test]
fn shipped_target_is_the_literature_closed_form() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("calibration/colon_wall_target.csv");
    let shipped = std::fs::read_to_string(path).unwrap();
    assert_eq!(shipped, LiteratureTarget::literature().to_csv());
}

const SPEC: &str = r#"
[target]
file = "t.csv"
[fit]
bending_stiffness = { min = 0.01, max = 0.1, points = 3 }
axial_stiffness = { min = 100.0, max = 1000.0, points = 3 }
wall_stiffness = { value = 8.0e4 }
"#;

const CSV: &str = "# c\nindentation_m,force_n,position_fraction\n0.001,0.1,0.5\n0.002,0.2,0.5\n";

fn spec_err(text: &str) -> CalibrationError {
    parse_spec(text, Path::new("."), "spec.toml").unwrap_err()
}

fn field_of(e: &CalibrationError) -> &str {
    match e {
        CalibrationError::Spec { field, .. } | CalibrationError::Io { field, .. } => field,
        other => panic!("expected a field error, got {other}"),
    }
}

#[test]
fn a_valid_spec_and_target_parse() {
    let s = parse_spec(SPEC, Path::new("dir"), "spec.toml").unwrap();
    assert_eq!(s.target_file, Path::new("dir/t.csv"));
    assert_eq!(s.params[0].values().len(), 3);
    assert!(!s.params[2].fitted());
    let t = parse_target(CSV, 0.25, "t.csv").unwrap();
    assert_eq!(t.len(), 1);
    assert!((t[0].position - 0.125).abs() < 1e-15);
}

#[test]
fn a_missing_target_file_is_named() {
    let dir = std::env::temp_dir().join(format!("ves-calib-missing-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let spec = dir.join("spec.toml");
    std::fs::write(&spec, SPEC).unwrap();
    let e = ves_validation::calibrate::spec::load(&spec).unwrap_err();
    assert_eq!(field_of(&e), "target.file", "{e}");
    assert!(e.to_string().contains("t.csv"), "{e}");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_non_monotone_indentation_is_named_with_its_line() {
    let csv = "indentation_m,force_n,position_m\n0.002,0.2,0.1\n0.001,0.1,0.1\n";
    let e = parse_target(csv, 0.25, "t.csv").unwrap_err();
    assert_eq!(
        field_of(&e),
        "target.file (t.csv) line 3 `indentation_m`",
        "{e}"
    );
    assert!(e.to_string().contains("must increase"), "{e}");
}

#[test]
fn an_empty_grid_is_rejected() {
    let e = spec_err(&SPEC.replace(
        "min = 0.01, max = 0.1, points = 3",
        "min = 0.01, max = 0.1, points = 0",
    ));
    assert_eq!(field_of(&e), "fit.bending_stiffness.points", "{e}");
    let e = spec_err(
        &SPEC
            .replace("min = 100.0, max = 1000.0, points = 3", "value = 300.0")
            .replace("min = 0.01, max = 0.1, points = 3", "value = 0.04"),
    );
    assert_eq!(field_of(&e), "fit", "{e}");
}

#[test]
fn negative_and_inverted_ranges_are_rejected() {
    let e = spec_err(&SPEC.replace("min = 100.0", "min = -100.0"));
    assert_eq!(field_of(&e), "fit.axial_stiffness.min", "{e}");
    let e = spec_err(&SPEC.replace("max = 1000.0", "max = 10.0"));
    assert_eq!(field_of(&e), "fit.axial_stiffness.max", "{e}");
    let e = spec_err(&SPEC.replace("value = 8.0e4", "value = -1.0"));
    assert_eq!(field_of(&e), "fit.wall_stiffness.value", "{e}");
    let e = spec_err(&format!("{SPEC}[rig]\nlumen_radius = -0.04\n"));
    assert_eq!(field_of(&e), "rig.lumen_radius", "{e}");
}

#[test]
fn unknown_fields_and_half_given_parameters_are_rejected() {
    match spec_err(&SPEC.replace("[fit]", "[fit]\nbending_stifness = { value = 1.0 }")) {
        CalibrationError::Parse { message, .. } => {
            assert!(message.contains("bending_stifness"), "{message}")
        }
        other => panic!("{other}"),
    }
    let e = spec_err(&SPEC.replace("value = 8.0e4", "value = 8.0e4, min = 1.0"));
    assert_eq!(field_of(&e), "fit.wall_stiffness", "{e}");
}

#[test]
fn bad_target_rows_are_named() {
    let e = parse_target(
        "indentation_m,force_n,position_fraction\n0.001,0.1,1.5\n",
        0.25,
        "t.csv",
    )
    .unwrap_err();
    assert_eq!(
        field_of(&e),
        "target.file (t.csv) line 2 `position_fraction`",
        "{e}"
    );
    let e = parse_target(
        "indentation_m,force_n,position_fraction\n0.001,abc,0.5\n",
        0.25,
        "t.csv",
    )
    .unwrap_err();
    assert_eq!(field_of(&e), "target.file (t.csv) line 2 `force_n`", "{e}");
    let e = parse_target("indentation,force\n", 0.25, "t.csv").unwrap_err();
    assert_eq!(field_of(&e), "target.file (t.csv) line 1", "{e}");
    // A poke the rig cannot reach is a rig error saying what to change.
    let rig = quick_rig();
    match rig.check_reach(0.02, 0.02) {
        Err(CalibrationError::Rig(m)) => assert!(m.contains("too close to the anus"), "{m}"),
        other => panic!("{other:?}"),
    }
}
