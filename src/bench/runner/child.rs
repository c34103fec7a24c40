//! The child `fracporo run` process of a [`Point`] (under `mpirun` for more than one rank, timed
//! by GNU time where it is installed) and what it leaves in its directory: the exit code, the
//! summary, peak memory and CPU time, and the [`Probe`] of its stdout. `--reuse` reads the same
//! directory back without running anything.

use super::point::{command_line, one_line, shown_command, Point};
use crate::bench::Probe;
use crate::output::csv::format_f64;
use crate::output::summary::Summary;
use std::fs::File;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

/// The outcome of one point.
#[derive(Debug, Clone)]
pub struct PointResult {
    pub point: Point,
    /// Directory name under the output directory, `point_k`.
    pub dir: String,
    pub ok: bool,
    /// Empty when ok, else why it failed (one line).
    pub message: String,
    pub exit_code: Option<i32>,
    /// Wall time of the child process as seen by the driver (includes MPI start-up).
    pub process_wall_s: f64,
    /// Peak resident set of the largest process of the run (GNU time `%M`), kB.
    pub peak_rss_kb: Option<u64>,
    /// CPU time (user + system) of the run and its processes (GNU time), s.
    pub cpu_s: Option<f64>,
    /// CPU time over (elapsed time x ranks): the share of a core each rank got (1 = a whole
    /// core; well below 1 on a machine loaded by other work).
    pub cpu_per_rank: Option<f64>,
    pub summary: Option<Summary>,
    /// What the child's stdout says (PETSc `-log_view`, `-mat_view ::ascii_info`, hypre statistics).
    pub probe: Probe,
    /// Every run of the point, in the order they ran (one unless the ladder repeats its points);
    /// the fields above are those of the fastest ([`fastest_run`]).
    pub runs: Vec<Run>,
}

/// One run of a point: its directory and its own total wall time (`None`: it failed).
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    pub dir: String,
    pub wall_total_s: Option<f64>,
}

/// The directory of run `run` (0-based) of point `k`: `point_k`, then `point_k_run2`, ...
pub fn run_dir(k: usize, run: u32) -> String {
    if run == 0 {
        format!("point_{k}")
    } else {
        format!("point_{k}_run{}", run + 1)
    }
}

/// The result of a point from its runs (in the order they ran, at least one): the fastest by its
/// own total wall time when every run succeeded, else the first that failed (its message says
/// which run it was). Every run is listed in [`PointResult::runs`].
pub fn fastest_run(runs: Vec<PointResult>) -> PointResult {
    let list: Vec<Run> = runs
        .iter()
        .map(|r| Run {
            dir: r.dir.clone(),
            wall_total_s: r.wall_s("total"),
        })
        .collect();
    let n = runs.len();
    let pick = match runs.iter().position(|r| !r.ok) {
        Some(k) => k,
        None => (0..n)
            .min_by(|&a, &b| {
                let t = |k: usize| list[k].wall_total_s.unwrap_or(f64::INFINITY);
                t(a).total_cmp(&t(b))
            })
            .unwrap_or(0),
    };
    let mut r = runs.into_iter().nth(pick).expect("a point has a run");
    if !r.ok && n > 1 {
        r.message = format!("run {} of {n}: {}", pick + 1, r.message);
    }
    r.runs = list;
    r
}

/// The most runs any point made (1 unless the ladder repeats its points).
pub fn runs_per_point(results: &[PointResult]) -> usize {
    results.iter().map(|r| r.runs.len()).max().unwrap_or(1)
}

impl PointResult {
    /// Phase `key` of the run's own `wall_time_s` (`None` unless it succeeded).
    pub fn wall_s(&self, key: &str) -> Option<f64> {
        self.summary
            .as_ref()
            .filter(|_| self.ok)
            .and_then(|s| s.wall_time_s.get(key).copied())
    }

    /// A point that has not run (yet): failed, with no message.
    fn new(p: &Point, dir_name: &str) -> PointResult {
        PointResult {
            point: p.clone(),
            dir: dir_name.to_string(),
            ok: false,
            message: String::new(),
            exit_code: None,
            process_wall_s: 0.0,
            peak_rss_kb: None,
            cpu_s: None,
            cpu_per_rank: None,
            summary: None,
            probe: Probe::default(),
            runs: Vec::new(),
        }
    }
}

