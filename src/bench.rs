//! `fracporo bench LADDER.toml [--out DIR] [--ranks N] [--quick]`: runs a ladder of cases (each
//! point a child `fracporo run` process, under `mpirun` when it asks for more than one rank),
//! collects the summaries and writes `work_precision.csv`, `work_precision.png`,
//! `error_vs_dofs.png` and `report.md`. The ladder format is documented in `benches/README.md`.
//!
//! A point that fails (non-zero exit, no summary) is recorded with its status and the ladder goes
//! on. Exit codes: 0 every point ran, 1 some point failed (or an output could not be written),
//! 2 bad input (arguments, ladder file, missing case or recipe file).

mod probe;
mod report;

pub use probe::{measure_bandwidth, triad_gbs, Bandwidth, Metrics, Probe};

use crate::output::csv::{format_f64, write_csv_str};
use crate::output::plot::{line_plot, Series, Style};
use crate::output::summary::{Summary, WALL_TIME_KEYS};
use crate::output::write_atomic;
use serde::Deserialize;
use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

const HELP: &str = "\
fracporo bench - run a ladder of cases and write a work-precision report

USAGE:
    fracporo bench LADDER.toml [--out DIR] [--ranks N] [--repeat N] [--quick]
    fracporo bench --all [--benches DIR] [--report FILE] [--out DIR] [--ranks N] [--repeat N]
                   [--quick]
    fracporo bench LADDER.toml LADDER.toml ... --report FILE
    fracporo bench --triad

OPTIONS:
    --out DIR      Output directory (default out/bench/<ladder name>); point k runs in DIR/point_k.
                   With several ladders: ladder x.toml runs in DIR/x (default out/bench).
    --ranks N      Run every point on N MPI ranks (overrides the ladder's `ranks`).
    --repeat N     Run every point N times, in rounds of the whole ladder; a point's figures
                   are those of its fastest run, every run's time is in the CSV (overrides the
                   ladder's `repeat`; run r of point k in DIR/point_k_runr).
    --quick        Only the first 2 points of each series.
    --all          Every *.toml ladder of the --benches directory (default benches), sorted.
    --report FILE  One markdown report of all the ladders run (default DIR/performance.md), with
                   each work-precision plot copied to FILE's directory/<FILE stem>/<ladder>.png,
                   wall time per phase, peak memory, solver figures and 2-rank speed-ups, e.g.
                   `fracporo bench --all --report docs/performance.md`.
    --reuse        Run nothing: rebuild the CSV, plots and reports from the point directories
                   (and DIR/bandwidth.txt) an earlier run with the same ladder and --out left.
    --triad        Print the STREAM-triad bandwidth (1 and 2 threads) and exit.
    -h, --help     This text.

Writes DIR/work_precision.csv (one row per point), DIR/work_precision.png (log-log error against
wall time), DIR/error_vs_dofs.png and DIR/report.md. Ladder format: benches/README.md.
Exit codes: 0 every point ran, 1 some point failed, 2 bad input.
";

/// Command-line arguments of `fracporo bench`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BenchArgs {
    pub ladder: PathBuf,
    pub out: Option<PathBuf>,
    pub ranks: Option<u32>,
    pub quick: bool,
    /// Rebuild the outputs from the point directories of an earlier run instead of running.
    pub reuse: bool,
    /// Runs of every point (overrides the ladder's `repeat`).
    pub repeat: Option<u32>,
}

/// The value of `--ranks` or `--repeat`: a positive integer.
fn parse_count(key: &str, v: &str) -> Result<u32, String> {
    v.parse()
        .ok()
        .filter(|n| *n >= 1)
        .ok_or_else(|| format!("`{key} {v}`: expected a positive integer"))
}

/// Parses the arguments after `bench`. `Ok(None)` means help was asked for.
pub fn parse_args(args: &[String]) -> Result<Option<BenchArgs>, String> {
    let mut b = BenchArgs::default();
    let mut ladder = None;
    let mut i = 0;
    while i < args.len() {
        let a = args[i].as_str();
        let value = |i: usize| -> Result<String, String> {
            args.get(i + 1)
                .cloned()
                .ok_or_else(|| format!("`{a}` needs a value"))
        };
        let (key, inline) = match a.split_once('=') {
            Some((k, v)) if k.starts_with("--") => (k, Some(v.to_string())),
            _ => (a, None),
        };
        let mut take = || -> Result<String, String> {
            match &inline {
                Some(v) => Ok(v.clone()),
                None => {
                    let v = value(i)?;
                    i += 1;
                    Ok(v)
                }
            }
        };
        match key {
            "-h" | "--help" => return Ok(None),
            "--quick" => b.quick = true,
            "--reuse" => b.reuse = true,
            "--out" => b.out = Some(take()?.into()),
            "--ranks" => b.ranks = Some(parse_count(key, &take()?)?),
            "--repeat" => b.repeat = Some(parse_count(key, &take()?)?),
            _ if key.starts_with('-') => {
                return Err(format!(
                    "unknown option `{a}` for bench (options are --out, --ranks, --repeat, \
                     --quick, --reuse, --all, --report, --benches, --triad)"
                ))
            }
            _ if ladder.is_none() => ladder = Some(PathBuf::from(a)),
            _ => return Err(format!("unexpected argument `{a}`: give one ladder file")),
        }
        i += 1;
    }
    b.ladder = ladder.ok_or("missing ladder file: fracporo bench LADDER.toml")?;
    Ok(Some(b))
}

