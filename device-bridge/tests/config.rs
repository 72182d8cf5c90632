//! Rig configuration: defaults valid, example file parses, bad values named with range.

use ves_device_bridge::config::RigConfig;
use ves_device_bridge::script::HandScript;
use ves_device_bridge::BridgeError;

#[test]
fn default_is_valid_and_round_trips_through_toml() {
    let c = RigConfig::default();
    c.validate().unwrap();
    let s = c.to_toml_string();
    assert_eq!(RigConfig::from_toml_str(&s).unwrap(), c);
    assert_eq!(
        RigConfig::from_toml_str("").unwrap(),
        c,
        "empty file = all defaults"
    );
}

#[test]
fn example_rig_toml_parses_and_equals_defaults() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("rig.toml");
    let c = RigConfig::from_toml_file(&path).unwrap();
    assert_eq!(c, RigConfig::default(), "rig.toml documents the defaults");
}

fn range_field(r: Result<RigConfig, BridgeError>) -> (String, String, String) {
    match r {
        Err(BridgeError::ConfigRange {
            field,
            value,
            allowed,
        }) => (field, value, allowed),
        other => panic!("expected a range error, got {other:?}"),
    }
}

#[test]
fn scope_diameter_ranges() {
    for ok in [0.008, 0.012, 0.024, 0.002, 0.0025, 0.003] {
        RigConfig::from_toml_str(&format!("[scope]\ndiameter_m = {ok}\n")).unwrap();
    }
    for bad in [0.005, 0.0019, 0.025, 0.0, -0.01, 0.0035] {
        let (f, v, a) = range_field(RigConfig::from_toml_str(&format!(
            "[scope]\ndiameter_m = {bad}\n"
        )));
        assert_eq!(f, "scope.diameter_m");
        assert_eq!(v.parse::<f64>().unwrap(), bad);
        assert!(a.contains("endoscope") && a.contains("catheter"), "{a}");
    }
    let e = RigConfig::from_toml_str("[scope]\ndiameter_m = 0.005\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("scope.diameter_m") && e.contains("0.005") && e.contains("0.008 ..= 0.024"),
        "{e}"
    );
}

#[test]
fn bad_values_name_field_value_and_range() {
    let cases = [
        ("[rollers]\nkinetic_friction_coeff = 1.2\n", "rollers.kinetic_friction_coeff"),
        ("[rollers]\npreload_n = -1.0\n", "rollers.preload_n"),
        ("[motors.rotary]\nresistance_ohm = 0.0\n", "motors.rotary.resistance_ohm"),
        ("[encoders]\ninsertion_counts_per_rev = 3\n", "encoders.insertion_counts_per_rev"),
        ("[servo]\nvelocity_filter_hz = 900.0\n", "servo.velocity_filter_hz"),
        ("[safety]\nrig_frame_timeout_s = 1.0\n", "safety.rig_frame_timeout_s"),
        ("[plant]\nmax_step_s = nan\n", "plant.max_step_s"),
        (
            "[force_sensor]\ncalibration = [[0,0,0,0,0,0],[0,0,0,0,0,0],[0,0,0,0,0,0],[0,0,0,0,0,0],[0,0,0,0,0,0],[0,0,0,0,0,0]]\n",
            "force_sensor.calibration",
        ),
    ];
    for (toml, field) in cases {
        let (f, v, a) = range_field(RigConfig::from_toml_str(toml));
        assert_eq!(f, field, "{toml}");
        assert!(!v.is_empty() && !a.is_empty());
    }
}

#[test]
fn unknown_fields_are_errors() {
    for t in [
        "[scope]\ndiameter = 0.01\n",
        "[nonsense]\n",
        "[motors.linear]\ngear = 3\n",
    ] {
        match RigConfig::from_toml_str(t) {
            Err(BridgeError::ConfigParse(m)) => assert!(m.contains("unknown"), "{m}"),
            other => panic!("{t}: {other:?}"),
        }
    }
}

#[test]
fn hand_scripts_parse_and_evaluate() {
    let s = HandScript::from_toml_str(
        r#"
mode = "position"
[insertion]
kind = "table"
points = [[0.0, 0.0], [1.0, 0.05], [2.0, 0.05]]
[roll]
kind = "sine"
amplitude = 0.2
frequency_hz = 0.5
"#,
    )
    .unwrap();
    match s.input_at(0.5) {
        ves_device_bridge::HandInput::Position { depth_m, v_m_s, .. } => {
            assert!((depth_m - 0.025).abs() < 1e-12 && (v_m_s - 0.05).abs() < 1e-12);
        }
        other => panic!("{other:?}"),
    }
    let f = HandScript::from_toml_str("mode = \"force\"\n[insertion]\nkind = \"ramp\"\nstart = 0.0\nrate_per_s = 2.0\nt_end_s = 1.0\n").unwrap();
    assert_eq!(
        f.input_at(3.0),
        ves_device_bridge::HandInput::Force {
            force_n: 2.0,
            torque_nm: 0.0
        }
    );
    let e = HandScript::from_toml_str(
        "[insertion]\nkind = \"table\"\npoints = [[1.0, 0.0], [0.5, 1.0]]\n",
    )
    .unwrap_err();
    assert!(e.to_string().contains("insertion.points[1][0]"), "{e}");
    assert!(HandScript::from_toml_str(
        "[insertion]\nkind = \"constant\"\nvalue = 1.0\nextra = 2\n"
    )
    .is_err());
}
