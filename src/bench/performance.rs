//! `fracporo bench --all [--benches DIR] [--report FILE]`: runs every ladder of a directory (or
//! the ladder files given) and writes one markdown report (docs/performance.md) with, per ladder,
//! its work-precision plot (copied next to the report), wall time per phase and peak memory, and,
//! for ladders that ask PETSc for `-log_view`, the scale figures (Krylov iterations per Newton
//! step, assembly rate, memory per million DOFs, the memory-bandwidth bound of the solve and the
//! 2-rank speed-up). A hand-written block between the notes markers survives regeneration.

use super::args::BenchArgs;
use super::ladder::Ladder;
use super::plot::{plot_keys, series_names};
use super::probe::{measure_bandwidth, Metrics, TRIAD_N};
use super::run::{run_ladder, LadderRun};
use super::runner::{
    flags_text, runs_per_point, shell_quote, total_dofs, utc_now, Args, PointResult,
};
use crate::output::summary::WALL_TIME_KEYS;
use crate::output::write_atomic;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const NOTES_BEGIN: &str = "<!-- notes: hand-written, kept when this file is regenerated -->";
const NOTES_END: &str = "<!-- end of notes -->";

/// Options of a multi-ladder run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AllArgs {
    /// Ladder files, in order (from `--all`: every `*.toml` of `benches`, sorted).
    pub ladders: Vec<PathBuf>,
    pub all: bool,
    pub benches: PathBuf,
    /// Root output directory; ladder `x.toml` runs in `out/x`.
    pub out: PathBuf,
    pub report: PathBuf,
    pub ranks: Option<u32>,
    pub quick: bool,
    pub reuse: bool,
    /// Runs of every point (overrides each ladder's `repeat`).
    pub repeat: Option<u32>,
}

/// Parses the arguments of a multi-ladder run (`--all`, `--report`, `--benches` or several files).
pub fn parse_all(args: &[String]) -> Result<AllArgs, String> {
    let mut a = AllArgs {
        benches: PathBuf::from("benches"),
        out: PathBuf::from("out/bench"),
        ..Default::default()
    };
    let mut report = None;
    let mut it = Args::new(args);
    while let Some(arg) = it.next() {
        match arg.key {
            "--all" => a.all = true,
            "--quick" => a.quick = true,
            "--reuse" => a.reuse = true,
            "--benches" => a.benches = it.value(&arg)?.into(),
            "--out" => a.out = it.value(&arg)?.into(),
            "--report" => report = Some(PathBuf::from(it.value(&arg)?)),
            "--ranks" => a.ranks = Some(it.count(&arg)?),
            "--repeat" => a.repeat = Some(it.count(&arg)?),
            key if key.starts_with('-') => {
                return Err(format!(
                    "unknown option `{}` for bench (options are --all, --benches, --report, \
                     --out, --ranks, --repeat, --quick, --reuse, --triad)",
                    arg.arg
                ))
            }
            _ => a.ladders.push(PathBuf::from(arg.arg)),
        }
    }
    if a.all {
        if !a.ladders.is_empty() {
            return Err("give either --all or ladder files, not both".into());
        }
        a.ladders = ladders_in(&a.benches)?;
    }
    if a.ladders.is_empty() {
        return Err("no ladder: give ladder files or --all (every *.toml of --benches DIR)".into());
    }
    a.report = report.unwrap_or_else(|| a.out.join("performance.md"));
    Ok(a)
}

/// Every `*.toml` directly in `dir`, sorted by name (sub-directories such as `benches/cases` are
/// not ladders).
pub fn ladders_in(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let rd = std::fs::read_dir(dir).map_err(|e| {
        format!(
            "cannot read ladder directory `{}` (--benches): {e}",
            dir.display()
        )
    })?;
    let mut v: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    if v.is_empty() {
        return Err(format!(
            "ladder directory `{}` (--benches) has no *.toml ladder",
            dir.display()
        ));
    }
    Ok(v)
}

fn stem(p: &Path) -> String {
    p.file_stem()
        .map_or("bench".into(), |s| s.to_string_lossy().into_owned())
}