// ---------------------------------------------------------------------------------------------
// Ladder file

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawPoint {
    #[serde(default)]
    set: toml::Table,
    recipe: Option<String>,
    ranks: Option<u32>,
    #[serde(default)]
    options: Vec<String>,
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawSeries {
    name: Option<String>,
    case: Option<String>,
    recipe: Option<String>,
    ranks: Option<u32>,
    #[serde(default)]
    set: toml::Table,
    sizes: Option<Vec<toml::Value>>,
    steps: Option<Vec<toml::Value>>,
    #[serde(default)]
    vary: toml::Table,
    combine: Option<String>,
    #[serde(default)]
    options: Vec<String>,
    #[serde(default)]
    points: Vec<RawPoint>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLadder {
    title: Option<String>,
    case: String,
    #[serde(default)]
    errors: Vec<String>,
    #[serde(default)]
    qoi_errors: Vec<String>,
    #[serde(default)]
    interleave: bool,
    repeat: Option<i64>,
    // Defaults for every series; a ladder without [[series]] is one series made of these.
    name: Option<String>,
    recipe: Option<String>,
    ranks: Option<u32>,
    #[serde(default)]
    set: toml::Table,
    sizes: Option<Vec<toml::Value>>,
    steps: Option<Vec<toml::Value>>,
    #[serde(default)]
    vary: toml::Table,
    combine: Option<String>,
    #[serde(default)]
    options: Vec<String>,
    #[serde(default)]
    points: Vec<RawPoint>,
    #[serde(default)]
    series: Vec<RawSeries>,
}

/// One run of the ladder.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Series name (plot legend, CSV `series` column).
    pub series: String,
    /// Position within its series (0-based).
    pub index_in_series: usize,
    pub case: String,
    /// `--set` overrides: dotted key and the TOML text of the value.
    pub sets: Vec<(String, String)>,
    /// PETSc options file, passed as `-options_file`.
    pub recipe: Option<String>,
    pub ranks: u32,
    /// Extra PETSc options (after the recipe, so they win), e.g. `-log_view`.
    pub options: Vec<String>,
}

/// A parsed ladder file.
#[derive(Debug, Clone, PartialEq)]
pub struct Ladder {
    pub file: String,
    pub title: String,
    /// Error keys to plot (empty: every error key found in the summaries).
    pub errors: Vec<String>,
    /// `qoi` keys whose error against the finest successful point of each series is added to the
    /// errors as `<key>_vs_finest` (self-convergence, for scenes without an exact solution).
    pub qoi_errors: Vec<String>,
    /// Run the first point of every series, then the second of every series, and so on, so that
    /// the points compared across series run close together in time (on a shared machine the
    /// load drifts).
    pub interleave: bool,
    /// Runs of every point (rounds of the whole ladder, one after the other); a point's result
    /// is its fastest run ([`PointResult::runs`]).
    pub repeat: u32,
    /// Every point, series after series, in file order.
    pub points: Vec<Point>,
}

pub(crate) fn line_of(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.get(..end).unwrap_or(text).matches('\n').count() + 1
}

pub(crate) fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Flattens nested tables into dotted keys (`{ mesh = { size = 1 } }` -> `mesh.size`).
fn flatten(prefix: &str, t: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(inner) => flatten(&key, inner, out),
            _ => out.push((key, v.clone())),
        }
    }
}

fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(x) => format_f64(*x),
        other => other.to_string(),
    }
}

/// Merges `over` into `base` (same key: `over` wins, position kept).
pub(crate) fn merge(base: &mut Vec<(String, String)>, over: &[(String, String)]) {
    for (k, v) in over {
        match base.iter_mut().find(|(bk, _)| bk == k) {
            Some(slot) => slot.1 = v.clone(),
            None => base.push((k.clone(), v.clone())),
        }
    }
}

pub(crate) fn sets_of(t: &toml::Table) -> Vec<(String, String)> {
    let mut flat = Vec::new();
    flatten("", t, &mut flat);
    flat.iter()
        .map(|(k, v)| (k.clone(), value_text(v)))
        .collect()
}

