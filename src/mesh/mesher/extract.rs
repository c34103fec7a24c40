//! Conversion of the refined triangulation to a [`Mesh`]: Hilbert-ordered nodes and cells,
//! boundary edges and constraint pieces.

use super::chains::{vpos, walk};
use super::predicates::{hilbert_index, orient};
use super::validate::Polygon;
use super::{Cdt, MeshError, MeshSpec};
use crate::mesh::{BoundaryEdge, Mesh, NodeId};
use spade::Triangulation;

/// The index along a Hilbert curve (of a 2^16 x 2^16 grid over the box `lo..hi`, stretched to a
/// square) of a point in that box: sorting by it keeps points that are close in space close in
/// the order (the mesher numbers nodes and cells this way; the partition groups cells by it).
pub(crate) fn hilbert_key(lo: [f64; 2], hi: [f64; 2]) -> impl Fn([f64; 2]) -> u64 {
    let ext = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(f64::MIN_POSITIVE);
    move |p: [f64; 2]| {
        let q = |x: f64, l: f64| (((x - l) / ext) * 65535.0).round().clamp(0.0, 65535.0) as u32;
        hilbert_index(q(p[0], lo[0]), q(p[1], lo[1]))
    }
}

pub(super) fn extract(
    cdt: &Cdt,
    excluded: &[bool],
    poly: &Polygon,
    poly_vid: &[usize],
    seg_vid: &[(usize, usize)],
    spec: &MeshSpec,
) -> Result<Mesh, MeshError> {
    let nv = cdt.num_vertices();
    let mut faces: Vec<(usize, [usize; 3])> = Vec::new();
    // Mesh edges with a single domain triangle; each must be a walked boundary edge.
    let mut open = 0usize;
    for f in cdt.inner_faces() {
        let fi = f.fix().index();
        if excluded[fi] {
            continue;
        }
        faces.push((fi, f.vertices().map(|v| v.fix().index())));
        for e in f.adjacent_edges() {
            let other = e.rev().face().as_inner().map(|g| g.fix().index());
            if other.map_or(true, |g| excluded[g]) {
                open += 1;
            }
        }
    }
    if faces.is_empty() {
        return Err(MeshError::Internal("no triangle inside the polygon".into()));
    }
    let mut used = vec![false; nv];
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for (_, t) in &faces {
        for &v in t {
            if !used[v] {
                used[v] = true;
                let p = vpos(cdt, v);
                for k in 0..2 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
        }
    }
    let key = hilbert_key(lo, hi);
    let mut nodes: Vec<(u64, usize)> = (0..nv)
        .filter(|&v| used[v])
        .map(|v| (key(vpos(cdt, v)), v))
        .collect();
    nodes.sort_unstable();
    let mut new_id = vec![NodeId::MAX; nv];
    let mut points = Vec::with_capacity(nodes.len());
    for (k, &(_, v)) in nodes.iter().enumerate() {
        new_id[v] = k as NodeId;
        points.push(vpos(cdt, v));
    }
    let mut cells: Vec<(u64, usize, [usize; 3])> = faces
        .iter()
        .map(|&(fi, t)| {
            let p = t.map(|v| vpos(cdt, v));
            let c = [
                (p[0][0] + p[1][0] + p[2][0]) / 3.0,
                (p[0][1] + p[1][1] + p[2][1]) / 3.0,
            ];
            (key(c), fi, t)
        })
        .collect();
    cells.sort_unstable();
    let mut face_cell = vec![u32::MAX; excluded.len()];
    let mut triangles = Vec::with_capacity(cells.len());
    for (c, &(_, fi, t)) in cells.iter().enumerate() {
        face_cell[fi] = c as u32;
        let mut tri = t.map(|v| new_id[v]);
        let x = tri.map(|v| points[v as usize]);
        let a = orient(x[0], x[1], x[2]);
        if a < 0.0 {
            tri.swap(1, 2);
        } else if a == 0.0 {
            return Err(MeshError::Internal(format!(
                "degenerate triangle at ({}, {})",
                x[0][0], x[0][1]
            )));
        }
        triangles.push(tri);
    }
    let cell_left = |face: Option<usize>, a: usize, b: usize| -> Result<u32, MeshError> {
        match face.map(|f| face_cell[f]) {
            Some(c) if c != u32::MAX => Ok(c),
            _ => Err(MeshError::Internal(format!(
                "constraint edge ({}, {})-({}, {}) has no domain triangle on its left",
                vpos(cdt, a)[0],
                vpos(cdt, a)[1],
                vpos(cdt, b)[0],
                vpos(cdt, b)[1]
            ))),
        }
    };
    let n = poly.v.len();
    let mut boundary_edges = Vec::new();
    for i in 0..n {
        for (a, b, face, _) in walk(cdt, poly_vid[i], poly_vid[(i + 1) % n])? {
            let cell = cell_left(face, a, b)?;
            boundary_edges.push(BoundaryEdge {
                nodes: [new_id[a], new_id[b]],
                part: poly.parts[i],
                cell,
            });
        }
    }
    // Every mesh edge with a single domain triangle must be one of the walked boundary edges.
    if open != boundary_edges.len() {
        return Err(MeshError::Internal(format!(
            "{open} open mesh edges but {} boundary edges on the polygon",
            boundary_edges.len()
        )));
    }
    let mut constraint_edges = Vec::new();
    for (k, &(a0, b0)) in seg_vid.iter().enumerate() {
        for (a, b, face, _) in walk(cdt, a0, b0)? {
            cell_left(face, a, b)?;
            constraint_edges.push(([new_id[a], new_id[b]], k as u32));
        }
    }
    Ok(Mesh {
        points,
        triangles,
        boundary_edges,
        part_names: spec.part_names.clone(),
        interior_lines: Vec::new(),
        constraint_edges,
    })
}
