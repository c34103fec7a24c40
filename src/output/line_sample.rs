//! Line samples (`[[output.line]]`): the fields along a segment as CSV and PNG plots.

use super::fields::Fieldset;
use crate::case;
use crate::error::AppError;
use crate::mesh::Mesh;
use std::path::Path;

/// Samples the matrix pressure along a line (the cell containing each point) and writes
/// `<case>_line_<name>_<index>.csv` (s, x, y, p) and a PNG plot of p against s.
#[allow(clippy::too_many_arguments)]
pub fn write_line_sample(
    dir: &Path,
    case_name: &str,
    index: usize,
    t: f64,
    mesh: &Mesh,
    locator: &crate::mesh::CellLocator,
    fs: &Fieldset,
    line: &case::SampleLine,
) -> Result<(), AppError> {
    use crate::output::plot::{line_plot, Series, Style};
    let n = line.points;
    let len = crate::geometry::length(line.from, line.to);
    let (has_p, has_u) = (!fs.p.is_empty(), !fs.u.is_empty());
    let mut rows = Vec::with_capacity(n);
    for k in 0..n {
        let a = k as f64 / (n - 1) as f64;
        let x = [
            line.from[0] + a * (line.to[0] - line.from[0]),
            line.from[1] + a * (line.to[1] - line.from[1]),
        ];
        if let Some(c) = locator.locate(mesh, x) {
            let mut row = vec![a * len, x[0], x[1]];
            if has_p {
                row.push(fs.p[c as usize]);
            }
            if has_u {
                // P1 interpolation in the cell (on the split mesh: the copies of that side).
                let xc = mesh.cell_coords(c);
                let l = crate::geometry::barycentric(&xc, x).unwrap_or([1.0 / 3.0; 3]);
                let t = mesh.triangles[c as usize];
                for comp in 0..2 {
                    row.push((0..3).map(|i| l[i] * fs.u[t[i] as usize][comp]).sum());
                }
            }
            rows.push(row);
        }
    }
    let stem = format!("{case_name}_line_{}_{index:04}", line.name);
    let io = |e: std::io::Error| {
        AppError::Run(format!("cannot write {}: {e}", dir.join(&stem).display()))
    };
    let mut header = vec!["s", "x", "y"];
    if has_p {
        header.push("pressure");
    }
    if has_u {
        header.extend(["ux", "uy"]);
    }
    crate::output::csv::write_csv(&dir.join(format!("{stem}.csv")), &header, &rows).map_err(io)?;
    let column = |j: usize| -> Vec<(f64, f64)> { rows.iter().map(|r| (r[0], r[j])).collect() };
    if has_p {
        line_plot(
            &dir.join(format!("{stem}.png")),
            &format!("pressure along {} at t = {t:.4e} s", line.name),
            "distance along the line (m)",
            "pressure (Pa)",
            &[Series::new("pressure", column(3), Style::Line)],
            false,
            false,
        )
        .map_err(io)?;
    }
    if has_u {
        let j = if has_p { 4 } else { 3 };
        line_plot(
            &dir.join(format!("{stem}_displacement.png")),
            &format!("displacement along {} at t = {t:.4e} s", line.name),
            "distance along the line (m)",
            "displacement (m)",
            &[
                Series::new("ux", column(j), Style::Line),
                Series::new("uy", column(j + 1), Style::Line),
            ],
            false,
            false,
        )
        .map_err(io)?;
    }
    Ok(())
}
