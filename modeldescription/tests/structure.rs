//! XSD element/attribute order and ModelStructure derivation.
mod common;

use std::collections::HashMap;

use common::*;
use quick_xml::events::Event;
use quick_xml::Reader;
use ves_modeldescription::*;

/// (element, parent) -> XSD order of its attributes; parent -> XSD order of children.
fn xsd_attribute_order() -> HashMap<&'static str, Vec<&'static str>> {
    let real_attrs = [
        "quantity",
        "unit",
        "displayUnit",
        "relativeQuantity",
        "min",
        "max",
        "nominal",
        "unbounded",
    ];
    let mut m = HashMap::new();
    m.insert(
        "fmiModelDescription",
        vec![
            "fmiVersion",
            "modelName",
            "guid",
            "description",
            "author",
            "version",
            "copyright",
            "license",
            "generationTool",
            "generationDateAndTime",
            "variableNamingConvention",
            "numberOfEventIndicators",
        ],
    );
    m.insert(
        "ModelExchange",
        vec![
            "modelIdentifier",
            "needsExecutionTool",
            "completedIntegratorStepNotNeeded",
            "canBeInstantiatedOnlyOncePerProcess",
            "canNotUseMemoryManagementFunctions",
            "canGetAndSetFMUstate",
            "canSerializeFMUstate",
            "providesDirectionalDerivative",
        ],
    );
    m.insert(
        "CoSimulation",
        vec![
            "modelIdentifier",
            "needsExecutionTool",
            "canHandleVariableCommunicationStepSize",
            "canInterpolateInputs",
            "maxOutputDerivativeOrder",
            "canRunAsynchronuously",
            "canBeInstantiatedOnlyOncePerProcess",
            "canNotUseMemoryManagementFunctions",
            "canGetAndSetFMUstate",
            "canSerializeFMUstate",
            "providesDirectionalDerivative",
        ],
    );
    m.insert(
        "BaseUnit",
        vec![
            "kg", "m", "s", "A", "K", "mol", "cd", "rad", "factor", "offset",
        ],
    );
    m.insert("DisplayUnit", vec!["name", "factor", "offset"]);
    m.insert("Category", vec!["name", "description"]);
    m.insert(
        "DefaultExperiment",
        vec!["startTime", "stopTime", "tolerance", "stepSize"],
    );
    m.insert(
        "ScalarVariable",
        vec![
            "name",
            "valueReference",
            "description",
            "causality",
            "variability",
            "initial",
            "canHandleMultipleSetPerTimeInstant",
        ],
    );
    let mut real = vec!["declaredType"];
    real.extend(real_attrs);
    real.extend(["start", "derivative", "reinit"]);
    m.insert("Real", real);
    m.insert(
        "Integer",
        vec!["declaredType", "quantity", "min", "max", "start"],
    );
    m.insert("Boolean", vec!["declaredType", "start"]);
    m.insert("String", vec!["declaredType", "start"]);
    m.insert("Unknown", vec!["index", "dependencies", "dependenciesKind"]);
    m
}

fn xsd_child_order() -> HashMap<&'static str, Vec<&'static str>> {
    let mut m = HashMap::new();
    m.insert(
        "fmiModelDescription",
        vec![
            "ModelExchange",
            "CoSimulation",
            "UnitDefinitions",
            "TypeDefinitions",
            "LogCategories",
            "DefaultExperiment",
            "VendorAnnotations",
            "ModelVariables",
            "ModelStructure",
        ],
    );
    m.insert("Unit", vec!["BaseUnit", "DisplayUnit"]);
    m.insert(
        "ModelStructure",
        vec!["Outputs", "Derivatives", "InitialUnknowns"],
    );
    m
}

/// Position of each item of `seq` in `order`; asserts non-decreasing (repeats allowed).
fn assert_in_order(what: &str, seq: &[String], order: &[&str]) {
    let mut last = 0;
    for s in seq {
        let pos = order
            .iter()
            .position(|o| o == s)
            .unwrap_or_else(|| panic!("{what}: `{s}` is not allowed by the XSD"));
        assert!(pos >= last, "{what}: `{s}` out of XSD order in {seq:?}");
        last = pos;
    }
}

