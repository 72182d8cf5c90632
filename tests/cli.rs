//! End-to-end tests of the real `ves` binary.

use std::process::Command;

fn ves() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ves"))
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli");
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

#[test]
fn run_writes_csv_and_prints_a_summary() {
    let text =
        ves_physics::scenario::DEFAULT_SCENARIO_TOML.replace("duration = 60.0", "duration = 2.0");
    assert!(
        text.contains("duration = 2.0"),
        "default scenario layout changed"
    );
    let scen = tmp("short.toml");
    std::fs::write(&scen, text).unwrap();
    let csv = tmp("short.csv");
    let out = ves()
        .args(["run"])
        .arg(&scen)
        .arg("--out")
        .arg(&csv)
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    for key in ["handle force", "final tip", "real-time factor", "steps"] {
        assert!(stdout.contains(key), "summary lacks {key}: {stdout}");
    }
    let data = std::fs::read_to_string(&csv).unwrap();
    let mut lines = data.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "time");
    assert!(header.contains(&"handle_force") && header.contains(&"tip_x"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    // 2 s at 5 ms, every 20th step, plus the initial row.
    assert_eq!(rows.len(), 2 * 200 / 20 + 1);
    assert!(rows
        .iter()
        .all(|r| r.len() == header.len() && r.iter().all(|v| v.is_finite())));
    assert!((rows.last().unwrap()[0] - 2.0).abs() < 1e-9);
}

#[test]
fn bad_scenario_is_rejected_with_the_field_named() {
    let text = ves_physics::scenario::DEFAULT_SCENARIO_TOML
        .replace("mu_kinetic = 0.2", "mu_kinetic = 0.9");
    let scen = tmp("bad.toml");
    std::fs::write(&scen, text).unwrap();
    let out = ves()
        .args(["scenario", "check"])
        .arg(&scen)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("contact.mu_kinetic") && err.contains("0.9"),
        "{err}"
    );
    let out = ves().args(["run", "/nonexistent/x.toml"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read scenario"));
}

#[test]
fn scenario_default_prints_the_embedded_scenario() {
    let out = ves().args(["scenario", "default"]).output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    ves_physics::Scenario::from_toml_str(&text).unwrap();
}
