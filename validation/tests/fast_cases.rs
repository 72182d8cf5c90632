//! The fast validation cases and the goldens. Regenerate goldens with `VES_UPDATE_GOLDEN=1`.

use std::path::PathBuf;

use ves_validation::cases::{fig12, fig8, seed2, seed2_deformable};
use ves_validation::golden::{self, Tol};
use ves_validation::trace::run_scenario;
use ves_validation::{run_selected, select, Ctx, Status};

fn out_dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("validation")
        .join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Fig. 12 golden at 1 s resolution: forces within 0.005 N + 1 % of the column peak, positions
/// within 0.5 mm + 1 %.
#[test]
fn fig12_golden_and_behaviour() {
    let tr = run_scenario(&fig12::scenario(), 0.5).unwrap();
    let path = out_dir("golden").join("fig12.csv");
    fig12::write_series_csv(&path, &tr, 1.0).unwrap();
    let new = std::fs::read_to_string(&path).unwrap();
    let worst = golden::check("fig12.csv", &new, |col| match col {
        "handle_force" | "colon_axial_force" => Tol {
            abs: 5e-3,
            rel: 1e-2,
        },
        "time" => Tol {
            abs: 1e-9,
            rel: 0.0,
        },
        _ => Tol {
            abs: 5e-4,
            rel: 1e-2,
        },
    })
    .unwrap();
    eprintln!(
        "fig12 golden: worst deviation {:.1} % of the tolerance",
        100.0 * worst
    );
    let a = fig12::analyse(&tr);
    eprintln!("{a:?}");
    assert!((25.0..=45.0).contains(&a.t_peak), "peak at {}", a.t_peak);
    assert!(a.v_bend_min / a.v_approach <= 0.7);
    assert!(a.min_after_turn / a.peak <= 0.75);
    assert!(a.s_tip_final > a.bend.1);
}

/// `seed2` golden (the beam-element report's setup: 10-element scope, rigid S colon, 20,000
/// dynamic steps) at 0.1 s resolution: forces within 0.01 N + 2 % of the column peak,
/// positions within 0.5 mm + 1 %; plus the case's own physical checks (no solver failure, tip
/// stays in the lumen).
#[test]
fn seed2_golden() {
    let tr = seed2::trace().unwrap();
    assert_eq!(tr.steps, 20_000);
    assert_eq!(tr.stats.failures, 0);
    let path = out_dir("golden").join("seed2.csv");
    seed2::write_series_csv(&path, &tr, 0.1).unwrap();
    let new = std::fs::read_to_string(&path).unwrap();
    let worst = golden::check("seed2.csv", &new, |col| match col {
        "push_force" | "colon_axial_force" => Tol {
            abs: 1e-2,
            rel: 2e-2,
        },
        "time" => Tol {
            abs: 1e-9,
            rel: 0.0,
        },
        _ => Tol {
            abs: 5e-4,
            rel: 1e-2,
        },
    })
    .unwrap();
    eprintln!(
        "seed2 golden: worst deviation {:.1} % of the tolerance",
        100.0 * worst
    );
}

/// Seed 2 in the deformable colon (the report's own setup): 20,000 steps without a solver
/// failure, the colon moving (≥ 1 mm) while its anchors hold, the motion planar, the push force
/// in the plausibility band; both figures written.
#[test]
fn seed2_in_the_deformable_colon() {
    let dir = out_dir("seed2_deformable");
    let ctx = Ctx::new(&dir).unwrap();
    let out = seed2_deformable::run(&ctx).unwrap();
    for m in &out.metrics {
        eprintln!("{}: {} {}", m.name, m.value_text(), m.unit);
        assert!(m.passed, "{m:?}");
    }
    assert_eq!(out.plots.len(), 2);
    for p in &out.plots {
        let bytes = std::fs::read(dir.join(p)).unwrap();
        assert!(bytes.len() > 20_000, "{p} is empty");
    }
}

/// The fast cases through the runner (report, plots, pass/fail).
#[test]
fn fast_cases_pass_and_write_the_report() {
    let specs: Vec<_> = select(None)
        .unwrap()
        .into_iter()
        .filter(|c| c.fast)
        .collect();
    assert!(specs.iter().any(|c| c.name == "fig12_picture"));
    let dir = out_dir("fast");
    let report = run_selected(&specs, &dir, 2, &|p| eprintln!("{p:?}")).unwrap();
    for r in &report.results {
        assert_eq!(
            r.status,
            Status::Pass,
            "{}: {:?} {:?}",
            r.name,
            r.error,
            r.output.metrics
        );
        for p in &r.output.plots {
            let bytes = std::fs::read(dir.join(p)).unwrap();
            assert!(bytes.len() > 5_000, "{p} is empty");
        }
    }
    let md = std::fs::read_to_string(&report.report_path).unwrap();
    assert!(md.contains("fig12_picture.png") && md.contains("**PASS**"));
    assert!(report.passed());
}

/// Fig. 8 numbers directly (the case is also in the fast set).
#[test]
fn fig8_case_metrics() {
    let ctx = Ctx::new(&out_dir("fig8")).unwrap();
    let out = fig8::run(&ctx).unwrap();
    for m in &out.metrics {
        assert!(m.passed, "{m:?}");
    }
}

/// `--case` selection: exact names and substrings; unknown names are an error.
#[test]
fn case_selection() {
    assert_eq!(select(Some("fig12")).unwrap().len(), 1);
    assert!(select(Some("fig")).unwrap().len() >= 3);
    assert!(select(Some("no-such-case")).is_err());
}
