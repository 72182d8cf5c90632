use super::*;

fn opts(units: Units) -> ImportOptions {
    ImportOptions {
        units: Some(units),
        spacing: None,
        smoothing: None,
    }
}

/// An S-curve of `n` points [m]: 0.5 m along x, one sine period of 50 mm amplitude in y,
/// rising 10 mm in z; lumen radius 20–25 mm.
fn s_curve(n: usize) -> Anatomy {
    let mut a = Anatomy {
        points: Vec::new(),
        radius: Vec::new(),
    };
    for k in 0..n {
        let t = k as f64 / (n - 1) as f64;
        let y = 0.05 * (2.0 * std::f64::consts::PI * t).sin();
        a.points.push([0.5 * t, y, 0.01 * t]);
        a.radius.push(0.02 + 0.005 * t);
    }
    a
}

fn csv_of(rows: &[&str]) -> Vec<u8> {
    let mut s = String::from("x,y,z,r\n");
    for r in rows {
        s.push_str(r);
        s.push('\n');
    }
    s.into_bytes()
}

fn problem(name: &str, bytes: &[u8]) -> Problem {
    match import(name, bytes, &opts(Units::Millimetre)) {
        Err(e) => {
            assert_eq!(e.file, name);
            e.problem
        }
        Ok(a) => panic!("{name} was accepted: {a:?}"),
    }
}

#[test]
fn csv_columns_in_any_order_with_extras_and_radius_name() {
    let text = b"# exported\nid;Radius;Z;y;X\n0;10;0;0;0\n1;11;0;0;5\n2;12;0;5;10\n";
    let a = import("c.csv", text, &opts(Units::Millimetre)).unwrap();
    assert_eq!(a.points[2], [0.01, 0.005, 0.0]);
    assert_eq!(a.radius, vec![0.01, 0.011, 0.012]);
}

#[test]
fn units_scale_points_and_radius() {
    let bytes = csv_of(&["0,0,0,20", "100,0,0,22", "200,10,0,24"]);
    let mm = import("u.csv", &bytes, &opts(Units::Millimetre)).unwrap();
    let m = import("u.csv", &bytes, &opts(Units::Metre)).unwrap();
    for (p, q) in mm.points.iter().zip(&m.points) {
        for c in 0..3 {
            assert!((p[c] * 1e3 - q[c]).abs() < 1e-12);
        }
    }
    assert!((mm.radius[1] - 0.022).abs() < 1e-15);
    assert_eq!(m.radius[1], 22.0);
    // Units are required for CSV.
    let e = import(
        "u.csv",
        &bytes,
        &ImportOptions {
            units: None,
            spacing: None,
            smoothing: None,
        },
    )
    .unwrap_err();
    assert!(matches!(e.problem, Problem::Units(_)), "{e}");
}

#[test]
fn json_units_of_the_file_and_conflict() {
    let j = br#"{"units": "mm", "points": [[0,0,0],[100,0,0],[200,0,0]], "radius": [20, 20, 21]}"#;
    let a = import(
        "a.json",
        j,
        &ImportOptions {
            units: None,
            spacing: None,
            smoothing: None,
        },
    )
    .unwrap();
    assert_eq!(a.points[2], [0.2, 0.0, 0.0]);
    let e = import("a.json", j, &opts(Units::Metre)).unwrap_err();
    assert!(matches!(e.problem, Problem::Units(_)), "{e}");
    assert!(e.to_string().contains("a.json"), "{e}");
}

#[test]
fn error_no_radius_column_csv() {
    let p = problem("n.csv", b"x,y,z,d\n0,0,0,1\n1,0,0,1\n2,0,0,1\n");
    assert!(
        matches!(&p, Problem::NoRadius(m) if m.contains("`r` or `radius`")),
        "{p}"
    );
}

