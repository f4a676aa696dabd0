//! The report page as one HTML string: header facts, the tables of
//! [`crate::eval::report`] (the same cells as the terminal table), the charts of
//! [`super::svg`], and the thumbnails as `data:` URIs.
//!
//! Everything is inline, so the file can be mailed or archived alone; a
//! Content-Security-Policy forbids any load that is not inline, so a stray
//! external reference shows up as a console error instead of a silent fetch. A
//! tiny inline script checks that every picture decoded and says so in
//! `#report-check` (what the browser test reads).

use std::fmt::Write as _;

use base64::Engine as _;

use super::thumbnails::{describe, Thumbnail};
use crate::eval::failures;
use crate::eval::report::{
    diff_align, diff_cell, diff_rows, failure_align, failure_rows, goal_step_align, goal_step_rows,
    measure_notes, summary_align, summary_rows, Report,
};

/// `s` safe as HTML text and as a quoted attribute value.
pub fn escape(s: &str) -> String {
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

/// What the page shows besides the report's tables.
pub struct Page<'a> {
    pub title: String,
    /// (label, value) pairs of the header, in order.
    pub facts: Vec<(String, String)>,
    /// Warnings shown under the header (numbers that disagree with summary.csv, a
    /// changed setup).
    pub notes: Vec<String>,
    pub report: &'a Report,
    pub class_bars: String,
    pub success_lines: String,
    /// The strip, or why there is none.
    pub thumbnails: Result<Vec<Thumbnail>, String>,
}

