//! VTK XML PolyData (`.vtp`) centrelines, as VMTK and 3D Slicer write them.
//!
//! Data arrays (VTK's "XML file formats"): `format="ascii"` (numbers separated by white space),
//! `format="binary"` (base64 of a header then the data; the header is one `header_type` word
//! with the byte count, or, with `compressor="vtkZLibDataCompressor"`, the words
//! `[blocks, block size, last block size, compressed size of each block]` and zlib blocks), and
//! `format="appended"` (the same header and data at the array's `offset` after the `_` of
//! `<AppendedData encoding="raw"|"base64">`). `byte_order` is honoured for every binary word.

use std::collections::BTreeMap;
use std::io::Read;

use base64::Engine as _;
use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

use super::{Anatomy, Problem};

/// The point-data array of the lumen radius (VMTK's name).
pub const RADIUS_ARRAY: &str = "MaximumInscribedSphereRadius";

#[derive(Debug, Default)]
struct DataArray {
    /// Enclosing section: `Points`, `PointData`, `Lines`, …
    section: String,
    attrs: BTreeMap<String, String>,
    text: String,
}

impl DataArray {
    fn attr(&self, k: &str) -> Option<&str> {
        self.attrs.get(k).map(String::as_str)
    }
    fn name(&self) -> &str {
        self.attr("Name").unwrap_or("")
    }
}

struct Doc {
    little_endian: bool,
    /// Bytes of a header word (4 for UInt32, 8 for UInt64).
    header_word: usize,
    compressed: bool,
    piece: BTreeMap<String, String>,
    arrays: Vec<DataArray>,
    /// Encoding and bytes after the `_` of `<AppendedData>`.
    appended: Option<(String, Vec<u8>)>,
}

