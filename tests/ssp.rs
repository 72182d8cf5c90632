//! `VesRigSystem.ssp`'s system structure against the three FMUs' real model descriptions: the
//! connection table resolves, and a missing or mis-declared variable is an error that names the
//! FMU and the variable; the controller slot's checks and the variant with an external
//! controller. (The archives are run by fmpy and ecospy in `tests/python/test_ssp.py`,
//! `test_importers.py` and `test_controller.py`.)

use ves_device_bridge::ssp::{
    check_controller, connections, slot_table_markdown, system_structure_xml,
    system_structure_xml_for, Causality, ControllerChoice, Descriptions, ModelDescription,
    ScalarType, CONTROLLER_SLOT, RECORDED_OUTPUTS, SLOT_ANNOTATION_TYPE,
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
        e.contains("controller FMU VesController.fmu")
            && e.contains("missing variable `model_depth`"),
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

/// The controller slot is checked on its own: a controller lacking a slot variable is
/// refused naming it; one with a wrong causality or type names variable, expected and found;
/// every problem is listed at once.
#[test]
fn a_controller_that_does_not_fit_the_slot_is_refused_naming_the_variable() {
    let ctl = || descriptions().remove("Controller").unwrap();
    assert!(check_controller(&ctl(), "VesController.fmu").is_ok());

    let mut md = ctl();
    md.model_variables.retain(|v| v.name != "motor_voltage[2]");
    let e = check_controller(&md, "my.fmu").unwrap_err().to_string();
    assert!(e.contains("controller FMU my.fmu"), "{e}");
    assert!(e.contains("missing variable `motor_voltage[2]`"), "{e}");

    let mut md = ctl();
    for v in &mut md.model_variables {
        if v.name == "model_depth" {
            v.causality = Causality::Parameter;
        }
        if v.name == "enabled" {
            v.ty = ScalarType::Real(Default::default());
        }
    }
    md.model_variables.retain(|v| v.name != "force_raw[4]");
    let e = check_controller(&md, "my.fmu").unwrap_err().to_string();
    assert!(
        e.contains("variable `model_depth`: causality expected input, found parameter"),
        "{e}"
    );
    assert!(
        e.contains("variable `enabled`: type expected Boolean, found Real"),
        "{e}"
    );
    assert!(e.contains("missing variable `force_raw[4]`"), "{e}");

    // An optional slot output may be absent; present, it must fit.
    let mut md = ctl();
    md.model_variables.retain(|v| v.name != "fault");
    assert!(check_controller(&md, "my.fmu").is_ok());

    let mut md = ctl();
    md.co_simulation = None;
    let e = check_controller(&md, "me.fmu").unwrap_err().to_string();
    assert!(e.contains("co-simulation"), "{e}");
}

/// The variant with an external controller: its own name and source, no VesController
/// parameter bindings, the slot documented in the SSD, the optional outputs recorded only
/// when present; a misfit is refused before anything is written.
#[test]
fn the_external_controller_variant_puts_the_fmu_in_the_slot() {
    let ctl = ControllerChoice::External {
        model_identifier: "MyCtl".into(),
    };
    assert_eq!(ctl.file_name(), "VesRigSystem_MyCtl.ssp");
    let mut d = descriptions();
    d.get_mut("Controller")
        .unwrap()
        .model_variables
        .retain(|v| v.name != "roll_angle");
    let xml = system_structure_xml_for(&d, &ctl).expect("variant");
    assert!(xml.contains(r#"name="VesRigSystem_MyCtl""#));
    assert!(xml.contains(r#"source="resources/MyCtl.fmu""#));
    assert!(!xml.contains(r#"<ssv:Parameter name="mode">"#), "{xml}");
    assert!(xml.contains(r#"<ssv:Parameter name="drive_mode">"#));
    assert!(xml.contains(&format!(
        r#"<ssc:Annotation type="{SLOT_ANNOTATION_TYPE}">"#
    )));
    for v in CONTROLLER_SLOT {
        assert!(
            xml.contains(&format!(r#"<ves:Variable name="{}""#, v.name)),
            "{} not documented",
            v.name
        );
    }
    assert!(xml.contains(r#"<ssd:Connector name="fault" kind="output">"#));
    assert!(!xml.contains(r#"<ssd:Connector name="roll_angle" kind="output">"#));
    for (se, sv, ee, ev) in connections() {
        assert!(xml.contains(&format!(
            r#"<ssd:Connection startElement="{se}" startConnector="{sv}" endElement="{ee}" endConnector="{ev}"/>"#
        )));
    }

    d.get_mut("Controller")
        .unwrap()
        .model_variables
        .retain(|v| v.name != "thrust_force");
    let e = system_structure_xml_for(&d, &ctl).unwrap_err().to_string();
    assert!(
        e.contains("MyCtl.fmu") && e.contains("missing variable `thrust_force`"),
        "{e}"
    );
}
/// The README documents the slot with the table `ves fmu slot` prints (no second list).
#[test]
fn the_readme_shows_the_slot_table() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md"))
        .expect("README.md");
    assert!(
        readme.contains(&slot_table_markdown()),
        "README.md's controller slot table differs from `ves fmu slot`:\n{}",
        slot_table_markdown()
    );
}
