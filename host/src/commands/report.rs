//! `navlab report DIR`: `DIR/report.html`, one self-contained page for the output
//! folder of a `navlab run` or `navlab merge` (see [`crate::report`]), and the
//! thumbnails beside it in `DIR/report/`. `navlab run` writes the same page at
//! its end ([`after_run`]).

use std::path::{Path, PathBuf};

use anyhow::Result;

use crate::eval::stats::DEFAULT_RESAMPLES;
use crate::eval::{EpisodeRecord, Report};
use crate::report::{self, rerun, Rerun, RunFolder, Written};
use crate::runtime::run::Prepared;

#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    /// The run's output folder (the --out of `navlab run` or `navlab merge`).
    pub dir: PathBuf,
    /// Bootstrap resamples for the intervals (the run's --bootstrap, to show
    /// summary.csv's numbers).
    #[arg(long, default_value_t = DEFAULT_RESAMPLES)]
    pub bootstrap: usize,
    /// Leave the episode pictures out (no episode is re-run).
    #[arg(long)]
    pub no_thumbnails: bool,
    /// The baseline the paired differences are taken against (default: the
    /// run's first), e.g. to compare two rows of one run with each other.
    #[arg(long, value_name = "BASELINE")]
    pub reference: Option<String>,
    /// Also print the tables as Markdown on stdout (as summary.md has them).
    #[arg(long)]
    pub markdown: bool,
}

/// `baselines` with `reference` first, the others in their order; an unknown
/// name is an error that lists the run's baselines.
pub fn with_reference(baselines: Vec<String>, reference: Option<&str>) -> Result<Vec<String>> {
    let Some(r) = reference else {
        return Ok(baselines);
    };
    if !baselines.iter().any(|b| b == r) {
        anyhow::bail!(
            "--reference `{r}` is not a baseline of this run; its baselines: {}",
            baselines.join(", ")
        );
    }
    let mut out = vec![r.to_string()];
    out.extend(baselines.into_iter().filter(|b| b != r));
    Ok(out)
}

/// The command: reads the folder, re-runs a few episodes with the setup recorded
/// there for their pictures, writes the page.
pub fn report(
    a: &ReportArgs,
    scenes: Option<&Path>,
    plugin_dirs: &[PathBuf],
    script_dirs: &[PathBuf],
) -> Result<()> {
    let folder = RunFolder::open(&a.dir)?;
    let baselines = with_reference(folder.baselines(), a.reference.as_deref())?;
    let report = Report::build(&folder.records, &baselines, a.bootstrap, folder.seed());
    if a.markdown {
        println!("{}", crate::eval::report::summary_md(&report, ""));
    }
    let flags = rerun::Flags {
        scenes: scenes.map(Path::to_path_buf),
        plugin_dirs: plugin_dirs.to_vec(),
        script_dirs: script_dirs.to_vec(),
    };
    let prepared = if a.no_thumbnails {
        Err("left out (--no-thumbnails)".to_string())
    } else {
        rerun::prepare_from(
            &folder.dir,
            folder.identity.as_ref(),
            &folder.records,
            &flags,
        )
    };
    let (rerun, notes) = match &prepared {
        Ok((prep, notes)) => {
            for w in prep.registry.warnings() {
                eprintln!("warning: {w}");
            }
            (Rerun::Prepared(prep), notes.clone())
        }
        Err(why) => (
            Rerun::Unavailable(format!("the episodes cannot be re-run: {why}")),
            Vec::new(),
        ),
    };
    let written = report::write(&folder, &report, rerun, notes)?;
    say(&written);
    Ok(())
}

/// The page at the end of `navlab run`, from the records its table was built
/// from, with the run's own setup for the pictures.
pub fn after_run(
    dir: &Path,
    records: &[EpisodeRecord],
    report: &Report,
    prep: &Prepared,
) -> Result<Written> {
    let mut folder = RunFolder::open(dir)?;
    // The run's table covers the episodes it selected, which a resume with a
    // smaller --episodes makes fewer than the log's.
    folder.records = records.to_vec();
    report::write(&folder, report, Rerun::Prepared(prep), Vec::new())
}

/// What was written, and the pictures that could not be made, on stderr.
pub fn say(w: &Written) {
    for p in &w.problems {
        eprintln!("note: report: {p}");
    }
    eprintln!(
        "wrote {} ({} episode picture(s), also in {}/)",
        w.html.display(),
        w.pictures,
        w.html
            .parent()
            .unwrap_or(Path::new("."))
            .join(report::thumbnails::THUMBNAIL_DIR)
            .display()
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reference_goes_first_and_an_unknown_one_lists_the_baselines() {
        let b = vec!["a".to_string(), "b".into(), "c".into()];
        assert_eq!(with_reference(b.clone(), None).unwrap(), b);
        assert_eq!(
            with_reference(b.clone(), Some("c")).unwrap(),
            ["c", "a", "b"]
        );
        let e = with_reference(b, Some("d")).unwrap_err().to_string();
        assert!(
            e.contains("`d` is not a baseline of this run; its baselines: a, b, c"),
            "{e}"
        );
    }
}