const STYLE: &str = "
body { font-family: sans-serif; margin: 24px; color: #222; max-width: 1400px; }
h1 { font-size: 22px; margin-bottom: 4px; }
h2 { font-size: 17px; margin-top: 28px; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; font-size: 13px; }
th, td { border: 1px solid #ccc; padding: 3px 8px; white-space: nowrap; }
th { background: #eef2f7; white-space: normal; }
td.r { text-align: right; }
tbody tr:nth-child(6n+1), tbody tr:nth-child(6n+2), tbody tr:nth-child(6n+3) { background: #fafafa; }
dl.facts { display: grid; grid-template-columns: max-content auto; gap: 2px 16px; font-size: 14px; }
dl.facts dt { font-weight: bold; }
dl.facts dd { margin: 0; }
.note { font-size: 12px; color: #555; white-space: pre-line; }
.warn { background: #fff4e0; border-left: 4px solid #e69500; padding: 6px 10px; white-space: pre-line; }
.strip { display: flex; flex-wrap: wrap; gap: 12px; }
figure { margin: 0; width: 260px; font-size: 12px; }
figure img { width: 260px; height: auto; border: 1px solid #ccc; image-rendering: pixelated; }
figcaption b { text-transform: uppercase; font-size: 11px; }
#report-check.ok { color: #2a7a2a; }
#report-check.bad { color: #b00; font-weight: bold; }
";

/// Checks every picture once the page has loaded; without script the element
/// keeps saying that the check did not run.
const CHECK_SCRIPT: &str = "
window.addEventListener('load', function () {
  var imgs = document.images, bad = [];
  for (var i = 0; i < imgs.length; i++) {
    if (!imgs[i].complete || imgs[i].naturalWidth === 0) bad.push(imgs[i].alt);
  }
  var el = document.getElementById('report-check');
  el.textContent = bad.length
    ? 'report check: ' + bad.length + ' of ' + imgs.length + ' images did not decode: ' + bad.join(', ')
    : 'report check: ok, ' + imgs.length + ' images decoded';
  el.className = bad.length ? 'bad' : 'ok';
});
";

/// A table from rows whose first row is the header; `right[i]` right-aligns
/// column `i`. Each body row starts with the baseline name, kept in a
/// `data-baseline` attribute for anyone scripting over the page.
fn table(id: &str, rows: &[Vec<String>], right: &[bool]) -> String {
    let mut out = format!(r#"<table id="{}">"#, escape(id));
    if let Some(header) = rows.first() {
        out.push_str("<thead><tr>");
        for h in header {
            let _ = write!(out, "<th>{}</th>", escape(h));
        }
        out.push_str("</tr></thead>");
    }
    out.push_str("<tbody>");
    for row in rows.iter().skip(1) {
        let baseline = row.first().map(String::as_str).unwrap_or("");
        let _ = write!(out, r#"<tr data-baseline="{}">"#, escape(baseline));
        for (c, cell) in row.iter().enumerate() {
            let class = if right.get(c).copied().unwrap_or(false) {
                r#" class="r""#
            } else {
                ""
            };
            let _ = write!(out, "<td{class}>{}</td>", escape(cell));
        }
        out.push_str("</tr>");
    }
    out.push_str("</tbody></table>");
    out
}

fn thumbnail_strip(thumbs: &Result<Vec<Thumbnail>, String>) -> String {
    let thumbs = match thumbs {
        Err(why) => return format!(r#"<p class="warn">No thumbnails: {}</p>"#, escape(why)),
        Ok(t) if t.is_empty() => return r#"<p class="note">No episodes to show.</p>"#.into(),
        Ok(t) => t,
    };
    let mut out = String::from(r#"<div class="strip">"#);
    for t in thumbs {
        let r = &t.logged;
        let what = format!("{}: {} / {}", t.kind.name(), r.baseline, r.episode);
        out.push_str("<figure>");
        match &t.result {
            Ok(d) => {
                let data = base64::engine::general_purpose::STANDARD.encode(&d.png);
                let _ = write!(
                    out,
                    r#"<img src="data:image/png;base64,{data}" alt="{}" title="{}">"#,
                    escape(&what),
                    escape(&d.file)
                );
            }
            Err(why) => {
                let _ = write!(out, r#"<p class="warn">{}</p>"#, escape(why));
            }
        }
        let _ = write!(
            out,
            "<figcaption><b>{}</b> {} · {}<br>{} in {} · goal {}<br>{}</figcaption>",
            escape(t.kind.name()),
            escape(&r.baseline),
            escape(&r.episode),
            escape(r.group.name()),
            escape(&r.scene),
            escape(&r.goal),
            escape(&describe(r))
        );
        if let Ok(d) = &t.result {
            if !d.differs.is_empty() {
                let _ = write!(
                    out,
                    r#"<p class="warn">The re-run differs from the logged record (the picture shows the re-run): {}</p>"#,
                    escape(&d.differs.join("; "))
                );
            }
        }
        out.push_str("</figure>");
    }
    out.push_str("</div>");
    out
}

/// The whole page.
pub fn render(p: &Page) -> String {
    let report = p.report;
    let mut out = String::new();
    let _ = write!(
        out,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; \
         img-src data:; style-src 'unsafe-inline'; script-src 'unsafe-inline'\">\
         <title>{}</title><style>{STYLE}</style></head><body>",
        escape(&p.title)
    );
    let _ = write!(out, "<h1>{}</h1><dl class=\"facts\">", escape(&p.title));
    for (k, v) in &p.facts {
        let _ = write!(out, "<dt>{}</dt><dd>{}</dd>", escape(k), escape(v));
    }
    out.push_str("</dl>");
    for n in &p.notes {
        let _ = write!(out, r#"<p class="warn">{}</p>"#, escape(n));
    }

    let _ = write!(
        out,
        "<h2>Summary</h2><p class=\"note\">Mean {}.</p>{}<p class=\"note\">{}</p>",
        escape(&report.method_line()),
        table("summary", &summary_rows(report, "–"), &summary_align()),
        escape(&measure_notes())
    );

    out.push_str("<h2>Paired differences</h2>");
    match (report.reference(), report.diffs.is_empty()) {
        (Some(reference), false) => {
            let _ = write!(
                out,
                "<p class=\"note\">This baseline − {0}, over the episodes both ran (paired by \
                 episode id); * = the interval excludes 0.</p>{1}",
                escape(reference),
                table(
                    "paired",
                    &diff_rows(report, |e| diff_cell(e, "–")),
                    &diff_align()
                )
            );
        }
        _ => out.push_str("<p class=\"note\">One baseline: no paired differences.</p>"),
    }

    let _ = write!(
        out,
        "<h2>Success per goal class</h2>{}<h2>Success within t steps</h2>\
         <p class=\"note\">The fraction of each baseline's episodes that succeeded in at most t \
         steps; the end of each line is its success rate.</p>{}",
        p.class_bars, p.success_lines
    );

    let _ = write!(
        out,
        "<h2>Failures</h2>{}<p class=\"note\">{}</p>",
        table("failures", &failure_rows(report), &failure_align()),
        escape(failures::NOTES)
    );
    if let Some(rows) = goal_step_rows(report) {
        let _ = write!(
            out,
            "<h2>Where the steps went</h2>{}<p class=\"note\">{}</p>",
            table("goal-steps", &rows, &goal_step_align()),
            escape(crate::eval::goal_steps::NOTES)
        );
    }

    let _ = write!(
        out,
        "<h2>Episodes</h2><p class=\"note\">The best and the worst episodes and a seeded random \
         sample, re-run with a trace: each picture is the episode's <code>map.png</code> (the final \
         map, the trajectory, the goals, the true goal instances, with its legend and the \
         outcome in the caption; open the saved PNG in <code>report/</code> to read it).</p>{}",
        thumbnail_strip(&p.thumbnails)
    );
    let _ = writeln!(
        out,
        "<p id=\"report-check\">report check: not run (scripts are off)</p>\
         <script>{CHECK_SCRIPT}</script></body></html>"
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escape_covers_text_and_attributes() {
        assert_eq!(
            escape(r#"<a href="x">Tom & 'Jerry'</a>"#),
            "&lt;a href=&quot;x&quot;&gt;Tom &amp; &#39;Jerry&#39;&lt;/a&gt;"
        );
        assert_eq!(escape("plain Δ text"), "plain Δ text");
        // Escaping twice escapes the ampersands again: callers escape once.
        assert_eq!(escape("&amp;"), "&amp;amp;");
    }

    #[test]
    fn page_escapes_every_name_and_has_the_tables() {
        let rec = |b: &str, success: bool| crate::eval::EpisodeRecord {
            baseline: b.into(),
            episode: "<ep>".into(),
            scene: "house".into(),
            goal: "bed".into(),
            group: crate::scene::Group::Big,
            success,
            spl: 0.5,
            dts: Some(0.0),
            steps: 3,
            path_length: 1.0,
            collisions: 0,
            error: None,
            seed: 0,
            outcome: if success {
                crate::eval::Outcome::Success
            } else {
                crate::eval::Outcome::Timeout
            },
            stop_cause: None,
            first_in_view: None,
            first_detected: None,
            first_mapped: None,
            rejected_stops: 0,
            goal_steps: None,
        };
        let names = ["<script>alert(1)</script>", "b&b"].map(String::from);
        let records = vec![rec(&names[0], true), rec(&names[1], false)];
        let report = Report::build(&records, &names, 0, 0);
        let page = render(&Page {
            title: "run \"x\"".into(),
            facts: vec![("experiment".into(), "<exp>".into())],
            notes: vec!["note <b>".into()],
            report: &report,
            class_bars: String::new(),
            success_lines: String::new(),
            thumbnails: Err("moved <away>".into()),
        });
        assert!(!page.contains("<script>alert"), "a name became markup");
        assert!(page.contains("&lt;script&gt;alert(1)&lt;/script&gt;"));
        assert!(page.contains("b&amp;b") && !page.contains("b&b"));
        assert!(page.contains("&lt;exp&gt;") && page.contains("moved &lt;away&gt;"));
        assert!(page.contains("<title>run &quot;x&quot;</title>"));
        for id in ["summary", "paired", "failures", "report-check"] {
            assert!(page.contains(&format!("id=\"{id}\"")), "no #{id}");
        }
        // The summary cells are the terminal table's: means without intervals here.
        assert!(page.contains("<td>1.00</td>") && page.contains("<td>0.00</td>"));
        assert!(!page.contains("http://") && !page.contains("https://"));
        // One script: the check, nothing else.
        assert_eq!(page.matches("<script>").count(), 1);
    }
}
