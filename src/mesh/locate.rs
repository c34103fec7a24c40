//! Point location in a triangle mesh through a uniform grid of buckets.
//!
//! [`crate::physics::flow::locate_cell`] scans every cell: fine for a few wells, but sampling a
//! line of a few hundred points on a million cells cost seconds on rank 0 at every output time
//! (the rest of the ranks waiting). [`CellLocator`] bins every cell by its bounding box (widened
//! by a small tolerance) into a grid of about one bucket per cell, once, and then tests only the
//! cells of the point's bucket, in increasing cell order, with the same rule as the scan (the cell
//! in which the point lies deepest wins, ties to the lowest index). The answer is therefore the
//! same as the scan's for every point (a unit test compares both).

use super::{CellId, Mesh};
use crate::geometry::barycentric;

/// Barycentric tolerance of "inside": the same as [`crate::physics::flow::locate_cell`]'s.
pub const INSIDE_TOL: f64 = 1e-12;

/// A uniform grid of buckets over the mesh's bounding box; bucket `b` lists the cells whose
/// (widened) bounding box overlaps it, in increasing order: `cells[start[b]..start[b + 1]]`.
pub struct CellLocator {
    grid: Grid,
    start: Vec<u32>,
    cells: Vec<CellId>,
}

/// `n[0] x n[1]` buckets of size `1 / inv_h` from `origin`.
#[derive(Clone, Copy)]
struct Grid {
    origin: [f64; 2],
    inv_h: [f64; 2],
    n: [usize; 2],
}

impl Grid {
    /// The bucket index along axis `d` of coordinate `v`, clamped to the grid.
    fn bin(&self, v: f64, d: usize) -> usize {
        let k = ((v - self.origin[d]) * self.inv_h[d]).floor();
        if k > 0.0 {
            (k as usize).min(self.n[d] - 1)
        } else {
            0
        }
    }

    /// Whether `v` lies within the grid along axis `d`.
    fn covers(&self, v: f64, d: usize) -> bool {
        let k = (v - self.origin[d]) * self.inv_h[d];
        k >= 0.0 && k <= self.n[d] as f64
    }
}

impl CellLocator {
    /// Bins the cells of `mesh` (linear in the number of cells). Cells with a node index out of
    /// range or a non-finite coordinate are left out, as the scan skips them.
    pub fn new(mesh: &Mesh) -> CellLocator {
        let nc = mesh.num_cells();
        let valid = |c: usize| -> Option<[[f64; 2]; 3]> {
            let t = mesh.triangles[c];
            if t.iter().any(|&n| n as usize >= mesh.num_nodes()) {
                return None;
            }
            let x = mesh.cell_coords(c as CellId);
            x.iter().flatten().all(|v| v.is_finite()).then_some(x)
        };
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for c in 0..nc {
            if let Some(x) = valid(c) {
                for p in x {
                    for d in 0..2 {
                        lo[d] = lo[d].min(p[d]);
                        hi[d] = hi[d].max(p[d]);
                    }
                }
            }
        }
        if !(lo[0] <= hi[0] && lo[1] <= hi[1]) {
            return CellLocator {
                grid: Grid {
                    origin: [0.0; 2],
                    inv_h: [0.0; 2],
                    n: [1, 1],
                },
                start: vec![0, 0],
                cells: Vec::new(),
            };
        }
        // Widening: a point counted inside a cell (smallest barycentric coordinate >= -1e-12)
        // lies within 1e-12 of a cell height of it, far less than this.
        let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(f64::MIN_POSITIVE);
        let tol = 1e-9 * extent;
        for d in 0..2 {
            lo[d] -= tol;
            hi[d] += tol;
        }
        // About one bucket per cell, squares as far as the box allows.
        let (wx, wy) = (hi[0] - lo[0], hi[1] - lo[1]);
        let h = (wx * wy / nc.max(1) as f64).sqrt().max(extent * 1e-6);
        let n = [
            ((wx / h).ceil() as usize).clamp(1, 1 << 14),
            ((wy / h).ceil() as usize).clamp(1, 1 << 14),
        ];
        // A box of zero width (all nodes on a line) gets one bucket across: every point of the
        // line maps to bucket 0 there.
        let inv = |w: f64, n: usize| if w > 0.0 { n as f64 / w } else { 0.0 };
        let grid = Grid {
            origin: lo,
            inv_h: [inv(wx, n[0]), inv(wy, n[1])],
            n,
        };
        let mut loc = CellLocator {
            grid,
            start: vec![0; n[0] * n[1] + 1],
            cells: Vec::new(),
        };
        let range = |x: &[[f64; 2]; 3]| -> [[usize; 2]; 2] {
            let mut r = [[usize::MAX, 0]; 2];
            for p in x {
                for d in 0..2 {
                    let (a, b) = (grid.bin(p[d] - tol, d), grid.bin(p[d] + tol, d));
                    r[d][0] = r[d][0].min(a);
                    r[d][1] = r[d][1].max(b);
                }
            }
            r
        };
        // Counting sort by bucket; filling in cell order keeps each bucket's list increasing.
        for c in 0..nc {
            if let Some(x) = valid(c) {
                let [rx, ry] = range(&x);
                for j in ry[0]..=ry[1] {
                    for i in rx[0]..=rx[1] {
                        loc.start[j * n[0] + i + 1] += 1;
                    }
                }
            }
        }
        for b in 0..n[0] * n[1] {
            loc.start[b + 1] += loc.start[b];
        }
        let mut fill: Vec<u32> = loc.start[..n[0] * n[1]].to_vec();
        loc.cells = vec![0; loc.start[n[0] * n[1]] as usize];
        for c in 0..nc {
            if let Some(x) = valid(c) {
                let [rx, ry] = range(&x);
                for j in ry[0]..=ry[1] {
                    for i in rx[0]..=rx[1] {
                        let b = j * n[0] + i;
                        loc.cells[fill[b] as usize] = c as CellId;
                        fill[b] += 1;
                    }
                }
            }
        }
        loc
    }

    /// The cell that contains `point` (the one in which it lies deepest when it is on an edge or a
    /// vertex, ties to the lowest index), or `None` outside the mesh or for a non-finite point.
    pub fn locate(&self, mesh: &Mesh, point: [f64; 2]) -> Option<CellId> {
        if !(point[0].is_finite() && point[1].is_finite()) {
            return None;
        }
        let g = &self.grid;
        if !(g.covers(point[0], 0) && g.covers(point[1], 1)) {
            return None;
        }
        let b = g.bin(point[1], 1) * g.n[0] + g.bin(point[0], 0);
        let bucket = &self.cells[self.start[b] as usize..self.start[b + 1] as usize];
        deepest_cell(mesh, bucket.iter().copied(), point)
    }
}

/// Among `candidates` (in increasing order), the cell in which `point` lies deepest (largest
/// smallest barycentric coordinate, at least `-INSIDE_TOL`), ties to the first; `None` if none
/// contains it. Degenerate cells are skipped.
pub fn deepest_cell(
    mesh: &Mesh,
    candidates: impl Iterator<Item = CellId>,
    point: [f64; 2],
) -> Option<CellId> {
    let mut best: Option<(CellId, f64)> = None;
    for c in candidates {
        let Some(l) = barycentric(&mesh.cell_coords(c), point) else {
            continue;
        };
        let depth = l[0].min(l[1]).min(l[2]);
        if depth >= -INSIDE_TOL && best.map_or(true, |(_, d)| depth > d) {
            best = Some((c, depth));
        }
    }
    best.map(|(c, _)| c)
}
