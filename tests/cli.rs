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
        ves_physics::scenario::FIG12_SCENARIO_TOML.replace("duration = 60.0", "duration = 2.0");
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
    for key in ["colon force", "final tip", "real-time factor", "steps"] {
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

/// Runs `ves run` on `scenario_text` (written to `name.toml`), returns stdout, the CSV header
/// and rows, and the path the plot goes to.
fn run_scenario(
    scenario_text: &str,
    name: &str,
    extra: &[&str],
) -> (String, Vec<String>, Vec<Vec<f64>>, std::path::PathBuf) {
    let scen = tmp(&format!("{name}.toml"));
    std::fs::write(&scen, scenario_text).unwrap();
    let csv = tmp(&format!("{name}.csv"));
    let png = csv.with_extension("png");
    let _ = std::fs::remove_file(&png);
    let out = ves()
        .args(["run"])
        .arg(&scen)
        .arg("--out")
        .arg(&csv)
        .arg("--quiet")
        .args(extra)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let data = std::fs::read_to_string(&csv).unwrap();
    let mut lines = data.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        header,
        rows,
        png,
    )
}

/// The number after `key` in `text` (the first whitespace-separated token that parses).
fn number_after(text: &str, key: &str) -> f64 {
    let at = text
        .find(key)
        .unwrap_or_else(|| panic!("summary lacks {key:?}:\n{text}"));
    text[at + key.len()..]
        .split_whitespace()
        .find_map(|w| w.trim_end_matches([',', ')', ';']).parse().ok())
        .unwrap_or_else(|| panic!("no number after {key:?}:\n{text}"))
}

/// Column `name` of the CSV rows, without the initial state (row 0).
fn column(header: &[String], rows: &[Vec<f64>], name: &str) -> Vec<(f64, f64)> {
    let k = header.iter().position(|h| h == name).unwrap();
    rows[1..].iter().map(|r| (r[0], r[k])).collect()
}

/// (time, value) of the largest value.
fn max_of(col: &[(f64, f64)]) -> (f64, f64) {
    col.iter().copied().fold(
        (f64::NAN, f64::NEG_INFINITY),
        |a, b| if b.1 > a.1 { b } else { a },
    )
}

/// Every step in the CSV, so the summary's figures can be checked against it.
fn every_step(text: &str) -> String {
    let t = text.replace("every = 20 ", "every = 1  ");
    assert!(t.contains("every = 1  "), "scenario layout changed");
    t
}

/// A decoded RGB image.
struct Image {
    width: u32,
    height: u32,
    rgb: Vec<[u8; 3]>,
}

fn decode_png(path: &std::path::Path) -> Image {
    let file =
        std::fs::File::open(path).unwrap_or_else(|e| panic!("no plot at {}: {e}", path.display()));
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .expect("a valid PNG");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("a PNG frame");
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    let channels = match info.color_type {
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        other => panic!("unexpected colour type {other:?}"),
    };
    let rgb = buf[..info.buffer_size()]
        .chunks(channels)
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    Image {
        width: info.width,
        height: info.height,
        rgb,
    }
}

impl Image {
    fn count(&self, c: [u8; 3]) -> usize {
        self.rgb.iter().filter(|&&p| p == c).count()
    }
    fn distinct_colours(&self) -> usize {
        let mut v = self.rgb.clone();
        v.sort_unstable();
        v.dedup();
        v.len()
    }
    fn non_white_fraction(&self) -> f64 {
        let n = self.rgb.iter().filter(|&&p| p != [255, 255, 255]).count();
        n as f64 / self.rgb.len() as f64
    }
}

/// The plot is a real picture: several colours, mostly white but not blank, and the lines of
/// the named colours drawn with many pixels each.
fn check_plot(img: &Image, lines: &[(&str, [u8; 3], usize)]) {
    assert_eq!((img.width, img.height), (1500, 840));
    let colours = img.distinct_colours();
    let ink = img.non_white_fraction();
    eprintln!(
        "plot: {colours} distinct colours, {:.1} % non-white",
        100.0 * ink
    );
    assert!(colours >= 100, "only {colours} distinct colours");
    assert!((0.03..0.6).contains(&ink), "non-white fraction {ink}");
    for (what, c, min) in lines {
        let n = img.count(*c);
        eprintln!("plot: {what}: {n} pixels of {c:?}");
        assert!(n >= *min, "{what}: {n} pixels of {c:?} (want >= {min})");
    }
}

