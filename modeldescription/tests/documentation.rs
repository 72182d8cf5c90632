mod common;

use common::*;
use ves_modeldescription::documentation::{escape_html, variables_html_titled};
use ves_modeldescription::*;

#[test]
fn html_table_lists_every_variable() {
    let vars = table();
    let html = variables_html(&vars);
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(html.contains("<meta charset=\"utf-8\">"));
    assert!(html.ends_with("</html>\n"));
    assert_eq!(html.matches("<tr><td>").count(), vars.len());
    for h in [
        "Name",
        "Value reference",
        "Causality",
        "Variability",
        "Initial",
        "Type",
        "Start",
        "Unit",
        "Description",
    ] {
        assert!(html.contains(&format!("<th>{h}</th>")), "{h}");
    }
    assert!(html.contains(
        "<tr><td><code>mass</code></td><td class=\"num\">6</td><td>parameter</td><td>fixed</td>\
         <td>exact (default)</td><td>Real</td><td class=\"num\">0.25</td><td>kg</td><td>the mass</td></tr>"
    ), "{html}");
    assert!(
        html.contains("<td>&quot;straight colon&quot;</td>")
            || html.contains("&quot;straight colon&quot;")
    );
    // No external resources.
    assert!(!html.contains("http"));
    assert!(!html.contains("<script"));
}

#[test]
fn html_is_escaped() {
    let vars = table();
    let html = variables_html_titled("A <b> & 'c'", &vars);
    assert!(html.contains("<title>A &lt;b&gt; &amp; &#39;c&#39;</title>"));
    assert!(html.contains("Insertion depth &lt;x&gt; &amp; &quot;depth&quot;"));
    assert!(!html.contains("<x>"));
    assert_eq!(escape_html("<&>\"'"), "&lt;&amp;&gt;&quot;&#39;");
}
