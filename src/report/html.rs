//! The building blocks of floatsim's pages (`report.html`, `sweep.html`): the document's head,
//! text escaped with `code` spans, a figure with its PNG and SVG, a Markdown cell.

use std::fmt::Write as _;

use crate::report::plots::FigureInfo;

/// The style every page shares: fonts, tables, figures shown 1000 px wide, warnings.
pub const STYLE: &str = "body{font-family:sans-serif;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}\
td,th{border:1px solid #ccc;padding:4px 8px;text-align:left;vertical-align:top}th{background:#f3f3f3}\
.warn{color:#b00020;font-weight:bold}.ok{color:#1b6e20}\
figure{margin:1.2em 0}figure img{width:1000px;max-width:100%;border:1px solid #ddd}figcaption{font-size:92%;color:#444}\
code{background:#f3f3f3;padding:0 3px}";

/// The opening of a page titled `title` (plain text), with [`STYLE`] and then `style`, up to
/// and including its `<h1>`.
pub fn head(title: &str, style: &str) -> String {
    let title = text(title);
    format!(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>{title}</title><style>{STYLE}{style}</style></head><body>\n<h1>{title}</h1>\n"
    )
}

/// HTML-escaped text, with `code` spans (between backticks) as `<code>`: no literal backticks.
pub fn text(s: &str) -> String {
    let escaped = s
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;");
    let mut out = String::new();
    for (i, part) in escaped.split('`').enumerate() {
        if i % 2 == 1 {
            let _ = write!(out, "<code>{part}</code>");
        } else {
            out.push_str(part);
        }
    }
    out
}

/// A Markdown table cell's text.
pub fn md_cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// A figure in `dir` (relative to the page, "" or ending in `/`), shown 1000 px wide; a click
/// opens the PNG at full size; its title as the caption, the SVG beside it.
pub fn figure(dir: &str, f: &FigureInfo) -> String {
    format!(
        "<figure><a href=\"{dir}{png}\"><img src=\"{dir}{png}\" alt=\"{title}\"></a>\
         <figcaption>{title} · <a href=\"{dir}{png}\">PNG</a> · <a href=\"{dir}{svg}\">SVG</a></figcaption></figure>\n",
        png = f.png,
        svg = f.svg,
        title = text(&f.title)
    )
}

/// The same figure in Markdown.
pub fn figure_md(dir: &str, f: &FigureInfo) -> String {
    format!("![{}]({dir}{})\n\n", md_cell(&f.title), f.png)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn code_spans_become_code_and_markup_is_escaped() {
        assert_eq!(
            text("run `floatsim run` <now> & then"),
            "run <code>floatsim run</code> &lt;now&gt; &amp; then"
        );
        assert!(!text("a `b` c").contains('`'));
    }
}