#[test]
fn the_plot_check_rejects_a_blank_or_lineless_picture() {
    let blank = Image {
        width: 1500,
        height: 840,
        rgb: vec![[255, 255, 255]; 1500 * 840],
    };
    assert!(std::panic::catch_unwind(|| check_plot(&blank, &[])).is_err());
    // Colourful noise without the named line's colour.
    let noise = Image {
        rgb: (0..1500 * 840u32)
            .map(|i| {
                if i % 4 == 0 {
                    [(i % 251) as u8, (i % 241) as u8, (i % 239) as u8]
                } else {
                    [255, 255, 255]
                }
            })
            .collect(),
        ..blank
    };
    check_plot(&noise, &[]);
    assert!(
        std::panic::catch_unwind(|| check_plot(&noise, &[("a line", [0, 114, 178], 1000)]))
            .is_err()
    );
}

#[test]
fn force_driven_summary_reports_the_colon_force_insertion_and_tip_and_writes_the_plot() {
    // Start in the bend so the colon pushes back within a short run.
    let text = every_step(
        &ves_physics::scenario::FIG12_SCENARIO_TOML
            .replace("duration = 60.0", "duration = 2.0")
            .replace("initial_depth = 0.02 ", "initial_depth = 0.25 "),
    );
    assert!(
        text.contains("initial_depth = 0.25 "),
        "scenario layout changed"
    );
    let (stdout, header, rows, png) = run_scenario(&text, "force", &[]);
    for key in [
        "force-driven: thrust 1.0000 N and twist 0.0000 N.m prescribed",
        "reactive force resisting insertion: peak",
        "insertion     reached",
        "tip           arc length",
        "contacts      up to",
        "wall force",
        "plot",
    ] {
        assert!(stdout.contains(key), "summary lacks {key}:\n{stdout}");
    }
    // The thrust is an input in force mode: not reported as a result.
    assert!(!stdout.contains("handle force"), "{stdout}");
    let (t_peak, peak) = max_of(&column(&header, &rows, "colon_axial_force"));
    let printed = number_after(&stdout, "resisting insertion: peak");
    assert!((printed - peak).abs() < 1e-4, "{printed} vs CSV {peak}");
    let printed_t = number_after(&stdout, &format!("peak {printed:.4} N at t ="));
    assert!(
        (printed_t - t_peak).abs() < 1e-6,
        "{printed_t} vs CSV {t_peak}"
    );
    let depth = column(&header, &rows, "insertion_depth");
    let reached = number_after(&stdout, "insertion     reached");
    assert!((reached - depth.last().unwrap().1).abs() < 1e-4);
    assert!(
        reached > 0.25 + 1e-3,
        "1 N of thrust moves the scope in: {reached} m"
    );
    assert!(peak > 0.0, "the colon pushes back in the bend");
    assert!(stdout.contains(&format!("plot          {}", png.display())));
    check_plot(
        &decode_png(&png),
        &[
            ("reactive-force curve", [213, 94, 0], 1000),
            ("tip arc-length curve", [0, 158, 115], 600),
            ("scope at the end", [63, 0, 125], 1000),
        ],
    );
}