const TIME_BIN: &str = "/usr/bin/time";
/// GNU time's output in a point directory: peak RSS (kB), elapsed, user and system time (s).
const TIME_FILE: &str = "time.txt";

/// Degrees of freedom of a run, summed over the fields.
pub fn total_dofs(s: &Summary) -> u64 {
    s.dofs.values().sum()
}

/// Every run's total wall time of a point, in the order they ran ("failed" for a failed one).
pub fn runs_text(r: &PointResult) -> String {
    let t: Vec<String> = r
        .runs
        .iter()
        .map(|x| {
            x.wall_total_s
                .map_or("failed".into(), |t| format!("{t:.3}"))
        })
        .collect();
    t.join(", ")
}

fn last_line(path: &Path) -> String {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| !l.is_empty())
        .unwrap_or("")
        .to_string()
}

pub fn run_point(exe: &str, p: &Point, dir_name: &str, out: &Path) -> PointResult {
    let dir = out.join(dir_name);
    let mut r = PointResult::new(p, dir_name);
    let _ = std::fs::remove_dir_all(&dir);
    if let Err(e) = std::fs::create_dir_all(&dir) {
        r.message = format!("cannot create `{}`: {e}", dir.display());
        return r;
    }
    let files = (|| -> std::io::Result<(File, File)> {
        Ok((
            File::create(dir.join("stdout.txt"))?,
            File::create(dir.join("stderr.txt"))?,
        ))
    })();
    let (so, se) = match files {
        Ok(f) => f,
        Err(e) => {
            r.message = format!("cannot create log files in `{}`: {e}", dir.display());
            return r;
        }
    };
    let line = command_line(exe, p, &dir);
    let time_file = dir.join(TIME_FILE);
    let timed = Path::new(TIME_BIN).is_file();
    let mut cmd = if timed {
        let mut c = Command::new(TIME_BIN);
        c.arg("-f")
            .arg("%M %e %U %S")
            .arg("-o")
            .arg(&time_file)
            .args(&line);
        c
    } else {
        let mut c = Command::new(&line[0]);
        c.args(&line[1..]);
        c
    };
    cmd.env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .stdin(Stdio::null())
        .stdout(so)
        .stderr(se);
    let t0 = Instant::now();
    let status = cmd.status();
    r.process_wall_s = t0.elapsed().as_secs_f64();
    let status = match status {
        Ok(s) => s,
        Err(e) => {
            r.message = format!("cannot start `{}`: {e}", line[0]);
            return r;
        }
    };
    r.exit_code = status.code();
    // What `--reuse` reads back: the exit code (or "signal") and the driver's wall time.
    let code = status
        .code()
        .map_or("signal".to_string(), |c| c.to_string());
    let _ = std::fs::write(
        dir.join("driver.txt"),
        format!(
            "{code} {}\n{}\n",
            format_f64(r.process_wall_s),
            shown_command(p, &dir)
        ),
    );
    collect_point(r, &dir, timed)
}

/// Fills a point's result from its directory: peak RSS, the failure message (from `stderr.txt`)
/// or the summary and the probe of `stdout.txt`. `r.exit_code` must be set (`None`: a signal).
fn collect_point(mut r: PointResult, dir: &Path, timed: bool) -> PointResult {
    if timed {
        // GNU time writes "Command exited with non-zero status N" before the values on failure.
        // Runs before the CPU times were recorded left only the peak RSS in maxrss_kb.txt.
        let mut line = last_line(&dir.join(TIME_FILE));
        if line.is_empty() {
            line = last_line(&dir.join("maxrss_kb.txt"));
        }
        let v: Vec<f64> = line
            .split_whitespace()
            .map_while(|x| x.parse().ok())
            .collect();
        r.peak_rss_kb = v.first().map(|kb| *kb as u64);
        if let [_, elapsed, user, sys] = v[..] {
            r.cpu_s = Some(user + sys);
            r.cpu_per_rank = Some((user + sys) / elapsed.max(1e-9) / r.point.ranks.max(1) as f64);
        }
    }
    if r.exit_code != Some(0) {
        let why = last_line(&dir.join("stderr.txt"));
        let why = why.strip_prefix("error: ").unwrap_or(&why).to_string();
        r.message = match r.exit_code {
            Some(c) => format!("exit code {c}: {why}"),
            None => format!("killed by a signal: {why}"),
        };
        return r;
    }
    r.probe = Probe::parse(&std::fs::read_to_string(dir.join("stdout.txt")).unwrap_or_default());
    let sp = dir.join("summary.json");
    match Summary::read(&sp) {
        Ok(s) if s.status == "ok" => {
            r.ok = true;
            r.summary = Some(s);
        }
        Ok(s) => {
            r.message = format!("summary status: {}", one_line(&s.status));
            r.summary = Some(s);
        }
        Err(e) => r.message = format!("cannot read `{}`: {e}", sp.display()),
    }
    r
}

