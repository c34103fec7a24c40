//! The output directory of a run, owned by it while it runs (rank 0):
//! - a lock (`.fracporo.lock`, the pid and host of the run) taken atomically: a second run into the
//!   same directory is refused while the first one lives; a lock whose process has died is taken
//!   over;
//! - every file an earlier run left under the case's names (VTU, PVTU and their pieces, PVD,
//!   fracture VTU, line CSV and PNG, summary.json, unfinished temporary files) removed at the
//!   start, so that what the directory holds is what this run wrote;
//! - `summary.json` with `"status": "running"` from the start, updated at every output time, and
//!   at the end `ok`, `failed: <why>` or `interrupted`.

use crate::error::AppError;
use std::path::{Path, PathBuf};

/// The name of the lock file in an output directory.
pub const LOCK_FILE: &str = ".fracporo.lock";

/// The output directory of this run (rank 0); the lock goes with it.
pub struct RunDir {
    dir: PathBuf,
    lock: PathBuf,
}

impl RunDir {
    /// Creates `dir`, takes its lock and removes what an earlier run of `case_name` left there.
    pub fn claim(dir: &Path, case_name: &str) -> Result<RunDir, AppError> {
        std::fs::create_dir_all(dir).map_err(|e| {
            AppError::Run(format!(
                "cannot create output directory `{}`: {e}; pass --out DIR",
                dir.display()
            ))
        })?;
        let lock = dir.join(LOCK_FILE);
        take_lock(&lock, dir)?;
        let run = RunDir {
            dir: dir.to_path_buf(),
            lock,
        };
        run.remove_earlier_run(case_name)?;
        Ok(run)
    }

    /// `summary.json` of this run.
    pub fn summary_path(&self) -> PathBuf {
        self.dir.join("summary.json")
    }

    /// Sets the `status` of the summary written so far (a minimal one if there is none).
    pub fn set_status(&self, case_name: &str, status: &str) -> std::io::Result<()> {
        let path = self.summary_path();
        let mut value: serde_json::Value = std::fs::read_to_string(&path)
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or_else(|| {
                serde_json::to_value(super::Summary::new(case_name, case_name)).expect("summary")
            });
        value["status"] = serde_json::Value::String(status.to_string());
        let mut text = serde_json::to_string_pretty(&value).expect("summary serializes");
        text.push('\n');
        super::write_atomic(&path, text.as_bytes())
    }

    /// Removes every file of `dir` named like an output of `case_name`, and the piece
    /// directories of earlier parallel runs.
    fn remove_earlier_run(&self, case_name: &str) -> Result<(), AppError> {
        let entries = std::fs::read_dir(&self.dir).map_err(|e| self.io_error(e))?;
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            let path = entry.path();
            if path.is_dir() && is_piece_dir(case_name, &name) {
                for piece in std::fs::read_dir(&path).into_iter().flatten().flatten() {
                    let pname = piece.file_name().to_string_lossy().into_owned();
                    if piece.path().is_file() && is_output_file(case_name, &pname) {
                        std::fs::remove_file(piece.path()).map_err(|e| self.io_error(e))?;
                    }
                }
                let _ = std::fs::remove_dir(&path);
            } else if path.is_file() && is_output_file(case_name, &name) {
                std::fs::remove_file(&path).map_err(|e| self.io_error(e))?;
            }
        }
        Ok(())
    }

    fn io_error(&self, e: std::io::Error) -> AppError {
        AppError::Run(format!(
            "cannot clear the earlier results in `{}`: {e}; pass another --out DIR",
            self.dir.display()
        ))
    }
}

impl Drop for RunDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.lock);
    }
}

/// This process's identity in a lock: `pid host`.
fn identity() -> String {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap_or_default();
    format!("{} {}", std::process::id(), host.trim())
}

/// Takes the lock `lock` of `dir`, or says which run holds it.
fn take_lock(lock: &Path, dir: &Path) -> Result<(), AppError> {
    use std::io::Write;
    for _ in 0..2 {
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(lock)
        {
            Ok(mut f) => {
                return f
                    .write_all(identity().as_bytes())
                    .and_then(|_| f.sync_all())
                    .map_err(|e| AppError::Run(format!("cannot write {}: {e}", lock.display())));
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let holder = std::fs::read_to_string(lock).unwrap_or_default();
                if holder_alive(&holder) {
                    let pid = holder.split_whitespace().next().unwrap_or("?");
                    return Err(AppError::Input(format!(
                        "output directory `{}` is in use by another run (process {pid}, lock file {}); wait for it to end or pass another --out DIR",
                        dir.display(),
                        lock.display()
                    )));
                }
                // The run that took it has ended without removing it: take it over.
                let _ = std::fs::remove_file(lock);
            }
            Err(e) => {
                return Err(AppError::Run(format!(
                    "cannot create the lock {}: {e}; pass another --out DIR",
                    lock.display()
                )))
            }
        }
    }
    Err(AppError::Run(format!(
        "cannot take the lock {}: another run keeps taking it; pass another --out DIR",
        lock.display()
    )))
}

