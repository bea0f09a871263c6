//! Run folders: every run writes into a folder of its own, so no run truncates, deletes or
//! shares another run's files.
//!
//! - Without `--out`, a run gets `<parent>/<run id>/` (run id `YYYYmmdd-HHMMSS-<pid>`, created
//!   with `mkdir`, which fails rather than share), and `<parent>/latest` points to the newest
//!   complete run.
//! - With `--out DIR`, DIR must be new or empty: a folder holding another run's files is
//!   refused, never overwritten.
//! - While a run writes, its folder holds `RUNNING` (the writer's pid; created exclusively, so
//!   a second writer is refused) and the recording is `trajectory.csv.partial`. A complete run
//!   renames it to `trajectory.csv` and removes `RUNNING`; what a crashed run leaves still has
//!   both, and is never mistaken for a finished run.

use std::io::Write;
use std::path::{Path, PathBuf};

/// The marker of a folder being written.
pub const RUNNING_MARKER: &str = "RUNNING";
/// The suffix of a file still being written.
pub const PARTIAL_SUFFIX: &str = ".partial";
/// The link to the newest complete run in a parent folder.
pub const LATEST_LINK: &str = "latest";

/// Why a run folder cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum RunFolderError {
    #[error("{path}: cannot create the run folder: {source}")]
    Create {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path} is in use by another run ({holder}); choose another --out")]
    InUse { path: PathBuf, holder: String },
    #[error("{path} holds an incomplete run ({holder}, no longer running): remove it or choose another --out")]
    Incomplete { path: PathBuf, holder: String },
    #[error("{path} already holds files ({first}, ...): a run never overwrites another run's files; choose another --out or remove them")]
    NotEmpty { path: PathBuf, first: String },
}

/// A folder this run owns until it completes.
#[derive(Debug)]
pub struct RunFolder {
    dir: PathBuf,
    /// The parent whose `latest` link follows this run, when the folder was chosen for it.
    parent: Option<PathBuf>,
}

/// `YYYYmmdd-HHMMSS-<pid>` (UTC).
pub fn run_id() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}{month:02}{day:02}-{:02}{:02}{:02}-{}",
        rem / 3600,
        rem / 60 % 60,
        rem % 60,
        std::process::id()
    )
}

fn pid_alive(pid: i32) -> bool {
    // SAFETY: kill with signal 0 only checks that the process exists.
    pid > 0
        && (unsafe { libc::kill(pid, 0) } == 0
            || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM))
}

/// Refuses a folder that holds anything (another run, finished, running or crashed).
pub fn check_usable(dir: &Path) -> Result<(), RunFolderError> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(()); // does not exist yet (or cannot be read: creating it will say why)
    };
    let names: Vec<String> = entries
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    if names.iter().any(|n| n == RUNNING_MARKER) {
        let text = std::fs::read_to_string(dir.join(RUNNING_MARKER)).unwrap_or_default();
        let pid = text
            .split_whitespace()
            .nth(1)
            .and_then(|p| p.parse::<i32>().ok())
            .unwrap_or(0);
        let holder = format!("pid {pid}");
        return Err(if pid_alive(pid) {
            RunFolderError::InUse {
                path: dir.to_path_buf(),
                holder,
            }
        } else {
            RunFolderError::Incomplete {
                path: dir.to_path_buf(),
                holder,
            }
        });
    }
    match names.into_iter().min() {
        Some(first) => Err(RunFolderError::NotEmpty {
            path: dir.to_path_buf(),
            first,
        }),
        None => Ok(()),
    }
}

