//! The memory a run will need, checked before meshing: the peak resident memory estimated from
//! the case's expected cell count and physics, against the memory the machine has available.
//!
//! The model is `peak per rank = base + cells * (replicated + distributed / ranks)` bytes, with
//! coefficients fitted to the peak RSS (GNU time) of shipped cases at 90k to 370k cells on 1 and
//! 2 ranks (docs/case-format.md, "Memory check"). Every rank holds the whole mesh (replicated), the
//! matrices and preconditioners are split among the ranks (distributed). All ranks of a run share
//! one node here, so the node needs `ranks` times that, against `MemAvailable` of /proc/meminfo.

use crate::case::{Case, Geometry};
use crate::error::AppError;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use std::io::BufRead;

/// sqrt(3)/4: the area of an equilateral triangle of unit edge.
const EQUILATERAL: f64 = 0.433_012_701_892_219_3;

/// Cells the built-in mesher makes per equilateral triangle of edge `mesh.size` that fits in the
/// domain: measured 1.555 on the unit square at h = 0.00625 (91953 cells) and 1.552 at
/// h = 0.003125 (366918); its Delaunay refinement keeps every edge below the target size.
const MESHER_CELLS_PER_EQUILATERAL: f64 = 1.55;

/// The physics of a run, as far as its memory goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PhysicsKind {
    Mechanics,
    Flow,
    Coupled,
    CoupledFractures,
}

impl PhysicsKind {
    pub fn of(case: &Case) -> PhysicsKind {
        match (case.physics.mechanics, case.physics.flow) {
            (true, true) if !case.fractures.is_empty() => PhysicsKind::CoupledFractures,
            (true, true) => PhysicsKind::Coupled,
            (false, true) => PhysicsKind::Flow,
            _ => PhysicsKind::Mechanics,
        }
    }

    /// (replicated, distributed) bytes per cell of the peak RSS, fitted on the default recipes.
    fn bytes_per_cell(self) -> (f64, f64) {
        match self {
            PhysicsKind::Mechanics => (MECH.0, MECH.1),
            PhysicsKind::Flow => (FLOW.0, FLOW.1),
            PhysicsKind::Coupled => (COUPLED.0, COUPLED.1),
            PhysicsKind::CoupledFractures => (COUPLED_FRAC.0, COUPLED_FRAC.1),
        }
    }
}

/// Resident memory of a process before any cell (libraries, MPI, PETSc): about 45 MB measured.
const BASE_BYTES: f64 = 45.0e6;
// (replicated, distributed) bytes per cell. Their sum is the slope of the peak RSS on 1 rank
// between the two sizes measured (the base above at the origin for flow and the coupled
// fractures); the split is the 2-rank run's largest rank, `base + cells (rep + dist / 2)`.
const MECH: (f64, f64) = (280.0, 960.0);
const FLOW: (f64, f64) = (430.0, 300.0);
const COUPLED: (f64, f64) = (560.0, 2700.0);
const COUPLED_FRAC: (f64, f64) = (1590.0, 2210.0);

/// The peak resident memory of one rank (bytes) for `cells` cells on `ranks` ranks.
pub fn peak_bytes_per_rank(kind: PhysicsKind, cells: f64, ranks: usize) -> f64 {
    let (rep, dist) = kind.bytes_per_cell();
    BASE_BYTES + cells * (rep + dist / ranks.max(1) as f64)
}

/// The number of cells the case's mesh will have: estimated for the built-in mesher from the
/// domain's area, `mesh.size` and the `[[mesh.refine]]` discs; read from the `$Elements` header
/// of a Gmsh file (all elements, an upper bound on the triangles). `None` when it cannot tell.
pub fn expected_cells(case: &Case) -> Option<f64> {
    match &case.geometry {
        Geometry::Polygon { vertices, .. } => {
            let h = case.mesh.size?;
            let area = polygon_area(vertices);
            let mut per_equilateral = area / (EQUILATERAL * h * h);
            for r in &case.mesh.refine {
                per_equilateral +=
                    refine_extra(h, r.size, r.radius).min(area / (EQUILATERAL * r.size * r.size));
            }
            Some(per_equilateral * MESHER_CELLS_PER_EQUILATERAL)
        }
        Geometry::MeshFile(path) => gmsh_element_count(path),
    }
}

