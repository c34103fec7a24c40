//! Building the constrained Delaunay triangulation: pre-split constraint chains, incremental
//! loading into `spade`, and the refinement loop (angle and area limits, then local grading).

use super::breaks::{merge_close, Breaks, Chain, Classes};
use super::chains::{outside_mask, vpos};
use super::repair::{bad_triangles, min_angle_deg, repair, Forced};
use super::size::{presplit, SizeField, SQRT3_4};
use super::validate::Polygon;
use super::{Cdt, MeshError, MeshSpec};
use spade::{AngleLimit, Point2, RefinementParameters, Triangulation};
use std::panic::AssertUnwindSafe;

fn tri_err(e: spade::InsertionError) -> MeshError {
    MeshError::Triangulation(format!(
        "{e:?} (coordinates must be finite and of moderate magnitude)"
    ))
}

/// The constraint set to load: vertices, constraint edges (indices into `vertices`), and the
/// vertex ids of the polygon corners and of the end points of every extra segment.
pub(super) struct Constraints {
    pub vertices: Vec<Point2<f64>>,
    pub edges: Vec<[usize; 2]>,
    pub poly_vid: Vec<usize>,
    pub seg_vid: Vec<(usize, usize)>,
}

/// Pre-split every chain of `br` to the local size and compact the points to their classes.
pub(super) fn presplit_chains(
    poly: &Polygon,
    br: &Breaks,
    hfield: &SizeField,
) -> Result<Constraints, MeshError> {
    let mut cls = merge_close(&br.pts, poly.tol);
    let mut pts = br.pts.clone();
    let mut edges: Vec<[usize; 2]> = Vec::new();
    // Pre-split each chain; returns its first and last point ids.
    let do_chain = |chain: &Chain,
                    pts: &mut Vec<[f64; 2]>,
                    cls: &mut Classes,
                    edges: &mut Vec<[usize; 2]>|
     -> Option<(usize, usize)> {
        let b = chain.merged_breaks(cls);
        if b.len() < 2 {
            return None;
        }
        let mut buf = Vec::new();
        for w in b.windows(2) {
            let (p, q) = (w[0].1, w[1].1);
            buf.clear();
            presplit(pts[p], pts[q], hfield, &mut buf);
            let mut prev = p;
            for &x in &buf {
                pts.push(x);
                cls.0.push(pts.len() - 1);
                let id = pts.len() - 1;
                edges.push([prev, id]);
                prev = id;
            }
            edges.push([prev, q]);
        }
        Some((b[0].1, b[b.len() - 1].1))
    };
    for chain in &br.boundary {
        do_chain(chain, &mut pts, &mut cls, &mut edges)
            .ok_or_else(|| MeshError::Internal("a polygon edge collapsed".into()))?;
    }
    let mut seg_ends = Vec::with_capacity(br.segments.len());
    for (index, chain) in br.segments.iter().enumerate() {
        let ends = do_chain(chain, &mut pts, &mut cls, &mut edges).ok_or_else(|| {
            MeshError::Internal(format!("extra segment {index} collapsed to a point"))
        })?;
        seg_ends.push(ends);
    }
    // Compact to class roots (all pre-split points are their own roots).
    let mut load_index = vec![usize::MAX; pts.len()];
    let mut vertices: Vec<Point2<f64>> = Vec::new();
    for i in 0..pts.len() {
        if cls.find(i) == i {
            load_index[i] = vertices.len();
            vertices.push(Point2::new(pts[i][0], pts[i][1]));
        }
    }
    let li = |i: usize, cls: &mut Classes| load_index[cls.find(i)];
    let edges: Vec<[usize; 2]> = edges
        .iter()
        .map(|e| [li(e[0], &mut cls), li(e[1], &mut cls)])
        .filter(|e| e[0] != e[1])
        .collect();
    let poly_vid: Vec<usize> = (0..poly.v.len()).map(|i| li(i, &mut cls)).collect();
    let seg_vid: Vec<(usize, usize)> = seg_ends
        .iter()
        .map(|&(a, b)| (li(a, &mut cls), li(b, &mut cls)))
        .collect();
    Ok(Constraints {
        vertices,
        edges,
        poly_vid,
        seg_vid,
    })
}

/// Surround the domain by a rectangular frame of constraint edges at distance `margin` (m) from
/// its bounding box, and return the area between frame and domain (m²).
///
/// With interior segments, spade's exclusion of outer faces (an even-odd count of constraint
/// crossings) cannot be used, so spade refines every face of the convex hull of the points. When
/// that hull is the domain boundary itself, a boundary split point that rounds to the inner side
/// of its polygon edge leaves a non-constraint hull edge over it, and spade refines the sliver
/// between the two without end. With the frame, the hull is an axis-parallel rectangle away from
/// the domain, and the boundary chain is an ordinary constraint chain with faces on both sides.
pub(super) fn add_frame(cons: &mut Constraints, poly: &Polygon, margin: f64) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &poly.v {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k] - margin);
            hi[k] = hi[k].max(p[k] + margin);
        }
    }
    let first = cons.vertices.len();
    for c in [
        [lo[0], lo[1]],
        [hi[0], lo[1]],
        [hi[0], hi[1]],
        [lo[0], hi[1]],
    ] {
        cons.vertices.push(Point2::new(c[0], c[1]));
    }
    for k in 0..4 {
        cons.edges.push([first + k, first + (k + 1) % 4]);
    }
    (hi[0] - lo[0]) * (hi[1] - lo[1]) - poly.area
}

