//! `ves calibrate` end to end: the shipped spec in a reduced run writes the fragment and the
//! plot; a bad spec fails naming the field.

use std::process::Command;

fn ves() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ves"))
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("calibrate_cli");
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn number_after(text: &str, key: &str) -> f64 {
    let rest = &text[text.find(key).unwrap_or_else(|| panic!("{key} in {text}")) + key.len()..];
    let tok: String = rest
        .trim_start()
        .chars()
        .take_while(|c| c.is_ascii_digit() || matches!(c, '.' | 'e' | '-' | '+'))
        .collect();
    tok.parse()
        .unwrap_or_else(|_| panic!("number after {key}: {tok:?}"))
}

/// The shipped spec with a 3-point grid and 3 LM iterations: progress on stderr, a fragment
/// that parses as TOML with the three values inside the grid's ranges and a residual below
/// the grid's, and a PNG beside it.
#[test]
fn calibrate_runs_the_shipped_spec_and_writes_the_fragment_and_plot() {
    let spec =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("validation/calibration/colon.toml");
    let out = tmp("colon_fit.toml");
    let png = out.with_extension("png");
    let _ = std::fs::remove_file(&png);
    let t0 = std::time::Instant::now();
    let o = ves()
        .arg("calibrate")
        .arg(&spec)
        .args(["--grid", "3", "--iterations", "3", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    eprintln!("{stderr}\n({:.1} s)", t0.elapsed().as_secs_f64());
    assert!(stderr.contains("grid       27/27"), "{stderr}");
    assert!(stderr.contains("LM   1"), "{stderr}");
    let text = std::fs::read_to_string(&out).unwrap();
    let v: toml::Table = text.parse().unwrap();
    let body = v["colon"]["body"].as_table().unwrap();
    let ei = body["bending_stiffness"].as_float().unwrap();
    let ea = body["axial_stiffness"].as_float().unwrap();
    let k = v["contact"]["wall_stiffness"].as_float().unwrap();
    assert!((0.005..=0.3).contains(&ei), "{ei}");
    assert!((40.0..=2000.0).contains(&ea), "{ea}");
    assert!((1e4..=5e5).contains(&k), "{k}");
    let rms = number_after(&text, "N =");
    let grid = number_after(&text, "best RMS");
    assert!(rms < grid, "LM {rms} % vs grid {grid} %\n{text}");
    let bytes = std::fs::read(&png).unwrap();
    assert!(
        bytes.len() > 10_000 && bytes.starts_with(b"\x89PNG"),
        "{} bytes",
        bytes.len()
    );
}

#[test]
fn calibrate_names_the_bad_field() {
    let dir = tmp("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let spec = dir.join("bad.toml");
    std::fs::write(
        &spec,
        "[target]\nfile = \"none.csv\"\n[fit]\nbending_stiffness = { min = 0.01, max = 0.1, points = 3 }\n\
         axial_stiffness = { min = 100.0, max = 1000.0, points = 3 }\nwall_stiffness = { value = 8.0e4 }\n",
    )
    .unwrap();
    let o = ves().arg("calibrate").arg(&spec).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        stderr.contains("`target.file`") && stderr.contains("none.csv"),
        "{stderr}"
    );
    let o = ves()
        .arg("calibrate")
        .arg(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("validation/calibration/colon.toml"),
        )
        .args(["--grid", "0"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && stderr.contains("`--grid`"),
        "{stderr}"
    );
}