#[test]
fn motion_driven_summary_reports_handle_force_torque_contacts_and_the_largest_wall_force() {
    let text = every_step(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/fmu/endoscope/resources/motion_insertion.toml"
        ))
        .unwrap(),
    );
    // Start in the bend so the wall is touched within a short run.
    let text = text
        .replace("duration = 10.0", "duration = 1.5")
        .replace("start = 0.02,", "start = 0.25,")
        .replace("initial_depth = 0.02 ", "initial_depth = 0.25 ");
    assert!(text.contains("start = 0.25,") && text.contains("initial_depth = 0.25 "));
    let (stdout, header, rows, png) = run_scenario(&text, "motion", &[]);
    for key in [
        "motion-driven: insertion 0.2500 .. 0.2950 m and roll 0.0000 rad prescribed",
        "handle force  peak",
        "handle torque peak",
        "contacts      up to",
        "wall force    largest",
        "Trainee metrics",
        "push           peak",
    ] {
        assert!(stdout.contains(key), "summary lacks {key}:\n{stdout}");
    }
    assert!(!stdout.contains("insertion     reached"), "{stdout}");
    let force = column(&header, &rows, "handle_force");
    let (t_peak, peak) = max_of(&force);
    assert!(force.iter().all(|f| f.1 >= 0.0), "pushing in: no pull");
    assert!((number_after(&stdout, "handle force  peak") - peak).abs() < 1e-4);
    assert!((number_after(&stdout, &format!("peak {peak:.4} N at t =")) - t_peak).abs() < 1e-6);
    // The trainee metrics' time-weighted mean |F| (linear between steps): the trapezoid.
    // From t = 0 (the initial state's handle force, 0: no step solved yet).
    let k = header.iter().position(|h| h == "handle_force").unwrap();
    assert_eq!((rows[0][0], rows[0][k]), (0.0, 0.0));
    let area: f64 = rows
        .windows(2)
        .map(|w| 0.5 * (w[0][k].abs() + w[1][k].abs()) * (w[1][0] - w[0][0]))
        .sum();
    let mean = area / rows.last().unwrap()[0];
    let force_line = stdout
        .lines()
        .find(|l| l.starts_with("handle force"))
        .unwrap();
    assert!((number_after(force_line, "mean |F|") - mean).abs() < 1e-4);
    let (_, contacts) = max_of(&column(&header, &rows, "contact_count"));
    assert!(contacts >= 1.0, "the scope touches the wall in the bend");
    assert_eq!(number_after(&stdout, "contacts      up to"), contacts);
    let (t_wall, wall) = max_of(&column(&header, &rows, "max_contact_force"));
    assert!((number_after(&stdout, "wall force    largest") - wall).abs() < 1e-4);
    assert!((number_after(&stdout, &format!("largest {wall:.4} N at t =")) - t_wall).abs() < 1e-6);
    check_plot(
        &decode_png(&png),
        &[
            ("handle-force curve", [0, 114, 178], 1000),
            ("tip arc-length curve", [0, 158, 115], 600),
            ("scope at the end", [63, 0, 125], 1000),
            ("wall-force vectors", [213, 40, 0], 100),
        ],
    );
}