fn attrs_of(e: &BytesStart) -> Result<BTreeMap<String, String>, Problem> {
    let mut m = BTreeMap::new();
    for a in e.attributes() {
        let a = a.map_err(|err| Problem::Parse(format!("XML attribute: {err}")))?;
        m.insert(a.key.as_ref().to_string(), a.value.to_string());
    }
    Ok(m)
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

/// The XML part (with the appended block cut out and closed), and the appended bytes.
fn split_appended(bytes: &[u8]) -> Result<(Vec<u8>, Option<Vec<u8>>), Problem> {
    let Some(start) = find(bytes, b"<AppendedData") else {
        return Ok((bytes.to_vec(), None));
    };
    let gt = find(&bytes[start..], b">")
        .map(|k| start + k)
        .ok_or_else(|| Problem::Parse("unterminated <AppendedData> tag".into()))?;
    let us = find(&bytes[gt..], b"_")
        .map(|k| gt + k)
        .ok_or_else(|| Problem::Parse("<AppendedData> without the `_` marker".into()))?;
    // The data run to the last `</AppendedData>` (raw data may contain any byte).
    let end = bytes
        .windows(b"</AppendedData>".len())
        .rposition(|w| w == b"</AppendedData>")
        .filter(|&e| e > us)
        .ok_or_else(|| Problem::Parse("<AppendedData> is not closed".into()))?;
    let mut xml = bytes[..=gt].to_vec();
    xml.extend_from_slice(b"</AppendedData></VTKFile>");
    Ok((xml, Some(bytes[us + 1..end].to_vec())))
}

fn read_doc(bytes: &[u8]) -> Result<Doc, Problem> {
    let (xml, appended) = split_appended(bytes)?;
    let mut r = Reader::from_reader(xml.as_slice());
    let mut stack: Vec<String> = Vec::new();
    let mut doc = Doc {
        little_endian: true,
        header_word: 4,
        compressed: false,
        piece: BTreeMap::new(),
        arrays: Vec::new(),
        appended: None,
    };
    let mut seen_root = false;
    let mut pieces = 0;
    let mut current: Option<DataArray> = None;
    let mut encoding = None;
    loop {
        let ev = r
            .read_event()
            .map_err(|e| Problem::Parse(format!("XML at byte {}: {e}", r.buffer_position())))?;
        let (e, empty) = match &ev {
            Event::Start(e) => (Some(e), false),
            Event::Empty(e) => (Some(e), true),
            _ => (None, false),
        };
        if let Some(e) = e {
            let name = e.local_name().as_ref().to_string();
            let a = attrs_of(e)?;
            match name.as_str() {
                "VTKFile" => {
                    seen_root = true;
                    if let Some(t) = a.get("type").filter(|t| *t != "PolyData") {
                        return Err(Problem::Unsupported(format!(
                            "VTKFile type=\"{t}\" (a centreline is PolyData)"
                        )));
                    }
                    doc.little_endian = match a.get("byte_order").map(String::as_str) {
                        None | Some("LittleEndian") => true,
                        Some("BigEndian") => false,
                        Some(o) => return Err(Problem::Unsupported(format!("byte_order=\"{o}\""))),
                    };
                    doc.header_word = match a.get("header_type").map(String::as_str) {
                        None | Some("UInt32") => 4,
                        Some("UInt64") => 8,
                        Some(h) => {
                            return Err(Problem::Unsupported(format!(
                                "header_type=\"{h}\" (UInt32 or UInt64)"
                            )))
                        }
                    };
                    doc.compressed = match a.get("compressor").map(String::as_str) {
                        None | Some("") => false,
                        Some("vtkZLibDataCompressor") => true,
                        Some(c) => {
                            return Err(Problem::Unsupported(format!(
                                "compressor=\"{c}\" (vtkZLibDataCompressor only)"
                            )))
                        }
                    };
                }
                "Piece" => {
                    pieces += 1;
                    if pieces == 1 {
                        doc.piece = a.clone();
                    }
                }
                "DataArray" if pieces == 1 => {
                    let arr = DataArray {
                        section: stack.last().cloned().unwrap_or_default(),
                        attrs: a.clone(),
                        text: String::new(),
                    };
                    if empty {
                        doc.arrays.push(arr);
                    } else {
                        current = Some(arr);
                    }
                }
                "AppendedData" => {
                    encoding = Some(a.get("encoding").cloned().unwrap_or_else(|| "raw".into()));
                }
                _ => {}
            }
            if !empty {
                stack.push(name);
            }
            continue;
        }
        match ev {
            // Only the array's own text: VTK nests <InformationKey> elements (component
            // ranges) inside a DataArray.
            Event::Text(t) if stack.last().is_some_and(|n| n == "DataArray") => {
                if let Some(c) = &mut current {
                    c.text.push_str(&t);
                }
            }
            Event::CData(t) if stack.last().is_some_and(|n| n == "DataArray") => {
                if let Some(c) = &mut current {
                    c.text.push_str(&t);
                }
            }
            Event::End(_) => {
                let name = stack.pop().unwrap_or_default();
                if name == "DataArray" {
                    if let Some(c) = current.take() {
                        doc.arrays.push(c);
                    }
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if !seen_root {
        return Err(Problem::Parse(
            "no <VTKFile> element (not a VTK XML file)".into(),
        ));
    }
    if pieces == 0 {
        return Err(Problem::Parse("no <PolyData><Piece> element".into()));
    }
    if let Some(data) = appended {
        doc.appended = Some((encoding.unwrap_or_else(|| "raw".into()), data));
    }
    Ok(doc)
}

/// A numeric array's values (as f64; integer arrays are exact below 2⁵³).
fn values(doc: &Doc, a: &DataArray, offsets: &[usize]) -> Result<Vec<f64>, Problem> {
    let ty = a.attr("type").unwrap_or("");
    let what = || format!("array {:?} ({ty})", a.name());
    let format = a.attr("format").unwrap_or("ascii");
    if format == "ascii" {
        return a
            .text
            .split_ascii_whitespace()
            .enumerate()
            .map(|(k, t)| {
                t.parse::<f64>().map_err(|_| {
                    Problem::Parse(format!("{}: value {k} {t:?} is not a number", what()))
                })
            })
            .collect();
    }
    let width = match ty {
        "Int8" | "UInt8" => 1,
        "Int16" | "UInt16" => 2,
        "Int32" | "UInt32" | "Float32" => 4,
        "Int64" | "UInt64" | "Float64" => 8,
        _ => {
            return Err(Problem::Unsupported(format!(
                "{}: data type {ty:?} in binary form",
                what()
            )))
        }
    };
    let raw = match format {
        "binary" => decode_base64(doc, a.text.as_bytes()),
        "appended" => {
            let (enc, data) = doc.appended.as_ref().ok_or_else(|| {
                Problem::Parse(format!(
                    "{}: format=\"appended\" but no <AppendedData>",
                    what()
                ))
            })?;
            let off: usize = a
                .attr("offset")
                .and_then(|o| o.trim().parse().ok())
                .ok_or_else(|| Problem::Parse(format!("{}: appended without an offset", what())))?;
            if off > data.len() {
                return Err(Problem::Parse(format!(
                    "{}: offset {off} beyond the {} bytes of appended data",
                    what(),
                    data.len()
                )));
            }
            match enc.as_str() {
                "raw" => decode_raw(doc, &data[off..]),
                "base64" => {
                    // The array's base64 runs to the next array's offset.
                    let end = offsets
                        .iter()
                        .copied()
                        .filter(|&o| o > off)
                        .min()
                        .unwrap_or(data.len())
                        .min(data.len());
                    decode_base64(doc, &data[off..end])
                }
                e => Err(Problem::Unsupported(format!(
                    "AppendedData encoding=\"{e}\""
                ))),
            }
        }
        f => Err(Problem::Unsupported(format!("{}: format=\"{f}\"", what()))),
    }
    .map_err(|p| match p {
        Problem::Parse(m) => Problem::Parse(format!("{}: {m}", what())),
        other => other,
    })?;
    if raw.len() % width != 0 {
        return Err(Problem::Parse(format!(
            "{}: {} bytes is not a whole number of {width}-byte values",
            what(),
            raw.len()
        )));
    }
    let le = doc.little_endian;
    Ok(raw
        .chunks_exact(width)
        .map(|c| {
            let mut b = [0u8; 8];
            b[..width].copy_from_slice(c);
            if !le {
                b[..width].reverse();
            }
            let u = u64::from_le_bytes(b);
            match ty {
                "Float32" => f64::from(f32::from_bits(u as u32)),
                "Float64" => f64::from_bits(u),
                "Int8" => f64::from(u as u8 as i8),
                "Int16" => f64::from(u as u16 as i16),
                "Int32" => f64::from(u as u32 as i32),
                "Int64" => (u as i64) as f64,
                _ => u as f64,
            }
        })
        .collect())
}

/// A header word at `k` of `b`.
fn word(doc: &Doc, b: &[u8], k: usize) -> Result<u64, Problem> {
    let w = doc.header_word;
    let s = b
        .get(k * w..(k + 1) * w)
        .ok_or_else(|| Problem::Parse("data header is cut short".into()))?;
    let mut a = [0u8; 8];
    a[..w].copy_from_slice(s);
    if !doc.little_endian {
        a[..w].reverse();
    }
    Ok(u64::from_le_bytes(a))
}

fn to_usize(v: u64) -> Result<usize, Problem> {
    usize::try_from(v).map_err(|_| Problem::Parse(format!("size {v} in a data header")))
}

/// Words of the header of a compressed array (`3 + blocks`), from its first word.
fn compressed_header_words(doc: &Doc, b: &[u8]) -> Result<usize, Problem> {
    let n = to_usize(word(doc, b, 0)?)?;
    n.checked_add(3)
        .filter(|&w| w < (1 << 40))
        .ok_or_else(|| Problem::Parse(format!("{n} compressed blocks in a data header")))
}

/// Inflates the zlib blocks after a compressed header `h` (read from `hb`), data `body`.
fn inflate(doc: &Doc, hb: &[u8], body: &[u8]) -> Result<Vec<u8>, Problem> {
    let n = to_usize(word(doc, hb, 0)?)?;
    let block = to_usize(word(doc, hb, 1)?)?;
    let last = to_usize(word(doc, hb, 2)?)?;
    let mut out = Vec::new();
    let mut at = 0usize;
    for k in 0..n {
        let c = to_usize(word(doc, hb, 3 + k)?)?;
        let src = body
            .get(at..at.saturating_add(c))
            .ok_or_else(|| Problem::Parse(format!("compressed block {k} is cut short")))?;
        at += c;
        let want = if k + 1 == n && last != 0 { last } else { block };
        let mut buf = Vec::with_capacity(want);
        flate2::read::ZlibDecoder::new(src)
            .take(want as u64 + 1)
            .read_to_end(&mut buf)
            .map_err(|e| Problem::Parse(format!("zlib block {k}: {e}")))?;
        if buf.len() != want {
            return Err(Problem::Parse(format!(
                "zlib block {k} inflates to {} bytes, the header says {want}",
                buf.len()
            )));
        }
        out.extend_from_slice(&buf);
    }
    Ok(out)
}

/// Raw appended data at an array's offset.
fn decode_raw(doc: &Doc, b: &[u8]) -> Result<Vec<u8>, Problem> {
    let w = doc.header_word;
    if doc.compressed {
        let hw = compressed_header_words(doc, b)?;
        let hl = hw.saturating_mul(w);
        let hb = b
            .get(..hl)
            .ok_or_else(|| Problem::Parse("data header is cut short".into()))?;
        inflate(doc, hb, &b[hl..])
    } else {
        let n = to_usize(word(doc, b, 0)?)?;
        b.get(w..w.saturating_add(n))
            .map(<[u8]>::to_vec)
            .ok_or_else(|| Problem::Parse(format!("{n} data bytes announced, fewer present")))
    }
}

fn b64(s: &[u8]) -> Result<Vec<u8>, Problem> {
    base64::engine::general_purpose::STANDARD
        .decode(s)
        .map_err(|e| Problem::Parse(format!("base64: {e}")))
}

/// Characters of the base64 encoding of `n` bytes (padded).
fn b64_len(n: usize) -> usize {
    n.div_ceil(3) * 4
}

/// Base64 data: the header and the data encoded apart (as VTK writes them) or together.
fn decode_base64(doc: &Doc, text: &[u8]) -> Result<Vec<u8>, Problem> {
    let s: Vec<u8> = text
        .iter()
        .copied()
        .filter(|c| !c.is_ascii_whitespace())
        .collect();
    let w = doc.header_word;
    let first = b64(s
        .get(..b64_len(w))
        .ok_or_else(|| Problem::Parse("base64 data shorter than its header".into()))?)?;
    if doc.compressed {
        let hl = compressed_header_words(doc, &first)? * w;
        let hc = b64_len(hl);
        let head = s
            .get(..hc)
            .ok_or_else(|| Problem::Parse("base64 data shorter than its header".into()))?;
        let hb = b64(head)?;
        if let Ok(body) = b64(&s[hc..]) {
            if let Ok(out) = inflate(doc, &hb, &body) {
                return Ok(out);
            }
        }
        let all = b64(&s)?;
        inflate(doc, &all[..hl.min(all.len())], all.get(hl..).unwrap_or(&[]))
    } else {
        let n = to_usize(word(doc, &first, 0)?)?;
        if let Ok(body) = b64(&s[b64_len(w)..]) {
            if body.len() == n {
                return Ok(body);
            }
        }
        let all = b64(&s)?;
        all.get(w..w.saturating_add(n))
            .map(<[u8]>::to_vec)
            .ok_or_else(|| Problem::Parse(format!("{n} data bytes announced, fewer present")))
    }
}

/// Points (in file order along the longest line) and radii, in file units.
pub(super) fn parse(bytes: &[u8]) -> Result<Anatomy, Problem> {
    let doc = read_doc(bytes)?;
    let offsets: Vec<usize> = doc
        .arrays
        .iter()
        .filter_map(|a| a.attr("offset").and_then(|o| o.trim().parse().ok()))
        .collect();
    let n_points: usize = doc
        .piece
        .get("NumberOfPoints")
        .and_then(|v| v.trim().parse().ok())
        .ok_or_else(|| Problem::Parse("<Piece> without NumberOfPoints".into()))?;
    let pts_arr = doc
        .arrays
        .iter()
        .find(|a| a.section == "Points")
        .ok_or_else(|| Problem::Parse("no <Points> data array".into()))?;
    if pts_arr.attr("NumberOfComponents").unwrap_or("1").trim() != "3" {
        return Err(Problem::Parse(
            "the <Points> array does not have 3 components".into(),
        ));
    }
    let xyz = values(&doc, pts_arr, &offsets)?;
    if xyz.len() != 3 * n_points {
        return Err(Problem::Parse(format!(
            "<Points> holds {} values, NumberOfPoints = {n_points} needs {}",
            xyz.len(),
            3 * n_points
        )));
    }
    let Some(r_arr) = doc
        .arrays
        .iter()
        .find(|a| a.section == "PointData" && a.name() == RADIUS_ARRAY)
    else {
        let present: Vec<&str> = doc
            .arrays
            .iter()
            .filter(|a| a.section == "PointData")
            .map(DataArray::name)
            .collect();
        return Err(Problem::NoRadius(format!(
            "no point-data array \"{RADIUS_ARRAY}\" (point-data arrays present: {present:?})"
        )));
    };
    let r = values(&doc, r_arr, &offsets)?;
    if r.len() != n_points {
        return Err(Problem::Parse(format!(
            "\"{RADIUS_ARRAY}\" holds {} values for {n_points} points",
            r.len()
        )));
    }
    // Point order: the longest line (cell) of <Lines>; all points in order if there is none.
    let n_lines: usize = doc
        .piece
        .get("NumberOfLines")
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or(0);
    let order: Vec<usize> = if n_lines == 0 {
        (0..n_points).collect()
    } else {
        let get = |name: &str| {
            doc.arrays
                .iter()
                .find(|a| a.section == "Lines" && a.name() == name)
                .ok_or_else(|| Problem::Parse(format!("<Lines> without the {name:?} array")))
        };
        let conn = values(&doc, get("connectivity")?, &offsets)?;
        let offs = values(&doc, get("offsets")?, &offsets)?;
        if offs.len() != n_lines {
            return Err(Problem::Parse(format!(
                "<Lines> \"offsets\" holds {} values for NumberOfLines = {n_lines}",
                offs.len()
            )));
        }
        let mut best = (0usize, 0usize);
        let mut start = 0usize;
        for (k, &o) in offs.iter().enumerate() {
            let end = o as usize;
            if o < 0.0 || end < start || end > conn.len() {
                return Err(Problem::Parse(format!(
                    "<Lines> offset {k} = {o} is out of order or beyond the {} connectivity \
                     entries",
                    conn.len()
                )));
            }
            if end - start > best.1 - best.0 {
                best = (start, end);
            }
            start = end;
        }
        conn[best.0..best.1]
            .iter()
            .enumerate()
            .map(|(k, &c)| {
                if c >= 0.0 && (c as usize) < n_points {
                    Ok(c as usize)
                } else {
                    Err(Problem::Parse(format!(
                        "<Lines> connectivity entry {} = {c} is not a point index < {n_points}",
                        best.0 + k
                    )))
                }
            })
            .collect::<Result<_, _>>()?
    };
    Ok(Anatomy {
        points: order
            .iter()
            .map(|&i| [xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]])
            .collect(),
        radius: order.iter().map(|&i| r[i]).collect(),
    })
}

/// An ASCII VTK XML PolyData file: Float64 points, the radius array and one line through all
/// points in order (numbers in their shortest round-trip form).
pub(super) fn write_ascii(a: &Anatomy) -> String {
    let n = a.points.len();
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str(
        "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" \
         header_type=\"UInt64\">\n  <PolyData>\n",
    );
    s.push_str(&format!(
        "    <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"0\" NumberOfLines=\"1\" \
         NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n"
    ));
    s.push_str(&format!(
        "      <PointData Scalars=\"{RADIUS_ARRAY}\">\n        <DataArray type=\"Float64\" \
         Name=\"{RADIUS_ARRAY}\" format=\"ascii\">\n"
    ));
    for r in &a.radius {
        s.push_str(&format!("          {r}\n"));
    }
    s.push_str("        </DataArray>\n      </PointData>\n");
    s.push_str(
        "      <Points>\n        <DataArray type=\"Float64\" Name=\"Points\" \
         NumberOfComponents=\"3\" format=\"ascii\">\n",
    );
    for p in &a.points {
        s.push_str(&format!("          {} {} {}\n", p[0], p[1], p[2]));
    }
    s.push_str("        </DataArray>\n      </Points>\n");
    s.push_str(
        "      <Lines>\n        <DataArray type=\"Int64\" Name=\"connectivity\" \
         format=\"ascii\">\n          ",
    );
    let conn: Vec<String> = (0..n).map(|k| k.to_string()).collect();
    s.push_str(&conn.join(" "));
    s.push_str(&format!(
        "\n        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" \
         format=\"ascii\">\n          {n}\n        </DataArray>\n      </Lines>\n"
    ));
    s.push_str("    </Piece>\n  </PolyData>\n</VTKFile>\n");
    s
}