fn polygon_area(v: &[[f64; 2]]) -> f64 {
    let n = v.len();
    let twice: f64 = (0..n)
        .map(|i| {
            let (a, b) = (v[i], v[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum();
    0.5 * twice.abs()
}

/// Equilateral triangles a refine disc adds over the global size `h`: size `s` within `radius`,
/// graded linearly back to `h` at `2 radius` (the mesher's size field), integrated over the disc.
fn refine_extra(h: f64, s: f64, radius: f64) -> f64 {
    if s >= h || radius <= 0.0 {
        return 0.0;
    }
    let density = |size: f64| 1.0 / (EQUILATERAL * size * size) - 1.0 / (EQUILATERAL * h * h);
    let inner = std::f64::consts::PI * radius * radius * density(s);
    // The ring from radius to 2 radius, by the midpoint rule on 64 rings.
    let n = 64;
    let dr = radius / n as f64;
    let ring: f64 = (0..n)
        .map(|k| {
            let d = radius + (k as f64 + 0.5) * dr;
            let size = s + (h - s) * (d - radius) / radius;
            2.0 * std::f64::consts::PI * d * dr * density(size)
        })
        .sum();
    inner + ring
}

/// The element count of a Gmsh MSH 4.1 file's `$Elements` header (ASCII files; `None` otherwise).
fn gmsh_element_count(path: &std::path::Path) -> Option<f64> {
    let file = std::fs::File::open(path).ok()?;
    let mut reader = std::io::BufReader::new(file);
    let mut line = Vec::new();
    loop {
        line.clear();
        if reader.read_until(b'\n', &mut line).ok()? == 0 {
            return None;
        }
        if line.starts_with(b"$Elements") {
            break;
        }
    }
    line.clear();
    reader.read_until(b'\n', &mut line).ok()?;
    let text = std::str::from_utf8(&line).ok()?;
    text.split_whitespace().nth(1)?.parse::<f64>().ok()
}

/// `MemAvailable` of /proc/meminfo (bytes), `None` where there is none.
pub fn available_bytes() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// Refuses a case whose estimated peak memory on `world`'s ranks exceeds the node's available
/// memory, unless `force`. Rank 0 reads the available memory and broadcasts it, so every rank
/// decides the same. Silent when the case fits or when nothing can be estimated.
pub fn check_memory(world: &SimpleCommunicator, case: &Case, force: bool) -> Result<(), AppError> {
    if force {
        return Ok(());
    }
    let Some(cells) = expected_cells(case) else {
        return Ok(());
    };
    let mut avail = if world.rank() == 0 {
        available_bytes().unwrap_or(-1.0)
    } else {
        0.0
    };
    world.process_at_rank(0).broadcast_into(&mut avail);
    if avail < 0.0 {
        return Ok(());
    }
    match memory_verdict(case, cells, world.size() as usize, avail) {
        Some(msg) => Err(AppError::Input(msg)),
        None => Ok(()),
    }
}

/// The refusal message when `ranks` ranks of the case's physics on `cells` cells need more than
/// `avail` bytes in all, `None` when they fit.
pub fn memory_verdict(case: &Case, cells: f64, ranks: usize, avail: f64) -> Option<String> {
    let kind = PhysicsKind::of(case);
    let need = peak_bytes_per_rank(kind, cells, ranks) * ranks as f64;
    if need <= avail {
        return None;
    }
    let src = case.source.display();
    let gb = |b: f64| b / 1e9;
    let what = format!(
        "about {cells:.2e} cells need an estimated {:.1} GB of memory on {ranks} rank(s), more than the {:.1} GB available",
        gb(need),
        gb(avail)
    );
    Some(match (&case.geometry, case.mesh.size) {
        (Geometry::Polygon { .. }, Some(h)) => {
            // Cells go as 1/h^2: the size at which the estimate meets 90 % of the memory.
            let (rep, dist) = kind.bytes_per_cell();
            let per_cell = ranks as f64 * (rep + dist / ranks as f64);
            let fit = (0.9 * avail - ranks as f64 * BASE_BYTES).max(0.0) / per_cell;
            let h_fit = h * (cells / fit.max(1.0)).sqrt();
            format!(
                "{src}: mesh.size = {h}: {what}; give a larger mesh.size (about {h_fit:.2e} fits) or pass --force to run anyway"
            )
        }
        _ => format!("{src}: mesh.file: {what}; give a coarser mesh or pass --force to run anyway"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refine_disc_adds_its_cells() {
        // Size s everywhere within the disc, no grading: the inner part is exact.
        let inner = std::f64::consts::PI * 0.04 / (EQUILATERAL * 1e-4)
            - std::f64::consts::PI * 0.04 / (EQUILATERAL * 0.01);
        let extra = refine_extra(0.1, 0.01, 0.2);
        assert!(extra > inner, "{extra} {inner}");
        assert!(extra < 2.5 * inner, "{extra} {inner}");
        assert_eq!(refine_extra(0.1, 0.2, 0.2), 0.0);
    }
}
