//! The report page, `report.html`: the template (`assets/report/`) with its style, the
//! vendored uPlot and the page's data inlined, one self-contained file. Made by `armhand
//! report` from a run folder and by `armhand run --report` from the run's own texts.

use crate::report_files::{self, PageData};
use crate::Failure;

/// The page's file name.
pub const FILE: &str = "report.html";

const UPLOT_JS: &str = include_str!("../assets/uplot/uPlot.iife.min.js");
const UPLOT_CSS: &str = include_str!("../assets/uplot/uPlot.min.css");
const UPLOT_LICENSE: &str = include_str!("../assets/uplot/LICENSE");
const PAGE_HTML: &str = include_str!("../assets/report/page.html");
const PAGE_CSS: &str = include_str!("../assets/report/page.css");
const PAGE_JS: &str = include_str!("../assets/report/page.js");

/// The report of a run from the texts of its `run.csv` and `summary.json` (and of its
/// `hysteresis.svg`, if it drew one), for `armhand run --report`.
pub fn run_report(
    csv: &str,
    summary: &str,
    hysteresis_svg: Option<&str>,
) -> Result<String, Failure> {
    let mut page = report_files::run_page(csv, summary, None)?;
    page.hysteresis_svg = hysteresis_svg.map(report_files::hysteresis_image);
    Ok(html(&page))
}

/// The page: the template with the style, the scripts and the data inlined.
pub fn html(page: &PageData) -> String {
    let data = serde_json::to_string(page).expect("the page data serializes");
    // Inside <script>, `</script>` (or any `<`) in a string would end the element: JSON
    // allows `<` written as \u003c in strings, and `<` appears nowhere else in JSON.
    let data = data.replace('<', "\\u003c");
    let licence = UPLOT_LICENSE.replace("*/", "* /");
    let title = escape(&format!("armhand report — scenario “{}”", page.name));
    let mut out =
        String::with_capacity(PAGE_HTML.len() + UPLOT_JS.len() + PAGE_JS.len() + data.len() + 4096);
    // The template has the markers, in this order, each on its own.
    let parts: [(&str, &str); 5] = [
        ("<!--TITLE-->", &title),
        ("/*STYLE*/", &format!("{UPLOT_CSS}\n{PAGE_CSS}")),
        ("/*DATA*/", &data),
        (
            "/*UPLOT*/",
            &format!("/* uPlot 1.6.32, vendored from the npm registry.\n{licence}*/\n{UPLOT_JS}"),
        ),
        ("/*PAGE*/", PAGE_JS),
    ];
    let mut rest = PAGE_HTML;
    for (marker, with) in parts {
        let (before, after) = rest
            .split_once(marker)
            .expect("the page template has every marker");
        out.push_str(before);
        out.push_str(with);
        rest = after;
    }
    out.push_str(rest);
    out
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}
