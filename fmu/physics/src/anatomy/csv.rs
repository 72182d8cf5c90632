//! CSV centrelines: a header naming `x`, `y`, `z` and `r` (or `radius`) in any order.

use super::{Anatomy, Problem};

/// Reads the columns x, y, z, r (or radius) by the header's names; other columns are ignored.
pub(super) fn parse(bytes: &[u8]) -> Result<Anatomy, Problem> {
    let text =
        std::str::from_utf8(bytes).map_err(|e| Problem::Parse(format!("not UTF-8 text: {e}")))?;
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(k, l)| (k + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((_, header)) = lines.next() else {
        return Err(Problem::Parse("empty file (no header row)".into()));
    };
    let sep = [',', ';', '\t']
        .into_iter()
        .find(|c| header.contains(*c))
        .unwrap_or(',');
    let names: Vec<String> = header
        .split(sep)
        .map(|h| h.trim().trim_matches('"').trim().to_ascii_lowercase())
        .collect();
    let col = |want: &[&str]| names.iter().position(|n| want.contains(&n.as_str()));
    let mut idx = [0usize; 3];
    for (c, name) in ["x", "y", "z"].iter().enumerate() {
        idx[c] = col(&[name]).ok_or_else(|| {
            Problem::Parse(format!(
                "no column `{name}` in the header (columns: {names:?}; expected x, y, z, r)"
            ))
        })?;
    }
    let ir = col(&["r", "radius"]).ok_or_else(|| {
        Problem::NoRadius(format!(
            "no column `r` or `radius` in the header (columns: {names:?})"
        ))
    })?;
    let mut a = Anatomy {
        points: Vec::new(),
        radius: Vec::new(),
    };
    for (line, row) in lines {
        let cells: Vec<&str> = row.split(sep).map(str::trim).collect();
        let get = |i: usize, name: &str| -> Result<f64, Problem> {
            let cell = cells.get(i).ok_or_else(|| {
                Problem::Parse(format!(
                    "line {line}: {} cell(s), no column `{name}`",
                    cells.len()
                ))
            })?;
            cell.trim_matches('"').parse::<f64>().map_err(|_| {
                Problem::Parse(format!(
                    "line {line}, column `{name}`: {cell:?} is not a number"
                ))
            })
        };
        a.points
            .push([get(idx[0], "x")?, get(idx[1], "y")?, get(idx[2], "z")?]);
        a.radius.push(get(ir, "r")?);
    }
    Ok(a)
}

/// `x,y,z,r` with the shortest round-trip representation of each number.
pub(super) fn write(a: &Anatomy) -> String {
    let mut s = String::from("x,y,z,r\n");
    for (p, r) in a.points.iter().zip(&a.radius) {
        s.push_str(&format!("{},{},{},{}\n", p[0], p[1], p[2], r));
    }
    s
}
