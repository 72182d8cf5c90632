//! Manual-validation aid: with `VES_MD_DUMP=<dir>`, writes sample `modelDescription.xml`
//! files there (for checking against the official FMI 2.0 XSD); a no-op otherwise.
mod common;

use common::*;
use ves_modeldescription::*;

#[test]
fn dump_sample_xml() {
    let Ok(dir) = std::env::var("VES_MD_DUMP") else {
        return;
    };
    let dir = std::path::Path::new(&dir);
    std::fs::create_dir_all(dir).unwrap();
    let write = |name: &str, md: &ModelDescription| {
        std::fs::write(dir.join(name), md.to_xml_string().unwrap()).unwrap();
    };

    write(
        "fixture.xml",
        &ModelDescription::from_table(&meta(), &table()).unwrap(),
    );

    let mut m = FmuMeta::new("Minimal", "minimal");
    m.co_simulation = None;
    m.log_categories.clear();
    let vars = vec![var(
        "k",
        0,
        Causality::Parameter,
        Variability::Fixed,
        None,
        real(Some(1.0), None),
    )];
    write(
        "minimal_me.xml",
        &ModelDescription::from_table(&m, &vars).unwrap(),
    );

    let mut m = meta();
    m.model_exchange = None;
    m.generation_date_and_time = Some("2024-01-31T12:00:00Z".into());
    m.copyright = "(c) VES".into();
    m.license = "MIT".into();
    write(
        "cs_only.xml",
        &ModelDescription::from_table(&m, &table()).unwrap(),
    );

    // Every optional attribute set (XSD check only; not a meaningful model).
    let mut md = ModelDescription::from_table(&meta(), &table()).unwrap();
    md.unit_definitions[0].display_units.push(DisplayUnit {
        name: "mm".into(),
        factor: 1000.0,
        offset: 0.5,
    });
    if let ScalarType::Real(r) = &mut md.model_variables[2].ty {
        r.declared_type = Some("Force".into());
        r.quantity = Some("Length".into());
        r.display_unit = Some("mm".into());
        r.relative_quantity = Some(false);
        r.unbounded = Some(false);
        r.reinit = Some(true);
    }
    md.model_variables[2].can_handle_multiple_set_per_time_instant = Some(false);
    md.model_structure.outputs[0].dependencies_kind = Some(vec![DependencyKind::Dependent]);
    md.type_definitions.push(SimpleType {
        name: "Count".into(),
        description: None,
        kind: SimpleTypeKind::Integer(IntegerTypeDef {
            quantity: None,
            min: Some(0),
            max: Some(9),
        }),
    });
    md.type_definitions.push(SimpleType {
        name: "Flag".into(),
        description: None,
        kind: SimpleTypeKind::Boolean(Empty {}),
    });
    md.type_definitions.push(SimpleType {
        name: "Text".into(),
        description: None,
        kind: SimpleTypeKind::String(Empty {}),
    });
    write("populated.xml", &md);
}