/// Load the constraint set into a new triangulation (vertices, then constraint edges).
pub(super) fn load(cons: &Constraints) -> Result<Cdt, MeshError> {
    let (vertices, edges) = (cons.vertices.clone(), cons.edges.as_slice());
    let num_loaded = vertices.len();
    // Incremental insertion, not spade's bulk loader: the bulk loader re-inserts the vertices and
    // edges it skipped in the iteration order of a std HashSet (randomly seeded), so the same input
    // gave different meshes from run to run, and on different ranks.
    let mut conflicts: Vec<[usize; 2]> = Vec::new();
    let cdt = std::panic::catch_unwind(AssertUnwindSafe(
        || -> Result<Cdt, spade::InsertionError> {
            let mut cdt = Cdt::new();
            let mut handles = Vec::with_capacity(vertices.len());
            for v in vertices {
                handles.push(cdt.insert(v)?);
            }
            for e in edges {
                let (a, b) = (handles[e[0]], handles[e[1]]);
                if a == b {
                    continue;
                }
                if cdt.can_add_constraint(a, b) {
                    cdt.add_constraint(a, b);
                } else {
                    conflicts.push(*e);
                }
            }
            Ok(cdt)
        },
    ))
    .map_err(|_| MeshError::Triangulation("spade panicked while loading the constraints".into()))?
    .map_err(tri_err)?;
    if cdt.num_vertices() != num_loaded {
        return Err(MeshError::Internal(
            "duplicate points in the constraint set".into(),
        ));
    }
    if let Some(e) = conflicts.first() {
        let (a, b) = (vpos(&cdt, e[0]), vpos(&cdt, e[1]));
        return Err(MeshError::Stuck {
            x: 0.5 * (a[0] + b[0]),
            y: 0.5 * (a[1] + b[1]),
            what: format!(
                "constraint piece ({}, {})-({}, {}) crosses another constraint",
                a[0], a[1], b[0], b[1]
            ),
        });
    }
    Ok(cdt)
}

/// Refinement ran out of vertices: stuck where the last vertex went.
fn stuck_at_last(cdt: &Cdt, budget: usize) -> MeshError {
    let p = cdt
        .vertices()
        .next_back()
        .map_or([0.0; 2], |v| [v.position().x, v.position().y]);
    MeshError::Stuck {
        x: p[0],
        y: p[1],
        what: format!("refinement needs more than {budget} additional vertices"),
    }
}

/// Refine `cdt` to the angle limit and the global area limit, then grade it to the local sizes by
/// centroid insertion; returns the mask of faces outside the domain.
pub(super) fn refine(
    cdt: &mut Cdt,
    cons: &Constraints,
    estimate: f64,
    spec: &MeshSpec,
    hfield: &SizeField,
    forced: &Forced,
) -> Result<Vec<bool>, MeshError> {
    let (num_loaded, poly_vid) = (cons.vertices.len(), &cons.poly_vid);
    // Refinement: global limits, then local grading by centroid insertion.
    let budget = (10.0 * estimate) as usize + 100 * num_loaded + 100_000;
    let area_max = SQRT3_4 * spec.size * spec.size;
    let mut last = None;
    for _round in 0..1000 {
        let used = cdt.num_vertices() - num_loaded;
        if used >= budget {
            return Err(stuck_at_last(cdt, budget));
        }
        let params = RefinementParameters::<f64>::new()
            .with_angle_limit(AngleLimit::from_deg(spec.min_angle_deg))
            .with_max_allowed_area(area_max)
            // spade's outer-face detection counts constraint crossings (even-odd), which interior
            // segments would confuse: exclude outer faces only without them.
            .exclude_outer_faces(spec.extra_segments.is_empty())
            .with_max_additional_vertices(budget - used);
        let res = std::panic::catch_unwind(AssertUnwindSafe(|| cdt.refine(params)))
            .map_err(|_| {
                MeshError::Triangulation(
                    "spade panicked during refinement (loss of floating-point precision: sizes far below the domain scale?)"
                        .into(),
                )
            })?;
        if !res.refinement_complete {
            return Err(stuck_at_last(cdt, budget));
        }
        let excluded = outside_mask(cdt, poly_vid)?;
        let mut inserts = Vec::new();
        if !spec.refine.is_empty() {
            for f in cdt.inner_faces() {
                if excluded[f.fix().index()] {
                    continue;
                }
                let p = f.positions();
                let c = [
                    (p[0].x + p[1].x + p[2].x) / 3.0,
                    (p[0].y + p[1].y + p[2].y) / 3.0,
                ];
                let h = hfield.at(c);
                if f.area() > SQRT3_4 * h * h {
                    inserts.push(c);
                }
            }
        }
        if inserts.is_empty() {
            // Triangles spade left below the angle limit, not explained by the input: repair.
            let bad = bad_triangles(cdt, &excluded, spec.min_angle_deg, forced);
            if bad.is_empty() {
                last = Some(excluded);
                break;
            }
            if repair(cdt, &bad)? == 0 {
                return Err(MeshError::Stuck {
                    x: bad[0][0][0],
                    y: bad[0][0][1],
                    what: format!(
                        "cannot repair a triangle of angle {:.3} degrees",
                        min_angle_deg(&bad[0])
                    ),
                });
            }
            continue;
        }
        for c in inserts {
            cdt.insert(Point2::new(c[0], c[1])).map_err(tri_err)?;
        }
    }
    last.ok_or_else(|| MeshError::Internal("size grading did not converge".into()))
}