impl Ladder {
    /// Parses ladder text; `file` names it in error messages (one line each).
    pub fn parse(text: &str, file: &str) -> Result<Ladder, String> {
        let raw: RawLadder = toml::from_str(text).map_err(|e| match e.span() {
            Some(span) => format!(
                "{file} line {}: {}",
                line_of(text, span.start),
                one_line(e.message())
            ),
            None => format!("{file}: {}", one_line(e.message())),
        })?;
        let defaults = RawSeries {
            name: raw.name.clone(),
            case: None,
            recipe: raw.recipe.clone(),
            ranks: raw.ranks,
            set: raw.set.clone(),
            sizes: raw.sizes.clone(),
            steps: raw.steps.clone(),
            vary: raw.vary.clone(),
            combine: raw.combine.clone(),
            options: raw.options.clone(),
            points: raw.points.clone(),
        };
        let has_own_points = defaults.sizes.is_some()
            || defaults.steps.is_some()
            || !defaults.vary.is_empty()
            || !defaults.points.is_empty();
        let mut series: Vec<(String, RawSeries)> = Vec::new();
        if raw.series.is_empty() {
            series.push((String::new(), defaults.clone()));
        } else {
            if has_own_points {
                return Err(format!(
                    "{file}: top-level `sizes`/`steps`/`vary`/`points` cannot be combined with \
                     [[series]]; move them into a [[series]] table"
                ));
            }
            for (i, s) in raw.series.iter().enumerate() {
                series.push((format!("series.{i}."), s.clone()));
            }
        }
        let mut points = Vec::new();
        let mut names: Vec<String> = Vec::new();
        for (where_, s) in &series {
            let mut name = s
                .name
                .clone()
                .or_else(|| defaults.name.clone())
                .unwrap_or_else(|| {
                    s.recipe
                        .as_deref()
                        .or(defaults.recipe.as_deref())
                        .map(|r| {
                            Path::new(r)
                                .file_stem()
                                .map_or(r.to_string(), |x| x.to_string_lossy().into_owned())
                        })
                        .unwrap_or_else(|| "default".to_string())
                });
            if names.contains(&name) {
                name = format!("{name} ({})", names.len() + 1);
            }
            names.push(name.clone());
            let case = s.case.clone().unwrap_or_else(|| raw.case.clone());
            let recipe = s.recipe.clone().or_else(|| defaults.recipe.clone());
            let recipe = recipe.filter(|r| !r.is_empty());
            let ranks = s.ranks.or(defaults.ranks).unwrap_or(1);
            if ranks == 0 {
                return Err(format!("{file}: `{where_}ranks` must be at least 1"));
            }
            let mut common = sets_of(&raw.set);
            let mut options = raw.options.clone();
            if !where_.is_empty() {
                merge(&mut common, &sets_of(&s.set));
                options.extend(s.options.iter().cloned());
            }
            let combos = vary_points(s, file, where_)?;
            let mut k = 0;
            for combo in combos {
                let mut sets = common.clone();
                merge(&mut sets, &combo);
                points.push(Point {
                    series: name.clone(),
                    index_in_series: k,
                    case: case.clone(),
                    sets,
                    recipe: recipe.clone(),
                    ranks,
                    options: options.clone(),
                });
                k += 1;
            }
            for (j, p) in s.points.iter().enumerate() {
                if p.ranks == Some(0) {
                    return Err(format!(
                        "{file}: `{where_}points.{j}.ranks` must be at least 1"
                    ));
                }
                let mut sets = common.clone();
                merge(&mut sets, &sets_of(&p.set));
                points.push(Point {
                    series: name.clone(),
                    index_in_series: k,
                    case: case.clone(),
                    sets,
                    recipe: p.recipe.clone().or_else(|| recipe.clone()),
                    ranks: p.ranks.unwrap_or(ranks),
                    options: options.iter().chain(&p.options).cloned().collect(),
                });
                k += 1;
            }
            if k == 0 {
                return Err(format!(
                    "{file}: series `{name}` has no points (give `sizes`, `steps`, `vary` or \
                     [[{where_}points]])"
                ));
            }
        }
        let repeat = match raw.repeat {
            None => 1,
            Some(n) if (1..=100).contains(&n) => n as u32,
            Some(n) => {
                return Err(format!(
                    "{file}: `repeat = {n}`: give the number of runs of every point, 1 to 100"
                ))
            }
        };
        let title = raw.title.unwrap_or_else(|| {
            Path::new(file)
                .file_stem()
                .map_or("bench".into(), |s| s.to_string_lossy().into_owned())
        });
        Ok(Ladder {
            file: file.to_string(),
            title,
            errors: raw.errors,
            qoi_errors: raw.qoi_errors,
            interleave: raw.interleave,
            repeat,
            points,
        })
    }

    /// Reads and parses a ladder file.
    pub fn read(path: &Path) -> Result<Ladder, String> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read ladder file `{file}`: {e}"))?;
        Ladder::parse(&text, &file)
    }

    /// The points to run, in order: `quick` keeps the first 2 of each series, `ranks` overrides
    /// every point's rank count; with `interleave` the k-th points of all series run together.
    pub fn selected(&self, quick: bool, ranks: Option<u32>) -> Vec<Point> {
        let mut v: Vec<Point> = self
            .points
            .iter()
            .filter(|p| !quick || p.index_in_series < 2)
            .map(|p| Point {
                ranks: ranks.unwrap_or(p.ranks),
                ..p.clone()
            })
            .collect();
        if self.interleave {
            v.sort_by_key(|p| p.index_in_series); // stable: the series order is kept
        }
        v
    }

    /// Checks that every case and recipe file exists (relative paths from the current directory).
    pub fn check_files(&self) -> Result<(), String> {
        for p in &self.points {
            if !Path::new(&p.case).is_file() {
                return Err(format!(
                    "{}: case file `{}` not found (paths are relative to the directory fracporo \
                     bench runs in)",
                    self.file, p.case
                ));
            }
            if let Some(r) = &p.recipe {
                if !Path::new(r).is_file() {
                    return Err(format!(
                        "{}: recipe (PETSc options file) `{r}` not found",
                        self.file
                    ));
                }
            }
        }
        Ok(())
    }
}

/// The override sets of the compact form: `sizes` (`mesh.size`), `steps` (`time.steps`) and
/// `vary` tables, zipped (default; lists of length 1 are repeated) or combined as a product.
fn vary_points(
    s: &RawSeries,
    file: &str,
    where_: &str,
) -> Result<Vec<Vec<(String, String)>>, String> {
    let mut lists: Vec<(String, String, Vec<String>)> = Vec::new(); // (key, ladder name, values)
    if let Some(v) = &s.sizes {
        lists.push((
            "mesh.size".into(),
            format!("{where_}sizes"),
            v.iter().map(value_text).collect(),
        ));
    }
    if let Some(v) = &s.steps {
        lists.push((
            "time.steps".into(),
            format!("{where_}steps"),
            v.iter().map(value_text).collect(),
        ));
    }
    let mut flat = Vec::new();
    flatten("", &s.vary, &mut flat);
    for (k, v) in flat {
        let toml::Value::Array(a) = v else {
            return Err(format!(
                "{file}: `{where_}vary.{k}` must be an array of values"
            ));
        };
        lists.push((
            k.clone(),
            format!("{where_}vary.{k}"),
            a.iter().map(value_text).collect(),
        ));
    }
    if let Some((_, name, _)) = lists.iter().find(|l| l.2.is_empty()) {
        return Err(format!("{file}: `{name}` is empty"));
    }
    if lists.is_empty() {
        return Ok(Vec::new());
    }
    let combine = s.combine.as_deref().unwrap_or("zip");
    match combine {
        "zip" => {
            let longest = lists
                .iter()
                .max_by_key(|l| l.2.len())
                .expect("lists is not empty");
            let n = longest.2.len();
            if let Some((_, name, v)) = lists.iter().find(|l| l.2.len() != 1 && l.2.len() != n) {
                return Err(format!(
                    "{file}: `{name}` has {} values but `{}` has {n}; with combine = \"zip\" \
                     the lists need the same length (or length 1), or use combine = \"product\"",
                    v.len(),
                    longest.1
                ));
            }
            Ok((0..n)
                .map(|i| {
                    lists
                        .iter()
                        .map(|(k, _, v)| (k.clone(), v[if v.len() == 1 { 0 } else { i }].clone()))
                        .collect()
                })
                .collect())
        }
        "product" => {
            let mut out: Vec<Vec<(String, String)>> = vec![Vec::new()];
            for (k, _, vals) in &lists {
                let mut next = Vec::new();
                for prefix in &out {
                    for v in vals {
                        let mut p = prefix.clone();
                        p.push((k.clone(), v.clone()));
                        next.push(p);
                    }
                }
                out = next;
            }
            Ok(out)
        }
        other => Err(format!(
            "{file}: `{where_}combine = \"{other}\"`: expected \"zip\" or \"product\""
        )),
    }
}