/// Runs every ladder and writes the report; returns the worst exit code.
pub fn run_all(a: &AllArgs) -> i32 {
    // Check every ladder before anything runs, so a typo in the last one costs nothing.
    for l in &a.ladders {
        if let Err(e) = Ladder::read_checked(l) {
            eprintln!("error: {e}");
            return 2;
        }
    }
    let mut worst = 0;
    let mut runs = Vec::new();
    for l in &a.ladders {
        let args = BenchArgs {
            ladder: l.clone(),
            out: Some(a.out.join(stem(l))),
            ranks: a.ranks,
            quick: a.quick,
            reuse: a.reuse,
            repeat: a.repeat,
        };
        eprintln!("bench: ladder {}", l.display());
        match run_ladder(&args) {
            Ok(r) => {
                worst = worst.max(r.code);
                runs.push(r);
            }
            Err(c) => worst = worst.max(c),
        }
    }
    let mut cmd = String::from("fracporo bench");
    if a.all {
        cmd.push_str(" --all");
        if a.benches != Path::new("benches") {
            let _ = write!(
                cmd,
                " --benches {}",
                shell_quote(&a.benches.display().to_string())
            );
        }
    } else {
        for l in &a.ladders {
            let _ = write!(cmd, " {}", shell_quote(&l.display().to_string()));
        }
    }
    if a.out != Path::new("out/bench") {
        let _ = write!(cmd, " --out {}", shell_quote(&a.out.display().to_string()));
    }
    let _ = write!(
        cmd,
        " --report {}",
        shell_quote(&a.report.display().to_string())
    );
    flags_text(&mut cmd, a.ranks, a.repeat, a.quick);
    if let Err(e) = write_performance(&a.report, &runs, &cmd) {
        eprintln!("error: cannot write `{}`: {e}", a.report.display());
        worst = worst.max(1);
    } else {
        eprintln!("bench: report in {}", a.report.display());
    }
    worst
}

/// `fracporo bench --triad`: prints the STREAM-triad bandwidth.
pub fn print_triad() -> i32 {
    let b = measure_bandwidth();
    println!(
        "STREAM triad (3 x {} MiB per thread): {:.2} GB/s on 1 thread, {:.2} GB/s on 2 threads{}",
        (TRIAD_N * 8) >> 20,
        b.one,
        b.two,
        b.load
            .map_or(String::new(), |l| format!(" (load average {l:.2})"))
    );
    0
}

fn opt(x: Option<f64>, digits: usize) -> String {
    x.map_or(String::new(), |v| format!("{v:.digits$}"))
}

fn sci(x: Option<f64>) -> String {
    x.map_or(String::new(), |v| format!("{v:.2e}"))
}

fn ok_summary(r: &PointResult) -> Option<&crate::output::summary::Summary> {
    r.summary.as_ref().filter(|_| r.ok)
}

fn metrics(run: &LadderRun, r: &PointResult) -> Option<Metrics> {
    ok_summary(r).map(|s| Metrics::of(s, &r.probe, r.peak_rss_kb, run.bandwidth.as_ref()))
}

/// The points of a ladder that differ only in the rank count: (1-rank index, n-rank index).
fn rank_pairs(results: &[PointResult]) -> Vec<(usize, usize)> {
    let mut v = Vec::new();
    for (j, b) in results.iter().enumerate() {
        if b.point.ranks < 2 || !b.ok {
            continue;
        }
        let one = results.iter().position(|a| {
            a.ok && a.point.ranks == 1
                && a.point.case == b.point.case
                && a.point.sets == b.point.sets
                && a.point.recipe == b.point.recipe
                && a.point.options == b.point.options
        });
        if let Some(i) = one {
            v.push((i, j));
        }
    }
    v
}

/// Solver time: `KSPSolve` + `PCSetUp` from -log_view, else the summary's solve + set-up.
fn solver_time(r: &PointResult) -> Option<f64> {
    match (r.probe.event("KSPSolve"), r.probe.event("PCSetUp")) {
        (Some(k), Some(p)) => Some(k.1 + p.1),
        _ => Some(r.wall_s("solve")? + r.wall_s("preconditioner_setup")?),
    }
}

