mod common;
/// Writes the fixture XML to $VES_MD_DUMP (manual XSD validation aid); no-op otherwise.
#[test]
fn dump_fixture_xml() {
    if let Ok(path) = std::env::var("VES_MD_DUMP") {
        let md =
            ves_modeldescription::ModelDescription::from_table(&common::meta(), &common::table())
                .unwrap();
        std::fs::write(path, md.to_xml_string().unwrap()).unwrap();
    }
}
