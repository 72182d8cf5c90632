//! `VesRigSystem.ssp`'s system structure against the three FMUs' real model descriptions: the
//! connection table resolves, and a missing or mis-declared variable is an error that names the
//! FMU and the variable. (The archive itself is run by fmpy in `tests/python/test_ssp.py`.)

use ves_device_bridge::ssp::{
    connections, system_structure_xml, Causality, Descriptions, ModelDescription, ScalarType,
    RECORDED_OUTPUTS,
};

fn descriptions() -> Descriptions {
    let md = |xml: String| ModelDescription::from_xml_str(&xml).expect("parse");
    let mut d = Descriptions::new();
    d.insert(
        "Endoscope",
        md(ves_endoscope_fmu::vars::model_description_xml()),
    );
    d.insert("Rig", md(ves_rig_fmu::vars::model_description_xml()));
    d.insert(
        "Controller",
        md(ves_controller_fmu::vars::model_description_xml()),
    );
    d
}

#[test]
fn ssd_wires_every_connection_of_the_table() {
    let xml = system_structure_xml(&descriptions()).expect("system structure");
    for (se, sv, ee, ev) in connections() {
        let c = format!(
            r#"<ssd:Connection startElement="{se}" startConnector="{sv}" endElement="{ee}" endConnector="{ev}"/>"#
        );
        assert!(xml.contains(&c), "missing {c}");
    }
    for (el, var) in RECORDED_OUTPUTS {
        assert!(
            xml.contains(&format!(r#"<ssd:Connector name="{var}" kind="output">"#)),
            "{el}.{var} not declared"
        );
    }
    assert!(xml.contains(r#"<ssv:Parameter name="mode">"#));
    // Deterministic.
    assert_eq!(xml, system_structure_xml(&descriptions()).unwrap());
}

#[test]
fn a_missing_variable_is_named() {
    let mut d = descriptions();
    d.get_mut("Controller")
        .unwrap()
        .model_variables
        .retain(|v| v.name != "model_depth");
    let e = system_structure_xml(&d).unwrap_err().to_string();
    assert!(
        e.contains("VesController.fmu has no variable `model_depth`"),
        "{e}"
    );

    let mut d = descriptions();
    d.get_mut("Rig")
        .unwrap()
        .model_variables
        .retain(|v| v.name != "scope_depth");
    let e = system_structure_xml(&d).unwrap_err().to_string();
    assert!(
        e.contains("VesRig.fmu has no variable `scope_depth`"),
        "{e}"
    );
}

#[test]
fn a_wrong_causality_is_named() {
    let mut d = descriptions();
    for v in &mut d.get_mut("Endoscope").unwrap().model_variables {
        if v.name == "thrust_force" {
            v.causality = Causality::Parameter;
        }
    }
    let e = system_structure_xml(&d).unwrap_err().to_string();
    assert!(
        e.contains("VesEndoscope.fmu variable `thrust_force`") && e.contains("Input"),
        "{e}"
    );
}

/// fmpy 0.3.32 applies no parameter bindings: a binding that differs from the FMU's start value
/// would make importers that ignore it run a different system, so it is refused.
#[test]
fn a_binding_that_differs_from_the_default_is_refused() {
    let mut d = descriptions();
    for v in &mut d.get_mut("Endoscope").unwrap().model_variables {
        if v.name == "drive_mode" {
            if let ScalarType::Integer(i) = &mut v.ty {
                i.start = Some(1);
            }
        }
    }
    let e = system_structure_xml(&d).unwrap_err().to_string();
    assert!(
        e.contains("Endoscope.drive_mode") && e.contains("differs from the FMU's start value"),
        "{e}"
    );
}
