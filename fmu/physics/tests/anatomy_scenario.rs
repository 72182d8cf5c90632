//! Scenarios with a patient centreline (`kind = "anatomy"`) and named colon segments.

use std::path::Path;

use ves_physics::anatomy::Problem;
use ves_physics::colon::Tube;
use ves_physics::colon_body::ColonBody;
use ves_physics::scenario::{CentrelineSpec, RadiusSpec, FIG12_SCENARIO_TOML};
use ves_physics::{Scenario, ScenarioError, Simulation};

/// Reads files relative to tests/data.
fn read(name: &str) -> Result<Vec<u8>, String> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name);
    std::fs::read(&p).map_err(|e| format!("{}: {e}", p.display()))
}

/// The default scenario with its colon replaced by `colon` (the body of a `[colon]` table).
fn with_colon(colon: &str) -> String {
    let start = FIG12_SCENARIO_TOML.find("[colon]").unwrap();
    let end = FIG12_SCENARIO_TOML.find("[contact]").unwrap();
    format!(
        "{}[colon]\n{colon}\n{}",
        &FIG12_SCENARIO_TOML[..start],
        &FIG12_SCENARIO_TOML[end..]
    )
}

const ANATOMY: &str = r#"centreline = { kind = "anatomy", file = "small_colon.csv", units = "mm", spacing = 0.01, smoothing = 0.005 }"#;

#[test]
fn anatomy_scenario_resolves_to_a_self_contained_one_and_runs() {
    let mut sc = Scenario::from_toml_str(&with_colon(ANATOMY)).unwrap();
    assert_eq!(sc.unresolved_file(), Some("small_colon.csv"));
    assert_eq!(sc.colon.radius, RadiusSpec::Anatomy);
    sc.resolve_files(&read).unwrap();
    assert_eq!(sc.unresolved_file(), None);
    let CentrelineSpec::Spline { points } = &sc.colon.centreline else {
        panic!("{:?}", sc.colon.centreline)
    };
    let RadiusSpec::Table { s, value } = &sc.colon.radius else {
        panic!("{:?}", sc.colon.radius)
    };
    // The file: 0.5 m along x with an S-bend, radius 18 -> 24 mm, resampled at 10 mm.
    assert_eq!(points.len(), s.len());
    assert!(points.len() > 50 && points.len() < 60, "{}", points.len());
    assert!((value[0] - 0.018).abs() < 1e-4 && (value[value.len() - 1] - 0.024).abs() < 1e-4);
    assert_eq!(points[0], [0.0, 0.0, 0.0]);
    // The sidecar form is self-contained: it reads back equal, without the file.
    let back = Scenario::from_toml_str(&sc.to_toml_string()).unwrap();
    assert_eq!(back, sc);
    assert_eq!(back.unresolved_file(), None);
    // A few steps: the scope advances into the imported colon.
    let mut sim = Simulation::new(&sc).unwrap();
    let mut depth = Vec::new();
    for _ in 0..20 {
        let out = sim.step_scripted(sc.internal_step).unwrap();
        assert!(out.insertion_depth.is_finite());
        depth.push(out.insertion_depth);
    }
    assert!(depth[19] > depth[0], "{depth:?}");
}

