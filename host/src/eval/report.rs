//! The run's report: the statistics of [`super::stats`] rendered as a terminal
//! table, `summary.csv` and `summary.md`.
//!
//! An estimate is shown as `mean [lo, hi]` (two decimals; the interval is the 95 %
//! percentile bootstrap interval), a missing one (`n = 0`, no finite DTS) as `-` in
//! the table and as empty cells in the CSV — never `NaN`. In the paired block a `*`
//! marks a difference whose interval excludes zero.

use std::fmt::Write as _;
use std::fs;
use std::path::Path;

use super::failures;
use super::goal_steps;
use super::measures::MEASURES;
use super::stats::{self, BootstrapConfig, Estimate, GroupSel, PairedDiff, Summary};
use super::{EpisodeRecord, EvalError};

/// Everything the renderings need, computed once.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// The baseline order (repeats removed); the first is the reference of the
    /// paired differences.
    pub baselines: Vec<String>,
    pub bootstrap: BootstrapConfig,
    /// Per baseline × group, in `baselines` × [`GroupSel::EVERY`] order.
    pub summaries: Vec<Summary>,
    /// Per later baseline × group, same order.
    pub diffs: Vec<PairedDiff>,
}

impl Report {
    /// Summaries and paired differences of `records` for `baselines` (records of
    /// other baselines are ignored), with `bootstrap_resamples` resamples (0: no
    /// intervals) drawn from `seed`.
    pub fn build(
        records: &[EpisodeRecord],
        baselines: &[String],
        bootstrap_resamples: usize,
        seed: u64,
    ) -> Report {
        let bootstrap = BootstrapConfig {
            resamples: bootstrap_resamples,
            seed,
        };
        let mut order: Vec<String> = Vec::new();
        for b in baselines {
            if !order.contains(b) {
                order.push(b.clone());
            }
        }
        Report {
            summaries: stats::summarize(records, &order, bootstrap),
            diffs: stats::paired_differences(records, &order, bootstrap),
            baselines: order,
            bootstrap,
        }
    }

    /// (baseline, errored episodes, episodes) of every baseline with errored
    /// episodes, in baseline order: the `all` rows' counts.
    pub fn errored(&self) -> Vec<(String, usize, usize)> {
        self.summaries
            .iter()
            .filter(|s| s.group == GroupSel::All && s.errored > 0)
            .map(|s| (s.baseline.clone(), s.errored, s.n))
            .collect()
    }

    /// The baseline the differences are taken against.
    pub fn reference(&self) -> Option<&str> {
        self.baselines.first().map(String::as_str)
    }

    pub fn diff(&self, baseline: &str, group: GroupSel) -> Option<&PairedDiff> {
        self.diffs
            .iter()
            .find(|d| d.baseline == baseline && d.group == group)
    }

    pub(crate) fn method_line(&self) -> String {
        if self.bootstrap.resamples == 0 {
            "means only (bootstrap off)".to_string()
        } else {
            format!(
                "[95 % percentile bootstrap interval], B = {}, seed {}",
                self.bootstrap.resamples, self.bootstrap.seed
            )
        }
    }
}

/// The summary table's rows, header first; `missing` stands for a missing estimate.
pub(crate) fn summary_rows(report: &Report, missing: &str) -> Vec<Vec<String>> {
    let mut header = cells(&["baseline", "group", "n", "errored"]);
    header.extend(MEASURES.iter().map(|m| m.label().to_string()));
    let mut rows = vec![header];
    rows.extend(report.summaries.iter().map(|s| summary_cells(s, missing)));
    rows
}

/// Right-alignment of the summary table's columns (the counts).
pub(crate) fn summary_align() -> Vec<bool> {
    let mut right = vec![false, false, true, true];
    right.extend(MEASURES.iter().map(|_| false));
    right
}

/// The paired block's rows, header first; `cell` writes one difference.
pub(crate) fn diff_rows(
    report: &Report,
    cell: impl Fn(&Option<Estimate>) -> String,
) -> Vec<Vec<String>> {
    let mut header = cells(&["baseline", "group", "pairs"]);
    header.extend(MEASURES.iter().map(|m| format!("Δ{}", m.label())));
    let mut rows = vec![header];
    for d in &report.diffs {
        let mut row = vec![
            d.baseline.clone(),
            d.group.name().into(),
            d.pairs.to_string(),
        ];
        row.extend(d.estimates.iter().map(|(_, e)| cell(e)));
        rows.push(row);
    }
    rows
}

