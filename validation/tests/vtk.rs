//! The VTK PolyData time series is well-formed XML with consistent point and cell counts.

use std::path::PathBuf;

use quick_xml::events::Event;
use quick_xml::Reader;
use ves_validation::cases::convergence;
use ves_validation::trace::run_scenario;
use ves_validation::vtk;

/// Parses a `.vtp` file and checks every piece: NumberOfPoints = Points values / 3, and each
/// point-data array has NumberOfPoints × components values. Returns the point count.
fn check_vtp(path: &std::path::Path) -> usize {
    let text = std::fs::read_to_string(path).unwrap();
    let mut r = Reader::from_str(&text);
    let (mut n_points, mut in_points, mut in_pd, mut total) = (0usize, false, false, 0usize);
    let mut current: Option<usize> = None;
    loop {
        match r.read_event().unwrap() {
            Event::Start(e) => {
                let attr = |k: &str| {
                    e.attributes()
                        .map(|a| a.unwrap())
                        .find(|a| a.key.as_ref() == k)
                        .map(|a| a.value.to_string())
                };
                match e.name().as_ref() {
                    "Piece" => n_points = attr("NumberOfPoints").unwrap().parse().unwrap(),
                    "Points" => in_points = true,
                    "PointData" => in_pd = true,
                    "DataArray" if in_points || in_pd => {
                        current = Some(attr("NumberOfComponents").map_or(1, |c| c.parse().unwrap()))
                    }
                    _ => {}
                }
            }
            Event::Text(t) => {
                if let Some(comp) = current {
                    let vals = t.xml_content(quick_xml::XmlVersion::Implicit1_0);
                    let parsed: Vec<f64> = vals
                        .split_whitespace()
                        .map(|v| v.parse::<f64>().unwrap())
                        .collect();
                    let n = parsed.len();
                    assert_eq!(n, n_points * comp, "{}: array size", path.display());
                    total += 1;
                }
            }
            Event::End(e) => match e.name().as_ref() {
                "Points" => in_points = false,
                "PointData" => in_pd = false,
                "DataArray" => current = None,
                _ => {}
            },
            Event::Eof => break,
            _ => {}
        }
    }
    assert!(total >= 1, "{}: no arrays checked", path.display());
    n_points
}

#[test]
fn vtk_series_is_well_formed() {
    let mut sc = convergence::scenario().unwrap();
    sc.duration = 0.3;
    sc.scope.segments = 12;
    let tr = run_scenario(&sc, 0.1).unwrap();
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("vtk_test");
    let _ = std::fs::remove_dir_all(&dir);
    let s = vtk::write_series(&dir, "run", &tr, 1, 0.05).unwrap();
    assert_eq!(s.vtp.len(), 2 + 2 * tr.frames.len());
    // Scope files: one point per node.
    for f in s.vtp.iter().filter(|f| f.contains("_scope_")) {
        assert_eq!(check_vtp(&dir.join(f)), 13);
    }
    // Colon centreline: one point per colon vertex; surface: 16 per ring.
    let n_colon = tr.tube.colon_indices().count();
    assert_eq!(check_vtp(&dir.join("run_colon.vtp")), n_colon);
    assert_eq!(check_vtp(&dir.join("run_colon_surface.vtp")) % 16, 0);
    for f in s.vtp.iter().filter(|f| f.contains("_forces_")) {
        let text = std::fs::read_to_string(dir.join(f)).unwrap();
        let mut r = Reader::from_str(&text);
        while !matches!(r.read_event().unwrap(), Event::Eof) {}
    }
    // The collection references existing files, four parts per time step.
    let pvd = std::fs::read_to_string(dir.join(&s.pvd)).unwrap();
    let mut r = Reader::from_str(&pvd);
    let mut datasets = 0;
    loop {
        match r.read_event().unwrap() {
            Event::Empty(e) if e.name().as_ref() == "DataSet" => {
                let file = e
                    .attributes()
                    .map(|a| a.unwrap())
                    .find(|a| a.key.as_ref() == "file")
                    .unwrap();
                let file = file.value.to_string();
                assert!(dir.join(&file).exists(), "{file}");
                datasets += 1;
            }
            Event::Eof => break,
            _ => {}
        }
    }
    assert_eq!(datasets, 4 * tr.frames.len());
}