#[test]
fn an_unresolved_anatomy_file_is_an_error_of_simulation_new() {
    let sc = Scenario::from_toml_str(&with_colon(ANATOMY)).unwrap();
    match Simulation::new(&sc) {
        Err(ScenarioError::Invalid { field, value, .. }) => {
            assert_eq!(field, "colon.centreline");
            assert!(value.contains("small_colon.csv"), "{value}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_file_that_cannot_be_read_or_used_names_itself() {
    let text = with_colon(&ANATOMY.replace("small_colon.csv", "missing.csv"));
    let mut sc = Scenario::from_toml_str(&text).unwrap();
    match sc.resolve_files(&read) {
        Err(ScenarioError::Anatomy(e)) => {
            assert_eq!(e.file, "missing.csv");
            assert!(matches!(e.problem, Problem::Read(_)), "{e}");
        }
        other => panic!("{other:?}"),
    }
    // Units missing for a CSV.
    let text = with_colon(&ANATOMY.replace(r#"units = "mm", "#, ""));
    let mut sc = Scenario::from_toml_str(&text).unwrap();
    let e = sc.resolve_files(&read).unwrap_err();
    assert!(
        matches!(&e, ScenarioError::Anatomy(a) if matches!(a.problem, Problem::Units(_))),
        "{e}"
    );
    // The radius `anatomy` needs an anatomy centreline.
    let text = with_colon(r#"centreline = { kind = "straight", length = 0.5 }"#);
    match Scenario::from_toml_str(&text) {
        Err(ScenarioError::Invalid { field, .. }) => assert_eq!(field, "colon.radius"),
        other => panic!("{other:?}"),
    }
    // An unknown extension.
    let text = with_colon(&ANATOMY.replace("small_colon.csv", "colon.stl"));
    match Scenario::from_toml_str(&text) {
        Err(ScenarioError::Invalid { field, .. }) => assert_eq!(field, "colon.centreline.file"),
        other => panic!("{other:?}"),
    }
}

const SEGMENTS: &str = r#"
[[colon.segments]]
name = "rectum"
s_from = 0.0
s_to = 0.1
[[colon.segments]]
name = "sigmoid"
s_from = 0.1
s_to = 0.4
"#;

fn body(anchors: &str) -> String {
    format!(
        "[colon.body]\nelements = 40\naxial_stiffness = 100.0\nbending_stiffness = 1e-3\n\
         drag = 10.0\n{anchors}"
    )
}

fn segmented(anchors: &str, segments: &str) -> String {
    with_colon(&format!(
        "centreline = {{ kind = \"straight\", length = 0.6 }}\nradius = {{ kind = \"constant\", \
         value = 0.02 }}\n{}\n{segments}",
        body(anchors)
    ))
}

fn invalid_field(text: &str) -> (String, String, String) {
    match Scenario::from_toml_str(text) {
        Err(ScenarioError::Invalid {
            field,
            value,
            allowed,
        }) => (field, value, allowed),
        other => panic!("{other:?}"),
    }
}

#[test]
fn anchors_and_tethers_by_segment_equal_those_by_range() {
    let by_name = segmented(
        "anchors = [{ segment = \"rectum\" }]\ntethers = [{ segment = \"sigmoid\", \
         stiffness_per_length = 50.0, damping_per_length = 1.0 }]",
        SEGMENTS,
    );
    let by_range = segmented(
        "anchors = [{ s_from = 0.0, s_to = 0.1 }]\ntethers = [{ s_from = 0.1, s_to = 0.4, \
         stiffness_per_length = 50.0, damping_per_length = 1.0 }]",
        SEGMENTS,
    );
    let build = |t: &str| {
        let sc = Scenario::from_toml_str(t).unwrap();
        let tube = Tube::new(&sc.colon, sc.scope.radius, 0.5);
        ColonBody::new(sc.colon.body.as_ref().unwrap(), &sc.colon.segments, &tube)
    };
    let (a, b) = (build(&by_name), build(&by_range));
    assert_eq!(a.fixed, b.fixed);
    assert_eq!(a.tether_k, b.tether_k);
    // 40 elements of 15 mm: nodes 0..=6 lie in [0, 0.1] m, nodes 7..=26 in [0.1, 0.4] m.
    assert_eq!(a.fixed.iter().filter(|f| **f).count(), 7);
    assert_eq!(a.tether_k.iter().filter(|k| **k > 0.0).count(), 20);
    // The segments survive a round trip through TOML.
    let sc = Scenario::from_toml_str(&by_name).unwrap();
    assert_eq!(Scenario::from_toml_str(&sc.to_toml_string()).unwrap(), sc);
}

#[test]
fn an_unknown_segment_lists_the_known_names() {
    let (f, v, a) = invalid_field(&segmented(
        "anchors = [{ node = 0 }, { segment = \"transverse\" }]",
        SEGMENTS,
    ));
    assert_eq!(f, "colon.body.anchors[1].segment");
    assert_eq!(v, "\"transverse\"");
    assert!(a.contains("\"rectum\"") && a.contains("\"sigmoid\""), "{a}");
    // A segment together with a range is ambiguous.
    let (f, _, a) = invalid_field(&segmented(
        "anchors = [{ node = 0 }, { segment = \"rectum\", s_from = 0.0, s_to = 0.1 }]",
        SEGMENTS,
    ));
    assert_eq!(f, "colon.body.anchors[1]");
    assert!(a.contains("`segment`"), "{a}");
}

#[test]
fn bad_segments_are_rejected() {
    let dup = SEGMENTS.replace("\"sigmoid\"", "\"rectum\"");
    let (f, _, a) = invalid_field(&segmented("anchors = [{ node = 0 }]", &dup));
    assert_eq!(f, "colon.segments[1].name");
    assert!(a.contains("colon.segments[0]"), "{a}");
    let reversed = SEGMENTS.replace("s_to = 0.4", "s_to = 0.05");
    let (f, v, _) = invalid_field(&segmented("anchors = [{ node = 0 }]", &reversed));
    assert_eq!((f.as_str(), v.as_str()), ("colon.segments[1].s_to", "0.05"));
    let beyond = SEGMENTS.replace("s_to = 0.4", "s_to = 0.7");
    let (f, _, a) = invalid_field(&segmented("anchors = [{ node = 0 }]", &beyond));
    assert_eq!(f, "colon.segments[1].s_to");
    assert!(a.contains("0.6000"), "{a}");
    let negative = SEGMENTS.replace("s_from = 0.0", "s_from = -0.1");
    let (f, _, _) = invalid_field(&segmented("anchors = [{ node = 0 }]", &negative));
    assert_eq!(f, "colon.segments[0].s_from");
}
