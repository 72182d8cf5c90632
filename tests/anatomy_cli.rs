//! `ves anatomy import|export` end to end, and a scenario naming a centreline file loaded by
//! the CLI relative to its own directory.

use std::path::{Path, PathBuf};
use std::process::Command;

use ves_physics::colon::Tube;
use ves_physics::scenario::{CentrelineSpec, RadiusSpec, FIG12_SCENARIO_TOML};
use ves_physics::Scenario;

fn ves() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ves"))
}

fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("anatomy_cli");
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn shipped_csv() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fmu/physics/tests/data/small_colon.csv")
}

/// The fragment on stdout parses as TOML: a spline and a radius table in metres.
#[test]
fn import_prints_a_colon_fragment_and_a_summary() {
    let out = ves()
        .args(["anatomy", "import"])
        .arg(shipped_csv())
        .args(["--units", "mm", "--spacing", "0.01"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("points, length 0.5"), "{stderr}");
    let frag: toml::Table = String::from_utf8(out.stdout).unwrap().parse().unwrap();
    let colon = frag["colon"].as_table().unwrap();
    assert_eq!(colon["centreline"]["kind"].as_str(), Some("spline"));
    let pts = colon["centreline"]["points"].as_array().unwrap();
    let r = colon["radius"]["value"].as_array().unwrap();
    assert_eq!(pts.len(), r.len());
    assert!(pts.len() > 50 && pts.len() < 60, "{}", pts.len());
    let r0 = r[0].as_float().unwrap();
    assert!((r0 - 0.018).abs() < 1e-12, "{r0}");
    // Units are required for a CSV file; a bad file names itself.
    let out = ves()
        .args(["anatomy", "import"])
        .arg(shipped_csv())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("small_colon.csv") && stderr.contains("units"),
        "{stderr}"
    );
}

/// A scenario naming the CSV (relative to its directory) loads, exports in each format and
/// the export imports back to the same colon (points and radius at the tube's samples).
#[test]
fn export_of_an_anatomy_scenario_imports_back_to_the_same_colon() {
    std::fs::copy(shipped_csv(), tmp("patient.csv")).unwrap();
    let start = FIG12_SCENARIO_TOML.find("[colon]").unwrap();
    let end = FIG12_SCENARIO_TOML.find("[contact]").unwrap();
    let text = format!(
        "{}[colon]\ncentreline = {{ kind = \"anatomy\", file = \"patient.csv\", units = \"mm\" }}\n{}",
        &FIG12_SCENARIO_TOML[..start],
        &FIG12_SCENARIO_TOML[end..]
    );
    let scenario = tmp("anatomy.toml");
    std::fs::write(&scenario, &text).unwrap();
    let out = ves()
        .args(["scenario", "check"])
        .arg(&scenario)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The expected colon: the resolved scenario's tube samples.
    let mut sc = Scenario::from_toml_str(&text).unwrap();
    sc.resolve_files(&|f| std::fs::read(tmp(f)).map_err(|e| e.to_string()))
        .unwrap();
    assert!(matches!(sc.colon.centreline, CentrelineSpec::Spline { .. }));
    assert!(matches!(sc.colon.radius, RadiusSpec::Table { .. }));
    let tube = Tube::new(&sc.colon, sc.scope.radius, 0.0);
    let want: Vec<[f64; 3]> = tube.points()[1..].iter().map(|p| [p.x, p.y, p.z]).collect();
    let want_r: Vec<f64> = tube.arc_lengths()[1..]
        .iter()
        .map(|&s| tube.colon_radius(s))
        .collect();
    for (format, units, tol) in [("csv", "m", 0.0), ("json", "mm", 1e-15), ("vtp", "m", 0.0)] {
        let file = tmp(&format!("export.{format}"));
        let out = ves()
            .args(["anatomy", "export"])
            .arg(&scenario)
            .args(["--format", format, "--units", units, "--out"])
            .arg(&file)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let out = ves()
            .args(["anatomy", "import"])
            .arg(&file)
            .args(["--units", units, "--curve", "polyline"])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let frag: toml::Table = String::from_utf8(out.stdout).unwrap().parse().unwrap();
        let colon = frag["colon"].as_table().unwrap();
        let pts = colon["centreline"]["points"].as_array().unwrap();
        let r = colon["radius"]["value"].as_array().unwrap();
        assert_eq!(pts.len(), want.len(), "{format}");
        for (k, (p, q)) in pts.iter().zip(&want).enumerate() {
            let p = p.as_array().unwrap();
            for c in 0..3 {
                let x = p[c].as_float().unwrap();
                assert!(
                    (x - q[c]).abs() <= tol,
                    "{format} point {k}: {x} vs {}",
                    q[c]
                );
            }
            let rv = r[k].as_float().unwrap();
            assert!(
                (rv - want_r[k]).abs() <= tol,
                "{format} radius {k}: {rv} vs {}",
                want_r[k]
            );
        }
    }
}
