//! JSON centrelines: `{"units": "mm", "points": [[x, y, z], ...], "radius": [r, ...]}`.

use serde::{Deserialize, Serialize};

use super::{Anatomy, Problem, Units};

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct File {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    units: Option<Units>,
    points: Vec<[f64; 3]>,
    #[serde(default)]
    radius: Option<Vec<f64>>,
}

/// The anatomy in file units and the file's own units, if it says.
pub(super) fn parse(bytes: &[u8]) -> Result<(Anatomy, Option<Units>), Problem> {
    let f: File = serde_json::from_slice(bytes).map_err(|e| {
        Problem::Parse(format!(
            "{e} (expected {{\"units\": \"m\"|\"mm\", \"points\": [[x, y, z], ...], \
             \"radius\": [r, ...]}})"
        ))
    })?;
    let Some(radius) = f.radius else {
        return Err(Problem::NoRadius(
            "no \"radius\" array (one lumen radius per point)".into(),
        ));
    };
    if radius.len() != f.points.len() {
        return Err(Problem::Parse(format!(
            "{} points but {} radii in \"radius\"",
            f.points.len(),
            radius.len()
        )));
    }
    Ok((
        Anatomy {
            points: f.points,
            radius,
        },
        f.units,
    ))
}

/// The JSON document (numbers round-trip exactly).
pub(super) fn write(a: &Anatomy, units: Units) -> String {
    let f = File {
        units: Some(units),
        points: a.points.clone(),
        radius: Some(a.radius.clone()),
    };
    let mut s = serde_json::to_string(&f).expect("finite numbers serialize");
    s.push('\n');
    s
}
