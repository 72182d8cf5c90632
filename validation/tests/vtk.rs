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

/// Every Float64 array of a `.vtp` file by name (the points as `Points`).
fn vtp_arrays(path: &std::path::Path) -> std::collections::HashMap<String, Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut r = Reader::from_str(&text);
    let mut out = std::collections::HashMap::new();
    let mut in_points = false;
    let mut current: Option<String> = None;
    loop {
        match r.read_event().unwrap() {
            Event::Start(e) => match e.name().as_ref() {
                "Points" => in_points = true,
                "DataArray" => {
                    let name = e
                        .attributes()
                        .map(|a| a.unwrap())
                        .find(|a| a.key.as_ref() == "Name")
                        .map(|a| a.value.to_string());
                    current = if in_points {
                        Some("Points".into())
                    } else {
                        name
                    };
                }
                _ => {}
            },
            Event::Text(t) => {
                if let Some(name) = &current {
                    let vals = t.xml_content(quick_xml::XmlVersion::Implicit1_0);
                    let parsed: Vec<f64> = vals
                        .split_whitespace()
                        .map(|v| v.parse::<f64>().unwrap())
                        .collect();
                    out.insert(name.clone(), parsed);
                }
            }
            Event::End(e) => match e.name().as_ref() {
                "Points" => in_points = false,
                "DataArray" => current = None,
                _ => {}
            },
            Event::Eof => break,
            _ => {}
        }
    }
    out
}

/// A deformable colon (the shipped example `deformable_bend.toml`, first 6 s) is written per
/// frame: its centreline through the colon body's nodes where the run put them (points equal
/// to the trace's colon nodes), with the material lumen radius and the displacement from rest
/// as point data, and its wall; the collection lists four parts per frame, and the colon
/// visibly moves (the bend gives way by more than a millimetre) while the anchored rectum
/// stays.
#[test]
fn vtk_series_writes_the_moving_colon_per_frame() {
    let mut sc = ves_physics::Scenario::from_toml_str(include_str!(
        "../../fmu/endoscope/resources/deformable_bend.toml"
    ))
    .unwrap();
    sc.duration = 6.0;
    let tr = run_scenario(&sc, 0.5).unwrap();
    let m = sc.colon.body.as_ref().unwrap().elements + 1;
    assert_eq!(tr.tube.colon_indices().count(), m);
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("vtk_colon_test");
    let _ = std::fs::remove_dir_all(&dir);
    let s = vtk::write_series(&dir, "run", &tr, 1, 0.05).unwrap();
    assert_eq!(s.vtp.len(), 4 * tr.frames.len());
    assert!(!dir.join("run_colon.vtp").exists(), "no static colon");
    let rest: Vec<[f64; 3]> = tr.tube.colon_indices().map(|k| tr.tube.points[k]).collect();
    let rest_radius: Vec<f64> = tr.tube.colon_indices().map(|k| tr.tube.radius[k]).collect();
    let mut moved = 0.0f64;
    for (k, f) in tr.frames.iter().enumerate() {
        let line = dir.join(format!("run_colon_{k:04}.vtp"));
        assert_eq!(check_vtp(&line), m);
        let a = vtp_arrays(&line);
        let pts: Vec<f64> = f.colon_nodes.iter().flatten().copied().collect();
        let got = &a["Points"];
        assert_eq!(got.len(), pts.len());
        for (g, p) in got.iter().zip(&pts) {
            assert!(
                (g - p).abs() <= 1e-8 * (1.0 + p.abs()),
                "frame {k}: {g} vs {p}"
            );
        }
        for (g, r) in a["radius"].iter().zip(&rest_radius) {
            assert!((g - r).abs() <= 1e-9 * r, "material radius");
        }
        let disp = &a["displacement"];
        for i in 0..m {
            for c in 0..3 {
                let d = f.colon_nodes[i][c] - rest[i][c];
                assert!((disp[3 * i + c] - d).abs() <= 1e-9, "displacement");
            }
            let n = (0..3).map(|c| disp[3 * i + c].powi(2)).sum::<f64>().sqrt();
            if tr.tube.s[tr.tube.colon_indices().nth(i).unwrap()] < 0.05 {
                assert!(n <= 1e-12, "anchored rectum node {i} moved by {n}");
            }
            moved = moved.max(n);
        }
        let wall = dir.join(format!("run_colon_surface_{k:04}.vtp"));
        assert_eq!(check_vtp(&wall) % 16, 0);
    }
    eprintln!(
        "moving colon: {} frames, {m} colon nodes, largest displacement {moved:.3e} m",
        tr.frames.len()
    );
    assert!(moved > 1e-3, "the colon must move: {moved}");
    let pvd = std::fs::read_to_string(dir.join(&s.pvd)).unwrap();
    assert_eq!(pvd.matches("<DataSet ").count(), 4 * tr.frames.len());
    assert!(pvd.contains("part=\"0\" file=\"run_colon_0003.vtp\""));
}