pub(crate) fn diff_align() -> Vec<bool> {
    let mut right = vec![false, false, true];
    right.extend(MEASURES.iter().map(|_| false));
    right
}

/// The failure table's rows, header first.
pub(crate) fn failure_rows(report: &Report) -> Vec<Vec<String>> {
    let mut header = cells(&["baseline", "group", "n"]);
    header.extend(failures::column_labels());
    let mut rows = vec![header];
    for s in &report.summaries {
        let mut row = vec![s.baseline.clone(), s.group.name().into(), s.n.to_string()];
        row.extend(s.failures.cells());
        rows.push(row);
    }
    rows
}

/// The where-the-steps-went table's rows, header first: per baseline × group, the
/// successes and the failures apart; `None` if no record has `goal_steps`.
pub(crate) fn goal_step_rows(report: &Report) -> Option<Vec<Vec<String>>> {
    let mut header = cells(&["baseline", "group", "episodes of"]);
    header.extend(goal_steps::column_labels());
    let mut rows = vec![header];
    for s in &report.summaries {
        for (side, label) in [(0, "successes"), (1, "failures")] {
            if let Some(c) = s.steps.cells(side) {
                let mut row = vec![s.baseline.clone(), s.group.name().into(), label.into()];
                row.extend(c);
                rows.push(row);
            }
        }
    }
    (rows.len() > 1).then_some(rows)
}

pub(crate) fn goal_step_align() -> Vec<bool> {
    let mut right = vec![false, false, false];
    right.extend(goal_steps::column_labels().iter().map(|_| true));
    right
}

pub(crate) fn failure_align() -> Vec<bool> {
    let mut right = vec![false, false];
    right.extend((0..=failures::column_labels().len()).map(|_| true));
    right
}

/// The notes of the measures that have one, one per line.
pub(crate) fn measure_notes() -> String {
    MEASURES
        .iter()
        .filter_map(|m| m.note())
        .map(|n| format!("{n}\n"))
        .collect()
}

/// The plain-text table for the terminal: the summary, then the paired block.
pub fn render_table(report: &Report) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "mean {}", report.method_line());
    out.push_str(&align(&summary_rows(report, "-"), &summary_align()));
    out.push_str(&measure_notes());

    if let Some(reference) = report.reference() {
        if report.diffs.is_empty() {
            let _ = writeln!(out, "\n(one baseline: no paired differences)");
        } else {
            let _ = writeln!(
                out,
                "\nvs {reference}  (this − {reference}, paired by episode id; \
                 * = interval excludes 0)"
            );
            let rows = diff_rows(report, |e| diff_cell(e, "-"));
            out.push_str(&align(&rows, &diff_align()));
        }
    }
    let _ = writeln!(out, "\nfailures");
    out.push_str(&align(&failure_rows(report), &failure_align()));
    out.push_str(failures::NOTES);
    if let Some(rows) = goal_step_rows(report) {
        let _ = writeln!(out, "\nwhere the steps went");
        out.push_str(&align(&rows, &goal_step_align()));
        out.push_str(goal_steps::NOTES);
    }
    out
}

/// Column names of `summary.csv`: baseline, group, n, errored; per measure its
/// mean, lo, hi; per measure the paired difference's; then the counts behind the
/// partial measures' means, the pairs, and the partial measures' pairs.
pub fn csv_columns() -> Vec<String> {
    let mut out = cells(&["baseline", "group", "n", "errored"]);
    for prefix in ["", "d_"] {
        for m in MEASURES {
            for suffix in ["", "_lo", "_hi"] {
                out.push(format!("{prefix}{}{suffix}", m.key()));
            }
        }
    }
    out.extend(
        MEASURES
            .iter()
            .filter(|m| m.partial())
            .map(|m| format!("{}_n", m.key())),
    );
    out.push("pairs".into());
    out.extend(
        MEASURES
            .iter()
            .filter(|m| m.partial())
            .map(|m| format!("d_{}_pairs", m.key())),
    );
    out.extend(failures::csv_columns());
    out
}