/// `--reuse`: the result of a point from the directory an earlier run left, without running it.
pub fn reuse_point(p: &Point, dir_name: &str, out: &Path) -> PointResult {
    let dir = out.join(dir_name);
    let mut r = PointResult::new(p, dir_name);
    let text = std::fs::read_to_string(dir.join("driver.txt")).unwrap_or_default();
    let mut lines = text.lines();
    let mut f = lines.next().unwrap_or("").split_whitespace();
    let (Some(code), Some(wall)) = (f.next(), f.next()) else {
        r.message = format!(
            "--reuse: `{}` has no earlier run (run without --reuse)",
            dir.join("driver.txt").display()
        );
        return r;
    };
    let now = shown_command(p, &dir);
    if let Some(then) = lines.next().filter(|t| *t != now) {
        r.message = format!(
            "--reuse: `{}` ran `{then}`, the ladder now asks for `{now}` (run without --reuse)",
            dir.display()
        );
        return r;
    }
    r.exit_code = code.parse().ok();
    r.process_wall_s = wall.parse().unwrap_or(0.0);
    let timed = dir.join(TIME_FILE).is_file() || dir.join("maxrss_kb.txt").is_file();
    collect_point(r, &dir, timed)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run_of(dir: &str, total: Option<f64>) -> PointResult {
        let p = Point {
            series: "s".into(),
            index_in_series: 0,
            case: "c.toml".into(),
            sets: Vec::new(),
            recipe: None,
            ranks: 1,
            options: Vec::new(),
        };
        let mut r = PointResult::new(&p, dir);
        match total {
            Some(t) => {
                let mut s = Summary {
                    status: "ok".into(),
                    ..Default::default()
                };
                s.wall_time_s.insert("total".into(), t);
                r.summary = Some(s);
                r.ok = true;
            }
            None => r.message = "exit code 1: diverged".into(),
        }
        r
    }

    #[test]
    fn a_point_is_its_fastest_run_or_its_first_failed_one() {
        let r = fastest_run(vec![
            run_of("point_3", Some(5.0)),
            run_of("point_3_run2", Some(4.0)),
            run_of("point_3_run3", Some(4.5)),
        ]);
        assert!(r.ok);
        assert_eq!(r.dir, "point_3_run2");
        let t: Vec<Option<f64>> = r.runs.iter().map(|x| x.wall_total_s).collect();
        assert_eq!(t, [Some(5.0), Some(4.0), Some(4.5)]);
        assert_eq!(runs_text(&r), "5.000, 4.000, 4.500");
        // A failed run fails the point, whatever the others did.
        let r = fastest_run(vec![
            run_of("point_0", Some(1.0)),
            run_of("point_0_run2", None),
        ]);
        assert!(!r.ok);
        assert_eq!(r.dir, "point_0_run2");
        assert_eq!(r.message, "run 2 of 2: exit code 1: diverged");
        assert_eq!(runs_text(&r), "1.000, failed");
        // One run: the message as it was.
        let r = fastest_run(vec![run_of("point_0", None)]);
        assert_eq!(r.message, "exit code 1: diverged");
        assert_eq!(run_dir(4, 0), "point_4");
        assert_eq!(run_dir(4, 2), "point_4_run3");
    }
}