// ---------------------------------------------------------------------------------------------
// Running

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
fn run_dir(k: usize, run: u32) -> String {
    if run == 0 {
        format!("point_{k}")
    } else {
        format!("point_{k}_run{}", run + 1)
    }
}

/// The result of a point from its runs (in the order they ran, at least one): the fastest by its
/// own total wall time when every run succeeded, else the first that failed (its message says
/// which run it was). Every run is listed in [`PointResult::runs`].
fn fastest_run(runs: Vec<PointResult>) -> PointResult {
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
pub(crate) fn runs_per_point(results: &[PointResult]) -> usize {
    results.iter().map(|r| r.runs.len()).max().unwrap_or(1)
}

impl PointResult {
    /// Phase `key` of the run's own `wall_time_s` (`None` unless it succeeded).
    pub(crate) fn wall_s(&self, key: &str) -> Option<f64> {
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

/// The child command line (program first) for a point, without the `/usr/bin/time` wrapper.
pub fn command_line(exe: &str, p: &Point, out: &Path) -> Vec<String> {
    let mut c = Vec::new();
    if p.ranks > 1 {
        c.extend(
            ["mpirun", "--allow-run-as-root", "--oversubscribe", "-n"]
                .iter()
                .map(|s| s.to_string()),
        );
        c.push(p.ranks.to_string());
    }
    c.push(exe.to_string());
    c.push("run".into());
    c.push(p.case.clone());
    c.push("--out".into());
    c.push(out.display().to_string());
    for (k, v) in &p.sets {
        c.push("--set".into());
        c.push(format!("{k}={v}"));
    }
    c.push("-skip_petscrc".into());
    if let Some(r) = &p.recipe {
        c.push("-options_file".into());
        c.push(r.clone());
    }
    c.extend(p.options.iter().cloned());
    c
}

pub(crate) fn shell_quote(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=+:,@%".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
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

pub(crate) fn run_point(exe: &str, p: &Point, dir_name: &str, out: &Path) -> PointResult {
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
            point_args(p, &dir)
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

/// The child's arguments after the program (ranks, case, --set, options), as one shell line:
/// what `--reuse` checks a point directory against.
fn point_args(p: &Point, dir: &Path) -> String {
    let line = command_line("fracporo", p, dir);
    let q: Vec<String> = line.iter().map(|s| shell_quote(s)).collect();
    q.join(" ")
}

/// `--reuse`: the result of a point from the directory an earlier run left, without running it.
fn reuse_point(p: &Point, dir_name: &str, out: &Path) -> PointResult {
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
    let now = point_args(p, &dir);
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

// ---------------------------------------------------------------------------------------------
// Outputs

/// The error keys of the CSV: the requested ones, then any other found in the summaries.
fn error_keys(ladder: &Ladder, results: &[PointResult]) -> Vec<String> {
    let mut keys = ladder.errors.clone();
    let found: BTreeSet<&String> = results
        .iter()
        .filter_map(|r| r.summary.as_ref())
        .flat_map(|s| s.errors.keys())
        .collect();
    for k in found {
        if !keys.contains(k) {
            keys.push(k.clone());
        }
    }
    keys
}

fn set_keys(results: &[PointResult]) -> Vec<String> {
    let mut keys: Vec<String> = Vec::new();
    for r in results {
        for (k, _) in &r.point.sets {
            if !keys.contains(k) {
                keys.push(k.clone());
            }
        }
    }
    keys
}

fn total_dofs(s: &Summary) -> u64 {
    s.dofs.values().sum()
}

/// CSV columns from the point's [`Probe`] (empty when the ladder did not ask PETSc for them).
const PROBE_COLUMNS: [&str; 6] = [
    "mat_type",
    "mat_rows",
    "mat_bs",
    "mat_nonzeros",
    "amg_operator_complexity",
    "amg_cycle_complexity",
];

/// CSV columns of the derived [`Metrics`], after the bandwidth that applies to the point.
const METRIC_COLUMNS: [&str; 15] = [
    "triad_gbs",
    "krylov_per_newton_max",
    "assembly_cells_per_s_per_core",
    "values_cells_per_s_per_core",
    "rss_mb_per_mdof",
    "iteration_bytes",
    "bound_s",
    "ksp_solve_s",
    "solve_over_bound",
    "matmult_over_bound",
    "kernel_bytes",
    "kernel_s",
    "kernel_bound_s",
    "kernel_over_bound",
    "kernel_share",
];

/// Writes the CSV.
fn write_table(
    path: &Path,
    ladder: &Ladder,
    results: &[PointResult],
    bw: Option<&Bandwidth>,
) -> std::io::Result<()> {
    let sets = set_keys(results);
    let errs = error_keys(ladder, results);
    let mut header: Vec<String> = [
        "point",
        "dir",
        "series",
        "status",
        "exit_code",
        "case",
        "recipe",
        "ranks",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    header.extend(sets.iter().cloned());
    header.extend(
        [
            "dofs",
            "cells",
            "h_max",
            "steps",
            "newton_iterations",
            "krylov_iterations",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    header.extend(WALL_TIME_KEYS.iter().map(|k| format!("wall_{k}_s")));
    header.push("process_wall_s".into());
    header.push("peak_rss_kb".into());
    header.push("cpu_s".into());
    header.push("cpu_per_rank".into());
    header.push("runs".into());
    header.push("wall_total_s_each_run".into());
    header.extend(PROBE_COLUMNS.iter().map(|s| s.to_string()));
    header.extend(
        probe::EVENTS
            .iter()
            .flat_map(|e| [format!("ev_{e}_n"), format!("ev_{e}_s")]),
    );
    header.extend(METRIC_COLUMNS.iter().map(|s| s.to_string()));
    header.extend(errs.iter().cloned());
    header.push("message".into());
    let rows: Vec<Vec<String>> = results
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let p = &r.point;
            let mut row = vec![
                k.to_string(),
                r.dir.clone(),
                p.series.clone(),
                if r.ok { "ok" } else { "failed" }.to_string(),
                r.exit_code.map_or(String::new(), |c| c.to_string()),
                p.case.clone(),
                p.recipe.clone().unwrap_or_default(),
                p.ranks.to_string(),
            ];
            for key in &sets {
                row.push(
                    p.sets
                        .iter()
                        .find(|(k, _)| k == key)
                        .map_or(String::new(), |(_, v)| v.clone()),
                );
            }
            let s = r.summary.as_ref().filter(|_| r.ok);
            let num = |f: &dyn Fn(&Summary) -> Option<f64>| -> String {
                s.and_then(f).map_or(String::new(), format_f64)
            };
            row.push(s.map_or(String::new(), |s| total_dofs(s).to_string()));
            row.push(s.map_or(String::new(), |s| s.mesh.cells.to_string()));
            row.push(num(&|s| Some(s.mesh.h_max)));
            row.push(s.map_or(String::new(), |s| s.steps.to_string()));
            row.push(s.map_or(String::new(), |s| s.newton_iterations.to_string()));
            row.push(s.map_or(String::new(), |s| s.krylov_iterations.to_string()));
            for key in WALL_TIME_KEYS {
                row.push(num(&|s| s.wall_time_s.get(key).copied()));
            }
            row.push(format_f64(r.process_wall_s));
            row.push(r.peak_rss_kb.map_or(String::new(), |m| m.to_string()));
            let opt = |x: Option<f64>| x.map_or(String::new(), format_f64);
            row.push(opt(r.cpu_s));
            row.push(opt(r.cpu_per_rank));
            row.push(r.runs.len().max(1).to_string());
            let each: Vec<String> = r.runs.iter().map(|x| opt(x.wall_total_s)).collect();
            row.push(each.join(";"));
            let pr = &r.probe;
            let int = |x: Option<u64>| x.map_or(String::new(), |v| v.to_string());
            row.push(pr.mat_type.clone().unwrap_or_default());
            row.push(int(pr.mat_rows));
            row.push(int(pr.mat_bs));
            row.push(int(pr.mat_nonzeros));
            row.push(opt(pr.amg_operator_complexity));
            row.push(opt(pr.amg_cycle_complexity));
            for e in probe::EVENTS {
                let ev = pr.event(e);
                row.push(int(ev.map(|v| v.0)));
                row.push(opt(ev.map(|v| v.1)));
            }
            let m = s.map(|s| Metrics::of(s, pr, r.peak_rss_kb, bw));
            let m = m.unwrap_or_default();
            row.push(opt(bw.map(|b| probe::bandwidth_for(b, p.ranks))));
            for v in [
                m.krylov_per_newton_max,
                m.assembly_cells_per_s_per_core,
                m.values_cells_per_s_per_core,
                m.rss_mb_per_mdof,
                m.iteration_bytes,
                m.bound_s,
                m.ksp_solve_s,
                m.solve_over_bound,
                m.matmult_over_bound,
                m.kernel_bytes,
                m.kernel_s,
                m.kernel_bound_s,
                m.kernel_over_bound,
                m.kernel_share,
            ] {
                row.push(opt(v));
            }
            for key in &errs {
                row.push(num(&|s| s.errors.get(key).copied()));
            }
            row.push(r.message.clone());
            row
        })
        .collect();
    let h: Vec<&str> = header.iter().map(String::as_str).collect();
    write_csv_str(path, &h, &rows)
}

/// Every run's total wall time of a point, in the order they ran ("failed" for a failed one).
pub(crate) fn runs_text(r: &PointResult) -> String {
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

fn series_names(results: &[PointResult]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for r in results {
        if !names.contains(&r.point.series) {
            names.push(r.point.series.clone());
        }
    }
    names
}

fn plot_keys(ladder: &Ladder, results: &[PointResult]) -> Vec<String> {
    if ladder.errors.is_empty() {
        error_keys(ladder, results)
    } else {
        ladder.errors.clone()
    }
}

/// The x value of a successful point in a plot.
type XOf = dyn Fn(&Summary) -> f64;

/// Series for a plot with the given x value of a successful point.
fn plot_series(ladder: &Ladder, results: &[PointResult], x: &XOf) -> Vec<Series> {
    let names = series_names(results);
    let mut out = Vec::new();
    for key in plot_keys(ladder, results) {
        for name in &names {
            let pts: Vec<(f64, f64)> = results
                .iter()
                .filter(|r| r.ok && &r.point.series == name)
                .filter_map(|r| r.summary.as_ref())
                .filter_map(|s| s.errors.get(&key).map(|e| (x(s), *e)))
                .collect();
            if pts.is_empty() {
                continue;
            }
            let label = if names.len() > 1 {
                format!("{key} ({name})")
            } else {
                key.clone()
            };
            out.push(Series::new(&label, pts, Style::LineMarkers));
        }
    }
    out
}

/// Observed order of `key` between consecutive successful points of a series, against
/// DOFs^(-1/2) (the mesh size of a 2D mesh): -2 ln(e1/e0) / ln(n1/n0).
fn orders(results: &[PointResult], key: &str) -> Vec<Option<f64>> {
    let mut out = vec![None; results.len()];
    for (i, r) in results.iter().enumerate() {
        let Some(s1) = r.summary.as_ref().filter(|_| r.ok) else {
            continue;
        };
        let prev = results[..i]
            .iter()
            .rev()
            .find(|q| q.ok && q.point.series == r.point.series);
        let Some(s0) = prev.and_then(|q| q.summary.as_ref()) else {
            continue;
        };
        let (n0, n1) = (total_dofs(s0) as f64, total_dofs(s1) as f64);
        if let (Some(e0), Some(e1)) = (s0.errors.get(key), s1.errors.get(key)) {
            if *e0 > 0.0 && *e1 > 0.0 && n0 > 0.0 && n1 > 0.0 && n1 != n0 {
                out[i] = Some(-2.0 * (e1 / e0).ln() / (n1 / n0).ln());
            }
        }
    }
    out
}

fn sci(x: f64) -> String {
    format!("{x:.3e}")
}

fn write_report(
    path: &Path,
    ladder: &Ladder,
    results: &[PointResult],
    reproduce: &str,
    plots: &[(&str, bool)],
    out: &Path,
) -> std::io::Result<()> {
    let failed = results.iter().filter(|r| !r.ok).count();
    let sets = set_keys(results);
    let errs = plot_keys(ladder, results);
    let repeat = runs_per_point(results);
    let mut m = String::new();
    let _ = writeln!(m, "# {}\n", ladder.title);
    let _ = writeln!(
        m,
        "Ladder `{}`: {} point(s), {} failed. Generated by fracporo {}.\n",
        ladder.file,
        results.len(),
        failed,
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(m, "Reproduce:\n\n```sh\n{reproduce}\n```\n");
    for (file, written) in plots {
        if *written {
            let _ = writeln!(m, "![{file}]({file})\n");
        } else {
            let _ = writeln!(
                m,
                "`{file}` was not written: no successful point has a plotted error.\n"
            );
        }
    }
    let mut cols: Vec<String> = vec!["#".into(), "series".into(), "recipe".into(), "ranks".into()];
    cols.extend(sets.iter().map(|k| format!("`{k}`")));
    cols.extend(
        [
            "DOFs",
            "steps",
            "Newton",
            "Krylov",
            "time (s)",
            "peak RSS (MB)",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    if repeat > 1 {
        cols.push("every run's time (s)".into());
    }
    for e in &errs {
        cols.push(format!("`{e}`"));
        cols.push("order".into());
    }
    cols.push("status".into());
    let _ = writeln!(m, "| {} |", cols.join(" | "));
    let _ = writeln!(m, "|{}", "---|".repeat(cols.len()));
    let ords: Vec<Vec<Option<f64>>> = errs.iter().map(|e| orders(results, e)).collect();
    for (k, r) in results.iter().enumerate() {
        let p = &r.point;
        let s = r.summary.as_ref().filter(|_| r.ok);
        let mut row = vec![
            k.to_string(),
            p.series.clone(),
            p.recipe
                .clone()
                .map_or("default".into(), |r| format!("`{r}`")),
            p.ranks.to_string(),
        ];
        for key in &sets {
            row.push(
                p.sets
                    .iter()
                    .find(|(k, _)| k == key)
                    .map_or(String::new(), |(_, v)| v.clone()),
            );
        }
        row.push(s.map_or("".into(), |s| total_dofs(s).to_string()));
        row.push(s.map_or("".into(), |s| s.steps.to_string()));
        row.push(s.map_or("".into(), |s| s.newton_iterations.to_string()));
        row.push(s.map_or("".into(), |s| s.krylov_iterations.to_string()));
        row.push(s.map_or("".into(), |s| {
            s.wall_time_s
                .get("total")
                .map_or(String::new(), |t| format!("{t:.3}"))
        }));
        row.push(
            r.peak_rss_kb
                .map_or(String::new(), |kb| format!("{:.1}", kb as f64 / 1024.0)),
        );
        if repeat > 1 {
            row.push(runs_text(r));
        }
        for (j, e) in errs.iter().enumerate() {
            row.push(
                s.and_then(|s| s.errors.get(e))
                    .map_or(String::new(), |v| sci(*v)),
            );
            row.push(ords[j][k].map_or(String::new(), |o| format!("{o:.2}")));
        }
        row.push(if r.ok {
            "ok".into()
        } else {
            format!("failed: {}", r.message.replace('|', "\\|"))
        });
        let _ = writeln!(m, "| {} |", row.join(" | "));
    }
    let _ = writeln!(
        m,
        "\n`time` is the run's own `wall_time_s.total`; the CSV also has every phase, the child \
         process wall time (with MPI start-up) and the peak RSS of the largest process (GNU time \
         `%M`). `order` is the observed order against DOFs^(-1/2) with the previous point of the \
         same series.\n"
    );
    if repeat > 1 {
        let _ = writeln!(
            m,
            "Every point ran {repeat} times, in rounds of the whole ladder (point 0 to the last, \
             then again); a row shows the fastest run (least `time`), and `every run's time` \
             all of them in the order they ran (CSV: `wall_total_s_each_run`; run r of point k \
             in `point_k_runr`).\n"
        );
    }
    let _ = writeln!(m, "## Point commands\n\n```sh");
    for r in results {
        let line = command_line("fracporo", &r.point, &out.join(&r.dir));
        let q: Vec<String> = line.iter().map(|s| shell_quote(s)).collect();
        let _ = writeln!(m, "{}", q.join(" "));
    }
    let _ = writeln!(m, "```");
    write_atomic(path, m.as_bytes())
}

/// A ladder that has run: what the reports need.
#[derive(Debug, Clone)]
pub struct LadderRun {
    pub ladder: Ladder,
    pub out: PathBuf,
    pub results: Vec<PointResult>,
    /// Streaming bandwidth measured just before the points ran.
    pub bandwidth: Option<Bandwidth>,
    /// Plot files in `out` and whether each was written.
    pub plots: Vec<(&'static str, bool)>,
    /// The command that reproduces this ladder.
    pub reproduce: String,
    /// 0 every point ran, 1 a point failed or an output could not be written.
    pub code: i32,
}

/// Runs a ladder; returns the exit code.
pub fn run(args: &BenchArgs) -> i32 {
    match run_ladder(args) {
        Ok(r) => r.code,
        Err(code) => code,
    }
}

/// Adds `<key>_vs_finest` = |q - q_finest| / |q_finest| to the errors of every successful point
/// but the last of its series, for each `qoi_errors` key.
fn add_qoi_errors(ladder: &Ladder, results: &mut [PointResult]) {
    for key in &ladder.qoi_errors {
        let name = format!("{key}_vs_finest");
        for series in series_names(results) {
            let idx: Vec<usize> = (0..results.len())
                .filter(|&i| results[i].ok && results[i].point.series == series)
                .filter(|&i| {
                    let s = results[i].summary.as_ref();
                    s.is_some_and(|s| s.qoi.contains_key(key))
                })
                .collect();
            let Some((&last, rest)) = idx.split_last() else {
                continue;
            };
            let q_ref = results[last].summary.as_ref().map_or(0.0, |s| s.qoi[key]);
            if q_ref == 0.0 || !q_ref.is_finite() {
                continue;
            }
            for &i in rest {
                if let Some(s) = results[i].summary.as_mut() {
                    let e = ((s.qoi[key] - q_ref) / q_ref).abs();
                    s.errors.insert(name.clone(), e);
                }
            }
        }
    }
}

/// Runs a ladder and writes its CSV, plots and report; `Err(exit code)` when nothing ran.
pub fn run_ladder(args: &BenchArgs) -> Result<LadderRun, i32> {
    let ladder = match Ladder::read(&args.ladder) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("error: {e}");
            return Err(2);
        }
    };
    if let Err(e) = ladder.check_files() {
        eprintln!("error: {e}");
        return Err(2);
    }
    let points = ladder.selected(args.quick, args.ranks);
    let out = args.out.clone().unwrap_or_else(|| {
        let stem = args
            .ladder
            .file_stem()
            .map_or("bench".into(), |s| s.to_string_lossy().into_owned());
        PathBuf::from("out/bench").join(stem)
    });
    if let Err(e) = std::fs::create_dir_all(&out) {
        eprintln!(
            "error: cannot create output directory `{}`: {e}",
            out.display()
        );
        return Err(1);
    }
    let exe = match std::env::current_exe() {
        Ok(p) => p.display().to_string(),
        Err(e) => {
            eprintln!("error: cannot locate the fracporo executable: {e}");
            return Err(1);
        }
    };
    let bw_file = out.join("bandwidth.txt");
    let earlier = std::fs::read_to_string(&bw_file).ok().and_then(|t| {
        let v: Vec<f64> = t
            .split_whitespace()
            .filter_map(|x| x.parse().ok())
            .collect();
        (v.len() >= 2).then(|| Bandwidth {
            one: v[0],
            two: v[1],
            load: v.get(2).copied(),
        })
    });
    let bandwidth = match earlier.filter(|_| args.reuse) {
        Some(b) => b,
        None => {
            let b = measure_bandwidth();
            let load = b.load.map_or(String::new(), format_f64);
            let text = format!("{} {} {load}\n", format_f64(b.one), format_f64(b.two));
            let _ = write_atomic(&bw_file, text.as_bytes());
            b
        }
    };
    eprintln!(
        "bench: STREAM triad {:.2} GB/s (1 thread), {:.2} GB/s (2 threads){}",
        bandwidth.one,
        bandwidth.two,
        bandwidth
            .load
            .map_or(String::new(), |l| format!(", load average {l:.2}"))
    );
    let n = points.len();
    let repeat = args.repeat.unwrap_or(ladder.repeat).max(1);
    let mut runs: Vec<Vec<PointResult>> = vec![Vec::new(); n];
    // Rounds of the whole ladder, so that the runs of one point see the load at different times.
    for (round, (k, p)) in (0..repeat).flat_map(|r| points.iter().enumerate().map(move |x| (r, x)))
    {
        let sets: Vec<String> = p.sets.iter().map(|(k, v)| format!("{k}={v}")).collect();
        let of = if repeat > 1 {
            format!(" (run {} of {repeat})", round + 1)
        } else {
            String::new()
        };
        eprint!(
            "[{}/{}] {} ({} rank(s)) {}{of} ... ",
            round as usize * n + k + 1,
            n * repeat as usize,
            p.series,
            p.ranks,
            sets.join(" ")
        );
        let r = if args.reuse {
            reuse_point(p, &run_dir(k, round), &out)
        } else {
            run_point(&exe, p, &run_dir(k, round), &out)
        };
        match (&r.summary, r.ok) {
            (Some(s), true) => {
                let errs: Vec<String> = s
                    .errors
                    .iter()
                    .filter(|(key, _)| ladder.errors.is_empty() || ladder.errors.contains(key))
                    .map(|(key, v)| format!("{key} {v:.3e}"))
                    .collect();
                eprintln!(
                    "ok: {} DOFs, {:.3} s{}{}",
                    total_dofs(s),
                    s.wall_time_s.get("total").copied().unwrap_or(0.0),
                    if errs.is_empty() { "" } else { ", " },
                    errs.join(", ")
                );
                // Once per point, not once per run.
                for key in ladder.errors.iter().filter(|_| round == 0) {
                    let derived = key
                        .strip_suffix("_vs_finest")
                        .is_some_and(|q| ladder.qoi_errors.iter().any(|k| k == q));
                    if !derived && !s.errors.contains_key(key) {
                        eprintln!(
                            "warning: {}: point {k} has no `errors.{key}` in its summary",
                            ladder.file
                        );
                    }
                }
            }
            _ => eprintln!("FAILED: {}", r.message),
        }
        runs[k].push(r);
    }
    let mut results: Vec<PointResult> = runs.into_iter().map(fastest_run).collect();
    add_qoi_errors(&ladder, &mut results);
    let mut code = if results.iter().any(|r| !r.ok) { 1 } else { 0 };
    let csv = out.join("work_precision.csv");
    if let Err(e) = write_table(&csv, &ladder, &results, Some(&bandwidth)) {
        eprintln!("error: cannot write `{}`: {e}", csv.display());
        code = 1;
    }
    let mut plots = Vec::new();
    let wall = |s: &Summary| s.wall_time_s.get("total").copied().unwrap_or(f64::NAN);
    let dofs = |s: &Summary| total_dofs(s) as f64;
    let xs: [(&str, &str, &XOf); 2] = [
        ("work_precision.png", "wall time (s)", &wall),
        ("error_vs_dofs.png", "degrees of freedom", &dofs),
    ];
    for (file, xlabel, x) in xs {
        let series = plot_series(&ladder, &results, x);
        let path = out.join(file);
        let _ = std::fs::remove_file(&path);
        let written = !series.is_empty()
            && match line_plot(
                &path,
                &ladder.title,
                xlabel,
                "relative error",
                &series,
                true,
                true,
            ) {
                Ok(()) => true,
                Err(e) => {
                    eprintln!("warning: `{}` not written: {e}", path.display());
                    false
                }
            };
        plots.push((file, written));
    }
    let mut reproduce = format!(
        "fracporo bench {} --out {}",
        shell_quote(&args.ladder.display().to_string()),
        shell_quote(&out.display().to_string())
    );
    if let Some(r) = args.ranks {
        let _ = write!(reproduce, " --ranks {r}");
    }
    if let Some(r) = args.repeat {
        let _ = write!(reproduce, " --repeat {r}");
    }
    if args.quick {
        reproduce.push_str(" --quick");
    }

    let report = out.join("report.md");
    if let Err(e) = write_report(&report, &ladder, &results, &reproduce, &plots, &out) {
        eprintln!("error: cannot write `{}`: {e}", report.display());
        code = 1;
    }
    let failed = results.iter().filter(|r| !r.ok).count();
    eprintln!(
        "bench: {} point(s), {failed} failed; results in {}",
        results.len(),
        out.display()
    );
    Ok(LadderRun {
        ladder,
        out,
        results,
        bandwidth: Some(bandwidth),
        plots,
        reproduce,
        code,
    })
}

/// Entry point for `fracporo bench ARGS...`; returns the exit code.
pub fn main(args: &[String]) -> i32 {
    if args.iter().any(|a| a == "-h" || a == "--help") {
        print!("{HELP}");
        return 0;
    }
    if args.iter().any(|a| a == "--triad") {
        if args.len() > 1 {
            eprintln!("error: `--triad` takes no other argument");
            return 2;
        }
        return report::print_triad();
    }
    // --all, --report or --benches: every ladder into one markdown report.
    let multi = args
        .iter()
        .any(|a| a == "--all" || a.starts_with("--report") || a.starts_with("--benches"));
    if multi {
        return match report::parse_all(args) {
            Ok(a) => report::run_all(&a),
            Err(e) => {
                eprintln!("error: {e}");
                2
            }
        };
    }
    // Several ladder files run one after the other (each into its own directory); the worst exit
    // code wins. Options apply to all of them.
    let ladders: Vec<usize> = (0..args.len())
        .filter(|&i| {
            !args[i].starts_with('-')
                && (i == 0 || !matches!(args[i - 1].as_str(), "--out" | "--ranks"))
        })
        .collect();
    if ladders.len() > 1 {
        let options: Vec<String> = (0..args.len())
            .filter(|i| !ladders.contains(i))
            .map(|i| args[i].clone())
            .collect();
        let out_pos = options.iter().position(|a| a == "--out");
        let mut worst = 0;
        for &l in &ladders {
            let mut one = options.clone();
            if let Some(k) = out_pos {
                let stem = Path::new(&args[l])
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default();
                one[k + 1] = Path::new(&options[k + 1]).join(stem).display().to_string();
            }
            one.push(args[l].clone());
            worst = worst.max(main(&one));
        }
        return worst;
    }
    match parse_args(args) {
        Ok(Some(b)) => run(&b),
        Ok(None) => {
            print!("{HELP}");
            0
        }
        Err(e) => {
            eprintln!("error: {e}");
            2
        }
    }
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

    #[test]
    fn repeat_is_a_count_of_runs() {
        let l = Ladder::parse("case = \"c.toml\"\nsizes = [0.1]\n", "a.toml").unwrap();
        assert_eq!(l.repeat, 1);
        let l = Ladder::parse("case = \"c.toml\"\nrepeat = 3\nsizes = [0.1]\n", "a.toml").unwrap();
        assert_eq!(l.repeat, 3);
        for bad in ["0", "-2", "101"] {
            let text = format!("case = \"c.toml\"\nrepeat = {bad}\nsizes = [0.1]\n");
            let e = Ladder::parse(&text, "b.toml").unwrap_err();
            assert!(e.contains("b.toml") && e.contains("repeat"), "{e}");
        }
        let a = parse_args(&["x.toml".into(), "--repeat=2".into()])
            .unwrap()
            .unwrap();
        assert_eq!(a.repeat, Some(2));
        let e = parse_args(&["x.toml".into(), "--repeat".into(), "0".into()]).unwrap_err();
        assert!(e.contains("--repeat 0"), "{e}");
    }
}
