//! End-to-end tests of `ves sweep` on the shipped example spec (short Fig. 12 runs).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

const SPEC: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/validation/sweeps/fig12_friction.toml"
);

fn ves() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ves"))
}

fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("sweep");
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join(name);
    let _ = std::fs::remove_file(&p);
    p
}

fn sweep(spec: &Path, out: &Path, extra: &[&str]) -> Output {
    ves()
        .arg("sweep")
        .arg(spec)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .args(extra)
        .output()
        .unwrap()
}

fn ok(o: &Output) -> String {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn failed(o: &Output) -> String {
    assert!(
        !o.status.success(),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Header and rows (as text fields) of a sweep CSV.
fn read(csv: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

#[test]
fn jobs_do_not_change_the_numbers_and_an_interrupted_sweep_resumes_to_the_same_file() {
    let one = tmp("jobs1.csv");
    let two = tmp("jobs2.csv");
    let s1 = ok(&sweep(SPEC.as_ref(), &one, &["--jobs", "1"]));
    ok(&sweep(SPEC.as_ref(), &two, &["--jobs", "2"]));
    assert!(s1.contains("(complete, sorted by sample)"), "{s1}");
    let full = std::fs::read(&one).unwrap();
    assert_eq!(full, std::fs::read(&two).unwrap(), "--jobs 1 and 2 differ");

    let (header, rows) = read(&one);
    assert_eq!(&header[..2], ["sample", "drive.initial_depth"]);
    assert_eq!(&header[header.len() - 2..], ["spec_hash", "error"]);
    for o in [
        "peak_handle_force",
        "mean_handle_force",
        "final_depth",
        "arc_reached",
        "time_to_cecum",
        "loop_time",
        "solver_failures",
    ] {
        col(&header, o);
    }
    let n = rows.len();
    assert!(n >= 4, "{n} samples");
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), header.len());
        assert_eq!(r[0], i.to_string(), "sorted by sample");
        assert_eq!(r[header.len() - 1], "", "sample {i} failed: {r:?}");
    }
    // The friction matters: the samples get to different places.
    let arc = col(&header, "arc_reached");
    let reached: Vec<f64> = rows.iter().map(|r| r[arc].parse().unwrap()).collect();
    let spread = reached.iter().cloned().fold(f64::MIN, f64::max)
        - reached.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread > 1e-3, "arc reached hardly varies: {reached:?}");

    // Interrupted by a sample limit, then resumed.
    let part = tmp("limited.csv");
    let s = ok(&sweep(
        SPEC.as_ref(),
        &part,
        &["--jobs", "2", "--stop-after", "3"],
    ));
    assert!(
        s.contains(&format!("{} of {n} samples missing", n - 3)),
        "{s}"
    );
    assert_eq!(read(&part).1.len(), 3);
    // Without --resume an existing CSV is not overwritten.
    let e = failed(&sweep(SPEC.as_ref(), &part, &[]));
    assert!(e.contains("exists: pass --resume"), "{e}");
    let s = ok(&sweep(SPEC.as_ref(), &part, &["--resume", "--jobs", "2"]));
    assert!(s.contains("3 from the CSV"), "{s}");
    assert_eq!(
        std::fs::read(&part).unwrap(),
        full,
        "resumed after --stop-after"
    );

    // Killed while running, then resumed; a row cut short is dropped and run again.
    let killed = tmp("killed.csv");
    let mut child = ves()
        .arg("sweep")
        .arg(SPEC)
        .arg("--out")
        .arg(&killed)
        .args(["--quiet", "--jobs", "1"])
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while read_rows(&killed) < 1 {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "no row within 2 min"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let rows_at_kill = read_rows(&killed);
    assert!(rows_at_kill < n, "the sweep finished before the kill");
    let mut text = std::fs::read_to_string(&killed).unwrap();
    text.push_str("9,0.3,0.1"); // a write cut short
    std::fs::write(&killed, text).unwrap();
    let s = ok(&sweep(SPEC.as_ref(), &killed, &["--resume"]));
    assert!(s.contains(&format!("{rows_at_kill} from the CSV")), "{s}");
    assert_eq!(
        std::fs::read(&killed).unwrap(),
        full,
        "resumed after a kill"
    );

    // A CSV of another spec is refused.
    let spec2 = tmp("other_seed.toml");
    let text = std::fs::read_to_string(SPEC).unwrap();
    assert!(text.contains("seed = 2026"), "spec layout changed");
    std::fs::write(&spec2, text.replace("seed = 2026", "seed = 7")).unwrap();
    let e = failed(&sweep(&spec2, &part, &["--resume"]));
    assert!(e.contains("was written by another spec (spec hash"), "{e}");
}

fn read_rows(csv: &Path) -> usize {
    std::fs::read_to_string(csv)
        .map(|t| t.matches('\n').count().saturating_sub(1))
        .unwrap_or(0)
}

#[test]
fn a_sample_equals_ves_run_of_its_scenario() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("sweep/scenarios");
    let _ = std::fs::remove_dir_all(&dir);
    let s = ves()
        .arg("sweep")
        .arg(SPEC)
        .arg("--scenarios")
        .arg(&dir)
        .output()
        .unwrap();
    ok(&s);
    let csv = tmp("for_run.csv");
    ok(&sweep(
        SPEC.as_ref(),
        &csv,
        &["--stop-after", "1", "--jobs", "1"],
    ));
    let (header, rows) = read(&csv);
    let i: usize = rows[0][0].parse().unwrap();
    let scen = dir.join(format!("sample_{i:05}.toml"));
    let text = std::fs::read_to_string(&scen).unwrap();
    let mu: f64 = rows[0][col(&header, "contact.mu_static")].parse().unwrap();
    let parsed: toml::Table = text.parse().unwrap();
    assert_eq!(parsed["contact"]["mu_static"].as_float(), Some(mu));
    let out = ves()
        .arg("run")
        .arg(&scen)
        .arg("--out")
        .arg(tmp("run.csv"))
        .args(["--quiet", "--no-plot"])
        .output()
        .unwrap();
    let summary = ok(&out);
    // `ves run` prints the insertion reached and the arc reached with four decimals.
    let depth: f64 = rows[0][col(&header, "final_depth")].parse().unwrap();
    let arc: f64 = rows[0][col(&header, "arc_reached")].parse().unwrap();
    assert!(
        summary.contains(&format!("insertion     reached {depth:.4} m")),
        "{depth}: {summary}"
    );
    assert!(
        summary.contains(&format!("arc reached    {arc:.4} m")),
        "{arc}: {summary}"
    );
}

