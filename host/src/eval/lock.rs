//! `DIR/navlab.lock`: one process at a time writes a run's output folder.
//!
//! Two `navlab run` on one `--out` would both append every record. The lock is an
//! OS advisory lock (`flock` on Unix, `LockFileEx` on Windows, through std's
//! `File::try_lock`) on a file in the folder, so it dies with the process that
//! holds it: a crashed or killed run never leaves a stale lock behind. The file
//! also holds who took it (pid, host, start time, command), for the second process
//! to say so; its content is only a message, the OS lock is what counts.
//!
//! The file is never deleted: deleting a lock file races with a process that has
//! just opened it (it would lock the deleted file while a third creates a new one).

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

/// File name of the lock inside a run's output directory.
pub const LOCK_FILE: &str = "navlab.lock";

#[derive(Debug, thiserror::Error)]
pub enum LockError {
    #[error("{}: cannot {action}: {source}", path.display())]
    Io {
        path: PathBuf,
        action: &'static str,
        #[source]
        source: std::io::Error,
    },
    #[error(
        "{} is in use by another navlab process ({holder}); wait for it to finish, \
         or choose another --out directory",
        dir.display()
    )]
    Held {
        dir: PathBuf,
        /// Who holds it, as written in the lock file.
        holder: String,
    },
}

/// The held lock of an output folder; released when dropped (or when the process
/// ends, however it ends).
#[derive(Debug)]
pub struct OutDirLock {
    path: PathBuf,
    // Held for its lock: closing the file releases it.
    _file: File,
}

impl OutDirLock {
    /// Creates `dir` if needed and locks it, or says who holds it. Waits at most
    /// a second (see below): a second run on one folder is a mistake to report,
    /// not a queue.
    pub fn acquire(dir: &Path, command: &str) -> Result<OutDirLock, LockError> {
        std::fs::create_dir_all(dir).map_err(|source| LockError::Io {
            path: dir.to_path_buf(),
            action: "create the output directory",
            source,
        })?;
        let path = dir.join(LOCK_FILE);
        let io = |action: &'static str| {
            let path = path.clone();
            move |source| LockError::Io {
                path,
                action,
                source,
            }
        };
        // Not truncated on open: the holder's note must survive a second opener.
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(io("open the lock file"))?;
        // A status probe ([`OutDirLock::holder`]) holds a shared lock for an
        // instant; a run starting then must not mistake it for a holder, so a
        // lock found taken is tried again for a second before it counts as held.
        let mut attempt = file.try_lock();
        for _ in 0..10 {
            if !matches!(attempt, Err(std::fs::TryLockError::WouldBlock)) {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(100));
            attempt = file.try_lock();
        }
        match attempt {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let mut note = String::new();
                // The holder may not have written its note yet (a moment after
                // taking the lock); say so rather than print an empty name.
                let _ = file.read_to_string(&mut note);
                let holder = describe(note.trim());
                return Err(LockError::Held {
                    dir: dir.to_path_buf(),
                    holder,
                });
            }
            Err(std::fs::TryLockError::Error(source)) => {
                return Err(LockError::Io {
                    path,
                    action: "lock",
                    source,
                })
            }
        }
        let note = Holder::this_process(command).to_note();
        file.set_len(0).map_err(io("truncate the lock file"))?;
        file.seek(SeekFrom::Start(0))
            .map_err(io("write the lock file"))?;
        file.write_all(note.as_bytes())
            .map_err(io("write the lock file"))?;
        file.flush().map_err(io("write the lock file"))?;
        Ok(OutDirLock { path, _file: file })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Who holds `dir`'s lock right now, or `None` when no process does (or the
    /// folder has no lock file). For status reports: it takes a *shared* lock for
    /// an instant and never creates or writes the file, so it does not disturb a
    /// run; a run starting in that same instant tries again (see `acquire`).
    pub fn holder(dir: &Path) -> Result<Option<String>, LockError> {
        let path = dir.join(LOCK_FILE);
        let mut file = match File::open(&path) {
            Ok(f) => f,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(source) => {
                return Err(LockError::Io {
                    path,
                    action: "open the lock file",
                    source,
                })
            }
        };
        match file.try_lock_shared() {
            Ok(()) => Ok(None),
            Err(std::fs::TryLockError::WouldBlock) => {
                let mut note = String::new();
                let _ = file.read_to_string(&mut note);
                Ok(Some(describe(note.trim())))
            }
            Err(std::fs::TryLockError::Error(source)) => Err(LockError::Io {
                path,
                action: "probe the lock",
                source,
            }),
        }
    }
}