/// The section of one ladder: its reproduce command, bandwidth and plot, then the tables of its
/// points.
fn ladder_section(m: &mut String, run: &LadderRun, img_dir: &Path, img_rel: &str) {
    let l = &run.ladder;
    let name = stem(Path::new(&l.file));
    let _ = writeln!(m, "## {}\n", l.title);
    let failed = run.results.iter().filter(|r| !r.ok).count();
    let _ = writeln!(
        m,
        "Ladder `{}`: {} point(s), {failed} failed. Reproduce: `{}` (CSV, plots and every \
         point's command line in `{}`).\n",
        l.file,
        run.results.len(),
        run.reproduce,
        run.out.display()
    );
    if let Some(b) = &run.bandwidth {
        let _ = writeln!(
            m,
            "STREAM triad at the start of this ladder: {:.2} GB/s (1 thread), {:.2} GB/s \
             (2 threads){}.\n",
            b.one,
            b.two,
            b.load
                .map_or(String::new(), |x| format!(", load average {x:.2}"))
        );
    }
    let png = run.out.join("work_precision.png");
    let written = run
        .plots
        .iter()
        .any(|(f, w)| *f == "work_precision.png" && *w);
    if written {
        let dest = img_dir.join(format!("{name}.png"));
        match small_png(&png, &dest) {
            Ok(()) => {
                let _ = writeln!(m, "![{}]({img_rel}/{name}.png)\n", l.title);
            }
            Err(e) => {
                let _ = writeln!(m, "(plot not copied to `{}`: {e})\n", dest.display());
            }
        }
    } else {
        let _ = writeln!(m, "(no plot: no successful point has a plotted error)\n");
    }
    phase_table(m, run);
    solver_table(m, run);
    speedup_table(m, run);
}