#[test]
fn no_plot_writes_no_picture_and_a_png_out_is_refused() {
    let text =
        ves_physics::scenario::FIG12_SCENARIO_TOML.replace("duration = 60.0", "duration = 0.1");
    let (stdout, _, rows, png) = run_scenario(&text, "noplot", &["--no-plot"]);
    assert_eq!(rows.len(), 2);
    assert!(!png.exists(), "{} written with --no-plot", png.display());
    assert!(!stdout.contains("plot "), "{stdout}");
    let out = ves()
        .args(["run", "--out"])
        .arg(tmp("results.png"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--no-plot"));
}

#[test]
fn bad_scenario_is_rejected_with_the_field_named() {
    let text =
        ves_physics::scenario::FIG12_SCENARIO_TOML.replace("mu_kinetic = 0.2", "mu_kinetic = 0.9");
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

#[test]
fn scenario_list_names_the_cases_and_an_unknown_case_is_refused_with_them() {
    let out = ves().args(["scenario", "list"]).output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for name in ["adult", "adult_novice", "fig12"] {
        assert!(text.lines().any(|l| l.starts_with(name)), "{text}");
        let shown = ves().args(["scenario", "show", name]).output().unwrap();
        assert!(shown.status.success(), "show {name}");
        ves_physics::Scenario::from_toml_str(&String::from_utf8(shown.stdout).unwrap()).unwrap();
    }
    let out = ves()
        .args(["run", "--case", "adult_expert", "--out"])
        .arg(tmp("nocase.csv"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("adult_expert") && err.contains("adult_novice"),
        "{err}"
    );
}

/// The default output carries what the monitor replays: node positions, per-node contact
/// force vectors with stick/slip, and the scenario beside the CSV (colon geometry).
#[test]
fn run_writes_node_positions_contact_vectors_and_the_scenario_beside_the_csv() {
    // Tip started at the bend: wall contact within the first second.
    let text = ves_physics::scenario::FIG12_SCENARIO_TOML
        .replace("duration = 60.0", "duration = 3.0")
        .replace("initial_depth = 0.02", "initial_depth = 0.16");
    assert!(text.contains("duration = 3.0") && text.contains("initial_depth = 0.16"));
    let scen = tmp("vectors.toml");
    std::fs::write(&scen, &text).unwrap();
    let csv = tmp("vectors.csv");
    let out = ves()
        .arg("run")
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
    let sidecar = tmp("vectors.scenario.toml");
    assert!(String::from_utf8_lossy(&out.stdout).contains("vectors.scenario.toml"));
    let back =
        ves_physics::Scenario::from_toml_str(&std::fs::read_to_string(&sidecar).unwrap()).unwrap();
    assert_eq!(back, ves_physics::Scenario::from_toml_str(&text).unwrap());

    let data = std::fs::read_to_string(&csv).unwrap();
    let mut lines = data.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let n_nodes = 6;
    let (mut stick, mut slip) = (0, 0);
    for r in &rows {
        // The tip node is the tip position of the `tip` group.
        for (a, c) in ["x", "y", "z"].iter().enumerate() {
            assert_eq!(
                r[col(&format!("node_5_{c}"))],
                r[col(["tip_x", "tip_y", "tip_z"][a])]
            );
        }
        for i in 0..n_nodes {
            let f: Vec<f64> = ["fx", "fy", "fz"]
                .iter()
                .map(|c| r[col(&format!("contact_{i}_{c}"))])
                .collect();
            let norm = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
            // The vector's length is the `contacts` group's magnitude column.
            let mag = r[col(&format!("contact_force_{i}"))];
            assert!(
                (norm - mag).abs() <= 1e-8 * (1.0 + mag),
                "node {i}: {norm} vs {mag}"
            );
            match r[col(&format!("contact_{i}_state"))] as u8 {
                0 => assert!(norm < 1e-6, "free node {i} carries {norm} N"),
                1 => stick += 1,
                2 => slip += 1,
                s => panic!("contact state {s}"),
            }
        }
    }
    assert!(stick + slip > 0, "no contact in the run");
}

/// The run CSV's path with the ves-viewer replay loader.
fn short_run(name: &str) -> std::path::PathBuf {
    let text = ves_physics::scenario::FIG12_SCENARIO_TOML
        .replace("duration = 60.0", "duration = 1.0")
        .replace("initial_depth = 0.02", "initial_depth = 0.16");
    let scen = tmp(&format!("{name}.toml"));
    std::fs::write(&scen, text).unwrap();
    scen
}

fn live_monitor() -> ves_viewer::Server {
    ves_viewer::Server::start(ves_viewer::ServerConfig {
        addr: "127.0.0.1:0".into(),
        allow_remote: false,
        source: ves_viewer::Source::Live,
    })
    .unwrap()
}

/// `ves run --live` streams to a monitor; its summary says how many frames went out.
#[test]
fn run_live_streams_to_a_monitor() {
    let scen = short_run("live");
    let server = live_monitor();
    let out = ves()
        .arg("run")
        .arg(&scen)
        .arg("--out")
        .arg(tmp("live.csv"))
        .args(["--quiet", "--live", &server.local_addr().to_string()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let st = server.stats();
    assert_eq!((st.producers, st.rejected), (1, 0), "{st:?}");
    // Paced to real time: 1 s at up to 60 frames/s.
    assert!((30..=70).contains(&st.frames_in), "{st:?}");
    assert!(
        stdout.contains(&format!("live          {} frames sent", st.frames_in)),
        "{stdout}"
    );
    // No monitor: the run still completes and says so.
    let port = server.local_addr().port();
    server.shutdown();
    let out = ves()
        .arg("run")
        .arg(&scen)
        .arg("--out")
        .arg(tmp("live2.csv"))
        .args([
            "--quiet",
            "--pace",
            "0",
            "--live",
            &format!("127.0.0.1:{port}"),
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("live          no monitor at ws://"));
}

/// `ves view`: serves a run, refuses other interfaces unless asked, rejects bad addresses.
#[test]
fn view_serves_a_run_and_binds_loopback_only() {
    use std::io::{BufRead, Read, Write};
    let scen = short_run("view");
    let csv = tmp("view.csv");
    let st = ves()
        .arg("run")
        .arg(&scen)
        .arg("--out")
        .arg(&csv)
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(st.status.success());
    let out = ves()
        .arg("view")
        .arg(&csv)
        .args(["--addr", "0.0.0.0:0"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("not a loopback address") && err.contains("--allow-remote"),
        "{err}"
    );
    let out = ves().args(["view", "--live", "run.csv"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("invalid listen address"));

    let mut child = ves()
        .arg("view")
        .arg(&csv)
        .args(["--addr", "127.0.0.1:0"])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = std::io::BufReader::new(child.stdout.take().unwrap()).lines();
    let url = loop {
        let l = lines.next().expect("ves view printed its URL").unwrap();
        if let Some(u) = l.strip_prefix("monitor  ") {
            break u.to_owned();
        }
    };
    let hostport = url
        .trim_start_matches("http://")
        .trim_end_matches('/')
        .to_owned();
    let mut s = std::net::TcpStream::connect(&hostport).unwrap();
    write!(s, "GET / HTTP/1.1\r\nHost: {hostport}\r\n\r\n").unwrap();
    let mut body = String::new();
    s.read_to_string(&mut body).unwrap();
    assert!(
        body.starts_with("HTTP/1.1 200 OK") && body.contains("VES monitor"),
        "{body}"
    );
    child.kill().unwrap();
    child.wait().unwrap();
}

/// `ves bridge --live`: the endoscope FMU in the lockstep rig system streams to the monitor
/// through its `live_address` parameter.
#[test]
fn bridge_lockstep_streams_the_endoscope_through_the_fmu() {
    let fmu = ves_endoscope_fmu::package::build_for_tests("cli-live").unwrap();
    let server = live_monitor();
    let out = ves()
        .args([
            "bridge",
            "--virtual-lockstep",
            "--mode",
            "model",
            "--duration",
            "1",
            "--fmu",
        ])
        .arg(&fmu)
        .args(["--live", &server.local_addr().to_string()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let st = server.stats();
    assert_eq!((st.producers, st.rejected), (1, 0), "{st:?}");
    assert!(st.frames_in >= 1, "{st:?}");
}

/// The shipped deformable example (`fmu/endoscope/resources/deformable_bend.toml`, its first
/// 7 s, every step written): the CSV's `colon` group has the colon node positions, the largest tether stretch and
/// the colon's elastic energy; the stretch column is the largest displacement of a tethered
/// node recomputed from the position columns, and the summary's colon line reports its peak
/// and the relayouts.
#[test]
fn deformable_colon_run_writes_the_colon_group_and_reports_the_stretch() {
    let text = every_step(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/fmu/endoscope/resources/deformable_bend.toml"
        ))
        .unwrap(),
    )
    .replace("duration = 10.0", "duration = 7.0");
    assert!(text.contains("duration = 7.0"), "example layout changed");
    let sc = ves_physics::Scenario::from_toml_str(&text).unwrap();
    let sim = ves_physics::Simulation::new(&sc).unwrap();
    let body = sim.colon_body().unwrap();
    let m = body.n_nodes();
    let (stdout, header, rows, _) = run_scenario(&text, "deformable", &["--no-plot"]);
    assert!(stdout.contains(&format!("colon body    {m} nodes; largest tether stretch")));
    assert!(stdout.contains("relayouts"), "{stdout}");
    let x0 = header.iter().position(|h| h == "colon_node_0_x").unwrap();
    assert_eq!(header[x0 + 3 * m], "max_tether_stretch");
    assert_eq!(header[x0 + 3 * m + 1], "colon_elastic_energy");
    let mut peak = 0.0f64;
    for r in &rows {
        let stretch = (0..m)
            .filter(|&i| body.tether_k[i] > 0.0)
            .map(|i| {
                let y = ves_physics::geometry::V3::new(
                    r[x0 + 3 * i],
                    r[x0 + 3 * i + 1],
                    r[x0 + 3 * i + 2],
                );
                (y - body.rest[i]).norm()
            })
            .fold(0.0, f64::max);
        // The CSV has 10 significant digits.
        assert!(
            (stretch - r[x0 + 3 * m]).abs() <= 1e-9,
            "{stretch} vs {}",
            r[x0 + 3 * m]
        );
        peak = peak.max(r[x0 + 3 * m]);
    }
    assert!(
        peak > 1e-3,
        "the mesentery stretches by more than 1 mm: {peak}"
    );
    let reported = number_after(&stdout, "largest tether stretch");
    assert!(
        (reported - 1e3 * peak).abs() <= 0.0051,
        "summary {reported} mm vs CSV peak {peak} m"
    );
}

#[test]
fn colon_output_group_needs_a_deformable_colon() {
    let text = ves_physics::scenario::FIG12_SCENARIO_TOML
        .replace("fields = [\"handle\",", "fields = [\"colon\", \"handle\",");
    assert!(text.contains("\"colon\", \"handle\""));
    let scen = tmp("rigid_colon_group.toml");
    std::fs::write(&scen, text).unwrap();
    let csv = tmp("rigid_colon_group.csv");
    for out in [
        ves().args(["scenario", "check"]).arg(&scen).output(),
        ves().arg("run").arg(&scen).arg("--out").arg(&csv).output(),
    ] {
        let out = out.unwrap();
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("output.fields") && err.contains("[colon.body]"),
            "{err}"
        );
    }
}
