mod common;

use common::*;
use ves_modeldescription::*;

fn guid(meta: &FmuMeta, vars: &[VarSpec]) -> String {
    ModelDescription::from_table(meta, vars)
        .unwrap()
        .guid()
        .to_owned()
}

fn is_guid(g: &str) -> bool {
    let b = g.as_bytes();
    g.len() == 38
        && b[0] == b'{'
        && b[37] == b'}'
        && [9, 14, 19, 24].iter().all(|&i| b[i] == b'-')
        && g[1..37]
            .chars()
            .filter(|&c| c != '-')
            .all(|c| c.is_ascii_hexdigit() && !c.is_ascii_uppercase())
}

#[test]
fn guid_is_well_formed_and_stable() {
    let g = guid(&meta(), &table());
    assert!(is_guid(&g), "{g}");
    assert_eq!(g, guid(&meta(), &table()));
    let md = ModelDescription::from_table(&meta(), &table()).unwrap();
    assert_eq!(md.compute_guid().unwrap(), g);
    // Survives the round trip.
    let back = ModelDescription::from_xml_str(&md.to_xml_string().unwrap()).unwrap();
    assert_eq!(back.guid(), g);
    assert_eq!(back.compute_guid().unwrap(), g);
}

#[test]
fn guid_golden_value() {
    // Pinned: the hash must not depend on platform, run or HashMap order. If the output
    // format changes on purpose, update this value (every FMU gets a new GUID anyway).
    let m = FmuMeta::new("Golden", "golden");
    let vars = vec![var(
        "k",
        0,
        Causality::Parameter,
        Variability::Fixed,
        None,
        real(Some(1.0), None),
    )];
    assert_eq!(guid(&m, &vars), "{44bd600a-30cf-87dd-a6da-60ec41d07257}");
}

#[test]
fn guid_changes_when_the_table_changes() {
    let base = guid(&meta(), &table());

    let mut vars = table();
    vars[7].description.push('!');
    assert_ne!(guid(&meta(), &vars), base);

    let mut vars = table();
    if let VarType::Real { start, .. } = &mut vars[6].ty {
        *start = Some(0.26);
    }
    assert_ne!(guid(&meta(), &vars), base);

    let mut vars = table();
    vars.swap(7, 6);
    assert_ne!(guid(&meta(), &vars), base);

    let mut vars = table();
    vars[9].dependencies = None;
    assert_ne!(guid(&meta(), &vars), base);

    let mut m = meta();
    m.version = "0.1.1".into();
    assert_ne!(guid(&m, &table()), base);
}

#[test]
fn guid_ignores_the_generation_timestamp() {
    let base = guid(&meta(), &table());
    let mut m = meta();
    m.generation_date_and_time = Some("2024-01-31T12:00:00Z".into());
    let md = ModelDescription::from_table(&m, &table()).unwrap();
    assert_eq!(md.guid(), base);
    assert!(md
        .to_xml_string()
        .unwrap()
        .contains("generationDateAndTime=\"2024-01-31T12:00:00Z\""));
}
