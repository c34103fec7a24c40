//! The plots of a ladder: `work_precision.png` (error against wall time) and `error_vs_dofs.png`,
//! one line per error key and series.

use super::csv::error_keys;
use super::ladder::Ladder;
use super::runner::{total_dofs, PointResult};
use crate::output::plot::{line_plot, Series, Style};
use crate::output::summary::Summary;
use std::path::Path;

/// The series names, in the order they first appear.
pub(super) fn series_names(results: &[PointResult]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for r in results {
        if !names.contains(&r.point.series) {
            names.push(r.point.series.clone());
        }
    }
    names
}

/// The error keys plotted: the ladder's `errors`, else every error key found.
pub(super) fn plot_keys(ladder: &Ladder, results: &[PointResult]) -> Vec<String> {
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

/// Writes both plots into `out` (removing an old one first); returns each file and whether it
/// was written (not when no successful point has a plotted error).
pub(super) fn write_plots(
    ladder: &Ladder,
    results: &[PointResult],
    out: &Path,
) -> Vec<(&'static str, bool)> {
    let mut plots = Vec::new();
    let wall = |s: &Summary| s.wall_time_s.get("total").copied().unwrap_or(f64::NAN);
    let dofs = |s: &Summary| total_dofs(s) as f64;
    let xs: [(&str, &str, &XOf); 2] = [
        ("work_precision.png", "wall time (s)", &wall),
        ("error_vs_dofs.png", "degrees of freedom", &dofs),
    ];
    for (file, xlabel, x) in xs {
        let series = plot_series(ladder, results, x);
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
    plots
}
