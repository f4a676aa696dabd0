//! `DIR/episodes.jsonl`: the run's per-episode records, one JSON object per line,
//! appended as episodes finish so that an interrupted run can be resumed.
//!
//! Durability model: every [`RecordLog::append`] writes the whole line (record and
//! `\n`) with one `write_all` on an unbuffered file and flushes, so after a kill the
//! file holds every finished record plus at most one partial line — the episode
//! that was being written. There is no `fsync`: the guarantee is against the
//! process dying, not the machine losing power.
//!
//! Resuming ([`RecordLog::open`] with `resume`) reads the file back line by line:
//!
//! * a last line without its `\n` that does not parse (a partial write) is dropped
//!   and the file is truncated to the end of the last good line, so appends
//!   continue cleanly and that episode is run again;
//! * a last line that parses but lacks its `\n` (the write stopped exactly before
//!   it) is kept and the newline is written;
//! * any line ending in `\n` that does not parse — the last one too — is an error
//!   naming the file and line number: an append writes the `\n` last, in the same
//!   write as the record, so a complete line is never an interrupted write. It is
//!   damage, and dropping it could lose a finished result: the run refuses to
//!   resume until the line is fixed or removed;
//! * blank lines are skipped;
//! * a repeated (baseline, episode) key keeps the first record; the repeats are
//!   listed in [`RecordLog::recovery`] for the caller to report.

use std::collections::{HashMap, HashSet};
use std::fmt;
use std::fs::{self, File, OpenOptions};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use super::EpisodeRecord;

/// File name of the record log inside a run's output directory.
pub const RECORDS_FILE: &str = "episodes.jsonl";

/// Errors of the evaluation output layer. Every variant names the file involved.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    #[error("{}: cannot {action}: {source}", path.display())]
    Io {
        path: PathBuf,
        action: &'static str,
        #[source]
        source: std::io::Error,
    },
    #[error(
        "{} already exists and is not empty ({records} complete episode record(s)); pass \
         --resume to continue that run or choose another --out directory",
        path.display()
    )]
    ExistingResults { path: PathBuf, records: usize },
    #[error(
        "{}:{line}: not a valid episode record: {source}; the line is complete (it ends \
         in a newline), so it is not an interrupted write: fix or delete that line, then \
         run again",
        path.display()
    )]
    BadLine {
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        #[source]
        source: serde_json::Error,
    },
    #[error(
        "{}: refusing to append a second record for baseline {baseline:?}, episode {episode:?}",
        path.display()
    )]
    DuplicateAppend {
        path: PathBuf,
        baseline: String,
        episode: String,
    },
    /// JSON has no NaN or infinity: serde_json would write `null`, which reads back
    /// as an error (`spl`, `path_length`) or silently as "unreachable" (`dts`).
    #[error(
        "{}: record for baseline {baseline:?}, episode {episode:?} has a non-finite {field} ({value})",
        path.display()
    )]
    NonFinite {
        path: PathBuf,
        baseline: String,
        episode: String,
        field: &'static str,
        value: f64,
    },
    #[error("{}: cannot encode record: {source}", path.display())]
    Encode {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
}

/// A (baseline, episode) key found more than once while resuming.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DuplicateKey {
    pub baseline: String,
    pub episode: String,
    /// 1-based line of the record that was kept.
    pub first_line: usize,
    /// 1-based line of the repeat that was ignored.
    pub line: usize,
}

/// What [`RecordLog::open`] had to repair or ignore while resuming.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Recovery {
    /// 1-based number of an unparseable last line without its `\n` that was
    /// dropped (and the file truncated before it).
    pub dropped_last_line: Option<usize>,
    /// The last line parsed but had no `\n`; one was written.
    pub completed_last_line: bool,
    pub duplicates: Vec<DuplicateKey>,
}

impl Recovery {
    pub fn is_clean(&self) -> bool {
        self.dropped_last_line.is_none() && !self.completed_last_line && self.duplicates.is_empty()
    }
}