/// Who took a lock; written into the lock file as `key = value` lines.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Holder {
    pub pid: u32,
    pub host: String,
    /// Seconds since the Unix epoch.
    pub started: u64,
    pub command: String,
}

impl Holder {
    fn this_process(command: &str) -> Holder {
        Holder {
            pid: std::process::id(),
            host: host_name(),
            started: SystemTime::now()
                .duration_since(UNIX_EPOCH)
                .map_or(0, |d| d.as_secs()),
            command: command.to_string(),
        }
    }

    fn to_note(&self) -> String {
        format!(
            "pid = {}\nhost = {}\nstarted = {}\ncommand = {}\n",
            self.pid, self.host, self.started, self.command
        )
    }

    /// Reads a note back; `None` when it is not one (empty, or written by
    /// something else).
    pub fn from_note(text: &str) -> Option<Holder> {
        let mut fields = std::collections::HashMap::new();
        for line in text.lines() {
            if let Some((k, v)) = line.split_once(" = ") {
                fields.insert(k.trim(), v.trim());
            }
        }
        Some(Holder {
            pid: fields.get("pid")?.parse().ok()?,
            host: fields.get("host")?.to_string(),
            started: fields.get("started")?.parse().ok()?,
            command: fields.get("command").unwrap_or(&"").to_string(),
        })
    }
}

fn describe(note: &str) -> String {
    match Holder::from_note(note) {
        Some(h) => format!(
            "pid {} on {}, started {}{}",
            h.pid,
            h.host,
            utc_time(h.started),
            if h.command.is_empty() {
                String::new()
            } else {
                format!(": {}", h.command)
            }
        ),
        None if note.is_empty() => "it has not written who it is yet".into(),
        None => format!("its lock file says: {note}"),
    }
}

/// The machine's name: a lock on a shared file system may be held from another
/// machine, where its pid means nothing here.
fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .ok()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .or_else(|| std::env::var("COMPUTERNAME").ok())
        .unwrap_or_else(|| "an unknown host".into())
}

/// `YYYY-MM-DD hh:mm:ss UTC` from Unix seconds (civil-from-days, proleptic
/// Gregorian), to avoid a date crate for one message.
pub fn utc_time(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02} {:02}:{:02}:{:02} UTC",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tempdir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("navlab-lock-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn a_second_lock_on_one_folder_is_refused_naming_the_holder() {
        let dir = tempdir("second");
        let first = OutDirLock::acquire(&dir, "navlab run a.rhai").unwrap();
        // flock locks belong to an open file description: a second open in the same
        // process conflicts just as another process would.
        let err = OutDirLock::acquire(&dir, "navlab run b.rhai").unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, LockError::Held { .. }), "{err:?}");
        assert!(
            msg.contains(&format!("pid {}", std::process::id())),
            "{msg}"
        );
        assert!(
            msg.contains("navlab run a.rhai") && msg.contains("UTC"),
            "{msg}"
        );
        assert!(
            msg.contains(&dir.display().to_string()) && msg.contains("--out"),
            "{msg}"
        );
        // Released with its holder: the folder can be taken again.
        drop(first);
        let again = OutDirLock::acquire(&dir, "navlab run b.rhai").unwrap();
        let note = std::fs::read_to_string(again.path()).unwrap();
        assert_eq!(
            Holder::from_note(&note).unwrap().command,
            "navlab run b.rhai"
        );
        drop(again);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_lock_file_left_by_a_dead_process_is_not_a_lock() {
        let dir = tempdir("stale");
        std::fs::create_dir_all(&dir).unwrap();
        // What a killed run leaves: its note, but no process holding the OS lock.
        std::fs::write(
            dir.join(LOCK_FILE),
            "pid = 999999\nhost = elsewhere\nstarted = 0\ncommand = navlab run x\n",
        )
        .unwrap();
        let lock = OutDirLock::acquire(&dir, "navlab run y").unwrap();
        let h = Holder::from_note(&std::fs::read_to_string(lock.path()).unwrap()).unwrap();
        assert_eq!(
            (h.pid, h.command.as_str()),
            (std::process::id(), "navlab run y")
        );
        drop(lock);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn utc_time_matches_known_dates() {
        assert_eq!(utc_time(0), "1970-01-01 00:00:00 UTC");
        assert_eq!(utc_time(951_782_400), "2000-02-29 00:00:00 UTC");
        assert_eq!(utc_time(1_700_000_000), "2023-11-14 22:13:20 UTC");
    }
}