/// Whether the run named in a lock (`pid host`) is alive: on this host, its process exists; on
/// another host (a shared file system) it is taken to be.
fn holder_alive(holder: &str) -> bool {
    let mut words = holder.split_whitespace();
    let (Some(pid), host) = (words.next(), words.next().unwrap_or("")) else {
        return false;
    };
    let here = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap_or_default();
    if host != here.trim() {
        return true;
    }
    pid.parse::<u32>()
        .is_ok_and(|p| p != std::process::id() && Path::new(&format!("/proc/{p}")).exists())
}

/// `NAME_DDDD...` (an output number after the case name), and what follows it.
fn after_number<'a>(case_name: &str, name: &'a str) -> Option<&'a str> {
    let rest = name.strip_prefix(case_name)?.strip_prefix('_')?;
    let digits = rest.bytes().take_while(u8::is_ascii_digit).count();
    (digits >= 4).then(|| &rest[digits..])
}

/// The directory of the pieces of one output time: `NAME_DDDD`.
fn is_piece_dir(case_name: &str, name: &str) -> bool {
    after_number(case_name, name) == Some("")
}

/// A file a run of `case_name` writes (or a temporary file of one, `.NAME.tmp.*`).
fn is_output_file(case_name: &str, name: &str) -> bool {
    if let Some(inner) = name.strip_prefix('.') {
        if let Some((target, _)) = inner.split_once(".tmp.") {
            return is_output_file(case_name, target);
        }
    }
    if name == "summary.json" || name == format!("{case_name}.pvd") {
        return true;
    }
    if let Some(rest) = after_number(case_name, name) {
        // NAME_DDDD.vtu, .pvtu, _fractures.vtu, and the pieces NAME_DDDD_R.vtu.
        let piece = rest
            .strip_prefix('_')
            .and_then(|r| r.strip_suffix(".vtu"))
            .is_some_and(|r| !r.is_empty() && r.bytes().all(|b| b.is_ascii_digit()));
        return matches!(rest, ".vtu" | ".pvtu" | "_fractures.vtu") || piece;
    }
    // NAME_line_LINE_DDDD.csv, .png, _displacement.png.
    let Some(rest) = name
        .strip_prefix(case_name)
        .and_then(|r| r.strip_prefix("_line_"))
    else {
        return false;
    };
    let Some(stem) = [".csv", "_displacement.png", ".png"]
        .iter()
        .find_map(|s| rest.strip_suffix(s))
    else {
        return false;
    };
    let digits = stem.bytes().rev().take_while(u8::is_ascii_digit).count();
    digits >= 4 && stem[..stem.len() - digits].ends_with('_')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_outputs_of_a_case_are_recognised_and_nothing_else() {
        let c = "sneddon";
        for name in [
            "summary.json",
            "sneddon.pvd",
            "sneddon_0000.vtu",
            "sneddon_0012.pvtu",
            "sneddon_0003_fractures.vtu",
            "sneddon_0003_1.vtu",
            "sneddon_line_x5_0002.csv",
            "sneddon_line_x5_0002.png",
            "sneddon_line_a_b_0002_displacement.png",
            ".sneddon_0001.vtu.tmp.123.4",
            ".summary.json.tmp.9.9",
        ] {
            assert!(is_output_file(c, name), "{name}");
        }
        for name in [
            "notes.txt",
            "sneddon.toml",
            "sneddon-inclined.pvd",
            "sneddon_inclined_0000.vtu",
            "sneddon_01.vtu",
            "sneddon_0000.vtu.bak",
            "sneddon_line_x5.csv",
            "other_0000.vtu",
            ".fracporo.lock",
        ] {
            assert!(!is_output_file(c, name), "{name}");
        }
        assert!(is_piece_dir(c, "sneddon_0004"));
        assert!(!is_piece_dir(c, "sneddon_0004_fractures.vtu"));
        assert!(!is_piece_dir(c, "sneddon_x"));
    }

    #[test]
    fn a_lock_of_a_dead_process_is_taken_over_and_a_live_one_refuses() {
        let dir = tempfile::tempdir().unwrap();
        let lock = dir.path().join(LOCK_FILE);
        // pid 0 never names a live user process here.
        let host = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap_or_default();
        std::fs::write(&lock, format!("999999999 {}", host.trim())).unwrap();
        take_lock(&lock, dir.path()).expect("stale lock taken over");
        assert_eq!(std::fs::read_to_string(&lock).unwrap(), identity());
        // A live process (pid 1) holds it.
        std::fs::write(&lock, format!("1 {}", host.trim())).unwrap();
        let e = take_lock(&lock, dir.path()).unwrap_err();
        assert!(
            e.to_string().contains("in use by another run (process 1"),
            "{e}"
        );
        assert_eq!(e.exit_code(), 2);
    }
}