impl fmt::Display for Recovery {
    /// One line per note, for the CLI to print as warnings.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(line) = self.dropped_last_line {
            writeln!(
                f,
                "dropped the incomplete last line {line} (an interrupted write: it has no \
                 newline and does not parse); its episode runs again"
            )?;
        }
        if self.completed_last_line {
            writeln!(f, "the last line lacked its newline; added it")?;
        }
        for d in &self.duplicates {
            writeln!(
                f,
                "line {}: repeats baseline {:?}, episode {:?} of line {}; kept line {} (the repeat is left out when the run rewrites the log at its end)",
                d.line, d.baseline, d.episode, d.first_line, d.first_line
            )?;
        }
        Ok(())
    }
}

/// The open record log of one run. A plain struct with one owner: the writer thread
/// receives finished records from the workers (over a channel the caller owns) and
/// calls [`append`](Self::append).
#[derive(Debug)]
pub struct RecordLog {
    path: PathBuf,
    file: File,
    keys: HashSet<(String, String)>,
    recovery: Recovery,
}

impl RecordLog {
    /// Opens `dir/episodes.jsonl`, creating `dir` if needed.
    ///
    /// Without `resume`, a file that already holds records is an error (finished
    /// results are never overwritten); an empty or absent file is started afresh.
    /// With `resume`, returns the records already in the file (first of each key,
    /// in file order) after the repairs described in the module docs.
    pub fn open(dir: &Path, resume: bool) -> Result<(RecordLog, Vec<EpisodeRecord>), EvalError> {
        fs::create_dir_all(dir).map_err(|source| EvalError::Io {
            path: dir.to_path_buf(),
            action: "create the output directory",
            source,
        })?;
        let path = dir.join(RECORDS_FILE);
        let io = |action: &'static str| {
            let path = path.clone();
            move |source| EvalError::Io {
                path,
                action,
                source,
            }
        };
        // Append mode: every write lands at the current end, also after `set_len`.
        let mut file = OpenOptions::new()
            .read(true)
            .append(true)
            .create(true)
            .open(&path)
            .map_err(io("open"))?;
        let mut bytes = Vec::new();
        file.read_to_end(&mut bytes).map_err(io("read"))?;

        let parsed = parse(&path, &bytes)?;
        if !resume {
            if !parsed.records.is_empty() || parsed.dropped_last_line.is_some() {
                return Err(EvalError::ExistingResults {
                    path,
                    records: parsed.records.len(),
                });
            }
            // Blank lines only: start clean rather than append after them.
            file.set_len(0).map_err(io("truncate"))?;
        }

        let mut recovery = Recovery {
            dropped_last_line: parsed.dropped_last_line,
            ..Recovery::default()
        };
        if resume {
            if parsed.good_len < bytes.len() as u64 {
                file.set_len(parsed.good_len).map_err(io("truncate"))?;
            }
            if parsed.missing_newline {
                file.write_all(b"\n").map_err(io("write"))?;
                file.flush().map_err(io("flush"))?;
                recovery.completed_last_line = true;
            }
        }

        let (records, duplicates) = first_of_each_key(parsed.records);
        recovery.duplicates = duplicates;
        let keys = records.iter().map(EpisodeRecord::key).collect();

