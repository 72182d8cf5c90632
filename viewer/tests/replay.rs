//! Loading run files: a run the physics produced through the CSV columns the monitor reads,
//! and every kind of bad file refused with what is wrong and how to fix it.

use std::path::{Path, PathBuf};

use ves_live::columns;
use ves_physics::{Scenario, Simulation};
use ves_viewer::{load_run, ViewerError};

fn dir() -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("replay");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A run CSV with the `handle`, `nodes` and `contact_vectors` columns written from real
/// simulation outputs (the layout of `ves run --out`), and its sidecar scenario.
fn write_run(
    name: &str,
    steps: usize,
    with_vectors: bool,
    sidecar: bool,
) -> (PathBuf, Vec<Vec<f64>>) {
    let sc = Scenario::default_fig12();
    let mut sim = Simulation::new(&sc).unwrap();
    let n = sim.scope().n_nodes();
    let mut header = vec!["time".to_owned()];
    header.extend(
        [
            columns::HANDLE_FORCE,
            columns::HANDLE_TORQUE,
            columns::INSERTION_DEPTH,
            columns::ROLL_ANGLE,
        ]
        .map(String::from),
    );
    for i in 0..n {
        header.extend(columns::node(i));
    }
    if with_vectors {
        for i in 0..n {
            header.extend(columns::contact_vector(i));
        }
    }
    let mut text = header.join(",") + "\n";
    let mut rows = Vec::new();
    for k in 0..=steps {
        if k > 0 {
            for _ in 0..20 {
                sim.step_scripted(sc.internal_step).unwrap();
            }
        }
        let o = sim.outputs();
        let mut r = vec![
            o.time,
            o.handle_force,
            o.handle_torque,
            o.insertion_depth,
            o.roll_angle,
        ];
        for p in &o.nodes {
            r.extend([p.x, p.y, p.z]);
        }
        if with_vectors {
            let st = ves_live::capture::node_contact_states(o, n);
            for (f, s) in o.node_contact_force.iter().zip(&st) {
                r.extend([f.x, f.y, f.z, f64::from(*s)]);
            }
        }
        text += &r
            .iter()
            .map(|x| format!("{x:.9e}"))
            .collect::<Vec<_>>()
            .join(",");
        text += "\n";
        rows.push(r);
    }
    let path = dir().join(format!("{name}.csv"));
    std::fs::write(&path, text).unwrap();
    let side = columns::sidecar_scenario(&path);
    if sidecar {
        std::fs::write(&side, sc.to_toml_string()).unwrap();
    } else {
        let _ = std::fs::remove_file(&side);
    }
    (path, rows)
}

#[test]
fn a_run_replays_with_the_colon_of_its_scenario() {
    let (path, rows) = write_run("ok", 12, true, true);
    let rec = load_run(&path, None).unwrap();
    assert!(rec.scene.warnings.is_empty(), "{:?}", rec.scene.warnings);
    assert_eq!(rec.scene.node_count, 6);
    let colon = rec.scene.colon.as_ref().unwrap();
    assert!(colon.cap && colon.centreline.len() > 100);
    assert_eq!(rec.frames.len(), rows.len());
    for (f, r) in rec.frames.iter().zip(&rows) {
        // Values as written to 10 significant digits.
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + b.abs());
        assert!(close(f.time, r[0]));
        assert!(close(f.handle_force.unwrap(), r[1]));
        assert!(close(f.nodes[5][1], r[5 + 5 * 3 + 1]));
        assert_eq!(f.contact_state.len(), 6);
    }
}

#[test]
fn missing_parts_become_warnings_when_a_replay_is_still_possible() {
    let (path, _) = write_run("partial", 3, false, false);
    let rec = load_run(&path, None).unwrap();
    let w = rec.scene.warnings.join("\n");
    assert!(w.contains("contact_vectors"), "{w}");
    assert!(w.contains("partial.scenario.toml not found"), "{w}");
    assert!(rec.scene.colon.is_none());
    assert!(rec.frames.iter().all(|f| f.contact_force.is_empty()));
}

fn refused(name: &str, text: &str, needles: &[&str]) {
    let path = dir().join(format!("{name}.csv"));
    std::fs::write(&path, text).unwrap();
    let _ = std::fs::remove_file(columns::sidecar_scenario(&path));
    let e = load_run(&path, None).expect_err(name).to_string();
    for n in needles {
        assert!(e.contains(n), "{name}: {e:?} lacks {n:?}");
    }
}

#[test]
fn bad_run_files_are_refused_with_what_is_wrong() {
    refused(
        "no_nodes",
        "time,handle_force\n0,0.1\n0.1,0.2\n",
        &[
            "no node position columns",
            "node_0_x",
            "\"nodes\"",
            "[output]",
        ],
    );
    refused("empty", "", &["empty file"]);
    refused("header_only", "time,node_0_x\n", &["no data rows"]);
    refused("not_a_run", "a,b\n1,2\n", &["expected \"time\""]);
    let nodes = "time,node_0_x,node_0_y,node_0_z,node_1_x,node_1_y,node_1_z";
    refused(
        "bad_number",
        &format!("{nodes}\n0,0,0,0,1,0,0\n0.1,0,0,zero,1,0,0\n"),
        &["line 3", "node_0_z", "\"zero\""],
    );
    refused(
        "short_row",
        &format!("{nodes}\n0,0,0,0,1,0\n"),
        &["line 2", "6 fields", "has 7"],
    );
    refused(
        "partial_group",
        "time,node_0_x,node_0_y,node_0_z,node_1_x,node_1_z\n0,0,0,0,1,0\n",
        &["node_1_y is missing"],
    );
    refused(
        "bad_state",
        &format!(
            "{nodes},contact_0_fx,contact_0_fy,contact_0_fz,contact_0_state,contact_1_fx,\
             contact_1_fy,contact_1_fz,contact_1_state\n0,0,0,0,1,0,0,0,0,0,0,0,0,0,5\n"
        ),
        &["contact_1_state = 5"],
    );
    refused(
        "not_finite",
        &format!("{nodes}\n0,0,0,0,inf,0,0\n"),
        &["frame.nodes[1]", "not finite"],
    );
    let e = load_run(Path::new("/nonexistent/run.csv"), None).unwrap_err();
    assert!(matches!(e, ViewerError::Read { .. }), "{e}");
}

#[test]
fn a_scenario_that_does_not_fit_the_run_is_refused() {
    let (path, _) = write_run("mismatch", 2, true, false);
    let other = dir().join("other.toml");
    let text = ves_physics::scenario::FIG12_SCENARIO_TOML.replace("segments = 5", "segments = 8");
    std::fs::write(&other, text).unwrap();
    let e = load_run(&path, Some(&other)).unwrap_err().to_string();
    assert!(e.contains("9 nodes") && e.contains("has 6"), "{e}");
    std::fs::write(&other, "name = 1").unwrap();
    let e = load_run(&path, Some(&other)).unwrap_err().to_string();
    assert!(e.contains("other.toml"), "{e}");
}
