//! Bad scenarios are rejected with an error naming the field, the value and the allowed
//! range (one test per class of error).

use ves_physics::scenario::FIG12_SCENARIO_TOML;
use ves_physics::{Scenario, ScenarioError};

/// The default scenario with one `key = value` line of a `[table]` replaced.
fn with(table: &str, key: &str, value: &str) -> String {
    let mut out = String::new();
    let mut current = String::new();
    let mut replaced = false;
    for line in FIG12_SCENARIO_TOML.lines() {
        let t = line.trim_start();
        if t.starts_with('[') {
            current = t.trim_matches(|c| c == '[' || c == ']').to_string();
        }
        let is_key = t.split('=').next().map(str::trim) == Some(key);
        if current == table && is_key && !replaced {
            out.push_str(&format!("{key} = {value}\n"));
            replaced = true;
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    assert!(replaced, "no {key} in [{table}]");
    out
}

fn invalid(text: &str) -> (String, String, String) {
    match Scenario::from_toml_str(text) {
        Err(ScenarioError::Invalid {
            field,
            value,
            allowed,
        }) => (field, value, allowed),
        other => panic!("expected an Invalid error, got {other:?}"),
    }
}

#[test]
fn default_scenario_is_valid() {
    Scenario::from_toml_str(FIG12_SCENARIO_TOML).unwrap();
}

#[test]
fn non_positive_radius_is_rejected() {
    let (f, v, a) = invalid(&with("scope", "radius", "0.0"));
    assert_eq!(f, "scope.radius");
    assert_eq!(v, "0");
    assert!(a.contains("> 0"));
    let (f, v, _) = invalid(&with("scope", "radius", "-0.006"));
    assert_eq!((f.as_str(), v.as_str()), ("scope.radius", "-0.006"));
}

#[test]
fn non_positive_stiffness_is_rejected() {
    let (f, _, a) = invalid(&with("scope", "bending_stiffness", "-1.0"));
    assert_eq!(f, "scope.bending_stiffness");
    assert!(a.contains("> 0"));
    let (f, _, _) = invalid(&with("contact", "wall_stiffness", "0.0"));
    assert_eq!(f, "contact.wall_stiffness");
}

#[test]
fn non_positive_length_is_rejected() {
    let (f, v, _) = invalid(&with("scope", "length", "0.0"));
    assert_eq!((f.as_str(), v.as_str()), ("scope.length", "0"));
}

#[test]
fn negative_friction_is_rejected() {
    let (f, v, a) = invalid(&with("contact", "mu_static", "-0.1"));
    assert_eq!((f.as_str(), v.as_str()), ("contact.mu_static", "-0.1"));
    assert!(a.contains(">= 0"));
}

#[test]
fn kinetic_above_static_friction_is_rejected() {
    let (f, v, a) = invalid(&with("contact", "mu_kinetic", "0.5"));
    assert_eq!((f.as_str(), v.as_str()), ("contact.mu_kinetic", "0.5"));
    assert!(a.contains("mu_static"), "{a}");
}

#[test]
fn nan_is_rejected() {
    let (f, v, _) = invalid(&with("scope", "torsional_stiffness", "nan"));
    assert_eq!(
        (f.as_str(), v.as_str()),
        ("scope.torsional_stiffness", "NaN")
    );
    let (f, _, a) = invalid(&with(
        "drive",
        "thrust",
        r#"{ kind = "constant", value = inf }"#,
    ));
    assert_eq!(f, "drive.thrust.value");
    assert!(a.contains("finite"));
}

#[test]
fn centreline_with_fewer_than_two_distinct_points_is_rejected() {
    let (f, _, a) = invalid(&with(
        "colon",
        "centreline",
        r#"{ kind = "polyline", points = [[0.0, 0.0, 0.0]] }"#,
    ));
    assert_eq!(f, "colon.centreline.points");
    assert!(a.contains("at least 2 distinct points"));
}

#[test]
fn duplicate_consecutive_centreline_points_are_rejected() {
    let (f, _, a) = invalid(&with(
        "colon",
        "centreline",
        r#"{ kind = "spline", points = [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.1, 0.0, 0.0], [0.2, 0.1, 0.0]] }"#,
    ));
    assert_eq!(f, "colon.centreline.points[2]");
    assert!(a.contains("duplicate"));
}

#[test]
fn scope_radius_not_below_lumen_radius_is_rejected() {
    let (f, v, a) = invalid(&with("scope", "radius", "0.03"));
    assert!(f.starts_with("colon.radius.value"), "{f}");
    assert!(a.contains("> scope.radius (0.03)"), "{a}");
    let _ = v;
}

#[test]
fn non_positive_step_is_rejected() {
    let (f, v, _) = invalid(&with("", "internal_step", "0.0"));
    assert_eq!((f.as_str(), v.as_str()), ("internal_step", "0"));
    let (f, _, _) = invalid(&with("", "internal_step", "-0.001"));
    assert_eq!(f, "internal_step");
}

#[test]
fn unknown_fields_are_denied() {
    let text = with("scope", "radius", "0.006\nradius_mm = 6.0");
    match Scenario::from_toml_str(&text) {
        Err(ScenarioError::Parse(msg)) => assert!(msg.contains("radius_mm"), "{msg}"),
        other => panic!("expected a parse error, got {other:?}"),
    }
    let text = format!("{FIG12_SCENARIO_TOML}\n[colonoscope]\nx = 1\n");
    assert!(matches!(
        Scenario::from_toml_str(&text),
        Err(ScenarioError::Parse(_))
    ));
}

#[test]
fn bad_hand_and_cap_laws_are_rejected() {
    let (f, v, _) = invalid(&with("drive", "hand_damping", "-1.0"));
    assert_eq!((f.as_str(), v.as_str()), ("drive.hand_damping", "-1"));
    let (f, _, _) = invalid(&with("contact", "cap_stiffness", "0.0"));
    assert_eq!(f, "contact.cap_stiffness");
    let (f, _, _) = invalid(&with("contact", "cap_damping", "-5.0"));
    assert_eq!(f, "contact.cap_damping");
}

#[test]
fn fields_of_earlier_versions_name_what_replaced_them() {
    let text = FIG12_SCENARIO_TOML.replace("[scope]\n", "[scope]\nthrust_damping = 100.0\n");
    let (f, v, a) = invalid(&text);
    assert_eq!((f.as_str(), v.as_str()), ("scope.thrust_damping", "100.0"));
    assert!(a.contains("drive.hand_damping"), "{a}");
}
