//! Human-readable documentation generated from the variable table
//! (the FMU packaging puts it in `documentation/index.html`).

use std::fmt::Write as _;

use crate::table::{VarSpec, VarType};
use crate::write::format_f64;

/// Escapes text for HTML element content and `"`-quoted attribute values.
pub fn escape_html(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

fn float(x: Option<f64>) -> String {
    x.map(|v| format_f64(v).unwrap_or_else(|| v.to_string()))
        .unwrap_or_default()
}

/// The start of a variables page: doctype, head with the inline style, `<body>` and the
/// `<h1>` heading `title` (escaped).
pub(crate) fn page_head(title: &str) -> String {
    let title = escape_html(title);
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    let _ = writeln!(h, "<title>{title}</title>");
    h.push_str(
        "<style>\n\
         body { font-family: sans-serif; margin: 2em; }\n\
         table { border-collapse: collapse; }\n\
         th, td { border: 1px solid #999; padding: 0.25em 0.5em; text-align: left; vertical-align: top; }\n\
         th { background: #eee; }\n\
         td.num { text-align: right; font-family: monospace; }\n\
         </style>\n</head>\n<body>\n",
    );
    let _ = writeln!(h, "<h1>{title}</h1>");
    h
}

/// A self-contained HTML page (inline CSS, no scripts or external resources) with one
/// table row per variable: name, value reference, causality, variability, initial
/// (the explicit value, or the FMI default marked "(default)"), type, start, unit and
/// description. All table content is HTML-escaped.
pub fn variables_html(vars: &[VarSpec]) -> String {
    variables_html_titled("Model variables", vars)
}

/// [`variables_html`] with a custom page title / heading.
pub fn variables_html_titled(title: &str, vars: &[VarSpec]) -> String {
    let mut h = page_head(title);
    h.push_str(
        "<table>\n<thead>\n<tr><th>Name</th><th>Value reference</th><th>Causality</th>\
         <th>Variability</th><th>Initial</th><th>Type</th><th>Start</th><th>Unit</th>\
         <th>Description</th></tr>\n</thead>\n<tbody>\n",
    );
    for v in vars {
        let initial = match (v.initial, v.effective_initial()) {
            (Some(i), _) => i.as_str().to_owned(),
            (None, Some(i)) => format!("{i} (default)"),
            (None, None) => String::new(),
        };
        let (start, unit) = match &v.ty {
            VarType::Real { start, unit, .. } => (float(*start), unit.clone().unwrap_or_default()),
            VarType::Integer { start, .. } => (
                start.map(|s| s.to_string()).unwrap_or_default(),
                String::new(),
            ),
            VarType::Boolean { start } => (
                start.map(|s| s.to_string()).unwrap_or_default(),
                String::new(),
            ),
            VarType::String { start } => (
                start
                    .as_ref()
                    .map(|s| format!("\"{s}\""))
                    .unwrap_or_default(),
                String::new(),
            ),
        };
        let _ = writeln!(
            h,
            "<tr><td><code>{}</code></td><td class=\"num\">{}</td><td>{}</td><td>{}</td>\
             <td>{}</td><td>{}</td><td class=\"num\">{}</td><td>{}</td><td>{}</td></tr>",
            escape_html(&v.name),
            v.value_reference,
            v.causality,
            v.variability,
            escape_html(&initial),
            v.ty.base_type(),
            escape_html(&start),
            escape_html(&unit),
            escape_html(&v.description),
        );
    }
    h.push_str("</tbody>\n</table>\n</body>\n</html>\n");
    h
}