fn check_order(xml: &str) {
    let attrs = xsd_attribute_order();
    let children = xsd_child_order();
    let mut reader = Reader::from_str(xml);
    let mut stack: Vec<(String, Vec<String>)> = Vec::new();
    let mut seen = 0;
    loop {
        let ev = reader.read_event().unwrap();
        let (start, empty) = match &ev {
            Event::Start(s) => (Some(s.clone()), false),
            Event::Empty(s) => (Some(s.clone()), true),
            Event::End(_) => {
                let (name, kids) = stack.pop().unwrap();
                if let Some(order) = children.get(name.as_str()) {
                    assert_in_order(&format!("children of <{name}>"), &kids, order);
                }
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let s = start.unwrap();
        seen += 1;
        let name = s.name().as_ref().to_owned();
        let keys: Vec<String> = s
            .attributes()
            .map(|a| a.unwrap().key.as_ref().to_owned())
            .collect();
        if let Some(order) = attrs.get(name.as_str()) {
            assert_in_order(&format!("attributes of <{name}>"), &keys, order);
        }
        if let Some((_, kids)) = stack.last_mut() {
            kids.push(name.clone());
        }
        if !empty {
            stack.push((name, Vec::new()));
        }
    }
    assert!(stack.is_empty());
    assert!(seen > 20);
}

#[test]
fn elements_and_attributes_in_xsd_order() {
    let md = ModelDescription::from_table(&meta(), &table()).unwrap();
    let xml = md.to_xml_string().unwrap();
    check_order(&xml);

    // Top-level sections, by position in the string.
    let sections = [
        "<ModelExchange ",
        "<CoSimulation ",
        "<UnitDefinitions>",
        "<TypeDefinitions>",
        "<LogCategories>",
        "<DefaultExperiment ",
        "<ModelVariables>",
        "<ModelStructure>",
        "<Outputs>",
        "<Derivatives>",
        "<InitialUnknowns>",
    ];
    let pos: Vec<usize> = sections
        .iter()
        .map(|s| xml.find(s).unwrap_or_else(|| panic!("{s} missing")))
        .collect();
    assert!(pos.windows(2).all(|w| w[0] < w[1]), "{pos:?}");
}

#[test]
fn fully_populated_description_is_in_order() {
    // Every optional attribute set, to exercise all attribute orders.
    let mut md = ModelDescription::from_table(&meta(), &table()).unwrap();
    md.copyright = Some("(c) VES".into());
    md.license = Some("MIT".into());
    md.generation_date_and_time = Some("2024-01-31T12:00:00Z".into());
    md.unit_definitions[0].display_units.push(DisplayUnit {
        name: "mm".into(),
        factor: 1000.0,
        offset: 0.5,
    });
    md.unit_definitions[0].base_unit = Some(BaseUnit {
        kg: 1,
        m: 2,
        s: 3,
        a: 4,
        k: 5,
        mol: 6,
        cd: 7,
        rad: 8,
        factor: 2.0,
        offset: 3.0,
    });
    let sv = &mut md.model_variables[2];
    sv.can_handle_multiple_set_per_time_instant = Some(false);
    if let ScalarType::Real(r) = &mut sv.ty {
        r.declared_type = Some("Force".into());
        r.quantity = Some("Length".into());
        r.display_unit = Some("mm".into());
        r.relative_quantity = Some(false);
        r.min = Some(0.0);
        r.max = Some(1.0);
        r.nominal = Some(0.5);
        r.unbounded = Some(false);
        r.reinit = Some(true);
    }
    md.model_structure.outputs[0].dependencies_kind = Some(vec![DependencyKind::Dependent]);
    for (name, kind) in [
        (
            "Count",
            SimpleTypeKind::Integer(IntegerTypeDef {
                quantity: Some("Count".into()),
                min: Some(0),
                max: Some(9),
            }),
        ),
        ("Flag", SimpleTypeKind::Boolean(Empty {})),
        ("Text", SimpleTypeKind::String(Empty {})),
    ] {
        md.type_definitions.push(SimpleType {
            name: name.into(),
            description: None,
            kind,
        });
    }
    let xml = md.to_xml_string().unwrap();
    check_order(&xml);
    assert_eq!(ModelDescription::from_xml_str(&xml).unwrap(), md);
}

#[test]
fn empty_structure_sections_are_omitted() {
    use Causality::*;
    use Variability::*;
    // Only parameters: no outputs, no derivatives, no initial unknowns.
    let vars = vec![var("k", 0, Parameter, Fixed, None, real(Some(1.0), None))];
    let mut m = meta();
    m.unit_definitions.clear();
    m.type_definitions.clear();
    m.log_categories.clear();
    m.default_experiment = None;
    let md = ModelDescription::from_table(&m, &vars).unwrap();
    let xml = md.to_xml_string().unwrap();
    for absent in [
        "<Outputs",
        "<Derivatives",
        "<InitialUnknowns",
        "<UnitDefinitions",
        "<TypeDefinitions",
        "<LogCategories",
        "<DefaultExperiment",
        "<Unknown",
    ] {
        assert!(!xml.contains(absent), "{absent} present:\n{xml}");
    }
    assert!(xml.contains("<ModelStructure/>"), "{xml}");
    assert_eq!(ModelDescription::from_xml_str(&xml).unwrap(), md);

    // Outputs but no derivatives; an exact output is no initial unknown.
    let vars = vec![
        var("u", 0, Input, Continuous, None, real(Some(0.0), None)),
        deps(
            var(
                "y",
                1,
                Output,
                Continuous,
                Some(Initial::Exact),
                real(Some(0.0), None),
            ),
            &["u"],
        ),
    ];
    let md = ModelDescription::from_table(&m, &vars).unwrap();
    let xml = md.to_xml_string().unwrap();
    assert!(
        xml.contains("<Outputs>\n      <Unknown index=\"2\" dependencies=\"1\"/>\n    </Outputs>"),
        "{xml}"
    );
    assert!(!xml.contains("<Derivatives"));
    assert!(!xml.contains("<InitialUnknowns"));
    assert_eq!(ModelDescription::from_xml_str(&xml).unwrap(), md);
}

#[test]
fn explicit_empty_dependencies_are_written() {
    let vars = table();
    let md = ModelDescription::from_table(&meta(), &vars).unwrap();
    let xml = md.to_xml_string().unwrap();
    let tip2 = index_of(&vars, "tip_position[2]");
    let tip3 = index_of(&vars, "tip_position[3]");
    assert!(xml.contains(&format!("<Unknown index=\"{tip2}\" dependencies=\"\"/>")));
    // `None` -> attribute absent.
    assert!(xml.contains(&format!("<Unknown index=\"{tip3}\"/>")));
    let back = ModelDescription::from_xml_str(&xml).unwrap();
    let o = &back.model_structure.outputs;
    assert_eq!(
        o.iter().find(|u| u.index == tip2).unwrap().dependencies,
        Some(vec![])
    );
    assert_eq!(
        o.iter().find(|u| u.index == tip3).unwrap().dependencies,
        None
    );
}

#[test]
fn model_structure_follows_fmi_rules() {
    let vars = table();
    let md = ModelDescription::from_table(&meta(), &vars).unwrap();
    let ms = &md.model_structure;
    let i = |n| index_of(&vars, n);

    let outputs: Vec<u32> = ms.outputs.iter().map(|u| u.index).collect();
    assert_eq!(
        outputs,
        vec![
            i("tip_position[1]"),
            i("tip_position[2]"),
            i("tip_position[3]"),
            i("contact_count")
        ]
    );
    assert_eq!(ms.outputs[0].dependencies, Some(vec![i("insertion_depth")]));

    let ders: Vec<u32> = ms.derivatives.iter().map(|u| u.index).collect();
    assert_eq!(ders, vec![i("der(insertion_depth)"), i("der(velocity)")]);
    // Dependencies are sorted indices.
    assert_eq!(
        ms.derivatives[1].dependencies,
        Some(vec![i("motor_force"), i("insertion_depth"), i("velocity")])
    );

    // derivative attribute = index of the state.
    let ScalarType::Real(r) = &md.model_variables[i("der(velocity)") as usize - 1].ty else {
        panic!()
    };
    assert_eq!(r.derivative, Some(i("velocity")));

    // InitialUnknowns: derivatives (calculated), the approx state `velocity`, outputs
    // with calculated initial, the calculated parameter; not the exact state, not the
    // exact output `contact_count`. Sorted by index.
    let iu: Vec<u32> = ms.initial_unknowns.iter().map(|u| u.index).collect();
    assert_eq!(
        iu,
        vec![
            i("der(insertion_depth)"),
            i("velocity"),
            i("der(velocity)"),
            i("tip_position[1]"),
            i("tip_position[2]"),
            i("tip_position[3]"),
            i("mass_inv"),
        ]
    );
    let dep = |n| {
        ms.initial_unknowns
            .iter()
            .find(|u| u.index == i(n))
            .unwrap()
            .dependencies
            .clone()
    };
    // Exact state -> known at initialization -> kept.
    assert_eq!(dep("tip_position[1]"), Some(vec![i("insertion_depth")]));
    assert_eq!(dep("mass_inv"), Some(vec![i("mass")]));
    assert_eq!(dep("tip_position[2]"), Some(vec![]));
    // Depends on an approx state (itself an initial unknown) -> omitted ("all knowns").
    assert_eq!(dep("der(velocity)"), None);
    assert_eq!(dep("der(insertion_depth)"), None);
}