/// Wall time per phase, CPU per rank, peak memory and the errors of every point.
fn phase_table(m: &mut String, run: &LadderRun) {
    let l = &run.ladder;
    let errs = plot_keys(l, &run.results);
    let mut cols: Vec<String> = [
        "#",
        "series",
        "ranks",
        "overrides",
        "cells",
        "DOFs",
        "Krylov/Newton (max)",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    // The phases in the order of the row below (WALL_TIME_KEYS without "total", then the total).
    cols.extend(WALL_TIME_KEYS[1..].iter().map(|k| phase_title(k)));
    cols.extend(["total (s)", "CPU per rank", "peak RSS (MB)"].map(String::from));
    cols.extend(errs.iter().map(|e| format!("`{e}`")));
    let _ = writeln!(m, "| {} |", cols.join(" | "));
    let _ = writeln!(m, "|{}", "---|".repeat(cols.len()));
    for (k, r) in run.results.iter().enumerate() {
        let s = ok_summary(r);
        let mt = metrics(run, r).unwrap_or_default();
        let mut row = vec![
            k.to_string(),
            r.point.series.clone(),
            r.point.ranks.to_string(),
            format!("`{}`", r.point.sets_text()),
            s.map_or(String::new(), |s| s.mesh.cells.to_string()),
            s.map_or(String::new(), |s| total_dofs(s).to_string()),
            opt(mt.krylov_per_newton_max, 1),
        ];
        // The phases, then the total (WALL_TIME_KEYS starts with it).
        for key in WALL_TIME_KEYS[1..].iter().chain(&WALL_TIME_KEYS[..1]) {
            row.push(opt(r.wall_s(key), 3));
        }
        row.push(opt(r.cpu_per_rank, 2));
        row.push(opt(r.peak_rss_kb.map(|kb| kb as f64 / 1024.0), 0));
        for e in &errs {
            row.push(sci(s.and_then(|s| s.errors.get(e).copied())));
        }
        if !r.ok {
            row[6] = format!("failed: {}", r.message.replace('|', "\\|"));
        }
        let _ = writeln!(m, "| {} |", row.join(" | "));
    }
    let _ = writeln!(m);
}

/// The solver figures of the points that asked PETSc for `-log_view` or `-mat_view`.
fn solver_table(m: &mut String, run: &LadderRun) {
    let probed: Vec<usize> = (0..run.results.len())
        .filter(|&k| {
            let r = &run.results[k];
            r.ok && (r.probe.mat_nonzeros.is_some() || r.probe.event("FpJacobian").is_some())
        })
        .collect();
    if !probed.is_empty() {
        let _ = writeln!(
            m,
            "Solver figures, from `-log_view` (events summed over stages, max over ranks), \
             `-mat_view ::ascii_info` (the largest matrix) and hypre's `print_statistics` (the \
             first hierarchy). Assembly: triangles / ranks / (FpJacobian time per assembly); values \
             only: the same without the first assembly's pattern (FpJacobian less FpPattern). Bytes \
             per Krylov iteration, a lower bound: the operator once (AIJ 12 B per non-zero + 4 B \
             per row; BAIJ 8 B per non-zero + 4 B per block), the V-cycle's smoother sweeps (cycle \
             complexity) and one residual per level (operator complexity) at 12 B per non-zero, \
             and 10 vectors. Bound = bytes x Krylov iterations / triad bandwidth (2-thread \
             bandwidth for 2 ranks); `solve / bound` = KSPSolve time over it; `MatMult / bound` = \
             one MatMult's time over (matrix + 2 vectors) / bandwidth. Empty where the point did not \
             print the input (no bound without hypre's statistics, e.g. for `fpsa`; for a field \
             split it is a rough figure from the whole matrix and the \"u\" hierarchy). Kernels: \
             every matrix product, SOR sweep and triangular solve and the vector kernels PETSc \
             logged (MatMult, MatMultAdd, MatMultTranspose, MatSOR, MatSolve, VecMDot, VecMAXPY, \
             VecNorm, ...; not the events around them), their bytes from their logged flops (AIJ \
             6 B per flop, BAIJ (8 + 4 / bs^2) / 2; vectors 4 to 24 B per flop by kernel), a lower \
             bound that needs no model of the preconditioner and covers fpsa's levels and every \
             split; hypre's own V-cycles are outside it (`kernels / KSPSolve` says how much of the \
             solve the kernels are). `kernels / bound` = their time over bytes / bandwidth.\n"
        );
        let _ = writeln!(
            m,
            "| # | series | ranks | cells | matrix | non-zeros | AMG op./cycle complexity | \
             assembly (M tri/s/core) | values only (M tri/s/core) | peak MB per M DOFs | \
             MB per iteration | Krylov its | bound (s) | KSPSolve (s) | solve / bound | \
             MatMult / bound | kernels: GB | kernels (s) | kernel bound (s) | kernels / bound | \
             kernels / KSPSolve |"
        );
        let _ = writeln!(m, "|{}", "---|".repeat(21));
        for &k in &probed {
            let r = &run.results[k];
            let s = ok_summary(r).expect("probed points are ok");
            let mt = metrics(run, r).unwrap_or_default();
            let p = &r.probe;
            let cx = match (p.amg_operator_complexity, p.amg_cycle_complexity) {
                (Some(o), Some(c)) => format!("{o:.2} / {c:.2}"),
                _ => String::new(),
            };
            let row = [
                k.to_string(),
                r.point.series.clone(),
                r.point.ranks.to_string(),
                s.mesh.cells.to_string(),
                format!(
                    "{} bs {}",
                    p.mat_type.clone().unwrap_or_default(),
                    p.mat_bs.unwrap_or(1)
                ),
                p.mat_nonzeros.map_or(String::new(), |n| n.to_string()),
                cx,
                opt(mt.assembly_cells_per_s_per_core.map(|x| x / 1e6), 2),
                opt(mt.values_cells_per_s_per_core.map(|x| x / 1e6), 2),
                opt(mt.rss_mb_per_mdof, 0),
                opt(mt.iteration_bytes.map(|b| b / 1e6), 1),
                s.krylov_iterations.to_string(),
                opt(mt.bound_s, 3),
                opt(mt.ksp_solve_s, 3),
                opt(mt.solve_over_bound, 1),
                opt(mt.matmult_over_bound, 2),
                opt(mt.kernel_bytes.map(|b| b / 1e9), 1),
                opt(mt.kernel_s, 3),
                opt(mt.kernel_bound_s, 3),
                opt(mt.kernel_over_bound, 2),
                opt(mt.kernel_share, 2),
            ];
            let _ = writeln!(m, "| {} |", row.join(" | "));
        }
        let _ = writeln!(m);
    }
}

/// The speed-up of every point on more ranks over the same point on 1 rank.
fn speedup_table(m: &mut String, run: &LadderRun) {
    let pairs = rank_pairs(&run.results);
    if !pairs.is_empty() {
        let repeat = runs_per_point(&run.results);
        let each = repeat > 1;
        let _ = writeln!(
            m,
            "Speed-up on more ranks (same point; solver = KSPSolve + PCSetUp when `-log_view` \
             was on, else solve + PC set-up from the summary){}:\n",
            if each {
                format!(
                    ". Every point ran {} times: the figures are those of each point's fastest \
                     run, and `per round` gives the total's speed-up of the runs made one after \
                     the other (the 1-rank point's run k against the other's run k)",
                    repeat
                )
            } else {
                String::new()
            }
        );
        let _ = writeln!(
            m,
            "| points | series | cells | ranks | total 1 rank (s) | total (s) | speed-up total | \
             solver 1 rank (s) | solver (s) | speed-up solver | assembly speed-up |{}",
            if each { " per round |" } else { "" }
        );
        let _ = writeln!(m, "|{}", "---|".repeat(11 + each as usize));
        for (i, j) in pairs {
            let (a, b) = (&run.results[i], &run.results[j]);
            let ratio = |x: Option<f64>, y: Option<f64>| match (x, y) {
                (Some(x), Some(y)) if y > 0.0 => Some(x / y),
                _ => None,
            };
            let mut row = vec![
                format!("{i} / {j}"),
                b.point.series.clone(),
                ok_summary(b).map_or(String::new(), |s| s.mesh.cells.to_string()),
                b.point.ranks.to_string(),
                opt(a.wall_s("total"), 3),
                opt(b.wall_s("total"), 3),
                opt(ratio(a.wall_s("total"), b.wall_s("total")), 2),
                opt(solver_time(a), 3),
                opt(solver_time(b), 3),
                opt(ratio(solver_time(a), solver_time(b)), 2),
                opt(ratio(a.wall_s("assembly"), b.wall_s("assembly")), 2),
            ];
            if each {
                let per: Vec<String> = a
                    .runs
                    .iter()
                    .zip(&b.runs)
                    .map(|(x, y)| opt(ratio(x.wall_total_s, y.wall_total_s), 2))
                    .collect();
                row.push(per.join(", "));
            }
            let _ = writeln!(m, "| {} |", row.join(" | "));
        }
        let _ = writeln!(m);
    }
}

/// Copies a plot as a small paletted PNG: the 256 most frequent colours are kept exactly and every
/// other pixel (anti-aliasing) takes the nearest of them. A plot of about 150 kB becomes about 20.
pub fn small_png(src: &Path, dest: &Path) -> std::io::Result<()> {
    use std::collections::HashMap;
    let bad = |e: String| std::io::Error::new(std::io::ErrorKind::InvalidData, e);
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(src)?));
    let mut reader = dec.read_info().map_err(|e| bad(e.to_string()))?;
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader
        .next_frame(&mut buf)
        .map_err(|e| bad(e.to_string()))?;
    let channels = match info.color_type {
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        other => return Err(bad(format!("unexpected PNG colour type {other:?}"))),
    };
    if info.bit_depth != png::BitDepth::Eight {
        return Err(bad("unexpected PNG bit depth".into()));
    }
    let px: Vec<[u8; 3]> = buf[..info.buffer_size()]
        .chunks(channels)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    let mut count: HashMap<[u8; 3], usize> = HashMap::new();
    for p in &px {
        *count.entry(*p).or_insert(0) += 1;
    }
    let mut colours: Vec<([u8; 3], usize)> = count.into_iter().collect();
    colours.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    let palette: Vec<[u8; 3]> = colours.iter().take(256).map(|c| c.0).collect();
    let nearest = |c: &[u8; 3]| -> u8 {
        let d = |p: &[u8; 3]| -> i32 {
            (0..3)
                .map(|k| (i32::from(p[k]) - i32::from(c[k])).pow(2))
                .sum()
        };
        (0..palette.len())
            .min_by_key(|&i| d(&palette[i]))
            .unwrap_or(0) as u8
    };
    let index: HashMap<[u8; 3], u8> = colours.iter().map(|c| (c.0, nearest(&c.0))).collect();
    let data: Vec<u8> = px.iter().map(|p| index[p]).collect();
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, info.width, info.height);
        enc.set_color(png::ColorType::Indexed);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_palette(palette.concat());
        enc.set_compression(png::Compression::Best);
        enc.set_filter(png::FilterType::NoFilter);
        let mut w = enc.write_header().map_err(|e| bad(e.to_string()))?;
        w.write_image_data(&data).map_err(|e| bad(e.to_string()))?;
    }
    write_atomic(dest, &out)
}

