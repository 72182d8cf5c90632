//! VTK export: a PolyData time series (`.vtp` XML files and a `.pvd` collection) of a run,
//! to open in ParaView (File → Open → `NAME.pvd`).
//!
//! Parts (the `part` attribute of the collection):
//! * 0 — `NAME_colon.vtp`: the centreline polyline with point data `radius` and `s`
//!   (static; listed at every time step); a deformable colon (`[colon.body]`) moves, so it is
//!   written per frame instead, `NAME_colon_KKKK.vtp`, through the colon body's nodes, with
//!   the lumen radius and the material arc length `s` of each node and its `displacement`
//!   from rest (vector, m: the mesentery's stretch where the node is tethered),
//! * 1 — `NAME_colon_surface.vtp`: the tube wall as a quad surface (static; per frame,
//!   `NAME_colon_surface_KKKK.vtp`, for a deformable colon),
//! * 2 — `NAME_scope_KKKK.vtp`: the scope polyline with point data `radius` and
//!   `contact_force` (vector, N),
//! * 3 — `NAME_forces_KKKK.vtp`: one line per loaded node from the node along the contact
//!   force (length = `force_scale` · |F|), cell data `force` (vector) and `magnitude`.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;

use crate::geom::{norm, sub};
use crate::trace::{Trace, TubeGeometry};

/// One PolyData piece.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PolyData {
    pub points: Vec<[f64; 3]>,
    /// Polylines (lists of point indices).
    pub lines: Vec<Vec<usize>>,
    /// Polygons (lists of point indices).
    pub polys: Vec<Vec<usize>>,
    /// Point data arrays: (name, components, values).
    pub point_data: Vec<(String, usize, Vec<f64>)>,
    /// Cell data arrays: (name, components, values); cells = lines then polys.
    pub cell_data: Vec<(String, usize, Vec<f64>)>,
}

fn floats(out: &mut String, v: impl Iterator<Item = f64>) {
    for (k, x) in v.enumerate() {
        if k > 0 {
            out.push(' ');
        }
        let _ = write!(out, "{x:.9e}");
    }
}

fn ints(out: &mut String, v: impl Iterator<Item = usize>) {
    for (k, x) in v.enumerate() {
        if k > 0 {
            out.push(' ');
        }
        let _ = write!(out, "{x}");
    }
}

