mod common;

use common::*;
use ves_modeldescription::*;

#[test]
fn write_read_write_is_identity() {
    let md = ModelDescription::from_table(&meta(), &table()).unwrap();
    let xml = md.to_xml_string().unwrap();
    let back = ModelDescription::from_xml_str(&xml).unwrap();
    assert_eq!(back, md);
    assert_eq!(back.to_xml_string().unwrap(), xml);
    // Building twice gives the identical string.
    let again = ModelDescription::from_table(&meta(), &table()).unwrap();
    assert_eq!(again.to_xml_string().unwrap(), xml);
}

#[test]
fn xml_header_and_layout() {
    let md = ModelDescription::from_table(&meta(), &table()).unwrap();
    let xml = md.to_xml_string().unwrap();
    assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription"));
    assert!(xml.ends_with("</fmiModelDescription>\n"));
    assert!(
        xml.contains("\n  <ModelVariables>\n    <ScalarVariable "),
        "pretty-printed:\n{xml}"
    );
}

#[test]
fn escaped_strings_round_trip() {
    let vars = table();
    let md = ModelDescription::from_table(&meta(), &vars).unwrap();
    let xml = md.to_xml_string().unwrap();
    assert!(xml.contains(
        "description=\"Insertion depth &lt;x&gt; &amp; &quot;depth&quot;&#10;second line\""
    ));
    let back = ModelDescription::from_xml_str(&xml).unwrap();
    let x = &back.model_variables[index_of(&vars, "insertion_depth") as usize - 1];
    assert_eq!(
        x.description.as_deref(),
        Some("Insertion depth <x> & \"depth\"\nsecond line")
    );
}

#[test]
fn floats_round_trip_exactly() {
    let values = [
        0.0,
        -0.0,
        1.0,
        -3.0,
        0.1,
        0.01,
        1e-3,
        2.5e-7,
        123456.75,
        999999.9999999999,
        1e6,
        1.7976931348623157e308,
        5e-324,
        std::f64::consts::PI,
        1.0 / 3.0,
    ];
    let mut m = meta();
    let vars: Vec<VarSpec> = values
        .iter()
        .enumerate()
        .map(|(i, &s)| {
            var(
                &format!("p[{}]", i + 1),
                100 + i as u32,
                Causality::Parameter,
                Variability::Fixed,
                None,
                real(Some(s), None),
            )
        })
        .collect();
    m.default_experiment = Some(DefaultExperiment {
        start_time: Some(-0.0),
        stop_time: Some(1e300),
        tolerance: Some(1e-12),
        step_size: None,
    });
    let md = ModelDescription::from_table(&m, &vars).unwrap();
    let xml = md.to_xml_string().unwrap();
    let back = ModelDescription::from_xml_str(&xml).unwrap();
    for (i, &s) in values.iter().enumerate() {
        let ScalarType::Real(r) = &back.model_variables[i].ty else {
            panic!()
        };
        assert_eq!(r.start.unwrap().to_bits(), s.to_bits(), "value {s:e}");
    }
    assert_eq!(back, md);
    assert!(xml.contains("start=\"1e-3\""));
    assert!(xml.contains("start=\"0.1\""));
    assert!(xml.contains("start=\"123456.75\""));
    assert!(xml.contains("tolerance=\"1e-12\""));
}

#[test]
fn float_formatting_rule() {
    assert_eq!(format_f64(0.0).unwrap(), "0");
    assert_eq!(format_f64(-0.0).unwrap(), "-0");
    assert_eq!(format_f64(1.0).unwrap(), "1");
    assert_eq!(format_f64(0.001).unwrap(), "1e-3");
    assert_eq!(format_f64(0.01).unwrap(), "0.01");
    assert_eq!(format_f64(-2.5).unwrap(), "-2.5");
    assert_eq!(format_f64(1e6).unwrap(), "1e6");
    assert_eq!(format_f64(1.5e-7).unwrap(), "1.5e-7");
    assert!(format_f64(f64::NAN).is_none());
    assert!(format_f64(f64::INFINITY).is_none());
    assert!(format_f64(f64::NEG_INFINITY).is_none());
}

#[test]
fn non_finite_values_are_errors() {
    let mut vars = table();
    if let VarType::Real { start, .. } = &mut vars[1].ty {
        *start = Some(f64::NAN);
    }
    let err = ModelDescription::from_table(&meta(), &vars).unwrap_err();
    assert!(matches!(err, Error::NonFinite { .. }), "{err}");
    assert!(err.to_string().contains("motor_force"), "{err}");

    // The writer itself refuses too (a hand-built description).
    let mut md = ModelDescription::from_table(&meta(), &table()).unwrap();
    md.default_experiment = Some(DefaultExperiment {
        stop_time: Some(f64::INFINITY),
        ..DefaultExperiment::default()
    });
    assert!(matches!(md.to_xml_string(), Err(Error::NonFinite { .. })));
}

#[test]
fn reader_accepts_third_party_xml() {
    // Defaults, a VendorAnnotations block, numeric booleans.
    let xml = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{x}">
  <CoSimulation modelIdentifier="m" canHandleVariableCommunicationStepSize="1"/>
  <VendorAnnotations><Tool name="t"><foo/></Tool></VendorAnnotations>
  <ModelVariables>
    <ScalarVariable name="y" valueReference="1" causality="output">
      <Real/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="1" dependencies=""/></Outputs>
  </ModelStructure>
</fmiModelDescription>"#;
    let md = ModelDescription::from_xml_str(xml).unwrap();
    assert_eq!(md.variable_naming_convention, NamingConvention::Flat);
    let cs = md.co_simulation.as_ref().unwrap();
    assert!(cs.can_handle_variable_communication_step_size);
    assert!(!cs.can_get_and_set_fmu_state);
    assert_eq!(md.model_variables[0].variability, Variability::Continuous);
    assert_eq!(md.model_structure.outputs[0].dependencies, Some(vec![]));
    assert!(md.model_structure.derivatives.is_empty());
    assert!(md.model_exchange.is_none());

    let v1 = xml.replace("fmiVersion=\"2.0\"", "fmiVersion=\"1.0\"");
    assert!(matches!(
        ModelDescription::from_xml_str(&v1),
        Err(Error::UnsupportedFmiVersion(_))
    ));
}