/// One row per series of the ladders that asked PETSc for `-log_view` (the scale study): the
/// range of mesh sizes, the largest Krylov iterations per Newton step over it, and at its largest
/// point the assembly rates (per Jacobian and values only), memory per million DOFs, solve over
/// bound and the speed-up over the same point on 1 rank.
fn scale_summary(m: &mut String, runs: &[LadderRun]) {
    let mut rows = Vec::new();
    for run in runs {
        let pairs = rank_pairs(&run.results);
        for series in series_names(&run.results) {
            let idx: Vec<usize> = (0..run.results.len())
                .filter(|&k| {
                    let r = &run.results[k];
                    r.ok && r.point.series == series && r.probe.event("FpJacobian").is_some()
                })
                .collect();
            let (Some(&first), Some(&last)) = (idx.first(), idx.last()) else {
                continue;
            };
            let cells = |k: usize| ok_summary(&run.results[k]).map_or(0, |s| s.mesh.cells);
            let kn_max = idx
                .iter()
                .filter_map(|&k| metrics(run, &run.results[k])?.krylov_per_newton_max)
                .reduce(f64::max);
            let big = metrics(run, &run.results[last]).unwrap_or_default();
            let speed = pairs.iter().find(|(_, j)| *j == last).map(|&(i, j)| {
                let (a, b) = (&run.results[i], &run.results[j]);
                let t = a.wall_s("total").zip(b.wall_s("total")).map(|(x, y)| x / y);
                let sv = solver_time(a).zip(solver_time(b)).map(|(x, y)| x / y);
                format!("{} / {}", opt(t, 2), opt(sv, 2))
            });
            rows.push(vec![
                format!("`{}`", run.ladder.file),
                series,
                run.results[last].point.ranks.to_string(),
                format!("{} .. {}", cells(first), cells(last)),
                opt(kn_max, 1),
                opt(big.assembly_cells_per_s_per_core.map(|x| x / 1e6), 2),
                opt(big.values_cells_per_s_per_core.map(|x| x / 1e6), 2),
                opt(big.rss_mb_per_mdof, 0),
                opt(big.solve_over_bound, 1),
                opt(big.kernel_over_bound, 2),
                speed.unwrap_or_default(),
            ]);
        }
    }
    if rows.is_empty() {
        return;
    }
    let _ = writeln!(
        m,
        "## Scale summary\n\nPer series of the scale ladders (those run with `-log_view`); the last \
         six columns are at the series' largest mesh. Targets (issue 6): Krylov iterations per \
         Newton step at most 25 and independent of the mesh from 10 thousand to 1 million \
         triangles; assembly at least 1 million triangles per second per core (per Jacobian, \
         and without the first one's pattern: values only); 2 ranks at least \
         1.6 times faster than 1 rank. Details, and how each figure is computed, in the ladder \
         sections below.\n"
    );
    let _ = writeln!(
        m,
        "| ladder | series | ranks | triangles | Krylov/Newton (max) | assembly (M tri/s/core) \
         | values only (M tri/s/core) | peak MB per M DOFs | solve / bandwidth bound | kernels \
         / bandwidth bound | speed-up vs 1 rank (total / solver) |"
    );
    let _ = writeln!(m, "|{}", "---|".repeat(11));
    for r in rows {
        let _ = writeln!(m, "| {} |", r.join(" | "));
    }
    let _ = writeln!(m);
}