fn cells(out: &mut String, tag: &str, c: &[Vec<usize>]) {
    let _ = writeln!(out, "      <{tag}>");
    out.push_str("        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">");
    ints(out, c.iter().flatten().copied());
    out.push_str("</DataArray>\n");
    out.push_str("        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">");
    let mut acc = 0;
    ints(
        out,
        c.iter().map(|cell| {
            acc += cell.len();
            acc
        }),
    );
    out.push_str("</DataArray>\n");
    let _ = writeln!(out, "      </{tag}>");
}

fn arrays(out: &mut String, tag: &str, a: &[(String, usize, Vec<f64>)]) {
    if a.is_empty() {
        return;
    }
    let _ = writeln!(out, "      <{tag}>");
    for (name, comp, vals) in a {
        let _ = write!(
            out,
            "        <DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"{comp}\" format=\"ascii\">"
        );
        floats(out, vals.iter().copied());
        out.push_str("</DataArray>\n");
    }
    let _ = writeln!(out, "      </{tag}>");
}

impl PolyData {
    /// The `.vtp` XML text.
    #[must_use]
    pub fn to_xml(&self) -> String {
        let mut s = String::new();
        s.push_str("<?xml version=\"1.0\"?>\n");
        s.push_str("<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n");
        s.push_str("  <PolyData>\n");
        let _ = writeln!(
            s,
            "    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"0\" NumberOfLines=\"{}\" NumberOfStrips=\"0\" NumberOfPolys=\"{}\">",
            self.points.len(),
            self.lines.len(),
            self.polys.len()
        );
        arrays(&mut s, "PointData", &self.point_data);
        arrays(&mut s, "CellData", &self.cell_data);
        s.push_str("      <Points>\n        <DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">");
        floats(&mut s, self.points.iter().flatten().copied());
        s.push_str("</DataArray>\n      </Points>\n");
        if !self.lines.is_empty() {
            cells(&mut s, "Lines", &self.lines);
        }
        if !self.polys.is_empty() {
            cells(&mut s, "Polys", &self.polys);
        }
        s.push_str("    </Piece>\n  </PolyData>\n</VTKFile>\n");
        s
    }
}

/// The colon centreline (from s = 0) with `radius` and `s` point data.
#[must_use]
pub fn colon_centreline(t: &TubeGeometry) -> PolyData {
    let idx: Vec<usize> = t.colon_indices().collect();
    PolyData {
        points: idx.iter().map(|&k| t.points[k]).collect(),
        lines: vec![(0..idx.len()).collect()],
        point_data: vec![
            (
                "radius".into(),
                1,
                idx.iter().map(|&k| t.radius[k]).collect(),
            ),
            ("s".into(), 1, idx.iter().map(|&k| t.s[k]).collect()),
        ],
        ..PolyData::default()
    }
}

/// A deformable colon at one instant: the centreline through `nodes` (one per colon vertex of
/// the rest geometry `rest`) with `radius` and `s` (material: those of the node at rest) and
/// `displacement` (from rest) point data. `None` if `nodes` does not match `rest`.
#[must_use]
pub fn moving_colon_centreline(rest: &TubeGeometry, nodes: &[[f64; 3]]) -> Option<PolyData> {
    let moved = rest.moved(nodes)?;
    let mut pd = colon_centreline(&moved);
    let disp = rest
        .colon_indices()
        .zip(nodes)
        .flat_map(|(k, p)| sub(*p, rest.points[k]))
        .collect();
    pd.point_data.push(("displacement".into(), 3, disp));
    Some(pd)
}

/// The colon wall as a tube surface of `sides` quads around, one ring every `spacing` m.
#[must_use]
pub fn colon_surface(t: &TubeGeometry, sides: usize, spacing: f64) -> PolyData {
    let idx: Vec<usize> = t.colon_indices().collect();
    let mut rings = Vec::new();
    let mut last_s = f64::NEG_INFINITY;
    for (j, &k) in idx.iter().enumerate() {
        if t.s[k] - last_s >= spacing || j + 1 == idx.len() {
            rings.push(k);
            last_s = t.s[k];
        }
    }
    let mut pd = PolyData::default();
    let mut normal_hint = [0.0, 0.0, 1.0];
    let mut radii = Vec::new();
    for (j, &k) in rings.iter().enumerate() {
        let a = if j + 1 < rings.len() { rings[j + 1] } else { k };
        let b = if j + 1 < rings.len() {
            k
        } else {
            rings[j.saturating_sub(1)]
        };
        let tan = sub(t.points[a], t.points[b]);
        let l = norm(tan).max(1e-12);
        let tan = [tan[0] / l, tan[1] / l, tan[2] / l];
        // A frame perpendicular to the tangent (kept continuous by projecting the last one).
        let d = crate::geom::dot(normal_hint, tan);
        let mut u = [
            normal_hint[0] - d * tan[0],
            normal_hint[1] - d * tan[1],
            normal_hint[2] - d * tan[2],
        ];
        if norm(u) < 1e-6 {
            u = if tan[0].abs() < 0.9 {
                [1.0, 0.0, 0.0]
            } else {
                [0.0, 1.0, 0.0]
            };
            let d = crate::geom::dot(u, tan);
            u = [u[0] - d * tan[0], u[1] - d * tan[1], u[2] - d * tan[2]];
        }
        let lu = norm(u);
        let u = [u[0] / lu, u[1] / lu, u[2] / lu];
        normal_hint = u;
        let v = [
            tan[1] * u[2] - tan[2] * u[1],
            tan[2] * u[0] - tan[0] * u[2],
            tan[0] * u[1] - tan[1] * u[0],
        ];
        let r = t.radius[k];
        for i in 0..sides {
            let phi = 2.0 * std::f64::consts::PI * i as f64 / sides as f64;
            let (c, s) = (phi.cos(), phi.sin());
            let p = t.points[k];
            pd.points.push([
                p[0] + r * (c * u[0] + s * v[0]),
                p[1] + r * (c * u[1] + s * v[1]),
                p[2] + r * (c * u[2] + s * v[2]),
            ]);
            radii.push(r);
        }
    }
    for j in 0..rings.len().saturating_sub(1) {
        for i in 0..sides {
            let i1 = (i + 1) % sides;
            pd.polys.push(vec![
                j * sides + i,
                j * sides + i1,
                (j + 1) * sides + i1,
                (j + 1) * sides + i,
            ]);
        }
    }
    pd.point_data.push(("radius".into(), 1, radii));
    pd
}

/// The scope at one frame: polyline with `radius` and `contact_force` point data.
#[must_use]
pub fn scope_frame(f: &crate::trace::Frame, radius: f64) -> PolyData {
    PolyData {
        points: f.nodes.clone(),
        lines: vec![(0..f.nodes.len()).collect()],
        point_data: vec![
            ("radius".into(), 1, vec![radius; f.nodes.len()]),
            (
                "contact_force".into(),
                3,
                f.node_force.iter().flatten().copied().collect(),
            ),
        ],
        ..PolyData::default()
    }
}

/// Force vectors at one frame: a line per loaded node (|F| > `min_force`).
#[must_use]
pub fn force_frame(f: &crate::trace::Frame, scale: f64, min_force: f64) -> PolyData {
    let mut pd = PolyData::default();
    let mut fv = Vec::new();
    let mut mag = Vec::new();
    for (x, fo) in f.nodes.iter().zip(&f.node_force) {
        let m = norm(*fo);
        if m <= min_force {
            continue;
        }
        let k = pd.points.len();
        pd.points.push(*x);
        pd.points.push([
            x[0] + scale * fo[0],
            x[1] + scale * fo[1],
            x[2] + scale * fo[2],
        ]);
        pd.lines.push(vec![k, k + 1]);
        fv.extend_from_slice(fo);
        mag.push(m);
    }
    pd.cell_data.push(("force".into(), 3, fv));
    pd.cell_data.push(("magnitude".into(), 1, mag));
    pd
}

/// Files written by [`write_series`].
#[derive(Debug, Clone, PartialEq)]
pub struct VtkSeries {
    /// The collection file name.
    pub pvd: String,
    /// All `.vtp` file names.
    pub vtp: Vec<String>,
}

/// Writes the whole run as `dir/NAME.pvd` plus its `.vtp` files (every `stride`-th frame).
pub fn write_series(
    dir: &Path,
    name: &str,
    tr: &Trace,
    stride: usize,
    force_scale: f64,
) -> Result<VtkSeries> {
    std::fs::create_dir_all(dir)?;
    let mut vtp = Vec::new();
    let mut put = |file: String, pd: &PolyData| -> Result<String> {
        std::fs::write(dir.join(&file), pd.to_xml())?;
        vtp.push(file.clone());
        Ok(file)
    };
    // A deformable colon moves: its centreline and wall are written per frame.
    let moving = tr.frames.iter().any(|f| !f.colon_nodes.is_empty());
    let (colon, surface) = if moving {
        (String::new(), String::new())
    } else {
        (
            put(format!("{name}_colon.vtp"), &colon_centreline(&tr.tube))?,
            put(
                format!("{name}_colon_surface.vtp"),
                &colon_surface(&tr.tube, 16, 0.01),
            )?,
        )
    };
    let mut pvd = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for (k, f) in tr.frames.iter().enumerate().step_by(stride.max(1)) {
        let (colon, surface) = if moving {
            let bad = || {
                anyhow::anyhow!(
                    "frame {k} (t = {} s): {} colon nodes, but the colon has {} vertices",
                    f.t,
                    f.colon_nodes.len(),
                    tr.tube.colon_indices().count()
                )
            };
            let line = moving_colon_centreline(&tr.tube, &f.colon_nodes).ok_or_else(bad)?;
            let wall = colon_surface(&tr.tube.moved(&f.colon_nodes).ok_or_else(bad)?, 16, 0.01);
            (
                put(format!("{name}_colon_{k:04}.vtp"), &line)?,
                put(format!("{name}_colon_surface_{k:04}.vtp"), &wall)?,
            )
        } else {
            (colon.clone(), surface.clone())
        };
        let scope = put(
            format!("{name}_scope_{k:04}.vtp"),
            &scope_frame(f, tr.scope_radius),
        )?;
        let forces = put(
            format!("{name}_forces_{k:04}.vtp"),
            &force_frame(f, force_scale, 1e-6),
        )?;
        for (part, file) in [(0, &colon), (1, &surface), (2, &scope), (3, &forces)] {
            let _ = writeln!(
                pvd,
                "    <DataSet timestep=\"{:.6}\" group=\"\" part=\"{part}\" file=\"{file}\"/>",
                f.t
            );
        }
    }
    pvd.push_str("  </Collection>\n</VTKFile>\n");
    let pvd_name = format!("{name}.pvd");
    std::fs::write(dir.join(&pvd_name), pvd)?;
    Ok(VtkSeries { pvd: pvd_name, vtp })
}