impl RunFolder {
    /// Takes `explicit` (new or empty), or a new `<default_parent>/<run id>`.
    pub fn create(explicit: Option<&Path>, default_parent: &Path) -> Result<Self, RunFolderError> {
        let (dir, parent) = match explicit {
            Some(dir) => (dir.to_path_buf(), None),
            None => (
                default_parent.join(run_id()),
                Some(default_parent.to_path_buf()),
            ),
        };
        check_usable(&dir)?;
        let create = |path: &Path, source| RunFolderError::Create {
            path: path.to_path_buf(),
            source,
        };
        std::fs::create_dir_all(&dir).map_err(|e| create(&dir, e))?;
        let marker = dir.join(RUNNING_MARKER);
        let mut file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&marker)
            .map_err(|e| match e.kind() {
                std::io::ErrorKind::AlreadyExists => RunFolderError::InUse {
                    path: dir.clone(),
                    holder: "another writer, just now".into(),
                },
                _ => create(&marker, e),
            })?;
        writeln!(file, "pid {}\nstarted {}", std::process::id(), run_id())
            .map_err(|e| create(&marker, e))?;
        // Another run may have taken the folder between the check and the marker.
        if let Err(RunFolderError::NotEmpty { first, .. }) = check_others(&dir) {
            let _ = std::fs::remove_file(&marker);
            return Err(RunFolderError::NotEmpty { path: dir, first });
        }
        Ok(RunFolder { dir, parent })
    }

    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// Where `name` is written until the run completes (`name.partial`).
    pub fn partial(&self, name: &str) -> PathBuf {
        self.dir.join(format!("{name}{PARTIAL_SUFFIX}"))
    }

    /// The run is complete: `partial` files get their names, `RUNNING` goes, and the parent's
    /// `latest` link points here.
    pub fn complete(self, partial_files: &[&str]) -> std::io::Result<()> {
        for name in partial_files {
            std::fs::rename(self.partial(name), self.dir.join(name))?;
        }
        std::fs::remove_file(self.dir.join(RUNNING_MARKER))?;
        if let Some(parent) = &self.parent {
            update_latest(parent, &self.dir)?;
        }
        Ok(())
    }

    /// Nothing was recorded (no controller came): the folder goes, if this run made it.
    pub fn abandon(self, partial_files: &[&str]) {
        for name in partial_files {
            let _ = std::fs::remove_file(self.partial(name));
        }
        let _ = std::fs::remove_file(self.dir.join(RUNNING_MARKER));
        let _ = std::fs::remove_dir(&self.dir); // only if empty
    }
}

/// Anything in `dir` besides this run's marker.
fn check_others(dir: &Path) -> Result<(), RunFolderError> {
    let first = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .find(|n| n != RUNNING_MARKER);
    match first {
        Some(first) => Err(RunFolderError::NotEmpty {
            path: dir.to_path_buf(),
            first,
        }),
        None => Ok(()),
    }
}

/// Points `<parent>/latest` at `run` (atomically: a new link renamed over the old one).
pub fn update_latest(parent: &Path, run: &Path) -> std::io::Result<()> {
    let target = run
        .file_name()
        .map_or_else(|| run.to_path_buf(), PathBuf::from);
    let tmp = parent.join(format!(".{LATEST_LINK}-{}", std::process::id()));
    let _ = std::fs::remove_file(&tmp);
    std::os::unix::fs::symlink(&target, &tmp)?;
    std::fs::rename(&tmp, parent.join(LATEST_LINK))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("armhil-runfolder-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn a_run_id_is_a_date_time_and_pid() {
        let id = run_id();
        let parts: Vec<&str> = id.split('-').collect();
        assert_eq!(parts.len(), 3, "{id}");
        assert_eq!(parts[0].len(), 8);
        assert!(parts[0].starts_with("20"), "{id}");
        assert_eq!(parts[1].len(), 6);
        assert_eq!(parts[2], std::process::id().to_string());
    }

    #[test]
    fn a_folder_in_use_or_holding_a_run_is_refused_and_a_complete_run_is_linked() {
        let parent = scratch("parent");
        let run = RunFolder::create(None, &parent).unwrap();
        let dir = run.path().to_path_buf();
        // While it runs, the folder is this process's.
        assert!(matches!(
            RunFolder::create(Some(&dir), &parent),
            Err(RunFolderError::InUse { .. })
        ));
        std::fs::write(run.partial("trajectory.csv"), "t\n").unwrap();
        run.complete(&["trajectory.csv"]).unwrap();
        assert!(dir.join("trajectory.csv").is_file());
        assert!(!dir.join(RUNNING_MARKER).exists());
        assert_eq!(
            std::fs::canonicalize(parent.join(LATEST_LINK)).unwrap(),
            std::fs::canonicalize(&dir).unwrap()
        );
        // Finished: never overwritten.
        assert!(matches!(
            RunFolder::create(Some(&dir), &parent),
            Err(RunFolderError::NotEmpty { .. })
        ));
        let _ = std::fs::remove_dir_all(parent);
    }

    #[test]
    fn what_a_crashed_run_left_is_called_incomplete() {
        let dir = scratch("crashed");
        std::fs::create_dir_all(&dir).unwrap();
        // A pid that cannot exist (above the kernel's limit).
        std::fs::write(dir.join(RUNNING_MARKER), "pid 2147483600\n").unwrap();
        std::fs::write(dir.join("trajectory.csv.partial"), "t\n").unwrap();
        assert!(matches!(
            check_usable(&dir),
            Err(RunFolderError::Incomplete { .. })
        ));
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn an_abandoned_run_leaves_nothing() {
        let parent = scratch("abandon");
        let run = RunFolder::create(None, &parent).unwrap();
        let dir = run.path().to_path_buf();
        std::fs::write(run.partial("trajectory.csv"), "t\n").unwrap();
        run.abandon(&["trajectory.csv"]);
        assert!(!dir.exists());
        let _ = std::fs::remove_dir_all(parent);
    }
}