/// The notes block of an existing report (markers included), or a placeholder.
fn notes_of(path: &Path) -> String {
    let old = std::fs::read_to_string(path).unwrap_or_default();
    if let (Some(a), Some(b)) = (old.find(NOTES_BEGIN), old.find(NOTES_END)) {
        if a < b {
            return old[a..b + NOTES_END.len()].to_string();
        }
    }
    format!("{NOTES_BEGIN}\n\n(No notes yet.)\n\n{NOTES_END}")
}

/// Writes the markdown report and copies each ladder's work-precision PNG into a directory named
/// after the report (docs/performance.md -> docs/performance/).
pub fn write_performance(path: &Path, runs: &[LadderRun], cmd: &str) -> std::io::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let img_rel = stem(path);
    let img_dir = dir.join(&img_rel);
    std::fs::create_dir_all(&img_dir)?;
    let mut m = String::new();
    let _ = writeln!(m, "# Performance\n");
    let _ = writeln!(
        m,
        "Generated by fracporo {} on {} with\n\n```sh\n{cmd}\n```\n\n(run from the repository \
         root after `cargo build --release`; `fracporo` is `target/release/fracporo`). Each \
         ladder's section has its own reproduce command. Wall times are the runs' own \
         `wall_time_s`; peak RSS is the largest single process (GNU time `%M`); CPU per rank is \
         the run's user + system time over (elapsed time x ranks), the share of a core each \
         rank got. This machine has {} cores shared with other users: times vary with the \
         load, which each section records with the bandwidth measured next to it.\n",
        env!("CARGO_PKG_VERSION"),
        utc_now(),
        std::thread::available_parallelism().map_or(0, |n| n.get())
    );
    let _ = writeln!(m, "{}\n", notes_of(path));
    scale_summary(&mut m, runs);
    for run in runs {
        ladder_section(&mut m, run, &img_dir, &img_rel);
    }
    write_atomic(path, m.as_bytes())
}