        let log = RecordLog {
            path,
            file,
            keys,
            recovery,
        };
        Ok((log, records))
    }

    /// Appends one record as one line and flushes it. A second record for a
    /// (baseline, episode) already in the log is refused: on resume it would be
    /// ignored anyway (first wins), so writing it would only hide a caller bug.
    pub fn append(&mut self, rec: &EpisodeRecord) -> Result<(), EvalError> {
        let key = rec.key();
        if self.keys.contains(&key) {
            return Err(EvalError::DuplicateAppend {
                path: self.path.clone(),
                baseline: key.0,
                episode: key.1,
            });
        }
        let finite_checks = [
            ("spl", Some(rec.spl)),
            ("path_length", Some(rec.path_length)),
            ("dts", rec.dts),
        ];
        for (field, value) in finite_checks {
            if let Some(value) = value.filter(|v| !v.is_finite()) {
                return Err(EvalError::NonFinite {
                    path: self.path.clone(),
                    baseline: key.0,
                    episode: key.1,
                    field,
                    value,
                });
            }
        }
        let mut line = serde_json::to_vec(rec).map_err(|source| EvalError::Encode {
            path: self.path.clone(),
            source,
        })?;
        line.push(b'\n');
        // One write of the whole line on an unbuffered file: a kill leaves either
        // nothing or a prefix of this line, which resume drops.
        let io = |action: &'static str| {
            let path = self.path.clone();
            move |source| EvalError::Io {
                path,
                action,
                source,
            }
        };
        self.file.write_all(&line).map_err(io("append"))?;
        self.file.flush().map_err(io("flush"))?;
        self.keys.insert(key);
        Ok(())
    }

    /// Whether a record for (baseline, episode) is already in the log — for the
    /// runner to skip finished episodes on resume.
    pub fn contains(&self, baseline: &str, episode: &str) -> bool {
        self.keys
            .contains(&(baseline.to_string(), episode.to_string()))
    }

    /// Number of distinct records in the log (read back plus appended).
    pub fn len(&self) -> usize {
        self.keys.len()
    }

    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// What resuming repaired or ignored; [`Recovery::is_clean`] when nothing.
    pub fn recovery(&self) -> &Recovery {
        &self.recovery
    }
}

/// Reads all records of a finished `episodes.jsonl` without opening it for
/// writing (for `report`-style commands). Same rules as resuming, except that
/// nothing is repaired on disk.
pub fn read_records(path: &Path) -> Result<(Vec<EpisodeRecord>, Recovery), EvalError> {
    let bytes = fs::read(path).map_err(|source| EvalError::Io {
        path: path.to_path_buf(),
        action: "read",
        source,
    })?;
    let parsed = parse(path, &bytes)?;
    let mut recovery = Recovery {
        dropped_last_line: parsed.dropped_last_line,
        ..Recovery::default()
    };
    let (records, duplicates) = first_of_each_key(parsed.records);
    recovery.duplicates = duplicates;
    Ok((records, recovery))
}

/// Replaces `dir/episodes.jsonl` with `records` in the canonical order (by
/// baseline name, then episode id), atomically: the new file is written beside
/// it and renamed over it, so a kill leaves the old log or the new one, never
/// a mix. A finished run and a merge of its shards write the same bytes.
pub fn write_records_sorted(dir: &Path, records: &[EpisodeRecord]) -> Result<(), EvalError> {
    let path = dir.join(RECORDS_FILE);
    let mut sorted: Vec<&EpisodeRecord> = records.iter().collect();
    sorted.sort_by_key(|r| r.key());
    let mut bytes = Vec::new();
    for r in sorted {
        serde_json::to_writer(&mut bytes, r).map_err(|source| EvalError::Encode {
            path: path.clone(),
            source,
        })?;
        bytes.push(b'\n');
    }
    let tmp = dir.join(format!(".{RECORDS_FILE}.tmp"));
    let io = |path: &Path, action: &'static str| {
        let path = path.to_path_buf();
        move |source| EvalError::Io {
            path,
            action,
            source,
        }
    };
    let mut f = File::create(&tmp).map_err(io(&tmp, "create"))?;
    f.write_all(&bytes).map_err(io(&tmp, "write"))?;
    // The old log is replaced only by a complete new one.
    f.sync_all().map_err(io(&tmp, "sync"))?;
    fs::rename(&tmp, &path).map_err(io(&path, "replace"))
}

/// Keeps the first record of each (baseline, episode) key, in file order.
fn first_of_each_key(
    numbered: Vec<(usize, EpisodeRecord)>,
) -> (Vec<EpisodeRecord>, Vec<DuplicateKey>) {
    let mut first_line = HashMap::new();
    let mut records = Vec::with_capacity(numbered.len());
    let mut duplicates = Vec::new();
    for (line, rec) in numbered {
        let key = rec.key();
        if let Some(&first) = first_line.get(&key) {
            duplicates.push(DuplicateKey {
                baseline: key.0,
                episode: key.1,
                first_line: first,
                line,
            });
        } else {
            first_line.insert(key, line);
            records.push(rec);
        }
    }
    (records, duplicates)
}

