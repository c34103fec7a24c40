//! `work_precision.csv`: one row per point of a ladder, with its overrides, sizes, iterations,
//! wall time per phase, memory, CPU, the [`Probe`] of its stdout, the derived [`Metrics`] and its
//! errors.

use super::ladder::Ladder;
use super::probe::{self, Bandwidth, Metrics};
use super::runner::{total_dofs, PointResult};
use crate::output::csv::{format_f64, write_csv_str};
use crate::output::summary::{Summary, WALL_TIME_KEYS};
use std::collections::BTreeSet;
use std::path::Path;

/// The error keys of the CSV: the requested ones, then any other found in the summaries.
pub(super) fn error_keys(ladder: &Ladder, results: &[PointResult]) -> Vec<String> {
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

/// The `--set` keys of the points, in the order they first appear.
pub(super) fn set_keys(results: &[PointResult]) -> Vec<String> {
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
pub(super) fn write_table(
    path: &Path,
    ladder: &Ladder,
    results: &[PointResult],
    bw: Option<&Bandwidth>,
) -> std::io::Result<()> {
    let sets = set_keys(results);
    let errs = error_keys(ladder, results);
    let header = header(&sets, &errs);
    let rows: Vec<Vec<String>> = results
        .iter()
        .enumerate()
        .map(|(k, r)| row(k, r, &sets, &errs, bw))
        .collect();
    let h: Vec<&str> = header.iter().map(String::as_str).collect();
    write_csv_str(path, &h, &rows)
}

/// The column names: `sets` are the override keys, `errs` the error keys.
fn header(sets: &[String], errs: &[String]) -> Vec<String> {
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
    header
}

/// The cells of point `k`.
fn row(
    k: usize,
    r: &PointResult,
    sets: &[String],
    errs: &[String],
    bw: Option<&Bandwidth>,
) -> Vec<String> {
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
    row.extend(sets.iter().map(|key| p.set_text(key)));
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
    for key in errs {
        row.push(num(&|s| s.errors.get(key).copied()));
    }
    row.push(r.message.clone());
    row
}