/// `summary.csv` as text: one row per baseline × group; the reference baseline's
/// difference cells (and any missing estimate) are empty.
pub fn summary_csv(report: &Report) -> String {
    let mut out = csv_columns().join(",");
    out.push('\n');
    for s in &report.summaries {
        let d = report.diff(&s.baseline, s.group);
        let mut row = vec![
            csv_field(&s.baseline),
            s.group.name().to_string(),
            s.n.to_string(),
            s.errored.to_string(),
        ];
        for (_, e) in s.estimates.iter() {
            row.extend(csv_estimate(e));
        }
        for m in MEASURES {
            row.extend(csv_estimate(&d.and_then(|d| d.estimate(m))));
        }
        for m in MEASURES.iter().filter(|m| m.partial()) {
            row.push(s.estimate(*m).map_or(0, |e| e.n).to_string());
        }
        row.push(d.map_or(String::new(), |d| d.pairs.to_string()));
        for m in MEASURES.iter().filter(|m| m.partial()) {
            row.push(d.map_or(String::new(), |d| {
                d.estimate(*m).map_or(0, |e| e.n).to_string()
            }));
        }
        row.extend(s.failures.cells());
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

pub fn write_summary_csv(path: &Path, report: &Report) -> Result<(), EvalError> {
    write(path, &summary_csv(report))
}

/// `summary.md` as text: `header` (free text from the caller, e.g. the command line
/// and the detector configuration) verbatim, then the summary table and the paired
/// block as Markdown tables.
pub fn summary_md(report: &Report, header: &str) -> String {
    let mut out = String::new();
    if !header.trim().is_empty() {
        out.push_str(header.trim_end());
        out.push_str("\n\n");
    }
    let _ = writeln!(out, "## Summary\n\nMean {}.\n", report.method_line());
    out.push_str(&markdown_table(
        &summary_rows(report, "–"),
        &summary_align(),
    ));
    out.push('\n');
    out.push_str(&measure_notes());

    if let (Some(reference), false) = (report.reference(), report.diffs.is_empty()) {
        let _ = writeln!(
            out,
            "\n## Paired differences vs {}\n\nThis baseline − {}, over the episodes \
             both ran (paired by episode id); \\* = the interval excludes 0.\n",
            md_escape(reference),
            md_escape(reference)
        );
        let rows = diff_rows(report, |e| diff_cell(e, "–").replace('*', "\\*"));
        out.push_str(&markdown_table(&rows, &diff_align()));
    }
    let _ = writeln!(out, "\n## Failures\n");
    out.push_str(&markdown_table(&failure_rows(report), &failure_align()));
    let _ = writeln!(out);
    for line in failures::NOTES.lines() {
        let _ = writeln!(out, "{}", line.trim_start());
    }
    if let Some(rows) = goal_step_rows(report) {
        let _ = writeln!(out, "\n## Where the steps went\n");
        out.push_str(&markdown_table(&rows, &goal_step_align()));
        let _ = writeln!(out);
        out.push_str(goal_steps::NOTES);
    }
    out
}

pub fn write_summary_md(path: &Path, report: &Report, header: &str) -> Result<(), EvalError> {
    write(path, &summary_md(report, header))
}

fn write(path: &Path, text: &str) -> Result<(), EvalError> {
    fs::write(path, text).map_err(|source| EvalError::Io {
        path: path.to_path_buf(),
        action: "write",
        source,
    })
}

fn cells(names: &[&str]) -> Vec<String> {
    names.iter().map(|s| s.to_string()).collect()
}

fn summary_cells(s: &Summary, missing: &str) -> Vec<String> {
    let mut row = vec![
        s.baseline.clone(),
        s.group.name().into(),
        s.n.to_string(),
        s.errored.to_string(),
    ];
    row.extend(s.estimates.iter().map(|(_, e)| estimate_cell(e, missing)));
    row
}

fn estimate_cell(e: &Option<Estimate>, missing: &str) -> String {
    match e {
        None => missing.to_string(),
        Some(Estimate { mean, ci: None, .. }) => two(*mean),
        Some(Estimate {
            mean, ci: Some(ci), ..
        }) => format!("{} [{}, {}]", two(*mean), two(ci.lo), two(ci.hi)),
    }
}

pub(crate) fn diff_cell(e: &Option<Estimate>, missing: &str) -> String {
    let cell = estimate_cell(e, missing);
    if e.is_some_and(|e| e.excludes_zero()) {
        cell + " *"
    } else {
        cell
    }
}

/// Two decimals, without the `-0.00` that tiny negative values round to.
fn two(x: f64) -> String {
    let s = format!("{x:.2}");
    if s == "-0.00" {
        "0.00".into()
    } else {
        s
    }
}

/// Columns padded to their widest cell (counted in chars: the headers hold `Δ`),
/// two spaces apart; `right[i]` right-aligns column `i`. The last column is not
/// padded on the right, so lines carry no trailing blanks.
fn align(rows: &[Vec<String>], right: &[bool]) -> String {
    let cols = rows.iter().map(Vec::len).max().unwrap_or(0);
    let width: Vec<usize> = (0..cols)
        .map(|c| {
            rows.iter()
                .filter_map(|r| r.get(c))
                .map(|s| s.chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut out = String::new();
    for row in rows {
        let mut line = String::new();
        for (c, cell) in row.iter().enumerate() {
            if c > 0 {
                line.push_str("  ");
            }
            let pad = " ".repeat(width[c] - cell.chars().count());
            if right.get(c).copied().unwrap_or(false) {
                line.push_str(&pad);
                line.push_str(cell);
            } else {
                line.push_str(cell);
                line.push_str(&pad);
            }
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

/// The first row is the header.
fn markdown_table(rows: &[Vec<String>], right: &[bool]) -> String {
    let mut out = String::new();
    for (i, row) in rows.iter().enumerate() {
        let escaped: Vec<String> = row.iter().map(|c| md_escape(c)).collect();
        let _ = writeln!(out, "| {} |", escaped.join(" | "));
        if i == 0 {
            let rule: Vec<&str> = (0..row.len())
                .map(|c| {
                    if right.get(c).copied().unwrap_or(false) {
                        "---:"
                    } else {
                        "---"
                    }
                })
                .collect();
            let _ = writeln!(out, "| {} |", rule.join(" | "));
        }
    }
    out
}

/// A baseline name is free text: keep it from breaking the table.
fn md_escape(s: &str) -> String {
    s.replace('|', "\\|").replace(['\n', '\r'], " ")
}

/// RFC 4180 quoting, needed only for baseline names.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// mean, lo, hi — full precision, empty when missing.
fn csv_estimate(e: &Option<Estimate>) -> [String; 3] {
    let num = |x: f64| {
        if x.is_finite() {
            // `+ 0.0` turns -0.0 into 0.0.
            format!("{}", x + 0.0)
        } else {
            String::new()
        }
    };
    match e {
        None => Default::default(),
        Some(e) => [
            num(e.mean),
            e.ci.map_or(String::new(), |ci| num(ci.lo)),
            e.ci.map_or(String::new(), |ci| num(ci.hi)),
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::EpisodeError;
    use crate::scene::Group;

    /// a: 30 % success; b: 90 % (a clear gain); c: a's results exactly. Big
    /// episodes only, so every `small` row has n = 0.
    fn records() -> Vec<EpisodeRecord> {
        let mut out = Vec::new();
        for i in 0..60 {
            for (baseline, success) in [("a", i % 10 < 3), ("b", i % 10 < 9), ("c", i % 10 < 3)] {
                out.push(EpisodeRecord {
                    baseline: baseline.into(),
                    episode: format!("ep{i:02}"),
                    scene: "house_001".into(),
                    goal: "bed".into(),
                    group: Group::Big,
                    success,
                    spl: if success { 0.6 } else { 0.0 },
                    dts: Some(if success { 0.0 } else { 1.5 }),
                    steps: 200,
                    path_length: 9.0,
                    collisions: 1,
                    error: (baseline == "c" && i == 0)
                        .then(|| EpisodeError::new(crate::eval::ErrorKind::Script, "script error")),
                    seed: i,
                    outcome: if success {
                        crate::eval::Outcome::Success
                    } else if i % 2 == 0 {
                        crate::eval::Outcome::WrongStop
                    } else {
                        crate::eval::Outcome::Timeout
                    },
                    stop_cause: (!success && i % 2 == 0)
                        .then_some(crate::eval::StopCause::ConfusedLabel),
                    first_in_view: Some(3),
                    first_detected: None,
                    first_mapped: None,
                    rejected_stops: 0,
                    goal_steps: None,
                });
            }
        }
        out
    }

    fn report() -> Report {
        let order = ["a", "b", "c"].map(String::from);
        Report::build(&records(), &order, 500, 3)
    }

    #[test]
    fn csv_has_the_columns_and_one_row_per_baseline_and_group() {
        let csv = summary_csv(&report());
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 1 + 3 * 3);
        assert!(lines[0].starts_with(
            "baseline,group,n,errored,success,success_lo,success_hi,spl,spl_lo,spl_hi,\
             dts,dts_lo,dts_hi,d_success,d_success_lo,d_success_hi,d_spl,"
        ));
        assert!(!csv.contains("NaN") && !csv.contains("inf"));
        let rows: Vec<Vec<&str>> = lines[1..].iter().map(|l| l.split(',').collect()).collect();
        let columns = csv_columns();
        for r in &rows {
            assert_eq!(r.len(), columns.len(), "{r:?}");
        }
        let keys: Vec<(&str, &str)> = rows.iter().map(|r| (r[0], r[1])).collect();
        assert_eq!(keys[..3], [("a", "all"), ("a", "big"), ("a", "small")]);
        assert_eq!(keys[3].0, "b");
        assert_eq!(keys[6].0, "c");
        let col = |name: &str| columns.iter().position(|c| c == name).unwrap();
        // The reference has no differences.
        let a_all = &rows[0];
        assert_eq!(&a_all[..4], ["a", "all", "60", "0"]);
        assert_eq!(a_all[col("success")].parse::<f64>().unwrap(), 0.3);
        assert!(a_all[col("d_success")..col("d_dts_hi") + 1]
            .iter()
            .all(|c| c.is_empty()));
        assert_eq!(a_all[col("pairs")], "");
        // n = 0: empty values, not NaN.
        let a_small = &rows[2];
        assert_eq!(a_small[col("n")], "0");
        assert!(a_small[col("success")..col("dts_hi") + 1]
            .iter()
            .all(|c| c.is_empty()));
        // b vs a: +0.6 success over 60 pairs.
        let b_all = &rows[3];
        assert!((b_all[col("d_success")].parse::<f64>().unwrap() - 0.6).abs() < 1e-12);
        assert!(b_all[col("d_success_lo")].parse::<f64>().unwrap() > 0.0);
        assert_eq!(b_all[col("pairs")], "60");
        // c: one errored episode, no difference.
        let c_all = &rows[6];
        assert_eq!(c_all[col("errored")], "1");
        assert_eq!(c_all[col("d_success")], "0");
        assert_eq!(c_all[col("d_success_lo")], "0");
    }

    #[test]
    fn table_lists_every_baseline_and_marks_only_clear_differences() {
        let table = render_table(&report());
        for b in ["a", "b", "c"] {
            assert!(
                table.lines().any(|l| l.starts_with(&format!("{b} "))),
                "{table}"
            );
        }
        assert!(table.contains("0.30 ["), "{table}");
        assert!(table.contains("vs a"));
        let paired: Vec<&str> = table
            .lines()
            .skip_while(|l| !l.starts_with("vs a"))
            .collect();
        let row = |b: &str, g: &str| {
            paired
                .iter()
                .find(|l| l.split_whitespace().take(2).eq([b, g]))
                .copied()
                .unwrap_or_else(|| panic!("no {b} {g} row in\n{table}"))
        };
        // b gains on Success, SPL and DTS: three stars. c is identical: none.
        assert_eq!(row("b", "all").matches('*').count(), 3, "{table}");
        assert!(!row("c", "all").contains('*'), "{table}");
        // No small episodes: no pairs, dashes.
        let small: Vec<&str> = row("b", "small").split_whitespace().collect();
        assert_eq!(small, ["b", "small", "0", "-", "-", "-"]);
    }

    /// Char offsets where a cell starts: a non-blank after two blanks (or at 0).
    fn cell_starts(line: &str) -> Vec<usize> {
        let chars: Vec<char> = line.chars().collect();
        (0..chars.len())
            .filter(|&i| chars[i] != ' ' && (i == 0 || (i >= 2 && chars[i - 2..i] == [' ', ' '])))
            .collect()
    }

    #[test]
    fn table_columns_are_aligned() {
        let table = render_table(&report());
        let lines: Vec<&str> = table.lines().collect();
        for (first, names) in [
            ("errored", ["Success", "SPL", "DTS"]),
            ("pairs", ["ΔSuccess", "ΔSPL", "ΔDTS"]),
        ] {
            let h = lines
                .iter()
                .position(|l| l.starts_with("baseline") && l.contains(first))
                .unwrap();
            let offsets: Vec<usize> = names
                .iter()
                .map(|n| lines[h][..lines[h].find(n).unwrap()].chars().count())
                .collect();
            let body: Vec<&str> = lines[h + 1..]
                .iter()
                .take_while(|l| ["a ", "b ", "c "].iter().any(|b| l.starts_with(b)))
                .copied()
                .collect();
            assert!(body.len() >= 6, "{table}");
            for l in body {
                let starts = cell_starts(l);
                for o in &offsets {
                    assert!(
                        starts.contains(o),
                        "column at {o} not aligned in {l:?}\n{table}"
                    );
                }
            }
        }
    }

    #[test]
    fn markdown_has_header_tables_and_escaped_stars() {
        let md = summary_md(
            &report(),
            "navlab eval --baselines a,b,c\n\ndetector: noisy",
        );
        assert!(md.starts_with("navlab eval --baselines a,b,c\n\ndetector: noisy\n\n"));
        assert!(md.contains("| baseline | group | n | errored | Success | SPL | DTS |"));
        assert!(md.contains("| --- | --- | ---: | ---: | --- | --- | --- |"));
        assert!(md.contains("| a | all | 60 | 0 | 0.30 ["));
        assert!(md.contains("## Paired differences vs a"));
        assert!(md
            .lines()
            .any(|l| l.starts_with("| b | all | 60 |") && l.contains("\\*")));
        assert!(md.contains("| a | small | 0 | 0 | – | – | – |"));
    }

    #[test]
    fn files_are_written_and_degenerate_reports_render() {
        let dir = std::env::temp_dir().join(format!("navlab-report-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let r = report();
        write_summary_csv(&dir.join("summary.csv"), &r).unwrap();
        write_summary_md(&dir.join("summary.md"), &r, "# run").unwrap();
        assert_eq!(
            fs::read_to_string(dir.join("summary.csv")).unwrap(),
            summary_csv(&r)
        );
        let err = write_summary_csv(&dir.join("missing").join("summary.csv"), &r).unwrap_err();
        assert!(err.to_string().contains("summary.csv"), "{err}");
        fs::remove_dir_all(&dir).unwrap();

        let empty = Report::build(&[], &[], 2000, 0);
        assert!(render_table(&empty).contains("baseline"));
        assert_eq!(summary_csv(&empty).lines().count(), 1);
        let lone = Report::build(&records(), &["a".to_string()], 0, 0);
        let table = render_table(&lone);
        assert!(table.contains("0.30  ") && table.contains("no paired differences"));
        assert!(!summary_md(&lone, "").contains("Paired"));
        // A name with a comma and a quote survives the CSV.
        let mut odd = records();
        odd.iter_mut().for_each(|r| r.baseline = "x, \"y\"".into());
        let csv = summary_csv(&Report::build(&odd, &["x, \"y\"".to_string()], 10, 0));
        assert!(csv
            .lines()
            .nth(1)
            .unwrap()
            .starts_with("\"x, \"\"y\"\"\",all,60,"));
    }
}
