//! `ves linearize`: the model file and its refusals.

use std::process::Command;

fn ves() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ves"))
}

/// Runs `ves linearize ARGS`, which must fail; its stderr.
fn refused(args: &[&str]) -> String {
    let r = ves().arg("linearize").args(args).output().unwrap();
    assert!(!r.status.success(), "{args:?} accepted");
    String::from_utf8_lossy(&r.stderr).to_string()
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
    // Force-driven and free at 0.5 s: the depth integrates the push, so A has eigenvalues
    // at 1 and the summary says there is no steady-state gain (rather than printing the
    // huge numbers of a near-singular I - A).
    let text = String::from_utf8_lossy(&r.stdout);
    assert!(text.contains("steady-state gain: none, A has"), "{text}");
}

/// `--rig`: the controller slot's plant, rig beside the force-driven endoscope at the
/// system's 1 ms step; its operating point is the endoscope's (fig12 at 2 s: pushed with
/// 1 N, moving at ~1 cm/s), so the rig's scope moves at the endoscope's speed under the
/// hand's push = the thrust, and nothing couples the two blocks.
#[test]
fn rig_system_model_is_the_slot_plant_at_the_endoscope_operating_point() {
    let out = tmp("rig.json");
    let r = ves()
        .args([
            "linearize",
            "--case",
            "fig12",
            "--at",
            "2",
            "--rig",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let sig = |k: &str, name: &str| -> serde_json::Value {
        v[k].as_array()
            .unwrap()
            .iter()
            .find(|s| s["name"] == name)
            .unwrap_or_else(|| panic!("{k} {name} missing"))
            .clone()
    };
    assert_eq!(v["dt"], 0.001);
    assert_eq!(v["blocks"][0]["element"], "Rig");
    assert_eq!(v["blocks"][0]["states"], 12);
    assert_eq!(v["blocks"][1]["element"], "Endoscope");
    assert_eq!(v["blocks"][1]["states"], 23);
    assert_eq!(v["n_states"], 35);
    assert_eq!(v["inputs"].as_array().unwrap().len(), 6);
    assert_eq!(sig("inputs", "Rig.motor_voltage[1]")["unit"], "V");
    assert_eq!(sig("outputs", "Rig.scope_force")["unit"], "N");
    assert_eq!(
        sig("outputs", "Endoscope.insertion_depth_actual")["unit"],
        "m"
    );
    // The operating point: the hand's push on the rig is the endoscope's thrust, and the rig's
    // scope moves with the endoscope's speed (fig12 at 2 s: ~1 cm/s).
    let thrust = sig("inputs", "Endoscope.thrust_force")["value"]
        .as_f64()
        .unwrap();
    let hand = sig("inputs", "Rig.hand_force[1]")["value"]
        .as_f64()
        .unwrap();
    assert_eq!(thrust, hand);
    assert!((thrust - 1.0).abs() < 1e-12, "thrust {thrust}");
    let speed = sig("outputs", "Rig.scope_velocity")["value"]
        .as_f64()
        .unwrap();
    assert!(speed > 0.005 && speed < 0.02, "rig speed {speed}");
    // The rollers hold the push: in steady motion (no insertion drag) they take the hand's
    // force.
    let roller = sig("outputs", "Rig.scope_force")["value"].as_f64().unwrap();
    assert!((roller + hand).abs() < 1e-6 * hand, "roller force {roller}");
    // Block-diagonal: no rig state feeds the endoscope and vice versa; rig inputs reach only
    // rig states.
    let a = v["A"].as_array().unwrap();
    let b = v["B"].as_array().unwrap();
    let at = |m: &Vec<serde_json::Value>, i: usize, j: usize| m[i][j].as_f64().unwrap();
    for i in 0..35 {
        for j in 0..35 {
            if (i < 12) != (j < 12) {
                assert_eq!(at(a, i, j), 0.0, "A[{i}][{j}]");
            }
        }
        for j in 0..6 {
            if (i < 12) != (j < 4) {
                assert_eq!(at(b, i, j), 0.0, "B[{i}][{j}]");
            }
        }
    }
    // The linear motor's voltage moves the rig's scope: B has that column.
    assert!((0..12).any(|i| at(b, i, 0) != 0.0));
    let text = String::from_utf8_lossy(&r.stdout);
    assert!(text.contains("rotary motor is at rest"), "{text}");
}

#[test]
fn rig_refusals_name_what_is_wrong() {
    let out = tmp("y.json");
    let out = out.to_str().unwrap();
    let base = ["--case", "fig12", "--at", "1", "--rig", "--out", out];
    let with = |extra: &[&str]| -> Vec<String> {
        base.iter().chain(extra).map(|s| s.to_string()).collect()
    };
    let args = with(&["--outputs", "scope_force"]);
    let e = refused(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(
        e.contains("Rig.<VesRig output> or Endoscope.<VesEndoscope output>"),
        "{e}"
    );
    let args = with(&["--outputs", "Rig.scope_speed"]);
    let e = refused(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(e.contains("unknown rig output \"scope_speed\""), "{e}");
    let args = with(&["--inputs", "thrust_force"]);
    let e = refused(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(e.contains("unknown --rig input \"thrust_force\""), "{e}");
    let e = refused(&[
        "--case",
        "fig12",
        "--at",
        "1",
        "--rig-config",
        "rig.toml",
        "--out",
        out,
    ]);
    assert!(e.contains("--rig"), "{e}");
}

#[test]
fn refusals_name_what_is_wrong() {
    let out = tmp("x.json");
    let out = out.to_str().unwrap();
    let e = refused(&[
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
    let e = refused(&[
        "--case", "fig12", "--at", "0.1", "--inputs", "depth", "--out", out,
    ]);
    assert!(e.contains("unknown input \"depth\""), "{e}");
    let e = refused(&["--case", "fig12", "--at", "1000", "--out", out]);
    assert!(e.contains("--at 1000 s is outside"), "{e}");
    let e = refused(&["--case", "fig12", "--at", "0.1", "--out", "model.txt"]);
    assert!(e.contains(".json, .npz or .mat"), "{e}");
}
