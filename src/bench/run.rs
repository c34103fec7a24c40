//! Running a ladder: its points as child processes (in rounds when they repeat), the bandwidth
//! measured next to them, then the CSV, the plots and `report.md`.

use super::args::BenchArgs;
use super::csv::write_table;
use super::ladder::Ladder;
use super::plot::{series_names, write_plots};
use super::probe::{measure_bandwidth, Bandwidth};
use super::report::write_report;
use super::runner::{
    announce, current_exe, fastest_run, flags_text, reuse_point, run_dir, run_point, shell_quote,
    total_dofs, Point, PointResult,
};
use crate::output::csv::format_f64;
use crate::output::write_atomic;
use std::path::{Path, PathBuf};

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
    let ladder = Ladder::read_checked(&args.ladder).map_err(|e| {
        eprintln!("error: {e}");
        2
    })?;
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
    let exe = current_exe().map_err(|e| {
        eprintln!("error: {e}");
        1
    })?;
    let bandwidth = bandwidth_of(&out, args.reuse);
    eprintln!(
        "bench: STREAM triad {:.2} GB/s (1 thread), {:.2} GB/s (2 threads){}",
        bandwidth.one,
        bandwidth.two,
        bandwidth
            .load
            .map_or(String::new(), |l| format!(", load average {l:.2}"))
    );
    let mut results = run_points(args, &ladder, &points, &exe, &out);
    add_qoi_errors(&ladder, &mut results);
    let mut code = if results.iter().any(|r| !r.ok) { 1 } else { 0 };
    let csv = out.join("work_precision.csv");
    if let Err(e) = write_table(&csv, &ladder, &results, Some(&bandwidth)) {
        eprintln!("error: cannot write `{}`: {e}", csv.display());
        code = 1;
    }
    let plots = write_plots(&ladder, &results, &out);
    let mut reproduce = format!(
        "fracporo bench {} --out {}",
        shell_quote(&args.ladder.display().to_string()),
        shell_quote(&out.display().to_string())
    );
    flags_text(&mut reproduce, args.ranks, args.repeat, args.quick);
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

/// The streaming bandwidth: with `reuse`, the one `out/bandwidth.txt` recorded (if any), else
/// measured now and recorded there.
fn bandwidth_of(out: &Path, reuse: bool) -> Bandwidth {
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
    match earlier.filter(|_| reuse) {
        Some(b) => b,
        None => {
            let b = measure_bandwidth();
            let load = b.load.map_or(String::new(), format_f64);
            let text = format!("{} {} {load}\n", format_f64(b.one), format_f64(b.two));
            let _ = write_atomic(&bw_file, text.as_bytes());
            b
        }
    }
}

/// Runs (or with `--reuse` reads back) every point, in rounds of the whole ladder so that the
/// runs of one point see the load at different times; a point's result is its fastest run.
fn run_points(
    args: &BenchArgs,
    ladder: &Ladder,
    points: &[Point],
    exe: &str,
    out: &Path,
) -> Vec<PointResult> {
    let n = points.len();
    let repeat = args.repeat.unwrap_or(ladder.repeat).max(1);
    let mut runs: Vec<Vec<PointResult>> = vec![Vec::new(); n];
    for (round, (k, p)) in (0..repeat).flat_map(|r| points.iter().enumerate().map(move |x| (r, x)))
    {
        let of = if repeat > 1 {
            format!(" (run {} of {repeat})", round + 1)
        } else {
            String::new()
        };
        let i = round as usize * n + k + 1;
        announce(i, n * repeat as usize, &p.series, p, &of);
        let r = if args.reuse {
            reuse_point(p, &run_dir(k, round), out)
        } else {
            run_point(exe, p, &run_dir(k, round), out)
        };
        print_outcome(ladder, k, round == 0, &r);
        runs[k].push(r);
    }
    runs.into_iter().map(fastest_run).collect()
}

/// Prints how point `k` went: its DOFs, time and errors, or why it failed; on its `first` run,
/// a warning for each error the ladder plots that its summary lacks.
fn print_outcome(ladder: &Ladder, k: usize, first: bool, r: &PointResult) {
    let (Some(s), true) = (&r.summary, r.ok) else {
        eprintln!("FAILED: {}", r.message);
        return;
    };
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
    for key in ladder.errors.iter().filter(|_| first) {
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