struct Parsed {
    /// (1-based line number, record), in file order, repeats included.
    records: Vec<(usize, EpisodeRecord)>,
    /// Byte length of the file up to and including the last good line's `\n` (or
    /// its end, when it lacks one).
    good_len: u64,
    missing_newline: bool,
    dropped_last_line: Option<usize>,
}

fn parse(path: &Path, bytes: &[u8]) -> Result<Parsed, EvalError> {
    // Split by hand (not `lines()`): the offsets are needed for truncation and the
    // bytes of a partial write need not be valid UTF-8.
    let mut lines = Vec::new();
    let mut start = 0;
    while start < bytes.len() {
        let end = bytes[start..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |i| start + i);
        let terminated = end < bytes.len();
        lines.push((start, end, terminated));
        start = end + 1;
    }
    let last_nonblank = lines.iter().rposition(|&(s, e, _)| !is_blank(&bytes[s..e]));

    let mut parsed = Parsed {
        records: Vec::new(),
        good_len: 0,
        missing_newline: false,
        dropped_last_line: None,
    };
    for (i, &(s, e, terminated)) in lines.iter().enumerate() {
        let text = &bytes[s..e];
        if is_blank(text) {
            continue;
        }
        match serde_json::from_slice::<EpisodeRecord>(text) {
            Ok(rec) => {
                parsed.records.push((i + 1, rec));
                parsed.good_len = if terminated { e as u64 + 1 } else { e as u64 };
                parsed.missing_newline = !terminated;
            }
            // Only a line the file ends inside can be a partial append.
            Err(_) if Some(i) == last_nonblank && !terminated => {
                parsed.dropped_last_line = Some(i + 1);
            }
            Err(source) => {
                return Err(EvalError::BadLine {
                    path: path.to_path_buf(),
                    line: i + 1,
                    source,
                })
            }
        }
    }
    Ok(parsed)
}