#[test]
fn error_no_radius_array_json() {
    let p = problem("n.json", br#"{"points": [[0,0,0],[1,0,0],[2,0,0]]}"#);
    assert!(
        matches!(&p, Problem::NoRadius(m) if m.contains("\"radius\"")),
        "{p}"
    );
}

#[test]
fn error_no_radius_array_vtp_names_the_array() {
    let mut a = s_curve(20);
    a.radius.clear();
    let mut text = Anatomy {
        points: a.points.clone(),
        radius: vec![1.0; 20],
    }
    .write(Format::Vtp, Units::Metre);
    text = text.replace(vtp::RADIUS_ARRAY, "Radius");
    let p = problem("n.vtp", text.as_bytes());
    assert!(
        matches!(&p, Problem::NoRadius(m) if m.contains("MaximumInscribedSphereRadius") && m.contains("Radius")),
        "{p}"
    );
}

#[test]
fn error_nan_names_point_and_coordinate() {
    let p = problem(
        "nan.csv",
        &csv_of(&["0,0,0,20", "10,nan,0,20", "20,0,0,20"]),
    );
    assert!(matches!(p, Problem::NonFinite { what: "y", index: 1, value } if value.is_nan()));
    let p = problem("inf.csv", &csv_of(&["0,0,0,20", "10,0,0,inf", "20,0,0,20"]));
    assert!(
        matches!(
            p,
            Problem::NonFinite {
                what: "radius",
                index: 1,
                ..
            }
        ),
        "{p}"
    );
}

#[test]
fn error_fewer_than_three_points() {
    let p = problem("two.csv", &csv_of(&["0,0,0,20", "10,0,0,20"]));
    assert_eq!(p, Problem::TooFewPoints { count: 2 });
    assert!(p.to_string().contains("at least 3"), "{p}");
}

#[test]
fn error_radius_not_positive() {
    let p = problem("r.csv", &csv_of(&["0,0,0,20", "10,0,0,0", "20,0,0,20"]));
    assert_eq!(
        p,
        Problem::NonPositiveRadius {
            index: 1,
            value: 0.0
        }
    );
    let p = problem("r.csv", &csv_of(&["0,0,0,20", "10,0,0,20", "20,0,0,-3"]));
    assert_eq!(
        p,
        Problem::NonPositiveRadius {
            index: 2,
            value: -3.0
        }
    );
}

#[test]
fn error_duplicate_consecutive_points() {
    let p = problem(
        "d.csv",
        &csv_of(&["0,0,0,20", "10,0,0,20", "10,0,0,21", "20,0,0,20"]),
    );
    assert_eq!(
        p,
        Problem::DuplicatePoint {
            index: 2,
            point: [10.0, 0.0, 0.0] // file units (mm)
        }
    );
}

#[test]
fn error_centreline_through_its_own_lumen() {
    // A hairpin: out along x, back 30 mm beside itself with 20 mm radii (sum 40 mm).
    let mut rows = Vec::new();
    for k in 0..=20 {
        rows.push(format!("{},0,0,20", 10 * k));
    }
    for k in (0..=20).rev() {
        rows.push(format!("{},30,0,20", 10 * k));
    }
    let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
    let p = problem("loop.csv", &csv_of(&refs));
    let Problem::SelfIntersection {
        i,
        j,
        s_i,
        s_j,
        distance,
        ..
    } = p
    else {
        panic!("{p}")
    };
    assert!(j > i && s_j - s_i > std::f64::consts::PI * 0.04);
    assert!(
        (distance - 0.03).abs() < 1e-6 || distance < 0.04,
        "{distance}"
    );
    // 50 mm apart (more than the 40 mm sum) is fine.
    let rows2: Vec<String> = rows.iter().map(|r| r.replace(",30,", ",50,")).collect();
    let refs: Vec<&str> = rows2.iter().map(String::as_str).collect();
    import("loop.csv", &csv_of(&refs), &opts(Units::Millimetre)).unwrap();
}

#[test]
fn error_vtp_malformed_and_unsupported() {
    let p = problem(
        "x.vtp",
        b"<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid/></VTKFile>",
    );
    assert!(matches!(p, Problem::Unsupported(_)), "{p}");
    let p = problem("x.vtp", b"<VTKFile type=\"PolyData\"><PolyData><Piece");
    assert!(matches!(p, Problem::Parse(_)), "{p}");
    let p = problem("x.txt", b"x,y,z,r\n");
    assert!(matches!(p, Problem::Unsupported(_)), "{p}");
}

fn close(a: &Anatomy, b: &Anatomy, tol: f64) {
    assert_eq!(a.points.len(), b.points.len());
    for (p, q) in a.points.iter().zip(&b.points) {
        for c in 0..3 {
            assert!((p[c] - q[c]).abs() <= tol, "{p:?} vs {q:?}");
        }
    }
    for (r, q) in a.radius.iter().zip(&b.radius) {
        assert!((r - q).abs() <= tol, "{r} vs {q}");
    }
}

#[test]
fn export_then_import_round_trips_in_every_format_and_unit() {
    let a = s_curve(200);
    for format in [Format::Csv, Format::Json, Format::Vtp] {
        for units in [Units::Metre, Units::Millimetre] {
            let name = format!("rt.{}", ["csv", "json", "vtp"][format as usize]);
            let text = a.write(format, units);
            let b = import(&name, text.as_bytes(), &opts(units)).unwrap();
            // Shortest round-trip numbers: exact in m; mm adds one scaling each way.
            close(&a, &b, if units == Units::Metre { 0.0 } else { 1e-15 });
        }
    }
}

#[test]
fn resampling_keeps_the_length() {
    // A circle of radius 0.1 m (half turn) given at 1 mm, resampled at 5 mm: the chord
    // polyline is shorter by L·ds²/(24 R²) ≈ 1e-4 relative.
    let n = 315;
    let pts: Vec<[f64; 3]> = (0..=n)
        .map(|k| {
            let t = std::f64::consts::PI * k as f64 / n as f64;
            [0.1 * t.sin(), 0.1 * (1.0 - t.cos()), 0.0]
        })
        .collect();
    let a = Anatomy {
        radius: vec![0.01; pts.len()],
        points: pts,
    };
    let b = a.resampled(0.005);
    let rel = (b.length() - a.length()).abs() / a.length();
    assert!(
        rel < 2e-4,
        "length {} vs {} ({rel:e})",
        b.length(),
        a.length()
    );
    let s = b.arc_lengths();
    for k in 1..s.len() {
        let ds = s[k] - s[k - 1];
        assert!((ds - 0.005).abs() < 1e-4, "spacing {ds}");
    }
    assert_eq!(b.points[0], a.points[0]);
    assert!(dist(b.points.last().unwrap(), a.points.last().unwrap()) < 1e-12);
}

/// Root-mean-square of the discrete curvature minus the circle's 1/R.
fn curvature_noise(a: &Anatomy, radius: f64) -> f64 {
    let n = a.points.len();
    let mut acc = 0.0;
    for k in 1..n - 1 {
        let (p, q, r) = (a.points[k - 1], a.points[k], a.points[k + 1]);
        let u = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
        let v = [r[0] - q[0], r[1] - q[1], r[2] - q[2]];
        let cross = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        // Menger curvature: 2 |u × v| / (|u| |v| |u + v|).
        let w = [u[0] + v[0], u[1] + v[1], u[2] + v[2]];
        let kappa = 2.0 * norm(&cross) / (norm(&u) * norm(&v) * norm(&w));
        acc += (kappa - 1.0 / radius).powi(2);
    }
    (acc / (n - 2) as f64).sqrt()
}

#[test]
fn smoothing_a_noisy_circle_reduces_curvature_noise() {
    // A full circle of radius 0.2 m at 2 mm spacing with ±0.5 mm deterministic noise.
    let n = 628;
    let mut state = 12345u64;
    let mut noise = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 1e-3
    };
    let pts: Vec<[f64; 3]> = (0..n)
        .map(|k| {
            let t = 2.0 * std::f64::consts::PI * 0.98 * k as f64 / n as f64;
            [
                0.2 * t.sin() + noise(),
                0.2 * (1.0 - t.cos()) + noise(),
                noise(),
            ]
        })
        .collect();
    let a = Anatomy {
        radius: (0..n).map(|_| 0.02 + noise()).collect(),
        points: pts,
    };
    let before = curvature_noise(&a, 0.2);
    let b = a.smoothed(0.01);
    // Away from the ends (where the window shrinks), curvature noise drops tenfold or more.
    let interior = |x: &Anatomy| Anatomy {
        points: x.points[30..n - 30].to_vec(),
        radius: x.radius[30..n - 30].to_vec(),
    };
    let after = curvature_noise(&interior(&b), 0.2);
    assert!(after < before / 10.0, "before {before}, after {after}");
    // The radius is smoothed too, and the ends stay put.
    let rn = |x: &Anatomy| {
        let m = x.radius[30..n - 30].iter().sum::<f64>() / (n - 60) as f64;
        (x.radius[30..n - 30]
            .iter()
            .map(|r| (r - m).powi(2))
            .sum::<f64>()
            / (n - 60) as f64)
            .sqrt()
    };
    assert!(rn(&b) < rn(&a) / 3.0, "{} vs {}", rn(&b), rn(&a));
    assert_eq!(b.points[0], a.points[0]);
    assert_eq!(b.points[n - 1], a.points[n - 1]);
}

#[test]
fn import_smooths_then_resamples() {
    let a = s_curve(400);
    let text = a.write(Format::Csv, Units::Metre);
    let b = import(
        "s.csv",
        text.as_bytes(),
        &ImportOptions {
            units: Some(Units::Metre),
            spacing: Some(0.01),
            smoothing: Some(0.005),
        },
    )
    .unwrap();
    let m = (a.length() / 0.01).round() as usize;
    assert_eq!(b.points.len(), m + 1);
    assert!((b.length() - a.length()).abs() < 0.01 * a.length());
    let e = import(
        "s.csv",
        text.as_bytes(),
        &ImportOptions {
            units: Some(Units::Metre),
            spacing: Some(0.0),
            smoothing: None,
        },
    )
    .unwrap_err();
    assert!(matches!(e.problem, Problem::Parameter(_)), "{e}");
}
