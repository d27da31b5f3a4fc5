//! Small HTML building blocks shared by the reports: escaping, number
//! formatting, tables, figure cards, the page shell and safe JSON embedding.

use std::fmt::Write as _;

/// The page style, shared by both reports.
pub const CSS: &str = include_str!("../assets/report.css");
/// Writes element positions into `data-rect` attributes (for the browser test)
/// and nothing else; shared by both reports.
pub const LAYOUT_JS: &str = include_str!("../assets/layout.js");

/// Escape text for HTML element content and attribute values.
pub fn esc(s: &str) -> String {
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

/// A number for a table: 4 significant digits, scientific when very small or large.
pub fn num(x: f64) -> String {
    if x.is_nan() {
        return "NaN".into();
    }
    if x.is_infinite() {
        return if x > 0.0 {
            "∞".into()
        } else {
            "−∞".into()
        };
    }
    let a = x.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{x:.3e}")
    } else {
        let digits = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.digits$}")
    }
}

/// An optional number, `—` when absent.
pub fn opt_num(x: Option<f64>) -> String {
    x.map_or_else(|| "—".into(), num)
}

/// A two-column key/value table (values are already HTML).
pub fn kv_table(id: &str, rows: &[(&str, String)]) -> String {
    let mut s = format!("<table class=\"kv\" id=\"{}\">", esc(id));
    for (k, v) in rows {
        let _ = write!(s, "<tr><th>{}</th><td>{v}</td></tr>", esc(k));
    }
    s.push_str("</table>");
    s
}

/// A table with a header row (cells are already HTML).
pub fn grid_table(id: &str, header: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = format!("<table class=\"grid\" id=\"{}\"><thead><tr>", esc(id));
    for h in header {
        let _ = write!(s, "<th>{}</th>", esc(h));
    }
    s.push_str("</tr></thead><tbody>");
    for r in rows {
        s.push_str("<tr>");
        for c in r {
            let _ = write!(s, "<td>{c}</td>");
        }
        s.push_str("</tr>");
    }
    s.push_str("</tbody></table>");
    s
}

/// A figure card holding an inline SVG (or an error note when the plot failed).
pub fn figure(id: &str, svg: Result<String, String>) -> String {
    match svg {
        Ok(svg) => format!(
            "<div class=\"card figure\" id=\"{}\">{}</div>",
            esc(id),
            strip_xml_decl(&svg)
        ),
        Err(e) => format!(
            "<div class=\"card figure failed\" id=\"{}\"><p class=\"warn\">plot unavailable: {}</p></div>",
            esc(id),
            esc(&e)
        ),
    }
}

/// Inline SVG must not carry an XML declaration.
fn strip_xml_decl(svg: &str) -> &str {
    match (svg.starts_with("<?xml"), svg.find("?>")) {
        (true, Some(end)) => svg[end + 2..].trim_start(),
        _ => svg,
    }
}

/// JSON for a `<script type="application/json">` element: `<` is written as
/// `\u003c` so no string in the data can close the element.
pub fn embed_json(v: &serde_json::Value) -> String {
    v.to_string().replace('<', "\\u003c")
}

/// The page shell: title, style, body and trailing scripts.
pub fn page(title: &str, body: &str, scripts: &[&str]) -> String {
    page_styled(title, body, &[], scripts)
}

/// [`page`] with more style sheets after the shared one (a library's).
pub fn page_styled(title: &str, body: &str, styles: &[&str], scripts: &[&str]) -> String {
    let mut s = String::with_capacity(body.len() + CSS.len() + 4096);
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\
         <title>{}</title><style>{CSS}</style>",
        esc(title)
    );
    for css in styles {
        let _ = write!(s, "<style>{css}</style>");
    }
    let _ = write!(s, "</head><body>\n{body}\n");
    for js in scripts {
        let _ = writeln!(s, "<script>{js}</script>");
    }
    s.push_str("</body></html>\n");
    s
}

/// Keep at most about `max` evenly spaced indices of `0..n` (first and last included).
pub fn decimate_indices(n: usize, max: usize) -> Vec<usize> {
    if n <= max.max(2) {
        return (0..n).collect();
    }
    let stride = n.div_ceil(max.max(2) - 1);
    let mut idx: Vec<usize> = (0..n).step_by(stride).collect();
    if idx.last() != Some(&(n - 1)) {
        idx.push(n - 1);
    }
    idx
}

/// Round for embedding (keeps the page small; 1e-5 m and 1e-5 rad are far below what is drawn).
pub fn round5(x: f64) -> f64 {
    (x * 1e5).round() / 1e5
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_and_embedding_cannot_break_out() {
        assert_eq!(
            esc("<a href=\"x\">&'"),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;"
        );
        let v = serde_json::json!({ "label": "</script><script>alert(1)</script>" });
        let e = embed_json(&v);
        assert!(!e.contains('<'));
        let back: serde_json::Value = serde_json::from_str(&e).unwrap();
        assert_eq!(back, v);
    }

    #[test]
    fn numbers_are_readable() {
        assert_eq!(num(0.0), "0");
        assert_eq!(num(1234.5678), "1235");
        assert_eq!(num(0.0123456), "0.01235");
        assert_eq!(num(3.0), "3.000");
        assert_eq!(num(1e-10), "1.000e-10");
        assert_eq!(num(f64::NAN), "NaN");
    }

    #[test]
    fn decimation_keeps_ends_and_bound() {
        for n in [0, 1, 2, 5, 100, 1001, 100_000] {
            let idx = decimate_indices(n, 50);
            assert!(idx.len() <= 51, "n={n} len={}", idx.len());
            // Short series are kept whole; long ones use at least half the budget.
            if n <= 50 {
                assert_eq!(idx.len(), n);
            } else {
                assert!(idx.len() >= 25, "n={n} len={}", idx.len());
            }
            if n > 0 {
                assert_eq!(idx[0], 0);
                assert_eq!(*idx.last().unwrap(), n - 1);
            }
            assert!(idx.windows(2).all(|w| w[0] < w[1]));
        }
    }
}