fn is_blank(text: &[u8]) -> bool {
    text.iter().all(u8::is_ascii_whitespace)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Group;

    fn rec(baseline: &str, episode: &str, success: bool) -> EpisodeRecord {
        EpisodeRecord {
            baseline: baseline.into(),
            episode: episode.into(),
            scene: "house_000".into(),
            goal: "chair".into(),
            group: Group::Big,
            success,
            spl: if success { 0.5 } else { 0.0 },
            dts: Some(if success { 0.0 } else { 2.25 }),
            steps: 120,
            path_length: 7.5,
            collisions: 3,
            error: None,
            seed: 42,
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
        }
    }

    fn tempdir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!(
            "navlab-jsonl-{name}-{}-{:?}",
            std::process::id(),
            std::thread::current().id()
        ));
        let _ = fs::remove_dir_all(&dir);
        dir
    }

    fn lines_of(path: &Path) -> Vec<String> {
        fs::read_to_string(path)
            .unwrap()
            .lines()
            .map(String::from)
            .collect()
    }

    #[test]
    fn kill_resume_append_loses_nothing_and_duplicates_nothing() {
        let dir = tempdir("kill");
        let first: Vec<_> = (0..5)
            .map(|i| rec("a", &format!("ep{i}"), i % 2 == 0))
            .collect();
        {
            let (mut log, old) = RecordLog::open(&dir.join("run"), false).unwrap();
            assert!(old.is_empty());
            for r in &first {
                log.append(r).unwrap();
            }
        }
        let path = dir.join("run").join(RECORDS_FILE);
        // "Kill" mid-write: half of a sixth line.
        let sixth = serde_json::to_string(&rec("a", "ep5", true)).unwrap();
        let mut f = OpenOptions::new().append(true).open(&path).unwrap();
        f.write_all(&sixth.as_bytes()[..sixth.len() / 2]).unwrap();
        drop(f);

        let (mut log, old) = RecordLog::open(&dir.join("run"), true).unwrap();
        assert_eq!(old, first);
        assert_eq!(log.recovery().dropped_last_line, Some(6));
        assert!(log.contains("a", "ep4") && !log.contains("a", "ep5"));
        let more: Vec<_> = (5..8).map(|i| rec("a", &format!("ep{i}"), true)).collect();
        for r in &more {
            log.append(r).unwrap();
        }
        drop(log);

        let (log, all) = RecordLog::open(&dir.join("run"), true).unwrap();
        assert!(log.recovery().is_clean(), "{}", log.recovery());
        let expected: Vec<_> = first.iter().chain(&more).cloned().collect();
        assert_eq!(all, expected);
        assert_eq!(lines_of(&path).len(), 8);
        let (read, recovery) = read_records(&path).unwrap();
        assert_eq!(read, expected);
        assert!(recovery.is_clean());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn complete_last_line_without_newline_is_kept() {
        let dir = tempdir("nonl");
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join(RECORDS_FILE);
        let a = rec("a", "ep0", true);
        let b = rec("a", "ep1", false);
        let text = format!(
            "{}\n{}",
            serde_json::to_string(&a).unwrap(),
            serde_json::to_string(&b).unwrap()
        );
        fs::write(&path, text).unwrap();
        let (mut log, old) = RecordLog::open(&dir, true).unwrap();
        assert_eq!(old, vec![a.clone(), b.clone()]);
        assert!(log.recovery().completed_last_line);
        let c = rec("a", "ep2", true);
        log.append(&c).unwrap();
        drop(log);
        let (_, all) = RecordLog::open(&dir, true).unwrap();
        assert_eq!(all, vec![a, b, c]);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bad_middle_line_is_an_error_with_its_line_number() {
        let dir = tempdir("bad");
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join(RECORDS_FILE);
        let good = serde_json::to_string(&rec("a", "ep0", true)).unwrap();
        let good2 = serde_json::to_string(&rec("a", "ep2", true)).unwrap();
        fs::write(&path, format!("{good}\n{{\"baseline\": 3\n{good2}\n")).unwrap();
        let err = RecordLog::open(&dir, true).unwrap_err();
        assert!(matches!(err, EvalError::BadLine { line: 2, .. }), "{err:?}");
        let msg = err.to_string();
        assert!(msg.contains(RECORDS_FILE) && msg.contains(":2:"), "{msg}");
        // Nothing was repaired on disk.
        assert_eq!(lines_of(&path).len(), 3);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn unterminated_garbled_last_line_after_blank_lines_is_dropped() {
        let dir = tempdir("garbled");
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join(RECORDS_FILE);
        let good = serde_json::to_string(&rec("a", "ep0", true)).unwrap();
        let mut bytes = format!("{good}\n\n").into_bytes();
        bytes.extend_from_slice(&[0xff, 0xfe, b'{']);
        fs::write(&path, bytes).unwrap();
        let (log, old) = RecordLog::open(&dir, true).unwrap();
        assert_eq!(old.len(), 1);
        assert_eq!(log.recovery().dropped_last_line, Some(3));
        assert!(log.recovery().to_string().contains("runs again"));
        drop(log);
        assert_eq!(fs::read_to_string(&path).unwrap(), format!("{good}\n"));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn complete_garbage_last_line_is_an_error_not_an_interrupted_write() {
        let dir = tempdir("garbage_last");
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join(RECORDS_FILE);
        let good = serde_json::to_string(&rec("a", "ep0", true)).unwrap();
        // Newline-terminated, then blank lines: a whole line, not a partial append.
        let text = format!("{good}\n{{\"baseline\": \"a\", \"episode\"}}\n\n");
        fs::write(&path, &text).unwrap();
        for resume in [true, false] {
            let err = RecordLog::open(&dir, resume).unwrap_err();
            assert!(matches!(err, EvalError::BadLine { line: 2, .. }), "{err:?}");
            let msg = err.to_string();
            assert!(msg.contains(&format!("{RECORDS_FILE}:2:")), "{msg}");
            assert!(msg.contains("fix or delete that line"), "{msg}");
        }
        // Nothing dropped or truncated: the user decides what the line was.
        assert_eq!(fs::read_to_string(&path).unwrap(), text);
        let err = read_records(&path).unwrap_err();
        assert!(matches!(err, EvalError::BadLine { line: 2, .. }), "{err:?}");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn non_resume_over_existing_results_errors() {
        let dir = tempdir("noresume");
        {
            let (mut log, _) = RecordLog::open(&dir, false).unwrap();
            log.append(&rec("a", "ep0", true)).unwrap();
        }
        let err = RecordLog::open(&dir, false).unwrap_err();
        assert!(matches!(err, EvalError::ExistingResults { records: 1, .. }));
        let msg = err.to_string();
        assert!(msg.contains("--resume") && msg.contains("--out"), "{msg}");
        // The finished result is still there.
        assert_eq!(lines_of(&dir.join(RECORDS_FILE)).len(), 1);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn empty_existing_file_is_not_an_error() {
        let dir = tempdir("empty");
        fs::create_dir_all(&dir).unwrap();
        fs::write(dir.join(RECORDS_FILE), "\n").unwrap();
        let (mut log, old) = RecordLog::open(&dir, false).unwrap();
        assert!(old.is_empty() && log.is_empty());
        log.append(&rec("a", "ep0", true)).unwrap();
        drop(log);
        assert_eq!(lines_of(&dir.join(RECORDS_FILE)).len(), 1);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn duplicate_keys_keep_the_first_and_are_reported() {
        let dir = tempdir("dup");
        fs::create_dir_all(&dir).unwrap();
        let a0 = rec("a", "ep0", true);
        let a0_again = rec("a", "ep0", false);
        let b0 = rec("b", "ep0", false);
        let text: String = [&a0, &b0, &a0_again]
            .iter()
            .map(|r| serde_json::to_string(r).unwrap() + "\n")
            .collect();
        fs::write(dir.join(RECORDS_FILE), text).unwrap();
        let (mut log, old) = RecordLog::open(&dir, true).unwrap();
        assert_eq!(old, vec![a0.clone(), b0]);
        assert_eq!(
            log.recovery().duplicates,
            vec![DuplicateKey {
                baseline: "a".into(),
                episode: "ep0".into(),
                first_line: 1,
                line: 3,
            }]
        );
        assert!(log.recovery().to_string().contains("line 3"));
        let err = log.append(&a0).unwrap_err();
        assert!(matches!(err, EvalError::DuplicateAppend { .. }));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn non_finite_values_are_refused() {
        let dir = tempdir("nan");
        let (mut log, _) = RecordLog::open(&dir, false).unwrap();
        let mut r = rec("a", "ep0", true);
        r.spl = f64::NAN;
        let err = log.append(&r).unwrap_err();
        assert!(matches!(err, EvalError::NonFinite { field: "spl", .. }));
        r.spl = 0.5;
        r.dts = Some(f64::INFINITY);
        assert!(log.append(&r).is_err());
        r.dts = None;
        log.append(&r).unwrap();
        drop(log);
        assert_eq!(lines_of(&dir.join(RECORDS_FILE)).len(), 1);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn log_can_move_to_a_writer_thread() {
        fn assert_send<T: Send>() {}
        assert_send::<RecordLog>();
        let dir = tempdir("thread");
        let (mut log, _) = RecordLog::open(&dir, false).unwrap();
        let (tx, rx) = std::sync::mpsc::channel::<EpisodeRecord>();
        let writer = std::thread::spawn(move || {
            for r in rx {
                log.append(&r).unwrap();
            }
            log.len()
        });
        let workers: Vec<_> = (0..4)
            .map(|w| {
                let tx = tx.clone();
                std::thread::spawn(move || {
                    for i in 0..10 {
                        tx.send(rec("a", &format!("w{w}-{i}"), true)).unwrap();
                    }
                })
            })
            .collect();
        drop(tx);
        for w in workers {
            w.join().unwrap();
        }
        assert_eq!(writer.join().unwrap(), 40);
        let (_, all) = RecordLog::open(&dir, true).unwrap();
        assert_eq!(all.len(), 40);
        fs::remove_dir_all(&dir).unwrap();
    }
}
