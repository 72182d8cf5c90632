//! `ves linearize`: the model file and its refusals.

use std::process::Command;

fn ves() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ves"))
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("ves_linearize_cli_{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// The Fig. 12 case is force-driven: by default the model maps thrust and twist to the actual
/// depth and roll (and the tip), with units from the FMU's table; the matrices have the
/// scenario's state count (6 nodes × 3 + 5 rolls = 23).
#[test]
fn force_driven_defaults_and_the_json_layout() {
    let out = tmp("fig12.json");
    let r = ves()
        .args(["linearize", "--case", "fig12", "--at", "0.5", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let names = |k: &str| -> Vec<String> {
        v[k].as_array()
            .unwrap()
            .iter()
            .map(|s| s["name"].as_str().unwrap().to_string())
            .collect()
    };
    assert_eq!(names("inputs"), ["thrust_force", "twist_torque"]);
    assert_eq!(
        names("outputs")[..2],
        ["insertion_depth_actual", "roll_angle_actual"]
    );
    assert_eq!(v["inputs"][0]["unit"], "N");
    assert_eq!(v["outputs"][0]["unit"], "m");
    assert_eq!(v["n_states"], 23);
    assert_eq!(v["A"].as_array().unwrap().len(), 23);
    assert_eq!(v["B"][0].as_array().unwrap().len(), 2);
    assert_eq!(v["C"].as_array().unwrap().len(), 5);
    assert_eq!(v["dt"], 0.005);
    // Pushing harder moves the scope in: a positive steady-state gain thrust -> depth shows
    // in the summary.
    let text = String::from_utf8_lossy(&r.stdout);
    assert!(text.contains("steady-state gain"), "{text}");
}

#[test]
fn refusals_name_what_is_wrong() {
    let run = |args: &[&str]| {
        let r = ves().arg("linearize").args(args).output().unwrap();
        assert!(!r.status.success(), "{args:?} accepted");
        String::from_utf8_lossy(&r.stderr).to_string()
    };
    let out = tmp("x.json");
    let out = out.to_str().unwrap();
    let e = run(&[
        "--case",
        "fig12",
        "--at",
        "0.1",
        "--outputs",
        "handle_forse",
        "--out",
        out,
    ]);
    assert!(e.contains("unknown output \"handle_forse\""), "{e}");
    let e = run(&[
        "--case", "fig12", "--at", "0.1", "--inputs", "depth", "--out", out,
    ]);
    assert!(e.contains("unknown input \"depth\""), "{e}");
    let e = run(&["--case", "fig12", "--at", "1000", "--out", out]);
    assert!(e.contains("--at 1000 s is outside"), "{e}");
    let e = run(&["--case", "fig12", "--at", "0.1", "--out", "model.txt"]);
    assert!(e.contains(".json, .npz or .mat"), "{e}");
}