#[test]
fn a_failing_run_is_a_row_with_its_error_and_a_bad_spec_names_the_path() {
    // The base as a file beside the spec (the embedded Fig. 12 case written out).
    let spec = tmp("failing.toml");
    std::fs::write(
        spec.with_file_name("fig12_base.toml"),
        ves_physics::scenario::FIG12_SCENARIO_TOML,
    )
    .unwrap();
    std::fs::write(
        &spec,
        r#"
scenario = "fig12_base.toml"
duration = 0.5
design = { kind = "grid" }
[[parameter]]
path = "drive.initial_depth"
values = [0.3]
[[parameter]]
path = "solver.max_iterations"
values = [1, 100]
"#,
    )
    .unwrap();
    let csv = tmp("failing.csv");
    ok(&sweep(&spec, &csv, &[]));
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3, "{text}");
    assert!(lines[1].starts_with("0,0.3,1,,,,,,,,"), "{}", lines[1]);
    assert!(lines[1].contains("contact solver failed"), "{}", lines[1]);
    assert!(
        lines[2].starts_with("1,0.3,100,") && lines[2].ends_with(','),
        "{}",
        lines[2]
    );

    std::fs::write(
        &spec,
        "case = \"fig12\"\ndesign = { kind = \"grid\" }\n[[parameter]]\npath = \"contact.wall.stiffness\"\nvalues = [1.0]\n",
    )
    .unwrap();
    let e = failed(&sweep(&spec, &tmp("bad.csv"), &[]));
    assert!(
        e.contains("failing.toml")
            && e.contains("parameter \"contact.wall.stiffness\" does not exist: the scenario's contact has no field \"wall\""),
        "{e}"
    );
}