/// Column title of a `wall_time_s` phase.
fn phase_title(key: &str) -> String {
    match key {
        "preconditioner_setup" => "PC set-up".into(),
        "setup" => "set-up".into(),
        k => k.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(v: &[&str]) -> Vec<String> {
        v.iter().map(|x| x.to_string()).collect()
    }

    #[test]
    fn multi_ladder_arguments() {
        let a = parse_all(&s(&["a.toml", "b.toml", "--report", "r.md", "--quick"])).unwrap();
        assert_eq!(
            a.ladders,
            [PathBuf::from("a.toml"), PathBuf::from("b.toml")]
        );
        assert_eq!(a.report, PathBuf::from("r.md"));
        assert!(a.quick && !a.all);
        let a = parse_all(&s(&["x.toml", "--out=o"])).unwrap();
        assert_eq!(a.report, PathBuf::from("o/performance.md"));
        assert!(parse_all(&s(&["--all", "x.toml"])).is_err());
        assert!(parse_all(&s(&["--report"]))
            .unwrap_err()
            .contains("--report"));
        let e = parse_all(&s(&["--all", "--benches", "/no/such/dir"])).unwrap_err();
        assert!(e.contains("/no/such/dir") && e.contains("--benches"), "{e}");
    }

    #[test]
    fn notes_survive_and_default_is_a_placeholder() {
        let dir = std::env::temp_dir().join(format!("fp_notes_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("perf.md");
        assert!(notes_of(&p).contains("No notes yet"));
        std::fs::write(&p, format!("x\n{NOTES_BEGIN}\nmine\n{NOTES_END}\ny")).unwrap();
        assert_eq!(notes_of(&p), format!("{NOTES_BEGIN}\nmine\n{NOTES_END}"));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn utc_date_has_the_expected_shape() {
        let d = utc_now();
        assert_eq!(d.len(), "2026-12-12 13:30 UTC".len(), "{d}");
        assert!(d.starts_with("20") && d.ends_with(" UTC"), "{d}");
    }
}
